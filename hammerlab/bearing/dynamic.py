"""Dynamic film coefficients: the linearised unsteady Reynolds equation.

The isothermal compressible Reynolds equation without sliding, in mass-flow form,

    div( h^3 grad(p^2) / (24 mu R T) ) = d(p h / (R T)) / dt,                    (D1)

is perturbed about the steady film (p0, h0) by a small harmonic motion of the slider,
h = h0 + h1(x, y) e^{i w t}, p = p0 + p1 e^{i w t} (Chen, Zhu & Chen 2013; Al-Bender
2009; Plessers & Snoeys 1988). With P = p^2 (P1 = 2 p0 p1) the first-order finite-volume
balance of every free cell i is

    sum_f g_f [ h0^3 (P1_i - P1_j) + 3 h0^2 h1_f (P0_i - P0_j) ]
        + 24 mu i w A_i (h0 P1_i / (2 p0_i) + p0_i h1_i) = 0,                   (D2)

(g_f = face length / centre distance). Each pocket k (isobaric, volume V_k = its area
times (depth + h0) plus the feed volume) balances the film outflow, the compression of
its gas (polytropic exponent n) and the linearised orifice inflow:

    film outflow + 24 mu i w ( V_k p1_k / n + p0_k dV_k )
        - 24 mu R T ( dm/dp p1_k + dm/dh h1_feed ) = 0,                          (D3)

where dV_k = the pocket's area times h1 and dm/dp, dm/dh are the slopes of the isentropic
orifice (`orifice.orifice_mass_flow_slope`, and the curtain area's dependence on the gap).
Vents and pad edges hold p1 = 0. One complex sparse factorisation per frequency, about
the one steady solution.

The slider motion q = (h1 at the reference point, theta_x, theta_y) gives
h1 = q0 + theta_x (y - y0) - theta_y (x - x0) (see `tilt`). The film's generalised force
Q = (F, M_x, M_y) responds as Q1 = -Z(w) q; the impedance Z(w) = K(w) + i w C(w) gives the
dynamic stiffness K = Re Z and damping C = Im Z / w of the normal motion (N/m, N s/m),
the tilts (N m/rad, N m s/rad) and their couplings.

Sector networks (the air-foot's 30 degree sector, multiplicity N) are periodic only for the
normal motion (angular harmonic m = 0). A tilt is the harmonics m = +-1 of the ring,
x + i y = r e^{i phi}; each is solved on the same sector with Bloch-periodic sides, the
unknowns of the next sector being those of this one times e^{i m 2 pi / N} (Floquet);
the ring's integrals then sum the sector's with these phases. Exact for any N, and the
same cells as the parallel film.

Limits of the theory, checked by the tests:

- w -> 0: Z -> the static stiffness of eq. (5) (Bao & Mao 2016), the derivative of the
  steady solution (`film.FilmSolver.stiffness_central`);
- w -> infinity (squeeze number sigma = 12 mu w L^2 / (pa h^2) >> 1): the gas is trapped,
  p1 = -p0 h1 / h0 in the film and -n p0 dV / V in the pockets; Z -> the trapped-gas
  stiffness integral(p0 / h0 dA) + sum n p0 A_pocket^2 / V (Langlois 1962; Blech 1983;
  Gross 1962), with no damping;
- a vented land with p0 = pa (a plain squeeze film) has Blech's closed form
  Z = (pa A / h0) sum_{m,n odd} 64 / (pi^4 m^2 n^2) i w / (i w + D lambda_mn) for a
  rectangle, D = pa h0^2 / (12 mu), lambda_mn = pi^2 (m^2 / a^2 + n^2 / b^2); at low
  sigma its damping is eq. (6), the incompressible squeeze film
  (`reynolds.squeeze_damping`).

References
----------
X.-D. Chen, J.-C. Zhu, H. Chen, "Dynamic characteristics of ultra-precision aerostatic
bearings", Advances in Manufacturing 1(1) (2013) 82-86, doi:10.1007/s40436-013-0013-6.
F. Al-Bender, "On the modelling of the dynamic characteristics of aerostatic bearing
films: from stability analysis to active compensation", Precision Engineering 33 (2009)
117-126. P. Plessers, R. Snoeys, "Dynamic identification of convergent externally
pressurized gas bearings", J. Tribology 110 (1988) 263-270. J. J. Blech, "On isothermal
squeeze films", J. Lubrication Technology 105 (1983) 615-620. W. E. Langlois, "Isothermal
squeeze films", Quarterly of Applied Mathematics 20 (1962) 131-150. W. A. Gross, *Gas Film
Lubrication*, Wiley 1962. All values SI.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..arrays import readonly
from .film import Bearing, FilmSolver
from .orifice import (orifice_mass_flow, orifice_mass_flow_slope, restrictor_area,
                      restrictor_area_slope)
from .reynolds import FilmNetwork, squeeze_number, vented_land
from .tilt import is_axisymmetric


# -- the linearised film --------------------------------------------------------------------
@dataclass(frozen=True)
class SteadyFilm:
    """The steady parallel film a perturbation is taken about (SI, absolute pressures).

    ``orifice_slope_kg_per_s_pa`` is dm/dp of each pocket's orifice (<= 0) and
    ``orifice_gap_slope_kg_per_s_m`` its dm/dh through the curtain area, one per pocket.

    Build with `steady_film`; or directly, e.g. a vented land at ambient pressure for the
    squeeze-film checks (no pockets, ``cell_pressure_pa`` = pa everywhere).
    """

    network: FilmNetwork
    gap_m: float
    cell_pressure_pa: np.ndarray        # every cell (fixed cells at their group's pressure)
    group_pressure_pa: np.ndarray       # every group
    viscosity_pa_s: float
    gas_constant_j_per_kg_k: float
    temperature_k: float
    pocket_depth_m: float = 0.0
    orifice_slope_kg_per_s_pa: np.ndarray = field(default_factory=lambda: np.zeros(0))
    orifice_gap_slope_kg_per_s_m: np.ndarray = field(default_factory=lambda: np.zeros(0))
    feed_volume_m3: float = 0.0
    polytropic_exponent: float = 1.0

    @property
    def pocket_volume_m3(self) -> np.ndarray:
        """Gas volume of each pocket: area x (depth + gap), plus the feed volume."""
        net = self.network
        out = np.empty(len(net.pocket_groups))
        for k, g in enumerate(net.pocket_groups):
            area = net.cell_area_m2[net.cell_group == g].sum() + net.group_extra_area_m2[g]
            out[k] = area * (self.pocket_depth_m + self.gap_m) + self.feed_volume_m3
        return out

    @property
    def pocket_area_m2(self) -> np.ndarray:
        net = self.network
        return np.array([net.cell_area_m2[net.cell_group == g].sum()
                         + net.group_extra_area_m2[g] for g in net.pocket_groups])


def steady_film(solver: FilmSolver, gap_m: float) -> SteadyFilm:
    """The steady film of ``solver`` at a uniform ``gap_m`` with its orifice slopes.

    Pocket volume and pocket-gas exponent come from the bearing's ``dynamics`` settings.
    """
    b, gas = solver.bearing, solver.bearing.gas
    sol = solver.solve(gap_m)
    net = solver.network
    g_p = np.zeros(net.n_groups)
    for k, p in solver.known_pressures_pa.items():
        g_p[k] = p
    pk = np.array(net.pocket_groups, dtype=int)
    g_p[pk] = sol.pocket_pressure_pa
    d, depth = b.restrictor.orifice_diameter_m, b.geometry.pocket_depth_m
    area = restrictor_area(d, gap_m, depth)
    args = (b.restrictor.discharge_coefficient, gas.temperature_k,
            gas.gas_constant_j_per_kg_k, gas.gamma)
    dm_dp = orifice_mass_flow_slope(gas.supply_pa, sol.pocket_pressure_pa, area, *args)
    m = orifice_mass_flow(gas.supply_pa, sol.pocket_pressure_pa, area, *args)
    dm_dh = m / area * restrictor_area_slope(d, gap_m, depth)
    return SteadyFilm(net, gap_m, readonly(sol.pressure_pa), readonly(g_p),
                      gas.viscosity_pa_s, gas.gas_constant_j_per_kg_k, gas.temperature_k,
                      depth, readonly(np.atleast_1d(dm_dp)), readonly(np.atleast_1d(dm_dh)),
                      b.dynamics.feed_volume_m3, b.dynamics.polytropic_exponent)


class _LinearFilm:
    """Sparse pieces of (D2)/(D3) for one steady film, assembled once."""

    def __init__(self, st: SteadyFilm):
        net, grid = st.network, st.network.grid
        self.st = st
        n = net.cell_area_m2.size
        free = np.flatnonzero(net.cell_group < 0)
        pockets = list(net.pocket_groups)
        nf, npk = free.size, len(pockets)
        self.nf, self.npk = nf, npk
        node = -np.ones(n, int)
        node[free] = np.arange(nf)
        gnode = -np.ones(net.n_groups, int)
        gnode[pockets] = nf + np.arange(npk)
        fixed = net.cell_group >= 0
        node[fixed] = gnode[net.cell_group[fixed]]
        self.node, self.gnode, self.free = node, gnode, free
        self.sector_rad = float(grid.get("sector_rad", 2 * np.pi))
        self.n_sectors = int(net.multiplicity)
        h0, mu = st.gap_m, st.viscosity_pa_s
        P0 = st.cell_pressure_pa ** 2
        P0g = st.group_pressure_pa ** 2
        # faces between different unknowns (or an unknown and a known group)
        a, b = net.faces[:, 0], net.faces[:, 1]
        keep = node[a] != node[b]
        self.fa, self.fb = a[keep], b[keep]
        self.fna, self.fnb = node[self.fa], node[self.fb]
        self.fg = net.face_coef[keep]
        self.fwrap = np.asarray(grid.get("wrap_faces", np.zeros(a.size, bool)))[keep]
        self.fxy = np.asarray(grid["face_xy_m"])[keep] if "face_xy_m" in grid else None
        self.fdP0 = P0[self.fa] - P0[self.fb]
        # boundary faces to groups held at the domain edge (vents, a central pocket)
        bc, bg = net.boundary_cells, net.boundary_group
        keep = node[bc] != gnode[bg]
        self.bc, self.bgrp = bc[keep], bg[keep]
        self.bnc, self.bng = node[self.bc], gnode[self.bgrp]
        self.bgcoef = net.boundary_coef[keep]
        self.bxy = np.asarray(grid["boundary_xy_m"])[keep] if "boundary_xy_m" in grid else None
        self.bdP0 = P0[self.bc] - P0g[self.bgrp]
        # storage (D2)/(D3) and orifice (D3) on the diagonal
        p0 = st.cell_pressure_pa
        self.store = np.empty(nf + npk)
        self.store[:nf] = 12.0 * mu * net.cell_area_m2[free] * h0 / p0[free]
        p0k = st.group_pressure_pa[pockets]
        n_poly = st.polytropic_exponent
        self.store[nf:] = 12.0 * mu * st.pocket_volume_m3 / (n_poly * p0k)
        self.orifice = np.zeros(nf + npk)
        rt = st.gas_constant_j_per_kg_k * st.temperature_k
        if npk:
            self.orifice[nf:] = -12.0 * mu * rt * st.orifice_slope_kg_per_s_pa / p0k
        self.h0, self.mu, self.rt = h0, mu, rt
        self.pockets = np.array(pockets, int)
        self.p0k = p0k

    def matrix(self, m: int, omega: float) -> sp.csc_matrix:
        """The system matrix of harmonic m at angular frequency omega (rad/s)."""
        N = self.nf + self.npk
        phase = np.where(self.fwrap, self.phase(m), 1.0)
        w = self.fg * self.h0 ** 3
        rows, cols, vals = [], [], []
        diag = self.orifice + 1j * omega * self.store
        diag = diag.astype(complex)
        ia, ib = self.fna >= 0, self.fnb >= 0
        np.add.at(diag, self.fna[ia], w[ia])
        np.add.at(diag, self.fnb[ib], w[ib])
        both = ia & ib
        rows += [self.fna[both], self.fnb[both]]
        cols += [self.fnb[both], self.fna[both]]
        vals += [-w[both] * phase[both], -w[both] * np.conj(phase[both])]
        wb = self.bgcoef * self.h0 ** 3
        ic, ig = self.bnc >= 0, self.bng >= 0
        np.add.at(diag, self.bnc[ic], wb[ic])
        np.add.at(diag, self.bng[ig], wb[ig])
        both = ic & ig
        rows += [self.bnc[both], self.bng[both]]
        cols += [self.bng[both], self.bnc[both]]
        vals += [-wb[both], -wb[both]]
        rows.append(np.arange(N))
        cols.append(np.arange(N))
        vals.append(diag)
        vals = np.concatenate(vals)
        if omega == 0 and self.phase(m) == 1.0:
            vals = np.ascontiguousarray(vals.real)
        return sp.csc_matrix((vals, (np.concatenate(rows), np.concatenate(cols))),
                             shape=(N, N))

    def phase(self, m: int) -> complex:
        """Bloch phase e^{i m Delta} of harmonic m across a sector (exactly 1 if periodic)."""
        ph = np.exp(1j * m * self.sector_rad)
        return 1.0 if abs(ph - 1.0) < 1e-12 else complex(ph)

    def rhs(self, field, omega: float, m: int) -> np.ndarray:
        """Right-hand side of (D2)/(D3) for a gap perturbation h1 = field(xy) (complex)."""
        st, net, grid = self.st, self.st.network, self.st.network.grid
        N = self.nf + self.npk
        r = np.zeros(N, complex)
        phase = np.where(self.fwrap, self.phase(m), 1.0)
        c3 = 3.0 * self.h0 ** 2
        h1f = field(self.fxy) if self.fxy is not None else np.ones(self.fa.size)
        t = c3 * self.fg * h1f * self.fdP0
        ia, ib = self.fna >= 0, self.fnb >= 0
        np.add.at(r, self.fna[ia], -t[ia])
        np.add.at(r, self.fnb[ib], (np.conj(phase) * t)[ib])
        h1b = field(self.bxy) if self.bxy is not None else np.ones(self.bc.size)
        t = c3 * self.bgcoef * h1b * self.bdP0
        ic, ig = self.bnc >= 0, self.bng >= 0
        np.add.at(r, self.bnc[ic], -t[ic])
        np.add.at(r, self.bng[ig], t[ig])
        if omega:
            cxy = grid.get("cell_xy_m")
            h1c = field(cxy) if cxy is not None else np.ones(net.cell_area_m2.size)
            p0 = st.cell_pressure_pa
            r[:self.nf] -= 1j * omega * 24.0 * self.mu * net.cell_area_m2[self.free] \
                * p0[self.free] * h1c[self.free]
            exy = grid.get("extra_xy_m", np.zeros((net.n_groups, 2)))
            h1e = field(exy)
            for k, g in enumerate(self.pockets):
                dV = net.cell_area_m2[net.cell_group == g] @ h1c[net.cell_group == g] \
                    + net.group_extra_area_m2[g] * h1e[g]
                r[self.nf + k] -= 1j * omega * 24.0 * self.mu * self.p0k[k] * dV
        if self.npk and np.any(st.orifice_gap_slope_kg_per_s_m):
            pxy = grid.get("pocket_xy_m")
            h1k = field(pxy[self.pockets]) if pxy is not None else np.ones(self.npk)
            r[self.nf:] += 24.0 * self.mu * self.rt * st.orifice_gap_slope_kg_per_s_m * h1k
        return r

    def pressure(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """p1 of every cell and every group (Pa) from the solution u of P1 = 2 p0 p1."""
        st, net = self.st, self.st.network
        P1_cell = np.zeros(net.cell_area_m2.size, complex)
        ok = self.node >= 0
        P1_cell[ok] = u[self.node[ok]]
        P1_group = np.zeros(net.n_groups, complex)
        P1_group[self.pockets] = u[self.nf:]
        return (P1_cell / (2 * st.cell_pressure_pa),
                P1_group / (2 * st.group_pressure_pa))


_HARMONIC_FIELDS = {
    0: lambda xy: np.ones(np.asarray(xy).shape[:-1]),
    1: lambda xy: np.asarray(xy)[..., 0] + 1j * np.asarray(xy)[..., 1],
    -1: lambda xy: np.asarray(xy)[..., 0] - 1j * np.asarray(xy)[..., 1],
}


def _factorise(A: sp.csc_matrix) -> tuple:
    """Sparse LU of a system of (D2)/(D3).

    The matrix has a symmetric pattern and is diagonally dominant by rows and columns
    (film conductances, storage i w D and the orifice's -dm/dp >= 0 all add to the
    diagonal), so SuperLU runs in symmetric mode with a minimum-degree ordering of A^T + A
    and no row pivoting: stable, and faster than the default ordering with partial pivoting
    (docs/bearing.md).
    """
    lu = spla.splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                   options={"SymmetricMode": True})
    return lu, np.iscomplexobj(A.data)


def _solve(factor: tuple, b: np.ndarray) -> np.ndarray:
    """Back substitution; a real factorisation solves a complex right side part by part."""
    lu, is_complex = factor
    if np.iscomplexobj(b) and not is_complex:
        return lu.solve(np.ascontiguousarray(b.real)) + 1j * lu.solve(np.ascontiguousarray(b.imag))
    return lu.solve(b)


def _ring_sum(n_sectors: int, sector_rad: float, q: int) -> complex:
    """sum_k e^{i q k Delta} over the N sectors of the ring (N if q = 0 mod N, else 0)."""
    k = np.arange(n_sectors)
    return complex(np.sum(np.exp(1j * q * k * sector_rad)))


def _impedance_at(lin: _LinearFilm, omega: float, harmonics, cache: dict) -> np.ndarray:
    """Z (3x3 complex) about the bearing's centre at omega (rad/s).

    ``harmonics`` is (0,) for the normal motion only (tilt entries NaN) or (0, 1, -1).
    """
    net, grid = lin.st.network, lin.st.network.grid
    J = {}
    sols = {}
    for m in harmonics:
        if m == -1 and omega == 0 and 1 in sols:
            sols[-1] = tuple(np.conj(x) for x in sols[1])   # real operator: conjugate field
            continue
        key = (lin.phase(m), omega)
        if key not in cache:
            if len(cache) > 2:
                cache.clear()
            cache[key] = _factorise(lin.matrix(m, omega))
        u = _solve(cache[key], lin.rhs(_HARMONIC_FIELDS[m], omega, m))
        sols[m] = lin.pressure(u)
    cxy = grid.get("cell_xy_m")
    exy = grid.get("extra_xy_m", np.zeros((net.n_groups, 2)))
    for m, (p_cell, p_group) in sols.items():
        for s in harmonics:
            if s == 0:
                fc, fe = 1.0, 1.0
            else:
                fc, fe = _HARMONIC_FIELDS[s](cxy), _HARMONIC_FIELDS[s](exy)
            integral = net.cell_area_m2 @ (fc * p_cell) + net.group_extra_area_m2 @ (fe * p_group)
            J[s, m] = _ring_sum(lin.n_sectors, lin.sector_rad, s + m) * integral
    Z = np.full((3, 3), np.nan, complex)

    def q_of(m_weights):
        """Generalised force (F, M_x, M_y) of the response sum_m c_m p^(m)."""
        F = sum(c * J[0, m] for m, c in m_weights.items())
        if len(harmonics) == 1:
            return np.array([F, np.nan, np.nan])
        jx = sum(c * (J[1, m] + J[-1, m]) / 2 for m, c in m_weights.items())
        jy = sum(c * (J[1, m] - J[-1, m]) / 2j for m, c in m_weights.items())
        return np.array([F, jy, -jx])

    Z[:, 0] = -q_of({0: 1.0})
    if len(harmonics) > 1:
        Z[:, 1] = -q_of({1: 1 / 2j, -1: -1 / 2j})      # h1 = y = (z - conj z) / 2i
        Z[:, 2] = -q_of({1: -0.5, -1: -0.5})           # h1 = -x = -(z + conj z) / 2
    if omega == 0:
        Z = Z.real.astype(complex)
    return Z


def shift_reference(Z: np.ndarray, reference_xy_m) -> np.ndarray:
    """A 3x3 (or (..., 3, 3)) film matrix about the bearing's centre -> about (x0, y0).

    Rigid-body transformation Z' = T^T Z T, T = [[1, -y0, x0], [0, 1, 0], [0, 0, 1]]:
    a motion q' about the offset point is q = T q' about the centre (eq. (T1) of `tilt`).
    """
    x0, y0 = reference_xy_m
    if np.isnan(Z).any() and (x0 or y0):
        raise ValueError("a film matrix without tilt terms (axisymmetric grid) cannot be "
                         "moved to an offset reference point")
    T = np.array([[1.0, -y0, x0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    return np.einsum("ji,...jk,kl->...il", T, Z, T)


@dataclass(frozen=True)
class FilmImpedance:
    """Z(w) = K(w) + i w C(w) of the whole film, against frequency.

    Rows (F, M_x, M_y) in N and N m, columns (h, theta_x, theta_y) in m and rad, about
    ``reference_xy_m``; ``impedance`` is (n_freq, 3, 3) complex; tilt rows and columns are
    NaN when only the normal motion was solved.
    """

    frequency_hz: np.ndarray
    gap_m: float
    reference_xy_m: tuple
    impedance: np.ndarray

    @property
    def stiffness(self) -> np.ndarray:
        """Re Z (n_freq, 3, 3): N/m, N/rad, N m/m, N m/rad."""
        return self.impedance.real

    @property
    def damping(self) -> np.ndarray:
        """Im Z / w (n_freq, 3, 3): N s/m, N s/rad, N m s/m, N m s/rad (NaN at 0 Hz)."""
        w = 2 * np.pi * self.frequency_hz
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(w[:, None, None] > 0, self.impedance.imag / w[:, None, None],
                            np.nan)


def film_impedance(st: SteadyFilm, frequency_hz, *, tilt: bool = True,
                   reference_xy_m=(0.0, 0.0)) -> FilmImpedance:
    """Linearised unsteady film (D2)/(D3): Z(w) at every frequency (Hz, >= 0).

    One sparse LU (SuperLU) per frequency and harmonic, all about the one steady film
    ``st``; ``tilt=False`` solves the normal motion only (one LU per frequency).
    Raises ``ValueError`` for a negative frequency or a tilt on an axisymmetric grid.
    """
    return _sweep(_LinearFilm(st), frequency_hz, tilt, reference_xy_m)


def _sweep(lin: _LinearFilm, frequency_hz, tilt: bool, reference_xy_m=(0.0, 0.0)
           ) -> FilmImpedance:
    """Z at every frequency of ``frequency_hz`` for an assembled linear film."""
    f = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
    if f.ndim != 1 or np.any(f < 0) or not np.all(np.isfinite(f)):
        raise ValueError(f"frequencies must be finite and >= 0 Hz, got {f!r}")
    if tilt and is_axisymmetric(lin.st.network):
        raise ValueError("an axisymmetric grid (one angular cell) cannot tilt; give the "
                         "circular pad angular_cells")
    harmonics = (0, 1, -1) if tilt else (0,)
    cache: dict = {}
    Z = np.stack([_impedance_at(lin, 2 * np.pi * fi, harmonics, cache) for fi in f])
    if any(reference_xy_m):
        Z = shift_reference(Z, reference_xy_m)
    return FilmImpedance(readonly(f), lin.st.gap_m, tuple(float(v) for v in reference_xy_m),
                         readonly(Z))


def trapped_gas_stiffness(st: SteadyFilm) -> float:
    """High-frequency (sigma -> infinity) normal stiffness of the film (N/m, whole bearing).

    The gas cannot leave: p1 = -p0 h1 / h0 in the film (isothermal, p h = const) and
    p1 = -n p0 dV / V in each pocket, so K_inf = integral(p0 / h0 dA) over the film plus
    sum_k n p0_k A_k^2 / V_k over the pockets (Langlois 1962, Blech 1983 for pa; Gross 1962).
    """
    net = st.network
    free = net.cell_group < 0
    film = float(net.cell_area_m2[free] @ st.cell_pressure_pa[free]) / st.gap_m
    pk = list(net.pocket_groups)
    pockets = float(np.sum(st.polytropic_exponent * st.group_pressure_pa[pk]
                           * st.pocket_area_m2 ** 2 / st.pocket_volume_m3)) if pk else 0.0
    return net.multiplicity * (film + pockets)


def ambient_squeeze_film(net: FilmNetwork, gap_m: float, ambient_pa: float,
                         viscosity_pa_s: float, gas_constant_j_per_kg_k: float = 287.05,
                         temperature_k: float = 293.15) -> SteadyFilm:
    """A plain squeeze film: the vented land of ``net`` at ambient pressure everywhere."""
    land = vented_land(net)
    return SteadyFilm(land, gap_m, readonly(np.full(land.cell_area_m2.size, ambient_pa)),
                      readonly(np.full(land.n_groups, ambient_pa)), viscosity_pa_s,
                      gas_constant_j_per_kg_k, temperature_k)


# -- the bearing-level API ----------------------------------------------------------------
@dataclass(frozen=True)
class DynamicCoefficients:
    """Dynamic stiffness and damping of one bearing against frequency.

    Whole-bearing values, normal motion: ``stiffness_n_per_m`` = Re Z(w),
    ``damping_n_s_per_m`` = Im Z(w) / w; per sliding spring of the stage model
    (``springs``, 12 for the air-foot): ``spring_stiffness_n_per_m``,
    ``spring_damping_n_s_per_m``. ``static_stiffness_n_per_m`` is Z(0) (eq. (5)),
    ``trapped_gas_stiffness_n_per_m`` the high-frequency limit. With tilt:
    ``tilt_stiffness_n_m_per_rad`` and ``tilt_damping_n_m_s_per_rad`` (n_freq, 2) about
    x and y through the bearing's centre; ``impedance`` holds the whole 3x3 matrix.
    """

    bearing: str
    gap_m: float
    springs: int
    frequency_hz: np.ndarray
    squeeze_number: np.ndarray
    stiffness_n_per_m: np.ndarray
    damping_n_s_per_m: np.ndarray
    static_stiffness_n_per_m: float
    trapped_gas_stiffness_n_per_m: float
    impedance: FilmImpedance
    static_impedance: np.ndarray        # Z(0), 3x3 real, about the centre

    @property
    def spring_stiffness_n_per_m(self) -> np.ndarray:
        return self.stiffness_n_per_m / self.springs

    @property
    def spring_damping_n_s_per_m(self) -> np.ndarray:
        return self.damping_n_s_per_m / self.springs

    @property
    def stiffness_ratio(self) -> np.ndarray:
        """k(f) / k(0): how far the dynamic stiffness is from the static one."""
        return self.stiffness_n_per_m / self.static_stiffness_n_per_m

    @property
    def tilt_stiffness_n_m_per_rad(self) -> np.ndarray:
        k = self.impedance.stiffness
        return np.stack([k[:, 1, 1], k[:, 2, 2]], axis=1)

    @property
    def equivalent_ring_radius_m(self) -> np.ndarray:
        """sqrt(2 K_tt(f) / K_zz(f)) (m): the radius at which a ring of equal springs has the
        film's tilt/normal ratio at each frequency (mean of the two tilts; NaN without tilt).
        """
        kt = self.tilt_stiffness_n_m_per_rad.mean(axis=1)
        return np.sqrt(2.0 * kt / self.stiffness_n_per_m)

    @property
    def tilt_damping_n_m_s_per_rad(self) -> np.ndarray:
        c = self.impedance.damping
        return np.stack([c[:, 1, 1], c[:, 2, 2]], axis=1)

    def rows(self) -> list[dict]:
        """One dict per frequency (the CLI's ``--dynamic`` rows), units in the keys."""
        out = []
        kt, ct = self.tilt_stiffness_n_m_per_rad, self.tilt_damping_n_m_s_per_rad
        for i, f in enumerate(self.frequency_hz):
            row = {"frequency_hz": float(f),
                   "squeeze_number": float(self.squeeze_number[i]),
                   "stiffness_n_per_um": float(self.stiffness_n_per_m[i]) * 1e-6,
                   "damping_n_s_per_m": float(self.damping_n_s_per_m[i]),
                   "stiffness_per_spring_n_per_um": float(self.spring_stiffness_n_per_m[i])
                   * 1e-6,
                   "damping_per_spring_n_s_per_m": float(self.spring_damping_n_s_per_m[i]),
                   "stiffness_ratio_to_static": float(self.stiffness_ratio[i])}
            if np.all(np.isfinite(kt[i])):
                row.update({"tilt_stiffness_x_n_m_per_rad": float(kt[i, 0]),
                            "tilt_stiffness_y_n_m_per_rad": float(kt[i, 1]),
                            "tilt_damping_x_n_m_s_per_rad": float(ct[i, 0]),
                            "tilt_damping_y_n_m_s_per_rad": float(ct[i, 1])})
            out.append(row)
        return out


class FilmDynamics:
    """The linearised film of one bearing about its steady state at one gap.

    Built once (one steady solution, one assembly); `coefficients` then costs one sparse
    LU per frequency (three with tilt). What a stage iterating k(f) per mode calls.

    Parameters
    ----------
    solver:
        The bearing's `FilmSolver` (its factorised parallel film is reused).
    gap_m:
        The film gap (m); default: the equilibrium gap.
    """

    def __init__(self, solver: FilmSolver, gap_m: float | None = None):
        self.solver = solver
        self.bearing = solver.bearing
        self.gap_m = solver.equilibrium_gap() if gap_m is None else float(gap_m)
        self.steady = steady_film(solver, self.gap_m)
        self._lin = _LinearFilm(self.steady)
        self._tilt_ok = not is_axisymmetric(self.steady.network)
        self._static = _impedance_at(self._lin, 0.0,
                                     (0, 1, -1) if self._tilt_ok else (0,), {}).real

    @property
    def static_impedance(self) -> np.ndarray:
        """Z(0) about the centre (3x3, N/m, N/rad, N m/m, N m/rad): the static stiffness."""
        return self._static.copy()

    def impedance(self, frequency_hz, tilt: bool = False) -> FilmImpedance:
        """Z(w) about the bearing's centre (`film_impedance`, the assembly reused)."""
        return _sweep(self._lin, frequency_hz, tilt)

    def coefficients(self, frequency_hz, tilt: bool = False) -> DynamicCoefficients:
        """k(f), c(f) of the whole bearing and per sliding spring at ``frequency_hz`` (Hz)."""
        imp = self.impedance(frequency_hz, tilt)
        b = self.bearing
        f = imp.frequency_hz
        sigma = squeeze_number(b.gas.viscosity_pa_s, 2 * np.pi * f,
                               b.geometry.characteristic_length_m, b.gas.ambient_pa, self.gap_m)
        return DynamicCoefficients(
            b.name, self.gap_m, b.operating.springs, f, readonly(sigma),
            readonly(imp.stiffness[:, 0, 0]), readonly(imp.damping[:, 0, 0]),
            float(self._static[0, 0]), trapped_gas_stiffness(self.steady), imp,
            readonly(self._static))


def dynamic_coefficients(bearing, frequency_hz=None, *, gap_m: float | None = None,
                         tilt: bool = False) -> DynamicCoefficients:
    """Dynamic stiffness k(f) and damping c(f) of a bearing (linearised unsteady film).

    Parameters
    ----------
    bearing:
        A `Bearing`, its `FilmSolver`, or the path of a bearing config.
    frequency_hz:
        Frequencies (Hz, >= 0); default the bearing's ``dynamics.frequencies``
        (50 log-spaced lines 1 Hz - 2 kHz).
    gap_m:
        Film gap (m); default the equilibrium gap (weight + preload carried).
    tilt:
        Also solve the tilt harmonics (tilt stiffness and damping against frequency).

    Returns
    -------
    DynamicCoefficients
        ``.stiffness_n_per_m``, ``.damping_n_s_per_m`` (whole bearing) and
        ``.spring_stiffness_n_per_m``, ``.spring_damping_n_s_per_m`` (per sliding spring).

    Examples
    --------
    >>> d = dynamic_coefficients("configs/bearings/air_foot.yaml", [80.0, 896.0])
    >>> d.spring_stiffness_n_per_m / d.static_stiffness_n_per_m * d.springs  # doctest: +SKIP
    """
    solver = _as_solver(bearing)
    f = solver.bearing.dynamics.frequencies_hz if frequency_hz is None else frequency_hz
    return FilmDynamics(solver, gap_m).coefficients(f, tilt)


def static_stiffness_matrix(solver: FilmSolver, gap_m: float, reference_xy_m=(0.0, 0.0)
                            ) -> np.ndarray:
    """3x3 static stiffness of the parallel film at ``gap_m`` (the linearised film at 0 Hz).

    -d(F, M_x, M_y)/d(h, theta_x, theta_y) about ``reference_xy_m`` (m, from the bearing's
    centre): N/m, N/rad, N m/m, N m/rad; the exact derivative of the discrete steady film
    (its [0, 0] is eq. (5) of Bao & Mao 2016 without the difference error; the tilt
    entries agree with `tilt.TiltedFilmSolver.stiffness_matrix`). Tilt entries are NaN on
    an axisymmetric grid.
    """
    K = FilmDynamics(solver, gap_m).static_impedance
    return shift_reference(K, reference_xy_m) if any(reference_xy_m) else K


def _as_solver(bearing) -> FilmSolver:
    if isinstance(bearing, FilmSolver):
        return bearing
    if isinstance(bearing, Bearing):
        return FilmSolver(bearing)
    if isinstance(bearing, (str, Path)):
        from .config import load_bearing, make_solver
        return make_solver(load_bearing(bearing), str(bearing))
    raise TypeError(f"expected a Bearing, a FilmSolver or a config path, got "
                    f"{type(bearing).__name__}")


__all__ = ["SteadyFilm", "steady_film", "FilmImpedance", "film_impedance", "FilmDynamics",
           "DynamicCoefficients", "dynamic_coefficients", "trapped_gas_stiffness",
           "shift_reference", "ambient_squeeze_film", "static_stiffness_matrix"]
