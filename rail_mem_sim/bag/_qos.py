"""QoS profiles as rosbag2 stores them: built from policy names, read back from MCAP channels."""
from __future__ import annotations

import yaml
from mcap.records import Channel as McapChannel
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2.metadata import parse_qos

#: rosidl's "infinite" duration as ROS 2 tools store it (sec, nsec).
INFINITE = QosTime(9223372036, 854775807)


def make_qos(reliability: str = 'reliable', durability: str = 'volatile',
             history: str = 'keep_last', depth: int = 10,
             deadline_ns: int | None = None, lifespan_ns: int | None = None,
             liveliness: str = 'automatic', lease_ns: int | None = None,
             avoid_ros_namespace_conventions: bool = False) -> Qos:
    """A QoS profile as stored in the bag, from policy names (``'reliable'``, ``'keep_last'``)."""
    def duration(ns: int | None) -> QosTime:
        # rmw reports "infinite" as a very large count; store it the way ROS 2 tools do.
        if ns is None or ns >= INFINITE.sec * 1_000_000_000:
            return INFINITE
        return QosTime(*divmod(int(ns), 1_000_000_000))
    return Qos(QosHistory[history.upper()], int(depth), QosReliability[reliability.upper()],
               QosDurability[durability.upper()], duration(deadline_ns), duration(lifespan_ns),
               QosLiveliness[liveliness.upper()], duration(lease_ns),
               bool(avoid_ros_namespace_conventions))


def channel_qos(channel: McapChannel) -> list[Qos]:
    """The offered QoS profiles stored in an MCAP channel's metadata (rosbag2 layout)."""
    text = channel.metadata.get('offered_qos_profiles', '')
    return parse_qos(yaml.safe_load(text) or []) if text else []
