"""The engine that runs many cases: Dask distributed, on this machine or on a cluster.

With no scheduler address, :class:`Engine` starts a ``LocalCluster`` of one single-threaded
worker process per core, every address on 127.0.0.1 (the dashboard too, on a free port);
with one (``tcp://HOST:PORT``, or :data:`SCHEDULER_ENV`) it joins that cluster and runs the
very same tasks there. A task is a module-level function and its arguments, so any worker
that imports ``rail_mem_sim`` can run it; a worker that dies has its tasks run again elsewhere
by the scheduler.
"""
from __future__ import annotations

import importlib.util
import logging
import os
import uuid
from typing import Any, Callable, Iterable, Iterator

#: Environment variable naming the scheduler to join (Dask's own name for it).
SCHEDULER_ENV = 'DASK_SCHEDULER_ADDRESS'
#: Every address of a local cluster: nothing listens beyond this machine.
LOOPBACK = '127.0.0.1'
#: Dask settings of the workers this engine starts. The statistical profiler samples every
#: worker thread each 10 ms: around the compiled step it took the GIL so often that a case
#: ran 1.4x the CPU time and up to 2.4x the wall time of a plain loop on a loaded machine.
WORKER_CONFIG = {'distributed.worker.profile.enabled': False,
                 'distributed.admin.system-monitor.gil.enabled': False}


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

    Use as a context manager: the local cluster stops on exit, a joined cluster keeps running.
    """

    def __init__(self, scheduler: str | None = None, workers: int | None = None) -> None:
        import dask
        from distributed import Client, LocalCluster  # the engine's weight only when it runs
        self.address = scheduler_address(scheduler)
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
                     names: Iterable[str] | None = None) -> Iterator[tuple[int, Any]]:
        """Run ``task(item)`` for every item; yield ``(index, future)`` as each one finishes.

        ``future.result()`` is the task's return value, or raises its exception (a task
        whose workers died too often raises ``KilledWorker``). ``names`` label the tasks on
        the dashboard (unique per engine; default: a random one per item). Closing the
        generator early cancels the tasks not yet finished.
        """
        from distributed import as_completed
        items = list(items)
        names = list(names) if names is not None else [uuid.uuid4().hex for _ in items]
        label = getattr(task, '__name__', None) or getattr(getattr(task, 'func', None),
                                                           '__name__', 'task')
        futures = self.client.map(task, items, key=[f'{label}-{n}' for n in names], pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for future in as_completed(futures):
                yield index[future.key], future
        finally:
            self.client.cancel([f for f in futures if not f.done()])
