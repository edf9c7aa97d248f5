"""FRF stage: time windows (`windows`) and H1/H2/coherence estimation (`estimators`).

Takes force and response records (N, m/s^2) from the records stage and gives the averaged
spectra and FRFs the identification stage reads.
"""

from .estimators import FRFEstimate, h1_h2, limit_bandwidth, lms_bandwidth_hz, spectra
from .windows import (apply_exponential_damping, correct_exponential_damping,
                      exponential_decay_rate_added, exponential_window, force_window,
                      time_axis_s)

__all__ = [
    "FRFEstimate", "h1_h2", "limit_bandwidth", "lms_bandwidth_hz", "spectra",
    "apply_exponential_damping", "correct_exponential_damping",
    "exponential_decay_rate_added", "exponential_window", "force_window", "time_axis_s",
]
