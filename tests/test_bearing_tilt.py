"""Tilted gas films: symmetry, grid convergence and the linearised film.

The steady Reynolds solver with a gap varying linearly over the land (`bearing.tilt`) is
checked against what must hold whatever the numbers: a symmetric pad has no first-order
force change and an antisymmetric moment, the results converge with the grid, the whole
air-foot ring reproduces the 30 degree sector at zero tilt, and the finite-difference
stiffness matrix of the nonlinear film equals the linearised film's (`bearing.dynamic`,
Bloch-periodic sector for the air-foot) and transforms as a rigid-body matrix when the
reference point moves.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from hammerlab.bearing.config import load_bearing
from hammerlab.bearing.dynamic import FilmDynamics, shift_reference, static_stiffness_matrix
from hammerlab.bearing.film import Bearing, FilmSolver, Gas, Restrictor
from hammerlab.bearing.geometry import CircularPad
from hammerlab.bearing.tilt import FilmPose, TiltedFilmSolver

# physical tolerances, named once
SYMMETRY_RTOL = 1e-9        # mirror-symmetric grid: symmetric results to rounding
SECOND_ORDER_RTOL = 0.03    # dF(2 theta) / dF(theta) = 4 for a second-order force change
FD_RTOL = 1e-4              # central differences (steps 0.01 um, 0.5 urad) vs exact derivative
TILT_GRID_RTOL = 7e-3       # shipped grid vs twice its cells: the pads' tilt is within 0.55 %
CONVERGED_RTOL = 1e-3       # changes below 0.1 % count as converged (no order to see)

CONFIGS = "configs/bearings"
TILT = 10e-6                 # rad: 0.4-1.2 um at the land's edge


def bearing(name, **grid):
    b = load_bearing(f"{CONFIGS}/{name}.yaml")
    return replace(b, geometry=replace(b.geometry, **grid)) if grid else b


@pytest.fixture(scope="module")
def horizontal():
    """The coarse horizontal pad (80 x 60 mm, feeds at x = +-20 mm): symmetric in x and y."""
    b = bearing("coarse_horizontal")
    return b, TiltedFilmSolver(b), FilmSolver(b).equilibrium_gap()


@pytest.fixture(scope="module")
def foot():
    """The air-foot on a grid half as fine as shipped (whole ring: 57 720 cells)."""
    b = bearing("air_foot", radial_cells=74, angular_cells=64)
    return b, TiltedFilmSolver(b), FilmSolver(b).equilibrium_gap()


def test_symmetric_pad_has_no_first_order_force_change(horizontal):
    b, s, h = horizontal
    f0 = s.solve(FilmPose(h)).force_n
    for axis in (0, 1):
        tilts = [(t, 0.0) if axis == 0 else (0.0, t) for t in (TILT, 2 * TILT)]
        d1, d2 = (s.solve(FilmPose(h, *tt)).force_n - f0 for tt in tilts)
        K = FilmDynamics(FilmSolver(b), h).static_impedance
        first_order = K[1 + axis, 1 + axis] * TILT / (0.5 * b.geometry.length_x_m)
        assert abs(d1) < 0.05 * first_order           # far below a lever-arm-sized change
        assert d2 / d1 == pytest.approx(4.0, rel=SECOND_ORDER_RTOL)   # quadratic in tilt


def test_moment_is_antisymmetric_in_the_tilt_sign(horizontal):
    _, s, h = horizontal
    for tx, ty in ((TILT, 0.0), (0.0, TILT), (TILT, 0.7 * TILT)):
        plus, minus = s.solve(FilmPose(h, tx, ty)), s.solve(FilmPose(h, -tx, -ty))
        for m_p, m_m in ((plus.moment_x_n_m, minus.moment_x_n_m),
                         (plus.moment_y_n_m, minus.moment_y_n_m)):
            scale = max(abs(plus.moment_x_n_m), abs(plus.moment_y_n_m))
            assert abs(m_p + m_m) < SYMMETRY_RTOL * scale
        assert plus.force_n == pytest.approx(minus.force_n, rel=SYMMETRY_RTOL)
    # a tilt about x alone makes no moment about y, and the moment restores
    s_x = s.solve(FilmPose(h, TILT, 0.0))
    assert abs(s_x.moment_y_n_m) < SYMMETRY_RTOL * abs(s_x.moment_x_n_m)
    assert s_x.moment_x_n_m < 0


def test_whole_ring_equals_the_sector_at_zero_tilt(foot):
    b, s, h = foot
    ring = s.solve(FilmPose(h))
    sector = FilmSolver(b).solve(h)
    assert ring.force_n == pytest.approx(sector.load_n, rel=1e-10)
    assert ring.mass_flow_kg_per_s == pytest.approx(sector.mass_flow_kg_per_s, rel=1e-9)
    assert np.allclose(ring.pocket_pressure_pa, sector.pocket_pressure_pa[0], rtol=1e-10)
    assert abs(ring.moment_x_n_m) < 1e-9 * ring.force_n * 0.1


def test_finite_difference_stiffness_equals_the_linearised_film(horizontal, foot):
    """Nonlinear film, central differences vs the exact derivative (Bloch sector for the
    air-foot, whole pad for the rectangle): normal, tilts and couplings."""
    for b, s, h in (horizontal, foot):
        K_fd = s.stiffness_matrix(h, gap_step_m=0.01e-6, tilt_step_rad=0.5e-6)
        K_lin = static_stiffness_matrix(FilmSolver(b), h)
        scale = np.sqrt(np.outer(np.diag(K_lin), np.diag(K_lin)))
        assert np.all(np.abs(K_fd - K_lin) <= FD_RTOL * scale)
        # eq. (5) central difference of the parallel solver is the same normal stiffness
        assert K_lin[0, 0] == pytest.approx(FilmSolver(b).stiffness_central(h, 0.01e-6),
                                            rel=FD_RTOL)


def test_ring_is_isotropic_in_tilt(foot):
    b, s, h = foot
    K = static_stiffness_matrix(FilmSolver(b), h)
    assert K[1, 1] == pytest.approx(K[2, 2], rel=SYMMETRY_RTOL)
    m_x = s.solve(FilmPose(h, TILT, 0.0)).moment_x_n_m
    m_y = s.solve(FilmPose(h, 0.0, TILT)).moment_y_n_m
    assert m_x == pytest.approx(m_y, rel=1e-6)       # 12-fold symmetric land


def test_offset_reference_point_transforms_as_a_rigid_body(horizontal):
    """Tilt about (x0, y0): the coupling terms appear exactly as T^T K T says, computed
    here from independent solves about the offset point."""
    b, s, h = horizontal
    ref = (0.013, -0.007)
    K_c = static_stiffness_matrix(FilmSolver(b), h)
    K_fd = s.stiffness_matrix(h, ref, gap_step_m=0.01e-6, tilt_step_rad=0.5e-6)
    K_t = shift_reference(K_c, ref)
    scale = np.sqrt(np.outer(np.diag(K_t), np.diag(K_t)))
    assert np.all(np.abs(K_fd - K_t) <= FD_RTOL * scale)
    # lever arms: force from tilt x is -K_zz y0, moment y from gap is -K_zz x0
    assert K_t[0, 1] == pytest.approx(-K_c[0, 0] * ref[1], rel=1e-9)
    assert K_t[2, 0] == pytest.approx(K_c[0, 0] * ref[0], rel=1e-9)


@pytest.mark.parametrize("name", ["coarse_vertical", "coarse_horizontal", "air_foot"])
def test_tilt_stiffness_converges_with_the_grid(name):
    """Half, shipped and twice the cells each way (linearised film at 0 Hz): halving the
    cells at least halves the change (the solver converges at about order 1.4 near the
    pocket corners), and the shipped grid is within 0.7 % of the doubled one."""
    b = bearing(name)
    g = b.geometry
    keys = ("radial_cells", "angular_cells") if hasattr(g, "radial_cells") else (
        "cells_x", "cells_y")
    h = FilmSolver(b).equilibrium_gap()
    K = {}
    for f in (0.5, 1.0, 2.0):
        bb = replace(b, geometry=replace(g, **{k: int(round(f * getattr(g, k))) for k in keys}))
        K[f] = static_stiffness_matrix(FilmSolver(bb), h)
    for i in (1, 2):
        fine = abs(K[2.0][i, i] - K[1.0][i, i]) / K[2.0][i, i]
        coarse = abs(K[1.0][i, i] - K[0.5][i, i]) / K[2.0][i, i]
        assert fine < TILT_GRID_RTOL
        assert fine < 0.5 * coarse or fine < CONVERGED_RTOL


def test_tilted_film_closing_and_axisymmetric_grid_are_errors(horizontal):
    _, s, h = horizontal
    with pytest.raises(ValueError, match="closes"):
        s.solve(FilmPose(h, 0.0, 2 * h / 0.08 * 1.5))
    gas = Gas(supply_pa=0.6e6)
    pad = Bearing("pad", CircularPad(25e-3, 2e-3, 0.0, 50), gas, Restrictor(0.15e-3, 0.8))
    with pytest.raises(ValueError, match="axisymmetric"):
        TiltedFilmSolver(pad).solve(FilmPose(10e-6, TILT))
    # with angular cells the circular pad tilts, isotropically
    pad = replace(pad, geometry=replace(pad.geometry, angular_cells=32))
    K = static_stiffness_matrix(FilmSolver(pad), 10e-6)
    assert K[1, 1] == pytest.approx(K[2, 2], rel=1e-6)
    assert K[1, 1] > 0
