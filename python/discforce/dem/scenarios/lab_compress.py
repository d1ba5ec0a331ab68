"""Confined (oedometer) compression: vertical stress against bulk density, loading and unloading.

The sample (:mod:`discforce.dem.scenarios.lab_cell`: the mass of ``sample_height`` at ``bulk_density``
in a steel cylinder) is settled, then the top plate comes down at ``loading_speed`` (displacement
controlled, as the bed's compaction) until the bulk density reaches ``max_density`` or the stress
``max_stress``, and goes back up at the same speed until it has lost the soil (its force is zero at
:data:`CONTACT_LOST_RECORDS` records in a row). Every ``record_step`` of plate travel a record holds
the plate's stress sigma = F_z / A and the bulk density rho_b = M / (A h), h the plate's height above
the floor.

What it tells: the stress the hysteretic spring needs for a bulk density. For equal spheres the contact
force is K1 U_n = 5 r_eq Y U_n on loading, so at a given packing (the same overlaps over radius) the
stress scales with Y: sigma(rho_b) / Y depends on the packing alone, which the results at several Y
check. The unloading branch falls at nearly constant density (K2 = K1 / e^2 is 100 x stiffer at
e = 0.1) and leaves the residual overlaps that the bed keeps after its plate is lifted (DEM spec,
'What the yield strength decides').

Result (``summary.json``): ``stress_at_density_Pa`` (the loading branch at ``bulk_density``, linear
interpolation between records), ``curve`` (branch, density, stress per record), the density when the
plate lost the soil (``rebound_density_kg_m3``), the settled density and the sample's size.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from discforce.config.lab import CompressionConfig
from discforce.config.constants import STEEL
from discforce.dem.runner import RunFolder
from discforce.dem.summary import CompressionSummary
from discforce.dem.scenarios.lab_cell import (
    run_one_sample,
    PLATE_MATERIAL,
    WALL_MATERIAL,
    Cell,
    entry_points,
    plate_bottom,
    plate_spec,
    prepare,
    sample_density,
    steps_for,
)

__all__ = ["run_compression", "CompressionResult", "compression_cell", "start_compress", "resume_compress", "compress",
           "CONTACT_LOST_RECORDS", "RING_WALL"]

CONTACT_LOST_RECORDS = 3  # records of zero plate force that end the unloading (choice)
RING_WALL = 0.005  # m, the cell's wall thickness (choice: rigid, any value does)
CompressionResult = dict  # summary.json's content (module notes)


def compression_cell(cfg: CompressionConfig) -> Cell:
    R = 0.5 * cfg.cell_diameter
    r_max = cfg.r_max
    ring_h = 3.0 * cfg.sample_height + 4.0 * r_max  # holds the loose fill
    plate = plate_spec(R, RING_WALL, r_max)
    pad = max(0.1, 4.0 * r_max)
    top = ring_h + 2.0 * plate["half"][2] + pad + 4.0 * r_max + 4.0 * cfg.sample_height
    return Cell(bodies=(({"shape": "plane"}, (0.0, 0.0, 0.0), STEEL),
                        ({"shape": "pipe", "radius": R, "height": ring_h, "wall": RING_WALL},
                         (0.0, 0.0, 0.5 * ring_h), WALL_MATERIAL),
                        (plate, (0.0, 0.0, ring_h + 2.0 * plate["half"][2]), PLATE_MATERIAL)),
                plate=2, radius=R, domain_min=(-R - pad, -R - pad, -pad), domain_max=(R + pad, R + pad, top))


def _proceed(cfg: CompressionConfig, cell: Cell):
    def proceed(runner, name: str) -> dict[str, Any]:
        w = runner.world
        prepare(runner, cfg, cell, compact=False)
        dt = float(runner.state.data["time_step_s"])
        chunk = steps_for(cfg.record_step / cfg.loading_speed, dt)
        rho_s = cfg.contact.soil.density
        if runner.state.stage == "prepared":
            w.set_body_motion(cell.plate, {"kind": "prescribed", "velocity": (0.0, 0.0, -cfg.loading_speed)})
            runner.next_stage("loading", rows=[],
                              n_max=steps_for(plate_bottom(w, cell) / cfg.loading_speed, dt))
        if runner.state.stage == "loading":
            rows = runner.state.data["rows"]

            def on_load(done):
                rho = sample_density(w, cell, rho_s)
                sigma = float(w.body_force(cell.plate)[2] / cell.area)
                rows.append(["loading", rho, sigma])
                stop = rho >= cfg.density_limit or (cfg.max_stress is not None and sigma >= cfg.max_stress)
                return stop, {"rows": rows}

            runner.run_stage(int(runner.state.data["n_max"]), chunk, on_load, "loading")
            w.set_body_motion(cell.plate, {"kind": "prescribed", "velocity": (0.0, 0.0, cfg.loading_speed)})
            runner.next_stage("unloading", n_max=steps_for(cfg.sample_height / cfg.loading_speed, dt), lost=0)
        if runner.state.stage == "unloading":
            rows = runner.state.data["rows"]

            def on_unload(done):
                sigma = float(w.body_force(cell.plate)[2] / cell.area)
                lost = int(runner.state.data["lost"]) + 1 if sigma <= 0.0 else 0
                rows.append(["unloading", sample_density(w, cell, rho_s), sigma])
                return lost >= CONTACT_LOST_RECORDS, {"rows": rows, "lost": lost}

            runner.run_stage(int(runner.state.data["n_max"]), chunk, on_unload, "unloading")
            w.set_body_motion(cell.plate, {"kind": "fixed"})
            runner.next_stage("done")
        return _summary(cfg, runner.state.data, w.n_particles).model_dump(mode="json")

    return proceed


def _summary(cfg: CompressionConfig, data, n: int) -> CompressionSummary:
    rows = data["rows"]
    load = np.array([[r[1], r[2]] for r in rows if r[0] == "loading"])
    unload = np.array([[r[1], r[2]] for r in rows if r[0] == "unloading"])
    target = float(cfg.bulk_density)
    stress = None
    if load.size and load[:, 0].max() >= target:
        i = int(np.argmax(load[:, 0] >= target))
        if i == 0:
            stress = float(load[0, 1])
        else:
            (d0, s0), (d1, s1) = load[i - 1], load[i]
            stress = float(s0 + (s1 - s0) * (target - d0) / (d1 - d0)) if d1 > d0 else float(s1)
    rebound = None
    if unload.size:
        zero = np.nonzero(unload[:, 1] <= 0.0)[0]
        rebound = float(unload[zero[0], 0]) if zero.size else None
    return CompressionSummary.model_validate({"kind": "lab-compress", "bulk_density_kg_m3": target, "stress_at_density_Pa": stress,
            "yield_strength_Pa": cfg.contact.soil.yield_strength,
            "stress_over_yield_strength": None if stress is None else stress / cfg.contact.soil.yield_strength,
            "max_density_kg_m3": float(load[:, 0].max()) if load.size else None,
            "max_stress_Pa": float(load[:, 1].max()) if load.size else None,
            "settled_density_kg_m3": float(data.get("settled_density_kg_m3", float("nan"))),
            "rebound_density_kg_m3": rebound, "particles": int(n), "particle_radius_m": cfg.r_max,
            "cell_diameter_m": cfg.cell_diameter, "time_step_s": float(data["time_step_s"]),
            "curve": [{"branch": b, "density_kg_m3": d, "stress_Pa": s} for b, d, s in rows]})


def compress(cfg: CompressionConfig, folder: RunFolder, *, show: bool = True,
             every: float = 120.0) -> CompressionSummary:
    """Run (or continue) the compression test of ``cfg`` in ``folder``; returns and writes summary.json."""
    cell = compression_cell(cfg)
    return run_one_sample(cfg, folder, cell, _proceed(cfg, cell), show=show, every=every)


start_compress, resume_compress, run_compression = entry_points("lab-compress", "compress", "confined compression test", compress)
