"""The one config layer: reading YAML configs strictly, every read naming its file and key.

* **Shipped configs** are package data (``hammerlab/configs``, the repository's
  ``configs/`` folder), found with `importlib.resources` the same way in a checkout, an
  editable install and a wheel (`shipped`, `shipped_names`).
* **One resolver** (`resolve_config`) turns what a user writes into a file: a path
  (absolute, or relative to the file that writes it; on the command line, to the working
  folder), or a bare name of a shipped config of the right kind (``test3``,
  ``stage.calibrated``, ``air_foot``). So a user's own test file may say
  ``extends: test3`` or ``stage: stage.calibrated``.
* **One** ``extends`` **rule** (`load_tree`): a file may extend one other file of its kind;
  mappings merge key by key (the extending file wins), everything else is replaced.
* **Provenance**: every mapping read from a file is a `Tree`, which remembers for each key
  the file that wrote its value, through ``extends`` and overrides. A wrong value written in
  ``common.yaml`` is therefore reported against ``common.yaml``, not the test file that
  extends it, and a relative path is read relative to the file that wrote it.
* **Plain YAML**: `yaml.safe_load` reads every config. A quantity is a text
  (``"75 N/um"``, ``"[100, 100, -50] mm"``) or a mapping (``{value: [100, 100, -50],
  unit: mm}``), `units.parse`. The old dialect (an unquoted ``[..] mm``, which is not
  YAML) is refused with one line saying how to write it now.
* **Strict reading**: a `Section` wraps one mapping; reading a key consumes it and
  `Section.finish` reports any key nobody read, so a typo never passes silently. Duplicate
  keys are refused at load time. Every error is an `InputError` carrying the file, the
  dotted key path and the (shortened) bad value.
* **Bounded reading**: only a regular file of at most `MAX_FILE_BYTES` is read (a FIFO,
  a device, a folder is refused by what it is, before it is opened for reading); the
  parser's events are counted before anything is built (`check_budget`: at most
  `MAX_NODES` values and `MAX_TEXT_CHARS` characters, aliases counted in full, and
  `MAX_DEPTH` levels); an ``extends`` chain holds at most `MAX_EXTENDS` files; a `Tree`'s
  repr, like every error echo (`errors.short_repr`), never expands a shared value.
* **Declared fields**: a loader lists its keys as `Field`s (name, quantity, default,
  bounds, provenance) and reads them with `Section.fields`, one reader for all of them.
"""

from __future__ import annotations

import copy
import importlib.resources
import math
import os
import re
import stat
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable

import numpy as np
import yaml

from . import units
from .errors import InputError, short_repr
from .limits import BOUNDS, human_bytes

__all__ = ["Tree", "Section", "Field", "REQUIRED", "shipped", "shipped_names", "resolve_config",
           "portable_ref", "load_yaml", "load_tree", "deep_merge", "plain", "MAX_DEPTH", "KINDS",
           "COMMAND_LINE", "MAX_FILE_BYTES", "MAX_NODES", "MAX_TEXT_CHARS", "MAX_EXTENDS", "MAX_NAME",
           "MAX_NAME_BYTES", "check_budget", "OverBudget"]

_MISSING = object()
#: the default of a `Field` that must be written
REQUIRED = _MISSING

#: deepest nesting of mappings and lists a config may have
MAX_DEPTH = 32
#: the largest config file read (the largest shipped one is about 12 KiB)
MAX_FILE_BYTES = 8 * 1024 ** 2
#: values (mappings, lists, keys and scalars) a config file may expand to, every use of a
#: YAML alias counted in full (the largest shipped config has about 430)
MAX_NODES = 100_000
#: characters of text (keys and scalars) a config file may expand to, aliases counted in
#: full
MAX_TEXT_CHARS = 16 * 1024 ** 2
#: files in one ``extends`` chain, the file itself included
MAX_EXTENDS = 32
#: a command-line value's "file" in error messages
COMMAND_LINE = "command line"
#: names that become folder names (`Section.name`): at most this many characters...
MAX_NAME = 100
#: ... and this many bytes in UTF-8, so that the folder and its temporaries
#: (``.<name>_identify.tmp-<pid>-<8 characters>``) fit the 255 bytes of a file name
MAX_NAME_BYTES = 200
NAME = re.compile(rf"(?=.{{1,{MAX_NAME}}}$)[^\W_](?:(?:\w|[ .+()-])*(?:\w|[.+()-]))?")

