"""Doubt shown, not hidden (docs/doubt.md): the three rules of `identification.doubt.judge`
on constructed inputs, each on both sides of its threshold; what counts as another
candidate pole (and that a mode's own poles never do); a known close pair identified from
its FRF; a doubtful mode keeps its partner and loses its row; and the flag with its reason
through the real command line: the terminal table, summary.csv, the JSON, the HDF5
summary, the HTML pages and `hammerlab identify`."""

from __future__ import annotations

import csv
import html
import json
import os
import re
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import h5py
import numpy as np
import pytest

from hammerlab.comparison.matching import assign_rows
from hammerlab.comparison.table import load_table
from hammerlab.identification.classes import FREQUENCY, VECTOR
from hammerlab.identification.doubt import (DOUBT_MAC, DOUBT_MPC, Doubt, half_power_band,
                                            judge, model_candidates, picked_candidates)
from hammerlab.identification.wideband import identify
from hammerlab.structure.modal import modes
from hammerlab.structure.model import assemble
from hammerlab.virtual_test.chain import stage_with_sensors
from hammerlab.virtual_test.config import load_test
from hammerlab.virtual_test.summary import ModeEstimate, shared_partner, summarise

ROOT = Path(__file__).resolve().parents[1]
CALIBRATED = ROOT / "configs" / "stage.calibrated.yaml"


# ----------------------------------------------------------------------------- the rules
def test_mpc_below_0_9_is_doubtful_over_two_channels_only():
    low = judge(mpc=0.89, n_channels=2)
    assert low.doubtful and low.text == "MPC 0.89 < 0.9"
    assert not judge(mpc=0.91, n_channels=2).doubtful
    # with one channel the MPC is 1 by construction: a value there says nothing
    assert not judge(mpc=0.89, n_channels=1).doubtful
    assert not judge(mpc=None, n_channels=6).doubtful
    assert not judge(mpc=float("nan"), n_channels=6).doubtful
    # the reason never shows the threshold itself as the value
    assert judge(mpc=0.8999, n_channels=3).text == "MPC 0.8999 < 0.9"
    assert DOUBT_MPC == 0.9


def test_mac_above_0_5_with_two_model_modes_is_doubtful_over_three_channels():
    two = judge(n_channels=3, model_macs=[(3, 0.58), (4, 0.52)])
    assert two.doubtful and two.text == "MAC 0.58 / 0.52 with model modes 3 and 4"
    assert not judge(n_channels=3, model_macs=[(3, 0.58), (4, 0.49)]).doubtful
    assert not judge(n_channels=3, model_macs=[(3, 0.99)]).doubtful
    # the two highest are named, highest first
    three = judge(n_channels=4, model_macs=[(3, 0.58), (4, 0.51), (5, 0.9)])
    assert three.text == "MAC 0.90 / 0.58 with model modes 5 and 3"
    # two channels cannot pair a shape with a model mode by MAC
    assert not judge(n_channels=2, model_macs=[(3, 0.9), (4, 0.9)]).doubtful
    assert judge(n_channels=3, model_macs=[(1, 0.5001), (2, 0.9)]).text.startswith(
        "MAC 0.90 / 0.5001")
    assert DOUBT_MAC == 0.5


def test_a_candidate_inside_the_half_power_band_is_doubtful_just_outside_not():
    band = (141.9, 143.5)
    inside = judge(band_hz=band, candidates_hz=[143.1])
    assert inside.text == "candidate pole at 143.1 Hz inside the half-power band 141.9-143.5 Hz"
    assert judge(band_hz=band, candidates_hz=[143.5]).doubtful          # the band is closed
    assert not judge(band_hz=band, candidates_hz=[143.6, 141.8]).doubtful
    assert not judge(band_hz=None, candidates_hz=[143.1]).doubtful
    two = judge(band_hz=band, candidates_hz=[143.2, 142.0])
    assert two.text == ("candidate poles at 142.0, 143.2 Hz inside the half-power band "
                        "141.9-143.5 Hz")
    # every reason, joined
    all3 = judge(mpc=0.5, n_channels=3, model_macs=[(3, 0.8), (4, 0.7)], band_hz=band,
                 candidates_hz=[142.0])
    assert len(all3.reasons) == 3 and all3.text.count("; ") == 2
    assert not Doubt().doubtful and Doubt().text == ""


