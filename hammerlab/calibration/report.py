"""Showing a calibration: the calibrated stage file, a Markdown report, JSON and plots.

Everything here takes a `fit.Calibration` (and the unlisted-mode list) and writes files;
nothing here computes the fit.
"""

from __future__ import annotations

import datetime as _dt
import json
from pathlib import Path

import numpy as np
import yaml


def _pct(x) -> str:
    return "-" if x is None or not np.isfinite(x) else f"{x:+.1f}"


def summary(ev) -> dict:
    e = np.abs(ev.errors_pct())
    ok = np.isfinite(e)
    return {"good": int(ev.n_good()), "matched": int(ev.n_matched), "rows": len(ev.pairs),
            "shapes_agree": int(ev.n_shape_ok),
            "mean_abs_error_pct": float(np.mean(e[ok])) if ok.any() else None,
            "max_abs_error_pct": float(np.max(e[ok])) if ok.any() else None,
            "objective": ev.cost}


def _summary_line(ev) -> str:
    s = summary(ev)
    return (f"{s['good']}/{s['rows']} rows within 10 % with the table's shape (paired "
            f"{s['matched']}, shapes agree {s['shapes_agree']}), "
            f"|error| mean {s['mean_abs_error_pct']:.2f} %, max {s['max_abs_error_pct']:.2f} %, "
            f"objective {s['objective']:.5g}")


def calibrated_stage_text(cal, stage_data_after: dict, *, command: str, stage_path: str,
                          table_path: str, params_path: str) -> str:
    """The full calibrated stage file: a comment header (how, from what, when) + the YAML."""
    now = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    P = cal.params.parameters
    lines = [
        "# Calibrated stage model: GENERATED, do not edit by hand (edit the parameter file and",
        "# re-run the command below).",
        f"# command:    {command}",
        f"# made:       {now}",
        f"# from:       {stage_path}",
        f"# table:      {table_path}",
        f"# parameters: {params_path} ({len(P)} free parameters, seed {cal.seed}, "
        f"{len(cal.starts)} starts)",
        f"# objective:  {cal.after.cost:.6g} (sum of squared residuals: relative frequency "
        "errors + shape, label-margin and spacing penalties; see docs/calibration.md)",
        f"# before:     {_summary_line(cal.before)}",
        f"# after:      {_summary_line(cal.after)}",
        "# Parameters changed from the source file (start -> result [bounds], linearised 1-sigma):",
    ]
    for j, p in enumerate(P):
        sd = cal.identifiability.std_ln[j]
        unc = "NOT IDENTIFIED by the table" if not np.isfinite(sd) else f"+-{100 * sd:.1f} %"
        lines.append(f"#   {p.key}: {p.fmt(p.start)} -> {p.fmt(cal.after.values[j])} "
                     f"[{p.fmt(p.lower)}, {p.fmt(p.upper)}], {unc}")
    lines.append("# The [paper]/[chosen] comments of the source file are not repeated here: read "
                 "them there.")
    body = yaml.safe_dump(stage_data_after, sort_keys=False, allow_unicode=True, width=100,
                          default_flow_style=None)
    return "\n".join(lines) + "\n\n" + body


def per_mode_rows(cal) -> list[dict]:
    out = []
    for a, b in zip(cal.before.pairs, cal.after.pairs):
        out.append({"row": a.row, "table_hz": a.table_hz, "table_shape": "+".join(a.shape),
                    "before_hz": a.model_hz, "before_error_pct": None if a.error is None else 100 * a.error,
                    "before_shape_ok": a.shape_ok, "before_label": a.label,
                    "after_hz": b.model_hz, "after_error_pct": None if b.error is None else 100 * b.error,
                    "after_shape_ok": b.shape_ok, "after_label": b.label,
                    "after_label_margin": b.label_margin, "after_spacing": b.spacing})
    return out


def parameter_rows(cal) -> list[dict]:
    I = cal.identifiability
    out = []
    for j, p in enumerate(cal.params.parameters):
        v = cal.after.values[j]
        at_bound = abs(p.to_u(v)) < 1e-3 or abs(p.to_u(v) - 1) < 1e-3
        sd = float(I.std_ln[j])
        out.append({"key": p.key, "unit": p.unit, "lower": p.to_unit(p.lower),
                    "upper": p.to_unit(p.upper), "start": p.to_unit(p.start),
                    "result": p.to_unit(v), "at_bound": bool(at_bound),
                    "identified": bool(I.identified[j]),
                    "std_rel": sd if np.isfinite(sd) else None,
                    "max_abs_sensitivity": float(np.max(np.abs(I.sensitivity[:, j])))
                    if I.sensitivity.size else 0.0,
                    "sensitivity": {str(r): float(s) for r, s in zip(I.rows, I.sensitivity[:, j])},
                    "reason": p.reason})
    return out


