"""The angle-of-repose test in DEM (DEM spec, scenario 3; Khosravani et al. 2023, section 2.3, Table 3).

:func:`run_repose` runs ``cfg.n_fills`` random fills of one parameter set and fits each heap with
:func:`~discforce.dem.post.heap_angle.heap_angle`; :class:`ReposeResult` holds the per-fill angles and their
summary (mean, spread over sectors, spread over fills, standard error).

The rig (frame: z up, tray axis at x = y = 0)
---------------------------------------------
- **Tray**: a solid steel cylinder of the tray's diameter and height, both caps, its top face at
  z = ``tray_height`` (so its foot is z = 0). (choice) It stands on nothing: the soil that overflows
  its rim falls away, as over the edge of a bench, instead of piling up around the 22.5 mm rim (a full
  pipe holds about four times the heap, and that excess would bury the rim on a floor).
- **Catch box**: an open steel box under the tray, its floor :data:`CATCH_DEPTH` below the tray top
  and its walls :data:`CATCH_HALF_WIDTH` from the axis (both scaled with a tray larger than the paper's,
  in proportion to its diameter), so the spilt soil comes to rest inside the
  domain (the engine stops a run when a particle leaves its domain, and it has no way to delete one).
  The spilt soil is excluded from the rest test and from the fit (only particles above the tray top
  and within its radius are the heap).
- **Pipe**: a steel pipe of the pipe's inner diameter and length, wall :data:`PIPE_WALL` thick, standing
  coaxially on the tray top.

The stages of one fill
----------------------
1. **Fill**: the number of particles that fills the pipe to ``fill_height`` (none: its length) at the
   solid fraction :data:`PACKED_SOLID_FRACTION` is placed on a cubic lattice of
   solid fraction ``fill_solid_fraction`` (capped where the lattice spacing would leave less than
   :data:`MIN_GAP` of a diameter between neighbours), inside the pipe's bore and upward from the tray
   top (the upper part of a loose column stands above the pipe and falls into it), each lattice layer
   shifted at random and each particle jittered at random within its cell so that no two overlap.
   Radii of a table PSD are drawn by number from its mass fractions. Fill k uses seed ``seed + k``.
   (choice) 0.5 is the solid fraction measured for a settled column of 6 mm spheres in the 100 mm pipe
   with the Table 2 friction (the wall and the friction keep it below random loose packing, 0.56); it
   left the column 294 mm high in the 300 mm pipe, where 0.6 made it stand 48 mm above the pipe and
   spill over its rim before the lift. The pipe then holds
   about three times the heap's volume, so the tray always overflows.
2. **Settle** under gravity until the rms particle speed is below ``rest_speed`` (after at least the
   free-fall time of the column) or for ``settle_time_max``.
3. **Lift** the pipe at ``lift_speed`` (+z, prescribed) by ``lift_height``, then hold it there.
4. **Heap**: once the lift is done, until the rms speed of the heap particles is below ``rest_speed``,
   or ``heap_time_max`` after the lift started.
5. **Fit**: :func:`~discforce.dem.post.heap_angle.heap_angle` with ``cfg.heap_angle_kwargs()`` on the heap
   particles (above the tray top, below the lifted pipe's bottom rim: any particle still held by the
   pipe is left out and counted).

Cost and the quick preset
-------------------------
The time step is dt = f sqrt(m_eq / K2) with K2 = 5 r_eq Y / e^2 (the soil-steel pair's e, 0.1 by
default, sets the stiffest branch): for equal spheres dt = f r e sqrt(4 pi rho / (15 Y))
(:func:`equal_sphere_time_step`), 0.59 us at the paper-scale defaults (r = 2 mm, Y = 1e7 Pa, e = 0.1).
The pipe holds about 35,000 of those spheres and a fill simulates about 1.4 s (settle 0.3 s, lift
0.6 s, heap at rest about 0.5 s later): 2.4 million steps, about 8e10 particle-steps. Measured on 2
shared cores over whole fills: 2.1 to 3.2 million particle-steps/s with 1,300 spheres, 3.3 to 5.5
million with 4,400 (8 to 11 million while they fall freely), so a paper-scale fill takes 5 to 10 hours
there.

:data:`QUICK` (also ``examples/repose/quick.toml``) keeps the paper's geometry and speeds and takes
r = 6 mm (1,302 particles in the pipe) and Y = 1e5 Pa (a softer spring: dt = 17.7 us, 10 x longer);
it scales both energy densities xi by the same factor as Y, which keeps the cohesion-to-spring ratio
2 pi xi / (5 Y) of the defaults (DEM spec, 'What the yield strength decides'), so that the softer
spring changes the overlaps (up to about 4 % of the radius at the foot of the column), not the
balance of forces. One fill is about 74,000 steps, 27 to 60 s on 2 shared cores. The angles it gives
are those of 6 mm spheres: a calibration to be used at another size must be run at that size. Its
spread is large (a heap is 8 particle diameters from axis to rim): measured over Table 3's six
parameter sets, 4.0 to 5.7 deg over the 8 sectors of one heap, 1.5 to 4.5 deg between 4 fills, a
standard error of 0.7 to 2.3 deg, as large as Table 3's steps (0.2 to 2.3 deg), so single steps are not
resolved; the trend over mu_r is (a fitted slope of 78 deg per unit mu_r against the paper's 74). With
4 mm spheres (4,395 particles, 90 to 190 s a fill) the spread over sectors fell to 3.0 deg. Fills of
the same seed are correlated across parameter sets (the same start), which helps to compare them.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from discforce.config.constants import G
from discforce.config.dem import ReposeConfig, SoilMaterial, SoilSoil, SoilSteel, psd_mean_volume
from discforce.dem.engine import SOIL, STEEL, Shape, World, build_world
from discforce.dem.runner import Runner, RunState, threads_for
from discforce.dem.post.heap_angle import HeapAngle, ReposeSummary, heap_angle, repose_summary

__all__ = [
    "FillResult", "ReposeResult", "Rig", "run_repose", "run_fill", "build_rig", "fill_positions",
    "particles_for_fill", "equal_sphere_time_step", "quick_config", "QUICK",
    "PACKED_SOLID_FRACTION", "MIN_GAP", "PIPE_WALL", "CATCH_DEPTH", "CATCH_HALF_WIDTH",
]

PACKED_SOLID_FRACTION = 0.5  # settled column in the pipe: sets N (choice, measured; module notes)
MIN_GAP = 0.02  # least gap between lattice neighbours, fraction of the largest diameter (choice)
PIPE_WALL = 0.002  # m, pipe wall thickness (choice: not given in the paper)
CATCH_DEPTH = 0.25  # m, catch-box floor below the tray top (choice: the spilt pile stays clear of the tray)
CATCH_HALF_WIDTH = 0.3  # m, catch-box walls from the axis (choice: well outside the falling stream)
CHECK_INTERVAL = 0.01  # s of simulated time between rest checks (choice)
QUICK_Y_FACTOR = 1e-2  # Y and both xi of the quick preset, relative to the defaults

# The quick preset: paper geometry and speeds, 6 mm spheres, Y and xi scaled by QUICK_Y_FACTOR from
# the defaults (1e7 Pa -> 1e5 Pa; 9000 -> 90 and 3700 -> 37 J/m^3), a denser lattice fill (module notes).
QUICK: dict[str, Any] = {
    "kind": "repose",
    "psd": {"kind": "mono", "radius": "6 mm"},
    "contact": {
        "soil": {"yield_strength": round(SoilMaterial().yield_strength * QUICK_Y_FACTOR, 9)},
        "soil_soil": {"cohesion_energy_density": round(SoilSoil().cohesion_energy_density * QUICK_Y_FACTOR, 9)},
        "soil_steel": {"cohesion_energy_density": round(SoilSteel().cohesion_energy_density * QUICK_Y_FACTOR, 9)},
    },
    "fill_solid_fraction": 0.48,
}


def quick_config(**changes: Any) -> ReposeConfig:
    """:data:`QUICK` as a :class:`ReposeConfig`, with top-level ``changes`` (validated)."""
    from discforce.config.dem import scenario_from_dict

    data = {**QUICK, **changes}
    return scenario_from_dict(data)  # type: ignore[return-value]


def equal_sphere_time_step(radius: float, density: float, yield_strength: float, restitution: float,
                           factor: float = 0.2) -> float:
    """dt = f sqrt(m_eq / K2) for two equal spheres (or a sphere on a wall): f r e sqrt(4 pi rho / (15 Y))."""
    return factor * radius * restitution * math.sqrt(4.0 * math.pi * density / (15.0 * yield_strength))


# ---------------------------------------------------------------- results


@dataclass(frozen=True)
class FillResult:
    """One random fill: its heap angle, particle counts, stage times (s of simulated time) and cost."""

    seed: int
    heap: HeapAngle
    particles: int
    heap_particles: int
    held_by_pipe: int
    column_height: float  # m above the tray top after settling
    settle_time: float
    heap_time: float  # from the lift start
    settled: bool  # reached rest_speed before settle_time_max
    heap_at_rest: bool  # reached rest_speed before heap_time_max
    steps: int
    time_step: float
    wall_s: float

    @property
    def angle_deg(self) -> float:
        return self.heap.mean_deg

    @property
    def particle_steps_per_s(self) -> float:
        return self.particles * self.steps / self.wall_s if self.wall_s > 0 else 0.0

    def to_dict(self) -> dict[str, Any]:
        return {"seed": self.seed, "angle_deg": self.heap.mean_deg, "sd_sectors_deg": self.heap.sd_deg,
                "sector_deg": list(self.heap.sector_deg), "particles": self.particles,
                "heap_particles": self.heap_particles, "held_by_pipe": self.held_by_pipe,
                "column_height_m": self.column_height, "settle_time_s": self.settle_time,
                "heap_time_s": self.heap_time, "settled": self.settled, "heap_at_rest": self.heap_at_rest,
                "steps": self.steps, "time_step_s": self.time_step, "wall_s": self.wall_s,
                "particle_steps_per_s": self.particle_steps_per_s}


@dataclass(frozen=True)
class ReposeResult:
    """All fills of one parameter set and their summary (:class:`~discforce.dem.post.heap_angle.ReposeSummary`)."""

    fills: tuple[FillResult, ...]
    summary: ReposeSummary
    e: float
    mu_r: float
    radius: float  # m, largest particle radius
    time_step: float

    @property
    def angle_deg(self) -> float:
        return self.summary.mean_deg

    @property
    def sd_sectors_deg(self) -> float:
        return self.summary.sd_sectors_deg

    @property
    def sd_fills_deg(self) -> float:
        return self.summary.sd_fills_deg

    @property
    def se_deg(self) -> float:
        return self.summary.se_deg

    @property
    def n_fills(self) -> int:
        return self.summary.n_fills

    @property
    def particles(self) -> int:
        return self.fills[0].particles

    @property
    def wall_s(self) -> float:
        return sum(f.wall_s for f in self.fills)

    @property
    def particle_steps_per_s(self) -> float:
        work = sum(f.particles * f.steps for f in self.fills)
        return work / self.wall_s if self.wall_s > 0 else 0.0

    def to_dict(self) -> dict[str, Any]:
        def num(x: float) -> float | None:
            return None if not math.isfinite(x) else x

        return {"angle_deg": self.angle_deg, "sd_sectors_deg": num(self.sd_sectors_deg),
                "sd_fills_deg": num(self.sd_fills_deg), "se_deg": num(self.se_deg), "n_fills": self.n_fills,
                "e": self.e, "mu_r": self.mu_r, "particles": self.particles, "radius_m": self.radius,
                "time_step_s": self.time_step, "wall_s": self.wall_s,
                "particle_steps_per_s": self.particle_steps_per_s,
                "fills": [{k: (num(v) if isinstance(v, float) else v) for k, v in f.to_dict().items()}
                          for f in self.fills]}


# ---------------------------------------------------------------- fill


def particles_for_fill(cfg: ReposeConfig) -> int:
    """Number of particles that fill the pipe's bore to ``fill_height`` at :data:`PACKED_SOLID_FRACTION`."""
    height = cfg.pipe_length if cfg.fill_height is None else cfg.fill_height
    bore = math.pi * (0.5 * cfg.pipe_diameter) ** 2 * height
    return max(1, round(PACKED_SOLID_FRACTION * bore / psd_mean_volume(cfg.psd)))


