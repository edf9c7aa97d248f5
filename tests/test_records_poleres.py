"""The exact pulse-response engine against independent references.

References: the exact solution of a state-space model driven by a half-sine, obtained by
augmenting the state with the half-sine generator (u'' = -Omega^2 u) and using the matrix
exponential (scipy.linalg.expm), which is exact up to rounding; and scipy.signal.lsim on a
fine grid.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import linalg, signal

from hammerlab.errors import HammerlabError
from hammerlab.excitation.hammer import half_sine_spectrum
from hammerlab.poleres import PoleResidue, pulse_response

# agreement with an exact reference, relative to the peak of the response
EXACT_RTOL_OF_PEAK = 1e-6
# agreement of frequency responses (pure evaluation, rounding only)
FRF_RTOL = 1e-9
# the sampled force's DFT (a trapezoid rule, f = 0 at both ends, kinks between samples:
# error ~ dt^2 A Omega) vs the continuous FT, relative to F(0), at fs = 2 MHz, T = 1 ms
SPECTRUM_RTOL_OF_DC = 1e-6


# ----------------------------------------------------------------- reference models
def sdof_state_space(m=2.0, f_n=120.0, zeta=0.02):
    """m x'' + c x' + k x = f, output acceleration x'' (has a direct term 1/m)."""
    w = 2 * np.pi * f_n
    k, c = m * w * w, 2 * zeta * m * w
    a = np.array([[0.0, 1.0], [-k / m, -c / m]])
    b = np.array([0.0, 1.0 / m])
    cc = np.array([[-k / m, -c / m]])
    d = np.array([1.0 / m])
    return a, b, cc, d


def sdof_accelerance(m=2.0, f_n=120.0, zeta=0.02) -> PoleResidue:
    w = 2 * np.pi * f_n
    p = -zeta * w + 1j * w * np.sqrt(1 - zeta ** 2)
    return PoleResidue.from_zpk([0.0, 0.0], [p, np.conj(p)], 1.0 / m)


def three_dof_matrices():
    m = np.diag([1.5, 1.0, 0.8])
    k1, k2, k3 = 4e5, 2.5e5, 1.5e5
    k = np.array([[k1 + k2, -k2, 0], [-k2, k2 + k3, -k3], [0, -k3, k3]])
    c = 1e-5 * k + 2.0 * m          # Rayleigh damping
    return m, c, k


def three_dof_state_space(input_dof=0):
    """States [x, v]; outputs the three accelerations; force at `input_dof`."""
    m, c, k = three_dof_matrices()
    mi = np.linalg.inv(m)
    n = 3
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-mi @ k, -mi @ c]])
    f = np.zeros(n)
    f[input_dof] = 1.0
    b = np.concatenate([np.zeros(n), mi @ f])
    cc = np.hstack([-mi @ k, -mi @ c])
    d = mi @ f
    return a, b, cc, d


def ellip_zpk(order=8, f_pass=900.0):
    return signal.ellip(order, 0.1, 100.0, 2 * np.pi * f_pass, analog=True, output="zpk")


def series(ss1, ss2):
    """State space of ss2 after ss1 (single input, ss1 single output)."""
    a1, b1, c1, d1 = ss1
    a2, b2, c2, d2 = ss2
    c1, d1 = np.atleast_2d(c1), np.atleast_1d(d1)
    c2, d2 = np.atleast_2d(c2), np.atleast_1d(np.asarray(d2).reshape(-1))
    b1, b2 = np.asarray(b1).reshape(-1), np.asarray(b2).reshape(-1)
    n1, n2 = a1.shape[0], a2.shape[0]
    a = np.block([[a1, np.zeros((n1, n2))], [np.outer(b2, c1[0]), a2]])
    b = np.concatenate([b1, b2 * d1[0]])
    c = np.hstack([np.outer(d2, c1[0]), c2])
    d = d2 * d1[0]
    return a, b, c, d


