"""Configuration of the DEM scenarios: soil bin, disc run, angle of repose (TOML or Python).

Each scenario is one validated object (:class:`BedConfig`, :class:`DiscRunConfig`,
:class:`ReposeConfig`); :func:`load_scenario` reads a TOML file and picks the class from its
``kind = "bed" | "disc-run" | "repose"``. Rules of :mod:`discforce.config.schema` apply: unknown keys are
rejected, quantities take a unit string ("67 mm", "2 km/h", "1e-5 s") or a bare SI number, angles a
bare number in degrees, and a bad value is a :class:`~discforce.errors.ConfigError` naming the field.

Every default is stated in its field's description, written from the same value that the field is
given (see :func:`_param`), with its source: the paper (Khosravani et al. 2023, Agriculture, section
2.3 and Table 2), the DEM spec's choices, or a choice made here with its reason. :func:`defaults_table`
lists them all.

Symbols (Table 2 and the DEM spec): rho density, G shear modulus, nu Poisson's ratio, Y yield strength
(Walton-Braun loading stiffness K1 = 5 r_eq min(Y_a, Y_b)), e restitution (unloading K2 = K1 / e^2),
mu sliding friction, mu_r rolling friction, xi cohesion (soil-soil) or adhesion (soil-steel) energy
density (F_c = xi A_c, eq. 35), n_c damping factor (eq. 27), n_k tangential stiffness factor (eq. 26).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Annotated, Any, Literal, Union

from pydantic import BaseModel, Discriminator, Field, Tag, field_validator, model_validator

from discforce.config.disc import Disc
from discforce.data import table4_rpm
from discforce.config import constants as _heap
from discforce.config import constants as _steady
from discforce.errors import ConfigError
from discforce.config.schema import (
    Angle,
    Density,
    Length,
    Model,
    Number,
    Pressure,
    Speed,
    _bounded,
    load_toml,
    validate,
)

__all__ = [
    "Material", "SoilMaterial", "SteelMaterial", "PairParams", "SoilSoil", "SoilSteel", "ContactParams",
    "MonoPsd", "TablePsd", "Psd", "BedStages", "BedTile", "BedConfig",
    "PrescribedRotation", "FreeRotation", "Rotation", "SteadyCriteria", "TravellingWindow", "DiscRunConfig",
    "HeapFit", "ReposeConfig", "Scenario", "load_scenario", "scenario_from_dict",
    "defaults_table", "disc_mass", "disc_axle_inertia",
]

PAPER = "Khosravani et al. 2023"
T2 = f"{PAPER}, Table 2"
S23 = f"{PAPER}, section 2.3"
SPEC = "DEM spec, choice"


def Time(lo: float = 0.0, hi: float | None = None, lo_open: bool = True):
    """A duration in s ("1 ms", "120 s" or a bare number of seconds)."""
    return Annotated[float, _bounded("time", lo, hi, lo_open, True, "s", 1.0)]


def Count(lo: int = 0, hi: int | None = None):
    return Annotated[int, Field(ge=lo, le=hi, strict=False)]


def _toml(value: Any) -> str:
    """A default written as it would be in a TOML file (None: 'none', i.e. leave the key out)."""
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return repr(value)
    if isinstance(value, float):
        if value != 0.0 and not 1e-3 <= abs(value) < 1e5:  # 5e7, not 50000000.0
            for digits in range(17):
                text = f"{value:.{digits}e}"
                if float(text) == value:
                    mant, exp = text.split("e")
                    return f"{mant}e{int(exp)}"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_toml(v)}" for k, v in value.items()) + " }"
    raise TypeError(f"no TOML form for {value!r}")


def _param(default: Any, doc: str, source: str) -> Any:
    """A field whose description states its default in TOML form and its source, from one value."""
    return Field(default=default, description=f"{doc} Default: {_toml(default)} ({source}).")


def _section(cls: type[BaseModel], doc: str) -> Any:
    """A nested model field defaulting to that model's own documented defaults."""
    return Field(default_factory=cls, description=f"{doc} Default: the defaults of {cls.__name__}.")


# ---------------------------------------------------------------- materials and contact pairs


class Material(Model):
    """A body's material: rho (kg/m^3), G (Pa), nu, Y (Pa)."""

    density: Density(0.0, 3e4)
    shear_modulus: Pressure(0.0, 1e13, lo_open=True)
    poisson: Number(0.0, 0.5, hi_open=True)
    yield_strength: Pressure(0.0, 1e12, lo_open=True)


class SoilMaterial(Material):
    """The soil particles' material (Table 2; Y is not in the paper)."""

    density: Density(0.0, 3e4) = _param("2600 kg/m^3", "rho_s, solid density of the particles.",
                                        f"{T2}, sand particles")
    shear_modulus: Pressure(0.0, 1e13, lo_open=True) = _param(5e7, "G (Pa).", T2)
    poisson: Number(0.0, 0.5, hi_open=True) = _param(0.3, "nu.", T2)
    yield_strength: Pressure(0.0, 1e12, lo_open=True) = _param(
        1e7, "Y (Pa), sets K1 = 5 r_eq Y; it decides the plastic overlap the compaction leaves and so "
        "how much the cohesion counts (DEM spec, 'What the yield strength decides'); a calibration "
        "parameter.", "choice: not in Table 2; the value of the LIGGGHTS comparison decks")


