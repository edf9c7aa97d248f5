"""The virtual impact test against theory: small models with known FRFs, noise bias,
aliasing, hit screening, determinism, and the CLI end to end."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from hammerlab.excitation.hammer import draw_hits
from hammerlab.sensors.accelerometer import SENSORS, sensor_transfer
from hammerlab.virtual_test.chain import build_chain, run_test
from hammerlab.virtual_test.records import hit_scatter, simulate_batch
from hammerlab.virtual_test.screening import detect_double_hit
from hammerlab.virtual_test.config import TESTS_DIR, load_test

ROOT = Path(__file__).resolve().parents[1]
MAG_TOL = 0.01          # 1 % in magnitude ...
PHASE_TOL_DEG = 1.0     # ... and 1 degree in phase where coherence > 0.99
COHERENT = 0.99


def _body(name, z_mm=0.0):
    return {"name": name, "parts": [{"name": name, "shape": "explicit", "mass": "1 kg",
                                     "center": f"[0, 0, {z_mm}] mm",
                                     "inertia": "[1e-3, 1e-3, 1e-3] kg m^2"}]}


def _stiff(a, b, z_mm, kz):
    """A joint that is compliant only in z (others stiff enough to sit above Nyquist)."""
    return {"role": "structural", "between": [a, b], "at": f"[0, 0, {z_mm}] mm",
            "stiffness": {"x": "1e9 N/m", "y": "1e9 N/m", "z": kz},
            "rotational_stiffness": {"rx": "1e4 N m/rad", "ry": "1e4 N m/rad",
                                     "rz": "1e4 N m/rad"},
            "damping_ratio": 0.01}


def chain_stage(tmp_path, kz_list):
    """Masses of 1 kg stacked in z, joined ground-m1-m2-... by z springs."""
    bodies, joints, points = [], {}, {}
    prev = "ground"
    for i, kz in enumerate(kz_list):
        name = f"m{i + 1}"
        bodies.append(_body(name, 100.0 * i))
        joints[f"j{i + 1}"] = _stiff(prev, name, 100.0 * i, kz)
        points[f"p{i + 1}"] = {"body": name, "at": f"[0, 0, {100.0 * i}] mm"}
        prev = name
    data = {"name": "chain", "pose_axes": {}, "bodies": bodies, "points": points,
            "bearings": {}, "joints": joints}
    p = tmp_path / "chain_stage.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def small_test(tmp_path, stage, exc, resp, **over):
    cfg = {"extends": str(TESTS_DIR / "common.yaml"), "name": "small",
           "stage": str(stage), "excitation": {"point": exc, "direction": "-Z"},
           "responses": [{"point": resp, "direction": "+Z"}],
           "sensor": {"model": "CA-YD-106"}}
    for k, v in over.items():
        cfg[k] = v
    p = tmp_path / "small.yaml"
    p.write_text(yaml.safe_dump(cfg))
    return p


def expected_h1(result, s):
    """Independent expectation: modal accelerance x (sensor TF / nominal sensitivity) at s.

    With the same exponential window on force and response, H1 estimates G(i w + 1/tau).
    """
    m = result.modes
    a = result.stage
    ch = result.spec.responses[0]
    ex = result.spec.excitation
    from hammerlab.structure.model import point_row
    cp = point_row(a, a.pose_m, ch.point, ch.direction) @ m.shapes
    cq = point_row(a, a.pose_m, ex.point, ex.direction) @ m.shapes
    wr, z = m.omega, m.damping_ratio
    H = (s[:, None] ** 2 * (cp * cq)[None, :]
         / (s[:, None] ** 2 + 2 * z * wr * s[:, None] + wr ** 2)).sum(axis=1)
    sensor = SENSORS[result.spec.sensor.model]
    S = sensor_transfer(sensor, result.amplifier)(s) / result.response_v_per_ms2
    return H * S


def _compare(result, f_lo=20.0, f_hi=1500.0):
    f = result.frequency_hz
    H1, coh = result.average.H1, result.average.coherence
    tau = result.spec.processing.exponential_tau_s
    s = 2j * np.pi * f + 1.0 / tau
    G = expected_h1(result, s)
    band = (f >= f_lo) & (f <= f_hi) & (coh[0] > COHERENT)
    ratio = H1[0, band] / G[band]
    return band, ratio


CHAINS = [["1e6 N/m"], ["2e6 N/m", "3e6 N/m", "1.5e6 N/m"]]


@pytest.mark.parametrize("kz", CHAINS)
def test_h1_matches_analytic_accelerance_with_sensor_dynamics(tmp_path, kz):
    """Noise floors off, a 32-bit ADC and every hit on its mark: the chain is exact (the
    remaining 1e-4 is the force window's cut of the anti-alias filter's ringing)."""
    stage = chain_stage(tmp_path, kz)
    t = small_test(tmp_path, stage, "p1", f"p{len(kz)}",
                   acquisition={"runs": 1, "hits_per_run": 5, "adc_bits": 32},
                   noise={"force": "0 N", "response": "0 m/s^2"},
                   hammer={"position_std": "0 mm"})
    res = run_test(load_test(str(t)))
    # to 1.4 kHz: closer to the rubber tip's 1.51 kHz force zero the force is tiny and the
    # force window's cut of the filter ringing reaches ~1e-3
    band, ratio = _compare(res, 20.0, 1400.0)
    assert band.sum() > 2700
    assert np.max(np.abs(np.abs(ratio) - 1)) < MAG_TOL / 10
    assert np.max(np.abs(np.degrees(np.angle(ratio)))) < PHASE_TOL_DEG / 10


@pytest.mark.parametrize("kz", CHAINS)
def test_h1_random_error_with_noise_follows_theory(tmp_path, kz):
    """With the default noise floors, H1 scatters about the analytic FRF by the normalised
    random error of Bendat & Piersol, eps = sqrt((1 - g2) / (2 n g2)): within 1 % and 1 deg
    wherever eps < 0.25 % (1 % = 4 sigma), and |error| / eps of unit spread elsewhere."""
    stage = chain_stage(tmp_path, kz)
    n = 20
    t = small_test(tmp_path, stage, "p1", f"p{len(kz)}",
                   acquisition={"runs": 1, "hits_per_run": n},
                   hammer={"position_std": "0 mm"})
    res = run_test(load_test(str(t)))
    band, ratio = _compare(res)
    coh = res.average.coherence[0, band]
    eps = np.sqrt((1 - coh) / (2 * n * coh))
    err = np.abs(ratio) - 1
    sharp = eps < MAG_TOL / 4
    assert sharp.sum() > 1000
    assert np.max(np.abs(err[sharp])) < MAG_TOL
    assert np.max(np.abs(np.degrees(np.angle(ratio[sharp])))) < PHASE_TOL_DEG
    z = err[eps > 0] / eps[eps > 0]
    assert 0.5 < np.std(z) < 1.5
    assert np.max(np.abs(z)) < 6


def test_output_noise_leaves_h1_unbiased_and_biases_h2_high(tmp_path):
    stage = chain_stage(tmp_path, ["2e6 N/m", "3e6 N/m", "1.5e6 N/m"])
    t = small_test(tmp_path, stage, "p1", "p3",
                   acquisition={"runs": 1, "hits_per_run": 60, "max_hits_per_run": 200},
                   noise={"force": "0 N", "response": "0.3 m/s^2"},
                   hammer={"double_hit_probability": 0.0, "overload_probability": 0.0,
                           "position_std": "0 mm"})
    res = run_test(load_test(str(t)))
    f = res.frequency_hz
    H1, H2, coh = res.average.H1, res.average.H2, res.average.coherence
    s = 2j * np.pi * f + 1.0 / res.spec.processing.exponential_tau_s
    G = expected_h1(res, s)
    # lines chosen by frequency, not by their (noisy) coherence, which would select the
    # lines where the noise happened to add in phase: 600-800 Hz, where the transfer to the
    # far mass is small and the response noise dominates
    low_snr = (f > 600) & (f < 800)
    assert np.median(coh[0, low_snr]) < 0.7
    r1 = H1[0, low_snr] / G[low_snr]
    r2 = np.abs(H2[0, low_snr] / G[low_snr])
    # H1 is unbiased: the complex ratio scatters about 1 (its magnitude would not: noise adds)
    assert abs(np.mean(r1) - 1) < 0.05
    # H2 is biased high by 1/coherence = 1 + 1/SNR
    assert np.median(r2) > 1.4
    # H2/H1 = 1/coherence exactly
    np.testing.assert_allclose(np.abs(H2[0, low_snr] / H1[0, low_snr]),
                               1 / coh[0, low_snr], rtol=1e-9)


def test_mode_above_nyquist_does_not_fold_back(tmp_path):
    """A 3.0 kHz mode (Nyquist 2048 Hz) would alias to 1096 Hz; the anti-alias filter
    removes it, so H1 there follows the model."""
    # m1: 1 kg on 3.6e8 N/m -> 3.0 kHz; m2 on 1e7 -> ~500 Hz
    stage = chain_stage(tmp_path, ["3.55e8 N/m", "1e7 N/m"])
    t = small_test(tmp_path, stage, "p1", "p1", acquisition={"runs": 1, "hits_per_run": 10})
    res = run_test(load_test(str(t)))
    fz = res.modes.frequency_hz
    assert np.any((fz > 2100) & (fz < 4000))
    band, ratio = _compare(res, 1000.0, 1200.0)
    assert band.sum() > 100
    assert np.max(np.abs(np.abs(ratio) - 1)) < MAG_TOL
    # and no picked peak near the alias frequency
    alias = res.sample_rate_hz - fz[(fz > 2100) & (fz < 4000)][0]
    assert all(abs(r.peak_hz_mean - alias) > 20 for r in res.summary)


def _chain3(tip="rubber"):
    spec = load_test("test3", overrides={"acquisition": {"runs": 1, "hits_per_run": 5},
                                         "hammer": {"tip": tip}})
    return spec, build_chain(spec)


@pytest.mark.parametrize("tip", ["rubber", "plastic", "metal"])
def test_double_hit_detection_ignores_filter_ringing_of_every_tip(tip):
    """Short pulses make the anti-alias filter ring by up to 44 % of the peak: no single
    hit may be taken for a double, and every rebound of the configured range is caught."""
    from dataclasses import replace
    spec, chain = _chain3(tip)
    rng = np.random.default_rng(11)
    fs, n = chain.daq.sample_rate_hz, chain.daq.n_samples
    for p_double, expect in ((0.0, False), (1.0, True)):
        sc = replace(hit_scatter(spec, fs), double_hit_probability=p_double, overload_probability=0.0)
        d = draw_hits(rng, 40, sc, chain.hammer, chain.tip)
        b = simulate_batch(chain, d, spec.acquisition.pretrigger_s, n)
        flags = detect_double_hit(b.force_v / chain.force_v_per_n, fs,
                                  spec.processing.double_hit_threshold)
        assert np.all(flags == expect)
    res = run_test(load_test("test3", overrides={"acquisition": {"runs": 1, "hits_per_run": 5},
                                                 "hammer": {"tip": tip}}))
    assert int(res.runs[0].accepted.sum()) == 5


def test_injected_double_hits_and_overloads_are_always_caught():
    spec, chain = _chain3()
    from dataclasses import replace
    rng = np.random.default_rng(7)
    fs, n = chain.daq.sample_rate_hz, chain.daq.n_samples
    thr = spec.processing.double_hit_threshold
    for p_double, expect in ((1.0, True), (0.0, False)):
        sc = replace(hit_scatter(spec, fs), double_hit_probability=p_double, overload_probability=0.0)
        d = draw_hits(rng, 40, sc, chain.hammer, chain.tip)
        b = simulate_batch(chain, d, spec.acquisition.pretrigger_s, n)
        force_n = b.force_v / chain.force_v_per_n
        flags = detect_double_hit(force_n, fs, thr)
        assert np.all(flags == expect)
    # overload: a run where every hit is too hard has every hit rejected for overload
    res = run_test(load_test("test3", overrides={
        "acquisition": {"runs": 1, "hits_per_run": 4, "max_hits_per_run": 30},
        "hammer": {"overload_probability": 0.5, "double_hit_probability": 0.5}}))
    hits = res.runs[0].hits
    for h in hits:
        if h.injected_overload and h.injected_double:
            assert not h.accepted      # either reason rejects it
        elif h.injected_overload:
            assert not h.accepted and "overload" in h.reason
        if h.injected_double:
            assert not h.accepted and "double hit" in h.reason
        if not (h.injected_double or h.injected_overload):
            assert h.accepted
    assert sum(h.accepted for h in hits) == 4


def test_same_seed_same_numbers_bit_for_bit():
    o = {"acquisition": {"runs": 2, "hits_per_run": 4}}
    a = run_test(load_test("test5", overrides=o))
    b = run_test(load_test("test5", overrides=o))
    for ra, rb in zip(a.runs, b.runs):
        assert np.array_equal(ra.force_n, rb.force_n)
        assert np.array_equal(ra.response_ms2, rb.response_ms2)
        assert np.array_equal(ra.frf.H1, rb.frf.H1, equal_nan=True)
    assert len(a.summary) == len(b.summary)
    for ra, rb in zip(a.summary, b.summary):       # NaN (a std of one run) equals itself
        for k, va in ra.as_dict().items():
            vb = rb.as_dict()[k]
            assert va == vb or (isinstance(va, float) and np.isnan(va) and np.isnan(vb)), k
    c = run_test(load_test("test5", overrides={**o, "seed": 99}))
    assert not np.array_equal(a.runs[0].force_n, c.runs[0].force_n)


def test_every_run_averages_the_requested_number_of_accepted_hits():
    res = run_test(load_test("test3", overrides={"acquisition": {"runs": 3, "hits_per_run": 6},
                                                 "hammer": {"double_hit_probability": 0.3}}))
    for r in res.runs:
        assert int(r.accepted.sum()) == 6 == r.frf.n_averages
        rejected = [h for h in r.hits if not h.accepted]
        assert all(h.reason for h in rejected)


def _cli(*args, cwd=ROOT):
    return subprocess.run(["hammerlab", *args], capture_output=True, text=True, cwd=cwd)


def test_cli_run_refuses_to_replace_a_file(tmp_path):
    (tmp_path / "test3").write_text("not a results folder")
    p = _cli("run", "test3", "--runs", "1", "--hits", "2", "--out", str(tmp_path))
    assert p.returncode == 2 and "--out" in p.stderr and "Traceback" not in p.stderr
    assert (tmp_path / "test3").read_text() == "not a results folder"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["test3"]


def test_cli_run_end_to_end(tmp_path):
    p = _cli("run", "test3", "--runs", "2", "--hits", "5", "--out", str(tmp_path),
             "--format", "json")
    assert p.returncode == 0, p.stderr
    rows = json.loads(p.stdout)
    folder = tmp_path / "test3"
    with open(folder / "summary.csv") as fh:
        summary = list(csv.DictReader(fh))
    assert len(summary) == len(rows) > 0
    for a, b in zip(rows, summary):
        assert float(b["peak_hz_mean"]) == pytest.approx(a["peak_hz_mean"], rel=1e-9)
    with open(folder / "hits.csv") as fh:
        hits = list(csv.DictReader(fh))
    for run in ("1", "2"):
        assert sum(h["accepted"] == "yes" for h in hits if h["run"] == run) == 5
    frf = np.genfromtxt(folder / "frf.csv", delimiter=",", names=True)
    assert frf["frequency_hz"][1] == pytest.approx(0.5)
    assert frf["frequency_hz"][-1] == pytest.approx(1600.0)
    assert np.all((frf["coherence"] >= 0) & (frf["coherence"] <= 1))
    for png in ("frf.png", "force.png"):
        assert (folder / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "run 2/2" in p.stderr
    assert not list(tmp_path.glob(".test3.*"))


@pytest.mark.parametrize("edit, key, value", [
    ({"sensor": {"model": "CA-YD-999"}}, "sensor.model", "CA-YD-999"),
    ({"excitation": {"point": "nowhere", "direction": "-Z"}}, "excitation.point", "nowhere"),
    ({"responses": [{"point": "y_stator_top", "direction": "+W"}]}, "responses[0].direction", "+W"),
    ({"acquisition": {"resolution": "0.3 Hz"}}, "acquisition.resolution", "0.3 Hz"),
    ({"acquisition": {"trigger_level": "900 N"}}, "acquisition.trigger_level", "900 N"),
    ({"acquisition": {"bandwidth": "1600"}}, "acquisition.bandwidth", "1600"),
    ({"hammer": {"tip": "wood"}}, "hammer.tip", "wood"),
    ({"hammer": {"double_hit_delay": "[8, 2] ms"}}, "hammer.double_hit_delay", "[8, 2] ms"),
    ({"hammer": {"double_hit_ratio": "[0.1, 1.5]"}}, "hammer.double_hit_ratio", "[0.1, 1.5]"),
    ({"acquisition": {"pretrigger": "100 ms"}}, "processing.force_window", "50 ms"),
    ({"processing": {"min_frequency": "1200 Hz", "max_frequency": "1100 Hz"}},
     "processing.min_frequency", "1200 Hz"),
    ({"table_rows": [99]}, "table_rows", "99"),
    ({"sensor": {"model": "CA-YD-117", "transverse_angle": 30}}, "sensor.transverse_angle", "30"),
    ({"pose": {"x": "2 m"}}, "pose.x", "2000 mm"),
])
def test_bad_test_configs_exit_2_and_write_nothing(tmp_path, edit, key, value):
    base = yaml.safe_load((TESTS_DIR / "test3.yaml").read_text())
    base["extends"] = str(TESTS_DIR / "common.yaml")
    for k, v in edit.items():
        if isinstance(v, dict) and isinstance(base.get(k), dict):
            base[k].update(v)
        else:
            base[k] = v
    cfg = tmp_path / "bad.yaml"
    cfg.write_text(yaml.safe_dump(base))
    out = tmp_path / "out"
    p = _cli("run", str(cfg), "--out", str(out))
    assert p.returncode == 2, p.stderr
    assert "Traceback" not in p.stderr
    line = p.stderr.strip().splitlines()
    assert len(line) == 1
    assert str(cfg) in line[0] and key in line[0] and value in line[0]
    assert not out.exists() or not any(out.iterdir())


def test_charge_amplifier_saturation_clips_and_rejects():
    """A charge amplifier whose output range sits inside the spread of the hits' response
    peaks: the hits above it are clipped at the range and rejected as amplifier overloads,
    the others pass; the sensor's own rating is far above and never trips."""
    base = {"acquisition": {"runs": 1, "hits_per_run": 6, "max_hits_per_run": 200},
            "hammer": {"double_hit_probability": 0.0, "overload_probability": 0.0}}
    spec = load_test("test3", overrides=base)
    chain = build_chain(spec)
    fs = chain.daq.sample_rate_hz
    d = draw_hits(np.random.default_rng(5), 40, hit_scatter(spec, fs), chain.hammer, chain.tip)
    b = simulate_batch(chain, d, spec.acquisition.pretrigger_s, chain.daq.n_samples)
    peaks_v = np.max(np.abs(b.response_v), axis=(1, 2))
    limit_v = float(np.median(peaks_v))
    res = run_test(load_test("test3", overrides={
        **base, "sensor": {"amplifier_range": f"{limit_v} V"}}))
    run = res.runs[0]
    limit_ms2 = limit_v / res.response_v_per_ms2
    lsb_ms2 = 2 * res.ranges_v[1] / 2 ** spec.acquisition.adc_bits / res.response_v_per_ms2
    over = [i for i, h in enumerate(run.hits) if "amplifier overload" in h.reason]
    assert over and all(not run.hits[i].accepted for i in over)
    for i in over:
        assert np.max(np.abs(run.response_ms2[i])) == pytest.approx(limit_ms2, abs=lsb_ms2)
    for i in np.flatnonzero(run.accepted):
        assert np.max(np.abs(run.response_ms2[i])) < limit_ms2
    assert not any("sensor overload" in h.reason for h in run.hits)
    assert int(run.accepted.sum()) == 6


