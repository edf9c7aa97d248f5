"""Benchmark of the wide-band identification: the accuracy items 1-6 and the
speed, each against its stated truth, with ratios to baselines run in the same process;
and (``--family``) the family of random cases of `identify_family`, hammerlab
beside sdypy-EMA, per class, with the issue's goals.

    python bench/bench_identify.py [--items 1,2,3,4,5,6] [--png results/bench_identify_noise.png]
    python bench/bench_identify.py --family [--cases 72] [--seed 2024] [--markdown docs/identification-family.md]

Truths:

1. synthetic MIMO: the 6-DOF model of tests/test_identification_polymax.py (designed
   mass-normalised modes, one pair at 0.083 of its half-power bandwidth), two
   periodic-random inputs, 2 % noise on the time signals, multi-input H1 over 40 records;
2. single reference: two modes at half their half-power bandwidth through the whole virtual
   impact test (test3's chain, default noise, 4 runs of 20 hits);
3. the default stage, tests 1-7: the model's modes with the sensor's mass
   (``result.modes``); visible modes = the model modes nearest to the peaks that
   `pick_peaks` finds in the exact, noise-free FRF (tests/test_stage_recovery.py); modes
   whose own term lifts the exact FRF by >= 3 dB without a peak of their own are listed
   apart; within 0.2 Hz and 3 % damping; false = no model mode within 1 Hz;
4. the calibrated stage (configs/stage.calibrated.yaml), tests 1-7, plus the issue's named
   modes (745.0/751.4 Hz in test1, 132.9/145.6 Hz in tests 2, 3, 4, 7); within 0.5 Hz and
   5 %; false = no model mode within 1 Hz. Items 3 and 4 also score the peak picker
   (`run_test`'s summary, the paper's method) on the same truths;
5. error against noise: force and response noise 1x, 10x, 100x the defaults, 5, 20, 80
   hits, on the default stage's test3: bias and scatter of frequency and damping over the
   visible modes, printed and plotted (``--png``);
6. side by side on the same stored FRFs (calibrated and default stage, every run): sdypy-EMA
   LSCF (order 60) and SDynPy PolyPy (if importable), their poles picked by an oracle
   (the stable pole nearest to each true mode: the best their GUI user could do), against
   ``identify``'s automatic selection; accuracy and time.

Items 3-5 identify each test as the chain does (`identify_test`: the pooled FRF of the 4
runs identified in full, each run re-estimated from that model, mean and std over the runs);
item 6 identifies every run on its own (`identify`), as the other tools do.

Item 4 also prints the evidence the pooled FRF carries for the calibrated stage's heavily
damped pair (132.9 / 145.6 Hz): from the exact FRF of the chain with the pooled FRF's
variance, the chi-square the best one-pole description leaves (the non-centrality of the
test "one mode or two") against the BIC price of a mode, and the Cramer-Rao standard
deviations of the pair's frequencies and damping ratios (the maximum-likelihood covariance
at the truth, times the window's noise correlation).

Speed: ``identify_test`` on one test (the pooled FRF and 4 runs, orders 1-60, 20-1100 Hz,
2161 lines), CPU and wall time, with the peak picker on the same 5 FRFs as the baseline
measured in the same run. BLAS runs single-threaded here (OPENBLAS_NUM_THREADS=1, set
before numpy loads; `identify` also limits it itself): on this shared 2-core machine a
threaded BLAS slows the small matrices of these fits by tens of times.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import sys
import time
import warnings
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from hammerlab.frf.windows import correct_exponential_damping  # noqa: E402
from hammerlab.identification import identify, identify_test, pick_peaks  # noqa: E402
from hammerlab.identification.stabilization import mac  # noqa: E402
from hammerlab.virtual_test.chain import build_chain, run_test  # noqa: E402
from hammerlab.virtual_test.config import load_test  # noqa: E402

NAMED = {("calibrated", "test1"): (745.0, 751.4), ("calibrated", "test2"): (132.9, 145.6),
         ("calibrated", "test3"): (132.9, 145.6), ("calibrated", "test4"): (132.9, 145.6),
         ("calibrated", "test7"): (132.9, 145.6)}
TOL = {"default": (0.2, 0.03), "calibrated": (0.5, 0.05)}
FALSE_HZ = 1.0
STAGES = {"default": None, "calibrated": str(ROOT / "configs" / "stage.calibrated.yaml")}


def _identify_run(frf, p):
    return identify(frf.frequency_hz, frf.H1, coherence=frf.coherence,
                    n_averages=frf.n_averages, band_hz=(p.f_min_hz, p.f_max_hz),
                    max_order=60, exp_window_tau_s=p.exponential_tau_s)


def _identify_test(res, p):
    return identify_test([r.frf for r in res.runs], res.average,
                         band_hz=(p.f_min_hz, p.f_max_hz),
                         exp_window_tau_s=p.exponential_tau_s, max_order=60)


def _peak_pick(frf, p):
    return pick_peaks(frf.frequency_hz, frf.H1[0], frf.coherence[0], f_min_hz=p.f_min_hz,
                      f_max_hz=p.f_max_hz, prominence_db=p.prominence_db,
                      min_coherence=p.min_coherence, exp_window_tau_s=p.exponential_tau_s)


def visible_modes(chain, spec, res):
    """(visible, contributing): model-mode indices per the module doc's item 3."""
    from test_stage_recovery import exact_frf
    p = spec.processing
    f = res.frequency_hz
    tau = p.exponential_tau_s
    G = exact_frf(chain, f, tau)[0]
    m = res.modes
    elastic = np.flatnonzero(~m.rigid)
    vis = set()
    for pk in pick_peaks(f, G, None, f_min_hz=p.f_min_hz, f_max_hz=p.f_max_hz,
                         prominence_db=p.prominence_db, min_coherence=0.0,
                         exp_window_tau_s=tau):
        vis.add(int(elastic[np.argmin(np.abs(m.frequency_hz[elastic] - pk.frequency_hz))]))
    # a mode's own term: the response system's two poles nearest to the mode's
    rs = chain.response_sys
    poles, R = rs.poles, rs.residues[0, 0]
    contributing = set()
    for r in elastic:
        fr, z = m.frequency_hz[r], m.damping_ratio[r]
        if not (p.f_min_hz <= fr <= p.f_max_hz) or z >= 1:
            continue
        w = 2 * np.pi * fr
        lam = complex(-z * w, w * np.sqrt(1 - z * z))
        j, k = np.argmin(np.abs(poles - lam)), np.argmin(np.abs(poles - np.conj(lam)))
        s = 2j * np.pi * fr + 1.0 / tau
        full = rs(s)[0, 0]
        own = R[j] / (s - poles[j]) + R[k] / (s - poles[k])
        if 20 * np.log10(abs(full) / abs(full - own)) >= 3.0:
            contributing.add(int(r))
    return sorted(vis), sorted(contributing - vis)


