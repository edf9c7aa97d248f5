"""Benchmark: how the time of one virtual test grows with hits per run,
record length, model size and response channels, against the expected order.

    python bench/bench_growth.py [--quick] [--repeats 5] [--out results/bench/growth.png]

The cost model of the closed-form records (`hammerlab.poleres.pulse_response`) is linear in
hits x samples x poles x channels; the FFTs of the FRF estimation are n log n in the
record length. Each curve varies one factor of `test3` (the paper's test 3: excitation
``y_slider_top:-Z``, response ``y_stator_top:+Z``) and prints the fitted log-log slope
against the expected exponent; a curve growing faster than expected is flagged (a curve
that grows faster than expected is a bug).

What is timed ("one test"): the run loop of `virtual_test.chain.run_test` exactly as it
runs there: the autorange trial hits, then for each run `records.record_run` (closed-form
pulse responses, trigger, noise, overload clipping, ADC, double-hit screening, re-hits)
and `frf.estimators.h1_h2` (windows, FFTs, H1/H2/coherence). Not timed: process start-up
and imports, reading the configs, `build_chain` (assembly, modes, pole-residue systems;
timed separately, reported as the "model build" curve), and what follows the runs in
`run_test` (wide-band identification, peaks, summary: they depend on the band and the
model order, not on the hits). Every test has one run (``acquisition.runs: 1``); a test
of R runs costs R times the run.

Model size uses a synthetic chain of rigid steel blocks, each on its own ground mount and
joined to the next by a 6-DOF elastic joint, written as a stage YAML in a temporary
folder and read by the project's own `structure.config.load_stage`; it carries test 3's
two points (``y_stator_top`` on the second block, ``y_slider_top`` on the last one), so
the channels are the same as the shipped test's.

Each point records the wall time and the process's user and system CPU time. On the
shared 2-core machine the wall time also holds the waits for the CPU and the kernel's
page faults; the user CPU time is the arithmetic alone. A curve is flagged "FASTER THAN
EXPECTED" when its user CPU time grows faster than the expected order, and "wall FASTER
THAN EXPECTED, user CPU not" when only the wall time does (docs/performance.md, "Cost
curves", says where that comes from).
"""

from __future__ import annotations

import argparse
import gc
import math
import os
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path

from hammerlab.entry import SINGLE_THREAD_ENV

# BLAS on one thread, as `hammerlab` itself runs (`hammerlab.entry`; a value set by the
# user wins): with OpenBLAS's second thread the user CPU was about twice the wall time,
# the spinning thread's, not the arithmetic's. Set before numpy loads its BLAS.
for _k, _v in SINGLE_THREAD_ENV.items():
    os.environ.setdefault(_k, _v)

import numpy as np  # noqa: E402
import yaml  # noqa: E402

from hammerlab.limits import set_allow_large

#: block size (m) and pitch of the synthetic chain, its joint stiffnesses
BLOCK_M = (0.20, 0.20, 0.05)
PITCH_M = 0.25
JOINT_N_PER_UM = 50.0
JOINT_NM_PER_RAD = 1.0e5
#: every block also sits on the ground on its own mount (blocks on a granite base), so the
#: lowest mode stays near 100 Hz however long the chain (a chain held at one end only would
#: drop below the rigid-body threshold of `structure.modal` at a few hundred DOF)
MOUNT_N_PER_UM = 5.0
MOUNT_NM_PER_RAD = 2.0e4