def test_runs_longer_than_a_batch_keep_every_hit_in_order(monkeypatch):
    """Hits are simulated MAX_BATCH_HITS at a time: with a batch of 3, a run of 8 accepted
    hits takes several batches; every hit's records are filled (no untouched rows), the
    hits are numbered in order, and the run's H1 averages exactly its accepted hits."""
    import hammerlab.virtual_test.records as records
    from hammerlab.frf.estimators import h1_h2
    from hammerlab.virtual_test.chain import windows
    monkeypatch.setattr(records, "MAX_BATCH_HITS", 3)
    spec = load_test("test3", overrides={"acquisition": {"runs": 1, "hits_per_run": 8},
                                         "hammer": {"double_hit_probability": 0.3}})
    res = run_test(spec)
    run = res.runs[0]
    n_hits = len(run.hits)
    assert n_hits >= 8 and [h.hit for h in run.hits] == list(range(1, n_hits + 1))
    assert run.force_n.shape[0] == run.response_ms2.shape[0] == n_hits
    # every record holds its pulse: the force peak of each row is the row's peak force
    peaks = np.max(run.force_n, axis=1)
    assert np.allclose(peaks, [h.peak_force_n for h in run.hits], rtol=0, atol=0)
    assert np.all(peaks > 0.5 * np.median(peaks))
    assert np.all(np.std(run.response_ms2, axis=-1) > 0)
    assert int(run.accepted.sum()) == 8 == run.frf.n_averages
    wf, wr = windows(spec, run.force_n.shape[1], res.sample_rate_hz)
    direct = h1_h2(run.force_n[run.accepted], run.response_ms2[run.accepted],
                   res.sample_rate_hz, wf, wr, bandwidth_hz=spec.acquisition.bandwidth_hz)
    assert np.allclose(direct.H1, run.frf.H1, rtol=1e-12, atol=0, equal_nan=True)


def test_a_run_within_one_batch_draws_as_before(monkeypatch):
    """Bounding the batch changes nothing for a run of no more hits than a batch: the
    same draws in the same order, bit for bit."""
    import hammerlab.virtual_test.records as records
    o = {"acquisition": {"runs": 1, "hits_per_run": 5}}
    a = run_test(load_test("test3", overrides=o))
    monkeypatch.setattr(records, "MAX_BATCH_HITS", 10_000)
    b = run_test(load_test("test3", overrides=o))
    assert np.array_equal(a.runs[0].force_n, b.runs[0].force_n)
    assert np.array_equal(a.runs[0].response_ms2, b.runs[0].response_ms2)
