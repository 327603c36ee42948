"""rail-mem-foxglove: the running simulation's topics on a Foxglove WebSocket server.

A live view without a ROS install: it subscribes to sim_node's topics over DDS as raw CDR,
and forwards the bytes unchanged on a Foxglove WebSocket server (``foxglove-sdk``), each channel
with its ROS 2 schema (``ros2msg`` text, the bag's message definitions) and the ``cdr`` encoding,
so the Foxglove app decodes and plots them. Connect the app to ``ws://localhost:8765`` and
open ``config/foxglove_layout.json``.

It bridges the topics of the contract (rail_mem_sim.contract) under the simulator's namespace
and, as they appear, every other topic there of a type it knows (one wrench topic per wheel).
"""
from __future__ import annotations

import argparse
import sys
import time

import foxglove
import rclpy
import rclpy.utilities
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from rail_mem_sim import bag, contract
from rail_mem_sim.nodes.interfaces import message_class, profile

#: Seconds between looks at the ROS graph for topics that appeared.
DISCOVERY_PERIOD_S = 1.0


def resolve(name: str, namespace: str) -> str:
    """The absolute name of a contract topic for a simulator in ``namespace``."""
    return name if name.startswith('/') else f'{namespace.rstrip("/")}/{name}'


class FoxgloveBridge(Node):
    """Raw DDS subscriptions forwarded to Foxglove channels, one per topic."""

    def __init__(self, server_namespace: str) -> None:
        super().__init__('foxglove_bridge')
        self.namespace = server_namespace if server_namespace.startswith('/') else '/' + server_namespace
        self.channels: dict[str, foxglove.Channel] = {}
        self.forwarded: dict[str, int] = {}
        for topic in contract.SIM_TOPICS + contract.STANDARD_TOPICS:
            self._bridge(resolve(topic.name, self.namespace), topic.msgtype, profile(topic))
        self.create_timer(DISCOVERY_PERIOD_S, self._discover)

    def _bridge(self, name: str, msgtype: str, qos: QoSProfile) -> bool:
        """Forward ``name`` of ``msgtype``; False for a type whose schema is unknown."""
        try:
            schema_text, _ = bag.message_definition(msgtype)
            cls = message_class(msgtype)
        except (bag.BagError, ImportError, AttributeError):
            return False
        channel = foxglove.Channel(name, message_encoding='cdr', schema=foxglove.Schema(
            name=msgtype, encoding='ros2msg', data=schema_text.encode()))
        self.channels[name] = channel
        self.forwarded[name] = 0
        self.create_subscription(cls, name, self._forwarder(name, channel), qos, raw=True)
        self.get_logger().info(f'serving {name} ({msgtype})')
        return True

    def _forwarder(self, name: str, channel: foxglove.Channel):
        def forward(data: bytes) -> None:
            channel.log(data, log_time=time.time_ns())
            self.forwarded[name] += 1
        return forward

    def _discover(self) -> None:
        """Bridge topics under the simulator's namespace that appeared since the last look."""
        for name, types in self.get_topic_names_and_types():
            if name in self.channels or not name.startswith(self.namespace.rstrip('/') + '/'):
                continue
            infos = self.get_publishers_info_by_topic(name)
            if not infos or not types:
                continue
            reliable = all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos)
            qos = QoSProfile(depth=contract.STREAM_DEPTH, durability=DurabilityPolicy.VOLATILE,
                             reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT)
            if not self._bridge(name, types[0], qos):
                self.channels[name] = None  # a type without a schema here: not looked at again

    def report(self) -> str:
        counts = ', '.join(f'{t} {n}' for t, n in sorted(self.forwarded.items()) if n)
        return 'rail-mem-foxglove forwarded: ' + (counts or 'nothing')


def parse_args(argv) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog='rail-mem-foxglove', description=__doc__.split('\n\n')[0],
                                epilog='Then: Foxglove app > Open connection > Foxglove WebSocket > '
                                       'ws://HOST:PORT, and import config/foxglove_layout.json.')
    p.add_argument('--host', default='127.0.0.1', help='address to listen on (default: loopback only)')
    p.add_argument('--port', type=int, default=8765, help='WebSocket port (default: 8765)')
    p.add_argument('--namespace', default='/', help="sim_node's namespace (default: /)")
    return p.parse_args(argv)


def main(args=None) -> None:
    """Entry point of ``rail-mem-foxglove``."""
    argv = rclpy.utilities.remove_ros_args(sys.argv if args is None else args)[1:]
    options = parse_args(argv)
    try:
        server = foxglove.start_server(name='rail_mem_sim', host=options.host, port=options.port)
    except Exception as err:   # the SDK raises its own error type for a port in use
        print(f'rail-mem-foxglove: cannot listen on {options.host}:{options.port}: {err}', file=sys.stderr)
        sys.exit(1)
    print(f'rail-mem-foxglove: serving on ws://{options.host}:{server.port} (Ctrl-C stops)',
          file=sys.stderr, flush=True)
    rclpy.init(args=args)
    node = None
    try:
        node = FoxgloveBridge(options.namespace)
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            print(node.report(), file=sys.stderr, flush=True)
            node.destroy_node()
        rclpy.try_shutdown()
        server.stop()


if __name__ == '__main__':
    main()
