"""The figures are legible: measured on the rendered figure (matplotlib's Agg renderer, the
one the PNGs are written with), no mode label overlaps another label or a marker, and no
legend covers the measured FRF."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from hammerlab.export.frfplot import draw_frf, marker_boxes
from hammerlab.export.plots import frf_view
from hammerlab.virtual_test.chain import run_test
from hammerlab.virtual_test.config import load_test


#: test3's hit measured on both bodies of the servo stage: two channels whose modes at 51
#: and 69 Hz have their labels and markers within a label's width of each other
TWO_CHANNELS = {"stage": "stage.servo",
                "responses": [{"point": "y_stator_top", "direction": "+Z"},
                              {"point": "y_slider_top", "direction": "+Z"}]}
CASES = {"test3": ("test3", {}), "test7": ("test7", {}),
         "servo, two channels": ("test3", TWO_CHANNELS)}


@pytest.fixture(scope="module", params=list(CASES))
def result(request):
    name, extra = CASES[request.param]
    return run_test(load_test(name, overrides={
        **extra, "acquisition": {"runs": 2, "hits_per_run": 5}}))


def _boxes(fig, artists):
    renderer = fig.canvas.get_renderer()
    return [a.get_window_extent(renderer) for a in artists]


def _mode_markers(ax):
    """The boxes of the identified-mode and outside-band markers ("v", "x") of ``ax``."""
    out = []
    for ln in ax.get_lines():
        if ln.get_marker() in ("v", "x") and len(ln.get_xdata()):
            out += marker_boxes(ax, ln.get_xdata(), ln.get_ydata(), ln.get_markersize())
    return out


def test_no_mode_label_of_the_frf_figure_overlaps_another_or_a_marker(result):
    fig = draw_frf(frf_view(result))
    fig.canvas.draw()
    ax_m = fig.axes[0]
    labels = [t for t in ax_m.texts if t.get_gid() == "mode-label"]
    assert len(labels) == len(result.summary) > 5
    boxes = _boxes(fig, labels)
    for (a, ta), (b, tb) in itertools.combinations(zip(boxes, labels), 2):
        assert not a.overlaps(b), (ta.get_text(), tb.get_text())
    markers = _mode_markers(ax_m)
    assert len(markers) >= len(labels)
    for box, t in zip(boxes, labels):
        hit = [m for m in markers if box.overlaps(m)]
        assert not hit, f"label {t.get_text()} covers a marker"
        assert ax_m.get_window_extent().contains(box.x0, box.y0), t.get_text()
        assert ax_m.get_window_extent().contains(box.x1, box.y1), t.get_text()


def test_the_frf_legend_covers_no_point_of_the_measured_frf(result):
    fig = draw_frf(frf_view(result))
    fig.canvas.draw()
    ax_m = fig.axes[0]
    legend = ax_m.get_legend().get_window_extent(fig.canvas.get_renderer())
    for ax in fig.axes:
        for ln in ax.get_lines():
            xy = np.column_stack([ln.get_xdata(), ln.get_ydata()]).astype(float)
            xy = xy[np.all(np.isfinite(xy), axis=1)]
            if not len(xy):
                continue
            pts = ax.transData.transform(xy)
            inside = ((pts[:, 0] >= legend.x0) & (pts[:, 0] <= legend.x1)
                      & (pts[:, 1] >= legend.y0) & (pts[:, 1] <= legend.y1))
            assert not inside.any(), f"the legend covers {ln.get_label()}"
    # and the legend is drawn whole, inside the figure
    assert 0 <= legend.x0 and legend.x1 <= fig.bbox.x1 and 0 <= legend.y0


# ------------------------------------------------------------------ stabilization diagram
def _diagram(result):
    from hammerlab.export.stabilization_plot import stabilization_view
    return stabilization_view(result.identification.diagram)


def _stabilization_figure(diagram):
    from hammerlab.export.stabilization_plot import stabilization_figure
    return stabilization_figure(diagram)


def _assert_labels_apart(fig):
    from hammerlab.export.stabilization_plot import LABEL_GID, text_box
    fig.canvas.draw()
    ax = fig.axes[0]
    renderer = fig.canvas.get_renderer()
    labels = [t for t in ax.texts if t.get_gid() == LABEL_GID]
    boxes = [text_box(t, renderer) for t in labels]
    for (a, ta), (b, tb) in itertools.combinations(zip(boxes, labels), 2):
        assert not a.overlaps(b), (ta.get_text(), tb.get_text())
    title = ax.title.get_window_extent(renderer)
    assert not any(b.overlaps(title) for b in boxes)
    assert all(b.x0 >= 0 and b.x1 <= fig.bbox.x1 for b in boxes)
    return labels, boxes


def test_stabilization_labels_of_close_modes_do_not_overprint(result):
    fig = _stabilization_figure(_diagram(result))
    labels, boxes = _assert_labels_apart(fig)
    assert len(labels) == result.identification.diagram.n_modes
    # the close pair (113 and 129 Hz) is closer than a label is wide: without spreading
    # they would overlap, so the test above had something to find
    ax = fig.axes[0]
    xs = sorted(ax.transData.transform((t.xy[0], 0))[0] for t in labels)
    assert min(np.diff(xs)) < max(b.width for b in boxes)


def test_stabilization_labels_of_a_crowded_diagram_do_not_overprint():
    """Twelve modes within 60 Hz, each pair closer than a label's width."""
    from types import SimpleNamespace
    n = 12
    f = 500.0 + 5.0 * np.arange(n)
    d = SimpleNamespace(
        pole_frequency_hz=np.repeat(f, 3), pole_order=np.tile([10, 20, 30], n),
        pole_stability=np.tile([0, 1, 3], n), frequency_hz=f, damping_ratio=np.full(n, 0.01),
        n_modes=n, n_frfs=4, selection="auto", pick_hz=np.zeros(0),
        pick_pole_index=np.zeros(0, int), indicator_frequency_hz=np.linspace(20, 1100, 50),
        mode_indicator=np.ones((1, 50)), indicator_kind="sum",
        settings=SimpleNamespace(band_hz=(20.0, 1100.0), min_order=1, max_order=30,
                                 weighting="coherence", exp_window_tau_s=None))
    _assert_labels_apart(_stabilization_figure(d))


