"""Peak picking with local modal refinement of natural frequency and damping.

The FRFs of the virtual test have coarse lines (df = 0.5 Hz) and light damping (a 1 % mode
at 80 Hz is three lines wide at -3 dB), and some modes overlap (896/912/937 Hz). Reading a
mode off the highest line is therefore not enough. `pick_peaks`:

1. builds a mode indicator from all channels and finds its peaks with
   `find_peaks_prominence` (the definition of `scipy.signal.find_peaks`) on its dB value
   with a prominence criterion. The default
   indicator is the quadrature sum ``sum_c |Im H_c(f)|`` (quadrature peak picking, Ewins
   2000, sec. 4.3): for lightly damped real modes the imaginary part of an accelerance is
   the resonant part alone (the other modes add a nearly real background), and its peak
   is sqrt(3) times narrower than the magnitude's, so two modes 16 Hz apart at 900 Hz with
   zeta = 0.008 (half-power bands of 14 Hz) still give two peaks where ``|H|`` shows one.
   ``indicator="magnitude"`` uses ``sqrt(sum_c |H_c|^2)`` instead. Levels more than
   ``dynamic_range_db`` below the indicator's maximum are clipped, so noise around the
   zero crossings of ``Im H`` does not make prominent dB peaks;
2. keeps the peaks inside ``[f_min_hz, f_max_hz]`` whose coherence (the channel coherences at
   the peak line, weighted by ``|H_c|^2``) reaches ``min_coherence`` and which are in phase
   resonance: at a resonance the accelerance is in quadrature with the force (Ewins 2000,
   sec. 2.6), so ``sum_c |Im H_c| / sum_c |H_c| >= min_quadrature`` at the peak line. Noise
   ripples off resonance fail this test, whatever their prominence in dB;
3. estimates the damping by the half-power (-3 dB) bandwidth of the magnitude
   ``sqrt(sum_c |H_c|^2)``, crossings
   interpolated linearly between lines (Ewins, *Modal Testing*, 2nd ed., 2000, sec. 4.3.2):
   ``zeta = (f2 - f1) / (2 f_peak)``; one missing crossing (a neighbour in the way) uses
   the other side twice, none gives NaN;
4. refines frequency and damping by a least-squares fit over the lines around the peak of
   the accelerance of complex modes plus residual terms, common poles for all channels::

       H_c(s) = sum_r [ R_cr s^2 / (s - lam_r) + conj(R_cr) s^2 / (s - conj(lam_r)) ]
                + a_c + b_c u + c_c u^2,   u = (w - w_m) / w_m,   s = i w,
       lam_r = -zeta_r w_r + i w_r sqrt(1 - zeta_r^2)

   (Ewins 2000, sec. 4.4-4.5; the residual terms stand for the out-of-band modes). Peaks
   whose fitting bands overlap are fitted together, so closely spaced modes do not bias each
   other. The residues and residuals enter linearly and are solved for at each trial pole
   (variable projection, Golub & Pereyra 1973); only ``(f_r, zeta_r)`` are iterated
   (`scipy.optimize.least_squares`);
5. if the records went through an exponential window of time constant ``exp_window_tau_s``
   (on force and response), removes the damping it added from both estimates
   (`hammerlab.frf.windows.correct_exponential_damping`).

`summarise_runs` groups the peaks of repeated runs (Bao & Mao 2016 average four runs per
test) and gives mean and standard deviation per mode.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import invalid
from ..poleres import accelerance_columns
from ..frf.windows import correct_exponential_damping
from .prominence import find_peaks_prominence

__all__ = [
    "Peak",
    "ModeSummary",
    "mode_indicator",
    "quadrature_indicator",
    "half_power_damping",
    "fit_modes",
    "peak_candidates",
    "pick_peaks",
    "summarise_runs",
]

_ZETA_BOUNDS = (1e-5, 0.3)
_ZETA_FALLBACK = 0.01


@dataclass(frozen=True)
class Peak:
    """One picked and refined mode.

    Attributes
    ----------
    frequency_hz:
        Natural frequency from the local modal fit, Hz (corrected for the exponential
        window if one was given).
    damping_ratio:
        Viscous damping ratio from the local modal fit (window-corrected likewise).
    damping_ratio_half_power:
        Damping ratio from the -3 dB bandwidth of the mode indicator (window-corrected);
        NaN if neither crossing could be found.
    magnitude:
        ``sqrt(sum_c |H_c|^2)`` at the peak line, in the unit of H (e.g. (m/s^2)/N).
    coherence:
        ``|H_c|^2``-weighted channel coherence at the peak line (NaN if none was given).
    line_index:
        Index of the peak line in the frequency axis given.
    prominence_db:
        Prominence of the peak of ``20 log10`` of the picking indicator, dB.
    """

    frequency_hz: float
    damping_ratio: float
    damping_ratio_half_power: float
    magnitude: float
    coherence: float
    line_index: int
    prominence_db: float


@dataclass(frozen=True)
class ModeSummary:
    """Statistics of one mode over repeated runs (sample std, ddof = 1; NaN for one run)."""

    frequency_hz_mean: float
    frequency_hz_std: float
    damping_ratio_mean: float
    damping_ratio_std: float
    damping_ratio_half_power_mean: float
    n_runs: int


def _as_channels(H) -> np.ndarray:
    H = np.asarray(H)
    if H.ndim == 1:
        H = H[np.newaxis, :]
    if H.ndim != 2:
        raise invalid(f"H must be (lines,) or (channels, lines), got shape {H.shape}")
    return H


def mode_indicator(H) -> np.ndarray:
    """``sqrt(sum_c |H_c|^2)`` over channels, shape (lines,), unit of H."""
    H = _as_channels(H)
    return np.sqrt(np.sum(np.abs(H) ** 2, axis=0))


def quadrature_indicator(H) -> np.ndarray:
    """``sum_c |Im H_c|`` over channels, shape (lines,), unit of H."""
    return np.sum(np.abs(_as_channels(H).imag), axis=0)


def _parabolic_peak(frequency_hz, level_db, k) -> float:
    """Vertex of the parabola through three lines of the dB curve, Hz."""
    if k <= 0 or k >= len(level_db) - 1:
        return float(frequency_hz[k])
    a, b, c = level_db[k - 1], level_db[k], level_db[k + 1]
    den = a - 2 * b + c
    shift = 0.0 if den == 0 else 0.5 * (a - c) / den
    df = frequency_hz[k + 1] - frequency_hz[k]
    return float(frequency_hz[k] + np.clip(shift, -0.5, 0.5) * df)


def _crossing(frequency_hz, magnitude, k, level, step) -> float | None:
    """Frequency where ``magnitude`` first falls below ``level`` walking from line k by step.

    Stops (None) at the band edge or when the curve climbs above the peak level (a higher
    neighbouring peak) before crossing; small ripples on the way down are walked over.
    """
    j = k
    while 0 <= j + step < len(magnitude):
        nxt = j + step
        if magnitude[nxt] < level:
            m0, m1 = magnitude[j], magnitude[nxt]
            x = (m0 - level) / (m0 - m1)
            return float(frequency_hz[j] + x * (frequency_hz[nxt] - frequency_hz[j]))
        if magnitude[nxt] > magnitude[k]:
            return None
        j = nxt
    return None


def half_power_damping(frequency_hz, magnitude, line_index: int) -> float:
    """Half-power damping ratio ``(f2 - f1) / (2 f_peak)`` of the peak at ``line_index``.

    ``f1, f2`` are the -3 dB (``|H_peak|/sqrt(2)``) crossings, interpolated linearly between
    lines; ``f_peak`` is the line frequency. With one crossing only, the band is taken
    symmetric; with none, NaN.
    """
    frequency_hz = np.asarray(frequency_hz, dtype=float)
    magnitude = np.asarray(magnitude, dtype=float)
    k = int(line_index)
    level = magnitude[k] / np.sqrt(2.0)
    f_peak = frequency_hz[k]
    lo = _crossing(frequency_hz, magnitude, k, level, -1)
    hi = _crossing(frequency_hz, magnitude, k, level, +1)
    if lo is not None and hi is not None:
        width = hi - lo
    elif lo is not None:
        width = 2 * (f_peak - lo)
    elif hi is not None:
        width = 2 * (hi - f_peak)
    else:
        return float("nan")
    return float(width / (2 * f_peak))


def _basis(omega, fn_hz, zeta, omega_mid):
    """Real least-squares matrix (2 lines, unknowns) of the modal + residual model."""
    w_r = 2 * np.pi * np.asarray(fn_hz, float)
    z_r = np.asarray(zeta, float)
    lam = -z_r * w_r + 1j * w_r * np.sqrt(1 - z_r ** 2)
    cols = list(accelerance_columns(1j * omega, lam).T)     # Re R, Im R per mode
    u = (omega - omega_mid) / omega_mid
    one = np.ones_like(omega)
    # complex constant + slope + curvature residual: the curvature takes up the skirts of
    # heavily damped neighbours (servo and mount modes, zeta 0.05-0.3), which bias a
    # constant + slope fit (docs/virtual-test.md)
    cols += [one, 1j * one, u, 1j * u, u * u, 1j * u * u]
    B = np.stack(cols, axis=1)
    return np.vstack([B.real, B.imag])


def fit_modes(frequency_hz, H, lines, initial_frequency_hz, initial_damping_ratio,
              max_shift_hz=None, return_residual: bool = False):
    """Least-squares fit of modes with common poles over ``lines`` of all channels of H.

    Parameters
    ----------
    frequency_hz:
        Spectral lines, Hz.
    H:
        Accelerance FRFs, (channels, lines) or (lines,), complex.
    lines:
        Index array or slice of the lines to fit.
    initial_frequency_hz, initial_damping_ratio:
        Starting values, one per mode (Hz, 1).
    max_shift_hz:
        Bound on how far each frequency may move from its start, Hz (default: half the
        fitted band).

    Returns
    -------
    (frequency_hz, damping_ratio) : arrays, one value per mode; with ``return_residual``
    also the relative rms misfit ``||fit - H|| / ||H||`` and the misfit magnitude per line
    (summed over channels).

    See the module docstring for the model (variable projection over the poles).
    """
    f = np.asarray(frequency_hz, dtype=float)[lines]
    D = _as_channels(H)[:, lines]
    f0 = np.atleast_1d(np.asarray(initial_frequency_hz, dtype=float))
    z0 = np.clip(np.atleast_1d(np.asarray(initial_damping_ratio, dtype=float)),
                 *_ZETA_BOUNDS)
    if f.size < 2 * f0.size + 6:
        raise invalid(f"{f.size} lines are too few to fit {f0.size} mode(s)")
    omega = 2 * np.pi * f
    omega_mid = 0.5 * (omega[0] + omega[-1])
    data = np.vstack([D.real.T, D.imag.T])  # (2 L, channels)
    scale = np.max(np.abs(data))
    data = data / (scale if scale > 0 else 1.0)
    if max_shift_hz is None:
        max_shift_hz = 0.5 * (f[-1] - f[0])
    df = f[1] - f[0]

    def unpack(x):
        return f0 + x[0::2] * df, z0 * np.exp(x[1::2])

    def residual(x):
        fn, z = unpack(x)
        M = _basis(omega, fn, z, omega_mid)
        coef, *_ = np.linalg.lstsq(M, data, rcond=None)
        return (M @ coef - data).ravel()

    n = f0.size
    x0 = np.zeros(2 * n)
    lower = np.empty(2 * n)
    upper = np.empty(2 * n)
    lower[0::2], upper[0::2] = -max_shift_hz / df, max_shift_hz / df
    lower[1::2] = np.log(_ZETA_BOUNDS[0] / z0)
    upper[1::2] = np.log(_ZETA_BOUNDS[1] / z0)
    from scipy.optimize import least_squares
    result = least_squares(residual, x0, bounds=(lower, upper), x_scale=1.0,
                           xtol=1e-12, ftol=1e-12, gtol=1e-12)
    if not return_residual:
        return unpack(result.x)
    res = result.fun.reshape(2 * f.size, -1)
    per_line = np.sqrt(res[:f.size] ** 2 + res[f.size:] ** 2).sum(axis=1)
    rel = float(np.linalg.norm(result.fun) / max(np.linalg.norm(data), 1e-300))
    fn, z = unpack(result.x)
    return fn, z, rel, per_line


#: a group fit whose relative misfit exceeds this gets one more mode where the misfit is
#: largest (a mode hidden in the skirt of a stronger one, which the picker could not see)
ADD_MODE_MISFIT = 0.02
#: ... and keeps it only if the misfit falls by at least this factor
ADD_MODE_GAIN = 2.0
MAX_ADDED_MODES = 2


def fit_modes_adding(frequency_hz, H, lo: int, hi: int, f_start, z_start, max_shift_hz):
    """`fit_modes` over lines lo..hi, adding up to MAX_ADDED_MODES modes where the misfit
    says a mode is missing. Returns (frequency_hz, damping_ratio, n_added)."""
    f = np.asarray(frequency_hz, dtype=float)
    lines = slice(lo, hi + 1)
    f0 = list(f_start)
    z0 = list(z_start)
    fn, z, rel, per_line = fit_modes(f, H, lines, f0, z0, max_shift_hz=max_shift_hz,
                                     return_residual=True)
    added = 0
    df = f[1] - f[0]
    while added < MAX_ADDED_MODES and rel > ADD_MODE_MISFIT:
        band = f[lines]
        mask = np.ones(band.size, bool)
        for fr in fn:
            mask &= np.abs(band - fr) > 3 * df
        mask[:3] = mask[-3:] = False
        if not mask.any():
            break
        k = int(np.argmax(np.where(mask, per_line, -np.inf)))
        n_lines = hi - lo + 1
        if n_lines < 2 * (len(fn) + 1) + 6:
            break
        try_f = list(fn) + [float(band[k])]
        try_z = list(z) + [float(np.median(z))]
        fn2, z2, rel2, pl2 = fit_modes(f, H, lines, try_f, try_z, max_shift_hz=max_shift_hz,
                                       return_residual=True)
        new_ok = (band[0] < fn2[-1] < band[-1]) and (_ZETA_BOUNDS[0] * 1.01 < z2[-1]
                                                      < _ZETA_BOUNDS[1] * 0.99)
        if not (new_ok and rel2 * ADD_MODE_GAIN <= rel):
            break
        fn, z, rel, per_line = fn2, z2, rel2, pl2
        added += 1
    return np.asarray(fn), np.asarray(z), added


def _peak_coherence(H, coherence, k) -> float:
    if coherence is None:
        return float("nan")
    coh = _as_channels(np.asarray(coherence, dtype=float))[:, k]
    w = np.abs(_as_channels(H)[:, k]) ** 2
    return float(np.sum(w * coh) / np.sum(w)) if np.sum(w) > 0 else float(np.mean(coh))


def peak_candidates(frequency_hz, H, coherence, *, f_min_hz: float, f_max_hz: float,
                    prominence_db: float = 3.0, min_coherence: float = 0.9,
                    indicator: str = "quadrature", dynamic_range_db: float = 60.0,
                    min_quadrature: float = 0.5) -> list[dict]:
    """Steps 1-3 of `pick_peaks` (module docstring) without the modal fit: the indicator's
    prominent peaks in the band that pass the coherence and phase-resonance tests, each
    as ``{"k": line, "f_start": parabolic peak Hz, "prom": dB, "coh": coherence,
    "zeta_hp": half-power damping}`` (arguments as `pick_peaks`; validated there)."""
    f = np.asarray(frequency_hz, dtype=float)
    Hc = _as_channels(H)
    mif = mode_indicator(Hc)
    picking = quadrature_indicator(Hc) if indicator == "quadrature" else mif
    top = np.max(picking)
    if not top > 0:
        return []
    level_db = 20 * np.log10(np.maximum(picking, top * 10 ** (-dynamic_range_db / 20)))
    idx, prominences = find_peaks_prominence(level_db, prominence_db)
    out = []
    for k, prom in zip(idx, prominences):
        if not (f_min_hz <= f[k] <= f_max_hz):
            continue
        coh = _peak_coherence(Hc, coherence, k)
        if coherence is not None and not coh >= min_coherence:
            continue
        absH = np.abs(Hc[:, k])
        if np.sum(np.abs(Hc[:, k].imag)) < min_quadrature * np.sum(absH):
            continue
        out.append(dict(k=int(k), prom=float(prom), coh=coh,
                        zeta_hp=half_power_damping(f, mif, k),
                        f_start=_parabolic_peak(f, level_db, k)))
    return out


def pick_peaks(frequency_hz, H, coherence, *, f_min_hz: float, f_max_hz: float,
               prominence_db: float = 3.0, min_coherence: float = 0.9,
               exp_window_tau_s: float | None = None, indicator: str = "quadrature",
               dynamic_range_db: float = 60.0, min_quadrature: float = 0.5,
               min_fit_lines: int = 5,
               fit_width_factor: float = 3.0) -> list[Peak]:
    """Pick the modes of accelerance FRFs and refine their frequency and damping.

    Parameters
    ----------
    frequency_hz:
        Spectral lines, Hz, equally spaced.
    H:
        Accelerance FRFs, (m/s^2)/N, (lines,) or (channels, lines), complex.
    coherence:
        Coherence of each channel, same shape as H, or None (no coherence criterion).
    f_min_hz, f_max_hz:
        Band in which peaks are kept, Hz.
    prominence_db:
        Minimum prominence of a peak of the indicator in dB (`find_peaks_prominence`).
    min_coherence:
        Minimum (``|H_c|^2``-weighted) coherence at the peak line.
    exp_window_tau_s:
        Time constant of the exponential window the FRFs went through, s; the damping it
        added is removed from both damping estimates and from the frequency.
    indicator:
        ``"quadrature"`` (``sum_c |Im H_c|``, default) or ``"magnitude"``
        (``sqrt(sum_c |H_c|^2)``): the function whose peaks are picked.
    dynamic_range_db:
        The indicator is clipped this many dB below its maximum before picking.
    min_quadrature:
        Minimum ``sum_c |Im H_c| / sum_c |H_c|`` at the peak line (1 = pure quadrature);
        0 switches the phase-resonance test off.
    min_fit_lines:
        Fewest lines on each side of a peak used by the modal fit.
    fit_width_factor:
        Half-width of the fitting band in half-power half-bandwidths (``zeta f``).

    Returns
    -------
    list of Peak, in increasing frequency.

    Notes
    -----
    Algorithm and references in the module docstring.
    """
    f = np.asarray(frequency_hz, dtype=float)
    Hc = _as_channels(H)
    if Hc.shape[1] != f.size:
        raise invalid(f"H has {Hc.shape[1]} lines, frequency_hz has {f.size}")
    if coherence is not None and _as_channels(np.asarray(coherence)).shape != Hc.shape:
        raise invalid(f"coherence shape {np.shape(coherence)} differs from H {Hc.shape}")
    if not f_max_hz > f_min_hz:
        raise invalid(f"need f_min_hz < f_max_hz (got {f_min_hz=}, {f_max_hz=})")
    if f.size < 3:
        raise invalid(f"need at least 3 lines, got {f.size}")
    if indicator not in ("quadrature", "magnitude"):
        raise invalid(f"indicator must be 'quadrature' or 'magnitude', got {indicator!r}")
    df = f[1] - f[0]

    mif = mode_indicator(Hc)
    picked = []
    for c in peak_candidates(f, Hc, coherence, f_min_hz=f_min_hz, f_max_hz=f_max_hz,
                             prominence_db=prominence_db, min_coherence=min_coherence,
                             indicator=indicator, dynamic_range_db=dynamic_range_db,
                             min_quadrature=min_quadrature):
        k, f_start, zeta_hp = c["k"], c["f_start"], c["zeta_hp"]
        z_start = zeta_hp if np.isfinite(zeta_hp) and zeta_hp > 0 else _ZETA_FALLBACK
        half = max(int(min_fit_lines), int(np.ceil(fit_width_factor * z_start * f_start / df)))
        lo, hi = max(k - half, 0), min(k + half, f.size - 1)
        picked.append(dict(c, z_start=z_start, lo=lo, hi=hi))

    # peaks whose fitting bands overlap are fitted together
    groups: list[list[dict]] = []
    for p in picked:
        if groups and p["lo"] <= groups[-1][-1]["hi"]:
            groups[-1].append(p)
        else:
            groups.append([p])

    peaks = []
    for group in groups:
        lo = min(p["lo"] for p in group)
        hi = max(p["hi"] for p in group)
        fn, zeta, n_added = fit_modes_adding(
            f, Hc, lo, hi, [p["f_start"] for p in group], [p["z_start"] for p in group],
            max_shift_hz=max((p["hi"] - p["lo"]) * df / 2 for p in group))
        n_picked = len(group)
        for i in range(n_added):
            # a mode the fit found in the skirt of a picked one: reported like a picked
            # peak at its nearest line (prominence NaN: it made no peak of its own)
            k_new = int(np.clip(np.round((fn[n_picked + i] - f[0]) / df), 0, f.size - 1))
            coh_new = _peak_coherence(Hc, coherence, k_new)
            if coherence is not None and not coh_new >= min_coherence:
                continue
            group = group + [dict(k=k_new, prom=float("nan"), coh=coh_new,
                                  zeta_hp=float("nan"), index=n_picked + i)]
        for j, p in enumerate(group):
            fn_r, z_r = fn[p.get("index", j)], zeta[p.get("index", j)]
            z_hp = p["zeta_hp"]
            if exp_window_tau_s is not None:
                if np.isfinite(z_hp):
                    z_hp = correct_exponential_damping(fn_r, z_hp, exp_window_tau_s)[1]
                fn_r, z_r = correct_exponential_damping(fn_r, z_r, exp_window_tau_s)
            peaks.append(Peak(frequency_hz=float(fn_r), damping_ratio=float(z_r),
                              damping_ratio_half_power=float(z_hp),
                              magnitude=float(mif[p["k"]]), coherence=p["coh"],
                              line_index=p["k"], prominence_db=p["prom"]))
    peaks.sort(key=lambda pk: pk.frequency_hz)
    return peaks


def summarise_runs(list_of_peak_lists, tol_hz: float) -> list[ModeSummary]:
    """Group the peaks of repeated runs by frequency and average each group.

    All peaks are sorted by frequency; a new group starts where the gap to the previous
    peak exceeds ``tol_hz``. A run with several peaks in one group contributes the one
    nearest the group median only. Standard deviations are sample ones (ddof = 1), NaN when
    the mode appeared in one run.

    Parameters
    ----------
    list_of_peak_lists:
        One list of `Peak` per run.
    tol_hz:
        Largest frequency gap, Hz, within one mode.

    Returns
    -------
    list of ModeSummary, in increasing frequency.
    """
    if not np.isfinite(tol_hz) or tol_hz <= 0:
        raise invalid(f"{tol_hz=} Hz must be > 0")
    tagged = sorted(((p.frequency_hz, run, p) for run, peaks in enumerate(list_of_peak_lists)
                     for p in peaks), key=lambda item: item[0])
    groups: list[list[tuple]] = []
    for item in tagged:
        if groups and item[0] - groups[-1][-1][0] <= tol_hz:
            groups[-1].append(item)
        else:
            groups.append([item])

    out = []
    for group in groups:
        median = float(np.median([g[0] for g in group]))
        best: dict[int, Peak] = {}
        for freq, run, p in group:
            if run not in best or abs(freq - median) < abs(best[run].frequency_hz - median):
                best[run] = p
        chosen = list(best.values())
        fr = np.array([p.frequency_hz for p in chosen])
        zr = np.array([p.damping_ratio for p in chosen])
        zhp = np.array([p.damping_ratio_half_power for p in chosen])
        many = len(chosen) > 1
        out.append(ModeSummary(
            frequency_hz_mean=float(fr.mean()),
            frequency_hz_std=float(fr.std(ddof=1)) if many else float("nan"),
            damping_ratio_mean=float(zr.mean()),
            damping_ratio_std=float(zr.std(ddof=1)) if many else float("nan"),
            damping_ratio_half_power_mean=float(np.nanmean(zhp)) if np.any(np.isfinite(zhp))
            else float("nan"),
            n_runs=len(chosen)))
    return out
