"""Writing: :class:`BagWriter` (splits, chunk flushes) and ``metadata.yaml`` from the MCAP files."""
from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import yaml
from rosbags.interfaces import Qos
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.metadata import dump_qos_v9
from rosbags.rosbag2.storage_mcap import McapReader

from rail_mem_sim.bag._errors import BagError, BagExistsError
from rail_mem_sim.bag._types import message_definition, schema_store

BAG_VERSION = 9
#: Pending-chunk size (bytes) at which a write closes the chunk and flushes it to disk.
DEFAULT_CHUNK_BYTES = 256 * 1024


@dataclass
class _Topic:
    msgtype: str
    qos: list[Qos]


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
        digest = schema_store(conn.msgdef.data, conn.msgtype).hash_rihs01(conn.msgtype)
    return {'name': conn.topic, 'type': conn.msgtype,
            'serialization_format': conn.ext.serialization_format,
            'offered_qos_profiles': dump_qos_v9(conn.ext.offered_qos_profiles),
            'type_description_hash': digest}
