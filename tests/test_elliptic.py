"""The scipy.signal-free analog elliptic design against scipy.signal, and its
scipy.special-free elliptic functions (`hammerlab.sensors.ellipfun`) against scipy.special
(scipy is allowed in tests; mpmath, where installed, is the reference where scipy itself
is off)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal, special

from hammerlab.sensors import daq as daqmod
from hammerlab.sensors import ellipfun as ef
from hammerlab.sensors import elliptic as ellmod
from hammerlab.sensors.elliptic import ellip_analog_zpk, ellipdeg, ellipord_analog

# agreement with scipy: rounding of two different evaluations of the same functions
ROOT_RTOL = 1e-9
RESPONSE_RTOL = 1e-9

TWO_PI = 2 * np.pi
# (wp, ws, gpass dB, gstop dB): the default DAQ plan first, then others
ORDER_SPECS = [
    (TWO_PI * 1600, TWO_PI * 2048, 0.05, 100.0),
    (TWO_PI * 1600, TWO_PI * 2048, 0.05, 104.0),
    (TWO_PI * 800, TWO_PI * 1024, 0.1, 90.0),
    (TWO_PI * 1000, TWO_PI * 1280, 0.01, 120.0),
    (1.0, 1.5, 1.0, 40.0),
    (1.0, 1.05, 0.5, 60.0),
    (1.0, 2.0, 3.0, 20.0),
    (1.0, 10.0, 1.0, 10.0),
    (10.0, 11.0, 0.1, 80.0),
    (5.0, 6.0, 0.2, 30.0),
]


@pytest.mark.parametrize("wp, ws, gpass, gstop", ORDER_SPECS)
def test_order_equals_scipy(wp, ws, gpass, gstop):
    assert ellipord_analog(wp, ws, gpass, gstop) == \
        signal.ellipord(wp, ws, gpass, gstop, analog=True)[0]


def test_order_equals_scipy_random_specs():
    rng = np.random.default_rng(1)
    orders = set()
    for _ in range(2000):
        wp = 10 ** rng.uniform(-2, 4)
        ws = wp * (1 + 10 ** rng.uniform(-3, 1))
        gpass = 10 ** rng.uniform(-3, 0.5)
        gstop = gpass + 10 ** rng.uniform(0, 2.3)
        n = ellipord_analog(wp, ws, gpass, gstop)
        assert n == signal.ellipord(wp, ws, gpass, gstop, analog=True)[0]
        orders.add(n)
    assert {1, 2, 3, 4, 5, 11} <= orders       # even and odd orders covered


def test_default_daq_plan_order_and_design_attenuation():
    daq = daqmod.DEFAULT_DAQ
    wp, ws = TWO_PI * daq.bandwidth_hz, TWO_PI * daq.nyquist_hz
    n = signal.ellipord(wp, ws, 0.05, 100.0, analog=True)[0]
    assert daqmod.antialias_order(daq) == n == 11

    # the bisection of antialias_stopband_design_db, redone with scipy's ellipord
    lo, hi = 100.0, 200.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        ok = signal.ellipord(wp, ws, 0.05, mid, analog=True)[0] <= n
        lo, hi = (mid, hi) if ok else (lo, mid)
    assert daqmod.antialias_stopband_design_db(daq) == pytest.approx(lo, rel=1e-12)


def _sorted(r):
    r = np.asarray(r, dtype=complex)
    return r[np.lexsort((r.imag, r.real))]


def _response(z, p, k, w):
    s = 1j * w[:, None]
    num = np.prod(s - np.asarray(z)[None, :], axis=1) if len(z) else np.ones(w.size)
    return k * num / np.prod(s - np.asarray(p)[None, :], axis=1)


DESIGNS = [(n, rp, rs, wp)
           for n in (1, 2, 3, 4, 5, 6, 7, 8, 10, 11, 12, 13)
           for rp, rs in ((0.05, 104.0965889468545), (0.05, 100.0), (0.5, 40.0),
                          (1.0, 60.0), (3.0, 20.0), (0.01, 120.0))
           for wp in (1.0, TWO_PI * 1600)
           # not: order >= 10 with 3 dB / 20 dB, a transition band < 2e-5 wp, so sharp that
           # rounding the roots (1e-16) alone moves the response at wp by ~1e-9
           if not (n >= 10 and rs <= 20.0)]


@pytest.mark.parametrize("n, rp, rs, wp", DESIGNS)
def test_zpk_equals_scipy(n, rp, rs, wp):
    z0, p0, k0 = signal.ellip(n, rp, rs, wp, btype="low", analog=True, output="zpk")
    z, p, k = ellip_analog_zpk(n, rp, rs, wp)
    assert len(z) == len(z0) == 2 * (n // 2) and len(p) == len(p0) == n
    if len(z):
        np.testing.assert_allclose(_sorted(z), _sorted(z0), rtol=ROOT_RTOL, atol=0)
    np.testing.assert_allclose(_sorted(p), _sorted(p0), rtol=ROOT_RTOL, atol=0)
    assert k == pytest.approx(k0, rel=ROOT_RTOL)
    # same order as scipy too, so PoleResidue.from_zpk sums in the same order
    if len(z):
        np.testing.assert_allclose(z, z0, rtol=ROOT_RTOL, atol=0)
    np.testing.assert_allclose(p, p0, rtol=ROOT_RTOL, atol=0)

    w = wp * np.logspace(-3, 3, 2001)
    h0, h = _response(z0, p0, k0, w), _response(z, p, k, w)
    # relative, floored at the stopband level (the response has exact zeros there)
    floor = 10 ** (-rs / 20)
    assert np.all(np.abs(h - h0) <= RESPONSE_RTOL * np.maximum(np.abs(h0), floor))
    # the design itself: ripple at the passband edge, rs in the stopband
    assert abs(_response(z, p, k, np.array([wp]))[0]) == pytest.approx(
        10 ** (-rp / 20), rel=1e-9)


def test_dc_gain_convention():
    for n in (4, 5):
        z, p, k = ellip_analog_zpk(n, 0.5, 50.0, 3.0)
        h_dc = abs(_response(z, p, k, np.array([0.0]))[0])
        eps_p2 = 10 ** (0.05) - 1
        assert h_dc == pytest.approx(1.0 if n % 2 else 1 / np.sqrt(1 + eps_p2), rel=1e-12)


def test_ellipdeg_solves_degree_equation():
    from scipy.special import ellipk, ellipkm1
    for n, k1 in ((11, 1e-6), (4, 1e-2), (2, 0.3), (1, 0.5)):
        m = ellipdeg(n, k1)
        lhs = n * ellipkm1(m) / ellipk(m)
        rhs = ellipkm1(k1 ** 2) / ellipk(k1 ** 2)
        assert lhs == pytest.approx(rhs, rel=1e-12)


def test_antialias_filter_matches_scipy_design():
    daq = daqmod.DEFAULT_DAQ
    from hammerlab.poleres import PoleResidue
    rs = daqmod.antialias_stopband_design_db(daq)
    ref = PoleResidue.from_zpk(*signal.ellip(11, 0.05, rs, TWO_PI * 1600, analog=True,
                                             output="zpk"))
    got = daqmod.antialias_filter(daq)
    np.testing.assert_allclose(got.poles, ref.poles, rtol=ROOT_RTOL)
    np.testing.assert_allclose(got.residues, ref.residues, rtol=1e-8)


@pytest.mark.parametrize("args", [(1.0, 1.0, 0.1, 40.0), (2.0, 1.0, 0.1, 40.0),
                                  (1.0, 2.0, 1.0, 0.5), (1.0, 2.0, 0.0, 40.0)])
def test_order_bad_specs(args):
    with pytest.raises(ValueError):
        ellipord_analog(*args)


@pytest.mark.parametrize("args", [(0, 0.1, 40.0, 1.0), (2.5, 0.1, 40.0, 1.0),
                                  (3, 1.0, 0.5, 1.0), (3, 0.1, 40.0, -1.0)])
def test_design_bad_specs(args):
    with pytest.raises(ValueError):
        ellip_analog_zpk(*args)


# ---------------------------------------------------------------------------------------
# hammerlab.sensors.ellipfun (the scipy.special-free K, F, sn/cn/dn) against scipy.special
# (and, where scipy itself is off, against mpmath if it is installed)
# ---------------------------------------------------------------------------------------

EPS = np.finfo(float).eps
# K, K': ratios of AGMs, a few ulp (measured max 5.6e-16 against scipy and mpmath)
K_RTOL = 1e-15
# F against scipy: relative, plus scipy's own error where F is steep (phi next to an odd
# multiple of pi/2, m near 1), rounding of phi times dF/dphi (measured 4 eps at most)
F_RTOL = 2e-15
F_PHI_ULPS = 8.0
# F against mpmath: relative (measured max 5.6e-16)
F_MP_RTOL = 1.5e-15
# sn, cn, dn, am: absolute, growing with the argument (the amplitude is computed to about
# an ulp of u): measured max 1.2 eps (1 + |u|) against mpmath, and up to 4.8 eps (1 + |u|)
# for sn, cn, am against scipy
J_ATOL_PER_U = 6 * EPS
# scipy's dn is the less accurate one (6.3 eps (1 + |u|) at m = 0.03, 60 eps (1 + |u|) at
# 1 - m = 2.5e-7, where ours is within 0.5 and 1 eps (1 + |u|) of mpmath): against scipy
# dn gets 2 J_ATOL_PER_U / sqrt(k')
# designs: this module against the same formulas through scipy.special, relative per root
# and gain; only as close as scipy.special's 1 - m allows (`test_zpk_sharp_designs`)
DESIGN_RTOL = 1e-12

M_GRID = np.unique(np.concatenate([
    [0.0, 5e-324, 1e-300, 1e-100, 1e-12, 0.5, 1 - 1e-12, 1 - 2 ** -52],
    np.logspace(-16, -1, 31),
    np.linspace(0, 1, 401)[1:-1],
    1 - np.logspace(-16, -1, 31),
]))


def test_ellipk_matches_scipy():
    for m in np.concatenate([M_GRID, -np.logspace(-6, 6, 25)]):
        assert ef.ellipk(m) == pytest.approx(special.ellipk(m), rel=K_RTOL, abs=0), m
    p = np.concatenate([np.logspace(-300, 0, 301), 1 - M_GRID[M_GRID < 1]])
    for pi_ in p:
        assert ef.ellipkm1(pi_) == pytest.approx(special.ellipkm1(pi_), rel=K_RTOL, abs=0)
    assert ef.ellipk(0.0) == np.pi / 2 and ef.ellipkm1(1.0) == np.pi / 2
    assert ef.ellipk(1.0) == np.inf and ef.ellipkm1(0.0) == np.inf


def test_ellipk_modulus_matches_scipy():
    ks = np.unique(np.concatenate([np.linspace(0, 1, 1001), np.logspace(-150, -1, 150),
                                   1 - np.logspace(-16, -1, 46)]))
    for k in ks:
        K, Kp = ef.ellipk_modulus(k)
        kc2 = (1 - k) * (1 + k)           # scipy given the accurate complement too
        # (k >= 1e-150: k^2 is not subnormal)
        assert K == pytest.approx(special.ellipkm1(kc2), rel=K_RTOL, abs=0), k
        assert Kp == pytest.approx(special.ellipkm1(k * k), rel=K_RTOL, abs=0), k


def test_kk_ratio_matches_scipy():
    for k in np.concatenate([np.linspace(0.001, 0.999, 999), np.logspace(-12, -3, 37),
                             1 - np.logspace(-12, -3, 37)]):
        ref = special.ellipkm1((1 - k) * (1 + k)) / special.ellipkm1(k * k)
        assert ellmod._kk_ratio(float(k)) == pytest.approx(ref, rel=2 * K_RTOL, abs=0)


@pytest.mark.parametrize("bad", [1.5, np.nan])
def test_ellipk_domain(bad):
    with pytest.raises(ValueError):
        ef.ellipk(bad)
    with pytest.raises(ValueError):
        ef.ellipkm1(-bad)


def test_carlson_rf_values():
    # Carlson (1995), section 3: R_F(1, 2, 0) and R_F(2, 3, 4); and closed forms
    assert ef.carlson_rf(1, 2, 0) == pytest.approx(1.3110287771461, rel=1e-13)
    assert ef.carlson_rf(2, 3, 4) == pytest.approx(0.58408284167715, rel=1e-13)
    for x in (1e-300, 1e-10, 0.3, 1.0, 7.0, 1e200):
        assert ef.carlson_rf(x, x, x) == pytest.approx(x ** -0.5, rel=2 * EPS)
        assert ef.carlson_rf(0, x, x) == pytest.approx(np.pi / 2 / np.sqrt(x), rel=2 * EPS)
    # symmetric, and R_F(0, 1 - m, 1) = K(m)
    ref = ef.carlson_rf(0.2, 3.0, 1.5)
    for args in ((3.0, 1.5, 0.2), (1.5, 0.2, 3.0), (0.2, 1.5, 3.0)):
        assert ef.carlson_rf(*args) == pytest.approx(ref, rel=2 * EPS)
    for m in M_GRID[M_GRID < 1]:
        assert ef.carlson_rf(0.0, 1.0 - m, 1.0) == pytest.approx(special.ellipk(m),
                                                                 rel=K_RTOL)
    assert ef.carlson_rf(0, 0, 1) == np.inf
    with pytest.raises(ValueError):
        ef.carlson_rf(-1.0, 1.0, 1.0)


PHI_GRID = np.unique(np.concatenate([
    np.linspace(-20, 20, 401), np.logspace(-300, 1, 61), -np.logspace(-20, 1, 22),
    np.pi / 2 * np.array([1, 1 - 1e-8, 1 - 1e-12, 1 + 1e-12, 2, 3, -1, -3, 5, 7, 21,
                          2 - 1e-9, 0.5, 1.5, 1001])]))


def test_ellipkinc_matches_scipy():
    worst = 0.0
    for m in np.union1d(M_GRID[::2], [0.0, 1e-12, 1 - 1e-12, 1 - 2 ** -52, 1.0]):
        m1 = 1.0 - m
        for phi, ref in zip(PHI_GRID, special.ellipkinc(PHI_GRID, m)):
            got = ef.ellipkinc(phi, m)
            if m == 1.0 and abs(phi) >= np.pi / 2:
                # scipy returns +inf for either sign there; F is odd
                assert got == np.copysign(np.inf, phi)
                continue
            slope = 1.0 / np.sqrt(np.cos(phi) ** 2 + m1 * np.sin(phi) ** 2)    # dF/dphi
            tol = F_RTOL * abs(ref) + F_PHI_ULPS * EPS * abs(phi) * slope
            assert abs(got - ref) <= tol, (phi, m, got, ref)
            if tol > 0:
                worst = max(worst, abs(got - ref) / tol)
            else:
                assert got == ref
    assert worst > 0.01                  # the comparison is not vacuous


def test_ellipkinc_matches_mpmath():
    mp = pytest.importorskip("mpmath")
    mp.mp.dps = 40
    for m in (1e-300, 1e-12, 1e-6, 0.1, 0.5, 0.9, 1 - 1e-6, 1 - 1e-9, 1 - 1e-12,
              1 - 2 ** -52):
        for phi in PHI_GRID[::3]:
            ref = float(mp.ellipf(mp.mpf(phi), mp.mpf(m)))
            assert ef.ellipkinc(phi, m) == pytest.approx(ref, rel=F_MP_RTOL, abs=1e-300)


def test_ellipkinc_special_values():
    assert ef.ellipkinc(0.7, 0.0) == 0.7
    assert ef.ellipkinc(0.7, 1.0) == pytest.approx(np.arcsinh(np.tan(0.7)), rel=EPS)
    for m in (0.3, 0.9):
        K = ef.ellipk(m)
        assert ef.ellipkinc(np.pi / 2, m) == pytest.approx(K, rel=K_RTOL)
        assert ef.ellipkinc(-5 * np.pi / 2, m) == pytest.approx(-5 * K, rel=K_RTOL)
    assert ef.ellipkinc(np.inf, 0.5) == np.inf
    with pytest.raises(ValueError):
        ef.ellipkinc(0.5, 1.2)


def test_v0_integral_form_matches_scipy():
    # elliptic.py: F(atan(1/eps_p) | 1 - k1^2) = R_F(eps_p^2, eps_p^2 + k1^2, 1 + eps_p^2)
    for rp in (1e-3, 0.01, 0.05, 0.5, 1.0, 3.0):
        for rs in (20.0, 40.0, 60.0, 100.0, 104.0965889468545, 150.0):
            e = ellmod._ripple_factor(rp)
            k1 = e / ellmod._ripple_factor(rs)
            if k1 >= 1:
                continue
            got = ef.carlson_rf(e * e, e * e + k1 * k1, 1 + e * e)
            ref = special.ellipkinc(np.arctan(1 / e), 1 - k1 * k1)
            # scipy forms 1 - (1 - k1^2) sin^2: for k1 ~ 1e-6 its k1^2 is rounded to 1e-4
            assert got == pytest.approx(ref, rel=1e-13), (rp, rs)
            assert got == pytest.approx(ef.ellipkinc(np.arctan(1 / e), 1 - k1 * k1,
                                                     m1=k1 * k1), rel=4 * EPS)


def _j_scale(u):
    return J_ATOL_PER_U * (1 + np.abs(u))


def _j_grid(K):
    return np.concatenate([np.linspace(-5 * K, 5 * K, 1001), K * np.arange(-5, 6),
                           [1e-300, -1e-10, 1e-5]])


# scipy's ellipj switches to a power series in 1 - m once 1 - m < 1e-9, and that series
# is only good for small arguments (off by more than 6 eps (1 + |u|) beyond |u| ~ 5, by
# O(1) beyond u ~ 20); compare there with scipy on |u| <= 4 only, and over several
# periods with mpmath
SCIPY_J_SERIES = 1e-9


def test_ellipj_matches_scipy():
    for m in M_GRID:
        K = special.ellipk(m)
        u = _j_grid(K) if 1 - m > SCIPY_J_SERIES else np.linspace(-4, 4, 801)
        got = ef.ellipj(u, m)
        ref = special.ellipj(u, m)
        for name, g, r in zip(("sn", "cn", "dn", "am"), got, ref):
            assert g.shape == u.shape
            tol = _j_scale(u) * (2 / (1 - m) ** 0.25 if name == "dn" else 1.0)
            err = np.abs(g - r)
            assert np.all(err <= tol), (name, m, np.max(err / tol))


def test_ellipj_matches_mpmath_near_m_1():
    mp = pytest.importorskip("mpmath")
    mp.mp.dps = 40
    for m in (0.5, 0.9, 1 - 1e-6, 1 - 1e-9, 1 - 1e-10, 1 - 1e-12, 1 - 2 ** -52):
        K = float(mp.ellipk(mp.mpf(m)))
        u = np.concatenate([np.linspace(-5 * K, 5 * K, 121), K * np.arange(-5, 6)])
        got = ef.ellipj(u, m)
        M = mp.mpf(m)
        for name, g in zip(("sn", "cn", "dn"), got):
            ref = np.array([float(mp.ellipfun(name, mp.mpf(x), m=M)) for x in u])
            assert np.all(np.abs(g - ref) <= _j_scale(u)), (name, m)


def test_ellipj_complement_argument():
    # m = 1 - d with d known exactly: m1=d gives the functions of the exact parameter
    mp = pytest.importorskip("mpmath")
    mp.mp.dps = 40
    for d in (1e-20, 1e-13, 3e-9):
        m = 1.0 - d                             # rounded
        M = 1 - mp.mpf(d)
        K = float(mp.ellipk(M))
        u = np.linspace(-3 * K, 3 * K, 61)
        got = ef.ellipj(u, m, m1=d)
        for name, g in zip(("sn", "cn", "dn"), got):
            ref = np.array([float(mp.ellipfun(name, mp.mpf(x), m=M)) for x in u])
            assert np.all(np.abs(g - ref) <= _j_scale(u)), (name, d)


def test_ellipj_identities_and_shapes():
    rng = np.random.default_rng(3)
    for m in M_GRID[::7]:
        u = rng.uniform(-30, 30, (4, 50))
        sn, cn, dn, am = ef.ellipj(u, m)
        assert sn.shape == cn.shape == dn.shape == am.shape == u.shape
        np.testing.assert_allclose(sn ** 2 + cn ** 2, 1, rtol=0, atol=4 * EPS)
        np.testing.assert_allclose(dn ** 2 + m * sn ** 2, 1, rtol=0, atol=4 * EPS)
        np.testing.assert_array_equal(np.sin(am), sn)
        # odd / even
        s2, c2, d2, a2 = ef.ellipj(-u, m)
        np.testing.assert_array_equal(s2, -sn)
        np.testing.assert_array_equal(c2, cn)
        np.testing.assert_array_equal(d2, dn)
    s, c, d, a = ef.ellipj(0.4, 0.3)
    assert np.ndim(s) == np.ndim(c) == np.ndim(d) == np.ndim(a) == 0
    # limits: circular and hyperbolic, no overflow far out
    u = np.array([-800.0, -2.0, 0.0, 0.5, 30.0, 800.0])
    s, c, d, a = ef.ellipj(u, 0.0)
    np.testing.assert_array_equal(s, np.sin(u))
    np.testing.assert_array_equal(d, 1.0)
    with np.errstate(over="raise", invalid="raise"):
        s, c, d, a = ef.ellipj(u, 1.0)
    np.testing.assert_allclose(s, np.tanh(u), rtol=EPS)
    with np.errstate(over="ignore"):
        np.testing.assert_allclose(c, 1 / np.cosh(u), rtol=2 * EPS, atol=0)
        np.testing.assert_allclose(a, np.arctan(np.sinh(u)), rtol=2 * EPS, atol=0)
    np.testing.assert_array_equal(c, d)
    for bad in (-0.1, 1.1, np.nan):
        with pytest.raises(ValueError):
            ef.ellipj(u, bad)


def _zpk_scipy_special(n, rp, rs, wp):
    """The former `ellip_analog_zpk` (the same formulas through scipy.special)."""
    eps_p = np.sqrt(10 ** (rp / 10) - 1)
    eps_s = np.sqrt(10 ** (rs / 10) - 1)
    k1 = eps_p / eps_s
    m1 = k1 * k1
    q = np.exp(-np.pi * special.ellipkm1(m1) / special.ellipk(m1) / n)
    j = np.arange(64)
    m = 16 * q * (np.sum(q ** (j * (j + 1))) / (1 + 2 * np.sum(q ** ((j + 1) ** 2)))) ** 4
    K = special.ellipk(m)
    v0 = special.ellipkinc(np.arctan(1 / eps_p), 1 - m1) / (n * special.ellipk(m1))
    L, r = divmod(n, 2)
    x = (2.0 * np.arange(L, 0, -1) - 1.0) / n * K
    s, c, d, _ = special.ellipj(x, m)
    s1, c1, d1, _ = special.ellipj(v0 * K, 1 - m)
    z_half = 1j / (np.sqrt(m) * c / d)
    p_half = 1j * (c * c1 + 1j * s * d * s1 * d1) / (d * c1 * d1 + 1j * m * s * c * s1)
    zeros = np.concatenate([z_half, np.conj(z_half)])
    poles = np.concatenate([np.atleast_1d(-s1 / c1)[:r], np.conj(p_half), p_half])
    h0 = 1.0 if r else 1 / np.sqrt(1 + eps_p ** 2)
    gain = h0 * np.prod(-poles).real / (np.prod(-zeros).real if zeros.size else 1.0)
    return zeros * wp, poles * wp, gain * wp ** (poles.size - zeros.size)


RIPPLES = ((0.05, 104.0965889468545), (0.05, 100.0), (0.01, 120.0), (0.1, 80.0),
           (0.5, 40.0), (1.0, 60.0), (0.2, 30.0), (1e-3, 150.0), (3.0, 20.0))


def _max_rel(a, b):
    err = abs(a[2] / b[2] - 1)
    for x, y in zip(a[:2], b[:2]):
        if len(y):
            err = max(err, np.max(np.abs(np.asarray(x) - y) / np.abs(y)))
    return err


def _mc(n, rp, rs):
    return ellmod._ellipdeg_pair(n, ellmod._ripple_factor(rp) / ellmod._ripple_factor(rs))[1]


@pytest.mark.parametrize("n", range(1, 13))
def test_zpk_equals_scipy_special_design(n):
    for rp, rs in RIPPLES:
        if _mc(n, rp, rs) < 1e-3:
            continue                     # test_zpk_sharp_designs
        for wp in (1.0, TWO_PI * 1600):
            got = ellip_analog_zpk(n, rp, rs, wp)
            ref = _zpk_scipy_special(n, rp, rs, wp)
            assert len(got[0]) == len(ref[0]) and len(got[1]) == len(ref[1])
            assert _max_rel(got, ref) <= DESIGN_RTOL, (n, rp, rs, wp)


def _zpk_mpmath(mp, n, rp, rs):
    """The design at 40 digits (the same formulas, mpmath's functions)."""
    eps_p = mp.sqrt(mp.expm1(mp.log(10) * mp.mpf(rp) / 10))
    eps_s = mp.sqrt(mp.expm1(mp.log(10) * mp.mpf(rs) / 10))
    k1 = eps_p / eps_s
    q = mp.exp(-mp.pi * mp.ellipk(1 - k1 ** 2) / mp.ellipk(k1 ** 2) / n)
    k = (mp.jtheta(2, 0, q) / mp.jtheta(3, 0, q)) ** 2
    m = k * k
    K = mp.ellipk(m)
    v0 = mp.ellipf(mp.atan(1 / eps_p), 1 - k1 ** 2) / (n * mp.ellipk(k1 ** 2))
    L, r = divmod(n, 2)
    zs = [1j / (k * mp.ellipfun("cd", mp.mpf(2 * i - 1) / n * K, m=m))
          for i in range(L, 0, -1)]
    ps = [1j * mp.ellipfun("cd", (mp.mpf(2 * i - 1) / n - 1j * v0) * K, m=m)
          for i in range(L, 0, -1)]
    zeros = zs + [mp.conj(z) for z in zs]
    poles = (([-mp.ellipfun("sc", v0 * K, m=1 - m)] if r else [])
             + [mp.conj(p) for p in ps] + ps)
    h0 = 1 if r else 1 / mp.sqrt(1 + eps_p ** 2)
    gain = h0 * mp.re(mp.fprod([-p for p in poles])) / (
        mp.re(mp.fprod([-z for z in zeros])) if zeros else 1)
    return (np.array([complex(z) for z in zeros]), np.array([complex(p) for p in poles]),
            float(gain))


@pytest.mark.parametrize("n", range(1, 13))
def test_zpk_matches_mpmath_design(n):
    mp = pytest.importorskip("mpmath")
    mp.mp.dps = 40
    for rp, rs in RIPPLES:
        got = ellip_analog_zpk(n, rp, rs, 1.0)
        assert _max_rel(got, _zpk_mpmath(mp, n, rp, rs)) <= DESIGN_RTOL, (n, rp, rs)


def test_zpk_sharp_designs():
    # 3 dB / 20 dB from order 7 on: k' = sqrt(1 - m) < 0.04. scipy.special is handed the
    # parameter m only, so its 1 - m (down to 1.7e-6 at order 12) keeps few digits and the
    # former design was off by up to 2e-10; the complementary nome gives 1 - m in full
    mp = pytest.importorskip("mpmath")
    mp.mp.dps = 40
    sharp = [(n, rp, rs) for n in range(1, 13) for rp, rs in RIPPLES if _mc(n, rp, rs) < 1e-3]
    assert len(sharp) >= 4
    for n, rp, rs in sharp:
        got = ellip_analog_zpk(n, rp, rs, 1.0)
        ref = _zpk_mpmath(mp, n, rp, rs)
        assert _max_rel(got, ref) <= DESIGN_RTOL, (n, rp, rs)
        # and the scipy.special design is off by about the rounding of 1 - m
        assert _max_rel(_zpk_scipy_special(n, rp, rs, 1.0), ref) <= 1e-15 / _mc(n, rp, rs)


def test_ellipdeg_pair_complement():
    mp = pytest.importorskip("mpmath")
    mp.mp.dps = 40
    for n, k1 in ((12, 0.1005), (8, 0.1005), (11, 6.7e-7), (4, 1e-2), (2, 0.3), (1, 0.5),
                  (1, 1e-9), (13, 0.9)):
        m, mc = ellmod._ellipdeg_pair(n, k1)
        K1 = mp.mpf(k1)
        q = mp.exp(-mp.pi * mp.ellipk(1 - K1 ** 2) / mp.ellipk(K1 ** 2) / n)
        M = (mp.jtheta(2, 0, q) / mp.jtheta(3, 0, q)) ** 4
        MC = (mp.jtheta(4, 0, q) / mp.jtheta(3, 0, q)) ** 4
        assert m == pytest.approx(float(M), rel=4e-15), (n, k1)
        assert mc == pytest.approx(float(MC), rel=4e-15), (n, k1)
        assert ellipdeg(n, k1) == m
