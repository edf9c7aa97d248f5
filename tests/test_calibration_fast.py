"""The cached calibration objective against the plain one and physics.

The fast path (`calibration.fast.StageCache`) must give the plain path's modes to the last
bit (it does the same arithmetic on the same numbers), so objective, Jacobian and fit are
the plain ones. Independently of both, the derivative of an eigenvalue by a stiffness is
d(w_r^2)/dk = phi_r^T (dK/dk) phi_r for mass-normalised modes; the finite-difference
derivative of the fast path's frequencies must meet it.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize._numdiff import approx_derivative

from hammerlab.calibration.fit import calibrate
from hammerlab.calibration.objective import PLAIN_ENV, Problem
from hammerlab.calibration.parameters import load_parameters
from hammerlab.comparison.table import load_table
from hammerlab.configio import load_yaml
from hammerlab.structure.config import load_stage
from hammerlab.structure.model import _spring_rows, assemble, stage_geometry

ROOT = Path(__file__).resolve().parents[1]
STAGE = str(ROOT / "configs" / "stage.revised.yaml")
PARAMS = ROOT / "configs" / "calibration.revised.yaml"
DAMPING_REL = 1e-12      # grouped strain energies: the damping ratios agree to rounding
DERIV_REL = 1e-5         # central differences of 1e-4 in ln k: O(1e-8) + 10-digit writing


@pytest.fixture(scope="module")
def problem_pair():
    data = load_yaml(STAGE)
    params = load_parameters(PARAMS, data)
    table = load_table(None)
    return (Problem(STAGE, data, params, table, fast=True),
            Problem(STAGE, data, params, table, fast=False))


def _points(params, n=2, seed=3):
    rng = np.random.default_rng(seed)
    P = params.parameters
    out = []
    for _ in range(n):
        u = rng.uniform(0, 1, len(P))
        out.append([p.from_u(x) for p, x in zip(P, u)])
        for j in range(len(P)):
            v = u.copy()
            v[j] = min(v[j] + 1e-4, 1.0)
            out.append([p.from_u(x) for p, x in zip(P, v)])
    return out


def test_classification_of_the_revised_parameters(problem_pair):
    fast, _ = problem_pair
    c = fast.cache
    keys = fast.params.keys
    structural = {keys[j] for j in c.structural}
    assert structural == {"bodies[1].parts[0].hollow_fraction",
                          "bodies[2].parts[0].hollow_fraction",
                          "bearings.air_foot.pads[0].ring.radius",
                          "bearings.coarse_vertical.pads[1].at[1][0]"}
    assert len(c.stiffness) == 12


def test_fast_evaluations_are_the_plain_ones_bit_for_bit(problem_pair):
    fast, plain = problem_pair
    for x in _points(fast.params):
        a, b = plain.evaluate(x), fast.evaluate(x)
        assert np.array_equal(a.residuals, b.residuals)
        assert np.array_equal(a.modes.frequency_hz, b.modes.frequency_hz)
        assert np.array_equal(a.modes.shapes, b.modes.shapes)
        assert np.array_equal(a.modes.assembly.K, b.modes.assembly.K)
        assert np.array_equal(a.modes.assembly.M, b.modes.assembly.M)
        assert [l.text() for l in a.modes.labels] == [l.text() for l in b.modes.labels]
        np.testing.assert_allclose(b.modes.damping_ratio, a.modes.damping_ratio,
                                   rtol=DAMPING_REL, atol=0)
        sa, sb = a.modes.assembly.stage, b.modes.assembly.stage
        assert [s.stiffness_n_per_m for s in sa.bearings] == \
            [s.stiffness_n_per_m for s in sb.bearings]
        assert all(np.array_equal(ja.stiffness, jb.stiffness)
                   for ja, jb in zip(sa.joints, sb.joints))
    assert fast.cache.hits > 0


def test_fast_jacobian_is_the_plain_one(problem_pair):
    fast, plain = problem_pair
    P = fast.params.parameters
    u0 = np.array([0.3, 0.6, 0.45, 0.5, 0.2, 0.7, 0.55, 0.4, 0.35, 0.65, 0.5, 0.25, 0.6,
                   0.45, 0.5, 0.5])[:len(P)]

    def fun(prob):
        return lambda u: prob.evaluate([p.from_u(x) for p, x in zip(P, u)]).residuals

    kw = dict(rel_step=1e-4, method="2-point", bounds=(0.0, 1.0))
    Ja = approx_derivative(fun(plain), u0, **kw)
    Jb = approx_derivative(fun(fast), u0, **kw)
    assert np.array_equal(Ja, Jb)
    assert np.any(Ja != 0)


def test_frequency_derivatives_meet_the_eigenvalue_derivative(problem_pair):
    """d f_r / d ln k = k phi_r^T (dK/dk) phi_r / (8 pi^2 f_r) for the air-foot film's
    stiffness (every air-foot spring: dK/dk = sum G^T G), against central differences of
    the fast path's frequencies."""
    fast, _ = problem_pair
    keys = fast.params.keys
    j = keys.index("bearings.air_foot.stiffness")
    x = list(fast.params.start())
    m = fast.modes(x)
    stage = m.assembly.stage
    springs = [s for s in stage.bearings if s.kind == "air_foot"]
    k = springs[0].stiffness_n_per_m
    dK = sum(_spring_rows(stage, m.assembly.pose_m, s).T @ _spring_rows(stage, m.assembly.pose_m, s)
             for s in springs)
    phi, f = m.shapes, m.frequency_hz
    elastic = ~m.rigid
    analytic = k * np.einsum("ir,ij,jr->r", phi, dK, phi) / (8 * np.pi ** 2 * np.where(elastic, f, 1))
    h = 1e-4
    xp, xm = list(x), list(x)
    xp[j], xm[j] = x[j] * np.exp(h), x[j] * np.exp(-h)
    fp, fm = fast.modes(xp).frequency_hz, fast.modes(xm).frequency_hz
    numeric = (fp - fm) / (2 * h)
    # modes with a distinct frequency (no crossing within the step) and a real strain
    gap = np.array([np.min(np.abs(np.delete(f, r) - f[r])) / f[r] for r in range(len(f))])
    ok = elastic & (gap > 1e-3) & (np.abs(analytic) > 1e-3 * f)
    assert ok.sum() >= 5
    np.testing.assert_allclose(numeric[ok], analytic[ok], rtol=DERIV_REL)


