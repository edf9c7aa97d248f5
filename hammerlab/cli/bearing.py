"""`hammerlab bearing CONFIG`: gas-film solution of one bearing.

Prints gap, load, stiffness (eq. (5) of Bao & Mao 2016), tilt stiffness, mass flow and
pocket pressure per gap, the equilibrium gap and squeeze numbers; with ``--out`` writes
the pressure field, W(h) and k(h) as PNG. ``--dynamic`` adds the dynamic stiffness and
damping k(f), c(f) of the linearised unsteady film; ``--compare-springs`` compares the
film's 3x3 stiffness (normal, two tilts) with the sliding springs of a stage model.
"""

from __future__ import annotations

import csv
import io
import json
import math
import time
from pathlib import Path

import click
import numpy as np

from ..errors import ConvergenceError, InputError
from .options import FORMAT

COLUMNS = [("gap_um", "gap (um)", "{:.4g}"), ("load_n", "load (N)", "{:.6g}"),
           ("stiffness_n_per_um", "k eq.5 (N/um)", "{:.5g}"),
           ("stiffness_central_n_per_um", "k central (N/um)", "{:.5g}"),
           ("stiffness_per_spring_n_per_um", "k/spring (N/um)", "{:.5g}"),
           ("tilt_stiffness_x_n_m_per_rad", "k tilt x (N m/rad)", "{:.5g}"),
           ("tilt_stiffness_y_n_m_per_rad", "k tilt y (N m/rad)", "{:.5g}"),
           ("mass_flow_kg_per_s", "flow (kg/s)", "{:.4e}"),
           ("pocket_pressure_pa", "pocket p abs (Pa)", "{:.6g}"),
           ("damping_n_s_per_m", "squeeze c (N s/m)", "{:.4g}")]

DYNAMIC_COLUMNS = [("frequency_hz", "f (Hz)", "{:.4g}"),
                   ("squeeze_number", "sigma", "{:.3g}"),
                   ("stiffness_n_per_um", "k (N/um)", "{:.5g}"),
                   ("stiffness_ratio_to_static", "k/k(0)", "{:.4f}"),
                   ("damping_n_s_per_m", "c (N s/m)", "{:.4g}"),
                   ("stiffness_per_spring_n_per_um", "k/spring (N/um)", "{:.5g}"),
                   ("damping_per_spring_n_s_per_m", "c/spring (N s/m)", "{:.4g}")]

SPRING_COLUMNS = [("term", "term", "{}"), ("unit", "unit", "{}"),
                  ("film", "film (Reynolds)", "{:.5g}"),
                  ("springs", "sliding springs", "{:.5g}"),
                  ("error_percent", "error (%)", "{:+.1f}")]

#: couplings below this share of sqrt(K_ii K_jj) are rounding of an exact zero
COUPLING_ROUNDING = 1e-9

#: the stage's mode band (paper Table 2 spans 80-1003 Hz; the issue asks 60-1100 Hz)
MODE_BAND_HZ = (60.0, 1100.0)


@click.command("bearing")
@click.argument("config", type=click.Path(dir_okay=False))
@click.option("--gap", "gap_text", default=None, metavar="GAP[,GAP...]",
              help="Film gap(s) with units, e.g. 8um or 5um,10um,15um "
                   "[default: the config's analysis.gaps].")
@FORMAT
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default=None,
              help="Write pressure-field, W(h) and k(h) PNGs (and k(f), c(f) with "
                   "--dynamic) into this folder.")
@click.option("--dynamic", is_flag=True,
              help="Dynamic stiffness k(f) and damping c(f) of the linearised unsteady film "
                   "at the equilibrium gap (or at the one --gap), over the config's "
                   "dynamic.frequencies [default 1 Hz - 2 kHz, 50 lines].")
@click.option("--compare-springs", "compare", is_flag=True,
              help="Compare the film's 3x3 stiffness (normal, tilt x, tilt y) at the "
                   "equilibrium gap with the stage model's sliding springs of this bearing.")
@click.option("--stage", "stage_path", type=click.Path(dir_okay=False), default=None,
              help="Stage config for --compare-springs [default: configs/stage.yaml]; its "
                   "bearing of the same name as the bearing config is compared.")
