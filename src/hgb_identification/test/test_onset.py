"""The onset detector on records whose instability is known in closed form: one mode
whose real part rises linearly through zero at a known time as the speed ramps
(``d eta / dt = (sigma(t) + i omega) eta + white force``, exact per sample), its
amplitude bounded by a saturation (a limit cycle) or not (growth to the record's
end), forward or backward; and a record whose mode stays damped (no onset).  And
hgb-identify's identification of such records: never a damped mode from a growing
or ramping window."""
import numpy as np
import pytest

from hgb_identification.identify import identify
from hgb_identification.onset import KINDS, instability_onset

FS = 2000.0
RATE = 100.0                      # rpm/s


def runup(t_on=11.0, kappa=1.5, f_hz=78.0, seconds=20.0, a_max=25e-6, whirl=+1, sigma_floor=-6.0, seed=0,  # noqa: PLR0913 - a test case's parameters, each named
          unbalance=3e-6, rate=RATE):
    """x, y (m), speed (rpm), angle (rad) of a 10000 rpm + RATE t run-up whose mode's
    real part is ``max(kappa (t - t_on), sigma_floor)`` (1/s): zero at ``t_on``."""
    rng = np.random.default_rng(seed)
    n = int(seconds * FS)
    t = np.arange(n) / FS
    sigma = np.maximum(kappa * (t - t_on), sigma_floor)
    step = np.exp((sigma + 1j * 2 * np.pi * f_hz) / FS)
    w = 2e-8 * (rng.standard_normal(n) + 1j * rng.standard_normal(n))
    eta = np.empty(n, complex)
    e = 0j
    for k in range(n):
        e = step[k] * e + w[k]
        if a_max is not None and abs(e) > a_max:
            e *= a_max / abs(e)                              # the nonlinearity bounding the whirl
        eta[k] = e
    z = eta if whirl > 0 else np.conj(eta)
    speed = 10000.0 + rate * t
    phase = 2 * np.pi * np.cumsum(speed / 60) / FS
    z = z + unbalance * np.exp(1j * phase)                   # the 1x line the detector removes
    noise = 5e-8 * rng.standard_normal((2, n))
    return z.real + noise[0], z.imag + noise[1], speed, phase % (2 * np.pi)


@pytest.mark.parametrize('whirl', [+1, -1])
def test_limit_cycle_onset_at_the_zero_crossing_of_the_real_part(whirl):
    x, y, speed, angle = runup(whirl=whirl)
    o = instability_onset(x, y, FS, speed, angle)
    truth = 10000.0 + RATE * 11.0
    assert o.kind == 'limit_cycle' and o.kind in KINDS
    assert abs(o.speed_rpm - truth) < 0.01 * truth
    assert abs(o.speed_rpm - truth) <= 2.5 * o.sigma_rpm, (o.speed_rpm, o.sigma_rpm)
    assert o.whirl == ('forward' if whirl > 0 else 'backward')
    assert o.whirl_hz == pytest.approx(78.0, abs=1.0)
    assert o.amplitude_m == pytest.approx(25e-6, rel=0.15)
    assert o.growth_rate_per_s > 0


def test_growth_to_the_end_of_the_record_is_a_growth():
    x, y, speed, angle = runup(t_on=13.0, a_max=None, seconds=18.0)
    o = instability_onset(x, y, FS, speed, angle)
    truth = 10000.0 + RATE * 13.0
    assert o.kind == 'growth'
    # found once the growth has doubled the level: ~sqrt(2 ln 2 / kappa) s late with no ambient
    # response to speak of, within the 3 % the rig needs and within 2.5 sigma
    assert abs(o.speed_rpm - truth) < 0.03 * truth
    assert abs(o.speed_rpm - truth) <= 2.5 * o.sigma_rpm, (o.speed_rpm, o.sigma_rpm)


def test_touchdown_reported_during_the_plateau_makes_it_a_touchdown():
    x, y, speed, angle = runup()
    o = instability_onset(x, y, FS, speed, angle, touchdown_times_s=[14.0])
    assert o.kind == 'touchdown' and 'touchdown' in o.note
    o = instability_onset(x, y, FS, speed, angle, touchdown_orbit_m=20e-6)
    assert o.kind == 'touchdown'


@pytest.mark.parametrize('seed', [1, 2, 3])
def test_a_mode_that_stays_damped_gives_no_onset(seed):
    """The real part rises to -0.5 1/s (damping 0.001) and stays: the response's level
    rises and scatters near the end, but never steps up and holds."""
    x, y, speed, angle = runup(t_on=20.0 + 0.5 / 1.5, seed=seed)
    o = instability_onset(x, y, FS, speed, angle)
    assert o.kind == 'none' and o.speed_rpm is None and o.sigma_rpm is None


@pytest.mark.parametrize('case', ['held speed', 'run-up'])
def test_identify_never_reports_a_damped_mode_for_a_growing_response(case):
    """A mode growing at 0.8 1/s (damping -0.0016) throughout at a held speed, and a
    run-up through the threshold: whatever the SSI finds, no positive damping is
    reported, and a warning names the cause."""
    if case == 'held speed':
        x, y, speed, angle = runup(kappa=0.0, sigma_floor=0.8, seconds=8.0, a_max=None, rate=0.0)
    else:
        x, y, speed, angle = runup(t_on=4.0, seconds=8.0, a_max=None)
    res = identify(x, y, FS, angle=angle, method='auto')
    assert all(m.damping_factor < 0 for m in res.modes), [m.to_dict() for m in res.modes]
    assert res.warnings and any(w.startswith(('growing response', 'speed ramps')) for w in res.warnings)
    assert res.method == 'ssi' and not res.impacts
