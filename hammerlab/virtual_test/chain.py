"""The virtual impact test, stage by stage: hammer -> structure -> sensor -> DAQ -> hit
screening -> windows -> H1/H2 -> peaks -> comparison.

Every linear stage is in pole-residue form and cascaded, so a hit's sampled records are the
exact response of the whole analog chain to the half-sine contact force (no time stepping,
no FFT wrap-around). The DAQ's analog anti-alias filter is part of that chain on both
channels, so a mode above the Nyquist frequency is attenuated before sampling instead of
folding back.
"""

from __future__ import annotations

import time
import zlib
from dataclasses import dataclass, replace

import numpy as np

from ..comparison.table import load_table, match, shape_agrees
from ..errors import HammerlabError
from ..excitation.hammer import ENDEVCO_2302_10, Hammer, HitScatter, draw_hits
from ..frf.estimators import h1_h2
from ..frf.windows import exponential_window, force_window
from ..identification.peaks import pick_peaks, summarise_runs
from ..poleres import PoleResidue, pulse_response
from ..sensors.accelerometer import SENSORS, ChargeAmplifier, sensor_transfer
from ..sensors import daq as daqmod
from ..structure.config import load_stage
from ..structure.modal import Modes, modes as solve_modes
from ..structure.model import AddedMass, Stage, assemble, position_row
from .config import TestSpec
from .result import HitRow, RunResult, TestResult

RANGE_STEPS_V = (0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0)
TABLE_MATCH_REL = 0.10          # the paper's claim: every mode within 10 %
MODEL_MATCH_HZ = 5.0            # a peak names the model mode within this distance...
MODEL_MATCH_REL = 0.03          # ...or this fraction, whichever is larger
RUN_GROUP_TOL_HZ = 3.0          # peaks of different runs within this are one mode


# ----------------------------------------------------------------------------- setup
@dataclass(frozen=True)
class Chain:
    """Everything fixed for a test: model, transfer functions, DAQ."""

    spec: TestSpec
    stage: Stage
    modes: Modes
    hammer: Hammer
    tip: object
    sensor: object
    amplifier: ChargeAmplifier
    daq: object
    force_sys: PoleResidue       # N -> V at the ADC (hammer sensitivity x anti-alias)
    response_sys: PoleResidue    # N -> V, channels (responses, 3): nominal, d/dx1, d/dx2
    plane_axes: np.ndarray       # 2 x 3: the surface directions of the position scatter
    force_v_per_n: float
    response_v_per_ms2: float


def accelerance_pole_residue(m: Modes, out_rows: np.ndarray, in_rows: np.ndarray) -> PoleResidue:
    """Structural accelerance (m/s^2 per N) between coordinate rows, in pole-residue form.

    Mode r contributes A_r s^2 / (s^2 + 2 zeta w s + w^2) = A_r - A_r (2 zeta w s + w^2) /
    ((s - l1)(s - l2)), with modal constant A_r = (c_out phi_r)(c_in phi_r); rigid-body
    modes give only the direct (mass-line) term. ``out_rows`` (..., n_dof), ``in_rows``
    (k, n_dof): channels (..., k).
    """
    a = out_rows @ m.shapes                       # (..., n_modes)
    b = in_rows @ m.shapes                        # (k, n_modes)
    A = a[..., None, :] * b                       # (..., k, n_modes)
    direct = A.sum(axis=-1)
    poles, res = [], []
    for r in range(m.n_modes):
        if m.rigid[r]:
            continue
        w, z = m.omega[r], m.damping_ratio[r]
        if z < 1.0:
            wd = w * np.sqrt(1.0 - z * z)
            l1, l2 = complex(-z * w, wd), complex(-z * w, -wd)
        else:
            q = w * np.sqrt(z * z - 1.0)
            l1, l2 = complex(-z * w + q, 0.0), complex(-z * w - q, 0.0)
        for la, lb in ((l1, l2), (l2, l1)):
            poles.append(la)
            res.append(-A[..., r] * (2 * z * w * la + w * w) / (la - lb))
    return PoleResidue(np.array(poles), np.stack(res, axis=-1), direct)


