"""Typed results of the DEM scenarios, and the one loader of a run folder's ``summary.json``.

:class:`DiscRunSummary` is what a disc run writes and what :mod:`discforce.validate` reads; its
:class:`RunSetting` carries every setting a comparison must match on (sweep, tilt, depth, speed, disc
diameter, rotation rule). Forces in N, torque in N m, angles in degrees (named ``*_deg``), SI otherwise.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, ValidationError

from discforce.errors import ConfigError

__all__ = ["RunSetting", "RunTiming", "DiscRunSummary", "RunBed", "load_disc_run_summary", "load_run_bed",
           "write_summary"]


class RunSetting(BaseModel):
    """The setting of a disc run: what a DEM result must be matched on."""

    model_config = ConfigDict(extra="forbid")
    sweep_deg: float
    tilt_deg: float
    depth_m: float
    speed_m_s: float
    rotation: Literal["prescribed", "free"]
    rpm_prescribed: float | None = None
    diameter_m: float | None = None  # None for an STL disc


class RunTiming(BaseModel):
    """How long a run took: the one part of summary.json that differs between two runs of the same
    config (the rest is bitwise the same, resumed or not). wall_s: wall time of the disc-run stage,
    summed over the sessions that made it (steps redone after a kill count once, in the session that
    kept them); engine_s: the part inside the engine's step; particle_steps_per_s: particle_steps /
    wall_s."""

    model_config = ConfigDict(extra="forbid")
    wall_s: float
    engine_s: float
    particle_steps_per_s: float
    threads: int


class DiscRunSummary(BaseModel):
    """summary.json of a disc run (:func:`discforce.dem.scenarios.disc_run.summarize`)."""

    model_config = ConfigDict(extra="forbid")
    draught_N: float
    draught_sd_N: float
    vertical_N: float
    vertical_sd_N: float
    side_N: float
    side_sd_N: float
    torque_Nm: float
    torque_sd_Nm: float
    rpm: float
    rpm_sd: float
    window_s: list[float]
    window_x_m: list[float]
    window_samples: int
    steady: bool
    window_source: str
    windows_s: dict[str, list[float] | None]
    particles: int
    bulk_density: float
    setting: RunSetting
    bed: dict[str, float]
    furrow: dict[str, float | None]
    throw: dict[str, Any]
    time_step_s: float
    steps: int
    duration_s: float
    # standard errors of the steady means from the series' autocorrelation (steady_state module notes)
    draught_se_N: float | None = None
    vertical_se_N: float | None = None
    side_se_N: float | None = None
    particle_steps: int | None = None  # particle-steps computed (active particles x steps, summed)
    active_particles_mean: float | None = None  # over the run's steps
    travelling_window: dict[str, Any] | None = None  # the window's settings (None: off)
    timing: RunTiming | None = None  # last: the only non-deterministic part


class RunBed(BaseModel):
    """The DEM soil a disc run ran in: its bed's contact parameters and measured bulk density (what a
    comparison names as the source of a DEM force). The cohesion energy density xi is a contact
    parameter (each contact pulls with F = xi pi a^2, a the contact radius), not a continuum cohesion."""

    model_config = ConfigDict(extra="forbid")
    folder: str  # the bed's folder (the run's own bed/ copy)
    yield_strength_Pa: float  # Y of the soil particles
    cohesion_energy_density_J_m3: float  # xi, soil-soil
    adhesion_energy_density_J_m3: float  # xi, soil-steel
    rolling_friction: float  # mu_r, soil-soil
    friction: float  # mu, soil-soil
    particle_radius_m: float  # the largest radius of the PSD
    bulk_density_kg_m3: float | None = None  # measured on the prepared bed


def write_summary(summary: BaseModel, path: str | Path) -> None:
    """Write a typed summary as JSON (atomically: a temporary file renamed over the old one)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(summary.model_dump(mode="json"), indent=2) + "\n")
    tmp.replace(path)


def load_disc_run_summary(folder: str | Path) -> DiscRunSummary:
    """The typed summary of a finished disc-run folder; a clear error for anything else."""
    d = Path(folder)
    path = d / "summary.json"
    if not d.is_dir():
        raise ConfigError("run folder", str(d), "no such folder")
    if not path.is_file():
        raise ConfigError("run folder", str(d), "no summary.json in this folder (is it a finished DEM run?)")
    try:
        data = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(str(path), "JSON", f"syntax error: {exc}") from None
    try:
        return DiscRunSummary.model_validate(data)
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"])
        raise ConfigError(f"{path}: {where}", first.get("input"), f"not a disc-run summary ({first['msg']})") from None


def load_run_bed(folder: str | Path) -> RunBed | None:
    """The bed of a disc-run folder (``bed/bed.json``, which every disc run writes, inline bed or saved
    one), or None where the folder holds no bed record."""
    from discforce.config.dem import BedConfig
    from discforce.config.schema import validate

    path = Path(folder) / "bed" / "bed.json"
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(str(path), "JSON", f"syntax error: {exc}") from None
    if not isinstance(data, dict) or "config" not in data:
        raise ConfigError(str(path), "config", "not a bed record (the bed's config expected)")
    cfg = validate(BedConfig, data["config"], str(path))
    c = cfg.contact
    rho = (data.get("report") or {}).get("bulk_density_kg_m3")
    return RunBed(folder=str(path.parent), yield_strength_Pa=c.soil.yield_strength,
                  cohesion_energy_density_J_m3=c.soil_soil.cohesion_energy_density,
                  adhesion_energy_density_J_m3=c.soil_steel.cohesion_energy_density,
                  rolling_friction=c.soil_soil.rolling_friction, friction=c.soil_soil.friction,
                  particle_radius_m=max(float(r) for r in cfg.psd.radii),
                  bulk_density_kg_m3=None if rho is None else float(rho))
