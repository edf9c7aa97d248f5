"""Seeded multi-start bounded least squares, sensitivity, identifiability and uncertainty.

Search space: each parameter is mapped to u in [0, 1] (log-spaced when its bounds are
positive). Starts: the stage's own values plus ``n_starts - 1`` uniform random points from
``numpy.random.default_rng(seed)``; each start is refined with
``scipy.optimize.least_squares`` (trust-region reflective, bounds [0, 1]).

Sensitivity (normalised): S_ij = d ln f_i / d ln p_j for the matched table rows, by central
differences of +-SENS_STEP in ln p; the partner of row i in a perturbed model is the mode
with the largest MAC to the optimum's partner (tracked, never re-matched). For a parameter
whose bounds include zero or negative values (a coordinate) the column is
d ln f / d (p / w) with w = |p|, or the bound width if |p| is below 1 % of it.

Linearised uncertainty: with relative frequency errors of standard deviation sigma
(``measurement_uncertainty``, 1 % by default), Cov(ln p) = sigma^2 V diag(1/s^2) V^T from
the SVD S = U diag(s) V^T. A direction with sigma / s above UNIDENTIFIABLE_STD (the data
leave it uncertain by more than a factor e^0.5 = 1.65) is *unidentifiable*; every parameter
with a weight above UNIDENTIFIABLE_WEIGHT in such a direction is reported as not
identified, with no confident value.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from ..modal_metrics import mass_mac
from .objective import Evaluation, Problem
from .parameters import ParameterSet

SENS_STEP = 1e-3
UNIDENTIFIABLE_STD = 0.5
UNIDENTIFIABLE_WEIGHT = 0.2
ROBUST_STEP = 0.01
SAME_MODE_MAC = 0.9


mac = mass_mac        # mass-weighted MAC (`modal_metrics.mass_mac`)


@dataclass(frozen=True)
class Start:
    u0: np.ndarray
    values: tuple
    cost: float
    n_matched: int
    n_shape_ok: int
    max_error_pct: float
    mean_error_pct: float
    nfev: int


@dataclass(frozen=True)
class Identifiability:
    sensitivity: np.ndarray        # rows: matched table rows, cols: parameters
    rows: tuple                    # table row numbers of the sensitivity rows
    singular_values: np.ndarray
    vectors: np.ndarray            # columns of V (parameter combinations)
    std_ln: np.ndarray             # linearised std of ln p (inf: not identified)
    identified: np.ndarray         # bool per parameter
    unidentifiable: tuple          # (singular value, {key: weight}) per weak direction
    condition: float
    sigma: float


@dataclass(frozen=True)
class Robustness:
    step: float
    violations: tuple              # text lines
    n_checked: int

    @property
    def ok(self) -> bool:
        return not self.violations


@dataclass(frozen=True)
class Calibration:
    params: ParameterSet
    before: Evaluation
    after: Evaluation
    starts: list
    identifiability: Identifiability
    robustness: Robustness
    seed: int
    runtime_s: float
    n_evaluations: int
    extra: dict = field(default_factory=dict)

    def spread(self, rel_cost: float = 1.5):
        """Per parameter (min, max) over the starts whose cost is within ``rel_cost`` x the
        best, and over all starts; values SI."""
        best = min(s.cost for s in self.starts)
        near = [s for s in self.starts if s.cost <= rel_cost * best + 1e-12]
        allv = np.array([s.values for s in self.starts])
        nv = np.array([s.values for s in near])
        return len(near), nv.min(0), nv.max(0), allv.min(0), allv.max(0)


def _local(problem: Problem, u0: np.ndarray, max_nfev: int, xtol: float):
    P = problem.params.parameters

    def fun(u):
        return problem.evaluate([p.from_u(x) for p, x in zip(P, u)]).residuals

    res = least_squares(fun, u0, bounds=(0.0, 1.0), method="trf", x_scale=1.0,
                        diff_step=1e-4, xtol=xtol, ftol=1e-14, gtol=1e-14,
                        max_nfev=max_nfev)
    return res


def sensitivity(problem: Problem, ev: Evaluation, step: float = SENS_STEP):
    """Normalised sensitivity matrix d ln f / d ln p of the matched rows (see module doc)."""
    P = problem.params.parameters
    rows = [i for i, p in enumerate(ev.pairs) if p.mode is not None]
    M = ev.modes.assembly.M
    ref_modes = [ev.pairs[i].mode for i in rows]
    phi_ref = ev.modes.shapes[:, ref_modes]
    S = np.zeros((len(rows), len(P)))
    base = np.array(ev.values)
    for j, p in enumerate(P):
        lnf = []
        for sgn in (+1, -1):
            v = base.copy()
            if p.log_scale:
                v[j] = base[j] * np.exp(sgn * step)
                scale = 1.0
            else:
                w = abs(base[j]) if abs(base[j]) > 0.01 * (p.upper - p.lower) else \
                    (p.upper - p.lower)
                v[j] = base[j] + sgn * step * w
                scale = 1.0
            m = problem.modes(v)
            C = mac(phi_ref, m.shapes, M)
            idx = np.argmax(C, axis=1)
            lnf.append(np.log(m.frequency_hz[idx]))
        S[:, j] = (lnf[0] - lnf[1]) / (2 * step) * scale
    return S, tuple(ev.pairs[i].row for i in rows)


def identifiability(params, S: np.ndarray, rows, sigma: float) -> Identifiability:
    U, s, Vt = np.linalg.svd(S, full_matrices=True) if S.size else (None, np.zeros(0), None)
    n = S.shape[1]
    sv = np.zeros(n)
    sv[:len(s)] = s
    V = Vt.T
    with np.errstate(divide="ignore"):
        dir_std = np.where(sv > 0, sigma / np.where(sv > 0, sv, 1.0), np.inf)
    weak = dir_std > UNIDENTIFIABLE_STD
    good = ~weak
    cov = (V[:, good] * (sigma / sv[good]) ** 2) @ V[:, good].T
    std = np.sqrt(np.diag(cov))
    identified = np.ones(n, bool)
    combos = []
    for k in np.where(weak)[0]:
        w = V[:, k]
        heavy = np.abs(w) > UNIDENTIFIABLE_WEIGHT
        identified &= ~heavy
        combos.append((float(sv[k]), {params.parameters[j].key: float(w[j])
                                      for j in np.argsort(-np.abs(w)) if heavy[j]}))
    std = np.where(identified, std, np.inf)
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else np.inf
    return Identifiability(S, tuple(rows), sv, V, std, identified, tuple(combos), cond, sigma)


def robustness(problem: Problem, ev: Evaluation, step: float = ROBUST_STEP) -> Robustness:
    """Perturb every parameter by +-``step`` (relative); no matched mode may change its
    partner (by MAC), its label's motions or its shape verdict."""
    P = problem.params.parameters
    base = np.array(ev.values)
    M = ev.modes.assembly.M
    out, n = [], 0
    for j, p in enumerate(P):
        for sgn in (+1, -1):
            v = base.copy()
            w = abs(base[j]) if base[j] != 0 else (p.upper - p.lower)
            v[j] = base[j] + sgn * step * w
            e = problem.evaluate(v)
            n += 1
            for a, b in zip(ev.pairs, e.pairs):
                if a.mode is None and b.mode is None:
                    continue
                tag = f"{p.key} {'+' if sgn > 0 else '-'}{100 * step:g} %: row {a.row}"
                if (a.mode is None) != (b.mode is None):
                    out.append(f"{tag} {'lost' if b.mode is None else 'gained'} its partner")
                    continue
                c = mac(ev.modes.shapes[:, [a.mode]], e.modes.shapes[:, [b.mode]], M)[0, 0]
                if c < SAME_MODE_MAC:
                    out.append(f"{tag} changed partner (MAC {c:.2f} to the old one)")
                la, lb = ev.modes.labels[a.mode], e.modes.labels[b.mode]
                if (la.body, la.motions()) != (lb.body, lb.motions()) or a.shape_ok != b.shape_ok:
                    out.append(f"{tag} label changed: '{la.text()}' -> '{lb.text()}'")
    return Robustness(step, tuple(out), n)


