"""A test's and a survey's universal files read back by pyuff and by SDynPy: every dataset
type, the nodes (15 and 2411) and their frames (18 and 2420), the FRFs against the HDF5
file's, and the identified shapes against the identification stored in the HDF5 file.

SDynPy is optional (the ``peers`` extra, ``pip install sdynpy``); without it its tests are
skipped with the reason. The survey runs on test_survey's small block, with one more
geometry point that no hammer hits: its node is in the geometry but in no shape.
"""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

pyuff = pytest.importorskip("pyuff")

from hammerlab.cli import cli  # noqa: E402
from hammerlab.export.hdf5 import read_result, write_result  # noqa: E402
from hammerlab.export.hdf5.survey import read_survey, write_survey  # noqa: E402
from hammerlab.export.survey_uff import write_survey_uff  # noqa: E402
from hammerlab.export.uff import write_uff  # noqa: E402
from hammerlab.structure.config import DIRECTIONS  # noqa: E402
from hammerlab.survey import load_survey, run_survey  # noqa: E402
from hammerlab.virtual_test.chain import run_test  # noqa: E402
from hammerlab.virtual_test.config import load_test  # noqa: E402
from test_survey import BLOCK_GEOMETRY, BLOCK_STAGE, BLOCK_SURVEY, HAMMER_REFS  # noqa: E402

SMALL = {"acquisition": {"runs": 2, "hits_per_run": 5}}
FRF_REL = 1e-11          # 4E20.12: 13 significant digits
SHAPE_REL = 1e-5         # E13.5: 6 significant digits
ALL_TYPES = {151, 164, 18, 15, 2420, 2411, 82, 55, 58}
#: a survey UFF's pooled functions: name (ID line 1's first word) -> function type
POOLED = {"H1": 4, "H2": 4, "Coherence": 6, "Gyy": 2, "Gfy": 3, "Gff": 2}
UNHIT = "  - {name: c6, body: block, at: \"[-150, 0, 20] mm\", normal: -X}\n"


def _by(sets):
    out = {}
    for s in sets:
        out.setdefault(s["type"], []).append(s)
    return out


def _sdynpy(monkeypatch):
    monkeypatch.setenv("QT_QPA_PLATFORM", "offscreen")      # it imports Qt at import time
    return pytest.importorskip("sdynpy", reason="SDynPy is optional: pip install sdynpy")


# ----------------------------------------------------------------------------- a test
@pytest.fixture(scope="module")
def test_file(tmp_path_factory):
    d = tmp_path_factory.mktemp("uff_test")
    h5 = write_result(run_test(load_test("test3", overrides=SMALL)), d / "test3.h5")
    uff = write_uff(h5, d / "test3.uff")
    return read_result(h5), uff


def _identified(stored):
    """Poles (rad/s) and u = a R (modal A times residue) of the stored identification."""
    d = stored.identification.diagram
    lam = np.asarray(d.modal_pole_rad_s, complex)
    return lam, 2j * lam.imag, np.asarray(d.residues, complex)


