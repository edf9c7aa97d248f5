"""Test configs (configs/tests/*.yaml) -> `TestSpec`.

A test file names the excitation and response points and may override any setting of the
shared file it ``extends`` (configs/tests/common.yaml). The merged mapping is kept as
``TestSpec.resolved`` so that a result file can rerun the test exactly. Every physical
value carries its unit; errors name the test file and the key path.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..configio import COMMAND_LINE, extends_bases, Field, Section, Tree, load_tree, \
    load_yaml, plain, resolve_config, shipped, shipped_names
from ..errors import InputError, short_repr
from ..limits import BOUNDS as B, MAX_SEED, NOISE_PEAK_RMS, check_job, estimate_test_job
from ..structure.config import parse_direction

TESTS_DIR = shipped("test")


@dataclass(frozen=True)
class ChannelSpec:
    point: str
    direction_name: str            # '+Z'
    direction: np.ndarray          # unit vector
    source: str | None = field(default=None, compare=False)   # the file that named the point
    key: str = field(default="", compare=False)               # its key path there

    @property
    def dof_id(self) -> str:
        """Testlab-style point id, e.g. ``y_stator_top:+Z``."""
        return f"{self.point}:{self.direction_name}"


@dataclass(frozen=True)
class HammerSpec:
    model: str
    head_mass_kg: float
    sensitivity_v_per_n: float
    range_n: float
    tip: str
    force_n: float
    force_cv: float
    position_std_m: float
    double_hit_probability: float
    double_hit_delay_s: tuple
    double_hit_ratio: tuple
    overload_probability: float
    overload_factor: float


@dataclass(frozen=True)
class SensorSpec:
    model: str
    transverse_angle_rad: float
    amplifier_gain_v_per_c: float
    added_mass: bool
    amplifier_range_v: float = 10.0


@dataclass(frozen=True)
class AcquisitionSpec:
    bandwidth_hz: float
    resolution_hz: float
    adc_bits: int
    force_range_v: float | None     # None: autorange
    response_range_v: float | None
    autorange_headroom: float
    trigger_level_n: float
    pretrigger_s: float
    runs: int
    hits_per_run: int
    max_hits_per_run: int


@dataclass(frozen=True)
class ProcessingSpec:
    force_window_s: float
    force_taper_s: float
    exponential_tau_s: float | None
    exponential_on_force: bool
    f_min_hz: float
    f_max_hz: float
    prominence_db: float
    min_coherence: float
    double_hit_threshold: float
    method: str = "polymax"        # "polymax" (wide-band) or "peaks" (the paper's way)
    max_order: int = 60


@dataclass(frozen=True)
class TestSpec:
    name: str
    description: str
    file: str
    stage_path: Path
    table_path: Path
    seed: int
    pose_m: dict
    motors: str | None
    excitation: ChannelSpec
    responses: tuple
    shows: tuple
    table_rows: tuple | None
    hammer: HammerSpec
    sensor: SensorSpec
    acquisition: AcquisitionSpec
    noise_force_n: float
    noise_response_ms2: float
    processing: ProcessingSpec
    stage_overrides: dict = field(default_factory=dict)
    resolved: dict = field(compare=False, repr=False, default_factory=dict)
    stage_settings: tuple = ()       # ((key path in the stage YAML, value, origin), ...)


def resolve_test_path(name_or_path: str) -> Path:
    """A shipped test by name (``test3``) or a path to a YAML file."""
    return resolve_config(name_or_path, "test", key="TEST")


def shipped_tests() -> list[str]:
    """The paper's tests shipped with hammerlab (``test1`` ... ``test7``)."""
    return shipped_names("test")


#: s the force window must reach past the pretrigger: the anti-alias filter rings to 1e-3 of
#: the peak 10 ms after a pulse (docs/virtual-test.md)
FORCE_SETTLE_S = 0.010
#: identification methods: wide-band pLSCF (`identification.identify_test`) or peak picking
METHODS = ("polymax", "peaks")


STAGE_PREFIX = "stage."


def _b(quantity: str) -> dict:
    """The plausibility bounds of ``quantity`` as ``lo``/``hi`` keywords."""
    lo, hi = B[quantity]
    return {"lo": lo, "hi": hi}


