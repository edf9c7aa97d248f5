"""Campaign throughput, storage and scaling: serial vs 2 local workers vs a Dask cluster.

    python bench/bench_campaign.py                         # 100 cases, store full and frf, + Dask
    python bench/bench_campaign.py --cases 200 --reps 2    # interleaved twice, medians
    python bench/bench_campaign.py --store frf --no-dask   # one mode, local only
    python bench/bench_campaign.py --baseline none         # without goal 3's baseline

Cases are test3 as the paper runs it (4 runs x 20 hits) with a random campaign: the
vertical coarse-bearing stiffness drawn (normal, 10 %) and a new seed per case, so every
case has its own stage (no two share a chain: the worst case for the workers' chain
cache). Each run is a fresh child process, so that the runner's peak RSS
(``ru_maxrss``) and CPU are its own.

For every store mode (``--store``, the first is the baseline) the bench runs the campaign
serially (``--workers 1``, in the runner's process) and on 2 local workers, and with
``--dask`` on a Dask ``LocalCluster`` of 1 and of 2 single-threaded worker processes
(the last store mode; the cluster's start is not timed). The runs are interleaved (serial,
2 workers, next mode, ..., Dask 1, Dask 2; ``--reps`` times over, every other rep in the
reverse order), because the machine may be shared: a neighbour's load then slows the runs
compared alike. Goal 3's baseline runs first in the plan (``--baseline``, default
`BASELINE_REV`: the code measured at 208 cases/min, 48 min for 10k cases),
extracted from this repository's history with
``git archive`` and run on 2 workers with its own defaults (it has no store modes and keeps
every time record): the goal, 30 min where the baseline took 48, is a speed-up of at least
48/30 = 1.6 over it, measured here in the same run whatever the machine's speed. The
baseline does less per case than today's code (peak picking, no wide-band
identification) and stores more (its time records; campaigns default to ``store: frf``
since goal 2): the `full` row compares like with like on the storage side. Printed per run:
cases/min, CPU s per case (the case thread's CPU, from index.jsonl), the runner's own CPU
and peak RSS, MB per case file, and the time a 10,000-case campaign would take at that
rate (an extrapolation: no 10k campaign is run); then ratios against the baseline and the
scaling efficiency (speed-up from 1 to 2 workers / 2; target >= 90 %). The index files of
serial, local and Dask runs of a mode are compared: they must be identical.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CAMPAIGN = """
name: bench
description: "benchmark: test3 random campaign of {n} cases"
{store}
tests: [test3]
{set}
sweep:
  random:
    draws: {n}
    seed: 15
    parameters:
      stage.bearings.coarse_vertical.stiffness: {{distribution: normal, mean: 75 N/um, std: 10 %}}
      seed: {{distribution: uniform, low: 1, high: 1000000, integer: true}}