# kind -> (folder inside the shipped configs, glob of the shipped files of that kind)
KINDS: dict[str, tuple[str, str]] = {
    "test": ("tests", "test*.yaml"),
    "campaign": ("campaigns", "*.yaml"),
    "bearing": ("bearings", "*.yaml"),
    "stage": ("", "stage*.yaml"),
    "calibration": ("", "calibration*.yaml"),
    "table": ("", "modal_table*.yaml"),
    "geometry": ("", "geometry*.yaml"),
    "survey": ("tests", "survey*.yaml"),
}


# ----------------------------------------------------------------------------- shipped
def _shipped_root() -> Path:
    return Path(str(importlib.resources.files("hammerlab") / "configs"))


def shipped(kind: str, name: str | None = None) -> Path:
    """The folder of the shipped configs of ``kind``, or the file ``<name>.yaml`` in it."""
    folder = _shipped_root() / KINDS[kind][0]
    return folder if name is None else folder / f"{name}.yaml"


def shipped_names(kind: str) -> list[str]:
    """Names of the shipped configs of ``kind`` (``test1`` ... ``test7``), sorted."""
    return sorted(p.stem for p in shipped(kind).glob(KINDS[kind][1]))


def portable_ref(path: str | Path, kind: str, base_dir: str | Path) -> str:
    """How to name a config file in a result without the user's absolute paths: the
    shipped name for a shipped config of ``kind`` (``test3``, ``stage.calibrated``), else
    the path relative to ``base_dir`` (the result file's folder); `resolve_config` reads
    both back."""
    p = Path(os.path.normpath(Path(path).absolute()))
    folder = Path(os.path.normpath(shipped(kind).absolute()))
    if p.parent == folder and p.suffix == ".yaml":
        return p.stem
    try:
        return os.path.relpath(p, Path(base_dir).resolve())
    except ValueError:                 # another drive (Windows)
        return p.name


def _looks_like_path(ref: str) -> bool:
    return "/" in ref or "\\" in ref or ref.endswith((".yaml", ".yml")) or ref.startswith(".")


def resolve_config(ref, kind: str, *, base_dir: str | Path | None = None,
                   file: str | None = None, key: str | None = None) -> Path:
    """The config file that ``ref`` names.

    ``ref`` is a path (absolute; or relative to ``base_dir``, the folder of the file that
    wrote it, or to the working folder when ``base_dir`` is None) or the bare name of a
    shipped config of ``kind``. A bare name is first looked for as ``<name>.yaml`` beside
    the writing file, then in the same config tree's folder of that kind (a campaign in
    ``my_configs/campaigns/`` naming ``test3`` finds ``my_configs/tests/test3.yaml``), then
    among the shipped configs. ``file``/``key`` say where ``ref``
    was written, for the error. A file that is not a regular file (a FIFO, a device, a
    folder) or is larger than `MAX_FILE_BYTES` is refused here, by what it is.
    """
    where = {"file": file, "key": key}
    if not isinstance(ref, str) or not ref.strip():
        raise InputError(f"expected the name or path of a {kind} config", value=ref, **where)
    if "\x00" in ref or len(ref) > 4096:
        raise InputError(f"not a file name", value=ref, **where)
    base = Path(base_dir) if base_dir is not None else Path.cwd()
    p = Path(ref)
    candidates = [p if p.is_absolute() else base / p]
    bare = not _looks_like_path(ref)
    if bare:
        candidates = [base / f"{ref}.yaml"] + ([candidates[0]] if base_dir is None else [])
        if base_dir is not None:
            # a config tree laid out like the shipped one (configs/tests, configs/campaigns,
            # ...): a name written in one of its files means that tree's file of that name
            folder = KINDS[kind][0]
            tree = base if base.name not in {f for f, _ in KINDS.values() if f} else base.parent
            candidates.append(tree / folder / f"{ref}.yaml" if folder else tree / f"{ref}.yaml")
        candidates.append(shipped(kind, ref))
    for c in candidates:
        if c.is_file():
            size = c.stat().st_size
            if size > MAX_FILE_BYTES:        # refused before anyone reads or hashes it
                raise InputError(_too_large(size), value=ref, **where)
            return Path(os.path.normpath(c.absolute()))      # links kept, '..' folded
    if bare:
        known = ", ".join(shipped_names(kind))
        raise InputError(f"no {kind} config of that name (give a path, or one of: {known})",
                         value=ref, **where)
    try:
        what = _not_regular(os.stat(candidates[0]).st_mode)
    except (OSError, ValueError):
        what = None
    if what:
        raise InputError(f"is {what}, not a {kind} config file", value=ref, **where)
    raise InputError("file not found", value=ref, **where)


