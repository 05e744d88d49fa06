"""The feed as the rig has it: the pocket volume between restrictor and film, the
impedance at complex frequency, the exact complex-s rotor modes, the paper feed
law's negative resistance.  References: the nonlinear time integration (no
linearisation, no frequency domain), the steady state (a pocket stores, it does
not flow), the eigenvalue problem itself, the literature's pneumatic-hammer trend."""
import numpy as np
import pytest

from hgb_model.film import Bearing, BearingModel, feed_pressures
from hgb_model.rotor import rig_system

RIG = Bearing.from_file()
GRID = (24, 8)          # the time integration and Z(s) share the discretisation: coarse is enough


def _transient_vs_impedance(bearing, feed, s, j, amp=0.002, periods=5, steps=160):
    m = BearingModel(bearing, GRID)
    op = m.operating_point(4000.0, feed, ())
    rey = m.reynolds(4000.0, feed)
    e0 = op.solution.eps
    u = np.zeros(2)
    u[j] = amp
    w = s.imag
    dt = 2 * np.pi / w / steps
    T, F = rey.transient(lambda t: e0 + u * np.exp(s.real * t) * np.cos(w * t), periods * 2 * np.pi / w, dt,
                         op.solution)
    Z = rey.impedance(op.solution, [s])[0]
    # linear response to e = Re(a e^{st}): f = -Re(Z a e^{st}) (a in metres)
    F_lin = -np.real(np.outer(np.exp(s * T), Z[:, j] * amp * bearing.clearance))
    last = T > (periods - 1) * 2 * np.pi / w                  # the film's own transient has died out
    dF = F[last] - op.solution.force
    return np.max(np.abs(dF - F_lin[last])) / np.max(np.abs(F_lin[last]))


@pytest.mark.parametrize('zeta', [0.0, 0.1])
def test_impedance_with_pocket_equals_time_integration(zeta):
    """Z(s) with a 10 mm^3 pocket per orifice, at s = 2 pi 150 Hz (-zeta + i): the
    nonlinear MRE integrated in time (pocket included) for the journal moving as
    Re(a e^{st}) gives the same force to within 2% over the fifth period."""
    b = RIG.with_orifices(pocket_volume=1e-8)
    w = 2 * np.pi * 150.0
    s = complex(-zeta * w, w)
    err = _transient_vs_impedance(b, feed_pressures(b, 'e'), s, j=1)
    assert err < 0.02, err


def test_impedance_at_a_real_s_equals_time_integration():
    """Z(s) at a real s (growth without oscillation: where a real root, a divergence, would
    be sought; docs/closed_loop.md) with 0.5 cm^3 closed behind each unfed orifice
    (strategy a): the nonlinear MRE integrated in time for the journal moving as
    e0 + a exp(sigma t), sigma = 1000 1/s, gives -Z(sigma) a exp(sigma t) within 2 % over
    the last quarter of eight time constants (the start's own transient has died out)."""
    b = RIG.with_orifices(dead_volume=5e-7)
    m = BearingModel(b, GRID)
    feed = feed_pressures(b, 'a')
    op = m.operating_point(2000.0, feed, ())
    rey = m.reynolds(2000.0, feed)
    sigma, j = 1000.0, 1
    t_end = 8.0 / sigma
    a0 = 2e-3 * np.exp(-8.0)                    # 2e-3 of the clearance at the end
    u = np.zeros(2)
    u[j] = a0
    e0 = op.solution.eps
    T, F = rey.transient(lambda t: e0 + u * np.exp(sigma * t), t_end, t_end / 800, op.solution)
    Z = rey.impedance(op.solution, [complex(sigma, 0.0)])[0]
    assert np.abs(Z.imag).max() < 1e-9 * np.abs(Z).max()                  # real at a real s
    F_lin = -np.outer(a0 * np.exp(sigma * T), Z[:, j].real * b.clearance)
    last = T > 0.75 * t_end
    err = np.max(np.abs(F[last] - op.solution.force - F_lin[last])) / np.max(np.abs(F_lin[last]))
    assert err < 0.02, err


