"""A hammerlab-impact HDF5 file as a universal file (UFF) for Testlab, ME'scope, pyuff.

`write_uff(h5_path, uff_path)` reads the file written by `hammerlab.export.hdf5.write_result`
through `hammerlab.export.hdf5.read_result` (not the result object: what is exported is
what a reviewer can check) and writes the datasets in the order a Simcenter Testlab
export has them:

* 151, header: model file name (the HDF5 file), description, creating program, dates;
* 164, units: SI (m, N, K);
* 18, coordinate systems: one cartesian system per node, numbered like the node, at the
  node, axes parallel to the global axes (Testlab writes one system per node too);
* 15, nodes: the rigid bodies as nodes 1..4 (their body numbers, at their centre of
  mass at the pose) and the named points as nodes 101, 102, ... in ``/model/points`` order
  (the ``uff_node`` column, `uffnodes.point_nodes`); coordinates in m in the global system
  0, displacement system = the node's own system from dataset 18, colour = body number;
* 2420 and 2411, the same systems and nodes in the form SDynPy reads (it skips 18 and
  15): system 1 is the global system, every node's position is given in it, and each
  node displaces in its own system (`geometry_records`);
* 82, trace lines: one per body, a closed loop through the body's points in point-table
  order (`body_trace_lines`), so a geometry shows wireframes; the writer takes any list of
  `TraceLine` node sequences;
* 55, the model's modes (normal modes, 6 DOF per node: x, y, z translations in the
  mass-normalised unit, rx, ry, rz rotations): at each body node the body's own coordinates,
  at each point node the point's translation ``u + theta x (p - c)`` and the body rotation;
  modal mass 1, viscous damping ratio from the model;
* 55, the identified modes (wide-band method; `identified_modes55`), after the model's:
  complex eigenvalue (analysis type 3, the first-order form modal A and B belong to, and
  the complex type SDynPy reads), one record per mode and reference,
  3 translations per node (complex, displacement), see "Identified modes" below;
* 58, functions at nodal DOFs, for the run average (and with ``runs=True`` for every run):
  per response channel H1 and H2 (function type 4), coherence (6), the response auto
  spectrum Gyy (2) and the cross spectrum Gfy (3), and once the force auto spectrum Gff (2).

Telling the functions apart (dataset 58 record 6 and ID lines 1-5):

* the **function identification number** (record 6 field 2) is unique in the file;
* the **version/sequence number** (field 3) is the run number, 0 for the run average;
* the **load case** (field 4) is 0 for every function: the format reads the reference
  node and direction (fields 8-10) only when the load case is 0 ("single point
  excitation"), so a run number there would cut every FRF off its reference;
* **ID line 1** is the function description that plots show: estimator and DOF pair,
  ``H2 y_stator_top:+Z / y_slider_top:-Z``; dataset 58 has no estimator field, so H1 and
  H2 (both function type 4) are told apart by this line and by ID line 4; **ID line 2**
  names the run (``test3/run_02 (20 averages)`` or ``test3/average ...``), the
  format's "run identification"; **ID line 3** the date and time of the test
  (``DD-MMM-YY HH:MM:SS``); **ID line 4** the definition of the function
  (``H1 = Gfy/Gff ...``); **ID line 5** the test's description;
* the response and reference **entity names** (10 characters) are short DOF labels,
  node and direction (``101+Z``, ``104-Z``), as Testlab writes them.

The run average's H1, H2 and coherence are the HDF5's ``/average`` datasets; its Gff, Gyy
and Gfy are not stored in the file, so they are pooled here from the runs' spectral
densities weighted by their number of averages with `hammerlab.frf.estimators.pool` (the
function that made the stored average H1), and ID line 4 says so.

Units and data characteristics (records 8-11: specific data type, length, force and
temperature exponents, axis label, units label): frequency 18 in Hz; acceleration 12
(m/s^2) and force 13 (N) for the FRF numerator and denominator; coherence general (1)
dimensionless; the spectra are densities whose unit is none of the specific types, so
they are general (1) with their exponents given (the format's Addendum A): Gff N^2/Hz
(force 2), Gyy (m/s^2)^2/Hz (length 2), Gfy N (m/s^2)/Hz (length 1, force 1).

Directions: +X 1, +Y 2, +Z 3, -X -1, -Y -2, -Z -3 (a hammer hitting downwards on the
slider is reference node 104, direction -3). Fixed-width records follow the SDRC/Siemens
universal file descriptions (dataset 58 record 6: 2(I5,I10),2(1X,10A1,I10,I4); record 7:
3I10,3E13.5; records 8-11: I10,3I5,2(1X,20A1); data 4E20.12; 164: I10,20A1,I10 and
3D25.17; 15: 4I10,1P3E13.5; 18: 5I10, 20A2, 1P6E13.5; 82: 3I10, 80A1, 8I10). A number
written in an E field keeps a two-digit exponent: magnitudes below 1e-99 are written as
0, magnitudes of 1e100 or more are refused.

Identified modes (dataset 55, analysis type 3). The identification's model is
``H_oi(s) = sum_r s^2 [R_oir / (s - lambda_r) + conj(R_oir) / (s - conj(lambda_r))]`` (the
accelerance, `identification.lsfd`), with ``R`` the *displacement* (receptance) residues
in m/(N s) and ``lambda_r`` the structure's poles (window removed). In the I-DEAS
convention of a complex mode with shape ``psi`` and modal A ``a_r``, the receptance is
``sum_r psi_o psi_i / (a_r (s - lambda_r)) + c.c.``, and modal B is ``b_r = -lambda_r a_r``
(``lambda_r = -b_r / a_r``). The records written here:

* **modal A** ``a_r = 2 i Im(lambda_r)`` (rad/s): the modal A of a mass-normalised
  (unit modal mass), proportionally damped mode, ``psi^T (2 lambda M + C) psi = 2 i w_d``;
  **modal B** ``-lambda_r a_r``; the **eigenvalue** ``lambda_r`` (rad/s);
* the **data at nodes** of reference ``i`` (ID line 5, I-DEAS Test's form ``4I10``:
  reference node, reference direction, numerator code 8 displacement, denominator code
  13 excitation force; record 7's load case is the reference's number, 1, 2, ...):
  ``u_or = a_r R_oir`` along the response's direction (the global component of the
  response's node; negative for a ``-X/-Y/-Z`` response), 1/kg. This is the *modal
  constant* of the reference: ``phi_o phi_i`` for a mass-normalised real mode (Ewins
  2000, sec. 2.3), and ``u_or / a_r`` is the residue. A test of one reference without its
  driving point cannot split ``u_or`` into ``psi_o psi_i``: the values are the shape as the
  reference sees it (a residue shape), not a shape with its own reference component;
  components the test did not measure are 0.

Another tool rebuilds the FRF of response ``o`` (node, direction ``d``) to the reference
of ID line 5 from the records alone:
``H_oi(w) = (i w)^2 sum_r [u_or / (a_r (i w - lambda_r)) + conj(u_or) / (conj(a_r) (i w -
conj(lambda_r)))]`` with ``u_or = sign(d) r_|d|`` of the node (tests/test_synthesis.py does
it with pyuff): the identified modes' part of the synthesis, without the exponential
window, the residual terms or the background poles (a universal file has no place for
them; the HDF5 file keeps the whole model). The values are E13.5 (six significant
digits).

Binary 58b (``binary=True``): the identifier line ``58b`` carries byte order 1 (little
endian), floating-point format 2 (IEEE 754), 11 ASCII lines and the exact number of data
bytes (8 per real value, 16 per complex value); the 11 ASCII header lines are those of
the ASCII dataset; the data follow as little-endian doubles (real, imaginary, real, ...)
and the closing ``    -1`` follows the last byte directly (UC-SDRL's 58b description).

The writer is formatting only, so pyuff is not a runtime dependency; the tests read the
file back with pyuff and check the bytes themselves.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from .. import __version__
from ..atomic import atomic_path
from ..errors import invalid
from ..frf.estimators import pool

__all__ = ["write_uff", "uff_records", "dof_label", "TraceLine", "body_trace_lines",
           "geometry_records", "dataset2411", "dataset2420", "GLOBAL_CS",
           "AxisSpec", "Function58", "dataset58", "dataset82", "uff_date", "modal_a",
           "dataset55_complex", "identified_modes55",
           "FUNC_AUTO_SPECTRUM", "FUNC_CROSS_SPECTRUM", "FUNC_FRF", "FUNC_COHERENCE"]

_AXIS_OF_CODE = {1: "X", 2: "Y", 3: "Z", 4: "RX", 5: "RY", 6: "RZ"}

# dataset 58 record 6 field 1, function types
FUNC_AUTO_SPECTRUM, FUNC_CROSS_SPECTRUM, FUNC_FRF, FUNC_COHERENCE = 2, 3, 4, 6
# dataset 58 record 7 field 1, ordinate data types
ORD_REAL_DOUBLE, ORD_COMPLEX_DOUBLE = 4, 6
# records 8-11 field 1, specific data types
SDT_UNKNOWN, SDT_GENERAL, SDT_ACCELERATION, SDT_FORCE, SDT_FREQUENCY = 0, 1, 12, 13, 18

ENTITY_CHARS = 10            # record 6 entity names: 10A1
LABEL_CHARS = 20             # records 8-11 axis and units labels: 20A1
LINE_CHARS = 80              # ID lines, 151 text records, 82 identification: 80A1
MAX_TRACE_NODES = 250        # dataset 82 record 1 field 2
E_MIN_ABS = 1e-99            # below: written as 0 (an E field has a two-digit exponent)
E_MAX_ABS = 1e100            # at or above: refused


def dof_label(node: int, direction: int) -> str:
    """Short DOF label for the 10-character entity names of dataset 58 record 6:
    node and signed direction, ``101+Z``, ``104-Z`` (``12+RX`` for a rotation)."""
    if direction == 0 or abs(direction) not in _AXIS_OF_CODE:
        raise invalid("direction code must be +-1..6", value=direction)
    label = f"{node}{'-' if direction < 0 else '+'}{_AXIS_OF_CODE[abs(direction)]}"
    if len(label) > ENTITY_CHARS:
        raise invalid(f"DOF label longer than {ENTITY_CHARS} characters", value=label)
    return label


def uff_date(moment: datetime) -> str:
    """``DD-MMM-YY HH:MM:SS`` in UTC, the universal file's date and time (English month
    abbreviations whatever the locale)."""
    months = ("Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov",
              "Dec")
    m = moment.astimezone(timezone.utc)
    return f"{m.day:02d}-{months[m.month - 1]}-{m.year % 100:02d} {m:%H:%M:%S}"


# ------------------------------------------------------------------ fixed-width fields

def _text(value: str, width: int, *, none_if_empty: bool = True) -> str:
    """``value`` as an A field of ``width`` characters: ASCII ('?' for other characters),
    cut to the width, left-aligned, "NONE" if empty (the format forbids blank ID lines)."""
    s = str(value).encode("ascii", "replace").decode("ascii").replace("\n", " ")
    s = s.strip() or ("NONE" if none_if_empty else "")
    return f"{s[:width]:<{width}}"


def _int(value: int, width: int) -> str:
    s = f"{int(value):{width}d}"
    if len(s) != width:
        raise invalid(f"integer does not fit an I{width} field", value=value)
    return s


def _flush(values) -> np.ndarray:
    """Values for E fields with a two-digit exponent (see the module docstring)."""
    v = np.asarray(values, dtype=float)
    if np.any(np.isfinite(v) & (np.abs(v) >= E_MAX_ABS)):
        raise invalid(f"a value of magnitude >= {E_MAX_ABS:g} does not fit an E field")
    return np.where(np.abs(v) < E_MIN_ABS, 0.0, v)


def _e_fields(values, width: int, decimals: int, per_line: int) -> str:
    """Values in ``per_line`` E fields of ``width`` characters per line (``1P`` scaling:
    one digit before the point)."""
    v = _flush(np.ravel(values))
    fmt = f"{{:{width}.{decimals}E}}"
    cells = [fmt.format(x) for x in v.tolist()]
    return "".join("".join(cells[i:i + per_line]) + "\n"
                   for i in range(0, len(cells), per_line))


def _d25(value: float) -> str:
    """One D25.17 field (dataset 164)."""
    return f"{float(value):25.17E}".replace("E", "D")


def _d25e(value: float) -> str:
    """One 1P D25.16 field written with an ``E`` exponent (Fortran reads either letter;
    SDynPy reads only ``E``), for datasets 2411 and 2420."""
    return f"{_flush([value])[0]:25.16E}"


def _block(number: str, body: str) -> bytes:
    return f"{-1:6d}\n{number:>6}\n{body}{-1:6d}\n".encode("ascii")


# ------------------------------------------------------------------ 151, 164, 18, 15

def dataset151(model_name: str, description: str, created: datetime,
               written: datetime) -> bytes:
    """Dataset 151 (header): model file name, description, creating program, the dates
    the data were created and the universal file was written."""
    prog = f"hammerlab {__version__}"
    c_date, c_time = uff_date(created).split()
    w_date, w_time = uff_date(written).split()
    body = (_text(model_name, LINE_CHARS) + "\n" + _text(description, LINE_CHARS) + "\n"
            + _text(prog, LINE_CHARS) + "\n"
            + f"{c_date:<10}{c_time:<10}{_int(0, 10)}{_int(0, 10)}{_int(0, 10)}\n"
            + f"{c_date:<10}{c_time:<10}\n" + _text(prog, LINE_CHARS) + "\n"
            + f"{w_date:<10}{w_time:<10}\n")
    return _block("151", body)


def dataset164() -> bytes:
    """Dataset 164 (units): SI, metre and newton, kelvin (factors 1, offset 273.15)."""
    body = (f"{_int(1, 10)}{_text('SI - mks (Newton)', 20)}{_int(2, 10)}\n"
            f"{_d25(1.0)}{_d25(1.0)}{_d25(1.0)}\n{_d25(273.15)}\n")
    return _block("164", body)


def dataset18(systems) -> bytes:
    """Dataset 18 (coordinate systems): ``systems`` = (number, name, origin_m) of
    cartesian systems parallel to the global one, or (number, name, origin_m, axes) with
    ``axes`` the rows x, y, z of a rotated system in global axes (a survey point's local
    frame); method 1: origin, a point on +x, a point in the +xz plane, in the global
    system 0."""
    out = []
    for number, name, origin, *axes in systems:
        o = np.asarray(origin, float)
        ax = np.asarray(axes[0], float) if axes else np.eye(3)
        pts = np.concatenate([o, o + ax[0], o + ax[0] + ax[2]])
        out.append(f"{_int(number, 10)}{_int(0, 10)}{_int(0, 10)}{_int(8, 10)}{_int(1, 10)}\n"
                   + _text(name, 40) + "\n" + _e_fields(pts, 13, 5, 6))
    return _block("18", "".join(out))


def dataset15(nodes) -> bytes:
    """Dataset 15 (nodes): ``nodes`` = (node, displacement system, colour, xyz_m),
    coordinates in the global system 0."""
    out = []
    for node, disp_cs, colour, xyz in nodes:
        out.append(f"{_int(node, 10)}{_int(0, 10)}{_int(disp_cs, 10)}{_int(colour, 10)}"
                   + _e_fields(xyz, 13, 5, 3))
    return _block("15", "".join(out))


#: the coordinate system of datasets 2420/2411 every node's position is given in: the
#: global system (identity axes, origin 0), label 1 as I-DEAS and SDynPy number it
GLOBAL_CS = 1


def dataset2420(systems, part_name: str) -> bytes:
    """Dataset 2420 (coordinate systems, the form SDynPy and I-DEAS read): record 1 the
    part UID (1), record 2 the part name, then per system record 3 (label, type 0
    cartesian, colour 8), record 4 its name, records 5-8 the transformation matrix
    1P3D25.16: rows 1-3 the system's x, y, z axes in global axes, row 4 its origin (m).
    ``systems`` = (label, name, axes 3x3 rows x, y, z, origin_m)."""
    out = [_int(1, 10) + "\n" + _text(part_name, LINE_CHARS) + "\n"]
    for label, name, axes, origin in systems:
        rows = np.vstack([np.asarray(axes, float), np.asarray(origin, float)])
        out.append(f"{_int(label, 10)}{_int(0, 10)}{_int(8, 10)}\n"
                   + _text(name, LINE_CHARS) + "\n"
                   + "".join("".join(_d25e(v) for v in row) + "\n" for row in rows))
    return _block("2420", "".join(out))


def dataset2411(nodes) -> bytes:
    """Dataset 2411 (nodes, double precision): record 1 4I10 (node, export/definition
    system, displacement system, colour), record 2 1P3D25.16 (coordinates in the
    definition system, m). ``nodes`` = (node, definition system, displacement system,
    colour, xyz_m)."""
    out = []
    for node, def_cs, disp_cs, colour, xyz in nodes:
        out.append(f"{_int(node, 10)}{_int(def_cs, 10)}{_int(disp_cs, 10)}{_int(colour, 10)}\n"
                   + "".join(_d25e(v) for v in np.asarray(xyz, float)) + "\n")
    return _block("2411", "".join(out))


def geometry_records(nodes, part_name: str) -> list[bytes]:
    """Datasets 18, 15, 2420, 2411 of one geometry. ``nodes`` = (node, name, colour,
    xyz_m, axes) with ``axes`` the rows x, y, z (global axes) of the node's displacement
    system, numbered like the node.

    18 and 15 are what Testlab and older readers take (systems at their node, coordinates
    in the global system 0); 2420 and 2411 what SDynPy takes (it skips 15 and 18): the
    same systems and numbers, plus system `GLOBAL_CS` = the global system, in which 2411
    gives every position. A node numbered `GLOBAL_CS` (a body of a test) must then
    displace along the global axes, and its system sits at the global origin (the origin
    of a displacement system carries no meaning)."""
    systems = []
    for n, name, _, xyz, axes in nodes:
        if int(n) == GLOBAL_CS and not np.allclose(axes, np.eye(3)):
            raise invalid(f"node {GLOBAL_CS} must displace along the global axes", value=n)
        if int(n) != GLOBAL_CS:
            systems.append((n, name, axes, xyz))
    return [dataset18([(n, name, xyz, axes) for n, name, _, xyz, axes in nodes]),
            dataset15([(n, n, colour, xyz) for n, _, colour, xyz, _ in nodes]),
            dataset2420([(GLOBAL_CS, "global", np.eye(3), np.zeros(3)), *systems], part_name),
            dataset2411([(n, GLOBAL_CS, n, colour, xyz) for n, _, colour, xyz, _ in nodes])]


# ------------------------------------------------------------------ 82, trace lines

@dataclass(frozen=True)
class TraceLine:
    """One dataset 82 trace line: a pen through ``nodes`` (a 0 lifts the pen: move to the
    next node without drawing), with an identification line and a colour."""

    number: int
    label: str
    nodes: tuple
    color: int = 0

    def __post_init__(self):
        nodes = tuple(int(n) for n in self.nodes)
        if len(nodes) < 2 or len(nodes) > MAX_TRACE_NODES:
            raise invalid(f"a trace line has 2..{MAX_TRACE_NODES} entries", value=nodes)
        if any(n < 0 for n in nodes) or nodes[0] == 0:
            raise invalid("trace line nodes are > 0 (0 = move), first not 0", value=nodes)
        object.__setattr__(self, "nodes", nodes)


def body_trace_lines(bodies, points) -> tuple:
    """A closed loop per body through its points in point-table order (2 points: one
    segment; fewer: no line), numbered from 1, coloured by body number.

    ``bodies`` and ``points`` are the rows of ``/model/bodies`` and ``/model/points``.
    """
    out = []
    for b in bodies:
        nodes = [int(p["uff_node"]) for p in points if p["body"] == b["name"]]
        if len(nodes) < 2:
            continue
        loop = nodes + [nodes[0]] if len(nodes) > 2 else nodes
        out.append(TraceLine(len(out) + 1, b["label"], tuple(loop), int(b["number"])))
    return tuple(out)


def dataset82(line: TraceLine) -> bytes:
    """Dataset 82 (one trace line): record 1 3I10 (number, entries, colour), record 2 the
    identification, record 3 the entries 8I10 per line."""
    n = line.nodes
    rows = "".join("".join(_int(x, 10) for x in n[i:i + 8]) + "\n"
                   for i in range(0, len(n), 8))
    body = (f"{_int(line.number, 10)}{_int(len(n), 10)}{_int(line.color, 10)}\n"
            + _text(line.label, LINE_CHARS) + "\n" + rows)
    return _block("82", body)


# ------------------------------------------------------------------ 55, modes

def dataset55(ids, mode_n: int, freq_hz: float, zeta: float, node_values) -> bytes:
    """Dataset 55 (one normal mode, 6 DOF per node, real): ID lines, records 6-9
    (structural, normal mode, 6 DOF translation and rotation, displacement, real single,
    6 values), frequency, modal mass 1, viscous and hysteretic damping ratio; then per node
    its number (I10) and 6E13.5."""
    out = [_text(t, LINE_CHARS) + "\n" for t in ids]
    out.append("".join(_int(v, 10) for v in (1, 2, 3, 8, 2, 6)) + "\n")
    out.append("".join(_int(v, 10) for v in (2, 4, 1, mode_n)) + "\n")
    out.append(_e_fields([freq_hz, 1.0, zeta, 0.0], 13, 5, 4))
    for node, vals in node_values:
        out.append(_int(node, 10) + "\n" + _e_fields(vals, 13, 5, 6))
    return _block("55", "".join(out))


#: dataset 55 record 6 of an identified mode: structural, complex eigenvalue (first-order
#: form, modal A and B), 3 DOF global translation, displacement, complex, 3 values per
#: node; ID line 5 codes
MODEL_STRUCTURAL, ANALYSIS_COMPLEX, DATA_3DOF, SDT_DISPLACEMENT = 1, 3, 2, 8
DATA_COMPLEX, SDT_EXCITATION_FORCE = 5, 13


def modal_a(pole_rad_s) -> np.ndarray:
    """Modal A of the identified modes' records: ``2 i Im(lambda)``, rad/s (module doc)."""
    return 2j * np.imag(np.asarray(pole_rad_s, dtype=complex))


