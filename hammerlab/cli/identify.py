"""`hammerlab identify FILE.h5`: re-identify a stored test's modes (wide-band or peaks).

`hammerlab identify MEASURED.uff` (or ``.unv``, ``.csv``, ``.npz``; any file that is not
hammerlab's HDF5) reads a measured FRF set (`hammerlab.measured`) and identifies it the
same way (`hammerlab.measured.identify.identify_measured`); it writes modes.csv,
shapes.csv, synthesis.csv (per FRF: channel and reference) and, for polymax,
stabilization.png and identification.h5. ``--config`` places the file's nodes on the
stage by ``--geometry``, else by their positions at the stage's points and its survey
geometry's (`hammerlab.measured.model.place_by_position`).

``--select F1,F2,...`` or ``--poles FILE.csv`` (`picks`) replace the wide-band
identification's automatic selection by the user's pick, as a manual pick in a
Testlab/PolyMAX stabilization diagram (`hammerlab.identification.manual` says the rules).
Every row says its ``selection`` (``auto`` or ``manual``), and the wide-band result is
also written as ``identification.h5`` (`hammerlab.export.hdf5.identification`: the
diagram, the modes, every run, the picks with their units) beside modes.csv; the input
file is only read.
"""

from __future__ import annotations

from pathlib import Path

import click
import numpy as np

from .options import FORMAT
from .render import emit, to_json

#: the columns of modes.csv, the JSON objects and the terminal table (headers with units)
COLUMNS = [("frequency_hz", "frequency [Hz]"), ("frequency_hz_std", "std [Hz]"),
           ("damping_ratio", "damping [%]"), ("damping_ratio_std", "damping std [%]"),
           ("mpc", "MPC [-]"), ("n_runs", "runs"), ("channel", "channel"),
           ("model_mode", "model mode"), ("model_mode_hz", "model [Hz]"),
           ("model_error_hz", "identified - model [Hz]"),
           ("model_mode_label", "model mode label"), ("doubtful", "doubtful"),
           ("doubt", "doubt (why)")]


def _band(text: str | None, default: tuple[float, float]) -> tuple[float, float]:
    if not text:
        return default
    from .. import units
    from ..errors import InputError
    parts = text.split(",")
    if len(parts) != 2:
        raise InputError("expected two frequencies with units, e.g. 20Hz,1100Hz",
                         key="--band", value=text)
    try:
        lo, hi = (units.parse(p.strip(), "frequency") for p in parts)
    except units.UnitError as exc:
        raise InputError(str(exc), key="--band", value=text) from None
    if not 0 <= lo < hi:
        raise InputError("need 0 <= low < high", key="--band", value=text)
    return lo, hi


def channel_rows(stored, channels) -> np.ndarray:
    """The coordinate rows of the response ``channels`` (point ids) of a `read_result`, from
    the file's model tables: the displacement of each channel's point along its direction
    in the stored model's DOFs (bodies' reference points and points' positions at the
    test's pose), (n_channels, n_dof); the rows `hammerlab run` compares shapes with."""
    from ..structure.config import DIRECTIONS
    from ..structure.inertia import point_jacobian
    model = stored.model
    index = {label: i for i, label in enumerate(model["dof_labels"])}
    bodies = {b["name"]: b for b in model["bodies"]}
    points = {p["name"]: p for p in model["points"]}
    by_id = {c["dof_id"]: c for c in stored.channels if c["role"] == "response"}
    rows = np.zeros((len(channels), len(index)))
    for i, dof_id in enumerate(channels):
        ch = by_id[dof_id]
        p = points[ch["point"]]
        b = bodies[p["body"]]
        r = np.array([p[k] - b[k] for k in ("x_m", "y_m", "z_m")])
        d = np.array(DIRECTIONS[ch["direction"]], float)
        cols = [index[f"{p['body']}.{q}"] for q in ("x", "y", "z", "rx", "ry", "rz")]
        rows[i, cols] = d @ point_jacobian(r)
    return rows


