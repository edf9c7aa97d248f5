"""Testlab-style stabilization diagram of an `Identification`, drawn from its stored data.

Every pole of every model order is a marker at (natural frequency, order), Testlab's
letters for its class against the previous order (`hammerlab.identification.stabilization`):
``o`` new, ``f`` stable in frequency, ``d`` in frequency and damping, ``s`` in frequency,
damping and participation vector. The selected modes are red vertical lines with their
frequency and damping. The mode indicator (sum of |H|, or the CMIF curves with several
references) is drawn on a twin logarithmic axis, in (m/s^2)/N.

A user's pick (``selection == "manual"``, `hammerlab.identification.manual`) is marked: a
triangle on the top edge at each frequency picked (or given pole), a ring around the
diagram pole each pick took, and the modes' lines are labelled "picked mode".
"""

from __future__ import annotations

from pathlib import Path

from ..identification.classes import DAMPING, FREQUENCY, NEW, STABILITY_NAMES, VECTOR

__all__ = ["plot_stabilization", "draw_stabilization", "stabilization_view"]

_STYLE = {  # class: (colour, label); the marker is the class's letter (STABILITY_NAMES)
    NEW: ("0.65", "new pole"),
    FREQUENCY: ("tab:blue", "stable frequency"),
    DAMPING: ("tab:orange", "stable frequency + damping"),
    VECTOR: ("tab:green", "stable frequency + damping + vector"),
}


def letter_marker(letter: str):
    """The marker ``"$<letter>$"`` (an italic letter), built without mathtext's parser.

    The plotting child otherwise builds mathtext's parser for these four markers alone
    (70-80 ms). The glyph is the one mathtext draws: DejaVu Sans Oblique, the italic face
    of its default font set. The outline equals mathtext's up to a translation (measured:
    1e-15). It is centred on its extents and scaled to a largest side of 1, as matplotlib
    does for a text marker, and undoes the scaling matplotlib applies to a path marker.
    The pixels are those of the mathtext marker (tested)."""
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


def draw_stabilization(ax, identification, *, title: str | None = None):
    """Draw the diagram of ``identification`` on a matplotlib axes; returns the twin axes of
    the mode indicator."""
    idf = identification
    f1, f2 = idf.settings.band_hz
    fn = idf.pole_frequency_hz
    inband = (fn >= f1) & (fn <= f2)
    for code, (colour, label) in _STYLE.items():
        letter = STABILITY_NAMES[code]
        m = inband & (idf.pole_stability == code)
        ax.scatter(fn[m], idf.pole_order[m], marker=letter_marker(letter), s=22, color=colour,
                   linewidths=0.3, label=f"{letter}  {label} ({int(m.sum())})")
    manual = getattr(idf, "selection", "auto") == "manual"
    for r in range(idf.n_modes):
        ax.axvline(idf.frequency_hz[r], color="tab:red", lw=0.8, alpha=0.7,
                   label=("picked mode" if manual else "selected mode") if r == 0 else None)
        ax.annotate(f"{idf.frequency_hz[r]:.1f} Hz\n{100 * idf.damping_ratio[r]:.2f} %",
                    (idf.frequency_hz[r], 1.0), xycoords=("data", "axes fraction"),
                    xytext=(0, 2), textcoords="offset points", ha="center", va="bottom",
                    fontsize=6, color="tab:red", rotation=90)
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
    ax.legend(lines + l2, labels + lab2, loc="lower right", fontsize=7, framealpha=0.85)
    s = idf.settings
    window = (f"exponential window {s.exp_window_tau_s:g} s removed"
              if s.exp_window_tau_s else "no exponential window")
    ax.set_title(title or f"Stabilization diagram, pLSCF orders {s.min_order}-{s.max_order}, "
                 f"{s.weighting} weighting, {window}; {idf.n_modes} modes "
                 f"{'picked by the user' if manual else 'selected'}",
                 fontsize=9, pad=34, y=1.0)   # y given: no title search
    return twin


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
        damping_ratio=idf.damping_ratio, n_modes=idf.n_modes,
        selection=idf.selection, pick_hz=idf.pick_hz, pick_pole_index=idf.pick_pole_index,
        indicator_frequency_hz=idf.indicator_frequency_hz,
        mode_indicator=idf.mode_indicator, indicator_kind=idf.indicator_kind,
        settings=SimpleNamespace(band_hz=tuple(s.band_hz), min_order=s.min_order,
                                 max_order=s.max_order, weighting=s.weighting,
                                 exp_window_tau_s=s.exp_window_tau_s))


def plot_stabilization(identification, path, *, title: str | None = None) -> Path:
    """Write the stabilization diagram of ``identification`` to the PNG ``path``."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=(11, 6.5))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    draw_stabilization(ax, identification, title=title)
    # fixed margins in inches (tight_layout measures every text first): order axis left,
    # mode indicator axis right, the selected modes' labels and the title on top
    fig.subplots_adjust(left=0.7 / 11, right=1 - 0.85 / 11, bottom=0.55 / 6.5,
                        top=1 - 0.85 / 6.5)
    path = Path(path)
    from .plots import PNG
    fig.savefig(path, dpi=110, **PNG)
    return path

