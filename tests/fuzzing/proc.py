"""Running the real `hammerlab` command as a child process, watched like a hostile job.

Every run gets its own process group (so a hang is killed with all its workers), a wall
clock limit, and its peak resident memory: polled from /proc over the whole group while
it runs (a safety stop far above the oracle's limit, so a runaway allocation cannot hurt
the shared machine) and read from `os.wait4`'s rusage at the end. No address-space rlimit
is used: numpy and BLAS reserve far more address space than they touch.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

PAGE_BYTES = os.sysconf("SC_PAGE_SIZE")
GIB = 1024 ** 3
#: the safety stop: a process group above this resident size is killed at once
RSS_KILL_BYTES = 3 * GIB
POLL_S = 0.02
#: how long processes left in the group after the leader's exit may take to go
LEFTOVER_GRACE_S = 1.0


def hammerlab_argv() -> list[str]:
    """The console script of this interpreter's environment (the CLI users run)."""
    exe = Path(sys.executable).with_name("hammerlab")
    if exe.exists():
        return [str(exe)]
    return [sys.executable, "-c", "from hammerlab.cli import main; main()"]


def child_env(extra: dict | None = None) -> dict:
    """The environment of a harness run: this one, single-threaded BLAS (2 runs share 2
    cores), a matplotlib cache outside every sandbox, no reproducibility overrides."""
    env = dict(os.environ)
    for k in ("SOURCE_DATE_EPOCH", "HAMMERLAB_NO_FORK"):
        env.pop(k, None)
    mpl = Path(tempfile.gettempdir()) / "hammerlab-fuzz-mplconfig"
    mpl.mkdir(exist_ok=True)
    env.update({"MPLCONFIGDIR": str(mpl), "MPLBACKEND": "Agg", "OMP_NUM_THREADS": "1",
                "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
                "PYTHONDONTWRITEBYTECODE": "1", "COLUMNS": "120"})
    if extra:
        env.update(extra)
    return env


@dataclass(frozen=True)
class Run:
    """What one command did."""

    argv: tuple
    returncode: int | None        # exit code, None if killed by a signal
    signal: int | None            # the signal that ended it (ours on a timeout)
    timed_out: bool
    memory_killed: bool
    elapsed_s: float
    peak_rss_bytes: int
    stdout: str
    stderr: str
    leftover: tuple               # (pid, command line) of group members alive after exit

    @property
    def stderr_lines(self) -> list[str]:
        return [line for line in self.stderr.splitlines() if line.strip()]


def _proc_stats():
    """(pid, fields of /proc/<pid>/stat after the command name) of every live process:
    fields[0] the state, [1] the parent pid, [2] the process group."""
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open(f"/proc/{d}/stat", "rb") as fh:
                stat = fh.read()
        except OSError:
            continue
        yield int(d), stat[stat.rfind(b")") + 2:].split()


def _group_members(pgid: int) -> list[int]:
    return [pid for pid, fields in _proc_stats()
            if int(fields[2]) == pgid and fields[0] != b"Z"]


def _rss_bytes(pids) -> int:
    total = 0
    for pid in pids:
        try:
            with open(f"/proc/{pid}/statm", "rb") as fh:
                total += int(fh.read().split()[1]) * PAGE_BYTES
        except (OSError, IndexError, ValueError):
            pass
    return total


def _cmdline(pid: int) -> str:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as fh:
            return fh.read().replace(b"\0", b" ").decode(errors="replace").strip()
    except OSError:
        return "?"


def _read(fh, limit: int = 16 * 2 ** 20) -> str:
    """The first ``limit`` bytes of a captured stream (a 4 MB echo is read whole, so the
    head of its line, with the file and key, is there to judge)."""
    fh.seek(0)
    return fh.read(limit).decode("utf-8", errors="replace")


def run(argv, *, cwd, timeout_s: float, env: dict | None = None, preexec_fn=None) -> Run:
    """Run ``argv`` in a new process group; kill the group at ``timeout_s`` or when it
    holds more than `RSS_KILL_BYTES`; return exit status, output and peak memory."""
    env = child_env() if env is None else env
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        t0 = time.monotonic()
        p = subprocess.Popen(list(argv), cwd=cwd, env=env, stdin=subprocess.DEVNULL,
                             stdout=out, stderr=err, start_new_session=True,
                             preexec_fn=preexec_fn)
        pgid = p.pid
        timed_out = memory_killed = False
        peak = 0
        next_poll = 0.0
        while True:
            pid, status, usage = os.wait4(p.pid, os.WNOHANG)
            if pid:
                break
            now = time.monotonic()
            if now - t0 > timeout_s:
                timed_out = True
            elif now >= next_poll:
                rss = _rss_bytes(_group_members(pgid))
                peak = max(peak, rss)
                memory_killed = rss > RSS_KILL_BYTES
                next_poll = now + 0.1
            if timed_out or memory_killed:
                _killpg(pgid)
                pid, status, usage = os.wait4(p.pid, 0)
                break
            time.sleep(POLL_S)
        elapsed = time.monotonic() - t0
        p.returncode = os.waitstatus_to_exitcode(status)   # reaped here, not by Popen
        leftover = _leftovers(pgid)
        peak = max(peak, usage.ru_maxrss * 1024)
        return Run(tuple(argv), status >> 8 if os.WIFEXITED(status) else None,
                   os.WTERMSIG(status) if os.WIFSIGNALED(status) else None, timed_out,
                   memory_killed, elapsed, peak, _read(out), _read(err), leftover)


def _killpg(pgid: int) -> None:
    try:
        os.killpg(pgid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def _leftovers(pgid: int) -> tuple:
    """Members of the run's group still alive after a grace period (then killed)."""
    deadline = time.monotonic() + LEFTOVER_GRACE_S
    members = _group_members(pgid)
    while members and time.monotonic() < deadline:
        time.sleep(0.05)
        members = _group_members(pgid)
    found = tuple((pid, _cmdline(pid)) for pid in members)
    if members:
        _killpg(pgid)
    return found


def descendants(pid: int) -> list[int]:
    """All live descendants of ``pid`` (children, grandchildren, ...), from /proc."""
    children: dict[int, list[int]] = {}
    for child, fields in _proc_stats():
        if fields[0] != b"Z":
            children.setdefault(int(fields[1]), []).append(child)
    out, todo = [], [pid]
    while todo:
        for c in children.get(todo.pop(), []):
            out.append(c)
            todo.append(c)
    return out


def alive(pid: int) -> bool:
    """Is ``pid`` a live (non-zombie) process?"""
    try:
        with open(f"/proc/{pid}/stat", "rb") as fh:
            stat = fh.read()
    except OSError:
        return False
    return stat[stat.rfind(b")") + 2:].split()[0] != b"Z"