def _not_regular(mode: int) -> str | None:
    """What a file of ``mode`` is if it is not a regular file (a folder, a FIFO, ...)."""
    if stat.S_ISREG(mode):
        return None
    for test, what in ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a named pipe (FIFO)"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISSOCK, "a socket")):
        if test(mode):
            return what
    return "not a regular file"


# ----------------------------------------------------------------------------- trees
class Tree(dict):
    """A config mapping that remembers, per key, the file that wrote the value."""

    __slots__ = ("origin",)

    def __init__(self, data=(), origin: dict | None = None):
        super().__init__(data)
        self.origin = dict(origin or {})

    def source(self, key, default: str | None = None) -> str | None:
        """The file that wrote ``key`` (``default`` if unknown)."""
        return self.origin.get(key, default)

    def __deepcopy__(self, memo):
        out = Tree()
        memo[id(self)] = out
        for k, v in self.items():
            dict.__setitem__(out, k, copy.deepcopy(v, memo))
        out.origin = dict(self.origin)
        return out

    def __reduce__(self):
        return (Tree, (dict(self), self.origin))

    def __repr__(self):
        # bounded: a shared sub-tree (a YAML alias) is shown, never expanded
        return f"Tree({short_repr(self, 200)})"


# a Tree dumps as the plain mapping it is (yaml.safe_dump of a loaded config just works)
for _dumper in (yaml.SafeDumper, getattr(yaml, "CSafeDumper", None)):
    if _dumper is not None:
        _dumper.add_representer(Tree, yaml.representer.SafeRepresenter.represent_dict)


def _tag(obj, file: str | None, memo: dict, depth: int = 0):
    """``obj`` with every mapping made a `Tree` whose keys come from ``file``.

    Shared sub-objects (YAML aliases) are converted once (``memo``), so an alias bomb costs
    its size on disk, not its expansion."""
    if depth > MAX_DEPTH:
        raise InputError(f"nested deeper than {MAX_DEPTH} levels", file=file)
    oid = id(obj)
    if oid in memo:
        return memo[oid]
    if isinstance(obj, dict):
        out = Tree()
        memo[oid] = out
        for k, v in obj.items():
            dict.__setitem__(out, k, _tag(v, file, memo, depth + 1))
            out.origin[k] = file
        return out
    if isinstance(obj, list):
        out = []
        memo[oid] = out
        out.extend(_tag(v, file, memo, depth + 1) for v in obj)
        return out
    return obj


def plain(obj, _memo: dict | None = None):
    """A deep copy of a config value with `Tree`s turned into plain dicts (for YAML dumps,
    JSON and hashing)."""
    memo = {} if _memo is None else _memo
    oid = id(obj)
    if oid in memo:
        return memo[oid]
    if isinstance(obj, dict):
        out: Any = {}
        memo[oid] = out
        for k, v in obj.items():
            out[k] = plain(v, memo)
        return out
    if isinstance(obj, list):
        out = []
        memo[oid] = out
        out.extend(plain(v, memo) for v in obj)
        return out
    return obj


def deep_merge(base: dict, override: dict, origin: str | None = None) -> Tree:
    """``base`` updated by ``override`` recursively: mappings merge key by key, everything
    else is replaced. Origins follow the values: a key keeps the file of whichever side
    wrote its value (``origin`` names the source of a plain-dict ``override``)."""
    out = base.__deepcopy__({}) if isinstance(base, Tree) else _tag(copy.deepcopy(base),
                                                                     None, {})
    for k, v in override.items():
        src = override.source(k, origin) if isinstance(override, Tree) else origin
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            sub = v if isinstance(v, Tree) else _tag(copy.deepcopy(v), src, {})
            out[k] = deep_merge(out[k], sub, src)
            if k not in out.origin or out.origin[k] is None:
                out.origin[k] = src
        else:
            out[k] = copy.deepcopy(v) if isinstance(v, Tree) else _tag(copy.deepcopy(v), src,
                                                                        {})
            out.origin[k] = src
    return out


# ----------------------------------------------------------------------------- loading
# The old dialect wrote a flow list followed by a unit (`size: [288, 319, 33] mm`), which
# plain YAML rejects. It is no longer read: a file that fails to parse and has such a value
# is told, in one line, how to write it now (`size: "[288, 319, 33] mm"`).
_UNIT_START = r"[A-Za-z%µμ(]"
_OLD_DIALECT = re.compile(
    r"(?:(?P<key>[^\s:{},\[\]#'\"]+):\s+|(?:^|[\s\[,])-\s+)"
    rf"(?P<value>\[(?:[^\[\]#'\"]|\[[^\[\]#'\"]*\])*\]\s*{_UNIT_START}[^,{{}}#'\"]*)")
