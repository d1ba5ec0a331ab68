"""Typed results of the DEM scenarios, and the loaders of a run folder's ``summary.json``.

:class:`DiscRunSummary` is what a disc run writes and what :mod:`discforce.validate` reads; its
:class:`RunSetting` carries every setting a comparison must match on (sweep, tilt, depth, speed, disc
diameter, rotation rule). The laboratory tests write :class:`ShearSummary` (direct shear: the peak
Mohr-Coulomb lines c, phi and c_a, delta with their intervals, the residual lines, the points),
:class:`CompressionSummary` (stress against bulk density) and :class:`ConeSummary` (cone index against
depth); :mod:`discforce.calibrate` reads them through these types (:func:`load_lab_summary` for a
folder). Forces in N, torque in N m, angles in degrees (named ``*_deg``), SI otherwise.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, ClassVar, Literal

from pydantic import BaseModel, ConfigDict, ValidationError

from discforce.errors import ConfigError

__all__ = ["RunSetting", "RunTiming", "DiscRunSummary", "RunBed", "load_disc_run_summary", "load_run_bed",
           "write_summary", "summary_json", "SoilLine", "InterfaceLine", "ShearSummary", "CurvePoint", "CompressionSummary",
           "ProfilePoint", "ConeSummary", "LabSummary", "load_lab_summary"]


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


# ---------------------------------------------------------------- the laboratory tests


class _Result(BaseModel):
    model_config = ConfigDict(extra="forbid")


class SoilLine(_Result):
    """A soil-soil Mohr-Coulomb line tau = c + sigma_n tan(phi) with its intervals (at ``confidence``) and
    standard errors, fitted through ``n_points`` points (:func:`discforce.dem.post.mohr_coulomb.fit_mohr_coulomb`)."""

    cohesion_Pa: float
    phi_deg: float
    cohesion_ci_Pa: list[float]
    phi_ci_deg: list[float]
    cohesion_se_Pa: float
    phi_se_deg: float
    confidence: float
    n_points: int
    residual_sd_Pa: float


class InterfaceLine(_Result):
    """A soil-steel line tau = c_a + sigma_n tan(delta), as :class:`SoilLine`."""

    adhesion_Pa: float
    delta_deg: float
    adhesion_ci_Pa: list[float]
    delta_ci_deg: list[float]
    adhesion_se_Pa: float
    delta_se_deg: float
    confidence: float
    n_points: int
    residual_sd_Pa: float


class ShearSummary(_Result):
    """summary.json of a direct shear test (:mod:`discforce.dem.scenarios.lab_shear`).

    The peak lines stand at the top level: ``cohesion_Pa``, ``phi_deg`` and their ``*_ci_*``, ``*_se_*``
    (soil on soil; None without that test), ``adhesion_Pa``, ``delta_deg`` and theirs (soil on steel);
    ``n_points`` and ``residual_sd_Pa`` are the soil-soil peak line's (the interface's own in
    ``interface_n_points``, ``interface_residual_sd_Pa``). ``residual`` and ``interface_residual`` are
    the lines through the residual stresses; ``points`` and ``interface_points`` hold (sigma_n at the
    peak, peak tau, residual tau) per sample, the residual's own sigma_n in
    ``*_residual_normal_stress_Pa``. ``curved_envelope``: the power law through the origin fitted to the
    soil-soil peaks beside the line (:func:`discforce.dem.post.mohr_coulomb.fit_curved_envelope`). xi (the
    cohesion energy density, F = xi pi a^2) is an input."""

    OMIT_NONE: ClassVar[bool] = True  # summary.json has only the lines of the tests that ran

    kind: Literal["lab-shear"] = "lab-shear"
    bulk_density_kg_m3: float
    cohesion_energy_density_J_m3: float
    adhesion_energy_density_J_m3: float
    yield_strength_Pa: float
    particle_radius_m: float
    box_diameter_m: float
    confidence: float
    cohesion_Pa: float | None = None
    phi_deg: float | None = None
    cohesion_ci_Pa: list[float] | None = None
    phi_ci_deg: list[float] | None = None
    cohesion_se_Pa: float | None = None
    phi_se_deg: float | None = None
    n_points: int | None = None
    residual_sd_Pa: float | None = None
    residual: SoilLine | None = None
    curved_envelope: dict[str, Any] | None = None  # tau = A (sigma/sigma_ref)^b of the peaks (mohr_coulomb)
    points: list[list[float]] | None = None
    points_residual_normal_stress_Pa: list[float] | None = None
    adhesion_Pa: float | None = None
    delta_deg: float | None = None
    adhesion_ci_Pa: list[float] | None = None
    delta_ci_deg: list[float] | None = None
    adhesion_se_Pa: float | None = None
    delta_se_deg: float | None = None
    interface_n_points: int | None = None
    interface_residual_sd_Pa: float | None = None
    interface_residual: InterfaceLine | None = None
    interface_points: list[list[float]] | None = None
    interface_points_residual_normal_stress_Pa: list[float] | None = None

    @property
    def soil_line(self) -> SoilLine | None:
        """The soil-soil peak line, None without that test."""
        if self.cohesion_Pa is None:
            return None
        return SoilLine(**{k: getattr(self, k) for k in SoilLine.model_fields})

    @property
    def interface_line(self) -> InterfaceLine | None:
        """The soil-steel peak line, None without that test."""
        if self.adhesion_Pa is None:
            return None
        data = {k: getattr(self, k) for k in InterfaceLine.model_fields if k not in ("n_points", "residual_sd_Pa")}
        return InterfaceLine(**data, n_points=self.interface_n_points, residual_sd_Pa=self.interface_residual_sd_Pa)


class CurvePoint(_Result):
    """One record of a confined compression: the branch, the bulk density and the plate's stress."""

    branch: Literal["loading", "unloading"]
    density_kg_m3: float
    stress_Pa: float


