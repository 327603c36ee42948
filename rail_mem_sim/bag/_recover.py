"""Recovery: turn a bag whose writer was killed into a complete one."""
from __future__ import annotations

import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

import yaml
from mcap.records import Schema as McapSchema
from rosbags.rosbag2 import StoragePlugin, Writer

from rail_mem_sim.bag._errors import BagError
from rail_mem_sim.bag._qos import channel_qos
from rail_mem_sim.bag._scan import ScanResult, check_bag_dir, mcap_is_complete, scan_mcap, staged_files
from rail_mem_sim.bag._types import schema_store
from rail_mem_sim.bag._writer import BAG_VERSION, write_metadata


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
    check_bag_dir(path)
    report = RecoveryReport(path)
    files = staged_files(path)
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
                conns[rec.id] = writer.add_connection(
                    rec.topic, schema.name, msgdef=text,
                    rihs01=schema_store(text, schema.name).hash_rihs01(schema.name),
                    serialization_format=rec.message_encoding, offered_qos_profiles=channel_qos(rec))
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
