"""Model predictions aligned with a measured table: the semi-analytical model and DEM run folders.

A model function here is anything called as ``model(operation, soil, disc, options)`` that returns an
object (or mapping) with ``draught_N``, ``vertical_N``, ``side_N`` and optionally ``rpm`` -- the
contract of :func:`discforce.analytical.predict`.

A DEM run folder (written by ``discforce dem run CONFIG --out DIR``) is read through its typed
``summary.json`` (:func:`discforce.dem.summary.load_disc_run_summary`), whose setting names every
quantity a comparison matches on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from discforce.errors import ConfigError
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


DEFAULT_SOIL = "sandy-loam-ttt"  # the analytical model's soil preset when none is named


def default_soil():
    """The TTT sandy-loam preset (``soil_preset(DEFAULT_SOIL)``) when available, else Soil()."""
    try:
        from discforce.analytical.presets import soil_preset  # type: ignore[import-not-found]
    except ImportError:
        from discforce.analytical.inputs import Soil

        return Soil()
    return soil_preset(DEFAULT_SOIL)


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

REL_TOL = 1e-3  # settings equal to 0.1 %: the precision of a setting written as "67 mm" or "2 km/h"


def load_dem_run(run_dir: str | Path) -> dict[str, Any]:
    """The setting and steady-state forces of one DEM run folder, through its typed summary."""
    from discforce.dem.summary import load_disc_run_summary

    s = load_disc_run_summary(run_dir)
    out: dict[str, Any] = {f"{c}_N": getattr(s, f"{c}_N") for c in COMPONENTS}
    out.update({f"{c}_sd_N": getattr(s, f"{c}_sd_N") for c in COMPONENTS})
    # a prescribed spin is an input, not the model's prediction of Table 4's rpm
    out["rpm"] = s.rpm if s.setting.rotation == "free" else math.nan
    out.update(s.setting.model_dump())
    out["folder"] = str(run_dir)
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


def setting_mismatch(run: dict[str, Any], *, sweep_deg: float, tilt_deg: float, depth_m: float,
                     speed_m_s: float, diameter_m: float, rpm: float = math.nan) -> str | None:
    """Why a DEM run does not stand for a setting (None when it does): every setting is compared, the
    disc's diameter and the rotation rule included (a run at a prescribed rpm stands only for a row
    measured at that rpm, or for a row without one)."""
    def differs(a: float, b: float) -> bool:
        return not math.isclose(a, b, rel_tol=REL_TOL, abs_tol=1e-9)

    checks = [("sweep", run["sweep_deg"], sweep_deg, "deg", 1.0), ("tilt", run["tilt_deg"], tilt_deg, "deg", 1.0),
              ("depth", run["depth_m"], depth_m, "mm", 1e3), ("speed", run["speed_m_s"], speed_m_s, "m/s", 1.0)]
    for name, have, want, unit, scale in checks:
        if differs(have, want):
            return f"{name} {have * scale:g} {unit}, not {want * scale:g} {unit}"
    if run["diameter_m"] is None:
        return "an STL disc (its diameter cannot be checked)"
    if differs(run["diameter_m"], diameter_m):
        return f"disc diameter {run['diameter_m'] * 1e3:g} mm, not {diameter_m * 1e3:g} mm"
    if run["rotation"] == "prescribed" and math.isfinite(rpm) and differs(run["rpm_prescribed"], rpm):
        return f"prescribed {run['rpm_prescribed']:g} rpm, not the measured {rpm:g} rpm"
    return None


def paper_disc_diameter() -> float:
    from discforce.data import paper_facts

    return float(paper_facts()["setup"]["disc_diameter_m"])


def dem_predictions(measured: Measured | None, run_dirs: list[str | Path]) -> ModelPredictions:
    """DEM forces from run folders, matched to the measured rows (of the paper's disc) on every setting
    (:func:`setting_mismatch`); the paper's table takes only runs at the paper's setting. ``notes`` say
    which runs were skipped and why."""
    from discforce.validate.facts import paper_operation_kwargs

    runs = [load_dem_run(d) for d in expand_run_dirs(run_dirs)]
    diameter = paper_disc_diameter()
    n = 0 if measured is None else len(measured)
    forces = {c: np.full(n, np.nan) for c in COMPONENTS}
    rpm = np.full(n, np.nan)
    notes: list[str] = []
    used = set()
    for i in range(n):
        for j, r in enumerate(runs):
            why = setting_mismatch(r, sweep_deg=float(measured.sweep_deg[i]), tilt_deg=float(measured.tilt_deg[i]),
                                   depth_m=float(measured.depth_m[i]), speed_m_s=float(measured.speed_m_s[i]),
                                   diameter_m=diameter, rpm=float(measured.rpm[i]))
            if why is not None:
                continue
            for c in COMPONENTS:
                forces[c][i] = r[f"{c}_N"]
            rpm[i] = r["rpm"]
            used.add(j)
            break
    if measured is not None:
        for j, r in enumerate(runs):
            if j not in used:
                notes.append(f"DEM run {r['folder']} (sweep {r['sweep_deg']:g} deg, tilt {r['tilt_deg']:g} deg, depth "
                             f"{r['depth_m'] * 1e3:g} mm) matches no measured row on every setting: skipped")
        missing = int(np.sum(np.isnan(forces["draught"]) & np.isnan(forces["vertical"]) & np.isnan(forces["side"])))
        if missing:
            notes.append(f"{missing} measured rows have no DEM run at their setting")
    paper = {}
    kw = paper_operation_kwargs()
    for r in runs:
        why = setting_mismatch(r, sweep_deg=r["sweep_deg"], tilt_deg=r["tilt_deg"], depth_m=kw["depth"],
                               speed_m_s=kw["speed"], diameter_m=diameter)
        if why is not None:
            notes.append(f"DEM run {r['folder']} left out of the paper's settings: {why}")
            continue
        key = (round(r["sweep_deg"], 6), round(r["tilt_deg"], 6))
        paper.setdefault(key, {k: r[k] for k in ("draught_N", "vertical_N", "side_N", "rpm")})
    return ModelPredictions(name="dem", label="DEM", forces=forces, rpm=rpm, paper=paper, notes=notes)
