"""param_node: drives sim_node's parameters at run time from a schedule.

A schedule (YAML, see config/schedules/) is either

* ``cases``: a list of parameter sets; each is applied, sim_node is reset and the run is
  followed to its end (``grid: NAME`` expands a study grid from config/NAME.yaml into cases,
  exactly as ``rail-mem-study`` runs it), or
* ``steps``: timed changes within one run, each ``at_time`` (s of simulation time in the run)
  or ``at_distance`` (m of travel), with the parameters to ``set``. They are handed to sim_node
  before the run starts (its timed-change service, see :mod:`.sim_parameters`), which applies
  each at the first solver step at or after its time or distance: where a step lands does not
  depend on how fast this node answers, nor on the machine's load. (With ``reset_first:
  false`` they are handed over to the run under way: one whose time it has passed applies at
  once.) Stopping param_node stops the schedule: sim_node drops the steps it still holds.

Changes go through sim_node's parameter callbacks (cases and ``initial`` through its standard
parameter services, steps through its timed-change service), so sim_node validates them; a
value is sent with the type of its schema parameter (``vehicle.speed: 70`` as 70.0). A refused
value (or a bad option or schedule) ends param_node with exit code 2 and the reason. sim_node never appearing ends it
with exit code 3, a run that does not end in time with 4, and a run that ends before a step's
time or distance (the step not applied) with 5.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from typing import Any, Callable

import rclpy
from rclpy.node import Node
from rcl_interfaces.srv import SetParametersAtomically
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.utilities import remove_ros_args
from std_srvs.srv import SetBool, Trigger

from rail_mem_sim.model.params import ConfigError
from rail_mem_sim.cases.schedules import Schedule, Step, load_schedule, mixed_order_problem, reset_only
from rail_mem_sim.nodes.ros_params import schema_value
from rail_mem_sim.nodes.sim_parameters import AT_DISTANCE, AT_TIME, DROPPED, NOT_REACHED, TIMED_CHANGE_SERVICE
from rail_mem_sim.nodes.spinning import run_node
from rail_mem_sim_msgs.msg import SimStatus

EXIT_REFUSED, EXIT_NO_SIM, EXIT_TIMEOUT, EXIT_NOT_APPLIED = 2, 3, 4, 5
#: Stopped by Ctrl-C or SIGTERM before the schedule was done (the shell's code for SIGINT).
EXIT_INTERRUPTED = 130


class ScheduleError(RuntimeError):
    """The schedule cannot go on; ``code`` is the process exit code."""

    def __init__(self, message: str, code: int) -> None:
        super().__init__(message)
        self.code = code


class ParamNode(Node):
    """Applies a schedule to sim_node through its parameter and reset/pause services."""

    def __init__(self, schedule: Schedule, target: str, wait_s: float, run_timeout_s: float) -> None:
        super().__init__('param_node')
        self.schedule, self.target = schedule, target
        self.wait_s, self.run_timeout_s = wait_s, run_timeout_s
        self.params = AsyncParameterClient(self, target)
        self.reset_client = self.create_client(Trigger, 'sim/reset')
        self.pause_client = self.create_client(SetBool, 'sim/pause')
        self.timed_client = self.create_client(SetParametersAtomically, TIMED_CHANGE_SERVICE)
        self.status: SimStatus | None = None
        self.create_subscription(SimStatus, 'sim/status', self._on_status,
                                 QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE))

    def _on_status(self, msg: SimStatus) -> None:
        self.status = msg

    # --- waiting helpers ---------------------------------------------------------------------
    def _spin_until(self, done: Callable[[], bool], timeout_s: float, what: str, code: int) -> None:
        deadline = time.monotonic() + timeout_s
        while not done():
            if time.monotonic() > deadline:
                raise ScheduleError(f'timed out after {timeout_s:g} s waiting for {what}', code)
            rclpy.spin_once(self, timeout_sec=0.05)

    def _call(self, future, what: str):
        self._spin_until(future.done, self.wait_s, what, EXIT_NO_SIM)
        return future.result()

    def wait_for_sim(self) -> None:
        """Block until sim_node's services and status topic are up."""
        self.get_logger().info(f'waiting up to {self.wait_s:g} s for {self.target}')
        def ready() -> bool:
            return (self.params.services_are_ready() and self.reset_client.service_is_ready()
                    and self.pause_client.service_is_ready() and self.timed_client.service_is_ready()
                    and self.status is not None)
        try:
            self._spin_until(ready, self.wait_s, f'{self.target} (is it running, same ROS_DOMAIN_ID?)',
                             EXIT_NO_SIM)
        except ScheduleError as err:
            raise ScheduleError(f'{self.target} never appeared: {err}', EXIT_NO_SIM) from None

    # --- actions -----------------------------------------------------------------------------
    def set_parameters(self, values: dict[str, Any], quiet: bool = False) -> None:
        """Set parameters atomically on sim_node; a refusal ends the schedule."""
        params = [Parameter(name, value=schema_value(name, value)) for name, value in values.items()]
        result = self._call(self.params.set_parameters_atomically(params), 'set_parameters')
        outcome = result.result
        if not outcome.successful:
            raise ScheduleError(f'{self.target} refused {values}: {outcome.reason}', EXIT_REFUSED)
        if not quiet:
            self.get_logger().info('set ' + ', '.join(f'{k}={v}' for k, v in values.items()))

    def reset_and_run(self, before_running: Callable[[], None] = lambda: None) -> int:
        """Reset sim_node, make sure it runs, and return the new run id; ``before_running`` is
        called between the reset and the resume."""
        before = self.status.run_id
        response = self._call(self.reset_client.call_async(Trigger.Request()), 'sim/reset')
        if not response.success:
            raise ScheduleError(f'sim/reset failed: {response.message}', EXIT_REFUSED)
        before_running()
        self._call(self.pause_client.call_async(SetBool.Request(data=False)), 'sim/pause')
        self._spin_until(lambda: self.status.run_id > before, self.wait_s,
                         'the new run to start', EXIT_TIMEOUT)
        return self.status.run_id

    def wait_finished(self, run_id: int) -> SimStatus:
        """Follow run ``run_id`` to its end; a numerical failure ends the schedule."""
        def done() -> bool:
            status = self.status
            if status.run_id == run_id and status.last_error:
                raise ScheduleError(f'run {run_id} failed in sim_node: {status.last_error}', EXIT_REFUSED)
            if status.run_id == run_id and status.target_distance == 0.0:
                raise ScheduleError(f'run {run_id} is endless (solver.distance = 0) and never finishes: '
                                    'give the schedule a solver.distance > 0 m (initial or set), or '
                                    'until_finished: false', EXIT_REFUSED)
            return status.run_id == run_id and status.finished
        self._spin_until(done, self.run_timeout_s, f'run {run_id} to finish', EXIT_TIMEOUT)
        return self.status

    # --- schedules ---------------------------------------------------------------------------
    def check_fixed(self) -> None:
        """The schedule's discretisation must be sim_node's (it is read-only there)."""
        if not self.schedule.fixed:
            return
        names = list(self.schedule.fixed)
        reply = self._call(self.params.get_parameters(names), 'get_parameters')
        for name, value in zip(names, reply.values):
            actual = parameter_value_to_python(value)
            if actual != self.schedule.fixed[name]:
                raise ScheduleError(f'{self.target} runs with {name}={actual}, the schedule needs '
                                    f'{self.schedule.fixed[name]} (read-only: restart sim_node with it)',
                                    EXIT_REFUSED)

    def run_cases(self) -> None:
        self.check_fixed()
        cases = self.schedule.cases
        previous: dict[str, Any] = {}
        for index, case in enumerate(cases, start=1):
            started = time.monotonic()
            changed = {k: v for k, v in case.values.items() if previous.get(k, object()) != v}
            shown = changed if previous else case.label
            self.get_logger().info(f'case {index}/{len(cases)}: set '
                                   + ', '.join(f'{k}={v}' for k, v in shown.items()))
            self.set_parameters(case.values, quiet=True)
            previous = case.values
            run_id = self.reset_and_run()
            status = self.wait_finished(run_id)
            label = ', '.join(f'{k}={v}' for k, v in case.label.items())
            print(f'[param_node] case {index}/{len(cases)} done ({label}): run {run_id}, '
                  f'{status.distance:.1f} m in {time.monotonic() - started:.1f} s', file=sys.stderr)

    def check_order(self) -> None:
        """Steps of both kinds (time, distance) in time order at the run's speeds."""
        reply = self._call(self.params.get_parameters(['vehicle.speed']), 'get_parameters')
        problem = mixed_order_problem(self.schedule.steps, float(parameter_value_to_python(reply.values[0])))
        if problem:
            raise ScheduleError(f'schedule {self.schedule.name}: {problem}', EXIT_REFUSED)

    def run_steps(self) -> None:
        self.check_order()
        steps, replies = self.schedule.steps, []
        def hand_over() -> None:
            replies.extend(self._hand_over(step) for step in steps)
            # answered at once, after the steps before it on the same service: they are held now
            self._call(self.timed_client.call_async(SetParametersAtomically.Request()), TIMED_CHANGE_SERVICE)
            if self._refusal(replies) is not None:
                self._raise_refusal(steps, replies)     # before the run goes on
        if self.schedule.reset_first:
            # paused while the steps are handed over, so that none can come too late for its trigger
            self._call(self.pause_client.call_async(SetBool.Request(data=True)), 'sim/pause')
            run_id = self.reset_and_run(hand_over)
        else:
            run_id = self.status.run_id
            hand_over()
        total, missed = len(steps), []
        for index, (step, reply) in enumerate(zip(steps, replies), start=1):
            self._spin_until(lambda: reply.done() or self._refusal(replies) is not None,
                             self.run_timeout_s, f'step {index} ({step.when()})', EXIT_TIMEOUT)
            outcome = reply.result().result if reply.done() else None
            if outcome is None or not (outcome.successful or outcome.reason.startswith(NOT_REACHED)):
                self._raise_refusal(steps, replies)
            if not outcome.successful:
                missed.append(index)
                self.get_logger().warning(f'step {index}/{total} at {step.when()} not applied: '
                                          f'{outcome.reason.removeprefix(NOT_REACHED + ": ")}')
                continue
            self.get_logger().info('set ' + ', '.join(f'{k}={v}' for k, v in step.values.items()))
            later = reset_only(step.values)
            print(f'[param_node] step {index}/{total} at {step.when()} applied' + (
                f'; {", ".join(later)} take(s) effect only at the next reset, not in this run'
                if later else ''), file=sys.stderr)
        if missed:
            raise ScheduleError(f'{len(missed)} of {total} steps not applied (step '
                                f'{", ".join(map(str, missed))}): the run ended before them', EXIT_NOT_APPLIED)
        if self.schedule.until_finished:
            self.wait_finished(run_id)

    def _hand_over(self, step: Step):
        """Send ``step`` to sim_node, which applies it at its trigger; the future of the reply."""
        trigger = (Parameter(AT_TIME, value=float(step.at_time)) if step.at_time is not None
                   else Parameter(AT_DISTANCE, value=float(step.at_distance)))
        params = [Parameter(name, value=schema_value(name, value)) for name, value in step.values.items()]
        return self.timed_client.call_async(SetParametersAtomically.Request(
            parameters=[p.to_parameter_msg() for p in (trigger, *params)]))

    def _raise_refusal(self, steps: list[Step], replies: list) -> None:
        """End the schedule with the refusal of a step; when a step was only dropped for it,
        the refused one's reply may still be on its way."""
        self._spin_until(lambda: self._refusal(replies) is not None, self.wait_s,
                         'the reason of a refusal', EXIT_NO_SIM)
        refused = self._refusal(replies)
        raise ScheduleError(f'{self.target} refused {steps[refused].values}: '
                            f'{replies[refused].result().result.reason}', EXIT_REFUSED)

    @staticmethod
    def _refusal(replies) -> int | None:
        """Index of the step sim_node refused (not dropped for another's refusal), if any."""
        for index, reply in enumerate(replies):
            if reply.done():
                outcome = reply.result().result
                if not (outcome.successful or outcome.reason.startswith((NOT_REACHED, DROPPED))):
                    return index
        return None

    def run(self) -> None:
        self.wait_for_sim()
        if self.schedule.initial:
            self.set_parameters(self.schedule.initial)
        if self.schedule.cases:
            self.run_cases()
        else:
            self.run_steps()
        print(f'[param_node] schedule {self.schedule.name} done', file=sys.stderr)