def _stage_with_sensors(spec: TestSpec) -> Stage:
    data = None
    if spec.stage_overrides:
        from ..configio import deep_merge, load_yaml
        data = deep_merge(load_yaml(spec.stage_path), spec.stage_overrides)
    from ..errors import InputError
    try:
        stage = load_stage(spec.stage_path, data=data, pose_override=spec.pose_m,
                           motors_override=spec.motors)
    except InputError as exc:
        if exc.key and exc.key.startswith("pose.") and exc.key[5:] in spec.pose_m:
            raise InputError(exc.message, file=spec.file, key=exc.key, value=exc.value) from None
        raise
    for ch in (spec.excitation, *spec.responses):
        if ch.point not in stage.points:
            from ..errors import InputError
            key = "excitation.point" if ch is spec.excitation else "responses[].point"
            raise InputError(f"no point of that name in {spec.stage_path.name}; known: "
                             f"{', '.join(stage.points)}", file=spec.file, key=key,
                             value=ch.point)
    if spec.sensor.added_mass:
        sensor = SENSORS[spec.sensor.model]
        stage = stage.with_added_masses(
            [AddedMass(f"sensor_{i + 1}", ch.point, sensor.mass_kg)
             for i, ch in enumerate(spec.responses)])
    return stage


def _plane_axes(direction: np.ndarray) -> np.ndarray:
    """Two unit vectors spanning the surface plane normal to ``direction``."""
    d = np.abs(direction)
    k = int(np.argmax(d))
    others = [i for i in range(3) if i != k]
    return np.eye(3)[others]


def build_chain(spec: TestSpec) -> Chain:
    stage = _stage_with_sensors(spec)
    asm = assemble(stage)
    m = solve_modes(asm)
    hammer = replace(ENDEVCO_2302_10, name=spec.hammer.model,
                     head_mass_kg=spec.hammer.head_mass_kg,
                     sensitivity_v_per_n=spec.hammer.sensitivity_v_per_n,
                     range_n=spec.hammer.range_n)
    tip = hammer.tip(spec.hammer.tip)
    sensor = SENSORS[spec.sensor.model]
    amp = ChargeAmplifier(gain_v_per_c=spec.sensor.amplifier_gain_v_per_c,
                          highpass_hz=_highpass_for(sensor))
    daq = daqmod.DAQ(bandwidth_hz=spec.acquisition.bandwidth_hz,
                     resolution_hz=spec.acquisition.resolution_hz,
                     adc_bits=spec.acquisition.adc_bits)
    aa = daqmod.antialias_filter(daq)
    pose = stage.pose_m
    # response rows: axis + transverse pick-up
    out = []
    for ch in spec.responses:
        body = stage.points[ch.point].body
        pos = stage.point_position_m(ch.point)
        axis = position_row(stage, pose, body, pos, ch.direction)
        t1, t2 = _plane_axes(ch.direction)
        ang = spec.sensor.transverse_angle_rad
        tdir = np.cos(ang) * t1 + np.sin(ang) * t2
        trans = position_row(stage, pose, body, pos, tdir)
        out.append(axis + sensor.transverse_sensitivity * trans)
    out = np.array(out)
    # excitation rows: nominal and the exact derivatives along the surface plane
    ex = spec.excitation
    body = stage.points[ex.point].body
    pos = stage.point_position_m(ex.point)
    plane = _plane_axes(ex.direction)
    r0 = position_row(stage, pose, body, pos, ex.direction)
    in_rows = np.array([r0] + [position_row(stage, pose, body, pos + u, ex.direction) - r0
                               for u in plane])
    struct = accelerance_pole_residue(m, out, in_rows)       # channels (n_resp, 3)
    sens = sensor_transfer(sensor, amp)
    response_sys = struct.cascade(sens).cascade(aa)
    force_sys = aa.scaled(hammer.sensitivity_v_per_n)
    v_per_ms2 = sensor.charge_sensitivity_c_per_ms2 * amp.gain_v_per_c
    return Chain(spec, stage, m, hammer, tip, sensor, amp, daq, force_sys, response_sys,
                 plane, hammer.sensitivity_v_per_n, v_per_ms2)


def _highpass_for(sensor) -> float:
    from ..sensors.accelerometer import highpass_corner_for_lower_limit_hz
    return highpass_corner_for_lower_limit_hz(sensor.f_low_hz)


# ----------------------------------------------------------------------------- hits
def _scatter(spec: TestSpec) -> HitScatter:
    h = spec.hammer
    return HitScatter(amplitude_nominal_n=h.force_n, amplitude_cv=h.force_cv,
                      position_std_m=h.position_std_m,
                      timing_jitter_s=1.0 / _fs(spec),
                      double_hit_probability=h.double_hit_probability,
                      double_hit_delay_range_s=h.double_hit_delay_s,
                      double_hit_amplitude_ratio_range=h.double_hit_ratio,
                      overload_probability=h.overload_probability,
                      overload_factor=h.overload_factor)


def _fs(spec: TestSpec) -> float:
    return 2.56 * spec.acquisition.bandwidth_hz