def flatten_overrides(overrides: dict | None, prefix: str = "") -> list[tuple[str, object]]:
    """Settings given as a nested mapping and/or key paths -> [(key path, value)].

    ``{"acquisition": {"runs": 2}, "pose.x": "10 mm"}`` -> ``[("acquisition.runs", 2),
    ("pose.x", "10 mm")]``. An empty mapping is a value (it replaces)."""
    out = []
    for k, v in (overrides or {}).items():
        path = f"{prefix}.{k}" if prefix else str(k)
        if isinstance(v, dict) and v and set(v) != {"value", "unit"}:    # not a quantity
            out += flatten_overrides(v, path)
        else:
            out.append((path, v))
    return out


def load_merged(path: Path, overrides: dict | None = None,
                origin: str = COMMAND_LINE) -> tuple[Tree, tuple]:
    """The test file merged over the file it ``extends``, with ``overrides`` (key paths or
    nested, `flatten_overrides`) written into it by `keypath.assign`, each value remembering
    ``origin``. Paths under ``stage.`` address the stage YAML: they are returned as
    ``((path, value, origin), ...)`` for `load_stage`."""
    from .. import keypath
    data = load_tree(path, "test")
    stage_settings = []
    for p, v in flatten_overrides(overrides):
        if p.startswith(STAGE_PREFIX):
            stage_settings.append((p[len(STAGE_PREFIX):], v, origin))
        else:
            keypath.assign(data, p, v, origin=origin, what=f"the test config {path.name}")
    return data, tuple(stage_settings)


def _channel(sec: Section) -> ChannelSpec:
    point = sec.string("point")
    name, d = parse_direction(sec, "direction")
    sec.finish()
    return ChannelSpec(point, name, d, sec.source("point"), sec.key_path("point"))


def _range(sec: Section, key: str):
    v = sec.raw(key, "auto")
    if v == "auto":
        return None
    return sec.quantity(key, "voltage", positive=True, **_b("voltage"))


def _check_ranges(a: Section, acq: AcquisitionSpec, hammer: HammerSpec,
                  sensor: SensorSpec, noise_response_ms2: float, path: Path, h: Section,
                  s: Section, n: Section) -> None:
    """A fixed input range must hold what it is to measure, or every hit is rejected as an
    overload: the force range the nominal hit's peak voltage (force x the hammer's
    sensitivity), the response range more than the noise floor's peaks (`NOISE_PEAK_RMS`
    x its rms voltage: noise alone would fill a smaller range in every record). Of the
    values in a failed check, the one written last is named (`_cross_error`)."""
    if acq.force_range_v is not None:
        peak_v = hammer.force_n * hammer.sensitivity_v_per_n
        if acq.force_range_v < peak_v:
            raise _cross_error(path, (a, "force_range"), [(h, "force"), (h, "sensitivity")],
                               f"is below the nominal hit's peak {peak_v:.3g} V",
                               f" ({hammer.force_n:g} N x {hammer.sensitivity_v_per_n * 1e3:.4g}"
                               f" mV/N)", ": every hit would overload")
    if acq.response_range_v is not None:
        from ..sensors.accelerometer import SENSORS
        v_per_ms2 = SENSORS[sensor.model].charge_sensitivity_c_per_ms2 * \
            sensor.amplifier_gain_v_per_c
        floor_v = NOISE_PEAK_RMS * noise_response_ms2 * v_per_ms2
        if acq.response_range_v <= floor_v:
            raise _cross_error(path, (a, "response_range"),
                               [(n, "response"), (s, "amplifier_gain"), (s, "model")],
                               f"must exceed the noise floor's peaks {floor_v:.3g} V",
                               f" ({NOISE_PEAK_RMS:g} x {noise_response_ms2:g} m/s^2 rms x "
                               f"{v_per_ms2 * 1e3:.4g} mV/(m/s^2))",
                               ": every record overloads")


