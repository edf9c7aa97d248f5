"""Wide-band modal identification: pLSCF, stabilization, selection, ML
refinement, LSFD, run aggregation, against closed-form and independently simulated truths.

Truths:

* a lumped 6-DOF model with designed modes (mass-normalised, proportional damping, one
  close pair spaced at 0.083 of its half-power bandwidth), excited by two uncorrelated
  periodic-random forces, 2 % white noise on all eight time signals, multi-input
  ``H1 = Gyf Gff^-1`` over 40 records (`mimo_test`);
* a two-mode structure at half its half-power bandwidth put through the whole virtual
  impact test (hammer, sensor, DAQ, noise, windows, 4 runs of 20 hits; `close_pair_test`);
* the virtual test of the stage (`run_test`) against the model's own modes with the
  sensor's mass.
"""

from __future__ import annotations

import functools
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from hammerlab.frf.windows import apply_exponential_damping
from hammerlab.identification import (Identification, combine_refined_runs, combine_runs,
                                      h1_variance, identify, identify_test, mpc, plscf,
                                      refine_run)
from hammerlab.identification.lsfd import complexity, lsfd, mpd_deg, synthesize
from hammerlab.identification.polymax import modal_to_pole, pole_to_modal
from hammerlab.identification.polymax import reduced_normal_matrices
from hammerlab.identification.refine import fit_problem, levenberg_marquardt, refine_poles
from hammerlab.identification.selection import select_poles, two_means_split
from hammerlab.identification.stabilization import (DAMPING, FREQUENCY, NEW, VECTOR,
                                                    classify, mac)
from hammerlab.identification.variance import fit_line_step, window_noise_correlation

sys.path.insert(0, str(Path(__file__).parent))

# physical tolerances, named once
MIMO_FREQ_REL = 1e-3          # 0.1 %
MIMO_DAMP_REL = 0.02          # 2 %
MIMO_MAC = 0.995
PAIR_FREQ_HZ = 0.3            # single reference close pair
PAIR_DAMP_REL = 0.05
STAGE_FREQ_HZ = 0.2           # default stage
STAGE_DAMP_REL = 0.03
CAL_FREQ_HZ = 0.5             # calibrated stage
CAL_DAMP_REL = 0.05
EXACT_REL = 1e-6              # noise-free, model-exact data
SCATTER_REL = 0.15            # two Monte-Carlo standard deviations of the same draws agree
RUN_SIGMAS = 5.0              # a run's estimate lies within this many of its std of the pool
PREDICT_FACTOR = 1.5          # an ML standard deviation against a simulated scatter


# --------------------------------------------------------------------- synthetic truths
MIMO_FREQ_HZ = np.array([40.0, 95.0, 150.0, 150.25, 230.0, 310.0])
MIMO_ZETA = np.array([0.02, 0.015, 0.01, 0.01, 0.012, 0.015])
MIMO_REFS = (0, 3)


def mimo_model(seed: int = 7):
    """Mass-normalised shapes (6 x 6) of a lumped model with masses 1..3.5 kg: ``Phi =
    M^-1/2 Q`` with Q orthogonal, so ``Phi^T M Phi = I``; stiffness and damping follow
    from the designed frequencies and damping ratios (proportional damping)."""
    rng = np.random.default_rng(seed)
    m = np.linspace(1.0, 3.5, 6)
    Q, _ = np.linalg.qr(rng.standard_normal((6, 6)))
    # the close pair: each mode mostly at one reference, so two references separate it
    Q[:, 2] = np.array([1.0, 0.3, 0.2, 0.05, 0.1, -0.2])
    Q[:, 3] = np.array([0.05, -0.2, 0.1, 1.0, 0.3, 0.2])
    Q, _ = np.linalg.qr(Q[:, [2, 3, 0, 1, 4, 5]])
    Q = Q[:, [2, 3, 0, 1, 4, 5]]
    return Q / np.sqrt(m)[:, None]


def mimo_accelerance(phi, frequency_hz):
    """Accelerance (6, 6, lines), (m/s^2)/N, of the proportionally damped model."""
    w = 2 * np.pi * np.asarray(frequency_hz)
    wr = 2 * np.pi * MIMO_FREQ_HZ
    den = wr[None, :] ** 2 - w[:, None] ** 2 + 2j * MIMO_ZETA[None, :] * wr[None, :] * w[:, None]
    return np.einsum("ir,jr,fr->ijf", phi, phi, -(w ** 2)[:, None] / den)


