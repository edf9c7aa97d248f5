"""Random error of an H1 estimate, from its coherence and the number of averages.

For ``n`` averages and ordinary coherence ``g2`` the normalised random error of the
magnitude of H1 is (Bendat & Piersol, *Random Data*, 4th ed., 2010, eq. (9.90) and
Table 9.6)::

    eps[|H1|] = sqrt(1 - g2) / (sqrt(g2) sqrt(2 n)),      var|H1| = eps^2 |H1|^2,

and the phase has the same standard deviation in radians, so the complex estimate
scatters around H by

    var(H1) = E|H1_hat - H|^2 = (1 - g2) / (n g2) |H1|^2               (total, both parts).

`h1_variance` returns the latter. A noise-free FRF has ``g2 = 1`` and no random error; a
relative floor ``rel_floor`` keeps the weights ``1 / sqrt(var)`` finite there (the floor
then weights every line by ``1/|H|``, a logarithmic least squares).
"""

from __future__ import annotations

import numpy as np

__all__ = ["h1_variance", "smoothed_variance", "weights_from_variance",
           "window_noise_correlation", "fit_line_step", "REL_FLOOR"]

#: smallest relative standard deviation of an FRF line the weights believe (1e-4 = 0.01 %:
#: about what 24-bit data averaged over 80 hits could ever claim)
REL_FLOOR = 1e-4


def h1_variance(H, coherence, n_averages, rel_floor: float = REL_FLOOR) -> np.ndarray:
    """Variance ``(1 - g2) / (n g2) |H|^2`` of each line of H1, (unit of H)^2.

    Parameters
    ----------
    H:
        H1 estimate, any shape, complex (e.g. (m/s^2)/N).
    coherence:
        Ordinary coherence ``g2`` in [0, 1], same shape as H (broadcastable).
    n_averages:
        Number of averages (hits) of the estimate, >= 1; an array broadcastable to H
        for estimates with different counts.
    rel_floor:
        Lower bound of the relative standard deviation, so that ``g2 = 1`` gives a finite
        weight.

    Returns
    -------
    numpy.ndarray
        Variance, same shape as H, (unit of H)^2. Lines with ``g2 = 0`` get ``inf``.

    Examples
    --------
    Coherence 0.99 over 20 averages: the relative standard deviation of H1 is 2.2 %.

    >>> v = h1_variance(np.array([1.0 + 0j]), np.array([0.99]), 20)
    >>> print(f"{float(np.sqrt(v[0])):.4f}")
    0.0225
    """
    H = np.asarray(H)
    g2 = np.clip(np.asarray(coherence, dtype=float), 0.0, 1.0)
    n = np.asarray(n_averages, dtype=float)
    if np.any(n < 1):
        raise ValueError(f"n_averages must be >= 1, got {n_averages!r}")
    if not rel_floor >= 0:
        raise ValueError(f"{rel_floor=} must be >= 0")
    mag2 = np.abs(H) ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        rel2 = np.where(g2 > 0, (1.0 - g2) / (n * g2), np.inf)
    return np.maximum(rel2, rel_floor ** 2) * mag2


def weights_from_variance(variance, rel_floor_of=None, rel_floor: float = REL_FLOOR):
    """Least-squares weights ``1 / sqrt(variance)`` (1 / unit of H), 0 where infinite.

    ``rel_floor_of`` (the FRF itself) bounds the standard deviation from below by
    ``rel_floor |H|`` (and by a tiny absolute value where ``|H| = 0``).
    """
    v = np.asarray(variance, dtype=float)
    if np.any(v < 0) or np.any(np.isnan(v)):
        raise ValueError("variance must be >= 0 and not NaN")
    if rel_floor_of is not None:
        mag2 = np.abs(np.asarray(rel_floor_of)) ** 2
        v = np.maximum(v, rel_floor ** 2 * mag2)
    tiny = np.finfo(float).tiny
    pos = v[np.isfinite(v) & (v > 0)]
    v = np.maximum(v, (pos.min() if pos.size else 1.0) * 1e-12 + tiny)
    with np.errstate(divide="ignore"):
        return np.where(np.isfinite(v), 1.0 / np.sqrt(v), 0.0)


