"""Sweeps: axes over any schema keys, expanded into validated cases, and a Parquet store of
their results that a rerun resumes.

A sweep file names a base configuration and axes, crossed (``mode: grid``, the default) or
zipped (``mode: zip``)::

    base: {vehicle.speed: 90.0, solver.distance: 90.0}
    axes:
      transition.stiffness_ratio: [1, 2, 4, 8]                  # a list
      irregularity.amplitude: {start: 1.0e-4, stop: 3.0e-4, num: 3}   # num values, ends included
      vehicle.wheelset_mass: {start: 600, stop: 900, step: 150}  # start, start + step, ... <= stop
      irregularity.seed: {seeds: 20}                             # the integers 0 ... 19
    report: {field: daf, x: transition.stiffness_ratio}         # sweep-report's defaults

Every case is validated like ``rail-mem-study run`` before anything runs, and keyed by a hash
of its validated configuration and of the model's source files (:func:`model_version`): the
store (:class:`ResultStore`) holds one row per key, so a rerun runs only what is missing.
"""
from __future__ import annotations

import fcntl
import functools
import hashlib
import itertools
import json
import math
import os
import time
import traceback
import uuid
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

from rail_mem_sim.model import params
from rail_mem_sim.model.params import (SCHEMA, ConfigError, ConfigWarning, check_run, clip,
                                      flatten, load_yaml, read_yaml, run_steps, shown, validate)
from rail_mem_sim.study.engine import Engine

MODES = ('grid', 'zip')
SPEC_KEYS = ('base', 'base_file', 'mode', 'axes', 'report')
#: Summary fields of ``run`` and their Parquet types: every part file has them all, null where
#: a case failed, so any part's schema is the dataset's.
SUMMARY_TYPES = {
    'static_load_N': 'float64', 'daf': 'float64', 'max_contact_force_N': 'float64',
    'min_contact_force_N': 'float64', 'jump_count': 'int64', 'jump_class': 'string',
    'jump_positions_m': 'list<float64>', 'episodes': 'json', 'window_start_m': 'float64',
    'window_end_m': 'float64', 'steps': 'int64', 'wall_time_s': 'float64',
}
#: Columns that say which case a row is and how it went.
CASE_COLUMNS = ('case_key', 'case_index', 'status', 'error', 'model_version')
OK, FAILED = 'ok', 'failed'
#: Part files of the store, under ``DIR/cases``; a file being written starts with ``.``,
#: which pyarrow.dataset ignores.
CASES_DIR = 'cases'
META_FILE = 'sweep.json'


# --------------------------------------------------------------------------- spec and cases

