"""Probe records from files: CSV (t,x,y), NPZ (t, x, y) and rosbag2 bags (directory or
.mcap) of the probe topic, split at gaps (ROS-free; bags read with
:class:`hgb_core.bags.BagReader`, which reads a damaged or cut bag up to the
damage and says what was lost)."""
from __future__ import annotations

import warnings
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from hgb_core import interfaces as itf
from hgb_core.bags import BagError, BagReader
from hgb_core.probe_codec import CodecError, decode_probe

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


def is_bag(path: Path) -> bool:
    """A rosbag2 bag: its directory, or one of its .mcap/.db3 files."""
    return path.is_dir() or path.suffix in ('.mcap', '.db3')


def load(path: str, fs: float | None = None, topic: str = itf.PROBE.name, span: tuple[float, float] | None = None,
         relative: bool = True) -> tuple[list[Record], list[Gap], dict | None]:
    """Records of a file, split at gaps (never bridged), the gaps found, and for a bag
    what the reader found (:class:`hgb_core.bags.BagDamage` as a dict; None otherwise).
    ``span`` (T0, T1): only the samples in [T0, T1), s from the first sample (``relative``)
    or since the epoch."""
    p = Path(path)
    if not p.exists():
        raise IdentificationError(f'{path}: no such file or directory')
    if is_bag(p):
        return _from_bag(p, topic, span, relative)
    if p.suffix == '.csv':
        t, x, y, angle = _from_csv(p)
    elif p.suffix == '.npz':
        t, x, y, angle = _from_npz(p)
    else:
        raise IdentificationError(f'{path}: unknown file type (CSV with t,x,y; .npz; rosbag2 directory or .mcap)')
    if span is not None and t.size:
        lo, hi = (v + (t[0] if relative else 0.0) for v in span)
        keep = (t >= lo) & (t < hi)
        if keep.sum() < 2:
            raise IdentificationError(f'{path}: the window {span[0]:g}:{span[1]:g} s holds no samples '
                                      f'(the record spans {t[-1] - t[0]:.3f} s)')
        t, x, y = t[keep], x[keep], y[keep]
        angle = None if angle is None or angle.size != keep.size else angle[keep]
    records, gaps = _split_times(t, x, y, fs, str(path), angle)
    return records, gaps, None


def _from_csv(p: Path):
    need = ['t', 'x', 'y']
    try:
        with open(p, encoding='utf-8') as f:
            header = [c.strip() for c in f.readline().strip().split(',')]
            missing = [c for c in need if c not in header]
            if missing:
                raise IdentificationError(f'{p}: missing column(s) {", ".join(missing)} (header must name t,x,y)')
            cols = [header.index(c) for c in need] + ([header.index('angle')] if 'angle' in header else [])
            with warnings.catch_warnings():
                warnings.simplefilter('ignore')           # numpy warns on an empty file; we say it below
                data = np.loadtxt(f, delimiter=',', ndmin=2, usecols=cols)
    except UnicodeDecodeError:
        raise IdentificationError(f'{p}: not a UTF-8 text CSV') from None
    except ValueError as exc:
        raise IdentificationError(f'{p}: malformed rows (every row needs the {len(header)} numeric columns '
                                  f'of the header: {" ".join(str(exc).split())[:120]})') from None
    if data.shape[0] == 0:
        raise IdentificationError(f'{p}: no data rows under the header')
    return data[:, 0], data[:, 1], data[:, 2], _angle(data[:, 3] if data.shape[1] > 3 else None)


def _angle(a):
    """An optional encoder-angle column: used where every sample has one."""
    return None if a is None or not np.all(np.isfinite(a)) else np.asarray(a, float)


def _from_npz(p: Path):
    try:
        with np.load(p, allow_pickle=False) as d:
            missing = [c for c in ('t', 'x', 'y') if c not in d]
            if missing:
                raise IdentificationError(f'{p}: missing array(s) {", ".join(missing)}')
            t, x, y = (np.asarray(d[k], float).ravel() for k in ('t', 'x', 'y'))
            angle = _angle(np.asarray(d['angle'], float).ravel()) if 'angle' in d else None
            return t, x, y, angle
    except IdentificationError:
        raise
    except Exception as exc:  # noqa: BLE001 - zipfile, pickle and format errors of a corrupt file
        raise IdentificationError(f'{p}: not a readable .npz of numeric arrays t, x, y '
                                  f'({type(exc).__name__})') from None


def _split_times(t, x, y, fs, name, angle=None):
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
        records.append(Record(x[start:end], y[start:end], fs, float(t[start]),
                              None if angle is None or angle.size != t.size else angle[start:end]))
        if end < t.size:
            gaps.append(Gap(float(t[b]), int(round(dt[b] / step)) - 1))
        start = end
    return records, gaps


def _from_bag(p: Path, topic: str, span=None, relative: bool = True):
    try:
        reader = BagReader(p)
        blocks, bad = [], []
        for m in reader.messages([topic]):
            try:
                blocks.append(decode_probe(m.msg))
            except CodecError as exc:
                bad.append(str(exc))
    except BagError as exc:
        raise IdentificationError(str(exc)) from None
    damage = reader.damage.to_dict()
    damage['corrupt_blocks'] = len(bad)
    if bad:
        damage['corrupt_block_reasons'] = sorted(set(bad))[:5]
    if topic not in reader.topics:
        topics = ', '.join(sorted(reader.topics)) or 'none'
        raise IdentificationError(f'{p}: no topic {topic} in the bag (topics: {topics}; {reader.damage.summary()})')
    if not blocks:
        raise IdentificationError(f'{p}: topic {topic} holds no readable probe blocks ({reader.damage.summary()}'
                                  + (f'; {len(bad)} corrupt: {bad[0]}' if bad else '') + ')')
    blocks.sort(key=lambda b: b.first_index)
    if span is not None:
        base = blocks[0].stamp_ns * 1e-9 if relative else 0.0
        lo, hi = span[0] + base, span[1] + base
        cut = []
        for b in blocks:                               # the blocks' samples inside [lo, hi)
            t = b.stamp_ns * 1e-9 + np.arange(b.n) / b.fs
            k = np.nonzero((t >= lo) & (t < hi))[0]
            if k.size == b.n:
                cut.append(b)
            elif k.size:
                cut.append(replace(b, stamp_ns=b.stamp_ns + int(round(k[0] / b.fs * 1e9)),
                                   first_index=b.first_index + int(k[0]), x=b.x[k], y=b.y[k],
                                   angle=None if b.angle is None else b.angle[k]))
        if not cut:
            raise IdentificationError(f'{p}: no probe samples in the selected span ({span[0]:g} to {span[1]:g} s'
                                      + (' from the first sample)' if relative else ' since the epoch)'))
        blocks = cut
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
    return records, gaps, damage


def _join(blocks) -> Record:
    x = np.concatenate([b.x for b in blocks])
    y = np.concatenate([b.y for b in blocks])
    angle = None if any(b.angle is None for b in blocks) else np.concatenate([b.angle for b in blocks])
    return Record(x, y, blocks[0].fs, blocks[0].stamp_ns * 1e-9, angle)