def dataset55_complex(ids, mode_n: int, load_case: int, eigenvalue: complex,
                      modal_a_: complex, modal_b_: complex, node_values) -> bytes:
    """Dataset 55 (one complex mode, analysis type 3, 3 translations per node, complex): ID
    lines 1-4 and ``ids[4]`` as written (I-DEAS Test's ``4I10`` reference line, not
    re-aligned), records 6-8 (the eigenvalue, modal A and modal B, rad/s), then per node
    its number (I10) and 3 complex values (6E13.5: real, imaginary, ...)."""
    out = [_text(t, LINE_CHARS) + "\n" for t in ids[:4]]
    out.append(f"{ids[4][:LINE_CHARS]:<{LINE_CHARS}}\n")
    out.append("".join(_int(v, 10) for v in (MODEL_STRUCTURAL, ANALYSIS_COMPLEX,
                                              DATA_3DOF, SDT_DISPLACEMENT, DATA_COMPLEX, 3))
               + "\n")
    out.append("".join(_int(v, 10) for v in (2, 6, load_case, mode_n)) + "\n")
    out.append(_e_fields([eigenvalue.real, eigenvalue.imag, modal_a_.real, modal_a_.imag,
                          modal_b_.real, modal_b_.imag], 13, 5, 6))
    for node, vals in node_values:
        out.append(_int(node, 10) + "\n" + _e_fields(_interleave(np.asarray(vals, complex)),
                                                     13, 5, 6))
    return _block("55", "".join(out))


