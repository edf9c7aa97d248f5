"""Measured FRF sets in: a universal file written by pyuff from a closed-form model that
hammerlab does not know, identified by `hammerlab identify` (a real process); the units,
local coordinate systems and refusals of the readers; and hammerlab's own UFF export read
back and identified like its HDF5 file."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import numpy as np
import pytest
import scipy.linalg

pyuff = pytest.importorskip("pyuff")

G = 9.80665
# the test's own model [chosen]: three masses on a chain of springs along global x,
# non-proportional damping (a dashpot between masses 2 and 3 only, plus light damping)
M = np.diag([1.2, 0.8, 0.5])
K = np.array([[9e5, -3e5, 0], [-3e5, 5e5, -2e5], [0, -2e5, 2e5]])
C = np.array([[30.0, -5, 0], [-5, 25, -12], [0, -12, 20]])
ANGLE = np.deg2rad(50.0)          # node 3's local system: rotated 50 deg about global z
F = np.linspace(0.0, 300.0, 1201)


def closed_form_modes():
    """(frequency Hz, damping ratio, displacement shapes (3, 3) complex), increasing
    frequency: the state-space eigenproblem by scipy.linalg.eig."""
    n = 3
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    lam, vec = scipy.linalg.eig(A)
    keep = lam.imag > 0
    lam, vec = lam[keep], vec[:n, keep]
    order = np.argsort(lam.imag)
    lam, vec = lam[order], vec[:, order]
    return np.abs(lam) / (2 * np.pi), -lam.real / np.abs(lam), vec


def accelerance(f):
    """(3, n) accelerance, (m/s^2)/N, of the masses' x motion to a force on mass 1."""
    w = 2 * np.pi * np.asarray(f)
    return np.array([-(wk ** 2) * np.linalg.solve(K - wk ** 2 * M + 1j * wk * C,
                                                  [1.0, 0, 0]) for wk in w]).T


#: what each file DOF reads of the masses' x motion: node 3 +X is along its local x,
#: global (cos a, sin a, 0)
READS = np.array([1.0, 1.0, np.cos(ANGLE)])


def _58(i, data, *, x=F, label="g", den_label="N", num_type=12, spacing=1, ref=(1, 1),
        rsp=None, version=0, func_type=4, binary=0, id2="measured"):
    rn, rd = rsp or (i + 1, 1)
    return pyuff.prepare_58(
        binary=binary, id1=f"FRF {rn}/{ref[0]}", id2=id2, id3="", id4="", id5="",
        func_type=func_type, ver_num=version, load_case_id=0, rsp_ent_name="NONE",
        rsp_node=rn, rsp_dir=rd, ref_ent_name="NONE", ref_node=ref[0], ref_dir=ref[1],
        ord_data_type=6 if func_type == 4 else 4, num_pts=len(x), abscissa_spacing=spacing,
        abscissa_min=float(x[0]), abscissa_inc=float(x[1] - x[0]), z_axis_value=0.0,
        abscissa_spec_data_type=18, abscissa_len_unit_exp=0, abscissa_force_unit_exp=0,
        abscissa_temp_unit_exp=0, abscissa_axis_units_lab="Hz",
        ordinate_spec_data_type=num_type, ordinate_len_unit_exp=1,
        ordinate_force_unit_exp=0, ordinate_temp_unit_exp=0, ordinate_axis_units_lab=label,
        orddenom_spec_data_type=13, orddenom_len_unit_exp=0, orddenom_force_unit_exp=1,
        orddenom_temp_unit_exp=0, orddenom_axis_units_lab=den_label,
        z_axis_spec_data_type=0, z_axis_len_unit_exp=0, z_axis_force_unit_exp=0,
        z_axis_temp_unit_exp=0, z_axis_axis_units_lab="", data=data, x=np.asarray(x))


