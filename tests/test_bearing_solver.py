"""Gas-film solver against closed forms and grid-converged benchmarks."""

from __future__ import annotations

import numpy as np
import pytest

from hammerlab.bearing import equilibrium_stiffness, orifice_mass_flow
from hammerlab.bearing.film import (Bearing, FilmSolver, Gas, Operating, Restrictor,
                                    equilibrium, film_regime)
from hammerlab.bearing.geometry import AnnularBearing, CircularPad, RectangularPad
from hammerlab.bearing.reynolds import (annulus_squeeze_damping, film_coefficient,
                                        solve_pockets, squeeze_number)
from hammerlab.bearing.config import load_bearing, make_solver
from hammerlab.errors import ConvergenceError

# physical tolerances, named once
CLOSED_FORM_RTOL = 1e-5      # closed-form formulas reproduced to their printed digits
FV_RTOL = 1e-3               # finite-volume solver against an exact film solution
GRID_RTOL = 5e-3             # the 0.5 % grid-convergence criterion

PA = 101325.0
MU = 1.81e-5
T = 293.15
R = 287.05
ORIFICE = Restrictor(orifice_diameter_m=0.15e-3, discharge_coefficient=0.8)
GAS = Gas(ambient_pa=PA, supply_pa=0.6e6, viscosity_pa_s=MU, temperature_k=T,
          gas_constant_j_per_kg_k=R)
CONFIGS = "configs/bearings"


def pad(cells: int) -> FilmSolver:
    """Circular pad R1 = 2 mm pocket, R2 = 25 mm, fed by the 0.15 mm orifice at 0.6 MPa."""
    return FilmSolver(Bearing("pad", CircularPad(25e-3, 2e-3, 0.0, cells), GAS, ORIFICE))


# -- orifice ---------------------------------------------------------------------------
def test_orifice_choked_and_unchoked():
    area = np.pi * 0.15e-3 ** 2 / 4
    choked = orifice_mass_flow(0.6e6, PA, area, 0.8, T, R)
    assert choked == pytest.approx(2.00221e-5, rel=CLOSED_FORM_RTOL)
    assert orifice_mass_flow(0.6e6, 0.3e6, area, 0.8, T, R) == choked   # below critical
    assert orifice_mass_flow(0.6e6, 0.4e6, area, 0.8, T, R) == pytest.approx(
        1.91534e-5, rel=CLOSED_FORM_RTOL)
    assert orifice_mass_flow(0.6e6, 0.6e6, area, 0.8, T, R) == 0.0


# -- circular pad with a known pocket pressure: exact solution --------------------------
def test_circular_pad_matches_log_solution():
    pr, r1, r2, h = 0.4e6, 2e-3, 25e-3, 10e-6
    exact = lambda r: np.sqrt(PA ** 2 + (pr ** 2 - PA ** 2) * np.log(r2 / r) / np.log(r2 / r1))
    assert exact(10e-3) == pytest.approx(254140.5, rel=CLOSED_FORM_RTOL)
    s = pad(400)
    g_p = np.array([PA, pr])
    p = np.sqrt(s.unit.cell_p2(g_p ** 2))
    r_e = s.network.grid["r_edges_m"]
    rc = 0.5 * (r_e[1:] + r_e[:-1])
    assert np.interp(10e-3, rc, p) == pytest.approx(254140.5, rel=FV_RTOL)
    assert np.max(np.abs(p - exact(rc)) / exact(rc)) < FV_RTOL
    load = float(s.network.cell_area_m2 @ (p - PA)) + np.pi * r1 ** 2 * (pr - PA)
    assert load == pytest.approx(171.2254, rel=FV_RTOL)
    flow = film_coefficient(h, MU, R, T) * (s.unit.F @ g_p ** 2)[1]
    assert flow == pytest.approx(1.01900e-5, rel=FV_RTOL)


