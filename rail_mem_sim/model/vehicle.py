"""Three-mass sprung vehicle (car body, bogie, wheelset) moving with the contact point.

Displacements positive down. Secondary suspension ``k_s, c_s`` between car body and bogie,
primary ``k_p, c_p`` between bogie and wheelset; the contact force ``F`` acts upward on the
wheelset. (The moving-force model has no vehicle: a constant force ``W`` on the rail.)
"""
from __future__ import annotations

import numpy as np

from .kernel import VehicleState
from .newmark import NewmarkConstants

CAR, BOGIE, WHEELSET = 0, 1, 2


def _chain(upper: float, lower: float) -> np.ndarray:
    """Matrix of two springs (or dampers) in a column: car body - bogie - wheelset."""
    return np.array([[upper, -upper, 0.0],
                     [-upper, upper + lower, -lower],
                     [0.0, -lower, lower]])


class SprungVehicle:
    """Linear three-DOF vehicle advanced by the same Newmark rule as the track.

    Within a step the new displacements are affine in the contact force,
    ``y = y_free + F * response``, and so is the new scaled history ``[P; Q]``: one 7x6
    product per step gives the wheelset's free displacement and the next history (done by
    the compiled step, :func:`~.kernel.advance`).
    """

    def __init__(self, cfg: dict, newmark: NewmarkConstants):
        m = np.array([cfg["vehicle.car_body_mass"], cfg["vehicle.bogie_mass"],
                      cfg["vehicle.wheelset_mass"]])
        self.masses, self.gravity, self.newmark = m, cfg["gravity"], newmark
        self.stiffness = _chain(cfg["vehicle.secondary_stiffness"], cfg["vehicle.primary_stiffness"])
        self.damping = _chain(cfg["vehicle.secondary_damping"], cfg["vehicle.primary_damping"])
        inv = np.linalg.inv(self.stiffness + newmark.c_v * self.damping + newmark.c_a * np.diag(m))
        free = np.hstack([newmark.mass_scale * inv * m[None, :], newmark.damping_scale * inv @ self.damping])
        gravity_free = inv @ (m * self.gravity)
        self.response = inv @ np.array([0.0, 0.0, -1.0])      # displacement per newton of F
        pick_p, pick_q = np.eye(6)[:3], np.eye(6)[3:]
        to_q = free - pick_q
        # rows 0-5: next [P; Q] without the constant and force terms; row 6: free wheelset
        self._map = np.vstack([to_q - pick_p, to_q, free[WHEELSET]])
        self._constant = np.concatenate([gravity_free, gravity_free])
        self._per_newton = np.concatenate([self.response, self.response])
        self._wheelset_free_constant = gravity_free[WHEELSET]
        self.history = np.zeros(6)
        self._previous = np.zeros(6)

    @property
    def static_load(self) -> float:
        """Static wheel load W = (m_c + m_b + m_w) g  (N)."""
        return float(self.masses.sum() * self.gravity)

    def set_static(self, wheelset_displacement: float) -> None:
        """Static equilibrium on a wheelset displacement, at rest (contact force W)."""
        (mc, mb, _), g = self.masses, self.gravity
        bogie = wheelset_displacement + (mc + mb) * g / self.stiffness[2, 2]
        car = bogie + mc * g / self.stiffness[0, 0]
        y = np.array([car, bogie, wheelset_displacement])
        big_p, big_q = self.newmark.history(y, np.zeros(3), np.zeros(3))
        self.history = np.concatenate([big_p, big_q])
        self._previous = np.concatenate([big_p, y - big_q])   # so that displacement == y

    def kernel_state(self) -> VehicleState:
        """The step map and history for the compiled step, sharing this vehicle's arrays
        (the kernel advances the history in place; call again after :meth:`set_static`)."""
        return VehicleState(self._map, self._constant, self._per_newton, self.history,
                            self._previous, np.array([self._wheelset_free_constant,
                                                      self.response[WHEELSET]]))

    @property
    def displacement(self) -> np.ndarray:
        """Car body, bogie, wheelset displacements (m, down +): ``y = Q' + Q``."""
        return self.history[3:] + self._previous[3:]

    def state(self) -> dict:
        """Displacement, velocity and acceleration of car body, bogie and wheelset (SI)."""
        y = self.displacement
        v, a = self.newmark.rates(y, self.history[:3], self.history[3:])
        return {"displacement": y, "velocity": v, "acceleration": a}
