"""`run_survey`: a survey config in, a `SurveyResult` out.

1. the measurements (`acquisition`): the structures, one pole-residue system each, every
   measurement's hits reduced to its runs' spectra by the test's stages
   (`virtual_test.chain.measure`, `estimate`), on local processes;
2. the FRF matrix of every run and of all runs pooled (outputs x references x lines);
3. ONE poly-reference identification of the whole survey, the test's own stage
   (`virtual_test.chain.identify`, wide-band: the pooled matrix's stabilization diagram and
   modes, every run, the modes over the runs) with shapes at every measured DOF;
4. the shapes (`shapes`): each body's rigid fit and residual, the measured label by the
   model's kinetic-energy rule, MAC against the model and AutoMAC, pairs with the model's
   modes, the visible model modes, the paper's table by frequency and measured shape;
5. roving accelerometer: each sensor set's structure, mode by mode (the consistency
   table).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..structure.config import DIRECTIONS
from ..structure.modal import modes as solve_modes
from ..structure.model import assemble
from ..virtual_test.chain import identify, identify_settings, rejection_summary, table_rows
from .acquisition import build_set, frf_matrix, measure_all, survey_sets, tested_stage
from .config import SurveySpec
from .geometry import dof_rows
from .result import ConsistencyRow, MeasurementRow, SurveyModeRow, SurveyResult, TableSummary
from ..comparison.matching import assign_rows
from ..modal_metrics import complexity, mpd_deg
from ..virtual_test.summary import estimate_doubt, shared_partner
from .shapes import (mac_matrix, measured_labels, pair_modes, rigid_fit,
                     visible_modes)

__all__ = ["run_survey", "model_band"]


def model_band(modes, band_hz) -> np.ndarray:
    """The model's elastic modes within the analysis band."""
    f = modes.frequency_hz
    return np.flatnonzero(~modes.rigid & (f >= band_hz[0]) & (f <= band_hz[1]))


def _consistency(sets, ref_modes, band, ident_modes, pairs) -> tuple[tuple, np.ndarray]:
    """Each band mode of the reference structure in every set's structure (partner by MAC
    over the 24 coordinates), and the spread of its frequency over the sets."""
    freq = np.zeros((len(sets), band.size))
    for s, st in enumerate(sets):
        m = mac_matrix(ref_modes.shapes[:, band], st.modes.shapes)
        freq[s] = st.modes.frequency_hz[np.argmax(m, axis=1)]
    found = {j: i for i, j in pairs}
    rows = []
    for k, j in enumerate(band):
        f0 = float(ref_modes.frequency_hz[j])
        bw = 2 * float(ref_modes.damping_ratio[j]) * f0
        i = found.get(k)
        lo, hi = float(freq[:, k].min()), float(freq[:, k].max())
        rows.append(ConsistencyRow(
            model_mode=int(j) + 1, model_mode_hz=f0, label=ref_modes.labels[j].text(),
            set_min_hz=lo, set_max_hz=hi, spread_hz=hi - lo, half_power_bandwidth_hz=bw,
            spread_per_bandwidth=(hi - lo) / bw if bw > 0 else float("nan"),
            identified_hz=None if i is None else ident_modes[i].frequency_hz,
            identified_std_hz=None if i is None else ident_modes[i].frequency_hz_std))
    return tuple(rows), freq


def _measurement_rows(measurements, spectra) -> tuple:
    rows = []
    for mm, ms in zip(measurements, spectra):
        hits = [h for run in ms.hits for h in run]
        rows.append(MeasurementRow(
            index=mm.index, set_index=mm.set_index, excitation=mm.excitation.dof_id,
            responses=" ".join(c.dof_id for c in mm.responses),
            force_range_v=float(ms.ranges_v[0]), response_range_v=float(ms.ranges_v[1]),
            hits=len(hits), accepted=sum(h.accepted for h in hits),
            rejected_because=rejection_summary(hits)))
    return tuple(rows)


def _table_summary(matches) -> TableSummary:
    err = [abs(m.error_pct) for m in matches if m.index is not None]
    return TableSummary(rows=len(matches), matched=len(err),
                        shapes_agree=sum(bool(m.shape_ok) for m in matches
                                         if m.index is not None),
                        max_abs_error_pct=max(err) if err else None,
                        mean_abs_error_pct=float(np.mean(err)) if err else None)


def _test_matches(assignment, partner: dict, blends: set) -> list:
    """Per table row, its `Match` with ``index`` the survey's mode measuring the row's
    model mode (no survey mode measured it: an empty row)."""
    from dataclasses import replace
    test_of = {j: i for i, j in partner.items() if i not in blends}
    mode_of = {mt.table.row: j for j, mt in assignment.row_of.items()}
    out = []
    for mt in assignment.matches:
        j = mode_of.get(mt.table.row)
        i = test_of.get(j) if j is not None else None
        if i is None:
            out.append(replace(mt, index=None, frequency_hz=None, error_pct=None,
                               error_sim_pct=None, shape_ok=None))
        else:
            out.append(replace(mt, index=i))
    return out


