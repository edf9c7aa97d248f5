"""The shape indicators of `hammerlab.modal_metrics` against hand values, and the users of
each formula calling the one home."""

from __future__ import annotations

import numpy as np
import pytest

from hammerlab import modal_metrics as mm
from hammerlab.modal_metrics import complexity, mac, mac_matrix, mass_mac, mpc, mpd_deg


# ------------------------------------------------------------------------------- MAC
def test_mac_of_a_shape_with_itself_and_with_a_complex_multiple_is_one():
    a = np.array([1.0 + 0.5j, -0.3j, 2.0, 0.7 - 1.1j])
    assert mac(a, a) == pytest.approx(1.0, abs=1e-15)
    assert mac(a, (0.2 - 3.0j) * a) == pytest.approx(1.0, abs=1e-15)
    # complex-safe: [1, i] with itself is 1 only with the conjugate (a^T a = 0 here)
    assert mac([1.0, 1j], [1.0, 1j]) == pytest.approx(1.0, abs=1e-15)


def test_mac_of_orthogonal_shapes_is_zero():
    assert mac([1.0, 0.0, 0.0], [0.0, 2.0, -1.0]) == 0.0
    assert mac([1.0, 1j], [1.0, -1j]) == pytest.approx(0.0, abs=1e-15)   # a^H b = 1 - 1 = 0


def test_mac_of_two_known_vectors_is_the_hand_value():
    # a^H b = 4, a^H a = b^H b = 5: 16 / 25 (without the square it would be 4 / 25)
    assert mac([1.0, 2.0], [2.0, 1.0]) == pytest.approx(16 / 25, rel=1e-14)
    # a^H b = 1 - i, |.|^2 = 2, norms 2 and 2: 1 / 2 (without the square sqrt(2) / 4)
    assert mac([1.0, 1j], [1.0, 1.0]) == pytest.approx(0.5, rel=1e-14)


def test_mac_of_a_zero_shape_is_zero_or_what_the_caller_says():
    assert mac([0.0, 0.0], [1.0, 2.0]) == 0.0
    assert np.isnan(mac([1.0, 2.0], [0.0, 0.0], zero=np.nan))
    assert mac([1.0, 2.0], [2.0, 1.0], zero=np.nan) == pytest.approx(16 / 25, rel=1e-14)


def test_mac_matrix_is_the_mac_of_every_pair_of_columns():
    a = np.array([[1.0, 1.0], [2.0, 1j]])          # columns (1, 2) and (1, i)
    b = np.array([[2.0, 1.0, 0.0], [1.0, 1.0, 1.0]])
    m = mac_matrix(a, b)
    assert m.shape == (2, 3)
    expected = [[16 / 25, 9 / 10, 4 / 5], [1 / 2, 1 / 2, 1 / 2]]
    np.testing.assert_allclose(m, expected, rtol=1e-14)
    np.testing.assert_allclose(mac_matrix(a[:, 0], b), [expected[0]], rtol=1e-14)  # 1-D


def test_mass_mac_weights_by_the_mass_matrix():
    M = np.diag([1.0, 3.0])
    # (a^T M b)^2 / ((a^T M a)(b^T M b)) = 1 / (1 * 4); unweighted it would be 1 / 2
    assert mass_mac(np.array([[1.0], [0.0]]), np.array([[1.0], [1.0]]), M)[0, 0] == \
        pytest.approx(0.25, rel=1e-14)
    # the mass-normalised modes of a 2-DOF chain are M-orthogonal: the identity
    K = np.array([[2.0, -1.0], [-1.0, 1.0]])
    import scipy.linalg
    _, phi = scipy.linalg.eigh(K, M)
    np.testing.assert_allclose(mass_mac(phi, phi, M), np.eye(2), atol=1e-12)


