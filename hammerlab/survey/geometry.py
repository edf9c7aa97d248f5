"""The measurement geometry of a modal survey, and what it can observe.

A geometry (``configs/geometry.yaml``) is a list of points on the stage's bodies, each
with its local measurement frame (local z the outward normal of the face a triaxial is
glued to, local x the first of +X, +Y perpendicular to it, y = z x x) and the directions
a roving hammer hits it in, plus trace lines that draw the stage as a wireframe.

Rigid bodies make the check simple: a point measured along a unit direction ``d`` reads
``d . (u + theta x (p - c)) = d^T [I, -[p - c]x] q`` of its body's six coordinates ``q``
about its reference point ``c`` (`structure.inertia.point_jacobian`), so the body's six
rigid motions are observable when the stacked rows ``A`` (one per measured DOF) have rank
6. `observability` measures it with rotations scaled by the body's radius of gyration
``L = sqrt(tr(I_c) / 2 m)``, so that every singular value is a dimensionless lever:
``s_min >= OBSERVABLE_MIN`` is observed; a smaller one names the motion that is not.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..arrays import readonly
from ..configio import Field, Section, load_tree
from ..structure.config import DIRECTIONS, parse_direction
from ..structure.model import DOF_NAMES, Point, Stage, position_row

__all__ = ["OBSERVABLE_MIN", "GeometryPoint", "GeometryTraceLine", "Geometry", "load_geometry",
           "local_frame", "local_direction_code", "stage_with_geometry", "dof_rows",
           "BodyObservability", "observability"]

#: smallest scaled singular value of a body's measurement rows for its rigid motion to
#: count as observed (a lever of a tenth of the body's radius of gyration)
OBSERVABLE_MIN = 0.1
#: most points one geometry may have
MAX_POINTS = 2000


@dataclass(frozen=True)
class GeometryPoint:
    """One measurement point: position at pose zero (m, global), local frame (rows: local
    x, y, z as signed global axes), hammer directions, and a hitting block's mass (kg)."""

    name: str
    body: str
    at_m: np.ndarray
    normal: str                     # '+Z': outward normal of the face, local z
    frame: tuple                    # ('+X', '+Y', '+Z'): local x, y, z
    hits: tuple                     # ('-Z', '+X'): hammer force directions
    block_kg: float = 0.0
    description: str = ""

    def __post_init__(self):
        object.__setattr__(self, "at_m", readonly(np.asarray(self.at_m, float)))

    @property
    def frame_matrix(self) -> np.ndarray:
        """3 x 3, rows the local x, y, z unit vectors in global axes."""
        return np.array([DIRECTIONS[a] for a in self.frame], float)


@dataclass(frozen=True)
class GeometryTraceLine:
    """A pen path through points; None lifts the pen."""

    label: str
    points: tuple


@dataclass(frozen=True)
class Geometry:
    name: str
    file: str
    points: tuple                   # GeometryPoint
    trace_lines: tuple              # GeometryTraceLine

    def point(self, name: str) -> GeometryPoint:
        for p in self.points:
            if p.name == name:
                return p
        raise KeyError(name)

    @property
    def names(self) -> tuple:
        return tuple(p.name for p in self.points)

    def on_body(self, body: str) -> tuple:
        return tuple(p for p in self.points if p.body == body)


def local_frame(normal: str) -> tuple:
    """Local (x, y, z) of a point on a face with outward ``normal`` (a signed axis): z the
    normal, x the first of +X, +Y perpendicular to it, y = z x x (signed axis names)."""
    z = np.array(DIRECTIONS[normal], float)
    x = next(np.array(DIRECTIONS[a], float) for a in ("+X", "+Y")
             if abs(np.dot(DIRECTIONS[a], z)) < 0.5)
    y = np.cross(z, x)
    names = {v: k for k, v in DIRECTIONS.items()}
    return tuple(names[tuple(int(round(c)) for c in v)] for v in (x, y, z))


def local_direction_code(local_frame, direction: str) -> int:
    """UFF direction code of a signed global axis (``-Z``) in a point's local frame
    (``('+X', '+Y', '+Z')`` rows x, y, z): +-1, +-2, +-3."""
    d = np.array(DIRECTIONS[direction], float)
    for k, a in enumerate(local_frame):
        dot = float(np.dot(DIRECTIONS[a], d))
        if abs(dot) > 0.5:
            return int(np.sign(dot)) * (k + 1)
    raise ValueError(f"direction {direction!r} is not an axis of the frame {local_frame!r}")


def load_geometry(path, stage: Stage) -> Geometry:
    """Read a geometry file (module doc) for ``stage``: every point on one of its bodies,
    names unique and not those of the stage's own points, trace lines through known
    points. Errors name the file and key."""
    path = Path(path)
    root = Section(load_tree(path, "geometry"), str(path))
    name = root.string("name", path.stem)
    secs = root.sections("points")
    if not secs:
        raise root.error("points", "a geometry needs points", [])
    if len(secs) > MAX_POINTS:
        raise root.error("points", f"more than {MAX_POINTS} points", len(secs))
    points, seen = [], set()
    for s in secs:
        points.append(_point(s, stage, seen))
        seen.add(points[-1].name)
    lines = [_trace_line(s, k, seen) for k, s in enumerate(root.sections("trace_lines", None))]
    root.finish()
    return Geometry(name, str(path), tuple(points), tuple(lines))


_POINT = (Field("at", "length", shape=(3,), bounds="length"),)
_POINT_TAIL = (Field("block", "mass", 0.0, nonnegative=True, bounds=(None, 10.0),
                     provenance="[chosen] a hitting block bonded at the point is far below 10 kg"),
               Field("description", "text", ""))


