"""The review pages in a real browser (headless chromium via playwright): no horizontal
scrolling at 1280 px, every image loads, no console errors, every numeric column has its
unit."""

from __future__ import annotations

import re

import pytest
from click.testing import CliRunner

from browser import browser, open_page, page_checks  # noqa: F401 - the fixture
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
    col = next(i for i, h in enumerate(heads) if h.startswith("survey survey"))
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
