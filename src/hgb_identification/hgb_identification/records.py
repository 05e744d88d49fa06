"""Probe records from files: CSV (t,x,y), NPZ (t, x, y) and rosbag2 bags (directory or
.mcap) of the probe topic, split at gaps (ROS-free; bags read with rosbags)."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hgb_sensors import interfaces as itf
from hgb_sensors.probe_codec import CodecError, decode_probe

from .identify import IdentificationError


@dataclass
class Record:
    """Contiguous samples: x, y (m), angle (rad) or None, sample rate (Hz), start time (s)."""

    x: np.ndarray
    y: np.ndarray
    fs: float
    t0: float = 0.0
    angle: np.ndarray | None = None


@dataclass
class Gap:
    after_s: float               # time of the last sample before the gap (s)
    missing_samples: int


def load(path: str, fs: float | None = None, topic: str = itf.PROBE.name) -> tuple[list[Record], list[Gap]]:
    """Records of a file, split at gaps (never bridged), and the gaps found."""
    p = Path(path)
    if not p.exists():
        raise IdentificationError(f'{path}: no such file or directory')
    if p.is_dir() or p.suffix == '.mcap' or p.suffix == '.db3':
        return _from_bag(p, topic)
    if p.suffix == '.csv':
        t, x, y = _from_csv(p)
    elif p.suffix == '.npz':
        t, x, y = _from_npz(p)
    else:
        raise IdentificationError(f'{path}: unknown file type (CSV with t,x,y; .npz; rosbag2 directory or .mcap)')
    return _split_times(t, x, y, fs, str(path))


def _from_csv(p: Path):
    with open(p) as f:
        header = f.readline().strip().replace(' ', '').split(',')
    need = ['t', 'x', 'y']
    missing = [c for c in need if c not in header]
    if missing:
        raise IdentificationError(f'{p}: missing column(s) {", ".join(missing)} (header must name t,x,y)')
    try:
        data = np.loadtxt(p, delimiter=',', skiprows=1, ndmin=2)
    except ValueError as exc:
        raise IdentificationError(f'{p}: malformed numbers ({exc})') from None
    cols = [header.index(c) for c in need]
    return data[:, cols[0]], data[:, cols[1]], data[:, cols[2]]


def _from_npz(p: Path):
    with np.load(p) as d:
        missing = [c for c in ('t', 'x', 'y') if c not in d]
        if missing:
            raise IdentificationError(f'{p}: missing array(s) {", ".join(missing)}')
        return np.asarray(d['t'], float), np.asarray(d['x'], float), np.asarray(d['y'], float)


def _split_times(t, x, y, fs, name):
    if not (t.size == x.size == y.size) or t.size < 2:
        raise IdentificationError(f'{name}: t, x, y must have the same length (>= 2 samples)')
    for label, v in (('t', t), ('x', x), ('y', y)):
        bad = np.nonzero(~np.isfinite(v))[0]
        if bad.size:
            raise IdentificationError(f'{name}: {label} holds NaN or infinite samples (first at row {bad[0] + 1})')
    dt = np.diff(t)
    if np.any(dt <= 0):
        raise IdentificationError(f'{name}: times must increase (row {int(np.argmax(dt <= 0)) + 2})')
    step = 1.0 / fs if fs else float(np.median(dt))
    fs = fs or 1.0 / step
    breaks = np.nonzero(dt > 1.5 * step)[0]
    records, gaps = [], []
    start = 0
    for b in list(breaks) + [t.size - 1]:
        end = b + 1
        records.append(Record(x[start:end], y[start:end], fs, float(t[start])))
        if end < t.size:
            gaps.append(Gap(float(t[b]), int(round(dt[b] / step)) - 1))
        start = end
    return records, gaps


def _from_bag(p: Path, topic: str):
    from rosbags.highlevel import AnyReader
    try:
        reader = AnyReader([p])
        reader.open()
    except Exception as exc:  # noqa: BLE001 - rosbags raises several types for unreadable bags
        raise IdentificationError(f'{p}: not a readable rosbag2 bag ({exc})') from None
    try:
        conns = [c for c in reader.connections if c.topic == topic]
        if not conns:
            topics = ', '.join(sorted({c.topic for c in reader.connections})) or 'none'
            raise IdentificationError(f'{p}: no topic {topic} in the bag (topics: {topics})')
        blocks = []
        for conn, _, raw in reader.messages(connections=conns):
            try:
                blocks.append(decode_probe(reader.deserialize(raw, conn.msgtype)))
            except CodecError as exc:
                raise IdentificationError(f'{p}: {topic} message is not a probe block ({exc})') from None
    finally:
        reader.close()
    if not blocks:
        raise IdentificationError(f'{p}: topic {topic} holds no messages')
    blocks.sort(key=lambda b: b.first_index)
    records, gaps, cur = [], [], [blocks[0]]
    for b in blocks[1:]:
        last = cur[-1]
        if b.first_index == last.next_index and abs(b.fs - last.fs) < 1e-6 * b.fs:
            cur.append(b)
        elif b.first_index < last.next_index:
            continue                                        # repeated block
        else:
            records.append(_join(cur))
            gaps.append(Gap(cur[-1].stamp_ns * 1e-9 + (cur[-1].n - 1) / cur[-1].fs, b.first_index - last.next_index))
            cur = [b]
    records.append(_join(cur))
    return records, gaps


def _join(blocks) -> Record:
    x = np.concatenate([b.x for b in blocks])
    y = np.concatenate([b.y for b in blocks])
    angle = None if any(b.angle is None for b in blocks) else np.concatenate([b.angle for b in blocks])
    return Record(x, y, blocks[0].fs, blocks[0].stamp_ns * 1e-9, angle)