@dataclass
class Batch:
    force_v: np.ndarray        # hits x n (analog, before noise and ADC)
    response_v: np.ndarray     # hits x channels x n
    trigger_shift: np.ndarray


def simulate_batch(chain: Chain, draws, t_start_s: float, n: int) -> Batch:
    """Exact analog records of a batch of hits, aligned on the force trigger."""
    spec = chain.spec
    fs = chain.daq.sample_rate_hz
    t0 = t_start_s + draws.t_offset_s
    amp = draws.amplitude_n
    dur = np.where(amp > 0, draws.duration_s, 1.0)
    # trigger: the first sample of the (noise-free) force above the level; shift the
    # record so that it sits `pretrigger` after the record start, as a DAQ does
    level_v = spec.acquisition.trigger_level_n * chain.force_v_per_n
    n_look = int(round((spec.acquisition.pretrigger_s + 0.01) * fs)) + 8
    f_look = pulse_response(chain.force_sys, fs, n_look, t0, amp, dur)
    above = f_look >= level_v
    k_trig = np.where(above.any(axis=1), above.argmax(axis=1), -1)
    if np.any(k_trig < 0):
        raise HammerlabError("a hit did not reach the trigger level")
    pre = int(round(spec.acquisition.pretrigger_s * fs))
    shift = k_trig - pre
    t0 = t0 - (shift / fs)[:, None]
    force = pulse_response(chain.force_sys, fs, n, t0, amp, dur)
    resp = pulse_response(chain.response_sys, fs, n, t0, amp, dur)  # (R, 3, hits, n)
    off = draws.position_offset_m                                    # (hits, 2)
    y = resp[:, 0] + off[None, :, 0, None] * resp[:, 1] + off[None, :, 1, None] * resp[:, 2]
    return Batch(force, np.moveaxis(y, 0, 1), shift)


def autorange(chain: Chain, rng: np.random.Generator) -> tuple[float, float]:
    """Testlab-style ranging: trial hits at the nominal force, range = headroom x peak,
    rounded up to the DAQ's next range step."""
    spec = chain.spec
    acq = spec.acquisition
    n = chain.daq.n_samples
    trial = draw_hits(rng, 3, replace(_scatter(spec), double_hit_probability=0.0,
                                      overload_probability=0.0), chain.hammer, chain.tip)
    b = simulate_batch(chain, trial, acq.pretrigger_s, n)

    def step(peak):
        want = acq.autorange_headroom * peak
        for s in RANGE_STEPS_V:
            if s >= want:
                return s
        return RANGE_STEPS_V[-1]

    fr = acq.force_range_v if acq.force_range_v else step(np.max(np.abs(b.force_v)))
    rr = acq.response_range_v if acq.response_range_v else step(np.max(np.abs(b.response_v)))
    return fr, rr


def _adc(volts: np.ndarray, range_v: float, bits: int) -> tuple[np.ndarray, np.ndarray]:
    """Quantise to ``bits`` over +-range; clip and flag full-scale records."""
    lsb = 2.0 * range_v / 2 ** bits
    full = range_v - lsb
    over = np.any(np.abs(volts) >= full, axis=-1)
    q = np.round(np.clip(volts, -full, full) / lsb) * lsb
    return q, over


DIP_LEVEL = 0.05     # the contact has ended once the smoothed force falls below this x peak
SMOOTH_SAMPLES = 3   # boxcar over 3 samples (first zero at fs/3 = 0.85 x bandwidth)


def detect_double_hit(force_n: np.ndarray, fs: float, pretrigger_s: float,
                      threshold: float) -> np.ndarray:
    """True where a second force lobe above ``threshold`` x the first follows the pulse.

    The force is first smoothed over SMOOTH_SAMPLES samples: a short (plastic or metal tip)
    pulse makes the anti-alias filter ring near the band edge by up to 44 % of the peak,
    which the boxcar (first zero at 0.85 x bandwidth) takes down to about 6 %, while a
    rebound lobe keeps its level. After the smoothed peak, once the force falls below
    DIP_LEVEL x peak (the contact has ended), any later smoothed sample above ``threshold``
    x peak within 50 ms is a rebound. With threshold 0.075: single hits of the rubber,
    plastic and metal tips peak after the dip at <= 0.027, 0.054, 0.063; 10 % rebounds
    at >= 0.094, 0.083, 0.119 (measured on 60 hits each).
    """
    x = np.asarray(force_n, float)
    kernel = np.ones(SMOOTH_SAMPLES) / SMOOTH_SAMPLES
    n = x.shape[-1]
    out = np.zeros(x.shape[0], bool)
    horizon = int(0.05 * fs)
    for h in range(x.shape[0]):
        xs = np.convolve(x[h], kernel, mode="same")
        k = int(np.argmax(xs))
        peak = xs[k]
        seg = xs[k:min(n, k + horizon)]
        below = np.flatnonzero(seg < DIP_LEVEL * peak)
        if below.size == 0:
            continue
        out[h] = bool(np.any(seg[below[0]:] > threshold * peak))
    return out


