"""Running a campaign: serially, on local worker processes, or on a Dask cluster.

All three call the same case function (`worker.run_case`) and differ only in who calls
it. The parent keeps a bounded number of cases in flight (2 per worker), records each
finished case in the index as it arrives (`index.IndexWriter`: fsync per record) and
keeps only index rows, never results, so its memory is flat in the number of cases.
"""

from __future__ import annotations

import json
import os
import sys
import time
from collections import deque
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path

from ..comparison.table import load_table
from ..errors import InputError
from .case_index import (INDEX_CSV, INDEX_JSONL, PLAN_JSON, IndexTable, IndexWriter,
                    atomic_write_text, read_records, write_plan)
from .worker import case_path, run_case

IN_FLIGHT_PER_WORKER = 2
CSV_REFRESH_S = 2.0
#: what one case's HDF5 file takes per store mode, for the free-space check before a
#: campaign starts: measured on test3 (4 runs x 20 hits; bench/bench_campaign.py prints
#: MB per case) full 9.8 MB, frf 0.95 MB, summary 0.10 MB, plus ~25 % margin
CASE_BYTES = {"full": 12e6, "frf": 1.2e6, "summary": 0.15e6}
#: a file of a mode keeps all that the modes after it keep
_STORE_RANK = {"full": 2, "frf": 1, "summary": 0}


@dataclass
class Outcome:
    out_dir: Path
    total: int
    skipped: int
    done: int
    failed: int
    elapsed_s: float


def default_out_dir(campaign) -> Path:
    return Path("results") / "campaigns" / campaign.name


def complete_ids(out_dir: Path, store: str = "full") -> set:
    """Cases already finished: a 'done' record and its HDF5 file present, stored in a mode
    that keeps at least what ``store`` asks for (a record without a mode is from before
    modes: ``full``). A campaign resumed with ``store: full`` reruns its ``frf`` cases."""
    recs = read_records(out_dir / INDEX_JSONL)
    want = _STORE_RANK.get(store, 2)
    return {cid for cid, r in recs.items()
            if r["status"] == "done" and _STORE_RANK.get(r.get("store", "full"), -1) >= want
            and case_path(out_dir, cid).exists()}


def prepare_out_dir(out_dir: Path, resume: bool, force: bool) -> None:
    """Without --resume an existing campaign folder is an error unless --force, which
    deletes only what a campaign wrote there (index, plan, the case files its index and
    plan name): a file of the user's in ``cases/`` stays."""
    exists = (out_dir / INDEX_JSONL).exists() or (out_dir / "cases").exists()
    if exists and not resume:
        if not force:
            raise InputError("campaign folder already holds results; use --resume to "
                             "finish it or --force to start over", key="--out",
                             value=str(out_dir))
        ours = _case_files(out_dir)
        for name in (INDEX_JSONL, INDEX_CSV, PLAN_JSON):
            (out_dir / name).unlink(missing_ok=True)
        cases = out_dir / "cases"
        if cases.is_dir() and not cases.is_symlink():
            for p in cases.iterdir():
                if p.name in ours and not p.is_dir():
                    p.unlink()
    (out_dir / "cases").mkdir(parents=True, exist_ok=True)


def _case_files(out_dir: Path) -> set:
    """Names of the case files the campaign in ``out_dir`` wrote: those of the cases its
    index records and its plan lists."""
    ids = set(read_records(out_dir / INDEX_JSONL))
    try:
        plan = json.loads((out_dir / PLAN_JSON).read_text(encoding="utf-8"))
        ids |= {str(c["case_id"]) for c in plan["cases"]}
    except (OSError, ValueError, KeyError, TypeError):
        pass
    return {case_path(out_dir, cid).name for cid in ids}