#: an old-dialect value this long is shown shortened in the message
_OLD_ECHO = 48


def old_dialect_values(text: str) -> list[tuple[int, str | None, str]]:
    """The values of ``text`` written in the old dialect (a flow list followed by a unit,
    outside comments), the first of each line: (line number from 1, its key or None for a
    list item, the value as written)."""
    out = []
    for n, line in enumerate(text.splitlines(), 1):
        body = re.sub(r"(^|\s)#.*$", "", line)
        m = _OLD_DIALECT.search(body)
        if m:
            out.append((n, m.group("key"), m.group("value").strip()))
    return out


def _old_dialect_error(file: str, found: list[tuple[int, str | None, str]]) -> InputError:
    """One line: the first old-dialect value, how to write it, how many more lines have one."""
    line, key, value = found[0]
    if len(value) > _OLD_ECHO:          # cut after a whole row, or a whole number
        unit = value[value.rindex("]") + 1:].strip()
        head = value[:_OLD_ECHO - len(unit) - 6]
        cut = head.rfind("]") + 1 if "]" in head else head.rfind(",")
        value = head[:max(cut, 2)].rstrip(", ") + ", ...] " + unit
    write = f'{key}: "{value}"' if key else f'- "{value}"'
    more = f" ({len(found) - 1} more lines like it)" if len(found) > 1 else ""
    return InputError(f"line {line}: a list followed by a unit is not YAML; "
                      f"write it as a string: {write}{more}", file=file, key=key)


_BaseLoader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class _DuplicateKey(Exception):
    def __init__(self, key, mark):
        self.key, self.mark = key, mark


class OverBudget(Exception):
    """YAML refused by `check_budget` (too deep, or expanding to too much)."""


class _TooDeep(OverBudget):
    def __init__(self, mark):
        self.mark = mark


class _TooBig(OverBudget):
    """A config that expands beyond `MAX_NODES` values or `MAX_TEXT_CHARS` characters."""

    def __init__(self, mark, what: str, key: str | None):
        self.mark, self.what, self.key = mark, what, key


def _key_on_line(text: str, line: int) -> str | None:
    """The mapping key written on line ``line`` (from 0) of ``text``, if any."""
    lines = text.splitlines()
    m = re.match(r"\s*(?:-\s+)?([^\s:#'\"{}\[\],]+):(?:\s|$)", lines[line]) \
        if line < len(lines) else None
    return m.group(1) if m else None


class _Open:
    """A mapping or list being parsed: what it expands to so far, and where the parser is
    in it (for naming the key path)."""

    __slots__ = ("is_map", "anchor", "nodes", "chars", "key", "want_key", "index")

    def __init__(self, is_map: bool, anchor):
        self.is_map, self.anchor = is_map, anchor
        self.nodes, self.chars = 1, 0
        self.key, self.want_key, self.index = None, True, 0

    def enter(self, key) -> None:
        """A node starts in here: in a mapping it is a key (``key``, its text if a
        scalar) or the value of the key before it."""
        if self.is_map:
            if self.want_key:
                self.key, self.want_key = (key if isinstance(key, str) else "?"), False
            else:
                self.want_key = True

    def add(self, nodes: int, chars: int) -> None:
        """A node inside this one is complete, and expands to ``nodes`` and ``chars``."""
        self.nodes, self.chars = self.nodes + nodes, self.chars + chars
        if not self.is_map:
            self.index += 1


def _path_text(stack: list) -> str | None:
    """The dotted key path (``a.b[2].c``) at the parser's position; long keys cut."""
    out = ""
    for o in stack:
        if o.is_map:
            if o.key is None:
                break
            k = o.key if len(o.key) <= 40 else o.key[:37] + "..."
            out = f"{out}.{k}" if out else k
        else:
            out += f"[{o.index}]"
    return out or None


