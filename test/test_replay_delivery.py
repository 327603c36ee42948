"""rail-mem-replay delivers every message to a subscriber that runs before it starts, at its
default options and any rate, and says so by its exit code when delivery cannot be confirmed.

The bag is written with BagWriter (test_bag_replay's helper); the subscribers are real rclpy nodes over
DDS (one in this process, one in its own process that is frozen mid-replay).
"""
import re
import select
import signal
import subprocess
import sys
import time

import pytest

rclpy = pytest.importorskip('rclpy', reason='needs the ROS 2 environment (source env.sh)')

from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402

from rail_mem_sim_msgs.msg import ContactState  # noqa: E402

from test_bag_replay import write_contact_and_clock  # noqa: E402

TICKS = 1200          # per topic, 2 ms apart: 2.4 s of recording
REPLAY = [sys.executable, '-m', 'rail_mem_sim.nodes.replay_node']
# The subscriber keeps the whole bag: at rate 100 the replay outpaces this Python callback, and
# what a subscriber drops from its own queue is acknowledged, so no publisher could see it.
LISTENER_QOS = QoSProfile(depth=2 * TICKS, reliability=ReliabilityPolicy.RELIABLE)


@pytest.fixture(scope='module')
def bag_path(tmp_path_factory):
    path = tmp_path_factory.mktemp('replay') / 'bag'
    write_contact_and_clock(path, TICKS, 2_000_000, depth=200)
    return path


@pytest.mark.parametrize('rate', [1, 10, 100])
def test_a_running_subscriber_receives_every_message_at_default_options(bag_path, rate, capsys):
    rclpy.init()
    try:
        node = rclpy.create_node('replay_delivery_listener')
        steps, clocks = [], []
        node.create_subscription(ContactState, '/contact/state',
                                 lambda m: steps.append(m.first_step), LISTENER_QOS)
        node.create_subscription(Clock, '/clock', lambda m: clocks.append(m.clock.sec), LISTENER_QOS)
        replay = subprocess.Popen(REPLAY + [str(bag_path), '--rate', str(rate)],
                                  stderr=subprocess.PIPE, text=True)
        deadline = time.monotonic() + 25
        while replay.poll() is None and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.01)
        # What was acknowledged is in this node's queue: take it all.
        while (len(steps) < TICKS or len(clocks) < TICKS) and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.01)
        node.destroy_node()
    finally:
        rclpy.shutdown()
        if replay.poll() is None:
            replay.kill()
    err = replay.communicate()[1]
    with capsys.disabled():
        print(f'\nrate {rate}: lost {TICKS - len(steps)} contact/state, {TICKS - len(clocks)} '
              f'/clock of {TICKS} each; exit {replay.returncode}')
    assert replay.returncode == 0, err
    assert steps == [10 * i for i in range(TICKS)]
    assert clocks == list(range(TICKS))


FROZEN_LISTENER = """
import sys, rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rail_mem_sim_msgs.msg import ContactState
rclpy.init()
node = rclpy.create_node('replay_frozen_listener')
def first(msg):
    print('first', flush=True)
node.create_subscription(ContactState, '/contact/state', first,
                         QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
rclpy.spin(node)
"""


def test_unacknowledged_messages_are_reported_with_exit_code_1(bag_path):
    listener = subprocess.Popen([sys.executable, '-c', FROZEN_LISTENER], stdout=subprocess.PIPE,
                                text=True)
    try:
        replay = subprocess.Popen(REPLAY + [str(bag_path), '--topics', '/contact/state',
                                            '--ack-timeout', '0.5'],
                                  stderr=subprocess.PIPE, text=True)
        ready, _, _ = select.select([listener.stdout], [], [], 20)
        assert ready and listener.stdout.readline() == 'first\n', 'the listener got nothing'
        listener.send_signal(signal.SIGSTOP)    # alive in the graph, but no more acknowledgements
        err = replay.communicate(timeout=30)[1]
    finally:
        listener.kill()
        listener.wait()
    assert replay.returncode == 1, err
    lost = re.findall(r'^rail-mem-replay: /contact/state: up to (\d+) of (\d+) messages may '
                      r'not have arrived', err, re.MULTILINE)
    assert len(lost) == 1, err
    assert 0 < int(lost[0][0]) <= int(lost[0][1]) == TICKS, err