def score(found_hz, found_zeta, truth_hz, truth_zeta, want, ftol, ztol):
    """Per wanted mode (error Hz, damping error relative, within tolerance) and the false
    modes (no model mode within FALSE_HZ)."""
    found_hz, found_zeta = np.asarray(found_hz), np.asarray(found_zeta)
    rows = []
    for j in want:
        if found_hz.size:
            k = int(np.argmin(np.abs(found_hz - truth_hz[j])))
            df, dz = found_hz[k] - truth_hz[j], found_zeta[k] / truth_zeta[j] - 1
        else:
            df = dz = np.inf
        rows.append((j, df, dz, abs(df) <= ftol and abs(dz) <= ztol))
    false = [(a, b) for a, b in zip(found_hz, found_zeta)
             if np.min(np.abs(truth_hz - a)) > FALSE_HZ]
    return rows, false


# ----------------------------------------------------------------------------- item 1
def item1():
    from test_identification_polymax import (MIMO_FREQ_HZ, MIMO_REFS, MIMO_ZETA,
                                             mimo_test)
    print("\n== item 1: synthetic MIMO, 6 DOF, 2 references, 2 % time-signal noise, "
          "multi-input H1 (40 records)")
    f, H, var, phi = mimo_test()
    t = time.perf_counter()
    idf = identify(f, H, variance=var, band_hz=(25.0, 380.0), max_order=30)
    dt = time.perf_counter() - t
    print(f"   truth: designed modes; identify {dt:.2f} s, {idf.n_modes} modes")
    print("   mode  f_true[Hz]  f_err[%]  zeta_true  zeta_err[%]  MAC_shape  MAC_particip")
    worst = [0.0, 0.0, 1.0, 1.0]
    for r, (fr, zr) in enumerate(zip(MIMO_FREQ_HZ, MIMO_ZETA)):
        k = int(np.argmin(np.abs(idf.frequency_hz - fr)))
        ef = 100 * (idf.frequency_hz[k] / fr - 1)
        ez = 100 * (idf.damping_ratio[k] / zr - 1)
        ms = float(mac(idf.shapes[:, k], phi[:, r]))
        mp = float(mac(idf.participation[k], phi[list(MIMO_REFS), r]))
        worst = [max(worst[0], abs(ef)), max(worst[1], abs(ez)), min(worst[2], ms),
                 min(worst[3], mp)]
        print(f"   {r + 1:4d}  {fr:10.2f}  {ef:+8.4f}  {zr:9.4f}  {ez:+10.3f}  {ms:9.5f}  "
              f"{mp:12.5f}")
    bw = 2 * MIMO_ZETA[2] * MIMO_FREQ_HZ[2]
    sep = (MIMO_FREQ_HZ[3] - MIMO_FREQ_HZ[2]) / bw
    print(f"   worst: frequency {worst[0]:.4f} % (goal 0.1), damping {worst[1]:.3f} % (goal 2), "
          f"MAC shape {worst[2]:.5f} / participation {worst[3]:.5f} (goal 0.995); "
          f"close pair at {sep:.3f} of its half-power bandwidth separated")


