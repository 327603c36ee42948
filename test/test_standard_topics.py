"""Standard-type topics of sim_node, received by this (separate) process over DDS:
geometry_msgs/WrenchStamped, visualization_msgs/MarkerArray and /diagnostics."""
from __future__ import annotations

from collections import defaultdict

import pytest

rclpy = pytest.importorskip('rclpy', reason='needs the ROS 2 environment (source env.sh)')

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402
from geometry_msgs.msg import WrenchStamped  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from ros_harness import Probe, ros_session, start_node, stop  # noqa: E402
from std_srvs.srv import SetBool  # noqa: E402
from visualization_msgs.msg import Marker, MarkerArray  # noqa: E402

from rail_mem_sim.nodes.standard_topics import DEFLECTION_SCALE  # noqa: E402

STANDARD = {'contact/wrench': WrenchStamped, 'sim/markers': MarkerArray, '/diagnostics': DiagnosticArray}
TOPICS = ('contact/state', 'rail/deflection', 'sim/status', *STANDARD)


class Listener(Probe):
    """The harness's probe, also recording the standard-type topics."""

    def __init__(self) -> None:
        super().__init__('standard_topics_probe', topics=TOPICS[:3])
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        for topic, cls in STANDARD.items():
            self.create_subscription(cls, topic, self._recorder(topic), qos)


@pytest.fixture
def listener():
    yield from ros_session(Listener)


def _run(listener, **params):
    process = start_node('sim_node', params={'irregularity.amplitude': 5e-5, 'transition.stiffness_ratio': 8.0,
                                             'transition.position': 20.0, **params})
    listener.wait_for(lambda: listener.messages['sim/status'] and listener.messages['/diagnostics'],
                      30.0, 'sim_node to come up')
    return process


def _stamp(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def test_wrench_markers_and_diagnostics_carry_the_simulation(listener):
    process = _run(listener)
    try:
        for topic in TOPICS:
            listener.messages[topic].clear(), listener.arrivals[topic].clear()
        listener.spin_for(2.0)
        contacts = {_stamp(m): m for m in listener.messages['contact/state']}
        wrenches = listener.messages['contact/wrench']
        matched = [(w, contacts[_stamp(w)]) for w in wrenches if _stamp(w) in contacts]
        assert len(matched) > 50, f'{len(matched)} wrenches matched a contact state'
        for wrench, contact in matched:
            # The force on the wheel, up: the compressive contact force of the custom topic.
            assert wrench.header.frame_id == 'rail'
            assert wrench.wrench.force.z == contact.contact_force[-1]
            assert wrench.wrench.force.x == wrench.wrench.force.y == 0.0

        # Markers at about 10 Hz (within 30 %: a shared machine delays timers).
        arrivals = listener.arrivals['sim/markers']
        rate = (len(arrivals) - 1) / (arrivals[-1] - arrivals[0])
        assert rate == pytest.approx(10.0, rel=0.3)
        rails = {_stamp(m): m for m in listener.messages['rail/deflection']}
        array = next(m for m in reversed(listener.messages['sim/markers']) if _stamp(m.markers[0]) in rails)
        by_ns = defaultdict(list)
        for marker in array.markers:
            by_ns[marker.ns].append(marker)
        rail, deflection = by_ns['rail'][0], rails[_stamp(array.markers[0])]
        assert rail.type == Marker.LINE_STRIP and rail.header.frame_id == 'rail'
        assert len(rail.points) == len(deflection.deflection)
        assert [p.z for p in rail.points] == pytest.approx([-w * DEFLECTION_SCALE for w in deflection.deflection])
        assert rail.points[0].x == pytest.approx(deflection.r_start)
        (wheel,) = by_ns['wheels']
        assert wheel.type == Marker.CYLINDER and wheel.pose.position.x == 0.0
        # The transition at 20 m, with two stiffness segments; the stiffer one redder.
        assert len(by_ns['stiffness']) == 2

        diagnostics = listener.messages['/diagnostics']
        assert 1 <= len(diagnostics) <= 4, '1 Hz over 2 s'
        (status,) = diagnostics[-1].status
        values = {kv.key: kv.value for kv in status.values}
        assert status.hardware_id == 'rail_mem_sim' and 'sim_node' in status.name
        assert values['requested_real_time_factor'] == '1' and values['paused'] == 'False'
        assert values['diverged'] == 'False' and values['last_error'] == ''
        assert float(values['real_time_factor']) > 0.0
    finally:
        assert stop(process) == 0


def test_diagnostics_warn_when_behind_and_say_paused(listener):
    process = _run(listener, real_time_factor=1000.0)
    try:
        def warned() -> bool:
            last = listener.messages['/diagnostics'][-1].status[0]
            return last.level == DiagnosticStatus.WARN
        listener.wait_for(warned, 6.0, 'a WARN diagnostics status')
        status = listener.messages['/diagnostics'][-1].status[0]
        values = {kv.key: kv.value for kv in status.values}
        assert 'falling behind' in status.message and values['behind'] == 'True'
        assert values['requested_real_time_factor'] == '1000' and float(values['real_time_factor']) < 900.0
        assert listener.pause_client.wait_for_service(5.0)
        future = listener.pause_client.call_async(SetBool.Request(data=True))
        listener.wait_for(future.done, 10.0, 'sim/pause')
        count = len(listener.messages['/diagnostics'])
        listener.wait_for(lambda: len(listener.messages['/diagnostics']) >= count + 2, 4.0, 'two more statuses')
        status = listener.messages['/diagnostics'][-1].status[0]
        values = {kv.key: kv.value for kv in status.values}
        assert status.level == DiagnosticStatus.OK and values['paused'] == 'True' and values['state'] == 'paused'
    finally:
        assert stop(process) == 0


def test_a_vehicle_of_several_wheels_has_a_wrench_topic_per_wheel(listener):
    process = start_node('sim_node', params={'vehicle.model': 'half_car', 'irregularity.amplitude': 5e-5})
    try:
        listener.wait_for(lambda: listener.messages['contact/state'], 30.0, 'sim_node to come up')
        count = listener.messages['contact/state'][-1].wheel_count
        assert count > 1
        wrenches = defaultdict(list)
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        for i in range(count):
            listener.create_subscription(WrenchStamped, f'contact/wheel{i}/wrench', wrenches[i].append, qos)
        listener.wait_for(lambda: all(len(wrenches[i]) > 20 for i in range(count)), 15.0, 'wrenches of every wheel')
        listener.spin_for(0.5)
        contacts = {_stamp(m): m for m in listener.messages['contact/state']}
        for i in range(count):
            matched = [(w, contacts[_stamp(w)]) for w in wrenches[i] if _stamp(w) in contacts]
            assert len(matched) > 10, f'wheel {i}: {len(matched)} matched'
            for wrench, contact in matched:
                # Step-major per-wheel arrays: the last step's entry of wheel i.
                last = (len(contact.time) - 1) * contact.wheel_count + i
                assert wrench.wrench.force.z == contact.wheel_contact_force[last]
        array = listener.messages['sim/markers'][-1]
        wheels = sorted((m for m in array.markers if m.ns == 'wheels'), key=lambda m: m.id)
        offsets = listener.messages['contact/state'][-1].wheel_offsets
        assert [m.pose.position.x for m in wheels] == pytest.approx(list(offsets))
    finally:
        assert stop(process) == 0