class SteelMaterial(Material):
    """The tool's, bin's and test rig's material (Table 2; Y is not in the paper)."""

    density: Density(0.0, 3e4) = _param("7861 kg/m^3", "rho (tool inertia of a free disc).", T2)
    shear_modulus: Pressure(0.0, 1e13, lo_open=True) = _param(7.9e10, "G (Pa).", T2)
    poisson: Number(0.0, 0.5, hi_open=True) = _param(0.3, "nu.", T2)
    yield_strength: Pressure(0.0, 1e12, lo_open=True) = _param(
        2.5e8, "Y (Pa); K1 takes min(Y_soil, Y_steel), so the soil's value governs.",
        "choice: yield strength of a mild structural steel")


class PairParams(Model):
    """Parameters of a material pair: e, mu, mu_r, xi (J/m^3), n_k, n_c.

    ``cohesion_energy_density`` xi is not a continuum cohesion c (Pa): the linear cohesion force of a
    contact is F_c = xi A with A = pi a^2 the area of the contact circle (eq. 35). Codes differ in the
    area they multiply xi by; a value taken from another code must be converted to this convention.
    """

    restitution: Number(0.0, 1.0, lo_open=True)
    friction: Number(0.0, 10.0)
    rolling_friction: Number(0.0, 10.0)
    cohesion_energy_density: Pressure(0.0, 1e9)
    damping_factor: Number(0.0, 10.0) = _param(
        0.0, "n_c, normal damping factor (eq. 27); 0 leaves the restitution to the hysteresis alone.",
        SPEC)
    stiffness_factor: Number(0.0, 10.0, lo_open=True) = _param(
        1.0, "n_k, tangential stiffness factor: k_t = n_k K1 (eq. 26).", SPEC)


class SoilSoil(PairParams):
    """Soil-soil contacts (Table 2)."""

    restitution: Number(0.0, 1.0, lo_open=True) = _param(0.1, "e, soil-soil.", f"{T2}, calibrated")
    friction: Number(0.0, 10.0) = _param(0.7, "mu, soil-soil.", T2)
    rolling_friction: Number(0.0, 10.0) = _param(0.28, "mu_r, soil-soil (EDEM type A, eq. 32).",
                                                 f"{T2}, calibrated")
    cohesion_energy_density: Pressure(0.0, 1e9) = _param("9000 J/m^3", "xi, cohesion energy density (eq. 35).",
                                                f"{T2}, direct shear test")


class SoilSteel(PairParams):
    """Soil-steel contacts (Table 2 except e)."""

    restitution: Number(0.0, 1.0, lo_open=True) = _param(
        0.1, "e, soil-steel.", "choice: not in Table 2; the soil's plastic deformation governs an "
        "impact on steel, so the soil-soil value, as in the LIGGGHTS comparison decks")
    friction: Number(0.0, 10.0) = _param(0.5, "mu, soil-steel.", T2)
    rolling_friction: Number(0.0, 10.0) = _param(0.05, "mu_r, soil-steel.", T2)
    cohesion_energy_density: Pressure(0.0, 1e9) = _param("3700 J/m^3", "xi, adhesion energy density soil-tool.",
                                                f"{T2}, direct shear test")


class ContactParams(Model):
    """Materials and pair parameters of the contact law (DEM spec, 'Contact law')."""

    soil: SoilMaterial = _section(SoilMaterial, "Soil particles' material.")
    steel: SteelMaterial = _section(SteelMaterial, "Tool, bin and rig material.")
    soil_soil: SoilSoil = _section(SoilSoil, "Soil-soil pair.")
    soil_steel: SoilSteel = _section(SoilSteel, "Soil-steel pair.")


# ---------------------------------------------------------------- particle size distribution


class MonoPsd(Model):
    """Equal spheres of one radius."""

    kind: Literal["mono"] = "mono"
    radius: Length(0.0, 1.0)

    @property
    def radii(self) -> tuple[float, ...]:
        return (self.radius,)

    @property
    def mass_fractions(self) -> tuple[float, ...]:
        return (1.0,)


class TablePsd(Model):
    """Discrete classes: (radius, mass fraction) pairs; fractions sum to 1; sorted by radius."""

    kind: Literal["table"] = "table"
    classes: list[tuple[Length(0.0, 1.0), Number(0.0, 1.0, lo_open=True)]]

    @field_validator("classes")
    @classmethod
    def _check(cls, v):
        if not v:
            raise ValueError("give at least one (radius, mass fraction) class")
        total = sum(f for _, f in v)
        if abs(total - 1.0) > 1e-6:
            raise ValueError(f"mass fractions must sum to 1, they sum to {total:g}")
        radii = [r for r, _ in v]
        if len(set(radii)) != len(radii):
            raise ValueError("radii must be distinct")
        return sorted(v)

    @property
    def radii(self) -> tuple[float, ...]:
        return tuple(r for r, _ in self.classes)

    @property
    def mass_fractions(self) -> tuple[float, ...]:
        return tuple(f for _, f in self.classes)


