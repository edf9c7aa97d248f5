"""Read a measured FRF set from a universal file (UFF) with pyuff.

`read_uff(path)` reads every dataset with ``pyuff.UFF(path).read_sets()`` (pyuff, MIT,
reads ASCII and binary 58b; hammerlab writes no parser of its own) and keeps:

* **164** (units): the factors that turn the file's length and force into SI (the
  format divides: SI = file value / factor); without a 164 the file is SI and a note
  says so;
* **18** and **2420** (coordinate systems): each system's axes in global axes. Dataset
  18 gives the origin, a point on the local x axis and a point in the local xz plane, in
  its reference system, the xz point on the side of +z (``x = (P_x - O)/|..|``,
  ``y = (P_xz - O) cross x / |..|``, ``z = x cross y``); 2420 gives the 3 x 3 matrix
  whose rows are the local axes and the origin (its fourth row), as SDynPy writes and
  reads it. Cartesian systems only;
* **15** or **2411** (nodes): each node's position, from its definition system to
  global, in m, and its displacement system;
* **82** (trace lines): the node sequences (a 0 lifts the pen);
* **58**, ASCII or 58b: function type 4 (FRF) and 6 (coherence). A response or
  reference direction is in its node's displacement system and is turned into a global
  unit vector; the units from the record's specific data types (numerator acceleration
  12, velocity 11 or displacement 8; denominator force 13 or reaction force 9), its unit
  labels and the 164 factors (`frfset.frf_factor`), converted to accelerance
  (`frfset.to_accelerance`).

Datasets 151 (header) and 55 (shapes) are read and not used (the shapes are identified
from the FRFs); other function types (time records, spectra) are skipped with a note.

What writers get wrong (docs/measured.md): pyuff reads a dataset's values up to its
closing -1, so the header's ``num_pts`` decides (values past it are padding and dropped,
fewer is a cut record), and a 58b byte count that does not match is only noted; an
uneven-abscissa flag on lines even to the six digits E13.5 writes is read as even
(`_even_lines`); an unclosed last dataset, which pyuff drops silently, is refused.

Refused, with one line naming the file and the dataset (its place in the file, its type,
the DOFs): a file pyuff cannot read (the first dataset it cannot read named) or that
holds no dataset, a truncated file, a record cut short of its ``num_pts``, an FRF with a
real ordinate, an unknown unit, a missing reference DOF (load case not 0, or node or
direction 0), a rotational or scalar DOF, a node missing from the node datasets or a
displacement system missing from 18/2420 or not cartesian, a non-uniform abscissa, mixed
frequency axes (`frfset.assemble`).
"""

from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..errors import InputError
from .frfset import Dof, Record, assemble, direction_text, frf_factor, to_accelerance

__all__ = ["read_uff", "is_uff"]

_NUM_TYPES = {12: "acceleration", 11: "velocity", 8: "displacement"}
_DEN_TYPES = (13, 9)
_AVERAGES = re.compile(r"\b(\d+)\s+averages?\b", re.IGNORECASE)


def is_uff(path) -> bool:
    """Whether ``path`` opens like a universal file: its first non-blank line is the
    delimiter ``-1``."""
    try:
        with open(path, "rb") as fh:
            for line in fh:
                if line.strip():
                    return line.strip() == b"-1"
                continue
    except OSError:
        return False
    return False


def _delimiters(raw: bytes) -> int:
    """The number of ``    -1`` delimiter lines, by pyuff's own rule (the six characters
    at a line's start followed by a line end, the file's end or blanks to column 80)."""
    n, at = 0, -1
    while True:
        at = raw.find(b"    -1", at + 1)
        if at < 0:
            return n
        tail = raw[at + 6:at + 80]
        if not tail or tail[:1] in (b"\n", b"\r") or tail == b" " * 74:
            n += 1


