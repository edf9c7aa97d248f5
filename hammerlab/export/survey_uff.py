"""A survey file (``hammerlab-survey/1``) as a universal file: geometry, trace lines, the
FRFs and the identified shapes, for Testlab, ME'scope, pyuff or SDynPy.

`write_survey_uff(h5_path, uff_path)` reads the survey file through
`hdf5.survey.read_survey` (what is exported is what a reviewer can check) and writes, in
a Testlab export's order, with the fixed-width records of `export.uff`:

* 151 header, 164 units (SI);
* 18, one coordinate system per geometry point, numbered like its node, at the point,
  with the point's local frame as its axes (local z the face's outward normal; the
  geometry doc's rule), so that a direction code is the local axis (+1 x .. -3 z);
* 15, the geometry points as nodes 101, 102, ... (``/geometry/points`` order), global
  coordinates at the pose, displacement system = the node's own, colour = body number;
* 2420 and 2411, the same systems and nodes as SDynPy reads them (`uff.geometry_records`:
  system 1 the global system, positions in it);
* 82, the geometry's trace lines (a 0 lifts the pen);
* 55, one record per identified mode: complex eigenvalue (analysis type 3), 3
  translations per node in the node's local system (data characteristic 2, complex
  single), the measured shape (largest component 1, unscaled: modal A and B 0). Only the
  nodes with at least one measured DOF are written (a reader shows the others as
  unknown, not as still); at such a node a local axis the survey did not measure is 0,
  and ID line 4 names the nodes where that is so;
* 58, per output and reference, pooled (version 0), the set a test's file has: H1 and
  H2 (function type 4), coherence (6), the response's Gyy (2), Gfy (3) and the force's
  Gff (2) of the measurement the FRF comes from (repeated for each pair of that
  measurement; a file without H2 and the densities gives H1 and coherence); with
  ``runs=True`` also each run's H1 and coherence (version = run number, ID line 2 names
  the run; the survey file keeps no more of a run); ``binary=True`` writes them as 58b
  (`uff.dataset58`). Response = the accelerometer's DOF, reference = the hammer's (what
  was physically measured; a roving hammer's outputs are its references by
  reciprocity). ID line 1 tells H1 from H2 (same function type), as in a test's file.
"""

from __future__ import annotations

from datetime import datetime
from pathlib import Path

import numpy as np

from .. import __version__
from ..atomic import atomic_path
from ..structure.config import DIRECTIONS
from ..survey.geometry import local_direction_code
from .uff import (COHERENCE_AXIS, FREQUENCY_AXIS, FUNC_AUTO_SPECTRUM, FUNC_COHERENCE,
                  FUNC_CROSS_SPECTRUM, FUNC_FRF, LINE_CHARS, NO_AXIS, Function58, TraceLine,
                  _block, _e_fields, _int, _text, _written_time, amplitude_axis,
                  auto_spectrum_axis, cross_spectrum_axis, dataset58, dataset82, dataset151,
                  dataset164, dof_label, geometry_records, uff_date)

__all__ = ["write_survey_uff", "survey_uff_records", "local_direction_code",
           "dataset55_complex", "measured_nodes"]


def dataset55_complex(ids, mode_n: int, pole_rad_s: complex, node_values) -> bytes:
    """Dataset 55, one complex mode (analysis type 3, complex eigenvalue first order):
    records 6 (structural, type 3, 3 DOF translation, displacement, complex single, 3
    values), 7 (2 integers, 6 reals, load case 1, mode number), 8 (eigenvalue, modal A,
    modal B: real, imaginary), then per node its number (I10) and 3 complex values as
    6E13.5 (real, imaginary, ...)."""
    out = [_text(t, LINE_CHARS) + "\n" for t in ids]
    out.append("".join(_int(v, 10) for v in (1, 3, 2, 8, 5, 3)) + "\n")
    out.append("".join(_int(v, 10) for v in (2, 6, 1, mode_n)) + "\n")
    lam = complex(pole_rad_s)
    out.append(_e_fields([lam.real, lam.imag, 0.0, 0.0, 0.0, 0.0], 13, 5, 6))
    for node, vals in node_values:
        v = np.asarray(vals, complex)
        flat = np.empty(6)
        flat[0::2], flat[1::2] = v.real, v.imag
        out.append(_int(node, 10) + "\n" + _e_fields(flat, 13, 5, 6))
    return _block("55", "".join(out))