def exact_half_sine_response(ss, fs, n_samples, t0, amp, dur):
    """Exact sampled output of ss for one half-sine pulse, by the matrix exponential."""
    a, b, c, d = ss
    c, d = np.atleast_2d(c), np.atleast_1d(d)
    n = a.shape[0]
    om = np.pi / dur
    aug = np.zeros((n + 2, n + 2))
    aug[:n, :n] = a
    aug[:n, n] = b
    aug[n, n + 1] = 1.0
    aug[n + 1, n] = -om * om
    x0 = np.zeros(n + 2)
    x0[n + 1] = amp * om
    t = np.arange(n_samples) / fs
    y = np.zeros((c.shape[0], n_samples))
    inside = (t >= t0) & (t <= t0 + dur)
    for k in np.flatnonzero(inside):
        xa = linalg.expm(aug * (t[k] - t0)) @ x0
        y[:, k] = c @ xa[:n] + d * xa[n]
    x_end = (linalg.expm(aug * dur) @ x0)[:n]
    after = np.flatnonzero(t > t0 + dur)
    if after.size:
        k1 = after[0]
        x = linalg.expm(a * (t[k1] - t0 - dur)) @ x_end
        phi = linalg.expm(a / fs)
        for k in range(k1, n_samples):
            y[:, k] = c @ x
            x = phi @ x
    return y


def assert_close_to_peak(y, y_ref, rtol=EXACT_RTOL_OF_PEAK):
    err = np.max(np.abs(y - y_ref)) / np.max(np.abs(y_ref))
    assert err < rtol, f"max error {err:.2e} of peak > {rtol:.0e}"


# ----------------------------------------------------------------- construction
def test_from_zpk_matches_rational_function():
    z, p, k = ellip_zpk()
    g = PoleResidue.from_zpk(z, p, k)
    f = np.linspace(0, 3000, 301)
    _, h_ref = signal.freqs_zpk(z, p, k, worN=2 * np.pi * f)
    np.testing.assert_allclose(g.frequency_response(f), h_ref, rtol=FRF_RTOL,
                               atol=FRF_RTOL * np.max(np.abs(h_ref)))
    assert g.direct == pytest.approx(k)        # even order: as many zeros as poles


def test_from_state_space_matches_matrix_frf():
    a, b, c, d = three_dof_state_space()
    g = PoleResidue.from_state_space(a, b, c, d)
    assert g.channel_shape == (3,)
    m, cd, k = three_dof_matrices()
    for f in (5.0, 60.0, 130.0, 400.0):
        w = 2 * np.pi * f
        accel = -w * w * np.linalg.solve(k - w * w * m + 1j * w * cd, np.eye(3)[:, 0])
        np.testing.assert_allclose(g(1j * w), accel, rtol=FRF_RTOL)


def test_invalid_systems_are_rejected():
    with pytest.raises(ValueError):
        PoleResidue.from_zpk([0, 0, 0], [-1, -2], 1.0)            # improper
    with pytest.raises(ValueError):
        PoleResidue.from_zpk([], [-1.0, -1.0], 1.0)               # repeated pole
    with pytest.raises(ValueError):
        PoleResidue([-1.0, -2.0], [1.0], 0.0)                     # shape mismatch
    g = sdof_accelerance()
    with pytest.raises(HammerlabError):
        g.cascade(g)                                             # shared poles


# ----------------------------------------------------------------- cascade
def test_cascade_equals_product_on_imaginary_axis():
    g1 = sdof_accelerance()
    g2 = PoleResidue.from_zpk(*ellip_zpk())
    g = g1.cascade(g2)
    s = 2j * np.pi * np.linspace(0.0, 4000.0, 801)
    ref = g1(s) * g2(s)
    np.testing.assert_allclose(g(s), ref, rtol=1e-8, atol=1e-8 * np.max(np.abs(ref)))
    assert g.direct == pytest.approx(g1.direct * g2.direct)
    g_zpk = g1.cascade_zpk(*ellip_zpk())
    np.testing.assert_allclose(g_zpk(s), ref, rtol=1e-8, atol=1e-8 * np.max(np.abs(ref)))


