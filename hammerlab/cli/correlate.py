"""`hammerlab correlate A B` and `hammerlab compare A B [...]`: two or more modal data
sets side by side (`hammerlab.correlation`).

``A`` and ``B`` are any of: a test or survey ``.h5``, an ``identification.h5``, a
measured ``.uff``/``.unv``/``.csv``/``.npz`` (identified as `hammerlab identify` does),
a stage config (a ``.yaml`` or a shipped name such as ``stage``) and, for compare, a
campaign folder. correlate writes correlation.csv, mac.csv, mac.png and, against a stage
model, modal_table.csv; compare writes compare.csv and compare.html with its figures.
"""

from __future__ import annotations

from pathlib import Path

import click

from .options import FORMAT
from .render import emit, to_json

#: the terminal table of correlate
SHOWN = ["mode_a", "frequency_a_hz", "frequency_a_hz_std", "mode_b", "frequency_b_hz",
         "frequency_b_hz_std", "mac", "difference_hz", "difference_hz_std", "n_std",
         "difference_pct", "damping_difference"]


def _options(geometry_path, exp_window, averages) -> dict:
    from ..measured.geometry import load_measured_geometry
    from .identify import _exp_tau
    return {"geometry": load_measured_geometry(geometry_path) if geometry_path else None,
            "exp_window_tau_s": _exp_tau(exp_window), "n_averages": averages}


def _out(out_dir, default: Path) -> Path:
    from .. import outputs
    out = Path(out_dir) if out_dir else default
    outputs.prepare_root(out)
    return out


_SOURCE_HELP = ("A test, survey or identification .h5, a measured .uff/.unv/.csv/.npz, or "
                "a stage config (path or shipped name)")
GEOMETRY = click.option("--geometry", "geometry_path", default=None, metavar="G.yaml",
                        type=click.Path(dir_okay=False),
                        help="A measured file's geometry (docs/measured.md): node positions "
                             "and, against a stage config, the points or bodies they are on.")
EXP_WINDOW = click.option("--exp-window", "exp_window", default=None, metavar="TAU",
                          help="A measured file's exponential window time constant, e.g. "
                               "0.5s (removed from every pole) [default: none].")
AVERAGES = click.option("--averages", type=click.IntRange(1, 100000), default=None,
                        help="A measured file's number of averages [default: the file's].")


@click.command()
@click.argument("a", metavar="MEASURED")
@click.argument("b", metavar="MODEL_OR_RESULT")
@GEOMETRY
@EXP_WINDOW
@AVERAGES
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default=None,
              help="Folder for correlation.csv, mac.csv, mac.png [default: A_correlate/].")
@FORMAT
def correlate(a, b, geometry_path, exp_window, averages, out_dir, fmt):
    """Correlate two modal data sets: MAC matrix, modes paired one-to-one by MAC (by
    frequency below 3 shared DOFs), frequency and damping differences with the combined
    std, and against a stage model the paper's modal table.

    MEASURED and MODEL_OR_RESULT: a test, survey or identification .h5, a measured
    .uff/.unv/.csv/.npz (identified as `hammerlab identify` does), or a stage config (path
    or shipped name, e.g. stage). Writes correlation.csv, mac.csv, mac.png and, against a
    stage model, modal_table.csv. Differences are A - B.
    """
    from ..comparison.table import load_table
    from ..correlation.files import CORRELATION_COLUMNS, write_correlation
    from ..correlation.load import load_source
    from ..correlation.pairing import correlate as correlate_sources, table_rows
    opts = _options(geometry_path, exp_window, averages)
    sa = load_source(a, **opts)
    sb = load_source(b, **opts)
    corr = correlate_sources(sa, sb)
    table = table_rows(corr, load_table())
    out = _out(out_dir, Path(a).with_name(Path(a).stem + "_correlate"))
    written = write_correlation(corr, out, table)
    cols = [c for c in CORRELATION_COLUMNS if c[0] in SHOWN]
    if fmt == "json":
        click.echo(to_json({"a": sa.label, "b": sb.label, "paired_by": corr.by,
                            "shared_dofs": list(corr.shared.dof_ids),
                            "rows": list(corr.rows), "modal_table": table}))
    else:
        click.echo(emit(list(corr.rows), cols, fmt))
    for s in (sa, sb):
        for note in s.notes:
            click.echo(f"note: {s.label}: {note}", err=True)
    click.echo(f"{len(corr.pairs)} pairs by {corr.by} over {len(corr.shared.dof_ids)} "
               f"shared DOFs", err=True)
    for p in written:
        click.echo(f"wrote {p}", err=True)


@click.command()
@click.argument("sources", nargs=-1, required=True, metavar="A B [...]")
@GEOMETRY
@EXP_WINDOW
@AVERAGES
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default=None,
              help="Folder for compare.html, compare.csv and the figures "
                   "[default: A_compare/].")
def compare(sources, geometry_path, exp_window, averages, out_dir):
    """Virtual against real, side by side: one HTML page and one CSV.

    A B [...]: tests, surveys, identifications, measured files, stage configs or campaign
    folders. Every later source is correlated with A (pairs by MAC, differences with
    their combined std); the page overlays the FRFs of the DOF pairs they share (dB re
    1 (m/s^2)/N against Hz) and, for campaigns, shows each mode's distribution.
    """
    from ..correlation.files import write_compare
    from ..correlation.load import load_source
    from ..correlation.pairing import correlate as correlate_sources
    from ..errors import InputError
    if len(sources) < 2:
        raise InputError("compare needs two sources or more", value=" ".join(sources))
    opts = _options(geometry_path, exp_window, averages)
    loaded = []
    for k, s in enumerate(sources):
        src = load_source(s, **opts)
        if any(src.label == x.label for x in loaded):
            src = load_source(s, label=str(s), **opts)
        loaded.append(src)
    corrs = [correlate_sources(loaded[0], x) for x in loaded[1:]]
    out = _out(out_dir, Path(sources[0]).with_name(Path(sources[0]).stem + "_compare"))
    written = write_compare(loaded, corrs, out)
    for c in corrs:
        click.echo(f"{c.a.label} against {c.b.label}: {len(c.pairs)} pairs by {c.by} over "
                   f"{len(c.shared.dof_ids)} shared DOFs", err=True)
    for p in written:
        click.echo(f"wrote {p}", err=True)


def register(cli_group):
    cli_group.add_command(correlate)
    cli_group.add_command(compare)