def check_budget(text: str, loader=None) -> None:
    """Refuse, from the parser's events and before anything is built, YAML that nests
    deeper than `MAX_DEPTH` (`_TooDeep`) or expands to more than `MAX_NODES` values or
    `MAX_TEXT_CHARS` characters, every use of an alias counted as the whole value it
    stands for (`_TooBig`, naming the key path where the budget ran out). An alias bomb is
    so refused after its few hundred bytes are read, whatever it would expand to.

    ``loader`` is the parser: the fast one by default; the pure-Python `yaml.SafeLoader`,
    which reads tokens lazily and has no nesting limit of its own, where the fast one
    (libyaml, whose scanner may refuse deep nesting before it yields an event) has
    failed."""
    stack: list[_Open] = []
    anchors: dict = {}
    nodes = chars = 0
    for event in yaml.parse(text, Loader=loader or _BaseLoader):
        done = None
        if isinstance(event, yaml.CollectionEndEvent):
            o = stack.pop()
            if o.anchor is not None:
                anchors[o.anchor] = (o.nodes, o.chars)
            done = (o.nodes, o.chars)
        elif isinstance(event, yaml.CollectionStartEvent):
            if len(stack) >= MAX_DEPTH:
                raise _TooDeep(event.start_mark)
            if stack:
                stack[-1].enter(None)
            stack.append(_Open(isinstance(event, yaml.MappingStartEvent), event.anchor))
            nodes += 1
        elif isinstance(event, yaml.ScalarEvent):
            done = (1, len(event.value))
            if event.anchor is not None:
                anchors[event.anchor] = done
            if stack:
                stack[-1].enter(event.value)
            nodes, chars = nodes + 1, chars + done[1]
        elif isinstance(event, yaml.AliasEvent):
            done = anchors.get(event.anchor, (1, 0))
            if stack:
                stack[-1].enter(None)
            nodes, chars = nodes + done[0], chars + done[1]
        else:
            continue
        if nodes > MAX_NODES or chars > MAX_TEXT_CHARS:
            what = (f"{MAX_NODES:,} values" if nodes > MAX_NODES else
                    f"{MAX_TEXT_CHARS // 1024 ** 2} Mi characters of text")
            raise _TooBig(event.start_mark, what, _path_text(stack))
        if done is not None and stack:
            stack[-1].add(*done)


class _StrictLoader(_BaseLoader):
    """Safe YAML loading that refuses a key written twice in one mapping."""


def _construct_mapping(loader, node, deep=False):
    loader.flatten_mapping(node)
    seen = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        try:
            dup = key in seen
        except TypeError:          # an unhashable key: the base constructor says so
            break
        if dup:
            raise _DuplicateKey(key, key_node.start_mark)
        seen.add(key)
    return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)


_StrictLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG,
                              lambda loader, node: _construct_mapping(loader, node))


# parsed files by (path, modification time, size): a campaign or a calibration reads the
# same stage and test files thousands of times; each caller gets its own copy
_PARSED: dict[tuple, Tree] = {}
_PARSED_MAX = 256


def load_yaml(path: str | Path) -> Tree:
    """`parse_yaml_file`, from a cache of parsed files (a fresh copy each call)."""
    path = Path(path)
    try:
        st = path.stat()
        key = (str(path.resolve()), st.st_mtime_ns, st.st_size)
    except OSError:
        return parse_yaml_file(path)
    if key not in _PARSED:
        if len(_PARSED) >= _PARSED_MAX:
            _PARSED.clear()
        _PARSED[key] = parse_yaml_file(path)
    return copy.deepcopy(_PARSED[key])


def _read_text(path: Path) -> str:
    """The UTF-8 text of a file, every failure one `InputError` naming it. Only a regular
    file of at most `MAX_FILE_BYTES` is read (a FIFO, a device or a folder is refused by
    what it is, before it is opened for reading)."""
    file = str(path)
    try:
        what = _not_regular(os.stat(path).st_mode)
        if what:
            raise InputError(f"is {what}, not a YAML file", file=file)
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOCTTY", 0)
                     | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise InputError("file not found", file=file) from None
    except IsADirectoryError:
        raise InputError("is a folder, not a YAML file", file=file) from None
    except OSError as exc:
        raise InputError(f"cannot read file: {exc.strerror or exc}", file=file) from None
    try:
        with os.fdopen(fd, "rb") as fh:
            st = os.fstat(fh.fileno())
            what = _not_regular(st.st_mode)       # swapped between the two looks
            if what:
                raise InputError(f"is {what}, not a YAML file", file=file)
            if st.st_size > MAX_FILE_BYTES:
                raise InputError(_too_large(st.st_size), file=file)
            raw = fh.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise InputError(f"cannot read file: {exc.strerror or exc}", file=file) from None
    if len(raw) > MAX_FILE_BYTES:                 # it grew while being read
        raise InputError(_too_large(len(raw)), file=file)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"not UTF-8 text (byte {exc.start + 1})", file=file) from None
    if "\x00" in text:
        raise InputError("binary data, not YAML text", file=file)
    return text


