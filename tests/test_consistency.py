"""What "consistent with Tables 3-4" means (hgb_model.studies.consistency), the
measured-mode rule (hgb_core.modal.measured_mode) and the study refit's Broyden
Jacobian.  References: the chi-square table, a Monte Carlo of the scatter
estimator, closed-form minima, the shipped default's own chi-square."""
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.optimize import least_squares

from hgb_core.modal import MEASURED_MODES, measured_mode
from hgb_model.studies import SCALE, BroydenJacobian, Sigma, chi_square, consistent, frequency_scatter, limit

SPEEDS = (2000.0, 4000.0, 6000.0)


def _table(f_of, pressures=(400e3, 600e3, 800.5e3)):
    return [{'pressure_pa': p, 'speed_rpm': s, 'frequency_hz': f_of(p, s), 'damping_factor': 0.05}
            for p in pressures for s in SPEEDS]


def test_scatter_is_zero_on_a_linear_trend_and_exact_on_a_bump():
    assert frequency_scatter(_table(lambda p, s: 100 + p / 1e4 + 1e-3 * s)) == pytest.approx(0, abs=1e-12)
    # one pressure's middle point 0.6 Hz off: d = -1.2 there, 0 elsewhere -> sqrt(1.44 / 3 / 6)
    bumped = _table(lambda p, s: 100 + 1e-3 * s - (0.6 if (p, s) == (600e3, 4000.0) else 0.0))
    assert frequency_scatter(bumped) == pytest.approx(np.sqrt(1.44 / 3 / 6), rel=1e-12)


def test_scatter_estimates_the_noise_it_is_given():
    """Monte Carlo: linear trends plus N(0, 0.5 Hz) at 2000 pressures, the estimator
    within 3 % of 0.5 (its relative standard error there is about 1.6 %)."""
    rng = np.random.default_rng(7)
    noise = iter(rng.normal(0, 0.5, 6000))
    rows = _table(lambda p, s: 100 + p / 1e4 + 2e-3 * s + next(noise), pressures=np.arange(2000) * 1e3 + 2e5)
    assert frequency_scatter(rows) == pytest.approx(0.5, rel=0.03)


def test_tables_3_4_scatter_and_the_limit():
    from hgb_model.studies import read_points
    points = read_points()
    assert frequency_scatter(points) == pytest.approx(0.514, abs=1e-3)     # 111.9 - 2 x 114.0 + 116.6 = 0.5, ...
    assert limit(points, 3) == pytest.approx(24.996, abs=1e-3)              # chi^2 tables: 95 %, 15 dof
    sf, sz = Sigma().of(points)
    assert sf == pytest.approx(0.514 * SCALE, rel=1e-3) and sz == pytest.approx(0.005 * SCALE)
    f = np.array([p['frequency_hz'] for p in points])
    z = np.array([p['damping_factor'] for p in points])
    assert chi_square(points, f, z) == 0.0
    # every frequency one scaled sigma off: chi^2 = 9, consistent; five sigmas: 225, not
    assert chi_square(points, f + sf, z) == pytest.approx(9.0)
    assert consistent(points, 9.0, 3) and not consistent(points, 225.0, 3) and not consistent(points, np.nan, 3)


def test_the_shipped_default_meets_tables_3_4_under_the_chi_square():
    """The shipped files at 48x16: chi^2 with the measurement sigmas alone is B^2 dof,
    B the scale the module states (within 5 %), dof = 18 - 4 (the four parameters its fit
    fitted), and with the scale it is consistent."""
    from hgb_model.studies import DEFAULT_NAMES, base_inputs, predict, read_points
    bearing, rotor, source = base_inputs(None, None)
    points = read_points()
    pred = predict(points, {}, bearing, rotor, source, (48, 16), None, 'vertical')
    f, z = [q[0] for q in pred], [q[1] for q in pred]
    raw = chi_square(points, f, z, Sigma(scale=1.0))
    assert len(DEFAULT_NAMES) == 4
    assert np.sqrt(raw / (18 - len(DEFAULT_NAMES))) == pytest.approx(SCALE, rel=0.05)
    assert consistent(points, chi_square(points, f, z), 3)


def test_measured_mode_rule():
    pair = [SimpleNamespace(frequency_hz=103.3, whirl='forward'), SimpleNamespace(frequency_hz=114.2, whirl='backward'),
            {'frequency_hz': 300.0, 'whirl': 'forward'}]
    assert measured_mode(pair, 114.0, 'nearest') is pair[1]
    assert measured_mode(pair, 114.0, 'forward') is pair[0]
    assert measured_mode(pair, 104.0, 'backward') is pair[1]
    assert measured_mode(pair, 250.0, 'forward') is pair[2]          # mappings too (the campaign report's rows)
    assert measured_mode(pair[:1], 114.0, 'backward') is pair[0]     # none of that whirl: any
    assert MEASURED_MODES == ('nearest', 'forward', 'backward', 'vertical')
    with pytest.raises(ValueError, match='unknown measured-mode rule'):
        measured_mode(pair, 114.0, 'middle')
    with pytest.raises(ValueError, match='no mode'):
        measured_mode([], 114.0)


