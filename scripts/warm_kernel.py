"""Compile the model's numba kernels into the cache (NUMBA_CACHE_DIR) ahead of their first use,
so that the nodes and tests started next load them in about a second instead of each compiling
them. numba keys its cache by the source file, so a new checkout compiles once; a warm cache
returns at once.

``--kernels`` chooses which: the main job runs the continuous track only and warms just that;
the test command warms all, the continuous and the sleeper track's in two processes at once (two
cores here: 2 x 1 for the four kernels is faster than one process compiling them in turn). A
kernel not warmed compiles on first use, with a one-line notice (``numerics/_jit.notice_compile``).

``--background`` is what ``scripts/setup_env.sh`` starts as soon as numba is installed: all the
kernels, compiled at the lowest CPU priority while pip and colcon, which leave about half of the
two cores idle, finish the set-up. Each group is compiled under an exclusive lock (``fcntl.flock``
on a file beside the cache, released by the kernel at the process's end whatever the end); a
later warm-up waits for the groups it needs instead of compiling them a second time, and then
loads them from the cache. A group done is marked there, so a background start on a warm cache
exits at once.

Usage: ``python scripts/warm_kernel.py [--kernels continuous|all] [--serial] [--background]``.
"""
from __future__ import annotations

import argparse
import fcntl
import os
import subprocess
import sys
import time
from pathlib import Path

#: Kernel groups, each warmed by one small run: its name, and the runs (overrides) that compile it.
FLAT = ['wheel.flat_length=0.05', 'wheel.flat_position=0.5', 'solver.distance=1.2']
GROUPS = {
    'continuous': [['transition.position=20', 'solver.distance=25']],   # the ramp: below
    'sleepers': [['track.support=sleepers', 'solver.distance=1.2'],
                 ['track.support=sleepers', *FLAT]],
    'refined': [['track.support=continuous', *FLAT]],
}
#: What each choice warms, as the parts of its processes: the refined stepping of the
#: continuous track starts on the plain continuous kernel, so the two share a process.
CHOICES = {'continuous': [['continuous']], 'all': [['continuous', 'refined'], ['sleepers']]}


def warm(group: str) -> None:
    """Run the small runs of ``group`` in this process."""
    from rail_mem_sim.model.params import load_config
    from rail_mem_sim.model.solver import TrackVehicleModel
    for overrides in GROUPS[group]:
        model = TrackVehicleModel(load_config(overrides=overrides))
        if group == 'continuous':
            model.advance(20)
            model.set_target_speed(80.0)      # a ramp: the kinematics path of the step
            model.advance(5)
        else:
            model.advance(10**4)


def _cache_dir() -> Path:
    """The numba cache folder of this checkout's sources (created)."""
    from rail_mem_sim.model.numerics._jit import CACHE_DIR
    path = Path(CACHE_DIR)
    path.mkdir(parents=True, exist_ok=True)
    return path


def _lock(group: str, wait: bool):
    """The open lock file of ``group``, held exclusively; None when ``wait`` is false and
    another process holds it."""
    handle = open(_cache_dir() / f'warm-{group}.lock', 'a+')
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
    except BlockingIOError:
        handle.close()
        return None
    return handle


def _done_mark(group: str) -> Path:
    return _cache_dir() / f'warm-{group}.done'


#: A background compile getting less of a core than this is starved (by the machine's other
#: work, against its nice value 19); over ``SHARE_WINDOW`` seconds.
STARVED_SHARE = 0.2
SHARE_WINDOW = 5.0


def _holder(group: str) -> int | None:
    """The pid the background worker holding ``group``'s lock wrote into it."""
    try:
        pid = int((_cache_dir() / f'warm-{group}.lock').read_text().split()[0])
        alive = b'warm_kernel' in Path(f'/proc/{pid}/cmdline').read_bytes()
    except (OSError, ValueError, IndexError):
        return None
    return pid if alive else None      # the pid may be left from a worker killed, and reused