def _too_large(size: int) -> str:
    """The message for a config file of ``size`` bytes, above `MAX_FILE_BYTES`."""
    more = " or more" if size == MAX_FILE_BYTES + 1 else ""     # it grew while read
    return f"file of {human_bytes(size)}{more}: a config file may be at most " \
           f"{human_bytes(MAX_FILE_BYTES)}"


def _budget_error(exc: Exception, file: str, text: str) -> InputError:
    """The one line for a `check_budget` refusal: the line, the key path, the cap."""
    if isinstance(exc, _TooDeep):
        return InputError(f"line {exc.mark.line + 1}: nested deeper than {MAX_DEPTH} levels",
                          file=file, key=_key_on_line(text, exc.mark.line))
    return InputError(f"line {exc.mark.line + 1}: expands beyond the cap of {exc.what} "
                      f"a config may hold (every use of a YAML alias counted in full)",
                      file=file, key=exc.key or _key_on_line(text, exc.mark.line))


def load_stored_yaml(text: str, file: str, key: str):
    """Plain YAML stored in a file hammerlab wrote (a result file's ``config_yaml``
    attribute, named ``key``), read with `yaml.safe_load` once `check_budget` has seen it
    expand to no more than a config may: a forged file's alias bomb is one `InputError`
    naming the file and the attribute, not minutes and gigabytes."""
    try:
        check_budget(text)
    except (_TooDeep, _TooBig) as exc:
        err = _budget_error(exc, file, text)
        raise InputError(f"the stored config {err.message}; not read", file=file,
                         key=key) from None
    return yaml.safe_load(text)


def parse_yaml_file(path: str | Path) -> Tree:
    """Load a YAML mapping as a `Tree` (every key's origin is ``path``), turning every
    failure into one `InputError` line.

    The file is plain YAML (`yaml.safe_load` reads it the same way). Refused: anything but
    a regular file of at most `MAX_FILE_BYTES`, duplicate keys, nesting deeper than
    `MAX_DEPTH`, more than `MAX_NODES` values or `MAX_TEXT_CHARS` characters once aliases
    are expanded (`check_budget`), anything but a mapping at the top, non-UTF-8 text, and the old dialect's unquoted ``[a, b, c] unit`` (the message says how to write
    it now, `old_dialect_values`).
    """
    path = Path(path)
    file = str(path)
    text = _read_text(path)
    try:
        check_budget(text)
        data = yaml.load(text, Loader=_StrictLoader)
    except (_TooDeep, _TooBig) as exc:
        raise _budget_error(exc, file, text) from None
    except _DuplicateKey as exc:
        raise InputError(f"line {exc.mark.line + 1}: key written twice in one mapping",
                         file=file, key=str(exc.key), value=exc.key) from None
    except RecursionError:
        raise InputError(f"nested deeper than {MAX_DEPTH} levels", file=file) from None
    except yaml.YAMLError as exc:
        found = old_dialect_values(text)
        if found:
            raise _old_dialect_error(file, found) from None
        if _BaseLoader is not yaml.SafeLoader:
            try:                      # is it nesting the fast parser refused on its own?
                check_budget(text, yaml.SafeLoader)
            except (_TooDeep, _TooBig) as over:
                raise _budget_error(over, file, text) from None
            except (yaml.YAMLError, RecursionError):
                pass
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise InputError(f"malformed YAML: {where}{problem}", file=file) from None
    except (ValueError, TypeError, OverflowError) as exc:   # e.g. a timestamp out of range
        raise InputError(f"malformed YAML: {exc}", file=file) from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise InputError("expected a mapping of keys at the top level", file=file,
                         value=type(data).__name__)
    return _tag(data, file, {})


def load_tree(path: str | Path, kind: str, _chain: tuple = ()) -> Tree:
    """A config file merged over the file it ``extends`` (recursively, one base per file).

    ``extends:`` is resolved like any config reference (`resolve_config`): relative to the
    extending file, or a shipped config of the same ``kind`` by name. A chain may hold
    `MAX_EXTENDS` files; a file that comes back (the same real file, through any link or
    spelling) is a loop.
    """
    path = Path(path)
    data = load_yaml(path)
    if "extends" not in data:
        return data
    base = data.pop("extends")
    data.origin.pop("extends", None)
    base_path = resolve_config(base, kind, base_dir=path.parent, file=str(path), key="extends")
    chain = _chain + (os.path.realpath(path),)
    if os.path.realpath(base_path) in chain:
        raise InputError("loops back to a file already extended", file=str(path),
                         key="extends", value=base)
    if len(chain) >= MAX_EXTENDS:
        raise InputError(f"more than {MAX_EXTENDS} files in one chain of extends",
                         file=str(path), key="extends", value=base)
    return deep_merge(load_tree(base_path, kind, chain), data)


