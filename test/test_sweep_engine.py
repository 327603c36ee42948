"""Sweeps on real Dask clusters on loopback: the local default and a `dask scheduler` with
`dask worker` processes give the same rows bit for bit; a worker killed with SIGKILL loses
no case; Ctrl-C and a rerun run only the missing cases; failing cases are stored as failed.

Every process here is started by the test, listens on 127.0.0.1 only and is ended by its pid.
"""
import dataclasses
import json
import os
import signal
import socket
import subprocess
import sys
import time

import pytest

from rail_mem_sim.cases.grids import grid_configs
from rail_mem_sim.study import sweep
from rail_mem_sim.study.engine import SCHEDULER_ENV
from rail_mem_sim.study.runner import run_cases

SWEEP = [sys.executable, '-m', 'rail_mem_sim.cli.study', 'sweep']
# Runs analysed from their start with no sustained-episode window: no ConfigWarning.
QUIET = {'analysis.window_reference': 'start', 'analysis.window_offset': 0.0,
         'analysis.sustained_window': 0.0, 'transition.position': 10.0}
#: Columns that differ from run to run by nature (the wall time of a case).
TIMING = ('wall_time_s',)
#: Cases of the fault tests (1500 m each, see _long_spec): a few seconds of work to interrupt, and
#: a tenth of them (the first progress line) as many as the first wave times alone on two workers.
CASES = 40


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(('127.0.0.1', 0))
        return probe.getsockname()[1]


def _start(*argv: str) -> subprocess.Popen:
    # The scheduler and workers as docs/SWEEPS.md starts them: without the statistical
    # profiler, a worker holding only the task it runs, a tick of 200 ms.
    env = dict(os.environ, DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED='False',
               DASK_DISTRIBUTED__SCHEDULER__WORKER_SATURATION='1.0',
               DASK_DISTRIBUTED__ADMIN__TICK__INTERVAL='200ms')
    return subprocess.Popen([sys.executable, '-m', 'dask', *argv], stdin=subprocess.DEVNULL,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)


def _worker(address: str, *extra: str) -> subprocess.Popen:
    return _start('worker', address, '--nthreads', '1', '--host', '127.0.0.1',
                  '--no-dashboard', *extra)


def _wait_workers(address: str, count: int, timeout: float = 90.0) -> None:
    from distributed import Client
    with Client(address, timeout='30s') as client:
        client.wait_for_workers(count, timeout=timeout)


@pytest.fixture(scope='module')
def cluster():
    """A `dask scheduler` and two `dask worker` processes on loopback, random free port."""
    address = f'tcp://127.0.0.1:{_free_port()}'
    procs = [_start('scheduler', '--host', '127.0.0.1', '--port', address.rsplit(':', 1)[1],
                    '--no-dashboard')]
    try:
        procs += [_worker(address) for _ in range(2)]
        _wait_workers(address, 2)
        yield address
    finally:
        for proc in reversed(procs):
            proc.terminate()
        for proc in procs:
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()


def _spec(tmp_path, axes, mode='grid', **base):
    path = tmp_path / 'sweep.yaml'
    path.write_text(json.dumps({'base': {**QUIET, **base}, 'axes': axes, 'mode': mode}))
    return str(path)


def _rows(folder):
    return [{k: v for k, v in r.items() if k not in TIMING} for r in sweep.read_rows(folder)]


def _sweep(*argv, env=None, timeout=180):
    return subprocess.run([*SWEEP, *argv], capture_output=True, text=True, timeout=timeout,
                          env=env, stdin=subprocess.DEVNULL)


def test_local_and_cluster_give_the_same_rows_and_store_failures(tmp_path, cluster):
    # Eight cases zipped. (Cases that fail in the solver were made with stiffnesses of 1e300,
    # which the schema's physical ranges now refuse: test_a_case_of_another_model_fails.)
    spec = _spec(tmp_path, {
        'transition.stiffness_ratio': [1, 2, 4, 8, 1, 2, 1, 1],
        'irregularity.amplitude': [1e-4, 1e-4, 3e-4, 3e-4, 5e-4, 5e-4, 1e-4, 2e-4],
        'vehicle.primary_stiffness': [1e6] * 6 + [1e9, 1e6],
        'vehicle.secondary_stiffness': [1.2e5] * 7 + [1e9],
    }, mode='zip', **{'solver.distance': 5.0})
    env = {k: v for k, v in os.environ.items() if k != SCHEDULER_ENV}
    local = _sweep(spec, '--out', str(tmp_path / 'local'), '--workers', '2', env=env)
    remote = _sweep(spec, '--out', str(tmp_path / 'remote'), '--scheduler', cluster, env=env)
    assert 'on local cluster, 2 worker(s)' in local.stderr
    assert f'on cluster {cluster}, 2 worker(s)' in remote.stderr
    assert (local.returncode, remote.returncode) == (0, 0), local.stderr + remote.stderr
    a, b = _rows(tmp_path / 'local'), _rows(tmp_path / 'remote')
    assert len(a) == len(b) == 8 and len({r['case_key'] for r in a}) == 8
    assert a == b  # bit for bit: every float column compared exactly
    assert [r['status'] for r in a] == ['ok'] * 8
    assert all(r['daf'] > 1.0 and r['steps'] == 112 for r in a)
    assert a[2]['transition.stiffness_ratio'] == 4.0 and a[2]['irregularity.amplitude'] == 3e-4


