"""The generated interface package: importable classes and a lossless trip over real DDS.

One process (a subprocess started here) publishes a rail_mem_sim_msgs/ContactState; this test
process subscribes with plain rclpy and checks every field against what was sent.
"""
import math
import subprocess
import sys
import textwrap
import time

import pytest

rclpy = pytest.importorskip('rclpy', reason='needs the ROS 2 environment (source env.sh)')

from rail_mem_sim_msgs.msg import ContactState, RailDeflection, RunInfo, SimStatus, VehicleState  # noqa: E402

PUBLISHER = textwrap.dedent("""
    import time
    import rclpy
    from rail_mem_sim_msgs.msg import ContactState
    rclpy.init()
    node = rclpy.create_node('interface_test_publisher')
    pub = node.create_publisher(ContactState, 'interface_test/contact', 10)
    msg = ContactState()
    msg.header.stamp.sec = 12
    msg.header.stamp.nanosec = 500000000
    msg.header.frame_id = 'track'
    msg.run_id = 7
    msg.first_step = 123456789012
    msg.static_load = 31781.34
    msg.time = [0.0005 * i for i in range(20)]
    msg.position = [0.045 * i for i in range(20)]
    msg.contact_force = [float(i) * 1.5e3 - 1e-9 for i in range(20)]
    msg.indentation = [1e-5 * (i - 10) for i in range(20)]
    msg.irregularity = [-2e-3, 2e-3] * 10
    msg.in_contact = [i % 3 != 0 for i in range(20)]
    msg.max_contact_force = 28500.0
    msg.episode_count = 4
    deadline = time.monotonic() + 20.0
    while time.monotonic() < deadline:
        pub.publish(msg)
        rclpy.spin_once(node, timeout_sec=0.05)
    rclpy.shutdown()
""")


def test_generated_classes_are_rosidl_messages():
    for cls in (ContactState, RailDeflection, RunInfo, SimStatus, VehicleState):
        assert cls.__module__.startswith('rail_mem_sim_msgs.msg')
        # rosidl-generated classes carry their C typesupport handle.
        assert cls._TYPE_SUPPORT is not None or hasattr(cls, '__import_type_support__')
    assert SimStatus.PHASE_INSIDE == 2


def test_contact_state_crosses_processes_intact():
    publisher = subprocess.Popen([sys.executable, '-c', PUBLISHER])
    received = []
    rclpy.init()
    try:
        node = rclpy.create_node('interface_test_subscriber')
        node.create_subscription(ContactState, 'interface_test/contact', received.append, 10)
        deadline = time.monotonic() + 20.0
        while not received and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.1)
        node.destroy_node()
    finally:
        rclpy.shutdown()
        publisher.terminate()
        publisher.wait(timeout=10)
    assert received, 'no ContactState arrived from the publisher process within 20 s'
    msg = received[0]
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (12, 500000000)
    assert msg.header.frame_id == 'track'
    assert (msg.run_id, msg.first_step, msg.episode_count) == (7, 123456789012, 4)
    assert msg.static_load == 31781.34 and msg.max_contact_force == 28500.0
    # Doubles must arrive bit-exact: compare with ==, not a tolerance.
    assert list(msg.time) == [0.0005 * i for i in range(20)]
    assert list(msg.position) == [0.045 * i for i in range(20)]
    assert list(msg.contact_force) == [float(i) * 1.5e3 - 1e-9 for i in range(20)]
    assert list(msg.indentation) == [1e-5 * (i - 10) for i in range(20)]
    assert list(msg.irregularity) == [-2e-3, 2e-3] * 10
    assert list(msg.in_contact) == [i % 3 != 0 for i in range(20)]
    assert not any(math.isnan(v) for v in msg.contact_force)