def mimo_test(n_records: int = 40, noise: float = 0.02, seed: int = 11,
              refs: tuple = MIMO_REFS):
    """Two-input periodic-random test of the 6-DOF model with ``noise`` x rms white noise
    on every time signal; multi-input ``H1 = Gyf Gff^-1`` and its variance
    ``Gnn Gff^-1_ii / (n - 2)`` (regression error of each output). Lines 20..400 Hz."""
    rng = np.random.default_rng(seed)
    phi = mimo_model()
    fs, n = 1024.0, 8192                     # df = 0.125 Hz
    f = np.fft.rfftfreq(n, 1 / fs)
    ni = len(refs)
    A = mimo_accelerance(phi, f)[:, list(refs), :]               # (6, ni, lines)
    band = (f >= 20.0) & (f <= 400.0)
    Gff = np.zeros((f.size, ni, ni), complex)
    Gyf = np.zeros((f.size, 6, ni), complex)
    Gyy = np.zeros((f.size, 6), float)
    for _ in range(n_records):
        F = np.zeros((ni, f.size), complex)
        F[:, 1:-1] = (rng.standard_normal((ni, f.size - 2))
                      + 1j * rng.standard_normal((ni, f.size - 2)))
        Y = np.einsum("oif,if->of", A, F)
        x = np.fft.irfft(F, n)
        y = np.fft.irfft(Y, n)
        x = x + noise * x.std(axis=1, keepdims=True) * rng.standard_normal(x.shape)
        y = y + noise * y.std(axis=1, keepdims=True) * rng.standard_normal(y.shape)
        Fm, Ym = np.fft.rfft(x), np.fft.rfft(y)
        Gff += np.einsum("if,jf->fij", Fm, Fm.conj())
        Gyf += np.einsum("of,jf->foj", Ym, Fm.conj())
        Gyy += np.abs(Ym.T) ** 2
    Ginv = np.linalg.inv(Gff[band])
    H = np.einsum("foj,fji->foi", Gyf[band], Ginv)                 # (lines, 6, 2)
    # residual (noise) spectrum of each output after the two inputs, and its regression
    # variance on each coefficient
    Gnn = Gyy[band] - np.einsum("foi,foi->fo", H, Gyf[band].conj()).real
    var = (np.maximum(Gnn, 0.0)[:, :, None] * np.einsum("fii->fi", Ginv).real[:, None, :]
           / (n_records - ni))
    return f[band], np.moveaxis(H, 0, 2), np.moveaxis(var, 0, 2), phi


@pytest.fixture(scope="module")
def mimo():
    f, H, var, phi = mimo_test()
    return f, H, var, phi, identify(f, H, variance=var, band_hz=(25.0, 380.0), max_order=30)


def _pair_modes(idf, freq_hz):
    k = [int(np.argmin(np.abs(idf.frequency_hz - fr))) for fr in freq_hz]
    return np.array(k)


# --------------------------------------------------------------------- pLSCF
def test_plscf_recovers_the_poles_of_an_exact_mimo_accelerance():
    phi = mimo_model()
    f = np.arange(20.0, 400.0, 0.25)
    H = mimo_accelerance(phi, f)[:, list(MIMO_REFS), :]
    est = plscf(f, H, max_order=12)
    fn, zeta = est.frequency_hz[est.order == 12], est.damping_ratio[est.order == 12]
    for fr, zr in zip(MIMO_FREQ_HZ, MIMO_ZETA):
        k = int(np.argmin(np.abs(fn - fr)))
        assert abs(fn[k] / fr - 1) < 1e-4 and abs(zeta[k] / zr - 1) < 1e-3


def test_reduced_matrices_of_lower_orders_equal_a_direct_build():
    """The leading-block reduction (one Cholesky at the top order) against the normal
    equations built and reduced from scratch at a lower order."""
    rng = np.random.default_rng(3)
    f = np.linspace(30.0, 300.0, 200)
    H = rng.standard_normal((3, 2, 200)) + 1j * rng.standard_normal((3, 2, 200))
    W = 0.5 + rng.random((3, 200))
    M, dt = reduced_normal_matrices(f, H, W, max_order=8)
    q = 5
    # direct: Jacobian blocks X_o, Y_o of order q, then T - S^T R^-1 S summed over outputs
    scale = np.sqrt(np.sum(W ** 2 * np.sum(np.abs(H) ** 2, axis=1)) / (3 * 2 * 200))
    Om = np.exp(1j * np.outer(2 * np.pi * f * dt, np.arange(q + 1)))
    direct = np.zeros(((q + 1) * 2, (q + 1) * 2))
    for o in range(3):
        X = (W[o] / scale)[:, None] * Om
        Y = -(X[:, :, None] * H[o].T[:, None, :]).reshape(200, -1)
        R, S, T = (X.conj().T @ X).real, (X.conj().T @ Y).real, (Y.conj().T @ Y).real
        direct += T - S.T @ np.linalg.solve(R, S)
    n = (q + 1) * 2
    assert np.allclose(M[q][:n, :n], direct, rtol=1e-9, atol=1e-9 * np.abs(direct).max())


# --------------------------------------------------------------------- variance, window
def test_h1_variance_matches_the_scatter_of_simulated_estimates():
    """H1 of a unit FRF with output noise: the spread of 400 independent 20-average
    estimates against (1 - g2)/(n g2) |H|^2 from their own coherence."""
    rng = np.random.default_rng(5)
    n_avg, lines, trials = 20, 64, 400
    shape = (trials, n_avg, lines)
    F = rng.standard_normal(shape) + 1j * rng.standard_normal(shape)
    N = 0.3 * (rng.standard_normal(F.shape) + 1j * rng.standard_normal(F.shape))
    Y = F + N
    Gff = np.mean(np.abs(F) ** 2, axis=1)
    Gyy = np.mean(np.abs(Y) ** 2, axis=1)
    Gfy = np.mean(np.conj(F) * Y, axis=1)
    H1 = Gfy / Gff
    coh = np.abs(Gfy) ** 2 / (Gff * Gyy)
    predicted = np.mean(h1_variance(H1, coh, n_avg))
    observed = np.mean(np.abs(H1 - 1.0) ** 2)
    assert abs(predicted / observed - 1) < 0.15


