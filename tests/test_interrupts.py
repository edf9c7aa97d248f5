"""A terminal Ctrl-C during `hammerlab run`: one line, exit 130, nothing left behind.

A terminal sends SIGINT to the whole foreground process group: the command, its plotting
child, the child's per-figure forks and a survey's measurement workers. Each test starts a
real command in a new session (its own process group), waits until a phase has begun
(seen from outside: the progress lines on standard error, the staging folder appearing
in the output folder), sends SIGINT to the group and checks what a user sees and keeps:

* exit code 130 and, after the progress lines, exactly one line "hammerlab: aborted";
  no traceback text from any process of the group;
* no process of the group left running;
* no output folder created by the run (nor its staging folder); an older complete
  results folder byte for byte as it was.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.skipif(not hasattr(os, "killpg") or sys.platform == "win32",
                                reason="process groups are POSIX")


class Command:
    """A `hammerlab` command (`run` unless told) in its own process group, its standard error read on a thread."""

    def __init__(self, args, cwd: Path, command: str = "run"):
        env = {**os.environ, "PYTHONPATH": str(ROOT)}
        env.pop("HAMMERLAB_NO_FORK", None)
        self.proc = subprocess.Popen([sys.executable, "-m", "hammerlab", command, *args],
                                     cwd=cwd, env=env, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.PIPE, start_new_session=True)
        self.pgid = self.proc.pid               # a new session: its leader's id
        self.err = bytearray()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self):
        while b := os.read(self.proc.stderr.fileno(), 4096):
            self.err += b

    def text(self) -> str:
        return bytes(self.err).decode("utf-8", "replace")

    def wait_for(self, seen, timeout_s: float = 120.0) -> None:
        """Poll until ``seen()`` is true; fails if the command ended first."""
        end = time.monotonic() + timeout_s
        while not seen():
            if self.proc.poll() is not None:
                pytest.fail(f"the command ended (rc {self.proc.returncode}) before the "
                            f"phase; stderr:\n{self.text()}")
            if time.monotonic() > end:
                self.kill()
                pytest.fail(f"phase not reached; stderr:\n{self.text()}")
            time.sleep(0.02)

    def interrupt(self) -> int:
        os.killpg(self.pgid, signal.SIGINT)
        try:
            rc = self.proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            self.kill()
            pytest.fail(f"no exit after SIGINT; stderr:\n{self.text()}")
        self._reader.join(timeout=10)
        return rc

    def kill(self):
        try:
            os.killpg(self.pgid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        self.proc.wait()


def group_parents(pgid: int) -> dict[int, int]:
    """Process id -> parent id of the processes of group ``pgid`` still alive (zombies
    excluded), from /proc."""
    alive = {}
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            stat = (d / "stat").read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2:].split()       # after "pid (comm) "
        if fields[0] != "Z" and int(fields[2]) == pgid:
            alive[int(d.name)] = int(fields[1])
    return alive


def group_members(pgid: int) -> list[int]:
    return sorted(group_parents(pgid))


def figure_forks(pgid: int) -> list[int]:
    """Grandchildren of the command: the plotting child's per-figure forks (the survey's
    measurement workers are children, and gone by the time it draws)."""
    procs = group_parents(pgid)
    children = {p for p, parent in procs.items() if parent == pgid}
    return [p for p, parent in procs.items() if parent in children]


CAMPAIGN_PROGRESS = re.compile(r"^campaign \S+: \[[#.]+\] \d+/\d+ \(\d+ done, \d+ failed\)")


def assert_aborted(cmd: Command, rc: int) -> None:
    text = cmd.text()
    assert rc == 130, text
    assert "Traceback" not in text and "KeyboardInterrupt" not in text, text
    # progress lines (test runs, a survey's stages and bar) come first; then one line
    lines = [ln for ln in text.replace("\r", "\n").split("\n") if ln.strip()]
    assert lines and lines[-1] == "hammerlab: aborted", text
    assert sum("aborted" in ln for ln in lines) == 1, text
    # a campaign's progress line counts its failed cases ("0 failed"): not an error line
    said = [ln for ln in lines if not CAMPAIGN_PROGRESS.match(ln)]
    assert not any("error" in ln or "failed" in ln for ln in said), text
    # the group's leader has exited; its children must be gone with it
    deadline = time.monotonic() + 5
    while group_members(cmd.pgid) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert group_members(cmd.pgid) == [], text


def staging(out: Path, name: str) -> bool:
    return out.is_dir() and any(p.name.startswith(f".{name}.tmp-") for p in out.iterdir())


def old_results(out: Path, name: str) -> dict:
    """A complete older results folder (its manifest lists what it holds): what an
    interrupted run must leave exactly as it is."""
    folder = out / name
    folder.mkdir(parents=True)
    (folder / "summary.csv").write_text("channel,peak_hz_mean\nz,1.0\n")
    (folder / ".hammerlab-manifest.json").write_text(
        json.dumps({"written_by": "hammerlab", "files": ["summary.csv"], "test": name}))
    return snapshot(folder)


def snapshot(folder: Path) -> dict:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def assert_left_as_it_was(out: Path, name: str, before: dict | None) -> None:
    """No output folder made by the interrupted run, or (``before``, `old_results`) the
    older results folder alone in ``out``, byte for byte."""
    if before is None:
        assert not out.exists(), sorted(p.name for p in out.rglob("*"))
    else:
        assert sorted(p.name for p in out.iterdir()) == [name]
        assert snapshot(out / name) == before


def run_lines(cmd: Command, n: int) -> bool:
    return cmd.text().count(" hits accepted of ") >= n


@pytest.mark.parametrize("phase", ["simulation", "identification", "writing", "plotting"])
def test_test3_interrupted(tmp_path, phase):
    """test3 (4 runs): after its first run's line (simulating), after its last run's line
    (identifying the modes), once its staging folder exists (writing the files while the
    plotting child draws) and once the child has forked for a figure; the last two over
    an older results folder."""
    out = tmp_path / "out"
    before = old_results(out, "test3") if phase in ("writing", "plotting") else None
    cmd = Command(["test3", "--out", str(out)], tmp_path)
    if phase == "simulation":
        cmd.wait_for(lambda: run_lines(cmd, 1))
    elif phase == "identification":
        cmd.wait_for(lambda: run_lines(cmd, 4))
    elif phase == "writing":
        cmd.wait_for(lambda: staging(out, "test3"))
    else:
        cmd.wait_for(lambda: staging(out, "test3") and figure_forks(cmd.pgid))
    rc = cmd.interrupt()
    assert_aborted(cmd, rc)
    assert_left_as_it_was(out, "test3", before)


@pytest.mark.parametrize("phase", ["identification", "plotting"])
def test_survey_interrupted(tmp_path, phase):
    """The survey (1 run of 2 hits per measurement): once it identifies (its stage line)
    and once the plotting child's per-figure forks exist (figures drawn while the tables,
    HDF5 file and UFF are written into the staging folder)."""
    out = tmp_path / "out"
    before = old_results(out, "survey") if phase == "plotting" else None
    cmd = Command(["survey", "--runs", "1", "--hits", "2", "--out", str(out)], tmp_path)
    if phase == "identification":
        cmd.wait_for(lambda: "survey: identifying" in cmd.text())
        time.sleep(0.5)                 # inside the identification, not at its first line
    else:
        # the plotting child's forks draw the figures while the files are written
        cmd.wait_for(lambda: staging(out, "survey") and figure_forks(cmd.pgid),
                     timeout_s=300)
    rc = cmd.interrupt()
    assert_aborted(cmd, rc)
    assert_left_as_it_was(out, "survey", before)


def test_survey_interrupted_while_measuring(tmp_path):
    """The survey's measurements run on worker processes (forked): they get the SIGINT
    too, and must leave quietly."""
    out = tmp_path / "out"
    cmd = Command(["survey", "--runs", "1", "--hits", "2", "--out", str(out)], tmp_path)
    cmd.wait_for(lambda: "survey: measuring" in cmd.text())
    time.sleep(0.5)
    rc = cmd.interrupt()
    assert_aborted(cmd, rc)
    assert not out.exists()


def index_lines(out: Path) -> list[dict]:
    path = out / "index.jsonl"
    if not path.exists():
        return []
    return [json.loads(ln) for ln in path.read_text().splitlines() if ln.strip()]


def test_campaign_interrupted_on_local_workers(tmp_path):
    """The smoke campaign (8 short cases) on two local worker processes, interrupted once
    a case is indexed: the workers get the SIGINT too and must leave quietly with the
    campaign; the index keeps whole lines of finished cases only, and ``--resume`` runs
    the rest to the same 8 cases a campaign that was never stopped has."""
    out = tmp_path / "camp"
    config = str(ROOT / "configs" / "campaigns" / "smoke.yaml")
    cmd = Command([config, "--out", str(out), "--workers", "2"], tmp_path,
                  command="campaign")
    cmd.wait_for(lambda: len(index_lines(out)) >= 1, timeout_s=300)
    rc = cmd.interrupt()
    assert_aborted(cmd, rc)
    kept = index_lines(out)                           # every line parses: none half-written
    assert 1 <= len(kept) < 8, [r["case_id"] for r in kept]
    assert all(r["status"] == "done" for r in kept), kept
    res = subprocess.run([sys.executable, "-m", "hammerlab", "campaign", config, "--out",
                          str(out), "--workers", "2", "--resume"], cwd=tmp_path,
                         capture_output=True, text=True, timeout=600,
                         env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert res.returncode == 0, res.stderr
    done = {r["case_id"] for r in index_lines(out) if r["status"] == "done"}
    assert len(done) == 8, sorted(done)
    assert not list((out / "cases").glob(".*.partial"))
    assert len(list((out / "cases").glob("*.h5"))) == 8


SWALLOWED = """
import functools, os, signal, sys, time, weakref
import hammerlab.cli as cli
signal.signal(signal.SIGINT, cli._on_interrupt)
sys.unraisablehook = functools.partial(cli._unraisable, sys.unraisablehook)
class Thing:
    pass
thing = Thing()
# the SIGINT comes while Python runs a weak-reference callback: the KeyboardInterrupt
# raised there cannot propagate (Python would print 'Exception ignored in ...')
ref = weakref.ref(thing, lambda r: os.kill(os.getpid(), signal.SIGINT))
try:
    del thing
    for _ in range(200):
        time.sleep(0.01)
    print("not interrupted")
except KeyboardInterrupt:
    print("interrupted")
"""


def test_an_interrupt_python_swallowed_comes_again():
    """A KeyboardInterrupt raised inside a weak-reference callback (h5py's, while a file
    is written) is lost to Python; the command's hook records it silently and the signal
    comes again outside the callback."""
    res = subprocess.run([sys.executable, "-c", SWALLOWED], capture_output=True, text=True,
                         env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=60)
    assert res.stdout.strip() == "interrupted", res.stdout + res.stderr
    assert res.stderr == ""
