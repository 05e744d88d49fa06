"""The ``replay`` backend of sensor_node: a recorded bag played back as the rig
(ROS-free; read with :class:`hgb_core.bags.BagReader`, damage tolerated).

The probe samples are served in their recorded order with their recorded
``index`` (a gap in the recording stays a gap), at the recorded sample rate
times ``rate`` of wall time; the speed, shaft angle and orifice pressures are the
recorded ones at the replayed sample's time.  At the end: again from the start
with ``loop`` (the index then jumps back: consumers see a restart), else the
stream stops and ``finished`` is true.
"""
from __future__ import annotations

import numpy as np

from hgb_core import interfaces as itf
from hgb_core.backend import BackendBase
from hgb_core.bags import BagReader
from hgb_core.errors import SensorError
from hgb_core.probe_codec import CodecError, decode_probe


class ReplaySource(BackendBase):
    """sensor_node's ``replay`` backend: a recorded bag served at ``rate`` x real time."""

    @classmethod
    def create(cls, p: dict, fs: float, ambient_pa: float) -> 'ReplaySource':
        return cls(p['replay.bag'], p['replay.rate'], p['replay.loop'])

    def __init__(self, path: str, rate: float = 1.0, loop: bool = False):
        if not path:
            raise SensorError('replay.bag is empty: name the bag to replay')
        reader = BagReader(path)
        blocks, joints, press = [], [], {}
        orifice = {s.name: k for k, s in enumerate(itf.ORIFICE_PRESSURE)}
        for m in reader.messages([itf.PROBE.name, itf.JOINT_STATE.name, *orifice]):
            if m.topic == itf.PROBE.name:
                try:
                    blocks.append(decode_probe(m.msg))
                except CodecError:
                    continue
            elif m.topic == itf.JOINT_STATE.name:
                v = itf.rotor_velocity(m.msg)
                if v is not None:
                    joints.append((m.msg.header.stamp.sec + 1e-9 * m.msg.header.stamp.nanosec, v))
            else:
                press.setdefault(orifice[m.topic], []).append((m.log_time_ns * 1e-9, float(m.msg.fluid_pressure)))
        if not blocks:
            raise SensorError(f'{path}: no readable probe blocks ({reader.damage.summary()})')
        # in recorded order: a bag of two records (the source restarted, index back to 0)
        # is served as recorded, never interleaved by index
        blocks.sort(key=lambda b: (b.stamp_ns, b.first_index))
        self.damage = reader.damage
        self.fs = blocks[0].fs
        self.x = np.concatenate([b.x for b in blocks])
        self.y = np.concatenate([b.y for b in blocks])
        self.angle = None if any(b.angle is None for b in blocks) else np.concatenate([b.angle for b in blocks])
        self.idx = np.concatenate([b.first_index + np.arange(b.n) for b in blocks])
        self.t = np.concatenate([b.stamp_ns * 1e-9 + np.arange(b.n) / b.fs for b in blocks])
        self.joints = np.array(joints) if joints else np.empty((0, 2))
        self.pressure_log = {k: np.array(v) for k, v in press.items()}
        self.rate, self.loop = float(rate), bool(loop)
        self.cursor = 0
        self.served = 0
        self.loops = 0
        self.finished = False
        self.phase = 0.0

    @property
    def index(self) -> int:
        return int(self.idx[min(self.cursor, self.idx.size - 1)])

    @property
    def now_s(self) -> float:
        """Recorded time of the next sample (s)."""
        return float(self.t[min(self.cursor, self.t.size - 1)])

    @property
    def speed_rpm(self) -> float:
        """The recorded speed at the replay's position (rpm); NaN when the bag has no
        rotor speed or a non-finite one there (unknown, never 0)."""
        if not self.joints.size:
            return float('nan')
        k = max(int(np.searchsorted(self.joints[:, 0], self.now_s)) - 1, 0)
        v = self.joints[k, 1]
        return float(abs(v) * 60 / (2 * np.pi)) if np.isfinite(v) else float('nan')

    def measured_pressures(self, default) -> np.ndarray:
        out = np.array(default, float)
        for k, log in self.pressure_log.items():
            j = max(int(np.searchsorted(log[:, 0], self.now_s)) - 1, 0)
            out[k] = log[j, 1]
        return out

    def skip(self, n: int) -> None:
        self.cursor = min(self.cursor + n, self.idx.size)
        self.served += n

    def block(self, n, pressures=None, speed_rpm=None, setpoint=None):
        """The next up to n recorded samples, never across a gap in the recording:
        (first_index, x, y, angle) or None when the replay has finished."""
        if self.cursor >= self.idx.size:
            if not self.loop:
                self.finished = True
                return None
            self.cursor = 0
            self.loops += 1
        s = self.cursor
        e = min(s + n, self.idx.size)
        jumps = np.nonzero(np.diff(self.idx[s:e]) != 1)[0]
        if jumps.size:
            e = s + int(jumps[0]) + 1
        self.cursor = e
        self.served += e - s
        if self.angle is not None:
            self.phase = float(self.angle[e - 1])
        return (int(self.idx[s]), self.x[s:e], self.y[s:e], None if self.angle is None else self.angle[s:e])

    def values(self) -> dict:
        return {'replay_position_s': round(self.now_s - float(self.t[0]), 3), 'replay_loops': self.loops,
                'replay_finished': self.finished}

    def problems(self):
        out = []
        if not self.damage.intact:
            out.append(('replay_damage', 'warn', f'replayed bag is damaged: {self.damage.summary()}'))
        if self.finished:
            out.append(('replay_end', 'warn', 'replay finished: no more probe data'))
        return out