def measured_nodes(stored) -> tuple[list, list]:
    """(nodes with at least one measured DOF in ``/geometry/points`` order, those of them
    where a local axis is not measured)."""
    frames = {p["name"]: (p["local_x"], p["local_y"], p["local_z"]) for p in
              stored.geometry["points"]}
    axes: dict = {}
    for d in stored.survey["dofs"]:
        axes.setdefault(d["point"], set()).add(
            abs(local_direction_code(frames[d["point"]], d["direction"])))
    nodes = [int(p["uff_node"]) for p in stored.geometry["points"] if p["name"] in axes]
    partial = [int(p["uff_node"]) for p in stored.geometry["points"]
               if p["name"] in axes and len(axes[p["name"]]) < 3]
    return nodes, partial


def _node_shapes(stored, mode: int):
    """(node, 3 complex values in the node's local frame) of one measured shape at the
    nodes with a measured DOF: each measured DOF's component along the local axis it
    lies on, 0 on a local axis not measured there."""
    pts = stored.geometry["points"]
    dofs = stored.survey["dofs"]
    psi = stored.survey["shapes"]["measured"][:, mode]
    frames = {p["name"]: (p["local_x"], p["local_y"], p["local_z"]) for p in pts}
    vals: dict = {}
    for d, v in zip(dofs, psi):
        code = local_direction_code(frames[d["point"]], d["direction"])
        vals.setdefault(d["point"], np.zeros(3, complex))[abs(code) - 1] += np.sign(code) * v
    return [(int(p["uff_node"]), vals[p["name"]]) for p in pts if p["name"] in vals]


def _partial_text(partial) -> str:
    if not partial:
        return "measured shape, largest 1, unscaled; only nodes with measured DOFs"
    listed = " ".join(str(n) for n in partial)
    text = f"measured shape, largest 1, unscaled; unmeasured axes 0 at {listed}"
    return text if len(text) <= LINE_CHARS else (
        f"measured shape, largest 1, unscaled; unmeasured axes 0 at {len(partial)} nodes")


def _function_sets(sv, runs: bool):
    """(version, run text, functions by name) of the exported sets: the pooled FRFs (H1,
    H2, coherence, Gyy, Gfy, Gff where the file has them), then with ``runs`` each run's
    H1 and coherence (``/survey/runs/run_NN``, what the file keeps of a run)."""
    n_avg = int(sv["frf"]["attrs"]["n_averages"])
    pooled = {k: sv["frf"][k] for k in ("H1", "H2", "coherence", "Gyy", "Gfy", "Gff")
              if k in sv["frf"]}
    out = [(0, f"pooled ({n_avg} averages per FRF)", pooled)]
    if runs:
        names = sorted(k for k in sv["runs"] if k.startswith("run_"))
        for name in names:
            k = int(name.removeprefix("run_"))
            g = sv["runs"][name]
            out.append((k, f"{name} (run {k} of {len(names)})",
                        {"H1": g["H1"], "coherence": g["coherence"]}))
    return out


def _pair_functions(fns, o: int, k: int, rsp, exc, pair: str, acc_id: str, ham_id: str):
    """(name, function type, response, reference, ordinate, denominator, data,
    definition, DOF text) of one DOF pair, in a test UFF's order: H1, H2, coherence, Gyy,
    Gfy, then the force's Gff (repeated per pair: the measurement's own force)."""
    a, n = amplitude_axis("m/s^2"), amplitude_axis("N")
    rows = {
        "H1": (FUNC_FRF, rsp, exc, a, n, "H1 = Gfy/Gff in (m/s^2)/N", pair),
        "H2": (FUNC_FRF, rsp, exc, a, n, "H2 = Gyy/Gyf in (m/s^2)/N", pair),
        "coherence": (FUNC_COHERENCE, rsp, exc, COHERENCE_AXIS, NO_AXIS,
                      "coherence = |Gfy|^2/(Gff Gyy)", pair),
        "Gyy": (FUNC_AUTO_SPECTRUM, rsp, rsp, auto_spectrum_axis("m/s^2"), NO_AXIS,
                "Gyy one-sided auto spectral density in (m/s^2)^2/Hz", f"{acc_id} ({pair})"),
        "Gfy": (FUNC_CROSS_SPECTRUM, rsp, exc, cross_spectrum_axis("m/s^2", "N"), NO_AXIS,
                "Gfy = <conj(F) Y> one-sided CSD in N (m/s^2)/Hz", pair),
        "Gff": (FUNC_AUTO_SPECTRUM, exc, exc, auto_spectrum_axis("N"), NO_AXIS,
                "Gff one-sided auto spectral density in N^2/Hz", f"{ham_id} ({pair})"),
    }
    for name, (ftype, r, e, ordinate, den, definition, dofs) in rows.items():
        if name in fns:
            yield ("Coherence" if name == "coherence" else name, ftype, r, e, ordinate, den,
                   fns[name][o, k], definition, dofs)