def test_test_uff_by_pyuff(test_file):
    stored, uff = test_file
    by = _by(pyuff.UFF(str(uff)).read_sets())
    assert set(by) == ALL_TYPES
    mdl = stored.model
    want = {int(b["uff_node"]): (b["x_m"], b["y_m"], b["z_m"]) for b in mdl["bodies"]}
    want.update({int(p["uff_node"]): (p["x_m"], p["y_m"], p["z_m"]) for p in mdl["points"]})
    for t in (15, 2411):
        (nodes,) = by[t]
        got = dict(zip(map(int, nodes["node_nums"]), zip(nodes["x"], nodes["y"], nodes["z"])))
        assert set(got) == set(want)
        for n, xyz in want.items():
            np.testing.assert_allclose(got[n], xyz, rtol=SHAPE_REL, atol=1e-9)
    (cs,) = by[2420]
    for m in cs["CS_matrices"]:                 # a test's frames are the global axes
        np.testing.assert_array_equal(m[:3], np.eye(3))
    # FRFs: the average H1 and H2 of each response channel equal the HDF5 file's
    resp = {int(c["uff_node"]): c["index"] for c in stored.channels if c["role"] == "response"}
    frfs = [s for s in by[58] if s["func_type"] == 4]
    assert len(frfs) == 2 * len(resp)
    for s in frfs:
        name = s["id1"].split()[0]
        np.testing.assert_allclose(s["data"], stored.average[name][resp[s["rsp_node"]]],
                                   rtol=FRF_REL, atol=0)
    # identified modes: type 3, after the model's normal modes (type 2), told apart by ID 1
    lam, a, R = _identified(stored)
    model = [s for s in by[55] if s["analysis_type"] == 2]
    ident = [s for s in by[55] if s["analysis_type"] == 3]
    assert len(model) == mdl["modes"]["frequency_hz"].size
    assert len(ident) == lam.size * R.shape[1]
    assert all(s["id1"].startswith("identified mode") for s in ident)
    assert not any(s["id1"].startswith("identified") for s in model)
    np.testing.assert_allclose([s["eig"] for s in ident], lam, rtol=SHAPE_REL)
    np.testing.assert_allclose([s["modal_a"] for s in ident], a, rtol=SHAPE_REL)
    for s in ident:                     # the shapes at the response DOFs only: u = a R
        r = s["mode_n"] - 1
        assert set(map(int, s["node_nums"])) == set(resp)
        for c in stored.channels:
            if c["role"] != "response":
                continue
            k = list(map(int, s["node_nums"])).index(int(c["uff_node"]))
            got = s[f"r{abs(int(c['uff_dir']))}"][k]
            assert got == pytest.approx(np.sign(c["uff_dir"]) * a[r] * R[c["index"], 0, r],
                                        rel=SHAPE_REL)


def test_test_uff_by_sdynpy(test_file, monkeypatch):
    sdpy = _sdynpy(monkeypatch)
    from sdynpy.core.sdynpy_data import NDDataArray
    from sdynpy.core.sdynpy_shape import ShapeArray
    stored, uff = test_file
    unv = sdpy.fileio.unv.readunv(str(uff))
    geo = sdpy.Geometry.from_unv(unv)
    mdl = stored.model
    n_nodes = len(mdl["bodies"]) + len(mdl["points"])
    assert geo.node.size == n_nodes and geo.traceline.size == len(unv[82])
    xyz = {int(p["uff_node"]): (p["x_m"], p["y_m"], p["z_m"]) for p in mdl["points"]}
    got = geo.global_node_coordinate(np.array(sorted(xyz)))
    np.testing.assert_allclose(got, [xyz[n] for n in sorted(xyz)], rtol=1e-12, atol=1e-15)
    (frfs,) = [d for d in NDDataArray.from_unv(unv)
               if type(d).__name__ == "TransferFunctionArray"]
    resp = {int(c["uff_node"]): c["index"] for c in stored.channels if c["role"] == "response"}
    assert frfs.size == 2 * len(resp)
    h1 = [d for d in frfs if str(d.comment1).startswith("H1")]
    assert len(h1) == len(resp)
    for d in h1:
        k = resp[int(d.coordinate[0].node)]
        np.testing.assert_allclose(d.ordinate, stored.average["H1"][k], rtol=FRF_REL, atol=0)
    shapes = ShapeArray.from_unv(unv, combine=False)
    ident = [s for s in shapes if str(s.comment1).startswith("identified")]
    lam = _identified(stored)[0]
    np.testing.assert_allclose([float(s.frequency) for s in ident], np.abs(lam) / (2 * np.pi),
                               rtol=SHAPE_REL)
    assert {int(n) for n in ident[0].coordinate.node} == set(resp)


