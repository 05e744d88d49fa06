"""Arguments and parsers shared by the hgb-model commands (speeds, numbers, the
bearing options), so that the command modules import this one and not each other."""
from __future__ import annotations

import argparse

import numpy as np
from hgb_core.cli_common import UsageError, finite_type

from .bearing import DEFAULT_GRID, BearingModel
from .geometry import INJECTION_MODELS, Bearing, parse_grid

__all__ = ['UsageError', 'numbers', 'speed_range', 'add_bearing_args', 'bearing_from_args', 'model_from_args',
           'MAX_SPEEDS', 'MAX_RPM']


def numbers(text: str, n: int | None = None, what: str = 'value') -> list[float]:
    try:
        vals = [float(v) for v in text.split(',')]
    except ValueError:
        raise UsageError(f'malformed {what} {text!r} (comma-separated numbers)') from None
    if n is not None and len(vals) != n:
        raise UsageError(f'{what} wants {n} comma-separated numbers, got {len(vals)}')
    if not all(np.isfinite(vals)):
        raise UsageError(f'{what} {text!r} is not finite')
    return vals


#: Most speeds a sweep may have (each is a bearing solve or a rotor eigen-problem).
MAX_SPEEDS = 2000
#: Highest speed the tools accept (rpm): twice the rig's 40000 rpm design range.
MAX_RPM = 80000.0


def speed_range(text: str) -> np.ndarray:
    try:
        a, b, c = (float(v) for v in text.split(':'))
    except ValueError:
        raise UsageError(f'malformed speeds {text!r} (START:STOP:STEP in rpm)') from None
    if not all(np.isfinite((a, b, c))):
        raise UsageError(f'speeds {text!r} are not finite')
    if not (c > 0 and b >= a >= 0):
        raise UsageError(f'speeds {text!r}: need 0 <= START <= STOP and STEP > 0')
    if b > MAX_RPM:
        raise UsageError(f'speeds {text!r}: STOP above the limit of {MAX_RPM:.0f} rpm')
    n = int(np.floor((b - a) / c + 1e-9)) + 1
    if n > MAX_SPEEDS:
        raise UsageError(f'speeds {text!r} give {n} speeds, more than the limit of {MAX_SPEEDS} (use a larger STEP)')
    return a + c * np.arange(n)


def add_bearing_args(p: argparse.ArgumentParser) -> None:
    p.add_argument('--bearing', metavar='FILE', help='bearing YAML (default: the rig bearing)')
    p.add_argument('--grid', default=f'{DEFAULT_GRID[0]}x{DEFAULT_GRID[1]}', metavar='NTHETAxNZ',
                   help='finite-volume cells around x along (default %(default)s)')
    p.add_argument('--injection-model', default=None, choices=INJECTION_MODELS,
                   help='feed restrictor law (default: the bearing file\'s; the rig\'s is orifice)')
    p.add_argument('--feed-volume', type=finite_type('--feed-volume', 0.0, 1e-6), default=None, metavar='M3',
                   help='pocket volume between restrictor and film of every orifice (m^3; default: the '
                        'bearing file\'s)')


def bearing_from_args(a) -> Bearing:
    """The bearing of --bearing with --feed-volume applied."""
    bearing = Bearing.from_file(a.bearing)
    if getattr(a, 'feed_volume', None) is not None:
        bearing = bearing.with_orifices(pocket_volume=a.feed_volume)
    return bearing


def model_from_args(a) -> BearingModel:
    return BearingModel(bearing_from_args(a), parse_grid(a.grid), a.injection_model)
