"""A measured set's modes against a stage model: each file DOF placed on the model by the
measured geometry, the identified modes' model partners and doubts, the MAC matrix, and
the rigid-body label of every measured shape.

Placing (`model_dofs`): a channel's node that the geometry names a ``point`` of the
model is measured there; one that it names a ``body`` of is a new point of that body at
the node's position (the file's coordinates, else the geometry's ``at``), at pose zero
as the model's own points are; a node the geometry does not name is not compared. The
direction is the DOF's global unit vector.

Without a measured geometry a file that has node coordinates is placed by them
(`place_by_position`): a node within `AT_POINT_M` of a named point of the stage or of a
point of the stage's own measurement geometry (``configs/geometry.yaml``, the survey's
points, `survey.geometry.stage_with_geometry`), at the stage's pose, is measured at that
point, on its body; a node near none is not compared. A test that measured at the
survey's points (a Testlab export of the same geometry) needs no geometry file.

Then the same rules as `hammerlab identify FILE.h5` and `hammerlab run survey`: the
partner and doubt of each mode (`virtual_test.summary.partners_and_doubts`, by MAC over
the placed DOFs when there are 3 or more, by frequency otherwise); the MAC matrix against
the model's elastic modes at the placed DOFs (`modal_metrics.mac_matrix`); and the
rigid-body fit of each shape with the model's kinetic-energy label
(`survey.shapes.rigid_fit`, `survey.shapes.measured_labels`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..errors import InputError

__all__ = ["ModelComparison", "AT_POINT_M", "model_dofs", "with_measurement_points",
           "place_by_position", "compare_with_model"]

#: a measured node is at a point of the stage when its position is this close (m)
AT_POINT_M = 1e-3


@dataclass(frozen=True)
class ModelComparison:
    """``channels``: indices of the placed channels; ``mac`` (n_test, n_model) over them
    (None below 3); ``labels``: per test mode, its rigid-body label text or None;
    ``partners``: per test mode, the model mode index or None; ``doubts``."""

    channels: tuple
    mac: np.ndarray | None
    labels: tuple
    partners: tuple
    doubts: tuple


def model_dofs(frfs, geometry, stage):
    """(stage with the new points, ``[(point, vector)]``, channel indices) of the channels
    the geometry places on ``stage`` (module doc); raises `InputError` naming the
    geometry file and node."""
    from ..structure.model import Point
    bodies = [b.name for b in stage.bodies]
    new, dofs, idx = {}, [], []
    for c, d in enumerate(frfs.channels):
        g = geometry.nodes.get(d.node)
        if g is None or (g.point is None and g.body is None):
            continue
        key = f"nodes[node {d.node}]"
        if g.point is not None:
            if g.point not in stage.points:
                raise InputError("no point of that name in the model", file=geometry.path,
                                 key=key + ".point", value=g.point)
            name = g.point
        else:
            if g.body not in bodies:
                raise InputError(f"no body of that name; known: {', '.join(bodies)}",
                                 file=geometry.path, key=key + ".body", value=g.body)
            at = d.position_m if d.position_m is not None else g.at_m
            if at is None:
                raise InputError("a node on a body needs a position (in the file or 'at')",
                                 file=geometry.path, key=key + ".at")
            name = f"measured node {d.node}"
            new[name] = Point(name, g.body, np.asarray(at, float), "measured node")
        dofs.append((name, np.asarray(d.vector, float)))
        idx.append(c)
    return replace(stage, points={**stage.points, **new}), dofs, tuple(idx)


def with_measurement_points(stage):
    """``stage`` with the points of its measurement geometry (``stage.geometry_path``,
    `survey.geometry.load_geometry`) among its named points; the stage itself when it
    names none."""
    if stage.geometry_path is None:
        return stage
    from ..survey.geometry import load_geometry, stage_with_geometry
    return stage_with_geometry(stage, load_geometry(stage.geometry_path, stage))


def place_by_position(frfs, stage, *, source: str):
    """A `geometry.MeasuredGeometry` that places every channel's node of ``frfs`` at the
    named point of ``stage`` it lies at (within `AT_POINT_M`, at the stage's pose; module
    doc), or None when no node is at one; ``source`` names it in messages. ``stage``
    should carry its measurement points (`with_measurement_points`)."""
    from .geometry import GeometryNode, MeasuredGeometry
    names = list(stage.points)
    if not names:
        return None
    at = np.array([stage.point_position_m(n) for n in names], float).reshape(-1, 3)
    nodes = {}
    for d in frfs.channels:
        if d.position_m is None or d.node in nodes:
            continue
        dist = np.linalg.norm(at - np.asarray(d.position_m, float), axis=1)
        j = int(np.argmin(dist))
        if dist[j] <= AT_POINT_M:
            nodes[d.node] = GeometryNode(d.node, None, None, None, names[j])
    if not nodes:
        return None
    return MeasuredGeometry(f"the points of {stage.name} at the nodes of {frfs.source}",
                            source, nodes)


def compare_with_model(frfs, estimates, shapes, geometry, stage, modes) -> ModelComparison:
    """The comparison of a measured set's modes with ``modes`` of ``stage`` (module
    doc). ``estimates``: the identification's `virtual_test.summary.ModeEstimate`s in
    increasing frequency; ``shapes`` (n_channels, n_modes) complex, the same order."""
    from ..modal_metrics import mac_matrix
    from ..survey.geometry import dof_rows
    from ..survey.shapes import measured_labels, rigid_fit
    from ..virtual_test.summary import partners_and_doubts
    placed, dofs, idx = model_dofs(frfs, geometry, stage)
    sel = list(idx)
    rows = dof_rows(placed, dofs) if dofs else None
    sub = [replace(e, shape=None if e.shape is None or len(sel) < 3
                   else np.asarray(e.shape)[sel], n_channels=len(sel))
           for e in estimates]
    part, doubts = partners_and_doubts(modes.frequency_hz, modes.rigid, modes.shapes, sub,
                                       rows if len(sel) >= 3 else None)
    mac = None
    labels = tuple(None for _ in estimates)
    if len(sel) >= 3 and shapes.shape[1]:
        mac = mac_matrix(shapes[sel], rows @ modes.shapes)
        fit = rigid_fit(placed, dofs, shapes[sel])
        labels = tuple(lab.text() for lab in measured_labels(modes, fit.q))
    return ModelComparison(tuple(idx), mac, labels, tuple(part), tuple(doubts))
