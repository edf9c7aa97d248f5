"""One evaluation of the calibration objective: parameters -> stage -> modes -> residuals.

Pairing follows the labelling rule of docs/modal-labels.md exactly: the same
`comparison.matching.assign_rows` as ``hammerlab modes --compare`` (Hungarian assignment on relative
frequency error plus a shape penalty). The residual vector is

* one relative frequency error (f_model - f_table) / f_table per table row (an unmatched
  row counts UNMATCHED_RESIDUAL);
* one shape residual per row: SHAPE_PENALTY when the partner's label disagrees;
* one label-margin residual per row: a hinge that grows as the partner's shape approaches
  a labelling boundary (dominant motion about to flip to one the row does not name, a
  mixed mode's runner-up share nearing the MIXED_RATIO tie, the dominant body about to
  change), so the optimum never sits on a boundary where a 1 % change swaps the label;
* one spacing residual per row: a hinge when another model mode lies within
  SPACING_MARGIN of the partner (near a crossing the shapes of the two veer and swap).

Frequency errors are only ever reported together with the shape verdict of the same pair.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from ..comparison.matching import assign_rows
from ..comparison.table import MIN_MOTION_SHARE, SHAPE_PENALTY, shape_agrees
from ..structure.config import load_stage
from ..structure.modal import Modes, modes
from ..structure.model import assemble

UNMATCHED_RESIDUAL = 0.5     # a missing partner costs like a 50 % error
GATE_REL = 0.10              # the paper's claim: every mode within 10 %
LABEL_MARGIN = 0.15          # relative share lead below which the label margin hinge acts
LABEL_WEIGHT = 0.05          # a label exactly on its boundary costs like a 5 % error
SPACING_MARGIN = 0.01        # relative gap to the nearest other mode below which ...
SPACING_WEIGHT = 0.02        # ... a hinge of up to 2 % error-equivalent acts


@dataclass(frozen=True)
class Pair:
    """One table row and its model partner (index into all modes, None if unmatched)."""

    row: int
    table_hz: float
    shape: tuple
    mode: int | None
    model_hz: float | None
    error: float | None        # relative (f_model - f_table) / f_table
    shape_ok: bool | None
    label: str | None
    label_margin: float | None
    spacing: float | None


@dataclass(frozen=True)
class Evaluation:
    values: tuple
    modes: Modes
    pairs: tuple
    residuals: np.ndarray

    @property
    def cost(self) -> float:
        return float(np.sum(self.residuals ** 2))

    @property
    def n_matched(self) -> int:
        return sum(p.mode is not None for p in self.pairs)

    @property
    def n_shape_ok(self) -> int:
        return sum(bool(p.shape_ok) for p in self.pairs)

    def n_good(self, gate: float = GATE_REL) -> int:
        """Rows whose partner is within ``gate`` (relative) and has the table's shape."""
        return sum(p.mode is not None and abs(p.error) <= gate and bool(p.shape_ok)
                   for p in self.pairs)

    def errors_pct(self) -> np.ndarray:
        return np.array([np.nan if p.error is None else 100 * p.error for p in self.pairs])


def label_margin(m: Modes, r: int, row) -> float:
    """How far mode r is from changing its agreement with table ``row``
    (`comparison.table.shape_agrees`): positive when it agrees, the smaller of the relative
    lead of the row's motions over the 50 % share and of the dominant body over the
    largest body the row does not admit; negative when it disagrees."""
    lab = m.labels[r]
    if not shape_agrees(row, lab):
        return -1.0
    share = lab.motion_share(row.shape)
    margin = (share - MIN_MOTION_SHARE) / MIN_MOTION_SHARE
    ke = m.kinetic_energy[:, r].reshape(-1, 6)
    body_sh = ke.sum(axis=1)
    names = [b.name for b in m.assembly.stage.bodies]
    b = names.index(lab.body)
    others = [body_sh[k] for k, n in enumerate(names)
              if k != b and (row.bodies is not None and n not in row.bodies)]
    if others and body_sh[b] > 0:
        margin = min(margin, 1.0 - max(others) / body_sh[b])
    return float(margin)


