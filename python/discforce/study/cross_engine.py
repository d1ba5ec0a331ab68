"""One bed and one disc on both engines: our engine and LIGGGHTS 3.8, relaxed alike, forces side by side.

The bed is prepared once, by our engine (fill, settle, plate compaction, release, relax). Its contacts
then carry plastic overlaps (a residual overlap U_0 per contact, mean overlap about 0.4 r_eq on the
quick bed) that a LIGGGHTS data file cannot carry. Rather than give only LIGGGHTS a bed without that
history, **both engines start from the same exported particles with no contact history**:

* LIGGGHTS reads them from ``bed.data`` and relaxes for ``relax_time`` (:mod:`discforce.study.liggghts_run`);
* our engine (:func:`relax_like_liggghts`) builds a fresh world from the same positions, radii and ids
  (at rest, every contact new) and relaxes for as many steps of the same time step.

In both, the first step puts each contact on the loading branch K1 U_n, the next on its unloading branch
with U_0 = U_n (1 - e^2); the bed springs back by about e^2 of its overlaps and settles. Both measure the
surface's rise by the same rule (the mass-weighted mean centre height of the same top-layer particles)
and raise the disc's planned centre by it. Then the disc runs through each bed, and each run is summarised
by the same function; the steady means are compared with their standard errors.

**Standard error** of a steady mean: batch means (:func:`batch_standard_error`), the window's samples cut
into 10 consecutive batches; sd(batch means) / sqrt(10). Force samples 1 ms apart are strongly
correlated, so sd / sqrt(n) of the raw samples would understate it.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from discforce.config.dem import DiscRunConfig
from discforce.dem.runner import RunFolder
from discforce.dem.engine import SOIL, STEEL
from discforce.dem.scenarios.bed import PLATE_MATERIAL, Bed, bed_report, bed_world, save_bed
from discforce.dem.scenarios.disc_run import load_run_config, start_run
from discforce.io.tables import read_forces
from discforce.study.liggghts_run import RELAX_TIME, start_liggghts_run, top_layer

__all__ = ["relax_like_liggghts", "batch_standard_error", "compare_runs", "cross_engine_check", "N_BATCHES"]

N_BATCHES = 10  # batches of a steady window for its standard error (choice: module notes)


def _top_mean(world, ids_top: np.ndarray) -> float:
    ids, pos, r = world.ids(), world.positions(), world.radii()
    sel = np.isin(ids, ids_top)
    m = r[sel] ** 3
    return float((pos[sel, 2] * m).sum() / m.sum())


def relax_like_liggghts(bed: Bed, cfg: DiscRunConfig, out: str | Path, relax_time: float = RELAX_TIME,
                        threads: int | None = None) -> Bed:
    """The bed's particles in a fresh world of our engine (no contact history, at rest), relaxed for
    ``relax_time`` with the run's time step, saved as a bed in ``out`` whose surface height is the
    exported one plus the top layer's rise (module notes)."""
    old = bed.world(1)
    dt = float(cfg.time_step) if cfg.time_step is not None else cfg.time_step_factor * old.stability_limit()
    order = np.argsort(old.ids())
    ids, pos, r = old.ids()[order], old.positions()[order], old.radii()[order]
    layout = bed.layout
    w = bed_world(bed.config, layout)
    if threads:
        w.set_threads(int(threads))
    shape, where = layout.container()
    w.add_body(shape, where, (1.0, 0.0, 0.0, 0.0), STEEL, {"kind": "fixed"})
    w.add_body(layout.plate(), layout.park_position(), (1.0, 0.0, 0.0, 0.0), PLATE_MATERIAL, {"kind": "fixed"})
    new_ids = np.asarray(w.add_particles(pos, r, np.full(r.size, SOIL, dtype=np.uint16)))
    if not np.array_equal(new_ids, ids):
        raise RuntimeError("the fresh world numbered the particles differently from the bed")
    w.set_time_step(dt)
    z_top, xr, yr = top_layer(pos, r, bed.surface_height, layout)
    in_top = (pos[:, 0] >= xr[0]) & (pos[:, 0] <= xr[1]) & (pos[:, 1] >= yr[0]) & (pos[:, 1] <= yr[1]) & \
        (pos[:, 2] > z_top)
    top_ids = ids[in_top]
    z0 = _top_mean(w, top_ids)
    n = max(1, int(round(relax_time / dt)))
    w.step(n, None, n)
    rise = _top_mean(w, top_ids) - z0
    report = bed_report(w, bed.config, layout)
    report.update(surface_height_m=bed.surface_height + rise, surface_rule="exported surface + top-layer rise",
                  relax_time_s=relax_time, relax_rise_m=rise, exported_surface_height_m=bed.surface_height,
                  exported_mean_overlap_ratio=bed.report.get("mean_overlap_ratio"))
    return save_bed(w, bed.config, layout, report, out)


def batch_standard_error(y: np.ndarray, n_batches: int = N_BATCHES) -> float:
    """sd of the means of ``n_batches`` consecutive batches over sqrt(n_batches) (module notes)."""
    y = np.asarray(y, dtype=float)
    k = y.size // n_batches
    if k < 1:
        return math.nan
    means = y[: k * n_batches].reshape(n_batches, k).mean(axis=1)
    return float(means.std(ddof=1) / math.sqrt(n_batches))


