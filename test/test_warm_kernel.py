"""scripts/warm_kernel.py and the compile that scripts/setup_env.sh starts in the background.

A warm-up must neither compile a group a second time while the background holds it nor wait for
ever on a background compile that the machine's other work starves (it runs at nice 19). Both
through real processes and real ``flock`` locks on the cache folder of today's sources; the group
is then loaded from the cache the test command warmed.
"""
from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

from rail_mem_sim.model.numerics._jit import CACHE_DIR

ROOT = Path(__file__).resolve().parent.parent
WARM = ROOT / 'scripts' / 'warm_kernel.py'

#: A stand-in for a background worker holding the continuous group: it takes the lock, writes its
#: pid as the worker does, then burns CPU (argv[1] seconds, "a compile") or sleeps ("starved").
HOLDER = """
import fcntl, sys, time
handle = open(sys.argv[2], "a+")
fcntl.flock(handle, fcntl.LOCK_EX)
handle.truncate(0); handle.write("%d\\n" % __import__("os").getpid()); handle.flush()
print("held", flush=True)
end = time.monotonic() + float(sys.argv[1])
while time.monotonic() < end:
    if sys.argv[3] == "sleep":
        time.sleep(0.05)
handle.truncate(0)
"""


def _hold(seconds: float, mode: str) -> subprocess.Popen:
    lock = Path(CACHE_DIR) / 'warm-continuous.lock'
    lock.parent.mkdir(parents=True, exist_ok=True)
    # 'warm_kernel' in its command line, as the real worker's: only such a pid is ever signalled.
    holder = subprocess.Popen([sys.executable, '-c', HOLDER, str(seconds), str(lock), mode,
                               'warm_kernel-stand-in'], stdout=subprocess.PIPE, text=True)
    assert holder.stdout.readline().strip() == 'held'
    return holder


def _warm_up() -> tuple[subprocess.CompletedProcess, float]:
    started = time.monotonic()
    done = subprocess.run([sys.executable, str(WARM), '--kernels', 'continuous'], capture_output=True,
                          text=True, timeout=240, env=os.environ.copy(), stdin=subprocess.DEVNULL)
    return done, time.monotonic() - started


def test_a_warm_up_waits_for_the_background_compile_holding_its_group():
    holder = _hold(3.0, 'burn')
    try:
        done, _ = _warm_up()
        # The warm-up took the lock only after the holder let it go: the holder had ended.
        assert holder.poll() == 0, 'the warm-up signalled a background compile that was running'
    finally:
        holder.kill()
        holder.wait()
    assert done.returncode == 0, done.stderr
    assert 'waiting for the continuous kernels' in done.stderr, done.stderr
    assert 'stopping it' not in done.stderr, done.stderr


def test_a_starved_background_compile_is_stopped_and_the_group_compiled_here():
    holder = _hold(120.0, 'sleep')
    try:
        done, elapsed = _warm_up()
        code = holder.wait(timeout=10)
    finally:
        holder.kill()
        holder.wait()
    assert done.returncode == 0, done.stderr
    assert 'got 0% of a core: stopping it' in done.stderr, done.stderr
    assert code == -15, f'the starved holder ended with {code}, not by SIGTERM'
    # One share window (5 s) and the group loaded from the cache: far less than the holder's 120 s.
    assert elapsed < 60.0, f'the warm-up took {elapsed:.1f} s'