def _cpu_seconds(pid: int) -> float | None:
    """User plus system CPU time of ``pid`` (Linux /proc), None where it cannot be read."""
    try:
        fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')
    except (OSError, ValueError, IndexError):
        return None


def _wait_for(group: str):
    """Take ``group``'s lock from the background compile that holds it. First the background
    worker is given this process's priority (allowed to root, or where RLIMIT_NICE says so);
    while it still gets less than STARVED_SHARE of a core it is stopped and the group is compiled
    here at this priority, reusing every function it has cached already."""
    print(f'[setup] waiting for the {group} kernels, compiling in the background since set-up',
          file=sys.stderr, flush=True)
    pid = _holder(group)
    if pid is not None:
        try:
            os.setpriority(os.PRIO_PROCESS, pid, os.getpriority(os.PRIO_PROCESS, 0))
        except OSError:
            pass            # not permitted: the share below decides
    while True:
        used = _cpu_seconds(pid) if pid is not None else None
        deadline = time.monotonic() + SHARE_WINDOW
        while time.monotonic() < deadline:
            handle = _lock(group, wait=False)
            if handle is not None:
                return handle
            time.sleep(0.1)
        now = _cpu_seconds(pid) if pid is not None else None
        if used is not None and now is not None and now - used < STARVED_SHARE * SHARE_WINDOW:
            print(f'[setup] the background compile (pid {pid}) got {(now - used) / SHARE_WINDOW:.0%} '
                  f'of a core: stopping it and compiling the {group} kernels here',
                  file=sys.stderr, flush=True)
            try:
                os.kill(pid, 15)
            except OSError:
                pass
            return _lock(group, wait=True)


def warm_part(groups: list[str], background: bool) -> None:
    """Warm ``groups`` in turn in this process. In the background every lock is taken first,
    with this worker's pid written into it (a foreground warm-up started meanwhile waits for the
    group instead of compiling it too); in the foreground each lock is taken when its group's
    turn comes, waiting (:func:`_wait_for`) while the background holds it."""
    if background:
        os.nice(19)
        locks = {group: _lock(group, wait=True) for group in groups}
        for handle in locks.values():
            handle.truncate(0)
            handle.write(f'{os.getpid()}\n')
            handle.flush()
    for group in groups:
        handle = locks[group] if background else _lock(group, wait=False) or _wait_for(group)
        try:
            if not (background and _done_mark(group).exists()):
                warm(group)
                _done_mark(group).touch()
        finally:
            if background:
                handle.truncate(0)
            handle.close()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--kernels', choices=sorted(CHOICES), default='all',
                        help="continuous: the main job's kernel only; all: every kernel (default)")
    parser.add_argument('--serial', action='store_true', help='one process, the kernels in turn')
    parser.add_argument('--background', action='store_true',
                        help='compile every kernel not yet cached at the lowest priority, under '
                             'locks a later warm-up waits on (what setup_env.sh starts)')
    parser.add_argument('--groups', help=argparse.SUPPRESS)   # one worker process's part
    args = parser.parse_args(argv)
    if args.groups:
        warm_part(args.groups.split(','), args.background)
        return 0
    start = time.perf_counter()
    parts = CHOICES['all' if args.background else args.kernels]
    if args.serial:
        parts = [[group for part in parts for group in part]]
    if args.background and all(_done_mark(group).exists() for part in parts for group in part):
        return 0
    extra = ['--background'] if args.background else []
    workers = [subprocess.Popen([sys.executable, __file__, '--groups', ','.join(part), *extra])
               for part in parts]
    codes = [w.wait() for w in workers]
    if any(codes):
        print(f'[setup] compiling the step kernels failed (exit codes {codes})', file=sys.stderr)
        return 1
    names = ', '.join(group for part in parts for group in part)
    print(f'[setup] step kernels ({names}) compiled or loaded from the numba cache in '
          f'{time.perf_counter() - start:.1f} s', file=sys.stderr, flush=True)
    return 0

if __name__ == '__main__':
    sys.exit(main())
