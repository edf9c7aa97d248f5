"""Bearing geometries and their finite-volume grids (all lengths in m, pressures in Pa).

Three shapes:

- `CircularPad`: a disc pad with a central pocket of radius R1 (the classical
  benchmark); axisymmetric polar grid, the pocket is the grid's inner boundary.
- `AnnularBearing`: the air-foot land between the inner vent groove (R1) and the outer
  vent (R2), fed by ``n_feeds`` compound restrictors (orifice + rectangular chamber)
  equally spaced on a circle; one 360/n degree sector with periodic sides is solved.
- `RectangularPad`: a flat pad of the coarse air-bearing system, edges at ambient,
  fed through one or more orifices, each into a small square pocket.

`build_network` turns a geometry and its grid into a `FilmNetwork`. Every network's
``grid`` dict also carries the in-plane coordinates (m, from the bearing's centre) of the
cell centres, face centres and boundary-face centres and of every pocket's feed, which the
tilted and perturbed films (`tilt`, `dynamic`) need for a gap that varies over the land;
``wrap_faces`` marks the faces that cross a sector's periodic side (last angular column to
the first), where a Bloch (Floquet) phase enters for a perturbation that is not
sector-periodic. ``build_network(geometry, full=True)`` gives the whole bearing instead
of one symmetric sector (the air-foot's 12 sectors with 12 chambers), for films that are
not sector-periodic (tilted).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import GridError
from .reynolds import FilmNetwork

#: a pocket must span at least this many cells in each direction
MIN_CELLS_ACROSS_POCKET = 2


@dataclass(frozen=True)
class CircularPad:
    outer_radius_m: float
    pocket_radius_m: float
    pocket_depth_m: float = 0.0
    radial_cells: int = 200
    angular_cells: int = 1        # 1: axisymmetric (cannot tilt); more: a full polar grid

    @property
    def land_area_m2(self) -> float:
        return np.pi * self.outer_radius_m ** 2

    @property
    def characteristic_length_m(self) -> float:
        return self.outer_radius_m - self.pocket_radius_m


@dataclass(frozen=True)
class AnnularBearing:
    inner_radius_m: float
    outer_radius_m: float
    inner_pressure_pa: float
    outer_pressure_pa: float
    n_feeds: int
    feed_radius_m: float
    chamber_radial_m: float
    chamber_tangential_m: float
    chamber_depth_m: float
    radial_cells: int = 150
    angular_cells: int = 120      # per sector

    @property
    def pocket_depth_m(self) -> float:
        return self.chamber_depth_m

    @property
    def land_area_m2(self) -> float:
        return np.pi * (self.outer_radius_m ** 2 - self.inner_radius_m ** 2)

    @property
    def characteristic_length_m(self) -> float:
        return self.outer_radius_m - self.inner_radius_m


@dataclass(frozen=True)
class RectangularPad:
    length_x_m: float
    length_y_m: float
    feeds_m: tuple            # ((x, y), ...) from the pad centre
    pocket_side_m: float      # square pocket under each orifice
    pocket_depth_m: float
    cells_x: int = 160
    cells_y: int = 100

    @property
    def land_area_m2(self) -> float:
        return self.length_x_m * self.length_y_m

    @property
    def characteristic_length_m(self) -> float:
        return min(self.length_x_m, self.length_y_m)


def segmented_edges(breaks, n_cells: int, min_per_segment: int = MIN_CELLS_ACROSS_POCKET):
    """Cell edges over [breaks[0], breaks[-1]] with every break on a cell face.

    Each segment gets a share of ``n_cells`` proportional to its length (at least
    ``min_per_segment``), uniformly spaced, so pocket edges coincide with faces and a
    pocket is represented exactly at every grid size.
    """
    b = np.unique(np.asarray(breaks, dtype=float))
    lengths = np.diff(b)
    counts = np.maximum(min_per_segment, np.round(n_cells * lengths / lengths.sum())).astype(int)
    parts = [np.linspace(b[k], b[k + 1], counts[k] + 1)[:-1] for k in range(lengths.size)]
    return np.concatenate(parts + [b[-1:]])


def resolution_problem(g) -> tuple[int, str] | None:
    """(direction, why) when the grid of ``g`` puts fewer than MIN_CELLS_ACROSS_POCKET
    cells across a chamber or pocket (direction 0: radial or x, 1: angular or y), else
    None. A circular pad's pocket is the grid's inner edge: it needs no cells."""
    if isinstance(g, AnnularBearing):
        what, sizes = "chamber", (g.chamber_radial_m, g.chamber_tangential_m)
        cells = ((g.outer_radius_m - g.inner_radius_m) / g.radial_cells,
                 g.feed_radius_m * 2 * np.pi / g.n_feeds / g.angular_cells)
    elif isinstance(g, RectangularPad):
        what, sizes = "pocket", (g.pocket_side_m, g.pocket_side_m)
        cells = (g.length_x_m / g.cells_x, g.length_y_m / g.cells_y)
    else:
        return None
    for k, (size, cell) in enumerate(zip(sizes, cells)):
        if size < MIN_CELLS_ACROSS_POCKET * cell * (1 - 1e-9):
            return k, (f"grid too coarse to resolve the {what}: {size * 1e3:g} mm across but "
                       f"cells are {cell * 1e3:.3g} mm (need {MIN_CELLS_ACROSS_POCKET} cells "
                       f"across)")
    return None


def layout_problem(g) -> tuple[str, int, str] | None:
    """(part, index, why) when a part of ``g`` does not fit the bearing, else None: an
    air-foot's chambers outside its land (part ``feed_radius``) or overlapping their
    neighbours (``chamber_tangential``); a pad's pocket ``index`` (from 0) outside the pad
    or over an earlier one (``feed``)."""
    mm = 1e3
    if isinstance(g, AnnularBearing):
        rf, half_r = g.feed_radius_m, g.chamber_radial_m / 2
        if not (g.inner_radius_m < rf - half_r and rf + half_r < g.outer_radius_m):
            return "feed_radius", 0, (f"the chambers ({g.chamber_radial_m * mm:g} mm radially) "
                                      f"do not lie inside the land ({g.inner_radius_m * mm:g} "
                                      f".. {g.outer_radius_m * mm:g} mm)")
        pitch = 2 * np.pi * rf / g.n_feeds
        if g.chamber_tangential_m >= pitch:
            return "chamber_tangential", 0, (f"neighbouring chambers overlap: {g.n_feeds} "
                                             f"feeds at {rf * mm:g} mm are {pitch * mm:.3g} "
                                             f"mm apart")
    elif isinstance(g, RectangularPad):
        a, lx, ly = g.pocket_side_m / 2, g.length_x_m / 2, g.length_y_m / 2
        for k, (x0, y0) in enumerate(g.feeds_m):
            if abs(x0) + a >= lx or abs(y0) + a >= ly:
                return "feed", k, (f"the {2 * a * mm:g} mm pocket at ({x0 * mm:g}, "
                                   f"{y0 * mm:g}) mm does not lie inside the "
                                   f"{2 * lx * mm:g} x {2 * ly * mm:g} mm pad")
            for m, (x1, y1) in enumerate(g.feeds_m[:k]):
                if abs(x1 - x0) < 2 * a and abs(y1 - y0) < 2 * a:
                    return "feed", k, f"its pocket overlaps the pocket of feeds[{m}]"
    return None


def _check_layout(g) -> None:
    problem = layout_problem(g)
    if problem:
        raise GridError(problem[2])


def _check_resolution(g) -> None:
    """Fail if a pocket is smaller than MIN_CELLS_ACROSS_POCKET cells in some direction."""
    problem = resolution_problem(g)
    if problem:
        raise GridError(problem[1])


def _face_coefficients(faces, length, d_a, d_b, group):
    """Face coefficient L / D; across the edge of a fixed-pressure region only the free
    side's half distance counts (the pocket or groove is isobaric up to its edge)."""
    fa, fb = group[faces[:, 0]] >= 0, group[faces[:, 1]] >= 0
    dist = np.where(fa & ~fb, d_b, np.where(fb & ~fa, d_a, d_a + d_b))
    return length / dist