@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep file: flat base values, ordered axes ``{key: [values]}``, the mode and
    the report defaults (``field``, ``x``, ``y``)."""

    base: dict[str, Any]
    axes: dict[str, list]
    mode: str = 'grid'
    report: dict[str, str] = field(default_factory=dict)
    source: str = 'sweep'


@dataclass(frozen=True)
class Case:
    """One case of a sweep: its place, its axis values, its validated configuration, its key."""

    index: int
    point: dict[str, Any]
    config: dict[str, Any]
    key: str
    model_version: str

    def label(self) -> str:
        return ', '.join(f'{k}={v:g}' if isinstance(v, float) else f'{k}={v}'
                         for k, v in self.point.items())


def _number(text: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f'{text}: {shown(value)} is not a number')
    return value


def axis_values(key: str, raw: Any) -> list:
    """The values of one axis: a list, ``{start, stop, num}`` (evenly spaced, both ends),
    ``{start, stop, step}`` (start, start + step, ... up to stop) or ``{seeds: N[, first: K]}``
    (the integers K ... K + N - 1)."""
    where = f'axis {clip(key)}'
    if isinstance(raw, list):
        if not raw:
            raise ConfigError(f'{where}: the list of values is empty')
        return raw
    if not isinstance(raw, Mapping):
        raise ConfigError(f'{where}: {shown(raw)} is not a list, {{start, stop, num}}, '
                          f'{{start, stop, step}} or {{seeds: N}}')
    forms = {frozenset({'start', 'stop', 'num'}), frozenset({'start', 'stop', 'step'}),
             frozenset({'seeds'}), frozenset({'seeds', 'first'})}
    if frozenset(raw) not in forms:
        raise ConfigError(f'{where}: {shown(dict(raw))} is none of {{start, stop, num}}, '
                          f'{{start, stop, step}}, {{seeds: N}}, {{seeds: N, first: K}}')
    if 'seeds' in raw:
        count, first = raw['seeds'], raw.get('first', 0)
        if not all(isinstance(v, int) and not isinstance(v, bool) for v in (count, first)) \
                or count < 1:
            raise ConfigError(f'{where}: seeds must be a positive integer and first an integer, '
                              f'got {shown(dict(raw))}')
        return list(range(first, first + count))
    start, stop = _number(where, raw['start']), _number(where, raw['stop'])
    if 'num' in raw:
        num = raw['num']
        if not isinstance(num, int) or isinstance(num, bool) or num < 1:
            raise ConfigError(f'{where}: num must be a positive integer, got {shown(num)}')
        return [float(v) for v in np.linspace(start, stop, num)]
    step = _number(where, raw['step'])
    if step <= 0 or stop < start:
        raise ConfigError(f'{where}: expected start <= stop and step > 0, got {shown(dict(raw))}')
    count = int(math.floor((stop - start) / step * (1 + 1e-12))) + 1
    exact = all(isinstance(v, int) for v in (start, step))
    return [start + i * step if exact else float(start + i * step) for i in range(count)]


def parse_spec(tree: Any, source: str = 'sweep', folder: Path | None = None) -> SweepSpec:
    """A sweep from its YAML tree (see the module docstring); ``base_file`` is read relative
    to ``folder``. Raises ConfigError naming the file and the part that is wrong."""
    if not isinstance(tree, Mapping) or not isinstance(tree.get('axes'), Mapping) \
            or not tree['axes']:
        raise ConfigError(f'{source}: not a sweep file: expected an "axes" mapping of '
                          f'parameter keys to values')
    extra = [k for k in tree if k not in SPEC_KEYS]
    if extra:
        raise ConfigError(f'{source}: unknown entry {clip(extra[0])!r}: a sweep file has '
                          f'{", ".join(SPEC_KEYS)}')
    mode = tree.get('mode', 'grid')
    if mode not in MODES:
        raise ConfigError(f'{source}: mode={shown(mode)} is not allowed: expected one of '
                          f'{", ".join(MODES)}')
    base = read_yaml((folder or Path('.')) / tree['base_file']) if tree.get('base_file') else {}
    if not isinstance(tree.get('base', {}), Mapping):
        raise ConfigError(f'{source}: base must be a mapping of parameters, '
                          f'got {shown(tree["base"])}')
    base.update(flatten(tree.get('base') or {}))
    try:
        axes = {str(k): axis_values(str(k), v) for k, v in tree['axes'].items()}
    except ConfigError as exc:
        raise ConfigError(f'{source}: {exc}') from None
    if mode == 'zip' and len({len(v) for v in axes.values()}) > 1:
        sizes = ', '.join(f'{k}: {len(v)}' for k, v in axes.items())
        raise ConfigError(f'{source}: mode zip needs axes of one length, got {sizes}')
    report = tree.get('report') or {}
    if not isinstance(report, Mapping) or set(report) - {'field', 'x', 'y'}:
        raise ConfigError(f'{source}: report takes field, x and y, got {shown(report)}')
    return SweepSpec(base, axes, mode, dict(report), source)


def load_spec(path: str | Path) -> SweepSpec:
    """Read a sweep file (YAML; see the module docstring)."""
    path = Path(path)
    return parse_spec(load_yaml(path), str(path), path.parent)


def points(spec: SweepSpec) -> list[dict[str, Any]]:
    """The axis values of every case: the product of the axes (grid) or their zip."""
    keys = list(spec.axes)
    rows = (itertools.product(*spec.axes.values()) if spec.mode == 'grid'
            else zip(*spec.axes.values()))
    return [dict(zip(keys, row)) for row in rows]


@functools.lru_cache(maxsize=1)
def model_version() -> str:
    """A hash of the model package's source files: a result is valid for this model only."""
    folder = Path(params.__file__).resolve().parent
    digest = hashlib.sha256()
    for path in sorted(folder.glob('*.py')):
        digest.update(path.name.encode() + b'\0' + path.read_bytes() + b'\0')
    return digest.hexdigest()[:16]


