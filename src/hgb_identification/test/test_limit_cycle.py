"""The limit-cycle test against its statistics: a damped gyroscopic rotor driven by
white noise (groundtruth.py, exact sampling) has a Rayleigh envelope and is never
called a limit cycle, down to a damping of 0.005 in 200 records; a whirl of steady
amplitude with noise and a slow drift is, at its own frequency and whirl; and the
identification refuses its damped poles, naming the line."""
import numpy as np
from groundtruth import record, system

from hgb_identification.identify import identify
from hgb_identification.stationarity import LIMIT_CYCLE_CV, limit_cycle

FS = 2000.0


def tau(f_hz, zeta):
    return 1.0 / (zeta * 2 * np.pi * f_hz)


def test_a_randomly_forced_damped_mode_is_never_a_limit_cycle():
    """200 records, 10 s each, damping 0.005-0.05 at about 100 Hz: the test's parts need
    12 correlation times (0.4-4 s), and the least steady-looking of them is still a
    Rayleigh envelope (coefficient of variation 0.52; the 1 % quantile over 12 correlation
    times is 0.28, far above the 0.15 limit)."""
    for seed in range(200):
        zeta = [0.005, 0.01, 0.02, 0.05][seed % 4]
        A, B = system(95.0, 105.0, zeta)
        x, y, _ = record(A, B, FS, 10.0, seed, noise_ratio=0.05)
        assert limit_cycle(x + 1j * y, FS, (20.0, 400.0), tau(95.0, zeta)) is None, (seed, zeta)
    # the statistic itself, on one long record: the Rayleigh value
    A, B = system(95.0, 105.0, 0.02)
    x, y, _ = record(A, B, FS, 60.0, 1, noise_ratio=0.0)
    from hgb_identification.stationarity import _line_envelope
    cvs = [_line_envelope(p, FS, (20.0, 400.0))[2] for p in np.array_split(x + 1j * y, 4)]
    assert all(abs(cv - np.sqrt(4 / np.pi - 1)) < 0.1 for cv in cvs), cvs


def test_a_steady_whirl_is_a_limit_cycle_at_its_frequency():
    """A forward whirl at 80 Hz, 30 um, its amplitude drifting 5 % and its frequency 2 %
    over 10 s, in noise of a tenth of it: called a limit cycle at 80 Hz, forward."""
    rng = np.random.default_rng(3)
    t = np.arange(int(10 * FS)) / FS
    phase = 2 * np.pi * (80.0 * t + 0.5 * 0.02 * 80.0 * t ** 2 / 10)
    z = 30e-6 * (1 + 0.05 * t / 10) * np.exp(1j * phase) + 3e-6 * (rng.standard_normal(t.size)
                                                                  + 1j * rng.standard_normal(t.size))
    w = limit_cycle(z, FS, (20.0, 400.0), tau(80.0, 0.004))
    assert w is not None and w.startswith('limit cycle: a self-sustained forward whirl at 8')
    f = float(w.split(' at ')[1].split(' Hz')[0])
    assert abs(f - 80.8) < 1.0
    assert limit_cycle(np.conj(z), FS, (20.0, 400.0), tau(80.0, 0.004)).split(' whirl')[0].endswith('backward')
    assert LIMIT_CYCLE_CV < np.sqrt(4 / np.pi - 1) / 2


def test_identification_refuses_the_poles_of_a_limit_cycle():
    rng = np.random.default_rng(4)
    t = np.arange(int(10 * FS)) / FS
    z = 30e-6 * np.exp(2j * np.pi * 80.0 * t) + 1e-6 * (rng.standard_normal(t.size) + 1j * rng.standard_normal(t.size))
    res = identify(z.real, z.imag, FS, speed_rpm=0.0, band=(20.0, 400.0))
    assert not [m for m in res.modes if m.damping_factor > 0]
    assert any(w.startswith('limit cycle') for w in res.warnings), res.warnings
