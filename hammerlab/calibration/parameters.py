"""The parameter file: which physical values of the stage YAML are free, within which bounds.

Format (configs/calibration.yaml)::

    measurement_uncertainty: 1 %      # assumed 1-sigma relative error of table frequencies
    parameters:
      bearings.coarse_vertical.stiffness:
        lower: 52.5 N/um              # bounds carry units when the stage value does
        upper: 97.5 N/um
        also: [other.key.path]        # optional: tied paths set to the same value
        reason: +-30 % of the paper's 75 N/um   # why the bounds are physical

A path in ``also`` written ``-path`` gets the negated value (mirror-symmetric pads).
Every mistake is an `InputError` naming the parameter file, the key and the value.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from pathlib import Path

from .. import units
from ..configio import Section, load_yaml
from ..errors import InputError
from .. import keypath

MAX_PARAMETERS = 24
DEFAULT_MEASUREMENT_UNCERTAINTY = 0.01


@dataclass(frozen=True)
class Parameter:
    """One free parameter; values are SI floats, ``unit`` is how it is written."""

    key: str
    unit: str                 # '' for a plain number
    lower: float
    upper: float
    start: float
    also: tuple = ()          # ((path, sign), ...)
    reason: str = ""

    @property
    def log_scale(self) -> bool:
        """Positive ranges are searched in ln p (stiffnesses over decades)."""
        return self.lower > 0

    def to_unit(self, value_si: float) -> float:
        return value_si / _factor(self.unit)

    def fmt(self, value_si: float, digits: int = 4) -> str:
        return f"{self.to_unit(value_si):.{digits}g} {self.unit}".strip()

    def to_u(self, value_si):
        """Parameter value -> normalised search coordinate in [0, 1]."""
        if self.log_scale:
            return (math.log(value_si) - math.log(self.lower)) / \
                (math.log(self.upper) - math.log(self.lower))
        return (value_si - self.lower) / (self.upper - self.lower)

    def from_u(self, u: float) -> float:
        u = min(max(float(u), 0.0), 1.0)
        if self.log_scale:
            return math.exp(math.log(self.lower) + u * (math.log(self.upper) - math.log(self.lower)))
        return self.lower + u * (self.upper - self.lower)


@dataclass(frozen=True)
class ParameterSet:
    parameters: tuple
    measurement_uncertainty: float
    file: str

    def __len__(self):
        return len(self.parameters)

    @property
    def keys(self) -> list[str]:
        return [p.key for p in self.parameters]

    def start(self) -> list[float]:
        return [p.start for p in self.parameters]

    def apply(self, stage_data: dict, values) -> dict:
        """A deep copy of the stage mapping with ``values`` (SI) written at the key paths."""
        data = copy.deepcopy(stage_data)
        for p, v in zip(self.parameters, values):
            for path, sign in ((p.key, 1.0),) + tuple(p.also):
                t = keypath.locate(data, path, file=self.file, key=f"parameters.{p.key}")
                _, unit = t.read()
                if t.inner:       # a number inside '[...] unit': write it in that unit
                    t.write(sign * v / _factor(unit), unit)
                else:
                    t.write(sign * v / _factor(p.unit), p.unit)
        return data


def _factor(unit: str) -> float:
    return units.parse_unit(unit).factor if unit else 1.0


def _dim(unit: str):
    return tuple(float(x) for x in units.parse_unit(unit or "1").dim)


def _bound(sec: Section, key: str, target_unit: str) -> tuple[float, str]:
    v = sec.raw(key)
    sc = keypath.split_scalar(v)
    if sc is None:
        raise sec.error(key, "expected a number with a unit", v)
    num, unit = sc
    if target_unit and not unit:
        raise sec.error(key, f"a bound needs a unit (the stage writes this value in "
                             f"{target_unit})", v)
    try:
        if _dim(unit) != _dim(target_unit):
            raise sec.error(key, f"unit '{unit}' does not match the stage value's unit "
                                 f"'{target_unit or 'plain number'}'", v)
        return num * _factor(unit), unit
    except units.UnitError as exc:
        raise sec.error(key, str(exc), v) from None


def load_parameters(path: str | Path, stage_data: dict) -> ParameterSet:
    """Read and check a parameter file against the (loaded) stage mapping."""
    path = str(path)
    root = Section(load_yaml(path), path)
    root.string("description", "")
    sigma = root.number("measurement_uncertainty", DEFAULT_MEASUREMENT_UNCERTAINTY,
                        lo=1e-6, hi=0.5)
    psec = root.section("parameters")
    items = psec.items()
    if not items:
        raise psec.error(None, "no parameters given", {})
    if len(items) > MAX_PARAMETERS:
        raise psec.error(None, f"{len(items)} parameters; at most {MAX_PARAMETERS} are "
                               "allowed (fewer explain a table better)", len(items))
    out = [_parameter(key, spec, stage_data, path) for key, spec in items]
    root.finish()
    return ParameterSet(tuple(out), sigma, path)


def _parameter(key: str, spec, stage_data: dict, path: str) -> Parameter:
    """One free parameter: the stage value at key path ``key``, its bounds and start in
    the stage value's dimension, and the values tied to it."""
    where = f"parameters.{key}"
    target = keypath.locate(stage_data, key, file=path, key=where)
    current, target_unit = target.read()
    if not isinstance(spec, dict):
        raise InputError("expected a mapping with lower and upper", file=path, key=where,
                         value=spec)
    s = Section(spec, path, where)
    lo, lo_unit = _bound(s, "lower", target_unit)
    hi, hi_unit = _bound(s, "upper", target_unit)
    if lo > hi:
        raise s.error("lower", f"lower bound above the upper bound "
                               f"{s.data['upper']}", s.data["lower"])
    if lo == hi:
        raise s.error("upper", "upper bound equals the lower bound: the parameter is "
                               "not free", s.data["upper"])
    unit = lo_unit or hi_unit or target_unit
    start = _bound(s, "start", target_unit)[0] if s.has("start") \
        else current * _factor(target_unit)
    if not lo <= start <= hi:
        raise s.error("start" if s.has("start") else "lower",
                      f"the start value {start / _factor(unit):g} {unit} lies outside "
                      f"[{s.data['lower']}, {s.data['upper']}]",
                      s.data.get("start", current))
    also = _also(s, stage_data, path, where, target_unit)
    reason = s.string("reason", "")
    s.finish()
    return Parameter(key, unit, lo, hi, start, also, reason)