def _tagged(key: str, *models: type[BaseModel]):
    """A union of ``models`` told apart by their ``key`` field; a table that leaves ``key`` out gets
    the first model (whose ``key`` has that default), and an unknown value names the allowed ones."""
    tags = [m.model_fields[key].default for m in models]

    def tag(v: Any):
        return v.get(key, tags[0]) if isinstance(v, dict) else getattr(v, key, tags[0])

    allowed = ", ".join(tags)
    return Annotated[Union[tuple(Annotated[m, Tag(t)] for m, t in zip(models, tags))],
                     Discriminator(tag, custom_error_type="tag_not_allowed",
                                   custom_error_message=f"{key}: allowed {allowed}")]


Psd = _tagged("kind", MonoPsd, TablePsd)


def psd_mean_volume(psd: MonoPsd | TablePsd) -> float:
    """Mean particle volume (m^3) by number: sum f_i / sum (f_i / V_i) for mass fractions f_i."""
    return 1.0 / sum(f / (4.0 / 3.0 * math.pi * r ** 3) for r, f in zip(psd.radii, psd.mass_fractions))


# ---------------------------------------------------------------- soil bin


class BedStages(Model):
    """Preparing a bed: fill, settle, compact, release, relax (DEM spec, scenario 1).

    Fill: the particles needed for the target bulk density over the bin's volume are inserted at random
    without overlap at a loose solid fraction, above the bin. Settle under gravity until at rest. Compact:
    a top plate moves down until the bulk density (particle mass over the volume under the plate)
    reaches the target, and holds. Release: the plate moves up and away. Relax until at rest. "At rest":
    the rms particle speed is below ``rest_speed``, or the stage's maximum time has passed.
    """

    fill_solid_fraction: Number(0.0, 0.6, lo_open=True) = _param(
        0.3, "Solid fraction of the random insertion.",
        "choice: loose enough for non-overlapping random insertion, as the LIGGGHTS comparison decks")
    settle_time_max: Time() = _param("2 s", "Longest settling under gravity.", "choice")
    rest_speed: Speed(0.0, 10.0) = _param("0.01 m/s", "rms particle speed below which a stage is at rest.",
                                          "choice")
    compact_speed: Speed(0.0, 10.0) = _param(
        "0.1 m/s", "Plate speed while compacting.", "choice: slow against the particles' impact "
        "speeds, so that the compaction is quasi-static")
    compact_hold_time: Time(0.0, lo_open=False) = _param("0.2 s", "Plate held at the target before release.",
                                                         "choice")
    release_speed: Speed(0.0, 10.0) = _param("0.1 m/s", "Plate speed while lifting it off.", "choice")
    relax_time_max: Time() = _param("1 s", "Longest relaxation after the release.", "choice")


class BedTile(Model):
    """A bed made as one periodic tile and copied (:meth:`discforce.dem.World.tile`).

    The bin's footprint is cut into ``nx`` x ``ny`` equal tiles; one tile, periodic along x and y (no
    side walls: its particles across each face touch those of the opposite face), is filled, settled,
    compacted and relaxed like a whole bed, then copied side by side with every contact's history, the
    plastic overlaps included, carried across the seams. The bed costs one tile's preparation, and it is
    periodic along x and y (a disc run on it meets no side or end walls: the bin continues as soil).
    """

    nx: Count(1) = _param(1, "Copies along the travel (x); the tile is bin_length / nx long.", "choice")
    ny: Count(1) = _param(1, "Copies across (y); the tile is bin_width / ny wide.", "choice")


