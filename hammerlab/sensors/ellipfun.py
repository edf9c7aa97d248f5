"""Complete and incomplete elliptic integrals of the first kind and the Jacobi elliptic
functions of a real argument, with `math` and `numpy` only.

`hammerlab.sensors.elliptic` needs exactly these, and importing `scipy.special` for them
costs about 70 ms of start-up. Notation: parameter ``m = k^2`` (as `scipy.special`),
modulus ``k``, complementary parameter ``m1 = 1 - m`` and modulus ``k' = sqrt(m1)``.
Functions that suffer from cancellation in ``1 - m`` take the complement from the caller
where the caller knows it better (`ellipk_modulus`, ``m1=`` of `ellipj`).

* ``K(m) = pi / (2 AGM(1, k'))`` (Abramowitz & Stegun 17.6); `ellipk_modulus` computes
  ``k' = sqrt((1 - k)(1 + k))`` from the modulus without cancellation, `ellipkm1` takes
  ``p = 1 - m`` as `scipy.special.ellipkm1` does.
* ``F(phi | m) = sin(phi) R_F(cos^2 phi, 1 - m sin^2 phi, 1)`` with Carlson's symmetric
  integral ``R_F`` evaluated by the duplication theorem (B. C. Carlson, *Numerical
  computation of real or complex elliptic integrals*, Numer. Algorithms 10, 1995; the
  seventh-order series of DLMF 19.36.1), ``1 - m sin^2 phi = cos^2 phi + m1 sin^2 phi``;
  reduced to ``phi = n pi/2 + t``, ``|t| <= pi/4``: ``F = n K + F(t)`` (n even) or
  ``(n + sgn t) K - sgn t F(pi/2 - |t|)`` (n odd), so F stays accurate where it is steep
  (``phi`` next to an odd multiple of ``pi/2``, m near 1).
* ``sn, cn, dn, am`` by the descending Landen transformation / AGM scale (A&S 16.4):
  ``a_0 = 1, b_0 = k', c_0 = k``; ``a_{n+1} = (a_n + b_n)/2``, ``b_{n+1} = sqrt(a_n b_n)``,
  ``c_{n+1} = c_n^2 / (4 a_{n+1})`` (= ``(a_n - b_n)/2`` without the cancellation) until
  ``c_N`` is negligible; then ``phi_N = 2^N a_N u`` and
  ``phi_{n-1} = (phi_n + asin((c_n/a_n) sin phi_n)) / 2``, ``am u = phi_0``.
  Where ``c_n/a_n`` is close to 1 (``m`` near 1) the arcsine is taken as
  ``atan2(x, sqrt((1 - x)(1 + x)))`` with ``1 - |x| = b_{n-1}/a_n + (c_n/a_n)
  cos^2 phi_n / (1 + |sin phi_n|)`` (``a_n - c_n = b_{n-1}``), so the rounding of ``x``
  is not amplified near ``x = 1``; ``dn = sqrt(cn^2 + m1 sn^2)`` (no cancellation for any
  m). ``m = 0`` and ``m = 1`` are the circular and hyperbolic limits. Unlike cephes
  (`scipy.special.ellipj`), no power series is used near ``m = 1``: that series is only
  good for small arguments, so scipy is wrong by O(1) beyond a few units of ``u`` once
  ``1 - m < 1e-9``; the AGM scale here holds over any number of periods.

Accuracy (measured against `scipy.special` and mpmath, see tests/test_elliptic.py): K and
F within a few units in the last place; sn, cn, dn within about 1e-15 absolute (times
the size of the argument in periods), which is relative accuracy except close to the
zeros of cn and, for m near 1, where dn is small (about k').
"""

from __future__ import annotations

import math

import numpy as np

from hammerlab.errors import invalid

__all__ = ["agm", "ellipk", "ellipkm1", "ellipk_modulus", "carlson_rf", "ellipkinc",
           "ellipj"]

_HALF_PI = 0.5 * math.pi
# AGM: stop when |a - b|/a <= 2^-27; AGM(a, b) = (a+b)/2 (1 - ((a-b)/(a+b))^2/4 + ...),
# so the neglected part is below 4e-18 of the mean
_AGM_TOL = 2.0 ** -27
# Landen scale: stop at the first c_N/a_N < 2^-30 (level N still applied); the neglected
# level N+1 has c_{N+1}/a_{N+1} ~ (c_N/a_N)^2/4 < 3e-19, which moves am by less than
# 1e-17 of itself
_LANDEN_TOL = 2.0 ** -30
# Carlson R_F: stop when 4^-n Q < |A_n|, Q = (3 r)^(-1/6) max|A_0 - x_0|, which bounds the
# relative error of the fifth-order series by r (Carlson 1995); the seventh-order series
# used is better still
_RF_Q = (3.0 * 2.0 ** -56) ** (-1.0 / 6.0)
# pi in three parts of 27 significant bits or fewer (Cody-Waite): n * part / 2 is exact
# for |n| < 2^26, so the reduction phi - n pi/2 keeps the accuracy of phi
_PI_1 = float.fromhex("0x1.921fb54000000p+1")
_PI_2 = float.fromhex("0x1.10b4610000000p-29")
_PI_3 = float.fromhex("0x1.a62633145c06ep-57")


