"""What `hammerlab correlate` and `hammerlab compare` write.

correlate: ``correlation.csv`` (one row per mode of A and per unpaired mode of B, units in
the column names), ``mac.csv`` (the MAC of every mode pair over the shared DOFs),
``mac.png`` (the MAC matrix, the pairs marked), and with a stage model
``modal_table.csv`` (the paper's Table 2 against the data set, `pairing.table_rows`).

compare: ``compare.csv`` (the correlation rows of every source against the first, with
the two sources named), ``compare.html`` (the sources, the pairs with their differences
and combined std, the FRFs overlaid: ``frf_<k>.png`` per DOF pair the sources share,
magnitude in dB re 1 (m/s^2)/N against Hz, at most `MAX_FRF_FIGURES`; for campaigns ``distribution_<k>.png`` per
mode, every source's values side by side). Every file is written atomically.
"""

from __future__ import annotations

import csv
import html
import io
from pathlib import Path

import numpy as np

from ..atomic import atomic_path

__all__ = ["CORRELATION_COLUMNS", "MAC_COLUMNS", "TABLE_COLUMNS", "write_csv",
           "write_correlation", "write_compare", "plot_mac", "frf_pairs"]

#: (key, header with unit) of correlation.csv and the terminal table
CORRELATION_COLUMNS = [
    ("mode_a", "mode A [-]"), ("frequency_a_hz", "frequency A [Hz]"),
    ("frequency_a_hz_std", "std A [Hz]"), ("damping_a", "damping A [1]"),
    ("damping_a_std", "damping std A [1]"), ("doubtful_a", "doubtful A"),
    ("mode_b", "mode B [-]"), ("frequency_b_hz", "frequency B [Hz]"),
    ("frequency_b_hz_std", "std B [Hz]"), ("damping_b", "damping B [1]"),
    ("damping_b_std", "damping std B [1]"), ("doubtful_b", "doubtful B"),
    ("mac", "MAC [1]"), ("shared_dofs", "shared DOFs [-]"),
    ("difference_hz", "A - B [Hz]"), ("difference_hz_std", "combined std [Hz]"),
    ("difference_pct", "A - B [%]"), ("n_std", "|A - B| / std [1]"),
    ("damping_difference", "damping A - B [1]"),
    ("damping_difference_std", "damping combined std [1]"),
    ("label_a", "label A"), ("label_b", "label B")]
MAC_COLUMNS = [("mode_a", "mode A [-]"), ("frequency_a_hz", "frequency A [Hz]"),
               ("mode_b", "mode B [-]"), ("frequency_b_hz", "frequency B [Hz]"),
               ("mac", "MAC [1]"), ("paired", "paired")]
TABLE_COLUMNS = [("table_row", "row"), ("table_shape", "mode shape (paper)"),
                 ("table_simulation_hz", "paper simulation [Hz]"),
                 ("table_experiment_hz", "paper experiment [Hz]"),
                 ("model_mode", "model mode [-]"), ("model_hz", "model [Hz]"),
                 ("data_mode", "data mode [-]"), ("frequency_hz", "matched [Hz]"),
                 ("error_pct", "error vs experiment [%]"),
                 ("error_sim_pct", "error vs simulation [%]"),
                 ("shape_agrees", "shape agrees")]
#: the most FRF figures one page shows (a survey shares dozens of DOF pairs)
MAX_FRF_FIGURES = 24
#: the compare page's pair table
PAGE_COLUMNS = [("mode_a", "mode A [-]"), ("frequency_a_hz", "frequency A [Hz]"),
                ("frequency_a_hz_std", "std A [Hz]"), ("mode_b", "mode B [-]"),
                ("frequency_b_hz", "frequency B [Hz]"), ("frequency_b_hz_std", "std B [Hz]"),
                ("mac", "MAC [1]"), ("difference_hz", "A - B [Hz]"),
                ("difference_hz_std", "combined std [Hz]"), ("n_std", "|A - B| / std [1]"),
                ("damping_difference", "damping A - B [%]"),
                ("damping_difference_std", "damping combined std [%]")]


def _cell(v):
    if v is None:
        return ""
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (float, np.floating)):
        return "" if not np.isfinite(v) else repr(float(v))
    return str(v)


