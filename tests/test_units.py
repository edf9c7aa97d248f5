"""The units layer against hand conversions: SI factors, dimensions, the radian, finiteness."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hammerlab import units
from hammerlab.errors import HammerlabError, UnitError

REL = 1e-12


@pytest.mark.parametrize("text, quantity, si", [
    ("75 N/um", "stiffness", 75e6),
    ("100 N/mm", "stiffness", 1e5),
    ("2.7 pC/(m/s^2)", "charge_sensitivity", 2.7e-12),
    ("10 mV/lbf", "voltage_per_force", 1e-2 / 4.4482216152605),
    ("0.1 mV/pC", "voltage_per_charge", 1e8),
    ("1.96e4 m/s^2", "acceleration", 1.96e4),
    ("2 gn", "acceleration", 2 * 9.80665),
    ("15 g", "mass", 0.015),
    ("0.6 MPa", "pressure", 6e5),
    ("1.81e-5 Pa s", "viscosity", 1.81e-5),
    ("287.05 J/(kg K)", "gas_constant", 287.05),
    ("1.37e4 N m/rad", "rotational_stiffness", 1.37e4),
    ("1e4 N m/deg", "rotational_stiffness", 1e4 * 180 / math.pi),
    ("30 deg", "angle", math.pi / 6),
    ("0.5 rad", "angle", 0.5),
    ("2 %", "dimensionless", 0.02),
    ("5 ppm", "dimensionless", 5e-6),
    ("1 kHz", "frequency", 1e3),
    ("1 kg m^2", "inertia", 1.0),
    ("3 (m/s^2)/sqrt(Hz)", "acceleration_density", 3.0),
])
def test_scalars_convert_to_si(text, quantity, si):
    assert units.parse(text, quantity) == pytest.approx(si, rel=REL)


def test_angular_frequency_converts_by_two_pi_not_silently():
    """rad/s is an angular frequency: 2 pi rad/s is 1 Hz; a frequency in rad/s converts."""
    assert units.parse("10053.096491487338 rad/s", "frequency") == pytest.approx(1600.0, rel=REL)
    assert units.parse("5 rad/s", "frequency") == pytest.approx(5 / (2 * math.pi), rel=REL)
    assert units.parse("1600 Hz", "angular_frequency") == pytest.approx(2 * math.pi * 1600,
                                                                        rel=REL)
    assert units.parse("1 krad/s", "angular_frequency") == pytest.approx(1e3, rel=REL)
    # deg/s is an angular frequency too: 360 deg/s = 1 Hz
    assert units.parse("360 deg/s", "frequency") == pytest.approx(1.0, rel=REL)


@pytest.mark.parametrize("text, quantity, words", [
    ("1 N m", "rotational_stiffness", "rotational stiffness"),    # a torque, no angle
    ("1 N m/rad", "torque", "torque"),
    ("30 %", "angle", "angle"),
    ("3 rad", "dimensionless", "dimensionless"),
    ("1 rad/s^2", "frequency", "frequency"),
    ("75 N/um", "force", "force"),
])
def test_wrong_dimensions_are_refused_with_the_quantity_named(text, quantity, words):
    with pytest.raises(UnitError, match=words):
        units.parse(text, quantity)


@pytest.mark.parametrize("value", [".nan", ".inf", float("nan"), float("inf"), "1e300 GHz",
                                   "[1, nan] mm", "[1e308, 2] km", "1e309 Hz"])
def test_non_finite_numbers_are_refused(value):
    quantity = "dimensionless" if isinstance(value, float) else (
        "length" if "mm" in str(value) or "km" in str(value) else "frequency")
    with pytest.raises(UnitError):
        units.parse(value, quantity)


def test_values_without_units_and_bad_text():
    with pytest.raises(UnitError, match="needs a unit"):
        units.parse("75", "stiffness")
    with pytest.raises(UnitError, match="needs a unit"):
        units.parse(75, "stiffness")
    with pytest.raises(UnitError, match="angle needs a unit"):
        units.parse(30, "angle")
    with pytest.raises(UnitError, match="unknown unit"):
        units.parse("3 furlong", "length")
    with pytest.raises(UnitError, match="write powers with"):
        units.parse("3 m2", "area")
    with pytest.raises(UnitError, match="boolean"):
        units.parse(True, "length")
    assert issubclass(UnitError, HammerlabError) and issubclass(UnitError, ValueError)


def test_vectors_and_matrices():
    np.testing.assert_allclose(units.parse("[288, 319, 33] mm", "length"),
                               [0.288, 0.319, 0.033], rtol=REL)
    np.testing.assert_allclose(units.parse(["1 m", "20 cm"], "length"), [1.0, 0.2], rtol=REL)
    m = units.parse("[[1, 2], [3, 4]] um", "length")
    assert m.shape == (2, 2) and m[1, 0] == pytest.approx(3e-6, rel=REL)
    with pytest.raises(UnitError, match="cannot read the numbers|rows of different lengths"):
        units.parse("[[1, 2], [3]] mm", "length")


def test_a_value_unit_mapping_is_the_quantity_its_text_is():
    np.testing.assert_allclose(units.parse({"value": [288, 319, 33], "unit": "mm"}, "length"),
                               [0.288, 0.319, 0.033], rtol=REL)
    assert units.parse({"value": 75, "unit": "N/um"}, "stiffness") == pytest.approx(7.5e7,
                                                                                     rel=REL)
    m = units.parse({"value": [[1, 2], [3, 4]], "unit": "um"}, "length")
    assert m.shape == (2, 2) and m[0, 1] == pytest.approx(2e-6, rel=REL)
    assert units.parse({"value": 600, "unit": "rad/s"}, "frequency") == \
        pytest.approx(600 / (2 * math.pi), rel=REL)
    for bad in ({"value": 1}, {"value": 1, "unit": "mm", "x": 2}, {"value": True, "unit": "mm"},
                {"value": "1", "unit": "mm"}, {"value": 1, "unit": 3},
                {"value": 1, "unit": "kg"}):
        with pytest.raises(UnitError):
            units.parse(bad, "length")


def test_split_quantity_is_the_one_number_with_unit_reader():
    assert units.split_quantity("75 N/um") == (75.0, "N/um")
    assert units.split_quantity("-1.5e-3 Hz") == (-1.5e-3, "Hz")
    assert units.split_quantity(0.2) == (0.2, "")
    for bad in ("N/um 75", "seventy N", True, None, float("nan"), "3 parsec"):
        with pytest.raises(UnitError):
            units.split_quantity(bad)
    # the campaign and calibration readers use this very function
    from hammerlab import keypath
    from hammerlab.campaigns import distributions
    assert distributions.split_quantity is units.split_quantity
    assert keypath.split_scalar("75 N/um") == (75.0, "N/um")
    assert keypath.split_scalar("abc") is None


def test_fmt_round_trips():
    assert units.fmt(7.5e7, "N/um") == "75 N/um"
    assert units.parse(units.fmt(0.01234, "mm"), "length") == pytest.approx(0.01234, rel=1e-6)
