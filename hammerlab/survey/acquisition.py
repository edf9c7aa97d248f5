"""The survey's measurements: the tested structure, one pole-residue system per structure
with every excitation row in it, and the records of every measurement reduced to spectra.

A survey is a sequence of measurements, each a fixed excitation DOF and a fixed set of
response channels hit ``runs x hits_per_run`` times, as a Testlab survey is a sequence of
runs over the points:

* roving hammer: one structure (the stage, the fixed reference accelerometers' masses and
  the hitting blocks) and one measurement per hammer DOF, every one responding at the
  references;
* roving accelerometer: one structure per sensor set (the stage with that set's
  triaxials), and one measurement per fixed hammer reference and set.

For each structure `build_set` makes the chain's systems once (`virtual_test.chain`'s
`instruments`, `response_rows`, `excitation_rows`, `measurement_systems`): all
excitation rows of the set are the inputs of one pole-residue system, whose channels
``(responses, excitations, 3)`` are then cut per excitation into the `Chain` of each
measurement (the survey's test settings, its own excitation and responses). Each
measurement runs the test's own stages (`virtual_test.chain.measure`: autorange on its own
trial hits, as Testlab ranges per point, then the trigger, noise, overloads, ADC and
screening of every virtual test; `virtual_test.chain.estimate`), and each run's records
are reduced to its averaged spectra before the next run: memory does not grow with the
number of points. Measurements are independent (each its own random stream, from the
seed and the measurement's DOF id), so they run on local worker processes.
"""

from __future__ import annotations

import os
import zlib
from dataclasses import dataclass, replace

import numpy as np

from ..arrays import readonly
from ..frf.estimators import pool
from ..poleres import PoleResidue
from ..structure.modal import Modes
from ..structure.modal import modes as solve_modes
from ..structure.model import AddedMass, Stage, assemble
from ..virtual_test.chain import (Chain, estimate, excitation_rows, instruments,
                                  measurement_systems, response_rows, windows)
from ..virtual_test.chain import measure as measure_records
from ..virtual_test.config import ChannelSpec
from ..structure.config import DIRECTIONS, load_stage
from .config import SurveySpec
from .geometry import stage_with_geometry

__all__ = ["Measurement", "MeasuredSpectra", "SurveySet", "bare_stage", "tested_stage",
           "survey_sets", "build_set", "measure", "measure_all", "frf_matrix", "MatrixFRF"]

#: below this many measurements the records are made in this process (a worker's start
#: and the spectra's way back cost more than they save)
PARALLEL_MIN_MEASUREMENTS = 16


@dataclass(frozen=True)
class Measurement:
    """One measurement: the hammer DOF, the response channels, and where its spectra go
    in the survey's FRF matrix (``outputs`` rows, ``reference`` column)."""

    index: int
    set_index: int
    excitation: ChannelSpec
    responses: tuple                  # ChannelSpec
    outputs: tuple                    # output row of each response channel (roving acc.)
    output: int | None                # roving hammer: the output row of the hammer DOF
    reference: int | None             # roving accelerometer: the reference column

    @property
    def name(self) -> str:
        return self.excitation.dof_id


@dataclass(frozen=True)
class MeasuredSpectra:
    """What a measurement leaves: each run's averaged spectral densities, the ADC ranges
    and every hit's screening (no time records)."""

    index: int
    ranges_v: tuple                   # (force, response) V
    runs: tuple                       # FRFEstimate per run (channels = responses)
    hits: tuple                       # per run: tuple of HitRow
    seconds: float                    # CPU time spent on it


@dataclass(frozen=True)
class SurveySet:
    """One structure of the survey with its measurements' chains."""

    index: int
    stage: Stage
    modes: Modes
    roving_points: tuple              # roving accelerometer: the set's sensor points
    chains: tuple                     # Chain per measurement of the set
    measurements: tuple               # Measurement per chain


def _channel(point: str, direction: str) -> ChannelSpec:
    return ChannelSpec(point, direction, np.array(DIRECTIONS[direction], float))


def bare_stage(spec: SurveySpec) -> Stage:
    """The survey's stage (its overrides, pose and motors) with the geometry's points
    among its named points, nothing added."""
    b = spec.base
    stage = load_stage(b.stage_path, overrides=b.stage_overrides, settings=b.stage_settings,
                       pose_override=b.pose_m, motors_override=b.motors)
    return stage_with_geometry(stage, spec.geometry)


def _sensor(spec: SurveySpec):
    _, _, sensor, _, _ = instruments(spec.base)
    if spec.method == "roving_accelerometer":
        sensor = replace(sensor, model=f"triaxial ({sensor.model} elements)",
                         mass_kg=spec.triaxial_mass_kg)
    return sensor


