"""Accelerometers, charge amplifiers and the DAQ front end."""

from __future__ import annotations

import numpy as np
import pytest

from hammerlab.poleres import PoleResidue, pulse_response
from hammerlab.sensors.accelerometer import (
    SENSORS, ChargeAmplifier, charge_amplifier_for, clip_overload,
    highpass_corner_for_lower_limit_hz, mounted_resonance_for_upper_limit_hz,
    sensor_overload_acceleration_ms2, sensor_transfer)
from hammerlab.sensors.daq import (
    DAQ, DEFAULT_DAQ, antialias_filter, antialias_order, noise_rms_from_density_v, quantize,
    trigger_index, white_noise)

# gain relations of a transfer function (rounding, plus the other stage's 1e-9-level
# influence at a band edge)
GAIN_RTOL = 1e-6
# the stated passband gain in mid-band, where HP and resonance each deviate ~1e-5
MIDBAND_RTOL = 1e-4
PHASE_TOL_DEG = 0.5


@pytest.fixture(params=sorted(SENSORS))
def chain(request):
    accel = SENSORS[request.param]
    amp = charge_amplifier_for(accel, output_v_per_ms2=1e-3)
    return accel, amp, sensor_transfer(accel, amp)


# ----------------------------------------------------------------- accelerometer
def test_catalogue_figures():
    a106, a117 = SENSORS["CA-YD-106"], SENSORS["CA-YD-117"]
    assert a106.charge_sensitivity_c_per_ms2 == pytest.approx(2.7e-12)
    assert a117.charge_sensitivity_c_per_ms2 == pytest.approx(50e-12)
    assert (a106.max_acceleration_ms2, a117.max_acceleration_ms2) == (1.96e4, 1.5e3)
    assert (a106.f_low_hz, a106.f_high_hz) == (0.5, 12e3)
    assert (a117.f_low_hz, a117.f_high_hz) == (0.2, 3e3)
    assert (a106.mass_kg, a117.mass_kg) == pytest.approx((0.015, 0.050))
    assert a106.transverse_sensitivity == a117.transverse_sensitivity == 0.05
    # undamped convention gives f_high / sqrt(1 - 1/1.1); light damping shifts it little
    assert a106.mounted_resonance_hz == pytest.approx(12e3 / np.sqrt(1 - 1 / 1.1), rel=2e-3)


def test_passband_gain(chain):
    accel, amp, h = chain
    f_mid = np.sqrt(accel.f_low_hz * accel.f_high_hz) * 3
    gain = accel.charge_sensitivity_c_per_ms2 * amp.gain_v_per_c
    assert gain == pytest.approx(1e-3)
    assert abs(h.frequency_response(f_mid)) == pytest.approx(gain, rel=MIDBAND_RTOL)


def test_range_ends_are_plus_minus_10_percent(chain):
    accel, amp, h = chain
    gain = accel.charge_sensitivity_c_per_ms2 * amp.gain_v_per_c
    assert abs(h.frequency_response(accel.f_high_hz)) / gain == pytest.approx(1.10, rel=GAIN_RTOL)
    assert abs(h.frequency_response(accel.f_low_hz)) / gain == pytest.approx(0.90, rel=GAIN_RTOL)
    # inside the range the amplitude stays within -10 % .. +10 %
    f = np.geomspace(accel.f_low_hz, accel.f_high_hz, 400)
    ratio = np.abs(h.frequency_response(f)) / gain
    assert ratio.min() >= 0.9 * (1 - GAIN_RTOL) and ratio.max() <= 1.1 * (1 + GAIN_RTOL)


def test_phase_behaviour(chain):
    accel, amp, h = chain
    phase = lambda f: np.degrees(np.angle(h.frequency_response(f)))   # noqa: E731
    # first-order high-pass: lead atan(f_c / f); +90 deg far below, 45 deg at the corner
    assert phase(accel.f_low_hz) == pytest.approx(np.degrees(np.arctan(0.4843)), abs=0.05)
    assert phase(amp.highpass_hz) == pytest.approx(45.0, abs=0.05)
    assert phase(amp.highpass_hz / 1000) == pytest.approx(90.0, abs=0.1)
    assert abs(phase(np.sqrt(accel.f_low_hz * accel.f_high_hz))) < PHASE_TOL_DEG
    # mounted resonance: -90 deg at f_m, towards -180 deg above
    assert phase(accel.mounted_resonance_hz) == pytest.approx(-90.0, abs=0.05)
    assert phase(accel.mounted_resonance_hz * 3) < -170.0
    assert np.abs(h.frequency_response(accel.mounted_resonance_hz)) / (
        accel.charge_sensitivity_c_per_ms2 * amp.gain_v_per_c) == pytest.approx(
            1 / (2 * accel.damping_ratio), rel=1e-3)