def _radii(cfg: ReposeConfig, n: int, rng: np.random.Generator) -> np.ndarray:
    radii = np.asarray(cfg.psd.radii, dtype=float)
    if radii.size == 1:
        return np.full(n, radii[0])
    mass = np.asarray(cfg.psd.mass_fractions, dtype=float)
    by_number = mass / radii ** 3
    return rng.choice(radii, size=n, p=by_number / by_number.sum())


def fill_positions(cfg: ReposeConfig, seed: int, base_z: float) -> tuple[np.ndarray, np.ndarray]:
    """Non-overlapping random lattice fill of the pipe's bore from ``base_z`` up (module notes, stage 1).
    Returns (positions (N, 3), radii (N,))."""
    rng = np.random.default_rng(seed)
    n = particles_for_fill(cfg)
    radii = _radii(cfg, n, rng)
    r_max = float(radii.max())
    mean_volume = float(np.mean(4.0 / 3.0 * math.pi * radii ** 3))
    spacing = max((mean_volume / cfg.fill_solid_fraction) ** (1.0 / 3.0), 2.0 * r_max * (1.0 + MIN_GAP))
    jitter = 0.5 * (spacing - 2.0 * r_max)  # each centre stays in a cube of this half-width: no overlap
    bore = 0.5 * cfg.pipe_diameter - r_max - jitter * math.sqrt(2.0) - 1e-4 * cfg.pipe_diameter
    if bore < 0.0:
        raise ValueError("the particles do not fit the pipe's bore")
    k = int(math.floor(bore / spacing)) + 1
    grid = np.arange(-k, k + 1) * spacing
    out: list[np.ndarray] = []
    layer = 0
    while sum(len(p) for p in out) < n:
        shift = rng.uniform(-0.5, 0.5, 2) * spacing
        gx, gy = np.meshgrid(grid + shift[0], grid + shift[1], indexing="ij")
        inside = np.hypot(gx, gy) <= bore
        pts = np.column_stack([gx[inside], gy[inside],
                               np.full(int(inside.sum()), base_z + r_max + jitter + layer * spacing)])
        if len(pts) == 0:
            raise ValueError("the pipe's bore holds no lattice point: particles too large for the pipe")
        out.append(pts)
        layer += 1
    pts = np.concatenate(out)
    pts = pts[:n] if len(pts) == n else np.concatenate([pts[:len(pts) - len(out[-1])],
                                                         _pick(out[-1], n - (len(pts) - len(out[-1])), rng)])
    pts = pts + rng.uniform(-jitter, jitter, pts.shape)
    return pts, radii


