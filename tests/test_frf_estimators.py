"""H1/H2/coherence against closed-form answers: SDOF and 3-DOF chain, noise bias theory.

The time records are exact: the response of a modal (proportionally damped) system to a
Gaussian force pulse has a closed form (the exponentially modified Gaussian, with a complex
decay rate). A Gaussian pulse is used rather than a half-sine because its spectrum is
negligible above Nyquist: a sampled half-sine (1/f^2 spectral tail) aliases, and by Poisson's
summation formula the DFT ratio Y/F then differs from the analytic H by far more than 1 %
at low frequency where the accelerance is small. The records are 2 s long, so every mode
has decayed by > e^-25 at the end: no leakage, and H1 = Y/F reproduces H to round-off.
"""

import numpy as np
import pytest
from scipy.linalg import eigh
from scipy.special import erfc, erfcx

from hammerlab.frf.estimators import (FRFEstimate, h1_h2, limit_bandwidth, lms_bandwidth_hz,
                                      spectra)
from hammerlab.frf.windows import exponential_window

# ---- physical tolerances, named once -------------------------------------------------
MAG_TOL = 0.01            # 1 % FRF magnitude in the noise-free round trip
PHASE_TOL_DEG = 1.0       # 1 degree FRF phase in the noise-free round trip
COHERENCE_MIN = 0.99      # lines where the comparison is meaningful
UNBIASED_TOL = 0.02       # median ratio estimate/true of an unbiased estimator, 200 averages
RANDOM_TOL = 0.03         # worst line of an unbiased estimator where SNR > 100
THEORY_TOL = 0.10         # median ratio of a biased estimate to the bias theory
ROUND_OFF = 1e-12

FS_HZ = 4096.0
N_SAMPLES = 8192          # 2 s, df = 0.5 Hz
PULSE_AMP_N = 100.0
PULSE_SIGMA_S = 0.3e-3    # Gaussian pulse: spectrum down to 1 % at 1600 Hz
PULSE_T0_S = 0.01
N_HITS = 200


# ---- closed-form lumped models -------------------------------------------------------
def chain_modes(masses_kg, springs_n_per_m, zetas):
    """Grounded spring-mass chain: natural frequencies (rad/s), mass-normalised modes."""
    m = np.asarray(masses_kg, float)
    k = np.asarray(springs_n_per_m, float)
    K = np.zeros((m.size, m.size))
    for i in range(m.size):
        K[i, i] += k[i]
        if i + 1 < m.size:
            K[i, i] += k[i + 1]
            K[i, i + 1] -= k[i + 1]
            K[i + 1, i] -= k[i + 1]
    w2, phi = eigh(K, np.diag(m))
    return np.sqrt(w2), phi, np.asarray(zetas, float)


def accelerance(frequency_hz, wn, phi, zeta, drive, pole_shift_per_s=0.0):
    """A_jd(w) = sum_r phi_jr phi_dr s^2 / (s^2 + 2 zeta_r wn_r s + wn_r^2), s = i w.

    With ``pole_shift_per_s = a`` the modal (non-impulsive) part is evaluated at s + a: the
    FRF of records multiplied by exp(-a t) (the direct term 1 of s^2/(...) is an impulse
    at t = 0, which the window leaves alone).
    """
    s = 2j * np.pi * np.asarray(frequency_hz)[np.newaxis, :]
    sa = s + pole_shift_per_s
    A = 0.0
    for r in range(wn.size):
        c, k = 2 * zeta[r] * wn[r], wn[r] ** 2
        modal = 1.0 - (c * sa + k) / (sa ** 2 + c * sa + k)
        A = A + np.outer(phi[:, r] * phi[drive, r], np.ones(s.shape[1])) * modal
    return A


