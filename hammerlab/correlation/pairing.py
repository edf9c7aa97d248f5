"""Two sources side by side: their shared DOFs, the MAC matrix, the modes paired
one-to-one, and each pair's differences with their uncertainty.

**Shared DOFs** (`shared_dofs`): against the stage model, the DOFs of the other source
that the model reaches (`source.model_shapes_at`); between two data sets, DOFs at the same
point (positions within `source.SAME_POINT_M`) along the same or the opposite direction
(|cos| >= `SAME_DIRECTION`; an opposite one flips the component's sign), or, where a
position is unknown, the same DOF id.

**MAC** (`modal_metrics.mac_matrix`) of every mode of A with every mode of B over the
shared DOFs.

**Pairing** (`pair_modes`), the house rule of `comparison.matching`: a mode of B is a
partner of a mode of A only inside the partner gate (`matching.PARTNER_HZ` or
`matching.PARTNER_REL` of A's frequency, whichever is larger) and, where the shapes span
3 or more shared DOFs, with MAC >= `matching.TRACK_MAC`; the pairs are one-to-one, the
assignment (``scipy.optimize.linear_sum_assignment``, as `matching.track`) minimising
1 - MAC over 3 or more DOFs, the frequency distance over the gate otherwise.

**Differences** per pair (A - B): frequency (Hz and % of B), damping ratio (1), each with
the combined std ``sqrt(std_A^2 + std_B^2)`` of the sides whose std is known (NaN when
neither's is), and the difference in units of it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..comparison.matching import PARTNER_HZ, PARTNER_REL, TRACK_MAC
from ..modal_metrics import mac_matrix
from .source import SAME_POINT_M, ModalSource, model_shapes_at

__all__ = ["SAME_DIRECTION", "SharedDofs", "Correlation", "same_dof", "match_dofs",
           "shared_dofs", "pair_modes",
           "correlate", "table_rows"]

#: two DOFs at one point are the same DOF when their directions' |cos| reaches this
SAME_DIRECTION = 0.99
#: the fewest shared DOFs for the pairing by MAC (the house rule)
MAC_MIN_DOFS = 3


@dataclass(frozen=True)
class SharedDofs:
    """The DOF ids (A's) of the shared DOFs and each side's shapes over them
    (n_shared x n_modes, complex; None where a side has no shapes)."""

    dof_ids: tuple
    shapes_a: np.ndarray | None
    shapes_b: np.ndarray | None


@dataclass(frozen=True)
class Correlation:
    """A against B: the shared DOFs, the MAC matrix (n_a x n_b, None without shared DOFs
    or shapes), ``by`` (``"MAC"`` or ``"frequency"``), the pairs ``[(i, j)]`` and one row
    per mode of A and per unpaired mode of B (`rows`)."""

    a: ModalSource
    b: ModalSource
    shared: SharedDofs
    mac: np.ndarray | None
    by: str
    pairs: tuple
    rows: tuple


def _shapes_or_none(s: ModalSource, idx):
    return None if s.shapes is None else np.asarray(s.shapes)[list(idx)]


def same_dof(id_a, pos_a, dir_a, id_b, pos_b, dir_b) -> float | None:
    """+1 or -1 when two DOFs are the same (module doc: same point, same or opposite
    direction; the same id where a position is unknown), None otherwise."""
    pa, pb = np.asarray(pos_a, float), np.asarray(pos_b, float)
    if np.all(np.isfinite(pa)) and np.all(np.isfinite(pb)):
        c = float(np.dot(dir_a, dir_b))
        if np.linalg.norm(pa - pb) <= SAME_POINT_M and abs(c) >= SAME_DIRECTION:
            return float(np.sign(c))
        return None
    return 1.0 if str(id_a) == str(id_b) else None


def match_dofs(a, b) -> tuple:
    """(indices into A, indices into B, signs) of the DOFs two lists share; ``a`` and
    ``b`` are (ids, positions (n, 3), directions (n, 3)); each DOF of A takes the first
    DOF of B that is the same (`same_dof`)."""
    ia, ib, sign = [], [], []
    for i, (ida, pa, da) in enumerate(zip(*a)):
        for j, (idb, pb, db) in enumerate(zip(*b)):
            s = same_dof(ida, pa, da, idb, pb, db)
            if s is not None and j not in ib:
                ia.append(i), ib.append(j), sign.append(s)
                break
    return ia, ib, sign


def shared_dofs(a: ModalSource, b: ModalSource) -> SharedDofs:
    """The DOFs A and B share and their shapes there (module doc)."""
    if a.model is not None and b.model is not None:
        return SharedDofs((), None, None)
    if b.model is not None:
        idx, sb = model_shapes_at(b.model, a)
        return SharedDofs(tuple(a.dof_ids[i] for i in idx), _shapes_or_none(a, idx),
                          sb if idx else None)
    if a.model is not None:
        idx, sa = model_shapes_at(a.model, b)
        return SharedDofs(tuple(b.dof_ids[i] for i in idx), sa if idx else None,
                          _shapes_or_none(b, idx))
    ia, ib, sign = match_dofs((a.dof_ids, a.positions_m, a.directions),
                              (b.dof_ids, b.positions_m, b.directions))
    sb = _shapes_or_none(b, ib)
    if sb is not None:
        sb = sb * np.asarray(sign)[:, None]
    return SharedDofs(tuple(a.dof_ids[i] for i in ia), _shapes_or_none(a, ia), sb)


def pair_modes(frequency_a_hz, frequency_b_hz, mac=None) -> list:
    """``[(i, j)]``: modes of A paired one-to-one with modes of B by the house rule
    (module doc); ``mac`` (n_a, n_b) over 3 or more shared DOFs, or None (by frequency)."""
    fa = np.asarray(frequency_a_hz, float)
    fb = np.asarray(frequency_b_hz, float)
    if not fa.size or not fb.size:
        return []
    gate = np.maximum(PARTNER_HZ, PARTNER_REL * fa)[:, None]
    dist = np.abs(fa[:, None] - fb[None, :])
    ok = dist <= gate
    if mac is not None:
        ok &= np.asarray(mac) >= TRACK_MAC
        cost = 1.0 - np.asarray(mac, float)
    else:
        cost = dist / gate
    big = 1e6
    cost = np.where(ok, cost, big)
    from scipy.optimize import linear_sum_assignment
    r, c = linear_sum_assignment(cost)
    return sorted((int(i), int(j)) for i, j in zip(r, c) if cost[i, j] < big)


def _combined(*stds) -> float:
    v = [float(s) ** 2 for s in stds if np.isfinite(s)]
    return float(np.sqrt(sum(v))) if v else float("nan")


def _none(x):
    return None if x is None or not np.isfinite(x) else float(x)


def correlate(a: ModalSource, b: ModalSource) -> Correlation:
    """A against B (module doc)."""
    shared = shared_dofs(a, b)
    mac = None
    if shared.shapes_a is not None and shared.shapes_b is not None and shared.dof_ids:
        mac = mac_matrix(shared.shapes_a, shared.shapes_b)
    by_mac = mac is not None and len(shared.dof_ids) >= MAC_MIN_DOFS
    pairs = pair_modes(a.frequency_hz, b.frequency_hz, mac if by_mac else None)
    partner = dict(pairs)
    rows = []
    for i in range(a.n_modes):
        rows.append(_row(a, b, i, partner.get(i), mac, len(shared.dof_ids)))
    paired_b = {j for _, j in pairs}
    for j in range(b.n_modes):
        if j not in paired_b:
            rows.append(_row(a, b, None, j, mac, len(shared.dof_ids)))
    return Correlation(a, b, shared, mac, "MAC" if by_mac else "frequency", tuple(pairs),
                       tuple(rows))


def _row(a, b, i, j, mac, n_shared) -> dict:
    """One row of the correlation table (`files.CORRELATION_COLUMNS`)."""
    row = {"mode_a": None, "frequency_a_hz": None, "frequency_a_hz_std": None,
           "damping_a": None, "damping_a_std": None, "doubtful_a": None, "label_a": None,
           "mode_b": None, "frequency_b_hz": None, "frequency_b_hz_std": None,
           "damping_b": None, "damping_b_std": None, "doubtful_b": None, "label_b": None,
           "mac": None, "shared_dofs": n_shared, "difference_hz": None,
           "difference_hz_std": None, "difference_pct": None, "n_std": None,
           "damping_difference": None, "damping_difference_std": None}
    for side, s, k in (("a", a, i), ("b", b, j)):
        if k is None:
            continue
        row.update({f"mode_{side}": s.mode_numbers[k],
                    f"frequency_{side}_hz": float(s.frequency_hz[k]),
                    f"frequency_{side}_hz_std": _none(s.frequency_hz_std[k]),
                    f"damping_{side}": _none(s.damping_ratio[k]),
                    f"damping_{side}_std": _none(s.damping_ratio_std[k]),
                    f"doubtful_{side}": bool(s.doubtful[k]),
                    f"label_{side}": s.mode_labels[k] or None})
    if i is not None and j is not None:
        d = float(a.frequency_hz[i] - b.frequency_hz[j])
        sd = _combined(a.frequency_hz_std[i], b.frequency_hz_std[j])
        dz = float(a.damping_ratio[i] - b.damping_ratio[j])
        row.update(difference_hz=d, difference_hz_std=_none(sd),
                   difference_pct=100.0 * d / float(b.frequency_hz[j]),
                   n_std=abs(d) / sd if np.isfinite(sd) and sd > 0 else None,
                   damping_difference=_none(dz),
                   damping_difference_std=_none(_combined(a.damping_ratio_std[i],
                                                          b.damping_ratio_std[j])))
        if mac is not None:
            row["mac"] = float(mac[i, j])
    return row


def table_rows(corr: Correlation, table) -> list:
    """The paper's modal table (`comparison.table`) against the data set that a stage
    model is paired with: each model mode that has a partner carries the partner's
    frequency, and the one matcher assigns the rows (`matching.assign_rows`); rows as
    `matching.comparison_rows` gives them, with the data set's mode. Empty unless one
    side is a model."""
    from ..comparison.matching import assign_rows
    if corr.b.model is not None and corr.a.model is None:
        model, data, pairs = corr.b, corr.a, [(j, i) for i, j in corr.pairs]
    elif corr.a.model is not None and corr.b.model is None:
        model, data, pairs = corr.a, corr.b, list(corr.pairs)
    else:
        return []
    modes = model.model.modes
    data_of = {model.mode_numbers[m] - 1: d for m, d in pairs}
    measured = {k: (float(data.frequency_hz[d]), None) for k, d in data_of.items()}
    assignment = assign_rows(table, modes, measured=measured)
    mode_of = {mt.table.row: k for k, mt in assignment.row_of.items()}
    out = []
    for mt in assignment.matches:
        k = mode_of.get(mt.table.row)
        d = data_of.get(k) if k is not None else None
        out.append({"table_row": mt.table.row, "table_shape": mt.table.shape_text,
                    "table_simulation_hz": mt.table.simulation_hz,
                    "table_experiment_hz": mt.table.experiment_hz,
                    "model_mode": None if k is None else k + 1,
                    "model_hz": None if k is None else float(modes.frequency_hz[k]),
                    "data_mode": None if d is None else data.mode_numbers[d],
                    "frequency_hz": mt.frequency_hz, "error_pct": mt.error_pct,
                    "error_sim_pct": mt.error_sim_pct, "shape_agrees": mt.shape_ok})
    return out