def stored_settings(stored, method: str, band_hz, max_order: int, *, select_hz=None,
                    poles_rad_s=None):
    """The `virtual_test.chain.IdentifySettings` of a `read_result`: ``method``,
    ``band_hz`` and ``max_order`` as given, the exponential window's time constant, the
    peak prominence and coherence threshold the test used (its section attributes)."""
    from ..virtual_test.chain import IdentifySettings
    sec = stored.section_attrs
    tau = float(sec["exponential_tau_s"])
    return IdentifySettings(method=method, band_hz=tuple(band_hz),
                            exp_window_tau_s=tau if np.isfinite(tau) else None,
                            max_order=max_order,
                            prominence_db=float(sec.get("prominence_db", 3.0)),
                            min_coherence=float(sec.get("min_coherence", 0.9)),
                            select_hz=select_hz, poles_rad_s=poles_rad_s)


def stored_pooled(stored):
    """The pooled `FRFEstimate` of a `read_result` (the mean spectral densities of the
    runs where the file does not keep the pooled ones)."""
    from ..frf.estimators import FRFEstimate
    runs = [r.frf for r in stored.runs]
    av = stored.average
    gff = av["Gff"] if "Gff" in av else np.mean([r.Gff for r in runs], axis=0)
    return FRFEstimate(av["frequency_hz"], av["H1"], av["H2"], av["coherence"], gff,
                       av.get("Gyy", np.mean([r.Gyy for r in runs], axis=0)),
                       av.get("Gfy", np.mean([r.Gfy for r in runs], axis=0)),
                       sum(r.n_averages for r in runs))


def identify_stored(stored, method: str, band_hz, max_order: int, *, select_hz=None,
                    poles_rad_s=None):
    """(rows, TestIdentification or None) for a `read_result` of a test file.

    The modes are `hammerlab run`'s identify stage (`virtual_test.chain.identify`) on the
    file's runs and pooled FRF with the same method. Each mode's model partner and doubt
    are `hammerlab run`'s (`virtual_test.summary.partners_and_doubts`): by MAC over the
    channels where the wide-band shape spans 3 or more of them (`channel_rows`), by
    frequency otherwise.

    ``select_hz`` or ``poles_rad_s``: the user's pick for the wide-band method
    (`identification.identify_test`; raises `identification.manual.PickError`)."""
    from ..virtual_test.chain import identify
    from ..virtual_test.summary import estimate_fields, partners_and_doubts
    settings = stored_settings(stored, method, band_hz, max_order, select_hz=select_hz,
                               poles_rad_s=poles_rad_s)
    found = identify([r.frf for r in stored.runs], stored_pooled(stored), settings)
    ident = found.identification
    estimates = sorted(found.estimates, key=lambda e: e.frequency_hz)
    channels = [c["dof_id"] for c in stored.channels if c["role"] == "response"]
    modes = stored.model["modes"]
    fm = np.asarray(modes["frequency_hz"])
    shape_rows = channel_rows(stored, channels) if len(channels) >= 3 else None
    selection = ident.diagram.selection if ident is not None else "auto"
    part, doubts = partners_and_doubts(fm, modes["rigid"], modes["shapes"], estimates,
                                       shape_rows)
    rows = []
    for e, j, d in zip(estimates, part, doubts):
        near = j is not None
        rows.append({**estimate_fields(e, channels[e.channel], method, selection),
                     "model_mode": j + 1 if near else None,
                     "model_mode_hz": float(fm[j]) if near else None,
                     "model_error_hz": float(e.frequency_hz - fm[j]) if near else None,
                     "model_mode_label": str(modes["label"][j]) if near else None,
                     "doubtful": d.doubtful, "doubt": d.text})
    return rows, ident


#: the units of the rows' columns (modes.csv and identification.h5's table)
ROW_UNITS = {"frequency_hz": "Hz", "frequency_hz_std": "Hz", "damping_ratio": "1",
             "damping_ratio_std": "1", "mpc": "1", "n_runs": "1", "model_mode": "1",
             "model_mode_hz": "Hz", "model_error_hz": "Hz"}


