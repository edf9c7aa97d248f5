"""The summary of a test: one `SummaryRow` per mode seen across the runs, per channel.

The modes come from the test's identification method: peak picking (the runs' peaks
grouped into modes, `identification.peaks.summarise_runs`) or the wide-band
identification (`identification.identify_test`: the modes paired over the runs). Each
has a model partner (the model mode it is: `comparison.matching.partner`) and, through it,
its row of the paper's table by the one matcher every command uses: the row
`comparison.matching.assign_rows` gives the partner's MAC-tracked mode in the bare stage
(all the model's modes compete, as in `hammerlab modes --compare`), kept while the
partner's kinetic-energy label in the test's own model agrees with the row. The error is the measured frequency's
against the row's experiment column (beyond the paper's 10 %, TABLE_MATCH_REL, the reports
flag it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..comparison.matching import PARTNER_HZ, PARTNER_REL, macs_with, partner, track
from ..comparison.table import shape_agrees
from ..identification.peaks import peak_candidates, summarise_runs
from .result import SummaryRow

__all__ = ["TABLE_MATCH_REL", "MODEL_MATCH_HZ", "MODEL_MATCH_REL", "RUN_GROUP_TOL_HZ",
           "ModeEstimate", "estimates_from_peaks", "estimates_from_identification",
           "summarise", "peaks_outside_band"]

TABLE_MATCH_REL = 0.10          # the paper's claim: every mode within 10 %
MODEL_MATCH_HZ = PARTNER_HZ     # a mode names the model mode within this distance...
MODEL_MATCH_REL = PARTNER_REL   # ...or this fraction, whichever is larger
RUN_GROUP_TOL_HZ = 3.0          # peaks of different runs within this are one mode


@dataclass(frozen=True)
class ModeEstimate:
    """A mode of a test as an identification method gives it, before its partners are
    looked up: the channel it is seen best on, mean and std over the runs, runs found in."""

    channel: int
    frequency_hz: float
    frequency_hz_std: float
    damping_ratio: float
    damping_ratio_std: float
    n_runs: int
    mpc: float | None = None
    shape: object = None         # complex shape over the channels (wide-band), or None


def estimates_from_peaks(spec, runs) -> list[ModeEstimate]:
    """Peak picking: each channel's peaks grouped over the runs (`summarise_runs`)."""
    out = []
    for c in range(len(spec.responses)):
        for g in summarise_runs([run.peaks[c] for run in runs], RUN_GROUP_TOL_HZ):
            out.append(ModeEstimate(c, g.frequency_hz_mean, g.frequency_hz_std,
                                    g.damping_ratio_mean, g.damping_ratio_std, g.n_runs))
    return out


def estimates_from_identification(ident) -> list[ModeEstimate]:
    """Wide-band identification: the modes paired over the runs, each on the channel where
    its shape is largest."""
    out = []
    for m in ident.modes:
        c = int(np.argmax(np.abs(m.shape))) if np.size(m.shape) else 0
        out.append(ModeEstimate(c, m.frequency_hz, m.frequency_hz_std, m.damping_ratio,
                                m.damping_ratio_std, m.n_runs, float(m.mpc),
                                np.asarray(m.shape) if np.size(m.shape) >= 3 else None))
    return out


#: an estimate whose modal phase collinearity is below this is a blend of modes
BLEND_MPC = 0.9
#: ... and so is one whose measured shape has a MAC above this with two model modes
BLEND_MAC = 0.5


def blend(modes, estimate, shape_rows) -> bool:
    """Whether a mode estimate is doubtful as one mode (docs/modal-labels.md): its MPC
    (over two or more channels) is below `BLEND_MPC`, or its shape (three or more channels)
    has a MAC above `BLEND_MAC` with two elastic model modes near it (within the partner
    gate, `comparison.matching.PARTNER_HZ` / `PARTNER_REL`)."""
    shape = getattr(estimate, "shape", None)
    mpc = getattr(estimate, "mpc", None)
    n = 0 if shape is None else np.size(shape)
    # one channel's MPC is 1 by definition: a low MPC always comes from several channels
    if mpc is not None and np.isfinite(mpc) and mpc < BLEND_MPC:
        return True
    if n >= 3 and shape_rows is not None:
        f = np.asarray(modes.frequency_hz)
        gate = max(PARTNER_HZ, PARTNER_REL * estimate.frequency_hz)
        near = np.flatnonzero(~np.asarray(modes.rigid, bool)
                              & (np.abs(f - estimate.frequency_hz) <= gate))
        if near.size >= 2:
            return int(np.sum(macs_with(modes, shape, shape_rows, near) > BLEND_MAC)) >= 2
    return False


