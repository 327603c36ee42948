"""Viscoelastic Winkler foundation with a stiffness transition (multi-phase procedure).

In the moving frame the transition point sits at ``r0 = x0 - s`` and sweeps backwards
through the mesh. Phase 1: ``r0`` at or ahead of the front end, every element has ``k1``.
Phase 2: ``r0`` inside the domain; elements ahead of it (larger ``r``) have ``k2``, elements
behind it ``k1``, and the element containing ``r0`` is integrated piecewise. Phase 3: ``r0``
at or behind the rear end, every element has ``k2``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .hermite import partial_integrals


@dataclass(frozen=True)
class FoundationProperties:
    """Stiffness (N/m^2) and damping (N s/m^2) per length before (1) and beyond (2) x0."""

    k1: float
    c1: float
    k2: float
    c2: float

    @classmethod
    def from_config(cls, cfg: dict, stiffness_ratio: float | None = None) -> "FoundationProperties":
        """Damping ``c = 2 zeta sqrt(k m)``; beyond x0 per ``transition.damping_rule``."""
        n = cfg["transition.stiffness_ratio"] if stiffness_ratio is None else stiffness_ratio
        k1, m = cfg["foundation.stiffness"], cfg["rail.mass_per_length"]
        c1 = 2.0 * cfg["foundation.damping_ratio"] * math.sqrt(k1 * m)
        k2 = n * k1
        c2 = c1 * math.sqrt(n) if cfg["transition.damping_rule"] == "sqrt_stiffness" else c1
        return cls(k1, c1, k2, c2)

    @property
    def uniform(self) -> bool:
        return self.k1 == self.k2 and self.c1 == self.c2


@dataclass(frozen=True)
class TransitionLocation:
    """Where the transition is in the mesh: ``phase`` 1/2/3 and, in phase 2, the element
    ``element`` holding it at local coordinate ``xi0`` in [0, 1)."""

    phase: int
    element: int = -1
    xi0: float = 0.0


def locate(r0: float, r_start: float, element_length: float, elements: int) -> TransitionLocation:
    """Multi-phase location of the transition at moving coordinate ``r0`` (m)."""
    rel = (r0 - r_start) / element_length
    if rel >= elements:
        return TransitionLocation(1)
    if rel <= 0.0:
        return TransitionLocation(3)
    e = min(int(rel), elements - 1)
    return TransitionLocation(2, e, rel - e)


def element_stiffness(loc: TransitionLocation, elements: int, props: FoundationProperties
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Per-element ``(k, c)`` of the elements that are not split (split element: ``k1, c1``)."""
    k = np.full(elements, props.k1)
    c = np.full(elements, props.c1)
    if loc.phase == 3:
        k[:], c[:] = props.k2, props.c2
    elif loc.phase == 2:
        k[loc.element + 1:], c[loc.element + 1:] = props.k2, props.c2
    return k, c


def split_element(nn: np.ndarray, ndn: np.ndarray, length: float, xi0: float,
                  props: FoundationProperties) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Foundation integrals of the element holding the transition: ``(int k N^T N,
    int c N^T N, int c N^T N')``, ``k1, c1`` on ``xi < xi0`` and ``k2, c2`` on the rest."""
    nn_a, ndn_a = partial_integrals(length, 0.0, xi0)
    nn_b, ndn_b = nn - nn_a, ndn - ndn_a
    return (props.k1 * nn_a + props.k2 * nn_b,
            props.c1 * nn_a + props.c2 * nn_b,
            props.c1 * ndn_a + props.c2 * ndn_b)
