"""The table matcher's rules (docs/modal-labels.md): a shape agrees only on a body the
paper's text names for the row's motion and with at least half of that body's kinetic
energy in the row's motions; a row without an admissible mode stays empty; blends take no
row; and every command gives a model mode the same row."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from hammerlab.calibration.objective import pair_modes
from hammerlab.comparison.matching import assign_rows, comparison_rows
from hammerlab.comparison.table import MIN_MOTION_SHARE, TableMode, load_table, match, shape_agrees
from hammerlab.structure.config import load_stage
from hammerlab.structure.modal import ModeLabel, modes
from hammerlab.structure.model import DOF_NAMES, assemble
from hammerlab.virtual_test.summary import ModeEstimate, estimate_doubt

TABLE = load_table()


def label(body: str, **shares) -> ModeLabel:
    """A label whose dominant body ``body`` holds ``shares`` (the rest in y)."""
    v = np.zeros(6)
    for k, s in shares.items():
        v[DOF_NAMES.index(k)] = s
    v[1] += max(0.0, 1.0 - v.sum())
    order = np.argsort(v)[::-1]
    return ModeLabel(body, body, DOF_NAMES[order[0]], float(v[order[0]]), 0.6,
                     DOF_NAMES[order[1]], float(v[order[1]]), False, tuple(v))


def row(n: int) -> TableMode:
    return next(t for t in TABLE if t.row == n)


def test_the_table_names_the_bodies_of_the_papers_stages():
    # rz and z: the coarse stage only (x slider, and the y slider in body 3); rx and ry:
    # the coarse or the fine stage; never the base
    assert set(row(2).bodies) == {"coarse", "fine"}            # rz
    assert set(row(10).bodies) == {"coarse", "fine"}           # z
    assert set(row(1).bodies) == {"coarse", "fine", "air_foot"}  # ry
    assert all("base" not in t.bodies for t in TABLE)


def test_a_mode_of_the_wrong_body_never_agrees_whatever_its_share():
    assert not shape_agrees(row(1), label("base", ry=1.0))
    assert not shape_agrees(row(2), label("air_foot", rz=0.95))
    assert shape_agrees(row(2), label("coarse", rz=0.95))


def test_the_rows_motions_need_half_the_bodys_kinetic_energy():
    assert not shape_agrees(row(1), label("coarse", ry=MIN_MOTION_SHARE - 0.01, z=0.3))
    assert shape_agrees(row(1), label("coarse", ry=MIN_MOTION_SHARE + 0.01, z=0.3))
    # the old mixed rule accepted a runner-up of 20 %: no longer
    assert not shape_agrees(row(4), label("coarse", y=0.45, rx=0.2))
    # a two-motion row sums its motions
    assert shape_agrees(row(12), label("fine", ry=0.3, rx=0.25))
    assert not shape_agrees(row(12), label("fine", ry=0.3, rx=0.1, z=0.5))


def test_a_row_without_an_admissible_mode_stays_empty():
    # a base mode exactly at row 1's frequency, and a coarse-stage ry mode 20 % off
    f = [80.0, 96.0]
    got = match(TABLE, f, [label("base", ry=0.9), label("coarse", ry=0.9)], rows=[1])
    assert got[0].index == 1 and got[0].shape_ok
    got = match(TABLE, f[:1], [label("base", ry=0.9)], rows=[1])
    assert got[0].index is None and got[0].frequency_hz is None
    # shapes unknown (peaks): frequency alone
    got = match(TABLE, f[:1], None, rows=[1])
    assert got[0].index == 0 and got[0].shape_ok is None


def test_the_reference_column_sets_the_error():
    got = match(TABLE, [130.0], [label("coarse", rz=0.9)], rows=[2], reference="simulation")
    assert got[0].error_sim_pct == pytest.approx(100 * (130 - 128) / 128)
    assert got[0].error_pct == pytest.approx(100 * (130 - 140) / 140)
    with pytest.raises(ValueError):
        match(TABLE, [130.0], None, reference="model")


def test_blends_are_doubtful_and_take_no_row():
    m = modes(assemble(load_stage()))
    e = [i for i in range(m.n_modes) if not m.rigid[i]]

    def blend(est, rows):
        return estimate_doubt(m.frequency_hz, m.rigid, m.shapes, est, rows).doubtful

    # a low MPC over two channels is a blend
    assert blend(ModeEstimate(0, 100.0, 0.1, 0.01, 0.001, 4, 0.7, n_channels=2), None)
    assert not blend(ModeEstimate(0, 100.0, 0.1, 0.01, 0.001, 4, 0.99, n_channels=2), None)
    # a shape that is the sum of two close model modes has MAC > 0.5 with both
    full = np.eye(m.shapes.shape[0])
    f = m.frequency_hz
    gaps = [(abs(f[a] - f[b]), a, b) for a, b in zip(e[:-1], e[1:])]
    _, a, b = min(gaps)
    fab = 0.5 * (f[a] + f[b])
    s = m.shapes[:, a] / np.linalg.norm(m.shapes[:, a]) \
        + m.shapes[:, b] / np.linalg.norm(m.shapes[:, b])
    n = s.size
    assert blend(ModeEstimate(0, fab, 0.1, 0.01, 0.001, 4, 1.0, s, n_channels=n), full)
    assert not blend(ModeEstimate(0, fab, 0.1, 0.01, 0.001, 4, 1.0, m.shapes[:, a],
                                  n_channels=n), full)
    # the same sum far from both modes' frequencies is no blend of them
    assert not blend(ModeEstimate(0, 0.3 * fab, 0.1, 0.01, 0.001, 4, 1.0, s, n_channels=n),
                     full)
    # the partner of a blend gets no row even where it would have one
    a = assign_rows(TABLE, m)
    some = next(iter(a.row_of))
    assert some not in assign_rows(TABLE, m, doubtful=[some]).row_of


@pytest.mark.parametrize("stage", ["stage", "stage.calibrated", "stage.servo"])
def test_modes_compare_calibrate_and_the_matcher_give_the_same_rows(stage):
    from hammerlab.configio import resolve_config
    path = resolve_config(stage, "stage")
    m = modes(assemble(load_stage(path)))
    direct = {mt.table.row: i for i, mt in assign_rows(TABLE, m).row_of.items()}
    cal = {p.row: p.mode for p in pair_modes(m, TABLE) if p.mode is not None}
    cli = subprocess.run([sys.executable, "-m", "hammerlab", "modes", "--config", stage,
                          "--compare", "--format", "json"], capture_output=True, text=True)
    assert cli.returncode == 0, cli.stderr
    shown = {r["table_row"]: r["model_mode"] - 1 for r in json.loads(cli.stdout)
             if r["model_mode"] is not None}
    assert direct == cal == shown
    assert {r["table_row"]: r["model_mode"] for r in comparison_rows(m, TABLE)
            if r["model_mode"] is not None} == {k: v + 1 for k, v in direct.items()}
    for r, i in direct.items():
        assert shape_agrees(row(r), m.labels[i])


def test_report_dir_shows_the_rows_of_run_and_modes_compare(tmp_path):
    """`hammerlab report DIR` over a run: its Table 2 gives the model's column the rows of
    `modes --compare` and the test's column the rows of the run's own summary, errors
    against the column the stage models."""
    import csv
    import html
    import re

    def cli(*args):
        p = subprocess.run([sys.executable, "-m", "hammerlab", *map(str, args)],
                           capture_output=True, text=True)
        assert p.returncode == 0, p.stderr
        return p.stdout

    cli("run", "test3", "--runs", 1, "--hits", 6, "--no-plots", "--out", tmp_path,
        "--format", "csv")
    cli("report", tmp_path)
    page = (tmp_path / "report" / "index.html").read_text()
    table = next(t for t in re.findall(r"<table>(.*?)</table>", page, re.S)
                 if "paper experiment" in t)
    assert "error vs simulation" in table           # stage.yaml models the simulation
    cells = {}
    for tr in re.findall(r"<tr>(.*?)</tr>", table, re.S)[1:]:
        c = [html.unescape(re.sub("<[^>]+>", "", x)).strip()
             for x in re.findall(r"<td[^>]*>(.*?)</td>", tr, re.S)]
        cells[int(c[0])] = c
    model = {r["table_row"]: r for r in json.loads(cli("modes", "--compare", "--format",
                                                        "json"))}
    with open(tmp_path / "test3" / "summary.csv", newline="") as fh:
        run_rows = {int(r["table_row"]): float(r["peak_hz_mean"])
                    for r in csv.DictReader(fh) if r["table_row"]}
    for r, c in cells.items():
        hz = model[r]["model_hz"]
        assert (c[4] == "-") == (hz is None)
        if hz is not None:
            assert float(c[4].split()[0]) == pytest.approx(hz, abs=0.05)
        if r in run_rows:
            assert float(c[5].split()[0]) == pytest.approx(run_rows[r], abs=0.06)  # shown rounded
        else:
            assert c[5] == "-"
