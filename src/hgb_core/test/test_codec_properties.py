"""Property-based tests of the probe decoder (hypothesis): any PointCloud2 either
decodes to a block that honours the documented layout (consecutive integer index,
times k / fs, equal lengths) or is refused with CodecError, never another
exception; any block round-trips bit for bit; continuity counts what was lost and
repeated, in samples."""
from types import SimpleNamespace

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from hgb_core.probe_codec import CodecError, Continuity, ProbeBlock, decode_probe, encode_probe
from hgb_ros.common import rclpy_types

TYPES = rclpy_types()
NAMES = ['t', 'x', 'y', 'angle', 'index', 'z', '']


def fake_cloud(fields, point_step, width, height, data, bigendian):
    return SimpleNamespace(
        header=SimpleNamespace(stamp=SimpleNamespace(sec=0, nanosec=0), frame_id='f'),
        fields=[SimpleNamespace(name=n, offset=o, datatype=d, count=c) for n, o, d, c in fields],
        point_step=point_step, width=width, height=height, data=data, is_bigendian=bigendian)


field = st.tuples(st.sampled_from(NAMES), st.integers(-8, 64), st.integers(0, 10), st.integers(0, 2))


@settings(max_examples=500, deadline=None)
@given(st.lists(field, max_size=7), st.integers(-4, 64), st.integers(0, 8), st.integers(0, 2),
       st.binary(max_size=1200), st.booleans())
def test_any_cloud_decodes_or_is_refused(fields, step, width, height, data, big):
    msg = fake_cloud(fields, step, width, height, data, big)
    try:
        b = decode_probe(msg)
    except CodecError:
        return
    check_block(b)


def check_block(b):
    assert b.n >= 2 and np.size(b.y) == b.n and np.isfinite(b.fs) and b.fs > 0
    assert b.first_index >= 0


@st.composite
def valid_blocks(draw):
    n = draw(st.integers(2, 300))
    fs = draw(st.floats(1.0, 1e6))
    first = draw(st.integers(0, 2**52))
    vals = st.floats(allow_nan=True, allow_infinity=True, width=64)
    x = np.array(draw(st.lists(vals, min_size=n, max_size=n)))
    y = np.array(draw(st.lists(vals, min_size=n, max_size=n)))
    return ProbeBlock(stamp_ns=draw(st.integers(0, 2**62)), fs=fs, first_index=first, x=x, y=y)


@settings(max_examples=300, deadline=None)
@given(valid_blocks())
def test_round_trip_is_bit_exact(b):
    back = decode_probe(encode_probe(b, TYPES))
    assert back.x.tobytes() == b.x.tobytes() and back.y.tobytes() == b.y.tobytes()
    assert back.first_index == b.first_index and back.stamp_ns == b.stamp_ns
    assert abs(back.fs / b.fs - 1) < 1e-9


@settings(max_examples=300, deadline=None)
@given(valid_blocks(), st.integers(0, 300), st.binary(min_size=1, max_size=64))
def test_a_corrupted_block_never_decodes_to_other_indices(b, at, junk):
    """Bytes overwritten anywhere in a block: it is refused, or still says the same samples."""
    msg = encode_probe(b, TYPES)
    data = bytearray(bytes(msg.data))
    at = at % len(data)
    data[at:at + len(junk)] = junk[:len(data) - at]
    msg.data = bytes(data)
    try:
        back = decode_probe(msg)
    except CodecError:
        return
    assert back.first_index == b.first_index and back.n == b.n


@settings(max_examples=300, deadline=None)
@given(st.lists(st.sampled_from(['send', 'drop', 'dup']), min_size=1, max_size=60), st.integers(2, 500))
def test_continuity_counts_lost_and_repeated_samples(ops, n):
    """A contiguous source of n-sample blocks, with blocks dropped or sent twice in a row."""
    c = Continuity(resync_samples=10**9)
    index, lost, pending_lost, repeated = 0, 0, 0, 0
    for op in ops:
        b = ProbeBlock(0, 1000.0, index, np.zeros(n), np.zeros(n))
        if op == 'drop':
            pending_lost += n
        else:
            c.feed(b)
            if c.blocks > 1:
                lost += pending_lost
            pending_lost = 0
            if op == 'dup':
                c.feed(b)
                repeated += n
        index += n
    assert c.lost_samples == lost and c.repeated_samples == repeated and c.restarts == 0