class CompressionSummary(_Result):
    """summary.json of a confined compression (:mod:`discforce.dem.scenarios.lab_compress`):
    ``stress_at_density_Pa`` at the config's ``bulk_density_kg_m3`` on the loading branch (None where it
    never reaches it) and the whole ``curve``."""

    kind: Literal["lab-compress"] = "lab-compress"
    bulk_density_kg_m3: float
    stress_at_density_Pa: float | None
    yield_strength_Pa: float
    stress_over_yield_strength: float | None
    max_density_kg_m3: float | None
    max_stress_Pa: float | None
    settled_density_kg_m3: float
    rebound_density_kg_m3: float | None
    particles: int
    particle_radius_m: float
    cell_diameter_m: float
    time_step_s: float
    curve: list[CurvePoint]

    def branch(self, name: str) -> list[tuple[float, float]]:
        """(density, stress) of the records of one branch, in order."""
        return [(p.density_kg_m3, p.stress_Pa) for p in self.curve if p.branch == name]


class ProfilePoint(_Result):
    """The cone index over one depth step: mean, standard deviation, number of records."""

    depth_m: float
    cone_index_Pa: float
    cone_index_sd_Pa: float
    records: int


class ConeSummary(_Result):
    """summary.json of a cone penetrometer test (:mod:`discforce.dem.scenarios.lab_cone`)."""

    kind: Literal["lab-cone"] = "lab-cone"
    bulk_density_kg_m3: float
    cone_diameter_m: float
    particle_diameter_m: float
    size_ratio: float
    size_ratio_note: str
    mean_cone_index_Pa: float | None
    surface_m: float
    compact_pressure_Pa: float | None
    particles: int
    time_step_s: float
    profile: list[ProfilePoint]
    records: list[list[float]]


LabSummary = ShearSummary | CompressionSummary | ConeSummary
_LAB = {"lab-shear": ShearSummary, "lab-compress": CompressionSummary, "lab-cone": ConeSummary}


def lab_summary(data: dict[str, Any], where: str = "summary") -> LabSummary:
    """A laboratory test's typed summary from its JSON object (the class picked by ``kind``)."""
    cls = _LAB.get(data.get("kind")) if isinstance(data, dict) else None
    if cls is None:
        raise ConfigError(f"{where}: kind", data.get("kind") if isinstance(data, dict) else None,
                          "a laboratory test's summary (" + ", ".join(_LAB) + ")")
    try:
        return cls.model_validate(data)
    except ValidationError as exc:
        first = exc.errors()[0]
        raise ConfigError(f"{where}: " + ".".join(str(p) for p in first["loc"]), first.get("input"),
                          f"not a {data['kind']} summary ({first['msg']})") from None


def load_lab_summary(folder: str | Path) -> LabSummary:
    """The typed summary of a finished laboratory run folder; a clear error for anything else."""
    path = Path(folder) / "summary.json"
    if not path.is_file():
        raise ConfigError("run folder", str(folder), "no summary.json in this folder (is it a finished test?)")
    try:
        data = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError(str(path), "JSON", f"syntax error: {exc}") from None
    return lab_summary(data, str(path))


def summary_json(summary: BaseModel) -> dict[str, Any]:
    """A typed summary as its JSON object; a summary whose class sets ``OMIT_NONE`` leaves out the
    fields it has no value for (a shear summary without the interface test has no ``adhesion_Pa``)."""
    return summary.model_dump(mode="json", exclude_none=bool(getattr(summary, "OMIT_NONE", False)))


def write_summary(summary: BaseModel, path: str | Path) -> None:
    """Write a typed summary as JSON (atomically: a temporary file renamed over the old one)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(summary_json(summary), indent=2) + "\n")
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
