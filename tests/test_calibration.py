"""Model updating: recovery of known parameters, identifiability, bad inputs."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from hammerlab import keypath
from hammerlab.calibration.fit import calibrate
from hammerlab.calibration.objective import Problem
from hammerlab.calibration.parameters import load_parameters
from hammerlab.cli import cli
from hammerlab.comparison.table import TableMode
from hammerlab.configio import load_yaml
from hammerlab.errors import InputError
from hammerlab.configio import shipped
from hammerlab.structure.config import load_stage

# the calibration machinery is exercised on the servo extension, whose motor and mount
# joints give the identifiability cases below
DEFAULT_STAGE = shipped("stage", "stage.servo")

ROOT = Path(__file__).resolve().parents[1]
EXACT_REL = 1e-3          # recovery from the model's own exact frequencies
NOISE = 0.01              # 1 % frequency noise ...
NOISE_SIGMAS = 3.0        # ... recovered within 3 reported standard deviations

TRUE = {"bearings.coarse_vertical.stiffness": 82.0,      # N/um; the stage has 75, 66, 100
        "bearings.coarse_horizontal.stiffness": 58.0,
        "bearings.air_foot.stiffness": 112.0}
BOUNDS = "{lower: 40 N/um, upper: 140 N/um}"


def _params_file(tmp_path, text: str, name="params.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def _bearing_params(tmp_path, extra: str = "") -> Path:
    body = "\n".join(f"  {k}: {BOUNDS}" for k in TRUE)
    return _params_file(tmp_path, f"measurement_uncertainty: 1 %\nparameters:\n{body}\n{extra}")


def _synthetic_table(values_si, params, data, noise=0.0, seed=0):
    """Table rows from the true model's well-separated bearing modes (300-1600 Hz)."""
    from hammerlab.calibration.objective import label_margin
    prob = Problem(DEFAULT_STAGE, data, params, ())
    m = prob.modes(values_si)
    f = m.frequency_hz
    rng = np.random.default_rng(seed)
    rows = []
    for i in range(m.n_modes):
        gap = np.min(np.abs(np.delete(f, i) - f[i])) / f[i]
        lab = m.labels[i]
        own = TableMode(0, f[i], f[i], (lab.motion,), lab.motion)
        if not 300 <= f[i] <= 1600 or gap < 0.03 or label_margin(m, i, own) < 0.3:
            continue
        fx = f[i] * (1 + noise * rng.standard_normal()) if noise else f[i]
        rows.append(TableMode(len(rows) + 1, f[i], fx, (lab.motion,), lab.motion))
    assert len(rows) >= 5
    return tuple(rows)


@pytest.fixture(scope="module")
def stage_data():
    return load_yaml(DEFAULT_STAGE)


@pytest.mark.parametrize("noise", [0.0, NOISE])
def test_recovers_known_bearing_stiffnesses(tmp_path, stage_data, noise):
    params = load_parameters(_bearing_params(tmp_path), stage_data)
    truth = [TRUE[k] * 1e6 for k in params.keys]
    table = _synthetic_table(truth, params, stage_data, noise=noise, seed=4)
    cal = calibrate(Problem(DEFAULT_STAGE, stage_data, params, table), n_starts=2, seed=1,
                    check_robustness=False)
    got = np.array(cal.after.values)
    assert cal.after.n_matched == len(table) and cal.after.n_shape_ok == len(table)
    assert cal.identifiability.identified.all()
    if noise == 0.0:
        np.testing.assert_allclose(got, truth, rtol=EXACT_REL)
    else:
        std = cal.identifiability.std_ln
        assert np.all(np.isfinite(std)) and np.all(std < 0.5)
        assert np.all(np.abs(np.log(got / np.array(truth))) <= NOISE_SIGMAS * std), (got, std)


def test_product_pair_and_invisible_stiffness_are_unidentifiable(tmp_path, stage_data):
    # density and hollow fraction of one part only enter as the product rho (1 - h); the
    # planar motor's rz servo stiffness governs only the air-foot's rz mode near 100 Hz,
    # below every row of the synthetic table (300-1600 Hz), whose modes do not strain it
    extra = ("  bodies[3].parts[0].density: {lower: 2000 kg/m^3, upper: 3000 kg/m^3}\n"
             "  bodies[3].parts[0].hollow_fraction: {lower: 0.1, upper: 0.5}\n"
             "  joints.planar_motor.rotational_stiffness.rz: {lower: 1.0e3 N m/rad, "
             "upper: 1.0e5 N m/rad}\n")
    params = load_parameters(_bearing_params(tmp_path, extra), stage_data)
    truth = [TRUE.get(k, 0) * 1e6 if k in TRUE else p.start
             for k, p in zip(params.keys, params.parameters)]
    table = _synthetic_table(truth, params, stage_data)
    cal = calibrate(Problem(DEFAULT_STAGE, stage_data, params, table), n_starts=1, seed=0,
                    check_robustness=False)
    ident = dict(zip(params.keys, cal.identifiability.identified))
    assert not ident["bodies[3].parts[0].density"]
    assert not ident["bodies[3].parts[0].hollow_fraction"]
    assert not ident["joints.planar_motor.rotational_stiffness.rz"]
    assert any({"bodies[3].parts[0].density", "bodies[3].parts[0].hollow_fraction"}
               <= set(c) for _, c in cal.identifiability.unidentifiable)