# ----------------------------------------------------------------------------- the model
def chain_stage_config(n_bodies: int) -> dict:
    """A stage config mapping (the layout of configs/stage.yaml) for a chain of
    ``n_bodies`` rigid steel blocks along x, each on its own 6-DOF ground mount and joined
    to the next by a 6-DOF joint: 6 n_bodies DOF, no rigid-body mode. Carries test 3's
    points."""
    if n_bodies < 2:
        raise ValueError("the chain needs at least 2 bodies (test 3's two points)")
    sx, sy, sz = (1e3 * v for v in BLOCK_M)
    pitch = 1e3 * PITCH_M
    names = [f"block_{i + 1}" for i in range(n_bodies)]
    bodies = [{"name": nm, "label": f"block {i + 1}",
               "parts": [{"name": f"{nm}_box", "shape": "box",
                          "size": f"[{sx:g}, {sy:g}, {sz:g}] mm",
                          "center": f"[{i * pitch:g}, 0, 0] mm",
                          "density": "7850 kg/m^3"}]}
              for i, nm in enumerate(names)]
    k = f"{JOINT_N_PER_UM:g} N/um"
    kr = f"{JOINT_NM_PER_RAD:g} N m/rad"
    stiff = {"x": k, "y": k, "z": k}
    rot = {"rx": kr, "ry": kr, "rz": kr}
    mk = f"{MOUNT_N_PER_UM:g} N/um"
    mount = {"x": mk, "y": mk, "z": mk}
    mrot = {a: f"{MOUNT_NM_PER_RAD:g} N m/rad" for a in ("rx", "ry", "rz")}
    joints = {}
    for i, nm in enumerate(names):
        joints[f"mount_{i + 1}"] = {"role": "mount", "between": ["ground", nm],
                                    "at": f"[{i * pitch:g}, 0, {-sz / 2:g}] mm",
                                    "stiffness": dict(mount),
                                    "rotational_stiffness": dict(mrot),
                                    "damping_ratio": 0.03}
    for i in range(1, n_bodies):
        joints[f"link_{i}"] = {"role": "structural", "between": [names[i - 1], names[i]],
                               "at": f"[{(i - 0.5) * pitch:g}, 0, 0] mm",
                               "stiffness": dict(stiff), "rotational_stiffness": dict(rot),
                               "damping_ratio": 0.02}
    last = (n_bodies - 1) * pitch
    points = {
        # off-centre, so the rotations show as in the shipped test
        "y_stator_top": {"body": names[1], "at": f"[{pitch + 60:g}, 40, {sz / 2:g}] mm"},
        "y_slider_top": {"body": names[-1], "at": f"[{last - 50:g}, -30, {sz / 2:g}] mm"},
    }
    return {"name": f"synthetic chain of {n_bodies} blocks",
            "source": "bench/bench_growth.py",
            "motors": "servo",
            "pose": {"x": "0 mm"},
            "pose_axes": {"x": {"direction": "+X", "bodies": [names[-1]],
                                "travel": "[-1, 1] mm"}},
            "bodies": bodies, "points": points, "bearings": {}, "joints": joints}


def write_chain_stage(n_bodies: int, folder) -> Path:
    """`chain_stage_config` as a YAML file in ``folder``; its path."""
    path = Path(folder) / f"chain_{n_bodies}.yaml"
    path.write_text(yaml.safe_dump(chain_stage_config(n_bodies), sort_keys=False))
    return path


def chain_stage(n_bodies: int, folder):
    """The synthetic chain as a `Stage`, read by the project's stage loader."""
    from hammerlab.structure.config import load_stage
    return load_stage(write_chain_stage(n_bodies, folder))


# ----------------------------------------------------------------------------- one test
#: test 3's channels cycled for the channels curve: its six points of the shipped stage
RESPONSE_POINTS = ("y_stator_top", "y_stator_side", "y_stator_end", "y_slider_top",
                   "table_corner", "table_centre")


def responses(n: int) -> list[dict]:
    """``n`` response channels: test 3's ``y_stator_top:+Z`` first, then every point of the
    shipped stage along +Z, +X, +Y, then the same along -Z, -X, -Y (36 distinct)."""
    combos = [(p, d) for s in "+-" for ax in "ZXY" for p in RESPONSE_POINTS
              for d in [s + ax]]
    if n > len(combos):
        raise ValueError(f"at most {len(combos)} distinct channels")
    return [{"point": p, "direction": d} for p, d in combos[:n]]


