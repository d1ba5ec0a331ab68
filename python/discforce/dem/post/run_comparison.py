"""Two disc runs' mean forces over the same stretch of travel, and whether they differ.

Two runs of one setting that differ in a numerical choice (the travelling window's margins, the time
step, the engine) are compared where both are fully engaged: the stretch of disc travel x (the disc
centre's position along the bin) that lies inside both runs' engaged records
(:func:`~discforce.dem.post.steady_state.engaged_mask` with each run's bed, footprint and margin). Over
it, for each force component, the mean of each run, its standard error from the record's
autocorrelation (:func:`~discforce.dem.post.steady_state.autocorrelated_standard_error`), the difference
b - a, the combined standard error sqrt(se_a^2 + se_b^2) and the difference in those units: below 2, the
runs do not differ at the records' own precision.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from discforce.dem.post.steady_state import autocorrelated_standard_error, engaged_mask

__all__ = ["ComponentComparison", "RunComparison", "compare_records", "compare_runs"]

COMPONENTS = ("draught_N", "vertical_N", "side_N")


@dataclass(frozen=True)
class ComponentComparison:
    mean_a: float
    se_a: float
    mean_b: float
    se_b: float
    difference: float
    combined_se: float
    difference_in_se: float
    relative_difference: float


@dataclass(frozen=True)
class RunComparison:
    """The common stretch of travel [m], its samples in each run, and the comparison per component."""

    x_range_m: tuple[float, float]
    samples: tuple[int, int]
    components: dict[str, ComponentComparison]

    def as_dict(self) -> dict:
        return asdict(self)


def compare_records(x_a: np.ndarray, rec_a: dict, engaged_a: np.ndarray, x_b: np.ndarray, rec_b: dict,
                    engaged_b: np.ndarray) -> RunComparison:
    """Compare two force records (column arrays, disc positions x and engaged masks) over their common
    engaged stretch (module notes)."""
    lo = max(float(x_a[engaged_a].min()), float(x_b[engaged_b].min()))
    hi = min(float(x_a[engaged_a].max()), float(x_b[engaged_b].max()))
    if not hi > lo:
        raise ValueError(f"the runs' engaged stretches do not overlap ({lo:.4g} m > {hi:.4g} m)")
    ma = engaged_a & (x_a >= lo) & (x_a <= hi)
    mb = engaged_b & (x_b >= lo) & (x_b <= hi)
    out = {}
    for key in COMPONENTS:
        ya, yb = np.asarray(rec_a[key])[ma], np.asarray(rec_b[key])[mb]
        a, b = float(ya.mean()), float(yb.mean())
        sa, sb = autocorrelated_standard_error(ya), autocorrelated_standard_error(yb)
        comb = float(np.hypot(sa, sb))
        out[key] = ComponentComparison(a, sa, b, sb, b - a, comb, (b - a) / comb if comb > 0 else float("inf"),
                                       (b - a) / abs(a) if a != 0 else float("nan"))
    return RunComparison((lo, hi), (int(ma.sum()), int(mb.sum())), out)


def _record(folder: Path):
    from discforce.dem.runner import RunFolder
    from discforce.dem.scenarios.bed import Bed
    from discforce.dem.scenarios.disc_run import RunPlan, load_run_config
    from discforce.io.tables import read_forces

    run = RunFolder(folder)
    cfg = load_run_config(run)
    bed = Bed.load(run.bed, need_checkpoint=False)
    plan = RunPlan.from_dict(run.info()["plan"])
    rec = read_forces(run.forces)
    x = rec["x_m"] + plan.x_offset
    engaged = engaged_mask(x, (0.0, bed.layout.length), plan.half_length, cfg.steady.margin)
    return x, rec, engaged


def compare_runs(folder_a: str | Path, folder_b: str | Path) -> RunComparison:
    """Compare two finished (or running: the rows so far) disc-run folders (module notes)."""
    return compare_records(*_record(Path(folder_a)), *_record(Path(folder_b)))
