"""The geometry of a measured file: a small plain-YAML file that places the file's nodes
and names what they are on the model.

```yaml
name: plate on three springs
nodes:
  - {node: 1, at: "[0, 0, 0] mm", body: base, point: base_1}
  - {node: 2, at: "[300, 0, 0] mm", frame: [[0, 1, 0], [-1, 0, 0], [0, 0, 1]]}
```

Per node: ``node`` (the file's node number), optionally ``at`` (global position, a length
with its unit, `units.parse`; used where the file itself has no node coordinates: a CSV
or NumPy set, a UFF without dataset 15/2411), ``frame`` (rows: the node's local x, y, z
axes as global unit vectors, plain numbers; default the global axes; used for a CSV or
NumPy set, whose directions are in it), ``body`` (a body of the model given with
``--config``: the node moves with it, and the rigid-body fit of every shape labels the
modes) and ``point`` (a named point of that model: the model's shapes at the node, for
MAC). Every key is read strictly (`configio.Section`): a typo is refused with its file
and key.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..configio import Section, parse_yaml_file

__all__ = ["GeometryNode", "MeasuredGeometry", "load_measured_geometry"]


@dataclass(frozen=True)
class GeometryNode:
    """One node of a measured geometry (module doc); None where not given."""

    node: int
    at_m: np.ndarray | None
    frame: np.ndarray | None
    body: str | None
    point: str | None


@dataclass(frozen=True)
class MeasuredGeometry:
    name: str
    path: str
    nodes: dict                     # {node: GeometryNode}


def _frame(s: Section) -> np.ndarray | None:
    v = s.raw("frame", None)
    if v is None:
        return None
    try:
        R = np.asarray(v, float)
    except (TypeError, ValueError):
        raise s.error("frame", "expected three rows of three numbers", v) from None
    if R.shape != (3, 3) or not np.all(np.isfinite(R)):
        raise s.error("frame", "expected three rows of three numbers", v)
    if np.max(np.abs(R @ R.T - np.eye(3))) > 1e-6:
        raise s.error("frame", "the rows are not orthonormal unit vectors", v)
    return R


def load_measured_geometry(path) -> MeasuredGeometry:
    """Read a measured geometry (module doc); raises `InputError` naming file and key."""
    path = Path(path)
    root = Section(parse_yaml_file(path), str(path))
    name = root.string("name", path.stem)
    secs = root.sections("nodes")
    if not secs:
        raise root.error("nodes", "a measured geometry needs nodes", [])
    nodes = {}
    for s in secs:
        n = int(s.number("node", integer=True, lo=1))
        if n in nodes:
            raise s.error("node", "two entries for this node", n)
        at = s.quantity("at", "length", None, shape=(3,))
        frame = _frame(s)
        body = s.string("body", None)
        point = s.string("point", None)
        s.finish()
        nodes[n] = GeometryNode(n, None if at is None else np.asarray(at, float), frame,
                                body, point)
    root.finish()
    return MeasuredGeometry(name, str(path), nodes)
