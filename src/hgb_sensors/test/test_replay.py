"""The replay backend serves what was recorded, and says "unknown" where the bag does
not tell: no speed in the bag is NaN (never 0 rpm), and a bag of two records (the
source restarted, its index back to 0) is served in recorded order, never
interleaved by index.  Ground truth: bags written here, each sample a known value."""
import math

import numpy as np
from rosbags.typesys import Stores, get_typestore

from hgb_core import interfaces as itf
from hgb_core.bags import BagFiles
from hgb_core.probe_codec import ProbeBlock, encode_probe, rosbags_types
from hgb_sensors.replay import ReplaySource

FS, BLOCK = 10000.0, 200
STORE = get_typestore(Stores.ROS2_JAZZY)
MSGTYPE = 'sensor_msgs/msg/PointCloud2'


def write(path, records, joint_speed_rad_s=None):
    """records: [(t0_s, n_blocks, value)]: each a record from index 0 whose x is ``value``;
    a JointState per block with ``joint_speed_rad_s`` (None: no joint state)."""
    types = rosbags_types(STORE)
    T = STORE.types
    bag = BagFiles(path)
    bag.add_topic(itf.PROBE.name, MSGTYPE)
    if joint_speed_rad_s is not None:
        bag.add_topic(itf.JOINT_STATE.name, 'sensor_msgs/msg/JointState')
    for t0, n, value in records:
        for k in range(n):
            stamp = int((t0 + k * BLOCK / FS) * 1e9)
            b = ProbeBlock(stamp_ns=stamp, fs=FS, first_index=k * BLOCK, x=np.full(BLOCK, value),
                           y=np.zeros(BLOCK))
            bag.write(itf.PROBE.name, stamp, bytes(STORE.serialize_cdr(encode_probe(b, types), MSGTYPE)))
            if joint_speed_rad_s is not None:
                sec, ns = divmod(stamp, 1_000_000_000)
                js = T['sensor_msgs/msg/JointState'](
                    header=T['std_msgs/msg/Header'](stamp=T['builtin_interfaces/msg/Time'](sec=sec, nanosec=ns),
                                                    frame_id=itf.FRAME_BEARING),
                    name=[itf.ROTOR_JOINT], position=np.array([0.0]), velocity=np.array([joint_speed_rad_s]),
                    effort=np.array([], float))
                bag.write(itf.JOINT_STATE.name, stamp, bytes(STORE.serialize_cdr(js, 'sensor_msgs/msg/JointState')))
    bag.close()


def serve_all(src):
    out = []
    while (b := src.block(BLOCK)) is not None:
        out.append(b)
    return out


def test_no_joint_state_is_an_unknown_speed(tmp_path):
    write(tmp_path / 'bag', [(0.0, 5, 1.0)])
    src = ReplaySource(str(tmp_path / 'bag'))
    assert math.isnan(src.speed_rpm)


def test_a_non_finite_speed_is_unknown_and_a_finite_one_is_served(tmp_path):
    write(tmp_path / 'nan', [(0.0, 5, 1.0)], joint_speed_rad_s=float('nan'))
    assert math.isnan(ReplaySource(str(tmp_path / 'nan')).speed_rpm)
    write(tmp_path / 'ok', [(0.0, 5, 1.0)], joint_speed_rad_s=2 * np.pi * 100)      # 6000 rpm
    assert ReplaySource(str(tmp_path / 'ok')).speed_rpm == 6000.0


def test_two_records_are_served_in_recorded_order(tmp_path):
    write(tmp_path / 'two', [(0.0, 5, 1.0), (10.0, 4, 2.0)])
    blocks = serve_all(ReplaySource(str(tmp_path / 'two')))
    values = [float(x[0]) for _, x, _, _ in blocks]
    firsts = [first for first, *_ in blocks]
    assert values == [1.0] * 5 + [2.0] * 4                      # the first record whole, then the second
    assert firsts == [k * BLOCK for k in range(5)] + [k * BLOCK for k in range(4)]
    assert all(x.size == BLOCK for _, x, _, _ in blocks)       # no block spans the restart
