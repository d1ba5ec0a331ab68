"""Speed of the semi-analytical model.

Prints:

* one scalar prediction (curved factors cached, as in any session that runs more than one setting) and
  the first one (factors solved);
* the vectorised prediction over arrays of settings (``predict_many``): settings per second in paper
  mode and in full mode at given rpm (``vectorised_settings_per_s``, ``vectorised_full_settings_per_s``),
  and with the rpm from the torque balance (``vectorised_paper_free_rpm_settings_per_s``,
  ``vectorised_full_free_rpm_settings_per_s``; the latter also as the first call of a fresh process,
  ``..._fresh_process_settings_per_s``, as a study's first block meets it: the memory allocator not yet
  grown by earlier big arrays, so the work arrays cost page faults); the settings are
  random sweeps (1-90 deg), tilts (-20-40 deg), depths (40-90 mm) and speeds (1-3 m/s), so the curved
  factors are interpolated over the tilts (the table's build is timed apart);
* ``discforce paper`` from a cold start: a fresh process, median of ``--runs``, with the curved-factor
  file cache filled by an earlier run (``paper_cold_start_s``) and with an empty one
  (``paper_cold_start_no_cache_s``): wall time, and the process's CPU time (``..._cpu_s``; on a shared
  machine the wall time also counts the waits for a core).

    python benchmarks/analytical_speed.py [--json] [--settings 20000]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time


def _rate(fn, n, repeat=3):
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return n / best, best


def _paper_wall(runs: int, cache_dir: str | None) -> tuple[float, float]:
    """Median wall time and median CPU time (user + system of the child process) of ``discforce paper``.

    On a shared machine the wall time includes waiting for a core; the CPU time does not."""
    import resource

    env = os.environ | {"MPLBACKEND": "Agg"}
    if cache_dir is not None:
        env["DISCFORCE_CACHE_DIR"] = cache_dir
    walls, cpus = [], []
    for _ in range(runs):
        with tempfile.TemporaryDirectory() as d:
            if cache_dir is None:  # an empty cache each time
                env["DISCFORCE_CACHE_DIR"] = os.path.join(d, "cache")
            r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "discforce.cli", "paper", "--out", os.path.join(d, "out")],
                           check=True, capture_output=True, env=env)
            walls.append(time.perf_counter() - t0)
            r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpus.append(r1.ru_utime - r0.ru_utime + r1.ru_stime - r0.ru_stime)
    return statistics.median(walls), statistics.median(cpus)


_FRESH = """
import sys, time
import numpy as np
from discforce.analytical import Options, predict_many
from discforce.analytical.factor_table import factor_arrays
from discforce.analytical.presets import soil_preset
n, m = int(sys.argv[1]), int(sys.argv[2])
rng = np.random.default_rng(0)
sweep, tilt = rng.uniform(1, 90, n)[:m], rng.uniform(-20, 40, n)[:m]
depth, speed = rng.uniform(0.04, 0.09, n)[:m], rng.uniform(1.0, 3.0, n)[:m]
soil = soil_preset("sandy-loam-ttt")
factor_arrays(np.full(m, soil.phi), np.full(m, soil.delta), np.radians(90 - tilt))  # the table, timed apart
t0 = time.perf_counter()
predict_many(sweep, tilt, depth, speed, predict_rotation=True, soil=soil, options=Options(mode="full"))
print(m / (time.perf_counter() - t0))
"""


def _fresh_full_free(n: int, m: int, runs: int) -> float:
    """Median settings/s of full mode with the rpm from the torque balance, the first call of a fresh process
    (the same m settings as in this process)."""
    rates = [float(subprocess.run([sys.executable, "-c", _FRESH, str(n), str(m)], check=True, capture_output=True,
                                  text=True).stdout) for _ in range(runs)]
    return statistics.median(rates)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--repeat", type=int, default=200, help="scalar predictions timed")
    ap.add_argument("--settings", type=int, default=20000, help="settings per vectorised call")
    ap.add_argument("--runs", type=int, default=3, help="cold starts of discforce paper (median)")
    args = ap.parse_args()

    import numpy as np

    from discforce.analytical import Operation, Options, predict, predict_many
    from discforce.analytical.factor_table import factor_arrays

    op, opts = Operation(sweep=26, tilt=20), Options(factors="curved")
    t0 = time.perf_counter()
    predict(op, options=opts)
    first = time.perf_counter() - t0
    times = []
    for i in range(args.repeat):
        o = Operation(sweep=26, tilt=20, rpm=20 + 1e-3 * i)  # new rpm each time: nothing but factors cached
        t0 = time.perf_counter()
        predict(o, options=opts)
        times.append(time.perf_counter() - t0)
    median = statistics.median(times)

    n = args.settings
    rng = np.random.default_rng(0)
    sweep = rng.uniform(1, 90, n)
    tilt = rng.uniform(-20, 40, n)
    depth = rng.uniform(0.04, 0.09, n)
    speed = rng.uniform(1.0, 3.0, n)
    rpm = rng.uniform(5, 40, n)
    from discforce.analytical.presets import soil_preset

    soil = soil_preset("sandy-loam-ttt")
    t0 = time.perf_counter()
    factor_arrays(np.full(n, soil.phi), np.full(n, soil.delta), np.radians(90 - tilt))  # builds the table
    table_s = time.perf_counter() - t0
    paper = Options()
    full = Options(mode="full")
    res_paper, _ = _rate(lambda: predict_many(sweep, tilt, depth, speed, rpm=rpm, soil=soil, options=paper), n)
    res_full, _ = _rate(lambda: predict_many(sweep, tilt, depth, speed, rpm=rpm, soil=soil, options=full), n)
    # the rpm from the torque balance: all settings in paper mode, a tenth of them in full mode
    # (each full-mode setting costs about ten evaluations of the model)
    res_pfree, _ = _rate(lambda: predict_many(sweep, tilt, depth, speed, predict_rotation=True, soil=soil,
                                              options=paper), n)
    m = max(n // 10, 100)
    res_free, _ = _rate(lambda: predict_many(sweep[:m], tilt[:m], depth[:m], speed[:m], predict_rotation=True,
                                             soil=soil, options=full), m, repeat=2)

    res_fresh = _fresh_full_free(n, m, args.runs)

    with tempfile.TemporaryDirectory() as cache:
        subprocess.run([sys.executable, "-m", "discforce.cli", "paper", "--out", os.path.join(cache, "warm")],
                       check=True, capture_output=True, env=os.environ | {"DISCFORCE_CACHE_DIR": cache,
                                                                          "MPLBACKEND": "Agg"})
        warm, warm_cpu = _paper_wall(args.runs, cache)
    cold, cold_cpu = _paper_wall(args.runs, None)

    res = {
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores",
        "load_average_1min": os.getloadavg()[0] if hasattr(os, "getloadavg") else None,
        "predict_curved_cached_ms": 1e3 * median, "predict_curved_first_ms": 1e3 * first,
        "vectorised_settings": n,
        "vectorised_settings_per_s": res_paper,
        "vectorised_full_settings_per_s": res_full,
        "vectorised_full_free_rpm_settings_per_s": res_free,
        "vectorised_paper_free_rpm_settings_per_s": res_pfree,
        "vectorised_full_free_rpm_settings": m,
        "vectorised_full_free_rpm_fresh_process_settings_per_s": res_fresh,
        "factor_table_build_s": table_s,
        "paper_cold_start_s": warm, "paper_cold_start_cpu_s": warm_cpu,
        "paper_cold_start_no_cache_s": cold, "paper_cold_start_no_cache_cpu_s": cold_cpu,
        "targets": {"predict_ms": 5.0, "vectorised_settings_per_s": 10000,
                    "vectorised_paper_free_rpm_settings_per_s": 10000, "paper_s": 2.0},
    }
    if args.json:
        print(json.dumps(res, indent=2))
        return
    print(f"machine: {res['machine']}, load average {res['load_average_1min']}")
    print(f"one prediction, curved factors cached : {res['predict_curved_cached_ms']:.2f} ms (target < 5 ms)")
    print(f"first prediction (factors solved)     : {res['predict_curved_first_ms']:.1f} ms")
    print(f"vectorised, paper mode, given rpm     : {res_paper:,.0f} settings/s over {n} (target >= 10,000)")
    print(f"vectorised, full mode, given rpm      : {res_full:,.0f} settings/s")
    print(f"vectorised, paper mode, free rpm      : {res_pfree:,.0f} settings/s over {n} (torque balance; "
          f"target >= 10,000)")
    print(f"vectorised, full mode, free rpm       : {res_free:,.0f} settings/s over {m} (torque balance); "
          f"{res_fresh:,.0f} as a fresh process's first call")
    print(f"factor table over the tilts (once)    : {table_s:.2f} s")
    print(f"discforce paper, cold start           : {warm:.2f} s wall, {warm_cpu:.2f} s CPU with the factor cache "
          f"filled (target < 2 s); {cold:.2f} s wall, {cold_cpu:.2f} s CPU with an empty one")


if __name__ == "__main__":
    main()
