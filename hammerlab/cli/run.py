"""`hammerlab run`: the virtual impact test, from hammer to compared peaks."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from .options import FORMAT
from .render import emit, to_json

#: the summary columns the terminal table shows (headers from `SummaryRow`)
TABLE_COLUMNS = ("channel", "peak_hz_mean", "peak_hz_std", "damping_ratio_mean", "mpc", "n_runs",
                 "table_row", "table_experiment_hz", "error_pct", "shape_agrees",
                 "model_mode_hz", "model_error_hz", "model_mode_label", "doubtful", "doubt")

#: the MPC cell of a one-FRF test, and the footnote saying why
ONE_FRF_MARK = "\u2014"
ONE_FRF_FOOTNOTE = (f"  MPC {ONE_FRF_MARK}: one FRF, so each mode's shape is one number and "
                    f"its MPC is 1 whatever the mode (not a check)")


def mode_table(rows, columns, one_frf: bool) -> str:
    """The terminal table of a test's modes; with one FRF its MPC cells are
    `ONE_FRF_MARK` and `ONE_FRF_FOOTNOTE` follows the table."""
    if not one_frf:
        return emit(rows, columns, "table")
    return emit([dict(r, mpc=ONE_FRF_MARK) for r in rows], columns, "table") + "\n" + \
        ONE_FRF_FOOTNOTE


def _overrides(runs, hits, seed, config_path) -> dict:
    o: dict = {}
    if runs is not None:
        o.setdefault("acquisition", {})["runs"] = runs
    if hits is not None:
        o.setdefault("acquisition", {})["hits_per_run"] = hits
        o["acquisition"]["max_hits_per_run"] = max(3 * hits, hits + 10)
    if seed is not None:
        o["seed"] = seed
    if config_path is not None:
        o["stage"] = str(Path(config_path).resolve())
    return o


def _views(result, folder: Path, unwrapped_phase: bool = False) -> tuple:
    """What the test's figures show, made here as light views (numpy arrays, numbers,
    `FRFView`, `ForceView`, a namespace for the diagram) and handed to the plotting
    child: unpickling the result itself would make it import the whole chain and scipy
    (about 0.4 s) and pass it 14 MB of records."""
    from ..export.plots import force_view, frf_view
    stab = None
    if result.identification is not None:
        from ..export.stabilization_plot import stabilization_view
        stab = stabilization_view(result.identification.diagram)
    title = f"{result.spec.name}: stabilization diagram of the pooled FRF"
    return (frf_view(result), force_view(result), stab, title, folder, unwrapped_phase)


def _plots(frf, force, stab, title, folder: Path, unwrapped_phase: bool = False) -> list:
    """The test's figures from their views (`_views`), side by side in the plotting child
    (`plotworker.draw_parallel`)."""
    from functools import partial

    from ..export.plots import draw_force, save_frf
    from .plotworker import draw_parallel, take_early, take_prepared
    jobs = [(save_frf, (frf, folder / "frf.png", unwrapped_phase, take_prepared("frf")))]
    png = take_early("force")          # drawn while the test ran (`_early_force`)
    if png is not None:
        (folder / "force.png").write_bytes(png)
    else:
        jobs.append((draw_force, (force, folder / "force.png")))
    if stab is not None:
        from ..export.stabilization_plot import plot_stabilization
        jobs.append((partial(plot_stabilization, title=title),
                     (stab, folder / "stabilization.png")))
    return draw_parallel(jobs)


def _early_force(worker, run, sample_rate_hz: float) -> None:
    """`run_test`'s ``on_run``: the first run's force figure goes to the plotting child as
    soon as the run is recorded. The child draws it into memory while this process
    identifies the modes (its imports are done by then, and it has nothing else to do
    until the last job); `_plots` writes it. The same figure as drawn from the result:
    `plots.force_view` is the first run's `plots.run_force_view`."""
    if run.run != 1 or worker is None or not run.accepted.any():
        return
    from ..export.plots import draw_force, run_force_view
    from .plotworker import render_early
    worker.submit(render_early, ("force", draw_force, (run_force_view(run, sample_rate_hz),)),
                  last=False)