def identified_modes55(stored, date: str) -> list[bytes]:
    """The identified modes of a stored test as dataset 55 records, one per mode and
    reference (module doc, "Identified modes"): from the pooled FRF's identification
    (``identification/diagram/modes``: its poles and residues, the model its synthesis
    is made of); none with peak picking or without FRFs."""
    ident = stored.identification
    if ident is None or not hasattr(ident, "diagram"):
        return []
    d = ident.diagram
    if getattr(d, "modal_pole_rad_s", None) is not None:
        lam = np.asarray(d.modal_pole_rad_s, complex)
    else:                                   # a file written before the poles were stored
        from ..identification.polymax import modal_to_pole
        lam = modal_to_pole(d.frequency_hz, d.damping_ratio)
    R = np.asarray(d.residues, complex)                       # channels x refs x modes
    resp = [c for c in stored.channels if c["role"] == "response"]
    refs = [c for c in stored.channels if c["role"] == "reference"]
    a = modal_a(lam)
    out = []
    for i, ref in enumerate(refs[:R.shape[1]]):
        id5 = "".join(_int(v, 10) for v in (ref["uff_node"], ref["uff_dir"], SDT_DISPLACEMENT,
                                            SDT_EXCITATION_FORCE))
        for r in range(lam.size):
            nodes: dict = {}
            for c in resp:
                vals = nodes.setdefault(int(c["uff_node"]), np.zeros(3, complex))
                k = abs(int(c["uff_dir"])) - 1
                if vals[k] == 0:            # a second channel on the same axis: the first
                    vals[k] = np.sign(c["uff_dir"]) * a[r] * R[c["index"], i, r]
            fn = abs(lam[r]) / (2 * np.pi)
            zeta = -lam[r].real / abs(lam[r])
            ids = (f"identified mode {r + 1}: {fn:.3f} Hz, damping {100 * zeta:.3f} %",
                   f"{stored.test}, pooled FRF, wide-band identification; ref "
                   f"{ref['dof_id']}",
                   date,
                   "u = A R (residue R, m/(N s)); A = 2i Im(lambda); "
                   "H = sum u/(A(s-lambda)) + c.c.",
                   id5)
            out.append(dataset55_complex(ids, r + 1, i + 1, complex(lam[r]), complex(a[r]),
                                         complex(-lam[r] * a[r]), sorted(nodes.items())))
    return out


