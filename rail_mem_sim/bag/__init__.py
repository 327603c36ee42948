"""Bag I/O without ROS: write, read and recover rosbag2 directories with MCAP storage.

A bag is a directory ``BAG/`` holding ``metadata.yaml`` and one or more MCAP files
``BAG_0.mcap``, ``BAG_1.mcap``, ... (one per split). The files are written by
:class:`rosbags.rosbag2.Writer` (version 9): profile ``ros2``, ``ros2msg`` schemas, CDR messages,
and the QoS the publishers offered stored per topic.

Message definitions of ``rail_mem_sim_msgs`` come from the ``.msg`` files in ``msg_defs/msg``
(the source tree, or ``share/rail_mem_sim/msg_defs/msg`` where setup.py installs them); standard
types (``std_msgs``, ``rosgraph_msgs``, ``rcl_interfaces``) come from the rosbags Jazzy typestore.

Durability: a split is written into ``BAG/BAG_k/BAG_k.mcap`` and moved up beside
``metadata.yaml`` when it is closed. :meth:`BagWriter.flush` closes the pending MCAP chunk and
flushes it to the operating system, so a killed writer loses at most the messages written since
the last flush. :func:`recover` turns such an unfinished bag into a complete one and reports how
many messages it got back.
"""
from __future__ import annotations

import functools
import os
import shutil
import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Iterator, Sequence

import yaml
from mcap.exceptions import McapError
from mcap.records import Channel as McapChannel
from mcap.records import Message as McapMessage
from mcap.records import Schema as McapSchema
from mcap.stream_reader import StreamReader
from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import StoragePlugin, Writer, WriterError
from rosbags.rosbag2.metadata import dump_qos_v9, parse_qos
from rosbags.rosbag2.storage_mcap import McapReader
from rosbags.typesys import Stores, get_typestore, get_types_from_msg
from rosbags.typesys.store import Typestore

from rail_mem_sim.paths import share_candidates

MSG_PACKAGE = 'rail_mem_sim_msgs'
BAG_VERSION = 9
#: Separator between a type's definition and its dependencies in a ``ros2msg`` schema.
DEFINITION_SEPARATOR = '=' * 80
#: Pending-chunk size (bytes) at which a write closes the chunk and flushes it to disk.
DEFAULT_CHUNK_BYTES = 256 * 1024
MCAP_MAGIC = b'\x89MCAP0\r\n'
#: rosidl's "infinite" duration as ROS 2 tools store it (sec, nsec).
INFINITE = QosTime(9223372036, 854775807)


class BagError(Exception):
    """A bag cannot be written or read; the message says which bag and why."""


class BagExistsError(BagError, FileExistsError):
    """The bag path exists already: the writer never overwrites a recording."""


# --------------------------------------------------------------------------- message types

def msg_defs_dirs() -> list[Path]:
    """Folders that may hold the ``.msg`` files: the checkout, then the installed shares."""
    return share_candidates('msg_defs', 'msg')


@functools.lru_cache(maxsize=1)
def custom_definitions() -> dict[str, str]:
    """``{'rail_mem_sim_msgs/msg/Name': text of Name.msg}`` from the first folder that has them."""
    for folder in msg_defs_dirs():
        files = sorted(folder.glob('*.msg'))
        if files:
            return {f'{MSG_PACKAGE}/msg/{f.stem}': f.read_text(encoding='utf-8') for f in files}
    raise BagError('the rail_mem_sim_msgs .msg files were not found in any of: '
                   + ', '.join(map(str, msg_defs_dirs())))


@functools.lru_cache(maxsize=1)
def typestore() -> Typestore:
    """The ROS 2 Jazzy typestore with the ``rail_mem_sim_msgs`` types registered."""
    store = get_typestore(Stores.ROS2_JAZZY)
    for name, text in custom_definitions().items():
        store.register(get_types_from_msg(text, name))
    return store


