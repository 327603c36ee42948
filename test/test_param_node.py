"""param_node against a real sim_node process: a whole schedule, a refused value, no simulator."""
from __future__ import annotations

import subprocess
import threading

import pytest
from rcl_interfaces.srv import SetParametersAtomically

rclpy = pytest.importorskip('rclpy', reason='needs the ROS 2 environment (source env.sh)')

from ros_harness import Probe, executable, ros_session, stamp_seconds, start_node, stop  # noqa: E402

from rail_mem_sim.cases.schedules import Schedule, load_schedule  # noqa: E402
from rail_mem_sim.nodes.sim_parameters import TIMED_CHANGE_SERVICE  # noqa: E402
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


def _file_against_sim(probe, tmp_path, text: str, sim_params: dict) -> tuple[int, str]:
    """:func:`_schedule_against_sim` on a schedule file of ``text`` (30 s at most)."""
    schedule = tmp_path / 'schedule.yaml'
    schedule.write_text(text)
    return _schedule_against_sim(probe, str(schedule), sim_params, 30.0)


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
    code, stderr = _file_against_sim(probe, tmp_path, 'steps:\n  - at_distance: 10.0\n    set: {vehicle.speed: 70}\n'
                                     '  - at_distance: 50.0\n    set: {transition.stiffness_ratio: 4.0}\n',
                                     {'solver.distance': 30.0})
    assert code == 5, stderr
    assert 'step 1/2 at s=10 m applied' in stderr     # 70 from YAML sent as 70.0
    assert 'step 2/2 at s=50 m not applied: run 1 finished at s=30.0 m' in stderr, stderr
    assert 'step 2/2 at s=50 m applied' not in stderr
    assert '1 of 2 steps not applied' in stderr


def test_a_refused_step_ends_the_schedule_before_the_run_moves(probe, tmp_path):
    # sim_node checks a step when it is handed over, before the run is resumed.
    code, stderr = _file_against_sim(probe, tmp_path,
                                     'steps:\n  - at_distance: 5.0\n    set: {irregularity.amplitude: 0.001}\n'
                                     '  - at_distance: 10.0\n    set: {vehicle.speed: 600.0}\n',
                                     {'solver.distance': 30.0})
    assert code == 2, stderr
    assert "refused {'vehicle.speed': 600.0}" in stderr and 'critical speed' in stderr, stderr
    assert probe.latest('sim/status').distance == 0.0, 'the run must not have moved'


def test_the_steps_of_a_stopped_param_node_are_dropped(probe, tmp_path):
    # A schedule stops with its scheduler: sim_node forgets the steps held for it once no client
    # of the service is left (two checks 1 s apart), so the probe asks only before and after.
    schedule = tmp_path / 'far.yaml'
    schedule.write_text('until_finished: false\nsteps:\n  - at_time: 1000.0\n    set: {vehicle.speed: 80.0}\n')
    sim = start_node('sim_node', params={'start_paused': True})
    def held() -> str:
        client = probe.create_client(SetParametersAtomically, TIMED_CHANGE_SERVICE)
        try:
            probe.wait_for(client.service_is_ready, 20.0, TIMED_CHANGE_SERVICE)
            future = client.call_async(SetParametersAtomically.Request())
            probe.wait_for(future.done, 10.0, TIMED_CHANGE_SERVICE)
            return future.result().result.reason
        finally:
            probe.destroy_client(client)
    try:
        probe.wait_ready()
        scheduler = subprocess.Popen(executable('param_node') + ['--schedule', str(schedule)],
                                     stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL)
        probe.wait_for(lambda: held() == '1 held', 30.0,
                       'the step to be handed over')
        assert stop(scheduler) == 130
        probe.spin_for(4.0)
        assert held() == '0 held'
        assert probe.get_remote('vehicle.speed') == 90.0
    finally:
        assert stop(sim) == 0


def test_waiting_for_the_end_of_an_endless_run_is_refused_at_once(probe, tmp_path):
    # sim_node runs an endless track by default: a schedule that waits for the end would hang.
    code, stderr = _file_against_sim(probe, tmp_path,
                                     'steps:\n  - at_distance: 1.0\n    set: {vehicle.speed: 80.0}\n', {})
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
    # config/schedules/speed_and_stiffness_steps.yaml at real time. Each change must land within
    # two ticks (2 x 10 ms at 90 m/s is 1.8 m of travel) whatever the load: sim_node holds the
    # steps, applies each at the first solver step at or after its distance or time, and
    # publishes the state there.
    rclpy.init()
    probe = Probe('steps_probe', topics=('sim/status', 'vehicle/state', 'contact/state'))
    try:
        code, stderr = _schedule_against_sim(probe, 'speed_and_stiffness_steps', {}, 60.0,
                                             matched=('vehicle/state', 'contact/state'))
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
    infos = [i for i in probe.messages['sim/run_info'] if i.run_id == run]
    changes = [i for i in infos if i.reason == 'parameter change']
    assert [(i.speed, i.stiffness_ratio, i.irregularity_amplitude) for i in changes] == [
        (70.0, 1.0, 5e-4), (70.0, 4.0, 5e-4), (70.0, 4.0, 1e-3)]
    assert any(s.finished for s in probe.messages['sim/status'] if s.run_id == run)
    # Each change took effect at the first step at or after its trigger: its stamp (the run's
    # clock since its reset) is that step's time.
    start = stamp_seconds(next(i for i in infos if i.reason == 'reset').header.stamp)
    steps = [(t, s) for c in probe.messages['contact/state'] if c.run_id == run
             for t, s in zip(c.time, c.position)]
    assert len({t for t, _ in steps}) == len(steps) and steps[0][0] <= 0.01, 'every step of the run, once'
    first_at = [next(t for t, s in steps if s >= 10.0), next(t for t, s in steps if s >= 30.0),
                next(t for t, s in steps if t >= 0.8 - 1e-9)]
    applied_at = [stamp_seconds(i.header.stamp) - start for i in changes]
    assert applied_at == pytest.approx(first_at, abs=1e-8)    # stamps are whole ns