def test_window_noise_correlation_is_the_sum_of_the_line_correlations():
    """The correlation of the lines of windowed white noise, computed from the sampled
    window, summed over +-40 lines (a feature's width; the closed form counts all lines,
    the far ones and the sampling add < 8 %)."""
    T, tau, fs = 2.0, 0.5, 512.0
    t = np.arange(int(T * fs)) / fs
    w2 = np.exp(-2 * t / tau)
    rho = [np.sum(w2 * np.exp(-2j * np.pi * d * t / T)) / np.sum(w2) for d in range(-40, 41)]
    c = window_noise_correlation(T, tau)
    assert abs(c - 4.0) < 0.01
    assert abs(np.sum(rho).real / c - 1) < 0.08
    assert abs(abs(rho[41]) - 1 / abs(1 + 1j * np.pi * tau / T)) < 0.01     # lag one
    assert window_noise_correlation(T, None) == 1.0


def _windowed_noise(rng, n_draws, lines_k, T=2.0, tau=0.5, fs=1024.0):
    """Lines ``lines_k`` (integers, multiples of 1/T) of white noise recorded over T and
    multiplied by exp(-t/tau), scaled to unit variance per line: the noise an exponentially
    windowed FRF carries, correlated between lines as the window makes it."""
    t = np.arange(int(T * fs)) / fs
    w = np.exp(-t / tau)
    X = np.fft.rfft(w * rng.standard_normal((n_draws, t.size)), axis=1)[:, lines_k]
    return X / np.sqrt(np.sum(w ** 2))


def test_every_second_windowed_line_carries_the_information_of_all():
    """`fit_line_step`: with T = 2 s and tau = 0.5 s (c = 4) a maximum-likelihood fit on
    every second line scatters as much as one on every line, over 40 draws of noise put
    through the window itself; the ML standard deviation times sqrt(c) of the lines used
    predicts that scatter within PREDICT_FACTOR (measured: 0.74 of it; c sums the lines'
    correlation over all lags)."""
    assert fit_line_step(2.0, 0.5) == 2 and fit_line_step(2.0, None) == 1
    rng = np.random.default_rng(4)
    T, tau = 2.0, 0.5
    f = np.arange(150.0, 250.0, 1 / T)
    lam = modal_to_pole(200.0, 0.01)
    H0 = synthesize(f, lam, np.array([[[2e-3j]]]), exp_window_tau_s=tau)
    sd = 0.05 * np.abs(H0).max()
    noise = _windowed_noise(rng, 40, np.round(f * T).astype(int), T, tau)
    est = {1: [], 2: []}
    pred = {}
    for q in est:
        for e in noise:
            H = H0 + sd * e[None, None, :]
            ref = refine_poles(fit_problem(f[::q], H[..., ::q], np.full((1, 1, f[::q].size),
                               sd ** 2), exp_window_tau_s=tau), np.array([lam]))
            est[q].append(pole_to_modal(ref.pole_rad_s)[0][0])
            pred.setdefault(q, []).append(ref.frequency_hz_std[0]
                                          * np.sqrt(window_noise_correlation(T / q, tau)))
    s1, s2 = np.std(est[1], ddof=1), np.std(est[2], ddof=1)
    assert abs(s2 / s1 - 1) < SCATTER_REL, (s1, s2)
    for q, s in ((1, s1), (2, s2)):
        assert 1 / PREDICT_FACTOR < np.mean(pred[q]) / s < PREDICT_FACTOR, (q, pred[q], s)


def test_identification_removes_the_exponential_window_damping():
    """An exact two-mode accelerance seen through a 0.5 s window: the identified damping is
    the structure's, not the windowed one."""
    f = np.arange(0.5, 600.0, 0.5)
    fr, zr, tau = np.array([150.0, 410.0]), np.array([0.004, 0.01]), 0.5
    lam = modal_to_pole(fr, zr)
    R = np.array([1e-3j, -2e-3j])
    H = synthesize(f, lam, R[None, None, :], exp_window_tau_s=tau)
    idf = identify(f, H, band_hz=(50.0, 550.0), max_order=20, exp_window_tau_s=tau)
    _, z_windowed = apply_exponential_damping(fr, zr, tau)
    k = _pair_modes(idf, fr)
    assert np.all(np.abs(idf.frequency_hz[k] / fr - 1) < EXACT_REL * 10)
    assert np.all(np.abs(idf.damping_ratio[k] / zr - 1) < 1e-4)
    assert np.all(z_windowed / zr - 1 > 0.05)              # what the window would add


# --------------------------------------------------------------------- stabilization
def test_stability_classes_follow_the_testlab_criteria():
    lam = modal_to_pole([100.0, 100.05, 100.0, 100.0, 100.0], [0.01, 0.01, 0.0104, 0.01, 0.01])
    part = np.array([[1, 0], [1, 0], [1, 0], [1, 0], [0.7, 0.7]], complex)
    order = np.array([1, 2, 3, 4, 5])
    code = classify(order, lam, part).code
    # order 2: f within 1 %, damping equal, vector equal -> all; order 3: damping +4 % ->
    # still within 5 %; order 4: same; order 5: vector MAC 0.5 -> damping class only
    assert code[0] == NEW
    assert code[1] == VECTOR and code[2] == VECTOR and code[3] == VECTOR
    assert code[4] == DAMPING
    far = classify(np.array([1, 2]), modal_to_pole([100.0, 103.0], [0.01, 0.01]),
                   np.ones((2, 1))).code
    assert far[1] == NEW
    dz = classify(np.array([1, 2]), modal_to_pole([100.0, 100.0], [0.01, 0.02]),
                  np.ones((2, 1))).code
    assert dz[1] == FREQUENCY


