"""`hammerlab run survey`: the modal survey, from the geometry to measured shapes and MAC.

`hammerlab run` hands a survey config (``configs/tests/survey*.yaml``, or any test file
with a ``survey`` section) to `run_survey_command`, which runs it with a progress bar and
writes ``OUT/<survey>/`` through the results-folder protocol (`hammerlab.outputs`):
``modes.csv``, ``mac.png``, ``automac.png``, ``shapes.png``, ``stabilization.png``,
``frf_overview.png``, ``reciprocity.png`` (one per reciprocal pair, the others numbered),
``<survey>.h5`` (layout ``hammerlab-survey/1``), ``<survey>.uff`` and, for a roving
accelerometer, ``consistency.csv``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import click

from .render import emit, to_json

__all__ = ["run_survey_command", "write_survey_outputs", "SURVEY_OUTPUTS", "TABLE_COLUMNS"]

SURVEY_OUTPUTS = {"modes.csv", "consistency.csv", "mac.png", "automac.png", "shapes.png",
                  "stabilization.png", "frf_overview.png", "reciprocity.png"}
#: the columns the terminal table shows (headers from `SurveyModeRow`)
TABLE_COLUMNS = ("mode", "frequency_hz", "frequency_hz_std", "damping_ratio", "mpc", "mpd_deg",
                 "complexity", "label",
                 "fit_residual", "model_mode_hz", "mac", "label_agrees", "table_row",
                 "error_pct", "shape_agrees", "doubtful", "doubt")


def _check_pngs(checks, folder: Path) -> list[Path]:
    """The reciprocity figures of the checks, as the report names them."""
    return [folder / ("reciprocity.png" if k == 0 else f"reciprocity_{k + 1}.png")
            for k in range(len(checks.reciprocity))]


def _plots(result, folder: Path, checks=None) -> list[Path]:
    """The survey's figures, side by side in the plotting child (`plotworker.draw_parallel`):
    MAC, AutoMAC, shapes, the stabilization diagram, the FRF overview and, with the
    ``checks`` (`SurveyResult.checks`), each reciprocal pair's figure."""
    from functools import partial

    from ..export.stabilization_plot import plot_stabilization
    from ..export.survey_plots import (plot_frf_overview, plot_mac, plot_reciprocity,
                                       plot_shapes, view_from_result)
    from .plotworker import draw_parallel
    test = [f"{r.mode}: {r.frequency_hz:.1f} Hz" for r in result.rows]
    model = [f"{j + 1}: {result.modes.frequency_hz[j]:.1f} Hz" for j in result.model_band]
    name = result.spec.name
    p = result.spec.base.processing
    d = result.identification.diagram
    recip = [] if checks is None else [
        (partial(plot_reciprocity, title=f"{name}: reciprocity {rec.dof_i} / {rec.dof_j} "
                                         f"against {rec.dof_j} / {rec.dof_i}"),
         (rec, mags, png))
        for rec, mags, png in zip(checks.reciprocity, checks.magnitudes,
                                  _check_pngs(checks, folder))]
    return draw_parallel(recip + [
        (partial(plot_frf_overview,
                 title=f"{name}: all {result.H1.shape[0]} x {result.H1.shape[1]} FRFs, their "
                       f"sum, the CMIF and the coherence",
                 indicator_hz=d.indicator_frequency_hz, indicator=d.mode_indicator,
                 mode_hz=[r.frequency_hz for r in result.rows]),
         (result.frequency_hz, result.H1, result.coherence, (p.f_min_hz, p.f_max_hz),
          folder / "frf_overview.png")),
        (partial(plot_mac, title=f"{name}: MAC of the measured shapes against the model's "
                                 f"modes ({len(result.outputs)} DOFs)",
                 xlabel="model mode", ylabel="test mode"),
         (result.mac, test, model, folder / "mac.png")),
        (partial(plot_mac, title=f"{name}: AutoMAC of the measured shapes",
                 xlabel="test mode", ylabel="test mode"),
         (result.automac, test, test, folder / "automac.png")),
        (plot_shapes, (view_from_result(result), folder / "shapes.png")),
        (partial(plot_stabilization,
                 title=f"{name}: stabilization diagram of the pooled survey "
                       f"({len(result.outputs)} outputs x {len(result.references)} "
                       f"references)"),
         (result.identification.diagram, folder / "stabilization.png")),
    ])


def write_survey_outputs(result, folder: Path, plots: bool = True) -> list[Path]:
    """Every output of a survey into ``folder`` (existing, empty). The PNGs are drawn in a
    forked child while this process writes the tables, the HDF5 file and the UFF (from
    the HDF5 file), as `hammerlab run` does (`plotworker`)."""
    from ..export.hdf5.survey import write_survey
    from ..export.survey_tables import write_survey_tables
    from ..export.survey_uff import write_survey_uff
    from .plotworker import write_beside_plots

    def write():
        files = list(write_survey_tables(result, folder))
        h5 = write_survey(result, folder / f"{result.spec.name}.h5")
        return files + [h5, write_survey_uff(h5, folder / f"{result.spec.name}.uff")]
    checks = result.checks()
    pngs = _check_pngs(checks, folder) + [folder / "frf_overview.png"] + [
        folder / n for n in ("mac.png", "automac.png", "shapes.png", "stabilization.png")]
    return write_beside_plots(_plots, (result, folder, checks), write, pngs, plots=plots,
                              name=result.spec.name)


