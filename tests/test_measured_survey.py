"""A measured impact survey (a roving hammer on many DOFs, several fixed accelerometers)
through real CLI processes: the grid of references and responses read, an incomplete
grid refused; the shipped example examples/measured/stage_survey.uff (pyuff, from the
stage model's FRFs, as an export looks) identified to the model's modes, correlated with
the stage model, and compared with the virtual survey on one page in headless chromium;
and the virtual survey's own survey.uff identified to the survey's modes."""

from __future__ import annotations

import csv
import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from browser import browser, open_page  # noqa: F401 - the fixture
from test_report_browser import assert_reviewable

pyuff = pytest.importorskip("pyuff")

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "measured" / "stage_survey.uff"


def _cli(*args):
    return subprocess.run([sys.executable, "-c", "from hammerlab.cli import main; main()",
                           *map(str, args)], capture_output=True, text=True)


def _rows(path):
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _script():
    spec = importlib.util.spec_from_file_location(
        "make_stage_survey", EXAMPLE.with_name("make_stage_survey.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _stage_modes():
    """The elastic modes of configs/stage.yaml up to 1100 Hz: (mode numbers 1-based,
    frequency Hz, damping ratio), solved here from the stage config."""
    from hammerlab.configio import resolve_config
    from hammerlab.structure.config import load_stage
    from hammerlab.structure.modal import modes
    from hammerlab.structure.model import assemble
    m = modes(assemble(load_stage(resolve_config("stage", "stage"))))
    keep = np.flatnonzero(~np.asarray(m.rigid) & (m.frequency_hz <= 1100.0))
    return keep + 1, np.asarray(m.frequency_hz)[keep], np.asarray(m.damping_ratio)[keep]


# ---- the grid, on a small file


def _frf58(rsp, ref, values, *, func_type=4):
    """A dataset 58 of accelerance (m/s^2)/N between DOFs (node, direction code)."""
    return pyuff.prepare_58(
        binary=0, id1="FRF", id2="grid", id3="", id4="", id5="", func_type=func_type,
        ver_num=0, load_case_id=0, rsp_ent_name="R", rsp_node=rsp[0], rsp_dir=rsp[1],
        ref_ent_name="H", ref_node=ref[0], ref_dir=ref[1], ord_data_type=6,
        num_pts=values.size, abscissa_spacing=1, abscissa_min=0.0, abscissa_inc=1.0,
        z_axis_value=0.0, abscissa_spec_data_type=18, abscissa_len_unit_exp=0,
        abscissa_force_unit_exp=0, abscissa_temp_unit_exp=0, abscissa_axis_units_lab="Hz",
        ordinate_spec_data_type=12, ordinate_len_unit_exp=1, ordinate_force_unit_exp=0,
        ordinate_temp_unit_exp=0, ordinate_axis_units_lab="m/s^2",
        orddenom_spec_data_type=13, orddenom_len_unit_exp=0, orddenom_force_unit_exp=1,
        orddenom_temp_unit_exp=0, orddenom_axis_units_lab="N", z_axis_spec_data_type=0,
        z_axis_len_unit_exp=0, z_axis_force_unit_exp=0, z_axis_temp_unit_exp=0,
        z_axis_axis_units_lab="", data=np.asarray(values, complex),
        x=np.arange(values.size, dtype=float))


RESPONSES = [(1, 3), (2, 2)]
HITS = [(1, 3), (3, 1), (4, -3)]


def _grid_values(r, h, n=16):
    """A value per (response, hit) pair that tells the pair apart."""
    return (10 * r + h + 1) * (1 + 0.01j * np.arange(n))


def _write_grid(path, skip=None):
    sets = [_frf58(RESPONSES[r], HITS[h], _grid_values(r, h))
            for r in range(len(RESPONSES)) for h in range(len(HITS)) if (r, h) != skip]
    pyuff.UFF(str(path)).write_sets(sets, mode="add")
    return path


def test_a_grid_reads_as_hit_dofs_by_fixed_accelerometers(tmp_path):
    """Three hammer DOFs by two fixed accelerometers: read as 3 channels (the hit DOFs,
    by reciprocity) x 2 references (the accelerometers) x lines, each FRF in its place;
    two shakers by three responses stay responses x references."""
    from hammerlab.measured.uff import read_uff
    got = read_uff(_write_grid(tmp_path / "grid.uff"))
    assert got.roving_hammer
    assert [(d.node, d.direction) for d in got.channels] == HITS
    assert [(d.node, d.direction) for d in got.references] == RESPONSES
    assert got.pooled.H1.shape == (3, 2, 16)
    for r in range(2):
        for h in range(3):
            np.testing.assert_allclose(got.pooled.H1[h, r], _grid_values(r, h), rtol=1e-10)
    # the other way round: fewer references than responses, the responses are channels
    sets = [_frf58(HITS[h], RESPONSES[r], _grid_values(r, h))
            for r in range(2) for h in range(3)]
    path = tmp_path / "shakers.uff"
    pyuff.UFF(str(path)).write_sets(sets, mode="add")
    got = read_uff(path)
    assert not got.roving_hammer and got.pooled.H1.shape == (3, 2, 16)
    np.testing.assert_allclose(got.pooled.H1[2, 1], _grid_values(1, 2), rtol=1e-10)


def test_an_incomplete_grid_is_refused_naming_the_missing_pair(tmp_path):
    path = _write_grid(tmp_path / "holes.uff", skip=(1, 2))
    p = _cli("identify", path, "--out", tmp_path / "id")
    assert p.returncode == 2
    lines = [x for x in p.stderr.splitlines() if x.strip()]
    assert len(lines) == 1 and "Traceback" not in p.stderr, p.stderr
    assert str(path) in lines[0] and "2+Y / 4-Z" in lines[0], lines[0]


# ---- the shipped example


def test_the_example_is_the_scripts_and_not_hammerlabs(tmp_path):
    """stage_survey.uff is what make_stage_survey.py writes (the same FRFs and coherence
    read back), pyuff wrote it (dataset 151), it holds the export's ingredients (164 in
    mm, 2411 nodes, 2420 rotated frames, two fixed accelerometers, 58b coherence), and it
    stays small."""
    from hammerlab.measured.uff import read_uff
    assert EXAMPLE.stat().st_size < 1.5e6
    sets = pyuff.UFF(str(EXAMPLE)).read_sets()
    types = {s["type"] for s in sets}
    assert {151, 164, 2411, 2420, 82, 58} <= types
    head = next(s for s in sets if s["type"] == 151)
    assert head["program"].strip() == "pyuff" and "hammerlab" not in head["program"]
    assert next(s for s in sets if s["type"] == 164)["length"] == 1000.0
    assert any(int(s["func_type"]) == 6 for s in sets if s["type"] == 58)
    got = read_uff(EXAMPLE)
    assert len(got.references) == 2 and got.roving_hammer and 12 <= len(got.channels) <= 20
    assert len({c.node for c in got.channels}) == 10
    turned = [c for c in got.channels
              if not np.allclose(c.vector, np.sign(c.direction)
                                 * np.eye(3)[abs(c.direction) - 1])]
    assert turned                    # DOFs along rotated local axes
    assert got.pooled.coherence is not None and got.pooled.n_averages == 5
    again = read_uff(_script().write(tmp_path / "again.uff")[0])
    np.testing.assert_array_equal(again.pooled.H1, got.pooled.H1)
    np.testing.assert_array_equal(again.pooled.coherence, got.pooled.coherence)


def test_identify_the_example_gives_the_models_modes(tmp_path):
    """`hammerlab identify stage_survey.uff`: each mode the identification trusts (not
    doubtful) within 3 of its std of a distinct model mode it was made of, a doubtful one
    (two modes within each other's half-power band) within 0.1 %; at least 12 of the
    14 elastic model modes up to 1100 Hz found; weighted by the file's coherence."""
    p = _cli("identify", EXAMPLE, "--format", "json", "--out", tmp_path / "id")
    assert p.returncode == 0, p.stderr
    rows = json.loads(p.stdout)
    _, fm, zm = _stage_modes()
    used = set()
    for r in rows:
        j = int(np.argmin(np.abs(fm - r["frequency_hz"])))
        assert j not in used, r
        used.add(j)
        err = abs(r["frequency_hz"] - fm[j])
        assert r["frequency_hz_std"] > 0
        if r["doubtful"]:
            assert err <= 1e-3 * fm[j], (r, fm[j])
        else:
            assert err <= 3 * r["frequency_hz_std"], (r, fm[j])
            assert abs(r["damping_ratio"] - zm[j]) <= 0.05 * zm[j], (r, zm[j])
    assert len(fm) == 14 and len(used) >= 12, rows
    assert "fit's only" not in p.stderr and "note" not in p.stderr, p.stderr
    syn = _rows(tmp_path / "id" / "synthesis.csv")
    assert len(syn) == 12 * 2 and {x["reference"] for x in syn} == {"201+Z", "401+X"}
    assert all(float(x["correlation"]) > 0.99 for x in syn)


def test_correlate_the_example_with_the_stage(tmp_path):
    """`hammerlab correlate stage_survey.uff stage`: paired by MAC over the 12 hammer DOFs
    (placed at the stage's survey points by their positions, no geometry file), every
    pair the model mode of nearest frequency, MAC > 0.9, and for the modes the
    identification trusts the frequency difference within 3 std; `identify --config
    stage` gives each mode the same model partner."""
    p = _cli("correlate", EXAMPLE, "stage", "--format", "json", "--out", tmp_path / "c")
    assert p.returncode == 0, p.stderr
    got = json.loads(p.stdout)
    assert got["paired_by"] == "MAC" and len(got["shared_dofs"]) == 12
    numbers, fm, _ = _stage_modes()
    pairs = [r for r in got["rows"] if r["mode_a"] is not None and r["mode_b"] is not None]
    assert len(pairs) >= 12
    partner = {}
    for r in pairs:
        j = int(np.argmin(np.abs(fm - r["frequency_a_hz"])))
        assert r["mode_b"] == numbers[j], r
        assert r["mac"] > 0.9, r
        if not r["doubtful_a"]:
            assert r["n_std"] <= 3, r
        partner[round(r["frequency_a_hz"], 6)] = r["mode_b"]
    assert {x["table_row"] for x in got["modal_table"]}
    p = _cli("identify", EXAMPLE, "--config", "stage", "--format", "json", "--out",
             tmp_path / "i")
    assert p.returncode == 0, p.stderr
    rows = json.loads(p.stdout)
    assert "placed at points of" in p.stderr
    for r in rows:
        assert r["model_mode"] == partner[round(r["frequency_hz"], 6)], r
        assert r["shape_label"], r
    mac = _rows(tmp_path / "i" / "mac.csv")
    best = {}
    for x in mac:
        best[x["mode"]] = max(best.get(x["mode"], 0.0), float(x["mac"]))
    assert sum(v > 0.9 for v in best.values()) >= 12


# ---- against the virtual survey


@pytest.fixture(scope="module")
def survey(tmp_path_factory):
    """`hammerlab run survey` (the shipped survey, its default runs and hits)."""
    tmp = tmp_path_factory.mktemp("survey")
    r = _cli("run", "survey", "--no-plots", "--out", tmp / "results")
    assert r.returncode == 0, r.stderr
    return tmp / "results" / "survey"


def test_the_surveys_own_uff_identifies_to_its_modes(survey, tmp_path):
    """The virtual survey's survey.uff (36 hammer DOFs by 2 fixed accelerometers) read
    as a measured grid and identified with the survey's window and band: the survey's
    modes, each within 3 of its std; with ``--config stage`` (the nodes at the survey's
    points, no geometry file) each mode's model partner is the survey's and its shape's
    rigid-body label names the survey's body and motion."""
    p = _cli("identify", survey / "survey.uff", "--format", "json", "--out", tmp_path / "i",
             "--exp-window", "0.5s", "--band", "20Hz,1100Hz", "--config", "stage")
    assert p.returncode == 0, p.stderr
    rows = json.loads(p.stdout)
    want = _rows(survey / "modes.csv")
    assert want and len(rows) == len(want)
    for s, r in zip(want, rows):
        std = float(s["frequency_hz_std"])
        assert abs(r["frequency_hz"] - float(s["frequency_hz"])) <= 3 * std, (s, r)
        assert abs(r["damping_ratio"] - float(s["damping_ratio"])) \
            <= 3 * float(s["damping_ratio_std"]), (s, r)
    assert "72 FRFs" in p.stderr          # 36 hammer DOFs x 2 accelerometers
    assert "19 of the 19 nodes placed" in p.stderr

    def body_motion(label):
        return label.split(" (body")[0], label.split(": ")[1].rsplit(" ", 2)[0]
    for s, r in zip(want, rows):
        assert str(r["model_mode"]) == s["model_mode"], (s, r)
        assert body_motion(r["shape_label"]) == body_motion(s["label"]), (s, r)


def test_compare_the_example_with_the_virtual_survey(browser, survey, tmp_path):  # noqa: F811
    """`hammerlab compare stage_survey.uff survey.h5`: the example's modes paired with
    the survey's by MAC over the 12 shared hammer DOFs, the pairs' MAC > 0.9 and their
    differences (the survey's sensor and block masses) within 1 %; the page has a row per
    pair and the 24 shared FRFs (12 hammer DOFs x the same 2 accelerometers) overlaid,
    each image loaded, in headless chromium."""
    out = tmp_path / "page"
    r = _cli("compare", EXAMPLE, survey / "survey.h5", "--out", out)
    assert r.returncode == 0, r.stderr
    rows = _rows(out / "compare.csv")
    pairs = [x for x in rows if x["mode A [-]"] and x["mode B [-]"]]
    assert len(pairs) >= 10
    for x in pairs:
        assert x["paired by"] == "MAC" and x["shared DOFs [-]"] == "12"
        assert float(x["MAC [1]"]) > 0.9, x
        assert abs(float(x["A - B [%]"])) < 1.0, x
    figures = sorted(out.glob("frf_*.png"))
    assert len(figures) == 24
    page, errors, failed = open_page(browser, out / "compare.html")
    assert_reviewable(page, errors, failed)
    n_rows = page.evaluate("""() => { const h = Array.from(document.querySelectorAll('h2'))
        .find(x => x.textContent.includes('against'));
        let n = h.nextElementSibling;
        while (n && n.tagName !== 'DIV') n = n.nextElementSibling;
        return n.querySelectorAll('tr').length - 1; }""")
    assert n_rows == len(pairs)
    shown = page.evaluate("() => Array.from(document.images).filter(i => "
                          "i.src.includes('frf_')).length")
    assert shown == 24


def test_frfs_overlaid_by_reciprocity():
    """A roving hammer's FRFs (hit DOF as output, accelerometer as reference) and a
    test's (accelerometer as output, hammer as reference) at the same two DOFs are one
    pair to overlay, H_ij = H_ji; the other source's own indices are kept, and a DOF read
    along the opposite direction flips the sign."""
    from types import SimpleNamespace

    from hammerlab.correlation.files import frf_pairs
    from hammerlab.correlation.source import FRFSet
    f = np.arange(4.0)
    hit = ([0.1, 0.2, 0.3], [0, 0, -1])
    acc = ([0.0, 0.0, 0.5], [0, 0, 1])
    other = ([0.9, 0.0, 0.0], [1, 0, 0])
    survey = FRFSet(f, np.ones((1, 1, 4)), ("h",), ("a",), [hit[0]], [hit[1]], [acc[0]],
                    [acc[1]])
    test = FRFSet(f, np.ones((2, 1, 4)), ("x", "a2"), ("h2",), [other[0], acc[0]],
                  [other[1], acc[1]], [hit[0]], [[0, 0, 1]])
    got = frf_pairs([SimpleNamespace(frf=survey), SimpleNamespace(frf=test)])
    assert got == [("h", "a", [(0, 0, 0, 1.0), (1, 1, 0, -1.0)])]
