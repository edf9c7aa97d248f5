"""Table numbers as an engineer reads them: means rounded to their std, damping in %."""

from __future__ import annotations

import pytest

from hammerlab.export.formatting import decimals_for, display_headers, display_rows


@pytest.mark.parametrize("std, decimals", [
    (0.0022, 3), (0.0009049, 4), (0.15, 2), (0.4, 1), (2.5, 0), (17.0, 0), (None, 2),
    (0.0, 2), (float("nan"), 2), (1e-9, 4),
])
def test_decimals_follow_the_first_significant_digit_of_the_std(std, decimals):
    assert decimals_for(std) == decimals


def test_summary_cells():
    row = {"peak_hz_mean": 639.8912345, "peak_hz_std": 0.0022361,
           "damping_ratio_mean": 0.011718, "damping_ratio_std": 0.00021,
           "model_error_hz": 8.23e-05, "error_pct": 8.6372, "shape_agrees": False,
           "table_row": None, "n_runs": 4}
    cols = list(row)
    (cells,) = display_rows([row], cols)
    got = dict(zip(cols, cells))
    assert got["peak_hz_mean"] == "639.891" and got["peak_hz_std"] == "0.002"
    assert got["damping_ratio_mean"] == "1.17" and got["damping_ratio_std"] == "0.02"
    assert got["model_error_hz"] == "+0.000" and got["error_pct"] == "+8.6"
    assert got["shape_agrees"] == "no" and got["table_row"] == "-" and got["n_runs"] == "4"
    heads = display_headers(cols)
    assert heads[:4] == ["peak [Hz]", "std [Hz]", "damping [%]", "damping std [%]"]


def test_log_axes_label_their_decades_as_plain_text():
    """The FRF and stabilization figures label a log axis ``10⁻³`` in plain text (no
    mathtext): every decade gets its exponent, anything else no label."""
    from hammerlab.export.frfplot import decade_label
    for e in range(-15, 7):
        label = decade_label(10.0 ** e)
        digits = label[2:].translate(str.maketrans("⁻⁰¹²³⁴⁵⁶⁷⁸⁹", "-0123456789"))
        assert label.startswith("10") and int(digits) == e
    for y in (2e-3, 0.5, 3.0, 0.0, -1.0, float("nan"), float("inf")):
        assert decade_label(y) == ""


@pytest.mark.parametrize("letter", list("ofds"))
def test_the_diagrams_letter_markers_draw_the_pixels_of_mathtext_markers(tmp_path, letter):
    """`stabilization_plot.letter_marker` (no mathtext parser) against matplotlib's own
    ``"$o$"``-style marker, in a scatter at the diagram's size and in a legend."""
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from PIL import Image

    from hammerlab.export.stabilization_plot import letter_marker
    rng = np.random.default_rng(2)
    x, y = rng.uniform(0, 10, 40), rng.uniform(0, 10, 40)
    pngs = []
    for name, marker in (("math", f"${letter}$"), ("glyph", letter_marker(letter))):
        fig = Figure(figsize=(3, 2), dpi=110)
        FigureCanvasAgg(fig)
        ax = fig.add_subplot(1, 1, 1)
        ax.scatter(x, y, marker=marker, s=22, color="tab:blue", linewidths=0.3,
                   label="class")
        ax.legend(loc="lower right", fontsize=7)
        fig.savefig(tmp_path / f"{name}.png")
        pngs.append(np.asarray(Image.open(tmp_path / f"{name}.png")))
    assert np.array_equal(pngs[0], pngs[1])
