"""The user's pick: a manual selection of the wide-band identification's poles, the way a
user clicks the stable columns of a Testlab/PolyMAX stabilization diagram.

`wideband.identify(..., select_hz=...)` or ``(..., poles_rad_s=...)`` (and
`pooled_runs.identify_test` with the same arguments) replace the automatic selection
(`selection.select_poles` and the model search of `wideband`'s step 6b-d and the checks of
step 7) by the user's. The rules, each a decision of this module:

1. **A pick is a pole of a column.** ``select_hz`` gives frequencies, Hz; each picks one
   pole of the stabilization diagram (`pick_poles`): of the poles that are physical (in the
   band, ``0 < zeta < ZETA_MAX``), stable at least in frequency against the previous order
   (class ``f``, ``d`` or ``s``: a pole of a column, PICK_MIN_CLASS; a lone ``o`` pole is
   not a column) and within reach of the frequency, the best stability class present,
   then the highest order, then the nearest. A pole reaches a frequency within half its
   half-power bandwidth, ``zeta f_n``, or PICK_LINES spectral lines, whichever is wider
   (the user's frequency lies on the pole's resonance peak). A frequency out of the band,
   one no pole reaches, or two frequencies that pick the same pole raise `PickError`
   (naming which pick). ``poles_rad_s`` gives the starting poles themselves (a poles
   file: natural frequency and damping per mode, `given_poles`); they must be in the
   band with ``0 < zeta < ZETA_MAX``.
2. **The pick wins.** Exactly the picked modes are reported, in increasing frequency:
   no mode is added (hidden-mode and split searches) or removed (BIC significance, the
   lift and MPC checks, the half-power band at the band edge) by the automatic steps.
3. **Maximum likelihood still refines them** (`refine_picks`), against the complete
   model of `wideband`'s step 6a: the highest pLSCF order's other poles (those no pick
   reaches, rule 1: a mode the user left out stays in the model, or a pick next to it
   slides onto it) as a fixed background whose residues are fitted too, plus the
   residual terms; the standard deviations are the ML covariance's (times
   ``sqrt(c)``, as `wideband`). A pick the refinement would lose (out of the band, at
   the damping bound, moved out of its own reach, or met another pick: closer than
   MERGE_REL or RESOLVE_SIGMAS combined standard deviations, the one that moved further)
   is *held* at its picked value, the others are refined again with it held, and its
   standard deviations are the covariance's at the held value
   (`Identification.pick_refined` says which picks were refined).
4. **The runs re-estimate the picked model** (`run_refit.refine_run`, as for an automatic
   selection); a run may lose a mode as usual, but the test keeps every pick: the modes'
   mean and run-to-run spread are over the runs that kept it, however few
   (`combine_picked_runs`: no ``min_runs``), and a pick no run kept is reported from the
   pooled FRF's estimate with ``n_runs = 0`` and no spread (NaN).

The `Identification` records it: ``selection`` (``"auto"`` or ``"manual"``), ``pick_hz``
(the frequencies asked, or the given poles' natural frequencies, Hz),
``pick_pole_index`` (the diagram pole each pick took, -1 for a given pole),
``pick_pole_rad_s`` (the starting poles, rad/s) and ``pick_refined``; pick ``r`` is mode
``r``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..arrays import readonly
from .aggregate import ModeStatistics, combine_refined_runs
from .classes import FREQUENCY, STABILITY_NAMES
from .polymax import pole_to_modal
from .refine import refine_poles
from .selection import MERGE_REL, RESOLVE_SIGMAS, ZETA_MAX, background_poles

__all__ = ["PickError", "Picks", "pick_poles", "given_poles", "refine_picks",
           "combine_picked_runs", "PICK_LINES", "PICK_MIN_CLASS"]

#: a pole reaches a picked frequency within max(zeta f_n, PICK_LINES lines)
PICK_LINES = 3
#: the lowest stability class a picked pole may have (``f``: stable in frequency)
PICK_MIN_CLASS = FREQUENCY


class PickError(ValueError):
    """A pick that cannot be honoured. ``index`` is the pick (the position in
    ``select_hz`` or ``poles_rad_s``), ``field`` ``"frequency"`` or ``"damping"``, ``value``
    the offending value (Hz or ratio). The CLI names its option and the user's text."""

    def __init__(self, message: str, *, index: int, field: str = "frequency", value=None):
        self.index, self.field, self.value = int(index), field, value
        super().__init__(message)


@dataclass(frozen=True)
class Picks:
    """The user's picks in increasing frequency of their starting poles.

    ``frequency_hz`` the frequencies asked (or the given poles'), Hz; ``pole_index`` the
    diagram pole each took (-1: a given pole); ``pole_rad_s`` the starting poles, rad/s;
    ``order`` the position of each in the user's list; ``refined`` whether the maximum
    likelihood moved it (False: held at its start, module doc 3)."""

    frequency_hz: np.ndarray
    pole_index: np.ndarray
    pole_rad_s: np.ndarray
    order: np.ndarray
    refined: np.ndarray

    def __post_init__(self):
        for name, value in list(vars(self).items()):
            object.__setattr__(self, name, readonly(np.asarray(value)))

    def take(self, index) -> "Picks":
        return Picks(self.frequency_hz[index], self.pole_index[index], self.pole_rad_s[index],
                     self.order[index], self.refined[index])


