"""Mode complexity where an engineer reads it, and the survey page's animation of the
measured complex shape.

One shipped survey (1 run x 3 hits) is run, written and reported once for the module. The
file's MPD and complexity are checked against a computation of their own from the stored
shapes (the principal axes of each shape's scatter by an SVD, not `modal_metrics`); the
file's reciprocity and driving-point verdicts against those the report computes from the
stored FRFs; the page in a real browser (chromium through playwright) at 1280 and
1920 px and in print media: the complexity columns, the animation's controls, and the
frame at phase pi/2, which must be -Im of the stored shapes as the page projects them.
"""

from __future__ import annotations

import math

import h5py
import numpy as np
import pytest

from browser import (A4_PRINT_WIDTH_PX, browser, open_page, print_pages,  # noqa: F401
                     table_fit)
from hammerlab.export.hdf5.codec import read_table
from hammerlab.export.hdf5.survey import read_survey

#: the share of the stage's extent the page draws the largest motion as (the figures' rule)
FRACTION = 0.08


@pytest.fixture(scope="module")
def survey(small_survey):
    """The session's small survey (conftest): result, survey.h5, report page."""
    return small_survey


def _own_indicators(psi):
    """MPD (deg) and complexity of one shape from the SVD of its [Re; Im] scatter: the
    first left singular vector is the best line through the components in the complex
    plane; complexity = s2^2 / (s1^2 + s2^2); MPD the |psi|-weighted mean of the
    angle of each component from that line."""
    psi = np.asarray(psi, complex)
    X = np.vstack([psi.real, psi.imag])
    u, s, _ = np.linalg.svd(X, full_matrices=False)
    line = u[0, 0] + 1j * u[1, 0]
    comp = float(s[1] ** 2 / np.sum(s ** 2)) if s.size > 1 else 0.0
    mag = np.abs(psi)
    along = np.abs((psi * np.conj(line)).real)
    ang = np.arccos(np.clip(along / np.where(mag > 0, mag, 1), 0, 1))
    return float(np.degrees(np.sum(mag * ang) / mag.sum())), comp


def test_own_indicators_of_known_shapes():
    """The test's own formulas on shapes whose answers are known by hand."""
    assert _own_indicators([1, -2, 0.5]) == pytest.approx((0.0, 0.0), abs=1e-12)
    mpd, comp = _own_indicators([1, 1j])
    assert comp == pytest.approx(0.5) and mpd == pytest.approx(45.0)
    mpd, _ = _own_indicators(np.exp(1j * np.radians(30)) * np.array([1, 1, 1]))
    assert mpd == pytest.approx(0.0, abs=1e-9)            # one phase for all: real


def test_survey_file_stores_mpd_and_complexity_of_its_shapes(survey):
    _, h5, _ = survey
    with h5py.File(h5, "r") as f:
        ds = f["survey/modes"]
        rows = read_table(ds)
        units = dict(zip(ds.dtype.names, ds.attrs["column_units"]))
        shapes = f["survey/shapes/measured"][()]
    assert units["mpd_deg"] == "deg" and units["complexity"] == "1"
    assert len(rows) == shapes.shape[1] > 3
    for r, psi in zip(rows, shapes.T):
        mpd, comp = _own_indicators(psi)
        assert r["mpd_deg"] == pytest.approx(mpd, rel=1e-9, abs=1e-9)
        assert r["complexity"] == pytest.approx(comp, rel=1e-9, abs=1e-12)
        assert 0 <= r["complexity"] <= 0.5 and 0 <= r["mpd_deg"] <= 90
    # the measured shapes are not all real: the columns carry information
    assert max(r["mpd_deg"] for r in rows) > 0.1