def test_cascade_broadcasts_channels():
    g1 = PoleResidue.from_state_space(*three_dof_state_space())
    hp = PoleResidue.from_zpk([0.0], [-2 * np.pi * 0.3], 1.0)
    g = g1.cascade(hp)
    assert g.channel_shape == (3,)
    s = 2j * np.pi * np.array([0.1, 1.0, 50.0, 200.0])
    np.testing.assert_allclose(g(s), g1(s) * hp(s), rtol=1e-9)


# ----------------------------------------------------------------- pulse responses
@pytest.mark.parametrize("t0", [0.01, 0.0123456789, 1.37e-4, -3e-4])
def test_sdof_accelerance_exact(t0):
    """Sub-sample start, start on a sample, and a pulse that began before the record."""
    fs, n, amp, dur = 20_000.0, 2000, 50.0, 1e-3
    g = sdof_accelerance()
    y = pulse_response(g, fs, n, [t0], [amp], [dur])
    y_ref = exact_half_sine_response(sdof_state_space(), fs, n, t0, amp, dur)
    assert y.shape == (1, n)
    assert_close_to_peak(y, y_ref)


def test_sdof_matches_lsim_fine_grid():
    fs, n, amp, dur, t0 = 20_000.0, 2000, 50.0, 1e-3, 0.0100123
    g = sdof_accelerance()
    y = pulse_response(g, fs, n, [t0], [amp], [dur])[0]
    up = 64                                   # lsim grid: 64 steps per sample
    t_fine = np.arange(n * up) / (fs * up)
    u = np.where((t_fine >= t0) & (t_fine <= t0 + dur),
                 amp * np.sin(np.pi * (t_fine - t0) / dur), 0.0)
    a, b, c, d = sdof_state_space()
    _, y_fine, _ = signal.lsim((a, b[:, None], c, d[:, None]), u, t_fine)
    # lsim's first-order hold on a 0.8 us grid: second-order error, measured ~4e-8
    assert_close_to_peak(y, y_fine[::up])


def test_three_dof_exact():
    fs, n, amp, dur, t0 = 10_000.0, 3000, 20.0, 0.6e-3, 0.0051234
    ss = three_dof_state_space()
    g = PoleResidue.from_state_space(*ss)
    y = pulse_response(g, fs, n, [t0], [amp], [dur])
    assert y.shape == (3, 1, n)
    y_ref = exact_half_sine_response(ss, fs, n, t0, amp, dur)
    assert_close_to_peak(y[:, 0, :], y_ref)


def test_elliptic_cascade_exact():
    """SDOF accelerance through an 8th-order analog elliptic filter (direct terms in both)."""
    fs, n, amp, dur, t0 = 8192.0, 2048, 30.0, 0.4e-3, 0.0200077
    z, p, k = ellip_zpk(8, 900.0)
    g = sdof_accelerance(f_n=300.0).cascade_zpk(z, p, k)
    # reference realization: second-order sections in series (a single companion form of
    # the 10th-order product has coefficients ~ w^10 and makes expm itself inaccurate)
    ss = sdof_state_space(f_n=300.0)
    for sec in signal.zpk2sos(z, p, k):
        a, b, c, d = signal.tf2ss(sec[:3], sec[3:])
        ss = series(ss, (a, b, c, d))
    y = pulse_response(g, fs, n, [t0], [amp], [dur])
    y_ref = exact_half_sine_response(ss, fs, n, t0, amp, dur)
    assert_close_to_peak(y, y_ref)


def test_double_hits_superpose_and_zero_amplitude_is_absent():
    fs, n = 4096.0, 4096
    g = PoleResidue.from_state_space(*three_dof_state_space())
    t0 = np.array([[0.01, 0.0134], [0.02, 0.0]])
    amp = np.array([[40.0, 12.0], [25.0, 0.0]])
    dur = np.array([[1e-3, 1.1e-3], [0.8e-3, 0.0]])
    y = pulse_response(g, fs, n, t0, amp, dur)
    assert y.shape == (3, 2, n)
    y_a = pulse_response(g, fs, n, t0[:1, 0], amp[:1, 0], dur[:1, 0])
    y_b = pulse_response(g, fs, n, t0[:1, 1], amp[:1, 1], dur[:1, 1])
    np.testing.assert_allclose(y[:, 0], (y_a + y_b)[:, 0], rtol=0,
                               atol=1e-12 * np.max(np.abs(y)))
    y_c = pulse_response(g, fs, n, [0.02], [25.0], [0.8e-3])
    np.testing.assert_allclose(y[:, 1], y_c[:, 0], rtol=0, atol=1e-12 * np.max(np.abs(y)))


