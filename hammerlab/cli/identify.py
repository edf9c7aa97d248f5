"""`hammerlab identify FILE.h5`: re-identify a stored test's modes (wide-band or peaks)."""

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


def identify_stored(stored, method: str, band_hz, max_order: int):
    """(rows, TestIdentification or None) for a `read_result` of a test file.

    The modes are those `hammerlab run` reports with the same method (`virtual_test.
    summary`: `estimates_from_identification`, `estimates_from_peak_lists`). Each mode's
    model partner is the one `hammerlab run` names (`comparison.matching`'s rule): by MAC
    over the channels where the wide-band shape spans 3 or more of them (`channel_rows`),
    by frequency otherwise; its doubt is `hammerlab run`'s (`summary.estimate_doubt`,
    `summary.shared_partner`)."""
    from ..comparison.matching import partner_from_arrays
    from ..frf.estimators import FRFEstimate
    from ..identification.peaks import pick_peaks
    from ..identification.testwide import identify_test
    from ..virtual_test.summary import (estimate_doubt, estimates_from_identification,
                                        estimates_from_peak_lists, shared_partner)
    sec = stored.section_attrs
    tau = float(sec["exponential_tau_s"])
    tau = tau if np.isfinite(tau) else None
    runs = [r.frf for r in stored.runs]
    av = stored.average
    n_avg = sum(r.n_averages for r in runs)
    gff = av["Gff"] if "Gff" in av else np.mean([r.Gff for r in runs], axis=0)
    pooled = FRFEstimate(av["frequency_hz"], av["H1"], av["H2"], av["coherence"], gff,
                         av.get("Gyy", np.mean([r.Gyy for r in runs], axis=0)),
                         av.get("Gfy", np.mean([r.Gfy for r in runs], axis=0)), n_avg)
    channels = [c["dof_id"] for c in stored.channels if c["role"] == "response"]
    ident = None
    if method == "polymax":
        ident = identify_test(runs, pooled, band_hz=band_hz, exp_window_tau_s=tau,
                              max_order=max_order)
        found = estimates_from_identification(ident)
    else:
        prom = float(sec.get("prominence_db", 3.0))
        coh = float(sec.get("min_coherence", 0.9))
        found = estimates_from_peak_lists(
            [[pick_peaks(r.frequency_hz, r.H1[c], r.coherence[c], f_min_hz=band_hz[0],
                         f_max_hz=band_hz[1], prominence_db=prom, min_coherence=coh,
                         exp_window_tau_s=tau) for r in runs] for c in range(len(channels))])
    found = sorted(found, key=lambda e: e.frequency_hz)
    modes = stored.model["modes"]
    fm = np.asarray(modes["frequency_hz"])
    shape_rows = channel_rows(stored, channels) if len(channels) >= 3 else None
    part = [partner_from_arrays(fm, modes["rigid"], modes["shapes"], e.frequency_hz,
                                shape=e.shape, shape_rows=shape_rows) for e in found]
    doubts = shared_partner([estimate_doubt(fm, modes["rigid"], modes["shapes"], e,
                                            shape_rows) for e in found], part, found)
    rows = []
    for e, j, d in zip(found, part, doubts):
        near = j is not None
        rows.append({"frequency_hz": float(e.frequency_hz),
                     "frequency_hz_std": float(e.frequency_hz_std),
                     "damping_ratio": float(e.damping_ratio),
                     "damping_ratio_std": float(e.damping_ratio_std),
                     "mpc": None if e.mpc is None else float(e.mpc), "n_runs": int(e.n_runs),
                     "channel": channels[e.channel], "method": method,
                     "model_mode": j + 1 if near else None,
                     "model_mode_hz": float(fm[j]) if near else None,
                     "model_error_hz": float(e.frequency_hz - fm[j]) if near else None,
                     "model_mode_label": str(modes["label"][j]) if near else None,
                     "doubtful": d.doubtful, "doubt": d.text})
    return rows, ident


@click.command()
@click.argument("h5file", metavar="FILE.h5", type=click.Path(dir_okay=False))
@click.option("--method", type=click.Choice(["polymax", "peaks"]), default="polymax",
              show_default=True, help="Wide-band pLSCF (stabilization, automatic selection) "
                                      "or the paper's peak picking.")
@click.option("--band", default=None, metavar="LOW,HIGH",
              help="Identification band with units, e.g. 20Hz,1100Hz [default: the test's].")
@click.option("--max-order", type=click.IntRange(4, 200), default=60, show_default=True,
              help="Highest pLSCF model order of the stabilization diagram.")
@click.option("--out", "out_dir", type=click.Path(file_okay=False), default=None,
              help="Folder for modes.csv and stabilization.png [default: FILE_identify/].")
@FORMAT
def identify(h5file, method, band, max_order, out_dir, fmt):
    """Re-identify the modes of a stored test: per run, then mean and std over the runs.

    Prints the modes and writes modes.csv and (polymax) stabilization.png.
    """
    from ..export.hdf5 import read_result
    from ..export.tables import write_rows
    from .. import outputs
    stored = read_result(h5file)
    if stored.store == "summary":
        from ..errors import InputError
        raise InputError("a file of store mode summary holds no FRFs to identify (a "
                         "campaign with store: frf or full keeps them)", file=str(h5file),
                         key="/@store", value="summary")
    sec = stored.section_attrs
    default = (float(sec.get("min_frequency_hz", 20.0)), float(sec.get("max_frequency_hz",
                                                                        sec["bandwidth_hz"])))
    band_hz = _band(band, default)
    out = Path(out_dir) if out_dir else Path(h5file).with_name(Path(h5file).stem + "_identify")
    outputs.prepare_root(out)
    rows, ident = identify_stored(stored, method, band_hz, max_order)
    cols = [k for k, _ in COLUMNS] + ["method"]
    write_rows(out / "modes.csv", cols, rows)
    written = [out / "modes.csv"]
    if ident is not None:
        from ..export.stabilization_plot import plot_stabilization
        written.append(plot_stabilization(ident.diagram, out / "stabilization.png",
                                          title=f"{stored.test}: stabilization diagram of "
                                                f"the pooled FRF"))
    if fmt == "json":
        click.echo(to_json(rows))
    else:
        click.echo(emit(rows, COLUMNS, fmt))
    for p in written:
        click.echo(f"wrote {p}", err=True)


def register(cli_group):
    cli_group.add_command(identify)
