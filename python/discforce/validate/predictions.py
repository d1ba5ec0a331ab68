"""Model predictions aligned with a measured table: the semi-analytical model and DEM run folders.

A model function here is anything called as ``model(operation, soil, disc, options)`` that returns an
object (or mapping) with ``draught_N``, ``vertical_N``, ``side_N`` and optionally ``rpm`` -- the
contract of :func:`discforce.analytical.predict`.

A DEM run folder (written by ``discforce dem run CONFIG --out DIR``) holds ``summary.json`` with the
steady-state mean forces ``draught_N``, ``vertical_N``, ``side_N`` (and optionally ``rpm`` and the
``*_sd_N``), and a config giving the setting. The setting is looked up, in order, in summary.json
itself and then in the folder's TOML or JSON config files, as keys ``sweep_deg``/``sweep``,
``tilt_deg``/``tilt``, ``depth_m``/``depth``, ``speed_m_s``/``speed`` at any nesting level; angles
given as bare numbers are degrees, other quantities bare SI or a "value unit" string ("67 mm").
"""

from __future__ import annotations

import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from discforce.errors import ConfigError
from discforce.config.units import parse_quantity
from discforce.validate.measured import COMPONENTS, Measured

ModelFn = Callable[..., Any]


@dataclass
class ModelPredictions:
    """One model's forces at the rows of a measured table (NaN where it has none).

    forces[c], rpm: arrays aligned with the measured rows; curves: {tilt_deg: {"sweep_deg": array,
    "draught": array, ...}} for smooth lines in the sweep figures (optional); paper: predictions at
    the paper's eight settings for the fact checks; notes: what was skipped and why.
    """

    name: str
    label: str
    forces: dict[str, np.ndarray]
    rpm: np.ndarray
    curves: dict[float, dict[str, np.ndarray]] = field(default_factory=dict)
    paper: dict = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


def get_predict() -> ModelFn | None:
    """:func:`discforce.analytical.predict` if installed, else None."""
    try:
        from discforce.analytical import predict  # type: ignore[attr-defined]
    except ImportError:
        return None
    return predict


def default_soil():
    """The TTT sandy-loam preset (``soil_preset("sandy-loam-ttt")``) when available, else Soil()."""
    try:
        from discforce.analytical.presets import soil_preset  # type: ignore[import-not-found]
    except ImportError:
        from discforce.analytical.inputs import Soil

        return Soil()
    return soil_preset("sandy-loam-ttt")


def _value(pr: Any, key: str) -> float:
    v = pr.get(key, math.nan) if isinstance(pr, dict) else getattr(pr, key, math.nan)
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def evaluate(model: ModelFn, operations: list, soil=None, disc=None, options=None) -> dict[str, np.ndarray]:
    """Run the model at each operation: {"draught": array, "vertical": .., "side": .., "rpm": ..} (N, rpm)."""
    out = {k: np.full(len(operations), np.nan) for k in (*COMPONENTS, "rpm")}
    for i, op in enumerate(operations):
        pr = model(op, soil, disc, options)
        for c in COMPONENTS:
            out[c][i] = _value(pr, f"{c}_N")
        out["rpm"][i] = _value(pr, "rpm")
    return out


