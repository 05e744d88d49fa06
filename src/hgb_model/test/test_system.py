"""The rotor with the gas bearing: self-consistent frequency-dependent modes,
threshold by root finding, calibration recovering a known parameter, the rotor
commands' contracts and the report."""
import json
from pathlib import Path

import numpy as np
import pytest

from hgb_model import studies as cal
from hgb_model.cli import main
from hgb_model.rotor import eigen, max_real_part, rig_system, threshold, threshold_fast


@pytest.fixture(scope='module')
def rig_b():
    return rig_system(strategy='b', grid=(48, 16))


def test_gas_bearing_modes_are_evaluated_at_their_own_whirl_frequency(rig_b):
    model, gas = rig_b
    ms = model.modes(6000.0, 4, complex_s=False)        # the real-frequency fixed point
    assert len(ms) == 4 and len({round(abs(m.eigenvalue), 6) for m in ms}) == 4
    for m in ms:
        f = abs(m.eigenvalue.imag) / (2 * np.pi)
        K, D = gas(6000.0, f)                                 # exact coefficients at that frequency
        lam, _ = eigen(*model.system(6000.0, f), model.Minv)
        assert np.min(np.abs(lam - m.eigenvalue)) < 1e-6 * abs(m.eigenvalue)
    # the reduced film used for the first stage agrees with the exact model between its
    # expansion frequencies (0, 1000, 2000 Hz), and is the exact model at them
    # (D = Im Z / w: at low w its relative error is that of Z times |Z| / w |D|)
    for f, tol_k, tol_d in ((137.0, 1e-5, 1e-4), (1650.0, 1e-5, 1e-4), (1000.0, 1e-9, 1e-9)):
        K1, D1 = gas.approx(6000.0, f)
        K2, D2 = gas(6000.0, f)
        assert np.abs(K1 - K2).max() < tol_k * np.abs(K2).max()
        assert np.abs(D1 - D2).max() < tol_d * np.abs(D2).max()
    # ... and at f = 0 its D is the limit of Im Z / w, which the exact model takes by its own first order in s
    K0, D0 = gas.approx(6000.0, 0.0)
    Ke, De = gas(6000.0, 0.0)
    assert np.abs(K0 - Ke).max() < 1e-9 * np.abs(Ke).max() and np.abs(D0 - De).max() < 1e-7 * np.abs(De).max()


def test_threshold_is_a_root_of_the_largest_real_part():
    model, _ = rig_system(strategy='a', grid=(48, 16), reduction=12)      # the root property holds on any model
    thr, mode, reals = threshold(model, np.arange(4000.0, 20001.0, 4000.0), 4, xtol_rpm=0.5)
    assert thr is not None and 4000 < thr < 20000
    below, _ = max_real_part(model, thr - 5.0, 4)
    above, _ = max_real_part(model, thr + 5.0, 4)
    assert below < 0 < above
    assert mode.whirl == 'forward'              # oil/gas whip: forward whirl goes unstable


def test_calibration_recovers_a_known_ball_bearing_stiffness(tmp_path):
    """Ground truth: points made by the model with the ball bearing at 3.0e7 N/m."""
    bearing, rotor_data, source = cal.base_inputs(None, None)
    truth = {'ball_stiffness': 3.0e7}
    pts = [{'pressure_pa': 600e3, 'speed_rpm': 4000.0, 'frequency_hz': 140.0},
           {'pressure_pa': 800.5e3, 'speed_rpm': 4000.0, 'frequency_hz': 150.0}]
    pred = cal.predict(pts, truth, bearing, rotor_data, source, (36, 12), None, 'vertical')
    for p, q in zip(pts, pred):
        p['frequency_hz'], p['damping_factor'] = q[0], q[1]
    fit = cal.calibrate(pts, ['ball_stiffness'], grid=(36, 12))
    got = fit['parameters']['ball_stiffness']
    assert got['fitted'] == pytest.approx(3.0e7, rel=0.02)
    assert fit['rms_residual_fitted'] < 1e-3 < fit['rms_residual_initial']
    # the calibrated files carry the fitted value and load as the model's input
    from hgb_model.film import Bearing
    from hgb_model.rotor import Rotor
    files = cal.write_calibrated(fit, tmp_path)
    rotor = Rotor.from_file(files[1], gas_bearing=lambda s, f: (np.eye(2), np.eye(2)))
    ball = [b for b in rotor.bearings if b.kind == 'linear'][0]
    assert ball.coefficients(0, 0)[0][0, 0] == pytest.approx(got['fitted'])
    assert Bearing.from_file(files[0]).clearance == bearing.clearance
    # both files name the one fit and the table it was fitted to; a pair from two fits is told
    from hgb_model.files import fit_of, mixed_fits
    assert fit_of(files[0], '') == fit_of(files[1], '') is not None
    assert 'fitted to hgb_model/data/paper_tables34.csv' in Path(files[0]).read_text()
    assert mixed_fits(files[1], files[0]) is None
    assert 'different fits' in mixed_fits(files[1], None)


