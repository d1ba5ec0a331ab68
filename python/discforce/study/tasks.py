"""One task of a study: a chunk of analytical settings, or one DEM setting; each gives rows of the table.

A task never raises for a setting that fails: the setting's row carries ``status = "error"`` and the
message, and the other settings go on. Rows hold the inputs (:meth:`Setting.inputs`), the outputs, the
software version and the engine that computed them (:mod:`discforce.study.results`).

**Analytical settings** go through :func:`predict_settings`, the one place that maps a chunk of
settings to forces: :func:`discforce.analytical.predict_many` over the settings of each soil, tilt and
rotation rule of the chunk at once.

**DEM settings** write the study's disc-run config with the setting applied (sweep, tilt, depth,
speed, rotation, soil contact parameters) into ``OUT/runs/<setting id>/``; a run folder left by a killed
study is resumed from its last checkpoint (our engine) rather than started again.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import os
import socket
import time
from pathlib import Path
from typing import Any, Sequence

from discforce import __version__
from discforce.errors import DiscforceError
from discforce.study.plan import DEM_SOIL_DEFAULT, Setting

__all__ = ["predict_settings", "analytical_task", "dem_task", "error_rows", "dem_config_for", "toml_text"]


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def _worker() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def _base_row(s: Setting, model: str, options: dict[str, Any]) -> dict[str, Any]:
    return {**s.inputs(), "model": model, "options": json.dumps(options, sort_keys=True),
            "discforce_version": __version__, "worker": _worker(), "finished_at": _now()}


def error_rows(settings: Sequence[Setting], model: str, options: dict[str, Any], message: str) -> list[dict]:
    """Rows for settings whose task failed as a whole (a lost worker, an unexpected exception)."""
    return [{**_base_row(s, model, options), "status": "error", "error": message} for s in settings]


# ---------------------------------------------------------------- analytical


def predict_settings(settings: Sequence[Setting], options: dict[str, Any]) -> list[dict[str, Any] | Exception]:
    """Forces for a chunk of analytical settings, in order: a dict of outputs, or the exception raised.

    The vectorised path of a study (module notes): the settings of one soil, tilt and rotation rule go
    to :func:`discforce.analytical.predict_many` together. Grouping by tilt keeps every group on the exact
    curved factors of its one rake (solved once, cached), so a setting's numbers are those of the scalar
    :func:`~discforce.analytical.predict` whatever chunk it falls in (a resumed study gives the same
    table). A group that raises is computed setting by setting, so that only the bad settings fail."""
    from discforce.analytical import Options, predict_many, soil_preset

    opts = Options(**options)
    soils: dict[str, Any] = {}
    out: list[dict[str, Any] | Exception | None] = [None] * len(settings)
    groups: dict[tuple, list[int]] = {}
    for k, s in enumerate(settings):
        try:
            if s.soil not in soils:
                soils[s.soil] = soil_preset(s.soil)
            rpm = _rpm_of(s)
        except Exception as exc:  # a failed setting is a row with its error (module notes)
            out[k] = exc
            continue
        groups.setdefault((s.soil, s.tilt_deg, rpm is None), []).append(k)
    for (soil, tilt, free), idx in groups.items():
        try:
            rows = _many([settings[k] for k in idx], soils[soil], opts, free)
        except Exception:
            rows = [_many_or_error([settings[k]], soils[soil], opts, free) for k in idx]
        for k, r in zip(idx, rows):
            out[k] = r
    return out  # type: ignore[return-value]


def _rpm_of(s: Setting) -> float | None:
    """The setting's rpm; None: predicted by torque balance."""
    if s.rpm_rule == "predict":
        return None
    if s.rpm_rule == "table4":  # the measured rpm for the sweep and tilt, at any depth and speed
        from discforce.data import table4_rpm

        rpm = table4_rpm(round(s.sweep_deg, 6), round(s.tilt_deg, 6))
        if rpm is None:
            raise DiscforceError(f"rpm = table4: Table 4 has no rpm for sweep {s.sweep_deg:g} deg, "
                                 f"tilt {s.tilt_deg:g} deg")
        return float(rpm)
    return float(s.rpm_rule)


def _many(group: Sequence[Setting], soil, opts, free: bool) -> list[dict[str, Any]]:
    import numpy as np

    from discforce.analytical import predict_many

    rpm = None if free else np.array([_rpm_of(s) for s in group])
    p = predict_many(np.array([s.sweep_deg for s in group]), np.array([s.tilt_deg for s in group]),
                     np.array([s.depth_m for s in group]), np.array([s.speed_m_s for s in group]), rpm,
                     predict_rotation=free, soil=soil, options=opts)
    res = np.sqrt(p.draught_N ** 2 + p.vertical_N ** 2 + p.side_N ** 2)
    return [{"draught_N": float(p.draught_N[i]), "vertical_N": float(p.vertical_N[i]),
             "side_N": float(p.side_N[i]), "resultant_N": float(res[i]), "torque_Nm": float(p.torque_Nm[i]),
             "rpm": float(p.rpm[i])} for i in range(len(group))]


def _many_or_error(group: Sequence[Setting], soil, opts, free: bool) -> dict[str, Any] | Exception:
    try:
        return _many(group, soil, opts, free)[0]
    except Exception as exc:
        return exc