# ----------------------------------------------------------------------------- item 2
def item2():
    from test_identification_polymax import PAIR_HZ, PAIR_ZETA, close_pair_test
    print("\n== item 2: single reference, two modes at half their half-power bandwidth, "
          "virtual impact test at the default noise")
    for seed, noise in ((2016, 1), (1, 1), (2, 1), (2016, 10), (2016, 30), (2016, 100)):
        spec, res = close_pair_test(seed, noise)
        p = spec.processing
        modes = identify_test([r.frf for r in res.runs], res.average, band_hz=(300.0, 500.0),
                              exp_window_tau_s=p.exponential_tau_s, max_order=30).modes
        fm = np.array([m.frequency_hz for m in modes])
        zm = np.array([m.damping_ratio for m in modes])
        out = []
        for fr, zr in zip(PAIR_HZ, PAIR_ZETA):
            k = int(np.argmin(np.abs(fm - fr)))
            out.append(f"{fr:.1f} Hz -> {fm[k]:.2f} Hz ({fm[k] - fr:+.2f}), zeta {zr:.3f} -> "
                       f"{zm[k]:.4f} ({100 * (zm[k] / zr - 1):+.1f} %)")
        peaks = [r.peak_hz_mean for r in res.summary]
        print(f"   seed {seed}, noise x{noise}: " + "; ".join(out) + f"   [peak picker: "
              f"{', '.join(f'{x:.1f}' for x in peaks if 300 <= x <= 500)} Hz]")
    print("   goal (default noise, x1): both within 0.3 Hz, damping within 5 %; x10-x100 show "
          "the margin")