class BedConfig(Model):
    """A soil bin bed (DEM spec, scenario 1): one bed serves many disc runs.

    The bin spans 0 <= x <= bin_length (travel direction), 0 <= y <= bin_width, and its floor is
    z = -bin_depth, so that the prepared soil surface is z = 0. The particle mass is
    bulk_density x bin volume.
    """

    kind: Literal["bed"] = "bed"
    contact: ContactParams = _section(ContactParams, "Materials and pair parameters.")
    bin_length: Length(0.0, 100.0) = _param("4000 mm", "Bin length along the travel (x).", S23)
    bin_width: Length(0.0, 100.0) = _param("1500 mm", "Bin width (y).", S23)
    bin_depth: Length(0.0, 10.0) = _param("300 mm", "Bin depth (z).", S23)
    psd: Psd = _param(
        {"kind": "mono", "radius": "9.5 mm"},
        "Particle size distribution, {kind = \"mono\", radius} or {kind = \"table\", classes = "
        "[[radius, mass fraction], ...]}.",
        f"choice: the paper's 'nominal 40 mm' with the soil's PSD is not given; 9.5 mm is the radius of "
        f"equal spheres that give about its 359,188 particles (358,550) in its bin at 1860 kg/m^3 and "
        f"2600 kg/m^3 solid "
        f"({S23})")
    bulk_density: Density(0.0, 3e4) = _param("1860 kg/m^3", "rho_b, target bulk density of the compacted "
                                             "bed; must be below the solid density.", f"{S23}, dry basis")
    stages: BedStages = _section(BedStages, "Preparation stages.")
    seed: Count(0) = _param(1, "Seed of the random insertion.", "choice")
    tile: BedTile | None = _param(
        None, "Make the bed as one periodic tile copied nx x ny times ({nx, ny}); none: the whole bin with "
        "walls.", "choice")
    time_step: Time(0.0, 1e-2) | None = _param(
        None, "dt (s); none: f sqrt(m_eq,min / K2,max) from the stiffest pair.", SPEC)
    time_step_factor: Number(0.0, 1.0, lo_open=True) = _param(0.2, "f of the automatic time step.", SPEC)
    threads: Count(1) | None = _param(None, "Worker threads; none: all cores. Results do not depend on it.",
                                      "choice")

    @field_validator("psd")
    @classmethod
    def _psd_fits(cls, v, info):
        dims = [info.data.get(k) for k in ("bin_length", "bin_width", "bin_depth")]
        if all(d is not None for d in dims) and 2.0 * max(v.radii) >= min(dims):
            raise ValueError(f"largest particle diameter {2 * max(v.radii):g} m does not fit the bin")
        return v

    @field_validator("tile")
    @classmethod
    def _tile_fits(cls, v, info):
        psd = info.data.get("psd")
        if v is None or psd is None:
            return v
        # the engine's periodic neighbour grid needs 3 cells of 2 r_max + skin (skin 0.15 r_min) per period
        need = 3.0 * (2.0 * max(psd.radii) + 0.15 * min(psd.radii))
        for n, key, name in ((v.nx, "bin_length", "nx"), (v.ny, "bin_width", "ny")):
            side = info.data.get(key)
            if side is not None and side / n < need:
                raise ValueError(f"{name} = {n}: the tile's {key} / {name} = {side / n:.4g} m must be at least "
                                 f"3 (2 r_max + skin) = {need:.4g} m, so {name} <= {int(side // need)}")
        return v

    @field_validator("bulk_density")
    @classmethod
    def _below_solid(cls, v, info):
        contact = info.data.get("contact")
        if contact is not None and v >= contact.soil.density:
            raise ValueError(f"allowed range 0 < value < contact.soil.density = {contact.soil.density:g} "
                             "kg/m^3 (a bulk density cannot reach the solid density)")
        return v

    @property
    def solid_fraction(self) -> float:
        """rho_b / rho_s (0.715 for the paper's bed: above random close packing, reached by overlap)."""
        return self.bulk_density / self.contact.soil.density

    @property
    def particle_mass(self) -> float:
        """Total particle mass (kg): rho_b times the bin volume."""
        return self.bulk_density * self.bin_length * self.bin_width * self.bin_depth

    @property
    def copies(self) -> tuple[int, int]:
        """(nx, ny) of the tile; (1, 1) without one."""
        return (1, 1) if self.tile is None else (int(self.tile.nx), int(self.tile.ny))

    @property
    def prepared_footprint(self) -> tuple[float, float]:
        """(length, width) of what is filled and compacted: the tile, or the whole bin."""
        nx, ny = self.copies
        return self.bin_length / nx, self.bin_width / ny

    @property
    def particle_count(self) -> int:
        """Number of particles that mass makes with this PSD (nearest integer)."""
        return round(self.particle_mass / self.contact.soil.density / psd_mean_volume(self.psd))


# ---------------------------------------------------------------- disc run


class PrescribedRotation(Model):
    """The disc's spin is imposed (the paper: Table 4's measured rpm)."""

    mode: Literal["prescribed"] = "prescribed"
    rpm: Number(0.0, 1000.0) | None = _param(
        None, "Spin (rev/min) in the disc's rolling direction; none: Table 4 for the run's sweep and "
        "tilt (an error for other settings).", f"{PAPER}, Table 4")

    @property
    def omega(self) -> float:
        """omega (rad/s)."""
        return (self.rpm or 0.0) * 2.0 * math.pi / 60.0


class FreeRotation(Model):
    """The disc spins freely: I_axle d(omega)/dt = M_axle - M_bearing (DEM spec, 'Disc motion').

    M_bearing = bearing_torque + bearing_coefficient x P opposes the spin, P the magnitude of the soil's
    force on the disc (the axle load).
    """

    mode: Literal["free"] = "free"
    bearing_torque: Number(0.0, 1e4) = _param(
        0.2, "Constant part of the bearing friction torque (N m).",
        "choice: seal drag of a sealed disc hub, order of magnitude; not measured in the paper")
    bearing_coefficient: Length(0.0, 1.0, lo_open=False) = _param(
        2.25e-5, "Bearing torque per axle load (m).", "choice: SKF rolling-bearing estimate "
        "M = 0.5 mu P d with mu = 0.0015 (deep groove ball bearing) and bore d = 30 mm")
    axle_inertia: Number(0.0, 1e3, lo_open=True) | None = _param(
        None, "I_axle (kg m^2); none: that of the analytic steel disc (disc_axle_inertia); required "
        "with an STL disc.", "computed")
    initial_rpm: Number(0.0, 1000.0) = _param(0.0, "Spin at the start (rev/min).", "choice: at rest")


Rotation = _tagged("mode", PrescribedRotation, FreeRotation)