class Progress:
    """One status line on stderr: done, failed, rate, ETA (redrawn on a terminal)."""

    def __init__(self, name: str, total: int, stream=None, min_interval_s: float = 1.0):
        self.name, self.total = name, total
        self.stream = stream or sys.stderr
        self.tty = getattr(self.stream, "isatty", lambda: False)()
        self.t0 = time.perf_counter()
        self.done = self.failed = 0
        self._last = 0.0
        self.min_interval_s = min_interval_s

    def line(self) -> str:
        n = self.done + self.failed
        dt = time.perf_counter() - self.t0
        rate = n / dt * 60 if dt > 0 and n else 0.0
        eta = (self.total - n) / (rate / 60) if rate else float("nan")
        eta_txt = time.strftime("%H:%M:%S", time.gmtime(eta)) if eta == eta else "?"
        width = 24
        fill = int(width * n / self.total) if self.total else width
        return (f"campaign {self.name}: [{'#' * fill}{'.' * (width - fill)}] {n}/{self.total} "
                f"({self.done} done, {self.failed} failed) {rate:.1f} cases/min, ETA {eta_txt}")

    def update(self, status: str, force: bool = False) -> None:
        if status == "done":
            self.done += 1
        elif status == "failed":
            self.failed += 1
        now = time.perf_counter()
        last = self.done + self.failed == self.total
        if force or last or now - self._last >= self.min_interval_s:
            self._last = now
            if self.tty:
                self.stream.write("\r" + self.line() + ("\n" if last else ""))
            else:
                self.stream.write(self.line() + "\n")
            self.stream.flush()


def _serial(payloads, out_dir):
    for p in payloads:
        yield run_case(p, out_dir)


def _bounded(submit, payloads, n_workers, out_dir):
    """Submit at most IN_FLIGHT_PER_WORKER x workers cases; yield results as they finish."""
    queue = deque(payloads)
    pending = set()
    limit = max(1, IN_FLIGHT_PER_WORKER * n_workers)
    try:
        while queue or pending:
            while queue and len(pending) < limit:
                pending.add(submit(queue.popleft()))
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in finished:
                yield f.result()
    finally:
        for f in pending:
            f.cancel()


#: the start methods of the local worker processes, the first one this system has is used:
#: forkserver (Linux, macOS; workers forked from a clean server process, so they inherit no
#: threads or locks of the campaign process), else spawn (every system)
START_METHODS = ("forkserver", "spawn")


def _context():
    """The multiprocessing context of the local workers (`START_METHODS`). Workers inherit
    the environment (`hammerlab.entry` sets one BLAS thread per process there)."""
    import multiprocessing as mp
    have = mp.get_all_start_methods()
    return mp.get_context(next(m for m in START_METHODS if m in have))


def _local(payloads, out_dir, n_workers):
    from ..lifeline import pool_worker
    ex = ProcessPoolExecutor(max_workers=n_workers, mp_context=_context(),
                             initializer=pool_worker, initargs=(os.getpid(),))
    try:
        yield from _bounded(lambda p: ex.submit(run_case, p, str(out_dir)), payloads,
                            n_workers, out_dir)
    finally:
        ex.shutdown(wait=True, cancel_futures=True)


#: s a campaign waits for a Dask cluster that stopped answering (its scheduler gone or
#: unreachable) or that has no worker left, before it stops with one line (exit 2); the
#: cases finished so far are in the index, and ``--resume`` runs the rest
CLUSTER_LOST_S = 10.0
#: s between two looks at the cluster while no case finishes, and the most one look takes
CLUSTER_POLL_S = 0.5
CLUSTER_ASK_S = 2.0


def _cluster_lost(address: str, what: str) -> InputError:
    return InputError(f"{what}; the finished cases are kept in the index: start the "
                      f"cluster again and rerun with --resume", key="--scheduler",
                      value=address)


