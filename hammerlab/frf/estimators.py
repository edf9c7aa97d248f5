"""FRF estimation from impact-test records: spectra, H1, H2 and coherence.

With the force spectrum ``F`` and response spectrum ``Y`` of each hit, averaged linearly
over the hits (Bendat & Piersol, *Random Data*, 4th ed., 2010, sec. 9.1-9.2; Ewins,
*Modal Testing*, 2nd ed., 2000, sec. 3.9):

* ``Gff = <|F|^2>``, ``Gyy = <|Y|^2>``, ``Gfy = <conj(F) Y>``, ``Gyf = conj(Gfy)``;
* ``H1 = Gfy / Gff``   (unbiased by noise on the response, biased low by noise on the force);
* ``H2 = Gyy / Gyf``   (unbiased by noise on the force, biased high by noise on the response);
* ``coherence = |Gfy|^2 / (Gff Gyy)``, 1 for one average by construction, ``H1 = coh H2``.

Scaling (stated once, used everywhere here):

* a record ``x_k`` sampled at ``fs`` and multiplied by its window ``w_k`` has the spectrum
  ``X(f_j) = dt * rfft(w x)_j`` (``dt = 1/fs``), the rectangle-rule approximation of the
  continuous Fourier transform ``int x(t) exp(-i 2 pi f t) dt``: N s for a force,
  (m/s^2) s for an acceleration. ``Y / F`` is therefore the FRF itself;
* the one-sided auto/cross spectral densities are ``G_xy = (2/T) <conj(X) Y>`` with
  ``T = n dt`` the record length, the factor 2 dropped at DC and (n even) Nyquist:
  N^2/Hz for ``Gff``, (m/s^2)^2/Hz for ``Gyy``, N (m/s^2)/Hz for ``Gfy``. No window-power
  correction is applied: impact windows are transient windows, and H1, H2 and coherence do
  not depend on a common scale.

The frequency axis has ``n//2 + 1`` lines from 0 to ``fs/2``, ``df = fs/n``. Simcenter
Testlab keeps the lines up to the bandwidth ``fs / 2.56`` (`lms_bandwidth_hz`): 4096 Hz and
8192 samples give df = 0.5 Hz, bandwidth 1600 Hz, 3200 lines plus DC.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..arrays import readonly as _readonly
from ..errors import invalid
from ..sensors.daq import SAMPLE_RATE_PER_BANDWIDTH

__all__ = [
    "FRFEstimate",
    "spectra",
    "force_amplitude",
    "h1_h2",
    "estimate_from_spectra",
    "pool",
    "lms_bandwidth_hz",
    "limit_bandwidth",
    "FORCE_DROP_DB",
    "usable_force",
]

#: the force autospectrum this far below its first lines ends the usable band, dB
FORCE_DROP_DB = 20.0
#: records transformed at a time by `h1_h2` (bounded work arrays: 64 records of 8192
#: samples are about 20 MB of spectra per channel)
SPECTRA_BLOCK_HITS = 64


@dataclass(frozen=True)
class FRFEstimate:
    """Averaged spectra and FRF estimates of one impact test (read-only arrays).

    Attributes
    ----------
    frequency_hz:
        Spectral lines, Hz, shape (lines,).
    H1, H2:
        FRF estimates, response unit per N (e.g. (m/s^2)/N), complex, (channels, lines).
    coherence:
        Ordinary coherence, 0..1, (channels, lines).
    Gff:
        One-sided force auto spectral density, N^2/Hz, (lines,).
    Gyy:
        One-sided response auto spectral densities, (response unit)^2/Hz, (channels, lines).
    Gfy:
        One-sided cross spectral densities ``<conj(F) Y>``, N (response unit)/Hz, complex,
        (channels, lines).
    n_averages:
        Number of hits averaged.
    """

    frequency_hz: np.ndarray
    H1: np.ndarray
    H2: np.ndarray
    coherence: np.ndarray
    Gff: np.ndarray
    Gyy: np.ndarray
    Gfy: np.ndarray
    n_averages: int

    def __post_init__(self):
        for name in ("frequency_hz", "H1", "H2", "coherence", "Gff", "Gyy", "Gfy"):
            object.__setattr__(self, name, _readonly(getattr(self, name)))

    @property
    def df_hz(self) -> float:
        """Line spacing, Hz."""
        return float(self.frequency_hz[1] - self.frequency_hz[0])

    @property
    def n_channels(self) -> int:
        return int(self.H1.shape[0])


def _as_records(force, response):
    """Bring force to (hits, n) and response to (hits, channels, n)."""
    force = np.asarray(force, dtype=float)
    response = np.asarray(response, dtype=float)
    if force.ndim == 1:  # a single hit: response is (n,) or (channels, n)
        force = force[np.newaxis]
        response = response[np.newaxis]
    if force.ndim != 2:
        raise invalid(f"force must be (hits, n) or (n,), got shape {force.shape}")
    if response.ndim == 2:
        response = response[:, np.newaxis, :]
    if response.ndim != 3:
        raise invalid("response must be (hits, channels, n), (hits, n) or, for one hit, "
                         f"(channels, n) or (n,); got shape {response.shape}")
    if response.shape[0] != force.shape[0] or response.shape[-1] != force.shape[-1]:
        raise invalid(f"force {force.shape} and response {response.shape} do not have "
                         "the same number of hits and samples")
    if force.shape[-1] < 2:
        raise invalid(f"records need at least 2 samples, got {force.shape[-1]}")
    return force, response


def _window(window, n: int, what: str) -> np.ndarray:
    if window is None:
        return np.ones(n)
    window = np.asarray(window, dtype=float)
    if window.shape[-1] != n:
        raise invalid(f"{what} has {window.shape[-1]} samples, records have {n=}")
    return window


def spectra(force, response, window_force, window_response, fs: float):
    """One-sided Fourier spectra of windowed force and response records.

    Parameters
    ----------
    force:
        Force records, N, shape (hits, n) (or (n,) for one hit).
    response:
        Response records (e.g. m/s^2), shape (hits, channels, n) or (hits, n) (for one
        hit also (channels, n) or (n,)).
    window_force, window_response:
        Windows of length n (``window_response`` may be (channels, n)); None means
        rectangular.
    fs:
        Sampling frequency, Hz.

    Returns
    -------
    frequency_hz : (lines,) array, ``lines = n//2 + 1``, 0 .. fs/2, ``df = fs/n``.
    F : (hits, lines) complex, N s (``dt * rfft``, see the module docstring).
    Y : (hits, channels, lines) complex, (response unit) s.
    """
    if not np.isfinite(fs) or fs <= 0:
        raise invalid(f"sampling frequency {fs=} Hz must be > 0")
    force, response = _as_records(force, response)
    n = force.shape[-1]
    wf = _window(window_force, n, "window_force")
    wy = _window(window_response, n, "window_response")
    dt = 1.0 / fs
    F = dt * np.fft.rfft(force * wf, axis=-1)
    Y = dt * np.fft.rfft(response * wy, axis=-1)
    return np.fft.rfftfreq(n, dt), F, Y


def force_amplitude(force, window_force, fs: float):
    """The amplitude spectrum of each windowed force record: ``dt |rfft(w x)|``.

    ``force`` is N, shape (hits, n) (or (n,)); ``window_force`` of length n (None:
    rectangular); ``fs`` in Hz. Returns ``(frequency_hz, |F|)``: the ``n//2 + 1`` lines
    of `spectra` (Hz) and ``|F|`` in N s, shape (hits, lines) (or (lines,)), the modulus
    of `spectra`'s ``F`` (scaled after the modulus is taken).
    """
    if not np.isfinite(fs) or fs <= 0:
        raise invalid(f"sampling frequency {fs=} Hz must be > 0")
    force = np.asarray(force, float)
    n = force.shape[-1]
    dt = 1.0 / fs
    amplitude = dt * np.abs(np.fft.rfft(force * _window(window_force, n, "window_force"),
                                        axis=-1))
    return np.fft.rfftfreq(n, dt), amplitude


def _one_sided_factor(n: int) -> np.ndarray:
    """2 on every line except DC and, for even n, Nyquist."""
    k = np.full(n // 2 + 1, 2.0)
    k[0] = 1.0
    if n % 2 == 0:
        k[-1] = 1.0
    return k


def _safe_divide(num, den):
    out = np.full(np.broadcast(num, den).shape, np.nan, dtype=np.result_type(num, den))
    np.divide(num, den, out=out, where=(den != 0))
    return out


def lms_bandwidth_hz(fs: float) -> float:
    """Testlab analysis bandwidth ``fs / 2.56``, Hz."""
    if not np.isfinite(fs) or fs <= 0:
        raise invalid(f"sampling frequency {fs=} Hz must be > 0")
    return fs / SAMPLE_RATE_PER_BANDWIDTH


def limit_bandwidth(estimate: FRFEstimate, bandwidth_hz: float) -> FRFEstimate:
    """Keep the lines ``0 <= f <= bandwidth_hz`` of an estimate (a new object).

    A line exactly at the bandwidth is kept (1600 Hz at df = 0.5 Hz: 3200 lines + DC).
    """
    if not np.isfinite(bandwidth_hz) or bandwidth_hz <= 0:
        raise invalid(f"{bandwidth_hz=} Hz must be > 0")
    f = estimate.frequency_hz
    keep = f <= bandwidth_hz * (1.0 + 1e-12)
    return FRFEstimate(
        frequency_hz=f[keep], H1=estimate.H1[:, keep], H2=estimate.H2[:, keep],
        coherence=estimate.coherence[:, keep], Gff=estimate.Gff[keep],
        Gyy=estimate.Gyy[:, keep], Gfy=estimate.Gfy[:, keep],
        n_averages=estimate.n_averages)


def h1_h2(force, response, fs: float, window_force=None, window_response=None,
          bandwidth_hz: float | None = None, use=None) -> FRFEstimate:
    """H1, H2 and coherence from the hits of an impact test, linearly averaged.

    Parameters
    ----------
    force, response, window_force, window_response, fs:
        As for `spectra` (N, response unit, Hz).
    bandwidth_hz:
        If given, keep only the lines up to it (see `limit_bandwidth`, `lms_bandwidth_hz`).
    use:
        The records to average (a boolean mask or indices over the hits, e.g. a run's
        accepted hits); default all. Taken a block at a time, so the records of a long run
        are never copied whole.

    Returns
    -------
    FRFEstimate
        With ``H1 = Gfy/Gff``, ``H2 = Gyy/Gyf``, ``coherence = |Gfy|^2/(Gff Gyy)``
        (Bendat & Piersol 2010, ch. 9); lines where a denominator is
        zero hold NaN.
    """
    force, response = _as_records(force, response)
    take = np.arange(force.shape[0]) if use is None else np.asarray(use)
    if take.dtype == bool:
        if take.shape != force.shape[:1]:
            raise invalid(f"use has {take.shape} flags for {force.shape[0]} records")
        take = np.flatnonzero(take)
    n_hits, n = take.size, force.shape[-1]
    if n_hits == 0:
        raise invalid("no records to average")
    # the sums over hits, SPECTRA_BLOCK_HITS records at a time: the spectra of every hit
    # at once made the kernel's page clearing (sys time) outgrow the arithmetic on long
    # runs (docs/performance.md); up to one block this is the plain mean
    Sff = Syy = Sfy = 0.0
    for i in range(0, n_hits, SPECTRA_BLOCK_HITS):
        block = take[i:i + SPECTRA_BLOCK_HITS]
        frequency_hz, F, Y = spectra(force[block], response[block], window_force,
                                     window_response, fs)
        Sff = Sff + np.sum(np.abs(F) ** 2, axis=0)
        Syy = Syy + np.sum(np.abs(Y) ** 2, axis=0)
        Sfy = Sfy + np.sum(np.conj(F)[:, np.newaxis, :] * Y, axis=0)
    scale = _one_sided_factor(n) * fs / n  # 2/T with T = n/fs
    Gff = scale * (Sff / n_hits)
    Gyy = scale * (Syy / n_hits)
    Gfy = scale * (Sfy / n_hits)
    estimate = estimate_from_spectra(frequency_hz, Gff, Gyy, Gfy, int(n_hits))
    if bandwidth_hz is not None:
        estimate = limit_bandwidth(estimate, bandwidth_hz)
    return estimate


def estimate_from_spectra(frequency_hz, Gff, Gyy, Gfy, n_averages: int) -> FRFEstimate:
    """H1, H2 and coherence formed from averaged spectral densities (the module docstring):
    ``H1 = Gfy/Gff``, ``H2 = Gyy/Gyf``, ``coherence = |Gfy|^2/(Gff Gyy)``; NaN where a
    denominator is zero."""
    Gff = np.asarray(Gff, float)
    Gyy = np.asarray(Gyy, float)
    Gfy = np.asarray(Gfy, complex)
    H1 = _safe_divide(Gfy, Gff[np.newaxis, :])
    H2 = _safe_divide(Gyy.astype(complex), np.conj(Gfy))
    coherence = np.clip(_safe_divide(np.abs(Gfy) ** 2, Gff[np.newaxis, :] * Gyy), 0.0, 1.0)
    return FRFEstimate(frequency_hz=frequency_hz, H1=H1, H2=H2, coherence=coherence,
                       Gff=Gff, Gyy=Gyy, Gfy=Gfy, n_averages=int(n_averages))


def pool(estimates) -> FRFEstimate:
    """The estimate of all the records of several averages (e.g. the 4 runs of a test, as
    Bao & Mao 2016 average their repetitions): the spectral densities are averaged again,
    weighted by each estimate's number of averages, and H1, H2 and coherence are formed
    from those (`estimate_from_spectra`). This is not the mean of the runs' H1: the pooled
    H1 is the H1 of every accepted hit taken together."""
    estimates = list(estimates)
    if not estimates:
        raise invalid("pool needs at least one estimate")
    f = estimates[0].frequency_hz
    if any(e.frequency_hz.shape != f.shape or np.any(e.frequency_hz != f) for e in estimates):
        raise invalid("estimates to pool must share their spectral lines")
    w = np.array([e.n_averages for e in estimates], float)
    w = w / w.sum()
    Gff = np.tensordot(w, np.array([e.Gff for e in estimates]), axes=1)
    Gyy = np.tensordot(w, np.array([e.Gyy for e in estimates]), axes=1)
    Gfy = np.tensordot(w, np.array([e.Gfy for e in estimates]), axes=1)
    return estimate_from_spectra(f, Gff, Gyy, Gfy, sum(e.n_averages for e in estimates))


def usable_force(gff, drop_db: float = FORCE_DROP_DB) -> np.ndarray:
    """True on the lines where the force autospectrum ``gff`` is within ``drop_db`` of its
    level on the first lines above DC (the median of lines 1-5): where the hammer still
    excites the structure (a half-sine pulse of duration T has its first zero at 1.5/T)."""
    g = np.asarray(gff, float)
    ref = np.median(g[1:6]) if g.size > 6 else np.max(g)
    return g >= ref * 10 ** (-drop_db / 10)
