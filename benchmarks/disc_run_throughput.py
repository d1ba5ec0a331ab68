"""Throughput of a real disc run against the engine's standard bed benchmark, in the same call.

The run: ``examples/paper/quick/sweep45-tilt0.toml`` (the widest push at the quick scale, about 2,850
spheres of 15 mm) on a prepared quick bed, through :func:`discforce.dem.scenarios.disc_run.start_run`,
the same call as ``discforce dem run`` (force rows, snapshots, checkpoints, summary included). The bed is
prepared once from ``examples/paper/quick/bed.toml`` and cached in ``benchmarks/.cache/quick-bed``.

The reference: ``benchmarks/dem_throughput.py``'s standard bed (about 49,000 settled spheres of 10 mm,
its builder and cached bed) stepped ``--bed-steps`` steps with the same number of threads.

Keys: ``run_particle_steps_per_s`` (particle-steps the run computed over its wall time from the call to
the summary; with ``--window auto`` only active particles count), ``bed_particle_steps_per_s``,
``efficiency`` = their ratio. Also the run's engine-only rate (wall time inside ``World.step``), the
wall and CPU times (user, system), voluntary context switches per step, and the rates per CPU-second
(``cpu_efficiency``: on a machine shared with other work the wall-clock figures follow the load; the
CPU figures much less, though they do not see threads that wait). ``load_average`` is the machine's
one-minute load when the call ends.

    python benchmarks/disc_run_throughput.py [--threads 2] [--json] [--config FILE] [--window auto|off]
                                             [--bed-steps 2000] [--runs 1]
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import resource
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
CACHE = HERE / ".cache"
QUICK = ROOT / "examples" / "paper" / "quick"


def _standard_bed_module():
    spec = importlib.util.spec_from_file_location("dem_throughput", HERE / "dem_throughput.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _cpu() -> tuple[float, float, int]:
    """User and system CPU seconds and voluntary context switches of this process so far."""
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime, r.ru_stime, r.ru_nvcsw


def _usage(before, after, wall: float, particle_steps: int, steps: int) -> dict:
    user, system, switches = (b - a for a, b in zip(before, after))
    return {"wall_s": wall, "user_s": user, "system_s": system, "context_switches_per_step": switches / steps,
            "particle_steps_per_s": particle_steps / wall,
            "particle_steps_per_cpu_s": particle_steps / (user + system) if user + system > 0 else 0.0}


def quick_bed(threads: int) -> Path:
    """The quick scale's bed, prepared once (benchmarks/.cache/quick-bed)."""
    from discforce.config.dem import load_scenario
    from discforce.dem.scenarios.bed import Bed, prepare_bed

    from discforce.dem.engine import BadCheckpointError

    folder = CACHE / "quick-bed"
    if (folder / "bed.json").is_file() and (folder / "bed.bin").is_file():
        try:
            Bed.load(folder).world(1)
            return folder
        except BadCheckpointError:  # written by another version of the engine: prepare it again
            pass
    cfg = load_scenario(QUICK / "bed.toml")
    with tempfile.TemporaryDirectory() as work:
        prepare_bed(cfg, work, save_to=folder)
    Bed.load(folder)
    return folder


def time_run(config: Path, bed: Path, threads: int, window: str | None) -> dict:
    """One disc run on the bed in a temporary folder: wall, CPU and particle-steps."""
    from discforce.dem.scenarios.disc_run import start_run

    kw = {} if window is None else {"window": window}
    with tempfile.TemporaryDirectory() as d:
        c0 = _cpu()
        t0 = time.perf_counter()
        s = start_run(config, Path(d) / "run", bed=bed, show=False, **kw)
        wall = time.perf_counter() - t0
        c1 = _cpu()
    particle_steps = int(s["particle_steps"])
    out = {"steps": int(s["steps"]), "particles": int(s["particles"]), "particle_steps": particle_steps,
           "active_particles_mean": s["active_particles_mean"],
           **_usage(c0, c1, wall, particle_steps, int(s["steps"])),
           "engine_s": s["timing"]["engine_s"],
           "engine_particle_steps_per_s": particle_steps / s["timing"]["engine_s"],
           "window": (s.get("travelling_window") or {"mode": "off"})["mode"]}
    return out


