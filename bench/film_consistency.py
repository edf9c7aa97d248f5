"""Film stiffness against the paper's printed springs, and what frequency-dependent film
stiffness does to the stage's modes.

    python bench/film_consistency.py                 # the tables of docs/bearing.md
    python bench/film_consistency.py --identify      # also re-run the coarse pads' fit
    python bench/film_consistency.py --stage my_stage.dynamic.yaml   # another dynamic stage

Bao & Mao (2016) print a static stiffness per sliding spring (coarse vertical 75, coarse
horizontal 66, air-foot 100 per restrictor, read as N/um, docs/stiffness-units.md) but not
the film geometries. ``configs/stage.dynamic.yaml`` scales a printed static value by
k(f)/k(0) of a bearing config's film, which is physically consistent only if that film's
own static stiffness is the printed value. This script prints, from the shipped configs:

1. per bearing: the design values, the equilibrium static stiffness per spring (eq. (5))
   against the printed one, k(f)/k(0) at 60 Hz and 1.1 kHz, and the trapped-gas limit;
2. for the coarse pads, with ``--identify``: the orifice diameter that the design rule
   (`identify_orifice`) gives for the printed stiffness, against the shipped value;
3. for the air-foot: the highest stiffness per restrictor any design reaches within
   plausible bounds, and past every physical limit at once (`air_foot_ceiling`);
4. the stage's modes with the film's k(f) against the same stage with static springs,
   paired by shape (mass-weighted MAC), and both against Table 2.

Everything is printed as Markdown tables; docs/bearing.md's section "Film stiffness
consistent with the printed springs" is this output.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import brentq, minimize_scalar

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hammerlab.bearing import FilmDynamics, FilmSolver, load_bearing  # noqa: E402

BEARINGS = ROOT / "configs" / "bearings"
STAGE = ROOT / "configs" / "stage.dynamic.yaml"
FILM_STAGE = ROOT / "configs" / "stage.film.yaml"
TABLE = ROOT / "configs" / "modal_table.yaml"

#: the paper's static stiffness per sliding spring, printed in N/mm, read as N/um (N/m here)
PRINTED_N_PER_M = {"coarse_vertical": 75e6, "coarse_horizontal": 66e6, "air_foot": 100e6}
#: orifice diameters usual for aerostatic pads of 50-100 mm (the coarse pads' is lost)
ORIFICE_BOUNDS_M = (0.10e-3, 0.30e-3)
#: absolute supply pressures usual for aerostatic stages
SUPPLY_BOUNDS_PA = (0.4e6, 0.7e6)
#: the frequencies docs/bearing.md quotes k(f)/k(0) at, and the stage's mode band
QUOTE_HZ = (60.0, 1100.0)
BAND_HZ = (20.0, 1100.0)


# -- the design rule of the coarse pads ----------------------------------------------------
def peak_stiffness(solver: FilmSolver) -> tuple[float, float, float]:
    """(gap m, whole-bearing stiffness N/m, load N) where eq. (5)'s stiffness of the film
    is highest over the config's ``analysis.gap_search`` (a bounded 1-D maximisation; an
    orifice-fed pad's k(h) rises from zero at contact to one peak and falls)."""
    lo, hi = solver.bearing.operating.gap_search_m
    r = minimize_scalar(lambda h: -solver.stiffness_forward(h), bounds=(lo, hi),
                        method="bounded", options={"xatol": 1e-10})
    return float(r.x), float(-r.fun), solver.load_n(float(r.x))


#: pocket depth during the orifice search: above d/4 for every d of `ORIFICE_BOUNDS_M`, so
#: the bore (pi d^2/4), not the curtain (pi d (h + depth)), meters the flow at every gap
SEARCH_POCKET_DEPTH_M = 80e-6


def bore_depth_m(diameter_m: float, step_m: float = 5e-6) -> float:
    """The shallowest pocket depth (a multiple of ``step_m``) at which the orifice bore
    meters the flow at every gap: depth >= d/4, where the curtain pi d depth equals the bore
    pi d^2/4. The static film does not depend on the depth beyond that (isobaric pocket);
    a shallower pocket keeps the gas volume behind the film, and pneumatic hammer, small."""
    return float(np.ceil(diameter_m / 4 / step_m - 1e-9) * step_m)


