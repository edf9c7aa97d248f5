"""One matcher: which row of the paper's table a mode is, the same in every command.

`hammerlab run`, `run survey`, `modes --compare`, `campaign-report` and `calibrate` all
answer "which Table 2 row is this mode?" through `assign_rows`, one rule:

* a one-to-one assignment (Hungarian) of modes to table rows on relative frequency error
  plus `table.SHAPE_PENALTY` when the mode's shape does not agree with the row's, pairs
  beyond `table.MAX_REL_ERROR` never matched (`table.match`);
* the candidates are always **every elastic mode of the model**, not only the modes one
  test happened to see: a mode competes for a row with all the modes the model has, so it
  cannot land on a row in one test that another mode takes in another. Where a test
  measured a mode, the candidate carries the measured frequency (and the measured shape's
  motions where a survey measured the shape); elsewhere the model's own;
* the shape of a candidate comes from the measured shape where a survey gives one, and
  otherwise from its model partner: the model mode it was identified with (by MAC where
  the test measures a shape over several DOFs, by frequency otherwise, `partner`);
* across models (a campaign's stiffness draws, a calibration's iterations) a mode keeps the
  row of its partner in the **nominal** model, found by mass-weighted MAC (`track`), not by
  frequency: two modes that cross in frequency keep their rows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..modal_metrics import mac_matrix, mass_mac
from .table import MAX_REL_ERROR, Match, match

__all__ = ["RowAssignment", "assign_rows", "comparison_rows", "partner", "partner_from_arrays",
           "track", "mass_mac", "near_macs", "PARTNER_HZ", "PARTNER_REL", "TRACK_MAC"]

#: a measured mode names the model mode within this distance ...
PARTNER_HZ = 5.0
#: ... or this fraction of its frequency, whichever is larger
PARTNER_REL = 0.03
#: a mode of another model is the same mode when its mass-weighted MAC reaches this
TRACK_MAC = 0.5


@dataclass(frozen=True)
class RowAssignment:
    """The table rows of a model's modes: ``row_of[mode index] -> Match`` (absent: no row)."""

    row_of: dict
    matches: tuple              # Match per table row, as `table.match` gives them

    def match_for(self, mode: int | None) -> Match | None:
        return None if mode is None else self.row_of.get(int(mode))


def assign_rows(table, modes, *, measured: dict | None = None, rows=None,
                doubtful=(), reference: str | None = None,
                max_rel_error: float = MAX_REL_ERROR) -> RowAssignment:
    """Assign table rows to the elastic modes of ``modes`` (module docstring).

    ``measured`` maps a model mode index to ``(frequency_hz, label or None)`` where a test
    measured it (label: the `ModeLabel` of the measured shape; None: the model's own).
    Model modes in ``doubtful`` (the partners of measured blends) take no row. ``rows``
    restricts the table rows; ``reference`` is the table column the assignment's errors
    are taken against (default: the column the stage models, `Stage.table_column`).
    """
    if reference is None:
        reference = modes.assembly.stage.table_column
    measured = measured or {}
    doubtful = set(int(i) for i in doubtful)
    elastic = [i for i in range(modes.n_modes) if not modes.rigid[i]]
    f = []
    labels = []
    for i in elastic:
        fm, lab = measured.get(i, (None, None))
        f.append(float(modes.frequency_hz[i]) if fm is None else float(fm))
        labels.append(None if i in doubtful else modes.labels[i] if lab is None else lab)
    matches = match(table, f, labels, max_rel_error=max_rel_error, rows=rows,
                    reference=reference)
    row_of = {elastic[mt.index]: mt for mt in matches if mt.index is not None}
    return RowAssignment(row_of, tuple(matches))


def comparison_rows(modes, table) -> list[dict]:
    """Each row of the table against the model's ``modes`` by the one rule (`assign_rows`),
    as plain rows: the table's row, shape and frequencies (Hz), the model mode (1-based, or
    None), its frequency (Hz), the errors against the paper's experiment and simulation (%),
    whether its shape agrees, and its label. What ``hammerlab modes --compare`` prints and
    the results index shows."""
    assignment = assign_rows(table, modes)
    mode_of = {mt.table.row: i for i, mt in assignment.row_of.items()}
    rows = []
    for mt in assignment.matches:
        i = mode_of.get(mt.table.row)
        rows.append({"table_row": mt.table.row, "table_shape": mt.table.shape_text,
                     "table_simulation_hz": mt.table.simulation_hz,
                     "table_experiment_hz": mt.table.experiment_hz,
                     "model_mode": None if i is None else i + 1,
                     "model_hz": mt.frequency_hz, "error_pct": mt.error_pct,
                     "error_sim_pct": mt.error_sim_pct,
                     "shape_agrees": mt.shape_ok,
                     "model_label": None if i is None else modes.labels[i].text()})
    return rows


