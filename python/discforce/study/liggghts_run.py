"""A disc-run config on LIGGGHTS 3.8 under MPI, read back into the run folder of our own engine.

``discforce dem run CONFIG --engine liggghts [--np N] [--export DIR]``:

1. **Bed.** The config's bed is prepared by our engine exactly as for ``--engine discforce`` (inline bed
   or ``bed_file`` / ``--bed``); its particles (ids, radii, positions, at rest) become the LIGGGHTS data
   file ``bed.data``, one atom type per radius class (:func:`discforce.io.liggghts.type_table`).
2. **Relaxation.** A data file cannot carry contact history: each contact of the compacted bed, whose
   plastic overlap (mean about 0.4 r_eq on the quick bed) our checkpoint holds, starts again on the
   stiff loading branch K1. The deck therefore lets the bed settle for ``relax_time`` before the disc
   enters; the first step puts every contact on its unloading branch with U_0 = U_n (1 - e^2), so the
   bed springs back by only about e^2 of its overlaps. The surface's rise over the relaxation is the rise
   of the mass-weighted mean centre height of the top layer (particles of the central region within
   two largest radii of the surface), and the disc's planned centre is raised by as much.
   :func:`discforce.study.cross_engine.relax_like_liggghts` does the same in our engine, so both engines
   can start from one state.
3. **Disc.** Our disc (the analytic bevelled disc as triangles, or the config's STL) is written as
   ``disc.stl`` in metres at its planned start pose (:func:`discforce.dem.scenarios.disc_run.plan_run`);
   the deck tows it along +x at V and spins it about its axle at the prescribed rpm
   (``fix move/mesh`` linear, then rotate: the rotation's origin travels with the disc). A free disc is
   not supported on this engine (LIGGGHTS 3.8 public has no free axle for a mesh).
4. **Records.** ``fix ave/time`` writes the force on the disc and its torque about the disc centre every
   ``log_interval``; they become ``forces.csv`` (torque about the axle M . n, rpm the prescribed one, x
   the centre's x = x_0 + V t); the atom dumps at the disc's entry and at the end become
   ``initial.npz`` and ``final.npz``; run.json's plan gets the raised centre; then the summary is the
   same function as our engine's (:func:`discforce.dem.scenarios.disc_run.summarize`).

The deck in ``DIR`` (``--export``, default ``OUT/liggghts``) runs unchanged with
``mpirun -np N liggghts -in in.discforce`` from that folder.
"""

from __future__ import annotations

import math
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from discforce.config.dem import DiscRunConfig, FreeRotation
from discforce.dem.runner import RunFolder
from discforce.dem.scenarios.bed import Bed, central_region, prepare_bed, write_bed_json
from discforce.dem.scenarios.disc_run import (
    RPM,
    SPIN_SIGN,
    RunPlan,
    config_with_overrides,
    disc_shape,
    load_run_config,
    matrix_from_quat,
    plan_run,
    summarize,
)
from discforce.config.schema import load_toml
from discforce.errors import ConfigError, DiscforceError
from discforce.io import liggghts as lg
from discforce.io.tables import ForceLog

__all__ = ["LiggghtsError", "RELAX_TIME", "TOP_LAYER_RADII", "liggghts_command", "export_run", "run_liggghts",
           "top_layer", "read_back"]

RELAX_TIME = 0.1  # s (choice: about 100 times the time a compression wave takes across the quick bed)
TOP_LAYER_RADII = 2.0  # the top layer: centres within this many largest radii of the surface (choice)


class LiggghtsError(DiscforceError):
    """LIGGGHTS is missing, or its run failed (the message names the log)."""


def liggghts_command(np_: int, deck: str = lg.DECK_NAME, log: str = "log.liggghts") -> list[str]:
    """``mpirun -np N liggghts -in DECK -log LOG`` (with --allow-run-as-root as root)."""
    exe = shutil.which("liggghts")
    if exe is None:
        raise LiggghtsError("the liggghts executable is not on PATH (Debian: apt-get install liggghts "
                            "openmpi-bin)")
    mpirun = shutil.which("mpirun")
    if mpirun is None:
        raise LiggghtsError("mpirun is not on PATH (Debian: apt-get install openmpi-bin)")
    cmd = [mpirun]
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        cmd.append("--allow-run-as-root")
    # ranks yield the core while they wait (busy polling starves a shared or oversubscribed machine);
    # not "-screen none": LIGGGHTS 3.8 crashes on the deck's first print without a screen
    cmd += ["--oversubscribe", "--mca", "mpi_yield_when_idle", "1", "-np", str(int(np_)), exe, "-in", deck, "-log", log, "-echo", "none"]
    return cmd


def top_layer(positions: np.ndarray, radii: np.ndarray, surface: float, layout) -> tuple[float, tuple, tuple]:
    """(z above which centres are the top layer, central x range, central y range) (module notes)."""
    xr, yr = central_region(layout)
    return surface - TOP_LAYER_RADII * layout.r_max, xr, yr


