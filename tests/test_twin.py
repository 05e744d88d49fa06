"""The digital twin against the model it stands for: hgb-identify on twin records
recovers the truth modes (hgb-model modes with the same files) at three operating
points, a custom pattern among them; the 1x response is the model's forced
response; a slow run-up goes unstable where hgb-model stability says, and the
touchdown keeps the orbit bounded; the hgb-twin contract (CSV, NPZ, bag, JSON)."""
import json

import numpy as np
import pytest

from hgb_identification.cli import main as identify_main
from hgb_identification.onset import instability_onset
from hgb_model.cli import main as model_main
from hgb_model.twin.cli import main as twin_main

ROTOR = 'src/hgb_model/hgb_model/data/rig_rotor.yaml'


@pytest.fixture(autouse=True)
def _root(monkeypatch):
    from paths import ROOT
    monkeypatch.chdir(ROOT)


def run_json(capsys, main, argv):
    code = main(argv)
    out = capsys.readouterr().out
    assert code == 0, out
    return json.loads(out)


@pytest.mark.parametrize('speed, feed', [
    (4000, ['--strategy', 'b']),
    (4000, ['--strategy', 'e']),
    (5000, ['--pressures', '101325,500000,101325,300000']),
], ids=['b@4000', 'e@4000', 'custom@5000'])
def test_identification_recovers_the_twins_truth(speed, feed, tmp_path, capsys):
    rec = tmp_path / 'rec.npz'
    twin = run_json(capsys, twin_main, ['--speed', str(speed), *feed, '--duration', '90', '--out', str(rec),
                                        '--seed', '4', '--json'])
    truth = run_json(capsys, model_main, ['modes', ROTOR, '--speed', str(speed), *feed, '--count', '6',
                                          '--reduction', '12', '--json'])['modes']
    # the twin's truth is hgb-model's modes, exactly
    for a, b in zip(twin['modes'], truth):
        assert a['frequency_hz'] == pytest.approx(b['frequency_hz'], rel=1e-9) and a['whirl'] == b['whirl']
    ident = run_json(capsys, identify_main, [str(rec), '--json'])
    assert ident['excluded_harmonics_hz'], 'the encoder angle was not used'
    in_band = [m for m in truth if m['frequency_hz'] < 380]
    assert ident['modes'], 'no mode identified'
    for m in ident['modes']:
        t = min(in_band, key=lambda t: abs(t['frequency_hz'] - m['frequency_hz']))
        # within 1%; a heavily damped mode (zeta > 0.2: the calibrated model's 58 Hz mode at
        # 0.36) within three of its own reported standard deviations
        tol = 0.01 if t['damping_factor'] <= 0.2 else 3 * m['frequency_std_hz'] / t['frequency_hz']
        assert abs(m['frequency_hz'] / t['frequency_hz'] - 1) < tol, (m, t)
        assert abs(m['damping_factor'] / t['damping_factor'] - 1) < 0.15, (m, t)
        # the whirl where the probes decide it: a nearly planar mode (|whirl sense| < 0.1,
        # forward and backward parts within 20%) has no whirl a record can tell
        if abs(m['whirl_sense']) >= 0.1:
            assert m['whirl'] == t['whirl'], (m, t)
    # every truth mode in the band that the record shows (its peak above the noise and
    # the other modes there: the twin's visibility) with a damping factor it can
    # resolve is found
    found = {min(in_band, key=lambda t: abs(t['frequency_hz'] - m['frequency_hz']))['frequency_hz']
             for m in ident['modes']}
    seen = {m['frequency_hz']: m['visibility'] for m in twin['modes']}
    for t in in_band:
        if 0.003 < t['damping_factor'] < 0.12 and seen[t['frequency_hz']] > 1:
            assert t['frequency_hz'] in found, (t, seen, ident['modes'])


