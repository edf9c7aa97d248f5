"""The virtual impact test, wired stage by stage: hammer -> structure -> sensor -> DAQ ->
hit screening -> windows -> H1/H2 -> peaks -> comparison.

`build_chain` turns a `TestSpec` into the fixed parts of a test (`Chain`): the stage with
the sensor masses and its modes, the hammer and tip, the accelerometer and charge
amplifier, the DAQ, and the two linear systems of the measurement in pole-residue form,
cascaded (structure accelerance x sensor x anti-alias filter; load cell x anti-alias
filter). The DAQ's analog anti-alias filter is part of both, so a mode above the Nyquist
frequency is attenuated before sampling instead of folding back.

The measurement pipeline is four stages, each a function with plain inputs and outputs:

1. `measure`: a chain's records, run by run (`records`: trigger, noise, overloads, ADC,
   and the hit screening of `screening`);
2. `estimate`: a run's FRFs (`frf.estimators.h1_h2` over the accepted hits);
3. `identify`: the modes of the runs' and the pooled FRFs by the method of
   `IdentifySettings` (`identification.pooled_runs`, or the peaks of
   `identification.peaks`);
4. `compare`: each mode with its model partner and its row of the paper's table
   (`summary`).

`run_test` composes them for a test (and synthesises the pooled FRF from the identified
model, `identification.synthesis`); the survey (`survey.runner`) composes the same stages
per measurement, and `hammerlab identify` runs `identify` on a stored file's FRFs.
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
from ..identification.pooled_runs import identify_test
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
from .summary import (estimates_from_identification, estimates_from_peak_lists,
                      peaks_outside_band, summarise)

__all__ = ["Chain", "build_chain", "stage_with_sensors", "instruments", "response_rows",
           "excitation_rows", "measurement_systems", "windows", "expected_h1",
           "pick_run_peaks", "identified_peaks", "rejection_summary",
           "RunRecords", "test_stream", "measure", "estimate", "IdentifySettings",
           "identify_settings", "Identified", "identify", "table_rows", "compare",
           "run_test"]


@dataclass(frozen=True)
class Chain:
    """Everything fixed for one measurement: model, transfer functions, DAQ.

    ``spec`` holds the settings the records are made with (acquisition, hammer scatter,
    noise, processing); what is measured (the excitation and response rows) is the chain's
    own, so one test's settings serve every measurement of a survey. ``measurement``
    names the measurement in messages (the spec's name when empty).
    """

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
    sensor_rows: np.ndarray      # responses x n_dof: what each sensor reads (axis + transverse)
    excitation_row: np.ndarray   # n_dof: displacement of the hit point along the hit
    plane_axes: np.ndarray       # 2 x 3: the surface directions of the position scatter
    force_v_per_n: float
    response_v_per_ms2: float
    frequency_route: FrequencyRoute | None = None   # frequency-dependent stiffness
    measurement: str = ""

    @property
    def name(self) -> str:
        """The measurement's name in messages."""
        return self.measurement or self.spec.name

    @property
    def n_responses(self) -> int:
        return int(self.axis_rows.shape[0])


@dataclass(frozen=True)
class FrequencyRoute:
    """The response of a stage with frequency-dependent stiffness, from its FRF.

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
    return Chain(spec=spec, stage=stage, modes=m, hammer=hammer, tip=tip, sensor=sensor,
                 amplifier=amp, daq=daq, force_sys=force_sys, response_sys=response_sys,
                 axis_rows=axis_rows, sensor_rows=out, excitation_row=r0, plane_axes=plane,
                 force_v_per_n=hammer.sensitivity_v_per_n, response_v_per_ms2=v_per_ms2,
                 frequency_route=route)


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
        G = direct_frf(chain.modes, np.atleast_2d(chain.sensor_rows), chain.excitation_row[None, :],
                       f, "accelerance", exp_window_tau_s=tau)[:, 0]
        sens = sensor_transfer(chain.sensor, chain.amplifier)(s)
        return G * sens[None, :] / chain.response_v_per_ms2
    G = chain.response_sys(s)[:, 0] / chain.force_sys(s)[None, :]
    return G * chain.force_v_per_n / chain.response_v_per_ms2





def pick_run_peaks(est, settings: IdentifySettings) -> tuple:
    """Peak picking on one FRF estimate, per channel: a tuple of `Peak` tuples."""
    return tuple(
        tuple(pick_peaks(est.frequency_hz, est.H1[c], est.coherence[c],
                         f_min_hz=settings.band_hz[0], f_max_hz=settings.band_hz[1],
                         prominence_db=settings.prominence_db,
                         min_coherence=settings.min_coherence,
                         exp_window_tau_s=settings.exp_window_tau_s))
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


# ----------------------------------------------------------------------------- stages
# The measurement pipeline, one function per stage with plain inputs and outputs:
# measure (records) -> estimate (FRF per run) -> identify (modes) -> compare (rows).
# `run_test` composes them for a test, `survey.runner.run_survey` per measurement of a
# survey, `hammerlab identify` from a stored file.

@dataclass(frozen=True)
class RunRecords:
    """One run's records as the ADC read them (`records.record_run`): every hit's force
    (hits x samples, N) and response (hits x channels x samples, m/s^2), its `HitRow`s
    and whether each hit was accepted."""

    run: int
    force_n: np.ndarray
    response_ms2: np.ndarray
    hits: tuple
    accepted: np.ndarray


def test_stream(spec: TestSpec) -> np.random.SeedSequence:
    """A test's random stream: its seed and its name (the same seed in two tests must not
    give the same hits)."""
    return np.random.SeedSequence([spec.seed, zlib.crc32(spec.name.encode())])


def measure(chain: Chain, stream: np.random.SeedSequence, runs: int):
    """The records of one measurement: `TRIAL_HITS` ranging hits (`records.autorange`),
    then ``runs`` runs of hits until each has its accepted hits (`records.record_run`).

    ``stream`` spawns one generator for the ranging and one per run, in that order.
    Returns ``(ranges_v, records)``: the (force, response) ADC ranges, V, and an iterator
    over the runs' `RunRecords`, each made when the iterator reaches it (a caller may
    reduce a run to its spectra before the next one is recorded)."""
    rng_range, *rng_runs = [np.random.default_rng(s) for s in stream.spawn(1 + runs)]
    ranges = autorange(chain, rng_range)

    def records():
        for r, rng in enumerate(rng_runs, start=1):
            force, resp, rows = record_run(chain, r, rng, ranges)
            yield RunRecords(r, force, resp, tuple(rows),
                             np.array([row.accepted for row in rows]))
    return ranges, records()


def estimate(records: RunRecords, *, windows: tuple, sample_rate_hz: float,
             bandwidth_hz: float):
    """A run's FRF estimate (`frf.estimators.h1_h2`) over its accepted hits, with the
    ``(force, response)`` ``windows`` (`windows`), from 0 to ``bandwidth_hz``."""
    wf, wr = windows
    return h1_h2(records.force_n, records.response_ms2, sample_rate_hz, wf, wr,
                 bandwidth_hz=bandwidth_hz, use=records.accepted)


@dataclass(frozen=True)
class IdentifySettings:
    """How modes are identified from FRFs: ``method`` ``polymax`` (the wide-band
    identification, `identification.pooled_runs.identify_test`) or ``peaks`` (peak picking,
    `identification.peaks.pick_peaks`); the band (Hz), the exponential window's time
    constant (s, None without), the highest pLSCF order, the peak picking's prominence
    (dB) and coherence threshold, and the user's pick for the wide-band method
    (``select_hz`` or ``poles_rad_s``, None: the automatic selection)."""

    method: str
    band_hz: tuple
    exp_window_tau_s: float | None
    max_order: int
    prominence_db: float
    min_coherence: float
    select_hz: tuple | None = None
    poles_rad_s: np.ndarray | None = None


def identify_settings(processing, **changes) -> IdentifySettings:
    """The `IdentifySettings` of a test's ``processing`` section, with ``changes``."""
    p = processing
    return replace(IdentifySettings(method=p.method, band_hz=(p.f_min_hz, p.f_max_hz),
                                    exp_window_tau_s=p.exponential_tau_s,
                                    max_order=p.max_order, prominence_db=p.prominence_db,
                                    min_coherence=p.min_coherence), **changes)


