"""The FE rotor against closed forms (Euler-Bernoulli and Timoshenko beams), a
published example (Friswell et al. 2010, Example 5.9.1), gyroscopic and
cross-coupling physics, and the frequency-dependent eigenvalue iteration."""
import numpy as np
import pytest
from scipy.optimize import brentq

from hgb_model.rotor import BearingSupport, Disc, Element, Rotor, RotorError, RotorModel, constant_bearing, eigen

STEEL = dict(E=211e9, G=81.2e9, rho=7810.0)
PIN = 1e15          # translational penalty stiffness of a pin support (N/m)


def beam(n_el, L=1.0, d=0.05, supports=(1, None), **mat):
    m = {**STEEL, **mat}
    els = [Element(L / n_el, d)] * n_el
    nodes = [1 if s == 1 else n_el + 1 for s in supports if s is not None] if supports != 'ends' else [1, n_el + 1]
    bearings = [BearingSupport(k, constant_bearing(PIN, 0, 0, PIN)) for k in nodes]
    return Rotor(m['E'], m['G'], m['rho'], els, [], bearings)


def frequencies(model: RotorModel, count=6, speed=0.0):
    return np.array([abs(m.eigenvalue) for m in model.modes(speed, count)])


def test_pinned_pinned_euler_bernoulli_converges_to_closed_form():
    L, d = 1.0, 0.05
    e = Element(L, d)
    exact = [(n * np.pi / L) ** 2 * np.sqrt(STEEL['E'] * e.inertia / (STEEL['rho'] * e.area)) for n in (1, 2, 3)]
    errors = []
    for n_el in (4, 8, 16):
        w = frequencies(RotorModel(beam(n_el, supports='ends'), False, False), 6)[::2]   # x, y pairs
        errors.append(np.abs(w / exact - 1))
    assert np.all(errors[0] > errors[1]) and np.all(errors[1] > errors[2])
    assert np.max(errors[2]) < 1e-4


def test_cantilever_euler_bernoulli_converges_to_closed_form():
    L, d = 0.8, 0.04
    e = Element(L, d)
    beta_l = [1.875104069, 4.694091133, 7.854757438]
    exact = [(b / L) ** 2 * np.sqrt(STEEL['E'] * e.inertia / (STEEL['rho'] * e.area)) for b in beta_l]
    errors = []
    for n_el in (4, 8, 16):
        model = RotorModel(beam(n_el, L, d, supports=(None,)), False, False)
        model.Ks[:4, :4] += np.eye(4) * PIN                 # clamp node 1: translations and slopes
        w = frequencies(model, 6)[::2]
        errors.append(np.abs(w / exact - 1))
    assert np.all(errors[0] >= errors[1]) and np.all(errors[1] >= errors[2])
    assert np.max(errors[2]) < 1e-4


def timoshenko_pinned_exact(n, L, d, E, G, rho, kappa):
    """Simply supported Timoshenko beam: lower root of
    EI k^4 - rho A w^2 - (rho I + rho E I / (kappa G)) k^2 w^2 + rho^2 I w^4 / (kappa G) = 0."""
    e = Element(L, d)
    A, I, k = e.area, e.inertia, n * np.pi / L
    a = rho ** 2 * I / (kappa * G)
    b = -(rho * A + (rho * I + rho * E * I / (kappa * G)) * k ** 2)
    c = E * I * k ** 4
    w2 = (-b - np.sqrt(b * b - 4 * a * c)) / (2 * a)
    return np.sqrt(w2)


def test_stubby_beam_timoshenko_matches_exact_and_euler_bernoulli_does_not():
    L, d = 0.2, 0.08                     # L/D = 2.5: shear and rotary inertia matter
    rotor = beam(32, L, d, supports='ends')
    kappa = rotor.shear_factor(rotor.elements[0])
    exact = np.array([timoshenko_pinned_exact(n, L, d, STEEL['E'], STEEL['G'], STEEL['rho'], kappa) for n in (1, 2)])
    w_t = frequencies(RotorModel(rotor, timoshenko=True), 4)[::2]
    w_eb = frequencies(RotorModel(rotor, False, False), 4)[::2]
    assert np.max(np.abs(w_t / exact - 1)) < 2e-3
    assert np.all(w_eb / exact - 1 > 0.05)          # Euler-Bernoulli is too stiff here


