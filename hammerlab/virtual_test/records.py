"""The records of every hit: exact analog signals, front-end noise, overloads, the ADC.

A hit's analog records are the exact response of the whole linear chain (hammer load cell
or structure, accelerometer, charge amplifier, anti-alias filter; `chain.Chain`) to its
half-sine contact force, evaluated in closed form at the sample instants
(`hammerlab.poleres.pulse_response`): no time stepping and no FFT wrap-around. Each stage
after that is the stage module's own function:

1. trigger: the DAQ fires on the first upward crossing of the trigger level by the force
   (`sensors.daq.trigger_index`) and keeps ``pretrigger`` before it;
2. noise: the front end's white noise floor on both channels (`sensors.daq.white_noise`);
3. overloads: the accelerometer's rated acceleration and the charge amplifier's output
   range (`sensors.accelerometer.clip_overload`: clipped and flagged);
4. the ADC over the autoranged input ranges (`sensors.daq.quantize`, `autorange`);
5. screening (`screening`): overloads and double hits are rejected, and the operator hits
   again until the run has its accepted hits, as in a Testlab impact session.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..arrays import readonly
from ..errors import HammerlabError, InputError
from ..excitation.hammer import HitDraws, HitScatter, draw_hits, half_sine_spectrum
from ..limits import MAX_BATCH_HITS
from ..poleres import pulse_response
from ..sensors import daq as daqmod
from ..sensors.accelerometer import clip_overload
from .result import HitRow
from .screening import detect_double_hit, reject_reasons

__all__ = ["TRIAL_HITS", "Batch", "hit_scatter", "simulate_batch", "autorange", "record_run"]

#: hits the operator makes to range the inputs before a test (Testlab's autorange)
TRIAL_HITS = 3
#: the trigger looks this far past the pretrigger for the first crossing, s
TRIGGER_LOOKAHEAD_S = 0.01


def hit_scatter(spec, fs: float) -> HitScatter:
    """The operator's hit-to-hit scatter of a test (`excitation.hammer.HitScatter`);
    timing jitter of one sample."""
    h = spec.hammer
    return HitScatter(amplitude_nominal_n=h.force_n, amplitude_cv=h.force_cv,
                      position_std_m=h.position_std_m,
                      timing_jitter_s=1.0 / fs,
                      double_hit_probability=h.double_hit_probability,
                      double_hit_delay_range_s=h.double_hit_delay_s,
                      double_hit_amplitude_ratio_range=h.double_hit_ratio,
                      overload_probability=h.overload_probability,
                      overload_factor=h.overload_factor)


@dataclass(frozen=True)
class Batch:
    """Analog records of a batch of hits, before noise and ADC (read-only arrays)."""

    force_v: np.ndarray        # hits x n, V at the ADC
    response_v: np.ndarray     # hits x channels x n, V at the ADC
    trigger_shift: np.ndarray  # samples each record was shifted to sit on the trigger

    def __post_init__(self):
        for name in ("force_v", "response_v", "trigger_shift"):
            object.__setattr__(self, name, readonly(getattr(self, name)))


def simulate_batch(chain, draws: HitDraws, t_start_s: float, n: int) -> Batch:
    """Exact analog records of a batch of hits, aligned on the force trigger.

    The hits are placed at ``t_start_s`` (plus their timing scatter); the trigger
    (`daq.trigger_index` on the noise-free force of a short look-ahead record) then shifts
    each record so that its crossing sits ``pretrigger`` after the record start.
    """
    acq = chain.spec.acquisition
    fs = chain.daq.sample_rate_hz
    t0 = t_start_s + draws.t_offset_s
    amp = draws.amplitude_n
    dur = np.where(amp > 0, draws.duration_s, 1.0)
    level_v = acq.trigger_level_n * chain.force_v_per_n
    n_look = int(round((acq.pretrigger_s + TRIGGER_LOOKAHEAD_S) * fs)) + 8
    f_look = pulse_response(chain.force_sys, fs, n_look, t0, amp, dur)
    # the look-ahead is a window of a continuous stream with quiet history: armed at once
    k_trig = np.atleast_1d(daqmod.trigger_index(f_look, level_v, 0))
    if np.any(k_trig < 0):
        raise HammerlabError("a hit did not reach the trigger level")
    pre = int(round(acq.pretrigger_s * fs))
    shift = k_trig - pre
    t0 = t0 - (shift / fs)[:, None]
    force = pulse_response(chain.force_sys, fs, n, t0, amp, dur)
    # each hit's weights of the three input rows (nominal, d/dx1, d/dx2): its offset
    off = draws.position_offset_m                                    # (hits, 2)
    weights = np.column_stack([np.ones(off.shape[0]), off[:, 0], off[:, 1]])
    if chain.frequency_route is None:
        # weighted inside the pulse response: one decay product of a third of the rows
        y = pulse_response(chain.response_sys, fs, n, t0, amp, dur,
                           input_weights=weights)                    # (R, hits, n)
    else:
        resp = frf_route_response(chain.frequency_route, fs, n, t0, amp, dur)
        y = sum(weights[None, :, k, None] * resp[:, k] for k in range(3))  # resp (R, 3, h, n)
    return Batch(force, np.moveaxis(y, 0, 1), shift)


def frf_route_response(route, fs: float, n: int, t0, amp, dur) -> np.ndarray:
    """Sampled response to sums of half-sine pulses through the chain's FRF (frequency-
    dependent stiffness, `chain.FrequencyRoute`): the closed-form spectrum of each hit's
    pulses (`excitation.hammer.half_sine_spectrum`, shifted by its start) times the
    chain's transfer function, back to time on the long record (``y = fs irfft(Y)``), its
    first ``n`` samples. Equal to the pole-residue route to the anti-alias filter's
    attenuation of what lies above Nyquist (about 1e-5), see the tests."""
    f = np.fft.rfftfreq(route.n_long, 1.0 / fs)
    w = 2 * np.pi * f
    t0, amp, dur = np.atleast_2d(t0), np.atleast_2d(amp), np.atleast_2d(dur)
    F = np.zeros((t0.shape[0], f.size), complex)
    for e in range(t0.shape[1]):
        live = amp[:, e] != 0
        if np.any(live):
            spec = half_sine_spectrum(amp[live, e, None], dur[live, e, None], f[None, :])
            F[live] += spec * np.exp(-1j * w[None, :] * t0[live, e, None])
    Y = route.transfer[:, :, None, :] * F[None, None, :, :]           # (R, 3, hits, L)
    return fs * np.fft.irfft(Y, n=route.n_long, axis=-1)[..., :n]


def autorange(chain, rng: np.random.Generator) -> tuple[float, float]:
    """Testlab-style ranging: `TRIAL_HITS` clean hits at the nominal force, each channel's
    range the next step above headroom x its peak (`daq.autorange_v`); a fixed range in
    the config is kept as it is."""
    acq = chain.spec.acquisition
    scatter = replace(hit_scatter(chain.spec, chain.daq.sample_rate_hz),
                      double_hit_probability=0.0, overload_probability=0.0)
    trial = draw_hits(rng, TRIAL_HITS, scatter, chain.hammer, chain.tip)
    b = simulate_batch(chain, trial, acq.pretrigger_s, chain.daq.n_samples)
    fr = acq.force_range_v or daqmod.autorange_v(float(np.max(np.abs(b.force_v))),
                                                 acq.autorange_headroom)
    rr = acq.response_range_v or daqmod.autorange_v(float(np.max(np.abs(b.response_v))),
                                                    acq.autorange_headroom)
    _check_fixed_range(chain, "force_range", acq.force_range_v, b.force_v, trial)
    _check_fixed_range(chain, "response_range", acq.response_range_v, b.response_v, trial)
    return fr, rr


def _check_fixed_range(chain, key: str, range_v: float | None, trial_v: np.ndarray,
                       trial: HitDraws) -> None:
    """Refuse a fixed input range that even the weakest plausible hit fills: every hit of
    the test would be rejected as an overload. The config reader has checked what it can
    without the structure; here the ranging hits give the channel's peak volts per newton
    (the least of them), and the weakest plausible hit is the nominal force 3 sigma low
    (the lognormal scatter of `hammer.force_cv`)."""
    if range_v is None:
        return
    peaks = np.max(np.abs(trial_v.reshape(trial_v.shape[0], -1)), axis=1)
    per_n = float(np.min(peaks / trial.amplitude_n[:, 0]))
    h = chain.spec.hammer
    sigma = np.sqrt(np.log1p(h.force_cv ** 2))
    weakest_n = h.force_n * float(np.exp(-sigma * sigma / 2 - 3 * sigma))
    weakest_v = per_n * weakest_n
    if range_v <= weakest_v:
        auto = daqmod.autorange_v(float(np.max(peaks)), chain.spec.acquisition.autorange_headroom)
        written = chain.spec.resolved.get("acquisition", {}).get(key, f"{range_v:g} V")
        raise InputError(f"every hit would overload: the weakest plausible hit "
                         f"({weakest_n:.3g} N, -3 sigma) reaches {weakest_v:.3g} V; "
                         f"autorange would take {auto:g} V", file=chain.spec.file,
                         key=f"acquisition.{key}", value=written)


def record_run(chain, run: int, rng: np.random.Generator, ranges_v,
               ) -> tuple[np.ndarray, np.ndarray, list[HitRow]]:
    """Hit until ``hits_per_run`` hits pass the screening (Testlab's accept/reject).

    Returns every hit's force (hits x samples, N) and response (hits x channels x samples,
    m/s^2) as the ADC read them, and a `HitRow` per hit saying whether it was accepted and
    why not.
    """
    spec = chain.spec
    acq = spec.acquisition
    fs = chain.daq.sample_rate_hz
    n = chain.daq.n_samples
    scatter = hit_scatter(spec, fs)
    f_range, r_range = ranges_v
    noise_f_v = spec.noise_force_n * chain.force_v_per_n
    noise_r_v = spec.noise_response_ms2 * chain.response_v_per_ms2
    sensor_limit_v = chain.sensor.max_acceleration_ms2 * chain.response_v_per_ms2
    amplifier_limit_v = chain.amplifier.output_range_v
    # every hit's records go straight into arrays for the most hits a run may take: the
    # pages past the last hit are never touched, so they cost no memory, and the records
    # are not copied again at the end
    rows = []
    accepted = 0
    hit_no = 0
    n_resp = chain.n_responses
    forces = np.empty((acq.max_hits_per_run, n))
    responses = np.empty((acq.max_hits_per_run, n_resp, n))
    while accepted < acq.hits_per_run:
        need = acq.hits_per_run - accepted
        if hit_no + need > acq.max_hits_per_run:
            raise HammerlabError(
                f"{chain.name} run {run}: only {accepted} of {acq.hits_per_run} hits "
                f"accepted after {hit_no} hits (max_hits_per_run "
                f"{acq.max_hits_per_run})")
        # at most MAX_BATCH_HITS at a time (bounded work arrays); a run of no more
        # hits draws exactly as one batch
        draws = draw_hits(rng, min(need, MAX_BATCH_HITS), scatter, chain.hammer,
                          chain.tip)
        b = simulate_batch(chain, draws, acq.pretrigger_s, n)
        # the noise arrays take the records (in place: the same sums, no temporaries)
        f_v = daqmod.white_noise(rng, b.force_v.shape, noise_f_v)
        f_v += b.force_v
        r_v = daqmod.white_noise(rng, b.response_v.shape, noise_r_v)
        r_v += b.response_v
        # the sensor beyond its rated acceleration, then the amplifier's saturation
        r_v, sensor_over = clip_overload(r_v, sensor_limit_v, axis=(-2, -1))
        r_v, amp_over = clip_overload(r_v, amplifier_limit_v, axis=(-2, -1))
        f_q, f_over = daqmod.quantize(f_v, f_range, acq.adc_bits)
        r_q, r_over = daqmod.quantize(r_v, r_range, acq.adc_bits, axis=(-2, -1))
        got = slice(hit_no, hit_no + draws.n_hits)
        force_n = np.divide(f_q, chain.force_v_per_n, out=forces[got])
        np.divide(r_q, chain.response_v_per_ms2, out=responses[got])
        double = detect_double_hit(force_n, fs, spec.processing.double_hit_threshold)
        reasons = reject_reasons({"force overload": f_over, "response overload": r_over,
                                  "sensor overload": sensor_over,
                                  "amplifier overload": amp_over, "double hit": double})
        for i in range(draws.n_hits):
            hit_no += 1
            ok = not reasons[i] and accepted < acq.hits_per_run
            if ok:
                accepted += 1
            rows.append(HitRow(run=run, hit=hit_no, accepted=ok,
                               reason="; ".join(reasons[i]),
                               peak_force_n=float(np.max(force_n[i])),
                               pulse_duration_s=float(draws.duration_s[i, 0]),
                               position_offset_m=tuple(float(x) for x in
                                                       draws.position_offset_m[i]),
                               injected_double=bool(draws.is_double[i]),
                               injected_overload=bool(draws.is_overload_hit[i]),
                               trigger_shift_samples=int(b.trigger_shift[i])))
    return forces[:hit_no], responses[:hit_no], rows
