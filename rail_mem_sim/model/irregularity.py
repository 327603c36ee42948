"""Railhead irregularity: a sine ramped in from zero.

Height positive upward (a positive value presses the wheel harder):
``y_t(x) = -a [1 - exp(-(x/x_c)^3)] sin(2 pi x / lambda)`` with ``x`` the contact position
measured from the start of travel; the profile dips first.
"""
from __future__ import annotations

import math

import numpy as np


def height(x, amplitude: float, wavelength: float, ramp_length: float):
    """Irregularity height (m, up positive) at contact positions ``x`` (m); array or scalar."""
    x = np.asarray(x, dtype=float)
    ramp = -np.expm1(-(x / ramp_length) ** 3)  # 1 - exp(-(x/x_c)^3), accurate near x = 0
    return -amplitude * ramp * np.sin(2.0 * np.pi * x / wavelength)


def height_at(x: float, amplitude: float, wavelength: float, ramp_length: float) -> float:
    """Scalar :func:`height` without numpy overhead (used once per time step)."""
    return -amplitude * -math.expm1(-(x / ramp_length) ** 3) * math.sin(2.0 * math.pi * x / wavelength)