def bearing(config, gap_text, fmt, out_dir, dynamic, compare, stage_path):
    """Solve the gas film of a bearing CONFIG: load, stiffness, tilt stiffness, flow, damping.

    Loads and stiffnesses are for the whole bearing; k/spring divides by the number of
    sliding springs the stage model uses for it (12 for the air-foot). Tilt stiffnesses
    are about the bearing's in-plane x and y axes through its centre (N m/rad).
    """
    from ..bearing import equilibrium, load_bearing, make_solver, parse_gaps, performance_rows
    from ..bearing.dynamic import FilmDynamics

    if fmt == "csv" and dynamic and compare:
        raise click.UsageError("--format csv prints one table: give --dynamic or "
                               "--compare-springs, not both")
    b = load_bearing(config)
    gaps = parse_gaps(gap_text, "--gap") if gap_text is not None else b.operating.gaps_m
    if out_dir is not None:                      # a folder that cannot take the plots:
        from .. import outputs                   # refused before the film is solved
        outputs.prepare_root(outputs.named_target(out_dir))
        outputs.undo_root(outputs.named_target(out_dir))     # made again when written
        outputs.refuse_links(outputs.named_target(out_dir),
                             [f"{b.name}_{k}.png" for k in ("pressure", "load", "stiffness",
                                                            "dynamic")])
    t0 = time.perf_counter()
    solver = make_solver(b, config)
    rows = performance_rows(solver, gaps)
    for r in rows:
        K = FilmDynamics(solver, r["gap_um"] * 1e-6).static_impedance
        r["tilt_stiffness_x_n_m_per_rad"] = _finite(K[1, 1])
        r["tilt_stiffness_y_n_m_per_rad"] = _finite(K[2, 2])
    try:
        eq = equilibrium(solver)
        eq_note = None
    except ConvergenceError as exc:
        eq, eq_note = None, str(exc)
    film_eq = None
    if eq is not None:
        film_eq = FilmDynamics(solver, eq["gap_m"])
        K = film_eq.static_impedance
        eq["tilt_stiffness_x_n_m_per_rad"] = _finite(K[1, 1])
        eq["tilt_stiffness_y_n_m_per_rad"] = _finite(K[2, 2])
        eq["stiffness_matrix"] = _matrix_json(K)

    dyn = None
    if dynamic:
        if gap_text is not None and len(gaps) == 1:
            film_dyn = FilmDynamics(solver, gaps[0])
        elif film_eq is not None:
            film_dyn = film_eq
        else:
            raise InputError(f"needs the equilibrium gap ({eq_note}) or one --gap",
                             file=config, key="--dynamic")
        dyn = film_dyn.coefficients(b.dynamics.frequencies_hz)

    check = moments = None
    if compare:
        if film_eq is None:
            raise InputError(f"needs the equilibrium gap: {eq_note}",
                             file=config, key="--compare-springs")
        check, moments = _spring_check(b, film_eq, stage_path)
    elapsed = time.perf_counter() - t0

    if fmt == "json":
        out = {"bearing": b.name, "rows": rows, "equilibrium": eq,
               "equilibrium_note": eq_note}
        if dyn is not None:
            out["dynamic"] = _dynamic_summary(dyn)
            out["dynamic_rows"] = dyn.rows()
        if check is not None:
            out["spring_check"] = _check_json(check, moments, stage_path)
        out["solve_time_s"] = elapsed
        click.echo(json.dumps(_clean(out), indent=2))
    elif fmt == "csv":
        if dyn is not None:
            _csv(DYNAMIC_COLUMNS, dyn.rows())
        elif check is not None:
            _csv(SPRING_COLUMNS, _check_rows(check))
        else:
            _csv(COLUMNS, rows)
    else:
        _print_table(b, rows, eq, eq_note)
        if dyn is not None:
            _print_dynamic(dyn)
        if check is not None:
            _print_check(check, moments, stage_path)
        click.echo(f"solve time {elapsed:.2f} s")

    if out_dir is not None:
        from .. import outputs
        from ..bearing.plots import plot_curves, plot_dynamic, plot_pressure
        final = outputs.named_target(out_dir)
        h_field = eq["gap_m"] if eq is not None else gaps[0]
        # the curves need several gaps: use the config's range when a single gap was asked
        curve_rows = rows if len(rows) > 1 else performance_rows(solver, b.operating.gaps_m)
        with outputs.staged(final) as out:       # all plots or none, no link written through
            paths = [plot_pressure(solver.solve(h_field), out / f"{b.name}_pressure.png",
                                   f"{b.name}: film pressure at h = {h_field * 1e6:.3g} um")]
            paths += plot_curves(curve_rows, out / f"{b.name}_load.png",
                                 out / f"{b.name}_stiffness.png", b.name,
                                 None if eq is None else eq["gap_m"] * 1e6)
            if dyn is not None:
                paths.append(plot_dynamic(dyn, out / f"{b.name}_dynamic.png", MODE_BAND_HZ))
            paths = [final / Path(p).relative_to(out) for p in paths]
        for p in paths:
            click.echo(f"wrote {p}", err=True)


