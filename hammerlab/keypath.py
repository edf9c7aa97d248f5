"""Key paths into a YAML mapping, the one dialect of campaigns and calibration.

``bodies[1].parts[0].hollow_fraction``: dots separate mapping keys, ``[i]`` indexes lists.
A path may continue into a value written as a list with a unit (``at: "[[-120, -248, 65],
...] mm"``): the indices after the key then pick a number inside that text, e.g.
``bearings.coarse_vertical.pads[0].at[1][0]``. A value written as a mapping
(``stiffness: {value: 75, unit: N/um}``) is addressed by its key alone
(``...stiffness``, ``...at[1][0]``): the path goes into its ``value``.

`locate` finds a number to read or rewrite (calibration); `assign` writes any value at a
path, creating missing mapping levels (campaign sweeps, command-line settings), and records
in a `configio.Tree` which file the value came from.
"""

from __future__ import annotations

import functools
import re

import yaml

from . import units
from .configio import OverBudget, Tree, check_budget
from .errors import InputError

__all__ = ["parse", "text", "split_unit_list", "split_scalar", "Target", "locate", "assign"]

_TOKEN = re.compile(r"\.?([A-Za-z_][A-Za-z0-9_\-]*)|\[(\d+)\]")
_UNIT_LIST = re.compile(r"^\s*(?P<body>\[.*\])\s*(?P<unit>[^\]]*?)\s*$", re.S)


def parse(path: str) -> tuple:
    """``'a.b[2].c'`` -> ('a', 'b', 2, 'c'); raises ValueError on bad syntax."""
    if not isinstance(path, str) or not path:
        raise ValueError(f"{path!r} is not a key path")
    out, pos = [], 0
    while pos < len(path):
        m = _TOKEN.match(path, pos)
        if not m or (pos == 0 and path.startswith(".")):
            raise ValueError(f"cannot read key path {path!r} at character {pos + 1}")
        out.append(m.group(1) if m.group(1) is not None else int(m.group(2)))
        pos = m.end()
    return tuple(out)


def text(tokens) -> str:
    s = ""
    for t in tokens:
        s += f"[{t}]" if isinstance(t, int) else (f".{t}" if s else t)
    return s


def split_unit_list(value: str):
    """``'[[1, 2], [3, 4]] mm'`` -> ([[1.0, 2.0], [3.0, 4.0]], 'mm'), or None."""
    if not isinstance(value, str):
        return None
    m = _UNIT_LIST.match(value)
    if not m:
        return None
    nums = _load_list(m.group("body"))
    if nums is _UNREADABLE:
        return None
    return _copy_nested(nums), m.group("unit")


_UNREADABLE = object()


@functools.lru_cache(maxsize=256)
def _load_list(body: str):
    """YAML of a list body, memoised (a calibration rewrites the same few lists thousands
    of times); callers get a copy (`_copy_nested`), never the cached lists."""
    try:
        check_budget(body)            # an alias bomb in a text stays unread: copies expand it
        return yaml.safe_load(body)
    except (yaml.YAMLError, OverBudget, RecursionError):
        return _UNREADABLE


def _copy_nested(x):
    if isinstance(x, list):
        return [_copy_nested(e) for e in x]
    if isinstance(x, dict):
        return {k: _copy_nested(v) for k, v in x.items()}
    return x


def split_scalar(value):
    """``'75 N/um'`` -> (75.0, 'N/um'); a plain number -> (value, ''); else None
    (`units.split_quantity`, the one number-with-unit pattern)."""
    try:
        return units.split_quantity(value)
    except units.UnitError:
        return None


class Target:
    """Where a key path lands: the container and key, plus indices inside a unit list."""

    def __init__(self, container, key, inner: tuple, unit: str | None = None):
        self.container, self.key, self.inner = container, key, inner
        self.unit = unit           # the unit of a {value, unit} mapping the path went into

    def read(self) -> tuple[float, str]:
        """The current number at the path and the unit it is written in ('' if none)."""
        v = self.container[self.key]
        if self.unit is not None:
            return float(v), self.unit
        if self.inner:
            nums, unit = split_unit_list(v)
            x = nums
            for i in self.inner:
                x = x[i]
            return float(x), unit
        return split_scalar(v)

    def write(self, number: float, unit: str) -> None:
        """Write ``number`` (in ``unit``) back: as ``'<n> <unit>'`` or a plain number."""
        v = self.container[self.key]
        if self.unit is not None:
            self.container[self.key] = float(f"{number:.10g}")
        elif self.inner:
            nums, u = split_unit_list(v)
            x = nums
            for i in self.inner[:-1]:
                x = x[i]
            x[self.inner[-1]] = float(f"{number:.10g}")
            self.container[self.key] = f"{_fmt_nested(nums)} {u}".strip()
        elif unit:
            self.container[self.key] = f"{number:.10g} {unit}"
        else:
            self.container[self.key] = float(f"{number:.10g}")


