"""One run of a test re-estimated from the model identified on the test's pooled FRF.

Bao & Mao (2016) repeat each test 4 times; the run-to-run scatter of the natural
frequencies and damping ratios is part of the result. Identifying every run from scratch
(`wideband.identify`: pLSCF over 60 orders, selection, model search, significance tests)
costs as much as the pooled FRF's identification each time, and, on a run's four times
larger noise, decides the model again: a weak mode or one of a close pair is then found in
some runs and not in others. The pooled FRF of all hits decides *which* modes the test
shows; each run then estimates *their* parameters from its own data:

1. **the same model**: the pooled identification's modes and its background poles
   (`Identification.background_pole_rad_s`), the residual terms, the exponential window;
2. **the run's own weights**: the variance of its H1 from its own coherence and number of
   averages (`variance.h1_variance`, smoothed as in `wideband.identify`);
3. **maximum likelihood from the pooled poles** (`refine.refine_poles`: Levenberg-Marquardt
   on the modes' natural frequencies and damping ratios, all residues, the background's
   included, refitted to the run's data; the background poles stay where the pooled FRF
   put them). The pooled estimate is within about one run standard deviation of the run's
   optimum, so a few iterations (RUN_ITERATIONS) converge: the run's noise moves its
   estimate, which is what the run-to-run standard deviation measures;
4. **a run that loses a mode**: a mode whose run estimate leaves the analysed band, reaches
   the damping bound of the refinement, or meets another mode (closer than MERGE_REL or
   than RESOLVE_SIGMAS combined standard deviations), is not found in that run, and stays
   in its model as a background pole (`Identification.reference_mode` maps the run's
   modes to the pooled ones);
5. **LSFD** (`lsfd.lsfd`) of the run: residues, shapes and indicators at every DOF.

The result is an `Identification` with the run's modes and an empty stabilization diagram
(the diagram is the pooled FRF's). `aggregate.combine_refined_runs` then gives mean and
standard deviation per mode of the reference.
"""

from __future__ import annotations

import numpy as np

from ..modal_metrics import complexity, mpc, mpd_deg
from .lsfd import lsfd
from .polymax import pole_to_modal
from .refine import fit_problem, laplace_variable, refine_poles, stacked_columns
from .selection import MERGE_REL, RESOLVE_SIGMAS, ZETA_MAX
from .variance import fit_line_step, window_noise_correlation
from .wideband import (Identification, IdentificationSettings, _frf_layout, line_variance,
                       mode_indicator)

__all__ = ["refine_run", "background_columns", "RUN_ITERATIONS"]

#: Levenberg-Marquardt evaluations of a run's refinement from the pooled poles
RUN_ITERATIONS = 12


def _line_step(f, tau) -> int:
    return fit_line_step(1.0 / float(f[1] - f[0]), tau)


def background_columns(reference) -> tuple:
    """The basis of the reference's background poles (`refine.stacked_columns`, window
    included) at its lines and at the lines of the refinement (every
    `variance.fit_line_step`-th): the same for every run of the test, so computed once and
    passed to `refine_run`."""
    st = reference.settings
    f = np.asarray(reference.indicator_frequency_hz)
    q = _line_step(f, st.exp_window_tau_s)
    s = laplace_variable(f, st.exp_window_tau_s)
    full = stacked_columns(s, reference.background_pole_rad_s)
    n = f.size
    fit = full.reshape(2, n, -1)[:, ::q].reshape(-1, full.shape[1])
    return full, fit


