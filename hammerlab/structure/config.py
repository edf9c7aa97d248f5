"""Stage config (YAML) -> `Stage`. Every physical value carries its unit; see configs/stage.yaml."""

from __future__ import annotations

import copy
import hashlib
from pathlib import Path

import numpy as np

from ..configio import Field, Section, Tree, deep_merge, load_tree, shipped
from ..errors import InputError
from .. import units
from ..limits import BOUNDS as B
from . import inertia
from .model import (GROUND, AddedMass, Body, Joint, Point, PoseAxis, SlidingSpring, Stage,
                    StiffnessCurve)

#: the signed axis directions a config may name, and their unit vectors
DIRECTIONS = {"+X": (1, 0, 0), "-X": (-1, 0, 0), "+Y": (0, 1, 0), "-Y": (0, -1, 0),
              "+Z": (0, 0, 1), "-Z": (0, 0, -1)}
DEFAULT_STAGE = shipped("stage", "stage")
#: points one bearing ring may place (the air-foot has 12)
MAX_RING_POINTS = 1000


def _b(quantity: str) -> dict:
    """The plausibility bounds of ``quantity`` (`limits.BOUNDS`) as ``lo``/``hi``."""
    lo, hi = B[quantity]
    return {"lo": lo, "hi": hi}


def parse_direction(sec: Section, key: str, default=None) -> tuple[str, np.ndarray]:
    """A signed axis direction (``+Z``, ``-x``): its name in upper case and unit vector."""
    v = sec.raw(key, default) if default is not None else sec.raw(key)
    if isinstance(v, str) and v.upper() in DIRECTIONS and v[:1] in "+-":
        return v.upper(), np.array(DIRECTIONS[v.upper()], float)
    raise sec.error(key, "direction must be one of +X, -X, +Y, -Y, +Z, -Z", v)


# the keys of a part, by shape: (name, quantity, default, bounds ...)
_EXPLICIT = (Field("mass", "mass", positive=True, bounds="mass"),
             Field("center", "length", shape=(3,), bounds="length"),
             Field("inertia", "inertia", shape=(3,), nonnegative=True, bounds=(None, 1e6)))
_SOLID = (Field("density", "density", positive=True, bounds="density"),
          Field("hollow_fraction", "number", 0.0, bounds=(0.0, 0.95),
                provenance="[chosen] solid unless the config says how much is hollow"),
          Field("center", "length", shape=(3,), bounds="length"))
_BOX = (Field("size", "length", shape=(3,), positive=True, bounds="size"),)
_ROUND = (Field("axis", "text", "z", choices=("x", "y", "z")),
          Field("length", "length", positive=True, bounds="size"))
_CYLINDER = (Field("diameter", "length", positive=True, bounds="size"),)
_ANNULUS = (Field("outer_diameter", "length", positive=True, bounds="size"),
            Field("inner_diameter", "length", positive=True, bounds="size"))


def _part(sec: Section) -> tuple[str, inertia.MassProperties]:
    name = sec.string("name")
    shape = sec.string("shape", choices=["box", "cylinder", "annulus", "explicit"])
    if shape == "explicit":
        f = sec.fields(_EXPLICIT)
        props = inertia.MassProperties(f["mass"], f["center"], np.diag(f["inertia"]))
    elif shape == "box":
        f = sec.fields(_SOLID + _BOX)
        props = inertia.box(f["size"], f["density"], f["center"], f["hollow_fraction"])
    else:
        f = sec.fields(_SOLID + _ROUND + (_CYLINDER if shape == "cylinder" else _ANNULUS))
        r2 = f.get("diameter", f.get("outer_diameter")) / 2
        r1 = f.get("inner_diameter", 0.0) / 2
        if r1 >= r2:
            raise sec.error("inner_diameter", "must be smaller than outer_diameter",
                            sec.data["inner_diameter"])
        props = inertia.annulus(r1, r2, f["length"], f["density"], f["center"], f["axis"],
                                f["hollow_fraction"])
    sec.finish()
    return name, props


