"""The units layer: every physical value in a config is a number *with* its unit.

``parse("75 N/um", "stiffness")`` returns 7.5e7 (N/m). Vectors are written
``"[288, 319, 33] mm"`` (one unit for all entries, quoted in YAML: a text) and come back as
float arrays in SI; ``{value: [288, 319, 33], unit: mm}`` is the same quantity as a
mapping.
A dimensional value without a unit, or with a unit of the wrong dimension, is an error,
and so is a number that is not finite (``.nan``, ``.inf``, or one that overflows in SI).

Dimensions are vectors of exponents of (kg, m, s, A, K, rad). The plane angle is kept as a
dimension of its own (SI counts it as 1), so that the units that differ only by it cannot
be confused: ``N m/rad`` is a rotational stiffness and ``N m`` a torque, ``30`` is not an
angle, and a frequency written in ``rad/s`` is an angular frequency. Between the two
frequencies the conversion is made, not skipped: ``parse("10053.1 rad/s", "frequency")``
is 1600 Hz (``f = omega / 2 pi``) and ``parse("1600 Hz", "angular_frequency")`` is
10053.1 rad/s. ``%`` (1e-2) and ``ppm`` (1e-6) are dimensionless; ``deg`` is pi/180 rad.

Every number-with-unit text is read by one pattern, `NUMBER_UNIT` (`split_quantity`), which
the campaign sweeps and the calibration key paths use too.
"""

from __future__ import annotations

import functools
import math
import re
from dataclasses import dataclass

import numpy as np

from .errors import UnitError, short_repr


def _q(text) -> str:
    """A unit expression quoted in an error message, shortened (a 4 MB value stays one line)."""
    return short_repr(str(text), 40)

__all__ = ["UnitError", "Unit", "DIMENSIONS", "SI_UNIT", "NUMBER", "NUMBER_UNIT",
           "parse_unit", "parse", "split_quantity", "fmt"]

# base dimension order: kg, m, s, A, K, rad
_N_BASE = 6


def _dim(kg=0, m=0, s=0, A=0, K=0, rad=0):
    return (kg, m, s, A, K, rad)


# unit symbol -> (factor to SI, dimension)
_UNITS: dict[str, tuple[float, tuple[int, ...]]] = {
    "m": (1.0, _dim(m=1)),
    "g": (1e-3, _dim(kg=1)),
    "t": (1e3, _dim(kg=1)),
    "s": (1.0, _dim(s=1)),
    "min": (60.0, _dim(s=1)),
    "h": (3600.0, _dim(s=1)),
    "Hz": (1.0, _dim(s=-1)),
    "N": (1.0, _dim(kg=1, m=1, s=-2)),
    "lbf": (4.4482216152605, _dim(kg=1, m=1, s=-2)),
    "lb": (0.45359237, _dim(kg=1)),
    "Pa": (1.0, _dim(kg=1, m=-1, s=-2)),
    "bar": (1e5, _dim(kg=1, m=-1, s=-2)),
    "J": (1.0, _dim(kg=1, m=2, s=-2)),
    "W": (1.0, _dim(kg=1, m=2, s=-3)),
    "A": (1.0, _dim(A=1)),
    "C": (1.0, _dim(s=1, A=1)),
    "V": (1.0, _dim(kg=1, m=2, s=-3, A=-1)),
    "K": (1.0, _dim(K=1)),
    "rad": (1.0, _dim(rad=1)),
    "deg": (math.pi / 180.0, _dim(rad=1)),
    "%": (0.01, _dim()),
    "ppm": (1e-6, _dim()),
    "gn": (9.80665, _dim(m=1, s=-2)),  # standard gravity, written gn to avoid the gram
    "in": (0.0254, _dim(m=1)),
    "L": (1e-3, _dim(m=3)),
}

_PREFIX = {"p": 1e-12, "n": 1e-9, "u": 1e-6, "µ": 1e-6, "μ": 1e-6, "m": 1e-3, "c": 1e-2,
           "k": 1e3, "M": 1e6, "G": 1e9}

