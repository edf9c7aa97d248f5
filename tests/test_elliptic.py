"""The analog elliptic design (`hammerlab.sensors.elliptic`) against scipy.signal's, and
the DAQ's anti-alias filter against its own specification: passband ripple up to the
bandwidth, attenuation from the Nyquist frequency on."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal

from hammerlab.sensors import daq as daqmod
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


@pytest.mark.parametrize("daq", [daqmod.DEFAULT_DAQ,
                                 daqmod.DAQ(bandwidth_hz=800.0, resolution_hz=0.25,
                                            antialias_ripple_db=0.1,
                                            antialias_stopband_db=90.0)])
def test_antialias_filter_meets_its_ripple_and_stopband_spec(daq):
    """|H| of the anti-alias filter (its poles and residues, as the chain uses it) stays
    within the ripple (dB) of 1 from DC to the bandwidth, and at least the stopband
    attenuation below 1 from fs/2 on (evaluated densely, up to 100 fs)."""
    f_pass = np.linspace(0.0, daq.bandwidth_hz, 4001)
    f_stop = daq.nyquist_hz * np.logspace(0, np.log10(200.0), 4001)
    h = daqmod.antialias_filter(daq)

    passband = 20 * np.log10(np.abs(h.frequency_response(f_pass)).ravel())
    stopband = 20 * np.log10(np.abs(h.frequency_response(f_stop)).ravel())
    assert passband.max() <= 1e-9 and passband.min() >= -daq.antialias_ripple_db - 1e-9
    assert passband.min() <= -0.9 * daq.antialias_ripple_db   # the ripple is used, not 0
    assert stopband.max() <= -daq.antialias_stopband_db + 1e-6