def test_shipped_measurements_are_the_papers_tables():
    pts = cal.read_points()
    assert len(pts) == 9
    assert {p['pressure_pa'] for p in pts} == {400e3, 600e3, 800.5e3}
    assert [p['frequency_hz'] for p in pts if p['speed_rpm'] == 2000] == [111.9, 128.4, 136.6]


def test_modes_json_contract(capsys):
    from importlib import resources
    rotor = str(resources.files('hgb_model').joinpath('data/rig_rotor.yaml'))
    assert main(['modes', rotor, '--speed', '6000', '--count', '3', '--strategy', 'd', '--grid', '48x16',
                 '--json']) == 0
    o = json.loads(capsys.readouterr().out)
    assert set(o) >= {'speed_rpm', 'modes', 'seconds'} and len(o['modes']) == 3
    f = [m['frequency_hz'] for m in o['modes']]
    assert f == sorted(f)
    for m in o['modes']:
        assert set(m) >= {'frequency_hz', 'damped_frequency_hz', 'damping_factor', 'whirl'}
        assert m['whirl'] in ('forward', 'backward') and m['damped_frequency_hz'] <= m['frequency_hz']
    # --rotor is the option every command takes; the positional file is its alias: the same modes
    assert main(['modes', '--rotor', rotor, '--speed', '6000', '--count', '3', '--strategy', 'd', '--grid', '48x16',
                 '--json']) == 0
    o2 = json.loads(capsys.readouterr().out)
    assert [m['frequency_hz'] for m in o2['modes']] == f
    assert o2['inputs']['rotor']['path'] == rotor and o2['inputs']['strategy'] == 'd'
    other = str(resources.files('hgb_model').joinpath('data/rig_bearing.yaml'))
    assert main(['modes', rotor, '--rotor', other, '--speed', '6000']) == 2
    assert 'two rotor files' in capsys.readouterr().err


def test_campbell_json_and_plot(tmp_path, capsys):
    rotor = tmp_path / 'r.yaml'
    rotor.write_text('material: {E: 2.11e+11, G: 8.12e+10, rho: 7810.0}\n'
                     'shaft: [' + ', '.join(['{length: 0.25, outer_diameter: 0.05}'] * 6) + ']\n'
                     'discs: [{node: 3, mass: 32.59, Ip: 0.3294, Id: 0.1780}]\n'
                     'bearings: [{node: 1, kxx: 1.0e+6, kxy: 0.0, kyx: 0.0, kyy: 1.0e+6},'
                     ' {node: 7, kxx: 1.0e+6, kxy: 0.0, kyx: 0.0, kyy: 1.0e+6}]\n')
    png = tmp_path / 'c.png'
    assert main(['campbell', str(rotor), '--speeds', '0:4000:1000', '--json', '--plot', str(png)]) == 0
    o = json.loads(capsys.readouterr().out)
    assert o['speeds_rpm'] == [0, 1000, 2000, 3000, 4000] and len(o['modes']) == 5 and o['seconds'] > 0
    assert png.read_bytes()[:4] == b'\x89PNG'


def test_stability_json_contract(capsys):
    assert main(['stability', '--strategy', 'a', '--speeds', '4000:20000:4000', '--grid', '48x16', '--count', '4',
                 '--json']) == 0
    o = json.loads(capsys.readouterr().out)
    assert set(o) >= {'threshold_speed_rpm', 'unstable_mode', 'speeds', 'max_real_part'}
    assert 4000 < o['threshold_speed_rpm'] < 20000 and o['unstable_mode']['whirl'] == 'forward'
    assert main(['stability', '--strategy', 'd', '--speeds', '2000:4000:2000', '--grid', '48x16', '--json']) == 0
    assert json.loads(capsys.readouterr().out)['threshold_speed_rpm'] is None


def test_fast_threshold_is_the_exhaustive_sweeps():
    """Scan + Brent against every 500 rpm of 9000-15000 rpm refined by Brent (strategy a):
    the same threshold to 1 rpm, in fewer evaluations."""
    from hgb_model.rotor import rig_system
    model, _ = rig_system(None, strategy='a', reduction=12)
    ref, mode, _ = threshold(model, np.arange(9000.0, 15001.0, 500.0), 6)
    fast, fmode, _, _, evaluations = threshold_fast(model, 9000.0, 15000.0, 6)
    assert fast == pytest.approx(ref, abs=2.0) and fmode.whirl == mode.whirl == 'forward'
    assert evaluations < 13 + 8
    # a range that is stable throughout, and one that starts unstable
    assert threshold_fast(model, 3000.0, 9000.0, 6)[0] is None
    assert threshold_fast(model, 13000.0, 15000.0, 6)[0] == 13000.0


