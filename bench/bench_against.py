"""The current tree against a baseline revision, measured in the same run: the CPU and
wall time of ``hammerlab run test3`` and of a small campaign (3 cases of test3 as the
paper runs it, 4 runs x 20 hits, serially in one process).

    python bench/bench_against.py                       # against BASE_REV, 5 alternations
    python bench/bench_against.py --base 23e5299 --reps 7
    python bench/bench_against.py --base-tree /tmp/base --only test3
    python bench/bench_against.py --base-tree . --base-env HAMMERLAB_NO_FORK=1   # A/B of a switch

A and B alternate (A B, then B A, ...) so that a neighbour's load on a shared machine falls
on both alike; every figure is the median over ``--reps`` alternations. CPU is user + system
time of the child process and of the children it waited for (the
``resource.getrusage(RUSAGE_CHILDREN)`` delta around it); wall is the time from start to
exit. For the campaign, the case CPU is also read back from its ``index.jsonl`` (each case's
own thread CPU, ``cpu_s``; median over the cases), the figure that scales with the number of
cases. Printed: medians for A (base) and B (new), the ratios new/base, and the ratio of
``run test3``'s wall time to the import line (``python -c "import numpy, scipy.linalg,
h5py, matplotlib.pyplot"``, whose goal is <= 1.6). The goal of the comparison is
new/base <= 1.15 on both CPU figures.

The baseline is extracted with ``git archive`` (the package and its configs only; this
repository's worktrees are not touched) unless ``--base-tree`` names a folder that has
them. Both trees are byte-compiled first (a regular install has its bytecode; this
sandbox sets PYTHONDONTWRITEBYTECODE). Each tree runs with ``PYTHONPATH`` at it and its
own folder as the working directory.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: the code before the house was simplified (the last commit before that work)
BASE_REV = "23e5299"
IMPORT_LINE = "import numpy, scipy.linalg, h5py, matplotlib.pyplot"
CAMPAIGN = """name: against
description: "bench_against: test3 as the paper runs it, 3 seeds"
store: frf
tests: [test3]
sweep:
  grid:
    seed: [11, 12, 13]
"""
REPO = Path(__file__).resolve().parents[1]


def extract(rev: str, dest: Path) -> Path:
    """The package and configs of commit ``rev`` of this repository, in ``dest``."""
    arch = subprocess.run(["git", "-C", str(REPO), "archive", "--format=tar", rev,
                           "hammerlab", "configs"], capture_output=True)
    if arch.returncode != 0:
        raise SystemExit(f"bench_against: cannot extract {rev}: "
                         f"{arch.stderr.decode(errors='replace').strip()}")
    dest.mkdir(parents=True, exist_ok=True)
    subprocess.run(["tar", "-x", "-C", str(dest)], input=arch.stdout, check=True)
    return dest


def timed(cmd: list, env: dict, cwd: Path) -> tuple[float, float]:
    """(CPU s, wall s) of ``cmd`` run to its end; its output is discarded, a failure stops
    the bench with its standard error."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run(cmd, env=env, cwd=cwd, stdout=subprocess.DEVNULL,
                       stderr=subprocess.PIPE, text=True)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode not in (0,):
        raise SystemExit(f"bench_against: {' '.join(cmd)} failed ({p.returncode}):\n"
                         f"{p.stderr[-3000:]}")
    return (r1.ru_utime + r1.ru_stime - r0.ru_utime - r0.ru_stime), wall


def env_for(tree: Path, extra: dict) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["PYTHONPATH"] = str(tree)
    env.update(extra)
    return env


def case_cpu(out: Path) -> float:
    """Median of the cases' ``cpu_s`` in a campaign folder's index."""
    cpus = []
    with open(out / "index.jsonl", encoding="utf-8") as fh:
        for line in fh:
            rec = json.loads(line)
            if rec.get("status") == "done" and rec.get("cpu_s") is not None:
                cpus.append(float(rec["cpu_s"]))
    return statistics.median(cpus) if cpus else float("nan")


