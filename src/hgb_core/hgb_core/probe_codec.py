"""The probe-block codec: numpy arrays to and from ``sensor_msgs/PointCloud2``.

Every producer and consumer of ``/hgb/probe`` (and of the table topics: model
predictions, identified modes, comparison) goes through this module; the layout
lives here and in docs/interfaces.md only.

Probe block layout (one point per sampling instant, ``height = 1``, ``width = n``,
little-endian, ``is_dense = True``, ``point_step = 40``)::

    field   offset  type     unit  meaning
    t        0      FLOAT64  s     time of the sample after header.stamp (k / fs)
    x        8      FLOAT64  m     horizontal displacement of the disc (REP-103 x)
    y       16      FLOAT64  m     vertical displacement of the disc (REP-103 y, up)
    angle   24      FLOAT64  rad   encoder angle of the shaft, NaN where not sampled
    index   32      FLOAT64  -     running sample number since the source started

``header.stamp`` is the time of the first sample, ``header.frame_id`` the probe frame.
A consumer checks continuity with ``index`` (the next block starts at the last
index + 1) and gets the sample rate from ``t`` alone.

Table layout (predictions, modes): one point per row, a FLOAT64 field per column,
columns packed in the given order.  Beside each table topic its plottable copy
(``*/plot``, ``std_msgs/Float64MultiArray``): :func:`plot_layout`, :func:`plot_columns`.

The codec is ROS-free: :func:`make_cloud` builds the message with the message
classes it is handed (rclpy's via :func:`hgb_ros.rclpy_types`, rosbags' via
:func:`rosbags_types`), using the fast paths (bytes into rclpy, a uint8 numpy
view into rosbags, ``np.frombuffer`` out).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any

import numpy as np

from .errors import CoreError

#: sensor_msgs/PointField datatype constants used here.
FLOAT64 = 8
_NUMPY_OF_DATATYPE = {1: 'i1', 2: 'u1', 3: 'i2', 4: 'u2', 5: 'i4', 6: 'u4', 7: 'f4', 8: 'f8'}
PROBE_FIELDS = ('t', 'x', 'y', 'angle', 'index')
#: Smallest block a producer may publish (docs/interfaces.md).
MIN_BLOCK = 100


class CodecError(CoreError):
    """A message that does not follow the documented layout."""


def table_bytes(columns: dict[str, np.ndarray]) -> tuple[list[tuple[str, int, int, int]], int, bytes, int]:
    """Pack equal-length columns as float64 points.

    Returns ``(fields, point_step, data, width)`` with fields as
    ``(name, offset, datatype, count)``.
    """
    names = list(columns)
    if not names:
        raise CodecError('a table needs at least one column')
    arrays = [np.asarray(columns[k], dtype='<f8').ravel() for k in names]
    n = arrays[0].size
    if any(a.size != n for a in arrays):
        raise CodecError('table columns differ in length: '
                         + ', '.join(f'{k}={a.size}' for k, a in zip(names, arrays)))
    packed = np.empty((n, len(names)), dtype='<f8')
    for j, a in enumerate(arrays):
        packed[:, j] = a
    fields = [(k, 8 * j, FLOAT64, 1) for j, k in enumerate(names)]
    return fields, 8 * len(names), packed.tobytes(), n


def table_columns(msg: Any) -> dict[str, np.ndarray]:
    """Unpack any PointCloud2 (rclpy or rosbags) into a dict of read-only numpy columns.

    Honours the message's own field list (offsets, datatypes, endianness,
    point_step), so it reads any producer that documents its fields.
    """
    n = int(msg.width) * int(msg.height)
    step = int(msg.point_step)
    order = '>' if msg.is_bigendian else '<'
    names, formats, offsets = [], [], []
    if n < 0 or step <= 0:
        raise CodecError(f'point_step {step} must be positive')
    for f in msg.fields:
        if f.datatype not in _NUMPY_OF_DATATYPE:
            raise CodecError(f'field {f.name!r} has unknown datatype {f.datatype}')
        if int(f.count) != 1:
            raise CodecError(f'field {f.name!r} has count {f.count}; only scalar fields are supported')
        size = np.dtype(_NUMPY_OF_DATATYPE[f.datatype]).itemsize
        if int(f.offset) < 0 or int(f.offset) + size > step:
            raise CodecError(f'field {f.name!r} at offset {f.offset} ({size} bytes) lies past '
                             f'point_step {step}')
        if f.name in names:
            raise CodecError(f'field {f.name!r} appears twice')
        names.append(f.name)
        formats.append(order + _NUMPY_OF_DATATYPE[f.datatype])
        offsets.append(int(f.offset))
    data = msg.data
    buf = data if isinstance(data, np.ndarray) else memoryview(data)
    nbytes = buf.nbytes if isinstance(buf, (np.ndarray, memoryview)) else len(buf)
    if nbytes != n * step:
        raise CodecError(f'data holds {nbytes} bytes, expected width*height*point_step = {n * step}')
    dtype = np.dtype({'names': names, 'formats': formats, 'offsets': offsets, 'itemsize': step})
    rec = np.frombuffer(buf, dtype=dtype, count=n)
    return {k: rec[k] for k in names}


def plot_layout(columns: dict[str, np.ndarray], names: tuple[str, ...],
                slots: int) -> tuple[list[tuple[str, int, int]], np.ndarray]:
    """A table's plottable layout (the ``*/plot`` topics, docs/interfaces.md): the
    ``layout.dim`` entries (label, size, stride) and the data, ``slots`` rows of the
    ``names`` columns row-major, the table's first rows (its order: by frequency), NaN
    past its rows; a column the table lacks is NaN."""
    data = np.full((slots, len(names)), np.nan)
    for j, name in enumerate(names):
        if name in columns:
            v = np.asarray(columns[name], float)[:slots]
            data[:len(v), j] = v
    dims = [('mode', slots, slots * len(names)), (' '.join(names), len(names), len(names))]
    return dims, data.ravel()


def plot_columns(msg: Any) -> dict[str, np.ndarray]:
    """The columns of a plottable ``Float64MultiArray`` (any message class with
    ``layout.dim`` and ``data``): {name: values per slot}, NaN past the rows found."""
    dims = list(msg.layout.dim)
    if len(dims) != 2 or dims[0].label != 'mode':
        raise CodecError('a plottable table has two dims, "mode" and its columns')
    names = dims[1].label.split()
    slots, width = int(dims[0].size), int(dims[1].size)
    data = np.asarray(msg.data, float)
    if width != len(names) or data.size != slots * width:
        raise CodecError(f'{data.size} values for {slots} slots x {width} columns ({len(names)} named)')
    rows = data.reshape(slots, width)
    return {name: rows[:, j] for j, name in enumerate(names)}


def rosbags_types(typestore: Any) -> SimpleNamespace:
    """Message classes of a rosbags typestore (e.g. ``get_typestore(Stores.ROS2_JAZZY)``)."""
    t = typestore.types
    return SimpleNamespace(
        PointCloud2=t['sensor_msgs/msg/PointCloud2'], PointField=t['sensor_msgs/msg/PointField'],
        Header=t['std_msgs/msg/Header'], Time=t['builtin_interfaces/msg/Time'],
        data=lambda b: np.frombuffer(b, dtype=np.uint8))


def make_cloud(types: SimpleNamespace, columns: dict[str, np.ndarray], stamp_ns: int, frame_id: str):
    """Build a PointCloud2 of the given message classes from float64 columns."""
    fields, step, data, n = table_bytes(columns)
    sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
    return types.PointCloud2(
        header=types.Header(stamp=types.Time(sec=sec, nanosec=nsec), frame_id=frame_id),
        height=1, width=n,
        fields=[types.PointField(name=k, offset=o, datatype=d, count=c) for k, o, d, c in fields],
        is_bigendian=False, point_step=step, row_step=step * n, data=types.data(data),
        is_dense=True)


def stamp_ns_of(msg: Any) -> int:
    """Header stamp of a message in integer nanoseconds."""
    return int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)


@dataclass
class ProbeBlock:
    """A block of synchronous probe samples.

    Attributes: ``stamp_ns`` time of the first sample (ns since the epoch), ``fs``
    sample rate (Hz), ``first_index`` running number of the first sample, ``x``,
    ``y`` displacements (m), ``angle`` encoder angle (rad) or None.
    """

    stamp_ns: int
    fs: float
    first_index: int
    x: np.ndarray
    y: np.ndarray
    angle: np.ndarray | None = None
    frame_id: str = field(default='disc_probes')

    @property
    def n(self) -> int:
        return int(np.size(self.x))

    @property
    def next_index(self) -> int:
        return self.first_index + self.n

    def times(self) -> np.ndarray:
        """Sample times after the stamp (s)."""
        return np.arange(self.n) / self.fs

    def columns(self) -> dict[str, np.ndarray]:
        n = self.n
        angle = np.full(n, np.nan) if self.angle is None else self.angle
        return {'t': self.times(), 'x': self.x, 'y': self.y, 'angle': angle,
                'index': self.first_index + np.arange(n, dtype=np.float64)}


def encode_probe(block: ProbeBlock, types: SimpleNamespace):
    """ProbeBlock -> PointCloud2 of the given message classes."""
    if block.n < 2:
        raise CodecError('a probe block needs at least 2 samples to carry its sample rate')
    if np.size(block.y) != block.n or (block.angle is not None and np.size(block.angle) != block.n):
        raise CodecError('x, y and angle of a probe block differ in length')
    return make_cloud(types, block.columns(), block.stamp_ns, block.frame_id)


#: Relative tolerance on the sample times of a block (t[k] = k / fs).
TIME_TOLERANCE = 1e-6


def decode_probe(msg: Any) -> ProbeBlock:
    """PointCloud2 (rclpy or rosbags) -> ProbeBlock; raises CodecError on a foreign layout
    or a block that contradicts it: fewer than 2 samples, times that are not k / fs
    after the stamp, or an ``index`` that is not finite and consecutive (a block
    corrupted in transit or in a damaged bag fails here, whatever else it holds)."""
    cols = table_columns(msg)
    missing = [k for k in PROBE_FIELDS if k not in cols]
    if missing:
        raise CodecError('probe block lacks fields ' + ', '.join(missing))
    t = cols['t']
    n = t.size
    if n < 2:
        raise CodecError('probe block holds fewer than 2 samples')
    if not np.all(np.isfinite(t)):
        raise CodecError('probe block times are not finite')
    span = float(t[-1] - t[0])
    if not span > 0:
        raise CodecError('probe block times do not increase')
    fs = (n - 1) / span
    if abs(float(t[0])) > TIME_TOLERANCE / fs or \
            np.max(np.abs(t - np.arange(n) / fs)) > TIME_TOLERANCE * n / fs:
        raise CodecError('probe block times are not evenly spaced from 0 (t = k / fs)')
    index = cols['index']
    first = float(index[0])
    if not (np.isfinite(first) and first >= 0 and first == np.floor(first) and first < 2.0 ** 53):
        raise CodecError(f'probe block index {first!r} is not a sample count (a finite integer >= 0)')
    if np.any(index != first + np.arange(n)):
        k = int(np.argmax(index != first + np.arange(n)))
        raise CodecError(f'probe block index is not consecutive (sample {k} of {n})')
    raw = cols['angle']
    angle = None if np.all(np.isnan(raw)) else raw
    return ProbeBlock(stamp_ns=stamp_ns_of(msg), fs=fs, first_index=int(first),
                      x=cols['x'], y=cols['y'], angle=angle, frame_id=msg.header.frame_id)


def split_blocks(x: np.ndarray, y: np.ndarray, fs: float, block_size: int, stamp_ns: int = 0, first_index: int = 0,
                 angle: np.ndarray | None = None, frame_id: str = 'disc_probes'):
    """Cut a record into ProbeBlocks of ``block_size`` samples (the last may be shorter)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    for s in range(0, x.size, block_size):
        e = min(s + block_size, x.size)
        yield ProbeBlock(stamp_ns=stamp_ns + round(s * 1e9 / fs), fs=fs, first_index=first_index + s,
                         x=x[s:e], y=y[s:e], angle=None if angle is None else np.asarray(angle)[s:e],
                         frame_id=frame_id)


