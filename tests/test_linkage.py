"""`identification.linkage.average_linkage_clusters` against scipy's average linkage +
``fcluster(criterion="distance")`` (the reference it replaces; scipy is only imported here).

Partitions are compared as sets of frozensets of indices (the label numbering differs).
Cases: random point clouds on a line, in the plane and in the complex plane (n = 2..400),
distances with many ties (integer grids, distances drawn from a few values), duplicated
points (zero distances), well separated groups, stabilization-like pole distances as
`selection` builds them; cut-offs below the smallest and above the largest distance, at
quantiles of the distances, and exactly at merge heights of scipy's tree.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from scipy.cluster.hierarchy import fcluster, linkage

from hammerlab.identification import selection
from hammerlab.identification.linkage import average_linkage_clusters
from hammerlab.identification.polymax import modal_to_pole
from hammerlab.identification.stabilization import pole_distance

SIZES = (2, 3, 4, 5, 6, 7, 8, 10, 13, 17, 25, 40, 64, 100, 150, 250, 400)


def partition(labels):
    groups = {}
    for i, lab in enumerate(np.asarray(labels).tolist()):
        groups.setdefault(lab, []).append(i)
    return {frozenset(g) for g in groups.values()}


def reference(D, cutoff):
    iu = np.triu_indices(D.shape[0], 1)
    Z = linkage(D[iu], method="average")
    return fcluster(Z, t=cutoff, criterion="distance"), Z


def cutoffs_for(D, Z, rng):
    """Below the smallest and above the largest distance, quantiles of the distances,
    exact merge heights and midpoints between consecutive heights."""
    d = D[np.triu_indices(D.shape[0], 1)]
    h = np.unique(Z[:, 2])
    out = [d.min() - 1.0, d.min() * 0.5, d.max(), d.max() * 2 + 1.0]
    out += list(np.quantile(d, [0.01, 0.05, 0.2, 0.5]))
    out += list(rng.choice(h, size=min(h.size, 4), replace=False))
    if h.size > 1:
        k = rng.integers(0, h.size - 1, size=min(h.size - 1, 3))
        out += list(0.5 * (h[k] + h[k + 1]))
    return out


def check(D, rng, cutoffs=None):
    """Compare with scipy at several cut-offs; return the number of comparisons."""
    D = np.asarray(D, dtype=float)
    _, Z = reference(D, 0.0)
    cuts = cutoffs_for(D, Z, rng) if cutoffs is None else cutoffs
    for c in cuts:
        ref = fcluster(Z, t=c, criterion="distance")
        got = average_linkage_clusters(D, c)
        assert got.shape == (D.shape[0],)
        assert partition(got) == partition(ref), (D.shape[0], c)
        # numbering: 1..k in the order of each cluster's lowest index
        _, first = np.unique(got, return_index=True)
        assert np.array_equal(np.unique(got), np.arange(1, len(first) + 1))
        assert np.all(np.diff(first) > 0)
    return len(cuts)


def dist(points):
    p = np.asarray(points)
    if np.iscomplexobj(p) or p.ndim == 1:
        return np.abs(p[:, None] - p[None, :])
    return np.sqrt(((p[:, None, :] - p[None, :, :]) ** 2).sum(-1))


@pytest.mark.parametrize("kind", ["line", "plane", "complex"])
def test_random_point_clouds(kind):
    rng = np.random.default_rng({"line": 1, "plane": 2, "complex": 3}[kind])
    count = 0
    for n in SIZES:
        for _ in range(3 if n <= 100 else 1):
            if kind == "line":
                p = rng.standard_normal(n) * rng.uniform(0.1, 10)
            elif kind == "plane":
                p = rng.standard_normal((n, 2)) * rng.uniform(0.5, 2, size=2)
            else:
                p = rng.standard_normal(n) + 1j * rng.exponential(1.0, n)
            count += check(dist(p), rng)
    assert count > 300


def test_ties_integer_grids_and_few_distinct_values():
    rng = np.random.default_rng(4)
    for n in SIZES:
        # points on an integer grid: many equal distances
        g = rng.integers(0, max(2, int(np.sqrt(n)) + 1), size=(n, 2)).astype(float)
        check(np.abs(g[:, None, :] - g[None, :, :]).sum(-1), rng)     # city block
        check(dist(g), rng)
        # symmetric matrices with entries from {1, 2, 3} (not a metric)
        A = rng.integers(1, 4, size=(n, n)).astype(float)
        A = np.triu(A, 1)
        A = A + A.T
        check(A, rng, cutoffs=[0.5, 1.0, 1.25, 1.5, 2.0, 2.5, 3.0, 3.5])
        # all distances equal
        E = np.ones((n, n)) - np.eye(n)
        check(E, rng, cutoffs=[0.0, 0.999, 1.0, 2.0])
    # the classic tie where the partition depends on the order of the merges
    T = np.array([[0, 1, 3], [1, 0, 1], [3, 1, 0]], float)
    check(T, rng, cutoffs=[0.5, 1.0, 1.5, 2.0, 2.5])


def test_duplicated_points_zero_distances():
    rng = np.random.default_rng(5)
    for n in SIZES:
        base = rng.standard_normal((max(1, n // 3), 2))
        p = base[rng.integers(0, base.shape[0], n)]
        D = dist(p)
        check(D, rng, cutoffs=[-1.0, 0.0, 1e-12, 0.1, 1.0, 100.0])
        check(D, rng)
    assert partition(average_linkage_clusters(np.zeros((5, 5)), 0.0)) == {frozenset(range(5))}


def test_well_separated_groups():
    rng = np.random.default_rng(6)
    for n_groups in (1, 2, 5, 20):
        sizes = rng.integers(1, 20, n_groups)
        centres = 1000.0 * rng.standard_normal((n_groups, 2))
        p = np.concatenate([c + rng.standard_normal((s, 2)) for c, s in zip(centres, sizes)])
        truth = np.repeat(np.arange(n_groups), sizes)
        perm = rng.permutation(p.shape[0])
        p, truth = p[perm], truth[perm]
        got = average_linkage_clusters(dist(p), 50.0)
        assert partition(got) == partition(truth)
        check(dist(p), rng)


def test_stabilization_like_pole_distances():
    """The matrices `selection` clusters: recurring poles with scatter plus spurious ones,
    Reynders' distance, +1 between poles of one order."""
    rng = np.random.default_rng(7)
    for trial in range(6):
        n_modes, n_orders = rng.integers(2, 8), rng.integers(10, 40)
        fn = np.sort(rng.uniform(50, 1000, n_modes))
        lam, order = [], []
        for q in range(n_orders):
            present = rng.random(n_modes) < 0.8
            true = modal_to_pole(fn[present], np.full(present.sum(), 0.02))
            true = true * (1 + 1e-4 * rng.standard_normal(true.size))
            junk = modal_to_pole(rng.uniform(50, 1000, 2), rng.uniform(0.01, 0.3, 2))
            lam += list(true) + list(junk)
            order += [q] * (true.size + 2)
        lam, order = np.array(lam), np.array(order)
        part = np.exp(2j * np.pi * rng.random((lam.size, 2)))
        D = pole_distance(lam[:, None], part[:, None, :], lam[None, :], part[None, :, :])
        D = np.where(order[:, None] == order[None, :], D + 1.0, D)
        np.fill_diagonal(D, 0.0)
        D = np.maximum(D, 0.0)
        check(D, rng, cutoffs=[1e-5, 1e-4, 5e-4, 1e-3, 1e-2, 0.1, 1.0, 1.5])


