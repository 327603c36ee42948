"""sim_node's actuator input (issue 30 item 3): vehicle/actuator_commands through real DDS.

One paused sim_node (the sprung mass, one actuator), stepped by simulation_interfaces: a zero
command is bit for bit no command; a command sent while paused acts from the next step and is
saturated at actuator.max_force; wrong lengths and NaN are refused with a warning and change
nothing; a command not renewed decays to zero after actuator.timeout with a warning; the
history published on vehicle/actuator_applied, replayed offline, gives the node's state bit for
bit. Then, playing, a flood of bad commands: one warning line per period, the real-time factor
held, the node running.
"""
from __future__ import annotations

import math
import os
import subprocess
import sys
import time

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy', reason='needs the ROS 2 environment (source env.sh)')

from ros_harness import start_logged, stop  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from std_msgs.msg import Float64MultiArray  # noqa: E402
from std_srvs.srv import SetBool  # noqa: E402
from stepping_client import SteppingClient  # noqa: E402

from rail_mem_sim.model.params import defaults  # noqa: E402
from rail_mem_sim.model.solver import TrackVehicleModel  # noqa: E402
from rail_mem_sim.nodes.actuation import replay  # noqa: E402
from rail_mem_sim_msgs.msg import SimStatus, VehicleState  # noqa: E402

DT, TIMEOUT, DECAY = 0.0005, 0.05, 0.01
CONFIG = {**defaults(), 'solver.distance': 0.0}
FLOOD = """
import sys, time, rclpy
from std_msgs.msg import Float64MultiArray
rclpy.init()
node = rclpy.create_node('flooder')
pub = node.create_publisher(Float64MultiArray, 'vehicle/actuator_commands', 10)
msg = Float64MultiArray(data=[1.0, 2.0, 3.0])
time.sleep(1.0)
end, sent = time.monotonic() + float(sys.argv[1]), 0
while time.monotonic() < end:
    pub.publish(msg)
    sent += 1
print(sent / float(sys.argv[1]))
"""


@pytest.fixture(scope='module')
def sim(tmp_path_factory):
    log = tmp_path_factory.mktemp('act') / 'sim.log'
    process = start_logged('sim_node', log, params={
        'start_paused': 'true', 'actuator.timeout': TIMEOUT, 'actuator.decay_time': DECAY})
    rclpy.init()
    client = SteppingClient({'vehicle/state': VehicleState, 'vehicle/actuator_applied': Float64MultiArray,
                             'sim/status': SimStatus, '/diagnostics': DiagnosticArray})
    client.pause_client = client.create_client(SetBool, 'sim/pause')
    try:
        client.subs = client.subs[:1] + client.subs[2:]     # applied appears with the first command
        client.wait_ready(process)
        yield client, process, log
    finally:
        client.destroy_node()
        rclpy.shutdown()
        assert stop(process) == 0, log.read_text()


def state(client) -> np.ndarray:
    return np.asarray(client.messages['vehicle/state'][-1].dof_displacement)


def send(client, forces) -> None:
    client.command(forces)
    client.spin_for(0.3)            # delivered before the next step is asked for


def applied(client) -> list[tuple[int, np.ndarray]]:
    return [(int(m.data[0]), np.asarray(m.data[1:])) for m in client.messages['vehicle/actuator_applied']]


def test_commands_act_from_the_next_step_and_replay_offline_bit_for_bit(sim):
    client, process, log = sim
    # a zero command is no command, bit for bit
    send(client, [0.0])
    client.step(200)
    client.wait_for(lambda: client.messages['vehicle/state'], 5.0, 'vehicle/state')
    model = TrackVehicleModel(CONFIG)
    model.advance(200)
    np.testing.assert_array_equal(state(client), model.vehicle_state()['displacement'])
    # a command sent while paused acts from the next step; saturated at actuator.max_force
    send(client, [2.0e3])
    client.step(40)
    send(client, [5.0e5])
    client.step(40)
    history = applied(client)
    limit = CONFIG['actuator.max_force']
    assert [(at, list(f)) for at, f in history] == [(0, [0.0]), (200, [2.0e3]), (240, [limit])]
    # refused: the wrong length, NaN; the forces before them go on
    send(client, [1.0, 2.0])
    client.step(10)
    send(client, [math.nan])
    client.step(10)
    text = log.read_text()
    assert '2 entries' in text and 'not finite' in text, text
    assert len(applied(client)) == 3
    # not renewed: after actuator.timeout the forces decay to zero, with a warning
    client.step(400)
    client.wait_for(lambda: applied(client)[-1][1][0] == 0.0, 5.0, 'the decay to zero')
    history = applied(client)
    lapse = 240 + round(TIMEOUT / DT)
    decayed = [(at, f[0]) for at, f in history[3:]]
    block = round(DECAY / (10 * DT))          # the decay's steps held at one value
    assert decayed[0] == (lapse + block, pytest.approx(limit * math.exp(-block * DT / DECAY), rel=1e-12))
    assert decayed[-1][1] == 0.0
    assert all(b < a for (_, a), (_, b) in zip(decayed, decayed[1:]))
    assert decayed[-1][0] - lapse <= 10 * DECAY / DT + 2
    assert 'decay to zero' in log.read_text()
    # the recorded history replayed offline: the node's state bit for bit
    client.spin_for(0.3)
    offline = TrackVehicleModel(CONFIG)
    replay(offline, history, 200 + 40 + 40 + 20 + 400)
    np.testing.assert_array_equal(state(client), offline.vehicle_state()['displacement'])
    assert process.poll() is None


