"""Maximum-likelihood refinement of selected poles: weighted nonlinear least squares of the
modal model, residues linear (variable projection).

pLSCF minimises an *equation* error ``W (B - H A)``, which weights every line by the
unknown ``|A(w)|^2`` as well: its poles are biased, and the bias grows with the noise
(De Troyer, Guillaume, Pintelon & Vanlanduit, "Fast calculation of confidence intervals on
parameter estimates of least-squares frequency-domain estimators", MSSP 23, 2009;
De Troyer et al., "Frequency-domain maximum likelihood estimation...", 2012). With the
FRF variance known (`hammerlab.identification.variance`), the maximum-likelihood estimate
for Gaussian errors on H minimises the *output* error instead (Pintelon & Schoukens,
*System Identification*, 2nd ed., 2012, sec. 9.11)::

    V(theta) = sum_c sum_k |H_c(w_k) - Hm_c(w_k, theta)|^2 / var_c(w_k),

    Hm_c(w) = sum_r [ R_cr s^2 / (s - lambda_r) + conj(R_cr) s^2 / (s - conj(lambda_r)) ]
              + LR_c + UR_c s^2,                     s = i w + 1 / tau,

the accelerance of complex modes with a lower residual ``LR`` (the mass line of the modes
below the band, (m/s^2)/N) and an upper residual ``UR`` (the flexibility of the modes above
it, m/N) (Ewins 2000, sec. 4.4-4.5). An exponential window of time constant ``tau``
evaluates the accelerance at ``s = i w + 1/tau`` (every pole shifted by ``-1/tau``): with
that ``s`` the poles ``lambda_r`` come out as the structure's own.

For given poles the residues and residuals enter linearly and are eliminated by a
weighted least-squares solve per channel (variable projection, Golub & Pereyra 1973); the
Jacobian is Kaufman's (1975) approximation ``-(I - P) dPhi/dtheta c``, used through its
normal equations. The poles, as natural frequency and damping ratio (``0 < zeta <=
zeta_max``), are iterated by a small Levenberg-Marquardt loop (`levenberg_marquardt`).
Extra columns with real coefficients (`ModalFit.E`) carry the residual terms and, in
`hammerlab.identification.wideband`, the fixed background poles of a high-order model.

Many channels are first compressed: the noise-normalised FRFs are projected on their
``max_channels`` leading left singular vectors (every channel carries the same poles; the
variances are propagated with the squared projection weights, correlations neglected).
The covariance of the poles is ``s^2 (J^T J)^-1`` with ``s^2`` the reduced chi-square of
the fit, so it also holds when the variance was only known up to a factor.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import cho_factor, cho_solve

from ..arrays import readonly
from ..poleres import accelerance_columns, accelerance_terms

__all__ = ["Refinement", "ModalFit", "fit_problem", "refine_poles", "modal_basis",
           "stacked_columns", "residual_basis", "laplace_variable", "levenberg_marquardt"]

#: channels kept for the pole iteration (the leading singular vectors of the FRF matrix)
MAX_CHANNELS = 8
#: the iteration stops once a step lowers the chi-square by less than this
CHI2_TOL = 1.0


@dataclass(frozen=True)
class Refinement:
    """Result of `refine_poles`.

    Attributes
    ----------
    pole_rad_s:
        Refined poles (structure's own: window removed), rad/s, (n_modes,) complex.
    pole_std_rad_s:
        Standard deviation of the real and imaginary part of each pole, rad/s, (n_modes, 2).
    frequency_hz_std, damping_ratio_std:
        Standard deviations of natural frequency (Hz) and damping ratio from the same
        covariance, (n_modes,).
    cost_reduced:
        Reduced chi-square of the fit (1 for a perfect model and correct variances).
    converged:
        The optimiser's success flag.
    n_channels_used:
        Channels of the pole iteration after compression.
    """

    pole_rad_s: np.ndarray
    pole_std_rad_s: np.ndarray
    frequency_hz_std: np.ndarray
    damping_ratio_std: np.ndarray
    cost_reduced: float
    converged: bool
    n_channels_used: int

    def __post_init__(self):
        for name in ("pole_rad_s", "pole_std_rad_s", "frequency_hz_std", "damping_ratio_std"):
            object.__setattr__(self, name, readonly(getattr(self, name)))


def laplace_variable(frequency_hz, exp_window_tau_s=None) -> np.ndarray:
    """``s = i w + 1/tau`` (rad/s) at which a windowed accelerance shows the true model."""
    s = 2j * np.pi * np.asarray(frequency_hz, dtype=float)
    if exp_window_tau_s is not None:
        if not exp_window_tau_s > 0:
            raise ValueError(f"{exp_window_tau_s=} s must be > 0")
        s = s + 1.0 / float(exp_window_tau_s)
    return s


#: complex basis of the modes of the accelerance model, (n_lines, 2 n_modes): per mode
#: ``b1 + b2`` and ``i (b1 - b2)``, the coefficients the real and imaginary part of the
#: residue (`poleres.accelerance_columns`)
modal_basis = accelerance_columns


def _stacked_basis(s, lam):
    """The real-stacked mode columns of `modal_basis` (``[Re; Im]``, (2 n_lines, 2 n_modes))
    and the pieces the Jacobian reuses: ``d b1 / d lambda`` and ``d b2 / d conj(lambda)``
    (n_lines, n_modes) (`poleres.accelerance_terms`)."""
    b1, b2, d1, d2 = accelerance_terms(s, lam, slopes=True)
    u = b1 + b2
    v = b1 - b2
    n, m = b1.shape
    Pr = np.empty((2 * n, 2 * m))
    Pr[:n, 0::2] = u.real
    Pr[:n, 1::2] = -v.imag          # Re(i v)
    Pr[n:, 0::2] = u.imag
    Pr[n:, 1::2] = v.real           # Im(i v)
    return Pr, d1, d2


def stacked_columns(s, poles_rad_s) -> np.ndarray:
    """`modal_basis` of ``poles_rad_s`` at ``s``, real parts stacked over imaginary parts,
    (2 n_lines, 2 n_poles): the form `ModalFit` and `lsfd.lsfd` solve with."""
    s = np.asarray(s, dtype=complex)
    return _stacked_basis(s, np.asarray(poles_rad_s, dtype=complex).reshape(-1))[0]


def residual_basis(s, lower: bool = True, upper: bool = True) -> np.ndarray:
    """Residual terms with real coefficients: ``1`` (LR, (m/s^2)/N) and ``s^2`` (UR, m/N),
    (n_lines, n_terms)."""
    s = np.asarray(s, dtype=complex)
    cols = []
    if lower:
        cols.append(np.ones_like(s))
    if upper:
        cols.append(s ** 2)
    return np.stack(cols, axis=1) if cols else np.zeros((s.size, 0), complex)


def _channels(H, variance, max_channels):
    """Flatten to channels, normalise by the noise level, compress to max_channels."""
    H = np.asarray(H)
    n_f = H.shape[-1]
    Y = H.reshape(-1, n_f).astype(complex)
    if variance is None:
        V = np.ones(Y.shape)
    else:
        V = np.broadcast_to(np.asarray(variance, dtype=float), H.shape).reshape(-1, n_f)
    Vf = np.where(np.isfinite(V), V, np.nan)
    level = np.sqrt(np.nanmedian(Vf, axis=1))
    level = np.where(np.isfinite(level) & (level > 0), level, 1.0)
    Y = Y / level[:, None]
    V = V / level[:, None] ** 2
    if Y.shape[0] > max_channels:
        finite = np.isfinite(V)
        U, _, _ = np.linalg.svd(np.where(finite, Y, 0.0), full_matrices=False)
        U = U[:, :max_channels]
        Y = U.conj().T @ np.where(finite, Y, 0.0)
        V = (np.abs(U) ** 2).T @ np.where(finite, V, 0.0)
        V = np.where(V > 0, V, np.inf)
    with np.errstate(divide="ignore"):
        w = np.where(np.isfinite(V) & (V > 0), 1.0 / np.sqrt(V), 0.0)
    return Y, w * np.sqrt(2.0)   # each of Re and Im carries half the variance


class ModalFit:
    """Weighted linear least squares of the residues and the extra terms for given poles,
    per channel: the inner problem of the variable projection.

    ``s`` (n_lines,) Laplace variable, rad/s; ``Y`` (n_ch, n_lines) noise-normalised data;
    ``w`` (n_ch, n_lines) weights (1/standard deviation of each real part); ``E``
    (n_lines, n_extra) extra columns with real coefficients (the residual terms).

    Everything is held in real form, real parts stacked over imaginary parts (2 n_lines
    rows): the coefficients are real, so the normal matrix is ``A^T A`` of the stacked
    weighted basis. The columns of each pole are cached.
    """

    def __init__(self, s, Y, w, E):
        self.s, self.Y, self.w, self.E = s, Y, w, E
        self.w2 = np.concatenate([w, w], axis=1)                      # (n_ch, 2 n_f)
        Yw = w * Y
        self.y = np.concatenate([Yw.real, Yw.imag], axis=1)           # (n_ch, 2 n_f)
        # the extra columns (background, then residual terms), real stacked, as blocks: they
        # are weighted into one matrix per channel when first needed (`_extra`)
        self._blocks = (np.concatenate([E.real, E.imag], axis=0),)   # (2 n_f, n_extra)
        self.n_extra = self._blocks[0].shape[1]
        self._cols: dict = {}
        self.n_background = 0

    def with_background(self, poles) -> "ModalFit":
        """The same problem with the columns of fixed ``poles`` (residues free) added to the
        extra terms: a background the refined poles are fitted against. Shares the column
        cache."""
        poles = np.asarray(poles, dtype=complex).reshape(-1)
        return self.with_background_columns(self.columns(poles) if poles.size else None)

    def with_background_columns(self, columns) -> "ModalFit":
        """`with_background` from the poles' real-stacked columns (`stacked_columns`,
        (2 n_lines, 2 n_poles), unweighted), computed once for problems that share the
        lines and the background (the runs of a test)."""
        out = ModalFit.__new__(ModalFit)
        out.s, out.Y, out.w, out.E = self.s, self.Y, self.w, self.E
        out.w2, out.y, out._cols = self.w2, self.y, self._cols
        n = 0 if columns is None else columns.shape[1] // 2
        out._blocks = ((columns,) + self._blocks) if n else self._blocks
        out.n_extra = sum(b.shape[1] for b in out._blocks)
        out.n_background = n
        return out

    @property
    def n_real(self) -> int:
        """Real residuals: 2 per line and channel with a non-zero weight."""
        return int(2 * np.count_nonzero(self.w))

    @property
    def n_channels(self) -> int:
        return int(self.Y.shape[0])

    @property
    def n_lines(self) -> int:
        return int(self.Y.shape[1])

    def n_linear(self, n_modes: int) -> int:
        return self.Y.shape[0] * (2 * n_modes + self.n_extra)

    def columns(self, lam, cache: bool = True) -> np.ndarray:
        """Real stacked mode columns (2 n_lines, 2 n_modes), cached per pole (``cache``:
        poles that will be seen again: the background, candidates)."""
        lam = np.asarray(lam, dtype=complex).reshape(-1)
        if not cache:
            return _stacked_basis(self.s, lam)[0]
        missing = [p for p in lam if p not in self._cols]
        if missing:
            B = modal_basis(self.s, np.array(missing))
            Br = np.concatenate([B.real, B.imag], axis=0)
            for j, p in enumerate(missing):
                self._cols[p] = Br[:, 2 * j:2 * j + 2]
            if len(self._cols) > 512:
                keep = {p: self._cols[p] for p in lam}
                self._cols.clear()
                self._cols.update(keep)
        if lam.size == 0:
            return np.zeros((2 * self.n_lines, 0))
        return np.hstack([self._cols[p] for p in lam])

    def _extra(self, c):
        """Channel c's weighted extra columns, their factored normal matrix and the
        projection of the data on them (fixed for this problem, so cached)."""
        if not hasattr(self, "_extra_cache"):
            self._extra_cache = {}
        if c not in self._extra_cache:
            AE = np.empty((self.w2.shape[1], self.n_extra))
            k = 0
            for b in self._blocks:
                np.multiply(self.w2[c][:, None], b, out=AE[:, k:k + b.shape[1]])
                k += b.shape[1]
            self._extra_cache[c] = (AE, _Factor(AE.T @ AE), AE.T @ self.y[c])
        return self._extra_cache[c]

    def solve(self, lam, cache: bool = True):
        """Per channel, for poles ``lam``: ``(coef (n_ch, nb), residual (n_ch, 2 n_lines),
        factors)``; the residual is weighted and real stacked, ``factors[c]`` a
        `_Partitioned` normal matrix of the weighted basis (mode columns first, then the
        extra ones), whose extra block is factored once per problem."""
        return self.solve_columns(self.columns(lam, cache))

    def solve_columns(self, Pr):
        """`solve` for given real-stacked mode columns ``Pr`` (2 n_lines, 2 n_modes)."""
        n_ch = self.Y.shape[0]
        nb = Pr.shape[1] + self.n_extra
        coef = np.empty((n_ch, nb))
        res = np.empty_like(self.y)
        factors = []
        for c in range(n_ch):
            AE, fE, bE = self._extra(c)
            AP = self.w2[c][:, None] * Pr
            fac = _Partitioned(AP, AE, fE)
            coef[c] = fac.solve(np.concatenate([AP.T @ self.y[c], bE]))
            res[c] = self.y[c] - fac.times(coef[c])
            factors.append(fac)
        return coef, res, factors

    def chi2(self, lam) -> float:
        res = self.solve(lam)[1]
        return float(np.sum(res * res))

    def line_energy(self, lam) -> np.ndarray:
        """Whitened residual energy of each line, summed over channels, (n_lines,)."""
        res = self.solve(lam)[1]
        n = self.n_lines
        return np.sum(res[:, :n] ** 2 + res[:, n:] ** 2, axis=0)

    def gains(self, lam, candidates=()):
        """Least-squares up- and downdating with the poles held fixed.

        Returns ``(drop, add)``: the increase of chi-square when each pole of ``lam`` is
        removed (``c_S^T (G^-1)_SS^-1 c_S`` per channel), (n_modes,), and its decrease
        when each candidate pole is added alone, (n_candidates,); the residues refitted.
        """
        lam = np.asarray(lam, dtype=complex).reshape(-1)
        cand = np.asarray(candidates, dtype=complex).reshape(-1)
        coef, res, factors = self.solve(lam)
        drop = np.zeros(lam.size)
        add = np.zeros(cand.size)
        Cr = self.columns(cand) if cand.size else None
        for c, fac in enumerate(factors):
            if lam.size:
                Gi = fac.inverse_modes()
                for j in range(lam.size):
                    k = slice(2 * j, 2 * j + 2)
                    cs = coef[c, k]
                    drop[j] += float(cs @ np.linalg.solve(Gi[k, k], cs))
            if Cr is None:
                continue
            C = self.w2[c][:, None] * Cr                              # (2 n_f, 2K)
            P = fac.transpose_times(C)                                 # (nb, 2K)
            X = fac.solve(P)
            b = C.T @ res[c]                                           # (2K,)
            Ca, Cs = C[:, 0::2], C[:, 1::2]
            m11 = np.sum(Ca * Ca, axis=0) - np.sum(P[:, 0::2] * X[:, 0::2], axis=0)
            m22 = np.sum(Cs * Cs, axis=0) - np.sum(P[:, 1::2] * X[:, 1::2], axis=0)
            m12 = np.sum(Ca * Cs, axis=0) - np.sum(P[:, 0::2] * X[:, 1::2], axis=0)
            b1, b2 = b[0::2], b[1::2]
            det = m11 * m22 - m12 ** 2
            with np.errstate(divide="ignore", invalid="ignore"):
                g = (m22 * b1 ** 2 - 2 * m12 * b1 * b2 + m11 * b2 ** 2) / det
            add += np.where(det > 1e-12 * np.abs(m11 * m22), g, 0.0)
        return drop, add

    def mode_terms(self, lam, coef) -> np.ndarray:
        """Accelerance of each mode in each channel (unweighted), (n_ch, n_modes, n_lines)."""
        lam = np.asarray(lam, dtype=complex)
        n_m = lam.size
        R = coef[:, 0:2 * n_m:2] + 1j * coef[:, 1:2 * n_m:2]
        b1, b2 = accelerance_terms(self.s, lam)
        return R[:, :, None] * b1.T[None] + np.conj(R)[:, :, None] * b2.T[None]


class _Factor:
    """Cholesky factor of a symmetric positive (semi)definite matrix, diagonally scaled;
    a pseudo-inverse when it is singular."""

    def __init__(self, G):
        self.n = G.shape[0]
        # the scale of each unknown, floored relative to the largest: a column that the
        # Schur complement has all but cancelled (many references, a blend of poles) must
        # not blow the scaled matrix up to inf
        diag = np.abs(np.diag(G)) if self.n else np.zeros(0)
        floor = max(float(diag.max(initial=0.0)) * 1e-14, np.finfo(float).tiny)
        d = np.sqrt(np.maximum(diag, floor))
        self.d = d
        self.cf = self.pinv = None
        if self.n:
            Gs = np.nan_to_num(G / np.outer(d, d), nan=0.0, posinf=0.0, neginf=0.0)
            try:
                self.cf = cho_factor(Gs)
            except np.linalg.LinAlgError:
                try:
                    self.pinv = np.linalg.pinv(Gs, rcond=1e-13)
                except np.linalg.LinAlgError:          # SVD failed: the ridge-damped inverse
                    self.pinv = np.linalg.inv(Gs + 1e-10 * np.trace(Gs) / self.n
                                              * np.eye(self.n))

    def solve(self, v):
        if self.n == 0:
            return v
        dd = self.d[:, None] if v.ndim == 2 else self.d
        x = v / dd
        x = cho_solve(self.cf, x) if self.cf is not None else self.pinv @ x
        return x / dd


class _Partitioned:
    """Normal matrix ``[A_P A_E]^T [A_P A_E]`` of mode columns ``A_P`` and extra columns
    ``A_E`` (factored once, `_Factor`), solved through the Schur complement of the mode
    block: the extra block is the large, fixed one (background poles, residual terms)."""

    def __init__(self, AP, AE, fE):
        self.AP, self.AE, self.fE = AP, AE, fE
        self.nP = AP.shape[1]
        GPE = AP.T @ AE
        self.X = fE.solve(GPE.T)                                # G_EE^-1 G_EP
        self.GPE = GPE
        self.fS = _Factor(AP.T @ AP - GPE @ self.X)

    def solve(self, v):
        vP, vE = v[:self.nP], v[self.nP:]
        zE = self.fE.solve(vE)
        xP = self.fS.solve(vP - self.GPE @ zE)
        return np.concatenate([xP, zE - self.X @ xP], axis=0)

    def times(self, x):
        return self.AP @ x[:self.nP] + self.AE @ x[self.nP:]

    def transpose_times(self, M):
        # (M^T A_E)^T: the same products as A_E^T M, the tall A_E untransposed
        # (docs/identification.md compares their time)
        return np.concatenate([self.AP.T @ M, (M.T @ self.AE).T], axis=0)

    def inverse_modes(self):
        """The mode block of the inverse normal matrix: the inverse Schur complement."""
        return self.fS.solve(np.eye(self.nP))


def fit_problem(frequency_hz, H, variance=None, *, exp_window_tau_s=None,
                lower_residual: bool = True, upper_residual: bool = True,
                max_channels: int = MAX_CHANNELS) -> ModalFit:
    """The weighted modal fit of H over the band (channels compressed, residual terms)."""
    Y, w = _channels(H, variance, max_channels)
    s = laplace_variable(frequency_hz, exp_window_tau_s)
    if s.size != Y.shape[1]:
        raise ValueError(f"frequency_hz has {s.size} lines, H has {Y.shape[1]}")
    return ModalFit(s, Y, w, residual_basis(s, lower_residual, upper_residual))


def levenberg_marquardt(cost, normal, x0, lo, hi, *, max_iter: int = 50,
                        ftol: float = 1e-9, atol: float = 0.0):
    """Minimise a sum of squares ``cost(x)`` over the box ``lo <= x <= hi`` by
    Levenberg-Marquardt, from its Gauss-Newton normal equations ``normal(x) = (J^T J, J^T r)``.

    Marquardt's scaling (the diagonal of ``J^T J``), steps projected on the box (a
    parameter at a bound that the descent direction pushes out is held: the active set,
    Nocedal & Wright, *Numerical Optimization*, 2nd ed., 2006, sec. 16.7), and Nielsen's
    update of the damping from the gain ratio ``rho`` (actual over predicted
    decrease of the cost): after a successful step ``mu *= max(1/3, 1 - (2 rho - 1)^3)``,
    after a failed one ``mu *= nu, nu *= 2`` (Madsen, Nielsen & Tingleff, *Methods for
    non-linear least squares problems*, 2nd ed., DTU 2004, sec. 3.2; fewer failed steps,
    each of which costs a full evaluation, than a fixed factor). Stops when a successful
    step lowers the cost by less than ``max(ftol cost, atol)``, or after ``max_iter``
    evaluations of the cost. A small dedicated loop: the problems here have tens of
    parameters, thousands of residuals, and their normal equations cost less than the
    Jacobian itself. Returns ``(x, converged)``.
    """
    x = np.clip(np.asarray(x0, dtype=float), lo, hi)
    c = cost(x)
    A, g = normal(x)
    mu, nu = 1e-3, 2.0
    for _ in range(int(max_iter)):
        # parameters held at a bound that the descent direction pushes further out take no
        # step (the active set): their clipped steps would only spoil the others'
        free = ~(((x <= lo) & (g > 0)) | ((x >= hi) & (g < 0)))
        step = np.zeros_like(x)
        if not free.any():
            return x, True
        Af = A[np.ix_(free, free)]
        dA = np.maximum(np.diag(Af), 1e-300)
        try:
            step[free] = -np.linalg.solve(Af + mu * np.diag(dA), g[free])
        except np.linalg.LinAlgError:
            mu, nu = mu * nu, 2.0 * nu
            continue
        x_new = np.clip(x + step, lo, hi)
        h = x_new - x
        predicted = -2.0 * (g @ h) - h @ A @ h
        c_new = cost(x_new)
        if np.isfinite(c_new) and c_new < c:
            done = (c - c_new) <= max(ftol * c, atol)
            rho = (c - c_new) / predicted if predicted > 0 else 1.0
            x, c = x_new, c_new
            if done:
                return x, True
            A, g = normal(x)
            mu = max(mu * max(1.0 / 3.0, 1.0 - (2.0 * min(rho, 1.0) - 1.0) ** 3), 1e-12)
            nu = 2.0
        else:
            mu, nu = mu * nu, 2.0 * nu
            if mu > 1e12:
                return x, True
    return x, False


def refine_poles(fit: ModalFit, poles_rad_s, *, zeta_max: float = 0.95,
                 max_nfev: int | None = None) -> Refinement:
    """Maximum-likelihood (weighted output-error) refinement of modal poles.

    Parameters
    ----------
    fit:
        The weighted problem, from `fit_problem` (FRFs, variances, window, residual terms).
    poles_rad_s:
        Starting poles (structure's own, window removed), rad/s, positive imaginary part.
    zeta_max:
        Upper bound of the damping ratio during the iteration.
    max_nfev:
        Bound on the optimiser's function evaluations (default 30 + 2 per mode).

    Returns
    -------
    Refinement
        Refined poles with their standard deviations. Frequencies and damping ratios are
        bounded to ``w_n > 0`` and ``1e-6 <= zeta <= zeta_max``.
    """
    lam0 = np.asarray(poles_rad_s, dtype=complex).reshape(-1)
    if lam0.size == 0:
        z = np.zeros(0)
        return Refinement(lam0, np.zeros((0, 2)), z, z, float("nan"), True,
                          fit.Y.shape[0])
    if np.any(lam0.imag <= 0):
        raise ValueError("starting poles need a positive imaginary part")
    s = fit.s
    n_m = lam0.size
    n_ch, n_f = fit.Y.shape
    wscale = float(np.max(np.abs(s.imag)))

    def unpack(x):
        z = x[0::2]
        wn = x[1::2] * wscale
        return -z * wn + 1j * wn * np.sqrt(1.0 - z * z)

    cache: dict = {}

    def solve(x):
        key = x.tobytes()
        if key not in cache:
            lam = unpack(x)
            cache.clear()
            Pr, d1, d2 = _stacked_basis(s, lam)
            cache[key] = (lam,) + fit.solve_columns(Pr) + (d1, d2)
        return cache[key]

    def cost(x):
        res = solve(x)[2]
        return float(np.sum(res * res))

    last_normal: list = []

    def normal(x):
        """``J^T J`` and ``J^T r`` of the Kaufman Jacobian ``J = -(I - P) dPhi/dx c``:
        ``D^T D - (A^T D)^T G^-1 (A^T D)`` and ``-D^T r`` (r is orthogonal to A). The last
        one is kept: the covariance after the iteration is often at the point the
        iteration last linearised (it stopped on its evaluation budget or a failed step,
        or was given none)."""
        key = x.tobytes()
        if last_normal and last_normal[0] == key:
            return last_normal[1]
        out = _normal(x)
        last_normal[:] = [key, out]
        return out

    def _normal(x):
        lam, coef, res, factors, d1, d2 = solve(x)    # d1 = d b1/d lambda, d2 = d b2/d conj
        z = x[0::2]
        wn = x[1::2] * wscale
        dl_dz = wn * (-1.0 - 1j * z / np.sqrt(1.0 - z * z))
        dl_dw = lam / wn * wscale
        R = coef[:, 0:2 * n_m:2] + 1j * coef[:, 1:2 * n_m:2]      # (n_ch, n_m) residues
        A = np.zeros((2 * n_m, 2 * n_m))
        g = np.zeros(2 * n_m)
        Dr = np.empty((2 * n_f, 2 * n_m))
        for c in range(n_ch):
            fac = factors[c]
            t1 = R[c][None, :] * d1
            t2 = np.conj(R[c])[None, :] * d2
            Dz = t1 * dl_dz + t2 * np.conj(dl_dz)
            Dw = t1 * dl_dw + t2 * np.conj(dl_dw)
            w = fit.w2[c][:n_f, None]
            Dr[:n_f, 0::2] = w * Dz.real
            Dr[:n_f, 1::2] = w * Dw.real
            Dr[n_f:, 0::2] = w * Dz.imag
            Dr[n_f:, 1::2] = w * Dw.imag
            P = fac.transpose_times(Dr)
            A += Dr.T @ Dr - P.T @ fac.solve(P)
            g -= Dr.T @ res[c]
        return A, g

    wn0 = np.abs(lam0)
    x0 = np.empty(2 * n_m)
    x0[0::2] = np.clip(-lam0.real / wn0, 2e-6, zeta_max * 0.999)
    x0[1::2] = wn0 / wscale
    lo = np.zeros(2 * n_m)
    hi = np.full(2 * n_m, np.inf)
    lo[0::2], hi[0::2] = 1e-6, zeta_max
    lo[1::2] = 1e-9
    # the cost is a chi-square: a change of CHI2_TOL is far below its statistical scatter
    x, converged = levenberg_marquardt(cost, normal, x0, lo, hi,
                                       max_iter=max_nfev if max_nfev is not None
                                       else 30 + 2 * n_m, atol=CHI2_TOL)
    lam = unpack(x)
    A, _ = normal(x)
    dof = max(fit.n_real - 2 * n_m - fit.n_linear(n_m), 1)
    s2 = cost(x) / dof
    cov = np.linalg.pinv(A) * s2
    var = np.clip(np.diag(cov), 0.0, None)
    z_std = np.sqrt(var[0::2])
    f_std = np.sqrt(var[1::2]) * wscale / (2 * np.pi)
    # pole (sigma, omega_d) standard deviations by first-order propagation
    z = x[0::2]
    wn = x[1::2] * wscale
    std = np.empty((n_m, 2))
    for r in range(n_m):
        C = cov[2 * r:2 * r + 2, 2 * r:2 * r + 2].copy()
        C[:, 1] *= wscale
        C[1, :] *= wscale
        g_sig = np.array([wn[r], z[r]])
        g_om = np.array([-wn[r] * z[r] / np.sqrt(1 - z[r] ** 2), np.sqrt(1 - z[r] ** 2)])
        std[r] = np.sqrt(max(g_sig @ C @ g_sig, 0.0)), np.sqrt(max(g_om @ C @ g_om, 0.0))
    return Refinement(pole_rad_s=lam, pole_std_rad_s=std, frequency_hz_std=f_std,
                      damping_ratio_std=z_std, cost_reduced=s2,
                      converged=converged, n_channels_used=n_ch)