def test_spec(hits: int = 20, resolution_hz: float = 0.5, n_responses: int = 1,
              stage_path: Path | None = None):
    """Test 3 with one run of ``hits`` hits, the resolution, channels and stage given."""
    from hammerlab.virtual_test.config import load_test
    ov = {"acquisition.runs": 1, "acquisition.hits_per_run": hits,
          "acquisition.max_hits_per_run": max(60, 3 * hits),
          "acquisition.resolution": f"{resolution_hz:g} Hz"}
    if n_responses != 1:
        ov["responses"] = responses(n_responses)
    if stage_path is not None:
        ov["stage"] = str(stage_path)
    return load_test("test3", overrides=ov)


def simulate_and_estimate(chain) -> list:
    """The run loop of `run_test` (see the module docstring): autorange, then each run's
    records and H1/H2. Returns the runs' `FRFEstimate`s."""
    import zlib
    from hammerlab.frf.estimators import h1_h2
    from hammerlab.virtual_test.chain import windows
    from hammerlab.virtual_test.records import autorange, record_run
    spec = chain.spec
    ss = np.random.SeedSequence([spec.seed, zlib.crc32(spec.name.encode())])
    rng_range, *rng_runs = [np.random.default_rng(s) for s in ss.spawn(1 + spec.acquisition.runs)]
    ranges = autorange(chain, rng_range)
    fs = chain.daq.sample_rate_hz
    wf, wr = windows(spec, chain.daq.n_samples, fs)
    out = []
    for r, rng in enumerate(rng_runs, start=1):
        force, resp, rows = record_run(chain, r, rng, ranges)
        acc = np.array([row.accepted for row in rows])
        out.append(h1_h2(force, resp, fs, wf, wr, use=acc,
                         bandwidth_hz=spec.acquisition.bandwidth_hz))
    return out


def _clear_caches():
    """Forget the pulse engine's e^{lambda k dt} cache, so every timing pays it once, as a
    test of a new system does."""
    from hammerlab import poleres
    poleres._DECAY_CACHE.clear()


# ----------------------------------------------------------------------------- the curves
CURVES = {
    # name: (x label, unit, expected model, expected-order text)
    "hits": ("hits per run", "hits", "linear", "hits^1"),
    "record": ("record length", "samples", "nlogn", "n log n"),
    "dof": ("model size", "DOF", "linear", "poles^1"),
    "build": ("model build (build_chain)", "DOF", "cubic", "DOF^3 (dense eigh)"),
    "channels": ("response channels", "channels", "linear", "channels^1"),
}


def plan(quick: bool) -> dict:
    if quick:
        return {"hits": [5, 50, 500], "resolution": [0.5, 0.2, 0.1],
                "bodies": [4, 16, 48], "channels": [1, 6, 18]}
    return {"hits": [5, 20, 100, 500, 2000], "resolution": [0.5, 0.25, 0.1, 0.05],
            "bodies": [4, 8, 16, 32, 64], "channels": [1, 3, 10, 30]}


def _cpu() -> tuple[float, float]:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime, r.ru_stime


def measure(points: list, repeats: int, progress) -> tuple[dict, dict]:
    """``points``: (curve, x, make_chain) tuples. A first, untimed pass warms up (the
    first test of a size pays the page faults of its arrays: up to 3x the steady time);
    then every repeat walks all points once (interleaved, so a change of the shared
    machine's load spreads over all of them). Returns ({(curve, x): [(wall, user CPU,
    system CPU) s, ...]}, the model build in the ``build`` curve; {(curve, x): poles of
    the response chain})."""
    times: dict = {}
    poles = {}
    for rep in range(-1, repeats):
        for curve, x, make in points:
            _clear_caches()
            gc.collect()
            u0, s0 = _cpu()
            t = time.perf_counter()
            ch = make()
            t_build = time.perf_counter() - t
            u1, s1 = _cpu()
            t = time.perf_counter()
            simulate_and_estimate(ch)
            t_run = time.perf_counter() - t
            u2, s2 = _cpu()
            poles[(curve, x)] = ch.response_sys.n_poles
            del ch
            if rep < 0:
                continue
            if curve == "dof":
                times.setdefault(("build", x), []).append((t_build, u1 - u0, s1 - s0))
            times.setdefault((curve, x), []).append((t_run, u2 - u1, s2 - s1))
            progress(rep, curve, x, t_run)
    return times, poles


