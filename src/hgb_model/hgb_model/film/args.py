"""Arguments and parsers shared by the hgb-model commands (speeds, numbers, the
bearing options), so that the command modules import this one and not each other."""
from __future__ import annotations

import argparse
import sys

import numpy as np
from hgb_core.cli_common import UsageError, finite_type

from .bearing import DEFAULT_GRID, BearingModel
from hgb_core.provenance import provenance
from hgb_model.files import file_record, mixed_fits

from .geometry import INJECTION_MODELS, Bearing, BearingError, parse_grid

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
    p.add_argument('--pocket-volume', '--feed-volume', dest='pocket_volume',
                   type=finite_type('--pocket-volume', 0.0, 1e-6), default=None, metavar='M3',
                   help='pocket volume between restrictor and film of every orifice (m^3; default: the '
                        'bearing file\'s; --feed-volume is its older name)')


def bearing_from_args(a: argparse.Namespace) -> Bearing:
    """The bearing of --bearing with --pocket-volume applied."""
    bearing = Bearing.from_file(a.bearing)
    if getattr(a, 'pocket_volume', None) is not None:
        bearing = bearing.with_orifices(pocket_volume=a.pocket_volume)
    return bearing


def model_from_args(a: argparse.Namespace) -> BearingModel:
    """The bearing model of a command's options; a rotor and a bearing file from
    different fits get a warning on stderr."""
    warning = mixed_fits(getattr(a, 'rotor', None) or getattr(a, 'rotor_file', None), a.bearing)
    if warning:
        print(f'hgb-model: warning: {warning}', file=sys.stderr)
    return BearingModel(bearing_from_args(a), parse_grid(a.grid), a.injection_model)


def inputs(a: argparse.Namespace, tool: str = 'hgb-model') -> dict:
    """What a command's result comes from, for its JSON ``inputs`` (and reports): the
    command, the strategy or pressures, the bearing and rotor files with their SHA-256,
    the grid, the feed law, the pocket volume override, the toolkit's version."""
    out = {'command': getattr(a, 'command', None)}
    for key in ('strategy', 'pressures'):
        if getattr(a, key, None) is not None:
            out[key] = getattr(a, key)
    out['bearing'] = file_record(a.bearing, 'rig_bearing.yaml', BearingError)
    if hasattr(a, 'rotor'):
        out['rotor'] = file_record(a.rotor or getattr(a, 'rotor_file', None), 'rig_rotor.yaml', BearingError)
    out['grid'] = a.grid
    out['injection_model'] = a.injection_model or Bearing.from_file(a.bearing).injection_model
    if getattr(a, 'pocket_volume', None) is not None:
        out['pocket_volume'] = a.pocket_volume
    if getattr(a, 'measured_mode', None) is not None:
        out['measured_mode'] = a.measured_mode
    return provenance(tool, 'hgb_model', **out)
