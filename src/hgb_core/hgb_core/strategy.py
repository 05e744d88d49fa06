"""Pressurisation strategies of the hybrid gas bearing (the paper, section 4.4).

Orifice numbering (docs/interfaces.md): orifice k sits at angle (k - 1) * 90 deg,
measured in the bearing frame from +x (horizontal) towards +y (vertical, up),
which is also the spin direction.  Orifices 2 and 4 are the vertical pair,
1 and 3 the horizontal pair.

A strategy resolves to per-orifice feed pressures in Pa, absolute; an orifice at
(or below) ambient pressure is not fed (valve closed, no flow).

The paper writes its levels as "4, 6, 8 bar"; its CFD inlets are 400, 600 and
800.5 kPa against a 100 kPa outlet, so they are read as absolute pressures:
``PAPER_LEVELS``.

Command grammar (``/hgb/injection/command``, ``--strategy``)::

    NAME                       a preset: none, a, b, c, d, e
    NAME@PRESSURE              all, vertical, horizontal at PRESSURE (Pa, absolute)
    custom@P1,P2,P3,P4         per orifice (Pa, absolute)

A preset (a-e) is the paper's fixed definition and takes no pressure.  A
strategy is latched: it stays in force until another is commanded or the
actuators go to their safe state.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from . import setpoints
from .errors import CoreError
from .interfaces import N_ORIFICES
from .paper import PAPER_LEVELS

ORIFICE_ANGLES_DEG = (0.0, 90.0, 180.0, 270.0)
AMBIENT_PA = 101325.0
#: Which orifices each pattern feeds.
PATTERNS = {
    'none': (False, False, False, False),
    'all': (True, True, True, True),
    'vertical': (False, True, False, True),
    'horizontal': (True, False, True, False),
}
#: The paper's strategies a-e (Fig. 16-19, Table 5).
PAPER_STRATEGIES = {
    'a': ('none', None),
    'b': ('all', PAPER_LEVELS[4]),
    'c': ('vertical', PAPER_LEVELS[4]),
    'd': ('all', PAPER_LEVELS[8]),
    'e': ('vertical', PAPER_LEVELS[8]),
}


#: Longest command accepted (characters): custom@ with four pressures fits with room.
MAX_SPEC = 200


class StrategyError(CoreError):
    """A strategy that cannot be resolved; the message names the problem."""


@dataclass(frozen=True)
class Strategy:
    """A resolved strategy: its name and per-orifice feed pressures (Pa, absolute)."""

    name: str
    pressures: tuple[float, ...]

    def fed(self, ambient: float = AMBIENT_PA) -> tuple[bool, ...]:
        return tuple(p > ambient for p in self.pressures)

    def spec(self) -> str:
        """The command string that gives this strategy back."""
        return self.name


def _pressure(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise StrategyError(f'malformed pressure {text[:24]!r} (Pa, absolute, e.g. 400000)') from None
    if not np.isfinite(value):
        raise StrategyError(f'pressure {text[:24]!r} is not a finite number')
    return value


def check_pressures(pressures: Sequence[float] | np.ndarray, ambient: float = AMBIENT_PA, supply: float | None = None,
                    n: int = N_ORIFICES) -> tuple[float, ...]:
    """Validate per-orifice pressures: n finite values in [ambient, supply] (StrategyError)."""
    return setpoints.check_pressures(pressures, ambient, supply, n, StrategyError)


def resolve(spec: str, ambient: float = AMBIENT_PA, supply: float | None = None) -> Strategy:
    """Parse a strategy command (grammar in the module docstring) into pressures."""
    if not isinstance(spec, str):
        raise StrategyError(f'a strategy is a string, got {type(spec).__name__}')
    if len(spec) > MAX_SPEC:
        raise StrategyError(f'command of {len(spec)} characters is longer than any strategy ({MAX_SPEC})')
    text = spec.strip()
    name, sep, arg = text.partition('@')
    name = name.strip()
    if name != name.lower() and (name.lower() in PAPER_STRATEGIES or name.lower() in PATTERNS or name.lower() == 'custom'):
        raise StrategyError(f'strategy {name!r}: the names are lower case (did you mean {name.lower()!r}?)')
    if name in PAPER_STRATEGIES:
        pattern, level = PAPER_STRATEGIES[name]
        if sep:
            what = 'no orifice fed' if level is None else f'{pattern} orifices at {level:.0f} Pa'
            raise StrategyError(f'strategy {name} is the paper\'s preset ({what}) and takes no pressure; '
                                f'for another pressure use {"none" if level is None else pattern}@PRESSURE')
        return _apply(text, pattern, level, ambient, supply)
    if name == 'custom':
        if not sep:
            raise StrategyError('custom needs per-orifice pressures: custom@P1,P2,P3,P4 (Pa, absolute)')
        return Strategy(text, check_pressures([_pressure(a) for a in arg.split(',')], ambient, supply))
    if name in PATTERNS:
        if name == 'none':
            if sep:
                raise StrategyError('strategy none takes no pressure')
            return _apply(text, name, None, ambient, supply)
        if not sep:
            raise StrategyError(f'strategy {name} needs a pressure: {name}@PRESSURE (Pa, absolute)')
        return _apply(text, name, _pressure(arg), ambient, supply)
    known = ', '.join(list(PAPER_STRATEGIES) + list(PATTERNS) + ['custom'])
    shown = name if len(name) <= 20 else name[:17] + '...'
    raise StrategyError(f'unknown strategy {shown!r} (known: {known})')


def _apply(name, pattern, level, ambient, supply) -> Strategy:
    fed = PATTERNS[pattern]
    p = [level if f else ambient for f in fed]
    return Strategy(name, check_pressures(p, ambient, supply))