def friswell_rotor():
    """Friswell et al. (2010) Example 5.9.1; discs bored to the 50 mm shaft."""
    rho = STEEL['rho']

    def disc(node, D, t, d=0.05):
        m = rho * np.pi * (D ** 2 - d ** 2) / 4 * t
        Ip = m * (D ** 2 + d ** 2) / 8
        return Disc(node, m, Ip, Ip / 2 + m * t ** 2 / 12)
    bearings = [BearingSupport(k, constant_bearing(1e6, 0, 0, 1e6)) for k in (1, 7)]
    return Rotor(STEEL['E'], STEEL['G'], rho, [Element(0.25, 0.05)] * 6,
                 [disc(3, 0.28, 0.07), disc(5, 0.35, 0.07)], bearings)


@pytest.mark.parametrize('speed, expect', [
    (0.0, [86.66, 86.66, 274.31, 274.31, 716.78]),
    (4000.0, [85.39, 87.80, 251.78, 294.71, 600.18, 827.08]),
])
def test_friswell_example_5_9_1(speed, expect):
    w = frequencies(RotorModel(friswell_rotor()), len(expect), speed)
    assert np.max(np.abs(w / np.array(expect) - 1)) < 0.003


def test_gyroscopic_splitting_grows_with_speed():
    model = RotorModel(friswell_rotor())
    splits = []
    for speed in (0.0, 2000.0, 4000.0, 8000.0):
        ms = model.modes(speed, 2)
        back, fwd = sorted(ms, key=lambda m: abs(m.eigenvalue))
        if speed > 0:
            assert back.whirl == 'backward' and fwd.whirl == 'forward'
        splits.append(abs(fwd.eigenvalue) - abs(back.eigenvalue))
    assert splits[0] < 1e-6 < splits[1] < splits[2] < splits[3]


def test_cross_coupled_stiffness_destabilises_the_forward_mode():
    def model(q):
        r = friswell_rotor()
        r.bearings[0] = BearingSupport(1, constant_bearing(1e6, q, -q, 1e6, 200.0, 0, 0, 200.0))
        r.bearings[1] = BearingSupport(7, constant_bearing(1e6, q, -q, 1e6, 200.0, 0, 0, 200.0))
        return RotorModel(r)

    def real_parts(q):
        ms = model(q).modes(3000.0, 2)
        return {m.whirl: m.eigenvalue.real for m in ms}
    base, pushed = real_parts(0.0), real_parts(4e5)
    assert base['forward'] < 0 and base['backward'] < 0
    assert pushed['forward'] > base['forward'] and pushed['backward'] < base['backward']
    assert pushed['forward'] > 0                   # unstable forward whirl
    # the onset lies where the real part crosses zero
    q_star = brentq(lambda q: real_parts(q)['forward'], 0.0, 4e5)
    assert 0 < q_star < 4e5


def test_frequency_dependent_iteration_is_self_consistent():
    """Bearings whose stiffness grows with whirl frequency: at convergence each mode's
    damped frequency is the frequency its coefficients were evaluated at."""
    calls = []

    def soft(speed, f):
        calls.append(f)
        k = 2e5 * (1 + 0.01 * f)
        return np.diag([k, k]), np.diag([50.0 + 0.5 * f, 50.0 + 0.5 * f])
    r = friswell_rotor()
    r.bearings = [BearingSupport(k, soft, frequency_dependent=True) for k in (1, 7)]
    model = RotorModel(r)
    ms = model.modes(3000.0, 4)
    assert calls
    for m in ms:
        f = abs(m.eigenvalue.imag) / (2 * np.pi)
        lam, _ = eigen(*model.system(3000.0, f), model.Minv)
        assert np.min(np.abs(lam - m.eigenvalue)) < 1e-7 * abs(m.eigenvalue)
        # and it differs from the eigenvalue with the 0 Hz coefficients
        lam0, _ = eigen(*model.system(3000.0, 0.0), model.Minv)
        assert np.min(np.abs(lam0 - m.eigenvalue)) > 1e-3 * abs(m.eigenvalue)