def time_bed(threads: int, steps: int, settle: int = 3000, n: int = 49392) -> dict:
    """dem_throughput.py's standard bed, ``steps`` steps (its cached settled bed)."""
    from discforce.dem.engine import BadCheckpointError, World

    mod = _standard_bed_module()
    CACHE.mkdir(exist_ok=True)
    w = mod.build(n)
    cached = CACHE / f"bed-{n}-{settle}.bin"
    if cached.exists():
        try:
            w = World.from_checkpoint(str(cached), w.shapes())
        except BadCheckpointError:  # written by another version of the engine: settle it again
            cached.unlink()
    w.set_threads(threads)
    w.set_time_step(1e-5)
    if not cached.exists():
        w.step(settle)
        w.save_checkpoint(str(cached))
    c0 = _cpu()
    t0 = time.perf_counter()
    w.step(steps)
    wall = time.perf_counter() - t0
    c1 = _cpu()
    return {"steps": steps, "particles": w.n_particles, **_usage(c0, c1, wall, w.n_particles * steps, steps)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--config", type=Path, default=QUICK / "sweep45-tilt0.toml")
    ap.add_argument("--window", choices=("auto", "off"), default=None,
                    help="the run's window (default: the config's)")
    ap.add_argument("--bed-steps", type=int, default=2000)
    ap.add_argument("--runs", type=int, default=1, help="repeat run and reference, keep the fastest of each")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()

    from discforce.dem.runner import THREADS_ENV

    os.environ[THREADS_ENV] = str(args.threads)
    bed = quick_bed(args.threads)
    runs, refs = [], []
    for _ in range(max(1, args.runs)):  # interleaved, so that both see the same machine load
        runs.append(time_run(args.config, bed, args.threads, args.window))
        refs.append(time_bed(args.threads, args.bed_steps))
    run = max(runs, key=lambda r: r["particle_steps_per_s"])
    ref = max(refs, key=lambda r: r["particle_steps_per_s"])
    res = {
        "run_particle_steps_per_s": run["particle_steps_per_s"],
        "bed_particle_steps_per_s": ref["particle_steps_per_s"],
        "efficiency": run["particle_steps_per_s"] / ref["particle_steps_per_s"],
        # per CPU-second: less sensitive to other processes on a shared machine, blind to idle threads
        "cpu_efficiency": run["particle_steps_per_cpu_s"] / ref["particle_steps_per_cpu_s"],
        "threads": args.threads, "config": str(args.config.relative_to(ROOT) if args.config.is_relative_to(ROOT)
                                               else args.config),
        "run": run, "bed": ref,
        "load_average": os.getloadavg()[0],
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores",
    }
    if args.json:
        print(json.dumps(res, indent=2))
        return
    print(f"disc run {res['config']}: {run['particles']} particles x {run['steps']} steps in {run['wall_s']:.1f} s "
          f"wall (user {run['user_s']:.1f} s, system {run['system_s']:.1f} s)")
    print(f"  {run['particle_steps_per_s']:.3e} particle-steps/s"
          + (f" (engine alone {run['engine_particle_steps_per_s']:.3e})" if "engine_s" in run else ""))
    print(f"standard bed: {ref['particles']} particles x {ref['steps']} steps in {ref['wall_s']:.1f} s: "
          f"{ref['particle_steps_per_s']:.3e} particle-steps/s")
    print(f"efficiency {res['efficiency']:.3f} (per CPU-second {res['cpu_efficiency']:.3f}) on {args.threads} "
          f"thread(s); load average {res['load_average']:.1f}")


if __name__ == "__main__":
    sys.exit(main())
