"""Full mode: the paper's wide-blade face plus the physics it leaves out, for arrays of settings.

Terms (each in its own module, each from soil mechanics with its source, none fitted to the paper's
measurements or stated effects):

1. **Face** (:mod:`face_reaction`): the paper's elementary blades (eq. 3) over the active part, with
   friction and adhesion along the exact slip of soil over the face at every point (:mod:`slip`) rather
   than one direction from the point of action. Continuous across sweep 90 deg.
2. **Active part** (:mod:`active_part`): by default the slip rule, the chord over which soil slides up
   the face, from the disc's motion; the paper's sine rule and the measured rules remain options.
3. **Edge** (:mod:`edge_bevel`): the back bevel of the rim, where it advances into the furrow wall, at
   Rankine-Bell passive pressure, with friction and adhesion.
4. **Back face** (:mod:`furrow_wall`): at-rest pressure where the back face still touches the wall the
   bevel pushed aside.
5. **Land** (:mod:`rim_land`): the flat of a blunt or worn edge (``Options.edge_land``; 0, the sharp
   edge as drawn, by default) at bearing capacity, with friction along its slide.
6. **Heap** (:mod:`accumulation`): the soil heaped ahead of the face (transport along the face, angle
   of repose, spill at the chord's ends) as a surcharge on each element's failure zone.
7. **Rotation**: the spin at which the torque of all of these about the axle balances the hub
   bearing's friction (:mod:`bearing`), or a given rpm.

Reported forces are the soil's reaction on the disc, D = -F.x, V = F.z, S = -F.y (spec section 4).
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from discforce.analytical.accumulation import heap_surcharge
from discforce.analytical.active_part import active_interval
from discforce.analytical.bearing import bearing_moment
from discforce.analytical.disc_geometry import Sections, frames
from discforce.analytical.edge_bevel import bevel_contact, bevel_geometry, bevel_traction
from discforce.analytical.face_reaction import face_reaction
from discforce.analytical.furrow_wall import back_face_contact, back_face_traction
from discforce.analytical.rim_land import land_contact, land_traction
from discforce.analytical.root_bracket import root_from_zero
from discforce.analytical.slip import wedge_slide
from discforce.config.schema import G
from discforce.config.threads import threads_for
from discforce.errors import ConfigError

TERMS = ("face", "edge", "back_face", "land")
BLOCK = 512  # settings per pass of :func:`solve`: a block's (S, 32, 6) work arrays stay in the CPU's cache


@dataclass
class FullSetup:
    """Everything of a set of settings that does not depend on the spin (arrays of shape (S,))."""

    sec: Sections
    frame: tuple
    sweep: np.ndarray
    speed: np.ndarray
    soil: dict
    A1: np.ndarray
    A_uniform0: np.ndarray  # A_2 + A_3 + q N_q without the heap
    N_q: np.ndarray
    A5: np.ndarray
    m: np.ndarray
    k: np.ndarray
    rule: str
    options: object
    t_b: float
    theta_b: float
    bevel_width: float
    edge: dict | None = None  # :func:`edge_bevel.bevel_contact`, what of the bevel's term the spin leaves
    back: dict | None = None  # :func:`furrow_wall.back_face_contact`, likewise for the back face
    land: dict | None = None  # :func:`rim_land.land_contact`, likewise for the rim's land


def setup(sweep, tilt, depth, speed, radius, soil, fac, options, rule, disc) -> FullSetup:
    """soil: dict of (S,) arrays gamma, c, c_a, phi, delta, q, repose; fac: :class:`FactorArrays`."""
    sec = Sections(np.asarray(radius, float) + 0 * sweep, depth, tilt)
    frame = frames(sweep, tilt)
    Vn = speed * np.sin(sweep) if options.inertia_speed == "normal" else speed
    A1 = soil["gamma"] * fac.N_gamma
    A_u0 = soil["c"] * fac.N_c + soil["c_a"] * fac.N_ca + soil["q"] * fac.N_q
    A5 = soil["gamma"] * Vn**2 / G * fac.N_a
    k = wedge_slide(speed, sweep, tilt, fac.rupture_angle)
    t_b, theta_b = bevel_geometry(options.bevel_side, disc.thickness, disc.bevel)
    b = t_b / math.tan(theta_b) if theta_b > 0 else 0.0
    edge = bevel_contact(sec, sweep, soil, t_b, theta_b) if options.edge else None
    back = back_face_contact(sec, sweep, soil, t_b, b) if options.back_face else None
    if options.edge_land > disc.thickness:
        raise ConfigError("edge_land", f"{options.edge_land * 1e3:g} mm",
                          f"at most the disc's thickness ({disc.thickness * 1e3:g} mm)")
    land = land_contact(sec, sweep, soil, options.edge_land)
    return FullSetup(sec, frame, sweep, speed, soil, A1, A_u0, fac.N_q, A5, fac.m, k, rule, options, t_b, theta_b, b,
                     edge, back, land)


def evaluate(s: FullSetup, omega, report: bool = True) -> dict:
    """Forces (S, 3) by term and in all, and the soil's torque about the axle (S,), at spin omega (S,).

    report=False: without the face's reported-only b_z and a_x (None), for the spin's iterations."""
    o = s.options
    omega = np.asarray(omega, float) + 0 * s.sweep
    l0, l1 = active_interval(s.rule, s.sec, s.sweep, s.k, omega, o)
    uniform = _uniform(s, l1)
    adhesion = s.soil["c_a"] if o.adhesion_force else 0.0 * s.soil["c_a"]
    face = face_reaction(s.sec, l0, l1, s.A1, uniform, s.A5, s.soil["delta"], adhesion, s.frame, s.k,
                         s.speed, s.sweep, omega, exact=o.exact_slip, shear_K=o.shear_deformation, report=report)
    terms = {"face": face}
    S = len(s.sweep)
    zero = {"F": np.zeros((S, 3)), "torque": np.zeros(S)}
    terms["edge"] = bevel_traction(s.edge, s.frame, s.speed, s.sweep, s.sec.tilt, omega) if o.edge else zero
    terms["back_face"] = (back_face_traction(s.back, s.frame, s.speed, s.sweep, s.sec.tilt, omega)
                          if o.back_face else zero)
    terms["land"] = land_traction(s.land, s.frame, s.speed, s.sweep, s.sec.tilt, omega)
    F = sum(terms[k]["F"] for k in TERMS)
    torque = sum(terms[k]["torque"] for k in TERMS)
    return {"F": F, "torque": torque, "terms": terms, "l0": l0, "l1": l1, "P": face["P"], "b_z": face["b_z"],
            "a_x": face["a_x"]}


def _uniform(s: FullSetup, l1):
    """A_2 + A_3 + A_4(l) at chord nodes l (S, n), the heap's surcharge for the active part ending at l1."""
    def uniform(l):
        A = s.A_uniform0[:, None] + 0.0 * l
        if s.options.heap:
            q = heap_surcharge(s.sec, l, l1, s.sweep, s.soil["gamma"], s.soil["repose"], s.m)
            A = A + q * s.N_q[:, None]
        return A

    return uniform