def _is_quantity_mapping(x) -> bool:
    return isinstance(x, dict) and set(x) == {"value", "unit"} and isinstance(x["unit"], str)


def _fmt_nested(x) -> str:
    if isinstance(x, list):
        return "[" + ", ".join(_fmt_nested(e) for e in x) + "]"
    return f"{float(x):.10g}"


def _tokens(path, file, where):
    try:
        return parse(path)
    except ValueError as exc:
        raise InputError(str(exc), file=file, key=where, value=path) from None


def locate(data: dict, path: str, *, file: str | None = None, key: str | None = None,
           what: str = "the stage config") -> Target:
    """Find the number at ``path`` in ``data``; an `InputError` names ``file``/``key`` if it
    is not there or is not a single number."""
    where = key or path
    tokens = _tokens(path, file, where)
    node = data
    parent = pkey = unit = None
    for n, t in enumerate(tokens):
        if _is_quantity_mapping(node):       # {value: [..], unit: mm}: into its value
            parent, pkey, unit, node = node, "value", node["unit"], node["value"]
        if isinstance(node, str) and isinstance(t, int):
            inner = tokens[n:]
            if _number_in_unit_list(node, inner):
                return Target(parent, pkey, inner)
            break
        ok = (isinstance(t, int) and isinstance(node, list) and t < len(node)) or \
             (isinstance(t, str) and isinstance(node, dict) and t in node)
        if not ok:
            break
        parent, pkey = node, t
        node = node[t]
    else:
        return _number_target(parent, pkey, node, unit, file, where)
    raise InputError(f"no such key path in {what} (stops at '{text(tokens[:n + 1])}')",
                     file=file, key=where, value=path)


def _number_in_unit_list(value: str, inner: tuple) -> bool:
    """Whether the indices ``inner`` pick one number inside ``'[...] unit'``."""
    parsed = split_unit_list(value)
    if parsed is None or not all(isinstance(i, int) for i in inner):
        return False
    x = parsed[0]
    try:
        for i in inner:
            x = x[i]
    except (IndexError, TypeError):
        return False
    return not isinstance(x, list)


def _number_target(parent, pkey, node, unit: str | None, file, where) -> Target:
    """The `Target` of a path that ends at ``node`` (``parent[pkey]``): a number with a
    unit, a plain number, or the value of a {value, unit} mapping."""
    if _is_quantity_mapping(node):
        parent, pkey, unit, node = node, "value", node["unit"], node["value"]
    if unit is not None and isinstance(node, (int, float)) and not isinstance(node, bool):
        return Target(parent, pkey, (), unit)
    if unit is None and split_scalar(node) is not None:
        return Target(parent, pkey, ())
    raise InputError("the key path does not end at a single number", file=file, key=where,
                     value=node)


def assign(data: Tree, path: str, value, *, origin: str | None, key: str | None = None,
           what: str = "the config") -> None:
    """Write ``value`` at ``path`` in ``data``, in place.

    Missing mapping levels are created; list indices must exist. The `Tree` at the last
    level records ``origin`` (the file or "command line" that set the value), so an error
    about the value later names it. ``key`` is how the path is named in that origin.
    """
    where = key or path
    tokens = _tokens(path, origin, where)
    node = data
    for n, t in enumerate(tokens[:-1]):
        nxt = tokens[n + 1]
        if isinstance(t, int):
            if not (isinstance(node, list) and t < len(node)):
                raise InputError(f"no such list item in {what} (stops at "
                                 f"'{text(tokens[:n + 1])}')", file=origin, key=where,
                                 value=path)
            node = node[t]
            continue
        if not isinstance(node, dict):
            raise InputError(f"'{text(tokens[:n])}' in {what} is not a mapping",
                             file=origin, key=where, value=path)
        if t not in node:
            if isinstance(nxt, int):
                raise InputError(f"no such key path in {what} (stops at "
                                 f"'{text(tokens[:n + 1])}')", file=origin, key=where,
                                 value=path)
            node[t] = Tree()
            if isinstance(node, Tree):
                node.origin[t] = origin
        node = node[t]
    last = tokens[-1]
    if isinstance(last, int):
        if not (isinstance(node, list) and last < len(node)):
            raise InputError(f"no such list item in {what}", file=origin, key=where,
                             value=path)
        node[last] = value
        return
    if not isinstance(node, dict):
        raise InputError(f"'{text(tokens[:-1])}' in {what} is not a mapping", file=origin,
                         key=where, value=path)
    node[last] = value
    if isinstance(node, Tree):
        node.origin[last] = origin
