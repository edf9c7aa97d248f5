"""Documented limits (docs/limits.md): plausibility bounds for physical values, and size
limits for jobs, estimated before anything is allocated.

A value outside its plausibility bound is physical nonsense for a precision stage and its
test (a 1e300 N/m bearing gives 1e150 Hz modes; a 1e-300 kg/m^3 density a singular mass
matrix): it is refused like a typo, naming the file, the key and the value. A job whose
estimated memory or time exceeds `MAX_JOB_BYTES` or `MAX_JOB_SECONDS` is refused with the
estimate, naming the key that makes it large; a user who means it sets
``HAMMERLAB_ALLOW_LARGE=1`` (or passes ``--allow-large`` where a command offers it).
"""

from __future__ import annotations

import math
import os

from .errors import InputError

__all__ = ["ALLOW_LARGE_ENV", "MAX_JOB_BYTES", "MAX_JOB_SECONDS", "BOUNDS", "allow_large",
           "set_allow_large", "check_job", "human_bytes", "human_seconds",
           "estimate_test_job", "MAX_CAMPAIGN_CASES", "MAX_SEED", "FILM_BYTES_PER_CELL",
           "FILM_SECONDS_PER_CELL", "MAX_BATCH_HITS", "NOISE_PEAK_RMS"]

ALLOW_LARGE_ENV = "HAMMERLAB_ALLOW_LARGE"
#: a job (one virtual test, one film solve, one campaign plan) may take this much memory...
MAX_JOB_BYTES = 2 * 1024 ** 3
#: ... and this long, by the estimate
MAX_JOB_SECONDS = 600.0
#: cases in one campaign (a 10,000-case campaign is the scale target)
MAX_CAMPAIGN_CASES = 200_000
#: seeds are stored as 64-bit integers
MAX_SEED = 2 ** 63 - 1

# quantity -> (lower, upper) plausibility bounds in SI, inclusive; for the values a config
# gives for the stage, its bearings and its test (docs/limits.md gives the reasoning)
BOUNDS: dict[str, tuple[float, float]] = {
    "density": (1.0, 1e5),                 # kg/m^3: lighter than any solid .. above osmium x4
    "mass": (1e-6, 1e5),                   # kg: 1 mg .. 100 t
    "length": (-100.0, 100.0),             # m: coordinates of a machine
    "size": (1e-6, 100.0),                 # m: a part's dimension
    "stiffness": (1.0, 1e13),              # N/m: a soft mount .. a steel block in compression
    "rotational_stiffness": (1e-3, 1e12),  # N m/rad
    "damping_ratio": (0.0, 1.0),
    "frequency": (0.0, 1e6),               # Hz: up to 1 MHz
    "bandwidth": (1.0, 204_800.0),         # Hz: a DAQ's analysis band (Testlab: 204.8 kHz)
    "resolution": (1e-4, 1e4),             # Hz
    "time": (0.0, 3600.0),                 # s: windows, delays, records
    "force": (0.0, 1e6),                   # N
    "acceleration": (0.0, 1e7),            # m/s^2
    "voltage": (1e-6, 1e3),                # V: input and output ranges
    "voltage_per_force": (1e-9, 1e3),      # V/N
    "voltage_per_charge": (1e3, 1e15),     # V/C: 1 uV/pC .. 1000 V/pC
    "angle": (-10 * math.pi, 10 * math.pi),
    "gap": (0.05e-6, 1e-3),                # m: an air film, 50 nm .. 1 mm
    "pressure": (1.0, 1e8),                # Pa: absolute, up to 1000 bar
    "viscosity": (1e-7, 1e-2),             # Pa s: any gas (air 1.8e-5) .. a thin oil
    "gas_constant": (10.0, 1e4),           # J/(kg K): xenon 63 .. hydrogen 4124
    "temperature": (1.0, 2000.0),          # K
    "gap_step": (1e-9, 1e-5),              # m: a film solve's gap increment
    "analysis_frequency": (1e-3, 1e6),     # Hz: a film's squeeze frequencies
    "depth": (0.0, 1e-2),                  # m: a pocket or chamber recess, none .. 10 mm
    "feed_volume": (0.0, 1e-3),            # m^3: gas between a restrictor and its film, .. 1 L
    "tilt": (1e-9, 1e-2),                  # rad: a film's tilt for its moment, 1 nrad .. 10 mrad
}

