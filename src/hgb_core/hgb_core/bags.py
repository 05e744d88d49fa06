"""Reading rosbag2 bags the way a damaged rig bag needs (ROS-free).

Every reader of bags in this project goes through :class:`BagReader`: it reads
the MCAP files of a bag (a rosbag2 directory, with or without its
``metadata.yaml``, or one ``.mcap`` file) as a stream with the ``mcap``
library, record by record, so that

- a chunk whose CRC does not match (bags written by ``ros2 bag record`` carry
  chunk CRCs) or whose records do not parse is **skipped and reported**, and
  the reading goes on with the next chunk;
- a file cut short (power loss, ``kill -9``: no summary, no footer, a chunk
  cut in the middle) is **read up to its last complete chunk** and the bytes
  left unread are reported;
- messages are deserialised with the ROS 2 Jazzy typestore of rosbags (types
  it does not know are registered from the bag's own ``ros2msg`` schemas).

Bags that carry no CRCs (rosbags' writer writes 0, "not computed") are
checked by content where the layout allows: the probe codec refuses a block
whose ``index`` is not consecutive or whose times are not k / fs, which is what
a zeroed or overwritten region inside a chunk produces.

SQLite (``.db3``) bags are read with rosbags' ``AnyReader``, without damage
recovery.  :class:`BagFiles` writes bags (rosbags' writer), split in several files.
"""
from __future__ import annotations

import os
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator

from hgb_core.errors import SensorError


class BagError(SensorError):
    """A path that is not a readable bag; the message names the problem."""


@dataclass
class BagDamage:
    """What a read found: files and chunks read, chunks skipped, files cut short."""

    files: int = 0
    chunks: int = 0
    messages: int = 0
    bad_chunks: list[dict] = field(default_factory=list)       # {file, offset, reason}
    truncated: list[dict] = field(default_factory=list)        # {file, offset, unread_bytes, reason}
    bad_messages: int = 0

    @property
    def intact(self) -> bool:
        return not (self.bad_chunks or self.truncated or self.bad_messages)

    def to_dict(self) -> dict:
        return {'files': self.files, 'chunks': self.chunks, 'messages': self.messages,
                'bad_chunks': self.bad_chunks, 'truncated': self.truncated, 'bad_messages': self.bad_messages,
                'intact': self.intact}

    def summary(self) -> str:
        if self.intact:
            return f'{self.messages} messages in {self.chunks} chunks, intact'
        parts = [f'{self.messages} messages read from {self.chunks} good chunks']
        if self.bad_chunks:
            parts.append(f'{len(self.bad_chunks)} damaged chunk(s) skipped ('
                         + '; '.join(f'{Path(b["file"]).name} at byte {b["offset"]}: {b["reason"]}'
                                     for b in self.bad_chunks[:3]) + ')')
        for t in self.truncated:
            parts.append(f'{Path(t["file"]).name} cut short at byte {t["offset"]} '
                         f'({t["unread_bytes"]} bytes unread: {t["reason"]})')
        if self.bad_messages:
            parts.append(f'{self.bad_messages} undecodable message(s) skipped')
        return '; '.join(parts)


@dataclass
class BagMessage:
    topic: str
    msgtype: str
    log_time_ns: int
    msg: object


def mcap_files(path: Path) -> list[Path]:
    """The MCAP files of a bag: the file itself, or a directory's ``*.mcap`` in order."""
    if path.is_file():
        return [path]
    files = sorted(path.glob('*.mcap'), key=lambda p: (len(p.name), p.name))
    # a split still being written when the recorder died (BagFiles)
    files += sorted(path.glob('.split_*/*.mcap'), key=lambda p: (len(p.parent.name), p.parent.name))
    return files