def test_convention_helpers():
    assert highpass_corner_for_lower_limit_hz(1.0) == pytest.approx(np.sqrt(1 / 0.81 - 1))
    f_m = mounted_resonance_for_upper_limit_hz(1000.0, 0.0)
    assert 1 / (1 - (1000.0 / f_m) ** 2) == pytest.approx(1.1, rel=1e-12)


def test_overload_and_clip():
    accel = SENSORS["CA-YD-117"]
    amp = charge_amplifier_for(accel, output_v_per_ms2=10e-3)    # 10 V at 1000 m/s^2
    assert sensor_overload_acceleration_ms2(accel, amp) == pytest.approx(1000.0)
    x = np.array([[0.1, -0.5, 0.2], [3.0, -12.0, 0.0]])
    clipped, flag = clip_overload(x, 10.0)
    np.testing.assert_array_equal(flag, [False, True])
    assert clipped[1, 1] == -10.0 and clipped[1, 0] == 3.0
    with pytest.raises(ValueError):
        ChargeAmplifier(gain_v_per_c=-1.0, highpass_hz=0.1)


# ----------------------------------------------------------------- DAQ plan
def test_default_plan():
    d = DEFAULT_DAQ
    plan = (d.sample_rate_hz, d.n_lines, d.n_samples, d.record_length_s)
    assert plan == (4096.0, 3200, 8192, 2.0)
    assert d.lsb_v == pytest.approx(20.0 / 2 ** 24)


@pytest.mark.parametrize("bandwidth, resolution, message", [
    (1600.0, 0.3, "whole number of spectral lines"),
    (1000.0, 400.0, "whole number of spectral lines"),
    (100.0, 10.0, "samples is not a whole"),            # 10 lines x 2.56 = 25.6
])
def test_bad_plans_name_the_values(bandwidth, resolution, message):
    with pytest.raises(ValueError, match=message) as err:
        DAQ(bandwidth, resolution)
    assert f"{bandwidth:g}" in str(err.value) and f"{resolution:g}" in str(err.value)


# ----------------------------------------------------------------- anti-alias filter
def test_antialias_passband_and_stopband():
    d = DEFAULT_DAQ
    h = antialias_filter(d)
    assert antialias_order(d) == 11
    f_pass = np.linspace(0, d.bandwidth_hz, 4001)
    db_pass = 20 * np.log10(np.abs(h.frequency_response(f_pass)))
    assert db_pass.max() <= 1e-9 and db_pass.min() >= -d.antialias_ripple_db - 1e-9
    f_stop = np.concatenate([np.linspace(d.nyquist_hz, 10 * d.sample_rate_hz, 100_001),
                             np.geomspace(10 * d.sample_rate_hz, 1e8, 1000)])
    db_stop = 20 * np.log10(np.abs(h.frequency_response(f_stop)))
    assert db_stop.max() <= -d.antialias_stopband_db


