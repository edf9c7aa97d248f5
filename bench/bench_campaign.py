"""Campaign throughput: serial vs local workers, and the runner's peak memory.

    python bench/bench_campaign.py                  # 50 test3 cases (4 x 20 hits), serial + 2 workers
    python bench/bench_campaign.py --cases 1000     # 1,000 cases on 2 workers (about 6-8 min)

Cases are test3 with ``repeats: N`` (seeds 1..N). Each mode runs in a fresh child process
so that the runner's peak RSS (``resource.getrusage(RUSAGE_SELF).ru_maxrss``) is its own:
in the parallel mode the runner only schedules and indexes, so its peak should be flat in
the number of cases. The ratio printed is the speed-up over the serial run of the same
run; the target is >= 80 % of linear (speed-up >= 1.6 on 2 workers). The two runs' index
files are compared: they must be identical.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CAMPAIGN = """
name: bench
description: "benchmark: test3 repeated with seeds 1..{n}"
tests: [test3]
{set}
sweep:
  repeats: {n}
"""


def child(file: str, out: str, workers: int) -> None:
    from hammerlab.campaigns import load_campaign, run_campaign
    t0 = time.perf_counter()
    camp = load_campaign(file)
    t_load = time.perf_counter() - t0
    res = run_campaign(camp, out, workers=workers, progress_stream=open("/dev/null", "w"))
    print(json.dumps({"cases": res.total, "done": res.done, "failed": res.failed,
                      "load_s": t_load, "run_s": res.elapsed_s,
                      "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
                      }))


def run_mode(file: Path, out: Path, workers: int) -> dict:
    cmd = [sys.executable, __file__, "--child", str(file), str(out), str(workers)]
    # one BLAS thread everywhere: the serial baseline uses one core, as each worker does
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
           "MKL_NUM_THREADS": "1"}
    t0 = time.perf_counter()
    res = subprocess.run(cmd, capture_output=True, text=True, check=True, env=env)
    d = json.loads(res.stdout.strip().splitlines()[-1])
    d["wall_s"] = time.perf_counter() - t0
    recs = [json.loads(x) for x in (out / "index.jsonl").read_text().splitlines() if x]
    d["case_s"] = sum(r["elapsed_s"] for r in recs) / max(1, len(recs))
    d["cases_per_min"] = d["cases"] / d["run_s"] * 60
    return d


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=50)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--hits", type=int, default=None,
                    help="hits per run (default: test3's 20); runs stay at 4")
    ap.add_argument("--serial", action=argparse.BooleanOptionalAction, default=None,
                    help="also run serially (default: only when --cases <= 100)")
    ap.add_argument("--keep", default=None, help="keep the campaign folders here")
    ap.add_argument("--child", nargs=3, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        child(a.child[0], a.child[1], int(a.child[2]))
        return
    serial = a.serial if a.serial is not None else a.cases <= 100
    tmp = Path(a.keep) if a.keep else Path(tempfile.mkdtemp(prefix="bench_campaign_"))
    tmp.mkdir(parents=True, exist_ok=True)
    try:
        file = tmp / "bench.yaml"
        set_ = f"set: {{acquisition.hits_per_run: {a.hits}}}" if a.hits else ""
        file.write_text(CAMPAIGN.format(n=a.cases, set=set_))
        rows = {}
        if serial:
            rows["serial"] = run_mode(file, tmp / "serial", 1)
        rows[f"{a.workers} workers"] = run_mode(file, tmp / "parallel", a.workers)
        print(f"campaign of {a.cases} test3 cases (4 runs x {a.hits or 20} hits); load average "
              f"before: {os.getloadavg()[0]:.2f} (other users of the cores slow the workers)")
        print(f"{'mode':>10} {'cases':>6} {'run (s)':>8} {'cases/min':>10} "
              f"{'runner peak RSS (MiB)':>22} {'validate (s)':>12} {'s per case':>10}")
        for k, d in rows.items():
            print(f"{k:>10} {d['cases']:>6} {d['run_s']:>8.1f} {d['cases_per_min']:>10.1f} "
                  f"{d['peak_rss_mib']:>22.0f} "
                  f"{d['load_s']:>12.2f} {d['case_s']:>10.3f}")
        if serial:
            s, p = rows["serial"], rows[f"{a.workers} workers"]
            speed = s["run_s"] / p["run_s"]
            print(f"speed-up {speed:.2f} on {a.workers} workers = {speed / a.workers:.0%} of "
                  f"linear (target >= 80 %)")
            same = (tmp / "serial" / "index.csv").read_text() == \
                   (tmp / "parallel" / "index.csv").read_text()
            print(f"serial and parallel index.csv identical: {same}")
        for k, d in rows.items():
            if d["failed"]:
                print(f"WARNING: {d['failed']} failed cases in mode {k}")
    finally:
        if not a.keep:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
