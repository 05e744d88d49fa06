"""hgb_ros against DDS's QoS compatibility rules and the codec: every publisher and
subscriber profile that qos() gives for the interface table can connect (a
best-effort publisher never meets a reliable subscriber; a transient-local
subscriber needs a transient-local publisher), and a probe block survives encoding
into rclpy's messages and decoding back, sample for sample."""
import numpy as np
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

from hgb_core import interfaces as itf
from hgb_core.probe_codec import ProbeBlock, decode_probe, encode_probe
from hgb_ros.common import qos, rclpy_types


def compatible(pub, sub) -> bool:
    """DDS request/offer rules for reliability and durability."""
    if sub.reliability == ReliabilityPolicy.RELIABLE and pub.reliability != ReliabilityPolicy.RELIABLE:
        return False
    if sub.durability == DurabilityPolicy.TRANSIENT_LOCAL and pub.durability != DurabilityPolicy.TRANSIENT_LOCAL:
        return False
    return True


def test_every_stream_of_the_interface_table_connects():
    for s in itf.STREAMS:
        pub, sub = qos(s), qos(s, subscriber=True)
        assert compatible(pub, sub), s.name
        assert pub.depth == s.depth
    # and the rule itself can fail: the combination the guide warns of
    best_effort = next(s for s in itf.STREAMS if s.qos == 'best_effort')
    reliable = next(s for s in itf.STREAMS if s.qos == 'reliable')
    assert not compatible(qos(best_effort), qos(reliable, subscriber=True))


def test_a_probe_block_round_trips_through_rclpy_messages():
    rng = np.random.default_rng(4)
    x, y = rng.normal(size=200) * 1e-6, rng.normal(size=200) * 1e-6
    angle = np.mod(np.arange(200) * 0.0628, 2 * np.pi)
    block = ProbeBlock(stamp_ns=1_234_567_890_123, fs=10000.0, first_index=4000, x=x, y=y, angle=angle)
    back = decode_probe(encode_probe(block, rclpy_types()))
    assert back.first_index == 4000 and back.fs == 10000.0 and back.stamp_ns == block.stamp_ns
    assert np.array_equal(back.x, x) and np.array_equal(back.y, y) and np.array_equal(back.angle, angle)
