"""The modal survey: geometry, observability, the survey's chain, rigid fits and
labels, MAC and pairing, a close mode pair separated by shape, the outputs (modes.csv,
PNGs, survey.h5 and its layout document, survey.uff read by pyuff), the roving
accelerometer's consistency table, the CLI, and the report's animation in a browser.

The end-to-end cases run on a small structure written here (one block on a six-axis mount
whose x and y modes are 1/8 of their half-power bandwidth apart), so that the file stays
fast; the shipped stage's full survey figures are `bench/bench_survey.py`'s.
"""

from __future__ import annotations

import json
import re
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

from browser import browser, open_page, page_checks  # noqa: F401 - the fixture
from hammerlab.cli import cli
from hammerlab.comparison.table import load_table, match, shape_agrees
from hammerlab.configio import load_yaml
from hammerlab.structure.config import DIRECTIONS, load_stage
from hammerlab.structure.modal import modes as solve_modes
from hammerlab.structure.model import assemble
from hammerlab.survey import load_survey, run_survey
from hammerlab.survey.acquisition import build_set, measure, survey_sets
from hammerlab.survey.acquisition import tested_stage as stage_as_tested
from hammerlab.survey.geometry import (OBSERVABLE_MIN, dof_rows, load_geometry, observability,
                                       stage_with_geometry)
from hammerlab.survey.shapes import (mac_matrix, measured_labels, pair_modes, rigid_fit,
                                     visible_modes)
from hammerlab.units import parse
from hammerlab.virtual_test.chain import expected_h1

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "hdf5-layout.md"
STAGES = ("stage", "stage.revised", "stage.calibrated")
SURFACE_TOL_M = 0.5e-3          # a point lies on a part's surface within half a millimetre
PAIR_TOL_HZ = 0.1               # a fifth of the pair's 0.5 Hz separation
DAMPING_TOL = 0.10              # relative, the issue's
MAC_MIN = 0.95                  # the issue's
AUTOMAC_MAX = 0.2               # the issue's
EXACT = 1e-9                    # relative: the same numbers by another path
NOISE_FREE_H1 = 1e-3            # relative: noise-free H1 against the exact chain (ADC, window)

BLOCK_STAGE = """\
name: block on a six-axis mount
source: hammerlab tests
geometry: geometry.yaml
motors: servo
pose: {x: 0 mm}
pose_axes:
  x: {direction: +X, bodies: [block], travel: "[-10, 10] mm"}
bodies:
  - name: block
    label: block (body 1)
    parts:
      - {name: box, shape: box, size: "[300, 300, 100] mm", center: "[0, 0, 50] mm",
         density: 2700 kg/m^3}
points: {}
bearings: {}
joints:
  mount:
    role: structural
    between: [ground, block]
    at: "[0, 0, 50] mm"
    stiffness: {x: 9.6 N/um, y: 9.697 N/um, z: 38 N/um}
    rotational_stiffness: {rx: 3.3e5 N m/rad, ry: 5.0e5 N m/rad, rz: 7.5e5 N m/rad}
    damping_ratio: 0.02
"""
BLOCK_GEOMETRY = """\
name: block corners
points:
  - {name: c1, body: block, at: "[-150, -150, 100] mm", normal: +Z, hits: [-Z, +X, +Y]}
  - {name: c2, body: block, at: "[150, -150, 100] mm", normal: +Z, hits: [-Z, -X]}
  - {name: c3, body: block, at: "[150, 150, 100] mm", normal: +Z, hits: [-Z, -X, -Y]}
  - {name: c4, body: block, at: "[-150, 150, 100] mm", normal: +Z, hits: [-Z]}
  - {name: c5, body: block, at: "[150, 0, 20] mm", normal: +X, hits: [-X]}
trace_lines:
  - {label: top, points: [c1, c2, c3, c4, c1]}
  - {label: side, points: [c2, c5, c3]}
"""
BLOCK_SURVEY = """\
extends: survey
name: {name}
description: "a block on a six-axis mount: x and y modes 1/8 of their half-power bandwidth apart"
stage: stage.yaml
acquisition: {{runs: 2, hits_per_run: 3, max_hits_per_run: 20, bandwidth: 800 Hz}}
processing: {{min_frequency: 50 Hz, max_frequency: 350 Hz}}
survey:
  {method}
  references:
{refs}
  workers: 1
"""
HAMMER_REFS = "    - {point: c1, direction: +X}\n    - {point: c3, direction: +Y}"
SHAKER_REFS = "    - {point: c1, direction: -X}\n    - {point: c3, direction: -Y}"