def write_outputs(result, folder: Path, plots: bool = True,
                  unwrapped_phase: bool = False, worker=None) -> list[Path]:
    """Write every output of a test into ``folder`` (which must exist and be empty).

    On POSIX the PNGs are drawn by a forked child (`plotworker`; ``worker`` one already
    started, else one is forked here) while this process writes the CSV and HDF5 files
    (both cores busy; the files do not depend on each other). Setting HAMMERLAB_NO_FORK=1
    draws them in this process instead (bench/bench_test3.py compares).
    """
    from ..export.hdf5 import write_result
    from ..export.tables import write_tables
    from .plotworker import write_beside_plots

    def write():
        return write_tables(result, folder) + [
            write_result(result, folder / f"{result.spec.name}.h5")]
    pngs = [folder / "frf.png", folder / "force.png"] + (
        [folder / "stabilization.png"] if result.identification is not None else [])
    return write_beside_plots(_plots, _views(result, folder, unwrapped_phase), write, pngs,
                              plots=plots, name=result.spec.name, worker=worker)


OUTPUT_NAMES = {"summary.csv", "frf.csv", "hits.csv", "synthesis.csv", "frf.png", "force.png",
                "stabilization.png"}


def _output_bytes(spec) -> float:
    """About what a test's results folder takes on disk: the records (gzip level 1 leaves
    about 2/3 of the noise-carrying float64 samples) and 1.7 MB of FRF tables, plots and
    model (measured on test3)."""
    acq = spec.acquisition
    n = round(2.56 * acq.bandwidth_hz / acq.resolution_hz)
    hits = acq.runs * acq.hits_per_run * 1.2
    return hits * (1 + len(spec.responses)) * n * 8 * 0.7 + 1.7e6


@click.command()
@click.argument("tests", nargs=-1)
@click.option("--all", "run_all", is_flag=True, help="Run every test in configs/tests/.")
@click.option("--runs", type=click.IntRange(1), default=None,
              help="Runs (repetitions) per test [default: config, 4].")
@click.option("--hits", type=click.IntRange(1), default=None,
              help="Accepted hits averaged per run [default: config, 20].")
@click.option("--seed", type=click.IntRange(0), default=None, help="Random seed [default: config].")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default="results",
              show_default=True, help="Output folder; each test writes OUT/<test>/.")
@click.option("--config", "config_path", type=click.Path(dir_okay=False), default=None,
              help="Stage config YAML [default: the test's, configs/stage.yaml].")
@click.option("--no-plots", is_flag=True, help="Skip the PNG plots.")
@click.option("--phase", type=click.Choice(["wrapped", "unwrapped"]), default="wrapped",
              show_default=True, help="Phase panel of the FRF plot.")
@click.option("--force", is_flag=True,
              help="Replace OUT/<test>/ even if it holds files hammerlab did not write "
                   "(they are moved into the new folder, never deleted).")