def _check_double_hit(p: Section, proc: "ProcessingSpec", hammer: HammerSpec,
                      noise_force_n: float, path: Path, h: Section, n: Section) -> None:
    """The double-hit threshold x the nominal force must stand above the force noise's
    peaks (`NOISE_PEAK_RMS` x its rms): below, the noise after every hit reads as a second
    hit (a threshold of 0 rejects every hit)."""
    floor = NOISE_PEAK_RMS * noise_force_n
    if proc.double_hit_threshold * hammer.force_n <= floor:
        need = floor / hammer.force_n
        raise _cross_error(path, (p, "double_hit_threshold"), [(n, "force"), (h, "force")],
                           f"must exceed {need:.3g}", f" ({NOISE_PEAK_RMS:g} x {noise_force_n:g}"
                           f" N rms force noise / {hammer.force_n:g} N nominal force)",
                           ": every hit would read as a double hit")


def _cross_error(path: Path, checked: tuple, others: list, rule: str, detail: str,
                 outcome: str) -> InputError:
    """The error of a check between values that may come from different files: it names
    the value written last, the one just changed. Files rank base < ``path`` < override
    (command line, campaign). ``checked`` (the value ``rule`` is about: "must exceed
    0.167") is named unless one of ``others`` was written later; then the message says
    the checked value and where it was set, and leaves out the ``detail`` of the rule's
    figure to stay on one line."""
    sec, key = checked
    bases = extends_bases(path, "test")
    here = os.path.realpath(path)

    def rank(src) -> int:
        if not src or src == COMMAND_LINE:
            return 2 if src else 0
        real = os.path.realpath(src)
        return 0 if real in bases else 1 if real == here else 2

    best, best_rank = checked, rank(sec.source(key))
    for o_sec, o_key in others:
        r = rank(o_sec.source(o_key))
        if r > best_rank:
            best, best_rank = (o_sec, o_key), r
    if best is checked:
        return sec.error(key, rule + detail + outcome, sec.data[key])
    b_sec, b_key = best
    return b_sec.error(b_key, f"with it, {sec.key_path(key)} ({short_repr(sec.data[key], 24)}"
                              f", {_file_words(sec.source(key))}) {rule}{outcome}",
                       b_sec.data[b_key])


def _file_words(src) -> str:
    """A config file named briefly in a message about another file's value: a shipped
    test config by its name, another by the shorter of its relative and absolute path."""
    if not src or src == COMMAND_LINE:
        return str(src)
    if os.path.dirname(os.path.realpath(src)) == os.path.realpath(shipped("test")):
        return f"shipped {os.path.basename(src)}"
    rel = os.path.relpath(src)
    return rel if len(rel) < len(str(src)) else str(src)


# the shipped plan, for telling which key makes a job large
_NOMINAL = {"resolution": 8192, "runs": 4, "max_hits_per_run": 60}


def size_key(acq, written) -> str:
    """The acquisition key that makes a job large: the one grown most over the shipped
    plan (``resolution``, or ``bandwidth`` when ``written`` has no resolution; ``runs``;
    ``max_hits_per_run``, or ``hits_per_run`` when that is what drives it)."""
    n = round(2.56 * round(acq.bandwidth_hz / acq.resolution_hz))
    growth = {"resolution": n / _NOMINAL["resolution"], "runs": acq.runs / _NOMINAL["runs"],
              "max_hits_per_run": acq.max_hits_per_run / _NOMINAL["max_hits_per_run"]}
    key = max(growth, key=growth.get)
    if key == "max_hits_per_run" and acq.hits_per_run * 3 > acq.max_hits_per_run:
        key = "hits_per_run"
    if key == "resolution" and "resolution" not in written:
        key = "bandwidth"
    return key


def _check_size(a: Section, acq, n_responses: int) -> None:
    """Refuse a test whose estimated memory or time is beyond the limits (`limits`),
    naming the key that makes it large."""
    n = round(2.56 * round(acq.bandwidth_hz / acq.resolution_hz))
    nbytes, seconds = estimate_test_job(n, n_responses, acq.runs, acq.hits_per_run,
                                        acq.max_hits_per_run)
    key = size_key(acq, a.data)
    check_job(f"this test ({acq.runs} runs, up to {acq.max_hits_per_run} hits of {n} samples)",
              nbytes, seconds, file=a.source(key), key=a.key_path(key), value=a.data.get(key))


