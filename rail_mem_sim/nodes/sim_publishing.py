"""What sim_node publishes: its publishers (the contract's topics, a wrench topic per wheel),
the count of messages per topic (what a lossless recording must hold), and one method per
output, each sending a message of :mod:`.sim_messages` or :mod:`.standard_topics` built from
the node's model as it is now.

One idea moved out of sim_node, which keeps the loop, the services and the parameters and
says here when to publish; what is published, on which topic and with which stamp is said here.
"""
from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rclpy.event_handler import PublisherEventCallbacks
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from simulation_interfaces.msg import SimulationState
from std_msgs.msg import Bool
from visualization_msgs.msg import MarkerArray

from rail_mem_sim import contract
from rail_mem_sim.nodes import sim_messages as messages
from rail_mem_sim.nodes import standard_topics
from rail_mem_sim.nodes.interfaces import profile
from rail_mem_sim.nodes.ride_monitor import RideMonitor
from rail_mem_sim_msgs.msg import ContactState, RailDeflection, RunInfo, SimStatus, TrackSupports, VehicleState

#: No QoS event handlers on sim_node's publishers. rclpy gives every publisher two by default
#: (the incompatible-QoS and incompatible-type warnings), each a waitable that the executor
#: adds to its wait set and looks at in Python at every wake-up: 26 of sim_node's 27, about
#: 0.3-0.5 ms of each of its 100 wake-ups a second here (benchmarks/bench_sim_node.py). A
#: subscriber asking more than a topic offers (the contract's QoS, RELIABLE) is not warned of here.
_NO_EVENTS = PublisherEventCallbacks(use_default_callbacks=False)
_STATE_WORDS = {SimulationState.STATE_STOPPED: 'stopped', SimulationState.STATE_PAUSED: 'paused',
                SimulationState.STATE_PLAYING: 'playing'}


def without_event_handlers(node) -> None:
    """Destroy the QoS event handlers that publishers made without :data:`_NO_EVENTS` gave
    ``node``: rclpy's own ``/parameter_events`` and the instruments' (two waitables each,
    looked at in Python at every wake-up of the executor)."""
    for pub in node.publishers:
        for handler in pub.event_handlers:
            node.remove_waitable(handler)
            handler.destroy()
        pub.event_handlers = []          # destroy_publisher would remove them from the node again


