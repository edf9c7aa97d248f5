"""Process faults: a command's parent killed, a Dask cluster lost under a campaign.

Each entry of `CASES` is ``(name, fault)``: ``fault(scratch)`` gets a fresh empty folder,
runs real `hammerlab` processes (and, for the campaign faults, a real ``dask scheduler``
and ``dask worker`` processes) there, and returns None when the promise of docs/limits.md
and docs/campaigns.md was kept, else one line saying what broke. The promises:

* a `hammerlab run survey` killed with SIGKILL (measuring, identifying or plotting), or a
  campaign on local workers, leaves no process behind: every descendant is gone within
  `ORPHAN_GRACE_S`;
* a campaign whose Dask scheduler is killed, or whose every worker is killed, stops with
  exit code 2 and one line on standard error within `CLUSTER_EXIT_S`, and
  ``campaign --resume`` on a new cluster then finishes it with the same case results as
  the campaign run whole; an address where no scheduler listens is one line and exit 2.

Every process started here is in its own session and is killed at the end whatever
happened (by process id).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Callable

from . import proc

ROOT = Path(__file__).resolve().parents[2]
#: s the descendants of a killed command may take to go (their watch looks every 0.5 s)
ORPHAN_GRACE_S = 5.0
#: s from a cluster's loss to the campaign's exit: `CLUSTER_LOST_S` (10 s) and margin
CLUSTER_EXIT_S = 40.0
#: s a phase may take to be reached on a loaded machine
PHASE_TIMEOUT_S = 240.0

#: a campaign of 4 short cases (1 run of 3 hits of test 3 each)
CAMPAIGN = """
name: lost
studies:
  - name: seeds
    tests: [test3]
    set: {acquisition.runs: 1, acquisition.hits_per_run: 3}
    sweep:
      grid:
        sensor.model: [CA-YD-106, CA-YD-117]
      repeats: 3
