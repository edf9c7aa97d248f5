"""The linear assignment problem (`linear_sum_assignment`): a one-to-one pairing of rows and
columns of a cost matrix with the least total cost, by the Hungarian method with
shortest augmenting paths and dual potentials (Kuhn 1955; the O(n^2 m) form of
Jonker & Volgenant 1987).

hammerlab's matrices are small (table rows x modes, tens at most); scipy's
`scipy.optimize.linear_sum_assignment` solves the same problem, but importing
`scipy.optimize` for it cost `hammerlab run` 0.14 s of its start-up (scipy.optimize pulls
in its linear-programming, sparse and spatial modules). The tests check this against
scipy on random, rectangular and tied matrices.
"""

from __future__ import annotations

import numpy as np

__all__ = ["linear_sum_assignment"]


def linear_sum_assignment(cost) -> tuple[np.ndarray, np.ndarray]:
    """``(rows, cols)``, rows increasing: the pairing of min(n_rows, n_cols) rows and
    columns of the finite ``cost`` matrix (n_rows x n_cols) with the least total cost, as
    `scipy.optimize.linear_sum_assignment` returns it."""
    C = np.asarray(cost, dtype=float)
    if C.ndim != 2:
        raise ValueError(f"cost must be a matrix, got shape {C.shape}")
    if not np.all(np.isfinite(C)):
        raise ValueError("cost matrix must be finite")
    transposed = C.shape[0] > C.shape[1]
    if transposed:
        C = C.T
    n, m = C.shape
    if n == 0:
        empty = np.zeros(0, dtype=np.intp)
        return empty, empty
    # 1-based columns with a virtual column 0 (the row being inserted), as in the classic
    # formulation: p[j] = the row (1-based) holding column j, 0 free
    u = np.zeros(n + 1)
    v = np.zeros(m + 1)
    p = np.zeros(m + 1, dtype=np.intp)
    way = np.zeros(m + 1, dtype=np.intp)
    for i in range(1, n + 1):
        p[0] = i
        j0 = 0
        minv = np.full(m + 1, np.inf)
        used = np.zeros(m + 1, dtype=bool)
        while True:
            used[j0] = True
            i0 = p[j0]
            free = ~used
            free[0] = False
            cur = C[i0 - 1] - u[i0] - v[1:]
            better = free[1:] & (cur < minv[1:])
            minv[1:][better] = cur[better]
            way[1:][better] = j0
            cand = np.where(free[1:], minv[1:], np.inf)
            j1 = int(np.argmin(cand)) + 1
            delta = cand[j1 - 1]
            u[p[used]] += delta
            v[used] -= delta
            minv[free] -= delta
            j0 = j1
            if p[j0] == 0:
                break
        while j0:                       # augment along the path back to the virtual column
            j1 = way[j0]
            p[j0] = p[j1]
            j0 = j1
    cols = np.flatnonzero(p[1:])        # columns holding a row (0-based)
    rows = p[1:][cols] - 1
    if transposed:
        rows, cols = cols, rows
    order = np.argsort(rows, kind="stable")
    return rows[order].astype(np.intp), cols[order].astype(np.intp)
