"""What frozen particles cost: the standard bed with most of it frozen, per active particle-step.

The bed is benchmarks/dem_throughput.py's (about 49,000 settled spheres of 10 mm in a 1.0 x 0.5 m box,
its builder and cached bed). First every particle is stepped (the reference rate); then all but the
``--active`` fraction nearest to the middle of the surface (a box-shaped region, as a travelling
window is) are frozen and the same number of steps is timed again. Printed: particle-steps of active
particles per second in both cases and their ratio. A ratio of 1 would mean that frozen particles cost
nothing; below 1 shows the contacts of the active particles with the frozen ones around them (computed:
they are the window's wall, and a small active box has many per particle) and the work that still
runs over every particle (the pair loop's rows, neighbour rebuilds). The paper's bin with its window is
about 5 % active (20,000 of 359,000), in a box whose wall is a smaller share than here.

    python benchmarks/frozen_overhead.py [--threads 2] [--steps 1000] [--active 0.05 0.2] [--json]
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def standard_bed(threads: int, settle: int = 3000, n: int = 49392):
    from discforce.dem.engine import BadCheckpointError, World

    spec = importlib.util.spec_from_file_location("dem_throughput", HERE / "dem_throughput.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    (HERE / ".cache").mkdir(exist_ok=True)
    cached = HERE / ".cache" / f"bed-{n}-{settle}.bin"
    w = mod.build(n)
    if cached.exists():
        try:
            w = World.from_checkpoint(str(cached), w.shapes())
        except BadCheckpointError:
            cached.unlink()
    w.set_threads(threads)
    w.set_time_step(1e-5)
    if not cached.exists():
        w.step(settle)
        w.save_checkpoint(str(cached))
    return w, mod


def timed(w, steps: int) -> float:
    w.step(10)  # the rebuild after a change of the frozen set, out of the timing
    t0 = time.perf_counter()
    w.step(steps)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--active", type=float, nargs="+", default=[0.05, 0.2])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()

    w, mod = standard_bed(args.threads)
    n = w.n_particles
    ref = n * args.steps / timed(w, args.steps)
    pos = w.positions()
    top = float(pos[:, 2].max())
    c = np.array([0.5 * mod.LX, 0.5 * mod.LY, top])
    d = np.max(np.abs(pos - c) / np.array([1.0, 1.0, 0.5]), axis=1)  # box-shaped distance
    rows = []
    for frac in args.active:
        k = max(1, int(round(frac * n)))
        frozen = np.ones(n, dtype=bool)
        frozen[np.argsort(d, kind="stable")[:k]] = False
        w.set_frozen(frozen)
        rate = k * args.steps / timed(w, args.steps)
        rows.append({"active_fraction": k / n, "active": k, "active_particle_steps_per_s": rate,
                     "ratio": rate / ref})
        w.set_frozen(np.zeros(w.n_particles, dtype=bool))
    res = {"particles": n, "threads": args.threads, "steps": args.steps, "all_active_particle_steps_per_s": ref,
           "frozen": rows, "load_average": os.getloadavg()[0]}
    if args.json:
        print(json.dumps(res, indent=2))
        return
    print(f"{n} particles, all active: {ref:.3e} particle-steps/s ({args.threads} threads, load "
          f"{res['load_average']:.1f})")
    for r in rows:
        print(f"  {r['active']} active ({100 * r['active_fraction']:.0f} %): {r['active_particle_steps_per_s']:.3e} "
              f"active particle-steps/s, ratio {r['ratio']:.3f}")


if __name__ == "__main__":
    main()