# physical quantity name -> dimension, the vocabulary configs and code use
DIMENSIONS: dict[str, tuple[int, ...]] = {
    "dimensionless": _dim(),
    "angle": _dim(rad=1),
    "length": _dim(m=1),
    "area": _dim(m=2),
    "volume": _dim(m=3),
    "mass": _dim(kg=1),
    "time": _dim(s=1),
    "frequency": _dim(s=-1),
    "angular_frequency": _dim(s=-1, rad=1),
    "velocity": _dim(m=1, s=-1),
    "acceleration": _dim(m=1, s=-2),
    "force": _dim(kg=1, m=1, s=-2),
    "torque": _dim(kg=1, m=2, s=-2),
    "stiffness": _dim(kg=1, s=-2),
    "rotational_stiffness": _dim(kg=1, m=2, s=-2, rad=-1),
    "damping": _dim(kg=1, s=-1),
    "density": _dim(kg=1, m=-3),
    "inertia": _dim(kg=1, m=2),
    "pressure": _dim(kg=1, m=-1, s=-2),
    "viscosity": _dim(kg=1, m=-1, s=-1),
    "mass_flow": _dim(kg=1, s=-1),
    "temperature": _dim(K=1),
    "voltage": _dim(kg=1, m=2, s=-3, A=-1),
    "charge": _dim(s=1, A=1),
    "gas_constant": _dim(m=2, s=-2, K=-1),
    "charge_sensitivity": _dim(s=3, A=1, kg=0, m=-1),          # C / (m/s^2)
    "voltage_per_force": _dim(kg=0, m=1, s=-1, A=-1),          # V / N
    "voltage_per_charge": _dim(kg=1, m=2, s=-4, A=-2),         # V / C
    "voltage_per_acceleration": _dim(kg=1, m=1, s=-1, A=-1),   # V / (m/s^2)
    "accelerance": _dim(kg=-1),                                # (m/s^2)/N
    "acceleration_density": _dim(m=1, s=-1.5),                 # (m/s^2)/sqrt(Hz)
    "force_density": _dim(kg=1, m=1, s=-1.5),                  # N/sqrt(Hz)
}

# SI unit string for a dimension, used in HDF5 attributes, CSV headers and plots
SI_UNIT = {
    "dimensionless": "1", "angle": "rad", "length": "m", "area": "m^2", "volume": "m^3",
    "mass": "kg", "time": "s", "frequency": "Hz", "angular_frequency": "rad/s",
    "velocity": "m/s",
    "acceleration": "m/s^2", "force": "N", "torque": "N m", "stiffness": "N/m",
    "rotational_stiffness": "N m/rad", "damping": "N s/m", "density": "kg/m^3",
    "inertia": "kg m^2", "pressure": "Pa", "viscosity": "Pa s", "mass_flow": "kg/s",
    "temperature": "K", "voltage": "V", "charge": "C", "gas_constant": "J/(kg K)",
    "charge_sensitivity": "C/(m/s^2)", "voltage_per_force": "V/N",
    "voltage_per_charge": "V/C", "voltage_per_acceleration": "V/(m/s^2)",
    "accelerance": "(m/s^2)/N", "acceleration_density": "(m/s^2)/sqrt(Hz)",
    "force_density": "N/sqrt(Hz)",
}

# (wanted quantity, dimension written) -> factor: the conversions between quantities that
# differ by the radian per cycle
_CYCLE = {("frequency", _dim(s=-1, rad=1)): 1.0 / (2.0 * math.pi),
          ("angular_frequency", _dim(s=-1)): 2.0 * math.pi}


@dataclass(frozen=True)
class Unit:
    factor: float
    dim: tuple


_TOKEN = re.compile(r"\s*(?:(?P<num>[0-9]+(?:\.[0-9]+)?)|(?P<name>[A-Za-zµμ%]+)|(?P<op>[*/^().·-]))")


def _lookup(name: str) -> Unit:
    if name in _UNITS:
        f, d = _UNITS[name]
        return Unit(f, d)
    if len(name) > 1 and name[0] in _PREFIX and name[1:] in _UNITS:
        f, d = _UNITS[name[1:]]
        return Unit(_PREFIX[name[0]] * f, d)
    raise UnitError(f"unknown unit {_q(name)}")


def _mul(a: Unit, b: Unit, sign: int = 1) -> Unit:
    return Unit(a.factor * b.factor ** sign, tuple(x + sign * y for x, y in zip(a.dim, b.dim)))


def _pow(a: Unit, p: float) -> Unit:
    return Unit(a.factor ** p, tuple(x * p for x in a.dim))


