"""Calibration targets measured in the laboratory, and the DEM laboratory tests that simulate them.

A targets file (TOML; ``examples/calibration/paper.toml``)::

    [soil]                      # what was measured (a description: it is reported, not fitted)
    texture = "sandy loam"; sand_pct = 85; silt_pct = 3; clay_pct = 12; moisture_pct = 7
    source = "..."

    [tests]                     # the laboratory configs that simulate the targets (paths from this file)
    repose = "../lab/repose-quick.toml"     # kind = "repose"
    compress = "../lab/compress.toml"       # kind = "lab-compress"
    shear = "../lab/shear.toml"             # kind = "lab-shear"
    cone = "../lab/cone.toml"               # kind = "lab-cone"

    [[targets]]                 # one per measurement: value and uncertainty (one sd), with its source
    quantity = "angle_of_repose"; value = 29.0; uncertainty = 1.0; source = "..."

    [[targets]]
    quantity = "bulk_density_at_pressure"; value = "1860 kg/m^3"; uncertainty = "20 kg/m^3"
    pressure = "80 kPa"; source = "..."; pressure_source = "..."

    [[parameters]]              # the free parameters: dotted names of the contact parameters
    name = "contact.soil.yield_strength"; low = 3e4; high = 3e6; log = true

    [search]
    trials = 12; initial = 6; seed = 1; table = "paper-trials.csv"

Quantities (unit): ``angle_of_repose`` (deg; the repose test's mean over its fills, with its standard
error), ``bulk_density_at_pressure`` (kg/m^3; the confined compression's loading branch at
``pressure``; nan where the branch never reaches it: the hysteretic spring's stress levels off at large
overlaps when Y is small), ``stress_at_density`` (Pa; the loading branch at ``density``), ``cohesion`` and ``adhesion`` (Pa), ``friction_angle`` and ``interface_friction_angle``
(deg; the direct shear's peak lines, with their standard errors), ``cone_index`` (Pa, the mean below
one cone height). A parameter is set in every test's config (each test has the same ``contact``
section), so the tests always share one soil.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from discforce.calibrate.repose_search import set_params
from discforce.calibrate.response_surface import Parameter, Target
from discforce.config.schema import Angle, Density, Model, Number, Pressure, load_toml, validate
from discforce.errors import ConfigError

__all__ = ["QUANTITIES", "TargetsFile", "load_targets", "make_evaluator"]

QUANTITIES = {"angle_of_repose": "repose", "bulk_density_at_pressure": "compress",
              "stress_at_density": "compress", "cohesion": "shear",
              "friction_angle": "shear", "adhesion": "shear", "interface_friction_angle": "shear",
              "cone_index": "cone"}


class _Target(Model):
    quantity: str
    value: float
    uncertainty: float
    source: str = ""
    pressure: Pressure(0.0, 1e10, lo_open=True) | None = None
    pressure_source: str = ""
    density: Density(0.0, 3e4) | None = None


class _Param(Model):
    name: str
    low: Number()
    high: Number()
    log: bool = False


class _Search(Model):
    trials: Number(2, 1000) = 12
    initial: Number(2, 1000) = 6
    seed: Number(0, 2 ** 31) = 1
    table: str = "calibration-trials.csv"


@dataclass(frozen=True)
class TargetsFile:
    path: Path
    soil: dict[str, Any]
    tests: dict[str, Path]
    targets: list[tuple[Target, dict[str, Any]]]
    parameters: list[Parameter]
    trials: int
    initial: int
    seed: int
    table: Path

    @property
    def fingerprint(self) -> str:
        """A hash of the targets, the parameters' ranges, the test configs' contents and the engine's
        version: a table's rows are reused only for the same tests on the same engine."""
        from discforce import dem

        h = hashlib.sha256(self.path.read_bytes())
        h.update(dem.engine_version().encode())
        for name in sorted(self.tests):
            h.update(self.tests[name].read_bytes())
        return h.hexdigest()[:12]


