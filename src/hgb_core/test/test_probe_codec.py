"""Probe-block codec: bit-exact round trips through rclpy messages and a rosbag2
MCAP bag, decoding on the read side from the documented layout alone, and
detection of a dropped block."""
import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from hgb_core import interfaces as itf
from hgb_core.probe_codec import (
    CodecError,
    Continuity,
    ProbeBlock,
    decode_probe,
    encode_probe,
    rosbags_types,
    split_blocks,
    table_columns,
)
from hgb_ros.common import rclpy_types

FS = 10000.0
# docs/interfaces.md, "Probe block": name -> byte offset; float64 little-endian; point_step 40
DOCUMENTED = {'t': 0, 'x': 8, 'y': 16, 'angle': 24, 'index': 32}


def record(n=2000, seed=0):
    rng = np.random.default_rng(seed)
    x = rng.standard_normal(n) * 1e-6
    y = rng.standard_normal(n) * 1e-6
    angle = np.mod(np.arange(n) * 0.01, 2 * np.pi)
    # awkward values must survive bit for bit too
    x[3], y[5], x[7] = -0.0, 5e-324, np.finfo(float).max
    return x, y, angle


def test_rclpy_round_trip_is_bit_exact():
    x, y, angle = record()
    block = ProbeBlock(stamp_ns=1_700_000_000_123_456_789, fs=FS, first_index=42, x=x, y=y, angle=angle)
    msg = encode_probe(block, rclpy_types())
    assert msg.point_step == 40 and msg.width == x.size and msg.height == 1
    back = decode_probe(msg)
    assert back.x.tobytes() == x.tobytes() and back.y.tobytes() == y.tobytes()
    assert back.angle.tobytes() == angle.tobytes()
    assert back.stamp_ns == block.stamp_ns and back.first_index == 42
    assert back.fs == pytest.approx(FS, rel=1e-12)


def test_block_without_encoder_decodes_angle_none():
    x, y, _ = record(200)
    msg = encode_probe(ProbeBlock(0, FS, 0, x, y, None), rclpy_types())
    assert decode_probe(msg).angle is None


def _write_bag(path, blocks, drop=None):
    store = get_typestore(Stores.ROS2_JAZZY)
    types = rosbags_types(store)
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conn = w.add_connection(itf.PROBE.name, 'sensor_msgs/msg/PointCloud2', typestore=store)
        for i, b in enumerate(blocks):
            if i == drop:
                continue
            msg = encode_probe(b, types)
            w.write(conn, b.stamp_ns, store.serialize_cdr(msg, 'sensor_msgs/msg/PointCloud2'))


def _read_documented(path):
    """Read a bag with AnyReader and decode with the documented layout only (no project codec)."""
    out = []
    with AnyReader([path]) as reader:
        conns = [c for c in reader.connections if c.topic == itf.PROBE.name]
        for conn, _, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            offsets = {f.name: f.offset for f in msg.fields}
            assert offsets == DOCUMENTED and all(f.datatype == 8 for f in msg.fields)
            assert msg.point_step == 40 and not msg.is_bigendian
            rows = np.frombuffer(msg.data.tobytes(), dtype='<f8').reshape(msg.width, 5)
            stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
            out.append((stamp, rows))
    return out


def test_bag_round_trip_bit_exact_from_documented_layout(tmp_path):
    x, y, angle = record(5000, seed=3)
    blocks = list(split_blocks(x, y, FS, 250, stamp_ns=1_765_000_000_000_000_000, angle=angle))
    _write_bag(tmp_path / 'bag', blocks)
    got = _read_documented(tmp_path / 'bag')
    assert len(got) == len(blocks)
    rows = np.vstack([r for _, r in got])
    assert rows[:, 1].tobytes() == x.tobytes()
    assert rows[:, 2].tobytes() == y.tobytes()
    assert rows[:, 3].tobytes() == angle.tobytes()
    assert np.array_equal(rows[:, 4], np.arange(x.size))          # index: no loss, no repeat
    fs = (got[0][1].shape[0] - 1) / (got[0][1][-1, 0] - got[0][1][0, 0])
    assert fs == pytest.approx(FS, rel=1e-9)
    # stamps: first sample's time of each block
    assert [s for s, _ in got] == [b.stamp_ns for b in blocks]


