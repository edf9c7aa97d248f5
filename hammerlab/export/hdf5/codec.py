"""How values become HDF5 objects and back: datasets with units, attributes, and tables.

A table is a list of dict rows stored as one compound dataset (a field per column) with a
``column_units`` attribute (one SI unit per field). Where a row has no value (None), a
column named in ``nullable_columns`` holds NaN (numbers) or "" (strings): an integer or
yes/no column with gaps is stored as float64 (yes/no as 1.0/0.0) and listed in
``integer_columns`` or ``tristate_bool_columns``. `read_table` undoes all of it, so every reader of a table (the
result reader, the review report, the UFF writer) reads it the same way.

Integrity: every dataset carries ``sha256``, the digest of its content (`content_digest`),
and numeric datasets also HDF5's own fletcher32 checksum; the root carries
``attributes_sha256`` over every attribute of the file (`attributes_digest`). A reader
checks both (`checker.verify`), so a flipped byte is reported as a corrupt file.
"""

from __future__ import annotations

import contextlib
import contextvars
import hashlib

import h5py
import numpy as np

__all__ = ["STR", "FILL_INT", "COMPRESS_ABOVE", "DIGEST_ATTR", "ATTRS_DIGEST_ATTR",
           "attr_value", "set_attrs", "compact_datasets", "put_attr", "logging_attributes", "compression", "dataset", "strings", "column_unit", "value_kind",
           "write_table", "read_table", "py", "attrs_dict", "content_digest",
           "attributes_digest", "file_digest"]

DIGEST_ATTR = "sha256"
ATTRS_DIGEST_ATTR = "attributes_sha256"

STR = h5py.string_dtype("utf-8")
FILL_INT = -1
COMPRESS_ABOVE = 1 << 16     # arrays above this many values are stored gzip-compressed
#: (arrays above this many values are compressed, gzip level) of the file being written
_COMPRESSION = contextvars.ContextVar("hammerlab_hdf5_compression",
                                      default=(COMPRESS_ABOVE, 1, "fc"))


@contextlib.contextmanager
def compression(above: int, level: int = 1, kinds: str = "fc"):
    """Within the block, `dataset` compresses arrays of more than ``above`` values whose
    dtype kind is in ``kinds`` (default float and complex) with gzip ``level`` (+ shuffle);
    level 0 stores them uncompressed. A context variable: threads writing other files at
    the same time keep their own."""
    token = _COMPRESSION.set((int(above), int(level), str(kinds)))
    try:
        yield
    finally:
        _COMPRESSION.reset(token)


#: numeric datasets of at most this many bytes are stored compact (in their object header)
#: without fletcher32, in a file being written; 0: never (`compact_datasets`)
_COMPACT = contextvars.ContextVar("hammerlab_hdf5_compact_bytes", default=0)


@contextlib.contextmanager
def compact_datasets(max_bytes: int):
    """Within the block, uncompressed datasets of at most ``max_bytes`` bytes are written
    with HDF5's compact layout: their data sit in the dataset's object header instead of a
    chunk of their own with its index and fletcher32 filter. Only for files whose object
    headers carry HDF5's own checksum (the 1.10 format, libver ``v110``): a flipped byte
    there fails the read as fletcher32 would, and the ``sha256`` attribute still covers
    the content. A test3 frf file has about 90 such datasets; writing them compact took 35 %
    less time than chunked (measured, 135 datasets of 7 values with their attributes)."""
    token = _COMPACT.set(int(max_bytes))
    try:
        yield
    finally:
        _COMPACT.reset(token)


def _storage(data) -> dict:
    """The create_dataset keywords of `dataset` and `write_table` for uncompressed
    ``data``: compact (`compact_datasets`), else chunked with fletcher32; none for an
    empty array, a scalar or variable-length strings (contiguous)."""
    if not (data.size and data.ndim) or data.dtype.kind == "O":
        return {}
    if 0 < data.nbytes <= _COMPACT.get():
        dcpl = h5py.h5p.create(h5py.h5p.DATASET_CREATE)
        dcpl.set_layout(h5py.h5d.COMPACT)
        return {"dcpl": dcpl}
    return {"fletcher32": True, "chunks": True}      # HDF5's own checksum (needs chunks)


#: False: every attribute through h5py's high-level calls (the reference the tests compare
#: the direct path with)
_DIRECT = True


def attr_value(v):
    if isinstance(v, str):
        return v
    if isinstance(v, (list, tuple)) and v and all(isinstance(x, str) for x in v):
        return np.array(list(v), dtype=STR)
    if v is None:
        return np.nan
    return v


