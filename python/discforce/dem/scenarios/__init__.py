"""The DEM scenarios, one registered kind each, behind one interface.

A :class:`Scenario` gives its config type (``kind = "..."`` in a TOML file), how to start it into a run
folder and how to resume one, and the type of its result. The command line, a study and the Python API
all go through :func:`start` and :func:`resume`, which pick the scenario by the config's or the run
folder's ``kind``. A new scenario is one module here plus one :func:`register` call below.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from discforce.errors import ConfigError

__all__ = ["Scenario", "register", "scenario", "kinds", "start", "resume"]


@dataclass(frozen=True)
class Scenario:
    """kind: the config's ``kind``; config: its pydantic model; result: the type its run returns;
    start(config_file, out, **options) and resume(folder, show=...) run it in a run folder."""

    kind: str
    config: type
    result: type
    start: Callable[..., Any]
    resume: Callable[..., Any]
    doc: str = ""


_REGISTRY: dict[str, Scenario] = {}


def register(s: Scenario) -> Scenario:
    if s.kind in _REGISTRY:
        raise ValueError(f"scenario kind {s.kind!r} registered twice")
    _REGISTRY[s.kind] = s
    return s


def kinds() -> tuple[str, ...]:
    return tuple(_REGISTRY)


def scenario(kind: str) -> Scenario:
    try:
        return _REGISTRY[kind]
    except KeyError:
        raise ConfigError("kind", kind, f"allowed: {', '.join(_REGISTRY)}") from None


def start(config_file: str | Path, out: str | Path, **options: Any) -> Any:
    """Start the scenario that ``config_file`` names by its ``kind`` in the run folder ``out``."""
    from discforce.config.dem import load_scenario

    cfg = load_scenario(config_file)
    return scenario(cfg.kind).start(config_file, out, **options)


def resume(path: str | Path, *, show: bool = True) -> Any:
    """Continue a run folder of any scenario from its last checkpoint (its run.json names the kind)."""
    from discforce.dem.runner import RunFolder

    folder = RunFolder(path)
    kind = str(folder.info().get("kind"))
    with folder.lock():
        return scenario(kind).resume(folder, show=show)


def _register_builtin() -> None:
    from discforce.config.dem import BedConfig, DiscRunConfig
    from discforce.dem.scenarios import bed, disc_run
    from discforce.dem.summary import DiscRunSummary

    register(Scenario("bed", BedConfig, bed.Bed, bed.start_bed, bed.resume_bed,
                      "a soil-bin bed: fill, settle, compact, release, relax"))
    register(Scenario("disc-run", DiscRunConfig, DiscRunSummary, disc_run.start_run, disc_run.resume_run,
                      "a disc towed through a bed: forces, rpm, furrow, snapshots"))
    from discforce.config.lab import CompressionConfig, ConeConfig, ShearConfig
    from discforce.dem.scenarios import lab_compress, lab_cone, lab_shear
    from discforce.dem.summary import CompressionSummary, ConeSummary, ShearSummary

    register(Scenario("lab-shear", ShearConfig, ShearSummary, lab_shear.start_shear, lab_shear.resume_shear,
                      "direct shear, soil-soil and soil-steel: peak, residual, Mohr-Coulomb fit"))
    register(Scenario("lab-compress", CompressionConfig, CompressionSummary, lab_compress.start_compress,
                      lab_compress.resume_compress, "confined compression: stress against bulk density"))
    register(Scenario("lab-cone", ConeConfig, ConeSummary, lab_cone.start_cone, lab_cone.resume_cone,
                      "cone penetrometer: cone index against depth"))


_register_builtin()
