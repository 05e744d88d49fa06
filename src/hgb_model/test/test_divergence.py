"""The real-root check (hgb_model.divergence): on bearings that are springs, against
the quadratic eigenproblem's own real eigenvalues (scipy's dense eig of the first-order
form, a path that shares nothing with the sweep over real s); on the film, the shipped
rotor has none and a negative ball-bearing spring has them; the command reports them."""
import copy
import json

import numpy as np
import pytest
import scipy.linalg

from hgb_model.cli import main
from hgb_model.divergence import REAL_S, real_roots
from hgb_model.rotor import Rotor, RotorModel, load_yaml, max_real_part, rig_system


def _springs(ball: float, journal: float = 1e7):
    """The shipped rotor with both bearings springs (N/m): the ball bearing ``ball``, the
    journal ``journal``, their dampings as shipped (the journal's 802 N s/m too)."""
    data, source = load_yaml(None, 'rig_rotor.yaml')
    data = copy.deepcopy(data)
    for b in data['bearings']:
        if b.get('type') == 'gas':
            b.clear()
            b.update(node=7, kxx=journal, kxy=0.0, kyx=0.0, kyy=journal, cxx=802.0, cxy=0.0, cyx=0.0, cyy=802.0)
        else:
            b['kxx'] = b['kyy'] = ball
    return RotorModel(Rotor.from_dict(data, source), reduction=12)


def _first_order_roots(model, speed_rpm: float) -> np.ndarray:
    """The roots of M s^2 + C s + K (bearings that are springs: no s in them) by scipy's
    dense eig of the first-order form."""
    M, C, K = (np.real(m) for m in model.system_at(speed_rpm, 0j))
    n = M.shape[0]
    return scipy.linalg.eigvals(np.block([[np.zeros((n, n)), np.eye(n)],
                                          [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]]))


@pytest.mark.parametrize('ball', [-3e7, -1e8])
def test_a_real_root_lies_between_the_last_s_flagged_and_the_next(ball):
    """A negative ball-bearing spring stronger than the shaft, not spinning: a real root
    s* > 0 of M s^2 + C s + K.  The sweep's last flagged s is the grid point just below
    s*; the threshold search, which examines the oscillating modes, sees none of it."""
    model = _springs(ball)
    lam = _first_order_roots(model, 0.0)
    s_star = max(v.real for v in lam if abs(v.imag) <= 1e-9 * abs(v) and v.real > 0)
    assert REAL_S[1] < s_star < REAL_S[-1]                      # inside the grid: the test can tell
    r = real_roots(model, 0.0)
    assert r.count == 2                                          # x and y
    nxt = REAL_S[np.searchsorted(REAL_S, r.largest_s, side='right')]
    assert r.largest_s < s_star <= nxt, (r, s_star, nxt)
    assert max_real_part(model, 0.0)[0] < 0


def test_spinning_the_divergence_is_a_slow_pair_the_search_sees_and_the_sweep_still_flags():
    """At 4000 rpm the gyroscopic coupling turns the real pair into 5866 +- 0.64j 1/s (a
    0.1 Hz mode): the search's largest real part is that pair's; the sweep still flags
    the negative eigenvalues of A(s) at small s."""
    model = _springs(-3e7)
    lam = _first_order_roots(model, 4000.0)
    top = max(lam, key=lambda v: v.real)
    assert top.real > 1000 and 0 < abs(top.imag) < 0.01 * top.real
    assert max_real_part(model, 4000.0)[0] == pytest.approx(top.real, rel=1e-6)
    assert real_roots(model, 4000.0).count == 2


def test_a_positive_spring_rotor_has_no_real_root():
    assert real_roots(_springs(3.34e6), 4000.0) == (0, None)


def test_the_shipped_rotor_on_its_film_has_none_and_a_negative_ball_spring_diverges():
    """Strategy e at 10000 rpm, where the film is weakest (docs/closed_loop.md): the shipped
    files have no real root; with the ball bearing a spring of -2e7 N/m, x and y diverge."""
    model, _ = rig_system(None, strategy='e', reduction=12)
    assert real_roots(model, 10000.0).count == 0
    data, source = load_yaml(None, 'rig_rotor.yaml')
    data = copy.deepcopy(data)
    for b in data['bearings']:
        if b.get('type') != 'gas':
            b['kxx'] = b['kyy'] = -2e7
    control, _ = rig_system(None, strategy='e', reduction=12, rotor_data=data)
    assert real_roots(control, 10000.0).count == 2


def test_stability_real_roots_reports_the_speeds_it_checked(capsys):
    assert main(['stability', '--strategy', 'b', '--speeds', '2000:6000:250', '--scan', '3', '--grid', '36x12',
                 '--real-roots', '--json']) == 0
    out = json.loads(capsys.readouterr().out)
    r = out['real_roots']
    assert out['threshold_speed_rpm'] is None and r['first_speed_rpm'] is None
    assert r['speeds_rpm'][0] == 2000.0 and r['speeds_rpm'][-1] == 6000.0 and r['count'] == [0] * len(r['speeds_rpm'])
    assert r['s_range'] == [0.0, REAL_S[-1]]