def agm(a: float, b: float) -> float:
    """Arithmetic-geometric mean of ``a, b >= 0``."""
    if not (a > 0 and b > 0):
        if a == 0 and b >= 0 or b == 0 and a >= 0:
            return 0.0
        raise invalid("agm: need a, b >= 0", value=(a, b))
    if a == math.inf or b == math.inf:
        return math.inf
    a, b = float(a), float(b)
    sqrt, tol = math.sqrt, _AGM_TOL
    while abs(a - b) > tol * a:             # quadratic convergence: a few steps
        a, b = 0.5 * (a + b), sqrt(a) * sqrt(b)
    return 0.5 * (a + b)


def _k_from_agm(g: float) -> float:
    return _HALF_PI / g if g > 0 else math.inf


def ellipk(m: float) -> float:
    """Complete elliptic integral of the first kind ``K(m)``, ``m <= 1``
    (`scipy.special.ellipk`); ``K(1) = inf``. For m near 1 prefer `ellipkm1` or
    `ellipk_modulus`, which avoid forming ``1 - m``."""
    m = float(m)
    if not m <= 1.0:
        raise invalid("ellipk: need a parameter m <= 1", value=m)
    return _k_from_agm(agm(1.0, math.sqrt(1.0 - m)))


def ellipkm1(p: float) -> float:
    """``K(1 - p)``, ``p >= 0`` (`scipy.special.ellipkm1`): accurate for small p."""
    p = float(p)
    if not p >= 0.0:
        raise invalid("ellipkm1: need p >= 0", value=p)
    return _k_from_agm(agm(1.0, math.sqrt(p)))


def ellipk_modulus(k: float) -> tuple[float, float]:
    """``(K(k), K'(k)) = (K(k^2), K(1 - k^2))`` from the modulus ``0 <= k <= 1``, with
    ``k' = sqrt((1 - k)(1 + k))``: accurate for k near 0 and near 1."""
    k = float(k)
    if not 0.0 <= k <= 1.0:
        raise invalid("ellipk_modulus: need a modulus 0 <= k <= 1", value=k)
    kc = math.sqrt((1.0 - k) * (1.0 + k))
    return _k_from_agm(agm(1.0, kc)), _k_from_agm(agm(1.0, k))


def carlson_rf(x: float, y: float, z: float) -> float:
    """Carlson's symmetric integral ``R_F(x, y, z) = 1/2 int_0^inf dt / sqrt((t+x)(t+y)(t+z))``
    for ``x, y, z >= 0``, at most one of them zero (duplication theorem)."""
    x, y, z = float(x), float(y), float(z)
    if not (x >= 0 and y >= 0 and z >= 0):
        raise invalid("carlson_rf: need x, y, z >= 0", value=(x, y, z))
    if (x == 0) + (y == 0) + (z == 0) >= 2:
        return math.inf
    if math.isinf(x) or math.isinf(y) or math.isinf(z):
        return 0.0
    a0 = (x + y + z) / 3.0
    dx, dy = a0 - x, a0 - y
    q = _RF_Q * max(abs(dx), abs(dy), abs(a0 - z))
    a, scale = a0, 1.0                       # scale = 4^-n
    for _ in range(100):
        if q * scale < abs(a):
            break
        sx, sy, sz = math.sqrt(x), math.sqrt(y), math.sqrt(z)
        lam = sx * (sy + sz) + sy * sz
        x, y, z = 0.25 * (x + lam), 0.25 * (y + lam), 0.25 * (z + lam)
        a = 0.25 * (a + lam)
        scale *= 0.25
    X = dx * scale / a
    Y = dy * scale / a
    Z = -(X + Y)
    e2 = X * Y - Z * Z
    e3 = X * Y * Z
    series = (1.0 - e2 / 10.0 + e3 / 14.0 + e2 * e2 / 24.0 - 3.0 * e2 * e3 / 44.0
              - 5.0 * e2 ** 3 / 208.0 + 3.0 * e3 * e3 / 104.0 + e2 * e2 * e3 / 16.0)
    return series / math.sqrt(a)