# -- computing the spring check ---------------------------------------------------------------
def _spring_check(b, film, stage_path):
    """The film's 3x3 at equilibrium vs the stage's springs; restoring moments at a tilt."""
    from ..bearing.springs import compare_springs, stage_layouts
    from ..bearing.tilt import FilmPose, TiltedFilmSolver
    from ..structure.config import DEFAULT_STAGE, load_stage

    path = stage_path or str(DEFAULT_STAGE)
    stage = load_stage(path)
    try:
        layouts = stage_layouts(stage, b.name, b.operating.springs)
    except ValueError as exc:
        raise InputError(str(exc), file=path, key="bearings", value=b.name) from None
    K = film.static_impedance
    if not np.all(np.isfinite(K)):
        raise InputError("the axisymmetric grid cannot tilt; set grid.angular_cells",
                         key="grid.angular_cells")
    check = compare_springs(K, layouts, b.name, film.gap_m)
    theta = b.operating.tilt_rad
    tilted = TiltedFilmSolver(b)
    base = tilted.solve(FilmPose(film.gap_m))
    moments = []
    for axis in (0, 1):
        pose = FilmPose(film.gap_m, theta if axis == 0 else 0.0, theta if axis == 1 else 0.0)
        s = tilted.solve(pose)
        m = s.moment_x_n_m if axis == 0 else s.moment_y_n_m
        moments.append({"axis": "xy"[axis], "tilt_rad": theta, "moment_n_m": m,
                        "linear_moment_n_m": -K[1 + axis, 1 + axis] * theta,
                        "force_change_n": s.force_n - base.force_n,
                        "linear_force_change_n": -K[0, 1 + axis] * theta})
    return check, moments


TERMS = [((0, 0), "normal", "N/um", 1e-6), ((1, 1), "tilt x", "N m/rad", 1.0),
         ((2, 2), "tilt y", "N m/rad", 1.0), ((0, 1), "force from tilt x", "N/mrad", 1e-3),
         ((0, 2), "force from tilt y", "N/mrad", 1e-3),
         ((1, 0), "moment x from gap", "N m/um", 1e-6),
         ((2, 0), "moment y from gap", "N m/um", 1e-6), ((1, 2), "tilt x from tilt y",
                                                           "N m/rad", 1.0)]


def _check_rows(check) -> list[dict]:
    """One row per term of the 3x3 comparison, in the units an engineer reads."""
    rows = []
    scale_ref = np.abs(np.diag(check.film_matrix))
    for (i, j), term, unit, scale in TERMS:
        f, s = check.film_matrix[i, j], check.springs_matrix[i, j]
        if i == j:
            err = 100 * (s - f) / f
        else:
            # a coupling, relative to sqrt(K_ii K_jj); below 1e-9 of it is rounding
            ref = math.sqrt(scale_ref[i] * scale_ref[j])
            f, s = (0.0 if abs(v) < COUPLING_ROUNDING * ref else v for v in (f, s))
            err = 100 * (s - f) / ref
        rows.append({"term": term, "unit": unit, "film": f * scale, "springs": s * scale,
                     "error_percent": err})
    return rows


# -- output ---------------------------------------------------------------------------------
def _print_table(b, rows, eq, eq_note):
    click.echo(f"bearing {b.name}: {b.description}".rstrip(": "))
    _table(COLUMNS, rows)
    click.echo("")
    if eq is None:
        click.echo(f"equilibrium: not found ({eq_note})")
        return
    click.echo(f"equilibrium: gap {eq['gap_m'] * 1e6:.4g} um carries "
               f"{eq['load_n']:.6g} N (weight + preload {eq['required_load_n']:.6g} N); "
               f"k = {eq['stiffness_total_n_per_m'] * 1e-6:.5g} N/um "
               f"({eq['stiffness_n_per_m'] * 1e-6:.5g} N/um per spring x "
               f"{eq['springs']}), central check "
               f"{eq['stiffness_central_n_per_m'] * 1e-6:.5g} N/um per spring")
    if eq["tilt_stiffness_x_n_m_per_rad"] is not None:
        click.echo(f"tilt stiffness about x / y through the centre: "
                   f"{eq['tilt_stiffness_x_n_m_per_rad']:.5g} / "
                   f"{eq['tilt_stiffness_y_n_m_per_rad']:.5g} N m/rad")
    click.echo(f"squeeze-film damping (eq. 6, incompressible): "
               f"{eq['damping_total_n_s_per_m']:.4g} N s/m")
    for f, s, reg in zip(eq["frequencies_hz"], eq["squeeze_numbers"], eq["film_regimes"]):
        say = {"damper": "film acts as a damper",
               "transition": "compressibility matters: part damper, part spring",
               "spring": "film acts as a spring, not a damper (eq. 6 overestimates "
                         "damping)"}[reg]
        click.echo(f"  {f:g} Hz: squeeze number sigma = {s:.3g}: {say}")


