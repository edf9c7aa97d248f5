"""Bearing configs (YAML) -> validated `Bearing` objects, every value with its unit.

See ``configs/bearings/*.yaml`` for the three bearing types of the stage and the
reasoning behind the dimensions the paper lost.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import units
from ..limits import BOUNDS, FILM_BYTES_PER_CELL, FILM_SECONDS_PER_CELL, check_job
from ..configio import REQUIRED, Field, Section, load_yaml
from ..errors import InputError
from .film import (DEFAULT_DYNAMIC_FREQUENCIES_HZ, Bearing, Dynamics, FilmSolver, Gas,
                   Operating, Restrictor)
from .geometry import AnnularBearing, CircularPad, GridError, RectangularPad, \
    layout_problem, resolution_problem

STANDARD_GRAVITY = 9.80665
#: cells along one axis of a film grid, and gaps in one analysis
MAX_CELLS_1D = 100_000
_SIZE = BOUNDS["size"]
_P = BOUNDS["pressure"]
_LENGTH = dict(zip(("lo", "hi"), BOUNDS["length"]))
MAX_GAPS = 10_000


_PRESSURES = (Field("ambient_pressure", "pressure", 101325.0, positive=True, bounds="pressure",
                     attr="ambient_pa", provenance="[chosen] standard atmosphere"),
              Field("supply_pressure", "pressure", positive=True, bounds="pressure",
                    attr="supply_pa"))
_AIR = (Field("viscosity", "viscosity", 1.81e-5, positive=True, bounds="viscosity",
              attr="viscosity_pa_s", provenance="[chosen] air at 20 C"),
        Field("temperature", "temperature", 293.15, positive=True, bounds="temperature",
              attr="temperature_k", provenance="[chosen] 20 C"),
        Field("gas_constant", "gas_constant", 287.05, positive=True, bounds="gas_constant",
              attr="gas_constant_j_per_kg_k", provenance="[chosen] dry air"),
        Field("gamma", "number", 1.4, bounds=(1.0001, 2.0), provenance="[chosen] dry air"))


def _gas(sec: Section) -> Gas:
    p = sec.fields(_PRESSURES)
    if p["supply_pa"] <= p["ambient_pa"]:
        raise sec.error("supply_pressure", f"must exceed the ambient pressure "
                        f"({p['ambient_pa']:g} Pa); supply pressures are absolute",
                        sec.data["supply_pressure"])
    gas = Gas(**p, **sec.fields(_AIR))
    sec.finish()
    return gas


def _depth(sec: Section, key: str, default=REQUIRED) -> float:
    """A pocket's or chamber's depth: none (0) .. the `limits` bound of a recess."""
    lo, hi = BOUNDS["depth"]
    return sec.quantity(key, "length", default, nonnegative=True, lo=lo, hi=hi)


def _geometry(kind: str, sec: Section, grid: Section, ambient: float):
    if kind == "circular":
        g = CircularPad(outer_radius_m=sec.quantity("outer_radius", "length", positive=True, lo=_SIZE[0], hi=_SIZE[1]),
                        pocket_radius_m=sec.quantity("pocket_radius", "length", positive=True, lo=_SIZE[0], hi=_SIZE[1]),
                        pocket_depth_m=_depth(sec, "pocket_depth", 0.0),
                        radial_cells=grid.number("radial_cells", 200, lo=2, hi=MAX_CELLS_1D,
                                                 integer=True),
                        angular_cells=grid.number("angular_cells", 1, lo=1, hi=MAX_CELLS_1D,
                                                  integer=True))
        _check_grid(grid, ("radial_cells", "angular_cells"), g.radial_cells * g.angular_cells)
        if g.pocket_radius_m >= g.outer_radius_m:
            raise sec.error("pocket_radius", "must be smaller than outer_radius",
                            sec.data["pocket_radius"])
        size = 2 * g.pocket_radius_m
    elif kind == "annular":
        ch = sec.section("chamber")
        g = AnnularBearing(
            inner_radius_m=sec.quantity("inner_radius", "length", positive=True, lo=_SIZE[0], hi=_SIZE[1]),
            outer_radius_m=sec.quantity("outer_radius", "length", positive=True, lo=_SIZE[0], hi=_SIZE[1]),
            inner_pressure_pa=sec.quantity("inner_pressure", "pressure", ambient, positive=True, lo=_P[0], hi=_P[1]),
            outer_pressure_pa=sec.quantity("outer_pressure", "pressure", ambient, positive=True, lo=_P[0], hi=_P[1]),
            n_feeds=sec.number("feeds", lo=1, hi=1000, integer=True),
            feed_radius_m=sec.quantity("feed_radius", "length", positive=True, lo=_SIZE[0], hi=_SIZE[1]),
            chamber_radial_m=ch.quantity("radial_length", "length", positive=True, lo=_SIZE[0], hi=_SIZE[1]),
            chamber_tangential_m=ch.quantity("tangential_length", "length", positive=True, lo=_SIZE[0], hi=_SIZE[1]),
            chamber_depth_m=_depth(ch, "depth"),
            radial_cells=grid.number("radial_cells", 148, lo=2, hi=MAX_CELLS_1D, integer=True),
            angular_cells=grid.number("angular_cells", 128, lo=2, hi=MAX_CELLS_1D,
                                      integer=True))
        _check_grid(grid, ("radial_cells", "angular_cells"), g.radial_cells * g.angular_cells)
        ch.finish()
        if g.inner_radius_m >= g.outer_radius_m:
            raise sec.error("inner_radius", "must be smaller than outer_radius",
                            sec.data["inner_radius"])
        size = min(g.chamber_radial_m, g.chamber_tangential_m)
    else:
        feeds = []
        for f in sec.sections("feeds"):
            feeds.append((f.quantity("x", "length", **_LENGTH), f.quantity("y", "length", **_LENGTH)))
            f.finish()
        if not feeds:
            raise sec.error("feeds", "needs at least one feed", [])
        g = RectangularPad(length_x_m=sec.quantity("length_x", "length", positive=True, lo=_SIZE[0], hi=_SIZE[1]),
                           length_y_m=sec.quantity("length_y", "length", positive=True, lo=_SIZE[0], hi=_SIZE[1]),
                           feeds_m=tuple(feeds),
                           pocket_side_m=sec.quantity("pocket_side", "length", positive=True, lo=_SIZE[0], hi=_SIZE[1]),
                           pocket_depth_m=_depth(sec, "pocket_depth"),
                           cells_x=grid.number("cells_x", 200, lo=2, hi=MAX_CELLS_1D,
                                               integer=True),
                           cells_y=grid.number("cells_y", 120, lo=2, hi=MAX_CELLS_1D,
                                               integer=True))
        _check_grid(grid, ("cells_x", "cells_y"), g.cells_x * g.cells_y)
        size = g.pocket_side_m
    _check_geometry(g, sec, grid)
    sec.finish()
    grid.finish()
    return g, size


def _check_geometry(g, sec: Section, grid: Section) -> None:
    """The parts of a bearing must fit the bearing they are part of: chambers in the land,
    pockets in the pad and apart, a pocket no deeper than it is wide (deeper, it is a bore
    whose gas volume the film model leaves out), the grid fine enough to resolve them."""
    problem = layout_problem(g)
    if problem:
        part, k, why = problem
        if part == "feed":
            raise sec.error(f"feeds[{k}]", why, sec.data["feeds"][k])
        if part == "feed_radius":
            raise sec.error("feed_radius", why, sec.data["feed_radius"])
        ch = sec.section("chamber")
        raise ch.error("tangential_length", why, ch.data["tangential_length"])
    if isinstance(g, AnnularBearing):
        depth_key, depth_sec = "depth", sec.section("chamber")
        width = min(g.chamber_radial_m, g.chamber_tangential_m)
    elif isinstance(g, RectangularPad):
        depth_key, depth_sec, width = "pocket_depth", sec, g.pocket_side_m
    else:
        depth_key, depth_sec, width = "pocket_depth", sec, 2 * g.pocket_radius_m
    mm = 1e3
    if g.pocket_depth_m > width:
        raise depth_sec.error(depth_key, f"deeper than the pocket is wide ({width * mm:g} mm)",
                              depth_sec.data[depth_key])
    problem = resolution_problem(g)
    if problem:
        keys = ("radial_cells", "angular_cells") if isinstance(g, AnnularBearing) \
            else ("cells_x", "cells_y")
        key = keys[problem[0]]
        raise grid.error(key, problem[1], grid.data.get(key, "default"))


def _vacuum_room(g) -> tuple[float, str]:
    """The largest radius a vacuum preload chamber may have in bearing ``g``, and what
    bounds it: an air-foot's vacuum lies inside the inner vent groove, which seals it from
    the land; a pad's inside the pad."""
    if isinstance(g, AnnularBearing):
        return g.inner_radius_m, "the land's inner_radius"
    if isinstance(g, CircularPad):
        return g.outer_radius_m, "the pad's outer_radius"
    return min(g.length_x_m, g.length_y_m) / 2, "half the pad's shorter side"


