"""Damaged bags: a bag cut short is read up to its last complete chunk and the loss
reported; a damaged chunk is skipped by its CRC (bags that carry CRCs, as
``ros2 bag record`` writes them) or, in a bag without CRCs, the corrupt probe
blocks are refused by the codec, never used as samples.  Ground truth: the
blocks written, each sample a known function of its index."""
import json
import shutil

import numpy as np
import pytest
from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from hgb_core import interfaces as itf
from hgb_core.bags import BagError, BagReader
from hgb_core.probe_codec import CodecError, ProbeBlock, decode_probe, encode_probe, rosbags_types

FS, BLOCK = 10000.0, 200
STORE = get_typestore(Stores.ROS2_JAZZY)
MSGTYPE = 'sensor_msgs/msg/PointCloud2'


def blocks(seconds):
    """Blocks whose x is the sample index itself and y = -index: any sample read
    back can be checked against the truth."""
    n = int(seconds * FS / BLOCK)
    for k in range(n):
        i0 = k * BLOCK
        idx = np.arange(i0, i0 + BLOCK, dtype=float)
        yield ProbeBlock(stamp_ns=int(i0 * 1e9 / FS), fs=FS, first_index=i0, x=idx * 1e-9, y=-idx * 1e-9)


def rosbags_bag(path, seconds=20):
    types = rosbags_types(STORE)
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conn = w.add_connection(itf.PROBE.name, MSGTYPE, typestore=STORE)
        for b in blocks(seconds):
            w.write(conn, b.stamp_ns, STORE.serialize_cdr(encode_probe(b, types), MSGTYPE))
    return path / f'{path.name}.mcap'


def crc_bag(path, seconds=10, chunk_size=256 * 1024):
    """A rosbag2 MCAP file as ``ros2 bag record`` writes it (profile ros2, ros2msg schema,
    CDR messages, chunk CRCs), written with the mcap library."""
    path.mkdir()
    f = path / f'{path.name}_0.mcap'
    types = rosbags_types(STORE)
    msgdef = STORE.generate_msgdef(MSGTYPE)[0]
    with open(f, 'wb') as fh:
        w = McapWriter(fh, chunk_size=chunk_size, compression=CompressionType.NONE, enable_crcs=True)
        w.start(profile='ros2', library='test')
        sid = w.register_schema(MSGTYPE, SchemaEncoding.ROS2, msgdef.encode())
        cid = w.register_channel(itf.PROBE.name, MessageEncoding.CDR, sid)
        for b in blocks(seconds):
            data = bytes(STORE.serialize_cdr(encode_probe(b, types), MSGTYPE))
            w.add_message(cid, log_time=b.stamp_ns, data=data, publish_time=b.stamp_ns)
        w.finish()
    return f


def read_all(path):
    r = BagReader(path)
    out, bad = [], 0
    for m in r.messages([itf.PROBE.name]):
        try:
            out.append(decode_probe(m.msg))
        except CodecError:
            bad += 1
    return out, bad, r.damage


def assert_true_samples(bs):
    for b in bs:
        idx = b.first_index + np.arange(b.n)
        assert np.array_equal(b.x, idx * 1e-9) and np.array_equal(b.y, -idx * 1e-9)


def test_intact_bag_reads_whole(tmp_path):
    rosbags_bag(tmp_path / 'ok', 4)
    bs, bad, dmg = read_all(tmp_path / 'ok')
    assert len(bs) == 200 and bad == 0 and dmg.intact
    assert_true_samples(bs)


