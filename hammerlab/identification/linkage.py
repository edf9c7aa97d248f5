"""Flat clusters of an average-linkage (UPGMA) hierarchy cut at a distance.

`average_linkage_clusters` gives the partition that ``scipy.cluster.hierarchy``'s
``fcluster(linkage(y, method="average"), t=cutoff, criterion="distance")`` gives, without
importing ``scipy.cluster`` (which, with the ``scipy.spatial`` it pulls in, costs about
90 ms of start-up to every ``hammerlab run``).

Method: the nearest-neighbour chain (Benzecri 1982; Murtagh 1983; Muellner, "Modern
hierarchical, agglomerative clustering algorithms", arXiv:1109.2378, 2011), O(n^2) time on
an n x n matrix, each step one numpy operation on a row. From the first active cluster, the
chain follows nearest neighbours until two clusters are each other's nearest; they are
merged and the distances to the union follow the Lance-Williams rule of average linkage,
``d(k, i+j) = (n_i d(k, i) + n_j d(k, j)) / (n_i + n_j)``. Average linkage is reducible, so
the merges the chain finds are those of the textbook algorithm (always merge the closest
pair) and the heights are monotone; the flat clusters are the unions of all merges of height
``<= cutoff``.

Ties (equal distances) are broken as scipy's chain does (scan in index order, first
minimum; the previous chain element preferred when it is tied; the union takes the larger
index), and the update is evaluated in the same floating-point order, so even partitions
that depend on a tie, or a height equal to the cut-off, come out as scipy's. Once every
active cluster is known to be farther than ``cutoff`` from all others, which then holds
for good (an average of distances above the cut-off stays above it), the remaining merges
are not computed.
"""

from __future__ import annotations

import numpy as np

__all__ = ["average_linkage_clusters"]

_COMPACT_MIN = 64       # compact the matrix (drop merged rows) only above this size


def average_linkage_clusters(D, cutoff) -> np.ndarray:
    """Flat clusters of the average-linkage hierarchy of ``D`` cut at ``cutoff``.

    Parameters
    ----------
    D:
        Square distance matrix, (n, n), finite, non-negative. Only the strict upper
        triangle is read (as scipy reads the condensed vector ``D[np.triu_indices(n, 1)]``).
    cutoff:
        Two points share a cluster when they are joined by merges of height
        ``<= cutoff`` (``fcluster(..., criterion="distance")``).

    Returns
    -------
    labels:
        (n,) int, 1..n_clusters, numbered in the order of each cluster's lowest index (the
        partition is scipy's; its numbering is not).
    """
    D = np.asarray(D, dtype=float)
    if D.ndim != 2 or D.shape[0] != D.shape[1]:
        raise ValueError(f"D must be a square matrix, got shape {D.shape}")
    n = D.shape[0]
    cutoff = float(cutoff)
    W = np.triu(D, 1)
    if not np.all(np.isfinite(W)):
        raise ValueError("D must contain only finite distances")
    if n < 2:
        return np.ones(n, dtype=int)
    W = W + W.T
    np.fill_diagonal(W, np.inf)
    if not W.min() <= cutoff:                    # no merge at or below the cut-off
        return np.arange(1, n + 1)

    ids = list(range(n))                         # original index of each row of W
    size = [1] * n                               # 0: merged into another cluster
    far = [False] * n                            # all its distances > cutoff, for good
    n_active = n
    n_open = n                                   # active clusters not known to be far
    parent = list(range(n))                      # union-find over the merges <= cutoff
    buf = np.empty(n)

    def find(i):
        root = i
        while parent[root] != root:
            root = parent[root]
        while parent[i] != root:
            parent[i], i = root, parent[i]
        return root

    chain: list[int] = []                        # rows of W
    first = 0                                    # lowest active row (only increases)
    for _ in range(n - 1):
        if n_active <= W.shape[0] // 2 and W.shape[0] > _COMPACT_MIN:
            # drop the merged rows and columns; the order, hence tie-breaking, is kept
            keep = [r for r, s in enumerate(size) if s]
            row_of = {r: i for i, r in enumerate(keep)}
            W = W[np.ix_(keep, keep)]
            ids = [ids[r] for r in keep]
            size = [size[r] for r in keep]
            far = [far[r] for r in keep]
            chain = [row_of[r] for r in chain]
            buf = buf[:len(keep)]
            first = 0
        if not chain:
            while size[first] == 0:
                first += 1
            chain.append(first)
        while True:
            x = chain[-1]
            row = W[x]
            y = int(row.argmin())                # first of the tied minima
            h = row[y]
            prev = chain[-2] if len(chain) > 1 else -1
            if prev >= 0 and row[prev] <= h:     # the previous element wins a tie
                y, h = prev, row[prev]
            if h > cutoff and not far[x]:
                far[x] = True
                n_open -= 1
            if y == prev:                        # x and y: each other's nearest
                break
            chain.append(y)
        del chain[-2:]
        if x > y:
            x, y = y, x                          # the union takes the larger index
        nx, ny = size[x], size[y]
        n_open -= (not far[x]) + (not far[y])
        # (nx d(k, x) + ny d(k, y)) / (nx + ny), in this order of operations (a product
        # by a size of 1 is exact, so it is skipped)
        new = W[y]
        add = W[x]
        if nx != 1:
            add = np.multiply(add, float(nx), out=buf)
        if ny != 1:
            new *= float(ny)
        new += add
        new /= float(nx + ny)
        new[y] = np.inf
        W[:, y] = new
        W[:, x] = np.inf                         # row x is never read again
        size[x] = 0
        size[y] = nx + ny
        n_active -= 1
        if h <= cutoff:
            far[y] = False
            n_open += 1
            rx, ry = find(ids[x]), find(ids[y])
            if rx != ry:
                parent[max(rx, ry)] = min(rx, ry)   # root: the lowest index
        else:
            far[y] = True                        # both halves were far
        if n_open == 0:
            break
    roots = np.array([find(i) for i in range(n)])
    return np.unique(roots, return_inverse=True)[1].reshape(n) + 1
