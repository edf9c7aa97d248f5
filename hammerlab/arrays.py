"""Small array helpers shared by the result objects."""

from __future__ import annotations

import numpy as np


def readonly(a) -> np.ndarray:
    """A write-locked copy of ``a``: frozen dataclasses hold arrays nobody can change."""
    a = np.array(a, copy=True)
    a.setflags(write=False)
    return a