def _body(sec: Section) -> Body:
    name = sec.string("name")
    if name == GROUND:
        raise sec.error("name", f"'{GROUND}' is reserved for the fixed world", name)
    label = sec.string("label", name)
    parts = [_part(p) for p in sec.sections("parts")]
    if not parts:
        raise sec.error("parts", "a body needs at least one part", [])
    sec.string("description", "")
    sec.finish()
    total = parts[0][1]
    for _, p in parts[1:]:
        total = total + p
    return Body(name, label, total, tuple(parts))


def _check_body(sec: Section, key: str, value, names, allow_ground=True):
    ok = set(names) | ({GROUND} if allow_ground else set())
    if value not in ok:
        raise sec.error(key, f"no body of that name; known: {', '.join(sorted(ok))}", value)
    return value


def _points_list(sec: Section, key: str) -> np.ndarray:
    if key == "at" and "ring" in sec.data and "at" not in sec.data:
        return _ring(sec.section("ring"))
    v = sec.raw(key)
    try:
        arr = np.atleast_2d(units.parse(v, "length"))
    except units.UnitError as exc:
        raise sec.error(key, str(exc), v) from None
    if arr.shape[-1] != 3:
        raise sec.error(key, "points need three coordinates [x, y, z]", v)
    if arr.shape[0] > MAX_RING_POINTS:
        raise sec.error(key, f"more than {MAX_RING_POINTS} points", v)
    lo, hi = B["length"]
    if np.any(arr < lo) or np.any(arr > hi):
        raise sec.error(key, f"outside the plausible range ({lo:g} m .. {hi:g} m)", v)
    return arr


def _with_extends(data: dict, path: Path) -> Tree:
    """A stage mapping with the file it ``extends`` merged under it (`configio.load_tree`'s
    rule, for a mapping already in memory, e.g. a calibration's modified copy)."""
    if "extends" not in data:
        return data if isinstance(data, Tree) else deep_merge({}, data, str(path))
    from ..configio import resolve_config
    rest = Tree({k: v for k, v in data.items() if k != "extends"},
                {k: (data.source(k) if isinstance(data, Tree) else str(path))
                 for k in data if k != "extends"})
    base = resolve_config(data["extends"], "stage", base_dir=path.parent, file=str(path),
                          key="extends")
    return deep_merge(load_tree(base, "stage"), rest)


_FILM_CACHE: dict[str, float] = {}     # SHA-256 of a bearing file -> N/m per spring


def film_stiffness_n_per_m(path: Path) -> float:
    """Stiffness per sliding spring from the film solver at the bearing's equilibrium gap
    (eq. (5) of Bao & Mao 2016), solved once per distinct bearing file content (a
    calibration evaluates the stage hundreds of times; the film does not change). A
    bearing file names no other file, so its content alone is its input."""
    digest = hashlib.sha256(Path(path).read_bytes()).hexdigest()
    if digest not in _FILM_CACHE:
        from .. import bearing
        _FILM_CACHE[digest] = float(bearing.equilibrium_stiffness(Path(path))["stiffness_n_per_m"])
    return _FILM_CACHE[digest]


def _bearing_stiffness(sec: Section) -> float:
    """``stiffness: 75 N/um``, or ``stiffness: {solver: bearings/air_foot.yaml}``: the
    film solver's stiffness per sliding spring (`film_stiffness_n_per_m`), the path
    relative to the file that writes it, or a shipped bearing by name."""
    v = sec.data.get("stiffness")
    if not isinstance(v, dict) or set(v) == {"value", "unit"}:
        return sec.quantity("stiffness", "stiffness", positive=True, **_b("stiffness"))
    s = sec.section("stiffness")
    cfg = s.config_path("solver", "bearing")
    s.finish()
    return film_stiffness_n_per_m(cfg)