def _box(layout, plan: RunPlan, cfg: DiscRunConfig, vertices_world: np.ndarray) -> tuple[list, list]:
    """The LIGGGHTS domain: our bed's domain and the disc's swept volume, with a margin."""
    lo = np.array(layout.domain_min, dtype=float)
    hi = np.array(layout.domain_max, dtype=float)
    travel = cfg.speed * plan.n_steps * plan.time_step_s
    vmin, vmax = vertices_world.min(axis=0), vertices_world.max(axis=0)
    vmax = vmax + np.array([travel, 0.0, 0.0])
    margin = 2.0 * layout.r_max + 0.02
    return list(np.minimum(lo, vmin - margin)), list(np.maximum(hi, vmax + margin))


def export_run(cfg: DiscRunConfig, bed: Bed, export: str | Path, *, relax_time: float = RELAX_TIME,
               source: str = "") -> dict[str, Any]:
    """Write the deck, bed.data and disc.stl of a run on ``bed`` into ``export``; returns the export record
    (plan, time step, type table radii) that :func:`read_back` needs."""
    if isinstance(cfg.rotation, FreeRotation):
        raise ConfigError("rotation.mode", "free", "the LIGGGHTS engine runs a prescribed rpm only")
    export = Path(export)
    export.mkdir(parents=True, exist_ok=True)
    world = bed.world(1)
    dt = float(cfg.time_step) if cfg.time_step is not None else cfg.time_step_factor * world.stability_limit()
    plan = plan_run(cfg, bed.layout, bed.surface_height, dt)
    contact = bed.config.contact
    ids, pos, r = world.ids(), world.positions(), world.radii()
    table = lg.type_table(contact, np.unique(r))
    types = table.soil_type(r)
    v_local, tri = (np.asarray(a) for a in disc_shape(cfg).surface())
    Rm = matrix_from_quat(plan.orientation)
    v_world = np.asarray(plan.position) + v_local @ Rm.T
    lo, hi = _box(bed.layout, plan, cfg, v_world)
    lg.write_data(export / lg.DATA_NAME, ids + 1, types, r, contact.soil.density, pos, (lo, hi), table.n_types)
    lg.write_stl(export / lg.STL_NAME, v_world, tri)
    z_top, xr, yr = top_layer(pos, r, bed.surface_height, bed.layout)
    omega = SPIN_SIGN * cfg.rotation.omega
    deck = lg.DiscDeck(
        table=table, time_step=dt, bin_length=bed.layout.length, bin_width=bed.layout.width,
        bin_depth=bed.layout.depth, relax_steps=max(1, int(round(relax_time / dt))), top_layer_z=z_top,
        central_x=xr, central_y=yr, disc_centre=plan.position, axle=tuple(float(c) for c in Rm[:, 2]),
        speed=float(cfg.speed), omega=float(omega), run_steps=plan.n_steps, log_every=plan.log_every,
        skin=max(0.1 * bed.layout.r_max, 1e-4),
        header=(f"discforce disc run on LIGGGHTS 3.8 ({source or 'config'})",
                f"sweep {math.degrees(cfg.sweep):g} deg, tilt {math.degrees(cfg.tilt):g} deg, depth {cfg.depth:g} m, "
                f"speed {cfg.speed:g} m/s, {cfg.rotation.rpm:g} rpm; {len(r)} particles; dt {dt:.6g} s",
                f"relaxation {relax_time:g} s, then {plan.n_steps} steps of the disc"))
    lg.write_deck(export / lg.DECK_NAME, deck)
    record = {"plan": plan.as_dict(), "time_step_s": dt, "relax_time_s": relax_time,
              "relax_steps": deck.relax_steps, "omega_rad_s": omega, "axle": list(deck.axle),
              "soil_radii_m": list(table.radii)}
    return record


def run_liggghts(export: str | Path, np_: int = 1, *, show: bool = True, timeout_s: float | None = None) -> str:
    """Run the deck in ``export`` under mpirun; returns the log text. A failure raises LiggghtsError."""
    export = Path(export)
    cmd = liggghts_command(np_)
    t0 = time.perf_counter()
    if show:
        print(f"liggghts: {' '.join(cmd)} (in {export})", file=sys.stderr, flush=True)
    with open(export / "screen.liggghts", "w") as screen:
        proc = subprocess.run(cmd, cwd=export, stdout=screen, stderr=subprocess.STDOUT, text=True,
                              timeout=timeout_s)
    log = export / "log.liggghts"
    text = log.read_text() if log.is_file() else ""
    if proc.returncode != 0 or "DISCFORCE done" not in text:
        tail = "\n".join((text or (export / "screen.liggghts").read_text()).strip().splitlines()[-5:])
        raise LiggghtsError(f"LIGGGHTS failed (exit {proc.returncode}); see {log}: {tail}")
    if show:
        print(f"liggghts: finished in {time.perf_counter() - t0:.1f} s", file=sys.stderr, flush=True)
    return text