def _geometry_sets(length=1.0):
    """164 (length factor ``length``), 18 (node 3's rotated system), 15 (nodes in the
    file's length unit)."""
    c, s = np.cos(ANGLE), np.sin(ANGLE)
    o = [0.6 * length, 0.0, 0.0]
    return [pyuff.prepare_164(units_code=9, units_description="test", temp_mode=2,
                              length=length, force=1.0, temp=1.0, temp_offset=273.15),
            pyuff.prepare_18(cs_num=[3], cs_type=[0], ref_cs_num=[0], color=[1], method=[1],
                             cs_name=["rotated"], ref_o=[o],
                             x_point=[[o[0] + c * length, s * length, 0.0]],
                             xz_point=[[o[0], 0.0, length]]),
            pyuff.prepare_15(node_nums=[1, 2, 3], def_cs=[0, 0, 0], disp_cs=[0, 0, 3],
                             color=[1, 1, 1], x=[0.0, 0.3 * length, 0.6 * length],
                             y=[0.0, 0.0, 0.0], z=[0.0, 0.0, 0.0])]


def _write(path, sets):
    pyuff.UFF(str(path)).write_sets(sets, mode="add")
    return path


@pytest.fixture(scope="module")
def measured_uff(tmp_path_factory):
    """The model's FRFs in g/N, node 3 in its rotated system, the last one binary 58b."""
    H = accelerance(F) * READS[:, None]
    sets = _geometry_sets() + [_58(i, H[i] / G, binary=int(i == 2)) for i in range(3)]
    return _write(tmp_path_factory.mktemp("measured") / "chain.uff", sets)


def _cli(*args):
    return subprocess.run([sys.executable, "-c", "from hammerlab.cli import main; main()",
                           *args], capture_output=True, text=True)


def _mac(a, b):
    return abs(np.vdot(a, b)) ** 2 / (np.vdot(a, a).real * np.vdot(b, b).real)