def test_two_means_split_separates_two_groups():
    x = np.concatenate([np.full(10, -4.0), np.full(5, -1.0)])
    assert -4.0 < two_means_split(x) < -1.0


def test_selection_keeps_recurring_poles_and_drops_scattered_ones():
    rng = np.random.default_rng(1)
    orders, lams = [], []
    for q in range(1, 31):
        true = modal_to_pole([120.0, 300.0], [0.01, 0.02]) * (1 + 1e-5 * rng.standard_normal(2))
        junk = modal_to_pole(rng.uniform(50, 400, 3), rng.uniform(0.005, 0.3, 3))
        lams += list(true) + list(junk)
        orders += [q] * 5
    sel = select_poles(np.array(orders), np.array(lams), np.ones((len(lams), 1)),
                       band_hz=(40.0, 450.0))
    fn, zeta = pole_to_modal(sel.pole_rad_s)
    assert fn.size == 2
    assert np.allclose(fn, [120.0, 300.0], rtol=1e-4) and np.allclose(zeta, [0.01, 0.02], rtol=1e-3)


# --------------------------------------------------------------------- ML and LSFD
def test_ml_refinement_removes_the_lscf_damping_bias_at_high_noise():
    """One mode at 200 Hz, 2 % damping, 20 % relative noise per line: over 30 noise draws
    the pLSCF damping is biased, the maximum-likelihood one is not (within its scatter)."""
    rng = np.random.default_rng(2)
    f = np.arange(100.0, 300.0, 0.5)
    lam = modal_to_pole(200.0, 0.02)
    H0 = synthesize(f, lam, np.array([[[5e-4j]]]))
    z_ls, z_ml = [], []
    for _ in range(30):
        sd = 0.2 * np.abs(H0)
        e = rng.standard_normal(H0.shape) + 1j * rng.standard_normal(H0.shape)
        H = H0 + sd / np.sqrt(2) * e
        est = plscf(f, H, 1 / sd[0], max_order=2, min_order=2)
        k = int(np.argmin(np.abs(est.frequency_hz - 200.0)))
        z_ls.append(est.damping_ratio[k])
        ref = refine_poles(fit_problem(f, H, sd ** 2), est.pole_rad_s[k:k + 1])
        z_ml.append(pole_to_modal(ref.pole_rad_s)[1][0])
    z_ls, z_ml = np.array(z_ls), np.array(z_ml)
    sem = z_ml.std(ddof=1) / np.sqrt(z_ml.size)
    assert abs(z_ml.mean() - 0.02) < 3 * sem
    assert abs(z_ls.mean() - 0.02) > abs(z_ml.mean() - 0.02)


def test_lsfd_recovers_residues_and_residual_terms_exactly():
    f = np.arange(20.0, 500.0, 0.5)
    lam = modal_to_pole([100.0, 260.0], [0.01, 0.03])
    R = np.array([[[1e-3 + 2e-4j, -4e-4j]], [[-5e-4j, 8e-4 + 1e-4j]]])     # (2, 1, 2)
    LR = np.array([[0.3], [-0.1]])
    UR = np.array([[2e-7], [1e-7]])
    H = synthesize(f, lam, R, LR, UR)
    out = lsfd(f, H, lam)
    assert np.allclose(out.residues, R, rtol=1e-7, atol=1e-12)
    assert np.allclose(out.lower_residual, LR, rtol=1e-7)
    assert np.allclose(out.upper_residual, UR, rtol=1e-6)
    # rank-one factor: residue = shape x participation
    for r in range(2):
        assert np.allclose(np.outer(out.shapes[:, r], out.participation[r]), R[:, :, r], atol=1e-12)


def test_lsfd_with_a_duplicate_background_pole_still_fits_exactly():
    """Two background poles on one feature make the LSFD basis rank-deficient (the normal
    equations' Cholesky cannot be trusted): the pivoted-QR fallback still returns the
    modes' exact residues and a model equal to the data."""
    f = np.arange(20.0, 500.0, 0.5)
    lam = modal_to_pole([100.0, 260.0], [0.01, 0.03])
    bg = modal_to_pole([400.0, 400.0], [0.05, 0.05])             # a duplicate pair
    R = np.array([[[1e-3 + 2e-4j, -4e-4j]]])
    Rb = np.array([[[3e-4j, 0.0]]])
    H = synthesize(f, np.concatenate([lam, bg]), np.concatenate([R, Rb], axis=2))
    out = lsfd(f, H, lam, background_poles_rad_s=bg)
    assert np.allclose(out.residues, R, rtol=1e-7, atol=1e-12)
    model = synthesize(f, np.concatenate([lam, bg]),
                       np.concatenate([out.residues, out.background_residues], axis=2),
                       out.lower_residual, out.upper_residual)
    assert np.allclose(model, H, rtol=1e-7, atol=1e-9 * np.abs(H).max())