_DYNAMIC_CACHE: dict[str, StiffnessCurve] = {}   # SHA-256 of a bearing file -> its curve


def film_stiffness_curve(path: Path) -> StiffnessCurve:
    """k(f) / k(0) of a bearing from the linearised unsteady film (`bearing.dynamic`) over
    its ``dynamics.frequencies`` (default 50 lines 1 Hz - 2 kHz), solved once per distinct
    bearing file content."""
    digest = hashlib.sha256(Path(path).read_bytes()).hexdigest()
    if digest not in _DYNAMIC_CACHE:
        from ..bearing import dynamic_coefficients
        d = dynamic_coefficients(Path(path))
        _DYNAMIC_CACHE[digest] = StiffnessCurve(d.frequency_hz, d.stiffness_ratio,
                                                f"film of {Path(path).name}")
    return _DYNAMIC_CACHE[digest]


def _dynamic_stiffness(sec: Section) -> StiffnessCurve:
    """``dynamic: {solver: bearings/air_foot.yaml}`` (the film's k(f)/k(0)) or
    ``dynamic: {frequencies: "[1, 100, 1000] Hz", ratio: [1, 1.2, 1.5]}`` (a table): the
    bearing's stiffness scaled by the ratio at each frequency."""
    if sec.has("solver"):
        cfg = sec.config_path("solver", "bearing")
        sec.finish()
        return film_stiffness_curve(cfg)
    f = sec.quantity("frequencies", "frequency", shape=(None,), nonnegative=True,
                     hi=B["frequency"][1])
    r = sec.quantity("ratio", "dimensionless", shape=(None,), positive=True, lo=1e-3, hi=1e3)
    sec.finish()
    if f.size != r.size or f.size < 1:
        raise sec.error("ratio", f"needs one ratio per frequency ({f.size})", sec.data["ratio"])
    if np.any(np.diff(f) <= 0):
        raise sec.error("frequencies", "must increase", sec.data["frequencies"])
    return StiffnessCurve(f, r, f"table in {sec.file}")


_RING = (Field("center", "length", shape=(3,), bounds="length"),
         Field("radius", "length", positive=True, bounds="size"),
         Field("count", "integer", bounds=(1, MAX_RING_POINTS)),
         Field("start_angle", "angle", 0.0, bounds="angle"))


def _ring(sec: Section) -> np.ndarray:
    """Points equally spaced on a horizontal circle: ``ring: {center, radius, count, start}``."""
    f = sec.fields(_RING)
    sec.finish()
    n = f["count"]
    a = f["start_angle"] + 2 * np.pi * np.arange(n) / n
    return f["center"] + f["radius"] * np.stack([np.cos(a), np.sin(a), np.zeros(n)], axis=1)


_HEAD = (Field("name", "text"), Field("source", "text", ""), Field("description", "text", ""))
_MODE = (Field("motors", "text", "servo", choices=("servo", "free")),
         Field("table_column", "text", "experiment", choices=("experiment", "simulation")))


def _stage_tree(path: Path, data: dict | None, overrides: dict | None,
                settings: tuple) -> Tree:
    """The stage mapping: the file (or ``data``) over what it extends, ``overrides``
    merged over that, then each ``(key path, value, origin)`` of ``settings`` written."""
    from .. import keypath
    data = load_tree(path, "stage") if data is None else _with_extends(data, path)
    if overrides:
        data = deep_merge(data, overrides, str(path))
    if settings:
        data = copy.deepcopy(data)          # never edit the caller's mapping
    for kp, value, origin in settings:
        _check_named(data, kp, origin)
        keypath.assign(data, kp, value, origin=origin, key=f"stage.{kp}",
                       what=f"the stage config {path.name}")
    return data


#: the stage's mappings of named things, and what one of them is called in a message
NAMED = {"bearings": "bearing", "joints": "joint", "points": "point", "pose_axes": "pose axis"}