# ----------------------------------------------------------------------------- a survey
@pytest.fixture(scope="module")
def survey_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("uff_survey")
    (d / "stage.yaml").write_text(BLOCK_STAGE)
    geometry = BLOCK_GEOMETRY.replace("trace_lines:", UNHIT + "trace_lines:")
    (d / "geometry.yaml").write_text(geometry)
    (d / "pair.yaml").write_text(BLOCK_SURVEY.format(name="pair", method="method: roving_hammer",
                                                     refs=HAMMER_REFS))
    h5 = write_survey(run_survey(load_survey(d / "pair.yaml")), d / "pair.h5")
    files = {"pooled": write_survey_uff(h5, d / "pair.uff"),
             "runs": write_survey_uff(h5, d / "runs.uff", runs=True),
             "binary": write_survey_uff(h5, d / "binary.uff", runs=True, binary=True)}
    return read_survey(h5), files


def _frames(stored):
    return {int(p["uff_node"]): np.array([DIRECTIONS[p[k]] for k in
                                          ("local_x", "local_y", "local_z")], float)
            for p in stored.geometry["points"]}


def _measured(stored):
    node = {p["name"]: int(p["uff_node"]) for p in stored.geometry["points"]}
    return {node[d["point"]] for d in stored.survey["dofs"]}


def test_survey_uff_by_pyuff(survey_files):
    stored, files = survey_files
    by = _by(pyuff.UFF(str(files["pooled"])).read_sets())
    assert set(by) == ALL_TYPES
    pts = stored.geometry["points"]
    want = {int(p["uff_node"]): (p["x_m"], p["y_m"], p["z_m"]) for p in pts}
    for t in (15, 2411):
        (nodes,) = by[t]
        assert sorted(map(int, nodes["node_nums"])) == sorted(want)
        for n, x, y, z in zip(nodes["node_nums"], nodes["x"], nodes["y"], nodes["z"]):
            np.testing.assert_allclose([x, y, z], want[int(n)], rtol=SHAPE_REL, atol=1e-9)
    (cs,) = by[2420]
    mats = dict(zip(map(int, cs["CS_sys_labels"]), cs["CS_matrices"]))
    frames = _frames(stored)
    assert set(mats) == {1, *frames}
    for n, axes in frames.items():              # rows: the node's local x, y, z, global axes
        np.testing.assert_array_equal(mats[n][:3], axes)
    (c6,) = [p for p in pts if p["name"] == "c6"]
    np.testing.assert_array_equal(mats[int(c6["uff_node"])][2], [-1, 0, 0])   # normal -X
    # shapes only at the nodes with a measured DOF: c6 (never hit) is in no shape
    measured = _measured(stored)
    assert int(c6["uff_node"]) not in measured
    modes = stored.survey["modes"]
    assert len(by[55]) == len(modes)
    for s, row in zip(by[55], modes):
        assert set(map(int, s["node_nums"])) == measured
        assert abs(s["eig"]) / (2 * np.pi) == pytest.approx(row["frequency_hz"], rel=SHAPE_REL)
        assert s["id1"].startswith("identified mode")
    # c4 is hit in -Z only: its local x and y are 0, and ID line 4 names it
    (c4,) = [p for p in pts if p["name"] == "c4"]
    n4 = int(c4["uff_node"])
    s0 = by[55][0]
    k = list(map(int, s0["node_nums"])).index(n4)
    assert s0["r1"][k] == 0 and s0["r2"][k] == 0 and s0["r3"][k] != 0
    assert str(n4) in s0["id4"].split()
    # the pooled functions, version 0, the test UFF's set, each equal to the HDF5 file's
    frf = stored.survey["frf"]
    n = frf["H1"].shape[0] * frf["H1"].shape[1]
    assert len(by[58]) == len(POOLED) * n
    assert {s["ver_num"] for s in by[58]} == {0}
    for name, ftype in POOLED.items():
        mine = [s for s in by[58] if s["id1"].split()[0] == name]
        assert len(mine) == n and {s["func_type"] for s in mine} == {ftype}
        want = frf["coherence" if name == "Coherence" else name]
        np.testing.assert_allclose(np.array([s["data"] for s in mine]),
                                   want.reshape(n, -1), rtol=FRF_REL, atol=0)
    # H1 = Gfy/Gff and H2 = Gyy/conj(Gfy), from the file's densities (one estimate)
    np.testing.assert_allclose(frf["H1"], frf["Gfy"] / frf["Gff"], rtol=1e-9)
    ok = np.abs(frf["Gfy"]) > 0
    np.testing.assert_allclose(frf["H2"][ok], (frf["Gyy"] / np.conj(frf["Gfy"]))[ok],
                               rtol=1e-9)