def _set_in(sec: Section, key: str, other: Section, other_key: str) -> str:
    """", set in FILE" when ``sec.key`` was written in another file than ``other.other_key``
    (for a check between two values from different files)."""
    a, b = sec.source(key), other.source(other_key)
    return f", set in {a}" if a and a != b else ""


def load_test(name_or_path: str | Path, overrides: dict | None = None,
              origin: str = COMMAND_LINE) -> TestSpec:
    """Read a test config; ``overrides`` (key paths or a nested mapping, written by
    ``origin``: the command line, or a campaign file) are set in it last (`load_merged`)."""
    path = resolve_test_path(str(name_or_path))
    data, stage_settings = load_merged(path, overrides, origin)
    return spec_from_tree(path, data, stage_settings)


def spec_from_tree(path: Path, data: Tree, stage_settings: tuple = (), *,
                   channels: bool = True) -> TestSpec:
    """The `TestSpec` of a test file already merged (`load_merged`). With ``channels``
    False the file names no excitation and responses (a modal survey, `hammerlab.survey`,
    whose channels rove and are read by its own loader): ``excitation`` is None,
    ``responses`` empty, and the size check is the caller's."""
    try:
        return _spec(path, data, stage_settings, channels)
    except InputError as exc:
        better = _written_as(path, exc) or (_unknown_first(path, data, exc) if channels
                                            else None)
        raise better or exc from None


def _spec(path: Path, data: Tree, stage_settings: tuple, channels: bool) -> TestSpec:
    root = Section(data, str(path))
    name = root.name("name", path.stem)
    desc = root.string("description", "")
    stage_path = root.config_path("stage", "stage")
    stage_overrides = root.raw("stage_overrides", Tree())
    if not isinstance(stage_overrides, dict):
        raise root.error("stage_overrides", "expected a mapping merged over the stage config",
                         stage_overrides)
    table_path = root.config_path("table", "table")
    seed = root.number("seed", integer=True, lo=0, hi=MAX_SEED)
    pose = _pose(root.section("pose", None))
    motors = root.string("motors", None, choices=["servo", "free"]) if root.has("motors") else None
    excitation = _channel(root.section("excitation")) if channels else None
    responses = tuple(_channel(s) for s in root.sections("responses")) if channels else ()
    if channels and not responses:
        raise root.error("responses", "at least one response channel is needed", [])
    shows = _shows(root)
    rows = _table_rows(root, table_path)
    h = root.section("hammer")
    hammer = _hammer(h)
    s = root.section("sensor")
    sensor = _sensor(s)
    a = root.section("acquisition")
    acq = _acquisition(a, hammer, path)
    if channels:
        _check_size(a, acq, len(responses))
    n = root.section("noise")
    noise = n.fields(_NOISE)
    n.finish()
    _check_ranges(a, acq, hammer, sensor, noise["response"], path, h, s, n)
    p = root.section("processing")
    proc = _processing(p, a, acq)
    _check_double_hit(p, proc, hammer, noise["force"], path, h, n)
    root.finish()
    resolved = plain(data)
    resolved.pop("extends", None)
    resolved["stage"], resolved["table"] = str(stage_path), str(table_path)
    return TestSpec(name, desc, str(path), stage_path, table_path, seed, pose, motors,
                    excitation, responses, shows, rows, hammer, sensor, acq, noise["force"],
                    noise["response"], proc, stage_overrides, resolved, stage_settings)


#: the sections of a test file that are mappings of settings, in every file of its chain
MAPPING_SECTIONS = ("hammer", "sensor", "acquisition", "noise", "processing", "pose",
                    "excitation", "stage_overrides")


#: the top-level keys of a test file (`_spec` reads these and no other)
TOP_KEYS = ("extends", "name", "description", "stage", "stage_overrides", "table", "seed",
            "pose", "motors", "excitation", "responses", "shows", "table_rows", "hammer",
            "sensor", "acquisition", "noise", "processing")


