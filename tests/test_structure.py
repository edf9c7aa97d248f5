"""Closed-form checks of the structure model: inertia, springs, sliding springs, modes, FRF."""

from __future__ import annotations

import copy

import numpy as np

from hammerlab.configio import shipped
import pytest

from hammerlab.structure import inertia
from hammerlab.structure.config import load_stage
from hammerlab.structure.modal import modes, point_frf
from hammerlab.structure.model import assemble

REL = 1e-9        # exact algebra
FREQ_REL = 1e-6   # eigenvalue solutions


def block_stage(a=0.3, b=0.2, k="1 N/um", mass_props=None, pads=None, extra=None):
    """A 0.6 x 0.4 x 0.1 m steel block on four vertical springs at (+-a, +-b) under its CoM."""
    data = {
        "name": "block",
        "pose_axes": {"x": {"direction": "+X", "bodies": ["block"], "travel": "[-1, 1] m"}},
        "bodies": [{"name": "block", "parts": [
            {"name": "b", "shape": "box", "size": "[600, 400, 100] mm",
             "center": "[0, 0, 50] mm", "density": "7850 kg/m^3"}]}],
        "points": {"top": {"body": "block", "at": "[0, 0, 100] mm"},
                   "corner": {"body": "block", "at": "[250, 150, 100] mm"}},
        "bearings": {"feet": {"stiffness": k, "damping_ratio": 0.01, "pads": pads or [
            {"name": "foot", "stator": "ground", "slider": "block", "normal": "+Z",
             "at": f"[[{-a}, {-b}, 0.05], [{a}, {-b}, 0.05], [{-a}, {b}, 0.05], [{a}, {b}, 0.05]] m"}]}},
        # lateral joint so the in-plane motion is not a mechanism
        "joints": {"lateral": {"role": "structural", "between": ["ground", "block"],
                               "at": "[0, 0, 50] mm",
                               "stiffness": {"x": "1 N/um", "y": "1 N/um"},
                               "rotational_stiffness": {"rz": "1e5 N m/rad"},
                               "damping_ratio": 0.02}},
    }
    if extra:
        data.update(extra)
    return load_stage("block.yaml", data=data)


def test_point_spring_stiffness_pattern():
    """Spring at (0.1, 0.2, 0) along z on a body whose reference point is the origin."""
    pads = [{"name": "s", "stator": "ground", "slider": "block", "normal": "+Z",
             "at": "[0.1, 0.2, 0.05] m"}]
    st = block_stage(pads=pads, k="1 N/m")
    # the block's CoM is at (0, 0, 0.05): the spring is at (0.1, 0.2, 0) relative to it
    a = assemble(st)
    K = a.elements[0].K[:6, :6]
    expected = np.zeros((6, 6))
    z, rx, ry = 2, 3, 4
    expected[z, z] = 1.0
    expected[z, rx] = expected[rx, z] = 0.2
    expected[z, ry] = expected[ry, z] = -0.1
    expected[rx, rx] = 0.04
    expected[ry, ry] = 0.01
    expected[rx, ry] = expected[ry, rx] = -0.02
    np.testing.assert_allclose(K, expected, atol=1e-15)


def test_block_on_four_springs_bounce_roll_pitch():
    a_, b_ = 0.3, 0.2
    st = block_stage(a=a_, b=b_)
    m_ = st.bodies[0].props.mass_kg
    I = np.diag(st.bodies[0].props.inertia_kg_m2)
    k = 1e6
    m = modes(assemble(st))
    f = m.frequency_hz
    bounce = np.sqrt(4 * k / m_) / (2 * np.pi)
    roll = np.sqrt(4 * k * b_ ** 2 / I[0]) / (2 * np.pi)
    pitch = np.sqrt(4 * k * a_ ** 2 / I[1]) / (2 * np.pi)
    for target, motion in ((bounce, "z"), (roll, "rx"), (pitch, "ry")):
        i = int(np.argmin(np.abs(f - target)))
        assert f[i] == pytest.approx(target, rel=FREQ_REL)
        assert m.labels[i].motion == motion
        assert m.labels[i].share > 0.99