def test_pocket_changes_nothing_at_steady_state():
    feed = feed_pressures(RIG, 'e')
    ops = [BearingModel(RIG.with_orifices(pocket_volume=v), GRID).operating_point(4000.0, feed, (0.0,))
           for v in (0.0, 2e-8)]
    assert np.allclose(ops[0].eccentricity, ops[1].eccentricity, rtol=1e-9, atol=1e-15)
    assert np.allclose(ops[0].coefficients[0].K, ops[1].coefficients[0].K, rtol=1e-9)
    # the pocket adds storage, hence damping at w -> 0 changes, stiffness does not
    assert not np.allclose(ops[0].coefficients[0].D, ops[1].coefficients[0].D, rtol=1e-3)


def test_pneumatic_hammer_lowers_direct_damping_more_at_higher_supply():
    """The literature's trend (docs/fidelity.md): the pocket lowers the direct damping
    of the fed direction, the more so the higher the supply pressure."""
    drop = {}
    for level in (400e3, 800.5e3):
        feed = feed_pressures(RIG, f'vertical@{level}')
        D = [BearingModel(RIG.with_orifices(pocket_volume=v), GRID).operating_point(4000.0, feed, (130.0,))
             .coefficients[0].D[1, 1] for v in (0.0, 1e-8)]
        drop[level] = 1 - D[1] / D[0]
    assert 0 < drop[400e3] < drop[800.5e3], drop


def test_impedance_on_the_imaginary_axis_is_k_plus_i_omega_d():
    m = BearingModel(RIG, GRID)
    feed = feed_pressures(RIG, 'b')
    c = m.operating_point(6000.0, feed, (120.0,)).coefficients[0]
    Z = m.impedance(6000.0, feed, [2j * np.pi * 120.0])[0]
    assert np.allclose(Z, c.K + 2j * np.pi * 120.0 * c.D, rtol=1e-10, atol=1e-6 * np.abs(Z).max())


@pytest.fixture(scope='module')
def rig_c():
    return rig_system(strategy='c', grid=(36, 12), reduction=12)


def test_complex_s_modes_are_eigenvalues_of_the_system_at_their_own_s(rig_c):
    model, gas = rig_c
    for m in model.modes(4000.0, 3):
        lam = m.eigenvalue
        M, C, K = model.system_at(4000.0, lam)
        # the bearing term there is the film's own Z(lambda)
        assert np.allclose(gas.impedance(4000.0, lam), gas.model.impedance(4000.0, gas.feed, [lam], gas.load)[0])
        # and lambda solves det(M l^2 + C l + K) = 0: smallest singular value ~ 0
        sv = np.linalg.svd(M * lam ** 2 + C * lam + K, compute_uv=False)
        assert sv[-1] < 1e-6 * sv[0], (lam, sv[-1] / sv[0])


@pytest.mark.parametrize('strategy, light', [('c', 0), ('e', 1)])
def test_complex_s_agrees_with_the_real_frequency_iteration_at_small_damping(strategy, light):
    """The real-frequency iteration is exact at Re lambda = 0 only: the two agree to
    O(zeta) (to 1e-3 below zeta = 0.03) and part at larger damping.  Strategy e has
    one lightly damped mode (the close agreement is checked on it), c none (there
    the two must part, by more than the 1e-3 of a light mode)."""
    model, _ = rig_system(strategy=strategy, grid=(36, 12), reduction=12)
    exact = model.modes(4000.0, 3)
    real = model.modes(4000.0, 3, complex_s=False)
    small, rels = 0, []
    for a, b in zip(exact, real):
        z = a.damping_factor
        rel = abs(a.eigenvalue - b.eigenvalue) / abs(a.eigenvalue)
        rels.append(rel)
        print(f'{strategy}: zeta {z:.3f}: complex-s vs real-frequency eigenvalue differ by {rel:.2e}')
        assert rel < max(1e-3, 0.3 * z), (a, b)
        small += z < 0.03
        if z < 0.03:
            assert rel < 1e-3, (a, b)
    assert small == light                               # the modes the docstring says each strategy has
    assert max(rels) > 1e-3                             # and at larger damping the two part


