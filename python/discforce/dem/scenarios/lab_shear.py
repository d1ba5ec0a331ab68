"""A direct shear test in DEM: soil on soil (c, phi) and soil on steel (c_a, delta), peak and residual.

The box (:class:`~discforce.config.lab.ShearConfig`; frame of :mod:`~discforce.dem.scenarios.lab_cell`)
-----------------------------------------------------------------------------------------------------
* **Soil on soil**: a steel floor at z = 0 (body 0); the lower ring (body 1) up to the shear plane
  z = H/2 less half the gap; the upper ring (body 2) from the plane plus half the gap, tall enough for
  the loose fill; the top plate (body 3). The sample of height H at the bulk density fills both rings.
  Both rings' walls are as thick as the shear displacement plus a particle diameter, as the frames of
  a laboratory box are: the upper ring's rim keeps covering the part of the lower ring it has moved
  off (with a thin wall the lower half's soil rose there out of the box, in a trial), and the lower
  ring's rim the part of the upper ring that has moved past it.
* **Soil on steel** (interface): the floor (body 0) is the steel face; the upper ring (body 1) stands
  on it; the sample of height H/2 fills it; the plate (body 2).

Stages of one sample
--------------------
1. Prepare (:func:`~discforce.dem.scenarios.lab_cell.prepare`): settle, compact to the bulk density,
   hold. The sample is then consolidated as the soil bin's bed is (by the stress that density takes).
2. **Unload** to the normal stress: the plate becomes a servo (the engine's ``servo_plate``: speed
   gain (P_target - P), clamped at ``servo_max_speed``, P the plate's pressure) with target sigma_n,
   held for ``servo_hold_time``.
3. **Shear**: the upper ring moves along +x at ``shear_speed`` by ``shear_displacement``; the servo
   keeps the plate's pressure. Every ``record_step`` of displacement a record holds the displacement
   delta and the stresses on the shear plane: tau and sigma are the horizontal and vertical components
   of the force that the particles above the plane z = H/2 exert on those below it through their
   contacts (:func:`across_plane`), over A(delta); for the interface, the soil's force on the steel face
   over its area. The force on the lower half of the box (what a laboratory's load cell reads), F_x /
   A(delta), and the plate's stress (F_plate + W_above) / A(delta) are recorded beside them
   (``box_shear_Pa``, ``box_normal_Pa``): with coarse particles they differ, because the rings' rims
   carry force. In a trial (10 mm spheres, a 150 mm box) the particles of the upper half that straddle
   the gap rode over the lower ring's inner edge and pushed it along, so that the box's force grew
   steadily with the displacement whatever the normal stress and made an intercept of 1.2 kPa with no
   cohesion at all; the force across the plane is the soil's own. Here F_x is the soil's horizontal
   force on the lower half (floor and lower ring; on the floor alone for the interface), F_plate the
   plate's vertical force,
   W_above the weight of the particles above the shear plane (none for the interface) and A(delta)
   the overlap of the two rings' circles, 2 R^2 acos(delta / 2R) - (delta / 2) sqrt(4 R^2 - delta^2)
   (the steel face's area does not shrink: A = pi R^2 for the interface). At every record the servo's
   target force becomes sigma_n A(delta) - W_above, so that sigma stays at sigma_n as the plane shrinks.
   The plate is of the cells' lubricated steel: fixed in x while the upper half moves, a plate with
   friction would shear the upper half itself (in a trial its friction took a third of the ring's
   force).

Result
------
Per sample: the peak and residual shear stress (:func:`~discforce.dem.post.mohr_coulomb.peak_and_residual`)
and the mean normal stress on the plane over the record. Per test: the Mohr-Coulomb line through the
peaks (``cohesion_Pa``, ``phi_deg`` and their intervals; ``adhesion_Pa``, ``delta_deg`` for the
interface) and through the residuals (``residual``), and the ``points`` (sigma_n at the peak, peak
tau, residual tau; the residual's own sigma_n in ``points_residual_normal_stress_Pa``).
The cohesion energy density xi (F_c = xi pi a^2 per contact, eq. 35) is an input; c is what comes out.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from discforce.config.constants import G, STEEL
from discforce.config.lab import ShearConfig
from discforce.dem.post.mohr_coulomb import PEAK_SMOOTHING, fit_curved_envelope, fit_mohr_coulomb, peak_and_residual
from discforce.dem.runner import RunFolder
from discforce.dem.summary import ShearSummary, lab_summary, write_summary
from discforce.dem.scenarios.lab_cell import (
    WALL_MATERIAL,
    Cell,
    entry_points,
    new_sample,
    plate_spec,
    prepare,
    run_samples,
    steps_for,
)

__all__ = ["run_shear", "shear_cell", "overlap_area", "sample_names", "shear", "summarize_shear", "start_shear",
           "resume_shear"]



SERVO_STABILITY = 0.05  # gain x stiffness x dt of the servo (choice: well below 1, the stability limit)


def overlap_area(radius: float, delta: float) -> float:
    """Area (m^2) shared by two circles of ``radius`` whose centres are ``delta`` apart."""
    d = min(abs(delta), 2.0 * radius)
    return 2.0 * radius ** 2 * math.acos(d / (2.0 * radius)) - 0.5 * d * math.sqrt(4.0 * radius ** 2 - d * d)


def shear_cell(cfg: ShearConfig, interface: bool) -> Cell:
    R, H, r_max = 0.5 * cfg.box_diameter, cfg.box_height, cfg.r_max
    reach = cfg.displacement + 2.0 * r_max
    plate = plate_spec(R, 2.0 * reach, r_max)
    pad = max(0.1, 4.0 * r_max)
    gap = cfg.ring_gap if cfg.ring_gap is not None else r_max
    base = gap if interface else 0.5 * (H + gap)
    sample = 0.5 * H if interface else H
    upper_h = 3.0 * sample + 4.0 * r_max  # holds the loose fill
    bodies: list = [({"shape": "plane"}, (0.0, 0.0, 0.0), STEEL)]
    if not interface:
        low = 0.5 * (H - gap)
        bodies.append(({"shape": "pipe", "radius": R, "height": low, "wall": reach}, (0.0, 0.0, 0.5 * low),
                       WALL_MATERIAL))
    bodies.append(({"shape": "pipe", "radius": R, "height": upper_h, "wall": reach},
                   (0.0, 0.0, base + 0.5 * upper_h), WALL_MATERIAL))
    plate_z = base + upper_h + 2.0 * plate["half"][2]
    bodies.append((plate, (0.0, 0.0, plate_z), WALL_MATERIAL))
    side = R + 2.0 * reach + pad + cfg.displacement
    return Cell(bodies=tuple(bodies), plate=len(bodies) - 1, radius=R, domain_min=(-side, -side, -pad),
                domain_max=(side, side, plate_z + 2.0 * plate["half"][2] + pad + 4.0 * H))


def across_plane(world, plane_z: float, area: float) -> tuple[float, float]:
    """(tau, sigma) on the plane z = plane_z from the contacts between particles whose centres lie on
    either side of it: the upper particles' force on the lower ones, over ``area`` (module notes)."""
    c = world.contacts()
    pp = c["body"] < 0
    if not pp.any():
        return 0.0, 0.0
    ids = world.ids()
    z = np.empty(int(ids.max()) + 1)
    z[ids] = world.positions()[:, 2]
    a, b, f = c["a"][pp], c["b"][pp], c["force"][pp]
    a_low, b_low = z[a] < plane_z, z[b] < plane_z
    sign = np.where(a_low & ~b_low, 1.0, np.where(~a_low & b_low, -1.0, 0.0))  # force on the lower one
    total = (sign[:, None] * f).sum(axis=0)
    return float(total[0]) / area, -float(total[2]) / area


