"""`hammerlab campaign-report DIR`: summary tables and review plots of a campaign folder.

Reads only ``DIR/index.csv`` and ``DIR/campaign.json`` (never the HDF5 files), so a
report of a 1,000-case campaign is quick. Tables (CSV, also printed):

* ``modes.csv``: per table mode over all complete cases: how often it was picked, the
  mean and spread of the picked frequency, its error against the paper's experiment
  column (Bao & Mao 2016, Table 2) and the mean damping ratio;
* ``by_<key path>.csv``: the same per swept value (numeric random values in quantile bins).

Plots (PNG), every axis with its unit:

* ``frequency_vs_<key path>.png``: picked frequency vs each swept parameter (the random
  seed only when nothing else is swept: it is no physical axis), one panel per table mode
  picked in those cases (a mode without data gets no panel), categories spread so cases
  do not hide each other; error bars are each case's run-to-run std with caps, and each
  panel's title says how large the largest std is and when it is smaller than the marker
  (measured on the drawn axes), or that a mode was picked in one run only;
* ``error_by_mode.png``: the error distribution per mode, every case drawn over its box,
  n per mode;
* ``sensor_mass_shift.png``: the sensor mass-loading shift (when ``sensor.model`` is swept:
  cases equal but for the sensor), n pairs per mode, no error bar for a single pair.

The figures are built by `plot_vs_param`, `errors_figure` and `sensor_shift_figure`
(matplotlib figures, not saved), from `mode_panels` (the data of each panel).
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..comparison.table import load_table
from ..errors import InputError
from .distributions import split_quantity
from .case_index import INDEX_CSV, PLAN_JSON, mode_prefix

MAX_BINS = 5


@dataclass
class Report:
    printed: list = field(default_factory=list)   # (title, text)
    files: list = field(default_factory=list)


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _safe(key: str) -> str:
    return re.sub(r"[^A-Za-z0-9_]+", "_", key).strip("_")


def numeric_column(values: pd.Series):
    """(numbers, unit) if every value is a number with one common unit, else None."""
    nums, unit_set = [], set()
    for v in values:
        if isinstance(v, float) and np.isnan(v):
            return None
        try:
            x, u = split_quantity(v if not isinstance(v, str) else v.strip())
        except ValueError:
            return None
        nums.append(x)
        unit_set.add(u)
    if len(unit_set) != 1:
        return None
    return np.array(nums, float), unit_set.pop()


def load_campaign_dir(directory: Path):
    """(plan, index frame, table) of a campaign folder; errors name the missing file."""
    idx, plan_path = directory / INDEX_CSV, directory / PLAN_JSON
    for p in (idx, plan_path):
        if not p.exists():
            raise InputError("not a campaign folder (run `hammerlab campaign` first)",
                             file=str(p))
    plan = json.loads(plan_path.read_text())
    df = pd.read_csv(idx, dtype={k: str for k in ["case_id", "study", "test", "status",
                                                   "error", *plan["swept"]]},
                     keep_default_na=False, na_values={})
    for c in df.columns:
        if c.startswith("mode_"):
            df[c] = pd.to_numeric(df[c].replace("", np.nan))
    table = load_table(plan.get("table") or None)
    return plan, df, table


def _mode_stats(sub: pd.DataFrame, t) -> dict:
    p = mode_prefix(t.experiment_hz)
    f = sub[f"{p}_hz_mean"].dropna()
    z = sub[f"{p}_damping_ratio_mean"].dropna()
    err = (f - t.experiment_hz) / t.experiment_hz * 100
    return {"table_row": t.row, "experiment_hz": t.experiment_hz,
            "simulation_hz": t.simulation_hz, "n_cases": len(sub), "n_picked": len(f),
            "picked_fraction": len(f) / len(sub) if len(sub) else np.nan,
            "hz_mean": f.mean(), "hz_std": f.std(ddof=1) if len(f) > 1 else np.nan,
            "hz_min": f.min(), "hz_max": f.max(),
            "run_std_hz_mean": sub[f"{p}_hz_std"].dropna().mean(),
            "error_pct_mean": err.mean(), "error_pct_std": err.std(ddof=1) if len(f) > 1
            else np.nan, "damping_ratio_mean": z.mean()}


def _groups(df: pd.DataFrame, key: str):
    """(label, sub-frame) per swept value; numeric columns with many values are binned."""
    have = df[df[key] != ""]
    num = numeric_column(have[key])
    if num is not None and len(set(num[0])) > MAX_BINS:
        x, unit = num
        edges = np.unique(np.quantile(x, np.linspace(0, 1, MAX_BINS + 1)))
        which = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, len(edges) - 2)
        for b in range(len(edges) - 1):
            sel = which == b
            if sel.any():
                close = "]" if b == len(edges) - 2 else ")"
                yield f"[{edges[b]:.4g}, {edges[b + 1]:.4g}{close} {unit}", have[sel]
    else:
        order = (np.argsort(num[0], kind="stable") if num is not None
                 else np.arange(len(have)))
        seen = []
        for v in have[key].iloc[order]:
            if v not in seen:
                seen.append(v)
        for v in seen:
            yield v, have[have[key] == v]


def build_report(directory: Path, out: Path | None = None) -> Report:
    """The tables and plots of the campaign in ``directory``, written into ``out``
    (default ``directory/report/``) through `outputs.staged`: all files or none, no link
    there written through, other files left alone."""
    from ..outputs import named_target, staged
    plan, df, table = load_campaign_dir(directory)
    final = named_target(out) if out is not None else Path(directory) / "report"
    with staged(final) as tmp:
        rep = _build(plan, df, table, tmp)
    rep.files = [final / Path(p).relative_to(tmp) for p in rep.files]
    return rep


def _build(plan, df, table, out: Path) -> Report:
    rep = Report()
    done = df[df["status"] == "done"]
    n_fail = int((df["status"] == "failed").sum())
    n_pend = int((df["status"] == "pending").sum())
    rep.printed.append((f"campaign {plan['name']}: {len(df)} cases, {len(done)} done, "
                        f"{n_fail} failed, {n_pend} pending", ""))
    if n_fail:
        fails = df[df["status"] == "failed"][["case_id", "test", "error"]]
        rep.printed.append(("failed cases", fails.to_string(index=False)))

    modes = pd.DataFrame([_mode_stats(done, t) for t in table])
    _write(rep, modes, out / "modes.csv", "per table mode (all complete cases); error vs "
                                          "the paper's experiment column")
    for key in plan["swept"]:
        rows = []
        for label, sub in _groups(done, key):
            sub_done = sub
            for t in table:
                s = _mode_stats(sub_done, t)
                if s["n_picked"]:
                    rows.append({key: label, **s})
        if rows:
            _write(rep, pd.DataFrame(rows), out / f"by_{_safe(key)}.csv", f"per {key}")
    if len(done):
        rep.files += _plot_vs_params(done, plan["swept"], table, out, rep)
        rep.files.append(_plot_errors(done, table, out / "error_by_mode.png", plan["name"]))
        if "sensor.model" in plan["swept"]:
            p = _plot_sensor_shift(done, plan["swept"], table, out / "sensor_mass_shift.png",
                                   rep)
            if p:
                rep.files.append(p)
    return rep


def _write(rep: Report, frame: pd.DataFrame, path: Path, title: str) -> None:
    frame.to_csv(path, index=False)
    rep.files.append(path)
    show = frame.drop(columns=[c for c in ("simulation_hz", "hz_min", "hz_max",
                                           "picked_fraction") if c in frame], errors="ignore")
    show = show[show["n_picked"] > 0] if "n_picked" in show else show
    rep.printed.append((title, show.to_string(index=False, float_format=lambda x: f"{x:.4g}")))


def _picked_modes(df, table):
    return [t for t in table if df[f"{mode_prefix(t.experiment_hz)}_hz_mean"].notna().any()]


# plot styling, one place: markers and error bars a reviewer can see
MARKER_PT = 5.0            # marker diameter, points
ERRORBAR = dict(fmt="o", ms=MARKER_PT, mfc="C0", mec="k", mew=0.5, ecolor="C3",
                elinewidth=1.4, capsize=4, capthick=1.4, zorder=3)
JITTER = 0.3               # categorical axes: cases spread over this width per category
HZ = "[Hz]"


@dataclass(frozen=True)
class Panel:
    """One mode's points in a plot against a swept key: x position (numeric value or
    category index), case mean frequency (Hz) and run-to-run std (Hz; NaN: one run)."""

    mode: object                # comparison.table.TableMode
    x: np.ndarray
    hz: np.ndarray
    std_hz: np.ndarray

    @property
    def max_std_hz(self) -> float:
        s = self.std_hz[np.isfinite(self.std_hz)]
        return float(s.max()) if s.size else float("nan")


@dataclass(frozen=True)
class Axis:
    """The x axis of a plot against a swept key: label with unit, categories (None for a
    numeric key) and limits."""

    label: str
    categories: tuple | None
    limits: tuple


def param_axis(have: pd.DataFrame, key: str):
    """(x per row, Axis) for a swept key: its numbers in their unit, or category indices
    spread by `JITTER` so cases on one category do not hide each other."""
    num = numeric_column(have[key])
    if num is not None:
        x, unit = num
        lo, hi = float(np.min(x)), float(np.max(x))
        pad = 0.06 * (hi - lo) if hi > lo else max(abs(lo) * 0.05, 1.0)
        return x, Axis(f"{key} [{unit or '-'}]", None, (lo - pad, hi + pad))
    cats = tuple(dict.fromkeys(have[key]))
    idx = np.array([cats.index(v) for v in have[key]], float)
    x = idx.copy()
    for c in range(len(cats)):
        sel = np.flatnonzero(idx == c)
        if sel.size > 1:
            x[sel] += np.linspace(-JITTER / 2, JITTER / 2, sel.size)
    return x, Axis(f"{key} (category)", cats, (-0.5, len(cats) - 0.5))


def mode_panels(have: pd.DataFrame, x: np.ndarray, table) -> list:
    """A `Panel` per table mode picked in at least one of these cases, and only those:
    a mode without data gets no panel."""
    out = []
    for t in table:
        p = mode_prefix(t.experiment_hz)
        hz = have[f"{p}_hz_mean"].to_numpy(float)
        keep = np.isfinite(hz)
        if keep.any():
            out.append(Panel(t, x[keep], hz[keep], have[f"{p}_hz_std"].to_numpy(float)[keep]))
    return out


def _marker_radius_hz(ax) -> float:
    """Half the marker's height in Hz on ``ax`` as drawn (layout done)."""
    y0, y1 = ax.get_ylim()
    height_px = ax.get_window_extent().height
    radius_px = MARKER_PT / 2 * ax.figure.dpi / 72
    return radius_px * (y1 - y0) / height_px


