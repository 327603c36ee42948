"""The topic contract of sim_node: names, message types and QoS, stated once.

sim_node publishes by it, recorder_node subscribes and stores QoS by it, the replay and the
bag analysis find their topics by it, and the tests check against it. Names without a
leading slash are relative to the node's namespace. Plain data: no ROS import, so the bag
layer and the analysis can use it without a middleware.
"""
from __future__ import annotations

from dataclasses import dataclass

#: Queue depth of the stream topics: deep enough that a reliable recorder keeps every message
#: at as-fast-as-possible rates.
STREAM_DEPTH = 200
#: Queue depth of the transient-local run description (every revision of a long schedule).
LATCHED_DEPTH = 100


@dataclass(frozen=True)
class Topic:
    """One topic: name, ``pkg/msg/Name`` type and its QoS (history is always keep-last)."""

    name: str
    msgtype: str
    durability: str = 'volatile'        # or 'transient_local'
    depth: int = STREAM_DEPTH
    reliability: str = 'reliable'       # or 'best_effort'

    @property
    def latched(self) -> bool:
        """True for a transient-local topic: late subscribers receive what came before."""
        return self.durability == 'transient_local'


RAIL_DEFLECTION = Topic('rail/deflection', 'rail_mem_sim_msgs/msg/RailDeflection')
VEHICLE_STATE = Topic('vehicle/state', 'rail_mem_sim_msgs/msg/VehicleState')
CONTACT_STATE = Topic('contact/state', 'rail_mem_sim_msgs/msg/ContactState')
CONTACT_JUMPING = Topic('contact/jumping', 'std_msgs/msg/Bool')
SIM_STATUS = Topic('sim/status', 'rail_mem_sim_msgs/msg/SimStatus')
RUN_INFO = Topic('sim/run_info', 'rail_mem_sim_msgs/msg/RunInfo', 'transient_local', LATCHED_DEPTH)
CLOCK = Topic('/clock', 'rosgraph_msgs/msg/Clock')
#: rclpy's own parameter change events, recorded beside the simulator's topics.
PARAMETER_EVENTS = Topic('/parameter_events', 'rcl_interfaces/msg/ParameterEvent', depth=1000)

#: What sim_node publishes.
SIM_TOPICS = (RAIL_DEFLECTION, VEHICLE_STATE, CONTACT_STATE, CONTACT_JUMPING, SIM_STATUS,
              RUN_INFO, CLOCK)
#: What recorder_node records by default.
RECORDED_TOPICS = SIM_TOPICS + (PARAMETER_EVENTS,)

#: Services of sim_node (std_srvs types).
RESET_SERVICE, PAUSE_SERVICE = 'sim/reset', 'sim/pause'


def find(name: str) -> Topic | None:
    """The contract's topic of a (possibly namespace-resolved) name, None if it has none.

    ``/ns/contact/state`` and ``contact/state`` both find CONTACT_STATE.
    """
    bare = name.lstrip('/')
    for topic in RECORDED_TOPICS:
        own = topic.name.lstrip('/')
        if bare == own or (not topic.name.startswith('/') and bare.endswith('/' + own)):
            return topic
    return None
