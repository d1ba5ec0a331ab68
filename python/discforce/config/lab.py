"""Configuration of the virtual soil laboratory: direct shear, confined compression, cone penetrometer.

Each test is a scenario of its own (``kind = "lab-shear" | "lab-compress" | "lab-cone"``), read by
:func:`discforce.config.dem.load_scenario` like the bed and the disc run, on the same contact law and
the same materials (:class:`~discforce.config.dem.ContactParams`). Every sample is prepared as the soil
bin is: particles of the PSD inserted at random into a steel cylinder (the cell), settled under
gravity, and compacted by a steel plate to the bulk density ``bulk_density`` (1860 kg/m^3, section 2.3
of Khosravani et al. 2023: the soil bin's), so that a test measures the soil the disc meets.

``bed_file`` takes the contact parameters, the PSD and the bulk density from a saved bed (its config
and its measured density) instead of the config's own.

Cohesion energy density (``contact.soil_soil.cohesion_energy_density``, xi in J/m^3) is the DEM's
contact parameter: each contact pulls with F_c = xi pi a^2, a the radius of its contact circle (eq. 35).
It is not the continuum cohesion c (Pa) that the shear test measures and the analytical model takes.
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import field_validator, model_validator

from discforce.config.dem import (
    S23,
    ContactParams,
    Count,
    Psd,
    Time,
    _param,
    _section,
)
from discforce.config.schema import Angle, Density, Length, Model, Number, Pressure, Speed

__all__ = ["SamplePreparation", "LabSample", "ShearConfig", "CompressionConfig", "ConeConfig", "LAB_KINDS"]

ASABE = "ASABE S313.3 (soil cone penetrometer)"


class SamplePreparation(Model):
    """Fill, settle and compact a sample in its cell (as the soil bin's bed, DEM spec scenario 1)."""

    fill_solid_fraction: Number(0.0, 0.6, lo_open=True) = _param(
        0.3, "Solid fraction of the random insertion.", "choice, as the bed's")
    settle_time_max: Time() = _param("1 s", "Longest settling under gravity.", "choice")
    rest_speed: Speed(0.0, 10.0) = _param("0.01 m/s", "rms particle speed below which a stage is at rest.",
                                          "choice, as the bed's")
    compact_speed: Speed(0.0, 10.0) = _param(
        "0.1 m/s", "Plate speed while compacting to the bulk density.", "choice, as the bed's")
    hold_time: Time(0.0, lo_open=False) = _param("0.05 s", "Plate held at the target before the test.",
                                                 "choice")


class LabSample(Model):
    """What every laboratory test shares: the soil, the sample's preparation, the run's numerics."""

    contact: ContactParams = _section(ContactParams, "Materials and pair parameters.")
    psd: Psd = _param({"kind": "mono", "radius": "9.5 mm"}, "Particle size distribution.",
                      "choice: the paper-scale bed's (config.dem.BedConfig)")
    bed_file: str | None = _param(
        None, "A saved bed (folder of 'discforce dem bed'): its contact, PSD and measured bulk density "
        "replace the config's.", "choice")
    bulk_density: Density(0.0, 3e4) = _param("1860 kg/m^3", "rho_b, bulk density the sample is compacted to.",
                                             f"{S23}, the soil bin's")
    preparation: SamplePreparation = _section(SamplePreparation, "Sample preparation stages.")
    seed: Count(0) = _param(1, "Seed of the random insertion; sample k uses seed + k.", "choice")
    time_step: Time(0.0, 1e-2) | None = _param(
        None, "dt (s); none: f sqrt(m_eq,min / K2,max) from the stiffest pair.", "DEM spec, choice")
    time_step_factor: Number(0.0, 1.0, lo_open=True) = _param(0.2, "f of the automatic time step.",
                                                              "DEM spec, choice")
    threads: Count(1) | None = _param(None, "Worker threads; none: all cores. Results do not depend on it.",
                                      "choice")
    checkpoint_wall_interval: Time(0.0, 1e6) = _param("120 s", "Wall-clock time between checkpoints.",
                                                      "choice")

    @field_validator("bulk_density")
    @classmethod
    def _below_solid(cls, v, info):
        contact = info.data.get("contact")
        if contact is not None and v >= contact.soil.density:
            raise ValueError(f"allowed range 0 < value < contact.soil.density = {contact.soil.density:g} kg/m^3")
        return v

    @property
    def r_max(self) -> float:
        return float(max(self.psd.radii))

    def _fits(self, diameter: float, name: str, across: float = 4.0) -> None:
        if diameter < across * 2.0 * self.r_max:
            raise ValueError(f"{name} = {diameter:g} m: allowed range value >= {across:g} particle diameters "
                             f"({across * 2.0 * self.r_max:g} m)")


class ShearConfig(LabSample):
    """A direct shear test (Ucgul, Fielke and Saunders 2015 validated this contact law against it).

    A circular box of two steel rings: the lower ring stands on a steel floor, the upper ring on it,
    the sample fills both to ``box_height`` at the bulk density (the shear plane at mid-height). After
    the compaction a servo-controlled top plate unloads the sample to the normal stress sigma_n and
    holds it there while the upper ring is pushed along +x at ``shear_speed`` for ``shear_displacement``.
    The shear and normal stresses are those across the shear plane: the force of the particles above
    it on those below, through their contacts, over the plane's area (the overlap of the two rings'
    circles); the box's own force is recorded beside them (:mod:`discforce.dem.scenarios.lab_shear`). The **interface** test puts a steel block in place of the
    lower half: the soil in the upper ring slides on steel (soil-steel adhesion c_a and friction
    angle delta).
    """

    kind: Literal["lab-shear"] = "lab-shear"
    box_diameter: Length(0.0, 10.0) = _param("300 mm", "Inner diameter of the rings.",
                                             "choice: about 16 particle diameters of the default PSD "
                                             "(ASTM D3080 asks for at least 10)")
    box_height: Length(0.0, 10.0) = _param("150 mm", "Sample height (both halves; the shear plane at "
                                           "mid-height).", "choice: ASTM D3080 asks for at least 6 "
                                           "particle diameters")
    normal_stresses: list[Pressure(0.0, 1e9, lo_open=True)] = _param(
        ["10 kPa", "20 kPa", "40 kPa"], "sigma_n, the normal stresses (at least three for the fit).",
        "choice: the range of the disc's passive zone at 67 mm depth")
    soil_soil: bool = _param(True, "Run the soil-soil test (c, phi).", "choice")
    interface: bool = _param(True, "Run the soil-steel interface test (c_a, delta).", "choice")
    consolidation: Literal["density", "normal_stress"] = _param(
        "density", "density: compacted to bulk_density first, then unloaded to sigma_n (the soil bin's "
        "state: overconsolidated wherever the compaction stress exceeds sigma_n); normal_stress: the "
        "settled sample is loaded to sigma_n directly (normally consolidated).", "choice")
    ring_gap: Length(0.0, 1.0, lo_open=False) | None = _param(
        None, "Gap between the rings (the interface test: between the ring and the steel face); none: one "
        "largest particle radius.", "choice: without a gap the upper ring's rim ploughs through the lower "
        "half's top layer and its force grows with the displacement whatever the normal stress; a radius "
        "keeps every particle in (it cannot pass a gap narrower than its diameter)")
    shear_speed: Speed(0.0, 10.0) = _param("20 mm/s", "Speed of the upper ring.",
                                           "choice: inertial number below 1e-2 at 10 kPa")
    shear_displacement: Length(0.0, 10.0) | None = _param(
        None, "How far the ring is pushed; none: 12 % of the box diameter.",
        "choice: peaks come within a few %, the residual plateau after 8 to 10 %")
    residual_fraction: Number(0.0, 1.0, lo_open=True, hi_open=True) = _param(
        0.3, "The residual shear stress is the mean over this last fraction of the displacement.", "choice")
    record_step: Length(0.0, 1.0) = _param("0.5 mm", "Shear displacement between records.", "choice")
    servo_max_speed: Speed(0.0, 10.0) = _param(
        "0.05 m/s", "Top plate's largest speed; its gain is this over sigma_n (full speed at 100 % error).",
        "choice")
    servo_hold_time: Time(0.0, lo_open=False) = _param(
        "0.1 s", "Time at sigma_n before shearing.", "choice: the servo's response time is about 30 ms")
    replicates: Count(1) = _param(1, "Samples per normal stress (seeds seed + k).", "choice")
    confidence: Number(0.5, 1.0, hi_open=True) = _param(0.95, "Level of the fit's confidence intervals.",
                                                        "choice")

    @model_validator(mode="after")
    def _check(self):
        self._fits(self.box_diameter, "box_diameter", 6.0)
        if self.box_height < 4.0 * 2.0 * self.r_max:
            raise ValueError(f"box_height = {self.box_height:g} m: allowed range value >= 4 particle diameters")
        if len(self.normal_stresses) * self.replicates < 3:
            raise ValueError("normal_stresses: give at least three (or replicates) for a fit with an interval")
        if not (self.soil_soil or self.interface):
            raise ValueError("soil_soil and interface are both false: nothing to test")
        return self

    @property
    def displacement(self) -> float:
        return self.shear_displacement if self.shear_displacement is not None else 0.12 * self.box_diameter


class CompressionConfig(LabSample):
    """Confined (oedometer) compression: vertical stress against bulk density, loading and unloading.

    The settled sample in a steel cylinder is compressed by a top plate moving down at
    ``loading_speed`` until the bulk density reaches ``max_density`` (or the stress ``max_stress``), then
    the plate moves back up at the same speed until it no longer touches the soil. The stress is the
    plate's force over the cell's area; the bulk density the particles' mass over the volume under the
    plate. ``stress_at_density_Pa`` is the loading branch's stress at ``bulk_density``.
    """

    kind: Literal["lab-compress"] = "lab-compress"
    cell_diameter: Length(0.0, 10.0) = _param("300 mm", "Inner diameter of the cell.", "choice")
    sample_height: Length(0.0, 10.0) = _param("150 mm", "Sample height at bulk_density (sets the mass).",
                                              "choice: half the cell's diameter, as oedometer rings are "
                                              "squat to keep wall friction small")
    loading_speed: Speed(0.0, 10.0) = _param("50 mm/s", "Plate speed, loading and unloading.",
                                             "choice: a strain rate below 0.5 /s, quasi-static")
    max_density: Density(0.0, 3e4) | None = _param(None, "Loading stops here; none: 3 % above bulk_density.",
                                                   "choice")
    max_stress: Pressure(0.0, 1e10, lo_open=True) | None = _param(
        None, "Loading also stops at this stress (Pa); none: no cap.", "choice")
    record_step: Length(0.0, 1.0) = _param("0.2 mm", "Plate travel between records.", "choice")

    @model_validator(mode="after")
    def _check(self):
        self._fits(self.cell_diameter, "cell_diameter", 6.0)
        if self.max_density is not None and not self.bulk_density < self.max_density < self.contact.soil.density:
            raise ValueError("max_density: allowed range bulk_density < value < contact.soil.density")
        return self

    @property
    def density_limit(self) -> float:
        return self.max_density if self.max_density is not None else 1.03 * self.bulk_density


class ConeConfig(LabSample):
    """A cone penetrometer profile: cone index (force over the cone's base area) against depth.

    The sample is compacted to the bulk density in a steel cylinder, the plate is lifted off and the
    soil relaxes, then a steel cone on a shaft (30 deg apex, ASABE S313.3) is pushed in from the surface
    at ``penetration_speed`` down to ``max_depth``. The cone must be several particles wide for the
    index to mean anything: the result states the cone-to-particle diameter ratio.
    """

    kind: Literal["lab-cone"] = "lab-cone"
    cell_diameter: Length(0.0, 10.0) = _param("300 mm", "Inner diameter of the cell.", "choice")
    sample_height: Length(0.0, 10.0) = _param("200 mm", "Sample height at bulk_density.", "choice")
    cone_diameter: Length(0.0, 1.0) = _param("20.27 mm", "Cone base diameter.", f"{ASABE}, large cone")
    cone_apex_angle: Angle(5.0, 120.0) = _param(30.0, "Apex angle of the cone (deg).", ASABE)
    shaft_diameter: Length(0.0, 1.0) = _param("15.88 mm", "Shaft diameter.", f"{ASABE}, large cone")
    penetration_speed: Speed(0.0, 10.0) = _param("30 mm/s", "Cone speed.", f"{ASABE}: 1829 mm/min")
    max_depth: Length(0.0, 10.0) = _param("100 mm", "Depth of the cone's base at the end (its tip is a cone "
                                          "height deeper).", "choice")
    depth_step: Length(0.0, 1.0) = _param("5 mm", "Depth bins of the profile.", "choice")
    relax_time: Time() = _param("0.1 s", "Relaxation after the plate is lifted off.", "choice")

    @model_validator(mode="after")
    def _check(self):
        self._fits(self.cell_diameter, "cell_diameter", 6.0)
        if self.shaft_diameter > self.cone_diameter:
            raise ValueError("shaft_diameter: allowed range value <= cone_diameter")
        if self.max_depth + self.cone_height > self.sample_height - 4.0 * self.r_max:
            raise ValueError(f"max_depth: allowed range value <= sample_height - cone height - two particle "
                             f"diameters = {self.sample_height - self.cone_height - 4.0 * self.r_max:g} m "
                             "(the tip stays off the floor)")
        if 4.0 * self.cone_diameter > self.cell_diameter:
            raise ValueError("cone_diameter: allowed range value <= cell_diameter / 4 (wall effect)")
        return self

    @property
    def cone_height(self) -> float:
        return 0.5 * self.cone_diameter / math.tan(0.5 * self.cone_apex_angle)

    @property
    def size_ratio(self) -> float:
        """Cone base diameter over the largest particle diameter."""
        return self.cone_diameter / (2.0 * self.r_max)


LAB_KINDS = {"lab-shear": ShearConfig, "lab-compress": CompressionConfig, "lab-cone": ConeConfig}
