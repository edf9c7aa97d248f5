"""Survey configs (``configs/tests/survey*.yaml``) -> `SurveySpec`.

A survey file is a test file (it ``extends: common.yaml`` and shares the hammer, sensor,
acquisition, noise and processing settings of the paper's tests, read by the one test
reader, `virtual_test.config.spec_from_tree`) whose channels rove. Its ``survey`` section
says how:

* ``method: roving_hammer``: ``references`` are the fixed accelerometers (point and
  axis; their masses stay on the stage for the whole survey); the hammer hits every point
  of the geometry in every one of its ``hits`` directions. The identification takes the
  hammer DOFs as outputs and the accelerometers as references (Maxwell-Betti
  reciprocity, H_ij = H_ji);
* ``method: roving_accelerometer``: ``references`` are the fixed hammer DOFs (point and
  force direction); ``sensors_per_set`` triaxial accelerometers of ``triaxial_mass`` are
  glued to the points, set after set, in geometry order, and the hammer hits every
  reference for each set. Each set loads the stage with its own sensors' masses: a
  slightly different structure per set, which the survey reports.

``acquisition.hits_per_run`` is the number of hits averaged per point (or reference) and
run, ``acquisition.runs`` the number of runs; the geometry is the stage's (its
``geometry`` key) unless ``survey.geometry`` names another file.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from ..configio import COMMAND_LINE, Section, plain, resolve_config
from ..errors import InputError
from ..limits import check_job, estimate_test_job
from ..structure.config import load_stage
from ..virtual_test.config import ChannelSpec, TestSpec, load_merged, size_key, spec_from_tree
from .geometry import Geometry, load_geometry

__all__ = ["METHODS", "SurveySpec", "load_survey", "is_survey_config", "resolve_survey_path"]

METHODS = ("roving_hammer", "roving_accelerometer")
#: most worker processes a survey starts
MAX_WORKERS = 64


@dataclass(frozen=True)
class SurveySpec:
    """A modal survey: its shared test settings (``base``, no fixed channels), the
    geometry, the fixed references and what roves."""

    name: str
    description: str
    file: str
    method: str
    base: TestSpec
    geometry: Geometry
    references: tuple                   # ChannelSpec: accelerometers or hammer DOFs
    sensors_per_set: int = 1            # roving accelerometer: triaxials moved together
    triaxial_mass_kg: float = 0.0       # roving accelerometer: one triaxial's mass
    workers: int | None = None          # local processes for the records (None: auto)
    resolved: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def seed(self) -> int:
        return self.base.seed

    @property
    def outputs(self) -> tuple:
        """The measured DOFs, the identification's outputs: ``(point, direction name)``
        in geometry order (hammer directions, or the triaxial's local x, y, z)."""
        if self.method == "roving_hammer":
            return tuple((p.name, h) for p in self.geometry.points for h in p.hits)
        return tuple((p.name, a) for p in self.geometry.points for a in p.frame)

    @property
    def sets(self) -> tuple:
        """Roving accelerometer: the point names of each sensor set, in order."""
        names = self.geometry.names
        k = self.sensors_per_set
        return tuple(names[i:i + k] for i in range(0, len(names), k))


def resolve_survey_path(name_or_path: str) -> Path:
    return resolve_config(name_or_path, "survey", key="TEST")


def is_survey_config(name_or_path: str) -> bool:
    """True when ``name_or_path`` names a survey file (a shipped ``survey*.yaml`` or a file
    with a top-level ``survey`` section, directly or through ``extends``)."""
    try:
        path = resolve_config(str(name_or_path), "survey")
    except InputError:
        try:
            path = resolve_config(str(name_or_path), "test")
        except InputError:
            return False
    try:
        data, _ = load_merged(path)
    except InputError:
        return False
    return "survey" in data


def _channel(sec: Section) -> ChannelSpec:
    from ..structure.config import parse_direction
    point = sec.string("point")
    name, d = parse_direction(sec, "direction")
    sec.finish()
    return ChannelSpec(point, name, d)


def load_survey(name_or_path: str | Path, overrides: dict | None = None,
                origin: str = COMMAND_LINE) -> SurveySpec:
    """Read a survey config (module doc); ``overrides`` as for `load_test`."""
    path = resolve_config(str(name_or_path), "survey", key="TEST") \
        if not Path(str(name_or_path)).is_file() else Path(name_or_path).absolute()
    data, stage_settings = load_merged(path, overrides, origin)
    if "survey" not in data:
        raise InputError("not a survey config: no 'survey' section", file=str(path),
                         key="survey")
    survey_data = data.pop("survey")
    sec = Section(survey_data, data.source("survey") or str(path), "survey") \
        if isinstance(survey_data, dict) else None
    if sec is None:
        raise InputError("expected a mapping", file=str(path), key="survey",
                         value=survey_data)
    geometry_ref = sec.config_path("geometry", "geometry") if sec.has("geometry") else None
    base = spec_from_tree(path, data, stage_settings, channels=False)
    stage = load_stage(base.stage_path, overrides=base.stage_overrides,
                       settings=base.stage_settings, pose_override=base.pose_m,
                       motors_override=base.motors)
    geometry_path = geometry_ref or stage.geometry_path
    if geometry_path is None:
        raise InputError(f"the stage {base.stage_path.name} names no measurement geometry "
                         f"(its 'geometry' key) and the survey none (survey.geometry)",
                         file=str(path), key="survey.geometry")
    geometry = load_geometry(geometry_path, stage)
    method = sec.string("method", choices=METHODS)
    refs = tuple(_channel(s) for s in sec.sections("references"))
    if not refs:
        raise sec.error("references", "a survey needs at least one reference", [])
    known = set(geometry.names) | set(stage.points)
    for i, r in enumerate(refs):
        if r.point not in known:
            raise InputError(f"no point of that name in the geometry or the stage",
                             file=sec.source("references"),
                             key=f"survey.references[{i}].point", value=r.point)
    if len({r.dof_id for r in refs}) != len(refs):
        raise sec.error("references", "a reference DOF is listed twice",
                        [r.dof_id for r in refs])
    if method == "roving_accelerometer":
        per_set = sec.number("sensors_per_set", 1, lo=1, hi=len(geometry.points),
                             integer=True)
        tri_mass = sec.quantity("triaxial_mass", "mass", positive=True, hi=10.0)
    else:
        per_set, tri_mass = 1, 0.0
        if not any(p.hits for p in geometry.points):
            raise sec.error("method", f"the geometry {Path(geometry.file).name} gives no hammer "
                                      f"directions (hits) to rove over", method)
    workers = sec.raw("workers", "auto")
    if workers == "auto":
        workers = None
    elif not (isinstance(workers, int) and not isinstance(workers, bool)
              and 1 <= workers <= MAX_WORKERS):
        raise sec.error("workers", f"expected 'auto' or a whole number 1-{MAX_WORKERS}",
                        workers)
    sec.finish()
    spec = SurveySpec(base.name, base.description, str(path), method, base, geometry, refs,
                      int(per_set), float(tri_mass), workers,
                      {**plain(base.resolved), "survey": plain(survey_data)})
    _check_size(spec, sec)
    return spec


def _check_size(spec: SurveySpec, sec: Section) -> None:
    """Refuse a survey whose estimated time is beyond the limits (`limits.check_job`).
    Memory stays that of one measurement: the records of a point are reduced to its
    spectra before the next point is hit."""
    acq = spec.base.acquisition
    n = round(2.56 * round(acq.bandwidth_hz / acq.resolution_hz))
    if spec.method == "roving_hammer":
        measurements, channels = len(spec.outputs), len(spec.references)
    else:
        measurements = len(spec.sets) * len(spec.references)
        channels = 3 * spec.sensors_per_set
    nbytes, seconds = estimate_test_job(n, channels, acq.runs, acq.hits_per_run,
                                        acq.max_hits_per_run)
    written = spec.base.resolved.get("acquisition", {})
    key = size_key(acq, written)
    check_job(f"this survey ({measurements} measurements of {acq.runs} runs x "
              f"{acq.hits_per_run} hits)", nbytes, seconds * measurements,
              file=spec.file, key=f"acquisition.{key}", value=written.get(key))