@dataclass
class Continuity:
    """Checks that consecutive probe blocks neither lose nor repeat samples, and
    resynchronises on a source restart.

    Each block is classified against the index the stream should continue at:
    ``ok`` (continues it), ``gap`` (samples lost before it: counted), ``repeat``
    (all its samples were seen already: counted and dropped), ``overlap`` (its
    first samples were seen: those are counted as repeated and dropped, the rest
    continue the stream) or ``restart``: the index jumped by more than
    ``resync_samples`` either way, or back to 0 (the source restarted).  A
    restart is not a loss: the stream simply continues from the new index.
    Counts are in samples.
    """

    resync_samples: int = 100_000
    expected_index: int | None = None
    blocks: int = 0
    lost_samples: int = 0
    repeated_samples: int = 0
    restarts: int = 0
    gaps: list[tuple[int, int]] = field(default_factory=list)
    last_first: int | None = None

    def classify(self, block: ProbeBlock) -> tuple[str, int]:
        """(verdict, samples): see the class docstring; samples are those lost (gap),
        repeated (repeat, overlap) or 0."""
        if self.expected_index is None:
            return 'ok', 0
        gap = block.first_index - self.expected_index
        if gap == 0:
            return 'ok', 0
        back_to_zero = block.first_index == 0 and gap < 0 and self.last_first != 0
        if abs(gap) > self.resync_samples or back_to_zero:
            return 'restart', 0
        if gap > 0:
            return 'gap', gap
        if block.next_index <= self.expected_index:
            return 'repeat', block.n
        return 'overlap', -gap

    def feed(self, block: ProbeBlock) -> tuple[str, int]:
        """Account one block; returns its classification (see :meth:`classify`)."""
        verdict, k = self.classify(block)
        if verdict == 'gap' and self.expected_index is not None:       # a gap needs a block before it
            self.lost_samples += k
            self.gaps.append((self.expected_index, k))
        elif verdict in ('repeat', 'overlap'):
            self.repeated_samples += k
        elif verdict == 'restart':
            self.restarts += 1
        if verdict != 'repeat':
            self.expected_index = block.next_index
        self.last_first = block.first_index
        self.blocks += 1
        return verdict, k
