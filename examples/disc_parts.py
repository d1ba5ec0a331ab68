"""Where on the disc the soil pushes in a DEM run: forces and axle torque by part of the disc.

Runs each scenario (a ``kind = "disc-run"`` config) on a prepared bed, through the same call as
``discforce dem run``, reads the disc's contacts every ``--every`` logged rows, splits them into the
working face ahead of and behind the axle and above the bed's surface, the rim with its bevel, and the
back face (:mod:`discforce.dem.post.disc_parts`), and prints their means over the run's summary window
(the disc centre's travel in ``window_x_m``): contacts, draught, vertical and side force (N), the
torque about the axle (N m, positive in the rolling direction) and where the load sits (a_x along the
trace from the chord's midpoint, + ahead, and b_z below the surface: the analytical model's point of
action for the working face, whose three parts are also shown as one), with the run's rpm and its means
over every row of the window (the parts' torques leave out the contacts' rolling-friction couples, which
the run's torque includes).

    python examples/disc_parts.py examples/paper/quick/sweep26-tilt0.toml \\
        examples/paper/quick/sweep26-tilt20.toml --bed beds/quick [--rotation free | --rpm 20.5] [--json] \\
        [--map maps]

``--map DIR`` also draws each scenario's working-face pressure (kPa) over chord position and depth,
averaged over the window (``DIR/<config name>-face.png``, the numbers in ``-face.csv`` beside it: bin
centres along the trace and in depth, mm), with the rim, the surface and the point of action, and
above the analytical model's map (full mode, ``--soil``, at the run's setting and mean rpm) on one
colour scale (``-vs-model.png``), and prints where each model's push sits (peak, shares deeper than
40 mm, behind the axle and above the surface: :func:`discforce.io.pressure_map.summary`).

``--rpm`` imposes one spin on every scenario (to compare settings at equal spin; the scenario must not
have a [rotation] table of its own; it is run from a copy in the output folder, whose relative paths
are still taken from the scenario's own folder). The bed: ``discforce dem bed
examples/paper/quick/bed.toml --out beds/quick``; without ``--bed`` each scenario makes or loads its
own (``[bed]`` or ``bed_file``). Each run goes to a temporary folder unless ``--out DIR`` is given
(DIR/<config name>).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

from discforce.analytical.face_map import default_edges, face_pressure_map
from discforce.analytical.inputs import Options
from discforce.analytical.presets import load_soil
from discforce.analytical.vectorised import predict_many
from discforce.config.dem import load_scenario
from discforce.config.schema import load_toml
from discforce.dem.engine import disc_frame
from discforce.dem.post.disc_parts import PARTS, classify, face_pressure, merge, pool, split
from discforce.dem.scenarios.bed import Bed
from discforce.dem.scenarios import disc_run
from discforce.errors import ConfigError
from discforce.io import pressure_map


def run_one(config: Path, bed: str | None, out: Path, rotation: str | None, rpm: float | None, every: int,
            map_dir: Path | None = None, soil_name: str = "sandy-loam-ttt", soil=None) -> dict:
    src = config
    if rpm is not None:
        if "rotation" in load_toml(config):
            sys.exit(f"{config}: has a [rotation] table of its own; --rpm needs one without")
        src = out.parent / f"{config.stem}-rpm.toml"
        src.write_text(config.read_text() + f"\n[rotation]\nrpm = {rpm!r}\n")
    cfg = load_scenario(src)
    frame = disc_frame(cfg.sweep, cfg.tilt)
    surface = [Bed.load(bed).surface_height] if bed else []  # else from the run's own bed, once made
    samples: list[tuple[float, dict, np.ndarray | None]] = []
    rows = [0]
    R = cfg.disc.radius
    l_edges, depth_edges = default_edges(R, cfg.depth)  # the analytical face map's cells

    def observe(world, t):
        rows[0] += 1
        if rows[0] % every:
            return
        c = world.contacts()
        on = np.asarray(c["body"]) == disc_run.DISC
        centre, _ = world.body_pose(disc_run.DISC)
        if not surface:
            surface.append(Bed.load(out / "bed").surface_height)
        P, F = np.asarray(c["point"])[on], -np.asarray(c["force"])[on]  # the forces on the disc
        shape = (cfg.disc.thickness, R, cfg.disc.bevel, surface[0])
        part = classify(P, centre, frame, *shape)  # once, for both
        parts = split(P, F, centre, frame, *shape, part=part)
        grid = face_pressure(P, F, centre, frame, *shape, l_edges, depth_edges, part=part) if map_dir else None
        samples.append((float(centre[0]), parts, grid))

    summary = disc_run.start_run(src, out, rotation=rotation, bed=bed, observe=observe,  # progress on stderr
                                 base_dir=config.resolve().parent)
    x0, x1 = summary["window_x_m"]
    kept = [p for x, p, _ in samples if x0 <= x <= x1]
    if not kept:
        sys.exit(f"{config}: no sample in the summary window; lower --every")

    def mean(got):  # one part over the samples: mean forces, torque and count; a_x, b_z load-weighted
        p = pool(got)
        F = p["F"] / len(got)
        return {"contacts": p["contacts"] / len(got), "draught_N": float(-F[0]), "vertical_N": float(F[2]),
                "side_N": float(-F[1]), "torque_Nm": p["torque"] / len(got), "load_N": p["load"] / len(got),
                "a_x_m": p["a_x"], "b_z_m": p["b_z"]}

    result = {"config": str(config), "sweep_deg": math.degrees(cfg.sweep), "tilt_deg": math.degrees(cfg.tilt),
              "rpm": summary["rpm"], "samples": len(kept), "window_x_m": [x0, x1],
              "parts": {name: mean([p[name] for p in kept]) for name in PARTS},
              "face": mean([merge(p) for p in kept]),
              "total": {k: summary[k] for k in ("draught_N", "vertical_N", "side_N", "torque_Nm")}}
    if map_dir:
        grids = [g for x, _, g in samples if x0 <= x <= x1]
        u_z = abs(np.cross(frame[:, 0], frame[:, 2])[2])
        result["face_map"] = str(map_dir / f"{config.stem}-face.png")
        pressure = np.mean(grids, axis=0) / pressure_map.cell_area(l_edges, depth_edges, u_z)
        title = (f"DEM: sweep {result['sweep_deg']:g} deg, tilt {result['tilt_deg']:g} deg, {result['rpm']:.2f} rpm, "
                 f"{result['samples']} samples")
        face = result["face"]
        pressure_map.save(Path(result["face_map"]), pressure, l_edges, depth_edges, title, R, cfg.depth, u_z,
                          (face["a_x_m"], face["b_z_m"]))
        # the analytical model's map over the same cells, at the same setting and the run's mean spin
        pred = predict_many(result["sweep_deg"], result["tilt_deg"], cfg.depth, cfg.speed, rpm=result["rpm"],
                            soil=soil or load_soil(soil_name)[0], options=Options(mode="full"))
        model = face_pressure_map(pred, l_edges=l_edges, depth_edges=depth_edges)
        result["map_summary"] = {"dem": pressure_map.summary(pressure, l_edges, depth_edges, u_z),
                                 "model": pressure_map.summary(model["pressure"], l_edges, depth_edges, u_z)}
        result["pair_map"] = str(map_dir / f"{config.stem}-vs-model.png")
        pressure_map.draw_pair(Path(result["pair_map"]), [pressure, model["pressure"]],
                               [title, f"model (full mode, soil {soil_name}) at {result['rpm']:.2f} rpm"],
                               l_edges, depth_edges, R, cfg.depth, u_z,
                               [(face["a_x_m"], face["b_z_m"]), (model["a_x_m"], model["b_z_m"])])
    return result


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("configs", nargs="+", type=Path)
    ap.add_argument("--bed", help="a prepared bed folder (discforce dem bed); default: the scenario's own bed")
    ap.add_argument("--rotation", choices=("prescribed", "free"))
    ap.add_argument("--rpm", type=float, help="impose this spin on every scenario")
    ap.add_argument("--every", type=int, default=5, help="logged rows between samples (default 5)")
    ap.add_argument("--out", type=Path, help="keep the runs in OUT/<config name>")
    ap.add_argument("--map", type=Path, metavar="DIR",
                    help="also draw each scenario's face pressure map into DIR/<config name>-face.png (and .csv)")
    ap.add_argument("--soil", default="sandy-loam-ttt",
                    help="with --map: the analytical model's soil beside the DEM's map (preset or TOML file)")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    if a.rpm is not None and a.rotation == "free":
        ap.error("--rpm and --rotation free exclude each other")
    if a.every < 1:
        ap.error("--every must be at least 1")
    soil = None
    if a.map:
        try:  # the model's soil is needed only after each run: a bad name is refused before any
            soil = load_soil(a.soil)[0]
        except ConfigError as e:
            ap.error(str(e))
        a.map.mkdir(parents=True, exist_ok=True)
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        for config in a.configs:
            base = a.out or Path(tmp)
            base.mkdir(parents=True, exist_ok=True)
            results.append(run_one(config, a.bed, base / config.stem, a.rotation, a.rpm, a.every, a.map,
                                   a.soil, soil))
    if a.json:
        print(json.dumps(results, indent=1))
        return 0
    for r in results:
        print(f"{r['config']}: sweep {r['sweep_deg']:g}, tilt {r['tilt_deg']:g}, rpm {r['rpm']:.2f}, "
              f"{r['samples']} samples over x = {r['window_x_m'][0]:.3f}..{r['window_x_m'][1]:.3f} m")
        print(f"  {'part':11s} {'contacts':>8s} {'draught N':>10s} {'vertical N':>10s} {'side N':>8s} "
              f"{'torque N m':>10s} {'a_x mm':>7s} {'b_z mm':>7s}")
        for name, p in r["parts"].items():
            print(f"  {name:11s} {p['contacts']:8.1f} {p['draught_N']:10.1f} {p['vertical_N']:10.1f} "
                  f"{p['side_N']:8.1f} {p['torque_Nm']:10.2f} {1e3 * p['a_x_m']:7.1f} {1e3 * p['b_z_m']:7.1f}")
        f = r["face"]
        print(f"  {'face (all)':11s} {f['contacts']:8.1f} {f['draught_N']:10.1f} {f['vertical_N']:10.1f} "
              f"{f['side_N']:8.1f} {f['torque_Nm']:10.2f} {1e3 * f['a_x_m']:7.1f} {1e3 * f['b_z_m']:7.1f}")
        tot = r["total"]
        print(f"  {'run (all)':11s} {'':8s} {tot['draught_N']:10.1f} {tot['vertical_N']:10.1f} {tot['side_N']:8.1f} "
              f"{tot['torque_Nm']:10.2f}   (every row; the rest of the torque: rolling-friction couples)")
        if "map_summary" in r:
            print(f"  face maps: {r['face_map']}, beside the model's: {r['pair_map']}")
            for who, m in r["map_summary"].items():
                print(f"    {who:5s} {pressure_map.summary_text(m)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