def _gauss_decay_convolution(lam, tt, s):
    """int_{-inf}^{tt} exp(lam (tt - u)) exp(-u^2 / (2 s^2)) du, complex lam, overflow-safe."""
    z = -(lam * s ** 2 + tt) / (s * np.sqrt(2.0))
    out = np.empty(tt.shape, complex)
    pos = z.real >= 0
    out[pos] = erfcx(z[pos]) * np.exp(-tt[pos] ** 2 / (2 * s ** 2))
    out[~pos] = erfc(z[~pos]) * np.exp(lam * tt[~pos] + lam ** 2 * s ** 2 / 2)
    return s * np.sqrt(np.pi / 2) * out


def gaussian_pulse_test(wn, phi, zeta, drive, n=N_SAMPLES, fs=FS_HZ):
    """Exact sampled force (N) and accelerations (m/s^2, (dofs, n)) of one Gaussian hit."""
    t = np.arange(n) / fs
    tt = t - PULSE_T0_S
    force = PULSE_AMP_N * np.exp(-tt ** 2 / (2 * PULSE_SIGMA_S ** 2))
    acc = np.zeros((phi.shape[0], n))
    for r in range(wn.size):
        sigma, wd = zeta[r] * wn[r], wn[r] * np.sqrt(1 - zeta[r] ** 2)
        lam = -sigma + 1j * wd
        conv = _gauss_decay_convolution(lam, tt, PULSE_SIGMA_S)
        gain = phi[drive, r] * PULSE_AMP_N / wd
        q = gain * np.imag(conv)                     # modal displacement
        qd = gain * np.imag(lam * conv)              # modal velocity (h(0) = 0)
        qdd = phi[drive, r] * force - 2 * sigma * qd - wn[r] ** 2 * q
        acc += np.outer(phi[:, r], qdd)
    return force, acc


SDOF = chain_modes([1.0], [(2 * np.pi * 100.0) ** 2], [0.02])           # 100 Hz, zeta 2 %
CHAIN3 = chain_modes([1.0, 1.0, 1.0], [4e6, 4e6, 4e6], [0.02, 0.02, 0.02])  # 142/397/574 Hz


def _band(frequency_hz):
    """Lines compared: DC and Nyquist excluded, up to the Testlab bandwidth fs/2.56."""
    return (frequency_hz > 0) & (frequency_hz <= lms_bandwidth_hz(FS_HZ))


def _assert_frf_close(H_est, H_true, coherence, band):
    mask = band[np.newaxis, :] & (coherence > COHERENCE_MIN)
    assert mask.sum() > 0.9 * band.sum() * H_true.shape[0]
    ratio = H_est[mask] / H_true[mask]
    assert np.max(np.abs(np.abs(ratio) - 1)) < MAG_TOL
    assert np.max(np.abs(np.degrees(np.angle(ratio)))) < PHASE_TOL_DEG


# ---- (a) round trip ------------------------------------------------------------------
@pytest.mark.parametrize("model", [SDOF, CHAIN3], ids=["sdof", "chain3"])
def test_round_trip_matches_analytic_accelerance(model):
    wn, phi, zeta = model
    force, acc = gaussian_pulse_test(wn, phi, zeta, drive=0)
    est = h1_h2(force, acc, FS_HZ)
    H = accelerance(est.frequency_hz, wn, phi, zeta, drive=0)
    band = _band(est.frequency_hz)
    _assert_frf_close(est.H1, H, est.coherence, band)
    _assert_frf_close(est.H2, H, est.coherence, band)


def test_round_trip_sdof_has_half_power_bandwidth():
    """|H1| of the SDOF peaks at fn/sqrt(1-2 zeta^2) (accelerance) with the 2 zeta fn band."""
    wn, phi, zeta = SDOF
    force, acc = gaussian_pulse_test(wn, phi, zeta, drive=0)
    est = h1_h2(force, acc, FS_HZ)
    mag = np.abs(est.H1[0])
    k = int(np.argmax(mag))
    fn = wn[0] / (2 * np.pi)
    assert abs(est.frequency_hz[k] - fn / np.sqrt(1 - 2 * zeta[0] ** 2)) <= est.df_hz
    above = est.frequency_hz[mag >= mag[k] / np.sqrt(2)]
    assert above.max() - above.min() == pytest.approx(2 * zeta[0] * fn, abs=2 * est.df_hz)