def _unknown_first(path: Path, data: Tree, exc: InputError) -> InputError | None:
    """For a key missing from a test, the unknown top-level key of its chain if there is
    one, named in the file that wrote it: a section renamed by a typo (``sensr:`` in
    common.yaml) shows up as a key missing from the section, but the typo is the cause.
    None when no key is unknown or ``exc`` is not a missing key."""
    if not exc.message.startswith("missing required key") or not isinstance(data, dict):
        return None
    unknown = [k for k in data if k not in TOP_KEYS]
    if not unknown:
        return None
    import difflib
    k = unknown[0]
    near = difflib.get_close_matches(str(k), TOP_KEYS, n=1)
    hint = f" (did you mean {near[0]}?)" if near else ""
    return Section(data, str(path)).error(k, f"unknown key{hint}; {exc.key or 'a key'} is "
                                             f"missing", data[k])


def _written_as(path: Path, exc: InputError) -> InputError | None:
    """The better error for ``exc`` when a file of the extends chain wrote a section as
    something else than a mapping (a ``sensor: [1, 2]`` in common.yaml, replaced by the
    mapping of the file that extends it, shows up as a key missing from the mapping): that
    file and section, or None."""
    top = (exc.key or "").split(".")[0].split("[")[0]
    if top not in MAPPING_SECTIONS:
        return None
    for base in sorted(extends_bases(path, "test")):
        try:
            raw = load_yaml(base)
        except InputError:
            continue
        if top in raw and not isinstance(raw[top], dict):
            return InputError(f"must be a mapping of keys (the {top} settings), not a "
                              f"{type(raw[top]).__name__}", file=base, key=top, value=raw[top])
    return None


def _pose(ps: Section) -> Tree:
    """The test's pose {axis: m}, each value remembering the file that wrote it."""
    pose = Tree()
    for k, _ in ps.items():
        pose[k] = ps.quantity(k, "length", lo=B["length"][0], hi=B["length"][1])
        pose.origin[k] = ps.source(k)
    return pose


def _shows(root: Section) -> tuple:
    from ..structure.model import DOF_NAMES
    shows = root.raw("shows", [])
    if not isinstance(shows, list) or not all(x in DOF_NAMES for x in shows):
        raise root.error("shows", f"expected a list of motions ({', '.join(DOF_NAMES)})",
                         shows)
    return tuple(shows)


def _table_rows(root: Section, table_path: Path) -> tuple | None:
    """The rows of the modal table the test compares, None for all; the table is read now
    (a bad table fails here, not later)."""
    rows = root.raw("table_rows", None)
    if rows is not None and not (isinstance(rows, list) and all(isinstance(r, int) for r in rows)):
        raise root.error("table_rows", "expected a list of table row numbers", rows)
    from ..comparison.table import load_table
    known = [t.row for t in load_table(table_path)]
    bad = [r for r in rows or () if r not in known]
    if bad:
        raise root.error("table_rows", f"no such row in {table_path.name}; rows are "
                                       f"{known[0]}-{known[-1]}", bad)
    return None if rows is None else tuple(rows)


_HAMMER = (
    Field("model", "text"),
    Field("head_mass", "mass", positive=True, bounds="mass", attr="head_mass_kg"),
    Field("sensitivity", "voltage_per_force", positive=True, bounds="voltage_per_force",
          attr="sensitivity_v_per_n"),
    Field("range", "force", positive=True, bounds="force", attr="range_n"),
    Field("tip", "text"),
    Field("force", "force", positive=True, bounds="force", attr="force_n"),
    Field("force_cv", "number", bounds=(0.0, 1.0)),
    Field("position_std", "length", nonnegative=True, bounds=(None, 0.1),
          attr="position_std_m"),
    Field("double_hit_probability", "number", bounds=(0.0, 1.0)),
    Field("double_hit_delay", "time", shape=(2,), nonnegative=True, bounds=(None, 1.0),
          attr="double_hit_delay_s"),
    Field("double_hit_ratio", "dimensionless", shape=(2,), nonnegative=True),
    Field("overload_probability", "number", bounds=(0.0, 1.0)),
    Field("overload_factor", "number", bounds=(1.0, 1000.0)),
)


