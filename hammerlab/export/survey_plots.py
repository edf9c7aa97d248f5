"""The survey's figures: MAC and AutoMAC matrices, and every mode on the wireframe.

Each figure is drawn from plain arrays (`ShapeView`, matrices and labels), so that
``hammerlab run survey`` (from the result) and ``hammerlab report survey.h5`` (from the
file alone, `view_from_stored`) draw the same figure. Matplotlib through
`matplotlib.figure.Figure` (the Agg canvas), never pyplot.

A mode is drawn from its rigid-body fit: the fitted motion of each body's reference
point moves every point of the body by ``u + theta x (p - c)``
(`structure.inertia.point_jacobian`), so the whole wireframe moves even where a
component was not measured (the points with a measured DOF are filled markers). Each
mode has one panel in the isometric view (`view_project`, the view the report's
animation opens in), undeformed in grey and deformed in red, the points in their body's
colour, with the x, y, z triad and a 100 mm scale bar; the largest displacement is drawn
as DISPLAY_FRACTION of the stage's size. The report's animation also moves the measured
complex shape itself (`measured_motion`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from ..structure.inertia import point_jacobian

__all__ = ["ShapeView", "DISPLAY_FRACTION", "point_motion", "measured_motion", "view_project",
           "VIEW_AZIMUTH_DEG", "VIEW_ELEVATION_DEG", "view_from_result", "view_from_stored",
           "plot_mac", "plot_shapes", "plot_reciprocity", "plot_frf_overview",
           "frf_overview_figure"]

DPI = 110
#: the largest displacement of a drawn mode, as a fraction of the stage's extent
DISPLAY_FRACTION = 0.08

@dataclass(frozen=True)
class ShapeView:
    """What the shape figures and the report's animation need (SI, global axes)."""

    title: str
    point_names: tuple
    point_body: tuple                 # body index of each point
    xyz_m: np.ndarray                 # (n_pts, 3) at the pose
    lines: tuple                      # per trace line: tuple of point indices (-1 lifts the pen)
    body_names: tuple
    body_ref_m: np.ndarray            # (n_bodies, 3) reference points (centres of mass)
    mode_titles: tuple
    rigid_q: np.ndarray               # (6 n_bodies, n_modes)
    measured_points: tuple            # the points with a measured DOF (every mode's)
    dof_point: tuple = ()             # point index of each measured DOF
    dof_direction: np.ndarray = None  # (n_dofs, 3) unit vector of each measured DOF
    shapes: np.ndarray = None         # (n_dofs, n_modes) measured shapes, complex


#: the view the animations open in: azimuth and elevation (deg) of the isometric view
VIEW_AZIMUTH_DEG = 45.0
VIEW_ELEVATION_DEG = float(np.degrees(np.arcsin(1 / np.sqrt(3))))


def view_project(xyz, centre, azimuth_deg: float, elevation_deg: float) -> np.ndarray:
    """(n, 3) global coordinates (m) -> (n, 2) screen coordinates (m, y up) of the view
    from azimuth ``a`` and elevation ``e``, the rule of the page's script: relative to
    ``centre``, ``h = x cos a - y sin a``, ``d = x sin a + y cos a`` (towards the viewer),
    ``up = z cos e - d sin e``. At a = 45 deg, e = asin(1/sqrt 3) it is the isometric view
    (`isometric`, up to a scale)."""
    p = np.asarray(xyz, float) - np.asarray(centre, float)
    a, e = np.radians(azimuth_deg), np.radians(elevation_deg)
    h = p[:, 0] * np.cos(a) - p[:, 1] * np.sin(a)
    d = p[:, 0] * np.sin(a) + p[:, 1] * np.cos(a)
    return np.column_stack([h, p[:, 2] * np.cos(e) - d * np.sin(e)])


def point_motion(view: ShapeView, mode: int) -> np.ndarray:
    """(n_pts, 3) displacement of every point in a mode from its body's fitted rigid
    motion: ``J(p - c) q_b`` (`structure.inertia.point_jacobian`)."""
    q = view.rigid_q[:, mode]
    out = np.zeros((len(view.point_names), 3))
    for k, (b, p) in enumerate(zip(view.point_body, view.xyz_m)):
        out[k] = point_jacobian(p - view.body_ref_m[b]) @ q[6 * b:6 * b + 6]
    return out


