"""Testlab-style stabilization diagram of an `Identification`, drawn from its stored data.

Every pole of every model order is a marker at (natural frequency, order), Testlab's
letters for its class against the previous order (`hammerlab.identification.stabilization`):
``o`` new, ``f`` stable in frequency, ``d`` in frequency and damping, ``s`` in frequency,
damping and participation vector. The selected modes are red vertical lines with their
frequency and damping, labelled above the diagram: where neighbouring modes' labels would
overprint, the labels are spread sideways (measured with the renderer, `spread_labels`)
and joined to their line by a short leader. The legend is under the axes, clear of the
poles. The mode indicator (sum of |H|, or the CMIF curves with several
references) is drawn on a twin logarithmic axis, in (m/s^2)/N.

With one FRF (one response, one reference) the participation vector is a single number, so
the vector check is trivially passed: the diagram then shows no ``s`` class, its poles are
drawn as ``d`` and the legend says the vector check does not apply (`n_frfs`).

A user's pick (``selection == "manual"``, `hammerlab.identification.manual`) is marked: a
triangle on the top edge at each frequency picked (or given pole), a ring around the
diagram pole each pick took, and the modes' lines are labelled "picked mode".
"""

from __future__ import annotations

from pathlib import Path

from ..identification.classes import DAMPING, FREQUENCY, NEW, STABILITY_NAMES, VECTOR

__all__ = ["plot_stabilization", "stabilization_figure", "draw_stabilization", "stabilization_view",
           "spread_labels", "text_box", "LABEL_GID", "n_frfs", "ONE_FRF_NOTE"]

#: the legend's note on the vector class of a single FRF
ONE_FRF_NOTE = "vector check n/a: one FRF"

#: the gid of the selected modes' labels (the tests find them by it)
LABEL_GID = "mode-label"
#: how far the labels stand above the axes, in points (room for the leaders)
LABEL_RISE_PT = 10.0

_STYLE = {  # class: (colour, label); the marker is the class's letter (STABILITY_NAMES)
    NEW: ("0.65", "new pole"),
    FREQUENCY: ("tab:blue", "stable frequency"),
    DAMPING: ("tab:orange", "stable frequency + damping"),
    VECTOR: ("tab:green", "stable frequency + damping + vector"),
}


def letter_marker(letter: str):
    """The marker ``"$<letter>$"`` (an italic letter), built without mathtext's parser.

    The plotting child would otherwise build mathtext's parser for these four markers
    alone (docs/performance.md). The glyph is the one mathtext draws: DejaVu Sans Oblique,
    the italic face of its default font set, whose outline is mathtext's up to a
    translation. It is centred on its extents and scaled to a largest side of 1, as
    matplotlib does for a text marker, and undoes the scaling matplotlib applies to a path
    marker. The pixels are those of the mathtext marker (tests/test_formatting.py)."""
    import numpy as np
    from matplotlib.font_manager import FontProperties
    from matplotlib.markers import MarkerStyle
    from matplotlib.textpath import TextPath
    from matplotlib.transforms import Affine2D
    path = TextPath((0, 0), letter, prop=FontProperties("DejaVu Sans:italic"))
    box = path.get_extents()
    side = max(box.width, box.height)
    text_like = Affine2D().translate(-box.xmin - 0.5 * box.width,
                                     -box.ymin - 0.5 * box.height).scale(1.0 / side)
    path_scale = 0.5 / np.max(np.abs(path.vertices))        # MarkerStyle's, for a path
    return MarkerStyle(path, transform=Affine2D().scale(1.0 / path_scale) + text_like)


def n_frfs(identification) -> int | None:
    """The number of FRFs the identification fitted (outputs x references), from its
    ``n_frfs`` or its residues' shape; None where neither is known."""
    n = getattr(identification, "n_frfs", None)
    if n is not None:
        return int(n)
    res = getattr(identification, "residues", None)
    if res is None or getattr(res, "ndim", 0) < 2:
        return None
    return int(res.shape[0] * res.shape[1])