def tested_stage(spec: SurveySpec, roving_points=()) -> Stage:
    """The structure a measurement sees: the bare stage with the geometry's hitting
    blocks (glued on for the whole survey) and the fixed reference accelerometers (roving
    hammer) or the triaxials of one sensor set at ``roving_points`` (roving
    accelerometer)."""
    stage = bare_stage(spec)
    added = []
    if spec.method == "roving_hammer":
        if spec.base.sensor.added_mass:
            sensor = _sensor(spec)
            added += [AddedMass(f"reference_{i + 1}", r.point, sensor.mass_kg)
                      for i, r in enumerate(spec.references)]
    elif spec.base.sensor.added_mass:
        added += [AddedMass(f"triaxial_{p}", p, spec.triaxial_mass_kg) for p in roving_points]
    added += [AddedMass(f"block_{p.name}", p.name, p.block_kg)
              for p in spec.geometry.points if p.block_kg > 0]
    return stage.with_added_masses(added) if added else stage


def survey_sets(spec: SurveySpec) -> tuple[tuple, tuple]:
    """The measurements of the survey, grouped by structure: ``(sets, measurements)``
    with ``sets`` a tuple of (roving points, measurements) and ``measurements`` all of
    them in order."""
    outputs = spec.outputs
    if spec.method == "roving_hammer":
        resp = tuple(spec.references)
        ms = tuple(Measurement(k, 0, _channel(p, d), resp, (), k, None)
                   for k, (p, d) in enumerate(outputs))
        return (((), ms),), ms
    row = {o: k for k, o in enumerate(outputs)}
    groups, ms = [], []
    for s, points in enumerate(spec.sets):
        resp = tuple(_channel(p, a) for p in points for a in spec.geometry.point(p).frame)
        rows = tuple(row[(c.point, c.direction_name)] for c in resp)
        mine = []
        for j, ref in enumerate(spec.references):
            m = Measurement(len(ms), s, ref, resp, rows, None, j)
            ms.append(m)
            mine.append(m)
        groups.append((tuple(points), tuple(mine)))
    return tuple(groups), tuple(ms)


def build_set(spec: SurveySpec, index: int, roving_points, measurements) -> SurveySet:
    """The chains of one structure's measurements from ONE pole-residue system whose
    inputs are every measurement's excitation rows (module doc)."""
    stage = tested_stage(spec, roving_points)
    m = solve_modes(assemble(stage))
    hammer, tip, _, amp, daq = instruments(spec.base)
    sensor = _sensor(spec)
    responses = measurements[0].responses
    axis_rows, out = response_rows(stage, responses, sensor,
                                   spec.base.sensor.transverse_angle_rad)
    ex = [excitation_rows(stage, mm.excitation) for mm in measurements]
    in_rows = np.concatenate([rows for _, rows, _ in ex])
    force_sys, resp_sys = measurement_systems(m, out, in_rows, sensor, amp, daq, hammer)
    n_resp, n_ex = len(responses), len(measurements)
    res = resp_sys.residues.reshape(n_resp, n_ex, 3, -1)
    direct = resp_sys.direct.reshape(n_resp, n_ex, 3)
    v_per_ms2 = sensor.charge_sensitivity_c_per_ms2 * amp.gain_v_per_c
    chains = []
    for k, mm in enumerate(measurements):
        r0, _, plane = ex[k]
        chains.append(Chain(
            spec=spec.base, stage=stage, modes=m, hammer=hammer, tip=tip, sensor=sensor,
            amplifier=amp, daq=daq, force_sys=force_sys,
            response_sys=PoleResidue(resp_sys.poles, res[:, k], direct[:, k]),
            axis_rows=axis_rows, sensor_rows=out, excitation_row=r0, plane_axes=plane,
            force_v_per_n=hammer.sensitivity_v_per_n, response_v_per_ms2=v_per_ms2,
            measurement=f"{spec.name} {mm.name}"))
    return SurveySet(index, stage, m, tuple(roving_points), tuple(chains), tuple(measurements))


def _stream(spec: SurveySpec, mm: Measurement) -> np.random.SeedSequence:
    """A measurement's own random stream: the seed, the survey and the measurement's DOFs
    (so a point's hits do not depend on which worker made them, or in which order)."""
    key = f"{spec.name}|{mm.name}|{mm.set_index}"
    return np.random.SeedSequence([spec.seed, zlib.crc32(key.encode())])


def measure(spec: SurveySpec, chain: Chain, mm: Measurement) -> MeasuredSpectra:
    """Hit one measurement ``runs x hits_per_run`` times (autoranged first) and keep each
    run's averaged spectra: the test's stages `virtual_test.chain.measure` and
    `virtual_test.chain.estimate`, each run reduced before the next is recorded."""
    import time
    t0 = time.process_time()
    acq = spec.base.acquisition
    fs = chain.daq.sample_rate_hz
    wins = windows(spec.base, chain.daq.n_samples, fs)
    ranges, records = measure_records(chain, _stream(spec, mm), acq.runs)
    runs, hits = [], []
    for rec in records:
        runs.append(estimate(rec, windows=wins, sample_rate_hz=fs,
                             bandwidth_hz=acq.bandwidth_hz))
        hits.append(rec.hits)
    return MeasuredSpectra(mm.index, ranges, tuple(runs), tuple(hits),
                           time.process_time() - t0)


