"""Result objects of a modal survey: data only (read-only arrays). CSV, plots, HDF5, UFF and
the HTML report live in `hammerlab.export` and take these objects.

A `SurveyResult` carries everything its readers need: the survey's settings, the tested
structure and its modes (the truth the survey is compared with), the measured DOFs, the
FRF matrix of every run and of all runs pooled, the identification, the measured shapes
and their rigid fits, MAC and AutoMAC, the pairs with the model's modes, which model
modes the survey could see, the table rows, and per identified mode one `SurveyModeRow`
(the columns of ``modes.csv``, the JSON output and the HDF5 ``modes`` table).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..arrays import readonly
from ..columns import TableRow, column as _col

if TYPE_CHECKING:
    from ..identification.pooled_runs import TestIdentification
    from ..structure.modal import Modes
    from ..structure.model import Stage
    from .config import SurveySpec

__all__ = ["SurveyModeRow", "MeasurementRow", "ConsistencyRow", "TableSummary",
           "SurveyResult"]


@dataclass(frozen=True)
class SurveyModeRow(TableRow):
    """One identified mode of the survey: frequency, damping and MPC over the runs, the
    mean phase deviation (deg) and complexity (a fraction, 0 real to 0.5; shown in %) of
    its measured shape (its column of `SurveyResult.shapes`; `modal_metrics.mpd_deg`,
    `modal_metrics.complexity`), the label of that shape, its model partner (by MAC and
    frequency) and its row of the paper's table (by frequency and the measured shape);
    ``doubtful`` and ``doubt`` flag a mode doubtful as one mode and say why
    (`identification.doubt`: such a mode has no table row)."""

    mode: int = _col("1", "mode", "int")
    frequency_hz: float = _col("Hz", "frequency [Hz]", "float")
    frequency_hz_std: float = _col("Hz", "std [Hz]", "float")
    damping_ratio: float = _col("1", "damping [%]", "float")
    damping_ratio_std: float = _col("1", "damping std [%]", "float")
    n_runs: int = _col("1", "runs", "int")
    mpc: float = _col("1", "MPC [-]", "float")
    mpd_deg: float = _col("deg", "MPD [deg]", "float")
    complexity: float = _col("1", "complexity [%]", "float")
    body: str = _col("", "body", "str")
    motion: str = _col("", "motion", "str")
    share: float = _col("1", "KE share [-]", "float")
    label: str = _col("", "measured shape (body, motion, KE share)", "str")
    fit_residual: float | None = _col("1", "rigid-fit residual [-]", "float")
    fit_residual_max: float | None = _col("1", "worst body residual [-]", "float")
    model_mode: int | None = _col("1", "model mode", "int")
    model_mode_hz: float | None = _col("Hz", "model [Hz]", "float")
    model_damping_ratio: float | None = _col("1", "model damping [%]", "float")
    model_label: str | None = _col("", "model mode label", "str")
    mac: float | None = _col("1", "MAC [-]", "float")
    model_error_hz: float | None = _col("Hz", "test - model [Hz]", "float")
    damping_error_pct: float | None = _col("%", "damping vs model [%]", "float")
    label_agrees: bool | None = _col("", "label = model's", "bool")
    table_row: int | None = _col("1", "row", "int")
    table_experiment_hz: float | None = _col("Hz", "paper exp [Hz]", "float")
    error_pct: float | None = _col("%", "error vs exp [%]", "float")
    shape_agrees: bool | None = _col("", "shape ok", "bool")
    doubtful: bool = _col("", "doubtful", "bool")
    doubt: str = _col("", "doubt (why)", "str")


@dataclass(frozen=True)
class MeasurementRow(TableRow):
    """One measurement of the survey: its excitation, responses, ranges and hits."""

    index: int = _col("1", "measurement", "int")
    set_index: int = _col("1", "sensor set", "int")
    excitation: str = _col("", "excitation", "str")
    responses: str = _col("", "responses", "str")
    force_range_v: float = _col("V", "force range [V]", "float")
    response_range_v: float = _col("V", "response range [V]", "float")
    hits: int = _col("1", "hits", "int")
    accepted: int = _col("1", "accepted", "int")
    rejected_because: str = _col("", "rejected because", "str")


@dataclass(frozen=True)
class ConsistencyRow(TableRow):
    """Roving accelerometer: one model mode as each sensor set's structure has it."""

    model_mode: int = _col("1", "model mode", "int")
    model_mode_hz: float = _col("Hz", "bare structure [Hz]", "float")
    label: str = _col("", "model mode label", "str")
    set_min_hz: float = _col("Hz", "lowest over the sets [Hz]", "float")
    set_max_hz: float = _col("Hz", "highest over the sets [Hz]", "float")
    spread_hz: float = _col("Hz", "spread [Hz]", "float")
    half_power_bandwidth_hz: float = _col("Hz", "half-power bandwidth [Hz]", "float")
    spread_per_bandwidth: float = _col("1", "spread / bandwidth [-]", "float")
    identified_hz: float | None = _col("Hz", "identified [Hz]", "float")
    identified_std_hz: float | None = _col("Hz", "identified std [Hz]", "float")


