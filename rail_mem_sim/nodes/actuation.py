"""sim_node's actuator input: force commands on ``vehicle/actuator_commands``.

The command is a std_msgs/Float64MultiArray with one entry per actuator (N), as ros2_control's
forward command controllers take effort commands: one actuator in the secondary suspension
of each bogie (between car body and bogie; for the sprung mass between body and bogie mass),
in the model's order (``TrackVehicleModel.actuators``: car 0 first, front bogie then rear),
equal and opposite on body and bogie, positive pushing the body up
(:meth:`~rail_mem_sim.model.solver.TrackVehicleModel.set_actuator_forces`).

Timing (the stated latency): the latest command received before a solver step is the one
that acts from that step on, so a command acts from the first step sim_node takes after it
arrives: while playing within one timer tick (``1/rate_hz`` of wall time, ``rtf/rate_hz`` of
simulated time); while paused on the next requested step (simulation_interfaces stepping).
Each force is clipped to +-``actuator.max_force`` (the model's key).

A command that is not renewed: ``actuator.timeout`` s of simulated time after its first step,
sim_node warns (once per lapse) and the forces decay to zero, ``F(t) = F_cmd exp(-(t - t_0 -
T) / tau)`` with ``tau = actuator.decay_time``, held piecewise constant over blocks of
``max(1, round(tau / (10 dt)))`` steps and zero after ``10 tau``. Timeout 0: a command holds until
the next one.

Refused, each with a rate-limited warning (one line per :data:`WARN_PERIOD_S`) and ignored
(the forces before it go on): a command of the wrong length, one holding NaN or infinity.
Messages are taken raw and only the latest is decoded at the next step, so a flood costs the
node a copy per message (and a command superseded before a step is never looked at).

What was applied is published on ``vehicle/actuator_applied`` (Float64MultiArray: the
``intervals`` of the run when it took effect, i.e. it acts from the step after that count, then
the forces) at every change, so that a recording replays offline exactly (:func:`replay`).
"""
from __future__ import annotations

import math
import time

import numpy as np
import rclpy
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, ParameterType
from rclpy.serialization import deserialize_message
from std_msgs.msg import Float64MultiArray

from rail_mem_sim import contract
from rail_mem_sim.model.solver import ActuatorCommandError
from rail_mem_sim.nodes.interfaces import profile
from rail_mem_sim.nodes.sim_messages import doubles

#: One warning line per kind of refusal at most this often (s of wall time).
WARN_PERIOD_S = 5.0
#: After this many decay times the decayed force is exactly zero.
DECAY_SPAN = 10.0


def _descriptor(name: str, description: str, allowed: str, low: float, high: float) -> ParameterDescriptor:
    desc = ParameterDescriptor(name=name, type=ParameterType.PARAMETER_DOUBLE, description=description,
                               additional_constraints=f'allowed: {allowed}', read_only=True)
    desc.floating_point_range = [FloatingPointRange(from_value=low, to_value=high, step=0.0)]
    return desc


#: sim_node's actuator parameters: name -> (default, descriptor).
ACTUATOR_PARAMETERS = {
    'actuator.timeout': (0.5, _descriptor(
        'actuator.timeout', 'Simulated seconds a command acts before it decays to zero unless renewed '
        '(0: it holds until the next one) [s]', '[0, 3600] s', 0.0, 3600.0)),
    'actuator.decay_time': (0.05, _descriptor(
        'actuator.decay_time', 'Time constant of the decay of a timed-out command [s]', '[1e-4, 60] s',
        1e-4, 60.0)),
}