def test_a_case_of_another_model_fails_with_its_reason():
    # A worker whose rail_mem_sim differs from the sweep's stores the case as failed, saying so.
    case = sweep.expand(sweep.parse_spec({'base': {**QUIET, 'solver.distance': 5.0},
                                          'axes': {'irregularity.amplitude': [1e-4]}}))[0]
    row = sweep.run_case(dataclasses.replace(case, model_version='0123456789abcdef'))
    assert row['status'] == sweep.FAILED and row['case_key'] == case.key
    assert row['error'] == (f'this worker runs model {sweep.model_version()}, the sweep model '
                            f'0123456789abcdef: install the same rail_mem_sim')
    assert sweep.run_case(case)['status'] == sweep.OK


def test_run_cases_on_the_cluster_is_the_serial_loop(cluster, monkeypatch):
    # table3/table5/sensitivity go through run_cases: on DASK_SCHEDULER_ADDRESS's cluster
    # they give the in-process records, in order.
    _, configs = grid_configs('table5')
    configs = [dict(c, **{'solver.distance': 50.0}) for c in configs[::4]]
    monkeypatch.delenv(SCHEDULER_ENV, raising=False)
    serial = run_cases(configs, 1, 'serial')
    monkeypatch.setenv(SCHEDULER_ENV, cluster)
    remote = run_cases(configs, 1, 'cluster')
    assert [r.summary['daf'] for r in remote] == [r.summary['daf'] for r in serial]
    assert [r.summary['jump_class'] for r in remote] == [r.summary['jump_class'] for r in serial]
    assert [r.config for r in remote] == configs


def _tasks(stderr: str) -> int:
    """The Dask tasks of a sweep, from its last line ("... run in T s (N Dask task(s)) ...")."""
    return int(stderr.split(' Dask task(s))')[0].rsplit('(', 1)[1])


def test_short_cases_run_in_batches_with_the_rows_of_one_case_per_task(tmp_path):
    # 100 cases of a few milliseconds each on one local worker: in batches they take a
    # handful of tasks; with --batch-seconds 0 one task each. The rows are the same.
    spec = _spec(tmp_path, {'irregularity.amplitude': {'start': 0.0, 'stop': 5e-4, 'num': 100}},
                 **{'solver.distance': 5.0})
    env = {k: v for k, v in os.environ.items() if k != SCHEDULER_ENV}
    batched = _sweep(spec, '--out', str(tmp_path / 'batched'), '--workers', '1', env=env)
    single = _sweep(spec, '--out', str(tmp_path / 'single'), '--workers', '1',
                    '--batch-seconds', '0', env=env)
    assert (batched.returncode, single.returncode) == (0, 0), batched.stderr + single.stderr
    assert _tasks(single.stderr) == 100
    assert _tasks(batched.stderr) <= 30, batched.stderr
    a, b = _rows(tmp_path / 'batched'), _rows(tmp_path / 'single')
    assert len(a) == 100 and a == b


def _progress_started(proc: subprocess.Popen) -> list[str]:
    """Read the sweep's stderr until its first progress line (10 % of the cases done)."""
    seen = []
    for line in proc.stderr:
        seen.append(line)
        if line.startswith('sweep ['):
            return seen
    raise AssertionError('the sweep ended before any progress: ' + ''.join(seen))


def _done(line: str) -> int:
    """Cases done, from a progress line ("sweep [###---] ...  K/N done, ..."); 0 otherwise."""
    if not line.startswith('sweep [') or ' done,' not in line:
        return 0
    return int(line.split(' done,')[0].rsplit(' ', 1)[1].split('/')[0])