def _user_pick(select, poles_path, method, band_hz):
    """(select_hz, poles_rad_s, describe) of ``--select`` / ``--poles`` (both None: the
    automatic selection); ``describe(PickError)`` is the InputError that names the
    option, the value the user wrote and, for a poles file, its line."""
    from ..errors import InputError
    if select is None and poles_path is None:
        return None, None, None
    key = "--select" if select is not None else "--poles"
    if select is not None and poles_path is not None:
        raise InputError("give --select or --poles, not both", key="--poles",
                         value=poles_path)
    if method != "polymax":
        raise InputError("a pick replaces the wide-band selection: it needs --method "
                         "polymax", key=key, value=select if select is not None
                         else poles_path)
    from .picks import parse_select, read_poles_csv
    if select is not None:
        values, items = parse_select(select, band_hz)

        def describe(exc):
            return InputError(str(exc), key="--select", value=items[exc.index])
        return values, None, describe
    from ..identification.polymax import modal_to_pole
    from ..identification.selection import ZETA_MAX
    f, z, lines = read_poles_csv(poles_path, band_hz, ZETA_MAX)

    def describe(exc):
        column = "frequency_hz" if exc.field == "frequency" else "damping_ratio"
        return InputError(str(exc), file=poles_path, key=f"line {lines[exc.index]}, {column}",
                          value=exc.value)
    return None, modal_to_pole(f, z), describe


#: the files `identify` may write into its folder
WRITTEN = ("modes.csv", "shapes.csv", "synthesis.csv", "mac.csv", "stabilization.png",
           "identification.h5")


def _out_folder(out_dir, source) -> Path:
    """Where `identify` writes: ``--out`` (a link there followed once), else
    ``FILE_identify/`` (beside a results folder that holds ``source``:
    `outputs.derived_folder`; a link there refused); refused at once if a
    file it writes is a link there, or if its identification.h5 is ``source`` itself."""
    from .. import outputs
    from ..errors import InputError
    out = outputs.named_target(out_dir) if out_dir else \
        outputs.derived_folder(source, "_identify")
    if not out_dir:
        outputs.refuse_link(out)
    outputs.refuse_links(out, WRITTEN)                # before the identification runs
    h5_out = out / "identification.h5"
    if h5_out.exists() and h5_out.resolve() == Path(source).resolve():
        raise InputError("would overwrite the input file with identification.h5",
                         key="--out", value=str(out))
    return out


def _write_staged(out: Path, write) -> list:
    """``write(folder)`` into a folder staged inside ``out`` (`outputs.staged`): every
    file lands in ``out`` or none does, no link there is written through, other files are
    left alone. Returns the files written, as paths in ``out``."""
    from .. import outputs
    try:
        with outputs.staged(out) as tmp:
            write(tmp)
            names = sorted(p.relative_to(tmp) for p in tmp.rglob("*") if p.is_file())
    except BaseException:
        outputs.undo_root(out)
        raise
    return [out / n for n in names]


def _write_wideband(stored, ident, out: Path, h5file, rows, poles_path, base=None) -> list:
    """The wide-band method's stabilization.png and identification.h5 in ``out`` (its
    relative names relative to ``base``, the folder it ends up in)."""
    from ..export.hdf5.identification import write_identification_file
    from ..export.stabilization_plot import plot_stabilization
    manual = ident.diagram.selection == "manual"
    png = plot_stabilization(ident.diagram, out / "stabilization.png",
                             title=f"{stored.test}: stabilization diagram of the pooled FRF"
                                   + (", the user's pick" if manual else ""))
    channels = [c["dof_id"] for c in stored.channels if c["role"] == "response"]
    h5 = write_identification_file(out / "identification.h5", ident, source=h5file,
                                   test=stored.test, run_numbers=[r.run for r in stored.runs],
                                   channels=channels, rows=rows, units=ROW_UNITS,
                                   poles_file=poles_path, base=base)
    return [png, h5]


def _refuse_survey(path) -> None:
    """A modal survey's file is not re-identified here: its identification pools the
    whole FRF matrix with the survey's own settings, which `hammerlab run` reruns from the
    config the file names (its ``config_file`` attribute)."""
    from ..errors import InputError
    from ..export.hdf5.survey import is_survey_file
    if not is_survey_file(path):
        return
    import h5py
    try:
        with h5py.File(path, "r") as f:
            config = str(f.attrs.get("config_file", "survey"))
    except OSError:
        config = "survey"
    raise InputError(f"is a modal survey's file; a survey is re-identified by running it "
                     f"again: hammerlab run {config}", file=str(path))


@click.command()
@click.argument("h5file", metavar="FILE.h5|MEASURED", type=click.Path(dir_okay=False))
@click.option("--method", type=click.Choice(["polymax", "peaks"]), default="polymax",
              show_default=True, help="Wide-band pLSCF (stabilization, automatic selection) "
                                      "or the paper's peak picking.")