# ------------------------------------------------------------------ 58, functions

@dataclass(frozen=True)
class AxisSpec:
    """Data characteristics of one axis (dataset 58 records 8-11, I10,3I5,2(1X,20A1)):
    specific data type, length/force/temperature unit exponents, axis and units labels."""

    data_type: int
    length_exp: int
    force_exp: int
    temp_exp: int
    label: str
    unit: str

    def __post_init__(self):
        for name in ("label", "unit"):
            if len(getattr(self, name)) > LABEL_CHARS:
                raise invalid(f"axis {name} longer than {LABEL_CHARS} characters",
                              value=getattr(self, name))

    def record(self) -> str:
        return (f"{_int(self.data_type, 10)}{_int(self.length_exp, 5)}"
                f"{_int(self.force_exp, 5)}{_int(self.temp_exp, 5)} "
                f"{_text(self.label, LABEL_CHARS)} {_text(self.unit, LABEL_CHARS)}\n")


NO_AXIS = AxisSpec(SDT_UNKNOWN, 0, 0, 0, "NONE", "NONE")
FREQUENCY_AXIS = AxisSpec(SDT_FREQUENCY, 0, 0, 0, "Frequency", "Hz")
COHERENCE_AXIS = AxisSpec(SDT_GENERAL, 0, 0, 0, "Coherence", "1")
# a channel's unit -> (specific data type, length exp, force exp, name, unit label)
_QUANTITY = {"m/s^2": (SDT_ACCELERATION, 1, 0, "Acceleration", "m/s^2"),
             "N": (SDT_FORCE, 0, 1, "Force", "N")}