def _std_note(panel: Panel, ax) -> str:
    """What the error bars of a panel show, in words (for the panel's title)."""
    s = panel.max_std_hz
    if not np.isfinite(s):
        return "no run std: picked in 1 run per case"
    if s < _marker_radius_hz(ax):
        return f"run std <= {s:.2g} Hz, smaller than the marker"
    return f"run std <= {s:.2g} Hz"


def _panel_title(panel: Panel, note: str) -> str:
    t, n = panel.mode, len(panel.hz)
    return (f"row {t.row}: {t.experiment_hz:g} Hz, {t.shape_text}\n"
            f"{n} case{'s' if n != 1 else ''}; {note}")


def plot_vs_param(have: pd.DataFrame, key: str, table, title: str):
    """The figure of picked frequency vs one swept key (one panel per mode with data), or
    None when no mode was picked in these cases."""
    x, axis = param_axis(have, key)
    panels = mode_panels(have, x, table)
    if not panels:
        return None
    plt = _plt()
    ncol = min(4, len(panels))
    nrow = -(-len(panels) // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.7 * ncol, 3.0 * nrow + 0.7),
                             squeeze=False)
    for ax in list(axes.flat)[len(panels):]:
        ax.remove()
    for ax, pn in zip(axes.flat, panels):
        t = pn.mode
        ax.errorbar(pn.x, pn.hz, yerr=np.nan_to_num(pn.std_hz), **ERRORBAR)
        ax.axhline(t.experiment_hz, ls="--", color="k", lw=0.9)
        ax.set_title(_panel_title(pn, "run std"), fontsize=8)
        ax.set_xlabel(axis.label, fontsize=8)
        ax.set_ylabel(f"picked frequency {HZ}", fontsize=8)
        ax.set_xlim(*axis.limits)
        if axis.categories is not None:
            ax.set_xticks(range(len(axis.categories)), axis.categories, fontsize=7)
        ax.tick_params(labelsize=7)
        ax.grid(True, lw=0.3, alpha=0.5)
    handles = [plt.Line2D([], [], ls="--", color="k", lw=0.9, label="paper experiment"),
               axes.flat[0].containers[0]]
    handles[1].set_label("case: mean over runs, bar = run-to-run std (1 sigma)")
    fig.legend(handles=handles, loc="lower center", ncol=2, fontsize=8, frameon=False)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    for ax, pn in zip(axes.flat, panels):     # same two lines: the layout holds
        ax.set_title(_panel_title(pn, _std_note(pn, ax)), fontsize=8)
    return fig


