"""`hammerlab bearing CONFIG`: gas-film solution of one bearing (issue 7).

Prints gap, load, stiffness (eq. (5) of Bao & Mao 2016), mass flow and pocket pressure
per gap, the equilibrium gap and squeeze numbers; with ``--out`` writes the pressure
field, W(h) and k(h) as PNG.
"""

from __future__ import annotations

import csv
import io
import json
import time
from pathlib import Path

import click

from ..errors import ConvergenceError
from .options import FORMAT

COLUMNS = [("gap_um", "gap (um)", "{:.4g}"), ("load_n", "load (N)", "{:.6g}"),
           ("stiffness_n_per_um", "k eq.5 (N/um)", "{:.5g}"),
           ("stiffness_central_n_per_um", "k central (N/um)", "{:.5g}"),
           ("stiffness_per_spring_n_per_um", "k/spring (N/um)", "{:.5g}"),
           ("mass_flow_kg_per_s", "flow (kg/s)", "{:.4e}"),
           ("pocket_pressure_pa", "pocket p abs (Pa)", "{:.6g}"),
           ("damping_n_s_per_m", "squeeze c (N s/m)", "{:.4g}")]


@click.command("bearing")
@click.argument("config", type=click.Path(dir_okay=False))
@click.option("--gap", "gap_text", default=None, metavar="GAP[,GAP...]",
              help="Film gap(s) with units, e.g. 8um or 5um,10um,15um "
                   "[default: the config's analysis.gaps].")
@FORMAT
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default=None,
              help="Write pressure-field, W(h) and k(h) PNGs into this folder.")
def bearing(config, gap_text, fmt, out_dir):
    """Solve the gas film of a bearing CONFIG: load, stiffness, flow, damping vs gap.

    Loads and stiffnesses are for the whole bearing; k/spring divides by the number of
    sliding springs the stage model uses for it (12 for the air-foot).
    """
    from ..bearing import equilibrium, load_bearing, make_solver, parse_gaps, performance_rows

    b = load_bearing(config)
    gaps = parse_gaps(gap_text, "--gap") if gap_text is not None else b.operating.gaps_m
    t0 = time.perf_counter()
    solver = make_solver(b, config)
    rows = performance_rows(solver, gaps)
    try:
        eq = equilibrium(solver)
        eq_note = None
    except ConvergenceError as exc:
        eq, eq_note = None, str(exc)
    elapsed = time.perf_counter() - t0

    if fmt == "json":
        click.echo(json.dumps({"bearing": b.name, "rows": rows, "equilibrium": eq,
                               "equilibrium_note": eq_note, "solve_time_s": elapsed},
                              indent=2))
    elif fmt == "csv":
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=[c[0] for c in COLUMNS], lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({k: r[k] for k, _, _ in COLUMNS})
        click.echo(buf.getvalue(), nl=False)
    else:
        click.echo(f"bearing {b.name}: {b.description}".rstrip(": "))
        heads = [h for _, h, _ in COLUMNS]
        cells = [[f.format(r[k]) for k, _, f in COLUMNS] for r in rows]
        widths = [max(len(h), *(len(c[i]) for c in cells)) for i, h in enumerate(heads)]
        click.echo("  ".join(h.rjust(wd) for h, wd in zip(heads, widths)))
        for c in cells:
            click.echo("  ".join(x.rjust(wd) for x, wd in zip(c, widths)))
        click.echo("")
        if eq is not None:
            click.echo(f"equilibrium: gap {eq['gap_m'] * 1e6:.4g} um carries "
                       f"{eq['load_n']:.6g} N (weight + preload {eq['required_load_n']:.6g} N); "
                       f"k = {eq['stiffness_total_n_per_m'] * 1e-6:.5g} N/um "
                       f"({eq['stiffness_n_per_m'] * 1e-6:.5g} N/um per spring x "
                       f"{eq['springs']}), central check "
                       f"{eq['stiffness_central_n_per_m'] * 1e-6:.5g} N/um per spring")
            click.echo(f"squeeze-film damping (eq. 6, incompressible): "
                       f"{eq['damping_total_n_s_per_m']:.4g} N s/m")
            for f, s, reg in zip(eq["frequencies_hz"], eq["squeeze_numbers"],
                                 eq["film_regimes"]):
                say = {"damper": "film acts as a damper",
                       "transition": "compressibility matters: part damper, part spring",
                       "spring": "film acts as a spring, not a damper (eq. 6 overestimates "
                                 "damping)"}[reg]
                click.echo(f"  {f:g} Hz: squeeze number sigma = {s:.3g}: {say}")
        else:
            click.echo(f"equilibrium: not found ({eq_note})")
        click.echo(f"solve time {elapsed:.2f} s")

    if out_dir is not None:
        from ..bearing.plots import plot_curves, plot_pressure
        out = Path(out_dir)
        h_field = eq["gap_m"] if eq is not None else gaps[0]
        paths = [plot_pressure(solver.solve(h_field), out / f"{b.name}_pressure.png",
                               f"{b.name}: film pressure at h = {h_field * 1e6:.3g} um")]
        # the curves need several gaps: use the config's range when a single gap was asked
        curve_rows = rows if len(rows) > 1 else performance_rows(solver, b.operating.gaps_m)
        paths += plot_curves(curve_rows, out / f"{b.name}_load.png",
                             out / f"{b.name}_stiffness.png", b.name,
                             None if eq is None else eq["gap_m"] * 1e6)
        for p in paths:
            click.echo(f"wrote {p}", err=True)


def register(cli_group):
    cli_group.add_command(bearing)
