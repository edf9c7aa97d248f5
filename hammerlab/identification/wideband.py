"""Wide-band modal identification of a test: pLSCF poles over orders, stabilization,
automatic selection, maximum-likelihood refinement and LSFD shapes, in one call.

`identify` is the entry point; it returns a frozen `Identification`. The steps:

1. **Weights**: the variance of every FRF line, given, or from H1's coherence and the
   number of averages (`variance.h1_variance`, Bendat & Piersol eq. (9.90)), its relative
   value smoothed by a running median over VARIANCE_SMOOTHING_LINES lines
   (`variance.smoothed_variance`); neither: unit weights, and the noise level (one
   variance for every line, which the model-selection prices need) is estimated from the
   residual of a first refinement of the selected poles, floored at UNIT_NOISE_FLOOR of
   the FRF's rms (noise-free data must not make every numerical pole "significant").
2. **pLSCF** (`polymax.plscf`) over the band for orders ``min_order .. max_order``,
   weighted per output and line by the inverse standard deviation (mean over references).
3. **Window**: each pole's decay rate loses ``1/tau`` (``sigma -> sigma - 1/tau``): the
   exponential window's added damping, per pole (the inverse of
   `hammerlab.frf.windows.apply_exponential_damping`).
4. **Stabilization** classes for the diagram (`stabilization.classify`, Testlab's
   criteria); they are displayed, not used for the selection.
5. **Selection** of the stable columns (`selection.select_poles`: physics, recurrence
   2-means, hierarchical clustering, cluster size; no threshold per test).
6. **Maximum likelihood** (`refine.refine_poles`: weighted output error, residues linear,
   Levenberg-Marquardt on the poles) over the whole band and all FRFs, on every q-th line
   (`variance.fit_line_step`: q = floor(c / 2), 2 behind a 0.5 s window on a 2 s record;
   the window's correlated lines carry no more information):

   a. **a complete model**: the selected poles are refined with the other poles of the
      highest pLSCF order (those not within a selected pole's half-power band) kept fixed
      as a *background* whose residues are fitted too, plus the residual terms ``LR`` and
      ``UR s^2``. pLSCF's high order fits the data to its noise; a model of the selected
      modes alone would leave unmodelled dynamics (heavily damped servo modes, weak
      modes) for the selected poles to absorb, which biases them;
   b. **coherent residue** (every mode, last): a mode must lower the chi-square of the
      weighted misfit by the price of the Bayesian information criterion,
      ``c k ln(N / c)`` (``k = 2 + 2 n_ch`` parameters: pole and residue per channel;
      ``N`` real residuals; ``c`` the lines one independent noise value spans behind an
      exponential window, `variance.window_noise_correlation`, for the lines fitted:
      2.07 for every second line of 2 s behind 0.5 s), else it is removed, the weakest
      first, and the rest refined again;
   c. **hidden modes**: background poles that are physical (in band, ``0 < zeta <
      ZETA_MAX``), recur (in CANDIDATE_RECURRENCE of the top CANDIDATE_ORDERS orders,
      within ``CANDIDATE_REL |lambda| + RECUR_DECAY sigma``) and whose linear gain pays
      the price, the MAX_HIDDEN strongest, are refined with the modes, and each must then
      pay the price of (b). This finds the weak partner of a close pair and the modes that
      only high orders resolve, which the recurrence rule of the selection misses;
   d. **another start, one pole or two**: a mode whose half-power band keeps a whitened
      misfit SPLIT_SCREEN times the band's typical level (at most MAX_SPLIT) is tried
      again from the top-order pLSCF poles of its band (the refinement can stop in a
      poorer local optimum) and as two poles a quarter bandwidth either side.

   A trial model (c, d) refines its new poles and the modes within LOCAL_BANDWIDTHS of
   them first (TRIAL_ITERATIONS, the others held), then all (ML_POLISH); its new poles
   take the place of the background poles within TRIAL_SHARE of their bandwidth. It
   replaces the current model when its BIC is lower (chi-square plus the price of its
   added modes) and every mode pays the price. Throughout, two poles closer than
   RESOLVE_SIGMAS combined standard deviations are one (`_clean`).
5b. **Sub-bands** of a wide band (wider than SUBBAND_RATIO): pLSCF and the selection again
   in each, their poles added as starting values where the full band has none within a
   half-power bandwidth (`_with_subband_candidates`).
7. **LSFD** (`lsfd.lsfd`, the background poles included): residues, shapes, participation
   factors and residual terms at every DOF; MPC, MPD, complexity (shown, and a low MPC
   makes a mode doubtful, `doubt`; not a rejection: a non-proportionally damped structure's
   modes are complex, and the benchmark family has such modes). A refined pole is reported
   as a mode when its damping ratio is in ``(ZETA_MIN, ZETA_REPORT)``, its frequency is
   resolved (std at most RESOLVED_SHARE of ``zeta f_n``) and its half-power band
   ``f_n (1 +- zeta)`` lies in the band (`_reportable`). A rejected mode stays in the model
   as a background pole (`Identification.background_pole_rad_s`): the other residues are
   fitted with it. (A test also needs its runs to agree on a mode: `pooled_runs`.)

Uncertainties: the maximum-likelihood covariance ``s^2 (J^T J)^-1`` times ``c`` (standard
deviations times ``sqrt(c)``). A test's runs are re-estimated from this model by
`run_refit.refine_run` (`pooled_runs.identify_test`).
The mode indicator stored with the result is the sum of ``|H|`` over all FRFs, or the
complex mode indicator function (the singular values of ``H(w)`` per line) with several
references and outputs.

References
----------
Peeters, Van der Auweraer, Guillaume & Leuridan 2004 (PolyMAX); Reynders, Houbrechts & De
Roeck 2012 (automated selection); Pintelon & Schoukens, *System Identification*, 2012
(maximum likelihood, BIC); Bendat & Piersol 2010 (H1 random error).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..arrays import readonly
from ..modal_metrics import complexity, mpc, mpd_deg
from .lsfd import lsfd
from .polymax import plscf, pole_to_modal
from .refine import fit_problem, refine_poles
from .selection import (MERGE_REL, RESOLVE_SIGMAS, ZETA_MAX, background_poles,
                        half_power_bandwidth_hz, select_poles)
from .stabilization import classify
from .variance import (fit_line_step, h1_variance, smoothed_variance, weights_from_variance,
                       window_noise_correlation)

__all__ = ["Identification", "IdentifiedMode", "IdentificationSettings", "identify",
           "mode_indicator"]

#: hidden-mode candidates (module doc 6c)
CANDIDATE_REL = 0.005
CANDIDATE_ORDERS = 10
CANDIDATE_RECURRENCE = 0.2
RECUR_DECAY = 0.25
#: a refined pole is reported as a mode (step 7, `_reportable`) with a damping ratio above
#: ZETA_MIN (below it, a pole at the bound of the refinement: a stand-in for the residual of
#: modes out of the band, never a structure's mode in a hammer test) and below ZETA_REPORT
#: (above it, a pole that absorbs what the residual terms miss; the selection's ZETA_MAX
#: keeps such poles in the model), and with its frequency resolved: its standard deviation
#: at most RESOLVED_SHARE of its half-power half-width [chosen, benchmark family]
ZETA_MIN = 1e-4

ZETA_REPORT = 0.2
RESOLVED_SHARE = 0.5
#: hidden modes tried (the most promising first); modes tried as a close pair
MAX_HIDDEN = 3
MAX_SPLIT = 2
SPLIT_SCREEN = 3.0
#: step 5b: a band wider than SUBBAND_RATIO (upper over lower edge) is also searched in
#: sub-bands of that ratio at most, each fitted over its own range widened by SUBBAND_MARGIN
#: either side, orders up to SUBBAND_MAX_ORDER: a wide band's orders go to its strong modes,
#: and its weak low-frequency modes only stabilise in a band of their own
SUBBAND_RATIO = 2.2
#: the model is fitted over the band widened by this ratio either side (`guard_band`)
GUARD_RATIO = 1.25
SUBBAND_MARGIN = 1.1
SUBBAND_MAX_ORDER = 40
SUBBAND_MIN_SHARE = 0.6
#: running median of the coherence-based relative variance over this many lines
VARIANCE_SMOOTHING_LINES = 5
#: unit weights: the estimated noise standard deviation is at least this fraction of the
#: FRF's rms magnitude (a 120 dB dynamic range, a good measurement's)
UNIT_NOISE_FLOOR = 1e-6
#: iterations of the maximum-likelihood refinement, and of its polish after a removal
ML_ITERATIONS = 30
ML_POLISH = 8
#: a trial's new poles take the place of the background poles within this share of their
#: half-power bandwidth (the same feature); the others stay
TRIAL_SHARE = 0.25
#: a trial first refines its new poles and the modes within this many summed half-power
#: bandwidths of them (TRIAL_ITERATIONS evaluations), the others held, then all (ML_POLISH)
LOCAL_BANDWIDTHS = 2.0
TRIAL_ITERATIONS = 20


@dataclass(frozen=True)
class IdentificationSettings:
    """The settings `identify` ran with."""

    band_hz: tuple
    max_order: int
    min_order: int
    exp_window_tau_s: float | None
    weighting: str                  # "variance", "coherence" or "unit"
    n_averages: float | None
    lower_residual: bool
    upper_residual: bool
    method: str = "polymax"


@dataclass(frozen=True)
class IdentifiedMode:
    """One identified mode (a row of the modal table)."""

    frequency_hz: float
    damping_ratio: float
    frequency_hz_std: float
    damping_ratio_std: float
    pole_rad_s: complex
    mpc: float
    mpd_deg: float
    complexity: float
    cluster_size: int


@dataclass(frozen=True)
class Identification:
    """Result of `identify`: the stabilization data and the selected modes (read-only).

    Stabilization data (one entry per pole of every order, positive imaginary part):

    Attributes
    ----------
    pole_order:
        Model order, (n_poles,) int.
    pole_rad_s:
        Pole with the exponential window removed, rad/s, (n_poles,) complex.
    pole_frequency_hz, pole_damping_ratio:
        Its natural frequency (Hz) and damping ratio.
    pole_participation:
        Participation factor, unit norm, (n_poles, n_ref) complex.
    pole_stability:
        `stabilization` class (0 new, 1 f, 2 f+d, 3 f+d+vector), (n_poles,) int.
    pole_selected:
        Index of the selected mode the pole's cluster started, or -1, (n_poles,) int.

    Modes (``n_modes`` selected, increasing frequency):

    frequency_hz, damping_ratio:
        Natural frequency, Hz, and viscous damping ratio (window removed), (n_modes,).
    frequency_hz_std, damping_ratio_std:
        Their standard deviations from the maximum-likelihood covariance, (n_modes,).
    modal_pole_rad_s:
        ``-zeta w_n + i w_n sqrt(1 - zeta^2)``, rad/s, (n_modes,) complex.
    participation:
        Participation factor ``l`` (``R_r = psi_r l_r^T``), m/(N s), (n_modes, n_ref).
    shapes:
        Mode shapes ``psi`` at the outputs, largest component 1, (n_out, n_modes) complex.
    residues:
        Residues ``R``, m/(N s), (n_out, n_ref, n_modes) complex.
    lower_residual, upper_residual:
        Residual terms, (m/s^2)/N and m/N, (n_out, n_ref).
    mpc, mpd_deg, complexity:
        Shape indicators (`lsfd`), (n_modes,).
    cluster_size:
        Poles of the stabilization diagram in the mode's cluster, 0 for a mode the misfit
        search added, (n_modes,) int.

    Mode indicator:

    indicator_frequency_hz:
        Its lines, Hz, (n_lines,) (the band's).
    mode_indicator:
        (n_curves, n_lines), (m/s^2)/N: ``sum |H|`` (one curve) or the CMIF singular values.
    indicator_kind:
        ``"sum"`` or ``"cmif"``.
    settings:
        `IdentificationSettings`.

    The complete model:

    background_pole_rad_s:
        The poles of the fitted model that are not reported as modes (window removed),
        rad/s, (n_background,) complex: the high-order pLSCF poles that stand for what the
        modes do not explain, and modes rejected by the checks of step 7. The modes'
        residues, shapes and residual terms were fitted together with them, and a run
        re-estimated from this model (`run_refit.refine_run`) keeps them.
    background_residues:
        Their residues, m/(N s), (n_out, n_ref, n_background) complex: with the modes'
        residues and the residual terms, the whole fitted model (`synthesis.model_frf`).
    reference_mode:
        For a re-estimated run, the index of each mode in the reference identification
        it started from; -1 for a mode identified on its own, (n_modes,) int.

    The selection (`manual`):

    selection:
        ``"auto"`` (the automatic selection, steps 5-7) or ``"manual"`` (the user's pick:
        ``select_hz`` or ``poles_rad_s`` of `identify`; a re-estimated run has its
        reference's).
    pick_hz:
        The frequencies the user picked, or the natural frequencies of the poles given,
        Hz, (n_picks,) in the modes' order (pick ``r`` is mode ``r``); empty for ``auto``.
    pick_pole_index:
        The diagram pole each pick took (an index of ``pole_rad_s``), -1 for a given pole,
        (n_picks,) int.
    pick_pole_rad_s:
        The starting pole of each pick (window removed), rad/s, (n_picks,) complex.
    pick_refined:
        The maximum likelihood refined the pick (False: held at its start, `manual`
        rule 3), (n_picks,) bool.
    """

    pole_order: np.ndarray
    pole_rad_s: np.ndarray
    pole_frequency_hz: np.ndarray
    pole_damping_ratio: np.ndarray
    pole_participation: np.ndarray
    pole_stability: np.ndarray
    pole_selected: np.ndarray
    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    frequency_hz_std: np.ndarray
    damping_ratio_std: np.ndarray
    modal_pole_rad_s: np.ndarray
    participation: np.ndarray
    shapes: np.ndarray
    residues: np.ndarray
    lower_residual: np.ndarray
    upper_residual: np.ndarray
    mpc: np.ndarray
    mpd_deg: np.ndarray
    complexity: np.ndarray
    cluster_size: np.ndarray
    indicator_frequency_hz: np.ndarray
    mode_indicator: np.ndarray
    indicator_kind: str
    settings: IdentificationSettings
    background_pole_rad_s: np.ndarray = None
    reference_mode: np.ndarray = None
    selection: str = "auto"
    pick_hz: np.ndarray = None
    pick_pole_index: np.ndarray = None
    pick_pole_rad_s: np.ndarray = None
    pick_refined: np.ndarray = None
    background_residues: np.ndarray = None

    def __post_init__(self):
        if self.background_pole_rad_s is None:
            object.__setattr__(self, "background_pole_rad_s", np.zeros(0, complex))
        if self.background_residues is None:
            object.__setattr__(self, "background_residues", np.zeros(
                self.residues.shape[:2] + (self.background_pole_rad_s.size,), complex))
        if self.reference_mode is None:
            object.__setattr__(self, "reference_mode", np.full(self.frequency_hz.size, -1))
        if self.selection not in ("auto", "manual"):
            raise ValueError(f"selection must be 'auto' or 'manual', not {self.selection!r}")
        for name, empty in (("pick_hz", np.zeros(0)), ("pick_pole_index", np.zeros(0, int)),
                            ("pick_pole_rad_s", np.zeros(0, complex)),
                            ("pick_refined", np.zeros(0, bool))):
            if getattr(self, name) is None:
                object.__setattr__(self, name, empty)
        for name, value in list(vars(self).items()):
            if isinstance(value, np.ndarray):
                object.__setattr__(self, name, readonly(value))

    @property
    def n_modes(self) -> int:
        return int(self.frequency_hz.size)

    @property
    def orders(self) -> np.ndarray:
        """The model orders of the stabilization diagram."""
        return np.arange(self.settings.min_order, self.settings.max_order + 1)

    def modes(self) -> tuple:
        """The selected modes as `IdentifiedMode` rows."""
        return tuple(IdentifiedMode(float(self.frequency_hz[r]), float(self.damping_ratio[r]),
                                    float(self.frequency_hz_std[r]),
                                    float(self.damping_ratio_std[r]),
                                    complex(self.modal_pole_rad_s[r]), float(self.mpc[r]),
                                    float(self.mpd_deg[r]), float(self.complexity[r]),
                                    int(self.cluster_size[r]))
                     for r in range(self.n_modes))


def mode_indicator(H) -> tuple[np.ndarray, str]:
    """Sum of ``|H|`` over all FRFs, or the CMIF with >= 2 references and outputs.

    ``H`` (n_out, n_ref, n_lines). Returns ``(curves (n_curves, n_lines), kind)``.
    """
    H = np.asarray(H)
    n_out, n_ref, _ = H.shape
    if n_ref >= 2 and n_out >= 2:
        sv = np.linalg.svd(np.moveaxis(H, 2, 0), compute_uv=False)   # (n_lines, n_ref)
        return sv.T, "cmif"
    return np.sum(np.abs(H), axis=(0, 1))[None, :], "sum"


def _frf_layout(H, variance=None, coherence=None, n_averages=None):
    """``H`` as (n_out, n_ref, n_lines) complex, and the arrays that go with it line by line
    in the same layout.

    ``H`` is (n_out, n_ref, n_lines), or (n_out, n_lines) for one reference. ``variance``,
    ``coherence`` and ``n_averages`` are None, a scalar (``n_averages``), or broadcastable
    to ``H`` as given: with a 2-D ``H`` they are in its (n_out, n_lines) layout, and they
    get the reference axis ``H`` gets, so that output ``i`` of each stays with output ``i``
    of ``H`` for any number of outputs. Returns ``(H, variance, coherence, n_averages)``;
    a scalar ``n_averages`` is returned as given. Raises ValueError for an array that does
    not broadcast to ``H``.
    """
    H = np.asarray(H)
    if H.ndim not in (2, 3):
        raise ValueError(f"H must be (n_out, n_ref, n_lines) or (n_out, n_lines), "
                         f"got shape {H.shape}")

    def laid_out(name, value):
        if value is None or (name == "n_averages" and np.ndim(value) == 0):
            return value
        value = np.asarray(value, dtype=float)
        try:
            value = np.broadcast_to(value, H.shape)
        except ValueError:
            raise ValueError(f"{name} of shape {value.shape} does not broadcast to H "
                             f"{H.shape}") from None
        return value[:, None, :] if H.ndim == 2 else value

    per_line = (laid_out("variance", variance), laid_out("coherence", coherence),
                laid_out("n_averages", n_averages))
    if H.ndim == 2:
        H = H[:, None, :]
    return (H.astype(complex), *per_line)


def _window_removed(lam, tau):
    return lam if tau is None else lam + 1.0 / float(tau)


def _clean(lam, std, band, correlation: float = 1.0):
    """Drop poles out of band or at the damping bound (ZETA_MAX, 1 % margin: the
    refinement's bound); of poles that met, keep one: closer than MERGE_REL (relative), or
    unresolved, closer than RESOLVE_SIGMAS times their combined standard deviation (``std``
    (n, 2) of the real and imaginary parts, times ``sqrt(correlation)``): two poles on one
    feature with large opposite residues, which cancel in the FRF."""
    fn, zeta = pole_to_modal(lam)
    keep = (fn >= band[0]) & (fn <= band[1]) & (zeta > 0) & (zeta < 0.99 * ZETA_MAX)
    lam, std = lam[keep], std[keep]
    order = np.argsort(np.abs(lam))
    lam, std = lam[order], std[order]
    var = np.sum(np.nan_to_num(std) ** 2, axis=1) * correlation
    # a pole without a standard deviation (its covariance singular: two poles on one
    # feature) is resolved from a neighbour by no less than its half-power half-width
    undefined = ~np.all(np.isfinite(std), axis=1) | (var <= 0)
    var = np.where(undefined, lam.real ** 2, var)
    out, out_std, out_var = [], [], []
    for k in range(lam.size):
        if out:
            gap = np.abs(lam[k] - out[-1])
            if gap <= max(MERGE_REL * np.abs(lam[k]),
                          RESOLVE_SIGMAS * np.sqrt(var[k] + out_var[-1])):
                continue
        out.append(lam[k])
        out_std.append(std[k])
        out_var.append(var[k])
    return np.array(out, complex), np.array(out_std, float).reshape(-1, 2)


def _bic_price(n_real: int, n_ch: int, correlation: float = 1.0) -> float:
    """BIC price of one mode (pole + residues in every channel), in chi-square units, with
    ``correlation`` lines per independent noise value (`variance.window_noise_correlation`):
    ``c k ln(N / c)``."""
    n_eff = max(n_real / correlation, 2.0)
    return correlation * (2 + 2 * n_ch) * np.log(n_eff)


def _with_background(fit0, nuisance):
    """The fit with the background poles' columns (residues free) among the extra terms."""
    return fit0.with_background(nuisance)


def _recurs(p, lam_all, order, max_order) -> bool:
    """A pole is found in at least CANDIDATE_RECURRENCE of the highest CANDIDATE_ORDERS
    orders, within ``CANDIDATE_REL |lambda| + RECUR_DECAY sigma`` of it (a heavily damped
    pole scatters over a part of its own bandwidth from order to order)."""
    top = order > max_order - CANDIDATE_ORDERS
    tol = CANDIDATE_REL * abs(p) + RECUR_DECAY * max(-p.real, 0.0)
    hit = np.abs(lam_all[top] - p) <= tol
    return len(np.unique(order[top][hit])) >= CANDIDATE_RECURRENCE * CANDIDATE_ORDERS


def _away_from(nuis, lam, df, share: float = 1.0):
    """The background poles not within ``share`` times the half-power bandwidth of a pole
    of ``lam`` (a background pole on top of a mode would share its columns)."""
    if not (nuis.size and lam.size):
        return nuis
    fn = pole_to_modal(nuis)[0]
    fs = pole_to_modal(lam)[0]
    near = np.abs(fn[:, None] - fs[None, :]) <= share * half_power_bandwidth_hz(lam, df)[None, :]
    return nuis[~near.any(axis=1)]


def _significant(fit, lam, price, refined):
    """Step 6b: drop the weakest mode while one does not lower the chi-square by the price,
    refining the rest after each removal."""
    while lam.size:
        drop, _ = fit.gains(lam)
        j = int(np.argmin(drop))
        if drop[j] >= price:
            break
        lam = refined(np.delete(lam, j), fit, ML_POLISH)
    return lam


def _unit_noise_variance(f, H, lam_sel, lam_all, order, max_order, band, df,
                         exp_window_tau_s, lower_residual, upper_residual) -> float:
    """Unit weights: one noise variance (of a complex FRF line, |H| units squared) for all
    lines, the residual chi-square per degree of freedom of the selected poles refined with
    the background in place; at least (UNIT_NOISE_FLOOR x rms |H|)^2."""
    fit0 = fit_problem(f, H, None, exp_window_tau_s=exp_window_tau_s,
                       lower_residual=lower_residual, upper_residual=upper_residual)
    lam = _clean(np.asarray(lam_sel, complex), np.zeros((len(lam_sel), 2)), band)[0]
    fit = _with_background(fit0, background_poles(lam_all[order == max_order], lam, df, band))
    floor = (UNIT_NOISE_FLOOR * float(np.sqrt(np.mean(np.abs(H) ** 2)))) ** 2
    if lam.size:
        lam = refine_poles(fit, lam, zeta_max=ZETA_MAX, max_nfev=ML_ITERATIONS).pole_rad_s
    n = lam.size
    dof = max(fit.n_real - 2 * n - fit.n_linear(n), 1)
    # unit weights give each real part weight sqrt(2): chi2 = 2 sum |e|^2, E = n_real V
    s2 = float(fit.chi2(lam)) / dof
    return max(s2, floor) if np.isfinite(s2) else floor


def _build_model(fit0, lam_sel, lam_all, order, max_order, band, correlation, df):
    """Step 6 of the module doc (``df`` the FRF's line spacing, Hz). Returns (poles, f_std,
    zeta_std, background poles)."""
    lam_top = lam_all[order == max_order]
    price = _bic_price(fit0.n_real, fit0.n_channels, correlation)
    lam = np.asarray(lam_sel, complex)
    nuis = background_poles(lam_top, lam, df, band)
    fit = _with_background(fit0, nuis)

    def refined(p, fit, n_iter=ML_ITERATIONS):
        ref = refine_poles(fit, p, zeta_max=ZETA_MAX, max_nfev=n_iter)
        return _clean(ref.pole_rad_s, ref.pole_std_rad_s, band, correlation)[0]

    def trial(kept, new, trial_nuis):
        """A trial model: the poles ``kept`` and the ``new`` ones. The new poles and the kept
        ones that overlap them (LOCAL_BANDWIDTHS) are refined first with the others held,
        then all together (ML_POLISH). Returns (poles, fit, BIC excess over the current
        model, every mode pays) or None when poles were lost."""
        new = np.asarray(new, complex)
        fk, bk = pole_to_modal(kept)[0], half_power_bandwidth_hz(kept, df)
        fn_, bn = pole_to_modal(new)[0], half_power_bandwidth_hz(new, df)
        near = np.zeros(kept.size, bool)
        for fq, bq in zip(fn_, bn):
            near |= np.abs(fk - fq) <= LOCAL_BANDWIDTHS * (bk + bq)
        local = _with_background(fit0, np.concatenate([trial_nuis, kept[~near]]))
        moved = refined(np.concatenate([kept[near], new]), local, TRIAL_ITERATIONS)
        if moved.size < near.sum() + new.size:
            return None
        trial_fit = _with_background(fit0, trial_nuis)
        lt = refined(np.concatenate([kept[~near], moved]), trial_fit, ML_POLISH)
        if lt.size < kept.size + new.size:
            return None
        excess = trial_fit.chi2(lt) + price * (lt.size - lam.size) - fit.chi2(lam)
        pays = excess < 0 and bool(np.min(trial_fit.gains(lt)[0]) >= price)
        return lt, trial_fit, excess, pays

    lam = refined(lam, fit)
    # 6c: hidden modes among the background's physical, recurring poles
    fb, zb = pole_to_modal(nuis)
    phys = ((fb >= band[0]) & (fb <= band[1]) & (zb > 0) & (zb < ZETA_MAX)
            & np.array([_recurs(p, lam_all, order, max_order) for p in nuis], bool))
    cands = list(nuis[phys])
    if cands:
        # screen: the chi-square each candidate brings as a mode, everything else (the other
        # candidates included) in place: one downdating of the same model; those that pay
        # are refined with the modes, all together, and must then pay again (6b)
        gain = _with_background(fit0, nuis[~phys]).gains(
            np.concatenate([lam, cands]))[0][lam.size:]
        take = np.array(cands)[np.argsort(-gain)[:MAX_HIDDEN]]
        take = take[np.sort(-gain)[:MAX_HIDDEN] <= -price]
        if take.size:
            trial_nuis = _away_from(nuis[~np.isin(nuis, take)], take, df, TRIAL_SHARE)
            out = trial(lam, take, trial_nuis)
            if out is not None:
                lam, fit = _significant(out[1], out[0], price, refined), out[1]
                nuis = trial_nuis
            elif take.size > 1:
                # the batch lost a pole (one of them left the band or met another): each
                # alone, the most promising first, kept when its model's BIC is lower
                for p in take:
                    if not np.isin(p, nuis):
                        continue
                    one = np.array([p])
                    one_nuis = _away_from(nuis[nuis != p], one, df, TRIAL_SHARE)
                    out = trial(lam, one, one_nuis)
                    if out is not None and out[2] < 0:
                        lam, fit = _significant(out[1], out[0], price, refined), out[1]
                        nuis = one_nuis
    # 6d: a mode whose half-power band keeps a misfit SPLIT_SCREEN times the band's typical
    # level is tried again: from the top-order pLSCF poles of its band (another start: the
    # refinement can stop in a poorer local optimum, typically with a close pair), and as
    # a pair a quarter bandwidth either side (one pole or two); the best by BIC is kept
    if lam.size:
        f_lines = fit.s.imag / (2 * np.pi)
        e = fit.line_energy(lam)
        mu = np.median(e) / (1 - 2 / (9 * 2 * fit.n_channels)) ** 3
        fn, zeta = pole_to_modal(lam)
        bw = half_power_bandwidth_hz(lam, df)
        ratio = np.array([np.mean(e[np.abs(f_lines - fr) <= 1.5 * b]) / mu
                          if np.any(np.abs(f_lines - fr) <= 1.5 * b) else 0.0
                          for fr, b in zip(fn, bw)])
        screened = [lam[r] for r in np.argsort(-ratio)[:MAX_SPLIT] if ratio[r] >= SPLIT_SCREEN]
        ft, zt = pole_to_modal(lam_top)
        for p0 in screened:
            f0, b0 = abs(p0) / (2 * np.pi), float(half_power_bandwidth_hz(np.array([p0]), df)[0])
            fl = pole_to_modal(lam)[0]
            here = np.flatnonzero(np.abs(fl - f0) <= 1.5 * b0)
            if not here.size:
                continue
            k = here[np.argmin(np.abs(lam[here] - p0))]
            pk = lam[k]
            step = 0.5j * max(-pk.real, np.pi * df)
            options = [np.concatenate([lam[here[here != k]], [pk - step, pk + step]])]
            seeds = lam_top[(np.abs(ft - f0) <= 1.5 * b0) & (zt > 0) & (zt < ZETA_MAX)]
            if here.size <= seeds.size <= here.size + 1:
                options.append(seeds)
            best = None
            for new in options:
                trial_nuis = _away_from(nuis, new, df, TRIAL_SHARE)
                out = trial(np.delete(lam, here), new, trial_nuis)
                if out is not None and out[3] and (best is None or out[2] < best[0][2]):
                    best = (out, trial_nuis)
            if best is not None:
                (lam, fit, _, _), nuis = best
    # 6b: every mode must bring its price
    lam = _significant(fit, lam, price, refined)
    ref = refine_poles(fit, lam, zeta_max=ZETA_MAX, max_nfev=0)
    # the covariance in units of the misfit left around each mode (`_local_misfit`): where
    # the model does not reach the noise, its poles are that much less certain
    scale = np.sqrt(correlation * _local_misfit(fit, ref.pole_rad_s, df))
    return (ref.pole_rad_s, ref.frequency_hz_std * scale, ref.damping_ratio_std * scale, nuis)


def _local_misfit(fit, lam, df):
    """Per pole, the whitened misfit the model leaves within 1.5 half-power bandwidths of it,
    per real residual, at least 1 (1 where the model fits to the noise the weights
    describe): the reduced chi-square that scales the covariance where the data hold more
    than the model (complex modes, a frequency-dependent stiffness, sensors)."""
    if not lam.size:
        return np.ones(0)
    f_lines = fit.s.imag / (2 * np.pi)
    e = fit.line_energy(lam) / (2 * fit.n_channels)
    fn = pole_to_modal(lam)[0]
    out = np.ones(lam.size)
    for k, (fr, b) in enumerate(zip(fn, half_power_bandwidth_hz(lam, df))):
        near = np.abs(f_lines - fr) <= 1.5 * b
        if near.any():
            out[k] = max(1.0, float(np.mean(e[near])))
    return out


def guard_band(frequency_hz, band) -> tuple:
    """The band the model is fitted over: ``band`` widened by GUARD_RATIO either side,
    within the lines the data hold (DC excluded). A mode just outside the band (its tail
    in the band, which the residual terms model only to first order) is then a pole of
    the model, not a bias of the modes inside (the benchmark family's figures:
    docs/identification.md)."""
    f = np.asarray(frequency_hz, float)
    f = f[f > 0]
    return (max(float(band[0]) / GUARD_RATIO, float(f[0])),
            min(float(band[1]) * GUARD_RATIO, float(f[-1])))


def subbands(band, ratio: float = None) -> list:
    """The sub-bands of step 5b: ``band`` split into equal logarithmic parts of at most
    SUBBAND_RATIO (upper over lower edge); ``[]`` when the band is narrower than that."""
    ratio = SUBBAND_RATIO if ratio is None else ratio
    f1, f2 = max(float(band[0]), 1e-3), float(band[1])
    n = int(np.ceil(np.log(f2 / f1) / np.log(ratio) - 1e-9))
    if n <= 1:
        return []
    edges = np.geomspace(f1, f2, n + 1)
    return list(zip(edges[:-1], edges[1:]))


def _with_subband_candidates(sel_poles, f, Hb, W, band, max_order, tau):
    """Step 5b: the full band's selected poles, and those that a selection in each sub-band
    (`subbands`, fitted over the sub-band widened by SUBBAND_MARGIN either side, orders up
    to SUBBAND_MAX_ORDER) finds in its own part and the full band's selection lacks (none
    within a half-power bandwidth of theirs). They are starting values only: the
    maximum-likelihood step refines them and every one must pay its price (6b). A sub-band's
    pole counts only when its column holds SUBBAND_MIN_SHARE of the sub-band's orders: a
    narrow band also fits its edges and its heavily damped neighbours with short columns
    of poles of its own, shorter than a mode's (docs/identification.md)."""
    out = np.asarray(sel_poles, complex)
    df = float(f[1] - f[0])
    for lo, hi in subbands(band):
        lines = (f >= lo / SUBBAND_MARGIN) & (f <= hi * SUBBAND_MARGIN)
        if lines.sum() < 8:
            continue
        # orders the sub-band's lines can carry (pLSCF needs more lines than its order)
        top = int(min(max_order, SUBBAND_MAX_ORDER, lines.sum() // 2))
        if top < 4:
            continue
        est = plscf(f[lines], Hb[:, :, lines], None if W is None else W[:, lines],
                    max_order=top, min_order=1)
        lam = _window_removed(est.pole_rad_s, tau)
        ss = select_poles(est.order, lam, est.participation, band_hz=(lo, hi),
                          orders=est.orders)
        sub = ss.pole_rad_s
        n_orders = est.orders.size
        for p, size in zip(sub, ss.cluster_size):
            fp = abs(p) / (2 * np.pi)
            if size < SUBBAND_MIN_SHARE * n_orders:
                continue                # not a column of most of the sub-band's orders
            if out.size:
                fo = pole_to_modal(out)[0]
                if np.any(np.abs(fo - fp) <= half_power_bandwidth_hz(out, df)):
                    continue
            out = np.append(out, p)
    return out


def _cluster_matches(lam, sel):
    """(mode, selected cluster) pairs: nearest to each other and within 2 % (relative)."""
    out = []
    if sel.pole_rad_s.size and lam.size:
        rel = np.abs(lam[:, None] - sel.pole_rad_s[None, :]) / np.abs(lam)[:, None]
        for r in range(lam.size):
            j = int(np.argmin(rel[r]))
            if rel[r, j] < 0.02 and np.argmin(rel[:, j]) == r:
                out.append((r, j))
    return out


def _cluster_sizes(lam, sel):
    sizes = np.zeros(lam.size, int)
    for r, j in _cluster_matches(lam, sel):
        sizes[r] = int(sel.cluster_size[j])
    return sizes


def _reportable(lam, f_std, band):
    """Step 7's test of a refined pole as a mode the test can claim: damping within
    ``ZETA_MIN < zeta < ZETA_REPORT``, its frequency resolved (standard deviation at most
    RESOLVED_SHARE of its half-power half-width ``zeta f_n``), and its half-power band
    ``f_n (1 +- zeta)`` inside the band (half a peak at the band edge is a mode outside it,
    or one the data cannot place)."""
    fr, zr = pole_to_modal(lam)
    ok = (zr > ZETA_MIN) & (zr < ZETA_REPORT)
    ok &= np.nan_to_num(f_std, nan=np.inf) <= RESOLVED_SHARE * zr * fr
    ok &= (fr * (1 - zr) >= band[0]) & (fr * (1 + zr) <= band[1])
    return ok


def line_variance(H, lines, variance=None, coherence=None, n_averages=None):
    """(V, weighting) of the fit: the FRF variance on the band's ``lines`` as given, or
    from the coherence and the number of averages (`variance.h1_variance`, smoothed over
    `VARIANCE_SMOOTHING_LINES`), or None (unit weights).

    ``H`` is (n_out, n_ref, n_lines) and ``variance``, ``coherence`` and ``n_averages`` are
    in its layout (`_frf_layout`); V is (n_out, n_ref, lines.sum())."""
    if variance is not None:
        return np.broadcast_to(np.asarray(variance, dtype=float), H.shape)[:, :, lines], \
            "variance"
    if coherence is not None:
        if n_averages is None:
            raise ValueError("coherence needs n_averages")
        Hb = H[:, :, lines]
        coh = np.broadcast_to(np.asarray(coherence, dtype=float), H.shape)[:, :, lines]
        return smoothed_variance(h1_variance(Hb, coh, n_averages), Hb,
                                 VARIANCE_SMOOTHING_LINES), "coherence"
    return None, "unit"


def identify(frequency_hz, H, *, variance=None, coherence=None, n_averages=None,
             band_hz=None, max_order: int = 60, min_order: int = 1,
             exp_window_tau_s: float | None = None, lower_residual: bool = True,
             upper_residual: bool = True, select_hz=None,
             poles_rad_s=None) -> Identification:
    """Identify the modes of a test's FRFs (module doc for the steps).

    Parameters
    ----------
    frequency_hz:
        Spectral lines, Hz, increasing, (n_lines,).
    H:
        Accelerance FRFs, (m/s^2)/N, (n_out, n_ref, n_lines) complex; (n_out, n_lines) is
        one reference. With a roving hammer, the fixed accelerometers are the references
        (reciprocity) and the hammer DOFs the outputs.
    variance:
        Variance of each FRF line, ((m/s^2)/N)^2, broadcastable to H as given (with a 2-D
        H: to (n_out, n_lines)).
    coherence, n_averages:
        Instead of ``variance``: H1's coherence (shape of H, as given) and the number of
        averages (a number, or broadcastable to H as given); the variance is then
        ``(1 - g2) / (n g2) |H|^2``. Neither: unit weights.
    band_hz:
        ``(f1, f2)`` Hz; default: the whole axis (DC excluded).
    max_order, min_order:
        Model orders of the stabilization diagram.
    exp_window_tau_s:
        Time constant of the exponential window on force and response, s, or None.
    lower_residual, upper_residual:
        Residual terms in the refinement and the LSFD.
    select_hz:
        The user's pick, Hz, (n_picks,): each frequency picks the diagram's pole of a
        stable column nearest to it, and the picked poles replace the automatic selection
        (steps 5-7); they are refined by maximum likelihood against the complete model
        (6a) and reported, no mode added or removed (`manual`: the rules).
    poles_rad_s:
        Instead of ``select_hz``: the user's starting poles (window removed), rad/s,
        (n_picks,) complex, positive imaginary part (`polymax.modal_to_pole` of
        frequencies and damping ratios); treated as ``select_hz``'s picks.

    Returns
    -------
    Identification

    Raises
    ------
    manual.PickError
        A pick out of the band, one no pole of a column reaches, two that pick the same
        pole, or a given pole's damping out of ``0 < zeta < ZETA_MAX``.
    """
    return _identify(frequency_hz, H, variance, coherence, n_averages, band_hz,
                     max_order, min_order, exp_window_tau_s, lower_residual,
                     upper_residual, select_hz, poles_rad_s)


def _identify(frequency_hz, H, variance, coherence, n_averages, band_hz, max_order,
              min_order, exp_window_tau_s, lower_residual, upper_residual,
              select_hz=None, poles_rad_s=None):
    f_all = np.asarray(frequency_hz, dtype=float)
    H, variance, coherence, n_averages = _frf_layout(H, variance, coherence, n_averages)
    if f_all.ndim != 1 or f_all.size != H.shape[2]:
        raise ValueError(f"frequency_hz {f_all.shape} does not match H {H.shape}")
    if band_hz is None:
        band_hz = (float(f_all[f_all > 0][0]), float(f_all[-1]))
    f1, f2 = (float(v) for v in band_hz)
    if not 0 <= f1 < f2:
        raise ValueError(f"band_hz={band_hz!r} must satisfy 0 <= f1 < f2 (Hz)")
    lines = (f_all >= f1) & (f_all <= f2) & (f_all > 0)
    if lines.sum() < 8:
        raise ValueError(f"band {band_hz!r} Hz holds {int(lines.sum())} lines; need >= 8")
    if exp_window_tau_s is not None and not exp_window_tau_s > 0:
        raise ValueError(f"{exp_window_tau_s=} s must be > 0")
    if select_hz is not None and poles_rad_s is not None:
        raise ValueError("give select_hz or poles_rad_s, not both")
    # the model is fitted over the band widened by GUARD_RATIO either side where the data
    # reach (`guard_band`); only modes of the band itself are reported
    report = (f1, f2)
    f1, f2 = guard_band(f_all, report)
    lines = (f_all >= f1) & (f_all <= f2) & (f_all > 0)
    f = f_all[lines]
    Hb = H[:, :, lines]
    n_out, n_ref, _ = Hb.shape
    V, weighting = line_variance(H, lines, variance, coherence, n_averages)
    W = None if V is None else weights_from_variance(np.mean(V, axis=1))
    # 2-5: poles over orders, window, stabilization, selection
    est = plscf(f, Hb, W, max_order=max_order, min_order=min_order)
    lam_all = _window_removed(est.pole_rad_s, exp_window_tau_s)
    stab = classify(est.order, lam_all, est.participation)
    sel = select_poles(est.order, lam_all, est.participation, band_hz=(f1, f2),
                       orders=est.orders)
    # 6: maximum-likelihood refinement against the complete (background) model, on every
    # q-th line (`variance.fit_line_step`: the window's correlated lines carry no more)
    df = float(f[1] - f[0])
    q = fit_line_step(1.0 / df, exp_window_tau_s)
    picks = None                    # the user's pick replaces steps 5-7 (`manual`)
    if select_hz is not None or poles_rad_s is not None:
        from .manual import given_poles, pick_poles
        picks = (pick_poles(select_hz, est.order, lam_all, stab.code, report, df)
                 if poles_rad_s is None else given_poles(poles_rad_s, report))
    if picks is None:
        # 5b: the same in sub-bands of a wide band (candidates the full band's orders miss)
        starts = _with_subband_candidates(sel.pole_rad_s, f, Hb, W, (f1, f2), max_order,
                                          exp_window_tau_s)
    if V is None:
        V = np.full(Hb.shape, _unit_noise_variance(
            f[::q], Hb[..., ::q], sel.pole_rad_s if picks is None else picks.pole_rad_s,
            lam_all, est.order, max_order, (f1, f2),
            df, exp_window_tau_s, lower_residual, upper_residual))
    fit = fit_problem(f[::q], Hb[..., ::q], None if V is None else V[..., ::q],
                      exp_window_tau_s=exp_window_tau_s, lower_residual=lower_residual,
                      upper_residual=upper_residual)
    corr = window_noise_correlation(1.0 / (q * df), exp_window_tau_s)
    if picks is None:
        lam0 = _clean(starts, np.zeros((starts.size, 2)), (f1, f2))[0]
        lam, f_std, z_std, nuis = _build_model(fit, lam0, lam_all, est.order, max_order,
                                               (f1, f2), corr, df)
    else:
        from .manual import refine_picks
        picks, lam, f_std, z_std, nuis = refine_picks(fit, picks, lam_all, est.order,
                                                      max_order, (f1, f2), corr, df,
                                                      ML_ITERATIONS)
    # 7: the reported modes (`_reportable`), then LSFD. A rejected mode stays in the model
    # as a background pole: it is not reported, but the data still hold it, and the other
    # residues are fitted with it.
    order = np.argsort(np.abs(lam))
    lam, f_std, z_std = lam[order], f_std[order], z_std[order]
    if picks is not None:
        picks = picks.take(order)
    lsfd_kw = dict(exp_window_tau_s=exp_window_tau_s, lower_residual=lower_residual,
                   upper_residual=upper_residual)
    background = nuis
    if picks is None and lam.size:                       # the user's pick wins
        bad = ~_reportable(lam, f_std, report)
        if bad.any():
            background = np.concatenate([background, lam[bad]])
            lam, f_std, z_std = lam[~bad], f_std[~bad], z_std[~bad]
    shp = lsfd(f, Hb, lam, V, background_poles_rad_s=background, **lsfd_kw)
    sizes = _cluster_sizes(lam, sel)
    fn, zeta = pole_to_modal(lam)
    # cluster bookkeeping: a mode inherits the size of the selected cluster nearest to it
    pole_selected = np.full(lam_all.size, -1)
    for r, j in _cluster_matches(lam, sel):
        pole_selected[sel.pole_cluster == j] = r
    shown = (f >= report[0]) & (f <= report[1])
    ind, kind = mode_indicator(Hb[:, :, shown])
    fa, za = pole_to_modal(lam_all)
    settings = IdentificationSettings(band_hz=report, max_order=int(max_order),
                                      min_order=int(min_order),
                                      exp_window_tau_s=exp_window_tau_s, weighting=weighting,
                                      n_averages=None if n_averages is None
                                      else float(np.mean(n_averages)),
                                      lower_residual=lower_residual,
                                      upper_residual=upper_residual)
    return Identification(
        pole_order=est.order, pole_rad_s=lam_all, pole_frequency_hz=fa, pole_damping_ratio=za,
        pole_participation=est.participation, pole_stability=stab.code,
        pole_selected=pole_selected, frequency_hz=fn, damping_ratio=zeta,
        frequency_hz_std=f_std, damping_ratio_std=z_std, modal_pole_rad_s=lam,
        participation=shp.participation, shapes=shp.shapes, residues=shp.residues,
        lower_residual=shp.lower_residual, upper_residual=shp.upper_residual,
        mpc=np.array([mpc(shp.shapes[:, r]) for r in range(lam.size)]),
        mpd_deg=np.array([mpd_deg(shp.shapes[:, r]) for r in range(lam.size)]),
        complexity=np.array([complexity(shp.shapes[:, r]) for r in range(lam.size)]),
        cluster_size=sizes, indicator_frequency_hz=f[shown], mode_indicator=ind,
        indicator_kind=kind, settings=settings, background_pole_rad_s=background,
        background_residues=shp.background_residues,
        **({} if picks is None else dict(
            selection="manual", pick_hz=picks.frequency_hz, pick_pole_index=picks.pole_index,
            pick_pole_rad_s=picks.pole_rad_s, pick_refined=picks.refined)))
