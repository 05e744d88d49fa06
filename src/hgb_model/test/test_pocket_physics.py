"""The feed volumes' physics the conclusions study varies: the dead volume at an
orifice that is not fed, the closed volumes' polytropic index, the throttled
pocket's energy balance in time, the pocket's pressure on
its bore in the journal force.  References: the lumped capacitance on the orifice
node in closed form (Sherman-Morrison from the volume-free film), the finite
differences of the static force, the nonlinear time integration."""
from dataclasses import replace

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from test_feed_dynamics import _transient_vs_impedance

from hgb_model.film import Bearing, BearingError, BearingModel, feed_pressures

RIG = Bearing.from_file()
GRID = (24, 8)
UNFED = 101325.0
FEED = [UNFED, 600e3, UNFED, UNFED]        # orifice 2 fed, 1, 3, 4 not
S = complex(-0.1, 1.0) * 2 * np.pi * 140.0


def _bare():
    """No throttle, no volumes (the curtain at the earlier fit's C_d, which carries the
    rotor on one orifice): the volume-free film the closed form starts from."""
    return RIG.with_(discharge_coefficient=0.1923, pocket_polytropic_index=1.0).with_orifices(
        pocket_volume=0.0, throttle_area=0.0, dead_volume=0.0)


def _closed_form(bare, k, V_eff):
    """Z(s) of the bare film with a capacitance V_eff / (R_g T) on orifice k's node
    p_k = w . p: Z_V = Z_0 + (p_a R^2 / C) alpha (w^T P_0) / (1 + alpha g) F A_0^-1 w,
    alpha = s sigma V_eff / (R^2 C), g = w^T A_0^-1 w."""
    m0 = BearingModel(bare, GRID)
    op = m0.operating_point(4000.0, FEED, ())
    rey = m0.reynolds(4000.0, FEED)
    P0, J, dRe, H0, G, Fm, _ = rey._first_order(op.solution)
    lu = spla.splu((J + sp.diags(S * rey.sigma * rey.area * H0)).tocsc())
    Pj = lu.solve((-(dRe + S * rey.sigma * G)).astype(complex))
    wv = _node(rey, k)
    x = lu.solve(wv.astype(complex))
    alpha = S * rey.sigma * V_eff / (bare.radius ** 2 * bare.clearance)
    scale = rey.force_scale / bare.clearance
    return -(Fm @ Pj) * scale + scale * np.outer(Fm @ x, alpha * (wv @ Pj) / (1 + alpha * (wv @ x)))


def _node(rey, k):
    """Orifice k's node weights w over the film's cells (p_k = w . p)."""
    cells, w = rey.g.weights[k]
    wv = np.zeros(rey.g.n)
    wv[cells] = w
    return wv


def _with(bare, k, **changes):
    orifices = list(bare.orifices)
    orifices[k] = replace(orifices[k], **changes)
    return bare.with_(orifices=tuple(orifices))


def _Z(bearing):
    return BearingModel(bearing, GRID).impedance(4000.0, FEED, [S])[0]


def _close(a, b, rtol=1e-8):
    return np.allclose(a, b, rtol=rtol, atol=rtol * np.abs(b).max())


def test_pocket_is_a_lumped_capacitance_on_the_orifice_node():
    """The lumped-parameter model of a pocket: a capacitance C = V / (R_g T) on the
    orifice's pressure node p_k = w . p.  With one pocket, Sherman-Morrison gives the
    pocket's effect in closed form from the pocket-free film alone (:func:`_closed_form`):
    the orifice pressure lags as dp_V = dp_0 / (1 + s tau), tau = sigma V' g(s),
    g = w^T A_0^-1 w the film's driving-point compliance at the node.  The pocket open
    to the film: no throttle (the node's own pocket is test_feed_dynamics')."""
    bare = _bare()
    V = 8e-9
    with_pocket = _with(bare, 1, pocket_volume=V)               # one pocket, at the fed orifice
    m0, mV = BearingModel(bare, GRID), BearingModel(with_pocket, GRID)
    op = m0.operating_point(4000.0, FEED, ())
    assert np.allclose(mV.operating_point(4000.0, FEED, ()).eccentricity, op.eccentricity, rtol=1e-9)
    Z_closed = _closed_form(bare, 1, V)
    Z_model = _Z(with_pocket)
    assert np.allclose(Z_model, Z_closed, rtol=1e-8, atol=1e-8 * np.abs(Z_closed).max()), (Z_model, Z_closed)
    # the node's time constant at low frequency: V / (R_g T) over its driving-point conductance
    rey = m0.reynolds(4000.0, FEED)
    J = rey._first_order(op.solution)[1]
    wv = _node(rey, 1)
    tau = rey.sigma * V / (RIG.radius ** 2 * RIG.clearance) * (wv @ spla.splu(J.tocsc()).solve(wv))
    print(f'pocket {V * 1e9:.0f} mm^3 at 600 kPa: lumped time constant {tau * 1e3:.3f} ms')
    assert 0 < tau < 0.1


