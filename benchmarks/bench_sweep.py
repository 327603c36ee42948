"""Benchmark of the sweep engine: a 200-case sweep, cases per second on a local Dask cluster of
1 and of 2 workers, beside a plain loop over the same cases in this process, in the same run.

Cases: Hertz contact, 600 elements, dt = 0.5 ms, 90 m/s, the Table 5 transition layout run to
``--distance`` m, stiffness ratio 1, 2, 4, 8 crossed with 50 irregularity amplitudes 0 ... 0.5
mm (``--cases`` other than 200 keeps four ratios). The plain loop calls the sweep's task
function (``study.sweep.run_case``) one case after the other; a sweep runs the same cases on
the engine into a fresh Parquet store, as ``rail-mem-study sweep`` does, in batches (the
engine's default) and, as before batches, one task per case.

Two more lines say what the machine itself allows. "2 plain processes" runs the plain loop in
two processes at once, half the cases each, with no Dask and no store: the most two workers
could reach here. "core check" times a compiled loop that keeps one value in a register in one
process and in two at once: near 2x when the two cores are two cores for such work; the
sweep's work, which leans on caches and the interpreter, may share more than that.

Every process loads the compiled kernel before the clock starts (one short case each); a
cluster's start-up is timed apart. The measurements run in ``--rounds`` rounds, each of every
kind, with the plain loop at its start and again at its end (their mean is the round's plain
loop), and the ratios are taken within a round: the speed of this shared machine drifts by
tens of percent from one minute to the next. The summary gives their median and range. The
load average is printed: on a shared machine the speed-up is what the other jobs leave.

Usage: ``python3 benchmarks/bench_sweep.py [--cases 200] [--distance 60] [--rounds 5]``.
Exit code 0 when the median of 2 workers (batches) reaches :data:`GOAL` times the plain loop.
"""
from __future__ import annotations

import argparse
import multiprocessing
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from rail_mem_sim.study import sweep  # noqa: E402
from rail_mem_sim.study.engine import BATCH_SECONDS, Engine  # noqa: E402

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


def _half(todo: list[sweep.Case], ready, go, out) -> None:
    warm_up()
    ready.put(True)
    go.wait()
    out.put(plain_loop(todo))


def plain_processes(todo: list[sweep.Case], count: int = 2) -> float:
    """Wall seconds of ``count`` fresh processes running ``todo`` in parts, all at once."""
    ctx = multiprocessing.get_context('spawn')   # no fork of a process that ran Dask threads
    ready, out, go = ctx.Queue(), ctx.Queue(), ctx.Event()
    procs = [ctx.Process(target=_half, args=(todo[k::count], ready, go, out))
             for k in range(count)]
    for proc in procs:
        proc.start()
    for _ in procs:
        ready.get(timeout=300)
    go.set()
    walls = [out.get(timeout=3600)[0] for _ in procs]
    for proc in procs:
        proc.join()
    return max(walls)


def on_engine(todo: list[sweep.Case], workers: int,
              batch_seconds: float = BATCH_SECONDS) -> tuple[float, float, float]:
    """Start-up and sweep seconds on a local cluster of ``workers`` processes, and the CPU
    seconds its workers spent."""
    t0 = time.perf_counter()
    with Engine(workers=workers, batch_seconds=batch_seconds) as engine, \
            tempfile.TemporaryDirectory() as folder:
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


def _register_loop(n: int) -> float:
    from numba import njit

    @njit(cache=False)
    def spin(count):
        x = 1.0
        for _ in range(count):
            x = x * 1.0000001 + 1e-9
        return x

    spin(10)
    start = time.perf_counter()
    spin(n)
    return time.perf_counter() - start


def _spin_in(n: int, out) -> None:
    out.put(_register_loop(n))


