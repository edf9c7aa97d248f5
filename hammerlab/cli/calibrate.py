"""`hammerlab calibrate`: update the stage model against the measured modal table."""

from __future__ import annotations

import shlex
import sys
import time
from pathlib import Path

import click

from .options import CONFIG



#: what the report folder receives (`calibration.report.write_all`)
REPORT_FILES = ("calibration.md", "calibration.json", "errors.png", "sensitivity.png")


@click.command()
@CONFIG
@click.option("--table", "table_path", type=click.Path(dir_okay=False), default=None,
              help="Modal table YAML [default: configs/modal_table.yaml].")
@click.option("--params", "params_path", type=click.Path(dir_okay=False), default=None,
              help="Parameter file: free parameters, bounds with units "
                   "[default: configs/calibration.yaml].")
@click.option("--out", "out_path", type=click.Path(dir_okay=False), default=None,
              help="Calibrated stage file to write [default: REPORT_DIR/stage.calibrated.yaml]; "
                   "a shipped config is replaced only when --out names it.")
@click.option("--seed", type=int, default=2016, show_default=True,
              help="Seed of the random starts (same seed, same result).")
@click.option("--starts", type=click.IntRange(1, 200), default=8, show_default=True,
              help="Number of local least-squares starts (the first is the stage's own values).")
@click.option("--report-dir", type=click.Path(file_okay=False), default="results/calibration",
              show_default=True, help="Folder for calibration.md/.json and the PNG plots.")
@click.option("--tests-dir", type=click.Path(file_okay=False), default=None,
              help="Virtual test configs used to judge unlisted modes [default: configs/tests].")
@click.option("--reference", type=click.Choice(["experiment", "simulation"]),
              default=None,
              help="The table column to fit: the paper's experiment (a twin of the real "
                   "stage) or its simulation (the paper's own model) [default: the "
                   "stage's table_column].")
def calibrate(config_path, table_path, params_path, out_path, seed, starts, report_dir,
              tests_dir, reference):
    """Fit the free parameters of the stage to the modal table (frequency and shape),
    with random starts, sensitivities, identifiability and linearised uncertainty."""
    from ..comparison.table import DEFAULT_TABLE
    from ..configio import resolve_config, shipped
    from ..structure.config import DEFAULT_STAGE

    stage_path = resolve_config(config_path, "stage", key="--config") if config_path \
        else DEFAULT_STAGE
    table_path = resolve_config(table_path, "table", key="--table") if table_path \
        else DEFAULT_TABLE
    params_path = resolve_config(params_path, "calibration", key="--params") if params_path \
        else shipped("calibration", "calibration")
    out_path = Path(out_path) if out_path else Path(report_dir) / "stage.calibrated.yaml"
    from .. import outputs                       # where the results go, before the fit
    outputs.prepare_root(outputs.named_target(report_dir))
    try:
        outputs.prepare_root(out_path.parent)
        outputs.refuse_links(outputs.named_target(report_dir), REPORT_FILES)
        outputs.refuse_link(out_path)
        _fit_and_write(stage_path, table_path, params_path, out_path, seed, starts,
                       report_dir, tests_dir, reference)
    except BaseException:                        # a failed calibration leaves no folders
        outputs.undo_root(out_path.parent)
        outputs.undo_root(outputs.named_target(report_dir))
        raise


def _fit_and_write(stage_path, table_path, params_path, out_path, seed, starts, report_dir,
                   tests_dir, reference):
    from ..calibration.fit import calibrate as run_fit
    from ..calibration.objective import Problem
    from ..calibration.parameters import check_bounds, load_parameters
    from ..calibration.report import calibrated_stage_text, summary, write_all
    from ..calibration.visibility import load_tests, unlisted_modes
    from ..comparison.table import load_table
    from ..configio import load_yaml
    from ..structure.config import load_stage
    stage_data = load_yaml(stage_path)
    load_stage(stage_path, data=stage_data)            # the source file must be valid itself
    params = load_parameters(params_path, stage_data)
    check_bounds(params, stage_path, stage_data)     # the stage must load at every bound
    table = load_table(table_path)
    problem = Problem(stage_path, stage_data, params, table, reference=reference)
    t_fit = time.perf_counter()

    def progress(done, total, what):
        dt = time.perf_counter() - t_fit
        eta = dt / done * (total - done) if done else float("nan")
        click.echo(f"calibrate: {what} done ({done}/{total}) in {dt:.0f} s, "
                   f"ETA {eta:.0f} s", err=True)

    cal = run_fit(problem, n_starts=starts, seed=seed, progress=progress)
    data_after = params.apply(stage_data, cal.after.values)
    data_after["name"] = f"{stage_data.get('name', 'stage')} (calibrated)"
    if reference is not None:
        data_after["table_column"] = reference
    load_stage(out_path, data=data_after)
    matched = {p.mode for p in cal.after.pairs if p.mode is not None}
    unlisted = unlisted_modes(cal.after.modes, matched, load_tests(tests_dir))

    def rel(p):
        try:
            return str(Path(p).resolve().relative_to(Path.cwd()))
        except ValueError:
            return str(p)

    command = "hammerlab " + " ".join(shlex.quote(a) for a in sys.argv[1:]) \
        if sys.argv and Path(sys.argv[0]).name == "hammerlab" else \
        f"hammerlab calibrate --config {rel(stage_path)} --table {rel(table_path)} " \
        f"--params {rel(params_path)} --out {rel(out_path)} --seed {seed} --starts {starts} " \
        f"--report-dir {report_dir}" + (f" --reference {reference}" if reference else "")
    files = _write(out_path, calibrated_stage_text(
        cal, data_after, command=command, stage_path=rel(stage_path),
        table_path=rel(table_path), params_path=rel(params_path)),
        lambda folder: write_all(cal, unlisted, folder, command=command), report_dir)
    b, a = summary(cal.before), summary(cal.after)
    for tag, s in (("before", b), ("after", a)):
        click.echo(f"{tag:6s}: {s['good']}/{s['rows']} rows within 10 % with the table's "
                   f"shape (paired {s['matched']}, shapes agree {s['shapes_agree']}), |error| "
                   f"mean {s['mean_abs_error_pct']:.2f} %, max {s['max_abs_error_pct']:.2f} %, "
                   f"objective {s['objective']:.4g}")
    n_id = int(cal.identifiability.identified.sum())
    click.echo(f"identified {n_id}/{len(params)} parameters; condition "
               f"{cal.identifiability.condition:.3g}; robustness (+-1 %): "
               f"{'ok' if cal.robustness.ok else f'{len(cal.robustness.violations)} violations'}; "
               f"unlisted modes 60-1100 Hz: {len(unlisted)} "
               f"({sum(1 for u in unlisted if u.visible_in)} visible)")
    click.echo(f"wrote {rel(out_path)} and " + ", ".join(rel(f) for f in files) +
               f" ({cal.runtime_s:.1f} s)")


def _write(out_path: Path, stage_text: str, write_report, report_dir) -> list:
    """The calibrated stage file (atomic: whole or not at all) and the report folder
    (`outputs.staged`: all its files or none, no link in it written through); returns the
    report's files."""
    from .. import outputs
    from ..atomic import atomic_path
    with atomic_path(out_path) as tmp:
        tmp.write_text(stage_text, encoding="utf-8")
    final = outputs.named_target(report_dir)
    with outputs.staged(final) as tmp:
        files = write_report(tmp)
    return [final / Path(f).relative_to(tmp) for f in files]


def register(cli_group) -> None:
    cli_group.add_command(calibrate)