def test_out_of_bounds_values_take_the_plain_path(problem_pair):
    fast, plain = problem_pair
    P = fast.params.parameters
    j = fast.params.keys.index("joints.table_mount.rotational_stiffness.ry")
    x = list(fast.params.start())
    x[j] = P[j].upper * 1.01                   # a robustness step from an optimum on a bound
    before = fast.cache.plain
    a, b = plain.evaluate(x), fast.evaluate(x)
    assert fast.cache.plain == before + 1
    assert np.array_equal(a.residuals, b.residuals)


def test_environment_selects_the_plain_path(monkeypatch, problem_pair):
    fast, _ = problem_pair
    monkeypatch.setenv(PLAIN_ENV, "1")
    p = Problem(STAGE, fast.stage_data, fast.params, fast.table)
    assert not p.fast and p.cache is None
    monkeypatch.setenv(PLAIN_ENV, "0")
    assert Problem(STAGE, fast.stage_data, fast.params, fast.table).fast


def test_assembly_with_a_shared_geometry_is_a_full_assembly():
    stage = load_stage(STAGE)
    geom = stage_geometry(stage)
    changed = dataclasses.replace(
        stage, bearings=tuple(dataclasses.replace(s, stiffness_n_per_m=1.3 * s.stiffness_n_per_m)
                              for s in stage.bearings))
    a, b = assemble(changed), assemble(changed, geometry=geom)
    assert np.array_equal(a.K, b.K) and np.array_equal(a.M, b.M)
    assert all(np.array_equal(x.K, y.K) for x, y in zip(a.elements, b.elements))
    with pytest.raises(ValueError):
        assemble(stage, {"x": 0.01}, geometry=geom)


def test_a_short_fit_is_the_same_on_both_paths(problem_pair):
    fast, plain = problem_pair
    a = calibrate(plain, n_starts=2, seed=5, max_nfev=4, check_robustness=True)
    b = calibrate(fast, n_starts=2, seed=5, max_nfev=4, check_robustness=True)
    assert a.after.values == b.after.values
    assert [s.values for s in a.starts] == [s.values for s in b.starts]
    assert np.array_equal(a.identifiability.sensitivity, b.identifiability.sensitivity)
    assert a.robustness.violations == b.robustness.violations
