"""`hammerlab campaign-report DIR`: summary tables and review plots of a campaign folder.

Reads only ``DIR/index.csv`` and ``DIR/campaign.json`` (never the HDF5 files), so a
report of a 1,000-case campaign is quick. Tables (CSV, also printed):

* ``modes.csv``: per table mode over all complete cases: how often it was picked, the
  mean and spread of the picked frequency, its error against the paper's experiment
  column (Bao & Mao 2016, Table 2) and the mean damping ratio;
* ``by_<key path>.csv``: the same per swept value (numeric random values in quantile bins).

Plots (PNG): picked frequency vs each swept parameter (per-case run std as error bars,
the table's experiment frequency dashed), the error distribution per mode, and the sensor
mass-loading shift (when ``sensor.model`` is swept: cases equal but for the sensor).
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
from .index import INDEX_CSV, PLAN_JSON, mode_prefix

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
    plan, df, table = load_campaign_dir(directory)
    out = out or directory / "report"
    out.mkdir(parents=True, exist_ok=True)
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
        rep.files += _plot_vs_params(done, plan["swept"], table, out)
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


def _plot_vs_params(df, swept, table, out: Path) -> list:
    plt = _plt()
    files = []
    tm = _picked_modes(df, table)
    for key in swept:
        have = df[df[key] != ""]
        if have.empty or not tm:
            continue
        num = numeric_column(have[key])
        if num is not None:
            x, unit = num
            xlabel = f"{key} ({unit})" if unit else key
            ticks = None
        else:
            cats = list(dict.fromkeys(have[key]))
            x = np.array([cats.index(v) for v in have[key]], float)
            xlabel, ticks = key, cats
        ncol = min(4, len(tm))
        nrow = -(-len(tm) // ncol)
        fig, axes = plt.subplots(nrow, ncol, figsize=(3.6 * ncol, 2.8 * nrow), squeeze=False)
        for ax, t in zip(axes.flat, tm):
            p = mode_prefix(t.experiment_hz)
            y = have[f"{p}_hz_mean"].to_numpy(float)
            e = np.nan_to_num(have[f"{p}_hz_std"].to_numpy(float))
            ax.errorbar(x, y, yerr=e, fmt="o", ms=3, capsize=2, lw=0.8)
            ax.axhline(t.experiment_hz, ls="--", color="k", lw=0.8, label="paper experiment")
            ax.set_title(f"table row {t.row}: {t.experiment_hz:g} Hz", fontsize=9)
            ax.set_xlabel(xlabel, fontsize=8)
            ax.set_ylabel("picked frequency (Hz)", fontsize=8)
            if ticks is not None:
                ax.set_xticks(range(len(ticks)), ticks, fontsize=7)
            ax.tick_params(labelsize=7)
        for ax in list(axes.flat)[len(tm):]:
            ax.set_visible(False)
        axes.flat[0].legend(fontsize=7)
        fig.suptitle(f"picked frequency vs {key} (error bars: std over runs)", fontsize=10)
        fig.tight_layout()
        path = out / f"frequency_vs_{_safe(key)}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        files.append(path)
    return files


def _plot_errors(df, table, path: Path, name: str) -> Path:
    plt = _plt()
    tm = _picked_modes(df, table)
    data, labels = [], []
    for t in tm:
        f = df[f"{mode_prefix(t.experiment_hz)}_hz_mean"].dropna().to_numpy()
        data.append((f - t.experiment_hz) / t.experiment_hz * 100)
        labels.append(f"{t.experiment_hz:g}\n(row {t.row})")
    fig, ax = plt.subplots(figsize=(max(6, 0.8 * len(tm) + 2), 4))
    if data:
        ax.boxplot(data, showfliers=True)
        ax.set_xticks(range(1, len(labels) + 1), labels, fontsize=8)
    for lim in (-10, 10):
        ax.axhline(lim, ls=":", color="r", lw=0.8)
    ax.axhline(0, color="k", lw=0.6)
    ax.set_xlabel("table mode: experiment frequency (Hz)")
    ax.set_ylabel("picked - experiment (% of experiment)")
    ax.set_title(f"campaign {name}: picked frequency error per mode over the cases "
                 f"(dotted: the paper's 10 %)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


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
    plt = _plt()
    fig, ax = plt.subplots(figsize=(max(6, 0.8 * summ["table_row"].nunique() + 2), 4))
    width = 0.8 / max(1, len(sensors) - 1)
    for i, s in enumerate(sensors[1:]):
        d = summ[summ["sensor"] == s]
        pos = np.arange(len(d)) + i * width
        ax.bar(pos, d["shift_hz_mean"], width, yerr=np.nan_to_num(d["shift_hz_std"]),
               capsize=3, label=f"{s} - {ref}")
        ax.set_xticks(pos, [f"{e:g}" for e in d["experiment_hz"]], fontsize=8)
    ax.axhline(0, color="k", lw=0.6)
    ax.set_xlabel("table mode: experiment frequency (Hz)")
    ax.set_ylabel("picked frequency shift (Hz)")
    ax.set_title("sensor mass-loading shift (error bars: std over matched case pairs)",
                 fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
