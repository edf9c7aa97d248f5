"""A stage whose bearing stiffness depends on frequency: the
per-mode iteration against the scalar root of omega^2 = k(omega) / m, the direct FRF, and
the virtual test's FRF route against the exact pole-residue route in the static limit."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import yaml
from scipy.optimize import brentq

from hammerlab.configio import shipped
from hammerlab.structure.config import load_stage
from hammerlab.structure.modal import direct_frf, frf, modes
from hammerlab.structure.model import assemble
from hammerlab.virtual_test.chain import build_chain
from hammerlab.virtual_test.config import load_test
from hammerlab.virtual_test.records import hit_scatter, simulate_batch

from test_structure import block_stage

TABLE = {"frequencies": "[1, 30, 100, 300, 1000, 3000] Hz", "ratio": [1.0, 1.02, 1.1, 1.3,
                                                                        1.6, 1.8]}


def test_bounce_mode_is_the_root_of_the_frequency_dependent_stiffness():
    """Block on four springs: the bounce mode of the iteration solves
    (2 pi f)^2 m = 4 k ratio(f) (ratio interpolated in log f)."""
    st = block_stage()
    data = copy.deepcopy(st.config)
    data["bearings"]["feet"]["dynamic"] = TABLE
    dyn = load_stage("block.yaml", data=data)
    m0 = modes(assemble(st))
    m1 = modes(assemble(dyn))
    mass = st.bodies[0].props.mass_kg
    curve = dyn.bearings[0].dynamic
    k = 1e6

    def g(f):
        return (2 * np.pi * f) ** 2 * mass - 4 * k * float(curve.ratio_at(f))
    f_bounce = brentq(g, 1.0, 2000.0, xtol=1e-12)
    z = [i for i, lab in enumerate(m1.labels) if lab.motion == "z"][0]
    assert m1.frequency_hz[z] == pytest.approx(f_bounce, rel=1e-8)
    z0 = [i for i, lab in enumerate(m0.labels) if lab.motion == "z"][0]
    # every spring scaled alike: the bounce moves by sqrt(ratio) at its own frequency
    assert m1.frequency_hz[z] / m0.frequency_hz[z0] == pytest.approx(
        np.sqrt(float(curve.ratio_at(m1.frequency_hz[z]))), rel=1e-8)
    # shapes stay mass-normalised
    M = assemble(dyn).M
    for r in np.flatnonzero(~m1.rigid):
        assert m1.shapes[:, r] @ M @ m1.shapes[:, r] == pytest.approx(1.0, rel=1e-9)


def test_direct_frf_equals_the_modal_sum_for_a_constant_stiffness():
    st = block_stage()
    m = modes(assemble(st))
    a = m.assembly
    f = np.linspace(5, 800, 400)
    r_out, r_in = a.point_row("corner", [0, 0, 1]), a.point_row("top", [0, 0, 1])
    np.testing.assert_allclose(direct_frf(m, r_out, r_in, f), frf(m, r_out, r_in, f),
                               rtol=1e-7, atol=1e-12)


def test_frf_route_equals_the_pole_residue_route_in_the_static_limit(tmp_path):
    """With a stiffness curve of ratio 1 everywhere the stage is the static one, built
    through the frequency route: its records equal the exact pole-residue records."""
    from hammerlab.configio import load_yaml, plain
    data = plain(load_yaml(shipped("stage", "stage")))
    flat = {"frequencies": "[1, 10000] Hz", "ratio": [1.0, 1.0]}
    for kind in data["bearings"]:
        data["bearings"][kind]["dynamic"] = flat
    p = tmp_path / "stage_dyn.yaml"
    p.write_text(yaml.safe_dump(data))
    spec_s = load_test("test3", {"acquisition.runs": 1, "acquisition.hits_per_run": 3})
    spec_d = load_test("test3", {"acquisition.runs": 1, "acquisition.hits_per_run": 3,
                                 "stage": str(p)})
    ch_s, ch_d = build_chain(spec_s), build_chain(spec_d)
    assert ch_d.frequency_route is not None and ch_s.frequency_route is None
    np.testing.assert_allclose(ch_d.modes.frequency_hz, ch_s.modes.frequency_hz, rtol=1e-9)
    fs, n = ch_s.daq.sample_rate_hz, ch_s.daq.n_samples
    from hammerlab.excitation.hammer import draw_hits
    d = draw_hits(np.random.default_rng(3), 4, hit_scatter(spec_s, fs), ch_s.hammer, ch_s.tip)
    a = simulate_batch(ch_s, d, spec_s.acquisition.pretrigger_s, n)
    b = simulate_batch(ch_d, d, spec_d.acquisition.pretrigger_s, n)
    peak = np.max(np.abs(a.response_v))
    assert np.max(np.abs(a.response_v - b.response_v)) < 1e-4 * peak
    np.testing.assert_array_equal(a.force_v, b.force_v)


def test_direct_frf_of_a_single_dof_is_the_closed_form():
    """One coordinate of mass m, damping c and stiffness k: receptance 1/(k - w^2 m + i w c),
    mobility i w times it, accelerance -w^2 times it; with a window's shift the same at
    s = i w + 1/tau; and the stage's direct solve equals numpy.linalg.solve line by line."""
    from types import SimpleNamespace
    mass, c, k = 2.0, 30.0, 2.0e6
    asm = SimpleNamespace(M=np.array([[mass]]),
                          stiffness_at=lambda f: np.full((np.size(f), 1, 1), k))
    m = SimpleNamespace(assembly=asm, rigid=np.array([False]),
                        damping_matrix=lambda: np.array([[c]]))
    f = np.array([0.0, 10.0, 159.15, 400.0, 3000.0])
    w = 2 * np.pi * f
    rec = 1 / (k - w ** 2 * mass + 1j * w * c)
    row = np.array([1.0])
    np.testing.assert_allclose(direct_frf(m, row, row, f, "receptance"), rec, rtol=1e-13)
    np.testing.assert_allclose(direct_frf(m, row, row, f, "mobility"), 1j * w * rec, rtol=1e-13)
    np.testing.assert_allclose(direct_frf(m, row, row, f), -w ** 2 * rec, rtol=1e-13, atol=0)
    tau = 0.05
    s = 1j * w + 1 / tau
    np.testing.assert_allclose(direct_frf(m, row, row, f, exp_window_tau_s=tau),
                               s ** 2 / (mass * s ** 2 + c * s + k), rtol=1e-13)

    st = block_stage()
    md = modes(assemble(st))
    a = md.assembly
    r_out = np.stack([a.point_row("corner", [0, 0, 1]), a.point_row("top", [1, 0, 0])])
    r_in = a.point_row("top", [0, 0, 1])
    lines = np.array([7.0, 55.0, 240.0])
    C = md.damping_matrix()
    got = direct_frf(md, r_out, r_in[None, :], lines)
    for i, fl in enumerate(lines):
        wl = 2 * np.pi * fl
        A = a.stiffness_at(np.array([fl]))[0] - wl ** 2 * a.M + 1j * wl * C
        x = np.linalg.solve(A, r_in)
        np.testing.assert_allclose(got[:, 0, i], -wl ** 2 * (r_out @ x), rtol=1e-10)