def _check_named(data: dict, kp: str, origin: str | None) -> None:
    """A setting's key path must address a bearing, joint, point or pose axis the stage
    has (writing one would create a half-defined one, reported as its missing keys)."""
    from .. import keypath
    try:
        tokens = keypath.parse(kp)
    except ValueError:
        return                          # keypath.assign names the bad path
    if len(tokens) < 3 or tokens[0] not in NAMED or not isinstance(data.get(tokens[0]), dict):
        return
    known = data[tokens[0]]
    if tokens[1] not in known:
        raise InputError(f"no {NAMED[tokens[0]]} '{tokens[1]}' in the stage; known: "
                         f"{', '.join(sorted(map(str, known)))}", file=origin,
                         key=f"stage.{kp}", value=tokens[1])


def load_stage(path: str | Path | None = None, data: dict | None = None,
               pose_override: dict | None = None, motors_override: str | None = None,
               overrides: dict | None = None, settings: tuple = ()) -> Stage:
    """Read a stage config file (or an already loaded mapping ``data`` of ``path``).

    ``overrides`` (a `configio.Tree` whose origins name the file that wrote them, e.g. a
    test's ``stage_overrides``) is merged over the stage after its ``extends``; then each
    ``(key path, value, origin)`` of ``settings`` (a campaign's ``stage.*`` sweep) is
    written at its path (`keypath.assign`).
    """
    path = Path(path) if path is not None else DEFAULT_STAGE
    try:
        return _load_stage(path, data, pose_override, motors_override, overrides, settings)
    except InputError as exc:
        raise _in_overrides(exc, overrides) or exc from None


#: the key of a test file whose mapping is merged over its stage
OVERRIDES_KEY = "stage_overrides"


def _in_overrides(exc: InputError, overrides: dict | None) -> InputError | None:
    """``exc`` named by its full key path in the test file, when the bad value came from
    that file's ``stage_overrides`` (the merged stage knows its key only by the stage's
    path); None otherwise."""
    if not overrides or not exc.key:
        return None
    top = exc.key.split(".")[0].split("[")[0]
    if top not in overrides or exc.key.startswith(OVERRIDES_KEY + "."):
        return None
    src = overrides.source(top) if isinstance(overrides, Tree) else None
    if src is None or exc.file != src:
        return None
    return InputError(exc.message, file=exc.file, key=f"{OVERRIDES_KEY}.{exc.key}",
                      value=exc.value, has_value=exc.has_value)


def _load_stage(path: Path, data, pose_override, motors_override, overrides,
                settings) -> Stage:
    data = _stage_tree(path, data, overrides, settings)
    root = Section(data, str(path))
    head = root.fields(_HEAD)
    # the survey's measurement geometry (configs/geometry.yaml), read by `hammerlab.survey`
    geometry = root.config_path("geometry", "geometry") if root.has("geometry") else None
    mode = root.fields(_MODE)
    motors = motors_override or mode["motors"]
    bodies = tuple(_body(s) for s in root.sections("bodies"))
    names = [b.name for b in bodies]
    if len(set(names)) != len(names):
        raise root.error("bodies", "body names must be unique", names)
    axes = _pose_axes(root.section("pose_axes"), names)
    pose, pose_where = _pose(root.section("pose", None), axes, pose_override)
    points = _points(root.section("points"), names)
    bearings = _bearings(root.section("bearings"), names)
    joints = _joints(root.section("joints", None), names)
    added = _added_masses(root.sections("added_masses", None), points)
    root.finish()
    stage = Stage(head["name"], bodies, points, bearings, joints, axes, pose, added, motors,
                  head["source"] or str(path), data, geometry, mode["table_column"])
    _check_pose(axes, pose, pose_where, path)
    return stage