def test_visibility_is_the_records_own_spectrum():
    """ModalPoint.probe_psd (the modal model's spectrum in closed form) against the
    Welch spectrum of a twin record driven by the ambient force alone, and the noise
    floor 2 sigma^2 / fs against a record of noise alone."""
    from scipy.signal import welch

    from hgb_model.twin import TwinConfig, TwinModel, TwinSession
    model = TwinModel(ROTOR, n_modes=4, f_max_hz=600.0)
    pressures = [800.5e3, 800.5e3, 800.5e3, 800.5e3]
    fs = 4000.0
    for forcing, noise in ((0.05, 0.0), (0.0, 0.1e-6)):
        cfg = TwinConfig(fs=fs, unbalance_gmm=0.0, harmonic_2x_m=0.0, forcing=forcing, noise_m=noise, seed=3)
        session = TwinSession(model, cfg, 4000.0, pressures)
        x, y, *_ = session.step(int(120 * fs))
        f, Pxy = welch(np.vstack([x, y]), fs, nperseg=4096)
        band = (f > 60) & (f < 500)
        if forcing:
            expect = session.current.probe_psd(f[band], forcing)
            # the band's power; its estimate's scatter is about 2.5% (the peaks span ~7 bins)
            ratio = Pxy[:, band].sum(axis=1) / expect.sum(axis=0)
            assert ratio == pytest.approx([1.0, 1.0], abs=0.08), ratio
            peak = int(np.argmax(expect[:, 1]))
            assert Pxy[1, band][peak] == pytest.approx(expect[peak, 1], rel=0.25)
        else:
            assert Pxy[:, band].mean(axis=1) == pytest.approx([2 * noise ** 2 / fs] * 2, rel=0.05)


def test_synchronous_response_is_the_models_forced_response(tmp_path, capsys):
    from hgb_model.rotor import rig_system
    speed, U_gmm = 6000.0, 20.0
    rec = tmp_path / 'u.npz'
    run_json(capsys, twin_main, ['--speed', str(speed), '--strategy', 'b', '--duration', '2', '--unbalance',
                                 str(U_gmm), '--forcing', '0', '--noise', '0', '--out', str(rec), '--json'])
    d = np.load(rec)
    # least-squares 1x fit against the encoder angle (quantised: 1024 counts)
    phase = np.unwrap(d['angle']) + np.pi / 1024
    basis = np.column_stack([np.cos(phase), -np.sin(phase), np.cos(2 * phase), np.sin(2 * phase),
                             np.ones_like(phase)])
    got = []
    for ch in ('x', 'y'):
        c, *_ = np.linalg.lstsq(basis, d[ch], rcond=None)
        got.append(c[0] + 1j * c[1])                  # ch = Re(X e^{i phase})
    model, _ = rig_system(ROTOR, strategy='b', reduction=12)
    X = model.unbalance_response(speed, 2, U_gmm * 1e-6)[4:6]      # disc: node 2, u and v
    for g, x in zip(got, X):
        assert abs(abs(g) / abs(x) - 1) < 0.02
        assert abs(np.degrees(np.angle(g / x))) < 2.0


def test_run_up_goes_unstable_at_the_threshold_and_touchdown_bounds_it(tmp_path, capsys):
    stab = run_json(capsys, model_main, ['stability', '--speeds', '8000:12500:500', '--json'])
    threshold = stab['threshold_speed_rpm']
    rec = tmp_path / 'ramp.npz'
    twin = run_json(capsys, twin_main, ['--ramp', '8000:12500:100', '--forcing', '0.005', '--out', str(rec),
                                        '--json'])
    assert twin['threshold_speed_rpm'] == pytest.approx(threshold, rel=1e-3)
    d = np.load(rec)
    onset = instability_onset(d['x'], d['y'], float(d['fs']), d['speed_rpm'], d['angle'])
    assert onset.speed_rpm is not None, 'no growth found'
    assert abs(onset.speed_rpm / threshold - 1) < 0.05, (onset.speed_rpm, threshold)
    # it grew: the sub-synchronous level past the threshold is > 10x its level well below it
    below = onset.level[onset.speeds_rpm < 0.9 * threshold].mean()
    assert onset.level[onset.speeds_rpm > 1.05 * threshold].mean() > 10 * below
    # touchdown bounds it: finite probes, the orbit within a few um of the clearance
    assert twin['contact_time_s'] is not None and twin['contact_samples'] > 0
    assert np.all(np.isfinite(d['x'])) and np.all(np.isfinite(d['y']))
    assert twin['max_orbit_m'] < 1.2 * twin['clearance_m']
    assert d['speed_rpm'][0] == pytest.approx(8000.0) and d['speed_rpm'][-1] == pytest.approx(12500.0, abs=1.0)