def _measure(spec: SurveySpec, progress):
    """Stages 1-2: the sets, the measurements, their spectra, and the FRF matrix of every
    run and of all runs pooled."""
    groups, measurements = survey_sets(spec)
    sets = tuple(build_set(spec, i, pts, ms) for i, (pts, ms) in enumerate(groups))
    spectra = measure_all(spec, sets, progress)
    runs = [frf_matrix(spec, measurements, spectra, r)
            for r in range(1, spec.base.acquisition.runs + 1)]
    return sets, measurements, spectra, runs, frf_matrix(spec, measurements, spectra)


def _reference_model(spec: SurveySpec, sets):
    """The structure the shapes are compared with and its modes: the tested one (roving
    hammer); for a roving accelerometer the stage without its roving sensors (the sets
    differ)."""
    if spec.method == "roving_hammer":
        return sets[0].stage, sets[0].modes
    stage = tested_stage(spec, ())
    return stage, solve_modes(assemble(stage))


@dataclass(frozen=True)
class _Shapes:
    """The measured shapes against the model (stage 4's arrays)."""

    directions: np.ndarray
    shapes: np.ndarray
    fit: object
    labels: tuple
    band: np.ndarray
    out_rows: np.ndarray
    model_shapes: np.ndarray
    mac: np.ndarray
    automac: np.ndarray
    model_automac: np.ndarray
    f_test: np.ndarray
    pairs: list
    visible: dict


def _shapes(spec: SurveySpec, stage, modes, ms) -> _Shapes:
    """Each identified mode's shape at the measured DOFs: its rigid fit and label, MAC
    against the model's band modes and AutoMAC, the pairs, the visible model modes."""
    p = spec.base.processing
    outputs = spec.outputs
    directions = np.array([DIRECTIONS[d] for _, d in outputs], float)
    dofs = [(pt, d) for (pt, _), d in zip(outputs, directions)]
    shapes = np.array([m.shape for m in ms], complex).reshape(len(ms), len(outputs)).T
    fit = rigid_fit(stage, dofs, shapes)
    band = model_band(modes, (p.f_min_hz, p.f_max_hz))
    out_rows = dof_rows(stage, dofs)
    model_shapes = out_rows @ modes.shapes[:, band]
    mac_tm = mac_matrix(shapes, model_shapes)
    f_test = np.array([m.frequency_hz for m in ms])
    ref_rows = dof_rows(stage, [(r.point, r.direction) for r in spec.references])
    if spec.method == "roving_hammer":   # FRFs: references respond, the hammer DOFs excite
        visible = visible_modes(modes, ref_rows, out_rows, list(band))
    else:
        visible = visible_modes(modes, out_rows, ref_rows, list(band))
    return _Shapes(directions, shapes, fit, tuple(measured_labels(modes, fit.q)), band,
                   out_rows, model_shapes, mac_tm, mac_matrix(shapes, shapes),
                   mac_matrix(model_shapes, model_shapes), f_test,
                   pair_modes(f_test, modes.frequency_hz[band], mac_tm), visible)


def _match_table(spec: SurveySpec, modes, estimates, sh: _Shapes, partner: dict):
    """The one matcher: every model mode competes for the rows; a measured mode enters
    through its partner, with its measured frequency and the label of its measured shape;
    a doubtful mode (`identification.doubt`, as `hammerlab run` judges it) gets none, nor
    does its partner. Returns ``(table, doubts, matches)``."""
    table = table_rows(spec.base)
    doubts = shared_partner([estimate_doubt(modes.frequency_hz, modes.rigid, modes.shapes,
                                            e, sh.out_rows) for e in estimates],
                            [partner.get(i) for i in range(len(estimates))], estimates)
    blends = {i for i, d in enumerate(doubts) if d.doubtful}
    measured = {partner[i]: (float(sh.f_test[i]), sh.labels[i])
                for i in partner if i not in blends}
    doubtful = {partner[i] for i in partner if i in blends}
    assignment = assign_rows(table, modes, measured=measured, doubtful=doubtful)
    return table, doubts, tuple(_test_matches(assignment, partner, blends))


def _model_fields(m, lab, j, modes) -> dict:
    """The row fields of an identified mode ``m`` (measured label ``lab``) against its
    model partner ``j`` (all None without one)."""
    if j is None:
        return dict(model_mode=None, model_mode_hz=None, model_damping_ratio=None,
                    model_label=None, model_error_hz=None, damping_error_pct=None,
                    label_agrees=None)
    mlab = modes.labels[j]
    f_model, z_model = float(modes.frequency_hz[j]), float(modes.damping_ratio[j])
    return dict(model_mode=j + 1, model_mode_hz=f_model, model_damping_ratio=z_model,
                model_label=mlab.text(), model_error_hz=m.frequency_hz - f_model,
                damping_error_pct=None if modes.damping_ratio[j] <= 0 else
                100 * (m.damping_ratio - z_model) / z_model,
                label_agrees=lab.body == mlab.body and lab.motion == mlab.motion)


