"""DEM engine throughput on the standard benchmark case of shared/peers (LIGGGHTS 3.8 decks).

Monodisperse spheres, radius 10 mm, density 2600 kg/m^3, about 49,000 of them settled in a
1.0 x 0.5 m box with plane walls; the paper's Table 2 contact parameters (soil-soil e 0.1, mu 0.7,
mu_r 0.28, xi 9000 J/m^3; soil-steel mu 0.5, mu_r 0.05, xi 3700), yield strength 1e7 Pa, normal
damping factor n_c = 1 (the peer's dashpot cannot be switched off, so both sides damp); dt = 1e-5 s;
2000 timed steps.

The bed: jittered body-centred layers (seeded), settled for --settle steps (cached in
benchmarks/.cache/, so later runs time the same bed). Prints particle-steps/s (wall clock), per
thread, bytes per particle, and the sha256 of the final positions and velocities in particle-id
order (equal for any thread count). When `liggghts` is on PATH (Debian package liggghts), the peer
decks run on the same machine and the ratio is printed.

    python benchmarks/dem_throughput.py [--threads N] [--steps 2000] [--settle 3000] [--json] [--peer]
        [--same-bed]   LIGGGHTS on our settled bed written as its data file (in.bench-data), not its own
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import platform
import re
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from discforce.dem.engine import STEEL, BadCheckpointError, Shape, World

HERE = Path(__file__).resolve().parent
CACHE = HERE / ".cache"
PEERS = HERE.parent.parent / "shared" / "peers"
LX, LY, LZ, R = 1.0, 0.5, 1.0, 0.010


def build(n_max: int, seed: int = 12345) -> World:
    soil = {"density": 2600.0, "shear_modulus": 5e7, "poisson": 0.3, "yield_strength": 1e7}
    steel = {"density": 7861.0, "shear_modulus": 7.9e10, "poisson": 0.3, "yield_strength": 1e7}
    ss = {"e": 0.1, "mu": 0.7, "mu_r": 0.28, "cohesion": 9000.0, "n_k": 1.0, "n_c": 1.0}
    sw = {"e": 0.1, "mu": 0.5, "mu_r": 0.05, "cohesion": 3700.0, "n_k": 1.0, "n_c": 1.0}
    w = World([soil, steel], [(0, 0, ss), (0, 1, sw), (1, 1, sw)], (0.0, 0.0, -9.81),
              (-0.05, -0.05, -0.05), (LX + 0.05, LY + 0.05, LZ))
    for point, normal in [((0, 0, 0), (0, 0, 1)), ((0, 0, 0), (1, 0, 0)), ((0, 0, 0), (0, 1, 0)),
                          ((LX, LY, 0), (-1, 0, 0)), ((LX, LY, 0), (0, -1, 0))]:
        w.add_body(Shape.plane(point, normal), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), STEEL, {"kind": "fixed"})
    rng = np.random.default_rng(seed)
    a = 2.3 * R  # square lattice spacing; odd layers shifted by a/2 into the hollows
    pts = []
    k = 0
    while sum(len(p) for p in pts) < n_max:
        off = 0.5 * a if k % 2 else 0.0
        nx, ny = int((LX - 2 * R - off) / a) + 1, int((LY - 2 * R - off) / a) + 1
        i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
        layer = np.column_stack([R + 2e-4 + off + a * i.ravel(), R + 2e-4 + off + a * j.ravel(),
                                 np.full(i.size, R + 2e-4 + 1.17 * R * k)])
        pts.append(layer)
        k += 1
    pos = np.concatenate(pts)[:n_max]
    pos += 3e-4 * (rng.random(pos.shape) - 0.5)
    vel = 0.05 * (rng.random(pos.shape) - 0.5)
    n = len(pos)
    w.add_particles(pos, np.full(n, R), np.zeros(n, dtype=np.uint16), vel)
    return w


def state_sha256(w: World) -> str:
    order = np.argsort(w.ids())
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(w.positions()[order]).tobytes())
    h.update(np.ascontiguousarray(w.velocities()[order]).tobytes())
    return h.hexdigest()


def peer(threads: int, steps: int) -> dict | None:
    exe = shutil.which("liggghts")
    if exe is None or not PEERS.is_dir():
        return None
    CACHE.mkdir(exist_ok=True)
    bed = CACHE / "bed50k.restart"
    mpirun = ["mpirun", "--allow-run-as-root", "-np", str(threads)] if shutil.which("mpirun") else []
    with tempfile.TemporaryDirectory() as d:
        for f in PEERS.glob("*"):
            shutil.copy(f, d)
        if not bed.exists():
            subprocess.run(mpirun + [exe, "-in", "in.settle", "-var", "lz", "1.45", "-var", "fillz", "1.40",
                                     "-var", "vfrac", "0.30", "-var", "nsteps", "60000", "-var", "out", str(bed)],
                           cwd=d, check=True, capture_output=True)
        out = subprocess.run(mpirun + [exe, "-in", "in.bench", "-var", "bed", str(bed), "-var", "nsteps", str(steps)],
                             cwd=d, check=True, capture_output=True, text=True).stdout
    loop = re.search(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", out)
    if not loop:
        return None
    t, procs, st, atoms = float(loop[1]), int(loop[2]), int(loop[3]), int(loop[4])
    return {"particle_steps_per_s": atoms * st / t, "procs": procs, "particles": atoms, "steps": st}


SKIN_FRACTION = 0.15  # the engine's default Verlet skin over the smallest radius (crates/dem/src/state/mod.rs)
PEER_SKIN = 0.003  # m, `neighbor 0.003 bin` in shared/peers/in.bench-data


def pairs_per_particle(pos: np.ndarray, radius: float, skin: float) -> float:
    """Pairs with a gap below ``skin`` (what a Verlet list with that skin holds; 0: touching pairs) per
    particle, from the positions alone (scipy's KD-tree), so both engines are counted alike."""
    from scipy.spatial import cKDTree

    return 2.0 * len(cKDTree(pos).query_pairs(2.0 * radius + skin)) / len(pos)


def write_peer_data(path: Path, w: World) -> None:
    """The bed as a LIGGGHTS data file (atom-ID type diameter density x y z; Velocities), box = the walls."""
    order = np.argsort(w.ids())
    pos, vel, rad, ids = w.positions()[order], w.velocities()[order], w.radii()[order], w.ids()[order]
    lines = ["LIGGGHTS data file: a discforce bed (benchmarks/dem_throughput.py)", "",
             f"{len(ids)} atoms", "2 atom types", "",
             f"0.0 {LX!r} xlo xhi", f"0.0 {LY!r} ylo yhi", f"0.0 {LZ!r} zlo zhi", "", "Atoms", ""]
    def f(v) -> str:
        return repr(float(v))  # full round-trip precision

    lines += [f"{int(i) + 1} 1 {f(2.0 * r)} 2600.0 {f(x)} {f(y)} {f(z)}" for i, r, (x, y, z) in zip(ids, rad, pos)]
    lines += ["", "Velocities", ""]
    lines += [f"{int(i) + 1} {f(vx)} {f(vy)} {f(vz)} 0.0 0.0 0.0" for i, (vx, vy, vz) in zip(ids, vel)]
    path.write_text("\n".join(lines) + "\n")


def peer_same_bed(w: World, threads: int, steps: int) -> dict | None:
    """LIGGGHTS on the identical particles (in.bench-data). The data file carries positions and
    velocities, not the contacts' history, so the peer starts with fresh tangential springs."""
    exe = shutil.which("liggghts")
    if exe is None or not PEERS.is_dir():
        return None
    mpirun = ["mpirun", "--allow-run-as-root", "-np", str(threads)] if shutil.which("mpirun") else []
    with tempfile.TemporaryDirectory() as d:
        for f in PEERS.glob("*"):
            shutil.copy(f, d)
        write_peer_data(Path(d) / "bed.data", w)
        out = subprocess.run(mpirun + [exe, "-in", "in.bench-data", "-var", "bed", "bed.data", "-var", "nsteps",
                                       str(steps)], cwd=d, check=True, capture_output=True, text=True).stdout
    loops = re.findall(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", out)
    neighs = re.findall(r"Ave neighs/atom = ([0-9.eE+-]+)", out)
    if not loops:
        return None
    t, procs, st, atoms = float(loops[-1][0]), int(loops[-1][1]), int(loops[-1][2]), int(loops[-1][3])
    return {"particle_steps_per_s": atoms * st / t, "procs": procs, "particles": atoms, "steps": st,
            "neighbour_pairs_per_particle": float(neighs[-1]) if neighs else None}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--settle", type=int, default=3000)
    ap.add_argument("--n", type=int, default=49392)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--peer", action="store_true", help="also run LIGGGHTS when installed (default: when installed)")
    ap.add_argument("--no-peer", action="store_true")
    ap.add_argument("--same-bed", action="store_true", help="run LIGGGHTS on our settled bed (written as its data "
                    "file) instead of its own; pairs per particle for each")
    args = ap.parse_args()

    CACHE.mkdir(exist_ok=True)
    w = build(args.n)
    cached = CACHE / f"bed-{args.n}-{args.settle}.bin"
    if cached.exists():
        try:
            w = World.from_checkpoint(str(cached), w.shapes())
        except BadCheckpointError:  # written by an engine of another checkpoint format: settle again
            cached.unlink()
    w.set_threads(args.threads)
    w.set_time_step(1e-5)
    if not cached.exists():
        w.step(args.settle)
        w.save_checkpoint(str(cached))
    n = w.n_particles
    start = w.positions().copy()
    same_bed_peer = peer_same_bed(w, args.threads, args.steps) if (args.same_bed and not args.no_peer) else None
    t0 = time.perf_counter()
    w.step(args.steps)
    wall = time.perf_counter() - t0
    rate = n * args.steps / wall
    res = {
        "particle_steps_per_s": rate, "per_thread": rate / args.threads, "threads": args.threads,
        "particles": n, "steps": args.steps, "wall_s": wall, "bytes_per_particle": w.bytes_per_particle(),
        "state_sha256": state_sha256(w),
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores",
    }
    res["contacts_per_particle"] = pairs_per_particle(start, R, 0.0)
    res["neighbour_pairs_per_particle"] = pairs_per_particle(start, R, SKIN_FRACTION * R)
    if same_bed_peer:
        p = same_bed_peer
        p["bed"] = "identical (our settled bed as its data file)"
        # the peer's list over the same positions, counted like ours (its log's figure is a half list per rank)
        p["neighbour_pairs_per_particle_counted"] = pairs_per_particle(start, R, PEER_SKIN)
        res["liggghts"] = p
        res["ratio_to_liggghts"] = rate / p["particle_steps_per_s"]
    elif not args.no_peer:
        p = peer(args.threads, args.steps)
        if p:
            res["liggghts"] = p
            res["ratio_to_liggghts"] = rate / p["particle_steps_per_s"]
    if args.json:
        print(json.dumps(res, indent=2))
        return
    print(f"{n} particles, {args.threads} thread(s), {args.steps} steps in {wall:.2f} s")
    print(f"  {rate:.3e} particle-steps/s ({rate / args.threads:.3e} per thread)")
    print(f"  {res['bytes_per_particle']:.0f} bytes per particle; state sha256 {res['state_sha256'][:16]}...")
    if "liggghts" in res:
        print(f"  LIGGGHTS 3.8: {res['liggghts']['particle_steps_per_s']:.3e} particle-steps/s on "
              f"{res['liggghts']['procs']} rank(s): ratio {res['ratio_to_liggghts']:.2f}")
    print(f"  pairs per particle: touching {res['contacts_per_particle']:.2f}, in our Verlet list "
          f"{res['neighbour_pairs_per_particle']:.2f}" + (
              f", in LIGGGHTS' (skin {PEER_SKIN * 1e3:g} mm) {res['liggghts']['neighbour_pairs_per_particle_counted']:.2f}"
              if "neighbour_pairs_per_particle_counted" in res.get("liggghts", {}) else ""))


if __name__ == "__main__":
    main()
