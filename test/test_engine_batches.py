"""The engine's batches: short items share a Dask task, sized from the time of the first ones;
an item that raises or kills its worker takes no other item with it.

The planner is checked as plain logic; the engine on a real LocalCluster on loopback, with
items that sleep for a known time.
"""
import gc
import os
import signal
import sys
import time

import dask
import distributed  # noqa: F401  (its defaults in dask.config before the fixture sets one)
import pytest

from rail_mem_sim.progress import take_interrupts
from rail_mem_sim.study.engine import TAIL_BATCHES, BatchPlan, Engine


def _sizes(plan: BatchPlan, workers: int = 1) -> list[int]:
    sizes = []
    while plan.pending:
        sizes.append(len(plan.take(workers)))
    return sizes


def test_before_any_timing_every_batch_is_one_item():
    assert _sizes(BatchPlan([1.0] * 5, 0.5)) == [1] * 5


def test_batches_aim_at_the_seconds_from_the_measured_rate():
    plan = BatchPlan([1.0] * 1000, seconds=0.5)
    plan.timed(plan.take(), 0.01)            # 10 ms per unit of weight
    first = plan.take(workers=2)
    assert len(first) == 50                  # 50 x 10 ms = the 0.5 s aimed at
    assert first == list(range(1, 51))       # in order, none skipped


def test_batches_shrink_at_the_end_so_that_no_worker_waits_long():
    plan = BatchPlan([1.0] * 1000, seconds=0.5)
    plan.timed(plan.take(), 0.01)
    sizes = _sizes(plan, workers=2)
    assert sum(sizes) == 999 and sizes[:5] == [50] * 5
    assert sizes[-1] == 1                     # the last ones alone
    # Each batch is at most what remains before it over TAIL_BATCHES batches per worker
    # (one item at least).
    left = 999
    for size in sizes:
        assert size <= max(1, left / (TAIL_BATCHES * 2))
        left -= size


def test_weights_size_the_batches_and_a_heavy_item_goes_alone():
    weights = [1.0, 1.0, 100.0, 1.0, 1.0, 1.0]
    plan = BatchPlan(weights, seconds=0.05)
    plan.timed(plan.take(), 0.01)            # 10 ms per unit: the heavy item 1 s
    got = [plan.take() for _ in range(3)]
    assert got[0] == [1]                      # 1 + 100 units would exceed 50 ms
    assert got[1] == [2]
    assert plan.per_weight() == pytest.approx(0.01)


def test_a_slow_first_item_does_not_stop_the_batches():
    # A worker's first item loads the compiled kernel (a second, or twenty with a cold
    # cache): the next timed batches set the rate, not that one.
    plan = BatchPlan([1.0] * 1000, seconds=0.5)
    plan.timed(plan.take(), 20.0)
    assert len(plan.take()) == 1             # only that slow one measured so far
    plan.timed([1], 0.01)
    assert plan.per_weight() == pytest.approx(0.01)
    assert len(plan.take(workers=2)) == 50


def test_zero_seconds_runs_every_item_alone():
    plan = BatchPlan([1.0] * 4, seconds=0.0)
    plan.timed(plan.take(), 0.01)
    assert _sizes(plan, workers=2) == [1, 1, 1]


def _nap(item):
    """Sleep item['s'] seconds; raise or kill the worker process where the item says so."""
    if item.get('kill'):
        os._exit(3)
    if item.get('raise'):
        raise ValueError(f'item {item["n"]} refuses')
    time.sleep(item['s'])
    return item['n'], os.getpid()


@pytest.fixture(scope='module')
def engine():
    # A lost task fails at once (no retries): the test then sees the batch split at once.
    with dask.config.set({'distributed.scheduler.allowed-failures': 0}):
        with Engine(workers=2, batch_seconds=0.2) as eng:
            yield eng


