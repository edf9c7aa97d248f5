"""Small array helpers shared by the result objects."""

from __future__ import annotations

import numpy as np


def readonly(a) -> np.ndarray:
    """A write-locked copy of ``a``: frozen dataclasses hold arrays nobody can change."""
    if isinstance(a, np.ndarray) and not a.flags.writeable and a.flags.owndata:
        return a        # already locked and nobody else's: a second copy changes nothing
    a = np.array(a, copy=True)
    a.setflags(write=False)
    return a