class BagReader:
    """Messages of a bag, in file order, with the damage found on the way
    (``damage`` is complete once :meth:`messages` is exhausted)."""

    def __init__(self, path):
        self.path = Path(path)
        if not self.path.exists():
            raise BagError(f'{path}: no such file or directory')
        self.files = mcap_files(self.path)
        self.sqlite = [] if self.files else (sorted(self.path.glob('*.db3')) if self.path.is_dir()
                                             else [self.path] if self.path.suffix == '.db3' else [])
        if not self.files and not self.sqlite:
            raise BagError(f'{path}: not a rosbag2 bag (no .mcap or .db3 file)')
        self.damage = BagDamage()
        self.topics: dict[str, str] = {}                 # topic -> msgtype, of every channel seen
        from rosbags.typesys import Stores, get_typestore
        self.typestore = get_typestore(Stores.ROS2_JAZZY)

    def messages(self, topics=None) -> Iterator[BagMessage]:
        wanted = None if topics is None else set(topics)
        if self.sqlite:
            yield from self._sqlite(wanted)
            return
        for f in self.files:
            yield from self._mcap(f, wanted)

    # --- MCAP, streamed --------------------------------------------------------
    def _mcap(self, f: Path, wanted) -> Iterator[BagMessage]:
        from mcap.records import Channel, Chunk, Message, Schema
        from mcap.stream_reader import CRCValidationError, StreamReader, breakup_chunk
        self.damage.files += 1
        size = os.path.getsize(f)
        schemas: dict[int, Schema] = {}
        channels: dict[int, Channel] = {}
        with open(f, 'rb') as fh:
            reader = StreamReader(fh, emit_chunks=True, validate_crcs=True, record_size_limit=size)
            records = reader.records
            while True:
                offset = reader._stream.count
                try:
                    rec = next(records)
                except StopIteration:
                    break
                except CRCValidationError as exc:
                    if type(exc.record).__name__ == 'DataEnd':      # data-section CRC: chunks already judged
                        break
                    self.damage.bad_chunks.append({'file': str(f), 'offset': offset, 'reason': str(exc)})
                    continue
                except Exception as exc:  # noqa: BLE001 - McapError, EndOfFile, struct errors: the file ends here
                    self.damage.truncated.append({'file': str(f), 'offset': offset, 'unread_bytes': size - offset,
                                                  'reason': _reason(exc)})
                    break
                if isinstance(rec, Chunk):
                    try:
                        inner = breakup_chunk(rec, validate_crc=True)
                    except CRCValidationError:
                        self.damage.bad_chunks.append({'file': str(f), 'offset': offset,
                                                       'reason': 'chunk CRC mismatch'})
                        continue
                    except Exception as exc:  # noqa: BLE001 - an unparsable chunk is skipped whole
                        self.damage.bad_chunks.append({'file': str(f), 'offset': offset, 'reason': _reason(exc)})
                        continue
                    self.damage.chunks += 1
                else:
                    inner = [rec]
                for r in inner:
                    if isinstance(r, Schema):
                        schemas[r.id] = r
                    elif isinstance(r, Channel):
                        channels[r.id] = r
                        self.topics[r.topic] = schemas[r.schema_id].name if r.schema_id in schemas else ''
                    elif isinstance(r, Message):
                        ch = channels.get(r.channel_id)
                        if ch is None or (wanted is not None and ch.topic not in wanted):
                            continue
                        out = self._decode(ch, schemas.get(ch.schema_id), r)
                        if out is not None:
                            yield out

    def _decode(self, ch, schema, r) -> BagMessage | None:
        msgtype = schema.name if schema is not None else ''
        try:
            if msgtype not in self.typestore.types:
                self._register(schema)
            msg = self.typestore.deserialize_cdr(r.data, msgtype)
        except Exception:  # noqa: BLE001 - a damaged payload is skipped and counted
            self.damage.bad_messages += 1
            return None
        self.damage.messages += 1
        return BagMessage(ch.topic, msgtype, int(r.log_time), msg)

    def _register(self, schema) -> None:
        from rosbags.typesys import get_types_from_msg
        if schema is None or schema.encoding != 'ros2msg':
            raise BagError('unknown message type without a ros2msg schema')
        self.typestore.register(get_types_from_msg(schema.data.decode(), schema.name))

    # --- SQLite, through rosbags ----------------------------------------------
    def _sqlite(self, wanted) -> Iterator[BagMessage]:
        from rosbags.highlevel import AnyReader
        try:
            reader = AnyReader([self.path], default_typestore=self.typestore)
            reader.open()
        except Exception as exc:  # noqa: BLE001 - rosbags raises several types for unreadable bags
            raise BagError(f'{self.path}: not a readable rosbag2 bag ({_reason(exc)})') from None
        try:
            self.damage.files = len(self.sqlite)
            for c in reader.connections:
                self.topics[c.topic] = c.msgtype
            conns = [c for c in reader.connections if wanted is None or c.topic in wanted]
            for conn, t, raw in reader.messages(connections=conns):
                try:
                    msg = reader.deserialize(raw, conn.msgtype)
                except Exception:  # noqa: BLE001
                    self.damage.bad_messages += 1
                    continue
                self.damage.messages += 1
                yield BagMessage(conn.topic, conn.msgtype, int(t), msg)
        finally:
            reader.close()


def _reason(exc: BaseException) -> str:
    text = ' '.join(str(exc).split())
    return f'{type(exc).__name__}: {text[:120]}' if text else type(exc).__name__