"""
N_CASES = 6                                      # enough that a loss always finds work


def env() -> dict:
    """A harness child's environment, importing this checkout's hammerlab."""
    return proc.child_env({"PYTHONPATH": str(ROOT)})


class Child:
    """A real process in its own session, its standard error collected on a thread."""

    def __init__(self, argv, cwd: Path):
        self.p = subprocess.Popen(argv, cwd=cwd, env=env(), stdin=subprocess.DEVNULL,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                  start_new_session=True)
        self.err = bytearray()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self):
        while b := os.read(self.p.stderr.fileno(), 65536):
            self.err += b

    def text(self) -> str:
        self._reader.join(timeout=5 if self.p.poll() is not None else 0)
        return bytes(self.err).decode("utf-8", "replace")

    def wait(self, timeout_s: float) -> int | None:
        """The exit code, or None if it is still running after ``timeout_s``."""
        try:
            return self.p.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            return None

    def kill(self) -> None:
        if self.p.poll() is None:
            os.kill(self.p.pid, signal.SIGKILL)
        self.p.wait()
        self._reader.join(timeout=5)
        self.p.stderr.close()


def hammerlab(args, cwd: Path) -> Child:
    return Child([sys.executable, "-m", "hammerlab", *map(str, args)], cwd)


def _poll(seen: Callable[[], bool], child: Child, timeout_s: float) -> str | None:
    """None once ``seen()``; a description if ``child`` ended first or time ran out."""
    end = time.monotonic() + timeout_s
    while not seen():
        if child.p.poll() is not None:
            return f"ended (exit {child.p.returncode}) before the phase: " + \
                _last_line(child.text())
        if time.monotonic() > end:
            return f"phase not reached within {timeout_s:g} s"
        time.sleep(0.05)
    return None


def _last_line(text: str) -> str:
    lines = [ln for ln in text.replace("\r", "\n").splitlines() if ln.strip()]
    return lines[-1][:160] if lines else "(nothing on stderr)"


def _kill_leaves_nothing(child: Child, watched: dict) -> str | None:
    """SIGKILL ``child``; None if every process of ``watched`` (pid -> command line) is
    gone `ORPHAN_GRACE_S` later. Survivors are killed."""
    for pid in proc.descendants(child.p.pid):
        watched.setdefault(pid, proc._cmdline(pid))
    child.kill()
    deadline = time.monotonic() + ORPHAN_GRACE_S
    alive = list(watched)
    while alive and time.monotonic() < deadline:
        time.sleep(0.05)
        alive = [pid for pid in watched if proc.alive(pid) and
                 proc._cmdline(pid) == watched[pid]]
    for pid in alive:
        os.kill(pid, signal.SIGKILL)
    if alive:
        return (f"{len(alive)} of {len(watched)} descendants alive {ORPHAN_GRACE_S:g} s "
                f"after the parent's SIGKILL: " + watched[alive[0]][:80])
    return None


def _kill_once(child: Child, seen, watched: dict, what: str) -> str | None:
    """Wait for ``seen()``, then SIGKILL ``child``: None if nothing it started is left."""
    try:
        why = _poll(seen, child, PHASE_TIMEOUT_S) or _kill_leaves_nothing(child, watched)
        return f"{what}: {why}" if why else None
    finally:
        child.kill()


def survey_parent_kill(scratch: Path, phase: str) -> str | None:
    """`run survey` (1 run of 2 hits per measurement) killed while ``phase`` runs:
    measuring (its pool's workers exist), identifying (its stage line) or plotting (the
    plotting child's per-figure forks exist)."""
    out = scratch / "out"
    child = hammerlab(["run", "survey", "--runs", 1, "--hits", 2, "--out", out], scratch)
    watched: dict = {}

    def kids(at_least: int) -> bool:
        now = proc.descendants(child.p.pid)
        for pid in now:
            watched.setdefault(pid, proc._cmdline(pid))
        return len(now) >= at_least

    def plotting() -> bool:
        grandchildren = [p for p in proc.descendants(child.p.pid)
                         if p not in proc_children(child.p.pid)]
        return out.is_dir() and any(p.name.startswith(".survey.tmp-")
                                    for p in out.iterdir()) and bool(grandchildren)

    # measuring: the pool's workers (2 on 2 cores); identifying: none, usually, but a
    # process of an earlier phase must not outlive the kill either
    seen = {"measuring": lambda: "survey: measuring" in child.text() and kids(2) and
            "survey: identifying" not in child.text(),
            "identifying": lambda: "survey: identifying" in child.text() and kids(0),
            "plotting": lambda: kids(1) and plotting()}[phase]
    return _kill_once(child, seen, watched, f"survey killed while {phase}")


def proc_children(pid: int) -> set:
    """The live children of ``pid`` (not their own children)."""
    out = set()
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                stat = (d / "stat").read_text()
            except OSError:
                continue
            fields = stat[stat.rindex(")") + 2:].split()
            if fields[0] != "Z" and int(fields[1]) == pid:
                out.add(int(d.name))
    return out


class Cluster:
    """A real Dask cluster: one ``dask scheduler`` and ``n`` ``dask worker`` processes
    (one thread each, no nanny: a killed worker stays dead)."""

    def __init__(self, scratch: Path, n_workers: int = 2):
        self.scratch = scratch
        info = scratch / f"scheduler-{time.monotonic_ns()}.json"
        self.scheduler = Child([sys.executable, "-m", "distributed.cli.dask_scheduler",
                                "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                "--scheduler-file", str(info)], scratch)
        self.workers: list[Child] = []
        end = time.monotonic() + 60
        while not (info.exists() and info.stat().st_size):
            if self.scheduler.p.poll() is not None or time.monotonic() > end:
                self.close()
                raise RuntimeError("the Dask scheduler did not start: " +
                                   _last_line(self.scheduler.text()))
            time.sleep(0.05)
        self.address = json.loads(info.read_text())["address"]
        self.add_workers(n_workers)

    def add_workers(self, n: int) -> None:
        """``n`` more workers, once the scheduler counts them (those killed are not)."""
        self.workers += [Child([sys.executable, "-m", "distributed.cli.dask_worker",
                                self.address, "--nthreads", "1", "--no-nanny",
                                "--no-dashboard"], self.scratch) for _ in range(n)]
        live = sum(w.p.poll() is None for w in self.workers)
        from distributed import Client
        with Client(self.address, timeout="30s") as client:
            client.wait_for_workers(live, timeout=PHASE_TIMEOUT_S)

    def kill_workers(self) -> None:
        for w in self.workers:
            w.kill()

    def kill_scheduler(self) -> None:
        self.scheduler.kill()

    def close(self) -> None:
        for c in [*self.workers, self.scheduler]:
            c.kill()


def _records(out: Path) -> dict:
    """The campaign's index records by case id."""
    path = out / "index.jsonl"
    if not path.exists():
        return {}
    recs = {}
    for line in path.read_text().splitlines():
        try:
            r = json.loads(line)
        except ValueError:                       # a line cut by the kill
            continue
        recs[r["case_id"]] = r
    return recs


def _lost_run(scratch: Path, cluster: Cluster, camp: Path, out: Path, resume: bool,
              kill: str) -> str | None:
    """A campaign on ``cluster``, whose ``kill`` (``scheduler`` or ``workers``) is killed
    once one more case is in the index; None if it then stops with exit 2 and one line
    within `CLUSTER_EXIT_S`."""
    before = len(_records(out))
    args = ["campaign", camp, "--out", out, "--scheduler", cluster.address]
    child = hammerlab(args + (["--resume"] if resume else []), scratch)
    try:
        why = _poll(lambda: len(_records(out)) > before, child, PHASE_TIMEOUT_S)
        if why:
            return f"campaign before the {kill} loss: {why}"
        getattr(cluster, f"kill_{kill}")()
        rc = child.wait(CLUSTER_EXIT_S)
        if rc is None:
            return f"campaign still running {CLUSTER_EXIT_S:g} s after its {kill} loss"
        if rc == 0 and len(_records(out)) >= N_CASES:
            return f"{kill} loss: the campaign finished before the loss (too fast)"
        lines = [ln for ln in child.text().splitlines()
                 if ln.strip() and not ln.startswith("campaign ")]
        if rc != 2 or len(lines) != 1 or not lines[0].startswith("hammerlab: error:"):
            return (f"{kill} loss: exit {rc} and {len(lines)} lines besides the "
                    f"progress: {_last_line(chr(10).join(lines))}")
        if "--resume" not in lines[0]:
            return f"{kill} loss: the line does not say how to go on: {lines[0][:120]}"
        if len(_records(out)) >= N_CASES:
            return f"{kill} loss: every case was in the index after the loss"
        return None
    finally:
        child.kill()


def _reference(camp: Path, scratch: Path) -> dict:
    """The index records of the campaign run whole, serially, by a real command."""
    child = hammerlab(["campaign", camp, "--out", scratch / "alone", "--workers", 1], scratch)
    rc = child.wait(PHASE_TIMEOUT_S)
    child.kill()
    return _records(scratch / "alone") if rc == 0 else {}


def dask_loss(scratch: Path) -> str | None:
    """A campaign loses every worker, is resumed, loses its scheduler, is resumed on a
    new cluster and completes; every case's modes are those of the campaign run whole,
    serially."""
    camp = scratch / "lost.yaml"
    camp.write_text(CAMPAIGN)
    out = scratch / "camp"
    cluster = Cluster(scratch)
    try:
        why = _lost_run(scratch, cluster, camp, out, False, "workers")
        if why:
            return why
        # The same scheduler with one new worker: the cases now run one at a time, so
        # when the next lands in the index at least two are still to run, and the
        # scheduler's loss cannot come after the campaign's end (2 workers finished the
        # last 2 cases together, and the campaign exited 0 before the kill: 1 CI run in 4).
        cluster.add_workers(1)
        why = _lost_run(scratch, cluster, camp, out, True, "scheduler")
        if why:
            return why
    finally:
        cluster.close()
    cluster = Cluster(scratch)
    try:
        child = hammerlab(["campaign", camp, "--out", out, "--resume",
                           "--scheduler", cluster.address], scratch)
        rc = child.wait(PHASE_TIMEOUT_S)
        text = child.text()
        child.kill()
    finally:
        cluster.close()
    if rc != 0:
        return f"resume after the losses: exit {rc}: {_last_line(text)}"
    recs = _records(out)
    if len(recs) != N_CASES or any(r["status"] != "done" for r in recs.values()):
        return f"resume after the losses: {len(recs)} of {N_CASES} cases in the index, " \
               f"{sum(r['status'] == 'done' for r in recs.values())} done"
    want = _reference(camp, scratch)
    if set(want) != set(recs):
        return "the campaign run whole has other cases than the resumed one"
    for cid, rec in want.items():
        if recs[cid]["modes"] != rec["modes"]:
            return f"case {cid}: the resumed campaign's modes differ from the whole run's"
    return None


def campaign_parent_kill(scratch: Path) -> str | None:
    """A campaign on 2 local workers killed with SIGKILL once a case is in its index:
    the workers, the fork server and the resource tracker go with it."""
    camp = scratch / "lost.yaml"
    camp.write_text(CAMPAIGN)
    out = scratch / "camp"
    child = hammerlab(["campaign", camp, "--out", out, "--workers", 2], scratch)
    watched: dict = {}

    def started() -> bool:
        for pid in proc.descendants(child.p.pid):
            watched.setdefault(pid, proc._cmdline(pid))
        return len(watched) >= 2 and bool(_records(out))
    return _kill_once(child, started, watched, "campaign on local workers killed")


def no_scheduler(scratch: Path) -> str | None:
    """A campaign pointed at an address where no Dask scheduler listens: one line, exit
    2, within the client's connection time and the command's start."""
    camp = scratch / "lost.yaml"
    camp.write_text(CAMPAIGN)
    child = hammerlab(["campaign", camp, "--out", scratch / "camp", "--scheduler",
                       "tcp://127.0.0.1:9"], scratch)
    try:
        rc = child.wait(CLUSTER_EXIT_S + 20)
        if rc is None:
            return f"still running {CLUSTER_EXIT_S + 20:g} s after its start"
        lines = [ln for ln in child.text().splitlines() if ln.strip()]
        if rc != 2 or len(lines) != 1 or "no Dask scheduler" not in lines[0]:
            return f"exit {rc}, {len(lines)} lines: {_last_line(child.text())}"
        return None
    finally:
        child.kill()


CASES: list[tuple[str, Callable[[Path], str | None]]] = [
    ("campaign parent SIGKILL on local workers", campaign_parent_kill),
    ("campaign: no Dask scheduler at the address", no_scheduler),
    ("survey parent SIGKILL while measuring",
     lambda d: survey_parent_kill(d, "measuring")),
    ("survey parent SIGKILL while identifying",
     lambda d: survey_parent_kill(d, "identifying")),
    ("survey parent SIGKILL while plotting",
     lambda d: survey_parent_kill(d, "plotting")),
    ("campaign: Dask workers lost, scheduler lost, resumed", dask_loss),
]