def _preload(sec: Section, ambient: float, g) -> float:
    if sec.has("force"):
        f = sec.quantity("force", "force", nonnegative=True, hi=BOUNDS["force"][1])
    else:
        p_vac = sec.quantity("vacuum_pressure", "pressure", positive=True, lo=_P[0], hi=_P[1])
        if p_vac >= ambient:
            raise sec.error("vacuum_pressure", "must be below the ambient pressure "
                            "(vacuum pressures are absolute)", sec.data["vacuum_pressure"])
        room, what = _vacuum_room(g)
        if sec.has("vacuum_radius"):
            r = sec.quantity("vacuum_radius", "length", positive=True, lo=_SIZE[0], hi=_SIZE[1])
            if r > room:
                raise sec.error("vacuum_radius", f"larger than the bearing: more than {what} "
                                f"({room * 1e3:g} mm)", sec.data["vacuum_radius"])
            area = np.pi * r ** 2
        elif not sec.has("vacuum_area"):
            raise sec.error("vacuum_radius", "missing required key (or give vacuum_area)")
        else:
            area = sec.quantity("vacuum_area", "area", positive=True,
                                hi=BOUNDS["size"][1] ** 2)
            if area > np.pi * room ** 2:
                raise sec.error("vacuum_area", f"larger than the bearing: more than a circle "
                                f"of {what} ({np.pi * room ** 2 * 1e6:.4g} mm^2)",
                                sec.data["vacuum_area"])
        f = (ambient - p_vac) * area
    sec.finish()
    return f