def _plot_vs_params(df, swept, table, out: Path, rep: Report | None = None) -> list:
    """One PNG per swept key; the random seed is no physical axis, so it is plotted only
    when nothing else is swept."""
    files = []
    keys = [k for k in swept if k != "seed"] or list(swept)
    for key in keys:
        have = df[df[key] != ""]
        if have.empty:
            continue
        fig = plot_vs_param(have, key, table,
                            f"picked frequency vs {key} ({len(have)} cases; dashed: the "
                            f"paper's experiment, Bao & Mao 2016 Table 2)")
        if fig is None:
            if rep is not None:
                rep.printed.append((f"no plot vs {key}: no table mode picked", ""))
            continue
        files.append(_save(fig, out / f"frequency_vs_{_safe(key)}.png"))
    return files


def _save(fig, path: Path) -> Path:
    fig.savefig(path, dpi=110)
    _plt().close(fig)
    return path


def _plot_errors(df, table, path: Path, name: str) -> Path:
    return _save(errors_figure(df, table, name), path)


def errors_figure(df, table, name: str):
    """Box plot of the picked-frequency error per mode over the cases, every case drawn
    on top (a box of 1 or 2 cases says little by itself)."""
    plt = _plt()
    tm = _picked_modes(df, table)
    data, labels = [], []
    for t in tm:
        f = df[f"{mode_prefix(t.experiment_hz)}_hz_mean"].dropna().to_numpy()
        data.append((f - t.experiment_hz) / t.experiment_hz * 100)
        labels.append(f"{t.experiment_hz:g}\n(row {t.row})\nn={len(f)}")
    fig, ax = plt.subplots(figsize=(max(6, 0.85 * len(tm) + 2), 4.4))
    if data:
        ax.boxplot(data, showfliers=False, widths=0.55)
        for i, d in enumerate(data, start=1):
            jit = np.linspace(-0.12, 0.12, d.size) if d.size > 1 else np.zeros(1)
            ax.plot(i + jit, d, "o", ms=3, mfc="C0", mec="k", mew=0.3, alpha=0.7,
                    zorder=3)
        ax.set_xticks(range(1, len(labels) + 1), labels, fontsize=8)
    for lim in (-10, 10):
        ax.axhline(lim, ls=":", color="r", lw=0.9)
    ax.axhline(0, color="k", lw=0.6)
    ax.set_xlabel(f"table mode: experiment frequency {HZ}, n = cases picked")
    ax.set_ylabel("picked - experiment [% of experiment]")
    ax.set_title(f"campaign {name}: picked frequency error per mode over the cases "
                 f"(dots: cases; dotted: the paper's 10 %)", fontsize=9)
    ax.grid(True, axis="y", lw=0.3, alpha=0.5)
    fig.tight_layout()
    return fig