def test_survey_file_keeps_the_checks_the_report_draws(survey):
    from hammerlab.export.survey_report import stored_checks
    _, h5, _ = survey
    checks = stored_checks(read_survey(h5))
    assert checks.reciprocity and checks.driving
    with h5py.File(h5, "r") as f:
        g = f["survey/checks"]
        pairs = read_table(g["reciprocity"])
        at = read_table(g["reciprocity_at_modes"])
        drv = read_table(g["driving_points"])
        res = read_table(g["driving_point_resonances"])
        units = dict(zip(g["reciprocity_at_modes"].dtype.names,
                         g["reciprocity_at_modes"].attrs["column_units"]))
        assert g.attrs["tolerance_db"] > 0 and list(g.attrs["band_hz"]) != []
    assert units["difference_db"] == "dB" and units["frequency_hz"] == "Hz"
    rec = checks.reciprocity[0]
    assert (pairs[0]["dof_i"], pairs[0]["dof_j"]) == (rec.dof_i, rec.dof_j)
    assert pairs[0]["max_abs_judged_db"] == pytest.approx(rec.max_abs_judged_db, rel=1e-9)
    assert [(a["mode"], a["verdict"]) for a in at if a["pair"] == 1] == \
        [(m.mode, m.verdict) for m in rec.at_modes]
    for a, m in zip(at, rec.at_modes):
        assert a["difference_db"] == pytest.approx(m.difference_db, rel=1e-9, abs=1e-12)
    assert [(d["dof"], d["ok"]) for d in drv] == [(d.dof, d.ok) for d in checks.driving]
    assert len(res) == sum(len(d.resonances) for d in checks.driving)


def test_survey_terminal_says_the_checks(survey):
    from hammerlab.cli.survey import check_lines
    result, _, _ = survey
    checks = result.checks()
    lines = check_lines(checks)
    assert len(lines) == len(checks.reciprocity) + len(checks.driving) > 1
    rec = checks.reciprocity[0]
    assert f"{100 * rec.fraction_within:.0f} % of the judged lines" in lines[0]
    assert f"{rec.max_abs_judged_db:.1f} dB" in lines[0]
    for m in rec.at_modes:
        assert (f"{m.frequency_hz:.0f} Hz ({m.difference_db:+.1f} dB)" in lines[0]) == \
            (m.verdict == "differs")
    for line, dp in zip(lines[len(checks.reciprocity):], checks.driving):
        assert line.startswith(f"  driving point {dp.dof}: " + ("passes" if dp.ok else "FAILS"))


def test_survey_terminal_table_shows_mpd_and_complexity(survey):
    from hammerlab.cli.render import emit
    from hammerlab.cli.survey import TABLE_COLUMNS
    from hammerlab.survey.result import SurveyModeRow
    result, _, _ = survey
    heads = SurveyModeRow.headers()
    text = emit([r.as_dict() for r in result.rows], [(k, heads[k]) for k in TABLE_COLUMNS],
                "table").splitlines()
    assert "MPD [deg]" in text[0] and "complexity [%]" in text[0]
    cells = [line.split() for line in text[2:]]
    k = TABLE_COLUMNS.index("complexity")       # the columns before it are single words
    for row, c in zip(result.rows, cells):
        assert c[k] == f"{100 * row.complexity:.2f}"
        assert c[k - 1] == f"{row.mpd_deg:.2f}"


def _mpc_cells(output: str, footnote: str) -> list[str]:
    """The cells of the MPC column of a terminal table, located by the dashes under its
    header, down to the footnote right under the table."""
    lines = output.splitlines()
    head = next(i for i, line in enumerate(lines) if "MPC [-]" in line)
    end = lines.index(footnote)
    spans, pos = [], 0
    for dashes in lines[head + 1].split("  "):
        spans.append((pos, pos + len(dashes)))
        pos += len(dashes) + 2
    start = lines[head].index("MPC [-]")
    lo, hi = next(sp for sp in spans if sp[0] <= start < sp[1])
    return [line[lo:hi].strip() for line in lines[head + 2:end]]