def test_exponential_window_on_both_channels_shifts_the_poles():
    """exp(-t/tau) on force and response: H1 is the FRF with every pole moved by -1/tau."""
    wn, phi, zeta = SDOF
    force, acc = gaussian_pulse_test(wn, phi, zeta, drive=0)
    tau = 0.5
    w = exponential_window(N_SAMPLES, FS_HZ, tau)
    est = h1_h2(force, acc, FS_HZ, window_force=w, window_response=w)
    H_shifted = accelerance(est.frequency_hz, wn, phi, zeta, 0, pole_shift_per_s=1 / tau)
    _assert_frf_close(est.H1, H_shifted, est.coherence, _band(est.frequency_hz))


def test_single_hit_coherence_is_one():
    wn, phi, zeta = CHAIN3
    force, acc = gaussian_pulse_test(wn, phi, zeta, drive=0)
    noisy = acc + np.random.default_rng(3).standard_normal(acc.shape)
    for response in (acc, noisy):
        est = h1_h2(force, response, FS_HZ)
        assert est.n_averages == 1
        np.testing.assert_allclose(est.coherence, 1.0, atol=ROUND_OFF)
        np.testing.assert_allclose(est.H1, est.H2, rtol=1e-9)


# ---- (b) noise bias ------------------------------------------------------------------
@pytest.fixture(scope="module")
def chain_hits():
    wn, phi, zeta = CHAIN3
    force, acc = gaussian_pulse_test(wn, phi, zeta, drive=0)
    clean = h1_h2(force, acc, FS_HZ, bandwidth_hz=lms_bandwidth_hz(FS_HZ))
    H = accelerance(clean.frequency_hz, wn, phi, zeta, drive=0)
    return force, acc, clean, H


def _white_noise_density(std, fs=FS_HZ):
    """One-sided density of white noise of standard deviation ``std`` per sample: 2 std^2/fs."""
    return 2 * std ** 2 / fs


def test_output_noise_h1_unbiased_h2_biased_high(chain_hits):
    force, acc, clean, H = chain_hits
    noise_std = 0.2  # m/s^2
    rng = np.random.default_rng(20160101)
    response = acc[np.newaxis] + noise_std * rng.standard_normal((N_HITS,) + acc.shape)
    est = h1_h2(np.broadcast_to(force, (N_HITS, N_SAMPLES)), response, FS_HZ,
                bandwidth_hz=lms_bandwidth_hz(FS_HZ))
    assert est.n_averages == N_HITS
    line = slice(1, None)  # DC excluded (H = 0 there)
    snr = np.abs(H[:, line]) ** 2 * clean.Gff[line] / _white_noise_density(noise_std)
    r1, r2 = (np.abs(est.H1[:, line]) / np.abs(H[:, line]),
              np.abs(est.H2[:, line]) / np.abs(H[:, line]))
    frequency_hz = clean.frequency_hz[line]
    coherence = est.coherence[:, line]

    high = snr > 100
    peaks = np.zeros_like(high)
    for c in range(3):  # lines of the three resonances in every channel
        for fn in CHAIN3[0] / (2 * np.pi):
            peaks[c, np.argmin(np.abs(frequency_hz - fn))] = True
    assert np.all(high[peaks])
    assert np.max(np.abs(r1[high] - 1)) < RANDOM_TOL
    assert np.max(np.abs(r1[peaks] - 1)) < UNBIASED_TOL
    moderate = (snr > 10) & (snr <= 100)  # away from the peaks, still unbiased
    assert abs(np.median(r1[moderate]) - 1) < UNBIASED_TOL / 2

    low = snr < 1  # anti-resonances and the top of the band
    assert low.sum() > 100
    assert np.median(r2[low]) > 2.0
    # theory: E[Gyy] = |H|^2 Gff + Gnn, so |H2|/|H| = 1 + 1/SNR, as long as the averaged
    # cross spectrum is itself well estimated (N_HITS * SNR >> 1)
    biased = (snr > 0.1) & (snr < 1)
    assert biased.sum() > 100
    assert abs(np.median(r2[biased] / (1 + 1 / snr[biased])) - 1) < THEORY_TOL
    assert abs(np.median(r1[low]) - 1) < np.median(r2[low]) - 1  # H1 far less biased
    # coherence: gamma^2 = SNR / (1 + SNR); drops where the noise dominates
    gamma_theory = snr / (1 + snr)
    assert np.min(coherence[peaks]) > COHERENCE_MIN
    assert np.median(coherence[low]) < 0.5
    assert abs(np.median(coherence[moderate] / gamma_theory[moderate]) - 1) < UNBIASED_TOL


