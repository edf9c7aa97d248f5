"""FRF synthesis of the identified model: closed-form truths, noise of
known variance, the real CLI run's files (HDF5, CSV, JSON, frf.png, the report), the
UFF's identified modes read back with pyuff, and peak picking (no synthesis).

Truths:

* the metrics' known answers: a scaled copy (correlation 1, error ``(k - 1)^2``), a phase
  rotation (error ``2 - 2 cos(phi)``), orthogonal FRFs (correlation 0);
* an exact three-mode accelerance with residual terms seen through an exponential window
  (noise free): its identification's synthesis is the FRF;
* the same model plus complex white noise of known variance: the error is the share of
  the measured energy the noise holds (computed from the noise drawn), less what the
  fitted parameters absorb;
* the modal constants of a mass-normalised, proportionally damped mode: ``phi_o phi_i``.
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

from hammerlab.cli import cli
from hammerlab.errors import InputError
from hammerlab.export.frfplot import (NO_SYNTHESIS_TEXT, SYNTHESIS_COLOR, FRFView,
                                      draw_frf)
from hammerlab.export.hdf5 import check_file, read_result, write_result
from hammerlab.export.uff import modal_a
from hammerlab.identification import identify
from hammerlab.identification.lsfd import synthesize
from hammerlab.identification.polymax import modal_to_pole
from hammerlab.identification.synthesis import (correlation, frf_synthesis, model_frf,
                                                synthesis_error)
from hammerlab.virtual_test.chain import run_test
from hammerlab.virtual_test.config import load_test

ROOT = Path(__file__).resolve().parents[1]
SMALL = {"acquisition": {"runs": 2, "hits_per_run": 5}}

# tolerances, named once
EXACT_CORRELATION = 0.999        # the brief's bound for a noise-free synthesis
EXACT_ERROR = 1e-3               # 0.1 %
METRIC_REL = 1e-12               # the metrics' closed forms: round-off
STORED_REL = 1e-10               # recomputed from the file's own arrays: round-off
NOISE_ABSORBED_TOL = 0.015       # error / noise share against 1 - p / (2 n): a few times
#                                  the scatter of the noise the fit absorbs, sqrt(2 p) / 2 n
NOISE_SHARE_REL = 0.1            # a noise energy over n lines against n sigma^2: 3 / sqrt(n)
E13_REL = 5e-6                   # half a unit of the sixth digit of an E13.5 field
TEST3_CORRELATION = 0.999        # an 80-hit FRF the model explains
TEST3_ERROR_PCT = 0.1


# --------------------------------------------------------------------- closed forms
def test_the_metrics_give_their_closed_forms():
    rng = np.random.default_rng(3)
    H = rng.standard_normal((2, 1, 300)) + 1j * rng.standard_normal((2, 1, 300))
    k, phi = 1.7, 0.4
    np.testing.assert_allclose(correlation(H, k * H), 1.0, rtol=METRIC_REL)
    np.testing.assert_allclose(synthesis_error(H, k * H), (k - 1) ** 2, rtol=METRIC_REL)
    rot = H * np.exp(1j * phi)
    np.testing.assert_allclose(correlation(H, rot), 1.0, rtol=METRIC_REL)
    np.testing.assert_allclose(synthesis_error(H, rot), 2 - 2 * np.cos(phi), rtol=METRIC_REL)
    # orthogonal: the second half of one against the first half of the other
    a = np.concatenate([H[..., :150], np.zeros((2, 1, 150))], axis=-1)
    b = np.concatenate([np.zeros((2, 1, 150)), H[..., 150:]], axis=-1)
    assert np.all(correlation(a, b) == 0.0)
    np.testing.assert_allclose(synthesis_error(a, b), 1 + np.sum(np.abs(b) ** 2, -1)
                               / np.sum(np.abs(a) ** 2, -1), rtol=METRIC_REL)
    assert np.all(np.isnan(correlation(np.zeros((1, 1, 5)), np.ones((1, 1, 5)))))


FR_HZ = np.array([120.0, 260.0, 410.0])
ZETA = np.array([0.012, 0.008, 0.02])
TAU = 0.5


def _truth(f, tau=TAU):
    """Two outputs, one reference: three modes and residual terms, windowed by ``tau``."""
    lam = modal_to_pole(FR_HZ, ZETA)
    R = np.array([[[1e-3j, -2e-3j, 1.5e-3 + 0.5e-3j]],
                  [[-0.6e-3j, -1.2e-3j, 2.5e-3j]]])
    LR = np.array([[2e-4], [-1e-4]])
    UR = np.array([[3e-9], [1e-9]])
    return synthesize(f, lam, R, LR, UR, exp_window_tau_s=tau)


def test_the_synthesis_of_an_exact_frf_reproduces_it():
    f = np.arange(0.0, 600.0, 0.5)
    H = _truth(f)
    idf = identify(f, H, band_hz=(50.0, 550.0), max_order=20, exp_window_tau_s=TAU)
    syn = frf_synthesis(idf, f, H)
    band = (f >= 50.0) & (f <= 550.0)
    assert np.array_equal(syn.lines, band) and syn.H.shape == (2, 1, band.sum())
    assert syn.n_modes == idf.n_modes == 3
    assert np.all(syn.correlation > EXACT_CORRELATION), syn.correlation
    assert np.all(syn.error < EXACT_ERROR), syn.error
    assert syn.label == "synthesis (3 modes + residuals)"
    # the synthesis is the model's whole fit: with the window, the measured FRF; without
    # it, the structure's own (what the identified poles say)
    np.testing.assert_allclose(syn.H, H[:, :, band], rtol=1e-4, atol=1e-6 * np.abs(H).max())
    bare = model_frf(idf, f[band], window=False)
    np.testing.assert_allclose(bare, _truth(f[band], tau=None), rtol=1e-4,
                               atol=1e-6 * np.abs(H).max())


@pytest.mark.parametrize("noise_rel", [0.01, 0.05])
def test_with_noise_the_error_is_the_noises_share_of_the_energy(noise_rel):
    """White complex noise of known variance on an exact model: the error is the share of
    the measured energy the noise drawn holds, less what the fit absorbs (its parameters
    over the 2 n real values), ``1 - correlation`` the same, and that share the one the
    variance gives."""
    rng = np.random.default_rng(21)
    f = np.arange(0.5, 1200.0, 0.5)
    H0 = _truth(f, tau=None)
    band = (f >= 50.0) & (f <= 550.0)
    sigma = noise_rel * np.sqrt(np.mean(np.abs(H0[:, :, band]) ** 2))   # per line, rms
    noise = sigma / np.sqrt(2) * (rng.standard_normal(H0.shape)
                                  + 1j * rng.standard_normal(H0.shape))
    H = H0 + noise
    idf = identify(f, H, variance=np.full(H.shape, sigma ** 2), band_hz=(50.0, 550.0),
                   max_order=20)
    syn = frf_synthesis(idf, f, H)
    share = (np.sum(np.abs(noise[:, :, band]) ** 2, -1)
             / np.sum(np.abs(H[:, :, band]) ** 2, -1))
    # a linear fit of p real parameters to 2 n real values keeps (2 n - p) / (2 n) of
    # the noise: per FRF a residue per pole (modes and background) and the two residuals
    p = 2 * (syn.n_modes + syn.n_background) + 2
    absorbed = p / (2 * band.sum())
    ratio = syn.error / share
    assert np.all(np.abs(ratio - (1 - absorbed)) < NOISE_ABSORBED_TOL), (ratio, absorbed)
    np.testing.assert_allclose(1 - syn.correlation, syn.error, rtol=0.1)
    # what the variance says the noise's share is, before any noise is drawn
    expected = band.sum() * sigma ** 2 / (np.sum(np.abs(H0[:, :, band]) ** 2, -1)
                                          + band.sum() * sigma ** 2)
    np.testing.assert_allclose(share, expected, rtol=NOISE_SHARE_REL)


def test_modal_a_makes_a_mass_normalised_modes_values_its_modal_constants():
    """``a = 2i w_d`` is the modal A of a mass-normalised, proportionally damped mode: its
    residue ``phi_o phi_i / (2i w_d)`` times ``a`` is the real ``phi_o phi_i``, 1/kg."""
    lam = modal_to_pole([50.0, 700.0], [0.01, 0.05])
    phi_o, phi_i = np.array([0.12, -0.03]), np.array([0.07, 0.2])       # 1/sqrt(kg)
    R = phi_o * phi_i / (2j * lam.imag)
    np.testing.assert_allclose(modal_a(lam) * R, phi_o * phi_i, rtol=1e-15, atol=0)
    # the I-DEAS receptance sum_r psi_o psi_i / (a (s - lambda)) + c.c. is the residues'
    s = 2j * np.pi * np.linspace(10.0, 900.0, 50)
    a, u = modal_a(lam), modal_a(lam) * R
    ideas = np.sum(u / (a * (s[:, None] - lam)) + np.conj(u) / (np.conj(a)
                                                               * (s[:, None] - np.conj(lam))), 1)
    np.testing.assert_allclose(s ** 2 * ideas, synthesize(s.imag / (2 * np.pi), lam,
                                                          R[None, None, :])[0, 0], rtol=1e-12)


# --------------------------------------------------------------------- the figure
def _view(n_lines=400, synthesis=True, method="polymax"):
    f = np.arange(n_lines) * 0.5
    s = 2j * np.pi * f
    H = (-(s ** 2) / (-(2 * np.pi * 80.0) ** 2 + s ** 2 + 0.04 * np.pi * 80.0 * s))[None]
    Hs = np.where((f >= 20) & (f <= 180), 1.02 * H, np.nan + 1j * np.nan)
    return FRFView(test="t", title="t", reference="r", channels=("c",), frequency_hz=f,
                   average_h1=H, coherence=np.ones_like(H.real), gff=np.ones_like(f),
                   n_averages=20, modes=((0, 80.0),), analysis_band_hz=(20.0, 180.0),
                   method=method, synthesis=Hs if synthesis else None,
                   synthesis_label="synthesis (1 mode + residuals)" if synthesis else "",
                   synthesis_fit=((0.99996, 0.04),) if synthesis else ())


def _synthesis_lines(ax):
    return [ln for ln in ax.get_lines() if ln.get_color() == SYNTHESIS_COLOR]


def test_the_frf_figure_draws_the_synthesis_over_the_band_in_magnitude_and_phase():
    view = _view()
    fig = draw_frf(view)
    ax_m, ax_p, _ = fig.axes
    (mag,), (ph,) = _synthesis_lines(ax_m), _synthesis_lines(ax_p)
    inside = np.isfinite(view.synthesis[0]) & (view.frequency_hz > 0)
    np.testing.assert_array_equal(mag.get_xdata(), view.frequency_hz[inside])
    np.testing.assert_array_equal(mag.get_ydata(), np.abs(view.synthesis[0][inside]))
    np.testing.assert_array_equal(ph.get_xdata(), view.frequency_hz[inside])
    assert mag.get_linestyle() == "-." and ph.get_linestyle() == "-."
    h1 = next(ln for ln in ax_m.get_lines() if ln.get_label().startswith("H1 "))
    assert h1.get_linestyle() != mag.get_linestyle()
    legend = [t.get_text() for t in ax_m.get_legend().get_texts()]
    assert "synthesis (1 mode + residuals): correlation 0.99996, error 0.04 %" in legend
    assert NO_SYNTHESIS_TEXT not in legend


def test_peak_picking_draws_no_synthesis_and_says_so():
    fig = draw_frf(_view(synthesis=False, method="peaks"))
    ax_m, ax_p, _ = fig.axes
    assert not _synthesis_lines(ax_m) and not _synthesis_lines(ax_p)
    assert NO_SYNTHESIS_TEXT in [t.get_text() for t in ax_m.get_legend().get_texts()]


# --------------------------------------------------------------------- the real CLI run
@pytest.fixture(scope="module")
def cli_run(tmp_path_factory):
    """``python -m hammerlab run test3 --format json``: its JSON rows and its folder."""
    out = tmp_path_factory.mktemp("synthesis") / "out"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.run([sys.executable, "-m", "hammerlab", "run", "test3", "--out", str(out),
                        "--format", "json"], capture_output=True, text=True, cwd=ROOT,
                       env=env)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout), out / "test3"


def _stored(folder):
    with h5py.File(folder / "test3.h5", "r") as fh:
        sec = fh["sections/test3"]
        ds = sec["average/H1_synthesis"]
        dm = sec["identification/diagram/modes"]
        return {"f": sec["average/frequency_hz"][()], "H1": sec["average/H1"][()],
                "Hs": ds[()], "attrs": dict(ds.attrs),
                "model": {k: dm[k][()] for k in dm},
                "ident": dict(sec["identification"].attrs)}


def test_the_file_holds_the_synthesis_and_its_figures_agree_with_it(cli_run):
    """H1_synthesis beside H1: NaN exactly outside the band; its correlation and error per
    channel are those of the stored H1 and synthesis (recomputed here with numpy alone),
    and the synthesis is the stored model's (modes, background poles, residual terms,
    window: the closed form evaluated here)."""
    _, folder = cli_run
    st = _stored(folder)
    f, H1, Hs, a = st["f"], st["H1"], st["Hs"], st["attrs"]
    f1, f2 = a["band_hz"]
    band = (f >= f1) & (f <= f2) & (f > 0)
    assert Hs.shape == H1.shape and np.iscomplexobj(Hs)
    assert np.array_equal(np.isfinite(Hs), np.broadcast_to(band, Hs.shape))
    assert (f1, f2) == tuple(st["ident"]["band_hz"])
    m, s = H1[:, band], Hs[:, band]
    corr = np.abs(np.sum(m * s.conj(), 1)) ** 2 / (np.sum(np.abs(m) ** 2, 1)
                                                  * np.sum(np.abs(s) ** 2, 1))
    err = 100 * np.sum(np.abs(m - s) ** 2, 1) / np.sum(np.abs(m) ** 2, 1)
    np.testing.assert_allclose(a["synthesis_correlation"], corr, rtol=STORED_REL)
    np.testing.assert_allclose(a["synthesis_error_pct"], err, rtol=STORED_REL)
    assert np.all(corr > TEST3_CORRELATION) and np.all(err < TEST3_ERROR_PCT), (corr, err)
    # the closed form of the stored model
    md = st["model"]
    lam = np.concatenate([md["modal_pole_rad_s"], md["background_pole_rad_s"]])
    R = np.concatenate([md["residues"], md["background_residues"]], axis=2)[:, 0, :]
    assert int(a["n_modes"]) == md["modal_pole_rad_s"].size == md["frequency_hz"].size
    assert int(a["n_background_poles"]) == md["background_pole_rad_s"].size
    x = 2j * np.pi * f[band] + 1 / st["ident"]["exp_window_tau_s"]
    model = (np.einsum("or,fr->of", R, x[:, None] ** 2 / (x[:, None] - lam))
             + np.einsum("or,fr->of", R.conj(), x[:, None] ** 2 / (x[:, None] - lam.conj()))
             + md["lower_residual"] + md["upper_residual"] * x ** 2)
    np.testing.assert_allclose(s, model, rtol=STORED_REL, atol=STORED_REL * np.abs(s).max())
    # read back as the type the run made, and checked
    syn = read_result(folder / "test3.h5").synthesis
    np.testing.assert_array_equal(syn.H[:, 0], s)
    np.testing.assert_array_equal(syn.correlation[:, 0], a["synthesis_correlation"])
    assert syn.n_modes == int(a["n_modes"]) and syn.band_hz == (f1, f2)


def test_the_summary_outputs_carry_the_correlation_and_error(cli_run):
    rows, folder = cli_run
    a = _stored(folder)["attrs"]
    corr, err = a["synthesis_correlation"], a["synthesis_error_pct"]
    assert rows and all(r["synthesis_correlation"] == pytest.approx(corr[0], rel=1e-15)
                        and r["synthesis_error_pct"] == pytest.approx(err[0], rel=1e-15)
                        for r in rows)
    with open(folder / "synthesis.csv", newline="") as fh:
        (row,) = list(csv.DictReader(fh))
    assert row["channel"] == "y_stator_top:+Z" and row["reference"] == "y_slider_top:-Z"
    assert float(row["synthesis_correlation"]) == pytest.approx(corr[0], rel=1e-9)
    assert float(row["synthesis_error_pct"]) == pytest.approx(err[0], rel=1e-9)
    assert int(row["n_modes"]) == int(a["n_modes"])
    with open(folder / "summary.csv", newline="") as fh:
        summary = list(csv.DictReader(fh))
    assert len(summary) == len(rows)
    assert [float(r["synthesis_error_pct"]) for r in summary] == pytest.approx(
        [err[0]] * len(summary), rel=1e-9)
    with h5py.File(folder / "test3.h5", "r") as fh:
        table = fh["sections/test3/summary"]
        units = dict(zip(table.dtype.names, (u.decode() if isinstance(u, bytes) else u
                                             for u in table.attrs["column_units"])))
        assert np.allclose(table["synthesis_error_pct"], err[0], rtol=1e-15)
    assert units["synthesis_error_pct"] == "%" and units["synthesis_correlation"] == "1"


def test_the_runs_frf_png_has_the_synthesis_line(cli_run):
    """frf.png of the CLI run is, pixel for pixel, the figure of the same test with its
    synthesis (the run reproduced here, same seed), not the one without."""
    from PIL import Image

    from hammerlab.export.plots import frf_view, save_frf
    _, folder = cli_run
    result = run_test(load_test("test3"))
    view = frf_view(result)
    np.testing.assert_array_equal(view.synthesis, _stored(folder)["Hs"])
    out = folder.parent
    save_frf(view, out / "with.png")
    save_frf(replace(view, synthesis=None), out / "without.png")
    png, with_, without = (np.asarray(Image.open(p)) for p in
                           (folder / "frf.png", out / "with.png", out / "without.png"))
    assert np.array_equal(png, with_)
    assert png.shape == without.shape and not np.array_equal(png, without)
    # the synthesis's own colour is in the run's figure and not in the other
    rgb = tuple(int(SYNTHESIS_COLOR[i:i + 2], 16) for i in (1, 3, 5))
    count = [int(np.sum(np.all(img[..., :3] == rgb, axis=-1))) for img in (png, without)]
    assert count[0] > 100 and count[1] == 0, count


def test_the_report_shows_the_synthesis_table_and_figure(cli_run, tmp_path):
    from hammerlab.export.hdf5 import read_result
    from hammerlab.export.report import _frf_view
    _, folder = cli_run
    h5 = folder / "test3.h5"
    a = _stored(folder)["attrs"]
    res = CliRunner().invoke(cli, ["report", str(h5), "--out", str(tmp_path / "rep")])
    assert res.exit_code == 0, res.output
    page = (tmp_path / "rep" / "index.html").read_text()
    assert "FRF synthesis of the identified modes" in page
    assert f"synthesis ({int(a['n_modes'])} modes + residuals)" in page
    assert f"<td>{a['synthesis_correlation'][0]:.5f}</td>" in page
    assert f"<td>{a['synthesis_error_pct'][0]:.3g}</td>" in page
    view = _frf_view(read_result(h5))
    np.testing.assert_array_equal(view.synthesis, _stored(folder)["Hs"])
    ax_m = draw_frf(view, [0]).axes[0]
    legend = [t.get_text() for t in ax_m.get_legend().get_texts()]
    assert any(t.startswith(f"synthesis ({int(a['n_modes'])} modes + residuals): "
                            f"correlation {a['synthesis_correlation'][0]:.5f}")
               for t in legend), legend


def test_the_checker_refuses_a_synthesis_that_does_not_fit_the_file(cli_run, tmp_path):
    _, folder = cli_run
    for edit, what in ((lambda ds: ds.attrs.__delitem__("synthesis_error_pct"),
                        "H1_synthesis@synthesis_error_pct"),
                       (lambda ds: ds.attrs.__setitem__("synthesis_correlation", [1.0, 1.0]),
                        "H1_synthesis@synthesis_correlation")):
        bad = tmp_path / "bad.h5"
        bad.write_bytes((folder / "test3.h5").read_bytes())
        with h5py.File(bad, "r+") as fh:
            edit(fh["sections/test3/average/H1_synthesis"])
        with pytest.raises(InputError) as e:
            check_file(bad, verify_content=False)       # the layout, not the checksums
        assert e.value.key.endswith(what), e.value.key
    bad.write_bytes((folder / "test3.h5").read_bytes())
    with h5py.File(bad, "r+") as fh:
        del fh["sections/test3/identification/diagram/modes/background_residues"]
    with pytest.raises(InputError, match="model is missing"):
        check_file(bad, verify_content=False)


# --------------------------------------------------------------------- UFF dataset 55
def test_the_uffs_identified_modes_rebuild_the_synthesis_of_the_modes(cli_run, tmp_path):
    """Dataset 55 read back with pyuff; the FRF of each H1's DOF pair rebuilt from the
    records alone (I-DEAS: ``(iw)^2 sum_r u/(a (iw - lambda)) + c.c.``) is the synthesis
    of the identified modes (`lsfd.synthesize` of the stored poles and residues, no
    window, no residual terms or background), to the bound six significant digits give:
    per mode, ``E13_REL (4 + 1/zeta)`` of its own term."""
    pyuff = pytest.importorskip("pyuff")
    _, folder = cli_run
    target = tmp_path / "test3.uff"
    res = CliRunner().invoke(cli, ["export", str(folder / "test3.h5"), "--uff", str(target)])
    assert res.exit_code == 0, res.output
    sets = pyuff.UFF(str(target)).read_sets()
    modes = [s for s in sets if s["type"] == 55 and s["analysis_type"] == 3]
    md = _stored(folder)["model"]
    lam0, R0 = md["modal_pole_rad_s"], md["residues"]
    assert [s["mode_n"] for s in modes] == list(range(1, lam0.size + 1))
    assert all(s["load_case"] == 1 and s["spec_data_type"] == 8 and s["data_ch"] == 2
               and s["data_type"] == 5 for s in modes)
    (h1,) = [s for s in sets if s["type"] == 58 and s["id1"].startswith("H1 ")]
    ref = [int(v) for v in modes[0]["id5"].split()]
    assert ref == [int(h1["ref_node"]), int(h1["ref_dir"]), 8, 13]
    f = np.asarray(h1["x"])
    iw = 2j * np.pi * f[1:]
    node, d = int(h1["rsp_node"]), int(h1["rsp_dir"])
    H = np.zeros(iw.size, complex)
    allowed = np.zeros(iw.size)
    for s in modes:
        lam, a = complex(s["eig"]), complex(s["modal_a"])
        assert s["modal_b"] == pytest.approx(-lam * a, rel=2 * E13_REL)
        u = np.sign(d) * s[f"r{abs(d)}"][list(s["node_nums"]).index(node)]
        term = iw ** 2 * (u / (a * (iw - lam)) + np.conj(u) / (np.conj(a) * (iw - np.conj(lam))))
        H += term
        allowed += E13_REL * (4 + abs(lam) / -lam.real) * np.abs(term)
    want = synthesize(f[1:], lam0, R0)[0, 0]
    assert np.all(np.abs(H - want) <= allowed)
    assert np.max(np.abs(H - want) / np.abs(want)) > 0      # the file's digits, not a copy


def test_a_negative_response_direction_flips_the_global_component(tmp_path):
    """Two responses at one node, +X and -Z: the node's x value is ``a R`` of the first,
    its z value ``-a R`` of the second (the data at nodes are global components); a
    reference gives the load case and ID line 5."""
    pyuff = pytest.importorskip("pyuff")
    from types import SimpleNamespace

    from hammerlab.export.uff import identified_modes55
    lam = modal_to_pole([100.0, 300.0], [0.01, 0.02])
    R = np.array([[[1e-3 + 2e-4j, -3e-4j]], [[2e-3j, 5e-4 - 1e-4j]]])
    chan = [{"role": "response", "index": 0, "uff_node": 102, "uff_dir": 1},
            {"role": "response", "index": 1, "uff_node": 102, "uff_dir": -3},
            {"role": "reference", "index": -1, "uff_node": 104, "uff_dir": -3,
             "dof_id": "p:-Z"}]
    diagram = SimpleNamespace(modal_pole_rad_s=lam, residues=R)
    stored = SimpleNamespace(identification=SimpleNamespace(diagram=diagram),
                             channels=chan, test="t")
    path = tmp_path / "m.uff"
    path.write_bytes(b"".join(identified_modes55(stored, "01-Jan-26 00:00:00")))
    sets = pyuff.UFF(str(path)).read_sets()
    assert len(sets) == 2 and [s["mode_n"] for s in sets] == [1, 2]
    for r, s in enumerate(sets):
        a = modal_a(lam[r])
        assert list(s["node_nums"]) == [102] and s["id5"].split() == ["104", "-3", "8", "13"]
        assert s["r1"][0] == pytest.approx(a * R[0, 0, r], rel=2 * E13_REL)
        assert s["r3"][0] == pytest.approx(-a * R[1, 0, r], rel=2 * E13_REL)
        assert s["r2"][0] == 0
        assert s["eig"] == pytest.approx(lam[r], rel=E13_REL)
        assert s["modal_a"] == pytest.approx(a, rel=E13_REL)


# --------------------------------------------------------------------- peak picking
def test_peak_picking_has_no_synthesis_anywhere(tmp_path):
    pyuff = pytest.importorskip("pyuff")
    from hammerlab.cli.run import synthesis_text
    from hammerlab.export.uff import write_uff
    result = run_test(load_test("test3", overrides=dict(SMALL,
                                                        processing={"method": "peaks"})))
    assert result.synthesis is None
    assert all(r.synthesis_correlation is None and r.synthesis_error_pct is None
               for r in result.summary)
    assert "peak picking" in synthesis_text(result)
    h5 = write_result(result, tmp_path / "test3.h5")
    with h5py.File(h5, "r") as fh:
        assert "H1_synthesis" not in fh["sections/test3/average"]
    assert read_result(h5).synthesis is None
    sets = pyuff.UFF(str(write_uff(h5, tmp_path / "t.uff"))).read_sets()
    assert not [s for s in sets if s["type"] == 55 and s["analysis_type"] == 3]
    assert [s for s in sets if s["type"] == 55]              # the model's modes still are