def partner(modes, frequency_hz: float, *, shape=None, shape_rows=None,
            min_mac: float = TRACK_MAC) -> int | None:
    """The model mode a measured mode is: with a measured ``shape`` over the DOFs of
    ``shape_rows`` (n_dof_measured x n_model_dof rows mapping model DOFs to the measured
    ones) the elastic mode of highest MAC within the frequency gate (MAC >= ``min_mac``);
    without, the nearest elastic mode in frequency within ``PARTNER_HZ`` /
    ``PARTNER_REL``."""
    return partner_from_arrays(modes.frequency_hz, modes.rigid, modes.shapes, frequency_hz,
                               shape=shape, shape_rows=shape_rows, min_mac=min_mac)


def partner_from_arrays(model_frequency_hz, rigid, model_shapes, frequency_hz: float, *,
                        shape=None, shape_rows=None,
                        min_mac: float = TRACK_MAC) -> int | None:
    """`partner` for a model given by its arrays (as a result file holds them): natural
    frequencies, Hz, (n_modes,); rigid-body flags, (n_modes,) bool; shapes,
    (n_model_dof, n_modes). The same rule and the same index."""
    f = np.asarray(model_frequency_hz, float)
    elastic = np.flatnonzero(~np.asarray(rigid, bool))
    if not elastic.size:
        return None
    gate = max(PARTNER_HZ, PARTNER_REL * frequency_hz)
    near = elastic[np.abs(f[elastic] - frequency_hz) <= gate]
    if not near.size:
        return None
    if shape is not None and shape_rows is not None and np.size(shape) >= 3:
        macs = mac_matrix(shape, np.asarray(shape_rows) @ np.asarray(model_shapes)[:, near])[0]
        k = int(np.argmax(macs))
        return int(near[k]) if macs[k] >= min_mac else None
    return int(near[np.argmin(np.abs(f[near] - frequency_hz))])


def near_macs(model_frequency_hz, rigid, model_shapes, frequency_hz: float, shape,
              shape_rows) -> tuple:
    """``((model mode number, MAC), ...)``: the MAC of a measured ``shape`` (over the DOFs
    of ``shape_rows``) with each elastic model mode within the partner gate
    (`PARTNER_HZ` / `PARTNER_REL`) of ``frequency_hz``, numbered from 1 as every table
    numbers them. The model given by its arrays, as `partner_from_arrays`. Empty without a
    shape over three DOFs or more (`identification.doubt`, rule 2)."""
    if shape is None or shape_rows is None or np.size(shape) < 3:
        return ()
    f = np.asarray(model_frequency_hz, float)
    gate = max(PARTNER_HZ, PARTNER_REL * frequency_hz)
    near = np.flatnonzero(~np.asarray(rigid, bool) & (np.abs(f - frequency_hz) <= gate))
    if not near.size:
        return ()
    macs = mac_matrix(shape, np.asarray(shape_rows) @ np.asarray(model_shapes)[:, near])[0]
    return tuple((int(j) + 1, float(m)) for j, m in zip(near, macs))


def track(modes, nominal, min_mac: float = TRACK_MAC) -> dict:
    """``{mode index: nominal mode index}``: each elastic mode of ``modes`` paired one-to-one
    with an elastic mode of ``nominal`` (same stage topology) by mass-weighted MAC
    (Hungarian on 1 - MAC; pairs below ``min_mac`` left out)."""
    ea = np.flatnonzero(~np.asarray(modes.rigid, bool))
    eb = np.flatnonzero(~np.asarray(nominal.rigid, bool))
    if not ea.size or not eb.size or modes.shapes.shape[0] != nominal.shapes.shape[0]:
        return {}
    C = mass_mac(modes.shapes[:, ea], nominal.shapes[:, eb], modes.assembly.M)
    from scipy.optimize import linear_sum_assignment
    r, c = linear_sum_assignment(1.0 - C)
    return {int(ea[i]): int(eb[j]) for i, j in zip(r, c) if C[i, j] >= min_mac}
