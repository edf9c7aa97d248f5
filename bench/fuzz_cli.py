"""The full hostile-input fuzz of the hammerlab CLI: every mutant of every
shipped config kind, run through the real command, judged by the oracle; then every
fault case of ``tests/fuzzing/faults_*.py``.

    python bench/fuzz_cli.py                    # all mutants (2 at a time), then all faults
    python bench/fuzz_cli.py --limit 200        # a stratified sample of mutants, all faults
    python bench/fuzz_cli.py --faults           # the fault cases alone
    python bench/fuzz_cli.py --no-faults --kind bearing --match nan --json out.json

Prints the counts per config kind, per command and per mutation kind, then the failures
grouped by cause (one example mutant each), and run times as ratios to the CLI's bare
start-up (`hammerlab --version`) measured in the same run. ``--repro DIR`` writes each
cause's example mutant file and its command line there. The fault cases print kept or
broken each, with what broke. The last line is the total, ``kept X / Y`` (mutants and
fault cases). Exit code 1 if any promise was broken.
"""

from __future__ import annotations

import argparse
import collections
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import fuzzing  # noqa: E402
from fuzzing import faults, oracle, proc  # noqa: E402


def _baseline_s(n: int = 5) -> float:
    """Median wall time of `hammerlab --version` (interpreter + click start-up)."""
    times = []
    for _ in range(n):
        r = proc.run(proc.hammerlab_argv() + ["--version"], cwd=tempfile.gettempdir(),
                     timeout_s=30)
        times.append(r.elapsed_s)
    return statistics.median(times)


