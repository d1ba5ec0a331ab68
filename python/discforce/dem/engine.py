"""The compiled DEM engine, as users see it.

``World`` and ``Shape`` come from the private extension ``discforce._core`` (Rust crate ``dem``);
this module re-exports them with the engine's named exceptions, and adds what every scenario needs:
a world built from a :class:`~discforce.config.dem.ContactParams`, the orientation of the disc from its
sweep and tilt, and :class:`Stepper`, which advances a world in chunks with a progress bar (ETA and
particle-steps/s), writes a checkpoint every few minutes of wall time and on Ctrl-C, and never lets
wall time change the physics (so an interrupted and resumed run gives the same numbers).

Material ids: 0 soil, 1 steel.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from discforce._core import (  # noqa: F401  (re-exported)
    BadCheckpointError,
    DemError,
    InvalidInputError,
    NonFiniteStateError,
    OutOfDomainError,
    RunawayParticleError,
    Shape,
    UnstableTimeStepError,
    World,
    engine_version,
)
from discforce.config.dem import ContactParams

SOIL, STEEL = 0, 1
GRAVITY = (0.0, 0.0, -9.81)  # m/s^2, as in the peer decks (shared/peers)


def materials_and_pairs(contact: ContactParams) -> tuple[list[dict], list[tuple[int, int, dict]]]:
    """The engine's material list and pair table from a ContactParams (one home per parameter)."""

    def mat(m):
        return {"density": m.density, "shear_modulus": m.shear_modulus, "poisson": m.poisson,
                "yield_strength": m.yield_strength}

    def pair(p):
        return {"e": p.restitution, "mu": p.friction, "mu_r": p.rolling_friction, "cohesion": p.energy_density,
                "n_k": contact.stiffness_factor, "n_c": contact.damping_factor}

    # steel-steel never touches (bodies do not collide with each other) but the table must be complete
    steel_steel = {"e": 0.5, "mu": 0.2, "mu_r": 0.0, "cohesion": 0.0, "n_k": 1.0, "n_c": 0.0}
    return ([mat(contact.soil), mat(contact.steel)],
            [(SOIL, SOIL, pair(contact.soil_soil)), (SOIL, STEEL, pair(contact.soil_steel)),
             (STEEL, STEEL, steel_steel)])


def build_world(contact: ContactParams, domain_min, domain_max, threads: int | None = None) -> World:
    """An empty world with soil (0) and steel (1) materials, gravity -z, and a domain box."""
    mats, pairs = materials_and_pairs(contact)
    w = World(mats, pairs, GRAVITY, tuple(map(float, domain_min)), tuple(map(float, domain_max)))
    if threads:
        w.set_threads(int(threads))
    return w


def quat_from_matrix(R: np.ndarray) -> tuple[float, float, float, float]:
    """Unit quaternion (w, x, y, z) of a rotation matrix (columns: images of the local axes)."""
    m = R
    tr = m[0, 0] + m[1, 1] + m[2, 2]
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q = (0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s)
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = ((m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s)
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = ((m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = ((m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s)
    n = math.sqrt(sum(c * c for c in q))
    return tuple(c / n for c in q)


def disc_frame(sweep: float, tilt: float) -> np.ndarray:
    """Rotation taking the disc's local frame to the world.

    Local z (the axle, out of the working face) -> n = (sin b cos a_t, cos b cos a_t, sin a_t);
    local x -> the horizontal trace t = (cos b, -sin b, 0); local y -> n x t (= -u, down the face),
    which makes the frame right-handed. The same t, n, u as the analytical model (spec: frame)."""
    sb, cb, st, ct = math.sin(sweep), math.cos(sweep), math.sin(tilt), math.cos(tilt)
    t = np.array([cb, -sb, 0.0])
    n = np.array([sb * ct, cb * ct, st])
    return np.column_stack([t, np.cross(n, t), n])


@dataclass
class StepperStats:
    steps: int = 0
    wall_s: float = 0.0

    @property
    def rate(self) -> float:
        return self.steps / self.wall_s if self.wall_s > 0 else 0.0


class Interrupted(Exception):
    """Ctrl-C during a run: a checkpoint was written; the message says how to resume."""


class Stepper:
    """Advance a world in chunks, with a progress bar, wall-clock checkpoints and Ctrl-C handling.

    ``save()`` is the caller's checkpoint (world and its own state); it is called every
    ``checkpoint_every_s`` of wall time (between chunks, so always at a chunk boundary) and on Ctrl-C.
    """

    def __init__(self, world: World, save: Callable[[], None] | None = None, checkpoint_every_s: float = 120.0,
                 show: bool = True, resume_hint: str = ""):
        self.world = world
        self.save = save
        self.every = checkpoint_every_s
        self.show = show
        self.hint = resume_hint
        self.stats = StepperStats()

    def run(self, n_steps: int, chunk: int, on_chunk: Callable[[], bool | None] | None = None,
            label: str = "running") -> int:
        """Step ``n_steps`` in chunks of ``chunk``; after each chunk call ``on_chunk()`` (return True to
        stop early). Returns the steps done."""
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

        done = 0
        last_save = time.monotonic()
        n_part = max(self.world.n_particles, 1)
        progress = Progress(TextColumn("{task.description}"), BarColumn(), TextColumn("{task.percentage:>5.1f}%"),
                            TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
                            TextColumn("{task.fields[rate]}"), disable=not self.show, transient=False)
        with progress:
            task = progress.add_task(label, total=n_steps, rate="")
            try:
                while done < n_steps:
                    k = min(chunk, n_steps - done)
                    t0 = time.perf_counter()
                    self.world.step(k)
                    dt = time.perf_counter() - t0
                    self.stats.steps += k
                    self.stats.wall_s += dt
                    done += k
                    rate = n_part * k / dt if dt > 0 else 0.0
                    progress.update(task, advance=k, rate=f"{rate / 1e6:.2f} M particle-steps/s")
                    stop = on_chunk() if on_chunk else None
                    if self.save and time.monotonic() - last_save > self.every:
                        self.save()
                        last_save = time.monotonic()
                    if stop:
                        break
            except KeyboardInterrupt:
                if self.save:
                    self.save()
                raise Interrupted(f"interrupted at t = {self.world.time:.6g} s; checkpoint written. {self.hint}") from None
        return done


def rms_speed(world: World) -> float:
    """Root-mean-square particle speed (m/s)."""
    v = world.velocities()
    return float(np.sqrt(np.mean(np.sum(v * v, axis=1)))) if len(v) else 0.0
