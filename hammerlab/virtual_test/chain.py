"""The virtual impact test, wired stage by stage: hammer -> structure -> sensor -> DAQ ->
hit screening -> windows -> H1/H2 -> peaks -> comparison.

`build_chain` turns a `TestSpec` into the fixed parts of a test (`Chain`): the stage with
the sensor masses and its modes, the hammer and tip, the accelerometer and charge
amplifier, the DAQ, and the two linear systems of the measurement in pole-residue form,
cascaded (structure accelerance x sensor x anti-alias filter; load cell x anti-alias
filter). The DAQ's analog anti-alias filter is part of both, so a mode above the Nyquist
frequency is attenuated before sampling instead of folding back. `run_test` then records
every run (`records`), screens the hits (`screening`), estimates the FRFs
(`frf.estimators`), identifies the modes (`identification.testwide`, or picks the peaks,
`identification.peaks`), synthesises the pooled FRF from the identified model
(`identification.synthesis`) and summarises (`summary`).
"""

from __future__ import annotations

import time
import zlib
from dataclasses import dataclass, replace

import numpy as np

from ..comparison.table import load_table
from ..excitation.hammer import ENDEVCO_2302_10, Hammer, Tip
from ..frf.estimators import h1_h2, pool
from ..frf.windows import exponential_window, force_window
from ..identification.peaks import Peak, pick_peaks
from ..identification.synthesis import frf_synthesis
from ..identification.testwide import identify_test
from ..poleres import PoleResidue
from ..sensors import daq as daqmod
from ..sensors.accelerometer import (SENSORS, Accelerometer, ChargeAmplifier,
                                     highpass_corner_for_lower_limit_hz, sensor_transfer)
from ..structure.config import load_stage
from ..arrays import readonly
from ..structure.modal import Modes, accelerance_pole_residue, direct_frf, frf as modal_frf
from ..structure.modal import modes as solve_modes
from ..structure.model import AddedMass, Stage, assemble, position_row
from .config import TestSpec
from .records import autorange, record_run
from .result import RunResult, TestResult
from .summary import (estimates_from_identification, estimates_from_peaks,
                      peaks_outside_band, summarise)

__all__ = ["Chain", "build_chain", "stage_with_sensors", "instruments", "response_rows",
           "excitation_rows", "measurement_systems", "windows", "expected_h1",
           "run_peaks", "identified_peaks", "rejection_summary", "run_test"]


@dataclass(frozen=True)
class Chain:
    """Everything fixed for a test: model, transfer functions, DAQ."""

    spec: TestSpec
    stage: Stage
    modes: Modes
    hammer: Hammer
    tip: Tip
    sensor: Accelerometer
    amplifier: ChargeAmplifier
    daq: daqmod.DAQ
    force_sys: PoleResidue       # N -> V at the ADC (hammer sensitivity x anti-alias)
    response_sys: PoleResidue    # N -> V, channels (responses, 3): nominal, d/dx1, d/dx2
    axis_rows: np.ndarray        # responses x n_dof: displacement along each sensor axis
    excitation_row: np.ndarray   # n_dof: displacement of the hit point along the hit
    plane_axes: np.ndarray       # 2 x 3: the surface directions of the position scatter
    force_v_per_n: float
    response_v_per_ms2: float
    frequency_route: FrequencyRoute | None = None   # frequency-dependent stiffness


@dataclass(frozen=True)
class FrequencyRoute:
    """The response of a stage with frequency-dependent stiffness, from its FRF (issue 16).

    Modal superposition needs a constant K; with K(f) the exact response is the inverse
    transform of FRF x pulse spectrum. ``transfer`` holds the whole response chain
    (structure by a direct solve with K(f) at every line, sensor, charge amplifier,
    anti-alias filter; V per N, channels (responses, 3) x lines) on the lines of a record
    `LONG_RECORDS` times the DAQ's, so that the free decay of the modes has died out before
    the transform wraps around.
    """

    n_long: int                  # samples of the long record
    transfer: np.ndarray         # (responses, 3, lines of the long record), V/N

    def __post_init__(self):
        object.__setattr__(self, "transfer", readonly(self.transfer))