def test_dead_volume_is_a_capacitance_on_the_unfed_orifice_and_the_pocket_is_not():
    """An unfed orifice's dead volume V stores V / (R_g T) dp_k/dt at its node, in
    closed form; its pocket volume (the fed arrangement) stores nothing there, and a
    fed orifice's dead volume nothing either."""
    bare = _bare()
    V = 2e-7                                              # 0.2 cm^3 of plugged line
    Z_dead = _Z(_with(bare, 0, dead_volume=V))
    assert _close(Z_dead, _closed_form(bare, 0, V)), Z_dead
    Z0 = _Z(bare)
    assert not _close(Z_dead, Z0, 1e-3)
    assert _close(_Z(_with(bare, 0, pocket_volume=V)), Z0, 1e-10)     # unfed: its pocket is not there
    assert _close(_Z(_with(bare, 1, dead_volume=V)), Z0, 1e-10)       # fed: its dead volume is not there


@pytest.mark.parametrize('n', [1.0, 1.2, 1.4])
def test_polytropic_index_stores_v_over_n(n):
    """p / rho^n constant: a volume V stores V / (n R_g T) dp/dt.  The fed pocket and
    the dead volume against the closed form with V / n."""
    bare = _bare()
    V = 8e-9
    polytropic = bare.with_(pocket_polytropic_index=n)
    assert _close(_Z(_with(polytropic, 1, pocket_volume=V)), _closed_form(bare, 1, V / n))
    assert _close(_Z(_with(polytropic, 2, dead_volume=25 * V)), _closed_form(bare, 2, 25 * V / n))


def test_throttled_pocket_energy_balance_in_time():
    """The throttle node's pocket with its temperature state (hgb_model.film.pockets):
    Z(s) against the nonlinear MRE integrated in time with the pocket's nonlinear mass
    and energy balances, within 2 % over the fifth period; the polytropic index is the
    closed volumes' only: with every orifice fed (b) it changes nothing, with two unfed
    (e) their pockets take it and Z moves."""
    b = RIG.with_orifices(pocket_volume=7e-9)
    w = 2 * np.pi * 150.0
    assert _transient_vs_impedance(b, feed_pressures(b, 'e'), complex(-0.05 * w, w), j=1) < 0.02
    s = [complex(-0.05 * w, w)]
    iso = b.with_(pocket_polytropic_index=1.0)
    for strategy, same in (('b', True), ('e', False)):
        Z = BearingModel(b, GRID).impedance(4000.0, feed_pressures(b, strategy), s)[0]
        assert _close(Z, BearingModel(iso, GRID).impedance(4000.0, feed_pressures(iso, strategy), s)[0]) == same, strategy


def test_polytropic_index_outside_isothermal_to_adiabatic_is_refused():
    for n in (0.9, 1.5):
        with pytest.raises(BearingError, match='pocket_polytropic_index'):
            RIG.with_(pocket_polytropic_index=n)


@pytest.mark.parametrize('spec', ['vertical@400000', 'e'])
def test_pocket_pressure_on_its_bore_in_the_force_and_its_stiffness(spec):
    """Each throttled pocket's pressure acts on its bore, pi d^2 / 4, in place of the
    film's: the static force differs from the film's integral by
    -(p_m - w.p) A (cos theta_k, sin theta_k) summed over the fed orifices, a few
    tenths of a newton a bore; and the stiffness K(0) of the perturbation (which
    carries the term's linearisation) equals the finite differences of the static
    force at fixed journal positions (each solving its own pocket pressures)."""
    m = BearingModel(RIG, GRID)
    feed = feed_pressures(RIG, spec)
    op = m.operating_point(4000.0, feed, (0.0,))
    rey = m.reynolds(4000.0, feed)
    x = op.solution.state
    n = rey.g.n
    q = (x[:n] - 1) * rey.area
    film = -np.array([q @ rey.cos, q @ rey.sin]) * rey.force_scale
    bore = np.zeros(2)
    per_bore = []
    for k, (cells, w) in enumerate(rey.g.weights):
        if feed[k] <= RIG.ambient_pressure:
            continue
        o = RIG.orifices[k]
        dp = op.pocket_pressure[k] - float(w @ x[cells]) * RIG.ambient_pressure
        th = np.deg2rad(o.angle_deg)
        f = -dp * np.pi * o.diameter ** 2 / 4 * np.array([np.cos(th), np.sin(th)])
        bore += f
        per_bore.append(np.hypot(*f))
    assert op.solution.force == pytest.approx(film + bore, abs=1e-9)
    assert all(0.02 < f < 1.0 for f in per_bore), per_bore
    e0 = op.solution.eps * RIG.clearance
    d = 1e-3 * RIG.clearance
    for j in range(2):
        de = np.zeros(2)
        de[j] = d
        Fp = m.operating_point(4000.0, feed, (), eccentricity=e0 + de).force
        Fn = m.operating_point(4000.0, feed, (), eccentricity=e0 - de).force
        K_fd = -(Fp - Fn) / (2 * d)
        K = op.coefficients[0].K[:, j]
        assert K_fd == pytest.approx(K, rel=1e-4, abs=1e-4 * np.abs(op.coefficients[0].K).max()), (j, K_fd, K)
