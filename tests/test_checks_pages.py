"""The driving-point and reciprocity checks on the review pages: the survey page's
reciprocal pair (a figure, a table of the level difference at each mode, recomputed here
from the file's FRFs) and driving points; a test page says whether its test is a driving
point; both pages in headless chromium at 1280 and 1920 px (images load, the new tables
have units in their headers)."""

from __future__ import annotations

import re

import h5py
import numpy as np
import pytest

from browser import browser, open_page, page_checks  # noqa: F401
from hammerlab.cli.run import driving_point_lines
from hammerlab.export.checks_html import DRIVING_HEADERS, RECIPROCITY_HEADERS
from hammerlab.export.hdf5 import write_result
from hammerlab.export.report import write_report
from hammerlab.virtual_test.chain import run_test
from hammerlab.virtual_test.config import load_test

WIDTHS = (1280, 1920)


@pytest.fixture(scope="module")
def survey_page(small_survey):
    """The session's small survey (conftest): survey.h5 and its report page."""
    return small_survey[1], small_survey[2]


@pytest.fixture(scope="module")
def test_pages(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("checks_tests")
    out = {}
    for name in ("test7", "test3"):
        r = run_test(load_test(name, overrides={"acquisition": {"runs": 1, "hits_per_run": 3}}))
        h5 = write_result(r, tmp / name / f"{name}.h5")
        write_report(h5, tmp / f"{name}_rep")
        out[name] = tmp / f"{name}_rep" / "index.html"
        out[f"{name}_terminal"] = driving_point_lines(r)
        out[f"{name}_h5"] = h5
    return out


def _table_after(text: str, marker: str) -> list[list[str]]:
    """The rows (cells as text) of the first table after ``marker``."""
    part = text[text.index(marker):]
    table = part[:part.index("</table>")]
    return [re.findall(r"<td>(.*?)</td>", row) for row in table.split("<tr>")[1:]]


def test_survey_page_table_is_the_level_difference_of_the_stored_pair(survey_page):
    h5, page = survey_page
    text = page.read_text()
    assert (page.parent / "reciprocity.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with h5py.File(h5, "r") as f:
        ids = [x.decode() for x in f["survey/dofs"]["dof_id"]]
        H = f["survey/frf/H1"][...]
        fr = f["survey/frf/frequency_hz"][...]
        modes = f["survey/identification/modes/frequency_hz"][...]
    # the pair: response coarse_1:+Z / force on foot_1 (the hammer DOF foot_1:-Y, reference
    # 0) against response foot_1:+Y / force on coarse_1 (coarse_1:-Z, reference 1)
    a, b = H[ids.index("foot_1:-Y"), 0], H[ids.index("coarse_1:-Z"), 1]
    rows = _table_after(text, "|H_ij| / |H_ji| [dB]")
    inband = [m for m in modes if 20.0 <= m <= 1100.0]
    assert len(rows) == len(inband)
    for row, fm in zip(rows, inband):
        n = int(np.argmin(np.abs(fr - fm)))
        assert float(row[2]) == pytest.approx(20 * np.log10(abs(a[n]) / abs(b[n])), abs=0.006)
    assert text.count("Driving point ") == 2            # coarse_1:+Z and foot_1:+Y


def test_test7_is_labelled_a_driving_point_and_test3_is_not(test_pages):
    t7 = test_pages["test7"].read_text()
    assert "<th>driving point</th><td>yes</td>" in t7
    assert "Driving point table_corner:+Z: <strong>passes</strong>" in t7
    t3 = test_pages["test3"].read_text()
    assert "<th>driving point</th><td>no</td>" in t3
    assert "Driving point " not in t3


def test_the_run_prints_the_driving_point_verdict_the_page_gives_from_the_file(test_pages):
    # the terminal's checks come from the run in memory, the page's from the stored file
    [line] = test_pages["test7_terminal"]
    assert line.startswith("  driving point table_corner:+Z: passes: Im H > 0 at ")
    page = re.sub(r"<[^>]+>", "", test_pages["test7"].read_text()).replace("&gt;", ">")
    assert line.strip().replace("driving point", "Driving point", 1) + "." in page
    assert test_pages["test3_terminal"] == []          # test 3 is not a driving point


@pytest.mark.parametrize("width", WIDTHS)
def test_check_pages_in_a_browser(browser, survey_page, test_pages, width):  # noqa: F811
    for path, headers in ((survey_page[1], RECIPROCITY_HEADERS),
                          (test_pages["test7"], DRIVING_HEADERS)):
        page, errors, failed = open_page(browser, path, width)
        c = page_checks(page)
        assert c["scrollWidth"] <= c["clientWidth"], (path, width)
        assert c["images"] and all(i["ok"] for i in c["images"]), c["images"]
        assert not errors and not failed, (errors, failed)
        sizes = page.evaluate("""() => Array.from(document.images).map(i =>
            [i.src, i.naturalWidth, i.naturalHeight])""")
        assert all(w > 0 and h > 0 for _, w, h in sizes), sizes
        want = [h for k, h in headers.items() if k not in ("mode", "verdict", "peaks",
                                                          "antiresonance_ok")]
        found = [h for hs in c["headers"] for h in hs]
        for h in want:
            assert h in found, (path, h)
            assert re.search(r"\[[^\]]+\]", h)
        page.close()


def test_h1_h2_figure_draws_the_stored_estimates_whose_ratio_is_the_coherence(test_pages):
    from hammerlab.export.hdf5.reader import read_result
    from hammerlab.export.report import _h1_h2_figure, _records_figure, _first_accepted
    page = test_pages["test7"]
    assert {"h1_h2.png", "hit_records.png"} <= {p.name for p in page.parent.iterdir()}
    assert 'src="h1_h2.png"' in page.read_text() and 'src="hit_records.png"' in page.read_text()
    r = read_result(page.parent.parent / "test7" / "test7.h5", verify_content=False)
    ax_h, ax_c = _h1_h2_figure(r).axes
    (f1, h1), (f2, h2) = [ln.get_xydata().T for ln in ax_h.get_lines()[:2]]
    coh = ax_c.get_lines()[0].get_ydata()
    av = r.average
    n = np.searchsorted(av["frequency_hz"], f1)
    assert h1 == pytest.approx(np.abs(av["H1"][0][n]))
    assert h2 == pytest.approx(np.abs(av["H2"][0][n]))
    assert h1 / h2 == pytest.approx(coh, rel=1e-9)             # gamma^2 = H1 / H2
    run, h = _first_accepted(r)
    assert run.accepted[h]
    axes = _records_figure(r, run, h).axes
    labels = [ax.get_ylabel() for ax in axes]
    assert labels.count("acceleration [m/s^2]") == 2 and "force [N]" in labels
    assert labels.count("window [-]") == 2
    resp = axes[1].get_lines()[0].get_ydata()
    assert resp == pytest.approx(run.response_ms2[h, 0])
    windowed = axes[2].get_lines()[0].get_ydata()
    assert windowed == pytest.approx(run.window_response * run.response_ms2[h, 0])


def test_survey_frf_overview_sums_every_stored_frf(survey_page, tmp_path):
    from hammerlab.export.survey_plots import frf_overview_figure
    h5, page = survey_page
    assert 'src="frf_overview.png"' in page.read_text()
    with h5py.File(h5, "r") as f:
        H = f["survey/frf/H1"][...]
        C = f["survey/frf/coherence"][...]
        fr = f["survey/frf/frequency_hz"][...]
        ind_f = f["survey/identification/diagram/indicator_frequency_hz"][...]
        ind = f["survey/identification/diagram/mode_indicator"][...]
    fig = frf_overview_figure(fr, H, C, (20.0, 1100.0), title="t", indicator_hz=ind_f,
                              indicator=ind)
    ax_h, ax_m, ax_c = fig.axes[:3]
    sel = (fr >= 20.0) & (fr <= 1100.0)
    lines = ax_h.get_lines()
    assert len(lines) == H.shape[0] * H.shape[1] + 2            # each FRF, the sum, a key
    assert lines[-2].get_ydata() == pytest.approx(np.abs(H).sum(axis=(0, 1))[sel])
    assert ax_c.get_images()[0].get_array().shape == (H.shape[0] * H.shape[1], sel.sum())
    for ln, curve in zip(ax_m.get_lines(), ind):
        assert ln.get_ydata() == pytest.approx(curve)
    assert (page.parent / "frf_overview.png").read_bytes()[:4] == b"\x89PNG"


def test_the_test_file_stores_the_driving_point_verdicts_the_page_computes(test_pages):
    from hammerlab.export.hdf5 import read_result
    from hammerlab.export.hdf5.codec import read_table
    from hammerlab.export.report import stored_driving_points
    with h5py.File(test_pages["test7_h5"], "r") as f:
        g = f["sections/test7/checks"]
        assert list(g.attrs["band_hz"]) == [20.0, 1100.0]
        [row] = read_table(g["driving_points"])
        res = read_table(g["driving_point_resonances"])
        units = dict(zip(g["driving_point_resonances"].dtype.names,
                         g["driving_point_resonances"].attrs["column_units"]))
    [dp] = stored_driving_points(read_result(test_pages["test7_h5"]))   # the page's
    assert row["dof"] == dp.dof == "table_corner:+Z" and bool(row["ok"]) is dp.ok is True
    assert row["phase_fraction"] == pytest.approx(dp.phase_fraction)
    assert [r["frequency_hz"] for r in res] == pytest.approx(
        [rc.frequency_hz for rc in dp.resonances])
    assert [r["imag_accelerance"] for r in res] == pytest.approx(
        [rc.imag_accelerance for rc in dp.resonances], rel=1e-9)
    assert all(r["imag_accelerance"] > 0 for r in res)     # a driving point's signature
    assert units["imag_accelerance"] == "(m/s^2)/N" and units["frequency_hz"] == "Hz"
    with h5py.File(test_pages["test3_h5"], "r") as f:      # not a driving point: none
        assert "checks" not in f["sections/test3"]