def parse_gaps(value, what: str = "gap", **where) -> tuple:
    """A gap or list of gaps with units (``"8um"``, ``"5um,10um"``, ``"[5, 10] um"``) in m."""
    try:
        if isinstance(value, str) and "," in value and not value.strip().startswith("["):
            gaps = [units.parse(v, "length") for v in value.split(",") if v.strip()]
        else:
            gaps = np.atleast_1d(units.parse(value, "length")).tolist()
    except units.UnitError as exc:
        raise InputError(f"{what}: {exc}", value=value, **where) from None
    if not gaps:
        raise InputError(f"{what}: no gap given", value=value, **where)
    bad = [g for g in gaps if not g > 0]
    if bad:
        raise InputError(f"{what}: gaps must be positive", value=value, **where)
    lo, hi = BOUNDS["gap"]
    if any(not lo <= g <= hi for g in gaps):
        raise InputError(f"{what}: outside the plausible range of an air film ({lo * 1e6:g} um "
                         f".. {hi * 1e3:g} mm)", value=value, **where)
    if len(gaps) > MAX_GAPS:
        raise InputError(f"{what}: more than {MAX_GAPS} gaps", value=value, **where)
    return tuple(float(g) for g in gaps)


def _check_grid(grid: Section, keys: tuple[str, ...], cells: int) -> None:
    """Refuse a film grid whose sparse solve would exceed the job limits (`limits`)."""
    key = max(keys, key=lambda k: grid.data.get(k, 0) if isinstance(grid.data.get(k, 0),
                                                                     (int, float)) else 0)
    check_job(f"a film grid of {cells:.3g} cells", cells * FILM_BYTES_PER_CELL,
              cells * FILM_SECONDS_PER_CELL, file=grid.source(key), key=grid.key_path(key),
              value=grid.data.get(key))