def test_levenberg_marquardt_holds_a_parameter_at_its_bound():
    """A quadratic whose unconstrained minimum lies outside the box in x0: the iteration
    ends on the bound for x0 and at the minimum for x1, in a few evaluations."""
    calls = []

    def cost(x):
        calls.append(1)
        return float((x[0] + 1.0) ** 2 + 10.0 * (x[1] - 2.0) ** 2)

    def normal(x):
        J = np.diag([1.0, np.sqrt(10.0)])
        r = np.array([x[0] + 1.0, np.sqrt(10.0) * (x[1] - 2.0)])
        return J.T @ J, J.T @ r

    x, ok = levenberg_marquardt(cost, normal, np.array([3.0, -5.0]), np.array([0.0, -10.0]),
                                np.array([10.0, 10.0]), max_iter=30, atol=1e-12)
    assert ok and abs(x[0]) < 1e-12 and abs(x[1] - 2.0) < 1e-6
    assert len(calls) < 15


def _exact_two_mode_test():
    f = np.arange(40.0, 600.0, 0.5)
    fr, zr, tau = np.array([150.0, 410.0]), np.array([0.01, 0.02]), 0.5
    lam = modal_to_pole(fr, zr)
    R = np.array([[[1e-3j, -2e-3j]]])
    H = synthesize(f, lam, R, exp_window_tau_s=tau)
    V = (1e-3 * np.abs(H)) ** 2
    return f, H, V, fr, zr, lam, R, tau


def test_a_run_is_re_estimated_from_its_own_data():
    """`refine_run` from a reference whose poles are 0.5 % and 20 % off recovers an exact
    FRF's poles and residues (the estimate is the run's, not the reference's); noise on
    the run moves its estimate, by less than RUN_SIGMAS of its standard deviation."""
    f, H, V, fr, zr, lam, R, tau = _exact_two_mode_test()
    ref = identify(f, H, variance=V, band_hz=(50.0, 550.0), max_order=20,
                   exp_window_tau_s=tau)
    k = _pair_modes(ref, fr)
    assert np.all(np.abs(ref.frequency_hz[k] / fr - 1) < 10 * EXACT_REL)
    off = modal_to_pole(ref.frequency_hz * 1.005, ref.damping_ratio * 1.2)
    run = refine_run(replace(ref, modal_pole_rad_s=off), f, H, variance=V)
    assert list(run.reference_mode) == list(range(ref.n_modes))
    kr = _pair_modes(run, fr)
    assert np.all(np.abs(run.frequency_hz[kr] / fr - 1) < 10 * EXACT_REL)
    assert np.all(np.abs(run.damping_ratio[kr] / zr - 1) < 1e-4)
    assert np.allclose(run.residues[0, 0, kr], R[0, 0], rtol=1e-4)
    assert run.pole_order.size == 0                       # the diagram is the reference's
    rng = np.random.default_rng(12)
    sd = 0.02 * np.abs(H).max()
    noisy = H + sd * (rng.standard_normal(H.shape) + 1j * rng.standard_normal(H.shape))
    moved = refine_run(ref, f, noisy, variance=np.full(H.shape, 2 * sd ** 2))
    km = _pair_modes(moved, fr)
    d = np.abs(moved.frequency_hz[km] - ref.frequency_hz[k])
    assert np.all(d > 0) and np.all(d < RUN_SIGMAS * moved.frequency_hz_std[km]), d


def test_combine_refined_runs_groups_by_the_reference_mode(mimo):
    """Runs that lost a mode: each mode's statistics are over the runs that kept it, and a
    mode kept by fewer than half of them is not reported."""
    idf = mimo[-1]
    n = idf.n_modes
    keep = [np.arange(n), np.arange(1, n), np.arange(1, n), np.arange(2, n)]
    runs = [replace(idf, frequency_hz=idf.frequency_hz[k] * (1 + 1e-3 * i),
                    frequency_hz_std=idf.frequency_hz_std[k],
                    damping_ratio=idf.damping_ratio[k], mpc=idf.mpc[k],
                    shapes=idf.shapes[:, k], reference_mode=k) for i, k in enumerate(keep)]
    stats = combine_refined_runs(runs)
    assert len(stats) == n - 1                             # mode 0: one run of four
    assert stats[0].n_runs == 3 and stats[0].runs == (0, 1, 2)
    assert all(s.n_runs == 4 for s in stats[1:])
    assert np.isclose(stats[1].frequency_hz, idf.frequency_hz[2] * (1 + 1.5e-3))
    with pytest.raises(ValueError):
        combine_refined_runs([idf])                        # not re-estimated: no reference


def test_shape_indicators_of_real_and_complex_shapes():
    real = np.array([1.0, -0.5, 0.25, 0.8]) * np.exp(0.7j)        # rotated real shape
    assert mpc(real) > 1 - 1e-12 and mpd_deg(real) < 1e-6 and complexity(real) < 1e-12
    circle = np.exp(1j * np.linspace(0, 2 * np.pi, 8, endpoint=False))
    assert mpc(circle) < 1e-12
    assert abs(complexity(circle) - 0.5) < 1e-12
    assert abs(mpd_deg(circle) - np.degrees(np.mean(np.abs(np.arcsin(np.sin(
        np.linspace(0, 2 * np.pi, 8, endpoint=False) - 0.0)))))) < 25.0


