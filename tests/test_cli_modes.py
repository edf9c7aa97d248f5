"""`hammerlab modes` through click's runner and as a real process, and its bad-input path."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from hammerlab.cli import cli
from hammerlab.structure.config import DEFAULT_STAGE, load_stage
from hammerlab.structure.modal import modes
from hammerlab.structure.model import assemble

ROOT = Path(__file__).resolve().parents[1]


def run_main(args):
    """Run the console entry point in a fresh process; return (exit code, stdout, stderr)."""
    proc = subprocess.run([sys.executable, "-c", "from hammerlab.cli import main; main()", *args],
                          capture_output=True, text=True, cwd=ROOT)
    return proc.returncode, proc.stdout, proc.stderr


def test_modes_json_matches_the_model():
    res = CliRunner().invoke(cli, ["modes", "--format", "json"])
    assert res.exit_code == 0, res.output
    rows = json.loads(res.output)
    m = modes(assemble(load_stage()))
    assert len(rows) == 24
    for r, f, z in zip(rows, m.frequency_hz, m.damping_ratio):
        assert set(r) >= {"index", "frequency_hz", "damping_ratio", "label", "body", "motion"}
        assert r["frequency_hz"] == pytest.approx(f, rel=1e-12)
        assert r["damping_ratio"] == pytest.approx(z, rel=1e-12)
    freqs = [r["frequency_hz"] for r in rows]
    assert freqs == sorted(freqs)


def test_modes_pose_changes_frequencies():
    r0 = json.loads(CliRunner().invoke(cli, ["modes", "--format", "json"]).output)
    r1 = json.loads(CliRunner().invoke(cli, ["modes", "--format", "json",
                                              "--pose", "x=100mm,y=-50mm"]).output)
    m = modes(assemble(load_stage(), {"x": 0.1, "y": -0.05}))
    np.testing.assert_allclose([r["frequency_hz"] for r in r1], m.frequency_hz, rtol=1e-12)
    assert any(abs(a["frequency_hz"] - b["frequency_hz"]) > 0.1 for a, b in zip(r0, r1))


def test_modes_compare_as_a_real_process():
    code, out, err = run_main(["modes", "--compare", "--format", "csv"])
    assert code == 0, err
    lines = out.strip().splitlines()
    assert lines[0].startswith("table_row,table_shape")
    assert len(lines) == 14  # header + 13 table rows
    # every matched row's error is recomputed from the frequencies
    import csv
    for row in csv.DictReader(lines):
        if row["model_hz"]:
            err_pct = 100 * (float(row["model_hz"]) - float(row["table_experiment_hz"])) \
                / float(row["table_experiment_hz"])
            assert float(row["error_pct"]) == pytest.approx(err_pct, rel=1e-9)


def test_modes_table_output_as_console_script():
    proc = subprocess.run(["hammerlab", "modes"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert "frequency [Hz]" in proc.stdout
    assert proc.stdout.count("\n") >= 26


def _bad(tmp_path, mutate, text=None):
    src = DEFAULT_STAGE.read_text()
    p = tmp_path / "stage.yaml"
    p.write_text(text if text is not None else mutate(src))
    return run_main(["modes", "--config", str(p)]), p


@pytest.mark.parametrize("mutate, key, value", [
    (lambda s: s.replace("motors: free", "motors: free\nwheels: 4"), "wheels", "4"),
    (lambda s: s.replace("stiffness: 75 N/um", "stiffness: 75"), "bearings.coarse_vertical.stiffness", "75"),
    (lambda s: s.replace("stiffness: 75 N/um", "stiffness: 75 N"), "bearings.coarse_vertical.stiffness", "75 N"),
    (lambda s: s.replace("density: 2700 kg/m^3              # [chosen] aluminium carriage",
                         "density: -2700 kg/m^3"), "bodies[1].parts[0].density", "-2700 kg/m^3"),
    (lambda s: s.replace("slider: air_foot", "slider: air_fot"), "bearings.air_foot.pads[0].slider", "air_fot"),
    (lambda s: s.replace("between: [ground, base]", "between: [ground, basement]"), "joints.ground_bolts.between[1]", "basement"),
])
def test_bad_stage_configs_give_one_line_and_exit_2(tmp_path, mutate, key, value):
    (code, out, err), p = _bad(tmp_path, mutate)
    assert code == 2
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1
    assert str(p) in lines[0] and key in lines[0] and value in lines[0]


def test_malformed_yaml_names_the_file_and_line(tmp_path):
    (code, out, err), p = _bad(tmp_path, None, text="name: x\nbodies: [\n  - a: 1\n")
    assert code == 2 and "Traceback" not in err
    assert str(p) in err and "malformed YAML" in err and "line" in err


def test_bad_pose_option():
    code, out, err = run_main(["modes", "--pose", "x=100"])
    assert code == 2 and "--pose" in err and "Traceback" not in err
    code, out, err = run_main(["modes", "--pose", "x=2m"])
    assert code == 2 and "--pose" in err and "travel" in err and "of x" in err


def test_missing_config_file(tmp_path):
    code, out, err = run_main(["modes", "--config", str(tmp_path / "nope.yaml")])
    assert code == 2 and "file not found" in err and "nope.yaml" in err
