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

__all__ = ["RunSetting", "RunTiming", "DiscRunSummary", "load_disc_run_summary", "write_summary"]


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