def _plot_sensor_shift(df, swept, table, path: Path, rep: Report):
    """Frequency shift between sensors in cases equal in everything else (same test, same
    other swept values): the mass loading of the heavier sensor (50 g vs 15 g)."""
    others = ["test", *[k for k in swept if k != "sensor.model"]]
    have = df[df["sensor.model"] != ""]
    sensors = sorted(set(have["sensor.model"]))
    if len(sensors) < 2:
        return None
    ref, rows = sensors[0], []
    for _, grp in have.groupby(others, sort=False):
        by = {s: g.iloc[0] for s, g in grp.groupby("sensor.model")}
        if ref not in by:
            continue
        for s in sensors[1:]:
            if s not in by:
                continue
            for t in table:
                c = f"{mode_prefix(t.experiment_hz)}_hz_mean"
                a, b = by[ref][c], by[s][c]
                if np.isfinite(a) and np.isfinite(b):
                    rows.append({"sensor": s, "reference_sensor": ref, "table_row": t.row,
                                 "experiment_hz": t.experiment_hz, "shift_hz": b - a})
    if not rows:
        return None
    shifts = pd.DataFrame(rows)
    summ = (shifts.groupby(["sensor", "reference_sensor", "table_row", "experiment_hz"])
            ["shift_hz"].agg(["count", "mean", "std"]).reset_index()
            .rename(columns={"count": "n_pairs", "mean": "shift_hz_mean",
                             "std": "shift_hz_std"}))
    csv_path = path.with_suffix(".csv")
    summ.to_csv(csv_path, index=False)
    rep.files.append(csv_path)
    rep.printed.append((f"sensor mass-loading shift vs {ref} (pairs equal but for the "
                        f"sensor)", summ.to_string(index=False,
                                                   float_format=lambda x: f"{x:.4g}")))
    return _save(sensor_shift_figure(summ, sensors, ref), path)