def _unreadable(pyuff, file: str) -> str | None:
    """``dataset N (TYPE)`` of the first dataset pyuff cannot read, read one by one
    (only when reading them all failed), or None when the file itself is unreadable."""
    try:
        u = pyuff.UFF(file)
        types = u.get_set_types()
    except Exception:  # pyuff's own exceptions, as above
        return None
    for k, t in enumerate(types):
        try:
            u.read_sets(k)
        except Exception:  # as above
            return f"dataset {k + 1} ({int(t)})"
    return None


def _unit_vector(v, what: str, file: str, where: str) -> np.ndarray:
    v = np.asarray(v, float)
    n = float(np.linalg.norm(v))
    if not np.isfinite(n) or n == 0:
        raise InputError(f"coordinate system with a degenerate {what}", file=file, key=where)
    return v / n


def _systems(sets, file: str, length: float) -> dict:
    """``{system number: (origin (3,) m, R (3, 3) rows local axes)}``, global axes."""
    local: dict = {}
    refs: dict = {}
    for i, s in sets:
        t = s.get("type")
        where = f"dataset {i} ({t})"
        if t == 18:
            for k, num in enumerate(np.atleast_1d(s["cs_num"])):
                if int(np.atleast_1d(s["cs_type"])[k]) != 0:
                    raise InputError(f"coordinate system {int(num)} is not cartesian "
                                     "(type 0)", file=file, key=where)
                o = np.asarray(s["ref_o"][k], float) / length
                x = _unit_vector(np.asarray(s["x_point"][k], float) / length - o, "x axis",
                                 file, where)
                xz = np.asarray(s["xz_point"][k], float) / length - o
                y = _unit_vector(np.cross(xz, x), "xz plane", file, where)
                local[int(num)] = (o, np.vstack([x, y, np.cross(x, y)]))
                refs[int(num)] = int(np.atleast_1d(s["ref_cs_num"])[k])
        elif t == 2420:
            for k, num in enumerate(s["CS_sys_labels"]):
                if int(s["CS_types"][k]) != 0:
                    raise InputError(f"coordinate system {int(num)} is not cartesian "
                                     "(type 0)", file=file, key=where)
                m = np.asarray(s["CS_matrices"][k], float)
                local[int(num)] = (m[3] / length, m[:3])
                refs[int(num)] = 0
    out: dict = {0: (np.zeros(3), np.eye(3))}

    def resolve(num, depth=0):
        if num in out:
            return out[num]
        if num not in local or depth > len(local):
            raise InputError(f"coordinate system {num} is not defined (datasets 18, 2420)",
                             file=file, key="coordinate systems")
        o, R = local[num]
        po, pR = resolve(refs[num], depth + 1)
        out[num] = (po + pR.T @ o, R @ pR)
        return out[num]

    for num in local:
        resolve(num)
    return out


def _nodes(sets, file: str, length: float, systems: dict) -> tuple[dict, dict]:
    """``({node: global position m}, {node: displacement system})``."""
    pos, disp = {}, {}
    for i, s in sets:
        if s.get("type") not in (15, 2411):
            continue
        where = f"dataset {i} ({s['type']})"
        for k, n in enumerate(np.atleast_1d(s["node_nums"])):
            d = int(np.atleast_1d(s["def_cs"])[k])
            if d not in systems:
                raise InputError(f"node {int(n)}: definition system {d} is not in datasets "
                                 "18/2420", file=file, key=where)
            o, R = systems[d]
            p = np.array([s["x"][k], s["y"][k], s["z"][k]], float) / length
            pos[int(n)] = o + R.T @ p
            disp[int(n)] = int(np.atleast_1d(s["disp_cs"])[k])
    return pos, disp