def _pick(layer: np.ndarray, m: int, rng: np.random.Generator) -> np.ndarray:
    return layer[np.sort(rng.choice(len(layer), size=m, replace=False))]


# ---------------------------------------------------------------- rig


@dataclass
class Rig:
    """A world with tray (body 0), pipe (body 1) and catch box (body 2), and the fill's particles."""

    world: World
    tray_top: float
    pipe_index: int
    pipe_bottom: float
    radii: np.ndarray
    time_step: float
    column_top: float = field(default=0.0)


def build_rig(cfg: ReposeConfig, seed: int) -> Rig:
    """The world of one fill: bodies, particles, time step (module notes)."""
    tray_top = cfg.tray_height
    pos, radii = fill_positions(cfg, seed, tray_top)
    r_max = float(radii.max())
    top = float(pos[:, 2].max()) + r_max
    pipe_top = tray_top + cfg.pipe_length
    ceiling = max(top, pipe_top) + cfg.lift_height + 0.05
    scale = max(1.0, cfg.tray_diameter / 0.2)  # the paper's tray is 200 mm: a larger rig, a larger box
    catch_half, catch_depth = CATCH_HALF_WIDTH * scale, CATCH_DEPTH * scale
    half = catch_half + 0.05
    world = build_world(cfg.contact, (-half, -half, tray_top - catch_depth - 0.05), (half, half, ceiling),
                        threads=threads_for(cfg.threads))
    fixed = {"kind": "fixed"}
    ident = (1.0, 0.0, 0.0, 0.0)
    tray = Shape.solid_cylinder(cfg.tray_radius, cfg.tray_height, True, True)
    world.add_body(tray, (0.0, 0.0, tray_top - 0.5 * cfg.tray_height), ident, STEEL, fixed)
    pipe = Shape.pipe(0.5 * cfg.pipe_diameter, cfg.pipe_length, PIPE_WALL)
    pipe_index = world.add_body(pipe, (0.0, 0.0, tray_top + 0.5 * cfg.pipe_length), ident, STEEL, fixed)
    catch_h = 0.5 * (catch_depth - cfg.tray_height - 0.02)  # walls stop 20 mm below the tray's foot
    catch = Shape.container((catch_half, catch_half, catch_h), True)
    world.add_body(catch, (0.0, 0.0, tray_top - catch_depth + catch_h), ident, STEEL, fixed)
    world.add_particles(np.ascontiguousarray(pos), np.ascontiguousarray(radii),
                        np.full(len(radii), SOIL, dtype=np.uint16))
    if cfg.time_step is not None:
        world.set_time_step(cfg.time_step)
    else:
        world.set_time_step(cfg.time_step_factor * world.stability_limit())
    return Rig(world=world, tray_top=tray_top, pipe_index=pipe_index, pipe_bottom=tray_top, radii=radii,
               time_step=world.time_step(), column_top=top)