#: while a writer logs (`logging_attributes`): object name -> attribute -> its digest bytes
_ATTR_LOG = contextvars.ContextVar("hammerlab_hdf5_attribute_log", default=None)


#: the HDF5 type and space of a text attribute as h5py writes one (a variable-length UTF-8
#: string, scalar), made once
_TEXT_TYPE = h5py.h5t.py_create(STR, logical=True)
_SCALAR = h5py.h5s.create(h5py.h5s.SCALAR)


#: numeric attribute dtype -> (file type, memory type) as h5py's `AttributeManager.create`
#: makes them (`h5t.py_create` logical, and bit for bit)
_NUM_TYPES: dict = {}


def _numeric_types(dtype):
    if dtype.metadata is not None:
        # an h5py-tagged dtype (an enum, say) hashes and compares equal to the plain one:
        # made each time, never cached under the plain dtype's key
        return h5py.h5t.py_create(dtype, logical=True), h5py.h5t.py_create(dtype)
    types = _NUM_TYPES.get(dtype)
    if types is None:
        types = _NUM_TYPES[dtype] = (h5py.h5t.py_create(dtype, logical=True),
                                     h5py.h5t.py_create(dtype))
    return types


def _direct_attribute(value):
    """``(data, file type, memory type, space)`` of an attribute `put_attr` creates itself
    (text, or a number, yes/no or numeric array), as h5py's `AttributeManager.create`
    would make them; None for any other value."""
    if type(value) is str:
        return np.array(value, dtype=STR), _TEXT_TYPE, None, _SCALAR
    if not isinstance(value, (float, int, bool, np.generic, np.ndarray)):
        return None
    data = np.asarray(value, order="C")
    if data.dtype.kind not in "biufc" or data.dtype.fields is not None:
        return None
    ftype, mtype = _numeric_types(data.dtype)
    return data, ftype, mtype, _SCALAR if data.ndim == 0 else h5py.h5s.create_simple(
        data.shape)


def put_attr(obj, key: str, value) -> None:
    """``obj.attrs[key] = value``, noted in the attribute log if one is open.

    Text attributes (most of them: units, quantities, digests) and numeric ones (numbers,
    yes/no, numeric arrays) are created directly with the type and space h5py would give
    them (`_TEXT_TYPE`, `_numeric_types`): the same attribute, the same bytes in the file
    (tested), without h5py's per-call type guessing (a third to a half of the cost of each
    of the ~600 attributes of a test3 frf file). An attribute that already exists, and
    any other value, goes through h5py."""
    direct = _direct_attribute(value) if _DIRECT else None
    if direct is None:
        obj.attrs[key] = value
    else:
        data, ftype, mtype, space = direct
        try:
            attr = h5py.h5a.create(obj.id, key.encode("utf-8"), ftype, space)
        except (OSError, KeyError, ValueError, RuntimeError):   # exists: h5py replaces it
            obj.attrs[key] = value
        else:
            attr.write(data, mtype=mtype)
    log = _ATTR_LOG.get()
    if log is not None:
        log.setdefault(obj.name, {})[key] = _attr_bytes(_as_read(value))


def _as_read(v):
    """What h5py hands back for an attribute written as ``v``: str for a string, else
    the numpy array (scalar) of the value, strings arrays as object arrays of str."""
    if isinstance(v, (str, bytes)):
        return str(v) if isinstance(v, str) else v
    return np.asarray(v)


@contextlib.contextmanager
def logging_attributes():
    """Within the block, `put_attr` (hence `set_attrs`, `dataset`, `write_table`) notes
    the digest bytes of every attribute it writes, so that `attributes_digest` of the file
    written need not read them all back (a third of a reduced file's write time)."""
    log: dict = {}
    token = _ATTR_LOG.set(log)
    try:
        yield log
    finally:
        _ATTR_LOG.reset(token)


def set_attrs(obj, attrs: dict) -> None:
    for k, v in attrs.items():
        put_attr(obj, k, attr_value(v))


def compresses(data: np.ndarray, above: int, level: int, kinds: str) -> bool:
    """Whether `dataset` stores ``data`` gzip-compressed under the settings ``(above,
    level, kinds)`` of `compression` (also what `writer.precompress_run` compresses
    ahead)."""
    return level > 0 and data.size > above and data.dtype.kind in kinds