def _unit_value(quantity: str, value: Any, field: str) -> float:
    kind = {"angle_of_repose": Angle(), "friction_angle": Angle(), "interface_friction_angle": Angle(),
            "bulk_density_at_pressure": Density(0.0, 3e4), "stress_at_density": Pressure(),
            "cohesion": Pressure(), "adhesion": Pressure(),
            "cone_index": Pressure()}[quantity]

    class _V(Model):
        v: kind

    x = validate(_V, {"v": value}, field).v
    return round(math.degrees(x), 12) if quantity.endswith("angle") or quantity == "angle_of_repose" else x


def load_targets(path: str | Path) -> TargetsFile:
    """Read and check a targets file (module notes); a bad entry is a ConfigError naming it."""
    p = Path(path)
    data = load_toml(p)
    unknown = set(data) - {"soil", "tests", "targets", "parameters", "search"}
    if unknown:
        raise ConfigError(sorted(unknown)[0], "(table)", "unknown key (allowed: soil, tests, targets, parameters, search)")
    tests = {}
    for name, rel in dict(data.get("tests", {})).items():
        if name not in ("repose", "compress", "shear", "cone"):
            raise ConfigError(f"tests.{name}", rel, "allowed tests: repose, compress, shear, cone")
        f = (p.parent / rel).resolve()
        if not f.is_file():
            raise ConfigError(f"tests.{name}", rel, "no such file")
        tests[name] = f
    targets = []
    for k, raw in enumerate(data.get("targets", [])):
        where = f"targets[{k}]"
        q = raw.get("quantity")
        if q not in QUANTITIES:
            raise ConfigError(f"{where}.quantity", q, f"allowed: {', '.join(QUANTITIES)}")
        if QUANTITIES[q] not in tests:
            raise ConfigError(f"{where}.quantity", q, f"needs tests.{QUANTITIES[q]}")
        value = _unit_value(q, raw.get("value"), f"{where}.value")
        unc = _unit_value(q, raw.get("uncertainty"), f"{where}.uncertainty")
        if not unc > 0.0:
            raise ConfigError(f"{where}.uncertainty", raw.get("uncertainty"), "allowed range value > 0")
        extra = validate(_Target, {**raw, "value": value, "uncertainty": unc}, where)
        if q == "bulk_density_at_pressure" and extra.pressure is None:
            raise ConfigError(f"{where}.pressure", None, "required for bulk_density_at_pressure")
        if q == "stress_at_density" and extra.density is None:
            raise ConfigError(f"{where}.density", None, "required for stress_at_density")
        name = (f"{q}@{extra.pressure:.6g}Pa" if extra.pressure is not None else
                f"{q}@{extra.density:.6g}kg/m3" if extra.density is not None else q)
        targets.append((Target(name, value, unc), {"quantity": q, "source": extra.source,
                                                    "pressure_Pa": extra.pressure,
                                                    "pressure_source": extra.pressure_source,
                                                    "density_kg_m3": extra.density}))
    if not targets:
        raise ConfigError("targets", None, "give at least one [[targets]] entry")
    params = []
    for k, raw in enumerate(data.get("parameters", [])):
        pr = validate(_Param, raw, f"parameters[{k}]")
        if not pr.low < pr.high or (pr.log and pr.low <= 0.0):
            raise ConfigError(f"parameters[{k}].low", pr.low, "allowed range 0 < low < high (log) or low < high")
        params.append(Parameter(pr.name, float(pr.low), float(pr.high), bool(pr.log)))
    if not params:
        raise ConfigError("parameters", None, "give at least one [[parameters]] entry")
    s = validate(_Search, dict(data.get("search", {})), "search")
    return TargetsFile(p, dict(data.get("soil", {})), tests, targets, params, int(s.trials), int(s.initial),
                       int(s.seed), (p.parent / s.table).resolve())


