"""`hammerlab campaign-report` plots: no panel without data, a unit on
every axis, error bars with caps whose visibility the panel states truthfully.

The campaign folders are written here by hand (``index.csv`` + ``campaign.json``, the two
files the report reads), so the numbers are known and no test is simulated.
"""

from __future__ import annotations

import csv
import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from hammerlab.campaigns.case_index import INDEX_CSV, PLAN_JSON, STATS, mode_prefix
from hammerlab.campaigns.report import (MARKER_PT, build_report, errors_figure,
                                        mode_panels, param_axis, plot_vs_param,
                                        sensor_shift_figure)
from hammerlab.comparison.table import load_table

TABLE = load_table()
BY_HZ = {t.experiment_hz: t for t in TABLE}
UNIT = re.compile(r"\[[^\]]+\]")          # "[Hz]", "[N/um]", "[% of experiment]"
HIDDEN = "smaller than the marker"


def write_campaign(d: Path, swept: list[str], rows: list[dict]) -> Path:
    """A campaign folder: ``rows`` give study, test, swept values and
    {experiment Hz: (mean Hz, std Hz)}; every other column is empty, as in a real index."""
    cols = ["case_id", "study", "test", *swept, "status", "error"]
    for t in TABLE:
        cols += [f"{mode_prefix(t.experiment_hz)}_{s}" for s in STATS]
    d.mkdir(parents=True, exist_ok=True)
    with open(d / INDEX_CSV, "w", newline="") as fh:
        w = csv.DictWriter(fh, cols, restval="")
        w.writeheader()
        for i, r in enumerate(rows):
            line = {"case_id": f"{i:012x}", "study": r.get("study", "s"),
                    "test": r.get("test", "test3"), "status": "done", "error": ""}
            line.update({k: r.get(k, "") for k in swept})
            for hz, (mean, std) in r["modes"].items():
                p = mode_prefix(hz)
                line[f"{p}_hz_mean"] = repr(mean)
                line[f"{p}_hz_std"] = "" if std is None else repr(std)
                line[f"{p}_damping_ratio_mean"] = "0.01"
            w.writerow(line)
    (d / PLAN_JSON).write_text(json.dumps({"name": d.name, "swept": swept, "cases": [],
                                           "table": None}))
    return d


def _frame(rows, swept):
    df = pd.DataFrame([{k: r.get(k, "") for k in swept} for r in rows])
    for t in TABLE:
        p = mode_prefix(t.experiment_hz)
        df[f"{p}_hz_mean"] = [r["modes"].get(t.experiment_hz, (np.nan, None))[0]
                              for r in rows]
        df[f"{p}_hz_std"] = [np.nan if (v := r["modes"].get(t.experiment_hz)) is None
                             or v[1] is None else v[1] for r in rows]
    return df


# two studies: pose.x swept in one, stiffness in the other; the 739 Hz mode (row 8) is
# picked only in the stiffness study, the 80 Hz mode (row 1) only in one run of a case
POSE_ROWS = [{"study": "grid", "pose.x": x, "sensor.model": s,
              "modes": {439: (416.0 + k, 0.02), 872: (857.0 + k, 0.03),
                        80: (83.2, None)}}
             for k, (x, s) in enumerate([("-100 mm", "CA-YD-106"), ("100 mm", "CA-YD-106"),
                                         ("-100 mm", "CA-YD-117"), ("100 mm", "CA-YD-117")])]
STIFF_ROWS = [{"study": "mc", "stage.bearings.coarse_vertical.stiffness": f"{k} N/um",
               "modes": {739: (680.0 + k, 0.001), 872: (850.0 + k, 0.002)}}
              for k in (56, 74, 83, 88)]
SWEPT = ["sensor.model", "pose.x", "stage.bearings.coarse_vertical.stiffness"]


def test_a_mode_without_data_in_those_cases_gets_no_panel():
    df = _frame(POSE_ROWS + STIFF_ROWS, SWEPT)
    have = df[df["pose.x"] != ""]
    x, _ = param_axis(have, "pose.x")
    panels = mode_panels(have, x, TABLE)
    assert [p.mode.experiment_hz for p in panels] == [80, 439, 872]     # not 739
    for p in panels:
        assert p.hz.size and np.all(np.isfinite(p.hz))
    fig = plot_vs_param(have, "pose.x", TABLE, "t")
    assert len(fig.axes) == len(panels)
    for ax, p in zip(fig.axes, panels):
        assert ax.get_title().startswith(f"row {p.mode.row}: ")
        (container,) = ax.containers
        ys = container.lines[0].get_ydata()
        assert np.all(np.isfinite(ys)) and len(ys) == p.hz.size
    none = _frame([{"pose.x": "5 mm", "modes": {}}], ["pose.x"])
    assert plot_vs_param(none, "pose.x", TABLE, "t") is None


