"""The throttled pocket's thermodynamics (hgb_model.film.pockets): its linear response
against an ODE integration of the pocket's own mass and energy balances in SI units
(scipy's Radau), and against the closed-form effective index n_eff(s); a closed
bore's conduction-limited index against its limits.  The film is held at its
equilibrium, its curtain cells' pressure oscillating."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hgb_model.film import Bearing, BearingModel, conduction_index, feed_pressures

RIG = Bearing.from_file()
GRID = (24, 8)
SPEED = 4000.0
AMP = 1e-4            # the curtain cells' pressure swing (/ p_a)


def _setup(V):
    b = RIG.with_orifices(pocket_volume=V)
    feed = feed_pressures(b, 'e')
    m = BearingModel(b, GRID)
    sol = m.operating_point(SPEED, feed, ()).solution
    rey = m.reynolds(SPEED, feed)
    return b, rey, sol


def _model_response(rey, sol, i, f):
    """dP_m / dP_c of node i at f (Hz) from the model's augmented first-order system,
    the film's cells held but the node's curtain cells, all moved by dP_c."""
    x0, J, dRe, H0, G, Fm, S = rey._first_order(sol)
    n, N = rey.g.n, rey.N
    cells = rey.pockets.nodes[i][1]
    s = 2j * np.pi * f
    A = (J + s * S).tocsc()
    rows = [n + i, N + i]
    rhs = -np.asarray(A[rows][:, cells].sum(axis=1)).ravel()
    return np.linalg.solve(A[rows][:, rows].toarray(), rhs)[0]


def _constant_index_response(rey, sol, i, f, n_const):
    """The same with the node storing C / n_const (no temperature state)."""
    x0, J, dRe, H0, G, Fm, S = rey._first_order(sol)
    n = rey.g.n
    cells = rey.pockets.nodes[i][1]
    s = 2j * np.pi * f
    y = J[n + i, n + i] + s * rey.sigma * rey.pockets.capacity[i] / n_const
    return -float(np.asarray(J[n + i][:, cells].sum())) / y


def _ode_response(b, rey, sol, i, f, periods=6):
    """The same response from the pocket's nonlinear balances integrated in time,
    SI: d(p V / (R T))/dt = mdot_in - mdot_out, V / (k - 1) dp/dt = c_p (T_s mdot_in -
    T mdot_out), the curtain's flow p / sqrt(T) (its law at T_s, times sqrt(T_s / T));
    the first harmonic of p_m over the last period, per unit of the cells' (/ p_a)."""
    k, cells, w, Ps = rey.pockets.nodes[i]
    law = rey.feed_law(k)
    V, R, Ts, kappa = b.orifices[k].pocket_volume, b.gas_constant, b.temperature, b.heat_capacity_ratio
    cp = kappa * R / (kappa - 1)
    pa, ms = b.ambient_pressure, rey.mass_scale
    Pc0 = sol.state[cells]
    Hc = rey.film(sol.eps, rey.cell_theta)[cells]
    pm0 = sol.state[rey.g.n + i] * pa
    om = 2 * np.pi * f

    def rhs(t, y):
        p, T = y
        Pc = Pc0 + AMP * np.sin(om * t)
        m_in = law.throttle(Ps, p / pa)[0] * ms
        m_out = float(w @ law.curtain(Pc, Hc, p / pa)[0]) * ms * np.sqrt(Ts / T)
        dp = (kappa - 1) / V * cp * (Ts * m_in - T * m_out)
        # m = p V / (R T): dm/dt = V / (R T) (dp - p dT / T)  =>  dT
        dT = T / p * (dp - (m_in - m_out) * R * T / V)
        return [dp, dT]

    T_end = periods / f
    t_eval = np.linspace(T_end - 1 / f, T_end, 401)
    r = solve_ivp(rhs, (0, T_end), [pm0, Ts], method='Radau', t_eval=t_eval, rtol=1e-10, atol=[1e-6, 1e-9])
    assert r.success, r.message
    ph = np.exp(-1j * om * r.t[:-1])
    first = 2 * np.mean((r.y[0, :-1] - pm0) * ph)               # complex amplitude of p_m, e^{i w t}
    drive = 2 * np.mean(AMP * np.sin(om * r.t[:-1]) * ph)        # of the cells' relative swing
    return first / (drive * pa)