def _also(s: Section, stage_data: dict, path: str, where: str, target_unit: str) -> tuple:
    """The key paths tied to a parameter (``-path`` moves against it), each of the
    parameter's dimension: ((path, sign), ...)."""
    raw = s.raw("also", [])
    if not isinstance(raw, list):
        raise s.error("also", "expected a list of key paths", raw)
    also = []
    for i, a in enumerate(raw):
        if not isinstance(a, str):
            raise s.error(f"also[{i}]", "expected a key path", a)
        sign = -1.0 if a.startswith("-") else 1.0
        apath = a.lstrip("-").strip()
        t = keypath.locate(stage_data, apath, file=path, key=f"{where}.also[{i}]")
        _, u = t.read()
        if _dim(u) != _dim(target_unit):
            raise s.error(f"also[{i}]", f"tied value has unit '{u}', the parameter "
                                        f"'{target_unit}'", a)
        also.append((apath, sign))
    return tuple(also)


def check_bounds(params: ParameterSet, stage_path, stage_data: dict) -> None:
    """Refuse, before any fit, bounds at which the stage itself is not valid (a hollow
    fraction above its 0.95, a stiffness beyond the plausibility bounds): the stage is
    loaded with each parameter at its lower and its upper bound (the others at their
    start), and a refusal names the parameter file and the bound."""
    from ..structure.config import load_stage
    start = params.start()
    for j, p in enumerate(params.parameters):
        for which, v in (("lower", p.lower), ("upper", p.upper)):
            values = list(start)
            values[j] = v
            try:
                load_stage(stage_path, data=params.apply(stage_data, values))
            except InputError as exc:
                raise InputError(f"the stage is not valid at this bound: {exc.message}",
                                 file=params.file, key=f"parameters.{p.key}.{which}",
                                 value=p.fmt(v)) from None