@click.option("--band", default=None, metavar="LOW,HIGH",
              help="Identification band with units, e.g. 20Hz,1100Hz [default: the test's].")
@click.option("--max-order", type=click.IntRange(4, 200), default=60, show_default=True,
              help="Highest pLSCF model order of the stabilization diagram.")
@click.option("--select", default=None, metavar="F1,F2,...",
              help="The user's pick, frequencies with units, e.g. 140.3Hz,142.4Hz: each picks "
                   "the stabilization diagram's pole of a stable column nearest to it "
                   "(within half its half-power band or 3 lines), and exactly these modes "
                   "are identified (refined by maximum likelihood) instead of the automatic "
                   "selection.")
@click.option("--poles", "poles_path", default=None, metavar="POLES.csv",
              help="The user's pick as a CSV file of starting poles, columns frequency_hz "
                   "and damping_ratio (or 'frequency [Hz]' and 'damping [%]'; modes.csv "
                   "itself qualifies), one pole per row; exactly these modes are identified.")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default=None,
              help="Folder for modes.csv, stabilization.png and identification.h5 "
                   "[default: OUT/<test>_identify/ beside the results folder OUT/<test>/ of "
                   "FILE, else FILE_identify/ next to FILE].")
@click.option("--config", "config_path", default=None, metavar="STAGE.yaml",
              type=click.Path(dir_okay=False),
              help="A measured file's model (a stage config or a shipped name): each mode's "
                   "model partner, the MAC matrix and rigid-body labels at the DOFs "
                   "--geometry places on it, or without --geometry at the nodes that lie "
                   "at the stage's points or its survey geometry's (within 1 mm).")
@click.option("--geometry", "geometry_path", default=None, metavar="G.yaml",
              type=click.Path(dir_okay=False),
              help="A measured file's geometry (docs/measured.md): node positions and "
                   "frames for a CSV or NumPy set.")
@click.option("--exp-window", "exp_window", default=None, metavar="TAU",
              help="A measured file's exponential window time constant with its unit, "
                   "e.g. 0.5s (removed from every pole) [default: none].")
@click.option("--averages", type=click.IntRange(1, 100000), default=None,
              help="A measured file's number of averages, with its coherence the fit's "
                   "weights [default: 'N averages' in the FRFs' ID line 2, else unit "
                   "weights].")
@FORMAT
def identify(h5file, method, band, max_order, select, poles_path, out_dir, config_path,
             geometry_path, exp_window, averages, fmt):
    """Re-identify the modes of a stored test: per run, then mean and std over the runs.

    Prints the modes and writes modes.csv and, for polymax, stabilization.png and
    identification.h5 (the result, the selection and the user's pick). --select or
    --poles replace the automatic selection by the user's pick; the rows say
    selection auto or manual. The input file is never modified.

    A measured FRF set (a universal file, or a CSV or .npz set with --geometry) is
    identified the same way (a roving hammer with several fixed accelerometers as one
    poly-reference identification, the hit DOFs as outputs); it also writes shapes.csv
    and synthesis.csv, and with --config the model partners, mac.csv and rigid-body
    labels at the nodes --geometry places, or that lie at the stage's survey points
    (docs/measured.md).
    """
    from ..export.hdf5 import read_result
    from ..export.tables import write_rows
    from ..errors import InputError
    from .. import outputs
    from ..measured import is_measured
    if is_measured(h5file):
        return _identify_measured(h5file, method, band, max_order, select, poles_path,
                                  out_dir, config_path, geometry_path, exp_window, averages,
                                  fmt)
    for opt, v in (("--config", config_path), ("--geometry", geometry_path),
                   ("--exp-window", exp_window), ("--averages", averages)):
        if v is not None:
            raise InputError("is for a measured file; a result file has its own",
                             key=opt, value=v)
    _refuse_survey(h5file)
    stored = read_result(h5file)
    if stored.store == "summary":
        raise InputError("a file of store mode summary holds no FRFs to identify (a "
                         "campaign with store: frf or full keeps them)", file=str(h5file),
                         key="/@store", value="summary")
    sec = stored.section_attrs
    default = (float(sec.get("min_frequency_hz", 20.0)), float(sec.get("max_frequency_hz",
                                                                        sec["bandwidth_hz"])))
    band_hz = _band(band, default)
    select_hz, poles_rad_s, describe = _user_pick(select, poles_path, method, band_hz)
    out = _out_folder(out_dir, h5file)
    outputs.prepare_root(out)
    from ..identification.manual import PickError
    try:
        rows, ident = identify_stored(stored, method, band_hz, max_order, select_hz=select_hz,
                                      poles_rad_s=poles_rad_s)
    except PickError as exc:
        outputs.undo_root(out)
        raise describe(exc) from None
    cols = [k for k, _ in COLUMNS] + ["method", "selection"]

    def write(tmp):
        write_rows(tmp / "modes.csv", cols, rows)
        if ident is not None:
            _write_wideband(stored, ident, tmp, h5file,
                            [{k: r[k] for k in cols} for r in rows], poles_path, base=out)
    written = _write_staged(out, write)
    if fmt == "json":
        click.echo(to_json(rows))
    elif fmt == "table":
        from .run import mode_table
        click.echo(mode_table(rows, COLUMNS, one_frf=sum(c["role"] == "response"
                                                         for c in stored.channels) == 1))
    else:
        click.echo(emit(rows, COLUMNS, fmt))
    for p in written:
        click.echo(f"wrote {p}", err=True)