def _print_dynamic(d):
    click.echo("")
    click.echo(f"dynamic film coefficients at gap {d.gap_m * 1e6:.4g} um (linearised "
               f"unsteady Reynolds, pocket volume and orifice included; whole bearing, "
               f"per spring = / {d.springs})")
    click.echo(f"static k(0) = {d.static_stiffness_n_per_m * 1e-6:.5g} N/um (eq. 5); "
               f"trapped-gas limit (sigma -> inf) = "
               f"{d.trapped_gas_stiffness_n_per_m * 1e-6:.5g} N/um")
    rows = d.rows()
    _table(DYNAMIC_COLUMNS, rows)
    band = [r for r in rows if MODE_BAND_HZ[0] <= r["frequency_hz"] <= MODE_BAND_HZ[1]]
    if band:
        ratios = [r["stiffness_ratio_to_static"] for r in band]
        click.echo(f"in the stage's mode band {MODE_BAND_HZ[0]:g}-{MODE_BAND_HZ[1]:g} Hz: "
                   f"k(f)/k(0) from {min(ratios):.4f} to {max(ratios):.4f}")
    neg = [r["frequency_hz"] for r in rows if r["damping_n_s_per_m"] < 0]
    if neg:
        click.echo(f"negative film damping from {min(neg):.3g} to {max(neg):.3g} Hz "
                   f"(the orifice-fed film lags: the pneumatic-hammer mechanism; the "
                   f"bearing is unstable only where the supported mass resonates there "
                   f"with too little structural damping)")


def _print_check(check, moments, stage_path):
    from ..structure.config import DEFAULT_STAGE
    lay = check.layout
    click.echo("")
    click.echo(f"sliding-spring check: film at the equilibrium gap {check.gap_m * 1e6:.4g} um "
               f"vs the stage's '{check.stage_kind}' springs ({stage_path or DEFAULT_STAGE}): "
               f"{len(lay.names)} spring(s) of pad '{lay.pad}', "
               f"{lay.stiffness_n_per_m[0] * 1e-6:.5g} N/um each")
    click.echo("frame: x = the slider's travel (the pad's length_x), y = n cross x; "
               "about the film's centre and the springs' centroid")
    _table(SPRING_COLUMNS, _check_rows(check))
    f_ratio, s_ratio = check.tilt_to_normal_ratio_m2
    click.echo(f"tilt / normal stiffness (the layout's share): film "
               f"{f_ratio[0] * 1e6:.4g} / {f_ratio[1] * 1e6:.4g} mm^2, springs "
               f"{s_ratio[0] * 1e6:.4g} / {s_ratio[1] * 1e6:.4g} mm^2")
    ax_, ay_ = check.equivalent_four_springs_m
    if len(lay.names) >= 3:
        click.echo(f"the film's tilt needs a ring of radius "
                   f"{check.equivalent_ring_radius_m * 1e3:.4g} mm (the stage has "
                   f"{lay.ring_radius_m * 1e3:.4g} mm) with "
                   f"{check.film_matrix[0, 0] / len(lay.names) * 1e-6:.5g} N/um per spring")
    else:
        click.echo(f"one spring per pad carries no tilt; four springs of "
                   f"{check.film_matrix[0, 0] / 4 * 1e-6:.5g} N/um at (+-{ax_ * 1e3:.4g}, "
                   f"+-{ay_ * 1e3:.4g}) mm reproduce the film's 3x3")
    for g in check.groups:
        click.echo(f"pad group '{g.pad}' ({g.count} pads), tilt about x / y of the group: "
                   f"springs {g.springs_tilt_n_m_per_rad[0]:.4g} / "
                   f"{g.springs_tilt_n_m_per_rad[1]:.4g} N m/rad; film at the same points "
                   f"{g.film_points_tilt_n_m_per_rad[0]:.4g} / "
                   f"{g.film_points_tilt_n_m_per_rad[1]:.4g}, plus the pads' own tilt "
                   f"{g.film_own_tilt_n_m_per_rad[0]:.4g} / "
                   f"{g.film_own_tilt_n_m_per_rad[1]:.4g} that point springs miss "
                   f"({100 * g.missing_share[0]:.3g} % / {100 * g.missing_share[1]:.3g} %)")
    for m in moments:
        d = 100 * (m["moment_n_m"] - m["linear_moment_n_m"]) / abs(m["linear_moment_n_m"])
        click.echo(f"restoring moment at tilt {m['axis']} = {m['tilt_rad'] * 1e6:.3g} urad "
                   f"(whole film, nonlinear): {m['moment_n_m']:.5g} N m (linear "
                   f"{m['linear_moment_n_m']:.5g} N m, {d:+.2f} %); force change "
                   f"{m['force_change_n']:.3g} N (second order; linear "
                   f"{m['linear_force_change_n']:.3g} N)")