_ANALYSIS = (
    Field("gap_step", "length", 0.05e-6, positive=True, bounds="gap_step",
          provenance="[chosen] dh of eq. (5)"),
    Field("gap_search", "length", (1e-6, 60e-6), shape=(2,), bounds="gap",
          provenance="[chosen] where the equilibrium gap is sought"),
    Field("frequencies", "frequency", (100.0, 1000.0), shape=(None,), positive=True,
          bounds="analysis_frequency"),
    Field("tilt", "angle", 10e-6, positive=True, bounds="tilt"),
    Field("tilt_step", "angle", 1e-6, positive=True, bounds="tilt"),
)


def _rim_m(g) -> float:
    """How far the film reaches from the bearing's centre along a tilt's lever: the rim
    of a round bearing, the end of a pad's longer side."""
    if isinstance(g, RectangularPad):
        return max(g.length_x_m, g.length_y_m) / 2
    return g.outer_radius_m


def _check_tilt(an: Section, a: dict, g, gaps: tuple) -> None:
    """The tilt of the restoring-moment check lifts the rim by tilt x rim: less than the
    smallest gap the bearing is analysed at (more, the film would touch); its step is at
    most the tilt."""
    smallest = min(min(gaps), a["gap_search"][0])
    lift = a["tilt"] * _rim_m(g)
    if lift >= smallest:
        raise an.error("tilt", f"lifts the rim ({_rim_m(g) * 1e3:g} mm out) by "
                       f"{lift * 1e6:.3g} um, not less than the smallest gap analysed "
                       f"({smallest * 1e6:g} um)", an.data.get("tilt"))
    if a["tilt_step"] > a["tilt"]:
        raise an.error("tilt_step", f"larger than the tilt ({a['tilt'] * 1e6:g} urad) it "
                       f"differentiates around", an.data.get("tilt_step"))