def with_orifice(bearing, diameter_m: float, depth_m: float | None = None):
    """The bearing with another orifice diameter and (optionally) pocket depth."""
    b = dataclasses.replace(bearing, restrictor=dataclasses.replace(
        bearing.restrictor, orifice_diameter_m=float(diameter_m)))
    if depth_m is not None:
        b = dataclasses.replace(b, geometry=dataclasses.replace(
            b.geometry, pocket_depth_m=float(depth_m)))
    return b


def identify_orifice(bearing, target_per_spring_n_per_m: float) -> dict:
    """The orifice diameter at which the pad's peak static stiffness per spring is
    ``target_per_spring_n_per_m``, by brentq over `ORIFICE_BOUNDS_M`.

    The design rule: a pocketed orifice pad (the bore meters the flow: pocket depth
    >= d/4, `bore_depth_m`) is run at the gap of its highest stiffness (there the stiffness
    is first-order insensitive to the load), so the load it carries there (weight +
    preload) follows from the film, and the orifice is the one lost value left. Returns
    ``diameter_m``, ``pocket_depth_m`` (`bore_depth_m`), ``gap_m``, ``load_n`` and
    ``stiffness_n_per_m`` (per spring) of that design; or ``diameter_m`` None and the
    peak stiffness at both bounds when the target lies outside them.
    """
    n = bearing.operating.springs

    def k_peak(d):
        return peak_stiffness(FilmSolver(with_orifice(bearing, d, SEARCH_POCKET_DEPTH_M)))[1] / n

    lo, hi = ORIFICE_BOUNDS_M
    k_lo, k_hi = k_peak(lo), k_peak(hi)
    if not min(k_lo, k_hi) <= target_per_spring_n_per_m <= max(k_lo, k_hi):
        return {"diameter_m": None, "bounds_m": (lo, hi), "stiffness_at_bounds": (k_lo, k_hi)}
    d = brentq(lambda d: k_peak(d) - target_per_spring_n_per_m, lo, hi, xtol=1e-9)
    depth = bore_depth_m(d)
    h, k, w = peak_stiffness(FilmSolver(with_orifice(bearing, d, depth)))
    return {"diameter_m": d, "pocket_depth_m": depth, "gap_m": h, "load_n": w,
            "stiffness_n_per_m": k / n}


# -- the air-foot's ceiling -----------------------------------------------------------------
@dataclass(frozen=True)
class FootBounds:
    """The lost values of the air-foot, each at its stiffness-favourable end.

    The orifice diameter (0.15 mm), the 12 feeds, the 117 mm rim and the supported mass are
    kept from the config; the land's inner radius is searched over ``inner_radius_m``.
    """

    label: str
    supply_pa: float = SUPPLY_BOUNDS_PA[1]    # the top of the usual supply range
    vacuum_pa: float = 20e3                   # absolute (-81 kPa gauge): about the deepest
                                              # vacuum a chamber leaking over its seal holds
    seal_m: float = 4e-3                      # vent groove + seal land between vacuum and land
    discharge_coefficient: float = 0.6        # the low end of sharp-edged orifices (0.6-0.85)
    chamber_radial: float = 0.6               # chamber: 60 % of the land width ...
    chamber_tangential: float = 0.9           # ... and 90 % of the feed pitch (a near-groove)
    chamber_depth_m: float = 50e-6            # > d/4: the orifice bore meters (statically best)
    inner_radius_m: tuple = (60e-3, 112e-3)   # where the land may begin (rim 117 mm)


#: plausible bounds, generous: a near-groove is more than the paper's "rectangular chamber"
PLAUSIBLE = FootBounds("plausible bounds")
#: the preload at its physical limit on top: a perfect vacuum over the whole area inside
#: the land (no vent groove, no seal; the film's inner edge still at ambient, which
#: overstates the load the film can carry there)
LIMITS = FootBounds("preload at its physical limit", vacuum_pa=0.0, seal_m=0.0)
FOOT_CELL_M = 0.25e-3                         # radial cell of the shipped grid


