"""Strategies resolve to the paper's pressurisations; the actuator logic keeps
setpoints within limits, moves them at the set rate and has a safe state."""
import math

import numpy as np
import pytest

from hgb_core.strategy import AMBIENT_PA, ORIFICE_ANGLES_DEG, PAPER_LEVELS, StrategyError, resolve
from hgb_injection.actuator import Injection, PiezoMap, SimDriver

SUPPLY = 851325.0


def test_paper_strategies():
    a = AMBIENT_PA
    assert resolve('a').pressures == (a, a, a, a)
    assert resolve('b').pressures == (400e3,) * 4
    assert resolve('c').pressures == (a, 400e3, a, 400e3)
    assert resolve('d').pressures == (800.5e3,) * 4
    assert resolve('e').pressures == (a, 800.5e3, a, 800.5e3)
    assert PAPER_LEVELS == {4: 400e3, 6: 600e3, 8: 800.5e3}


def test_vertical_and_horizontal_pairs_by_angle():
    fed_v = resolve('vertical@500000').fed()
    fed_h = resolve('horizontal@500000').fed()
    for k, ang in enumerate(ORIFICE_ANGLES_DEG):
        vertical = abs(math.sin(math.radians(ang))) > 0.99
        assert fed_v[k] == vertical and fed_h[k] == (not vertical)


def test_custom_and_levels():
    s = resolve('custom@400000,101325,600000,101325', supply=SUPPLY)
    assert s.pressures == (400e3, AMBIENT_PA, 600e3, AMBIENT_PA)
    assert resolve(' all@600000 ').pressures == (600e3,) * 4
    with pytest.raises(StrategyError, match='lower case'):       # not silently taken as all
        resolve(' ALL@600000 ')


@pytest.mark.parametrize('spec, message', [
    ('spiral', 'unknown strategy'),
    ('all', 'needs a pressure'),
    ('all@4bar', 'malformed pressure'),
    ('all@50000', 'below ambient'),
    ('all@900000', 'above the supply'),
    ('custom@400000,400000', '2 pressures given'),
    ('custom@nan,1e5,1e5,1e5', 'not a finite'),
    ('none@400000', 'takes no pressure'),
])
def test_bad_commands_name_the_problem(spec, message):
    with pytest.raises(StrategyError, match=message):
        resolve(spec, supply=SUPPLY)


def make():
    return Injection(PiezoMap([AMBIENT_PA, SUPPLY], [0.0, 120.0]), SUPPLY, slew_pa_per_s=1e6)


def test_slew_rate_closed_form():
    inj = make()
    inj.request('b')
    dt, t = 0.02, 0.0
    while t < 0.5:
        sp = inj.step(dt)
        t += dt
        expect = min(400e3, AMBIENT_PA + 1e6 * t)
        assert np.allclose(sp, expect, rtol=1e-12)
    assert np.allclose(sp, 400e3)


def test_refused_command_keeps_previous_strategy():
    inj = make()
    inj.request('c')
    with pytest.raises(StrategyError):
        inj.request('all@2000000')
    assert inj.strategy.name == 'c'


def test_voltages_and_safe_state():
    inj = make()
    drv = SimDriver()
    inj.request('e')
    for _ in range(100):
        inj.step(0.02)
    v = inj.voltages()
    expect = 120.0 * (800.5e3 - AMBIENT_PA) / (SUPPLY - AMBIENT_PA)
    assert v[0] == 0.0 and v[2] == 0.0 and v[1] == pytest.approx(expect) and v[3] == pytest.approx(expect)
    inj.safe()
    drv.write(inj.voltages())
    assert np.all(drv.voltages == 0.0) and np.all(inj.setpoint == AMBIENT_PA)
    inj.step(1.0)
    assert np.all(inj.setpoint == AMBIENT_PA)


def test_piezo_map_rejects_bad_calibration():
    with pytest.raises(ValueError, match='increase'):
        PiezoMap([2e5, 1e5], [0, 1])
    with pytest.raises(ValueError, match='pairs'):
        PiezoMap([1e5], [0])