def _hammer(h: Section) -> HammerSpec:
    f = h.fields(_HAMMER)
    h.finish()
    hammer = HammerSpec(**{**f, "double_hit_delay_s": tuple(f["double_hit_delay_s"]),
                           "double_hit_ratio": tuple(f["double_hit_ratio"])})
    if hammer.force_n > hammer.range_n:
        raise h.error("force", "nominal force above the hammer's range", h.data["force"])
    from ..excitation.hammer import ENDEVCO_2302_10
    tips = [t.name for t in ENDEVCO_2302_10.tips]
    if hammer.tip not in tips:
        raise h.error("tip", f"unknown tip; known: {', '.join(tips)}", hammer.tip)
    lo_d, hi_d = hammer.double_hit_delay_s
    if lo_d > hi_d:
        raise h.error("double_hit_delay", "lower end above upper end", h.data["double_hit_delay"])
    lo_r, hi_r = hammer.double_hit_ratio
    if lo_r > hi_r or hi_r > 1.0:
        raise h.error("double_hit_ratio", "must be [min, max] with min <= max <= 1 "
                      "(a rebound is weaker than the hit)", h.data["double_hit_ratio"])
    return hammer


_SENSOR = (
    Field("transverse_angle", "angle", 0.0, bounds="angle", attr="transverse_angle_rad"),
    Field("amplifier_gain", "voltage_per_charge", positive=True, bounds="voltage_per_charge",
          attr="amplifier_gain_v_per_c"),
    Field("added_mass", "boolean", True),
    Field("amplifier_range", "voltage", 10.0, positive=True, bounds="voltage",
          attr="amplifier_range_v"),
)


def _sensor(s: Section) -> SensorSpec:
    from ..sensors.accelerometer import SENSORS
    model = s.string("model")
    if model not in SENSORS:
        raise s.error("model", f"unknown sensor; known: {', '.join(sorted(SENSORS))}", model)
    sensor = SensorSpec(model, **s.fields(_SENSOR))
    s.finish()
    return sensor


_PLAN = (Field("bandwidth", "frequency", positive=True, bounds="bandwidth", attr="bandwidth_hz"),
         Field("resolution", "frequency", positive=True, bounds="resolution",
               attr="resolution_hz"))
_ADC = (Field("adc_bits", "integer", bounds=(8, 32)),)
_RUNS = (
    Field("autorange_headroom", "number", 2.0, bounds=(1.0, 100.0),
          provenance="[chosen] twice the largest signal of the autorange hits"),
    Field("trigger_level", "force", bounds="force", attr="trigger_level_n"),
    Field("pretrigger", "time", nonnegative=True, bounds="time", attr="pretrigger_s"),
    Field("runs", "integer", bounds=(1, None)),
    Field("hits_per_run", "integer", bounds=(1, None)),
    Field("max_hits_per_run", "integer", bounds=(1, None)),
)


def _acquisition(a: Section, hammer: HammerSpec, path: Path) -> AcquisitionSpec:
    plan = a.fields(_PLAN)
    bw, df = plan["bandwidth_hz"], plan["resolution_hz"]
    lines = bw / df
    if abs(lines - round(lines)) > 1e-9 * lines:
        raise a.error("resolution", f"does not divide the bandwidth {bw:g} Hz into whole "
                                    f"spectral lines ({lines:g})", a.data["resolution"])
    from ..sensors.daq import DAQ
    try:                               # the acquisition plan (whole lines and samples)
        DAQ(bandwidth_hz=bw, resolution_hz=df)
    except ValueError as exc:
        raise a.error("resolution", str(exc), a.data["resolution"]) from None
    acq = AcquisitionSpec(**plan, **a.fields(_ADC), force_range_v=_range(a, "force_range"),
                          response_range_v=_range(a, "response_range"), **a.fields(_RUNS))
    _check_trigger(a, acq, hammer)
    _check_hits(a, acq, path)
    a.finish()
    return acq


