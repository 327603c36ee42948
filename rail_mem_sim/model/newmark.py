"""Newmark constant average acceleration (gamma = 1/2, beta = 1/4) in a two-vector form.

For ``M a + C v + K u = F`` the step reads ``(K + c_v C + c_a M) u' = F' + M p + C q`` with
``c_a = 4/dt^2``, ``c_v = 2/dt`` and the history vectors ``p = c_a u + (4/dt) v + a``,
``q = c_v u + v``. After the step they follow from the new displacement alone:
``p' = (16/dt^2) u' - (4/dt) q - p`` and ``q' = (4/dt) u' - q``, so velocity and acceleration
need not be stored (``v = q - c_v u``, ``a = p - c_a u - (4/dt) v``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class NewmarkConstants:
    dt: float

    @property
    def c_a(self) -> float:
        """Mass factor of the effective matrix, 4/dt^2 (1/s^2)."""
        return 4.0 / self.dt**2

    @property
    def c_v(self) -> float:
        """Damping factor of the effective matrix, 2/dt (1/s)."""
        return 2.0 / self.dt

    def history(self, u, v, a):
        """History vectors ``(p, q)`` from displacement, velocity and acceleration."""
        return self.c_a * u + (4.0 / self.dt) * v + a, self.c_v * u + v

    def rates(self, u, p, q):
        """Velocity and acceleration ``(v, a)`` recovered from ``(u, p, q)``."""
        v = q - self.c_v * u
        return v, p - self.c_a * u - (4.0 / self.dt) * v

    def update_history(self, u_new: np.ndarray, p: np.ndarray, q: np.ndarray) -> None:
        """Advance ``p`` and ``q`` in place to the new displacement ``u_new``."""
        p *= -1.0
        p += (16.0 / self.dt**2) * u_new
        p -= (4.0 / self.dt) * q
        q *= -1.0
        q += (4.0 / self.dt) * u_new