def _table(title: str, rows: dict, total_by: dict) -> None:
    print(f"\n{title}")
    width = max(len(k) for k in rows) if rows else 10
    print(f"  {'':{width}}  {'mutants':>7}  {'pass':>5}  {'fail':>5}")
    for k in sorted(rows):
        n, bad = total_by[k], rows[k]
        print(f"  {k:{width}}  {n:7d}  {n - bad:5d}  {bad:5d}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=11, help="generator seed [11]")
    ap.add_argument("--workers", type=int, default=2, help="runs in parallel [2]")
    ap.add_argument("--limit", type=int, default=None, help="a stratified sample of N")
    ap.add_argument("--kind", action="append", help="only this config kind (repeatable)")
    ap.add_argument("--match", action="append", help="only mutant ids containing this")
    ap.add_argument("--json", dest="json_path", help="write every verdict to this file")
    ap.add_argument("--repro", help="write one example mutant per failure cause here")
    ap.add_argument("--quiet", action="store_true", help="no line per mutant")
    part = ap.add_mutually_exclusive_group()
    part.add_argument("--faults", action="store_true", help="the fault cases alone")
    part.add_argument("--no-faults", action="store_true", help="the mutants alone")
    args = ap.parse_args(argv)
    kept = total = 0
    if not args.faults:
        k, n = _mutants(args)
        kept, total = kept + k, total + n
    if not args.no_faults:
        k, n = _faults()
        kept, total = kept + k, total + n
    print(f"\nkept {kept} / {total}" + (f" ({100 * kept / total:.1f} %)" if total else ""))
    return 0 if kept == total else 1


def _faults() -> tuple[int, int]:
    """Run every fault case once, one at a time; (kept, cases)."""
    cases = faults.discover()
    print(f"\nhammerlab faults: {len(cases)} cases from "
          f"{len({m for m, _, _ in cases})} modules", flush=True)
    outcomes = []
    with tempfile.TemporaryDirectory(prefix="hammerlab-faults-") as tmp:
        for i, (module, name, case) in enumerate(cases, 1):
            o = faults.run_case(module, name, case, Path(tmp) / f"case{i:03d}")
            outcomes.append(o)
            print(f"[{i:3d}/{len(cases)}] {'kept  ' if o.ok else 'BROKEN'} {o.id} "
                  f"({o.elapsed_s:.1f} s)" + ("" if o.ok else f" :: {o.broken}"), flush=True)
    broken = [o for o in outcomes if not o.ok]
    print(f"\n{len(outcomes)} fault cases: {len(outcomes) - len(broken)} kept, "
          f"{len(broken)} broken")
    for o in broken:
        print(f"  BROKEN {o.id}: {o.broken}")
    return len(outcomes) - len(broken), len(outcomes)


def _mutants(args) -> tuple[int, int]:
    """Run the mutants the arguments select, print the tables; (kept, mutants)."""
    mutants = fuzzing.generate(args.seed)
    if args.kind:
        mutants = [m for m in mutants if m.kind in args.kind]
    if args.match:
        mutants = [m for m in mutants if any(s in m.id for s in args.match)]
    if args.limit:
        mutants = fuzzing.sample(mutants, args.limit, args.seed)
    base = _baseline_s()
    print(f"hammerlab fuzz: {len(mutants)} mutants (seed {args.seed}), {args.workers} at a "
          f"time; baseline `hammerlab --version` {base:.2f} s", flush=True)

    t0 = time.perf_counter()
    done = [0]

    def progress(v):
        done[0] += 1
        if not args.quiet:
            mark = "ok  " if v.ok else "FAIL"
            print(f"[{done[0]:4d}/{len(mutants)}] {mark} {v.mutant.id} "
                  f"({v.run.elapsed_s:.1f} s)" +
                  ("" if v.ok else " :: " + "; ".join(f.signature[:90] for f in v.failures)),
                  flush=True)

    with tempfile.TemporaryDirectory(prefix="hammerlab-fuzz-") as tmp:
        verdicts = oracle.run_all(mutants, Path(tmp), workers=args.workers, progress=progress)
    wall = time.perf_counter() - t0

    failing = [v for v in verdicts if not v.ok]
    by_kind, n_kind = collections.Counter(), collections.Counter()
    by_cmd, n_cmd = collections.Counter(), collections.Counter()
    by_cat, n_cat = collections.Counter(), collections.Counter()
    for v in verdicts:
        m = v.mutant
        n_kind[m.kind] += 1
        n_cmd[m.command] += 1
        n_cat[f"{m.category} ({m.expect})"] += 1
        if not v.ok:
            by_kind[m.kind] += 1
            by_cmd[m.command] += 1
            by_cat[f"{m.category} ({m.expect})"] += 1
    print(f"\n{len(verdicts)} mutants in {wall / 60:.1f} min: {len(verdicts) - len(failing)} "
          f"kept every promise, {len(failing)} broke at least one")
    print(f"mutants: kept {len(verdicts) - len(failing)} / {len(verdicts)}")
    _table("per config kind", {k: by_kind[k] for k in n_kind}, n_kind)
    _table("per command", {k: by_cmd[k] for k in n_cmd}, n_cmd)
    _table("per mutation kind (expected outcome)", {k: by_cat[k] for k in n_cat}, n_cat)

    checks = collections.Counter(f.check for v in failing for f in v.failures)
    print("\nper broken promise (a mutant may break several)")
    for k, n in checks.most_common():
        print(f"  {k:10s} {n:5d}")

    causes: dict = collections.defaultdict(list)
    for v in failing:
        for f in v.failures:
            causes[(f.check, f.signature)].append((v, f))
    print(f"\nper cause ({len(causes)} causes; count, check, signature; then one example)")
    for (check, sig), items in sorted(causes.items(), key=lambda kv: -len(kv[1])):
        v, f = items[0]
        kinds = ", ".join(sorted({x.mutant.kind for x, _ in items}))
        print(f"  {len(items):4d}  {check:9s} {sig}")
        print(f"        [{kinds}] e.g. {v.mutant.id}: {v.mutant.description[:90]}")
        print(f"        {f.detail[:160]}")

    rej = [v.run.elapsed_s for v in verdicts if v.mutant.expect == fuzzing.REJECT
           and v.run.returncode == 2]
    acc = [v.run.elapsed_s for v in verdicts if v.mutant.expect == fuzzing.ACCEPT
           and v.run.returncode == 0]
    print("\nrun times (ratio to the bare start-up in this run)")
    for label, xs in (("refusals (exit 2)", rej), ("controls (exit 0)", acc)):
        if xs:
            print(f"  {label:18s} median {statistics.median(xs):5.2f} s = "
                  f"{statistics.median(xs) / base:4.1f} x, max {max(xs):5.2f} s = "
                  f"{max(xs) / base:4.1f} x  (n = {len(xs)})")
    peak = max(v.run.peak_rss_bytes for v in verdicts) if verdicts else 0
    print(f"  peak RSS of any run {peak / 2**20:.0f} MiB")

    if args.json_path:
        Path(args.json_path).write_text(json.dumps([{
            "id": v.mutant.id, "kind": v.mutant.kind, "category": v.mutant.category,
            "expect": v.mutant.expect, "file": v.mutant.file, "keypath": v.mutant.keypath,
            "description": v.mutant.description, "argv": list(v.mutant.argv),
            "exit": v.run.returncode, "signal": v.run.signal, "timed_out": v.run.timed_out,
            "elapsed_s": v.run.elapsed_s, "peak_rss_mib": v.run.peak_rss_bytes / 2**20,
            "stderr_tail": v.run.stderr[-2000:], "changes": list(v.changes[:20]),
            "failures": [f.__dict__ for f in v.failures]} for v in verdicts], indent=1))
        print(f"wrote {args.json_path}")
    if args.repro:
        out = Path(args.repro)
        out.mkdir(parents=True, exist_ok=True)
        lines = []
        for i, ((check, sig), items) in enumerate(sorted(causes.items(),
                                                         key=lambda kv: -len(kv[1]))):
            m = items[0][0].mutant
            d = out / f"cause{i + 1:03d}"
            (d / m.file).parent.mkdir(parents=True, exist_ok=True)
            (d / m.file).write_bytes(m.content)
            lines.append(f"cause{i + 1:03d}: {check}: {sig}\n  {m.id}: {m.description}\n"
                         f"  copy configs/ to SANDBOX, put cause{i + 1:03d}/{m.file} over it, "
                         f"cd SANDBOX/work; hammerlab {' '.join(m.argv)}\n")
        (out / "README.txt").write_text("".join(lines))
        print(f"wrote {len(lines)} reproducers under {out}")
    return len(verdicts) - len(failing), len(verdicts)


if __name__ == "__main__":
    sys.exit(main())