@pytest.fixture(scope="module")
def block_dir(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("block")
    (d / "stage.yaml").write_text(BLOCK_STAGE)
    (d / "geometry.yaml").write_text(BLOCK_GEOMETRY)
    (d / "pair.yaml").write_text(BLOCK_SURVEY.format(name="pair", method="method: roving_hammer",
                                                     refs=HAMMER_REFS))
    (d / "pair_acc.yaml").write_text(BLOCK_SURVEY.format(
        name="pair_acc", method="method: roving_accelerometer\n  sensors_per_set: 2\n"
                                "  triaxial_mass: 20 g", refs=SHAKER_REFS))
    return d


@pytest.fixture(scope="module")
def pair(block_dir):
    return run_survey(load_survey(block_dir / "pair.yaml"))


@pytest.fixture(scope="module")
def pair_acc(block_dir):
    return run_survey(load_survey(block_dir / "pair_acc.yaml"))


@pytest.fixture(scope="module")
def pair_outputs(pair, tmp_path_factory):
    from hammerlab.cli.survey import write_survey_outputs
    folder = tmp_path_factory.mktemp("pair_out")
    return folder, write_survey_outputs(pair, folder)


@pytest.fixture(scope="module")
def pair_acc_h5(pair_acc, tmp_path_factory):
    from hammerlab.export.hdf5.survey import write_survey
    return write_survey(pair_acc, tmp_path_factory.mktemp("pair_acc") / "pair_acc.h5")


# ----------------------------------------------------------------------------- geometry
def _parts(stage_name: str):
    """Each body's parts as the stage config writes them: (body, shape, centre m, size m
    or (radius, length) m), read from the YAML, not from the model."""
    from hammerlab.configio import shipped
    data = load_yaml(shipped("stage", stage_name))
    if "bodies" not in data:
        data = load_yaml(shipped("stage", data["extends"].removesuffix(".yaml")))
    out = []
    for b in data["bodies"]:
        for p in b["parts"]:
            c = np.asarray(parse(p["center"], "length"), float)
            if p["shape"] == "box":
                out.append((b["name"], "box", c, np.asarray(parse(p["size"], "length"))))
            else:
                out.append((b["name"], "cylinder", c,
                            (parse(p["diameter"], "length") / 2, parse(p["length"], "length"))))
    return out


def _faces(part, x):
    """Outward normals (signed axis names) of the faces of ``part`` that ``x`` lies on."""
    _, shape, c, dims = part
    d = x - c
    out = []
    if shape == "box":
        half = dims / 2
        if np.any(np.abs(d) > half + SURFACE_TOL_M):
            return out
        for i, ax in enumerate("XYZ"):
            if abs(abs(d[i]) - half[i]) <= SURFACE_TOL_M:
                out.append(("+" if d[i] > 0 else "-") + ax)
        return out
    radius, length = dims
    r = np.hypot(d[0], d[1])
    if r > radius + SURFACE_TOL_M or abs(d[2]) > length / 2 + SURFACE_TOL_M:
        return out
    if abs(r - radius) <= SURFACE_TOL_M:
        k = int(np.argmax(np.abs(d[:2])))
        if abs(d[1 - k]) <= SURFACE_TOL_M:               # radial along an axis
            out.append(("+" if d[k] > 0 else "-") + "XY"[k])
        else:
            out.append("radial")
    for s in (1, -1):
        if abs(d[2] - s * length / 2) <= SURFACE_TOL_M:
            out.append("+Z" if s > 0 else "-Z")
    return out


@pytest.mark.parametrize("stage_name", STAGES)
def test_geometry_points_lie_on_free_faces_of_their_bodies(stage_name):
    stage = load_stage(f"{ROOT}/configs/{stage_name}.yaml")
    geo = load_geometry(stage.geometry_path, stage)
    parts = _parts(stage_name)
    for p in geo.points:
        faces = [f for part in parts if part[0] == p.body for f in _faces(part, p.at_m)]
        assert faces, f"{p.name} is not on a surface of {p.body}"
        assert p.normal in faces, (p.name, p.normal, faces)
        for h in p.hits:                  # a hit pushes into a face: minus its outward normal
            opposite = ("-" if h[0] == "+" else "+") + h[1]
            assert opposite in faces or p.block_kg > 0, (p.name, h, faces)
        # no other body's part contains the point
        for part in parts:
            if part[0] != p.body and part[1] == "box":
                inside = np.all(np.abs(p.at_m - part[2]) < part[3] / 2 - SURFACE_TOL_M)
                assert not inside, (p.name, part[0])


def test_geometry_has_four_points_per_body_not_coplanar_and_observable():
    stage = load_stage()
    geo = load_geometry(stage.geometry_path, stage)
    s = stage_with_geometry(stage, geo)
    for b in stage.bodies:
        xyz = np.array([p.at_m for p in geo.on_body(b.name)])
        assert len(xyz) >= 4, b.name
        assert np.linalg.matrix_rank(xyz - xyz.mean(axis=0), tol=1e-6) == 3, b.name
    triaxial = [(p.name, np.array(DIRECTIONS[a], float)) for p in geo.points for a in p.frame]
    for o in observability(s, triaxial):
        assert o.observable and o.singular_values[-1] >= OBSERVABLE_MIN, o
    hammer = [(p.name, np.array(DIRECTIONS[h], float)) for p in geo.points for h in p.hits]
    obs = {o.body: o for o in observability(s, hammer)}
    assert all(obs[b].observable for b in ("base", "coarse", "fine"))
    # the air-foot's top is under the table and its bottom on the film: no hammer reaches z
    assert obs["air_foot"].rank == 5 and obs["air_foot"].unobserved == ("z",)


def test_observability_counts_a_missing_direction(block_dir):
    stage = load_stage(block_dir / "stage.yaml")
    geo = load_geometry(stage.geometry_path, stage)
    s = stage_with_geometry(stage, geo)
    dofs = [(p.name, np.array(DIRECTIONS[h], float)) for p in geo.points for h in p.hits]
    assert observability(s, dofs)[0].rank == 6
    no_y = [d for d in dofs if abs(d[1][1]) < 0.5]        # the only Y hits removed
    o = observability(s, no_y)[0]
    assert o.rank == 5 and o.unobserved == ("y",)


# ----------------------------------------------------------------------------- shapes
def _default_survey_model(name="survey_roving_accelerometer"):
    spec = load_survey(name)
    stage = stage_as_tested(spec, ())
    m = solve_modes(assemble(stage))
    dofs = [(p, np.array(DIRECTIONS[d], float)) for p, d in spec.outputs]
    return spec, stage, m, dofs


def test_rigid_fit_of_model_shapes_gives_back_their_motion_and_labels():
    _, stage, m, dofs = _default_survey_model()
    phi = dof_rows(stage, dofs) @ m.shapes                 # exact rigid shapes at the DOFs
    fit = rigid_fit(stage, dofs, phi)
    assert np.nanmax(fit.residual) < 1e-9
    for r in range(m.n_modes):                             # same motion, up to sign and scale
        q, ref = fit.q[:, r], m.shapes[:, r]
        c = (q @ ref) / (ref @ ref)
        assert np.allclose(q, c * ref, atol=1e-9 * np.abs(q).max())
    labels = measured_labels(m, fit.q)
    assert [lab.text() for lab in labels] == [lab.text() for lab in m.labels]


def test_fit_residual_points_at_the_body_with_a_wrong_point():
    _, stage, m, dofs = _default_survey_model()
    phi = dof_rows(stage, dofs) @ m.shapes[:, :18]
    k = next(i for i, (p, _) in enumerate(dofs) if stage.points[p].body == "coarse")
    bad = phi.copy()
    bad[k] += 0.3 * np.abs(phi).max(axis=0)               # one coarse-stage DOF off
    fit = rigid_fit(stage, dofs, bad)
    coarse = stage.body_index("coarse")
    others = [i for i in range(len(stage.bodies)) if i != coarse]
    assert np.all(fit.residual[coarse] > 0.01)
    assert np.nanmax(fit.residual[others]) < 1e-9


def test_mac_closed_form_and_scale_invariance():
    t = np.linspace(0, np.pi / 2, 7)
    a = np.array([[1.0], [0.0]])
    b = np.stack([np.cos(t), np.sin(t)])
    assert np.allclose(mac_matrix(a, b)[0], np.cos(t) ** 2)
    assert np.allclose(mac_matrix(a * (2 - 3j), b * 0.1j), mac_matrix(a, b))


def test_pairs_by_mac_and_frequency():
    rng = np.random.default_rng(1)
    model = np.linalg.qr(rng.normal(size=(30, 5)))[0]
    f_model = np.array([100.0, 101.0, 200.0, 300.0, 400.0])
    order = [2, 0, 1, 4]                                  # test modes: a permutation, one missed
    test = model[:, order] + 0.01 * rng.normal(size=(30, 4))
    f_test = f_model[order] * (1 + 0.002 * rng.normal(size=4))
    test[:, 3] = rng.normal(size=30)                     # a shape like none of the model's
    pairs = pair_modes(f_test, f_model, mac_matrix(test, model))
    assert pairs == [(0, 2), (1, 0), (2, 1)]             # 100 and 101 Hz told apart by shape


def test_a_mode_the_references_cannot_see_is_not_visible(block_dir):
    spec = load_survey(block_dir / "pair.yaml")
    stage = stage_as_tested(spec, ())
    m = solve_modes(assemble(stage))
    refs = dof_rows(stage, [(r.point, r.direction) for r in spec.references])
    hits = dof_rows(stage, [(p, np.array(DIRECTIONS[d], float)) for p, d in spec.outputs])
    vis = visible_modes(m, refs, hits, list(range(m.n_modes)))
    motion = {i: m.labels[i].motion for i in range(m.n_modes)}
    assert {"x", "y"} <= {motion[i] for i in vis}
    assert "z" not in {motion[i] for i in vis}           # x and y accelerometers: z unseen


# ----------------------------------------------------------------------------- acquisition
def test_one_system_for_all_excitations_is_each_excitations_own(block_dir):
    spec = load_survey(block_dir / "pair.yaml")
    groups, ms = survey_sets(spec)
    pts, mine = groups[0]
    full = build_set(spec, 0, pts, mine)
    s = 2j * np.pi * np.array([60.0, 100.3, 250.0]) + 3.0
    for k in (0, 4, len(mine) - 1):
        alone = build_set(spec, 0, pts, (mine[k],)).chains[0]
        a, b = full.chains[k].response_sys(s), alone.response_sys(s)
        assert np.max(np.abs(a - b)) <= EXACT * np.max(np.abs(b))


def test_noise_free_measurement_reads_the_exact_chain_and_keeps_no_records(block_dir):
    quiet = {"noise": {"force": "0 N", "response": "0 m/s^2"},
             "hammer": {"position_std": "0 mm", "double_hit_probability": 0,
                        "overload_probability": 0}}
    spec = load_survey(block_dir / "pair.yaml", quiet)
    groups, ms = survey_sets(spec)
    st = build_set(spec, 0, *groups[0])
    res = measure(spec, st.chains[1], st.measurements[1])
    est = res.runs[0]
    band = (est.frequency_hz >= 50) & (est.frequency_hz <= 350)
    want = expected_h1(st.chains[1], est.frequency_hz)
    err = np.abs(est.H1 - want)[:, band] / np.abs(want)[:, band].max(axis=1, keepdims=True)
    assert err.max() < NOISE_FREE_H1
    n = st.chains[1].daq.n_samples                        # spectra only: no time records
    for e in res.runs:
        assert all(np.shape(getattr(e, k))[-1] != n for k in ("H1", "Gyy", "Gfy", "Gff"))


def test_a_measurement_is_the_test_stages_on_its_own_stream(block_dir):
    """A survey measurement's spectra are, bit for bit, the records and estimates of the
    test pipeline's low-level parts composed here by hand (ranging hits, then each run's
    hits, `h1_h2` over the accepted ones) on the stream of the seed, the survey's name,
    the measurement's DOF and its set; its chain takes the survey's settings as they are
    (no test made up per measurement) and names the measurement in messages."""
    import zlib

    from hammerlab.frf.estimators import h1_h2
    from hammerlab.virtual_test.chain import windows
    from hammerlab.virtual_test.records import autorange, record_run
    spec = load_survey(block_dir / "pair.yaml", {"acquisition": {"runs": 2,
                                                                  "hits_per_run": 3}})
    groups, _ = survey_sets(spec)
    st = build_set(spec, 0, *groups[0])
    k = 2
    chain, mm = st.chains[k], st.measurements[k]
    assert chain.spec is spec.base and chain.name == f"{spec.name} {mm.excitation.dof_id}"
    got = measure(spec, chain, mm)
    key = f"{spec.name}|{mm.excitation.dof_id}|{mm.set_index}".encode()
    seeds = np.random.SeedSequence([spec.base.seed, zlib.crc32(key)]).spawn(3)
    rngs = [np.random.default_rng(s) for s in seeds]
    ranges = autorange(chain, rngs[0])
    assert got.ranges_v == ranges
    fs = chain.daq.sample_rate_hz
    wf, wr = windows(spec.base, chain.daq.n_samples, fs)
    for r in (1, 2):
        force, resp, rows = record_run(chain, r, rngs[r], ranges)
        want = h1_h2(force, resp, fs, wf, wr, bandwidth_hz=spec.base.acquisition.bandwidth_hz,
                     use=np.array([h.accepted for h in rows]))
        est = got.runs[r - 1]
        for name in ("H1", "H2", "coherence", "Gff", "Gyy", "Gfy"):
            assert np.array_equal(getattr(est, name), getattr(want, name)), name
        assert got.hits[r - 1] == tuple(rows)


# ----------------------------------------------------------------------------- the pair
def test_close_pair_separated_by_shape(pair):
    m = pair.modes
    x = next(i for i in range(m.n_modes) if m.labels[i].motion == "x")
    y = next(i for i in range(m.n_modes) if m.labels[i].motion == "y")
    gap = abs(m.frequency_hz[y] - m.frequency_hz[x])
    half_power = 2 * m.damping_ratio[x] * m.frequency_hz[x]
    assert gap < 0.2 * half_power                          # closer than its bandwidth
    rows = {r.model_mode: r for r in pair.rows if r.model_mode is not None}
    assert x + 1 in rows and y + 1 in rows
    for j, motion in ((x, "x"), (y, "y")):
        r = rows[j + 1]
        assert abs(r.frequency_hz - m.frequency_hz[j]) <= PAIR_TOL_HZ
        assert abs(r.damping_ratio / m.damping_ratio[j] - 1) <= DAMPING_TOL
        assert r.mac >= MAC_MIN
        assert r.motion == motion and r.label_agrees
    i, k = rows[x + 1].mode - 1, rows[y + 1].mode - 1
    assert pair.automac[i, k] <= AUTOMAC_MAX


def test_the_model_automac_is_the_result_s_and_the_file_writes_it(pair, pair_outputs):
    """The model's AutoMAC over its band modes at the measured DOFs is a field of the
    result (written, not computed, by the survey writer): ``|a^H b|^2 / (|a|^2 |b|^2)`` of
    the model shapes, 1 on the diagonal, symmetric."""
    a = np.asarray(pair.model_shapes)
    num = np.abs(np.conj(a).T @ a) ** 2
    norm = np.sum(np.abs(a) ** 2, axis=0)
    np.testing.assert_allclose(pair.model_automac, num / np.outer(norm, norm), rtol=1e-12,
                               atol=1e-14)
    np.testing.assert_allclose(np.diag(pair.model_automac), 1.0, rtol=1e-12)
    np.testing.assert_allclose(pair.model_automac, pair.model_automac.T, atol=1e-14)
    folder, _ = pair_outputs
    with h5py.File(folder / "pair.h5") as f:
        np.testing.assert_array_equal(f["survey/correlation/model_automac"][()],
                                      pair.model_automac)


def test_every_visible_mode_identified_on_the_block(pair):
    paired = {int(pair.model_band[j]): i for i, j in pair.pairs}
    for j in pair.visible:
        assert j in paired, f"visible model mode {j + 1} not identified"
        r = pair.rows[paired[j]]
        assert abs(r.frequency_hz - pair.modes.frequency_hz[j]) <= 0.5
        assert r.mac >= MAC_MIN
    off = pair.automac - np.diag(np.diag(pair.automac))
    assert off.max() <= AUTOMAC_MAX


def test_table_rows_come_from_the_measured_shapes(pair):
    """The one matcher: all model modes compete; a survey mode enters through its model
    partner with its measured frequency and its measured shape's label; a blend gets no
    row; a row's survey mode always has a measured shape that agrees with the row."""
    from hammerlab.comparison.matching import assign_rows
    table = load_table(pair.spec.base.table_path)
    measured, doubtful = {}, set()
    for r, lab in zip(pair.rows, pair.labels):
        if r.model_mode is None:
            continue
        if r.mpc < 0.9:
            doubtful.add(r.model_mode - 1)
        else:
            measured.setdefault(r.model_mode - 1, (r.frequency_hz, lab))
    want = assign_rows(table, pair.modes, measured=measured, doubtful=doubtful)
    for r, lab in zip(pair.rows, pair.labels):
        mt = want.match_for(r.model_mode - 1) if r.model_mode is not None else None
        if r.table_row is None:
            continue
        assert mt is not None and mt.table.row == r.table_row
        assert r.shape_agrees and shape_agrees(mt.table, lab)
    # no row is given twice
    given = [r.table_row for r in pair.rows if r.table_row is not None]
    assert len(given) == len(set(given))


# ----------------------------------------------------------------------------- outputs
def test_outputs_and_modes_csv(pair, pair_outputs):
    folder, files = pair_outputs
    names = {p.name for p in files}
    assert {"modes.csv", "mac.png", "automac.png", "shapes.png", "stabilization.png",
            "pair.h5", "pair.uff"} <= names
    for n in ("mac.png", "automac.png", "shapes.png", "stabilization.png"):
        assert (folder / n).read_bytes()[:4] == b"\x89PNG"
    import csv
    rows = list(csv.DictReader((folder / "modes.csv").open()))
    assert len(rows) == len(pair.rows)
    for got, want in zip(rows, pair.rows):
        assert float(got["frequency_hz"]) == pytest.approx(want.frequency_hz, rel=1e-9)
        assert got["label"] == want.label


def _written(path):
    out, cols = set(), {}
    meta = {"unit", "quantity", "sha256", "column_units", "nullable_columns",
            "integer_columns", "tristate_bool_columns"}
    with h5py.File(path) as f:
        out |= {"/"} | {f"/@{a}" for a in f.attrs}

        def visit(name, obj):
            n = re.sub(r"/run_\d\d(?=/|@|$)", "/run_NN", "/" + name)
            out.add(n)
            out.update(f"{n}@{a}" for a in obj.attrs
                       if not (isinstance(obj, h5py.Dataset) and a in meta))
            if isinstance(obj, h5py.Dataset) and obj.dtype.names:
                cols[n] = list(obj.dtype.names)
        f.visititems(visit)
    return out, cols


def _documented():
    text = DOC.read_text()
    head, survey = text.split("\n## The survey file")
    survey = survey.split("\n## The identification file")[0]    # identify's own file
    paths = {p for p in re.findall(r"`(/[^`\s]*)`", survey)}
    paths |= {p for p in re.findall(r"`(/[^`\s]*)`", head) if p.startswith("/model")}
    cols = {}
    for m in re.finditer(r"^- columns of `([^`]+)`:(.*?)(?=\n- |\n\n|\Z)", text, re.S | re.M):
        cols[m.group(1)] = re.findall(r"`([^`]+)`", m.group(2).split("(")[0])
    return paths, cols


def test_survey_file_and_its_layout_document_agree(pair_outputs, pair_acc_h5):
    folder, _ = pair_outputs
    w1, c1 = _written(folder / "pair.h5")
    w2, c2 = _written(pair_acc_h5)
    written = {p.replace("/survey/runs/run_NN", "/survey/runs/run_NN") for p in w1 | w2}
    documented, dcols = _documented()
    assert sorted(written - documented) == [], "written but not documented"
    assert sorted(documented - written) == [], "documented but not written"
    for name, cols in {**c1, **c2}.items():
        assert dcols.get(name) == cols, name


def test_survey_file_round_trip(pair, pair_outputs):
    from hammerlab.export.hdf5.survey import read_survey
    folder, _ = pair_outputs
    s = read_survey(folder / "pair.h5")
    sv = s.survey
    assert np.array_equal(sv["frf"]["H1"], pair.H1)
    assert np.array_equal(sv["shapes"]["measured"], pair.shapes)
    assert np.array_equal(sv["shapes"]["rigid_motion"], pair.rigid_q)
    assert np.array_equal(sv["correlation"]["mac"], pair.mac)
    assert [r["label"] for r in sv["modes"]] == [r.label for r in pair.rows]
    assert s.attrs["format"] == "hammerlab-survey/1"


def test_survey_uff_read_by_pyuff(pair, pair_outputs):
    pyuff = pytest.importorskip("pyuff")
    folder, _ = pair_outputs
    sets = pyuff.UFF(str(folder / "pair.uff")).read_sets()
    by = {}
    for d in sets:
        by.setdefault(d["type"], []).append(d)
    assert set(by) == {151, 164, 18, 15, 2420, 2411, 82, 55, 58}
    geo = pair.spec.geometry
    nodes = by[15][0]
    assert list(nodes["node_nums"]) == list(range(101, 101 + len(geo.points)))
    xyz = np.array([pair.stage.point_position_m(p.name) for p in geo.points])
    assert np.allclose(np.column_stack([nodes["x"], nodes["y"], nodes["z"]]), xyz, atol=1e-8)
    assert len(by[82]) == len(geo.trace_lines)
    # per pair: H1, H2, coherence, Gyy, Gfy, Gff (a test UFF's set)
    assert len(by[55]) == pair.n_modes and len(by[58]) == 6 * pair.H1.shape[0] * pair.H1.shape[1]
    m0 = by[55][0]
    f, z = pair.rows[0].frequency_hz, pair.rows[0].damping_ratio
    assert abs(m0["eig"]) == pytest.approx(2 * np.pi * f, rel=1e-4)
    assert -m0["eig"].real / abs(m0["eig"]) == pytest.approx(z, rel=1e-3)
    # c1's -Z hit is its local -z (normal +Z): component 3 of node 101, minus the shape
    k = pair.outputs.index(("c1", "-Z"))
    assert m0["r3"][0] == pytest.approx(-pair.shapes[k, 0], rel=1e-4, abs=1e-5)
    h1 = [d for d in by[58] if d["func_type"] == 4]
    first = h1[0]
    assert np.allclose(first["data"], pair.H1[0, 0], rtol=1e-10, atol=1e-14)
    assert (first["ref_node"], first["rsp_node"]) == (101, 101)   # hammer c1, sensor c1


def test_survey_uff_read_by_sdynpy(pair, pair_outputs, monkeypatch):
    """SDynPy (optional, `pip install sdynpy`) reads the nodes (2411) and their frames
    (2420: it skips 15 and 18), the shapes (55), FRFs and coherences (58) and trace lines
    (82): positions, local axes, frequencies and H1 as the survey has them."""
    monkeypatch.setenv("QT_QPA_PLATFORM", "offscreen")      # it imports Qt at import time
    sdpy = pytest.importorskip("sdynpy", reason="SDynPy is optional: pip install sdynpy")
    from sdynpy.core.sdynpy_data import NDDataArray
    from sdynpy.core.sdynpy_shape import ShapeArray
    folder, _ = pair_outputs
    unv = sdpy.fileio.unv.readunv(str(folder / "pair.uff"))
    geo = sdpy.Geometry.from_unv(unv)
    points = pair.spec.geometry.points
    nodes = np.arange(101, 101 + len(points))
    assert sorted(geo.node.id) == list(nodes)
    xyz = np.array([pair.stage.point_position_m(p.name) for p in points])
    assert np.allclose(geo.global_node_coordinate(nodes), xyz, rtol=1e-12, atol=1e-15)
    normals = np.array([DIRECTIONS[p.normal] for p in points], float)
    assert np.allclose(geo.global_deflection(sdpy.coordinate_array(nodes, 3)), normals)
    shapes = ShapeArray.from_unv(unv)
    assert shapes.shape == (pair.n_modes,)
    assert np.allclose(shapes.frequency, [r.frequency_hz for r in pair.rows], rtol=1e-4)
    assert np.allclose(shapes.damping, [r.damping_ratio for r in pair.rows], rtol=1e-3)
    # c1's -Z hit is its local -z (normal +Z): +3 at node 101 is minus the shape
    k = pair.outputs.index(("c1", "-Z"))
    got = shapes[0][sdpy.coordinate_array(np.array([101]), 3)]
    assert complex(np.ravel(got)[0]) == pytest.approx(-pair.shapes[k, 0], rel=1e-4, abs=1e-5)
    by = {type(d).__name__: d for d in NDDataArray.from_unv(unv)}
    n = pair.H1.shape[0] * pair.H1.shape[1]
    assert by["TransferFunctionArray"].shape == (2 * n,)       # H1 and H2
    assert by["CoherenceArray"].shape == (n,)
    h1 = [d for d in by["TransferFunctionArray"] if str(d.comment1).startswith("H1 ")]
    assert np.allclose([d.ordinate for d in h1], pair.H1.reshape(n, -1), rtol=1e-11, atol=0)
    assert len(unv[82]) == len(pair.spec.geometry.trace_lines)


def test_roving_accelerometer_reports_its_mass_loading(pair_acc):
    """Each set carries its own triaxials: the x mode's frequency over the sets spreads
    by what the added masses give (a rigid block's translation, f ~ 1/sqrt(m))."""
    m = pair_acc.modes
    x = next(i for i in range(m.n_modes) if m.labels[i].motion == "x")
    row = next(c for c in pair_acc.consistency if c.model_mode == x + 1)
    mass = pair_acc.stage.body("block").props.mass_kg + sum(
        a.mass_kg for a in pair_acc.stage.added_masses)
    tri = pair_acc.spec.triaxial_mass_kg
    f0 = m.frequency_hz[x]
    loads = [tri * len(s) for s in pair_acc.spec.sets]
    want = f0 * (np.sqrt(mass / (mass + min(loads))) - np.sqrt(mass / (mass + max(loads))))
    assert row.spread_hz == pytest.approx(want, rel=0.2)
    assert row.set_max_hz < f0                            # every set is heavier than bare
    assert row.spread_per_bandwidth == pytest.approx(row.spread_hz / (2 * 0.02 * f0), rel=1e-9)


# ----------------------------------------------------------------------------- CLI
def test_cli_json_lists_the_identified_modes(block_dir, tmp_path):
    res = CliRunner().invoke(cli, ["run", str(block_dir / "pair.yaml"), "--out",
                                   str(tmp_path), "--no-plots", "--format", "json"])
    assert res.exit_code == 0, res.output
    modes = json.loads(res.stdout)
    need = {"frequency_hz", "damping_ratio", "mpc", "body", "motion", "label", "model_mode",
            "mac", "table_row", "error_pct", "shape_agrees"}
    assert modes and all(need <= set(m) for m in modes)
    assert {m["motion"] for m in modes} >= {"x", "y"}
    assert (tmp_path / "pair" / "pair.h5").is_file()


def test_cli_errors_name_the_file_and_key(block_dir, tmp_path, capsys):
    from hammerlab.cli import main
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"extends: {block_dir / 'pair.yaml'}\nsurvey:\n  references:\n"
                   f"    - {{point: nowhere, direction: +X}}\n")
    for argv, words in (([str(bad)], ("bad.yaml", "survey.references[0].point", "nowhere")),
                        (["survey", "test3"], ("on its own",))):
        with pytest.raises(SystemExit) as exc:
            main(["run", *argv, "--out", str(tmp_path / "o")])
        err = capsys.readouterr().err
        assert exc.value.code == 2 and len(err.strip().splitlines()) == 1, err
        assert all(w in err for w in words), err