def write_csv(path, columns, rows) -> Path:
    """``rows`` (dicts) as CSV with the ``columns``' headers (key, header with unit),
    written atomically."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([h for _, h in columns])
    for r in rows:
        w.writerow([_cell(r.get(k)) for k, _ in columns])
    with atomic_path(path) as tmp:
        Path(tmp).write_text(buf.getvalue(), encoding="utf-8")
    return Path(path)


def _figure(width_in, height_in):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=(width_in, height_in))
    FigureCanvasAgg(fig)
    return fig


def _save(fig, path) -> Path:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=100)
    return Path(path)


def plot_mac(corr, path) -> Path:
    """The MAC matrix of A's modes (rows) against B's (columns), 0..1, the pairs boxed,
    the axes labelled with each mode's number and frequency in Hz."""
    mac = corr.mac
    fig = _figure(7.5, 6.0)
    ax = fig.add_subplot(1, 1, 1)
    if mac is None or not mac.size:
        ax.text(0.5, 0.5, "no shared DOF: no MAC", ha="center", va="center")
        ax.set_axis_off()
        return _save(fig, path)
    im = ax.imshow(mac, vmin=0.0, vmax=1.0, cmap="viridis", origin="lower", aspect="auto")
    fig.colorbar(im, ax=ax, label="MAC [1]")
    for i, j in corr.pairs:
        ax.add_patch(_box(i, j))
    a, b = corr.a, corr.b
    ax.set_yticks(range(a.n_modes))
    ax.set_yticklabels([f"{m}: {f:.1f}" for m, f in zip(a.mode_numbers, a.frequency_hz)],
                       fontsize=7)
    ax.set_xticks(range(b.n_modes))
    ax.set_xticklabels([f"{m}: {f:.1f}" for m, f in zip(b.mode_numbers, b.frequency_hz)],
                       fontsize=7, rotation=90)
    ax.set_ylabel(f"A: {a.label}, mode: frequency [Hz]")
    ax.set_xlabel(f"B: {b.label}, mode: frequency [Hz]")
    ax.set_title(f"MAC over {len(corr.shared.dof_ids)} shared DOFs "
                 f"(pairs boxed, paired by {corr.by})", fontsize=9)
    fig.tight_layout()
    return _save(fig, path)


def _box(i, j):
    from matplotlib.patches import Rectangle
    return Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, ec="red", lw=1.5)


def mac_rows(corr) -> list:
    if corr.mac is None:
        return []
    pairs = set(corr.pairs)
    a, b = corr.a, corr.b
    return [{"mode_a": a.mode_numbers[i], "frequency_a_hz": float(a.frequency_hz[i]),
             "mode_b": b.mode_numbers[j], "frequency_b_hz": float(b.frequency_hz[j]),
             "mac": float(corr.mac[i, j]), "paired": (i, j) in pairs}
            for i in range(a.n_modes) for j in range(b.n_modes)]


def write_correlation(corr, out, table=None) -> list:
    """correlation.csv, mac.csv, mac.png and (``table`` rows given) modal_table.csv in
    ``out``; the paths written."""
    out = Path(out)
    written = [write_csv(out / "correlation.csv", CORRELATION_COLUMNS, corr.rows),
               write_csv(out / "mac.csv", MAC_COLUMNS, mac_rows(corr)),
               plot_mac(corr, out / "mac.png")]
    if table:
        written.append(write_csv(out / "modal_table.csv", TABLE_COLUMNS, table))
    return written


# --------------------------------------------------------------------------- compare

def frf_pairs(sources) -> list:
    """``[(output id, reference id, [(source index, output index, reference index,
    sign)])]``: every DOF pair of the first source with FRFs that other sources share
    (`pairing.same_dof` on the outputs and the references, or by reciprocity,
    ``H_ij = H_ji``, the first's output on the other's reference and the first's
    reference on its output: a roving-hammer file read as hit / accelerometer against a
    test read as accelerometer / hammer), in the first's order."""
    with_frf = [k for k, s in enumerate(sources) if s.frf is not None]
    if not with_frf:
        return []
    first = sources[with_frf[0]].frf
    out = []
    for o in range(len(first.outputs)):
        for r in range(len(first.references)):
            members = [(with_frf[0], o, r, 1.0)]
            for k in with_frf[1:]:
                g = sources[k].frf
                hit = _shared_pair(first, o, r, g)
                if hit is None:
                    swapped = _shared_pair(first, o, r, g, reciprocal=True)
                    hit = None if swapped is None else (swapped[1], swapped[0], swapped[2])
                if hit is not None:
                    members.append((k, *hit))
            if len(members) > 1 or len(with_frf) == 1:
                out.append((first.outputs[o], first.references[r], members))
    return out


