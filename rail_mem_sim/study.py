"""rail-mem-study: run the train-track model without ROS, reproduce the paper's tables and figures.

Commands
--------
``run``      one simulation; a JSON summary on stdout, optionally a time-series CSV.
``table3``   the paper's Table 3 grid (uniform track), model beside paper.
``table5``   the paper's Table 5 grid (stiffness transition at 90 m/s), model beside paper.
``figures``  PNG plots in the manner of the paper's Figures 3-7.

Progress goes to stderr, results to stdout; a bad input ends with a one-line message and a
non-zero exit code.
"""
from __future__ import annotations

import argparse
import functools
import json
import math
import multiprocessing
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from rail_mem_sim import tables
from rail_mem_sim.model import paper
from rail_mem_sim.model.jumps import summarize
from rail_mem_sim.model.params import (ConfigError, GridSpec, analysis_layout, load_config,
                                       load_grid, parse_override, read_yaml, validate)
from rail_mem_sim.model.solver import TrackVehicleModel
from rail_mem_sim.progress import ProgressBar

PROG = "rail-mem-study"
#: Steps per call of ``advance``: long enough to keep Python overhead small, short enough
#: for a smooth progress bar.
CHUNK_STEPS = 200
#: Columns of the time-series CSV: (header, StepBatch field).
TIMESERIES_COLUMNS = (
    ("time_s", "time"),
    ("position_m", "position"),
    ("contact_force_N", "contact_force"),
    ("rail_deflection_contact_m", "rail_deflection_contact"),
    ("wheelset_displacement_m", "wheelset_displacement"),
    ("in_contact", "in_contact"),
)


# --------------------------------------------------------------------------- one simulation

def simulate(config: Mapping[str, Any], fields: Sequence[str],
             progress: Callable[[float], None] | None = None) -> dict[str, Any]:
    """Run one case to ``solver.distance`` and summarise it.

    Parameters
    ----------
    config
        A validated flat configuration (see :func:`rail_mem_sim.model.params.load_config`).
    fields
        StepBatch fields to return as arrays (one value per time step), beside the summary.
    progress
        Called with the travelled distance (m) after every chunk of steps.

    Returns
    -------
    dict
        ``summary`` (the JSON of ``run``), ``arrays`` (the requested fields) and ``model``.
    """
    model = TrackVehicleModel(dict(config))  # starts from the steady state
    keep = set(fields) | {"time", "position", "contact_force", "in_contact"}
    chunks: dict[str, list[np.ndarray]] = {f: [] for f in keep}
    wall = 0.0
    while not model.finished:
        t0 = time.perf_counter()
        batch = model.advance(CHUNK_STEPS)
        wall += time.perf_counter() - t0
        for f in keep:
            chunks[f].append(np.asarray(getattr(batch, f)))
        if progress is not None:
            progress(model.position)
    arrays = {f: np.concatenate(v) if v else np.empty(0) for f, v in chunks.items()}
    summary = _summary(config, model, arrays, wall)
    return {"summary": summary, "arrays": {f: arrays[f] for f in fields}, "model": model}


def _summary(config: Mapping[str, Any], model: TrackVehicleModel,
             arrays: Mapping[str, np.ndarray], wall_time: float) -> dict[str, Any]:
    """The jumps summary over the analysis window, the step count and the stepping time."""
    out = summarize(arrays["position"], arrays["contact_force"], arrays["in_contact"],
                    model.static_load, analysis_layout(config), arrays["time"])
    out.update(steps=int(arrays["position"].size), wall_time_s=wall_time)
    return _plain(out)


def _plain(value: Any) -> Any:
    """JSON-ready Python values: numpy scalars and arrays unwrapped, NaN as None (null)."""
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def write_timeseries(path: str | Path, arrays: Mapping[str, np.ndarray]) -> None:
    """One row per time step, the columns of :data:`TIMESERIES_COLUMNS`."""
    data = np.column_stack([np.asarray(arrays[f], dtype=float) for _, f in TIMESERIES_COLUMNS])
    header = ",".join(h for h, _ in TIMESERIES_COLUMNS)
    fmt = ["%.9g"] * (len(TIMESERIES_COLUMNS) - 1) + ["%d"]
    np.savetxt(path, data, delimiter=",", header=header, comments="", fmt=fmt)