def test_unit_cube_about_corner_and_cylinder():
    cube = inertia.box([1, 1, 1], 1.0, center_m=[0.5, 0.5, 0.5])
    M = inertia.spatial_inertia(cube, [0, 0, 0])
    rot = M[3:, 3:]
    np.testing.assert_allclose(np.diag(rot), [2 / 3] * 3, rtol=REL)
    off = rot[~np.eye(3, dtype=bool)]
    np.testing.assert_allclose(off, -0.25, rtol=REL)
    # mass-rotation coupling m [c]x with c = (0.5, 0.5, 0.5)
    np.testing.assert_allclose(M[:3, 3:], -inertia.skew([0.5, 0.5, 0.5]), rtol=REL)
    cyl = inertia.cylinder(0.1, 0.3, 2.0 / (np.pi * 0.01 * 0.3))
    assert cyl.mass_kg == pytest.approx(2.0, rel=REL)
    assert cyl.inertia_kg_m2[2, 2] == pytest.approx(0.01, rel=REL)
    assert cyl.inertia_kg_m2[0, 0] == pytest.approx(0.02, rel=REL)


def test_composite_body_parallel_axis():
    """Two point-like halves: the composite inertia equals the direct sum about the CoM."""
    p1 = inertia.box([0.1, 0.1, 0.1], 1000, center_m=[-0.5, 0, 0])
    p2 = inertia.box([0.1, 0.1, 0.1], 1000, center_m=[0.5, 0, 0])
    tot = p1 + p2
    np.testing.assert_allclose(tot.com_m, 0, atol=1e-15)
    m = p1.mass_kg
    assert tot.inertia_kg_m2[1, 1] == pytest.approx(2 * (p1.inertia_kg_m2[1, 1] + m * 0.25))
    assert tot.inertia_kg_m2[0, 0] == pytest.approx(2 * p1.inertia_kg_m2[0, 0])


@pytest.mark.parametrize("dm, ratio", [(0.015, 0.99258), (0.050, 0.97590)])
def test_mass_loading_single_dof(dm, ratio):
    """A 1 kg body on a z spring; an accelerometer mass at its CoM lowers fz by sqrt(m/(m+dm))."""
    data = {
        "name": "sdof", "pose_axes": {},
        "bodies": [{"name": "m", "parts": [{"name": "p", "shape": "explicit", "mass": "1 kg",
                                            "center": "[0, 0, 0] m",
                                            "inertia": "[1e-3, 1e-3, 1e-3] kg m^2"}]}],
        "points": {"c": {"body": "m", "at": "[0, 0, 0] m"}},
        "bearings": {},
        "joints": {"j": {"role": "structural", "between": ["ground", "m"], "at": "[0, 0, 0] m",
                         "stiffness": {"x": "3 N/um", "y": "3 N/um", "z": "1 N/um"},
                         "rotational_stiffness": {"rx": "1e4 N m/rad", "ry": "1e4 N m/rad",
                                                  "rz": "1e4 N m/rad"},
                         "damping_ratio": 0.01}},
    }
    st = load_stage("sdof.yaml", data=data)
    f0 = modes(assemble(st)).frequency_hz
    loaded = copy.deepcopy(data)
    loaded["added_masses"] = [{"point": "c", "mass": f"{dm * 1e3:g} g"}]
    f1 = modes(assemble(load_stage("sdof.yaml", data=loaded))).frequency_hz
    fz0 = np.sqrt(1e6 / 1.0) / (2 * np.pi)
    i = int(np.argmin(np.abs(f0 - fz0)))
    assert f0[i] == pytest.approx(fz0, rel=FREQ_REL)
    assert f1[i] / f0[i] == pytest.approx(ratio, abs=5e-6)


def test_sliding_spring_lever_arm_follows_the_slider():
    """Moving the slider by d moves the application point: on the stator the lever arm
    grows by d, on the slider it stays. Compare K with the hand-built Jacobian."""
    data = {
        "name": "slide",
        "pose_axes": {"x": {"direction": "+X", "bodies": ["slider"], "travel": "[-1, 1] m"}},
        "bodies": [
            {"name": "stator", "parts": [{"name": "s", "shape": "box", "size": "[1, 0.2, 0.1] m",
                                          "center": "[0, 0, -0.05] m", "density": "1000 kg/m^3"}]},
            {"name": "slider", "parts": [{"name": "s", "shape": "box", "size": "[0.2, 0.2, 0.1] m",
                                          "center": "[0, 0, 0.05] m", "density": "1000 kg/m^3"}]}],
        "points": {},
        "bearings": {"pad": {"stiffness": "10 N/um", "damping_ratio": 0.01, "pads": [
            {"name": "p", "stator": "stator", "slider": "slider", "normal": "+Z",
             "at": "[0.05, 0.03, 0] m"}]}},
        "joints": {},
    }
    st = load_stage("slide.yaml", data=data)
    k = 1e7
    for d in (0.0, 0.2, -0.35):
        a = assemble(st, {"x": d})
        p = np.array([0.05 + d, 0.03, 0.0])
        rA = p - np.array([0, 0, -0.05])
        rB = p - np.array([d, 0, 0.05])
        n = np.array([0, 0, 1.0])
        G = np.concatenate([-n @ inertia.point_jacobian(rA), n @ inertia.point_jacobian(rB)])
        np.testing.assert_allclose(a.K, k * np.outer(G, G), rtol=REL, atol=1e-6)
    # the stator-side rotational terms change with d exactly as (x_p)^2
    K0 = assemble(st, {"x": 0.0}).K
    K1 = assemble(st, {"x": 0.2}).K
    ry = 4  # stator ry
    assert K1[ry, ry] - K0[ry, ry] == pytest.approx(k * (0.25 ** 2 - 0.05 ** 2), rel=REL)
    assert K1[6 + 4, 6 + 4] == pytest.approx(K0[6 + 4, 6 + 4], rel=REL)


