"""The twin run block by block (ROS-free): :class:`TwinSession` holds or ramps the
speed, fires impacts and interpolates the modal model of :mod:`hgb_model.twin`;
:class:`PointWorker` computes modal points off a real-time generator's thread."""
from __future__ import annotations

import numpy as np

from hgb_core.modal import TWO_PI

from .model import ModalPoint, TwinConfig, TwinModel, TwinRig
from .ramp import interpolate

#: An impact hammer's impulse on the disc (N s): about 100 N over 1 ms.  At 0.01 N s the
#: free decays drowned in the ambient response (no impact found in 12 s at 2 s periods).
IMPULSE_NS = 0.1
#: The grid of a ramp's modal points (rpm apart): a cubic through them is within ~0.05
#: 1/s (7 mHz) of the exact eigenvalues between (before: 250 rpm, linear, 5x the points).
SPEED_STEP = 1250.0


class TwinSession:
    """The twin run block by block: speed held or ramped towards a target, feed
    pressures, impacts every ``impact_period`` s, the modal model interpolated in
    speed between points ``speed_step`` rpm apart.

    ``points(speed, pressures)`` supplies modal points; it may return None for a
    point not computed yet (the node's worker computes them off the probe timer),
    then the nearest point available is used, or the current one.
    """

    def __init__(self, model: TwinModel, config: TwinConfig, speed_rpm: float, pressures=None,  # noqa: PLR0913 - keyword options of a public entry point, each documented
                 ramp_rpm_per_s: float = 0.0, target_rpm: float | None = None, impact_period: float = 0.0,
                 impulse_ns: float = IMPULSE_NS, speed_step: float = SPEED_STEP, points=None):
        self.model, self.config = model, config
        self.points = points or model.point
        self.pressures = None if pressures is None else tuple(float(v) for v in pressures)
        self.ramp = abs(float(ramp_rpm_per_s))
        self.target = float(speed_rpm if target_rpm is None else target_rpm)
        self.step_rpm = float(speed_step)
        self.span = (min(float(speed_rpm), self.target), max(float(speed_rpm), self.target))
        self._window: tuple | None = None             # the last complete window of points: its key, them
        self.impact_period, self.impulse = float(impact_period), float(impulse_ns)
        self.next_impact = self.impact_period if self.impact_period > 0 else np.inf
        first = self._point(float(speed_rpm))
        if first is None:
            first = model.point(float(speed_rpm), self.pressures)
        self.rig = TwinRig(config, first, model.clearance, speed_rpm)
        self.current = first
        self.up_to_date = True

    def _grid(self, s: float) -> tuple[float, float]:
        lo = np.floor(s / self.step_rpm) * self.step_rpm
        return lo, lo + self.step_rpm

    #: grid points asked for ahead of a ramp, so that they are computed before it gets there
    PREFETCH = 2

    def _point(self, s: float) -> ModalPoint | None:
        """The modal model at speed s: the point itself while the speed holds at its
        target; on a ramp, the cubic through the four grid points around s (fewer at
        the ramp's ends: the grid covers the speeds the ramp spans, see
        :func:`~hgb_model.twin.model.interpolate`), or, while a worker has not computed
        them yet, the one of the two nearest it has."""
        if self.ramp == 0 and s == self.target:
            return self.points(s, self.pressures)
        self.span = (min(self.span[0], s, self.target), max(self.span[1], s, self.target))
        lo, hi = self._grid(s)
        step = self.step_rpm
        first, last = self._grid(self.span[0])[0], self._grid(self.span[1])[1]
        inside = lambda k: first - 1e-6 <= k <= last + 1e-6                 # noqa: E731
        window = [k for k in (lo - step, lo, hi, hi + step) if inside(k)]
        for k in (hi + 2 * step, lo - 2 * step):                # four where the span allows
            if len(window) < 4 and inside(k):
                window = sorted(window + [k])
        key = (tuple(window), self.pressures)
        if self._window is not None and self._window[0] == key:
            return interpolate(self._window[1], s)              # the same points as the last block
        if self.ramp > 0 and s != self.target:
            # the points the ramp reaches next, farthest first: a worker serving the newest
            # request first computes them after the ones in use (a real rig has no lag here)
            up = self.target > s
            for k in range(self.PREFETCH + 1, 1, -1):
                ahead = (hi + k * step) if up else (lo - k * step)
                if inside(ahead):
                    self.points(ahead, self.pressures)
        got = {k: self.points(k, self.pressures) for k in window}
        a, b = got.get(lo), got.get(hi)
        if a is None or b is None:
            return a or b
        pts = [p for p in got.values() if p is not None]
        self._window = (key, pts) if len(pts) == len(window) else None
        return interpolate(pts, s)

    def set_pressures(self, pressures) -> None:
        self.pressures = None if pressures is None else tuple(float(v) for v in pressures)

    def step(self, n: int):
        """The next n samples: x, y, angle, speed (rpm, per sample), touched down.  An
        impact due inside the block lands on its own sample (the block is split there)."""
        n = int(n)
        k = np.ceil(self.next_impact * self.config.fs - 1e-6) - self.rig.index   # inf: no impacts
        if 0 < k < n:
            k = int(k)
            a, b = self._step(k), self._step(n - k)
            angle = None if a[2] is None or b[2] is None else np.concatenate([a[2], b[2]])
            return (np.concatenate([a[0], b[0]]), np.concatenate([a[1], b[1]]), angle,
                    np.concatenate([a[3], b[3]]), a[4] or b[4])
        return self._step(n)

    def _step(self, n: int):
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
        if rig.index >= self.next_impact * self.config.fs - 1e-6:
            rig.impact(self.impulse, float(rig.impact_rng.uniform(0, TWO_PI)))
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