@pytest.mark.parametrize('V', [3e-9, 5e-8])
def test_pocket_response_matches_its_ode_within_2_percent_and_1_degree(V):
    b, rey, sol = _setup(V)
    i = 1                                                       # the vertical pair's second: fed in e
    for f in (50.0, 100.0, 200.0, 300.0):
        lin = _model_response(rey, sol, i, f)
        ode = _ode_response(b, rey, sol, i, f)
        print(f'V {V * 1e9:.0f} mm^3, {f:.0f} Hz: model {abs(lin):.5f} {np.angle(lin, deg=True):+.3f} deg, '
              f'ODE {abs(ode):.5f} {np.angle(ode, deg=True):+.3f} deg')
        assert abs(abs(lin) / abs(ode) - 1) < 0.02
        assert abs(np.angle(lin / ode, deg=True)) < 1.0
        # a constant index would not pass: isothermal (n = 1) or adiabatic (n = k) storage
        for n_const in (1.0, b.heat_capacity_ratio):
            const = _constant_index_response(rey, sol, i, f, n_const)
            if V > 1e-8 and f <= 200:          # (at 300 Hz the 50 mm^3 pocket is near adiabatic)
                assert abs(abs(const) / abs(ode) - 1) > 0.02 or abs(np.angle(const / ode, deg=True)) > 1.0


def test_pocket_stores_with_the_closed_form_effective_index():
    """Eliminating theta: the node stores C s / n_eff(s) dP_m, 1 / n_eff = 1/k +
    ((k - 1) / (2k)) / (1 + s tau_r), tau_r = C P_m0 / mdot_0 (the residence time)."""
    b, rey, sol = _setup(2e-8)
    x0, J, dRe, H0, G, Fm, S = rey._first_order(sol)
    n, N = rey.g.n, rey.N
    kappa = b.heat_capacity_ratio
    for i, t in enumerate(rey.pockets.node_terms(x0[:n], H0, x0[n:N])):
        C = rey.sigma * rey.pockets.capacity[i]
        tau = C * x0[n + i] / t.throttle_flow
        for f in (30.0, 150.0, 600.0):
            s = 2j * np.pi * f
            A = (J + s * S).tocsc()
            rows = [n + i, N + i]
            # the node's own admittance from the 2 x 2 elimination, against the closed form
            blk = A[rows][:, rows].toarray()
            y_model = blk[0, 0] - blk[0, 1] * blk[1, 0] / blk[1, 1]
            y_closed = J[n + i, n + i] + s * C * (1 / kappa + (kappa - 1) / (2 * kappa) / (1 + s * tau))
            assert abs(y_model - y_closed) < 1e-10 * abs(y_closed)
        print(f'node {i}: residence time {tau * 1e3:.3f} ms, '
              f'n_eff(130 Hz) {1 / (1 / kappa + (kappa - 1) / (2 * kappa) / (1 + 2j * np.pi * 130 * tau)).real:.3f}')


def test_conduction_index_spans_isothermal_to_adiabatic():
    """A closed bore: isothermal when slow or narrow, adiabatic when fast or wide, and
    1.28-1.36 for the rig's 2 mm bores at 130 Hz and 2.6-4.8 bar."""
    assert conduction_index(2e-3, 3.5e5, 0.01) == pytest.approx(1.0, abs=1e-3)
    assert conduction_index(2e-3, 3.5e5, 1e6) == pytest.approx(1.4, abs=5e-3)
    values = [conduction_index(2e-3, p) for p in (2.6e5, 4.8e5)]
    assert 1.28 < values[0] < values[1] < 1.36
    assert RIG.pocket_polytropic_index == pytest.approx(conduction_index(2e-3, 3.5e5), abs=0.005)
