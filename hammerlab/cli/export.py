"""Review commands on a result file: `hammerlab inspect`, `hammerlab report`, `hammerlab export`.

All three take the HDF5 file a `hammerlab run` left (layout: docs/hdf5-layout.md) and
nothing else. A missing file, a file that is not HDF5 or an HDF5 file of another layout is
an `InputError`: one line naming the file, exit code 2.
"""

from __future__ import annotations

from pathlib import Path

import click

H5FILE = click.argument("h5file", metavar="FILE.h5", type=click.Path(dir_okay=True))


@click.command()
@H5FILE
@click.option("--all-runs", is_flag=True, help="List every run's group, not only the first.")
@click.option("--strict", is_flag=True,
              help="Refuse a file without a valid seal (exit 2) instead of reading it.")
def inspect(h5file, all_runs, strict):
    """Show a result file: the test's key settings, its seal and the tree with shapes and
    units.

    Every file hammerlab writes is sealed: its 512-byte user block holds the SHA-256 of
    the rest of the file, checked before the HDF5 library parses it. A file without a
    valid seal (no user block, a zeroed or overwritten one) is said to be "unsealed" and,
    by default, still read, as by every command: it is first opened and checked in a
    child process (a damaged structure cannot crash this one), and each dataset's and
    attribute's own SHA-256 is checked. With --strict it is refused. A seal that does not
    match the file is damage and always refused."""
    from ..export.hdf5 import describe
    for line in describe(h5file, all_runs=all_runs, strict=strict):
        click.echo(line)


@click.command()
@H5FILE
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default=None,
              help="Folder for the PNGs and index.html [default: OUT/<test>_report/ beside "
                   "the results folder OUT/<test>/ of FILE, else FILE_report/ next to FILE].")
@click.option("--phase", type=click.Choice(["wrapped", "unwrapped"]), default="wrapped",
              show_default=True, help="Phase panel of the FRF plots.")
def report(h5file, out_dir, phase):
    """Redraw a result file's plots and an HTML page from the file alone.

    A test's file (OUT/<test>/<test>.h5): FRFs, stabilization diagram, every hit's force
    pulses and spectra (force_hits.png) and hit acceptance. A modal survey's file
    (OUT/survey/survey.h5): its modes, MAC and AutoMAC, shapes and stabilization diagram.
    The page goes beside the results folder, not into it: a new `hammerlab run` replaces
    that folder whole, and leaves the report alone.

    Given a folder (what `hammerlab run --all` writes, or a campaign folder), writes one
    index page over all its tests and surveys: every one's page, and the paper's Table 2
    with this model and each virtual test as further columns [default: DIR/report/].
    """
    from ..outputs import named_target
    if out_dir is not None:
        out_dir = named_target(out_dir)          # a link the user names is followed once
    if Path(h5file).is_dir():
        from ..export.index_page import write_index
        written = write_index(Path(h5file), out_dir)
        click.echo(str(written[-1]))
        return
    from ..errors import InputError
    from ..export.hdf5 import check_file
    from ..export.hdf5.survey import is_survey_file
    from ..export.report import write_report
    if is_survey_file(h5file):            # a modal survey's file (hammerlab-survey/1)
        from ..export.hdf5.survey import check_survey_file
        from ..export.survey_report import write_survey_report
        p = check_survey_file(h5file)
        out = Path(out_dir) if out_dir else _report_folder(p)
        if out.exists() and out.resolve() == p.resolve():
            raise InputError("is the input file", key="--out", value=str(out))
        for written in write_survey_report(p, out):
            click.echo(str(written))
        return
    p = check_file(h5file)
    out = Path(out_dir) if out_dir else _report_folder(p)
    if out.exists() and out.resolve() == p.resolve():
        raise InputError("is the input file", key="--out", value=str(out))
    for written in write_report(p, out, unwrapped_phase=phase == "unwrapped"):
        click.echo(str(written))


def _report_folder(p: Path) -> Path:
    """Where `report` writes by default (`outputs.derived_folder`)."""
    from ..outputs import derived_folder
    return derived_folder(p, "_report")


@click.command()
@H5FILE
@click.option("--uff", "uff_path", type=click.Path(dir_okay=False), required=True,
              help="Universal file to write (datasets 151, 164, 18, 15, 2420, 2411, 82, 55, 58).")
@click.option("--runs", is_flag=True,
              help="Also write every run's functions (record 6 version number = run, ID "
                   "line 2 names the run) [default: the run average only].")
@click.option("--binary", is_flag=True,
              help="Write the functions as binary dataset 58b (little-endian IEEE doubles) "
                   "instead of ASCII 58.")
def export(h5file, uff_path, runs, binary):
    """Export a result file as a universal file: nodes with coordinate systems, trace
    lines, model modes, and per response channel H1, H2, coherence, Gyy and Gfy plus the
    force's Gff (dataset 58) of the run average and, with --runs, of each run.

    A modal survey's file (survey.h5): geometry, trace lines, the identified shapes at the
    measured nodes, and per measured DOF and reference the pooled H1 and coherence (the
    functions the survey file keeps) and, with --runs, each run's; --binary as above."""
    from ..errors import InputError
    from ..export.hdf5 import check_file
    from ..export.hdf5.survey import check_survey_file, is_survey_file
    from ..export.uff import write_uff
    survey = is_survey_file(h5file)
    p = check_survey_file(h5file) if survey else check_file(h5file)
    target = Path(uff_path)
    folder = target.parent
    if not folder.is_dir():                # no folders made for a mistyped path
        why = "is not a folder" if folder.exists() else "does not exist"
        raise InputError(f"the folder {folder} {why}; nothing was written", key="--uff",
                         value=str(uff_path))
    if target.exists() and target.resolve() == p.resolve():
        raise InputError("is the input file; the export would overwrite it", key="--uff",
                         value=str(uff_path))
    if survey:                            # geometry, trace lines, FRFs, identified shapes
        from ..export.survey_uff import write_survey_uff
        click.echo(str(write_survey_uff(p, target, runs=runs, binary=binary)))
        return
    click.echo(str(write_uff(p, target, runs=runs, binary=binary)))


def register(cli) -> None:
    """Add `inspect`, `report` and `export` to the `hammerlab` group."""
    cli.add_command(inspect)
    cli.add_command(report)
    cli.add_command(export)
