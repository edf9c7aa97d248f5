"""The exit-code table of README.md, one real `python -m hammerlab` process per code:
0 done, 2 bad input or environment (one line), 130 interrupted (one line), 1 a bug."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


def hl(args, cwd, prefix=("-m", "hammerlab")):
    return subprocess.run([sys.executable, *prefix, *map(str, args)], cwd=cwd, env=ENV,
                          capture_output=True, text=True, timeout=120)


def test_0_done(tmp_path):
    r = hl(["modes"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert "Hz" in r.stdout and r.stderr == ""


@pytest.mark.parametrize("args, says", [
    (["run", "--no-such-option"], "see 'hammerlab run --help'"),
    (["inspect", "missing.h5"], "missing.h5: no such file"),
])
def test_2_bad_input_is_one_line(tmp_path, args, says):
    """click's usage errors and hammerlab's own input errors alike: one line, exit 2."""
    r = hl(args, tmp_path)
    assert r.returncode == 2
    lines = r.stderr.splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("hammerlab: error: ") and says in lines[0], lines[0]
    assert "Usage:" not in r.stderr and "Traceback" not in r.stderr


def test_130_interrupted(tmp_path):
    p = subprocess.Popen([sys.executable, "-m", "hammerlab", "run", "test3", "--runs", "1",
                          "--hits", "3", "--no-plots", "--out", str(tmp_path / "out")],
                         cwd=tmp_path, env=ENV, stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE, start_new_session=True)
    try:
        first = p.stderr.readline()       # the command is running (its first line)
        assert first, "the command printed nothing before it ended"
        time.sleep(0.3)
        os.killpg(p.pid, signal.SIGINT)
        rest = p.stderr.read().decode()
        rc = p.wait(timeout=60)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()
        p.stderr.close()
    assert rc == 130, rest
    lines = [ln for ln in rest.replace("\r", "\n").splitlines() if ln.strip()]
    assert lines[-1] == "hammerlab: aborted" and "Traceback" not in rest, rest


BUG = """
import sys
import hammerlab.cli as cli
def broken(**kwargs):
    return {}["a key that is not there"]        # a programming error inside a command
cli.cli.commands["modes"].callback = broken
sys.argv = ["hammerlab", "modes"]
from hammerlab.entry import main
main()
"""


def test_1_a_bug(tmp_path):
    """A programming error is not the user's: its traceback is shown, exit 1."""
    r = hl([], tmp_path, prefix=("-c", BUG))
    assert r.returncode == 1
    assert "Traceback" in r.stderr and "KeyError" in r.stderr, r.stderr
    assert "hammerlab: error:" not in r.stderr
