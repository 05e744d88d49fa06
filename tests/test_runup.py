"""hgb-runup on a twin run-up through the first critical (strategy b, 5 g mm at the disc,
encoder angle 0): the critical speed, its amplification factor and the fitted unbalance
against the model's steady-state unbalance response (hgb-model unbalance: a frequency-
domain solution, where the twin integrates in time with the random forcing, the noise and
the encoder's quantisation); the contract's files and JSON; bad input is exit 2."""
import json

import numpy as np
import pytest

from hgb_bringup.runup import main as runup_main
from hgb_model.cli import main as model_main
from hgb_model.twin.cli import main as twin_main

RUNOUT, RUNOUT_DEG = 3e-6, 40.0         # the twin's 1x runout at the probes (m pk, deg)


@pytest.fixture(scope='module')
def runup_record(tmp_path_factory):
    rec = tmp_path_factory.mktemp('runup') / 'b.npz'
    assert twin_main(['--ramp', '1000:9000:200', '--strategy', 'b', '--unbalance', '5', '--seed', '3',
                      '--runout', str(RUNOUT), '--runout-angle', str(RUNOUT_DEG), '--out', str(rec)]) == 0
    return rec


def run_json(capsys, main, argv):
    code = main(argv)
    out = capsys.readouterr().out
    assert code == 0, out
    return json.loads(out)


def test_critical_speed_and_unbalance_against_the_model(runup_record, tmp_path, capsys):
    got = run_json(capsys, runup_main, [str(runup_record), '--out', str(tmp_path), '--slow-roll-band', '1000:1500',
                                        '--operating', '9000:12000', '--compare-model', 'b', '--plot', '--json'])
    model = run_json(capsys, model_main, ['unbalance', '--strategy', 'b', '--speeds', '1000:9000:10',
                                          '--unbalance', '5@2', '--operating', '9000:12000', '--json'])
    assert len(got['critical_speeds']) == 1 and len(model['peaks']) == 1
    sp = np.array(model['speeds_rpm'])
    Xm = {q: np.array(model['probe'][q]['amplitude_m']) * np.exp(1j * np.radians(model['probe'][q]['phase_deg']))
          for q in 'xy'}
    at = lambda q, rpm: np.interp(rpm, sp, Xm[q].real) + 1j * np.interp(rpm, sp, Xm[q].imag)   # noqa: E731
    slow = got['slow_roll']
    v = got['vectors']
    speeds = np.array(v['speed_rpm'])
    band = (speeds >= 1000) & (speeds <= 1500)
    assert slow['windows'] == band.sum()
    for q in 'xy':
        # the runout: the slow-roll vector less the unbalance's response there, within 5 % of its size
        sr = slow['vectors']['1X'][q]
        share = np.mean(at(q, speeds[band]))                    # the unbalance's response over the band
        est = sr['amplitude_m'] * np.exp(-1j * np.radians(sr['lag_deg'])) - share
        truth = RUNOUT * np.exp(1j * np.radians(RUNOUT_DEG - (90 if q == 'y' else 0)))
        assert abs(est - truth) < 0.05 * RUNOUT, (q, est, truth)
        # Bode away from the peak (outside twice the half-power band) where the 1X stands 20 sigma over its
        # noise: within 5 %, 5 deg
        c = v[f'1X_{q}']['compensated']
        X = np.array(c['amplitude_m']) * np.exp(-1j * np.radians(c['lag_deg'])) + share
        n1, n2 = got['critical_speeds'][0]['half_power_rpm']
        far = (np.abs(speeds - 0.5 * (n1 + n2)) > (n2 - n1)) & (np.abs(X) > 20 * np.array(c['sigma_m']))
        assert far.sum() > 50
        ratio = X[far] / at(q, speeds[far])
        amp, deg = np.abs(ratio) - 1, np.degrees(np.angle(ratio))
        # the curve within 5 % and 5 deg (rms over the windows; each window's noise is up to 1/20 of it)
        assert np.sqrt(np.mean(amp ** 2)) < 0.05 and np.sqrt(np.mean(deg ** 2)) < 5, (q, amp, deg)
        assert np.max(np.abs(amp)) < 0.15 and np.max(np.abs(deg)) < 10
    c, m = got['critical_speeds'][0], model['peaks'][0]
    assert abs(c['speed_rpm'] / m['speed_rpm'] - 1) < 0.005
    assert abs(c['amplitude_m'] / m['amplitude_m'] - 1) < 0.06
    assert abs(c['amplification_factor'] / m['amplification_factor'] - 1) < 0.15
    assert all(60 < d < 120 for d in c['phase_change_deg'])        # about 90 deg for one mode
    assert c['separation_margin'] == pytest.approx((9000 - c['speed_rpm']) / 9000)
    fit = got['model']
    assert abs(fit['unbalance_g_mm'] / 5 - 1) < 0.03
    assert min(fit['unbalance_angle_deg'], 360 - fit['unbalance_angle_deg']) < 3
    assert fit['rms_misfit_m'] < 0.1 * fit['rms_measured_m']
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ['runup_bode.png', 'runup_cascade.png', 'runup_centreline.png', 'runup_polar.png',
                     'runup_vectors.csv']
    table = np.genfromtxt(tmp_path / 'runup_vectors.csv', delimiter=',', names=True)
    assert table.size == got['windows'] and np.all(np.diff(table['time_s']) > 0)
    assert got['inputs']['slow_roll_band_rpm'] == [1000, 1500]
    # the cascade's modal peaks: the ~124 Hz pair the forcing excites, forward and backward
    fwd = [p['frequency_hz'] for p in got['cascade']['non_synchronous_peaks'] if 100 < p['frequency_hz'] < 150]
    assert len(fwd) > 20