def draw_stabilization(ax, identification, *, title: str | None = None):
    """Draw the diagram of ``identification`` on a matplotlib axes; returns the twin axes of
    the mode indicator."""
    import numpy as np
    idf = identification
    f1, f2 = idf.settings.band_hz
    fn = idf.pole_frequency_hz
    inband = (fn >= f1) & (fn <= f2)
    stability = np.asarray(idf.pole_stability)
    one_frf = n_frfs(idf) == 1
    if one_frf:                          # a one-number vector is always "stable"
        stability = np.where(stability == VECTOR, DAMPING, stability)
    for code, (colour, label) in _STYLE.items():
        if one_frf and code == VECTOR:
            continue
        if one_frf and code == DAMPING:
            label = f"{label} ({ONE_FRF_NOTE})"
        letter = STABILITY_NAMES[code]
        m = inband & (stability == code)
        ax.scatter(fn[m], idf.pole_order[m], marker=letter_marker(letter), s=22, color=colour,
                   linewidths=0.3, label=f"{letter}  {label} ({int(m.sum())})")
    manual = getattr(idf, "selection", "auto") == "manual"
    mode_labels = []
    for r in range(idf.n_modes):
        ax.axvline(idf.frequency_hz[r], color="tab:red", lw=0.8, alpha=0.7,
                   label=("picked mode" if manual else "selected mode") if r == 0 else None)
        mode_labels.append(ax.annotate(
            f"{idf.frequency_hz[r]:.1f} Hz\n{100 * idf.damping_ratio[r]:.2f} %",
            (idf.frequency_hz[r], 1.0), xycoords=("data", "axes fraction"),
            xytext=(0, LABEL_RISE_PT), textcoords="offset points", ha="center", va="bottom",
            fontsize=6, color="tab:red", rotation=90, gid=LABEL_GID,
            arrowprops={"arrowstyle": "-", "color": "tab:red", "lw": 0.5, "alpha": 0.7,
                        "shrinkA": 0, "shrinkB": 0, "relpos": (0.5, 0.0)}))
    if manual:
        _mark_picks(ax, idf)
    ax.set_xlim(f1, f2)
    ax.set_ylim(0, idf.settings.max_order + 1)
    ax.set_xlabel("Frequency [Hz]")
    ax.set_ylabel("Model order [-]")
    twin = ax.twinx()
    kind = idf.indicator_kind
    for k, curve in enumerate(idf.mode_indicator):
        name = "sum |H|" if kind == "sum" else f"CMIF singular value {k + 1}"
        twin.semilogy(idf.indicator_frequency_hz, curve, color="k", lw=0.8 if k == 0 else 0.6,
                      alpha=1.0 if k == 0 else 0.6, label=name)
    from .frfplot import log_decades
    log_decades(twin.yaxis)
    twin.set_ylabel("Mode indicator [(m/s^2)/N]" if kind == "sum"
                    else "CMIF singular values [(m/s^2)/N]")
    lines, labels = ax.get_legend_handles_labels()
    l2, lab2 = twin.get_legend_handles_labels()
    fig = ax.figure
    ax.legend(lines + l2, labels + lab2, loc="lower center", fontsize=7, framealpha=0.85,
              ncol=4, bbox_to_anchor=(0.5, 0.04 / fig.get_figheight()),
              bbox_transform=fig.transFigure)
    s = idf.settings
    window = (f"exponential window {s.exp_window_tau_s:g} s removed"
              if s.exp_window_tau_s else "no exponential window")
    ax.set_title(title or f"Stabilization diagram, pLSCF orders {s.min_order}-{s.max_order}, "
                 f"{s.weighting} weighting, {window}; {idf.n_modes} modes "
                 f"{'picked by the user' if manual else 'selected'}",
                 fontsize=9, pad=56, y=1.0)   # y given: no title search
    spread_labels(ax, mode_labels)
    return twin


def text_box(text, renderer):
    """The display box of ``text`` itself (an annotation's without its leader line)."""
    from matplotlib.text import Annotation, Text
    if isinstance(text, Annotation):
        text.update_positions(renderer)
    return Text.get_window_extent(text, renderer)


