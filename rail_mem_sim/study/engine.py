"""The engine that runs many cases: Dask distributed, on this machine or on a cluster.

With no scheduler address, :class:`Engine` starts a ``LocalCluster`` of one single-threaded
worker process per core, every address on 127.0.0.1 (the dashboard too, on a free port);
with one (``tcp://HOST:PORT``, or :data:`SCHEDULER_ENV`) it joins that cluster and runs the
very same tasks there. A task is a module-level function and its arguments, so any worker
that imports ``rail_mem_sim`` can run it; a worker that dies has its tasks run again elsewhere
by the scheduler.

Small items run in batches: one Dask task runs several items one after the other, sized from
the measured time of the first ones so that a task lasts about :data:`BATCH_SECONDS`. A task
costs the scheduler, the client and the worker a few milliseconds of their own (messages,
pickling, bookkeeping), which on two cores came to a third of a 30 ms case; in batches it is
spread over the batch. Results still arrive item by item, and a batch whose worker died is run
again item by item, so an item that kills its worker takes no other item down with it.
"""
from __future__ import annotations

import collections
import importlib.util
import logging
import os
import time
import uuid
from typing import Any, Callable, Iterable, Iterator, Sequence

from rail_mem_sim.progress import raise_if_interrupted

#: Environment variable naming the scheduler to join (Dask's own name for it).
SCHEDULER_ENV = 'DASK_SCHEDULER_ADDRESS'
#: Every address of a local cluster: nothing listens beyond this machine.
LOOPBACK = '127.0.0.1'
#: Dask settings of the workers this engine starts. The statistical profiler samples every
#: worker thread each 10 ms: around the compiled step it took the GIL so often that a case
#: ran 1.4x the CPU time and up to 2.4x the wall time of a plain loop on a loaded machine.
#: With a worker saturation of 1 a worker holds only the task it runs, so a worker that dies
#: takes only the task that killed it down, not a queued neighbour too. The next task then
#: waits on the scheduler: with two busy workers on two cores that left the workers idle
#: 2.5-4.4 % of the time in batches, against 1.7-2.1 % holding one task more.
#: Every scheduler, nanny, worker and client wakes each tick (20 ms by Dask's default) to
#: see whether its event loop is blocked, and samples the system every 0.5 s and a worker's
#: memory every 0.1 s: an idle local cluster of 2 workers took 0.78 s of CPU per 10 s that
#: way, and 0.20 s with the intervals below, CPU that the workers' cases get instead.
WORKER_CONFIG = {'distributed.worker.profile.enabled': False,
                 'distributed.admin.system-monitor.gil.enabled': False,
                 'distributed.scheduler.worker-saturation': 1.0,
                 'distributed.admin.tick.interval': '200ms',
                 'distributed.admin.system-monitor.interval': '2s',
                 'distributed.worker.memory.monitor-interval': '500ms'}
#: Seconds of work a batch aims at: long against a task's own cost (milliseconds), short
#: enough that a Ctrl-C or a lost worker costs little and the progress moves smoothly.
BATCH_SECONDS = 0.5
#: Single items per worker that run first, to be timed.
FIRST_WAVE = 2
#: Near the end a batch is at most what remains shared among this many batches per worker.
TAIL_BATCHES = 4
#: Timed batches the seconds per unit of weight are taken from (their least).
RECENT_BATCHES = 5


def scheduler_address(address: str | None = None) -> str | None:
    """The scheduler to join: ``address``, else :data:`SCHEDULER_ENV`, else None (local)."""
    return address or os.environ.get(SCHEDULER_ENV) or None


