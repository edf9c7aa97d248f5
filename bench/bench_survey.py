"""The modal survey's figures: speed, memory, accuracy on the shipped stage, and
the paper's table from the virtual lab alone.

Run: ``python bench/bench_survey.py [--quick]``. Items:

1. speed: ``hammerlab run survey`` as the CLI runs it (measurements, identification,
   outputs), wall and CPU time, against a baseline measured in the same run (one
   ``hammerlab run test3``-sized virtual test, `run_test` of test3); the measurements on
   local processes against one process;
2. memory: the peak Python allocation of the measurements (tracemalloc) for a quarter,
   half and all of the survey's points: flat means about equal;
3. accuracy on configs/stage.yaml (roving hammer): every model mode in 20-1100 Hz visible
   in the survey's noise-free FRFs (docs/survey.md) against its identified partner:
   frequency within 0.5 Hz, damping within 10 %, MAC >= 0.95; measured labels equal to the
   model's; AutoMAC off-diagonals (and the model's own AutoMAC at the same DOFs, the
   geometry's floor);
4. the paper's Table 2 by the survey alone (frequencies and MEASURED shapes) for
   configs/stage.yaml and configs/stage.calibrated.yaml, beside the same match on the
   model's own modes and labels (what `hammerlab modes --compare` matches);
5. the roving accelerometer on configs/stage.yaml: the mass-loading consistency table.
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import time
import tracemalloc
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hammerlab.comparison.table import load_table, match  # noqa: E402
from hammerlab.survey import load_survey, run_survey  # noqa: E402
from hammerlab.survey.acquisition import build_set, measure_all, survey_sets  # noqa: E402
from hammerlab.survey.shapes import mac_matrix  # noqa: E402

FREQ_TOL_HZ = 0.5
DAMPING_TOL = 0.10
MAC_MIN = 0.95
LABELS_MIN = 0.90
AUTOMAC_MAX = 0.2


def _clock():
    return time.perf_counter(), time.process_time()


def _since(t):
    w, c = _clock()
    return w - t[0], c - t[1]


def item1(quick: bool):
    print("\n== item 1: speed (wall / CPU of this process; children's CPU in the total)")
    from hammerlab.virtual_test.chain import run_test
    from hammerlab.virtual_test.config import load_test
    t = _clock()
    run_test(load_test("test3"))
    base_w, base_c = _since(t)
    print(f"baseline: run_test(test3) {base_w:.2f} s wall, {base_c:.2f} s CPU")
    import tempfile
    from click.testing import CliRunner
    from hammerlab.cli import cli
    with tempfile.TemporaryDirectory() as d:
        c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t = _clock()
        res = CliRunner().invoke(cli, ["run", "survey", "--out", d, "--format", "json"])
        w, c = _since(t)
        c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        child = (c1.ru_utime + c1.ru_stime) - (c0.ru_utime + c0.ru_stime)
        assert res.exit_code == 0, res.output
        print(f"hammerlab run survey: {w:.1f} s wall, {c + child:.1f} s CPU "
              f"({w / base_w:.1f}x the test3 baseline's wall time; goal: at most 30 s)")
    spec = load_survey("survey")
    groups, ms = survey_sets(spec)
    sets = [build_set(spec, i, p, m) for i, (p, m) in enumerate(groups)]
    for workers in (1, None):
        s = load_survey("survey", {"survey": {"workers": workers or "auto"}})
        c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t = _clock()
        measure_all(s, sets)
        w, c = _since(t)
        c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        child = (c1.ru_utime + c1.ru_stime) - (c0.ru_utime + c0.ru_stime)
        label = "one process" if workers == 1 else "local processes (auto)"
        print(f"measurements of the {len(ms)} DOFs, {label}: {w:.2f} s wall, "
              f"{c + child:.2f} s CPU")
        if workers == 1:
            serial = w
        else:
            print(f"  local processes / one process, wall: {w / serial:.2f}")


def item2():
    print("\n== item 2: memory of the measurements (tracemalloc peak) against the points")
    spec = load_survey("survey")
    groups, ms = survey_sets(spec)
    one = load_survey("survey", {"survey": {"workers": 1}})
    n = len(ms)
    peaks = []
    for k in (n // 4, n // 2, n):
        sets = [build_set(one, 0, (), ms[:k])]
        tracemalloc.start()
        spectra = measure_all(one, sets)
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        kept = sum(e.H1.nbytes + e.Gyy.nbytes + e.Gfy.nbytes + e.Gff.nbytes + e.H2.nbytes
                   + e.coherence.nbytes for s in spectra for e in s.runs)
        peaks.append(peak)
        print(f"{k:3d} DOFs: peak {peak / 2**20:6.1f} MiB, of which the spectra kept "
              f"{kept / 2**20:5.1f} MiB")
    print(f"peak at {n} DOFs / peak at {n // 4} DOFs: {peaks[-1] / peaks[0]:.2f} "
          f"(the spectra kept grow with the DOFs; the records do not)")


def _accuracy(res):
    m = res.modes
    paired = {int(res.model_band[j]): i for i, j in res.pairs}
    print(f"{'model mode':>10} {'f model':>9} {'zeta':>6} {'visible':>8} {'f test':>9} "
          f"{'df [Hz]':>8} {'dzeta [%]':>9} {'MAC':>6}  model label / measured label")
    ok = 0
    vis = sorted(res.visible)
    for j in res.model_band:
        i = paired.get(int(j))
        v = "yes" if int(j) in res.visible else "no"
        if i is None:
            print(f"{j + 1:10d} {m.frequency_hz[j]:9.2f} {m.damping_ratio[j]:6.3f} {v:>8} "
                  f"{'-':>9} {'-':>8} {'-':>9} {'-':>6}  {m.labels[j].text()}")
            continue
        r = res.rows[i]
        df = r.frequency_hz - m.frequency_hz[j]
        dz = 100 * (r.damping_ratio / m.damping_ratio[j] - 1)
        good = abs(df) <= FREQ_TOL_HZ and abs(dz) <= 100 * DAMPING_TOL and r.mac >= MAC_MIN
        ok += good and int(j) in res.visible
        print(f"{j + 1:10d} {m.frequency_hz[j]:9.2f} {m.damping_ratio[j]:6.3f} {v:>8} "
              f"{r.frequency_hz:9.2f} {df:+8.2f} {dz:+9.1f} {r.mac:6.3f}  "
              f"{m.labels[j].text()} / {r.label}{'' if good else '  (out of tolerance)'}")
    agree = [r.label_agrees for r in res.rows if r.label_agrees is not None]
    off = res.automac - np.diag(np.diag(res.automac))
    floor = mac_matrix(res.model_shapes, res.model_shapes)
    floor -= np.diag(np.diag(floor))
    band = list(res.model_band)
    idx = [band.index(j) for _, j in sorted(res.pairs)]
    found_floor = floor[np.ix_(idx, idx)] if idx else np.zeros((0, 0))
    print(f"visible model modes identified within {FREQ_TOL_HZ} Hz, {100 * DAMPING_TOL:.0f} % "
          f"and MAC {MAC_MIN}: {ok}/{len(vis)}; identified modes {len(res.rows)}, paired "
          f"{len(res.pairs)}")
    print(f"measured labels equal to the model's: {sum(agree)}/{len(agree)} of the paired "
          f"modes ({100 * sum(agree) / max(len(agree), 1):.0f} %, goal {100 * LABELS_MIN:.0f} %)")
    print(f"AutoMAC off-diagonal max: {off.max() if off.size else 0:.3f} (goal "
          f"{AUTOMAC_MAX}); the model's own modes at the same DOFs: "
          f"{found_floor.max() if found_floor.size else 0:.3f} for the paired modes, "
          f"{floor.max():.3f} for all band modes")


def item3():
    print("\n== item 3: accuracy on configs/stage.yaml, roving hammer (docs/survey.md)")
    t = _clock()
    res = run_survey(load_survey("survey"))
    w, c = _since(t)
    print(f"(survey {w:.1f} s wall, {c:.1f} s CPU in this process: {res.timings_s})")
    _accuracy(res)
    return res


def _table_line(name, matches):
    err = [abs(mt.error_pct) for mt in matches if mt.index is not None]
    agree = sum(bool(mt.shape_ok) for mt in matches if mt.index is not None)
    tail = f", |error| max {max(err):.2f} %, mean {np.mean(err):.2f} %" if err else ""
    print(f"{name}: {len(err)}/{len(matches)} rows matched, {agree} shapes agree{tail}")


def item4(default_res):
    print("\n== item 4: the paper's Table 2 from the virtual lab alone (frequencies and "
          "measured shapes; the paper's model: max 8.6 %, mean 3.6 %)")
    for stage in ("stage", "stage.calibrated"):
        res = default_res if stage == "stage" and default_res is not None else \
            run_survey(load_survey("survey", {"stage": str(ROOT / f"configs/{stage}.yaml")}))
        table = load_table()
        _table_line(f"{stage}.yaml survey", res.table_matches)
        m = res.modes
        el = np.flatnonzero(~m.rigid)
        _table_line(f"{stage}.yaml model's own modes and labels",
                    match(table, m.frequency_hz[el], [m.labels[i].motions() for i in el]))
        for mt in res.table_matches:
            t = mt.table
            if mt.index is None:
                print(f"  row {t.row:2d} {t.experiment_hz:6.0f} Hz {t.shape_text:24s} -")
                continue
            r = res.rows[mt.index]
            print(f"  row {t.row:2d} {t.experiment_hz:6.0f} Hz {t.shape_text:24s} "
                  f"{r.frequency_hz:8.2f} Hz {mt.error_pct:+6.1f} % shape "
                  f"{'ok' if mt.shape_ok else 'no'}: {r.label}")
        if stage == "stage.calibrated":
            print("  calibrated stage's accuracy against its own model:")
            _accuracy(res)


def item5():
    print("\n== item 5: roving accelerometer on configs/stage.yaml (mass loading per set)")
    t = _clock()
    res = run_survey(load_survey("survey_roving_accelerometer"))
    w, c = _since(t)
    print(f"(survey {w:.1f} s wall, {c:.1f} s CPU: {res.timings_s})")
    print(f"{'model mode':>10} {'bare [Hz]':>10} {'sets min..max [Hz]':>20} {'spread':>7} "
          f"{'/bandwidth':>10} {'identified':>11} {'std':>6}")
    for c_ in res.consistency:
        ident = "-" if c_.identified_hz is None else f"{c_.identified_hz:.2f}"
        std = "-" if c_.identified_std_hz is None or not np.isfinite(c_.identified_std_hz) \
            else f"{c_.identified_std_hz:.2f}"
        print(f"{c_.model_mode:10d} {c_.model_mode_hz:10.2f} {c_.set_min_hz:9.2f}.."
              f"{c_.set_max_hz:<9.2f} {c_.spread_hz:7.2f} {c_.spread_per_bandwidth:10.3f} "
              f"{ident:>11} {std:>6}")
    _accuracy(res)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="items 1-3 only")
    a = ap.parse_args(argv)
    item1(a.quick)
    item2()
    res = item3()
    if not a.quick:
        item4(res)
        item5()


if __name__ == "__main__":
    main()
