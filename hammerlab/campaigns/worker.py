"""The case function: one campaign case, run wherever a worker is (in-process, a local
worker process or a Dask worker). It writes the case's HDF5 file and returns a small dict.

Nothing here depends on where it runs: the seed is part of the case config, so the
numbers of a case are the same serially, on local workers or on a Dask cluster.
"""

from __future__ import annotations

import dataclasses
import math
import time
import traceback
from collections import OrderedDict
from pathlib import Path


def case_path(out_dir: str | Path, case_id: str) -> Path:
    """Where the HDF5 file of a case lives: ``DIR/cases/<case_id>.h5``."""
    return Path(out_dir) / "cases" / f"{case_id}.h5"


def _num(x):
    """float, or None for a missing / NaN value (JSON has no NaN)."""
    if x is None:
        return None
    x = float(x)
    return None if math.isnan(x) else x


def mode_values(summary) -> dict:
    """Per matched table row: picked frequency and damping (mean/std over runs).

    When several channels match the same row, the first channel's pick is kept (the
    seven tests of the paper have one response channel each).
    """
    out = {}
    for row in summary:
        r = row.table_row
        if r is None or str(r) in out:
            continue
        out[str(r)] = {"hz_mean": _num(row.peak_hz_mean), "hz_std": _num(row.peak_hz_std),
                       "damping_ratio_mean": _num(row.damping_ratio_mean),
                       "damping_ratio_std": _num(row.damping_ratio_std)}
    return out


_NOMINAL: dict = {}


def nominal_model(test: str):
    """The nominal model of a campaign's test (the test config without the campaign's
    settings) and its table rows: every case's modes keep the row of their MAC-tracked
    nominal mode (`comparison.matching.track`), so modes that cross in frequency between
    cases are not averaged together. Built once per test and process."""
    if test not in _NOMINAL:
        from ..comparison.matching import assign_rows
        from ..comparison.table import load_table
        from ..structure.modal import modes
        from ..structure.model import assemble
        from ..virtual_test.chain import stage_with_sensors
        from ..virtual_test.config import load_test
        spec = load_test(test)
        m = modes(assemble(stage_with_sensors(spec)))
        _NOMINAL[test] = (m, assign_rows(load_table(spec.table_path), m, rows=spec.table_rows))
    return _NOMINAL[test]


#: chains kept per worker process (`chain_for`): distinct stage/sensor/DAQ configs
CHAIN_CACHE_SIZE = 8
_CHAINS: "OrderedDict[str, object]" = OrderedDict()


def chain_for(spec):
    """The case's chain (model, modes, transfer functions, DAQ), built once per distinct
    `spec.chain_key` in this process and reused (with the case's own spec) by every case
    that differs only in seed, hits, noise or processing. Least recently used first out."""
    from ..virtual_test.chain import build_chain
    from .spec import chain_key
    key = chain_key(spec)
    chain = _CHAINS.get(key)
    if chain is None:
        chain = build_chain(spec)
        _CHAINS[key] = chain
        while len(_CHAINS) > CHAIN_CACHE_SIZE:
            _CHAINS.popitem(last=False)
    else:
        _CHAINS.move_to_end(key)
    return chain if chain.spec is spec else dataclasses.replace(chain, spec=spec)


def run_case(payload: dict, out_dir: str) -> dict:
    """Run one case and write ``DIR/cases/<case_id>.h5``; never raises.

    ``payload["store"]`` (default ``frf``, docs/campaigns.md) says what the file keeps.
    Nothing is plotted. Returns ``{"case_id", "status": "done"|"failed", "error", "modes",
    "store", "elapsed_s", "cpu_s"}``: ``modes`` maps table row (as text) -> picked
    frequency/damping statistics; ``cpu_s`` is the CPU time of the case's thread.
    """
    t0, c0 = time.perf_counter(), time.thread_time()
    cid = payload["case_id"]
    store = payload.get("store", "frf")
    try:
        from ..export.hdf5 import write_result
        from ..virtual_test.chain import run_test
        from ..virtual_test.config import load_test
        spec = load_test(payload["test"], payload["overrides"])
        result = run_test(spec, nominal=nominal_model(payload["test"]), chain=chain_for(spec))
        path = case_path(out_dir, cid)
        path.parent.mkdir(parents=True, exist_ok=True)
        write_result(result, path, store=store)
        return {"case_id": cid, "status": "done", "error": "",
                "modes": mode_values(result.summary), "store": store,
                "elapsed_s": time.perf_counter() - t0, "cpu_s": time.thread_time() - c0}
    except Exception as exc:                     # a failing case must not stop the campaign
        msg = f"{type(exc).__name__}: {exc}".replace("\n", " ")
        tb = traceback.extract_tb(exc.__traceback__)
        where = f" [{Path(tb[-1].filename).name}:{tb[-1].lineno}]" if tb else ""
        return {"case_id": cid, "status": "failed", "error": msg + where, "modes": {},
                "store": store, "elapsed_s": time.perf_counter() - t0,
                "cpu_s": time.thread_time() - c0}
