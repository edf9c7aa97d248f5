"""Result objects of a virtual test. They carry data only (read-only arrays); CSV, plots
and HDF5 live in `hammerlab.export` and take these objects.

A `TestResult` carries everything its readers need, so that no writer or plotter rebuilds
the chain or re-reads a config: the stage and its modes (the ground truth), the hammer,
tip, sensor, amplifier and DAQ it was measured with, the runs, the pooled average, the
exact noise-free expectation of H1, the table rows it was compared with, and the summary
rows (`SummaryRow`, whose fields define the columns of summary.csv, the HDF5 summary table,
the JSON output and the HTML report).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..arrays import readonly
from ..columns import TableRow, column as _col

if TYPE_CHECKING:
    from ..comparison.table import TableMode
    from ..excitation.hammer import Hammer, Tip
    from ..frf.estimators import FRFEstimate
    from ..identification.synthesis import Synthesis
    from ..identification.pooled_runs import TestIdentification
    from ..sensors.accelerometer import Accelerometer, ChargeAmplifier
    from ..sensors.daq import DAQ
    from ..structure.modal import Modes
    from ..structure.model import Stage
    from .config import TestSpec

__all__ = ["HitRow", "SummaryRow", "RunResult", "TestResult"]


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
        d = dataclasses.asdict(self)
        dx, dy = d.pop("position_offset_m")
        d["position_offset_1_m"], d["position_offset_2_m"] = dx, dy
        return d


@dataclass(frozen=True)
class SummaryRow(TableRow):
    """One mode seen across the runs of a test: mean and std over runs, its partner in the
    paper's table and its partner among the model's own modes (None where there is none).

    The fields, in order, are the columns of every summary table hammerlab writes; each
    field's metadata gives its unit and a readable header (`columns`, `units`, `headers`).
    ``synthesis_correlation`` and ``synthesis_error_pct`` are those of the row's FRF
    (channel / reference: the same for every mode of it; `identification.synthesis`),
    None without a synthesis (peak picking).
    ``doubtful`` and ``doubt`` flag a mode doubtful as one mode and say why
    (`identification.doubt`); such a mode has no table row.
    """

    test: str = _col("", "test", "str")
    channel: str = _col("", "channel", "str")
    reference: str = _col("", "reference", "str")
    peak_hz_mean: float = _col("Hz", "peak [Hz]", "float")
    peak_hz_std: float = _col("Hz", "std [Hz]", "float")
    damping_ratio_mean: float = _col("1", "damping [%]", "float")
    damping_ratio_std: float = _col("1", "damping std [%]", "float")
    n_runs: int = _col("1", "runs", "int")
    table_row: int | None = _col("1", "row", "int")
    table_experiment_hz: float | None = _col("Hz", "paper exp [Hz]", "float")
    table_simulation_hz: float | None = _col("Hz", "paper sim [Hz]", "float")
    error_pct: float | None = _col("%", "error vs exp [%]", "float")
    error_sim_pct: float | None = _col("%", "error vs sim [%]", "float")
    shape_agrees: bool | None = _col("", "shape ok", "bool")
    model_mode: int | None = _col("1", "model mode", "int")
    model_mode_hz: float | None = _col("Hz", "model [Hz]", "float")
    model_error_hz: float | None = _col("Hz", "peak - model [Hz]", "float")
    model_damping_ratio: float | None = _col("1", "model damping [%]", "float")
    model_mode_label: str | None = _col("", "model mode label", "str")
    method: str = _col("", "method", "str")
    mpc: float | None = _col("1", "MPC [-]", "float")
    synthesis_correlation: float | None = _col("1", "synthesis correlation [-]", "float")
    synthesis_error_pct: float | None = _col("%", "synthesis error [%]", "float")
    doubtful: bool = _col("", "doubtful", "bool")
    doubt: str = _col("", "doubt (why)", "str")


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
    frf: FRFEstimate             # 0..bandwidth, accepted hits
    peaks: tuple                 # per channel: tuple of identification.peaks.Peak

    def __post_init__(self):
        for name in ("force_n", "response_ms2", "accepted", "window_force",
                     "window_response"):
            object.__setattr__(self, name, readonly(getattr(self, name)))


@dataclass(frozen=True)
class TestResult:
    """A whole virtual test: what it ran on and with, its runs, and the summary rows."""

    spec: TestSpec
    stage: Stage                 # the stage with the sensor masses
    modes: Modes                 # its modes (the ground truth)
    hammer: Hammer
    tip: Tip
    sensor: Accelerometer
    amplifier: ChargeAmplifier
    daq: DAQ
    ranges_v: tuple              # (force, response) ADC ranges, V
    force_v_per_n: float
    response_v_per_ms2: float
    runs: tuple                  # RunResult per run
    average: FRFEstimate         # all runs' accepted hits pooled (`frf.estimators.pool`)
    expected_h1: np.ndarray      # channels x lines: the noise-free H1 of the exact chain
    model_axis: np.ndarray       # channels x lines: structure accelerance along the axis
    table: tuple                 # TableMode rows this test is compared with
    summary: tuple               # SummaryRow per mode and channel
    elapsed_s: float
    outside_band: tuple = ()     # (channel index, Hz, coherence) peaks outside the band
    identification: TestIdentification | None = None   # the wide-band identification
    synthesis: Synthesis | None = None   # the pooled FRF's synthesis from its identification
    # (Modes, comparison.matching.RowAssignment) of the stage without the accelerometers
    # against the table (`chain.bare_rows`: `hammerlab modes --compare`), None if not made
    bare: tuple | None = None

    __test__ = False             # not a pytest test class

    def __post_init__(self):
        for name in ("expected_h1", "model_axis"):
            object.__setattr__(self, name, readonly(getattr(self, name)))

    @property
    def sample_rate_hz(self) -> float:
        return self.daq.sample_rate_hz

    @property
    def n_samples(self) -> int:
        return self.daq.n_samples

    @property
    def frequency_hz(self) -> np.ndarray:
        return self.average.frequency_hz

    @property
    def comparison(self) -> tuple:
        """The summary rows with a partner in the paper's table."""
        return tuple(r for r in self.summary if r.table_row is not None)

    def driving_points(self) -> tuple:
        """The driving-point checks (`frf.checks.one_reference_driving_points`) of every
        response on the excitation's point and axis, over the analysis band: at the pooled
        diagram's modes with their residues (wide-band), or at the channel's summary peaks
        without residues (peak picking); empty for a test that is not a driving point."""
        from ..frf.checks import one_reference_driving_points
        spec, avg = self.spec, self.average
        ids = [ch.dof_id for ch in spec.responses]
        diagram = self.identification.diagram if self.identification else None
        if diagram is not None and getattr(diagram, "residues", None) is not None:
            modes = {"mode_hz": diagram.frequency_hz,
                     "residues": np.asarray(diagram.residues)[:, 0]}
        else:
            modes = {"peaks_hz": [[r.peak_hz_mean for r in self.summary if r.channel == c]
                                  for c in ids]}
        return one_reference_driving_points(
            spec.excitation.dof_id, ids, avg.frequency_hz, avg.H1, avg.coherence,
            (spec.processing.f_min_hz, spec.processing.f_max_hz), **modes)