# the sets of the survey being measured, inherited by forked workers
_WORK: dict = {}


def _measure_job(key):
    spec, sets = _WORK["spec"], _WORK["sets"]
    s, k = key
    return measure(spec, sets[s].chains[k], sets[s].measurements[k])


def worker_count(spec: SurveySpec, n_measurements: int) -> int:
    """Local worker processes: the survey's ``workers``, or (auto) the cores this process
    may use, and 1 below PARALLEL_MIN_MEASUREMENTS measurements or without ``fork``."""
    if not hasattr(os, "fork"):
        return 1
    if spec.workers is not None:
        return max(1, min(spec.workers, n_measurements))
    if n_measurements < PARALLEL_MIN_MEASUREMENTS:
        return 1
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:
        cores = os.cpu_count() or 1
    return max(1, min(cores, n_measurements))


def measure_all(spec: SurveySpec, sets, progress=None) -> tuple:
    """Every measurement of every set (`measure`), in order, on local worker processes
    where that pays (`worker_count`). ``progress(done, total, measurement, spectra)`` is
    called as each measurement finishes."""
    keys = [(s.index, k) for s in sets for k in range(len(s.chains))]
    total = len(keys)
    workers = worker_count(spec, total)
    out: dict = {}
    if workers <= 1:
        for n, (s, k) in enumerate(keys, start=1):
            res = measure(spec, sets[s].chains[k], sets[s].measurements[k])
            out[res.index] = res
            if progress:
                progress(n, total, sets[s].measurements[k], res)
        return tuple(out[i] for i in sorted(out))
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from ..lifeline import pool_worker
    _WORK.update(spec=spec, sets=sets)
    try:
        ctx = mp.get_context("fork")
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx,
                                 initializer=pool_worker,
                                 initargs=(os.getpid(),)) as pool_:
            try:
                futures = {pool_.submit(_measure_job, key): key for key in keys}
                for n, fut in enumerate(as_completed(futures), start=1):
                    res = fut.result()
                    out[res.index] = res
                    s, k = futures[fut]
                    if progress:
                        progress(n, total, sets[s].measurements[k], res)
            except BaseException:    # a failure or a Ctrl-C: the queued ones are not run
                pool_.shutdown(cancel_futures=True)
                raise
    finally:
        _WORK.clear()
    return tuple(out[i] for i in sorted(out))


@dataclass(frozen=True)
class MatrixFRF:
    """A survey's FRFs as one matrix: H1 and coherence (n_out, n_ref, lines), the lines
    (Hz) and the averages per FRF; what `identification.identify_test` reads of an
    estimate. H2 and the one-sided densities Gff, Gyy, Gfy of the measurement each FRF
    comes from, same shape, when the estimates carry them."""

    frequency_hz: np.ndarray
    H1: np.ndarray                    # (m/s^2)/N
    coherence: np.ndarray             # 1
    n_averages: int
    H2: np.ndarray | None = None      # (m/s^2)/N
    Gff: np.ndarray | None = None     # N^2/Hz, the force's
    Gyy: np.ndarray | None = None     # (m/s^2)^2/Hz, the response's
    Gfy: np.ndarray | None = None     # N (m/s^2)/Hz, <conj(F) Y>

    def __post_init__(self):
        for name in ("frequency_hz", "H1", "coherence", "H2", "Gff", "Gyy", "Gfy"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, readonly(getattr(self, name)))


def frf_matrix(spec: SurveySpec, measurements, spectra, run: int | None = None) -> MatrixFRF:
    """The survey's FRF matrix of one run (1-based) or, with ``run`` None, of all runs
    pooled per measurement (`frf.estimators.pool`). Roving hammer: row = hammer DOF,
    column = reference accelerometer (reciprocity); roving accelerometer: row = sensor
    axis, column = hammer reference."""
    n_out, n_ref = len(spec.outputs), len(spec.references)
    est0 = spectra[0].runs[0]
    f = est0.frequency_hz
    shape = (n_out, n_ref, f.size)
    out = {"H1": np.zeros(shape, complex), "coherence": np.zeros(shape),
           "H2": np.zeros(shape, complex), "Gff": np.zeros(shape), "Gyy": np.zeros(shape),
           "Gfy": np.zeros(shape, complex)}
    n_avg = None
    for mm, ms in zip(measurements, spectra):
        est = pool(ms.runs) if run is None else ms.runs[run - 1]
        n_avg = est.n_averages if n_avg is None else min(n_avg, est.n_averages)
        at = mm.output if mm.output is not None else (list(mm.outputs), mm.reference)
        for name, arr in out.items():
            arr[at] = getattr(est, name)        # Gff (lines,) spreads over the references
    return MatrixFRF(f, out["H1"], out["coherence"], int(n_avg), out["H2"], out["Gff"],
                     out["Gyy"], out["Gfy"])
