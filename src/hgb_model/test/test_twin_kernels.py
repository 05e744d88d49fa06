"""The twin's fast paths against independent references: the touchdown kernel against
the plain-numpy sub-step loop it replaced, the run-up's cubic against exact modal
points between its knots, the eigenvectors by inverse iteration against LAPACK's,
and the record's independence of the blocks it is generated in."""
import numpy as np
import pytest
import scipy.linalg as sla

from hgb_model.film import feed_pressures
from hgb_model.rotor import eigenvectors
from hgb_model.twin import SPEED_STEP, TwinConfig, TwinModel, TwinSession, integrate, interpolate, windows


def numpy_contact(eta0, amb, a_s, hold_s, lam, phb, gb, e0, u_bear, Cl, kc, cc, mu, S):  # noqa: PLR0913 - a test case's parameters, each named
    """The sub-step loop in numpy, as the twin integrated touchdown before the kernel."""
    n = amb.shape[0]
    etas = np.empty((n, lam.size), complex)
    radius = np.empty(n)
    touched = np.zeros(n, bool)
    eta = eta0.copy()
    for k in range(n):
        for _ in range(S):
            pos = e0 + 2 * (phb.T @ eta).real + u_bear[k]
            rad = float(np.hypot(*pos))
            inc = amb[k]
            if rad > Cl:
                nvec = pos / rad
                vel = 2 * (phb.T @ (lam * eta)).real
                fn = kc * (rad - Cl) + cc * float(vel @ nvec)
                if fn > 0:
                    tvec = np.array([-nvec[1], nvec[0]])
                    inc = inc + (gb @ (-fn * nvec - mu * fn * tvec)) * hold_s
                    touched[k] = True
            eta = a_s * eta + inc
        etas[k] = eta
        pos = e0 + 2 * (phb.T @ eta).real + u_bear[k]
        radius[k] = float(np.hypot(*pos))
    return etas, radius, touched


def test_contact_kernel_is_the_numpy_loop():
    rng = np.random.default_rng(3)
    r, n, S, T = 4, 300, 8, 1e-4
    lam = -50 - 200 * rng.random(r) + 1j * 2 * np.pi * np.array([120., 150., 300., 700.])
    a_s = np.exp(lam * T / S)
    hold_s = (a_s - 1) / lam
    phb = 1e-5 * (rng.standard_normal((r, 2)) + 1j * rng.standard_normal((r, 2)))
    gb = rng.standard_normal((r, 2)) + 1j * rng.standard_normal((r, 2))
    eta0 = 0.6 * (rng.standard_normal(r) + 1j * rng.standard_normal(r))     # starts at the wall
    amb = 1e-3 * (rng.standard_normal((n, r)) + 1j * rng.standard_normal((n, r)))
    e0, u = np.array([8e-6, -5e-6]), 1e-6 * rng.standard_normal((n, 2))
    args = (eta0, amb, a_s, hold_s, lam, phb, gb, e0, u, 20e-6, 1e8, 200.0, 0.2, S)
    want = numpy_contact(*args)
    got = integrate(*args)
    assert want[2].sum() > 20, 'the case must touch down'
    assert np.array_equal(got[2], want[2])
    np.testing.assert_allclose(got[1], want[1], rtol=1e-9)
    np.testing.assert_allclose(got[0], want[0], rtol=1e-9, atol=1e-12 * np.abs(want[0]).max())


def test_eigenvectors_by_inverse_iteration_are_lapacks():
    rng = np.random.default_rng(0)
    A = rng.standard_normal((40, 40)) + 1j * rng.standard_normal((40, 40))
    lam, vl, vr = sla.eig(A, left=True, right=True)
    for k in (0, 7, 31):
        v, w = eigenvectors(A, lam[k], left=True)
        assert abs(np.vdot(vr[:, k], v)) / np.linalg.norm(v) == pytest.approx(1.0, abs=1e-9)   # same direction
        assert np.linalg.norm(w @ A - lam[k] * w) < 1e-9 * abs(lam[k]) * np.linalg.norm(w)
        assert w @ v == pytest.approx(1.0, abs=1e-12)


@pytest.fixture(scope='module')
def twin():
    m = TwinModel()
    return m, feed_pressures(m.bm.bearing, 'none')


def test_run_up_cubic_matches_exact_points_between_its_knots(twin):
    """Through the strategy-none threshold (10800 rpm): knots 1250 rpm apart, the
    exact model at speeds between them (the ground truth the cubic stands for)."""
    m, p = twin
    knots = [m.point(s, p) for s in np.arange(10000.0, 13751.0, SPEED_STEP)]
    for s, w in windows(knots, [10600.0, 11875.0, 13300.0]):
        q, e = interpolate(w, s), m.point(s, p)
        j = [int(np.argmin(np.abs(q.lam - v))) for v in e.lam]
        assert np.abs(q.lam[j] - e.lam).max() < 0.1                      # 1/s (16 mHz)
        assert np.abs(q.unb_disc - e.unb_disc).max() < 0.01 * np.abs(e.unb_disc).max()
        # each eigenvector up to its arbitrary phase (the cubic's shapes take the nearest knot's)
        dot = np.sum(np.conj(e.disc) * q.disc[j], axis=1)
        assert np.abs(q.disc[j] - e.disc * (dot / np.abs(dot))[:, None]).max() < 1e-3 * np.abs(e.disc).max()