def _rms(v: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum(v * v, axis=1)))) if len(v) else 0.0


def _heap_mask(pos: np.ndarray, rig: Rig, cfg: ReposeConfig, pipe_bottom: float) -> np.ndarray:
    rho = np.hypot(pos[:, 0], pos[:, 1])
    return (pos[:, 2] > rig.tray_top) & (rho <= cfg.tray_radius) & (pos[:, 2] < pipe_bottom)




def run_fill(cfg: ReposeConfig, seed: int, show: bool = False, label: str = "fill") -> FillResult:
    """One random fill through the stages of the module notes, stepped by the one runner
    (:class:`~discforce.dem.runner.Runner`, no run folder: a fill takes minutes and is repeated whole)."""
    t_wall = time.perf_counter()
    rig = build_rig(cfg, seed)
    w, dt = rig.world, rig.time_step
    check = max(1, round(CHECK_INTERVAL / dt))
    runner = Runner(w, None, RunState(stage="settle", step0=int(w.step_count)), show=show)

    # settle: at least the free-fall time of the column's top onto a packed column
    fall = math.sqrt(2.0 * max(rig.column_top - rig.tray_top, 0.0) * (1.0 - cfg.fill_solid_fraction /
                                                                       PACKED_SOLID_FRACTION) / G)

    def settle_check(done: int):
        return done * dt >= fall and _rms(w.velocities()) < cfg.rest_speed, None

    runner.run_stage(max(1, round(cfg.settle_time_max / dt)), check, settle_check, f"{label} settle")
    settle_n = runner.state.done
    settled = settle_n * dt >= fall and _rms(w.velocities()) < cfg.rest_speed
    column = float(np.max(w.positions()[:, 2] + w.radii())) - rig.tray_top

    # lift the pipe, then let the heap come to rest
    w.set_body_motion(rig.pipe_index, {"kind": "prescribed", "velocity": [0.0, 0.0, cfg.lift_speed],
                                       "axle": [0.0, 0.0, 1.0], "spin": 0.0})
    n_lift = max(1, round(cfg.lift_height / cfg.lift_speed / dt))
    n_heap = max(n_lift, round(cfg.heap_time_max / dt))
    pipe_bottom = rig.pipe_bottom + n_lift * dt * cfg.lift_speed
    runner.next_stage("lift")
    runner.run_stage(n_lift, check, lambda done: (False, None), f"{label} lift")
    w.set_body_motion(rig.pipe_index, {"kind": "fixed"})

    def heap_at_rest() -> bool:
        mask = _heap_mask(w.positions(), rig, cfg, pipe_bottom)
        return bool(mask.any() and _rms(w.velocities()[mask]) < cfg.rest_speed)

    # the rest check of the old single loop ran at the lift's last step too
    at_rest = heap_at_rest()
    if not at_rest and n_heap > n_lift:
        runner.next_stage("heap")
        runner.run_stage(n_heap - n_lift, check, lambda done: (heap_at_rest(), None), f"{label} heap")
        at_rest = heap_at_rest()
    heap_time = (runner.steps - settle_n) * dt

    pos = w.positions()
    radii = w.radii()
    mask = _heap_mask(pos, rig, cfg, pipe_bottom)
    held = int(np.count_nonzero(pos[:, 2] >= pipe_bottom))
    heap = heap_angle(pos[mask], radii[mask], **cfg.heap_angle_kwargs())
    return FillResult(seed=seed, heap=heap, particles=w.n_particles, heap_particles=int(mask.sum()),
                      held_by_pipe=held, column_height=column, settle_time=settle_n * dt, heap_time=heap_time,
                      settled=settled, heap_at_rest=at_rest, steps=runner.steps, time_step=dt,
                      wall_s=time.perf_counter() - t_wall)


def run_repose(cfg: ReposeConfig, show: bool = True, on_fill: Callable[[FillResult], None] | None = None
               ) -> ReposeResult:
    """Run ``cfg.n_fills`` random fills (seeds ``cfg.seed + k``) and summarise their heap angles.

    ``show``: progress per fill on stderr. ``on_fill`` is called with each finished fill.
    """
    fills: list[FillResult] = []
    for k in range(cfg.n_fills):
        fill = run_fill(cfg, cfg.seed + k, show=show, label=f"fill {k + 1}/{cfg.n_fills}")
        fills.append(fill)
        if on_fill:
            on_fill(fill)
    return ReposeResult(fills=tuple(fills), summary=repose_summary([f.heap for f in fills]), e=cfg.e,
                        mu_r=cfg.mu_r, radius=float(max(cfg.psd.radii)), time_step=fills[0].time_step)
