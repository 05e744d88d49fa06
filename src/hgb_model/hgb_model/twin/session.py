"""The twin run block by block (ROS-free): :class:`TwinSession` holds or ramps the
speed, fires impacts and interpolates the modal model of :mod:`hgb_model.twin`;
:class:`PointWorker` computes modal points off a real-time generator's thread."""
from __future__ import annotations

import numpy as np

from hgb_core.modal import TWO_PI
from .model import ModalPoint, TwinConfig, TwinModel, TwinRig

#: An impact hammer's impulse on the disc (N s): about 100 N over 1 ms.  At 0.01 N s the
#: free decays drowned in the ambient response (no impact found in 12 s at 2 s periods).
IMPULSE_NS = 0.1


class TwinSession:
    """The twin run block by block: speed held or ramped towards a target, feed
    pressures, impacts every ``impact_period`` s, the modal model interpolated in
    speed between points ``speed_step`` rpm apart.

    ``points(speed, pressures)`` supplies modal points; it may return None for a
    point not computed yet (the node's worker computes them off the probe timer),
    then the nearest point available is used, or the current one.
    """

    def __init__(self, model: TwinModel, config: TwinConfig, speed_rpm: float, pressures=None,
                 ramp_rpm_per_s: float = 0.0, target_rpm: float | None = None, impact_period: float = 0.0,
                 impulse_ns: float = IMPULSE_NS, speed_step: float = 250.0, points=None):
        self.model, self.config = model, config
        self.points = points or model.point
        self.pressures = None if pressures is None else tuple(float(v) for v in pressures)
        self.ramp = abs(float(ramp_rpm_per_s))
        self.target = float(speed_rpm if target_rpm is None else target_rpm)
        self.step_rpm = float(speed_step)
        self.impact_period, self.impulse = float(impact_period), float(impulse_ns)
        self.next_impact = self.impact_period if self.impact_period > 0 else np.inf
        first = self._point(float(speed_rpm))
        if first is None:
            first = model.point(float(speed_rpm), self.pressures)
        self.rig = TwinRig(config, first, model.clearance, speed_rpm)
        self.current = first
        self.up_to_date = True

    def _grid(self, s: float) -> tuple[float, float, float]:
        lo = np.floor(s / self.step_rpm) * self.step_rpm
        return lo, lo + self.step_rpm, (s - lo) / self.step_rpm

    #: grid points asked for ahead of a ramp, so that they are computed before it gets there
    PREFETCH = 2

    def _point(self, s: float) -> ModalPoint | None:
        if self.ramp == 0 and s == self.target:
            return self.points(s, self.pressures)
        lo, hi, w = self._grid(s)
        if self.ramp > 0 and s != self.target:
            # the points the ramp reaches next, farthest first: a worker serving the newest
            # request first computes them after the two in use (a real rig has no lag here)
            up = self.target > s
            for k in range(self.PREFETCH, 0, -1):
                ahead = (hi if up else lo) + (k if up else -k) * self.step_rpm
                if min(s, self.target) - self.step_rpm <= ahead <= max(s, self.target) + self.step_rpm:
                    self.points(ahead, self.pressures)
        a, b = self.points(lo, self.pressures), self.points(hi, self.pressures)
        if a is None or b is None:
            return a or b
        return a.blend(b, w)

    def set_pressures(self, pressures) -> None:
        self.pressures = None if pressures is None else tuple(float(v) for v in pressures)

    def step(self, n: int):
        """The next n samples: x, y, angle, speed (rpm, per sample), touched down."""
        rig, T = self.rig, n / self.config.fs
        s = rig.speed_rpm
        accel = 0.0
        if self.ramp > 0 and s != self.target:
            accel = np.sign(self.target - s) * self.ramp
            if abs(self.target - s) < self.ramp * T:          # arrive within this block
                accel = (self.target - s) / T
        p = self._point(s)
        if p is not None:
            self.current = p
        # the modes in use are those of the operating point applied (else the model's
        # worker has not computed it yet and the twin runs on the last point it had)
        self.up_to_date = p is not None and p.pressures == self.pressures
        rig.set_point(self.current, s, accel)
        t_block = rig.index / self.config.fs
        if t_block >= self.next_impact:
            rig.impact(self.impulse, float(rig.rng.uniform(0, TWO_PI)))
            self.next_impact += self.impact_period
        speeds = s + accel * np.arange(n) / self.config.fs
        x, y, angle, touched = rig.step(n)
        if self.ramp > 0 and abs(rig.speed_rpm - self.target) < 1e-9 * max(self.target, 1.0):
            rig.speed_rpm = self.target
        return x, y, angle, speeds, touched


class PointWorker:
    """Computes modal points in a background thread, so that a real-time generator
    never waits for the model: ``get(speed, pressures)`` returns a computed point or
    None (and asks for it); the newest requests are served first, stale ones dropped."""

    def __init__(self, model: TwinModel, max_pending: int = 8):
        import threading
        self.model = model
        self.max_pending = max_pending
        self._pending: list = []
        self._lock = threading.Lock()
        self._wake = threading.Event()
        self._stop = False
        self.computed = 0
        self.last_error: str | None = None
        self._thread = threading.Thread(target=self._run, name='twin-points', daemon=True)
        self._thread.start()

    def get(self, speed_rpm: float, pressures=None) -> ModalPoint | None:
        p = self.model.cached(speed_rpm, pressures)
        if p is None:
            key = (float(speed_rpm), None if pressures is None else tuple(pressures))
            with self._lock:
                if key in self._pending:
                    self._pending.remove(key)
                self._pending.append(key)
                del self._pending[:-self.max_pending]
            self._wake.set()
        return p

    @property
    def pending(self) -> int:
        return len(self._pending)

    def _run(self):
        while not self._stop:
            self._wake.wait(0.5)
            self._wake.clear()
            while not self._stop:
                with self._lock:
                    if not self._pending:
                        break
                    speed, pressures = self._pending.pop()
                try:
                    self.model.point(speed, pressures)
                    self.computed += 1
                except Exception as exc:  # noqa: BLE001 - reported by the node, the worker goes on
                    self.last_error = f'{type(exc).__name__}: {exc}'

    def close(self):
        self._stop = True
        self._wake.set()
        self._thread.join(timeout=2.0)
