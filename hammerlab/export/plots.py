"""PNG plots of a virtual test, laid out as a Testlab user reviews them."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np


def _figure(width_in: float, height_in: float):
    """A figure on the Agg canvas, without pyplot (no GUI, no global state, faster start)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=(width_in, height_in))
    FigureCanvasAgg(fig)
    return fig


#: savefig keywords of the figures a run writes: PNG at zlib level 1. Measured on the FRF
#: figure: 47 instead of 73 ms of encoding for 13 % more bytes (168 instead of 149 kB);
#: the pixels are the same
PNG = {"pil_kwargs": {"compress_level": 1}}

_CYCLE = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b")


def frf_view(result):
    """The `frfplot.FRFView` of a test result (`frfplot.build_frf_view`, the builder
    `hammerlab report` uses on the file)."""
    from .frfplot import build_frf_view
    spec = result.spec
    av = result.average
    p = spec.processing
    return build_frf_view(
        test=spec.name, description=spec.description, reference=spec.excitation.dof_id,
        channels=[c.dof_id for c in spec.responses], frequency_hz=av.frequency_hz,
        average_h1=av.H1, coherence=av.coherence, gff=av.Gff, n_averages=av.n_averages,
        runs=[(f"run_{r.run:02d}", r.frf.H1) for r in result.runs],
        modes=[(r.channel, r.peak_hz_mean, r.table_row) for r in result.summary],
        table=[(t.row, t.experiment_hz) for t in result.table],
        band_hz=(p.f_min_hz, p.f_max_hz), min_coherence=p.min_coherence,
        outside_band=[(c, f) for c, f, _ in result.outside_band], method=p.method,
        synthesis=result.synthesis, expected_h1=result.expected_h1)


def plot_frf(result, path: Path, unwrapped_phase: bool = False) -> Path:
    """|H1|, phase and coherence of every channel, runs and pooled average, identified
    modes, Table 2 and the usable band (`frfplot.draw_frf`, the report's figure too)."""
    return save_frf(frf_view(result), path, unwrapped_phase)


def save_frf(view, path: Path, unwrapped_phase: bool = False, frame=None) -> Path:
    """The FRF figure of an `FRFView` to the PNG ``path`` (in ``frame``, a
    `frfplot.frf_frame`, if given)."""
    from .frfplot import draw_frf
    draw_frf(view, unwrapped_phase=unwrapped_phase, frame=frame).savefig(path, **PNG)
    return path


@dataclass(frozen=True)
class ForceView:
    """What the force figure shows: one accepted hit of the first run, and that run's
    force autospectrum (N, s, Hz, N^2/Hz)."""

    force_n: np.ndarray              # the hit's force record
    sample_rate_hz: float
    hit: int
    run: int
    pulse_duration_s: float
    n_accepted: int
    frequency_hz: np.ndarray
    gff: np.ndarray                  # the run's mean force autospectrum


def force_view(result) -> ForceView:
    """The `ForceView` of a test result: the first accepted hit of its first run."""
    return run_force_view(result.runs[0], result.sample_rate_hz)


def run_force_view(run, sample_rate_hz: float) -> ForceView:
    """The `ForceView` of one run (`virtual_test.result.RunResult`) sampled at
    ``sample_rate_hz``: its first accepted hit (`hammerlab run` makes the first run's as
    soon as that run is recorded, `force_view` the same from the result)."""
    i = int(np.flatnonzero(run.accepted)[0])
    return ForceView(np.asarray(run.force_n[i]), float(sample_rate_hz),
                     int(run.hits[i].hit), int(run.run), float(run.hits[i].pulse_duration_s),
                     int(run.accepted.sum()), run.frf.frequency_hz, run.frf.Gff)


def plot_force(result, path: Path) -> Path:
    """The force pulse of the first accepted hit and the force autospectrum of the run."""
    return draw_force(force_view(result), path)


def draw_force(v: ForceView, path) -> Path:
    """The force figure of a `ForceView` to the PNG ``path`` (or a binary file object)."""
    fs = v.sample_rate_hz
    x = v.force_n
    t_ms = np.arange(x.size) / fs * 1e3
    k = int(np.argmax(x))
    lo, hi = max(0, k - int(0.004 * fs)), min(x.size, k + int(0.008 * fs))
    fig = _figure(11, 4)
    a1, a2 = fig.subplots(1, 2)
    a1.plot(t_ms[lo:hi], x[lo:hi], ".-", lw=0.8, ms=3)
    a1.set_xlabel("time [ms]")
    a1.set_ylabel("force [N]")
    a1.set_title(f"hit {v.hit} of run {v.run}: peak {x[k]:.0f} N, "
                 f"contact {v.pulse_duration_s * 1e3:.2f} ms", fontsize=9, y=1.0)
    a1.grid(True, alpha=0.3)
    f = v.frequency_hz
    gff = v.gff
    ref = gff[1]
    a2.plot(f[1:], 10 * np.log10(np.maximum(gff[1:], 1e-30) / ref), lw=0.8,
            label="measured (exponential-windowed)")
    from ..excitation.hammer import half_sine_spectrum
    T = v.pulse_duration_s
    F = np.abs(half_sine_spectrum(1.0, T, f)) ** 2
    a2.plot(f[1:], 10 * np.log10(np.maximum(F[1:], 1e-30) / F[1]), lw=0.8, ls="--",
            color="0.4", label=f"half-sine, T = {T * 1e3:.2f} ms (closed form)")
    a2.legend(loc="lower left", fontsize=8)
    a2.set_xlabel("frequency [Hz]")
    a2.set_ylabel("force autospectrum [dB re first line]")
    a2.set_ylim(-60, 5)
    a2.axhline(-10, color="0.5", ls=":", lw=0.8)
    a2.set_title(f"mean force autospectrum, {v.n_accepted} accepted hits", fontsize=9,
                 y=1.0)            # y given: no title search
    a2.grid(True, alpha=0.3)
    fig.subplots_adjust(left=0.07, right=0.98, top=0.9, bottom=0.13, wspace=0.25)
    fig.savefig(path, dpi=100, format="png", **PNG)
    return path