def analytical_task(settings: Sequence[Setting], options: dict[str, Any]) -> list[dict[str, Any]]:
    """Rows of a chunk of analytical settings."""
    t0 = time.perf_counter()
    results = predict_settings(settings, options)
    each = (time.perf_counter() - t0) / max(len(settings), 1)
    rows = []
    for s, r in zip(settings, results):
        row = {**_base_row(s, "analytical", options), "engine": f"analytical {__version__}", "elapsed_s": each}
        if isinstance(r, Exception):
            row.update(status="error", error=f"{type(r).__name__}: {r}")
        else:
            row.update(status="ok", **r)
        rows.append(row)
    return rows


# ---------------------------------------------------------------- DEM


def toml_text(data: dict[str, Any]) -> str:
    """A TOML document of nested tables of numbers, strings, booleans and lists (enough for a scenario
    config; tomllib reads TOML but does not write it, and no dependency is taken for this)."""

    def value(v: Any) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, int):
            return str(v)
        if isinstance(v, float):
            if not math.isfinite(v):
                raise ValueError(f"no TOML form for {v!r}")
            return repr(v)
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(value(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{json.dumps(k)} = {value(x)}" for k, x in v.items()) + " }"
        raise ValueError(f"no TOML form for {v!r}")

    lines: list[str] = []

    def table(prefix: str, d: dict[str, Any]) -> None:
        plain = {k: v for k, v in d.items() if not isinstance(v, dict)}
        subs = {k: v for k, v in d.items() if isinstance(v, dict)}
        if prefix:
            lines.append(f"\n[{prefix}]")
        for k, v in plain.items():
            lines.append(f"{json.dumps(k)} = {value(v)}")
        for k, v in subs.items():
            table(f"{prefix}.{json.dumps(k)}" if prefix else json.dumps(k), v)

    table("", data)
    return "\n".join(lines).lstrip("\n") + "\n"


def _merge(base: dict[str, Any], extra: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for k, v in extra.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def dem_config_for(s: Setting, base_config: str | Path) -> dict[str, Any]:
    """The disc-run config of a setting: the base config with the setting applied (module notes)."""
    from discforce.config.schema import load_toml
    from discforce.errors import ConfigError

    base = Path(base_config)
    data = load_toml(base)
    for key in ("bed_file", "disc_stl"):
        if isinstance(data.get(key), str) and not Path(data[key]).is_absolute():
            data[key] = str((base.parent / data[key]).resolve())
    data.update(sweep=s.sweep_deg, tilt=s.tilt_deg, depth=s.depth_m, speed=s.speed_m_s)
    if s.rpm_rule == "predict":
        data["rotation"] = {"mode": "free"}
    elif s.rpm_rule == "table4":
        data["rotation"] = {"mode": "prescribed"}
    else:
        data["rotation"] = {"mode": "prescribed", "rpm": float(s.rpm_rule)}
    if s.soil != DEM_SOIL_DEFAULT:
        soil = load_toml(s.soil)
        contact = soil.get("contact")
        if not isinstance(contact, dict):
            raise ConfigError("soil", s.soil, "a DEM soil file holds a [contact] table (materials and pairs)")
        if data.get("bed_file"):
            raise ConfigError("soil", s.soil, "the base config uses a saved bed, whose materials are fixed")
        data["bed"] = _merge(data.get("bed", {}), {"contact": contact})
    return data


def dem_task(s: Setting, options: dict[str, Any], out: str | Path, engine: str) -> list[dict[str, Any]]:
    """The row of one DEM setting; ``engine`` "dem" (ours) or "dem-liggghts"."""
    from discforce.dem import RunFolder, engine_version

    t0 = time.perf_counter()
    model = engine
    row = _base_row(s, model, options)
    run_dir = Path(out) / "runs" / s.id
    row["run_dir"] = str(run_dir)
    try:
        cfg_file = Path(out) / "configs" / f"{s.id}.toml"
        cfg_file.parent.mkdir(parents=True, exist_ok=True)
        cfg_file.write_text(toml_text(dem_config_for(s, options["config"])))
        if engine == "dem":
            from discforce.dem import resume, start

            folder = RunFolder(run_dir)
            if folder.summary.is_file() or folder.has_checkpoint():
                summary = resume(run_dir, show=False)
            else:
                summary = start(cfg_file, run_dir, overwrite=True, show=False)
            row["engine"] = f"discforce-dem {engine_version()}"
        else:
            from discforce.study.liggghts_run import start_liggghts_run

            summary = start_liggghts_run(cfg_file, run_dir, np_=int(options.get("np", 1)), overwrite=True,
                                         show=False, relax_time=float(options.get("relax_time", 0.1)))
            info = json.loads((run_dir / "run.json").read_text())
            row["engine"] = f"LIGGGHTS {info.get('liggghts') or '3.8'}"
        row.update(status="ok", draught_N=summary["draught_N"], vertical_N=summary["vertical_N"],
                   side_N=summary["side_N"], torque_Nm=summary["torque_Nm"], rpm=summary["rpm"],
                   draught_sd_N=summary["draught_sd_N"], vertical_sd_N=summary["vertical_sd_N"],
                   side_sd_N=summary["side_sd_N"], window_samples=int(summary["window_samples"]),
                   resultant_N=math.sqrt(summary["draught_N"] ** 2 + summary["vertical_N"] ** 2
                                         + summary["side_N"] ** 2))
    except Exception as exc:  # a failed setting is a row with its error
        row.update(status="error", error=f"{type(exc).__name__}: {exc}")
    row["elapsed_s"] = time.perf_counter() - t0
    row["finished_at"] = _now()
    return [row]
