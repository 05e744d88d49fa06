"""The MRE gas bearing model against independent references: closed-form limits
of the plain aerodynamic bearing, grid convergence, finite differences of the
static force, a time integration of the nonlinear equation, mass conservation,
symmetry, and the textbook flow laws of the feed models."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from hgb_model.film import (
    PAPER_LOAD,
    Bearing,
    BearingError,
    BearingModel,
    Grid,
    Orifice,
    OrificeFeed,
    Reynolds,
    feed_pressures,
)

RIG = Bearing.from_file()
#: the rig with a feed pipe in each orifice, for the pipe laws (paper, compressible)
PIPE = RIG.with_orifices(feed_length=300.0)


def plain(l_over_d: float, clearance=10e-6, radius=0.02) -> Bearing:
    return Bearing(radius=radius, length=2 * radius * l_over_d, clearance=clearance, viscosity=1.8e-5,
                   ambient_pressure=1e5, supply_pressure=1e5)


def load_and_attitude(b: Bearing, Lam: float, eps: float, grid):
    rpm = Lam / b.bearing_number_per_rad_s * 30 / np.pi
    op = BearingModel(b, grid).operating_point(rpm, eccentricity=(0.0, -eps * b.clearance), whirl_hz=())
    W = np.hypot(*op.force) / (b.ambient_pressure * b.length * 2 * b.radius)
    return W, op.attitude_angle_deg


def extrapolate_in_d_over_l(values, ratios):
    """End effects fall as D/L: first-order Richardson from the two longest bearings."""
    (v1, v2), (r1, r2) = values[-2:], ratios[-2:]
    return v2 + (v2 - v1) * r1 / (r2 - r1) if r2 == 2 * r1 else None


def test_long_bearing_small_eccentricity_limit():
    Lam, eps = 1.0, 0.05
    ratios = [4, 8, 16]
    res = [load_and_attitude(plain(r), Lam, eps, (48, 8 * r)) for r in ratios]
    W = [w for w, _ in res]
    att = [a for _, a in res]
    W_ref = np.pi / 2 * eps * Lam / np.sqrt(1 + Lam ** 2)
    att_ref = np.rad2deg(np.arctan(1 / Lam))
    errors = [abs(w / W_ref - 1) for w in W]
    assert errors[0] > errors[1] > errors[2], errors           # approached as L/D grows
    assert abs(extrapolate_in_d_over_l(W, ratios) / W_ref - 1) < 0.01
    assert abs(extrapolate_in_d_over_l(att, ratios) - att_ref) < 0.5


def test_incompressible_sommerfeld_limit():
    Lam, eps = 1e-3, 0.5
    ratios = [4, 8, 16]
    res = [load_and_attitude(plain(r), Lam, eps, (48, 8 * r)) for r in ratios]
    W = [w for w, _ in res]
    W_ref = np.pi * Lam * eps / ((2 + eps ** 2) * np.sqrt(1 - eps ** 2))
    assert abs(extrapolate_in_d_over_l(W, ratios) / W_ref - 1) < 0.01
    assert all(abs(a - 90.0) < 0.2 for _, a in res)              # full Sommerfeld: 90 deg


def _forces_on_refined_grids(strategy, eps, levels=(1, 2, 4)):
    F = []
    for n in levels:
        m = BearingModel(RIG, (72 * n, 24 * n))
        op = m.operating_point(10000, strategy=strategy, eccentricity=np.array(eps) * RIG.clearance, whirl_hz=())
        F.append(np.hypot(*op.force))
    return F


def test_grid_convergence_is_second_order_for_the_aerodynamic_film():
    F = _forces_on_refined_grids('a', (0.5, -0.35))
    d1, d2 = F[0] - F[1], F[1] - F[2]
    order = np.log2(d1 / d2)
    richardson = F[2] + d2 / (2 ** order - 1)
    print(f'\na: |F| = {F} N, order {order:.3f}, default-grid error {F[0] / richardson - 1:+.3%}')
    assert abs(order - 2.0) < 0.05
    assert abs(F[0] / richardson - 1) < 0.005


@pytest.mark.parametrize('strategy, eps', [('b', (0.03, -0.24)), ('e', (0.0, -0.1))])
def test_grid_convergence_with_injection(strategy, eps):
    """With orifices the source's circular edge makes the observed order irregular
    (2.4-3.6 over these levels); Richardson with the scheme's formal order 2."""
    F = _forces_on_refined_grids(strategy, eps)
    richardson = F[2] + (F[2] - F[1]) / 3
    print(f'\n{strategy}: |F| = {F} N, default-grid error {F[0] / richardson - 1:+.3%}')
    # the two finest grids agree (the orifice law's curtain area min(pi d^2/4, pi d h)
    # and its choking are kinks on the orifice's cells: 6e-4 at 288x96 for b)
    assert abs(F[2] / F[1] - 1) < 1e-3
    assert abs(F[0] - F[1]) > abs(F[1] - F[2])              # and the differences shrink
    assert abs(F[0] / richardson - 1) < 0.01                 # default grid: 0.63% for b


