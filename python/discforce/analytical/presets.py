"""Named presets: soils whose every value names its source, and the paper's disc."""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path
import tomllib

from discforce.analytical.inputs import Soil
from discforce.config.disc import Disc
from discforce.errors import ConfigError
from discforce.config.schema import load_toml, validate

_SOILS = files("discforce.data").joinpath("soils")


def soil_names() -> list[str]:
    """Names of the built-in soil presets."""
    return sorted(p.name.removesuffix(".toml") for p in _SOILS.iterdir() if p.name.endswith(".toml"))


def soil_sources(name: str) -> dict[str, str]:
    """Where each value of a built-in soil preset comes from."""
    return dict(_read_builtin(name).get("sources", {}))


def _read_builtin(name: str) -> dict:
    path = _SOILS.joinpath(f"{name}.toml")
    if not path.is_file():
        raise ConfigError("soil", name, f"unknown preset (built-in: {', '.join(soil_names())}) or no such file")
    return tomllib.loads(path.read_text())


SOIL_FILE_KEYS = ("preset", "values", "sources")
# Fields that only the full mode uses and that a complete soil file may leave out; their default is
# documented with its source in :class:`Soil` (repose_angle: the paper's measured 29 deg, section 2.3).
OPTIONAL_FIELDS = ("repose_angle",)


def load_soil(name_or_file: str) -> tuple[Soil, dict[str, str]]:
    """A soil and where each of its values came from: a built-in preset by name, or a TOML file.

    A soil file gives every field of :class:`Soil` (under ``[values]`` or at the top level), or names a
    preset to start from (``preset = "sandy-loam-ttt"``) and gives only what differs; a ``[sources]``
    table may say where each value comes from. Anything else is refused, naming the file and the key."""
    p = Path(name_or_file)
    if p.suffix != ".toml" or not p.exists():
        if p.suffix == ".toml" or p.parent != Path("."):
            raise ConfigError("soil", name_or_file, "no such file")
        data = _read_builtin(name_or_file)
        values = {k: v for k, v in data.get("values", {}).items()}
        return validate(Soil, values, where=f"soil preset {name_or_file}"), {k: f"preset {name_or_file}" for k in values}
    data = load_toml(p)
    fields = set(Soil.model_fields)
    tables = set(data) & set(SOIL_FILE_KEYS)
    if "values" in data:
        unknown = sorted(set(data) - set(SOIL_FILE_KEYS))
        values = data["values"]
        if not isinstance(values, dict):
            raise ConfigError(f"{p}: values", values, "a table of soil fields")
    else:
        unknown = sorted(set(data) - fields - tables)
        values = {k: v for k, v in data.items() if k in fields}
    if unknown:
        raise ConfigError(f"{p}: {unknown[0]}", data[unknown[0]], "unknown key (allowed: " +
                          ", ".join([*SOIL_FILE_KEYS, *sorted(fields)]) + ")")
    wrong = sorted(set(values) - fields)
    if wrong:
        raise ConfigError(f"{p}: values.{wrong[0]}", values[wrong[0]], "unknown key (allowed: " +
                          ", ".join(sorted(fields)) + ")")
    provenance = {k: str(p) for k in values}
    preset = data.get("preset")
    if preset is not None:
        if not isinstance(preset, str):
            raise ConfigError(f"{p}: preset", preset, f"a preset name (built-in: {', '.join(soil_names())})")
        base = _read_builtin(preset).get("values", {})
        provenance = {**{k: f"preset {preset}" for k in base if k not in values}, **provenance}
        values = {**base, **values}
    else:
        required = [k for k in Soil.model_fields if k not in OPTIONAL_FIELDS]
        missing = [k for k in required if k not in values]
        if missing:
            raise ConfigError(f"{p}: {missing[0]}", "(missing)", "required: a soil file gives every field ("
                              + ", ".join(required) + ") or names a preset to start from, e.g. "
                              'preset = "sandy-loam-ttt"')
        for k in OPTIONAL_FIELDS:
            if k not in values:
                provenance[k] = "default (Soil): " + ("the paper's measured angle of repose, section 2.3"
                                                      if k == "repose_angle" else "documented default")
    return validate(Soil, values, where=str(p)), provenance


def soil_preset(name_or_file: str) -> Soil:
    """A built-in soil by name, or a soil TOML file (rules in :func:`load_soil`)."""
    return load_soil(name_or_file)[0]


def paper_disc() -> Disc:
    """The paper's blade: 460 mm diameter, 6 mm thick, 16 deg bevel (section 2.1)."""
    return Disc()