def _check_trigger(a: Section, acq: AcquisitionSpec, hammer: HammerSpec) -> None:
    """The trigger fires on every hit but the rare weak ones, and the pretrigger fits."""
    import math
    if acq.trigger_level_n <= 0:
        raise a.error("trigger_level", "must be above zero (a trigger needs a rising force)",
                      a.data["trigger_level"])
    sigma = math.sqrt(math.log1p(hammer.force_cv ** 2))
    weakest = hammer.force_n * math.exp(-sigma * sigma / 2 - 3 * sigma)  # lognormal, -3 sigma
    if acq.trigger_level_n >= min(hammer.range_n, weakest):
        raise a.error("trigger_level", f"impossible: above the weakest hits "
                                       f"({weakest:.3g} N, 3 sigma below the nominal "
                                       f"{hammer.force_n:g} N)", a.data["trigger_level"])
    record_s = 1.0 / acq.resolution_hz
    if acq.pretrigger_s >= 0.5 * record_s:
        raise a.error("pretrigger", f"must be shorter than half the {record_s:g} s record",
                      a.data["pretrigger"])


def _check_hits(a: Section, acq: AcquisitionSpec, path: Path) -> None:
    """max_hits_per_run >= hits_per_run; of two values from different files, the one a
    more derived file (or an override) wrote is named: it is the one just changed."""
    if acq.max_hits_per_run >= acq.hits_per_run:
        return
    bases = extends_bases(path, "test")
    src_max = a.source("max_hits_per_run")
    if src_max and src_max != a.source("hits_per_run") and os.path.realpath(src_max) in bases:
        raise a.error("hits_per_run", f"must not exceed max_hits_per_run "
                      f"({acq.max_hits_per_run}, set in {src_max})", a.data["hits_per_run"])
    raise a.error("max_hits_per_run", f"must be at least hits_per_run "
                  f"({acq.hits_per_run}{_set_in(a, 'hits_per_run', a, 'max_hits_per_run')})",
                  a.data["max_hits_per_run"])


_NOISE = (Field("force", "force", nonnegative=True, bounds="force"),
          Field("response", "acceleration", nonnegative=True, bounds="acceleration"))
_WINDOWS = (Field("force_window", "time", positive=True, bounds="time", attr="force_window_s"),
            Field("force_taper", "time", nonnegative=True, bounds="time", attr="force_taper_s"))
_TAU = Field("exponential_tau", "time", positive=True, bounds=(1e-3, 3600.0),
             attr="exponential_tau_s")
_BAND = (
    Field("exponential_on_force", "boolean", True),
    Field("min_frequency", "frequency", nonnegative=True, bounds="frequency", attr="f_min_hz"),
    Field("max_frequency", "frequency", positive=True, bounds="frequency", attr="f_max_hz"),
    Field("prominence_db", "number", bounds=(0.0, 200.0)),
    Field("min_coherence", "number", bounds=(0.0, 1.0)),
    Field("double_hit_threshold", "number", bounds=(0.0, 1.0)),
    Field("method", "text", "polymax", choices=METHODS),
    Field("max_order", "integer", 60, bounds=(4, 200),
          provenance="[chosen] enough poles for the stage's band with room for noise"),
)


def _processing(p: Section, a: Section, acq: AcquisitionSpec) -> ProcessingSpec:
    windows = p.fields(_WINDOWS)
    tau = None if p.raw("exponential_tau", "off") == "off" else _TAU.read(p)
    proc = ProcessingSpec(**windows, exponential_tau_s=tau, **p.fields(_BAND))
    bw, record_s = acq.bandwidth_hz, 1.0 / acq.resolution_hz
    if proc.f_max_hz > bw:
        raise p.error("max_frequency", f"above the acquisition bandwidth {bw:g} Hz",
                      p.data["max_frequency"])
    if proc.force_window_s + proc.force_taper_s >= record_s:
        raise p.error("force_window", "with its taper, longer than the record",
                      p.data["force_window"])
    if proc.force_window_s < acq.pretrigger_s + FORCE_SETTLE_S:
        raise p.error("force_window", f"must cover the pretrigger ({acq.pretrigger_s * 1e3:g} ms"
                                      f"{_set_in(a, 'pretrigger', p, 'force_window')}) "
                                      f"+ the pulse and the anti-alias filter's settling "
                                      f"({FORCE_SETTLE_S * 1e3:g} ms)", p.data["force_window"])
    if proc.f_min_hz >= proc.f_max_hz:
        raise p.error("min_frequency", "must be below max_frequency", p.data["min_frequency"])
    p.finish()
    return proc