@pytest.mark.parametrize("kind", ["runs", "binary"])
def test_survey_uff_runs_and_binary(survey_files, kind):
    stored, files = survey_files
    sets = [s for s in pyuff.UFF(str(files[kind])).read_sets() if s["type"] == 58]
    sv = stored.survey
    runs = sorted(k for k in sv["runs"] if k.startswith("run_"))
    n = sv["frf"]["H1"].shape[0] * sv["frf"]["H1"].shape[1]
    assert len(sets) == n * (len(POOLED) + 2 * len(runs))  # a run: its H1 and coherence
    assert all(s["binary"] == (kind == "binary") for s in sets)
    rel = 0.0 if kind == "binary" else FRF_REL
    for v, name in [(0, None), *((int(r[4:]), r) for r in runs)]:
        g = sv["frf"] if name is None else sv["runs"][name]
        mine = [s for s in sets if s["ver_num"] == v and s["id1"].split()[0] in
                ("H1", "Coherence")]
        assert len(mine) == 2 * n
        if name:
            assert all(name in s["id2"] for s in mine)
        for ftype, key in ((4, "H1"), (6, "coherence")):
            got = np.array([s["data"] for s in mine if s["func_type"] == ftype])
            assert got.shape[0] == n
            np.testing.assert_allclose(got, g[key].reshape(-1, g[key].shape[-1]), rtol=rel,
                                       atol=0)


def test_survey_uff_by_sdynpy(survey_files, monkeypatch):
    sdpy = _sdynpy(monkeypatch)
    from sdynpy.core.sdynpy_data import NDDataArray
    from sdynpy.core.sdynpy_shape import ShapeArray
    stored, files = survey_files
    unv = sdpy.fileio.unv.readunv(str(files["pooled"]))
    geo = sdpy.Geometry.from_unv(unv)
    pts = stored.geometry["points"]
    assert geo.node.size == len(pts)
    nodes = [int(p["uff_node"]) for p in pts]
    np.testing.assert_allclose(geo.global_node_coordinate(np.array(nodes)),
                               [(p["x_m"], p["y_m"], p["z_m"]) for p in pts], rtol=1e-12,
                               atol=1e-15)
    # a direction code is the node's local axis: +3 at each node is its outward normal
    frames = _frames(stored)
    coords = sdpy.coordinate_array(np.array(nodes), 3)
    np.testing.assert_allclose(geo.global_deflection(coords), [frames[n][2] for n in nodes],
                               atol=1e-15)
    shapes = ShapeArray.from_unv(unv)
    modes = stored.survey["modes"]
    np.testing.assert_allclose(shapes.frequency, [r["frequency_hz"] for r in modes],
                               rtol=SHAPE_REL)
    assert {int(n) for n in shapes[0].coordinate.node} == _measured(stored)
    (frfs,) = [d for d in NDDataArray.from_unv(unv)
               if type(d).__name__ == "TransferFunctionArray"]
    frf = stored.survey["frf"]
    for name in ("H1", "H2"):
        mine = [d for d in frfs if str(d.comment1).split()[0] == name]
        np.testing.assert_allclose(np.array([d.ordinate for d in mine]),
                                   frf[name].reshape(len(mine), -1), rtol=FRF_REL, atol=0)


def test_cli_survey_runs_binary(survey_files, tmp_path):
    stored, files = survey_files
    target = tmp_path / "cli.uff"
    res = CliRunner().invoke(cli, ["export", str(stored.path), "--uff", str(target), "--runs",
                                   "--binary"])
    assert res.exit_code == 0, res.output
    sets = [s for s in pyuff.UFF(str(target)).read_sets() if s["type"] == 58]
    runs = [k for k in stored.survey["runs"] if k.startswith("run_")]
    assert {s["ver_num"] for s in sets} == {0, *range(1, len(runs) + 1)}
    assert all(s["binary"] == 1 for s in sets)