def test_twin_outputs_csv_and_bag_readable_by_hgb_identify(tmp_path, capsys):
    csv, bag = tmp_path / 'r.csv', tmp_path / 'bag'
    for out in (csv, bag):
        o = run_json(capsys, twin_main, ['--speed', '4000', '--strategy', 'b', '--duration', '12',
                                         '--out', str(out), '--json'])
        assert set(o) >= {'fs', 'samples', 'duration_s', 'seconds', 'modes', 'threshold_speed_rpm',
                          'contact_time_s'}
        assert o['samples'] == 120000 and o['threshold_speed_rpm'] is None and o['contact_time_s'] is None
    header = csv.read_text().splitlines()[0]
    assert header == 't,x,y,angle,speed_rpm'
    a = run_json(capsys, identify_main, [str(csv), '--json'])
    b = run_json(capsys, identify_main, [str(bag), '--json'])
    assert b['bag']['intact'] and b['record']['samples'] == 120000
    fa = sorted(m['frequency_hz'] for m in a['modes'])
    fb = sorted(m['frequency_hz'] for m in b['modes'])
    assert fa == pytest.approx(fb, rel=1e-3)


def test_twin_bad_input(capsys):
    for argv, msg in ((['--speed', '4000'], 'required'), (['--ramp', '1:1:5', '--out', 'x.npz'], 'FROM != TO'),
                      (['--speed', '4000', '--out', '/no/such/dir/x.npz'], 'does not exist'),
                      (['--speed', '0', '--out', 'x.npz'], 'no load capacity')):
        assert twin_main(argv) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and msg in err, err


def test_impacts_of_the_default_impulse_are_found_and_identified(tmp_path, capsys):
    """A plan's ``impacts: 2.0`` means an impact hammer every 2 s: with the twin's default
    impulse the free decays stand out of the ambient response, the decay method finds
    every impact and the two modes of the truth (hgb-model modes) within 2 %."""
    out = run_json(capsys, twin_main, ['--speed', '4000', '--strategy', 'b', '--duration', '12', '--impacts', '2.0',
                                       '--out', str(tmp_path / 'imp.csv'), '--json'])
    truth = sorted(m['frequency_hz'] for m in out['modes'][:2])
    got = run_json(capsys, identify_main, [str(tmp_path / 'imp.csv'), '--speed', '4000', '--method', 'decay',
                                           '--json'])
    assert got['method'] == 'decay' and got['impacts'] >= 5                  # impacts at 2, 4, ..., 10 s
    found = [m['frequency_hz'] for m in got['modes']]
    for f in truth:
        assert min(abs(g / f - 1) for g in found) < 0.02, (truth, found)