@FORMAT
def run(tests, run_all, runs, hits, seed, out_dir, config_path, no_plots, phase, force, fmt):
    """Run virtual impact tests (e.g. `hammerlab run test3`) and compare the modes with Table 2.

    Each test: hammer hits, accelerometers, DAQ and hit screening, H1/H2 FRFs, and the
    modes identified by the wide-band method polymax (pLSCF), the default
    (processing.method: peaks for the paper's peak picking). Writes OUT/<test>/:
    summary.csv, frf.csv, hits.csv, frf.png, force.png (the first accepted hit),
    stabilization.png, synthesis.csv (the correlation and error of the identified
    model's FRF synthesis, per FRF) and <test>.h5; peak picking writes no
    stabilization.png and no synthesis.csv.
    `hammerlab run survey` runs the modal survey (roving hammer over the stage's
    measurement geometry; `survey_roving_accelerometer` the roving-accelerometer variant)
    and writes OUT/survey/: modes.csv, mac.png, automac.png, shapes.png,
    stabilization.png, frf_overview.png, reciprocity.png, survey.h5 and survey.uff
    (docs/survey.md).
    """
    from ..errors import InputError

    if config_path is not None:
        from ..configio import resolve_config
        config_path = str(resolve_config(config_path, "stage", key="--config"))
    names = list(tests)
    if run_all:
        from ..virtual_test.config import shipped_tests
        names += shipped_tests()
    if not names:
        raise click.UsageError("name at least one test (e.g. test3) or use --all")
    for name in names:
        _check_name(name)
    overrides = _overrides(runs, hits, seed, config_path)
    # the plotting child of the first test starts before anything else: its imports
    # (matplotlib) overlap this process's (the configs' and the chain's), on the other core
    from .plotworker import PlotWorker
    first_worker = None if no_plots else PlotWorker.start()
    try:
        from ..survey.config import is_survey_config
        surveys = [n for n in names if is_survey_config(n)]
        if surveys:               # a modal survey (configs/tests/survey*.yaml): cli/survey.py
            if first_worker is not None:
                first_worker.cancel()         # the survey draws its own figures
            if len(names) > 1:
                raise InputError("a survey runs on its own (name it alone)", key="TESTS",
                                 value=names)
            from .survey import run_survey_command
            return run_survey_command(surveys[0], overrides, out_dir, no_plots, force, fmt)
        _validate_and_run(names, overrides, out_dir, force, no_plots, phase, fmt,
                          first_worker)
    except BaseException:         # a child not yet waited for is stopped and reaped
        if first_worker is not None and first_worker.pid is not None:
            first_worker.stop()
        raise


def _validate_and_run(names, overrides, out_dir, force, no_plots, phase, fmt,
                      first_worker) -> None:
    from ..errors import InputError
    from ..virtual_test.config import load_test
    # validate everything before anything runs or is written
    specs = [load_test(n, overrides) for n in names]
    from ..virtual_test.chain import build_chain
    chains = [build_chain(s) for s in specs]
    names = [s.name for s in specs]
    if len(set(names)) != len(names):            # before OUT is made: nothing written
        raise InputError("two tests of this run have the same name (they would write the "
                         "same folder)", key="TESTS", value=names)
    from .. import outputs
    out_root = outputs.prepare_root(Path(out_dir), sum(_output_bytes(s) for s in specs))
    carry = {}
    try:
        for spec in specs:
            outputs.clean_stale(out_root, spec.name)
            carry[spec.name] = outputs.check_target(
                out_root, spec.name, force,
                OUTPUT_NAMES | {f"{spec.name}.h5", outputs.MANIFEST})
        all_rows = _run_all(specs, chains, out_root, carry, no_plots, phase, fmt,
                            first_worker)
    except BaseException:
        outputs.undo_root(out_root)          # a failed first run leaves no empty OUT behind
        raise
    if fmt == "json":
        click.echo(to_json(all_rows))
    sys.stdout.flush()