def _output_bytes(spec) -> float:
    """About what a survey's folder takes: the FRF matrix (pooled and per run, H1 and
    coherence) in the HDF5 file and the UFF."""
    acq = spec.base.acquisition
    lines = round(acq.bandwidth_hz / acq.resolution_hz) + 1
    frfs = len(spec.outputs) * len(spec.references)
    return frfs * lines * (acq.runs + 1) * 24 * 1.2 + frfs * lines * 100 + 4e6


def _summary_lines(result) -> list[str]:
    s = result.spec
    acq = s.base.acquisition
    ts = result.table_summary
    vis = sorted(result.visible)
    paired = {int(result.model_band[j]) for _, j in result.pairs}
    found = [j for j in vis if j in paired]
    lines = [f"\n{s.name}: {s.description}",
             f"  {s.method.replace('_', ' ')}: {len(result.outputs)} outputs x "
             f"{len(result.references)} references ({', '.join(result.reference_ids)}), "
             f"{len(result.measurements)} measurements x {acq.runs} runs x "
             f"{acq.hits_per_run} hits, df {acq.resolution_hz:g} Hz",
             f"  model modes visible in the survey's FRFs: {len(vis)}, paired with an "
             f"identified mode: {len(found)}"]
    err = (f", |error| max {ts.max_abs_error_pct:.1f} %, mean {ts.mean_abs_error_pct:.1f} %"
           if ts.matched else "")
    lines.append(f"  paper's Table 2 by the survey alone (frequency and measured shape): "
                 f"{ts.matched}/{ts.rows} rows matched, {ts.shapes_agree} shapes agree{err}")
    return lines + check_lines(result.checks())


def check_lines(checks) -> list[str]:
    """The terminal lines of the reciprocity and driving-point checks: per pair the share
    of judged lines within the tolerance, the largest judged difference and the modes that
    differ; per driving point its verdicts (the page and reciprocity.png show them)."""
    out = []
    for rec in checks.reciprocity:
        bad = [f"{m.frequency_hz:.0f} Hz ({m.difference_db:+.1f} dB)" for m in rec.at_modes
               if m.verdict == "differs"]
        low = [f"{m.frequency_hz:.0f} Hz" for m in rec.at_modes if m.verdict == "low coherence"]
        out.append(f"  reciprocity {rec.dof_i} / {rec.dof_j}: {100 * rec.fraction_within:.0f} % "
                   f"of the judged lines within {rec.tolerance_db:g} dB, largest judged "
                   f"difference {rec.max_abs_judged_db:.1f} dB; at the modes: "
                   + (f"differs at {', '.join(bad)}" if bad else "none differs")
                   + (f"; coherence < {rec.min_coherence:g} at {', '.join(low)}" if low else ""))
    for dp in checks.driving:
        out.append(f"  driving point {dp.dof}: {'passes' if dp.ok else 'FAILS'}: {dp.text()}")
    return out


def run_survey_command(name: str, overrides: dict, out_dir: str, no_plots: bool,
                       force: bool, fmt: str) -> None:
    """Run one survey and write its folder (module doc)."""
    from .. import outputs
    from ..survey import load_survey, run_survey
    from ..survey.result import SurveyModeRow
    from . import raise_if_interrupted
    spec = load_survey(name, overrides)
    out_root = outputs.prepare_root(Path(out_dir), _output_bytes(spec))
    try:
        outputs.clean_stale(out_root, spec.name)
        carry = outputs.check_target(out_root, spec.name, force,
                                     SURVEY_OUTPUTS | {f"{spec.name}.h5", f"{spec.name}.uff",
                                                       outputs.MANIFEST})
        from ..survey.acquisition import survey_sets
        total = len(survey_sets(spec)[1])
        with click.progressbar(length=total, label=f"{spec.name}: measuring",
                               file=sys.stderr, show_pos=True,
                               item_show_func=lambda m: m) as bar:
            def progress(done, n, mm, spectra):
                bar.update(1, mm.name)

            def stage(text):
                click.echo(f"\n{spec.name}: {text}", err=True)

            result = run_survey(spec, progress=progress, stage_progress=stage)
        def write(tmp):
            write_survey_outputs(result, tmp, plots=not no_plots)
            raise_if_interrupted()      # a Ctrl-C Python swallowed: not committed
        final = outputs.write_folder(
            out_root, spec.name, write,
            {"survey": spec.name}, carry, _output_bytes(spec))
    except BaseException:        # a failure or a Ctrl-C: no new empty OUT left behind
        outputs.undo_root(out_root)
        raise
    rows = [r.as_dict() for r in result.rows]
    if fmt == "json":
        click.echo(to_json(rows))
    elif fmt == "csv":
        from ..export.survey_tables import modes_csv_text
        click.echo(modes_csv_text(result).rstrip("\n"))
    else:
        for line in _summary_lines(result):
            click.echo(line)
        headers = SurveyModeRow.headers()
        click.echo(emit(rows, [(k, headers[k]) for k in TABLE_COLUMNS], "table"))
        t = result.timings_s
        click.echo(f"  wrote {final}/ ({result.elapsed_s:.1f} s of survey: measurements "
                   f"{t.get('measurements_s', 0):.1f} s, identification "
                   f"{t.get('identification_s', 0):.1f} s)")
    sys.stdout.flush()
