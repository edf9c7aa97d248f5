"""Least-squares frequency-domain (LSFD) estimation of residues, mode shapes and residual
terms at every measured DOF, for given poles.

With the poles fixed, every FRF ``H_oi`` is linear in its residues ``R_oir`` and residual
terms (Peeters et al. 2004, eq. (11); Ewins 2000, sec. 4.4-4.5)::

    H_oi(w) = sum_r [ R_oir s^2 / (s - lambda_r) + conj(R_oir) s^2 / (s - conj(lambda_r)) ]
              + LR_oi + UR_oi s^2,                     s = i w + 1/tau,

accelerance in (m/s^2)/N, residues ``R`` in m/(N s) (the receptance residues), the lower
residual ``LR`` in (m/s^2)/N (mass line of the modes below the band), the upper residual
``UR`` in m/N (flexibility of the modes above it), and ``tau`` the time constant of an
exponential window (``s = i w`` without one). All FRFs share the basis: one weighted
least-squares solve gives every residue, so the cost grows linearly with the number of
outputs. The weight per line is common to all FRFs: the inverse root of the mean of the
FRF variances, each FRF's variance first divided by its median (so every FRF counts by
its shape of uncertainty, not its level).

Each mode's residue matrix ``R_r`` (n_out x n_ref) is factored by its leading singular
triplet into ``psi_r l_r^T`` (mode shape times participation factor): the shape is scaled
so that its largest component is 1, the participation factor carries the scale. Its
*rank-one share* ``s1^2 / sum s_k^2`` says how well one mode explains the residues.

The indicators of a shape over the outputs (MPC, MPD, complexity) are those of
`hammerlab.modal_metrics`, re-exported here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import cho_solve
from scipy.linalg import lstsq as scipy_lstsq

from ..arrays import readonly
from ..modal_metrics import complexity, mpc, mpd_deg
from ..poleres import accelerance_terms
from .refine import laplace_variable, residual_basis, stacked_columns

__all__ = ["LSFDResult", "lsfd", "synthesize", "mpc", "mpd_deg", "complexity"]


@dataclass(frozen=True)
class LSFDResult:
    """Residues, shapes and residual terms of every mode at every DOF.

    Attributes
    ----------
    residues:
        ``R_oir``, m/(N s), (n_out, n_ref, n_modes) complex.
    shapes:
        ``psi``, largest component 1, (n_out, n_modes) complex.
    participation:
        ``l`` with ``R_r = psi_r l_r^T``, m/(N s), (n_modes, n_ref) complex.
    rank_one_share:
        ``s1^2 / sum s_k^2`` of each ``R_r``, (n_modes,); 1 with one reference.
    lower_residual:
        ``LR``, (m/s^2)/N, (n_out, n_ref) real (zeros when not fitted).
    upper_residual:
        ``UR``, m/N, (n_out, n_ref) real (zeros when not fitted).
    background_residues:
        Residues of the background poles, m/(N s), (n_out, n_ref, n_background).
    """

    residues: np.ndarray
    shapes: np.ndarray
    participation: np.ndarray
    rank_one_share: np.ndarray
    lower_residual: np.ndarray
    upper_residual: np.ndarray
    background_residues: np.ndarray = None

    def __post_init__(self):
        if self.background_residues is None:
            object.__setattr__(self, "background_residues",
                               np.zeros(self.residues.shape[:2] + (0,), complex))
        for name in ("residues", "shapes", "participation", "rank_one_share",
                     "lower_residual", "upper_residual", "background_residues"):
            object.__setattr__(self, name, readonly(getattr(self, name)))


def _common_weight(variance, shape):
    if variance is None:
        return np.ones(shape[-1])
    V = np.broadcast_to(np.asarray(variance, dtype=float), shape).reshape(-1, shape[-1])
    Vf = np.where(np.isfinite(V), V, np.nan)
    med = np.nanmedian(Vf, axis=1, keepdims=True)
    med = np.where(np.isfinite(med) & (med > 0), med, 1.0)
    mean = np.nanmean(Vf / med, axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        w = np.where(np.isfinite(mean) & (mean > 0), 1.0 / np.sqrt(mean), 0.0)
    return w


def lsfd(frequency_hz, H, poles_rad_s, variance=None, *, exp_window_tau_s=None,
         lower_residual: bool = True, upper_residual: bool = True,
         background_poles_rad_s=(), background_columns=None) -> LSFDResult:
    """Residues of given poles at every DOF by weighted linear least squares (module doc).

    Parameters
    ----------
    frequency_hz:
        Lines of the fitted band, Hz, (n_lines,).
    H:
        Accelerance FRFs, (m/s^2)/N, (n_out, n_ref, n_lines) complex.
    poles_rad_s:
        The structure's poles (window removed), rad/s, (n_modes,), Im > 0.
    variance:
        FRF variance, ((m/s^2)/N)^2, broadcastable to H, or None.
    exp_window_tau_s:
        Exponential window time constant of the FRFs, s, or None.
    lower_residual, upper_residual:
        Fit the residual terms.
    background_poles_rad_s:
        Further poles fitted with their residues but not reported (the computational poles
        of a high-order model that stand for what the modes do not explain).
    background_columns:
        Their basis at these lines, `refine.stacked_columns`, when it was already computed
        (the runs of a test share it); None: computed here.

    Returns
    -------
    LSFDResult
    """
    H = np.asarray(H)
    if H.ndim != 3:
        raise ValueError(f"H must be (n_out, n_ref, n_lines), got shape {H.shape}")
    n_out, n_ref, n_f = H.shape
    lam = np.asarray(poles_rad_s, dtype=complex).reshape(-1)
    n_m = lam.size
    s = laplace_variable(frequency_hz, exp_window_tau_s)
    if s.size != n_f:
        raise ValueError(f"frequency_hz has {s.size} lines, H has {n_f}")
    w = _common_weight(variance, H.shape)
    bg = np.asarray(background_poles_rad_s, dtype=complex).reshape(-1)
    if background_columns is None:
        background_columns = stacked_columns(s, bg)
    if background_columns.shape != (2 * n_f, 2 * bg.size):
        raise ValueError(f"background_columns {background_columns.shape} do not match "
                         f"{bg.size} poles on {n_f} lines")
    Rb = residual_basis(s, lower_residual, upper_residual)
    A = np.hstack([stacked_columns(s, lam), np.concatenate([Rb.real, Rb.imag], axis=0),
                   background_columns])
    A *= np.concatenate([w, w])[:, None]
    Y = (w[None, :] * H.reshape(-1, n_f)).T                       # (n_f, n_frf)
    rhs = np.concatenate([Y.real, Y.imag], axis=0)
    coef = _least_squares(A, rhs)                                 # (nb, n_frf)
    R = (coef[0:2 * n_m:2] + 1j * coef[1:2 * n_m:2]).T.reshape(n_out, n_ref, n_m)
    k = 2 * n_m
    LR = np.zeros((n_out, n_ref))
    UR = np.zeros((n_out, n_ref))
    if lower_residual:
        LR = coef[k].reshape(n_out, n_ref)
        k += 1
    if upper_residual:
        UR = coef[k].reshape(n_out, n_ref)
        k += 1
    Rb = (coef[k:k + 2 * bg.size:2] + 1j * coef[k + 1:k + 2 * bg.size:2]).T.reshape(
        n_out, n_ref, bg.size)
    shapes = np.zeros((n_out, n_m), complex)
    part = np.zeros((n_m, n_ref), complex)
    share = np.ones(n_m)
    for r in range(n_m):
        U, S, Vh = np.linalg.svd(R[:, :, r], full_matrices=False)
        psi = U[:, 0] * S[0]
        kmax = int(np.argmax(np.abs(psi)))
        c = psi[kmax] if np.abs(psi[kmax]) > 0 else 1.0
        shapes[:, r] = psi / c
        part[r] = c * np.conj(Vh[0])
        tot = float(np.sum(S ** 2))
        share[r] = float(S[0] ** 2 / tot) if tot > 0 else 1.0
    return LSFDResult(residues=R, shapes=shapes, participation=part, rank_one_share=share,
                      lower_residual=LR, upper_residual=UR, background_residues=Rb)


#: a scaled normal matrix whose Cholesky diagonal spreads wider than this (its condition
#: number beyond ~1e12) is solved by orthogonal factorisation instead
_GRAM_MIN_PIVOT = 1e-6


def _least_squares(A, rhs):
    """``argmin |A x - rhs|`` for every column of ``rhs``: the column-scaled normal equations
    by Cholesky (cheaper than an orthogonal factorisation of these tall matrices,
    docs/identification.md), or LAPACK's pivoted QR (``gelsy``, rank-revealing) when they
    are too badly conditioned to be trusted (close or duplicate background poles)."""
    scale = np.sqrt(np.sum(A * A, axis=0))
    scale = np.where(scale > 0, scale, 1.0)
    As = A / scale
    try:
        L = np.linalg.cholesky(As.T @ As)
        d = np.abs(np.diag(L))
        if d.size and d.min() >= _GRAM_MIN_PIVOT * d.max():
            x = cho_solve((L, True), As.T @ rhs)
            return x / scale[:, None]
    except np.linalg.LinAlgError:
        pass
    x = scipy_lstsq(As, rhs, lapack_driver="gelsy", check_finite=False)[0]
    return x / scale[:, None]


def synthesize(frequency_hz, poles_rad_s, residues, lower_residual=None, upper_residual=None,
               *, exp_window_tau_s=None) -> np.ndarray:
    """The accelerance model of the module doc, (n_out, n_ref, n_lines), (m/s^2)/N.

    ``residues`` (n_out, n_ref, n_modes) in m/(N s); residual terms (n_out, n_ref) or None.
    """
    s = laplace_variable(frequency_hz, exp_window_tau_s)
    lam = np.asarray(poles_rad_s, dtype=complex).reshape(-1)
    R = np.asarray(residues, dtype=complex)
    b1, b2 = accelerance_terms(s, lam)
    out = np.einsum("oir,fr->oif", R, b1) + np.einsum("oir,fr->oif", np.conj(R), b2)
    if lower_residual is not None:
        out = out + np.asarray(lower_residual)[..., None]
    if upper_residual is not None:
        out = out + np.asarray(upper_residual)[..., None] * s ** 2
    return out