def survey_uff_records(h5_path, *, runs: bool = False, binary: bool = False,
                       written: datetime | None = None) -> list[bytes]:
    """The datasets of a survey's universal file (module doc), each as bytes: the pooled
    functions, and with ``runs`` each run's; ``binary``: functions as 58b."""
    from .hdf5.survey import SURVEY_FORMAT, read_survey
    s = read_survey(h5_path)
    a, sv, geo = s.attrs, s.survey, s.geometry
    created = datetime.fromisoformat(a["created_utc"])
    date = uff_date(created)
    blocks = [dataset151(Path(s.path).name, f"{a['survey']}, {SURVEY_FORMAT}, seed {a['seed']}",
                         created, written or _written_time()), dataset164()]
    bodies = {b["name"]: b["number"] for b in s.model["bodies"]}
    pts = geo["points"]
    frame = {p["name"]: (p["local_x"], p["local_y"], p["local_z"]) for p in pts}
    blocks += geometry_records([
        (int(p["uff_node"]), p["name"], bodies[p["body"]], (p["x_m"], p["y_m"], p["z_m"]),
         np.array([DIRECTIONS[x] for x in frame[p["name"]]], float)) for p in pts],
        str(a["survey"]))
    lines: dict = {}
    for row in geo["trace_lines"]:
        lines.setdefault(row["line"], (row["label"], []))[1].append(row["node"])
    blocks += [dataset82(TraceLine(k, label, tuple(nodes), 0))
               for k, (label, nodes) in sorted(lines.items())]
    modes = sv["modes"]
    ident = sv["identification"]["modes"]
    note = _partial_text(measured_nodes(s)[1])
    for r, row in enumerate(modes):
        f = float(row["frequency_hz"])
        z = float(row["damping_ratio"])
        lam = complex(-z * 2 * np.pi * f, 2 * np.pi * f * np.sqrt(max(1 - z * z, 0.0)))
        second = (f"{a['survey']} ({a['method'].replace('_', ' ')}), mean of "
                  f"{int(ident['n_runs'][r])} runs, MPC {float(row['mpc']):.3f}")
        mpd = "" if row.get("mpd_deg") is None else f", MPD {float(row['mpd_deg']):.1f} deg"
        if len(second + mpd) <= 80:                 # an ID line's width: whole, or not at all
            second += mpd
        ids = [f"identified mode {r + 1}: {f:.2f} Hz, {100 * z:.2f} %, {row['label']}",
               second,
               date, note,
               f"hammerlab {__version__}, {SURVEY_FORMAT}, local node frames (dataset 18)"]
        blocks.append(dataset55_complex(ids, r + 1, lam, _node_shapes(s, r)))
    freq = sv["frf"]["frequency_hz"]
    hammer_refs = a["method"] == "roving_accelerometer"
    node_of = {p["name"]: int(p["uff_node"]) for p in pts}
    fid = 0
    for version, run_text, fns in _function_sets(sv, runs):
        what = f"{a['survey']}/{run_text}"
        for o, d in enumerate(sv["dofs"]):
            out_dof = (node_of[d["point"]],
                       local_direction_code(frame[d["point"]], d["direction"]), d["dof_id"])
            for k, ref in enumerate(sv["references"]):
                node = node_of.get(ref["point"], int(ref["uff_node"]))
                code = (local_direction_code(frame[ref["point"]], ref["direction"])
                        if ref["point"] in frame else int(ref["uff_dir"]))
                ref_dof = (node, code, ref["dof_id"])
                # response: the accelerometer; reference: the hammer (what was measured)
                acc, ham = (out_dof, ref_dof) if hammer_refs else (ref_dof, out_dof)
                rsp = (dof_label(acc[0], acc[1]), acc[0], acc[1])
                exc = (dof_label(ham[0], ham[1]), ham[0], ham[1])
                for name, ftype, r, e, ordinate, den, data, definition, dofs in \
                        _pair_functions(fns, o, k, rsp, exc, f"{acc[2]} / {ham[2]}",
                                        acc[2], ham[2]):
                    fid += 1
                    fn = Function58((f"{name} {dofs}", what, date, definition,
                                     str(a.get("description", ""))), ftype, fid, version, 0,
                                    r, e, float(freq[0]), float(freq[1] - freq[0]),
                                    FREQUENCY_AXIS, ordinate, den)
                    blocks.append(dataset58(fn, np.asarray(data), binary=binary))
    return blocks


def write_survey_uff(h5_path, uff_path, *, runs: bool = False, binary: bool = False) -> Path:
    """Write the universal file of a survey file, atomically (options as
    `survey_uff_records`)."""
    uff_path = Path(uff_path)
    blocks = survey_uff_records(h5_path, runs=runs, binary=binary)
    with atomic_path(uff_path) as tmp:
        with open(tmp, "wb") as fh:
            fh.writelines(blocks)
    return uff_path