def refine_run(reference, frequency_hz, H, *, variance=None, coherence=None,
               n_averages=None, max_nfev: int = RUN_ITERATIONS, columns=None):
    """Re-estimate the modes of ``reference`` from one run's FRFs (module doc).

    Parameters
    ----------
    reference:
        `wideband.Identification` of the test's pooled FRF (its modes, background poles and
        settings: band, window, residual terms).
    frequency_hz:
        Spectral lines of the run, Hz, (n_lines,) (the reference's lines and more).
    H:
        The run's accelerance FRFs, (m/s^2)/N, (n_out, n_ref, n_lines) or (n_out, n_lines),
        the same outputs and references as the reference.
    variance, coherence, n_averages:
        The run's FRF variance, ((m/s^2)/N)^2, or its H1 coherence and number of averages
        (as `wideband.identify`: broadcastable to H as given); neither: unit weights.
    max_nfev:
        Bound on the refinement's evaluations of the cost.
    columns:
        `background_columns` of the reference, if already computed (None: computed here).

    The refinement uses every `variance.fit_line_step`-th line (the exponential window's
    correlated lines carry no more information); the LSFD every line.

    Returns
    -------
    wideband.Identification
        The run's modes (a subset of the reference's, same order), their maximum-likelihood
        standard deviations, residues and shapes; ``reference_mode`` the index of each in
        ``reference``; no stabilization data.
    """
    st = reference.settings
    f_all = np.asarray(frequency_hz, dtype=float)
    H, variance, coherence, n_averages = _frf_layout(H, variance, coherence, n_averages)
    if f_all.ndim != 1 or f_all.size != H.shape[2]:
        raise ValueError(f"frequency_hz {f_all.shape} does not match H {H.shape}")
    n_out, n_ref = reference.residues.shape[:2]
    if H.shape[:2] != (n_out, n_ref):
        raise ValueError(f"H has {H.shape[:2]} outputs x references, the reference model "
                         f"{(n_out, n_ref)}")
    f1, f2 = st.band_hz
    lines = (f_all >= f1) & (f_all <= f2) & (f_all > 0)
    f = f_all[lines]
    if f.size != reference.indicator_frequency_hz.size:
        raise ValueError(f"the run has {f.size} lines in the band {st.band_hz} Hz, the "
                         f"reference {reference.indicator_frequency_hz.size}")
    Hb = H[:, :, lines]
    tau = st.exp_window_tau_s
    V, weighting = line_variance(H, lines, variance, coherence, n_averages)
    lam0 = np.asarray(reference.modal_pole_rad_s, dtype=complex)
    background = np.asarray(reference.background_pole_rad_s, dtype=complex)
    if columns is None:
        columns = background_columns(reference)
    columns, fit_columns = columns
    if columns.shape != (2 * f.size, 2 * background.size):
        raise ValueError(f"columns {columns.shape} are not the reference's background basis")
    lsfd_kw = dict(exp_window_tau_s=tau, lower_residual=st.lower_residual,
                   upper_residual=st.upper_residual)
    if lam0.size:
        q = _line_step(f, tau)
        fit = fit_problem(f[::q], Hb[..., ::q], None if V is None else V[..., ::q],
                          exp_window_tau_s=tau, lower_residual=st.lower_residual,
                          upper_residual=st.upper_residual
                          ).with_background_columns(fit_columns)
        ref = refine_poles(fit, lam0, zeta_max=ZETA_MAX, max_nfev=max_nfev)
        lam = ref.pole_rad_s
        corr = window_noise_correlation(1.0 / (q * float(f[1] - f[0])), tau)
        f_std = ref.frequency_hz_std * np.sqrt(corr)
        z_std = ref.damping_ratio_std * np.sqrt(corr)
        fn, zeta = pole_to_modal(lam)
        keep = (fn >= f1) & (fn <= f2) & (zeta > 0) & (zeta < 0.99 * ZETA_MAX)
        # two modes that met (as `wideband._clean` judges it: closer than MERGE_REL, or than
        # RESOLVE_SIGMAS combined standard deviations) are one: the one that moved further
        # from its start is lost
        var = np.sum(ref.pole_std_rad_s ** 2, axis=1) * corr
        moved = np.abs(lam - lam0)
        for r in range(lam.size):
            for j in range(r + 1, lam.size):
                gap = abs(lam[r] - lam[j])
                if keep[r] and keep[j] and gap <= max(MERGE_REL * abs(lam[r]), RESOLVE_SIGMAS
                                                      * np.sqrt(var[r] + var[j])):
                    keep[j if moved[j] >= moved[r] else r] = False
        index = np.flatnonzero(keep)
        # a lost mode stays in the run's model as a background pole at its pooled value
        if not keep.all():
            background = np.concatenate([background, lam0[~keep]])
            columns = np.hstack([columns, stacked_columns(laplace_variable(f, tau),
                                                          lam0[~keep])])
        lam, f_std, z_std = lam[keep], f_std[keep], z_std[keep]
    else:
        lam = lam0
        f_std = z_std = np.zeros(0)
        index = np.zeros(0, int)
    shp = lsfd(f, Hb, lam, V, background_poles_rad_s=background, background_columns=columns,
               **lsfd_kw)
    fn, zeta = pole_to_modal(lam)
    ind, kind = mode_indicator(Hb)
    settings = IdentificationSettings(
        band_hz=(f1, f2), max_order=st.max_order, min_order=st.min_order,
        exp_window_tau_s=tau, weighting=weighting,
        n_averages=None if n_averages is None else float(np.mean(n_averages)),
        lower_residual=st.lower_residual, upper_residual=st.upper_residual,
        method=f"{st.method} (run, from the pooled model)")
    empty = np.zeros(0)
    return Identification(
        pole_order=np.zeros(0, int), pole_rad_s=np.zeros(0, complex), pole_frequency_hz=empty,
        pole_damping_ratio=empty, pole_participation=np.zeros((0, n_ref), complex),
        pole_stability=np.zeros(0, int), pole_selected=np.zeros(0, int),
        frequency_hz=fn, damping_ratio=zeta, frequency_hz_std=f_std, damping_ratio_std=z_std,
        modal_pole_rad_s=lam, participation=shp.participation, shapes=shp.shapes,
        residues=shp.residues, lower_residual=shp.lower_residual,
        upper_residual=shp.upper_residual,
        mpc=np.array([mpc(shp.shapes[:, r]) for r in range(lam.size)]),
        mpd_deg=np.array([mpd_deg(shp.shapes[:, r]) for r in range(lam.size)]),
        complexity=np.array([complexity(shp.shapes[:, r]) for r in range(lam.size)]),
        cluster_size=np.asarray(reference.cluster_size)[index],
        indicator_frequency_hz=f, mode_indicator=ind, indicator_kind=kind,
        settings=settings, background_pole_rad_s=background, reference_mode=index,
        selection=reference.selection,
        background_residues=shp.background_residues)
