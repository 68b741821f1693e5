"""The Cholesky factorisation of the estimators' compiled kernels: LAPACK's dpotrf, called from
numba ``@njit(cache=True)`` code through numba's own LAPACK binding (``numba_xxpotrf``, the one
``np.linalg.cholesky`` calls; it reaches scipy's LAPACK). ``np.linalg.cholesky`` itself would
allocate its result on every call; this factorises in place, in preallocated work.

``cholesky_lower(A)``: A (n x n, C order, its lower triangle read) <- L with A = L L^T in its
lower triangle, the upper triangle left as it was; False when A is not positive definite
(LAPACK's info > 0: a pivot not positive), and where a pivot came out NaN or infinite (OpenBLAS's
dpotrf passes a NaN pivot, which compares false with 0; the compiled loop it replaced refused
it, and so does this, from the diagonal of L, O(n)). A row-major lower triangle is a column-major
upper one, so dpotrf runs with uplo 'U' (A = U^T U, U = L^T). Its cost against the compiled
loop it replaced: docs/adaptive_control.md (the tracked ||P||).
"""
from __future__ import annotations

import math

from numba import njit, types
from numba.np.linalg import ensure_lapack

ensure_lapack()  # scipy's LAPACK, which numba's binding calls
_DPOTRF = types.ExternalFunction("numba_xxpotrf", types.intc(
    types.char, types.char, types.intp, types.CPointer(types.float64), types.intp))
_DOUBLE, _UPPER = ord("d"), ord("U")


@njit(cache=True)
def cholesky_lower(A):
    """A <- L (lower triangle) with A = L L^T; False when A is not positive definite or a
    pivot is not finite."""
    n = A.shape[0]
    if _DPOTRF(_DOUBLE, _UPPER, n, A.ctypes, n) != 0:
        return False
    for i in range(n):
        if not 0.0 < A[i, i] < math.inf:
            return False
    return True