def measure(tree: Path, extra: dict, what: str, scratch: Path) -> dict:
    env = env_for(tree, extra)
    if what == "test3":
        cpu, wall = timed([sys.executable, "-m", "hammerlab", "run", "test3", "--out",
                           str(scratch / "t3"), "--force"], env, tree)
        return {"cpu": cpu, "wall": wall}
    out = scratch / "camp"
    cpu, wall = timed([sys.executable, "-m", "hammerlab", "campaign",
                       str(scratch / "against.yaml"), "--workers", "1", "--out", str(out),
                       "--force"], env, tree)
    return {"cpu": cpu, "wall": wall, "case_cpu": case_cpu(out)}


def parse_env(items) -> dict:
    out = {}
    for it in items or []:
        k, sep, v = it.partition("=")
        if not sep:
            raise SystemExit(f"bench_against: --*-env wants NAME=VALUE, got {it!r}")
        out[k] = v
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--base", default=BASE_REV, help="baseline revision [%(default)s]")
    ap.add_argument("--base-tree", type=Path, help="run the baseline from this folder")
    ap.add_argument("--new-tree", type=Path, default=REPO, help="[this repository]")
    ap.add_argument("--base-env", action="append", help="NAME=VALUE for the baseline runs")
    ap.add_argument("--new-env", action="append", help="NAME=VALUE for the new runs")
    ap.add_argument("--reps", type=int, default=5, help="alternations [%(default)s]")
    ap.add_argument("--only", choices=("test3", "campaign"), action="append")
    args = ap.parse_args(argv)
    whats = args.only or ["test3", "campaign"]
    with tempfile.TemporaryDirectory(prefix="bench-against-") as tmp:
        tmp = Path(tmp)
        base = args.base_tree.resolve() if args.base_tree else extract(args.base, tmp / "base")
        trees = {"base": (base, parse_env(args.base_env)),
                 "new": (args.new_tree.resolve(), parse_env(args.new_env))}
        for tree, _ in trees.values():
            subprocess.run([sys.executable, "-m", "compileall", "-q",
                            str(tree / "hammerlab")], check=True)
        for key in trees:
            (tmp / key).mkdir(exist_ok=True)
            (tmp / key / "against.yaml").write_text(CAMPAIGN, encoding="utf-8")
        results = {(k, w): [] for k in trees for w in whats}
        imports = []
        for what in whats:                       # warm the file cache, not counted
            for key, (tree, extra) in trees.items():
                measure(tree, extra, what, tmp / key)
        for rep in range(args.reps):
            order = list(trees) if rep % 2 == 0 else list(trees)[::-1]
            for what in whats:
                for key in order:
                    tree, extra = trees[key]
                    results[key, what].append(measure(tree, extra, what, tmp / key))
            imports.append(timed([sys.executable, "-c", IMPORT_LINE], dict(os.environ),
                                 tmp)[1])
            print(f"  alternation {rep + 1}/{args.reps} done (load "
                  f"{os.getloadavg()[0]:.2f})", file=sys.stderr)
    med = statistics.median
    print(f"bench_against: base {args.base_tree or args.base} vs new {args.new_tree}, "
          f"{args.reps} alternations, medians")
    for k, (_, extra) in trees.items():
        if extra:
            print(f"  {k} env: {' '.join(f'{a}={b}' for a, b in extra.items())}")
    for what in whats:
        for fig in results["base", what][0]:
            b = med(r[fig] for r in results["base", what])
            n = med(r[fig] for r in results["new", what])
            label = {"cpu": "CPU", "wall": "wall", "case_cpu": "case CPU"}[fig]
            print(f"  {what:8s} {label:8s}  base {b:7.3f} s   new {n:7.3f} s   "
                  f"new/base {n / b:5.3f}")
    if "test3" in whats:
        imp = med(imports)
        for k in trees:
            w = med(r["wall"] for r in results[k, "test3"])
            print(f"  run test3 wall / import line ({imp:.2f} s), {k}: {w / imp:.2f} "
                  f"(goal <= 1.6)")
    print(f"  load average at the end: {os.getloadavg()[0]:.2f} ({os.cpu_count()} cores)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
