"""Tests with one, two and six response channels, end to end through the command line.

Every command is the real CLI in a child process (``python -m hammerlab ...``): ``run``
(default identification, ``processing.method: polymax``), ``identify`` (both methods) on
the written file, ``export --uff``, ``report``, ``inspect``, ``modes`` and a small
``campaign``. The tests are test3's hit (the y-motor slider, -Z) measured at one, two and
six points and directions, with short runs.

What the wide-band method promises with several channels: one identification over all
channels, each mode reported once, on the channel where its (mean) shape is largest; the
shapes and residues over every channel. Peak picking (`identify --method peaks`) looks at
each channel on its own, so its frequencies of a mode must agree across the channels and
with the wide-band one.
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

from hammerlab.campaigns.case_index import mode_prefix
from hammerlab.comparison.table import load_table

ROOT = Path(__file__).resolve().parents[1]
TEST3 = ROOT / "configs" / "tests" / "test3.yaml"
REFERENCE = "y_slider_top:-Z"
#: the response channels of each case: test3's own, a second Z point on the other body, and
#: six points over both bodies and all three directions
RESPONSES = {
    1: [("y_stator_top", "+Z")],
    2: [("y_stator_top", "+Z"), ("y_slider_top", "+Z")],
    6: [("y_stator_top", "+Z"), ("y_slider_top", "+Z"), ("table_corner", "+Z"),
        ("table_centre", "+Z"), ("y_stator_side", "+Y"), ("y_stator_end", "+X")],
}
RUNS, HITS = 2, 4
#: an identified mode lies this close to its partner in the tested model (sensor masses
#: included), as in test_identify_cli
MODEL_HZ = 0.5
#: a peak picked on one channel lies this close to the wide-band estimate of the same mode
#: (one line of the 0.5 Hz resolution)
PEAK_HZ = 0.5
#: the accelerometers' added mass lowers a natural frequency of the bare stage model by at
#: most this fraction (six 50 g sensors on the fine and coarse stages), and never raises it
MASS_LOADING_REL = 0.01
#: the two strongest modes of each channel (by the pooled |H1| at the mode) are checked
STRONGEST = 2


def _env():
    path = os.environ.get("PYTHONPATH")
    return {**os.environ, "PYTHONPATH": str(ROOT) + (os.pathsep + path if path else "")}


def hammerlab(*args):
    """``python -m hammerlab ARGS`` in a child process; the completed process."""
    return subprocess.run([sys.executable, "-m", "hammerlab", *map(str, args)],
                          capture_output=True, text=True, env=_env())


def ok(*args):
    p = hammerlab(*args)
    assert p.returncode == 0, f"hammerlab {' '.join(map(str, args))}:\n{p.stderr}"
    assert "Traceback" not in p.stderr
    return p


def dof_ids(n):
    return [f"{point}:{direction}" for point, direction in RESPONSES[n]]


class Lab:
    """The cases' configs, runs and commands, each made once per module on first use."""

    def __init__(self, root: Path):
        self.root = root
        self._done: dict = {}

    def _once(self, key, make):
        if key not in self._done:
            self._done[key] = make()
        return self._done[key]

    def config(self, n) -> Path:
        def make():
            path = self.root / f"resp{n}.yaml"
            path.write_text(yaml.safe_dump({
                # the servo extension: the modes these channels were chosen to see
                "extends": str(TEST3), "name": f"resp{n}", "stage": "stage.servo",
                "responses": [{"point": p, "direction": d} for p, d in RESPONSES[n]]}))
            return path
        return self._once(("config", n), make)

    def run(self, n) -> list:
        """The summary rows ``run --format json`` printed."""
        def make():
            p = ok("run", self.config(n), "--out", self.root / "out", "--runs", RUNS,
                   "--hits", HITS, "--format", "json")
            return json.loads(p.stdout)
        return self._once(("run", n), make)

    def folder(self, n) -> Path:
        self.run(n)
        return self.root / "out" / f"resp{n}"

    def h5(self, n) -> Path:
        return self.folder(n) / f"resp{n}.h5"

    def identify(self, n, method) -> list:
        return self._once(("identify", n, method), lambda: json.loads(ok(
            "identify", self.h5(n), "--method", method, "--format", "json",
            "--out", self.root / f"id{n}_{method}").stdout))

    def model_modes(self) -> list:
        return self._once("modes", lambda: json.loads(ok("modes", "--config", "stage.servo", "--format",
                                                          "json").stdout))


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    return Lab(tmp_path_factory.mktemp("multi_response"))