def cpu_seconds(pid: int, thread: int | None = None) -> float:
    """User + system CPU time so far (s), from /proc: of the whole process, or of one thread."""
    path = f'/proc/{pid}/stat' if thread is None else f'/proc/{pid}/task/{thread}/stat'
    fields = open(path).read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def counts(message: DiagnosticArray) -> dict[str, int]:
    """The actuator commands' counts of one /diagnostics message."""
    return {kv.key.rpartition('.')[2]: int(kv.value) for kv in message.status[0].values
            if kv.key.startswith('actuator_commands.')}


def test_a_flood_of_bad_commands_costs_sim_node_nothing(sim):
    """A controller flooding the topic (as fast as rclpy publishes here) with wrong-length commands:
    sim_node's loop takes at most two commands and decodes at most one before each model call
    (its counts on /diagnostics), keeps its real-time factor, says one warning line per 5 s and
    runs on. The middleware drops what the queue of one does not keep.

    Its main thread's CPU per simulated second is printed, not bounded: on this VM it is not a
    measure of the loop's work to within 25 %. Nine consecutive 4 s windows of one sim_node
    beside two CPU hogs gave 0.136 to 0.214 s per simulated s without a flood, and 0.165 and
    0.167 in two windows of a 48 and 59 kHz flood among them; a bound of 1.15x on one pair of
    windows failed two fresh-clone CI runs (0.175 -> 0.219, 0.214 -> 0.247). The middleware's
    receive threads in the process do work per message that no node can refuse (the whole
    process's CPU is printed too)."""
    client, process, log = sim
    future = client.pause_client.call_async(SetBool.Request(data=False))
    client.wait_for(future.done, 10.0, 'sim/pause false')

    def cost(seconds: float) -> tuple[float, float, float, dict[str, int]]:
        """CPU seconds per simulated second over ``seconds`` of sim_node's own (main) thread and of
        the whole process, the real-time factor, and the actuator counts' increments between the
        first and the last /diagnostics message of the window."""
        client.spin_for(0.2)
        main0, cpu0 = cpu_seconds(process.pid, process.pid), cpu_seconds(process.pid)
        sim0, wall0 = client.messages['sim/status'][-1].sim_time, time.monotonic()
        seen = len(client.messages['/diagnostics'])
        client.spin_for(seconds)
        main1, cpu1 = cpu_seconds(process.pid, process.pid), cpu_seconds(process.pid)
        sim1, wall1 = client.messages['sim/status'][-1].sim_time, time.monotonic()
        window = client.messages['/diagnostics'][seen:]
        assert len(window) >= 2, len(window)
        first, last = counts(window[0]), counts(window[-1])
        return ((main1 - main0) / (sim1 - sim0), (cpu1 - cpu0) / (sim1 - sim0), (sim1 - sim0) / (wall1 - wall0),
                {k: last[k] - first[k] for k in last})
    client.spin_for(2.0)
    before, total_before, rtf_before, _ = cost(4.0)
    lines_before = log.read_text().count('entries')
    flooder = subprocess.Popen([sys.executable, '-c', FLOOD, '7'], stdout=subprocess.PIPE, text=True)
    client.spin_for(2.0)
    during, total_during, rtf_during, took = cost(4.0)
    out, _ = flooder.communicate(timeout=30)
    rate = float(out.strip().splitlines()[-1])
    time.sleep(0.5)
    warnings = log.read_text().count('entries') - lines_before
    print(f'flood {rate:.0f} commands/s: sim_node main thread CPU {before:.3f} s per simulated s before, '
          f'{during:.3f} during (whole process {total_before:.3f}, {total_during:.3f}); real-time factor '
          f'{rtf_before:.3f} before, {rtf_during:.3f} during; {warnings} warning lines; in the window {took}')
    assert process.poll() is None
    assert took['looks'] > 0 and took['decoded'] > 0, took
    assert took['received'] <= 2 * took['looks'], took        # the queue keeps one
    assert took['refused'] == took['decoded'] <= took['looks'], took
    assert rtf_during >= 0.95 * min(rtf_before, 1.0), (rtf_before, rtf_during)
    assert 1 <= warnings <= 3, warnings