def cmd_run(args: argparse.Namespace) -> int:
    config = load_config(args.config, args.set)
    fields = [f for _, f in TIMESERIES_COLUMNS] if args.timeseries else []
    bar = ProgressBar(config["solver.distance"], "run")
    result = simulate(config, fields, progress=bar.update)
    bar.close()
    summary = result["summary"]
    if args.profile:
        r, deflection = result["model"].rail_profile()
        summary["rail_profile"] = {"r_m": _plain(np.asarray(r)),
                                   "deflection_m": _plain(np.asarray(deflection))}
    if args.timeseries:
        write_timeseries(args.timeseries, result["arrays"])
    json.dump(summary, sys.stdout, allow_nan=False)
    sys.stdout.write("\n")
    return 0


# --------------------------------------------------------------------------- the paper's grids

def config_dir() -> Path:
    """The ``config/`` folder: beside the package in a checkout, else the installed share."""
    here = Path(__file__).resolve().parent.parent / "config"
    if here.is_dir():
        return here
    from ament_index_python.packages import get_package_share_directory  # installed layout only
    return Path(get_package_share_directory("rail_mem_sim")) / "config"


@dataclass(frozen=True)
class BaseChange:
    """A change of a grid's base parameters (``--config FILE``, ``--set KEY=VALUE``).

    The file goes on top of the grid's base parameter set; the grid's own layout (window,
    run length, uniform track for Table 3) is then applied again, so a full parameter file
    cannot undo it; ``--set`` comes last and may change anything but the grid axes.
    """

    config_file: str | None = None
    overrides: tuple[str, ...] = ()

    @classmethod
    def from_args(cls, args: argparse.Namespace) -> "BaseChange":
        load_config(args.config, args.set)  # report a bad file or value before any run
        return cls(args.config, tuple(args.set))


def grid_configs(table: str, change: BaseChange = BaseChange()) -> tuple[list[dict], list[dict]]:
    """The cases of a paper grid (amplitude, speed, stiffness ratio) and their configurations."""
    path = config_dir() / f"{table}.yaml"
    spec = load_grid(path)
    layout = {k.removeprefix("config."): v for k, v in read_yaml(path).items()
              if k.startswith("config.")}
    user = read_yaml(change.config_file) if change.config_file else {}
    base = {**spec.config, **user, **layout, **dict(map(parse_override, change.overrides))}
    spec = GridSpec(validate(base), spec.axes, spec.run)
    configs = [config for _, config in spec.cases()]
    cases = [{"amplitude_m": c["irregularity.amplitude"], "speed_m_s": c["vehicle.speed"],
              "stiffness_ratio": c["transition.stiffness_ratio"]} for c in configs]
    return cases, configs


def run_cases(configs: Sequence[Mapping[str, Any]], jobs: int, label: str,
              fields: Sequence[str] = ()) -> list[dict[str, Any]]:
    """``summary`` and ``arrays`` of each case, in order, over ``jobs`` processes."""
    bar = ProgressBar(len(configs), label)
    bar.update(0)
    work = functools.partial(_case_result, tuple(fields))
    results: list[dict[str, Any]] = []
    if jobs <= 1:
        outputs = map(work, configs)
    else:
        pool = multiprocessing.get_context("fork").Pool(min(jobs, len(configs)))
        outputs = pool.imap(work, configs)
    try:
        for result in outputs:
            results.append(result)
            bar.update(len(results))
    finally:
        if jobs > 1:
            pool.terminate()
        bar.close()
    return results


def _case_result(fields: tuple[str, ...], config: Mapping[str, Any]) -> dict[str, Any]:
    result = simulate(config, fields)
    return {"summary": result["summary"], "arrays": result["arrays"]}