def _pooled(path, name):
    with h5py.File(path, "r") as f:
        g = f[f"sections/{name}"]
        return (g["average/frequency_hz"][()], g["average/H1"][()],
                g["identification/modes/frequency_hz"][()],
                g["identification/modes/shapes"][()])


@pytest.mark.parametrize("n", [1, 2, 6])
def test_run_reports_each_mode_once_on_the_channel_of_its_largest_shape_component(lab, n):
    rows = lab.run(n)
    chans = dof_ids(n)
    assert rows and {r["test"] for r in rows} == {f"resp{n}"}
    assert {r["method"] for r in rows} == {"polymax"}
    assert {r["reference"] for r in rows} == {REFERENCE}
    _, _, f_id, shapes = _pooled(lab.h5(n), f"resp{n}")
    assert shapes.shape == (n, f_id.size) and f_id.size == len(rows)
    # one row per identified mode, none twice, each on its shape's largest component
    np.testing.assert_allclose(sorted(r["peak_hz_mean"] for r in rows), np.sort(f_id),
                               rtol=1e-12)
    for r in rows:
        k = int(np.argmin(np.abs(f_id - r["peak_hz_mean"])))
        assert r["channel"] == chans[int(np.argmax(np.abs(shapes[:, k])))]
        assert r["n_runs"] >= 1 and 0 < r["damping_ratio_mean"] < 0.5
    # the table rows are in channel order, as summary.csv holds them
    assert [r["channel"] for r in rows] == sorted((r["channel"] for r in rows),
                                                  key=chans.index)
    with open(lab.folder(n) / "summary.csv", newline="") as fh:
        written = list(csv.DictReader(fh))
    assert [w["channel"] for w in written] == [r["channel"] for r in rows]
    np.testing.assert_allclose([float(w["peak_hz_mean"]) for w in written],
                               [r["peak_hz_mean"] for r in rows], rtol=1e-9)


def _modal_peaks(path, name):
    """The pooled identification's modes: natural frequencies (n_modes,) and each mode's
    own peak in each channel's FRF, ``w_n |R| / zeta`` (n_out, n_modes): a mode's strength
    on a channel, apart from the skirts of its neighbours."""
    with h5py.File(path, "r") as f:
        d = f[f"sections/{name}/identification/diagram/modes"]
        fn, zeta, R = d["frequency_hz"][()], d["damping_ratio"][()], d["residues"][()]
    return fn, 2 * np.pi * fn * np.abs(R[:, 0, :]) / zeta


@pytest.mark.parametrize("n", [1, 2, 6])
def test_strongest_modes_agree_across_channels_and_with_the_model(lab, n):
    """On every channel, its strongest wide-band modes are found by peak picking on that
    channel alone at the same frequency, lie on their partner of the tested model, and
    below (mass loading) but close to a mode of the bare stage model (`hammerlab
    modes`)."""
    rows = lab.run(n)
    chans = dof_ids(n)
    fn, strength = _modal_peaks(lab.h5(n), f"resp{n}")
    peaks = lab.identify(n, "peaks")
    bare = np.array([m["frequency_hz"] for m in lab.model_modes()])
    reported = np.array([r["peak_hz_mean"] for r in rows])
    checked = set()
    for c, ch in enumerate(chans):
        picked = np.array([p["frequency_hz"] for p in peaks if p["channel"] == ch])
        assert picked.size, f"no peaks picked on {ch}"
        for k in np.argsort(-strength[c])[:STRONGEST]:
            i = int(np.argmin(np.abs(reported - fn[k])))
            fk, row = reported[i], rows[i]
            assert abs(fk - fn[k]) <= MODEL_HZ       # the runs' mean, the pooled estimate
            assert np.min(np.abs(picked - fk)) <= PEAK_HZ, (ch, fk, picked)
            assert row["model_mode_hz"] is not None
            assert abs(fk - row["model_mode_hz"]) <= MODEL_HZ
            fb = bare[np.argmin(np.abs(bare - row["model_mode_hz"]))]
            assert fb * (1 - MASS_LOADING_REL) - MODEL_HZ <= fk <= fb + MODEL_HZ, (fk, fb)
            checked.add(i)
    assert len(checked) >= STRONGEST
    # a mode strong on a channel is picked on several channels at one frequency
    if n > 1:
        for i in checked:
            near = [p for p in peaks if abs(p["frequency_hz"] - reported[i]) <= PEAK_HZ]
            assert len({p["channel"] for p in near}) >= 2
            spread = [p["frequency_hz"] for p in near]
            assert max(spread) - min(spread) <= PEAK_HZ


