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


def soil_preset(name_or_file: str) -> Soil:
    """A built-in soil by name, or a TOML file with a [values] table (or plain keys) of Soil fields."""
    p = Path(name_or_file)
    if p.suffix == ".toml" and p.exists():
        data = load_toml(p)
        where = str(p)
    else:
        data = _read_builtin(name_or_file)
        where = f"soil preset {name_or_file}"
    values = data.get("values", data)
    values = {k: v for k, v in values.items() if k != "sources"}
    return validate(Soil, values, where=where)


def paper_disc() -> Disc:
    """The paper's blade: 460 mm diameter, 6 mm thick, 16 deg bevel (section 2.1)."""
    return Disc()
