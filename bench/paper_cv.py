"""Leave-3-rows-out cross-validation of a calibrated stage against Table 2.

For each subset of three table rows (all 286 of 13, or a seeded random sample of them with
``--sample N``), the stage's free parameters are fitted again without those rows
(`hammerlab.calibration`, one local start from the parameter file's ``start:`` values),
and the refitted model's modes are matched to the held-out rows by the one matcher. It
prints, over the subsets, how often a held-out row found an agreeing mode and the
distribution of the held-out |error| against the fitted column, beside the in-sample
errors of the full fit.

    python bench/paper_cv.py --params calibration.twin --reference experiment --sample 20
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from hammerlab.calibration.fit import calibrate                    # noqa: E402
from hammerlab.calibration.objective import Problem, pair_modes    # noqa: E402
from hammerlab.calibration.parameters import load_parameters      # noqa: E402
from hammerlab.comparison.table import load_table                  # noqa: E402
from hammerlab.configio import load_yaml, resolve_config            # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="stage")
    ap.add_argument("--params", default="calibration.twin")
    ap.add_argument("--reference", choices=["simulation", "experiment"], default="experiment")
    ap.add_argument("--sample", type=int, default=0, help="random subsets (0: all 286)")
    ap.add_argument("--seed", type=int, default=3)
    a = ap.parse_args(argv)
    stage_path = resolve_config(a.config, "stage")
    data = load_yaml(stage_path)
    params = load_parameters(resolve_config(a.params, "calibration"), data)
    table = load_table()
    subsets = list(itertools.combinations(range(len(table)), 3))
    if a.sample:
        rng = np.random.default_rng(a.seed)
        subsets = [subsets[i] for i in sorted(rng.choice(len(subsets), a.sample, replace=False))]
    full = calibrate(Problem(stage_path, data, params, table, reference=a.reference),
                     n_starts=1, seed=0, check_robustness=False)
    inside = [abs(p.error) for p in full.after.pairs if p.mode is not None]
    print(f"full fit: {len(inside)}/{len(table)} rows, in-sample |error| max "
          f"{100 * max(inside):.2f} %, mean {100 * np.mean(inside):.2f} %")
    held, found, t0 = [], 0, time.perf_counter()
    for k, out in enumerate(subsets):
        keep = tuple(t for i, t in enumerate(table) if i not in out)
        cal = calibrate(Problem(stage_path, data, params, keep, reference=a.reference),
                        n_starts=1, seed=0, check_robustness=False)
        test = tuple(table[i] for i in out)
        for p in pair_modes(cal.after.modes, test, a.reference):
            if p.mode is not None:
                found += 1
                held.append(abs(p.error))
        print(f"  subset {k + 1}/{len(subsets)} rows {[table[i].row for i in out]}: "
              f"{sum(1 for p in pair_modes(cal.after.modes, test, a.reference) if p.mode is not None)}/3 "
              f"held-out rows matched", flush=True)
    held = np.array(held)
    n = 3 * len(subsets)
    print(f"held out: {found}/{n} rows found an agreeing mode ({100 * found / n:.0f} %); "
          f"|error| max {100 * held.max():.2f} %, mean {100 * held.mean():.2f} %, "
          f"95th percentile {100 * np.percentile(held, 95):.2f} % "
          f"({len(subsets)} subsets, {time.perf_counter() - t0:.0f} s)" if held.size else
          f"held out: none of {n} rows found an agreeing mode")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
