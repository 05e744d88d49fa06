"""Order tracking against closed forms: a one-mode rotor's unbalance response through its
critical in a run-up (amplitude, lag, the half-power AF = 1 / (2 zeta)), runout removed by
slow-roll compensation, the vectors' stated noise against their scatter over seeds, and the
full spectrum's forward and backward halves."""
import numpy as np
import pytest

from hgb_core.criticals import required_margin
from hgb_identification import order

FS = 10000.0
FN = 100.0          # Hz: the mode's natural frequency (critical 6000 rpm)
ZETA = 0.05


def sdof(ratio):
    """The 1X response per unit of a circular, isotropic one-mode rotor to an unbalance at
    angle 0 (mass unbalance: force ~ Omega^2): x = Re(H e^{i phi}), y = Re(-i H e^{i phi})."""
    return ratio ** 2 / (1 - ratio ** 2 + 2j * ZETA * ratio)


def runup(lo_rpm, hi_rpm, seconds, amp=20e-6, runout=0.0, noise=0.0, seed=0, harmonic2=0.0):
    n = int(seconds * FS)
    t = np.arange(n) / FS
    rpm = lo_rpm + (hi_rpm - lo_rpm) * t / seconds
    phi = 2 * np.pi * np.cumsum(rpm / 60) / FS
    H = amp * sdof(rpm / 60 / FN)                       # quasi-steady: the sweep is slow (see the test)
    rng = np.random.default_rng(seed)
    x = (H * np.exp(1j * phi)).real + runout * np.cos(phi + 0.7) + harmonic2 * np.cos(2 * phi)
    y = (-1j * H * np.exp(1j * phi)).real + runout * np.sin(phi + 0.7) + harmonic2 * np.sin(2 * phi)
    x, y = x + noise * rng.standard_normal(n), y + noise * rng.standard_normal(n)
    return x, y, np.mod(phi, 2 * np.pi), rpm


def test_vectors_and_critical_of_one_mode():
    # 20 rpm/s through a 100 Hz mode of zeta 0.05: the half-power band (600 rpm) takes
    # 30 s, 300 time constants 1/(zeta omega): the response is quasi-steady
    x, y, ang, _ = runup(3000, 9000, 300)
    tr = order.track(x, y, ang, FS)
    r = tr.speed_rpm / 60 / FN
    H = 20e-6 * sdof(r)
    assert np.max(np.abs(tr.X[:, 0, 0] - H)) / np.abs(H).max() < 0.01
    assert np.max(np.abs(tr.X[:, 0, 1] + 1j * H)) / np.abs(H).max() < 0.01
    lag = order.lag_deg(tr.X[:, 0, 0])
    near = np.abs(r - 1) < 0.002                        # at the critical the response lags the force by 90 deg
    assert np.all(np.abs(lag[near] - 90) < 3)
    crit = order.critical_speeds(tr, 1, operating=(8000.0, 12000.0))
    assert len(crit) == 1
    c = crit[0]
    peak_rpm = 60 * FN / np.sqrt(1 - 2 * ZETA ** 2)
    assert abs(c['speed_rpm'] - peak_rpm) < 15          # the amplitude's peak of a mass unbalance
    assert c['amplification_factor'] == pytest.approx(1 / (2 * ZETA), rel=0.04)
    assert c['separation_margin'] == pytest.approx((8000 - c['speed_rpm']) / 8000)
    assert c['required_margin'] == pytest.approx(min(0.16, 0.17 * (1 - 1 / (1 / (2 * ZETA) - 1.5))), rel=0.05)
    assert c['margin_met'] is True
    assert all(abs(d - 90) < 8 for d in c['phase_change_deg'])