class Engine:
    """A Dask client on a local cluster it owns, or on an existing scheduler.

    Parameters
    ----------
    scheduler
        ``tcp://HOST:PORT`` of a running ``dask scheduler``; None: :data:`SCHEDULER_ENV`, or
        else a ``LocalCluster`` of ``workers`` processes.
    workers
        Worker processes of the local cluster (default: one per core); ignored on a cluster.
    batch_seconds
        Seconds of work one task aims at (:class:`BatchPlan`); 0 runs every item as a task
        of its own.

    Use as a context manager: the local cluster stops on exit, a joined cluster keeps running.
    """

    def __init__(self, scheduler: str | None = None, workers: int | None = None,
                 batch_seconds: float = BATCH_SECONDS) -> None:
        import dask
        from distributed import Client, LocalCluster  # the engine's weight only when it runs
        self.address = scheduler_address(scheduler)
        self.batch_seconds = batch_seconds
        #: Dask tasks this engine has submitted (a batch is one task, a rerun another).
        self.tasks = 0
        self.cluster = None
        if self.address is None:
            dask.config.set(WORKER_CONFIG)  # kept: a nanny restarts a dead worker with it
            with_bokeh = importlib.util.find_spec('bokeh') is not None
            self.cluster = LocalCluster(
                n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                host=LOOPBACK, scheduler_port=0, silence_logs=logging.ERROR,
                dashboard_address=f'{LOOPBACK}:0' if with_bokeh else None,
                worker_dashboard_address=None)
            self.client = Client(self.cluster)
        else:
            self.client = Client(self.address, timeout='30s')

    def __enter__(self) -> 'Engine':
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def close(self) -> None:
        """Let go of the cluster; stop it when this engine started it."""
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()

    @property
    def dashboard_link(self) -> str | None:
        """The Dask dashboard's address, or None when none is served."""
        try:
            return self.client.dashboard_link
        except (KeyError, AttributeError):
            return None

    @property
    def workers(self) -> int:
        """Workers connected now."""
        return len(self.client.scheduler_info().get('workers', {}))

    def where(self) -> str:
        """One line for the console: the cluster, its workers and its dashboard."""
        kind = 'local cluster' if self.cluster is not None else f'cluster {self.address}'
        link = self.dashboard_link
        return f'{kind}, {self.workers} worker(s)' + (f', dashboard {link}' if link else '')

    def as_completed(self, task: Callable[..., Any], items: Iterable[Any],
                     names: Iterable[str] | None = None,
                     weights: Iterable[float] | None = None) -> Iterator[tuple[int, 'Outcome']]:
        """Run ``task(item)`` for every item; yield ``(index, outcome)`` as each one finishes.

        ``outcome.result()`` is the task's return value, or raises its exception (an item
        whose workers died too often raises ``KilledWorker``). Items run in batches of about
        ``batch_seconds`` (see the module docstring); ``weights`` are their relative costs
        (default: all alike), from which a batch is sized once the first items have been
        timed. ``names`` label the tasks on the dashboard (unique per engine; default: a
        random one per item). Closing the generator early cancels the tasks not yet finished.
        """
        from distributed import as_completed
        items = list(items)
        names = list(names) if names is not None else [uuid.uuid4().hex for _ in items]
        label = getattr(task, '__name__', None) or getattr(getattr(task, 'func', None),
                                                           '__name__', 'task')
        plan = BatchPlan(weights if weights is not None else [1.0] * len(items),
                         self.batch_seconds)
        running = as_completed()
        batches: dict[str, tuple[Any, list[int]]] = {}

        def submit(indices: list[int]) -> None:
            key = f'{label}-{names[indices[0]]}'
            if len(indices) > 1:
                key += f'-{len(indices)}'
            future = self.client.submit(run_batch, task, [items[i] for i in indices],
                                        key=key, pure=False)
            batches[future.key] = (future, indices)
            running.add(future)
            self.tasks += 1

        workers = max(self.workers, 1)
        timed = 0

        def submit_rest() -> None:
            while plan.pending:
                submit(plan.take(workers))

        try:
            # A first wave of single items, two per worker, times the items; once more
            # have been timed than there are workers, one worker at least has timed its
            # second (the first also loads the kernel), and the rest go to the scheduler at
            # once, in batches: the dashboard then shows the whole sweep's tasks.
            for _ in range(min(FIRST_WAVE * workers, len(plan.pending))):
                submit(plan.take(workers))
            for future in running:
                raise_if_interrupted()   # a Ctrl-C whose KeyboardInterrupt Dask's gc hook ate
                _, indices = batches.pop(future.key)
                try:
                    seconds, outcomes = future.result()
                except Exception as exc:  # the batch was lost (KilledWorker, say)
                    if len(indices) > 1:  # again one by one: only the item at fault fails
                        for i in indices:
                            submit([i])
                        continue
                    outcomes = [(False, exc)]
                else:
                    plan.timed(indices, seconds)
                    timed += 1
                for i, (ok, value) in zip(indices, outcomes):
                    yield i, Outcome(value) if ok else Outcome(error=value)
                raise_if_interrupted()   # before waiting on the next batch
                if plan.pending and (timed > workers or not batches):
                    submit_rest()
        finally:
            self.client.cancel([f for f, _ in batches.values() if not f.done()])


