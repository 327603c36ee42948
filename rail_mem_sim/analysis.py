"""rail-mem-analyze: DAF and jump-class tables from recorded bags.

A bag of sim_node's topics is split into runs: ``run_id`` changes at every reset and
``sim/run_info`` carries each run's full configuration (a new revision at every run-time
parameter change). The ``contact/state`` arrays of a run are joined in step order
(``first_step`` must continue without a gap) and handed to the same
:func:`rail_mem_sim.model.jumps.summarize` that ``rail-mem-study`` calls, so a lossless bag
gives the study's result exactly. A run counts when it was recorded from its first step to
``solver.distance``; other runs are reported as partial.

Data flows one way: this module reads bags and never imports the nodes.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np
import yaml

from rail_mem_sim import bagio, tables
from rail_mem_sim.model import paper
from rail_mem_sim.model.jumps import summarize
from rail_mem_sim.model.params import ConfigError, analysis_layout, validate
from rail_mem_sim.progress import ProgressBar

PROG = 'rail-mem-analyze'
#: Topics the analysis reads (names without the leading slash).
RUN_INFO, CONTACT = 'sim/run_info', 'contact/state'
CONTACT_FIELDS = ('time', 'position', 'contact_force', 'in_contact', 'rail_deflection')

EXIT_OK, EXIT_NO_RESULT, EXIT_BAD_BAG = 0, 1, 2


@dataclass
class Run:
    """One run of a recording: its configuration, contact history and summary."""

    bag: str
    run_id: int
    revisions: list[dict[str, Any]] = field(default_factory=list)   # RunInfo, by revision
    chunks: list[dict[str, np.ndarray]] = field(default_factory=list)
    first_step: int | None = None
    next_step: int | None = None
    static_load: float = math.nan
    last_stamp: float = -math.inf                                    # of the last contact/state
    complete: bool = False
    problem: str = ''
    summary: dict[str, Any] = field(default_factory=dict)
    arrays: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def effective_revisions(self) -> list[dict[str, Any]]:
        """Revisions in force while steps were recorded: a change takes effect after its stamp,
        so one made once the run had finished (stamp = the last step's) never shaped its data."""
        live = [r for r in self.revisions if r['stamp'] < self.last_stamp]
        return live or self.revisions[:1]

    @property
    def config(self) -> dict[str, Any]:
        """The configuration in force at the run's last recorded step."""
        revisions = self.effective_revisions
        return revisions[-1]['config'] if revisions else {}

    @property
    def case(self) -> dict[str, float]:
        """The case of the paper's grids this run belongs to."""
        cfg = self.config
        return {'amplitude_m': float(cfg['irregularity.amplitude']),
                'speed_m_s': float(cfg['vehicle.speed']),
                'stiffness_ratio': float(cfg['transition.stiffness_ratio'])}

    def describe(self) -> str:
        """One line naming the run and its state."""
        text = f'{self.bag} run {self.run_id}'
        if self.revisions:
            c = self.case
            text += (f' (a = {c["amplitude_m"] * 1e3:g} mm, v = {c["speed_m_s"]:g} m/s, '
                     f'n = {c["stiffness_ratio"]:g})')
        return text + (f': {self.problem}' if self.problem else '')


# --------------------------------------------------------------------------- reading a bag

def _topic(name: str) -> str:
    return name.lstrip('/')


def _seconds(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def _run_config(info) -> dict[str, Any]:
    values = {n: yaml.safe_load(v) for n, v in zip(info.parameter_names, info.parameter_values)}
    return validate(values)


def _add_run_info(runs: dict[int, Run], bag: str, info) -> None:
    run = runs.setdefault(info.run_id, Run(bag, info.run_id))
    if any(r['revision'] == info.revision for r in run.revisions):
        return  # transient-local repeats of a revision already seen
    run.revisions.append({'revision': int(info.revision), 'reason': str(info.reason),
                          'stamp': _seconds(info.header.stamp), 'config': _run_config(info)})
    run.revisions.sort(key=lambda r: r['revision'])


def _add_contact(runs: dict[int, Run], bag: str, msg) -> None:
    run = runs.setdefault(msg.run_id, Run(bag, msg.run_id))
    if run.problem.startswith('gap'):
        return
    first, n = int(msg.first_step), len(msg.position)
    if run.next_step is None:
        run.first_step = first
    elif first != run.next_step:
        kind = 'gap' if first > run.next_step else 'overlap'
        run.problem = (f'{kind} in contact/state: expected step {run.next_step}, got step '
                       f'{first} ({abs(first - run.next_step)} steps)')
        return
    run.next_step = first + n
    run.last_stamp = _seconds(msg.header.stamp)
    run.static_load = float(msg.static_load)
    run.chunks.append({f: np.asarray(getattr(msg, f)) for f in CONTACT_FIELDS})


def read_runs(path: str | Path, progress: bool = False) -> tuple[list[Run], list[str]]:
    """The runs recorded in one bag (not yet summarised) and the reader's warnings.

    Raises
    ------
    bagio.BagError
        Missing, unreadable or foreign bag.
    """
    reader = bagio.BagReader(path)
    names = {_topic(t): t for t in reader.topics}
    if CONTACT not in names or RUN_INFO not in names:
        found = ', '.join(sorted(reader.topics)) or 'no topics'
        raise bagio.BagError(f'{path} holds no rail_mem_sim recording: {CONTACT} and '
                             f'{RUN_INFO} are missing (found {found})')
    wanted = [names[t] for t in (RUN_INFO, CONTACT)]
    total = sum(reader.topics[t][1] for t in wanted)
    bar = ProgressBar(total, f'reading {Path(path).name}') if progress and total > 20000 else None
    runs: dict[int, Run] = {}
    for i, m in enumerate(reader.messages(wanted)):
        topic = _topic(m.topic)
        if topic == RUN_INFO:
            _add_run_info(runs, str(path), m.msg)
        else:
            _add_contact(runs, str(path), m.msg)
        if bar is not None and i % 5000 == 0:
            bar.update(i)
    if bar is not None:
        bar.update(total)
        bar.close()
    return [runs[k] for k in sorted(runs)], list(reader.warnings)


def finish_run(run: Run) -> Run:
    """Join the run's arrays, decide whether it is complete and summarise it."""
    if run.chunks:
        run.arrays = {f: np.concatenate([c[f] for c in run.chunks]) for f in CONTACT_FIELDS}
        run.arrays['in_contact'] = run.arrays['in_contact'].astype(bool)
    run.chunks = []
    if run.problem:
        return run
    if not run.revisions:
        run.problem = 'no sim/run_info for this run (its configuration is unknown)'
    elif not run.arrays:
        run.problem = 'no contact/state messages'
    elif run.first_step != 0:
        run.problem = f'recording starts at step {run.first_step}, not at the start of the run'
    elif run.arrays['position'][-1] < run.config['solver.distance'] - 1e-9:
        run.problem = (f'recording ends at s = {run.arrays["position"][-1]:.3f} m, before '
                       f'solver.distance = {run.config["solver.distance"]:g} m')
    if run.arrays and run.revisions:
        run.summary = summarize(run.arrays['position'], run.arrays['contact_force'],
                                run.arrays['in_contact'], run.static_load,
                                analysis_layout(run.config))
    run.complete = not run.problem
    return run


def analyze_bag(path: str | Path, progress: bool = False) -> list[Run]:
    """Every run of a bag, summarised; ``run.complete`` tells the runs that count.

    This is the function to compare with ``rail-mem-study``: for a complete run,
    ``run.summary`` is ``jumps.summarize`` of the run's full contact history.
    """
    runs, _ = read_runs(path, progress)
    return [finish_run(r) for r in runs]


# --------------------------------------------------------------------------- cells and tables

def paper_class(case: Mapping[str, float]) -> str | None:
    """The class the paper publishes for a case (Table 5, else Table 3), None if none."""
    for table in ('table5', 'table3'):
        published = paper.paper_class(table, **case)
        if published is not None:
            return published
    return None


def run_cells(runs: Iterable[Run]) -> list[dict[str, Any]]:
    """Cells of :mod:`rail_mem_sim.tables`, one per complete run, in recording order."""
    cells = []
    for run in runs:
        if run.complete:
            s = run.summary
            cells.append({**run.case, 'jump_class': s['jump_class'],
                          'jump_count': s['jump_count'], 'daf': s['daf'],
                          'paper_class': paper_class(run.case)})
    return cells


def table_column(cells: Sequence[Mapping[str, Any]]) -> str:
    """Columns by stiffness ratio when the runs vary it (Table 5), else by speed (Table 3)."""
    return 'stiffness_ratio' if len({c['stiffness_ratio'] for c in cells}) > 1 else 'speed_m_s'


def write_outputs(runs: Sequence[Run], cells: list[dict[str, Any]], out: Path) -> list[Path]:
    """Markdown, CSV, JSON tables and the PNG plots into ``out``; the paths written."""
    from rail_mem_sim import figures  # matplotlib only when plots are asked for
    out.mkdir(parents=True, exist_ok=True)
    column = table_column(cells)
    written = [out / 'table.md', out / 'table.csv', out / 'table.json']
    written[0].write_text(tables.to_markdown(cells, column) + '\n', encoding='utf-8')
    written[1].write_text(tables.to_csv(cells), encoding='utf-8')
    written[2].write_text(json.dumps(tables.to_json(cells), indent=1) + '\n', encoding='utf-8')
    complete = [r for r in runs if r.complete]
    if len({c['stiffness_ratio'] for c in cells}) > 1:
        written.append(figures.plot_daf_vs_ratio(cells, out / 'daf_vs_ratio.png'))
    plot_runs = [{'case': r.case, 'config': r.config, 'summary': r.summary, 'arrays': r.arrays}
                 for r in complete if r.config['transition.stiffness_ratio'] != 1.0
                 or len({c['stiffness_ratio'] for c in cells}) > 1]
    for amplitude in sorted({r['case']['amplitude_m'] for r in plot_runs}):
        name = f'force_vs_x_minus_x0_a{amplitude * 1e3:g}mm.png'
        written.append(figures.plot_force_near_transition(plot_runs, amplitude, out / name))
    if complete:
        written.append(plot_deflection(complete, out / 'rail_deflection_at_contact.png'))
    return written


def plot_deflection(runs: Sequence[Run], path: Path) -> Path:
    """Rail deflection at the contact point at every step against N = v t / λ (Figs 3–4).

    One panel per irregularity amplitude; one line per run, labelled by what varies.
    """
    import matplotlib.pyplot as plt
    amplitudes = sorted({r.case['amplitude_m'] for r in runs})
    fig, axes = plt.subplots(len(amplitudes), 1, figsize=(9.0, 2.6 * len(amplitudes) + 0.8),
                             constrained_layout=True, squeeze=False, sharex=True)
    fig.suptitle('Rail deflection at the contact point (every solver step)')
    for ax, amplitude in zip(axes[:, 0], amplitudes):
        for run in (r for r in runs if r.case['amplitude_m'] == amplitude):
            c, cfg = run.case, run.config
            cycles = cfg['vehicle.speed'] * run.arrays['time'] / cfg['irregularity.wavelength']
            ax.plot(cycles, 1e3 * run.arrays['rail_deflection'], lw=0.7,
                    label=f'v {c["speed_m_s"]:g} m/s, n {c["stiffness_ratio"]:g}, '
                          f'{cfg["contact.model"]} ({run.summary["jump_class"]})')
        ax.set_title(f'a = {amplitude * 1e3:g} mm', fontsize='medium')
        ax.set_ylabel('mm, + down')
        ax.grid(True, alpha=0.3)
        ax.invert_yaxis()  # downward deflection drawn downward
        ax.legend(fontsize='x-small', loc='upper left', bbox_to_anchor=(1.01, 1.0))
    axes[-1, 0].set_xlabel('N = v t / λ')
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# --------------------------------------------------------------------------- command line

HELP_EPILOG = '''\
forms:
  rail-mem-analyze BAG... [--out DIR] [--json FILE]
      analyse recordings: per-run DAF and jump class, the paper-layout table on stdout
  rail-mem-analyze recover BAG...
      repair bags whose recorder was killed (metadata.yaml missing, MCAP without summary):
      rewrites the complete chunks in place, keeps the damaged file as NAME.mcap.unfinished
      and prints how many messages came back

An unfinished bag can also be analysed directly: its complete chunks are read and a warning
says how many messages that gave.

exit codes: 0 success; 1 no complete run, or a run with a gap in its steps; 2 a bag is
missing, unreadable or not a rail_mem_sim recording (or a usage error)
'''


def build_parser() -> argparse.ArgumentParser:
    """The analysis command line."""
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split('\n\n')[0],
                                epilog=HELP_EPILOG,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument('bags', nargs='+', metavar='BAG', help='rosbag2 directories (MCAP)')
    p.add_argument('--out', metavar='DIR', type=Path,
                   help='write table.md, table.csv, table.json and PNG plots here')
    p.add_argument('--json', metavar='FILE', type=Path,
                   help='write the cells as JSON (the shape of `rail-mem-study table5 --json`)')
    return p


def build_recover_parser() -> argparse.ArgumentParser:
    """The ``recover`` form."""
    p = argparse.ArgumentParser(prog=f'{PROG} recover',
                                description='Repair bags whose recorder did not close them.')
    p.add_argument('bags', nargs='+', metavar='BAG')
    return p


def _fail(message: str, code: int) -> int:
    print(f'{PROG}: {message}', file=sys.stderr)
    return code


def cmd_recover(argv: Sequence[str]) -> int:
    """Repair each bag; exit 2 if one cannot be repaired."""
    args = build_recover_parser().parse_args(argv)
    code = EXIT_OK
    for bag in args.bags:
        try:
            print(bagio.recover(bag).text())
        except (bagio.BagError, OSError, ConfigError) as err:
            code = _fail(str(err), EXIT_BAD_BAG)
    return code


def cmd_analyze(argv: Sequence[str]) -> int:
    """Analyse the bags, print the table, write the requested files."""
    args = build_parser().parse_args(argv)
    runs: list[Run] = []
    for bag in args.bags:
        try:
            found, warnings = read_runs(bag, progress=True)
        except (bagio.BagError, OSError, ConfigError) as err:
            return _fail(str(err), EXIT_BAD_BAG)
        for w in warnings:
            print(f'{PROG}: warning: {w}', file=sys.stderr)
        runs += [finish_run(r) for r in found]
    gaps = [r for r in runs if r.problem.startswith(('gap', 'overlap'))]
    for run in runs:
        if not run.complete:
            print(f'{PROG}: {"error" if run in gaps else "partial run"}: {run.describe()}',
                  file=sys.stderr)
    cells = run_cells(runs)
    if not cells:
        return _fail(f'no complete run in {", ".join(args.bags)} ({len(runs)} partial)',
                     EXIT_NO_RESULT)
    print(tables.to_markdown(cells, table_column(cells)))
    print(f'{len(cells)} complete run(s), {len(runs) - len(cells)} partial', file=sys.stderr)
    if args.json:
        document = tables.to_json(cells)
        document['partial_runs'] = [r.describe() for r in runs if not r.complete]
        args.json.write_text(json.dumps(document, indent=1) + '\n', encoding='utf-8')
    if args.out:
        for p in write_outputs(runs, cells, args.out):
            print(f'wrote {p}', file=sys.stderr)
    return EXIT_NO_RESULT if gaps else EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``rail-mem-analyze``."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] == 'recover':
        return cmd_recover(argv[1:])
    return cmd_analyze(argv)


if __name__ == '__main__':
    sys.exit(main())
