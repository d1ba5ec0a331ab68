"""The soil bin bed: fill, settle, compact, hold, release, relax, measure and save (DEM spec, scenario 1).

The bin spans 0 <= x <= L (travel), 0 <= y <= W, floor z = -D; the prepared surface is meant to be
z = 0 (:class:`~discforce.config.dem.BedConfig`). One bed serves many disc runs: it is saved as the
engine's checkpoint (``bed.bin``) and a small ``bed.json`` (the bed's config, the bin layout that
rebuilds its bodies, and the report), and :meth:`Bed.world` loads it.

Stages (times, speeds: :class:`~discforce.config.dem.BedStages`)
-------------------------------------------------------------------
* **Fill.** Radii are drawn from the PSD (:func:`sample_radii`, a seeded :class:`numpy.random.Generator`)
  until their mass reaches ``bulk_density x bin volume``, the mass that fills the bin to z = 0 at the
  target. They are inserted at random without overlap into a box over the bin as high as makes the
  fill solid fraction ``fill_solid_fraction`` (:func:`random_positions`). (A lattice with jitter was
  tried first: its particles fall as vertical stacks that the rolling friction holds up, a loose
  columnar packing that then needs overlaps of half a radius to compact.)
* **Settle** under gravity until at rest: the rms particle speed is below ``rest_speed`` (checked at
  every decision boundary, :data:`DECISION_INTERVAL` of simulated time apart), no sooner than the
  free-fall time of the fill height, sqrt(2 H_fill / g); at most ``settle_time_max``.
* **Compact.** A wide steel plate (a solid box overhanging the bin walls; bodies do not collide, so the
  overhang seals the bin) is put just above the highest particle and driven down at ``compact_speed``
  (prescribed, displacement controlled, so any solid fraction is reached whatever the stiffness: the
  overlap it takes is what Y decides). **Criterion:** the plate stops at the first decision boundary
  where the bulk density of the particles below the plate, their mass over the bin area times the
  height from the floor to their surface (:func:`surface_height`), reaches the target. Between two
  boundaries the plate moves ``compact_speed x DECISION_INTERVAL`` (0.1 mm at the defaults), the
  overshoot's bound.
  The plate is steel in every parameter but the adhesion, which is zero (choice): released with the
  soil's tops pressed into it by a plastic overlap of up to half a radius, an adhesive plate lifts the
  top layer with it (3.7 kJ/m^3 over that contact area pulls ten times a 10 mm particle's weight), and
  the surface rose 2.4 mm (2.4 % of a 0.1 m bed) in a trial.
* **Hold** the plate for ``compact_hold_time``, then **release**: lift it at ``release_speed`` until its
  face is one largest radius above the highest particle, and park it well above the bin.
* **Relax** until at rest (as in Settle, no sooner than :data:`MIN_RELAX_TIME`), at most
  ``relax_time_max``.
* **Cycles.** Released, the bed springs back: in a trial (10 mm spheres, Y = 1e6 Pa) the surface rose
  by 2 % of the bed's depth, the elastic energy of contacts pressed to overlaps of 0.46 r_eq on average,
  which is what compacting the settled solid fraction of about 0.41 (friction 0.7 and rolling friction
  0.28 hold a loose packing up) to 0.715 takes. So when the relaxed bed's bulk density is more than
  :data:`DENSITY_TOLERANCE` below the target, the plate compacts again (compact, hold, release, relax)
  with its aim raised by the shortfall, at most :data:`MAX_CYCLES` times; the report lists the density
  after each release.
* **Level.** The plate's face is the level: since the particle mass is that of the target density over
  the bin's volume, the criterion above stops the plate with the surface at z = 0 up to the overshoot,
  flattened by the plate. The engine has no particle removal, so nothing is cut off afterwards; the
  report gives the measured surface height and roughness, and the disc runs take their depth from the
  measured height, not from z = 0.

Measures (:func:`bed_report`)
-----------------------------
* **Surface height** h_s: the central region of the bin (:func:`central_region`: a band of one largest
  diameter along each wall left out, at most a quarter of the bin) is cut into square columns of one
  largest diameter; the top of a column is the largest z + r of its particles; h_s is the median of
  the column tops, the roughness their standard deviation.
* **Bulk density** rho_b = (particle mass) / (L W (h_s + D)), the bin's area times the height from the
  floor to the surface. Taking the tops of the highest particles as the surface counts the loose
  top layer in the volume, so rho_b errs low, never high.
* **Coordination number** Z = 2 N_c / N, N_c the particle-particle contacts of the last step (any with
  overlap; ``coordination_loaded`` counts those with a positive spring force only); walls are not counted
  (``coordination_with_walls`` adds them).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from discforce.config.dem import BedConfig
from discforce.dem.engine import GRAVITY, SOIL, STEEL, Shape, World, materials_and_pairs, rms_speed
from discforce.dem.runner import RunFolder, RunState, Runner, threads_for
from discforce.errors import ConfigError, DiscforceError
from discforce.config.schema import G, validate

__all__ = [
    "Bed", "BedLayout", "BedError", "sample_radii", "random_positions", "surface_tops", "surface_height",
    "central_region", "bed_density", "bed_report", "bed_world", "new_bed_world", "continue_bed", "finish_bed",
    "prepare_bed", "save_bed", "start_bed", "resume_bed", "BED_STAGES", "BIN", "PLATE", "PLATE_MATERIAL",
    "DECISION_INTERVAL", "MIN_RELAX_TIME", "DENSITY_TOLERANCE", "MAX_CYCLES",
]

BIN, PLATE = 0, 1  # body indices in every bed world (a disc run adds the disc as body 2)
PLATE_MATERIAL = 2  # steel without adhesion to the soil, for the compaction plate only (module notes)
BED_STAGES = ("settle", "compact", "hold", "release", "relax", "tile")
TILE_REPORT_KEYS = ("particles", "bulk_density_kg_m3", "coordination_number", "surface_height_m",
                    "surface_roughness_m")
DECISION_INTERVAL = 1e-3  # s of simulated time between stage decisions (choice: 0.1 mm of plate travel)
MIN_RELAX_TIME = 0.02  # s, shortest relaxation after the release (choice: twenty decision boundaries)
DENSITY_TOLERANCE = 0.003  # a bed this far below the target after relaxing is compacted again (choice)
MAX_CYCLES = 4  # compaction cycles at most (choice)
FILL_GAP = 0.02  # gap between a particle and its lattice cell's faces, fraction of the largest radius
BED_FORMAT = 1


class BedError(DiscforceError):
    """A bed could not be prepared as asked (the message says which stage and why)."""


# ---------------------------------------------------------------- fill


def _volumes(r: np.ndarray) -> np.ndarray:
    return 4.0 / 3.0 * math.pi * r ** 3


def sample_radii(psd, mass: float, density: float, rng: np.random.Generator) -> np.ndarray:
    """Radii (m) drawn from the PSD until their total mass is closest to ``mass`` (kg).

    Classes are drawn by number, p_i proportional to f_i / V_i for mass fractions f_i, so that the drawn
    mass fractions tend to f_i. One class: round(mass / m) equal particles (no random numbers used).
    """
    radii = np.asarray(psd.radii, dtype=float)
    vols = _volumes(radii)
    if radii.size == 1:
        n = max(1, int(round(mass / (density * vols[0]))))
        return np.full(n, radii[0])
    p = np.asarray(psd.mass_fractions, dtype=float) / vols
    p /= p.sum()
    mean_mass = density * float(p @ vols)
    draws = rng.choice(radii.size, size=int(1.1 * mass / mean_mass) + 16, p=p)
    while density * float(vols[draws].sum()) < mass:
        draws = np.concatenate([draws, rng.choice(radii.size, size=draws.size // 4 + 16, p=p)])
    cum = np.cumsum(density * vols[draws])
    k = int(np.searchsorted(cum, mass))  # cum[k] >= mass
    if k > 0 and mass - cum[k - 1] < cum[k] - mass:
        k -= 1
    return radii[draws[:k + 1]]


def random_positions(radii: np.ndarray, length: float, width: float, floor_z: float, solid_fraction: float,
                     rng: np.random.Generator, max_tries: int = 1000, *,
                     periodic: bool = False, cylinder_radius: float | None = None) -> tuple[np.ndarray, float]:
    """Centres of a random, non-overlapping fill of the box [0, L] x [0, W] above ``floor_z``, and its top.

    Random sequential insertion, largest particles first: the fill box is as high as makes the solid
    fraction ``solid_fraction`` (at most 0.6; random sequential insertion of equal spheres jams near
    0.38, so 0.3, the default, inserts quickly), each particle is tried at uniform random positions
    (kept a gap of :data:`FILL_GAP` largest radii off the walls and the other particles) until one is
    free. A cell grid of at least one largest diameter finds the neighbours. Should a particle find no
    place in ``max_tries`` tries, the box grows by one layer of particles and the insertion goes on.
    ``periodic``: x and y are periodic (a bed tile): no walls there, centres anywhere in [0, L) x [0, W),
    and gaps measured to the nearest image.

    With ``cylinder_radius`` R the fill is a cylinder of radius R about the z axis instead of the box (a
    laboratory cell; ``length`` and ``width`` are not used): a try's centre lies at the radius
    R_b sqrt(u) and the angle 2 pi u' (uniform over the disc of R_b = R - r - gap).
    """
    r = np.asarray(radii, dtype=float)
    n = r.size
    r_max = float(r.max())
    gap = FILL_GAP * r_max
    volume = float(_volumes(r).sum())
    if cylinder_radius is None:
        height = max(volume / (solid_fraction * length * width), 2.0 * r_max + 2.0 * gap)
        if length <= 2.0 * (r_max + gap) or width <= 2.0 * (r_max + gap):
            raise ConfigError("bed.psd", r_max, "the largest particle does not fit the bin")
    else:
        if cylinder_radius - r_max - gap <= 0.0:
            raise ConfigError("psd", r_max, "the largest particle does not fit the cell")
        height = max(volume / (solid_fraction * math.pi * cylinder_radius ** 2), 2.0 * r_max + 2.0 * gap)
    if periodic and cylinder_radius is not None:
        raise ValueError("a periodic fill is a box, not a cylinder")
    cell = 2.0 * r_max + gap
    # along a periodic axis the cells divide the period exactly (each at least `cell` wide)
    ncx, ncy = max(1, int(length // cell)), max(1, int(width // cell))
    cx, cy = (length / ncx, width / ncy) if periodic else (cell, cell)
    period = np.array([length, width, 0.0])
    grid: dict[tuple[int, int, int], list[int]] = {}
    pos = np.empty((n, 3))
    order = np.argsort(-r, kind="stable")

    def neighbour_cells(key):
        if not periodic:
            return [(key[0] + dx, key[1] + dy, key[2] + dz)
                    for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dz in (-1, 0, 1)]
        return list(dict.fromkeys(((key[0] + dx) % ncx, (key[1] + dy) % ncy, key[2] + dz)
                                  for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dz in (-1, 0, 1)))

    for i in order:
        ri = float(r[i])
        side = 0.0 if periodic else ri + gap
        lo = np.array([side, side, floor_z + ri + gap])
        placed = False
        while not placed:
            if cylinder_radius is None:
                hi = np.array([length - side, width - side, floor_z + height - ri - gap])
                cand = lo + rng.random((max_tries, 3)) * np.maximum(hi - lo, 0.0)
                if periodic:
                    cand[:, :2] %= period[:2]
            else:
                u = rng.random((max_tries, 3))
                rho, th = (cylinder_radius - ri - gap) * np.sqrt(u[:, 0]), 2.0 * math.pi * u[:, 1]
                z = floor_z + ri + gap + u[:, 2] * max(height - 2.0 * (ri + gap), 0.0)
                cand = np.column_stack([rho * np.cos(th), rho * np.sin(th), z])
            for c in cand:
                key = (min(int(c[0] // cx), ncx - 1) if periodic else int(c[0] // cx),
                       min(int(c[1] // cy), ncy - 1) if periodic else int(c[1] // cy), int(c[2] // cell))
                ok = True
                for nb in neighbour_cells(key):
                    for j in grid.get(nb, ()):
                        d = c - pos[j]
                        if periodic:
                            d[:2] -= period[:2] * np.round(d[:2] / period[:2])
                        lim = ri + r[j] + gap
                        if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < lim * lim:
                            ok = False
                            break
                    if not ok:
                        break
                if ok:
                    pos[i] = c
                    grid.setdefault(key, []).append(int(i))
                    placed = True
                    break
            if not placed:
                height += 2.0 * r_max
    return pos, floor_z + height


# ---------------------------------------------------------------- layout


@dataclass(frozen=True)
class BedLayout:
    """The bin's bodies and the domain, from which a bed's world is rebuilt (all in m).

    The container's walls reach ``wall_top``; the plate is a solid box of half extents ``plate_half``,
    parked with its centre at ``park_z``; particles outside the domain box stop the run.
    """

    length: float
    width: float
    depth: float
    wall_top: float
    plate_half: tuple[float, float, float]
    park_z: float
    domain_min: tuple[float, float, float]
    domain_max: tuple[float, float, float]
    fill_top: float
    r_max: float
    periodic: bool = False  # periodic along x and y (a tiled bed, or its tile): a floor, no side walls

    @classmethod
    def for_bed(cls, cfg: BedConfig, fill_top: float, r_max: float) -> "BedLayout":
        """The layout of what is prepared: the whole bin, or with a ``tile`` the periodic tile."""
        (L, W), D = cfg.prepared_footprint, cfg.bin_depth
        periodic = cfg.tile is not None
        wall_top = max(fill_top + 2.0 * r_max, D)  # walls at least a bin depth above the surface (throw)
        over = max(4.0 * r_max, 0.05)
        plate_half = (0.5 * L + over, 0.5 * W + over, max(2.0 * r_max, 0.01))
        park_z = wall_top + 4.0 * r_max + plate_half[2]
        pad = max(0.25, 4.0 * r_max)
        # along a periodic axis the domain is the period itself
        lo_xy, hi_xy = (0.0, (L, W)) if periodic else (-pad, (L + pad, W + pad))
        return cls(L, W, D, wall_top, plate_half, park_z, (lo_xy, lo_xy, -D - pad),
                   (hi_xy[0], hi_xy[1], park_z + plate_half[2] + 1.0), fill_top, r_max, periodic)

    def tiled(self, nx: int, ny: int) -> "BedLayout":
        """The layout of ``nx`` x ``ny`` copies of this periodic tile (the bodies stay the tile's: the floor
        is a plane, the parked plate is not used again)."""
        if not self.periodic:
            raise ValueError("only a periodic layout can be tiled")
        L, W = nx * self.length, ny * self.width
        return replace(self, length=L, width=W, domain_max=(L, W, self.domain_max[2]))

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "BedLayout":
        d = dict(d)
        for key in ("plate_half", "domain_min", "domain_max"):
            d[key] = tuple(float(v) for v in d[key])
        return cls(**d)

    @property
    def area(self) -> float:
        return self.length * self.width

    def container(self) -> tuple[Shape, tuple[float, float, float]]:
        """Body 0: the bin (floor and walls), or for a periodic layout the floor plane alone."""
        if self.periodic:
            return Shape.plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0)), (0.5 * self.length, 0.5 * self.width, -self.depth)
        h = 0.5 * (self.wall_top + self.depth)
        return (Shape.container((0.5 * self.length, 0.5 * self.width, h), True),
                (0.5 * self.length, 0.5 * self.width, -self.depth + h))

    def plate(self) -> Shape:
        return Shape.solid_box(self.plate_half)

    def park_position(self) -> tuple[float, float, float]:
        return (0.5 * self.length, 0.5 * self.width, self.park_z)

    def shapes(self) -> list[Shape]:
        """The bed's bodies' shapes in body order (bin, plate)."""
        return [self.container()[0], self.plate()]

    def bin_surface(self) -> tuple[np.ndarray, np.ndarray]:
        """Triangles of the bin's floor and walls (for ParaView)."""
        L, W, z0, z1 = self.length, self.width, -self.depth, self.wall_top
        v = np.array([[0, 0, z0], [L, 0, z0], [L, W, z0], [0, W, z0], [0, 0, z1], [L, 0, z1], [L, W, z1],
                      [0, W, z1]], dtype=float)
        quads = [(0, 1, 2, 3)] if self.periodic else [(0, 1, 2, 3), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6),
                                                       (3, 0, 4, 7)]
        tri = np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))], dtype=np.int64)
        return v, tri


