"""The paper's eight settings by source: each model on each soil in a column, headed by where it came from.

A :class:`SourceColumn` holds one model's forces at the paper's settings (sweep 6, 26, 45, 90 deg x tilt
0, 20 deg, 67 mm, 2 km/h; Khosravani et al. 2023, section 2.1) and names its source:

* the semi-analytical model on a soil (:func:`analytical_column`): the preset's name or the soil file's
  path, and the soil's c, phi, c_a, delta and bulk density (with where each value came from, as the
  soil loader says: a preset, the file, a default);
* the DEM (:func:`dem_column`): the run folder (or folder of runs) given, each setting's run folder,
  and the bed each run ran in (:func:`discforce.dem.summary.load_run_bed`): its yield strength Y,
  cohesion energy density xi (a contact parameter, F = xi pi a^2; not a continuum cohesion), rolling
  friction mu_r and measured bulk density. The forces are the runs' steady means, read through the one
  loader of a run's summary.json (:func:`discforce.validate.predictions.load_dem_run`).

So ``discforce paper --soil SOIL.toml --dem-runs DIR`` shows the analytical model on the preset, the
analytical model on the soil that ``discforce soil from-dem`` wrote from a DEM bed, and the DEM on that
bed, side by side (:func:`columns_html`, :func:`columns_json`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from discforce.io.text import force_text
from discforce.validate.facts import ModelTable, model_table, paper_operation_kwargs, paper_settings

__all__ = ["SourceColumn", "analytical_column", "dem_column", "columns_html", "columns_json", "cell_text"]

FORCES = ("draught_N", "vertical_N", "side_N")


@dataclass
class SourceColumn:
    """One model's forces at the paper's settings and where they came from (module notes).

    key: short id (``analytical``, ``analytical_soil``, ``dem``, ``dem_2``, ...); model: ``analytical`` or
    ``dem``; source: the preset, soil file or run folder; parameters: the soil's (SI; angles in deg, keys
    named with their unit) or the DEM bed's, None where unknown; table: {(sweep_deg, tilt_deg):
    {draught_N, vertical_N, side_N, rpm}}; runs: the DEM run folder of each setting; notes: what was
    left out and why, and where the values came from."""

    key: str
    model: str
    source: str
    parameters: dict[str, float | None]
    table: ModelTable
    runs: dict[tuple[float, float], str] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    @property
    def heading(self) -> str:
        """The source and its parameters, in words (the column's heading)."""
        what = "semi-analytical model" if self.model == "analytical" else "DEM"
        return f"{what}, {self.source}: {parameter_text(self.parameters)}"

    def forces(self, sweep: float, tilt: float) -> dict[str, float] | None:
        for (b, t), row in self.table.items():
            if abs(b - sweep) < 1e-6 and abs(t - tilt) < 1e-6:
                return row
        return None

    def to_dict(self) -> dict[str, Any]:
        def clean(v):
            return None if isinstance(v, float) and not math.isfinite(v) else v

        settings = []
        for b, t in paper_settings():
            row = self.forces(b, t) or {}
            entry: dict[str, Any] = {"sweep_deg": b, "tilt_deg": t}
            entry.update({k: clean(row.get(k, math.nan)) for k in FORCES})
            if "error" in row:
                entry["error"] = row["error"]
            if self.model == "dem":
                entry["run"] = self.runs.get((b, t))
            settings.append(entry)
        return {"key": self.key, "model": self.model, "source": self.source, "heading": self.heading,
                "parameters": {k: clean(v) for k, v in self.parameters.items()}, "settings": settings,
                "notes": list(self.notes)}


_LABELS = {
    "cohesion_Pa": ("c", 1e-3, "kPa", ".4g"), "phi_deg": ("phi", 1.0, "deg", ".3g"),
    "adhesion_Pa": ("c_a", 1e-3, "kPa", ".4g"), "delta_deg": ("delta", 1.0, "deg", ".3g"),
    "yield_strength_Pa": ("Y", 1.0, "Pa", ".3g"),
    "cohesion_energy_density_J_m3": ("xi", 1.0, "J/m^3 (F = xi pi a^2)", "g"),
    "rolling_friction": ("mu_r", 1.0, "", "g"), "bulk_density_kg_m3": ("bulk density", 1.0, "kg/m^3", ".0f"),
}


def parameter_text(parameters: dict[str, float | None]) -> str:
    parts = []
    for k, v in parameters.items():
        name, scale, unit, fmt = _LABELS.get(k, (k, 1.0, "", "g"))
        value = "unknown" if v is None else format(v * scale, fmt)
        parts.append(f"{name} = {value}{' ' + unit if unit and v is not None else ''}")
    return ", ".join(parts)


def analytical_column(model: Callable, soil: str, options=None, key: str = "analytical") -> SourceColumn:
    """The model at the paper's settings (Table 4 rpm) on a soil preset (by name) or soil file (a path)."""
    from discforce.analytical.presets import load_soil

    obj, provenance = load_soil(soil)
    is_file = Path(soil).suffix == ".toml"
    source = f"soil file {soil}" if is_file else f"preset {soil}"
    params = {"cohesion_Pa": obj.cohesion, "phi_deg": math.degrees(obj.phi), "adhesion_Pa": obj.adhesion,
              "delta_deg": math.degrees(obj.delta), "bulk_density_kg_m3": obj.bulk_density}
    fields = {"cohesion_Pa": "cohesion", "phi_deg": "phi", "adhesion_Pa": "adhesion", "delta_deg": "delta",
              "bulk_density_kg_m3": "bulk_density"}
    by_origin: dict[str, list[str]] = {}
    for k, f in fields.items():
        by_origin.setdefault(provenance.get(f, "default (Soil)"), []).append(_LABELS[k][0])
    notes = ["; ".join(f"{', '.join(names)} from {origin}" for origin, names in by_origin.items())]
    table = model_table(model, soil=obj, options=options)
    return SourceColumn(key=key, model="analytical", source=source, parameters=params, table=table, notes=notes)


_BED_KEYS = ("yield_strength_Pa", "cohesion_energy_density_J_m3", "rolling_friction", "bulk_density_kg_m3")


def dem_column(runs_arg: str | Path, key: str = "dem") -> SourceColumn:
    """The DEM runs of one ``--dem-runs`` folder (a run folder or a folder of them) at the paper's
    settings, with each setting's run folder and the bed's parameters (module notes). A run at another
    setting (depth, speed, disc) is left out with its reason; of two runs at one setting the first in
    name order stands. Beds that differ between the runs are said in the notes, and the parameters that
    differ are written as None (unknown) in the heading."""
    from discforce.dem.summary import load_run_bed
    from discforce.validate.predictions import expand_run_dirs, load_dem_run, paper_disc_diameter, setting_mismatch

    kw = paper_operation_kwargs()
    diameter = paper_disc_diameter()
    table: ModelTable = {}
    folders: dict[tuple[float, float], str] = {}
    beds: dict[str, dict[str, float | None]] = {}
    notes: list[str] = []
    for d in expand_run_dirs([runs_arg]):
        r = load_dem_run(d)
        why = setting_mismatch(r, sweep_deg=r["sweep_deg"], tilt_deg=r["tilt_deg"], depth_m=kw["depth"],
                               speed_m_s=kw["speed"], diameter_m=diameter)
        if why is not None:
            notes.append(f"DEM run {d} left out of the paper's settings: {why}")
            continue
        at = next(((b, t) for b, t in paper_settings() if abs(b - r["sweep_deg"]) < 1e-6
                   and abs(t - r["tilt_deg"]) < 1e-6), None)
        if at is None:
            notes.append(f"DEM run {d} (sweep {r['sweep_deg']:g} deg, tilt {r['tilt_deg']:g} deg) is at none of the "
                         "paper's eight settings: left out")
            continue
        if at in table:
            notes.append(f"DEM run {d} at sweep {at[0]:g} deg, tilt {at[1]:g} deg: a second run at that setting, "
                         f"left out ({folders[at]} stands)")
            continue
        table[at] = {k: r[k] for k in (*FORCES, "rpm")}
        folders[at] = str(d)
        bed = load_run_bed(d)
        if bed is None:
            notes.append(f"DEM run {d}: no bed/bed.json in the run folder, its bed's parameters are unknown")
            beds[str(d)] = {k: None for k in _BED_KEYS}
        else:
            beds[str(d)] = {k: getattr(bed, k) for k in _BED_KEYS}
            if bed.bulk_density_kg_m3 is None:
                beds[str(d)]["bulk_density_kg_m3"] = r.get("bulk_density")
    params: dict[str, float | None] = {}
    for k in _BED_KEYS:
        values = {v[k] for v in beds.values()}
        params[k] = next(iter(values)) if len(values) == 1 else None
        if len(values) > 1:
            notes.append(f"the runs' beds differ in {_LABELS[k][0]}: " + ", ".join(
                f"{run}: {v[k]:g}" if v[k] is not None else f"{run}: unknown" for run, v in beds.items()))
    return SourceColumn(key=key, model="dem", source=f"run folder {runs_arg}", parameters=params, table=table,
                        runs=folders, notes=notes)


def cell_text(row: dict[str, float] | None) -> str:
    """'draught / vertical / side' in N, or a dash where the column has no value."""
    if row is None or "error" in row:
        return "–"
    return " / ".join("–" if not math.isfinite(row.get(k, math.nan)) else force_text(row[k]) for k in FORCES)


def columns_json(columns: list[SourceColumn]) -> dict[str, Any]:
    """metrics.json's ``by_source``: each column's source, parameters and forces at the eight settings."""
    return {"settings": "the paper's: depth 67 mm, 2 km/h, Table 4 rpm for the analytical model",
            "columns": [c.to_dict() for c in columns]}


def columns_html(columns: list[SourceColumn]) -> str:
    """The table of the eight settings with one column per source, and the sources under it."""
    import html

    head = "".join(f"<th>{html.escape(c.key)}: draught / vertical / side (N)</th>" for c in columns)
    rows = [f"<tr><th>sweep (deg)</th><th>tilt (deg)</th>{head}</tr>"]
    for b, t in paper_settings():
        cells = "".join(f"<td>{html.escape(cell_text(c.forces(b, t)))}</td>" for c in columns)
        rows.append(f"<tr><td>{b:g}</td><td>{t:g}</td>{cells}</tr>")
    sources = []
    for c in columns:
        extra = "".join(f"<br>{html.escape(n)}" for n in c.notes)
        runs = "" if not c.runs else "<br>runs: " + html.escape(", ".join(
            f"{b:g}/{t:g}: {f}" for (b, t), f in sorted(c.runs.items(), key=lambda kv: (kv[0][1], kv[0][0]))))
        sources.append(f"<li><b>{html.escape(c.key)}</b>: {html.escape(c.heading)}{runs}{extra}</li>")
    return "<table>" + "".join(rows) + "</table><ul>" + "".join(sources) + "</ul>"