def _npz_from_dump(dump: dict[str, np.ndarray], path: Path, with_velocity: bool) -> None:
    ids = dump["id"].astype(np.int64) - 1
    pos = np.column_stack([dump["x"], dump["y"], dump["z"]])
    extra = {"velocities": np.column_stack([dump["vx"], dump["vy"], dump["vz"]])} if with_velocity else {}
    np.savez(path, ids=ids, positions=pos, radii=dump["radius"], **extra)


def read_back(folder: RunFolder, export: str | Path, record: dict[str, Any], log_text: str) -> None:
    """forces.csv, initial.npz, final.npz and run.json's plan from the LIGGGHTS outputs (module notes)."""
    export = Path(export)
    plan = RunPlan.from_dict(record["plan"])
    rise = lg.read_log_value(export / "log.liggghts", "rise")
    if rise is None:
        raise LiggghtsError(f"{export / 'log.liggghts'}: no 'DISCFORCE rise' line")
    x0, y0, z0 = plan.position
    plan = RunPlan.from_dict({**plan.as_dict(), "position": (x0, y0, z0 + rise),
                              "surface_m": plan.surface_m + rise})
    names, rows = lg.read_ave_time(export / lg.FORCES_NAME)
    col = {n: k for k, n in enumerate(names)}
    axle = np.asarray(record["axle"], dtype=float)
    rpm = float(record["omega_rad_s"]) * RPM
    speed = float(load_run_config(folder).speed)
    with ForceLog(folder.forces, with_x=True) as log:
        for row in rows:
            t = row[col["v_tt"]]
            if t <= 0.0:
                continue
            f = (row[col["v_Fx"]], row[col["v_Fy"]], row[col["v_Fz"]])
            torque = float(np.dot((row[col["v_Tx"]], row[col["v_Ty"]], row[col["v_Tz"]]), axle))
            log.append(t, f, torque, rpm, x_m=x0 + speed * t)
    _npz_from_dump(lg.read_dump(export / lg.INITIAL_DUMP), folder.initial, False)
    _npz_from_dump(lg.read_dump(export / lg.FINAL_DUMP), folder.final, True)
    folder.update_info(plan=plan.as_dict(), engine="liggghts", liggghts=lg.liggghts_version(log_text),
                       liggghts_export=str(export.resolve()), relax_time_s=record["relax_time_s"],
                       relax_rise_m=rise)


def start_liggghts_run(config_file: str | Path, out: str | Path, *, np_: int = 1, export: str | Path | None = None,
                       bed: str | Path | None = None, overwrite: bool = False, show: bool = True,
                       relax_time: float = RELAX_TIME) -> dict[str, Any]:
    """``discforce dem run CONFIG --engine liggghts``: the run folder ``out`` as our engine writes it,
    computed by LIGGGHTS (module notes); returns the summary."""
    src = Path(config_file)
    if not src.is_file():
        raise ConfigError("file", str(src), "no such file")
    if int(np_) < 1:
        raise ConfigError("--np", np_, "allowed range: an integer >= 1")
    if bed is not None:
        try:
            Bed.load(bed, need_checkpoint=True)
        except ConfigError as exc:
            raise ConfigError("--bed", str(bed), exc.allowed) from None
    overrides = {"rotation": None, "bed": str(Path(bed).resolve()) if bed is not None else None}
    data_dir = str(src.resolve().parent)
    probe = config_with_overrides(load_toml(src), overrides, data_dir)  # everything validated before any work
    if isinstance(probe.rotation, FreeRotation):
        raise ConfigError("rotation.mode", "free", "the LIGGGHTS engine runs a prescribed rpm only")
    if probe.bed_file is not None:
        Bed.load(probe.bed_file)
    liggghts_command(np_)  # fail before any work when LIGGGHTS is missing
    folder = RunFolder(out)
    folder.create(src, {"kind": "disc-run", "engine": "liggghts", "base_dir": data_dir, "overrides": overrides},
                  overwrite=overwrite)
    try:
        cfg = load_run_config(folder)
        if cfg.bed_file is not None:
            the_bed = Bed.load(cfg.bed_file)
            write_bed_json(the_bed, folder.bed)
        else:
            the_bed, _ = prepare_bed(cfg.bed, folder.path / "bed-preparation", show=show, save_to=folder.bed)
            shutil.rmtree(folder.path / "bed-preparation", ignore_errors=True)
        exp = Path(export) if export is not None else folder.path / "liggghts"
        record = export_run(cfg, the_bed, exp, relax_time=relax_time, source=src.name)
        text = run_liggghts(exp, np_, show=show)
        read_back(folder, exp, record, text)
        return summarize(folder, cfg)
    finally:
        folder.release()
