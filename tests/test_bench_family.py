"""The benchmark family's own machinery (bench/identify_family.py): its visibility rule and
its one-to-one scoring, against answers known in closed form; and one in-class case
identified end to end by hammerlab (the figures themselves are the bench's, not a test's)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
import identify_family as fam  # noqa: E402


def _pair_case(ratio: float, noise_x: float):
    """A designed pair case with the given residue ratio and noise (the generator's own
    draw for everything else)."""
    rng = np.random.default_rng(7)
    case = fam._modal_group(rng, "pair-test", "pair")
    weak = 1
    A1 = case.terms[0]
    case.terms[weak] *= (np.abs(A1).max() / np.abs(case.terms[weak]).max()) / ratio
    case.H = case.terms.sum(axis=0) + case.extra.sum(axis=0)
    case.info["noise_x"] = noise_x
    fam.simulate_test(case, rng)
    case.snr2 = fam.visibility(case)
    return case


def test_visibility_falls_with_the_square_of_the_residue_and_the_noise():
    strong = _pair_case(1.0, 1.0)
    weak = _pair_case(10.0, 1.0)
    noisy = _pair_case(1.0, 10.0)
    # the weak mode's chi-square scales as its residue squared (1/100), at the same noise
    # (the noise injected follows the response's rms, which the weak mode lowers) ...
    weak.variance = strong.variance
    assert abs(fam.visibility(weak)[1] / strong.snr2[1] / 0.01 - 1) < 1e-6
    # ... and as the inverse noise variance (1/100) for the same residue
    assert abs(noisy.snr2[1] / strong.snr2[1] / 0.01 - 1) < 1e-6


def test_visibility_of_a_mode_the_responses_cannot_see_is_nil():
    case = _pair_case(1.0, 1.0)
    case.terms[1] *= 1e-9                 # the mode is on a nodal line of every response
    case.H = case.terms.sum(axis=0) + case.extra.sum(axis=0)
    fam.simulate_test(case, np.random.default_rng(3))
    assert fam.visibility(case)[1] < 1.0


def test_score_is_one_to_one_and_counts_false_modes():
    case = _pair_case(1.0, 1.0)
    case.visible = np.ones(case.truth_f.size, bool)
    f, z = case.truth_f, case.truth_zeta
    exact = fam.Found(f.copy(), z.copy(), np.full(f.size, 1e-3), np.full(f.size, 1e-5), 0.0)
    s = fam.score(case, exact)
    assert (s.found, s.false, s.missed) == (f.size, 0, [])
    assert all(s.f_cover) and all(s.z_cover)
    # one pole between the two modes of the pair claims one of them, not both
    mid = 0.5 * (f[0] + f[1])
    one = fam.Found(np.array([mid]), np.array([z[0]]), np.array([1e-3]), np.array([1e-5]), 0.0)
    s = fam.score(case, one)
    assert s.found <= 1 and len(s.missed) >= f.size - 1
    # a pole far from every mode is false; an error beyond 3 std is not covered
    far = fam.Found(np.concatenate([f, [case.band[1] - 1.0]]), np.concatenate([z, [0.01]]),
                    np.full(f.size + 1, 1e-6), np.full(f.size + 1, 1e-9), 0.0)
    far.f[0] += 1e-4
    s = fam.score(case, far)
    assert s.false == 1 and not s.f_cover[0]


def test_stable_columns_need_five_consecutive_orders():
    n_orders = 12
    fs = np.zeros((4, n_orders))
    fs[0, 2:8] = 100.0 * (1 + 1e-5 * np.arange(6))    # six orders in a row: a column
    fs[1, 1:5] = 200.0                                 # four: not yet
    fs[2, [1, 2, 4, 5, 7, 8]] = 300.0                  # interrupted: never five in a row
    assert fam.stable_columns(fs, (50.0, 400.0)) == [fs[0, 7]]


def test_an_in_class_case_is_identified_by_hammerlab():
    case = fam.make_case(1, 2024)                      # a designed pair
    got = fam.run_hammerlab(case)
    s = fam.score(case, got)
    assert s.visible >= 2 and s.found >= s.visible - 1 and s.false == 0


def test_modes_just_below_the_band_do_not_bias_the_band_s_modes(monkeypatch):
    """bodies-030 has modes at 9.7 and 18.8 Hz below its 20 Hz band. Fitted over the band
    alone (GUARD_RATIO 1), its residual terms leave their tails to the band's modes: two of
    its 16 modes are lost and the misfit they leave inflates the others' std; over the guard
    band every mode is found and the reported std covers the error."""
    import hammerlab.identification.wideband as wb
    from hammerlab.identification import identify
    case = fam.make_case(30, 2024)

    def covered():
        d = identify(case.pooled.frequency_hz, case.pooled.H1, variance=case.variance,
                     band_hz=case.band, max_order=60)
        z = [(f - case.truth_f[np.argmin(np.abs(case.truth_f - f))]) / s
             for f, s in zip(d.frequency_hz, d.frequency_hz_std)]
        return float(np.mean(np.abs(z) <= 3)), len(z)

    share, n = covered()
    assert n == case.truth_f.size == 16 and share >= 0.9
    monkeypatch.setattr(wb, "GUARD_RATIO", 1.0)
    assert covered()[1] < n