def test_short_items_share_tasks_and_every_result_comes_back(engine):
    items = [{'n': n, 's': 0.005} for n in range(200)]
    before = engine.tasks
    got = dict(engine.as_completed(_nap, items))
    values = {i: o.result() for i, o in got.items()}
    assert sorted(values) == list(range(200))
    assert all(values[i][0] == i for i in values)
    assert len({pid for _, pid in values.values()}) == 2   # both workers took a share
    tasks = engine.tasks - before
    # 200 x 5 ms = 1 s of work in batches of up to 0.2 s: a few dozen tasks, not 200.
    assert tasks <= 60, tasks


def test_an_item_that_raises_fails_alone_in_its_batch(engine):
    items = [{'n': n, 's': 0.002, 'raise': n == 57} for n in range(120)]
    got = dict(engine.as_completed(_nap, items))
    assert len(got) == 120
    with pytest.raises(ValueError, match='item 57 refuses'):
        got[57].result()
    assert all(got[i].result()[0] == i for i in got if i != 57)


def test_an_item_that_kills_its_worker_takes_no_other_item_with_it(engine):
    from distributed import KilledWorker
    items = [{'n': n, 's': 0.002, 'kill': n == 80} for n in range(120)]
    got = dict(engine.as_completed(_nap, items))
    assert len(got) == 120
    with pytest.raises(KilledWorker):
        got[80].result()
    assert all(got[i].result()[0] == i for i in got if i != 80)
    engine.client.wait_for_workers(2, timeout=60)   # the nanny brought the worker back


@pytest.fixture
def interrupts(monkeypatch):
    """The long commands' SIGINT handler (take_interrupts), the previous one back afterwards;
    the exceptions Python drops (printed as "Exception ignored in ...") in a list."""
    before = signal.getsignal(signal.SIGINT)   # an in-process main() of a test before may have set it
    signal.signal(signal.SIGINT, signal.default_int_handler)
    dropped = []
    monkeypatch.setattr(sys, 'unraisablehook', dropped.append)
    take_interrupts()
    assert signal.getsignal(signal.SIGINT) is not signal.default_int_handler
    yield dropped
    signal.signal(signal.SIGINT, before)


def _ctrl_c_in_a_gc_callback() -> None:
    """A Ctrl-C that arrives while the collector runs a callback, as Dask's client has one
    (distributed's GCDiagnosis): its KeyboardInterrupt is raised there, and dropped."""
    def bite(phase, info):
        if phase == 'start':
            gc.callbacks.remove(bite)
            signal.raise_signal(signal.SIGINT)
    gc.callbacks.append(bite)
    gc.collect()


def test_a_ctrl_c_that_a_gc_callback_dropped_still_stops_the_loop(engine, interrupts):
    # Seen in a CI run: a sweep's SIGINT landed in Dask's gc callback and the sweep ran all
    # its cases and exited 0 instead of 130 ("interrupted: rerun the same command to resume").
    items = [{'n': n, 's': 0.05} for n in range(40)]
    results = engine.as_completed(_nap, items)
    taken = [next(results)]
    _ctrl_c_in_a_gc_callback()
    assert [d.exc_type for d in interrupts] == [KeyboardInterrupt]   # Python dropped it
    with pytest.raises(KeyboardInterrupt):
        taken.extend(results)
    assert len(taken) < len(items)
    results.close()


def test_each_command_starts_with_no_ctrl_c_pending(engine, interrupts):
    # A Ctrl-C that propagated stays remembered until the next take_interrupts: a command run
    # again in the same process (main() in a test, a resumed study) starts clean.
    with pytest.raises(KeyboardInterrupt):
        signal.raise_signal(signal.SIGINT)
    items = [{'n': n, 's': 0.001} for n in range(5)]
    with pytest.raises(KeyboardInterrupt):
        dict(engine.as_completed(_nap, items))
    take_interrupts()
    got = dict(engine.as_completed(_nap, items))
    assert sorted(got) == list(range(5)) and not interrupts