@pytest.mark.parametrize("pose", [{"x": 0.0, "y": 0.0}, {"x": 0.1, "y": -0.05},
                                  {"x": -0.15, "y": 0.08}])
def test_default_stage_matrices_are_symmetric_and_definite(pose):
    st = load_stage()
    a = assemble(st, pose)
    assert a.M.shape == (24, 24)
    np.testing.assert_allclose(a.M, a.M.T, atol=0)
    np.testing.assert_allclose(a.K, a.K.T, atol=0)
    assert np.all(np.linalg.eigvalsh(a.M) > 0)
    assert np.min(np.linalg.eigvalsh(a.K)) > -1e-6 * np.max(np.abs(a.K))


def test_default_stage_depends_on_pose():
    st = load_stage()
    m0 = modes(assemble(st, {"x": 0.0, "y": 0.0}))
    f0 = m0.frequency_hz[~m0.rigid]
    f1 = modes(assemble(st, {"x": 0.1, "y": -0.05})).frequency_hz[~m0.rigid]
    assert np.max(np.abs(f1 - f0) / f0) > 1e-3


def test_free_motors_give_rigid_body_modes():
    # the servo extension with its loops opened: x motor, y motor and the planar motor's
    # x, y, rz, five mechanism directions
    m = modes(assemble(load_stage(shipped("stage", "stage.servo"), motors_override="free")))
    assert int(m.rigid.sum()) == 5
    assert np.all(m.damping_ratio[m.rigid] == 0)
    # the paper's open-loop stage: its two travel axes (x of the coarse and fine stage
    # together, y of the fine stage), nothing else
    m = modes(assemble(load_stage()))
    assert int(m.rigid.sum()) == 2
    names = [b.name for b in m.assembly.stage.bodies]
    ke = m.kinetic_energy[:, m.rigid].reshape(len(names), 6, 2)
    assert ke[names.index("base")].sum() < 1e-9        # the bolted base never moves
    assert np.all(ke[:, 2:, :].sum(axis=(0, 1)) < 1e-6)  # no z or rotation in them


def test_mass_normalised_shapes_and_strain_energy_damping():
    st = block_stage()
    m = modes(assemble(st))
    np.testing.assert_allclose(m.shapes.T @ m.assembly.M @ m.shapes, np.eye(6), atol=1e-10)
    # a bounce mode works only the feet (zeta 0.01); the rz mode only the joint (0.02)
    i_z = [i for i, l in enumerate(m.labels) if l.motion == "z"][0]
    i_rz = [i for i, l in enumerate(m.labels) if l.motion == "rz"][0]
    assert m.damping_ratio[i_z] == pytest.approx(0.01, rel=1e-9)
    assert m.damping_ratio[i_rz] == pytest.approx(0.02, rel=1e-9)


@pytest.mark.parametrize("motors, pose", [("servo", {"x": 0.0, "y": 0.0}),
                                          ("servo", {"x": 0.1, "y": -0.05}),
                                          ("free", {"x": -0.15, "y": 0.08})])
def test_strain_energy_damping_is_the_dense_triple_product(motors, pose):
    """The modal strain energy per element from its non-zero block only (the fix of the
    O(n_dof^4) modal solve, bench/bench_growth.py) equals phi^T K_e phi over all DOFs, and
    the modes' damping equals the one from the dense products (rounding only)."""
    from hammerlab.structure.modal import element_strain_energy
    a = assemble(load_stage(motors_override=motors), pose)
    m = modes(a)
    Phi = m.shapes
    num = np.zeros(m.n_modes)
    den = np.zeros(m.n_modes)
    for e in a.elements:
        dense = np.einsum("ir,ij,jr->r", Phi, e.K, Phi)
        np.testing.assert_allclose(element_strain_energy(e.K, Phi), dense, rtol=1e-12,
                                   atol=1e-12 * np.max(np.abs(dense)))
        num += e.damping_ratio * dense
        den += dense
    ok = (den > 0) & ~m.rigid
    np.testing.assert_allclose(m.damping_ratio[ok], num[ok] / den[ok], rtol=1e-12)
    assert np.all(m.damping_ratio[~ok] == 0)


