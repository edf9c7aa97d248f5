"""The review pages in a real browser (headless chromium via playwright): no horizontal
scrolling at 1280 or 1920 px, every image loads, no console errors, every numeric column has
its unit; at both widths every table fits its box with no cell over two lines, the body
uses the window's width; in print media the tables fit the page and the PDF renders with a
page per section."""

from __future__ import annotations

import re

import pytest
from click.testing import CliRunner

from browser import (A4_PRINT_WIDTH_PX, browser, open_page, page_checks,  # noqa: F401
                     print_pages, table_fit)
from hammerlab.cli import cli
from hammerlab.export.hdf5 import write_result
from hammerlab.virtual_test.chain import run_test
from hammerlab.virtual_test.config import load_test

NUMBER = re.compile(r"^[-+]?\d+(\.\d+)?(e[-+]?\d+)?$")


@pytest.fixture(scope="module")
def report_page(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("browser")
    result = run_test(load_test("test3", overrides={"acquisition": {"runs": 2, "hits_per_run": 5}}))
    h5 = write_result(result, tmp / "test3" / "test3.h5")
    res = CliRunner().invoke(cli, ["report", str(h5), "--out", str(tmp / "rep")])
    assert res.exit_code == 0, res.output
    return tmp / "rep" / "index.html"


#: columns of counts and indices, which carry no unit
INDEX_COLUMNS = ("row", "runs", "mode", "model mode", "test mode", "measurement", "sensor set")


def assert_reviewable(page, errors, failed):
    c = page_checks(page)
    assert c["scrollWidth"] <= c["clientWidth"], "the page scrolls sideways at 1280 px"
    assert c["images"], "no images"
    assert all(i["ok"] for i in c["images"]), [i["src"] for i in c["images"] if not i["ok"]]
    assert not errors, errors
    assert not failed, failed
    cells = page.evaluate("""() => Array.from(document.querySelectorAll('table')).map(t =>
        Array.from(t.querySelectorAll('tr')).slice(1).map(r =>
            Array.from(r.querySelectorAll('td')).map(td => td.textContent.trim())))""")
    for heads, rows in zip(c["headers"], cells):
        for j, h in enumerate(heads):
            numeric = [r[j] for r in rows if j < len(r) and NUMBER.match(r[j])]
            if numeric and h not in INDEX_COLUMNS:
                assert re.search(r"\[[^\]]+\]", h), f"column '{h}' holds numbers but no unit"


def test_single_test_report_in_a_browser(browser, report_page):  # noqa: F811
    page, errors, failed = open_page(browser, report_page)
    assert_reviewable(page, errors, failed)
    assert page.title().startswith("test3")


@pytest.fixture(scope="module")
def index_page(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("index")
    res = CliRunner().invoke(cli, ["run", "test1", "test3", "--runs", "1", "--hits", "3",
                                   "--no-plots", "--out", str(tmp / "results"),
                                   "--format", "csv"])
    assert res.exit_code == 0, res.output
    res = CliRunner().invoke(cli, ["run", "survey", "--runs", "1", "--hits", "3",
                                   "--no-plots", "--out", str(tmp / "results"),
                                   "--format", "csv"])
    assert res.exit_code == 0, res.output
    res = CliRunner().invoke(cli, ["report", str(tmp / "results")])
    assert res.exit_code == 0, res.output
    return tmp / "results" / "report" / "index.html"


def test_cross_test_index_in_a_browser(browser, index_page):  # noqa: F811
    page, errors, failed = open_page(browser, index_page)
    assert_reviewable(page, errors, failed)
    heads = page_checks(page)["headers"][0]
    assert heads[:4] == ["row", "mode shape (paper)", "paper simulation [Hz]",
                         "paper experiment [Hz]"]
    assert any(h.startswith("this model") for h in heads)
    assert any(h.startswith("test1") for h in heads) and any(h.startswith("test3") for h in heads)
    rows = page.evaluate("Array.from(document.querySelectorAll('table')[0].rows).length")
    assert rows == 14                                   # header + the 13 rows of Table 2
    # every test's own page is linked and opens
    links = page.evaluate("Array.from(document.links).map(a => a.href)")
    assert any(l.endswith("test1/index.html") for l in links)
    sub, errors2, failed2 = open_page(browser, index_page.parent / "test3" / "index.html")
    assert_reviewable(sub, errors2, failed2)
    # the modal survey: a Table 2 column from its own shapes, and its page linked
    assert not any(h.startswith("survey survey") for h in heads), heads
    col = next(i for i, h in enumerate(heads) if h.startswith("survey [Hz]"))
    cells = page.evaluate(f"Array.from(document.querySelectorAll('table')[0].rows).slice(1)"
                          f".map(r => r.cells[{col}].textContent)")
    import h5py
    from hammerlab.export.hdf5.codec import read_table
    with h5py.File(index_page.parent.parent / "survey" / "survey.h5", "r") as f:
        modes = read_table(f["survey/modes"])
    by_row = {}
    for m in modes:
        if m["table_row"]:
            by_row.setdefault(int(m["table_row"]), m["frequency_hz"])
    assert by_row, "the survey matched no table row"
    for row, text in enumerate(cells, start=1):
        if row in by_row:
            # the survey's frequency, printed to the digits its std supports
            assert float(text.split()[0]) == pytest.approx(by_row[row], abs=0.051), \
                (row, text, by_row[row])
        else:
            assert text.strip() == "-", (row, text)
    assert any(l.endswith("survey/index.html") for l in links)
    sv, errors3, failed3 = open_page(browser, index_page.parent / "survey" / "index.html")
    assert_reviewable(sv, errors3, failed3)


# ------------------------------------------------------------------ layout at two widths
WIDTHS = (1280, 1920)


@pytest.fixture(scope="module")
def full_report_page(tmp_path_factory):
    """test7 as `hammerlab run` measures it by default (its modes include doubtful ones,
    whose reasons are the longest cells of the summary)."""
    tmp = tmp_path_factory.mktemp("full")
    h5 = write_result(run_test(load_test("test7")), tmp / "test7" / "test7.h5")
    res = CliRunner().invoke(cli, ["report", str(h5), "--out", str(tmp / "rep")])
    assert res.exit_code == 0, res.output
    return tmp / "rep" / "index.html"


def _pages(report_page, index_page, full_report_page=None):
    root = index_page.parent
    extra = {"default test7 report": full_report_page} if full_report_page else {}
    return {**extra, "test report": report_page, "index": index_page,
            "test page of the index": root / "test3" / "index.html",
            "survey": root / "survey" / "index.html"}


@pytest.mark.parametrize("width", WIDTHS)
def test_every_table_fits_and_no_cell_wraps_past_two_lines(browser, report_page,  # noqa: F811
                                                           index_page, full_report_page,
                                                           width):
    assert 'class="doubt-mark"' in full_report_page.read_text()   # the long cells are there
    for name, path in _pages(report_page, index_page, full_report_page).items():
        page, errors, failed = open_page(browser, path, width)
        c = page_checks(page)
        assert c["scrollWidth"] <= c["clientWidth"], f"{name} scrolls sideways at {width}"
        fits = table_fit(page)
        assert fits, name
        for t in fits:
            if t["folded"]:
                continue                  # the extra columns, folded until asked for
            assert t["scrollWidth"] <= t["clientWidth"], (name, width, t)
            assert t["lines"] <= 2, (name, width, t["worst"], t["lines"])
        assert not errors and not failed, (errors, failed)
        page.close()


@pytest.mark.parametrize("width", WIDTHS)
def test_the_body_uses_the_window_and_prose_keeps_a_measure(browser, index_page,  # noqa: F811
                                                            width):
    page, _, _ = open_page(browser, index_page, width)
    body, para = page.evaluate("""() => [document.body.getBoundingClientRect().width,
        Math.max(...Array.from(document.querySelectorAll('p')).map(
            p => p.getBoundingClientRect().width))]""")
    assert body >= 0.9 * width, f"the body is {body} px of a {width} px window"
    font = page.evaluate("parseFloat(getComputedStyle(document.body).fontSize)")
    assert para <= 60 * font, "a paragraph runs wider than a readable measure"
    page.close()


def test_the_survey_mode_table_folds_its_extra_columns(browser, index_page):  # noqa: F811
    from hammerlab.export.survey_report import (MODE_COLUMNS, MODE_MAIN_COLUMNS,
                                                MODE_MORE_COLUMNS)
    assert set(MODE_MAIN_COLUMNS) | set(MODE_MORE_COLUMNS) == set(MODE_COLUMNS)
    page, _, _ = open_page(browser, index_page.parent / "survey" / "index.html", 1280)
    heads = page_checks(page)["headers"]
    assert len(heads[1]) == len(MODE_MAIN_COLUMNS)   # [0]: the settings
    assert page.evaluate("document.querySelectorAll('details.more-columns table').length") == 1
    page.evaluate("document.querySelector('details.more-columns').open = true")
    more = [t for t in table_fit(page) if not t["folded"]]
    assert len(more) == len(table_fit(page))
    page.close()


def test_the_index_title_says_what_it_holds_in_words(browser, index_page):  # noqa: F811
    page, _, _ = open_page(browser, index_page, 1280)
    h1 = page.evaluate("document.querySelector('h1').textContent")
    assert h1.endswith(": 2 tests and 1 modal survey"), h1
    assert "surveys" not in page.title() and "2 tests" in page.title()
    page.close()


def test_pages_print_as_a_report(browser, report_page, index_page,  # noqa: F811
                                 full_report_page):
    for name, path in _pages(report_page, index_page, full_report_page).items():
        page, _, _ = open_page(browser, path, A4_PRINT_WIDTH_PX)
        page.emulate_media(media="print")
        for t in table_fit(page):
            assert t["scrollWidth"] <= t["clientWidth"], (name, "clipped in print", t)
            assert t["right"] <= t["pageWidth"] + 1, (name, "wider than the page", t)
        imgs = page.evaluate("""() => Array.from(document.images).map(i =>
            i.getBoundingClientRect().right)""")
        assert all(r <= A4_PRINT_WIDTH_PX + 1 for r in imgs), (name, imgs)
        # the folded columns print open
        hidden = page.evaluate("""() => Array.from(document.querySelectorAll('details table'))
            .filter(t => t.getBoundingClientRect().height === 0).length""")
        assert hidden == 0, name
        n_sections = page.evaluate("document.querySelectorAll('h2').length")
        pdf, pages = print_pages(page)
        assert pdf[:5] == b"%PDF-", name
        # each section after the first starts a page of its own
        assert pages >= n_sections, (name, pages, n_sections)
        page.close()


def test_figures_stand_two_abreast_at_1920_and_one_a_row_at_1280(browser,  # noqa: F811
                                                                 report_page):
    rows = {}
    for width in WIDTHS:
        page, _, _ = open_page(browser, report_page, width)
        tops = page.evaluate("""() => Array.from(document.querySelectorAll(
            'div.figures > figure')).map(f => Math.round(f.getBoundingClientRect().top))""")
        assert len(tops) >= 2
        rows[width] = len(set(tops))
        page.close()
    assert rows[1280] == len(tops)              # one a row
    assert rows[1920] < len(tops)               # some share a row