def extends_bases(path: str | Path, kind: str) -> set[str]:
    """The real paths of the files ``path`` extends, directly or through its bases (for
    telling, of two values that disagree, which one a more derived file wrote)."""
    out: set[str] = set()
    path = Path(path)
    for _ in range(MAX_EXTENDS):
        try:
            base = load_yaml(path).get("extends")
            if base is None:
                break
            path = resolve_config(base, kind, base_dir=path.parent, file=str(path),
                                  key="extends")
        except (InputError, OSError):
            break
        real = os.path.realpath(path)
        if real in out:
            break
        out.add(real)
    return out


# ----------------------------------------------------------------------------- sections
def _join(path: str, key) -> str:
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else str(key)


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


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
    def source(self, key) -> str | None:
        """The file that wrote ``key`` (through extends and overrides)."""
        if key is not None and isinstance(self.data, Tree):
            src = self.data.source(key)
            if src is not None:
                return src
        return self.file

    def error(self, key, message: str, value=_MISSING) -> InputError:
        return InputError(message, file=self.source(key),
                          key=_join(self.path, key) if key is not None else (self.path or None),
                          value=None if value is _MISSING else value,
                          has_value=value is not _MISSING)

    def key_path(self, key) -> str:
        return _join(self.path, key)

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
                 nonnegative=False, shape=None, lo=None, hi=None):
        """A value with a unit, returned in SI (float or ndarray).

        Written as a text (``"75 N/um"``, ``"[1, 2, 3] mm"``) or a mapping
        (``{value: [1, 2, 3], unit: mm}``), `units.parse`. ``lo``/``hi`` are plausibility
        bounds in SI (inclusive); the message gives them in the quantity's SI unit.
        """
        v = self.raw(key, default)
        if v is default and default is not _MISSING:
            return default
        try:
            out = units.parse(v, quantity)
        except units.UnitError as exc:
            raise self.error(key, str(exc), v) from None
        if shape is not None or not isinstance(out, float):
            self._check_shape(key, v, np.asarray(out), shape)
        if isinstance(out, float):                 # the common case, without numpy
            least = most = out
        else:
            least, most = float(np.min(out)), float(np.max(out))
        self._check_range(key, v, least, most, units.SI_UNIT.get(quantity, ""),
                          positive, nonnegative, lo, hi)
        return out

    def _check_shape(self, key, v, arr: np.ndarray, shape) -> None:
        if shape is None:
            if arr.ndim != 0:
                raise self.error(key, "expected a single value, not a list", v)
        elif arr.ndim != len(shape) or (shape[-1] is not None and arr.shape[-1] != shape[-1]):
            raise self.error(key, f"expected {_shape_words(shape)}", v)

    def _check_range(self, key, v, least: float, most: float, unit: str, positive: bool,
                     nonnegative: bool, lo, hi) -> None:
        if positive and least <= 0:
            raise self.error(key, "must be positive", v)
        if nonnegative and least < 0:
            raise self.error(key, "must not be negative", v)
        if lo is not None and least < lo:
            raise self.error(key, f"below the plausible range (at least {lo:g} {unit})", v)
        if hi is not None and most > hi:
            raise self.error(key, f"above the plausible range (at most {hi:g} {unit})", v)

    def number(self, key: str, default=_MISSING, *, lo=None, hi=None, integer=False):
        """A plain (dimensionless) number, optionally bounded [lo, hi]; finite always."""
        v = self.raw(key, default)
        if v is default and default is not _MISSING:
            return default
        if _is_number(v):
            v_num = v
        elif isinstance(v, str):
            try:
                v_num = units.parse(v, "dimensionless")
            except units.UnitError:
                raise self.error(key, "expected a plain number", v) from None
        else:
            raise self.error(key, "expected a plain number", v)
        if not math.isfinite(v_num):
            raise self.error(key, "must be a finite number", v)
        if integer and float(v_num) != math.floor(v_num):
            raise self.error(key, "expected a whole number", v)
        if lo is not None and v_num < lo:
            raise self.error(key, f"must be at least {lo:g}", v)
        if hi is not None and v_num > hi:
            raise self.error(key, f"must be at most {hi:g}", v)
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

    def name(self, key: str, default=_MISSING) -> str:
        """A name that becomes a file or folder name (a test's results folder, a campaign's
        folder): letters, digits, spaces and ``._+-()``, starting with a letter or digit,
        not ending in a space, at most `MAX_NAME` characters and `MAX_NAME_BYTES` bytes in
        UTF-8; so no separator, never ``..``, absolute, empty or too long for a folder."""
        v = self.string(key, default)
        if not NAME.fullmatch(v):
            raise self.error(key, f"a name is 1-{MAX_NAME} letters, digits, spaces or ._+-(), "
                                  f"first a letter or digit (it names a folder)", v)
        if len(v.encode("utf-8")) > MAX_NAME_BYTES:
            raise self.error(key, f"a name may be at most {MAX_NAME_BYTES} bytes in UTF-8 "
                                  f"(it names a folder); this one is "
                                  f"{len(v.encode('utf-8'))} bytes", v)
        return v

    def boolean(self, key: str, default=_MISSING) -> bool:
        v = self.raw(key, default)
        if v is default and default is not _MISSING:
            return default
        if not isinstance(v, bool):
            raise self.error(key, "expected true or false", v)
        return v

    def config_path(self, key: str, kind: str, default=_MISSING) -> Path:
        """A reference to another config file (`resolve_config`), relative to the file that
        wrote it, or a shipped config of ``kind`` by name."""
        v = self.raw(key, default)
        if v is default and default is not _MISSING:
            return default
        src = self.source(key)
        base = Path(src).parent if src and src != COMMAND_LINE else None
        return resolve_config(v, kind, base_dir=base, file=src, key=self.key_path(key))

    def section(self, key: str, default=_MISSING) -> "Section":
        v = self.raw(key, default)
        if v is default and default is not _MISSING:
            v = {} if default is None else default
        if not isinstance(v, dict):
            raise self.error(key, "expected a mapping of keys", v)
        return Section(v, self.source(key), _join(self.path, key))

    def sections(self, key: str, default=_MISSING) -> list["Section"]:
        """A list of mappings."""
        v = self.raw(key, default)
        if v is default and default is not _MISSING:
            v = [] if default is None else default
        if not isinstance(v, list):
            raise self.error(key, "expected a list", v)
        out = []
        src = self.source(key)
        for i, item in enumerate(v):
            if not isinstance(item, dict):
                raise InputError("expected a mapping of keys", file=src,
                                 key=_join(_join(self.path, key), i), value=item)
            out.append(Section(item, src, _join(_join(self.path, key), i)))
        return out

    def fields(self, table: Iterable["Field"]) -> dict[str, Any]:
        """Read every `Field` of ``table``, in its order, as {attribute name: value}."""
        return {f.attr or f.name: f.read(self) for f in table}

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


