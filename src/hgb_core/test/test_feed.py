"""model_node's feed rule (hgb_core.feed.FeedPressures) on valves with a known response:
a first-order approach to each new setpoint with the transducer's noise, a valve that
stops short, a stale or silent transducer."""
import numpy as np

from hgb_core.feed import FeedPressures

B = np.full(4, 400e3)                                   # strategy b: every orifice at 400 kPa
E = np.array([101325.0, 800.5e3, 101325.0, 800.5e3])    # e: two opposite orifices at 8 bar, two closed


def run_valves(rule, plan, end_s, short_pa=0.0, noise_pa=150.0, ask_hz=2.0, tau_s=0.05, rate_hz=100.0):
    """Readings of four valves that follow each setpoint of ``plan`` ([(t, setpoints)]) as
    p' = (sp + short - p) / tau, with white noise; the rule asked at ``ask_hz``.  The
    feeds it chose and the words it gave, at each ask."""
    rng = np.random.default_rng(0)
    dt = 1.0 / rate_hz
    p, sp, k, chosen = plan[0][1].copy(), plan[0][1], 0, []
    for i in range(int(end_s * rate_hz)):
        t = i * dt
        while k < len(plan) and plan[k][0] <= t:
            sp, k = plan[k][1], k + 1
        p = p + (sp + short_pa - p) * (1 - np.exp(-dt / tau_s))  # exact over a step of the first-order lag
        for j, v in enumerate(p + noise_pa * rng.standard_normal(4)):
            rule.measure(j, v, t)
        if i % int(rate_hz / ask_hz) == 0:
            chosen.append((t, *rule.choose(sp, t)))
    return chosen


def test_switches_between_strategies_predict_only_at_their_setpoints():
    """Twelve switches b <-> e (a 400 kPa step in 50 ms at every orifice), asked at 2 Hz
    as model_node does: every feed chosen is one of the two setpoints, whatever moment of
    a transit the ask falls on (the rule before picked the pressure passed on the way)."""
    plan = [(0.0, B)] + [(5.0 * (n + 1) + 0.013 * n, (E, B)[n % 2]) for n in range(12)]
    chosen = run_valves(FeedPressures(4, 1000.0, 1.0), plan, 66.0, ask_hz=20.0)
    feeds = {tuple(f) for _, f, _ in chosen}
    assert feeds == {tuple(B), tuple(E)}
    assert any('in transit at 1,2,3,4' in w for _, _, w in chosen)    # the asks that fell on a transit


def test_a_valve_that_stops_short_is_used_once_it_has_settled():
    """Every valve settles 200 kPa above b's setpoint: within settle_time of the switch the
    prediction is the setpoint's (in transit), after it the measured pressure's, within
    the noise."""
    rule = FeedPressures(4, 1000.0, 1.0, settle_s=1.0)
    chosen = run_valves(rule, [(0.0, B), (2.0, B)], 6.0, short_pa=200e3, noise_pa=100.0, ask_hz=10.0)
    late = [f for t, f, _ in chosen if t >= 1.5]
    early = [(f, w) for t, f, w in chosen if 0.1 <= t < 0.7]
    assert early and all(np.array_equal(f, B) and 'in transit at 1,2,3,4' in w for f, w in early)
    assert late and all(np.all(np.abs(f - 600e3) < 600.0) for f in late)
    assert chosen[-1][2] == 'measured at orifice(s) 1,2,3,4; off the setpoint at 1,2,3,4, used there'


def test_a_valve_short_of_its_setpoint_stays_measured_through_its_noise():
    """Ten minutes of a valve settled 200 kPa short with 150 Pa of noise, read at 10 Hz and
    asked at 2 Hz: every ask after the first settle gives the measured pressure.  (A band
    that grew with every reading since the last move came to span the noise's extremes,
    about 7.5 sigma over 6000 readings, more than the tolerance, and fell back to the
    setpoint there: a new prediction each way.)"""
    chosen = run_valves(FeedPressures(4, 1000.0, 1.0), [(0.0, B)], 600.0, short_pa=200e3, rate_hz=10.0)
    late = [f for t, f, _ in chosen if t > 2.0]
    assert len(late) > 1190 and not any(np.any(np.abs(f - 600e3) > 1000.0) for f in late)


def test_a_settled_valve_leaves_only_on_a_move_twice_the_tolerance():
    """Settled at 600 kPa: a reading 1.5 kPa off (a noise extreme past the 1 kPa tolerance)
    keeps it settled; a step of 5 kPa puts it in transit until it has held 1 s."""
    rule = FeedPressures(1, 1000.0, timeout_s=1.0, settle_s=1.0)
    for t in np.arange(0.0, 2.0, 0.1):
        rule.measure(0, 600e3, t)
    assert rule.choose(np.array([400e3]), 2.0)[0][0] == 600e3
    rule.measure(0, 601.5e3, 2.05)
    assert rule.choose(np.array([400e3]), 2.05)[0][0] == 601.5e3
    for t in np.arange(2.1, 4.2, 0.1):
        rule.measure(0, 605e3, t)
        f, words = rule.choose(np.array([400e3]), t)
        assert (f[0], 'in transit' in words) == ((400e3, True) if t < 3.1 else (605e3, False)), (t, f, words)


def test_stale_silent_and_bad_readings_leave_the_setpoints():
    rule = FeedPressures(4, 1000.0, timeout_s=1.0, settle_s=0.5)
    assert rule.choose(None, 0.0) == (None, 'no setpoints yet')
    for t in np.arange(0.0, 2.0, 0.1):
        rule.measure(1, 600e3, t)
    f, words = rule.choose(B, 2.0)
    assert f.tolist() == [400e3, 600e3, 400e3, 400e3]
    assert words == 'measured at orifice(s) 2; off the setpoint at 2, used there; setpoints elsewhere'
    f, words = rule.choose(B, 3.5)                     # its last reading 1.6 s old: stale
    assert np.array_equal(f, B) and words == 'setpoints'
    for bad in (float('nan'), float('inf'), -5.0, 0.0):
        assert rule.measure(1, bad, 3.6) is False
    assert rule.choose(B, 3.6)[1] == 'setpoints'
    off = FeedPressures(4, 1000.0, 1.0, use_measured=False)
    off.measure(1, 600e3, 0.0)
    assert off.choose(B, 5.0)[1] == 'setpoints' and off.choose(B, 0.0)[0][1] == 400e3


def test_readings_noisier_than_the_tolerance_never_settle():
    """A transducer whose noise spans more than pressure_tolerance never counts as settled:
    the setpoint, said to be in transit, rather than a new point at each reading."""
    chosen = run_valves(FeedPressures(4, 1000.0, 1.0), [(0.0, B)], 10.0, short_pa=200e3, noise_pa=2000.0)
    assert all(np.array_equal(f, B) for _, f, _ in chosen[2:])
    assert 'in transit' in chosen[-1][2]