# ---------------------------------------------------------------- measures


def central_region(layout: BedLayout) -> tuple[tuple[float, float], tuple[float, float]]:
    """(x range, y range) of the bin without a band of one largest diameter along the walls (a periodic
    layout has no walls: all of it)."""
    if layout.periodic:
        return (0.0, layout.length), (0.0, layout.width)
    mx = min(2.0 * layout.r_max, 0.25 * layout.length)
    my = min(2.0 * layout.r_max, 0.25 * layout.width)
    return (mx, layout.length - mx), (my, layout.width - my)


def surface_tops(positions: np.ndarray, radii: np.ndarray, x_range: tuple[float, float],
                 y_range: tuple[float, float], cell: float) -> np.ndarray:
    """Column tops: the largest z + r of the particles in each square column of side ~``cell`` over the
    region (``-inf`` where a column is empty); shape (nx, ny)."""
    (x0, x1), (y0, y1) = x_range, y_range
    nx, ny = max(1, int((x1 - x0) // cell)), max(1, int((y1 - y0) // cell))
    p = np.asarray(positions, dtype=float)
    top = p[:, 2] + np.asarray(radii, dtype=float)
    ix = np.floor((p[:, 0] - x0) / (x1 - x0) * nx).astype(np.int64)
    iy = np.floor((p[:, 1] - y0) / (y1 - y0) * ny).astype(np.int64)
    ok = (ix >= 0) & (ix < nx) & (iy >= 0) & (iy < ny)
    grid = np.full((nx, ny), -np.inf)
    np.maximum.at(grid, (ix[ok], iy[ok]), top[ok])
    return grid


def surface_height(positions: np.ndarray, radii: np.ndarray, layout: BedLayout) -> tuple[float, float, int]:
    """(h_s, roughness, columns): the median and standard deviation of the column tops over the central
    region (module notes), and the number of non-empty columns."""
    xr, yr = central_region(layout)
    tops = surface_tops(positions, radii, xr, yr, 2.0 * layout.r_max)
    tops = tops[np.isfinite(tops)]
    if tops.size == 0:
        return -layout.depth, 0.0, 0
    return float(np.median(tops)), float(tops.std()), int(tops.size)


def _masses(radii: np.ndarray, density: float) -> np.ndarray:
    return density * _volumes(np.asarray(radii, dtype=float))


def bed_report(world: World, cfg: BedConfig, layout: BedLayout) -> dict[str, Any]:
    """Bulk density, surface height and roughness, coordination number and overlaps of a bed (module notes)."""
    pos, r = world.positions(), world.radii()
    mass = float(_masses(r, cfg.contact.soil.density).sum())
    h, rough, cols = surface_height(pos, r, layout)
    rho = mass / (layout.area * (h + layout.depth))
    c = world.contacts()
    pp = c["body"] < 0
    n = max(len(r), 1)
    by_id = dict(zip(world.ids().tolist(), r.tolist()))
    a_r = np.array([by_id[int(i)] for i in c["a"][pp]]) if pp.any() else np.zeros(0)
    b_r = np.array([by_id[int(i)] for i in c["b"][pp]]) if pp.any() else np.zeros(0)
    r_eq = a_r * b_r / (a_r + b_r) if pp.any() else np.zeros(0)
    ratio = c["overlap"][pp] / r_eq if pp.any() else np.zeros(0)
    return {
        "particles": int(len(r)),
        "mass_kg": mass,
        "surface_height_m": h,
        "surface_roughness_m": rough,
        "surface_columns": cols,
        "bulk_density_kg_m3": rho,
        "target_bulk_density_kg_m3": float(cfg.bulk_density),
        "relative_error": rho / cfg.bulk_density - 1.0,
        "solid_fraction": rho / cfg.contact.soil.density,
        "coordination_number": 2.0 * int(pp.sum()) / n,
        "coordination_loaded": 2.0 * int((pp & (c["fn_s"] > 0.0)).sum()) / n,
        "coordination_with_walls": (2.0 * int(pp.sum()) + int((~pp).sum())) / n,
        "mean_overlap_ratio": float(ratio.mean()) if ratio.size else 0.0,
        "max_overlap_ratio": float(ratio.max()) if ratio.size else 0.0,
        "rms_speed_m_s": rms_speed(world),
        "time_s": float(world.time),
        "steps": int(world.step_count),
        "time_step_s": float(world.time_step()),
    }


# ---------------------------------------------------------------- world and stages


def _set_time_step(world: World, time_step: float | None, factor: float) -> float:
    dt = float(time_step) if time_step is not None else factor * world.stability_limit()
    world.set_time_step(dt)
    return dt


def bed_world(cfg: BedConfig, layout: BedLayout) -> World:
    """An empty world with the materials soil (0), steel (1) and the plate's steel (2), gravity -z."""
    mats, pairs = materials_and_pairs(cfg.contact)
    soil_steel = next(p for a, b, p in pairs if (a, b) == (SOIL, STEEL))
    steel_steel = next(p for a, b, p in pairs if (a, b) == (STEEL, STEEL))
    mats.append(dict(mats[STEEL]))
    pairs += [(SOIL, PLATE_MATERIAL, {**soil_steel, "cohesion": 0.0}), (STEEL, PLATE_MATERIAL, steel_steel),
              (PLATE_MATERIAL, PLATE_MATERIAL, steel_steel)]
    w = World(mats, pairs, GRAVITY, tuple(map(float, layout.domain_min)), tuple(map(float, layout.domain_max)))
    w.set_threads(threads_for(cfg.threads))
    return w


def new_bed_world(cfg: BedConfig) -> tuple[World, BedLayout, RunState]:
    """A world with the bin, the parked plate and the fill (stage Fill), and the state to settle it."""
    rng = np.random.default_rng(cfg.seed)
    nx, ny = cfg.copies
    (L, W), periodic = cfg.prepared_footprint, cfg.tile is not None
    radii = sample_radii(cfg.psd, cfg.particle_mass / (nx * ny), cfg.contact.soil.density, rng)
    pos, top = random_positions(radii, L, W, -cfg.bin_depth, cfg.stages.fill_solid_fraction, rng,
                                periodic=periodic)
    layout = BedLayout.for_bed(cfg, top, float(radii.max()))
    world = bed_world(cfg, layout)
    if periodic:
        world.set_periodic(True, True)
    shape, where = layout.container()
    world.add_body(shape, where, (1.0, 0.0, 0.0, 0.0), STEEL, {"kind": "fixed"})
    world.add_body(layout.plate(), layout.park_position(), (1.0, 0.0, 0.0, 0.0), PLATE_MATERIAL,
                   {"kind": "fixed"})
    world.add_particles(pos, radii, np.full(radii.size, SOIL, dtype=np.uint16))
    dt = _set_time_step(world, cfg.time_step, cfg.time_step_factor)
    state = RunState(stage="settle", step0=int(world.step_count),
                     data={"layout": layout.as_dict(), "time_step_s": dt, "bed_t0": float(world.time)})
    return world, layout, state


def _steps(t: float, dt: float) -> int:
    return max(1, int(math.ceil(t / dt - 1e-9)))


def _plate_bottom(world: World, layout: BedLayout) -> float:
    return world.body_pose(PLATE)[0][2] - layout.plate_half[2]


def _top(world: World) -> float:
    return float(np.max(world.positions()[:, 2] + world.radii()))


def _start_compaction(w: World, layout: BedLayout, cfg: BedConfig, dt: float) -> int:
    """Put the plate one largest radius above the highest particle, moving down; its stage's step bound."""
    bottom = _top(w) + layout.r_max
    w.set_body_pose(PLATE, (0.5 * layout.length, 0.5 * layout.width, bottom + layout.plate_half[2]),
                    (1.0, 0.0, 0.0, 0.0))
    w.set_body_motion(PLATE, {"kind": "prescribed", "velocity": (0.0, 0.0, -cfg.stages.compact_speed)})
    return _steps((bottom + layout.depth) / cfg.stages.compact_speed, dt)


def bed_density(world: World, cfg: BedConfig, layout: BedLayout) -> float:
    """rho_b of the module notes: particle mass over the bin area times the floor-to-surface height."""
    r = world.radii()
    h, _, _ = surface_height(world.positions(), r, layout)
    return float(_masses(r, cfg.contact.soil.density).sum() / (layout.area * (h + layout.depth)))


def _at_rest(world: World, cfg: BedConfig) -> bool:
    return rms_speed(world) < cfg.stages.rest_speed


def continue_bed(runner: Runner, cfg: BedConfig, layout: BedLayout) -> BedLayout:
    """Run (or continue, after a resume) the bed stages until the state's stage is ``bed-done``; the
    bed's layout (a tiled bed's differs from its tile's)."""
    w = runner.world
    dt = float(runner.state.data["time_step_s"])
    chunk = _steps(DECISION_INTERVAL, dt)
    st = cfg.stages
    density = cfg.contact.soil.density

    while runner.state.stage in BED_STAGES:
        stage = runner.state.stage
        n_max = int(runner.state.data.get("n_max", 0))  # fixed when the stage began (exact resume)
        if stage == "settle":
            t_min = math.sqrt(2.0 * (layout.fill_top + layout.depth) / G)
            n_max = _steps(max(st.settle_time_max, DECISION_INTERVAL), dt)

            def on(done):
                return (done * dt >= t_min and _at_rest(w, cfg)), None

            runner.run_stage(n_max, chunk, on, "settle")
            runner.next_stage("compact", t_settle_s=runner.state.done * dt, cycle=1,
                              aim_kg_m3=float(cfg.bulk_density), after_release_kg_m3=[],
                              n_max=_start_compaction(w, layout, cfg, dt))
        elif stage == "compact":
            aim = float(runner.state.data["aim_kg_m3"])

            def on(done):
                pos, r = w.positions(), w.radii()
                bottom = _plate_bottom(w, layout)
                below = pos[:, 2] < bottom
                m = _masses(r[below], density).sum()
                h, _, _ = surface_height(pos[below], r[below], layout)
                rho = m / (layout.area * (h + layout.depth))
                if rho >= aim:
                    f = w.body_force(PLATE)
                    return True, {"compact_density_kg_m3": float(rho), "compact_plate_z_m": float(bottom),
                                  "compact_pressure_Pa": float(f[2] / layout.area),
                                  "compact_surface_m": float(h)}
                if bottom < -layout.depth + 2.0 * layout.r_max:
                    raise BedError(f"compaction: the plate reached the floor (z = {bottom:.4g} m) at bulk "
                                   f"density {rho:.5g} kg/m^3, below the target {cfg.bulk_density:.5g}")
                return False, None

            runner.run_stage(n_max, chunk, on, "compact")
            if "compact_density_kg_m3" not in runner.state.data:
                raise BedError("compaction ended without reaching the target bulk density")
            w.set_body_motion(PLATE, {"kind": "fixed"})
            runner.next_stage("hold", t_compact_s=runner.state.done * dt,
                              n_max=_steps(st.compact_hold_time, dt) if st.compact_hold_time > 0.0 else 0)
        elif stage == "hold":
            runner.run_stage(n_max, chunk, lambda done: (False, None), "hold")
            w.set_body_motion(PLATE, {"kind": "prescribed", "velocity": (0.0, 0.0, st.release_speed)})
            lift = layout.park_z - layout.plate_half[2] - _plate_bottom(w, layout)
            runner.next_stage("release", n_max=_steps(max(lift, 0.0) / st.release_speed, dt))
        elif stage == "release":
            def on(done):
                return _plate_bottom(w, layout) > _top(w) + layout.r_max, None

            runner.run_stage(n_max, chunk, on, "release")
            w.set_body_motion(PLATE, {"kind": "fixed"})
            w.set_body_pose(PLATE, layout.park_position(), (1.0, 0.0, 0.0, 0.0))
            runner.next_stage("relax", t_release_s=runner.state.done * dt,
                              n_max=_steps(max(st.relax_time_max, DECISION_INTERVAL), dt))
        elif stage == "relax":
            def on(done):
                return (done * dt >= MIN_RELAX_TIME and _at_rest(w, cfg)), None

            runner.run_stage(n_max, chunk, on, "relax")
            data = runner.state.data
            rho = bed_density(w, cfg, layout)
            history = list(data["after_release_kg_m3"]) + [rho]
            cycle = int(data["cycle"])
            if rho < cfg.bulk_density * (1.0 - DENSITY_TOLERANCE) and cycle < MAX_CYCLES:
                aim = float(data["aim_kg_m3"]) + (cfg.bulk_density - rho)
                runner.next_stage("compact", t_relax_s=runner.state.done * dt, cycle=cycle + 1, aim_kg_m3=aim,
                                  after_release_kg_m3=history, n_max=_start_compaction(w, layout, cfg, dt))
            else:
                runner.next_stage("tile" if cfg.tile is not None else "bed-done", t_relax_s=runner.state.done * dt,
                                  after_release_kg_m3=history)
        elif stage == "tile":
            # the relaxed tile, measured, then copied with its contacts' history (BedTile)
            tile_report = bed_report(w, cfg, layout)
            nx, ny = cfg.copies
            w.tile(nx, ny)
            layout = layout.tiled(nx, ny)
            runner.next_stage("bed-done", layout=layout.as_dict(), tiles=[nx, ny],
                              tile_report={k: tile_report[k] for k in TILE_REPORT_KEYS})
    return BedLayout.from_dict(runner.state.data["layout"])


# ---------------------------------------------------------------- saved beds


@dataclass(frozen=True)
class Bed:
    """A prepared bed: its config, the layout of its bodies, the report, and the engine's checkpoint."""

    config: BedConfig
    layout: BedLayout
    report: dict[str, Any]
    checkpoint: Path

    @property
    def surface_height(self) -> float:
        return float(self.report["surface_height_m"])

    def world(self, threads: int | None = None) -> World:
        """The bed's world (bin body 0, parked plate body 1, the particles), ready for a disc."""
        w = World.from_checkpoint(str(self.checkpoint), self.layout.shapes())
        w.set_threads(threads_for(threads if threads is not None else self.config.threads))
        return w

    @classmethod
    def load(cls, path: str | Path, need_checkpoint: bool = True) -> "Bed":
        """A bed from its folder (bed.json + bed.bin), or from the path of either file."""
        p = Path(path)
        folder = p if p.is_dir() else p.parent
        meta = folder / "bed.json"
        ckpt = folder / "bed.bin"
        if not meta.is_file() or (need_checkpoint and not ckpt.is_file()):
            raise ConfigError("bed_file", str(path), "not a saved bed (bed.json and bed.bin expected; "
                              "make one with 'discforce dem bed')")
        d = json.loads(meta.read_text())
        if d.get("format") != BED_FORMAT:
            raise ConfigError("bed_file", str(path), f"bed format {d.get('format')!r}, expected {BED_FORMAT}")
        return cls(validate(BedConfig, d["config"], "bed"), BedLayout.from_dict(d["layout"]), d["report"],
                   ckpt)

    def meta(self) -> dict[str, Any]:
        """bed.json's content."""
        return {"format": BED_FORMAT, "config": self.config.model_dump(mode="json"),
                "layout": self.layout.as_dict(), "report": dict(self.report)}


def save_bed(world: World, cfg: BedConfig, layout: BedLayout, report: Mapping[str, Any],
             folder: str | Path) -> Bed:
    """Write bed.bin (the engine's checkpoint) and bed.json into ``folder``."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    world.save_checkpoint(str(folder / "bed.bin"))
    bed = Bed(cfg, layout, dict(report), folder / "bed.bin")
    write_bed_json(bed, folder)
    return bed


def write_bed_json(bed: Bed, folder: str | Path) -> None:
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    tmp = folder / "bed.json.tmp"
    tmp.write_text(json.dumps(bed.meta(), indent=2) + "\n")
    tmp.replace(folder / "bed.json")


def finish_report(world: World, cfg: BedConfig, layout: BedLayout, state: RunState) -> dict[str, Any]:
    """The report plus the stage durations and the compaction figures kept in the state."""
    rep = bed_report(world, cfg, layout)
    keys = ("t_settle_s", "t_compact_s", "t_release_s", "t_relax_s", "compact_density_kg_m3",
            "compact_plate_z_m", "compact_pressure_Pa", "compact_surface_m", "cycle", "aim_kg_m3",
            "after_release_kg_m3", "tiles", "tile_report")
    rep["stages"] = {k: state.data[k] for k in keys if k in state.data}
    if "tiles" in state.data:
        rep["seams"] = seam_report(world, layout, rep["surface_height_m"], state.data["tiles"])
    return rep


SEAM_SLAB_DIAMETERS = 5.0  # slab thickness of the seam report, in largest diameters (choice: enough spheres
                           # per slab that the packing's own slab-to-slab scatter is about 1 % at the paper's scale)


def seam_report(world: World, layout: BedLayout, surface: float, tiles) -> dict[str, Any]:
    """A tiled bed's profiles along x and y (:mod:`discforce.dem.post.bed_profile`): slabs of about
    :data:`SEAM_SLAB_DIAMETERS` diameters dividing each tile evenly, one centred on every seam; for each axis
    the largest deviation from the mean of the seam slabs and of all slabs, solid fraction and coordination."""
    from discforce.dem.post.bed_profile import seam_flatness, slab_profile

    c = world.contacts()
    pp = c["body"] < 0
    out: dict[str, Any] = {}
    for axis, name, n in ((0, "x", int(tiles[0])), (1, "y", int(tiles[1]))):
        L, across = (layout.length, layout.width) if axis == 0 else (layout.width, layout.length)
        tile = L / n
        per_tile = max(1, int(round(tile / (SEAM_SLAB_DIAMETERS * 2.0 * layout.r_max))))
        width = tile / per_tile
        edges = -0.5 * width + width * np.arange(n * per_tile + 1)
        prof = slab_profile(world.positions(), world.radii(), c["a"][pp], c["b"][pp], world.ids(), axis, edges,
                            across, layout.depth, surface, period=L)
        out[name] = {"slab_m": width, "slabs": int(prof.solid_fraction.size),
                     **seam_flatness(prof, tile * np.arange(n)),
                     "solid_fraction": prof.solid_fraction.tolist(), "coordination": prof.coordination.tolist()}
    return out


def bed_shapes(record: Mapping[str, Any]) -> list[Shape]:
    """The shapes of a bed world's bodies from a checkpoint.json record (its layout)."""
    return BedLayout.from_dict(record["state"]["data"]["layout"]).shapes()


def prepare_bed(cfg: BedConfig, folder: str | Path | None = None, *, show: bool = False,
                checkpoint_every_s: float = 120.0, save_to: str | Path | None = None) -> tuple[Bed, World]:
    """Prepare a bed and save it: in memory, or in a run folder with checkpoints (see run_state).

    The bed goes to ``save_to`` (default: the run folder; without a folder, a temporary folder that
    lives as long as the process)."""
    import tempfile

    if folder is None:
        folder = Path(tempfile.mkdtemp(prefix="discforce-bed-"))
        checkpoint_every_s = float("inf")
    run = RunFolder(folder)
    run.path.mkdir(parents=True, exist_ok=True)
    world, layout, state = new_bed_world(cfg)
    runner = Runner(world, run, state, "bed", show=show, checkpoint_every_s=checkpoint_every_s,
                         hint=f"resume with: discforce dem resume {run.path}")
    return finish_bed(runner, cfg, layout, save_to if save_to is not None else run.path), world


def finish_bed(runner: Runner, cfg: BedConfig, layout: BedLayout, save_to: str | Path) -> Bed:
    """Continue the bed stages of a runner to the end, then report and save the bed."""
    layout = continue_bed(runner, cfg, layout)
    report = finish_report(runner.world, cfg, layout, runner.state)
    return save_bed(runner.world, cfg, layout, report, save_to)


def load_bed_config(folder: RunFolder) -> BedConfig:
    from discforce.config.dem import scenario_from_dict
    from discforce.config.schema import load_toml

    info = folder.info()
    cfg = scenario_from_dict(load_toml(folder.config), base_dir=info.get("base_dir"))
    if not isinstance(cfg, BedConfig):
        raise ConfigError("kind", getattr(cfg, "kind", None), f"{folder.config} is not a bed scenario")
    return cfg


def start_bed(config_file: str | Path, out: str | Path, *, overwrite: bool = False, show: bool = True,
              checkpoint_every_s: float = 120.0) -> Bed:
    """``discforce dem bed``: prepare the bed of a bed scenario in the run folder ``out`` (bed.bin, bed.json).

    Checkpoints every ``checkpoint_every_s`` of wall time ($DISCFORCE_CHECKPOINT_WALL_S overrides)."""
    from discforce.config.dem import load_scenario
    from discforce.dem.runner import checkpoint_interval

    checkpoint_every_s = checkpoint_interval(checkpoint_every_s)
    cfg = load_scenario(config_file)
    if not isinstance(cfg, BedConfig):
        raise ConfigError("kind", cfg.kind, 'expected "bed" (use discforce dem run for a disc run)')
    folder = RunFolder(out)
    folder.create(config_file, {"kind": "bed", "base_dir": str(Path(config_file).resolve().parent)},
                  overwrite=overwrite)
    try:
        bed, _ = prepare_bed(cfg, folder.path, show=show, checkpoint_every_s=checkpoint_every_s)
        _drop_checkpoint(folder)
    finally:
        folder.release()
    return bed


def resume_bed(folder: RunFolder, *, show: bool = True, checkpoint_every_s: float = 120.0) -> Bed:
    """Continue a bed folder from its last checkpoint (or start it again if it has none)."""
    from discforce.dem.runner import checkpoint_interval

    checkpoint_every_s = checkpoint_interval(checkpoint_every_s)
    cfg = load_bed_config(folder)
    if (folder.path / "bed.json").is_file() and (folder.path / "bed.bin").is_file():
        return Bed.load(folder.path)
    if not folder.has_checkpoint():
        bed, _ = prepare_bed(cfg, folder.path, show=show, checkpoint_every_s=checkpoint_every_s)
    else:
        world, state, bodies = folder.load(bed_shapes, threads_for(cfg.threads))
        layout = BedLayout.from_dict(state.data["layout"])
        runner = Runner(world, folder, state, bodies, show=show, checkpoint_every_s=checkpoint_every_s,
                             hint=f"resume with: discforce dem resume {folder.path}")
        bed = finish_bed(runner, cfg, layout, folder.path)
    _drop_checkpoint(folder)
    return bed


def _drop_checkpoint(folder: RunFolder) -> None:
    """A finished bed is its bed.bin; the run's checkpoint pair is no longer needed."""
    for p in (folder.checkpoint_bin, folder.checkpoint_json):
        p.unlink(missing_ok=True)
