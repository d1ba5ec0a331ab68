"""Validated configuration: the same pydantic objects are the Python API and the TOML schema.

Rules at the edge:

* unknown keys are rejected;
* lengths, speeds, pressures, densities accept a bare SI number or a "value unit" string
  ("67 mm", "2 km/h", "9 kPa");
* angles accept "26 deg" or "0.45 rad"; a bare number is read as **degrees** (the way every
  drawing and paper states them). Inside, every angle is in radians.

A bad value raises :class:`discforce.errors.ConfigError` naming the field, the value and the allowed range.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Annotated, Any, TypeVar

from pydantic import BaseModel, BeforeValidator, ConfigDict, ValidationError

from discforce.errors import ConfigError
from discforce.config.units import parse_quantity

from discforce.config.constants import G  # noqa: F401,E402  (re-exported for the schemas)


def _bounded(dimension: str, lo: float | None, hi: float | None, lo_open: bool, hi_open: bool,
             unit: str, scale: float):
    """A validator: parse a quantity of ``dimension`` and check lo </<= x </<= hi (SI bounds)."""

    def fmt(x: float) -> str:
        return f"{x / scale:g} {unit}".strip()

    def check(value: Any) -> float:
        if isinstance(value, SI):
            value = float(value)  # already SI (a stored value passed back in): no edge conversion
        elif dimension == "angle" and _bare_number(value):
            value = f"{value} deg"
        x = parse_quantity(value, dimension)
        ok = True
        if lo is not None:
            ok &= x > lo if lo_open else x >= lo
        if hi is not None:
            ok &= x < hi if hi_open else x <= hi
        if not ok:
            left = "" if lo is None else f"{fmt(lo)} {'<' if lo_open else '<='} "
            right = "" if hi is None else f" {'<' if hi_open else '<='} {fmt(hi)}"
            raise ValueError(f"allowed range {left}value{right}")
        return x

    return BeforeValidator(check)


def Length(lo=None, hi=None, lo_open=True, hi_open=True):
    return Annotated[float, _bounded("length", lo, hi, lo_open, hi_open, "m", 1.0)]


def Angle(lo_deg=None, hi_deg=None, lo_open=False, hi_open=False):
    d = math.pi / 180.0
    return Annotated[float, _bounded("angle", None if lo_deg is None else lo_deg * d,
                                     None if hi_deg is None else hi_deg * d, lo_open, hi_open, "deg", d)]


def Pressure(lo=0.0, hi=None, lo_open=False):
    return Annotated[float, _bounded("pressure", lo, hi, lo_open, True, "Pa", 1.0)]


def Speed(lo=0.0, hi=None, lo_open=True):
    return Annotated[float, _bounded("speed", lo, hi, lo_open, True, "m/s", 1.0)]


def Density(lo=0.0, hi=None):
    return Annotated[float, _bounded("density", lo, hi, True, True, "kg/m^3", 1.0)]


def Number(lo=None, hi=None, lo_open=False, hi_open=False, dimension="dimensionless", unit: str | None = None):
    """A number in the field's own unit ``unit`` (e.g. rpm, N m): a bare number, or, for a
    ``dimension`` other than dimensionless, a "value unit" string converted to ``unit``."""
    from discforce.config.units import unit_scale

    scale = unit_scale(unit) if unit else 1.0

    def check(value: Any) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float, str)):
            raise ValueError("expected a number")
        try:
            x = float(value)
        except ValueError as exc:
            if dimension == "dimensionless":
                raise ValueError(f"cannot read {value!r} as a number") from exc
            x = parse_quantity(value, dimension) / scale
        if not math.isfinite(x):
            raise ValueError("must be a finite number")
        ok = True
        if lo is not None:
            ok &= x > lo if lo_open else x >= lo
        if hi is not None:
            ok &= x < hi if hi_open else x <= hi
        if not ok:
            left = "" if lo is None else f"{lo:g} {'<' if lo_open else '<='} "
            right = "" if hi is None else f" {'<' if hi_open else '<='} {hi:g}"
            raise ValueError(f"allowed range {left}value{right}")
        return x

    return Annotated[float, BeforeValidator(check)]


class SI(float):
    """A float already in SI units (radians for angles), as stored inside a config object."""


def _as_stored(value: Any) -> Any:
    """Mark every float of a dumped model (nested models and lists included) as already SI."""
    if isinstance(value, bool):
        return value
    if isinstance(value, float):
        return SI(value)
    if isinstance(value, dict):
        return {k: _as_stored(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return type(value)(_as_stored(v) for v in value)
    return value


def _bare_number(value: Any) -> bool:
    """A number, or a string holding only a number (no unit)."""
    if isinstance(value, bool):
        return False
    if isinstance(value, (int, float)):
        return True
    if isinstance(value, str):
        try:
            float(value)
        except ValueError:
            return False
        return True
    return False


class Model(BaseModel):
    """Base of every config object: unknown keys rejected, frozen, validated on assignment."""

    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True)

    def __init__(self, **data: Any) -> None:
        """``Operation(sweep=95)`` raises the same one-line ConfigError as a config file would (the Python
        API and the files share one error contract), not pydantic's ValidationError."""
        try:
            super().__init__(**data)
        except ValidationError as exc:
            raise _first_error(exc, "") from None

    @classmethod
    def model_validate(cls, obj: Any, *args: Any, **kwargs: Any):
        try:
            return super().model_validate(obj, *args, **kwargs)
        except ValidationError as exc:
            raise _first_error(exc, "") from None

    def replace(self, **changes: Any):
        """A copy with some fields changed, validated like the original."""
        return validate(type(self), {**_as_stored(self.model_dump()), **changes})


M = TypeVar("M", bound=BaseModel)


def validate(model: type[M], data: dict[str, Any], where: str = "") -> M:
    """Build ``model`` from ``data``; turn the first pydantic error into a one-line ConfigError."""
    try:
        return BaseModel.model_validate.__func__(model, data)
    except ValidationError as exc:
        raise _first_error(exc, where) from None


def _first_error(exc: ValidationError, where: str) -> ConfigError:
    err = exc.errors()[0]
    inner = err.get("ctx", {}).get("error")
    if isinstance(inner, ConfigError):  # raised by a nested model's own validation: already one line
        path = [where] if where else []
        path += [str(p) for p in err["loc"] if p != "__root__"] + [inner.field]
        return ConfigError(".".join(p for p in path if p and p != "(root)"), inner.value, inner.allowed)
    field = ".".join(str(p) for p in err["loc"]) or "(root)"
    if where:
        field = f"{where}.{field}"
    if err["type"] == "extra_forbidden":
        return ConfigError(field, err.get("input"), "unknown key")
    msg = err["msg"]
    for prefix in ("Value error, ", "Assertion failed, "):
        msg = msg.removeprefix(prefix)
    return ConfigError(field, err.get("input"), msg)


def load_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file; a missing file or bad syntax is a ConfigError naming the file."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError("file", str(p), "no such file")
    try:
        return tomllib.loads(p.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(str(p), "TOML", f"syntax error: {exc}") from None