def measured_motion(view: ShapeView, mode: int) -> np.ndarray:
    """(n_pts, 3) complex motion of every point in a mode as measured: the sum over the
    point's measured DOFs of the shape's component times the DOF's direction (a point
    moves only along its measured directions; a point without one stays still). Its
    real part at phase ``w t`` is ``Re(U e^{i w t})``."""
    out = np.zeros((len(view.point_names), 3), complex)
    if view.shapes is None:
        return out
    psi = np.asarray(view.shapes)[:, mode]
    for k, d, v in zip(view.dof_point, np.asarray(view.dof_direction, float), psi):
        if k >= 0:
            out[k] += v * d
    return out


def _scale(view: ShapeView, u: np.ndarray) -> float:
    extent = float(np.max(np.ptp(view.xyz_m, axis=0)))
    peak = float(np.max(np.linalg.norm(u, axis=1))) if u.size else 0.0
    return DISPLAY_FRACTION * extent / peak if peak > 0 else 0.0


def view_from_result(result) -> ShapeView:
    """The shape view of a `SurveyResult`."""
    stage = result.stage
    geo = result.spec.geometry
    names = geo.names
    idx = {n: k for k, n in enumerate(names)}
    lines = tuple(tuple(-1 if p is None else idx[p] for p in t.points)
                  for t in geo.trace_lines)
    measured = tuple(sorted({idx[p] for p, _ in result.outputs if p in idx}))
    return ShapeView(
        title=result.spec.name, point_names=names,
        point_body=tuple(stage.body_index(p.body) for p in geo.points),
        xyz_m=np.array([stage.point_position_m(n) for n in names]), lines=lines,
        body_names=tuple(b.name for b in stage.bodies),
        body_ref_m=np.array([stage.reference_m(b.name) for b in stage.bodies]),
        mode_titles=tuple(_mode_title(r) for r in (row.as_dict() for row in result.rows)),
        rigid_q=np.asarray(result.rigid_q), measured_points=measured,
        dof_point=tuple(idx.get(p, -1) for p, _ in result.outputs),
        dof_direction=np.asarray(result.output_directions, float),
        shapes=np.asarray(result.shapes))


def view_from_stored(stored) -> ShapeView:
    """The shape view of a survey file read back (`hdf5.survey.read_survey`)."""
    pts = stored.geometry["points"]
    bodies = stored.model["bodies"]
    bidx = {b["name"]: k for k, b in enumerate(bodies)}
    names = tuple(p["name"] for p in pts)
    node_idx = {int(p["uff_node"]): k for k, p in enumerate(pts)}
    lines: dict = {}
    for row in stored.geometry["trace_lines"]:
        lines.setdefault(row["line"], []).append(-1 if row["node"] == 0
                                                 else node_idx[int(row["node"])])
    measured = {names.index(d["point"]) for d in stored.survey["dofs"] if d["point"] in names}
    return ShapeView(
        title=str(stored.attrs["survey"]), point_names=names,
        point_body=tuple(bidx[p["body"]] for p in pts),
        xyz_m=np.array([[p["x_m"], p["y_m"], p["z_m"]] for p in pts]),
        lines=tuple(tuple(v) for _, v in sorted(lines.items())),
        body_names=tuple(b["name"] for b in bodies),
        body_ref_m=np.array([[b["x_m"], b["y_m"], b["z_m"]] for b in bodies]),
        mode_titles=tuple(_mode_title(r) for r in stored.survey["modes"]),
        rigid_q=np.asarray(stored.survey["shapes"]["rigid_motion"]),
        measured_points=tuple(sorted(measured)),
        dof_point=tuple(names.index(d["point"]) if d["point"] in names else -1
                        for d in stored.survey["dofs"]),
        dof_direction=np.array([[d["dx"], d["dy"], d["dz"]] for d in stored.survey["dofs"]],
                               float).reshape(-1, 3),
        shapes=np.asarray(stored.survey["shapes"]["measured"]))


def _mode_title(row: dict) -> str:
    return (f"mode {row['mode']}: {row['frequency_hz']:.2f} Hz, "
            f"{100 * row['damping_ratio']:.2f} %, {row['label']}")


def _segments(view: ShapeView, xyz: np.ndarray):
    """Polylines (arrays of points) of the trace lines, pen lifts honoured."""
    out = []
    for line in view.lines:
        cur = []
        for k in line:
            if k < 0:
                if len(cur) > 1:
                    out.append(np.array(cur))
                cur = []
            else:
                cur.append(xyz[k])
        if len(cur) > 1:
            out.append(np.array(cur))
    return out


_BODY_COLOURS = ("tab:brown", "tab:blue", "tab:green", "tab:purple", "tab:orange", "tab:red")
#: modes per row of shapes.png
SHAPE_COLUMNS = 3


