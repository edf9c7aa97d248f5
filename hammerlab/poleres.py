"""Exact linear-system engine: pole-residue transfer functions and their half-sine responses.

A linear time-invariant, single-input system with any number of output channels is held
in pole-residue (partial-fraction) form

    G(s) = D + sum_j R[..., j] / (s - p_j),

with poles ``p_j`` (rad/s, complex; real systems have conjugate pairs with conjugate
residues, or real poles with real residues), residues ``R`` (leading axes = output
channels, unit of the output per unit input per second) and a real direct term ``D``
(unit of the output per unit input). Every stage of the virtual test that is linear
(structure accelerance, accelerometer, charge amplifier, anti-alias filter) is put in
this form and cascaded, so that the sampled response of the whole chain to a hammer
pulse is computed *exactly* (no time-stepping error), see `pulse_response`.

Theory of the pulse response
----------------------------
For one pole ``lambda`` with unit residue, the impulse response is ``e^{lambda t}``; the
response to the half-sine ``sin(Omega tau)``, ``0 <= tau <= T``, ``Omega = pi / T`` is the
convolution ``I(tau) = int_0^tau e^{lambda (tau - u)} sin(Omega u) du``, the solution of
``I' = lambda I + sin(Omega tau)``, ``I(0) = 0``:

    I(tau) = (Omega e^{lambda tau} - Omega cos(Omega tau) - lambda sin(Omega tau))
             / (lambda^2 + Omega^2),                                  0 <= tau <= T,
    I(tau) = e^{lambda (tau - T)} I(T),
    I(T)   = Omega (e^{lambda T} + 1) / (lambda^2 + Omega^2),          tau >= T.

(Check: ``I(0) = 0`` and ``I' - lambda I = sin(Omega tau)``.) If ``lambda = +-i Omega``
(an undamped pole exactly at the pulse frequency) the limit is used. The output is
``y = D f(t) + Re sum_j R_j A I_j(tau)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hammerlab.arrays import readonly as _readonly

from hammerlab.errors import HammerlabError, invalid

__all__ = ["PoleResidue", "pulse_response", "accelerance_terms", "accelerance_columns"]

# Relative closeness of two poles below which they count as one (repeated) pole: the
# partial-fraction form with simple poles is then ill-conditioned.
POLE_COINCIDENCE_RTOL = 1e-9
# |lambda^2 + Omega^2| / (|lambda|^2 + Omega^2) below which the resonant limit of the
# half-sine integral is used. sqrt(machine eps) balances cancellation in the general
# formula against the O(|lambda -+ i Omega| T) error of the limit formula.
RESONANT_LIMIT_RTOL = 1.5e-8



@dataclass(frozen=True)
class PoleResidue:
    """Transfer function ``G(s) = direct + sum_j residues[..., j] / (s - poles[j])``.

    Parameters
    ----------
    poles:
        Shape ``(n,)``, complex, rad/s. Simple (distinct) poles.
    residues:
        Shape ``(..., n)``, complex; the leading axes are output channels. Unit: output
        unit per input unit per second.
    direct:
        Shape ``(...)`` (the channel shape), real; output unit per input unit. The
        high-frequency limit of G.

    The arrays are stored read-only. Operations return new objects.
    """

    poles: np.ndarray
    residues: np.ndarray
    direct: np.ndarray

    def __post_init__(self):
        poles = np.asarray(self.poles, dtype=complex).reshape(-1)
        residues = np.asarray(self.residues, dtype=complex)
        if residues.ndim == 0 or residues.shape[-1] != poles.size:
            raise invalid(f"residues must have last axis of length n_poles={poles.size}",
                             value=residues.shape)
        direct = np.asarray(self.direct)
        if np.iscomplexobj(direct):
            scale = max(1.0, float(np.max(np.abs(direct), initial=0.0)))
            if np.max(np.abs(direct.imag), initial=0.0) > 1e-12 * scale:
                raise invalid("direct term must be real", value=direct)
            direct = direct.real
        direct = np.broadcast_to(direct.astype(float), residues.shape[:-1])
        if not (np.all(np.isfinite(poles)) and np.all(np.isfinite(residues))
                and np.all(np.isfinite(direct))):
            raise invalid("poles, residues and direct term must be finite")
        object.__setattr__(self, "poles", _readonly(poles))
        object.__setattr__(self, "residues", _readonly(residues))
        object.__setattr__(self, "direct", _readonly(direct))

    # ------------------------------------------------------------------ properties
    @property
    def n_poles(self) -> int:
        return int(self.poles.size)

    @property
    def channel_shape(self) -> tuple[int, ...]:
        """Shape of the output channels (the leading axes of ``residues``)."""
        return tuple(self.residues.shape[:-1])

    # ------------------------------------------------------------------ evaluation
    def __call__(self, s) -> np.ndarray:
        """Evaluate G at complex frequencies ``s`` (rad/s); returns shape ``(..., *s.shape)``."""
        s = np.asarray(s, dtype=complex)
        inv = 1.0 / (s[..., None] - self.poles)                  # (*S, n)
        val = np.tensordot(self.residues, inv, axes=([-1], [-1]))  # (..., *S)
        return val + self.direct.reshape(self.direct.shape + (1,) * s.ndim)

    def frequency_response(self, frequency_hz) -> np.ndarray:
        """G(i 2 pi f) for frequencies in Hz; shape ``(..., *f.shape)``."""
        return self(2j * np.pi * np.asarray(frequency_hz, dtype=float))

    # ------------------------------------------------------------------ factories
    @classmethod
    def from_zpk(cls, zeros, poles, gain) -> "PoleResidue":
        """SISO rational ``k prod(s - z) / prod(s - p)`` in pole-residue form.

        Proper (``len(z) <= len(p)``) with simple poles. The residue at ``p_j`` is
        ``k prod_i (p_j - z_i) / prod_{i != j} (p_j - p_i)``; the direct term is ``k`` if
        ``len(z) == len(p)`` and 0 otherwise.
        """
        z = np.atleast_1d(np.asarray(zeros, dtype=complex)).reshape(-1)
        p = np.atleast_1d(np.asarray(poles, dtype=complex)).reshape(-1)
        k = complex(gain)
        if abs(k.imag) > 1e-12 * max(1.0, abs(k)):
            raise invalid("zpk gain must be real", value=gain)
        k = k.real
        if z.size > p.size:
            raise invalid(f"improper transfer function: {z.size} zeros > {p.size} poles")
        _check_distinct(p, "from_zpk")
        diff = p[:, None] - p[None, :]
        np.fill_diagonal(diff, 1.0)
        num = np.prod(p[:, None] - z[None, :], axis=1) if z.size else np.ones(p.size)
        res = k * num / np.prod(diff, axis=1)
        direct = k if z.size == p.size else 0.0
        return cls(p, res, np.float64(direct))

    @classmethod
    def from_state_space(cls, a, b, c, d=None) -> "PoleResidue":
        """Single-input ``x' = A x + B u``, ``y = C x + D u`` by eigendecomposition.

        ``A = V diag(lambda) V^-1`` gives ``R[:, j] = (C V)[:, j] (V^-1 B)[j]``. ``C`` of
        shape (n_out, n) gives channel shape ``(n_out,)``; a 1-D ``C`` gives a scalar
        channel. Requires a diagonalizable A with distinct eigenvalues.
        """
        a = np.atleast_2d(np.asarray(a, dtype=float))
        b = np.asarray(b, dtype=float).reshape(-1)
        c_arr = np.asarray(c, dtype=float)
        scalar_out = c_arr.ndim == 1
        c2 = np.atleast_2d(c_arr)
        lam, v = np.linalg.eig(a)
        _check_distinct(lam, "from_state_space")
        w_b = np.linalg.solve(v, b.astype(complex))
        res = (c2 @ v) * w_b[None, :]
        dd = np.zeros(c2.shape[0]) if d is None else np.asarray(d, dtype=float).reshape(-1)
        dd = np.broadcast_to(dd, (c2.shape[0],))
        if scalar_out:
            return cls(lam, res[0], dd[0])
        return cls(lam, res, dd)

    # ------------------------------------------------------------------ algebra
    def cascade(self, other: "PoleResidue") -> "PoleResidue":
        """Product ``G1(s) G2(s)`` (series connection), assuming no pole is shared.

        Residue of the product at a pole ``p`` of G1 is ``R1(p) G2(p)``, at a pole ``q``
        of G2 it is ``R2(q) G1(q)``; the direct term is ``D1 D2``. Channel shapes are
        broadcast (e.g. a multi-channel structure times a SISO sensor).
        """
        if self.n_poles and other.n_poles:
            scale = np.maximum(np.abs(self.poles)[:, None], np.abs(other.poles)[None, :])
            close = np.abs(self.poles[:, None] - other.poles[None, :]) <= (
                POLE_COINCIDENCE_RTOL * np.maximum(scale, 1.0))
            if np.any(close):
                i, j = np.argwhere(close)[0]
                raise HammerlabError(
                    f"cascade: factors share the pole {self.poles[i]!r} ~ {other.poles[j]!r}; "
                    "the product has a double pole, not representable with simple poles")
        r1 = self.residues * other(self.poles)     # (..., n1) broadcast
        r2 = other.residues * self(other.poles)    # (..., n2)
        shape = np.broadcast_shapes(r1.shape[:-1], r2.shape[:-1])
        r1 = np.broadcast_to(r1, shape + (self.n_poles,))
        r2 = np.broadcast_to(r2, shape + (other.n_poles,))
        return PoleResidue(np.concatenate([self.poles, other.poles]),
                           np.concatenate([r1, r2], axis=-1),
                           self.direct * other.direct)

    def cascade_zpk(self, zeros, poles, gain) -> "PoleResidue":
        """``self.cascade(PoleResidue.from_zpk(zeros, poles, gain))``."""
        return self.cascade(PoleResidue.from_zpk(zeros, poles, gain))

    def scaled(self, factor: float) -> "PoleResidue":
        """``factor * G`` (real factor, e.g. a sensitivity in V per unit)."""
        return PoleResidue(self.poles, self.residues * factor, self.direct * factor)


def _check_distinct(p: np.ndarray, where: str) -> None:
    if p.size < 2:
        return
    diff = np.abs(p[:, None] - p[None, :])
    scale = np.maximum(np.maximum(np.abs(p)[:, None], np.abs(p)[None, :]), 1.0)
    np.fill_diagonal(diff, np.inf)
    if np.any(diff <= POLE_COINCIDENCE_RTOL * scale):
        i, j = np.argwhere(diff <= POLE_COINCIDENCE_RTOL * scale)[0]
        raise invalid(f"{where}: repeated pole {p[i]!r} ~ {p[j]!r}; simple poles required")


# ---------------------------------------------------------------------- accelerance basis
def accelerance_terms(s, poles_rad_s, *, slopes: bool = False):
    """The accelerance terms of modes at the Laplace values ``s`` (rad/s, (n_lines,)):
    ``b1 = s^2 / (s - lambda)`` and ``b2 = s^2 / (s - conj(lambda))`` for each pole
    ``lambda`` of ``poles_rad_s`` (rad/s, (n_poles,)), (n_lines, n_poles) each.

    A mode with the receptance residue ``R`` (m/(N s)) at ``lambda`` has the accelerance
    ``R b1 + conj(R) b2`` ((m/s^2)/N), the form the identification fits and synthesises
    (Ewins 2000, sec. 4.4). A single DOF of mass ``m``, damping ``c`` and stiffness ``k``
    has ``lambda = -zeta w_n + i w_d`` and ``R = 1 / (2 i m w_d)``: ``R b1 + conj(R) b2 =
    s^2 / (m s^2 + c s + k)``, at ``s = i w`` the accelerance ``-w^2 / (k - w^2 m + i w c)``.

    With ``slopes`` also ``d b1 / d lambda = s^2 / (s - lambda)^2`` and ``d b2 / d
    conj(lambda) = s^2 / (s - conj(lambda))^2``: returns ``(b1, b2, db1, db2)``.
    """
    s = np.asarray(s, dtype=complex).reshape(-1)[:, None]
    lam = np.asarray(poles_rad_s, dtype=complex).reshape(-1)[None, :]
    s2 = s * s
    if not slopes:
        return s2 / (s - lam), s2 / (s - np.conj(lam))
    inv1 = 1.0 / (s - lam)             # the reciprocals serve the terms and their slopes
    inv2 = 1.0 / (s - np.conj(lam))
    b1 = s2 * inv1
    b2 = s2 * inv2
    return b1, b2, b1 * inv1, b2 * inv2


def accelerance_columns(s, poles_rad_s) -> np.ndarray:
    """The accelerance of each mode (`accelerance_terms`) as two columns with real
    coefficients, (n_lines, 2 n_poles): ``b1 + b2`` and ``i (b1 - b2)`` per mode, in pole
    order, so that ``Re(R) (b1 + b2) + Im(R) i (b1 - b2) = R b1 + conj(R) b2``."""
    b1, b2 = accelerance_terms(s, poles_rad_s)
    cols = np.empty((b1.shape[0], 2 * b1.shape[1]), complex)
    cols[:, 0::2] = b1 + b2
    cols[:, 1::2] = 1j * (b1 - b2)
    return cols


# ---------------------------------------------------------------------- pulse response
def _half_set(sys: PoleResidue):
    """Poles/residues reduced to one of each conjugate pair, with weights 2 (pairs) or 1.

    ``Re(r z + conj(r) conj(z)) = 2 Re(r z)``: halves the work when the system is real.
    Falls back to the full set (weights 1) if the pairing is not exact. Kept on the
    (immutable) system: a test hits the same system some 30 times.
    """
    cached = sys.__dict__.get("_half_set_cache")
    if cached is None:
        cached = tuple(_readonly(np.asarray(a)) for a in _pair_conjugates(sys))
        object.__setattr__(sys, "_half_set_cache", cached)
    return cached


def _pair_conjugates(sys: PoleResidue):
    """`_half_set` computed."""
    p, r = sys.poles, sys.residues
    n = p.size
    if n == 0:
        return p, r, np.ones(0)
    scale = np.maximum(np.abs(p), 1.0)
    is_real = np.abs(p.imag) <= 1e-12 * scale
    upper = np.flatnonzero(~is_real & (p.imag > 0))
    lower = np.flatnonzero(~is_real & (p.imag < 0))
    if upper.size != lower.size:
        return p, r, np.ones(n)
    used = np.zeros(n, dtype=bool)
    for i in upper:
        d = np.abs(p[lower] - np.conj(p[i]))
        d[used[lower]] = np.inf
        k = lower[np.argmin(d)]
        rtol = 1e-9 * max(np.max(np.abs(r[..., i]), initial=0.0), 1e-300)
        if d.min() > 1e-9 * scale[i] or np.any(np.abs(r[..., k] - np.conj(r[..., i])) > rtol):
            return p, r, np.ones(n)
        used[k] = True
    real_idx = np.flatnonzero(is_real)
    if np.any(np.abs(r[..., real_idx].imag) > 1e-9 * np.maximum(np.abs(r[..., real_idx]), 1e-300)):
        return p, r, np.ones(n)
    keep = np.concatenate([upper, real_idx])
    w = np.concatenate([np.full(upper.size, 2.0), np.ones(real_idx.size)])
    return p[keep], r[..., keep], w


def _half_sine_integral(lam: np.ndarray, omega: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """``I(tau)`` for ``0 <= tau <= T`` (see module docstring); broadcasting arrays.

    lam: poles (rad/s); omega: pi/T (rad/s); tau: time since pulse start (s).
    """
    lam = np.asarray(lam, dtype=complex)
    den = lam * lam + omega * omega
    st, ct = np.sin(omega * tau), np.cos(omega * tau)
    # e^{lambda tau} with tau <= T only: no overflow for stable poles
    general = (omega * np.exp(lam * tau) - omega * ct - lam * st) / np.where(den == 0, 1.0, den)
    near = np.abs(den) <= RESONANT_LIMIT_RTOL * (np.abs(lam) ** 2 + omega * omega)
    if not np.any(near):
        return general
    # resonant limit lambda = i eps Omega (eps = +-1):
    # I = e^{i eps Omega tau} eps [tau - (1 - e^{-2 i eps Omega tau}) / (2 i eps Omega)] / (2i)
    eps = np.where(np.imag(lam) >= 0, 1.0, -1.0)
    le = 1j * eps * omega
    limit = (np.exp(le * tau) * eps * (tau - (1 - np.exp(-2 * le * tau)) / (2 * le)) / 2j)
    return np.where(near, limit, general)


def _as_events(x, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2:
        raise invalid(f"{name} must have shape (hits,) or (hits, events)", value=a.shape)
    return a


#: (poles, dt) -> e^{lambda k dt}, k = 0 .. M-1, of the systems hit most recently: a test
#: or a survey point hits one system a few dozen times, and the exponentials are most of
#: the work of a call (docs/virtual-test.md)
_DECAY_CACHE: dict = {}
_DECAY_CACHE_ENTRIES = 16
#: samples per block of the decay table (`_decay_powers`)
_DECAY_BLOCK = 64


def _decay_powers(lam: np.ndarray, dt: float, m: int) -> np.ndarray:
    """``exp(lam[:, None] * (arange(m) * dt))`` as one real (2n, m) array, real parts over
    imaginary parts: ``Re(c @ z) = [Re c, -Im c] @ [Re z; Im z]`` takes half the
    multiplications of the complex product. Computed once per (poles, dt), sliced,
    read-only."""
    key = (lam.tobytes(), float(dt))
    z = _DECAY_CACHE.get(key)
    if z is None or z.shape[1] < m:
        # e^{lambda (j B + i) dt} = e^{lambda j B dt} e^{lambda i dt}: two short tables of
        # exponentials and one product per sample instead of an exponential per sample;
        # they differ by the rounding of the exponent lambda t (docs/virtual-test.md)
        nb = -(-m // _DECAY_BLOCK)
        hi = np.exp(lam[:, None] * (np.arange(nb) * (_DECAY_BLOCK * dt))[None, :])
        lo = np.exp(lam[:, None] * (np.arange(_DECAY_BLOCK) * dt)[None, :])
        zc = (hi[:, :, None] * lo[:, None, :]).reshape(lam.size, -1)[:, :m]
        z = _readonly(np.concatenate([zc.real, zc.imag], axis=0))
        _DECAY_CACHE.pop(key, None)
        while len(_DECAY_CACHE) >= _DECAY_CACHE_ENTRIES:
            _DECAY_CACHE.pop(next(iter(_DECAY_CACHE)))
        _DECAY_CACHE[key] = z
    return z if z.shape[1] == m else z[:, :m]


def pulse_response(sys: PoleResidue, fs, n_samples, t0_s, amplitude, duration_s,
                   input_weights=None) -> np.ndarray:
    """Exact sampled response of ``sys`` to sums of half-sine force pulses.

    The input of hit ``h`` is ``f_h(t) = sum_e A_he sin(pi (t - t0_he) / T_he)`` for
    ``t0_he <= t <= t0_he + T_he`` (0 elsewhere); the output is sampled at ``t_k = k/fs``,
    ``k = 0 .. n_samples-1``. The result is exact up to rounding (see module docstring):
    no discretization of the convolution.

    Parameters
    ----------
    sys:
        The system, channel shape ``C``.
    fs:
        Sample rate, Hz.
    n_samples:
        Samples per record.
    t0_s, amplitude, duration_s:
        Pulse start time (s, any real, may fall between samples or before 0), amplitude
        (input unit, e.g. N) and contact duration (s, > 0), each of shape
        ``(hits, events)`` or ``(hits,)``. An event with amplitude 0 is absent (its time
        and duration are ignored).
    input_weights:
        Optional ``(hits, K)``, K the last axis of the channel shape ``C = (*C', K)``:
        each hit's output is then the weighted sum over that axis,
        ``y[..., h, :] = sum_k w[h, k] y[..., k, h, :]`` (the inputs of a hit that lands
        off its nominal point: the nominal row and its derivatives along the surface,
        weighted by the hit's offset). Folded into the residues before the decay product,
        which then has K times fewer rows.

    Returns
    -------
    y : ndarray, shape ``(*C, hits, n_samples)`` (``(*C', hits, n_samples)`` with
        ``input_weights``), real, output unit.

    Notes
    -----
    Inside a pulse (few samples) the closed form is evaluated directly. After the pulse
    ``I(t_k) = I(T) e^{lambda delta} z^m`` with ``z = e^{lambda/fs}``, ``delta`` the
    sub-sample gap to the first sample after the pulse and ``m`` the sample count from
    it: one complex product (pulses x poles) @ (poles x samples) plus an integer shift per
    pulse. Only non-negative times enter the exponentials, so strongly damped poles
    underflow to 0 instead of overflowing.
    """
    fs = float(fs)
    n_samples = int(n_samples)
    if not fs > 0:
        raise invalid("sample rate must be > 0", value=fs)
    if n_samples < 1:
        raise invalid("n_samples must be >= 1", value=n_samples)
    t0 = _as_events(t0_s, "t0_s")
    amp = _as_events(amplitude, "amplitude")
    dur = _as_events(duration_s, "duration_s")
    try:
        t0, amp, dur = np.broadcast_arrays(t0, amp, dur)
    except ValueError:
        raise invalid("t0_s, amplitude and duration_s shapes do not match",
                         value=(t0.shape, amp.shape, dur.shape)) from None
    n_hits = t0.shape[0]
    chan = sys.channel_shape
    K = 1
    if input_weights is not None:
        wts = np.asarray(input_weights, dtype=float)
        if not chan or wts.shape != (n_hits, chan[-1]) or not np.all(np.isfinite(wts)):
            raise invalid(f"input_weights must be finite, (hits, {chan[-1] if chan else 0})",
                          value=wts.shape)
        K = chan[-1]
        chan = chan[:-1]
    out = np.zeros((int(np.prod(chan, dtype=int)), n_hits, n_samples))

    hit_idx, ev_idx = np.nonzero(amp != 0)
    if hit_idx.size == 0:
        return out.reshape(chan + (n_hits, n_samples))
    A = amp[hit_idx, ev_idx]
    T = dur[hit_idx, ev_idx]
    s0 = t0[hit_idx, ev_idx]
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(s0))):
        raise invalid("pulse amplitude and start time must be finite")
    if not np.all(np.isfinite(T) & (T > 0)):
        raise invalid("pulse duration must be > 0 for every pulse with amplitude != 0",
                         value=T[~(np.isfinite(T) & (T > 0))][:3])
    omega = np.pi / T
    n_pulse = hit_idx.size

    lam, res, w = _half_set(sys)
    n_chan = int(np.prod(chan, dtype=int))
    res = (res * w).reshape(n_chan * K, lam.size)          # (Cflat K, n)
    direct = sys.direct.reshape(-1)                        # (Cflat K,)
    dt = 1.0 / fs
    # each pulse's weights over the K inputs (its hit's), or None
    pw = None if input_weights is None else wts[hit_idx]   # (P, K)

    # ---- samples inside each pulse: k with 0 <= k dt - t0 <= T
    k_first = np.ceil(s0 * fs).astype(np.int64)
    k_first += (k_first * dt - s0 < 0)                     # guard rounding
    k_first -= ((k_first - 1) * dt - s0 >= 0)
    k_after = np.floor((s0 + T) * fs).astype(np.int64) + 1  # first k with k dt - t0 > T
    k_after -= ((k_after - 1) * dt - s0 > T)
    k_after += (k_after * dt - s0 <= T)
    n_in = np.maximum(k_after - k_first, 0)
    L = int(n_in.max(initial=0))
    if L > 0:
        kk = k_first[:, None] + np.arange(L)[None, :]      # (P, L)
        valid = (np.arange(L)[None, :] < n_in[:, None]) & (kk >= 0) & (kk < n_samples)
        tau = np.clip(kk * dt - s0[:, None], 0.0, T[:, None])  # (P, L)
        force = A[:, None] * np.sin(omega[:, None] * tau)
        if lam.size:
            I_in = _half_sine_integral(lam[None, None, :], omega[:, None, None],
                                       tau[:, :, None])   # (P, L, n)
            y_in = np.einsum("cn,pln->cpl", res, I_in).real * A[None, :, None]
        else:
            y_in = np.zeros((res.shape[0], n_pulse, L))
        y_in += direct[:, None, None] * force[None]
        if pw is not None:                                 # (Cflat K, P, L) -> (Cflat, P, L)
            y_in = np.einsum("ckpl,pk->cpl", y_in.reshape(n_chan, K, n_pulse, L), pw)
        y_in *= valid[None]
        for p in range(n_pulse):
            v = valid[p]
            if np.any(v):
                out[:, hit_idx[p], kk[p, v]] += y_in[:, p, v]

    # ---- free decay after each pulse
    if lam.size:
        start = np.maximum(k_after, 0)                     # first sample index used
        delta = start * dt - s0 - T                        # >= 0 (> 0 if k_after >= 0)
        keep = start < n_samples
        if np.any(keep):
            den = lam[None, :] ** 2 + omega[:, None] ** 2
            I_T = omega[:, None] * (np.exp(lam[None, :] * T[:, None]) + 1) / np.where(
                den == 0, 1.0, den)
            near = np.abs(den) <= RESONANT_LIMIT_RTOL * (
                np.abs(lam[None, :]) ** 2 + omega[:, None] ** 2)
            if np.any(near):
                eps = np.where(lam.imag >= 0, 1.0, -1.0)[None, :]
                I_T = np.where(near, 0.5j * eps * T[:, None], I_T)
            coef = A[:, None] * I_T * np.exp(lam[None, :] * delta[:, None])  # (P, n)
            # all n_samples columns (the cached array whole, contiguous: a sliced one
            # costs BLAS a copy); each pulse uses the first n_samples - start of them
            m_max = n_samples
            z_pow = _decay_powers(lam, dt, m_max)                            # (2n, M)
            rows = np.flatnonzero(keep)
            if pw is None:
                c = res[:, None, :] * coef[None, rows, :]
            else:                                          # sum_k w_pk r_ckn, per pulse
                c = np.einsum("ckn,pk->cpn", res.reshape(n_chan, K, lam.size),
                              pw[rows]) * coef[None, rows, :]
            c = c.reshape(-1, lam.size)
            big = np.concatenate([c.real, -c.imag], axis=1) @ z_pow          # Re(c @ z)
            big = big.reshape(n_chan, rows.size, m_max)
            for q, p in enumerate(rows):
                m = n_samples - start[p]
                out[:, hit_idx[p], start[p]:] += big[:, q, :m]
    return out.reshape(chan + (n_hits, n_samples))