def test_force_spectrum_is_half_sine_spectrum():
    """direct = 1 system returns the force itself; its DFT is the closed-form spectrum."""
    fs, n, amp, dur, t0 = 2e6, 8000, 100.0, 1e-3, 2.345678e-3
    unit = PoleResidue(np.zeros(0), np.zeros(0), 1.0)
    force = pulse_response(unit, fs, n, [t0], [amp], [dur])[0]
    t = np.arange(n) / fs
    # sampled peak is within half a sample of the top: 1 - cos(pi / (2 T fs)) ~ 3e-7
    assert np.max(force) == pytest.approx(amp, rel=1e-6)
    assert np.all(force[(t < t0) | (t > t0 + dur)] == 0)
    f = np.linspace(0, 5000, 101)
    dft = (force[None, :] * np.exp(-2j * np.pi * f[:, None] * t[None, :])).sum(axis=1) / fs
    ref = half_sine_spectrum(amp, dur, f) * np.exp(-2j * np.pi * f * t0)
    np.testing.assert_allclose(dft, ref, rtol=0, atol=SPECTRUM_RTOL_OF_DC * abs(ref[0]))


def test_resonant_pulse_limit_is_continuous():
    """An undamped pole exactly at Omega = pi/T uses the limit; neighbours agree with it."""
    fs, n, dur = 20_000.0, 400, 1e-3
    om = np.pi / dur

    def osc(w):
        return PoleResidue([1j * w, -1j * w], [0.5 / (1j * w), -0.5 / (1j * w)], 0.0)

    y0 = pulse_response(osc(om), fs, n, [1e-3], [1.0], [dur])
    y1 = pulse_response(osc(om * (1 + 1e-6)), fs, n, [1e-3], [1.0], [dur])
    assert np.all(np.isfinite(y0))
    assert_close_to_peak(y0, y1, rtol=1e-4)


def test_strongly_damped_poles_do_not_overflow():
    g = PoleResidue.from_zpk([], [-1e6, -2e7], 1e13)
    with np.errstate(over="raise", invalid="raise"):
        y = pulse_response(g, 4096.0, 8192, [0.5], [1.0], [1e-3])
    assert np.all(np.isfinite(y))
    # quasi-static: y ~ G(0) f; after the pulse y decays to 0
    assert np.max(y) == pytest.approx(abs(g(0.0)), rel=1e-2)


def test_input_weights_give_the_weighted_sum_of_the_input_rows():
    """``input_weights`` (a hit off its nominal point: the nominal input row and its
    derivatives, weighted by the hit's offset) folds the weights into the residues; it
    must equal the weighted sum of the unweighted responses, the direct term and the
    samples inside the pulses included, with several pulses per hit."""
    fs, n = 4096.0, 3000
    gs = [PoleResidue.from_state_space(*three_dof_state_space(k)) for k in range(3)]
    assert all(np.array_equal(g.poles, gs[0].poles) for g in gs)
    res = np.stack([g.residues[:2] for g in gs], axis=1)          # (2 outputs, 3 inputs, n)
    direct = np.stack([g.direct[:2] for g in gs], axis=1)
    g = PoleResidue(gs[0].poles, res, direct).cascade_zpk(*ellip_zpk(order=5))
    g_direct = PoleResidue(gs[0].poles, res, direct)              # with a direct term
    assert g.channel_shape == g_direct.channel_shape == (2, 3)
    assert np.count_nonzero(g_direct.direct) == 2
    rng = np.random.default_rng(4)
    t0 = np.array([[0.01, 0.0134], [0.02, 0.0], [-2e-4, 0.03]])
    amp = np.array([[40.0, 12.0], [25.0, 0.0], [30.0, 5.0]])
    dur = np.array([[1e-3, 1.1e-3], [0.8e-3, 0.0], [0.9e-3, 1e-3]])
    w = np.column_stack([np.ones(3), rng.normal(0, 1e-3, (3, 2))])
    for sys in (g, g_direct):
        y3 = pulse_response(sys, fs, n, t0, amp, dur)                 # (2, 3, hits, n)
        want = np.einsum("ckhn,hk->chn", y3, w)
        got = pulse_response(sys, fs, n, t0, amp, dur, input_weights=w)
        assert got.shape == (2, 3, n)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * np.max(np.abs(want)))
    with pytest.raises(ValueError, match="input_weights"):
        pulse_response(g, fs, n, t0, amp, dur, input_weights=w[:, :2])
    with pytest.raises(ValueError, match="input_weights"):
        pulse_response(sdof_accelerance(), fs, n, [0.0], [1.0], [1e-3],
                       input_weights=[[1.0]])