def _long_spec(tmp_path, cases):
    # long enough cases that a kill or a Ctrl-C lands mid-sweep: at 40 m an idle machine finished
    # in 0.9 s, and at 300 m an idle fresh clone ran 15 cases/s, all 60 in 4 s before the Ctrl-C
    return _spec(tmp_path, {'irregularity.amplitude': {'start': 0.0, 'stop': 5e-4, 'num': cases}},
                 **{'solver.distance': 1500.0})


def test_the_dashboard_holds_the_whole_sweep_while_it_runs(tmp_path):
    # After the first timed wave every batch is on the scheduler: the dashboard's counts
    # (its JSON route, as its progress page reads them) show the sweep, not a window of it.
    import urllib.request
    spec, out = _long_spec(tmp_path, CASES), tmp_path / 'out'
    env = {k: v for k, v in os.environ.items() if k != SCHEDULER_ENV}
    proc = subprocess.Popen([*SWEEP, spec, '--out', str(out), '--workers', '2'], env=env,
                            stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True,
                            stdin=subprocess.DEVNULL)
    try:
        seen = _progress_started(proc)
        while not _done(seen[-1]) >= CASES // 10:   # the timed wave is over by then
            seen.append(proc.stderr.readline())
            assert seen[-1], 'the sweep ended early: ' + ''.join(seen)
        where = next(line for line in seen if 'dashboard http://127.0.0.1:' in line)
        status = where.split('dashboard ')[1].strip()
        assert status.endswith('/status'), where
        with urllib.request.urlopen(status[:-len('status')] + 'json/counts.json',
                                    timeout=10) as reply:
            counts = json.load(reply)
        _, err = proc.communicate(timeout=180)
    finally:
        proc.kill()
    assert proc.returncode == 0, err
    assert counts['workers'] == 2 and counts['processing'] <= 2, counts
    # 10 % of the cases are done: the 4 timed alone are gone, the rest is held.
    assert counts['tasks'] >= 5, counts
    assert _tasks(err) >= counts['tasks']


def test_a_worker_killed_mid_sweep_loses_no_case(tmp_path, cluster):
    from distributed import Client
    doomed = _worker(cluster, '--no-nanny', '--name', 'doomed')
    try:
        _wait_workers(cluster, 3)
        spec, out = _long_spec(tmp_path, CASES), tmp_path / 'out'
        proc = subprocess.Popen([*SWEEP, spec, '--out', str(out), '--scheduler', cluster],
                                stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True,
                                stdin=subprocess.DEVNULL)
        _progress_started(proc)
        with Client(cluster, timeout='30s') as client:
            names = {a: w['name'] for a, w in client.scheduler_info()['workers'].items()}
            busy = client.processing()
        had = [t for a, tasks in busy.items() if names.get(a) == 'doomed' for t in tasks]
        os.kill(doomed.pid, signal.SIGKILL)
        _, err = proc.communicate(timeout=180)
    finally:
        doomed.kill()
        doomed.wait(timeout=20)
    assert had, 'the killed worker held no task: the kill proved nothing'
    assert proc.returncode == 0, err
    rows = sweep.read_rows(out)
    assert len(rows) == CASES and len({r['case_key'] for r in rows}) == CASES
    assert {r['status'] for r in rows} == {'ok'}
    assert sorted(r['case_index'] for r in rows) == list(range(CASES))


def test_ctrl_c_then_rerun_runs_only_the_missing_cases(tmp_path, cluster):
    spec, out = _long_spec(tmp_path, CASES), tmp_path / 'out'
    env = {k: v for k, v in os.environ.items() if k != SCHEDULER_ENV}
    proc = subprocess.Popen([*SWEEP, spec, '--out', str(out), '--workers', '2'], env=env,
                            stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True,
                            stdin=subprocess.DEVNULL)
    _progress_started(proc)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert 'interrupted: rerun the same command to resume' in err
    first = sweep.read_rows(out)
    stored = len(first)
    assert 0 < stored < CASES, err
    # The rerun (here on the other engine: the store does not care which) runs the rest only.
    started = time.perf_counter()
    again = _sweep(spec, '--out', str(out), '--scheduler', cluster, env=env)
    assert again.returncode == 0, again.stderr
    assert f'{stored} stored in {out}, {CASES - stored} to run' in again.stderr
    assert f'sweep: {CASES - stored} case(s) run' in again.stderr
    rows = sweep.read_rows(out)
    assert len(rows) == CASES and len({r['case_key'] for r in rows}) == CASES
    assert {r['case_key'] for r in first} <= {r['case_key'] for r in rows}
    assert time.perf_counter() - started < 120