def test_synchronous_coefficients_are_those_at_the_spin_frequency():
    model, gas = rig_system(strategy='e', grid=(36, 12), reduction=12, coefficients='synchronous')
    K, D = gas(6000.0, 333.0)
    c = gas.model.operating_point(6000.0, gas.feed, (100.0,), gas.load).coefficients[0]     # 6000 rpm = 100 Hz
    assert np.allclose(K, c.K) and np.allclose(D, c.D)


def test_paper_feed_law_warns_where_its_resistance_is_negative():
    # a long pipe puts the orifice near ambient, below P_s / 2, where dS/dP > 0
    long_pipe = RIG.with_orifices(feed_length=5000.0)
    op = BearingModel(long_pipe, GRID, 'paper').operating_point(4000.0, feed_pressures(RIG, 'd'))
    assert op.warnings and 'negative feed resistance' in op.warnings[0]
    short = RIG.with_orifices(feed_length=1.0)
    assert BearingModel(short, GRID, 'paper').operating_point(4000.0, feed_pressures(RIG, 'd')).warnings == []
    assert BearingModel(long_pipe, GRID, 'compressible').operating_point(
        4000.0, feed_pressures(RIG, 'd')).warnings == []


# -- a throttle in series with the curtain (Orifice.throttle_area) --------------------------

def _throttled(area, cd=0.9):
    from hgb_model.film import make_feed
    b = Bearing.from_file(None).with_(discharge_coefficient=cd).with_orifices(throttle_area=area)
    return make_feed('orifice', b, b.orifices[0]), b


@pytest.mark.parametrize('P, Ps', [(2.0, 8.0), (5.5, 6.0), (3.9, 4.0), (4.2, 4.0), (1.2, 7.9)])
def test_throttled_feed_derivatives_match_finite_differences(P, Ps):
    f, _ = _throttled(4e-7)
    H = np.array([0.8, 1.0, 1.3])
    P = np.full(3, P)
    s, dP, dH = f.flow(P, H, Ps)
    e = 1e-6
    fd_P = (f.flow(P + e, H, Ps)[0] - f.flow(P - e, H, Ps)[0]) / (2 * e)
    fd_H = (f.flow(P, H + e, Ps)[0] - f.flow(P, H - e, Ps)[0]) / (2 * e)
    assert dP == pytest.approx(fd_P, rel=1e-5, abs=1e-8 * np.abs(s).max())   # 0 where the curtain chokes
    assert dH == pytest.approx(fd_H, rel=1e-5, abs=1e-8 * np.abs(s).max())


def test_throttled_feed_limits():
    """A throttle far wider than the curtain changes nothing; a narrow one chokes,
    and then passes its own ideal choked flow A_t p_s sqrt(k / (R T)) (2/(k+1))^((k+1)/(2(k-1)))."""
    P, H, Ps = np.array([2.0]), np.array([1.0]), 8.0
    plain, b = _throttled(0.0)
    wide, _ = _throttled(1e-2)
    assert wide.flow(P, H, Ps)[0] == pytest.approx(plain.flow(P, H, Ps)[0], rel=1e-6)
    At = 1e-9
    narrow, _ = _throttled(At)
    k, RT, pa = b.heat_capacity_ratio, b.gas_constant * b.temperature, b.ambient_pressure
    choked = At * Ps * pa * np.sqrt(k / RT) * (2 / (k + 1)) ** ((k + 1) / (2 * (k - 1)))
    assert narrow.flow(P, H, Ps)[0] / narrow.mass_to_s == pytest.approx([choked], rel=1e-6)


def test_a_narrower_throttle_passes_less():
    """In series, the throttle takes part of the drop: the film's pressure at the
    orifice falls, and the flow with it, monotonically as the throttle narrows."""
    P, H, Ps = np.array([1.5]), np.array([1.0]), 8.0
    flows = [(_throttled(a)[0]).flow(P, H, Ps)[0][0] for a in (1e-5, 1e-6, 3e-7, 1e-7)]
    assert all(x > y > 0 for x, y in zip(flows, flows[1:]))


