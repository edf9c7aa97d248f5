"""The multi-rigid-body stage: bodies, named points, sliding springs and joints, assembled
into M and K at a stage pose.

Sliding spring (Bao & Mao 2016, section "Modeling method of the air bearing", eq. (1)):
one air bearing is a spring with stiffness only along the stator's surface normal n. Its
point of application is carried by one body (by default the slider), so when the stage
travels the point moves and the lever arms change. Linearised about the current pose, the
gap change is

    l = n . (u_B(p) - u_A(p)),   u_X(p) = u_X + theta_X x (p - O_X),

with p the *current* application point and O_X the current reference point of body X.
The stiffness contribution is k G^T G with G = [-n^T J(p - O_A), n^T J(p - O_B)]. A
structural (black) spring or a servo motor is a 6-DOF joint with translational stiffness
along global x, y, z and rotational stiffness about them. Preload (geometric) stiffness is
neglected, as in the paper.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..arrays import readonly
from .inertia import MassProperties, point_jacobian, point_mass, spatial_inertia

DOF_NAMES = ("x", "y", "z", "rx", "ry", "rz")
GROUND = "ground"


@dataclass(frozen=True)
class Body:
    """A rigid body; its reference point is its centre of mass at pose zero (moved with it)."""

    name: str
    label: str
    props: MassProperties
    parts: tuple = ()  # (part name, MassProperties) for reports


@dataclass(frozen=True)
class PoseAxis:
    """A travel axis of the stage: bodies carried, direction (unit), and its range in m."""

    name: str
    direction: np.ndarray
    bodies: tuple
    travel_m: tuple = (-np.inf, np.inf)

    def __post_init__(self):
        object.__setattr__(self, "direction", readonly(self.direction))


@dataclass(frozen=True)
class SlidingSpring:
    """One air bearing (eq. (1) of Bao & Mao 2016): normal stiffness only."""

    name: str
    kind: str
    stator: str
    slider: str
    carrier: str
    normal: np.ndarray
    at_m: np.ndarray  # application point at pose zero, global
    stiffness_n_per_m: float
    damping_ratio: float
    dynamic: StiffnessCurve | None = None   # k(f) / k(0) of a frequency-dependent film

    def __post_init__(self):
        object.__setattr__(self, "normal", readonly(self.normal))
        object.__setattr__(self, "at_m", readonly(self.at_m))


@dataclass(frozen=True)
class StiffnessCurve:
    """A frequency-dependent stiffness as its ratio to the static one, k(f) / k(0).

    Tabulated at ``frequency_hz`` (increasing, >= 0) and interpolated linearly in the
    logarithm of the frequency; held constant outside the table (the film's static value
    below its first line, its trapped-gas limit is approached above the last). ``source``
    says where the table came from (a bearing config solved by the film solver, or a
    config's own table).
    """

    frequency_hz: np.ndarray
    ratio: np.ndarray
    source: str = ""

    def __post_init__(self):
        f = np.asarray(self.frequency_hz, float)
        r = np.asarray(self.ratio, float)
        if f.ndim != 1 or f.size < 1 or f.shape != r.shape:
            from ..errors import invalid
            raise invalid("a stiffness curve needs matching 1-D frequency and ratio tables",
                          value=(f.shape, r.shape))
        if np.any(np.diff(f) <= 0) or np.any(f < 0) or np.any(r <= 0):
            from ..errors import invalid
            raise invalid("a stiffness curve needs increasing frequencies >= 0 and ratios > 0")
        object.__setattr__(self, "frequency_hz", readonly(f))
        object.__setattr__(self, "ratio", readonly(r))

    def ratio_at(self, frequency_hz) -> np.ndarray:
        """k(f) / k(0) at ``frequency_hz`` (Hz, any shape)."""
        f = np.asarray(frequency_hz, float)
        x = np.log(np.maximum(self.frequency_hz, 1e-3))
        return np.interp(np.log(np.maximum(f, 1e-3)), x, self.ratio)


@dataclass(frozen=True)
class Joint:
    """A 6-DOF elastic joint between two bodies (or a body and the ground).

    ``stiffness`` holds [kx, ky, kz] in N/m and [krx, kry, krz] in N m/rad, global axes.
    ``role`` is 'structural', 'mount' or 'motor'.
    """

    name: str
    kind: str
    role: str
    a: str
    b: str
    carrier: str
    at_m: np.ndarray
    stiffness: np.ndarray
    damping_ratio: float

    def __post_init__(self):
        object.__setattr__(self, "at_m", readonly(self.at_m))
        object.__setattr__(self, "stiffness", readonly(self.stiffness))


@dataclass(frozen=True)
class Point:
    name: str
    body: str
    at_m: np.ndarray  # at pose zero, global
    description: str = ""

    def __post_init__(self):
        object.__setattr__(self, "at_m", readonly(self.at_m))


@dataclass(frozen=True)
class AddedMass:
    name: str
    point: str
    mass_kg: float


@dataclass(frozen=True)
class Stage:
    """A configured stage. Build with `hammerlab.structure.config.load_stage`."""

    name: str
    bodies: tuple
    points: dict
    bearings: tuple
    joints: tuple
    pose_axes: tuple
    pose_m: dict
    added_masses: tuple = ()
    motors: str = "servo"
    source: str = ""
    config: dict = field(default_factory=dict, compare=False, repr=False)
    geometry_path: object = None     # the measurement geometry file (`survey.geometry`), or None
    #: the column of the paper's Table 2 this stage models: "simulation" (the paper's own
    #: model) or "experiment" (a twin of the real stage); rows are assigned against it
    table_column: str = "experiment"

    # -- lookups -------------------------------------------------------------------------
    def body_index(self, name: str) -> int:
        for i, b in enumerate(self.bodies):
            if b.name == name:
                return i
        raise KeyError(name)

    def body(self, name: str) -> Body:
        return self.bodies[self.body_index(name)]

    @property
    def n_dof(self) -> int:
        return 6 * len(self.bodies)

    def dof_labels(self) -> list[str]:
        return [f"{b.name}.{d}" for b in self.bodies for d in DOF_NAMES]

    def offset_m(self, body: str, pose_m: dict | None = None) -> np.ndarray:
        """Translation of ``body`` at the pose (sum of the travel axes that carry it)."""
        pose = self.pose_m if pose_m is None else pose_m
        off = np.zeros(3)
        if body == GROUND:
            return off
        for ax in self.pose_axes:
            if body in ax.bodies:
                off = off + pose.get(ax.name, 0.0) * ax.direction
        return off

    def reference_m(self, body: str, pose_m: dict | None = None) -> np.ndarray:
        if body == GROUND:
            return np.zeros(3)
        return self.body(body).props.com_m + self.offset_m(body, pose_m)

    def point_position_m(self, point: str, pose_m: dict | None = None) -> np.ndarray:
        p = self.points[point]
        return p.at_m + self.offset_m(p.body, pose_m)

    # -- variants ------------------------------------------------------------------------
    def with_pose(self, **pose_m: float) -> "Stage":
        new = dict(self.pose_m)
        new.update(pose_m)
        return replace(self, pose_m=new)

    def with_added_masses(self, masses) -> "Stage":
        return replace(self, added_masses=tuple(self.added_masses) + tuple(masses))


@dataclass(frozen=True)
class Element:
    """One stiffness element after assembly: its K (n_dof x n_dof) and damping ratio."""

    name: str
    kind: str
    damping_ratio: float
    K: np.ndarray
    dynamic: StiffnessCurve | None = None   # K(f) = K ratio(f) for a frequency-dependent film

    def __post_init__(self):
        object.__setattr__(self, "K", readonly(self.K))


@dataclass(frozen=True)
class Assembly:
    """M and K of a stage at a pose (SI), with the per-element stiffness split."""

    stage: Stage
    pose_m: dict
    M: np.ndarray
    K: np.ndarray
    elements: tuple

    def __post_init__(self):
        object.__setattr__(self, "M", readonly(self.M))
        object.__setattr__(self, "K", readonly(self.K))

    @property
    def dof_labels(self) -> list[str]:
        return self.stage.dof_labels()

    def point_row(self, point: str, direction) -> np.ndarray:
        """Row vector c (n_dof) with c q = displacement of ``point`` along ``direction``."""
        return point_row(self.stage, self.pose_m, point, direction)

    @property
    def is_dynamic(self) -> bool:
        """True when some element's stiffness depends on frequency."""
        return any(e.dynamic is not None for e in self.elements)

    def stiffness_at(self, frequency_hz) -> np.ndarray:
        """K(f) (n_dof x n_dof, or (..., n_dof, n_dof) for an array of frequencies): the
        static K with every frequency-dependent element scaled by its k(f) / k(0)."""
        f = np.asarray(frequency_hz, float)
        K = np.broadcast_to(self.K, f.shape + self.K.shape).copy()
        for e in self.elements:
            if e.dynamic is not None:
                K += (e.dynamic.ratio_at(f) - 1.0)[..., None, None] * e.K
        return K


def _dof_slice(stage: Stage, body: str):
    if body == GROUND:
        return None
    i = stage.body_index(body)
    return slice(6 * i, 6 * i + 6)


def _rows(stage: Stage, pose_m: dict, a: str, b: str, p: np.ndarray, dirs):
    """Rows G (n_dirs x n_dof): relative displacement of b w.r.t. a at point p along dirs."""
    n = stage.n_dof
    rows = []
    sa, sb = _dof_slice(stage, a), _dof_slice(stage, b)
    Ja = point_jacobian(p - stage.reference_m(a, pose_m)) if sa else None
    Jb = point_jacobian(p - stage.reference_m(b, pose_m)) if sb else None
    for d in dirs:
        g = np.zeros(n)
        if sb:
            g[sb] += d @ Jb
        if sa:
            g[sa] -= d @ Ja
        rows.append(g)
    return np.array(rows)


def _spring_rows(stage: Stage, pose_m: dict, s: SlidingSpring) -> np.ndarray:
    """G (1 x n_dof) of one sliding spring at the pose, from its current application point."""
    p = s.at_m + stage.offset_m(s.carrier, pose_m)
    return _rows(stage, pose_m, s.stator, s.slider, p, [s.normal])


def _joint_rows(stage: Stage, pose_m: dict, j: Joint) -> tuple:
    """The rows of a joint's six stiffness terms: three translational G (1 x n_dof, relative
    displacement along global x, y, z at the joint) and three rotational g (n_dof,)."""
    p = j.at_m + stage.offset_m(j.carrier, pose_m)
    eye = np.eye(3)
    n = stage.n_dof
    sa, sb = _dof_slice(stage, j.a), _dof_slice(stage, j.b)
    G3 = _rows(stage, pose_m, j.a, j.b, p, eye)     # row k: along axis k, as on its own
    trans = tuple(G3[k:k + 1] for k in range(3))
    rot = []
    for k in range(3):
        g = np.zeros(n)
        if sb:
            g[sb.start + 3 + k] += 1.0
        if sa:
            g[sa.start + 3 + k] -= 1.0
        rot.append(g)
    return trans + tuple(rot)


def sliding_spring_stiffness(stage: Stage, pose_m: dict, s: SlidingSpring,
                             G: np.ndarray | None = None) -> np.ndarray:
    """K of one sliding spring at the pose: k G^T G, G from the current application point
    (``G``: the rows `_spring_rows` gives, when already known)."""
    if G is None:
        G = _spring_rows(stage, pose_m, s)
    return s.stiffness_n_per_m * G.T @ G


def joint_stiffness(stage: Stage, pose_m: dict, j: Joint, rows: tuple | None = None
                    ) -> np.ndarray:
    """K of one joint: sum over its non-zero terms of k G^T G (``rows``: `_joint_rows`)."""
    if rows is None:
        rows = _joint_rows(stage, pose_m, j)
    n = stage.n_dof
    K = np.zeros((n, n))
    for k in range(3):
        if j.stiffness[k] != 0.0:
            G = rows[k]
            K += j.stiffness[k] * G.T @ G
    for k in range(3):
        kr = j.stiffness[3 + k]
        if kr != 0.0:
            g = rows[3 + k]
            K += kr * np.outer(g, g)
    return K


@dataclass(frozen=True)
class Geometry:
    """What assembling a stage at a pose needs besides its stiffness values: the pose, M
    and the rows G of every sliding spring and joint (`stage_geometry`).

    It holds for every stage that differs from the one it was made of only in the
    stiffness values of its sliding springs and joints (``stiffness_n_per_m``,
    ``Joint.stiffness``): a calibration varying stiffnesses reuses it across evaluations
    (`assemble(..., geometry=)`), with K the same to the last bit as a full assembly.
    """

    pose_m: dict
    M: np.ndarray
    spring_rows: tuple           # per bearing: G (1 x n_dof)
    joint_rows: tuple            # per joint: 3 translational G (1 x n_dof), 3 rotational g

    def __post_init__(self):
        object.__setattr__(self, "M", readonly(self.M))


def _mass_matrix(stage: Stage, pose: dict) -> np.ndarray:
    n = stage.n_dof
    M = np.zeros((n, n))
    for i, b in enumerate(stage.bodies):
        ref = stage.reference_m(b.name, pose)
        off = stage.offset_m(b.name, pose)
        props = MassProperties(b.props.mass_kg, b.props.com_m + off, b.props.inertia_kg_m2)
        M[6 * i:6 * i + 6, 6 * i:6 * i + 6] = spatial_inertia(props, ref)
    for am in stage.added_masses:
        pt = stage.points[am.point]
        i = stage.body_index(pt.body)
        pm = point_mass(am.mass_kg, stage.point_position_m(am.point, pose))
        M[6 * i:6 * i + 6, 6 * i:6 * i + 6] += spatial_inertia(
            pm, stage.reference_m(pt.body, pose))
    return 0.5 * (M + M.T)


def _check_pose(stage: Stage, pose: dict) -> None:
    for ax in stage.pose_axes:
        v = pose.get(ax.name, 0.0)
        lo, hi = ax.travel_m
        if not lo <= v <= hi:
            from ..errors import invalid
            raise invalid(f"pose {ax.name} outside the travel "
                          f"[{lo * 1e3:g}, {hi * 1e3:g}] mm", value=f"{v * 1e3:g} mm")


def stage_geometry(stage: Stage, pose_m: dict | None = None) -> Geometry:
    """M and the element rows of ``stage`` at ``pose_m`` (default: the stage's pose)."""
    pose = dict(stage.pose_m if pose_m is None else pose_m)
    _check_pose(stage, pose)
    return Geometry(pose, _mass_matrix(stage, pose),
                    tuple(_spring_rows(stage, pose, s) for s in stage.bearings),
                    tuple(_joint_rows(stage, pose, j) for j in stage.joints))


def assemble(stage: Stage, pose_m: dict | None = None, *,
             geometry: Geometry | None = None) -> Assembly:
    """Assemble M and K (SI) of ``stage`` at ``pose_m`` (default: the stage's pose).

    M is block diagonal, one 6x6 spatial inertia per body about its reference point,
    including added point masses. K sums the sliding springs (with the lever arms of the
    pose) and the joints; motors contribute only when ``stage.motors == 'servo'``.

    ``geometry`` (`stage_geometry` of a stage that differs from ``stage`` only in stiffness
    values, at the same pose) skips M and the lever arms; the result is the same.
    """
    if geometry is None:
        geometry = stage_geometry(stage, pose_m)
    elif pose_m is not None and dict(pose_m) != geometry.pose_m:
        raise ValueError("the geometry was made at another pose")
    pose = dict(geometry.pose_m)
    n = stage.n_dof
    elements = []
    for s, G in zip(stage.bearings, geometry.spring_rows):
        elements.append(Element(s.name, s.kind, s.damping_ratio,
                                sliding_spring_stiffness(stage, pose, s, G), s.dynamic))
    for j, rows in zip(stage.joints, geometry.joint_rows):
        if j.role == "motor" and stage.motors == "free":
            continue
        elements.append(Element(j.name, j.kind, j.damping_ratio,
                                joint_stiffness(stage, pose, j, rows)))
    K = np.zeros((n, n))
    for e in elements:
        K += e.K
    K = 0.5 * (K + K.T)
    return Assembly(stage, pose, geometry.M, K, tuple(elements))


def point_row(stage: Stage, pose_m: dict, point: str, direction) -> np.ndarray:
    """Displacement of a named point along ``direction`` (unit 3-vector) as a row over q."""
    pt = stage.points[point]
    d = np.asarray(direction, float)
    d = d / np.linalg.norm(d)
    c = np.zeros(stage.n_dof)
    sl = _dof_slice(stage, pt.body)
    J = point_jacobian(stage.point_position_m(point, pose_m) - stage.reference_m(pt.body, pose_m))
    c[sl] = d @ J
    return c


def position_row(stage: Stage, pose_m: dict, body: str, position_m, direction) -> np.ndarray:
    """Like `point_row` for an arbitrary current position (m, global) on ``body``.

    The row is affine in the position, so a hit that lands a few mm off its point is the
    nominal row plus the offsets times the rows' derivatives (exact, not a linearisation).
    """
    d = np.asarray(direction, float)
    d = d / np.linalg.norm(d)
    c = np.zeros(stage.n_dof)
    c[_dof_slice(stage, body)] = d @ point_jacobian(np.asarray(position_m, float)
                                                    - stage.reference_m(body, pose_m))
    return c
