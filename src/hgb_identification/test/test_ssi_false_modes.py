"""Ground truth: the simulated rig has exactly two modes.  Records on which SSI once
found a third, false one (noise clusters stable over a few orders, under 2% of the
output covariance) give the two true modes and nothing else."""
import pytest

from hgb_identification.identify import identify
from hgb_sensors.simulator import Mode, RigSimulator


@pytest.mark.parametrize('seed', [37, 123, 128])
def test_no_false_mode_beside_the_two_true_ones(seed):
    sim = RigSimulator(10000.0, [Mode(137.5 * 0.96, 0.02, -1, 2e-6), Mode(137.5, 0.02, 1, 2e-6)], 6e-6, 1e-6,
                       2e-7, 4000.0, 1024, seed)
    x, y, angle = sim.step(80000)
    modes = identify(x, y, 1e4, 4000.0, angle, 'ssi', (20.0, 400.0), max_order=30).modes
    got = sorted((m.whirl, round(m.frequency_hz)) for m in modes)
    assert len(modes) == 2, got
    assert [w for w, _ in got] == ['backward', 'forward']
    assert all(abs(m.frequency_hz / f - 1) < 0.01 for m, f in zip(sorted(modes, key=lambda m: m.frequency_hz),
                                                                   (137.5 * 0.96, 137.5)))