def test_half_power_band_is_f_times_one_plus_minus_zeta():
    assert half_power_band(142.7, 0.0056) == pytest.approx((142.7 * 0.9944, 142.7 * 1.0056))
    # at the band's edges a lightly damped mode's response is 3 dB below its peak
    f, z = 100.0, 0.01
    lo, hi = half_power_band(f, z)
    w, wn = 2 * np.pi * np.array([lo, f, hi]), 2 * np.pi * f
    h = np.abs(1.0 / (wn ** 2 - w ** 2 + 2j * z * wn * w))
    assert h[[0, 2]] / h[1] == pytest.approx(2 ** -0.5, rel=0.02)


# ----------------------------------------------------------------------------- candidates
def pole(f_hz, zeta):
    w = 2 * np.pi * f_hz
    return complex(-zeta * w, w * np.sqrt(1 - zeta ** 2))


def diagram(mode_poles, background=(), extra=(), max_order=20, scatter_hz=0.02):
    """A constructed `Identification`: the modes ``mode_poles`` ((f, zeta) each), each with
    its cluster of one class-s pole per order (scattered by ``scatter_hz``), the background
    poles, and ``extra`` poles ``(f, zeta, orders, class, selected)``."""
    order, lam, stab, sel = [], [], [], []
    rng = np.random.default_rng(0)
    for q in range(1, max_order + 1):
        for r, (f, z) in enumerate(mode_poles):
            order.append(q)
            lam.append(pole(f + scatter_hz * rng.standard_normal(), z))
            stab.append(VECTOR)
            sel.append(r)
    for f, z, orders, cls, selected in extra:
        for q in orders:
            order.append(q)
            lam.append(pole(f + scatter_hz * rng.standard_normal(), z))
            stab.append(cls)
            sel.append(selected)
    lam = np.array(lam)
    wn = np.abs(lam)
    return SimpleNamespace(
        frequency_hz=np.array([f for f, _ in mode_poles]),
        damping_ratio=np.array([z for _, z in mode_poles]),
        modal_pole_rad_s=np.array([pole(f, z) for f, z in mode_poles]),
        background_pole_rad_s=np.array([pole(f, z) for f, z in background], complex),
        pole_order=np.array(order), pole_rad_s=lam, pole_frequency_hz=wn / (2 * np.pi),
        pole_damping_ratio=-lam.real / wn, pole_stability=np.array(stab),
        pole_selected=np.array(sel), indicator_frequency_hz=np.arange(0.0, 400.0, 0.5))


TOP = range(11, 21)            # the top ten orders of a diagram to order 20


def test_another_mode_inside_the_band_is_a_candidate_outside_not():
    band, c = model_candidates(diagram([(100.0, 0.01), (100.9, 0.01)]), 0)
    assert band == pytest.approx((99.0, 101.0))
    assert c == pytest.approx((100.9,), abs=1e-9)
    assert model_candidates(diagram([(100.0, 0.01), (101.1, 0.01)]), 0)[1] == ()


def test_physical_background_poles_in_band_count_others_not():
    def cands(bg):
        return model_candidates(diagram([(100.0, 0.01)], background=bg), 0)[1]
    assert cands([(99.3, 0.02)]) == pytest.approx((99.3,))
    assert cands([(98.9, 0.02)]) == ()                        # just outside the band
    assert cands([(99.3, 0.6)]) == ()                         # beyond the selection's bound
    bad = diagram([(100.0, 0.01)])
    bad.background_pole_rad_s = np.array([complex(+0.5, 2 * np.pi * 99.5)])   # unstable
    assert model_candidates(bad, 0)[1] == ()


def test_the_modes_own_poles_never_count():
    # its cluster at every order, scattered over a tenth of its band: nothing
    assert model_candidates(diagram([(100.0, 0.01)], scatter_hz=0.1), 0)[1] == ()
    # orders where the cluster has no pole: the pole there nearest the mode is its own
    # (a mode the diagram did not stabilise, e.g. one the model search added)
    lone = diagram([], extra=[(100.0, 0.01, range(1, 21), VECTOR, -1)])
    lone.frequency_hz, lone.damping_ratio = np.array([100.0]), np.array([0.01])
    lone.modal_pole_rad_s = np.array([pole(100.0, 0.01)])
    assert model_candidates(lone, 0)[1] == ()
    # its own column is its cluster's even where another column is nearer its refined
    # pole: the refined mode at 100.0 Hz between its cluster (100.3) and another (99.9)
    between = diagram([(100.3, 0.01)], extra=[(99.9, 0.01, TOP, VECTOR, -1)])
    between.frequency_hz, between.modal_pole_rad_s = np.array([100.0]), np.array(
        [pole(100.0, 0.01)])
    assert model_candidates(between, 0)[1] == pytest.approx((99.9,), abs=0.05)
    # a heavily damped noise pole at one or two orders is no column
    noise = diagram([(100.0, 0.01)], extra=[(100.4, 0.15, [17, 19], VECTOR, -1)])
    assert model_candidates(noise, 0)[1] == ()