class SteadyCriteria(Model):
    """The steady-state criterion of :mod:`discforce.dem.post.steady_state` (its defaults)."""

    n_blocks: Count(3) = _param(_steady.DEFAULT_N_BLOCKS, "Blocks over the engaged record.",
                                "choice, steady_state")
    min_fraction: Number(0.0, 1.0) = _param(_steady.DEFAULT_MIN_FRACTION,
                                            "Shortest window, fraction of the engaged record.",
                                            "choice, steady_state")
    alpha: Number(0.0, 1.0, lo_open=True, hi_open=True) = _param(
        _steady.DEFAULT_ALPHA, "Significance level of the band and trend tests.", "choice, steady_state")
    guard_blocks: Count(0) = _param(_steady.DEFAULT_GUARD_BLOCKS, "Blocks dropped at each end.",
                                    "choice, steady_state")
    margin: Length(0.0, 10.0, lo_open=False) = _param(
        "50 mm", "Extra distance inside the bed's ends before the disc counts as engaged.",
        "choice: covers tilt and the soil pushed ahead, about 2.5 particle diameters of the default bed")

    def criteria(self) -> dict[str, float | int]:
        """Keywords for :func:`discforce.dem.post.steady_state.steady_state` (``margin`` included)."""
        return self.model_dump()


class TravellingWindow(Model):
    """The window that travels with the disc (DEM spec: computing only what moves).

    A box around the disc's footprint (its part below the surface plus a depth above it, for the soil
    it heaps) with margins ahead, behind, to each side and below; it moves with the disc. Particles in
    it are computed; soil ahead wakes when the box reaches it; a particle outside it is frozen once its
    speed has stayed below ``rest_speed`` for ``rest_time``. A frozen particle still pushes on the
    computed ones and on the disc with its full contact law (the engine's frozen particles), but it
    does not yield: the frozen soil is a rigid rough wall. Defaults of the margins, with d the working
    depth and d_p the largest particle diameter (choice): ahead 6 d + 4 d_p, behind d + 4 d_p, each side
    1.5 d + 4 d_p, below the footprint d / 2 + 3 d_p. The margin ahead is the one that matters: a compacted
    bed carries the disc's push well ahead of the soil that moves, and at the quick scale (d 67 mm,
    d_p 30 mm, sweep 45) frozen soil 254 mm ahead of the footprint (2 d + 4 d_p) raised the draught
    while the disc entered by 11-16 % in each of four runs, 350 mm by 8-9 %, 500 mm by 2-5 %, against a
    scatter of 2.5 % between runs without a window (examples/README.md). At the paper's resolution the defaults
    make a box of about 0.95 m along the longest footprint (sweep 6), 0.68 m across the widest (sweep
    90) and 0.16 m deep, about 20,000 of the bin's 359,000 particles."""

    mode: Literal["auto", "off"] = _param(
        "off", "auto: compute the window only; off: every particle at every step.",
        "choice: off unless asked, as every existing run; the paper's and quick examples say auto")
    ahead: Length(0.0, 100.0, lo_open=False) | None = _param(
        None, "Margin ahead of the footprint's leading edge (m); none: 6 d + 4 d_p.", "choice")
    behind: Length(0.0, 100.0, lo_open=False) | None = _param(
        None, "Margin behind the footprint's trailing edge (m); none: d + 4 d_p.", "choice")
    sides: Length(0.0, 100.0, lo_open=False) | None = _param(
        None, "Margin beyond each side of the footprint (m); none: 1.5 d + 4 d_p.", "choice")
    below: Length(0.0, 100.0, lo_open=False) | None = _param(
        None, "Margin below the footprint's lowest point (m); none: d / 2 + 3 d_p.", "choice")
    scale: Number(0.1, 100.0) = _param(
        1.0, "Factor on all four margins (1.5: the convergence check).", "choice")
    rest_speed: Speed(0.0, 10.0) = _param(
        "5 mm/s", "A particle outside the box freezes once its speed has stayed below this for "
        "rest_time.",
        "choice: half the bed's rest criterion (0.01 m/s rms)")
    rest_time: Time(0.0, 10.0, lo_open=False) = _param(
        "30 ms", "How long a particle outside the box must stay below rest_speed before it freezes "
        "(checked at each update of the window).",
        "choice: longer than a bounce of a thrown particle (2 v / g = 20 ms at 0.1 m/s)")
    update_travel: Length(0.0, 10.0) | None = _param(
        None, "Disc travel between two updates of the window (m, rounded to whole force rows); none: "
        "d_p / 4.", "choice: a small fraction of the margins")

    def margins(self, depth: float, particle_diameter: float) -> dict[str, float]:
        """The four margins (m) for working depth d and largest particle diameter d_p, scaled."""
        d, dp = float(depth), float(particle_diameter)
        given = {"ahead": self.ahead, "behind": self.behind, "sides": self.sides, "below": self.below}
        derived = {"ahead": 6.0 * d + 4.0 * dp, "behind": d + 4.0 * dp, "sides": 1.5 * d + 4.0 * dp,
                   "below": 0.5 * d + 3.0 * dp}
        return {k: self.scale * (derived[k] if v is None else float(v)) for k, v in given.items()}