#: the FRF route's record is this many DAQ records long (wrap-around of the decay below
#: exp(-3 * 2 s / tau) for every mode of time constant tau under 2 s)
LONG_RECORDS = 4


def stage_with_sensors(spec: TestSpec) -> Stage:
    """The test's stage (with its overrides, pose and motors) carrying the accelerometers'
    masses at the response points."""
    stage = _bare_stage(spec)
    from ..errors import InputError
    for ch in (spec.excitation, *spec.responses):
        if ch.point not in stage.points:
            names = list(stage.points)
            known = ", ".join(names[:8]) + (f" (+{len(names) - 8} more)" if len(names) > 8
                                            else "")
            raise InputError(f"no point of that name in {spec.stage_path.name}; known: "
                             f"{known}", file=ch.source or spec.file,
                             key=ch.key or "excitation.point", value=ch.point)
    if spec.sensor.added_mass:
        sensor = SENSORS[spec.sensor.model]
        stage = stage.with_added_masses(
            [AddedMass(f"sensor_{i + 1}", ch.point, sensor.mass_kg)
             for i, ch in enumerate(spec.responses)])
    return stage


def bare_rows(spec: TestSpec, table) -> tuple:
    """``(Modes, RowAssignment)`` of the test's stage without the accelerometers' masses:
    the rows `hammerlab modes --compare` gives the stage's modes. A test's modes keep the
    row of their MAC-tracked partner in it, so the same mode is the same row in `run` and
    `modes --compare` even where a sensor's mass moves a shape across a labelling line."""
    from ..comparison.matching import assign_rows
    from ..structure.modal import modes as solve
    from ..structure.model import assemble
    m = solve(assemble(_bare_stage(spec)))
    return m, assign_rows(table, m, rows=spec.table_rows)


def _bare_stage(spec: TestSpec) -> Stage:
    """The test's stage with its overrides, pose and motors, without the sensors."""
    return load_stage(spec.stage_path, overrides=spec.stage_overrides,
                      settings=spec.stage_settings, pose_override=spec.pose_m,
                      motors_override=spec.motors)


def _plane_axes(direction: np.ndarray) -> np.ndarray:
    """Two unit vectors spanning the surface plane normal to ``direction``."""
    k = int(np.argmax(np.abs(direction)))
    return np.eye(3)[[i for i in range(3) if i != k]]


def instruments(spec: TestSpec) -> tuple[Hammer, Tip, Accelerometer, ChargeAmplifier,
                                          daqmod.DAQ]:
    """The hammer (with its tip), accelerometer, charge amplifier and DAQ of a test's
    settings."""
    hammer = replace(ENDEVCO_2302_10, name=spec.hammer.model,
                     head_mass_kg=spec.hammer.head_mass_kg,
                     sensitivity_v_per_n=spec.hammer.sensitivity_v_per_n,
                     range_n=spec.hammer.range_n)
    sensor = SENSORS[spec.sensor.model]
    amp = ChargeAmplifier(gain_v_per_c=spec.sensor.amplifier_gain_v_per_c,
                          highpass_hz=highpass_corner_for_lower_limit_hz(sensor.f_low_hz),
                          output_range_v=spec.sensor.amplifier_range_v)
    daq = daqmod.DAQ(bandwidth_hz=spec.acquisition.bandwidth_hz,
                     resolution_hz=spec.acquisition.resolution_hz,
                     adc_bits=spec.acquisition.adc_bits)
    return hammer, hammer.tip(spec.hammer.tip), sensor, amp, daq