def _pose_axes(sec: Section, names: list) -> tuple[PoseAxis, ...]:
    axes = []
    for ax_name, _ in sec.items():
        s = sec.section(ax_name)
        _, direction = parse_direction(s, "direction")
        carried = s.raw("bodies")
        if not isinstance(carried, list) or not carried:
            raise s.error("bodies", "expected a list of body names", carried)
        for i, b in enumerate(carried):
            _check_body(s, f"bodies[{i}]", b, names, allow_ground=False)
        travel = s.quantity("travel", "length", shape=(2,), **_b("length"))
        if travel[0] > travel[1]:
            raise s.error("travel", "lower end above upper end", s.data["travel"])
        s.finish()
        axes.append(PoseAxis(ax_name, direction, tuple(carried), (travel[0], travel[1])))
    return tuple(axes)


def _pose(sec: Section, axes, override: dict | None) -> tuple[dict, dict]:
    """The pose {axis: m} and, per axis, where its value was written (file, key), for the
    travel check (`_check_pose`): the stage's ``pose``, then the test file's pose (a Tree
    naming its file) or the command line's ``--pose``."""
    pose, where = {}, {}
    known = [a.name for a in axes]
    for k, _ in sec.items():
        if k not in known:
            raise sec.error(k, f"no pose axis of that name; known: {', '.join(known)}",
                            sec.data[k])
        pose[k] = sec.quantity(k, "length", **_b("length"))
        where[k] = (sec.source(k), f"pose.{k}")
    for k, v in (override or {}).items():
        src = override.source(k) if isinstance(override, Tree) else None
        where[k] = (src, f"pose.{k}") if src else (None, "--pose")
        if k not in known:
            raise InputError(f"no pose axis of that name; known: {', '.join(known)}",
                             file=where[k][0], key=where[k][1], value=k)
        pose[k] = v
    return pose, where


def _check_pose(axes, pose: dict, where: dict, path: Path) -> None:
    """Refuse a pose outside an axis's travel, naming the file that wrote it."""
    for ax in axes:
        v = pose.get(ax.name, 0.0)
        if not ax.travel_m[0] <= v <= ax.travel_m[1]:
            file, key = where.get(ax.name, (str(path), f"pose.{ax.name}"))
            raise InputError(f"outside the travel [{ax.travel_m[0] * 1e3:g}, "
                             f"{ax.travel_m[1] * 1e3:g}] mm of {ax.name}", file=file,
                             key=key, value=f"{v * 1e3:g} mm")


_POINT = (Field("at", "length", shape=(3,), bounds="length"),
          Field("description", "text", ""))


def _points(sec: Section, names: list) -> dict[str, Point]:
    points = {}
    for pname, _ in sec.items():
        s = sec.section(pname)
        body = _check_body(s, "body", s.string("body"), names, allow_ground=False)
        f = s.fields(_POINT)
        s.finish()
        points[pname] = Point(pname, body, f["at"], f["description"])
    return points


def _bearings(sec: Section, names: list) -> tuple[SlidingSpring, ...]:
    out = []
    for kind, _ in sec.items():
        s = sec.section(kind)
        k = _bearing_stiffness(s)
        dyn = _dynamic_stiffness(s.section("dynamic")) if s.has("dynamic") else None
        zeta = s.number("damping_ratio", lo=0.0, hi=1.0)
        s.string("description", "")
        for pad in s.sections("pads"):
            pname, stator, slider, carrier, normal, at = _pad(pad, names)
            for i, p in enumerate(at):
                out.append(SlidingSpring(f"{pname}_{i + 1}", kind, stator, slider, carrier,
                                         normal, p, k, zeta, dyn))
        s.finish()
    return tuple(out)


