"""What a reviewer of the command line did not expect, each through a real `hammerlab`
process: a rerun that deleted their report, an export that made folders for a mistyped
path, a survey file refused with a layout message, a typo message without the surveys,
help texts that described another default, and two different figures called force.png.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import h5py
import pytest

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "hammerlab" / "configs" / "tests"


def hammerlab(*args, cwd=None) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "hammerlab", *map(str, args)], cwd=cwd,
                          env=env, capture_output=True, text=True, timeout=300)


def one_error_line(res) -> str:
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    assert "Traceback" not in res.stderr
    return lines[0]


def tree(folder: Path) -> dict:
    return {str(p.relative_to(folder)): p.read_bytes()
            for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def out(tmp_path_factory) -> Path:
    """OUT with test3 (one run of 3 hits, with its plots), the report of its file and its
    identification."""
    out = tmp_path_factory.mktemp("surprises") / "out"
    res = hammerlab("run", "test3", "--runs", 1, "--hits", 3, "--out", out)
    assert res.returncode == 0, res.stderr
    res = hammerlab("report", out / "test3" / "test3.h5")
    assert res.returncode == 0, res.stderr
    res = hammerlab("identify", out / "test3" / "test3.h5")
    assert res.returncode == 0, res.stderr
    return out


def test_report_goes_beside_the_results_folder_and_survives_a_rerun(out):
    """The report and an identification (maybe a manual pick) are the user's review
    documents: written beside OUT/test3/ (which the next run replaces whole), so a rerun
    leaves them byte for byte as they were."""
    report, identified = out / "test3_report", out / "test3_identify"
    assert (report / "index.html").is_file()
    assert (identified / "modes.csv").is_file() and (identified / "identification.h5").is_file()
    assert not (out / "test3" / "test3_report").exists()
    assert not (out / "test3" / "test3_identify").exists()
    before, before_identified = tree(report), tree(identified)
    old_h5 = (out / "test3" / "test3.h5").stat().st_ino
    res = hammerlab("run", "test3", "--runs", 1, "--hits", 3, "--seed", 5, "--out", out)
    assert res.returncode == 0, res.stderr
    assert (out / "test3" / "test3.h5").stat().st_ino != old_h5      # replaced
    assert tree(report) == before
    assert tree(identified) == before_identified


def test_a_report_written_into_the_results_folder_is_kept_too(out, tmp_path):
    """A report the user put inside the results folder (--out) is theirs like any other
    file there: the rerun refuses without --force and moves it into the new folder with
    it; it is never deleted."""
    work = tmp_path / "o"
    res = hammerlab("run", "test3", "--runs", 1, "--hits", 3, "--no-plots", "--out", work)
    assert res.returncode == 0, res.stderr
    inside = work / "test3" / "test3_report"
    res = hammerlab("report", work / "test3" / "test3.h5", "--out", inside)
    assert res.returncode == 0, res.stderr
    before = tree(inside)
    line = one_error_line(hammerlab("run", "test3", "--runs", 1, "--hits", 3, "--no-plots",
                                    "--out", work))
    assert "test3_report" in line and "--force" in line
    assert tree(inside) == before
    res = hammerlab("run", "test3", "--runs", 1, "--hits", 3, "--no-plots", "--force",
                    "--out", work)
    assert res.returncode == 0, res.stderr
    assert tree(inside) == before


def test_the_run_and_the_report_name_their_force_figures_apart(out):
    """The run's force.png (the first accepted hit) and the report's figure of every
    hit's pulses and spectra are different figures: different names."""
    run_pngs = {p.name for p in (out / "test3").glob("*.png")}
    report_pngs = {p.name for p in (out / "test3_report").glob("*.png")}
    assert "force.png" in run_pngs and "force_hits.png" in report_pngs
    assert "force.png" not in report_pngs and "force_hits.png" not in run_pngs
    page = (out / "test3_report" / "index.html").read_text(encoding="utf-8")
    assert 'src="force_hits.png"' in page


def test_export_to_a_missing_folder_is_refused_and_makes_none(out, tmp_path):
    target = tmp_path / "no" / "such" / "x.uff"
    line = one_error_line(hammerlab("export", out / "test3" / "test3.h5", "--uff", target))
    assert "--uff" in line and "does not exist" in line and str(target.parent) in line
    assert not (tmp_path / "no").exists()
    # a file where the folder should be: refused the same way, the file untouched
    (tmp_path / "f").write_text("mine")
    line = one_error_line(hammerlab("export", out / "test3" / "test3.h5",
                                    "--uff", tmp_path / "f" / "x.uff"))
    assert "is not a folder" in line
    assert (tmp_path / "f").read_text() == "mine"


def test_identify_on_a_survey_file_says_how_surveys_are_reidentified(tmp_path):
    """A file of the survey layout (its root's format attribute, as `run survey` writes
    it): one line naming the file and the command that re-identifies a survey."""
    path = tmp_path / "survey.h5"
    with h5py.File(path, "w") as f:
        f.attrs["format"] = "hammerlab-survey/1"
        f.attrs["config_file"] = "survey_roving_accelerometer"
    line = one_error_line(hammerlab("identify", path))
    assert str(path) in line
    assert "hammerlab run survey_roving_accelerometer" in line


def test_a_mistyped_test_name_lists_the_tests_and_the_surveys(tmp_path):
    line = one_error_line(hammerlab("run", "tset3", "--out", tmp_path / "o"))
    assert "tset3" in line
    shipped = sorted(p.stem for p in CONFIGS.glob("*.yaml") if p.stem != "common")
    assert any(n.startswith("survey") for n in shipped)
    for name in shipped:
        assert name in line, name
    assert not (tmp_path / "o").exists()


def test_run_help_names_the_default_method_and_every_figure():
    res = hammerlab("run", "--help")
    assert res.returncode == 0
    text = " ".join(res.stdout.split())
    for name in ("frf.png", "force.png", "stabilization.png", "synthesis.csv"):
        assert name in text, name
    assert "polymax" in text and "wide-band" in text and "default" in text
    listing = " ".join(hammerlab("--help").stdout.split())
    assert "H1, peaks" not in listing and "polymax" in listing


def test_report_help_covers_surveys():
    text = " ".join(hammerlab("report", "--help").stdout.split())
    assert "survey" in text and "survey.h5" in text
    assert "force_hits.png" in text
