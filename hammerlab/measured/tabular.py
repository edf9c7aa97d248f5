"""Read a measured FRF set from a plain CSV or NumPy (.npz) file.

**CSV** (UTF-8, with or without the byte-order mark spreadsheets write): one header
row, then one row per spectral line. The first column is the
frequency, headed ``frequency [Hz]``; then two columns per FRF, its real and imaginary
parts, headed ``RESPONSE/REFERENCE re [UNIT]`` and ``RESPONSE/REFERENCE im [UNIT]``, e.g.
``2+Y/1+Z re [g/N]``; optionally ``RESPONSE/REFERENCE coherence [1]``. A DOF is a node
number and a direction ``+X`` .. ``-Z``. The unit is accelerance (``(m/s^2)/N``,
``g/N``), mobility (``(m/s)/N``) or receptance (``m/N``, ``mm/N``); mobility and
receptance are turned into accelerance (`frfset.to_accelerance`).

**NumPy** (``.npz``): ``frequency_hz`` (n_lines,), ``H`` (n_frf, n_lines) complex,
``response`` and ``reference`` (n_frf,) DOF texts as above, ``unit`` (a text, as above),
optionally ``coherence`` (n_frf, n_lines).

The directions are in each node's frame of the measured geometry (`geometry`: global
axes when it gives none), the positions from it too. Every refusal names the file and
the column or array.
"""

from __future__ import annotations

import csv
import re

import numpy as np

from ..errors import InputError
from .frfset import Record, _label_unit, assemble, frf_factor, parse_dof, to_accelerance

__all__ = ["read_csv", "read_npz"]

_HEAD = re.compile(r"\s*(.+?)/(.+?)\s+(re|im|coherence)\s*\[(.*)\]\s*")
_QUANTITY = {(0.0, 1.0, -2.0): "acceleration", (0.0, 1.0, -1.0): "velocity",
             (0.0, 1.0, 0.0): "displacement"}


def _quantity(unit: str, *, file: str, key: str):
    """(quantity, factor to SI) of an FRF unit (accelerance, mobility, receptance)."""
    u = _label_unit(unit)
    if u is None:
        raise InputError(f"unknown unit {unit!r}", file=file, key=key, value=unit)
    dim = u[1]
    per_force = tuple(a + b for a, b in zip(dim, (1.0, 1.0, -2.0, 0, 0, 0)))
    q = _QUANTITY.get(tuple(per_force[:3])) if all(abs(x) < 1e-9 for x in per_force[3:]) \
        else None
    if q is None:
        raise InputError(f"unit {unit!r} is not an accelerance, mobility or receptance",
                         file=file, key=key, value=unit)
    return q, frf_factor(q, unit, "", 1.0, where=key, file=file)


def _nodes(geometry) -> dict:
    if geometry is None:
        return {}
    return {n: g.at_m for n, g in geometry.nodes.items() if g.at_m is not None}