def test_vertical_rule_takes_the_lowest_vertically_polarised_mode_whatever_was_measured():
    """The vertical rule reads the orbits, not the measured number: the lowest mode
    with |v| >= |u|; none such: the most vertical; a mode without a shape: an error."""
    pair = [SimpleNamespace(frequency_hz=103.3, whirl='forward', vertical_ratio=0.15),
            SimpleNamespace(frequency_hz=114.2, whirl='backward', vertical_ratio=8.0),
            SimpleNamespace(frequency_hz=290.0, whirl='forward', vertical_ratio=3.0)]
    for measured in (100.0, 114.0, 290.0):
        assert measured_mode(pair, measured, 'vertical') is pair[1]
    flat = [SimpleNamespace(frequency_hz=f, whirl='forward', vertical_ratio=r) for f, r in ((100.0, 0.2), (120.0, 0.9))]
    assert measured_mode(flat, 100.0, 'vertical') is flat[1]
    with pytest.raises(ValueError, match='vertical_ratio'):
        measured_mode([{'frequency_hz': 100.0, 'whirl': 'forward'}], 100.0, 'vertical')


def test_the_rig_models_vertical_mode_is_the_vertically_fed_pairs():
    """On the shipped model with the vertical pair fed at 400 kPa, 4000 rpm, the
    vertical rule's mode has |v|/|u| well above 1 (the review measured 6-13) and is one
    of the first bending pair (below 200 Hz)."""
    from hgb_model.studies import base_inputs, build
    bearing, data, source = base_inputs(None, None)
    model, _ = build({}, bearing, data, source, (36, 12), None, 'vertical@400000')
    ms = model.modes(4000.0, 3)
    m = measured_mode(ms, 0.0, 'vertical')
    assert m.vertical_ratio > 3.0 and m.frequency_hz < 200.0
    other = min((q for q in ms if q is not m), key=lambda q: abs(q.frequency_hz - m.frequency_hz))
    assert other.vertical_ratio < 1.0


def test_broyden_jacobian_is_exact_on_a_linear_model_and_finds_a_known_minimum():
    A = np.array([[1.0, 2.0], [0.5, -1.0], [3.0, 0.2]])
    b = np.array([1.0, -2.0, 0.5])
    bj = BroydenJacobian(lambda x: A @ x - b)
    assert np.allclose(bj.jac(np.zeros(2)), A, rtol=1e-6)
    res = least_squares(bj.fun, np.zeros(2), jac=bj.jac)
    assert np.allclose(res.x, np.linalg.lstsq(A, b, rcond=None)[0], atol=1e-8)
    # Rosenbrock's residuals: the minimum at (1, 1), reached in fewer evaluations than with finite differences
    rosen = BroydenJacobian(lambda x: np.array([10 * (x[1] - x[0] ** 2), 1 - x[0]]))
    res = least_squares(rosen.fun, np.array([-1.2, 1.0]), jac=rosen.jac, xtol=1e-12, ftol=1e-12, gtol=1e-12)
    assert np.allclose(res.x, [1.0, 1.0], atol=1e-6)


def test_wilson_interval_and_a_measurements_region_in_closed_form():
    from hgb_model.studies import Measurement, measurement_effect, read_points, wilson
    assert wilson(15, 30) == pytest.approx((0.3315, 0.6685), abs=1e-4)       # the textbook Wilson interval
    assert wilson(0, 30)[1] == pytest.approx(0.1135, abs=1e-4)
    # a probability's interval wider than +-0.2 is a small sample: 8 of 16 is (0.28-0.72), 20 of 40 (0.35-0.65)
    from hgb_model.studies import probability, small_sample_warning, tail_warning
    assert probability(8, 16)['small_sample'] and not probability(20, 40)['small_sample']
    assert probability(0, 0)['small_sample'] and small_sample_warning('c', 0, 0) == 'c: no sample to judge it on'
    assert '16 samples, 95 % 0.28-0.72' in small_sample_warning('conclusion i', 8, 16)
    assert small_sample_warning('conclusion i', 20, 40) is None
    # a quantile with fewer than ten draws beyond it: 6 draws at 95 % (0.3 beyond), not 400 (20 beyond)
    assert '0.3 beyond it' in tail_warning('f', 0.95, 6) and tail_warning('f', 0.95, 400) is None
    points = read_points()
    rows = [{'chi_square': 10.0, 'x': float(i), 'same': 1.0, 'conclusion_i': i % 2 == 0, 'conclusion_ii': False,
             'conclusion_iii': True} for i in range(8)]
    exact = measurement_effect(Measurement('exact', ('x',), (1e-6,), (0.0,), ''), rows, points, 3, 40000.0)
    blind = measurement_effect(Measurement('blind', ('same',), (1.0,), (0.0,), ''), rows, points, 3, 40000.0)
    assert exact['region_left'] == pytest.approx(1 / 8) and blind['region_left'] == 1.0
    assert exact['decided']['i'] == 1.0 and blind['decided']['i'] == 0.0 == blind['decided_now']['i']
    assert blind['decided']['iii'] == 1.0


def test_measured_mode_is_an_option_of_the_commands_and_refuses_an_unknown_rule(capsys, tmp_path):
    from hgb_model.cli import main
    table = tmp_path / 'measured.csv'
    table.write_text('pressure_pa,speed_rpm,frequency_hz,damping_factor\n400000,2000,111.9,0.12\n'
                     '600000,2000,128.4,0.03\n800500,2000,136.6,0.02\n')
    assert main(['calibrate', '--table', str(table), '--reference', 'paper-mre']) == 2
    assert 'no mre_frequency_hz column' in capsys.readouterr().err
    assert main(['calibrate', '--measured-mode', 'middle']) == 2
    assert 'middle' in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        main(['report', '--help'])
    assert exc.value.code == 0 and '--measured-mode' in capsys.readouterr().out