def dataset(group, name, data, unit: str, quantity: str, *, shuffle: bool = True, **attrs):
    """A dataset with its ``unit`` and ``quantity`` attributes (and any others).

    Compressed arrays get the byte shuffle before gzip unless ``shuffle`` is False: by
    measurement on test3 it saves 12 % on spectra and 17 % on response records, but the
    force records (small quantised noise between the pulses: whole 8-byte values repeat,
    which gzip finds and the shuffle breaks up) take 1.28 MB per run with it, 0.51 MB
    without."""
    data = np.asarray(data)
    if data.dtype.kind == "U":
        data = data.astype(STR)
    above, level, kinds = _COMPRESSION.get()
    if compresses(data, above, level, kinds):
        chunks = (1,) + data.shape[1:] if data.ndim > 1 else True
        kw = dict(compression="gzip", compression_opts=level, shuffle=shuffle, chunks=chunks,
                  fletcher32=True)
    else:
        kw = _storage(data)
    prebuilt = None
    if "compression" in kw and data.ndim > 1:
        from .chunks import precompressed
        prebuilt = precompressed(data, level, shuffle)
    if prebuilt is not None and len(prebuilt) == data.shape[0]:
        # the chunks the filters would make, built while the test ran (`chunks.py`)
        ds = group.create_dataset(name, shape=data.shape, dtype=data.dtype, **kw)
        zero = (0,) * (data.ndim - 1)
        for i, chunk in enumerate(prebuilt):
            ds.id.write_direct_chunk((i,) + zero, chunk)
    else:
        ds = group.create_dataset(name, data=data, **kw)
    put_attr(ds, DIGEST_ATTR, content_digest(data))
    put_attr(ds, "unit", unit)
    put_attr(ds, "quantity", quantity)
    set_attrs(ds, attrs)
    return ds


def strings(values) -> np.ndarray:
    return np.array([str(v) for v in values], dtype=STR)


_UNIT_SUFFIX = (("_hz", "Hz"), ("_pct", "%"), ("_db", "dB"), ("_ms2", "m/s^2"),
                ("_kg", "kg"), ("_s", "s"), ("_m", "m"), ("_n", "N"), ("_v", "V"))


def column_unit(name: str, kind: str, explicit: dict) -> str:
    """A column's unit: given explicitly, or read off its name's unit suffix."""
    if name in explicit:
        return explicit[name]
    if kind in ("str", "bool"):
        return ""
    tokens = name.split("_")
    if "hz" in tokens:
        return "Hz"
    if "pct" in tokens:
        return "%"
    for suffix, unit in _UNIT_SUFFIX:
        if name.endswith(suffix):
            return unit
    return "1"


def value_kind(values) -> str:
    """'str', 'bool', 'int' or 'float' for a column's values (None ignored)."""
    vals = [v for v in values if v is not None]
    if not vals:
        return "float"
    if all(isinstance(v, str) for v in vals):
        return "str"
    if all(isinstance(v, (bool, np.bool_)) for v in vals):
        return "bool"
    if all(isinstance(v, (int, np.integer)) and not isinstance(v, (bool, np.bool_))
           for v in vals):
        return "int"
    if all(isinstance(v, (int, float, np.integer, np.floating)) for v in vals):
        return "float"
    raise TypeError(f"table column of mixed or unsupported types: "
                    f"{sorted({type(v).__name__ for v in vals})}")


_KIND_DTYPE = {"str": STR, "bool": np.bool_, "int": np.int64, "float": np.float64}
_KIND_FILL = {"str": "", "bool": False, "int": FILL_INT, "float": np.nan}


def write_table(group, name, rows, quantity: str, *, columns=None, kinds=None,
                units: dict | None = None):
    """A list of dict rows as a compound dataset (one field per column)."""
    rows = list(rows)
    if columns is None:
        columns = []
        for r in rows:
            columns += [c for c in r if c not in columns]
    kinds = dict(kinds or {})
    for c in columns:
        if c not in kinds:
            kinds[c] = value_kind([r.get(c) for r in rows])
    nullable = [c for c in columns if any(r.get(c) is None for r in rows)]
    if not columns:                      # an empty table of unknown columns
        columns, kinds = ["row"], {"row": "int"}
    # a number or yes/no column with gaps is stored as float64 with NaN where no value, as
    # pandas reads missing numbers (yes/no as 1.0/0.0)
    as_float = [c for c in nullable if kinds[c] in ("int", "bool")]
    dtype = np.dtype([(c, np.float64 if c in as_float else _KIND_DTYPE[kinds[c]])
                      for c in columns])
    data = np.zeros(len(rows), dtype=dtype)
    for c in columns:
        vals = [r.get(c) for r in rows]
        fill = np.nan if c in as_float else _KIND_FILL[kinds[c]]
        data[c] = [fill if v is None else v for v in vals] if rows else []
    ds = group.create_dataset(name, data=data, **_storage(data))
    put_attr(ds, DIGEST_ATTR, content_digest(data))
    put_attr(ds, "unit", "per column, see column_units")
    put_attr(ds, "quantity", quantity)
    put_attr(ds, "column_units", strings(column_unit(c, kinds[c], units or {})
                                         for c in columns))
    put_attr(ds, "nullable_columns", ",".join(nullable))
    put_attr(ds, "integer_columns", ",".join(c for c in as_float if kinds[c] == "int"))
    put_attr(ds, "tristate_bool_columns",
             ",".join(c for c in as_float if kinds[c] == "bool"))
    return ds


