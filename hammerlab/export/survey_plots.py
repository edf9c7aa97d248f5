"""The survey's figures: MAC and AutoMAC matrices, and every mode on the wireframe.

Each figure is drawn from plain arrays (`ShapeView`, matrices and labels), so that
``hammerlab run survey`` (from the result) and ``hammerlab report survey.h5`` (from the
file alone, `view_from_stored`) draw the same figure. Matplotlib through
`matplotlib.figure.Figure` (the Agg canvas), never pyplot.

A mode is drawn from its rigid-body fit: the fitted motion of each body's reference
point moves every point of the body by ``u + theta x (p - c)``
(`structure.inertia.point_jacobian`), so the whole wireframe moves even where a
component was not measured (the measured DOFs are marked). Each mode is shown in the two
of the three projections (top x-y, front x-z, side y-z) in which its points move most,
undeformed in grey and deformed in colour, the largest displacement drawn as
DISPLAY_FRACTION of the stage's size.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from ..structure.inertia import point_jacobian

__all__ = ["ShapeView", "DISPLAY_FRACTION", "PROJECTIONS", "point_motion", "measured_motion",
           "views_for",
           "view_from_result", "view_from_stored", "plot_mac", "plot_shapes",
           "plot_reciprocity", "plot_frf_overview",
           "frf_overview_figure"]

DPI = 110
#: the largest displacement of a drawn mode, as a fraction of the stage's extent
DISPLAY_FRACTION = 0.08
#: the projections: name, the two global axes drawn
PROJECTIONS = (("top (x-y)", (0, 1)), ("front (x-z)", (0, 2)), ("side (y-z)", (1, 2)))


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


def views_for(u: np.ndarray) -> list[int]:
    """The two projections (indices into PROJECTIONS) in which the displacements ``u``
    (n_pts, 3) move most (sum of squared in-plane components)."""
    energy = [float(np.sum(u[:, list(ax)] ** 2)) for _, ax in PROJECTIONS]
    return sorted(np.argsort(energy)[::-1][:2].tolist())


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


def _draw_projection(ax, view: ShapeView, u: np.ndarray, which: int) -> None:
    name, (i, j) = PROJECTIONS[which]
    s = _scale(view, u)
    for seg in _segments(view, view.xyz_m):
        ax.plot(1e3 * seg[:, i], 1e3 * seg[:, j], color="0.7", lw=0.8, ls="--")
    moved = view.xyz_m + s * u
    for seg in _segments(view, moved):
        ax.plot(1e3 * seg[:, i], 1e3 * seg[:, j], color="tab:red", lw=1.2)
    for b in range(len(view.body_names)):
        k = [n for n, bb in enumerate(view.point_body) if bb == b]
        if not k:
            continue
        ax.plot(1e3 * moved[k, i], 1e3 * moved[k, j], "o", ms=3,
                color=_BODY_COLOURS[b % len(_BODY_COLOURS)])
    ax.set_title(name, fontsize=8)
    axes = "xyz"
    ax.set_xlabel(f"{axes[i]} [mm]", fontsize=7)
    ax.set_ylabel(f"{axes[j]} [mm]", fontsize=7)
    ax.tick_params(labelsize=6)
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, lw=0.3, alpha=0.5)


def plot_shapes(view: ShapeView, path) -> Path:
    """``shapes.png``: every mode, undeformed (grey, dashed) and deformed (red) on the
    wireframe, in the two projections that show its motion (module doc)."""
    n = len(view.mode_titles)
    cols = 2                                  # modes per row, two projections each
    rows = max(1, int(np.ceil(n / cols)))
    fig = Figure(figsize=(13, 2.9 * rows + 0.6), dpi=DPI, layout="constrained")
    if n == 0:
        ax = fig.subplots(1, 1)
        ax.text(0.5, 0.5, "no mode identified", ha="center", va="center")
        ax.set_axis_off()
    else:
        sub = fig.subfigures(rows, cols, squeeze=False)
        for m in range(rows * cols):
            sf = sub[m // cols, m % cols]
            if m >= n:
                continue
            u = point_motion(view, m)
            axs = sf.subplots(1, 2)
            for ax, w in zip(axs, views_for(u)):
                _draw_projection(ax, view, u, w)
            sf.suptitle(view.mode_titles[m], fontsize=8)
    fig.suptitle(f"{view.title}: measured mode shapes (rigid-body fit of the measured DOFs; "
                 f"grey: undeformed, red: deformed, largest motion "
                 f"{100 * DISPLAY_FRACTION:.0f} % of the stage's size)", fontsize=9)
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