def test_a_one_frf_test_prints_no_mpc_of_1(tmp_path):
    """`run test7` (one FRF) and `identify` of its file: the MPC column is a dash in every
    row, and the footnote says why; its modes.csv keeps the computed value."""
    from click.testing import CliRunner

    from hammerlab.cli import cli
    from hammerlab.cli.run import ONE_FRF_FOOTNOTE, ONE_FRF_MARK
    res = CliRunner().invoke(cli, ["run", "test7", "--runs", "1", "--hits", "3",
                                   "--no-plots", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    cells = _mpc_cells(res.output, ONE_FRF_FOOTNOTE)
    assert cells and all(c == ONE_FRF_MARK for c in cells), cells
    res = CliRunner().invoke(cli, ["identify", str(tmp_path / "test7" / "test7.h5")])
    assert res.exit_code == 0, res.output
    cells = _mpc_cells(res.output, ONE_FRF_FOOTNOTE)
    assert cells and all(c == ONE_FRF_MARK for c in cells), cells
    import csv
    with open(tmp_path / "test7_identify" / "modes.csv", newline="") as fh:
        mpc = [float(r["mpc"]) for r in csv.DictReader(fh)]
    assert len(mpc) == len(cells) and all(abs(m - 1) < 1e-9 for m in mpc)


# ----------------------------------------------------------------------------- the page
def _expected_nodes(h5, mode: int, phase: float, state: dict, view: dict) -> np.ndarray:
    """Screen positions (px) of every geometry point in ``mode`` at ``phase`` from the file
    alone: U_p = sum of psi_o d_o over the point's DOFs, position + amp s Re(U e^{i phase})
    with s = FRACTION x extent / max |U_p|, projected by azimuth and elevation."""
    s = read_survey(h5)
    pts = s.geometry["points"]
    xyz = np.array([[p["x_m"], p["y_m"], p["z_m"]] for p in pts])
    names = [p["name"] for p in pts]
    U = np.zeros((len(pts), 3), complex)
    psi = s.survey["shapes"]["measured"][:, mode]
    for d, v in zip(s.survey["dofs"], psi):
        U[names.index(d["point"])] += v * np.array([d["dx"], d["dy"], d["dz"]])
    scale = FRACTION * np.ptp(xyz, axis=0).max() / np.linalg.norm(np.abs(U), axis=1).max()
    moved = xyz + state["amp"] * scale * (U * np.exp(1j * phase)).real
    c = 0.5 * (xyz.min(axis=0) + xyz.max(axis=0))
    a, e = math.radians(state["az"]), math.radians(state["el"])
    p = moved - c
    h = p[:, 0] * math.cos(a) - p[:, 1] * math.sin(a)
    dd = p[:, 0] * math.sin(a) + p[:, 1] * math.cos(a)
    up = p[:, 2] * math.cos(e) - dd * math.sin(e)
    w, ht = view["size"]
    S = view["scale_px_per_m"]
    return np.column_stack([w / 2 + S * h, ht / 2 - S * up]), U, scale


def _still_page(browser, path, width):  # noqa: F811
    """The page at ``width`` px with the animation paused (nothing redrawn meanwhile)."""
    page, errors, failed = open_page(browser, path, width)
    page.evaluate("hammerlabAnimation.setPlaying(false)")
    return page, errors, failed


def _nodes(page, mode: int) -> np.ndarray:
    return np.array(page.evaluate(
        f"""() => Array.from(document.querySelectorAll('#anim-mode-{mode + 1} circle.node'))
                 .map(c => [parseFloat(c.getAttribute('cx')),
                            parseFloat(c.getAttribute('cy'))])"""))


@pytest.mark.parametrize("width", [1280, 1920])
def test_mode_table_shows_mpc_mpd_and_complexity_in_a_browser(browser, survey,  # noqa: F811
                                                              width):
    _, h5, html_path = survey
    page, errors, failed = _still_page(browser, html_path, width)
    heads = page.evaluate("""() => Array.from(document.querySelectorAll(
        'div.table.modes tr:first-child th')).map(th => th.textContent)""")
    for h in ("MPC [-]", "MPD [deg]", "complexity [%]"):
        assert h in heads, heads
    cells = page.evaluate("""() => Array.from(document.querySelectorAll(
        'div.table.modes tr')).slice(1).map(r =>
        Array.from(r.querySelectorAll('td')).map(td => td.textContent.trim()))""")
    with h5py.File(h5, "r") as f:
        rows = read_table(f["survey/modes"])
    j, k = heads.index("MPD [deg]"), heads.index("complexity [%]")
    for r, c in zip(rows, cells):
        assert c[j] == f"{r['mpd_deg']:.2f}" and c[k] == f"{100 * r['complexity']:.2f}"
    box = next(t for t in table_fit(page) if "modes" in t["className"])
    assert box["scrollWidth"] <= box["clientWidth"], "the mode table scrolls"
    assert box["lines"] <= 2, box["worst"]
    assert not errors and not failed, (errors, failed)
    page.close()


def test_animation_frame_at_a_quarter_period_is_minus_the_imaginary_part(  # noqa: F811
        browser, survey):
    _, h5, html_path = survey
    page, errors, _ = _still_page(browser, html_path, 1280)
    data = page.evaluate("hammerlabAnimation.data")
    for mode in (0, len(data["modes"]) - 1):
        page.evaluate(f"hammerlabAnimation.setPhase({math.pi / 2})")
        state = page.evaluate("hammerlabAnimation.state")
        want, U, scale = _expected_nodes(h5, mode, math.pi / 2, state, data["view"])
        assert np.allclose(_nodes(page, mode), want, atol=0.011)
        # the page's own frame data: the displacement at pi/2 is -Im(U), scaled
        got = np.array(page.evaluate(f"hammerlabAnimation.frame3d({mode}, Math.PI / 2)"))
        assert np.allclose(got - np.array(data["points"]), -scale * U.imag, atol=1e-6)
        assert np.abs(U.imag).max() > 0          # a complex shape: the frame is not still
        # and at phase 0 the real part: the two frames differ
        page.evaluate("hammerlabAnimation.setPhase(0)")
        zero, _, _ = _expected_nodes(h5, mode, 0.0, state, data["view"])
        assert np.allclose(_nodes(page, mode), zero, atol=0.011)
    assert not errors, errors
    page.close()


def test_animation_controls_in_a_browser(browser, survey):  # noqa: F811
    _, h5, html_path = survey
    page, errors, _ = _still_page(browser, html_path, 1920)
    n_pts = len(read_survey(h5).geometry["points"])
    svg = "#anim-mode-1"
    labels = page.evaluate(f"""() => Array.from(document.querySelectorAll(
        '{svg} text.node-label')).map(t => t.textContent)""")
    nodes = [str(int(p["uff_node"])) for p in read_survey(h5).geometry["points"]]
    assert labels == nodes and len(labels) == n_pts
    axes = page.evaluate(f"""() => Array.from(document.querySelectorAll(
        '{svg} text.axis-label')).map(t => t.textContent)""")
    assert axes == ["x", "y", "z"]
    # play/pause: paused, nothing moves; playing, it moves
    still = _nodes(page, 0)
    page.wait_for_timeout(200)
    assert np.array_equal(_nodes(page, 0), still)
    assert page.text_content("#anim-play") == "play"
    page.click("#anim-play")
    page.wait_for_timeout(200)
    assert not np.array_equal(_nodes(page, 0), still)
    page.click("#anim-play")
    data = page.evaluate("hammerlabAnimation.data")
    # amplitude: twice the factor, twice the motion on screen
    page.evaluate("hammerlabAnimation.setPhase(0)")
    base = np.array(page.evaluate("hammerlabAnimation.data.points.map("
                                  "hammerlabAnimation.project)"))
    one = _nodes(page, 0) - base
    page.fill("#anim-amplitude", "2")
    two = _nodes(page, 0) - base
    assert np.abs(one).max() > 1 and np.allclose(two, 2 * one, atol=0.03)
    page.fill("#anim-amplitude", "1")
    # rotation by the buttons and by dragging: the undeformed wireframe turns
    sel = f"document.querySelector('{svg} polyline.undeformed').getAttribute('points')"
    before = page.evaluate(sel)
    az0 = page.evaluate("hammerlabAnimation.state.az")
    page.click("#anim-right")
    assert page.evaluate("hammerlabAnimation.state.az") == pytest.approx((az0 + 15) % 360)
    assert page.evaluate(sel) != before
    box = page.locator(svg).bounding_box()
    page.mouse.move(box["x"] + 100, box["y"] + 100)
    page.mouse.down()
    page.mouse.move(box["x"] + 160, box["y"] + 130, steps=4)
    page.mouse.up()
    st = page.evaluate("hammerlabAnimation.state")
    assert st["az"] == pytest.approx((az0 + 15 - 30) % 360, abs=1.0)
    assert st["el"] == pytest.approx(data["view"]["elevation_deg"] + 15, abs=1.0)
    page.click("#anim-reset")
    # the rigid-body fit: every point moves by the fit, times cos(phase)
    page.select_option("#anim-kind", "rigid")
    m = data["modes"][0]
    fit = np.array(data["points"]) + m["scale_rigid"] * np.array(m["rigid"])
    want = np.array(page.evaluate(f"{fit.tolist()}.map(hammerlabAnimation.project)"))
    assert np.allclose(_nodes(page, 0), want, atol=0.011)
    assert not np.allclose(want - base, one, atol=0.5)     # not the measured frame
    assert not errors, errors
    page.close()


def test_animation_prints_without_its_controls(browser, survey):  # noqa: F811
    _, _, html_path = survey
    page, errors, _ = _still_page(browser, html_path, A4_PRINT_WIDTH_PX)
    pdf, n = print_pages(page)
    assert pdf[:4] == b"%PDF" and n > 3
    shown = page.evaluate("""() => getComputedStyle(
        document.querySelector('div.anim-controls')).display""")
    assert shown == "none"
    svg = page.locator("#anim-mode-1").bounding_box()
    assert svg["width"] > 100 and svg["x"] + svg["width"] <= A4_PRINT_WIDTH_PX + 1
    box = next(t for t in table_fit(page) if "modes" in t["className"])
    assert box["right"] <= box["pageWidth"] + 1 and box["scrollWidth"] <= box["clientWidth"]
    heads = page.evaluate("""() => Array.from(document.querySelectorAll(
        'div.table.modes tr:first-child th')).map(th => th.textContent)""")
    assert "MPD [deg]" in heads and "complexity [%]" in heads
    assert not errors, errors
    page.close()


def test_a_test_with_three_responses_shows_its_shapes_indicators(tmp_path):
    """With several responses the test page's summary gets each mode's MPD and complexity
    from the stored shapes (matched by frequency), as the test's own SVD computes them;
    with one it leaves them out (`report.ONE_FRF_MPC_NOTE`)."""
    from hammerlab.export.hdf5 import write_result
    from hammerlab.export.hdf5.reader import read_result
    from hammerlab.export.report import SHAPE_INDICATORS, with_shape_indicators
    from hammerlab.virtual_test.chain import run_test
    from hammerlab.virtual_test.config import load_test
    responses = [{"point": p, "direction": "+Z"}
                 for p in ("y_stator_top", "y_slider_top", "table_corner")]
    result = run_test(load_test("test3", overrides={
        "responses": responses,
        "acquisition": {"runs": 1, "hits_per_run": 3, "max_hits_per_run": 13}}))
    h5 = write_result(result, tmp_path / "test3.h5", store="frf")
    rows = with_shape_indicators(read_result(h5))
    with h5py.File(h5, "r") as f:
        g = f["sections/test3/identification/modes"]
        freq, shapes = g["frequency_hz"][()], g["shapes"][()]
    assert shapes.shape[0] == 3 and rows
    for r in rows:
        k = int(np.argmin(np.abs(freq - r["peak_hz_mean"])))
        assert abs(freq[k] - r["peak_hz_mean"]) < 1e-9          # the mode's own shape
        mpd, comp = _own_indicators(shapes[:, k])
        assert r["mpd_deg"] == pytest.approx(mpd, rel=1e-9, abs=1e-9)
        assert r["complexity"] == pytest.approx(comp, rel=1e-9, abs=1e-12)
    assert set(SHAPE_INDICATORS) <= set(rows[0])
