"""The FRF figure, one style for `hammerlab run` and `hammerlab report`.

Both commands build an `FRFView` (from the result object, or from the HDF5 file alone) and
draw it with `draw_frf`: |H1| (log) over phase over coherence, Testlab's layout, with

* the runs (thin, translucent) and the pooled average (thick);
* the exact noise-free expectation of H1 (dashed, on top, so it stays visible where the
  measurement lies on it);
* the identified modes (the summary's mean over runs), labelled without overprinting: each
  label is measured with the renderer and put at the first of a list of offsets around its
  marker where its box meets no other label and no marker (`clear_of`);
* the FRF synthesised from the identified model (modes, background poles and residual
  terms; `identification.synthesis`) over the identification band, magnitude and phase,
  dash-dot in `SYNTHESIS_COLOR`, its legend ``synthesis (N modes + residuals)`` (with the
  correlation and error when one channel is drawn); with peak picking, which has no
  model, the legend says there is no synthesis;
* the paper's Table 2 rows (experiment column) as vertical lines, matched rows solid, the
  row numbers staggered on three levels so neighbours (964, 972, 1003 Hz) stay legible;
* the usable band: grey where the force autospectrum is more than `FORCE_DROP_DB` below
  its level on the first lines (the hammer tip no longer excites the structure; the rubber
  tip's first zero is at 1.5 kHz), hatched in the coherence panel where the coherence is
  below the test's threshold; the analysis band (where modes are identified) between
  dashed lines;
* the legend below the axes, in a band of the figure of its own, so it covers no data;
* phase wrapped to +-180 deg with the line broken at each wrap (no vertical "barcode"),
  or unwrapped on request.

Matplotlib is used through `matplotlib.figure.Figure` (the Agg canvas), never pyplot.
Titles are placed with an explicit ``y=1.0`` (where matplotlib's automatic placement puts
them when no tick labels are on top): without it matplotlib measures every tick label of
the axes at each draw to look for top labels (docs/performance.md). The pixels are the
same; hammerlab's figures all do this: frf, force and stabilization.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..frf.estimators import FORCE_DROP_DB, usable_force

__all__ = ["FORCE_DROP_DB", "FRFView", "build_frf_view", "usable_force", "phase_deg",
           "draw_frf", "SYNTHESIS_COLOR", "SYNTHESIS_STYLE", "NO_SYNTHESIS_TEXT",
           "clear_of", "marker_boxes", "renderer_of", "LEGEND_HEIGHT_IN"]

RUN_ALPHA = 0.4
CHANNEL_COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")
#: the synthesis's line: a colour no channel has, dash-dot, over the measured H1
SYNTHESIS_COLOR = "#c51b7d"
SYNTHESIS_STYLE = {"color": SYNTHESIS_COLOR, "ls": "-.", "lw": 1.0, "zorder": 4}
NO_SYNTHESIS_TEXT = "no synthesis: peak picking fits each peak alone, not a modal model"


@dataclass(frozen=True)
class FRFView:
    """What an FRF figure shows (units: Hz, (m/s^2)/N)."""

    test: str
    title: str
    reference: str                   # force reference point id
    channels: tuple                  # response point ids
    frequency_hz: np.ndarray
    average_h1: np.ndarray           # channels x lines, pooled over runs
    coherence: np.ndarray            # channels x lines, pooled
    gff: np.ndarray                  # lines, pooled force autospectrum, N^2/Hz
    n_averages: int
    run_names: tuple = ()
    runs_h1: tuple = ()              # per run: channels x lines
    expected_h1: np.ndarray | None = None
    modes: tuple = ()                # (channel index, frequency Hz) of the identified modes
    table: tuple = ()                # (row, experiment Hz, channels it matched)
    analysis_band_hz: tuple = (0.0, np.inf)
    min_coherence: float = 0.0
    outside_band: tuple = ()         # (channel index, frequency Hz) of unidentified peaks
    method: str = "peaks"
    extra: dict = field(default_factory=dict)
    synthesis: np.ndarray | None = None   # channels x lines, NaN outside the band
    synthesis_label: str = ""        # "synthesis (10 modes + residuals)"
    synthesis_fit: tuple = ()        # per channel (correlation 0..1, error %)


def build_frf_view(*, test: str, description: str, reference: str, channels, frequency_hz,
                   average_h1, coherence, gff, n_averages: int, runs, modes, table,
                   band_hz, min_coherence: float, outside_band, method: str,
                   synthesis=None, expected_h1=None):
    """The `frfplot.FRFView` of a test, from plain inputs: the one builder of the FRF
    figure `hammerlab run` draws from its result (`plots.frf_view`) and `hammerlab report`
    redraws from the file.

    ``channels``: the response point ids; the pooled ``average_h1`` and ``coherence``
    (channels x lines), force autospectrum ``gff`` (N^2/Hz) and averages; ``runs``:
    ``(name, H1)`` per run; ``modes``: ``(channel id, frequency Hz, table row or None)``
    per identified mode (the summary); ``table``: ``(row, experiment Hz)`` per row of
    the paper's table; ``band_hz``: the analysis band; ``outside_band``: ``(channel
    index, Hz)`` of the coherent peaks outside it; ``synthesis``: the pooled FRF's
    `identification.synthesis.Synthesis` (None: peak picking); ``expected_h1``: the
    noise-free H1 (channels x lines), None where it is not known (a file)."""
    dof = list(channels)
    matched: dict = {}
    for ch, _, row in modes:
        if row is not None:
            matched.setdefault(row, set()).add(dof.index(ch))
    syn = synthesis
    return FRFView(
        test=test, title=f"{test}: {description}", reference=reference,
        channels=tuple(dof), frequency_hz=frequency_hz, average_h1=average_h1,
        coherence=coherence, gff=gff, n_averages=int(n_averages),
        run_names=tuple(name for name, _ in runs), runs_h1=tuple(h for _, h in runs),
        expected_h1=expected_h1,
        modes=tuple((dof.index(ch), float(f)) for ch, f, _ in modes),
        table=tuple((row, float(f), frozenset(matched.get(row, ()))) for row, f in table),
        analysis_band_hz=(float(band_hz[0]), float(band_hz[1])),
        min_coherence=float(min_coherence),
        outside_band=tuple((int(c), float(f)) for c, f in outside_band), method=method,
        synthesis=None if syn is None else syn.full_axis(np.size(frequency_hz))[:, 0, :],
        synthesis_label="" if syn is None else syn.label,
        synthesis_fit=() if syn is None else tuple(
            (float(c), float(e)) for c, e in zip(syn.correlation[:, 0], syn.error_pct[:, 0])))


def phase_deg(H, unwrapped: bool = False) -> np.ndarray:
    """Phase in degrees; wrapped to (-180, 180] with NaN inserted where it wraps (so a line
    plot breaks there instead of drawing a vertical stroke), or unwrapped."""
    ph = np.angle(np.asarray(H))
    if unwrapped:
        return np.degrees(np.unwrap(ph))
    deg = np.degrees(ph)
    jump = np.abs(np.diff(deg)) > 180.0
    out = deg.astype(float).copy()
    out[1:][jump] = np.nan
    return out


def _spans(mask: np.ndarray, f: np.ndarray):
    """(start, end) frequency spans where ``mask`` is True."""
    m = np.asarray(mask, bool)
    if not m.any():
        return []
    edges = np.flatnonzero(np.diff(np.concatenate([[0], m.astype(int), [0]])))
    df = f[1] - f[0] if f.size > 1 else 1.0
    return [(f[a] - df / 2, f[b - 1] + df / 2) for a, b in zip(edges[::2], edges[1::2])]


def _label_positions(xs, width_hz: float, n_levels: int = 3):
    """Stagger levels (0 .. n_levels - 1) so labels closer than ``width_hz`` do not
    overlap; ``xs`` increasing."""
    levels, last = [], {}
    for x in xs:
        lvl = next((k for k in range(n_levels) if x - last.get(k, -np.inf) >= width_hz), 0)
        last[lvl] = x
        levels.append(lvl)
    return levels


_SUPERSCRIPT = str.maketrans("-0123456789", "\u207b\u2070\u00b9\u00b2\u00b3\u2074\u2075"
                                            "\u2076\u2077\u2078\u2079")


def decade_label(y: float, pos=None) -> str:
    """``10⁻³`` for a decade (Unicode superscripts, drawn as plain text), "" otherwise.

    matplotlib's default log labels are mathtext (``$10^{-3}$``), which it parses again
    for every new figure (docs/performance.md). The major ticks of a log axis are decades,
    so every one gets its label."""
    if not (y > 0 and np.isfinite(y)):
        return ""
    e = int(round(np.log10(y)))
    return "10" + str(e).translate(_SUPERSCRIPT) if abs(y / 10.0 ** e - 1) < 1e-9 else ""


def log_decades(axis) -> None:
    """Label the decades of a log ``axis`` (an `Axis`) with `decade_label`."""
    from matplotlib.ticker import FuncFormatter
    axis.set_major_formatter(FuncFormatter(decade_label))


def _vlines(ax, xs, *, color, lw: float, ls, alpha: float = 1.0) -> None:
    """Full-height vertical lines at ``xs`` (data) as one collection: the picture of one
    `axvline` each, drawn as one artist instead of a Line2D per line and axes
    (docs/performance.md)."""
    if len(xs):
        ax.vlines(xs, 0.0, 1.0, transform=ax.get_xaxis_transform(), colors=color,
                  linewidths=lw, linestyles=ls, alpha=alpha, zorder=1)


def renderer_of(fig):
    """The renderer ``fig`` is drawn with; a figure made without a canvas (a bare
    `Figure`, whose base canvas cannot draw) is given the Agg canvas its PNG is written
    with."""
    if not hasattr(fig.canvas, "get_renderer"):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        FigureCanvasAgg(fig)
    return fig.canvas.get_renderer()


def clear_of(fig, texts, obstacles=(), *, offsets, within=None, pad_px: float = 1.0):
    """Place each of ``texts`` (annotations, in order) at the first of ``offsets(text)``
    (``xytext`` offsets in points) where its box, grown by ``pad_px``, meets neither the box
    of a text placed before it nor one of ``obstacles`` (display-space `Bbox`es), and lies
    inside ``within`` (a display `Bbox`, or None); where no offset is clear, the first one.
    Boxes are measured with the figure's renderer at its final size and margins, so call
    this once the axes' limits are set. Returns the boxes of the placed texts."""
    renderer = renderer_of(fig)
    placed, fixed = [], list(obstacles)
    for t in texts:
        choices = list(offsets(t))
        for off in choices + [choices[0]]:
            t.xyann = off
            box = t.get_window_extent(renderer).padded(pad_px)
            inside = within is None or (box.x0 >= within.x0 and box.x1 <= within.x1
                                        and box.y0 >= within.y0 and box.y1 <= within.y1)
            if inside and not any(box.overlaps(b) for b in placed + fixed):
                break
        placed.append(box)
    return placed