def test_record_is_the_same_whatever_its_blocks(twin):
    """The force and noise are drawn in fixed chunks and impacts land on their own
    sample: 200-sample blocks and 2000-sample blocks give one record."""
    m, p = twin
    out = []
    for block in (200, 2000):
        cfg = TwinConfig(forcing=0.05)
        ses = TwinSession(m, cfg, 4000.0, p, impact_period=0.37)
        x = np.concatenate([ses.step(block)[0] for _ in range(20000 // block)])
        out.append(x)
    np.testing.assert_allclose(out[0], out[1], rtol=0, atol=1e-15)
    assert np.abs(np.diff(out[0])).max() > 0


def test_run_up_cubic_keeps_each_modes_coupling_where_its_phase_rule_flips(twin):
    """Strategy c, 13750-17500 rpm.  A mode's eigenvector has an arbitrary factor: the
    points' phase rule turned the nearly planar 385 Hz mode's by pi between two knots
    (on the paper's 4 kg load; where it does depends on the model's numbers), so the
    case is made for every mode: each knot's eigenvectors are turned by pi at 16250 rpm
    (shape times -1, participation times -1: the point is the same).  What the contact
    sees of a mode is the product of its shape and participation at the bearing: between
    the knots it must be the exact point's (before the phases were aligned it was up to
    7x off, and a c run-up's touchdown diverged to 1e139 m)."""
    from dataclasses import replace
    m, _ = twin
    p = feed_pressures(m.bm.bearing, 'c')
    knots = [m.point(s, p) for s in np.arange(13750.0, 17501.0, SPEED_STEP)]
    knots = [replace(k, disc=-k.disc, bearing=-k.bearing, g_disc=-k.g_disc, g_bearing=-k.g_bearing, memo={})
             if k.speed_rpm == 16250.0 else k for k in knots]
    flips = [np.sign(np.real(np.vdot(a.bearing[4], b.bearing[4]))) for a, b in zip(knots, knots[1:])]
    assert -1 in flips, 'the case must hold a phase flip between knots'
    for s, w in windows(knots, [15625.0, 16000.0]):
        q, e = interpolate(w, s), m.point(s, p)
        j = [int(np.argmin(np.abs(q.lam - v))) for v in e.lam]
        got = np.einsum('ri,rj->rij', q.bearing[j], q.g_bearing[j])
        want = np.einsum('ri,rj->rij', e.bearing, e.g_bearing)
        err = np.abs(got - want).max(axis=(1, 2)) / np.abs(want).max(axis=(1, 2))
        assert err.max() < 0.01, (s, err)


def test_the_twin_keeps_a_few_systems_and_a_rebuilt_one_gives_the_same_point():
    """Past SYSTEMS_KEPT sets of feed pressures the oldest system goes (each holds about
    7.5 MB); a point at an evicted system's pressures, computed again, is the same to the
    last bit."""
    from hgb_core.strategy import resolve
    from hgb_model.twin import SYSTEMS_KEPT
    m = TwinModel()
    b, e = np.array(resolve('b').pressures), np.array(resolve('e').pressures)
    sets = [b + f * (e - b) for f in np.linspace(0.0, 1.0, SYSTEMS_KEPT + 2)]
    first = [m.point(4000.0, p) for p in sets]
    assert len(m._systems) == SYSTEMS_KEPT
    assert all(m.cached(4000.0, p) is pt for p, pt in zip(sets, first))          # the points themselves stay
    m._points.clear()
    again = m.point(4000.0, sets[0])                                              # its system was evicted
    assert np.array_equal(again.lam, first[0].lam) and np.array_equal(again.disc, first[0].disc)


def test_the_twin_keeps_no_film_lu_between_points_and_its_points_are_those_with_them(monkeypatch):
    """After each point the film's LUs and first-order matrices are released
    (hgb_model.film_work: ~4.6 MB of native memory a problem); the points are those of a
    model that keeps them, to round-off (the refinement it skips converges to the direct
    solve's), in eigenvalues and in the probes' modal shapes."""
    from hgb_core.strategy import resolve
    from hgb_model import film_work
    sets = [np.array(resolve(s).pressures) for s in ('b', 'e', 'c')]
    m = TwinModel()
    released = [m.point(4000.0, p) for p in sets]
    assert m.bm._reynolds and not any(k in r.__dict__ for r in m.bm._reynolds.values()
                                      for k in ('_anchor', '_first_order_of'))
    monkeypatch.setattr(film_work, 'release_film_work', lambda bm: 0)
    kept = TwinModel()
    for p, a in zip(sets, released):
        b = kept.point(4000.0, p)
        assert np.allclose(a.lam, b.lam, rtol=1e-10, atol=0) and np.allclose(a.disc, b.disc, rtol=1e-8, atol=1e-14)
    assert any('_anchor' in r.__dict__ for r in kept.bm._reynolds.values())      # the other model kept them
