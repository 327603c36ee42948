"""Three-mass sprung vehicle (car body, bogie, wheelset) moving with the contact point.

Displacements positive down. Secondary suspension ``k_s, c_s`` between car body and bogie,
primary ``k_p, c_p`` between bogie and wheelset; the contact force ``F`` acts upward on the
wheelset. The moving-force model has no vehicle: a constant force ``W`` on the rail.
"""
from __future__ import annotations

import numpy as np

from .newmark import NewmarkConstants

CAR, BOGIE, WHEELSET = 0, 1, 2


class SprungVehicle:
    """Linear three-DOF vehicle advanced by the same Newmark rule as the track.

    Within a step the new displacements are affine in the contact force:
    ``y = y_free + F * response`` with ``response`` the (constant) displacement per newton.
    """

    def __init__(self, cfg: dict, newmark: NewmarkConstants):
        m = np.array([cfg["vehicle.car_body_mass"], cfg["vehicle.bogie_mass"],
                      cfg["vehicle.wheelset_mass"]])
        ks, cs = cfg["vehicle.secondary_stiffness"], cfg["vehicle.secondary_damping"]
        kp, cp = cfg["vehicle.primary_stiffness"], cfg["vehicle.primary_damping"]
        self.masses = m
        self.gravity = cfg["gravity"]
        self.stiffness = self._chain(ks, kp)
        self.damping = self._chain(cs, cp)
        self.newmark = newmark
        k_eff = self.stiffness + newmark.c_v * self.damping + newmark.c_a * np.diag(m)
        inv = np.linalg.inv(k_eff)
        self._from_history = np.hstack([inv * m[None, :], inv @ self.damping])  # (3, 6)
        self._gravity_free = inv @ (m * self.gravity)
        self.response = inv @ np.array([0.0, 0.0, -1.0])
        self.history = np.zeros(6)      # [p (3), q (3)]
        self.displacement = np.zeros(3)

    @staticmethod
    def _chain(upper: float, lower: float) -> np.ndarray:
        return np.array([[upper, -upper, 0.0],
                         [-upper, upper + lower, -lower],
                         [0.0, -lower, lower]])

    @property
    def static_load(self) -> float:
        """Static wheel load W = (m_c + m_b + m_w) g  (N)."""
        return float(self.masses.sum() * self.gravity)

    def set_static(self, wheelset_displacement: float) -> None:
        """Static equilibrium on a wheelset displacement, at rest (contact force W)."""
        g, (mc, mb, _) = self.gravity, self.masses
        bogie = wheelset_displacement + (mc + mb) * g / self.stiffness_primary
        car = bogie + mc * g / self.stiffness_secondary
        self.displacement = np.array([car, bogie, wheelset_displacement])
        p, q = self.newmark.history(self.displacement, np.zeros(3), np.zeros(3))
        self.history = np.concatenate([p, q])

    @property
    def stiffness_primary(self) -> float:
        return float(self.stiffness[2, 2])

    @property
    def stiffness_secondary(self) -> float:
        return float(self.stiffness[0, 0])

    def free_displacement(self) -> np.ndarray:
        """New displacements for zero contact force in the coming step (m)."""
        return self._from_history @ self.history + self._gravity_free

    def commit(self, displacement: np.ndarray) -> None:
        """Accept the step's displacements and advance the Newmark history."""
        self.displacement = displacement
        nm = self.newmark
        p, q = self.history[:3], self.history[3:]
        self.history = np.concatenate([(16.0 / nm.dt**2) * displacement - (4.0 / nm.dt) * q - p,
                                       (4.0 / nm.dt) * displacement - q])

    def state(self) -> dict:
        """Displacement, velocity and acceleration of car body, bogie and wheelset (SI)."""
        v, a = self.newmark.rates(self.displacement, self.history[:3], self.history[3:])
        return {"displacement": self.displacement.copy(), "velocity": v, "acceleration": a}
