"""param_node against a real sim_node process: a whole schedule, a refused value, no simulator."""
from __future__ import annotations

import subprocess
import threading

import pytest

rclpy = pytest.importorskip('rclpy', reason='needs the ROS 2 environment (source env.sh)')

from ros_harness import Probe, executable, ros_session, start_node, stop  # noqa: E402

from rail_mem_sim.cases.schedules import Schedule, load_schedule  # noqa: E402
from rail_mem_sim.nodes.param_node import ParamNode  # noqa: E402


@pytest.fixture
def probe():
    yield from ros_session(lambda: Probe('param_test_probe', topics=('sim/status',)))


def _param_node(*args: str, timeout: float) -> subprocess.CompletedProcess:
    return subprocess.run(executable('param_node') + list(args), capture_output=True, text=True,
                          timeout=timeout, stdin=subprocess.DEVNULL)


def _schedule_against_sim(probe, schedule: str, sim_params: dict, timeout: float,
                          matched: tuple[str, ...] = ()) -> tuple[int, str]:
    """Run param_node on ``schedule`` against a paused sim_node; its exit code and stderr."""
    sim = start_node('sim_node', params={'start_paused': True, **sim_params})
    try:
        probe.wait_ready()
        if matched:
            probe.wait_matched(matched)
        scheduler = subprocess.Popen(executable('param_node') + ['--schedule', schedule],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                     stdin=subprocess.DEVNULL)
        # Spin while it works, so that the probe sees every run's messages as they happen.
        probe.wait_for(lambda: scheduler.poll() is not None, timeout, 'param_node to finish')
        stderr = scheduler.stderr.read()
        probe.spin_for(0.3)
    finally:
        assert stop(sim) == 0
    return scheduler.returncode, stderr


def test_table5_schedule_runs_to_the_end(probe):
    code, stderr = _schedule_against_sim(probe, 'table5', {'real_time_factor': 0.0}, 240.0)
    assert code == 0, stderr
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


def test_a_step_beyond_the_end_of_the_run_is_reported_not_applied(probe, tmp_path):
    # sim_node's run is 30 m long; the schedule cannot know it, so only the run can tell.
    schedule = tmp_path / 'beyond.yaml'
    schedule.write_text('steps:\n  - at_distance: 10.0\n    set: {vehicle.speed: 70}\n'
                        '  - at_distance: 50.0\n    set: {transition.stiffness_ratio: 4.0}\n')
    code, stderr = _schedule_against_sim(probe, str(schedule), {'solver.distance': 30.0}, 30.0)
    assert code == 5, stderr
    assert 'step 1/2 at s=10 m applied' in stderr     # 70 from YAML sent as 70.0
    assert 'step 2/2 at s=50 m not applied: run 1 finished at s=30.0 m' in stderr, stderr
    assert 'step 2/2 at s=50 m applied' not in stderr
    assert '1 of 2 steps not applied' in stderr


def test_waiting_for_the_end_of_an_endless_run_is_refused_at_once(probe, tmp_path):
    # sim_node runs an endless track by default: a schedule that waits for the end would hang.
    schedule = tmp_path / 'endless.yaml'
    schedule.write_text('steps:\n  - at_distance: 1.0\n    set: {vehicle.speed: 80.0}\n')
    code, stderr = _schedule_against_sim(probe, str(schedule), {}, 30.0)
    assert code == 2, stderr
    assert 'endless (solver.distance = 0) and never finishes' in stderr, stderr


def test_schedule_values_are_sent_with_the_schema_type():
    # A plain node with a statically typed double, as rclpy declares it: 70 must arrive as 70.0.
    rclpy.init()
    target = rclpy.node.Node('float_target')
    target.declare_parameter('vehicle.speed', 90.0)
    executor = rclpy.executors.SingleThreadedExecutor()
    executor.add_node(target)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    sender = ParamNode(Schedule('types'), 'float_target', wait_s=10.0, run_timeout_s=10.0)
    try:
        sender._spin_until(sender.params.services_are_ready, 10.0, 'float_target', 3)
        sender.set_parameters({'vehicle.speed': 70})
        assert target.get_parameter('vehicle.speed').value == 70.0
    finally:
        sender.destroy_node()
        executor.shutdown()
        target.destroy_node()
        rclpy.shutdown()
        spinner.join(timeout=5.0)


def test_missing_simulator_is_reported():
    done = _param_node('--schedule', 'table5', '--wait', '2', timeout=60)
    assert done.returncode == 3
    assert 'never appeared' in done.stderr


def test_unknown_schedule_names_the_known_ones():
    done = _param_node('--schedule', 'no_such_schedule', timeout=60)
    assert done.returncode != 0 and 'table5' in done.stderr and 'Traceback' not in done.stderr


def test_timed_steps_change_a_running_simulation(tmp_path):
    # config/schedules/speed_and_stiffness_steps.yaml at real time: each change must land within
    # two ticks (param_node sees the status of one tick and the change applies at the next):
    # 2 x 10 ms at 90 m/s is 1.8 m of travel.
    rclpy.init()
    probe = Probe('steps_probe', topics=('sim/status', 'vehicle/state'))
    try:
        code, stderr = _schedule_against_sim(probe, 'speed_and_stiffness_steps', {}, 60.0,
                                             matched=('vehicle/state',))
    finally:
        probe.destroy_node()
        rclpy.shutdown()
    assert code == 0, stderr
    assert 'step 3/3' in stderr and 'schedule speed_and_stiffness_steps done' in stderr
    run = max(s.run_id for s in probe.messages['sim/status'])
    states = [v for v in probe.messages['vehicle/state'] if v.run_id == run]
    first_new = next(v for v in states if v.target_speed == 70.0)
    assert 10.0 <= first_new.contact_position <= 10.0 + 1.8
    assert states[-1].speed < 90.0    # ramping down at vehicle.max_acceleration
    changes = [i for i in probe.messages['sim/run_info'] if i.run_id == run and i.reason == 'parameter change']
    assert [(i.speed, i.stiffness_ratio, i.irregularity_amplitude) for i in changes] == [
        (70.0, 1.0, 5e-4), (70.0, 4.0, 5e-4), (70.0, 4.0, 1e-3)]
    assert any(s.finished for s in probe.messages['sim/status'] if s.run_id == run)