def test_rig_rotor_file_matches_the_paper():
    r = Rotor.from_file(gas_bearing=lambda s, f: (np.eye(2) * 1e6, np.eye(2) * 100.0))
    assert r.n_nodes == 18 and len(r.elements) == 17
    assert r.node_positions[-1] == pytest.approx(0.5)
    assert {round(e.outer_diameter, 3) for e in r.elements} == {0.022, 0.030, 0.040}
    assert r.shaft_mass == pytest.approx(2.0, rel=0.05)
    assert [d.node for d in r.discs] == [2] and r.discs[0].mass == 1.5
    assert {b.node: b.kind for b in r.bearings} == {7: 'gas', 15: 'linear'}


@pytest.mark.parametrize('patch, message', [
    (lambda d: d['discs'][0].update(node=40), 'unknown node 40'),
    (lambda d: d['shaft'][3].update(length=-0.01), 'length > 0'),
    (lambda d: d['shaft'][0].pop('outer_diameter'), 'outer_diameter'),
    (lambda d: d.pop('material'), 'missing field material'),
    (lambda d: d['bearings'][1].pop('kyy'), 'lacks kyy'),
])
def test_bad_rotor_files_are_named(patch, message):
    import copy

    from hgb_model.rotor import load_yaml
    data, _ = load_yaml(None, 'rig_rotor.yaml')
    data = copy.deepcopy(data)
    patch(data)
    with pytest.raises(RotorError, match=message):
        Rotor.from_dict(data, 'test', gas_bearing=lambda s, f: (np.eye(2), np.eye(2)))


def test_reduced_friswell_rotor_matches_full():
    r = friswell_rotor()
    for speed in (0.0, 4000.0):
        a = frequencies(RotorModel(r), 6, speed)
        reduced = RotorModel(r, reduction=6)   # 6 modes + 8 static + 6 gyroscopic shapes: 20 < 28 DOF
        assert reduced.M.shape[0] < 4 * r.n_nodes
        b = frequencies(reduced, 6, speed)
        assert np.max(np.abs(a[:4] / b[:4] - 1)) < 1e-6     # modes well inside the basis
        assert np.max(np.abs(a / b - 1)) < 1e-4


def test_unbalance_response_is_the_steady_state_of_a_time_integration():
    """Friswell's rotor with damped bearings at 3000 rpm: the forced response of
    (K - W^2 M + i W C) X = F against an exact-exponential time integration of
    M q'' + (C + W G) q' + K q = U W^2 (cos W t, sin W t) at the disc, after the
    transient has died; the reduced model against the full one."""
    from scipy.signal import StateSpace, lsim
    rotor = friswell_rotor()
    rotor.bearings = [BearingSupport(1, constant_bearing(1e6, 0, 0, 1e6, 2000.0, 0, 0, 2000.0)),
                      BearingSupport(rotor.n_nodes, constant_bearing(1e6, 0, 0, 1e6, 2000.0, 0, 0, 2000.0))]
    node, U, speed = 3, 1e-4, 3000.0
    full = RotorModel(rotor)
    X = full.unbalance_response(speed, node, U)
    red = RotorModel(rotor, reduction=4)
    Xr = red.unbalance_response(speed, node, U)
    i = 4 * (node - 1)
    assert np.allclose(Xr[i:i + 2], X[i:i + 2], rtol=1e-3)
    M, C, K = red.system(speed)
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-red.Minv @ K, -red.Minv @ C]])
    Q = red.basis
    B = np.vstack([np.zeros((n, 2)), red.Minv @ Q.T[:, i:i + 2]])
    Cout = np.hstack([Q[i:i + 2, :], np.zeros((2, n))])
    W = speed * 2 * np.pi / 60
    t = np.arange(0, 1.5, 2e-5)
    F = U * W ** 2 * np.column_stack([np.cos(W * t), np.sin(W * t)])
    _, y, _ = lsim(StateSpace(A, B, Cout, np.zeros((2, 2))), F, t, interp=True)
    tail = t > 1.2                                         # transients decayed (bearing damping)
    for k in range(2):
        basis = np.column_stack([np.cos(W * t[tail]), -np.sin(W * t[tail])])
        c, *_ = np.linalg.lstsq(basis, y[tail, k], rcond=None)
        got = c[0] + 1j * c[1]
        assert abs(got / Xr[i + k] - 1) < 2e-3           # the same (reduced) equations, integrated