def markdown(cal, unlisted, *, command: str, n_band_unlisted_limit: int = 5) -> str:
    I = cal.identifiability
    L = [f"# Calibration report", "", f"Command: `{command}`", "",
         f"Runtime {cal.runtime_s:.1f} s, {cal.n_evaluations} model evaluations, seed {cal.seed}, "
         f"{len(cal.starts)} starts.", "",
         f"- before: {_summary_line(cal.before)}", f"- after:  {_summary_line(cal.after)}", "",
         "## Parameters", "",
         "| parameter | unit | lower | upper | start | result | 1-sigma (lin.) | max abs d ln f / d ln p |",
         "|---|---|---|---|---|---|---|---|"]
    for r in parameter_rows(cal):
        sd = "not identified" if not r["identified"] else f"{100 * r['std_rel']:.1f} %"
        L.append(f"| `{r['key']}` | {r['unit'] or '-'} | {r['lower']:.4g} | {r['upper']:.4g} | "
                 f"{r['start']:.4g} | {r['result']:.4g}{' (at bound)' if r['at_bound'] else ''} | "
                 f"{sd} | {r['max_abs_sensitivity']:.3g} |")
    L += ["", "## Per-mode errors (vs the table's experiment column; shape verdict of the same pair)",
          "", "| row | table [Hz] | shape | before [Hz] | err [%] | shape ok | after [Hz] | err [%] | shape ok | after label | label margin |",
          "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in per_mode_rows(cal):
        def hz(x):
            return "-" if x is None else f"{x:.1f}"
        def ok(x):
            return "-" if x is None else ("yes" if x else "no")
        L.append(f"| {r['row']} | {r['table_hz']:.0f} | {r['table_shape']} | {hz(r['before_hz'])} | "
                 f"{_pct(r['before_error_pct'])} | {ok(r['before_shape_ok'])} | {hz(r['after_hz'])} | "
                 f"{_pct(r['after_error_pct'])} | {ok(r['after_shape_ok'])} | {r['after_label'] or '-'} | "
                 f"{'-' if r['after_label_margin'] is None else format(r['after_label_margin'], '.2f')} |")
    L += ["", "## Conditioning and identifiability", "",
          f"Singular values of the normalised sensitivity matrix (rows: {len(I.rows)} matched modes): "
          + ", ".join(f"{s:.3g}" for s in I.singular_values),
          f"; condition number {I.condition:.3g}. Assumed measurement uncertainty "
          f"{100 * I.sigma:g} % (1-sigma) per frequency.", ""]
    if I.unidentifiable:
        L.append("Directions the table cannot determine (linearised 1-sigma of the combination "
                 "above 50 % in ln p); the parameters in them are reported as not identified:")
        L.append("")
        for s, combo in I.unidentifiable:
            terms = " ".join(f"{w:+.2f} ln({k})" for k, w in combo.items())
            L.append(f"- singular value {s:.3g}: {terms}")
    else:
        L.append("Every direction is determined to better than 50 % (linearised).")
    L += ["", "## Random starts (spread of the optimum)", "",
          "| start | objective | matched | shapes ok | max err [%] | mean err [%] | nfev |",
          "|---|---|---|---|---|---|---|"]
    for i, s in enumerate(cal.starts):
        L.append(f"| {i}{' (stage values)' if i == 0 else ''} | {s.cost:.5g} | {s.n_matched} | "
                 f"{s.n_shape_ok} | {s.max_error_pct:.2f} | {s.mean_error_pct:.2f} | {s.nfev} |")
    n_near, lo, hi, alo, ahi = cal.spread()
    L += ["", f"Spread of each parameter over the {n_near} starts within 1.5 x the best objective "
          "(and over all starts):", "", "| parameter | best | near-best min | near-best max | all min | all max |",
          "|---|---|---|---|---|---|"]
    for j, p in enumerate(cal.params.parameters):
        L.append(f"| `{p.key}` | {p.fmt(cal.after.values[j])} | {p.fmt(lo[j])} | {p.fmt(hi[j])} | "
                 f"{p.fmt(alo[j])} | {p.fmt(ahi[j])} |")
    rob = cal.robustness
    L += ["", f"## Robustness (every parameter +-{100 * rob.step:g} %, {rob.n_checked} models)", ""]
    L.append("No matched mode changed partner (MAC >= 0.9), label or shape verdict."
             if rob.ok else "Violations:\n\n" + "\n".join(f"- {v}" for v in rob.violations))
    vis = [u for u in unlisted if u.visible_in]
    L += ["", f"## Model modes in 60-1100 Hz that the table does not list: {len(unlisted)} "
          f"({len(vis)} visible as a >= 3 dB peak in a test FRF)", "",
          "| mode | f [Hz] | damping | label | visible in | peak prominence per test [dB] |",
          "|---|---|---|---|---|---|"]
    for u in unlisted:
        prom = ", ".join(f"{t}: {'-' if not np.isfinite(p) else format(p, '.1f')}"
                         for t, p in u.prominence_db.items())
        L.append(f"| {u.mode + 1} | {u.frequency_hz:.1f} | {u.damping_ratio:.3f} | {u.label} | "
                 f"{', '.join(u.visible_in) or 'none'} | {prom} |")
    return "\n".join(L) + "\n"


def json_report(cal, unlisted) -> dict:
    I = cal.identifiability
    return {"before": summary(cal.before), "after": summary(cal.after),
            "parameters": parameter_rows(cal), "modes": per_mode_rows(cal),
            "singular_values": I.singular_values.tolist(), "condition": I.condition,
            "unidentifiable": [{"singular_value": s, "combination": c} for s, c in I.unidentifiable],
            "starts": [{"objective": s.cost, "matched": s.n_matched, "shapes_agree": s.n_shape_ok,
                        "max_abs_error_pct": s.max_error_pct, "mean_abs_error_pct": s.mean_error_pct,
                        "values_si": list(s.values)} for s in cal.starts],
            "robustness": {"step": cal.robustness.step, "violations": list(cal.robustness.violations)},
            "unlisted_modes": [{"mode": u.mode + 1, "frequency_hz": u.frequency_hz,
                                "damping_ratio": u.damping_ratio, "label": u.label,
                                "visible_in": u.visible_in,
                                "prominence_db": {k: (v if np.isfinite(v) else None)
                                                  for k, v in u.prominence_db.items()}}
                               for u in unlisted],
            "runtime_s": cal.runtime_s, "n_evaluations": cal.n_evaluations, "seed": cal.seed}


def plot_errors(cal, path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rows = per_mode_rows(cal)
    x = np.arange(len(rows))
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for k, (key, okk, lab, col) in enumerate([("before_error_pct", "before_shape_ok", "before", "0.6"),
                                              ("after_error_pct", "after_shape_ok", "after", "C0")]):
        for i, r in enumerate(rows):
            e = r[key]
            if e is None:
                ax.text(i + (k - 0.5) * 0.4, 0, "x", ha="center", va="center", color=col)
                continue
            ax.bar(i + (k - 0.5) * 0.4, e, 0.4, color=col, edgecolor="k",
                   hatch=None if r[okk] else "//", label=lab if i == 0 else None)
    ax.axhline(0, color="k", lw=0.8)
    for lim in (-10, 10):
        ax.axhline(lim, color="r", lw=0.8, ls="--")
    ax.set_xticks(x, [f"{r['row']}\n{r['table_hz']:.0f} Hz\n{r['table_shape']}" for r in rows],
                  fontsize=7)
    ax.set_xlabel("Table 2 row (measured frequency, shape)")
    ax.set_ylabel("frequency error vs measurement [%]")
    ax.set_title("Per-mode error before / after calibration (hatched: shape disagrees; x: unmatched)")
    if ax.get_legend_handles_labels()[0]:        # no legend over a figure without bars
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_sensitivity(cal, path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    I = cal.identifiability
    S = I.sensitivity
    fig, ax = plt.subplots(figsize=(1.2 + 0.55 * S.shape[1], 1.5 + 0.4 * S.shape[0]))
    lim = max(float(np.max(np.abs(S))), 1e-6) if S.size else 1.0
    im = ax.imshow(S, cmap="RdBu_r", vmin=-lim, vmax=lim, aspect="auto")
    ax.set_xticks(range(S.shape[1]), [p.key for p in cal.params.parameters], rotation=70,
                  ha="right", fontsize=7)
    ax.set_yticks(range(S.shape[0]), [f"row {r}" for r in I.rows], fontsize=7)
    ax.set_xlabel("parameter p")
    ax.set_ylabel("matched Table 2 row (mode frequency f)")
    fig.colorbar(im, ax=ax, label="normalised sensitivity d ln f / d ln p [-]")
    ax.set_title("Sensitivity at the calibrated model")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write_all(cal, unlisted, folder, *, command: str) -> list[Path]:
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    p = folder / "calibration.md"
    p.write_text(markdown(cal, unlisted, command=command), encoding="utf-8")
    out.append(p)
    p = folder / "calibration.json"
    p.write_text(json.dumps(json_report(cal, unlisted), indent=1, default=float), encoding="utf-8")
    out.append(p)
    for name, fn in (("errors.png", plot_errors), ("sensitivity.png", plot_sensitivity)):
        fn(cal, folder / name)
        out.append(folder / name)
    return out