def calibrate(problem: Problem, *, n_starts: int = 8, seed: int = 0, max_nfev: int = 50,
              xtol: float = 1e-10, check_robustness: bool = True,
              progress=None) -> Calibration:
    """Fit the parameters to the table; see the module docstring for the method.

    ``progress(done, total, what)`` is called as the work advances: after each start, then
    for the sensitivities and the robustness check (``total`` = starts + 2).
    """
    t0 = time.perf_counter()
    tell = progress or (lambda done, total, what: None)
    P = problem.params.parameters
    # the evaluations the result reports come from the plain path (a full stage build, its
    # `Stage.config` the parameter values'); the search may use the cached one, whose
    # modes are the same to the last bit (`calibration.fast`)
    before = problem.evaluate(problem.params.start(), plain=True)
    rng = np.random.default_rng(seed)
    u_start = np.array([p.to_u(p.start) for p in P])
    starts_u = [u_start] + [rng.uniform(0.0, 1.0, len(P)) for _ in range(max(n_starts, 1) - 1)]
    starts, best = [], None
    for u0 in starts_u:
        res = _local(problem, u0, max_nfev, xtol)
        values = tuple(p.from_u(x) for p, x in zip(P, res.x))
        ev = problem.evaluate(values, plain=True)
        err = np.abs(ev.errors_pct())
        starts.append(Start(u0, values, ev.cost, ev.n_matched, ev.n_shape_ok,
                            float(np.nanmax(err)) if ev.n_matched else np.nan,
                            float(np.nanmean(err)) if ev.n_matched else np.nan, res.nfev))
        if best is None or ev.cost < best.cost:
            best = ev
        tell(len(starts), len(starts_u) + 2, f"start {len(starts)}/{len(starts_u)}")
    S, rows = sensitivity(problem, best)
    ident = identifiability(problem.params, S, rows, problem.params.measurement_uncertainty)
    tell(len(starts_u) + 1, len(starts_u) + 2, "sensitivities")
    rob = robustness(problem, best) if check_robustness else Robustness(ROBUST_STEP, (), 0)
    tell(len(starts_u) + 2, len(starts_u) + 2, "robustness")
    return Calibration(problem.params, before, best, starts, ident, rob, seed,
                       time.perf_counter() - t0, problem.n_evaluations)