def smoothed_variance(variance, H, n_lines: int = 5) -> np.ndarray:
    """Running median over ``n_lines`` lines of the relative variance ``var / |H|^2``, times
    ``|H|^2``.

    The coherence of an average of ``n`` hits is itself an estimate: near ``g2 = 1`` its
    relative scatter is about ``1 / sqrt(n)`` line to line, so a single line can claim a
    far smaller variance than its neighbours and, weighted by it, pass for a mode. The
    noise-to-signal ratio of an FRF changes over a mode's bandwidth, not from one line to
    the next, so its running median keeps the level and drops the chance outliers. Works
    on the last axis; ``n_lines`` odd (an even value is raised by one); 1 returns a copy.
    """
    v = np.asarray(variance, dtype=float)
    n = int(n_lines)
    if n < 1:
        raise ValueError(f"{n_lines=} must be >= 1")
    if n == 1:
        return v.copy()
    n += (n + 1) % 2
    mag2 = np.abs(np.asarray(H)) ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(mag2 > 0, v / np.where(mag2 > 0, mag2, 1.0), np.inf)
    h = n // 2
    pad = np.pad(rel, [(0, 0)] * (rel.ndim - 1) + [(h, h)], mode="edge")
    win = np.lib.stride_tricks.sliding_window_view(pad, n, axis=-1)
    return np.median(win, axis=-1) * mag2


def window_noise_correlation(record_s: float, exp_window_tau_s: float | None) -> float:
    """How many spectral lines the noise of an exponentially windowed record spans.

    White noise ``n(t)`` recorded over ``T`` and multiplied by ``w(t) = exp(-t/tau)`` has
    the spectrum ``N_w(f) = int w n exp(-i 2 pi f t) dt``, whose lines ``df = 1/T`` apart
    correlate as ``rho(d) = int w^2 exp(-i 2 pi d t / T) dt / int w^2 dt``. By Poisson's
    summation their sum is::

        c = sum_d rho(d) = T (w(0)^2 + w(T)^2) / (2 int_0^T w^2 dt) = (T/tau) coth(T/tau),

    1 without a window (independent lines), ``T/tau`` for a strong window. A statistic
    summed over a feature wider than ``c`` lines has ``c`` times the variance that
    independent lines would give: an FRF through the window carries ``N / c`` independent
    values, not ``N``. (With T = 2 s and tau = 0.5 s: c = 4.0; lag-one correlation
    ``1 / (1 + i pi df tau)``, 0.79 in magnitude.)
    """
    if not record_s > 0:
        raise ValueError(f"{record_s=} s must be > 0")
    if exp_window_tau_s is None:
        return 1.0
    if not exp_window_tau_s > 0:
        raise ValueError(f"{exp_window_tau_s=} s must be > 0")
    x = float(record_s) / float(exp_window_tau_s)
    return float(x / np.tanh(x))


def fit_line_step(record_s: float, exp_window_tau_s: float | None) -> int:
    """Every how many spectral lines a least-squares fit of an exponentially windowed FRF
    keeps its information: ``floor(c / 2)`` with ``c`` the lines one noise value spans
    (`window_noise_correlation`), at least 1.

    The window multiplies the record by ``exp(-t / tau)``: its spectrum is smoothed over
    about ``c`` lines (``1 / (pi tau)`` Hz), noise and structural response alike (every
    pole's decay rate grows by ``1 / tau``, so no windowed resonance is narrower than
    ``1 / (pi tau)`` Hz either). Lines ``q`` apart with ``q <= c / 2`` are still
    correlated (their own ``c`` is ``(T / (q tau)) coth(T / (q tau)) ~ c / q >= 2``) and
    sample every windowed feature at least twice per width: keeping every ``q``-th line
    keeps the information. Checked by simulation (tests, docs/identification.md): with
    T = 2 s, tau = 0.5 s (c = 4, q = 2) the scatter of maximum-likelihood frequencies and
    damping ratios over 60 noise draws is the same with every line and with every second,
    while the fit costs half. Without a window (c = 1) every line is kept.
    """
    return max(1, int(window_noise_correlation(record_s, exp_window_tau_s) // 2))
