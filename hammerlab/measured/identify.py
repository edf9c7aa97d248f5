"""The modes of a measured FRF set, by the virtual test's identification.

`identify_measured` hands the set's runs and its pooled FRF (`frfset.MeasuredFRFs`) to
`virtual_test.chain.identify` with the settings `hammerlab identify` gives a stored test
(method, band, highest order, the measurement's exponential window, the user's pick): the
wide-band pLSCF with its stabilization diagram, automatic or manual selection,
maximum-likelihood refinement and LSFD (`identification.pooled_runs.identify_test`), or
peak picking. A set of one run has no run scatter: each mode's std is the pooled
estimate's own (from the coherence with the number of averages when the file has both,
else from the fit's residual with unit weights). Each mode's doubt is
`identification.doubt.judge` on its MPC and half-power band (no model to compare with).
The synthesis (`identification.synthesis.frf_synthesis`) gives each FRF's correlation and
error over the band.

With a stage model and a measured geometry (``model``: (stage, its `structure.modal.Modes`,
`geometry.MeasuredGeometry`)) each mode gets its model partner and doubt by the rules of
`hammerlab identify FILE.h5`, the MAC matrix and its rigid-body label (`model`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError

__all__ = ["MeasuredIdentification", "identify_measured"]


@dataclass(frozen=True)
class MeasuredIdentification:
    """rows (one dict per mode, `hammerlab identify`'s columns), the wide-band
    identification (None for peaks), the shapes (n_channels, n_modes) complex (largest
    component 1), the synthesis (None for peaks), the `model.ModelComparison` (None
    without a model)."""

    rows: list
    identification: object
    shapes: np.ndarray
    synthesis: object
    comparison: object = None


def identify_measured(frfs, *, method: str, band_hz, max_order: int,
                      exp_window_tau_s=None, select_hz=None, poles_rad_s=None,
                      prominence_db: float = 3.0, min_coherence: float = 0.9, model=None):
    """Identify a `frfset.MeasuredFRFs` (module doc); raises `manual.PickError` for a bad
    pick and `InputError` for peak picking without coherence."""
    from ..identification.doubt import judge
    from ..identification.synthesis import frf_synthesis
    from ..virtual_test.chain import IdentifySettings, identify
    from ..virtual_test.summary import estimate_fields
    if method == "peaks" and frfs.pooled.coherence is None:
        raise InputError("peak picking needs the coherence and the number of averages "
                         "(--averages); the file gives none, use --method polymax",
                         file=frfs.source, key="--method", value=method)
    settings = IdentifySettings(method=method, band_hz=tuple(band_hz),
                                exp_window_tau_s=exp_window_tau_s, max_order=max_order,
                                prominence_db=prominence_db, min_coherence=min_coherence,
                                select_hz=select_hz, poles_rad_s=poles_rad_s)
    found = identify(list(frfs.runs), frfs.pooled, settings)
    ident = found.identification
    estimates = sorted(found.estimates, key=lambda e: e.frequency_hz)
    labels = frfs.channel_labels
    selection = ident.diagram.selection if ident is not None else "auto"
    rows, shapes = [], []
    for e in estimates:
        d = judge(mpc=e.mpc, n_channels=e.n_channels, band_hz=e.band_hz,
                  candidates_hz=e.candidates_hz)
        rows.append({**estimate_fields(e, labels[e.channel], method, selection),
                     "model_mode": None, "model_mode_hz": None, "model_error_hz": None,
                     "model_mode_label": None, "doubtful": d.doubtful, "doubt": d.text})
    comparison = None
    if ident is not None:
        shapes = np.array([np.asarray(m.shape, complex) for m in
                           sorted(ident.modes, key=lambda m: m.frequency_hz)]).T \
            if ident.modes else np.zeros((len(labels), 0), complex)
        synthesis = frf_synthesis(ident.diagram, frfs.frequency_hz, frfs.pooled.H1)
    else:
        shapes, synthesis = np.zeros((len(labels), 0), complex), None
    if model is not None:
        from .model import compare_with_model
        stage, modes, geometry = model
        comparison = compare_with_model(frfs, estimates, shapes, geometry, stage, modes)
        fm = np.asarray(modes.frequency_hz)
        for r, e, j, d, lab in zip(rows, estimates, comparison.partners, comparison.doubts,
                                   comparison.labels):
            if j is not None:
                r.update(model_mode=j + 1, model_mode_hz=float(fm[j]),
                         model_error_hz=float(e.frequency_hz - fm[j]),
                         model_mode_label=modes.labels[j].text())
            r.update(doubtful=d.doubtful, doubt=d.text, shape_label=lab)
    return MeasuredIdentification(rows, ident, shapes, synthesis, comparison)