def test_regression_guard_the_shipped_files_still_fit_tables_3_4():
    """A regression guard, not a verification: the shipped files were fitted to these
    very tables (docs/fidelity.md), so this only says that no change of the code has
    moved the model away from its fit.  The curtain at the k-epsilon CFD's C_d 0.70 behind the
    fitted pin throttle, its pocket between the two, against the paper's measured
    frequencies and damping factors (vertical pair, 400-800.5 kPa, 2000-6000 rpm),
    the model mode nearest each."""
    from hgb_model.studies import base_inputs, predict, read_points
    bearing, rotor, source = base_inputs(None, None)
    assert bearing.discharge_coefficient == 0.70 and bearing.orifices[0].throttle_area > 0
    points = read_points()
    pred = predict(points, {}, bearing, rotor, source, (48, 16), None, 'vertical')
    f_err = np.mean([abs(q[0] / p['frequency_hz'] - 1) for p, q in zip(points, pred)])
    z_err = np.mean([abs(q[1] - p['damping_factor']) for p, q in zip(points, pred)])
    print(f'Tables 3-4: mean frequency error {f_err:.2%}, mean |dzeta| {z_err:.4f}')
    assert f_err < 0.015 and z_err < 0.01                  # the targets: 0.03 and 0.02

# -- the pocket between throttle and curtain (hgb_model.film.pockets) ----------------------------

def _node_bearing(area=6.32e-8, V=5e-9, cd=0.9):
    return RIG.with_(discharge_coefficient=cd).with_orifices(throttle_area=area, pocket_volume=V)


def test_throttle_node_jacobian_matches_finite_differences():
    b = _node_bearing()
    feed = feed_pressures(b, 'e')
    m = BearingModel(b, GRID)
    rey = m.reynolds(4000.0, feed)
    assert rey.N == rey.g.n + 2                       # one node per fed, throttled orifice
    x = m.operating_point(4000.0, feed, ()).solution.state.copy()
    eps = np.array([0.05, -0.2])
    x[rey.g.n:] *= 0.97                                # off the equilibrium: the node's rows are not zero
    R, J, dRe, *_ = rey.assemble(x, eps)
    J = J.toarray()
    e = 1e-7
    for j in list(range(0, rey.g.n, 17)) + [rey.g.n, rey.g.n + 1]:
        d = np.zeros_like(x)
        d[j] = e
        fd = (rey.assemble(x + d, eps, False)[0] - rey.assemble(x - d, eps, False)[0]) / (2 * e)
        assert np.allclose(J[:, j], fd, rtol=1e-5, atol=1e-6 * np.abs(J).max()), j
    for j in range(2):
        d = np.zeros(2)
        d[j] = e
        fd = (rey.assemble(x, eps + d, False)[0] - rey.assemble(x, eps - d, False)[0]) / (2 * e)
        assert np.allclose(dRe[:, j], fd, rtol=1e-5, atol=1e-6 * np.abs(dRe).max()), j


def test_throttle_node_conserves_mass_and_sits_between_feed_and_film():
    b = _node_bearing()
    feed = feed_pressures(b, 'e')
    op = BearingModel(b, GRID).operating_point(4000.0, feed, ())
    sol = op.solution
    assert sol.converged
    assert np.sum(sol.mass_flow_injected) == pytest.approx(sol.mass_flow_out, rel=1e-8)
    rey = BearingModel(b, GRID).reynolds(4000.0, feed)
    for k in (1, 3):
        cells, w = rey.g.weights[k]
        film = float(w @ sol.P[cells]) * b.ambient_pressure
        assert film < sol.pocket_pressure[k] < feed[k]
    # the unfed orifices keep the film's pressure over their cells
    cells, w = rey.g.weights[0]
    assert sol.pocket_pressure[0] == pytest.approx(float(w @ sol.P[cells]) * b.ambient_pressure)