def analytical_predictions(measured: Measured | None, model: ModelFn, soil=None, disc=None, options=None,
                           curve_points: int = 0, name: str = "analytical",
                           label: str = "semi-analytical model") -> ModelPredictions:
    """The model at each measured row, and optionally ``curve_points`` sweeps per tilt for the figures."""
    from discforce.analytical.inputs import Operation
    from discforce.validate.facts import model_table, paper_operation_kwargs

    if measured is not None and len(measured):
        ev = evaluate(model, measured.operations(), soil, disc, options)
        forces, rpm = {c: ev[c] for c in COMPONENTS}, ev["rpm"]
    else:
        forces, rpm = {c: np.zeros(0) for c in COMPONENTS}, np.zeros(0)
    curves: dict[float, dict[str, np.ndarray]] = {}
    if curve_points:
        kw = paper_operation_kwargs()
        for tilt in (0.0, 20.0):
            if measured is not None and len(measured):
                sel = np.isclose(measured.tilt_deg, tilt)
                if sel.any():
                    d, v = _common_setting(measured, sel)
                    kw = {"depth": d, "speed": v}
            sweeps = np.linspace(4.0, 90.0, curve_points)
            ops = [Operation(sweep=float(b), tilt=tilt, **kw) for b in sweeps]
            ev = evaluate(model, ops, soil, disc, options)
            curves[tilt] = {"sweep_deg": sweeps, **{c: ev[c] for c in COMPONENTS}}
    paper = model_table(model, soil=soil, disc=disc, options=options)
    return ModelPredictions(name=name, label=label, forces=forces, rpm=rpm, curves=curves, paper=paper)


def _common_setting(measured: Measured, sel: np.ndarray) -> tuple[float, float]:
    """The most frequent (depth_m, speed_m_s) among the selected rows."""
    pairs = list(zip(np.round(measured.depth_m[sel], 9), np.round(measured.speed_m_s[sel], 9)))
    best = max(set(pairs), key=lambda p: (pairs.count(p), -p[0], -p[1]))
    return float(best[0]), float(best[1])


# ---------------------------------------------------------------------------------------------------
# DEM run folders

_KEYS = {
    "sweep_deg": (("sweep_deg", "sweep"), "angle"),
    "tilt_deg": (("tilt_deg", "tilt"), "angle"),
    "depth_m": (("depth_m", "depth"), "length"),
    "speed_m_s": (("speed_m_s", "speed"), "speed"),
}


def _find_key(obj: Any, names: tuple[str, ...]) -> Any:
    """Depth-first search of nested dicts for the first of ``names``."""
    if isinstance(obj, dict):
        for n in names:
            if n in obj and not isinstance(obj[n], (dict, list)):
                return obj[n], n
        for v in obj.values():
            hit = _find_key(v, names)
            if hit is not None:
                return hit
    return None


def _quantity(raw: Any, key: str, dimension: str, where: str) -> float:
    try:
        if dimension == "angle":
            if isinstance(raw, (int, float)) and not isinstance(raw, bool):
                return float(raw)  # bare numbers are degrees, as in every config
            return math.degrees(parse_quantity(raw, "angle"))
        return parse_quantity(raw, dimension)
    except ValueError as exc:
        raise ConfigError(f"{where}: {key}", raw, str(exc)) from None


def load_dem_run(run_dir: str | Path) -> dict[str, float]:
    """The setting and steady-state forces of one DEM run folder (see the module docstring)."""
    d = Path(run_dir)
    summary_path = d / "summary.json"
    if not d.is_dir():
        raise ConfigError("--dem-runs", str(d), "no such folder")
    if not summary_path.is_file():
        raise ConfigError("--dem-runs", str(d), "no summary.json in this folder (is it a finished DEM run?)")
    try:
        summary = json.loads(summary_path.read_text())
    except json.JSONDecodeError as exc:
        raise ConfigError(str(summary_path), "JSON", f"syntax error: {exc}") from None
    if not isinstance(summary, dict):
        raise ConfigError(str(summary_path), type(summary).__name__, "expected a JSON object")
    out: dict[str, float] = {}
    for c in COMPONENTS:
        v = summary.get(f"{c}_N")
        out[f"{c}_N"] = math.nan if v is None else float(v)
        sd = summary.get(f"{c}_sd_N")
        out[f"{c}_sd_N"] = math.nan if sd is None else float(sd)
    out["rpm"] = float(summary["rpm"]) if isinstance(summary.get("rpm"), (int, float)) else math.nan
    setting = summary.get("setting")
    if isinstance(setting, dict) and setting.get("rotation") == "prescribed":
        out["rpm"] = math.nan  # a prescribed spin is an input, not the model's prediction of Table 4
    if all(math.isnan(out[f"{c}_N"]) for c in COMPONENTS):
        raise ConfigError(str(summary_path), sorted(summary), "no draught_N, vertical_N or side_N")

    sources: list[tuple[str, Any]] = [(str(summary_path), summary)]
    for cfg in sorted(d.glob("*.toml")) + sorted(p for p in d.glob("*.json") if p.name != "summary.json"):
        try:
            data = tomllib.loads(cfg.read_text()) if cfg.suffix == ".toml" else json.loads(cfg.read_text())
        except (tomllib.TOMLDecodeError, json.JSONDecodeError, UnicodeDecodeError):
            continue
        sources.append((str(cfg), data))
    for out_key, (names, dim) in _KEYS.items():
        out[out_key] = math.nan
        for where, data in sources:
            hit = _find_key(data, names)
            if hit is not None:
                raw, key = hit
                out[out_key] = _quantity(raw, key, dim, where)
                break
    for req in ("sweep_deg", "tilt_deg"):
        if math.isnan(out[req]):
            raise ConfigError("--dem-runs", str(d), f"no {req.removesuffix('_deg')} angle in summary.json or a "
                              "config file of the folder")
    out["folder"] = str(d)  # type: ignore[assignment]
    return out


