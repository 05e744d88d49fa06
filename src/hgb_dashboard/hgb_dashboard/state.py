"""What the dashboard shows, ROS-free: bounded ring buffers of the probe signals (and
the encoder angle), the latest speed, setpoints and pressures, the identified and
predicted modes accumulated for the Campbell diagram and the damping history, the 1X
and 2X vectors against speed (:func:`hgb_core.orders.window_vectors` on the last
:data:`ORDER_REVOLUTIONS` revolutions), the full spectrum of x + i y (forward whirl at
positive, backward at negative frequencies), each node's ``/diagnostics`` status, and
when each input was last seen (stale inputs are marked, never shown as good).

Every buffer is sized in seconds (or in points for the session histories) when
the state is made, so memory stays bounded whatever the session's length.  All
times are seconds: ``now`` arguments are a monotonic clock (staleness), sample
stamps are ROS time (s since the epoch).  Thread-safe: the node's executor
thread writes, the page's callbacks read (one lock).
"""
from __future__ import annotations

import json
import math
import threading
from dataclasses import dataclass, field

import numpy as np
from scipy import signal

from hgb_core.errors import IdentificationError
from hgb_core.interfaces import N_ORIFICES
from hgb_core.modal import TWO_PI
from hgb_core.orders import lag_deg, unwrap_angle, window_vectors

#: ``/diagnostics`` levels by their byte value, and STALE for a status not renewed in time
LEVELS = ('OK', 'WARN', 'ERROR', 'STALE')
#: the spectrum's band (Hz) and resolution (Hz) on the page
SPECTRUM_MAX_HZ = 1000.0
SPECTRUM_RESOLUTION_HZ = 2.0
#: revolutions of the live 1X/2X window (hgb-runup's default), and the orders shown
ORDER_REVOLUTIONS = 16
ORDERS = (1, 2)
#: the injection state's command time is rounded to the millisecond (s)
ANSWER_ROUNDING_S = 1e-3


class Ring:
    """A fixed-capacity ring of rows of ``width`` floats: append blocks, read the last n
    in order.  ``total`` counts every row ever appended (the page's stream cursor)."""

    def __init__(self, capacity: int, width: int):
        self.data = np.full((max(int(capacity), 1), width), np.nan)
        self.total = 0

    @property
    def capacity(self) -> int:
        return self.data.shape[0]

    def append(self, rows: np.ndarray) -> None:
        rows = np.atleast_2d(np.asarray(rows, float))
        skipped = max(rows.shape[0] - self.capacity, 0)      # overwritten in this very block
        rows = rows[skipped:]
        n = rows.shape[0]
        i = (self.total + skipped) % self.capacity
        first = min(n, self.capacity - i)
        self.data[i:i + first] = rows[:first]
        self.data[:n - first] = rows[first:]
        self.total += skipped + n

    def last(self, n: int) -> np.ndarray:
        """The last ``min(n, held)`` rows, oldest first (a copy)."""
        n = int(min(n, self.total, self.capacity))
        if n <= 0:
            return self.data[:0].copy()
        idx = (self.total - n + np.arange(n)) % self.capacity
        return self.data[idx]

    def since(self, total: int, limit: int) -> tuple[np.ndarray, int]:
        """Rows appended after the cursor ``total`` (at most ``limit``, the newest), and the new cursor."""
        return self.last(min(self.total - int(total), limit)), self.total


@dataclass
class Mode:
    """One mode as the page shows it (Hz, -, +1 forward / -1 backward)."""

    frequency_hz: float
    damping_factor: float
    whirl: int
    frequency_std_hz: float = math.nan
    damping_std: float = math.nan

    def as_dict(self, with_std: bool) -> dict:
        d = {'frequency_hz': self.frequency_hz, 'damping_factor': self.damping_factor,
             'whirl': 'forward' if self.whirl >= 0 else 'backward'}
        if with_std:
            d.update(frequency_std_hz=self.frequency_std_hz, damping_std=self.damping_std)
        return d


