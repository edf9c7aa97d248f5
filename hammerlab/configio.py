"""Reading YAML configs strictly: every read names its file and key path.

A `Section` wraps one mapping of a config file. Reading a key consumes it; `finish()`
then reports any key nobody read as unknown, so a typo never passes silently. Every
error is an `InputError` carrying the file, the dotted key path and the bad value.
"""

from __future__ import annotations

import copy
import re
from pathlib import Path
from typing import Any, Iterable

import numpy as np
import yaml

from . import units
from .errors import InputError

_MISSING = object()


# `size: [288, 319, 33] mm` is what an engineer writes, but plain YAML cannot parse a flow
# list followed by a unit. Such values are quoted before parsing (one line at a time).
_LIST_WITH_UNIT = re.compile(
    r"^(?P<head>\s*(?:-\s+)?[^\s#:'\"][^:#]*:\s+|\s*-\s+)"
    r"(?P<value>\[[^#'\"]*\]\s*[A-Za-z%µμ(][^#'\"]*?)(?P<tail>\s*(?:#.*)?)$")


def _quote_lists_with_units(text: str) -> str:
    out = []
    for line in text.splitlines():
        m = _LIST_WITH_UNIT.match(line)
        if m:
            line = f"{m.group('head')}\"{m.group('value')}\"{m.group('tail')}"
        out.append(line)
    return "\n".join(out)