def expected(model: str, x: np.ndarray) -> np.ndarray:
    return {"linear": x, "nlogn": x * np.log(x), "cubic": x ** 3}[model]


def fit(xs, ts, model):
    """(free log-log slope, expected local exponent over the range, constant of the
    expected-order line c f(x) fitted through the points in log space)."""
    lx, lt = np.log(xs), np.log(ts)
    slope = float(np.polyfit(lx, lt, 1)[0])
    fx = expected(model, np.asarray(xs, float))
    exp_slope = float(np.polyfit(lx, np.log(fx), 1)[0])
    c = float(np.exp(np.mean(lt - np.log(fx))))
    return slope, exp_slope, c


def tail_slope(xs, ts) -> float:
    """Slope of the last two points: fixed costs flatten the small end of a curve, so
    the growth shows here."""
    return float(np.log(ts[-1] / ts[-2]) / np.log(xs[-1] / xs[-2]))


#: a slope this much above the expected exponent is flagged (timing noise on a shared
#: machine moves a slope by a few hundredths over a decade)
TOLERANCE = 0.15


def curve_results(times: dict) -> dict:
    """Per curve: medians of wall, user and system time per point, the fits and the
    verdict."""
    results = {}
    for name, (label, unit, model, order) in CURVES.items():
        xs = sorted({x for (c, x) in times if c == name})
        if len(xs) < 2:
            continue
        med = np.array([[statistics.median(r[k] for r in times[(name, x)]) for k in range(3)]
                        for x in xs])
        wall, user, sys_ = med.T
        slope, exp_slope, c = fit(xs, wall, model)
        tail = tail_slope(xs, wall)
        u_slope = fit(xs, np.maximum(user, 1e-4), model)[0]
        u_tail = tail_slope(xs, np.maximum(user, 1e-4))
        fast_wall = max(slope, tail) > exp_slope + TOLERANCE
        fast_user = max(u_slope, u_tail) > exp_slope + TOLERANCE
        if fast_user:
            verdict = "FASTER THAN EXPECTED"
        elif fast_wall:
            verdict = "wall FASTER THAN EXPECTED, user CPU not"
        else:
            verdict = "ok"
        results[name] = dict(label=label, unit=unit, model=model, order=order, xs=xs,
                             wall=wall, user=user, sys=sys_, slope=slope, tail=tail,
                             u_slope=u_slope, u_tail=u_tail, exp_slope=exp_slope, c=c,
                             verdict=verdict)
    return results


def table(results) -> list[str]:
    lines = [f"{'curve':<26} {'range':>19} {'wall s':>13} {'slope':>5} {'tail':>5} "
             f"{'cpu sl':>6} {'cpu tl':>6} {'expect':>6}  verdict"]
    for r in results.values():
        rng = f"{r['xs'][0]:g}-{r['xs'][-1]:g} {r['unit']}"
        w = f"{r['wall'][0]:.3g}-{r['wall'][-1]:.3g}"
        lines.append(f"{r['label']:<26} {rng:>19} {w:>13} {r['slope']:5.2f} {r['tail']:5.2f} "
                     f"{r['u_slope']:6.2f} {r['u_tail']:6.2f} {r['exp_slope']:6.2f}  "
                     f"{r['verdict']} ({r['order']})")
    return lines


