"""The injection supervisor's logic (ROS-free): follow a speed schedule of injection
pressures and guard against instability.

Modes: ``off`` (nothing is commanded: manual commands win), ``schedule`` (the band
of the schedule in force at the measured speed, with the schedule's hysteresis),
``guard`` (trip on a least damping factor of the identified modes below
``damping_margin``, or on a growth of the probe response faster than
``growth_rate`` 1/s to above ``growth_factor`` x its recent floor; on a trip
command the most stable pressures for the speed and hold them until an operator
resets), ``schedule+guard`` (both).

Every action is a command string for injection_node (``custom@P1,P2,P3,P4`` or a
strategy name), never a write around it, so all of the injection's limits still
apply.
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

from hgb_core.errors import InjectionError
from hgb_core.schedule import pressures_for

MODES = ('off', 'schedule', 'guard', 'schedule+guard')


def spec_of(pressures) -> str:
    return 'custom@' + ','.join(f'{float(p):.1f}' for p in pressures)


class GrowthDetector:
    """Growth of the probe response: the rms of x + i y (its mean removed) in windows
    of ``window_s``; the rate is the slope of log rms over the last ``fit_s`` s, the
    floor the lowest window level of the last ``memory_s`` s."""

    def __init__(self, window_s: float = 0.2, fit_s: float = 1.0, memory_s: float = 10.0):
        self.window_s, self.fit_s, self.memory_s = window_s, fit_s, memory_s
        self.levels: deque = deque()
        self._acc, self._n, self._t = [], 0, 0.0

    def feed(self, x, y, fs: float) -> None:
        z = np.asarray(x, float) + 1j * np.asarray(y, float)
        self._acc.append(z)
        self._n += z.size
        if self._n >= self.window_s * fs:
            w = np.concatenate(self._acc)
            self._acc, self._n = [], 0
            self._t += w.size / fs
            self.levels.append((self._t, float(np.sqrt(np.mean(np.abs(w - w.mean()) ** 2)))))
            while self.levels and self._t - self.levels[0][0] > self.memory_s:
                self.levels.popleft()

    def rate(self) -> float:
        pts = [(t, l) for t, l in self.levels if t > self._t - self.fit_s and l > 0]
        if len(pts) < 3:
            return 0.0
        t, l = np.array(pts).T
        return float(np.polyfit(t, np.log(l), 1)[0])

    def factor(self) -> float:
        if len(self.levels) < 3:
            return 1.0
        floor = min(l for _, l in self.levels)
        return self.levels[-1][1] / floor if floor > 0 else 1.0


@dataclass
class Supervisor:
    mode: str = 'off'
    schedule: dict | None = None
    guard_pressures: list | None = None           # most stable pressures when there is no schedule
    damping_margin: float = 0.02
    growth_rate: float = 2.0
    growth_factor: float = 3.0
    band: int | None = None
    tripped: bool = False
    reason: str = ''
    last_command: str = ''
    history: list = field(default_factory=list)

    def __post_init__(self):
        if self.mode not in MODES:
            raise InjectionError(f'mode {self.mode!r} unknown (known: {", ".join(MODES)})')
        if 'schedule' in self.mode and not (self.schedule and self.schedule.get('bands')):
            raise InjectionError(f'mode {self.mode} needs a schedule (schedule_file from hgb-model schedule)')
        if 'guard' in self.mode and self.schedule is None and self.guard_pressures is None:
            raise InjectionError('mode guard needs a schedule or guard_strategy for its most stable pressures')

    def _command(self, spec: str, why: str) -> str | None:
        if spec == self.last_command:
            return None
        self.last_command = spec
        self.history.append((spec, why))
        return spec

    def safest(self, speed_rpm: float) -> list:
        if self.schedule:
            return self.schedule['bands'][pressures_for(self.schedule, speed_rpm)]['pressures']
        return list(self.guard_pressures)

    def on_speed(self, speed_rpm: float) -> str | None:
        """The schedule's command at this speed (None: nothing to send)."""
        if self.mode == 'off' or self.tripped or 'schedule' not in self.mode or speed_rpm is None:
            return None
        self.band = pressures_for(self.schedule, speed_rpm, self.band)
        b = self.schedule['bands'][self.band]
        return self._command(spec_of(b['pressures']), f'schedule band {self.band} from {b["from_rpm"]:.0f} rpm')

    def on_damping(self, least_damping: float | None, speed_rpm: float) -> str | None:
        if least_damping is None or not np.isfinite(least_damping):
            return None
        if least_damping < self.damping_margin:
            return self.trip(f'least damping factor {least_damping:.4f} below the margin {self.damping_margin:g}',
                             speed_rpm)
        return None

    def on_growth(self, rate: float, factor: float, speed_rpm: float) -> str | None:
        if rate > self.growth_rate and factor > self.growth_factor:
            return self.trip(f'probe response growing at {rate:.1f} 1/s ({factor:.1f}x its floor)', speed_rpm)
        return None

    def trip(self, why: str, speed_rpm: float) -> str | None:
        if 'guard' not in self.mode or self.tripped:
            return None
        self.tripped, self.reason = True, f'{why} at {speed_rpm:.0f} rpm'
        return self._command(spec_of(self.safest(speed_rpm)), 'guard: ' + self.reason)

    def reset(self) -> None:
        self.tripped, self.reason, self.last_command = False, '', ''