def _is_fill(v) -> bool:
    if isinstance(v, str):
        return v == ""
    if isinstance(v, bool):
        return False
    if isinstance(v, int):
        return v == FILL_INT
    return isinstance(v, float) and np.isnan(v)


def read_table(ds) -> tuple:
    """A table written by `write_table` as a tuple of dict rows (None where it had None)."""
    data = ds[()]
    nullable = set(filter(None, str(ds.attrs.get("nullable_columns", "")).split(",")))
    tri = set(filter(None, str(ds.attrs.get("tristate_bool_columns", "")).split(",")))
    ints = set(filter(None, str(ds.attrs.get("integer_columns", "")).split(",")))
    names = data.dtype.names or ()
    if names == ("row",) and len(data) == 0:
        return ()
    out = []
    for rec in data:
        row = {}
        for c in names:
            v = py(rec[c])
            if c in nullable and _is_fill(v):
                v = None
            elif c in tri:
                v = bool(v)
            elif c in ints:
                v = int(v)
            row[c] = v
        out.append(row)
    return tuple(out)


def py(v):
    """An HDF5 value as plain Python (str for bytes, lists for arrays, scalars unboxed)."""
    if isinstance(v, np.ndarray):
        return v.tolist() if v.dtype.kind not in "OS" else [py(x) for x in v]
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, bytes):
        return v.decode("utf-8")
    return v


def attrs_dict(obj) -> dict:
    return {k: py(v) for k, v in obj.attrs.items()}


def _update(h, a: np.ndarray) -> None:
    if a.dtype.kind in "OSU":
        for x in a.ravel():
            h.update((x.encode("utf-8") if isinstance(x, str) else bytes(x)) + b"\0")
    else:
        h.update(np.ascontiguousarray(a).tobytes())


def content_digest(value) -> str:
    """SHA-256 of a dataset's content as written and as read back (strings as UTF-8,
    table fields one after the other, the shape included)."""
    a = np.asarray(value)
    h = hashlib.sha256(repr(a.shape).encode())
    if a.dtype.names:
        for name in a.dtype.names:
            h.update(name.encode() + b"\0")
            _update(h, a[name])
    else:
        _update(h, a)
    return h.hexdigest()


def _attr_bytes(v) -> bytes:
    if isinstance(v, str):
        return b"s" + v.encode("utf-8")
    if isinstance(v, bytes):
        return b"b" + v
    a = np.asarray(v)
    h = hashlib.sha256(a.dtype.kind.encode() + repr(a.shape).encode())
    _update(h, a)
    return b"a" + h.digest()


def attributes_digest(f, log: dict | None = None) -> str:
    """SHA-256 over every attribute of every object of an open file (names sorted), except
    the digest attributes themselves (which the dataset digests cover).

    ``log`` (from `logging_attributes` around the writing of ``f``) gives the attributes
    of the objects it names without reading them back; any object it does not name is
    read. The digest is the same either way (a reader recomputes it by reading)."""
    h = hashlib.sha256()

    def add(name, obj):
        for k in sorted(obj.attrs):
            if k in (ATTRS_DIGEST_ATTR,):
                continue
            h.update(name.encode() + b"@" + k.encode() + b"=" + _attr_bytes(obj.attrs[k]) + b"\n")

    if log is None:
        add("/", f)
        f.visititems(add)
        return h.hexdigest()
    names: list = []
    f.visit(names.append)
    for name in ["/"] + names:
        logged = log.get(name if name == "/" else "/" + name)
        if logged is None:
            add(name, f[name])
            continue
        for k in sorted(logged):
            if k != ATTRS_DIGEST_ATTR:
                h.update(name.encode() + b"@" + k.encode() + b"=" + logged[k] + b"\n")
    return h.hexdigest()


def file_digest(path, offset: int = 512) -> str:
    """SHA-256 of a file's bytes from ``offset`` (after the user block) to the end."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        fh.seek(offset)
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()