def spread_labels(ax, labels, gap_px: float = 1.5) -> None:
    """Move the mode labels (annotations over the top edge of ``ax``, in any order)
    sideways just enough that no two boxes overlap: labels that would overlap form a
    group laid side by side, centred on the mean of their modes, and kept inside the axes'
    width; groups that then meet merge. Each label keeps its leader to its own line. The
    boxes are measured with the renderer, so call this with the axes at their final size
    and limits."""
    import numpy as np
    if not labels:
        return
    from .frfplot import renderer_of
    fig = ax.figure
    renderer = renderer_of(fig)
    pt = fig.dpi / 72.0
    order = sorted(range(len(labels)), key=lambda i: labels[i].xy[0])
    x = np.array([ax.transData.transform((labels[i].xy[0], 0.0))[0] for i in order])
    w = np.array([text_box(labels[i], renderer).width + gap_px for i in order])
    lo, hi = ax.bbox.x0, ax.bbox.x1

    def place(group):
        total = w[group].sum()
        start = float(np.mean(x[group])) - total / 2
        start = min(max(start, lo - w[group[0]] / 2), hi + w[group[-1]] / 2 - total)
        return start + np.cumsum(w[group]) - w[group] / 2

    groups = [[k] for k in range(len(order))]
    while True:
        centres = [place(g) for g in groups]
        meet = next((k for k in range(len(groups) - 1)
                     if centres[k][-1] + w[groups[k][-1]] / 2
                     > centres[k + 1][0] - w[groups[k + 1][0]] / 2), None)
        if meet is None:
            break
        groups[meet:meet + 2] = [groups[meet] + groups[meet + 1]]
    for g, c in zip(groups, centres):
        for k, cx in zip(g, c):
            labels[order[k]].xyann = ((cx - x[k]) / pt, LABEL_RISE_PT)


def _mark_picks(ax, idf):
    """The user's picks: a triangle on the top edge at each frequency picked, a ring around
    each diagram pole picked."""
    import numpy as np
    pick_hz = np.asarray(idf.pick_hz, float)
    index = np.asarray(idf.pick_pole_index, int)
    ax.scatter(pick_hz, np.full(pick_hz.size, 1.0), marker="v", s=46, color="tab:purple",
               transform=ax.get_xaxis_transform(), clip_on=False, zorder=5,
               label=f"user's pick ({pick_hz.size})")
    clicked = index[index >= 0]
    if clicked.size:
        ax.scatter(idf.pole_frequency_hz[clicked], idf.pole_order[clicked], marker="o", s=120,
                   facecolors="none", edgecolors="tab:purple", linewidths=1.2, zorder=5,
                   label="pole picked")


def stabilization_view(identification):
    """What the diagram shows of an `Identification`, as a plain namespace of arrays and
    numbers (the shape `hdf5.reader.read_identification` gives too): the plotting child
    draws it without importing the identification's numerics to unpickle its classes."""
    from types import SimpleNamespace
    idf, s = identification, identification.settings
    return SimpleNamespace(
        pole_frequency_hz=idf.pole_frequency_hz, pole_order=idf.pole_order,
        pole_stability=idf.pole_stability, frequency_hz=idf.frequency_hz,
        n_frfs=n_frfs(idf),
        damping_ratio=idf.damping_ratio, n_modes=idf.n_modes,
        selection=idf.selection, pick_hz=idf.pick_hz, pick_pole_index=idf.pick_pole_index,
        indicator_frequency_hz=idf.indicator_frequency_hz,
        mode_indicator=idf.mode_indicator, indicator_kind=idf.indicator_kind,
        settings=SimpleNamespace(band_hz=tuple(s.band_hz), min_order=s.min_order,
                                 max_order=s.max_order, weighting=s.weighting,
                                 exp_window_tau_s=s.exp_window_tau_s))


def stabilization_figure(identification, *, title: str | None = None):
    """The stabilization diagram of ``identification`` as a matplotlib `Figure` (Agg)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    width, height, legend = 11.0, 7.3, 0.5
    fig = Figure(figsize=(width, height))
    FigureCanvasAgg(fig)
    # fixed margins in inches (tight_layout measures every text first): order axis left,
    # mode indicator axis right, the selected modes' labels and the title on top, the
    # legend under the frequency axis; set before drawing, since the labels are placed by
    # their rendered size
    fig.subplots_adjust(left=0.7 / width, right=1 - 0.85 / width,
                        bottom=(0.55 + legend) / height, top=1 - 1.15 / height)
    ax = fig.add_subplot(1, 1, 1)
    draw_stabilization(ax, identification, title=title)
    return fig


def plot_stabilization(identification, path, *, title: str | None = None) -> Path:
    """Write the stabilization diagram of ``identification`` to the PNG ``path``."""
    fig = stabilization_figure(identification, title=title)
    path = Path(path)
    from .plots import PNG
    fig.savefig(path, dpi=110, **PNG)
    return path
