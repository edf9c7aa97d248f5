"""Automatic selection of physical poles from the poles of every model order.

A three-stage clustering in the spirit of Reynders, Houbrechts & De Roeck, "Fully automated
(operational) modal analysis", MSSP 29, 2012, 228-250, with no threshold to tune per test:

1. **Hard rejection** (physics): a pole whose natural frequency is outside the band, or
   whose damping ratio, once the exponential window is removed, is ``<= 0`` (the decay is
   slower than the window alone imposes) or ``>= ZETA_MAX`` (0.5: no structural mode of a
   hammer test is that damped; computational poles are) is dropped.
2. **Clearing the diagram**: each remaining pole gets the distance
   ``d = |lambda_i - lambda_j| / max|lambda| + 1 - MAC(l_i, l_j)`` to its nearest pole at an
   adjacent order (`stabilization.nearest_neighbour_distance`). Physical poles recur from
   order to order (small ``d``), computational ones do not. The poles are split in two by
   an exact 1-D 2-means of ``log10 d``; the low group is "possibly physical".
3. **Columns**: hierarchical clustering (average linkage) of the possibly physical poles
   with the same distance, two poles of one order never linked (distance + 1); the tree is
   cut at ``10^(mean + 2 std)`` of ``log10 d`` of the possibly physical poles (Reynders et
   al. 2012, sec. 3.3, on a log scale: the distances spread over decades): poles closer
   than the scatter of a recurring pole belong to one mode
   (``scipy.cluster.hierarchy.linkage(method="average")`` cut by
   ``fcluster(criterion="distance")``).
   Within a cluster one pole per order is kept (the nearest to the cluster median).
4. **Columns that are modes**: a physical mode recurs over many orders. A cluster is kept
   when it holds at least ``max(MIN_CLUSTER, c / 2)`` poles, ``c`` being the number of
   orders at which a pole of the cluster's frequency could exist (orders from the cluster's
   lowest order up to the highest computed), so a mode that needs a high order to appear is
   not penalised against one that is there from the start.
5. **Representative**: the median pole of the cluster (median decay rate and damped
   frequency), the participation factor of the member nearest to it, and the cluster size.

The representatives are starting values: `hammerlab.identification.refine` refines them and
`hammerlab.identification.wideband` applies the checks that need the residues (modal phase
collinearity, a coherent residue).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..arrays import readonly
from .polymax import pole_to_modal
from .stabilization import nearest_neighbour_distance, pole_distance

__all__ = ["Selection", "select_poles", "two_means_split", "half_power_bandwidth_hz",
           "background_poles", "ZETA_MAX", "MIN_CLUSTER", "MERGE_REL", "RESOLVE_SIGMAS"]

ZETA_MAX = 0.5
MIN_CLUSTER = 3
#: two poles closer than this (relative), or than RESOLVE_SIGMAS combined standard
#: deviations, are one
MERGE_REL = 1e-4
RESOLVE_SIGMAS = 2.0
_SAME_ORDER_PENALTY = 1.0


@dataclass(frozen=True)
class Selection:
    """Automatically selected poles and how they were found.

    Attributes
    ----------
    pole_rad_s:
        Representative pole of each selected cluster (window removed), rad/s, (n_sel,).
    participation:
        Its participation factor, (n_sel, n_ref) complex, unit norm.
    cluster_size:
        Poles (one per order) in each selected cluster, (n_sel,).
    first_order:
        Lowest model order in each selected cluster, (n_sel,).
    pole_cluster:
        For every input pole: index of the selected cluster it belongs to, or -1,
        (n_poles,).
    possibly_physical:
        For every input pole: it passed stages 1-2, (n_poles,) bool.
    cutoff_distance:
        The clustering cut-off of stage 3 (dimensionless).
    """

    pole_rad_s: np.ndarray
    participation: np.ndarray
    cluster_size: np.ndarray
    first_order: np.ndarray
    pole_cluster: np.ndarray
    possibly_physical: np.ndarray
    cutoff_distance: float

    def __post_init__(self):
        for name in ("pole_rad_s", "participation", "cluster_size", "first_order",
                     "pole_cluster", "possibly_physical"):
            object.__setattr__(self, name, readonly(getattr(self, name)))


def two_means_split(x) -> float:
    """Exact 1-D 2-means: the threshold between the two groups of ``x`` minimising the
    within-group sum of squares (midpoint of the gap). ``x`` needs >= 2 distinct values;
    otherwise +inf (everything in the low group)."""
    x = np.sort(np.asarray(x, dtype=float).ravel())
    x = x[np.isfinite(x)]
    if x.size < 2 or x[0] == x[-1]:
        return float("inf")
    n = x.size
    c1 = np.cumsum(x)
    c2 = np.cumsum(x * x)
    k = np.arange(1, n)                      # left group = x[:k]
    left = c2[k - 1] - c1[k - 1] ** 2 / k
    rc1 = c1[-1] - c1[k - 1]
    rc2 = c2[-1] - c2[k - 1]
    right = rc2 - rc1 ** 2 / (n - k)
    best = int(np.argmin(left + right))
    return float(0.5 * (x[best] + x[best + 1]))


def select_poles(order, pole_rad_s, participation, *, band_hz, orders=None) -> Selection:
    """Select the physical poles of a stabilization diagram (module doc, stages 1-5).

    Parameters
    ----------
    order:
        Model order of each pole, (n_poles,) int.
    pole_rad_s:
        Poles with the exponential window already removed, rad/s, (n_poles,) complex.
    participation:
        Participation factors, (n_poles, n_ref) complex.
    band_hz:
        ``(f1, f2)``: the band whose modes are wanted, Hz.
    orders:
        All orders that were computed (default: those present in ``order``).

    Returns
    -------
    Selection
    """
    order = np.asarray(order)
    lam = np.asarray(pole_rad_s, dtype=complex)
    part = np.asarray(participation, dtype=complex)
    f1, f2 = (float(v) for v in band_hz)
    if not 0 <= f1 < f2:
        raise ValueError(f"band_hz={band_hz!r} must be 0 <= f1 < f2 Hz")
    all_orders = np.unique(order) if orders is None else np.unique(np.asarray(orders))
    n = lam.size
    fn, zeta = pole_to_modal(lam)
    # stage 1: physics
    ok = (fn >= f1) & (fn <= f2) & (zeta > 0) & (zeta < ZETA_MAX)
    empty = Selection(np.zeros(0, complex), np.zeros((0, part.shape[1]), complex),
                      np.zeros(0, int), np.zeros(0, int), np.full(n, -1),
                      np.zeros(n, bool), float("nan"))
    if ok.sum() < 2:
        return empty
    idx = np.flatnonzero(ok)
    # stage 2: recurrence over orders
    d = nearest_neighbour_distance(order[idx], lam[idx], part[idx])
    logd = np.log10(np.maximum(d, 1e-16))
    split = two_means_split(logd)
    keep = logd <= split
    phys = idx[keep]
    possibly = np.zeros(n, bool)
    possibly[phys] = True
    if phys.size < 2:
        return Selection(empty.pole_rad_s, empty.participation, empty.cluster_size,
                         empty.first_order, empty.pole_cluster, possibly, float("nan"))
    dk = d[keep]
    dk = dk[np.isfinite(dk)]
    ld = np.log10(np.maximum(dk, 1e-16))
    cutoff = float(10 ** (np.mean(ld) + 2.0 * np.std(ld)))
    # stage 3: hierarchical clustering
    D = pole_distance(lam[phys][:, None], part[phys][:, None, :],
                      lam[phys][None, :], part[phys][None, :, :])
    same = order[phys][:, None] == order[phys][None, :]
    D = np.where(same, D + _SAME_ORDER_PENALTY, D)
    np.fill_diagonal(D, 0.0)
    from scipy.cluster.hierarchy import fcluster, linkage
    from scipy.spatial.distance import squareform
    labels = fcluster(linkage(squareform(np.maximum(D, 0.0), checks=False), method="average"),
                      cutoff, criterion="distance")
    pole_cluster = np.full(n, -1)
    reps, parts, sizes, firsts = [], [], [], []
    max_order = int(all_orders.max())
    for lab in np.unique(labels):
        members = phys[labels == lab]
        # one pole per order: the nearest to the cluster median
        med = np.median(lam[members].real) + 1j * np.median(lam[members].imag)
        chosen = []
        for q in np.unique(order[members]):
            mq = members[order[members] == q]
            chosen.append(mq[np.argmin(np.abs(lam[mq] - med))])
        chosen = np.array(chosen)
        q_first = int(order[chosen].min())
        possible = int(np.sum((all_orders >= q_first) & (all_orders <= max_order)))
        if chosen.size < max(MIN_CLUSTER, 0.5 * possible):
            continue
        rep = np.median(lam[chosen].real) + 1j * np.median(lam[chosen].imag)
        k = chosen[np.argmin(np.abs(lam[chosen] - rep))]
        pole_cluster[chosen] = len(reps)
        reps.append(rep)
        parts.append(part[k])
        sizes.append(chosen.size)
        firsts.append(q_first)
    if not reps:
        return Selection(empty.pole_rad_s, empty.participation, empty.cluster_size,
                         empty.first_order, pole_cluster, possibly, cutoff)
    reps = np.array(reps)
    order_f = np.argsort(np.abs(reps))
    remap = np.full(len(reps) + 1, -1)
    remap[order_f] = np.arange(len(reps))
    pole_cluster = np.where(pole_cluster >= 0, remap[pole_cluster], -1)
    return Selection(pole_rad_s=reps[order_f], participation=np.array(parts)[order_f],
                     cluster_size=np.array(sizes)[order_f],
                     first_order=np.array(firsts)[order_f], pole_cluster=pole_cluster,
                     possibly_physical=possibly, cutoff_distance=cutoff)


def half_power_bandwidth_hz(lam, df):
    """Half-power bandwidth ``2 zeta f_n`` (Hz) of each pole ``lam`` (rad/s), at least two
    lines of spacing ``df`` (Hz)."""
    fn, zeta = pole_to_modal(lam)
    return np.maximum(2.0 * zeta * fn, 2.0 * df)


def background_poles(lam_top, lam_sel, df, band):
    """The background poles: those of ``lam_top`` (the highest order, rad/s) that are not
    near a selected pole of ``lam_sel`` (within its half-power bandwidth) and whose
    frequency is within the ``band`` (Hz) widened by half: the rest of the rational model
    that fits the data, so that the selected poles are refined against a complete model
    (`wideband` module doc 6a)."""
    if lam_top.size == 0:
        return lam_top
    fn = pole_to_modal(lam_top)[0]
    keep = (fn >= 0.5 * band[0]) & (fn <= 1.5 * band[1]) & (lam_top.imag > 0)
    if lam_sel.size:
        fs = pole_to_modal(lam_sel)[0]
        bw = half_power_bandwidth_hz(lam_sel, df)
        near = np.abs(fn[:, None] - fs[None, :]) <= bw[None, :]
        keep &= ~near.any(axis=1)
    return lam_top[keep]