def _polar(r_edges, th_edges, sector_rad):
    """Cells, faces and boundary faces of a polar grid over one sector, periodic in theta.

    Returns (rc, dth, area, faces, inner, outer, coords): ``faces`` is (pairs, length,
    d_a, d_b); ``inner``/``outer`` are (cells, coefficient) of the boundary faces;
    ``coords`` holds the x-y centres (m) of cells, faces, inner and outer boundary faces and
    the mask of the angular faces that wrap from the last angular column to the first.
    """
    nr, nt = r_edges.size - 1, th_edges.size - 1
    rc = 0.5 * (r_edges[:-1] + r_edges[1:])
    dth = np.diff(th_edges)
    thc = 0.5 * (th_edges[:-1] + th_edges[1:])
    idx = np.arange(nr * nt).reshape(nr, nt)
    area = 0.5 * (r_edges[1:] ** 2 - r_edges[:-1] ** 2)[:, None] * dth[None, :]
    ones = np.ones(nt)
    faces = [np.stack([idx[:-1].ravel(), idx[1:].ravel()], axis=1)]
    length = [(r_edges[1:-1, None] * dth[None, :]).ravel()]
    d_a = [((r_edges[1:-1] - rc[:-1])[:, None] * ones).ravel()]
    d_b = [((rc[1:] - r_edges[1:-1])[:, None] * ones).ravel()]

    def xy(r, th):
        r, th = np.broadcast_arrays(r, th)
        return np.stack([(r * np.cos(th)).ravel(), (r * np.sin(th)).ravel()], axis=1)

    face_xy = [xy(r_edges[1:-1, None], thc[None, :])]
    wrap = [np.zeros((nr - 1) * nt, bool)]
    if nt > 1:
        right = np.roll(idx, -1, axis=1)
        half = dth / 2
        faces.append(np.stack([idx.ravel(), right.ravel()], axis=1))
        length.append(((r_edges[1:] - r_edges[:-1])[:, None] * ones).ravel())
        d_a.append((rc[:, None] * half[None, :]).ravel())
        d_b.append((rc[:, None] * np.roll(half, -1)[None, :]).ravel())
        face_xy.append(xy(rc[:, None], th_edges[None, 1:]))
        col = np.zeros((nr, nt), bool)
        col[:, -1] = True
        wrap.append(col.ravel())
    inner = (idx[0], r_edges[0] * dth / (rc[0] - r_edges[0]))
    outer = (idx[-1], r_edges[-1] * dth / (r_edges[-1] - rc[-1]))
    faces = (np.concatenate(faces), np.concatenate(length), np.concatenate(d_a),
             np.concatenate(d_b))
    coords = {"cell_xy_m": xy(rc[:, None], thc[None, :]),
              "face_xy_m": np.concatenate(face_xy),
              "inner_xy_m": xy(r_edges[0], thc), "outer_xy_m": xy(r_edges[-1], thc),
              "wrap_faces": np.concatenate(wrap)}
    return rc, dth, area.ravel(), faces, inner, outer, coords


