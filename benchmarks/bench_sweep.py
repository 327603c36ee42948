"""Benchmark of the sweep engine: a 200-case sweep, cases per second on a local Dask cluster of
1 and of 2 workers, beside a plain loop over the same cases in this process, in the same run.

Cases: Hertz contact, 600 elements, dt = 0.5 ms, 90 m/s, the Table 5 transition layout run to
``--distance`` m, stiffness ratio 1, 2, 4, 8 crossed with 50 irregularity amplitudes 0 ... 0.5
mm (``--cases`` other than 200 keeps four ratios). The plain loop calls the sweep's task
function (``study.sweep.run_case``) one case after the other; a sweep runs the same cases on
the engine into a fresh Parquet store, as ``rail-mem-study sweep`` does. CPU seconds (of this
process for the loop, of the workers on the engine) show the cost without the waits. Every
process loads
the compiled kernel before the clock starts (one short case each); the cluster's start-up is
timed apart. The machine's load average is printed with the figures: on a shared machine the
speed-up is what the other jobs leave.

Usage: ``python3 benchmarks/bench_sweep.py [--cases 200] [--distance 60]``. Exit code 0 when
2 workers reach the goal, :data:`GOAL` times the cases per second of the plain loop.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from rail_mem_sim.study import sweep  # noqa: E402
from rail_mem_sim.study.engine import Engine  # noqa: E402

#: Target: 2 workers at least this many times the plain loop's rate (2 cores).
GOAL = 1.8
RATIOS = (1.0, 2.0, 4.0, 8.0)


def cases(count: int, distance: float) -> list[sweep.Case]:
    """The cases, keyed by the model sources as they are now (they may change meanwhile in a
    shared checkout)."""
    sweep.model_version.cache_clear()
    per_ratio = max(count // len(RATIOS), 1)
    spec = sweep.parse_spec({
        'base': {'vehicle.speed': 90.0, 'solver.distance': distance,
                 'transition.position': distance / 2, 'analysis.sustained_window': 0.0},
        'axes': {'transition.stiffness_ratio': list(RATIOS),
                 'irregularity.amplitude': {'start': 0.0, 'stop': 5e-4, 'num': per_ratio}},
    }, 'bench')
    return sweep.expand(spec)


def warm_up() -> None:
    """Load the compiled kernel from the numba cache (one 3 m case)."""
    sweep.run_case(cases(4, 3.0)[0])


def plain_loop(todo: list[sweep.Case]) -> tuple[float, float]:
    """Wall and CPU seconds of running every case here, one after the other."""
    warm_up()
    wall, cpu = time.perf_counter(), time.process_time()
    rows = [sweep.run_case(c) for c in todo]
    assert all(r['status'] == sweep.OK for r in rows)
    return time.perf_counter() - wall, time.process_time() - cpu


def on_engine(todo: list[sweep.Case], workers: int) -> tuple[float, float, float]:
    """Start-up and sweep seconds on a local cluster of ``workers`` processes, and the CPU
    seconds its workers spent."""
    t0 = time.perf_counter()
    with Engine(workers=workers) as engine, tempfile.TemporaryDirectory() as folder:
        engine.client.run(warm_up)
        versions = set(engine.client.run(sweep.model_version).values())
        if versions != {todo[0].model_version}:
            sys.exit(f'bench_sweep: the model sources changed while the benchmark ran '
                     f'(workers {versions}, cases {todo[0].model_version}): run it again')
        cpu = engine.client.run(time.process_time)
        start = time.perf_counter()
        errors: list[str] = []
        with sweep.ResultStore(folder) as store:
            result = sweep.run_sweep(todo, store, engine,
                                     lambda row: row['error'] and errors.append(row['error']))
        wall = time.perf_counter() - start
        cpu = sum(engine.client.run(time.process_time)[w] - t for w, t in cpu.items())
        assert result.ran == len(todo) and not errors, f'{len(errors)} failed: {errors[:1]}'
        assert len(sweep.read_keys(folder)) == len(todo)
    return start - t0, wall, cpu


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--cases', type=int, default=200)
    parser.add_argument('--distance', type=float, default=60.0, help='run length (m)')
    args = parser.parse_args(argv)
    todo = cases(args.cases, args.distance)
    print(f'bench_sweep {time.strftime("%Y-%m-%d %H:%M:%S")}: {len(todo)} cases of '
          f'{args.distance:g} m, {os.cpu_count()} cores, load average '
          f'{os.getloadavg()[0]:.1f}')
    loop_wall, loop_cpu = plain_loop(todo)
    rates = {'plain loop': len(todo) / loop_wall}
    print(f'  plain loop      {rates["plain loop"]:7.2f} cases/s  ({loop_wall:6.1f} s wall, '
          f'{loop_cpu:6.1f} s CPU)')
    for workers in (1, 2):
        startup, wall, cpu = on_engine(cases(args.cases, args.distance), workers)
        rates[f'{workers} worker'] = len(todo) / wall
        print(f'  {workers} worker(s)     {len(todo) / wall:7.2f} cases/s  ({wall:6.1f} s wall, '
              f'{cpu:6.1f} s CPU of the workers; cluster start {startup:4.1f} s)')
    speedup = rates['2 worker'] / rates['plain loop']
    print(f'  2 workers / plain loop: {speedup:.2f}x (goal {GOAL}x); 2 workers / 1 worker: '
          f'{rates["2 worker"] / rates["1 worker"]:.2f}x; load average now '
          f'{os.getloadavg()[0]:.1f}')
    return 0 if speedup >= GOAL else 1


if __name__ == '__main__':
    sys.exit(main())
