"""What sensor_node needs of a sensor backend, and how it finds them (ROS-free).

A backend is the source behind ``sensor_node``'s topics: the simulated rig
(``table``), the digital twin (``twin``), a recorded bag (``replay``) or the rig's
NI-DAQmx acquisition (``daqmx``).  Each one is registered as an entry point of the
group :data:`GROUP` by the package that provides it, so sensor_node loads the twin
of hgb_model without importing hgb_model itself.  A backend class is built by
``cls.create(params, fs, ambient_pa)`` from the node's parameters (a dict), and then
has what :class:`SensorBackend` lists.  :class:`BackendBase` gives the optional
parts their neutral defaults.

Two kinds: a *served* backend (``timed = False``) computes samples on demand, the
node asking for ``block(n, ...)`` as its clock advances; a *timed* one (``timed =
True``, the hardware) acquires on its own clock and hands over what it has with
``take()``.
"""
from __future__ import annotations

from importlib import metadata
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np

from .errors import CoreError
from .state import SensorReadiness


class UnknownBackend(CoreError, KeyError):
    """No installed package registers a sensor backend of that name."""

#: The entry-point group of the sensor backends.
GROUP = 'hgb_sensors.backends'
#: Older backend names, kept as aliases.
ALIASES = {'sim': 'table', 'hardware': 'daqmx'}
#: The backends whose rotor speed is the parameter ``sim.speed_rpm`` (the simulated rigs).
SPEED_SET_BACKENDS = ('table', 'twin')

#: One problem a backend reports: (key, 'warn' | 'error', message).
Problem = tuple[str, str, str]


@runtime_checkable
class SensorBackend(Protocol):
    """The interface sensor_node uses.  Units: rad, rpm, Pa absolute, samples."""

    timed: ClassVar[bool]
    #: the sample rate (Hz) the backend imposes (a bag's, the DAQ's), or None: the node's
    fs: float | None

    @property
    def index(self) -> int:
        """Samples produced since the start."""

    @property
    def phase(self) -> float:
        """The rotor's angle now (rad)."""

    @property
    def speed_rpm(self) -> float:
        """The rotor's speed now (rpm; NaN when unknown)."""

    def problems(self) -> list[Problem]:
        """Problems since the last call."""

    def values(self) -> dict[str, Any]:
        """Backend-specific values for /diagnostics."""

    def readiness(self) -> SensorReadiness:
        """Whether the signals are those of the present operating point (the latched
        ``/hgb/sensor/readiness``; ``backend`` is filled in by the node)."""

    def condition(self) -> str | None:
        """A state that lasts only while it lasts (e.g. the twin's touchdown), or None."""

    def apply(self, name: str, value: Any) -> None:
        """A node parameter changed live."""

    def measured_pressures(self, lagged: np.ndarray) -> np.ndarray:
        """Orifice pressures to publish (Pa abs): measured or recorded where the
        backend has them (NaN: not wired), else the lagged setpoints it is given."""

    def supply_pressure(self, default: float) -> float:
        """Supply pressure to publish (Pa abs)."""

    def close(self) -> None:
        """Release the hardware or threads."""


class BackendBase:
    """Neutral defaults of the optional parts of :class:`SensorBackend`."""

    timed: ClassVar[bool] = False
    fs: float | None = None

    def problems(self) -> list[Problem]:
        return []

    def values(self) -> dict[str, Any]:
        return {}

    def readiness(self) -> SensorReadiness:
        return SensorReadiness()

    def condition(self) -> str | None:
        return None

    def apply(self, name: str, value: Any) -> None:
        return None

    def measured_pressures(self, lagged: np.ndarray) -> np.ndarray:
        return lagged

    def supply_pressure(self, default: float) -> float:
        return default

    def close(self) -> None:
        return None


def backend_names() -> list[str]:
    """The names of the installed backends."""
    return sorted({ep.name for ep in metadata.entry_points(group=GROUP)})


def load_backend(name: str) -> type:
    """The backend class registered under ``name`` (or its older alias).  Raises
    KeyError for a name no installed package registers, ImportError when its
    module's own dependencies are missing."""
    name = ALIASES.get(name, name)
    for ep in metadata.entry_points(group=GROUP):
        if ep.name == name:
            return ep.load()
    raise UnknownBackend(name)