def marker_boxes(ax, xs, ys, size_pt: float):
    """Display-space boxes of markers of ``size_pt`` (matplotlib's ``ms``) at data ``xs``,
    ``ys`` of ``ax``."""
    from matplotlib.transforms import Bbox
    half = 0.5 * size_pt * ax.figure.dpi / 72.0
    pts = ax.transData.transform(np.column_stack([xs, ys])) if len(xs) else []
    return [Bbox([[x - half, y - half], [x + half, y + half]]) for x, y in pts]


#: the band under the axes that holds the FRF figure's legend
LEGEND_HEIGHT_IN = 0.95


def frf_frame(width_in: float = 10.0, height_in: float = 8.5 + LEGEND_HEIGHT_IN,
              dpi: int = 100):
    """The FRF figure's empty frame: the figure with its fixed margins and the three axes
    (|H1| on a log scale, phase, coherence) sharing the frequency axis."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=(width_in, height_in), dpi=dpi)
    FigureCanvasAgg(fig)
    # fixed margins in inches (a constrained layout measures every text first, at each
    # draw): tick labels left, title and table-row labels on top
    fig.subplots_adjust(left=0.85 / width_in, right=1 - 0.2 / width_in,
                        bottom=(0.55 + LEGEND_HEIGHT_IN) / height_in,
                        top=1 - 0.85 / height_in,
                        hspace=0.25 / ((height_in - LEGEND_HEIGHT_IN) / 3.0))
    axes = fig.subplots(3, 1, sharex=True, height_ratios=[3, 1.4, 1.2])
    axes[0].set_yscale("log")
    return fig, tuple(axes)


def warm_frame(frame, x_hi: float = 1600.0) -> None:
    """Draw an empty `frf_frame` once over typical limits, so that its tick objects exist
    before the data do (matplotlib keeps an axis's ticks from one draw to the next, and
    making them is a large part of the FRF figure, docs/performance.md). The plotting
    child does this while it waits for its job. Limits and autoscaling are given back as
    they were; the figure drawn in it afterwards has the pixels of one drawn in a fresh
    frame (tested)."""
    fig, (ax_m, ax_p, ax_c) = frame
    ax_m.set_ylim(1e-4, 10.0)
    ax_c.set_xlim(0.0, x_hi)
    log_decades(ax_m.yaxis)
    fig.canvas.draw()
    for ax in (ax_m, ax_p, ax_c):
        ax.set_autoscale_on(True)
        ax.relim()


def _synthesis_legend(view: FRFView, chans) -> str:
    """``synthesis (N modes + residuals)``, with its correlation and error when one channel
    is drawn."""
    label = view.synthesis_label or "synthesis"
    if len(chans) == 1 and len(view.synthesis_fit) > chans[0]:
        corr, err = view.synthesis_fit[chans[0]]
        label += f": correlation {corr:.5f}, error {err:.2g} %"
    return label


def draw_frf(view: FRFView, channels=None, *, unwrapped_phase: bool = False,
             width_in: float = 10.0, height_in: float = 8.5 + LEGEND_HEIGHT_IN,
             dpi: int = 100, frame=None):
    """The FRF figure of ``view`` for ``channels`` (indices; all by default), in ``frame``
    (a `frf_frame` of the same size, maybe `warm_frame`d) or a new one."""
    chans = list(range(len(view.channels))) if channels is None else list(channels)
    f = view.frequency_hz
    fig, (ax_m, ax_p, ax_c) = frame if frame is not None else frf_frame(width_in, height_in,
                                                                        dpi)
    x_hi = float(f[-1])
    band = usable_force(view.gff)
    for lo, hi in _spans(~band & (f > 0), f):
        for ax in (ax_m, ax_p, ax_c):
            ax.axvspan(lo, hi, color="0.85", zorder=0, lw=0)
    ax_m.fill_between([], [], color="0.85",
                      label=f"force > {FORCE_DROP_DB:g} dB below its first lines")
    f_lo, f_hi = view.analysis_band_hz
    edges = [x for x in (f_lo, f_hi) if 0 < x < x_hi]
    if edges:
        for ax in (ax_m, ax_p, ax_c):
            _vlines(ax, edges, color="0.3", lw=0.8, ls="--")
    ax_m.plot([], [], color="0.3", lw=0.8, ls="--",
              label=f"analysis band {f_lo:g}-{min(f_hi, x_hi):g} Hz")
    f_pos = f > 0
    # the mode labels of all channels staggered together (labels of different channels at
    # nearby frequencies take different levels), each above its own marker or, where
    # another channel's marker within a label's width is higher, above that one (so that
    # a lower level is never printed over a higher one); one channel: above its markers
    width = 0.035 * x_hi
    shown = sorted((float(x), c) for c, x in view.modes if c in chans)
    marker = {(x, c): float(np.interp(x, f, np.abs(view.average_h1[c]))) for x, c in shown}
    label_level = dict(zip(shown, _label_positions([x for x, _ in shown], width,
                                                   max(3, len(chans) + 1))))
    label_y = {(x, c): max([y] + [marker[o] for o in shown
                                  if o[1] != c and abs(o[0] - x) < width])
               for (x, c), y in marker.items()}
    mags, labels, obstacles = [], [], []
    for j, k in enumerate(chans):
        col = CHANNEL_COLORS[j % len(CHANNEL_COLORS)]
        H = view.average_h1[k]
        for r, Hr in enumerate(view.runs_h1):
            ax_m.semilogy(f[f_pos], np.abs(Hr[k][f_pos]), color=col, lw=0.5, alpha=RUN_ALPHA,
                          label=(f"{len(view.runs_h1)} runs" if r == 0 and j == 0 else None))
            ax_p.plot(f, phase_deg(Hr[k], unwrapped_phase), color=col, lw=0.4, alpha=RUN_ALPHA)
        name = f"{view.channels[k]} / {view.reference}"
        ax_m.semilogy(f[f_pos], np.abs(H[f_pos]), color=col, lw=1.2,
                      label=f"H1 {name}, {len(view.runs_h1) or 1} runs pooled "
                            f"({view.n_averages} hits)")
        ax_p.plot(f, phase_deg(H, unwrapped_phase), color=col, lw=0.9)
        ax_c.plot(f, view.coherence[k], color=col, lw=0.9)
        low = (view.coherence[k] < view.min_coherence) & band & f_pos
        for lo, hi in _spans(low, f):
            ax_c.axvspan(lo, hi, facecolor="none", edgecolor=col, hatch="///", lw=0,
                         alpha=0.5, zorder=0)
        if view.expected_h1 is not None:
            ax_m.semilogy(f[f_pos], np.abs(view.expected_h1[k][f_pos]), color="k", lw=0.7,
                          ls=(0, (4, 3)), zorder=5,
                          label="model, noise-free test (exact chain)" if j == 0 else None)
        if view.synthesis is not None:
            Hs = view.synthesis[k]
            inside = f_pos & np.isfinite(Hs)
            ax_m.semilogy(f[inside], np.abs(Hs[inside]), **SYNTHESIS_STYLE,
                          label=_synthesis_legend(view, chans) if j == 0 else None)
            ax_p.plot(f[inside], phase_deg(Hs[inside], unwrapped_phase), **SYNTHESIS_STYLE)
        mags.append(np.abs(H[(f > max(f_lo, 5.0)) & band]))
        # identified modes of this channel, labels staggered
        fm = np.array(sorted(x for c, x in view.modes if c == k))
        if fm.size:
            y = np.interp(fm, f, np.abs(H))
            ax_m.plot(fm, y, "v", color=col, mec="k", mew=0.5, ms=6, zorder=6,
                      label=f"identified modes ({view.method})" if j == 0 else None)
            obstacles.append((fm, y, 6.0))
            for x in fm:
                key = (float(x), k)
                labels.append((x, ax_m.annotate(
                    f"{x:.1f}", (x, label_y[key]), textcoords="offset points",
                    xytext=(0, 7 + 9 * label_level[key]), ha="center", fontsize=7,
                    color=col, gid="mode-label", zorder=7,
                    bbox={"boxstyle": "square,pad=0.1", "fc": "white", "ec": "none",
                          "alpha": 0.75})))
        out = np.array([x for c, x in view.outside_band if c == k])
        if out.size:
            obstacles.append((out, np.interp(out, f, np.abs(H)), 6.0))
            ax_m.plot(out, np.interp(out, f, np.abs(H)), "x", color=col, ms=6, zorder=6,
                      label="peak outside the analysis band (not identified)" if j == 0
                      else None)
    if view.synthesis is None and view.method == "peaks":
        ax_m.plot([], [], ls="none", label=NO_SYNTHESIS_TEXT)
    # the paper's table
    if view.table:
        xs = [t[1] for t in view.table]
        levels = _label_positions(xs, 0.025 * x_hi)
        solid = [any(k in matched for k in chans) for _, _, matched in view.table]
        for ax in (ax_m, ax_p, ax_c):
            _vlines(ax, [x for x, s in zip(xs, solid) if s], color="tab:green", lw=0.9,
                    ls="-", alpha=0.8)
            _vlines(ax, [x for x, s in zip(xs, solid) if not s], color="tab:green",
                    lw=0.6, ls=":", alpha=0.55)
        for (row, x, matched), lvl in zip(view.table, levels):
            ax_m.annotate(str(row), (x, 1.0), xycoords=("data", "axes fraction"),
                          xytext=(0, 2 + 9 * lvl), textcoords="offset points", ha="center",
                          va="bottom", fontsize=8, color="tab:green")
        ax_m.plot([], [], color="tab:green", lw=0.9, label="paper Table 2, experiment "
                                                          "(matched: solid)")
    if mags and any(m.size for m in mags):
        allm = np.concatenate([m for m in mags if m.size])
        ax_m.set_ylim(max(allm.min() / 3, allm.max() * 1e-5), allm.max() * 4)
    log_decades(ax_m.yaxis)
    ax_m.set_ylabel("|H1| [(m/s^2)/N]")
    if unwrapped_phase:
        ax_p.set_ylabel("phase, unwrapped [deg]")
    else:
        ax_p.set_ylabel("phase [deg]")
        ax_p.set_ylim(-185, 185)
        ax_p.set_yticks([-180, -90, 0, 90, 180])
    ax_c.set_ylabel("coherence [-]")
    ax_c.set_ylim(0, 1.05)
    if view.min_coherence > 0:
        ax_c.axhline(view.min_coherence, color="0.4", lw=0.6, ls=":")
    ax_c.set_xlabel("frequency [Hz]")
    ax_c.set_xlim(0, x_hi)
    for ax in (ax_m, ax_p, ax_c):
        ax.grid(True, which="major", lw=0.3, alpha=0.5)
    # the legend in the band under the coherence axes (figure coordinates), clear of data
    ax_m.legend(fontsize=7, loc="lower center", ncol=2, framealpha=0.9,
                bbox_to_anchor=(0.5, 0.05 / fig.get_figheight()),
                bbox_transform=fig.transFigure)
    ax_m.set_title(view.title, fontsize=10, pad=32, y=1.0)   # y given: no title search
    _place_mode_labels(fig, ax_m, labels, obstacles)
    return fig


def _place_mode_labels(fig, ax, labels, obstacles) -> None:
    """The mode labels, by frequency, each at its staggered level if that is clear, else
    at the nearest clear offset above, below or beside its marker (`clear_of`)."""
    boxes = [b for xs, ys, ms in obstacles for b in marker_boxes(ax, xs, ys, ms)]

    def offsets(t):
        dx0, dy0 = t.xyann
        up = [(0, 7 + 9 * k) for k in range(6)]
        down = [(0, -(14 + 9 * k)) for k in range(3)]
        side = [(s * dx, 7 + 9 * k) for k in range(3) for dx in (14, 22) for s in (1, -1)]
        return [(dx0, dy0)] + up + down + side

    clear_of(fig, [t for _, t in sorted(labels, key=lambda p: p[0])], boxes, offsets=offsets,
             within=ax.get_window_extent())
