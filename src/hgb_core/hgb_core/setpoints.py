"""Per-orifice injection pressures: the one check of a setpoint's values, shared by
the injection's command grammar and every node that receives setpoints (ROS-free)."""
from __future__ import annotations

from typing import Sequence

import numpy as np

from .errors import CoreError
from .interfaces import N_ORIFICES


class PressureError(CoreError):
    """Pressures outside what the bearing's feed can hold; the message names the problem."""


def check_pressures(pressures: Sequence[float] | np.ndarray, ambient: float, supply: float | None = None, n: int = N_ORIFICES,
                    error: type[Exception] = PressureError) -> tuple[float, ...]:
    """Validate per-orifice pressures: n finite values in [ambient, supply] (Pa, absolute);
    raises ``error`` naming the first problem."""
    try:
        p = tuple(float(v) for v in pressures)
    except (TypeError, ValueError):
        raise error('pressures must be numbers') from None
    if len(p) != n:
        raise error(f'{len(p)} pressures given, the bearing has {n} orifices')
    for k, v in enumerate(p, start=1):
        if not np.isfinite(v):
            raise error(f'orifice {k} pressure is not a finite number')
        if v < ambient - 1e-6:
            raise error(f'orifice {k} pressure {v:.7g} Pa is below ambient {ambient:.7g} Pa '
                        '(pressures are absolute; ambient means not fed)')
        if supply is not None and v > supply + 1e-6:
            # 7 significant digits: whole pascals at the rig's pressures, and a bounded
            # message for any float (1e300 Pa is not 300 digits long)
            raise error(f'orifice {k} pressure {v:.7g} Pa is above the supply {supply:.7g} Pa')
    return p