def _shared_pair(first, o, r, g, *, reciprocal=False):
    """(index on ``g``'s side of ``first``'s output, of its reference, sign) of the first
    pair of ``g`` at the same DOFs as ``first``'s output ``o`` and reference ``r``; with
    ``reciprocal`` ``g``'s references are matched with the output, its outputs with the
    reference. None when ``g`` has no such pair."""
    from .pairing import same_dof
    a = (g.references, g.reference_positions_m, g.reference_directions) if reciprocal \
        else (g.outputs, g.output_positions_m, g.output_directions)
    b = (g.outputs, g.output_positions_m, g.output_directions) if reciprocal \
        else (g.references, g.reference_positions_m, g.reference_directions)
    for i in range(len(a[0])):
        so = same_dof(first.outputs[o], first.output_positions_m[o],
                      first.output_directions[o], a[0][i], a[1][i], a[2][i])
        if so is None:
            continue
        for j in range(len(b[0])):
            sr = same_dof(first.references[r], first.reference_positions_m[r],
                          first.reference_directions[r], b[0][j], b[1][j], b[2][j])
            if sr is not None:
                return i, j, so * sr
    return None


def _db(H):
    with np.errstate(divide="ignore"):
        return 20 * np.log10(np.maximum(np.abs(H), 1e-300))


def plot_frfs(sources, pair, path) -> Path:
    """The FRFs of one shared DOF pair, every source's overlaid: magnitude in dB re
    1 (m/s^2)/N against frequency in Hz."""
    out_id, ref_id, members = pair
    fig = _figure(9.0, 4.0)
    ax = fig.add_subplot(1, 1, 1)
    for k, o, r, _ in members:
        g = sources[k].frf
        ax.plot(g.frequency_hz, _db(g.H[o, r]), lw=1.0,
                label=f"{sources[k].label}: {g.outputs[o]} / {g.references[r]}")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("|H| [dB re 1 (m/s^2)/N]")
    ax.set_title(f"accelerance {out_id} / {ref_id}", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, path)


def plot_distribution(sources, name, path) -> Path:
    """One mode's values over each campaign's cases side by side (box and points, Hz),
    and each other source's mode that pairs with the (first) campaign's mean
    (`pairing.pair_modes` by frequency) as a point with its std bar."""
    from .pairing import pair_modes
    fig = _figure(6.0, 3.5)
    ax = fig.add_subplot(1, 1, 1)
    means = [float(np.mean(s.distributions[name])) for s in sources if name in s.distributions]
    for k, s in enumerate(sources):
        if name in s.distributions:
            v = np.asarray(s.distributions[name], float)
            ax.boxplot([v], positions=[k], widths=0.5)
            ax.plot(np.full(v.size, k), v, ".", alpha=0.5)
        elif means and s.n_modes:
            # the source's mode that pairs with the campaign's mean (the house gate)
            pairs = pair_modes([means[0]], s.frequency_hz)
            if pairs:
                j = pairs[0][1]
                sd = s.frequency_hz_std[j]
                ax.errorbar([k], [s.frequency_hz[j]], yerr=[sd if np.isfinite(sd) else 0.0],
                            fmt="o", capsize=4)
    ax.set_xticks(range(len(sources)))
    ax.set_xticklabels([s.label for s in sources], fontsize=7)
    ax.set_ylabel("frequency [Hz]")
    ax.set_title(f"{name}: distribution over the cases", fontsize=9)
    fig.tight_layout()
    return _save(fig, path)


def _html_table(rows, columns) -> str:
    head = "".join(f"<th>{html.escape(h)}</th>" for _, h in columns)
    body = []
    for r in rows:
        cls = " class='doubtful'" if r.get("doubtful_a") or r.get("doubtful_b") else ""
        cells = []
        for k, _ in columns:
            v = r.get(k)
            if isinstance(v, float) and np.isfinite(v):
                text = f"{v:.6g}"
                cells.append(f"<td class='num'>{text}</td>")
            else:
                cells.append(f"<td>{html.escape(_cell(v))}</td>")
        body.append(f"<tr{cls}>" + "".join(cells) + "</tr>")
    return f"<div class='table'><table><tr>{head}</tr>\n" + "\n".join(body) + "</table></div>"