@dataclass(frozen=True)
class TableSummary:
    """The paper's table measured by the survey alone (frequencies and measured shapes)."""

    rows: int
    matched: int
    shapes_agree: int
    max_abs_error_pct: float | None
    mean_abs_error_pct: float | None


@dataclass(frozen=True)
class SurveyResult:
    """A whole modal survey (module doc)."""

    spec: SurveySpec
    stage: Stage                  # the tested structure (blocks, fixed sensors)
    modes: Modes                  # its modes: the truth
    hammer: object
    tip: object
    sensor: object
    amplifier: object
    daq: object
    outputs: tuple                # (point, direction name) per output row
    output_directions: np.ndarray  # (n_out, 3) unit vectors
    references: tuple             # ChannelSpec per reference column
    measurements: tuple           # MeasurementRow
    hits: tuple                   # per measurement: per run: tuple of HitRow
    frequency_hz: np.ndarray      # lines, Hz
    H1: np.ndarray                # (n_out, n_ref, lines), all runs pooled, (m/s^2)/N
    coherence: np.ndarray         # (n_out, n_ref, lines)
    n_averages: int               # per FRF, pooled
    runs_H1: np.ndarray           # (runs, n_out, n_ref, lines)
    runs_coherence: np.ndarray    # (runs, n_out, n_ref, lines)
    identification: TestIdentification
    shapes: np.ndarray            # (n_out, n_modes) measured shapes, complex, largest 1
    rigid_q: np.ndarray           # (n_dof, n_modes) fitted rigid motions
    fit_residual: np.ndarray      # (n_bodies, n_modes)
    body_rank: np.ndarray         # (n_bodies,) observed rigid motions
    body_dofs: np.ndarray         # (n_bodies,) measured DOFs per body
    labels: tuple                 # ModeLabel of each measured shape
    model_band: np.ndarray        # model mode indices compared (elastic, in the band)
    model_shapes: np.ndarray      # (n_out, n_band) model shapes at the measured DOFs
    mac: np.ndarray               # (n_modes, n_band)
    automac: np.ndarray           # (n_modes, n_modes)
    model_automac: np.ndarray     # (n_band, n_band): the model shapes' MAC with each other
    pairs: tuple                  # (test index, model index) pairs
    visible: dict                 # model mode index -> prominence, dB (visible modes)
    table: tuple                  # TableMode rows
    table_matches: tuple          # comparison.table.Match per table row
    table_summary: TableSummary
    rows: tuple                   # SurveyModeRow per identified mode
    consistency: tuple = ()       # ConsistencyRow (roving accelerometer)
    H2: np.ndarray = None         # (n_out, n_ref, lines), pooled, (m/s^2)/N
    Gff: np.ndarray = None        # (n_out, n_ref, lines), pooled, N^2/Hz (the force's)
    Gyy: np.ndarray = None        # (n_out, n_ref, lines), pooled, (m/s^2)^2/Hz
    Gfy: np.ndarray = None        # (n_out, n_ref, lines), pooled, N (m/s^2)/Hz
    set_frequencies_hz: np.ndarray = None   # (n_sets, n_band), roving accelerometer
    timings_s: dict = field(default_factory=dict)
    elapsed_s: float = 0.0

    __test__ = False

    def __post_init__(self):
        for name in ("output_directions", "frequency_hz", "H1", "coherence", "runs_H1",
                     "runs_coherence", "shapes", "rigid_q", "fit_residual", "body_rank",
                     "body_dofs", "model_band", "model_shapes", "mac", "automac",
                     "model_automac", "set_frequencies_hz", "H2", "Gff", "Gyy", "Gfy"):
            v = getattr(self, name)
            if v is not None:
                object.__setattr__(self, name, readonly(np.asarray(v)))

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def output_ids(self) -> tuple:
        return tuple(f"{p}:{d}" for p, d in self.outputs)

    @property
    def reference_ids(self) -> tuple:
        return tuple(r.dof_id for r in self.references)

    @property
    def n_modes(self) -> int:
        return int(self.shapes.shape[1])

    def checks(self):
        """The driving-point and reciprocity checks (`frf.checks.survey_checks`) of the
        pooled FRF matrix over the analysis band, at the identified modes, with the pooled
        identification's residues: what the report computes from the stored file."""
        from ..frf.checks import survey_checks
        p = self.spec.base.processing
        d = self.identification.diagram
        return survey_checks(self.frequency_hz, self.H1, self.coherence, self.output_ids,
                             self.reference_ids,
                             np.array([r.frequency_hz for r in self.rows], float),
                             getattr(d, "residues", None), (p.f_min_hz, p.f_max_hz))