"""
TARGET_CASES = 10_000
#: goal 3's baseline: the code measured at 208 cases/min (48 min for 10k cases), the
#: last commit of wave 1. Its throughput on this machine, in the same run, is the yardstick:
#: 30 min on the issue's machine is 48/30 = 1.6x the baseline's cases/min here.
BASELINE_REV = "31d883f8dd2a23c30169b5008da08d198235a2cd"
BASELINE_CASES_PER_MIN = 208.0
TARGET_MIN = 30.0


def baseline_tree(rev: str, dest: Path) -> Path:
    """The package and configs of commit ``rev`` of this repository, extracted to ``dest``
    (``git archive``: the repository's own worktrees and index are not touched)."""
    repo = Path(__file__).resolve().parents[1]
    dest.mkdir(parents=True, exist_ok=True)
    try:
        arch = subprocess.run(["git", "-C", str(repo), "archive", "--format=tar", rev,
                               "hammerlab", "configs"], capture_output=True)
    except FileNotFoundError:
        raise SystemExit("bench: git is needed to extract the baseline commit "
                         "(or --baseline none)") from None
    if arch.returncode != 0:
        raise SystemExit(f"bench: cannot extract the baseline commit {rev} "
                         f"(a clone with its history is needed, or --baseline none): "
                         f"{arch.stderr.decode(errors='replace').strip()}")
    subprocess.run(["tar", "-x", "-C", str(dest)], input=arch.stdout, check=True)
    # its bytecode, as the current tree's is compiled by its first run
    subprocess.run([sys.executable, "-m", "compileall", "-q", str(dest / "hammerlab")],
                   check=True)
    return dest


def child(file: str, out: str, workers: int, dask: bool) -> None:
    from hammerlab.campaigns import load_campaign, run_campaign
    t0 = time.perf_counter()
    camp = load_campaign(file)
    t_load = time.perf_counter() - t0
    cpu0 = resource.getrusage(resource.RUSAGE_SELF)
    null = open(os.devnull, "w")
    if dask:
        from distributed import LocalCluster
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster:
            res = run_campaign(camp, out, scheduler=cluster.scheduler_address,
                               progress_stream=null)
    else:
        res = run_campaign(camp, out, workers=workers, progress_stream=null)
    cpu1 = resource.getrusage(resource.RUSAGE_SELF)
    print(json.dumps({"cases": res.total, "done": res.done, "failed": res.failed,
                      "load_s": t_load, "run_s": res.elapsed_s,
                      "runner_cpu_s": (cpu1.ru_utime + cpu1.ru_stime)
                      - (cpu0.ru_utime + cpu0.ru_stime),
                      "peak_rss_mib": cpu1.ru_maxrss / 1024}))


def _cpu_ticks():
    """(steal, total) CPU ticks of the machine so far (Linux /proc/stat), or None: the time
    a virtual machine's host gave the CPUs to others, which slows every run without
    showing in its load average or its own CPU time."""
    try:
        with open("/proc/stat") as fh:
            v = [int(x) for x in fh.readline().split()[1:9]]
    except (OSError, ValueError):
        return None
    return v[7], sum(v)


def run_mode(file: Path, out: Path, workers: int, dask: bool = False,
             tree: Path | None = None) -> dict:
    """One campaign run in a fresh child process; ``tree``: run the package found there
    (the baseline commit) instead of the installed one."""
    cmd = [sys.executable, os.path.abspath(__file__), "--child", str(file), str(out),
           str(workers), "dask" if dask else "local"]
    # one BLAS thread everywhere: the serial baseline uses one core, as each worker does
    from hammerlab.entry import SINGLE_THREAD_ENV
    env = {**os.environ, **SINGLE_THREAD_ENV}
    if tree is not None:
        env["PYTHONPATH"] = os.pathsep.join([str(tree)] + [p for p in [
            os.environ.get("PYTHONPATH")] if p])
    load0 = os.getloadavg()[0]
    ticks0 = _cpu_ticks()
    # from the campaign's own folder: a child started with `python -c` (the forkserver)
    # has the working directory first on its path, and would import the package of a
    # checkout it was started in instead of the one PYTHONPATH names
    res = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=file.parent)
    if res.returncode != 0:
        raise SystemExit(f"bench child failed ({' '.join(cmd)}):\n{res.stderr[-3000:]}")
    d = json.loads(res.stdout.strip().splitlines()[-1])
    ticks1 = _cpu_ticks()
    d["steal_pct"] = (100.0 * (ticks1[0] - ticks0[0]) / max(1, ticks1[1] - ticks0[1])
                      if ticks0 and ticks1 else float("nan"))
    recs = [json.loads(x) for x in (out / "index.jsonl").read_text().splitlines() if x]
    d["case_cpu_s"] = sum(r.get("cpu_s", 0.0) for r in recs) / max(1, len(recs))
    d["case_wall_s"] = sum(r["elapsed_s"] for r in recs) / max(1, len(recs))
    files = list((out / "cases").glob("*.h5"))
    d["mb_per_case"] = sum(f.stat().st_size for f in files) / max(1, len(files)) / 1e6
    d["cases_per_min"] = d["cases"] / d["run_s"] * 60
    d["target_min"] = TARGET_CASES / d["cases_per_min"]
    d["load_before"] = load0
    d["csv"] = (out / "index.csv").read_text()
    shutil.rmtree(out / "cases", ignore_errors=True)     # keep the disk free between runs
    return d