def _foot_design(bearing, inner_radius_m: float, bounds: FootBounds):
    g = bearing.geometry
    width = g.outer_radius_m - inner_radius_m
    feed = 0.5 * (inner_radius_m + g.outer_radius_m)
    pitch = 2 * np.pi * feed / g.n_feeds
    geom = dataclasses.replace(
        g, inner_radius_m=inner_radius_m, feed_radius_m=feed,
        chamber_radial_m=bounds.chamber_radial * width,
        chamber_tangential_m=bounds.chamber_tangential * pitch,
        chamber_depth_m=bounds.chamber_depth_m,
        radial_cells=max(int(round(width / FOOT_CELL_M)), 20))
    gas = dataclasses.replace(bearing.gas, supply_pa=bounds.supply_pa)
    restrictor = dataclasses.replace(bearing.restrictor,
                                     discharge_coefficient=bounds.discharge_coefficient)
    vacuum_radius = inner_radius_m - bounds.seal_m
    preload = (bearing.gas.ambient_pa - bounds.vacuum_pa) * np.pi * vacuum_radius ** 2
    return dataclasses.replace(bearing, geometry=geom, gas=gas, restrictor=restrictor), preload


def foot_reach(bearing, inner_radius_m: float, bounds: FootBounds = PLAUSIBLE) -> dict:
    """The air-foot's highest equilibrium stiffness with its land from ``inner_radius_m``
    to the rim and every other lost value at its favourable bound (``bounds``): the film's
    peak stiffness if the load there is within the preload ceiling (weight + the vacuum
    over the area inside the land and its seal), else the stiffness at that ceiling."""
    b, preload = _foot_design(bearing, inner_radius_m, bounds)
    s = FilmSolver(b)
    n = b.operating.springs
    ceiling = b.operating.supported_weight_n + preload
    h, k, w = peak_stiffness(s)
    limited = w > ceiling
    if limited:
        lo, hi = b.operating.gap_search_m
        h = brentq(lambda x: s.load_n(x) - ceiling, lo, hi, xtol=1e-12)
        k, w = s.stiffness_forward(h), ceiling
    return {"inner_radius_m": inner_radius_m, "gap_m": h, "load_n": w,
            "load_ceiling_n": ceiling, "preload_limited": limited,
            "stiffness_n_per_m": k / n, "bounds": bounds,
            "chamber_m": (b.geometry.chamber_radial_m, b.geometry.chamber_tangential_m)}


def air_foot_ceiling(path=BEARINGS / "air_foot.yaml", bounds: FootBounds = PLAUSIBLE) -> dict:
    """The highest stiffness per restrictor of any air-foot within ``bounds``: `foot_reach`
    maximised over the land's inner radius (bounded 1-D search)."""
    b = load_bearing(path)
    r = minimize_scalar(lambda ri: -foot_reach(b, ri, bounds)["stiffness_n_per_m"],
                        bounds=bounds.inner_radius_m, method="bounded",
                        options={"xatol": 0.1e-3})
    return foot_reach(b, float(r.x), bounds)


# -- the shipped bearings ------------------------------------------------------------------
def bearing_figures(name: str, path: Path | None = None) -> dict:
    """Static and dynamic figures of one shipped bearing at its equilibrium gap (per
    sliding spring, N/m): eq. (5) stiffness, Z(0), k(f)/k(0) at `QUOTE_HZ`, the highest
    k(f) over `BAND_HZ` (50 log-spaced lines) and the trapped-gas limit."""
    path = BEARINGS / f"{name}.yaml" if path is None else Path(path)
    b = load_bearing(path)
    solver = FilmSolver(b)
    film = FilmDynamics(solver)
    n = b.operating.springs
    band = np.geomspace(*BAND_HZ, 50)
    quote = film.coefficients(QUOTE_HZ)
    sweep = film.coefficients(band)
    return {"name": name, "bearing": b, "gap_m": film.gap_m,
            "load_n": solver.load_n(film.gap_m),
            "stiffness_n_per_m": solver.stiffness_forward(film.gap_m) / n,
            "static_n_per_m": quote.static_stiffness_n_per_m / n,
            "printed_n_per_m": PRINTED_N_PER_M[name],
            "ratio_quote": tuple(float(r) for r in quote.stiffness_ratio),
            "band_max_n_per_m": float(np.max(sweep.stiffness_n_per_m)) / n,
            "trapped_n_per_m": quote.trapped_gas_stiffness_n_per_m / n}


