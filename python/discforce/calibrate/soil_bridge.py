"""The bridge: one soil for both models. DEM direct shear tests on a bed's soil -> an analytical soil file.

:func:`soil_from_dem` runs the virtual direct shear test (soil on soil and soil on steel,
:func:`discforce.dem.run_shear`) on the soil of a saved bed, a bed config or a direct shear config,
and writes a soil file (the format of ``discforce/data/soils/*.toml``: ``[values]`` and ``[sources]``)
that ``discforce predict --soil FILE`` and ``discforce paper --soil FILE`` read:

* bulk_density: the bed's measured bulk density (a saved bed) or its target (a config);
* cohesion c and phi: the peak Mohr-Coulomb line of the soil-soil test;
* adhesion c_a and delta: the peak line of the soil-steel test;
* surcharge: 0 (the bin's surface carries nothing).

A bed (folder or config) is tested in a box scaled to its particles (:func:`shear_config_for_bed`):
ten particle diameters across and six high (the least that ASTM D3080 allows, to keep the cost of a
paper-scale bed's tests down), at 10, 20 and 40 kPa, each sample compacted to the bed's bulk
density first (the bed's state). The analytical model's ranges are kept: a negative fitted c or c_a is
written as 0, a delta above phi as phi, and each such change is said in ``[sources]``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from discforce.errors import ConfigError

__all__ = ["shear_config_for_bed", "soil_from_dem", "soil_values", "write_soil_file", "BOX_DIAMETERS",
           "BOX_HEIGHTS", "NORMAL_STRESSES"]

BOX_DIAMETERS = 10.0  # box diameter in particle diameters (ASTM D3080's least)
BOX_HEIGHTS = 6.0  # sample height in particle diameters (ASTM D3080's least)
NORMAL_STRESSES = ("10 kPa", "20 kPa", "40 kPa")  # (choice: the disc's passive zone at 67 mm)


def shear_config_for_bed(bed_source: str | Path, contact: Any = None, psd: Any = None,
                         bulk_density: float | None = None):
    """A direct shear config for a saved bed (``bed_file``) or for the given soil (module notes)."""
    from discforce import dem

    data: dict[str, Any] = {"kind": "lab-shear", "normal_stresses": list(NORMAL_STRESSES)}
    if contact is None:
        data["bed_file"] = str(bed_source)
        bed = json.loads((Path(bed_source) / "bed.json").read_text())
        r_max = max(float(r) for r in dem.BedConfig.model_validate(bed["config"]).psd.radii)
    else:
        data.update(contact=contact.model_dump(), psd=psd.model_dump(), bulk_density=bulk_density)
        r_max = max(psd.radii)
    d = 2.0 * r_max
    data.update(box_diameter=BOX_DIAMETERS * d, box_height=BOX_HEIGHTS * d)
    return dem.scenario_from_dict(data)


def _shear_config(source: str | Path):
    from discforce import dem

    p = Path(source)
    if p.is_dir() or p.name == "bed.json":
        folder = p if p.is_dir() else p.parent
        if not (folder / "bed.json").is_file():
            raise ConfigError("BED_OR_CONFIG", str(source), "not a saved bed (bed.json expected) nor a config file")
        return shear_config_for_bed(folder.resolve()), f"the saved bed {folder}"
    cfg = dem.load_scenario(p)
    if isinstance(cfg, dem.ShearConfig):
        return cfg, f"the direct shear config {p}"
    if isinstance(cfg, dem.BedConfig):
        return shear_config_for_bed(p, cfg.contact, cfg.psd, cfg.bulk_density), f"the bed config {p}"
    if isinstance(cfg, dem.DiscRunConfig) and cfg.bed_file is None:
        b = cfg.bed
        return shear_config_for_bed(p, b.contact, b.psd, b.bulk_density), f"the inline bed of {p}"
    raise ConfigError("BED_OR_CONFIG", str(source), 'expected a saved bed, a bed config or a "lab-shear" config')


def soil_values(summary, origin: str) -> tuple[dict[str, float], dict[str, str]]:
    """Soil fields (SI, angles in deg) and their sources from a direct shear summary
    (:class:`discforce.dem.ShearSummary`; module notes)."""
    soil, steel = summary.soil_line, summary.interface_line
    if soil is None or steel is None:
        raise ConfigError("interface", "false", "the bridge needs both the soil-soil and the soil-steel test")
    conf = f"{100 * summary.confidence:g} % interval"
    vals = {"bulk_density": summary.bulk_density_kg_m3, "cohesion": soil.cohesion_Pa,
            "adhesion": steel.adhesion_Pa, "phi": soil.phi_deg, "delta": steel.delta_deg, "surcharge": 0.0}
    src = {"bulk_density": f"DEM: bulk density of {origin}",
           "cohesion": "DEM direct shear, soil-soil peak line: c = {:.0f} Pa, {} [{:.0f}, {:.0f}] Pa".format(
               vals["cohesion"], conf, *soil.cohesion_ci_Pa),
           "adhesion": "DEM direct shear, soil-steel peak line: c_a = {:.0f} Pa, {} [{:.0f}, {:.0f}] Pa".format(
               vals["adhesion"], conf, *steel.adhesion_ci_Pa),
           "phi": "DEM direct shear, soil-soil peak line: phi = {:.2f} deg, {} [{:.2f}, {:.2f}] deg".format(
               vals["phi"], conf, *soil.phi_ci_deg),
           "delta": "DEM direct shear, soil-steel peak line: delta = {:.2f} deg, {} [{:.2f}, {:.2f}] deg".format(
               vals["delta"], conf, *steel.delta_ci_deg),
           "surcharge": "no load on the surface"}
    for key in ("cohesion", "adhesion"):
        if vals[key] < 0.0:
            src[key] += "; written as 0 (the analytical model takes c >= 0)"
            vals[key] = 0.0
    if not 0.0 < vals["phi"] < 50.0:
        raise ConfigError("phi", vals["phi"], "the fitted friction angle is outside the analytical model's "
                          "range 0 < phi < 50 deg")
    if vals["delta"] > vals["phi"]:
        src["delta"] += f"; written as phi = {vals['phi']:.2f} deg (the model takes delta <= phi)"
        vals["delta"] = vals["phi"]
    if vals["delta"] < 0.0:
        src["delta"] += "; written as 0"
        vals["delta"] = 0.0
    return vals, src


def write_soil_file(path: str | Path, vals: dict[str, float], src: dict[str, str], header: str) -> Path:
    units = {"bulk_density": "kg/m^3", "cohesion": "Pa", "adhesion": "Pa", "phi": "deg", "delta": "deg",
             "surcharge": "Pa"}
    lines = [f"# {line}" for line in header.splitlines()] + ["", "[values]"]
    lines += [f'{k} = "{vals[k]:.6g} {units[k]}"' for k in units]
    lines += ["", "[sources]"] + [f"{k} = {json.dumps(src[k])}" for k in units]
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text("\n".join(lines) + "\n")
    return p


def soil_from_dem(source: str | Path, out: str | Path, run_dir: str | Path, *, show: bool = False
                  ) -> dict[str, Any]:
    """Run the shear tests on ``source``'s soil in ``run_dir`` and write the soil file ``out``; returns
    {"soil_file", "values", "sources", "shear"}. The file is read back through the analytical model's
    soil loader, so a file that ``discforce predict --soil`` refuses is never left as a result."""
    from discforce import dem
    from discforce.analytical.presets import soil_preset

    cfg, origin = _shear_config(source)
    summary = dem.run_shear(cfg, run_dir, show=show)
    vals, src = soil_values(summary, origin)
    header = (f"Soil from DEM direct shear tests on {origin} (discforce soil from-dem; run folder {run_dir}).\n"
              f"DEM contact parameters: Y = {summary.yield_strength_Pa:.4g} Pa, cohesion energy density "
              f"xi = {summary.cohesion_energy_density_J_m3:g} J/m^3 soil-soil and "
              f"{summary.adhesion_energy_density_J_m3:g} J/m^3 soil-steel (contact force F = xi pi a^2).\n"
              "c and c_a below are continuum cohesion and adhesion (Pa), fitted, not the energy densities.")
    path = write_soil_file(out, vals, src, header)
    soil_preset(str(path))  # the analytical loader accepts it (a ConfigError otherwise)
    return {"soil_file": str(path), "values": vals, "sources": src, "shear": dem.summary_json(summary)}