def _steady(folder: Path) -> dict[str, Any]:
    s = json.loads((folder / "summary.json").read_text())
    rec = read_forces(folder / "forces.csv")
    t0, t1 = s["window_s"]
    m = (rec["time_s"] >= t0) & (rec["time_s"] <= t1)
    out = {"window_s": s["window_s"], "window_source": s["window_source"], "samples": int(m.sum())}
    for k in ("draught_N", "vertical_N", "side_N"):
        out[k] = float(rec[k][m].mean())
        out[k.replace("_N", "_se_N")] = batch_standard_error(rec[k][m])
        out[k.replace("_N", "_sd_N")] = float(rec[k][m].std(ddof=1))
    out["furrow_depth_m"] = s["furrow"]["depth_m"]
    return out


def _in_x(folder: Path, x_range: tuple[float, float]) -> dict[str, float]:
    rec = read_forces(folder / "forces.csv")
    m = (rec["x_m"] >= x_range[0]) & (rec["x_m"] <= x_range[1])
    out: dict[str, float] = {"samples": int(m.sum())}
    for k in ("draught_N", "vertical_N", "side_N"):
        out[k] = float(rec[k][m].mean())
        out[k.replace("_N", "_se_N")] = batch_standard_error(rec[k][m])
    return out


def _differences(a: dict[str, Any], b: dict[str, Any]) -> dict[str, Any]:
    diff = {}
    for k in ("draught", "vertical", "side"):
        d = b[f"{k}_N"] - a[f"{k}_N"]
        se = math.hypot(a[f"{k}_se_N"], b[f"{k}_se_N"])
        diff[k] = {"liggghts_minus_discforce_N": d, "relative": d / a[f"{k}_N"] if a[f"{k}_N"] else math.nan,
                   "se_N": se, "in_se": d / se if se > 0 else math.nan}
    return diff


def compare_runs(ours: str | Path, theirs: str | Path) -> dict[str, Any]:
    """Steady means, standard errors and their differences for two finished run folders: each over its own
    summary window, and both over the stretch of travel (disc centre x) common to the two windows."""
    ours, theirs = Path(ours), Path(theirs)
    a, b = _steady(ours), _steady(theirs)
    xa = json.loads((ours / "summary.json").read_text())["window_x_m"]
    xb = json.loads((theirs / "summary.json").read_text())["window_x_m"]
    common = (max(xa[0], xb[0]), min(xa[1], xb[1]))
    out = {"discforce": a, "liggghts": b, "difference": _differences(a, b)}
    if common[1] > common[0]:
        ca, cb = _in_x(ours, common), _in_x(theirs, common)
        out["common_window"] = {"x_m": list(common), "discforce": ca, "liggghts": cb,
                                "difference": _differences(ca, cb)}
    return out


def cross_engine_check(run_config: str | Path, bed_dir: str | Path, out: str | Path, *, np_: int = 2,
                       relax_time: float = RELAX_TIME, show: bool = True) -> dict[str, Any]:
    """Both engines on the saved bed ``bed_dir`` with the disc of ``run_config`` (module notes); writes
    ``out/comparison.json`` and ``out/forces.png``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    bed = Bed.load(bed_dir)
    lg_dir, our_dir, relaxed = out / "liggghts-run", out / "discforce-run", out / "bed-relaxed"
    start_liggghts_run(run_config, lg_dir, np_=np_, bed=bed_dir, overwrite=True, show=show,
                       relax_time=relax_time)
    cfg = load_run_config(RunFolder(lg_dir))
    relax_like_liggghts(bed, cfg, relaxed, relax_time=relax_time)
    start_run(run_config, our_dir, bed=relaxed, overwrite=True, show=show)
    result = compare_runs(our_dir, lg_dir)
    result["bed"] = {"particles": bed.report["particles"], "bulk_density_kg_m3": bed.report["bulk_density_kg_m3"],
                     "mean_overlap_ratio": bed.report.get("mean_overlap_ratio"),
                     "relax_time_s": relax_time,
                     "rise_discforce_m": json.loads((relaxed / "bed.json").read_text())["report"]["relax_rise_m"],
                     "rise_liggghts_m": json.loads((lg_dir / "run.json").read_text())["relax_rise_m"]}
    (out / "comparison.json").write_text(json.dumps(result, indent=2) + "\n")
    _figure(our_dir, lg_dir, out / "forces.png")
    return result


def _figure(ours: Path, theirs: Path, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
    fig.subplots_adjust(left=0.12, right=0.97, top=0.95, bottom=0.08, hspace=0.12)
    for folder, label in ((ours, "discforce"), (theirs, "LIGGGHTS 3.8")):
        rec = read_forces(folder / "forces.csv")
        s = json.loads((folder / "summary.json").read_text())
        for ax, k in zip(axes, ("draught_N", "vertical_N", "side_N")):
            line, = ax.plot(rec["x_m"], rec[k], lw=0.6, label=label)
            m = (rec["time_s"] >= s["window_s"][0]) & (rec["time_s"] <= s["window_s"][1])
            ax.hlines(s[k], rec["x_m"][m][0], rec["x_m"][m][-1], color=line.get_color(), lw=2)
            ax.set_ylabel(k)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("disc centre x (m)")
    fig.savefig(path, dpi=120)
    plt.close(fig)
