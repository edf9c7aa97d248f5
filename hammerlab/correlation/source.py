"""One modal data set, whatever it came from: `ModalSource`.

A source has a ``label`` (what a table or a legend calls it), a ``kind`` (``test``,
``survey``, ``measured``, ``identification``, ``model``, ``campaign``) and:

* its modes: natural frequency (Hz) and damping ratio (1) with their std where the
  source knows them (NaN where not: a model, a measured set of one run without weights
  still has the fit's std), and a doubt flag per mode;
* its shapes at its DOFs (complex, n_dofs x n_modes), each DOF with an id (``101+Z``,
  ``y_stator_top:+Z``), the point's global position (m, NaN where unknown) and the
  direction as a global unit vector;
* its FRFs where it has them (`FRFSet`: accelerance in (m/s^2)/N, outputs x references
  x lines);
* for the stage model (``kind == "model"``) no shapes of its own but the stage and its
  modes (`StageModel`), whose shapes `model_shapes_at` evaluates at another source's
  DOFs: a DOF whose position is a named point of the stage (within `SAME_POINT_M`; a
  stage config's source carries its measurement geometry's points among them,
  `measured.model.with_measurement_points`), or
  that a measured geometry places on a point or body (`measured.model.model_dofs`), is
  the displacement of that point along the DOF's direction; a DOF a survey or a test file
  puts on a body of the stage is a point of that body at the DOF's position
  (`survey.geometry.dof_rows`, `structure.model.position_row`);
* for a campaign (``kind == "campaign"``) the per-mode samples over its cases
  (``distributions``: ``{mode name: (values Hz, ...)}``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..arrays import readonly

__all__ = ["FRFSet", "StageModel", "ModalSource", "SAME_POINT_M", "from_measured",
           "from_stage", "model_shapes_at"]

#: a DOF is at a named point of the stage when its position is this close (m)
SAME_POINT_M = 1e-3


@dataclass(frozen=True)
class FRFSet:
    """FRFs of a source: lines (Hz), H (outputs x references x lines) in (m/s^2)/N, the
    output and reference DOF ids, and each DOF's global position (m, NaN where unknown)
    and unit direction, ``(n, 3)`` per side."""

    frequency_hz: np.ndarray
    H: np.ndarray
    outputs: tuple
    references: tuple
    output_positions_m: np.ndarray | None = None
    output_directions: np.ndarray | None = None
    reference_positions_m: np.ndarray | None = None
    reference_directions: np.ndarray | None = None

    def __post_init__(self):
        object.__setattr__(self, "frequency_hz", readonly(np.asarray(self.frequency_hz,
                                                                     float)))
        object.__setattr__(self, "H", readonly(np.asarray(self.H, complex)))
        for name, n in (("output_positions_m", len(self.outputs)),
                        ("output_directions", len(self.outputs)),
                        ("reference_positions_m", len(self.references)),
                        ("reference_directions", len(self.references))):
            v = getattr(self, name)
            v = np.full((n, 3), np.nan) if v is None else np.asarray(v, float).reshape(n, 3)
            object.__setattr__(self, name, readonly(v))


@dataclass(frozen=True)
class StageModel:
    """A stage (`structure.model.Stage`), its `structure.modal.Modes`, and the measured
    geometry (`measured.geometry.MeasuredGeometry`) that places a measured set's nodes on
    it, or None."""

    stage: object
    modes: object
    geometry: object = None


@dataclass(frozen=True)
class ModalSource:
    """A modal data set (module doc). Arrays are per mode (``frequency_hz`` ...) or per
    DOF (``dof_ids``, ``positions_m`` (n, 3), ``directions`` (n, 3)); ``shapes`` (n_dofs,
    n_modes) complex or None; ``mode_labels`` a text per mode ("" where none),
    ``mode_numbers`` its number in the source (a model's among all its modes)."""

    label: str
    kind: str
    path: str
    frequency_hz: np.ndarray
    frequency_hz_std: np.ndarray
    damping_ratio: np.ndarray
    damping_ratio_std: np.ndarray
    doubtful: tuple
    dof_ids: tuple = ()
    positions_m: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    directions: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    shapes: np.ndarray | None = None
    frf: FRFSet | None = None
    model: StageModel | None = None
    mode_labels: tuple = ()
    distributions: dict = field(default_factory=dict)
    measured: object = None          # the `measured.frfset.MeasuredFRFs`, if any
    notes: tuple = ()
    mode_numbers: tuple = ()         # per mode its number in the source (default 1..n)
    dof_bodies: tuple = ()           # per DOF the model body it is on, where known

    def __post_init__(self):
        for name in ("frequency_hz", "frequency_hz_std", "damping_ratio",
                     "damping_ratio_std"):
            object.__setattr__(self, name, readonly(np.asarray(getattr(self, name), float)))
        for name in ("positions_m", "directions"):
            object.__setattr__(self, name, readonly(np.asarray(getattr(self, name),
                                                               float).reshape(-1, 3)))
        if self.shapes is not None:
            object.__setattr__(self, "shapes", readonly(np.asarray(self.shapes, complex)))
        if not self.mode_labels:
            object.__setattr__(self, "mode_labels", tuple("" for _ in self.frequency_hz))
        if not self.mode_numbers:
            object.__setattr__(self, "mode_numbers",
                               tuple(range(1, self.frequency_hz.size + 1)))

    @property
    def n_modes(self) -> int:
        return int(self.frequency_hz.size)


def from_measured(frfs, found, *, label: str, path: str, kind: str = "measured"):
    """The source of a measured set ``frfs`` (`measured.frfset.MeasuredFRFs`) and its
    identification ``found`` (`measured.identify.MeasuredIdentification`): the modes and
    std of its rows, the shapes at its channels, its pooled FRF in the identification's
    orientation (outputs the channels, references its references: with a roving hammer
    the hit DOFs and the fixed accelerometers, by reciprocity, as a survey's)."""
    rows = found.rows
    nan = float("nan")

    def placed(dofs):
        return (np.array([d.position_m if d.position_m is not None else [nan] * 3
                          for d in dofs], float).reshape(-1, 3),
                np.array([d.vector for d in dofs], float).reshape(-1, 3))
    pos, dirs = placed(frfs.channels)
    ref_pos, ref_dirs = placed(frfs.references)
    H = np.asarray(frfs.pooled.H1)
    H = H[:, None, :] if H.ndim == 2 else H
    frf = FRFSet(frfs.frequency_hz, H, tuple(frfs.channel_labels),
                 tuple(frfs.reference_labels), pos, dirs, ref_pos, ref_dirs)
    return ModalSource(
        label=label, kind=kind, path=str(path),
        frequency_hz=[r["frequency_hz"] for r in rows],
        frequency_hz_std=[r["frequency_hz_std"] for r in rows],
        damping_ratio=[r["damping_ratio"] for r in rows],
        damping_ratio_std=[r["damping_ratio_std"] for r in rows],
        doubtful=tuple(bool(r["doubtful"]) for r in rows),
        dof_ids=tuple(frfs.channel_labels), positions_m=pos,
        directions=dirs,
        shapes=found.shapes if found.shapes.shape[1] == len(rows) else None, frf=frf,
        measured=frfs, notes=tuple(frfs.notes))


def from_stage(stage, modes, *, label: str, path: str, geometry=None):
    """The source of a stage model: its elastic modes (no std), their labels, and the
    `StageModel` whose shapes `model_shapes_at` gives at another source's DOFs."""
    elastic = np.flatnonzero(~np.asarray(modes.rigid, bool))
    n = elastic.size
    return ModalSource(
        label=label, kind="model", path=str(path),
        frequency_hz=np.asarray(modes.frequency_hz)[elastic], frequency_hz_std=np.full(n, np.nan),
        damping_ratio=np.asarray(modes.damping_ratio)[elastic],
        damping_ratio_std=np.full(n, np.nan), doubtful=tuple(False for _ in range(n)),
        model=StageModel(stage, modes, geometry),
        mode_labels=tuple(modes.labels[j].text() for j in elastic),
        mode_numbers=tuple(int(j) + 1 for j in elastic))


def _stage_points(stage, other):
    """(stage with new points, ``[(point, direction)]``, indices of ``other``'s DOFs the
    stage reaches): a DOF on a body of the stage (``other.dof_bodies``: a survey's or a
    test's) is a new point of that body at its position (at the stage's pose, so at pose
    zero minus the body's offset); any other at a named point of the stage (at its pose,
    within `SAME_POINT_M`)."""
    from dataclasses import replace
    from ..structure.model import Point
    names = list(stage.points)
    at = np.array([stage.point_position_m(p) for p in names], float).reshape(-1, 3)
    bodies = {b.name for b in stage.bodies}
    on = other.dof_bodies or tuple(None for _ in other.dof_ids)
    new, dofs, idx = {}, [], []
    for k, (p, d, body) in enumerate(zip(other.positions_m, other.directions, on)):
        if not np.all(np.isfinite(p)) or not np.all(np.isfinite(d)):
            continue
        if body in bodies:
            name = f"{other.label} DOF {other.dof_ids[k]}"
            new[name] = Point(name, body, np.asarray(p, float)
                              - stage.offset_m(body, stage.pose_m), "correlated DOF")
            dofs.append((name, np.asarray(d, float)))
            idx.append(k)
            continue
        if not names:
            continue
        dist = np.linalg.norm(at - p, axis=1)
        j = int(np.argmin(dist))
        if dist[j] <= SAME_POINT_M:
            dofs.append((names[j], np.asarray(d, float)))
            idx.append(k)
    return replace(stage, points={**stage.points, **new}), dofs, idx


def model_shapes_at(model: StageModel, other: ModalSource):
    """(indices of ``other``'s DOFs the model reaches, the model's elastic shapes there
    (n_reached, n_elastic)), module doc. A measured source with the model's geometry is
    placed by it (`measured.model.model_dofs`), any other by its positions."""
    from ..survey.geometry import dof_rows
    stage = model.stage
    if model.geometry is not None and other.measured is not None:
        from ..measured.model import model_dofs
        stage, dofs, idx = model_dofs(other.measured, model.geometry, stage)
        idx = list(idx)
    else:
        stage, dofs, idx = _stage_points(stage, other)
    elastic = np.flatnonzero(~np.asarray(model.modes.rigid, bool))
    if not dofs:
        return [], np.zeros((0, elastic.size))
    rows = dof_rows(stage, dofs)
    return idx, rows @ np.asarray(model.modes.shapes)[:, elastic]