def _quantity(unit: str):
    try:
        return _QUANTITY[unit]
    except KeyError:
        raise invalid(f"no UFF data characteristics for unit; known: {sorted(_QUANTITY)}",
                      value=unit) from None


def _unit_power(unit: str, p: int) -> str:
    return unit if p == 1 else (f"{unit}^{p}" if "/" not in unit else f"({unit})^{p}")


def amplitude_axis(unit: str) -> AxisSpec:
    """The axis of a channel's own quantity (``m/s^2``: acceleration, ``N``: force)."""
    sdt, le, fe, name, label = _quantity(unit)
    return AxisSpec(sdt, le, fe, 0, name, label)


def auto_spectrum_axis(unit: str) -> AxisSpec:
    """One-sided auto spectral density of a channel: general, exponents doubled."""
    _, le, fe, name, label = _quantity(unit)
    return AxisSpec(SDT_GENERAL, 2 * le, 2 * fe, 0, name, f"{_unit_power(label, 2)}/Hz")


def cross_spectrum_axis(response_unit: str, reference_unit: str) -> AxisSpec:
    """One-sided cross spectral density ``<conj(F) Y>``: general, exponents summed."""
    _, le1, fe1, _, l1 = _quantity(response_unit)
    _, le2, fe2, _, l2 = _quantity(reference_unit)
    return AxisSpec(SDT_GENERAL, le1 + le2, fe1 + fe2, 0, "Cross spectrum",
                    f"{l2} ({l1})/Hz" if "/" in l1 else f"{l2} {l1}/Hz")


