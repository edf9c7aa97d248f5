"""Reading and writing the shipped configs as text, independently of hammerlab's loader.

The harness must not depend on the config layer it attacks, so it reads the configs with
plain `yaml.safe_load` (they are plain YAML) and writes mutants back with `dump`
(``size: '[740, 566, 100] mm'``).
"""

from __future__ import annotations

import math
import re

import yaml

_SCALAR = re.compile(r"^\s*(?P<num>[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(?P<unit>.*?)\s*$")
_VECTOR = re.compile(r"^\s*(?P<body>\[.*\])\s*(?P<unit>[^\]]*?)\s*$", re.S)


def load(text: str):
    """The mapping a shipped config file holds (plain YAML; lists with units are strings)."""
    return yaml.safe_load(text)


#: libyaml's emitter when PyYAML has it (a 4 MB string in pure Python takes seconds)
_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


def dump(data) -> str:
    """Block-style YAML of ``data`` in key order; floats keep YAML's .nan/.inf spelling."""
    return yaml.dump(data, Dumper=_DUMPER, sort_keys=False, allow_unicode=True, width=4096,
                     default_flow_style=False)


# ----------------------------------------------------------------------- quantities
def split_quantity(value):
    """``'75 N/um'`` -> (75.0, 'N/um'); ``'[1, 2] mm'`` -> ([1.0, 2.0], 'mm'); else None.

    A plain number gives (x, ''). Strings that are not a number with a unit give None.
    """
    if isinstance(value, bool):
        return None
    if isinstance(value, (int, float)):
        return value, ""
    if not isinstance(value, str):
        return None
    m = _VECTOR.match(value)
    if m:
        try:
            nums = yaml.safe_load(m.group("body"))
        except yaml.YAMLError:
            return None
        return nums, m.group("unit")
    m = _SCALAR.match(value)
    if m and m.group("unit") and not m.group("unit")[0].isdigit():
        return float(m.group("num")), m.group("unit")
    return None


def _num_text(x) -> str:
    if isinstance(x, str):
        return x
    if isinstance(x, float):
        if math.isnan(x):
            return "nan"
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        if x == int(x) and abs(x) < 1e15:
            return str(int(x))
        return repr(x)
    return str(x)


def _list_text(nums) -> str:
    if isinstance(nums, list):
        return "[" + ", ".join(_list_text(n) for n in nums) + "]"
    return _num_text(nums)


def with_number(value, new, *, unit: str | None = None):
    """``value`` (a quantity string, a list with a unit or a plain number) with its
    first number replaced by ``new`` (a number or literal text such as ``'nan'``), and
    optionally its unit replaced by ``unit`` ('' drops it)."""
    q = split_quantity(value)
    if q is None:
        raise ValueError(f"not a quantity: {value!r}")
    nums, u = q
    u = u if unit is None else unit
    if isinstance(nums, list):
        nums = _replace_first(nums, new)
        if not u:
            return nums if not isinstance(new, str) else f"{_list_text(nums)}"
        return f"{_list_text(nums)} {u}"
    if not u:
        if isinstance(new, str):
            return new
        return new
    return f"{_num_text(new)} {u}"


def _replace_first(nums, new):
    out = list(nums)
    if out and isinstance(out[0], list):
        out[0] = _replace_first(out[0], new)
    elif out:
        out[0] = new
    return out


def first_number(value) -> float | None:
    q = split_quantity(value)
    if q is None:
        return None
    nums = q[0]
    while isinstance(nums, list):
        if not nums:
            return None
        nums = nums[0]
    return float(nums) if isinstance(nums, (int, float)) else None


def unit_of(value) -> str | None:
    q = split_quantity(value)
    return None if q is None else q[1]