def load_yaml(path: str | Path) -> dict:
    """Load a YAML mapping, turning every failure into one `InputError` line.

    Values written as ``[a, b, c] unit`` are accepted (see `_quote_lists_with_units`).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError("file not found", file=str(path)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read file: {exc}", file=str(path)) from None
    try:
        data = yaml.safe_load(_quote_lists_with_units(text))
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise InputError(f"malformed YAML: {where}{problem}", file=str(path)) from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise InputError("expected a mapping of keys at the top level", file=str(path),
                         value=type(data).__name__)
    return data


def resolve_named(name_or_path: str, folder: Path, pattern: str, what: str, key: str) -> Path:
    """A config given by name (a file ``<name>.yaml`` in ``folder``) or by path."""
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") or p.exists():
        return p
    cand = Path(folder) / f"{name_or_path}.yaml"
    if cand.exists():
        return cand
    known = sorted(x.stem for x in Path(folder).glob(pattern))
    raise InputError(f"no {what} of that name in {folder}; known: {', '.join(known)}",
                     key=key, value=name_or_path)


def deep_merge(base: dict, override: dict) -> dict:
    """Return ``base`` updated by ``override`` recursively (mappings merge, the rest replaces)."""
    out = copy.deepcopy(base)
    for k, v in override.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = deep_merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def _join(path: str, key) -> str:
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else str(key)


class Section:
    """A mapping in a config file, read key by key with units and checks."""

    def __init__(self, data: dict, file: str | None, path: str = ""):
        if not isinstance(data, dict):
            raise InputError("expected a mapping", file=file, key=path or None, value=data)
        self.data = data
        self.file = file
        self.path = path
        self._read: set = set()

    # -- errors -----------------------------------------------------------------------
    def error(self, key, message: str, value=_MISSING) -> InputError:
        return InputError(message, file=self.file, key=_join(self.path, key) if key is not None
                          else (self.path or None),
                          value=None if value is _MISSING else value,
                          has_value=value is not _MISSING)

    # -- raw access -------------------------------------------------------------------
    def has(self, key: str) -> bool:
        return key in self.data

    def raw(self, key: str, default=_MISSING):
        if key not in self.data:
            if default is _MISSING:
                raise self.error(key, "missing required key")
            return default
        self._read.add(key)
        return self.data[key]

    def keys(self) -> list:
        return list(self.data.keys())

    # -- typed readers ----------------------------------------------------------------
    def quantity(self, key: str, quantity: str, default=_MISSING, *, positive=False,
                 nonnegative=False, shape=None):
        """A value with a unit, returned in SI (float or ndarray)."""
        v = self.raw(key, default)
        if v is default and default is not _MISSING:
            return default
        try:
            out = units.parse(v, quantity)
        except units.UnitError as exc:
            raise self.error(key, str(exc), v) from None
        arr = np.asarray(out)
        if shape is not None:
            if arr.ndim == 0 or (shape[-1] is not None and arr.shape[-1] != shape[-1]) \
                    or arr.ndim != len(shape):
                raise self.error(key, f"expected {_shape_words(shape)}", v)
        elif arr.ndim != 0:
            raise self.error(key, "expected a single value, not a list", v)
        if positive and np.any(arr <= 0):
            raise self.error(key, "must be positive", v)
        if nonnegative and np.any(arr < 0):
            raise self.error(key, "must not be negative", v)
        return out

    def number(self, key: str, default=_MISSING, *, lo=None, hi=None, integer=False):
        """A plain (dimensionless) number, optionally bounded [lo, hi]."""
        v = self.raw(key, default)
        if v is default and default is not _MISSING:
            return default
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            if isinstance(v, str):
                try:
                    v2 = units.parse(v, "dimensionless")
                except units.UnitError:
                    raise self.error(key, "expected a plain number", v) from None
                v_num = v2
            else:
                raise self.error(key, "expected a plain number", v)
        else:
            v_num = v
        if integer and (float(v_num) != int(v_num)):
            raise self.error(key, "expected a whole number", v)
        if lo is not None and v_num < lo:
            raise self.error(key, f"must be at least {lo}", v)
        if hi is not None and v_num > hi:
            raise self.error(key, f"must be at most {hi}", v)
        return int(v_num) if integer else float(v_num)

    def string(self, key: str, default=_MISSING, *, choices: Iterable[str] | None = None):
        v = self.raw(key, default)
        if v is default and default is not _MISSING:
            return default
        if not isinstance(v, str):
            raise self.error(key, "expected a text value", v)
        if choices is not None:
            choices = list(choices)
            if v not in choices:
                raise self.error(key, f"unknown value; known: {', '.join(choices)}", v)
        return v

    def boolean(self, key: str, default=_MISSING) -> bool:
        v = self.raw(key, default)
        if v is default and default is not _MISSING:
            return default
        if not isinstance(v, bool):
            raise self.error(key, "expected true or false", v)
        return v

    def section(self, key: str, default=_MISSING) -> "Section":
        v = self.raw(key, default)
        if v is default and default is not _MISSING:
            v = {} if default is None else default
        if not isinstance(v, dict):
            raise self.error(key, "expected a mapping of keys", v)
        return Section(v, self.file, _join(self.path, key))

    def sections(self, key: str, default=_MISSING) -> list["Section"]:
        """A list of mappings."""
        v = self.raw(key, default)
        if v is default and default is not _MISSING:
            v = [] if default is None else default
        if not isinstance(v, list):
            raise self.error(key, "expected a list", v)
        out = []
        for i, item in enumerate(v):
            if not isinstance(item, dict):
                raise InputError("expected a mapping of keys", file=self.file,
                                 key=_join(_join(self.path, key), i), value=item)
            out.append(Section(item, self.file, _join(_join(self.path, key), i)))
        return out

    def items(self) -> list[tuple[str, Any]]:
        """All (key, value) pairs, marking every key as read."""
        self._read.update(self.data.keys())
        return list(self.data.items())

    def child(self, key: str) -> "Section":
        """Sub-section for a key already known to hold a mapping (used with `items`)."""
        return self.section(key)

    def finish(self) -> None:
        """Fail on keys that nobody read: they are typos or unsupported settings."""
        unknown = [k for k in self.data if k not in self._read]
        if unknown:
            k = unknown[0]
            raise self.error(k, "unknown key", self.data[k])


def _shape_words(shape) -> str:
    if len(shape) == 1:
        return f"a list of {shape[0]} values"
    return f"a list of rows of {shape[-1]} values"