def test_identify_measured_uff_recovers_the_closed_form_modes(measured_uff, tmp_path):
    out = tmp_path / "id"
    p = _cli("identify", str(measured_uff), "--format", "json", "--out", str(out))
    assert p.returncode == 0, p.stderr
    rows = json.loads(p.stdout)
    fn, zeta, phi = closed_form_modes()
    assert len(rows) == 3, rows
    for r, f0, z0 in zip(rows, fn, zeta):
        assert abs(r["frequency_hz"] - f0) <= max(3 * r["frequency_hz_std"], 0.005 * f0), r
        assert abs(r["damping_ratio"] - z0) <= max(3 * r["damping_ratio_std"], 0.005 * z0), r
        assert not r["doubtful"]
    with open(out / "shapes.csv", newline="") as fh:
        shapes = list(csv.DictReader(fh))
    for k in range(3):
        mine = [s for s in shapes if int(s["mode"]) == k + 1]
        assert [s["dof"] for s in mine] == ["1+X", "2+X", "3+X"]
        psi = np.array([float(s["real"]) + 1j * float(s["imag"]) for s in mine])
        assert _mac(psi, READS * phi[:, k]) > 0.99
        # the rotation matters: without it the third component would be off by cos(50 deg)
        assert _mac(psi, phi[:, k]) < _mac(psi, READS * phi[:, k])
    with open(out / "synthesis.csv", newline="") as fh:
        assert all(float(r["correlation"]) > 0.999 for r in csv.DictReader(fh))
    assert (out / "stabilization.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "the std is the fit's only" in p.stderr


def test_noisy_set_with_coherence_is_within_its_std(tmp_path):
    """FRFs with the noise of 10 averages at coherence 0.98 (complex Gaussian, the H1
    variance ``(1 - g2) / (n g2) |H|^2``), the coherence in 58 type 6 and ``10 averages``
    in ID line 2: the fit is weighted by it and each mode lies within 3 of its std."""
    rng = np.random.default_rng(7)
    g2, n = 0.98, 10
    H = accelerance(F) * READS[:, None]
    sd = np.sqrt((1 - g2) / (n * g2)) * np.abs(H)
    noisy = H + sd * (rng.standard_normal(H.shape) + 1j * rng.standard_normal(H.shape)) \
        / np.sqrt(2)
    sets = _geometry_sets()
    for i in range(3):
        sets += [_58(i, noisy[i] / G, id2="impact, 10 averages"),
                 _58(i, np.full(F.size, g2), func_type=6, label="", den_label="")]
    path = _write(tmp_path / "noisy.uff", sets)
    p = _cli("identify", str(path), "--format", "json", "--out", str(tmp_path / "id"),
             "--band", "20Hz,280Hz")
    assert p.returncode == 0, p.stderr
    rows = json.loads(p.stdout)
    fn, zeta, _ = closed_form_modes()
    assert len(rows) == 3, rows
    for r, f0, z0 in zip(rows, fn, zeta):
        assert 0 < r["frequency_hz_std"] < 0.01 * f0
        assert abs(r["frequency_hz"] - f0) <= 3 * r["frequency_hz_std"], r
        assert abs(r["damping_ratio"] - z0) <= 3 * r["damping_ratio_std"], r
    assert "fit's only" not in p.stderr


def test_select_picks_the_modes_of_a_measured_file(measured_uff, tmp_path):
    fn, _, _ = closed_form_modes()
    p = _cli("identify", str(measured_uff), "--format", "json", "--out", str(tmp_path / "s"),
             "--select", f"{fn[1]:.2f}Hz")
    assert p.returncode == 0, p.stderr
    rows = json.loads(p.stdout)
    assert len(rows) == 1 and rows[0]["selection"] == "manual"
    assert abs(rows[0]["frequency_hz"] - fn[1]) < 0.005 * fn[1]


def test_units_of_the_file_and_of_the_labels(tmp_path):
    """A 164 in mm with blank labels, mobility in (m/s)/N, receptance in mm/N: all read
    as the same accelerance; node positions come back in m."""
    from hammerlab.measured.uff import read_uff
    H = accelerance(F) * READS[:, None]
    w = 2 * np.pi * F
    with np.errstate(divide="ignore", invalid="ignore"):
        mob = np.where(w > 0, H / (1j * w), 0)
        rec = np.where(w > 0, -H / w ** 2, 0)
    sets = _geometry_sets(length=1000.0) + [
        _58(0, H[0] * 1000.0, label="", den_label=""),          # (mm/s^2)/N via the 164
        _58(1, mob[1], num_type=11, label="m/s"),                 # mobility
        _58(2, rec[2] * 1000.0, num_type=8, label="mm/N", den_label="")]  # receptance
    got = read_uff(_write(tmp_path / "units.uff", sets))
    ok = F > 0
    np.testing.assert_allclose(got.pooled.H1[:, ok], H[:, ok], rtol=1e-9)
    np.testing.assert_allclose(got.nodes[2], [0.3, 0, 0], atol=1e-12)
    c3 = got.channels[2]
    # dataset 18 holds its points to six significant digits (E13.5)
    np.testing.assert_allclose(c3.vector, [np.cos(ANGLE), np.sin(ANGLE), 0], atol=2e-5)
    np.testing.assert_allclose(c3.position_m, [0.6, 0, 0], atol=1e-12)


def test_csv_and_npz_sets_read_like_the_uff(tmp_path):
    from hammerlab.measured import read_measured
    from hammerlab.measured.geometry import load_measured_geometry
    H = accelerance(F) * READS[:, None]
    c, s = np.cos(ANGLE), np.sin(ANGLE)
    geo = tmp_path / "g.yaml"
    geo.write_text('name: chain\nnodes:\n  - {node: 1, at: "[0, 0, 0] m"}\n'
                   '  - {node: 2, at: "[300, 0, 0] mm"}\n'
                   f'  - {{node: 3, at: "[0.6, 0, 0] m",\n'
                   f'     frame: [[{c}, {s}, 0], [{-s}, {c}, 0], [0, 0, 1]]}}\n')
    g = load_measured_geometry(geo)
    path = tmp_path / "frf.csv"
    with open(path, "w", newline="") as fh:
        wr = csv.writer(fh)
        wr.writerow(["frequency [Hz]"] + [f"{i + 1}+X/1+X {p} [g/N]" for i in range(3)
                                          for p in ("re", "im")])
        for k, f in enumerate(F):
            wr.writerow([f] + [v for i in range(3) for v in (H[i, k].real / G,
                                                             H[i, k].imag / G)])
    a = read_measured(path, g)
    np.testing.assert_allclose(a.pooled.H1, H, rtol=1e-12)
    np.testing.assert_allclose(a.channels[2].vector, [c, s, 0], atol=1e-12)
    np.testing.assert_allclose(a.channels[1].position_m, [0.3, 0, 0])
    npz = tmp_path / "frf.npz"
    np.savez(npz, frequency_hz=F, H=H, response=np.array(["1+X", "2+X", "3+X"]),
             reference=np.array(["1+X"] * 3), unit="(m/s^2)/N")
    b = read_measured(npz, g)
    np.testing.assert_allclose(b.pooled.H1, H)


def test_measured_modes_against_the_stage_model(tmp_path):
    """FRFs of the servo stage's modes (modal superposition written out here from its
    mass-normalised shapes, not hammerlab's FRF code) at survey-geometry nodes placed on
    the coarse and fine bodies by a measured geometry: `--config stage.servo` pairs every
    identified mode with its model mode, MAC > 0.99, and the rigid-body fit of each shape
    gets the model mode's body and motion."""
    import yaml

    from hammerlab.configio import resolve_config, shipped
    from hammerlab.structure.config import load_stage
    from hammerlab.structure.modal import modes as solve
    from hammerlab.structure.model import assemble
    from hammerlab import units
    stage = load_stage(resolve_config("stage.servo", "stage"))
    m = solve(assemble(stage))
    names = [b.name for b in stage.bodies]
    pts = [p for p in yaml.safe_load(shipped("geometry", "geometry").read_text())["points"]
           if p["body"] in ("coarse", "fine")][:8]
    nodes = []          # (node, body, position at pose zero m)
    for k, p in enumerate(pts):
        nodes.append((k + 1, p["body"], units.parse(p["at"], "length")))

    def row(body, at, d):
        i = names.index(body)
        q = m.shapes[6 * i:6 * i + 6]
        r = at + stage.offset_m(body) - stage.reference_m(body)
        return d @ q[:3] + d @ np.cross(q[3:].T, r).T

    f = np.linspace(0.0, 800.0, 1601)
    w = 2 * np.pi * f
    wr, zr = 2 * np.pi * m.frequency_hz, m.damping_ratio
    ref = row(nodes[0][1], nodes[0][2], np.array([0, 0, 1.0]))
    sets = [pyuff.prepare_15(node_nums=[n for n, _, _ in nodes], def_cs=[0] * len(nodes),
                             disp_cs=[0] * len(nodes), color=[1] * len(nodes),
                             x=[float(a[0]) for _, _, a in nodes],
                             y=[float(a[1]) for _, _, a in nodes],
                             z=[float(a[2]) for _, _, a in nodes])]
    for n, body, at in nodes:
        for code in (1, 2, 3):
            phi = row(body, at, np.eye(3)[code - 1])
            H = np.sum(-(w[None, :] ** 2) * (phi * ref)[:, None]
                       / (wr[:, None] ** 2 - w[None, :] ** 2
                          + 2j * (zr * wr)[:, None] * w[None, :]), axis=0)
            sets.append(_58(0, H, x=f, label="m/s^2", rsp=(n, code), ref=(1, 3)))
    path = _write(tmp_path / "stage.uff", sets)
    geo = tmp_path / "stage.geometry.yaml"
    geo.write_text("name: stage nodes\nnodes:\n" + "".join(
        f"  - {{node: {n}, body: {b}}}\n" for n, b, _ in nodes))
    p = _cli("identify", str(path), "--format", "json", "--out", str(tmp_path / "id"),
             "--config", "stage.servo", "--geometry", str(geo), "--band", "350Hz,700Hz")
    assert p.returncode == 0, p.stderr
    rows = json.loads(p.stdout)
    inside = [j for j, fm in enumerate(m.frequency_hz) if 350 * 1.05 < fm < 700 * 0.95]
    assert len(rows) == len(inside) == 3, rows
    with open(tmp_path / "id" / "mac.csv", newline="") as fh:
        mac = {(int(r["mode"]), int(r["model_mode"])): float(r["mac"])
               for r in csv.DictReader(fh)}
    for i, (r, j) in enumerate(zip(rows, inside)):
        assert r["model_mode"] == j + 1, r
        assert abs(r["frequency_hz"] - m.frequency_hz[j]) < 0.005 * m.frequency_hz[j]
        assert mac[(i + 1, j + 1)] > 0.99
        # the same body and motion (the shares differ: base and air foot are not measured,
        # their fitted motion is 0)
        assert _words(r["shape_label"]) == _words(m.labels[j].text()), r


def _words(label):
    import re
    return re.sub(r"\d+ %", "", label).split()


def _bad(tmp_path, name, sets):
    return _write(tmp_path / name, _geometry_sets() + sets)


def test_bad_files_give_one_line_and_exit_2(tmp_path):
    H = accelerance(F)
    uneven = np.concatenate([F[:600], F[600:] + 0.01 * np.arange(F.size - 600)])
    cases = {
        "unit.uff": ([_58(0, H[0], label="furlong")], "dataset 4 (58, 1+X / 1+X)",
                     "unknown unit"),
        "ref.uff": ([_58(0, H[0], ref=(0, 0))], "dataset 4 (58, 1+X / 0S)",
                    "missing reference"),
        "uneven.uff": ([_58(0, H[0], spacing=0, x=uneven)], "dataset 4 (58, 1+X / 1+X)",
                       "non-uniform"),
        "mixed.uff": ([_58(0, H[0]), _58(1, H[1, :-1], x=F[:-1])],
                      "dataset 5 (58, 2+X / 1+X)", "mixed frequency axes"),
    }
    for name, (sets, record, words) in cases.items():
        path = _bad(tmp_path, name, sets)
        p = _cli("identify", str(path), "--out", str(tmp_path / (name + "_id")))
        assert p.returncode == 2, (name, p.stderr)
        lines = p.stderr.strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in p.stderr, p.stderr
        assert str(path) in lines[0] and record in lines[0] and words in lines[0], lines[0]
    text = tmp_path / "notes.uff"
    text.write_text("frequency response of the plate, measured on Monday\n1 2 3\n")
    p = _cli("identify", str(text))
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1
    assert str(text) in p.stderr and "Traceback" not in p.stderr


def test_own_uff_export_identifies_like_its_hdf5(tmp_path):
    """`hammerlab run test3`, its HDF5 identified, and its UFF export identified with the
    test's exponential window: the same modes within the HDF5 identification's std."""
    run = _cli("run", "test3", "--out", str(tmp_path / "t3"))
    assert run.returncode == 0, run.stderr
    h5 = next((tmp_path / "t3").rglob("*.h5"))
    uff = tmp_path / "t3.uff"
    assert _cli("export", str(h5), "--uff", str(uff)).returncode == 0
    a = _cli("identify", str(h5), "--format", "json", "--out", str(tmp_path / "a"))
    b = _cli("identify", str(uff), "--format", "json", "--out", str(tmp_path / "b"),
             "--exp-window", "0.5s", "--band", "20Hz,1100Hz")
    assert a.returncode == 0 and b.returncode == 0, (a.stderr, b.stderr)
    ra, rb = json.loads(a.stdout), json.loads(b.stdout)
    assert ra, a.stdout
    for r in ra:
        if r["doubtful"]:
            continue
        near = min(rb, key=lambda x: abs(x["frequency_hz"] - r["frequency_hz"]))
        tol = 3 * max(r["frequency_hz_std"], near["frequency_hz_std"]) + 1e-6
        assert abs(near["frequency_hz"] - r["frequency_hz"]) <= tol, (r, near)
    # with every run in the file (versions 1..n beside the average 0), the runs are read
    # as runs: the same run count and the same std as the HDF5's identification
    runs = tmp_path / "t3runs.uff"
    assert _cli("export", str(h5), "--uff", str(runs), "--runs").returncode == 0
    c = _cli("identify", str(runs), "--format", "json", "--out", str(tmp_path / "c"),
             "--exp-window", "0.5s", "--band", "20Hz,1100Hz")
    assert c.returncode == 0, c.stderr
    rc = json.loads(c.stdout)
    assert len(rc) == len(ra)
    for r, q in zip(ra, rc):
        assert q["n_runs"] == r["n_runs"] > 1
        assert abs(q["frequency_hz"] - r["frequency_hz"]) <= 3 * r["frequency_hz_std"] + 1e-6
        assert q["frequency_hz_std"] == pytest.approx(r["frequency_hz_std"], rel=0.1)


def test_a_file_without_164_is_si_and_says_so(tmp_path):
    from hammerlab.measured.uff import read_uff
    H = accelerance(F)
    path = _write(tmp_path / "no164.uff", [_58(i, H[i], label="", den_label="")
                                           for i in range(3)])
    got = read_uff(path)
    np.testing.assert_allclose(got.pooled.H1, H, rtol=1e-10)     # ASCII 58: 12 digits
    assert any("no dataset 164" in n for n in got.notes)
    assert any("no node dataset" in n for n in got.notes)


def test_shipped_example_gives_its_scripts_modes():
    """examples/measured/chain_frf.uff (written by pyuff from its script's closed-form
    model) identified in process: the modes its script computes, within 0.1 %."""
    import importlib.util
    from pathlib import Path

    from hammerlab.measured import read_measured
    from hammerlab.measured.identify import identify_measured
    folder = Path(__file__).resolve().parents[1] / "examples" / "measured"
    spec = importlib.util.spec_from_file_location("make_example", folder / "make_example.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    frfs = read_measured(folder / "chain_frf.uff")
    assert (folder / "chain_frf.uff").stat().st_size < 500_000
    found = identify_measured(frfs, method="polymax", band_hz=(1.0, 190.0), max_order=40)
    fn, zeta, _ = script.modes()
    got = [(r["frequency_hz"], r["damping_ratio"]) for r in found.rows]
    assert len(got) == len(fn) == 3
    for (f, z), f0, z0 in zip(got, fn, zeta):
        assert abs(f / f0 - 1) < 1e-3 and abs(z / z0 - 1) < 1e-3


def _time58(node, direction, version, y, *, fs, kind, label):
    t = np.arange(y.size) / fs
    return pyuff.prepare_58(
        binary=0, id1=f"time {node}", id2=f"hit {version}", id3="", id4="", id5="",
        func_type=1, ver_num=version, load_case_id=0, rsp_ent_name="NONE", rsp_node=node,
        rsp_dir=direction, ref_ent_name="NONE", ref_node=0, ref_dir=0, ord_data_type=4,
        num_pts=y.size, abscissa_spacing=1, abscissa_min=0.0, abscissa_inc=1.0 / fs,
        z_axis_value=0.0, abscissa_spec_data_type=17, abscissa_len_unit_exp=0,
        abscissa_force_unit_exp=0, abscissa_temp_unit_exp=0, abscissa_axis_units_lab="s",
        ordinate_spec_data_type=kind, ordinate_len_unit_exp=0, ordinate_force_unit_exp=0,
        ordinate_temp_unit_exp=0, ordinate_axis_units_lab=label, orddenom_spec_data_type=0,
        orddenom_len_unit_exp=0, orddenom_force_unit_exp=0, orddenom_temp_unit_exp=0,
        orddenom_axis_units_lab="", z_axis_spec_data_type=0, z_axis_len_unit_exp=0,
        z_axis_force_unit_exp=0, z_axis_temp_unit_exp=0, z_axis_axis_units_lab="",
        data=y, x=t)


def test_measured_hammer_hits_through_the_virtual_tests_processing(tmp_path):
    """Time records (58 type 1) of hits on the closed-form chain: a half-sine force (N),
    the responses in g, small noise, one hit with a rebound. The double hit is rejected,
    the shipped windows and H1 give the FRFs, and `hammerlab identify` finds the
    closed-form modes within 3 std or 0.5 % (the exponential window removed)."""
    fs, n = 1024.0, 4096
    t = np.arange(n) / fs
    rng = np.random.default_rng(3)
    f = np.fft.rfftfreq(n, 1 / fs)
    Hf = accelerance(f) * READS[:, None]

    def pulse(t0, width, amp):
        x = np.where((t >= t0) & (t <= t0 + width), np.sin(np.pi * (t - t0) / width), 0.0)
        return amp * x

    sets = _geometry_sets()
    for hit in range(1, 9):
        force = pulse(0.010, 0.004, 80.0 + 10 * rng.standard_normal())
        if hit == 4:
            force = force + pulse(0.030, 0.004, 0.3 * force.max())   # a rebound
        resp = np.fft.irfft(Hf * np.fft.rfft(force)[None, :], n)
        resp += 1e-3 * np.std(resp, axis=1, keepdims=True) * rng.standard_normal(resp.shape)
        sets.append(_time58(1, 1, hit, force, fs=fs, kind=13, label="N"))
        for k in range(3):
            sets.append(_time58(k + 1, 1, hit, resp[k] / G, fs=fs, kind=12, label="g"))
    path = _write(tmp_path / "hits.uff", sets)
    p = _cli("identify", str(path), "--format", "json", "--out", str(tmp_path / "id"),
             "--band", "20Hz,400Hz")
    assert p.returncode == 0, p.stderr
    assert "8 hits: 7 accepted, 1 double hit rejected" in p.stderr
    rows = json.loads(p.stdout)
    fn, zeta, _ = closed_form_modes()
    assert len(rows) == 3, rows
    for r, f0, z0 in zip(rows, fn, zeta):
        assert abs(r["frequency_hz"] - f0) <= max(3 * r["frequency_hz_std"], 0.005 * f0), r
        assert abs(r["damping_ratio"] - z0) <= max(3 * r["damping_ratio_std"], 0.005 * z0), r


def test_npz_hits_and_a_hit_without_force(tmp_path):
    """A NumPy set of hits (responses in m/s^2) gives the closed-form modes in process; a
    universal file of responses without a force record is refused naming the hit."""
    from hammerlab.measured import read_measured
    from hammerlab.measured.identify import identify_measured
    fs, n = 1024.0, 4096
    t = np.arange(n) / fs
    f = np.fft.rfftfreq(n, 1 / fs)
    force = np.array([a * np.where(t <= 0.004, np.sin(np.pi * t / 0.004), 0.0)
                      for a in (70.0, 90.0, 80.0)])
    resp = np.fft.irfft((accelerance(f))[None] * np.fft.rfft(force)[:, None, :], n)
    path = tmp_path / "hits.npz"
    np.savez(path, sample_rate_hz=fs, force_n=force, response=resp,
             response_unit="m/s^2", force_dof="1+X", response_dofs=["1+X", "2+X", "3+X"])
    frfs = read_measured(path)
    assert frfs.exp_window_tau_s == pytest.approx(0.5)
    found = identify_measured(frfs, method="polymax", band_hz=(20.0, 400.0), max_order=40,
                              exp_window_tau_s=frfs.exp_window_tau_s)
    fn, _, _ = closed_form_modes()
    assert [round(r["frequency_hz"], 2) for r in found.rows] == [round(x, 2) for x in fn]
    bad = _write(tmp_path / "noforce.uff", _geometry_sets() + [
        _time58(2, 1, 1, resp[0, 1], fs=fs, kind=12, label="m/s^2")])
    p = _cli("identify", str(bad))
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1
    assert str(bad) in p.stderr and "version 1" in p.stderr and "no force" in p.stderr