# ----------------------------------------------------------------------------- items 3, 4
def stage_item(stage: str):
    ftol, ztol = TOL[stage]
    print(f"\n== item {3 if stage == 'default' else 4}: {stage} stage, tests 1-7 "
          f"(goal: visible modes within {ftol} Hz and {100 * ztol:.0f} % damping; false = no "
          f"model mode within {FALSE_HZ} Hz)")
    totals = {"polymax": [0, 0, 0], "peaks": [0, 0, 0]}
    times, cpu_times, peak_times = [], [], []
    stored = []
    for i in range(1, 8):
        name = f"test{i}"
        ov = {"stage": STAGES[stage]} if STAGES[stage] else None
        spec = load_test(name, ov)
        chain = build_chain(spec)
        res = run_test(spec, chain=chain)
        p = spec.processing
        t, c = time.perf_counter(), time.process_time()
        ident = _identify_test(res, p)
        times.append(time.perf_counter() - t)
        cpu_times.append(time.process_time() - c)
        t, c = time.perf_counter(), time.process_time()
        for frf in [r.frf for r in res.runs] + [res.average]:
            _peak_pick(frf, p)
        peak_times.append((time.perf_counter() - t, time.process_time() - c))
        stored.append((name, spec, res))
        modes = ident.modes
        m = res.modes
        vis, contrib = visible_modes(chain, spec, res)
        want = set(vis)
        elastic = np.flatnonzero(~m.rigid)
        for hz in NAMED.get((stage, name), ()):
            want.add(int(elastic[np.argmin(np.abs(m.frequency_hz[elastic] - hz))]))
        want = sorted(want)
        poly = score([x.frequency_hz for x in modes], [x.damping_ratio for x in modes],
                     m.frequency_hz, m.damping_ratio, want, ftol, ztol)
        peak = score([r.peak_hz_mean for r in res.summary],
                     [r.damping_ratio_mean for r in res.summary],
                     m.frequency_hz, m.damping_ratio, want, ftol, ztol)
        print(f"   {name}: {len(want)} modes to find" +
              (f"; contributing >= 3 dB without a peak (not scored): "
               f"{', '.join(f'{m.frequency_hz[j]:.1f}' for j in contrib)} Hz" if contrib else ""))
        for (j, df, dz, ok), (_, pdf, pdz, pok) in zip(poly[0], peak[0]):
            print(f"      {m.frequency_hz[j]:8.2f} Hz zeta {m.damping_ratio[j]:.4f} | polymax "
                  f"{df:+7.2f} Hz {100 * dz:+7.1f} % {'ok' if ok else 'MISS'} | peaks "
                  f"{pdf:+7.2f} Hz {100 * pdz:+7.1f} % {'ok' if pok else 'MISS'}")
        for label, (rows, false) in (("polymax", poly), ("peaks", peak)):
            totals[label][0] += sum(ok for *_, ok in rows)
            totals[label][1] += len(rows)
            totals[label][2] += len(false)
            if false:
                print(f"      {label} false modes: " +
                      ", ".join(f"{a:.1f} Hz/{b:.3f}" for a, b in false))
    for label, (ok, n, nf) in totals.items():
        print(f"   {label:8s}: {ok}/{n} within tolerance, {nf} false modes")
    t, c = np.array(times), np.array(cpu_times)
    pt = np.array(peak_times)
    print(f"   identify_test per test (pooled FRF + 4 runs): CPU median {np.median(c):.3f} s, "
          f"max {c.max():.3f} s; wall median {np.median(t):.3f} s, max {t.max():.3f} s (goal "
          f"0.3 s; the wall time includes waiting for the cores other sessions share); the "
          f"peak picker on the same 5 FRFs: CPU median {np.median(pt[:, 1]):.3f} s, wall "
          f"{np.median(pt[:, 0]):.3f} s (ratio, CPU {np.median(c) / np.median(pt[:, 1]):.2f}x, "
          f"wall {np.median(t) / np.median(pt[:, 0]):.2f}x)")
    if stage == "calibrated":
        pair_evidence(stored)
    return stored


