"""A virtual test as one self-describing HDF5 file, laid out like a Testlab project.

``write_result(result, path)`` writes a `TestResult` to ``path`` (e.g.
``results/test3/test3.h5``); ``read_result(path)`` brings it back as plain arrays, dicts and
tuples; ``check_file`` and ``describe`` serve the review commands. The layout (format
``hammerlab-impact/1``) is documented path by path in ``docs/hdf5-layout.md``:

* ``/`` (attributes): format, version, creation time, seed, the resolved test config and
  the stage config as YAML text (enough to rerun the test exactly);
* ``/model``: M, K, C at the pose (sensor masses included), the modes, DOF labels, the
  bodies, points and added masses as tables;
* ``/sections/<test>``: the test settings as attributes, the channel table, the paper's
  table rows, the summary and comparison tables, the run average and one group per run
  ``runs/run_NN`` with ``time/`` (every hit, rejected ones too), ``frf/`` (H1, H2,
  coherence, spectra and the exact windows), ``peaks`` and ``hits``.

Conventions: every dataset has a ``unit`` attribute (SI; ``"1"`` dimensionless, ``""`` only
for strings and booleans) and a ``quantity`` attribute; tables are compound datasets with a
``column_units`` attribute (one unit per field), strings are UTF-8 variable length, and
attribute names end in their unit (``sample_rate_hz``, ``pretrigger_s``). In a table, a
column named in ``nullable_columns`` holds -1 (integers), NaN (floats) or "" (strings)
where the result had no value (None).

The write is atomic: the file is written under a hidden temporary name in the target
folder, flushed to disk and then renamed over the final name with `os.replace`, so an
interrupted write never leaves a truncated file under the final name and a previous file
there survives until the new one is complete.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

import h5py
import numpy as np
import yaml

from .. import __version__
from ..atomic import atomic_path
from ..errors import InputError

__all__ = [
    "FORMAT",
    "H1_RECIPE",
    "StoredRun",
    "StoredResult",
    "write_result",
    "read_result",
    "check_file",
    "describe",
    "point_nodes",
]

FORMAT_NAME = "hammerlab-impact"
FORMAT_VERSION = 1
FORMAT = f"{FORMAT_NAME}/{FORMAT_VERSION}"

H1_RECIPE = """\
H1 from time/ alone (hammerlab.frf.estimators.h1_h2, Bendat & Piersol 2010 ch. 9):
  a = time/accepted; fs = time@sample_rate_hz; n = samples; dt = 1/fs; T = n dt
  F = dt * rfft(frf/window_force * time/force[a], axis=-1)           (hits, n//2+1), N s
  Y = dt * rfft(frf/window_response * time/response[a], axis=-1)     (hits, ch, n//2+1), (m/s^2) s
  Gff = k (1/T) mean(|F|^2, hits); Gfy = k (1/T) mean(conj(F)[:, None] * Y, hits);
  Gyy = k (1/T) mean(|Y|^2, hits); k = 2 except 1 at DC and (n even) Nyquist
  H1 = Gfy / Gff; H2 = Gyy / conj(Gfy); coherence = |Gfy|^2 / (Gff Gyy)
  keep the lines 0 <= f <= bandwidth_hz: the first len(frf/frequency_hz) lines"""

UFF_POINT_NODE_BASE = 100    # point i (0-based, in /model/points order) is UFF node 101 + i
DIRECTION_CODES = {"X": 1, "Y": 2, "Z": 3}

_STR = h5py.string_dtype("utf-8")
_FILL_INT = -1
_BIG = 1 << 16               # arrays above this many values are stored gzip-compressed


# ----------------------------------------------------------------------------- reading API
@dataclass(frozen=True)
class StoredRun:
    """One run as stored: records, windows, FRF estimate, peaks, hit table."""

    run: int
    force_n: np.ndarray            # hits x samples, N
    response_ms2: np.ndarray       # hits x channels x samples, m/s^2
    accepted: np.ndarray           # bool per hit
    reject_reason: tuple           # str per hit ("" if accepted)
    time_s: np.ndarray             # samples, s from the record start
    window_force: np.ndarray
    window_response: np.ndarray
    frequency_hz: np.ndarray
    H1: np.ndarray                 # channels x lines, (m/s^2)/N
    H2: np.ndarray
    coherence: np.ndarray
    Gff: np.ndarray
    Gyy: np.ndarray
    Gfy: np.ndarray
    n_averages: int
    peaks: tuple                   # per channel: tuple of dicts (Peak fields)
    hits: tuple                    # dicts, HitRow.as_dict()
    attrs: dict


@dataclass(frozen=True)
class StoredResult:
    """Everything a hammerlab-impact file holds, read back without the model code."""

    path: Path
    attrs: dict                    # root attributes
    config: dict                   # the resolved test config (parsed config_yaml)
    stage_config: dict             # the stage config (parsed stage_yaml)
    model: dict                    # M, K, C, dof_labels, dof_units, modes/..., tables
    test: str
    section_attrs: dict
    channels: tuple                # dicts
    paper_table: tuple             # dicts
    average: dict                  # frequency_hz, H1, H2, coherence
    runs: tuple                    # StoredRun
    summary: tuple                 # dicts
    comparison: tuple              # dicts


# ----------------------------------------------------------------------------- helpers
def _attr_value(v):
    if isinstance(v, str):
        return v
    if isinstance(v, (list, tuple)) and v and all(isinstance(x, str) for x in v):
        return np.array(list(v), dtype=_STR)
    if v is None:
        return np.nan
    return v


def _set_attrs(obj, attrs: dict) -> None:
    for k, v in attrs.items():
        obj.attrs[k] = _attr_value(v)


def _dataset(group, name, data, unit: str, quantity: str, **attrs):
    data = np.asarray(data)
    if data.dtype.kind == "U":
        data = data.astype(_STR)
    kw = {}
    if data.size > _BIG and data.dtype.kind in "fc":
        chunks = (1,) + data.shape[1:] if data.ndim > 1 else True
        kw = dict(compression="gzip", compression_opts=1, shuffle=True, chunks=chunks)
    ds = group.create_dataset(name, data=data, **kw)
    ds.attrs["unit"] = unit
    ds.attrs["quantity"] = quantity
    _set_attrs(ds, attrs)
    return ds


def _strings(values) -> np.ndarray:
    return np.array([str(v) for v in values], dtype=_STR)


_UNIT_SUFFIX = (("_hz", "Hz"), ("_pct", "%"), ("_db", "dB"), ("_ms2", "m/s^2"),
                ("_kg", "kg"), ("_s", "s"), ("_m", "m"), ("_n", "N"), ("_v", "V"))


def _column_unit(name: str, kind: str, explicit: dict) -> str:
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


def _kind(values) -> str:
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
    raise TypeError(f"table column of mixed or unsupported types: {sorted({type(v).__name__ for v in vals})}")


_KIND_DTYPE = {"str": _STR, "bool": np.bool_, "int": np.int64, "float": np.float64}
_KIND_FILL = {"str": "", "bool": False, "int": _FILL_INT, "float": np.nan}


def _table(group, name, rows, quantity: str, *, columns=None, kinds=None,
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
            kinds[c] = _kind([r.get(c) for r in rows])
    nullable = [c for c in columns if any(r.get(c) is None for r in rows)]
    if not columns:                      # an empty table of unknown columns
        columns, kinds = ["row"], {"row": "int"}
    # a bool column with gaps is stored as int8: 1 true, 0 false, -1 none
    tri = [c for c in nullable if kinds[c] == "bool"]
    dtype = np.dtype([(c, np.int8 if c in tri else _KIND_DTYPE[kinds[c]]) for c in columns])
    data = np.zeros(len(rows), dtype=dtype)
    for c in columns:
        vals = [r.get(c) for r in rows]
        fill = -1 if c in tri else _KIND_FILL[kinds[c]]
        data[c] = [fill if v is None else v for v in vals] if rows else []
    ds = group.create_dataset(name, data=data)
    ds.attrs["unit"] = "per column, see column_units"
    ds.attrs["quantity"] = quantity
    ds.attrs["column_units"] = _strings(_column_unit(c, kinds[c], units or {})
                                        for c in columns)
    ds.attrs["nullable_columns"] = ",".join(nullable)
    ds.attrs["tristate_bool_columns"] = ",".join(tri)
    return ds


def _is_fill(v) -> bool:
    if isinstance(v, str):
        return v == ""
    if isinstance(v, bool):
        return False
    if isinstance(v, int):
        return v == _FILL_INT
    return isinstance(v, float) and np.isnan(v)


def _read_table(ds) -> tuple:
    data = ds[()]
    nullable = set(filter(None, str(ds.attrs.get("nullable_columns", "")).split(",")))
    tri = set(filter(None, str(ds.attrs.get("tristate_bool_columns", "")).split(",")))
    names = data.dtype.names or ()
    if names == ("row",) and len(data) == 0:
        return ()
    out = []
    for rec in data:
        row = {}
        for c in names:
            v = rec[c]
            if isinstance(v, bytes):
                v = v.decode("utf-8")
            elif isinstance(v, np.bool_):
                v = bool(v)
            elif isinstance(v, np.integer):
                v = int(v)
            elif isinstance(v, np.floating):
                v = float(v)
            if c in tri:
                v = None if v == -1 else bool(v)
            elif c in nullable and _is_fill(v):
                v = None
            row[c] = v
        out.append(row)
    return tuple(out)


def _py(v):
    if isinstance(v, np.ndarray):
        return v.tolist() if v.dtype.kind not in "O" else [str(x) for x in v]
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, bytes):
        return v.decode("utf-8")
    return v


def point_nodes(n_points: int) -> np.ndarray:
    """UFF node numbers of the measurement points: 101, 102, ... in point-table order
    (bodies are nodes 1..4, their body numbers)."""
    return UFF_POINT_NODE_BASE + 1 + np.arange(n_points)


def _dir_code(direction_name: str) -> int:
    """UFF direction code: +X 1, +Y 2, +Z 3, negative for -X, -Y, -Z."""
    sign = -1 if direction_name.startswith("-") else 1
    return sign * DIRECTION_CODES[direction_name.lstrip("+-").upper()]


# ----------------------------------------------------------------------------- writing
def write_result(result, path) -> Path:
    """Write a `TestResult` to an HDF5 file (format `FORMAT`, see docs/hdf5-layout.md).

    Parameters
    ----------
    result:
        `hammerlab.virtual_test.result.TestResult` of `hammerlab.virtual_test.chain.run_test`.
    path:
        The file to write; its folder is created if needed. An existing file there is
        replaced atomically once the new one is complete.

    Returns
    -------
    Path
        The path written.
    """
    path = Path(path)
    with atomic_path(path) as tmp:
        with h5py.File(tmp, "w", libver=("earliest", "latest")) as f:
            _write_root(f, result)
            _write_model(f.create_group("model"), result)
            sec = f.create_group("sections").create_group(result.spec.name)
            _write_section(sec, result)
    return path


def _write_root(f, result) -> None:
    spec = result.spec
    _set_attrs(f, {
        "format": FORMAT,
        "hammerlab_version": __version__,
        "created_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "seed": int(spec.seed),
        "test": spec.name,
        "config_yaml": yaml.safe_dump(spec.resolved, sort_keys=False, allow_unicode=True),
        "config_file": str(spec.file),
        "stage_yaml": yaml.safe_dump(result.stage.config, sort_keys=False, allow_unicode=True),
        "stage_file": str(spec.stage_path),
        "rerun": ("write stage_yaml to stage.yaml and config_yaml to test.yaml with its "
                  "'stage:' key pointing at that file, then: hammerlab run test.yaml"),
        "elapsed_s": float(result.elapsed_s),
    })


def _write_model(g, result) -> None:
    m = result.modes
    asm = m.assembly
    stage = result.stage
    pose = asm.pose_m
    _set_attrs(g, {
        "stage": stage.name, "source": stage.source, "motors": stage.motors,
        "pose_axes": [a.name for a in stage.pose_axes] or [""],
        "pose_m": np.array([float(pose.get(a.name, 0.0)) for a in stage.pose_axes]),
        "n_dof": int(asm.M.shape[0]),
    })
    si = ("; SI by DOF pair: translation rows/columns in m, rotation in rad (dof_units), "
          "rotations about global axes through the body reference point")
    _dataset(g, "M", asm.M, "kg | kg m | kg m^2", "mass matrix, sensor masses included" + si)
    _dataset(g, "K", asm.K, "N/m | N/rad | N m/rad", "stiffness matrix at the pose" + si)
    _dataset(g, "C", m.damping_matrix(), "N s/m | N s/rad | N m s/rad",
             "equivalent viscous damping C = M Phi diag(2 zeta w) Phi^T M" + si)
    labels = stage.dof_labels()
    _dataset(g, "dof_labels", _strings(labels), "", "DOF names <body>.<x|y|z|rx|ry|rz>")
    _dataset(g, "dof_units", _strings("rad" if lab.rsplit(".", 1)[1].startswith("r") else "m"
                                      for lab in labels), "", "unit of each DOF")
    mg = g.create_group("modes")
    _dataset(mg, "frequency_hz", m.frequency_hz, "Hz", "undamped natural frequency")
    _dataset(mg, "damping_ratio", m.damping_ratio, "1",
             "modal damping ratio (modal strain energy)")
    _dataset(mg, "label", _strings(lab.text() for lab in m.labels), "",
             "dominant body and motion by kinetic energy share")
    _dataset(mg, "shapes", m.shapes, "mass-normalised",
             "mode shapes, DOFs x modes, phi^T M phi = I (DOF units: dof_units)")
    _dataset(mg, "kinetic_energy", m.kinetic_energy, "1",
             "kinetic energy share of each DOF, DOFs x modes")
    _dataset(mg, "rigid", np.asarray(m.rigid, bool), "", "rigid-body (mechanism) mode")
    bodies = []
    for i, b in enumerate(stage.bodies):
        ref = stage.reference_m(b.name, pose)
        bodies.append({"number": i + 1, "name": b.name, "label": b.label,
                       "mass_kg": float(b.props.mass_kg), "x_m": float(ref[0]),
                       "y_m": float(ref[1]), "z_m": float(ref[2]), "uff_node": i + 1})
    _table(g, "bodies", bodies, "rigid bodies; x/y/z: reference point (centre of mass) at the pose")
    pts = []
    nodes = point_nodes(len(stage.points))
    for node, (name, p) in zip(nodes, stage.points.items()):
        pos = stage.point_position_m(name, pose)
        pts.append({"name": name, "body": p.body, "x_m": float(pos[0]), "y_m": float(pos[1]),
                    "z_m": float(pos[2]), "description": p.description,
                    "uff_node": int(node)})
    _table(g, "points", pts, "named points; x/y/z: position at the pose, global")
    _table(g, "added_masses",
           [{"name": a.name, "point": a.point, "mass_kg": float(a.mass_kg)}
            for a in stage.added_masses],
           "point masses added to the bodies (the accelerometers)",
           columns=["name", "point", "mass_kg"],
           kinds={"name": "str", "point": "str", "mass_kg": "float"})


def _section_attrs(result) -> dict:
    from ..sensors.accelerometer import SENSORS
    spec = result.spec
    acq, proc, h, s = spec.acquisition, spec.processing, spec.hammer, spec.sensor
    sensor = SENSORS[s.model]
    tau = proc.exponential_tau_s
    return {
        "test": spec.name, "description": spec.description,
        "excitation_point": spec.excitation.point,
        "excitation_direction": spec.excitation.direction_name,
        "excitation_dof_id": spec.excitation.dof_id,
        "response_points": [c.point for c in spec.responses],
        "response_directions": [c.direction_name for c in spec.responses],
        "response_dof_ids": [c.dof_id for c in spec.responses],
        "shows": list(spec.shows) or [""],
        "hammer_model": h.model, "hammer_tip": h.tip,
        "hammer_sensitivity_v_per_n": float(result.force_v_per_n),
        "hammer_range_n": float(h.range_n), "hammer_head_mass_kg": float(h.head_mass_kg),
        "nominal_force_n": float(h.force_n),
        "sensor_model": s.model,
        "sensor_charge_sensitivity_c_per_ms2": float(sensor.charge_sensitivity_c_per_ms2),
        "amplifier_gain_v_per_c": float(s.amplifier_gain_v_per_c),
        "response_sensitivity_v_per_ms2": float(result.response_v_per_ms2),
        "sensor_mass_kg": float(sensor.mass_kg), "sensor_added_mass": bool(s.added_mass),
        "sample_rate_hz": float(result.sample_rate_hz), "n_samples": int(result.n_samples),
        "record_length_s": float(result.n_samples / result.sample_rate_hz),
        "bandwidth_hz": float(acq.bandwidth_hz), "resolution_hz": float(acq.resolution_hz),
        "adc_bits": int(acq.adc_bits),
        "force_range_v": float(result.ranges_v[0]),
        "response_range_v": float(result.ranges_v[1]),
        "range_mode": _range_mode(acq),
        "trigger_level_n": float(acq.trigger_level_n), "pretrigger_s": float(acq.pretrigger_s),
        "runs": int(acq.runs), "hits_per_run": int(acq.hits_per_run),
        "force_window_s": float(proc.force_window_s), "force_taper_s": float(proc.force_taper_s),
        "exponential_tau_s": float("nan") if tau is None else float(tau),
        "exponential_on_force": bool(proc.exponential_on_force),
        "noise_force_n": float(spec.noise_force_n),
        "noise_response_ms2": float(spec.noise_response_ms2),
    }


def _range_mode(acq) -> str:
    """'auto' (both channels autoranged), 'fixed', or per channel."""
    f = "auto" if acq.force_range_v is None else "fixed"
    r = "auto" if acq.response_range_v is None else "fixed"
    return f if f == r else f"force {f}, response {r}"


def _comparison_rows(result) -> tuple:
    """`result.comparison`, or if the chain left it empty, the summary rows with a table
    partner (what summary.csv calls the comparison)."""
    if result.comparison:
        return tuple(result.comparison)
    return tuple(r for r in result.summary if r.get("table_row") is not None)


def _write_section(sec, result) -> None:
    from ..comparison.table import load_table
    spec = result.spec
    _set_attrs(sec, _section_attrs(result))
    dof_ids = [c.dof_id for c in spec.responses]
    stage = result.stage
    node_of = dict(zip(stage.points, (int(n) for n in point_nodes(len(stage.points)))))
    _table(sec, "channels", [
        {"index": i, "dof_id": c.dof_id, "point": c.point, "direction": c.direction_name,
         "role": "response", "uff_node": node_of[c.point], "uff_dir": _dir_code(c.direction_name),
         "transducer": spec.sensor.model,
         "sensitivity_v_per_unit": float(result.response_v_per_ms2), "unit": "m/s^2"}
        for i, c in enumerate(spec.responses)] + [
        {"index": -1, "dof_id": spec.excitation.dof_id, "point": spec.excitation.point,
         "direction": spec.excitation.direction_name, "role": "reference",
         "uff_node": node_of[spec.excitation.point],
         "uff_dir": _dir_code(spec.excitation.direction_name),
         "transducer": spec.hammer.model,
         "sensitivity_v_per_unit": float(result.force_v_per_n), "unit": "N"}],
        "measurement channels (responses in data order, index -1: the force reference)",
        units={"sensitivity_v_per_unit": "V/N or V/(m/s^2): V per the channel's unit"})
    table = load_table(spec.table_path)
    rows = spec.table_rows
    _table(sec, "paper_table", [
        {"row": t.row, "simulation_hz": t.simulation_hz, "experiment_hz": t.experiment_hz,
         "shape": " ".join(t.shape), "shape_text": t.shape_text}
        for t in table if rows is None or t.row in rows],
        f"the paper's modal table rows this test is compared with ({Path(spec.table_path).name})")
    summary = tuple(result.summary)
    summary_kinds = {}
    if summary:
        cols = []
        for r in summary:
            cols += [c for c in r if c not in cols]
        summary_kinds = {c: _kind([r.get(c) for r in summary]) for c in cols}
    _table(sec, "summary", summary, "modes seen across the runs (summary.csv)")
    comp = _comparison_rows(result)
    same = comp and all(set(r) <= set(summary_kinds) for r in comp)
    _table(sec, "comparison", comp, "summary rows with a table partner (the comparison)",
           columns=list(summary_kinds) if same else None,
           kinds=summary_kinds if same else None)
    H1, H2, coh = result.mean_frf()
    avg = sec.create_group("average")
    _set_attrs(avg, {"n_runs": len(result.runs), "reference": spec.excitation.dof_id,
                     "channels": dof_ids})
    _dataset(avg, "frequency_hz", result.frequency_hz, "Hz", "spectral lines")
    _dataset(avg, "H1", H1, "(m/s^2)/N", "accelerance H1, all runs pooled (their averaged spectra averaged again)")
    _dataset(avg, "H2", H2, "(m/s^2)/N", "accelerance H2, all runs pooled")
    _dataset(avg, "coherence", coh, "1", "ordinary coherence of all runs pooled")
    runs = sec.create_group("runs")
    for run in result.runs:
        _write_run(runs.create_group(f"run_{run.run:02d}"), run, result, dof_ids)


def _write_run(g, run, result, dof_ids) -> None:
    spec = result.spec
    fs = float(result.sample_rate_hz)
    ref = spec.excitation.dof_id
    _set_attrs(g, {"run": int(run.run), "n_hits": int(len(run.hits)),
                   "n_accepted": int(np.sum(run.accepted))})
    t = g.create_group("time")
    _set_attrs(t, {"sample_rate_hz": fs, "pretrigger_s": float(spec.acquisition.pretrigger_s),
                   "trigger_level_n": float(spec.acquisition.trigger_level_n)})
    n = run.force_n.shape[-1]
    _dataset(t, "time_s", np.arange(n) / fs, "s", "time from the record start (trigger at pretrigger_s)")
    _dataset(t, "force", run.force_n, "N", "hammer force, hits x samples (every hit)",
             channel=ref, transducer=spec.hammer.model,
             sensitivity_v_per_n=float(result.force_v_per_n))
    _dataset(t, "response", run.response_ms2, "m/s^2",
             "acceleration, hits x channels x samples (every hit)",
             channels=dof_ids, transducer=spec.sensor.model,
             sensitivity_v_per_ms2=float(result.response_v_per_ms2))
    _dataset(t, "accepted", np.asarray(run.accepted, bool), "", "hit accepted into the average")
    _dataset(t, "reject_reason", _strings(h.reason for h in run.hits), "",
             "why a hit was rejected ('' if accepted)")
    est = run.frf
    fg = g.create_group("frf")
    _set_attrs(fg, {"estimator": "hammerlab.frf.estimators.h1_h2", "recipe": H1_RECIPE,
                    "n_averages": int(est.n_averages),
                    "bandwidth_hz": float(spec.acquisition.bandwidth_hz),
                    "reference": ref, "channels": dof_ids})
    _dataset(fg, "frequency_hz", est.frequency_hz, "Hz", "spectral lines 0..bandwidth")
    _dataset(fg, "H1", est.H1, "(m/s^2)/N", "accelerance H1 = Gfy/Gff, channels x lines")
    _dataset(fg, "H2", est.H2, "(m/s^2)/N", "accelerance H2 = Gyy/Gyf, channels x lines")
    _dataset(fg, "coherence", est.coherence, "1", "ordinary coherence, channels x lines")
    _dataset(fg, "Gff", est.Gff, "N^2/Hz", "force auto spectral density, one-sided")
    _dataset(fg, "Gyy", est.Gyy, "(m/s^2)^2/Hz", "response auto spectral densities, one-sided")
    _dataset(fg, "Gfy", est.Gfy, "N (m/s^2)/Hz", "cross spectral densities <conj(F) Y>, one-sided")
    _dataset(fg, "window_force", run.window_force, "1", "window applied to the force records")
    _dataset(fg, "window_response", run.window_response, "1",
             "window applied to the response records")
    peak_fields = ["channel_index", "channel"] + [f.name for f in _peak_fields(run)]
    rows = []
    for c, peaks in enumerate(run.peaks):
        for p in peaks:
            d = dataclasses.asdict(p)
            rows.append({"channel_index": c, "channel": dof_ids[c], **d})
    kinds = {"channel_index": "int", "channel": "str"}
    kinds.update({f.name: ("int" if f.type in ("int", int) else "float")
                  for f in _peak_fields(run)})
    _table(g, "peaks", rows, "picked and refined peaks per channel",
           columns=peak_fields, kinds=kinds,
           units={"magnitude": "(m/s^2)/N", "line_index": "1"})
    hit_rows = [h.as_dict() for h in run.hits]
    _table(g, "hits", hit_rows, "every hit: acceptance and why (HitRow)",
           units={"trigger_shift_samples": "1"})


def _peak_fields(run):
    from ..identification.peaks import Peak
    return dataclasses.fields(Peak)


# ----------------------------------------------------------------------------- checking
def check_file(path) -> Path:
    """Raise `InputError` unless ``path`` is a readable hammerlab-impact HDF5 file of a
    version this code reads."""
    p = Path(path)
    if not p.exists():
        raise InputError("no such file", file=str(p))
    if p.is_dir():
        raise InputError("is a folder, not an HDF5 file", file=str(p))
    try:
        ok = h5py.is_hdf5(p)
    except OSError as exc:
        raise InputError(f"cannot read: {exc}", file=str(p)) from None
    if not ok:
        raise InputError("not an HDF5 file", file=str(p))
    try:
        with h5py.File(p, "r") as f:
            fmt = f.attrs.get("format")
            fmt = fmt.decode() if isinstance(fmt, bytes) else fmt
            if not isinstance(fmt, str) or not fmt.startswith(FORMAT_NAME + "/"):
                raise InputError(f"an HDF5 file of another layout; expected the root attribute "
                                 f"format = '{FORMAT}'", file=str(p), key="/@format",
                                 value=fmt, has_value=True)
            version = fmt.split("/", 1)[1]
            if version != str(FORMAT_VERSION):
                raise InputError(f"layout version not supported by hammerlab {__version__} "
                                 f"(reads {FORMAT})", file=str(p), key="/@format", value=fmt)
            if "sections" not in f or "model" not in f or len(f["sections"]) != 1:
                raise InputError("incomplete hammerlab-impact file: expected /model and one "
                                 "/sections/<test>", file=str(p))
    except OSError as exc:
        raise InputError(f"cannot read the HDF5 file: {exc}", file=str(p)) from None
    return p


# ----------------------------------------------------------------------------- reading
def _attrs(obj) -> dict:
    return {k: _py(v) for k, v in obj.attrs.items()}


def read_result(path) -> StoredResult:
    """Read a file written by `write_result` back into arrays, dicts and tuples.

    Arrays come back bit for bit; tables as tuples of dicts (None where the result had
    None); ``config``/``stage_config`` are the parsed YAML attributes.
    """
    p = check_file(path)
    with h5py.File(p, "r") as f:
        attrs = _attrs(f)
        g = f["model"]
        model = {"attrs": _attrs(g)}
        for k in ("M", "K", "C"):
            model[k] = g[k][()]
        for k in ("dof_labels", "dof_units"):
            model[k] = tuple(g[k].asstr()[()])
        mg = g["modes"]
        model["modes"] = {k: (tuple(mg[k].asstr()[()]) if k == "label" else mg[k][()])
                          for k in mg}
        for k in ("bodies", "points", "added_masses"):
            model[k] = _read_table(g[k])
        test = next(iter(f["sections"]))
        sec = f["sections"][test]
        avg = {k: sec["average"][k][()] for k in sec["average"]}
        runs = []
        for name in sorted(sec["runs"]):
            rg = sec["runs"][name]
            t, fr = rg["time"], rg["frf"]
            peaks_rows = _read_table(rg["peaks"])
            n_ch = fr["H1"].shape[0]
            peaks = tuple(tuple({k: v for k, v in r.items()
                                 if k not in ("channel_index", "channel")}
                                for r in peaks_rows if r["channel_index"] == c)
                          for c in range(n_ch))
            runs.append(StoredRun(
                run=int(rg.attrs["run"]), force_n=t["force"][()],
                response_ms2=t["response"][()], accepted=t["accepted"][()],
                reject_reason=tuple(t["reject_reason"].asstr()[()]), time_s=t["time_s"][()],
                window_force=fr["window_force"][()], window_response=fr["window_response"][()],
                frequency_hz=fr["frequency_hz"][()], H1=fr["H1"][()], H2=fr["H2"][()],
                coherence=fr["coherence"][()], Gff=fr["Gff"][()], Gyy=fr["Gyy"][()],
                Gfy=fr["Gfy"][()], n_averages=int(fr.attrs["n_averages"]), peaks=peaks,
                hits=_read_table(rg["hits"]),
                attrs={**_attrs(rg), "time": _attrs(t), "frf": _attrs(fr)}))
        return StoredResult(
            path=p, attrs=attrs, config=yaml.safe_load(attrs["config_yaml"]),
            stage_config=yaml.safe_load(attrs["stage_yaml"]), model=model, test=test,
            section_attrs=_attrs(sec), channels=_read_table(sec["channels"]),
            paper_table=_read_table(sec["paper_table"]), average=avg, runs=tuple(runs),
            summary=_read_table(sec["summary"]), comparison=_read_table(sec["comparison"]))


# ----------------------------------------------------------------------------- inspect
def _shape_text(shape) -> str:
    return " x ".join(str(s) for s in shape) if shape else "scalar"


def _dtype_text(ds) -> str:
    dt = ds.dtype
    if dt.names:
        return f"table[{', '.join(dt.names)}]"
    if h5py.check_string_dtype(dt):
        return "string"
    return str(dt)


def _settings_lines(f, name: str) -> list[str]:
    a = f.attrs
    s = f["sections"][name].attrs
    lines = [f"{name}: {s['description']}"]
    resp = ", ".join(str(x) for x in s["response_dof_ids"])
    lines += [
        f"  excitation   {s['excitation_dof_id']}   {s['hammer_model']}, {s['hammer_tip']} tip, "
        f"{1e3 * s['hammer_sensitivity_v_per_n']:.4g} mV/N, range {s['hammer_range_n']:.4g} N",
        f"  responses    {resp}   {s['sensor_model']}, "
        f"{1e12 * s['sensor_charge_sensitivity_c_per_ms2']:.4g} pC/(m/s^2), "
        f"{1e3 * s['response_sensitivity_v_per_ms2']:.4g} mV/(m/s^2)",
        f"  acquisition  {s['sample_rate_hz']:g} Hz, {s['n_samples']} samples "
        f"({s['record_length_s']:g} s), bandwidth {s['bandwidth_hz']:g} Hz, "
        f"df {s['resolution_hz']:g} Hz, {s['adc_bits']} bit",
        f"  ranges       force {s['force_range_v']:g} V, response {s['response_range_v']:g} V "
        f"({s['range_mode']}); trigger {s['trigger_level_n']:g} N, "
        f"pretrigger {1e3 * s['pretrigger_s']:g} ms",
    ]
    tau = s["exponential_tau_s"]
    exp = ("no exponential window" if not np.isfinite(tau) else
           f"exponential tau {tau:g} s" + (" (force too)" if s["exponential_on_force"] else ""))
    lines.append(f"  windows      force {1e3 * s['force_window_s']:g} ms "
                 f"(+{1e3 * s['force_taper_s']:g} ms taper), {exp}")
    runs = f["sections"][name]["runs"]
    counts = []
    reasons: dict = {}
    for r in sorted(runs):
        acc = runs[r]["time/accepted"][()]
        counts.append(f"{int(acc.sum())}/{acc.size}")
        for why in runs[r]["time/reject_reason"].asstr()[()]:
            if why:
                reasons[why] = reasons.get(why, 0) + 1
    why = ", ".join(f"{v} {k.replace('; ', ' + ')}" for k, v in sorted(reasons.items()))
    why = why or "none"
    lines.append(f"  runs         {len(counts)} (accepted/hits: {', '.join(counts)}); "
                 f"rejected: {why}")
    lines.append(f"  seed {a['seed']}, written by hammerlab {a['hammerlab_version']} "
                 f"at {a['created_utc']}")
    return lines


def describe(path, all_runs: bool = False) -> list[str]:
    """Lines for `hammerlab inspect`: key settings, then the tree with shapes and units.

    Runs after the first are collapsed to one line unless ``all_runs``.
    """
    p = check_file(path)
    rows: list[tuple[str, str, str, str, str]] = []

    with h5py.File(p, "r") as f:
        name = next(iter(f["sections"]))
        head = [f"{p}  ({f.attrs['format']})"] + _settings_lines(f, name) + ["", "tree"]

        def walk(g, depth):
            for k in g:
                obj = g[k]
                ind = "  " * depth
                if isinstance(obj, h5py.Group):
                    if (not all_runs and g.name.endswith("/runs") and k != sorted(g)[0]):
                        continue
                    rows.append((f"{ind}{k}/", "", "", "", ""))
                    walk(obj, depth + 1)
                    if not all_runs and g.name.endswith("/runs") and k == sorted(g)[0] \
                            and len(g) > 1:
                        rest = sorted(g)[1:]
                        rows.append((f"{ind}{rest[0]} .. {rest[-1]}/", "", "",
                                     "", "same layout as " + k + " (inspect --all-runs)"))
                else:
                    unit = str(obj.attrs.get("unit", "?"))
                    if obj.dtype.names:
                        unit = "per column"
                    rows.append((f"{ind}{k}", _shape_text(obj.shape), _dtype_text(obj),
                                 unit, str(obj.attrs.get("quantity", ""))))

        walk(f, 1)
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    w2 = min(max(len(r[2]) for r in rows), 12)
    w3 = max(len(r[3]) for r in rows)
    out = head + ["/"]
    for r in rows:
        dt = r[2] if len(r[2]) <= w2 else "table"
        what = r[4].split(";")[0]
        out.append(f"{r[0]:<{w0}}  {r[1]:<{w1}}  {dt:<{w2}}  {r[3]:<{w3}}  {what}".rstrip())
    return out
