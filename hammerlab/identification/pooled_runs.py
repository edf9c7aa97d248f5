"""One test's identification: its runs, and the modes they share.

`identify_test` is what the virtual test (``processing.method: polymax``), ``hammerlab
identify`` and the modal survey call. It returns a `TestIdentification`:

* ``diagram``: the identification of the pooled FRF (all runs' hits, `wideband.identify`):
  its stabilization diagram is the one shown and stored (Testlab identifies the averaged
  FRF), and its model (modes, background poles) is the test's: the pooled FRF's noise is
  the lowest, so it decides which modes the test shows;
* ``runs``: one `Identification` per run, each the pooled model re-estimated from that
  run's data alone (`run_refit.refine_run`: maximum likelihood from the pooled poles, the
  run's own weights, LSFD), so that each run's noise moves its own estimate;
* ``modes``: per mode of the pooled model that its runs agree on (`_runs_agree`), the
  pooled estimate with the larger of the runs' scatter (sample std) and the pooled
  estimate's own std (`_pooled_estimate`; the mean of the runs can drift from the pooled
  model, docs/identification.md).

With the user's pick (``select_hz`` or ``poles_rad_s``, `manual`) the pooled FRF's model is
the picked one, the runs re-estimate it, and every pick is a mode of the test
(`manual.combine_picked_runs`: over the runs that kept it, however few).

The pooled FRF is identified once in full; a run costs a few Levenberg-Marquardt
iterations and one LSFD (bench/bench_identify.py prints the CPU time of one test).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .aggregate import ModeStatistics, combine_refined_runs
from .run_refit import background_columns, refine_run
from .wideband import Identification, identify

__all__ = ["TestIdentification", "identify_test", "DEFAULT_MAX_ORDER"]

DEFAULT_MAX_ORDER = 60
#: a test's runs agree on a mode when their frequencies scatter by at most this share of the
#: pooled mode's half-power half-width (`_runs_agree`) [chosen, benchmark family]
RUN_SPREAD_SHARE = 1.5


@dataclass(frozen=True)
class TestIdentification:
    """The identification of one test: the pooled FRF's diagram, every run, the modes."""

    diagram: Identification          # the pooled FRF's, full
    runs: tuple                      # Identification per run (refine_run of the diagram's model)
    modes: tuple                     # ModeStatistics, increasing frequency

    __test__ = False


def _frf_args(frf) -> dict:
    return {"coherence": frf.coherence, "n_averages": frf.n_averages}


def identify_test(run_frfs, pooled, *, band_hz, exp_window_tau_s=None,
                  max_order: int = DEFAULT_MAX_ORDER, select_hz=None,
                  poles_rad_s=None) -> TestIdentification:
    """Identify a test from its runs' FRF estimates and their pooled estimate.

    Parameters
    ----------
    run_frfs:
        `frf.estimators.FRFEstimate` per run (H1 is channels x lines: the channels are the
        outputs, one reference).
    pooled:
        The pooled estimate of all runs (`frf.estimators.pool`).
    band_hz:
        (f_min, f_max) analysis band, Hz.
    exp_window_tau_s:
        Time constant of the exponential window on force and response, s (removed from
        every pole).
    max_order:
        Highest pLSCF model order.
    select_hz, poles_rad_s:
        The user's pick, replacing the automatic selection (`wideband.identify`: picked
        frequencies, Hz, or starting poles, rad/s; `manual`). Raises `manual.PickError`.
    """
    kw = dict(band_hz=tuple(band_hz), max_order=max_order, exp_window_tau_s=exp_window_tau_s)
    diagram = identify(pooled.frequency_hz, pooled.H1, **_frf_args(pooled), **kw,
                       select_hz=select_hz, poles_rad_s=poles_rad_s)
    columns = background_columns(diagram)
    runs = tuple(refine_run(diagram, r.frequency_hz, r.H1, columns=columns, **_frf_args(r))
                 for r in run_frfs)
    if diagram.selection == "manual":
        from .manual import combine_picked_runs
        modes: tuple[ModeStatistics, ...] = tuple(combine_picked_runs(diagram, runs))
    else:
        modes = tuple(_pooled_estimate(m, diagram, runs)
                      for m in combine_refined_runs(list(runs))
                      if _runs_agree(m, diagram, runs))
    return TestIdentification(diagram, runs, modes)


def _pooled_estimate(mode, diagram, runs):
    """The mode as the test reports it: the pooled FRF's estimate (all hits, the lowest
    noise; Testlab identifies the averaged FRF), with the larger of the runs' scatter and
    the pooled estimate's own standard deviation. A run re-estimated from the pooled model
    can drift from it where the model stands for what no run alone resolves
    (docs/identification.md)."""
    ref = int(runs[mode.runs[0]].reference_mode[mode.mode_index[0]])
    return replace(mode, frequency_hz=float(diagram.frequency_hz[ref]),
                   damping_ratio=float(diagram.damping_ratio[ref]),
                   frequency_hz_std=float(np.fmax(mode.frequency_hz_std,
                                                  diagram.frequency_hz_std[ref])),
                   damping_ratio_std=float(np.fmax(mode.damping_ratio_std,
                                                   diagram.damping_ratio_std[ref])))


def _runs_agree(mode, diagram, runs) -> bool:
    """A mode of the test is one its runs agree on: their frequencies scatter (sample std)
    by at most RUN_SPREAD_SHARE of the pooled mode's half-power half-width ``zeta f_n``. A
    pole the pooled fit places but each run puts elsewhere (a stand-in for what the model
    lacks: the window, the sensors, a non-rational FRF) is not reported; it stays in the
    model. With one run there is nothing to compare."""
    if mode.n_runs < 2 or not np.isfinite(mode.frequency_hz_std):
        return True
    r0, k0 = mode.runs[0], mode.mode_index[0]
    ref = int(runs[r0].reference_mode[k0])
    half = diagram.damping_ratio[ref] * diagram.frequency_hz[ref]
    return bool(mode.frequency_hz_std <= RUN_SPREAD_SHARE * half)
