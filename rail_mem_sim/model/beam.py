"""Moving-element rail: element blocks, band assembly and incremental foundation updates.

Moving-frame element matrices (``r = x - s``, ``v = ds/dt``, ``a = dv/dt``)::

    M_e = m int N^T N
    C_e = c int N^T N - 2 m v int N^T N'
    K_e = EI int N''^T N'' - m v^2 int N'^T N' - (c v + m a) int N^T N' + k int N^T N

The Newmark effective matrix ``K_e + c_v C_e + c_a M_e`` is kept assembled in LAPACK band
storage and ``[M | C]`` (scaled, see :mod:`.newmark`) as one CSR matrix, so the right-hand
side is a single sparse product. Both ends are clamped.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from . import banded
from .foundation import FoundationProperties, TransitionLocation, element_stiffness, split_element
from .hermite import element_integrals
from .newmark import NewmarkConstants

try:  # the raw kernel skips scipy.sparse's per-call checks (a few microseconds per step)
    from scipy.sparse._sparsetools import csr_matvec as _csr_matvec
except ImportError:  # pragma: no cover
    _csr_matvec = None


class MovingElementRail:
    """Rail beam on a Winkler foundation in the frame moving with the contact point."""

    def __init__(self, cfg: dict, newmark: NewmarkConstants):
        self.elements = cfg["mesh.elements"]
        self.length = cfg["mesh.length"]
        self.element_length = self.length / self.elements
        self.nodes = -0.5 * self.length + self.element_length * np.arange(self.elements + 1)
        self.n_dof = 2 * (self.elements + 1)
        self.contact_dof = self.elements          # displacement DOF of the middle node
        self.fixed_dofs = np.array([0, 1, self.n_dof - 2, self.n_dof - 1])
        self.flexural_rigidity = cfg["rail.flexural_rigidity"]
        self.mass_per_length = cfg["rail.mass_per_length"]
        self.newmark = newmark
        self.integrals = element_integrals(self.element_length)
        free = np.ones(self.n_dof)
        free[self.fixed_dofs] = 0.0
        dofs = banded.element_dofs(self.elements)
        self._free_rows = free[dofs][:, :, None]                    # (e, 4, 1)
        self._free_both = self._free_rows * free[dofs][:, None, :]  # (e, 4, 4)
        self._build_csr_pattern(dofs)
        self.speed = self.acceleration = 0.0
        self.location = TransitionLocation(1)
        self.props: FoundationProperties | None = None

    # -- blocks ---------------------------------------------------------------------------
    def _beam_blocks(self) -> tuple[np.ndarray, np.ndarray]:
        """Foundation-free effective block and damping block, equal for every element."""
        i, m, v, a, nm = self.integrals, self.mass_per_length, self.speed, self.acceleration, self.newmark
        stiff = self.flexural_rigidity * i["ddNddN"] - m * v * v * i["dNdN"] - m * a * i["NdN"]
        damp = -2.0 * m * v * i["NdN"]
        return stiff + nm.c_v * damp + nm.c_a * m * i["NN"], damp

    def _blocks(self, elements: np.ndarray, k: np.ndarray, c: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
        """Effective and damping blocks ``(len(elements), 4, 4)`` for the current state."""
        nn, ndn, v, cv = self.integrals["NN"], self.integrals["NdN"], self.speed, self.newmark.c_v
        kk, cc = k[:, None, None], c[:, None, None]
        eff = self._beam_eff + (kk + cv * cc) * nn - v * cc * ndn
        damp = self._beam_damp + cc * nn
        loc = self.location
        if loc.phase == 2:
            hit = np.nonzero(elements == loc.element)[0]
            if hit.size:
                knn, cnn, cndn = split_element(nn, ndn, self.element_length, loc.xi0, self.props)
                eff[hit[0]] = self._beam_eff + knn + cv * cnn - v * cndn
                damp[hit[0]] = self._beam_damp + cnn
        return eff, damp

    # -- assembly -------------------------------------------------------------------------
    def _build_csr_pattern(self, dofs: np.ndarray) -> None:
        """CSR pattern of ``[M | C]``: DOF ``i`` of node ``j`` couples to nodes ``j-1..j+1``."""
        n = self.n_dof
        node = np.arange(n) // 2
        lo = 2 * np.maximum(node - 1, 0)
        width = 2 * np.minimum(node + 1, self.elements) + 2 - lo
        indptr = np.concatenate([[0], np.cumsum(2 * width)])
        cols = [np.concatenate([np.arange(lo[i], lo[i] + width[i]),
                                n + np.arange(lo[i], lo[i] + width[i])]) for i in range(n)]
        self._indptr, self._indices = indptr.astype(np.int32), np.concatenate(cols).astype(np.int32)
        r, c = dofs[:, :, None], dofs[:, None, :]
        self._pos_m = indptr[r] + (c - lo[r])
        self._pos_c = self._pos_m + width[r]
        self._csr_data = np.zeros(indptr[-1])
        self._pq = np.zeros(2 * n)

    def configure(self, speed: float, acceleration: float, props: FoundationProperties,
                  location: TransitionLocation) -> None:
        """Rebuild every matrix for new kinematics or foundation properties."""
        self.speed, self.acceleration, self.props, self.location = speed, acceleration, props, location
        self._beam_eff, self._beam_damp = self._beam_blocks()
        self.k_elem, self.c_elem = element_stiffness(location, self.elements, props)
        everything = np.arange(self.elements)
        self.eff_blocks, self.damp_blocks = self._blocks(everything, self.k_elem, self.c_elem)
        self.keff_band = banded.assemble(self.eff_blocks * self._free_both, self.n_dof)
        self.keff_band[banded.KL + banded.KU, self.fixed_dofs] = 1.0
        data = self._csr_data
        data[:] = 0.0
        nm = self.newmark
        mass = nm.mass_scale * self.mass_per_length * self.integrals["NN"] * self._free_rows
        np.add.at(data, self._pos_m, np.broadcast_to(mass, self._pos_m.shape))
        np.add.at(data, self._pos_c, nm.damping_scale * self.damp_blocks * self._free_rows)

    def move_transition(self, location: TransitionLocation) -> np.ndarray:
        """Update only the elements whose foundation changed; returns their indices."""
        old = self.location
        self.location = location
        if old.phase == 2 and location.phase == 2:
            lo, hi = sorted((old.element, location.element))
            changed = np.arange(lo, hi + 1)
        elif old.phase == location.phase:
            return np.arange(0)
        else:
            changed = np.arange(self.elements)
        k, c = element_stiffness(location, self.elements, self.props)
        self.k_elem, self.c_elem = k, c
        eff, damp = self._blocks(changed, k[changed], c[changed])
        d_eff, d_damp = eff - self.eff_blocks[changed], damp - self.damp_blocks[changed]
        self.eff_blocks[changed], self.damp_blocks[changed] = eff, damp
        banded.band_add(self.keff_band, d_eff * self._free_both[changed], changed)
        np.add.at(self._csr_data, self._pos_c[changed],
                  self.newmark.damping_scale * d_damp * self._free_rows[changed])
        return changed

    # -- products -------------------------------------------------------------------------
    @property
    def history_buffer(self) -> tuple[np.ndarray, np.ndarray]:
        """Views ``(P, Q)`` of the scaled Newmark history (see :mod:`.newmark`)."""
        return self._pq[: self.n_dof], self._pq[self.n_dof:]

    def history_force(self, out: np.ndarray) -> np.ndarray:
        """``out = (16/dt^2) M P + (4/dt) C Q`` for the history in :attr:`history_buffer`."""
        out[:] = 0.0
        if _csr_matvec is not None:
            _csr_matvec(self.n_dof, 2 * self.n_dof, self._indptr, self._indices,
                        self._csr_data, self._pq, out)
        else:  # pragma: no cover
            out += self.mass_damping_matrix() @ self._pq
        return out

    def mass_damping_matrix(self) -> sp.csr_matrix:
        """``[(16/dt^2) M | (4/dt) C]`` as a CSR matrix (clamped rows zero)."""
        return sp.csr_matrix((self._csr_data, self._indices, self._indptr),
                             shape=(self.n_dof, 2 * self.n_dof))

    def static_stiffness_band(self) -> np.ndarray:
        """Band storage of the moving-frame stiffness K alone (clamped), for the static start."""
        nm, m = self.newmark, self.mass_per_length
        # effective block = K_e + c_v C_e + c_a M_e
        blocks = self.eff_blocks - nm.c_v * self.damp_blocks - nm.c_a * m * self.integrals["NN"]
        band = banded.assemble(blocks * self._free_both, self.n_dof)
        band[banded.KL + banded.KU, self.fixed_dofs] = 1.0
        return band
