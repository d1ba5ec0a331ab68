"""A study file: settings (a grid or a list) times a model, each setting with a stable id.

```toml
kind = "study"
model = "analytical"            # "analytical" | "dem" | "dem-liggghts"
chunk_size = 250                # analytical settings per task

[analytical]                    # fields of discforce.analytical.Options (factors, mode, ...)
factors = "curved"

[dem]                           # model = "dem" | "dem-liggghts"
config = "../paper/quick/sweep45-tilt0.toml"   # the disc-run config every setting starts from
np = 2                          # MPI ranks (LIGGGHTS)

[grid]                          # every combination; or [[settings]] tables, one per setting
sweep = { start = 5, stop = 90, num = 18 }   # deg; a list, or start/stop with num or step
tilt = [0, 10, 20]
depth = ["50 mm", "67 mm"]
speed = ["2 km/h"]
soil = ["sandy-loam-ttt"]        # analytical: a preset or a Soil file; DEM: "default" or a [contact] file
rpm = ["predict"]                # "predict" (torque balance; a free disc in DEM), "table4", or an rpm
```

Each setting is reduced to its canonical form (SI, rounded to 12 significant digits) and its id is a hash
of that form, the model and the model's options: a setting run again finds its row, a changed option
makes a new setting.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import Field, field_validator

from discforce.analytical.inputs import Operation, Options
from discforce.config.schema import Model, load_toml, validate
from discforce.errors import ConfigError

__all__ = ["AXES", "DemSection", "StudyConfig", "Setting", "StudyPlan", "load_study", "setting_id"]

AXES = ("sweep", "tilt", "depth", "speed", "soil", "rpm")
NUMERIC = ("sweep", "tilt", "depth", "speed")
DEFAULTS = {"sweep": 26.0, "tilt": 0.0, "depth": "67 mm", "speed": "2 km/h", "soil": "sandy-loam-ttt",
            "rpm": "predict"}  # analytical: the paper's setting (Operation's defaults), rotation predicted;
# DEM: the base config's setting
DEM_SOIL_DEFAULT = "default"


class DemSection(Model):
    """How a DEM setting is run: the base disc-run config, MPI ranks for LIGGGHTS, its relaxation."""

    config: str
    np: int = Field(default=1, ge=1, le=4096)
    relax_time: float = Field(default=0.1, gt=0.0, le=10.0)  # s, LIGGGHTS only (study.liggghts_run)


class StudyConfig(Model):
    """The study file (module notes)."""

    kind: Literal["study"] = "study"
    name: str | None = None
    model: Literal["analytical", "dem", "dem-liggghts"] = "analytical"
    chunk_size: int = Field(default=250, ge=1, le=100_000)
    analytical: dict[str, Any] = Field(default_factory=dict)
    dem: DemSection | None = None
    grid: dict[str, Any] | None = None
    settings: list[dict[str, Any]] | None = None

    @field_validator("grid")
    @classmethod
    def _axes(cls, v):
        if v is not None:
            unknown = sorted(set(v) - set(AXES))
            if unknown:
                raise ValueError(f"unknown axis {unknown[0]!r}: allowed {', '.join(AXES)}")
        return v


@dataclass(frozen=True)
class Setting:
    """One setting in canonical form (SI; angles in degrees, named so) and its id."""

    id: str
    sweep_deg: float
    tilt_deg: float
    depth_m: float
    speed_m_s: float
    soil: str
    rpm_rule: str  # "predict", "table4" or an rpm written as a number

    def inputs(self) -> dict[str, Any]:
        return {"setting_id": self.id, "sweep_deg": self.sweep_deg, "tilt_deg": self.tilt_deg,
                "depth_m": self.depth_m, "speed_m_s": self.speed_m_s, "soil": self.soil,
                "rpm_rule": self.rpm_rule}


@dataclass(frozen=True)
class StudyPlan:
    config: StudyConfig
    base_dir: Path
    settings: tuple[Setting, ...]
    options: dict[str, Any] = field(default_factory=dict)  # the model's options, canonical

    @property
    def model(self) -> str:
        return self.config.model


def _round(x: float) -> float:
    return float(f"{x:.12g}")


def setting_id(model: str, options: dict[str, Any], canonical: dict[str, Any]) -> str:
    text = json.dumps({"model": model, "options": options, "setting": canonical}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def _axis_values(name: str, spec: Any) -> list[Any]:
    """A grid axis: a list, one value, or {start, stop, num | step} (numeric axes; units allowed)."""
    if isinstance(spec, dict):
        if name not in NUMERIC:
            raise ConfigError(f"grid.{name}", spec, "a list of values (a range is for sweep, tilt, depth, speed)")
        keys = set(spec)
        if not {"start", "stop"} <= keys or not keys <= {"start", "stop", "num", "step"} or \
                ("num" in keys) == ("step" in keys):
            raise ConfigError(f"grid.{name}", spec, "a range needs start, stop and one of num or step")
        a, b = _si(name, spec["start"], f"grid.{name}.start"), _si(name, spec["stop"], f"grid.{name}.stop")
        if "num" in keys:
            num = spec["num"]
            if not isinstance(num, int) or isinstance(num, bool) or num < 1:
                raise ConfigError(f"grid.{name}.num", num, "allowed range: an integer >= 1")
            return [float(x) for x in np.linspace(a, b, num)]
        step = _si(name, spec["step"], f"grid.{name}.step", check=False)
        if not step > 0 or b < a:
            raise ConfigError(f"grid.{name}.step", spec["step"], "allowed range: step > 0 with stop >= start")
        n = int(math.floor((b - a) / step + 1e-9)) + 1
        return [a + k * step for k in range(n)]
    values = spec if isinstance(spec, list) else [spec]
    if not values:
        raise ConfigError(f"grid.{name}", spec, "at least one value")
    return values


def _si(name: str, value: Any, where: str, check: bool = True) -> float:
    """A numeric axis value in SI (degrees for angles); ``check``: validated by the analytical
    Operation's field (a range's start and stop), else only parsed (a step)."""
    if check:
        op = validate(Operation, {name: value}, where)
        x = getattr(op, name)
        return math.degrees(x) if name in ("sweep", "tilt") else float(x)
    from discforce.config.units import parse_quantity

    if name in ("sweep", "tilt"):
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
        return math.degrees(parse_quantity(value, "angle"))
    return parse_quantity(value, "length" if name == "depth" else "speed")


def _rpm_rule(value: Any, where: str) -> str:
    if isinstance(value, str) and value in ("predict", "table4"):
        return value
    if isinstance(value, (int, float)) and not isinstance(value, bool) and 0.0 <= float(value) <= 1000.0:
        return repr(float(value))
    raise ConfigError(where, value, 'allowed: "predict", "table4", or an rpm 0 <= value <= 1000')


def _dem_defaults(config: Path) -> dict[str, Any]:
    """A DEM study's defaults: the base disc-run config's own setting."""
    from discforce.config.dem import FreeRotation, load_scenario

    cfg = load_scenario(config)
    rpm = "predict" if isinstance(cfg.rotation, FreeRotation) else float(cfg.rotation.rpm)
    return {"sweep": math.degrees(cfg.sweep), "tilt": math.degrees(cfg.tilt), "depth": cfg.depth,
            "speed": cfg.speed, "soil": DEM_SOIL_DEFAULT, "rpm": rpm}


def _canonical(raw: dict[str, Any], where: str, defaults: dict[str, Any], base_dir: Path) -> dict[str, Any]:
    unknown = sorted(set(raw) - set(AXES))
    if unknown:
        raise ConfigError(f"{where}.{unknown[0]}", raw[unknown[0]], f"unknown key: allowed {', '.join(AXES)}")
    v = {**defaults, **raw}
    # angles go through the Operation validator (degrees at the edge); the others to SI
    op = validate(Operation, {k: v[k] for k in NUMERIC}, where)
    soil = v["soil"]
    if not isinstance(soil, str) or not soil:
        raise ConfigError(f"{where}.soil", soil, "a preset name or a file")
    if soil.endswith(".toml") and not Path(soil).is_absolute():
        soil = str((base_dir / soil).resolve())
    return {"sweep_deg": _round(op.sweep_deg), "tilt_deg": _round(op.tilt_deg), "depth_m": _round(op.depth),
            "speed_m_s": _round(op.speed), "soil": soil, "rpm_rule": _rpm_rule(v["rpm"], f"{where}.rpm")}


def _raw_settings(cfg: StudyConfig) -> list[tuple[dict[str, Any], str]]:
    if (cfg.grid is None) == (cfg.settings is None):
        raise ConfigError("grid", None, "give either [grid] (every combination) or [[settings]] (a list)")
    if cfg.settings is not None:
        if not cfg.settings:
            raise ConfigError("settings", [], "at least one setting")
        return [(s, f"settings[{k}]") for k, s in enumerate(cfg.settings)]
    names = [a for a in AXES if a in cfg.grid]
    axes = [_axis_values(a, cfg.grid[a]) for a in names]
    return [(dict(zip(names, combo)), "grid") for combo in itertools.product(*axes)]


def load_study(path: str | Path) -> StudyPlan:
    """Read and validate a study file; every setting is checked before anything runs."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError("study", str(p), "no such file")
    cfg = validate(StudyConfig, load_toml(p), str(p))
    base = p.resolve().parent
    if cfg.model == "analytical":
        options = validate(Options, dict(cfg.analytical), f"{p}: analytical").model_dump(mode="json")
    else:
        if cfg.dem is None:
            raise ConfigError("dem.config", None, f'required for model = "{cfg.model}"')
        if cfg.analytical:
            raise ConfigError("analytical", cfg.analytical, f'not used by model = "{cfg.model}"')
        conf = Path(cfg.dem.config)
        conf = conf if conf.is_absolute() else (base / conf)
        if not conf.is_file():
            raise ConfigError("dem.config", cfg.dem.config, "no such file")
        options = {"config": str(conf.resolve()), "np": cfg.dem.np, "relax_time": cfg.dem.relax_time}
    defaults = DEFAULTS if cfg.model == "analytical" else _dem_defaults(Path(options["config"]))
    settings = []
    seen = set()
    for raw, where in _raw_settings(cfg):
        c = _canonical(raw, where, defaults, base)
        sid = setting_id(cfg.model, options, c)
        if sid in seen:
            continue  # a list naming one setting twice runs it once
        seen.add(sid)
        settings.append(Setting(sid, **c))
    return StudyPlan(cfg, base, tuple(settings), options)