@functools.lru_cache(maxsize=1024)
def parse_unit(text: str) -> Unit:
    """Parse a unit expression such as ``N/um``, ``kg m^2``, ``pC/(m/s^2)``, ``N s/m``.

    Memoised (a `Unit` is immutable; a refused text raises every time): a stage file names
    the same few units dozens of times, and a calibration reads it thousands of times."""
    tokens = []
    pos = 0
    text = text.strip()
    if text in ("", "1"):
        return Unit(1.0, _dim())
    if text.startswith("sqrt(") or "sqrt" in text:
        text = text.replace("sqrt(Hz)", "Hz^0.5")
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if not m or m.end() == pos:
            raise UnitError(f"cannot read unit {_q(text)}")
        pos = m.end()
        kind = m.lastgroup
        tokens.append((kind, m.group(kind)))
    it = iter(tokens + [("end", "")])
    state = {"tok": next(it)}

    def peek():
        return state["tok"]

    def advance():
        state["tok"] = next(it)

    def atom() -> Unit:
        kind, val = peek()
        if kind == "name":
            advance()
            u = _lookup(val)
        elif kind == "op" and val == "(":
            advance()
            u = expr()
            if peek() != ("op", ")"):
                raise UnitError(f"unbalanced parentheses in unit {_q(text)}")
            advance()
        elif kind == "num" and val == "1":
            advance()
            u = Unit(1.0, _dim())
        else:
            raise UnitError(f"cannot read unit {_q(text)}")
        if peek() == ("op", "^"):
            advance()
            sign = 1
            if peek() == ("op", "-"):
                advance()
                sign = -1
            kind, val = peek()
            if kind != "num":
                raise UnitError(f"bad exponent in unit {_q(text)}")
            advance()
            u = _pow(u, sign * float(val))
        elif peek()[0] == "num":  # m2, s-2 are not accepted: say so clearly
            raise UnitError(f"write powers with ^ in unit {_q(text)} (e.g. m^2)")
        return u

    def expr() -> Unit:
        u = atom()
        while True:
            kind, val = peek()
            if kind == "op" and val in ("*", ".", "·"):
                advance()
                u = _mul(u, atom())
            elif kind == "op" and val == "/":
                advance()
                u = _mul(u, atom(), -1)
            elif kind == "name" or (kind == "op" and val == "("):
                u = _mul(u, atom())  # juxtaposition: "N s", "kg m^2"
            else:
                return u

    u = expr()
    if peek()[0] != "end":
        raise UnitError(f"cannot read unit {_q(text)}")
    return u


#: a decimal number as YAML and engineers write it: 75, -1.5, .5, 2e-3
NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
#: the one number-with-unit pattern: ``75 N/um`` -> num '75', unit 'N/um'
NUMBER_UNIT = re.compile(rf"^\s*(?P<num>{NUMBER})\s*(?P<unit>.*?)\s*$")
_VECTOR = re.compile(r"^\s*\[(?P<body>[^\]]*)\]\s*(?P<unit>.*?)\s*$")
_ROW = re.compile(r"\[([^\[\]]*)\]")
_MATRIX = re.compile(r"^\s*\[(?P<body>\s*\[.*\]\s*)\]\s*(?P<unit>.*?)\s*$")


def _finite(x: float, text) -> float:
    if not math.isfinite(x):
        raise UnitError(f"{_q(text)} is not a finite number")
    return x


def split_quantity(value) -> tuple[float, str]:
    """``"75 N/um"`` -> (75.0, "N/um"); a plain number -> (x, ""). The unit is checked to
    be readable (`parse_unit`) but not converted. Raises `UnitError` (a ValueError)."""
    if isinstance(value, bool):
        raise UnitError("expected a number with a unit, not a boolean")
    if isinstance(value, (int, float)):
        return _finite(float(value), value), ""
    if not isinstance(value, str):
        raise UnitError(f"expected a number with a unit, got a {type(value).__name__}")
    m = NUMBER_UNIT.match(value)
    if not m:
        raise UnitError(f"cannot read {_q(value)} as a number with a unit")
    unit = m.group("unit")
    if unit:
        parse_unit(unit)
    return _finite(float(m.group("num")), value), unit


def _factor_for(u: Unit, quantity: str, text: str) -> float:
    """SI factor of unit ``u`` read as a ``quantity`` (dimension checked)."""
    want = tuple(float(x) for x in DIMENSIONS[quantity])
    got = tuple(float(x) for x in u.dim)
    if got == want:
        return u.factor
    cycle = _CYCLE.get((quantity, tuple(u.dim)))
    if cycle is None:
        cycle = next((f for (q, d), f in _CYCLE.items()
                      if q == quantity and tuple(float(x) for x in d) == got), None)
    if cycle is not None:
        return u.factor * cycle
    hint = " (the power of rad differs: angles count as a dimension here)" \
        if got[:-1] == want[:-1] else ""
    raise UnitError(f"{_q(text)} is not {_a(quantity)} "
                    f"(expected a unit like {SI_UNIT.get(quantity, '?')}){hint}")


def _a(quantity: str) -> str:
    words = quantity.replace("_", " ")
    return ("an " if words[0] in "aeiou" else "a ") + words


