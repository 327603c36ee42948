"""Band matrices: assembly from element blocks and the linear solves of the Newmark step.

Storage follows LAPACK's general band layout with room for pivoting fill-in
(``A[i, j]`` at ``ab[2*kl + i - j, j]`` with ``kl = ku = 3``), so an assembled array can go
straight to ``dgbtrf``.
"""
from __future__ import annotations

import numpy as np
from scipy.linalg import blas, lapack

KL = KU = 3
ROWS = 2 * KL + KU + 1
_DIAG = KL + KU  # row of the main diagonal in LAPACK band storage


def element_dofs(elements: int) -> np.ndarray:
    """Global DOF numbers ``(element, 4)`` for DOFs ``[w_j, l theta_j, w_j+1, l theta_j+1]``."""
    return 2 * np.arange(elements)[:, None] + np.arange(4)[None, :]


def _band_index(dofs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    rows = dofs[:, :, None]
    cols = dofs[:, None, :]
    return np.broadcast_to(_DIAG + rows - cols, (dofs.shape[0], 4, 4)), \
        np.broadcast_to(cols, (dofs.shape[0], 4, 4))


def band_add(ab: np.ndarray, blocks: np.ndarray, elements: np.ndarray, scale: float = 1.0) -> None:
    """Add ``scale * blocks[i]`` of element ``elements[i]`` into band storage ``ab`` in place."""
    i, j = _band_index(element_dofs_of(elements))
    np.add.at(ab, (i, j), scale * blocks)


def element_dofs_of(elements: np.ndarray) -> np.ndarray:
    """DOF numbers ``(len(elements), 4)`` of the given element indices."""
    return 2 * np.asarray(elements)[:, None] + np.arange(4)[None, :]


def assemble(blocks: np.ndarray, n_dof: int) -> np.ndarray:
    """Band storage of the sum of element blocks ``(elements, 4, 4)``."""
    ab = np.zeros((ROWS, n_dof), order="F")
    band_add(ab, blocks, np.arange(blocks.shape[0]))
    return ab


def clamp(ab: np.ndarray, dofs: np.ndarray, diagonal: float) -> None:
    """Replace rows and columns of fixed DOFs by ``diagonal`` on the diagonal (clamped ends)."""
    n = ab.shape[1]
    for d in dofs:
        for off in range(-KL, KU + 1):
            j = d + off
            if 0 <= j < n:
                ab[_DIAG + d - j, j] = 0.0          # row d
                ab[_DIAG + j - d, d] = 0.0          # column d
        ab[_DIAG, d] = diagonal


def band_matvec(ab: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``A @ x`` for band storage ``ab`` (reference implementation for tests and set-up)."""
    n = ab.shape[1]
    y = np.zeros(n)
    for off in range(-KL, KU + 1):       # off = j - i
        diag = ab[_DIAG - off]
        if off >= 0:
            y[: n - off] += diag[off:] * x[off:]
        else:
            y[-off:] += diag[: n + off] * x[: n + off]
    return y


def to_dense(ab: np.ndarray) -> np.ndarray:
    """Dense copy of a band matrix (tests and baselines only)."""
    n = ab.shape[1]
    a = np.zeros((n, n))
    for off in range(-KL, KU + 1):
        idx = np.arange(max(0, -off), min(n, n - off))
        a[idx, idx + off] = ab[_DIAG - off, idx + off]
    return a


class PivotedBandSolver:
    """LAPACK ``dgbtrf``/``dgbtrs`` with partial pivoting: the general, slower route."""

    def __init__(self, ab: np.ndarray):
        self.lu, self.piv, info = lapack.dgbtrf(ab, KL, KU)
        if info != 0:
            raise np.linalg.LinAlgError(f"singular effective matrix (dgbtrf info={info})")

    def solve(self, b: np.ndarray) -> np.ndarray:
        x, info = lapack.dgbtrs(self.lu, KL, KU, b, self.piv)
        return x


class BandLU:
    """LU factors without pivoting, solved by two BLAS ``dtbsv`` triangular band sweeps.

    ``dgbtrs`` spends most of its time in per-column BLAS calls; two ``dtbsv`` calls on the
    same factors are about twice as fast. The factors come from ``dgbtrf`` and are used only
    when it did not pivot (the effective matrix of a beam with length-scaled rotations is
    dominated by its symmetric positive definite bending part, so it does not).
    """

    def __init__(self, lower: np.ndarray, upper: np.ndarray):
        self.lower = lower      # unit lower band, dtbsv layout: L[i, j] at lower[i - j, j]
        # U = D V with V unit upper; V^T is stored as a lower band (the fastest dtbsv variant)
        diagonal, n = upper[KU], upper.shape[1]
        self.inv_diagonal = 1.0 / diagonal
        vt = np.zeros((KU + 1, n))
        for d in range(KU + 1):        # V[i, i+d] = U[i, i+d] / U[i, i] -> V^T at vt[d, i]
            vt[d, : n - d] = upper[KU - d, d:] / diagonal[: n - d]
        self.upper_transposed = np.asfortranarray(vt)

    @classmethod
    def factor(cls, ab: np.ndarray) -> "BandLU | None":
        """Factor band storage ``ab``; ``None`` if LAPACK had to pivot."""
        lu, piv, info = lapack.dgbtrf(ab, KL, KU)
        if info != 0:
            raise np.linalg.LinAlgError(f"singular effective matrix (dgbtrf info={info})")
        if np.any(piv != np.arange(ab.shape[1], dtype=piv.dtype)):
            return None
        lower = np.asfortranarray(lu[_DIAG:_DIAG + KL + 1])
        upper = np.asfortranarray(lu[KL:_DIAG + 1])
        return cls(lower, upper)

    def solve_in_place(self, x: np.ndarray) -> np.ndarray:
        """Overwrite ``x`` by ``A^-1 x`` (``x`` must be a contiguous float64 vector)."""
        blas.dtbsv(KL, self.lower, x, lower=1, diag=1, overwrite_x=1)
        x *= self.inv_diagonal
        blas.dtbsv(KU, self.upper_transposed, x, lower=1, trans=1, diag=1, overwrite_x=1)
        return x

    def solve(self, b: np.ndarray) -> np.ndarray:
        return self.solve_in_place(np.array(b, dtype=float))