def _dof(node, direction, *, role, pos, disp, systems, file, where) -> Dof:
    node, direction = int(node), int(direction)
    if node <= 0 or direction == 0:
        raise InputError(f"missing {role} DOF (node {node}, direction {direction})",
                         file=file, key=where)
    if abs(direction) > 3:
        raise InputError(f"{role} DOF {node}{direction_text(direction)} is a rotation: "
                         "only translations are read", file=file, key=where)
    if not pos:
        return Dof(node, direction)
    if node not in pos:
        raise InputError(f"{role} node {node} is not in the file's nodes (datasets 15, "
                         "2411)", file=file, key=where)
    cs = disp.get(node, 0)
    if cs not in systems:
        raise InputError(f"node {node}'s displacement system {cs} is not in datasets "
                         "18/2420", file=file, key=where)
    R = systems[cs][1]
    vec = np.sign(direction) * R[abs(direction) - 1]
    return Dof(node, direction, pos[node], vec)


def _label(s, key) -> str:
    v = s.get(key, "")
    return str(v).strip() if v is not None else ""


#: bytes of one value of each ordinate data type (2, 4 real; 5, 6 complex)
_VALUE_BYTES = {2: 4, 4: 8, 5: 8, 6: 16}
#: the relative precision of an abscissa written E13.5 (six significant digits)
_E13_5 = 5e-6


def _values(s, *, file, where, tally):
    """(abscissa, ordinate) of a dataset 58, ``num_pts`` of each (record 7 field 2).

    pyuff reads the values up to the dataset's closing -1 whatever the counts in the
    header say: fewer than ``num_pts`` is a cut record (refused); more are a writer's
    padding of the last line, or line ends after a 58b's bytes, and are dropped (a note).
    A 58b header's byte count that does not match ``num_pts`` is counted for a note."""
    x = np.asarray(s["x"], float)
    data = np.asarray(s["data"])
    n = int(s.get("num_pts", data.size))
    have = min(x.size, data.size)
    if have < n:
        raise InputError(f"{have} values of the {n} its header gives (num_pts): the record "
                         "is cut short", file=file, key=where)
    if have > n or x.size != data.size:
        tally["padding"] = tally.get("padding", 0) + 1
    if int(s.get("binary", 0)):
        size = _VALUE_BYTES.get(int(s.get("ord_data_type", 0)), 0)
        values = 1 if int(s.get("abscissa_spacing", 1)) else 2
        if int(s.get("n_bytes", -1)) != n * size * values:
            tally["byte count"] = tally.get("byte count", 0) + 1
    return x[:n], data[:n]


def _even_lines(x, *, file, where) -> np.ndarray:
    """The lines of a dataset 58 that flags its abscissa uneven (spacing 0, each line's
    frequency written E13.5): evenly spaced to the format's six digits, as many writers
    give an even axis, they are read as ``x0 + k df`` (the least-squares line); else
    refused."""
    if x.size < 2:
        raise InputError("non-uniform abscissa (abscissa spacing 0, too few lines)",
                         file=file, key=where)
    k = np.arange(x.size)
    df, x0 = np.polyfit(k, x, 1)         # least squares: each line is rounded alike
    even = x0 + k * df
    # half a unit in the sixth digit of each line, and a thousandth of a line for the fit
    ulp = _E13_5 * 10.0 ** np.floor(np.log10(np.maximum(np.abs(x), 1e-300)))
    if not df > 0 or np.max(ulp) > 0.05 * df \
            or np.any(np.abs(x - even) > ulp + 1e-3 * df):
        raise InputError("non-uniform abscissa (abscissa spacing 0, uneven lines)",
                         file=file, key=where)
    return even


def _tally_notes(tally) -> list:
    """The notes of what `_values` and `_even_lines` met, one line each."""
    out = []
    if tally.get("uneven flag"):
        out.append(f"{tally['uneven flag']} dataset 58 flag an uneven abscissa (spacing 0) "
                     "whose lines are even to the six digits the format writes: read as "
                     "evenly spaced")
    if tally.get("padding"):
        out.append(f"{tally['padding']} dataset 58 hold values past their header's "
                     "num_pts (padding, or line ends after a 58b's bytes): the first "
                     "num_pts read")
    if tally.get("byte count"):
        out.append(f"{tally['byte count']} dataset 58b give a byte count that does not "
                     "match their num_pts: their values were read to the dataset's end "
                     "and checked against num_pts")
    return out


