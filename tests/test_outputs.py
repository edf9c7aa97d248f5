"""The one folder writer (`hammerlab.outputs.staged`, `write_folder`): a failure at any
point of the writing leaves the old folder as it was, and the fallbacks where the atomic
exchange is missing (not Linux, no ctypes, no renameat2) still never lose the old folder."""

from __future__ import annotations

import os
import sys

import pytest

from hammerlab import outputs


def _old_results(root):
    old = root / "test3"
    old.mkdir(parents=True)
    (old / "summary.csv").write_text("old summary\n")
    (old / "sub").mkdir()
    (old / "sub" / "deep.txt").write_text("old deep\n")
    outputs.write_manifest(old)
    return old


def _contents(folder):
    return {str(p.relative_to(folder)): p.read_text() for p in sorted(folder.rglob("*"))
            if p.is_file() and p.name != outputs.MANIFEST}


def _no_temporaries(root):
    return [p.name for p in root.iterdir() if p.name.startswith(".")] == []


class Boom(Exception):
    pass


@pytest.mark.parametrize("whole", [True, False])
def test_a_failure_mid_write_leaves_the_old_folder_intact(tmp_path, whole):
    old = _old_results(tmp_path)
    before = _contents(old)
    with pytest.raises(Boom):
        with outputs.staged(old, whole=whole) as tmp:
            (tmp / "summary.csv").write_text("new, half written")
            (tmp / "sub").mkdir()
            raise Boom
    assert _contents(old) == before
    assert _no_temporaries(tmp_path)


def test_whole_replaces_the_folder_and_merge_keeps_other_files(tmp_path):
    old = _old_results(tmp_path)
    with outputs.staged(old, whole=True, meta={"test": "test3"}) as tmp:
        (tmp / "frf.csv").write_text("new frf\n")
    assert _contents(old) == {"frf.csv": "new frf\n"}          # the old files went
    assert outputs._ours(old) == {"frf.csv", outputs.MANIFEST}
    assert _no_temporaries(tmp_path)

    report = tmp_path / "mine"
    report.mkdir()
    (report / "notes.txt").write_text("the user's\n")
    (report / "index.html").write_text("old page\n")
    with outputs.staged(report) as tmp:
        (tmp / "index.html").write_text("new page\n")
        (tmp / "img").mkdir()
        (tmp / "img" / "a.png").write_text("png\n")
    assert _contents(report) == {"img/a.png": "png\n", "index.html": "new page\n",
                                 "notes.txt": "the user's\n"}
    assert _no_temporaries(tmp_path)


def test_write_folder_reports_a_full_disk_in_one_line_and_keeps_the_old(tmp_path):
    old = _old_results(tmp_path)
    before = _contents(old)

    def write(tmp):
        (tmp / "summary.csv").write_text("new")
        raise OSError(28, "No space left on device")
    with pytest.raises(outputs.InputError, match="disk is full"):
        outputs.write_folder(tmp_path, "test3", write, {})
    assert _contents(old) == before and _no_temporaries(tmp_path)


def _replace_without_exchange(tmp_path, monkeypatch):
    monkeypatch.setattr(outputs, "_renameat2", lambda: None)
    assert outputs.exchange(tmp_path / "a", tmp_path / "b") is False
    old = _old_results(tmp_path)
    with outputs.staged(old, whole=True) as tmp:
        (tmp / "frf.csv").write_text("new frf\n")
    assert _contents(old) == {"frf.csv": "new frf\n"} and _no_temporaries(tmp_path)


def test_without_renameat2_the_folder_is_replaced_by_two_renames(tmp_path, monkeypatch):
    _replace_without_exchange(tmp_path, monkeypatch)


def test_without_renameat2_a_failed_second_rename_puts_the_old_folder_back(tmp_path,
                                                                            monkeypatch):
    monkeypatch.setattr(outputs, "_renameat2", lambda: None)
    old = _old_results(tmp_path)
    before = _contents(old)
    real = os.replace

    def replace(src, dst):
        if ".tmp-" in os.fspath(src):              # the new folder taking the final name
            raise PermissionError(13, "Permission denied", os.fspath(dst))
        return real(src, dst)
    monkeypatch.setattr(outputs.os, "replace", replace)
    with pytest.raises(PermissionError):
        with outputs.staged(old, whole=True) as tmp:
            (tmp / "frf.csv").write_text("new frf\n")
    assert _contents(old) == before and _no_temporaries(tmp_path)


def test_without_ctypes_or_off_linux_there_is_no_exchange_and_the_fallback_works(
        tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "ctypes", None)         # import ctypes fails
    assert outputs._renameat2() is None
    assert outputs.exchange(tmp_path / "a", tmp_path / "b") is False
    monkeypatch.delitem(sys.modules, "ctypes")
    monkeypatch.setattr(outputs.sys, "platform", "darwin")
    assert outputs._renameat2() is None
    old = _old_results(tmp_path)
    with outputs.staged(old, whole=True) as tmp:
        (tmp / "frf.csv").write_text("new frf\n")
    assert _contents(old) == {"frf.csv": "new frf\n"} and _no_temporaries(tmp_path)


@pytest.mark.skipif(outputs._renameat2() is None, reason="no renameat2 on this system")
def test_the_exchange_swaps_two_folders(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    (a / "x").write_text("in a")
    (b / "y").write_text("in b")
    assert outputs.exchange(a, b) is True
    assert [p.name for p in a.iterdir()] == ["y"] and [p.name for p in b.iterdir()] == ["x"]
