"""Hit screening, as a Testlab operator accepts or rejects each hit before it is averaged.

A hit is rejected when any channel overloaded (the force or response input reached its ADC
range, the accelerometer exceeded its rated acceleration, or the charge amplifier's output
saturated) or when the force shows a second impact (`detect_double_hit`). The reasons are
named in words, in a fixed order, so that ``hits.csv`` and the HDF5 hit tables say why.
"""

from __future__ import annotations

import numpy as np

__all__ = ["DIP_LEVEL", "SMOOTH_SAMPLES", "DOUBLE_HIT_HORIZON_S", "REASONS",
           "detect_double_hit", "reject_reasons"]

DIP_LEVEL = 0.05     # the contact has ended once the smoothed force falls below this x peak
SMOOTH_SAMPLES = 3   # boxcar over 3 samples (first zero at fs/3 = 0.85 x bandwidth)
DOUBLE_HIT_HORIZON_S = 0.05   # a rebound is looked for within 50 ms of the peak

#: the rejection reasons, in the order they are reported
REASONS = ("force overload", "response overload", "sensor overload", "amplifier overload",
           "double hit")


def detect_double_hit(force_n: np.ndarray, fs: float, threshold: float) -> np.ndarray:
    """True where a second force lobe above ``threshold`` x the first follows the pulse.

    The force (hits x samples, N) is first smoothed over SMOOTH_SAMPLES samples: a short
    (plastic or metal tip) pulse makes the anti-alias filter ring near the band edge, which
    the boxcar (first zero at 0.85 x bandwidth) mostly removes, while a rebound lobe keeps
    its level. After the smoothed peak, once the force falls below DIP_LEVEL x peak (the
    contact has ended), any later smoothed sample above ``threshold`` x peak within
    DOUBLE_HIT_HORIZON_S is a rebound. With the shipped threshold (0.075) no single hit of
    the rubber, plastic or metal tip is flagged and every rebound of the configured range
    is (tests/test_virtual_test.py; the levels are in docs/virtual-test.md).
    """
    x = np.atleast_2d(np.asarray(force_n, float))
    kernel = np.ones(SMOOTH_SAMPLES) / SMOOTH_SAMPLES
    n = x.shape[-1]
    out = np.zeros(x.shape[0], bool)
    horizon = int(DOUBLE_HIT_HORIZON_S * fs)
    for h in range(x.shape[0]):
        xs = np.convolve(x[h], kernel, mode="same")
        k = int(np.argmax(xs))
        peak = xs[k]
        seg = xs[k:min(n, k + horizon)]
        below = np.flatnonzero(seg < DIP_LEVEL * peak)
        if below.size == 0:
            continue
        out[h] = bool(np.any(seg[below[0]:] > threshold * peak))
    return out


def reject_reasons(flags: dict) -> list[list[str]]:
    """Per hit, the list of reasons (in `REASONS` order) whose flag array is True.

    ``flags`` maps each reason of `REASONS` to a bool array over the hits (missing reasons
    count as False)."""
    n = len(next(iter(flags.values()))) if flags else 0
    unknown = set(flags) - set(REASONS)
    if unknown:
        raise ValueError(f"unknown rejection reasons {sorted(unknown)}; known: {REASONS}")
    return [[r for r in REASONS if r in flags and bool(flags[r][i])] for i in range(n)]
