"""`hammerlab bearing`: output formats, plots, and bad input -> one line, exit 2."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner

from hammerlab.bearing import load_bearing
from hammerlab.cli import cli, main
from hammerlab.configio import load_yaml

REPO = Path(__file__).resolve().parents[1]
CONFIGS = REPO / "configs" / "bearings"
HORIZONTAL = str(CONFIGS / "coarse_horizontal.yaml")


def run_main(capsys, *args):
    """Run the console entry point in-process; return (exit code, stdout, stderr)."""
    with pytest.raises(SystemExit) as exc:
        main(list(args))
    out = capsys.readouterr()
    return exc.value.code, out.out, out.err


def variant(tmp_path, **changes) -> str:
    """coarse_horizontal.yaml with nested changes, e.g. gas={'supply_pressure': ...}."""
    data = load_yaml(HORIZONTAL)
    for key, value in changes.items():
        if isinstance(value, dict):
            data.setdefault(key, {}).update(value)
        else:
            data[key] = value
    path = tmp_path / "bearing.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


def test_json_rows_have_the_documented_keys():
    res = CliRunner().invoke(cli, ["bearing", HORIZONTAL, "--gap", "5um,10um,15um",
                                   "--format", "json"])
    assert res.exit_code == 0, res.output
    data = json.loads(res.output)
    rows = data["rows"]
    assert [r["gap_um"] for r in rows] == pytest.approx([5, 10, 15])
    for r in rows:
        for key in ("gap_um", "load_n", "stiffness_n_per_um", "mass_flow_kg_per_s",
                    "pocket_pressure_pa"):
            assert key in r
    # the equilibrium carries what the config loads the pad with (weight + preload)
    assert data["equilibrium"]["load_n"] == pytest.approx(
        load_bearing(HORIZONTAL).required_load_n, rel=1e-6)


def test_table_and_csv():
    res = CliRunner().invoke(cli, ["bearing", HORIZONTAL, "--gap", "8um"])
    assert res.exit_code == 0, res.output
    assert "equilibrium: gap" in res.output and "squeeze number" in res.output
    assert "film acts as a spring" in res.output
    res = CliRunner().invoke(cli, ["bearing", HORIZONTAL, "--gap", "[8, 12] um",
                                   "--format", "csv"])
    lines = res.output.strip().splitlines()
    assert lines[0].startswith("gap_um,load_n,stiffness_n_per_um")
    assert len(lines) == 3


def test_out_writes_pngs(tmp_path):
    res = CliRunner().invoke(cli, ["bearing", HORIZONTAL, "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    for part in ("pressure", "load", "stiffness"):
        png = tmp_path / f"coarse_horizontal_{part}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _one_line_error(code, err, *words):
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("hammerlab: error:")
    for w in words:
        assert w in lines[0]


def test_negative_gap_through_subprocess():
    proc = subprocess.run([sys.executable, "-c", "from hammerlab.cli import main; main()",
                           "bearing", HORIZONTAL, "--gap=-8um"], capture_output=True,
                          text=True, cwd=REPO)
    _one_line_error(proc.returncode, proc.stderr, "--gap", "positive")


@pytest.mark.parametrize("gap", ["8", "5um,-2um", "8 Pa"])
def test_bad_gap_values(capsys, gap):
    code, _, err = run_main(capsys, "bearing", HORIZONTAL, f"--gap={gap}")
    _one_line_error(code, err, "--gap")


def test_negative_gap_in_config(capsys, tmp_path):
    cfg = variant(tmp_path, analysis={"gaps": "[-5, 10] um"})
    _one_line_error(*run_main(capsys, "bearing", cfg)[::2], "analysis.gaps", "positive")


def test_orifice_larger_than_pocket(capsys, tmp_path):
    cfg = variant(tmp_path, restrictor={"orifice_diameter": "5 mm"})
    _one_line_error(*run_main(capsys, "bearing", cfg)[::2], "restrictor.orifice_diameter",
                    "larger")


def test_pocket_outside_pad(capsys, tmp_path):
    data = load_yaml(HORIZONTAL)
    data["geometry"]["feeds"][0] = {"x": "-39.5 mm", "y": "0 mm"}
    path = tmp_path / "b.yaml"
    path.write_text(yaml.safe_dump(data))
    _one_line_error(*run_main(capsys, "bearing", str(path))[::2], ": geometry.feeds[0]: ",
                    "inside the")


def test_supply_below_ambient(capsys, tmp_path):
    cfg = variant(tmp_path, gas={"supply_pressure": "0.09 MPa"})
    _one_line_error(*run_main(capsys, "bearing", cfg)[::2], "gas.supply_pressure", "ambient")


def test_grid_too_coarse(capsys, tmp_path):
    cfg = variant(tmp_path, grid={"cells_x": 30, "cells_y": 20})
    _one_line_error(*run_main(capsys, "bearing", cfg)[::2], "grid", "too coarse")


def test_annular_grid_too_coarse(capsys, tmp_path):
    data = load_yaml(CONFIGS / "air_foot.yaml")
    data["grid"] = {"radial_cells": 20, "angular_cells": 20}
    path = tmp_path / "af.yaml"
    path.write_text(yaml.safe_dump(data))
    _one_line_error(*run_main(capsys, "bearing", str(path))[::2], "grid", "too coarse",
                    "chamber")


def test_value_without_unit_and_unknown_key(capsys, tmp_path):
    cfg = variant(tmp_path, gas={"supply_pressure": 600000})
    _one_line_error(*run_main(capsys, "bearing", cfg)[::2], "gas.supply_pressure", "unit")
    cfg = variant(tmp_path, geometry={"lenght_x": "80 mm"})
    _one_line_error(*run_main(capsys, "bearing", cfg)[::2], "geometry.lenght_x",
                    "unknown key")
