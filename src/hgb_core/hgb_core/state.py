"""The graph's state topics (ROS-free): what a node is doing, latched, as a typed record.

``/hgb/injection/state`` and ``/hgb/sensor/readiness`` are ``std_msgs/String``
topics carrying one JSON object each (docs/interfaces.md), published on change
with the latched QoS, so that a late joiner gets the state at once and a reader
never parses ``/diagnostics`` key/values.  This module is their one codec: the
records, their fields and units, and the checks a decoded message passes.
"""
from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, fields

from .errors import CoreError

#: The injection node's states as the state topic names them: the lifecycle's, and
#: ``error`` (its error transition) and ``stopped`` (SIGINT/SIGTERM), both safe.
LIFECYCLE = ('unconfigured', 'inactive', 'active', 'finalized', 'error', 'stopped')
#: A command's outcomes: none yet, accepted, refused (the reason in ``last_reason``).
RESULTS = ('', 'accepted', 'refused')
#: The longest text field kept (characters): a command is echoed, never copied whole.
TEXT_CHARS = 200


class StateError(CoreError):
    """A state message that is not the documented JSON object; the message names the field."""


@dataclass(frozen=True)
class InjectionState:
    """What the injection node drives: its lifecycle state, the strategy in force
    (``none``: actuators safe), who holds it (``''``: nobody, commands accepted), the
    calibration drive (``test_orifice`` 1..4 at ``test_voltage`` V; 0: off), the last
    command (as echoed), its result and reason, its time (s since the epoch), and the
    number of commands refused since start."""

    lifecycle: str = 'unconfigured'
    strategy: str = 'none'
    held_by: str = ''
    test_orifice: int = 0
    test_voltage: float = 0.0
    last_command: str = ''
    last_result: str = ''
    last_reason: str = ''
    last_command_time: float = 0.0
    refused: int = 0

    @property
    def safe(self) -> bool:
        """The actuators at their safe voltage: no strategy driven and no calibration drive."""
        return self.lifecycle != 'active' or (self.strategy == 'none' and self.test_orifice == 0)


@dataclass(frozen=True)
class SensorReadiness:
    """Whether sensor_node's signals are those of the present operating point:
    ``up_to_date`` false while a simulated rig (the twin) still computes the modes of a
    new speed or setpoint (its response lags the commanded point); ``prefetched`` true
    once the modes along a requested run-up (``prefetch_to_rpm``, rpm; 0: none) are
    ready; ``points_pending``: modal points still to compute.  Hardware and table
    backends are always up to date."""

    backend: str = ''
    up_to_date: bool = True
    prefetched: bool = True
    prefetch_to_rpm: float = 0.0
    points_pending: int = 0


def encode(state: InjectionState | SensorReadiness) -> str:
    """The JSON text of a state record (keys in field order)."""
    return json.dumps(asdict(state), allow_nan=False)


def decode(text: str, kind: type) -> InjectionState | SensorReadiness:
    """A state record from its JSON text; :class:`StateError` names what is wrong
    (not JSON, not an object, an unknown key, a field of the wrong type or value)."""
    try:
        obj = json.loads(text)
    except (TypeError, ValueError) as exc:
        raise StateError(f'{kind.__name__}: not JSON text ({type(exc).__name__})') from None
    if not isinstance(obj, dict):
        raise StateError(f'{kind.__name__}: a JSON {type(obj).__name__}, not an object')
    known = {f.name: f for f in fields(kind)}
    extra = sorted(set(obj) - set(known))
    if extra:
        raise StateError(f'{kind.__name__}: unknown field(s) {", ".join(map(str, extra))[:TEXT_CHARS]}')
    defaults = kind()
    values = {}
    for name, v in obj.items():
        want = type(getattr(defaults, name))
        if want is float and isinstance(v, int) and not isinstance(v, bool):
            v = float(v)
        if type(v) is not want or (want is float and not math.isfinite(v)):
            raise StateError(f'{kind.__name__}.{name}: {want.__name__} expected, got {type(v).__name__}')
        values[name] = v[:TEXT_CHARS] if want is str else v
    state = kind(**values)
    _check(state)
    return state


def _check(state) -> None:
    if isinstance(state, InjectionState):
        if state.lifecycle not in LIFECYCLE:
            raise StateError(f'InjectionState.lifecycle: one of {", ".join(LIFECYCLE)}, got {state.lifecycle!r}')
        if state.last_result not in RESULTS:
            raise StateError(f'InjectionState.last_result: one of {RESULTS}, got {state.last_result!r}')
        if not 0 <= state.test_orifice <= 4 or state.refused < 0:
            raise StateError('InjectionState: test_orifice 0..4 and refused >= 0')
    elif state.points_pending < 0 or state.prefetch_to_rpm < 0:
        raise StateError('SensorReadiness: points_pending and prefetch_to_rpm >= 0')