def make_evaluator(tf: TargetsFile, workdir: str | Path, show: bool = False
                   ) -> Callable[[int, dict[str, float]], tuple[dict[str, float], dict[str, float]]]:
    """``evaluate(index, values)``: the tests the targets need, run with the values in every test's
    config, in ``workdir/trial-NNN/<test>`` (a laboratory test there resumes from its checkpoint)."""
    from discforce import dem

    configs = {name: dem.load_scenario(f) for name, f in tf.tests.items()}
    for name, cfg in configs.items():
        for prm in tf.parameters:
            set_params(cfg, {prm.name: prm.value(0.5)})  # a bad name fails before any run
    needed = {QUANTITIES[meta["quantity"]] for _, meta in tf.targets}
    pressures = [meta["pressure_Pa"] for _, meta in tf.targets if meta["pressure_Pa"] is not None]
    densities = [meta["density_kg_m3"] for _, meta in tf.targets if meta.get("density_kg_m3") is not None]

    def evaluate(index: int, values: dict[str, float]) -> tuple[dict[str, float], dict[str, float]]:
        folder = Path(workdir) / f"trial-{index:03d}"
        cfgs = {n: set_params(configs[n], values) for n in needed}
        sim: dict[str, float] = {}
        se: dict[str, float] = {}
        if "repose" in cfgs:
            r = dem.run_repose(cfgs["repose"], show=show)
            sim["angle_of_repose"], se["angle_of_repose"] = r.angle_deg, r.se_deg
        if "compress" in cfgs:
            c = cfgs["compress"]
            if pressures:
                c = set_params(c, {"max_stress": 1.25 * max(pressures)})
                c = set_params(c, {"max_density": 0.9 * c.contact.soil.density})
            if densities:
                c = set_params(c, {"max_density": min(1.03 * max(densities), 0.95 * c.contact.soil.density)})
            comp: dem.CompressionSummary = dem.run_compression(c, folder / "compress", show=show)
            for t, meta in tf.targets:
                if meta["quantity"] == "bulk_density_at_pressure":
                    sim[t.name] = density_at_stress(comp, meta["pressure_Pa"])
                    se[t.name] = 0.0
                elif meta["quantity"] == "stress_at_density":
                    sim[t.name] = stress_at_density(comp, meta["density_kg_m3"])
                    se[t.name] = 0.0
        if "shear" in cfgs:
            sh: dem.ShearSummary = dem.run_shear(cfgs["shear"], folder / "shear", show=show)
            soil, steel = sh.soil_line, sh.interface_line
            if soil is not None:
                sim["cohesion"], se["cohesion"] = soil.cohesion_Pa, soil.cohesion_se_Pa
                sim["friction_angle"], se["friction_angle"] = soil.phi_deg, soil.phi_se_deg
            if steel is not None:
                sim["adhesion"], se["adhesion"] = steel.adhesion_Pa, steel.adhesion_se_Pa
                sim["interface_friction_angle"], se["interface_friction_angle"] = steel.delta_deg, steel.delta_se_deg
        if "cone" in cfgs:
            cone: dem.ConeSummary = dem.run_cone(cfgs["cone"], folder / "cone", show=show)
            mean = cone.mean_cone_index_Pa
            sim["cone_index"], se["cone_index"] = float("nan") if mean is None else mean, 0.0
        return sim, se

    return evaluate


def density_at_stress(summary, stress: float) -> float:
    """The loading branch's bulk density where its stress first reaches ``stress`` (linear between records);
    nan when it never does. ``summary``: a :class:`discforce.dem.CompressionSummary`."""
    rows = summary.branch("loading")
    for (d0, s0), (d1, s1) in zip(rows, rows[1:]):
        if s0 < stress <= s1:
            return float(d0 + (d1 - d0) * (stress - s0) / (s1 - s0))
    return float("nan")


def stress_at_density(summary, density: float) -> float:
    """The loading branch's stress where its bulk density first reaches ``density`` (linear between
    records); nan when it never does. ``summary``: a :class:`discforce.dem.CompressionSummary`."""
    rows = summary.branch("loading")
    for (d0, s0), (d1, s1) in zip(rows, rows[1:]):
        if d0 < density <= d1:
            return float(s0 + (s1 - s0) * (density - d0) / (d1 - d0))
    return float("nan")