@dataclass(frozen=True)
class Identified:
    """The modes of a measurement by its method: the `summary.ModeEstimate`s, each run's
    picked peaks (per run, per channel; peak picking only, else empty) and the wide-band
    identification (None for peak picking)."""

    method: str
    estimates: tuple
    run_peaks: tuple = ()
    identification: object = None


def identify(run_frfs, pooled, settings: IdentifySettings) -> Identified:
    """The modes of FRFs measured in runs (``run_frfs``) and pooled (``pooled``): the one
    place that decides the method. Peak picking picks each run's channels
    (`pick_run_peaks`) and groups the peaks over the runs
    (`summary.estimates_from_peak_lists`); the wide-band method identifies the runs and
    the pooled FRF together (`identification.pooled_runs.identify_test`,
    `summary.estimates_from_identification`). Each estimate's ``channel`` indexes the
    FRFs' first axis."""
    run_frfs = list(run_frfs)
    if settings.method == "peaks":
        peaks = tuple(pick_run_peaks(est, settings) for est in run_frfs)
        n_channels = pooled.H1.shape[0]
        found = estimates_from_peak_lists([[rp[c] for rp in peaks]
                                           for c in range(n_channels)])
        return Identified("peaks", tuple(found), peaks, None)
    ident = identify_test(run_frfs, pooled, band_hz=settings.band_hz,
                          exp_window_tau_s=settings.exp_window_tau_s,
                          max_order=settings.max_order, select_hz=settings.select_hz,
                          poles_rad_s=settings.poles_rad_s)
    return Identified(settings.method, tuple(estimates_from_identification(ident)), (), ident)