def test_every_axis_has_a_unit(tmp_path):
    df = _frame(POSE_ROWS + STIFF_ROWS, SWEPT)
    figs = [plot_vs_param(df[df[k] != ""], k, TABLE, "t") for k in SWEPT]
    figs.append(errors_figure(df, TABLE, "t"))
    summ = pd.DataFrame({"sensor": ["CA-YD-117"] * 2, "reference_sensor": ["CA-YD-106"] * 2,
                         "table_row": [5, 10], "experiment_hz": [439, 872],
                         "n_pairs": [1, 2], "shift_hz_mean": [-0.1, -2.0],
                         "shift_hz_std": [np.nan, 0.4]})
    figs.append(sensor_shift_figure(summ, ["CA-YD-106", "CA-YD-117"], "CA-YD-106"))
    for fig in figs:
        for ax in fig.axes:
            assert UNIT.search(ax.get_ylabel()), ax.get_ylabel()
            xl = ax.get_xlabel()
            assert UNIT.search(xl) or xl == "sensor.model (category)", xl
    stiff = figs[2].axes[0]
    assert stiff.get_xlabel() == "stage.bearings.coarse_vertical.stiffness [N/um]"
    assert figs[1].axes[0].get_xlabel() == "pose.x [mm]"


def _std_px(ax, x, y, std):
    """Half the error bar's length in pixels on the drawn axes."""
    a, b = ax.transData.transform([(x, y - std), (x, y + std)])
    return abs(b[1] - a[1]) / 2


def test_error_bars_have_caps_and_the_title_says_when_they_hide():
    # 10 Hz of spread: a 1 mHz std is far below a 5 pt marker, a 3 Hz std far above
    rows = [{"x": f"{k} mm", "modes": {439: (430.0 + k, 0.001), 872: (860.0 + k, 3.0),
                                       80: (80.0 + k, None)}} for k in range(10)]
    df = _frame(rows, ["x"])
    fig = plot_vs_param(df, "x", TABLE, "t")
    titles = {ax.get_title().split(":")[0]: ax for ax in fig.axes}
    radius_px = MARKER_PT / 2 * fig.dpi / 72
    tiny, large, none = titles[f"row {BY_HZ[439].row}"], titles[f"row {BY_HZ[872].row}"], \
        titles[f"row {BY_HZ[80].row}"]
    assert HIDDEN in tiny.get_title() and "run std <= 0.001 Hz" in tiny.get_title()
    assert _std_px(tiny, 0, 430, 0.001) < radius_px
    assert HIDDEN not in large.get_title() and "run std <= 3 Hz" in large.get_title()
    assert _std_px(large, 0, 860, 3.0) > 3 * radius_px
    assert "no run std" in none.get_title()
    for ax in (tiny, large):
        (c,) = ax.containers
        data, caps, (bars,) = c.lines
        assert len(caps) == 2 and all(cap.get_markersize() >= 6 for cap in caps)
        assert min(bars.get_linewidths()) >= 1.0


def test_seed_is_an_axis_only_when_nothing_else_is_swept(tmp_path):
    rows = [{"seed": str(s), "pose.x": x, "modes": {872: (860.0 + s, 0.01)}}
            for s, x in [(1, "-100 mm"), (2, "100 mm"), (3, "0 mm")]]
    both = build_report(write_campaign(tmp_path / "both", ["seed", "pose.x"], rows))
    names = {p.name for p in both.files}
    assert "frequency_vs_pose_x.png" in names and "frequency_vs_seed.png" not in names
    only = build_report(write_campaign(tmp_path / "only", ["seed"], rows))
    assert "frequency_vs_seed.png" in {p.name for p in only.files}


def test_report_of_a_campaign_folder(tmp_path):
    d = write_campaign(tmp_path / "camp", SWEPT, POSE_ROWS + STIFF_ROWS)
    rep = build_report(d)
    names = {p.name for p in rep.files}
    assert {"frequency_vs_pose_x.png", "frequency_vs_sensor_model.png",
            "frequency_vs_stage_bearings_coarse_vertical_stiffness.png",
            "error_by_mode.png", "sensor_mass_shift.png"} <= names
    for p in rep.files:
        assert p.stat().st_size > 0
    fig = errors_figure(_frame(POSE_ROWS + STIFF_ROWS, SWEPT), TABLE, "camp")
    ticks = [t.get_text() for t in fig.axes[0].get_xticklabels()]
    assert ticks == [f"{hz:g}\n(row {BY_HZ[hz].row})\nn={n}"
                     for hz, n in [(80, 4), (439, 4), (739, 4), (872, 8)]]


def test_a_single_sensor_pair_draws_no_error_bar():
    summ = pd.DataFrame({"sensor": ["CA-YD-117"] * 2, "reference_sensor": ["CA-YD-106"] * 2,
                         "table_row": [5, 10], "experiment_hz": [439, 872],
                         "n_pairs": [1, 3], "shift_hz_mean": [-0.1, -2.0],
                         "shift_hz_std": [np.nan, 0.4]})
    fig = sensor_shift_figure(summ, ["CA-YD-106", "CA-YD-117"], "CA-YD-106")
    ax = fig.axes[0]
    ticks = [t.get_text() for t in ax.get_xticklabels()]
    assert ticks == ["439\n(row 5)\nn=1, no std", "872\n(row 10)\nn=3"]
    (c,) = [k for k in ax.containers if hasattr(k, "has_yerr")]   # the error bars
    segs = [s for s in c.lines[2][0].get_segments() if s.size and np.all(np.isfinite(s))]
    assert len(segs) == 1 and np.allclose(sorted(segs[0][:, 1]), [-2.4, -1.6])


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    import matplotlib.pyplot as plt
    plt.close("all")