def _record(i, s, *, units164, pos, disp, systems, file, tally) -> Record | None:
    ftype = int(s.get("func_type", 0))
    rsp = f"{int(s.get('rsp_node', 0))}{direction_text(int(s.get('rsp_dir', 0)))}"
    ref = f"{int(s.get('ref_node', 0))}{direction_text(int(s.get('ref_dir', 0)))}"
    where = f"dataset {i} (58, {rsp} / {ref})"
    if ftype not in (4, 6):
        return None
    if int(s.get("load_case_id", 0)) != 0:
        raise InputError("missing reference DOF: load case is not 0, so the format has no "
                         "reference node (single point excitation is load case 0)",
                         file=file, key=where, value=int(s["load_case_id"]))
    response = _dof(s.get("rsp_node", 0), s.get("rsp_dir", 0), role="response", pos=pos,
                    disp=disp, systems=systems, file=file, where=where)
    reference = _dof(s.get("ref_node", 0), s.get("ref_dir", 0), role="reference", pos=pos,
                     disp=disp, systems=systems, file=file, where=where)
    x, data = _values(s, file=file, where=where, tally=tally)
    if int(s.get("abscissa_spec_data_type", 18)) not in (0, 18):
        raise InputError("the abscissa is not frequency (specific data type "
                         f"{int(s['abscissa_spec_data_type'])}, 18 is frequency)",
                         file=file, key=where)
    if int(s.get("abscissa_spacing", 1)) == 0:
        x = _even_lines(x, file=file, where=where)
        tally["uneven flag"] = tally.get("uneven flag", 0) + 1
    version = int(s.get("ver_num", 0))
    first = _label(s, "id1").split()
    estimator = first[0] if first and first[0] in ("H1", "H2") else ""
    if ftype == 6:
        return Record(where, "coherence", response, reference, version, x,
                      np.real(data).astype(float), estimator)
    if not np.iscomplexobj(data) or int(s.get("ord_data_type", 6)) in (2, 4):
        raise InputError("the FRF's ordinate is real (ordinate data type "
                         f"{int(s.get('ord_data_type', 0))}; an FRF is complex, 5 or 6): a "
                         "magnitude alone cannot be identified", file=file, key=where)
    num = int(s.get("ordinate_spec_data_type", 0))
    den = int(s.get("orddenom_spec_data_type", 0))
    if num not in _NUM_TYPES:
        raise InputError("unknown unit: ordinate specific data type "
                         f"{num} (acceleration 12, velocity 11, displacement 8 are read)",
                         file=file, key=where, value=num)
    if den not in _DEN_TYPES:
        raise InputError("unknown unit: denominator specific data type "
                         f"{den} (force 13 or 9 is read)", file=file, key=where, value=den)
    length, force = units164
    factor = frf_factor(_NUM_TYPES[num], _label(s, "ordinate_axis_units_lab"),
                        _label(s, "orddenom_axis_units_lab"), force / length,
                        where=where, file=file)
    values = to_accelerance(_NUM_TYPES[num], x, data * factor)
    return Record(where, "frf", response, reference, version, x, values, estimator)