def _pad(pad: Section, names: list) -> tuple:
    """(name, stator, slider, carried_by, normal, points) of one bearing pad pattern."""
    pname = pad.string("name")
    stator = _check_body(pad, "stator", pad.string("stator"), names)
    slider = _check_body(pad, "slider", pad.string("slider"), names, allow_ground=False)
    if stator == slider:
        raise pad.error("slider", "stator and slider must be different bodies", slider)
    carrier = _check_body(pad, "carried_by", pad.string("carried_by", slider), names)
    if carrier not in (stator, slider):
        raise pad.error("carried_by", "must be the stator or the slider", carrier)
    _, normal = parse_direction(pad, "normal")
    at = _points_list(pad, "at")
    if pad.has("offset"):
        # a pattern written about its own centre (symmetric pads: +-x, +-y)
        at = at + pad.quantity("offset", "length", shape=(3,), **_b("length"))
    pad.string("description", "")
    pad.finish()
    return pname, stator, slider, carrier, normal, at


_TRANSLATION = tuple(Field(ax, "stiffness", 0.0, nonnegative=True,
                           bounds=(None, B["stiffness"][1])) for ax in "xyz")
_ROTATION = tuple(Field(ax, "rotational_stiffness", 0.0, nonnegative=True,
                        bounds=(None, B["rotational_stiffness"][1])) for ax in ("rx", "ry", "rz"))
_JOINT_TAIL = (Field("damping_ratio", "number", bounds="damping_ratio"),
               Field("description", "text", ""))


def _joints(sec: Section, names: list) -> tuple[Joint, ...]:
    joints = []
    for jname, _ in sec.items():
        s = sec.section(jname)
        role = s.string("role", choices=["structural", "mount", "motor"])
        a, b = _between(s, names)
        carrier = _check_body(s, "carried_by", s.string("carried_by", b), names)
        at = _points_list(s, "at")
        k = np.array([*_stiffnesses(s, "stiffness", _TRANSLATION),
                      *_stiffnesses(s, "rotational_stiffness", _ROTATION)])
        if not np.any(k):
            raise s.error("stiffness", "a joint needs at least one non-zero stiffness",
                          s.data.get("stiffness"))
        zeta = s.fields(_JOINT_TAIL)["damping_ratio"]
        s.finish()
        for i, p in enumerate(at):
            joints.append(Joint(f"{jname}_{i + 1}" if len(at) > 1 else jname, jname, role, a,
                                b, carrier, p, k, zeta))
    return tuple(joints)


def _between(s: Section, names: list) -> tuple[str, str]:
    between = s.raw("between")
    if not (isinstance(between, list) and len(between) == 2):
        raise s.error("between", "expected two body names [a, b]", between)
    a = _check_body(s, "between[0]", between[0], names)
    b = _check_body(s, "between[1]", between[1], names)
    if a == b:
        raise s.error("between", "a joint needs two different bodies", between)
    return a, b


def _stiffnesses(s: Section, key: str, table) -> list[float]:
    sub = s.section(key, None)
    out = list(sub.fields(table).values())
    sub.finish()
    return out


def _added_masses(secs: list[Section], points: dict) -> tuple[AddedMass, ...]:
    added = []
    for i, s in enumerate(secs):
        pt = s.string("point")
        if pt not in points:
            raise s.error("point", f"no point of that name; known: {', '.join(points)}", pt)
        m = s.quantity("mass", "mass", positive=True, **_b("mass"))
        s.finish()
        added.append(AddedMass(f"added_{i + 1}", pt, m))
    return tuple(added)


def parse_pose(text: str | None) -> dict:
    """``x=100mm,y=-50mm`` -> {'x': 0.1, 'y': -0.05} (metres). Units are required."""
    if not text:
        return {}
    out = {}
    for item in text.split(","):
        if "=" not in item:
            raise InputError("expected name=value with a unit, e.g. x=100mm", key="--pose",
                             value=item)
        k, v = item.split("=", 1)
        try:
            out[k.strip()] = units.parse(v.strip(), "length")
        except units.UnitError as exc:
            raise InputError(str(exc), key="--pose", value=item) from None
    return out
