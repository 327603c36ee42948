"""sim_node: steps the MEM track and vehicle model at a fixed rate and publishes its state.

Topics (sign convention of rail_mem_sim_msgs: displacements positive downward):
``rail/deflection``, ``vehicle/state``, ``contact/state`` (every Newmark step of the tick),
``contact/jumping`` (true while the wheel is off the rail), ``sim/status``, ``sim/run_info``
(transient local), ``/clock`` (unless ``publish_clock`` is false) and, on a sleeper track,
``track/supports`` (every rail seat in the mesh, once per tick); of standard types
``contact/wrench`` (geometry_msgs/WrenchStamped, one per wheel), ``vehicle/joint_states``
(sensor_msgs/JointState: every vehicle DOF by name, as ``vehicle/state``), ``sim/markers``
(visualization_msgs/MarkerArray, 10 Hz) and ``/diagnostics`` (1 Hz). Services: the ROS 2
simulation_interfaces standard under ``sim/`` (see :mod:`.sim_control`), the shortcuts
``sim/reset`` (std_srvs/Trigger) and ``sim/pause`` (std_srvs/SetBool), and
``sim/set_parameters_at`` (rcl_interfaces/SetParametersAtomically): a change held until a time or
distance of the run and applied at the first solver step at or after it (see
:mod:`.sim_parameters`; param_node's steps). Every model parameter is
a ROS parameter under its schema name; ``solver.distance`` is 0 (an endless run) unless set.

It warns when it falls behind the requested real-time factor (``behind`` in sim/status), when
another node publishes /clock, and when another node has its fully-qualified name. A parameter
it does not have (``-p vehicle.sped:=70``, or in a params file) stops it at start with the
closest name; a bad value set at run time is refused and the run goes on.
"""
from __future__ import annotations

import sys
import time
import warnings
from typing import Any, Sequence

import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rcl_interfaces.srv import SetParametersAtomically
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from simulation_interfaces.msg import SimulationState
from std_msgs.msg import Bool
from std_srvs.srv import SetBool, Trigger
from visualization_msgs.msg import MarkerArray

from rail_mem_sim import contract
from rail_mem_sim.model.params import (SCHEMA, ConfigError, ConfigWarning, defaults,
                                      load_config)
from rail_mem_sim.model.solver import TrackVehicleModel
from rail_mem_sim.nodes import sim_messages as messages
from rail_mem_sim.nodes import standard_topics
from rail_mem_sim.nodes.graph_watch import GraphWatch
from rail_mem_sim.nodes.pacing import StepPacer, measured_step_cost
from rail_mem_sim.nodes.interfaces import profile
from rail_mem_sim.nodes.sim_control import SimulationControl
from rail_mem_sim.nodes.ros_params import (declare_lenient, declare_model_parameters, integers_as_floats,
                                           model_values, params_file_problem, params_files, pin,
                                           unknown_parameter_problem)
from rail_mem_sim.nodes.sim_parameters import (NODE_DISTANCE, NODE_PARAMETERS, NOT_REACHED,
                                              TIMED_CHANGE_SERVICE, check_finite_run)
from rail_mem_sim.nodes.held_changes import HeldChanges
from rail_mem_sim.nodes.spinning import StartupError, run_node
from rail_mem_sim.progress import said_once
from rail_mem_sim_msgs.msg import ContactState, RailDeflection, RunInfo, SimStatus, TrackSupports, VehicleState