def test_the_stabilization_legend_covers_no_pole(result):
    fig = _stabilization_figure(_diagram(result))
    fig.canvas.draw()
    ax = fig.axes[0]
    legend = ax.get_legend().get_window_extent(fig.canvas.get_renderer())
    for coll in ax.collections:
        pts = ax.transData.transform(coll.get_offsets())
        assert not ((pts[:, 0] >= legend.x0) & (pts[:, 0] <= legend.x1)
                    & (pts[:, 1] >= legend.y0) & (pts[:, 1] <= legend.y1)).any()


def test_a_single_frf_shows_no_vector_class_and_says_why(result):
    from hammerlab.export.stabilization_plot import ONE_FRF_NOTE
    diagram = _diagram(result)
    if len(result.spec.responses) > 1:
        legend = [t.get_text() for t in
                  _stabilization_figure(diagram).axes[0].get_legend().get_texts()]
        assert diagram.n_frfs == 2 and any(t.startswith("s ") for t in legend)
        assert not any(ONE_FRF_NOTE in t for t in legend)
        return
    assert diagram.n_frfs == 1
    assert (np.asarray(diagram.pole_stability) == 3).any()      # the fit did flag "s"
    fig = _stabilization_figure(diagram)
    legend = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert not any(t.startswith("s ") for t in legend), legend
    d_entry = next(t for t in legend if t.startswith("d "))
    assert ONE_FRF_NOTE in d_entry
    # the "s" poles are counted with "d", none is lost
    f1, f2 = diagram.settings.band_hz
    fn = np.asarray(diagram.pole_frequency_hz)
    st = np.asarray(diagram.pole_stability)
    inband = (fn >= f1) & (fn <= f2)
    assert d_entry.endswith(f"({int((inband & ((st == 2) | (st == 3))).sum())})")


def test_several_frfs_keep_the_vector_class():
    from hammerlab.export.stabilization_plot import n_frfs
    from types import SimpleNamespace
    assert n_frfs(SimpleNamespace(residues=np.zeros((36, 2, 5)))) == 72
    assert n_frfs(SimpleNamespace(residues=np.zeros((1, 1, 5)))) == 1


def test_a_one_frf_report_shows_no_mpc_and_says_why(result, tmp_path):
    """(Several FRFs: the MPC column is there, without the sentence.)"""
    from click.testing import CliRunner
    from hammerlab.cli import cli
    from hammerlab.export.hdf5 import write_result
    from hammerlab.export.report import ONE_FRF_MPC_NOTE
    import html
    h5 = write_result(result, tmp_path / "t.h5")
    res = CliRunner().invoke(cli, ["report", str(h5), "--out", str(tmp_path / "rep")])
    assert res.exit_code == 0, res.output
    page = (tmp_path / "rep" / "index.html").read_text()
    one = len(result.spec.responses) == 1
    assert ("MPC [-]" in page) is not one
    assert (html.escape(ONE_FRF_MPC_NOTE) in page) is one
