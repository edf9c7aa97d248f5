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
        """H1, H2 and coherence of all the runs' accepted hits pooled (the paper averaged
        its 4 repetitions): the runs' averaged spectra, weighted by their hit counts, are
        averaged again, and the estimators and the coherence are formed from those."""
        w = np.array([r.frf.n_averages for r in self.runs], float)
        w = w / w.sum()
        Gff = np.tensordot(w, np.array([r.frf.Gff for r in self.runs]), axes=1)
        Gyy = np.tensordot(w, np.array([r.frf.Gyy for r in self.runs]), axes=1)
        Gfy = np.tensordot(w, np.array([r.frf.Gfy for r in self.runs]), axes=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            H1 = Gfy / Gff[None, :]
            H2 = Gyy / np.conj(Gfy)
            coh = np.clip(np.abs(Gfy) ** 2 / (Gff[None, :] * Gyy), 0.0, 1.0)
        return H1, H2, coh
