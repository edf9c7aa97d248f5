"""Benchmark of `hammerlab calibrate`: the objective evaluation and the
whole default calibration, each against the old code path measured in the same run.

    python bench/bench_calibrate.py [--starts 8] [--seed 2016] [--repeat 3] [--no-whole]
                                    [--config configs/stage.revised.yaml]
                                    [--params configs/calibration.revised.yaml]

Baseline ("old"): the plain evaluation (`Problem(fast=False)`, what
HAMMERLAB_CALIBRATE_PLAIN=1 selects: every evaluation writes the values into a copy of the
stage mapping, loads and validates the stage, assembles and solves it) with the three memo
caches this issue added bypassed (`units.parse_unit`, `units.parse` of a text, keypath's
unit-list YAML), i.e. the pre-issue code path. "New": the default (`calibration.fast.StageCache` and the caches).

1. Objective evaluation: the points a least-squares iteration evaluates (a base point and
   its 16 finite-difference neighbours, u + 1e-4, at 3 seeded random points of the unit
   cube), old and new alternately, best of ``--repeat``; ms per evaluation, ratio, and a
   check that residuals, frequencies and shapes agree to the last bit.
2. Whole calibrate: the command of docs/calibration.md on the revised stage (the issue's
   46 s) run in this process through the CLI (`hammerlab.cli.main`), old then new, into
   temporary report folders; wall time, ratio, evaluations, and a check that
   calibration.json (runtime aside) and the calibrated stage file (its time and command
   lines aside) agree.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hammerlab import keypath, units  # noqa: E402
from hammerlab.calibration.objective import PLAIN_ENV, Problem  # noqa: E402
from hammerlab.calibration.parameters import load_parameters  # noqa: E402
from hammerlab.comparison.table import load_table  # noqa: E402
from hammerlab.configio import load_yaml  # noqa: E402


@contextlib.contextmanager
def old_path():
    """The pre-issue code path: plain evaluations, no memo caches."""
    saved = (units.parse_unit, keypath._load_list, os.environ.get(PLAIN_ENV), units._parse_text)
    units.parse_unit = units.parse_unit.__wrapped__
    keypath._load_list = keypath._load_list.__wrapped__
    units._parse_text = units._parse_text.__wrapped__
    os.environ[PLAIN_ENV] = "1"
    try:
        yield
    finally:
        units.parse_unit, keypath._load_list, units._parse_text = saved[0], saved[1], saved[3]
        if saved[2] is None:
            os.environ.pop(PLAIN_ENV, None)
        else:
            os.environ[PLAIN_ENV] = saved[2]


def fd_points(params, n_points=3, seed=0, h=1e-4):
    P = params.parameters
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n_points):
        u = rng.uniform(0.0, 1.0, len(P))
        out.append([p.from_u(x) for p, x in zip(P, u)])
        for j in range(len(P)):
            v = u.copy()
            v[j] += h
            out.append([p.from_u(x) for p, x in zip(P, v)])
    return out


def bench_objective(stage, params_path, repeat):
    data = load_yaml(stage)
    params = load_parameters(params_path, data)
    table = load_table(None)
    pts = fd_points(params)
    best = {"old": np.inf, "new": np.inf}
    evs = {}
    for _ in range(repeat):
        for name in ("old", "new"):
            ctx = old_path() if name == "old" else contextlib.nullcontext()
            with ctx:
                prob = Problem(stage, data, params, table)   # fresh: no template carried over
                t0 = time.process_time()
                evs[name] = [prob.evaluate(x) for x in pts]
                best[name] = min(best[name], (time.process_time() - t0) / len(pts))
                if name == "new":
                    stats = prob.cache.stats()
    same = all(np.array_equal(a.residuals, b.residuals)
               and np.array_equal(a.modes.frequency_hz, b.modes.frequency_hz)
               and np.array_equal(a.modes.shapes, b.modes.shapes)
               and np.array_equal(a.modes.assembly.K, b.modes.assembly.K)
               and np.array_equal(a.modes.assembly.M, b.modes.assembly.M)
               for a, b in zip(evs["old"], evs["new"]))
    dz = max(float(np.max(np.abs(a.modes.damping_ratio - b.modes.damping_ratio)
                          / np.maximum(np.abs(a.modes.damping_ratio), 1e-300)))
             for a, b in zip(evs["old"], evs["new"]))
    print(f"objective evaluation ({len(pts)} points: 3 x (base + {len(params)} FD neighbours), "
          f"best of {repeat}, CPU time):")
    print(f"  old {1e3 * best['old']:.2f} ms/eval, new {1e3 * best['new']:.2f} ms/eval, "
          f"ratio {best['old'] / best['new']:.2f}x")
    print(f"  new path: {stats['stiffness_parameters']} stiffness parameters set on a cached "
          f"stage, {stats['structural_parameters']} structural; template hits "
          f"{stats['template_hits']}, builds {stats['template_builds']}")
    print(f"  residuals, frequencies, shapes, K, M bit-identical: {same}; damping ratios "
          f"max relative difference {dz:.1e} (grouped strain energies)")
    return same


def run_cli(args, folder):
    from hammerlab.cli import main
    out = io.StringIO()
    t0, c0 = time.perf_counter(), time.process_time()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
        try:
            main(args + ["--out", str(folder / "stage.calibrated.yaml"),
                         "--report-dir", str(folder)])
        except SystemExit as exc:
            if exc.code:
                raise RuntimeError(out.getvalue()) from None
    return (time.perf_counter() - t0, time.process_time() - c0), out.getvalue()


def bench_whole(stage, params_path, starts, seed):
    args = ["calibrate", "--config", stage, "--params", params_path, "--seed", str(seed),
            "--starts", str(starts)]
    # the imports a first calibrate pays (scipy.signal, matplotlib) are not the fit's
    import hammerlab.calibration.fit, hammerlab.calibration.report  # noqa: E401,F401
    import hammerlab.calibration.visibility  # noqa: F401
    import matplotlib.pyplot  # noqa: F401
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        with old_path():
            t_old, log_old = run_cli(args, tmp / "old")
        t_new, log_new = run_cli(args, tmp / "new")
        ja, jb = (json.loads((tmp / k / "calibration.json").read_text()) for k in ("old", "new"))
        sa, sb = ((tmp / k / "stage.calibrated.yaml").read_text().splitlines()
                  for k in ("old", "new"))
    rt_old, rt_new = ja.pop("runtime_s"), jb.pop("runtime_s")
    same_json = ja == jb
    skip = ("# made:", "# command:")          # the time, and the two report folders
    same_stage = [l for l in sa if not l.startswith(skip)] == \
        [l for l in sb if not l.startswith(skip)]
    va = np.array([p["result"] for p in ja["parameters"]])
    vb = np.array([p["result"] for p in jb["parameters"]])
    print(f"whole calibrate (hammerlab {' '.join(args)}), in process:")
    print(f"  wall: old {t_old[0]:.1f} s, new {t_new[0]:.1f} s, ratio {t_old[0] / t_new[0]:.2f}x; "
          f"CPU: old {t_old[1]:.1f} s, new {t_new[1]:.1f} s, ratio {t_old[1] / t_new[1]:.2f}x")
    print(f"  {jb['n_evaluations']} objective evaluations (old {ja['n_evaluations']}); "
          f"fit alone (calibration.json runtime_s): old {rt_old:.1f} s, new {rt_new:.1f} s")
    print(f"  fitted parameters: max relative difference "
          f"{float(np.max(np.abs(va - vb) / np.abs(va))):.1e}; objective old "
          f"{ja['after']['objective']:.10g}, new {jb['after']['objective']:.10g}")
    print(f"  calibration.json identical (runtime aside): {same_json}; calibrated stage file "
          f"identical (time and command lines aside): {same_stage}")
    print("  new:", log_new.strip().splitlines()[-3])
    return same_json and same_stage


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--config", default="configs/stage.revised.yaml")
    ap.add_argument("--params", default="configs/calibration.revised.yaml")
    ap.add_argument("--starts", type=int, default=8)
    ap.add_argument("--seed", type=int, default=2016)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-whole", action="store_true", help="only the objective evaluation")
    a = ap.parse_args()
    os.chdir(ROOT)
    ok = bench_objective(a.config, a.params, a.repeat)
    if not a.no_whole:
        ok = bench_whole(a.config, a.params, a.starts, a.seed) and ok
    print("agreement:", "ok" if ok else "DIFFERENT")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
