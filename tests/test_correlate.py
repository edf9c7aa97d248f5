"""`hammerlab correlate` in real CLI processes: the shipped example chain against a
stiffer copy of its own closed-form model, a virtual test's UFF export against the shipped
stage config, and the export against the test it came from; and bad input."""

from __future__ import annotations

import csv
import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hammerlab.export.hdf5 import read_result

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "measured"
STAGE = ROOT / "hammerlab" / "configs" / "stage.yaml"


def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-c", "from hammerlab.cli import main; main()",
                           *map(str, args)], capture_output=True, text=True, cwd=cwd)


def _rows(path):
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _f(text):
    return float(text) if text not in ("", None) else None


def _script():
    spec = importlib.util.spec_from_file_location("make_example", EXAMPLE / "make_example.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _mac(a, b):
    """The test's own MAC of two shape vectors."""
    a, b = np.asarray(a, complex), np.asarray(b, complex)
    return abs(np.vdot(a, b)) ** 2 / (np.vdot(a, a).real * np.vdot(b, b).real)


def test_chain_against_a_stiffer_copy_of_its_model(tmp_path):
    """chain_frf.uff (pyuff, the example's closed-form chain) against an .npz of the same
    chain with its middle spring 10 % stiffer, both identified by the CLI: three pairs by
    MAC over the three shared DOFs, the frequency differences those of the two closed-form
    models' eigenvalues, each pair's MAC that of the two models' shapes at the DOFs (node
    3 read along its local x, cos 30 deg of the chain's motion)."""
    ex = _script()
    k0 = ex.SPRINGS.copy()
    f0, _, v0 = ex.modes()
    ex.SPRINGS = k0 * np.array([1.0, 1.1, 1.0])
    f1, _, v1 = ex.modes()
    f = np.linspace(0.0, ex.F_MAX_HZ, ex.N_LINES)
    scale = np.array([1.0, 1.0, np.cos(np.deg2rad(ex.ANGLE_DEG))])
    H = ex.accelerance(f) * scale[:, None]
    ex.SPRINGS = k0
    c, s = np.cos(np.deg2rad(ex.ANGLE_DEG)), np.sin(np.deg2rad(ex.ANGLE_DEG))
    geo = tmp_path / "stiff.geometry.yaml"
    geo.write_text('name: chain\nnodes:\n  - {node: 1, at: "[0, 0, 0] m"}\n'
                   '  - {node: 2, at: "[300, 0, 0] mm"}\n'
                   f'  - {{node: 3, at: "[0.6, 0, 0] m",\n'
                   f'     frame: [[{c}, {s}, 0], [{-s}, {c}, 0], [0, 0, 1]]}}\n')
    npz = tmp_path / "stiff.npz"
    np.savez(npz, frequency_hz=f, H=H, response=np.array(["1+X", "2+X", "3+X"]),
             reference=np.array(["1+X"] * 3), unit="(m/s^2)/N")
    out = tmp_path / "cor"
    r = _cli("correlate", EXAMPLE / "chain_frf.uff", npz, "--geometry", geo, "--out", out)
    assert r.returncode == 0, r.stderr
    assert "3 pairs by MAC over 3 shared DOFs" in r.stderr
    rows = _rows(out / "correlation.csv")
    assert len(rows) == 3
    for k, row in enumerate(rows):
        assert int(row["mode A [-]"]) == int(row["mode B [-]"]) == k + 1
        d = _f(row["A - B [Hz]"])
        assert abs(d - (f0[k] - f1[k])) < 2e-3 * f0[k], (k, d, f0[k] - f1[k])
        assert abs(_f(row["frequency A [Hz]"]) / f0[k] - 1) < 1e-3
        want = _mac(v0[:, k] * scale, v1[:, k] * scale)
        assert abs(_f(row["MAC [1]"]) - want) < 2e-3, (k, row["MAC [1]"], want)
    mac = _rows(out / "mac.csv")
    assert len(mac) == 9
    off = [_f(m["MAC [1]"]) for m in mac if m["mode A [-]"] != m["mode B [-]"]]
    want_off = [_mac(v0[:, i] * scale, v1[:, j] * scale) for i in range(3) for j in range(3)
                if i != j]
    np.testing.assert_allclose(off, want_off, atol=2e-3)
    png = (out / "mac.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 5000


def _needs_local_z(uff):
    """The export writes each point's system (dataset 18) as the global axes: its
    response +Z must read back as +Z."""
    from hammerlab.measured import read_measured
    v = read_measured(uff).channels[0].vector
    assert np.allclose(v, [0, 0, 1]), f"dataset 18's local z read as {v.tolist()}, not +Z"


@pytest.fixture(scope="module")
def test3(tmp_path_factory):
    """A `run test3` (2 runs of 10 hits) and its UFF export, both by the CLI."""
    tmp = tmp_path_factory.mktemp("t3")
    r = _cli("run", "test3", "--runs", 2, "--hits", 10, "--no-plots", "--out", tmp)
    assert r.returncode == 0, r.stderr
    h5 = tmp / "test3" / "test3.h5"
    uff = tmp / "test3.uff"
    r = _cli("export", h5, "--uff", uff)
    assert r.returncode == 0, r.stderr
    return h5, uff


def test_export_against_the_shipped_stage(test3, tmp_path):
    """The export of a virtual test3, identified as a measured file (the test's 0.5 s
    window removed), against configs/stage.yaml: every mode the test identified without
    doubt has a model partner whose frequency differs by the sensor's mass shift (the
    test's own model, with the accelerometer on, against the bare stage) within 3 std and
    5 mHz (where the test itself finds its model's mode: all but the close 892/934/945 Hz
    cluster), and in any case the test's own difference from the bare model within 3
    combined std; the paper's table comes with it."""
    h5, uff = test3
    stored = read_result(h5)
    test_model = np.asarray(stored.model["modes"]["frequency_hz"])
    from hammerlab.structure.config import load_stage
    from hammerlab.structure.modal import modes
    from hammerlab.structure.model import assemble
    bare = modes(assemble(load_stage(STAGE)))
    out = tmp_path / "cor"
    r = _cli("correlate", uff, STAGE, "--exp-window", "0.5s", "--out", out)
    assert r.returncode == 0, r.stderr
    rows = _rows(out / "correlation.csv")
    good = [s for s in stored.summary if not s["doubtful"]]
    assert len(good) >= 10
    checked = 0
    for s in good:
        row = min(rows, key=lambda x: abs((_f(x["frequency A [Hz]"]) or 1e9)
                                          - s["peak_hz_mean"]))
        j = int(row["mode B [-]"]) - 1
        assert j == s["model_mode"] - 1, (s["peak_hz_mean"], row)
        assert _f(row["MAC [1]"]) > 0.9
        shift = test_model[j] - bare.frequency_hz[j]
        d, sd = _f(row["A - B [Hz]"]), _f(row["std A [Hz]"])
        both = np.hypot(sd, s["peak_hz_std"])
        # the test's own identification against the bare model, file for file
        assert abs(d - (s["peak_hz_mean"] - bare.frequency_hz[j])) <= 3 * both + 1e-3
        if abs(s["model_error_hz"]) <= 3 * s["peak_hz_std"]:
            # where the test finds its own model's mode: that minus the bare model's is
            # the accelerometer's mass shift
            assert abs(d - shift) <= 3 * both + 5e-3, (s["peak_hz_mean"], d, shift, sd)
            checked += 1
    assert checked >= len(good) - 2
    table = _rows(out / "modal_table.csv")
    assert [int(t["row"]) for t in table] == list(range(1, len(table) + 1))
    got = {int(t["row"]): _f(t["matched [Hz]"]) for t in table if t["data mode [-]"]}
    for s in stored.summary:                      # the run's own table rows, same matcher
        if s["table_row"] is not None:
            assert abs(got[s["table_row"]] - s["peak_hz_mean"]) < 0.05, s


def test_export_against_its_own_test(test3, tmp_path):
    """The export identified as a measured file against the test file it came from: the
    one response channel is found at the same point along the same direction, every mode
    is paired with the test's mode of the same frequency, the differences within 3
    combined std."""
    h5, uff = test3
    _needs_local_z(uff)
    out = tmp_path / "cor"
    r = _cli("correlate", uff, h5, "--exp-window", "0.5s", "--out", out, "--format", "json")
    assert r.returncode == 0, r.stderr
    import json
    doc = json.loads(r.stdout)
    assert doc["shared_dofs"] == ["101+Z"]
    stored = read_result(h5)
    n_test = len(stored.identification.modes["frequency_hz"])
    pairs = [x for x in doc["rows"] if x["mode_a"] is not None and x["mode_b"] is not None]
    assert len(pairs) == n_test
    for x in pairs:
        assert abs(x["difference_hz"]) <= 3 * x["difference_hz_std"] + 1e-3, x


def test_bad_input_one_line_exit_2(tmp_path):
    bad = tmp_path / "bad.uff"
    bad.write_text("this is not a universal file\n")
    for args in (["correlate", tmp_path / "missing.uff", STAGE],
                 ["correlate", bad, STAGE],
                 ["correlate", EXAMPLE / "chain_frf.uff", tmp_path / "nope.yaml"],
                 ["correlate", EXAMPLE / "chain_frf.uff", STAGE, "--exp-window", "-1s"]):
        r = _cli(*args, "--out", tmp_path / "o")
        assert r.returncode == 2, (args, r.stderr)
        assert "Traceback" not in r.stderr
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("hammerlab: error:"), r.stderr


def test_chain_against_its_own_identification_file(tmp_path):
    """chain_frf.uff against the identification.h5 `hammerlab identify` wrote of it: the
    DOFs shared by id, three pairs by MAC, no difference, MAC 1 on the diagonal and, off
    it, the MAC of the closed-form model's own shapes at the DOFs."""
    ex = _script()
    _, _, v = ex.modes()
    scale = np.array([1.0, 1.0, np.cos(np.deg2rad(ex.ANGLE_DEG))])
    r = _cli("identify", EXAMPLE / "chain_frf.uff", "--out", tmp_path / "id")
    assert r.returncode == 0, r.stderr
    out = tmp_path / "cor"
    r = _cli("correlate", EXAMPLE / "chain_frf.uff", tmp_path / "id" / "identification.h5",
             "--out", out)
    assert r.returncode == 0, r.stderr
    assert "3 pairs by MAC over 3 shared DOFs" in r.stderr
    for row in _rows(out / "correlation.csv"):
        assert row["mode A [-]"] == row["mode B [-]"]
        assert abs(_f(row["A - B [Hz]"])) < 1e-9 and abs(_f(row["MAC [1]"]) - 1) < 1e-9
    for m in _rows(out / "mac.csv"):
        i, j = int(m["mode A [-]"]) - 1, int(m["mode B [-]"]) - 1
        assert abs(_f(m["MAC [1]"]) - _mac(v[:, i] * scale, v[:, j] * scale)) < 2e-3


def test_compare_bad_input(tmp_path):
    empty = tmp_path / "folder"
    empty.mkdir()
    modeless = tmp_path / "camp"
    modeless.mkdir()
    (modeless / "index.csv").write_text("case_id,status\nc1,ok\n")
    for args in (["compare", EXAMPLE / "chain_frf.uff"],
                 ["compare", EXAMPLE / "chain_frf.uff", empty],
                 ["compare", EXAMPLE / "chain_frf.uff", modeless],
                 ["compare", EXAMPLE / "chain_frf.uff", "no_such_stage.v2"],
                 ["compare", EXAMPLE / "chain_frf.uff", tmp_path / "missing.h5"]):
        r = _cli(*args, "--out", tmp_path / "o")
        assert r.returncode == 2, (args, r.stderr)
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("hammerlab: error:"), r.stderr


def test_survey_against_the_shipped_stage(tmp_path):
    """A `run survey` (2 runs of 5 hits per DOF) against configs/stage.yaml: the DOFs on
    the survey's bodies reached by the model, the modes paired by MAC, each with the
    model mode and about the MAC the survey itself found for it (its own model has the
    sensors' masses on)."""
    r = _cli("run", "survey", "--runs", 2, "--hits", 5, "--no-plots", "--out", tmp_path)
    assert r.returncode == 0, r.stderr
    own = _rows(tmp_path / "survey" / "modes.csv")
    out = tmp_path / "cor"
    r = _cli("correlate", tmp_path / "survey" / "survey.h5", STAGE, "--out", out)
    assert r.returncode == 0, r.stderr
    from hammerlab.export.hdf5.survey import read_survey
    n_dofs = len(read_survey(tmp_path / "survey" / "survey.h5").survey["dofs"])
    assert f"by MAC over {n_dofs} shared DOFs" in r.stderr
    rows = {int(x["mode A [-]"]): x for x in _rows(out / "correlation.csv")
            if x["mode A [-]"]}
    compared = 0
    for m in own:
        if not m["model_mode"] or m["doubtful"] in ("yes", "True"):
            continue
        row = rows[int(m["mode"])]
        assert int(row["mode B [-]"]) == int(m["model_mode"]), (m, row)
        assert abs(_f(row["MAC [1]"]) - float(m["mac"])) < 0.01
        compared += 1
    assert compared >= 8


def test_measured_set_placed_on_the_model_by_its_geometry(tmp_path):
    """An .npz of the servo stage's FRFs (modal superposition of its mass-normalised
    shapes written out here) at 6 nodes a geometry puts on the coarse and fine bodies,
    correlated with `stage.servo` (a shipped name): paired by MAC over the 18 DOFs, each
    identified mode within 0.5 % of a model mode paired with it, MAC > 0.99 (the blend of
    the 28.5/28.7 Hz pair is not one of them)."""
    import yaml

    from hammerlab import units
    from hammerlab.configio import resolve_config, shipped
    from hammerlab.structure.config import load_stage
    from hammerlab.structure.modal import modes as solve
    from hammerlab.structure.model import assemble
    stage = load_stage(resolve_config("stage.servo", "stage"))
    m = solve(assemble(stage))
    names = [b.name for b in stage.bodies]
    pts = [p for p in yaml.safe_load(shipped("geometry", "geometry").read_text())["points"]
           if p["body"] in ("coarse", "fine")][:6]
    nodes = [(k + 1, p["body"], units.parse(p["at"], "length")) for k, p in enumerate(pts)]

    def row(body, at, d):
        i = names.index(body)
        q = m.shapes[6 * i:6 * i + 6]
        r = at + stage.offset_m(body) - stage.reference_m(body)
        return d @ q[:3] + d @ np.cross(q[3:].T, r).T

    f = np.linspace(0.0, 700.0, 1401)
    w = 2 * np.pi * f
    wr, zr = 2 * np.pi * m.frequency_hz, m.damping_ratio
    ref = row(nodes[0][1], nodes[0][2], np.array([0, 0, 1.0]))
    H, resp = [], []
    for n, body, at in nodes:
        for code, axis in enumerate("XYZ"):
            phi = row(body, at, np.eye(3)[code])
            H.append(np.sum(-(w[None, :] ** 2) * (phi * ref)[:, None]
                            / (wr[:, None] ** 2 - w[None, :] ** 2
                               + 2j * (zr * wr)[:, None] * w[None, :]), axis=0))
            resp.append(f"{n}+{axis}")
    npz = tmp_path / "stage.npz"
    np.savez(npz, frequency_hz=f, H=np.array(H), response=np.array(resp),
             reference=np.array(["1+Z"] * len(resp)), unit="(m/s^2)/N")
    geo = tmp_path / "stage.geometry.yaml"
    geo.write_text("name: stage nodes\nnodes:\n" + "".join(
        f"  - {{node: {n}, body: {b}, at: \"[{a[0]}, {a[1]}, {a[2]}] m\"}}\n"
        for n, b, a in nodes))
    out = tmp_path / "cor"
    r = _cli("correlate", npz, "stage.servo", "--geometry", geo, "--out", out)
    assert r.returncode == 0, r.stderr
    assert "by MAC over 18 shared DOFs" in r.stderr
    rows = [x for x in _rows(out / "correlation.csv") if x["mode A [-]"]]
    paired = 0
    for x in rows:
        fa = _f(x["frequency A [Hz]"])
        j = int(np.argmin(np.abs(m.frequency_hz - fa)))
        if abs(m.frequency_hz[j] - fa) > 0.005 * fa:
            continue
        assert int(x["mode B [-]"]) == j + 1, x
        assert _f(x["MAC [1]"]) > 0.99
        paired += 1
    assert paired >= 5