def core_check(n: int = 400_000_000) -> float:
    """Two processes' rate over one process's on a register-bound compiled loop."""
    ctx = multiprocessing.get_context('spawn')
    one = _register_loop(n)
    out = ctx.Queue()
    procs = [ctx.Process(target=_spin_in, args=(n, out)) for _ in range(2)]
    for proc in procs:
        proc.start()
    two = max(out.get(timeout=600) for _ in procs)
    for proc in procs:
        proc.join()
    return 2 * one / two


def one_round(todo: list[sweep.Case], number: int) -> dict[str, float]:
    """Cases per second of every kind, printed as measured."""
    n = len(todo)
    rates: dict[str, float] = {}
    print(f' round {number} (load average {os.getloadavg()[0]:.1f})')
    wall, cpu = plain_loop(todo)
    first = n / wall
    print(f'  plain loop             {first:7.2f} cases/s  ({wall:6.1f} s wall, '
          f'{cpu:6.1f} s CPU)')
    wall = plain_processes(todo)
    rates['processes'] = n / wall
    print(f'  2 plain processes      {rates["processes"]:7.2f} cases/s  ({wall:6.1f} s wall)')
    for label, workers, seconds in (('1 worker', 1, BATCH_SECONDS), ('2 workers', 2, BATCH_SECONDS),
                                    ('2 workers, 1 per task', 2, 0.0)):
        startup, wall, cpu = on_engine(todo, workers, seconds)
        rates[label] = n / wall
        print(f'  {label:22} {n / wall:7.2f} cases/s  ({wall:6.1f} s wall, {cpu:6.1f} s CPU of '
              f'the workers; cluster start {startup:4.1f} s)')
    wall, cpu = plain_loop(todo)
    rates['loop'] = (first + n / wall) / 2
    print(f'  plain loop again       {n / wall:7.2f} cases/s  ({wall:6.1f} s wall, '
          f'{cpu:6.1f} s CPU); the plain loop of the round: their mean, {rates["loop"]:.2f}')
    return rates


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--cases', type=int, default=200)
    parser.add_argument('--distance', type=float, default=60.0, help='run length (m)')
    parser.add_argument('--rounds', type=int, default=5)
    args = parser.parse_args(argv)
    todo = cases(args.cases, args.distance)
    print(f'bench_sweep {time.strftime("%Y-%m-%d %H:%M:%S")}: {len(todo)} cases of '
          f'{args.distance:g} m, {os.cpu_count()} cores, batches of about {BATCH_SECONDS:g} s, '
          f'{args.rounds} round(s)')
    print(f' core check: 2 processes / 1 on a register-bound loop: {core_check():.2f}x')
    rounds = [one_round(todo, k + 1) for k in range(args.rounds)]

    def median(top: str, bottom: str) -> float:
        return statistics.median(r[top] / r[bottom] for r in rounds)

    def spread(top: str, bottom: str) -> str:
        ratios = [r[top] / r[bottom] for r in rounds]
        return f'{statistics.median(ratios):.2f}x (rounds {min(ratios):.2f} to {max(ratios):.2f})'

    speedup = median('2 workers', 'loop')
    print(f' median over {len(rounds)} round(s) of the ratios within a round:')
    print(f'  2 workers / plain loop:         {spread("2 workers", "loop")}, goal {GOAL}x')
    print(f'  2 workers / 1 worker:           {spread("2 workers", "1 worker")}')
    print(f'  1 worker / plain loop:          {spread("1 worker", "loop")}')
    print(f'  2 plain processes / plain loop: {spread("processes", "loop")}: what two '
          f'processes reach here with no engine at all')
    print(f'  2 workers / 2 plain processes:  {spread("2 workers", "processes")}')
    print(f'  batches / 1 case per task:      {spread("2 workers", "2 workers, 1 per task")}'
          f', 2 workers each')
    print(f' load average now {os.getloadavg()[0]:.1f}')
    return 0 if speedup >= GOAL else 1


if __name__ == '__main__':
    sys.exit(main())