def pair_evidence(stored):
    """Item 4's evidence (module doc): one mode or two at 125-160 Hz, from the exact FRF
    with the pooled FRF's variance; and the Cramer-Rao standard deviations of the pair."""
    from hammerlab.identification.polymax import modal_to_pole, pole_to_modal
    from hammerlab.identification.refine import fit_problem, refine_poles
    from hammerlab.identification.variance import (h1_variance, smoothed_variance,
                                                   window_noise_correlation)
    from hammerlab.identification.wideband import _bic_price
    print("   evidence for the pair 132.9 / 145.6 Hz (zeta 0.114 / 0.18, a zeta 0.30 mode at "
          "135.2 Hz between) in the pooled FRF (80 hits); exact FRF, pooled variance, c = 4:")
    for name, spec, res in stored:
        if name not in ("test2", "test3", "test4", "test7"):
            continue
        p = spec.processing
        f_all, av = res.frequency_hz, res.average
        lines = (f_all >= p.f_min_hz) & (f_all <= p.f_max_hz)
        f = f_all[lines]
        H = av.H1[:, None, lines]
        V = smoothed_variance(h1_variance(H, av.coherence[:, None, lines], av.n_averages), H, 5)
        m = res.modes
        el = ~m.rigid
        fm, zm = m.frequency_hz[el], m.damping_ratio[el]
        lam = modal_to_pole(fm, np.minimum(zm, 0.999))
        pair = np.array([int(np.argmin(np.abs(fm - hz))) for hz in (132.9, 145.6)])
        inq = (fm >= 125.0) & (fm <= 160.0)
        bg = ~inq & (fm >= 0.5 * p.f_min_hz) & (fm <= 1.5 * p.f_max_hz) & (zm < 0.99)
        corr = window_noise_correlation(1.0 / float(f[1] - f[0]), p.exponential_tau_s)
        exact = fit_problem(f, res.expected_h1[:, None, lines], V,
                            exp_window_tau_s=p.exponential_tau_s).with_background(lam[bg])
        price = _bic_price(exact.n_real, exact.n_channels, corr)
        one = min(exact.chi2(refine_poles(exact, modal_to_pole([fs], [zs]), zeta_max=0.5,
                                          max_nfev=80).pole_rad_s)
                  for fs in (132.0, 136.0, 140.0, 144.0) for zs in (0.12, 0.18, 0.25))
        two = exact.chi2(refine_poles(exact, lam[pair], zeta_max=0.5,
                                      max_nfev=80).pole_rad_s)
        three = exact.chi2(lam[inq])
        # Cramer-Rao: the covariance at the truth with the variance as given (s^2 = 1)
        others = np.ones(fm.size, bool)
        others[pair] = False
        others &= (fm >= 0.5 * p.f_min_hz) & (fm <= 1.5 * p.f_max_hz) & (zm < 0.99)
        noisy = fit_problem(f, H, V, exp_window_tau_s=p.exponential_tau_s
                            ).with_background(lam[others])
        r0 = refine_poles(noisy, lam[pair], zeta_max=0.5, max_nfev=0)
        k = np.sqrt(corr / r0.cost_reduced)
        crb = "; ".join(f"{fm[j]:.1f} Hz: {a * k:.2f} Hz, {100 * b * k / zm[j]:.1f} %"
                        for j, a, b in zip(pair, r0.frequency_hz_std, r0.damping_ratio_std))
        print(f"      {name}: chi2 left by one pole {one:.0f}, by two {two:.2f}, by the three "
              f"true {three:.2f} (price of a mode {price:.0f}; a run, 20 hits: about "
              f"{one / 4:.0f}); Cramer-Rao std {crb}")


