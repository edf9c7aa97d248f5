"""`hammerlab campaign FILE` and `hammerlab campaign-report DIR`.

A campaign file is validated completely (every case's config is built) before anything is
written; a mistake is one line naming file, key path and value, exit code 2.
"""

from __future__ import annotations

import sys
from pathlib import Path

import click


@click.command("campaign")
@click.argument("file", metavar="FILE")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default=None,
              help="Campaign folder [default: results/campaigns/<campaign name>/].")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="Local worker processes [default: the number of cores]; 1 runs the "
                   "cases one after the other in this process.")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="Run on an existing Dask cluster, e.g. tcp://10.0.0.5:8786 (start it "
                   "with `dask scheduler` and `dask worker ADDRESS`); the folder must be "
                   "visible to the workers.")
@click.option("--resume", is_flag=True,
              help="Finish a campaign in an existing folder: cases already complete are "
                   "skipped, failed ones are retried.")
@click.option("--force", is_flag=True,
              help="Start over in an existing folder (deletes its index and case files).")
def campaign(file, out_dir, workers, scheduler, resume, force):
    """Run the virtual tests of a campaign FILE (a path or a name in configs/campaigns/).

    Every finished case is written at once (DIR/cases/<case_id>.h5) and recorded in
    DIR/index.jsonl (fsync per case) and DIR/index.csv. A failing case is recorded with
    its error and the campaign goes on. Exit code 1 if any case failed.
    """
    from ..campaigns import load_campaign, run_campaign

    if resume and force:
        raise click.BadParameter("give --resume or --force, not both", param_hint="--force")
    camp = load_campaign(file)
    out = run_campaign(camp, out_dir, workers=workers, scheduler=scheduler, resume=resume,
                       force=force)
    click.echo(f"campaign {camp.name}: {out.total} cases ({out.skipped} already complete, "
               f"{out.done} done, {out.failed} failed) in {out.elapsed_s:.1f} s; "
               f"index {out.out_dir / 'index.csv'}", err=True)
    if out.failed:
        sys.exit(1)


@click.command("campaign-report")
@click.argument("directory", metavar="DIR", type=click.Path(file_okay=False))
@click.option("--out", "report_dir", type=click.Path(file_okay=False), default=None,
              help="Where to write the CSV tables and PNG plots [default: DIR/report/].")
def campaign_report(directory, report_dir):
    """Summarise a campaign folder DIR: tables per swept value and per table mode
    (printed and written as CSV) and PNG plots (frequency vs parameter, errors vs the
    paper's experiment column, sensor mass-loading shift)."""
    from ..campaigns.report import build_report

    rep = build_report(Path(directory), None if report_dir is None else Path(report_dir))
    for title, text in rep.printed:
        click.echo(title)
        click.echo(text)
        click.echo("")
    for p in rep.files:
        click.echo(f"wrote {p}", err=True)


def register(cli_group):
    cli_group.add_command(campaign)
    cli_group.add_command(campaign_report)