def read_csv(path, geometry=None, *, n_averages: int | None = None):
    """The `frfset.MeasuredFRFs` of a CSV file (module doc)."""
    file = str(path)
    try:
        # utf-8-sig: a spreadsheet's "CSV UTF-8" starts with a byte-order mark
        with open(path, newline="", encoding="utf-8-sig") as fh:
            rows = list(csv.reader(fh))
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read: {exc.__class__.__name__}", file=file) from None
    if len(rows) < 5:
        raise InputError("a CSV FRF set needs a header row and lines", file=file)
    head = [h.strip() for h in rows[0]]
    if not head or not re.fullmatch(r"frequency\s*\[Hz\]", head[0]):
        raise InputError("the first column must be 'frequency [Hz]'", file=file,
                         key="column 1", value=head[0] if head else "")
    try:
        data = np.array([[float(x) for x in r] for r in rows[1:] if r], float)
    except ValueError:
        raise InputError("every value after the header must be a number", file=file) \
            from None
    if data.shape[1] != len(head):
        raise InputError("rows do not all have the header's columns", file=file)
    f = data[:, 0]
    parts: dict = {}
    for j, h in enumerate(head[1:], start=1):
        key = f"column {j + 1}"
        m = _HEAD.fullmatch(h)
        if not m:
            raise InputError("expected 'RESPONSE/REFERENCE re [UNIT]' (or im, coherence)",
                             file=file, key=key, value=h)
        pair = (m.group(1).strip(), m.group(2).strip())
        parts.setdefault(pair, {})[m.group(3)] = (j, m.group(4).strip(), key)
    records = []
    for (rs, rf), cols in parts.items():
        if "re" not in cols or "im" not in cols:
            raise InputError("an FRF needs both its re and im columns", file=file,
                             key=next(iter(cols.values()))[2], value=f"{rs}/{rf}")
        (jr, unit, key), (ji, unit_i, _) = cols["re"], cols["im"]
        if unit_i != unit:
            raise InputError("re and im columns of one FRF have different units", file=file,
                             key=key, value=f"{unit} / {unit_i}")
        where = f"{key} ({rs}/{rf})"
        rsp = parse_dof(rs, geometry, file=file, key=key)
        ref = parse_dof(rf, geometry, file=file, key=key)
        q, factor = _quantity(unit, file=file, key=key)
        records.append(Record(where, "frf", rsp, ref, 0, f,
                              to_accelerance(q, f, (data[:, jr] + 1j * data[:, ji]) * factor)))
        if "coherence" in cols:
            records.append(Record(where, "coherence", rsp, ref, 0, f,
                                  data[:, cols["coherence"][0]]))
    return assemble(records, file=file, nodes=_nodes(geometry), n_averages=n_averages)


def read_npz(path, geometry=None, *, n_averages: int | None = None, processing=None):
    """The `frfset.MeasuredFRFs` of a NumPy .npz file (module doc); a file of hammer hits
    (``force_n``: `timedata.read_npz_hits`) goes through `timedata.hits_to_frfs` with
    ``processing`` (None: the shipped tests')."""
    file = str(path)
    try:
        z = np.load(path, allow_pickle=False)
        arrays = {k: z[k] for k in z.files}
    except (OSError, ValueError) as exc:
        raise InputError(f"not a NumPy .npz file ({exc.__class__.__name__})", file=file) \
            from None
    if "force_n" in arrays:
        from .timedata import hits_to_frfs, read_npz_hits, shipped_processing
        return hits_to_frfs(read_npz_hits(path, arrays, geometry),
                            processing or shipped_processing())
    for k in ("frequency_hz", "H", "response", "reference", "unit"):
        if k not in arrays:
            raise InputError("missing array", file=file, key=k)
    f = np.asarray(arrays["frequency_hz"], float)
    H = np.atleast_2d(arrays["H"])
    rsp, ref = np.atleast_1d(arrays["response"]), np.atleast_1d(arrays["reference"])
    if H.shape[1] != f.size or rsp.size != H.shape[0] or ref.size != H.shape[0]:
        raise InputError(f"H {H.shape} does not match frequency_hz ({f.size}) and "
                         f"response/reference ({rsp.size}, {ref.size})", file=file, key="H")
    q, factor = _quantity(str(arrays["unit"]), file=file, key="unit")
    coh = arrays.get("coherence")
    records = []
    for i in range(H.shape[0]):
        where = f"H[{i}] ({rsp[i]}/{ref[i]})"
        a = parse_dof(str(rsp[i]), geometry, file=file, key=f"response[{i}]")
        b = parse_dof(str(ref[i]), geometry, file=file, key=f"reference[{i}]")
        records.append(Record(where, "frf", a, b, 0, f, to_accelerance(q, f, H[i] * factor)))
        if coh is not None:
            records.append(Record(where, "coherence", a, b, 0, f, np.asarray(coh)[i]))
    return assemble(records, file=file, nodes=_nodes(geometry), n_averages=n_averages)
