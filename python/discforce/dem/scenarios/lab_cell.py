"""The laboratory's sample cell and its run folder: a sample prepared as the soil bin's bed, one test after another.

Cell (frame: the cell's axis is x = y = 0, its floor z = 0, z up)
-----------------------------------------------------------------
Bodies are described by JSON specs (:func:`shape_from_spec`: plane, pipe, solid box, cone on a shaft),
kept in the run's state, so a checkpoint rebuilds them. Every test has a steel floor (body 0), one or
two steel rings (pipes of the cell's inner diameter) and a top plate: a solid steel box overhanging
the cell (bodies do not collide with each other, so the overhang closes the cell) of the plate's own
material, steel without adhesion to the soil (as the bed's plate, :mod:`discforce.dem.scenarios.bed`).
The rings' walls are of :data:`WALL_MATERIAL`, steel without friction, rolling friction or adhesion
(choice, as a lubricated oedometer ring): the loose fill stands about twice as high as the compacted
sample, and with the soil-steel friction of Table 2 the walls of a cell a few particles wide carry a
large part of the plate's force (Janssen's arching), which would be read as the soil's stiffness.

Preparation (:func:`prepare`; its stages are the bed's, DEM spec scenario 1)
---------------------------------------------------------------------------
* **Fill.** The mass rho_b A H of the sample at its target bulk density (A the cell's area, H the
  sample's height) is drawn from the PSD (:func:`~discforce.dem.scenarios.bed.sample_radii`) and
  inserted at random without overlap in the cell's bore at the fill solid fraction
  (:func:`random_positions_in_cylinder`, the bed's random sequential insertion in a cylinder).
* **Settle** under gravity until the rms speed is below ``rest_speed`` (no sooner than the free-fall
  time of the fill), at most ``settle_time_max``.
* **Compact.** The plate is put one largest radius above the highest particle and driven down at
  ``compact_speed`` until the bulk density under it, the particles' mass over A times the plate's
  height above the floor, reaches the target (checked every :data:`DECISION_INTERVAL`), then
  **held** for ``hold_time``. What follows is each test's own.

Run folder
----------
:func:`run_samples` runs a test's samples (one world each) in order through the one
:class:`~discforce.dem.runner.Runner`: the sample in progress is checkpointed in ``checkpoint.bin`` +
``checkpoint.json`` (its state names the sample), each finished sample's result goes to
``samples.json``, so ``discforce dem resume DIR`` continues the sample in progress from its checkpoint
and runs only those not yet finished.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from discforce.config.constants import G, GRAVITY, SOIL, STEEL
from discforce.dem.engine import Shape, World, materials_and_pairs, rms_speed
from discforce.dem.runner import RunFolder, RunState, Runner, ResumeError, checkpoint_interval, threads_for
from discforce.dem.scenarios.bed import PLATE_MATERIAL, random_positions, sample_radii
from discforce.dem.summary import summary_json
from discforce.errors import ConfigError

__all__ = [
    "DECISION_INTERVAL", "FILL_GAP", "WALL_MATERIAL", "random_positions_in_cylinder", "shape_from_spec", "cone_mesh", "Cell",
    "lab_world", "prepare", "run_samples", "claim_folder", "load_lab_config", "start_lab", "steps_for", "plate_bottom",
    "sample_density", "entry_points",
]

DECISION_INTERVAL = 1e-3  # s of simulated time between decisions while preparing (choice, as the bed's)
FILL_GAP = 0.02  # gap to walls and neighbours at insertion, fraction of the largest radius (as the bed's)
IDENTITY = (1.0, 0.0, 0.0, 0.0)
WALL_MATERIAL = 3  # the cells' side walls: steel without friction, rolling friction or adhesion (notes)


# ---------------------------------------------------------------- geometry


def random_positions_in_cylinder(radii: np.ndarray, radius: float, floor_z: float, solid_fraction: float,
                                 rng: np.random.Generator, max_tries: int = 1000) -> np.ndarray:
    """Centres of a random, non-overlapping fill of a cylinder of ``radius`` above ``floor_z``: the bed's
    random sequential insertion (:func:`~discforce.dem.scenarios.bed.random_positions`) in a cylinder as
    high as makes the solid fraction ``solid_fraction``."""
    return random_positions(radii, 0.0, 0.0, floor_z, solid_fraction, rng, max_tries, cylinder_radius=radius)[0]


def cone_mesh(diameter: float, apex_angle: float, shaft_diameter: float, shaft_length: float,
              segments: int = 48) -> tuple[np.ndarray, np.ndarray]:
    """A closed triangle mesh of a cone (apex at the local origin, pointing -z) on a cylindrical shaft.

    The cone's base (radius D/2) is at z = h = (D/2) / tan(apex/2); a flat shoulder steps in to the
    shaft's radius, which runs up to z = h + shaft_length and is closed by a cap."""
    rc, rs = 0.5 * diameter, 0.5 * shaft_diameter
    h = rc / math.tan(0.5 * apex_angle)
    th = np.linspace(0.0, 2.0 * math.pi, segments, endpoint=False)
    ring = lambda rad, z: np.column_stack([rad * np.cos(th), rad * np.sin(th), np.full(segments, z)])  # noqa: E731
    rings = [ring(rc, h), ring(rs, h), ring(rs, h + shaft_length)]
    v = np.vstack([np.zeros((1, 3)), *rings, np.array([[0.0, 0.0, h + shaft_length]])])
    apex, top = 0, len(v) - 1
    base = [1 + k * segments for k in range(3)]
    tris = []
    for j in range(segments):
        jn = (j + 1) % segments
        tris.append((apex, base[0] + jn, base[0] + j))
        for a, b in ((base[0], base[1]), (base[1], base[2])):
            if a == base[0] and rs >= rc:
                continue
            tris.append((a + j, a + jn, b + jn))
            tris.append((a + j, b + jn, b + j))
        tris.append((top, base[2] + j, base[2] + jn))
    return v, np.array(tris, dtype=np.int64)