# ---------------------------------------------------------- accuracy, item 1
def test_mimo_frequencies_damping_shapes_and_participation(mimo):
    f, H, var, phi, idf = mimo
    assert isinstance(idf, Identification)
    k = _pair_modes(idf, MIMO_FREQ_HZ)
    assert len(set(k)) == MIMO_FREQ_HZ.size, f"modes merged: {idf.frequency_hz}"
    assert np.all(np.abs(idf.frequency_hz[k] / MIMO_FREQ_HZ - 1) <= MIMO_FREQ_REL)
    assert np.all(np.abs(idf.damping_ratio[k] / MIMO_ZETA - 1) <= MIMO_DAMP_REL)
    shape_mac = mac(idf.shapes[:, k].T, phi.T)
    part_mac = mac(idf.participation[k], phi[list(MIMO_REFS)].T)
    assert np.all(shape_mac >= MIMO_MAC), shape_mac
    assert np.all(part_mac >= MIMO_MAC), part_mac


def test_mimo_close_pair_is_separated_with_two_references(mimo):
    f, H, var, phi, idf = mimo
    bw = 2 * MIMO_ZETA[2] * MIMO_FREQ_HZ[2]
    assert (MIMO_FREQ_HZ[3] - MIMO_FREQ_HZ[2]) / bw < 0.1
    k = _pair_modes(idf, MIMO_FREQ_HZ[2:4])
    assert k[0] != k[1]
    lines = (f >= 25.0) & (f <= 380.0)
    assert idf.indicator_kind == "cmif" and idf.mode_indicator.shape == (2, lines.sum())


@pytest.mark.parametrize("refs", [(0, 2, 3), tuple(range(6))])
def test_many_references_identify_the_mimo_model(refs):
    """Three and six references (a roving-hammer survey's square FRF matrix): the Schur
    complement of the ML refinement all but cancels some columns; the fit must still
    converge to the same modes, not stop with a singular factorisation."""
    f, H, var, phi = mimo_test(n_records=24, refs=refs)
    idf = identify(f, H, variance=var, band_hz=(25.0, 380.0), max_order=30)
    k = _pair_modes(idf, MIMO_FREQ_HZ)
    assert len(set(k)) == MIMO_FREQ_HZ.size, f"modes merged: {idf.frequency_hz}"
    assert np.all(np.abs(idf.frequency_hz[k] / MIMO_FREQ_HZ - 1) <= MIMO_FREQ_REL)
    assert np.all(np.abs(idf.damping_ratio[k] / MIMO_ZETA - 1) <= MIMO_DAMP_REL)
    assert np.all(mac(idf.participation[k], phi[list(refs)].T) >= MIMO_MAC)


@pytest.mark.parametrize("refs", [MIMO_REFS, tuple(range(6))])
def test_unit_weights_on_exact_data_find_every_mode(refs):
    """No variance, no coherence: the noise level the model selection prices need comes
    from the residual. Exact FRFs must give all six modes, the close pair too, to 1e-4."""
    phi = mimo_model()
    f = np.arange(20.0, 400.0, 0.125)
    H = mimo_accelerance(phi, f)[:, list(refs), :]
    idf = identify(f, H, band_hz=(25.0, 380.0), max_order=30)
    assert idf.settings.weighting == "unit"
    assert idf.frequency_hz.size == MIMO_FREQ_HZ.size, idf.frequency_hz
    assert np.all(np.abs(idf.frequency_hz / MIMO_FREQ_HZ - 1) <= 1e-4)
    assert np.all(np.abs(idf.damping_ratio / MIMO_ZETA - 1) <= 1e-2)


def test_unit_weights_on_noisy_data_match_the_weighted_fit(mimo):
    f, H, var, phi, weighted = mimo
    idf = identify(f, H, band_hz=(25.0, 380.0), max_order=30)
    k = _pair_modes(idf, MIMO_FREQ_HZ)
    assert len(set(k)) == MIMO_FREQ_HZ.size, f"modes merged: {idf.frequency_hz}"
    assert np.all(np.abs(idf.frequency_hz[k] / MIMO_FREQ_HZ - 1) <= MIMO_FREQ_REL)
    assert np.all(np.abs(idf.damping_ratio[k] / MIMO_ZETA - 1) <= MIMO_DAMP_REL)


def test_identification_is_read_only(mimo):
    idf = mimo[-1]
    with pytest.raises(ValueError):
        idf.frequency_hz[0] = 1.0
    with pytest.raises(AttributeError):
        idf.frequency_hz = np.zeros(3)


# ---------------------------------------------------------- accuracy, item 2
PAIR_HZ = np.array([400.0, 404.0])         # 4 Hz apart: half of the 8 Hz half-power band
PAIR_ZETA = np.array([0.01, 0.01])
# modal constants, 1/kg: peaks of 0.5 and 0.3 (m/s^2)/N, the stage's levels
PAIR_CONSTANT = np.array([0.010, 0.006])


