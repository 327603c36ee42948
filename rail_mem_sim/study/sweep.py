"""Running a sweep: each case by the function of ``rail-mem-study run``, on the engine, its
row into the store as it finishes.

The sweep's parts have their own rooms, re-exported here so that one import serves a user of
sweeps: the spec and its one expander in :mod:`rail_mem_sim.cases.sweeps`, the Parquet store
in :mod:`rail_mem_sim.study.store`.
"""
from __future__ import annotations

import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

from rail_mem_sim.cases.sweeps import (MAX_CASES, MODES, Case, SweepSpec, axis_values, case_key,
                                       expand, load_spec, model_version, parse_spec, points)
from rail_mem_sim.model.params import ConfigWarning, clip, run_steps
from rail_mem_sim.progress import said_once
from rail_mem_sim.study.engine import Engine
from rail_mem_sim.study.record import impact_columns
from rail_mem_sim.study.store import (CASE_COLUMNS, CASES_DIR, FAILED, META_FILE, OK,
                                      SUMMARY_TYPES, ResultStore, check_same_sweep, column_kinds,
                                      dataset, read_keys, read_meta, read_rows, sweep_meta,
                                      to_table)

__all__ = [
    'CASE_COLUMNS', 'CASES_DIR', 'FAILED', 'MAX_CASES', 'META_FILE', 'MODES', 'OK',
    'SUMMARY_TYPES', 'Case', 'ResultStore', 'SweepResult', 'SweepSpec', 'axis_values',
    'case_key', 'check_same_sweep', 'column_kinds', 'dataset', 'expand', 'failed_row',
    'load_spec', 'model_version', 'parse_spec', 'points', 'read_keys', 'read_meta', 'read_rows',
    'run_case', 'run_sweep', 'sweep_meta', 'to_table',
]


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
        with said_once(ConfigWarning, None):  # said once for the sweep when it was expanded
            summary = simulate(case.config)[0].summary
    except Exception as exc:  # a case's failure is its result; the sweep goes on
        where = traceback.extract_tb(exc.__traceback__)[-1]
        return {**row, 'status': FAILED, 'error': f'{type(exc).__name__}: {exc} '
                f'({Path(where.filename).name}:{where.lineno})'}
    if summary.get('max_contact_force_N') is None:
        return {**row, **summary, 'status': FAILED,
                'error': 'diverged: the contact force is not finite (NaN or inf)'}
    return {**row, **summary, **impact_columns(case.config, summary)}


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