def shape_from_spec(spec: Mapping[str, Any]) -> Shape:
    """A body's shape from its JSON spec (module notes)."""
    kind = spec["shape"]
    if kind == "plane":
        return Shape.plane((0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
    if kind == "pipe":
        return Shape.pipe(float(spec["radius"]), float(spec["height"]), float(spec["wall"]))
    if kind == "solid_box":
        return Shape.solid_box(tuple(float(v) for v in spec["half"]))
    if kind == "cone":
        v, t = cone_mesh(spec["diameter"], spec["apex_angle"], spec["shaft_diameter"], spec["shaft_length"])
        return Shape.mesh(v, t)
    raise ResumeError(f"unknown body shape {kind!r} in checkpoint.json")


@dataclass(frozen=True)
class Cell:
    """Bodies in body order: (spec, position, material); the plate's index; the cell's radius and area."""

    bodies: tuple[tuple[dict, tuple[float, float, float], int], ...]
    plate: int
    radius: float
    domain_min: tuple[float, float, float]
    domain_max: tuple[float, float, float]

    @property
    def area(self) -> float:
        return math.pi * self.radius ** 2

    def shapes(self) -> list[Shape]:
        return [shape_from_spec(s) for s, _, _ in self.bodies]

    def as_dict(self) -> dict[str, Any]:
        return {"bodies": [[s, list(p), m] for s, p, m in self.bodies], "plate": self.plate, "radius": self.radius,
                "domain_min": list(self.domain_min), "domain_max": list(self.domain_max)}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "Cell":
        return cls(tuple((dict(s), tuple(float(x) for x in p), int(m)) for s, p, m in d["bodies"]), int(d["plate"]),
                   float(d["radius"]), tuple(d["domain_min"]), tuple(d["domain_max"]))


def plate_spec(radius: float, reach: float, r_max: float) -> dict:
    """A lid overhanging a cell of ``radius`` by ``reach`` (m) at least: a solid box."""
    half = radius + reach + max(4.0 * r_max, 0.02)
    return {"shape": "solid_box", "half": [half, half, max(2.0 * r_max, 0.01)]}


def lab_world(cfg, cell: Cell) -> World:
    """An empty world with soil (0), steel (1), the plate's steel without adhesion (2) and the cell walls'
    lubricated steel (3), and the cell's bodies."""
    mats, pairs = materials_and_pairs(cfg.contact)
    soil_steel = next(p for a, b, p in pairs if (a, b) == (SOIL, STEEL))
    steel_steel = next(p for a, b, p in pairs if (a, b) == (STEEL, STEEL))
    mats.append(dict(mats[STEEL]))
    mats.append(dict(mats[STEEL]))
    pairs += [(SOIL, PLATE_MATERIAL, {**soil_steel, "cohesion": 0.0}), (STEEL, PLATE_MATERIAL, steel_steel),
              (PLATE_MATERIAL, PLATE_MATERIAL, steel_steel),
              (SOIL, WALL_MATERIAL, {**soil_steel, "mu": 0.0, "mu_r": 0.0, "cohesion": 0.0}),
              (STEEL, WALL_MATERIAL, steel_steel), (PLATE_MATERIAL, WALL_MATERIAL, steel_steel),
              (WALL_MATERIAL, WALL_MATERIAL, steel_steel)]
    w = World(mats, pairs, GRAVITY, tuple(map(float, cell.domain_min)), tuple(map(float, cell.domain_max)))
    w.set_threads(threads_for(cfg.threads))
    for spec, where, mat in cell.bodies:
        w.add_body(shape_from_spec(spec), where, IDENTITY, mat, {"kind": "fixed"})
    return w


def steps_for(t: float, dt: float) -> int:
    return max(1, int(math.ceil(t / dt - 1e-9)))


def plate_bottom(world: World, cell: Cell) -> float:
    spec = cell.bodies[cell.plate][0]
    return world.body_pose(cell.plate)[0][2] - float(spec["half"][2])


def _mass(world: World, cfg) -> float:
    return cfg.contact.soil.density * float((4.0 / 3.0 * math.pi * world.radii() ** 3).sum())


def sample_density(world: World, cell: Cell, density: float, floor_z: float = 0.0) -> float:
    """Particles' mass over the cell's area times the plate's height above ``floor_z``."""
    m = density * float((4.0 / 3.0 * math.pi * world.radii() ** 3).sum())
    return m / (cell.area * max(plate_bottom(world, cell) - floor_z, 1e-12))


def new_sample(cfg, cell: Cell, height: float, seed: int, floor_z: float = 0.0,
               data: Mapping[str, Any] | None = None) -> tuple[World, RunState]:
    """A cell's world with the fill of a sample of ``height`` at the config's bulk density, and the state
    that settles it (its data: the cell, the time step, ``data``)."""
    rng = np.random.default_rng(seed)
    mass = cfg.bulk_density * cell.area * height
    radii = sample_radii(cfg.psd, mass, cfg.contact.soil.density, rng)
    pos = random_positions_in_cylinder(radii, cell.radius, floor_z, cfg.preparation.fill_solid_fraction, rng)
    w = lab_world(cfg, cell)
    w.add_particles(np.ascontiguousarray(pos), np.ascontiguousarray(radii), np.full(radii.size, SOIL, dtype=np.uint16))
    dt = float(cfg.time_step) if cfg.time_step is not None else cfg.time_step_factor * w.stability_limit()
    w.set_time_step(dt)
    top = float((pos[:, 2] + radii).max())
    state = RunState(stage="settle", step0=int(w.step_count),
                     data={"cell": cell.as_dict(), "time_step_s": dt, "fill_top_m": top, "floor_z_m": floor_z,
                           **(data or {})})
    return w, state


def prepare(runner: Runner, cfg, cell: Cell, compact: bool = True, pressure: float | None = None) -> None:
    """Settle, compact to the bulk density and hold (module notes); ends in stage ``prepared``. Without
    ``compact`` it ends after settling, the plate fixed one largest radius above the soil. With
    ``pressure`` (Pa) the compaction stops when the plate's pressure reaches it instead."""
    w = runner.world
    dt = float(runner.state.data["time_step_s"])
    chunk = steps_for(DECISION_INTERVAL, dt)
    prep = cfg.preparation
    floor_z = float(runner.state.data.get("floor_z_m", 0.0))
    r_max = float(w.radii().max())
    half = float(cell.bodies[cell.plate][0]["half"][2])
    while runner.state.stage in ("settle", "compact", "hold"):
        stage = runner.state.stage
        if stage == "settle":
            t_min = math.sqrt(2.0 * max(float(runner.state.data["fill_top_m"]) - floor_z, 0.0) / G)
            runner.run_stage(steps_for(prep.settle_time_max, dt), chunk,
                             lambda done: (done * dt >= t_min and rms_speed(w) < prep.rest_speed, None), "settle")
            top = float((w.positions()[:, 2] + w.radii()).max())
            w.set_body_pose(cell.plate, (0.0, 0.0, top + r_max + half), IDENTITY)
            settled = _mass(w, cfg) / (cell.area * max(top - floor_z, 1e-12))
            if not compact:
                runner.next_stage("prepared", settled_density_kg_m3=settled)
                break
            w.set_body_motion(cell.plate, {"kind": "prescribed", "velocity": (0.0, 0.0, -prep.compact_speed)})
            runner.next_stage("compact", n_max=steps_for((top + r_max - floor_z) / prep.compact_speed, dt),
                              settled_density_kg_m3=settled)
        elif stage == "compact":
            def on(done):
                rho = sample_density(w, cell, cfg.contact.soil.density, floor_z)
                f = w.body_force(cell.plate)
                if (rho >= cfg.bulk_density) if pressure is None else (f[2] / cell.area >= pressure):
                    return True, {"compact_density_kg_m3": rho, "compact_pressure_Pa": float(f[2] / cell.area)}
                return False, None

            runner.run_stage(int(runner.state.data["n_max"]), chunk, on, "compact")
            if "compact_density_kg_m3" not in runner.state.data:
                raise ConfigError("bulk_density", cfg.bulk_density, "not reached: the plate came down to the floor")
            w.set_body_motion(cell.plate, {"kind": "fixed"})
            runner.next_stage("hold", n_max=steps_for(prep.hold_time, dt) if prep.hold_time > 0 else 0)
        else:
            runner.run_stage(int(runner.state.data["n_max"]), chunk, lambda done: (False, None), "hold")
            runner.next_stage("prepared", hold_pressure_Pa=float(w.body_force(cell.plate)[2] / cell.area))


# ---------------------------------------------------------------- run folder


def load_lab_config(folder: RunFolder):
    from discforce.config.dem import scenario_from_dict
    from discforce.config.schema import load_toml

    info = folder.info()
    return scenario_from_dict(load_toml(folder.config), base_dir=info.get("base_dir"))


def with_bed(cfg):
    """The config with its ``bed_file``'s contact, PSD and measured bulk density, if it names one."""
    if cfg.bed_file is None:
        return cfg
    from discforce.dem.scenarios.bed import Bed

    bed = Bed.load(cfg.bed_file, need_checkpoint=False)
    from discforce.config.schema import SI

    data = {k: getattr(cfg, k) for k in type(cfg).model_fields}
    data = {k: (SI(v) if isinstance(v, float) else v) for k, v in data.items()}
    data.update(contact=bed.config.contact, psd=bed.config.psd, bed_file=None,
                bulk_density=SI(float(bed.report["bulk_density_kg_m3"])))
    return type(cfg).model_validate(data)


def run_samples(folder: RunFolder, cfg, names: Sequence[str],
                build: Callable[[str, int], tuple[World, RunState]],
                proceed: Callable[[Runner, str], dict[str, Any]], *, show: bool, every: float
                ) -> dict[str, dict[str, Any]]:
    """Run the named samples in order (module notes); sample k is built by ``build(name, k)`` and taken
    to its result by ``proceed(runner, name)``. Returns {name: result}."""
    done_file = folder.path / "samples.json"
    done: dict[str, dict[str, Any]] = json.loads(done_file.read_text()) if done_file.is_file() else {}
    hint = f"resume with: discforce dem resume {folder.path}"
    pending = None
    if folder.has_checkpoint():
        def shapes_for(record):
            return Cell.from_dict(record["state"]["data"]["cell"]).shapes()

        world, state, bodies = folder.load(shapes_for, threads_for(cfg.threads))
        pending = (str(state.data.get("sample")), world, state, bodies)
    for k, name in enumerate(names):
        if name in done:
            continue
        if pending is not None and pending[0] == name:
            _, world, state, bodies = pending
        else:
            world, state = build(name, k)
            state = state.with_data(sample=name)
            bodies = "cell"
        runner = Runner(world, folder, state, bodies, show=show, checkpoint_every_s=every, hint=hint)
        result = proceed(runner, name)
        done[name] = result
        tmp = done_file.with_name("samples.json.tmp")
        tmp.write_text(json.dumps(done, indent=2) + "\n")
        os.replace(tmp, done_file)
        for p in (folder.checkpoint_bin, folder.checkpoint_json):
            p.unlink(missing_ok=True)
    return done


def run_one_sample(cfg, folder: RunFolder, cell: Cell, proceed, *, show: bool, every: float):
    """A test of one sample (compression, cone): its summary.json if written, else run (or continue) the
    sample in ``folder`` with ``proceed`` and write its typed summary."""
    from discforce.dem.summary import lab_summary, write_summary

    if folder.summary.is_file():
        return lab_summary(json.loads(folder.summary.read_text()), str(folder.summary))

    def build(name, k):
        return new_sample(cfg, cell, cfg.sample_height, cfg.seed + k)

    done = run_samples(folder, cfg, ["sample"], build, proceed, show=show, every=every)
    summary = lab_summary(done["sample"], str(folder.path / "samples.json"))
    write_summary(summary, folder.summary)
    return summary


def start_lab(kind: str, config_file: str | Path, out: str | Path, overwrite: bool):
    """Create a run folder for a laboratory test's config; returns (folder, config with its bed applied)."""
    from discforce.config.dem import load_scenario

    cfg = load_scenario(config_file)
    if cfg.kind != kind:
        raise ConfigError("kind", cfg.kind, f'expected "{kind}"')
    folder = RunFolder(out)
    folder.create(config_file, {"kind": kind, "base_dir": str(Path(config_file).resolve().parent)},
                  overwrite=overwrite)
    return folder, with_bed(cfg)


def claim_folder(folder: RunFolder, cfg) -> None:
    """Bind a laboratory folder of the path-based API to its config (``lab-config.json``): a folder that
    holds another config's test is refused rather than its results returned."""
    f = folder.path / "lab-config.json"
    mine = json.loads(json.dumps(cfg.model_dump(mode="json")))
    if f.is_file():
        if json.loads(f.read_text()) != mine:
            raise ConfigError("folder", str(folder.path), "holds a laboratory test of another config: give "
                              "another folder, or delete it to start again")
        return
    f.write_text(json.dumps(mine, indent=2) + "\n")


def entry_points(kind: str, command: str, what: str, test: Callable[..., dict[str, Any]]):
    """The three entry points of a laboratory test, ``(start, resume, run)``, around its
    ``test(cfg, folder, *, show, every)`` (which runs or continues the test in a run folder):

    * ``start(config_file, out, *, overwrite=False, show=True, checkpoint_every_s=None)``: ``discforce dem
      lab <command>``, the test of a ``kind`` config in the new run folder ``out``;
    * ``resume(folder, *, show=True)``: continue a run folder (``discforce dem resume``);
    * ``run(cfg, path, *, show=False)``: the test of a config object in the folder ``path`` (created; a
      rerun continues from its checkpoint, a finished one returns its summary.json; a folder of another
      config is refused). A ``bed_file`` in the config is applied.

    ``test`` returns the typed summary (:mod:`discforce.dem.summary`); ``run`` returns it as it is,
    ``start`` and ``resume`` (the command line's, as a disc run's) its JSON object."""

    def start(config_file: str | Path, out: str | Path, *, overwrite: bool = False, show: bool = True,
              checkpoint_every_s: float | None = None) -> dict[str, Any]:
        folder, cfg = start_lab(kind, config_file, out, overwrite)
        every = checkpoint_interval(cfg.checkpoint_wall_interval if checkpoint_every_s is None
                                    else checkpoint_every_s)
        try:
            return summary_json(test(cfg, folder, show=show, every=every))
        finally:
            folder.release()  # start_lab's folder.create took the folder's lock

    def resume(folder: RunFolder, *, show: bool = True) -> dict[str, Any]:
        cfg = with_bed(load_lab_config(folder))
        return summary_json(test(cfg, folder, show=show, every=checkpoint_interval(cfg.checkpoint_wall_interval)))

    def run(cfg, path: str | Path, *, show: bool = False):
        folder = RunFolder(path)
        folder.path.mkdir(parents=True, exist_ok=True)
        with folder.lock():
            cfg = with_bed(cfg)
            claim_folder(folder, cfg)
            return test(cfg, folder, show=show, every=checkpoint_interval(cfg.checkpoint_wall_interval))

    start.__doc__ = (f"``discforce dem lab {command}``: the {what} of a ``kind = \"{kind}\"`` config in the "
                     "run folder ``out``; returns the summary.")
    resume.__doc__ = f"Continue a {what}'s run folder from its last checkpoint; returns the summary."
    run.__doc__ = (f"The {what} of a config object in the folder ``path`` (created; a rerun continues from its "
                   "checkpoint, a finished one returns its summary.json; a folder of another config is "
                   "refused), as its typed summary. A ``bed_file`` in the config is applied.")
    return start, resume, run
