"""What frozen particles cost: a small active set stepped inside a large frozen bed, against the same
active set alone.

The paper's bin at 9.5 mm spheres holds about 359,000 particles, of which a travelling window computes
about 18,000 (DEM spec). Here: a body-centred lattice of 9.5 mm spheres (spacing 2.3 radii, so no
contact at the start) over ``--length`` x ``--width`` x ``--depth`` on a floor, with the soil
parameters of the benchmark bed (benchmarks/dem_throughput.py); a box of ``--active`` particles in its
middle stays active, the rest is frozen; the active ones fall onto each other and the frozen floor of
lattice below them, so their contacts are live. The same active particles alone (the frozen ones
removed) are the reference. Prints particle-steps of active particles per second for both and their
ratio: 1 would mean the frozen particles cost nothing.

    python benchmarks/frozen_overhead.py [--threads 2] [--steps 400] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from discforce.dem.engine import STEEL, Shape, World

R = 0.0095


def lattice(length: float, width: float, depth: float) -> np.ndarray:
    a = 2.3 * R
    pts = []
    k = 0
    z = R + 2e-4
    while z < depth - R:
        off = 0.5 * a if k % 2 else 0.0
        xs = np.arange(R + 2e-4 + off, length - R, a)
        ys = np.arange(R + 2e-4 + off, width - R, a)
        X, Y = np.meshgrid(xs, ys, indexing="ij")
        pts.append(np.column_stack([X.ravel(), Y.ravel(), np.full(X.size, z)]))
        k += 1
        z += 0.5 * a * 1.01
    return np.concatenate(pts)


def world(pos: np.ndarray, length: float, width: float, threads: int, frozen: np.ndarray | None) -> World:
    soil = {"density": 2600.0, "shear_modulus": 5e7, "poisson": 0.3, "yield_strength": 1e7}
    steel = {"density": 7861.0, "shear_modulus": 7.9e10, "poisson": 0.3, "yield_strength": 1e7}
    ss = {"e": 0.1, "mu": 0.7, "mu_r": 0.28, "cohesion": 9000.0, "n_k": 1.0, "n_c": 1.0}
    sw = {"e": 0.1, "mu": 0.5, "mu_r": 0.05, "cohesion": 3700.0, "n_k": 1.0, "n_c": 1.0}
    w = World([soil, steel], [(0, 0, ss), (0, 1, sw), (1, 1, sw)], (0.0, 0.0, -9.81),
              (-0.05, -0.05, -0.05), (length + 0.05, width + 0.05, 2.0))
    w.add_body(Shape.plane((0, 0, 0), (0, 0, 1)), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), STEEL, {"kind": "fixed"})
    n = len(pos)
    rng = np.random.default_rng(1)
    w.add_particles(pos, np.full(n, R), np.zeros(n, dtype=np.uint16), 0.01 * (rng.random((n, 3)) - 0.5))
    w.set_threads(threads)
    w.set_time_step(2.5e-6)
    if frozen is not None:
        order = np.asarray(w.ids())  # the engine's order: flags by id
        w.set_frozen(np.asarray(frozen)[order])
    return w


def rate(w: World, active: int, steps: int) -> float:
    w.step(20)  # the first rebuild and the freezing out of the timing
    t0 = time.perf_counter()
    w.step(steps)
    return active * steps / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--length", type=float, default=4.0)
    ap.add_argument("--width", type=float, default=1.5)
    ap.add_argument("--depth", type=float, default=0.3)
    ap.add_argument("--active", type=int, default=18000)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()

    pos = lattice(args.length, args.width, args.depth)
    c = np.array([0.5 * args.length, 0.5 * args.width, args.depth])
    # the active box: the particles nearest to the middle of the top surface, by a box-shaped norm
    d = np.max(np.abs(pos - c) / np.array([1.0, 1.0, 0.25]), axis=1)
    active = np.zeros(len(pos), dtype=bool)
    active[np.argsort(d, kind="stable")[:args.active]] = True
    big = rate(world(pos, args.length, args.width, args.threads, ~active), int(active.sum()), args.steps)
    alone = rate(world(pos[active], args.length, args.width, args.threads, None), int(active.sum()), args.steps)
    res = {"particles": len(pos), "active": int(active.sum()), "threads": args.threads, "steps": args.steps,
           "in_frozen_bed_particle_steps_per_s": big, "alone_particle_steps_per_s": alone,
           "ratio": big / alone, "load_average": os.getloadavg()[0]}
    if args.json:
        print(json.dumps(res, indent=2))
        return
    print(f"{res['active']} active particles among {res['particles']}: {big:.3e} active particle-steps/s; alone "
          f"{alone:.3e}: ratio {res['ratio']:.3f} ({args.threads} threads, load {res['load_average']:.1f})")


if __name__ == "__main__":
    main()
