"""Wheel-rail contact laws and the exact scalar contact solve of one time step.

Sign convention: indentation ``delta = wheelset_displacement - rail_deflection(r=0) +
irregularity`` (displacements positive down, irregularity positive up); ``delta > 0`` is
compression and the contact force ``F >= 0`` (Hertz) pushes the rail down and the wheel up.

Inside a Newmark step rail and vehicle are linear in the contact force, so the indentation
is ``delta = delta_free - compliance * F`` with ``delta_free`` the indentation for ``F = 0``
and ``compliance > 0`` the combined rail and wheelset flexibility of the step (m/N).
"""
from __future__ import annotations

import math


def hertz_constant(young_modulus: float, poisson_ratio: float, wheel_radius: float,
                   rail_radius: float) -> float:
    """Hertz constant K_H = 2E / (3(1 - nu^2)) (R_wheel R_rail)^(1/4)  (N/m^1.5)."""
    return 2.0 * young_modulus / (3.0 * (1.0 - poisson_ratio**2)) * (wheel_radius * rail_radius) ** 0.25


def linear_constant(hertz: float, static_load: float) -> float:
    """Tangent of the Hertz law at the static load: K_L = 1.5 K_H^(2/3) W^(1/3)  (N/m)."""
    return 1.5 * hertz ** (2.0 / 3.0) * static_load ** (1.0 / 3.0)


def hertz_indentation(force: float, hertz: float) -> float:
    """Static indentation under ``force`` from the Hertz law, ``(F / K_H)^(2/3)`` (m)."""
    return (force / hertz) ** (2.0 / 3.0)


def solve_hertz(delta_free: float, compliance: float, hertz: float) -> tuple[float, float]:
    """Solve ``F = K_H max(delta, 0)^1.5`` with ``delta = delta_free - compliance F``.

    With ``t = sqrt(delta)`` the equation is ``A t^3 + t^2 = delta_free`` (``A = K_H *
    compliance``), increasing and convex for ``t > 0``: Newton from an upper bound descends
    monotonically onto the unique root, so no step can overshoot.

    Returns
    -------
    (force, delta) : tuple of float
        Contact force (N, >= 0) and indentation (m); ``delta = delta_free <= 0`` without contact.
    """
    if delta_free <= 0.0:
        return 0.0, delta_free
    a = hertz * compliance
    t = min(math.sqrt(delta_free), (delta_free / a) ** (1.0 / 3.0))
    for _ in range(60):
        t2 = t * t
        step = (a * t2 * t + t2 - delta_free) / (3.0 * a * t2 + 2.0 * t)
        t -= step
        if step <= 4e-16 * t:
            break
    return hertz * t * t * t, t * t


def solve_linear(delta_free: float, compliance: float, stiffness: float) -> tuple[float, float]:
    """Solve ``F = K_L delta`` (tension allowed) with ``delta = delta_free - compliance F``."""
    force = stiffness * delta_free / (1.0 + stiffness * compliance)
    return force, delta_free - compliance * force
