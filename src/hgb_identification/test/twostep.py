"""A campaign bag of two operating points, written as the campaign runner and the
recorder write one (for hgb-identify --step and hgb-campaign export)."""
import numpy as np
from groundtruth import record, system
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from hgb_core import interfaces as itf
from hgb_core.probe_codec import encode_probe, rosbags_types, split_blocks

FS = 10000.0


def two_step_bag(path, with_events=True):
    """A campaign bag of two steps: 20 s of the system at 100/120 Hz (step 1, 4000 rpm,
    strategy c), then 20 s at 150/170 Hz (step 2, 8000 rpm, strategy e); step events
    as the campaign runner publishes them, speeds and setpoints beside the probes."""
    import json as _json
    store = get_typestore(Stores.ROS2_JAZZY)
    types = rosbags_types(store)
    String = store.types['std_msgs/msg/String']
    JointState = store.types['sensor_msgs/msg/JointState']
    Header = store.types['std_msgs/msg/Header']
    Time = store.types['builtin_interfaces/msg/Time']
    t0 = 1_765_000_000 * 10**9
    parts = []
    for k, (fb, ff) in enumerate(((100.0, 120.0), (150.0, 170.0))):
        x, y, truth = record(*system(fb, ff, 0.03), FS, 20, 21 + k)
        parts.append((x, y, truth))
    x = np.concatenate([parts[0][0], parts[1][0]])
    y = np.concatenate([parts[0][1], parts[1][1]])
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        probe = w.add_connection(itf.PROBE.name, 'sensor_msgs/msg/PointCloud2', typestore=store)
        step = w.add_connection(itf.CAMPAIGN_STEP.name, 'std_msgs/msg/String', typestore=store)
        joint = w.add_connection(itf.JOINT_STATE.name, 'sensor_msgs/msg/JointState', typestore=store)
        msgs = []
        for b in split_blocks(x, y, FS, 500, stamp_ns=t0):
            msgs.append((b.stamp_ns, probe, store.serialize_cdr(encode_probe(b, types), probe.msgtype)))
        for k, (rpm, strat) in enumerate(((4000.0, 'c'), (8000.0, 'e'))):
            start = t0 + k * 20 * 10**9
            for ev, at in (('dwell', start), ('done', start + 20 * 10**9 - 1)):
                if with_events:
                    text = _json.dumps({'step': k + 1, 'label': f'{strat} at {rpm:.0f}', 'event': ev,
                                        'speed_rpm': rpm, 'strategy': strat, 'dwell_s': 20.0})
                    msgs.append((at, step, store.serialize_cdr(String(data=text), step.msgtype)))
            for j in range(20):
                t = start + j * 10**9
                js = JointState(header=Header(stamp=Time(sec=t // 10**9, nanosec=t % 10**9), frame_id=''),
                                name=['rotor'], position=np.zeros(1), velocity=np.array([rpm * np.pi / 30]),
                                effort=np.zeros(0))
                msgs.append((t, joint, store.serialize_cdr(js, joint.msgtype)))
        for t, c, raw in sorted(msgs, key=lambda m: m[0]):
            w.write(c, t, raw)
    return parts[0][2], parts[1][2]
