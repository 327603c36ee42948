"""sim_node says what goes wrong around it: falling behind, a second /clock, a namesake node.

Real sim_node processes, watched over DDS by a plain-rclpy probe and through their logs.
"""
from __future__ import annotations

import os
import re

import pytest

rclpy = pytest.importorskip('rclpy', reason='needs the ROS 2 environment (source env.sh)')

from ros_harness import Probe, start_logged, stop, wait_for_log  # noqa: E402

# Never finishes within a test, even as fast as this machine can step (about 20 000 steps/s).
ENDLESS = {'solver.distance': 1.0e6}
READY = 'MEM model ready'
# Discovery on loopback plus one look at the graph (every second) and a margin for a busy machine.
GRAPH_NOTICE_S = 5.0


def _stop_all(processes) -> list[int]:
    """Stop every process (not only up to the first failure); their exit codes."""
    return [stop(process) for process in processes]


@pytest.fixture
def probe():
    rclpy.init()
    node = Probe('diagnostics_probe', topics=('sim/status', '/clock'))
    yield node
    node.destroy_node()
    rclpy.shutdown()


def test_unreachable_real_time_factor_is_reported_and_so_is_the_recovery(probe, tmp_path):
    log = tmp_path / 'sim.log'
    sim = start_logged('sim_node', log, params={**ENDLESS, 'real_time_factor': 1000.0})
    try:
        probe.wait_ready()
        probe.wait_for(lambda: probe.latest('sim/status').behind, 5.0, 'sim/status behind')
        status = probe.latest('sim/status')
        assert status.requested_real_time_factor == 1000.0 and status.real_time_factor < 900.0
        text = wait_for_log(log, 'falling behind', 2.0)
        achieved = float(re.search(r'real-time factor (\S+) achieved, 1000 requested', text).group(1))
        assert achieved < 900.0
        print(f'behind: achieved {achieved:g} (status {status.real_time_factor:.3g}) of 1000 requested')
        # A reachable factor again: one line says so and the flag clears within the 1 s window.
        assert probe.set_remote(real_time_factor=1.0)[0].successful
        probe.wait_for(lambda: not probe.latest('sim/status').behind, 3.0, 'behind to clear')
        wait_for_log(log, 'keeping up again', 2.0)
    finally:
        assert stop(sim) == 0
    assert log.read_text().count('falling behind') == 1, 'the warning is rate-limited to one'


def test_real_time_is_kept_without_a_warning(probe, tmp_path):
    # On a machine busier than its cores, sim_node really falls behind now and then (ticks held
    # off for more than the 5 ticks of backlog it keeps), and saying so is right.
    load, cores = os.getloadavg()[0], os.cpu_count() or 1
    if load > cores:
        pytest.skip(f'needs an idle machine: load {load:.1f} on {cores} cores')
    log = tmp_path / 'sim.log'
    sim = start_logged('sim_node', log, params=ENDLESS)
    try:
        probe.wait_ready()
        probe.spin_for(3.0)     # three windows of the pace check
        statuses = probe.messages['sim/status']
        assert not any(s.behind for s in statuses)
        assert statuses[-1].real_time_factor == pytest.approx(1.0, rel=0.10)
    finally:
        assert stop(sim) == 0
    assert 'falling behind' not in log.read_text()


def test_a_second_clock_publisher_is_named_in_a_warning(tmp_path):
    logs = {ns: tmp_path / f'{ns}.log' for ns in ('a', 'b')}
    sims = {ns: start_logged('sim_node', log, '--ros-args', '-r', f'__ns:=/{ns}', params=ENDLESS)
            for ns, log in logs.items()}
    try:
        for log in logs.values():
            wait_for_log(log, READY, 20.0)
        text = wait_for_log(logs['a'], 'another node publishes /clock', GRAPH_NOTICE_S)
        assert '/b/sim_node' in text and 'publish_clock:=false' in text
    finally:
        assert _stop_all(sims.values()) == [0, 0]


def test_publish_clock_false_leaves_clock_to_the_other(probe, tmp_path):
    logs = {ns: tmp_path / f'{ns}.log' for ns in ('a', 'b')}
    first = start_logged('sim_node', logs['a'], '--ros-args', '-r', '__ns:=/a', params=ENDLESS)
    second = start_logged('sim_node', logs['b'], '--ros-args', '-r', '__ns:=/b',
                          params={**ENDLESS, 'publish_clock': False})
    try:
        for log in logs.values():
            wait_for_log(log, READY, 20.0)
        probe.wait_for(lambda: probe.messages['/clock'], GRAPH_NOTICE_S, '/clock from /a/sim_node')
        probe.spin_for(GRAPH_NOTICE_S)     # time enough for either node to notice the other
        publishers = [f'{i.node_namespace}/{i.node_name}' for i in probe.get_publishers_info_by_topic('/clock')]
        assert publishers == ['/a/sim_node']
    finally:
        assert _stop_all((first, second)) == [0, 0]
    assert not any('another node publishes /clock' in log.read_text() for log in logs.values())


def test_a_namesake_node_is_reported_with_the_fix(tmp_path):
    logs = [tmp_path / 'one.log', tmp_path / 'two.log']
    sims = [start_logged('sim_node', log, params=ENDLESS) for log in logs]
    try:
        for log in logs:
            wait_for_log(log, READY, 20.0)
        for log in logs:
            text = wait_for_log(log, 'DUPLICATE NODE NAME', GRAPH_NOTICE_S)
            assert '1 other node(s) named /sim_node' in text
            assert '-r __node:=NAME' in text and '-r __ns:=/NAME' in text
    finally:
        assert _stop_all(sims) == [0, 0]
