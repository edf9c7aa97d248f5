"""Film stiffness consistent with the paper's printed springs (configs/stage.dynamic.yaml).

A stage that scales a printed static spring by a film's k(f)/k(0) applies that film's own
k(f) only when the film's static stiffness is the printed one; otherwise it mixes two
bearings, and the result may exceed what any gas film can give (its trapped-gas limit).
These tests hold the shipped bearing configs and configs/stage.dynamic.yaml to that rule,
and check the design rule and the air-foot's ceiling of bench/film_consistency.py.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from hammerlab.bearing import FilmDynamics, FilmSolver, equilibrium_stiffness, load_bearing
from hammerlab.bearing.orifice import restrictor_area
from hammerlab.configio import load_tree, resolve_config
from hammerlab.structure.config import load_stage

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "bench"))
import film_consistency as fc  # noqa: E402

CONFIGS = REPO / "configs"
STAGE = CONFIGS / "stage.dynamic.yaml"
#: Bao & Mao (2016), per sliding spring: printed in N/mm, read as N/um (here N/m)
PRINTED = {"coarse_vertical": 75e6, "coarse_horizontal": 66e6, "air_foot": 100e6}
PADS = ("coarse_vertical", "coarse_horizontal")
STATIC_RTOL = 0.01          # a film "has" the printed stiffness within 1 %
BAND_HZ = np.geomspace(20.0, 1100.0, 400)   # the stage's mode band, finer than the film table


@pytest.fixture(scope="module")
def stage():
    """configs/stage.dynamic.yaml: {bearing kind: (its springs, the bearing config it is
    scaled by, or None when static)}."""
    st = load_stage(STAGE)
    raw = load_tree(STAGE, "stage")["bearings"]
    out = {}
    for kind in {s.kind for s in st.bearings}:
        springs = [s for s in st.bearings if s.kind == kind]
        dyn = raw.get(kind, {}).get("dynamic") if isinstance(raw.get(kind), dict) else None
        path = (resolve_config(dyn["solver"], "bearing", base_dir=CONFIGS)
                if isinstance(dyn, dict) and "solver" in dyn else None)
        out[kind] = (springs, path)
    return out


@pytest.fixture(scope="module")
def films():
    """{shipped bearing: (its equilibrium_stiffness dict, FilmDynamics at equilibrium)}."""
    out = {}
    for name in PRINTED:
        path = CONFIGS / "bearings" / f"{name}.yaml"
        out[name] = (equilibrium_stiffness(path), FilmDynamics(FilmSolver(load_bearing(path))))
    return out


def scaled(stage):
    return {kind: v for kind, v in stage.items() if any(s.dynamic is not None for s in v[0])}


# -- the rule ------------------------------------------------------------------------------
def test_a_scaled_spring_is_scaled_by_a_film_of_its_own_static_stiffness(stage):
    assert scaled(stage), "stage.dynamic.yaml scales no bearing"
    for kind, (springs, path) in scaled(stage).items():
        assert path is not None, f"{kind}: a dynamic curve that is not a film's"
        assert all(s.dynamic is not None for s in springs)
        k_film = equilibrium_stiffness(path)["stiffness_n_per_m"]
        for s in springs:
            assert k_film == pytest.approx(s.stiffness_n_per_m, rel=STATIC_RTOL), kind


def test_each_shipped_bearing_has_its_printed_stiffness_or_is_left_static(stage, films):
    """The coarse pads match the paper; the air-foot is the documented exception (its film
    is far below 100 N/um per restrictor) and stage.dynamic.yaml does not scale it."""
    for name, (eq, _) in films.items():
        matched = abs(eq["stiffness_n_per_m"] / PRINTED[name] - 1) < STATIC_RTOL
        if name in PADS:
            assert matched, (name, eq["stiffness_n_per_m"])
        else:
            assert not matched and name not in scaled(stage)
            assert all(s.dynamic is None for s in stage[name][0])
    for kind, (springs, _) in scaled(stage).items():
        assert [s.stiffness_n_per_m for s in springs] == pytest.approx([PRINTED[kind]] * len(springs))


def test_applied_dynamic_stiffness_stays_below_the_trapped_gas_limit(stage, films):
    for kind, (springs, path) in scaled(stage).items():
        eq, film = films[Path(path).stem]
        n = film.bearing.operating.springs
        k_inf = film.coefficients([100.0]).trapped_gas_stiffness_n_per_m / n
        for s in springs:
            applied = s.stiffness_n_per_m * s.dynamic.ratio_at(BAND_HZ)
            assert np.all(applied < k_inf), (kind, applied.max(), k_inf)
            # and anywhere a mode may land: the curve's whole table (held beyond its ends)
            assert s.stiffness_n_per_m * np.max(s.dynamic.ratio) < k_inf
        # the film's own k(f) at lines between the curve's
        own = film.coefficients([20.0, 150.0, 700.0, 1100.0]).stiffness_n_per_m / n
        assert np.all(own < k_inf) and np.all(np.diff(own) > 0)


def test_ratio_tends_to_one_at_zero_frequency(stage, films):
    for kind, (springs, path) in scaled(stage).items():
        film = films[Path(path).stem][1]
        dev = np.abs(film.coefficients([1.0, 0.1, 1e-3]).stiffness_ratio - 1.0)
        assert np.all(np.diff(dev) < 0) and dev[-1] < 1e-6, (kind, dev)
        for s in springs:
            assert s.dynamic.ratio_at(0.0) == pytest.approx(1.0, abs=1e-3)


# -- the design of the coarse pads -----------------------------------------------------------
@pytest.mark.parametrize("name", PADS)
def test_pad_runs_at_its_peak_stiffness_with_the_bore_metering(name, films):
    """The design rule: equilibrium at the gap of highest stiffness, pocket depth >= d/4."""
    eq, film = films[name]
    b, h = film.bearing, eq["gap_m"]
    solver = film.solver
    k0 = solver.stiffness_forward(h)
    for dh in (-0.3e-6, 0.3e-6):
        assert solver.stiffness_forward(h + dh) < k0
    d = b.restrictor.orifice_diameter_m
    assert restrictor_area(d, h, b.geometry.pocket_depth_m) == pytest.approx(np.pi * d ** 2 / 4)


@pytest.mark.parametrize("name", PADS)
def test_shipped_orifice_is_the_identified_one(name):
    b = load_bearing(CONFIGS / "bearings" / f"{name}.yaml")
    r = fc.identify_orifice(b, PRINTED[name])
    assert r["diameter_m"] == pytest.approx(b.restrictor.orifice_diameter_m, rel=1e-3)
    assert r["pocket_depth_m"] == pytest.approx(b.geometry.pocket_depth_m)
    assert r["load_n"] == pytest.approx(b.required_load_n, abs=1.0)


@pytest.mark.parametrize("name", PADS)
def test_printed_stiffness_is_not_a_grid_artefact(name):
    """The match holds on a grid with twice the cells each way."""
    import dataclasses
    b = load_bearing(CONFIGS / "bearings" / f"{name}.yaml")
    fine = dataclasses.replace(b, geometry=dataclasses.replace(
        b.geometry, cells_x=2 * b.geometry.cells_x, cells_y=2 * b.geometry.cells_y))
    s = FilmSolver(fine)
    assert s.stiffness_forward(s.equilibrium_gap()) == pytest.approx(PRINTED[name], rel=0.015)


# -- the air-foot ------------------------------------------------------------------------------
def test_no_air_foot_within_plausible_bounds_reaches_the_printed_stiffness():
    top = fc.air_foot_ceiling(bounds=fc.PLAUSIBLE)
    assert top["stiffness_n_per_m"] < 0.95 * PRINTED["air_foot"]
    assert top["preload_limited"]                     # the preload ceiling binds
    lo, hi = fc.PLAUSIBLE.inner_radius_m
    assert lo + 1e-3 < top["inner_radius_m"] < hi - 1e-3     # an interior optimum
    foot = load_bearing(CONFIGS / "bearings" / "air_foot.yaml")
    for dr in (-3e-3, 3e-3):
        near = fc.foot_reach(foot, top["inner_radius_m"] + dr, fc.PLAUSIBLE)
        assert near["stiffness_n_per_m"] < top["stiffness_n_per_m"]
    # more preload is what would raise it: the same land with a perfect vacuum is stiffer
    more = fc.foot_reach(foot, top["inner_radius_m"], fc.LIMITS)
    assert more["load_n"] > top["load_n"] and more["stiffness_n_per_m"] > top["stiffness_n_per_m"]