def test_cut_bag_is_read_up_to_its_last_complete_chunk(tmp_path):
    f = rosbags_bag(tmp_path / 'cut', 20)
    (tmp_path / 'cut' / 'metadata.yaml').unlink()       # killed before close: no metadata either
    size = f.stat().st_size
    with open(f, 'r+b') as fh:
        fh.truncate(size // 2)
    bs, bad, dmg = read_all(tmp_path / 'cut')
    assert not dmg.intact and len(dmg.truncated) == 1
    t = dmg.truncated[0]
    assert 0 < t['unread_bytes'] < size // 2 and t['offset'] + t['unread_bytes'] == size // 2
    # every block read is a true, complete block, from the start, without a hole
    assert bad == 0 and len(bs) > 0
    assert_true_samples(bs)
    assert [b.first_index for b in bs] == list(range(0, len(bs) * BLOCK, BLOCK))
    # chunks are ~1 MiB; half the file minus at most one chunk was read
    read_bytes = len(bs) * (40 * BLOCK)
    assert read_bytes > size // 2 - 2 * 2**20


def test_identify_a_cut_bag_reports_the_loss(tmp_path, capsys):
    from hgb_identification.cli import main
    from hgb_sensors.simulator import Mode, RigSimulator
    sim = RigSimulator(FS, [Mode(120.0, 0.03, -1, 2e-6), Mode(130.0, 0.03, 1, 2e-6)], noise_std=1e-7, seed=2,
                       encoder_counts=0)
    x, y, _ = sim.step(int(24 * FS))
    types = rosbags_types(STORE)
    with Writer(tmp_path / 'rec', version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conn = w.add_connection(itf.PROBE.name, MSGTYPE, typestore=STORE)
        for s in range(0, x.size, BLOCK):
            b = ProbeBlock(int(s * 1e9 / FS), FS, s, x[s:s + BLOCK], y[s:s + BLOCK])
            w.write(conn, b.stamp_ns, STORE.serialize_cdr(encode_probe(b, types), MSGTYPE))
    f = tmp_path / 'rec' / 'rec.mcap'
    with open(f, 'r+b') as fh:
        fh.truncate(f.stat().st_size // 2)
    assert main([str(tmp_path / 'rec'), '--json']) == 0
    out = json.loads(capsys.readouterr().out)
    assert out['bag']['truncated'] and not out['bag']['intact']
    assert 8 < out['record']['duration_s'] < 12.1
    freqs = sorted(m['frequency_hz'] for m in out['modes'])
    assert freqs == pytest.approx([120.0, 130.0], rel=0.01)


def test_crc_mismatch_skips_the_chunk_and_reading_goes_on(tmp_path):
    f = crc_bag(tmp_path / 'crc', 10)
    size = f.stat().st_size
    with open(f, 'r+b') as fh:
        fh.seek(size // 2)
        fh.write(b'\0' * 4096)
    bs, bad, dmg = read_all(tmp_path / 'crc')
    assert len(dmg.bad_chunks) >= 1 and 'CRC' in dmg.bad_chunks[0]['reason']
    assert bad == 0 and not dmg.truncated
    assert_true_samples(bs)                             # nothing zeroed got through
    starts = [b.first_index for b in bs]
    assert starts[0] == 0 and starts[-1] == int(10 * FS) - BLOCK   # read on past the damage
    missing = int(10 * FS / BLOCK) - len(bs)
    assert 0 < missing <= 2 * (256 * 1024 // (40 * BLOCK) + 1)    # one or two chunks' worth


def test_zeroed_region_without_crcs_is_refused_by_the_codec(tmp_path):
    f = rosbags_bag(tmp_path / 'z', 10)
    data = bytearray(f.read_bytes())
    start = len(data) // 3
    data[start:start + 4096] = bytes(4096)
    f.write_bytes(bytes(data))
    bs, bad, dmg = read_all(tmp_path / 'z')
    assert bad >= 1 or dmg.bad_messages >= 1 or dmg.bad_chunks      # the damage was seen
    assert_true_samples(bs)                                          # and no zero sample used


def test_not_a_bag(tmp_path):
    with pytest.raises(BagError, match='no such file'):
        BagReader(tmp_path / 'nothing')
    (tmp_path / 'empty').mkdir()
    with pytest.raises(BagError, match='not a rosbag2 bag'):
        BagReader(tmp_path / 'empty')
    junk = tmp_path / 'junk.mcap'
    junk.write_bytes(b'not an mcap file at all')
    r = BagReader(junk)
    assert list(r.messages()) == [] and r.damage.truncated


def test_copy_of_a_bag_reads_the_same(tmp_path):
    rosbags_bag(tmp_path / 'a', 2)
    shutil.copytree(tmp_path / 'a', tmp_path / 'b')
    a, _, _ = read_all(tmp_path / 'a')
    b, _, _ = read_all(tmp_path / 'b')
    assert [x.first_index for x in a] == [x.first_index for x in b]


def test_split_bag_is_one_bag_in_several_files(tmp_path):
    """BagFiles splits by size: several .mcap files, one merged metadata.yaml; the
    project's reader and rosbags' AnyReader both read every message once, in order."""
    from rosbags.highlevel import AnyReader

    from hgb_core.bags import BagFiles
    types = rosbags_types(STORE)
    bag = BagFiles(tmp_path / 'split', split_bytes=2_000_000)
    bag.add_topic(itf.PROBE.name, MSGTYPE)
    sent = list(blocks(15))
    for b in sent:
        bag.write(itf.PROBE.name, b.stamp_ns, bytes(STORE.serialize_cdr(encode_probe(b, types), MSGTYPE)))
    bag.close()
    files = sorted(p.name for p in (tmp_path / 'split').glob('*.mcap'))
    assert len(files) >= 3 and not list((tmp_path / 'split').glob('.split_*'))
    import yaml
    info = yaml.safe_load((tmp_path / 'split' / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['message_count'] == len(sent) and len(info['relative_file_paths']) == len(files)
    bs, bad, dmg = read_all(tmp_path / 'split')
    assert [b.first_index for b in bs] == [b.first_index for b in sent] and dmg.intact
    with AnyReader([tmp_path / 'split']) as r:
        idx = [decode_probe(r.deserialize(raw, c.msgtype)).first_index for c, _, raw in r.messages()]
    assert idx == [b.first_index for b in sent]
