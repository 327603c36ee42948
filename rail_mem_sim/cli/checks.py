"""Checks of a command's options and output paths, made before anything runs or any file is
created.

A run of minutes must not end in a write that fails (a folder given for a file, a folder
that does not exist or cannot be written): each check raises ConfigError in one line naming
the path and what is wrong with it.
"""
from __future__ import annotations

import argparse
import errno
import math
import os
from pathlib import Path
from typing import Callable, Sequence

from rail_mem_sim.model.params import ConfigError, escaped
from rail_mem_sim.nodes.options import as_typed, number
from rail_mem_sim.progress import take_interrupts


def take_sigint() -> None:
    """Take SIGINT as a terminal's Ctrl-C (KeyboardInterrupt) even where it came ignored, and
    never lose it: a command a script starts in the background (``cmd &`` without job
    control) inherits SIGINT ignored, so ``kill -INT`` would not stop a sweep or a settlement
    study cleanly (its store flushed, "rerun to resume"), and a KeyboardInterrupt raised inside
    a Dask gc callback is dropped by Python: the sweep's loop asks again between results
    (:func:`rail_mem_sim.progress.raise_if_interrupted`). The nodes do the same
    (:mod:`rail_mem_sim.nodes.spinning`)."""
    take_interrupts()


def _writable_folder(folder: Path, what: str) -> None:
    if not folder.is_dir():
        raise ConfigError(f'{what}: its folder {folder} does not exist')
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ConfigError(f'{what}: its folder {folder} is not writable')


def name_problem(path: str | os.PathLike, what: str = '') -> str:
    """Why ``path`` cannot name an output ('' if it can): a control character (a newline would
    split every line that names the file), or a name longer than the file system takes (the
    OSError a stat of it raises, ENAMETOOLONG). ``what`` (an option) leads the message."""
    text, lead = str(path), f'{what} ' if what else ''
    if not text.isprintable():
        return (f'{lead}{escaped(text)}: a name with control characters (a newline, a tab, an '
                f'escape) would break every line that names it: allowed printable characters only')
    name_max, path_max = os.pathconf('/', 'PC_NAME_MAX'), os.pathconf('/', 'PC_PATH_MAX')
    longest = max(len(os.fsencode(part)) for part in Path(text).absolute().parts)
    if longest > name_max or len(os.fsencode(text)) >= path_max:
        return (f'{lead}{text}: {os.strerror(errno.ENAMETOOLONG)}: allowed names of at most '
                f'{name_max} bytes a folder, {path_max - 1} in all')
    try:
        Path(text).absolute().exists()
    except OSError as err:      # what a stat of it says (a loop of links is not an error here)
        return f'{lead}{text}: {err.strerror or err}'
    return ''


def _named(path: str) -> None:
    problem = name_problem(path)
    if problem:
        raise ConfigError(problem)


def output_file(path: str | None, suffixes: Sequence[str] = ()) -> None:
    """``path`` can be written as a file: a name :func:`name_problem` accepts, not a folder, in
    a writable folder, with one of ``suffixes`` (e.g. ``('.png',)``) when given. None (no such
    output) passes."""
    if not path:
        return
    _named(path)
    target = Path(path)
    if suffixes and target.suffix.lower() not in suffixes:
        raise ConfigError(f'{path}: expected a {" or ".join(suffixes)} file')
    if target.is_dir():
        raise ConfigError(f'{path} is a folder: expected a file name')
    if target.exists() and not os.access(target, os.W_OK):
        raise ConfigError(f'{path} exists and is not writable')
    _writable_folder(target.resolve().parent, path)


def output_folder(path: str | None) -> None:
    """``path`` is a writable folder or can be made as one (its nearest existing ancestor is
    a writable folder) under a name :func:`name_problem` accepts. None passes."""
    if not path:
        return
    _named(path)
    target = Path(path).resolve()
    if target.exists():
        if not target.is_dir():
            raise ConfigError(f'{path} exists and is not a folder')
        _writable_folder(target, path)
        return
    ancestor = next(p for p in target.parents if p.exists())
    if not ancestor.is_dir():
        raise ConfigError(f'{path}: {ancestor} is not a folder')
    _writable_folder(ancestor, path)


def bounded(name: str, value: float, low: float, high: float, unit: str = '',
            low_open: bool = False) -> float:
    """``value`` of option ``name`` in [low, high] (or (low, high]); NaN fails too;
    ConfigError naming the option, the value and the range otherwise."""
    inside = (low < value if low_open else low <= value) and value <= high
    if not (math.isfinite(value) and inside):
        bracket = '(' if low_open else '['
        raise ConfigError(f'{name} {as_typed(value)} is out of range: allowed {bracket}{low:g}, '
                          f'{high:g}]{" " + unit if unit else ""}')
    return value


def ranged(cast: Callable[[str], float], low: float, high: float, allowed: str, what: str,
           unit: str = '') -> Callable[[str], float]:
    """An argparse type: the text read by ``cast`` (int or float) and in [low, high] (NaN is
    not); its errors name the value and ``allowed``, the range in words."""
    def parse(text: str) -> float:
        try:
            value = number(text) if cast is float else cast(text)   # the text kept for a refusal
        except ValueError:
            raise argparse.ArgumentTypeError(f'{text!r} is not {what}') from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f'{as_typed(value)}{unit} is out of range: allowed {allowed}')
        return cast(value)
    return parse


#: Most worker processes a command starts on this machine: more than a few per core only
#: share the cores and multiply the memory (each worker holds the model, ~0.2 GB).
MAX_PROCESSES = 4 * (os.cpu_count() or 1)
#: A number of worker processes (``--jobs``, ``--workers``).
processes = ranged(int, 1, MAX_PROCESSES, f'1 to {MAX_PROCESSES} (4 per core)', 'an integer')
