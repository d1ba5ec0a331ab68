"""A cone penetrometer in DEM: cone index against depth (ASABE S313.3 cone, pushed at constant speed).

The sample (:mod:`~discforce.dem.scenarios.lab_cell`) is compacted to the bulk density in a steel
cylinder and held; then the plate is lifted at the compaction speed until it is one largest radius above
the highest particle and parked, and the soil relaxes for ``relax_time``. The **surface** is the
median of the column tops over the central square of the cell (one largest diameter per column, the
bed's measure :func:`~discforce.dem.scenarios.bed.surface_tops`). The cone (a closed triangle mesh,
:func:`~discforce.dem.scenarios.lab_cell.cone_mesh`: 30 deg apex, base diameter ``cone_diameter``, a
narrower shaft), its apex one largest radius above the surface, moves down at ``penetration_speed``
until its base is ``max_depth`` below the surface. Every quarter of ``depth_step`` a record holds the
base's depth and the cone index CI = F_z / (pi D^2 / 4), F_z the soil's vertical force on the cone and
its shaft (the shaft is narrower than the base, so it carries little, as in the standard).

Result (``summary.json``): ``profile`` (mean CI in bins of ``depth_step`` of the base's depth), the
records, the cone-to-particle diameter ratio ``size_ratio`` (a cone a few particles wide meets single
particles, not a continuum: the profile is then a measure of the packing at that scale, and a ratio
below about 5 says so in ``size_ratio_note``), and ``mean_cone_index_Pa``, the mean CI over the records
with the whole cone in the soil (its base below the surface).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from discforce.config.constants import STEEL
from discforce.config.lab import ConeConfig
from discforce.dem.runner import RunFolder
from discforce.dem.summary import ConeSummary
from discforce.dem.scenarios.bed import surface_tops
from discforce.dem.scenarios.lab_cell import (
    run_one_sample,
    DECISION_INTERVAL,
    IDENTITY,
    PLATE_MATERIAL,
    WALL_MATERIAL,
    Cell,
    entry_points,
    plate_bottom,
    plate_spec,
    prepare,
    steps_for,
)

__all__ = ["run_cone", "cone_cell", "cone_test", "start_cone", "resume_cone", "SMALL_RATIO"]

SMALL_RATIO = 5.0  # cone-to-particle diameter ratio below which the result carries a note (choice)
RING_WALL = 0.005  # m (choice: rigid)


def cone_cell(cfg: ConeConfig) -> Cell:
    R, H, r_max = 0.5 * cfg.cell_diameter, cfg.sample_height, cfg.r_max
    ring_h = 3.0 * H + 4.0 * r_max
    plate = plate_spec(R, RING_WALL, r_max)
    shaft = H + 4.0 * r_max
    cone = {"shape": "cone", "diameter": cfg.cone_diameter, "apex_angle": cfg.cone_apex_angle,
            "shaft_diameter": cfg.shaft_diameter, "shaft_length": shaft}
    park = ring_h + 2.0 * plate["half"][2] + 4.0 * r_max
    top = park + 2.0 * plate["half"][2] + 0.1
    cone_park = top + 0.1
    pad = max(0.1, 4.0 * r_max)
    return Cell(bodies=(({"shape": "plane"}, (0.0, 0.0, 0.0), STEEL),
                        ({"shape": "pipe", "radius": R, "height": ring_h, "wall": RING_WALL}, (0.0, 0.0, 0.5 * ring_h),
                         WALL_MATERIAL),
                        (plate, (0.0, 0.0, park), PLATE_MATERIAL),
                        (cone, (0.0, 0.0, cone_park), STEEL)),
                plate=2, radius=R, domain_min=(-R - pad, -R - pad, -pad),
                domain_max=(R + pad, R + pad, cone_park + cfg.cone_height + shaft + pad))


def _surface(w, cell: Cell, r_max: float) -> float:
    h = cell.radius / math.sqrt(2.0) * 0.9
    tops = surface_tops(w.positions(), w.radii(), (-h, h), (-h, h), 2.0 * r_max)
    tops = tops[np.isfinite(tops)]
    return float(np.median(tops)) if tops.size else 0.0


def _proceed(cfg: ConeConfig, cell: Cell):
    def proceed(runner, name: str) -> dict[str, Any]:
        w = runner.world
        prepare(runner, cfg, cell)
        dt = float(runner.state.data["time_step_s"])
        r_max = float(w.radii().max())
        chunk = steps_for(DECISION_INTERVAL, dt)
        cone_body = 3
        if runner.state.stage == "prepared":
            w.set_body_motion(cell.plate, {"kind": "prescribed", "velocity": (0.0, 0.0, cfg.preparation.compact_speed)})
            runner.next_stage("release", n_max=steps_for(cfg.sample_height / cfg.preparation.compact_speed, dt))
        if runner.state.stage == "release":
            def lifted(done):
                return plate_bottom(w, cell) > float((w.positions()[:, 2] + w.radii()).max()) + r_max, None

            runner.run_stage(int(runner.state.data["n_max"]), chunk, lifted, "release")
            w.set_body_motion(cell.plate, {"kind": "fixed"})
            w.set_body_pose(cell.plate, cell.bodies[cell.plate][1], IDENTITY)
            runner.next_stage("relax", n_max=steps_for(cfg.relax_time, dt))
        if runner.state.stage == "relax":
            runner.run_stage(int(runner.state.data["n_max"]), chunk, lambda done: (False, None), "relax")
            surface = _surface(w, cell, r_max)
            w.set_body_pose(cone_body, (0.0, 0.0, surface + r_max), IDENTITY)
            w.set_body_motion(cone_body, {"kind": "prescribed", "velocity": (0.0, 0.0, -cfg.penetration_speed)})
            travel = r_max + cfg.cone_height + cfg.max_depth
            runner.next_stage("penetrate", surface_m=surface, rows=[],
                              n_max=steps_for(travel / cfg.penetration_speed, dt))
        if runner.state.stage == "penetrate":
            rows = runner.state.data["rows"]
            surface = float(runner.state.data["surface_m"])
            area = math.pi * (0.5 * cfg.cone_diameter) ** 2

            def on(done):
                base = float(w.body_pose(cone_body)[0][2]) + cfg.cone_height
                rows.append([surface - base, float(w.body_force(cone_body)[2]) / area])
                return False, {"rows": rows}

            runner.run_stage(int(runner.state.data["n_max"]),
                             steps_for(0.25 * cfg.depth_step / cfg.penetration_speed, dt), on, "penetrate")
            w.set_body_motion(cone_body, {"kind": "fixed"})
            runner.next_stage("done")
        return _summary(cfg, runner.state.data, w.n_particles).model_dump(mode="json")

    return proceed


def _summary(cfg: ConeConfig, data, n: int) -> ConeSummary:
    rows = np.array(data["rows"], dtype=float)
    edges = np.arange(0.0, cfg.max_depth + 0.5 * cfg.depth_step, cfg.depth_step)
    profile = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = (rows[:, 0] >= lo) & (rows[:, 0] < hi)
        if sel.any():
            profile.append({"depth_m": float(0.5 * (lo + hi)), "cone_index_Pa": float(rows[sel, 1].mean()),
                            "cone_index_sd_Pa": float(rows[sel, 1].std()), "records": int(sel.sum())})
    ratio = cfg.size_ratio
    deep = rows[rows[:, 0] >= 0.0, 1] if rows.size else np.zeros(0)  # the cone wholly in the soil
    return ConeSummary.model_validate({"kind": "lab-cone", "bulk_density_kg_m3": cfg.bulk_density, "cone_diameter_m": cfg.cone_diameter,
            "particle_diameter_m": 2.0 * cfg.r_max, "size_ratio": ratio,
            "size_ratio_note": (f"the cone is {ratio:.2g} particle diameters wide (below {SMALL_RATIO:g}): the index "
                                "measures single particles as much as the soil") if ratio < SMALL_RATIO else "",
            "mean_cone_index_Pa": float(deep.mean()) if deep.size else None,
            "surface_m": float(data["surface_m"]), "compact_pressure_Pa": data.get("compact_pressure_Pa"),
            "particles": int(n), "time_step_s": float(data["time_step_s"]), "profile": profile,
            "records": [[float(a), float(b)] for a, b in rows]})


def cone_test(cfg: ConeConfig, folder: RunFolder, *, show: bool = True, every: float = 120.0) -> ConeSummary:
    """Run (or continue) the cone test of ``cfg`` in ``folder``; returns and writes summary.json."""
    cell = cone_cell(cfg)
    return run_one_sample(cfg, folder, cell, _proceed(cfg, cell), show=show, every=every)


start_cone, resume_cone, run_cone = entry_points("lab-cone", "cone", "cone penetrometer test", cone_test)