def test_a_stable_column_beside_the_modes_own_is_a_candidate():
    def cands(orders, cls=VECTOR, f=100.5):
        d = diagram([(100.0, 0.01)], extra=[(f, 0.012, orders, cls, -1)])
        return model_candidates(d, 0)[1]
    assert cands(TOP[:6]) == pytest.approx((100.5,), abs=0.05)     # 6 of the top 10
    assert cands(TOP[:5]) == pytest.approx((100.5,), abs=0.05)     # half of them
    assert cands(TOP[:4]) == ()                                    # fewer than half
    assert cands(range(1, 11)) == ()                               # low orders only
    assert cands(TOP, cls=FREQUENCY) == ()                         # not stable in all
    assert cands(TOP, f=101.2) == ()                               # outside the band
    # a column on a background pole is that pole, counted once
    d = diagram([(100.0, 0.01)], background=[(100.52, 0.012)],
                extra=[(100.5, 0.012, TOP, VECTOR, -1)])
    assert model_candidates(d, 0)[1] == pytest.approx((100.52,))


def test_a_close_pair_identified_from_its_frf_flags_both_modes():
    """Two 2 % modes 1.5 Hz apart (each inside the other's half-power band, +-2 Hz) are
    both identified and both doubtful, each naming the other; 4 Hz apart, neither."""
    f = np.arange(0.0, 400.5, 0.5)
    w = 2 * np.pi * f
    shapes = np.array([[1.0, 0.6], [0.5, -1.0], [0.8, 0.9]])
    rng = np.random.default_rng(1)
    for f2, doubtful in ((101.5, True), (104.0, False)):
        H = np.zeros((3, f.size), complex)
        for fr, phi in ((100.0, shapes[:, 0]), (f2, shapes[:, 1])):
            wr = 2 * np.pi * fr
            H += -w ** 2 * phi[:, None] / (wr ** 2 - w ** 2 + 2j * 0.02 * wr * w)
        H += 1e-4 * np.abs(H).max() * (rng.standard_normal(H.shape)
                                       + 1j * rng.standard_normal(H.shape))
        idf = identify(f, H, band_hz=(50.0, 200.0), max_order=30)
        assert idf.frequency_hz == pytest.approx([100.0, f2], abs=0.05)
        for r in range(2):
            band, c = model_candidates(idf, r)
            d = judge(mpc=float(idf.mpc[r]), n_channels=3, band_hz=band, candidates_hz=c)
            assert d.doubtful is doubtful
            if doubtful:
                assert c == pytest.approx([idf.frequency_hz[1 - r]], abs=0.01)


def test_peak_picking_candidates_are_other_peaks_of_the_channel_in_the_band():
    band, c = picked_candidates(100.0, 0.01, other_modes_hz=[100.8, 101.2])
    assert band == pytest.approx((99.0, 101.0)) and c == (100.8,)
    # a run's second peak in the band, which the grouping set aside; its own peak not
    _, c = picked_candidates(100.0, 0.01, run_peaks_hz=[[99.9, 100.6], [100.1],
                                                        [100.0, 103.0]])
    assert c == (100.6,)
    # the same peak from several runs, and the other mode it belongs to, once
    _, c = picked_candidates(100.0, 0.01, other_modes_hz=[100.7],
                             run_peaks_hz=[[100.0, 100.6], [100.1, 100.75]], same_hz=3.0)
    assert c == (100.7,)
    assert picked_candidates(100.0, float("nan"), other_modes_hz=[100.1])[1] == ()


def test_a_mode_sharing_a_doubtful_modes_partner_says_so():
    est = [ModeEstimate(0, 100.0, 0.0, 0.01, 0.0, 4), ModeEstimate(1, 100.2, 0.0, 0.01, 0.0, 4),
           ModeEstimate(0, 300.0, 0.0, 0.01, 0.0, 4)]
    bad = Doubt(("MPC 0.50 < 0.9",))
    out = shared_partner([bad, Doubt(), Doubt()], [6, 6, 9], est)
    assert out[0] is bad and not out[2].doubtful
    assert out[1].doubtful and out[1].text == "its model mode 7 is that of a doubtful mode " \
                                              "(100.0 Hz)"