def expand_run_dirs(dirs: list[str | Path]) -> list[Path]:
    """Each given folder if it holds summary.json, else its sub-folders that do (one level)."""
    out: list[Path] = []
    for raw in dirs:
        d = Path(raw)
        if not d.is_dir():
            raise ConfigError("--dem-runs", str(d), "no such folder")
        if (d / "summary.json").is_file():
            out.append(d)
            continue
        subs = sorted(p for p in d.iterdir() if (p / "summary.json").is_file())
        if not subs:
            raise ConfigError("--dem-runs", str(d), "neither this folder nor its sub-folders hold a summary.json")
        out.extend(subs)
    return out


def dem_predictions(measured: Measured | None, run_dirs: list[str | Path]) -> ModelPredictions:
    """DEM forces from run folders, matched to the measured rows by sweep and tilt (and by depth and
    speed where both the run and the row give them, to 0.1 %)."""
    runs = [load_dem_run(d) for d in expand_run_dirs(run_dirs)]
    n = 0 if measured is None else len(measured)
    forces = {c: np.full(n, np.nan) for c in COMPONENTS}
    rpm = np.full(n, np.nan)
    notes: list[str] = []
    used = set()
    for i in range(n):
        for j, r in enumerate(runs):
            if abs(r["sweep_deg"] - measured.sweep_deg[i]) > 1e-6 or abs(r["tilt_deg"] - measured.tilt_deg[i]) > 1e-6:
                continue
            if not math.isnan(r["depth_m"]) and not math.isclose(r["depth_m"], measured.depth_m[i], rel_tol=1e-3):
                continue
            if not math.isnan(r["speed_m_s"]) and not math.isclose(r["speed_m_s"], measured.speed_m_s[i],
                                                                   rel_tol=1e-3):
                continue
            for c in COMPONENTS:
                forces[c][i] = r[f"{c}_N"]
            rpm[i] = r["rpm"]
            used.add(j)
            break
    if measured is not None:
        for j, r in enumerate(runs):
            if j not in used:
                notes.append(f"DEM run {r['folder']} (sweep {r['sweep_deg']:g} deg, tilt {r['tilt_deg']:g} deg) "
                             "matches no measured row")
        missing = int(np.sum(np.isnan(forces["draught"]) & np.isnan(forces["vertical"]) & np.isnan(forces["side"])))
        if missing:
            notes.append(f"{missing} measured rows have no DEM run at their setting")
    paper = {}
    for r in runs:
        key = (round(r["sweep_deg"], 6), round(r["tilt_deg"], 6))
        paper.setdefault(key, {k: r[k] for k in ("draught_N", "vertical_N", "side_N", "rpm")})
    return ModelPredictions(name="dem", label="DEM", forces=forces, rpm=rpm, paper=paper, notes=notes)
