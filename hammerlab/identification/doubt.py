"""Doubt shown, not hidden: which identified modes are doubtful as one mode, and why.

`judge` is the one rule every command applies to an identified mode (`hammerlab run`,
`hammerlab identify`, `hammerlab run survey`); a doubtful mode is reported, with its
reasons, and takes no row of the paper's table (docs/doubt.md). A mode is doubtful
when any of these holds:

1. **MPC**: its modal phase collinearity is below `DOUBT_MPC` (0.9), measured over
   `MPC_CHANNELS` (2) or more response channels: the phases of its shape spread as those
   of two modes summed do. With one channel the MPC is 1 by construction and says nothing.
2. **MAC with two model modes**: its measured shape, over `MAC_CHANNELS` (3) or more
   channels, has a MAC above `DOUBT_MAC` (0.5) with two model modes near it (those within
   the partner gate of `comparison.matching`, which the caller gives): it is as much the
   one as the other. Three channels are the fewest over which a MAC pairs a shape with a
   model mode (`comparison.matching.partner`).
3. **A candidate pole in its half-power band**: another pole of the test's identification
   lies within the mode's half-power band ``f_n (1 - zeta) .. f_n (1 + zeta)`` (the band
   over which its own resonance is within 3 dB of its peak: a second pole there shares the
   mode's response, so its frequency, damping and shape are those of a blend). A candidate
   pole is *physical* (``0 < zeta < ZETA_MAX``, the selection's bound) and *distinct from
   the mode's own* poles (`model_candidates`), one of

   a. another mode of the identified model;
   b. a background pole of the fitted model (`Identification.background_pole_rad_s`: a
      pole the model needed that was not claimed as a mode: a mode rejected by the checks,
      a weak partner the model kept);
   c. a stable column of the top `STABLE_ORDERS` (10) orders of the stabilization diagram
      that is not the mode's own. The mode's own poles are its cluster's (the poles the
      automatic selection clustered into the column the mode came from,
      ``Identification.pole_selected``), and at an order where its cluster has none, the
      pole nearest to the mode's pole (``|lambda - lambda_r|``), whatever its class; so the
      many poles one mode has over the orders never count. The other poles in the band
      of Testlab's class "s" (frequency, damping and vector stable,
      `stabilization.VECTOR`) make a column where they recur at `COLUMN_RECURRENCE`
      (half) of these orders or more, each within the tolerance of the column's seed
      pole: `wideband.RECUR_DECAY` ``sigma`` (a quarter of its half-power half-width ``zeta
      f_n``: the part of its own bandwidth a damped pole scatters over from order to
      order, the identification's recurrence rule) or half a spectral line, whichever is
      larger. The column stands at its median pole. A column on a pole of (a) or (b)
      (within that pole's tolerance) is that pole, counted once.

   The band and the poles are those of the test's model (the pooled FRF's, the one the
   diagram shows). **Peak picking** has no diagram and no model poles: a picked mode's
   candidates are the other picked modes of the same channel and the second peaks a run
   had inside the band, which the grouping over the runs set aside (`picked_candidates`);
   a mode seen on other channels is the same mode, not a candidate.

The reasons are short and give the numbers (``MPC 0.83 < 0.9``, ``MAC 0.58 / 0.52 with
model modes 3 and 4``, ``candidate pole at 143.1 Hz inside the half-power band
141.9-143.5 Hz``), joined by ``"; "`` in `Doubt.text`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .classes import VECTOR
from .polymax import pole_to_modal
from .selection import ZETA_MAX
from .wideband import RECUR_DECAY

__all__ = ["Doubt", "judge", "half_power_band", "model_candidates", "picked_candidates",
           "DOUBT_MPC", "DOUBT_MAC", "MPC_CHANNELS", "MAC_CHANNELS", "STABLE_ORDERS",
           "COLUMN_RECURRENCE"]

#: a shape less collinear than this (over MPC_CHANNELS or more channels) is doubtful
DOUBT_MPC = 0.9
#: a shape with a MAC above this with two model modes (over MAC_CHANNELS or more) is doubtful
DOUBT_MAC = 0.5
MPC_CHANNELS = 2
MAC_CHANNELS = 3
#: the diagram's columns are looked for at this many of its highest orders ...
STABLE_ORDERS = 10
#: ... and must recur at this share of them
COLUMN_RECURRENCE = 0.5


@dataclass(frozen=True)
class Doubt:
    """Why a mode is doubtful: its reasons (none: not doubtful)."""

    reasons: tuple = ()

    @property
    def doubtful(self) -> bool:
        return bool(self.reasons)

    @property
    def text(self) -> str:
        """The reasons joined by ``"; "`` (empty for a mode not doubtful)."""
        return "; ".join(self.reasons)


def half_power_band(frequency_hz: float, damping_ratio: float) -> tuple[float, float]:
    """The half-power band ``f_n (1 - zeta), f_n (1 + zeta)`` of a mode, Hz (Ewins 2000,
    sec. 4.3.2: the -3 dB points of a lightly damped resonance)."""
    f, z = float(frequency_hz), float(damping_ratio)
    if not (math.isfinite(f) and math.isfinite(z)):
        return (float("nan"), float("nan"))
    z = abs(z)
    return (f * (1.0 - z), f * (1.0 + z))


def _num(v: float, limit: float) -> str:
    """``v`` to two decimals, or more where two would show the ``limit`` itself."""
    for d in (2, 3, 4):
        if round(v, d) != round(limit, d):
            return f"{v:.{d}f}"
    return f"{v:.4f}"


def _decimals(v: float) -> int:
    """Decimals that give a frequency four significant digits, at least one (28.21,
    143.1, 944.5, 1005.9)."""
    v = abs(float(f"{v:.4g}"))
    return 1 if v <= 0 else max(1, 3 - int(math.floor(math.log10(v))))


def judge(*, mpc: float | None = None, n_channels: int = 1, model_macs=(),
          band_hz=None, candidates_hz=()) -> Doubt:
    """Whether an identified mode is doubtful as one mode, and why (module doc).

    Parameters
    ----------
    mpc:
        Its modal phase collinearity (None: not measured, as peak picking).
    n_channels:
        The response channels its shape and MPC are measured over.
    model_macs:
        ``(model mode number, MAC)`` of its measured shape with each model mode near it
        (within the partner gate); used over `MAC_CHANNELS` or more channels.
    band_hz:
        Its half-power band ``(low, high)``, Hz (`half_power_band`), or None.
    candidates_hz:
        Frequencies of the candidate poles (`model_candidates`, `picked_candidates`), Hz;
        those inside the band (closed) count.

    Returns
    -------
    Doubt
    """
    reasons = []
    if (n_channels >= MPC_CHANNELS and mpc is not None and math.isfinite(mpc)
            and mpc < DOUBT_MPC):
        reasons.append(f"MPC {_num(mpc, DOUBT_MPC)} < {DOUBT_MPC:g}")
    if n_channels >= MAC_CHANNELS:
        high = sorted(((float(m), int(n)) for n, m in model_macs if m > DOUBT_MAC),
                      reverse=True)
        if len(high) >= 2:
            (m1, n1), (m2, n2) = high[:2]
            reasons.append(f"MAC {_num(m1, DOUBT_MAC)} / {_num(m2, DOUBT_MAC)} with model "
                           f"modes {n1} and {n2}")
    if band_hz is not None and all(math.isfinite(b) for b in band_hz):
        lo, hi = band_hz
        inside = sorted(float(c) for c in candidates_hz if lo <= c <= hi)
        if inside:
            d = _decimals(0.5 * (lo + hi))
            at = ", ".join(f"{c:.{d}f}" for c in inside)
            reasons.append(f"candidate pole{'s' if len(inside) > 1 else ''} at {at} Hz "
                           f"inside the half-power band {lo:.{d}f}-{hi:.{d}f} Hz")
    return Doubt(tuple(reasons))


def _physical(lam) -> np.ndarray:
    _, z = pole_to_modal(np.asarray(lam, complex))
    return (z > 0) & (z < ZETA_MAX)


def _tolerance(lam, df_hz: float) -> np.ndarray:
    """How far one pole's recurrences scatter, rad/s: ``RECUR_DECAY sigma`` (`wideband`'s
    recurrence rule: a damped pole scatters over a part of its own bandwidth from order to
    order), at least half a spectral line of ``df_hz``."""
    lam = np.asarray(lam, complex)
    return np.maximum(RECUR_DECAY * np.maximum(-lam.real, 0.0), np.pi * df_hz)


def _line_spacing_hz(ident) -> float:
    f = np.asarray(getattr(ident, "indicator_frequency_hz", ()), float)
    return float(np.median(np.diff(f))) if f.size >= 2 else 0.0


def model_candidates(ident, mode: int) -> tuple[tuple[float, float], tuple[float, ...]]:
    """The candidate poles of mode ``mode`` of an `Identification` (the test's model: the
    pooled FRF's; module doc, rule 3 a-c): ``(half-power band (low, high) Hz, the
    candidates' natural frequencies, Hz, increasing)``. Poles are window-removed, as the
    identification stores them."""
    lam_r = complex(ident.modal_pole_rad_s[mode])
    band = half_power_band(ident.frequency_hz[mode], ident.damping_ratio[mode])
    lo, hi = band
    df = _line_spacing_hz(ident)

    def inside(lam):
        lam = np.asarray(lam, complex).ravel()
        if not lam.size:
            return lam
        fn = pole_to_modal(lam)[0]
        return lam[(fn >= lo) & (fn <= hi) & _physical(lam)]

    others = np.delete(np.asarray(ident.modal_pole_rad_s, complex), mode)
    poles = list(inside(others)) + list(inside(ident.background_pole_rad_s))
    for col in _columns(ident, mode, lam_r, lo, hi, df):
        if not any(abs(col - p) <= _tolerance(p, df) for p in poles):
            poles.append(col)
    freqs = pole_to_modal(np.array(poles, complex))[0] if poles else np.zeros(0)
    return band, tuple(sorted(float(f) for f in freqs))


def _columns(ident, mode: int, lam_r: complex, lo: float, hi: float, df: float) -> list:
    """The stable columns (rule 3c) in the band ``lo..hi`` Hz that are not the own poles of
    mode ``mode`` (pole ``lam_r``): their median poles."""
    order = np.asarray(ident.pole_order)
    if not order.size:
        return []
    lam = np.asarray(ident.pole_rad_s, complex)
    fn = np.asarray(ident.pole_frequency_hz, float)
    stable = np.asarray(ident.pole_stability) == VECTOR
    cluster = np.asarray(ident.pole_selected) == mode
    top = np.unique(order)[-STABLE_ORDERS:]
    extra = []                                       # (order, pole) of the distinct poles
    for q in top:
        at_q = order == q
        here = np.flatnonzero(at_q & (fn >= lo) & (fn <= hi) & _physical(lam))
        own = set(np.flatnonzero(at_q & cluster))
        if not own and here.size:
            own = {int(here[np.argmin(np.abs(lam[here] - lam_r))])}
        extra += [(int(q), lam[k]) for k in here if k not in own and stable[k]]
    need = COLUMN_RECURRENCE * top.size
    out = []
    while extra:
        best = None
        for _, seed in extra:
            near = [e for e in extra if abs(e[1] - seed) <= _tolerance(seed, df)]
            n = len({q for q, _ in near})
            if best is None or n > best[0]:
                best = (n, seed, near)
        n, seed, near = best
        if n < need:
            break
        members = [min((p for q2, p in near if q2 == q), key=lambda p: abs(p - seed))
                   for q in sorted({q for q, _ in near})]
        out.append(complex(np.median([p.real for p in members]),
                           np.median([p.imag for p in members])))
        extra = [e for e in extra if not any(e is x for x in near)]
    return out


def picked_candidates(frequency_hz: float, damping_ratio: float, *, other_modes_hz=(),
                    run_peaks_hz=(), same_hz: float = 0.0
                    ) -> tuple[tuple[float, float], tuple[float, ...]]:
    """The candidate peaks of a mode found by peak picking (module doc): ``(half-power band
    (low, high) Hz, candidates Hz)``.

    ``other_modes_hz`` are the other modes picked on the same channel; ``run_peaks_hz``
    the peaks of each run on that channel (one sequence per run), of which a run's peaks
    inside the band other than the one nearest the mode are candidates (a second peak the
    grouping over the runs set aside). Candidates closer than ``same_hz`` to one already
    listed are that one (the runs' peaks of one mode scatter by that much).
    """
    band = half_power_band(frequency_hz, damping_ratio)
    lo, hi = band
    if not all(math.isfinite(b) for b in band):
        return band, ()
    found = [float(f) for f in other_modes_hz if lo <= f <= hi]
    for peaks in run_peaks_hz:
        p = np.asarray([f for f in peaks if lo <= f <= hi], float)
        if p.size >= 2:
            own = int(np.argmin(np.abs(p - frequency_hz)))
            found += [float(x) for k, x in enumerate(p) if k != own]
    out: list[float] = []
    for f in found:
        if not any(abs(f - g) <= same_hz for g in out):
            out.append(f)
    return band, tuple(sorted(out))