def test_throttle_node_pocket_changes_nothing_at_steady_state():
    feed = feed_pressures(RIG, 'e')
    ops = [BearingModel(_node_bearing(V=v), GRID).operating_point(4000.0, feed, (0.0, 150.0)) for v in (0.0, 2e-8)]
    assert np.allclose(ops[0].eccentricity, ops[1].eccentricity, rtol=1e-9, atol=1e-15)
    assert np.allclose(ops[0].coefficients[0].K, ops[1].coefficients[0].K, rtol=1e-9)
    assert not np.allclose(ops[0].coefficients[1].D, ops[1].coefficients[1].D, rtol=1e-3)


@pytest.mark.parametrize('zeta', [0.0, 0.1])
def test_throttle_node_impedance_equals_time_integration(zeta):
    """Z(s) with 5 mm^3 between throttle and curtain against the nonlinear MRE with
    the node's balance integrated in time, as for the open pocket above."""
    b = _node_bearing()
    w = 2 * np.pi * 150.0
    err = _transient_vs_impedance(b, feed_pressures(b, 'e'), complex(-zeta * w, w), j=1)
    assert err < 0.02, err


def test_a_wide_throttle_pins_the_pocket_to_the_supply():
    """Throttle 1e4 times the curtain: the pocket sits at the feed pressure, stores
    nothing that moves, and the bearing is the curtain alone fed at P_s."""
    feed = feed_pressures(RIG, 'e')
    s = [2j * np.pi * 150.0]
    from dataclasses import replace
    bare = _node_bearing(area=0.0, V=0.0)
    wide = _node_bearing(area=1e-4, V=0.0)
    wide = wide.with_(orifices=tuple(replace(o, pocket_volume=2e-8) if feed[k] > RIG.ambient_pressure else o
                                     for k, o in enumerate(wide.orifices)))      # the fed ones' pockets only
    bare, wide = BearingModel(bare, GRID), BearingModel(wide, GRID)
    assert wide.operating_point(4000.0, feed, ()).pocket_pressure[1] == pytest.approx(feed[1], rel=1e-4)
    Z0, Zw = bare.impedance(4000.0, feed, s)[0], wide.impedance(4000.0, feed, s)[0]
    assert np.allclose(Zw, Z0, rtol=2e-3, atol=2e-3 * np.abs(Z0).max()), (Zw, Z0)


def test_reduced_film_matches_the_full_impedance_and_its_slope():
    """The Galerkin-reduced film (expansion at 0, 1000, 2000 Hz) against the full
    sparse solve: equal at the expansion points, the slope dZ/ds there equal to the
    full model's central difference, and close between them, with pockets
    (strategy c, where the pockets' lag makes Z vary most)."""
    bm = BearingModel(Bearing.from_file(None), (48, 16))
    feed = feed_pressures(bm.bearing, 'c')
    rom = bm.reduced_impedance(20000.0, feed, (0.0, 1000.0, 2000.0))
    full = lambda s: bm.impedance(20000.0, feed, (s,))[0]             # noqa: E731
    for f in (0.0, 1000.0, 2000.0):
        s, h = 2j * np.pi * f, 2 * np.pi * 1e-2
        Z = full(s)
        assert np.abs(rom(s) - Z).max() < 1e-9 * np.abs(Z).max()
        slope = (full(s + 1j * h) - full(s - 1j * h)) / (2j * h)
        slope_r = (rom(s + 1j * h) - rom(s - 1j * h)) / (2j * h)
        assert np.abs(slope_r - slope).max() < 1e-6 * np.abs(slope).max()
    worst = max(np.abs(rom(2j * np.pi * f) - full(2j * np.pi * f)).max() / np.abs(full(2j * np.pi * f)).max()
                for f in (90.0, 333.0, 700.0, 1234.0, 1800.0))
    assert worst < 1e-4
    K, D = rom.coefficients(0.0)
    Kf = bm.operating_point(20000.0, feed, (0.0,)).coefficients[0]
    assert np.allclose(K, Kf.K, rtol=1e-9, atol=1e-9 * np.abs(Kf.K).max())
    assert np.allclose(D, Kf.D, rtol=1e-7, atol=1e-7 * np.abs(Kf.D).max())