def servo_gain(cfg: ShearConfig, dt: float, interface: bool) -> float:
    """The servo's gain (m/s/Pa): :data:`SERVO_STABILITY` / (k dt), k = 5 Y / (4 e^2 h) (Pa/m) the sample's
    unloading stiffness per area estimated for equal spheres (K2 = 5 r_eq Y / e^2 per contact, one
    contact per (2r)^2 of area, h / 2r layers in series over the sample's height h)."""
    e = cfg.contact.soil_soil.restitution
    h = 0.5 * cfg.box_height if interface else cfg.box_height
    k = 5.0 * cfg.contact.soil.yield_strength / (4.0 * e * e * h)
    return SERVO_STABILITY / (k * dt)


def sample_names(cfg: ShearConfig) -> list[str]:
    """``soil|interface:<sigma_n in Pa>:<replicate>`` for each sample, in the order they run."""
    tests = [t for t, on in (("soil", cfg.soil_soil), ("interface", cfg.interface)) if on]
    return [f"{t}:{s:.9g}:{k}" for t in tests for s in cfg.normal_stresses for k in range(cfg.replicates)]


def _parse(name: str) -> tuple[str, float, int]:
    t, s, k = name.split(":")
    return t, float(s), int(k)


def _proceed(cfg: ShearConfig):
    def proceed(runner, name: str) -> dict[str, Any]:
        test, sigma_n, _ = _parse(name)
        interface = test == "interface"
        w = runner.world
        cell = Cell.from_dict(runner.state.data["cell"])
        prepare(runner, cfg, cell, pressure=None if cfg.consolidation == "density" else sigma_n)
        dt = float(runner.state.data["time_step_s"])
        ring = 1 if interface else 2
        lower = (0,) if interface else (0, 1)
        plane_z = 0.0 if interface else 0.5 * cfg.box_height
        R = cell.radius
        if runner.state.stage == "prepared":
            w.set_body_motion(cell.plate, {"kind": "servo_plate", "normal": (0.0, 0.0, -1.0),
                                           "target_pressure": sigma_n, "area": cell.area,
                                           "gain": servo_gain(cfg, dt, interface), "max_speed": cfg.servo_max_speed})
            runner.next_stage("unload", n_max=steps_for(cfg.servo_hold_time, dt))
        if runner.state.stage == "unload":
            runner.run_stage(int(runner.state.data["n_max"]), steps_for(1e-3, dt), lambda done: (False, None), "unload")
            w.set_body_motion(ring, {"kind": "prescribed", "velocity": (cfg.shear_speed, 0.0, 0.0)})
            runner.next_stage("shear", rows=[], n_max=steps_for(cfg.displacement / cfg.shear_speed, dt))
        if runner.state.stage == "shear":
            rows = runner.state.data["rows"]
            m = cfg.contact.soil.density * 4.0 / 3.0 * math.pi * w.radii() ** 3

            def on(done):
                delta = float(w.body_pose(ring)[0][0])
                area = cell.area if interface else overlap_area(R, delta)
                fx = sum(float(w.body_force(b)[0]) for b in lower)
                above = 0.0 if interface else float(m[w.positions()[:, 2] > plane_z].sum()) * G
                sigma_box = (float(w.body_force(cell.plate)[2]) + above) / area
                if interface:
                    f = w.body_force(0)
                    tau, sigma = float(f[0]) / area, -float(f[2]) / area
                else:
                    tau, sigma = across_plane(w, plane_z, area)
                rows.append([delta, tau, sigma, fx / area, sigma_box])
                motion = w.body_motion(cell.plate)  # the plate's force that keeps sigma_n on the shrinking plane
                motion["target_pressure"] = max(sigma_n * area - above, 0.05 * sigma_n * area) / cell.area
                w.set_body_motion(cell.plate, motion)
                return False, {"rows": rows}

            runner.run_stage(int(runner.state.data["n_max"]), steps_for(cfg.record_step / cfg.shear_speed, dt), on,
                             f"shear {name}")
            w.set_body_motion(ring, {"kind": "fixed"})
            runner.next_stage("done")
        rows = np.array(runner.state.data["rows"], dtype=float)
        peak, at, resid, resid_se = peak_and_residual(rows[:, 0], rows[:, 1], cfg.residual_fraction)
        i_peak = int(np.argmin(np.abs(rows[:, 0] - at)))
        lo = max(i_peak - PEAK_SMOOTHING // 2, 0)
        tail = rows[:, 0] >= rows[-1, 0] - cfg.residual_fraction * (rows[-1, 0] - rows[0, 0])
        box_peak = float(np.max(rows[:, 3]))
        return {"test": test, "target_normal_stress_Pa": sigma_n, "box_peak_shear_Pa": box_peak,
                "box_normal_stress_Pa": float(rows[:, 4].mean()),
                "normal_stress_Pa": float(rows[lo:i_peak + PEAK_SMOOTHING // 2 + 1, 2].mean()),
                "residual_normal_stress_Pa": float(rows[tail, 2].mean()),
                "normal_stress_sd_Pa": float(rows[:, 2].std()), "peak_shear_Pa": peak, "peak_displacement_m": at,
                "residual_shear_Pa": resid, "residual_se_Pa": resid_se,
                "compact_pressure_Pa": runner.state.data.get("compact_pressure_Pa"),
                "particles": int(w.n_particles), "time_step_s": dt,
                "record": [[float(x) for x in r] for r in rows]}

    return proceed


def summarize_shear(cfg: ShearConfig, samples: dict[str, dict[str, Any]]) -> ShearSummary:
    """The Mohr-Coulomb lines of the finished samples (module notes)."""
    out: dict[str, Any] = {"kind": "lab-shear", "bulk_density_kg_m3": cfg.bulk_density,
                           "cohesion_energy_density_J_m3": cfg.contact.soil_soil.cohesion_energy_density,
                           "adhesion_energy_density_J_m3": cfg.contact.soil_steel.cohesion_energy_density,
                           "yield_strength_Pa": cfg.contact.soil.yield_strength, "particle_radius_m": cfg.r_max,
                           "box_diameter_m": cfg.box_diameter, "confidence": cfg.confidence}
    for test, c_name, phi_name, key in (("soil", "cohesion", "phi", "points"),
                                        ("interface", "adhesion", "delta", "interface_points")):
        rows = [s for s in samples.values() if s["test"] == test]
        if not rows:
            continue
        sig = np.array([s["normal_stress_Pa"] for s in rows])
        sig_r = np.array([s["residual_normal_stress_Pa"] for s in rows])
        peak = np.array([s["peak_shear_Pa"] for s in rows])
        resid = np.array([s["residual_shear_Pa"] for s in rows])
        line = fit_mohr_coulomb(sig, peak, cfg.confidence).to_dict(c_name, phi_name)
        if test == "interface":  # the top level's n_points and residual_sd_Pa are the soil-soil line's
            line["interface_n_points"] = line.pop("n_points")
            line["interface_residual_sd_Pa"] = line.pop("residual_sd_Pa")
        out.update(line)
        if test == "soil" and np.all(sig > 0) and np.all(peak > 0):
            out["curved_envelope"] = fit_curved_envelope(sig, peak, cfg.confidence).to_dict()
        res_fit = fit_mohr_coulomb(sig_r, resid, cfg.confidence).to_dict(c_name, phi_name)
        out["residual" if test == "soil" else "interface_residual"] = res_fit
        out[key] = [[float(a), float(b), float(c)] for a, b, c in zip(sig, peak, resid)]
        out[f"{key}_residual_normal_stress_Pa"] = [float(x) for x in sig_r]
    return ShearSummary.model_validate(out)


def shear(cfg: ShearConfig, folder: RunFolder, *, show: bool = True, every: float = 120.0) -> ShearSummary:
    """Run (or continue) every sample of ``cfg`` in ``folder``; returns and writes summary.json."""
    if folder.summary.is_file():
        return lab_summary(json.loads(folder.summary.read_text()), str(folder.summary))
    cells = {"soil": shear_cell(cfg, False), "interface": shear_cell(cfg, True)}

    def build(name, k):
        test, _, rep = _parse(name)
        height = 0.5 * cfg.box_height if test == "interface" else cfg.box_height
        return new_sample(cfg, cells[test], height, cfg.seed + rep)

    samples = run_samples(folder, cfg, sample_names(cfg), build, _proceed(cfg), show=show, every=every)
    summary = summarize_shear(cfg, samples)
    write_summary(summary, folder.summary)
    return summary


start_shear, resume_shear, run_shear = entry_points("lab-shear", "shear", "direct shear test", shear)