def _sorted(frequency_hz, pole_index, pole_rad_s) -> Picks:
    o = np.argsort(np.abs(pole_rad_s), kind="stable")
    return Picks(np.asarray(frequency_hz, float)[o], np.asarray(pole_index, int)[o],
                 np.asarray(pole_rad_s, complex)[o], o, np.ones(o.size, bool))


def _reach_hz(fn, zeta, df_hz):
    return np.maximum(np.abs(zeta) * fn, PICK_LINES * df_hz)


def _band_check(values, band_hz, what="frequency"):
    f1, f2 = band_hz
    for i, v in enumerate(values):
        if not (np.isfinite(v) and f1 <= v <= f2):
            raise PickError(f"{what} {v:g} Hz outside the identification band "
                            f"{f1:g}-{f2:g} Hz", index=i, value=float(v))


def pick_poles(select_hz, pole_order, pole_rad_s, pole_stability, band_hz,
               df_hz: float) -> Picks:
    """The diagram's pole for each frequency of ``select_hz`` (module doc 1).

    Parameters
    ----------
    select_hz:
        The user's frequencies, Hz, (n_picks,).
    pole_order, pole_rad_s, pole_stability:
        The stabilization diagram: order, pole (window removed, rad/s) and class
        (`stabilization.classify`) of every pole, (n_poles,).
    band_hz:
        The identification band (f1, f2), Hz.
    df_hz:
        The FRF's line spacing, Hz.

    Raises
    ------
    PickError
        A frequency out of the band, one no pole of a column reaches, or two frequencies
        that pick the same pole.
    """
    select = np.asarray(select_hz, dtype=float).reshape(-1)
    if select.size == 0:
        raise ValueError("select_hz is empty: pick at least one frequency")
    _band_check(select, band_hz)
    order = np.asarray(pole_order)
    lam = np.asarray(pole_rad_s, complex)
    stab = np.asarray(pole_stability)
    fn, zeta = pole_to_modal(lam)
    f1, f2 = band_hz
    usable = ((fn >= f1) & (fn <= f2) & (zeta > 0) & (zeta < ZETA_MAX)
              & (stab >= PICK_MIN_CLASS))
    reach = _reach_hz(fn, zeta, df_hz)
    taken: dict[int, int] = {}
    index = np.empty(select.size, int)
    for i, f in enumerate(select):
        near = usable & (np.abs(fn - f) <= reach)
        if not near.any():
            hint = ""
            if usable.any():
                j = int(np.flatnonzero(usable)[np.argmin(np.abs(fn[usable] - f))])
                hint = f"; the nearest is at {fn[j]:.2f} Hz, {100 * zeta[j]:.2f} %"
            raise PickError(f"no pole of a stable column of the diagram within reach of "
                            f"{f:g} Hz (half its half-power band or {PICK_LINES} lines)"
                            f"{hint}", index=i, value=float(f))
        near &= stab == stab[near].max()
        near &= order == order[near].max()
        cand = np.flatnonzero(near)
        j = int(cand[np.argmin(np.abs(fn[cand] - f))])
        if j in taken:
            raise PickError(f"{f:g} Hz picks the same pole as {select[taken[j]]:g} Hz "
                            f"({fn[j]:.2f} Hz, order {int(order[j])}, class "
                            f"'{STABILITY_NAMES[int(stab[j])]}')", index=i, value=float(f))
        taken[j] = i
        index[i] = j
    return _sorted(select, index, lam[index])


def given_poles(poles_rad_s, band_hz) -> Picks:
    """The user's own starting poles (rad/s, window removed, positive imaginary part), as
    picks: each in the band with ``0 < zeta < ZETA_MAX`` (else `PickError`)."""
    lam = np.asarray(poles_rad_s, dtype=complex).reshape(-1)
    if lam.size == 0:
        raise ValueError("poles_rad_s is empty: give at least one pole")
    fn, zeta = pole_to_modal(lam)
    _band_check(fn, band_hz)
    for i, z in enumerate(zeta):
        if not (lam[i].imag > 0 and 0 < z < ZETA_MAX):
            raise PickError(f"damping ratio {z:g} outside 0 < zeta < {ZETA_MAX:g}",
                            index=i, field="damping", value=float(z))
    for i in range(1, lam.size):
        same = np.flatnonzero(lam[:i] == lam[i])
        if same.size:
            raise PickError(f"the same pole as pole {int(same[0]) + 1}", index=i,
                            value=float(fn[i]))
    return _sorted(fn, np.full(lam.size, -1), lam)