def design_text(b) -> str:
    """The design values of a bearing in one line (units in the text)."""
    g, gas, op = b.geometry, b.gas, b.operating
    d = b.restrictor.orifice_diameter_m * 1e3
    if hasattr(g, "length_x_m"):
        shape = (f"{g.length_x_m * 1e3:g} x {g.length_y_m * 1e3:g} mm, {len(g.feeds_m)} feeds, "
                 f"pocket {g.pocket_side_m * 1e3:g} mm x {g.pocket_depth_m * 1e6:g} um")
    else:
        shape = (f"land {g.inner_radius_m * 1e3:g}-{g.outer_radius_m * 1e3:g} mm, "
                 f"{g.n_feeds} feeds at {g.feed_radius_m * 1e3:g} mm, chamber "
                 f"{g.chamber_radial_m * 1e3:g} x {g.chamber_tangential_m * 1e3:g} mm x "
                 f"{g.chamber_depth_m * 1e6:g} um")
    return (f"{shape}, orifice {d:.4g} mm, supply {gas.supply_pa * 1e-6:g} MPa, load "
            f"{op.supported_weight_n + op.preload_n:.0f} N")


# -- the stage's modes ---------------------------------------------------------------------
def mode_moves(stage_path=STAGE, film_path=FILM_STAGE) -> dict:
    """The stage's modes with its films' k(f) against the same stage with every bearing at
    its static stiffness (the assembly's K, each element's k(f)/k(0) dropped), paired by
    mass-weighted MAC (`comparison.matching.track`); the modes of ``film_path`` (a stage
    with each bearing at its film's static stiffness, None to skip) paired the same way;
    and all against Table 2.

    Returns ``pairs``: (static index, dynamic index, MAC) per elastic mode; ``film_pairs``:
    {static index: (film-stage index, MAC)}; ``static``, ``dynamic`` and ``film``
    (`Modes`, ``film`` None without ``film_path``); ``compare``: the `hammerlab modes
    --compare` rows of each (None for a missing film stage); ``scaled``: the names of the
    bearings whose stiffness depends on frequency.
    """
    from hammerlab.comparison.matching import comparison_rows
    from hammerlab.comparison.matching import mass_mac, track
    from hammerlab.comparison.table import load_table
    from hammerlab.structure.config import load_stage
    from hammerlab.structure.modal import modes
    from hammerlab.structure.model import assemble

    dyn_asm = assemble(load_stage(stage_path))
    static_asm = dataclasses.replace(dyn_asm, elements=tuple(
        dataclasses.replace(e, dynamic=None) for e in dyn_asm.elements))
    m_s, m_d = modes(static_asm), modes(dyn_asm)

    def paired(other):
        out = []
        for j, i in sorted(track(other, m_s).items(), key=lambda p: p[1]):
            mac = float(mass_mac(m_s.shapes[:, [i]], other.shapes[:, [j]], dyn_asm.M)[0, 0])
            out.append((i, j, mac))
        return out

    m_f = None if film_path is None else modes(assemble(load_stage(film_path)))
    table = load_table(TABLE)
    return {"pairs": paired(m_d), "static": m_s, "dynamic": m_d, "film": m_f,
            "film_pairs": {} if m_f is None else {i: (j, mac) for i, j, mac in paired(m_f)},
            "compare": (comparison_rows(m_s, table), comparison_rows(m_d, table),
                        None if m_f is None else comparison_rows(m_f, table)),
            "scaled": sorted({e.kind for e in dyn_asm.elements if e.dynamic is not None})}


