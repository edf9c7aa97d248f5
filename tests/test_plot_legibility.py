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


@pytest.fixture(scope="module", params=["test3", "test7"])
def result(request):
    return run_test(load_test(request.param,
                              overrides={"acquisition": {"runs": 2, "hits_per_run": 5}}))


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
