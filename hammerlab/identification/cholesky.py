"""Cholesky factor and solve of the identification's small normal matrices, by LAPACK's
``dpotrf``/``dpotrs`` directly.

`scipy.linalg.cho_factor` and `cho_solve` call the same two routines, but through SciPy's
batching and array-API wrappers: 6 and 11 us of Python per call on this machine against
2.4 and 5.2 us for the routines themselves (30 x 30, 14 right-hand sides). The maximum-
likelihood refinement makes about 600 such calls per test3 identification. The results
are the same bits (tested).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg.lapack import dpotrf, dpotrs

__all__ = ["factor", "solve"]


def factor(G: np.ndarray, lower: bool = False) -> np.ndarray:
    """The Cholesky factor of the symmetric positive definite ``G`` (float64), upper
    (``G = U^T U``) or lower; `numpy.linalg.LinAlgError` if ``G`` is not positive
    definite. Only the chosen triangle is meaningful (the other holds ``G``'s entries)."""
    c, info = dpotrf(G, lower=lower, clean=False, overwrite_a=False)
    if info > 0:
        raise np.linalg.LinAlgError(f"matrix not positive definite (leading minor {info})")
    if info < 0:
        raise ValueError(f"dpotrf: illegal argument {-info}")
    return c


def solve(c: np.ndarray, b: np.ndarray, lower: bool = False) -> np.ndarray:
    """``G^-1 b`` from `factor`'s ``c`` of ``G`` (``b`` a vector or a matrix of columns)."""
    x, info = dpotrs(c, b, lower=lower)
    if info != 0:
        raise ValueError(f"dpotrs: illegal argument {-info}")
    return x