def case_key(config: Mapping[str, Any], version: str) -> str:
    """The key of a case: a hash of its validated configuration and the model version."""
    text = json.dumps({'config': dict(config), 'model': version}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def expand(spec: SweepSpec) -> list[Case]:
    """Every case of the sweep, validated and keyed, before any runs.

    Raises
    ------
    ConfigError
        Naming the case (number and axis values) and the key, value and allowed range; or
        two cases of one configuration.
    """
    version = model_version()
    all_points = points(spec)
    cases: list[Case] = []
    first: dict[str, Case] = {}
    for i, point in enumerate(all_points):
        case = Case(i, point, {}, '', version)
        try:
            config = validate({**spec.base, **point})
            check_run(config)
        except ConfigError as exc:
            raise ConfigError(f'{spec.source}: case {i + 1} of {len(all_points)} '
                              f'({case.label()}): {exc}') from None
        case = Case(i, point, config, case_key(config, version), version)
        if case.key in first:
            raise ConfigError(f'{spec.source}: case {i + 1} ({case.label()}) is the '
                              f'configuration of case {first[case.key].index + 1} '
                              f'({first[case.key].label()}): each case must differ')
        first[case.key] = case
        cases.append(case)
    return cases


# --------------------------------------------------------------------------- running a case

def run_case(case: Case) -> dict[str, Any]:
    """The store row of one case, run by :func:`~rail_mem_sim.study.runner.simulate` (the
    function of ``run``); a case that raises or diverges gives a failed row with its error."""
    from rail_mem_sim.study.runner import simulate  # the solver only where a case runs
    row = _case_columns(case)
    if model_version() != case.model_version:
        return {**row, 'status': FAILED, 'error': f'this worker runs model {model_version()}, '
                f'the sweep model {case.model_version}: install the same rail_mem_sim'}
    try:
        with warnings.catch_warnings():  # said once for the sweep when it was expanded
            warnings.simplefilter('ignore', ConfigWarning)
            summary = simulate(case.config)[0].summary
    except Exception as exc:  # a case's failure is its result; the sweep goes on
        where = traceback.extract_tb(exc.__traceback__)[-1]
        return {**row, 'status': FAILED, 'error': f'{type(exc).__name__}: {exc} '
                f'({Path(where.filename).name}:{where.lineno})'}
    if summary.get('max_contact_force_N') is None:
        return {**row, **summary, 'status': FAILED,
                'error': 'diverged: the contact force is not finite (NaN or inf)'}
    return {**row, **summary}


def _case_columns(case: Case) -> dict[str, Any]:
    return {'case_key': case.key, 'case_index': case.index, 'status': OK, 'error': None,
            'model_version': case.model_version, **case.config}


def failed_row(case: Case, error: BaseException) -> dict[str, Any]:
    """The row of a case whose task could not finish (its workers died, say)."""
    return {**_case_columns(case), 'status': FAILED,
            'error': f'{type(error).__name__}: {clip(str(error))}'}


@dataclass
class SweepResult:
    """What a sweep run did: cases in the sweep, stored before, run now, failed now."""

    total: int
    stored_before: int
    ran: int = 0
    failed: int = 0


def run_sweep(cases: Sequence[Case], store: 'ResultStore', engine: Engine,
              on_row: Callable[[dict[str, Any]], None] | None = None) -> SweepResult:
    """Run the cases the store lacks on the engine, storing each row as it finishes."""
    todo = [c for c in cases if c.key not in store.keys]
    result = SweepResult(len(cases), len(cases) - len(todo))
    try:
        for i, outcome in engine.as_completed(run_case, todo, [c.key for c in todo],
                                              [run_steps(c.config) for c in todo]):
            try:
                row = outcome.result()
            except Exception as exc:  # the task itself was lost (KilledWorker): store why
                row = failed_row(todo[i], exc)
            store.add(row)
            result.ran += 1
            result.failed += row['status'] != OK
            if on_row is not None:
                on_row(row)
    finally:
        store.flush()
    return result


# --------------------------------------------------------------------------- the store

def _arrow_type(kind: str):
    import pyarrow as pa
    return {'float64': pa.float64(), 'int64': pa.int64(), 'string': pa.string(),
            'json': pa.string(), 'bool': pa.bool_(),
            'list<float64>': pa.list_(pa.float64())}[kind]


def _kind_of(value: Any) -> str:
    """The column kind of a summary value beyond :data:`SUMMARY_TYPES`."""
    if isinstance(value, bool):
        return 'bool'
    if isinstance(value, int):
        return 'int64'
    if isinstance(value, float):
        return 'float64'
    return 'string' if isinstance(value, str) else 'json'


def column_kinds(rows: Iterable[Mapping[str, Any]]) -> dict[str, str]:
    """The kind of every column: case columns, every schema key, the summary fields."""
    kinds = {k: 'int64' if k == 'case_index' else 'string' for k in CASE_COLUMNS}
    by_kind = {'float': 'float64', 'int': 'int64', 'segments': 'json'}   # segments: a list
    kinds.update({k: by_kind.get(p.kind, 'string') for k, p in SCHEMA.items()})
    kinds.update(SUMMARY_TYPES)
    for row in rows:
        for key, value in row.items():
            if key not in kinds and value is not None:
                kinds[key] = _kind_of(value)
    return kinds


def to_table(rows: Sequence[Mapping[str, Any]]):
    """The rows as a pyarrow Table of :func:`column_kinds` (nested values as JSON text)."""
    import pyarrow as pa
    kinds = column_kinds(rows)
    columns = {}
    for key, kind in kinds.items():
        values = [row.get(key) for row in rows]
        if kind == 'json':
            values = [None if v is None else json.dumps(v) for v in values]
        columns[key] = pa.array(values, type=_arrow_type(kind))
    return pa.table(columns)


class ResultStore:
    """The rows of a sweep under ``DIR``: Parquet part files in ``DIR/cases``, each written
    to a hidden name and renamed whole, so a reader sees rows only of finished parts.

    One sweep at a time writes a folder (an exclusive lock on ``DIR/.lock``). Rows are
    buffered and written every ``batch_rows`` rows or ``flush_seconds``, and at
    :meth:`flush`; a row whose key is stored already is never written again.
    """

    def __init__(self, folder: str | Path, batch_rows: int = 64, flush_seconds: float = 2.0,
                 meta: Mapping[str, Any] | None = None) -> None:
        self.folder = Path(folder)
        self.parts = self.folder / CASES_DIR
        self.parts.mkdir(parents=True, exist_ok=True)
        self._lock = open(self.folder / '.lock', 'a+')
        try:
            fcntl.flock(self._lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self._lock.close()
            raise ConfigError(f'{self.folder}: another sweep is writing there now') from None
        self.batch_rows, self.flush_seconds = batch_rows, flush_seconds
        self.keys: set[str] = set(read_keys(self.folder))
        self._rows: list[dict[str, Any]] = []
        self._last = time.monotonic()
        if meta is not None:
            _write_atomic(self.folder / META_FILE, json.dumps(meta, indent=1) + '\n')

    def __enter__(self) -> 'ResultStore':
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def add(self, row: Mapping[str, Any]) -> None:
        """Keep a finished case's row (written with the next part)."""
        if row['case_key'] in self.keys:
            return
        self.keys.add(row['case_key'])
        self._rows.append(dict(row))
        if len(self._rows) >= self.batch_rows or \
                time.monotonic() - self._last >= self.flush_seconds:
            self.flush()

    def flush(self) -> None:
        """Write the buffered rows as one part file now."""
        import pyarrow.parquet as pq
        self._last = time.monotonic()
        if not self._rows:
            return
        name = f'part-{time.strftime("%Y%m%dT%H%M%S")}-{uuid.uuid4().hex[:8]}.parquet'
        hidden = self.parts / f'.{name}'
        pq.write_table(to_table(self._rows), hidden)
        with open(hidden, 'rb') as fh:
            os.fsync(fh.fileno())
        os.replace(hidden, self.parts / name)
        self._rows = []

    def close(self) -> None:
        """Write what is buffered and release the folder."""
        try:
            self.flush()
        finally:
            self._lock.close()


def _write_atomic(path: Path, text: str) -> None:
    hidden = path.with_name(f'.{path.name}.{uuid.uuid4().hex[:8]}')
    hidden.write_text(text, encoding='utf-8')
    os.replace(hidden, path)


def dataset(folder: str | Path):
    """The store of ``folder`` as a ``pyarrow.dataset.Dataset`` (one row per case)."""
    import pyarrow.dataset as ds
    return ds.dataset(Path(folder) / CASES_DIR, format='parquet')


def read_keys(folder: str | Path) -> list[str]:
    """The keys of the cases stored in ``folder`` (none for a new folder)."""
    parts = Path(folder) / CASES_DIR
    if not parts.is_dir() or not any(parts.glob('part-*.parquet')):
        return []
    return dataset(folder).to_table(columns=['case_key']).column('case_key').to_pylist()


def read_rows(folder: str | Path) -> list[dict[str, Any]]:
    """Every stored row of ``folder``, in case order, as dicts (columns by dotted key)."""
    if not read_keys(folder):
        return []
    rows = dataset(folder).to_table().to_pylist()
    return sorted(rows, key=lambda r: r['case_index'])


def read_meta(folder: str | Path) -> dict[str, Any]:
    """The sweep's description in ``folder/sweep.json`` (axes, mode, report, model)."""
    path = Path(folder) / META_FILE
    if not path.is_file():
        raise ConfigError(f'{folder}: not a sweep folder (no {META_FILE})')
    return json.loads(path.read_text(encoding='utf-8'))


def sweep_meta(spec: SweepSpec, cases: Sequence[Case]) -> dict[str, Any]:
    """What ``sweep.json`` says of a sweep: its file, axes, mode, report defaults, size."""
    return {'source': spec.source, 'mode': spec.mode, 'axes': {k: list(v) for k, v in
                                                               spec.axes.items()},
            'base': spec.base, 'report': spec.report, 'cases': len(cases),
            'model_version': model_version()}


def check_same_sweep(folder: str | Path, spec: SweepSpec) -> None:
    """Refuse to mix sweeps: a folder holding a sweep over other axes is not this one's."""
    path = Path(folder) / META_FILE
    if not path.is_file():
        return
    stored = list(read_meta(folder).get('axes', {}))
    if stored != list(spec.axes):
        raise ConfigError(f'{folder} holds a sweep over {", ".join(stored) or "nothing"}, not '
                          f'over {", ".join(spec.axes)}: choose another --out')