@dataclass(frozen=True)
class Function58:
    """Everything one dataset 58 holds but the data: ID lines 1-5, record 6 (function type,
    id, version, load case, response and reference entity/node/direction), the abscissa
    (even spacing: start and increment in its unit) and the four axes (records 8-11)."""

    ids: tuple
    func_type: int
    func_id: int
    version: int
    load_case: int
    response: tuple               # (entity name, node, direction)
    reference: tuple              # (entity name, node, direction)
    abscissa_start: float
    abscissa_step: float
    abscissa: AxisSpec
    ordinate: AxisSpec
    denominator: AxisSpec = NO_AXIS
    z_axis: AxisSpec = NO_AXIS

    def __post_init__(self):
        if len(self.ids) != 5:
            raise invalid("dataset 58 has 5 ID lines", value=self.ids)
        for name, (entity, _, _) in (("response", self.response),
                                     ("reference", self.reference)):
            if len(entity) > ENTITY_CHARS:
                raise invalid(f"{name} entity name longer than {ENTITY_CHARS} characters",
                              value=entity)

    def record6(self) -> str:
        """Record 6, 2(I5,I10),2(1X,10A1,I10,I4): exactly 80 characters."""
        (re_, rn, rd), (fe_, fn, fd) = self.response, self.reference
        return (f"{_int(self.func_type, 5)}{_int(self.func_id, 10)}{_int(self.version, 5)}"
                f"{_int(self.load_case, 10)} {_text(re_, ENTITY_CHARS)}{_int(rn, 10)}"
                f"{_int(rd, 4)} {_text(fe_, ENTITY_CHARS)}{_int(fn, 10)}{_int(fd, 4)}\n")

    def header(self, data) -> str:
        """The 11 ASCII lines after the identifier: ID lines, records 6-11."""
        data = np.asarray(data)
        kind = ORD_COMPLEX_DOUBLE if np.iscomplexobj(data) else ORD_REAL_DOUBLE
        start, step = _flush([self.abscissa_start, self.abscissa_step])
        return ("".join(_text(t, LINE_CHARS) + "\n" for t in self.ids) + self.record6()
                + f"{_int(kind, 10)}{_int(data.size, 10)}{_int(1, 10)}"
                + f"{start:13.5E}{step:13.5E}{0.0:13.5E}\n"
                + self.abscissa.record() + self.ordinate.record()
                + self.denominator.record() + self.z_axis.record())


