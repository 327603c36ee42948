"""The files of a bag on disk, and a sequential scan that reads an MCAP file up to its damage."""
from __future__ import annotations

import os
import struct
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator

from mcap.exceptions import McapError
from mcap.records import Channel as McapChannel
from mcap.records import Message as McapMessage
from mcap.records import Schema as McapSchema
from mcap.stream_reader import StreamReader

from rail_mem_sim.bag._errors import BagError

MCAP_MAGIC = b'\x89MCAP0\r\n'


@dataclass
class ScanResult:
    """What a sequential scan of one MCAP file found."""

    path: Path
    complete: bool                   # the file ends with a valid footer
    messages: int = 0                # messages in complete chunks
    stop_reason: str = ''            # why the scan ended early ('' for a complete file)


def check_bag_dir(path: Path) -> None:
    """Raise :class:`BagError` unless ``path`` is a directory (a rosbag2 bag)."""
    if not path.exists():
        raise BagError(f'{path}: no such bag')
    if not path.is_dir():
        raise BagError(f'{path} is not a bag directory (a rosbag2 bag is a directory holding '
                       f'metadata.yaml and .mcap files)')


def staged_files(path: Path) -> list[Path]:
    """MCAP files of a bag: beside metadata.yaml and in unfinished split folders."""
    top = sorted(path.glob('*.mcap'))
    staged = sorted(p for p in path.glob('*/*.mcap') if p.parent.name == p.stem)
    return top + staged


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