def _polar_grid(r, th_edges, sector, coords, inner, outer, pocket_xy, extra_xy):
    """The ``grid`` dict of a polar network (see the module docstring)."""
    return {"kind": "polar", "r_edges_m": r, "theta_edges_rad": th_edges,
            "sector_rad": sector, "cell_xy_m": coords["cell_xy_m"],
            "face_xy_m": coords["face_xy_m"],
            "boundary_xy_m": np.concatenate([coords["inner_xy_m"][:inner[0].size],
                                             coords["outer_xy_m"][:outer[0].size]]),
            "wrap_faces": coords["wrap_faces"], "pocket_xy_m": pocket_xy,
            "extra_xy_m": extra_xy}


def circular_network(g: CircularPad) -> FilmNetwork:
    """Polar grid of a circular pad: pocket at r = R1 (group 1), ambient at R2 (group 0).

    ``angular_cells = 1`` is the axisymmetric grid of the parallel film; more angular
    cells give a full polar grid on which the film may tilt.
    """
    if g.radial_cells < 2:
        raise GridError(f"radial_cells={g.radial_cells} must be at least 2")
    if g.angular_cells < 1:
        raise GridError(f"angular_cells={g.angular_cells} must be at least 1")
    r = np.linspace(g.pocket_radius_m, g.outer_radius_m, g.radial_cells + 1)
    th_edges = np.linspace(0.0, 2 * np.pi, g.angular_cells + 1)
    rc, dth, area, fc, inner, outer, coords = _polar(r, th_edges, 2 * np.pi)
    group = -np.ones(area.size, int)
    faces, coef = fc[0], _face_coefficients(*fc, group)
    bcells = np.concatenate([inner[0], outer[0]])
    bgroup = np.concatenate([np.ones(inner[0].size, int), np.zeros(outer[0].size, int)])
    bcoef = np.concatenate([inner[1], outer[1]])
    pocket_xy = np.full((2, 2), np.nan)
    pocket_xy[1] = 0.0
    return FilmNetwork(area, group, faces, coef,
                       bcells, bgroup, bcoef, ("ambient", "pocket"), (1,),
                       np.array([0.0, np.pi * g.pocket_radius_m ** 2]), 1,
                       grid=_polar_grid(r, th_edges, 2 * np.pi, coords, inner, outer,
                                        pocket_xy, np.zeros((2, 2))))


