"""Global search for the lost values of the paper's stage: the basin `hammerlab calibrate`
then refines.

The table rows a stage can take change in steps (a row is paired only with a mode of the
right body and at least half of that body's energy in the row's motion), so a local
least-squares fit from the stage's own values stays in the basin it starts in. This runs
scipy's differential evolution over the free parameters of a parameter file (the same
keys, bounds and ties as `hammerlab calibrate`), on a robust cost that rewards rows that
fit closely rather than all rows loosely:

    sum over rows of ln(1 + (e / 2 %)^2)   e: relative error, an empty row e = 30 %
    + the calibration's label-margin hinges (a share near 50 % is not an optimum)

and writes the best values as ``start:`` lines of a copy of the parameter file, for
`hammerlab calibrate --params COPY --starts 1` to refine and to report with confidence
intervals. Same seed, same result.

    python bench/paper_fit_search.py --reference simulation --seed 1 --maxiter 200 \\
        --out configs/calibration.yaml
"""

from __future__ import annotations

import argparse
import re
import sys
import time
from pathlib import Path

import numpy as np
from scipy.optimize import differential_evolution

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from hammerlab.calibration.objective import LABEL_MARGIN, Problem   # noqa: E402
from hammerlab.calibration.parameters import load_parameters       # noqa: E402
from hammerlab.comparison.table import load_table                   # noqa: E402
from hammerlab.configio import load_yaml, resolve_config             # noqa: E402

EMPTY = 0.30
SCALE = 0.02


def cost_of(problem: Problem, params, u) -> float:
    values = [p.from_u(x) for p, x in zip(params.parameters, u)]
    try:
        ev = problem.evaluate(values, plain=True)
    except Exception:                      # a corner of the box that does not assemble
        return 1e6
    c = 0.0
    for p in ev.pairs:
        e = EMPTY if p.mode is None else p.error
        c += np.log1p((e / SCALE) ** 2)
        if p.mode is not None:
            c += max(0.0, (LABEL_MARGIN - p.label_margin) / LABEL_MARGIN)
    return float(c)


def with_starts(text: str, params, values) -> str:
    """The parameter file's text with a ``start:`` line under each parameter."""
    out = []
    lines = text.splitlines()
    keys = {p.key: (p, v) for p, v in zip(params.parameters, values)}
    current = None
    for line in lines:
        if re.match(r"^\s+start:", line) and current is not None:
            continue                         # replaced below
        out.append(line)
        m = re.match(r"^  (\S[^:]*):\s*$", line)
        if m and m.group(1) in keys:
            current = m.group(1)
            p, v = keys[current]
            txt = f"{p.to_unit(v):.7g} {p.unit}".strip()
            out.append(f"    start: {txt}")
    return "\n".join(out) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="stage")
    ap.add_argument("--params", default="calibration")
    ap.add_argument("--reference", choices=["simulation", "experiment"], default=None)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--maxiter", type=int, default=200)
    ap.add_argument("--popsize", type=int, default=12)
    ap.add_argument("--out", type=Path, required=True, help="parameter file to write")
    a = ap.parse_args(argv)
    stage_path = resolve_config(a.config, "stage")
    params_path = resolve_config(a.params, "calibration")
    data = load_yaml(stage_path)
    params = load_parameters(params_path, data)
    problem = Problem(stage_path, data, params, load_table(), reference=a.reference)
    u0 = np.clip([p.to_u(p.start) for p in params.parameters], 0, 1)
    t0 = time.perf_counter()
    res = differential_evolution(lambda u: cost_of(problem, params, u),
                                 [(0.0, 1.0)] * len(params), x0=u0, seed=a.seed,
                                 maxiter=a.maxiter, popsize=a.popsize, tol=1e-10,
                                 polish=False, init="sobol", updating="deferred")
    values = [p.from_u(x) for p, x in zip(params.parameters, res.x)]
    ev = problem.evaluate(values, plain=True)
    print(f"cost {res.fun:.4g} after {res.nfev} evaluations ({time.perf_counter() - t0:.0f} s)")
    for p in ev.pairs:
        print(f"  row {p.row:2d}: " + ("-" if p.mode is None else
                                       f"{p.model_hz:8.2f} Hz {100 * p.error:+6.2f} % {p.label}"))
    a.out.write_text(with_starts(Path(params_path).read_text(), params, values))
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