def test_strategy_c_run_up_touches_down_bounded_and_its_onset_is_found(tmp_path, capsys):
    """Strategy c past its threshold (15177 rpm): the orbit stays bounded by the touchdown
    (it diverged to 1e139 m when the run-up's cubic mixed eigenvector phases; bounded, it
    presses 6-8 um into the twin's 1e8 N/m contact, 1.25-1.35 clearances), and the
    onset detector finds a forward whirl touching down within 3 % of the threshold."""
    rec = tmp_path / 'c.npz'
    twin = run_json(capsys, twin_main, ['--ramp', '14500:16500:100', '--strategy', 'c', '--forcing', '0.005',
                                        '--seed', '3', '--out', str(rec), '--json'])
    assert twin['max_orbit_m'] < 1.5 * twin['clearance_m']
    d = np.load(rec)
    assert np.all(np.isfinite(d['x'])) and np.all(np.isfinite(d['y']))
    onset = instability_onset(d['x'], d['y'], float(d['fs']), d['speed_rpm'], d['angle'],
                              touchdown_times_s=[twin['contact_time_s']])
    assert onset.kind == 'touchdown' and onset.whirl == 'forward'
    assert abs(onset.speed_rpm / twin['threshold_speed_rpm'] - 1) < 0.03
    slowest = min(twin['modes'], key=lambda m: m['damping_factor'])
    assert onset.whirl_hz == pytest.approx(slowest['frequency_hz'], rel=0.05)


@pytest.mark.parametrize('seed', [1, 2, 3])
def test_impacts_on_an_anisotropic_film_give_each_mode_once(tmp_path, capsys, seed):
    """e@4000: a film whose two whirls are 20 % apart (114.1 Hz backward, 136.9 Hz
    forward, elliptical orbits), impacts every 2 s over the default ambient force:
    two modes, each within 1 % of the twin's frequency and 25 % of its damping, of the
    right whirl; the decays' cross-check finds each mode once as well, within 2 %
    (fitting x + i y found each twice, a forward and a backward pole)."""
    rec = tmp_path / 'e.npz'
    twin = run_json(capsys, twin_main, ['--speed', '4000', '--strategy', 'e', '--duration', '15', '--impacts', '2.0',
                                        '--seed', str(seed), '--out', str(rec), '--json'])
    truth = [m for m in twin['modes'] if m['frequency_hz'] < 200]
    got = run_json(capsys, identify_main, [str(rec), '--json'])
    assert got['impacts'] >= 5 and not got['warnings']
    for found in (got['modes'], got['decay_modes']):
        assert len(found) == len(truth) == 2, found
        for m, t in zip(sorted(found, key=lambda m: m['frequency_hz']), truth):
            # the whirl: the estimate's (the 115 Hz mode is nearly planar, whirl sense -0.26: one
            # decay's shape labels it by chance)
            assert m['whirl'] == t['whirl'] or found is got['decay_modes']
            # the cross-check's 114 Hz mode (damping 0.093) scatters by ~1.5 % over seven decays
            assert abs(m['frequency_hz'] / t['frequency_hz'] - 1) < 0.02
    for m, t in zip(got['modes'], truth):                  # the estimate (SSI-cov): to the limits
        assert abs(m['frequency_hz'] / t['frequency_hz'] - 1) < 0.01
        assert abs(m['damping_factor'] / t['damping_factor'] - 1) < 0.25, (m, t)


def test_a_record_past_the_threshold_is_never_a_damped_mode(tmp_path, capsys):
    """The run-up past strategy a's threshold (the issue's case: 'decay', 28 impacts,
    damping 0.0046, no warning): no damped mode, the cause named, no impact found
    in a whirl that has no quiet level before its jumps."""
    rec = tmp_path / 'a.npz'
    run_json(capsys, twin_main, ['--ramp', '10000:12000:100', '--strategy', 'a', '--out', str(rec), '--json'])
    assert identify_main([str(rec), '--json']) in (0, 1)                   # 1: nothing identified (all refused)
    got = json.loads(capsys.readouterr().out)
    assert all(m['damping_factor'] < 0 for m in got['modes'])
    assert any(w.startswith('speed ramps') for w in got['warnings']), got['warnings']
    assert got['impacts'] == 0
    # the limit cycle at the top: an undamped line, no mode; exit 1 (nothing identified), the ramp said
    assert identify_main([str(rec), '--window', '12:20', '--json']) == 1
    held = json.loads(capsys.readouterr().out)
    assert not held['modes'] and any(w.startswith('speed ramps') for w in held['warnings'])
    assert any(w.startswith('limit cycle: a self-sustained forward whirl') for w in held['warnings']), held['warnings']
