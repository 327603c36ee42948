"""How many solver steps a timer tick owes to keep a requested real-time factor (ROS-free)."""
from __future__ import annotations

from collections import deque


class StepPacer:
    """Turns wall-clock time into a number of fixed solver steps.

    With a real-time factor ``rtf > 0`` the simulated time follows ``rtf`` times the wall time
    elapsed since the last anchor; a backlog beyond ``max_lag_ticks`` ticks is dropped (and
    counted) instead of being caught up in one burst. With ``rtf == 0`` (as fast as possible) a
    tick runs as many steps as fit in ``busy_fraction`` of the tick period at the measured cost
    per step.
    """

    def __init__(self, dt: float, rate_hz: float, rtf: float, *, busy_fraction: float = 0.9,
                 max_lag_ticks: float = 5.0) -> None:
        self.dt, self.period = dt, 1.0 / rate_hz
        self.busy_fraction, self.max_lag_ticks = busy_fraction, max_lag_ticks
        self.rtf = rtf
        self.step_cost = 1e-4          # s per step, refined by record()
        self.dropped_steps = 0
        self._anchor_wall = None
        self._anchor_steps = 0
        self._history: deque[tuple[float, float]] = deque(maxlen=200)

    def anchor(self, wall: float, steps_done: int) -> None:
        """Pace from this moment on."""
        self._anchor_wall, self._anchor_steps = wall, steps_done

    def restart(self, wall: float, steps_done: int) -> None:
        """Pace afresh from this moment (resume, reset, change of rtf), forgetting the achieved
        rate measured before it."""
        self.anchor(wall, steps_done)
        self._history.clear()

    def steps_due(self, wall: float, steps_done: int) -> int:
        """Steps to take now, given the wall time and the steps taken since the anchor's run."""
        if self._anchor_wall is None:
            self.anchor(wall, steps_done)
        if self.rtf == 0.0:
            return max(1, int(self.busy_fraction * self.period / self.step_cost))
        owed = int((wall - self._anchor_wall) * self.rtf / self.dt + 1e-9) + self._anchor_steps - steps_done
        cap = int(self.max_lag_ticks * self.period * self.rtf / self.dt) + 1
        if owed > cap:
            self.dropped_steps += owed - cap
            self._anchor_steps += cap - owed
            owed = cap
        return max(owed, 0)

    def record(self, wall: float, sim_time: float, steps: int, compute_s: float) -> None:
        """Note a tick's outcome: refines the per-step cost and the achieved real-time factor."""
        if steps:
            self.step_cost = 0.8 * self.step_cost + 0.2 * compute_s / steps
        self._history.append((wall, sim_time))

    def achieved_rtf(self) -> float:
        """Simulated seconds per wall-clock second over the recent ticks (0 when unknown)."""
        if len(self._history) < 2:
            return 0.0
        (w0, s0), (w1, s1) = self._history[0], self._history[-1]
        return (s1 - s0) / (w1 - w0) if w1 > w0 else 0.0
