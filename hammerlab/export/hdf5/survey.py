"""A `SurveyResult` as one self-describing HDF5 file, layout ``hammerlab-survey/1``.

The survey file follows the conventions of the test file (docs/hdf5-layout.md: units and
quantities on every dataset, tables as compound datasets, checksums, the user-block seal,
atomic writes) and holds the same ``/model`` (the tested structure, written by the same
code); it adds ``/geometry`` (points, local frames, trace lines, observability) and
``/survey`` (the DOFs and references, every measurement, the FRF matrix pooled and per
run, the identification, the measured shapes with their rigid fits, MAC, AutoMAC, the
visible model modes, the paper's table, and for a roving accelerometer the consistency
table). Time records are not kept: a survey reduces each point's hits to its spectra.

`write_survey` writes it, `check_survey_file` checks it, `read_survey` reads it back as
plain arrays and dicts (what the survey's UFF export and HTML report read).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np
import yaml

from ... import __version__
from ...configio import plain, portable_ref
from ...errors import InputError
from ...survey.result import ConsistencyRow, MeasurementRow, SurveyModeRow, SurveyResult
from ...survey.geometry import local_direction_code
from .checker import check_stored_yaml, open_checks, reading, root_format, verify
from .codec import ATTRS_DIGEST_ATTR, attributes_digest, attrs_dict, read_table, set_attrs
from .writer import (_creation_time, _modes_datasets, _put, _table, _write_model, memory_file,
                     write_driving_points,
                     write_diagram, write_mode_statistics)

__all__ = ["SURVEY_FORMAT_NAME", "SURVEY_FORMAT", "write_survey", "check_survey_file",
           "read_survey", "StoredSurvey", "survey_uff_nodes", "is_survey_file"]

SURVEY_FORMAT_NAME = "hammerlab-survey"
SURVEY_FORMAT_VERSION = 1
SURVEY_FORMAT = f"{SURVEY_FORMAT_NAME}/{SURVEY_FORMAT_VERSION}"
#: UFF node of geometry point i (0-based, geometry order): 101 + i, as /model/points has it
SURVEY_NODE_BASE = 101
REQUIRED = ("model/M", "model/modes/shapes", "geometry/points", "geometry/trace_lines",
            "survey/dofs", "survey/references", "survey/frf/H1", "survey/modes",
            "survey/shapes/measured", "survey/correlation/mac", "survey/identification")


def survey_uff_nodes(n_points: int) -> np.ndarray:
    """UFF node numbers of the geometry points: 101, 102, ... in geometry order (the
    geometry's points come first among the stage's named points, so these are also their
    `/model/points` ``uff_node``)."""
    return SURVEY_NODE_BASE + np.arange(n_points)


def write_survey(result: SurveyResult, path) -> Path:
    """Write a `SurveyResult` to an HDF5 file (layout `SURVEY_FORMAT`, docs/hdf5-layout.md
    "The survey file"), atomically; returns the path."""
    path = Path(path)
    with memory_file(path, libver=("earliest", "latest")) as f:
        _root(f, result)
        _write_model(f.create_group("model"), result)
        _geometry(f.create_group("geometry"), result)
        _survey(f.create_group("survey"), result)
        f.attrs[ATTRS_DIGEST_ATTR] = attributes_digest(f)
    return path


def _root(f, r: SurveyResult) -> None:
    spec = r.spec
    base = Path(f.filename).parent
    config = dict(spec.resolved)
    config["stage"] = portable_ref(spec.base.stage_path, "stage", base)
    config["table"] = portable_ref(spec.base.table_path, "table", base)
    created, reproducible = _creation_time()
    set_attrs(f, {
        "format": SURVEY_FORMAT, "hammerlab_version": __version__, "created_utc": created,
        "seed": int(spec.seed), "survey": spec.name, "method": spec.method,
        "description": spec.description,
        "config_yaml": yaml.safe_dump(config, sort_keys=False, allow_unicode=True),
        "config_file": portable_ref(spec.file, "survey", base),
        "stage_yaml": yaml.safe_dump(plain(r.stage.config), sort_keys=False,
                                     allow_unicode=True),
        "stage_file": config["stage"],
        "geometry_file": portable_ref(spec.geometry.file, "geometry", base),
        "rerun": ("write stage_yaml to stage.yaml and config_yaml to survey.yaml with its "
                  "'stage:' key pointing at that file, then: hammerlab run survey.yaml"),
        "elapsed_s": 0.0 if reproducible else float(r.elapsed_s),
    })


def _geometry(g, r: SurveyResult) -> None:
    from ...survey.geometry import observability
    geo = r.spec.geometry
    stage = r.stage
    set_attrs(g, {"name": geo.name,
                  "frame": "local z = outward normal of the face, x = first of +X, +Y "
                           "perpendicular to it, y = z cross x (signed global axes)"})
    nodes = survey_uff_nodes(len(geo.points))
    rows = []
    for node, p in zip(nodes, geo.points):
        pos = stage.point_position_m(p.name)
        rows.append({"name": p.name, "body": p.body, "x_m": float(pos[0]),
                     "y_m": float(pos[1]), "z_m": float(pos[2]), "normal": p.normal,
                     "local_x": p.frame[0], "local_y": p.frame[1], "local_z": p.frame[2],
                     "hits": " ".join(p.hits), "block_kg": float(p.block_kg),
                     "uff_node": int(node)})
    _table(g, "points", rows, kinds={"hits": "str"})
    node_of = dict(zip(geo.names, (int(n) for n in nodes)))
    lines = []
    for k, t in enumerate(geo.trace_lines, start=1):
        for p in t.points:
            lines.append({"line": k, "label": t.label, "node": 0 if p is None else node_of[p],
                          "point": "" if p is None else p})
    _table(g, "trace_lines", lines,
           kinds={"line": "int", "label": "str", "node": "int", "point": "str"},
           units={"node": "1"})
    dofs = [(p, d) for p, d in zip((o[0] for o in r.outputs), r.output_directions)]
    obs = observability(stage, dofs)
    _table(g, "observability", [
        {"body": o.body, "measured_dofs": o.n_dofs, "observed_motions": o.rank,
         "smallest_singular_value": float(o.singular_values[-1]),
         "radius_of_gyration_m": o.radius_of_gyration_m,
         "unobserved": " ".join(o.unobserved)} for o in obs],
        units={"smallest_singular_value": "1", "observed_motions": "1",
               "measured_dofs": "1"})


def _dof_table(r: SurveyResult) -> list[dict]:
    node_of = dict(zip(r.spec.geometry.names,
                       (int(n) for n in survey_uff_nodes(len(r.spec.geometry.points)))))
    out = []
    for k, ((p, d), u) in enumerate(zip(r.outputs, r.output_directions)):
        out.append({"index": k, "dof_id": f"{p}:{d}", "point": p,
                    "body": r.stage.points[p].body, "direction": d,
                    "dx": float(u[0]), "dy": float(u[1]), "dz": float(u[2]),
                    "uff_node": node_of.get(p, 0),
                    "uff_dir": local_direction_code(r.spec.geometry.point(p).frame, d)})
    return out


def _ref_code(spec, c) -> int:
    """UFF direction code of a reference: in its point's local frame (a geometry point),
    else global (a named point of the stage)."""
    if c.point in spec.geometry.names:
        return local_direction_code(spec.geometry.point(c.point).frame, c.direction_name)
    from ..uffnodes import direction_code
    return direction_code(c.direction_name)


def _survey(g, r: SurveyResult) -> None:
    spec = r.spec
    acq, proc = spec.base.acquisition, spec.base.processing
    tau = proc.exponential_tau_s
    hammer_refs = spec.method == "roving_accelerometer"
    set_attrs(g, {
        "method": spec.method, "description": spec.description,
        "outputs": "roving hammer DOFs (references respond; reciprocity)"
        if not hammer_refs else "triaxial axes at the points",
        "references": list(r.reference_ids),
        "runs": int(acq.runs), "hits_per_point": int(acq.hits_per_run),
        "n_averages": int(r.n_averages),
        "hammer_model": r.hammer.name, "hammer_tip": r.tip.name,
        "nominal_force_n": float(spec.base.hammer.force_n),
        "sensor_model": r.sensor.model, "sensor_mass_kg": float(r.sensor.mass_kg),
        "sensors_per_set": int(spec.sensors_per_set),
        "sample_rate_hz": float(r.daq.sample_rate_hz), "n_samples": int(r.daq.n_samples),
        "bandwidth_hz": float(acq.bandwidth_hz), "resolution_hz": float(acq.resolution_hz),
        "min_frequency_hz": float(proc.f_min_hz), "max_frequency_hz": float(proc.f_max_hz),
        "exponential_tau_s": float("nan") if tau is None else float(tau),
        "noise_force_n": float(spec.base.noise_force_n),
        "noise_response_ms2": float(spec.base.noise_response_ms2),
    })
    _table(g, "dofs", _dof_table(r),
           units={"dx": "1", "dy": "1", "dz": "1", "uff_node": "1", "uff_dir": "1"})
    node_of = {row["point"]: row["uff_node"] for row in _dof_table(r)}
    node_of.update(zip(spec.geometry.names,
                       (int(n) for n in survey_uff_nodes(len(spec.geometry.points)))))
    _table(g, "references", [
        {"index": k, "dof_id": c.dof_id, "point": c.point, "direction": c.direction_name,
         "transducer": r.hammer.name if hammer_refs else r.sensor.model,
         "unit": "N" if hammer_refs else "m/s^2", "uff_node": node_of.get(c.point, 0),
         "uff_dir": _ref_code(spec, c)}
        for k, c in enumerate(r.references)],
        units={"uff_node": "1", "uff_dir": "1"})
    _table(g, "measurements", [m.as_dict() for m in r.measurements],
           columns=list(MeasurementRow.columns()), kinds=MeasurementRow.kinds(),
           units=MeasurementRow.units())
    fg = g.create_group("frf")
    set_attrs(fg, {"n_averages": int(r.n_averages),
                   "rows": "outputs (survey/dofs)", "columns": "references (survey/references)",
                   "pooled": "each measurement's runs pooled (frf.estimators.pool)"})
    _put(fg, "frequency_hz", r.frequency_hz)
    _put(fg, "H1", r.H1)
    _put(fg, "coherence", r.coherence)
    for name in ("H2", "Gff", "Gyy", "Gfy"):
        if getattr(r, name) is not None:
            _put(fg, name, getattr(r, name))
    rg = g.create_group("runs")
    for k in range(r.runs_H1.shape[0]):
        gg = rg.create_group(f"run_{k + 1:02d}")
        _put(gg, "H1", r.runs_H1[k])
        _put(gg, "coherence", r.runs_coherence[k])
    _identification(g.create_group("identification"), r)
    _table(g, "modes", [row.as_dict() for row in r.rows],
           columns=list(SurveyModeRow.columns()), kinds=SurveyModeRow.kinds(),
           units=SurveyModeRow.units())
    sg = g.create_group("shapes")
    _put(sg, "measured", r.shapes)
    _put(sg, "rigid_motion", r.rigid_q)
    _put(sg, "fit_residual", r.fit_residual)
    _put(sg, "observed_motions", r.body_rank)
    _put(sg, "model", r.model_shapes)
    cg = g.create_group("correlation")
    _put(cg, "model_modes", np.asarray(r.model_band, np.int64) + 1)
    _put(cg, "mac", r.mac)
    _put(cg, "automac", r.automac)
    _put(cg, "model_automac", r.model_automac)
    _table(cg, "pairs", [{"test_mode": i + 1, "model_mode": int(r.model_band[j]) + 1,
                          "mac": float(r.mac[i, j])} for i, j in r.pairs],
           kinds={"test_mode": "int", "model_mode": "int", "mac": "float"},
           units={"mac": "1", "test_mode": "1", "model_mode": "1"})
    found = {int(r.model_band[j]): i for i, j in r.pairs}
    m = r.modes
    _table(g, "visibility", [
        {"model_mode": int(j) + 1, "frequency_hz": float(m.frequency_hz[j]),
         "damping_ratio": float(m.damping_ratio[j]), "label": m.labels[j].text(),
         "visible": int(j) in r.visible,
         "prominence_db": r.visible.get(int(j)),
         "test_mode": None if int(j) not in found else found[int(j)] + 1}
        for j in r.model_band],
        kinds={"model_mode": "int", "frequency_hz": "float", "damping_ratio": "float",
               "label": "str", "visible": "bool", "prominence_db": "float",
               "test_mode": "int"}, units={"test_mode": "1", "model_mode": "1"})
    ts = r.table_summary
    tg_rows = []
    for mt in r.table_matches:
        t = mt.table
        tg_rows.append({"row": t.row, "experiment_hz": t.experiment_hz,
                        "simulation_hz": t.simulation_hz, "shape": " ".join(t.shape),
                        "shape_text": t.shape_text,
                        "test_mode": None if mt.index is None else mt.index + 1,
                        "frequency_hz": mt.frequency_hz, "error_pct": mt.error_pct,
                        "shape_agrees": mt.shape_ok})
    ds = _table(g, "paper_table", tg_rows,
                kinds={"row": "int", "experiment_hz": "float", "simulation_hz": "float",
                       "shape": "str", "shape_text": "str", "test_mode": "int",
                       "frequency_hz": "float", "error_pct": "float",
                       "shape_agrees": "bool"}, units={"test_mode": "1"})
    set_attrs(ds, {"matched": ts.matched, "shapes_agree": ts.shapes_agree,
                   "max_abs_error_pct": np.nan if ts.max_abs_error_pct is None
                   else float(ts.max_abs_error_pct),
                   "mean_abs_error_pct": np.nan if ts.mean_abs_error_pct is None
                   else float(ts.mean_abs_error_pct)})
    write_checks(g.create_group("checks"), r.checks(), (spec.base.processing.f_min_hz,
                                                         spec.base.processing.f_max_hz))
    if spec.method == "roving_accelerometer":
        _table(g, "consistency", [c.as_dict() for c in r.consistency],
               columns=list(ConsistencyRow.columns()), kinds=ConsistencyRow.kinds(),
               units=ConsistencyRow.units())
        _put(g, "set_frequency_hz", r.set_frequencies_hz)


def write_checks(g, checks, band_hz) -> None:
    """The reciprocity and driving-point checks (`frf.checks.SurveyChecks`) as the group
    ``g``: per reciprocal pair its verdict over the band and at each mode, per driving
    point its verdicts and each resonance (docs/hdf5-layout.md)."""
    from ...frf.checks import MIN_COHERENCE, TOLERANCE_DB
    set_attrs(g, {"band_hz": np.array(band_hz, float), "tolerance_db": float(TOLERANCE_DB),
                  "min_coherence": float(MIN_COHERENCE)})
    pairs, at_modes = [], []
    for k, rec in enumerate(checks.reciprocity, start=1):
        judged = ~np.asarray(rec.low_coherence, bool)
        pairs.append({"pair": k, "dof_i": rec.dof_i, "dof_j": rec.dof_j,
                      "max_abs_judged_db": rec.max_abs_judged_db,
                      "fraction_within": rec.fraction_within,
                      "judged_lines": int(judged.sum()), "lines": int(judged.size),
                      "differing_lines": int(np.sum(rec.differs))})
        for m in rec.at_modes:
            at_modes.append({"pair": k, "mode": m.mode, "frequency_hz": m.frequency_hz,
                             "difference_db": m.difference_db,
                             "coherence_ij": m.coherence_ij, "coherence_ji": m.coherence_ji,
                             "verdict": m.verdict})
    one = {"pair": "int", "mode": "int", "judged_lines": "int", "lines": "int",
           "differing_lines": "int"}
    _table(g, "reciprocity", pairs, kinds={**one, "dof_i": "str", "dof_j": "str"},
           units={"pair": "1", "judged_lines": "1", "lines": "1", "differing_lines": "1",
                  "fraction_within": "1"})
    _table(g, "reciprocity_at_modes", at_modes, kinds={**one, "verdict": "str"},
           units={"pair": "1", "mode": "1", "coherence_ij": "1", "coherence_ji": "1"})
    write_driving_points(g, checks.driving)


def _identification(g, r: SurveyResult) -> None:
    ident = r.identification
    d = ident.diagram
    s = d.settings
    set_attrs(g, {"method": "polymax", "outputs": "survey/dofs",
                  "references": list(r.reference_ids),
                  "max_order": int(s.max_order), "min_order": int(s.min_order),
                  "band_hz": np.array(s.band_hz, float), "weighting": s.weighting,
                  "exp_window_tau_s": np.nan if s.exp_window_tau_s is None
                  else float(s.exp_window_tau_s), "n_runs": len(ident.runs)})
    write_diagram(g, d, "the pooled FRF matrix of the whole survey")
    mg = g.create_group("modes")
    ms = ident.modes
    write_mode_statistics(mg, ms)
    rg = g.create_group("runs")
    for k, idf in enumerate(ident.runs, start=1):
        _modes_datasets(rg.create_group(f"run_{k:02d}"), idf)


# ----------------------------------------------------------------------------- reading
def is_survey_file(path) -> bool:
    """True for an HDF5 file whose root says ``format = hammerlab-survey/...``."""
    try:
        if not h5py.is_hdf5(path):
            return False
        with h5py.File(path, "r") as f:
            fmt = root_format(f)
    except (OSError, ValueError):        # the checker names what is wrong with such a file
        return False
    return isinstance(fmt, str) and fmt.startswith(SURVEY_FORMAT_NAME + "/")


def check_survey_file(path, strict: bool = False) -> Path:
    """Raise `InputError` unless ``path`` is a complete, intact survey file of a version
    this code reads (seal, layout name and version, required objects, checksums; with
    ``strict`` it must be sealed)."""
    p = open_checks(path, strict=strict)
    with reading(p) as f:
        fmt = root_format(f)
        if not isinstance(fmt, str) or not fmt.startswith(SURVEY_FORMAT_NAME + "/"):
            raise InputError(f"not a survey file; expected the root attribute format = "
                             f"'{SURVEY_FORMAT}'", file=str(p), key="/@format", value=fmt)
        if fmt != SURVEY_FORMAT:
            raise InputError(f"survey layout version not supported by hammerlab "
                             f"{__version__} (reads {SURVEY_FORMAT})", file=str(p),
                             key="/@format", value=fmt)
        for name in REQUIRED:
            if name not in f:
                raise InputError("incomplete survey file: missing", file=str(p),
                                 key=f"/{name}")
        verify(f, str(p))
        check_stored_yaml(f, str(p))
    return p


@dataclass(frozen=True)
class StoredSurvey:
    """A survey file read back: attributes, tables as dicts, arrays as arrays."""

    path: Path
    attrs: dict
    model: dict
    geometry: dict
    survey: dict


def _group(g) -> dict:
    out = {"attrs": attrs_dict(g)}
    for k, v in g.items():
        if isinstance(v, h5py.Group):
            out[k] = _group(v)
        elif v.dtype.names:
            out[k] = read_table(v)
            out[k + "@attrs"] = attrs_dict(v)
        elif v.dtype.kind == "O":
            out[k] = tuple(v.asstr()[()])
        else:
            out[k] = v[()]
    return out


def read_survey(path) -> StoredSurvey:
    """Read a survey file (checked first) back into arrays, tuples of dicts and dicts."""
    p = check_survey_file(path)
    with h5py.File(p, "r") as f:
        return StoredSurvey(p, attrs_dict(f), _group(f["model"]), _group(f["geometry"]),
                            _group(f["survey"]))