def test_slow_roll_removes_runout_and_2x():
    runout = 3e-6
    x, y, ang, _ = runup(300, 9000, 300, runout=runout, harmonic2=1e-6)
    tr = order.track(x, y, ang, FS)
    v, s, used = order.slow_roll_vector(tr, rpm=400.0)
    assert abs(used['speed_rpm'] - 400) < 40
    # runout and the unbalance's response there, (400/6000)^2 of its level
    slow = runout * np.exp(0.7j) + 20e-6 * sdof(used['speed_rpm'] / 60 / FN)
    assert abs(v[0, 0] - slow) < 0.01 * runout
    comp = tr.compensated(v, s)
    H = 20e-6 * sdof(comp.speed_rpm / 60 / FN) - 20e-6 * sdof(used['speed_rpm'] / 60 / FN)
    assert np.max(np.abs(comp.X[:, 0, 0] - H)) < 0.01 * np.abs(H).max()
    # the 2X runout gone, to the 1X's change within a window at the critical (1e-3 of its peak)
    assert np.max(np.abs(comp.X[:, 1, :])) < 1e-3 * np.abs(H).max()
    band_v, _, used = order.slow_roll_vector(tr, band=(300.0, 600.0))
    assert used['windows'] > 3 and abs(band_v[1, 0] - 1e-6) < 2e-8
    with pytest.raises(order.IdentificationError, match='spans'):
        order.slow_roll_vector(tr, rpm=20000.0)


@pytest.mark.parametrize('mode_hz', [None, 100.0, 130.0], ids=['white', 'mode 100 Hz', 'mode 130 Hz'])
def test_stated_noise_matches_the_scatter(mode_hz):
    """Over 40 seeds the vectors' rms error about the truth is their stated sigma (to 8 %:
    about 1600 independent values), for white noise (2 um) and for the random response of
    a mode (zeta 0.05) 15 or 45 Hz from the 85 Hz order, whose spectrum near the order no
    window resolves."""
    from scipy.signal import lfilter
    den = [1.0]
    if mode_hz:
        w = 2 * np.pi * mode_hz / FS
        r = np.exp(-0.05 * w)
        den = [1, -2 * r * np.cos(w), r * r]
    err2, sig2 = [], []
    for seed in range(40):
        x, y, ang, _ = runup(5000, 5200, 2, seed=seed)
        rng = np.random.default_rng(100 + seed)
        noise = lfilter([1.0], den, rng.standard_normal((2, x.size)), axis=1)
        noise *= 2e-6 / noise.std(axis=1, keepdims=True)
        tr = order.track(x + noise[0], y + noise[1], ang, FS)
        H = 20e-6 * sdof(tr.speed_rpm / 60 / FN)
        err2.append(np.abs(tr.X[:, 0, :] - H[:, None] * np.array([1, -1j])) ** 2 / 2)   # per part
        sig2.append(tr.sigma[:, 0, :] ** 2)
    ratio = np.sqrt(np.mean(np.concatenate(err2)) / np.mean(np.concatenate(sig2)))
    assert ratio == pytest.approx(1.0, abs=0.08)


def test_full_spectrum_separates_forward_and_backward():
    n = int(4 * FS)
    t = np.arange(n) / FS
    phi = 2 * np.pi * 50 * t                            # 3000 rpm
    z = 5e-6 * np.exp(2j * np.pi * 120 * t) + 2e-6 * np.exp(-2j * np.pi * 80 * t)   # forward 120, backward 80 Hz
    f, A, sp = order.full_spectrum(z.real, z.imag, np.mod(phi, 2 * np.pi), FS)
    mean = A.mean(axis=0)
    assert f[np.argmax(mean)] == pytest.approx(120, abs=2.5)
    assert mean.max() == pytest.approx(5e-6, rel=0.2)        # Hann between bins: within its scalloping
    back = mean[f < 0]
    assert f[f < 0][np.argmax(back)] == pytest.approx(-80, abs=2.5)
    assert np.allclose(sp, 3000, rtol=1e-6)


def test_required_margin_closed_forms():
    assert required_margin(2.0, True) == 0.0
    assert required_margin(5.0, True) == pytest.approx(0.17 * (1 - 1 / 3.5))
    assert required_margin(5.0, False) == pytest.approx(0.10 + 0.17 * (1 - 1 / 3.5))
    assert required_margin(100.0, True) == 0.16 and required_margin(100.0, False) == 0.26


def test_refusals():
    x, y, ang, _ = runup(3000, 3100, 1)
    with pytest.raises(order.IdentificationError, match='no encoder angle'):
        order.track(x, y, None, FS)
    with pytest.raises(order.IdentificationError, match='does not advance'):
        order.track(x, y, ang[::-1].copy(), FS)
    with pytest.raises(order.IdentificationError, match='no window'):
        order.track(x[:200], y[:200], ang[:200], FS)
