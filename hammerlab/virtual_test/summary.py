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

from ..comparison.matching import (PARTNER_HZ, PARTNER_REL, near_macs,
                                   partner_from_arrays, track)
from ..comparison.table import shape_agrees
from ..identification.doubt import Doubt, judge, model_candidates, picked_candidates
from ..identification.peaks import peak_candidates, summarise_runs
from .result import SummaryRow

__all__ = ["TABLE_MATCH_REL", "MODEL_MATCH_HZ", "MODEL_MATCH_REL", "RUN_GROUP_TOL_HZ",
           "ModeEstimate", "estimates_from_peak_lists",
           "estimates_from_identification", "estimate_doubt", "shared_partner",
           "partners_and_doubts",
           "summarise", "peaks_outside_band"]

TABLE_MATCH_REL = 0.10          # the paper's claim: every mode within 10 %
MODEL_MATCH_HZ = PARTNER_HZ     # a mode names the model mode within this distance...
MODEL_MATCH_REL = PARTNER_REL   # ...or this fraction, whichever is larger
RUN_GROUP_TOL_HZ = 3.0          # peaks of different runs within this are one mode


@dataclass(frozen=True)
class ModeEstimate:
    """A mode of a test as an identification method gives it, before its partners are
    looked up: the channel it is seen best on, mean and std over the runs, runs found in;
    what its doubt is judged on (`identification.doubt`): its MPC and shape over
    ``n_channels`` response channels, its half-power band and the candidate poles in it."""

    channel: int
    frequency_hz: float
    frequency_hz_std: float
    damping_ratio: float
    damping_ratio_std: float
    n_runs: int
    mpc: float | None = None
    shape: object = None         # complex shape over the channels (wide-band, >= 3), or None
    n_channels: int = 1          # channels its MPC and shape are measured over
    band_hz: tuple | None = None         # half-power band (low, high), Hz
    candidates_hz: tuple = ()            # candidate poles in that band, Hz


def estimates_from_peak_lists(per_channel) -> list[ModeEstimate]:
    """Peak picking: ``per_channel[c][run]`` the `Peak` list of run ``run`` on channel
    ``c``; each channel's peaks grouped over the runs (`summarise_runs`), each mode with
    the candidate peaks of its half-power band (`identification.doubt.picked_candidates`:
    the other modes of its channel, a run's second peak in the band)."""
    out = []
    for c, per_run in enumerate(per_channel):
        groups = summarise_runs(per_run, RUN_GROUP_TOL_HZ)
        run_hz = [[p.frequency_hz for p in peaks] for peaks in per_run]
        for k, g in enumerate(groups):
            others = [h.frequency_hz_mean for i, h in enumerate(groups) if i != k]
            band, cands = picked_candidates(g.frequency_hz_mean, g.damping_ratio_mean,
                                            other_modes_hz=others, run_peaks_hz=run_hz,
                                            same_hz=RUN_GROUP_TOL_HZ)
            out.append(ModeEstimate(c, g.frequency_hz_mean, g.frequency_hz_std,
                                    g.damping_ratio_mean, g.damping_ratio_std, g.n_runs,
                                    band_hz=band, candidates_hz=cands))
    return out


def estimates_from_identification(ident) -> list[ModeEstimate]:
    """Wide-band identification: the modes paired over the runs, each on the channel where
    its shape is largest, with the candidate poles of its half-power band in the test's
    model (`identification.doubt.model_candidates`)."""
    out = []
    for m in ident.modes:
        c = int(np.argmax(np.abs(m.shape))) if np.size(m.shape) else 0
        band, cands = (model_candidates(ident.diagram, m.reference_mode)
                       if m.reference_mode >= 0 else (None, ()))
        out.append(ModeEstimate(c, m.frequency_hz, m.frequency_hz_std, m.damping_ratio,
                                m.damping_ratio_std, m.n_runs, float(m.mpc),
                                np.asarray(m.shape) if np.size(m.shape) >= 3 else None,
                                n_channels=int(np.size(m.shape)), band_hz=band,
                                candidates_hz=cands))
    return out


