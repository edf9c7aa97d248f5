"""``hammerlab identify``'s result as one HDF5 file, layout ``hammerlab-identification/1``
(``identification.h5`` in its output folder; docs/hdf5-layout.md, "The identification
file").

The file follows the conventions of the test file (units and quantities on every dataset,
attribute names ending in their unit, tables with ``column_units``, atomic writes,
``SOURCE_DATE_EPOCH``). Its ``/identification`` group has the layout of a test file's
``/sections/<test>/identification`` (written by the same code,
`writer.write_identification_group`; `reader.read_identification` reads either), with
the selection: ``@selection`` (``auto`` or ``manual``) and, for the user's pick,
``@pick_hz``, ``@poles_file`` and the group ``picks/`` (`identification.manual`). The
rows of modes.csv are the table ``/identification/table``. Paths of other files are
stored relative to this file's folder (no absolute path of the machine).
"""

from __future__ import annotations

import os
from pathlib import Path

import h5py

from ... import __version__
from .codec import attrs_dict, read_table, set_attrs
from .reader import read_identification
from .writer import _creation_time, _table, memory_file, write_identification_group

__all__ = ["IDENTIFICATION_FORMAT", "IDENTIFICATION_FORMAT_NAME", "write_identification_file",
           "read_identification_file"]

IDENTIFICATION_FORMAT_NAME = "hammerlab-identification"
IDENTIFICATION_FORMAT = f"{IDENTIFICATION_FORMAT_NAME}/1"


def _relative(path, base: Path) -> str:
    p = Path(os.path.normpath(Path(path).absolute()))
    try:
        return os.path.relpath(p, base.resolve())
    except ValueError:                  # another drive (Windows)
        return p.name


def write_identification_file(path, ident, *, source, test: str, run_numbers, channels,
                              rows, units: dict, poles_file=None, base=None) -> Path:
    """Write ``ident`` (a `TestIdentification`) re-identified from the test file
    ``source`` to ``path``, atomically; returns the path.

    ``run_numbers`` the number of each run, ``channels`` the response point ids (the
    outputs' order), ``rows`` the modes.csv rows (dicts) with the ``units`` of their
    columns, ``poles_file`` the ``--poles`` file, if any; ``base`` the folder the file
    names them relative to (default: its own; the final one where it is written in a
    staging folder).
    """
    path = Path(path)
    base = Path(base) if base is not None else path.parent
    created, _ = _creation_time()
    with memory_file(path, sealed=False, libver=("earliest", "latest")) as f:
        set_attrs(f, {"format": IDENTIFICATION_FORMAT, "hammerlab_version": __version__,
                      "created_utc": created, "test": test,
                      "source_file": _relative(source, base)})
        g = f.create_group("identification")
        write_identification_group(g, ident, run_numbers, "polymax", list(channels))
        set_attrs(g, {"poles_file": "" if poles_file is None
                      else _relative(poles_file, base)})
        _table(g, "table", rows, units=units)
    return path


def read_identification_file(path):
    """A file of `write_identification_file` as a namespace: ``attrs`` (the root's),
    ``identification`` (`reader.read_identification`, with ``selection`` and ``picks``)
    and ``table`` (the modes.csv rows as dicts)."""
    from types import SimpleNamespace
    with h5py.File(path, "r") as f:
        fmt = f.attrs.get("format")
        if fmt != IDENTIFICATION_FORMAT:
            raise ValueError(f"{path}: not a {IDENTIFICATION_FORMAT} file (format {fmt!r})")
        g = f["identification"]
        return SimpleNamespace(attrs=attrs_dict(f), identification=read_identification(g),
                               table=read_table(g["table"]))
