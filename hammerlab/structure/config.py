"""Stage config (YAML) -> `Stage`. Every physical value carries its unit; see configs/stage.yaml."""

from __future__ import annotations

import copy
import hashlib
from pathlib import Path

import numpy as np

from ..configio import Section, Tree, deep_merge, load_tree, load_yaml, shipped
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


def _part(sec: Section) -> tuple[str, inertia.MassProperties]:
    name = sec.string("name")
    shape = sec.string("shape", choices=["box", "cylinder", "annulus", "explicit"])
    if shape == "explicit":
        mass = sec.quantity("mass", "mass", positive=True, **_b("mass"))
        center = sec.quantity("center", "length", shape=(3,), **_b("length"))
        I = sec.quantity("inertia", "inertia", shape=(3,), nonnegative=True, hi=1e6)
        props = inertia.MassProperties(mass, center, np.diag(I))
    else:
        density = sec.quantity("density", "density", positive=True, **_b("density"))
        hollow = sec.number("hollow_fraction", 0.0, lo=0.0, hi=0.95)
        center = sec.quantity("center", "length", shape=(3,), **_b("length"))
        if shape == "box":
            size = sec.quantity("size", "length", shape=(3,), positive=True, **_b("size"))
            props = inertia.box(size, density, center, hollow)
        else:
            axis = sec.string("axis", "z", choices=["x", "y", "z"])
            length = sec.quantity("length", "length", positive=True, **_b("size"))
            if shape == "cylinder":
                r2 = sec.quantity("diameter", "length", positive=True, **_b("size")) / 2
                r1 = 0.0
            else:
                r2 = sec.quantity("outer_diameter", "length", positive=True, **_b("size")) / 2
                r1 = sec.quantity("inner_diameter", "length", positive=True, **_b("size")) / 2
                if r1 >= r2:
                    raise sec.error("inner_diameter", "must be smaller than outer_diameter",
                                    sec.data["inner_diameter"])
            props = inertia.annulus(r1, r2, length, density, center, axis, hollow)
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
    if not isinstance(v, dict):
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
    bearing's stiffness scaled by the ratio at each frequency (issue 16)."""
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


def _ring(sec: Section) -> np.ndarray:
    """Points equally spaced on a horizontal circle: ``ring: {center, radius, count, start}``."""
    c = sec.quantity("center", "length", shape=(3,), **_b("length"))
    r = sec.quantity("radius", "length", positive=True, **_b("size"))
    n = sec.number("count", lo=1, hi=MAX_RING_POINTS, integer=True)
    a0 = sec.quantity("start_angle", "angle", 0.0, **_b("angle"))
    sec.finish()
    a = a0 + 2 * np.pi * np.arange(n) / n
    return c + r * np.stack([np.cos(a), np.sin(a), np.zeros(n)], axis=1)


