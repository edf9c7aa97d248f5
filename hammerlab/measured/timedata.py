"""Measured hammer hits in: force and response time records through the virtual test's
hit screening, windows and H1/H2 estimator, to a `frfset.MeasuredFRFs`.

Records (`read_uff_hits`): a universal file's datasets 58 of function type 1 (time
response; abscissa time, specific data type 17, evenly spaced). The records of one
version number (record 6, field 3) are one hit: one force record (ordinate specific data
type 13 or 9, its response DOF the hammer's DOF) and one record per response channel
(acceleration 12; in the units of its label or the 164 factors, `frfset.frf_factor`'s
rules, g the standard gravity). Every hit must have the same channels and samples.
NumPy (`read_npz_hits`): ``sample_rate_hz``, ``force_n`` (hits, n), ``response``
(hits, channels, n), ``response_unit`` (an acceleration unit), ``force_dof``,
``response_dofs`` (DOF texts, `frfset.parse_dof`).

Processing (`hits_to_frfs`), the virtual test's own functions with the processing
settings of a test config (``processing``: a `virtual_test.config.ProcessingSpec`; the
shipped tests' by default): double hits rejected (`virtual_test.screening.detect_double_hit`
at the config's threshold); the force and exponential windows
(`frf.windows.force_window` from the record start, `frf.windows.exponential_window`, as
`virtual_test.chain.windows` makes them); H1, H2 and coherence over the accepted hits
(`frf.estimators.h1_h2`, up to ``f_max``). A measured record has no ADC range here, so no
overload is detected: the file's hits are taken as the operator accepted them, less the
double hits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .frfset import Dof, MeasuredFRFs, direction_text, frf_factor

__all__ = ["MeasuredHits", "read_uff_hits", "read_npz_hits", "hits_to_frfs",
           "shipped_processing"]


@dataclass(frozen=True)
class MeasuredHits:
    """Hammer hits read from a file: sample rate (Hz), force (hits, n) N, response (hits,
    channels, n) m/s^2, the hammer's `Dof`, the response `Dof`s, nodes, notes."""

    source: str
    sample_rate_hz: float
    force_n: np.ndarray
    response_ms2: np.ndarray
    reference: Dof
    channels: tuple
    nodes: dict
    notes: tuple = ()


def shipped_processing():
    """The processing settings of the shipped tests (configs/tests/common.yaml)."""
    from ..virtual_test.config import load_test
    return load_test("test3").processing


def _uniform(t, file, where):
    dt = np.diff(t)
    if dt.size < 8 or not np.all(dt > 0) or np.max(np.abs(dt - dt[0])) > 1e-6 * dt[0]:
        raise InputError("non-uniform or too short time axis", file=file, key=where)
    return float(dt[0])


def read_uff_hits(file: str, sets, *, units164, dof_of, nodes, notes,
                  values_of=None) -> MeasuredHits:
    """The hits of a universal file's time records (module doc); ``sets`` the ``(index,
    dataset)`` pairs of its datasets 58 of function type 1, ``dof_of(node, dir, where)``
    the reader's DOF maker and ``values_of(dataset, where)`` its (abscissa, ordinate)
    reader (`uff`: ``num_pts`` values, an uneven-flagged axis that is even to its digits
    made even); None: the dataset's arrays as pyuff gives them."""
    length, force_f = units164
    hits: dict = {}
    dt0 = None
    for i, s in sets:
        rsp = f"{int(s.get('rsp_node', 0))}{direction_text(int(s.get('rsp_dir', 0)))}"
        where = f"dataset {i} (58, time, {rsp})"
        if int(s.get("abscissa_spec_data_type", 17)) not in (0, 17):
            raise InputError("a time record's abscissa must be time (specific data type "
                             "17)", file=file, key=where)
        if values_of is None:
            t, y = np.asarray(s["x"], float), np.asarray(s["data"])
        else:
            t, y = values_of(s, where)
        dt = _uniform(t, file, where)
        if dt0 is None:
            dt0, n0 = dt, t.size
        elif abs(dt - dt0) > 1e-9 * dt0 or t.size != n0:
            raise InputError("its time axis differs from the first record's: mixed "
                             "sampling", file=file, key=where)
        kind = int(s.get("ordinate_spec_data_type", 0))
        dof = dof_of(s.get("rsp_node", 0), s.get("rsp_dir", 0), where)
        label = str(s.get("ordinate_axis_units_lab", "") or "").strip()
        y = np.real(y).astype(float)
        v = int(s.get("ver_num", 0))
        hit = hits.setdefault(v, {"force": None, "resp": {}})
        if kind in (13, 9):
            if hit["force"] is not None:
                raise InputError(f"a second force record in hit {v}", file=file, key=where)
            scale = _force_scale(label, force_f, file, where)
            hit["force"] = (dof, y * scale)
        elif kind == 12:
            scale = frf_factor("acceleration", label, "N" if label else "", 1.0 / length,
                               where=where, file=file)
            hit["resp"][dof.label] = (dof, y * scale)
        else:
            raise InputError(f"unknown unit: ordinate specific data type {kind} (force 13, "
                             "acceleration 12 are read)", file=file, key=where, value=kind)
    return _stack(file, hits, 1.0 / dt0, nodes, notes)