class DiscRunConfig(Model):
    """A disc towed through a bed (DEM spec, scenario 2)."""

    kind: Literal["disc-run"] = "disc-run"
    bed: BedConfig = _section(BedConfig, "The bed, prepared first; leave out when bed_file is given.")
    bed_file: str | None = _param(None, "A saved bed to start from (relative to the config file).",
                                  "choice")
    contact: ContactParams | None = _param(
        None, "Contact parameters for the run; none: the bed's (inline or saved).", "choice")
    disc: Disc = _section(Disc, "The analytic disc (diameter, thickness, bevel).")
    disc_stl: str | None = _param(
        None, "A triangle mesh instead of the analytic disc, in the disc's own frame (centre at the origin, "
        "axle along local z).", "choice")
    disc_stl_units: Literal["m", "mm"] = _param("mm", "Units of the STL coordinates.", "choice: CAD default")
    sweep: Angle(0.0, 90.0, lo_open=True) = _param(26.0, "beta, sweep angle (deg).",
                                                   f"{PAPER}, one of the Table 4 settings")
    tilt: Angle(-20.0, 40.0) = _param(0.0, "alpha_t, tilt angle (deg).", f"{PAPER}, Table 4 setting")
    depth: Length(0.0, None) = _param("67 mm", "d, working depth.", S23)
    speed: Speed(0.0, 50.0) = _param("2 km/h", "V, forward speed.", S23)
    rotation: Rotation = _param({"mode": "prescribed"}, "Disc spin: prescribed rpm or free.",
                                f"{S23}: measured rpm of Table 4")
    start_x: Length(-100.0, 100.0) | None = _param(
        None, "Disc centre's x at t = 0 (m; the bin spans 0..bin_length); none: its footprint just clear "
        "of the entry end.", "choice")
    travel: Length(0.0, 1000.0) | None = _param(
        None, "Distance travelled; none: until the footprint has left the bin (or give duration).",
        "choice")
    duration: Time(0.0, 1e5) | None = _param(None, "Simulated time instead of travel.", "choice")
    log_interval: Time(0.0, 10.0) = _param("1 ms", "Time between force rows of forces.csv.",
                                           "choice: 0.56 mm of travel at 2 km/h")
    snapshot_interval: Time(0.0, 1e4) | None = _param("50 ms", "Time between particle snapshots; none: "
                                                      "no snapshots.", "choice")
    checkpoint_wall_interval: Time(0.0, 1e6) = _param("120 s", "Wall-clock time between checkpoints.",
                                                      "choice")
    steady: SteadyCriteria = _section(SteadyCriteria, "Steady-state window criterion.")
    window: TravellingWindow = _section(TravellingWindow, "The window of computed particles that travels "
                                        "with the disc (mode auto) or none (off).")
    time_step: Time(0.0, 1e-2) | None = _param(
        None, "dt (s); none: f sqrt(m_eq,min / K2,max) from the stiffest pair.", SPEC)
    time_step_factor: Number(0.0, 1.0, lo_open=True) = _param(0.2, "f of the automatic time step.", SPEC)
    threads: Count(1) | None = _param(None, "Worker threads; none: all cores. Results do not depend on it.",
                                      "choice")

    @model_validator(mode="before")
    @classmethod
    def _one_bed(cls, data):
        if isinstance(data, dict) and data.get("bed_file") is not None and "bed" in data:
            raise ValueError("give either bed (an inline bed) or bed_file (a saved bed), not both")
        if isinstance(data, dict) and data.get("disc_stl") is not None and "disc" in data:
            raise ValueError("give either disc (the analytic disc) or disc_stl (a mesh), not both")
        return data

    @field_validator("depth")
    @classmethod
    def _depth_fits(cls, v, info):
        disc = info.data.get("disc")
        if disc is not None and info.data.get("disc_stl") is None and v > disc.radius:
            raise ValueError(f"allowed range 0 m < value <= disc radius {disc.radius:g} m")
        bed = info.data.get("bed")
        if bed is not None and info.data.get("bed_file") is None and v >= bed.bin_depth:
            raise ValueError(f"allowed range 0 m < value < bed.bin_depth = {bed.bin_depth:g} m")
        return v

    @field_validator("rotation")
    @classmethod
    def _resolve_rpm(cls, v, info):
        if isinstance(v, PrescribedRotation) and v.rpm is None:
            sweep, tilt = info.data.get("sweep"), info.data.get("tilt")
            if sweep is None or tilt is None:
                return v
            rpm = table4_rpm(round(math.degrees(sweep), 9), round(math.degrees(tilt), 9))
            if rpm is None:
                raise ValueError(f"no Table 4 rpm for sweep {math.degrees(sweep):g} deg, tilt "
                                 f"{math.degrees(tilt):g} deg: give rotation.rpm or mode = \"free\"")
            return v.model_copy(update={"rpm": rpm})
        if isinstance(v, FreeRotation) and v.axle_inertia is None and info.data.get("disc_stl") is not None:
            raise ValueError("an STL disc needs rotation.axle_inertia")
        return v

    @model_validator(mode="after")
    def _travel_or_duration(self):
        if self.travel is not None and self.duration is not None:
            raise ValueError("give travel or duration, not both")
        return self

    @property
    def contact_params(self) -> ContactParams:
        """``contact`` if given, else the inline bed's. With ``bed_file`` and no ``contact`` the saved
        bed's own parameters apply; they are in the file, and this returns the defaults."""
        if self.contact is not None:
            return self.contact
        return self.bed.contact

    def axle_inertia(self) -> float:
        """I_axle (kg m^2): given, else the analytic disc's in steel (:func:`disc_axle_inertia`)."""
        if isinstance(self.rotation, FreeRotation) and self.rotation.axle_inertia is not None:
            return self.rotation.axle_inertia
        if self.disc_stl is not None:
            raise ConfigError("rotation.axle_inertia", None, "required with an STL disc")
        return disc_axle_inertia(self.disc, self.contact_params.steel.density)


