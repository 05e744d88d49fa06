"""The threshold search's reach: a narrow unstable window the coarse scan steps over
against its closed-form onset, every mode below the stated frequency examined against a full
eigen-solution, and the reduced film's extrapolation above its table against the
film's full solution."""
import numpy as np
import pytest

from hgb_model.rotor import (
    THRESHOLD_BELOW_HZ,
    THRESHOLD_MODES,
    BearingSupport,
    Disc,
    Element,
    Mode,
    Rotor,
    RotorModel,
    eigen,
    examined_modes,
    rig_system,
    threshold_fast,
)

STEEL = dict(E=211e9, G=81.2e9, rho=7810.0)


def friswell_rotor(bearing):
    """Friswell et al. (2010) Example 5.9.1 on two equal bearings ``bearing(speed_rpm)``."""
    rho = STEEL['rho']

    def disc(node, D, t, d=0.05):
        m = rho * np.pi * (D ** 2 - d ** 2) / 4 * t
        Ip = m * (D ** 2 + d ** 2) / 8
        return Disc(node, m, Ip, Ip / 2 + m * t ** 2 / 12)
    supports = [BearingSupport(k, lambda speed_rpm, whirl_hz: bearing(speed_rpm)) for k in (1, 7)]
    return Rotor(STEEL['E'], STEEL['G'], rho, [Element(0.25, 0.05)] * 6,
                 [disc(3, 0.28, 0.07), disc(5, 0.35, 0.07)], supports)


class WindowModel:
    """A stand-in for RotorModel whose one low mode (100 Hz) has the real part
    -8 + 12 exp(-((v - 15000) / 600)^2) 1/s at speed v (rpm): unstable only in a window
    of 2 x 600 sqrt(ln 1.5) = 764 rpm about 15000 rpm, inside one step of a 9-speed
    scan over 2000-40000 rpm (4750 rpm), and within 8 1/s of zero everywhere."""

    frequency_dependent = False

    @staticmethod
    def real(v):
        return -8.0 + 12.0 * np.exp(-((v - 15000.0) / 600.0) ** 2)

    def modes(self, speed_rpm, count, exact=True, complex_s=False):
        w = 2 * np.pi * np.array([100.0, 2000.0, 3000.0])
        lams = [complex(self.real(speed_rpm), w[0]), complex(-50.0, w[1]), complex(-60.0, w[2])]
        return [Mode(lam, np.ones(4, complex), 'forward') for lam in lams][:count]


def test_a_narrow_window_near_zero_is_found_by_the_scan_refining_itself():
    """The onset is 15000 - 600 sqrt(ln 1.5) = 14618 rpm (closed form).  The 9 scan speeds
    all lie outside the window; the scan halves its step where the largest real part is
    near zero and finds it."""
    onset = 15000.0 - 600.0 * np.sqrt(np.log(1.5))
    thr = threshold_fast(WindowModel(), 2000.0, 40000.0, n_scan=9)
    assert thr.speed_rpm == pytest.approx(onset, abs=2.0)
    assert all(WindowModel.real(v) < 0 for v in np.linspace(2000.0, 40000.0, 9))   # the plain scan misses it


def test_every_mode_below_the_stated_frequency_is_examined():
    """On constant bearings the full eigen-solution is the truth: the examined oscillating
    modes are the lowest ten and every other one below THRESHOLD_BELOW_HZ."""
    model = RotorModel(friswell_rotor(lambda v: (np.diag([1e6, 1e6]), np.diag([200.0, 200.0]))))
    lam, _ = eigen(*model.system(4000.0))
    osc = np.sort_complex(lam[lam.imag > 1e-6 * np.abs(lam)])
    osc = osc[np.argsort(np.abs(osc))]
    hz = osc.imag / (2 * np.pi)
    expected = [l for i, (l, f) in enumerate(zip(osc, hz)) if i < THRESHOLD_MODES or f < THRESHOLD_BELOW_HZ]
    got = [m.eigenvalue for m in examined_modes(model, 4000.0)]
    assert len(got) == len(expected) >= THRESHOLD_MODES
    assert np.allclose(got, expected, rtol=1e-9)
    assert max(hz[:len(expected)]) < THRESHOLD_BELOW_HZ or len(expected) == THRESHOLD_MODES


def test_the_reduced_film_extrapolates_above_its_table():
    """The scan's approximation above the table's top (2 kHz): within 1e-4 of the film's
    full solution at the shaft's 3.7 kHz modes and at 15 kHz."""
    _, gb = rig_system(None, strategy='e', grid='36x12', reduction=12)
    red = gb.model.reduced_impedance(20000.0, gb.feed, gb.freqs, gb.load)
    for f in (3700.0, 15000.0):
        K, D = gb(20000.0, f)
        Kr, Dr = red.coefficients(f)
        assert np.abs(Kr - K).max() < 1e-4 * np.abs(K).max() and np.abs(Dr - D).max() < 1e-4 * np.abs(D).max()
