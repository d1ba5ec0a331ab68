"""The compiled DEM engine, as users see it.

``World`` and ``Shape`` come from the private extension ``discforce._core`` (Rust crate ``dem``);
this module re-exports them with the engine's named exceptions, and adds what every scenario needs:
a world built from a :class:`~discforce.config.dem.ContactParams`, the orientation of the disc from its
sweep and tilt. Stepping, progress and checkpoints are :class:`discforce.dem.runner.Runner`'s.

Material ids: 0 soil, 1 steel.
"""

from __future__ import annotations

import math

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
from discforce.config.constants import GRAVITY, SOIL, STEEL  # noqa: F401  (re-exported)
from discforce.config.dem import ContactParams



def materials_and_pairs(contact: ContactParams) -> tuple[list[dict], list[tuple[int, int, dict]]]:
    """The engine's material list and pair table from a ContactParams (one home per parameter)."""

    def mat(m):
        return {"density": m.density, "shear_modulus": m.shear_modulus, "poisson": m.poisson,
                "yield_strength": m.yield_strength}

    def pair(p):
        return {"e": p.restitution, "mu": p.friction, "mu_r": p.rolling_friction, "cohesion": p.cohesion_energy_density,
                "n_k": p.stiffness_factor, "n_c": p.damping_factor}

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


def rms_speed(world: World) -> float:
    """Root-mean-square particle speed (m/s)."""
    v = world.velocities()
    return float(np.sqrt(np.mean(np.sum(v * v, axis=1)))) if len(v) else 0.0