def _run_all(specs, chains, out_root, carry, no_plots, phase, fmt, first_worker) -> list:
    from functools import partial

    from .. import outputs
    from ..export.hdf5.chunks import precompressing
    from ..export.hdf5.writer import precompress_run
    from ..virtual_test.chain import run_test
    from . import raise_if_interrupted
    from .plotworker import PlotWorker
    all_rows = []
    for i, (spec, chain) in enumerate(zip(specs, chains)):
        def progress(r, n, acc, hits_done, dt, why, name=spec.name):
            rejected = f"{hits_done - acc} rejected: {why}" if why else "none rejected"
            click.echo(f"{name} run {r}/{n}: {acc} hits accepted of {hits_done} "
                       f"({rejected}) in {dt:.2f} s", err=True)
        # the plotting child of a later test starts now: its imports overlap the simulation
        worker = first_worker if i == 0 else (None if no_plots else PlotWorker.start())
        # each run's records are compressed for the file on a thread while the test goes
        # on (export/hdf5/chunks.py: the other core is idle then, busy with figures later)
        try:
            with precompressing() as chunks:
                result = run_test(spec, progress=progress, chain=chain,
                                  on_records=partial(precompress_run, chunks),
                                  on_run=partial(_early_force, worker))

                def write(tmp, result=result, worker=worker):
                    write_outputs(result, tmp, plots=not no_plots,
                                  unwrapped_phase=phase == "unwrapped", worker=worker)
                    raise_if_interrupted()      # a Ctrl-C Python swallowed: not committed
                final = outputs.write_folder(
                    out_root, spec.name, write,
                    {"test": spec.name}, carry[spec.name], _output_bytes(spec))
        except BaseException:
            # any failure before the child was waited for (the test, the folder, the
            # hand-off): stop and reap it, so no child outlives the command
            if worker is not None and worker.pid is not None:
                worker.stop()
            raise
        rows = [r.as_dict() for r in result.summary]
        all_rows.extend(rows)
        if fmt == "table":
            click.echo(f"\n{spec.name}: {spec.description}")
            click.echo(f"  excitation {spec.excitation.dof_id}, sensor {spec.sensor.model}, "
                       f"{len(result.runs)} runs x {spec.acquisition.hits_per_run} hits, "
                       f"fs {result.sample_rate_hz:g} Hz, {result.n_samples} samples, "
                       f"df {spec.acquisition.resolution_hz:g} Hz, ranges "
                       f"{result.ranges_v[0]:g} V / {result.ranges_v[1]:g} V")
            from ..virtual_test.result import SummaryRow
            headers = SummaryRow.headers()
            click.echo(mode_table(rows, [(k, headers[k]) for k in TABLE_COLUMNS],
                                  one_frf=len(spec.responses) == 1))
            if result.outside_band:
                p = spec.processing
                peaks = ", ".join(f"{f:.1f} Hz" + (f" ({spec.responses[c].dof_id})"
                                                   if len(spec.responses) > 1 else "")
                                  for c, f, _ in result.outside_band)
                click.echo(f"  peaks outside the analysis band {p.f_min_hz:g}-"
                           f"{p.f_max_hz:g} Hz (coherent, not identified): {peaks}")
            click.echo(synthesis_text(result))
            for line in driving_point_lines(result):
                click.echo(line)
            click.echo(f"  wrote {final}/ in {result.elapsed_s:.2f} s of simulation")
        elif fmt == "csv":
            from ..export.tables import summary_csv_text
            click.echo(summary_csv_text(result).rstrip("\n"))
    return all_rows


def synthesis_text(result) -> str:
    """The terminal lines on the FRF synthesis: per FRF its correlation and error, or why
    there is none (peak picking)."""
    syn = result.synthesis
    if syn is None:
        return ("  no FRF synthesis: peak picking (processing.method: peaks) fits each peak "
                "alone, not a model of the FRF")
    ref = result.spec.excitation.dof_id
    lines = [f"  {syn.label} over {syn.band_hz[0]:g}-{syn.band_hz[1]:g} Hz "
             f"({syn.n_background} background poles):"]
    for c, ch in enumerate(result.spec.responses):
        lines.append(f"    {ch.dof_id} / {ref}: correlation {syn.correlation[c, 0]:.5f}, "
                     f"error {syn.error_pct[c, 0]:.3g} %")
    return "\n".join(lines)


def driving_point_lines(result) -> list:
    """A test's terminal lines on its driving points (`TestResult.driving_points`): per
    response on the excitation's point and axis whether it passes, and each verdict in
    words; none for a test that is not a driving point."""
    return [f"  driving point {dp.dof}: {'passes' if dp.ok else 'FAILS'}: {dp.text()}"
            for dp in result.driving_points()]


def _check_name(name) -> None:
    """A test's name that is neither a test nor a survey config: one line listing both
    kinds of shipped configs (the config loaders list their own kind only)."""
    from ..configio import resolve_config, shipped_names
    from ..errors import InputError
    refused = []
    for kind in ("test", "survey"):
        try:
            resolve_config(name, kind, key="TESTS")
            return
        except InputError as exc:
            refused.append(exc)
    text = str(name)
    if "/" in text or "\\" in text or text.endswith((".yaml", ".yml")) or \
            text.startswith("."):
        raise refused[0]               # a path: the loader says what is wrong with it
    raise InputError(f"no test or survey config of that name (give a path, or one of: "
                     f"{', '.join(shipped_names('test'))}; surveys: "
                     f"{', '.join(shipped_names('survey'))})", key="TESTS", value=name)


def register(cli_group):
    cli_group.add_command(run)
