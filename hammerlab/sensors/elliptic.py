"""Analog elliptic (Cauer) low-pass design: order estimate and zero-pole-gain design.

The same design as ``scipy.signal.ellipord`` / ``scipy.signal.ellip(..., analog=True)``
(tested against them), written here because importing `scipy.signal` pulls in
`scipy.stats` and is a large share of a ``hammerlab run``'s start-up (docs/performance.md),
while the acquisition front end (`hammerlab.sensors.daq`) needs only this one design. It
follows the textbook theory of S. J. Orfanidis, *Lecture Notes on Elliptic Filter
Design* (Rutgers, 2006), with the elliptic integrals and Jacobi functions of
`scipy.special`.

Notation (moduli ``k``; `scipy.special` takes the parameter ``m = k^2``):

* ``K(k)`` complete integral, ``K'(k) = K(k')``, ``k' = sqrt(1 - k^2)``;
* ripple factors ``eps_p = sqrt(10^(Ap/10) - 1)``, ``eps_s = sqrt(10^(As/10) - 1)``;
* selectivity ``k = wp / ws`` and discrimination ``k1 = eps_p / eps_s``.

Degree equation (Orfanidis eq. 15)::

    N K'(k) / K(k) = K'(k1) / K(k1)

`ellipord_analog` takes the smallest integer N at or above the ``N`` it gives for the
required ``k`` and ``k1``. For a given integer N, `ellip_analog_zpk` keeps ``k1`` (the
exact ripples) and solves the degree equation for ``k`` through the nome ``q = exp(-pi K'/K)``:
``q = q1^(1/N)`` and ``k = 4 sqrt(q) [sum_m q^(m(m+1)) / (1 + 2 sum_m q^(m^2))]^2``
(Orfanidis eq. 59, the theta-function form of k; Jacobi). For ``m > 1/2`` the same series
in the complementary nome ``q' = exp(pi^2 / ln q)`` gives ``m'`` directly (then
``m = 1 - m'``), so both ``m`` and ``m'`` are accurate. The ratios ``K/K'`` are ratios of
arithmetic-geometric means, ``K(k)/K'(k) = AGM(1, k) / AGM(1, k')`` with
``k' = sqrt((1 - k)(1 + k))``.

With ``N = 2 L + r`` (``r`` = 0 or 1) and ``u_i = (2 i - 1) / N``, ``i = 1..L``, the
prototype of passband edge 1 rad/s has (Orfanidis eqs. 40-46)::

    zeros   z_i = j / (k cd(u_i K, k))              (and conjugates)
    poles   p_i = j cd((u_i - j v0) K, k)           (and conjugates)
    real    p_0 = j sn(j v0 K, k)                   (odd N only)
    v0      = -(j / N) asn(j / eps_p, k1) / K(k1)

The inverse sn of an imaginary argument is real by Jacobi's imaginary transformation
``sn(j y, k) = j sc(y, k')``: ``v0 = F(atan(1/eps_p), k1') / (N K(k1))``, and with
Carlson's ``F(phi | m) = sin phi R_F(cos^2 phi, 1 - m sin^2 phi, 1)`` and the homogeneity
of ``R_F``, ``F(atan(1/eps_p), k1') = R_F(eps_p^2, eps_p^2 + k1^2, 1 + eps_p^2)`` (no
trigonometry, no ``1 - k1'^2``). Complex
arguments of cd are evaluated by the addition formulas from ``(sn, cn, dn)(x, k)`` and
``(sn, cn, dn)(y, k')``. The gain makes ``|H(0)| = 1`` for odd N and
``1 / sqrt(1 + eps_p^2)`` for even N (the passband starts at a ripple minimum). All
roots and the gain are finally scaled to the passband edge ``wp``.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from scipy.special import agm, ellipj, ellipk, ellipkm1, elliprf

from hammerlab.errors import invalid

__all__ = ["ellipord_analog", "ellip_analog_zpk", "ellipdeg"]


def _ripple_factor(att_db: float) -> float:
    """``sqrt(10^(A/10) - 1)`` for an attenuation ``A`` in dB (accurate for small A)."""
    return math.sqrt(math.expm1(math.log(10.0) * abs(att_db) / 10.0))


@functools.lru_cache(maxsize=64)
def _kk_ratio(k: float) -> float:
    """``K(k) / K'(k) = AGM(1, k) / AGM(1, k')`` (modulus k, 0 < k < 1), accurate for k
    near 0 or 1 (``k' = sqrt((1 - k)(1 + k))``).

    Cached: the bisection of `hammerlab.sensors.daq.antialias_stopband_design_db` asks
    for the ratio of the same selectivity ``wp/ws`` at each of its ~60 steps."""
    return agm(1.0, k) / agm(1.0, math.sqrt((1.0 - k) * (1.0 + k)))


def ellipord_analog(wp: float, ws: float, gpass_db: float, gstop_db: float) -> int:
    """Smallest order of an analog elliptic low-pass with passband edge ``wp``, at most
    ``gpass_db`` ripple in the passband and at least ``gstop_db`` attenuation from ``ws``
    (rad/s or any unit common to both; ``0 < wp < ws``).

    ``N = ceil(K(k) K'(k1) / (K'(k) K(k1)))`` with ``k = wp/ws``, ``k1 = eps_p/eps_s``.
    """
    wp, ws = float(wp), float(ws)
    if not (0 < wp < ws and np.isfinite(ws)):
        raise invalid("elliptic order: need 0 < wp < ws", value=(wp, ws))
    if not (gpass_db != 0 and abs(gstop_db) > abs(gpass_db)):
        raise invalid("elliptic order: need 0 < gpass < gstop (dB)",
                         value=(gpass_db, gstop_db))
    k = wp / ws
    k1 = _ripple_factor(gpass_db) / _ripple_factor(gstop_db)
    return int(math.ceil(_kk_ratio(k) / _kk_ratio(k1)))


def _nome_parameter(q: float) -> float:
    """The parameter ``m = k^2`` of the nome ``0 <= q < 1``:
    ``16 q [sum_{j>=0} q^(j(j+1)) / (1 + 2 sum_{j>=1} q^(j^2))]^4``."""
    num, den = 0.0, 1.0
    for j in range(0, 64):
        t_num = q ** (j * (j + 1))
        t_den = 2.0 * q ** ((j + 1) ** 2)
        num += t_num
        den += t_den
        if t_num < 1e-18 * num and t_den < 1e-18 * den:
            break
    return 16.0 * q * (num / den) ** 4


def _ellipdeg_pair(n: int, k1: float) -> tuple[float, float]:
    """``(m, m')`` of the solution of the degree equation (see `ellipdeg`), ``m' = 1 - m``
    accurate too: the smaller of the two comes from its own nome (``q`` for m, the
    complementary ``q' = exp(pi^2 / ln q)`` for m'), the other by subtraction."""
    log_q = -math.pi / (n * _kk_ratio(k1))          # ln q = ln(q1) / n
    if log_q <= -math.pi:                           # q <= exp(-pi): m <= 1/2
        m = _nome_parameter(math.exp(log_q))
        return m, 1.0 - m
    mc = _nome_parameter(math.exp(math.pi * math.pi / log_q))
    return 1.0 - mc, mc


def ellipdeg(n: int, k1: float) -> float:
    """Solve the degree equation ``n K'(k)/K(k) = K'(k1)/K(k1)`` for the modulus k.

    Via the nome: ``q = q1^(1/n)`` with ``q1 = exp(-pi K'(k1)/K(k1))`` and
    ``k = 4 sqrt(q) [sum_{m>=0} q^(m(m+1)) / (1 + 2 sum_{m>=1} q^(m^2))]^2``
    (for ``k^2 > 1/2`` the same series in the complementary nome gives ``1 - k^2``).
    Returns the parameter ``m = k^2``.
    """
    return _ellipdeg_pair(n, k1)[0]


def _cd_complex(x_scd, y_scd, m: float) -> np.ndarray:
    """``cd(x + j y, k) = cn / dn`` for real ``x`` (array) and ``y``, ``m = k^2``, from
    ``x_scd = (s, c, d) = (sn, cn, dn)(x, k)`` and ``y_scd = (s1, c1, d1) =
    (sn, cn, dn)(y, k')`` (the caller has them already), by the addition formulas::

        cn(x + j y) = (c c1 - j s d s1 d1) / D
        dn(x + j y) = (d c1 d1 - j m s c s1) / D,     D = c1^2 + m s^2 s1^2
    """
    s, c, d = x_scd
    s1, c1, d1 = y_scd
    cn = c * c1 - 1j * s * d * s1 * d1
    dn = d * c1 * d1 - 1j * m * s * c * s1
    return cn / dn


def ellip_analog_zpk(N: int, rp_db: float, rs_db: float, wp: float):
    """Analog elliptic low-pass of order ``N``: ``rp_db`` passband ripple up to ``wp``
    (rad/s), ``rs_db`` minimum stopband attenuation (the stopband edge is what the order
    allows).

    Returns ``(z, p, k)`` of ``H(s) = k prod(s - z) / prod(s - p)``: ``2 floor(N/2)``
    imaginary zeros, ``N`` poles in the left half plane, real gain.
    """
    n = int(N)
    if n != N or n < 1:
        raise invalid("elliptic design: order must be an integer >= 1", value=N)
    wp = float(wp)
    if not (wp > 0 and np.isfinite(wp)):
        raise invalid("elliptic design: need a finite passband edge wp > 0", value=wp)
    eps_p = _ripple_factor(rp_db)
    eps_s = _ripple_factor(rs_db)
    if not (0 < eps_p < eps_s):
        raise invalid("elliptic design: need 0 < rp < rs (dB)", value=(rp_db, rs_db))
    k1 = eps_p / eps_s

    L, r = divmod(n, 2)
    m, mc = _ellipdeg_pair(n, k1)       # k^2 and k'^2 = 1 - k^2
    K = ellipkm1(mc)                    # K(k) from k'^2, accurate as m -> 1
    # v0 = F(atan(1/eps_p), k1') / (N K(k1)), F(...) = R_F(e^2, e^2 + k1^2, 1 + e^2)
    e2 = eps_p * eps_p
    v0 = elliprf(e2, e2 + k1 * k1, 1.0 + e2) / (n * ellipk(k1 * k1))

    u = (2.0 * np.arange(L, 0, -1) - 1.0) / n        # descending: zeros/poles by |imag|
    sn_u, cn_u, dn_u, _ = ellipj(u * K, m)           # (sn, cn, dn)(u K, k)
    s1, c1, d1, _ = ellipj(v0 * K, mc)               # (sn, cn, dn)(v0 K, k')
    cd_u = cn_u / dn_u
    z_half = 1j / (math.sqrt(m) * cd_u)
    # cd(u K - j v0 K): sn is odd, cn and dn are even
    p_half = 1j * _cd_complex((sn_u, cn_u, dn_u), (-s1, c1, d1), m)   # upper half plane

    zeros = np.concatenate([z_half, np.conj(z_half)])
    if r:
        # p0 = j sn(j v0 K, k) = j (j sc(v0 K, k')) = -sc(v0 K, k')
        p0 = -s1 / c1
        poles = np.concatenate([[p0], np.conj(p_half), p_half])
    else:
        poles = np.concatenate([np.conj(p_half), p_half])

    h0 = 1.0 if r else 1.0 / math.sqrt(1.0 + eps_p * eps_p)
    gain = h0 * np.prod(-poles).real / (np.prod(-zeros).real if zeros.size else 1.0)

    return zeros * wp, poles * wp, float(gain * wp ** (poles.size - zeros.size))
