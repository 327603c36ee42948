"""Moving-element rail: element blocks, band assembly and incremental foundation updates.

Moving-frame element matrices (``r = x - s``, ``v = ds/dt``, ``a = dv/dt``)::

    M_e = m int N^T N
    C_e = c int N^T N - 2 m v int N^T N'
    K_e = EI int N''^T N'' - m v^2 int N'^T N' - (c v + m a) int N^T N' + k int N^T N

The Newmark effective matrix ``K_e + c_v C_e + c_a M_e`` is kept per element and assembled in
LAPACK band storage (updated in place, or re-assembled on demand when the solver does not
factor it per step); ``[M | C]`` (scaled, see :mod:`.newmark`) is one CSR matrix, so the
right-hand side is a single sparse product. Both ends are clamped.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from . import banded
from .foundation import FoundationProperties, TransitionLocation, element_stiffness
from .hermite import COEF, element_integrals
from .newmark import NewmarkConstants

try:  # the raw kernel skips scipy.sparse's per-call checks (a few microseconds per step)
    from scipy.sparse._sparsetools import csr_matvec as _csr_matvec
except ImportError:  # pragma: no cover
    _csr_matvec = None


def partial_integral_polynomials(length: float) -> tuple[np.ndarray, np.ndarray]:
    """Coefficients ``(7, 4, 4)`` of ``xi0**1 .. xi0**7`` in ``int N^T N dr`` and
    ``int N^T N' dr`` over the part ``0 <= xi <= xi0`` of an element (exact polynomials).

    Lets the element holding the transition be re-integrated with one small product per step
    instead of a quadrature.
    """
    deriv = COEF[:, 1:] * np.arange(1, COEF.shape[1])          # d/dxi, degree 2
    nn = np.zeros((2 * COEF.shape[1] - 1, 4, 4))
    ndn = np.zeros_like(nn)
    for a in range(COEF.shape[1]):
        for b in range(COEF.shape[1]):
            nn[a + b] += np.outer(COEF[:, a], COEF[:, b])
            if b < deriv.shape[1]:
                ndn[a + b] += np.outer(COEF[:, a], deriv[:, b])
    power = np.arange(1, nn.shape[0] + 1)[:, None, None]          # int_0^xi0 xi^p = xi0^(p+1)/(p+1)
    return length * nn / power, ndn / power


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
        self._partial_polynomials = partial_integral_polynomials(self.element_length)
        self._exponents = np.arange(1.0, len(self._partial_polynomials[0]) + 1)
        free = np.ones(self.n_dof)
        free[self.fixed_dofs] = 0.0
        dofs = banded.element_dofs(self.elements)
        self._free_rows = free[dofs][:, :, None]                    # (e, 4, 1)
        self._free_both = self._free_rows * free[dofs][:, None, :]  # (e, 4, 4)
        self._build_csr_pattern(dofs)
        rows, cols = banded.band_index(dofs)
        self._band_rows, self._band_cols = np.ascontiguousarray(rows), np.ascontiguousarray(cols)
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

    def _blocks_of(self, k: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Effective and damping blocks ``(len(k), 4, 4)`` of whole elements with ``k, c``."""
        nn, ndn, v, cv = self.integrals["NN"], self.integrals["NdN"], self.speed, self.newmark.c_v
        kk, cc = k[:, None, None], c[:, None, None]
        return self._beam_eff + (kk + cv * cc) * nn - v * cc * ndn, self._beam_damp + cc * nn

    def _blocks(self, elements: np.ndarray, k: np.ndarray, c: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
        """Effective and damping blocks ``(len(elements), 4, 4)`` for the current state."""
        eff, damp = self._blocks_of(k, c)
        loc = self.location
        if loc.phase == 2:
            hit = np.nonzero(elements == loc.element)[0]
            if hit.size:
                eff[hit[0]], damp[hit[0]] = self.split_blocks(loc.xi0)
        return eff, damp

    def _split_setup(self) -> None:
        """Blocks of whole k1 and k2 elements, and the split element as a polynomial in xi0:
        ``k1, c1`` on ``xi < xi0``, ``k2, c2`` on the rest (piecewise integration)."""
        p, cv, v = self.props, self.newmark.c_v, self.speed
        pair = self._blocks_of(np.array([p.k1, p.k2]), np.array([p.c1, p.c2]))
        (self.rear_eff, self.front_eff), (self.rear_damp, self.front_damp) = pair
        nn_poly, ndn_poly = self._partial_polynomials
        dk, dc = p.k1 - p.k2, p.c1 - p.c2
        eff = (dk + cv * dc) * nn_poly - v * dc * ndn_poly
        self._split_poly = np.concatenate([eff, dc * nn_poly], axis=1).reshape(len(nn_poly), 32)
        self._split_base = np.concatenate([self.front_eff, self.front_damp]).ravel()
        self._xi_powers = np.zeros(len(nn_poly))
        self._split_out = np.zeros(32)

    def split_blocks(self, xi0: float) -> tuple[np.ndarray, np.ndarray]:
        """Effective and damping blocks of the element holding the transition at ``xi0``
        (views of one buffer, valid until the next call)."""
        powers = self._xi_powers
        np.power(xi0, self._exponents, out=powers)
        out = np.dot(powers, self._split_poly, out=self._split_out)
        out += self._split_base
        return out[:16].reshape(4, 4), out[16:].reshape(4, 4)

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
        self._damp_scale = self.newmark.damping_scale * np.broadcast_to(
            self._free_rows, self._pos_c.shape)
        self._pq = np.zeros(2 * n)

    def configure(self, speed: float, acceleration: float, props: FoundationProperties,
                  location: TransitionLocation) -> None:
        """Rebuild every matrix for new kinematics or foundation properties."""
        self.speed, self.acceleration, self.props, self.location = speed, acceleration, props, location
        self._beam_eff, self._beam_damp = self._beam_blocks()
        self._split_setup()
        k, c = element_stiffness(location, self.elements, props)
        everything = np.arange(self.elements)
        self.eff_blocks, self.damp_blocks = self._blocks(everything, k, c)
        self._band_stale = True
        data = self._csr_data
        data[:] = 0.0
        nm = self.newmark
        mass = nm.mass_scale * self.mass_per_length * self.integrals["NN"] * self._free_rows
        np.add.at(data, self._pos_m, np.broadcast_to(mass, self._pos_m.shape))
        np.add.at(data, self._pos_c, nm.damping_scale * self.damp_blocks * self._free_rows)

    @property
    def keff_band(self) -> np.ndarray:
        """The effective matrix ``K + c_v C + c_a M`` in LAPACK band storage (clamped ends)."""
        if self._band_stale:
            self._keff_band = self._assemble(self.eff_blocks)
            self._band_stale = False
        return self._keff_band

    def _assemble(self, blocks: np.ndarray) -> np.ndarray:
        band = banded.assemble(blocks * self._free_both, self.n_dof)
        band[banded.KL + banded.KU, self.fixed_dofs] = 1.0
        return band

    def uniform_band(self, side: int) -> np.ndarray:
        """Effective band matrix with every element on the foundation before (``side=1``) or
        beyond (``side=2``) the transition, at the current kinematics."""
        block = self.rear_eff if side == 1 else self.front_eff
        return self._assemble(np.broadcast_to(block, self.eff_blocks.shape))

    def move_transition(self, location: TransitionLocation, update_band: bool = True
                        ) -> np.ndarray:
        """Update only the elements whose foundation changed; returns their indices.

        With ``update_band=False`` the effective band matrix is left to be re-assembled on
        its next use (for a solver that does not factor it per step).
        """
        old = self.location
        self.location = location
        if old.phase == 2 and location.phase == 2:
            lo, hi = sorted((old.element, location.element))
            if hi - lo < 2:
                return self._move_within(lo, hi, update_band)
            changed = np.arange(lo, hi + 1)
        elif old.phase == location.phase:
            return np.arange(0)
        else:
            changed = np.arange(self.elements)
        k, c = element_stiffness(location, self.elements, self.props)
        eff, damp = self._blocks(changed, k[changed], c[changed])
        d_eff, d_damp = eff - self.eff_blocks[changed], damp - self.damp_blocks[changed]
        self.eff_blocks[changed], self.damp_blocks[changed] = eff, damp
        if update_band and not self._band_stale:
            banded.band_add(self._keff_band, d_eff * self._free_both[changed], changed)
        else:
            self._band_stale = True
        np.add.at(self._csr_data, self._pos_c[changed],
                  self.newmark.damping_scale * d_damp * self._free_rows[changed])
        return changed

    def _move_within(self, lo: int, hi: int, update_band: bool) -> np.ndarray:
        """Phase-2 step of at most one element: the split element and the one it left."""
        split = self.location.element
        for e in range(lo, hi + 1):
            if e == split:
                eff, damp = self.split_blocks(self.location.xi0)
            elif e < split:
                eff, damp = self.rear_eff, self.rear_damp
            else:
                eff, damp = self.front_eff, self.front_damp
            self._csr_data[self._pos_c[e]] += (damp - self.damp_blocks[e]) * self._damp_scale[e]
            if update_band and not self._band_stale:
                self._keff_band[self._band_rows[e], self._band_cols[e]] += \
                    (eff - self.eff_blocks[e]) * self._free_both[e]
            else:
                self._band_stale = True
            self.eff_blocks[e], self.damp_blocks[e] = eff, damp
        return np.arange(lo, hi + 1)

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
        return self._assemble(self.eff_blocks - nm.c_v * self.damp_blocks
                              - nm.c_a * m * self.integrals["NN"])