def _draw_mode(ax, view: ShapeView, u: np.ndarray, title: str) -> None:
    """One mode in the isometric view (`view_project`): the undeformed wireframe in grey
    (dashed), the deformed one in red, each point's marker in its body's colour, filled
    where the point has a measured DOF and hollow where it has none, a 100 mm scale bar
    and the x, y, z triad."""
    centre = 0.5 * (view.xyz_m.min(axis=0) + view.xyz_m.max(axis=0))

    def proj(xyz):
        return 1e3 * view_project(xyz, centre, VIEW_AZIMUTH_DEG, VIEW_ELEVATION_DEG)

    s = _scale(view, u)
    for seg in _segments(view, view.xyz_m):
        p = proj(seg)
        ax.plot(p[:, 0], p[:, 1], color="0.72", lw=0.8, ls="--")
    moved = view.xyz_m + s * u
    for seg in _segments(view, moved):
        p = proj(seg)
        ax.plot(p[:, 0], p[:, 1], color="tab:red", lw=1.3)
    pm = proj(moved)
    measured = set(view.measured_points)
    for k, (x, y) in enumerate(pm):
        c = _BODY_COLOURS[view.point_body[k] % len(_BODY_COLOURS)]
        ax.plot(x, y, "o", ms=4, mec=c, mfc=c if k in measured else "white", mew=1.0)
    lo, hi = pm.min(axis=0), pm.max(axis=0)
    span = float(max(hi - lo))
    o = np.array([lo[0] + 0.1 * span, lo[1] - 0.04 * span])
    for name, axis in zip("xyz", np.eye(3)):
        d = proj(np.array([centre + 0.09 * span * 1e-3 * axis]))[0] - proj(centre[None])[0]
        ax.annotate("", o + d, o, arrowprops=dict(arrowstyle="-|>", lw=0.8, color="0.25"))
        ax.text(*(o + 1.3 * d), name, fontsize=7, ha="center", va="center", color="0.25")
    bar = 100.0
    ax.plot([hi[0] - bar, hi[0]], [o[1], o[1]], color="black", lw=1.5)
    ax.text(hi[0] - bar / 2, o[1] - 0.02 * span, "100 mm", fontsize=6, ha="center", va="top")
    ax.set_title(title, fontsize=8)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_axis_off()


def _legend_handles(view: ShapeView) -> list:
    from matplotlib.lines import Line2D
    h = [Line2D([], [], color="0.72", lw=0.8, ls="--", label="undeformed"),
         Line2D([], [], color="tab:red", lw=1.3, label="deformed (rigid-body fit)")]
    for b, name in enumerate(view.body_names):
        if b in view.point_body:
            c = _BODY_COLOURS[b % len(_BODY_COLOURS)]
            h.append(Line2D([], [], ls="", marker="o", ms=5, mec=c, mfc=c,
                            label=f"point on {name}"))
    h.append(Line2D([], [], ls="", marker="o", ms=5, mec="0.3", mfc="0.3",
                    label="filled: point with a measured DOF"))
    h.append(Line2D([], [], ls="", marker="o", ms=5, mec="0.3", mfc="white",
                    label="hollow: no measured DOF"))
    return h


def plot_shapes(view: ShapeView, path) -> Path:
    """``shapes.png``: one panel per mode in the isometric view, undeformed (grey,
    dashed) and deformed (red) by the mode's rigid-body fit, node markers in their body's
    colour (filled: measured), with a legend and the drawing scale in the title (module
    doc)."""
    n = len(view.mode_titles)
    cols = SHAPE_COLUMNS
    rows = max(1, int(np.ceil(n / cols)))
    height = 3.9 * rows + 1.2
    fig = Figure(figsize=(13, height), dpi=DPI)
    # fixed margins (in inches: the title above, the legend below) rather than a layout
    # engine, which measures every text of every panel to place them
    fig.subplots_adjust(left=0.01, right=0.99, top=1 - 1.0 / height, bottom=0.55 / height,
                        wspace=0.04, hspace=0.12)
    axs = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    if n == 0:
        axs[0].text(0.5, 0.5, "no mode identified", ha="center", va="center")
    for m, ax in enumerate(axs):
        if m >= n:
            ax.set_axis_off()
            continue
        _draw_mode(ax, view, point_motion(view, m), view.mode_titles[m])
    extent = float(np.max(np.ptp(view.xyz_m, axis=0))) if len(view.xyz_m) else 0.0
    fig.legend(handles=_legend_handles(view), loc="lower center",
               ncol=min(7, 2 + len(view.body_names) + 2), fontsize=8, frameon=False)
    fig.suptitle(f"{view.title}: measured mode shapes (each body's rigid-body fit of the "
                 f"measured DOFs), isometric view, x, y, z the global axes\n"
                 f"geometry to scale (bar: 100 mm); displacements not to scale: the largest "
                 f"drawn as {100 * DISPLAY_FRACTION:.0f} % of the stage's "
                 f"{1e3 * extent:.0f} mm", fontsize=9)
    fig.savefig(path)
    return Path(path)


