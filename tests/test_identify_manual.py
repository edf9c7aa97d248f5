"""The user's pick (`hammerlab identify --select / --poles`, `identification.manual`): the
picked modes replace the automatic selection, against the stored model's own modes, and
are recorded in the rows, in identification.h5 and on the stabilization diagram."""

from __future__ import annotations

import hashlib
import json
import re
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from hammerlab.export.hdf5 import read_result, write_result
from hammerlab.virtual_test.chain import run_test
from hammerlab.virtual_test.config import load_test

DOC = Path(__file__).resolve().parents[1] / "docs" / "hdf5-layout.md"
#: a picked mode lies this close to its model mode (test3 on the servo stage: the 861 Hz
#: mode, weak on the one channel, is placed 0.56 Hz off with an ML std of 0.46 Hz)
PICK_HZ = 1.0
#: and its damping ratio within this share of the model's
PICK_DAMPING_REL = 0.10
#: --poles from nearby starts and --select reach the same optimum: far below a line (0.5 Hz)
#: and the ML standard deviations (0.08 and 0.46 Hz)
SAME_HZ = 0.01
SAME_DAMPING = 1e-4
#: the picks: 416.7 Hz and 861 Hz, two modes of the model on columns of the diagram
SELECT = "416.7Hz,861Hz"
PICKED_HZ = (416.7, 861.0)
#: no pole of a stable column reaches 35 Hz (the nearest column is the 51 Hz mode's)
FAR = "35Hz"


@pytest.fixture(scope="module")
def stored(tmp_path_factory):
    res = run_test(load_test("test3", {"acquisition.runs": 2, "acquisition.hits_per_run": 10,
                                       "stage": "stage.servo"}))
    path = write_result(res, tmp_path_factory.mktemp("pick") / "test3" / "test3.h5")
    return path, read_result(path).model["modes"]


def _cli(*args):
    return subprocess.run([sys.executable, "-c", "from hammerlab.cli import main; main()",
                           *args], capture_output=True, text=True)


def _identify(path, out, *args):
    p = _cli("identify", str(path), "--format", "json", "--out", str(out), *args)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