def table_rows(spec: TestSpec) -> tuple:
    """The rows of the paper's table a test is compared with (its ``table_rows``, or all)."""
    return tuple(t for t in load_table(spec.table_path)
                 if spec.table_rows is None or t.row in spec.table_rows)


def compare(spec: TestSpec, chain: Chain, identified: Identified, table, *, nominal=None,
            synthesis=None) -> tuple:
    """The summary rows of a test (`summary.summarise`): each identified mode with its model
    partner in the chain's model (by MAC over the response axes) and its row of ``table``
    through ``nominal`` (`bare_rows` of the test's spec when None)."""
    if nominal is None:
        nominal = bare_rows(spec, table)
    return summarise(spec, chain.modes, list(identified.estimates), table, identified.method,
                     nominal=nominal, shape_rows=chain.axis_rows, synthesis=synthesis)


def run_test(spec: TestSpec, progress=None, chain: Chain | None = None,
             nominal=None, on_records=None, on_run=None) -> TestResult:
    """Run the whole virtual test: `measure` -> `estimate` (per run) -> `identify` ->
    `compare`.

    ``chain`` may be passed when it was already built (by validation) for this spec.
    ``nominal`` (``(Modes, comparison.matching.RowAssignment)`` of a campaign's nominal
    model) makes each mode keep the table row of its MAC-tracked nominal mode.
    ``progress(run, runs, accepted, hits, seconds, why)`` is called after each run; ``why``
    says why hits were rejected (``"2 double hit, 1 force overload"``, empty if none).
    ``on_records(force_n, response_ms2)`` is called with each run's records as soon as
    they are made (`hammerlab run` starts compressing them for the file meanwhile).
    ``on_run(run, sample_rate_hz)`` is called with each `RunResult` as soon as its FRF is
    estimated (`hammerlab run` has the first run's force figure drawn while the test goes
    on); its ``peaks`` are empty. The runs of the result are these, with their peaks.
    """
    t_start = time.perf_counter()
    if chain is None or chain.spec is not spec:
        chain = build_chain(spec)
    ranges, records = measure(chain, test_stream(spec), spec.acquisition.runs)
    fs = chain.daq.sample_rate_hz
    wf, wr = windows(spec, chain.daq.n_samples, fs)
    runs = []
    t_run = time.perf_counter()
    for rec in records:
        est = estimate(rec, windows=(wf, wr), sample_rate_hz=fs,
                       bandwidth_hz=spec.acquisition.bandwidth_hz)
        runs.append(RunResult(rec.run, rec.force_n, rec.response_ms2, rec.accepted,
                              rec.hits, wf, wr, est, ()))
        if on_records is not None:       # the result's own (read-only) records
            on_records(runs[-1].force_n, runs[-1].response_ms2)
        if on_run is not None:
            on_run(runs[-1], fs)
        if progress:
            progress(rec.run, spec.acquisition.runs, int(rec.accepted.sum()), len(rec.hits),
                     time.perf_counter() - t_run, rejection_summary(rec.hits))
        t_run = time.perf_counter()
    average = pool(run.frf for run in runs)
    found = identify([run.frf for run in runs], average, identify_settings(spec.processing))
    ident = found.identification
    synthesis = None
    if ident is None:
        runs = [replace(run, peaks=peaks) for run, peaks in zip(runs, found.run_peaks)]
    else:
        runs = [replace(run, peaks=identified_peaks(run.frf, idf))
                for run, idf in zip(runs, ident.runs)]
        synthesis = frf_synthesis(ident.diagram, average.frequency_hz, average.H1)
    f = average.frequency_hz
    table = table_rows(spec)
    bare = bare_rows(spec, table)       # the file's model rows; the rows' own unless given
    axis = np.array([modal_frf(chain.modes, row, chain.excitation_row, f, "accelerance")
                     for row in chain.axis_rows])
    return TestResult(spec=spec, stage=chain.stage, modes=chain.modes, hammer=chain.hammer,
                      tip=chain.tip, sensor=chain.sensor, amplifier=chain.amplifier,
                      daq=chain.daq, ranges_v=ranges, force_v_per_n=chain.force_v_per_n,
                      response_v_per_ms2=chain.response_v_per_ms2, runs=tuple(runs),
                      average=average, expected_h1=expected_h1(chain, f), model_axis=axis,
                      table=table,
                      summary=compare(spec, chain, found, table,
                                      nominal=bare if nominal is None else nominal,
                                      synthesis=synthesis),
                      outside_band=peaks_outside_band(spec, average), identification=ident,
                      synthesis=synthesis, bare=bare,
                      elapsed_s=time.perf_counter() - t_start)