def close_pair_test(seed: int = 2016, noise_factor: float = 1.0):
    """The virtual impact test (test3's hammer, sensor, DAQ, noise x ``noise_factor``,
    windows, 4 runs of 20 hits) on a structure of two modes at half their half-power
    bandwidth."""
    from hammerlab.poleres import PoleResidue
    from hammerlab.sensors import daq as daqmod
    from hammerlab.sensors.accelerometer import sensor_transfer
    from hammerlab.virtual_test.chain import build_chain, run_test
    from hammerlab.virtual_test.config import load_test
    spec = load_test("test3", {"seed": seed, "noise": {
        "force": f"{0.01 * noise_factor:g} N", "response": f"{0.003 * noise_factor:g} m/s^2"}})
    chain = build_chain(spec)
    poles, res = [], []
    for fr, zr, A in zip(PAIR_HZ, PAIR_ZETA, PAIR_CONSTANT):
        w = 2 * np.pi * fr
        l1 = complex(-zr * w, w * np.sqrt(1 - zr * zr))
        for la, lb in ((l1, np.conj(l1)), (np.conj(l1), l1)):
            poles.append(la)
            res.append(-A * (2 * zr * w * la + w * w) / (la - lb))
    R = np.zeros((1, 3, len(poles)), complex)
    R[0, 0] = res
    D = np.zeros((1, 3))
    D[0, 0] = PAIR_CONSTANT.sum()
    struct = PoleResidue(np.array(poles), R, D)
    sys_ = struct.cascade(sensor_transfer(chain.sensor, chain.amplifier)).cascade(
        daqmod.antialias_filter(chain.daq))
    result = run_test(spec, chain=replace(chain, response_sys=sys_))
    return spec, result


@pytest.fixture(scope="module")
def close_pair():
    return close_pair_test()


def test_single_reference_close_pair_at_half_bandwidth_is_separated(close_pair):
    spec, result = close_pair
    p = spec.processing
    ids = [identify(r.frf.frequency_hz, r.frf.H1, coherence=r.frf.coherence,
                    n_averages=r.frf.n_averages, band_hz=(300.0, 500.0), max_order=30,
                    exp_window_tau_s=p.exponential_tau_s) for r in result.runs]
    modes = combine_runs(ids)
    fm = np.array([m.frequency_hz for m in modes])
    zm = np.array([m.damping_ratio for m in modes])
    k = [int(np.argmin(np.abs(fm - fr))) for fr in PAIR_HZ]
    assert k[0] != k[1], f"pair merged: {fm}"
    assert np.all(np.abs(fm[k] - PAIR_HZ) <= PAIR_FREQ_HZ), fm[k]
    assert np.all(np.abs(zm[k] / PAIR_ZETA - 1) <= PAIR_DAMP_REL), zm[k]


def test_identify_test_gives_every_run_its_own_estimate_of_the_pooled_model(close_pair):
    """The chain's path: the pooled FRF's model, each run re-estimated from its own hits.
    The pair is separated within the issue's tolerance; every run finds both modes, each
    run's estimate differs from the pooled one (its noise moved it) and lies within
    RUN_SIGMAS of its standard deviation; the test's mode is the mean over the runs."""
    spec, result = close_pair
    p = spec.processing
    ti = identify_test([r.frf for r in result.runs], result.average, band_hz=(300.0, 500.0),
                       exp_window_tau_s=p.exponential_tau_s, max_order=30)
    fm = np.array([m.frequency_hz for m in ti.modes])
    zm = np.array([m.damping_ratio for m in ti.modes])
    k = [int(np.argmin(np.abs(fm - fr))) for fr in PAIR_HZ]
    assert k[0] != k[1], f"pair merged: {fm}"
    assert np.all(np.abs(fm[k] - PAIR_HZ) <= PAIR_FREQ_HZ), fm[k]
    assert np.all(np.abs(zm[k] / PAIR_ZETA - 1) <= PAIR_DAMP_REL), zm[k]
    pooled = ti.diagram
    for j in k:
        m = ti.modes[j]
        assert m.n_runs == len(result.runs)
        r0 = ti.runs[m.runs[0]].reference_mode[m.mode_index[0]]
        f_runs = [ti.runs[r].frequency_hz[i] for r, i in zip(m.runs, m.mode_index)]
        s_runs = [ti.runs[r].frequency_hz_std[i] for r, i in zip(m.runs, m.mode_index)]
        d = np.abs(np.array(f_runs) - pooled.frequency_hz[r0])
        assert np.all(d > 0) and np.all(d < RUN_SIGMAS * np.array(s_runs)), (d, s_runs)
        assert np.isclose(m.frequency_hz, np.mean(f_runs))
        assert np.isclose(m.frequency_hz_std, np.std(f_runs, ddof=1))


# --------------------------------------------------------------------- runs
def test_combine_runs_pairs_by_frequency_and_averages(mimo):
    idf = mimo[-1]
    stats = combine_runs([idf, idf, idf])
    assert len(stats) == idf.n_modes
    assert all(s.n_runs == 3 for s in stats)
    assert np.allclose([s.frequency_hz for s in stats], idf.frequency_hz)
    assert np.allclose([s.frequency_hz_std for s in stats], 0.0)
    # a mode found in one run of three is not repeatable
    assert len(combine_runs([idf])) == idf.n_modes
    assert combine_runs([]) == []


# --------------------------------------------------------------------- the stage
def _visible_modes(chain, spec, res):
    from test_stage_recovery import exact_frf
    from hammerlab.identification.peaks import pick_peaks
    p = spec.processing
    f = res.frequency_hz
    G = exact_frf(chain, f, p.exponential_tau_s)
    m = res.modes
    elastic = np.flatnonzero(~m.rigid)
    seen = set()
    for pk in pick_peaks(f, G[0], None, f_min_hz=p.f_min_hz, f_max_hz=p.f_max_hz,
                         prominence_db=p.prominence_db, min_coherence=0.0,
                         exp_window_tau_s=p.exponential_tau_s):
        seen.add(int(elastic[np.argmin(np.abs(m.frequency_hz[elastic] - pk.frequency_hz))]))
    return sorted(seen)