def load_stage(path: str | Path | None = None, data: dict | None = None,
               pose_override: dict | None = None, motors_override: str | None = None,
               overrides: dict | None = None, settings: tuple = ()) -> Stage:
    """Read a stage config file (or an already loaded mapping ``data`` of ``path``).

    ``overrides`` (a `configio.Tree` whose origins name the file that wrote them, e.g. a
    test's ``stage_overrides``) is merged over the stage after its ``extends``; then each
    ``(key path, value, origin)`` of ``settings`` (a campaign's ``stage.*`` sweep) is
    written at its path (`keypath.assign`).
    """
    from .. import keypath
    path = Path(path) if path is not None else DEFAULT_STAGE
    data = load_tree(path, "stage") if data is None else _with_extends(data, path)
    if overrides:
        data = deep_merge(data, overrides, str(path))
    if settings:
        data = copy.deepcopy(data)          # never edit the caller's mapping
    for kp, value, origin in settings:
        keypath.assign(data, kp, value, origin=origin, key=f"stage.{kp}",
                       what=f"the stage config {path.name}")
    root = Section(data, str(path))
    name = root.string("name")
    source = root.string("source", "")
    root.string("description", "")
    # the survey's measurement geometry (configs/geometry.yaml), read by `hammerlab.survey`
    geometry = root.config_path("geometry", "geometry") if root.has("geometry") else None
    motors = root.string("motors", "servo", choices=["servo", "free"])
    table_column = root.string("table_column", "experiment", choices=["experiment", "simulation"])
    if motors_override:
        motors = motors_override
    bodies = tuple(_body(s) for s in root.sections("bodies"))
    names = [b.name for b in bodies]
    if len(set(names)) != len(names):
        raise root.error("bodies", "body names must be unique", names)
    # pose axes and pose
    axes = []
    for ax_name, _ in root.section("pose_axes").items():
        s = root.section("pose_axes").section(ax_name)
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
    pose_sec = root.section("pose", None)
    pose = {}
    # where each pose value was written, for the travel check below
    pose_where = {}
    known_axes = ", ".join(a.name for a in axes)
    for k, _ in pose_sec.items():
        if k not in [a.name for a in axes]:
            raise pose_sec.error(k, f"no pose axis of that name; known: {known_axes}",
                                 pose_sec.data[k])
        pose[k] = pose_sec.quantity(k, "length", **_b("length"))
        pose_where[k] = (pose_sec.source(k), f"pose.{k}")
    if pose_override:
        # a test file's pose (a Tree naming its file) or the command line's --pose
        for k, v in pose_override.items():
            src = pose_override.source(k) if isinstance(pose_override, Tree) else None
            where = (src, f"pose.{k}") if src else (None, "--pose")
            if k not in [a.name for a in axes]:
                raise InputError(f"no pose axis of that name; known: {known_axes}",
                                 file=where[0], key=where[1], value=k)
            pose[k] = v
            pose_where[k] = where
    # points
    points = {}
    psec = root.section("points")
    for pname, _ in psec.items():
        s = psec.section(pname)
        body = _check_body(s, "body", s.string("body"), names, allow_ground=False)
        at = s.quantity("at", "length", shape=(3,), **_b("length"))
        desc = s.string("description", "")
        s.finish()
        points[pname] = Point(pname, body, at, desc)
    # bearings
    bearings = []
    bsec = root.section("bearings")
    for kind, _ in bsec.items():
        s = bsec.section(kind)
        k = _bearing_stiffness(s)
        dyn = _dynamic_stiffness(s.section("dynamic")) if s.has("dynamic") else None
        zeta = s.number("damping_ratio", lo=0.0, hi=1.0)
        s.string("description", "")
        for pad in s.sections("pads"):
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
            for i, p in enumerate(at):
                bearings.append(SlidingSpring(f"{pname}_{i + 1}", kind, stator, slider, carrier,
                                              normal, p, k, zeta, dyn))
        s.finish()
    # joints
    joints = []
    jsec = root.section("joints", None)
    for jname, _ in jsec.items():
        s = jsec.section(jname)
        role = s.string("role", choices=["structural", "mount", "motor"])
        between = s.raw("between")
        if not (isinstance(between, list) and len(between) == 2):
            raise s.error("between", "expected two body names [a, b]", between)
        a = _check_body(s, "between[0]", between[0], names)
        b = _check_body(s, "between[1]", between[1], names)
        if a == b:
            raise s.error("between", "a joint needs two different bodies", between)
        carrier = _check_body(s, "carried_by", s.string("carried_by", b), names)
        at = _points_list(s, "at")
        kt = np.zeros(3)
        kr = np.zeros(3)
        ts = s.section("stiffness", None)
        for i, ax in enumerate("xyz"):
            kt[i] = ts.quantity(ax, "stiffness", 0.0, nonnegative=True, hi=B["stiffness"][1])
        ts.finish()
        rs = s.section("rotational_stiffness", None)
        for i, ax in enumerate(("rx", "ry", "rz")):
            kr[i] = rs.quantity(ax, "rotational_stiffness", 0.0, nonnegative=True,
                                 hi=B["rotational_stiffness"][1])
        rs.finish()
        if not np.any(kt) and not np.any(kr):
            raise s.error("stiffness", "a joint needs at least one non-zero stiffness",
                          s.data.get("stiffness"))
        zeta = s.number("damping_ratio", lo=0.0, hi=1.0)
        s.string("description", "")
        s.finish()
        for i, p in enumerate(at):
            joints.append(Joint(f"{jname}_{i + 1}" if len(at) > 1 else jname, jname, role, a, b,
                                carrier, p, np.concatenate([kt, kr]), zeta))
    added = []
    for i, s in enumerate(root.sections("added_masses", None)):
        pt = s.string("point")
        if pt not in points:
            raise s.error("point", f"no point of that name; known: {', '.join(points)}", pt)
        m = s.quantity("mass", "mass", positive=True, **_b("mass"))
        s.finish()
        added.append(AddedMass(f"added_{i + 1}", pt, m))
    root.finish()
    stage = Stage(name, bodies, points, tuple(bearings), tuple(joints), tuple(axes), pose,
                  tuple(added), motors, source or str(path), data, geometry, table_column)
    # validate the pose against the travel now, with the file named
    for ax in axes:
        v = pose.get(ax.name, 0.0)
        if not ax.travel_m[0] <= v <= ax.travel_m[1]:
            file, key = pose_where.get(ax.name, (str(path), f"pose.{ax.name}"))
            raise InputError(f"outside the travel [{ax.travel_m[0] * 1e3:g}, "
                             f"{ax.travel_m[1] * 1e3:g}] mm of {ax.name}", file=file,
                             key=key, value=f"{v * 1e3:g} mm")
    return stage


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