# -- orifice-fed pad: grid-converged reference ----------------------------------------
@pytest.fixture(scope="module")
def pad_reference():
    """Richardson extrapolation (second order) from 800 and 1600 radial cells."""
    fine, finer = pad(800), pad(1600)
    ref = {}
    for h in (5e-6, 10e-6, 15e-6):
        a, b = fine.solve(h), finer.solve(h)
        ka, kb = fine.stiffness_central(h), finer.stiffness_central(h)
        ref[h] = tuple((4 * y - x) / 3 for x, y in (
            (a.pocket_pressure_pa[0], b.pocket_pressure_pa[0]), (a.load_n, b.load_n), (ka, kb)))
    return ref


def test_orifice_fed_pad_against_converged_solution(pad_reference):
    s = pad(200)     # the working grid
    for h, (p_ref, w_ref, k_ref) in pad_reference.items():
        sol = s.solve(h)
        assert sol.pocket_pressure_pa[0] == pytest.approx(p_ref, rel=GRID_RTOL)
        assert sol.load_n == pytest.approx(w_ref, rel=GRID_RTOL)
        assert s.stiffness_central(h) == pytest.approx(k_ref, rel=GRID_RTOL)
        assert sol.residual < 1e-9
        # pocket between ambient and supply; film outflow equals orifice inflow
        assert PA < sol.pocket_pressure_pa[0] < GAS.supply_pa


def test_orifice_fed_pad_stiffness_peaks_at_intermediate_gap():
    s = pad(200)
    gaps = np.array([2, 3, 4, 5, 6, 8, 10, 15, 20]) * 1e-6
    k = np.array([s.stiffness_central(h) for h in gaps])
    w = np.array([s.load_n(h) for h in gaps])
    assert np.all(np.diff(w) < 0)                     # load falls as the gap opens
    i = int(np.argmax(k))
    assert 0 < i < gaps.size - 1                      # interior maximum
    assert 3e-6 <= gaps[i] <= 8e-6


def test_forward_difference_of_eq5_agrees_with_central():
    s = pad(200)
    for h in (5e-6, 10e-6, 15e-6):
        assert s.stiffness_forward(h, 0.01e-6) == pytest.approx(s.stiffness_central(h),
                                                                 rel=1e-2)


# -- grid convergence ------------------------------------------------------------------
def test_circular_pad_grid_convergence():
    w = [pad(n).solve(10e-6).load_n for n in (200, 400)]
    assert abs(w[1] - w[0]) / abs(w[1]) < GRID_RTOL


@pytest.mark.parametrize("name", ["air_foot", "coarse_vertical", "coarse_horizontal"])
def test_shipped_grids_are_converged(name):
    """Shipped grid vs the grid with twice the cells each way, at 10 um."""
    b = load_bearing(f"{CONFIGS}/{name}.yaml")
    g = b.geometry
    if isinstance(g, AnnularBearing):
        fine = AnnularBearing(**{**g.__dict__, "radial_cells": 2 * g.radial_cells,
                                 "angular_cells": 2 * g.angular_cells})
    else:
        fine = RectangularPad(**{**g.__dict__, "cells_x": 2 * g.cells_x,
                                 "cells_y": 2 * g.cells_y})
    w0 = FilmSolver(b).load_n(10e-6)
    w1 = FilmSolver(Bearing(b.name, fine, b.gas, b.restrictor, b.operating)).load_n(10e-6)
    assert abs(w1 - w0) / abs(w1) < GRID_RTOL


# -- squeeze film -----------------------------------------------------------------------
def test_annulus_squeeze_film_closed_form():
    assert annulus_squeeze_damping(80e-3, 117e-3, 10e-6, MU) == pytest.approx(5.6877e5,
                                                                               rel=1e-4)


def test_numerical_squeeze_film_of_air_foot_land():
    s = make_solver(load_bearing(f"{CONFIGS}/air_foot.yaml"))
    assert s.squeeze_damping(10e-6) == pytest.approx(5.6877e5, rel=GRID_RTOL)