def ellipkinc(phi: float, m: float, m1: float | None = None) -> float:
    """Incomplete elliptic integral of the first kind ``F(phi | m)`` for real ``phi`` and
    ``0 <= m <= 1`` (`scipy.special.ellipkinc`). ``m1``: ``1 - m`` if the caller knows it
    more accurately than the rounded difference (m near 1)."""
    phi, m = float(phi), float(m)
    m1 = 1.0 - m if m1 is None else float(m1)
    if not 0.0 <= m <= 1.0:
        raise invalid("ellipkinc: need a parameter 0 <= m <= 1", value=m)
    if not math.isfinite(phi):
        if math.isnan(phi):
            return math.nan
        return phi if m < 1.0 else math.nan
    if m == 0.0:
        return phi
    if m1 == 0.0:
        if abs(phi) >= _HALF_PI:
            return math.copysign(math.inf, phi)
        return math.asinh(math.tan(phi))
    # phi = n pi/2 + t with |t| <= pi/4 (t accurate to its own last place):
    #   n even: F = n K + F(t),            F(t) = sin t R_F(cos^2 t, cos^2 t + m1 sin^2 t, 1)
    #   n odd:  F = (n + sgn t) K - sgn t F(pi/2 - |t|),
    #           F(pi/2 - |t|) = cos t R_F(sin^2 t, sin^2 t + m1 cos^2 t, 1)
    # (the multiples of K are summed first, so nothing cancels, and next to the odd
    # multiples of pi/2, where F is steep for m near 1, t is small and exact)
    n = round(phi / _HALF_PI)
    if abs(n) < 2 ** 25:
        t = ((phi - n * (0.5 * _PI_1)) - n * (0.5 * _PI_2)) - n * (0.5 * _PI_3)
    else:
        t = phi - n * _HALF_PI
    s, c = math.sin(t), math.cos(t)
    s2, c2 = s * s, c * c
    if n % 2 == 0:
        f = s * carlson_rf(c2, c2 + m1 * s2, 1.0)
        j = n
    else:
        sgn = 1.0 if t >= 0 else -1.0
        f = -sgn * c * carlson_rf(s2, s2 + m1 * c2, 1.0)
        j = n + int(sgn)
    if j:
        f += j * _k_from_agm(agm(1.0, math.sqrt(m1)))
    return f


def _asin_landen(s: np.ndarray, c: np.ndarray, r: float, one_minus_r: float) -> np.ndarray:
    """``asin(r sin phi)`` from ``s = sin phi``, ``c = cos phi`` and ``0 < r < 1`` with its
    complement ``1 - r`` given exactly: ``1 - |x| = (1 - r) + r c^2 / (1 + |s|)``."""
    s_abs = np.abs(s)
    x = r * s_abs
    one_minus_x = one_minus_r + r * (c * c) / (1.0 + s_abs)
    return np.copysign(np.arctan2(x, np.sqrt(one_minus_x * (1.0 + x))), s)


def ellipj(u, m: float, m1: float | None = None):
    """Jacobi elliptic functions ``(sn, cn, dn, am)(u | m)`` of a real argument (array)
    and a parameter ``0 <= m <= 1`` (`scipy.special.ellipj`). ``m1``: ``1 - m`` if the
    caller knows it more accurately than the rounded difference (m near 1).

    Returns four arrays shaped like ``u`` (numpy scalars for a scalar ``u``).
    """
    u = np.asarray(u, dtype=float)
    m = float(m)
    m1 = 1.0 - m if m1 is None else float(m1)
    if not (0.0 <= m <= 1.0 and 0.0 <= m1 <= 1.0):
        raise invalid("ellipj: need a parameter 0 <= m <= 1 (and m1 = 1 - m)",
                      value=(m, m1))
    if m == 0.0:
        return np.sin(u), np.cos(u), np.ones_like(u)[()], u.copy()[()]
    if m1 == 0.0:
        # m = 1: sn = tanh, cn = dn = sech, am = gd = 2 atan(tanh(u/2)) (no overflow)
        e = np.exp(-np.abs(u))
        sech = 2.0 * e / (1.0 + e * e)
        return np.tanh(u), sech, sech.copy(), 2.0 * np.arctan(np.tanh(0.5 * u))

    # AGM scale: per level n = 1..N the ratio c_n/a_n and its complement b_{n-1}/a_n
    a, b, c = 1.0, math.sqrt(m1), math.sqrt(m)
    levels = []
    for _ in range(64):
        a_next = 0.5 * (a + b)
        c = c * c / (4.0 * a_next)
        levels.append((c / a_next, b / a_next))
        b = math.sqrt(a) * math.sqrt(b)
        a = a_next
        if c < _LANDEN_TOL * a:
            break
    phi = (2.0 ** len(levels) * a) * u
    for r, one_minus_r in reversed(levels):
        s = np.sin(phi)
        if r > 0.5:
            psi = _asin_landen(s, np.cos(phi), r, one_minus_r)
        else:
            psi = np.arcsin(r * s)
        phi = 0.5 * (phi + psi)
    sn, cn = np.sin(phi), np.cos(phi)
    dn = np.sqrt(cn * cn + m1 * (sn * sn))
    return sn, cn, dn, phi[()]