def parse(value, quantity: str):
    """Return ``value`` (a string with a unit) in SI units, checked to be a ``quantity``.

    A text is read once per (text, quantity) and remembered (a stage file is read thousands
    of times by a calibration); arrays are returned as fresh copies, refusals never kept.

    Scalars give a float, ``"[a, b, c] unit"`` gives a 1-D array and
    ``"[[..], [..]] unit"`` a 2-D array; a mapping ``{value: ..., unit: ...}`` (a number or
    a list of numbers, and the unit) is read as the text it equals. Dimensionless quantities may be given as plain numbers. Non-finite
    numbers (NaN, infinity, or an SI value that overflows) are refused.
    """
    if quantity not in DIMENSIONS:
        raise KeyError(quantity)
    dimensionless = DIMENSIONS[quantity] == _dim()
    if isinstance(value, bool):
        raise UnitError("expected a number with a unit, not a boolean")
    if isinstance(value, (int, float)):
        if dimensionless:
            return _finite(float(value), value)
        if quantity == "angle":
            raise UnitError(f"an angle needs a unit (write e.g. '{value} deg' or '{value} rad')")
        raise UnitError(f"{_a(quantity)} needs a unit "
                        f"(write e.g. '{value} {SI_UNIT[quantity]}')")
    if isinstance(value, dict):
        return parse(_mapping_text(value), quantity)
    if isinstance(value, (list, tuple)) and value:
        # a YAML list of quantities, each with its unit: [740 mm, 566 mm, 100 mm]
        return np.array([parse(v, quantity) for v in value], dtype=float)
    if not isinstance(value, str):
        raise UnitError(f"expected a number with a unit, got a {type(value).__name__}")
    out = _parse_text(value, quantity)
    return out.copy() if isinstance(out, np.ndarray) else out


def _is_plain_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _mapping_text(value: dict) -> str:
    """``{value: [1, 2], unit: mm}`` -> ``'[1, 2] mm'``: the mapping form of a quantity,
    written as the text form it equals (so both are read by the one pattern)."""
    if set(value) != {"value", "unit"}:
        raise UnitError("a quantity written as a mapping has exactly the keys value and "
                        f"unit (got {_q(', '.join(map(str, value)))})")
    num, unit = value["value"], value["unit"]
    if not isinstance(unit, str):
        raise UnitError(f"the unit must be a text, e.g. 'mm' (got {_q(unit)})")

    def text(x) -> str:
        if _is_plain_number(x):
            return repr(float(x))
        if isinstance(x, list) and x and all(_is_plain_number(e) or isinstance(e, list)
                                             for e in x):
            return "[" + ", ".join(text(e) for e in x) + "]"
        raise UnitError(f"the value must be a number or a list of numbers (got {_q(x)})")

    return f"{text(num)} {unit}".strip()


def _parse_text(text: str, quantity: str):
    """`parse` of a text (memoised below: callers get copies of arrays)."""
    dimensionless = DIMENSIONS[quantity] == _dim()
    m = _MATRIX.match(text)
    if m:
        body = m.group("body")
        rows = _ROW.findall(body)
        if _ROW.sub("", body).replace(",", "").strip():
            raise UnitError(f"cannot read the numbers in {_q(text)} (rows of numbers expected)")
        try:
            cells = [[float(x) for x in r.split(",")] for r in rows]
        except ValueError as exc:
            raise UnitError(f"cannot read the numbers in {_q(text)}") from exc
        if len({len(c) for c in cells}) != 1:
            raise UnitError(f"rows of different lengths in {_q(text)}")
        arr = np.array(cells, dtype=float)
        unit = m.group("unit")
    else:
        m = _VECTOR.match(text)
        if m:
            parts = [p for p in m.group("body").split(",")]
            try:
                arr = np.array([float(p) for p in parts], dtype=float)
            except ValueError as exc:
                raise UnitError(f"cannot read the numbers in {_q(text)}") from exc
            unit = m.group("unit")
        else:
            m = NUMBER_UNIT.match(text)
            if not m:
                raise UnitError(f"cannot read {_q(text)} as a number with a unit")
            arr = None
            num = float(m.group("num"))
            unit = m.group("unit")
    if unit == "" and quantity == "angle":
        raise UnitError(f"an angle needs a unit (write e.g. '{text} deg')")
    if unit == "" and not dimensionless:
        raise UnitError(f"{_a(quantity)} needs a unit (e.g. '{SI_UNIT[quantity]}')")
    factor = _factor_for(parse_unit(unit), quantity, text)
    with np.errstate(over="ignore", invalid="ignore"):
        if arr is None:
            return _finite(num * factor, text)
        out = arr * factor
    if not np.all(np.isfinite(out)):
        raise UnitError(f"{_q(text)} has a value that is not a finite number")
    return out


_parse_text = functools.lru_cache(maxsize=4096)(_parse_text)


def fmt(value_si: float, unit: str, digits: int = 6) -> str:
    """Write an SI value back in ``unit`` (e.g. ``fmt(7.5e7, 'N/um') == '75 N/um'``)."""
    u = parse_unit(unit)
    return f"{value_si / u.factor:.{digits}g} {unit}"
