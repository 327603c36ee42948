"""rail-mem-replay: republish a recorded bag with its original timing, /clock included.

Each topic is republished under its recorded name, type and (first) offered QoS profile, as the
CDR bytes that were recorded; messages go out when their log time, counted from the first
message and divided by ``--rate``, has elapsed. ``/clock`` is a recorded topic like the others,
so nodes started with ``use_sim_time`` follow the replay. On a full ROS 2 install
``ros2 bag play BAG`` plays the same bags (rosbag2 directory, MCAP storage, QoS stored per topic).
"""
from __future__ import annotations

import argparse
import sys
import time
from typing import Sequence

import rclpy
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from rail_mem_sim import bag
from rail_mem_sim.nodes.interfaces import message_class, replay_qos

PROG = 'rail-mem-replay'


class ReplayNode(Node):
    """Publishers for the recorded topics and the timed loop that feeds them."""

    def __init__(self, reader: bag.BagReader, topics: Sequence[str] | None) -> None:
        super().__init__('rail_mem_replay')
        self.reader = reader
        wanted = {t.lstrip('/') for t in topics} if topics else None
        self.topics = [t for t in reader.topics if wanted is None or t.lstrip('/') in wanted]
        qos = reader.offered_qos()
        self.publishers_by_topic = {
            t: self.create_publisher(message_class(reader.topics[t][0]), t, replay_qos(qos.get(t)))
            for t in self.topics}

    def play(self, rate: float) -> int:
        """Publish the bag once at ``rate`` times the recorded speed; messages sent."""
        start_wall, first_stamp, sent = time.monotonic(), None, 0
        for topic, _, stamp, raw in self.reader.raw_messages(self.topics):
            first_stamp = stamp if first_stamp is None else first_stamp
            delay = start_wall + (stamp - first_stamp) * 1e-9 / rate - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            self.publishers_by_topic[topic].publish(raw)
            sent += 1
        return sent

    def wait_for_subscribers(self, timeout_s: float) -> bool:
        """Wait up to ``timeout_s`` until every publisher has a matched subscription."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if all(p.get_subscription_count() > 0 for p in self.publishers_by_topic.values()):
                return True
            time.sleep(0.02)
        return timeout_s <= 0.0

    def drain(self, timeout_s: float = 5.0) -> bool:
        """Wait until reliable subscribers acknowledged everything: exiting earlier drops the
        messages still in flight (the last ones of the bag)."""
        timeout = Duration(seconds=timeout_s)
        return all(pub.wait_for_all_acked(timeout) for pub in self.publishers_by_topic.values())


def build_parser() -> argparse.ArgumentParser:
    """The replay command line."""
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split('\n\n')[0],
                                epilog='exit codes: 0 done, 2 bag missing or unreadable')
    p.add_argument('bag', metavar='BAG', help='rosbag2 directory (MCAP) to replay')
    p.add_argument('--rate', type=float, default=1.0,
                   help='speed relative to the recording (default: %(default)s)')
    p.add_argument('--loop', action='store_true', help='start again at the end until Ctrl-C')
    p.add_argument('--topics', nargs='+', metavar='TOPIC', help='replay only these topics')
    p.add_argument('--wait-subscribers', type=float, default=0.0, metavar='S',
                   help='first wait up to S seconds until every replayed topic has a matched '
                        'subscriber (default: do not wait)')
    p.add_argument('--delay', type=float, default=1.0, metavar='S',
                   help='wait S seconds after start-up for subscribers (default: %(default)s)')
    return p


def main(args=None) -> int:
    """Entry point of ``rail-mem-replay``."""
    from rclpy.utilities import remove_ros_args
    options = build_parser().parse_args(remove_ros_args(sys.argv if args is None else args)[1:])
    if options.rate <= 0:
        print(f'{PROG}: --rate must be positive, got {options.rate:g}', file=sys.stderr)
        return 2
    try:
        reader = bag.BagReader(options.bag)
    except bag.BagError as err:
        print(f'{PROG}: {err}', file=sys.stderr)
        return 2
    for warning in reader.warnings:
        print(f'{PROG}: warning: {warning}', file=sys.stderr)
    rclpy.init(args=args)
    node = None
    try:
        node = ReplayNode(reader, options.topics)
        node.wait_for_subscribers(options.wait_subscribers)
        time.sleep(options.delay)
        while True:
            sent = node.play(options.rate)
            print(f'{PROG}: replayed {sent} messages on {len(node.topics)} topics', file=sys.stderr)
            if not options.loop:
                break
        if not node.drain():
            print(f'{PROG}: warning: some subscribers did not acknowledge the last messages',
                  file=sys.stderr)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except bag.BagError as err:
        print(f'{PROG}: {err}', file=sys.stderr)
        return 2
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
