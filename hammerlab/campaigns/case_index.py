"""The campaign index: what survives a crash, and the table a reviewer reads.

``DIR/index.jsonl`` is the durable record. Only the parent process writes it, one JSON
object per finished case, appended with flush + fsync before the next case is counted, so
``kill -9`` can lose at most the record being written, never an earlier one. A torn last
line (no newline) is ignored on reading and cut off before the next append. A case may
appear more than once (a failed case retried by ``--resume``); the last record wins.

``DIR/index.csv`` is regenerated from it after every record, atomically (temp file +
os.replace): one row per planned case in plan order, with its swept parameters as written,
status, error and per table mode ``mode_<experiment Hz>_hz_mean`` / ``_hz_std`` /
``_damping_ratio_mean`` / ``_damping_ratio_std``. It holds no timings, so an interrupted
and resumed campaign gives the same file as an uninterrupted one.
"""

from __future__ import annotations

import csv
import io
import contextlib
import json
import os
from pathlib import Path

from ..atomic import atomic_path

INDEX_JSONL = "index.jsonl"
INDEX_CSV = "index.csv"
PLAN_JSON = "campaign.json"
STATS = ("hz_mean", "hz_std", "damping_ratio_mean", "damping_ratio_std")


def mode_prefix(experiment_hz: float) -> str:
    """Column prefix of a table mode, named by its experiment frequency: ``mode_80``."""
    return f"mode_{experiment_hz:g}".replace(".", "p")


def atomic_write_text(path: Path, text: str) -> None:
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)


def read_records(path: Path) -> dict:
    """case_id -> last complete record of ``index.jsonl`` (a torn last line is skipped)."""
    out: dict = {}
    if not path.exists():
        return out
    with open(path, "rb") as fh:
        data = fh.read()
    for line in data.split(b"\n"):
        if not line.strip():
            continue
        try:
            rec = json.loads(line)
        except ValueError:
            continue                    # torn by a kill mid-write: that case reruns
        out[rec["case_id"]] = rec
    return out


class IndexWriter:
    """Append-only JSON-lines writer with fsync per record (parent process only)."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self._repair()
        self._fh = open(self.path, "ab")

    def _repair(self) -> None:
        """Cut a torn last line (a kill during the previous write) so appends stay valid."""
        if not self.path.exists():
            return
        with open(self.path, "rb+") as fh:
            data = fh.read()
            if data and not data.endswith(b"\n"):
                fh.truncate(data.rfind(b"\n") + 1)
                fh.flush()
                os.fsync(fh.fileno())

    def append(self, record: dict) -> None:
        line = json.dumps(record, sort_keys=True, allow_nan=False) + "\n"
        with self._named():
            self._fh.write(line.encode())
            self._fh.flush()
            os.fsync(self._fh.fileno())

    def close(self) -> None:
        with self._named():
            self._fh.close()

    @contextlib.contextmanager
    def _named(self):
        """An OSError of a write (a full disk: no file name of its own) names the index."""
        try:
            yield
        except OSError as exc:
            if exc.filename is not None or not exc.errno:
                raise
            raise OSError(exc.errno, exc.strerror, str(self.path)) from None


def csv_columns(swept, table) -> list[str]:
    cols = ["case_id", "study", "test", *swept, "status", "error"]
    for t in table:
        p = mode_prefix(t.experiment_hz)
        cols += [f"{p}_{s}" for s in STATS]
    return cols


def _cell(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)
    return str(v)


def _row_text(c, rec, swept, table) -> str:
    buf = io.StringIO()
    row = [c.case_id, c.study, c.test, *[_cell(c.params.get(k)) for k in swept]]
    if rec is None:
        row += ["pending", ""]
        modes = {}
    else:
        row += [rec["status"], rec.get("error", "")]
        modes = rec.get("modes", {})
    for t in table:
        m = modes.get(str(t.row), {})
        row += [_cell(m.get(s)) for s in STATS]
    csv.writer(buf, lineterminator="\n").writerow(row)
    return buf.getvalue()


def _header_text(swept, table) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(csv_columns(swept, table))
    return buf.getvalue()


def csv_text(cases, records: dict, swept, table) -> str:
    """The index table, one row per planned case (plan order)."""
    return _header_text(swept, table) + "".join(
        _row_text(c, records.get(c.case_id), swept, table) for c in cases)


class IndexTable:
    """`csv_text` kept up to date record by record: each case's row is formatted when its
    record arrives, so rewriting the table costs a join, not a pass over every record
    (the runner's CPU stays small next to its workers', docs/campaigns.md), and only the
    rows are kept, not the records."""

    def __init__(self, cases, records: dict, swept, table):
        self.swept, self.table = tuple(swept), tuple(table)
        self.header = _header_text(swept, table)
        self.cases = {c.case_id: c for c in cases}
        self.order = {c.case_id: i for i, c in enumerate(cases)}
        self.lines = [_row_text(c, records.get(c.case_id), swept, table) for c in cases]

    def update(self, rec: dict) -> None:
        i = self.order.get(rec["case_id"])
        if i is not None:
            self.lines[i] = _row_text(self.cases[rec["case_id"]], rec, self.swept, self.table)

    def text(self) -> str:
        return self.header + "".join(self.lines)


def write_plan(out_dir: Path, campaign) -> None:
    """``DIR/campaign.json``: the campaign's cases and parameters (for the report)."""
    plan = {"name": campaign.name, "description": campaign.description,
            "file": campaign.file, "table": campaign.table_path,
            "swept": list(campaign.swept), "store": campaign.store,
            "cases": [{"case_id": c.case_id, "study": c.study, "test": c.test,
                       "params": c.params, "overrides": c.overrides} for c in campaign.cases]}
    atomic_write_text(out_dir / PLAN_JSON, json.dumps(plan, indent=1, sort_keys=True) + "\n")