def plot(results, out: Path, title: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter
    n = len(results)
    cols = 3
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.4 * cols, 3.7 * rows), squeeze=False)
    for ax, r in zip(axes.flat, results.values()):
        xs = np.asarray(r["xs"], float)
        ax.loglog(xs, r["wall"], "o", label="measured, wall (median)")
        ax.loglog(xs, np.maximum(r["user"], 1e-4), "s", mfc="none", ms=5,
                  label="measured, user CPU (median)")
        xx = np.geomspace(xs[0], xs[-1], 50)
        ax.loglog(xx, r["c"] * expected(r["model"], xx), "-",
                  label=f"expected {r['order']}, fitted")
        ax.set_xlabel(f"{r['label']} ({r['unit']})")
        ax.set_ylabel("time of one test (s)" if r["model"] != "cubic" else "build time (s)")
        ax.set_title(f"wall slope {r['slope']:.2f} (tail {r['tail']:.2f}), "
                     f"expected {r['exp_slope']:.2f}", fontsize=8)
        ax.xaxis.set_minor_formatter(NullFormatter())   # 2x10^1 3x10^1 ... overlap
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=6.5)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="3 points per curve, 2 repeats (~1 min)")
    ap.add_argument("--repeats", type=int, default=None,
                    help="timed passes after the warm-up, the median is kept (default 5, "
                         "--quick 2)")
    ap.add_argument("--out", type=Path, default=Path("results/bench/growth.png"))
    ap.add_argument("--curves", default="hits,record,dof,channels",
                    help="comma-separated subset of hits,record,dof,channels")
    args = ap.parse_args(argv)
    print("malloc: " + os.environ.get("MALLOC_MMAP_MAX_", "glibc defaults (set "
                                      "MALLOC_MMAP_MAX_ / MALLOC_TRIM_THRESHOLD_ to tune)"))
    repeats = args.repeats or (2 if args.quick else 5)
    p = plan(args.quick)
    wanted = set(args.curves.split(","))
    set_allow_large(True)          # 2000 hits of 8192 samples is above the job limit
    from hammerlab.virtual_test.chain import build_chain

    with tempfile.TemporaryDirectory() as tmp:
        pts = []
        if "hits" in wanted:
            pts += [("hits", h, (lambda h=h: build_chain(test_spec(hits=h))))
                    for h in p["hits"]]
        if "record" in wanted:
            for df in p["resolution"]:
                spec = test_spec(resolution_hz=df)
                n = build_chain(spec).daq.n_samples
                pts.append(("record", n, (lambda df=df: build_chain(test_spec(resolution_hz=df)))))
        if "dof" in wanted:
            for nb in p["bodies"]:
                path = write_chain_stage(nb, tmp)
                pts.append(("dof", 6 * nb, (lambda path=path: build_chain(test_spec(stage_path=path)))))
        if "channels" in wanted:
            pts += [("channels", c, (lambda c=c: build_chain(test_spec(n_responses=c))))
                    for c in p["channels"]]

        t_all = time.perf_counter()

        def progress(rep, curve, x, t):
            print(f"  [{rep + 1}/{repeats}] {curve:<8} {x:>7g}: {t:7.3f} s", file=sys.stderr,
                  flush=True)
        times, poles = measure(pts, repeats, progress)
        wall = time.perf_counter() - t_all

    results = curve_results(times)
    print(f"one virtual test (test 3, 1 run: autorange + records + H1/H2), median of "
          f"{repeats} after a warm-up pass; load average {os.getloadavg()[0]:.2f} on "
          f"{os.cpu_count()} cores")
    print("defaults: 20 hits, df 0.5 Hz (8192 samples), 24 DOF (shipped stage), 1 channel")
    if "dof" in results:
        print("poles of the response chain per model size: " + ", ".join(
            f"{x} DOF: {poles[('dof', x)]}" for x in results["dof"]["xs"]))
    for line in table(results):
        print(line)
    print(f"slope: least-squares log-log slope of all points; tail: of the last two; cpu: "
          f"the same of the user CPU time; expect: the expected order's own log-log slope "
          f"over the range; flagged when a slope or tail exceeds it by more than "
          f"{TOLERANCE}")
    for name, r in results.items():
        print(f"  {name}: " + ", ".join(
            f"{x:g}: {w:.3f} s (user {u:.3f}, sys {s_:.3f})"
            for x, w, u, s_ in zip(r["xs"], r["wall"], r["user"], r["sys"])))
    plot(results, args.out, f"hammerlab virtual test 3 (1 run), median of {repeats}")
    print(f"plot: {args.out}   (bench wall time {wall:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
