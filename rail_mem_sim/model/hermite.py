"""Cubic Hermite beam element integrals.

Degrees of freedom per element: ``[w_1, l*theta_1, w_2, l*theta_2]``. The rotations are
scaled by the element length ``l`` so that all four shape functions are of order one; this
balances the assembled matrices (displacement and rotation rows of similar magnitude), which
lets the effective Newmark matrix be factorised without pivoting.

Shape functions on the local coordinate ``xi = (r - r_a) / l`` in ``[0, 1]``::

    N1 = 1 - 3 xi^2 + 2 xi^3     N2 = xi - 2 xi^2 + xi^3
    N3 = 3 xi^2 - 2 xi^3         N4 = -xi^2 + xi^3

Derivatives are taken with respect to the physical coordinate ``r`` (``d/dr = (1/l) d/dxi``).
"""
from __future__ import annotations

import numpy as np

#: Power-series coefficients of the shape functions: ``N_i(xi) = sum_k COEF[i, k] xi**k``.
COEF = np.array([
    [1.0, 0.0, -3.0, 2.0],
    [0.0, 1.0, -2.0, 1.0],
    [0.0, 0.0, 3.0, -2.0],
    [0.0, 0.0, -1.0, 1.0],
])

def _derivative(coef: np.ndarray) -> np.ndarray:
    """Coefficients of d/dxi of each row polynomial (same length, padded with zero)."""
    k = np.arange(1, coef.shape[1])
    out = np.zeros_like(coef)
    out[:, :-1] = coef[:, 1:] * k
    return out


_D1 = _derivative(COEF)
_D2 = _derivative(_D1)


def _product_integral(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Exact ``int_0^1 a_i(xi) b_j(xi) dxi`` for polynomial rows ``a``, ``b``."""
    k = np.arange(a.shape[1])
    hilbert = 1.0 / (k[:, None] + k[None, :] + 1.0)
    return a @ hilbert @ b.T


def element_integrals(length: float) -> dict[str, np.ndarray]:
    """Exact element integrals over one element of length ``length`` (m).

    Returns
    -------
    dict
        ``"NN"``: int N^T N dr (m), ``"NdN"``: int N^T N' dr (-), ``"dNdN"``:
        int N'^T N' dr (1/m), ``"ddNddN"``: int N''^T N'' dr (1/m^3). Entry ``[i, j]`` is
        ``int N_i X_j`` so ``NdN`` multiplies the nodal values of ``y`` to give ``int N y'``.
    """
    return {
        'NN': length * _product_integral(COEF, COEF),
        'NdN': _product_integral(COEF, _D1),
        'dNdN': _product_integral(_D1, _D1) / length,
        'ddNddN': _product_integral(_D2, _D2) / length**3,
    }

