"""Campaigns: same numbers serially, on local workers and on a Dask cluster;
workers spawned where forkserver is missing; resume after kill -9; failing cases
recorded; bad campaign files rejected before running.

Cases are short test3 runs (1-2 runs of 3-10 hits) to keep the file quick on 2 cores.
"""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hammerlab.campaigns import load_campaign, run_campaign
from hammerlab.campaigns.case_index import INDEX_JSONL
from hammerlab.cli import main
from hammerlab.export.hdf5 import read_result

TINY = """
name: tiny
studies:
  - name: seeds
    tests: [test3]
    set: {acquisition.runs: 1, acquisition.hits_per_run: 3}
    sweep:
      grid:
        sensor.model: [CA-YD-106, CA-YD-117]
      repeats: 2
"""


def write(tmp_path: Path, text: str, name: str = "camp.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def index_rows(out: Path) -> list[dict]:
    with open(out / "index.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def test_case_ids_are_stable_and_distinct(tmp_path):
    camp = load_campaign(write(tmp_path, TINY))
    again = load_campaign(write(tmp_path, TINY, "other.yaml"))
    ids = [c.case_id for c in camp.cases]
    assert len(camp.cases) == 4 and len(set(ids)) == 4
    assert ids == [c.case_id for c in again.cases]
    assert camp.swept == ("sensor.model", "seed")


def test_serial_local_workers_and_dask_give_identical_results(tmp_path):
    distributed = pytest.importorskip("distributed")
    camp = load_campaign(write(tmp_path, TINY))
    run_campaign(camp, tmp_path / "serial", workers=1)
    run_campaign(camp, tmp_path / "local", workers=2)
    with distributed.LocalCluster(n_workers=1, processes=True, threads_per_worker=1,
                                  dashboard_address=None) as cluster:
        run_campaign(camp, tmp_path / "dask", scheduler=cluster.scheduler_address)
    serial = index_rows(tmp_path / "serial")
    assert [r["status"] for r in serial] == ["done"] * 4
    assert any(r["mode_872_hz_mean"] for r in serial)
    assert index_rows(tmp_path / "local") == serial
    assert index_rows(tmp_path / "dask") == serial
    for r in serial:
        assert (tmp_path / "dask" / "cases" / f"{r['case_id']}.h5").exists()


def test_where_forkserver_is_missing_the_workers_are_spawned_with_the_same_numbers(
        tmp_path, monkeypatch):
    """A system without forkserver (Windows has only spawn): the local workers are
    started with spawn and give the serial run's index."""
    import multiprocessing as mp
    from concurrent import futures

    from hammerlab.campaigns import runner
    monkeypatch.setattr(mp, "get_all_start_methods", lambda: ["spawn"])
    methods = []
    real_pool = futures.ProcessPoolExecutor

    def pool(*args, mp_context=None, **kw):
        methods.append(mp_context.get_start_method())
        return real_pool(*args, mp_context=mp_context, **kw)
    monkeypatch.setattr(runner, "ProcessPoolExecutor", pool)
    camp = load_campaign(write(tmp_path, TINY))
    run_campaign(camp, tmp_path / "serial", workers=1)
    run_campaign(camp, tmp_path / "spawned", workers=2)
    assert methods == ["spawn"]
    assert index_rows(tmp_path / "spawned") == index_rows(tmp_path / "serial")


def test_resume_after_sigkill_loses_nothing(tmp_path):
    text = TINY.replace("hits_per_run: 3}", "hits_per_run: 10, acquisition.runs: 2}") \
               .replace("acquisition.runs: 1, ", "").replace("repeats: 2", "repeats: 3")
    file = write(tmp_path, text)
    camp = load_campaign(file)
    n = len(camp.cases)
    run_campaign(camp, tmp_path / "whole", workers=1)
    out = tmp_path / "killed"
    cmd = [sys.executable, "-c", "from hammerlab.cli import main; main()", "campaign",
           str(file), "--out", str(out), "--workers", "1"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    jsonl = out / INDEX_JSONL
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and proc.poll() is None:
        if jsonl.exists() and jsonl.read_bytes().count(b"\n") >= 1:
            break
        time.sleep(0.01)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    indexed = jsonl.read_bytes().count(b"\n")
    assert 1 <= indexed < n, "the kill did not land mid-campaign"
    res = subprocess.run(cmd + ["--resume"], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    rows = index_rows(out)
    assert [r["case_id"] for r in rows] == [c.case_id for c in camp.cases]   # no dup/miss
    assert rows == index_rows(tmp_path / "whole")
    for r in rows:
        stored = read_result(out / "cases" / f"{r['case_id']}.h5")
        assert stored is not None
    assert not list((out / "cases").glob(".*")), "temporary files left behind"


def test_failing_case_is_recorded_and_others_run(tmp_path, capsys):
    # a 100 % double-hit probability rejects every hit: the run gives up at max_hits_per_run
    file = write(tmp_path, """
name: failing
tests: [test3]
set: {acquisition.runs: 1, acquisition.hits_per_run: 3, acquisition.max_hits_per_run: 3}
sweep:
  grid:
    hammer.double_hit_probability: [0.0, 1.0, 0.01]
""")
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as exc:
        main(["campaign", str(file), "--out", str(out), "--workers", "2"])
    assert exc.value.code == 1
    rows = index_rows(out)
    assert [r["status"] for r in rows] == ["done", "failed", "done"]
    assert "max_hits_per_run" in rows[1]["error"]
    assert rows[0]["error"] == rows[2]["error"] == ""
    recs = [json.loads(x) for x in (out / INDEX_JSONL).read_text().splitlines()]
    assert sorted(r["status"] for r in recs) == ["done", "done", "failed"]
    rep_dir = tmp_path / "report"
    main_code = None
    try:
        main(["campaign-report", str(out), "--out", str(rep_dir)])
    except SystemExit as e:
        main_code = e.code
    assert main_code == 0
    assert (rep_dir / "modes.csv").exists() and (rep_dir / "error_by_mode.png").exists()


BAD = {
    "unknown key path": ("""
name: bad
tests: [test3]
sweep: {grid: {sensor.modle: [CA-YD-106]}}
""", "sweep.grid.sensor.modle"),
    "unknown stage key path": ("""
name: bad
tests: [test3]
sweep: {grid: {stage.bearings.coarse_vertical.stifness: [60 N/um]}}
""", "sweep.grid.stage.bearings.coarse_vertical.stifness"),
    "empty sweep": ("""
name: bad
tests: [test3]
sweep: {}
""", "sweep"),
    "empty grid list": ("""
name: bad
tests: [test3]
sweep: {grid: {pose.x: []}}
""", "sweep.grid.pose.x"),
    "negative std": ("""
name: bad
tests: [test3]
sweep:
  random:
    draws: 3
    seed: 1
    parameters:
      stage.bearings.coarse_vertical.stiffness: {distribution: normal, mean: 75 N/um, std: -5 N/um}
""", "sweep.random.parameters.stage.bearings.coarse_vertical.stiffness.std"),
    "bad value for a real key": ("""
name: bad
tests: [test3]
sweep: {grid: {sensor.model: [CA-YD-106, CA-YD-999]}}
""", "sweep.grid.sensor.model"),
}


@pytest.mark.parametrize("what", list(BAD))
def test_bad_campaign_file_is_one_line_exit_2_nothing_written(tmp_path, capsys, what):
    text, key = BAD[what]
    file = write(tmp_path, text)
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as exc:
        main(["campaign", str(file), "--out", str(out)])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert str(file) in err and key in err and "(got " in err
    assert not out.exists()


def test_existing_folder_needs_resume_or_force(tmp_path, capsys):
    file = write(tmp_path, TINY.replace("repeats: 2", "repeats: 1")
                 .replace("[CA-YD-106, CA-YD-117]", "[CA-YD-117]"))
    out = tmp_path / "out"
    main_args = ["campaign", str(file), "--out", str(out), "--workers", "1"]
    with pytest.raises(SystemExit) as exc:
        main(main_args)
    assert exc.value.code == 0
    capsys.readouterr()
    with pytest.raises(SystemExit) as exc:
        main(main_args)
    assert exc.value.code == 2 and "--resume" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        main(main_args + ["--resume"])
    assert exc.value.code == 0 and "already complete" in capsys.readouterr().err
