"""Identification against ground truth: a known linear gyroscopic rotor (its
eigenvalues), excited by white noise or impacts, with synchronous harmonics 3x
stronger than the modal response (also exactly on a mode) and sensor noise.
Several seeds; frequency error <= 0.5%, damping-factor error <= 15%, whirl right,
no harmonic reported as a mode."""
import numpy as np
import pytest
from groundtruth import record, system

from hgb_identification.identify import IdentificationError, identify

FS = 10000.0


def check(res, truth, f_tol=0.005, z_tol=0.15):
    assert len(res.modes) == len(truth), [m.to_dict() for m in res.modes]
    for (f, z, whirl), m in zip(truth, res.modes):
        assert abs(m.frequency_hz / f - 1) <= f_tol, (m.to_dict(), f)
        assert abs(m.damping_factor / z - 1) <= z_tol, (m.to_dict(), z)
        assert m.whirl == whirl
        assert m.frequency_std_hz > 0 and m.damping_std > 0


@pytest.mark.parametrize('zeta', [0.02, 0.05])
@pytest.mark.parametrize('seed', [0, 1, 2])
@pytest.mark.parametrize('speed_known', [True, False])
def test_ssi_ambient_with_harmonic_on_a_mode(zeta, seed, speed_known):
    A, B = system(100.0, 120.0, zeta)
    x, y, truth = record(A, B, FS, 60, seed, harmonic_rpm=6000.0)    # 1x = 100 Hz: on the backward mode
    res = identify(x, y, FS, speed_rpm=6000.0 if speed_known else None, method='ssi')
    check(res, truth)
    assert res.running_speed_hz == pytest.approx(100.0, rel=1e-5)
    assert res.excluded_harmonics_hz == pytest.approx([100.0, 200.0], rel=1e-5)


@pytest.mark.parametrize('seed', [0, 1, 2])
def test_ssi_ambient_heavily_damped(seed):
    """zeta = 0.15: the estimates' scatter falls as 1/sqrt(record length); 8 minutes
    of data keep the frequency error within 0.5%."""
    A, B = system(90.0, 140.0, 0.15)
    x, y, truth = record(A, B, 2000.0, 480, seed, harmonic_rpm=90.0 * 60)
    check(identify(x, y, 2000.0, speed_rpm=90.0 * 60, method='ssi'), truth)


def test_harmonic_between_modes_is_not_reported():
    A, B = system(100.0, 120.0, 0.03)
    x, y, truth = record(A, B, FS, 60, 5, harmonic_rpm=6600.0, harmonic_ratio=3.0)      # 110 and 220 Hz lines
    res = identify(x, y, FS, method='ssi')                  # speed unknown: found from the data
    check(res, truth)
    assert not any(abs(m.frequency_hz - 110.0) < 1.0 or abs(m.frequency_hz - 220.0) < 1.0 for m in res.modes)


def test_order_tracking_with_encoder_angle_and_drifting_speed():
    A, B = system(100.0, 120.0, 0.04)
    x, y, truth = record(A, B, FS, 60, 7, harmonic_rpm=None)
    t = np.arange(x.size) / FS
    amp = np.std(x)
    counts = 1024
    for drift in (120.0, 300.0):
        rpm = 6300.0 + drift * t / t[-1]                   # 105 -> 107 (110) Hz over the record
        phase = 2 * np.pi * np.cumsum(rpm / 60) / FS
        xs = x + 3 * amp * np.cos(phase) + amp * np.cos(2 * phase)
        ys = y + 3 * amp * np.sin(phase) + amp * np.sin(2 * phase)
        angle = np.floor(np.mod(phase, 2 * np.pi) / (2 * np.pi / counts)) * (2 * np.pi / counts)
        res = identify(xs, ys, FS, angle=angle, method='ssi')
        check(res, truth)
        if drift < 126.0:                                   # within 2 % of the speed: one operating point
            assert not res.warnings
        else:                                               # a drift that would move a gas film's modes: said
            # the quarters' mean speeds, 6300 + 300 (1/8 .. 7/8)
            assert len(res.warnings) == 1 and res.warnings[0].startswith('speed ramps'), res.warnings
            assert np.allclose(res.stationarity.speeds_rpm, 6300.0 + 300.0 * np.array([1, 3, 5, 7]) / 8, atol=2.0)