def record_run(chain: Chain, run: int, rng: np.random.Generator, ranges_v,
               ) -> tuple[np.ndarray, np.ndarray, list[HitRow]]:
    """Hit until ``hits_per_run`` hits pass the quality checks (Testlab's accept/reject)."""
    spec = chain.spec
    acq = spec.acquisition
    fs = chain.daq.sample_rate_hz
    n = chain.daq.n_samples
    scatter = _scatter(spec)
    bits = acq.adc_bits
    f_range, r_range = ranges_v
    noise_f_v = spec.noise_force_n * chain.force_v_per_n
    noise_r_v = spec.noise_response_ms2 * chain.response_v_per_ms2
    sensor_limit_v = chain.sensor.max_acceleration_ms2 * chain.response_v_per_ms2
    forces, responses, rows = [], [], []
    accepted = 0
    hit_no = 0
    while accepted < acq.hits_per_run:
        need = acq.hits_per_run - accepted
        if hit_no + need > acq.max_hits_per_run:
            raise HammerlabError(
                f"{spec.name} run {run}: only {accepted} of {acq.hits_per_run} hits accepted "
                f"after {hit_no} hits (max_hits_per_run {acq.max_hits_per_run})")
        draws = draw_hits(rng, need, scatter, chain.hammer, chain.tip)
        b = simulate_batch(chain, draws, acq.pretrigger_s, n)
        f_v = b.force_v + noise_f_v * rng.standard_normal(b.force_v.shape)
        r_v = b.response_v + noise_r_v * rng.standard_normal(b.response_v.shape)
        # sensor overload: the sensor's rated acceleration (signal clipped, flagged)
        sens_over = np.any(np.abs(r_v) >= sensor_limit_v, axis=(-1, -2))
        r_v = np.clip(r_v, -sensor_limit_v, sensor_limit_v)
        f_q, f_over = _adc(f_v, f_range, bits)
        r_q, r_over = _adc(r_v, r_range, bits)
        r_over = np.any(r_over, axis=-1)
        force_n = f_q / chain.force_v_per_n
        resp_ms2 = r_q / chain.response_v_per_ms2
        double = detect_double_hit(force_n, fs, acq.pretrigger_s,
                                   spec.processing.double_hit_threshold)
        for i in range(draws.n_hits):
            hit_no += 1
            reasons = []
            if f_over[i]:
                reasons.append("force overload")
            if r_over[i]:
                reasons.append("response overload")
            if sens_over[i]:
                reasons.append("sensor overload")
            if double[i]:
                reasons.append("double hit")
            ok = not reasons and accepted < acq.hits_per_run
            if ok:
                accepted += 1
            rows.append(HitRow(run=run, hit=hit_no, accepted=ok,
                               reason="; ".join(reasons) if reasons else "",
                               peak_force_n=float(np.max(force_n[i])),
                               pulse_duration_s=float(draws.duration_s[i, 0]),
                               position_offset_m=tuple(float(x) for x in
                                                       draws.position_offset_m[i]),
                               injected_double=bool(draws.is_double[i]),
                               injected_overload=bool(draws.is_overload_hit[i]),
                               trigger_shift_samples=int(b.trigger_shift[i])))
            forces.append(force_n[i])
            responses.append(resp_ms2[i])
    return np.array(forces), np.array(responses), rows


def windows(spec: TestSpec, n: int, fs: float) -> tuple[np.ndarray, np.ndarray]:
    p = spec.processing
    wf = force_window(n, fs, 0.0, p.force_window_s, p.force_taper_s)
    if p.exponential_tau_s is None:
        return wf, np.ones(n)
    # starts at the record start so that force and response see one exponential over their
    # whole support: then H1 is exactly the FRF with every pole shifted by -1/tau
    we = exponential_window(n, fs, p.exponential_tau_s, 0.0)
    return (wf * we if p.exponential_on_force else wf), we