def test_antialias_leaves_no_alias_above_minus_100_db():
    """A tone at 1.3 x Nyquist, sampled with and without the filter.

    The tone is generated exactly: an undamped oscillator (impulse response sin(w t))
    struck by a short pulse, its steady tone the residue at +-i w; through the filter
    the residue is multiplied by the filter's response. 2662 Hz aliases to 1434 Hz,
    exactly on a 1 Hz bin of a 1 s window taken after the filter transients died out.
    """
    d = DEFAULT_DAQ
    fs = d.sample_rate_hz
    f_tone = 2662.0
    assert f_tone == pytest.approx(1.3 * d.nyquist_hz, rel=1e-3)
    w = 2 * np.pi * f_tone
    tone = PoleResidue.from_zpk([], [1j * w, -1j * w], w)
    n = int(2 * fs)
    args = (fs, n, [1e-3], [1.0], [5e-5])
    raw = pulse_response(tone, *args)[0, n // 2:]
    filtered = pulse_response(tone.cascade(antialias_filter(d)), *args)[0, n // 2:]
    k_alias = int(fs - f_tone)                      # bin index = Hz for a 1 s window
    a_raw = np.abs(np.fft.rfft(raw))[k_alias]
    spec_f = np.abs(np.fft.rfft(filtered))
    assert np.argmax(np.abs(np.fft.rfft(raw))) == k_alias   # the raw tone does alias there
    assert 20 * np.log10(spec_f[k_alias] / a_raw) < -100.0
    assert 20 * np.log10(spec_f.max() / a_raw) < -100.0      # nothing else leaks either


# ----------------------------------------------------------------- ADC, noise, trigger
def test_quantize():
    lsb = 2.0 / 2 ** 16
    v = np.array([[0.3 * lsb, 0.7 * lsb, -0.5001, 0.999999], [1.2, -3.0, 0.0, 0.0]])
    q, flag = quantize(v, 1.0, 16)
    np.testing.assert_allclose(q[0], [0.0, lsb, np.round(-0.5001 / lsb) * lsb, 1.0 - lsb])
    assert q[1, 0] == pytest.approx(1.0 - lsb) and q[1, 1] == -1.0
    np.testing.assert_array_equal(flag, [False, True])
    x = np.random.default_rng(0).uniform(-0.9, 0.9, 100_000)
    err = quantize(x, 1.0, 16)[0] - x
    assert np.abs(err).max() <= lsb / 2 * (1 + 1e-9)
    assert err.std() == pytest.approx(lsb / np.sqrt(12), rel=0.02)   # uniform rounding


def test_white_noise():
    rng = np.random.default_rng(3)
    x = white_noise(rng, (4, 8192), 2e-6)
    assert x.std() == pytest.approx(2e-6, rel=0.02)
    psd = np.mean(np.abs(np.fft.rfft(x, axis=-1)) ** 2, axis=0)[1:-1]
    assert psd[: psd.size // 2].mean() == pytest.approx(psd[psd.size // 2:].mean(), rel=0.05)
    assert noise_rms_from_density_v(1e-7, 4096.0) == pytest.approx(1e-7 * np.sqrt(2048.0))
    np.testing.assert_array_equal(white_noise(np.random.default_rng(3), (4, 8192), 2e-6), x)


def test_trigger_index():
    force = np.zeros((3, 100))
    force[0, 40:45] = [2, 8, 20, 8, 2]
    force[1, 3:6] = [20, 30, 20]          # before the pretrigger buffer is full
    force[1, 60:62] = [15, 5]
    idx = trigger_index(force, 10.0, 10)
    np.testing.assert_array_equal(idx, [42, 60, -1])
    assert trigger_index(force[0], 10.0, 0) == 42
    with pytest.raises(ValueError):
        trigger_index(force, 0.0, 10)
    with pytest.raises(ValueError):
        trigger_index(force, 3000.0, 10, range_n=2224.0)
    with pytest.raises(ValueError):
        trigger_index(force, 10.0, 100)


def test_quantize_and_white_noise_of_one_value_stay_numpy_scalars():
    """The ADC and the noise work on records in place; one value (a float, a 0-d array,
    shape None or ()) still gives a numpy scalar, the value of the plain formula."""
    from hammerlab.sensors import daq
    lsb = daq.lsb_v(1.0, 16)
    for v in (0.3, np.array(0.3), -2.0):
        q, flag = daq.quantize(v, 1.0, 16)
        want = np.clip(np.round(float(v) / lsb), -2 ** 15, 2 ** 15 - 1) * lsb
        assert isinstance(q, np.floating) and q == want and bool(flag) == (abs(v) >= 1.0)
    rng = np.random.default_rng(3)
    for shape in (None, ()):
        assert isinstance(daq.white_noise(rng, shape, 2.0), np.floating)
    a = daq.white_noise(np.random.default_rng(5), (4, 3), np.array([1.0, 2.0, 3.0]))
    b = np.random.default_rng(5).standard_normal((4, 3)) * np.array([1.0, 2.0, 3.0])
    assert np.array_equal(a, b)
    wide = daq.white_noise(np.random.default_rng(5), (3,), np.ones((2, 3)))
    assert wide.shape == (2, 3)