def _dask(payloads, out_dir, address):
    """The same case function on a Dask distributed cluster (``dask scheduler`` +
    ``dask worker``). Workers write the HDF5 files, so ``out_dir`` must be a path the
    workers see (same machine or a shared file system). A scheduler that stops answering,
    or a cluster without a worker, for `CLUSTER_LOST_S` is one `InputError` (exit 2)."""
    from distributed import Client, wait as wait_any
    from concurrent.futures import CancelledError   # what Dask's cancelled futures are
    quiet = _QuietDask()
    try:
        client = Client(address, timeout=f"{CLUSTER_LOST_S:g}s")
    except (OSError, TimeoutError):
        quiet.restore()
        raise _cluster_lost(address, f"no Dask scheduler answered within "
                                     f"{CLUSTER_LOST_S:g} s") from None
    try:
        n_workers = max(1, sum(w.get("nthreads", 1) for w in
                               client.scheduler_info()["workers"].values()))
        queue = deque(payloads)
        pending = set()
        limit = IN_FLIGHT_PER_WORKER * n_workers
        quiet_since = time.monotonic()

        def submit(p):
            return client.submit(run_case, p, str(out_dir), key=f"hammerlab-case-{p['case_id']}",
                                 pure=False, retries=0)
        while queue or pending:
            while queue and len(pending) < limit:
                pending.add(submit(queue.popleft()))
            try:
                finished, pending = wait_any(pending, timeout=CLUSTER_POLL_S,
                                             return_when="FIRST_COMPLETED")
            except TimeoutError:
                finished = ()
            except CancelledError:
                raise _cluster_lost(address, "lost the Dask scheduler") from None
            got = 0
            for fut in finished:
                res = _fetch(fut, address)
                if res is NOT_FETCHED:
                    pending.add(fut)
                    continue
                fut.release()
                got += 1
                yield res
            if got:
                quiet_since = time.monotonic()
                continue
            lost = _cluster_trouble(client)
            if lost is None:
                quiet_since = time.monotonic()
            elif time.monotonic() - quiet_since >= CLUSTER_LOST_S:
                raise _cluster_lost(address, f"{lost} for {CLUSTER_LOST_S:g} s")
    finally:
        _close(client)
        quiet.restore()


#: what `_fetch` returns for a case whose result could not be fetched in time
NOT_FETCHED = object()


def _fetch(fut, address: str):
    """A finished Dask case's result, or `NOT_FETCHED` if it does not come within
    `CLUSTER_ASK_S`: a result held by a worker that died since cannot be fetched until
    the cluster has run the case again, and waiting on it without a timeout hung the
    campaign once every worker was gone (1 run in 2 on loaded cores). The caller puts
    such a case back among the pending ones, where the cluster checks judge it.

    The wait is on a daemon thread, not ``Future.result(timeout=...)``: a timeout raised
    through that call's traceback shortening left Python 3.11.7's AST recursion counter
    off in the thread that caught it, so a later import compiled from source failed with
    SystemError (seen under pytest). A thread left waiting ends with the client."""
    import threading
    from concurrent.futures import CancelledError   # what Dask's cancelled futures are
    box: dict = {}

    def wait() -> None:
        try:
            box["result"] = fut.result()
        except BaseException as exc:     # reported by the caller's thread below
            box["error"] = exc
    t = threading.Thread(target=wait, name="hammerlab-fetch", daemon=True)
    t.start()
    t.join(CLUSTER_ASK_S)
    if "result" in box:
        return box["result"]
    exc = box.get("error")
    if exc is None:
        return NOT_FETCHED
    if isinstance(exc, CancelledError):
        raise _cluster_lost(address, "lost the Dask scheduler") from None
    raise _cluster_lost(address, f"the Dask cluster failed a case "
                                 f"({type(exc).__name__})") from None


class _QuietDask:
    """Dask's own log records off while a campaign is its client: a lost scheduler makes
    the client log its reconnection and closing tracebacks, and the campaign says what
    happened in its one line instead."""

    def __init__(self):
        import logging
        names = [n for n in logging.root.manager.loggerDict
                 if n == "distributed" or n.startswith("distributed.")]
        self.loggers = [(lg, lg.disabled) for lg in map(logging.getLogger, names)]
        for lg, _ in self.loggers:
            lg.disabled = True

    def restore(self) -> None:
        for lg, was in self.loggers:
            lg.disabled = was


def _cluster_trouble(client) -> str | None:
    """What keeps the cluster from running cases (no scheduler, no worker), or None."""
    if client.status != "running":
        return "lost the Dask scheduler"
    try:
        workers = client.nthreads(callback_timeout=CLUSTER_ASK_S)
    except Exception:                        # the scheduler went away while asked
        return "lost the Dask scheduler"
    return None if workers else "no Dask worker left"


def _close(client) -> None:
    """Close the client without waiting on a scheduler that is gone."""
    try:
        client.close(timeout=CLUSTER_POLL_S)
    except Exception:                        # nothing left to close properly
        pass


