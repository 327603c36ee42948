"""Band matrices of the rail: row storage, assembly from element blocks, no-pivot LU, solves.

Storage is by rows, ``R[i, q] = A[i, i + q - HALF]`` for ``q = 0 .. 2 HALF`` (half-bandwidth
``HALF = 3``: two DOFs per node, neighbouring nodes coupled), so every row of a product or a
factorisation is one contiguous run of seven numbers. Factors share the layout: ``F[i, q]``
holds ``L[i, i + q - 3]`` for ``q < 3`` (unit lower ``L``, diagonal implied) and
``U[i, i + q - 3]`` for ``q >= 3``; ``inv[i] = 1 / U[i, i]``.

The LU is Doolittle's, without pivoting: the effective Newmark matrix of a beam with
length-scaled rotations is dominated by its bending and mass parts, so no row swap is needed
(a pivot below ``PIVOT_RTOL`` times its row's size is reported, never silently used). Row
``j`` of ``U`` and column ``j`` of ``L`` depend only on rows and columns ``<= j`` of ``A``
and on earlier factors, so after a change confined to rows and columns ``>= k`` the
factorisation restarts at ``k`` and gives the same bits as a full one.
"""
from __future__ import annotations

import numpy as np

from ._jit import jit

HALF = 3
WIDTH = 2 * HALF + 1
#: A pivot smaller than this times the 1-norm of its row of A counts as zero.
PIVOT_RTOL = 1e-13


@jit
def assemble_rows(band, blocks, free, first, last):
    """Rows ``first..last`` of ``band`` := sum of element blocks ``(elements, 4, 4)``.

    Element ``e`` holds DOFs ``2e .. 2e+3``; entries in a row or column with ``free == 0``
    (clamped DOFs) are left out.
    """
    elements = blocks.shape[0]
    band[first:last + 1, :] = 0.0
    for e in range(max(0, (first - 2) // 2), min(elements - 1, last // 2) + 1):
        for a in range(4):
            i = 2 * e + a
            if i < first or i > last or free[i] == 0.0:
                continue
            for b in range(4):
                if free[2 * e + b] != 0.0:
                    band[i, 2 * e + b - i + HALF] += blocks[e, a, b]


@jit
def factor_from(a, lu, inv, first):
    """Doolittle LU of band ``a`` into ``lu``/``inv`` for rows ``>= first`` (earlier rows of
    the factors are kept). Returns the column of a zero pivot, or -1."""
    n = a.shape[0]
    for j in range(first, n):
        for m in range(j, min(j + HALF, n - 1) + 1):          # row j of U
            s = a[j, m - j + HALF]
            for p in range(max(0, m - HALF), j):
                s -= lu[j, p - j + HALF] * lu[p, m - p + HALF]
            lu[j, m - j + HALF] = s
        pivot, size = lu[j, HALF], 0.0
        for q in range(WIDTH):
            size += abs(a[j, q])
        if not abs(pivot) > PIVOT_RTOL * size:
            return j
        inv[j] = 1.0 / pivot
        for i in range(j + 1, min(j + HALF, n - 1) + 1):      # column j of L
            s = a[i, j - i + HALF]
            for p in range(max(0, i - HALF), j):
                s -= lu[i, p - i + HALF] * lu[p, j - p + HALF]
            lu[i, j - i + HALF] = s * inv[j]
    return -1


@jit
def solve_in_place(lu, inv, x, first):
    """Overwrite ``x`` by ``A^-1 x`` from the factors; ``x`` must be zero before ``first``
    (a unit vector at ``first`` skips the empty part of the forward sweep)."""
    n = x.shape[0]
    for i in range(first + 1, n):
        s = x[i]
        for p in range(max(first, i - HALF), i):
            s -= lu[i, p - i + HALF] * x[p]
        x[i] = s
    for i in range(n - 1, -1, -1):
        s = x[i]
        for m in range(i + 1, min(i + HALF, n - 1) + 1):
            s -= lu[i, m - i + HALF] * x[m]
        x[i] = s * inv[i]


@jit
def matvec_add(band, x, scale, out):
    """``out += scale * A x`` for band ``A``."""
    n = x.shape[0]
    for i in range(n):
        s = 0.0
        for q in range(max(0, HALF - i), min(WIDTH, n + HALF - i)):
            s += band[i, q] * x[i + q - HALF]
        out[i] += scale * s


@jit
def unit_responses(lu, inv, contact_dofs, responses, compliance):
    """Rail responses to a unit force at each contact DOF and their compliance matrix.

    ``responses[w]`` := ``A^-1 e_{c_w}`` (m/N per DOF); ``compliance[a, b]`` := rail
    deflection at contact DOF ``c_a`` per newton at ``c_b`` (down +).
    """
    for w in range(contact_dofs.shape[0]):
        responses[w, :] = 0.0
        responses[w, contact_dofs[w]] = 1.0
        solve_in_place(lu, inv, responses[w], contact_dofs[w])
    for a in range(contact_dofs.shape[0]):
        for b in range(contact_dofs.shape[0]):
            compliance[a, b] = responses[b, contact_dofs[a]]


@jit
def superpose(u, responses, forces):
    """``u += sum_w forces[w] * responses[w]``: the contact forces (N, pushing the rail down)
    added to the free response."""
    for w in range(forces.shape[0]):
        for i in range(u.shape[0]):
            u[i] += forces[w] * responses[w, i]


def to_lapack(band: np.ndarray) -> np.ndarray:
    """The same matrix in LAPACK ``(l + u + 1, n)`` band layout (``scipy.linalg.solve_banded``)."""
    n = band.shape[0]
    ab = np.zeros((WIDTH, n))
    for q in range(WIDTH):                      # A[i, i + q - HALF] -> ab[2 HALF - q, i + q - HALF]
        i = np.arange(max(0, HALF - q), min(n, n + HALF - q))
        ab[2 * HALF - q, i + q - HALF] = band[i, q]
    return ab
