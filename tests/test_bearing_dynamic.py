"""Dynamic film coefficients: the linearised unsteady Reynolds equation.

Checked against the limits the theory fixes and against independent computations:

- zero frequency: the static eq. (5) stiffness, a difference of the steady solver;
- high squeeze number: the trapped-gas stiffness, no damping;
- a vented land at ambient pressure (a plain squeeze film): Blech's Fourier series for
  the rectangle at every squeeze number, in normal motion and in tilt; at low squeeze
  number its damping is eq. (6) (`reynolds.squeeze_damping`, and the annulus formula);
- a nonlinear time-domain simulation of the orifice-fed air-foot sector (small harmonic
  gap motion, stiff ODE integrator) gives the same k and c, including the sign of c;
- the Bloch-periodic sector gives the same tilt impedance as the whole ring;
- the orifice slopes are the derivatives of the orifice flow.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.integrate import solve_ivp

from hammerlab.bearing import dynamic_coefficients
from hammerlab.bearing.config import load_bearing
from hammerlab.bearing.dynamic import (FilmDynamics, ambient_squeeze_film, film_impedance,
                                       trapped_gas_stiffness)
from hammerlab.bearing.film import FilmSolver
from hammerlab.bearing.geometry import RectangularPad, build_network
from hammerlab.bearing.orifice import (orifice_mass_flow, orifice_mass_flow_slope,
                                       restrictor_area, restrictor_area_slope)
from hammerlab.bearing.reynolds import annulus_squeeze_damping, squeeze_damping

# physical tolerances, named once
FD_RTOL = 1e-4          # central difference of the steady film vs the exact derivative
SERIES_RTOL = 3e-3      # finite volumes (200 x 120) vs Blech's series, sigma <= 200
TRAPPED_RTOL = 1e-3     # k at sigma ~ 1e7 vs the trapped-gas stiffness
GRID_RTOL = 5e-3        # the 0.5 % grid criterion of docs/bearing.md
TIME_DOMAIN_K_RTOL = 1e-4   # nonlinear simulation at 0.1 % amplitude vs linearised k
TIME_DOMAIN_C_RTOL = 1e-2   # ... and c (a small quadrature part of the force)

PA, MU = 101325.0, 1.81e-5
CONFIGS = "configs/bearings"


def bearing(name, **grid):
    b = load_bearing(f"{CONFIGS}/{name}.yaml")
    return replace(b, geometry=replace(b.geometry, **grid)) if grid else b


# -- the limits ----------------------------------------------------------------------------
@pytest.mark.parametrize("name,gaps_um", [("air_foot", (10, 15)),      # curtain / bore control
                                          ("coarse_vertical", (12,)),
                                          ("coarse_horizontal", (11,))])
def test_zero_frequency_limit_is_the_static_eq5_stiffness(name, gaps_um):
    solver = FilmSolver(bearing(name))
    for h in np.array(gaps_um) * 1e-6:
        d = FilmDynamics(solver, h)
        k_eq5 = solver.stiffness_central(h, 0.01e-6)
        assert d.static_impedance[0, 0] == pytest.approx(k_eq5, rel=FD_RTOL)
        slow = d.coefficients([1e-3])          # 1 mHz: sigma ~ 1e-4
        assert slow.stiffness_n_per_m[0] == pytest.approx(k_eq5, rel=FD_RTOL)


@pytest.mark.parametrize("name", ["air_foot", "coarse_vertical"])
def test_high_frequency_limit_is_the_trapped_gas_stiffness(name):
    solver = FilmSolver(bearing(name))
    d = FilmDynamics(solver, solver.equilibrium_gap())
    k_inf = trapped_gas_stiffness(d.steady)
    f = np.array([2e3, 2e4, 2e5, 2e7])
    c = d.coefficients(f)
    gap = np.abs(k_inf - c.stiffness_n_per_m) / k_inf
    assert gap[-1] < TRAPPED_RTOL
    assert np.all(np.diff(gap) < 0)                       # k(f) closes in on k_inf
    # the damping force vanishes against the spring force: c w / k -> 0
    loss = np.abs(c.damping_n_s_per_m * 2 * np.pi * f / c.stiffness_n_per_m)
    assert loss[-1] < TRAPPED_RTOL and np.all(np.diff(loss[1:]) < 0)


def test_trapped_gas_stiffness_of_an_ambient_film_is_pa_area_over_h():
    g = RectangularPad(100e-3, 60e-3, ((0.0, 0.0),), 2e-3, 0.0, 100, 60)
    st = ambient_squeeze_film(build_network(g), 10e-6, PA, MU)
    assert trapped_gas_stiffness(st) == pytest.approx(PA * 0.1 * 0.06 / 10e-6, rel=1e-12)


# -- the plain squeeze film: closed forms -----------------------------------------------------
def blech_rectangle(a, b, h, w, tilt=False):
    """Z of a vented a x b rectangle at ambient pressure (linearised isothermal Reynolds):
    normal, sum over odd m, n of 64 / (pi^4 m^2 n^2); tilt about x (y = (-b/2, b/2)),
    odd m, even n of 64 b^2 / (pi^4 m^2 n^2) / 4; each times i w / (i w + D lambda_mn)."""
    m = np.arange(1, 600, 2)[:, None]
    n = (np.arange(2, 600, 2) if tilt else np.arange(1, 600, 2))[None, :]
    lam = np.pi ** 2 * (m ** 2 / a ** 2 + n ** 2 / b ** 2)
    D = PA * h ** 2 / (12 * MU)
    weight = 64 / (np.pi ** 4 * m ** 2 * n ** 2) * (b ** 2 / 4 if tilt else 1.0)
    return PA * a * b / h * np.sum(weight * 1j * w / (1j * w + D * lam))


@pytest.fixture(scope="module")
def vented_rectangle():
    a, b, h = 100e-3, 60e-3, 10e-6
    g = RectangularPad(a, b, ((0.0, 0.0),), 2e-3, 0.0, 200, 120)
    return a, b, h, ambient_squeeze_film(build_network(g), h, PA, MU)


def test_vented_rectangle_matches_blech_series(vented_rectangle):
    a, b, h, st = vented_rectangle
    sigma = np.array([0.5, 5.0, 50.0, 200.0])                 # 12 mu w b^2 / (pa h^2)
    f = sigma * PA * h ** 2 / (12 * MU * b ** 2) / (2 * np.pi)
    Z = film_impedance(st, f, tilt=True).impedance
    for i, fi in enumerate(f):
        w = 2 * np.pi * fi
        zn = blech_rectangle(a, b, h, w)
        zt = blech_rectangle(a, b, h, w, tilt=True)
        zt_y = blech_rectangle(b, a, h, w, tilt=True)         # about y: the a side's lever
        for got, want in ((Z[i, 0, 0], zn), (Z[i, 1, 1], zt), (Z[i, 2, 2], zt_y)):
            assert got.real == pytest.approx(want.real, rel=SERIES_RTOL)
            assert got.imag == pytest.approx(want.imag, rel=SERIES_RTOL)


def test_low_squeeze_number_damping_is_eq6(vented_rectangle):
    a, b, h, st = vented_rectangle
    f = 1e-3                                                  # sigma ~ 5e-4
    c = film_impedance(st, [f], tilt=False).damping[0, 0, 0]
    assert c == pytest.approx(squeeze_damping(st.network, h, MU), rel=1e-6)
    # the air-foot land (30 degree sector): the annulus formula
    foot = FilmSolver(bearing("air_foot"))
    st = ambient_squeeze_film(foot.network, 10e-6, PA, MU)
    c = film_impedance(st, [f], tilt=False).damping[0, 0, 0]
    assert c == pytest.approx(squeeze_damping(foot.network, 10e-6, MU), rel=1e-6)
    assert c == pytest.approx(annulus_squeeze_damping(80e-3, 117e-3, 10e-6, MU), rel=GRID_RTOL)


# -- independent computations ----------------------------------------------------------------
def nonlinear_time_domain(solver, h0, amplitude_m, frequency_hz, periods=8):
    """k and c from a time simulation of the nonlinear film (finite volumes in time).

    Mass balance of every free cell, d(A h p)/dt = sum h^3 g (P_j - P_i) / (24 mu), and of
    every pocket, d(p V)/dt = R T (orifice flow - film outflow), with h(t) = h0 + a sin wt,
    integrated by BDF from the steady film; the force over the last two periods is fitted
    by F0 - (k a sin wt + c a w cos wt). Shares only the grid with the linearised film.
    """
    b, gas, net = solver.bearing, solver.bearing.gas, solver.network
    st = solver.solve(h0)
    free = np.flatnonzero(net.cell_group < 0)
    pk = list(net.pocket_groups)
    nf, npk = free.size, len(pk)
    node = -np.ones(net.cell_area_m2.size, int)
    node[free] = np.arange(nf)
    gnode = -np.ones(net.n_groups, int)
    gnode[pk] = nf + np.arange(npk)
    fixed = net.cell_group >= 0
    node[fixed] = gnode[net.cell_group[fixed]]
    p_known = np.zeros(net.n_groups)
    for k, v in solver.known_pressures_pa.items():
        p_known[k] = v
    i, j = net.faces[:, 0], net.faces[:, 1]
    keep = node[i] != node[j]
    fa, fb, g = node[i[keep]], node[j[keep]], net.face_coef[keep]
    fa_p = p_known[np.maximum(net.cell_group[i[keep]], 0)]
    fb_p = p_known[np.maximum(net.cell_group[j[keep]], 0)]
    bkeep = node[net.boundary_cells] != gnode[net.boundary_group]
    bn = node[net.boundary_cells[bkeep]]
    bg = gnode[net.boundary_group[bkeep]]
    bcoef, b_p = net.boundary_coef[bkeep], p_known[net.boundary_group[bkeep]]
    area = net.cell_area_m2[free]
    a_pk = np.array([net.cell_area_m2[net.cell_group == q].sum() for q in pk])
    depth = b.geometry.pocket_depth_m
    mu, rt = gas.viscosity_pa_s, gas.gas_constant_j_per_kg_k * gas.temperature_k
    w = 2 * np.pi * frequency_hz

    def outflow(P, h):
        pa_ = np.where(fa >= 0, P[np.maximum(fa, 0)], fa_p ** 2)
        pb_ = np.where(fb >= 0, P[np.maximum(fb, 0)], fb_p ** 2)
        q = h ** 3 * g * (pa_ - pb_) / (24 * mu)
        out = np.zeros(nf + npk)
        np.add.at(out, fa[fa >= 0], q[fa >= 0])
        np.add.at(out, fb[fb >= 0], -q[fb >= 0])
        pc = np.where(bn >= 0, P[np.maximum(bn, 0)], 0.0)
        pg = np.where(bg >= 0, P[np.maximum(bg, 0)], b_p ** 2)
        qb = h ** 3 * bcoef * (pc - pg) / (24 * mu)
        np.add.at(out, bn[bn >= 0], qb[bn >= 0])
        np.add.at(out, bg[bg >= 0], -qb[bg >= 0])
        return out

    def rhs(t, y):
        h = h0 + amplitude_m * np.sin(w * t)
        dh = amplitude_m * w * np.cos(w * t)
        out = outflow(y ** 2, h)
        dy = np.empty_like(y)
        dy[:nf] = (-out[:nf] - area * y[:nf] * dh) / (area * h)
        m = orifice_mass_flow(gas.supply_pa, y[nf:], restrictor_area(
            b.restrictor.orifice_diameter_m, h, depth), b.restrictor.discharge_coefficient,
            gas.temperature_k, gas.gas_constant_j_per_kg_k, gas.gamma)
        dy[nf:] = (rt * m - out[nf:] - y[nf:] * a_pk * dh) / (a_pk * (depth + h))
        return dy

    rows = np.concatenate([fa, fb, bn, bg, np.arange(nf + npk)])
    cols = np.concatenate([fb, fa, bg, bn, np.arange(nf + npk)])
    ok = (rows >= 0) & (cols >= 0)
    pattern = sp.coo_matrix((np.ones(ok.sum()), (rows[ok], cols[ok])),
                            shape=(nf + npk,) * 2).tocsc()
    t_end = periods / frequency_hz
    t = np.linspace(t_end - 2 / frequency_hz, t_end, 401)
    sol = solve_ivp(rhs, (0.0, t_end), np.concatenate([st.pressure_pa[free],
                                                       st.pocket_pressure_pa]),
                    method="BDF", rtol=1e-9, atol=1e-6, jac_sparsity=pattern, t_eval=t)
    force = net.multiplicity * (area @ (sol.y[:nf] - gas.ambient_pa)
                                + a_pk @ (sol.y[nf:] - gas.ambient_pa))
    basis = np.stack([np.sin(w * sol.t), np.cos(w * sol.t), np.ones_like(sol.t)], axis=1)
    s, c, _ = np.linalg.lstsq(basis, force - st.load_n, rcond=None)[0]
    return -s / amplitude_m, -c / (amplitude_m * w)


def test_nonlinear_time_domain_confirms_stiffness_and_damping_sign():
    """The orifice-fed air-foot sector (coarse grid) at 50 Hz, where the film's damping is
    negative (pneumatic-hammer lag), and at 300 Hz, where it is positive."""
    solver = FilmSolver(bearing("air_foot", radial_cells=40, angular_cells=28))
    h0 = solver.equilibrium_gap()
    d = FilmDynamics(solver, h0)
    signs = []
    for f in (50.0, 300.0):
        k_td, c_td = nonlinear_time_domain(solver, h0, 1e-3 * h0, f)
        lin = d.coefficients([f])
        assert k_td == pytest.approx(lin.stiffness_n_per_m[0], rel=TIME_DOMAIN_K_RTOL)
        assert c_td == pytest.approx(lin.damping_n_s_per_m[0], rel=TIME_DOMAIN_C_RTOL)
        signs.append(np.sign(c_td))
    assert signs == [-1.0, 1.0]


def test_bloch_sector_equals_the_whole_ring():
    """Tilt harmonics solved on one 30 degree sector with Bloch phases vs the whole ring
    (12 chambers, plain periodic), at 0 Hz and at 300 Hz."""
    b = bearing("air_foot", radial_cells=40, angular_cells=28)
    sector = FilmSolver(b)
    ring = FilmSolver(b, network=build_network(b.geometry, full=True))
    h = sector.equilibrium_gap()
    f = [0.0, 300.0]
    z_s = FilmDynamics(sector, h).impedance(f, tilt=True).impedance
    z_r = FilmDynamics(ring, h).impedance(f, tilt=True).impedance
    scale = np.abs(z_r[:, [0, 1, 2], [0, 1, 2]])
    for i in range(2):
        s = np.sqrt(np.outer(scale[i], scale[i]))
        assert np.all(np.abs(z_s[i] - z_r[i]) <= 1e-7 * s)


def test_orifice_slopes_are_the_derivatives():
    d, cd, T, R = 0.15e-3, 0.8, 293.15, 287.05
    area = np.pi * d ** 2 / 4
    for p in (0.35e6, 0.45e6, 0.58e6):                        # unchoked: r > 0.528
        dp = 1.0
        fd = (orifice_mass_flow(0.6e6, p + dp, area, cd, T, R)
              - orifice_mass_flow(0.6e6, p - dp, area, cd, T, R)) / (2 * dp)
        assert orifice_mass_flow_slope(0.6e6, p, area, cd, T, R) == pytest.approx(fd, rel=1e-6)
        assert orifice_mass_flow_slope(0.6e6, p, area, cd, T, R) < 0
    assert orifice_mass_flow_slope(0.6e6, 0.2e6, area, cd, T, R) == 0.0   # choked
    for h in (5e-6, 30e-6):                                    # curtain / bore controlled
        fd = (restrictor_area(d, h + 1e-9, 0.0) - restrictor_area(d, h - 1e-9, 0.0)) / 2e-9
        assert restrictor_area_slope(d, h, 0.0) == pytest.approx(fd, rel=1e-6, abs=1e-12)


def test_more_pocket_volume_lowers_the_low_frequency_damping():
    """Gas stored between restrictor and film lags the film pressure: the classical
    pneumatic-hammer mechanism (Blondeel et al. 1980) makes the damping more negative."""
    b = bearing("coarse_horizontal", cells_x=100, cells_y=75)          # 0.8 mm cells
    h = FilmSolver(b).equilibrium_gap()
    c = []
    for feed in (0.0, 1e-9, 5e-9):                             # 0, 1, 5 mm^3 per feed
        bb = replace(b, dynamics=replace(b.dynamics, feed_volume_m3=feed))
        c.append(dynamic_coefficients(bb, [20.0], gap_m=h).damping_n_s_per_m[0])
    assert c[0] > c[1] > c[2]


# -- the API ----------------------------------------------------------------------------------
def test_dynamic_coefficients_api():
    d = dynamic_coefficients(f"{CONFIGS}/coarse_horizontal.yaml", [80.0, 896.0], tilt=True)
    assert d.frequency_hz.tolist() == [80.0, 896.0]
    assert d.spring_stiffness_n_per_m == pytest.approx(d.stiffness_n_per_m / d.springs)
    assert d.tilt_stiffness_n_m_per_rad.shape == (2, 2)
    assert np.all(d.tilt_stiffness_n_m_per_rad > 0)
    with pytest.raises(ValueError):
        d.stiffness_n_per_m[0] = 0.0                           # frozen, read-only
    rows = d.rows()
    for key in ("frequency_hz", "stiffness_n_per_um", "damping_n_s_per_m",
                "tilt_stiffness_x_n_m_per_rad"):
        assert key in rows[0]
    assert rows[1]["stiffness_n_per_um"] == pytest.approx(d.stiffness_n_per_m[1] * 1e-6)
    with pytest.raises(ValueError, match="frequencies"):
        dynamic_coefficients(f"{CONFIGS}/coarse_horizontal.yaml", [-1.0])
    with pytest.raises(TypeError):
        dynamic_coefficients(42, [1.0])