def _sha(path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def auto(stored, tmp_path_factory):
    path, _ = stored
    return _identify(path, tmp_path_factory.mktemp("auto") / "id")


@pytest.fixture(scope="module")
def selected(stored, tmp_path_factory):
    path, _ = stored
    before = _sha(path)
    out = tmp_path_factory.mktemp("select") / "id"
    rows = _identify(path, out, "--select", SELECT)
    return rows, out, before


@pytest.fixture(scope="module")
def from_poles(stored, tmp_path_factory):
    path, _ = stored
    folder = tmp_path_factory.mktemp("poles")
    csv = folder / "poles.csv"
    # starts off the modes (and out of frequency order): the ML must find them
    csv.write_text("frequency_hz,damping_ratio\n860.0,0.012\n417.5,0.015\n")
    out = folder / "id"
    return _identify(path, out, "--poles", str(csv)), out


def test_select_returns_exactly_the_picked_modes(stored, selected):
    _, modes = stored
    rows, _, _ = selected
    fm, zm = np.asarray(modes["frequency_hz"]), np.asarray(modes["damping_ratio"])
    assert len(rows) == len(PICKED_HZ)
    nearest = []
    for r, pick in zip(rows, PICKED_HZ):
        assert r["selection"] == "manual"
        j = int(np.argmin(np.abs(fm - r["frequency_hz"])))
        nearest.append(j)
        assert j == int(np.argmin(np.abs(fm - pick)))      # the mode the user pointed at
        assert abs(r["frequency_hz"] - fm[j]) < PICK_HZ
        assert abs(r["damping_ratio"] - zm[j]) < PICK_DAMPING_REL * zm[j]
        assert r["model_mode"] == j + 1 and r["n_runs"] == 2
    assert len(set(nearest)) == 2


def _dropped_column(auto_out, auto_rows) -> float:
    """A column of the stored diagram that the automatic selection does not report: the
    frequency (to 0.5 %) that the most poles of a column (class f or better) of the top 10
    orders share, at least 20 Hz from every automatic mode and from the band's edges."""
    with h5py.File(auto_out / "identification.h5") as f:
        d = f["identification/diagram"]
        fz, st, order = (d[k][()] for k in ("pole_frequency_hz", "pole_stability",
                                           "pole_order"))
    top = (order > order.max() - 10) & (st >= 1) & (fz > 40.0) & (fz < 1080.0)
    found = np.array([r["frequency_hz"] for r in auto_rows])
    top &= np.min(np.abs(fz[:, None] - found[None, :]), axis=1) > 20.0
    bins = np.round(np.log(fz[top]) / 0.005)
    values, counts = np.unique(bins, return_counts=True)
    assert counts.size and counts.max() >= 3, "no column the automatic selection drops"
    return round(float(np.median(fz[top][bins == values[np.argmax(counts)]])), 1)


def test_a_pick_the_automatic_selection_drops_is_kept(stored, auto, tmp_path_factory,
                                                      tmp_path):
    """The user's pick wins even on a column the automatic selection does not report (no
    model mode need be there)."""
    path, _ = stored
    auto_out = tmp_path_factory.mktemp("auto_again") / "id"
    auto_rows = _identify(path, auto_out)
    assert all(r["selection"] == "auto" for r in auto)
    hz = _dropped_column(auto_out, auto_rows)
    assert not any(abs(r["frequency_hz"] - hz) < 5.0 for r in auto)
    rows = _identify(path, tmp_path / "id", "--select", f"416.7Hz,{hz}Hz")
    assert [r["selection"] for r in rows] == ["manual", "manual"]
    # the picked column's mode stays, within its own half-power half-width of the pick
    # (a broad column's pole is refined: 575 Hz picked, 562 Hz at zeta 0.047)
    kept = [r for r in rows if abs(r["frequency_hz"] - hz)
            <= max(5.0, r["damping_ratio"] * r["frequency_hz"])]
    assert len(kept) == 1 and 0 < kept[0]["damping_ratio"] < 0.5, \
        (hz, [(r["frequency_hz"], r["damping_ratio"]) for r in rows])
    # and nothing the automatic selection keeps comes back unasked
    assert len(auto) > len(rows)


def test_poles_file_gives_the_select_modes(selected, from_poles):
    rows, _, _ = selected
    prows, out = from_poles
    assert [r["selection"] for r in prows] == ["manual", "manual"]
    for a, b in zip(rows, prows):
        assert abs(a["frequency_hz"] - b["frequency_hz"]) < SAME_HZ
        assert abs(a["damping_ratio"] - b["damping_ratio"]) < SAME_DAMPING
    header = (out / "modes.csv").read_text().splitlines()[0].split(",")
    assert header[-2:] == ["method", "selection"]


def test_identification_h5_records_the_pick(stored, selected, from_poles):
    path, _ = stored
    rows, out, before = selected
    assert _sha(path) == before                      # the input is only read
    with h5py.File(out / "identification.h5") as f:
        assert f.attrs["format"] == "hammerlab-identification/1"
        assert f.attrs["source_file"].endswith("test3.h5")
        g = f["identification"]
        assert g.attrs["selection"] == "manual" and g.attrs["poles_file"] == ""
        np.testing.assert_allclose(g.attrs["pick_hz"], PICKED_HZ)
        p = g["picks"]
        assert p["frequency_hz"].attrs["unit"] == "Hz"
        np.testing.assert_allclose(p["frequency_hz"][()], PICKED_HZ)
        idx = p["pole_index"][()]
        assert np.all(idx >= 0) and np.all(p["refined"][()])
        # the poles picked are the diagram's, within reach of the frequencies asked
        f_pole = g["diagram/pole_frequency_hz"][()][idx]
        np.testing.assert_allclose(p["pole_frequency_hz"][()], f_pole)
        assert np.all(np.abs(f_pole - np.array(PICKED_HZ)) < 0.02 * np.array(PICKED_HZ))
        assert g["diagram/modes/frequency_hz"].shape == (2,)
        np.testing.assert_allclose(g["modes/frequency_hz"][()],
                                   [r["frequency_hz"] for r in rows])
        table = g["table"][()]
        assert [s.decode() for s in table["selection"]] == ["manual", "manual"]
    _, pout = from_poles
    with h5py.File(pout / "identification.h5") as f:
        g = f["identification"]
        assert g.attrs["selection"] == "manual"
        assert g.attrs["poles_file"].endswith("poles.csv")
        np.testing.assert_allclose(g.attrs["pick_hz"], [417.5, 860.0])   # modes' order
        assert list(g["picks/pole_index"][()]) == [-1, -1]


def test_automatic_run_records_selection_auto(auto, stored, tmp_path):
    path, _ = stored
    out = tmp_path / "id"
    _identify(path, out)
    with h5py.File(out / "identification.h5") as f:
        g = f["identification"]
        assert g.attrs["selection"] == "auto" and "picks" not in g and "pick_hz" not in g.attrs
        assert g["diagram/modes/frequency_hz"].shape == (len(auto),)


def test_stabilization_diagram_marks_the_picks(selected):
    from matplotlib.figure import Figure
    from hammerlab.export.hdf5.identification import read_identification_file
    from hammerlab.export.stabilization_plot import draw_stabilization
    _, out, _ = selected
    d = read_identification_file(out / "identification.h5").identification.diagram
    assert d.selection == "manual"
    ax = Figure().add_subplot(1, 1, 1)
    draw_stabilization(ax, d)
    labels = ax.get_legend_handles_labels()[1]
    assert "user's pick (2)" in labels and "pole picked" in labels
    assert "picked mode" in labels and "selected mode" not in labels
    assert (out / "stabilization.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def _bad_csv(folder: Path, name: str, text: str) -> str:
    p = folder / name
    p.write_text(text)
    return str(p)


@pytest.mark.parametrize("case", ["select-abc", "select-bare", "select-far", "missing-column",
                                  "not-a-number", "out-of-band", "missing-file"])
def test_bad_pick_is_one_line_exit_2(stored, tmp_path, case):
    path, _ = stored
    args, key, value = {
        "select-abc": (["--select", "abc"], "--select", "abc"),
        "select-bare": (["--select", "416.7"], "--select", "416.7"),
        "select-far": (["--select", f"416.7Hz,{FAR}"], "--select", FAR),
        "missing-column": (["--poles", _bad_csv(tmp_path, "a.csv",
                                                "frequency_hz,damping\n416.7,0.0167\n")],
                           "a.csv: line 1 (header)", "damping_ratio"),
        "not-a-number": (["--poles", _bad_csv(tmp_path, "b.csv",
                                              "frequency_hz,damping_ratio\n416.7,abc\n")],
                         "b.csv: line 2, damping_ratio", "abc"),
        "out-of-band": (["--poles", _bad_csv(tmp_path, "c.csv", "frequency_hz,damping_ratio\n"
                                             "416.7,0.0167\n5000,0.01\n")],
                        "c.csv: line 3, frequency_hz", "5000"),
        "missing-file": (["--poles", str(tmp_path / "nope.csv")], "--poles", "nope.csv"),
    }[case]
    out = tmp_path / "id"
    p = _cli("identify", str(path), "--out", str(out), *args)
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in p.stderr
    assert key in lines[0] and value in lines[0]
    assert p.stdout == "" and not out.exists()        # nothing written, no folder left


# ----------------------------------------------------------------------------- the rules
def test_pick_rule_prefers_a_stable_column_at_the_highest_order():
    from hammerlab.identification.classes import FREQUENCY, NEW, VECTOR
    from hammerlab.identification.manual import PickError, pick_poles
    from hammerlab.identification.polymax import modal_to_pole
    # a stable column at 100.4 Hz (orders 2-5), a new pole nearer to the pick (100.05 Hz),
    # an f-stable pole at 100.2 Hz (order 5), and a column at 300 Hz
    order = np.array([2, 3, 4, 5, 5, 5, 4, 5])
    fn = np.array([100.5, 100.45, 100.4, 100.35, 100.05, 100.2, 300.0, 300.1])
    code = np.array([NEW, VECTOR, VECTOR, VECTOR, NEW, FREQUENCY, VECTOR, VECTOR])
    lam = modal_to_pole(fn, np.full(fn.size, 0.01))
    picks = pick_poles([300.0, 100.0], order, lam, code, (20.0, 1000.0), 0.5)
    assert list(picks.pole_index) == [3, 7]          # increasing frequency
    assert list(picks.frequency_hz) == [100.0, 300.0] and list(picks.order) == [1, 0]
    with pytest.raises(PickError) as exc:            # 1 % of 200 Hz: 2 Hz; 3 lines: 1.5 Hz
        pick_poles([100.0, 200.0], order, lam, code, (20.0, 1000.0), 0.5)
    assert exc.value.index == 1 and exc.value.value == 200.0
    with pytest.raises(PickError) as exc:            # both reach the 100.35 Hz pole
        pick_poles([100.0, 100.3], order, lam, code, (20.0, 1000.0), 0.5)
    assert exc.value.index == 1 and "same pole" in str(exc.value)


def test_poles_csv_reads_the_display_headers_and_comments(tmp_path):
    from hammerlab.cli.picks import read_poles_csv
    p = tmp_path / "poles.csv"
    p.write_text("# my picks\nfrequency [Hz],note,damping [%]\n416.7,x,1.67\n\n861.2,y,1.4\n")
    f, z, lines = read_poles_csv(p, (20.0, 1100.0), 0.5)
    np.testing.assert_allclose(f, [416.7, 861.2])
    np.testing.assert_allclose(z, [0.0167, 0.014])
    assert lines == (3, 5)


# ----------------------------------------------------------------------------- the document
def test_identification_file_and_its_layout_document_agree(selected):
    _, out, _ = selected
    text = DOC.read_text()
    test_part, rest = text.split("\n## The survey file")
    mine = rest.split("\n## The identification file")[1]
    documented = {p for p in re.findall(r"`(/[^`\s]*)`", mine)      # not the prose's
                  if "..." not in p and not p.startswith("/sections/")}  # references
    as_section = set(re.findall(r"`(/sections/<test>/identification[^`\s]*)`", test_part))
    written = set()
    with h5py.File(out / "identification.h5") as f:
        written |= {"/"} | {f"/@{a}" for a in f.attrs}

        def visit(name, obj):
            name = re.sub(r"/run_\d\d(?=/|@|$)", "/run_NN", "/" + name)
            written.add(name)
            written.update(f"{name}@{a}" for a in obj.attrs
                           if not isinstance(obj, h5py.Dataset))
        f.visititems(visit)
    undocumented = {w for w in written - documented
                    if w.replace("/identification", "/sections/<test>/identification", 1)
                    not in as_section}
    assert sorted(undocumented) == [], "written but not documented"
    assert sorted(documented - written) == [], "documented but not written"
    cols = re.search(r"^- columns of `/identification/table`:(.*?)(?=\n- |\n\n|\Z)", mine,
                     re.S | re.M).group(1).split("(")[0]
    with h5py.File(out / "identification.h5") as f:
        assert re.findall(r"`([^`]+)`", cols) == list(f["identification/table"].dtype.names)
