"""UFF node numbers and direction codes of the measurement points: the numbering a result
file stores (``uff_node``, ``uff_dir`` of its channels and points) and the universal file
(`hammerlab.export.uff`) writes, in one place below both writers.
"""

from __future__ import annotations

import numpy as np

__all__ = ["UFF_POINT_NODE_BASE", "DIRECTION_CODES", "point_nodes", "direction_code"]

UFF_POINT_NODE_BASE = 100    # point i (0-based, in /model/points order) is UFF node 101 + i
DIRECTION_CODES = {"X": 1, "Y": 2, "Z": 3}


def point_nodes(n_points: int) -> np.ndarray:
    """UFF node numbers of the measurement points: 101, 102, ... in point-table order
    (bodies are nodes 1..4, their body numbers)."""
    return UFF_POINT_NODE_BASE + 1 + np.arange(n_points)


def direction_code(direction_name: str) -> int:
    """UFF direction code: +X 1, +Y 2, +Z 3, negative for -X, -Y, -Z."""
    sign = -1 if direction_name.startswith("-") else 1
    return sign * DIRECTION_CODES[direction_name.lstrip("+-").upper()]
