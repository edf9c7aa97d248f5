"""FRF synthesis of an identified modal model, and how well it explains the measured FRFs.

The synthesis is the model the wide-band identification fitted (`wideband.identify`,
`run_refit.refine_run`), whole: the reported modes, the background poles it kept in its model
(`Identification.background_pole_rad_s`: the high-order pLSCF poles that stand for what the
modes do not explain, and the modes the checks rejected) with their residues, and the
residual terms ``LR + UR s^2``, evaluated by `lsfd.synthesize` (the accelerance of the
module doc of `lsfd`) at the lines of the identification band. The exponential window of
the measurement is kept (``s = i w + 1/tau``): the synthesis is what the model says the
*measured*, windowed H1 is, so the two compare line by line.

Per FRF (output ``o``, reference ``i``), over the band's lines ``k``, Simcenter Testlab's
figures of a synthesis:

    correlation = |sum_k Hm conj(Hs)|^2 / (sum_k |Hm|^2 sum_k |Hs|^2)           (0..1)
    error       = sum_k |Hm - Hs|^2 / sum_k |Hm|^2                              (fraction)

with ``Hm`` the measured and ``Hs`` the synthesised FRF. The correlation is the squared
cosine of the angle between the two as complex vectors (1: proportional; blind to a
scale error), the error the share of the measured FRF's energy in the band that the
synthesis does not explain (blind to nothing). For an exact model under noise of variance
``sigma^2`` per line, the error tends to ``n sigma^2 / sum |Hm|^2`` (the noise's share of
the energy) less the part of the noise the fitted parameters absorb (about their number
over the ``2 n`` real values fitted).

Peak picking (`peaks`) fits one mode per peak and channel, not a model of the FRF: it has
no synthesis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..arrays import readonly
from ..modal_metrics import mac

__all__ = ["Synthesis", "model_frf", "frf_synthesis", "correlation", "synthesis_error",
           "band_lines"]


@dataclass(frozen=True)
class Synthesis:
    """The synthesised FRFs of an identification on its band, and their agreement with the
    measured ones (module doc).

    Attributes
    ----------
    lines:
        Which lines of the measured axis are in the identification band, (n_all,) bool.
    frequency_hz:
        Those lines, Hz, (n_lines,).
    H:
        Synthesised accelerance, (m/s^2)/N, (n_out, n_ref, n_lines) complex, exponential
        window included (as measured).
    correlation:
        Per FRF, 0..1, (n_out, n_ref).
    error:
        Per FRF, the fraction of the measured energy in the band not explained,
        (n_out, n_ref) (`error_pct` in %).
    n_modes:
        Reported modes in the model.
    n_background:
        Background poles in the model.
    band_hz:
        The identification band, Hz.
    """

    lines: np.ndarray
    frequency_hz: np.ndarray
    H: np.ndarray
    correlation: np.ndarray
    error: np.ndarray
    n_modes: int
    n_background: int
    band_hz: tuple

    def __post_init__(self):
        for name in ("lines", "frequency_hz", "H", "correlation", "error"):
            object.__setattr__(self, name, readonly(np.asarray(getattr(self, name))))

    @property
    def error_pct(self) -> np.ndarray:
        """The error in %, (n_out, n_ref)."""
        return 100.0 * self.error

    @property
    def label(self) -> str:
        """What the synthesis is, for a legend: ``synthesis (10 modes + residuals)``."""
        return f"synthesis ({self.n_modes} mode{'s' if self.n_modes != 1 else ''} + residuals)"

    def full_axis(self, n_all: int | None = None) -> np.ndarray:
        """``H`` on the whole measured axis, NaN outside the band, (n_out, n_ref, n_all)."""
        n_all = self.lines.size if n_all is None else n_all
        out = np.full(self.H.shape[:2] + (n_all,), np.nan + 1j * np.nan)
        out[..., self.lines] = self.H
        return out


def band_lines(frequency_hz, band_hz) -> np.ndarray:
    """The lines an identification over ``band_hz`` used: ``f1 <= f <= f2``, ``f > 0``
    (as `wideband.identify` selects them), (n_all,) bool."""
    f = np.asarray(frequency_hz, dtype=float)
    f1, f2 = (float(v) for v in band_hz)
    return (f >= f1) & (f <= f2) & (f > 0)


def model_frf(identification, frequency_hz, *, window: bool = True) -> np.ndarray:
    """The whole fitted model of an identification at ``frequency_hz``: modes, background
    poles and residual terms, (n_out, n_ref, n_lines), (m/s^2)/N.

    ``identification`` is a `wideband.Identification` (or anything with its attributes
    ``modal_pole_rad_s``, ``residues``, ``background_pole_rad_s``,
    ``background_residues``, ``lower_residual``, ``upper_residual`` and ``settings``);
    ``window``: with the exponential window of the measurement (``s = i w + 1/tau``),
    else the structure's own accelerance (``s = i w``).
    """
    from .lsfd import synthesize        # (scipy): reading a stored synthesis needs numpy only
    idf = identification
    lam = np.concatenate([np.asarray(idf.modal_pole_rad_s, complex).reshape(-1),
                          np.asarray(idf.background_pole_rad_s, complex).reshape(-1)])
    R = np.concatenate([np.asarray(idf.residues, complex),
                        np.asarray(idf.background_residues, complex)], axis=2)
    tau = idf.settings.exp_window_tau_s if window else None
    return synthesize(frequency_hz, lam, R, idf.lower_residual, idf.upper_residual,
                      exp_window_tau_s=tau)


def correlation(H_measured, H_synthesis) -> np.ndarray:
    """Testlab's synthesis correlation per FRF over the last axis (module doc), 0..1;
    NaN for an FRF that is zero on every line: the MAC of the two as vectors over the lines
    (`modal_metrics.mac`)."""
    return mac(H_measured, H_synthesis, zero=np.nan)


def synthesis_error(H_measured, H_synthesis) -> np.ndarray:
    """The share of the measured FRF's energy the synthesis does not explain, per FRF over
    the last axis (module doc), a fraction; NaN for a measured FRF that is zero."""
    Hm, Hs = np.asarray(H_measured), np.asarray(H_synthesis)
    num = np.sum(np.abs(Hm - Hs) ** 2, axis=-1)
    den = np.sum(np.abs(Hm) ** 2, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / np.where(den > 0, den, 1.0), np.nan)


def frf_synthesis(identification, frequency_hz, H) -> Synthesis:
    """The synthesis of ``identification`` over its band of the measured FRFs ``H``, and
    its correlation and error per FRF (module doc).

    Parameters
    ----------
    identification:
        `wideband.Identification` of these FRFs (its band, window and model).
    frequency_hz:
        The measured lines, Hz, (n_all,).
    H:
        The measured accelerance, (m/s^2)/N, (n_out, n_ref, n_all), or (n_out, n_all) for
        one reference.

    Raises
    ------
    ValueError
        If ``H`` does not have the identification's outputs and references, or the band
        holds no line of ``frequency_hz``.
    """
    f_all = np.asarray(frequency_hz, dtype=float)
    H = np.asarray(H)
    if H.ndim == 2:
        H = H[:, None, :]
    n_out, n_ref = np.asarray(identification.residues).shape[:2]
    if H.ndim != 3 or H.shape[:2] != (n_out, n_ref) or H.shape[2] != f_all.size:
        raise ValueError(f"H {H.shape} is not (n_out={n_out}, n_ref={n_ref}, "
                         f"n_lines={f_all.size})")
    band = tuple(float(v) for v in identification.settings.band_hz)
    lines = band_lines(f_all, band)
    if not lines.any():
        raise ValueError(f"the band {band} Hz holds no line of frequency_hz")
    f = f_all[lines]
    Hs = model_frf(identification, f)
    Hm = H[:, :, lines]
    return Synthesis(lines=lines, frequency_hz=f, H=Hs, correlation=correlation(Hm, Hs),
                     error=synthesis_error(Hm, Hs),
                     n_modes=int(np.asarray(identification.modal_pole_rad_s).size),
                     n_background=int(np.asarray(identification.background_pole_rad_s).size),
                     band_hz=band)