# ----------------------------------------------------------------------------- item 5
def item5(png: Path | None):
    print("\n== item 5: error against noise, default stage test3 (visible modes; bias = mean "
          "of 4 runs - truth, scatter = std over runs)")
    factors, hit_counts = (1, 10, 100), (5, 20, 80)
    table = {}
    for h in hit_counts:
        for k in factors:
            ov = {"noise": {"force": f"{0.01 * k:g} N", "response": f"{0.003 * k:g} m/s^2"},
                  "acquisition": {"hits_per_run": h, "max_hits_per_run": max(3 * h, h + 10)}}
            spec = load_test("test3", ov)
            chain = build_chain(spec)
            res = run_test(spec, chain=chain)
            p = spec.processing
            ids = _identify_test(res, p).runs
            m = res.modes
            vis, _ = visible_modes(chain, spec, res)
            fb, fs, zb, zs, found = [], [], [], [], 0
            for j in vis:
                fr = []
                zr = []
                for idf in ids:
                    if idf.n_modes:
                        q = int(np.argmin(np.abs(idf.frequency_hz - m.frequency_hz[j])))
                        if abs(idf.frequency_hz[q] - m.frequency_hz[j]) <= 2.0:
                            fr.append(idf.frequency_hz[q])
                            zr.append(idf.damping_ratio[q])
                if len(fr) >= 2:
                    found += 1
                    fb.append(np.mean(fr) - m.frequency_hz[j])
                    fs.append(np.std(fr, ddof=1))
                    zb.append(100 * (np.mean(zr) / m.damping_ratio[j] - 1))
                    zs.append(100 * np.std(zr, ddof=1) / m.damping_ratio[j])
            rms = (lambda x: float(np.sqrt(np.mean(np.square(x)))) if x else float("nan"))
            table[(h, k)] = (rms(fb), rms(fs), rms(zb), rms(zs), found, len(vis))
            print(f"   hits {h:2d}, noise x{k:<3d}: frequency bias {table[(h, k)][0]:.3f} Hz, "
                  f"scatter {table[(h, k)][1]:.3f} Hz; damping bias {table[(h, k)][2]:.2f} %, "
                  f"scatter {table[(h, k)][3]:.2f} %  (rms over {found}/{len(vis)} modes found)")
    if png is not None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
        fig = Figure(figsize=(10, 7))
        FigureCanvasAgg(fig)
        axes = fig.subplots(2, 2, sharex=True)
        labels = [("frequency bias, rms [Hz]", 0),
                  ("frequency scatter (std over runs), rms [Hz]", 1),
                  ("damping bias, rms [%]", 2), ("damping scatter (std over runs), rms [%]", 3)]
        for ax, (lab, i) in zip(axes.ravel(), labels):
            for h in hit_counts:
                ys = [max(table[(h, k)][i], 1e-6) for k in factors]
                line, = ax.loglog(factors, ys, "o-", label=f"{h} hits per run")
                for k, y in zip(factors, ys):
                    found, n_vis = table[(h, k)][4], table[(h, k)][5]
                    if found < n_vis:   # the rms is over the modes still found
                        ax.annotate(f"{found}/{n_vis}", (k, y), textcoords="offset points",
                                    xytext=(4, 4), fontsize=7, color=line.get_color())
            ax.set_ylabel(lab)
            ax.grid(True, which="both", alpha=0.3)
        for ax in axes[1]:
            ax.set_xlabel("force and response noise / default (0.01 N, 0.003 m/s^2) [-]")
        axes[0, 0].legend(fontsize=8)
        fig.suptitle("polymax on the default stage's test3: error against noise (visible "
                     "modes, 4 runs; n/6 = modes still found where not all)", fontsize=10)
        fig.tight_layout()
        png.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(png, dpi=100)
        print(f"   plot: {png}")


# ----------------------------------------------------------------------------- item 6
def _oracle(poles_hz, poles_zeta, truth_hz):
    """The pole nearest in frequency to each true mode (the best a GUI user could pick)."""
    out = []
    for fr in truth_hz:
        k = int(np.argmin(np.abs(poles_hz - fr)))
        out.append((poles_hz[k], poles_zeta[k]))
    return out