def modes_of(table: dict[str, np.ndarray]) -> list[Mode]:
    """The modes of an identification or prediction table (hgb_core.interfaces), rows
    with a non-finite frequency or damping dropped."""
    f, z = np.asarray(table.get('frequency_hz', ())), np.asarray(table.get('damping_factor', ()))
    n = min(f.size, z.size)
    w = np.asarray(table.get('whirl', np.ones(n)))
    fs = np.asarray(table.get('frequency_std_hz', np.full(n, np.nan)))
    zs = np.asarray(table.get('damping_std', np.full(n, np.nan)))
    return [Mode(float(f[i]), float(z[i]), 1 if w[i] >= 0 else -1, float(fs[i]), float(zs[i]))
            for i in range(n) if math.isfinite(f[i]) and math.isfinite(z[i])]


@dataclass
class Health:
    level: int
    message: str
    values: dict
    seen: float


@dataclass
class Limits:
    """How long each input may be silent before it is stale (s), and the buffers' sizes."""

    probe_stale_s: float = 1.0
    state_stale_s: float = 3.0            # speed, pressures: published at 10-50 Hz
    diagnostics_stale_s: float = 3.5      # 1 Hz statuses: three missed
    trace_s: float = 2.0                  # probe samples kept (s): traces, orbit, spectrum
    spectrogram_s: float = 300.0          # waterfall history (s)
    spectrogram_step_s: float = 2.0       # one waterfall row per step (s)
    history_points: int = 20000           # Campbell / damping points kept per kind
    order_step_s: float = 0.5             # one 1X/2X point per step (s)