def _parse(argv: list[str]) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog='param_node', description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument('--schedule', required=True,
                        help='schedule name in config/schedules (e.g. table5) or a YAML file path')
    parser.add_argument('--target', default='sim_node', help='name of the simulator node (default sim_node)')
    parser.add_argument('--wait', type=float, default=30.0,
                        help='seconds to wait for sim_node and for each service reply, > 0 '
                             '(default 30)')
    parser.add_argument('--run-timeout', type=float, default=600.0,
                        help='seconds a single run may take before giving up, > 0 (default 600)')
    return parser.parse_args(argv)


def _option_problem(options: argparse.Namespace) -> str | None:
    for flag, value in (('--wait', options.wait), ('--run-timeout', options.run_timeout)):
        if not (math.isfinite(value) and value > 0.0):
            return f'{flag} {value:g}: give a finite number of seconds > 0'
    return None


def _run_schedule(node: ParamNode) -> int:
    """The schedule to its end; 0 or the ScheduleError's code."""
    try:
        node.run()
    except ScheduleError as err:
        node.get_logger().error(str(err))
        return err.code
    return 0


def main(args=None) -> int:
    """Entry point of ``param_node``; the exit code (see the module docstring)."""
    argv = remove_ros_args(sys.argv if args is None else args)[1:]
    options = _parse(argv)
    problem = _option_problem(options)
    if problem:
        print(f'param_node: {problem}', file=sys.stderr)
        return EXIT_REFUSED
    try:
        schedule = load_schedule(options.schedule)
    except (OSError, ConfigError, ValueError) as err:
        print(f'param_node: {err}', file=sys.stderr)
        return EXIT_REFUSED
    return run_node(lambda: ParamNode(schedule, options.target, options.wait, options.run_timeout),
                    args, work=_run_schedule, interrupted=EXIT_INTERRUPTED)


if __name__ == '__main__':
    sys.exit(main())