def test_numerical_squeeze_film_of_rectangle_series():
    """Rectangle a x b vented on all edges: c = 12 mu / h^3 * sum 64 a b / (pi^6 m^2 n^2
    (m^2/a^2 + n^2/b^2)) over odd m, n (Fourier solution of lap psi = -1)."""
    a, b, h = 100e-3, 60e-3, 10e-6
    m = np.arange(1, 400, 2)[:, None]
    n = np.arange(1, 400, 2)[None, :]
    series = np.sum(64 * a * b / (np.pi ** 6 * m ** 2 * n ** 2 * (m ** 2 / a ** 2
                                                                 + n ** 2 / b ** 2)))
    c_exact = 12 * MU / h ** 3 * series
    g = RectangularPad(a, b, ((0.0, 0.0),), 2e-3, 0.0, 200, 120)
    c = FilmSolver(Bearing("r", g, GAS, ORIFICE)).squeeze_damping(h)
    assert c == pytest.approx(c_exact, rel=GRID_RTOL)


def test_squeeze_number_and_regimes():
    sigma = squeeze_number(MU, 2 * np.pi * 900, 37e-3, PA, 10e-6)
    assert sigma == pytest.approx(12 * MU * 2 * np.pi * 900 * 37e-3 ** 2 / (PA * 1e-10))
    assert sigma > 10 and film_regime(sigma) == "spring"
    assert film_regime(0.1) == "damper" and film_regime(3.0) == "transition"


# -- equilibrium and API -----------------------------------------------------------------
@pytest.mark.parametrize("name", ["air_foot", "coarse_vertical", "coarse_horizontal"])
def test_equilibrium_stiffness_api(name):
    r = equilibrium_stiffness(f"{CONFIGS}/{name}.yaml")
    for key in ("stiffness_n_per_m", "gap_m", "load_n", "mass_flow_kg_per_s",
                "pocket_pressure_pa", "stiffness_total_n_per_m", "springs"):
        assert key in r
    assert r["load_n"] == pytest.approx(r["required_load_n"], rel=1e-6)
    assert 2e-6 < r["gap_m"] < 40e-6
    assert r["stiffness_central_n_per_m"] == pytest.approx(r["stiffness_n_per_m"], rel=2e-2)
    assert r["stiffness_total_n_per_m"] == pytest.approx(r["stiffness_n_per_m"] * r["springs"])
    # the N/mm vs N/um question: every bearing is tens of N/um, not tenths
    assert 5e6 < r["stiffness_n_per_m"] < 5e8


def test_equilibrium_out_of_range_is_reported():
    b = Bearing("heavy", CircularPad(25e-3, 2e-3, 0.0, 100), GAS, ORIFICE,
                Operating(supported_weight_n=1e4))
    with pytest.raises(ConvergenceError, match="cannot carry"):
        equilibrium(FilmSolver(b))


# -- non-convergence is reported with the residual ---------------------------------------
def test_pocket_balance_reports_residual():
    s = pad(50)
    F = s.unit.F
    coef = film_coefficient(10e-6, MU, R, T)
    area = np.pi * 0.15e-3 ** 2 / 4

    def inflow(p):
        return orifice_mass_flow(0.6e6, p, area, 0.8, T, R)

    with pytest.raises(ConvergenceError, match="residual"):
        solve_pockets(F[1:, 1:], F[1:, :1] @ np.array([PA ** 2]), coef, inflow, PA, 0.6e6,
                      tol=0.0)
    # two pockets (Newton path) with no iterations allowed
    F2 = np.diag([F[1, 1], F[1, 1]])
    with pytest.raises(ConvergenceError, match="residual"):
        solve_pockets(F2, np.full(2, F[1, 0] * PA ** 2), coef, inflow, PA, 0.6e6, max_iter=0)
    p, res = solve_pockets(F2, np.full(2, F[1, 0] * PA ** 2), coef, inflow, PA, 0.6e6)
    p1, _ = solve_pockets(F[1:, 1:], F[1:, :1] @ np.array([PA ** 2]), coef, inflow, PA, 0.6e6)
    assert res < 1e-10 and p == pytest.approx(np.full(2, p1[0]), rel=1e-8)
