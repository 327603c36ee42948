"""rail-mem-replay republishes a bag (with /clock) that a plain rclpy subscriber receives."""
import subprocess
import sys
import time

import pytest

rclpy = pytest.importorskip('rclpy', reason='needs the ROS 2 environment (source env.sh)')

from rosgraph_msgs.msg import Clock  # noqa: E402

from rail_mem_sim import bag as bags  # noqa: E402
from rail_mem_sim_msgs.msg import ContactState  # noqa: E402

from test_bag_io import CS, contact  # noqa: E402


def write_contact_and_clock(path, ticks, period_ns, **qos):
    """A bag of ``ticks`` contact/state messages (first_step 10 * tick) and as many /clock ones
    (sec = tick), ``period_ns`` apart."""
    writer = bags.BagWriter(path)
    writer.add_topic('/contact/state', CS, [bags.make_qos(**qos)])
    writer.add_topic('/clock', 'rosgraph_msgs/msg/Clock', [bags.make_qos(**qos)])
    store = bags.typestore()
    for tick in range(ticks):
        stamp = 10**9 + tick * period_ns
        writer.write('/contact/state', stamp, contact(tick))
        clock = store.types['rosgraph_msgs/msg/Clock'](
            clock=store.types['builtin_interfaces/msg/Time'](sec=tick, nanosec=0))
        writer.write('/clock', stamp, store.serialize_cdr(clock, 'rosgraph_msgs/msg/Clock'))
    writer.close()


def test_replay_keeps_order_timing_and_clock(tmp_path):
    write_contact_and_clock(tmp_path / 'bag', 40, 25_000_000)    # about 1 s of recording
    rclpy.init()
    try:
        node = rclpy.create_node('replay_test_listener')
        got, clocks = [], []
        node.create_subscription(ContactState, '/contact/state',
                                 lambda m: got.append((time.monotonic(), m.first_step)), 100)
        node.create_subscription(Clock, '/clock', lambda m: clocks.append(m.clock.sec), 100)
        replay = subprocess.Popen([sys.executable, '-m', 'rail_mem_sim.nodes.replay_node', str(tmp_path / 'bag'),
                                   '--wait-subscribers', '20', '--delay', '0.3'])
        deadline = time.monotonic() + 20
        while replay.poll() is None and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        for _ in range(10):
            rclpy.spin_once(node, timeout_sec=0.05)
        node.destroy_node()
    finally:
        rclpy.shutdown()
    assert replay.returncode == 0
    assert [s for _, s in got] == [10 * i for i in range(40)]
    assert clocks == list(range(40))
    span = got[-1][0] - got[0][0]
    assert 0.8 < span < 1.5, f'39 intervals of 25 ms replayed in {span:.2f} s'


def test_replay_of_a_missing_bag_is_a_clear_error(tmp_path):
    out = subprocess.run([sys.executable, '-m', 'rail_mem_sim.nodes.replay_node', str(tmp_path / 'nope')],
                         capture_output=True, text=True, timeout=30)
    assert out.returncode == 2 and 'no such bag' in out.stderr