def read_uff(path, *, n_averages: int | None = None, processing=None):
    """The `frfset.MeasuredFRFs` of the universal file ``path`` (module doc).

    ``n_averages``: the number of averages behind the FRFs; None: per run (version), a
    count written as ``N averages`` in ID line 2 of all its FRFs (hammerlab's export
    writes it), else unknown (unit weights). A file whose functions are time records (58
    type 1) and no FRF is a set of hammer hits: they go through `timedata.hits_to_frfs`
    with ``processing`` (a `virtual_test.config.ProcessingSpec`; None: the shipped
    tests'). Raises `InputError`."""
    import pyuff
    file = str(path)
    if not Path(path).is_file():
        raise InputError("no such file", file=file)
    with open(file, "rb") as fh:
        delimiters = _delimiters(fh.read())
    if delimiters % 2:
        # pyuff pairs the delimiters and drops an unclosed last dataset without a word
        raise InputError("the file ends inside a dataset (no closing -1): truncated",
                         file=file, key=f"dataset {delimiters // 2 + 1}")
    try:
        raw = pyuff.UFF(file).read_sets()
    except Exception:  # pyuff raises bare Exceptions; their wording is its own
        raise InputError("not a universal file pyuff can read", file=file,
                         key=_unreadable(pyuff, file)) from None
    if isinstance(raw, dict):
        raw = [raw]
    sets = [(i + 1, s) for i, s in enumerate(raw) if isinstance(s, dict) and s.get("type")]
    if not sets:
        raise InputError("no universal-file dataset in the file", file=file)
    notes = []
    u164 = [s for _, s in sets if s["type"] == 164]
    if u164:
        length, force = float(u164[0]["length"]), float(u164[0]["force"])
        if not (np.isfinite(length) and np.isfinite(force) and length > 0 and force > 0):
            i = next(i for i, s in sets if s["type"] == 164)
            raise InputError("unknown unit: length or force factor not a positive number",
                             file=file, key=f"dataset {i} (164)",
                             value=f"{length}, {force}")
    else:
        length, force = 1.0, 1.0
        notes.append("no dataset 164: the file's units are taken as SI (m, N)")
    systems = _systems(sets, file, length)
    pos, disp = _nodes(sets, file, length, systems)
    if not pos:
        notes.append("no node dataset (15, 2411): directions are taken as global")
    lines = []
    for _, s in sets:
        if s["type"] == 82:
            lines.append(tuple(int(n) for n in np.atleast_1d(s["nodes"])))
    time_sets = [(i, s) for i, s in sets if s["type"] == 58 and int(s.get("func_type", 0)) == 1]
    if time_sets and not any(s["type"] == 58 and int(s.get("func_type", 0)) == 4
                             for _, s in sets):
        from .timedata import hits_to_frfs, read_uff_hits, shipped_processing

        def dof_of(node, direction, where):
            return _dof(node, direction, role="response", pos=pos, disp=disp,
                        systems=systems, file=file, where=where)
        tally: dict = {}

        def values_of(s, where):
            x, y = _values(s, file=file, where=where, tally=tally)
            if int(s.get("abscissa_spacing", 1)) == 0:
                x = _even_lines(x, file=file, where=where)
                tally["uneven flag"] = tally.get("uneven flag", 0) + 1
            return x, y
        hits = read_uff_hits(file, time_sets, units164=(length, force), dof_of=dof_of,
                             nodes=pos, notes=notes, values_of=values_of)
        hits = replace(hits, notes=hits.notes + tuple(_tally_notes(tally)))
        return hits_to_frfs(hits, processing or shipped_processing())
    records, skipped, counts, tally = [], {}, {}, {}
    for i, s in sets:
        if s["type"] != 58:
            continue
        r = _record(i, s, units164=(length, force), pos=pos, disp=disp, systems=systems,
                    file=file, tally=tally)
        if r is None:
            ft = int(s.get("func_type", 0))
            skipped[ft] = skipped.get(ft, 0) + 1
            continue
        records.append(r)
        if r.kind == "frf":
            m = _AVERAGES.search(_label(s, "id2"))
            counts.setdefault(r.version, set()).add(int(m.group(1)) if m else None)
    notes.extend(_tally_notes(tally))
    for ft, n in sorted(skipped.items()):
        notes.append(f"{n} dataset 58 of function type {ft} skipped (FRFs are type 4, "
                     "coherence 6)")
    if n_averages is None:
        n_averages = {v: next(iter(c)) for v, c in counts.items()
                      if len(c) == 1 and None not in c}
    return assemble(records, file=file, nodes=pos, trace_lines=lines,
                    n_averages=n_averages, notes=notes)