def sdypy_lscf(f, H, band, order):
    """sdypy-EMA's LSCF: (order of each pole, poles as the data show them, seconds)."""
    import sdypy.EMA as EMA
    with contextlib.redirect_stderr(io.StringIO()), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t = time.perf_counter()
        model = EMA.Model(frf=H, freq=f, lower=band[0], upper=band[1], pol_order_high=order,
                          frf_form="accelerance")
        model.get_poles(show_progress=False)
        dt = time.perf_counter() - t
    orders = np.concatenate([np.full(len(p), q) for q, p in enumerate(model.all_poles)])
    lam = np.concatenate([np.asarray(p) for p in model.all_poles])
    return orders, -np.abs(lam.real) + 1j * np.abs(lam.imag), dt


def polypy(f, H, band, order):
    """SDynPy's PolyPy: (order of each pole, poles, seconds)."""
    import sdynpy as sdpy
    from sdynpy.modal import PolyPy
    with contextlib.redirect_stdout(io.StringIO()), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        coords = sdpy.coordinate_array(node=np.array([[1, 2]]), direction=np.array([[3, 3]]))
        frfs = sdpy.data_array(sdpy.data.FunctionTypes.FREQUENCY_RESPONSE_FUNCTION, f,
                               H[0][None, None], coords)
        t = time.perf_counter()
        pp = PolyPy(frfs, min_frequency=band[0], max_frequency=band[1],
                    displacement_derivative=2)
        pp.compute_poles(np.arange(2, order + 1, 2))
        dt = time.perf_counter() - t
    orders, lam = [], []
    for q, plist in zip(pp.polynomial_orders, pp.pole_list):
        w, z = plist["omega"], plist["zeta"]
        lam.append(-z * w + 1j * w * np.sqrt(np.clip(1 - z * z, 0, None)))
        orders.append(np.full(w.size, q))
    return np.concatenate(orders), np.concatenate(lam), dt


