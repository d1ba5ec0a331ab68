"""Configuration at the edge: units, angles in degrees, unknown keys, replace()."""

import math

import pytest

from discforce.analytical.inputs import Operation, Soil
from discforce.errors import ConfigError
from discforce.config.schema import validate
from discforce.config.units import parse_quantity


def test_units_to_si():
    assert parse_quantity("67 mm", "length") == pytest.approx(0.067)
    assert parse_quantity("2 km/h", "speed") == pytest.approx(2 / 3.6)
    assert parse_quantity("9 kPa", "pressure") == 9000.0
    assert parse_quantity("24 rpm", "angular_speed") == pytest.approx(24 * 2 * math.pi / 60)
    with pytest.raises(ValueError, match="not a length unit"):
        parse_quantity("2 km/h", "length")


def test_angles_bare_numbers_are_degrees_inside_radians():
    op = Operation(sweep=26, tilt="20")
    assert op.sweep == pytest.approx(math.radians(26)) and op.tilt == pytest.approx(math.radians(20))
    assert Operation(sweep="0.5 rad").sweep == 0.5


def test_replace_keeps_stored_si_values():
    s = Soil(phi=35, delta=20, cohesion="9 kPa")
    r = s.replace(cohesion="5 kPa")
    assert r.phi == pytest.approx(math.radians(35)) and r.delta == pytest.approx(math.radians(20))
    assert r.cohesion == 5000.0
    assert s.replace(phi=40).phi == pytest.approx(math.radians(40))


def test_unknown_key_and_range_errors_name_the_field():
    with pytest.raises(ConfigError, match=r"^cohesoin = .*unknown key"):
        validate(Soil, {"cohesoin": 1})
    with pytest.raises(ConfigError, match=r"^phi = 60: allowed range 0.1 deg <= value < 50 deg"):
        validate(Soil, {"phi": 60})
    with pytest.raises(ConfigError, match=r"^delta .*phi"):
        validate(Soil, {"phi": 30, "delta": 35})
    with pytest.raises(ConfigError, match=r"^depth"):
        validate(Operation, {"depth": "-1 mm"})


def test_replace_keeps_nested_angles():
    from discforce.config.dem import DiscRunConfig

    cfg = DiscRunConfig(sweep=45, tilt=0, rotation={"mode": "prescribed", "rpm": 10.0})
    r = cfg.replace(sweep=26)
    assert r.disc.bevel == pytest.approx(math.radians(16))  # the nested Disc's bevel stays 16 deg
    assert r.sweep == pytest.approx(math.radians(26)) and r.depth == pytest.approx(0.067)
