"""One matcher everywhere: the same model mode is the same Table 2 row in every command,
and across models a mode keeps its row by MAC, not by frequency."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hammerlab.comparison.matching import assign_rows, comparison_rows, track
from hammerlab.comparison.table import load_table
from hammerlab.structure.config import load_stage
from hammerlab.structure.modal import modes
from hammerlab.structure.model import assemble
from hammerlab.virtual_test.chain import run_test, stage_with_sensors
from hammerlab.virtual_test.config import load_test
from hammerlab.virtual_test.summary import ModeEstimate, summarise


@pytest.mark.parametrize("name", [f"test{i}" for i in range(1, 8)])
def test_run_and_modes_compare_give_a_mode_the_same_row(name):
    spec = load_test(name, {"acquisition.runs": 1, "acquisition.hits_per_run": 6,
                            "processing.method": "peaks"})
    res = run_test(spec)
    bare = modes(assemble(load_stage(spec.stage_path)))
    by_mode = {r["model_mode"]: r["table_row"] for r in comparison_rows(bare, load_table())
               if r["model_mode"] is not None}
    from hammerlab.comparison.table import shape_agrees
    rows = {t.row: t for t in load_table()}
    for row in res.summary:
        if row.model_mode is None:
            continue
        want = by_mode.get(row.model_mode)
        if row.table_row is None and want is not None and \
                not shape_agrees(rows[want], res.modes.labels[row.model_mode - 1]):
            continue    # the sensor's mass moves this mode's shape off the row: no row
        assert row.table_row == want, \
            f"{name}: model mode {row.model_mode} is row {row.table_row} in run, " \
            f"{by_mode.get(row.model_mode)} in modes --compare"


def test_a_mode_keeps_its_row_by_mac_when_frequencies_cross():
    """Two modes that swap their frequencies between the nominal model and a case keep
    their own rows (tracked by MAC), where frequency tracking would swap them."""
    spec = load_test("test3")
    nominal = modes(assemble(stage_with_sensors(spec)))
    table = load_table(spec.table_path)
    assignment = assign_rows(table, nominal, rows=spec.table_rows)
    rowed = sorted(assignment.row_of)                        # model modes that have a row
    a, b = rowed[-2], rowed[-1]
    f = np.array(nominal.frequency_hz)
    f[a], f[b] = f[b], f[a]
    case = dataclasses.replace(nominal, frequency_hz=f)        # same shapes, crossed
    assert track(case, nominal)[a] == a and track(case, nominal)[b] == b
    est = [ModeEstimate(0, f[a], 0.01, 0.01, 0.001, 4), ModeEstimate(0, f[b], 0.01, 0.01,
                                                                     0.001, 4)]
    rows = summarise(spec, case, est, table, "peaks", nominal=(nominal, assignment))
    got = {r.model_mode - 1: r.table_row for r in rows}
    assert got[a] == assignment.row_of[a].table.row
    assert got[b] == assignment.row_of[b].table.row