def pair_modes(m: Modes, table, reference: str | None = None) -> list[Pair]:
    """Pair model modes with table rows by the one rule (`comparison.matching.assign_rows`),
    errors against the table's ``reference`` column."""
    elastic = [i for i in range(m.n_modes) if not m.rigid[i]]
    f = m.frequency_hz
    if reference is None:
        reference = m.assembly.stage.table_column
    assignment = assign_rows(table, m, reference=reference)
    mode_of = {mt.table.row: i for i, mt in assignment.row_of.items()}
    fe = f[elastic]
    out = []
    for mt in assignment.matches:
        t = mt.table
        ref = t.experiment_hz if reference == "experiment" else t.simulation_hz
        if mt.index is None:
            out.append(Pair(t.row, ref, t.shape, None, None, None, None, None,
                            None, None))
            continue
        r = mode_of[t.row]
        others = np.delete(fe, elastic.index(r))
        gap = float(np.min(np.abs(others - f[r])) / f[r]) if len(others) else 1.0
        out.append(Pair(t.row, ref, t.shape, r, float(f[r]), (f[r] - ref) / ref,
                        bool(mt.shape_ok), m.labels[r].text(), label_margin(m, r, t), gap))
    return out


def residuals(pairs) -> np.ndarray:
    freq, shape, lab, gap = [], [], [], []
    for p in pairs:
        if p.mode is None:
            freq.append(UNMATCHED_RESIDUAL)
            shape.append(SHAPE_PENALTY)
            lab.append(LABEL_WEIGHT)
            gap.append(0.0)
            continue
        freq.append(p.error)
        shape.append(0.0 if p.shape_ok else SHAPE_PENALTY)
        lab.append(LABEL_WEIGHT * max(0.0, (LABEL_MARGIN - p.label_margin) / LABEL_MARGIN)
                   if p.shape_ok else LABEL_WEIGHT)
        gap.append(SPACING_WEIGHT * max(0.0, (SPACING_MARGIN - p.spacing) / SPACING_MARGIN))
    return np.array(freq + shape + lab + gap, float)


#: set (to anything but "" or 0) to evaluate by the plain path only (the baseline of
#: bench/bench_calibrate.py): every evaluation rebuilds the stage from the YAML
PLAIN_ENV = "HAMMERLAB_CALIBRATE_PLAIN"


def _plain_default() -> bool:
    return os.environ.get(PLAIN_ENV, "").strip() not in ("", "0")


class Problem:
    """Stage file + mapping + parameter set + table: evaluate parameter values (SI).

    ``fast`` (default: on, unless the environment sets ``HAMMERLAB_CALIBRATE_PLAIN``) lets
    `calibration.fast.StageCache` reuse the loaded stage and its geometry across
    evaluations that differ only in stiffness parameters; the modes are the plain path's
    to the last bit. ``plain=True`` on `modes`/`evaluate` forces the plain path.
    """

    def __init__(self, stage_path, stage_data: dict, params, table, *, fast: bool | None = None,
                 reference: str | None = None):
        self.reference = reference
        self.stage_path = str(stage_path)
        self.stage_data = stage_data
        self.params = params
        self.table = tuple(table)
        self.n_evaluations = 0
        self.fast = (not _plain_default()) if fast is None else bool(fast)
        self._cache = None

    @property
    def cache(self):
        """The `fast.StageCache` (made at the first fast evaluation), or None."""
        if self._cache is None and self.fast:
            from .fast import StageCache
            self._cache = StageCache(self)
        return self._cache

    def modes(self, values, *, plain: bool = False) -> Modes:
        if self.fast and not plain:
            asm = self.cache.assembly(values)
            self.n_evaluations += 1
            return modes(asm)
        data = self.params.apply(self.stage_data, values)
        self.n_evaluations += 1
        return modes(assemble(load_stage(self.stage_path, data=data)))

    def evaluate(self, values, *, plain: bool = False) -> Evaluation:
        m = self.modes(values, plain=plain)
        pairs = pair_modes(m, self.table, self.reference)
        return Evaluation(tuple(float(v) for v in values), m, tuple(pairs), residuals(pairs))