@pytest.mark.parametrize('zeta', [0.02, 0.15])
@pytest.mark.parametrize('seed', [0, 1])
def test_free_decays_after_impacts(zeta, seed):
    A, B = system(100.0, 120.0, zeta)
    impacts = np.arange(0.5, 12.0, 1.0)
    x, y, truth = record(A, B, FS, 12, seed, harmonic_rpm=6000.0, impacts=impacts, impact_velocity=3000.0,
                         ambient=0.05)
    res = identify(x, y, FS, speed_rpm=6000.0, method='auto')
    # auto: SSI-cov over the record (the impacts a white input to it), the decays as its cross-check
    assert res.method == 'ssi' and len(res.impacts) == len(impacts)
    check(res, truth)
    check(type(res)(res.decay_modes, 'decay', [], None, res.fs_used), truth)
    res = identify(x, y, FS, speed_rpm=6000.0, method='decay')
    assert res.method == 'decay' and not res.decay_modes
    check(res, truth)
    # the logarithmic decrement agrees roughly (two modes beat in |z|)
    assert np.nanmedian(res.log_decrement) == pytest.approx(zeta, rel=0.25)


@pytest.mark.parametrize('kwargs, message', [
    (dict(x=[np.nan] + [0.0] * 99999), 'NaN'),
    (dict(n=2000), 'too short'),
    (dict(band=(20.0, 6000.0)), 'inside 0..5000'),
    (dict(method='magic'), 'unknown method'),
])
def test_bad_records_are_named(kwargs, message):
    n = kwargs.pop('n', 100000)
    x = np.asarray(kwargs.pop('x', np.random.default_rng(0).standard_normal(n)), float)
    y = np.random.default_rng(1).standard_normal(x.size)
    with pytest.raises(IdentificationError, match=message):
        identify(x, y, FS, **kwargs)


def impacts_record(modes, seconds=8.0, period=1.0, seed=4, noise=2e-8):
    """x, y of free decays every ``period`` s of the given modes, each (f_hz, zeta, u, v):
    per impact a random complex modal amplitude c, z = c (u + i v) e^{lambda t} +
    conj(c) conj(u - i v) e^{conj(lambda) t} (the real x, y of shape (u, v))."""
    rng = np.random.default_rng(seed)
    n = int(seconds * FS)
    t = np.arange(n) / FS
    z = np.zeros(n, complex)
    for t0 in np.arange(0.5, seconds - 0.5, period):
        k0 = int(t0 * FS)
        tau = t[k0:] - t[k0]
        for f, zeta, u, v in modes:
            w = 2 * np.pi * f
            lam = -zeta * w + 1j * w * np.sqrt(1 - zeta ** 2)
            c = 1e-5 * (rng.standard_normal() + 1j * rng.standard_normal())
            z[k0:] += c * (u + 1j * v) * np.exp(lam * tau) + np.conj(c * (u - 1j * v)) * np.exp(np.conj(lam) * tau)
    z += noise * (rng.standard_normal(n) + 1j * rng.standard_normal(n))
    return z.real, z.imag


def test_an_elliptical_mode_is_one_mode_and_close_circular_modes_of_opposite_whirl_two():
    from hgb_core.modal import whirl_sense
    # one ellipse (axes 1 : 0.35, tilted): both its whirl parts in z, a single physical mode
    u, v = 1.0, -0.35j * np.exp(0.4j)                     # u + i v the larger: a forward ellipse
    x, y = impacts_record([(114.0, 0.06, u, v)])
    res = identify(x, y, FS, speed_rpm=0.0, method='decay')
    (m,) = res.modes
    assert m.frequency_hz == pytest.approx(114.0, rel=0.005) and m.damping_factor == pytest.approx(0.06, rel=0.1)
    assert m.whirl == 'forward' and m.whirl_sense == pytest.approx(whirl_sense(u, v), abs=0.05)
    # two circular modes 5 % apart, of opposite whirls and their own damping: two modes
    x, y = impacts_record([(119.4, 0.07, 1.0, -1j), (125.2, 0.045, 1.0, 1j)])     # (1, -i): forward
    res = identify(x, y, FS, speed_rpm=0.0, method='decay')
    assert [(round(m.frequency_hz), m.whirl) for m in res.modes] == [(119, 'forward'), (125, 'backward')]