def _table(columns, rows):
    heads = [h for _, h, _ in columns]
    cells = [[_fmt(f, r[k]) for k, _, f in columns] for r in rows]
    widths = [max(len(h), *(len(c[i]) for c in cells)) for i, h in enumerate(heads)]
    click.echo("  ".join(h.rjust(wd) for h, wd in zip(heads, widths)))
    for c in cells:
        click.echo("  ".join(x.rjust(wd) for x, wd in zip(c, widths)))


def _fmt(f, v):
    return "-" if v is None else f.format(v)


def _csv(columns, rows):
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=[c[0] for c in columns], lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r.get(k) is None else r[k]) for k, _, _ in columns})
    click.echo(buf.getvalue(), nl=False)


def _finite(x):
    return float(x) if np.isfinite(x) else None


def _matrix_json(K) -> dict:
    return {"rows": ["force_n", "moment_x_n_m", "moment_y_n_m"],
            "columns": ["gap_m", "tilt_x_rad", "tilt_y_rad"],
            "units": "N/m, N/rad; N m/m, N m/rad (minus d row / d column)",
            "values": [[_finite(v) for v in row] for row in np.asarray(K)]}


def _dynamic_summary(d) -> dict:
    return {"gap_um": d.gap_m * 1e6, "springs": d.springs,
            "static_stiffness_n_per_um": d.static_stiffness_n_per_m * 1e-6,
            "trapped_gas_stiffness_n_per_um": d.trapped_gas_stiffness_n_per_m * 1e-6}


def _check_json(check, moments, stage_path) -> dict:
    from ..structure.config import DEFAULT_STAGE
    lay = check.layout
    return {"stage": str(stage_path or DEFAULT_STAGE), "stage_bearing": check.stage_kind,
            "gap_um": check.gap_m * 1e6, "pad": lay.pad, "spring_count": len(lay.names),
            "spring_stiffness_n_per_um": [float(k) * 1e-6 for k in lay.stiffness_n_per_m],
            "spring_positions_mm": (np.asarray(lay.positions_xy_m) * 1e3).tolist(),
            "ring_radius_mm": lay.ring_radius_m * 1e3,
            "film_matrix": _matrix_json(check.film_matrix),
            "springs_matrix": _matrix_json(check.springs_matrix),
            "terms": _check_rows(check),
            "equivalent_ring_radius_mm": check.equivalent_ring_radius_m * 1e3,
            "equivalent_four_springs_mm": [v * 1e3 for v in check.equivalent_four_springs_m],
            "pad_groups": [{"pad": g.pad, "count": g.count,
                            "springs_tilt_n_m_per_rad": g.springs_tilt_n_m_per_rad.tolist(),
                            "film_points_tilt_n_m_per_rad":
                                g.film_points_tilt_n_m_per_rad.tolist(),
                            "film_own_tilt_n_m_per_rad": g.film_own_tilt_n_m_per_rad.tolist(),
                            "missing_share": g.missing_share.tolist()}
                           for g in check.groups],
            "restoring_moments": moments}


def _clean(x):
    """JSON without NaN: non-finite floats become null."""
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, (float, np.floating)):
        return float(x) if np.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    return x


def register(cli_group):
    cli_group.add_command(bearing)
