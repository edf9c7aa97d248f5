"""The console script (hammerlab/entry.py): BLAS on one thread unless the user chose, the
output and the exit status intact through a pipe, and one line on a platform it does not
support. Real processes: these settings only exist at process level."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

BLAS_THREADS = """
from hammerlab.entry import single_thread_env
single_thread_env()
import numpy, threadpoolctl
print(max(i["num_threads"] for i in threadpoolctl.threadpool_info()
          if i["user_api"] == "blas"))
"""


def _env(**extra):
    env = {k: v for k, v in os.environ.items()
           if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}
    env.update(extra)
    return env


def test_blas_runs_on_one_thread_unless_the_user_says_otherwise():
    one = subprocess.run([sys.executable, "-c", BLAS_THREADS], env=_env(),
                         capture_output=True, text=True, check=True)
    assert one.stdout.strip() == "1"
    if (os.cpu_count() or 1) < 2:
        pytest.skip("one core: OpenBLAS never runs more than one thread here")
    two = subprocess.run([sys.executable, "-c", BLAS_THREADS],
                         env=_env(OPENBLAS_NUM_THREADS="2"), capture_output=True,
                         text=True, check=True)
    assert two.stdout.strip() == "2"        # the user's own value wins


def test_the_exit_loses_no_output_and_keeps_the_status(tmp_path):
    """`run --format json` through a pipe: all of the (large) output arrives, parses, and
    matches the summary.csv written beside it; a refused input still exits 2 with its one
    line."""
    out = tmp_path / "out"
    p = subprocess.run([sys.executable, "-m", "hammerlab", "run", "test3", "--no-plots",
                        "--format", "json", "--out", str(out)],
                       capture_output=True, text=True, cwd=tmp_path, env=_env())
    assert p.returncode == 0, p.stderr
    rows = json.loads(p.stdout)
    import csv
    with open(out / "test3" / "summary.csv", newline="") as f:
        table = list(csv.DictReader(f))
    assert len(rows) == len(table) >= 5
    assert [r["channel"] for r in rows] == [t["channel"] for t in table]

    bad = subprocess.run([sys.executable, "-m", "hammerlab", "run", "no_such_test"],
                         capture_output=True, text=True, cwd=tmp_path, env=_env())
    assert bad.returncode == 2 and bad.stdout == ""
    assert bad.stderr.count("\n") == 1 and "no_such_test" in bad.stderr



def test_importing_main_runs_nothing_and_a_closed_stdout_is_no_traceback(tmp_path):
    imp = subprocess.run([sys.executable, "-c", "import hammerlab.__main__; print('alive')"],
                         capture_output=True, text=True, env=_env())
    assert imp.returncode == 0 and imp.stdout == "alive\n"
    closed = subprocess.run(f"{sys.executable} -m hammerlab --version >&-", shell=True,
                            capture_output=True, text=True, env=_env(), cwd=tmp_path)
    assert "Traceback" not in closed.stderr


def test_two_tests_of_one_name_are_refused_before_anything_is_written(tmp_path):
    out = tmp_path / "new_out"
    p = subprocess.run([sys.executable, "-m", "hammerlab", "run", "test3", "test3",
                        "--out", str(out)], capture_output=True, text=True, env=_env(),
                       cwd=tmp_path)
    assert p.returncode == 2 and "same name" in p.stderr and not out.exists()


def test_windows_is_refused_with_one_line_and_exit_2(monkeypatch, capsys):
    from hammerlab import entry
    assert entry.supported("linux") and entry.supported("darwin")
    assert not entry.supported("win32") and not entry.supported("cygwin")
    monkeypatch.setattr(entry.sys, "platform", "win32")
    with pytest.raises(SystemExit) as exc:
        entry.main()
    err = capsys.readouterr().err
    assert exc.value.code == 2 and err.count("\n") == 1 and "win32" in err


def test_a_reader_that_leaves_early_gets_no_traceback(tmp_path):
    """``hammerlab ... | true``: the output meets a pipe already closed; exit status 1."""
    p = subprocess.run(f"{sys.executable} -m hammerlab modes --format csv | true; "
                       f"echo status ${{PIPESTATUS[0]}}", shell=True, executable="/bin/bash",
                       capture_output=True, text=True, env=_env(), cwd=tmp_path)
    assert p.stdout == "status 1\n"
    assert "Traceback" not in p.stderr and "BrokenPipe" not in p.stderr