#: a white-noise record of thousands of samples reaches about 4.3 x its rms; a level at
#: most this many rms above zero is crossed by noise alone in (nearly) every record
NOISE_PEAK_RMS = 5.0

#: bytes and seconds one cell of a film grid takes in the sparse LU (fill included), from
#: solves of the shipped grids (docs/limits.md)
FILM_BYTES_PER_CELL = 1500.0
FILM_SECONDS_PER_CELL = 4e-5


def allow_large() -> bool:
    """True when the user asked for jobs beyond the size limits (``HAMMERLAB_ALLOW_LARGE``)."""
    return os.environ.get(ALLOW_LARGE_ENV, "").strip().lower() in ("1", "true", "yes", "on")


def set_allow_large(on: bool) -> None:
    """Set the override for this process and the worker processes it starts."""
    if on:
        os.environ[ALLOW_LARGE_ENV] = "1"


def human_bytes(n: float) -> str:
    for unit, f in (("GiB", 1024 ** 3), ("MiB", 1024 ** 2), ("KiB", 1024)):
        if n >= f:
            return f"{n / f:.3g} {unit}"
    return f"{n:.0f} B"


def human_seconds(s: float) -> str:
    if s >= 86400:
        return f"{s / 86400:.3g} days"
    if s >= 3600:
        return f"{s / 3600:.3g} h"
    if s >= 60:
        return f"{s / 60:.3g} min"
    return f"{s:.3g} s"


def check_job(what: str, bytes_: float, seconds: float, *, file, key, value) -> None:
    """Refuse a job whose estimate exceeds the limits (unless `allow_large`)."""
    if allow_large():
        return
    if not (math.isfinite(bytes_) and bytes_ <= MAX_JOB_BYTES):
        raise InputError(f"{what} would need about {human_bytes(bytes_)} of memory (limit "
                         f"{human_bytes(MAX_JOB_BYTES)}; set {ALLOW_LARGE_ENV}=1 if you mean "
                         f"it)", file=file, key=key, value=value, has_value=True)
    if not (math.isfinite(seconds) and seconds <= MAX_JOB_SECONDS):
        raise InputError(f"{what} would take about {human_seconds(seconds)} (limit "
                         f"{human_seconds(MAX_JOB_SECONDS)}; set {ALLOW_LARGE_ENV}=1 if you "
                         f"mean it)", file=file, key=key, value=value, has_value=True)


# cost model of one virtual test, from bench/bench_test3.py (docs/limits.md): the
# closed-form records cost SECONDS_PER_SAMPLE_POLE_ROW per (sample x pole pair x output
# row); ESTIMATE_POLE_PAIRS stands for a stage of a few bodies with its sensor and
# anti-alias filter
SECONDS_PER_SAMPLE_POLE_ROW = 2e-9
ESTIMATE_POLE_PAIRS = 48
HIT_OVERHEAD = 1.15                # rejected hits replaced
#: hits simulated together (`virtual_test.records.record_run`): a batch's work arrays (the
#: pulse response of every axis and the noise) are bounded, so the working set grows only
#: with the records kept; all hits in one batch made page faults grow the time faster than
#: the hits (bench/bench_growth.py, docs/performance.md)
MAX_BATCH_HITS = 64


def estimate_test_job(n_samples: int, n_responses: int, runs: int, hits_per_run: int,
                      max_hits_per_run: int) -> tuple[float, float]:
    """(bytes, seconds) of one virtual test before it runs.

    Memory: every hit's force and response records are kept (runs x max hits x (1 +
    channels) x samples x 8 B), plus a batch's complex work arrays (3 excitation rows per
    channel, at most `MAX_BATCH_HITS` hits). Time: the closed-form records,
    `SECONDS_PER_SAMPLE_POLE_ROW` per sample, pole pair and output row.
    """
    rows = 3 * n_responses + 1
    kept = float(runs) * max_hits_per_run * (1 + n_responses) * n_samples * 8
    work = float(min(hits_per_run, MAX_BATCH_HITS)) * n_samples * (24 * rows + 16) + ESTIMATE_POLE_PAIRS * n_samples * 16
    seconds = (SECONDS_PER_SAMPLE_POLE_ROW * runs * hits_per_run * HIT_OVERHEAD
               * n_samples * ESTIMATE_POLE_PAIRS * rows)
    return kept + work, seconds