def plot_mac(matrix, row_labels, col_labels, path, *, title: str, xlabel: str,
             ylabel: str) -> Path:
    """A MAC matrix (values 0..1) as a coloured grid with its values written in."""
    M = np.asarray(matrix, float)
    nr, nc = M.shape if M.ndim == 2 else (0, 0)
    fig = Figure(figsize=(max(5.0, 0.42 * nc + 3.2), max(4.0, 0.36 * nr + 2.2)), dpi=DPI,
                 layout="constrained")
    ax = fig.subplots(1, 1)
    if nr == 0 or nc == 0:
        ax.text(0.5, 0.5, "no modes", ha="center", va="center")
        ax.set_axis_off()
    else:
        im = ax.imshow(M, vmin=0, vmax=1, cmap="Blues", aspect="auto")
        for i in range(nr):
            for j in range(nc):
                if M[i, j] >= 0.05:
                    ax.text(j, i, f"{M[i, j]:.2f}", ha="center", va="center", fontsize=6,
                            color="white" if M[i, j] > 0.6 else "black")
        ax.set_xticks(range(nc), col_labels, rotation=90, fontsize=6)
        ax.set_yticks(range(nr), row_labels, fontsize=6)
        fig.colorbar(im, ax=ax, label="MAC [-]", shrink=0.8)
    ax.set_xlabel(xlabel, fontsize=8)
    ax.set_ylabel(ylabel, fontsize=8)
    ax.set_title(title, fontsize=9)
    fig.savefig(path)
    return Path(path)


def plot_reciprocity(rec, magnitudes, path, *, title: str) -> Path:
    """A reciprocal pair (`frf.checks.Reciprocity`): |H_ij| and |H_ji| overlaid (log,
    (m/s^2)/N) with the modes marked, their level difference [dB] with the tolerance band
    (lines with low coherence hatched), and both coherences [-]."""
    f = rec.frequency_hz
    fig = Figure(figsize=(9.0, 7.0), dpi=DPI, layout="constrained")
    ax_m, ax_d, ax_c = fig.subplots(3, 1, sharex=True, height_ratios=[3, 2, 1.3])
    a, b = magnitudes
    ax_m.semilogy(f, a, lw=1.0, color="#1f77b4",
                  label=f"H({rec.dof_i} / {rec.dof_j})")
    ax_m.semilogy(f, b, lw=1.0, ls="--", color="#d62728",
                  label=f"H({rec.dof_j} / {rec.dof_i})")
    ax_m.set_ylabel("|H| [(m/s^2)/N]")
    ax_m.legend(fontsize=7, loc="lower right")
    ax_m.set_title(title, fontsize=9, pad=14)
    d = np.where(np.isfinite(rec.difference_db), rec.difference_db, np.nan)
    ax_d.plot(f, d, lw=0.9, color="black", label="20 log10(|H_ij| / |H_ji|)")
    ax_d.axhspan(-rec.tolerance_db, rec.tolerance_db, color="#2ca02c", alpha=0.15,
                 label=f"+-{rec.tolerance_db:g} dB")
    ax_d.plot(f[rec.differs], d[rec.differs], ".", ms=2.5, color="#d62728",
              label=f"outside, coherence >= {rec.min_coherence:g}")
    ax_d.set_ylabel("difference [dB]")
    ax_d.legend(fontsize=7, loc="upper right")
    lim = float(np.nanmax(np.abs(d))) if np.isfinite(d).any() else 1.0
    ax_d.set_ylim(-min(max(lim, 2.0), 30) * 1.1, min(max(lim, 2.0), 30) * 1.1)
    ax_c.plot(f, rec.coherence_ij, lw=0.8, color="#1f77b4")
    ax_c.plot(f, rec.coherence_ji, lw=0.8, ls="--", color="#d62728")
    ax_c.axhline(rec.min_coherence, color="grey", lw=0.6, ls=":")
    ax_c.set_ylim(0, 1.05)
    ax_c.set_ylabel("coherence [-]")
    ax_c.set_xlabel("frequency [Hz]")
    for lo, hi in rec.spans(rec.low_coherence):
        for ax in (ax_d, ax_c):
            ax.axvspan(lo - 0.25, hi + 0.25, facecolor="none", edgecolor="grey",
                       hatch="///", lw=0)
    for m in rec.at_modes:
        for ax in (ax_m, ax_d, ax_c):
            ax.axvline(m.frequency_hz, color="grey", lw=0.5, ls=":")
        ax_m.annotate(f"{m.mode}", (m.frequency_hz, 1.0), xycoords=("data", "axes fraction"),
                      fontsize=6, ha="center", va="bottom")
    for ax in (ax_m, ax_d, ax_c):
        ax.grid(True, which="both", lw=0.3, alpha=0.5)
    fig.savefig(path)
    return Path(path)