def test_input_noise_h1_biased_low_h2_unbiased(chain_hits):
    force, acc, clean, H = chain_hits
    noise_std = 0.3  # N
    rng = np.random.default_rng(7)
    forces = force[np.newaxis] + noise_std * rng.standard_normal((N_HITS, N_SAMPLES))
    est = h1_h2(forces, np.broadcast_to(acc, (N_HITS,) + acc.shape), FS_HZ,
                bandwidth_hz=lms_bandwidth_hz(FS_HZ))
    line = slice(1, None)  # DC excluded (H = 0 there)
    snr_force = clean.Gff[line] / _white_noise_density(noise_std)
    r1, r2 = (np.abs(est.H1[:, line]) / np.abs(H[:, line]),
              np.abs(est.H2[:, line]) / np.abs(H[:, line]))
    low = snr_force < 10   # top of the band, where the pulse spectrum has fallen
    assert low.sum() > 100
    assert np.median(r1[:, low]) < 0.9
    # theory: H1 = H Gff / (Gff + Gmm) = H / (1 + 1/SNR_force)
    theory = 1 / (1 + 1 / snr_force[low])
    assert abs(np.median(r1[:, low] / theory) - 1) < UNBIASED_TOL
    assert abs(np.median(r2[:, low]) - 1) < UNBIASED_TOL
    assert abs(np.median(r2) - 1) < UNBIASED_TOL