def _point(s: Section, stage: Stage, seen: set) -> GeometryPoint:
    """One measurement point: a new name, on a body of ``stage``."""
    pname = s.name("name")
    if pname in seen:
        raise s.error("name", "two points have this name", pname)
    if pname in stage.points:
        raise s.error("name", "is a named point of the stage already", pname)
    bodies = [b.name for b in stage.bodies]
    body = s.string("body")
    if body not in bodies:
        raise s.error("body", f"no body of that name; known: {', '.join(bodies)}", body)
    at = s.fields(_POINT)["at"]
    normal, _ = parse_direction(s, "normal")
    hits = _hits(s)
    tail = s.fields(_POINT_TAIL)
    s.finish()
    return GeometryPoint(pname, body, at, normal, local_frame(normal), hits,
                         float(tail["block"]), tail["description"])


def _hits(s: Section) -> tuple[str, ...]:
    """The directions a point is hit in, each once (``[-Z, +X]``)."""
    hits = s.raw("hits", [])
    if not isinstance(hits, list):
        raise s.error("hits", "expected a list of directions (-Z, +X, ...)", hits)
    names = []
    for i, h in enumerate(hits):
        if not (isinstance(h, str) and h.upper() in DIRECTIONS and h[:1] in "+-"):
            raise s.error(f"hits[{i}]", "direction must be one of +X, -X, +Y, -Y, +Z, -Z", h)
        if h.upper() in names:
            raise s.error(f"hits[{i}]", "listed twice", h)
        names.append(h.upper())
    return tuple(names)


def _trace_line(s: Section, k: int, seen: set) -> GeometryTraceLine:
    """A trace line through known points (None lifts the pen)."""
    label = s.string("label", f"line {k + 1}")
    seq = s.raw("points")
    if not isinstance(seq, list) or len(seq) < 2:
        raise s.error("points", "a trace line needs at least two entries", seq)
    for i, p in enumerate(seq):
        if p is not None and p not in seen:
            raise s.error(f"points[{i}]", "no point of that name in the geometry", p)
    if seq[0] is None:
        raise s.error("points", "a trace line starts at a point, not a pen lift", seq)
    s.finish()
    return GeometryTraceLine(label, tuple(seq))


def stage_with_geometry(stage: Stage, geometry: Geometry) -> Stage:
    """The stage with the geometry's points among its named points (first, in geometry
    order), so that sensors and blocks can be added at them and rows built for them."""
    from dataclasses import replace
    pts = {p.name: Point(p.name, p.body, p.at_m, p.description or "survey point")
           for p in geometry.points}
    return replace(stage, points={**pts, **stage.points})


def dof_rows(stage: Stage, dofs) -> np.ndarray:
    """Coordinate rows (n_dofs x n_dof) of measurement DOFs ``(point, direction)`` at the
    stage's pose: the displacement of the point along the unit direction
    (`structure.model.position_row`)."""
    pose = stage.pose_m
    return np.array([position_row(stage, pose, stage.points[p].body,
                                  stage.point_position_m(p), d) for p, d in dofs])


@dataclass(frozen=True)
class BodyObservability:
    """How well a body's six rigid motions are seen from its measured DOFs."""

    body: str
    n_dofs: int
    rank: int                       # scaled singular values >= OBSERVABLE_MIN
    singular_values: np.ndarray     # scaled (rotations x radius of gyration), descending
    radius_of_gyration_m: float
    unobserved: tuple               # the coordinate each unobserved direction is mostly

    def __post_init__(self):
        object.__setattr__(self, "singular_values", readonly(self.singular_values))

    @property
    def observable(self) -> bool:
        return self.rank == 6


def radius_of_gyration_m(stage: Stage, body: str) -> float:
    """``sqrt(tr(I_c) / 2 m)`` of a body (its own parts; m)."""
    p = stage.body(body).props
    return float(np.sqrt(np.trace(p.inertia_kg_m2) / (2 * p.mass_kg)))


def body_block(stage: Stage, body: str, rows: np.ndarray) -> np.ndarray:
    """The columns of ``rows`` (n x n_dof) of one body's six coordinates."""
    i = stage.body_index(body)
    return rows[:, 6 * i:6 * i + 6]


def observability(stage: Stage, dofs) -> tuple[BodyObservability, ...]:
    """Per body, the rank and scaled singular values of the rows of its measured DOFs
    ``(point, direction)`` (module doc)."""
    rows = dof_rows(stage, dofs) if len(dofs) else np.zeros((0, stage.n_dof))
    bodies = [stage.points[p].body for p, _ in dofs]
    out = []
    for b in stage.bodies:
        mine = np.array([k for k, bb in enumerate(bodies) if bb == b.name], int)
        L = radius_of_gyration_m(stage, b.name)
        scale = np.diag([1, 1, 1, 1 / L, 1 / L, 1 / L])
        A = body_block(stage, b.name, rows[mine]) @ scale if mine.size else np.zeros((0, 6))
        sv = np.zeros(6)
        vt = np.eye(6)
        if mine.size:
            _, s, vt = np.linalg.svd(A)
            sv[:s.size] = s
        rank = int(np.sum(sv >= OBSERVABLE_MIN))
        weak = [DOF_NAMES[int(np.argmax(np.abs(vt[k])))] for k in range(6)
                if sv[k] < OBSERVABLE_MIN]
        out.append(BodyObservability(b.name, int(mine.size), rank, sv, L, tuple(weak)))
    return tuple(out)