def _percent(rows) -> list:
    out = []
    for r in rows:
        r = dict(r)
        for k in ("damping_difference", "damping_difference_std"):
            if r.get(k) is not None:
                r[k] = 100.0 * r[k]
        out.append(r)
    return out


def write_compare(sources, correlations, out) -> list:
    """compare.csv, compare.html and its figures in ``out`` (module doc);
    ``correlations`` the `pairing.Correlation` of every later source against the
    first. Returns the paths written."""
    from ..export.index_page import STYLE
    out = Path(out)
    rows = []
    for c in correlations:
        for r in c.rows:
            rows.append({"source_a": c.a.label, "source_b": c.b.label, "paired_by": c.by, **r})
    cols = [("source_a", "source A"), ("source_b", "source B"), ("paired_by", "paired by")] \
        + CORRELATION_COLUMNS
    written = [write_csv(out / "compare.csv", cols, rows)]
    src_rows = [{"label": s.label, "kind": s.kind, "path": s.path, "modes": s.n_modes,
                 "dofs": len(s.dof_ids), "frf": "yes" if s.frf is not None else "no"}
                for s in sources]
    parts = ["<h2>Sources</h2>", _html_table(src_rows, [
        ("label", "source"), ("kind", "kind"), ("path", "file"), ("modes", "modes [-]"),
        ("dofs", "shape DOFs [-]"), ("frf", "FRFs")])]
    for c in correlations:
        n_pairs = len(c.pairs)
        parts.append(f"<h2>{html.escape(c.a.label)} (A) against {html.escape(c.b.label)} "
                     f"(B): {n_pairs} pairs</h2><p>Paired one-to-one by {c.by} "
                     f"({len(c.shared.dof_ids)} shared DOFs); differences A - B with the "
                     "combined std sqrt(std A^2 + std B^2) of the sides that have one. "
                     f"Unpaired: {c.a.n_modes - n_pairs} modes of A, "
                     f"{c.b.n_modes - n_pairs} of B (in compare.csv).</p>")
        paired = [r for r in c.rows if r["mode_a"] is not None and r["mode_b"] is not None]
        parts.append(_html_table(_percent(paired), PAGE_COLUMNS))
    pairs = frf_pairs(sources)
    if pairs:
        parts.append("<h2>FRFs overlaid</h2>")
    if len(pairs) > MAX_FRF_FIGURES:
        parts.append(f"<p>The first {MAX_FRF_FIGURES} of {len(pairs)} shared DOF pairs "
                     "(in the first source's order).</p>")
        pairs = pairs[:MAX_FRF_FIGURES]
    for k, pair in enumerate(pairs, start=1):
        p = plot_frfs(sources, pair, out / f"frf_{k}.png")
        written.append(p)
        parts.append(f"<figure><img src='{p.name}' alt='FRF {html.escape(pair[0])} / "
                     f"{html.escape(pair[1])}'><figcaption>{html.escape(pair[0])} / "
                     f"{html.escape(pair[1])}: |H| [dB re 1 (m/s^2)/N] against frequency "
                     "[Hz]</figcaption></figure>")
    names = [n for s in sources for n in s.distributions]
    names = list(dict.fromkeys(names))
    if names:
        parts.append("<h2>Campaign distributions</h2>")
    for k, name in enumerate(names, start=1):
        p = plot_distribution(sources, name, out / f"distribution_{k}.png")
        written.append(p)
        parts.append(f"<figure><img src='{p.name}' alt='{html.escape(name)}'>"
                     f"<figcaption>{html.escape(name)} [Hz]</figcaption></figure>")
    title = "hammerlab compare: " + ", ".join(s.label for s in sources)
    page = (f"<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'><title>"
            f"{html.escape(title)}</title><style>{STYLE}</style></head><body>\n"
            f"<h1>{html.escape(title)}</h1>\n" + "\n".join(parts) + "\n</body></html>\n")
    with atomic_path(out / "compare.html") as tmp:
        Path(tmp).write_text(page, encoding="utf-8")
    written.insert(1, out / "compare.html")
    return written