class SimPublishers:
    """The publishers of ``node`` (a SimNode: its model, configuration, run id, revision,
    pacer and state), and what it has sent on each."""

    def __init__(self, node, publish_clock: bool) -> None:
        self.node = node
        self.ride = RideMonitor()           # the car bodies' comfort on /diagnostics

        def publisher(msg_class, topic: contract.Topic):
            return node.create_publisher(msg_class, topic.name, profile(topic), event_callbacks=_NO_EVENTS)
        self.deflection = publisher(RailDeflection, contract.RAIL_DEFLECTION)
        self.vehicle = publisher(VehicleState, contract.VEHICLE_STATE)
        self.joints = publisher(JointState, contract.JOINT_STATES)
        self.contact = publisher(ContactState, contract.CONTACT_STATE)
        self.jumping = publisher(Bool, contract.CONTACT_JUMPING)
        self.status = publisher(SimStatus, contract.SIM_STATUS)
        self.run_info = publisher(RunInfo, contract.RUN_INFO)
        self.clock = publisher(Clock, contract.CLOCK) if publish_clock else None
        # Published every tick; on a continuous track with no seats in it.
        self.supports = publisher(TrackSupports, contract.TRACK_SUPPORTS)
        streams = (self.deflection, self.vehicle, self.joints, self.contact, self.jumping, self.status,
                   self.run_info, self.clock)
        self.published = {pub.topic_name: 0 for pub in streams if pub is not None}
        self.markers = publisher(MarkerArray, contract.MARKERS)
        self.diagnostics = publisher(DiagnosticArray, contract.DIAGNOSTICS)
        # The markers' points, kept from one message to the next (each is sent before the next is built).
        self._marker_points = standard_topics.MarkerPoints()
        self.wrenches: tuple = ()
        #: True while any wheel was off the rail at the last step taken.
        self.wheel_off_rail = False
        self.match_wheels()

    def match_wheels(self) -> None:
        """One WrenchStamped publisher per wheel of the current model (kept across resets that
        keep the wheel count; a new count gets new topics)."""
        count = int(getattr(self.node.model, 'wheel_count', 1))
        if len(self.wrenches) == count:
            return
        for pub in self.wrenches:
            self.node.destroy_publisher(pub)
        self.wrenches = tuple(
            self.node.create_publisher(WrenchStamped, topic.name, profile(topic), event_callbacks=_NO_EVENTS)
            for topic in (contract.wrench_topic(i, count) for i in range(count)))

    def _send(self, publisher, msg) -> None:
        publisher.publish(msg)
        self.published[publisher.topic_name] = self.published.get(publisher.topic_name, 0) + 1

    def report(self) -> str:
        """Messages published per topic since start-up (what a lossless recording must hold)."""
        return 'sim_node published: ' + ', '.join(f'{t} {n}' for t, n in sorted(self.published.items()))

    def _now(self):
        """The header stamp: the simulation clock, monotonic across resets."""
        return messages.stamp(self.node.clock_offset + self.node.model.time)

    def contact_batch(self, batch) -> None:
        """The contact states of a batch of steps, and each wheel's force at its last step."""
        node = self.node
        msg = messages.contact_state(self._now(), node.run_id, node.model, batch)
        self.wheel_off_rail = messages.any_wheel_off(batch)
        self._send(self.contact, msg)
        # The last step of the batch, at the same stamp, for every wheel.
        for pub, wrench in zip(self.wrenches,
                               standard_topics.wrenches(msg.header.stamp, messages.last_wheel_forces(batch))):
            self._send(pub, wrench)

    def state(self) -> None:
        """The state now: /clock, the rail, the vehicle, the seats and the jump flag."""
        node, now = self.node, self._now()
        model = node.model
        if self.clock is not None:
            self._send(self.clock, messages.clock(now))
        self._send(self.deflection, messages.rail_deflection(now, node.run_id, model, node.config))
        dofs = messages.dof_state(model)       # taken once for both messages
        vehicle = messages.vehicle_state(now, node.run_id, model, dofs)
        self.ride.add(float(model.time), vehicle.dof_names, vehicle.dof_acceleration)
        self._send(self.vehicle, vehicle)
        self._send(self.joints, messages.joint_states(now, model, dofs))
        self._send(self.supports, messages.track_supports(now, node.run_id, model))
        # true while any wheel is off the rail (at the last step taken)
        self._send(self.jumping, Bool(data=self.wheel_off_rail or not model.in_contact))

    def sim_status(self) -> None:
        node = self.node
        self._send(self.status, messages.sim_status(self._now(), node.run_id, node.model, node.config,
                                                    node.pacer, node.paused, node.last_error))

    def scene(self) -> None:
        """The markers of the rail, the wheels, the stiffness segments and the sleepers."""
        self._send(self.markers, standard_topics.markers(self._now(), standard_topics.scene_of(self.node.model),
                                                         self._marker_points))

    def health(self) -> None:
        """The diagnostics status of the simulation."""
        node = self.node
        model, pacer = node.model, node.pacer
        health = standard_topics.Health(
            name=f'{node.get_fully_qualified_name().lstrip("/")}: simulation',
            state='finished' if model.finished else _STATE_WORDS[node.state],
            achieved_rtf=float(pacer.achieved_rtf()), requested_rtf=float(pacer.rtf),
            behind=pacer.behind and not (node.paused or model.finished),
            paused=node.paused, finished=bool(model.finished), last_error=node.last_error,
            sim_time=float(model.time), distance=float(model.position), step_count=int(model.steps),
            comfort={**self.ride.values(), **node.instruments.actuation.values()})
        self._send(self.diagnostics, standard_topics.diagnostics(self._now(), health))

    def run_description(self, reason: str) -> None:
        """The run's full configuration (transient local), at a start, reset or change."""
        node = self.node
        self._send(self.run_info, messages.run_info(self._now(), node.run_id, node.revision, reason,
                                                    node.model, node.config))