def _interleave(data) -> np.ndarray:
    """Record 12's value order: real values as they are, complex as real, imaginary, ..."""
    data = np.asarray(data)
    if not np.iscomplexobj(data):
        return data.astype(float).ravel()
    flat = np.empty(2 * data.size)
    flat[0::2], flat[1::2] = data.real.ravel(), data.imag.ravel()
    return flat


def dataset58(function: Function58, data, *, binary: bool = False) -> bytes:
    """One dataset 58 (ASCII, data 4E20.12) or 58b (``binary``: little-endian IEEE
    doubles, the byte count in the identifier line, the closing ``-1`` right after the
    data), real double or complex double, even abscissa."""
    data = np.asarray(data)
    if data.ndim != 1 or data.size == 0:
        raise invalid("dataset 58 data is one non-empty line of values", value=data.shape)
    header = function.header(data)
    values = _interleave(data)
    if not binary:
        return _block("58", header + _e_fields(values, 20, 12, 4))
    raw = values.astype("<f8").tobytes()
    ident = (f"{58:6d}b{_int(1, 6)}{_int(2, 6)}{_int(11, 12)}{_int(len(raw), 12)}"
             f"{_int(0, 6)}{_int(0, 6)}{_int(0, 12)}{_int(0, 12)}")
    return (f"{-1:6d}\n{ident}\n{header}".encode("ascii") + raw
            + f"{-1:6d}\n".encode("ascii"))


# ------------------------------------------------------------------ the file

def _mode_node_values(stored, mode: int):
    """(node, 6 values) of one mode at the body nodes and the point nodes."""
    mdl = stored.model
    phi = mdl["modes"]["shapes"][:, mode]
    bodies = {b["name"]: b for b in mdl["bodies"]}
    index = {b["name"]: i for i, b in enumerate(mdl["bodies"])}
    out = []
    for b in mdl["bodies"]:
        i = index[b["name"]]
        out.append((b["uff_node"], phi[6 * i:6 * i + 6]))
    for p in mdl["points"]:
        b = bodies[p["body"]]
        q = phi[6 * index[p["body"]]:6 * index[p["body"]] + 6]
        r = np.array([p["x_m"] - b["x_m"], p["y_m"] - b["y_m"], p["z_m"] - b["z_m"]])
        out.append((p["uff_node"], np.concatenate([q[:3] + np.cross(q[3:], r), q[3:]])))
    return out


def _written_time() -> datetime:
    """Now, or ``SOURCE_DATE_EPOCH`` when set (reproducible files, as the HDF5 writer)."""
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    return datetime.fromtimestamp(int(epoch) if epoch else time.time(), timezone.utc)


def _function_sets(stored, runs: bool):
    """(version, ID line 2, spectra and FRFs by name, pooled?) per exported set: the run
    average first (version 0; its Gff, Gyy, Gfy pooled from the runs with `pool`), then
    each run (version = run number) if ``runs``. A file of store mode ``summary`` holds no
    FRFs: no sets (the universal file then has the geometry and the model modes only)."""
    if stored.store == "summary" or not stored.average:
        return []
    avg = dict(stored.average)
    n_avg = sum(r.frf.n_averages for r in stored.runs)
    if not all(k in avg for k in ("Gff", "Gyy", "Gfy")):   # files before the average held them
        pooled = pool([r.frf for r in stored.runs])
        avg.update(Gff=pooled.Gff, Gyy=pooled.Gyy, Gfy=pooled.Gfy)
        n_avg = pooled.n_averages
    run_numbers = [r.run for r in stored.runs]
    span = (f"runs {run_numbers[0]}-{run_numbers[-1]}" if len(run_numbers) > 1
            else f"run {run_numbers[0]}")
    out = [(0, f"{stored.test}/average ({span} pooled, {n_avg} averages)", avg, True)]
    if runs:
        for r in stored.runs:
            f = r.frf
            out.append((r.run, f"{stored.test}/run_{r.run:02d} ({f.n_averages} averages)",
                        {"frequency_hz": f.frequency_hz, "H1": f.H1, "H2": f.H2,
                         "coherence": f.coherence, "Gff": f.Gff, "Gyy": f.Gyy,
                         "Gfy": f.Gfy}, False))
    return out


def _set_functions(est, ref, resp, note: str):
    """(name, ID line 4, function type, response DOF, reference DOF, ordinate axis,
    denominator axis, data, DOF text) of one set: the force's Gff, then per response
    channel H1, H2, coherence, Gyy and Gfy."""
    ref_dof = (dof_label(ref["uff_node"], ref["uff_dir"]), ref["uff_node"], ref["uff_dir"])
    gff = auto_spectrum_axis(ref["unit"])
    yield ("Gff", f"Gff one-sided auto spectral density in {gff.unit}{note}",
           FUNC_AUTO_SPECTRUM, ref_dof, ref_dof, gff, NO_AXIS, est["Gff"], ref["dof_id"])
    for c in resp:
        k = c["index"]
        rsp = (dof_label(c["uff_node"], c["uff_dir"]), c["uff_node"], c["uff_dir"])
        pair = f"{c['dof_id']} / {ref['dof_id']}"
        num, den = amplitude_axis(c["unit"]), amplitude_axis(ref["unit"])
        frf_unit = f"({c['unit']})/{ref['unit']}"
        gyy = auto_spectrum_axis(c["unit"])
        gfy = cross_spectrum_axis(c["unit"], ref["unit"])
        yield ("H1", f"H1 = Gfy/Gff in {frf_unit}", FUNC_FRF, rsp, ref_dof, num, den,
               est["H1"][k], pair)
        yield ("H2", f"H2 = Gyy/Gyf in {frf_unit}", FUNC_FRF, rsp, ref_dof, num, den,
               est["H2"][k], pair)
        yield ("Coherence", "coherence = |Gfy|^2/(Gff Gyy)", FUNC_COHERENCE, rsp, ref_dof,
               COHERENCE_AXIS, NO_AXIS, est["coherence"][k], pair)
        yield ("Gyy", f"Gyy one-sided auto spectral density in {gyy.unit}{note}",
               FUNC_AUTO_SPECTRUM, rsp, rsp, gyy, NO_AXIS, est["Gyy"][k], c["dof_id"])
        yield ("Gfy", f"Gfy = <conj(F) Y> one-sided CSD in {gfy.unit}{note}",
               FUNC_CROSS_SPECTRUM, rsp, ref_dof, gfy, NO_AXIS, est["Gfy"][k], pair)


