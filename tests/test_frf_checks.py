"""Driving-point and reciprocity checks against closed forms: a 2-DOF system's FRFs from
its matrices, ``H(w) = -w^2 (K - w^2 M + j w C)^-1``, and its modal residues."""

import numpy as np
import pytest

from hammerlab.frf.checks import (driving_point, one_reference_driving_points, reciprocity,
                                  survey_pairs)

M = np.diag([2.0, 1.0])                                      # kg
K = np.array([[3.0e6, -1.0e6], [-1.0e6, 1.0e6]])             # N/m
C = 1e-5 * K + 0.5 * M                                       # N s/m, proportional
F = np.arange(0.5, 600.0, 0.25)                              # Hz


def _accelerance():
    w = 2 * np.pi * F
    return np.array([-wk ** 2 * np.linalg.inv(K - wk ** 2 * M + 1j * wk * C) for wk in w])


def _modes():
    lam, phi = np.linalg.eig(np.linalg.solve(M, K))
    order = np.argsort(lam)
    lam, phi = lam[order], phi[:, order]
    m = np.diag(phi.T @ M @ phi)
    c = np.diag(phi.T @ C @ phi)
    wn = np.sqrt(lam)
    zeta = c / (2 * m * wn)
    wd = wn * np.sqrt(1 - zeta ** 2)
    # receptance residue of mode r at (i, j): phi_i phi_j / (2 j m_r w_d)
    res = phi[:, None, :] * phi[None, :, :] / (2j * m * wd)
    return wn / (2 * np.pi), res


def test_driving_point_of_a_2dof_system_passes_every_check():
    H = _accelerance()
    f_hz, res = _modes()
    for i in range(2):
        d = driving_point(F, H[:, i, i], f_hz, residues=res[i, i], dof=f"{i}")
        assert d.imag_one_sign and d.residues_one_sign and d.antiresonances_ok, d.text()
        assert all(r.imag_residue < 0 for r in d.resonances)      # phi^2 / m > 0
        assert d.phase_fraction == pytest.approx(1.0)
        # the anti-resonance of the driving point: sqrt(k_jj / m_jj) of the other DOF held
        j = 1 - i
        fa = np.sqrt(K[j, j] / M[j, j]) / (2 * np.pi)
        assert d.resonances[0].antiresonance_hz == pytest.approx(fa, abs=0.5)


def test_transfer_frf_fails_the_driving_point_checks():
    """H_12 of the 2-DOF system: its two residues have opposite signs, no anti-resonance."""
    H = _accelerance()
    f_hz, res = _modes()
    d = driving_point(F, H[:, 0, 1], f_hz, residues=res[0, 1])
    assert not d.residues_one_sign
    assert not d.imag_one_sign
    assert not d.ok


def test_reciprocal_frfs_of_a_symmetric_model_agree():
    H = _accelerance()
    f_hz, _ = _modes()
    coh = np.ones_like(F)
    r = reciprocity(F, H[:, 0, 1], H[:, 1, 0], coh, coh, f_hz)
    assert np.max(np.abs(r.difference_db)) < 1e-9
    assert not r.differs.any() and all(m.verdict == "ok" for m in r.at_modes)


def test_reciprocity_flags_a_scaled_pair_and_spares_low_coherence():
    H = _accelerance()
    coh = np.ones_like(F)
    low = np.where((F > 100) & (F < 200), 0.5, 1.0)
    r = reciprocity(F, 2 * H[:, 0, 1], H[:, 1, 0], coh, low, (50.0, 150.0))
    assert r.difference_db == pytest.approx(np.full(F.size, 20 * np.log10(2)))
    assert r.differs.sum() == np.sum(low >= 0.9)
    assert [m.verdict for m in r.at_modes] == ["differs", "low coherence"]
    assert r.spans(r.low_coherence) == [(100.25, 199.75)]


def test_survey_pairs_match_points_and_axes_with_the_hammer_sign():
    outs = ["a:-Z", "b:+X", "c:-Y", "c:+X"]
    sp = survey_pairs(outs, ["a:+Z", "c:+Y"])
    assert sp.driving == ((0, 0, -1), (2, 1, -1))
    # H(response a, force c) = output c:-Y with reference a; back: output a:-Z, reference c
    assert sp.reciprocal == ((2, 0, 0, 1, 1),)


def test_a_test_with_a_response_on_the_hammer_axis_is_checked_as_the_response_is_oriented():
    """A one-reference test: a hammer along -Z at DOF 0 ("a:-Z"), accelerometers "a:+Z"
    (the driving point, which measures -H_00 in the hammer's sign) and "b:+Z" (H_10, a
    transfer FRF). Only the first is checked, turned back to the +Z convention: it passes
    with the closed-form residues; the transfer FRF is not a driving point."""
    H = _accelerance()
    f_hz, res = _modes()
    measured = np.array([-H[:, 0, 0], H[:, 1, 0]])          # responses x lines
    coh = np.ones(measured.shape)
    [dp] = one_reference_driving_points("a:-Z", ["a:+Z", "b:+Z"], F, measured, coh,
                                        mode_hz=f_hz, residues=np.array([-res[0, 0],
                                                                         res[1, 0]]))
    assert dp.dof == "a:+Z" and dp.ok, dp.text()
    assert [r.imag_accelerance > 0 for r in dp.resonances] == [True, True]
    # per-response modes (peak picking, no residues) give the same verdict
    [pp] = one_reference_driving_points("a:-Z", ["a:+Z", "b:+Z"], F, measured, coh,
                                        peaks_hz=[f_hz, f_hz[:1]])
    assert pp.imag_one_sign and pp.residues_one_sign is None and pp.antiresonances_ok
    # unturned (the sign forgotten), the same FRF would read as failing
    assert not driving_point(F, measured[0], f_hz).imag_one_sign
    assert one_reference_driving_points("a:-Z", ["b:+Z"], F, measured[1:], coh[1:],
                                        mode_hz=f_hz) == ()