def response_rows(stage: Stage, responses, sensor: Accelerometer,
                  transverse_angle_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """Coordinate rows of the response channels (n_resp x n_dof): along each sensor axis,
    and what the sensor reads (its axis plus its transverse sensitivity along the
    direction at ``transverse_angle_rad`` in the mounting plane)."""
    pose = stage.pose_m
    axis_rows, out = [], []
    for ch in responses:
        body = stage.points[ch.point].body
        pos = stage.point_position_m(ch.point)
        axis = position_row(stage, pose, body, pos, ch.direction)
        t1, t2 = _plane_axes(ch.direction)
        ang = transverse_angle_rad
        trans = position_row(stage, pose, body, pos, np.cos(ang) * t1 + np.sin(ang) * t2)
        axis_rows.append(axis)
        out.append(axis + sensor.transverse_sensitivity * trans)
    return np.array(axis_rows), np.array(out)


def excitation_rows(stage: Stage, ex) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The hit's coordinate row and its exact derivatives along the surface plane:
    ``(row (n_dof), rows (3 x n_dof): nominal, d/dx1, d/dx2, plane axes (2 x 3))``."""
    pose = stage.pose_m
    body = stage.points[ex.point].body
    pos = stage.point_position_m(ex.point)
    plane = _plane_axes(ex.direction)
    r0 = position_row(stage, pose, body, pos, ex.direction)
    in_rows = np.array([r0] + [position_row(stage, pose, body, pos + u, ex.direction) - r0
                               for u in plane])
    return r0, in_rows, plane


def measurement_systems(m: Modes, out_rows: np.ndarray, in_rows: np.ndarray,
                        sensor: Accelerometer, amp: ChargeAmplifier, daq: daqmod.DAQ,
                        hammer: Hammer) -> tuple[PoleResidue, PoleResidue]:
    """The two linear systems of the measurement in pole-residue form: the load cell x
    anti-alias filter (N -> V), and structure accelerance x sensor x anti-alias filter
    (N -> V, channels (n_resp, n_in) for the ``in_rows``)."""
    aa = daqmod.antialias_filter(daq)
    struct = accelerance_pole_residue(m, out_rows, in_rows)
    response_sys = struct.cascade(sensor_transfer(sensor, amp)).cascade(aa)
    return aa.scaled(hammer.sensitivity_v_per_n), response_sys


def build_chain(spec: TestSpec) -> Chain:
    """The fixed parts of the test of ``spec`` (module docstring)."""
    stage = stage_with_sensors(spec)
    m = solve_modes(assemble(stage))
    hammer, tip, sensor, amp, daq = instruments(spec)
    axis_rows, out = response_rows(stage, spec.responses, sensor,
                                   spec.sensor.transverse_angle_rad)
    r0, in_rows, plane = excitation_rows(stage, spec.excitation)
    v_per_ms2 = sensor.charge_sensitivity_c_per_ms2 * amp.gain_v_per_c
    route = None
    if m.assembly.is_dynamic:
        # K(f): no pole-residue form; the chain is its FRF, applied to each pulse spectrum
        aa = daqmod.antialias_filter(daq)
        force_sys = aa.scaled(hammer.sensitivity_v_per_n)
        n_long = LONG_RECORDS * daq.n_samples
        f = np.fft.rfftfreq(n_long, 1.0 / daq.sample_rate_hz)
        s = 2j * np.pi * f
        H = direct_frf(m, out, in_rows, f, "accelerance")                 # (n_resp, 3, L)
        route = FrequencyRoute(n_long, H * (sensor_transfer(sensor, amp)(s) * aa(s))[None, None, :])
        response_sys = None
    else:
        force_sys, response_sys = measurement_systems(m, out, in_rows, sensor, amp, daq, hammer)
    return Chain(spec, stage, m, hammer, tip, sensor, amp, daq, force_sys, response_sys,
                 axis_rows, r0, plane, hammer.sensitivity_v_per_n, v_per_ms2,
                 route)


def windows(spec: TestSpec, n: int, fs: float) -> tuple[np.ndarray, np.ndarray]:
    """The force and response windows of the test's processing settings."""
    p = spec.processing
    wf = force_window(n, fs, 0.0, p.force_window_s, p.force_taper_s)
    if p.exponential_tau_s is None:
        return wf, np.ones(n)
    # starts at the record start so that force and response see one exponential over their
    # whole support: then H1 is exactly the FRF with every pole shifted by -1/tau
    we = exponential_window(n, fs, p.exponential_tau_s, 0.0)
    return (wf * we if p.exponential_on_force else wf), we


def expected_h1(chain: Chain, frequency_hz) -> np.ndarray:
    """What a noise-free test reads ((m/s^2)/N, channels x lines): the exact analog chain
    (structure with sensor mass, transverse pick-up, sensor and charge amplifier; the
    anti-alias filter cancels between the channels) at ``s = i w + 1/tau``, the exponential
    window's pole shift."""
    tau = chain.spec.processing.exponential_tau_s
    f = np.asarray(frequency_hz, float)
    s = 2j * np.pi * f + (1.0 / tau if tau else 0.0)
    if chain.frequency_route is not None:
        # K(f) is known on the real axis only: the window's shift is applied to everything
        # but the bearings' k(f), taken at |w| (`direct_frf`)
        _, out = response_rows(chain.stage, chain.spec.responses, chain.sensor,
                               chain.spec.sensor.transverse_angle_rad)
        G = direct_frf(chain.modes, np.atleast_2d(out), chain.excitation_row[None, :], f,
                       "accelerance", exp_window_tau_s=tau)[:, 0]
        sens = sensor_transfer(chain.sensor, chain.amplifier)(s)
        return G * sens[None, :] / chain.response_v_per_ms2
    G = chain.response_sys(s)[:, 0] / chain.force_sys(s)[None, :]
    return G * chain.force_v_per_n / chain.response_v_per_ms2





def run_peaks(spec: TestSpec, est) -> tuple:
    """Peak picking on one run's FRFs, per channel (``processing.method: peaks``)."""
    p = spec.processing
    return tuple(
        tuple(pick_peaks(est.frequency_hz, est.H1[c], est.coherence[c],
                         f_min_hz=p.f_min_hz, f_max_hz=p.f_max_hz,
                         prominence_db=p.prominence_db, min_coherence=p.min_coherence,
                         exp_window_tau_s=p.exponential_tau_s))
        for c in range(est.H1.shape[0]))


def identified_peaks(est, idf) -> tuple:
    """A run's wide-band modes as per-channel `Peak` rows (each on the channel where its
    shape is largest), so the per-run tables read alike for both methods; the half-power
    damping and the prominence are not measured by this method (NaN)."""
    f = est.frequency_hz
    out = [[] for _ in range(est.H1.shape[0])]
    for r in range(idf.n_modes):
        c = int(np.argmax(np.abs(idf.shapes[:, r]))) if idf.shapes.size else 0
        k = int(np.argmin(np.abs(f - idf.frequency_hz[r])))
        out[c].append(Peak(frequency_hz=float(idf.frequency_hz[r]),
                           damping_ratio=float(idf.damping_ratio[r]),
                           damping_ratio_half_power=float("nan"),
                           magnitude=float(np.abs(est.H1[c, k])),
                           coherence=float(est.coherence[c, k]), line_index=k,
                           prominence_db=float("nan")))
    return tuple(tuple(x) for x in out)


def rejection_summary(rows) -> str:
    """Why hits were rejected, one count per rejected hit and reason set, in the
    screening's order: ``"2 force + response overload, 1 double hit"``."""
    from .screening import REASONS
    counts: dict = {}
    for row in rows:
        if row.accepted or not row.reason:
            continue
        reasons = sorted(row.reason.split("; "), key=lambda r: REASONS.index(r)
                         if r in REASONS else len(REASONS))
        over = [r[:-len(" overload")] for r in reasons if r.endswith(" overload")]
        rest = [r for r in reasons if not r.endswith(" overload")]
        words = ([" + ".join(over) + " overload"] if over else []) + rest
        key = ", ".join(words)
        counts[key] = counts.get(key, 0) + 1
    return ", ".join(f"{n} {why}" for why, n in counts.items())


def run_test(spec: TestSpec, progress=None, chain: Chain | None = None,
             nominal=None, on_records=None, on_run=None) -> TestResult:
    """Run the whole virtual test: all runs, FRFs, peaks, comparison.

    ``chain`` may be passed when it was already built (by validation) for this spec.
    ``nominal`` (``(Modes, comparison.matching.RowAssignment)`` of a campaign's nominal
    model) makes each mode keep the table row of its MAC-tracked nominal mode.
    ``progress(run, runs, accepted, hits, seconds, why)`` is called after each run; ``why``
    says why hits were rejected (``"2 double hit, 1 force overload"``, empty if none).
    ``on_records(force_n, response_ms2)`` is called with each run's records as soon as
    they are made (`hammerlab run` starts compressing them for the file meanwhile).
    ``on_run(run, sample_rate_hz)`` is called with each `RunResult` as soon as it is
    complete (its FRF estimated; `hammerlab run` has the first run's force figure drawn
    while the test goes on). The runs of the result are these, with their picked peaks.
    """
    t_start = time.perf_counter()
    if chain is None or chain.spec is not spec:
        chain = build_chain(spec)
    # each test its own stream (the same seed in two tests must not give the same hits)
    ss = np.random.SeedSequence([spec.seed, zlib.crc32(spec.name.encode())])
    rng_range, *rng_runs = [np.random.default_rng(s) for s in ss.spawn(1 + spec.acquisition.runs)]
    ranges = autorange(chain, rng_range)
    fs = chain.daq.sample_rate_hz
    wf, wr = windows(spec, chain.daq.n_samples, fs)
    p = spec.processing
    runs = []
    for r, rng in enumerate(rng_runs, start=1):
        t_run = time.perf_counter()
        force, resp, rows = record_run(chain, r, rng, ranges)
        acc = np.array([row.accepted for row in rows])
        est = h1_h2(force, resp, fs, wf, wr, bandwidth_hz=spec.acquisition.bandwidth_hz,
                    use=acc)
        peaks = run_peaks(spec, est) if p.method == "peaks" else ()
        runs.append(RunResult(r, force, resp, acc, tuple(rows), wf, wr, est, peaks))
        if on_records is not None:       # the result's own (read-only) records
            on_records(runs[-1].force_n, runs[-1].response_ms2)
        if on_run is not None:
            on_run(runs[-1], fs)
        if progress:
            progress(r, spec.acquisition.runs, int(acc.sum()), len(rows),
                     time.perf_counter() - t_run, rejection_summary(rows))
    average = pool(run.frf for run in runs)
    ident = synthesis = None
    if p.method == "peaks":
        estimates = estimates_from_peaks(spec, runs)
    else:
        ident = identify_test([run.frf for run in runs], average,
                              band_hz=(p.f_min_hz, p.f_max_hz),
                              exp_window_tau_s=p.exponential_tau_s, max_order=p.max_order)
        runs = [replace(run, peaks=identified_peaks(run.frf, idf))
                for run, idf in zip(runs, ident.runs)]
        estimates = estimates_from_identification(ident)
        synthesis = frf_synthesis(ident.diagram, average.frequency_hz, average.H1)
    f = average.frequency_hz
    table = tuple(t for t in load_table(spec.table_path)
                  if spec.table_rows is None or t.row in spec.table_rows)
    axis = np.array([modal_frf(chain.modes, row, chain.excitation_row, f, "accelerance")
                     for row in chain.axis_rows])
    if nominal is None:
        nominal = bare_rows(spec, table)
    return TestResult(spec=spec, stage=chain.stage, modes=chain.modes, hammer=chain.hammer,
                      tip=chain.tip, sensor=chain.sensor, amplifier=chain.amplifier,
                      daq=chain.daq, ranges_v=ranges, force_v_per_n=chain.force_v_per_n,
                      response_v_per_ms2=chain.response_v_per_ms2, runs=tuple(runs),
                      average=average, expected_h1=expected_h1(chain, f), model_axis=axis,
                      table=table,
                      summary=summarise(spec, chain.modes, estimates, table, p.method,
                                        nominal=nominal, shape_rows=chain.axis_rows,
                                        synthesis=synthesis),
                      outside_band=peaks_outside_band(spec, average), identification=ident,
                      synthesis=synthesis,
                      elapsed_s=time.perf_counter() - t_start)
