"""The output door (`hammerlab.outputs`): no write through a link, a full or read-only
target is one line with exit code 2 and leaves no partial file, staging stays on the
target's own file system, names too long for it are one line.

The CLI cases are a sample of `fuzzing.faults_output.CASES` (the bench runs them all):
each runs real `hammerlab` processes on a fresh folder and keeps a sentinel tree outside
the target that must be byte for byte unchanged afterwards. The mounts (a full or
read-only file system, a mount point) are real tmpfs and bind mounts in a private mount
namespace; without one those cases are skipped with the reason.
"""

from __future__ import annotations

import errno
import json
import os
import subprocess
import sys
import unittest

import pytest

from fuzzing import faults_output as faults
from hammerlab import outputs
from hammerlab.campaigns import runner
from hammerlab.campaigns.case_index import INDEX_JSONL, PLAN_JSON
from hammerlab.errors import InputError

SAMPLE = [
    faults.link_identify_modes_csv,
    faults.link_report_default_folder,
    faults.link_bearing_plot,
    faults.link_calibrate_report,
    faults.disk_fills_during_run,
    faults.disk_full_campaign_resumes,
    faults.report_onto_mount_point,
    faults.long_test_name_fits,
    faults.long_report_folder,
    dict(faults.CASES)["read-only: report"],
    dict(faults.CASES)["full disk: export"],
]


@pytest.mark.parametrize("case", SAMPLE, ids=lambda c: c.__name__)
def test_the_promise_of_the_output_folder_is_kept(case, tmp_path):
    try:
        broken = case(tmp_path)
    except unittest.SkipTest as exc:
        pytest.skip(str(exc))
    assert broken is None, broken


def test_every_case_of_the_fault_list_is_named_once_and_callable():
    names = [n for n, _ in faults.CASES]
    assert len(names) == len(set(names))
    assert all(callable(c) for _, c in faults.CASES)
    kinds = {n.split(":")[0] for n in names}
    assert {"link", "force", "full disk", "read-only", "mount point", "long name",
            "race"} <= kinds


# ----------------------------------------------------------------------- in process
def test_a_staged_folder_refuses_a_link_inside_it_before_anything_moves(tmp_path):
    elsewhere = tmp_path / "elsewhere.csv"
    elsewhere.write_text("the user's\n")
    out = tmp_path / "out"
    out.mkdir()
    (out / "b.csv").symlink_to(elsewhere)
    with pytest.raises(InputError, match="symbolic link"):
        with outputs.staged(out) as tmp:
            (tmp / "a.csv").write_text("new a\n")
            (tmp / "b.csv").write_text("new b\n")
    assert elsewhere.read_text() == "the user's\n"
    assert sorted(p.name for p in out.iterdir()) == ["b.csv"]      # a.csv did not move


def test_a_staged_folder_that_is_a_link_is_refused_unless_the_user_named_it(tmp_path):
    target = tmp_path / "target"
    target.mkdir()
    link = tmp_path / "link"
    link.symlink_to(target)
    with pytest.raises(InputError, match="symbolic link"):
        with outputs.staged(link):
            pass
    with outputs.staged(outputs.named_target(link)) as tmp:
        (tmp / "page.html").write_text("page\n")
    assert (target / "page.html").read_text() == "page\n" and link.is_symlink()


def test_a_failed_staged_write_removes_the_folders_it_made(tmp_path):
    with pytest.raises(OSError):
        with outputs.staged(tmp_path / "a" / "b") as tmp:
            (tmp / "x").write_text("half")
            raise OSError(errno.ENOSPC, "No space left on device", str(tmp / "x"))
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("code, words", [(errno.ENOSPC, "disk is full"),
                                         (errno.EROFS, "read-only"),
                                         (errno.EACCES, "permission denied"),
                                         (errno.ENAMETOOLONG, "too long")])
def test_an_environment_error_is_one_line_naming_the_path(tmp_path, code, words):
    err = outputs.environment_error(OSError(code, "x", str(tmp_path / "f.csv")))
    line = err.one_line()
    assert words in line and str(tmp_path / "f.csv") in line and "\n" not in line
    assert outputs.environment_error(ValueError("no")) is None
    assert outputs.environment_error(OSError(errno.EIO, "I/O error")) is None


def test_the_free_space_message_says_its_margin(tmp_path):
    with pytest.raises(InputError) as exc:
        outputs.prepare_root(tmp_path / "out", need_bytes=1e18)
    assert f"x {outputs.SPACE_MARGIN:g}" in str(exc.value)
    assert not (tmp_path / "out").exists()


def test_temporary_names_of_a_long_name_fit_the_file_system(tmp_path):
    name = "\u3042" * 83                                   # 249 bytes: fits as it is
    tmp = outputs.new_temp(tmp_path, name)
    assert len(tmp.name.encode()) <= 255
    final = tmp_path / name
    final.mkdir()
    (final / "x").write_text("old")
    with outputs.staged(final, whole=True) as t:
        (t / "y").write_text("new")
    assert sorted(p.name for p in final.iterdir()) == [outputs.MANIFEST, "y"]


def test_force_deletes_only_the_campaigns_own_case_files(tmp_path):
    out = tmp_path / "camp"
    (out / "cases").mkdir(parents=True)
    (out / INDEX_JSONL).write_text(json.dumps({"case_id": "aa11", "status": "done"}) + "\n")
    (out / PLAN_JSON).write_text(json.dumps({"cases": [{"case_id": "bb22"}]}))
    for cid in ("aa11", "bb22"):
        (out / "cases" / f"{cid}.h5").write_bytes(b"a case file")
    (out / "cases" / "mine.h5").write_bytes(b"the user's")
    (out / "cases" / "notes.txt").write_text("the user's")
    with pytest.raises(InputError, match="--force"):
        runner.prepare_out_dir(out, resume=False, force=False)
    runner.prepare_out_dir(out, resume=False, force=True)
    assert sorted(p.name for p in (out / "cases").iterdir()) == ["mine.h5", "notes.txt"]
    assert not (out / INDEX_JSONL).exists()


def test_a_run_that_loses_the_race_for_its_folder_is_one_line(tmp_path, monkeypatch):
    """Another run's folder takes the name between the check and the rename (made here
    at that instant): the rename fails as the kernel says, and that is one error line;
    the other run's folder stays."""
    real = outputs.os.replace

    def replace(src, dst):
        if ".tmp-" in str(src) and not os.path.exists(dst):
            os.mkdir(dst)
            with open(os.path.join(dst, "summary.csv"), "w") as fh:
                fh.write("the other run's\n")
        return real(src, dst)
    monkeypatch.setattr(outputs.os, "replace", replace)
    with pytest.raises(InputError, match="at the same time") as exc:
        outputs.write_folder(tmp_path, "test3", lambda tmp: (tmp / "frf.csv").write_text(
            "ours\n"), {})
    assert "\n" not in exc.value.one_line()
    assert (tmp_path / "test3" / "summary.csv").read_text() == "the other run's\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["test3"]


def test_a_staged_folder_removes_what_a_killed_write_left_inside_it(tmp_path):
    out = tmp_path / "rep"
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()                                          # a pid whose process is gone
    left = out / f".rep.tmp-{dead.pid}-abc"
    left.mkdir(parents=True)
    (left / "index.html").write_text("half")
    (out / "notes.txt").write_text("the user's")
    with outputs.staged(out) as tmp:
        (tmp / "index.html").write_text("page")
    assert sorted(p.name for p in out.iterdir()) == ["index.html", "notes.txt"]