def face_pressure(s: FullSetup, omega, l, z) -> np.ndarray:
    """The face's normal pressure (Pa, per area of the disc plane) at chord positions l and vertical
    depths z below the surface, both (S, n), at spin omega (S,): p(l, z) cos(delta) cos(alpha_t) with
    :mod:`face_reaction`'s p per unit chord and vertical depth; 0 off the active part and below the rim.
    Its integral over the face is P cos(delta), the normal part of the face's force."""
    omega = np.asarray(omega, float) + 0 * s.sweep
    l0, l1 = active_interval(s.rule, s.sec, s.sweep, s.k, omega, s.options)
    d = s.sec.depth_at(l)
    p = 2.0 * s.A1[:, None] * z + _uniform(s, l1)(l) + 2.0 * s.A5[:, None] * z / np.where(d > 0, d, 1.0)
    inside = (l >= l0[:, None]) & (l <= l1[:, None]) & (z >= 0) & (z <= d)
    return np.where(inside, p, 0.0) * (np.cos(s.soil["delta"]) * np.cos(s.sec.tilt))[:, None]


def bearing(s: FullSetup, out: dict) -> np.ndarray:
    o = s.options
    return bearing_moment(out["F"], o.bearing_friction, o.bearing_diameter, o.bearing_torque)


