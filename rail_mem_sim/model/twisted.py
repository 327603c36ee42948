"""Exact solves of the effective matrix with a transition inside the mesh, without factoring it.

In phase 2 the element ``e`` holding the transition splits the DOFs (ordered rear to front)
into the rear ``R`` (nodes behind ``e``), the interface ``I`` (the four DOFs of ``e``) and the
front ``F`` (nodes ahead of ``e``). Rows of ``R`` hold only whole ``k1`` elements, rows of
``F`` only whole ``k2`` ones, so at constant speed

* ``A_RR``, ``A_RI``, ``A_IR`` are those of the all-``k1`` matrix ``A1 = L1 D1 V1``, whose
  leading blocks factor ``A_RR`` (elimination from the rear end);
* ``A_FF``, ``A_FI``, ``A_IF`` are those of the all-``k2`` matrix ``A2 = U2 D2 L2``, whose
  trailing blocks factor ``A_FF`` (elimination from the front end);

and block elimination onto the interface is exact (a twisted factorisation)::

    S   = A_II - L1_IR D1_R V1_RI - U2_IF D2_F L2_FI          (4 x 4)
    y_R = L1_RR^-1 b_R,   y_F = U2_FF^-1 b_F
    S x_I = b_I - L1_IR y_R - U2_IF y_F
    x_R = V1_RR^-1 (D1^-1 y_R - V1_RI x_I),   x_F = L2_FF^-1 (D2^-1 y_F - L2_FI x_I)

The correction blocks are at most 4 x 3 (band width 3) and are tabulated per element once;
only ``A_II`` changes with the position of the transition inside ``e``. Each step costs two
half-length triangular sweeps per side and one 4 x 4 solve instead of a band factorisation.
Phases 1 and 3 solve with the whole ``A1`` and ``A2`` factors. Vectors live in buffers padded
by ``KL`` zeros at both ends so the 10-entry window around the interface never leaves them.
"""
from __future__ import annotations

import numpy as np
from scipy.linalg import blas, lapack

from . import banded
from .banded import KL, KU, BandLU, BandUL
from .foundation import TransitionLocation

PAD = KL                 # zeros in front of and behind every solution vector
WINDOW = KL + 4 + KU     # rear tail, interface, front head