@pytest.mark.parametrize('model', ['paper', 'compressible', 'orifice'])
@pytest.mark.parametrize('strategy', ['a', 'b', 'e'])
def test_static_stiffness_equals_finite_differences(strategy, model):
    m = BearingModel(RIG if model == 'orifice' else PIPE, (48, 16), model)
    feed = feed_pressures(RIG, strategy)
    op = m.operating_point(8000, feed, (0.0,))
    K = op.coefficients[0].K
    rey = m.reynolds(8000, feed)
    h = 1e-4
    K_fd = np.zeros((2, 2))
    for j in range(2):
        de = np.zeros(2)
        de[j] = h
        fp = rey.solve(op.solution.eps + de, op.solution.P).force
        fm = rey.solve(op.solution.eps - de, op.solution.P).force
        K_fd[:, j] = -(fp - fm) / (2 * h * RIG.clearance)
    assert np.max(np.abs(K - K_fd)) < 0.01 * np.max(np.abs(K_fd)), (K, K_fd)


@pytest.mark.parametrize('strategy', ['a', 'b'])
def test_damping_equals_time_integration_of_a_slowly_moving_journal(strategy):
    m = BearingModel(RIG, (48, 16))
    feed = feed_pressures(RIG, strategy)
    op = m.operating_point(10000, feed, (0.0,))
    rey = m.reynolds(10000, feed)
    e0, t_end, dt, disp = op.solution.eps, 8e-3, 4e-5, 0.004
    for j in range(2):
        v = np.zeros(2)
        v[j] = disp / t_end                       # (e / C) per second
        T, F = rey.transient(lambda t: e0 + v * t, t_end, dt, op.solution)  # noqa: B023 - called at once, in the loop
        quasi_static = rey.solve(e0 + v * T[-1], op.solution.P)
        D_time = -(F[-1] - quasi_static.force) / (v[j] * RIG.clearance)
        D_freq = rey.coefficients(quasi_static, [0.0])[0].D[:, j]
        assert np.max(np.abs(D_time - D_freq)) < 0.01 * np.max(np.abs(D_freq)), (D_time, D_freq)


def test_damping_at_zero_frequency_is_the_limit_of_the_impedance():
    m = BearingModel(RIG, (48, 16))
    op = m.operating_point(10000, strategy='b', whirl_hz=(0.0, 0.01, 0.02))
    D0, D1, D2 = (c.D for c in op.coefficients)
    # Im Z / w is even in w: Richardson in w^2 from two small frequencies
    D_lim = (4 * D1 - D2) / 3
    assert np.allclose(D0, D_lim, rtol=1e-5, atol=1e-6 * np.abs(D0).max())


@pytest.mark.parametrize('model', ['paper', 'compressible', 'orifice'])
@pytest.mark.parametrize('strategy', ['b', 'c', 'custom@300000,500000,101325,700000'])
def test_mass_conservation(strategy, model):
    op = BearingModel(RIG if model == 'orifice' else PIPE, injection_model=model).operating_point(6000, strategy=strategy)
    injected = op.mass_flow_injected.sum()
    assert injected > 0
    assert abs(op.mass_flow_out / injected - 1) < 0.005


def test_symmetry_centred_journal_four_equal_orifices():
    m = BearingModel(RIG)
    op = m.operating_point(0.0, strategy='all@600000', eccentricity=(0.0, 0.0), whirl_hz=(0.0, 120.0))
    scale = RIG.ambient_pressure * RIG.radius * RIG.length
    assert np.max(np.abs(op.force)) < 1e-9 * scale
    for c in op.coefficients:
        for M in (c.K, c.D):
            assert M[0, 0] > 0
            assert abs(M[0, 0] - M[1, 1]) < 1e-8 * M[0, 0]
            assert abs(M[0, 1]) < 1e-8 * M[0, 0] and abs(M[1, 0]) < 1e-8 * M[0, 0]


def test_sign_convention_restoring_force():
    m = BearingModel(RIG)
    op = m.operating_point(0.0, strategy='b', eccentricity=(0.2 * RIG.clearance, 0.0), whirl_hz=(0.0,))
    assert op.force[0] < 0 and abs(op.force[1]) < 1e-6 * abs(op.force[0])
    assert op.coefficients[0].K[0, 0] > 0


def test_equilibrium_balances_the_load():
    m = BearingModel(RIG)
    for strategy in ('a', 'b', 'c', 'd', 'e'):
        op = m.operating_point(12000, strategy=strategy)
        assert op.converged
        assert np.allclose(op.force, -np.array(PAPER_LOAD), atol=1e-6)
        assert 0 < op.eccentricity_ratio < 1
    # higher injection pressure: the journal sits closer to the centre (paper, Fig. 16)
    e = {s: m.operating_point(12000, strategy=s).eccentricity_ratio for s in 'abd'}
    assert e['d'] < e['b'] < e['a']