def test_inspect_lists_a_survey_file_with_units_and_refuses_a_damaged_one(pair_outputs,
                                                                          tmp_path, capsys):
    from hammerlab.cli import main
    folder, _ = pair_outputs
    h5 = folder / "pair.h5"
    with pytest.raises(SystemExit) as exc:
        main(["inspect", str(h5)])
    out = capsys.readouterr().out
    assert exc.value.code in (0, None), out
    with h5py.File(h5, "r") as f:
        n_dofs = len(f["survey/dofs"])
        n_lines = f["survey/frf/H1"].shape[-1]
    assert "hammerlab-survey/1" in out and f"{n_dofs} measured DOFs" in out
    h1 = next(line for line in out.splitlines() if line.strip().startswith("H1 "))
    assert "(m/s^2)/N" in h1 and str(n_lines) in h1
    bad = tmp_path / "bad.h5"
    data = bytearray(h5.read_bytes())
    data[len(data) // 2] ^= 0xFF                      # one flipped byte in the middle
    bad.write_bytes(bytes(data))
    with pytest.raises(SystemExit) as exc:
        main(["inspect", str(bad)])
    err = capsys.readouterr().err
    assert exc.value.code == 2 and len(err.strip().splitlines()) == 1 and "bad.h5" in err


# ----------------------------------------------------------------------------- report
@pytest.fixture(scope="module")
def survey_page(pair_outputs):
    folder, _ = pair_outputs
    res = CliRunner().invoke(cli, ["report", str(folder / "pair.h5"), "--out",
                                   str(folder / "rep")])
    assert res.exit_code == 0, res.output
    return folder / "rep" / "index.html"


COUNT_HEADERS = {"mode", "row", "runs", "model mode", "test mode", "measurement", "sensor set",
                 "hits", "accepted", "measured DOFs", "observed motions"}


def test_survey_report_animates_every_mode_in_a_browser(browser, survey_page, pair):  # noqa: F811
    page, errors, failed = open_page(browser, survey_page)
    c = page_checks(page)
    assert c["scrollWidth"] <= c["clientWidth"], "the page scrolls sideways at 1280 px"
    assert c["images"] and all(i["ok"] for i in c["images"])
    n = page.evaluate("document.querySelectorAll('svg.mode-animation[data-ready]').length")
    assert n == pair.n_modes
    sel = "document.querySelector('#anim-mode-1 polyline.deformed').getAttribute('points')"
    first = page.evaluate(sel)
    time.sleep(0.25)
    assert page.evaluate(sel) != first, "the animation does not move"
    assert not errors, errors
    assert not failed, failed
    cells = page.evaluate("""() => Array.from(document.querySelectorAll('table')).map(t =>
        Array.from(t.querySelectorAll('tr')).slice(1).map(r =>
            Array.from(r.querySelectorAll('td')).map(td => td.textContent.trim())))""")
    number = re.compile(r"^[-+]?\d+(\.\d+)?(e[-+]?\d+)?$")
    for heads, rows in zip(c["headers"], cells):
        for j, h in enumerate(heads):
            numeric = [r[j] for r in rows if j < len(r) and number.match(r[j])]
            if numeric and h not in COUNT_HEADERS:
                assert re.search(r"\[[^\]]+\]", h), f"column '{h}' holds numbers but no unit"
