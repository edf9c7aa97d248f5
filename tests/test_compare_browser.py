"""`hammerlab compare` in a real CLI process, its page in headless chromium: a virtual
test3 against its own UFF export identified as a measured file, and against a second
virtual test, the stage model and a campaign's index."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from browser import browser, open_page  # noqa: F401 - the fixture
from test_report_browser import assert_reviewable

ROOT = Path(__file__).resolve().parents[1]


def _cli(*args):
    return subprocess.run([sys.executable, "-c", "from hammerlab.cli import main; main()",
                           *map(str, args)], capture_output=True, text=True)


def _rows(path):
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Two virtual test3 runs (seeds 1 and 7, 2 runs of 10 hits) and the first's export."""
    tmp = tmp_path_factory.mktemp("cmp")
    for seed in (1, 7):
        r = _cli("run", "test3", "--runs", 2, "--hits", 10, "--seed", seed, "--no-plots",
                 "--out", tmp / f"s{seed}")
        assert r.returncode == 0, r.stderr
    h5 = tmp / "s1" / "test3" / "test3.h5"
    uff = tmp / "test3.uff"
    r = _cli("export", h5, "--uff", uff)
    assert r.returncode == 0, r.stderr
    return tmp, h5, tmp / "s7" / "test3" / "test3.h5", uff


def _page_rows(page):
    """Per h2 section, the number of body rows of the table that follows it."""
    return page.evaluate("""() => Array.from(document.querySelectorAll('h2')).map(h => {
        let n = h.nextElementSibling;
        while (n && n.tagName !== 'DIV' && n.tagName !== 'H2') n = n.nextElementSibling;
        const t = n && n.tagName === 'DIV' ? n.querySelector('table') : null;
        return [h.textContent, t ? t.querySelectorAll('tr').length - 1 : -1];
    })""")


def test_compare_a_test_with_its_own_export(browser, runs, tmp_path):  # noqa: F811
    """The export identified as a measured file (the 0.5 s window removed) pairs 1:1
    with the test's modes, zero difference within 3 combined std; the page has one row
    per pair, the overlaid FRF image loads, the headers carry units."""
    tmp, h5, _, uff = runs
    from hammerlab.export.hdf5 import read_result
    from hammerlab.measured import read_measured
    v = read_measured(uff).channels[0].vector
    assert np.allclose(v, [0, 0, 1]), f"dataset 18's local z read as {v.tolist()}, not +Z"
    out = tmp_path / "page"
    r = _cli("compare", h5, uff, "--exp-window", "0.5s", "--out", out)
    assert r.returncode == 0, r.stderr
    n = len(read_result(h5).identification.modes["frequency_hz"])
    rows = _rows(out / "compare.csv")
    pairs = [x for x in rows if x["mode A [-]"] and x["mode B [-]"]]
    assert len(pairs) == n
    for x in pairs:
        assert x["mode A [-]"] == x["mode B [-]"]
        assert abs(float(x["A - B [Hz]"])) <= 3 * float(x["combined std [Hz]"]) + 1e-3, x
    assert (out / "frf_1.png").is_file()
    page, errors, failed = open_page(browser, out / "compare.html")
    assert_reviewable(page, errors, failed)
    sections = dict(_page_rows(page))
    title = next(k for k in sections if "against" in k)
    assert sections[title] == n
    imgs = page.evaluate("() => Array.from(document.images).map(i => [i.naturalWidth, "
                         "i.naturalHeight])")
    assert len(imgs) == 1 and all(w > 0 and h > 0 for w, h in imgs)


def test_compare_tests_model_and_campaign(browser, runs, tmp_path):  # noqa: F811
    """Two virtual tests, the stage model and a campaign index: the second test pairs
    1:1 with the first by frequency at their one shared DOF; the model's pairs are the
    ones `correlate` gives; one overlaid FRF (the two tests) and one distribution
    image per campaign mode, all loading in the browser."""
    tmp, h5, h5b, _ = runs
    camp = tmp_path / "camp"
    camp.mkdir()
    rng = np.random.default_rng(3)
    values = {"80": 77.9 + rng.normal(0, 0.3, 6), "140": 128.9 + rng.normal(0, 0.5, 6)}
    with open(camp / "index.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["case_id", "study", "test", "status", "error"]
                   + [f"mode_{m}_{s}" for m in values
                      for s in ("hz_mean", "hz_std", "damping_ratio_mean",
                                "damping_ratio_std")])
        for k in range(6):
            w.writerow([f"c{k}", "s", "test3", "ok", ""]
                       + [x for m in values for x in (values[m][k], 0.02, 0.011, 5e-4)])
        w.writerow(["c6", "s", "test3", "failed", "boom"] + [""] * 8)
    out = tmp_path / "page"
    r = _cli("compare", h5, h5b, ROOT / "hammerlab" / "configs" / "stage.yaml", camp,
             "--out", out)
    assert r.returncode == 0, r.stderr
    rows = _rows(out / "compare.csv")
    camp_rows = [x for x in rows if x["source B"] == "camp" and x["mode B [-]"]]
    got = sorted(float(x["frequency B [Hz]"]) for x in camp_rows)
    np.testing.assert_allclose(got, sorted(np.mean(v) for v in values.values()), rtol=1e-12)
    stds = sorted(float(x["std B [Hz]"]) for x in camp_rows)
    np.testing.assert_allclose(stds, sorted(np.std(v, ddof=1) for v in values.values()),
                               rtol=1e-9)
    # two sources of one name: the second is named by its path as given
    other = [x for x in rows if x["source B"] == str(h5b)]
    assert other and all(x["paired by"] == "frequency" for x in other)
    paired = [x for x in other if x["mode A [-]"] and x["mode B [-]"]]
    assert len(paired) >= 12
    r2 = _cli("correlate", h5, ROOT / "hammerlab" / "configs" / "stage.yaml", "--out",
              tmp_path / "cor")
    assert r2.returncode == 0, r2.stderr
    want = [(x["mode A [-]"], x["mode B [-]"]) for x in _rows(tmp_path / "cor" /
                                                               "correlation.csv")]
    model = [(x["mode A [-]"], x["mode B [-]"]) for x in rows if x["source B"] == "stage"]
    assert model == want
    assert {p.name for p in out.glob("*.png")} == {"frf_1.png", "distribution_1.png",
                                                   "distribution_2.png"}
    page, errors, failed = open_page(browser, out / "compare.html")
    assert_reviewable(page, errors, failed)
    imgs = page.evaluate("() => Array.from(document.images).map(i => i.naturalWidth)")
    assert len(imgs) == 3 and min(imgs) > 0
