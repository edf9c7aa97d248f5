"""Measured data in: FRF sets from universal files (pyuff), CSV and NumPy files, with a
small geometry YAML, identified by the same chain as a virtual test.

* `uff.read_uff`, `tabular.read_csv`, `tabular.read_npz`: a file to a
  `frfset.MeasuredFRFs` (accelerance in (m/s^2)/N at DOFs with global directions);
  `read_measured` picks the reader by the file's suffix and first line;
* `geometry.load_measured_geometry`: the nodes' positions, frames, bodies and model
  points;
* `timedata`: measured hammer hits (58 type 1, NumPy) through the virtual test's hit
  screening, windows and H1/H2 to an FRF set;
* `identify.identify_measured`: the modes of a measured set through
  `virtual_test.chain.identify` (`hammerlab identify MEASURED.uff`).

docs/measured.md says what is read, what is refused and why.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["read_measured", "is_measured"]

MEASURED_SUFFIXES = (".uff", ".unv", ".csv", ".npz")


def is_measured(path) -> bool:
    """Whether ``path`` is a measured file (`read_measured`), not hammerlab's HDF5."""
    from .uff import is_uff
    p = Path(path)
    return p.suffix.lower() in MEASURED_SUFFIXES or (p.is_file() and is_uff(p))


def read_measured(path, geometry=None, *, n_averages=None, processing=None):
    """The `frfset.MeasuredFRFs` of a measured file: ``.csv`` and ``.npz`` by their
    suffix (with ``geometry``, a `geometry.MeasuredGeometry` or None), anything else as a
    universal file. Time records (hammer hits) go through the virtual test's screening,
    windows and H1/H2 with ``processing`` (`timedata`). Raises `errors.InputError`
    naming the file and record."""
    suffix = Path(path).suffix.lower()
    if suffix == ".csv":
        from .tabular import read_csv
        return read_csv(path, geometry, n_averages=n_averages)
    if suffix == ".npz":
        from .tabular import read_npz
        return read_npz(path, geometry, n_averages=n_averages, processing=processing)
    from .uff import read_uff
    return read_uff(path, n_averages=n_averages, processing=processing)
