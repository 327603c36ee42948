"""The timed changes sim_node holds until their triggers (``sim/set_parameters_at``, the
service param_node's timed steps go through; the request, trigger and reasons are in
:mod:`.sim_parameters`).

A change is checked when it arrives, against the configuration as it will be after the changes
held before it, and applied by sim_node at the first solver step at or after its trigger,
through its parameter callbacks; the reply waits for that. A refusal drops every change held
after it (a sequence stops at its first refusal); a run that ends or is reset first, or a
scheduler that goes away, drops the rest as not reached.
"""
from __future__ import annotations

from collections import deque

from rcl_interfaces.msg import SetParametersResult
from rclpy.parameter import Parameter

from rail_mem_sim.model.params import ConfigError
from rail_mem_sim.nodes.ros_params import integers_as_floats, model_values
from rail_mem_sim.nodes.sim_parameters import DROPPED, NOT_REACHED, TIMED_CHANGE_SERVICE, TimedChange, timed_trigger


class HeldChanges:
    """The held changes of ``node`` (a SimNode: its model, configuration, run id and parameter
    services), in order of their triggers."""

    def __init__(self, node):
        self.node = node
        self.queue: deque[TimedChange] = deque()
        self._clients_seen = True

    def __bool__(self) -> bool:
        return bool(self.queue)

    async def on_request(self, request, response):
        """Hold a change until its trigger; the reply says how it went once it has been applied,
        refused or dropped. A request without parameters is answered at once (how many are
        held): the requests sent before it have been taken."""
        if not request.parameters:
            response.result = SetParametersResult(successful=True, reason=f'{len(self.queue)} held')
            return response
        try:
            trigger, at, values = timed_trigger([Parameter.from_parameter_msg(p) for p in request.parameters])
        except ValueError as err:
            response.result = self.refuse(str(err))
            return response
        change = TimedChange(trigger, at, values)
        problem = self.problem(change)
        if problem:
            response.result = self.refuse(problem)
            return response
        self.queue.append(change)
        response.result = await change.done
        return response

    def problem(self, change: TimedChange) -> str:
        """Why the change cannot apply at its trigger, as far as is known now ('' if it can): an
        unknown or read-only name, or a value the configuration after the changes held before
        it refuses (what the run's state allows is checked when it applies)."""
        node = self.node
        for p in change.values:
            if not node.has_parameter(p.name):
                return f'{p.name}: sim_node has no such parameter'
            if node.describe_parameter(p.name).read_only:
                return f'{p.name} is read-only: restart sim_node with it'
        config = node.config
        try:
            for held in (*self.queue, change):
                config = config.updated(model_values(integers_as_floats(node, held.values)))
        except ConfigError as err:
            return f'at {change.when()}: {err}'
        return ''

    def refuse(self, reason: str) -> SetParametersResult:
        """A refusal; a sequence of changes stops at its first, so every held change is dropped."""
        self.drop(f'{DROPPED}: a timed change was refused ({reason})')
        return SetParametersResult(successful=False, reason=reason)

    def drop(self, reason: str) -> None:
        """Answer every held change unsuccessful with ``reason`` and forget them."""
        while self.queue:
            self.queue.popleft().done.set_result(SetParametersResult(successful=False, reason=reason))

    def steps_before(self, dt: float) -> int:
        """Solver steps that take the run towards the first held trigger, never past it."""
        return self.queue[0].steps_before(self.node.model, dt)

    def settle(self) -> bool:
        """Apply the held changes that are due (True if one was); once the run is over, drop the rest."""
        if not self.queue:
            return False
        node, model = self.node, self.node.model
        if model.finished:
            self.drop(f'{NOT_REACHED}: run {node.run_id} finished at s={model.position:.1f} m, '
                      f't={model.time:.3f} s (solver.distance {node.config["solver.distance"]:g} m)')
            return False
        return self._apply_due()

    def _apply_due(self) -> bool:
        """Apply the held changes whose triggers the run has reached, in order, through the
        parameter callbacks (so the values are set, validated and logged as any others); True
        if one was."""
        applied = False
        while self.queue and self.queue[0].reached(self.node.model):
            change = self.queue.popleft()
            try:
                outcome = self.node.set_parameters_atomically(change.values)
            except Exception as err:   # noqa: BLE001 - rclpy's refusals (a wrong type) raise
                outcome = SetParametersResult(successful=False, reason=f'{type(err).__name__}: {err}')
            if outcome.successful:
                change.done.set_result(outcome)
                applied = True
            else:
                outcome.reason = f'at {change.when()}: {outcome.reason}'
                change.done.set_result(self.refuse(outcome.reason))
        return applied

    def check_clients(self) -> None:
        """Drop the held changes once no client of the service is left (param_node was stopped):
        a schedule stops with its scheduler. Two checks in a row, as the graph lags."""
        if not self.queue:
            self._clients_seen = True
            return
        seen = self.node.count_clients(TIMED_CHANGE_SERVICE) > 0
        if not (seen or self._clients_seen):
            self.drop(f'{NOT_REACHED}: no client of {TIMED_CHANGE_SERVICE} is left')
        self._clients_seen = seen
