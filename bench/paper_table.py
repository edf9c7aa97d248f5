"""Table 2 of Bao & Mao (2016) reproduced by measurement: tests 1-7 and the modal survey.

For each stage and seed this runs the real `hammerlab run --all` and `hammerlab run
survey` processes, reads back the result files, and builds each table row from what the
virtual tests identified, by the one matcher (the rows the tests' and the survey's own
comparisons give; the same rows `hammerlab report DIR` shows):

* a row's measured frequency is the mean of the tests and the survey that measured it
  (each identified mode whose partner is the row's model mode, with an agreeing shape);
* its damping is the largest identified damping ratio among them;
* it counts only with an agreeing shape (the body and 50 % rule of docs/modal-labels.md).

It prints the per-row table for every seed and the goals of the stage:

* ``stage`` against the paper's simulation column: 13/13 rows, max <= 3.5 %, mean <= 1.5 %;
  against the experiment column: every row within 10 %;
* ``stage.calibrated`` against the experiment column: 13/13 rows, max <= 6 %, mean <= 3 %;
* every row's damping <= 3 %;
* each row seen in one of the tests where the paper's text says its motion was seen.

The model's own rows (`hammerlab modes --compare`) are printed beside the measured ones.
``--markdown FILE`` writes the tables for docs/paper-table.md; the README's and the docs'
Table 2 figures come from that file, never typed by hand.

    python bench/paper_table.py [--seeds 1 2 3] [--stages stage stage.calibrated]
                                [--out DIR] [--markdown docs/paper-table.md]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from hammerlab.comparison.table import load_table          # noqa: E402
from hammerlab.export.hdf5.codec import read_table          # noqa: E402

#: where the paper's text says each motion was seen: tests 1-4 the coarse stage's rx, ry
#: and z; test 5 its rx and rz; test 6 its ry and rz; test 7 the fine stage's rx and ry
SEEN_IN = {"rx": {"test1", "test2", "test3", "test4", "test5", "test7"},
           "ry": {"test1", "test2", "test3", "test4", "test6", "test7"},
           "rz": {"test5", "test6"}, "z": {"test1", "test2", "test3", "test4"}}

GOALS = {"stage": ("simulation", 3.5, 1.5), "stage.calibrated": ("experiment", 6.0, 3.0)}
MAX_DAMPING = 0.03


def _run(args, cwd) -> None:
    cmd = [sys.executable, "-m", "hammerlab", *args]
    p = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"{' '.join(args)} failed ({p.returncode}):\n{p.stderr[-2000:]}")


def measured_rows(folder: Path) -> dict:
    """``{row: [(source, frequency Hz, damping ratio), ...]}`` of the result files."""
    out: dict = {}
    for h5 in sorted(folder.glob("test*/test*.h5")):
        with h5py.File(h5, "r") as f:
            test = next(iter(f["sections"]))
            for r in read_table(f["sections"][test]["comparison"]):
                if r["table_row"] is not None and r["shape_agrees"]:
                    out.setdefault(int(r["table_row"]), []).append(
                        (test, float(r["peak_hz_mean"]), float(r["damping_ratio_mean"])))
    for h5 in sorted(folder.glob("survey*/survey*.h5")):
        with h5py.File(h5, "r") as f:
            for r in read_table(f["survey"]["modes"]):
                if r["table_row"] is not None and r["shape_agrees"]:
                    out.setdefault(int(r["table_row"]), []).append(
                        ("survey", float(r["frequency_hz"]), float(r["damping_ratio"])))
    return out


def model_rows(stage: str) -> dict:
    p = subprocess.run([sys.executable, "-m", "hammerlab", "modes", "--config", stage,
                        "--compare", "--format", "json"], capture_output=True, text=True,
                       cwd=ROOT)
    if p.returncode != 0:
        raise SystemExit(p.stderr)
    return {r["table_row"]: r for r in json.loads(p.stdout)}


def one(stage: str, seed: int, out: Path) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    _run(["run", "--all", "--config", stage, "--seed", str(seed), "--out", str(out),
          "--no-plots", "--format", "csv"], ROOT)
    _run(["run", "survey", "--config", stage, "--seed", str(seed), "--out", str(out),
          "--format", "csv"], ROOT)
    return measured_rows(out)


def row_table(table, meas: dict, model: dict, reference: str):
    lines, errs, worst_zeta, seen = [], [], 0.0, 0
    for t in table:
        ref = t.simulation_hz if reference == "simulation" else t.experiment_hz
        got = meas.get(t.row, [])
        mo = model.get(t.row, {})
        mhz = mo.get("model_hz")
        mcell = f"{mhz:8.1f}" if mhz is not None else "       -"
        if not got:
            lines.append(f"| {t.row:2d} | {t.shape_text:22s} | {ref:6g} | {mcell} | - | - | - | - "
                         f"| - |")
            continue
        f = float(np.mean([g[1] for g in got]))
        z = max(g[2] for g in got)
        worst_zeta = max(worst_zeta, z)
        e = 100 * (f - ref) / ref
        ee = 100 * (f - t.experiment_hz) / t.experiment_hz
        errs.append((e, ee))
        who = {g[0] for g in got}
        srcs = ", ".join(sorted(who))
        where = set.union(*(SEEN_IN[mo] for mo in t.shape))
        ok = bool(who & where)
        seen += ok
        lines.append(f"| {t.row:2d} | {t.shape_text:22s} | {ref:6g} | {mcell} | {f:8.2f} | "
                     f"{e:+6.2f} | {100 * z:5.2f} | {srcs} | {'yes' if ok else 'no'} |")
    return lines, errs, worst_zeta, seen


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--stages", nargs="+", default=["stage", "stage.calibrated"])
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--markdown", type=Path, default=None)
    a = ap.parse_args(argv)
    table = load_table()
    md = ["# Table 2 reproduced by measurement", "",
          "Generated by `python bench/paper_table.py"
          + (f" --seeds {' '.join(map(str, a.seeds))}" if a.seeds != [1, 2, 3] else "")
          + "`; do not edit by hand. Each row: the mean frequency of the virtual tests 1-7 "
          "and the survey that identified the row's mode with an agreeing shape (body and "
          "50 % rule, docs/modal-labels.md), its error against the column the stage is "
          "fitted to, the largest identified damping ratio, and who measured it. `model`: "
          "the stage model's own mode of the row (`hammerlab modes --compare`).", ""]
    tmp = tempfile.TemporaryDirectory(prefix="paper_table_") if a.out is None else None
    base = Path(tmp.name) if tmp else a.out
    verdict = 0
    for stage in a.stages:
        reference, gmax, gmean = GOALS.get(stage, ("experiment", 6.0, 3.0))
        model = model_rows(stage)
        for seed in a.seeds:
            t0 = time.perf_counter()
            meas = one(stage, seed, base / f"{stage}_seed{seed}")
            lines, errs, zeta, seen = row_table(table, meas, model, reference)
            n = len(errs)
            emax = max((abs(e[0]) for e in errs), default=float("nan"))
            emean = float(np.mean([abs(e[0]) for e in errs])) if errs else float("nan")
            exp_max = max((abs(e[1]) for e in errs), default=float("nan"))
            ok = n == len(table) and emax <= gmax and emean <= gmean and zeta <= MAX_DAMPING
            if stage == "stage":
                ok = ok and exp_max <= 10.0
            verdict |= 0 if ok else 1
            empty = [t.row for t in table if t.row not in meas]
            head = (f"## {stage}, seed {seed}: {n}/{len(table)} rows with an agreeing shape "
                    f"(empty: {', '.join(map(str, empty)) or 'none'}); "
                    f"|error| vs {reference} max {emax:.2f} % (goal {gmax}), mean {emean:.2f} % "
                    f"(goal {gmean}); vs experiment max {exp_max:.2f} %; largest damping "
                    f"{100 * zeta:.2f} % (goal 3); {seen}/{n} seen in a test where the paper saw "
                    f"them; {'MET' if ok else 'NOT MET'} "
                    f"({time.perf_counter() - t0:.0f} s)")
            print(head)
            block = [f"| row | shape | {reference} [Hz] | model [Hz] | measured [Hz] | "
                     "error [%] | damping [%] | measured by | where the paper saw it |",
                     "|---|---|---|---|---|---|---|---|---|", *lines]
            print("\n".join(block), flush=True)
            md += [head, "", *block, ""]
    if a.markdown:
        a.markdown.write_text("\n".join(md) + "\n")
    if tmp:
        tmp.cleanup()
    return verdict


if __name__ == "__main__":
    raise SystemExit(main())
