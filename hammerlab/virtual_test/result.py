"""Result objects of a virtual test. They carry data only; CSV, plots and HDF5 live in
`hammerlab.export` and take these objects."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np


@dataclass(frozen=True)
class HitRow:
    """One hit as the operator made it, accepted or rejected (with why)."""

    run: int
    hit: int
    accepted: bool
    reason: str
    peak_force_n: float
    pulse_duration_s: float
    position_offset_m: tuple
    injected_double: bool
    injected_overload: bool
    trigger_shift_samples: int

    def as_dict(self) -> dict:
        d = asdict(self)
        dx, dy = d.pop("position_offset_m")
        d["position_offset_1_m"], d["position_offset_2_m"] = dx, dy
        return d


@dataclass(frozen=True)
class RunResult:
    """One run (a Testlab 'run'): every hit's records, the windows and the averaged FRF."""

    run: int
    force_n: np.ndarray          # hits x samples, N (all hits, rejected included)
    response_ms2: np.ndarray     # hits x channels x samples, m/s^2
    accepted: np.ndarray         # bool per hit
    hits: tuple                  # HitRow per hit
    window_force: np.ndarray     # samples
    window_response: np.ndarray  # samples
    frf: object                  # hammerlab.frf.estimators.FRFEstimate (0..bandwidth)
    peaks: tuple                 # per channel: tuple of hammerlab.identification.peaks.Peak


@dataclass(frozen=True)
class TestResult:
    """A whole virtual test: the model it ran on, its runs, and the summary rows."""

    spec: object                 # hammerlab.virtual_test.config.TestSpec
    stage: object                # the stage with the sensor masses
    modes: object                # its modes (the ground truth)
    sample_rate_hz: float
    n_samples: int
    ranges_v: tuple              # (force, response) ADC ranges, V
    force_v_per_n: float
    response_v_per_ms2: float
    runs: tuple
    summary: tuple               # dict rows, see chain.summarise
    comparison: tuple
    elapsed_s: float

    @property
    def frequency_hz(self) -> np.ndarray:
        return self.runs[0].frf.frequency_hz

    def mean_frf(self):
        """H1 and coherence averaged over the runs (the paper averaged its 4 repetitions)."""
        H1 = np.mean([r.frf.H1 for r in self.runs], axis=0)
        H2 = np.mean([r.frf.H2 for r in self.runs], axis=0)
        coh = np.mean([r.frf.coherence for r in self.runs], axis=0)
        return H1, H2, coh
