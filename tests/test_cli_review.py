"""`hammerlab inspect`, `report` and `export` on a result file, and on bad files."""

from __future__ import annotations

import ast
import shutil
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

from hammerlab.cli import cli, main
from hammerlab.export.hdf5 import write_result
from hammerlab.virtual_test.chain import run_test
from hammerlab.virtual_test.config import load_test

ROOT = Path(__file__).resolve().parents[1]
SMALL = {"acquisition": {"runs": 2, "hits_per_run": 5}}
REPORT_MAY_IMPORT = {"h5py", "numpy", "matplotlib", "yaml", "html", "pathlib", "__future__", "os",
                     "shutil", "tempfile"}


@pytest.fixture(scope="module")
def h5file(tmp_path_factory):
    result = run_test(load_test("test3", overrides=SMALL))
    return write_result(result, tmp_path_factory.mktemp("review") / "test3.h5")


@pytest.fixture(scope="module")
def bad_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("bad")
    text = d / "notes.h5"
    text.write_text("these are not the records you are looking for\n")
    other = d / "other.h5"
    with h5py.File(other, "w") as f:
        f["data"] = np.arange(4.0)
        f.attrs["format"] = "someone-else/3"
    return {"missing": d / "missing.h5", "not-hdf5": text, "other-layout": other}


def test_inspect_shows_settings_and_tree_with_units(h5file):
    res = CliRunner().invoke(cli, ["inspect", str(h5file)])
    assert res.exit_code == 0, res.output
    out = res.output
    assert "hammerlab-impact/1" in out
    assert "y_slider_top:-Z" in out and "y_stator_top:+Z" in out
    assert "CA-YD-117" in out and "4096 Hz" in out and "bandwidth 1600 Hz" in out
    lines = out.splitlines()
    force = next(line for line in lines if line.strip().startswith("force "))
    assert "x 8192" in force and " N " in force
    h1 = next(line for line in lines if line.strip().startswith("H1 "))
    assert "(m/s^2)/N" in h1 and "complex128" in h1
    assert any("run_02" in line and "same layout" in line for line in lines)
    full = CliRunner().invoke(cli, ["inspect", "--all-runs", str(h5file)]).output
    assert full.count("window_force") == 2


def test_report_draws_pngs_and_a_page_from_the_file(h5file, tmp_path):
    out = tmp_path / "rev"
    res = CliRunner().invoke(cli, ["report", str(h5file), "--out", str(out)])
    assert res.exit_code == 0, res.output
    names = sorted(p.name for p in out.iterdir())
    assert names == ["force_hits.png", "frf_ch01.png", "h1_h2.png", "hit_records.png",
                     "hits.png", "index.html", "stabilization.png"]
    for png in out.glob("*.png"):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert png.stat().st_size > 20_000
    page = (out / "index.html").read_text()
    for name in ("force_hits.png", "frf_ch01.png", "hits.png"):
        assert f'src="{name}"' in page
    with h5py.File(h5file) as f:
        rows = f["sections/test3/comparison"][()]
    assert len(rows) > 0
    from hammerlab.export.formatting import decimals_for
    # one number of decimals per column: the most any row's run-to-run std supports
    d = max(decimals_for(float(r["peak_hz_std"])) for r in rows)
    dd = max(decimals_for(100 * float(r["damping_ratio_std"])) for r in rows)
    for r in rows:
        assert f"<td>{int(r['table_row'])}</td>" in page
        assert f"<td>{r['peak_hz_mean']:.{d}f}</td>" in page
        assert f"<td>{100 * r['damping_ratio_mean']:.{dd}f}</td>" in page


def test_report_module_reads_the_file_alone():
    """The report imports no model code: only the layout's own table codec and names
    (`hdf5.layout`: constants, no imports) of hammerlab."""
    tree = ast.parse((ROOT / "hammerlab" / "export" / "report.py").read_text())
    mods = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            mods |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                assert (node.level, node.module) in ((2, "outputs"), (2, "frf.checks"),
                                                     (2, "modal_metrics")) or (
                    node.level == 1 and node.module in ("hdf5.codec", "hdf5.reader",
                                                        "hdf5.layout", "frfplot", "formatting",
                                                        "stabilization_plot", "page_style",
                                                        "checks_html")), \
                    f"report imports hammerlab code beyond the HDF5 codec: {node.module}"
                continue
            mods.add(node.module.split(".")[0])
    assert mods <= REPORT_MAY_IMPORT
    # the checks it shows (plain arrays in) import no hammerlab code at all
    for rel in ("frf/checks.py", "export/checks_html.py"):
        t = ast.parse((ROOT / "hammerlab" / rel).read_text())
        assert not [n for n in ast.walk(t) if isinstance(n, ast.ImportFrom) and n.level], rel
    # the folder writer it uses imports no model code either
    outputs = ast.parse((ROOT / "hammerlab" / "outputs.py").read_text())
    assert {n.module for n in ast.walk(outputs) if isinstance(n, ast.ImportFrom) and n.level} \
        <= {"atomic", "errors", "limits"}


def test_export_writes_a_uff_pyuff_reads(h5file, tmp_path):
    pyuff = pytest.importorskip("pyuff")
    target = tmp_path / "test3.uff"
    res = CliRunner().invoke(cli, ["export", str(h5file), "--uff", str(target)])
    assert res.exit_code == 0, res.output
    types = list(pyuff.UFF(str(target)).get_set_types())
    # Testlab's order (151, 164, 18, 15), the same frames and nodes as 2420 and 2411 (what
    # SDynPy reads), 82, then modes; the run average's Gff and per channel H1, H2,
    # coherence, Gyy, Gfy (tests/test_export_uff.py checks the rest)
    assert types[:7] == [151, 164, 18, 15, 2420, 2411, 82] and 55 in types and \
        types.count(58) == 1 + 5


@pytest.mark.parametrize("command", [["inspect"], ["report"], ["export", "--uff", "x.uff"]])
@pytest.mark.parametrize("kind", ["missing", "not-hdf5", "other-layout"])
def test_bad_file_is_one_line_and_exit_2(command, kind, bad_files, capsys, tmp_path,
                                         monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = bad_files[kind]
    args = [command[0], str(path), *command[1:]]
    with pytest.raises(SystemExit) as e:
        main(args)
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0], err
    assert "Traceback" not in err[0]
    assert not list(tmp_path.iterdir()), "nothing written for a bad file"


def test_console_script_on_a_bad_file(bad_files):
    exe = shutil.which("hammerlab") or str(Path(sys.executable).with_name("hammerlab"))
    for kind in ("missing", "other-layout"):
        proc = subprocess.run([exe, "report", str(bad_files[kind])], capture_output=True,
                              text=True, cwd=ROOT)
        assert proc.returncode == 2
        err = proc.stderr.strip().splitlines()
        assert len(err) == 1 and str(bad_files[kind]) in err[0], proc.stderr
        assert proc.stdout == ""


@pytest.mark.parametrize("method", ["polymax", "peaks"])
def test_the_frf_figure_names_the_identification_method_of_the_test(tmp_path, method):
    """The legend's "identified modes (<method>)" is the method the test used, in the
    figure `run` draws and in the one `report` redraws from the file (both said "peaks"
    whatever the method was)."""
    from hammerlab.export.plots import frf_view
    from hammerlab.export.hdf5 import read_result
    from hammerlab.export.report import _frf_view
    result = run_test(load_test("test3", overrides=dict(SMALL,
                                                        processing={"method": method})))
    assert frf_view(result).method == method
    path = write_result(result, tmp_path / "test3.h5")
    assert _frf_view(read_result(path)).method == method
