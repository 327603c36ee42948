"""param_node against a real sim_node process: a whole schedule, a refused value, no simulator."""
from __future__ import annotations

import subprocess

import pytest

rclpy = pytest.importorskip('rclpy', reason='needs the ROS 2 environment (source env.sh)')

from ros_harness import Probe, executable, start_node, stop  # noqa: E402

from rail_mem_sim.schedules import load_schedule  # noqa: E402


@pytest.fixture
def probe():
    rclpy.init()
    node = Probe('param_test_probe', topics=('sim/status',))
    yield node
    node.destroy_node()
    rclpy.shutdown()


def _param_node(*args: str, timeout: float) -> subprocess.CompletedProcess:
    return subprocess.run(executable('param_node') + list(args), capture_output=True, text=True,
                          timeout=timeout, stdin=subprocess.DEVNULL)


def test_table5_schedule_runs_to_the_end(probe):
    sim = start_node('sim_node', params={'real_time_factor': 0.0, 'start_paused': True})
    try:
        probe.wait_ready()
        scheduler = subprocess.Popen(executable('param_node') + ['--schedule', 'table5'],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                     stdin=subprocess.DEVNULL)
        # Spin while it works, so that the probe sees every run's status as it happens.
        probe.wait_for(lambda: scheduler.poll() is not None, 240.0, 'param_node to finish')
        stderr = scheduler.stderr.read()
        probe.spin_for(0.3)
    finally:
        assert stop(sim) == 0
    assert scheduler.returncode == 0, stderr
    cases = load_schedule('table5').cases
    assert f'case {len(cases)}/{len(cases)} done' in stderr
    finished = {s.run_id for s in probe.messages['sim/status'] if s.finished}
    assert finished >= set(range(1, len(cases) + 1))


def test_refused_value_ends_the_schedule_with_the_reason(probe, tmp_path):
    schedule = tmp_path / 'bad.yaml'
    schedule.write_text('cases:\n  - set: {vehicle.speed: 600.0}\n')
    sim = start_node('sim_node', params={'start_paused': True})
    try:
        probe.wait_ready()
        done = _param_node('--schedule', str(schedule), timeout=60)
        probe.spin_for(0.3)
        assert probe.latest('sim/status').run_id == 0, 'a refused case must not start a run'
    finally:
        assert stop(sim) == 0
    assert done.returncode == 2
    assert 'vehicle.speed' in done.stderr and 'critical speed' in done.stderr


def test_missing_simulator_is_reported():
    done = _param_node('--schedule', 'table5', '--wait', '2', timeout=60)
    assert done.returncode == 3
    assert 'never appeared' in done.stderr


def test_unknown_schedule_names_the_known_ones():
    done = _param_node('--schedule', 'no_such_schedule', timeout=60)
    assert done.returncode != 0 and 'table5' in done.stderr and 'Traceback' not in done.stderr
