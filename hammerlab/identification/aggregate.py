"""Modes of repeated runs combined into mean and standard deviation per mode.

Bao & Mao (2016) repeat each test 4 times and average. Each run is identified on its own
(`wideband.identify`); the modes of the runs are then paired, by frequency *and* shape:

* two modes of different runs may be the same mode when their natural frequencies differ
  by at most ``max(PAIR_SIGMAS * sqrt(s_i^2 + s_j^2), PAIR_REL * f)`` (``s`` the
  maximum-likelihood standard deviation of each, `refine`) and, with two outputs or more,
  their shapes agree (``MAC >= PAIR_MAC``);
* the runs are taken one after another; the modes of a run are assigned to the groups
  formed so far by increasing cost ``|f_i - f_group| / gate + (1 - MAC)``, each group and
  each mode at most once (greedy assignment, exact when the gates do not overlap); a mode
  left over starts a new group.

Per group: mean and sample standard deviation (ddof = 1, NaN from one run) of frequency and
damping ratio, the number of runs, the mean MPC, and the mean shape (each run's shape
rotated onto the first one's phase, then averaged). A mode seen in fewer than
``min_runs`` runs (default: half of them) is not repeatable and is left out.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..arrays import readonly
from ..modal_metrics import mac

__all__ = ["ModeStatistics", "combine_runs", "combine_refined_runs", "PAIR_SIGMAS",
           "PAIR_REL", "PAIR_MAC"]

PAIR_SIGMAS = 3.0
PAIR_REL = 0.005
PAIR_MAC = 0.8


@dataclass(frozen=True)
class ModeStatistics:
    """One mode over repeated runs."""

    frequency_hz: float
    frequency_hz_std: float
    damping_ratio: float
    damping_ratio_std: float
    n_runs: int
    mpc: float
    shape: np.ndarray           # (n_out,) complex, largest component 1
    runs: tuple                 # indices of the runs it was found in
    mode_index: tuple           # its index in each of those runs' Identification
    reference_mode: int = -1    # runs re-estimated from one model: the mode's index in it

    def __post_init__(self):
        object.__setattr__(self, "shape", readonly(self.shape))


def _gate(f_a, s_a, f_b, s_b):
    s = np.sqrt(np.nan_to_num(s_a) ** 2 + np.nan_to_num(s_b) ** 2)
    return np.maximum(PAIR_SIGMAS * s, PAIR_REL * 0.5 * (f_a + f_b))


def _min_runs(min_runs: int | None, n: int) -> int:
    """Fewest runs a mode must be found in: half of the ``n`` runs by default."""
    if min_runs is None:
        min_runs = int(np.ceil(n / 2))
    if not 1 <= min_runs <= n:
        raise ValueError(f"{min_runs=} must be within 1..{n}")
    return min_runs


def combine_runs(identifications, *, min_runs: int | None = None) -> list[ModeStatistics]:
    """Pair the modes of several runs and average them (module doc).

    Parameters
    ----------
    identifications:
        One `Identification` per run (same outputs and references).
    min_runs:
        Fewest runs a mode must be found in to be reported (default ``ceil(n / 2)``).

    Returns
    -------
    list of ModeStatistics, increasing frequency.
    """
    ids = list(identifications)
    if not ids:
        return []
    n = len(ids)
    min_runs = _min_runs(min_runs, n)
    groups: list[dict] = []
    for run, idf in enumerate(ids):
        f, s = idf.frequency_hz, idf.frequency_hz_std
        shapes = idf.shapes
        use_mac = shapes.shape[0] >= 2
        cands = []
        for g_i, g in enumerate(groups):
            fg = np.mean(g["f"])
            sg = np.sqrt(np.mean(np.square(np.nan_to_num(g["s"]))))
            gate = _gate(f, s, fg, sg)
            df = np.abs(f - fg)
            m = mac(shapes.T, g["shape"][None, :]) if use_mac else np.ones(f.size)
            ok = (df <= gate) & (m >= PAIR_MAC)
            for k in np.flatnonzero(ok):
                cands.append((df[k] / gate[k] + (1.0 - m[k]), g_i, int(k)))
        cands.sort()
        used_g, used_k = set(), set()
        for _, g_i, k in cands:
            if g_i in used_g or k in used_k:
                continue
            used_g.add(g_i)
            used_k.add(k)
            _append(groups[g_i], idf, run, k)
        for k in range(f.size):
            if k not in used_k:
                g = {"f": [], "s": [], "z": [], "mpc": [], "shapes": [], "runs": [],
                     "index": [], "shape": shapes[:, k]}
                _append(g, idf, run, k)
                groups.append(g)
    out = [_statistics(g) for g in groups if len(g["runs"]) >= min_runs]
    out.sort(key=lambda m: m.frequency_hz)
    return out


def combine_refined_runs(identifications, *, min_runs: int | None = None
                         ) -> list[ModeStatistics]:
    """Mean and standard deviation per mode of runs re-estimated from one reference model
    (`run_refit.refine_run`): a run's mode is the reference's mode it started from
    (``Identification.reference_mode``), so no pairing is needed. A mode found in fewer
    than ``min_runs`` runs (default: half of them) is left out.

    Returns
    -------
    list of ModeStatistics, increasing frequency.
    """
    ids = list(identifications)
    if not ids:
        return []
    n = len(ids)
    min_runs = _min_runs(min_runs, n)
    groups: dict = {}
    for run, idf in enumerate(ids):
        if np.any(idf.reference_mode < 0):
            raise ValueError(f"run {run} was not re-estimated from a reference model")
        for k, r in enumerate(idf.reference_mode):
            g = groups.setdefault(int(r), {"f": [], "s": [], "z": [], "mpc": [], "shapes": [],
                                           "runs": [], "index": []})
            _append(g, idf, run, k)
    out = [replace(_statistics(groups[r]), reference_mode=r) for r in sorted(groups)
           if len(groups[r]["runs"]) >= min_runs]
    out.sort(key=lambda m: m.frequency_hz)
    return out


def _statistics(g) -> ModeStatistics:
    """Mean, sample std (ddof 1; NaN from one run), mean MPC and mean aligned shape."""
    many = len(g["runs"]) > 1
    ref = g["shapes"][0]
    aligned = []
    for psi in g["shapes"]:
        c = np.vdot(psi, ref)
        aligned.append(psi * (c / abs(c) if abs(c) > 0 else 1.0))
    mean_shape = np.mean(aligned, axis=0)
    k = int(np.argmax(np.abs(mean_shape)))
    if abs(mean_shape[k]) > 0:
        mean_shape = mean_shape / mean_shape[k]
    return ModeStatistics(
        frequency_hz=float(np.mean(g["f"])),
        frequency_hz_std=float(np.std(g["f"], ddof=1)) if many else float("nan"),
        damping_ratio=float(np.mean(g["z"])),
        damping_ratio_std=float(np.std(g["z"], ddof=1)) if many else float("nan"),
        n_runs=len(g["runs"]), mpc=float(np.mean(g["mpc"])), shape=mean_shape,
        runs=tuple(g["runs"]), mode_index=tuple(g["index"]))


def _append(g, idf, run, k):
    g["f"].append(float(idf.frequency_hz[k]))
    g["s"].append(float(idf.frequency_hz_std[k]))
    g["z"].append(float(idf.damping_ratio[k]))
    g["mpc"].append(float(idf.mpc[k]))
    g["shapes"].append(np.asarray(idf.shapes[:, k]))
    g["runs"].append(run)
    g["index"].append(k)