@functools.lru_cache(maxsize=None)
def _stage_test(name, stage):
    """(spec, chain, result) of a virtual test of the stage (``stage`` a config name or
    None for the default), run once per session."""
    from hammerlab.virtual_test.chain import build_chain, run_test
    from hammerlab.virtual_test.config import load_test
    root = Path(__file__).resolve().parents[1]
    spec = load_test(name, {"stage": str(root / "configs" / stage)} if stage else None)
    chain = build_chain(spec)
    return spec, chain, run_test(spec, chain=chain)


@pytest.mark.parametrize("name,stage,named_hz,freq_tol,damp_tol", [
    # the servo extension: the case these tolerances were set on (its heavily damped
    # low modes are met within their reported std with the sub-bands)
    ("test3", "stage.servo.yaml", (), STAGE_FREQ_HZ, STAGE_DAMP_REL),
    ("test7", "stage.calibrated.yaml", (), CAL_FREQ_HZ, CAL_DAMP_REL),
])
def test_stage_visible_modes_are_identified(name, stage, named_hz, freq_tol, damp_tol):
    spec, chain, res = _stage_test(name, stage)
    p = spec.processing
    modes = identify_test([r.frf for r in res.runs], res.average,
                          band_hz=(p.f_min_hz, p.f_max_hz),
                          exp_window_tau_s=p.exponential_tau_s, max_order=60).modes
    fm = np.array([mo.frequency_hz for mo in modes])
    zm = np.array([mo.damping_ratio for mo in modes])
    m = res.modes
    want = set(_visible_modes(chain, spec, res))
    elastic = np.flatnonzero(~m.rigid)
    for hz in named_hz:
        want.add(int(elastic[np.argmin(np.abs(m.frequency_hz[elastic] - hz))]))
    fs = np.array([mo.frequency_hz_std for mo in modes])
    zs = np.array([mo.damping_ratio_std for mo in modes])
    for j in sorted(want):
        # within the tolerance, or within the 3 standard deviations the test reports for
        # the mode (a poorly determined mode of a heavily damped cluster says so)
        k = int(np.argmin(np.abs(fm - m.frequency_hz[j])))
        assert abs(fm[k] - m.frequency_hz[j]) <= max(freq_tol, 3 * fs[k]), \
            (m.frequency_hz[j], fm[k], fs[k])
        assert abs(zm[k] - m.damping_ratio[j]) <= max(damp_tol * m.damping_ratio[j],
                                                      3 * zs[k]), (m.damping_ratio[j], zm[k])


# --------------------------------------------------------------------- plot, inputs
def test_stabilization_diagram_is_drawn(mimo, tmp_path):
    from hammerlab.export.stabilization_plot import plot_stabilization
    out = plot_stabilization(mimo[-1], tmp_path / "stabilization.png")
    assert out.stat().st_size > 20_000
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_combine_runs_gives_the_scatter_of_perturbed_runs(mimo):
    """Three runs whose frequencies differ by known offsets: the pairing keeps one group
    per mode and the standard deviation is the offsets' one."""
    idf = mimo[-1]
    offsets = np.array([-0.002, 0.0, 0.002])            # relative, within the 0.5 % gate
    runs = [replace(idf, frequency_hz=idf.frequency_hz * (1 + d)) for d in offsets]
    stats = combine_runs(runs)
    assert len(stats) == idf.n_modes
    expect = idf.frequency_hz * np.std(offsets, ddof=1)
    assert np.allclose([s.frequency_hz_std for s in stats], expect, rtol=1e-9)


def test_bad_inputs_are_value_errors():
    f = np.arange(10.0, 100.0, 0.5)
    H = np.ones((1, 1, f.size), complex)
    with pytest.raises(ValueError):
        identify(f[:-1], H)
    with pytest.raises(ValueError):
        identify(f, H, band_hz=(200.0, 300.0))
    with pytest.raises(ValueError):
        identify(f, H, coherence=np.ones(H.shape))          # no n_averages
    with pytest.raises(ValueError):
        h1_variance(H, np.ones(H.shape), 0)
    with pytest.raises(ValueError):
        plscf(f, H, max_order=0)


def test_one_response_over_a_wide_band_with_a_short_lowest_sub_band():
    """One response, 20-1100 Hz on lines to 1140 Hz: the guard band and the sub-bands leave
    the lowest sub-band 40 lines, fewer than the sub-band's order 40 needs; the identification
    caps the order by the lines (it raised ValueError) and finds the modes."""
    from hammerlab.identification import identify
    f = np.arange(0.0, 1140.5, 0.5)
    w = 2 * np.pi * f
    H = np.zeros(f.size, complex)
    for fn, z, a in ((31.0, 0.01, 1.0), (240.0, 0.015, -0.7), (705.0, 0.01, 0.5)):
        wr = 2 * np.pi * fn
        H += -(w ** 2) * a / (wr ** 2 - w ** 2 + 2j * z * wr * w)
    rng = np.random.default_rng(4)
    sig = 1e-4 * np.sqrt(np.mean(np.abs(H) ** 2))
    H = H + sig * (rng.normal(size=f.size) + 1j * rng.normal(size=f.size)) / np.sqrt(2)
    d = identify(f, H[None, :], variance=np.full((1, f.size), sig ** 2), band_hz=(20.0, 1100.0),
                 max_order=60)
    for fn in (31.0, 240.0, 705.0):
        assert np.min(np.abs(d.frequency_hz - fn)) < 0.05
