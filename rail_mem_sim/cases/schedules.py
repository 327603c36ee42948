"""Schedules for param_node: parameter cases or timed parameter steps (ROS-free).

A schedule file (YAML) has a ``name``/``description`` and one of

``grid: table5``
    the study grid of ``rail-mem-study table5``: every case is the full, validated model
    configuration the study runs, so a recorded run reproduces the study cell exactly;
``cases: [{set: {KEY: VALUE, ...}}, ...]``
    explicit parameter sets, each run after a reset to its end;
``steps: [{at_time: S | at_distance: M, set: {...}}, ...]``
    changes within one run (``reset_first`` and ``until_finished`` default to true).

``initial: {KEY: VALUE}`` is set once before anything else (e.g. ``real_time_factor``).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import yaml

from rail_mem_sim.cases.grids import grid_configs
from rail_mem_sim.model.params import DISCRETISATION_KEYS, ConfigError, flatten
from rail_mem_sim.paths import share_path

_TOP_KEYS = {'name', 'description', 'grid', 'cases', 'steps', 'initial', 'reset_first', 'until_finished'}


@dataclass(frozen=True)
class Case:
    """One run of a case schedule: a label for progress lines and the values to set."""
    label: dict[str, Any]
    values: dict[str, Any]


@dataclass(frozen=True)
class Step:
    """A timed change: at ``at_time`` s or ``at_distance`` m of the run, set ``values``."""
    values: dict[str, Any]
    at_time: float | None = None
    at_distance: float | None = None

    def when(self) -> str:
        return f't={self.at_time:g} s' if self.at_time is not None else f's={self.at_distance:g} m'


@dataclass(frozen=True)
class Schedule:
    name: str
    cases: list[Case] = field(default_factory=list)
    steps: list[Step] = field(default_factory=list)
    initial: dict[str, Any] = field(default_factory=dict)
    fixed: dict[str, Any] = field(default_factory=dict)
    reset_first: bool = True
    until_finished: bool = True


def schedules_dir() -> Path:
    """The shipped ``config/schedules`` folder."""
    return share_path('config', 'schedules')


def resolve(name_or_path: str) -> Path:
    """A schedule file from a name (``table5``) or a path; OSError naming what exists."""
    path = Path(name_or_path)
    if path.suffix in ('.yaml', '.yml') or path.exists():
        if not path.is_file():
            raise OSError(f'schedule file {path} does not exist')
        return path
    candidate = schedules_dir() / f'{name_or_path}.yaml'
    if not candidate.is_file():
        known = ', '.join(sorted(p.stem for p in schedules_dir().glob('*.yaml')))
        raise OSError(f'unknown schedule {name_or_path!r}: known schedules are {known}, or give a YAML path')
    return candidate


def _values(raw: Any, where: str) -> dict[str, Any]:
    if not isinstance(raw, Mapping):
        raise ConfigError(f'{where}: "set" must be a mapping of parameter names to values')
    return flatten(raw)


def _grid_cases(table: str) -> tuple[list[Case], dict[str, Any]]:
    labels, configs = grid_configs(table)
    # The discretisation is read-only in sim_node: a case must agree with the node on it.
    cases = [Case(dict(label), {k: v for k, v in cfg.items() if k not in DISCRETISATION_KEYS})
             for label, cfg in zip(labels, configs, strict=True)]
    fixed = {k: configs[0][k] for k in DISCRETISATION_KEYS} if configs else {}
    return cases, fixed


def _steps(raw: Any) -> list[Step]:
    steps = []
    for i, item in enumerate(raw or [], start=1):
        where = f'step {i}'
        if not isinstance(item, Mapping) or ('at_time' in item) == ('at_distance' in item):
            raise ConfigError(f'{where}: give exactly one of at_time [s] or at_distance [m], and set')
        at = float(item.get('at_time', item.get('at_distance')))
        if not at >= 0.0:
            raise ConfigError(f'{where}: {at!r} must be a number >= 0')
        key = 'at_time' if 'at_time' in item else 'at_distance'
        steps.append(Step(_values(item.get('set'), where), **{key: at}))
    return steps


def load_schedule(name_or_path: str) -> Schedule:
    """Read and check a schedule; ConfigError/OSError name the problem."""
    path = resolve(name_or_path)
    with open(path, encoding='utf-8') as fh:
        raw = yaml.safe_load(fh) or {}
    if not isinstance(raw, Mapping):
        raise ConfigError(f'{path}: expected a mapping at the top level')
    unknown = sorted(set(raw) - _TOP_KEYS)
    if unknown:
        raise ConfigError(f'{path}: unknown key {unknown[0]!r}; allowed: {", ".join(sorted(_TOP_KEYS))}')
    kinds = [k for k in ('grid', 'cases', 'steps') if k in raw]
    if len(kinds) != 1:
        raise ConfigError(f'{path}: give exactly one of grid, cases or steps (found {kinds or "none"})')
    name = str(raw.get('name', path.stem))
    initial = _values(raw.get('initial', {}), 'initial')
    if 'grid' in raw:
        cases, fixed = _grid_cases(str(raw['grid']))
        return Schedule(name, cases=cases, initial=initial, fixed=fixed)
    if 'cases' in raw:
        sets = [_values(c.get('set') if isinstance(c, Mapping) else None, f'case {i}')
                for i, c in enumerate(raw['cases'] or [], start=1)]
        cases = [Case(values, values) for values in sets]
        return Schedule(name, cases=cases, initial=initial)
    return Schedule(name, steps=_steps(raw['steps']), initial=initial,
                    reset_first=bool(raw.get('reset_first', True)),
                    until_finished=bool(raw.get('until_finished', True)))