def test_a_doubtful_mode_keeps_its_partner_and_gets_no_row():
    spec = load_test("test3")
    m = modes(assemble(stage_with_sensors(spec)))
    table = load_table(spec.table_path)
    assignment = assign_rows(table, m, rows=spec.table_rows)
    j = sorted(assignment.row_of)[0]
    f, z = float(m.frequency_hz[j]), float(m.damping_ratio[j])
    band = half_power_band(f, z)

    def row(candidates):
        e = ModeEstimate(0, f, 0.01, z, 0.0, 4, band_hz=band, candidates_hz=candidates)
        return summarise(spec, m, [e], table, "polymax", nominal=(m, assignment))[0]
    clean, flagged = row(()), row((f * (1 + 0.5 * z),))
    assert clean.table_row == assignment.row_of[j].table.row and not clean.doubtful
    assert flagged.doubtful and "inside the half-power band" in flagged.doubt
    assert flagged.table_row is None and flagged.error_pct is None
    assert flagged.model_mode == clean.model_mode == j + 1
    # a candidate just outside the band leaves the row
    assert row((f * (1 + 1.01 * z),)).table_row == clean.table_row


# ----------------------------------------------------------------------------- the CLI
def _env():
    path = os.environ.get("PYTHONPATH")
    return {**os.environ, "PYTHONPATH": str(ROOT) + (os.pathsep + path if path else "")}


def cli(*args):
    p = subprocess.run([sys.executable, "-m", "hammerlab", *map(str, args)],
                       capture_output=True, text=True, env=_env())
    assert p.returncode == 0, f"hammerlab {' '.join(map(str, args))}:\n{p.stderr}"
    assert "Traceback" not in p.stderr
    return p.stdout


BAND = re.compile(r"candidate poles? at ([\d., ]+) Hz inside the half-power band "
                  r"([\d.]+)-([\d.]+) Hz")


@pytest.fixture(scope="module")
def calibrated_test4(tmp_path_factory):
    """test4 on the calibrated stage (`--config`), whose 981 Hz mode (row 12 of Table 2 in
    `modes --compare`) has the 992 Hz mode inside its half-power band: the JSON of one
    run, the terminal table of the same run again."""
    out = tmp_path_factory.mktemp("doubt")
    rows = json.loads(cli("run", "test4", "--config", CALIBRATED, "--out", out / "json",
                          "--no-plots", "--format", "json"))
    table = cli("run", "test4", "--config", CALIBRATED, "--out", out / "table", "--no-plots")
    return out, rows, table


def test_run_flags_a_doubtful_mode_everywhere_and_gives_it_no_row(calibrated_test4):
    out, rows, table = calibrated_test4
    bad = [r for r in rows if r["doubtful"]]
    assert bad, "test4 on the calibrated stage has a doubtful mode"
    model = {r["model_mode"]: r for r in json.loads(cli("modes", "--config", CALIBRATED,
                                                        "--compare", "--format", "json"))
             if r["model_mode"] is not None}
    lost = []
    for r in rows:
        assert (r["doubt"] != "") == r["doubtful"]
        if not r["doubtful"]:
            continue
        assert r["table_row"] is None and r["error_pct"] is None
        assert r["model_mode"] is not None                       # it keeps its partner
        if r["model_mode"] in model:                             # ... which has a row
            lost.append(r)
        m = BAND.search(r["doubt"])
        assert m, r["doubt"]
        lo, hi = float(m.group(2)), float(m.group(3))
        assert all(lo <= float(c) <= hi for c in m.group(1).split(","))
        # the band is the mode's own f (1 +- zeta), the pooled model's estimate: the runs'
        # mean within the scatter of the runs
        want = half_power_band(r["peak_hz_mean"], r["damping_ratio_mean"])
        rel = max(2e-3, 3 * (r["peak_hz_std"] + r["damping_ratio_std"] * r["peak_hz_mean"])
                  / r["peak_hz_mean"])
        assert (lo, hi) == pytest.approx(want, rel=rel)
    assert lost, "a doubtful mode whose model partner has a row in modes --compare"
    # summary.csv: the same flags and reasons, no row
    with open(out / "json" / "test4" / "summary.csv", newline="") as fh:
        csv_rows = list(csv.DictReader(fh))
    assert [c["doubtful"] for c in csv_rows] == ["yes" if r["doubtful"] else "no"
                                                 for r in rows]
    assert [c["doubt"] for c in csv_rows] == [r["doubt"] for r in rows]
    assert all(c["table_row"] == "" for c in csv_rows if c["doubtful"] == "yes")
    # the terminal table (the same seed, the same modes): the flag and the reason on each
    # mode's line, and no row where it is doubtful
    head, rule, *lines = [x for x in table.splitlines() if x.strip()][2:]
    spans = [(m.start(), m.end()) for m in re.finditer(r"-+", rule)]
    names = [head[a:b].strip() for a, b in spans]
    assert "doubtful" in names and "doubt (why)" in names
    shown = [dict(zip(names, (x[a:b].strip() for a, b in spans))) for x in lines[:len(rows)]]
    for r, cells in zip(rows, shown):
        # the terminal prints the frequency to the digits its std supports
        shown_hz = cells["peak [Hz]"]
        digits = len(shown_hz.split(".")[1]) if "." in shown_hz else 0
        assert shown_hz and float(shown_hz) == pytest.approx(
            r["peak_hz_mean"], abs=0.5 * 10.0 ** -digits + 1e-9)
        assert cells["doubtful"] == ("yes" if r["doubtful"] else "no")
        assert cells["doubt (why)"] == r["doubt"]
        if r["doubtful"]:
            assert cells["row"] == "-"