def annular_network(g: AnnularBearing, full_ring: bool = False) -> FilmNetwork:
    """The air-foot land: inner vent (group 0), outer vent (1), chambers (2, 3, ...).

    By default one 360/n degree sector with periodic sides (multiplicity n, one chamber,
    group 2), which serves every sector-periodic film (parallel, normal motion). With
    ``full_ring`` the whole ring: n sectors with the same cells each, chamber k in group
    2 + k, multiplicity 1, for films that are not sector-periodic (tilted).
    """
    sector = 2 * np.pi / g.n_feeds
    rf, half_r = g.feed_radius_m, g.chamber_radial_m / 2
    half_th = g.chamber_tangential_m / (2 * rf)
    _check_layout(g)
    _check_resolution(g)
    r = segmented_edges([g.inner_radius_m, rf - half_r, rf + half_r, g.outer_radius_m],
                        g.radial_cells)
    one = segmented_edges([0.0, sector / 2 - half_th, sector / 2 + half_th, sector],
                          g.angular_cells)
    n_sectors = g.n_feeds if full_ring else 1
    th_edges = np.concatenate([one[:-1] + k * sector for k in range(n_sectors)]
                              + [[n_sectors * sector]])
    span = n_sectors * sector
    rc, dth, area, fc, inner, outer, coords = _polar(r, th_edges, span)
    th = 0.5 * (th_edges[1:] + th_edges[:-1])
    R, TH = np.meshgrid(rc, th, indexing="ij")
    which = np.floor(TH / sector).astype(int)
    local = TH - which * sector
    in_chamber = (np.abs(R - rf) < half_r) & (np.abs(local - sector / 2) < half_th)
    group = np.where(in_chamber.ravel(), 2 + which.ravel(), -1)
    faces, coef = fc[0], _face_coefficients(*fc, group)
    bcells = np.concatenate([inner[0], outer[0]])
    bgroup = np.concatenate([np.zeros(inner[0].size, int), np.ones(outer[0].size, int)])
    bcoef = np.concatenate([inner[1], outer[1]])
    names = ("inner vent", "outer vent") + (
        tuple(f"chamber {k + 1}" for k in range(n_sectors)) if full_ring else ("chamber",))
    ng = len(names)
    pocket_xy = np.full((ng, 2), np.nan)
    ang = (np.arange(n_sectors) + 0.5) * sector
    pocket_xy[2:] = rf * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    return FilmNetwork(area, group, faces, coef, bcells, bgroup, bcoef,
                       names, tuple(range(2, ng)), np.zeros(ng),
                       1 if full_ring else g.n_feeds,
                       grid=_polar_grid(r, th_edges, span, coords, inner, outer, pocket_xy,
                                        np.zeros((ng, 2))))


