"""Random sweep parameters: seeded draws from distributions written with units.

A distribution is a mapping in a campaign file::

    stage.bearings.coarse_vertical.stiffness: {distribution: normal, mean: 75 N/um, std: 10 %}
    pose.x: {distribution: uniform, low: -100 mm, high: 100 mm}
    stage.bearings.air_foot.stiffness: {distribution: lognormal, median: 100 N/um, sigma: 0.1}
    sensor.model: {distribution: choice, values: [CA-YD-106, CA-YD-117], weights: [1, 3]}

Numbers are drawn in the unit of the location value (``mean``, ``low`` or ``median``) and
written back as text in that unit with 6 significant digits (``"73.2184 N/um"``), so the
value in the case config, in the index and in the case id are the same string. A spread
written in ``%`` (``std: 10 %``) is relative to ``mean``. ``sigma`` of the lognormal is the
standard deviation of ln(value) (dimensionless).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import units
from ..errors import InputError

DIGITS = 6
split_quantity = units.split_quantity     # the one number-with-unit reader


def _in_unit(value, unit: str) -> float:
    """``value`` (number with unit) expressed in ``unit``; dimensions must agree."""
    x, u = split_quantity(value)
    if u == unit:
        return x
    a, b = units.parse_unit(u or "1"), units.parse_unit(unit or "1")
    if tuple(map(float, a.dim)) != tuple(map(float, b.dim)):
        raise ValueError(f"unit '{u or 'none'}' does not match the unit '{unit or 'none'}' "
                         f"of the location value")
    return x * a.factor / b.factor


@dataclass(frozen=True)
class Distribution:
    """One random parameter. ``params`` are numbers in ``unit`` (or the choice values)."""

    kind: str
    unit: str
    params: dict
    integer: bool = False

    def draw(self, rng: np.random.Generator, n: int) -> list:
        p = self.params
        if self.kind == "choice":
            idx = rng.choice(len(p["values"]), size=n, p=p["weights"])
            return [p["values"][i] for i in idx]
        if self.kind == "normal":
            x = rng.normal(p["mean"], p["std"], size=n)
        elif self.kind == "uniform":
            x = rng.uniform(p["low"], p["high"], size=n)
        else:                                               # lognormal
            x = p["median"] * np.exp(rng.normal(0.0, p["sigma"], size=n))
        return [self._write(float(v)) for v in x]

    def _write(self, x: float):
        if self.integer:
            return int(round(x))
        text = f"{x:.{DIGITS}g}"
        return f"{text} {self.unit}" if self.unit else float(text)


_KINDS = {"normal": ("mean", "std"), "uniform": ("low", "high"),
          "lognormal": ("median", "sigma"), "choice": ("values",)}


def parse_distribution(spec, *, file: str, key: str) -> Distribution:
    """Read one distribution mapping; every mistake names file, key and value."""
    def bad(msg, sub=None, value=None):
        return InputError(msg, file=file, key=f"{key}.{sub}" if sub else key,
                          value=spec if sub is None else value, has_value=True)

    if not isinstance(spec, dict):
        raise bad("expected a mapping such as {distribution: normal, mean: 75 N/um, std: 10 %}")
    kind = spec.get("distribution")
    if kind not in _KINDS:
        raise bad(f"unknown distribution; known: {', '.join(_KINDS)}", "distribution", kind)
    allowed = set(_KINDS[kind]) | {"distribution", "integer"} | ({"weights"} if kind == "choice"
                                                                  else set())
    for k in spec:
        if k not in allowed:
            raise bad(f"unknown key for a {kind} distribution; known: "
                      f"{', '.join(sorted(allowed))}", k, spec[k])
    for k in _KINDS[kind]:
        if k not in spec:
            raise bad(f"a {kind} distribution needs '{k}'", k, None)
    integer = spec.get("integer", False)
    if not isinstance(integer, bool):
        raise bad("expected true or false", "integer", integer)

    if kind == "choice":
        values = spec["values"]
        if not isinstance(values, list) or not values:
            raise bad("expected a non-empty list of values", "values", values)
        w = spec.get("weights")
        if w is None:
            weights = None
        else:
            if (not isinstance(w, list) or len(w) != len(values)
                    or any(isinstance(x, bool) or not isinstance(x, (int, float)) or x < 0
                           for x in w) or sum(w) <= 0):
                raise bad(f"expected {len(values)} non-negative numbers, not all zero",
                          "weights", w)
            weights = [x / sum(w) for x in w]
        return Distribution("choice", "", {"values": list(values), "weights": weights})

    loc_key = _KINDS[kind][0]
    try:
        loc, unit = split_quantity(spec[loc_key])
    except ValueError as exc:
        raise bad(str(exc), loc_key, spec[loc_key]) from None
    if not math.isfinite(loc):
        raise bad("must be finite", loc_key, spec[loc_key])
    params = {loc_key: loc}
    if kind == "normal":
        raw = spec["std"]
        try:
            x, u = split_quantity(raw)
        except ValueError as exc:
            raise bad(str(exc), "std", raw) from None
        if u == "%" and unit != "%" and loc == 0:
            raise bad("a std in % of a zero mean is zero; give the std with a unit",
                      loc_key, spec[loc_key])
        try:
            std = abs(loc) * x / 100.0 if (u == "%" and unit != "%") else _in_unit(raw, unit)
        except ValueError as exc:
            raise bad(str(exc), "std", raw) from None
        if not (std > 0 and math.isfinite(std)):
            raise bad("the standard deviation must be positive", "std", raw)
        params["std"] = abs(std)
    elif kind == "uniform":
        raw = spec["high"]
        try:
            high = _in_unit(raw, unit)
        except ValueError as exc:
            raise bad(str(exc), "high", raw) from None
        if not high > loc:
            raise bad(f"must be above low ({spec['low']})", "high", raw)
        params["high"] = high
    else:
        if not loc > 0:
            raise bad("the median of a lognormal must be positive", "median", spec["median"])
        raw = spec["sigma"]
        if isinstance(raw, bool) or not isinstance(raw, (int, float)) or not raw > 0 \
                or not math.isfinite(raw):
            raise bad("sigma (std of ln value) must be a positive plain number", "sigma", raw)
        params["sigma"] = float(raw)
    return Distribution(kind, unit, params, integer)