def test_the_hdf5_summary_and_the_html_show_the_flag(calibrated_test4, tmp_path):
    out, rows, _ = calibrated_test4
    h5 = out / "json" / "test4" / "test4.h5"
    with h5py.File(h5, "r") as f:                                # plain h5py reads it
        summary = f["sections/test4/summary"][()]
        comparison = f["sections/test4/comparison"][()]
    doubt = [x.decode() if isinstance(x, bytes) else str(x) for x in summary["doubt"]]
    assert [bool(x) for x in summary["doubtful"]] == [r["doubtful"] for r in rows]
    assert doubt == [r["doubt"] for r in rows]
    assert not any(bool(x) for x in comparison["doubtful"])
    # hammerlab's own checker passes the file
    from hammerlab.export.hdf5 import check_file
    check_file(h5)
    # the test's page: a visible marker with the reason as tooltip, the reason as text
    cli("report", h5, "--out", tmp_path / "page")
    page = (tmp_path / "page" / "index.html").read_text(encoding="utf-8")
    for r in rows:
        if r["doubtful"]:
            why = html.escape(r["doubt"], quote=True)
            assert f'<td class="doubt-mark" title="{why}">\u26a0 doubtful</td>' in page
            assert f"<td>{why}</td>" in page
            assert f"{r['peak_hz_mean']:.2f} Hz" in page.split('class="doubt-note"')[1]
    # the index over the folder lists it under the doubtful modes, not in Table 2
    cli("report", out / "json", "--out", tmp_path / "index")
    index = (tmp_path / "index" / "index.html").read_text(encoding="utf-8")
    listed = index.split("Doubtful modes (no row in Table 2)")[1]
    assert all(html.escape(r["doubt"], quote=True) in listed for r in rows if r["doubtful"])


def test_identify_shows_the_same_doubt(calibrated_test4):
    out, rows, _ = calibrated_test4
    h5 = out / "json" / "test4" / "test4.h5"
    got = json.loads(cli("identify", h5, "--format", "json", "--out", out / "id"))
    bad_run = {round(r["peak_hz_mean"], 1) for r in rows if r["doubtful"]}
    bad_id = {round(r["frequency_hz"], 1) for r in got if r["doubtful"]}
    assert bad_id == bad_run and bad_id
    assert all(BAND.search(r["doubt"]) for r in got if r["doubtful"])
    with open(out / "id" / "modes.csv", newline="") as fh:
        csv_rows = list(csv.DictReader(fh))
    assert [c["doubt"] for c in csv_rows] == [r["doubt"] for r in got]
    table = cli("identify", h5, "--out", out / "id2")
    assert all(r["doubt"] in table for r in got if r["doubtful"])


def test_default_stage_test7_pair_is_doubtful_both_ways(tmp_path):
    """test7 on the paper's stage identifies the 934 and 944 Hz modes (the air-foot's x
    and the fine stage's rx, 1.3-2 % damped, 10 Hz apart): each lies inside the other's
    half-power band, so both are doubtful, each naming the other."""
    rows = json.loads(cli("run", "test7", "--out", tmp_path, "--no-plots", "--format",
                          "json"))
    bad = [r for r in rows if r["doubtful"]]
    assert len(bad) == 2
    for r, other in ((bad[0], bad[1]), (bad[1], bad[0])):
        at = float(BAND.search(r["doubt"]).group(1))
        assert at == pytest.approx(other["peak_hz_mean"], abs=0.1)
        assert r["table_row"] is None
    assert not any(r["doubtful"] for r in rows if r not in bad)