def _median(rows: list, key: str) -> float:
    return statistics.median(r[key] for r in rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=100)
    ap.add_argument("--store", default="full,frf",
                    help="comma-separated store modes; the first is the baseline")
    ap.add_argument("--hits", type=int, default=None,
                    help="hits per run (default: test3's 20); runs stay at 4")
    ap.add_argument("--reps", type=int, default=1, help="interleaved repetitions (medians)")
    ap.add_argument("--dask", action=argparse.BooleanOptionalAction, default=True,
                    help="also run on a Dask LocalCluster of 1 and 2 workers")
    ap.add_argument("--keep", default=None, help="keep the campaign folders here")
    ap.add_argument("--baseline", default=BASELINE_REV,
                    help="commit run as goal 3's baseline on 2 workers (default: the code "
                         "measured at 208 cases/min; 'none' to skip)")
    ap.add_argument("--child", nargs=4, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        child(a.child[0], a.child[1], int(a.child[2]), a.child[3] == "dask")
        return
    stores = [s.strip() for s in a.store.split(",") if s.strip()]
    tmp = (Path(a.keep) if a.keep else Path(tempfile.mkdtemp(prefix="bench_campaign_"))).resolve()
    tmp.mkdir(parents=True, exist_ok=True)
    plan = []                                      # (label, store, workers, dask)
    for s in stores:
        plan += [(f"{s} serial", s, 1, False), (f"{s} 2 workers", s, 2, False)]
    if a.dask:
        s = stores[-1]
        plan += [(f"{s} dask 1", s, 1, True), (f"{s} dask 2", s, 2, True)]
    base_tree = None
    use_baseline = a.baseline.lower() != "none"
    if use_baseline:
        # its own store default (the wave-1 code keeps every time record; it has no store
        # key), on the goal's 2 workers
        plan.insert(0, ("baseline 2 workers", None, 2, False))
    rows: dict = {label: [] for label, *_ in plan}
    try:
        if use_baseline:
            base_tree = baseline_tree(a.baseline, tmp / "baseline_tree")
        set_ = f"set: {{acquisition.hits_per_run: {a.hits}}}" if a.hits else ""
        files = {}
        for s in stores:
            files[s] = tmp / f"bench_{s}.yaml"
            files[s].write_text(CAMPAIGN.format(n=a.cases, set=set_, store=f"store: {s}"))
        files[None] = tmp / "bench_baseline.yaml"
        files[None].write_text(CAMPAIGN.format(n=a.cases, set=set_, store=""))
        for rep in range(a.reps):
            # every other rep in the reverse order: no run is always the first (the
            # coldest caches) or the last of a rep
            for label, s, w, dask in (plan if rep % 2 == 0 else plan[::-1]):
                out = tmp / f"{label.replace(' ', '_')}_{rep}"
                rows[label].append(run_mode(files[s], out, w, dask,
                                            base_tree if s is None else None))
                d = rows[label][-1]
                print(f"  rep {rep + 1} {label}: {d['cases_per_min']:.1f} cases/min, "
                      f"{d['case_cpu_s']:.3f} CPU s/case (load average before "
                      f"{d['load_before']:.2f}, CPU stolen by the host during the run "
                      f"{d['steal_pct']:.1f} %)", flush=True)
        hits = a.hits or 20
        print(f"\ncampaign of {a.cases} random test3 cases (4 runs x {hits} hits), "
              f"{a.reps} interleaved rep(s), medians; {os.cpu_count()} cores; 10k-case "
              f"times are extrapolated from these rates")
        head = (f"{'run':>18} {'cases/min':>9} {'CPU s/case':>10} {'wall s/case':>11} "
                f"{'runner CPU s':>12} {'runner RSS MiB':>14} {'MB/case':>8} "
                f"{'10k cases (min)':>15} {'validate s':>10}")
        print(head)
        med = {}
        for label in rows:
            r = rows[label]
            med[label] = {k: _median(r, k) for k in
                          ("cases_per_min", "case_cpu_s", "case_wall_s", "runner_cpu_s",
                           "peak_rss_mib", "mb_per_case", "target_min", "load_s", "run_s")}
            m = med[label]
            cpu = f"{m['case_cpu_s']:>10.3f}" if m["case_cpu_s"] > 0 else f"{'n/a':>10}"
            print(f"{label:>18} {m['cases_per_min']:>9.1f} {cpu} "
                  f"{m['case_wall_s']:>11.3f} {m['runner_cpu_s']:>12.1f} "
                  f"{m['peak_rss_mib']:>14.0f} {m['mb_per_case']:>8.3f} "
                  f"{m['target_min']:>15.1f} {m['load_s']:>10.1f}")
        if base_tree is not None:
            b = med["baseline 2 workers"]
            print(f"\ngoal 3, against the baseline run in this bench (commit "
                  f"{a.baseline[:7]}, {BASELINE_CASES_PER_MIN:.0f} cases/min on the issue's "
                  f"machine, i.e. {TARGET_CASES / BASELINE_CASES_PER_MIN:.0f} min for 10k): "
                  f"campaign start to end, validation included, 2 workers; the goal "
                  f"({TARGET_MIN:.0f} min there) is a speed-up of at least "
                  f"x{TARGET_CASES / BASELINE_CASES_PER_MIN / TARGET_MIN:.2f}")
            for s in stores:
                m = med[f"{s} 2 workers"]
                sp = (b["load_s"] + b["run_s"]) / (m["load_s"] + m["run_s"])
                print(f"  {s:>8}: x{sp:.2f} the baseline's throughput, so "
                      f"{TARGET_CASES / (BASELINE_CASES_PER_MIN * sp):.1f} min for 10k cases "
                      f"where the baseline ran {BASELINE_CASES_PER_MIN:.0f} cases/min "
                      f"(target <= {TARGET_MIN:.0f}); here {m['target_min']:.1f} min "
                      f"against the baseline's {b['target_min']:.1f}")
        base = med[f"{stores[0]} 2 workers"]
        print(f"\nratios vs the first store mode ({stores[0]}, 2 workers):")
        for s in stores:
            m = med[f"{s} 2 workers"]
            print(f"  {s:>8}: cases/min x{m['cases_per_min'] / base['cases_per_min']:.2f}, "
                  f"CPU s/case x{m['case_cpu_s'] / base['case_cpu_s']:.2f}, "
                  f"MB/case x{m['mb_per_case'] / base['mb_per_case']:.3f}, "
                  f"10k campaign {m['target_min']:.1f} min at this rate (target <= 30)")
        print("\n10k cases on 2 cores of their own, from the CPU per case (what a shared "
              "machine's wall times cannot show; + the runner's CPU per case, + validation):")
        for s in stores:
            m = med[f"{s} 2 workers"]
            per = m["case_cpu_s"] + m["runner_cpu_s"] / a.cases
            est = (per * TARGET_CASES / 2 + m["load_s"] / a.cases * TARGET_CASES) / 60
            print(f"  {s:>8}: {m['case_cpu_s']:.3f} s/case in the workers + "
                  f"{m['runner_cpu_s'] / a.cases * 1e3:.1f} ms/case in the runner, "
                  f"validation {m['load_s'] / a.cases * 1e3:.1f} ms/case: {est:.1f} min")
        print("\nscaling 1 -> 2 workers (speed-up / 2; target >= 90 %), from the medians "
              "and from the best (least disturbed) run of each:")
        pairs = [(f"{s} local", f"{s} serial", f"{s} 2 workers") for s in stores]
        if a.dask:
            s = stores[-1]
            pairs.append((f"{s} dask LocalCluster", f"{s} dask 1", f"{s} dask 2"))
        for name, one, two in pairs:
            sp = med[one]["run_s"] / med[two]["run_s"]
            best = min(r["run_s"] for r in rows[one]) / min(r["run_s"] for r in rows[two])
            print(f"  {name:>22}: median speed-up {sp:.2f} = {sp / 2:.0%} of linear; "
                  f"best {best:.2f} = {best / 2:.0%}")
        for s in stores:
            runs = [lab for lab in rows if lab.startswith(s + " ")]
            csvs = {r["csv"] for lab in runs for r in rows[lab]}
            print(f"  {s}: index.csv identical over {', '.join(runs)}: {len(csvs) == 1}")
        for label, rs in rows.items():
            if any(r["failed"] for r in rs):
                print(f"WARNING: failed cases in {label}")
    finally:
        if not a.keep:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