def _exp_tau(text):
    from .. import units
    from ..errors import InputError
    if text is None:
        return None
    try:
        tau = units.parse(text, "time")
    except units.UnitError as exc:
        raise InputError(str(exc), key="--exp-window", value=text) from None
    if not tau > 0:
        raise InputError("must be positive", key="--exp-window", value=text)
    return tau


def _load_model(config_path):
    """(stage with its measurement points, its modes) of ``--config``, or None."""
    if config_path is None:
        return None
    from ..configio import resolve_config
    from ..measured.model import with_measurement_points
    from ..structure.config import load_stage
    from ..structure.modal import modes as solve
    from ..structure.model import assemble
    stage = load_stage(resolve_config(config_path, "stage", key="--config"))
    return with_measurement_points(stage), solve(assemble(stage))


def _placed_model(loaded, geometry, frfs, path, config_path):
    """(stage, modes, geometry) of a loaded model and a measured set: ``--geometry``, or
    else the nodes placed at the stage's points by their positions
    (`measured.model.place_by_position`); None without a model."""
    from ..errors import InputError
    from ..measured.model import AT_POINT_M, place_by_position
    if loaded is None:
        return None, None
    stage, modes = loaded
    if geometry is not None:
        return (stage, modes, geometry), None
    placed = place_by_position(frfs, stage, source=str(path))
    if placed is None:
        raise InputError(f"no node of the file is at a point of the model or of its "
                         f"measurement geometry (within {AT_POINT_M * 1e3:g} mm): give "
                         "--geometry naming the nodes' points or bodies", file=str(path),
                         key="--config", value=config_path)
    n = len({d.node for d in frfs.channels})
    note = (f"{len(placed.nodes)} of the {n} nodes placed at points of {stage.name} by "
            f"their positions (within {AT_POINT_M * 1e3:g} mm)")
    return (stage, modes, placed), note