#: Seconds between looks at the ROS graph for other /clock publishers and namesakes.
GRAPH_CHECK_PERIOD_S = 1.0
#: Steps taken per model call when stepping on request (StepSimulation), each published.
STEP_CHUNK = 2000
class SimNode(Node):
    """The simulator: parameters in, model steps, messages out."""

    def __init__(self, params_files: Sequence[str] = ()) -> None:
        """``params_files``: the --params-file arguments, each of which must apply to this node."""
        super().__init__('sim_node')
        if self.get_parameter('use_sim_time').value:
            # its timers would run on the clock that only they advance: nothing would ever happen
            raise StartupError('sim_node: use_sim_time:=true is not allowed: sim_node is the source '
                               'of the simulation clock (/clock) and runs on wall time; allowed '
                               'use_sim_time:=false (the default)')
        self._config_warnings_said: set[str] = set()
        self.config = self._validated_startup_config(params_files)
        self.rate_hz = float(self.get_parameter('rate_hz').value)
        self.run_id, self.revision, self.clock_offset = 0, 0, 0.0
        self.paused = bool(self.get_parameter('start_paused').value)
        self.stopped = False      # simulation_interfaces' STOPPED: paused at a fresh start
        self.last_error = ''
        self.wheel_off_rail = False
        with self._config_warnings_logged():
            self.model = TrackVehicleModel(self.config)
        self.pacer = StepPacer(self.config['solver.dt'], self.rate_hz,
                               self.get_parameter('real_time_factor').value)
        self._measure_step_cost()
        self._accepted = None     # a parameter change validated, to be applied
        self.held = HeldChanges(self)   # timed changes, held until their triggers
        self._make_interfaces()
        self.graph = GraphWatch(self, publishes_clock=self.pub_clock is not None)
        self.add_pre_set_parameters_callback(self._as_declared_types)
        self.add_on_set_parameters_callback(self._validate_change)
        self.add_post_set_parameters_callback(self._apply_change)
        self._publish_run_info('start')
        self.get_logger().info(
            f'MEM model ready: {self.model.rail.elements} elements over {self.model.rail.length:g} m, '
            f'{self.model.wheel_count} wheel(s), dt {self.config["solver.dt"]} s, '
            f'speed {self.config["vehicle.speed"]} m/s, {self.rate_hz:g} Hz, '
            f'real-time factor {self.pacer.rtf:g}' + (' (paused)' if self.paused else ''))

    # --- set-up ----------------------------------------------------------------------------
    def _validated_startup_config(self, params_files: Sequence[str]) -> dict[str, Any]:
        """Node parameters, then the model configuration: config_file (or the defaults), then ROS
        parameter overrides. A bad value is a start-up error the user must fix: say what and stop."""
        try:
            for path in params_files:
                problem = params_file_problem(path, self.get_fully_qualified_name())
                if problem:
                    raise ConfigError(problem)
            for name, (default, descriptor) in NODE_PARAMETERS.items():
                pin(self, descriptor, declare_lenient(self, name, default))
            config_file = self.get_parameter('config_file').value
            base = load_config(config_file) if config_file else {**defaults(), 'solver.distance': NODE_DISTANCE}
            with self._config_warnings_logged():
                config = declare_model_parameters(self, base)
                check_finite_run(config)
            problem = unknown_parameter_problem(self, NODE_PARAMETERS, params_files)
            if problem:
                raise ConfigError(problem)
            return config
        except (ConfigError, OSError) as err:
            raise StartupError(f'sim_node: invalid configuration: {err}') from None

    def _config_warnings_logged(self):
        """ConfigWarnings of the block go to the node's logger, each once per configuration
        (not to stderr in Python's warning format)."""
        return said_once(ConfigWarning, self._log_config_warning, self._config_warnings_said)

    def _log_config_warning(self, text: str) -> None:
        self.get_logger().warning(f'configuration: {text}')

    def _make_interfaces(self) -> None:
        def publisher(msg_class, topic: contract.Topic):
            return self.create_publisher(msg_class, topic.name, profile(topic))
        self.pub_deflection = publisher(RailDeflection, contract.RAIL_DEFLECTION)
        self.pub_vehicle = publisher(VehicleState, contract.VEHICLE_STATE)
        self.pub_joints = publisher(JointState, contract.JOINT_STATES)
        self.pub_contact = publisher(ContactState, contract.CONTACT_STATE)
        self.pub_jumping = publisher(Bool, contract.CONTACT_JUMPING)
        self.pub_status = publisher(SimStatus, contract.SIM_STATUS)
        self.pub_run_info = publisher(RunInfo, contract.RUN_INFO)
        self.pub_clock = publisher(Clock, contract.CLOCK) if self.get_parameter('publish_clock').value else None
        # Always offered (a recorder matches it), published on a sleeper track only.
        self.pub_supports = publisher(TrackSupports, contract.TRACK_SUPPORTS)
        self.streams = tuple(pub for pub in (self.pub_deflection, self.pub_vehicle, self.pub_joints, self.pub_contact,
                                             self.pub_jumping, self.pub_status, self.pub_run_info,
                                             self.pub_clock) if pub is not None)
        self.published = {pub.topic_name: 0 for pub in self.streams}
        self.pub_markers = publisher(MarkerArray, contract.MARKERS)
        self.pub_diagnostics = publisher(DiagnosticArray, contract.DIAGNOSTICS)
        self._make_wrench_publishers()
        self.create_service(Trigger, contract.RESET_SERVICE, self._on_reset)
        self.create_service(SetBool, contract.PAUSE_SERVICE, self._on_pause)
        # Its reply waits for the change's trigger: a group of its own, so that the timer and
        # the other services run meanwhile.
        self.create_service(SetParametersAtomically, TIMED_CHANGE_SERVICE, self.held.on_request,
                            callback_group=ReentrantCallbackGroup())
        self.control = SimulationControl(self, self, self.config['solver.dt'])
        self.timer = self.create_timer(1.0 / self.rate_hz, self._on_tick)
        self.graph_timer = self.create_timer(GRAPH_CHECK_PERIOD_S, self._on_graph_check)
        self.markers_timer = self.create_timer(contract.MARKERS_PERIOD_S, self._on_markers)
        self.diagnostics_timer = self.create_timer(contract.DIAGNOSTICS_PERIOD_S, self._on_diagnostics)

    def _make_wrench_publishers(self) -> None:
        """One WrenchStamped publisher per wheel of the current model (kept across resets that
        keep the wheel count; a new count gets new topics)."""
        count = int(getattr(self.model, 'wheel_count', 1))
        old = getattr(self, 'pub_wrenches', ())
        if len(old) == count:
            return
        for pub in old:
            self.destroy_publisher(pub)
        self.pub_wrenches = tuple(
            self.create_publisher(WrenchStamped, topic.name, profile(topic))
            for topic in (contract.wrench_topic(i, count) for i in range(count)))

    # --- parameters --------------------------------------------------------------------------
    def _as_declared_types(self, params):
        return integers_as_floats(self, params)

    def _validate_change(self, params) -> SetParametersResult:
        """The new configuration, validated once, and handed to the running model here: this is
        the last check before rclpy sets the values, so a refusal leaves both unchanged. Any
        error of a bad value is a refusal; the run goes on."""
        self._accepted = None
        changes = {k: v for k, v in model_values(params).items() if v != self.config[k]}
        if not changes:
            return SetParametersResult(successful=True)
        try:
            said: list[str] = []
            with said_once(ConfigWarning, said.append):     # said once it is applied
                candidate = self.config.updated(changes)
            if not self.model.finished:
                self.model.reconfigure(candidate)
        except ConfigError as err:
            return SetParametersResult(successful=False, reason=str(err))
        except Exception as err:   # noqa: BLE001 - no value may take the simulator down
            return SetParametersResult(successful=False, reason=f'{", ".join(changes)}: {type(err).__name__}: {err}')
        self._accepted = (changes, candidate, said)
        return SetParametersResult(successful=True)

    def _apply_change(self, params) -> None:
        for p in params:
            if p.name == 'real_time_factor':
                self.pacer.rtf = float(p.value)
                self.pacer.restart(time.monotonic(), self.model.intervals)
        accepted, self._accepted = self._accepted, None
        if accepted is None:
            return
        changes, self.config, said = accepted
        self._config_warnings_said = set()     # a new configuration: its warnings are news
        with self._config_warnings_logged():
            for text in said:
                warnings.warn(text, ConfigWarning, stacklevel=1)
        applied, pending = [], []
        for name, value in changes.items():
            # A finished run cannot change any more: the new value shapes the next run only.
            now = SCHEMA[name].runtime_mutable and not self.model.finished
            (applied if now else pending).append(f'{name}={value}')
        if applied:
            self.revision += 1
            self._publish_run_info('parameter change')
            self.get_logger().info('applied at once: ' + ', '.join(applied))
        if pending:
            self.get_logger().info('applies at the next reset: ' + ', '.join(pending))

    # --- services ----------------------------------------------------------------------------
    def _on_reset(self, request, response):
        problem = self._busy_stepping() or self.reset_run()
        response.success = not problem
        response.message = problem or f'run {self.run_id} started from the steady state'
        return response

    def _on_pause(self, request, response):
        target = SimulationState.STATE_PAUSED if request.data else SimulationState.STATE_PLAYING
        problem = '' if target == self.state else (self._busy_stepping() or self.set_state(target))
        response.success = not problem
        response.message = problem or ('paused' if self.paused else 'running')
        return response

    def _busy_stepping(self) -> str:
        return self.control.busy_reason() if self.control.stepping else ''

    # --- the simulator of simulation_interfaces (sim_control.Simulator) -------------------------
    @property
    def state(self) -> int:
        """simulation_interfaces' SimulationState of the run."""
        if self.stopped:
            return SimulationState.STATE_STOPPED
        return SimulationState.STATE_PAUSED if self.paused else SimulationState.STATE_PLAYING

    def set_state(self, state: int) -> str:
        """Play, pause or stop (pause at a fresh start); '' or why not."""
        if state == SimulationState.STATE_STOPPED:
            problem = self.reset_run()
            if not problem:
                self.paused = self.stopped = True
            return problem
        if state == SimulationState.STATE_PLAYING and self.last_error:
            return f'cannot resume after a numerical failure ({self.last_error}): reset first (sim/reset)'
        self.paused, self.stopped = state == SimulationState.STATE_PAUSED, False
        self.pacer.restart(time.monotonic(), self.model.intervals)
        self.get_logger().info('paused' if self.paused else 'running')
        return ''

    def step_paused(self, steps: int) -> tuple[int, str]:
        """Advance ``steps`` solver steps now (paused), publishing each; the steps taken and ''
        or why it stopped short."""
        done = 0
        while done < steps and not (self.model.finished or self.last_error):
            taken, compute_s = self._advance_applying(min(STEP_CHUNK, steps - done))
            if not taken:
                break
            self.pacer.note_cost(taken, compute_s)
            done += taken
        self.stopped = False
        self._publish_state()
        self._publish_status()
        if done < steps:
            return done, self.last_error or 'the run reached solver.distance: reset to go on'
        return done, ''

    def step_cost(self) -> float:
        return self.pacer.step_cost

    def _measure_step_cost(self) -> None:
        """Seed the pacer's cost per step from a copy of the model (the real one does not move),
        so that a first step request of a paused node is bounded by what this model costs."""
        self.pacer.step_cost = measured_step_cost(self.model)

    def reset_run(self) -> str:
        """A new run from the steady state at the current parameters; '' or why not."""
        try:
            with self._config_warnings_logged():
                check_finite_run(self.config)
                model = TrackVehicleModel(self.config)
        except ConfigError as err:
            return f'cannot reset: {err}'
        self.clock_offset += self.model.time
        self.held.drop(f'{NOT_REACHED}: run {self.run_id} was replaced by run {self.run_id + 1} '
                         '(a reset) before it')
        self.model = model
        self._measure_step_cost()
        self._make_wrench_publishers()
        self.stopped = False
        self.run_id += 1
        self.revision = 0
        self.last_error = ''
        self.wheel_off_rail = False
        self.pacer.restart(time.monotonic(), 0)
        self._publish_run_info('reset')
        self.get_logger().info(f'run {self.run_id} started from the steady state')
        return ''

    # --- the loop ----------------------------------------------------------------------------
    def _on_tick(self) -> None:
        self._unless_shutting_down(self._tick)

    def _on_graph_check(self) -> None:
        self._unless_shutting_down(self.graph.check)
        self._unless_shutting_down(self.held.check_clients)

    def _on_markers(self) -> None:
        self._unless_shutting_down(self._publish_markers)

    def _on_diagnostics(self) -> None:
        self._unless_shutting_down(self._publish_diagnostics)

    def _unless_shutting_down(self, work) -> None:
        try:
            work()
        except Exception:
            # SIGINT/SIGTERM shut the context down while a callback was at work: just stop.
            if self.context.ok():
                raise

    def _tick(self) -> None:
        self.control.run_job(1.0 / self.rate_hz)
        now = time.monotonic()
        running = not (self.paused or self.model.finished)
        steps, compute_s = 0, 0.0
        if running:
            n_steps = self.pacer.steps_due(now, self.model.intervals)
            if n_steps:
                steps, compute_s = self._advance_applying(n_steps)
        self.held.settle()
        self.pacer.record(now, self.clock_offset + self.model.time, steps, compute_s)
        if running and self.pacer.update_behind():
            self._report_pace()
        if running or self.get_parameter('publish_when_finished').value:
            self._publish_state()
        self._publish_status()

    def _report_pace(self) -> None:
        """Log a change of pace: falling behind the requested real-time factor, or keeping up."""
        achieved, requested = self.pacer.achieved_rtf(), self.pacer.rtf
        if self.pacer.behind:
            self.get_logger().warning(
                f'falling behind: real-time factor {achieved:.3g} achieved, {requested:g} requested '
                f'(over the last {self.pacer.window_s:g} s): the model cannot step faster here; request '
                f'at most real_time_factor:={achieved:.2g}, or 0 for as fast as possible')
        else:
            self.get_logger().info(f'keeping up again: real-time factor {achieved:.3g} achieved, '
                                   f'{requested:g} requested')

    def _advance_applying(self, n_steps: int) -> tuple[int, float]:
        """:meth:`_advance` by ``n_steps`` solver steps, applying each held change at the first
        step at or after its trigger: where a change lands depends on the run, not on the tick
        its request arrived in or how the ticks fell. The state at a change within the tick is
        published too (the tick publishes its end), so that the change shows where it is."""
        dt = self.config['solver.dt']
        start, taken, compute_s = self.model.intervals, 0, 0.0
        while True:
            applied = self.held.settle()
            left = n_steps - (self.model.intervals - start)
            if left <= 0 or self.model.finished:
                return taken, compute_s
            if applied:
                self._publish_state()
            if self.held:
                left = min(left, self.held.steps_before(dt))
            batch_taken, batch_s = self._advance(left)
            if not batch_taken:         # a numerical failure (it paused the run)
                return taken, compute_s
            taken, compute_s = taken + batch_taken, compute_s + batch_s

    def _advance(self, n_steps: int) -> tuple[int, float]:
        """Step the model; returns the steps taken and the seconds spent."""
        start = time.perf_counter()
        try:
            with np.errstate(all='raise'):
                batch = self.model.advance(n_steps)
            if not np.all(np.isfinite(batch.contact_force)):
                raise FloatingPointError('non-finite contact force')
        except (FloatingPointError, ArithmeticError, ValueError, np.linalg.LinAlgError) as err:
            self.paused = True
            self.last_error = f'numerical failure at s={self.model.position:.3f} m: {err}; paused'
            self.get_logger().error(self.last_error)
            return 0, 0.0
        compute_s = time.perf_counter() - start
        if len(batch.time):
            self._publish_contact(batch)
        return len(batch.time), compute_s

    # --- publishing --------------------------------------------------------------------------
    def _send(self, publisher, msg) -> None:
        publisher.publish(msg)
        self.published[publisher.topic_name] = self.published.get(publisher.topic_name, 0) + 1

    def publication_report(self) -> str:
        """Messages published per topic since start-up (what a lossless recording must hold)."""
        return 'sim_node published: ' + ', '.join(f'{t} {n}' for t, n in sorted(self.published.items()))

    def _now(self):
        """The header stamp: the simulation clock, monotonic across resets."""
        return messages.stamp(self.clock_offset + self.model.time)

    def _publish_contact(self, batch) -> None:
        msg = messages.contact_state(self._now(), self.run_id, self.model, batch)
        self.wheel_off_rail = messages.any_wheel_off(batch)
        self._send(self.pub_contact, msg)
        # The last step of the batch, at the same stamp, for every wheel.
        for pub, wrench in zip(self.pub_wrenches,
                               standard_topics.wrenches(msg.header.stamp, messages.last_wheel_forces(batch))):
            self._send(pub, wrench)

    def _publish_state(self) -> None:
        model, now = self.model, self._now()
        if self.pub_clock is not None:
            self._send(self.pub_clock, messages.clock(now))
        self._send(self.pub_deflection, messages.rail_deflection(now, self.run_id, model, self.config))
        self._send(self.pub_vehicle, messages.vehicle_state(now, self.run_id, model))
        self._send(self.pub_joints, messages.joint_states(now, model))
        if model.sleepers is not None:
            self._send(self.pub_supports, messages.track_supports(now, self.run_id, model))
        # true while any wheel is off the rail (at the last step taken)
        self._send(self.pub_jumping, Bool(data=self.wheel_off_rail or not model.in_contact))

    def _publish_status(self) -> None:
        self._send(self.pub_status, messages.sim_status(self._now(), self.run_id, self.model, self.config,
                                                        self.pacer, self.paused, self.last_error))

    def _publish_markers(self) -> None:
        self._send(self.pub_markers, standard_topics.markers(self._now(), standard_topics.scene_of(self.model)))

    def _publish_diagnostics(self) -> None:
        model = self.model
        state = {SimulationState.STATE_STOPPED: 'stopped', SimulationState.STATE_PAUSED: 'paused',
                 SimulationState.STATE_PLAYING: 'playing'}[self.state]
        health = standard_topics.Health(
            name=f'{self.get_fully_qualified_name().lstrip("/")}: simulation',
            state='finished' if model.finished else state,
            achieved_rtf=float(self.pacer.achieved_rtf()), requested_rtf=float(self.pacer.rtf),
            behind=self.pacer.behind and not (self.paused or model.finished),
            paused=self.paused, finished=bool(model.finished), last_error=self.last_error,
            sim_time=float(model.time), distance=float(model.position), step_count=int(model.steps))
        self._send(self.pub_diagnostics, standard_topics.diagnostics(self._now(), health))

    def _publish_run_info(self, reason: str) -> None:
        self._send(self.pub_run_info, messages.run_info(self._now(), self.run_id, self.revision, reason,
                                                        self.model, self.config))


def main(args=None) -> int:
    """Entry point of ``sim_node`` (``ros2 run rail_mem_sim sim_node``); the exit code."""
    if args is None and any(a in ('-h', '--help') for a in sys.argv[1:]):
        print(__doc__.strip() + '\n\nusage: sim_node [--ros-args --params-file FILE -p NAME:=VALUE ...]\n'
              f'Parameters: {", ".join(NODE_PARAMETERS)} and every model parameter of '
              'config/default.yaml (see `rail-mem-study run --help`).')
        return 0
    files = params_files(sys.argv if args is None else args)
    # Checked before rcl parses them, which would refuse a bad file with a stack of its own errors.
    problem = next(filter(None, map(params_file_problem, files)), None)
    if problem:
        print(f'sim_node: invalid configuration: {problem}', file=sys.stderr)
        return 2
    return run_node(lambda: SimNode(files), args, finish=_farewell, stop_between_callbacks=True)


def _farewell(node: SimNode) -> None:
    print(node.publication_report(), file=sys.stderr, flush=True)


if __name__ == '__main__':
    sys.exit(main())
