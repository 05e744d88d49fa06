"""The simulated rig against closed forms: a single mode's autocorrelation is
A^2 exp(lambda tau), unbalance is a line at 1x and 2x the running speed."""
import numpy as np
import pytest

from hgb_sensors.simulator import Mode, ModeTable, PressureLag, RigSimulator, pace


def test_single_mode_autocorrelation_matches_eigenvalue():
    fs, f, zeta, amp = 2000.0, 100.0, 0.05, 1e-6
    sim = RigSimulator(fs, [Mode(f, zeta, +1, amp)], seed=1, encoder_counts=0)
    sim.step(2000)                                   # forget the zero start
    x, y, _ = sim.step(400_000)
    z = x + 1j * y
    lam = Mode(f, zeta, +1).eigenvalue
    for lag in (0, 3, 10):
        r = np.mean(z[lag:] * np.conj(z[:z.size - lag]))
        expect = amp ** 2 * np.exp(lam * lag / fs)
        assert abs(r - expect) < 0.03 * amp ** 2, (lag, r, expect)


def test_whirl_direction_sign_of_spectrum():
    fs = 2000.0
    for whirl in (+1, -1):
        sim = RigSimulator(fs, [Mode(150.0, 0.02, whirl, 1e-6)], seed=2, encoder_counts=0)
        x, y, _ = sim.step(1 << 16)
        spec = np.abs(np.fft.fft(x + 1j * y)) ** 2
        freqs = np.fft.fftfreq(x.size, 1 / fs)
        assert np.sign(freqs[np.argmax(spec)]) == whirl


def test_unbalance_lines_and_encoder():
    fs, rpm = 5000.0, 6000.0
    sim = RigSimulator(fs, [], unbalance_1x=3e-6, unbalance_2x=1e-6, speed_rpm=rpm, encoder_counts=360, seed=0)
    x, y, angle = sim.step(5000)
    t = np.arange(5000) / fs
    w = 2 * np.pi * rpm / 60
    assert np.allclose(x + 1j * y, 3e-6 * np.exp(1j * w * t) + 1e-6 * np.exp(2j * w * t), atol=1e-15)
    assert np.all(np.abs(np.angle(np.exp(1j * (angle - w * t)))) <= 2 * np.pi / 360 + 1e-12)
    # continuous over calls
    x2, y2, _ = sim.step(10)
    t2 = (5000 + np.arange(10)) / fs
    assert np.allclose(x2 + 1j * y2, 3e-6 * np.exp(1j * w * t2) + 1e-6 * np.exp(2j * w * t2), atol=1e-14)


def test_impact_gives_free_decay():
    fs, f, zeta = 5000.0, 120.0, 0.03
    sim = RigSimulator(fs, [Mode(f, zeta, +1, 0.0)], encoder_counts=0)
    sim.impact(10e-6)
    x, y, _ = sim.step(2000)
    z = x + 1j * y
    lam = Mode(f, zeta, +1).eigenvalue
    assert np.allclose(z, 10e-6 * np.exp(lam * np.arange(2000) / fs), atol=1e-12)


def test_mode_table_interpolates_and_clamps():
    t = ModeTable([4e5, 4e5, 8e5, 8e5], [2000, 6000, 2000, 6000], [100, 110, 140, 150], [0.1, 0.1, 0.02, 0.02])
    assert t(6e5, 4000) == pytest.approx((125.0, 0.06))
    assert t(1e5, 0) == pytest.approx((100.0, 0.1))
    with pytest.raises(ValueError, match='full grid'):
        ModeTable([1, 1, 2, 2], [1, 1, 1, 2], [1, 2, 3, 4], [1, 1, 1, 1])


def test_pressure_lag_time_constant():
    lag = PressureLag([0.0], tau=0.1)
    for _ in range(10):
        lag.update([1.0], 0.01)
    assert lag.value[0] == pytest.approx(1 - np.exp(-1.0))


def _paced(stall_s, fs=10000.0, block=200, buffer_s=2.0, most=25, tick_s=0.01, run_s=6.0):
    """A probe timer ticking every tick_s with one stall of stall_s at 1 s: the samples
    served, skipped and the most served in one tick."""
    served = skipped = peak = 0
    t = 0.0
    while t < run_s:
        t += stall_s if abs(t - 1.0) < tick_s / 2 else tick_s
        skip, due = pace(t * fs - served - skipped, block, buffer_s * fs, most)
        skipped += skip
        n = int(due // block) * block
        served += n
        peak = max(peak, n)
    return served, skipped, peak, t * fs


def test_pacing_catches_up_a_stall_inside_the_buffer_and_skips_past_it():
    """Samples owed = served + skipped + less than a block (nothing is invented or lost
    unsaid); a 1.5 s stall of a 2 s buffer is all served, at most 25 blocks a tick; a 5 s
    stall loses what overflowed (all but one block of it), and no more."""
    served, skipped, peak, owed = _paced(1.5)
    assert skipped == 0 and 0 <= owed - served < 200 and peak == 25 * 200
    served, skipped, peak, owed = _paced(5.0)
    assert 0 <= owed - served - skipped < 200
    assert skipped == pytest.approx(5.0 * 10000.0 - 200, abs=200)