def _force_scale(label, force_factor, file, where) -> float:
    from .frfset import _label_unit
    if not label:
        return 1.0 / force_factor
    u = _label_unit(label)
    if u is None or any(abs(a - b) > 1e-9 for a, b in zip(u[1], (1, 1, -2, 0, 0, 0))):
        raise InputError(f"unknown force unit {label!r}", file=file, key=where, value=label)
    return u[0]


def _stack(file, hits, fs, nodes, notes) -> MeasuredHits:
    order = sorted(hits)
    first = hits[order[0]]
    if first["force"] is None:
        raise InputError(f"hit {order[0]} has no force record (ordinate type 13)", file=file,
                         key=f"version {order[0]}")
    labels = sorted(first["resp"])
    if not labels:
        raise InputError("no response record", file=file, key=f"version {order[0]}")
    force, resp = [], []
    for v in order:
        h = hits[v]
        if h["force"] is None or sorted(h["resp"]) != labels:
            raise InputError("every hit needs the force and the same response channels as "
                             f"hit {order[0]}", file=file, key=f"version {v}")
        if h["force"][0].label != first["force"][0].label:
            raise InputError("the hammer DOF differs between hits (a roving hammer's hits "
                             "are not read yet)", file=file, key=f"version {v}")
        force.append(h["force"][1])
        resp.append([h["resp"][k][1] for k in labels])
    return MeasuredHits(file, fs, np.array(force), np.array(resp), first["force"][0],
                        tuple(first["resp"][k][0] for k in labels), dict(nodes),
                        tuple(notes))


def read_npz_hits(path, arrays: dict, geometry=None) -> MeasuredHits:
    """The hits of a NumPy file (module doc)."""
    from .frfset import _label_unit, parse_dof
    file = str(path)
    for k in ("sample_rate_hz", "force_n", "response", "response_unit", "force_dof",
              "response_dofs"):
        if k not in arrays:
            raise InputError("missing array", file=file, key=k)
    fs = float(arrays["sample_rate_hz"])
    force = np.atleast_2d(np.asarray(arrays["force_n"], float))
    resp = np.asarray(arrays["response"], float)
    if resp.ndim == 2:
        resp = resp[:, None, :]
    dofs = np.atleast_1d(arrays["response_dofs"])
    if resp.shape[0] != force.shape[0] or resp.shape[2] != force.shape[1] \
            or resp.shape[1] != dofs.size or not fs > 0:
        raise InputError(f"response {resp.shape}, force {force.shape} and response_dofs "
                         f"({dofs.size}) do not match", file=file, key="response")
    unit = str(arrays["response_unit"])
    scale = frf_factor("acceleration", unit, "N", 1.0, where="response_unit", file=file) \
        if _label_unit(unit) is not None else None
    if scale is None:
        raise InputError(f"unknown unit {unit!r}", file=file, key="response_unit", value=unit)
    ref = parse_dof(str(arrays["force_dof"]), geometry, file=file, key="force_dof")
    chans = tuple(parse_dof(str(d), geometry, file=file, key=f"response_dofs[{i}]")
                  for i, d in enumerate(dofs))
    return MeasuredHits(file, fs, force, resp * scale, ref, chans, {})


def hits_to_frfs(hits: MeasuredHits, processing) -> MeasuredFRFs:
    """The `frfset.MeasuredFRFs` (with the exponential window it applied) of measured
    hits through the virtual test's screening, windows and H1/H2 (module doc).
    Raises `InputError` when every hit is a double hit."""
    from ..frf.estimators import h1_h2
    from ..frf.windows import exponential_window, force_window
    from ..virtual_test.screening import detect_double_hit
    p = processing
    fs = hits.sample_rate_hz
    n = hits.force_n.shape[1]
    double = detect_double_hit(hits.force_n, fs, p.double_hit_threshold)
    accepted = ~double
    if not accepted.any():
        raise InputError(f"all {double.size} hits are double hits", file=hits.source)
    wf = force_window(n, fs, 0.0, p.force_window_s, p.force_taper_s)
    if p.exponential_tau_s is None:
        wr = np.ones(n)
    else:
        we = exponential_window(n, fs, p.exponential_tau_s, 0.0)
        wf, wr = (wf * we if p.exponential_on_force else wf), we
    est = h1_h2(hits.force_n, hits.response_ms2, fs, wf, wr,
                bandwidth_hz=min(p.f_max_hz * 1.25, fs / 2), use=accepted)
    notes = list(hits.notes) + [
        f"{double.size} hits: {int(accepted.sum())} accepted, {int(double.sum())} double "
        f"hit{'s' if double.sum() != 1 else ''} rejected (no overload screening: the file "
        "has no ADC ranges)"]
    frfs = MeasuredFRFs(source=hits.source, channels=hits.channels, reference=hits.reference,
                        roving_hammer=False, runs=(est,), pooled=est, nodes=hits.nodes,
                        notes=tuple(notes), exp_window_tau_s=p.exponential_tau_s)
    return frfs
