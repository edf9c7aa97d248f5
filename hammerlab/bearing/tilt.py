"""Tilted films: the steady Reynolds solution for a gap that varies linearly over the land.

The parallel solver (`film.FilmSolver`) moves the whole land by dh, as eq. (5) of Bao &
Mao (2016) does. A slider that also rotates about the two in-plane axes through a
reference point (x0, y0) of the bearing's plane has the gap

    h(x, y) = h0 + theta_x (y - y0) - theta_y (x - x0),                         (T1)

(right-handed rotations about the x and y axes of the bearing's plane, the gap measured
along its normal from the stator). The steady compressible Reynolds equation
div(h^3 grad(p^2)) = 0 stays linear in P = p^2 for a given gap field, but the gap no
longer factors out: every face of the finite-volume network gets its own coefficient
h_f^3 (L / D), h_f the gap at the face centre (exact for the linear field (T1)), and the
film is factorised once per pose. Every orifice sees the gap at its feed (the curtain
area of an inherently compensated feed changes with it); each pocket has its own flow
balance. The air-foot is solved on the whole ring (12 chambers), since a tilt breaks the
sector symmetry.

The film's generalised force on the slider, about the reference point, is

    F   =  integral (p - pa) dA                        (N, along the normal)
    M_x =  integral (y - y0) (p - pa) dA               (N m)
    M_y = -integral (x - x0) (p - pa) dA               (N m)

so that F dh + M_x dtheta_x + M_y dtheta_y is the work of the film on a virtual motion.
The stiffness matrix is K = -d(F, M_x, M_y) / d(h, theta_x, theta_y); its diagonal holds
the normal stiffness of eq. (5) (N/m) and the tilt stiffnesses (N m/rad), the off-diagonal
terms the couplings (force from tilt in N/rad, moment from gap change in N m/m).

References: W. A. Gross, *Gas Film Lubrication*, Wiley 1962 (isothermal compressible
Reynolds equation); Bao & Mao 2016, eqs. (3)-(5). All values SI.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..arrays import readonly
from .film import Bearing
from .geometry import build_network, known_group_pressures
from .orifice import orifice_mass_flow, restrictor_area
from .reynolds import FilmNetwork, film_coefficient, solve_pockets, unit_solution


@dataclass(frozen=True)
class FilmPose:
    """Where the slider's land is: gap at the reference point and tilts about it.

    Attributes
    ----------
    gap_m:
        Film gap at the reference point (m).
    tilt_x_rad, tilt_y_rad:
        Rotations of the slider about the bearing's in-plane x and y axes through the
        reference point (rad), eq. (T1) of the module docstring.
    reference_xy_m:
        The reference point (m) in the bearing's plane, from the bearing's centre (pad
        centre or ring centre): the tilt axes pass through it and the moments are taken
        about it. An offset reference is how a sliding spring's lever arm enters.
    """

    gap_m: float
    tilt_x_rad: float = 0.0
    tilt_y_rad: float = 0.0
    reference_xy_m: tuple = (0.0, 0.0)

    def gap_at(self, xy_m) -> np.ndarray:
        """Gap (m) at in-plane points ``xy_m`` (..., 2), eq. (T1)."""
        xy = np.asarray(xy_m, dtype=float)
        x0, y0 = self.reference_xy_m
        return (self.gap_m + self.tilt_x_rad * (xy[..., 1] - y0)
                - self.tilt_y_rad * (xy[..., 0] - x0))


@dataclass(frozen=True)
class TiltedFilm:
    """The steady film at one pose (whole bearing; absolute pressures)."""

    pose: FilmPose
    pressure_pa: np.ndarray           # every cell of the (full) network
    pocket_pressure_pa: np.ndarray    # one per pocket
    force_n: float                    # F, along the normal, eqs. (3)/(4)
    moment_x_n_m: float               # M_x about the reference point
    moment_y_n_m: float               # M_y about the reference point
    mass_flow_kg_per_s: float         # supply flow of all feeds
    min_gap_m: float                  # smallest gap over the land
    residual: float                   # relative flow imbalance of the pocket balance
    network: FilmNetwork

    @property
    def generalised_force(self) -> np.ndarray:
        """(F in N, M_x in N m, M_y in N m)."""
        return np.array([self.force_n, self.moment_x_n_m, self.moment_y_n_m])


def is_axisymmetric(net: FilmNetwork) -> bool:
    """True for a polar grid with one angular cell (it cannot carry a tilt)."""
    g = net.grid
    return g.get("kind") == "polar" and np.asarray(g["theta_edges_rad"]).size == 2


class TiltedFilmSolver:
    """Steady film of one bearing at any pose; one factorisation per pose.

    Parameters
    ----------
    bearing:
        The bearing (geometry, gas, restrictor).
    network:
        The finite-volume network to use; by default the bearing's whole network
        (``build_network(geometry, full=True)``). It must have multiplicity 1.
    """

    def __init__(self, bearing: Bearing, network: FilmNetwork | None = None):
        self.bearing = bearing
        self.network = build_network(bearing.geometry, full=True) if network is None \
            else network
        if self.network.multiplicity != 1:
            raise ValueError(f"a tilted film needs the whole bearing's network, got one "
                             f"with multiplicity {self.network.multiplicity}")
        known = known_group_pressures(bearing.geometry, bearing.gas.ambient_pa)
        self._pockets = np.array(self.network.pocket_groups, dtype=int)
        self._known_idx = np.array(sorted(known), dtype=int)
        self._known_p = np.array([known[k] for k in self._known_idx])

    def solve(self, pose: FilmPose) -> TiltedFilm:
        """Pocket pressures, pressure field, force and moments at ``pose``.

        Raises ``ValueError`` if the gap is not positive everywhere on the land (the
        tilted slider would touch) or if the grid is axisymmetric and the pose tilts.
        """
        b, gas, net = self.bearing, self.bearing.gas, self.network
        grid = net.grid
        if (pose.tilt_x_rad or pose.tilt_y_rad) and is_axisymmetric(net):
            raise ValueError("an axisymmetric grid (one angular cell) cannot tilt; give the "
                             "circular pad angular_cells")
        h_cell = pose.gap_at(grid["cell_xy_m"])
        h_face = pose.gap_at(grid["face_xy_m"])
        h_bnd = pose.gap_at(grid["boundary_xy_m"])
        h_min = float(min(h_cell.min(), h_face.min(), h_bnd.min()))
        if not h_min > 0:
            raise ValueError(f"the tilted film closes: smallest gap {h_min * 1e6:.3g} um at "
                             f"gap {pose.gap_m * 1e6:.3g} um, tilts ({pose.tilt_x_rad:.3g}, "
                             f"{pose.tilt_y_rad:.3g}) rad")
        weighted = replace(net, face_coef=net.face_coef * h_face ** 3,
                           boundary_coef=net.boundary_coef * h_bnd ** 3)
        unit = unit_solution(weighted)
        F = unit.F
        coef = film_coefficient(1.0, gas.viscosity_pa_s, gas.gas_constant_j_per_kg_k,
                                gas.temperature_k)
        pk, ki = self._pockets, self._known_idx
        h_feed = pose.gap_at(grid["pocket_xy_m"][pk])
        area = restrictor_area(b.restrictor.orifice_diameter_m, h_feed,
                               b.geometry.pocket_depth_m)

        def inflow(p):
            return orifice_mass_flow(gas.supply_pa, p, area, b.restrictor.discharge_coefficient,
                                     gas.temperature_k, gas.gas_constant_j_per_kg_k, gas.gamma)

        fixed = F[np.ix_(pk, ki)] @ self._known_p ** 2
        p_pockets, res = solve_pockets(F[np.ix_(pk, pk)], fixed, coef, inflow,
                                       float(np.min(self._known_p)), gas.supply_pa)
        g_p = np.zeros(net.n_groups)
        g_p[ki] = self._known_p
        g_p[pk] = p_pockets
        p_cells = np.sqrt(np.maximum(unit.cell_p2(g_p ** 2), 0.0))
        x0, y0 = pose.reference_xy_m
        gauge_a = net.cell_area_m2 * (p_cells - gas.ambient_pa)
        extra_a = net.group_extra_area_m2 * (g_p - gas.ambient_pa)
        cxy, exy = grid["cell_xy_m"], grid["extra_xy_m"]
        force = float(gauge_a.sum() + extra_a.sum())
        mx = float(gauge_a @ (cxy[:, 1] - y0) + extra_a @ (exy[:, 1] - y0))
        my = -float(gauge_a @ (cxy[:, 0] - x0) + extra_a @ (exy[:, 0] - x0))
        flow = float(np.sum(inflow(p_pockets)))
        return TiltedFilm(pose, readonly(p_cells), readonly(p_pockets), force, mx, my, flow,
                          h_min, res, net)

    def stiffness_matrix(self, gap_m: float, reference_xy_m=(0.0, 0.0),
                         gap_step_m: float | None = None,
                         tilt_step_rad: float | None = None) -> np.ndarray:
        """3x3 stiffness -d(F, M_x, M_y)/d(h, theta_x, theta_y) by central differences.

        About the parallel film at ``gap_m`` and the reference point; units N/m, N/rad,
        N m/m and N m/rad (rows F, M_x, M_y; columns h, theta_x, theta_y). The steps
        default to the bearing's ``analysis.gap_step`` and ``analysis.tilt_step``. Six
        solves of the whole film: the independent check of the linearised film
        (`dynamic.FilmDynamics` at zero frequency).
        """
        op = self.bearing.operating
        dh = op.gap_step_m if gap_step_m is None else gap_step_m
        dt = op.tilt_step_rad if tilt_step_rad is None else tilt_step_rad
        steps = (dh, dt, dt)
        K = np.empty((3, 3))
        for j in range(3):
            q = np.zeros(3)
            q[j] = steps[j]
            plus = self.solve(_pose(gap_m, q, reference_xy_m)).generalised_force
            minus = self.solve(_pose(gap_m, -q, reference_xy_m)).generalised_force
            K[:, j] = -(plus - minus) / (2 * steps[j])
        return K


def _pose(gap_m, q, reference_xy_m) -> FilmPose:
    return FilmPose(gap_m + q[0], q[1], q[2], tuple(float(v) for v in reference_xy_m))


__all__ = ["FilmPose", "TiltedFilm", "TiltedFilmSolver", "is_axisymmetric"]