def _identify_measured(path, method, band, max_order, select, poles_path, out_dir,
                       config_path, geometry_path, exp_window, averages, fmt):
    """`identify` of a measured file (module doc)."""
    from .. import outputs
    from ..errors import InputError
    from ..export.tables import write_rows
    from ..identification.manual import PickError
    from ..measured import read_measured
    from ..measured.geometry import load_measured_geometry
    from ..measured.identify import identify_measured
    geometry = load_measured_geometry(geometry_path) if geometry_path else None
    tau = _exp_tau(exp_window)
    loaded = _load_model(config_path)
    frfs = read_measured(path, geometry, n_averages=averages)
    model, placed_note = _placed_model(loaded, geometry, frfs, path, config_path)
    if frfs.exp_window_tau_s is not None:
        if tau is not None:
            raise InputError("the file holds time records: the exponential window is the "
                             "processing's own", key="--exp-window", value=exp_window)
        tau = frfs.exp_window_tau_s
    if method == "peaks" and frfs.pooled.coherence is None:
        raise InputError("peak picking needs the coherence and the number of averages "
                         "(--averages); the file gives none, use --method polymax",
                         file=str(path), key="--method", value=method)
    f = frfs.frequency_hz
    band_hz = _band(band, (float(f[1]), float(f[-1])))
    select_hz, poles_rad_s, describe = _user_pick(select, poles_path, method, band_hz)
    out = _out_folder(out_dir, path)
    outputs.prepare_root(out)
    try:
        found = identify_measured(frfs, method=method, band_hz=band_hz, max_order=max_order,
                                  exp_window_tau_s=tau, select_hz=select_hz,
                                  poles_rad_s=poles_rad_s, model=model)
    except PickError as exc:
        outputs.undo_root(out)
        raise describe(exc) from None
    rows = found.rows
    columns = COLUMNS + ([("shape_label", "shape (rigid-body fit)")] if model else [])
    cols = [k for k, _ in columns] + ["method", "selection"]
    labels = frfs.channel_labels

    def write(tmp):
        write_rows(tmp / "modes.csv", cols, rows)
        shape_rows = [{"mode": r + 1, "frequency_hz": rows[r]["frequency_hz"],
                       "dof": labels[c], "real": float(found.shapes[c, r].real),
                       "imag": float(found.shapes[c, r].imag)}
                      for r in range(found.shapes.shape[1]) for c in range(len(labels))]
        write_rows(tmp / "shapes.csv", ["mode", "frequency_hz", "dof", "real", "imag"],
                   shape_rows)
        if found.synthesis is not None:
            syn = found.synthesis
            write_rows(tmp / "synthesis.csv", ["dof", "reference", "correlation",
                                               "error_pct"],
                       [{"dof": labels[c], "reference": ref,
                         "correlation": float(syn.correlation[c, k]),
                         "error_pct": float(syn.error_pct[c, k])}
                        for c in range(len(labels))
                        for k, ref in enumerate(frfs.reference_labels)])
            _write_measured_wideband(frfs, found, tmp, path, rows,
                                     [k for k, _ in COLUMNS] + ["method", "selection"],
                                     poles_path, base=out)
        cmp = found.comparison
        if cmp is not None and cmp.mac is not None:
            fm = model[1].frequency_hz
            write_rows(tmp / "mac.csv", ["mode", "frequency_hz", "model_mode",
                                         "model_mode_hz", "mac"],
                       [{"mode": i + 1, "frequency_hz": rows[i]["frequency_hz"],
                         "model_mode": j + 1, "model_mode_hz": float(fm[j]),
                         "mac": float(cmp.mac[i, j])}
                        for i in range(cmp.mac.shape[0]) for j in range(cmp.mac.shape[1])
                        if not model[1].rigid[j]])
    written = _write_staged(out, write)
    if fmt == "json":
        click.echo(to_json(rows))
    else:
        click.echo(emit(rows, columns, fmt))
    for note in frfs.notes + ((placed_note,) if placed_note else ()):
        click.echo(f"note: {note}", err=True)
    if found.synthesis is not None:
        c = found.synthesis.correlation
        click.echo(f"synthesis: correlation {float(np.min(c)):.4f} .. {float(np.max(c)):.4f} "
                   f"over {c.size} FRFs", err=True)
    for p in written:
        click.echo(f"wrote {p}", err=True)


def _write_measured_wideband(frfs, found, out, path, rows, cols, poles_path,
                             base=None) -> list:
    from ..export.hdf5.identification import write_identification_file
    from ..export.stabilization_plot import plot_stabilization
    ident = found.identification
    manual = ident.diagram.selection == "manual"
    name = Path(path).name
    png = plot_stabilization(ident.diagram, out / "stabilization.png",
                             title=f"{name}: stabilization diagram of the measured FRF"
                                   + (", the user's pick" if manual else ""))
    h5 = write_identification_file(out / "identification.h5", ident, source=str(path),
                                   test=Path(path).stem,
                                   run_numbers=list(range(1, len(frfs.runs) + 1)),
                                   channels=frfs.channel_labels,
                                   rows=[{k: r[k] for k in cols} for r in rows],
                                   units=ROW_UNITS, poles_file=poles_path, base=base)
    return [png, h5]


def register(cli_group):
    cli_group.add_command(identify)