def solve_spin(s: FullSetup, rtol: float = 1e-9) -> np.ndarray:
    """Omega (S,) where the soil's torque about the axle balances the bearing's friction.

    drive(Omega) = soil torque - sign(Omega) M_bearing; a disc whose torque at rest does not exceed the
    bearing's friction stays at rest (and at sweep 90 deg the torque at rest is zero by symmetry).
    Bracketed by 0 and 2 V / r (widened where needed), then :func:`root_bracket.bracketed_root` to
    ``rtol`` of Omega, all settings at once, each evaluated only until it has converged.
    """
    r = s.sec.radius
    V = s.speed
    at_rest = evaluate(s, np.zeros_like(V), report=False)
    T0 = at_rest["torque"]
    M0 = bearing(s, at_rest)
    scale = 1e-9 * np.maximum(np.linalg.norm(at_rest["F"], axis=1), 1.0) * r
    sign = np.where(T0 > M0 + scale, 1.0, np.where(T0 < -(M0 + scale), -1.0, 0.0))
    S = len(V)

    def g(idx, om):
        sub = s if idx.size == S else subset(s, idx)
        out = evaluate(sub, om, report=False)
        return out["torque"] - np.sign(om) * bearing(sub, out)

    return root_from_zero(g, T0 - sign * M0, sign * 2.0 * V / r, sign != 0, rtol=rtol, widen=20)


def solve(s: FullSetup, omega, block: int | None = None) -> tuple[dict, np.ndarray]:
    """:func:`evaluate` at spin ``omega`` (S,), where it is NaN at the free spin (:func:`solve_spin`).

    Returns (out, omega with the free spins filled in). The settings go through in blocks of ``block``
    (default :data:`BLOCK`), on as many threads as :func:`~discforce.config.threads.threads_for` gives
    ($DISCFORCE_THREADS, else all cores): each setting's numbers are its own (every sum is over its
    own quadrature), so neither the block size nor the threads change a bit, only the speed.
    Measured (benchmarks/analytical_speed.py's settings, free rpm, 2 cores), as a fresh process's first
    call, one thread: 2,000 settings 1.2-1.6 times faster in blocks of 512 than in one pass, 8,000
    settings 1.4-1.6 times, since one pass's work arrays (S x 32 x 6 doubles each) neither fit in the
    cache nor reuse memory the allocator has mapped already; in a process that has run big arrays
    before, the same within the scatter. Blocks of 256 were quicker still in a fresh process (1.4x over
    512 at 2,000) but 15-20 % slower after big arrays. Two threads: 1.3-1.5 times one (numpy works
    without the GIL inside its loops; the Python between them is serial)."""
    block = block or BLOCK
    omega = np.array(omega, float) + 0 * s.sweep
    S = len(s.sweep)

    def one(i):  # a block: its own settings and its own slice of omega
        sub = s if S <= block else subset(s, slice(i, i + block))
        om = omega[i:i + block]
        need = ~np.isfinite(om)
        if need.any():
            om[need] = solve_spin(subset(sub, need))
        return evaluate(sub, om)

    starts = range(0, S, block)
    workers = min(threads_for(None), len(starts))
    if workers > 1:  # numpy lets go of the GIL inside its loops over a block's arrays
        with ThreadPoolExecutor(workers) as pool:
            parts = list(pool.map(one, starts))
    else:
        parts = [one(i) for i in starts]
    return (parts[0] if len(parts) == 1 else _concatenate(parts)), omega


def _concatenate(parts: list):
    """The blocks' outputs of :func:`evaluate` joined along the settings (through dicts)."""
    if isinstance(parts[0], dict):
        return {k: _concatenate([p[k] for p in parts]) for k in parts[0]}
    return np.concatenate(parts)


def subset(s: FullSetup, sel) -> FullSetup:
    """The settings ``sel`` (a mask, indices or a slice) of ``s``."""
    size = len(s.sweep)

    def take(x):
        if isinstance(x, np.ndarray) and x.ndim >= 1 and x.shape[0] == size:
            return x[sel]
        if isinstance(x, tuple):
            return tuple(take(v) for v in x)
        if isinstance(x, dict):
            return {k: take(v) for k, v in x.items()}
        return x

    sec = Sections(s.sec.radius[sel], s.sec.depth[sel], s.sec.tilt[sel])
    return FullSetup(sec, take(s.frame), s.sweep[sel], s.speed[sel], take(s.soil), s.A1[sel], s.A_uniform0[sel],
                     s.N_q[sel], s.A5[sel], s.m[sel], s.k[sel], s.rule, s.options, s.t_b, s.theta_b, s.bevel_width,
                     take(s.edge), take(s.back), take(s.land))