# ---- shapes, scaling, bandwidth ------------------------------------------------------
def test_spectra_shapes_and_fourier_scaling():
    n, fs = 1024, 1024.0
    rng = np.random.default_rng(0)
    force = rng.standard_normal((4, n))
    response = rng.standard_normal((4, 2, n))
    f, F, Y = spectra(force, response, None, None, fs)
    assert f.shape == (n // 2 + 1,) and f[0] == 0 and f[-1] == fs / 2
    assert F.shape == (4, n // 2 + 1) and Y.shape == (4, 2, n // 2 + 1)
    # a unit-area pulse (one sample of height fs) has the transform 1 N s at every line
    impulse = np.zeros(n)
    impulse[0] = fs
    _, F1, _ = spectra(impulse, impulse, None, None, fs)
    np.testing.assert_allclose(F1, 1.0, atol=ROUND_OFF)
    # one hit, one channel given as 1-D arrays
    est = h1_h2(impulse, 2 * impulse, fs)
    assert est.H1.shape == (1, n // 2 + 1)
    np.testing.assert_allclose(est.H1, 2.0, rtol=ROUND_OFF)
    # Gff of the unit pulse: 2/T (1 at DC and Nyquist), N^2/Hz
    T = n / fs
    np.testing.assert_allclose(est.Gff[1:-1], 2 / T, rtol=ROUND_OFF)
    assert est.Gff[0] == pytest.approx(1 / T) and est.Gff[-1] == pytest.approx(1 / T)


def test_lms_bandwidth_lines():
    """fs = 4096 Hz, 8192 samples: df = 0.5 Hz, bandwidth 1600 Hz, 3200 lines + DC."""
    n = 8192
    force = np.zeros(n)
    force[10] = 1.0
    est = h1_h2(force, force, 4096.0, bandwidth_hz=lms_bandwidth_hz(4096.0))
    assert lms_bandwidth_hz(4096.0) == 1600.0
    assert est.df_hz == 0.5
    assert est.frequency_hz.size == 3201 and est.frequency_hz[-1] == 1600.0
    full = h1_h2(force, force, 4096.0)
    assert limit_bandwidth(full, 1600.0).frequency_hz.size == 3201


def test_estimate_is_read_only():
    force = np.zeros(64)
    force[0] = 1.0
    est = h1_h2(force, force, 64.0)
    assert isinstance(est, FRFEstimate)
    with pytest.raises(ValueError):
        est.H1[0, 0] = 0.0
    with pytest.raises(AttributeError):
        est.n_averages = 3


@pytest.mark.parametrize("force_shape,response_shape", [
    ((3, 64), (2, 1, 64)), ((3, 64), (3, 1, 32)), ((2, 2, 64), (2, 2, 64))])
def test_mismatched_records_raise(force_shape, response_shape):
    with pytest.raises(ValueError):
        h1_h2(np.ones(force_shape), np.ones(response_shape), 64.0)


def test_blocked_averaging_equals_the_mean_over_all_records(chain_hits, monkeypatch):
    """h1_h2 sums the spectra SPECTRA_BLOCK_HITS records at a time; with blocks of 7 over
    50 noisy hits (a partial last block) the spectral densities are the plain means of
    every hit's |F|^2, |Y|^2 and F* Y, computed here from `spectra` directly."""
    import hammerlab.frf.estimators as est_mod
    force, acc, _, _ = chain_hits
    rng = np.random.default_rng(7)
    n = 50
    gain = 1 + 0.1 * rng.standard_normal(n)                  # each hit's own force level
    f = force[np.newaxis] * gain[:, None]
    y = acc[np.newaxis] * gain[:, None, None] + 0.05 * rng.standard_normal((n,) + acc.shape)
    monkeypatch.setattr(est_mod, "SPECTRA_BLOCK_HITS", 7)
    est = h1_h2(f, y, FS_HZ)
    freq, F, Y = spectra(f, y, None, None, FS_HZ)
    k = np.full(freq.size, 2.0)
    k[0] = k[-1] = 1.0
    scale = k * FS_HZ / f.shape[1]
    Gff = scale * np.mean(np.abs(F) ** 2, axis=0)
    Gfy = scale * np.mean(np.conj(F)[:, None, :] * Y, axis=0)
    assert est.n_averages == n
    assert np.allclose(est.Gff, Gff, rtol=1e-12, atol=0)
    assert np.allclose(est.Gfy, Gfy, rtol=1e-10, atol=1e-12 * np.abs(Gfy).max())
    assert np.allclose(est.H1, Gfy / Gff, rtol=1e-10, equal_nan=True)


def test_force_amplitude_of_an_impulse_is_flat_at_dt_times_its_windowed_height():
    """A one-sample impulse of ``a`` N at sample k has ``dt |rfft|`` equal to ``dt a w_k``
    on every line (its transform is ``a w_k exp(-i 2 pi f k dt)``); the axis is rfftfreq's,
    and the amplitude is the modulus of `spectra`'s F."""
    from hammerlab.frf.estimators import force_amplitude, spectra
    fs, n, k, a = 1000.0, 64, 5, 3.0
    x = np.zeros((2, n))
    x[0, k], x[1, k + 1] = a, 2 * a
    w = np.linspace(1.0, 0.5, n)
    f, amp = force_amplitude(x, w, fs)
    np.testing.assert_array_equal(f, np.arange(n // 2 + 1) * fs / n)
    np.testing.assert_allclose(amp[0], a * w[k] / fs, rtol=1e-12)
    np.testing.assert_allclose(amp[1], 2 * a * w[k + 1] / fs, rtol=1e-12)
    _, F, _ = spectra(x, np.zeros((2, n)), w, None, fs)
    np.testing.assert_allclose(amp, np.abs(F), rtol=1e-12)
    f1, amp1 = force_amplitude(x[0], None, fs)        # one record, rectangular window
    np.testing.assert_allclose(amp1, a / fs, rtol=1e-12)
    with pytest.raises(ValueError):
        force_amplitude(x, w[:-1], fs)