def test_orifice_model_against_isentropic_nozzle_and_choking():
    b = RIG.with_orifices(throttle_area=0.0)          # the curtain alone (the throttle: test_feed_dynamics)
    o = b.orifices[0]
    law = OrificeFeed(b, o)
    k, RT = b.heat_capacity_ratio, b.gas_constant * b.temperature
    cp = k / (k - 1) * b.gas_constant
    ps, T0 = 600e3, b.temperature
    H = np.array([0.5, 0.5, 2.0])
    for r in (0.3, 0.7, 0.9):
        P = np.full(3, r * ps / b.ambient_pressure)
        S, _, _ = law.flow(P, H, ps / b.ambient_pressure)
        mdot = S * b.ambient_pressure ** 2 * b.clearance ** 3 / (12 * b.viscosity * RT)
        area = np.minimum(np.pi * o.diameter ** 2 / 4, np.pi * o.diameter * H * b.clearance)
        r_eff = max(r, (2 / (k + 1)) ** (k / (k - 1)))           # choked below the critical ratio
        rho0 = ps / RT
        v = np.sqrt(2 * cp * T0 * (1 - r_eff ** ((k - 1) / k)))   # energy equation
        expect = b.discharge_coefficient * area * rho0 * r_eff ** (1 / k) * v
        assert np.allclose(mdot, expect, rtol=1e-10)
    choked = b.discharge_coefficient * np.pi * o.diameter ** 2 / 4 * ps * np.sqrt(k / RT) * \
        (2 / (k + 1)) ** ((k + 1) / (2 * (k - 1)))
    P = np.array([0.3 * ps / b.ambient_pressure])
    S, _, _ = law.flow(P, np.array([40.0]), ps / b.ambient_pressure)   # h > d/4: bore area
    mdot = S[0] * b.ambient_pressure ** 2 * b.clearance ** 3 / (12 * b.viscosity * RT)
    assert mdot == pytest.approx(choked, rel=1e-10)


def test_compressible_feed_against_pipe_flow_integration():
    """Isothermal laminar pipe flow: integrate dp/dx = -128 mu mdot R T / (pi d^4 p)."""
    b = RIG.with_(orifices=(Orifice(0.0, 0.02, 0.002, 0.8),))
    rey = Reynolds(b, Grid.build(b, 16, 4), 0.0, [600e3], 'compressible')
    RT, mu, d, l = b.gas_constant * b.temperature, b.viscosity, 0.002, 0.8
    p_film = 250e3

    def outlet(mdot):
        sol = solve_ivp(lambda x, p: -128 * mu * mdot * RT / (np.pi * d ** 4 * p), (0, l), [600e3], rtol=1e-11)
        return sol.y[0, -1] - p_film
    mdot = brentq(outlet, 1e-6, 0.055, xtol=1e-16)   # 0.055 kg/s: outlet below 130 kPa
    cells, w = rey.g.weights[0]
    P = np.ones(rey.g.n)
    P[cells] = p_film / b.ambient_pressure
    flows = rey.assemble(P, np.zeros(2), jacobian=False).flows
    assert flows[0] == pytest.approx(mdot, rel=1e-6)


def test_paper_feed_is_hagen_poiseuille_at_film_density():
    b = RIG.with_(orifices=(Orifice(0.0, 0.02, 0.002, 50.0),))
    rey = Reynolds(b, Grid.build(b, 16, 4), 0.0, [600e3], 'paper')
    cells, _ = rey.g.weights[0]
    P = np.ones(rey.g.n)
    p_film = 300e3
    P[cells] = p_film / b.ambient_pressure
    flows = rey.assemble(P, np.zeros(2), jacobian=False).flows
    Q = np.pi * 0.002 ** 4 * (600e3 - p_film) / (128 * b.viscosity * 50.0)       # m^3/s
    rho = p_film / (b.gas_constant * b.temperature)
    assert flows[0] == pytest.approx(rho * Q, rel=1e-12)


def test_orifice_weights_sum_to_one_on_any_grid():
    for shape in ((8, 2), (72, 24), (400, 160)):
        g = Grid.build(RIG, *shape)
        for _cells, w in g.weights:
            assert w.sum() == pytest.approx(1.0) and np.all(w > 0)


@pytest.mark.parametrize('change, message', [
    (dict(clearance=-1e-6), 'clearance must be a positive'),
    (dict(supply_pressure=5e4), 'supply_pressure is below'),
    (dict(radius=float('nan')), 'radius must be a positive'),
])
def test_bad_bearing_data_is_named(change, message):
    with pytest.raises(BearingError, match=message):
        RIG.with_(**change)


def test_bad_operating_points_are_named():
    m = BearingModel(RIG)
    with pytest.raises(BearingError, match='not inside the clearance'):
        m.operating_point(1000, strategy='b', eccentricity=(RIG.clearance, 0.0))
    with pytest.raises(BearingError, match='above the supply'):
        m.operating_point(1000, strategy='all@900000')
    with pytest.raises(BearingError, match='unknown strategy'):
        m.operating_point(1000, strategy='spiral')