# -- output --------------------------------------------------------------------------------
def _um(x: float) -> str:
    return f"{x * 1e-6:.1f}"


def print_bearings(figs: list[dict], feet: list[dict], ident: dict) -> None:
    print("| bearing | design (shipped config) | gap | static k per spring, eq. (5) | "
          "printed | k(f)/k(0) at 60 Hz / 1.1 kHz | max k(f) 20-1100 Hz | "
          "trapped-gas limit | in stage.dynamic |")
    print("|---|---|---|---|---|---|---|---|---|")
    for f in figs:
        err = f["stiffness_n_per_m"] / f["printed_n_per_m"] - 1
        used = "k(f) = printed x k(f)/k(0)" if f["name"] in ident["scaled"] else "static"
        print(f"| {f['name']} | {design_text(f['bearing'])} | {f['gap_m'] * 1e6:.2f} um | "
              f"{f['stiffness_n_per_m'] * 1e-6:.2f} N/um ({100 * err:+.2f} %) | "
              f"{_um(f['printed_n_per_m'])} N/um | {f['ratio_quote'][0]:.3f} / "
              f"{f['ratio_quote'][1]:.3f} | {_um(f['band_max_n_per_m'])} N/um | "
              f"{_um(f['trapped_n_per_m'])} N/um ({f['trapped_n_per_m'] / f['static_n_per_m']:.3f}"
              f" k(0)) | {used} |")
    if ident.get("fits"):
        print()
        print("Orifice fit (`--identify`: brentq over 0.1-0.3 mm for the printed peak "
              "stiffness, pocket depth >= d/4):")
        print()
        print("| bearing | orifice fitted | pocket depth | gap at the peak | load there | "
              "k per spring | shipped orifice |")
        print("|---|---|---|---|---|---|---|")
        for name, r in ident["fits"].items():
            shipped = load_bearing(BEARINGS / f"{name}.yaml").restrictor.orifice_diameter_m
            if r["diameter_m"] is None:
                lo, hi = r["stiffness_at_bounds"]
                print(f"| {name} | none: {_um(lo)}-{_um(hi)} N/um over 0.1-0.3 mm | | | | | "
                      f"{shipped * 1e3:.4g} mm |")
                continue
            print(f"| {name} | {r['diameter_m'] * 1e3:.4f} mm | "
                  f"{r['pocket_depth_m'] * 1e6:g} um | {r['gap_m'] * 1e6:.2f} um | "
                  f"{r['load_n']:.1f} N | {r['stiffness_n_per_m'] * 1e-6:.2f} N/um | "
                  f"{shipped * 1e3:.4g} mm |")
    for top in feet:
        bd = top["bounds"]
        print()
        print(f"Air-foot ceiling, {bd.label} (`air_foot_ceiling`): supply "
              f"{bd.supply_pa * 1e-6:g} MPa, vacuum {bd.vacuum_pa * 1e-3:g} kPa absolute over "
              f"the area inside the land less {bd.seal_m * 1e3:g} mm of vent groove and seal, "
              f"discharge coefficient {bd.discharge_coefficient:g}, chambers "
              f"{100 * bd.chamber_radial:g} % of the land width x "
              f"{100 * bd.chamber_tangential:g} % of the feed pitch, "
              f"{bd.chamber_depth_m * 1e6:g} um deep; orifice 0.15 mm, 12 feeds, rim 117 mm "
              f"[paper]; the land's inner radius searched over "
              f"{bd.inner_radius_m[0] * 1e3:g}-{bd.inner_radius_m[1] * 1e3:g} mm: at most "
              f"**{_um(top['stiffness_n_per_m'])} N/um per restrictor** (printed 100), land "
              f"from {top['inner_radius_m'] * 1e3:.1f} mm, chambers "
              f"{top['chamber_m'][0] * 1e3:.1f} x {top['chamber_m'][1] * 1e3:.1f} mm, gap "
              f"{top['gap_m'] * 1e6:.2f} um, load {top['load_n']:.0f} N"
              + (" = the preload ceiling (binding)." if top["preload_limited"] else
                 f" (the film's peak; ceiling {top['load_ceiling_n']:.0f} N)."))