def sensor_shift_figure(summ: pd.DataFrame, sensors, ref: str):
    """Bars of the mean shift per mode and sensor against ``ref``, error bars = std over
    the matched case pairs (none for a single pair), n pairs under each mode."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(max(6, 0.85 * summ["table_row"].nunique() + 2), 4.2))
    width = 0.8 / max(1, len(sensors) - 1)
    for i, s in enumerate(sensors[1:]):
        d = summ[summ["sensor"] == s]
        pos = np.arange(len(d)) + i * width
        # a single pair has no std: NaN draws no error bar (not a bar of zero)
        ax.bar(pos, d["shift_hz_mean"], width, yerr=d["shift_hz_std"].to_numpy(float),
               error_kw=dict(ecolor="k", elinewidth=1.2, capsize=4, capthick=1.2),
               color=f"C{i}", alpha=0.8, label=f"{s} - {ref}")
        ax.set_xticks(pos, [f"{e:g}\n(row {r})\nn={n}" + (", no std" if n < 2 else "")
                            for e, r, n in zip(d["experiment_hz"], d["table_row"],
                                               d["n_pairs"])], fontsize=8)
    ax.axhline(0, color="k", lw=0.6)
    ax.margins(y=0.15)
    ax.set_xlabel(f"table mode: experiment frequency {HZ}, n = case pairs")
    ax.set_ylabel(f"picked frequency shift {HZ}")
    ax.set_title("sensor mass-loading shift, cases equal but for the sensor (bar: mean, "
                 "error bar: std over the n pairs)", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(True, axis="y", lw=0.3, alpha=0.5)
    fig.tight_layout()
    return fig
