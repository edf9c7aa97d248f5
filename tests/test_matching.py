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


def test_own_assignment_equals_scipys_on_random_rectangular_and_tied_costs():
    """`comparison.assignment.linear_sum_assignment` (hammerlab's, to keep scipy.optimize
    out of the start-up) against scipy's: the same least total cost on 1500 matrices up
    to 9 x 9, the same pairing where the optimum is unique (continuous random costs), a
    one-to-one pairing of min(n, m) pairs with rows increasing."""
    from scipy.optimize import linear_sum_assignment as scipy_lsa
    from hammerlab.comparison.assignment import linear_sum_assignment
    rng = np.random.default_rng(11)
    for t in range(1500):
        n, m = (int(x) for x in rng.integers(1, 10, 2))
        kind = t % 3
        C = (rng.random((n, m)) if kind == 0
             else rng.integers(0, 4, (n, m)).astype(float) if kind == 1
             else np.where(rng.random((n, m)) < 0.5, 1e6, rng.random((n, m))))
        r1, c1 = scipy_lsa(C)
        r2, c2 = linear_sum_assignment(C)
        assert len(r2) == min(n, m) and len(set(c2.tolist())) == len(c2)
        assert np.all(np.diff(r2) > 0)
        assert np.isclose(C[r2, c2].sum(), C[r1, c1].sum(), rtol=1e-12, atol=1e-9)
        if kind == 0:
            assert np.array_equal(r1, r2) and np.array_equal(c1, c2)
    empty = linear_sum_assignment(np.zeros((0, 3)))
    assert empty[0].size == empty[1].size == 0
    with pytest.raises(ValueError):
        linear_sum_assignment(np.array([[np.inf, 1.0]]))