def _bevel_width(disc: Disc) -> float:
    w = disc.thickness / math.tan(disc.bevel)
    if w > disc.radius:
        raise ValueError(f"bevel width {w:g} m exceeds the disc radius {disc.radius:g} m")
    return w


def disc_mass(disc: Disc, density: float) -> float:
    """Mass (kg) of a flat disc with a single-bevel knife edge (its own analytic shape).

    In the (rho, z) half-plane the section is 0 <= z <= t, 0 <= rho <= R(z) = r - w z / t, with the
    bevel width w = t / tan(bevel): m = pi rho_steel t [r^3 - (r - w)^3] / (3 w).
    """
    r, t, w = disc.radius, disc.thickness, _bevel_width(disc)
    if w < 1e-9 * r:
        return math.pi * density * r * r * t
    return math.pi * density * t * (r ** 3 - (r - w) ** 3) / (3.0 * w)


def disc_axle_inertia(disc: Disc, density: float) -> float:
    """I_axle (kg m^2) of the same shape about its axle: pi rho_steel t [r^5 - (r - w)^5] / (10 w)
    (-> pi rho r^4 t / 2, the flat plate, as w -> 0)."""
    r, t, w = disc.radius, disc.thickness, _bevel_width(disc)
    if w < 1e-9 * r:
        return 0.5 * math.pi * density * r ** 4 * t
    return math.pi * density * t * (r ** 5 - (r - w) ** 5) / (10.0 * w)


# ---------------------------------------------------------------- angle of repose


class HeapFit(Model):
    """The heap-angle measure of :mod:`discforce.dem.post.heap_angle` (its defaults)."""

    n_sectors: Count(1) = _param(_heap.DEFAULT_N_SECTORS, "Azimuthal sectors.", "choice, heap_angle")
    r_min_fraction: Number(0.0, 1.0, hi_open=True) = _param(
        _heap.DEFAULT_R_MIN_FRACTION, "Inner fit limit over the tray radius (leaves out the top).",
        "choice, heap_angle")
    r_max_fraction: Number(0.0, 1.0, lo_open=True) = _param(
        _heap.DEFAULT_R_MAX_FRACTION, "Outer fit limit over the tray radius (leaves out the rim).",
        "choice, heap_angle")
    min_points: Count(2) = _param(_heap.DEFAULT_MIN_POINTS, "Fewest profile points per sector.",
                                  "choice, heap_angle")

    @model_validator(mode="after")
    def _order(self):
        if self.r_min_fraction >= self.r_max_fraction:
            raise ValueError("r_min_fraction must be below r_max_fraction")
        return self