class BagFiles:
    """A rosbag2 MCAP bag written by rosbags, in one or more files (splits).

    Split k is written as DIR/.split_k/ by rosbags' Writer; on closing it its
    ``.mcap`` moves to DIR/<name>_k.mcap and the metadata of all splits is merged
    into DIR/metadata.yaml.  (A split still open when the process dies stays in
    its .split_k folder, where :class:`BagReader` finds it.)
    """

    def __init__(self, path, split_bytes: int = 0, split_seconds: float = 0.0):
        from rosbags.typesys import Stores, get_typestore
        self.path = Path(path)
        if self.path.exists() and any(self.path.iterdir()):
            raise FileExistsError(f'{self.path} exists and is not empty')
        self.path.mkdir(parents=True, exist_ok=True)
        self.store = get_typestore(Stores.ROS2_JAZZY)
        self.split_bytes, self.split_seconds = int(split_bytes), float(split_seconds)
        self.k = -1
        self.files: list[str] = []
        self.metadata: list[dict] = []
        self.topics: dict[str, tuple[str, tuple]] = {}      # topic -> (msgtype, offered QoS)
        self.counts: dict[str, int] = {}
        self.writer: Any = None                              # rosbags.rosbag2.Writer of the open split
        self._open()

    def _open(self):
        from rosbags.rosbag2 import StoragePlugin, Writer
        self.k += 1
        self.split_dir = self.path / f'.split_{self.k}'
        self.writer = Writer(self.split_dir, version=9, storage_plugin=StoragePlugin.MCAP)
        self.writer.open()
        self.conns = {}
        self.bytes, self.t_open = 0, time.monotonic()

    def add_topic(self, topic: str, msgtype: str, qos=()) -> None:
        self.topics[topic] = (msgtype, tuple(qos))
        self.counts.setdefault(topic, 0)

    def write(self, topic: str, stamp_ns: int, data: bytes) -> None:
        if topic not in self.conns:
            msgtype, qos = self.topics[topic]
            self.conns[topic] = self.writer.add_connection(topic, msgtype, typestore=self.store,
                                                           offered_qos_profiles=qos)
        self.writer.write(self.conns[topic], stamp_ns, data)
        self.counts[topic] += 1
        self.bytes += len(data)
        if (self.split_bytes and self.bytes >= self.split_bytes) or \
                (self.split_seconds and time.monotonic() - self.t_open >= self.split_seconds):
            self._close_split()
            self._open()

    def _close_split(self):
        self.writer.close()
        name = f'{self.path.name}_{self.k}.mcap'
        (self.split_dir / f'{self.split_dir.name}.mcap').rename(self.path / name)
        import yaml
        meta = yaml.safe_load((self.split_dir / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
        shutil.rmtree(self.split_dir)
        self.files.append(name)
        self.metadata.append(meta)
        self.writer = None

    def close(self) -> None:
        if self.writer is None:
            return
        self._close_split()
        info = dict(self.metadata[0])
        starts = [m['starting_time']['nanoseconds_since_epoch'] for m in self.metadata]
        ends = [s + m['duration']['nanoseconds'] for s, m in zip(starts, self.metadata)]
        info['relative_file_paths'] = list(self.files)
        info['starting_time'] = {'nanoseconds_since_epoch': min(starts)}
        info['duration'] = {'nanoseconds': max(ends) - min(starts)}
        info['message_count'] = sum(m['message_count'] for m in self.metadata)
        topics: dict[str, dict] = {}
        for m in self.metadata:
            for t in m['topics_with_message_count']:
                name = t['topic_metadata']['name']
                if name in topics:
                    topics[name]['message_count'] += t['message_count']
                else:
                    topics[name] = dict(t)
        info['topics_with_message_count'] = list(topics.values())
        files = []
        for name, m, s, e in zip(self.files, self.metadata, starts, ends):
            files.append({'path': name, 'starting_time': {'nanoseconds_since_epoch': s},
                          'duration': {'nanoseconds': e - s}, 'message_count': m['message_count']})
        info['files'] = files
        import yaml
        (self.path / 'metadata.yaml').write_text(yaml.safe_dump({'rosbag2_bagfile_information': info},
                                                               sort_keys=False))


def probe_continuity(path, topic: str | None = None):
    """(Continuity of the probe stream, blocks read, BagDamage) of a bag: what a
    recording kept, read with :class:`BagReader` and the probe codec."""
    from hgb_core.interfaces import PROBE
    from hgb_core.probe_codec import Continuity, decode_probe
    reader = BagReader(path)
    cont = Continuity()
    n = 0
    for m in reader.messages([topic or PROBE.name]):
        cont.feed(decode_probe(m.msg))
        n += 1
    return cont, n, reader.damage