@pytest.mark.parametrize("n", [1, 2, 6])
def test_hdf5_holds_the_frfs_of_every_channel(lab, n):
    """Every channel's records, H1, coherence, shapes and residues, in channel order, and
    each channel's H1 is that channel's measurement (it follows the noise-free FRF of its
    own point and direction, which frf.csv gives)."""
    name, chans = f"resp{n}", dof_ids(n)
    with h5py.File(lab.h5(n), "r") as fh:
        g = fh[f"sections/{name}"]
        table = g["channels"][()]
        resp = table[table["role"] == b"response"]
        assert [x.decode() for x in resp["dof_id"]] == chans
        assert list(resp["index"]) == list(range(n))
        f = g["average/frequency_hz"][()]
        H = g["average/H1"][()]
        coh = g["average/coherence"][()]
        assert H.shape == coh.shape == (n, f.size) and np.iscomplexobj(H)
        for r in range(1, RUNS + 1):
            run = g[f"runs/run_{r:02d}"]
            assert run["frf/H1"].shape == (n, f.size)
            assert run["frf/coherence"].shape == (n, f.size)
            hits = run["time/response"].shape
            assert hits[1] == n and hits[0] >= HITS
        d = g["identification/diagram/modes"]
        n_modes = d["frequency_hz"].shape[0]
        assert d["shapes"].shape == (n, n_modes)
        assert d["residues"].shape == (n, 1, n_modes)
    with open(lab.folder(n) / "frf.csv", newline="") as fh:
        table = list(csv.DictReader(fh))
    band = (f >= 20) & (f <= 1100)
    for c, ch in enumerate(chans):
        prefix = f"{ch} " if n > 1 else ""
        expected = np.array([float(t[prefix + "expected_h1_magnitude_ms2_per_n"])
                             for t in table])
        real = np.array([float(t[prefix + "h1_real_ms2_per_n"]) for t in table])
        np.testing.assert_allclose(real, H[c].real, rtol=1e-9, atol=1e-12)
        good = band & (coh[c] > 0.99) & (expected > 0)
        assert good.sum() > 0.5 * band.sum()
        assert np.median(np.abs(np.log(np.abs(H[c][good]) / expected[good]))) < 0.05, ch


@pytest.mark.parametrize("n", [1, 2, 6])
def test_uff_holds_one_h1_per_channel(lab, n, tmp_path):
    pyuff = pytest.importorskip("pyuff")
    out = tmp_path / f"resp{n}.uff"
    ok("export", lab.h5(n), "--uff", out)
    sets = pyuff.UFF(str(out)).read_sets()
    h1 = [s for s in sets if s["type"] == 58 and s["id1"].startswith("H1 ")]
    assert [s["id1"] for s in h1] == [f"H1 {ch} / {REFERENCE}" for ch in dof_ids(n)]
    with h5py.File(lab.h5(n), "r") as fh:
        g = fh[f"sections/resp{n}"]
        H = g["average/H1"][()]
        table = g["channels"][()]
    resp = table[table["role"] == b"response"]
    ref = table[table["role"] == b"reference"][0]
    for c, s in enumerate(h1):
        assert s["func_type"] == 4
        assert (s["rsp_node"], s["rsp_dir"]) == (resp["uff_node"][c], resp["uff_dir"][c])
        assert (s["ref_node"], s["ref_dir"]) == (ref["uff_node"], ref["uff_dir"])
        np.testing.assert_allclose(s["data"], H[c], rtol=1e-9,
                                   atol=1e-12 * np.abs(H[c]).max())


