"""The acquisition front end (LMS/Simcenter Testlab style): plan, anti-alias filter, ADC,
noise floor and trigger.

Testlab relations between the acquisition parameters:

    sample rate    fs = 2.56 * bandwidth
    spectral lines N_l = bandwidth / resolution
    record length  T  = 1 / resolution
    samples        N  = fs * T = 2.56 * N_l

The factor 2.56 leaves the band ``bandwidth .. fs/2`` (28 % of the bandwidth) as the
transition band of the anti-alias filter. The paper's plan (resolution 0.5 Hz, 2 s
records, FACTS.md) with a 1600 Hz band gives fs = 4096 Hz, 3200 lines, 8192 samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hammerlab.errors import invalid
from hammerlab.poleres import PoleResidue
from hammerlab.sensors.elliptic import ellip_analog_zpk, ellipord_analog

__all__ = ["SAMPLE_RATE_PER_BANDWIDTH", "RANGE_STEPS_V", "DAQ", "DEFAULT_DAQ",
           "antialias_order", "antialias_stopband_design_db", "antialias_filter", "lsb_v",
           "quantize", "autorange_v", "white_noise", "noise_rms_from_density_v",
           "trigger_index"]

#: Testlab's ratio of sampling frequency to analysis bandwidth (the one place it is written)
SAMPLE_RATE_PER_BANDWIDTH = 2.56
#: the input ranges of the front end, V (a 1-2-5 ladder up to the full scale of 10 V)
RANGE_STEPS_V = (0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0)
# how close to a whole number the line and sample counts must be
_WHOLE_RTOL = 1e-9


def _whole(x: float) -> int | None:
    n = round(x)
    return int(n) if n >= 1 and abs(x - n) <= _WHOLE_RTOL * max(1.0, abs(x)) else None


@dataclass(frozen=True)
class DAQ:
    """Acquisition plan and front end.

    Parameters
    ----------
    bandwidth_hz:
        Analysis bandwidth, Hz (the anti-alias filter's passband edge).
    resolution_hz:
        Frequency resolution, Hz.
    adc_bits:
        ADC resolution, bits (24 for a SCADAS-class front end).
    input_range_v:
        ADC full scale is +- this, V.
    antialias_ripple_db:
        Passband ripple of the elliptic anti-alias filter, dB.
    antialias_stopband_db:
        Attenuation reached by the Nyquist frequency and kept above it, dB.
    """

    bandwidth_hz: float
    resolution_hz: float
    adc_bits: int = 24
    input_range_v: float = 10.0
    antialias_ripple_db: float = 0.05
    antialias_stopband_db: float = 100.0

    def __post_init__(self):
        for name in ("bandwidth_hz", "resolution_hz", "input_range_v", "antialias_ripple_db",
                     "antialias_stopband_db"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise invalid(f"DAQ: {name} must be > 0", value=v)
        if not (isinstance(self.adc_bits, (int, np.integer)) and 2 <= self.adc_bits <= 32):
            raise invalid("DAQ: adc_bits must be an integer in [2, 32]", value=self.adc_bits)
        lines = self.bandwidth_hz / self.resolution_hz
        if _whole(lines) is None:
            raise invalid(
                f"DAQ: bandwidth_hz={self.bandwidth_hz:g} / resolution_hz="
                f"{self.resolution_hz:g} = {lines:g} is not a whole number of spectral lines")
        samples = SAMPLE_RATE_PER_BANDWIDTH * _whole(lines)
        if _whole(samples) is None:
            raise invalid(
                f"DAQ: {_whole(lines)} lines x 2.56 = {samples:g} samples is not a whole "
                f"number (bandwidth_hz={self.bandwidth_hz:g}, "
                f"resolution_hz={self.resolution_hz:g})")

    @property
    def sample_rate_hz(self) -> float:
        return SAMPLE_RATE_PER_BANDWIDTH * self.bandwidth_hz

    @property
    def nyquist_hz(self) -> float:
        return self.sample_rate_hz / 2

    @property
    def n_lines(self) -> int:
        return _whole(self.bandwidth_hz / self.resolution_hz)

    @property
    def record_length_s(self) -> float:
        return 1.0 / self.resolution_hz

    @property
    def n_samples(self) -> int:
        return _whole(SAMPLE_RATE_PER_BANDWIDTH * self.n_lines)

    @property
    def lsb_v(self) -> float:
        """One ADC count at the full input range, V (`lsb_v`)."""
        return lsb_v(self.input_range_v, self.adc_bits)


#: The lead's default plan: 1600 Hz, 0.5 Hz -> 4096 Hz, 3200 lines, 8192 samples, 2 s.
DEFAULT_DAQ = DAQ(bandwidth_hz=1600.0, resolution_hz=0.5)


def antialias_order(daq: DAQ) -> int:
    """Minimum elliptic order meeting ripple and stopband attenuation by fs/2 (ellipord)."""
    n = ellipord_analog(2 * np.pi * daq.bandwidth_hz, 2 * np.pi * daq.nyquist_hz,
                        daq.antialias_ripple_db, daq.antialias_stopband_db)
    return int(n)


def antialias_stopband_design_db(daq: DAQ) -> float:
    """Stopband attenuation (dB) the elliptic filter is designed with.

    The integer order from `antialias_order` leaves slack; it is spent on attenuation:
    the largest ``rs >= antialias_stopband_db`` that the same order still reaches by
    fs/2 (bisection on ellipord), so the stopband starts at about fs/2 and the margin
    over the requirement is not left to rounding.
    """
    n = antialias_order(daq)
    wp, ws = 2 * np.pi * daq.bandwidth_hz, 2 * np.pi * daq.nyquist_hz

    def fits(rs):
        return ellipord_analog(wp, ws, daq.antialias_ripple_db, rs) <= n

    lo, hi = daq.antialias_stopband_db, daq.antialias_stopband_db + 100.0
    if fits(hi):
        return hi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if fits(mid) else (lo, mid)
    return lo


def antialias_filter(daq: DAQ) -> PoleResidue:
    """Analog elliptic low-pass (V/V): passband edge at the bandwidth (ripple
    ``antialias_ripple_db``), at least ``antialias_stopband_db`` attenuation from (just
    below) fs/2 to infinity, so nothing above Nyquist folds back into the band above
    that level.

    For the default plan (0.05 dB, 100 dB, 1600 Hz -> 2048 Hz) ellipord gives order 11
    (odd: rolls off at infinity, no direct term) and the slack of the integer order buys
    a design attenuation of about 104 dB (`antialias_stopband_design_db`).
    """
    z, p, k = ellip_analog_zpk(antialias_order(daq), daq.antialias_ripple_db,
                               antialias_stopband_design_db(daq), 2 * np.pi * daq.bandwidth_hz)
    return PoleResidue.from_zpk(z, p, k)


def lsb_v(range_v: float, bits: int) -> float:
    """One ADC count, V: ``2 range / 2^bits`` (a bipolar ``+-range`` input)."""
    return 2.0 * float(range_v) / 2.0 ** int(bits)


def quantize(volts, range_v: float, bits: int, axis: int | None = -1):
    """The ADC: round to counts of ``lsb_v(range_v, bits)`` over ``+-range_v``, clipping.

    Returns ``(volts_quantized, overload_flag)``: the sampled values as volts (count x
    LSB), saturating at ``-2^(bits-1)`` and ``2^(bits-1) - 1`` counts; the flag is
    ``any(|volts| >= range_v)`` along ``axis`` (per record for -1): the input reached full
    scale, as a front end's overload LED says.
    """
    if not (np.isfinite(range_v) and range_v > 0):
        raise invalid("ADC range must be > 0 V", value=range_v)
    if not (isinstance(bits, (int, np.integer)) and 2 <= bits <= 32):
        raise invalid("ADC resolution must be an integer in [2, 32] bits", value=bits)
    v = np.asarray(volts, dtype=float)
    lsb = lsb_v(range_v, bits)
    half = 2 ** (int(bits) - 1)
    flag = np.any((v >= range_v) | (v <= -range_v), axis=axis if v.ndim else None)
    # one work array, rounded, clipped and scaled in place (records are megabytes)
    out = np.divide(v, lsb, out=np.empty_like(v))
    np.round(out, out=out)
    np.clip(out, -half, half - 1, out=out)
    out *= lsb
    return (out[()] if out.ndim == 0 else out), flag     # one value: a numpy scalar


def autorange_v(peak_v: float, headroom: float, steps=RANGE_STEPS_V) -> float:
    """Testlab-style autorange: the smallest input range of ``steps`` that holds
    ``headroom`` x the largest trial peak ``peak_v`` (V), or the largest range."""
    if not (np.isfinite(peak_v) and peak_v >= 0 and np.isfinite(headroom) and headroom >= 1):
        raise invalid("autorange needs a finite peak >= 0 V and headroom >= 1",
                      value=(peak_v, headroom))
    want = headroom * peak_v
    for step in steps:
        if step >= want:
            return float(step)
    return float(steps[-1])


def white_noise(rng: np.random.Generator, shape, rms) -> np.ndarray:
    """Gaussian white noise of standard deviation ``rms`` (V), flat up to Nyquist.

    A noise floor given as a density ``e_n`` (V/sqrt(Hz), one-sided) corresponds to
    ``rms = e_n sqrt(fs / 2)`` (`noise_rms_from_density_v`). Added after the anti-alias
    filter: it is the front end's own (ADC and amplifier) noise.
    """
    rms = np.asarray(rms, dtype=float)
    if np.any(rms < 0) or not np.all(np.isfinite(rms)):
        raise invalid("noise rms must be finite and >= 0", value=rms)
    x = rng.standard_normal(shape)
    if np.ndim(x) == 0 or np.broadcast_shapes(x.shape, rms.shape) != x.shape:
        return x * rms                         # one value, or rms wider than shape
    x *= rms                                   # in place: records are megabytes
    return x


def noise_rms_from_density_v(density_v_per_sqrt_hz: float, sample_rate_hz: float) -> float:
    """rms (V) of white noise of one-sided density ``density`` (V/sqrt(Hz)) sampled at fs."""
    if not (density_v_per_sqrt_hz >= 0 and sample_rate_hz > 0):
        raise invalid("need density >= 0 and sample rate > 0",
                         value=(density_v_per_sqrt_hz, sample_rate_hz))
    return float(density_v_per_sqrt_hz) * math.sqrt(sample_rate_hz / 2.0)


def trigger_index(force, level_n: float, pretrigger_samples: int,
                  range_n: float | None = None):
    """First sample where the force crosses ``level_n`` upwards, with the trigger armed
    only once ``pretrigger_samples`` samples of history exist (as a DAQ does).

    Parameters
    ----------
    force:
        Force, N, shape ``(..., n)``.
    level_n:
        Trigger level, N (> 0, and <= ``range_n`` if given).
    pretrigger_samples:
        Samples kept before the trigger, ``0 <= pretrigger < n``.
    range_n:
        Full scale of the force channel, N (optional check).

    Returns
    -------
    index: int array of shape ``(...)`` (an int for 1-D input): the first ``k >=
    max(pretrigger, 1)`` with ``force[k-1] < level <= force[k]``, or -1 where the trigger
    never fires (the hit is then rejected, as on the real system).
    """
    f = np.asarray(force, dtype=float)
    if f.ndim == 0:
        raise invalid("force must be a time series")
    n = f.shape[-1]
    if not level_n > 0:
        raise invalid("trigger level must be > 0 N", value=level_n)
    if range_n is not None and level_n > range_n:
        raise invalid(f"trigger level {level_n:g} N is above the force range "
                         f"{range_n:g} N: the trigger can never fire", value=level_n)
    p = int(pretrigger_samples)
    if p != pretrigger_samples or not 0 <= p < n:
        raise invalid(f"pretrigger_samples must be an integer in [0, {n}) "
                         f"(record of {n} samples)", value=pretrigger_samples)
    start = max(p, 1)
    cross = (f[..., start - 1:-1] < level_n) & (f[..., start:] >= level_n)
    found = np.any(cross, axis=-1)
    idx = np.where(found, np.argmax(cross, axis=-1) + start, -1)
    return int(idx) if f.ndim == 1 else idx