def _mode_row(i, m, lab, j, modes, fit, mac, mt, doubt) -> SurveyModeRow:
    """One identified mode's row: ``m`` the mode, ``lab`` its measured label, ``j`` its
    model partner (or None), ``mac`` their MAC, ``mt`` its table match (or None)."""
    b = modes.assembly.stage.body_index(lab.body)
    res = fit.residual[:, i]
    finite = res[np.isfinite(res)]
    return SurveyModeRow(
        mode=i + 1, frequency_hz=m.frequency_hz, frequency_hz_std=m.frequency_hz_std,
        damping_ratio=m.damping_ratio, damping_ratio_std=m.damping_ratio_std,
        n_runs=m.n_runs, mpc=m.mpc, mpd_deg=mpd_deg(m.shape), complexity=complexity(m.shape),
        body=lab.body, motion=lab.motion,
        share=lab.share, label=lab.text(),
        fit_residual=float(res[b]) if np.isfinite(res[b]) else None,
        fit_residual_max=float(finite.max()) if finite.size else None,
        mac=mac, **_model_fields(m, lab, j, modes),
        table_row=mt.table.row if mt else None,
        table_experiment_hz=mt.table.experiment_hz if mt else None,
        error_pct=mt.error_pct if mt else None,
        shape_agrees=mt.shape_ok if mt else None,
        doubtful=doubt.doubtful, doubt=doubt.text)


def run_survey(spec: SurveySpec, progress=None, stage_progress=None) -> SurveyResult:
    """Run a whole survey (module doc): the test's stages per measurement
    (`virtual_test.chain.measure`, `estimate`), ONE `virtual_test.chain.identify` of the
    whole FRF matrix (the wide-band method), then the shapes against the model.

    ``progress(done, total, measurement, spectra)`` is called as each measurement
    finishes; ``stage_progress(text)`` before each later step (identification, shapes).
    """
    t0 = time.perf_counter()
    timings = {}
    sets, measurements, spectra, runs, pooled = _measure(spec, progress)
    timings["measurements_s"] = time.perf_counter() - t0
    acq, p = spec.base.acquisition, spec.base.processing
    if stage_progress:
        stage_progress(f"identifying the survey: {pooled.H1.shape[0]} outputs x "
                       f"{pooled.H1.shape[1]} references, {acq.runs} runs, "
                       f"{p.f_min_hz:g}-{p.f_max_hz:g} Hz")
    t1 = time.perf_counter()
    found = identify(runs, pooled, identify_settings(p, method="polymax"))
    ident = found.identification
    timings["identification_s"] = time.perf_counter() - t1
    t2 = time.perf_counter()
    stage, modes = _reference_model(spec, sets)
    ms = ident.modes
    sh = _shapes(spec, stage, modes, ms)
    partner = {i: int(sh.band[j]) for i, j in sh.pairs}
    pair_mac = {i: float(sh.mac[i, j]) for i, j in sh.pairs}
    table, doubts, matches = _match_table(spec, modes, list(found.estimates), sh, partner)
    by_mode = {mt.index: mt for mt in matches if mt.index is not None}
    rows = tuple(_mode_row(i, m, lab, partner.get(i), modes, sh.fit, pair_mac.get(i),
                           by_mode.get(i), doubts[i])
                 for i, (m, lab) in enumerate(zip(ms, sh.labels)))
    consistency, set_freq = ((), None)
    if spec.method == "roving_accelerometer":
        consistency, set_freq = _consistency(sets, modes, sh.band, ms, sh.pairs)
    timings["shapes_s"] = time.perf_counter() - t2
    c = sets[0].chains[0]
    fit = sh.fit
    return SurveyResult(
        spec=spec, stage=stage, modes=modes, hammer=c.hammer, tip=c.tip, sensor=c.sensor,
        amplifier=c.amplifier, daq=c.daq, outputs=tuple(spec.outputs),
        output_directions=sh.directions, references=tuple(spec.references),
        measurements=_measurement_rows(measurements, spectra),
        hits=tuple(s.hits for s in spectra), frequency_hz=pooled.frequency_hz,
        H1=pooled.H1, coherence=pooled.coherence, n_averages=pooled.n_averages,
        H2=pooled.H2, Gff=pooled.Gff, Gyy=pooled.Gyy, Gfy=pooled.Gfy,
        runs_H1=np.array([r.H1 for r in runs]),
        runs_coherence=np.array([r.coherence for r in runs]),
        identification=ident, shapes=sh.shapes, rigid_q=fit.q, fit_residual=fit.residual,
        body_rank=fit.rank, body_dofs=fit.n_dofs, labels=sh.labels, model_band=sh.band,
        model_shapes=sh.model_shapes, mac=sh.mac, automac=sh.automac,
        model_automac=sh.model_automac, pairs=tuple(sh.pairs),
        visible=sh.visible, table=table, table_matches=matches,
        table_summary=_table_summary(matches), rows=rows, consistency=consistency,
        set_frequencies_hz=set_freq, timings_s=timings,
        elapsed_s=time.perf_counter() - t0)
