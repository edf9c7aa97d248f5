"""The paper's modal table and one-to-one matching of modes or peaks against it.

Matching is an assignment (``scipy.optimize.linear_sum_assignment``),
not nearest-neighbour: each table row gets at most one partner and vice versa. The cost of
a pair is its relative frequency error. Where shapes are known, a pair is *admissible*
only when the shape agrees with the row (`shape_agrees`: the mode's dominant body is one
the paper's text names for the row's motion, and the row's motions hold at least
`MIN_MOTION_SHARE` of that body's kinetic energy); an inadmissible pair is never made, so
a row without an admissible mode stays empty. Pairs further apart than ``max_rel_error``
are not matched at all.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..configio import Section, load_yaml, shipped
from ..limits import BOUNDS
from ..structure.model import DOF_NAMES

DEFAULT_TABLE = shipped("table", "modal_table")
SHAPE_PENALTY = 0.5          # the calibration's residual for a row without a partner shape
MAX_REL_ERROR = 0.25
#: rows a modal table may number
MAX_ROWS = 10_000
#: the row's motions must hold at least this share of the dominant body's kinetic energy
MIN_MOTION_SHARE = 0.5


@dataclass(frozen=True)
class TableMode:
    row: int
    simulation_hz: float
    experiment_hz: float
    shape: tuple
    shape_text: str
    #: the stage bodies on which the paper's text places this row's motion (all: None)
    bodies: tuple | None = None


def load_table(path: str | Path | None = None) -> tuple[TableMode, ...]:
    path = Path(path) if path is not None else DEFAULT_TABLE
    root = Section(load_yaml(path), str(path))
    root.string("source", "")
    stages = {}
    if root.has("stages"):
        st = root.section("stages")
        for name, bodies in st.items():
            if not (isinstance(bodies, list) and bodies and all(isinstance(b, str) for b in bodies)):
                raise st.error(name, "expected a list of body names of the stage config", bodies)
            stages[name] = tuple(bodies)
    seen_on = {}
    if root.has("seen_on"):
        so = root.section("seen_on")
        for motion, names in so.items():
            if motion not in DOF_NAMES:
                raise so.error(motion, f"expected one of {', '.join(DOF_NAMES)}", motion)
            if not (isinstance(names, list) and names and all(n in stages for n in names)):
                raise so.error(motion, f"expected a list of the stages {', '.join(stages)}", names)
            seen_on[motion] = tuple(b for n in names for b in stages[n])
    out = []
    for s in root.sections("modes"):
        row = s.number("row", lo=1, hi=MAX_ROWS, integer=True)
        sim = s.quantity("simulation", "frequency", positive=True, hi=BOUNDS["frequency"][1])
        exp = s.quantity("experiment", "frequency", positive=True, hi=BOUNDS["frequency"][1])
        shape = s.raw("shape")
        if not isinstance(shape, list) or not shape or any(x not in DOF_NAMES for x in shape):
            raise s.error("shape", f"expected a list of {', '.join(DOF_NAMES)}", shape)
        text = s.string("shape_text", " and ".join(shape))
        s.finish()
        bodies = None
        if seen_on:
            # a body the text names for every motion of the row
            allowed = [set(seen_on.get(mo, ())) for mo in shape]
            common = set.intersection(*allowed) if allowed else set()
            if not common:
                raise s.error("shape", "no stage of `seen_on` shows these motions", shape)
            bodies = tuple(sorted(common))
        out.append(TableMode(row, sim, exp, tuple(shape), text, bodies))
    root.finish()
    if not out:
        raise root.error("modes", "the table has no modes", [])
    return tuple(out)


def shape_agrees(row: TableMode, label) -> bool:
    """The agreement rule (docs/modal-labels.md): the mode's dominant body is one the
    paper's text names for the row (``row.bodies``), and the motions the row names hold at
    least `MIN_MOTION_SHARE` of that body's kinetic energy (``label``: a
    `structure.modal.ModeLabel`, of a model mode or of a measured shape's rigid fit)."""
    if row.bodies is not None and label.body not in row.bodies:
        return False
    return label.motion_share(row.shape) >= MIN_MOTION_SHARE


@dataclass(frozen=True)
class Match:
    table: TableMode
    index: int | None             # index into the candidates, None if unmatched
    frequency_hz: float | None
    error_pct: float | None       # vs the table's experiment column
    error_sim_pct: float | None   # vs the table's simulation column
    shape_ok: bool | None


def match(table, frequency_hz, labels=None, *, reference: str = "experiment",
          max_rel_error: float = MAX_REL_ERROR, rows=None) -> list[Match]:
    """Match candidate frequencies (model modes or picked peaks) to table rows one-to-one.

    ``labels`` gives per candidate its `ModeLabel` (None for the whole list: shapes
    unknown, e.g. peaks from an FRF); only shape-agreeing pairs are admissible.
    ``reference`` ("experiment" or "simulation") is the column the frequency error is
    taken against. ``rows`` restricts the table rows considered.
    """
    if reference not in ("experiment", "simulation"):
        raise ValueError(f"{reference=} must be 'experiment' or 'simulation'")
    table = [t for t in table if rows is None or t.row in rows]
    f = np.asarray(frequency_hz, float)
    ref = np.array([t.experiment_hz if reference == "experiment" else t.simulation_hz
                    for t in table])
    if len(f) == 0:
        return [Match(t, None, None, None, None, None) for t in table]
    rel = np.abs(f[None, :] - ref[:, None]) / ref[:, None]
    cost = rel.copy()
    ok_shape = np.ones_like(rel, dtype=bool)
    if labels is not None:
        for j, lab in enumerate(labels):
            ok_shape[:, j] = [lab is not None and shape_agrees(t, lab) for t in table]
    big = 1e6
    cost = np.where((rel <= max_rel_error) & ok_shape, cost, big)
    from scipy.optimize import linear_sum_assignment
    rows_i, cols = linear_sum_assignment(cost)
    partner = {int(r): int(c) for r, c in zip(rows_i, cols) if cost[r, c] < big}
    out = []
    for i, t in enumerate(table):
        j = partner.get(i)
        if j is None:
            out.append(Match(t, None, None, None, None, None))
            continue
        out.append(Match(t, j, float(f[j]), 100 * (f[j] - t.experiment_hz) / t.experiment_hz,
                         100 * (f[j] - t.simulation_hz) / t.simulation_hz,
                         bool(ok_shape[i, j]) if labels is not None else None))
    return out
