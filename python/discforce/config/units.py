"""Quantities with units at the edges: "67 mm", "2 km/h", "26 deg" -> SI floats.

A small table of the units this field uses, written by hand on purpose: a general units library would
be a heavy dependency for a dozen conversions. Bare numbers are taken as SI, except angles in fields
whose name ends in ``_deg`` (handled by the config models).
"""

from __future__ import annotations

import math
import re

# unit -> (dimension, factor to SI)
_UNITS: dict[str, tuple[str, float]] = {
    "m": ("length", 1.0),
    "cm": ("length", 1e-2),
    "mm": ("length", 1e-3),
    "um": ("length", 1e-6),
    "m/s": ("speed", 1.0),
    "km/h": ("speed", 1000.0 / 3600.0),
    "kph": ("speed", 1000.0 / 3600.0),
    "mm/s": ("speed", 1e-3),
    "deg": ("angle", math.pi / 180.0),
    "rad": ("angle", 1.0),
    "pa": ("pressure", 1.0),
    "kpa": ("pressure", 1e3),
    "mpa": ("pressure", 1e6),
    "gpa": ("pressure", 1e9),
    "n/m^2": ("pressure", 1.0),
    "j/m^3": ("pressure", 1.0),
    "kg/m^3": ("density", 1.0),
    "g/cm^3": ("density", 1000.0),
    "n/m^3": ("unit_weight", 1.0),
    "kn/m^3": ("unit_weight", 1000.0),
    "rpm": ("angular_speed", 2.0 * math.pi / 60.0),
    "rad/s": ("angular_speed", 1.0),
    "n": ("force", 1.0),
    "kn": ("force", 1000.0),
    "n.m": ("torque", 1.0),
    "nm": ("torque", 1.0),
    "s": ("time", 1.0),
    "ms": ("time", 1e-3),
    "kg": ("mass", 1.0),
}

_QUANTITY = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([^\s].*?)?\s*$")


def unit_scale(unit: str) -> float:
    """SI value of one ``unit`` (e.g. 'rpm' -> 2 pi / 60 rad/s)."""
    return _UNITS[unit.strip().lower().replace(" ", "")][1]


def parse_quantity(value: object, dimension: str) -> float:
    """Convert a number or a "value unit" string to SI for the given dimension.

    Raises ``ValueError`` with a message listing the accepted units when the unit is unknown or of the
    wrong dimension, and when the value is not finite.
    """
    if isinstance(value, bool):
        raise ValueError("expected a number or a 'value unit' string, got a boolean")
    if isinstance(value, (int, float)):
        out = float(value)
    elif isinstance(value, str):
        match = _QUANTITY.match(value)
        if not match:
            raise ValueError(f"cannot read {value!r} as a quantity; write e.g. '{_example(dimension)}'")
        number, unit = match.group(1), match.group(2)
        out = float(number)
        if unit:
            key = unit.strip().lower().replace(" ", "")
            if key not in _UNITS or _UNITS[key][0] != dimension:
                allowed = ", ".join(u for u, (d, _) in _UNITS.items() if d == dimension)
                raise ValueError(f"unit {unit!r} is not a {dimension} unit (accepted: {allowed})")
            out *= _UNITS[key][1]
    else:
        raise ValueError(f"expected a number or a 'value unit' string, got {type(value).__name__}")
    if not math.isfinite(out):
        raise ValueError("must be a finite number")
    return out


def _example(dimension: str) -> str:
    return {
        "length": "67 mm",
        "speed": "2 km/h",
        "angle": "26 deg",
        "pressure": "9 kPa",
        "density": "1860 kg/m^3",
        "angular_speed": "24 rpm",
    }.get(dimension, "1.0")
