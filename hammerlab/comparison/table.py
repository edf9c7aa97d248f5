"""The paper's modal table and one-to-one matching of modes or peaks against it.

Matching is an assignment (Hungarian algorithm, `assignment.linear_sum_assignment`),
not nearest-neighbour: each table row gets at most one partner and vice versa. The cost of
a pair is its relative frequency error, plus SHAPE_PENALTY when shapes are known and
disagree, so a shape-agreeing partner wins over a slightly closer one of the wrong shape.
Pairs further apart than ``max_rel_error`` are not matched at all.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..configio import Section, load_yaml, shipped
from ..structure.model import DOF_NAMES
from .assignment import linear_sum_assignment

DEFAULT_TABLE = shipped("table", "modal_table")
SHAPE_PENALTY = 0.5
MAX_REL_ERROR = 0.25


@dataclass(frozen=True)
class TableMode:
    row: int
    simulation_hz: float
    experiment_hz: float
    shape: tuple
    shape_text: str


def load_table(path: str | Path | None = None) -> tuple[TableMode, ...]:
    path = Path(path) if path is not None else DEFAULT_TABLE
    root = Section(load_yaml(path), str(path))
    root.string("source", "")
    out = []
    for s in root.sections("modes"):
        row = s.number("row", lo=1, integer=True)
        sim = s.quantity("simulation", "frequency", positive=True)
        exp = s.quantity("experiment", "frequency", positive=True)
        shape = s.raw("shape")
        if not isinstance(shape, list) or not shape or any(x not in DOF_NAMES for x in shape):
            raise s.error("shape", f"expected a list of {', '.join(DOF_NAMES)}", shape)
        text = s.string("shape_text", " and ".join(shape))
        s.finish()
        out.append(TableMode(row, sim, exp, tuple(shape), text))
    root.finish()
    if not out:
        raise root.error("modes", "the table has no modes", [])
    return tuple(out)


def shape_agrees(table_shape: tuple, motions: tuple) -> bool:
    """The labelling rule (docs/modal-labels.md): the dominant motion, or for a mixed mode
    its runner-up, is one the table names."""
    return any(m in table_shape for m in motions)


@dataclass(frozen=True)
class Match:
    table: TableMode
    index: int | None             # index into the candidates, None if unmatched
    frequency_hz: float | None
    error_pct: float | None       # vs the table's experiment column
    error_sim_pct: float | None   # vs the table's simulation column
    shape_ok: bool | None


def match(table, frequency_hz, motions=None, *, reference: str = "experiment",
          max_rel_error: float = MAX_REL_ERROR, rows=None) -> list[Match]:
    """Match candidate frequencies (model modes or picked peaks) to table rows one-to-one.

    ``motions`` gives per candidate the tuple of motions its label names (None: shapes
    unknown, e.g. peaks from an FRF). ``rows`` restricts the table rows considered.
    """
    table = [t for t in table if rows is None or t.row in rows]
    f = np.asarray(frequency_hz, float)
    ref = np.array([t.experiment_hz if reference == "experiment" else t.simulation_hz
                    for t in table])
    if len(f) == 0:
        return [Match(t, None, None, None, None, None) for t in table]
    rel = np.abs(f[None, :] - ref[:, None]) / ref[:, None]
    cost = rel.copy()
    ok_shape = np.ones_like(rel, dtype=bool)
    if motions is not None:
        columns = {}        # candidates share a few distinct motion tuples
        for j, mo in enumerate(motions):
            mo = tuple(mo)
            if mo not in columns:
                columns[mo] = [shape_agrees(t.shape, mo) for t in table]
            ok_shape[:, j] = columns[mo]
        cost = cost + SHAPE_PENALTY * ~ok_shape
    big = 1e6
    cost = np.where(rel <= max_rel_error, cost, big)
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
                         bool(ok_shape[i, j]) if motions is not None else None))
    return out