@pytest.mark.parametrize('args, message', [
    (['modes', '/nonexistent.yaml', '--speed', '100'], 'cannot read'),
    (['campbell', 'ROTOR', '--speeds', '1:2'], 'malformed speeds'),
    (['stability', '--strategy', 'zig'], 'unknown strategy'),
    (['calibrate', '--params', 'colour'], 'unknown parameter'),
])
def test_rotor_commands_bad_input(args, message, capsys, tmp_path):
    args = [str(tmp_path / 'r.yaml') if a == 'ROTOR' else a for a in args]
    (tmp_path / 'r.yaml').write_text('material: {E: 2.0e+11, G: 8.0e+10, rho: 7800.0}\n'
                                     'shaft: [{length: 0.5, outer_diameter: 0.02}]\n')
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err


def test_rotor_file_errors_exit_2(tmp_path, capsys):
    f = tmp_path / 'bad.yaml'
    f.write_text('material: {E: 2.0e+11, G: 8.0e+10, rho: 7800.0}\n'
                 'shaft: [{length: 0.5, outer_diameter: 0.02}]\ndiscs: [{node: 9, mass: 1, Ip: 0.1, Id: 0.1}]\n')
    assert main(['modes', str(f), '--speed', '0']) == 2
    assert 'unknown node 9' in capsys.readouterr().err


def test_report_smoke(tmp_path, capsys):
    assert main(['report', '--out', str(tmp_path), '--speeds', '4000:12000:8000', '--threshold-speeds',
                 '4000:20000:8000', '--grid', '36x12']) == 0
    md = (tmp_path / 'report.md').read_text()
    assert 'Table 5' in md and '| a | 8400 |' in md and 'paper MRE' in md
    for name in ('equilibrium_locus.png', 'bearing_coefficients.png', 'campbell.png', 'stability_map.png'):
        assert (tmp_path / 'default' / name).read_bytes()[:4] == b'\x89PNG'
    rows = (tmp_path / 'table3_4.csv').read_text().splitlines()
    assert len(rows) == 10 and rows[0].startswith('pressure_pa,speed_rpm,experiment_hz,paper_mre_hz')


def test_reduced_model_has_the_full_models_eigenvalues():
    full, _ = rig_system(strategy='c', grid=(48, 16))
    reduced, _ = rig_system(strategy='c', grid=(48, 16), reduction=12)
    assert reduced.M.shape[0] < full.M.shape[0] / 2
    for speed in (3000.0, 15000.0):
        a = [m.eigenvalue for m in full.modes(speed, 4)]
        b = [m.eigenvalue for m in reduced.modes(speed, 4)]
        assert np.max(np.abs(np.array(a) - np.array(b)) / np.abs(a)) < 1e-6
        assert [m.whirl for m in full.modes(speed, 4)] == [m.whirl for m in reduced.modes(speed, 4)]


def test_conclusions_on_the_papers_table5_and_on_a_reversed_one():
    from hgb_core.paper import TABLE5 as PAPER_TABLE5
    from hgb_model.studies import conclusions
    assert conclusions(PAPER_TABLE5) == {'i': True, 'ii': True, 'iii': True}      # the paper's own numbers
    # the earlier pipe-feed default (docs/fidelity.md): only i held
    assert conclusions({'a': 11883, 'b': 17165, 'c': 16915, 'd': 21760, 'e': 33213}) == \
        {'i': True, 'ii': False, 'iii': False}
    # stable in the range searched counts as above every threshold found
    assert conclusions({'a': None, 'b': 15305, 'c': None, 'd': 9452, 'e': 11530}) == \
        {'i': False, 'ii': True, 'iii': True}


def test_campbell_marks_a_speed_the_film_cannot_carry_and_goes_on(capsys):
    """With no injection the film carries nothing at 0 rpm: that speed is a row marked
    'not computed' with the reason, the others are the modes the model gives there (the
    run went on); a range of such speeds alone is a usage error (exit 2)."""
    assert main(['campbell', '--speeds', '0:2000:1000', '--grid', '24x8', '--json']) == 0
    out = json.loads(capsys.readouterr().out)
    assert [f['speed_rpm'] for f in out['not_computed']] == [0.0]
    assert 'no load capacity' in out['not_computed'][0]['reason'] and out['modes'][0] == []
    model, _ = rig_system(None, grid='24x8', reduction=12)
    for v, got in zip((1000.0, 2000.0), out['modes'][1:]):
        want = [m.frequency_hz for m in model.modes(v, 6)]
        assert [m['frequency_hz'] for m in got] == pytest.approx(want, rel=1e-9)
    assert main(['campbell', '--speeds', '0:0:1', '--grid', '24x8']) == 2
    assert 'no speed of --speeds 0:0:1 can be computed' in capsys.readouterr().err