# ---------------------------------------------------------------- MPC, MPD, complexity
def test_a_real_shape_of_any_phase_is_collinear():
    psi = np.array([1.0, -0.5, 0.25, 0.8])
    for phase in (0.0, 0.7, np.pi / 2, 2.5):
        rot = psi * np.exp(1j * phase)
        assert mpc(rot) == pytest.approx(1.0, abs=1e-12)
        assert mpd_deg(rot) == pytest.approx(0.0, abs=1e-6)
        assert complexity(rot) == pytest.approx(0.0, abs=1e-12)


def test_a_circular_shape_has_no_collinearity():
    # two equal components 90 deg apart: the scatter is isotropic
    assert mpc([1.0, 1j]) == pytest.approx(0.0, abs=1e-15)
    assert mpd_deg([1.0, 1j]) == pytest.approx(45.0, rel=1e-12)
    assert complexity([1.0, 1j]) == pytest.approx(0.5, rel=1e-12)
    # and eight spread evenly around the circle
    ring = np.exp(1j * np.linspace(0, 2 * np.pi, 8, endpoint=False))
    assert mpc(ring) == pytest.approx(0.0, abs=1e-12)


def test_indicators_of_a_partly_complex_shape_are_the_hand_values():
    # psi = [1, 0.5 i]: scatter diag(1, 0.25), principal line the real axis
    psi = np.array([1.0, 0.5j])
    assert mpc(psi) == pytest.approx(((1 - 0.25) / (1 + 0.25)) ** 2, rel=1e-12)   # 0.36
    assert complexity(psi) == pytest.approx(0.25 / 1.25, rel=1e-12)                # 0.2
    assert mpd_deg(psi) == pytest.approx(90.0 * 0.5 / 1.5, rel=1e-12)   # weights 1, 0.5
    # two equal components 30 deg apart: the line bisects them, each 15 deg off it
    assert mpd_deg([1.0, np.exp(1j * np.radians(30))]) == pytest.approx(15.0, rel=1e-12)


def test_one_component_and_zero_shapes():
    assert (mpc([0.3 - 2j]), mpd_deg([0.3 - 2j]), complexity([0.3 - 2j])) == \
        pytest.approx((1.0, 0.0, 0.0), abs=1e-12)
    assert (mpc([0.0, 0.0]), mpd_deg([0.0, 0.0]), complexity([0.0, 0.0])) == (1.0, 0.0, 0.0)


# -------------------------------------------------------------------------- one home
def test_every_user_calls_the_one_home():
    from hammerlab.calibration import fit
    from hammerlab.comparison import matching
    from hammerlab.identification import (aggregate, lsfd, run_refit, stabilization, synthesis,
                                          wideband)
    from hammerlab.survey import shapes
    assert stabilization.mac is aggregate.mac is synthesis.mac is mm.mac
    assert shapes.mac_matrix is matching.mac_matrix is mm.mac_matrix
    assert matching.mass_mac is fit.mac is mm.mass_mac
    for module in (lsfd, run_refit, wideband):
        assert (module.mpc, module.mpd_deg, module.complexity) == (mm.mpc, mm.mpd_deg,
                                                                    mm.complexity)


def test_the_table_matcher_reads_the_mac_of_the_measured_shape():
    """`matching.near_macs` (the doubt's rule 2) gives the hand MACs of a measured shape
    with the model modes within the gate."""
    from hammerlab.comparison.matching import near_macs, partner_from_arrays
    shapes = np.array([[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]])   # 3 DOFs x 3
    measured = np.array([1.0, 2.0, 0.0])
    got = near_macs([100.0, 101.0, 500.0], [False, False, False], shapes, 100.5, measured,
                    np.eye(3))
    assert [n for n, _ in got] == [1, 2]                     # mode 3 is outside the gate
    np.testing.assert_allclose([m for _, m in got], [1.0, 16 / 25], rtol=1e-14)
    assert partner_from_arrays([100.0, 101.0, 500.0], [False] * 3, shapes, 100.5,
                               shape=measured[[1, 0, 2]], shape_rows=np.eye(3)) == 1