@dataclass(frozen=True)
class Field:
    """One key of a config section, declared instead of read by hand.

    ``kind`` is a quantity of `units.DIMENSIONS` (the value carries its unit and is returned
    in SI), or ``number``, ``integer``, ``text``, ``name`` or ``boolean``. ``bounds`` is the
    name of a `limits.BOUNDS` range or an SI ``(lo, hi)`` pair (either end None); values
    outside are refused with the file, key path and value. ``default`` is `REQUIRED` for a
    key that must be written. ``attr`` is the name in the result (default: the key).
    ``provenance`` says where the default and bounds come from, with the tags the shipped
    configs use (``[paper]``, ``[derived]``, ``[chosen]``, ``[identified]``).
    """

    name: str
    kind: str
    default: Any = REQUIRED
    bounds: str | tuple | None = None
    positive: bool = False
    nonnegative: bool = False
    shape: tuple | None = None
    choices: tuple | None = None
    attr: str = ""
    provenance: str = ""

    def range(self) -> tuple:
        """(lo, hi) in SI, None for an open end."""
        if self.bounds is None:
            return None, None
        return BOUNDS[self.bounds] if isinstance(self.bounds, str) else tuple(self.bounds)

    def read(self, sec: Section):
        """This field's value in ``sec`` (consumed), checked."""
        kind, key, default = self.kind, self.name, self.default
        if kind in ("text", "name", "boolean"):
            if kind == "boolean":
                return sec.boolean(key, default)
            if kind == "name":
                return sec.name(key, default)
            return sec.string(key, default, choices=self.choices)
        lo, hi = self.range()
        if kind in ("number", "integer"):
            return sec.number(key, default, lo=lo, hi=hi, integer=kind == "integer")
        return sec.quantity(key, kind, default, positive=self.positive,
                            nonnegative=self.nonnegative, shape=self.shape, lo=lo, hi=hi)


def _shape_words(shape) -> str:
    if len(shape) == 1:
        return f"a list of {shape[0]} values"
    return f"a list of rows of {shape[-1]} values"