def plot_frf_overview(frequency_hz, H1, coherence, band_hz, path, **kw) -> Path:
    """Draw `frf_overview_figure` (same arguments, keywords) into ``path``."""
    frf_overview_figure(frequency_hz, H1, coherence, band_hz, **kw).savefig(path)
    return Path(path)


def frf_overview_figure(frequency_hz, H1, coherence, band_hz, *, title: str,
                        indicator_hz=None, indicator=None, mode_hz=()) -> Figure:
    """The survey's FRFs at a glance, over the analysis band: every |H| overlaid (thin)
    with their sum (the sum of |H| over all FRFs, bold), the complex mode indicator
    (CMIF: the singular values of the FRF matrix per line, as the identification stored
    it; its peaks are the modes), and the coherence of every FRF as a map (FRF x
    frequency, colour 0..1), with the identified modes marked. ``H1`` and ``coherence``
    (outputs x references x lines), (m/s^2)/N and 1."""
    f = np.asarray(frequency_hz, float)
    sel = (f >= band_hz[0]) & (f <= band_hz[1])
    H = np.abs(np.asarray(H1)).reshape(-1, f.size)[:, sel]
    C = np.asarray(coherence, float).reshape(-1, f.size)[:, sel]
    fb = f[sel]
    fig = Figure(figsize=(10.0, 9.0), dpi=DPI, layout="constrained")
    ax_h, ax_m, ax_c = fig.subplots(3, 1, sharex=True, height_ratios=[3, 2, 2])
    for row in H:
        ax_h.semilogy(fb, row, lw=0.3, color="0.6", alpha=0.6)
    ax_h.semilogy(fb, H.sum(axis=0), lw=1.3, color="tab:blue",
                  label=f"sum of |H| over the {H.shape[0]} FRFs")
    ax_h.plot([], [], lw=0.6, color="0.6", label="each FRF")
    ax_h.set_ylabel("|H| [(m/s^2)/N]")
    ax_h.legend(fontsize=7, loc="lower right")
    ax_h.set_title(title, fontsize=10)
    if indicator is not None and indicator_hz is not None and np.size(indicator):
        ind = np.atleast_2d(np.asarray(indicator, float))
        cmif = ind.shape[0] > 1             # one curve: the identification's sum of |H|
        for k, curve in enumerate(ind):
            ax_m.semilogy(indicator_hz, curve, lw=0.9, color=f"C{k}",
                          label=f"singular value {k + 1}" if cmif else "sum of |H|")
        ax_m.legend(fontsize=7, loc="lower right")
        ax_m.set_ylabel(("CMIF" if cmif else "mode indicator") + " [(m/s^2)/N]")
    else:
        ax_m.text(0.5, 0.5, "no mode indicator stored", transform=ax_m.transAxes,
                  ha="center", va="center")
    im = ax_c.imshow(C, aspect="auto", origin="lower", vmin=0, vmax=1, cmap="viridis",
                     extent=(fb[0], fb[-1], 0.5, C.shape[0] + 0.5), interpolation="nearest")
    fig.colorbar(im, ax=ax_c, label="coherence [-]", shrink=0.9)
    ax_c.set_ylabel("FRF (output x reference) [-]")
    ax_c.set_xlabel("frequency [Hz]")
    for fm in mode_hz:
        if band_hz[0] <= fm <= band_hz[1]:
            for ax in (ax_h, ax_m):
                ax.axvline(fm, color="tab:red", lw=0.5, ls=":")
    for ax in (ax_h, ax_m):
        ax.grid(True, which="both", lw=0.3, alpha=0.5)
    return fig
