"""Modal identification stage: peak picking and local modal refinement (`peaks`).

Reads the FRFs of the frf stage and gives natural frequencies and damping ratios.
"""

from .peaks import (ModeSummary, Peak, fit_modes, half_power_damping, mode_indicator,
                    quadrature_indicator,
                    pick_peaks, summarise_runs)

__all__ = ["ModeSummary", "Peak", "fit_modes", "half_power_damping", "mode_indicator",
           "pick_peaks", "quadrature_indicator", "summarise_runs"]