def message_definition(msgtype: str) -> tuple[str, str]:
    """``(ros2msg schema text, RIHS01 hash)`` of a type.

    For the project's types the schema starts with the ``.msg`` file as written (comments
    included), followed by the dependencies that the typestore generates.
    """
    store = typestore()
    if msgtype not in store.fielddefs:
        raise BagError(f'message type {msgtype} is unknown: neither in msg_defs/ nor in the '
                       f'ROS 2 Jazzy standard types')
    generated, _ = store.generate_msgdef(msgtype, ros_version=2)
    own = custom_definitions().get(msgtype)
    if own is not None:
        _, _, dependencies = generated.partition(DEFINITION_SEPARATOR + '\n')
        generated = own.rstrip('\n') + '\n' + (
            DEFINITION_SEPARATOR + '\n' + dependencies if dependencies else '')
    return generated, store.hash_rihs01(msgtype)


def make_qos(reliability: str = 'reliable', durability: str = 'volatile',
             history: str = 'keep_last', depth: int = 10,
             deadline_ns: int | None = None, lifespan_ns: int | None = None,
             liveliness: str = 'automatic', lease_ns: int | None = None,
             avoid_ros_namespace_conventions: bool = False) -> Qos:
    """A QoS profile as stored in the bag, from policy names (``'reliable'``, ``'keep_last'``)."""
    def duration(ns: int | None) -> QosTime:
        # rmw reports "infinite" as a very large count; store it the way ROS 2 tools do.
        if ns is None or ns >= INFINITE.sec * 1_000_000_000:
            return INFINITE
        return QosTime(*divmod(int(ns), 1_000_000_000))
    return Qos(QosHistory[history.upper()], int(depth), QosReliability[reliability.upper()],
               QosDurability[durability.upper()], duration(deadline_ns), duration(lifespan_ns),
               QosLiveliness[liveliness.upper()], duration(lease_ns),
               bool(avoid_ros_namespace_conventions))


# --------------------------------------------------------------------------- writing

@dataclass
class _Topic:
    msgtype: str
    qos: list[Qos]
    count: int = 0