def test_bad_pulse_inputs():
    g = sdof_accelerance()
    with pytest.raises(ValueError):
        pulse_response(g, 4096.0, 100, [0.0], [1.0], [0.0])
    with pytest.raises(ValueError):
        pulse_response(g, 4096.0, 100, [0.0, 1.0], [1.0, 2.0, 3.0], [1e-3])


# ------------------------------------------------------------------ accelerance basis
def test_accelerance_terms_of_a_single_dof_are_its_closed_form_accelerance():
    """``R b1 + conj(R) b2`` with the SDOF's pole and residue ``R = 1 / (2 i m w_d)`` is
    ``-w^2 / (k - w^2 m + i w c)``; the real-coefficient columns give the same, and the
    slopes are the derivatives in the pole."""
    from hammerlab.poleres import accelerance_columns, accelerance_terms
    m, c, k = 2.0, 30.0, 2.0e6                      # kg, N s/m, N/m
    w_n = np.sqrt(k / m)
    zeta = c / (2 * np.sqrt(k * m))
    w_d = w_n * np.sqrt(1 - zeta ** 2)
    lam = complex(-zeta * w_n, w_d)
    R = 1 / (2j * m * w_d)
    w = 2 * np.pi * np.array([0.0, 10.0, 150.0, w_n / (2 * np.pi), 400.0, 3000.0])
    want = -w ** 2 / (k - w ** 2 * m + 1j * w * c)
    b1, b2 = accelerance_terms(1j * w, [lam])
    assert b1.shape == b2.shape == (w.size, 1)
    np.testing.assert_allclose(R * b1[:, 0] + np.conj(R) * b2[:, 0], want,
                               rtol=1e-12, atol=1e-15)
    cols = accelerance_columns(1j * w, [lam])
    np.testing.assert_allclose(cols @ np.array([R.real, R.imag]), want, rtol=1e-12, atol=1e-15)
    # with a window the terms are evaluated at s = i w + 1/tau (poles shifted by -1/tau)
    tau = 0.05
    s = 1j * w + 1 / tau
    bw1, bw2 = accelerance_terms(s, [lam])
    np.testing.assert_allclose(R * bw1[:, 0] + np.conj(R) * bw2[:, 0],
                               s ** 2 / (m * s ** 2 + c * s + k), rtol=1e-12)
    # the slopes: d b1/d lambda and d b2/d conj(lambda), against a central difference
    _, _, d1, d2 = accelerance_terms(1j * w, [lam], slopes=True)
    h = 1e-3 * abs(lam.real)
    p1, p2 = accelerance_terms(1j * w, [lam + h])
    q1, q2 = accelerance_terms(1j * w, [lam - h])
    np.testing.assert_allclose(d1[:, 0], (p1 - q1)[:, 0] / (2 * h), rtol=1e-6)
    np.testing.assert_allclose(d2[:, 0], (p2 - q2)[:, 0] / (2 * h), rtol=1e-6)