def estimate_doubt(model_frequency_hz, rigid, model_shapes, estimate,
                   shape_rows) -> Doubt:
    """The doubt of a mode estimate (`identification.doubt.judge`, docs/modal-labels.md):
    its MPC over two channels or more, its shape's MAC with the model modes within the
    partner gate (three channels or more, ``shape_rows`` the channels' coordinate rows),
    the candidate poles in its half-power band. The model by its arrays (natural
    frequencies Hz, rigid flags, shapes), as a result file holds them."""
    macs = near_macs(model_frequency_hz, rigid, model_shapes, estimate.frequency_hz,
                     estimate.shape, shape_rows)
    return judge(mpc=estimate.mpc, n_channels=estimate.n_channels, model_macs=macs,
                 band_hz=estimate.band_hz, candidates_hz=estimate.candidates_hz)


def shared_partner(doubts, partners, estimates) -> list[Doubt]:
    """``doubts`` with a reason added to each mode that is not doubtful itself but whose
    model partner is that of a doubtful mode: the partner takes no row, so neither does
    it, and it says why (a doubt that removes a row is never hidden)."""
    out = list(doubts)
    for i, (d, j) in enumerate(zip(doubts, partners)):
        if d.doubtful or j is None:
            continue
        by = [estimates[k].frequency_hz for k, (dk, jk) in enumerate(zip(doubts, partners))
              if k != i and dk.doubtful and jk == j]
        if by:
            out[i] = Doubt((f"its model mode {j + 1} is that of a doubtful mode "
                            f"({', '.join(f'{f:.1f} Hz' for f in by)})",))
    return out


def partners_and_doubts(model_frequency_hz, rigid, model_shapes, estimates,
                        shape_rows) -> tuple[list, list]:
    """Each mode estimate's model partner (`comparison.matching.partner_from_arrays`: by
    MAC over the channels of ``shape_rows`` where its shape spans 3 or more, by frequency
    otherwise; None without one) and its doubt (`estimate_doubt`, `shared_partner`): what
    every comparison of identified modes with a model starts from (`summarise`,
    `hammerlab identify`). The model by its arrays: natural frequencies Hz, rigid flags,
    shapes (n_dof, n_modes)."""
    part = [partner_from_arrays(model_frequency_hz, rigid, model_shapes, e.frequency_hz,
                                shape=getattr(e, "shape", None), shape_rows=shape_rows)
            for e in estimates]
    doubts = shared_partner([estimate_doubt(model_frequency_hz, rigid, model_shapes, e,
                                            shape_rows) for e in estimates], part, estimates)
    return part, doubts


def summarise(spec, modes, estimates, table, method: str, *, nominal,
              shape_rows=None, synthesis=None) -> tuple[SummaryRow, ...]:
    """Summary rows of a test: each mode estimate with its model partner and its row of the
    paper's table, by the one matcher (`comparison.matching`).

    The partner is the model mode the estimate is (by MAC over the channels where the test
    measured a shape on 3 or more of them, ``shape_rows`` the channels' coordinate rows;
    by frequency otherwise). The row is that of the partner's MAC-tracked mode in the
    ``nominal`` model, ``(Modes, RowAssignment)``: the bare stage (`chain.bare_rows`), or a
    campaign's nominal model; it is kept only while the test's own model still gives the
    partner a shape that agrees with the row. A doubtful mode (`estimate_doubt`) and its
    partner get no row; a mode sharing that partner says so (`shared_partner`).
    ``synthesis`` (`identification.synthesis.Synthesis` of the pooled FRF, or None) gives
    each row its FRF's synthesis correlation and error.
    """
    m = modes
    part, doubts = partners_and_doubts(m.frequency_hz, m.rigid, m.shapes, estimates,
                                       shape_rows)
    doubtful = {j for j, d in zip(part, doubts) if d.doubtful and j is not None}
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
        mt = None if doubts[i].doubtful or j in doubtful else row_match(j)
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
            method=method, mpc=g.mpc, doubtful=doubts[i].doubtful, doubt=doubts[i].text,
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


def estimate_fields(e, channel: str, method: str, selection: str) -> dict:
    """The identified columns of one mode estimate ``e`` (`ModeEstimate`) as a row of
    ``hammerlab identify``'s table (units in `cli.identify.ROW_UNITS`): a stored test's
    and a measured file's alike."""
    return {"frequency_hz": float(e.frequency_hz),
            "frequency_hz_std": float(e.frequency_hz_std),
            "damping_ratio": float(e.damping_ratio),
            "damping_ratio_std": float(e.damping_ratio_std),
            "mpc": None if e.mpc is None else float(e.mpc), "n_runs": int(e.n_runs),
            "channel": channel, "method": method, "selection": selection}