class BagWriter:
    """Write a rosbag2 directory with MCAP storage, split by size or duration.

    Parameters
    ----------
    path
        The bag directory; it must not exist.
    split_bytes
        Start a new file when the current one reaches this size (0: never).
    split_seconds
        Start a new file when its messages span this much log time (0: never).
    chunk_bytes
        Close and flush the pending MCAP chunk once it holds this many bytes.
    """

    def __init__(self, path: str | Path, *, split_bytes: int = 0, split_seconds: float = 0.0,
                 chunk_bytes: int = DEFAULT_CHUNK_BYTES) -> None:
        self.path = Path(path)
        if self.path.exists() or self.path.is_symlink():
            raise BagExistsError(f'bag path {self.path} exists already: choose a new path '
                                 f'(recordings are never overwritten)')
        self.path.mkdir(parents=True)
        self.split_bytes, self.split_ns = int(split_bytes), int(split_seconds * 1e9)
        self.chunk_bytes = int(chunk_bytes)
        self.topics: dict[str, _Topic] = {}
        self.files: list[str] = []
        self._writer: Writer | None = None
        self._connections: dict[str, Any] = {}
        self._split_start_ns: int | None = None
        self._open_split()

    @property
    def counts(self) -> dict[str, int]:
        """Messages written per topic (all splits)."""
        return {name: t.count for name, t in self.topics.items()}

    def add_topic(self, topic: str, msgtype: str, qos: Sequence[Qos] = ()) -> None:
        """Register a topic with its type and the QoS profiles its publishers offer."""
        if topic in self.topics:
            raise BagError(f'topic {topic} is already registered in {self.path}')
        self.topics[topic] = _Topic(msgtype, list(qos))
        self._connect(topic)

    def write(self, topic: str, timestamp_ns: int, data: bytes | memoryview) -> None:
        """Append one CDR-serialised message, stamped ``timestamp_ns`` (log time)."""
        if self._writer is None:
            raise BagError(f'bag {self.path} is closed')
        if self._split_due(timestamp_ns):
            self._close_split()
            self._open_split()
        self._split_start_ns = timestamp_ns if self._split_start_ns is None else self._split_start_ns
        self._writer.write(self._connections[topic], timestamp_ns, data)
        self.topics[topic].count += 1
        if self._storage().chunk.bio.tell() >= self.chunk_bytes:
            self.flush()

    def flush(self) -> None:
        """Put every message written so far on disk as a complete MCAP chunk."""
        storage = self._storage()
        if storage.chunk.msgs:
            # rosbags has no public flush: its MCAP storage closes a chunk when it is full.
            storage.close_chunk()
        storage.bio.flush()

    def close(self) -> None:
        """Finish the current file (index, summary, footer) and write ``metadata.yaml``."""
        if self._writer is not None:
            self._close_split()

    def _storage(self):
        if self._writer is None or self._writer.storage is None:
            raise BagError(f'bag {self.path} is closed')
        return self._writer.storage

    def _split_due(self, timestamp_ns: int) -> bool:
        if self._split_start_ns is None:
            return False
        storage = self._storage()
        too_big = self.split_bytes and storage.bio.tell() + storage.chunk.bio.tell() >= self.split_bytes
        too_long = self.split_ns and timestamp_ns - self._split_start_ns >= self.split_ns
        return bool(too_big or too_long)

    def _open_split(self) -> None:
        name = f'{self.path.name}_{len(self.files)}'
        self._writer = Writer(self.path / name, version=BAG_VERSION,
                              storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        self._split_start_ns = None
        self._connections = {}
        for topic in self.topics:
            self._connect(topic)

    def _connect(self, topic: str) -> None:
        info = self.topics[topic]
        msgdef, digest = message_definition(info.msgtype)
        assert self._writer is not None
        self._connections[topic] = self._writer.add_connection(
            topic, info.msgtype, msgdef=msgdef, rihs01=digest, offered_qos_profiles=info.qos)

    def _close_split(self) -> None:
        writer, self._writer = self._writer, None
        assert writer is not None
        writer.close()
        staging = writer.path
        mcap = staging / f'{staging.name}.mcap'
        mcap.replace(self.path / mcap.name)
        shutil.rmtree(staging)
        self.files.append(mcap.name)
        write_metadata(self.path, self.files)


def write_metadata(path: Path, files: Sequence[str]) -> dict[str, Any]:
    """Write ``path/metadata.yaml`` describing the complete MCAP ``files`` of the bag."""
    topics: dict[tuple[str, str], dict[str, Any]] = {}
    entries, start, end = [], None, None
    for name in files:
        reader = McapReader(path / name)
        reader.open()
        try:
            meta = reader.metadata
            for conn in reader.connections:
                entry = topics.setdefault((conn.topic, conn.msgtype), {
                    'topic_metadata': _topic_metadata(conn), 'message_count': 0})
                entry['message_count'] += conn.msgcount
        finally:
            reader.close()
        if meta.message_count:
            start = meta.start_time if start is None else min(start, meta.start_time)
            end = meta.end_time if end is None else max(end, meta.end_time)
        entries.append({'path': name,
                        'starting_time': {'nanoseconds_since_epoch': meta.start_time if meta.message_count else 0},
                        'duration': {'nanoseconds': max(meta.duration - 1, 0)},
                        'message_count': meta.message_count})
    info = {
        'version': BAG_VERSION,
        'storage_identifier': 'mcap',
        'relative_file_paths': list(files),
        'duration': {'nanoseconds': (end - start - 1) if start is not None else 0},
        'starting_time': {'nanoseconds_since_epoch': start or 0},
        'message_count': sum(e['message_count'] for e in entries),
        'topics_with_message_count': list(topics.values()),
        'compression_format': '',
        'compression_mode': '',
        'files': entries,
        'custom_data': None,
        'ros_distro': 'jazzy',
    }
    tmp = path / 'metadata.yaml.tmp'
    tmp.write_text(yaml.safe_dump({'rosbag2_bagfile_information': info}, sort_keys=False),
                   encoding='utf-8')
    tmp.replace(path / 'metadata.yaml')
    return info


def _topic_metadata(conn) -> dict[str, Any]:
    digest = ''
    if conn.msgdef.data:
        store = get_typestore(Stores.EMPTY)
        store.register(get_types_from_msg(conn.msgdef.data, conn.msgtype))
        digest = store.hash_rihs01(conn.msgtype)
    return {'name': conn.topic, 'type': conn.msgtype,
            'serialization_format': conn.ext.serialization_format,
            'offered_qos_profiles': dump_qos_v9(conn.ext.offered_qos_profiles),
            'type_description_hash': digest}


# --------------------------------------------------------------------------- unfinished files

@dataclass
class ScanResult:
    """What a sequential scan of one MCAP file found."""

    path: Path
    complete: bool                   # the file ends with a valid footer
    messages: int = 0                # messages in complete chunks
    stop_reason: str = ''            # why the scan ended early ('' for a complete file)


def mcap_is_complete(path: Path) -> bool:
    """True when the file ends with the MCAP footer and magic (it was closed properly)."""
    try:
        with path.open('rb') as fh:
            size = fh.seek(0, os.SEEK_END)
            if size < 2 * len(MCAP_MAGIC) + 29:
                return False
            fh.seek(-37, os.SEEK_END)
            tail = fh.read(37)
    except OSError:
        return False
    return tail[:1] == b'\x02' and tail[-8:] == MCAP_MAGIC


def scan_mcap(path: Path, result: ScanResult) -> Iterator[tuple[str, Any]]:
    """Yield ``('schema'|'channel'|'message', record)`` from every complete chunk of a file.

    Stops quietly at a truncated or damaged record (a killed writer leaves one at the end);
    ``result`` then says how far it got and why.
    """
    with path.open('rb') as fh:
        try:
            for record in StreamReader(fh, record_size_limit=1 << 30).records:
                if isinstance(record, McapSchema):
                    yield 'schema', record
                elif isinstance(record, McapChannel):
                    yield 'channel', record
                elif isinstance(record, McapMessage):
                    result.messages += 1
                    yield 'message', record
        except (McapError, EOFError, struct.error, ValueError, UnicodeDecodeError) as err:
            result.stop_reason = f'{type(err).__name__}: {err}' if str(err) else type(err).__name__


def _channel_qos(channel: McapChannel) -> list[Qos]:
    text = channel.metadata.get('offered_qos_profiles', '')
    return parse_qos(yaml.safe_load(text) or []) if text else []


def _staged_files(path: Path) -> list[Path]:
    """MCAP files of a bag: beside metadata.yaml and in unfinished split folders."""
    top = sorted(path.glob('*.mcap'))
    staged = sorted(p for p in path.glob('*/*.mcap') if p.parent.name == p.stem)
    return top + staged


@dataclass
class RecoveryReport:
    """Outcome of :func:`recover`: files repaired and messages recovered."""

    path: Path
    repaired: list[str] = field(default_factory=list)
    recovered_messages: int = 0
    total_messages: int = 0
    per_topic: dict[str, int] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    def text(self) -> str:
        """A few lines for a person."""
        if not self.repaired:
            head = f'{self.path}: nothing to recover, the bag is complete ({self.total_messages} messages)'
        else:
            head = (f'{self.path}: recovered {self.recovered_messages} messages from '
                    f'{len(self.repaired)} unfinished file(s) ({", ".join(self.repaired)}); '
                    f'the bag now holds {self.total_messages} messages')
        topics = ''.join(f'\n  {t}: {n}' for t, n in sorted(self.per_topic.items()))
        return head + topics + ''.join(f'\n  note: {n}' for n in self.notes)


def recover(path: str | Path) -> RecoveryReport:
    """Make an unfinished bag (writer killed) complete again, in place.

    Every unfinished MCAP file is rewritten from its complete chunks into a properly closed
    file (the original is kept as ``NAME.mcap.unfinished``) and ``metadata.yaml`` is written
    for all files. Messages of a chunk that was being written when the writer died are lost.
    """
    path = Path(path)
    _check_bag_dir(path)
    report = RecoveryReport(path)
    files = _staged_files(path)
    if not files:
        raise BagError(f'{path} holds no MCAP file: it is not a recording of rail_mem_sim')
    names = []
    for file in files:
        if mcap_is_complete(file):
            if file.parent != path:
                file.replace(path / file.name)
                shutil.rmtree(file.parent, ignore_errors=True)
            names.append(file.name)
            continue
        recovered, note = _rewrite(file, path)
        report.repaired.append(file.name)
        report.recovered_messages += recovered
        report.notes.append(note)
        names.append(file.name)
    if report.repaired or not (path / 'metadata.yaml').exists():
        info = write_metadata(path, _ordered(names))
    else:
        info = yaml.safe_load((path / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    report.total_messages = info['message_count']
    for t in info['topics_with_message_count']:
        report.per_topic[t['topic_metadata']['name']] = t['message_count']
    return report


def _ordered(names: Iterable[str]) -> list[str]:
    def index(name: str) -> tuple[int, str]:
        stem = name[:-len('.mcap')]
        tail = stem.rpartition('_')[2]
        return (int(tail) if tail.isdigit() else 0, name)
    return sorted(set(names), key=index)


def _rewrite(file: Path, bag: Path) -> tuple[int, str]:
    """Rewrite an unfinished file's complete chunks as a closed file ``bag/NAME.mcap``."""
    scan = ScanResult(file, complete=False)
    staging = bag / f'.recover-{file.stem}'
    shutil.rmtree(staging, ignore_errors=True)
    schemas: dict[int, McapSchema] = {}
    conns: dict[int, Any] = {}
    with Writer(staging, version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP) as writer:
        for kind, rec in scan_mcap(file, scan):
            if kind == 'schema':
                schemas[rec.id] = rec
            elif kind == 'channel':
                schema = schemas[rec.schema_id]
                text = schema.data.decode('utf-8')
                store = get_typestore(Stores.EMPTY)
                store.register(get_types_from_msg(text, schema.name))
                conns[rec.id] = writer.add_connection(
                    rec.topic, schema.name, msgdef=text, rihs01=store.hash_rihs01(schema.name),
                    serialization_format=rec.message_encoding, offered_qos_profiles=_channel_qos(rec))
            elif rec.channel_id in conns:
                writer.write(conns[rec.channel_id], rec.log_time, rec.data)
    file.replace(bag / (file.name + '.unfinished'))
    (staging / f'{staging.name}.mcap').replace(bag / file.name)
    shutil.rmtree(staging)
    if file.parent != bag:
        shutil.rmtree(file.parent, ignore_errors=True)
    note = (f'{file.name}: {scan.messages} messages in complete chunks; the scan stopped at '
            f'the unfinished tail ({scan.stop_reason or "end of file"})')
    return scan.messages, note


# --------------------------------------------------------------------------- reading

@dataclass
class BagMessage:
    """One message read from a bag, deserialised by rosbags."""

    topic: str
    msgtype: str
    timestamp: int                  # log time [ns]
    msg: Any


def _check_bag_dir(path: Path) -> None:
    if not path.exists():
        raise BagError(f'{path}: no such bag')
    if not path.is_dir():
        raise BagError(f'{path} is not a bag directory (a rosbag2 bag is a directory holding '
                       f'metadata.yaml and .mcap files)')


class BagReader:
    """Read a bag with rosbags ``AnyReader``; an unfinished bag is read from its complete chunks.

    ``complete`` tells which case applies; ``warnings`` says what was missing and how many
    messages could be read back.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        _check_bag_dir(self.path)
        self.warnings: list[str] = []
        self.complete = (self.path / 'metadata.yaml').exists() and all(
            mcap_is_complete(f) for f in _staged_files(self.path)) and not any(
            p.parent != self.path for p in _staged_files(self.path))
        if not _staged_files(self.path) and not (self.path / 'metadata.yaml').exists():
            raise BagError(f'{self.path} holds neither metadata.yaml nor an .mcap file: '
                           f'not a rosbag2 bag')
        if self.complete:
            self.topics = self._topics_complete()
        else:
            self._salvaged = self._salvage()
            self.topics = {}
            for m in self._salvaged:
                self.topics.setdefault(m[0], [m[1], 0])[1] += 1
            self.topics = {t: (v[0], v[1]) for t, v in self.topics.items()}

    def _topics_complete(self) -> dict[str, tuple[str, int]]:
        try:
            with AnyReader([self.path]) as reader:
                return {c.topic: (c.msgtype, c.msgcount) for c in reader.connections}
        except (AnyReaderError, OSError, KeyError, ValueError) as err:
            raise BagError(f'{self.path}: cannot read the bag: {err}') from None

    def _salvage(self) -> list[tuple[str, str, int, bytes]]:
        out: list[tuple[str, str, int, bytes]] = []
        store = get_typestore(Stores.EMPTY)
        self._store = store
        for file in _staged_files(self.path):
            scan = ScanResult(file, complete=mcap_is_complete(file))
            schemas, channels = {}, {}
            for kind, rec in scan_mcap(file, scan):
                if kind == 'schema':
                    schemas[rec.id] = rec
                    store.register(get_types_from_msg(rec.data.decode('utf-8'), rec.name))
                elif kind == 'channel':
                    channels[rec.id] = (rec.topic, schemas[rec.schema_id].name)
                elif rec.channel_id in channels:
                    out.append((*channels[rec.channel_id], rec.log_time, rec.data))
            if not scan.complete:
                self.warnings.append(
                    f'{file.relative_to(self.path)} is unfinished (its writer did not close it): '
                    f'read {scan.messages} messages from its complete chunks')
        if not (self.path / 'metadata.yaml').exists():
            self.warnings.append(f'{self.path}/metadata.yaml is missing')
        self.warnings.append(f'read {len(out)} messages from the unfinished bag; '
                             f'`rail-mem-analyze recover {self.path}` repairs it in place')
        out.sort(key=lambda m: m[2])
        return out

    @property
    def message_count(self) -> int:
        """Messages readable from the bag."""
        return sum(n for _, n in self.topics.values())

    def messages(self, topics: Iterable[str] | None = None) -> Iterator[BagMessage]:
        """Messages in log-time order, deserialised (only ``topics`` if given)."""
        wanted = None if topics is None else set(topics)
        if not self.complete:
            for topic, msgtype, stamp, raw in self._salvaged:
                if wanted is None or topic in wanted:
                    yield BagMessage(topic, msgtype, stamp, self._store.deserialize_cdr(raw, msgtype))
            return
        try:
            with AnyReader([self.path]) as reader:
                conns = [c for c in reader.connections if wanted is None or c.topic in wanted]
                for conn, stamp, raw in reader.messages(connections=conns):
                    yield BagMessage(conn.topic, conn.msgtype, stamp,
                                     reader.deserialize(raw, conn.msgtype))
        except (AnyReaderError, OSError, ValueError) as err:
            raise BagError(f'{self.path}: cannot read the bag: {err}') from None

    def raw_messages(self, topics: Iterable[str] | None = None) -> Iterator[tuple[str, str, int, bytes]]:
        """``(topic, msgtype, log time ns, CDR bytes)`` in log-time order (for replay)."""
        wanted = None if topics is None else set(topics)
        if not self.complete:
            yield from (m for m in self._salvaged if wanted is None or m[0] in wanted)
            return
        try:
            with AnyReader([self.path]) as reader:
                conns = [c for c in reader.connections if wanted is None or c.topic in wanted]
                for conn, stamp, raw in reader.messages(connections=conns):
                    yield conn.topic, conn.msgtype, stamp, raw
        except (AnyReaderError, OSError, ValueError) as err:
            raise BagError(f'{self.path}: cannot read the bag: {err}') from None

    def offered_qos(self) -> dict[str, list[Qos]]:
        """The QoS profiles stored per topic (empty lists for an unfinished bag)."""
        if not self.complete:
            return {t: [] for t in self.topics}
        with AnyReader([self.path]) as reader:
            return {c.topic: list(c.ext.offered_qos_profiles) for c in reader.connections}


__all__ = ['BagError', 'BagExistsError', 'BagMessage', 'BagReader', 'BagWriter', 'RecoveryReport',
           'WriterError', 'custom_definitions', 'make_qos', 'message_definition', 'recover',
           'typestore', 'write_metadata']