def test_keypath_edits_numbers_inside_unit_lists(stage_data):
    import copy
    d = copy.deepcopy(stage_data)
    t = keypath.locate(d, "bearings.coarse_vertical.pads[0].at[1][0]")
    assert t.read() == (120.0, "mm")
    t.write(130.0, "mm")
    assert d["bearings"]["coarse_vertical"]["pads"][0]["at"].startswith("[[-120, -248, 65], [130,")
    st = load_stage(DEFAULT_STAGE, data=d)
    assert st.bearings[1].at_m[0] == pytest.approx(0.130)


def test_keypath_edits_numbers_inside_value_unit_mappings(stage_data):
    import copy
    d = copy.deepcopy(stage_data)
    d["bearings"]["coarse_vertical"]["stiffness"] = {"value": 75, "unit": "N/um"}
    d["bearings"]["coarse_vertical"]["pads"][0]["at"] = {
        "value": [[-120, -248, 65], [120, -248, 65], [-120, -108, 65], [120, -108, 65]],
        "unit": "mm"}
    k = keypath.locate(d, "bearings.coarse_vertical.stiffness")
    at = keypath.locate(d, "bearings.coarse_vertical.pads[0].at[1][0]")
    assert k.read() == (75.0, "N/um") and at.read() == (120.0, "mm")
    k.write(60.0, "N/um")
    at.write(130.0, "mm")
    assert d["bearings"]["coarse_vertical"]["stiffness"] == {"value": 60.0, "unit": "N/um"}
    st = load_stage(DEFAULT_STAGE, data=d)
    cv = [b for b in st.bearings if b.kind == "coarse_vertical"]
    assert cv[1].at_m[0] == pytest.approx(0.130) and cv[1].stiffness_n_per_m == pytest.approx(6e7)


@pytest.mark.parametrize("text, key, value", [
    ("parameters:\n  bearings.coarse_vertical.stiffnes: {lower: 50 N/um, upper: 90 N/um}\n",
     "parameters.bearings.coarse_vertical.stiffnes", "bearings.coarse_vertical.stiffnes"),
    ("parameters:\n  bearings.coarse_vertical.stiffness: {lower: 50, upper: 90 N/um}\n",
     "parameters.bearings.coarse_vertical.stiffness.lower", "50"),
    ("parameters:\n  bearings.coarse_vertical.stiffness: {lower: 90 N/um, upper: 50 N/um}\n",
     "parameters.bearings.coarse_vertical.stiffness.lower", "90 N/um"),
    ("parameters:\n  bodies[9].parts[0].hollow_fraction: {lower: 0.1, upper: 0.5}\n",
     "parameters.bodies[9].parts[0].hollow_fraction", "bodies[9]"),
])
def test_bad_parameter_files_name_file_key_and_value(tmp_path, stage_data, text, key, value):
    p = _params_file(tmp_path, text)
    with pytest.raises(InputError) as exc:
        load_parameters(p, stage_data)
    line = exc.value.one_line()
    assert str(p) in line and key in line and value in line and "\n" not in line


def test_bad_parameter_file_exits_2_from_the_console_script(tmp_path):
    p = _params_file(tmp_path, "parameters:\n  joints.ground_mounts.stiffness.z: "
                               "{lower: 1 N/um, upper: 50}\n")
    exe = shutil.which("hammerlab")
    cmd = [exe] if exe else [sys.executable, "-c", "from hammerlab.cli import main; main()"]
    proc = subprocess.run(cmd + ["calibrate", "--config", "stage.servo", "--params", str(p), "--out",
                                 str(tmp_path / "out.yaml"), "--report-dir", str(tmp_path)],
                          capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1
    assert str(p) in lines[0] and "parameters.joints.ground_mounts.stiffness.z.upper" in lines[0]
    assert "'50'" in lines[0] or "50" in lines[0]
    assert not (tmp_path / "out.yaml").exists()


def test_cli_writes_a_loadable_calibrated_stage_and_report(tmp_path):
    p = _params_file(tmp_path, "parameters:\n  bearings.air_foot.stiffness: "
                               "{lower: 70 N/um, upper: 130 N/um, reason: test}\n")
    out = tmp_path / "stage.cal.yaml"
    res = CliRunner().invoke(cli, ["calibrate", "--config", "stage.servo", "--params", str(p), "--out", str(out),
                                   "--starts", "1", "--report-dir", str(tmp_path / "rep")])
    assert res.exit_code == 0, res.output
    text = out.read_text()
    assert text.startswith("# Calibrated stage model") and "# objective:" in text
    st = load_stage(out)
    assert st.name.endswith("(calibrated)")
    for f in ("calibration.md", "calibration.json", "errors.png", "sensitivity.png"):
        assert (tmp_path / "rep" / f).stat().st_size > 0