def _functions(stored, runs: bool):
    """(Function58, data) for every exported function, in file order; function ids
    1, 2, ... in that order."""
    description = stored.section_attrs["description"]
    date = uff_date(datetime.fromisoformat(stored.attrs["created_utc"]))
    ref = next(c for c in stored.channels if c["role"] == "reference")
    resp = [c for c in stored.channels if c["role"] == "response"]
    out = []
    for version, what, est, pooled in _function_sets(stored, runs):
        f = np.asarray(est["frequency_hz"])
        start, step = float(f[0]), float(f[1] - f[0])
        note = "; runs pooled by n_averages" if pooled else ""
        for name, definition, ftype, rsp, rdof, ordinate, denominator, data, dofs in \
                _set_functions(est, ref, resp, note):
            if len(definition) > LINE_CHARS:      # ID line 4 is never cut
                raise invalid(f"ID line 4 longer than {LINE_CHARS} characters",
                              value=definition)
            ids = (f"{name} {dofs}", what, date, definition, description)
            out.append((Function58(ids, ftype, len(out) + 1, version, 0, rsp, rdof, start,
                                   step, FREQUENCY_AXIS, ordinate, denominator),
                        np.asarray(data)))
    return out


def uff_records(h5_path, *, runs: bool = False, binary: bool = False, trace_lines=None,
                written: datetime | None = None) -> list[bytes]:
    """The datasets of the universal file of a hammerlab-impact file, each as the bytes
    from its opening ``-1`` to its closing ``-1`` (see the module docstring).

    Parameters
    ----------
    h5_path:
        A file written by `hammerlab.export.hdf5.write_result` (checked on reading).
    runs:
        Also export every run's functions (version number = run number), not only the
        run average.
    binary:
        Functions as binary 58b instead of ASCII 58.
    trace_lines:
        `TraceLine` objects for dataset 82; default `body_trace_lines` of the model.
    written:
        Time the universal file is written (dataset 151); default now, or
        ``SOURCE_DATE_EPOCH`` when set.
    """
    from .hdf5.layout import FORMAT
    from .hdf5.reader import read_result    # the UFF is made from the file, not the result
    s = read_result(h5_path)
    a = s.attrs
    mdl = s.model
    created = datetime.fromisoformat(a["created_utc"])
    blocks = [dataset151(Path(s.path).name,
                         f"{s.test}, {FORMAT}, seed {a['seed']}", created,
                         written or _written_time()),
              dataset164()]
    number = {b["name"]: b["number"] for b in mdl["bodies"]}
    nodes = [(b["uff_node"], b["label"], b["number"], (b["x_m"], b["y_m"], b["z_m"]))
             for b in mdl["bodies"]]
    nodes += [(p["uff_node"], p["name"], number[p["body"]], (p["x_m"], p["y_m"], p["z_m"]))
              for p in mdl["points"]]
    blocks += geometry_records([(n, name, colour, xyz, np.eye(3))
                                for n, name, colour, xyz in nodes], s.test)
    lines = body_trace_lines(mdl["bodies"], mdl["points"]) if trace_lines is None \
        else tuple(trace_lines)
    blocks += [dataset82(t) for t in lines]
    modes = mdl["modes"]
    date = uff_date(created)
    for r, (f, z) in enumerate(zip(modes["frequency_hz"], modes["damping_ratio"])):
        ids = [f"model mode {r + 1}: {modes['label'][r]}",
               f"{s.test} model at the test pose, mass-normalised shapes, 6 DOF per node",
               date, f"hammerlab {__version__}, {FORMAT}, from {Path(s.path).name}",
               "nodes 1-4: bodies (CoM); 101-: points"]
        blocks.append(dataset55(ids, r + 1, float(f), float(z), _mode_node_values(s, r)))
    blocks += identified_modes55(s, date)
    blocks += [dataset58(fn, data, binary=binary) for fn, data in _functions(s, runs)]
    return blocks


def write_uff(h5_path, uff_path, *, runs: bool = False, binary: bool = False,
              trace_lines=None) -> Path:
    """Write the universal file of a hammerlab-impact HDF5 file (atomically, like the
    HDF5 writer); options as `uff_records`."""
    uff_path = Path(uff_path)
    blocks = uff_records(h5_path, runs=runs, binary=binary, trace_lines=trace_lines)
    with atomic_path(uff_path) as tmp:
        with open(tmp, "wb") as fh:
            fh.writelines(blocks)
    return uff_path