def load_bearing(path: str | Path) -> Bearing:
    """Read and validate a bearing config; every mistake is an `InputError` naming the key."""
    path = str(path)
    root = Section(load_yaml(path), path)
    name = root.name("name", Path(path).stem)
    description = root.string("description", "")
    kind = root.string("type", choices=("circular", "annular", "rectangular"))
    gas = _gas(root.section("gas"))
    rs = root.section("restrictor")
    restrictor = Restrictor(rs.quantity("orifice_diameter", "length", positive=True, lo=_SIZE[0], hi=_SIZE[1]),
                            rs.number("discharge_coefficient", 0.8, lo=0.01, hi=1.0))
    rs.finish()
    gsec = root.section("geometry")
    grid = root.section("grid", None)
    geometry, pocket_size = _geometry(kind, gsec, grid, gas.ambient_pa)
    if restrictor.orifice_diameter_m >= pocket_size:
        raise rs.error("orifice_diameter", f"the orifice is larger than the pocket/pad it "
                       f"feeds ({pocket_size * 1e3:g} mm across)", rs.data["orifice_diameter"])

    ld = root.section("load", None)
    if ld.has("supported_mass"):
        weight = ld.quantity("supported_mass", "mass", nonnegative=True,
                             hi=BOUNDS["mass"][1]) * STANDARD_GRAVITY
    else:
        weight = ld.quantity("supported_weight", "force", 0.0, nonnegative=True,
                             hi=BOUNDS["force"][1])
    preload = _preload(ld.section("preload"), gas.ambient_pa, geometry) \
        if ld.has("preload") else 0.0
    ld.finish()

    an = root.section("analysis", None)
    gaps = parse_gaps(an.raw("gaps", "[4, 6, 8, 10, 12, 15, 20] um"), "analysis.gaps",
                      file=path, key="analysis.gaps")
    a = an.fields(_ANALYSIS)
    search, freqs = a["gap_search"], a["frequencies"]
    if not 0 < search[0] < search[1]:
        raise an.error("gap_search", "expected [smallest, largest] with 0 < smallest < largest",
                       an.data.get("gap_search"))
    _check_tilt(an, a, geometry, gaps)
    an.finish()
    dynamics = _dynamics(root.section("dynamic", None))
    springs = root.number("springs", 1, lo=1, hi=10_000, integer=True)
    root.finish()
    op = Operating(supported_weight_n=weight, preload_n=preload, gaps_m=gaps,
                   gap_step_m=a["gap_step"],
                   gap_search_m=(float(search[0]), float(search[1])),
                   frequencies_hz=tuple(float(f) for f in np.atleast_1d(freqs)),
                   springs=springs, tilt_rad=float(a["tilt"]),
                   tilt_step_rad=float(a["tilt_step"]))
    return Bearing(name, geometry, gas, restrictor, op, description, dynamics)


def _dynamics(sec: Section) -> Dynamics:
    """The ``dynamic:`` section: frequencies of k(f), c(f), feed volume, pocket-gas exponent.

    ``frequencies`` is a list with a unit (``"[80, 896] Hz"``) or ``{from, to, count}``
    (log-spaced, default 1 Hz to 2 kHz, 50 lines).
    """
    raw = sec.raw("frequencies", None)
    if isinstance(raw, dict) and set(raw) != {"value", "unit"}:
        fs = sec.section("frequencies")
        _AF = BOUNDS["analysis_frequency"]
        lo = fs.quantity("from", "frequency", 1.0, positive=True, lo=_AF[0], hi=_AF[1])
        hi = fs.quantity("to", "frequency", 2000.0, positive=True, lo=_AF[0], hi=_AF[1])
        count = fs.number("count", 50, lo=1, hi=2000, integer=True)
        fs.finish()
        if hi < lo:
            raise sec.error("frequencies", "'to' is below 'from'", raw)
        freqs = tuple(float(f) for f in np.geomspace(lo, hi, count))
    elif raw is None:
        freqs = DEFAULT_DYNAMIC_FREQUENCIES_HZ
    else:
        arr = sec.quantity("frequencies", "frequency", shape=(None,), nonnegative=True,
                           hi=BOUNDS["analysis_frequency"][1])
        freqs = tuple(float(f) for f in np.atleast_1d(arr))
    feed = sec.quantity("feed_volume", "volume", 0.0, nonnegative=True,
                        **dict(zip(("lo", "hi"), BOUNDS["feed_volume"])))
    n = sec.number("pocket_polytropic_exponent", 1.0, lo=1.0, hi=2.0)
    sec.finish()
    return Dynamics(freqs, float(feed), n)


def make_solver(bearing: Bearing, file: str | None = None) -> FilmSolver:
    """Build the film solver, turning grid problems into an `InputError` on ``grid``
    (`load_bearing` has already named the geometry or grid key of every problem it can
    see; this is the net under it)."""
    try:
        return FilmSolver(bearing)
    except GridError as exc:
        raise InputError(str(exc), file=file, key="grid") from None