class Actuation:
    """The actuator commands of a sim_node: subscribe, check, apply before each model call."""

    def __init__(self, node) -> None:
        self.node = node
        self.timeout = float(node.get_parameter('actuator.timeout').value)
        self.decay = float(node.get_parameter('actuator.decay_time').value)
        # Counts on /diagnostics: the looks (one before each model call), the commands taken
        # from the topic and those of them refused; decoded is at most one a look.
        self.looks = self.received = self.decoded = self.refused = 0
        self.warned: dict[str, tuple[float, int]] = {}
        # The subscription is on a node of its own that no executor spins: sim_node takes what
        # came before each step, so a flood costs it nothing between steps. Only the latest
        # command acts, so the queue keeps one: a flood costs the step one take, not the topic's
        # depth (10) of them, the only work of the loop that grows with a flood (two fresh-clone
        # CI runs measured its thread 15 % and 25 % dearer during one); the middleware drops the rest.
        self.inbox = rclpy.create_node(f'{node.get_name()}_actuator_commands', namespace=node.get_namespace(),
                                       context=node.context, start_parameter_services=False)
        self.sub = self.inbox.create_subscription(Float64MultiArray, contract.ACTUATOR_COMMANDS.name,
                                                  lambda raw: None, profile(contract.ACTUATOR_COMMANDS, depth=1),
                                                  raw=True)
        self.applied_pub = node.create_publisher(Float64MultiArray, contract.ACTUATOR_APPLIED.name,
                                                 profile(contract.ACTUATOR_APPLIED))
        self.restart()

    def restart(self) -> None:
        """No force on the node's (new) run until a command comes."""
        self.command = self.node.model.actuator_forces   # as last accepted, saturated
        self.forces = None                       # as last applied from a command (None: never)
        self.start = 0                           # intervals at which the command took effect
        self.lapsed = False

    def _latest(self) -> bytes | None:
        """The latest command that arrived since the last look (raw CDR), None if none."""
        latest = None
        with self.sub.handle:
            while (taken := self.sub.handle.take_message(Float64MultiArray, True)) is not None:
                latest = taken[0]
                self.received += 1
        return latest

    def _warn(self, kind: str, text: str) -> None:
        """One line per ``kind`` of refusal per :data:`WARN_PERIOD_S`, with the count it stands for."""
        now = time.monotonic()
        last, count = self.warned.get(kind, (-math.inf, 0))
        if now - last < WARN_PERIOD_S:
            self.warned[kind] = (last, count + 1)
            return
        more = f' ({count} more like it in the last {WARN_PERIOD_S:g} s)' if count else ''
        self.node.get_logger().warning(text + more)
        self.warned[kind] = (now, 0)

    def values(self) -> dict[str, str]:
        """The counts as /diagnostics key-value pairs."""
        return {f'actuator_commands.{name}': str(getattr(self, name))
                for name in ('looks', 'received', 'decoded', 'refused')}

    def _take(self, raw: bytes) -> None:
        self.decoded += 1
        data = [float(v) for v in deserialize_message(raw, Float64MultiArray).data]
        try:
            self.command = self.node.model.set_actuator_forces(data)
        except ActuatorCommandError as err:
            self.refused += 1
            kind = 'length' if len(data) != len(self.node.model.actuators) else 'value'
            self._warn(kind, f'{contract.ACTUATOR_COMMANDS.name}: {err}; ignored (the forces before it go on)')
            return
        self.start, self.lapsed = self.node.model.intervals, False
        self._apply(self.command)

    def _apply(self, forces: np.ndarray) -> None:
        model = self.node.model
        if self.forces is not None and np.array_equal(forces, self.forces):
            return
        self.forces = model.set_actuator_forces(forces)
        msg = Float64MultiArray(data=doubles(np.concatenate([[model.intervals], self.forces])))
        self.applied_pub.publish(msg)
        counts = self.node.publishing.published
        counts[self.applied_pub.topic_name] = counts.get(self.applied_pub.topic_name, 0) + 1

    def _decay_block(self, dt: float) -> int:
        return max(1, round(self.decay / (10.0 * dt)))

    def prepare(self, left: int) -> int:
        """Apply what acts from the next step; the steps (at most ``left``) until it may change."""
        self.looks += 1
        raw = self._latest()
        if raw is not None:
            self._take(raw)
        if self.forces is None or not self.timeout or not self.forces.any():
            return left
        dt = self.node.config['solver.dt']
        lapse = self.start + round(self.timeout / dt)        # first interval of the decay
        now = self.node.model.intervals
        if now < lapse:
            return min(left, lapse - now)
        if not self.lapsed:
            self.lapsed = True
            self.node.get_logger().warning(
                f'vehicle/actuator_commands: no command for actuator.timeout={self.timeout:g} s of simulated '
                f'time: the forces decay to zero (time constant actuator.decay_time={self.decay:g} s)')
        block = self._decay_block(dt)
        k = (now - lapse) // block
        elapsed = k * block * dt
        factor = math.exp(-elapsed / self.decay) if elapsed < DECAY_SPAN * self.decay else 0.0
        self._apply(self.command * factor)
        return min(left, block - (now - lapse) % block) if factor else left


def replay(model, applied: list[tuple[int, np.ndarray]], n_steps: int):
    """Run ``model`` for ``n_steps`` intervals applying a recorded ``vehicle/actuator_applied``
    history (intervals at which each took effect, forces): the batches of the run, joined."""
    from rail_mem_sim.model.stepping.records import StepBatch
    batches, events = [], sorted(applied, key=lambda e: e[0])
    for at, forces in events + [(n_steps, None)]:
        if at > model.intervals:
            batches.append(model.advance(at - model.intervals))
        if forces is not None:
            model.set_actuator_forces(np.asarray(forces, dtype=float))
    return StepBatch.joined(batches)