@pytest.mark.parametrize('argv, message', [
    (['--slow-roll', '20000'], 'spans'),
    (['--slow-roll-band', '20000:21000'], 'no window'),
    (['--step', '2'], '--step needs a campaign bag'),
    (['--compare-model', 'q'], 'compare-model'),
    (['--orders', '2', '--operating', '1:2'], 'include order 1'),
])
def test_bad_input_is_exit_2(runup_record, tmp_path, capsys, argv, message):
    assert runup_main([str(runup_record), '--out', str(tmp_path), *argv]) == 2
    assert message in capsys.readouterr().err


def test_a_record_without_angle_is_refused(tmp_path, capsys):
    rec = tmp_path / 'noangle.csv'
    t = np.arange(2000) / 1000
    np.savetxt(rec, np.column_stack([t, np.sin(t), np.cos(t)]), delimiter=',', header='t,x,y', comments='')
    assert runup_main([str(rec), '--out', str(tmp_path / 'o')]) == 2
    assert 'no encoder angle' in capsys.readouterr().err


def polar_sum(*parts):
    """(g mm, deg) of the vector sum of (g mm, deg) unbalances."""
    z = sum(m * np.exp(1j * np.radians(a)) for m, a in parts)
    return abs(z), float(np.degrees(np.angle(z)))


def twin_run(capsys, folder, name, gmm, deg):
    rec = folder / f'{name}.npz'
    assert twin_main(['--ramp', '5000:9000:400', '--strategy', 'b', '--unbalance', f'{gmm:.6f}',
                      '--unbalance-angle', f'{deg:.6f}', '--seed', str(len(name)), '--out', str(rec)]) == 0
    capsys.readouterr()
    return str(rec)


def test_single_plane_balance_of_the_twin(tmp_path, capsys):
    """5 g mm at 30 deg, a trial of 3 g mm at 120 deg (the trial run: the vector sum): the
    correction is the unbalance's opposite, 5 g mm at 210 deg; a run with it fitted (what is
    left: the correction's error) measures what was predicted."""
    from hgb_bringup.balance import main as balance_main
    ref = twin_run(capsys, tmp_path, 'ref', 5.0, 30.0)
    trial = twin_run(capsys, tmp_path, 'trial', *polar_sum((5.0, 30.0), (3.0, 120.0)))
    got = run_json(capsys, balance_main, [ref, trial, '--trial', '3@120,1', '--speeds', '6000:8500', '--json'])
    c = got['correction'][0]
    assert abs(c['mass'] / 5 - 1) < 0.03 and abs(c['angle_deg'] - 210) < 2
    # what the least squares cannot remove: the runs' noise (each vector's, about 1 um at the critical)
    assert got['predicted_residual_rms_m'] < 0.25 * got['reference_rms_m']
    left = polar_sum((5.0, 30.0), (c['mass'], c['angle_deg']))
    check = twin_run(capsys, tmp_path, 'verify', *left)
    got = run_json(capsys, balance_main, [ref, trial, '--trial', '3@120,1', '--speeds', '6000:8500', '--verify',
                                          check, '--json'])
    assert got['verify']['reduction'] > 0.9
    # both the verify run and the prediction are at the runs' noise: the same size, not the same vectors
    assert 0.3 < got['verify']['measured_rms_m'] / got['verify']['predicted_rms_m'] < 3
    assert balance_main([ref, trial, '--trial', '3@120,2', '--speed', '7000']) == 2      # plane 2 without plane 1
    assert balance_main([ref, trial, '--trial', '3@120,1', '--speed', '20000']) == 2     # no window there
    capsys.readouterr()


def test_two_plane_correction_is_exact_for_a_linear_rotor():
    """Two planes, two probes, 20 speeds, a known influence matrix: the correction is minus
    the unbalance and the residual vanishes; two parallel planes are flagged by the condition."""
    from hgb_identification import balance as bal
    rng = np.random.default_rng(5)
    H = rng.normal(size=(40, 2)) + 1j * rng.normal(size=(40, 2))
    W = np.array([2.0 * np.exp(0.3j), 1.2 * np.exp(-2.0j)])
    V0 = (H @ W).reshape(20, 2)
    T = [1.0 * np.exp(1j), 0.5 * np.exp(2j)]
    trials = [V0 + (H[:, p] * T[p]).reshape(20, 2) for p in range(2)]
    Hm = bal.influence(V0, trials, T)
    Wc, resid, cond = bal.correction(V0, Hm)
    assert np.allclose(Wc, -W) and np.abs(resid).max() < 1e-12 and cond < 10
    par = np.column_stack([H[:, 0], H[:, 0] * (1 + 1e-4)])
    assert bal.correction((par @ W).reshape(20, 2), par)[2] > 1e3