def run_campaign(campaign, out_dir: str | Path | None = None, workers: int | None = None,
                 scheduler: str | None = None, resume: bool = False, force: bool = False,
                 progress_stream=None) -> Outcome:
    """Run (or finish, with ``resume``) a campaign; every finished case is indexed at once.

    ``workers`` = 1 runs in this process; more use a local process pool; ``scheduler``
    (``tcp://host:port``) sends the cases to an existing Dask cluster instead.
    """
    t0 = time.perf_counter()
    out_dir = Path(out_dir) if out_dir is not None else default_out_dir(campaign)
    workers = workers or os.cpu_count() or 1
    if workers < 1:
        raise InputError("must be at least 1", key="--workers", value=workers)
    from .. import outputs
    store = getattr(campaign, "store", "frf")
    outputs.prepare_root(out_dir, CASE_BYTES.get(store, CASE_BYTES["full"]) * len(campaign.cases))
    for name in ("cases", INDEX_JSONL, INDEX_CSV, PLAN_JSON, ".lock"):
        if (out_dir / name).is_symlink():
            raise InputError("is a symbolic link; hammerlab does not write through links in "
                             "a campaign folder", key="--out", value=str(out_dir / name))
    lock = _lock(out_dir)
    try:
        return _run_locked(campaign, out_dir, workers, scheduler, resume, force,
                           progress_stream, t0)
    finally:
        lock.close()


def _lock(out_dir: Path):
    """An exclusive lock on DIR/.lock: two campaigns never write one folder at once
    (released by the OS if the process dies, even by kill -9)."""
    import fcntl
    fh = open(out_dir / ".lock", "w")
    try:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        fh.close()
        raise InputError("another hammerlab campaign is running in this folder",
                         key="--out", value=str(out_dir)) from None
    return fh


def _run_locked(campaign, out_dir, workers, scheduler, resume, force, progress_stream, t0):
    prepare_out_dir(out_dir, resume, force)
    for tmp in (out_dir / "cases").glob(".*.partial"):
        tmp.unlink(missing_ok=True)             # a worker killed while writing its file
    write_plan(out_dir, campaign)
    table = load_table(campaign.table_path or None)
    store = getattr(campaign, "store", "frf")
    done_ids = complete_ids(out_dir, store) if resume else set()
    todo = [{**c.payload(), "store": store} for c in campaign.cases
            if c.case_id not in done_ids]
    index = IndexTable(campaign.cases, read_records(out_dir / INDEX_JSONL), campaign.swept,
                       table)
    writer = IndexWriter(out_dir / INDEX_JSONL)
    csv_path = out_dir / INDEX_CSV
    interval = [CSV_REFRESH_S]

    def refresh_csv():
        # at most every CSV_REFRESH_S, and never more than ~5 % of the runner's time (a
        # 10,000-case table is ~7 MB to write and fsync)
        t = time.perf_counter()
        atomic_write_text(csv_path, index.text())
        interval[0] = max(CSV_REFRESH_S, 20 * (time.perf_counter() - t))

    prog = Progress(campaign.name, len(todo), progress_stream)
    done = failed = 0
    where = str(out_dir.resolve())              # workers may run in another folder
    if scheduler:
        stream = _dask(todo, where, scheduler)
    elif workers == 1 or len(todo) <= 1:
        stream = _serial(todo, where)
    else:
        stream = _local(todo, where, min(workers, len(todo)))
    last_csv = time.perf_counter()
    try:
        refresh_csv()
        for res in stream:
            writer.append(res)                       # durable before it is counted
            index.update(res)
            done += res["status"] == "done"
            failed += res["status"] == "failed"
            prog.update(res["status"])
            if time.perf_counter() - last_csv >= interval[0]:
                refresh_csv()
                last_csv = time.perf_counter()
    finally:
        if hasattr(stream, "close"):
            stream.close()
        writer.close()
        refresh_csv()
    if not todo:
        prog.stream.write(f"campaign {campaign.name}: all {len(campaign.cases)} cases "
                          f"already complete\n")
    return Outcome(out_dir, len(campaign.cases), len(campaign.cases) - len(todo), done,
                   failed, time.perf_counter() - t0)