def print_modes(mv: dict) -> None:
    m_s, m_d, m_f = mv["static"], mv["dynamic"], mv["film"]
    film = m_f is not None
    print(f"Stage modes, film k(f) for {', '.join(mv['scaled'])} (dynamic), against the "
          "same stage with static springs (pairs by mass-weighted MAC)"
          + ("; film static: every bearing at its film's static stiffness "
             "(configs/stage.film.yaml), paired the same way:" if film else ":"))
    print()
    print("| static mode | label (static) | static [Hz] | dynamic [Hz] | change | MAC |"
          + (" film static [Hz] | change | MAC |" if film else ""))
    print("|---|---|---|---|---|---|" + ("---|---|---|" if film else ""))
    for i, j, mac in mv["pairs"]:
        fs, fd = m_s.frequency_hz[i], m_d.frequency_hz[j]
        line = (f"| {i + 1} | {m_s.labels[i].text()} | {fs:.1f} | {fd:.1f} | "
                f"{100 * (fd / fs - 1):+.2f} % | {mac:.3f} |")
        if film:
            if i in mv["film_pairs"]:
                k, mac_f = mv["film_pairs"][i]
                ff = m_f.frequency_hz[k]
                line += f" {ff:.1f} | {100 * (ff / fs - 1):+.2f} % | {mac_f:.3f} |"
            else:
                line += " - | - | < 0.5 |"
        print(line)
    print()
    print("Table 2 (`hammerlab modes --compare`): mode, Hz, error vs experiment")
    print()
    print("| row | table shape | experiment [Hz] | static | dynamic |" + (" film static |" if film else ""))
    print("|---|---|---|---|---|" + ("---|" if film else ""))

    def cell(r):
        if r["model_mode"] is None:
            return "-"
        return f"{r['model_mode']}, {r['model_hz']:.1f}, {r['error_pct']:+.1f} %"

    compare = [c for c in mv["compare"] if c is not None]
    for rows in zip(*compare):
        print(f"| {rows[0]['table_row']} | {rows[0]['table_shape']} | "
              f"{rows[0]['table_experiment_hz']:g} | " + " | ".join(cell(r) for r in rows) + " |")
    for what, rows in zip(("static", "dynamic", "film static"), mv["compare"]):
        if rows is None:
            continue
        errs = [abs(r["error_pct"]) for r in rows if r["error_pct"] is not None]
        tail = (f", |error| vs experiment mean {np.mean(errs):.1f} %, max {max(errs):.1f} %"
                if errs else "")
        print(f"\n{what}: {len(errs)}/{len(rows)} rows matched{tail}", end="")
    print()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--stage", default=str(STAGE),
                    help="stage with frequency-dependent bearings [configs/stage.dynamic.yaml]")
    ap.add_argument("--film-stage", default=str(FILM_STAGE),
                    help="stage with the films' static stiffness [configs/stage.film.yaml]; "
                         "'none' to skip")
    ap.add_argument("--identify", action="store_true",
                    help="re-run the orifice fit of the coarse pads (a few seconds each)")
    args = ap.parse_args(argv)
    mv = mode_moves(args.stage, None if args.film_stage == "none" else args.film_stage)
    figs = [bearing_figures(n) for n in PRINTED_N_PER_M]
    fits = {}
    if args.identify:
        for n in ("coarse_vertical", "coarse_horizontal"):
            fits[n] = identify_orifice(load_bearing(BEARINGS / f"{n}.yaml"), PRINTED_N_PER_M[n])
    feet = [air_foot_ceiling(bounds=bd) for bd in (PLAUSIBLE, LIMITS)]
    print_bearings(figs, feet, {"scaled": mv["scaled"], "fits": fits})
    print()
    print_modes(mv)
    return 0


if __name__ == "__main__":
    sys.exit(main())