def test_dropped_block_is_detected_in_bag(tmp_path):
    x, y, angle = record(3000, seed=4)
    blocks = list(split_blocks(x, y, FS, 200, angle=angle))
    _write_bag(tmp_path / 'bag', blocks, drop=6)
    cont = Continuity()
    with AnyReader([tmp_path / 'bag']) as reader:
        for conn, _, raw in reader.messages():
            cont.feed(decode_probe(reader.deserialize(raw, conn.msgtype)))
    assert cont.lost_samples == 200 and cont.gaps == [(6 * 200, 200)]
    assert cont.repeated_samples == 0


def test_repeated_block_is_detected():
    x, y, _ = record(600)
    blocks = list(split_blocks(x, y, FS, 200))
    cont = Continuity()
    for b in [blocks[0], blocks[1], blocks[1], blocks[2]]:
        cont.feed(b)
    assert cont.repeated_samples == 200 and cont.lost_samples == 0


def test_foreign_layouts_are_refused_with_a_message():
    types = rclpy_types()
    from hgb_core.probe_codec import make_cloud
    msg = make_cloud(types, {'t': [0.0, 1e-4], 'x': [0.0, 1.0]}, 0, 'f')
    with pytest.raises(CodecError, match='lacks fields'):
        decode_probe(msg)
    msg.data = bytes(8)
    with pytest.raises(CodecError, match='bytes'):
        table_columns(msg)
    with pytest.raises(CodecError, match='at least 2'):
        encode_probe(ProbeBlock(0, FS, 0, np.zeros(1), np.zeros(1)), types)


def test_plottable_table_is_the_table_row_major_with_nan_slots():
    """A table's plottable copy (rclpy's Float64MultiArray): slot k, column j is data[k * m + j],
    each number the table's own; slots past its rows and columns it lacks are NaN; the labels
    name the columns; decoding gives the table back.  A table longer than the slots keeps
    its first rows; a malformed layout is refused."""
    from hgb_core.probe_codec import plot_columns
    from hgb_ros.common import plot_message
    table = {'frequency_hz': [114.07, 136.9], 'damping_factor': [0.093, 0.05], 'whirl': [-1.0, 1.0],
             'frequency_std_hz': [0.2, 0.3], 'window_s': [10.0, 10.0]}
    cols = itf.IDENTIFIED_PLOT_COLUMNS
    msg = plot_message(table, cols)
    m = len(cols)
    assert [d.label for d in msg.layout.dim] == ['mode', ' '.join(cols)]
    assert [(d.size, d.stride) for d in msg.layout.dim] == [(itf.PLOT_SLOTS, itf.PLOT_SLOTS * m), (m, m)]
    data = np.asarray(msg.data)
    assert data.size == itf.PLOT_SLOTS * m
    assert data[0 * m + cols.index('frequency_hz')] == 114.07 and data[1 * m + cols.index('damping_factor')] == 0.05
    assert data[1 * m + cols.index('whirl')] == 1.0
    assert np.isnan(data[0 * m + cols.index('damping_std')])               # a column the table lacks
    assert np.all(np.isnan(data[2 * m:]))                                   # slots past its rows
    back = plot_columns(msg)
    assert list(back) == list(cols) and np.array_equal(back['frequency_hz'][:2], [114.07, 136.9])
    many = {'frequency_hz': list(range(10, 10 + 2 * itf.PLOT_SLOTS))}
    assert np.array_equal(plot_columns(plot_message(many, ('frequency_hz',)))['frequency_hz'],
                          np.arange(10, 10 + itf.PLOT_SLOTS))
    msg.layout.dim[0].label = 'row'
    with pytest.raises(CodecError, match='two dims'):
        plot_columns(msg)