@pytest.mark.parametrize("n", [1, 2, 6])
def test_identify_reproduces_the_runs_modes(lab, n):
    rows = sorted(lab.run(n), key=lambda r: r["peak_hz_mean"])
    again = sorted(lab.identify(n, "polymax"), key=lambda r: r["frequency_hz"])
    assert [r["channel"] for r in again] == [r["channel"] for r in rows]
    np.testing.assert_allclose([r["frequency_hz"] for r in again],
                               [r["peak_hz_mean"] for r in rows], rtol=1e-9)
    np.testing.assert_allclose([r["damping_ratio"] for r in again],
                               [r["damping_ratio_mean"] for r in rows], rtol=1e-9)
    assert [r["model_mode"] for r in again] == [r["model_mode"] for r in rows]


@pytest.mark.parametrize("n", [2, 6])
def test_report_and_inspect_show_every_channel(lab, n):
    out = lab.root / f"report{n}"
    ok("report", lab.h5(n), "--out", out)
    chans = dof_ids(n)
    figures = sorted(p.name for p in out.glob("frf_ch*.png"))
    assert figures == [f"frf_ch{c:02d}.png" for c in range(1, n + 1)]
    assert all((out / p).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in figures)
    page = (out / "index.html").read_text()
    for c, ch in enumerate(chans, start=1):
        assert f"frf_ch{c:02d}.png" in page
        assert f"H1, phase and coherence {ch} / {REFERENCE}" in page
    # the page's summary holds every mode the run reported, on its channel
    for r in lab.run(n):
        assert f"<td>{r['channel']}</td>" in page
    shown = ok("inspect", lab.h5(n)).stdout
    assert ", ".join(chans) in shown
    assert f"{n} x 3201" in shown


def test_campaign_over_a_two_response_test(lab):
    """Two sensors of different mass on the two-response test: both cases finish, their
    matched modes are in the index, and the heavier sensor lowers them."""
    spec = lab.root / "multi.yaml"
    spec.write_text(yaml.safe_dump({
        "name": "multi", "description": "two responses, two sensors", "store": "frf",
        "studies": [{"name": "sensors", "tests": [str(lab.config(2))],
                     "set": {"acquisition.runs": 2, "acquisition.hits_per_run": 3},
                     "sweep": {"grid": {"sensor.model": ["CA-YD-106", "CA-YD-117"]}}}]}))
    out = lab.root / "campaign"
    ok("campaign", spec, "--out", out, "--workers", 1)
    with open(out / "index.csv", newline="") as fh:
        index = {r["sensor.model"]: r for r in csv.DictReader(fh)}
    assert set(index) == {"CA-YD-106", "CA-YD-117"}
    assert {r["status"] for r in index.values()} == {"done"}
    table = {t.row: t for t in load_table()}
    for row in (9, 10):             # the fine stage's rot-x and z modes, strong on both
        column = f"{mode_prefix(table[row].experiment_hz)}_hz_mean"
        light = float(index["CA-YD-106"][column])
        heavy = float(index["CA-YD-117"][column])
        assert heavy < light < heavy * (1 + MASS_LOADING_REL)
    for r in index.values():
        with h5py.File(out / "cases" / f"{r['case_id']}.h5", "r") as fh:
            assert fh["sections/resp2/average/H1"].shape[0] == 2
            assert fh["sections/resp2/identification/modes/shapes"].shape[0] == 2


def test_identify_takes_the_per_line_arrays_in_the_layout_of_h(lab):
    """With H (n_out, n_lines), the coherence (n_out, n_lines) goes with it output by
    output: the same identification as H and coherence given with their reference axis;
    a coherence of another layout is refused, by name."""
    from hammerlab.export.hdf5 import read_result
    from hammerlab.identification.wideband import identify
    av = read_result(lab.h5(2)).average
    f, H, coh = av["frequency_hz"], av["H1"], av["coherence"]
    kw = dict(band_hz=(20.0, 1100.0), exp_window_tau_s=0.5, n_averages=RUNS * HITS,
              max_order=30)
    flat = identify(f, H, coherence=coh, **kw)
    full = identify(f, H[:, None, :], coherence=coh[:, None, :], **kw)
    assert flat.n_modes > 0 and flat.shapes.shape == (2, flat.n_modes)
    np.testing.assert_array_equal(flat.frequency_hz, full.frequency_hz)
    np.testing.assert_array_equal(flat.residues, full.residues)
    # each output weighted by its own coherence: swapping them changes the fit
    swapped = identify(f, H, coherence=coh[::-1], **kw)
    assert not np.array_equal(swapped.residues, flat.residues)
    with pytest.raises(ValueError, match="coherence"):
        identify(f, H, coherence=coh[:, None, :], **kw)
