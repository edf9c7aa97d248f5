"""The sliding-spring check: springs' 3x3 stiffness against closed forms and
the stage model's layouts, and the CLI's --compare-springs / --dynamic output."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from hammerlab.bearing.config import load_bearing
from hammerlab.bearing.dynamic import static_stiffness_matrix
from hammerlab.bearing.film import FilmSolver
from hammerlab.bearing.springs import (bearing_frame, compare_springs, equivalent_four_springs_m,
                                       equivalent_ring_radius_m, spring_matrix, stage_layouts)
from hammerlab.cli import cli
from hammerlab.configio import load_yaml
from hammerlab.structure.config import load_stage

EXACT = 1e-12       # closed forms reproduced to rounding
REPO = Path(__file__).resolve().parents[1]
CONFIGS = REPO / "configs" / "bearings"
HORIZONTAL = str(CONFIGS / "coarse_horizontal.yaml")


# -- closed forms ---------------------------------------------------------------------------
def test_four_springs_under_a_block():
    """k at (+-a, +-b): normal 4k, tilt about x 4 k b^2, about y 4 k a^2, no couplings."""
    k, a, b = 7.5e7, 0.12, 0.07
    K = spring_matrix([[a, b], [-a, b], [a, -b], [-a, -b]], k)
    assert np.allclose(K, np.diag([4 * k, 4 * k * b ** 2, 4 * k * a ** 2]), rtol=EXACT,
                       atol=EXACT * k)
    # one spring off the reference point: the lever arm couples force and tilt
    K1 = spring_matrix([[a, b]], k)
    assert K1[0, 1] == pytest.approx(k * b) and K1[0, 2] == pytest.approx(-k * a)
    assert K1[1, 2] == pytest.approx(-k * a * b)


@pytest.mark.parametrize("n", [3, 4, 12])
def test_ring_of_springs_and_its_equivalent_radius(n):
    """n >= 3 equal springs on a ring: tilt = K_zz R^2 / 2 about any axis, and the
    equivalent radius of that matrix is R again."""
    k, R = 1e8, 0.0985
    a = np.deg2rad(15) + 2 * np.pi * np.arange(n) / n
    K = spring_matrix(np.stack([R * np.cos(a), R * np.sin(a)], 1), k)
    assert K[1, 1] == pytest.approx(n * k * R ** 2 / 2, rel=EXACT)
    assert K[2, 2] == pytest.approx(K[1, 1], rel=EXACT)
    assert equivalent_ring_radius_m(K) == pytest.approx(R, rel=EXACT)


def test_equivalent_four_springs_reproduce_a_film_matrix():
    solver = FilmSolver(load_bearing(CONFIGS / "coarse_vertical.yaml"))
    K = static_stiffness_matrix(solver, solver.equilibrium_gap())
    ax, ay = equivalent_four_springs_m(K)
    S = spring_matrix([[ax, ay], [-ax, ay], [ax, -ay], [-ax, -ay]], K[0, 0] / 4)
    assert np.allclose(np.diag(S), np.diag(K), rtol=1e-12)
    # the pad's feeds sit at (+-25, +-15) mm: its pressure "centres" lie near them
    assert 0.5 < ax / 25e-3 < 1.5 and 0.5 < ay / 15e-3 < 1.5


def test_bearing_frames_are_right_handed():
    for n, travel, x in (((0, 0, 1), (1, 0, 0), (1, 0, 0)), ((0, 0, 1), (0, 1, 0), (0, 1, 0)),
                         ((0, 1, 0), (1, 0, 0), (1, 0, 0)), ((1, 0, 0), None, (0, 1, 0))):
        F = bearing_frame(n, travel)
        assert np.allclose(F[0], x) and np.allclose(np.cross(F[0], F[1]), n)


# -- the stage's springs --------------------------------------------------------------------
def test_stage_layouts_of_the_default_stage():
    stage = load_stage(REPO / "configs" / "stage.yaml")
    foot = stage_layouts(stage, "air_foot", 12)
    assert len(foot) == 1 and len(foot[0].names) == 12
    # the ring's radius from the 12 spring points themselves
    pts = np.array([b.at_m for b in stage.bearings if b.kind == "air_foot"])
    r = float(np.mean(np.linalg.norm(pts[:, :2] - pts[:, :2].mean(axis=0), axis=1)))
    assert foot[0].ring_radius_m == pytest.approx(r, rel=1e-9)
    assert foot[0].matrix[1, 1] == pytest.approx(12 * 100e6 * r ** 2 / 2, rel=1e-9)
    pads = stage_layouts(stage, "coarse_vertical", 1)
    assert len(pads) == 8 and all(len(p.names) == 1 for p in pads)
    # y-guide pads ride along y: their frame's x axis is the travel direction
    y_guide = [p for p in pads if p.pad == "y_guide_vertical"][0]
    assert np.allclose(y_guide.frame[0], (0, 1, 0))
    with pytest.raises(ValueError, match="no bearing"):
        stage_layouts(stage, "porous_pad", 1)
    with pytest.raises(ValueError, match="multiple"):
        stage_layouts(stage, "air_foot", 5)


def test_compare_springs_groups_pads_and_reports_errors():
    stage = load_stage(REPO / "configs" / "stage.yaml")
    b = load_bearing(CONFIGS / "coarse_vertical.yaml")
    solver = FilmSolver(b)
    h = solver.equilibrium_gap()
    K = static_stiffness_matrix(solver, h)
    chk = compare_springs(K, stage_layouts(stage, "coarse_vertical", 1), b.name, h)
    assert chk.relative_error[0] == pytest.approx(75e6 / K[0, 0] - 1, rel=1e-12)
    assert chk.relative_error[1:] == pytest.approx([-1.0, -1.0])      # one point: no tilt
    assert [g.pad for g in chk.groups] == ["x_guide_vertical", "y_guide_vertical"]
    g = chk.groups[0]
    # the 4 x-guide pads at (+-a, c +- b): group roll = 4 k b^2 about x
    pts = np.array([sp.at_m for sp in stage.bearings
                    if sp.name.startswith("x_guide_vertical")])
    b = float(np.mean(np.abs(pts[:, 1] - pts[:, 1].mean())))
    assert g.springs_tilt_n_m_per_rad[0] == pytest.approx(4 * 75e6 * b ** 2, rel=1e-9)
    assert g.film_own_tilt_n_m_per_rad == pytest.approx(4 * np.array([K[1, 1], K[2, 2]]))
    assert np.all((0 < g.missing_share) & (g.missing_share < 1))


# -- the command line -----------------------------------------------------------------------
@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """coarse_horizontal.yaml on a coarser grid (0.8 mm cells) with 8 dynamic lines."""
    data = load_yaml(HORIZONTAL)
    data["grid"] = {"cells_x": 100, "cells_y": 75}
    data["dynamic"]["frequencies"] = {"from": "1 Hz", "to": "2 kHz", "count": 8}
    path = tmp_path_factory.mktemp("cfg") / "coarse_horizontal.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


def run(*args):
    res = CliRunner().invoke(cli, ["bearing", *args], catch_exceptions=False)
    assert res.exit_code == 0, res.output
    return res.output


def test_json_rows_carry_tilt_stiffness_and_dynamic_rows(small):
    data = json.loads(run(small, "--gap", "8um,11um", "--dynamic", "--format", "json"))
    for r in data["rows"]:
        assert r["tilt_stiffness_x_n_m_per_rad"] > 0 and r["tilt_stiffness_y_n_m_per_rad"] > 0
    eq = data["equilibrium"]
    assert eq["stiffness_matrix"]["rows"] == ["force_n", "moment_x_n_m", "moment_y_n_m"]
    assert eq["tilt_stiffness_y_n_m_per_rad"] == pytest.approx(
        eq["stiffness_matrix"]["values"][2][2])
    dyn = data["dynamic_rows"]
    assert len(dyn) == 8
    assert dyn[0]["frequency_hz"] == pytest.approx(1.0)
    assert dyn[-1]["frequency_hz"] == pytest.approx(2000.0)
    for key in ("frequency_hz", "stiffness_n_per_um", "damping_n_s_per_m",
                "stiffness_per_spring_n_per_um", "squeeze_number"):
        assert key in dyn[0]
    # the dynamic table is at the equilibrium gap (two gaps were asked): k(1 Hz) = k(0)
    assert data["dynamic"]["gap_um"] == pytest.approx(eq["gap_m"] * 1e6)
    assert dyn[0]["stiffness_n_per_um"] == pytest.approx(
        data["dynamic"]["static_stiffness_n_per_um"], rel=1e-4)


def test_compare_springs_json_and_table(small):
    data = json.loads(run(small, "--gap", "11um", "--compare-springs", "--format",
                          "json"))
    chk = data["spring_check"]
    assert chk["stage_bearing"] == "coarse_horizontal" and chk["spring_count"] == 1
    terms = {t["term"]: t for t in chk["terms"]}
    assert terms["normal"]["springs"] == pytest.approx(66.0)           # stage.yaml, N/um
    assert terms["tilt x"]["springs"] == 0.0 and terms["tilt x"]["error_percent"] == -100.0
    m = chk["restoring_moments"][1]
    assert m["moment_n_m"] == pytest.approx(m["linear_moment_n_m"], rel=2e-3)
    out = run(small, "--gap", "11um", "--compare-springs", "--stage",
              str(REPO / "configs" / "stage.calibrated.yaml"))
    assert "sliding-spring check" in out and "four springs of" in out
    assert "stage.calibrated.yaml" in out


def test_csv_views_and_dynamic_plot(small, tmp_path):
    lines = run(small, "--gap", "11um", "--dynamic", "--format", "csv").splitlines()
    assert lines[0].startswith("frequency_hz,squeeze_number,stiffness_n_per_um")
    assert len(lines) == 9
    lines = run(small, "--gap", "11um", "--compare-springs", "--format",
                "csv").splitlines()
    assert lines[0] == "term,unit,film,springs,error_percent"
    lines = run(small, "--gap", "11um", "--format", "csv").splitlines()
    assert "tilt_stiffness_x_n_m_per_rad" in lines[0].split(",")
    res = CliRunner().invoke(cli, ["bearing", small, "--dynamic", "--compare-springs",
                                   "--format", "csv"])
    assert res.exit_code == 2
    run(small, "--gap", "11um", "--dynamic", "--out", str(tmp_path))
    png = tmp_path / "coarse_horizontal_dynamic.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_dynamic_config_section_is_validated(tmp_path, capsys):
    from hammerlab.cli import main
    data = load_yaml(HORIZONTAL)
    data["dynamic"] = {"frequencies": "[10, 100]", "feed_volume": "1 mm^3"}
    path = tmp_path / "b.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(SystemExit) as exc:
        main(["bearing", str(path)])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("hammerlab: error:") and "dynamic.frequencies" in err
    data["dynamic"] = {"frequencies": {"from": "10 Hz", "to": "100 Hz", "count": 3},
                       "feed_volume": "1 mm^3", "pocket_polytropic_exponent": 1.4}
    path.write_text(yaml.safe_dump(data))
    b = load_bearing(path)
    assert b.dynamics.frequencies_hz == pytest.approx((10.0, 31.6227766, 100.0))
    assert b.dynamics.feed_volume_m3 == pytest.approx(1e-9)
    assert b.dynamics.polytropic_exponent == 1.4
    data["dynamic"] = {"pocket_volume": "1 mm^3"}
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(SystemExit):
        main(["bearing", str(path)])
    assert "dynamic.pocket_volume" in capsys.readouterr().err


def test_compare_springs_without_a_stage_bearing_of_that_name(small, tmp_path, capsys):
    from hammerlab.cli import main
    data = load_yaml(small)
    data["name"] = "porous_pad"
    path = tmp_path / "porous.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(SystemExit) as exc:
        main(["bearing", str(path), "--gap", "11um", "--compare-springs"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no bearing 'porous_pad'" in err[0] and "air_foot" in err[0]
    with pytest.raises(SystemExit) as exc:
        main(["bearing", small, "--compare-springs", "--stage", str(tmp_path / "none.yaml")])
    assert exc.value.code == 2 and "file not found" in capsys.readouterr().err
