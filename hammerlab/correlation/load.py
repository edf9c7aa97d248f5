"""`load_source`: any file `hammerlab correlate` and `hammerlab compare` take, as a
`source.ModalSource`.

* a hammerlab test file (``.h5``, `export.hdf5.read_result`): the wide-band modes (the
  file's identification, with the runs' std) or the peaks of its summary, the shapes at
  its response channels (the points' positions at the test's pose, the directions), the
  pooled H1 and each mode's model label and doubt from the summary;
* a survey file (``.h5``, `export.hdf5.read_survey`): its modes table, measured shapes
  at its DOFs (the geometry's positions, the DOFs' directions) and the pooled FRF matrix;
* an identification file (``identification.h5`` of `hammerlab identify`): its table's
  modes with their std and the shapes at its channels (ids only: no positions);
* a measured file (UFF, CSV, NumPy: `measured.read_measured`), identified as
  `hammerlab identify` identifies it (`measured.identify.identify_measured`: wide-band
  pLSCF over the file's band, highest order 60, the automatic selection);
* a stage config (a ``.yaml`` path or a shipped name such as ``stage``): the model's
  elastic modes (`source.from_stage`), with ``geometry`` placing a measured set on it,
  else the stage's named points and those of its measurement geometry
  (`measured.model.with_measurement_points`) placing any source's DOFs at them;
* a campaign folder (its ``index.csv``): per table mode (``mode_<Hz>_hz_mean`` columns)
  the mean and std over the finished cases of the identified frequency and damping, and
  the samples (``distributions``).

Anything else, or a file that cannot be read, is an `InputError` naming the file.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from ..errors import InputError
from .source import FRFSet, ModalSource, from_measured, from_stage

__all__ = ["load_source", "MEASURED_SETTINGS"]

#: the identification of a measured file: `hammerlab identify`'s defaults
MEASURED_SETTINGS = {"method": "polymax", "max_order": 60}

_H5 = (".h5", ".hdf5")
_YAML = (".yaml", ".yml")


def load_source(path, *, geometry=None, label: str | None = None, exp_window_tau_s=None,
                n_averages=None) -> ModalSource:
    """The `ModalSource` of ``path`` (module doc); ``geometry`` a
    `measured.geometry.MeasuredGeometry` (a measured set's nodes, and with a stage
    config their places on it) or None; ``exp_window_tau_s`` (s) and ``n_averages`` a
    measured file's exponential window and number of averages (`hammerlab identify`'s
    ``--exp-window`` and ``--averages``)."""
    p = Path(str(path))
    name = label or (p.stem if p.suffix.lower() in _YAML else p.name)
    if p.is_dir():
        return _campaign(p, name)
    suffix = p.suffix.lower()
    if suffix in _H5:
        if not p.is_file():
            raise InputError("no such file", file=str(p))
        return _h5(p, name)
    from ..measured import is_measured
    if p.is_file() and is_measured(p):
        return _measured(p, name, geometry, exp_window_tau_s, n_averages)
    data = _H5 + (".uff", ".unv", ".csv", ".npz")
    if suffix in _YAML or (not p.exists() and suffix not in data and "/" not in str(path)):
        return _stage(str(path), name, geometry)          # a path or a shipped name
    if not p.exists():
        raise InputError("no such file", file=str(p))
    raise InputError("not a source hammerlab reads (a test, survey or identification "
                     ".h5, a measured .uff/.unv/.csv/.npz, a stage config, a campaign "
                     "folder)", file=str(p))


def _root_format(p: Path) -> str:
    import h5py
    try:
        with h5py.File(p, "r") as f:
            return str(f.attrs.get("format", ""))
    except OSError:
        raise InputError("not an HDF5 file hammerlab can open", file=str(p)) from None


def _h5(p: Path, name: str) -> ModalSource:
    from ..export.hdf5.identification import IDENTIFICATION_FORMAT_NAME
    from ..export.hdf5.survey import SURVEY_FORMAT_NAME
    fmt = _root_format(p)
    if fmt.startswith(IDENTIFICATION_FORMAT_NAME + "/"):
        return _identification(p, name)
    if fmt.startswith(SURVEY_FORMAT_NAME + "/"):
        return _survey(p, name)
    return _test(p, name)


def _nan(v) -> float:
    return float("nan") if v is None else float(v)


def _test(p: Path, name: str) -> ModalSource:
    from ..export.hdf5 import read_result
    from ..structure.config import DIRECTIONS
    stored = read_result(p)
    points = {q["name"]: q for q in stored.model["points"]}
    chans = [c for c in stored.channels if c["role"] == "response"]
    refs = [c["dof_id"] for c in stored.channels if c["role"] == "reference"]
    pos = np.array([[points[c["point"]][k] for k in ("x_m", "y_m", "z_m")] for c in chans])
    dirs = np.array([DIRECTIONS[c["direction"]] for c in chans], float)
    ident = stored.identification
    summary = list(stored.summary)
    if ident is not None and getattr(ident, "modes", None) is not None \
            and "shapes" in ident.modes:
        m = ident.modes
        f, fs = m["frequency_hz"], m["frequency_hz_std"]
        z, zs = m["damping_ratio"], m["damping_ratio_std"]
        shapes = np.asarray(m["shapes"], complex)
    else:
        f = [r["peak_hz_mean"] for r in summary]
        fs = [r["peak_hz_std"] for r in summary]
        z = [_nan(r["damping_ratio_mean"]) for r in summary]
        zs = [_nan(r["damping_ratio_std"]) for r in summary]
        shapes = None
    doubt, labels = [], []
    for fk in np.asarray(f, float):
        near = min(summary, key=lambda r: abs(r["peak_hz_mean"] - fk), default=None)
        same = near is not None and abs(near["peak_hz_mean"] - fk) <= 1e-9 * max(fk, 1.0)
        doubt.append(bool(near["doubtful"]) if same else False)
        labels.append(str(near.get("model_mode_label") or "") if same else "")
    frf = None
    if stored.average and "H1" in stored.average:
        H = np.asarray(stored.average["H1"])
        ref = [c for c in stored.channels if c["role"] == "reference"]
        frf = FRFSet(stored.average["frequency_hz"], H.reshape(H.shape[0], len(ref), -1),
                     tuple(c["dof_id"] for c in chans), tuple(refs), pos, dirs,
                     [[points[c["point"]][k] for k in ("x_m", "y_m", "z_m")] for c in ref],
                     [DIRECTIONS[c["direction"]] for c in ref])
    return ModalSource(label=name, kind="test", path=str(p), frequency_hz=f,
                       frequency_hz_std=fs, damping_ratio=z, damping_ratio_std=zs,
                       doubtful=tuple(doubt), dof_ids=tuple(c["dof_id"] for c in chans),
                       positions_m=pos, directions=dirs, shapes=shapes, frf=frf,
                       mode_labels=tuple(labels),
                       dof_bodies=tuple(points[c["point"]]["body"] for c in chans))


def _survey(p: Path, name: str) -> ModalSource:
    from ..export.hdf5.survey import read_survey
    from ..structure.config import DIRECTIONS
    s = read_survey(p)
    sv = s.survey
    at = {q["name"]: (q["x_m"], q["y_m"], q["z_m"]) for q in s.geometry["points"]}
    dofs = sv["dofs"]
    rows = sv["modes"]
    refs = [r["dof_id"] for r in sv["references"]]
    H = np.asarray(sv["frf"]["H1"])
    pos = np.array([at.get(d["point"], (np.nan,) * 3) for d in dofs], float)
    dirs = np.array([(d["dx"], d["dy"], d["dz"]) for d in dofs], float)
    return ModalSource(
        label=name, kind="survey", path=str(p),
        frequency_hz=[r["frequency_hz"] for r in rows],
        frequency_hz_std=[_nan(r["frequency_hz_std"]) for r in rows],
        damping_ratio=[_nan(r["damping_ratio"]) for r in rows],
        damping_ratio_std=[_nan(r["damping_ratio_std"]) for r in rows],
        doubtful=tuple(bool(r.get("doubtful")) for r in rows),
        dof_ids=tuple(d["dof_id"] for d in dofs),
        positions_m=pos, directions=dirs,
        shapes=np.asarray(sv["shapes"]["measured"], complex),
        frf=FRFSet(sv["frf"]["frequency_hz"], H.reshape(H.shape[0], len(refs), -1),
                   tuple(d["dof_id"] for d in dofs), tuple(refs), pos, dirs,
                   [at.get(r["point"], (np.nan,) * 3) for r in sv["references"]],
                   [DIRECTIONS.get(r["direction"], (np.nan,) * 3)
                    for r in sv["references"]]),
        mode_labels=tuple(str(r.get("label") or "") for r in rows),
        dof_bodies=tuple(str(d["body"]) for d in dofs))


def _identification(p: Path, name: str) -> ModalSource:
    from ..export.hdf5.identification import read_identification_file
    try:
        f = read_identification_file(p)
    except (OSError, KeyError, ValueError) as exc:
        raise InputError(f"not a readable identification file ({exc})", file=str(p)) from None
    rows = list(f.table)
    ident = f.identification
    chans = tuple(str(c) for c in np.atleast_1d(ident.attrs.get("channels", ())))
    shapes = None
    if getattr(ident, "modes", None) is not None and "shapes" in ident.modes:
        shapes = np.asarray(ident.modes["shapes"], complex)
        order = np.argsort(ident.modes["frequency_hz"])
        shapes = shapes[:, order]
    n = len(chans)
    return ModalSource(
        label=name, kind="identification", path=str(p),
        frequency_hz=[r["frequency_hz"] for r in rows],
        frequency_hz_std=[_nan(r.get("frequency_hz_std")) for r in rows],
        damping_ratio=[_nan(r.get("damping_ratio")) for r in rows],
        damping_ratio_std=[_nan(r.get("damping_ratio_std")) for r in rows],
        doubtful=tuple(bool(r.get("doubtful")) for r in rows), dof_ids=chans,
        positions_m=np.full((n, 3), np.nan), directions=np.full((n, 3), np.nan),
        shapes=shapes if shapes is not None and shapes.shape[1] == len(rows) else None,
        mode_labels=tuple(str(r.get("model_mode_label") or "") for r in rows))


def _measured(p: Path, name: str, geometry, tau, n_averages) -> ModalSource:
    from ..measured import read_measured
    from ..measured.identify import identify_measured
    frfs = read_measured(p, geometry, n_averages=n_averages)
    if frfs.exp_window_tau_s is not None:
        if tau is not None:
            raise InputError("the file holds time records: the exponential window is the "
                             "processing's own", file=str(p), key="--exp-window", value=tau)
        tau = frfs.exp_window_tau_s
    f = frfs.frequency_hz
    found = identify_measured(frfs, band_hz=(float(f[1]), float(f[-1])),
                              exp_window_tau_s=tau, **MEASURED_SETTINGS)
    return from_measured(frfs, found, label=name, path=str(p))


def _stage(ref: str, name: str, geometry) -> ModalSource:
    from ..configio import resolve_config
    from ..structure.config import load_stage
    from ..structure.modal import modes as solve
    from ..structure.model import assemble
    from ..measured.model import with_measurement_points
    path = resolve_config(ref, "stage")
    stage = load_stage(path)
    return from_stage(with_measurement_points(stage), solve(assemble(stage)), label=name,
                      path=str(path), geometry=geometry)


def _float(text):
    try:
        v = float(text)
    except (TypeError, ValueError):
        return math.nan
    return v


def _campaign(p: Path, name: str) -> ModalSource:
    index = p / "index.csv"
    if not index.is_file():
        raise InputError("a folder is read as a campaign and needs its index.csv",
                         file=str(p))
    with open(index, newline="", encoding="utf-8") as fh:
        rows = [r for r in csv.DictReader(fh) if r.get("status") == "ok"]
    if not rows:
        raise InputError("no finished case (status ok) in the index", file=str(index))
    prefixes = [c[:-len("_hz_mean")] for c in rows[0] if c.startswith("mode_")
                and c.endswith("_hz_mean")]
    if not prefixes:
        raise InputError("no per-mode columns (mode_<Hz>_hz_mean) in the index",
                         file=str(index))
    f, fs, z, zs, dist, labels = [], [], [], [], {}, []
    for pre in prefixes:
        vals = np.array([_float(r[pre + "_hz_mean"]) for r in rows])
        damp = np.array([_float(r.get(pre + "_damping_ratio_mean")) for r in rows])
        vals, damp = vals[np.isfinite(vals)], damp[np.isfinite(damp)]
        if not vals.size:
            continue
        label = pre.replace("mode_", "table mode ").replace("p", ".") + " Hz"
        f.append(float(np.mean(vals)))
        fs.append(float(np.std(vals, ddof=1)) if vals.size > 1 else math.nan)
        z.append(float(np.mean(damp)) if damp.size else math.nan)
        zs.append(float(np.std(damp, ddof=1)) if damp.size > 1 else math.nan)
        dist[label] = vals
        labels.append(label)
    order = np.argsort(f)
    pick = [int(k) for k in order]
    return ModalSource(label=name, kind="campaign", path=str(p),
                       frequency_hz=[f[k] for k in pick], frequency_hz_std=[fs[k] for k in pick],
                       damping_ratio=[z[k] for k in pick],
                       damping_ratio_std=[zs[k] for k in pick],
                       doubtful=tuple(False for _ in pick),
                       mode_labels=tuple(labels[k] for k in pick),
                       distributions={labels[k]: dist[labels[k]] for k in pick},
                       notes=(f"{len(rows)} finished cases of {index}",))