def rectangular_network(g: RectangularPad) -> FilmNetwork:
    """Cartesian grid of a rectangular pad: edges ambient (group 0), pocket k = group k + 1.

    The pockets are squares of side ``pocket_side_m`` centred on the feeds; the grid puts
    their edges on cell faces.
    """
    a = g.pocket_side_m / 2
    lx, ly = g.length_x_m / 2, g.length_y_m / 2
    _check_layout(g)
    _check_resolution(g)
    xs = [-lx, lx] + [x0 + s_ for x0, _ in g.feeds_m for s_ in (-a, a)]
    ys = [-ly, ly] + [y0 + s_ for _, y0 in g.feeds_m for s_ in (-a, a)]
    xe = segmented_edges(xs, g.cells_x, 1)
    ye = segmented_edges(ys, g.cells_y, 1)
    nx, ny = xe.size - 1, ye.size - 1
    dx, dy = np.diff(xe), np.diff(ye)
    xc, yc = 0.5 * (xe[1:] + xe[:-1]), 0.5 * (ye[1:] + ye[:-1])
    X, Y = np.meshgrid(xc, yc, indexing="ij")
    idx = np.arange(nx * ny).reshape(nx, ny)
    area = (dx[:, None] * dy[None, :]).ravel()
    faces = np.concatenate([np.stack([idx[:-1].ravel(), idx[1:].ravel()], 1),
                            np.stack([idx[:, :-1].ravel(), idx[:, 1:].ravel()], 1)])
    length = np.concatenate([(np.ones(nx - 1)[:, None] * dy[None, :]).ravel(),
                             (dx[:, None] * np.ones(ny - 1)[None, :]).ravel()])
    d_a = np.concatenate([(dx[:-1, None] / 2 * np.ones(ny)).ravel(),
                          (np.ones(nx)[:, None] * dy[None, :-1] / 2).ravel()])
    d_b = np.concatenate([(dx[1:, None] / 2 * np.ones(ny)).ravel(),
                          (np.ones(nx)[:, None] * dy[None, 1:] / 2).ravel()])
    edge_cells = np.concatenate([idx[0], idx[-1], idx[:, 0], idx[:, -1]])
    edge_coef = np.concatenate([dy / (dx[0] / 2), dy / (dx[-1] / 2),
                                dx / (dy[0] / 2), dx / (dy[-1] / 2)])
    group = -np.ones(nx * ny, int)
    for k, (x0, y0) in enumerate(g.feeds_m):
        inside = (np.abs(X - x0) < a) & (np.abs(Y - y0) < a)
        group[inside.ravel()] = k + 1
    coef = _face_coefficients(faces, length, d_a, d_b, group)
    n = len(g.feeds_m)

    def pts(x, y):
        x, y = np.broadcast_arrays(x, y)
        return np.stack([x.ravel(), y.ravel()], axis=1)

    face_xy = np.concatenate([pts(xe[1:-1, None], yc[None, :]), pts(xc[:, None], ye[None, 1:-1])])
    edge_xy = np.concatenate([pts(xe[0], yc), pts(xe[-1], yc), pts(xc, ye[0]), pts(xc, ye[-1])])
    pocket_xy = np.full((n + 1, 2), np.nan)
    pocket_xy[1:] = np.asarray(g.feeds_m, float).reshape(n, 2)
    return FilmNetwork(area, group, faces, coef, edge_cells, np.zeros(edge_cells.size, int),
                       edge_coef, ("ambient",) + tuple(f"pocket {k + 1}" for k in range(n)),
                       tuple(range(1, n + 1)), np.zeros(n + 1), 1,
                       grid={"kind": "cartesian", "x_edges_m": xe, "y_edges_m": ye,
                             "sector_rad": 2 * np.pi, "cell_xy_m": pts(X, Y),
                             "face_xy_m": face_xy, "boundary_xy_m": edge_xy,
                             "wrap_faces": np.zeros(faces.shape[0], bool),
                             "pocket_xy_m": pocket_xy, "extra_xy_m": np.zeros((n + 1, 2))})


def build_network(geometry, full: bool = False) -> FilmNetwork:
    """The finite-volume network of any supported geometry.

    ``full=True`` gives the whole bearing rather than one symmetric sector (only the
    air-foot is solved on a sector); a film that is not sector-periodic needs it.
    """
    if isinstance(geometry, CircularPad):
        return circular_network(geometry)
    if isinstance(geometry, AnnularBearing):
        return annular_network(geometry, full_ring=full)
    if isinstance(geometry, RectangularPad):
        return rectangular_network(geometry)
    raise TypeError(f"unknown geometry {type(geometry).__name__}")


def known_group_pressures(geometry, ambient_pa: float) -> dict:
    """{group index: absolute pressure} of the groups with a known pressure."""
    if isinstance(geometry, AnnularBearing):
        return {0: geometry.inner_pressure_pa, 1: geometry.outer_pressure_pa}
    return {0: ambient_pa}