def run_test(spec: TestSpec, progress=None, chain: Chain | None = None) -> TestResult:
    """Run the whole virtual test: all runs, FRFs, peaks, comparison.

    ``chain`` may be passed when it was already built (by validation) for this spec.
    """
    t_start = time.perf_counter()
    if chain is None or chain.spec is not spec:
        chain = build_chain(spec)
    # each test its own stream (the same seed in two tests must not give the same hits)
    ss = np.random.SeedSequence([spec.seed, zlib.crc32(spec.name.encode())])
    rng_range, *rng_runs = [np.random.default_rng(s) for s in ss.spawn(1 + spec.acquisition.runs)]
    ranges = autorange(chain, rng_range)
    fs = chain.daq.sample_rate_hz
    n = chain.daq.n_samples
    wf, wr = windows(spec, n, fs)
    p = spec.processing
    runs = []
    for r, rng in enumerate(rng_runs, start=1):
        t_run = time.perf_counter()
        force, resp, rows = record_run(chain, r, rng, ranges)
        acc = np.array([row.accepted for row in rows])
        est = h1_h2(force[acc], resp[acc], fs, wf, wr, bandwidth_hz=spec.acquisition.bandwidth_hz)
        peaks = tuple(
            tuple(pick_peaks(est.frequency_hz, est.H1[c], est.coherence[c],
                             f_min_hz=p.f_min_hz, f_max_hz=p.f_max_hz,
                             prominence_db=p.prominence_db, min_coherence=p.min_coherence,
                             exp_window_tau_s=p.exponential_tau_s))
            for c in range(est.H1.shape[0]))
        runs.append(RunResult(r, force, resp, acc, tuple(rows), wf, wr, est, peaks))
        if progress:
            progress(r, spec.acquisition.runs, int(acc.sum()), len(rows),
                     time.perf_counter() - t_run)
    result = TestResult(spec=spec, stage=chain.stage, modes=chain.modes,
                        sample_rate_hz=fs, n_samples=n, ranges_v=ranges,
                        force_v_per_n=chain.force_v_per_n,
                        response_v_per_ms2=chain.response_v_per_ms2,
                        runs=tuple(runs), summary=(), comparison=(),
                        elapsed_s=0.0)
    summary = summarise(result, load_table(spec.table_path))
    comparison = tuple(r for r in summary if r["table_row"] is not None)
    return replace(result, summary=tuple(summary), comparison=comparison,
                   elapsed_s=time.perf_counter() - t_start)


def summarise(result: TestResult, table) -> list[dict]:
    """One row per mode seen across the runs: mean/std, table partner, model partner."""
    spec = result.spec
    m = result.modes
    rows = []
    for c, ch in enumerate(spec.responses):
        groups = summarise_runs([run.peaks[c] for run in result.runs], RUN_GROUP_TOL_HZ)
        f = np.array([g.frequency_hz_mean for g in groups])
        matches = match(table, f, None, max_rel_error=TABLE_MATCH_REL, rows=spec.table_rows)
        by_group = {mt.index: mt for mt in matches if mt.index is not None}
        elastic = np.flatnonzero(~m.rigid)
        for gi, g in enumerate(groups):
            mt = by_group.get(gi)
            d = np.abs(m.frequency_hz[elastic] - g.frequency_hz_mean)
            j = int(elastic[np.argmin(d)]) if elastic.size else None
            near = j is not None and d.min() <= max(MODEL_MATCH_HZ,
                                                    MODEL_MATCH_REL * g.frequency_hz_mean)
            agrees = (shape_agrees(mt.table.shape, m.labels[j].motions())
                      if (mt is not None and near) else None)
            rows.append({
                "test": spec.name, "channel": ch.dof_id, "reference": spec.excitation.dof_id,
                "peak_hz_mean": g.frequency_hz_mean, "peak_hz_std": g.frequency_hz_std,
                "damping_ratio_mean": g.damping_ratio_mean,
                "damping_ratio_std": g.damping_ratio_std, "n_runs": g.n_runs,
                "table_row": mt.table.row if mt else None,
                "table_experiment_hz": mt.table.experiment_hz if mt else None,
                "table_simulation_hz": mt.table.simulation_hz if mt else None,
                "error_pct": mt.error_pct if mt else None,
                "error_sim_pct": mt.error_sim_pct if mt else None,
                "shape_agrees": agrees,
                "model_mode": (j + 1) if near else None,
                "model_mode_hz": float(m.frequency_hz[j]) if near else None,
                "model_error_hz": float(g.frequency_hz_mean - m.frequency_hz[j]) if near else None,
                "model_damping_ratio": float(m.damping_ratio[j]) if near else None,
                "model_mode_label": m.labels[j].text() if near else None,
            })
    return rows