def item6(stored_by_stage):
    from hammerlab.identification.polymax import plscf
    from hammerlab.identification.selection import select_poles
    print("\n== item 6: side by side on the same stored FRFs (every run of every test). "
          "'oracle': the pole of the top 10 orders nearest each true mode (the best a GUI user "
          "could pick); 'auto': hammerlab's clustering selection run on the tool's poles")
    tools = [("sdypy-EMA LSCF", sdypy_lscf)]
    try:
        import sdynpy  # noqa: F401
        tools.append(("SDynPy PolyPy", polypy))
    except Exception as exc:  # pragma: no cover - optional
        print(f"   SDynPy not importable ({exc}); skipped")
    for stage, stored in stored_by_stage.items():
        ftol, ztol = TOL[stage]
        rows: dict = {}
        t_plscf = 0.0

        def add(label, found, truth_f, truth_z, want, dt, m):
            r = rows.setdefault(label, [[], [], 0, 0, 0.0])
            fh = np.array([x[0] for x in found])
            zh = np.array([x[1] for x in found])
            for j in want:
                if fh.size:
                    k = int(np.argmin(np.abs(fh - truth_f[j])))
                    ef, ez = abs(fh[k] - truth_f[j]), abs(zh[k] / truth_z[j] - 1)
                else:
                    ef = ez = np.inf
                r[0].append(ef)
                r[1].append(ez)
                r[2] += ef <= ftol and ez <= ztol
            if "oracle" not in label:
                r[3] += sum(np.min(np.abs(m.frequency_hz[~m.rigid] - a)) > FALSE_HZ for a in fh)
            r[4] += dt

        for name, spec, res in stored:
            p = spec.processing
            tau = p.exponential_tau_s
            band = (p.f_min_hz, p.f_max_hz)
            m = res.modes
            chain = build_chain(spec)
            vis, _ = visible_modes(chain, spec, res)
            elastic = np.flatnonzero(~m.rigid)
            want = set(vis)
            for hz in NAMED.get((stage, name), ()):
                want.add(int(elastic[np.argmin(np.abs(m.frequency_hz[elastic] - hz))]))
            want = sorted(want)
            for r in res.runs:
                frf = r.frf
                t = time.perf_counter()
                idf = _identify_run(frf, p)
                dt = time.perf_counter() - t
                add("hammerlab polymax (auto)", list(zip(idf.frequency_hz, idf.damping_ratio)),
                    m.frequency_hz, m.damping_ratio, want, dt, m)
                lines = (frf.frequency_hz >= band[0]) & (frf.frequency_hz <= band[1])
                t = time.perf_counter()
                plscf(frf.frequency_hz[lines], frf.H1[:, None, lines], max_order=60)
                t_plscf += time.perf_counter() - t
                for tool, fn in tools:
                    try:
                        orders, lam, dtt = fn(frf.frequency_hz, frf.H1, band, 60)
                    except Exception as exc:  # pragma: no cover - optional tool failure
                        print(f"   {tool} failed on {name}: {exc}")
                        continue
                    lam = lam + (1.0 / tau if tau else 0.0)       # the window, per pole
                    w = np.abs(lam)
                    fz, zz = w / (2 * np.pi), -lam.real / w
                    top = orders >= np.sort(np.unique(orders))[-10:][0]
                    ok = top & (zz > 0) & (zz < 1)
                    add(f"{tool} (oracle)", _oracle(fz[ok], zz[ok], m.frequency_hz[want]),
                        m.frequency_hz, m.damping_ratio, want, dtt, m)
                    sel = select_poles(orders, lam, np.ones((lam.size, 1)), band_hz=band)
                    w_sel = np.abs(sel.pole_rad_s)
                    fs_, zs_ = w_sel / (2 * np.pi), -sel.pole_rad_s.real / w_sel
                    add(f"{tool} (auto)", list(zip(fs_, zs_)), m.frequency_hz, m.damping_ratio,
                        want, dtt, m)
        n = len(rows["hammerlab polymax (auto)"][0])
        base = rows["hammerlab polymax (auto)"][4]
        print(f"   {stage} stage ({n} mode estimates, one per run and wanted mode):")
        for label, (ef, ez, nok, nfalse, tt) in rows.items():
            ef, ez = np.array(ef), np.array(ez)
            fin = np.isfinite(ef)
            false = "" if "oracle" in label else f", {nfalse} false"
            print(f"      {label:26s}: {nok}/{ef.size} within tolerance{false}; median |df| "
                  f"{np.median(ef[fin]):.3f} Hz, |dzeta| {100 * np.median(ez[fin]):.2f} %; "
                  f"time {tt:.2f} s ({tt / base:.2f}x polymax)")
        print(f"      hammerlab pLSCF poles only (unweighted, orders 1-60): {t_plscf:.2f} s "
              f"({t_plscf / base:.2f}x polymax)")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--items", default="1,2,3,4,5,6")
    ap.add_argument("--png", default=str(ROOT / "results" / "bench_identify_noise.png"))
    ap.add_argument("--family", action="store_true",
                    help="run the benchmark family (bench/identify_family.py) "
                         "instead of the items")
    ap.add_argument("--cases", type=int, default=72, help="cases of the family")
    ap.add_argument("--seed", type=int, default=2024, help="seed of the family")
    ap.add_argument("--markdown", default=None,
                    help="also write the family's table and goals to this markdown file")
    args = ap.parse_args(argv)
    print(f"bench_identify: OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}")
    if args.family:
        sys.path.insert(0, str(ROOT / "bench"))
        from identify_family import run_family, write_markdown
        rows = run_family(args.cases, args.seed)
        if args.markdown:
            write_markdown(rows, Path(args.markdown), args.cases, args.seed)
        return
    items = {int(x) for x in args.items.split(",")}
    if 1 in items:
        item1()
    if 2 in items:
        item2()
    stored = {}
    if 3 in items or 6 in items:
        stored["default"] = stage_item("default")
    if 4 in items or 6 in items:
        stored["calibrated"] = stage_item("calibrated")
    if 5 in items:
        item5(Path(args.png) if args.png else None)
    if 6 in items:
        item6(stored)
    _ = correct_exponential_damping  # the window correction every tool's poles received


if __name__ == "__main__":
    main()