def summarise(spec, modes, estimates, table, method: str, *, nominal,
              shape_rows=None, synthesis=None) -> tuple[SummaryRow, ...]:
    """Summary rows of a test: each mode estimate with its model partner and its row of the
    paper's table, by the one matcher (`comparison.matching`).

    The partner is the model mode the estimate is (by MAC over the channels where the test
    measured a shape on 3 or more of them, ``shape_rows`` the channels' coordinate rows;
    by frequency otherwise). The row is that of the partner's MAC-tracked mode in the
    ``nominal`` model, ``(Modes, RowAssignment)``: the bare stage (`chain.bare_rows`), or a
    campaign's nominal model; it is kept only while the test's own model still gives the
    partner a shape that agrees with the row. A blend (`blend`) and its partner get no row.
    ``synthesis`` (`identification.synthesis.Synthesis` of the pooled FRF, or None) gives
    each row its FRF's synthesis correlation and error.
    """
    m = modes
    part = []
    for e in estimates:
        shape = getattr(e, "shape", None)
        part.append(partner(m, e.frequency_hz, shape=shape, shape_rows=shape_rows))
    blends = [blend(m, e, shape_rows) for e in estimates]
    doubtful = {j for j, b in zip(part, blends) if b and j is not None}
    nominal_modes, nominal_assignment = nominal
    tracked = track(m, nominal_modes)

    def row_match(j):
        mt = None if j is None else nominal_assignment.match_for(tracked.get(j))
        return mt if mt is not None and shape_agrees(mt.table, m.labels[j]) else None

    rows = []
    order = sorted(range(len(estimates)), key=lambda i: (estimates[i].channel,
                                                         estimates[i].frequency_hz))
    for i in order:
        g, j = estimates[i], part[i]
        ch = spec.responses[g.channel]
        mt = None if blends[i] or j in doubtful else row_match(j)
        t = mt.table if mt is not None else None
        rows.append(SummaryRow(
            test=spec.name, channel=ch.dof_id, reference=spec.excitation.dof_id,
            peak_hz_mean=g.frequency_hz, peak_hz_std=g.frequency_hz_std,
            damping_ratio_mean=g.damping_ratio,
            damping_ratio_std=g.damping_ratio_std, n_runs=g.n_runs,
            table_row=t.row if t else None,
            table_experiment_hz=t.experiment_hz if t else None,
            table_simulation_hz=t.simulation_hz if t else None,
            error_pct=100 * (g.frequency_hz - t.experiment_hz) / t.experiment_hz if t else None,
            error_sim_pct=100 * (g.frequency_hz - t.simulation_hz) / t.simulation_hz
            if t else None,
            shape_agrees=shape_agrees(t, m.labels[j]) if t else None,
            model_mode=(j + 1) if j is not None else None,
            model_mode_hz=float(m.frequency_hz[j]) if j is not None else None,
            model_error_hz=float(g.frequency_hz - m.frequency_hz[j]) if j is not None else None,
            model_damping_ratio=float(m.damping_ratio[j]) if j is not None else None,
            model_mode_label=m.labels[j].text() if j is not None else None,
            method=method, mpc=g.mpc,
            synthesis_correlation=None if synthesis is None
            else float(synthesis.correlation[g.channel, 0]),
            synthesis_error_pct=None if synthesis is None
            else float(synthesis.error_pct[g.channel, 0])))
    return tuple(rows)


#: peaks are looked for outside the analysis band up to this fraction of the bandwidth
OUTSIDE_TOP = 0.99


def peaks_outside_band(spec, average) -> tuple:
    """The peaks of the pooled FRF that lie outside the analysis band (below
    ``min_frequency`` or above ``max_frequency``, up to the bandwidth): found by the same
    prominence test, whatever their coherence, and reported (``(channel index, frequency
    Hz, coherence)``), not identified, where the coherence reaches the test's threshold
    (elsewhere a "peak" is noise, e.g. in the force spectrum's null). A user who sees them
    can widen the band."""
    p = spec.processing
    f = average.frequency_hz
    top = OUTSIDE_TOP * spec.acquisition.bandwidth_hz
    out = []
    for c in range(average.H1.shape[0]):
        for lo, hi in ((2.0 * (f[1] - f[0]), p.f_min_hz), (p.f_max_hz, top)):
            if hi - lo < 10 * (f[1] - f[0]):
                continue
            for pk in peak_candidates(f, average.H1[c], average.coherence[c], f_min_hz=lo,
                                      f_max_hz=hi, prominence_db=p.prominence_db,
                                      min_coherence=p.min_coherence):
                out.append((c, float(pk["f_start"]), float(pk["coh"])))
    return tuple(out)
