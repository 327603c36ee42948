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


def band_index(dofs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Band storage indices ``(rows, cols)``, each ``(elements, 4, 4)``, of element blocks."""
    rows = dofs[:, :, None]
    cols = dofs[:, None, :]
    return np.broadcast_to(_DIAG + rows - cols, (dofs.shape[0], 4, 4)), \
        np.broadcast_to(cols, (dofs.shape[0], 4, 4))


def band_add(ab: np.ndarray, blocks: np.ndarray, elements: np.ndarray, scale: float = 1.0) -> None:
    """Add ``scale * blocks[i]`` of element ``elements[i]`` into band storage ``ab`` in place."""
    i, j = band_index(element_dofs_of(elements))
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


def reversed_band(ab: np.ndarray) -> np.ndarray:
    """Band storage of ``J A J`` (rows and columns in reverse order) for band storage ``ab``."""
    out = np.zeros_like(ab, order="F")
    out[KL:] = ab[KL:][::-1, ::-1]           # A[i, j] -> A[n-1-i, n-1-j] flips both band axes
    return out


class PivotedBandSolver:
    """LAPACK ``dgbtrf``/``dgbtrs`` with partial pivoting: the general, slower route."""

    def __init__(self, ab: np.ndarray):
        self.lu, self.piv, info = lapack.dgbtrf(ab, KL, KU)
        if info != 0:
            raise np.linalg.LinAlgError(f"singular effective matrix (dgbtrf info={info})")

    def solve(self, b: np.ndarray) -> np.ndarray:
        x, info = lapack.dgbtrs(self.lu, KL, KU, b, self.piv)
        return x

    def solve_in_place(self, x: np.ndarray) -> np.ndarray:
        x[:] = self.solve(x)
        return x


class _BandFactors:
    """Unit lower and unit upper band factors and a diagonal, in dtbsv layouts:
    ``L[i, j]`` at ``lower[i - j, j]``, ``U[i, j]`` at ``upper[KU + i - j, j]``."""

    def __init__(self, lower: np.ndarray, diagonal: np.ndarray, upper: np.ndarray):
        self.lower = np.asfortranarray(lower)
        self.diagonal = np.array(diagonal)
        self.inv_diagonal = 1.0 / self.diagonal
        self.upper = np.asfortranarray(upper)

    def solve(self, b: np.ndarray) -> np.ndarray:
        """``A^-1 b`` in a new vector (the subclass's ``solve_in_place`` on a copy)."""
        return self.solve_in_place(np.array(b, dtype=float))


class BandLU(_BandFactors):
    """``A = L D V`` without pivoting (unit lower ``L``, diagonal ``D``, unit upper ``V``),
    solved by two BLAS ``dtbsv`` triangular band sweeps.

    ``dgbtrs`` spends most of its time in per-column BLAS calls; two ``dtbsv`` calls on the
    same factors are about twice as fast. The factors come from ``dgbtrf`` and are used only
    when it did not pivot (the effective matrix of a beam with length-scaled rotations is
    dominated by its symmetric positive definite bending part, so it does not). Both
    factors are used untransposed, dtbsv's fastest variants here.
    """

    @classmethod
    def factor(cls, ab: np.ndarray) -> "BandLU | None":
        """Factor band storage ``ab`` with ``dgbtrf``; ``None`` if LAPACK had to pivot."""
        lu, piv, info = lapack.dgbtrf(ab, KL, KU)
        if info != 0:
            raise np.linalg.LinAlgError(f"singular effective matrix (dgbtrf info={info})")
        if np.any(piv != np.arange(ab.shape[1], dtype=piv.dtype)):
            return None
        return cls._from_lu(lu[_DIAG:_DIAG + KL + 1], lu[KL:_DIAG + 1])

    @classmethod
    def unpivoted(cls, ab: np.ndarray) -> "BandLU":
        """Factor band storage ``ab`` by Gaussian elimination in the given order (no pivoting).

        For matrices where ``dgbtrf``'s partial pivoting would swap rows although no swap is
        needed for stability; a scalar loop (a few ms for 1200 unknowns), so set-up only.
        """
        n = ab.shape[1]
        cols = ab[KL:].T.tolist()            # cols[j][KU + i - j] = A[i, j]
        for j in range(n):
            col, pivot = cols[j], cols[j][KU]
            if pivot == 0.0:
                raise np.linalg.LinAlgError(f"zero pivot in column {j} without pivoting")
            for i in range(j + 1, min(j + KL + 1, n)):
                factor = col[KU + i - j] = col[KU + i - j] / pivot
                for m in range(j + 1, min(j + KU + 1, n)):
                    cols[m][KU + i - m] -= factor * cols[m][KU + j - m]
        lu = np.array(cols).T                # L below row KU, U from row KU up
        return cls._from_lu(lu[KU:], lu[:KU + 1])

    @classmethod
    def _from_lu(cls, lower: np.ndarray, upper: np.ndarray) -> "BandLU":
        """From unit ``L`` (dtbsv lower layout) and ``U`` (dtbsv upper layout, diagonal in
        row ``KU``): split ``U = D V``."""
        upper = np.array(upper)
        diagonal, n = upper[KU].copy(), upper.shape[1]
        for d in range(1, KU + 1):              # V = D^-1 U: row i of U divided by U[i, i]
            upper[KU - d, d:] /= diagonal[: n - d]
        return cls(lower, diagonal, upper)

    def solve_in_place(self, x: np.ndarray) -> np.ndarray:
        """Overwrite ``x`` by ``A^-1 x`` (``x`` must be a contiguous float64 vector)."""
        blas.dtbsv(KL, self.lower, x, lower=1, diag=1, overwrite_x=1)
        x *= self.inv_diagonal
        blas.dtbsv(KU, self.upper, x, diag=1, overwrite_x=1)
        return x


class BandUL(_BandFactors):
    """``A = U D L`` without pivoting (unit upper ``U``, diagonal, unit lower ``L``): the LU
    factors of ``J A J`` read in the original order, so elimination runs from the last row up.

    Trailing blocks of the factors are the factors of ``A``'s trailing block, as leading
    blocks are for :class:`BandLU`.
    """

    @classmethod
    def factor(cls, ab: np.ndarray) -> "BandUL":
        """Factor band storage ``ab`` from the last row up, without pivoting."""
        # partial pivoting would swap rows in the reversed order although none is needed
        flipped = BandLU.unpivoted(reversed_band(ab))
        # (J L J)[i, j] = L[n-1-i, n-1-j]: flipping both axes of a lower band gives an upper one
        return cls(flipped.upper[::-1, ::-1], flipped.diagonal[::-1], flipped.lower[::-1, ::-1])

    def solve_in_place(self, x: np.ndarray) -> np.ndarray:
        """Overwrite ``x`` by ``A^-1 x`` (``x`` must be a contiguous float64 vector)."""
        blas.dtbsv(KU, self.upper, x, diag=1, overwrite_x=1)
        x *= self.inv_diagonal
        blas.dtbsv(KL, self.lower, x, lower=1, diag=1, overwrite_x=1)
        return x
