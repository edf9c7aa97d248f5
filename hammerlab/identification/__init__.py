"""Modal identification stage: peak picking and local modal refinement (`peaks`), and
wide-band poly-reference identification (`identify`: pLSCF over model orders,
stabilization, automatic selection or the user's pick (`manual`), maximum-likelihood
refinement, LSFD shapes, runs combined), and which identified modes are doubtful as one
mode, and why (`doubt`).

Reads the FRFs of the frf stage and gives natural frequencies, damping ratios and shapes.
"""

import importlib

#: where each name of the package lives: imported on first use (PEP 562), so that a
#: submodule without numerics (`classes`) can be imported without all of them. The
#: function ``lsfd`` is `lsfd.lsfd`: its name is its submodule's, which the import system
#: sets as the package's attribute once the submodule is loaded
_WHERE = {
    "Doubt": "doubt", "judge": "doubt",
    "ModeStatistics": "aggregate", "combine_refined_runs": "aggregate",
    "combine_runs": "aggregate",
    "Identification": "wideband", "IdentificationSettings": "wideband",
    "IdentifiedMode": "wideband", "identify": "wideband",
    "LSFDResult": "lsfd", "complexity": "lsfd", "mpc": "lsfd",
    "mpd_deg": "lsfd", "synthesize": "lsfd",
    "ModeSummary": "peaks", "Peak": "peaks", "fit_modes": "peaks",
    "half_power_damping": "peaks", "mode_indicator": "peaks",
    "quadrature_indicator": "peaks", "pick_peaks": "peaks", "summarise_runs": "peaks",
    "PoleOrders": "polymax", "plscf": "polymax",
    "refine_run": "run_refit",
    "PickError": "manual", "pick_poles": "manual", "given_poles": "manual",
    "Synthesis": "synthesis", "frf_synthesis": "synthesis", "model_frf": "synthesis",
    "TestIdentification": "pooled_runs", "identify_test": "pooled_runs",
    "h1_variance": "variance",
}


def __getattr__(name):
    where = _WHERE.get(name)
    if where is None:                  # a submodule (`identification.peaks`), as before
        try:
            return importlib.import_module(f".{name}", __name__)
        except ModuleNotFoundError as exc:
            if exc.name != f"{__name__}.{name}":   # a submodule's own missing import
                raise
            raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    value = getattr(importlib.import_module(f".{where}", __name__), name)
    globals()[name] = value
    return value


__all__ = list(_WHERE)