def test_input_checks_and_small_sizes():
    assert average_linkage_clusters(np.zeros((0, 0)), 1.0).shape == (0,)
    assert list(average_linkage_clusters(np.zeros((1, 1)), 1.0)) == [1]
    assert list(average_linkage_clusters(np.array([[0, 2.0], [2.0, 0]]), 1.0)) == [1, 2]
    assert list(average_linkage_clusters(np.array([[0, 2.0], [2.0, 0]]), 2.0)) == [1, 1]
    assert list(average_linkage_clusters(np.array([[0, 2.0], [2.0, 0]]), np.nan)) == [1, 2]
    with pytest.raises(ValueError):
        average_linkage_clusters(np.zeros((2, 3)), 1.0)
    with pytest.raises(ValueError):
        average_linkage_clusters(np.array([[0, np.inf], [np.inf, 0]]), 1.0)
    # only the upper triangle is read, as scipy reads the condensed vector
    U = np.array([[0, 1.0, 5.0], [9.0, 0, 1.0], [9.0, 9.0, 0]])
    assert partition(average_linkage_clusters(U, 1.0)) == partition(reference(U, 1.0)[0])


def _selection_case(seed):
    rng = np.random.default_rng(seed)
    orders, lams = [], []
    for q in range(1, 41):
        true = modal_to_pole([120.0, 300.0, 305.0, 800.0], [0.01, 0.02, 0.015, 0.01])
        true = true * (1 + 1e-5 * rng.standard_normal(4))
        junk = modal_to_pole(rng.uniform(50, 900, 4), rng.uniform(0.005, 0.3, 4))
        lams += list(true) + list(junk)
        orders += [q] * 8
    part = np.exp(2j * np.pi * 0.02 * rng.standard_normal((len(lams), 2)))
    return np.array(orders), np.array(lams), part


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_selection_unchanged_and_independent_of_label_numbering(monkeypatch, seed):
    """`select_poles` with the new clustering equals `select_poles` with scipy's, and with
    the labels renumbered at random."""
    order, lam, part = _selection_case(seed)
    kw = dict(band_hz=(40.0, 1000.0))
    new = selection.select_poles(order, lam, part, **kw)
    assert new.pole_rad_s.size >= 2

    def scipy_clusters(D, cutoff):
        return reference(np.asarray(D, float), cutoff)[0]

    rng = np.random.default_rng(seed)

    def shuffled(D, cutoff):
        lab = average_linkage_clusters(D, cutoff)
        perm = rng.permutation(lab.max()) + 17
        return perm[lab - 1]

    for fake in (scipy_clusters, shuffled):
        monkeypatch.setattr(selection, "average_linkage_clusters", fake)
        other = selection.select_poles(order, lam, part, **kw)
        for name in ("pole_rad_s", "participation", "cluster_size", "first_order",
                     "pole_cluster", "possibly_physical"):
            assert np.array_equal(getattr(new, name), getattr(other, name)), name
        assert new.cutoff_distance == other.cutoff_distance


def test_run_chain_does_not_import_scipy_cluster():
    code = ("import sys, hammerlab.virtual_test.chain, hammerlab.identification.selection; "
            "print(sorted(m for m in sys.modules if m.startswith('scipy.cluster')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]"
