"""rail-mem-foxglove: a real WebSocket client gets sim_node's topics with their ROS 2 schemas.

sim_node and the bridge run in their own processes; this process is both the WebSocket client
(the Foxglove protocol, as the app speaks it) and a plain rclpy subscriber, and the CDR it
decodes from the WebSocket equals what ROS delivers.
"""
from __future__ import annotations

import json
import math
import socket
import struct
import time

import numpy as np
import pytest

rclpy = pytest.importorskip('rclpy', reason='needs the ROS 2 environment (source env.sh)')
websockets_sync = pytest.importorskip('websockets.sync.client')

from rclpy.node import Node  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from ros_harness import start_logged, start_node, stop, wait_for_log  # noqa: E402

from rail_mem_sim.bag import custom_definitions, typestore  # noqa: E402
from rail_mem_sim_msgs.msg import ContactState  # noqa: E402

#: The Foxglove app offers both; this SDK version speaks the first.
SUBPROTOCOLS = ['foxglove.sdk.v1', 'foxglove.websocket.v1']
MESSAGE_DATA = 0x01       # binary opcode of a message on a subscription
CONTACT = 'rail_mem_sim_msgs/msg/ContactState'


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


@pytest.fixture
def live(tmp_path):
    port = _free_port()
    sim = start_node('sim_node', params={'irregularity.amplitude': 5e-5})
    log = tmp_path / 'foxglove.log'
    bridge = start_logged('rail-mem-foxglove', log, '--port', str(port))
    rclpy.init()
    node = Node('foxglove_test_probe')
    try:
        wait_for_log(log, 'serving /contact/state', 30.0)
        yield port, node, log
    finally:
        node.destroy_node()
        rclpy.shutdown()
        codes = stop(bridge), stop(sim)
        assert codes == (0, 0), log.read_text()


def _advertised(ws, topics: set[str], timeout: float) -> dict[str, dict]:
    """The channels advertised for ``topics`` (by topic), read from the server's JSON ops."""
    channels: dict[str, dict] = {}
    end = time.monotonic() + timeout
    while not topics <= set(channels):
        assert time.monotonic() < end, f'not advertised within {timeout} s: {topics - set(channels)}'
        frame = ws.recv(timeout=end - time.monotonic())
        if isinstance(frame, str) and json.loads(frame).get('op') == 'advertise':
            channels.update({c['topic']: c for c in json.loads(frame)['channels']})
    return channels


def test_websocket_client_decodes_the_contact_state_ros_delivers(live):
    port, node, log = live
    ros: dict[tuple[int, int], ContactState] = {}
    node.create_subscription(ContactState, 'contact/state', lambda m: ros.setdefault((m.run_id, m.first_step), m),
                             QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    store = typestore()
    with websockets_sync.connect(f'ws://127.0.0.1:{port}', subprotocols=SUBPROTOCOLS, proxy=None) as ws:
        channels = _advertised(ws, {'/contact/state', '/contact/wrench', '/sim/markers', '/diagnostics'}, 15.0)
        contact = channels['/contact/state']
        assert contact['encoding'] == 'cdr' and contact['schemaEncoding'] == 'ros2msg'
        assert contact['schemaName'] == CONTACT
        assert contact['schema'].startswith(custom_definitions()[CONTACT].rstrip('\n'))
        assert channels['/contact/wrench']['schemaName'] == 'geometry_msgs/msg/WrenchStamped'
        ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [{'id': 7, 'channelId': contact['id']}]}))
        received = {}
        # The bridge forwards once its DDS subscription has matched sim_node's publisher, which
        # on a busy machine can take a discovery round (seconds): from the first message on,
        # the comparison window.
        first_by = time.monotonic() + 15.0
        end = math.inf
        while time.monotonic() < end:
            if not received:
                assert time.monotonic() < first_by, f'nothing forwarded within 15 s:\n{log.read_text()}'
            elif end == math.inf:
                end = time.monotonic() + 3.0
            for _ in range(10):          # keep up with 100 messages/s on the ROS side too
                rclpy.spin_once(node, timeout_sec=0.0)
            try:
                frame = ws.recv(timeout=0.02)
            except TimeoutError:
                continue
            if isinstance(frame, bytes) and frame[0] == MESSAGE_DATA:
                subscription, = struct.unpack_from('<I', frame, 1)
                assert subscription == 7
                msg = store.deserialize_cdr(frame[1 + 4 + 8:], CONTACT)
                received[(msg.run_id, msg.first_step)] = msg
    end = time.monotonic() + 2.0
    while time.monotonic() < end:       # the ROS side's queued messages
        rclpy.spin_once(node, timeout_sec=0.02)
    both = sorted(set(received) & set(ros))
    assert len(both) > 20, (f'{len(received)} over the WebSocket, {len(ros)} over ROS, {len(both)} in both; '
                            f'bridge log:\n{log.read_text()}')
    for key in both:
        ws_msg, ros_msg = received[key], ros[key]
        assert (ws_msg.header.stamp.sec, ws_msg.header.stamp.nanosec) == (
            ros_msg.header.stamp.sec, ros_msg.header.stamp.nanosec)
        np.testing.assert_array_equal(ws_msg.contact_force, np.asarray(ros_msg.contact_force))
        np.testing.assert_array_equal(ws_msg.time, np.asarray(ros_msg.time))
        assert list(ws_msg.in_contact) == list(ros_msg.in_contact)
        assert ws_msg.max_contact_force == ros_msg.max_contact_force
        assert ws_msg.episode_count == ros_msg.episode_count