class ReposeConfig(Model):
    """The angle-of-repose test (DEM spec, scenario 3; paper section 2.3).

    A steel pipe stands coaxially on the floor of a cylindrical steel tray (the rig's material is not
    given: choice), is filled with soil, and is lifted; the soil forms a heap on the tray. The calibrated
    parameters are ``contact.soil_soil.restitution`` (e) and ``contact.soil_soil.rolling_friction``
    (mu_r), whose one home is the contact pair; ``e`` and ``mu_r`` read them.

    Particle size (choice, 2 mm radius): a single heap of 8 mm spheres on this tray moved by about 2 deg
    between frames and with the fit window (DEM spec), as large as Table 3's whole trend (25.2 to
    31.4 deg, steps of 0.7 to 2.3 deg). The scatter of a slope fitted to a surface rough on the scale
    of the particle size d falls about as (d / L)^1.5 over a flank of length L, so 4 mm spheres (50
    across the tray, 25 across the pipe; the 8 mm taken as a diameter) bring a single heap's scatter
    from surface roughness to about 0.7 deg, and 8 sectors x 4 fills bring the standard error of the
    mean to 0.12 deg (sectors independent) to 0.35 deg (sectors fully correlated within a fill), below
    the steps being calibrated, for about 42,000 particles in the pipe. These are estimates: measure the
    spread (:func:`~discforce.dem.post.heap_angle.repose_summary`) and add fills where it is larger.
    """

    kind: Literal["repose"] = "repose"
    contact: ContactParams = _section(ContactParams, "Materials and pair parameters (e, mu_r calibrated).")
    pipe_diameter: Length(0.0, 10.0) = _param("100 mm", "Pipe inner diameter.", S23)
    pipe_length: Length(0.0, 10.0) = _param("300 mm", "Pipe length.", S23)
    lift_speed: Speed(0.0, 100.0) = _param("500 mm/s", "Pipe lifting speed.", f"{S23}, 'around'")
    lift_height: Length(0.0, 10.0) = _param("300 mm", "How far the pipe is lifted.",
                                            "choice: one pipe length, well clear of the heap")
    tray_diameter: Length(0.0, 10.0) = _param("200 mm", "Tray diameter.", S23)
    tray_height: Length(0.0, 10.0) = _param("22.5 mm", "Tray rim height.", S23)
    psd: Psd = _param({"kind": "mono", "radius": "2 mm"}, "Particle size distribution.",
                      "choice: see the class notes")
    fill_height: Length(0.0, 10.0) | None = _param(None, "Soil height in the pipe; none: the full pipe.",
                                                   S23)
    fill_solid_fraction: Number(0.0, 0.6, lo_open=True) = _param(
        0.3, "Solid fraction of the random insertion into the pipe.", "choice, as BedStages")
    settle_time_max: Time() = _param("1 s", "Longest settling in the pipe before the lift.", "choice")
    heap_time_max: Time() = _param("3 s", "Longest time for the heap to come to rest after the lift starts.",
                                   "choice")
    rest_speed: Speed(0.0, 10.0) = _param("0.005 m/s", "rms particle speed below which the soil is at rest.",
                                          "choice")
    target_angle: Angle(0.0, 90.0, lo_open=True, hi_open=True) = _param(
        29.0, "Measured angle of repose to calibrate to (deg).", f"{S23}, measured")
    seed: Count(0) = _param(1, "Seed of the first fill; fill k uses seed + k.", "choice")
    n_fills: Count(1) = _param(4, "Random fills per parameter set.", "choice: see the class notes")
    fit: HeapFit = _section(HeapFit, "Heap-angle measure.")
    time_step: Time(0.0, 1e-2) | None = _param(
        None, "dt (s); none: f sqrt(m_eq,min / K2,max) from the stiffest pair.", SPEC)
    time_step_factor: Number(0.0, 1.0, lo_open=True) = _param(0.2, "f of the automatic time step.", SPEC)
    threads: Count(1) | None = _param(None, "Worker threads; none: all cores. Results do not depend on it.",
                                      "choice")

    @field_validator("tray_diameter")
    @classmethod
    def _tray_wider_than_pipe(cls, v, info):
        pipe = info.data.get("pipe_diameter")
        if pipe is not None and v <= pipe:
            raise ValueError(f"allowed range value > pipe_diameter = {pipe:g} m")
        return v

    @field_validator("fill_height")
    @classmethod
    def _fill_in_pipe(cls, v, info):
        length = info.data.get("pipe_length")
        if v is not None and length is not None and v > length:
            raise ValueError(f"allowed range 0 m < value <= pipe_length = {length:g} m")
        return v

    @field_validator("psd")
    @classmethod
    def _psd_fits(cls, v, info):
        pipe = info.data.get("pipe_diameter")
        if pipe is not None and 2.0 * max(v.radii) >= pipe:
            raise ValueError(f"largest particle diameter {2 * max(v.radii):g} m does not fit the pipe")
        return v

    @property
    def e(self) -> float:
        return self.contact.soil_soil.restitution

    @property
    def mu_r(self) -> float:
        return self.contact.soil_soil.rolling_friction

    @property
    def tray_radius(self) -> float:
        return 0.5 * self.tray_diameter

    def heap_angle_kwargs(self) -> dict[str, float | int]:
        """Keywords for :func:`discforce.dem.post.heap_angle.heap_angle` on this tray."""
        r = self.tray_radius
        return {"tray_radius": r, "n_sectors": self.fit.n_sectors, "r_min": self.fit.r_min_fraction * r,
                "r_max": self.fit.r_max_fraction * r, "min_points": self.fit.min_points}


# ---------------------------------------------------------------- loading

Scenario = Union[BedConfig, DiscRunConfig, ReposeConfig]
_KINDS: dict[str, type[BaseModel]] = {"bed": BedConfig, "disc-run": DiscRunConfig, "repose": ReposeConfig}
_PATH_KEYS = ("bed_file", "disc_stl")


def scenario_from_dict(data: dict[str, Any], base_dir: str | Path | None = None) -> Scenario:
    """Build the scenario named by ``data["kind"]``; relative file paths are taken from ``base_dir``."""
    if not isinstance(data, dict):
        raise ConfigError("(root)", data, "expected a table of settings")
    from discforce.config.lab import LAB_KINDS  # the laboratory tests (config.lab imports this module)

    kinds = {**_KINDS, **LAB_KINDS}
    kind = data.get("kind")
    if kind not in kinds:
        raise ConfigError("kind", kind, "required: one of " + ", ".join(f'"{k}"' for k in kinds))
    data = dict(data)
    if base_dir is not None:
        for key in _PATH_KEYS:
            value = data.get(key)
            if isinstance(value, str) and not Path(value).is_absolute():
                data[key] = str(Path(base_dir) / value)
    return validate(kinds[kind], data)


def load_scenario(path: str | Path) -> Scenario:
    """Read a scenario TOML file (``kind = "bed" | "disc-run" | "repose"``) and validate it."""
    p = Path(path)
    return scenario_from_dict(load_toml(p), base_dir=p.parent)


def defaults_table(model: type[BaseModel], prefix: str = "") -> list[tuple[str, str]]:
    """(dotted field name, description with its default and source) for a model and its sections."""
    rows: list[tuple[str, str]] = []
    for name, field in model.model_fields.items():
        path = f"{prefix}{name}"
        if field.default_factory is not None and isinstance(field.default_factory, type) and \
                issubclass(field.default_factory, BaseModel):
            rows.extend(defaults_table(field.default_factory, prefix=f"{path}."))
        elif field.description:
            rows.append((path, field.description))
    return rows