class Outcome:
    """What one item of :meth:`Engine.as_completed` gave: a value or an exception."""

    __slots__ = ('value', 'error')

    def __init__(self, value: Any = None, error: BaseException | None = None) -> None:
        self.value, self.error = value, error

    def result(self) -> Any:
        """The item's return value; raises its exception instead when it raised."""
        if self.error is not None:
            raise self.error
        return self.value


def run_batch(task: Callable[[Any], Any], items: Sequence[Any]
              ) -> tuple[float, list[tuple[bool, Any]]]:
    """The Dask task of a batch: ``task`` on every item in turn, in a worker.

    Returns the seconds the batch took and, per item, ``(True, value)`` or ``(False,
    exception)``: an item that raises does not stop the others.
    """
    start = time.perf_counter()
    outcomes: list[tuple[bool, Any]] = []
    for item in items:
        try:
            outcomes.append((True, task(item)))
        except Exception as exc:  # the item's result, given back to the client
            outcomes.append((False, exc))
    return time.perf_counter() - start, outcomes


class BatchPlan:
    """Which items go together into the next batch, in their order.

    Until a batch has been timed every batch is one item. After that a batch takes items
    until their estimated seconds (weight times the measured seconds per unit of weight)
    reach ``seconds``, or what remains shared among :data:`TAIL_BATCHES` batches per worker,
    whichever is less: near the end the batches shrink, so that no worker waits long for the
    last one of another.
    """

    def __init__(self, weights: Iterable[float], seconds: float = BATCH_SECONDS) -> None:
        self.weights = [max(float(w), 0.0) for w in weights]
        self.seconds = seconds
        self.pending: collections.deque[int] = collections.deque(range(len(self.weights)))
        self._left = sum(self.weights)
        self._rates: collections.deque[float] = collections.deque(maxlen=RECENT_BATCHES)

    def per_weight(self) -> float | None:
        """Seconds per unit of weight: the least of the last :data:`RECENT_BATCHES` timed
        batches (a worker's first item also loads the compiled kernel, a second or, with a
        cold cache, twenty: that time is not the items'). None before any timed batch."""
        return min(self._rates) if self._rates else None

    def take(self, workers: int = 1) -> list[int]:
        """The next batch (at least one item); call only while :attr:`pending`."""
        rate = self.per_weight()
        batch = [self.pending.popleft()]
        if rate is not None and self.seconds > 0:
            aim = min(self.seconds, rate * self._left / (TAIL_BATCHES * workers))
            aim *= 1 + 1e-9                                   # 50 x 0.01 s makes 0.5 s
            cost = rate * self.weights[batch[0]]
            while self.pending and cost + rate * self.weights[self.pending[0]] <= aim:
                cost += rate * self.weights[self.pending[0]]
                batch.append(self.pending.popleft())
        self._left -= sum(self.weights[i] for i in batch)
        return batch

    def timed(self, batch: Sequence[int], seconds: float) -> None:
        """A batch of these items took ``seconds``."""
        weight = sum(self.weights[i] for i in batch)
        if weight > 0.0:
            self._rates.append(seconds / weight)