def _lower_entries(lower: np.ndarray, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """``L[i, j]`` (strictly lower part, zero elsewhere) from dtbsv lower band storage."""
    n, d = lower.shape[1], i - j
    ok = (d >= 1) & (d <= KL) & (j >= 0) & (i < n)
    return np.where(ok, lower[np.clip(d, 0, KL), np.clip(j, 0, n - 1)], 0.0)


def _upper_entries(upper: np.ndarray, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """``V[i, j]`` (strictly upper part, zero elsewhere) from dtbsv upper band storage."""
    n, d = upper.shape[1], j - i
    ok = (d >= 1) & (d <= KU) & (i >= 0) & (j < n)
    return np.where(ok, upper[np.clip(KU - d, 0, KU), np.clip(j, 0, n - 1)], 0.0)


def _padded(v: np.ndarray) -> np.ndarray:
    out = np.zeros(len(v) + 2 * PAD)
    out[PAD:-PAD] = v
    return out


class TwistedSolver:
    """Solves of the effective matrix in every phase from the fixed ``A1`` and ``A2`` factors.

    Valid while speed and foundation properties stay constant (the factors hold ``v``).
    :attr:`rhs` is the right-hand side buffer; :meth:`solve` overwrites it by the solution.
    """

    def __init__(self, rail, rear: BandLU, front: BandUL):
        n, c = rail.n_dof, rail.contact_dof
        self.n, self.contact_dof = n, c
        self.rear, self.front = rear, front
        self._work = np.zeros((2, n + 2 * PAD))          # rows: solution, unit response
        self.rhs = self._work[0, PAD:PAD + n]
        self._unit = self._work[1, PAD:PAD + n]
        unit = np.zeros(n)
        unit[c] = 1.0
        self.unit_responses = {1: rear.solve(unit), 3: front.solve(unit)}
        # L1^-1 e_c and U2^-1 e_c truncated are y_R and y_F of the unit load (triangular)
        y_rear = blas.dtbsv(KL, rear.lower, unit, lower=1, diag=1)
        y_front = blas.dtbsv(KU, front.upper, unit, diag=1)
        self._unit_rear = _padded(y_rear * rear.inv_diagonal)
        self._unit_front = _padded(y_front * front.inv_diagonal)
        self._tabulate(rail, _padded(y_rear), _padded(y_front))
        self._mask = rail._free_both
        self._clamped = ~np.all(self._mask == 1.0, axis=(1, 2))   # elements at the ends
        self._s = np.zeros((4, 4))
        self._r = np.zeros((2, 4))          # rows: interface rhs of the load and the unit load
        self._t = np.zeros((2, WINDOW))

    @classmethod
    def build(cls, rail) -> "TwistedSolver | None":
        """Factor ``A1`` and ``A2`` for the rail's current kinematics; ``None`` if either
        factorisation is not accurate to round-off (then refactor per step instead)."""
        rear_band, front_band = rail.uniform_band(1), rail.uniform_band(2)
        rear = BandLU.factor(rear_band) or BandLU.unpivoted(rear_band)
        front = BandUL.factor(front_band)
        probe = np.random.default_rng(0).standard_normal(rail.n_dof)
        for band, lu in ((rear_band, rear), (front_band, front)):
            residual = banded.band_matvec(band, lu.solve(probe)) - probe
            if not np.max(np.abs(residual)) < 1e-10 * np.max(np.abs(probe)):
                return None
        return cls(rail, rear, front)

    def _tabulate(self, rail, y_rear: np.ndarray, y_front: np.ndarray) -> None:
        """Per-element interface blocks: Schur base of ``S``, gather/scatter rows, unit rhs."""
        rear, front, c = self.rear, self.front, self.contact_dof
        k = 2 * np.arange(rail.elements)[:, None]
        dof_i = k + np.arange(4)                        # interface DOFs
        dof_r = k - KL + np.arange(KL)                  # last rear DOFs coupled to I
        dof_f = k + 4 + np.arange(KU)                   # first front DOFs coupled to I
        l_ir = _lower_entries(rear.lower, dof_i[:, :, None], dof_r[:, None, :])
        v_ri = _upper_entries(rear.upper, dof_r[:, :, None], dof_i[:, None, :])
        u_if = _upper_entries(front.upper, dof_i[:, :, None], dof_f[:, None, :])
        l_fi = _lower_entries(front.lower, dof_f[:, :, None], dof_i[:, None, :])
        d_r = np.where(dof_r >= 0, rear.diagonal[np.clip(dof_r, 0, self.n - 1)], 0.0)
        d_f = np.where(dof_f < self.n, front.diagonal[np.clip(dof_f, 0, self.n - 1)], 0.0)
        schur = (np.einsum("eab,eb,ebc->eac", l_ir, d_r, v_ri)
                 + np.einsum("eab,eb,ebc->eac", u_if, d_f, l_fi))
        self._base = self._neighbour_blocks(rail) - schur
        eye = np.broadcast_to(np.eye(4), l_ir.shape[:1] + (4, 4))
        self._gather = np.concatenate([-l_ir, eye, -u_if], axis=2)          # (e, 4, 10)
        self._scatter_t = np.concatenate([-v_ri.transpose(0, 2, 1), 0.0 * eye,
                                          -l_fi.transpose(0, 2, 1)], axis=2)  # (e, 4, 10)
        # interface rhs of the unit load: from y_R if the contact DOF is behind, y_F if ahead
        window = k + np.arange(WINDOW)                  # padded indices of DOFs k-3 .. k+6
        rhs_rear = np.einsum("eaw,ew->ea", self._gather[:, :, :KL], y_rear[window[:, :KL]])
        rhs_front = np.einsum("eaw,ew->ea", self._gather[:, :, KL + 4:], y_front[window[:, KL + 4:]])
        inside = (c >= dof_i) & (c < dof_i + 1)
        self._unit_rhs = np.where(c < k, rhs_rear, np.where(c >= k + 4, rhs_front, inside * 1.0))
        self._side = np.where(c < k[:, 0], 1, np.where(c >= k[:, 0] + 4, 3, 2))

    @staticmethod
    def _neighbour_blocks(rail) -> np.ndarray:
        """``A_II`` without the split element's block: the ``k1`` element behind at node
        ``e``, the ``k2`` element ahead at node ``e+1``, and the clamped diagonal."""
        free, elements = rail._free_both, rail.elements
        out = np.zeros((elements, 4, 4))
        out[1:, :2, :2] += (free[:-1] * rail.rear_eff)[:, 2:, 2:]
        out[:-1, 2:, 2:] += (free[1:] * rail.front_eff)[:, :2, :2]
        for d in rail.fixed_dofs:
            for e in range(max(0, (d - 3 + 1) // 2), min(elements, d // 2 + 1)):
                out[e, d - 2 * e, d - 2 * e] = 1.0
        return out

    def solve(self, location: TransitionLocation, split_block: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray]:
        """Overwrite :attr:`rhs` by ``A^-1 rhs``; return it and ``A^-1 e_c`` (contact DOF).

        ``split_block`` is the effective block of the element holding the transition.
        """
        if location.phase == 1:
            return self.rear.solve_in_place(self.rhs), self.unit_responses[1]
        if location.phase == 3:
            return self.front.solve_in_place(self.rhs), self.unit_responses[3]
        return self._solve_split(location.element, split_block)

    def _solve_split(self, e: int, split_block: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n, k, rear, front, work = self.n, 2 * e, self.rear, self.front, self._work
        b, g = work[0], work[1]
        r_end, f_start, end = k + PAD, k + PAD + 4, n + PAD   # padded: R = [PAD, r_end), F = [f_start, end)
        if k:
            blas.dtbsv(KL, rear.lower[:, :k], b[PAD:r_end], lower=1, diag=1, overwrite_x=1)
        if f_start < end:
            blas.dtbsv(KU, front.upper[:, k + 4:], b[f_start:end], diag=1, overwrite_x=1)
        s, r = self._s, self._r
        if self._clamped[e]:
            split_block = self._mask[e] * split_block
        np.add(self._base[e], split_block, out=s)
        np.dot(self._gather[e], b[k:k + WINDOW], out=r[0])
        r[1] = self._unit_rhs[e]
        x, info = lapack.dgesv(s, r.T, overwrite_b=1)[2:]      # r.T is a Fortran (4, 2) view
        if info:
            raise np.linalg.LinAlgError(f"singular interface block (dgesv info={info})")
        b[PAD:r_end] *= rear.inv_diagonal[:k]
        b[f_start:end] *= front.inv_diagonal[k + 4:]
        side = self._side[e]
        if side == 1:
            g[:r_end] = self._unit_rear[:r_end]
            g[r_end:] = 0.0
        else:
            g[:f_start] = 0.0
            g[f_start:] = self._unit_front[f_start:] if side == 3 else 0.0
        work[:, r_end:f_start] = x.T
        work[:, k:k + WINDOW] += np.dot(x.T, self._scatter_t[e], out=self._t)
        if k:
            blas.dtbsv(KU, rear.upper[:, :k], b[PAD:r_end], diag=1, overwrite_x=1)
            blas.dtbsv(KU, rear.upper[:, :k], g[PAD:r_end], diag=1, overwrite_x=1)
        if f_start < end:
            blas.dtbsv(KL, front.lower[:, k + 4:], b[f_start:end], lower=1, diag=1, overwrite_x=1)
            blas.dtbsv(KL, front.lower[:, k + 4:], g[f_start:end], lower=1, diag=1, overwrite_x=1)
        return self.rhs, self._unit