def test_modal_frf_equals_direct_inversion():
    """Independent check: modal superposition vs (K - w^2 M + i w C)^-1 with the model's C."""
    st = load_stage()
    m = modes(assemble(st))
    a = m.assembly
    C = m.damping_matrix()
    f = np.array([33.0, 87.0, 250.0, 640.0, 1000.0])
    H = point_frf(m, "table_corner", [0, 0, 1], "y_stator_top", [0, 0, 1], f, "receptance")
    cp = a.point_row("table_corner", [0, 0, 1])
    cq = a.point_row("y_stator_top", [0, 0, 1])
    for fi, h in zip(f, H):
        w = 2 * np.pi * fi
        x = np.linalg.solve(a.K - w * w * a.M + 1j * w * C, cq)
        assert h == pytest.approx(cp @ x, rel=1e-8)
    acc = point_frf(m, "table_corner", [0, 0, 1], "y_stator_top", [0, 0, 1], f)
    np.testing.assert_allclose(acc, -(2 * np.pi * f) ** 2 * H, rtol=1e-12)
    mob = point_frf(m, "table_corner", [0, 0, 1], "y_stator_top", [0, 0, 1], f, "mobility")
    np.testing.assert_allclose(mob, 1j * 2 * np.pi * f * H, rtol=1e-12)


def test_stage_takes_bearing_stiffness_from_the_film_solver():
    """configs/stage.film.yaml extends the default stage and asks the Reynolds solver for
    each bearing's stiffness at its equilibrium gap: the springs carry exactly that."""
    from pathlib import Path
    from hammerlab.bearing import equilibrium_stiffness
    root = Path(__file__).resolve().parents[1] / "configs"
    st = load_stage(root / "stage.film.yaml")
    base = load_stage(root / "stage.yaml")
    assert len(st.bearings) == len(base.bearings) == 28
    for kind in ("air_foot", "coarse_vertical", "coarse_horizontal"):
        want = equilibrium_stiffness(root / "bearings" / f"{kind}.yaml")["stiffness_n_per_m"]
        got = [b.stiffness_n_per_m for b in st.bearings if b.kind == kind]
        assert got and all(g == pytest.approx(want, rel=1e-12) for g in got)
    m0 = modes(assemble(base))
    f0 = m0.frequency_hz[~m0.rigid]
    f1 = modes(assemble(st)).frequency_hz[~m0.rigid]
    assert np.max(np.abs(f1 - f0) / f0) > 0.05


def test_film_stiffness_is_solved_once_per_distinct_bearing(monkeypatch, tmp_path):
    """A stage taking its bearing stiffness from the film solver solves each film once per
    distinct bearing file content, however often the stage is rebuilt (calibration)."""
    import hammerlab.bearing as bearing
    from hammerlab.configio import shipped
    from hammerlab.structure import config as stage_config
    calls = []
    real = bearing.equilibrium_stiffness

    def counting(path, *a, **k):
        calls.append(str(path))
        return real(path, *a, **k)

    monkeypatch.setattr(stage_config, "_FILM_CACHE", {})
    monkeypatch.setattr(bearing, "equilibrium_stiffness", counting)
    film = shipped("stage", "stage.film")
    first = load_stage(film)
    for _ in range(3):
        again = load_stage(film)
    assert len(calls) == 3                      # three bearing types, each solved once
    assert [b.stiffness_n_per_m for b in again.bearings] == \
        [b.stiffness_n_per_m for b in first.bearings]
    # a changed bearing file is a new input: solved again
    src = shipped("bearing", "air_foot").read_text()
    (tmp_path / "bearings").mkdir()
    (tmp_path / "bearings" / "air_foot.yaml").write_text(src.replace("orifice_diameter: 0.15 mm", "orifice_diameter: 0.16 mm"))
    for name in ("coarse_vertical", "coarse_horizontal"):
        (tmp_path / "bearings" / f"{name}.yaml").write_text(shipped("bearing", name).read_text())
    (tmp_path / "stage.yaml").write_text(f"extends: {shipped('stage', 'stage')}\n"
                                         + film.read_text().split("extends: stage.yaml", 1)[1])
    load_stage(tmp_path / "stage.yaml")
    assert len(calls) == 4