def _lost(lam, std, start, band, correlation, df_hz) -> np.ndarray:
    """The picks the refinement lost (module doc 3): out of the band, at the damping bound,
    out of their start's reach, or met another (the one that moved further)."""
    fn, zeta = pole_to_modal(lam)
    f0, z0 = pole_to_modal(start)
    lost = ~((fn >= band[0]) & (fn <= band[1]) & (zeta > 0) & (zeta < 0.99 * ZETA_MAX))
    lost |= ~(np.abs(fn - f0) <= _reach_hz(f0, z0, df_hz))
    var = np.sum(np.nan_to_num(np.asarray(std, float)) ** 2, axis=1) * correlation
    moved = np.abs(lam - start)
    for r in range(lam.size):
        for j in range(r + 1, lam.size):
            if lost[r] or lost[j]:
                continue
            gap = abs(lam[r] - lam[j])
            if gap <= max(MERGE_REL * abs(lam[r]), RESOLVE_SIGMAS * np.sqrt(var[r] + var[j])):
                lost[j if moved[j] >= moved[r] else r] = True
    return lost


def _background(lam_top, start, band, df_hz):
    """The complete model's other poles (module doc 3): those of the highest order in the
    band widened by half (`selection.background_poles`) that no pick reaches. Not
    `selection.background_poles`'s half-power bandwidth: a mode the user did not pick, next to one
    picked, must stay in the model, or the pick slides onto it."""
    top = background_poles(lam_top, np.zeros(0, complex), df_hz, band)
    if not (top.size and start.size):
        return top
    fn = pole_to_modal(top)[0]
    f0, z0 = pole_to_modal(start)
    near = np.abs(fn[:, None] - f0[None, :]) <= _reach_hz(f0, z0, df_hz)[None, :]
    return top[~near.any(axis=1)]


def refine_picks(fit0, picks: Picks, lam_all, order, max_order: int, band, correlation,
                 df_hz: float, max_nfev: int):
    """Module doc 3: the picks refined by maximum likelihood against the complete model.

    ``fit0`` the weighted problem without background (`refine.fit_problem`), ``lam_all``
    and ``order`` every pole of the diagram, ``correlation`` the lines per independent
    noise value (`variance.window_noise_correlation`). Returns ``(picks, poles, f_std,
    zeta_std, background)``, the picks and poles in increasing frequency of the poles.
    """
    start = np.asarray(picks.pole_rad_s, complex)
    background = _background(np.asarray(lam_all)[np.asarray(order) == max_order], start,
                             band, df_hz)
    fit = fit0.with_background(background)
    ref = refine_poles(fit, start, zeta_max=ZETA_MAX, max_nfev=max_nfev)
    lam = ref.pole_rad_s
    lost = _lost(lam, ref.pole_std_rad_s, start, band, correlation, df_hz)
    if lost.any():
        lam = start.copy()
        free = ~lost
        if free.any():
            held = fit0.with_background(np.concatenate([background, start[lost]]))
            again = refine_poles(held, start[free], zeta_max=ZETA_MAX, max_nfev=max_nfev)
            lam[free] = again.pole_rad_s
            std = np.zeros((lam.size, 2))
            std[free] = again.pole_std_rad_s
            worse = _lost(lam, std, start, band, correlation, df_hz) & free
            lam[worse] = start[worse]
            lost |= worse
    cov = refine_poles(fit, lam, zeta_max=ZETA_MAX, max_nfev=0)
    f_std = cov.frequency_hz_std * np.sqrt(correlation)
    z_std = cov.damping_ratio_std * np.sqrt(correlation)
    o = np.argsort(np.abs(lam), kind="stable")
    picks = Picks(picks.frequency_hz, picks.pole_index, picks.pole_rad_s, picks.order,
                  ~lost).take(o)
    return picks, lam[o], f_std[o], z_std[o], background


def combine_picked_runs(diagram, runs) -> list[ModeStatistics]:
    """Mean and run-to-run spread of every picked mode (module doc 4): over the runs that
    kept it (`aggregate.combine_refined_runs` with no minimum), or, kept by none, the
    pooled FRF's estimate (``diagram``) with ``n_runs = 0`` and NaN spreads."""
    runs = list(runs)
    out = combine_refined_runs(runs, min_runs=1) if runs else []
    kept = {int(r) for idf in runs for r in idf.reference_mode}
    for r in range(diagram.n_modes):
        if r not in kept:
            out.append(ModeStatistics(
                frequency_hz=float(diagram.frequency_hz[r]), frequency_hz_std=float("nan"),
                damping_ratio=float(diagram.damping_ratio[r]), damping_ratio_std=float("nan"),
                n_runs=0, mpc=float(diagram.mpc[r]), shape=np.asarray(diagram.shapes[:, r]),
                runs=(), mode_index=()))
    out.sort(key=lambda m: m.frequency_hz)
    return out