@dataclass
class DashboardState:
    """The dashboard's model of the rig (see the module docstring)."""

    fs_max: float = 20000.0
    limits: Limits = field(default_factory=Limits)
    guard_damping: float = 0.02

    def __post_init__(self):
        L = self.limits
        self.lock = threading.Lock()
        self.probe = Ring(int(self.fs_max * L.trace_s), 4)      # t (s, ROS time), x, y (m), angle (rad; NaN: none)
        self.fs: float | None = None
        self.freqs = np.arange(0.0, SPECTRUM_MAX_HZ + 1e-9, SPECTRUM_RESOLUTION_HZ)
        self.waterfall = Ring(int(L.spectrogram_s / L.spectrogram_step_s), self.freqs.size + 1)
        self._last_row = -math.inf
        # 1X/2X history: t (s, ROS time), speed (rpm), then per order and probe x, y the vector's re, im (m pk)
        self.orders = Ring(L.history_points, 2 + 4 * len(ORDERS))
        self._last_order = -math.inf
        self.orders_note = 'no encoder angle yet'
        self.seen: dict[str, float] = {}
        self.speed_rpm: float | None = None
        self.setpoints_pa: list[float] | None = None
        self.pressures_pa: list[float | None] = [None] * N_ORIFICES
        self.voltages_v: list[float] | None = None
        self.identified: list[Mode] = []
        self.predicted: list[Mode] = []
        # Campbell / damping histories: t (s, ROS time), speed (rpm), f (Hz), f_std, zeta, zeta_std, whirl
        self.campbell_identified = Ring(L.history_points, 7)
        self.campbell_predicted = Ring(L.history_points, 7)
        self.health: dict[str, Health] = {}
        self.injection = {'strategy': None, 'held_by': None, 'lifecycle': None, 'safe': None, 'last_command': None,
                          'last_result': None}
        self.answered_s = 0.0           # the newest command time the injection's state answered (s, epoch)
        self.campaign: dict | None = None
        self.last_stamp: float | None = None

    # --- inputs (the node's callbacks) ------------------------------------------------
    def add_probe(self, stamp_s: float, fs: float, x: np.ndarray, y: np.ndarray, now: float,
                  angle: np.ndarray | None = None) -> None:
        """A probe block: first sample at ``stamp_s`` (s), rate ``fs`` (Hz), x, y (m), the
        encoder angle (rad, or None)."""
        t = stamp_s + np.arange(np.size(x)) / fs
        a = np.full(t.size, np.nan) if angle is None else angle
        with self.lock:
            self.probe.append(np.column_stack([t, x, y, a]))
            self.fs = float(fs)
            self.last_stamp = float(t[-1])
            self.seen['probe'] = now

    def set_speed(self, rpm: float, now: float) -> None:
        with self.lock:
            self.speed_rpm, self.seen['speed'] = float(rpm), now

    def set_setpoints(self, pa, now: float) -> None:
        with self.lock:
            self.setpoints_pa, self.seen['setpoint'] = [float(v) for v in pa], now

    def set_voltages(self, v, now: float) -> None:
        """The piezo voltages the injection node wrote (V)."""
        with self.lock:
            self.voltages_v, self.seen['voltage'] = [float(x) for x in v], now

    def set_pressure(self, k: int, pa: float, now: float) -> None:
        """Measured orifice pressure, orifice k = 1..4 (Pa, absolute)."""
        with self.lock:
            self.pressures_pa[k - 1], self.seen[f'pressure_{k}'] = float(pa), now

    def set_modes(self, kind: str, table: dict[str, np.ndarray], stamp_s: float, now: float) -> None:
        """An identified (``kind='identified'``) or predicted table: the current modes, and a
        point of each in the Campbell and damping histories at the current speed."""
        ms = modes_of(table)
        with self.lock:
            setattr(self, kind, ms)
            self.seen[kind] = now
            ring = self.campbell_identified if kind == 'identified' else self.campbell_predicted
            if ms and self.speed_rpm is not None:
                ring.append([[stamp_s, self.speed_rpm, m.frequency_hz, m.frequency_std_hz, m.damping_factor,
                              m.damping_std, m.whirl] for m in ms])

    def set_diagnostics(self, name: str, level: int, message: str, values: dict, now: float) -> None:
        """One ``/diagnostics`` status: a node's health (and the supervisor's guard level)."""
        node = name.split(': ')[-1]
        with self.lock:
            self.health[node] = Health(int(level), str(message), dict(values), now)
            if node == 'supervisor_node' and 'damping_margin' in values:
                try:
                    self.guard_damping = float(values['damping_margin'])
                except ValueError:
                    pass

    def set_injection_state(self, st, now: float) -> None:
        """The injection node's latched state (:class:`hgb_core.state.InjectionState`)."""
        with self.lock:
            result = st.last_result + (f' ({st.last_reason})' if st.last_reason else '')
            self.injection.update(strategy=st.strategy, held_by=st.held_by or '-', lifecycle=st.lifecycle,
                                  safe=st.safe, last_command=st.last_command or None, last_result=result or None)
            self.answered_s = max(self.answered_s, float(st.last_command_time))

    def set_command(self, spec: str, now: float, sent_s: float | None = None) -> None:
        """A command seen on the injection topic, ``sent`` until the injection's state answers
        it.  ``sent_s``: its source time (s, epoch, the publisher's clock); one the state has
        answered already (its ``last_command_time`` not older: the two topics' messages come
        in either order) leaves the answer shown; with no ``sent_s``, not answered yet."""
        with self.lock:
            if sent_s is not None and self.answered_s + ANSWER_ROUNDING_S >= sent_s:
                return
            self.injection.update(last_command=str(spec)[:200], last_result='sent')

    def set_campaign(self, text: str, now: float) -> None:
        with self.lock:
            try:
                step = json.loads(text)
                self.campaign = step if isinstance(step, dict) else {'event': str(step)}
            except ValueError:
                self.campaign = {'event': 'unreadable', 'text': str(text)[:200]}
            self.seen['campaign'] = now

    # --- what the page reads -------------------------------------------------------------
    def stale(self, what: str, now: float) -> bool:
        """True when an input was never seen or is older than its limit."""
        t = self.seen.get(what)
        L = self.limits
        limit = L.probe_stale_s if what == 'probe' else L.state_stale_s
        return t is None or now - t > limit

    def level_of(self, node: str, now: float) -> str:
        h = self.health.get(node)
        if h is None or now - h.seen > self.limits.diagnostics_stale_s:
            return 'STALE'
        return LEVELS[min(max(h.level, 0), 3)]

    def samples(self, seconds: float) -> np.ndarray:
        """The last ``seconds`` of probe samples: rows t, x, y."""
        with self.lock:
            n = int(round(seconds * (self.fs or self.fs_max)))
            return self.probe.last(n)

    def spectrum(self, seconds: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
        """The probes' power spectral density (m^2/Hz, x + y) on 0..1 kHz by Welch's
        method over the last ``seconds``, at :data:`SPECTRUM_RESOLUTION_HZ`; empty if too few samples."""
        rows = self.samples(seconds)
        fs = self.fs
        n = int(fs / SPECTRUM_RESOLUTION_HZ) if fs else 0
        if not fs or rows.shape[0] < n or n < 8:
            return self.freqs, np.full(self.freqs.size, np.nan)
        f, px = signal.welch(rows[:, 1:3], fs, nperseg=n, axis=0, detrend='constant')
        p = px.sum(axis=1)
        return self.freqs, np.interp(self.freqs, f, p)

    def update_waterfall(self, now: float) -> bool:
        """A new waterfall row every ``spectrogram_step_s`` (True when one was added)."""
        if now - self._last_row < self.limits.spectrogram_step_s or self.stale('probe', now):
            return False
        _, p = self.spectrum(self.limits.spectrogram_step_s)
        if not np.all(np.isfinite(p)):
            return False
        self._last_row = now
        with self.lock:
            self.waterfall.append(np.r_[self.last_stamp or 0.0, p][None, :])
        return True

    def full_spectrum(self, seconds: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
        """The full spectrum: the PSD of x + i y (m^2/Hz) on -1..1 kHz by Welch's method over
        the last ``seconds`` at :data:`SPECTRUM_RESOLUTION_HZ`; a forward whirl at +f, a
        backward one at -f; NaN if too few samples."""
        rows = self.samples(seconds)
        fs = self.fs
        n = int(fs / SPECTRUM_RESOLUTION_HZ) if fs else 0
        f = np.r_[-self.freqs[:0:-1], self.freqs]
        if not fs or rows.shape[0] < n or n < 8:
            return f, np.full(f.size, np.nan)
        fz, pz = signal.welch(rows[:, 1] + 1j * rows[:, 2], fs, nperseg=n, detrend='constant', return_onesided=False)
        k = np.argsort(fz)
        return f, np.interp(f, fz[k], pz[k])

    def update_orders(self, now: float) -> bool:
        """A 1X/2X point every ``order_step_s`` from the last :data:`ORDER_REVOLUTIONS`
        revolutions (True when one was added; :attr:`orders_note` says why not)."""
        if now - self._last_order < self.limits.order_step_s or self.stale('probe', now):
            return False
        self._last_order = now
        rows = self.samples(self.limits.trace_s)
        ok = np.isfinite(rows[:, 3])
        if not ok.any():
            self.orders_note = 'no encoder angle in the probe blocks'
            return False
        bad = np.flatnonzero(~ok)
        if bad.size:                                   # the samples since the angle was last missing
            rows = rows[bad[-1] + 1:]
        try:
            phi = unwrap_angle(rows[:, 3])
        except IdentificationError as exc:
            self.orders_note = str(exc)
            return False
        turns = (phi[-1] - phi) / TWO_PI
        i0 = int(np.searchsorted(-turns, -ORDER_REVOLUTIONS))     # the first sample within the last revolutions
        fs = self.fs or self.fs_max
        if turns[0] < ORDER_REVOLUTIONS or rows.shape[0] - i0 < 8 * max(ORDERS) * ORDER_REVOLUTIONS:
            self.orders_note = f'fewer than {ORDER_REVOLUTIONS} revolutions in the last {rows.shape[0] / fs:.1f} s'
            return False
        w = rows[i0:]
        tc, speed, X, _ = window_vectors(w[:, 0], phi[i0:], w[:, 1], w[:, 2], ORDERS)
        with self.lock:
            self.orders.append(np.r_[tc, speed, np.stack([X.real, X.imag], axis=-1).ravel()][None, :])
        self.orders_note = ''
        return True

    def order_vectors(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The 1X/2X history: times (s), speeds (rpm), vectors (point, order, probe; complex m pk)."""
        with self.lock:
            h = self.orders.last(self.orders.capacity)
        return h[:, 0], h[:, 1], order_vectors_of(h)

    def margin(self) -> float | None:
        """The least identified damping factor minus the supervisor's guard level (-)."""
        with self.lock:
            z = [m.damping_factor for m in self.identified]
            return None if not z else min(z) - self.guard_damping

    def snapshot(self, now: float, stamp: float) -> dict:
        """``GET /state.json``: what the page shows now (the contract of docs/dashboard.md)."""
        with self.lock:
            stale = self.stale('probe', now)
            return {
                'stamp': stamp,
                'speed_rpm': None if self.stale('speed', now) else self.speed_rpm,
                'stale': stale,
                'identified': [m.as_dict(True) for m in self.identified],
                'predicted': [m.as_dict(False) for m in self.predicted],
                'injection': {**self.injection, 'setpoints_pa': self.setpoints_pa},
                'health': {node: {'level': self.level_of(node, now), 'message': h.message}
                           for node, h in sorted(self.health.items())},
                'probe': {'sample_rate_hz': self.fs, 'last_sample_stamp': self.last_stamp,
                          'age_s': None if 'probe' not in self.seen else now - self.seen['probe']},
                'identified_stale': self.stale('identified', now),
                'voltages_v': self.voltages_v,
                'pressures_pa': [None if self.stale(f'pressure_{k}', now) else p
                                 for k, p in enumerate(self.pressures_pa, start=1)],
                'guard_damping': self.guard_damping,
                'campaign': self.campaign,
                'order_1x': self._order_1x(stale),
            }

    def order_1x(self, now: float) -> dict | None:
        """The latest 1X vectors, as ``/state.json``'s ``order_1x`` has them."""
        with self.lock:
            return self._order_1x(self.stale('probe', now))

    def _order_1x(self, stale: bool) -> dict | None:
        """The latest 1X vectors (m pk, degrees of lag from the keyphasor) for the snapshot;
        None when the probes are stale or no point was made in the last three steps."""
        if stale or self.orders.total == 0 or self.last_stamp is None:
            return None
        h = self.orders.last(1)[0]
        if self.last_stamp - h[0] > 3 * self.limits.order_step_s + ORDER_REVOLUTIONS * 60 / max(h[1], 1.0):
            return None
        v = order_vectors_of(h[None, :])[0, ORDERS.index(1)]          # the 1X, probes x and y
        return {'speed_rpm': float(h[1]), **{q: {'amplitude_m': float(abs(v[i])),
                                                 'lag_deg': float(lag_deg(v[i]))}
                                             for i, q in enumerate('xy')}}


def order_vectors_of(rows: np.ndarray) -> np.ndarray:
    """The vectors (row, order, probe; complex m pk) of 1X/2X history rows (t, speed, then per
    order and probe the re and im parts, as :meth:`DashboardState.update_orders` packs them)."""
    v = rows[:, 2:].reshape(-1, len(ORDERS), 2, 2)
    return v[..., 0] + 1j * v[..., 1]


__all__ = ['DashboardState', 'LEVELS', 'Limits', 'Mode', 'Ring', 'modes_of', 'order_vectors_of']