def table_cells(table: str, cases: Sequence[Mapping[str, float]],
                summaries: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Cells for :mod:`rail_mem_sim.tables`: each case with the model's result and the paper's."""
    cells = []
    for case, s in zip(cases, summaries, strict=True):
        cells.append({**case, "jump_class": s["jump_class"], "jump_count": s["jump_count"],
                      "daf": s["daf"], "paper_class": paper.paper_class(table, **case)})
    return cells


def run_table(table: str, change: BaseChange, jobs: int,
              fields: Sequence[str] = ()) -> tuple[list[dict], list[dict], float]:
    """Run a paper grid with a change of its base parameters.

    Returns the table cells, the per-case results (summary and requested arrays) and the
    grid's wall time in seconds.
    """
    cases, configs = grid_configs(table, change)
    t0 = time.perf_counter()
    results = run_cases(configs, jobs, table, fields)
    wall = time.perf_counter() - t0
    return table_cells(table, cases, [r["summary"] for r in results]), results, wall


def cmd_table(args: argparse.Namespace) -> int:
    cells, _, wall = run_table(args.command, BaseChange.from_args(args), args.jobs)
    column = "speed_m_s" if args.command == "table3" else "stiffness_ratio"
    print(tables.to_markdown(cells, column))
    print(f"{args.command}: {len(cells)} cases on {args.jobs} process(es) in {wall:.1f} s",
          file=sys.stderr)
    if args.json:
        document = tables.to_json(cells)
        document["wall_time_s"] = wall
        document["jobs"] = args.jobs
        Path(args.json).write_text(json.dumps(document, indent=1) + "\n", encoding="utf-8")
    return 0


# --------------------------------------------------------------------------- command line

def _add_config_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", metavar="FILE",
                   help="YAML parameter file (flat dotted or nested keys) on top of the defaults")
    p.add_argument("--set", metavar="KEY=VALUE", action="append", default=[],
                   help="override one parameter, e.g. --set vehicle.speed=70 (repeatable)")


def _jobs(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"--jobs must be at least 1, got {value}")
    return value


def _add_jobs_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--jobs", type=_jobs, default=os.cpu_count() or 1,
                   help="worker processes, one case each at a time (default: all cores)")


GRID_NOTE = ("The grid, its axes and its run layout come from config/%s.yaml. --config FILE "
             "replaces values of the base parameter set (the grid's layout is kept), --set "
             "KEY=VALUE changes anything but the grid axes, e.g. --set "
             "vehicle.wheelset_mass=658 for a sensitivity run.")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("run", help="one simulation, JSON summary on stdout",
                       description="Run one case to solver.distance and print a JSON summary.")
    _add_config_options(p)
    p.add_argument("--timeseries", metavar="FILE.csv",
                   help="write one CSV row per time step: " +
                   ", ".join(h for h, _ in TIMESERIES_COLUMNS))
    p.add_argument("--profile", action="store_true",
                   help="add the rail deflection profile at the last step (rail_profile)")
    p.set_defaults(func=cmd_run)

    for name, what in (("table3", "Table 3: uniform track, classes by amplitude and speed"),
                       ("table5", "Table 5: transition at 90 m/s, classes by amplitude and n")):
        p = sub.add_parser(name, help=what,
                           description=f"Run the paper's {what}; Markdown on stdout. "
                           + GRID_NOTE % name)
        _add_config_options(p)
        _add_jobs_option(p)
        p.add_argument("--json", metavar="FILE",
                       help='write {"cells": [...], "matches": k, "total": m}')
        p.set_defaults(func=cmd_table)

    p = sub.add_parser("figures", help="PNG plots in the manner of the paper's Figs 3-7",
                       description="Write fig3_*.png ... fig7_*.png in the manner of the "
                       "paper, from the Table 3 and Table 5 grids. " + GRID_NOTE % "table3/table5")
    _add_config_options(p)
    p.add_argument("--out", metavar="DIR", required=True, help="output folder (created)")
    _add_jobs_option(p)
    p.set_defaults(func=cmd_figures)
    return parser


def cmd_figures(args: argparse.Namespace) -> int:
    from rail_mem_sim import figures  # matplotlib only when figures are asked for
    written = figures.make_all(Path(args.out), BaseChange.from_args(args), args.jobs)
    for path in written:
        print(path)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``rail-mem-study``; returns the exit code."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except ConfigError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
    except OSError as exc:
        print(f"{PROG}: error: {exc.filename or ''}: {exc.strerror or exc}", file=sys.stderr)
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    return 2


if __name__ == "__main__":
    sys.exit(main())
