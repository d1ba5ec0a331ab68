"""``discforce dem lab``: the virtual soil laboratory (direct shear, confined compression, cone penetrometer).

* ``discforce dem lab shear CONFIG [--out DIR] [--json]``: c, phi (and c_a, delta) with their intervals;
* ``discforce dem lab compress CONFIG [--out DIR] [--json]``: stress against bulk density;
* ``discforce dem lab cone CONFIG [--out DIR] [--json]``: cone index against depth.

Each runs in a run folder (checkpoints; ``discforce dem resume DIR`` continues it) and writes
summary.json there. Exit codes as ``discforce dem``'s.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any, Optional

import typer

from discforce.cli._common import Commands, default_out, threads_option, use_threads
from discforce.cli.dem import _guard

commands = Commands()


def _emit(summary: dict[str, Any], json_out: bool, lines: list[str]) -> None:
    if json_out:
        typer.echo(json.dumps(summary, indent=2))
    else:
        for line in lines:
            typer.echo(line)


def _interval(lo: float, hi: float, fmt: str) -> str:
    return f"[{format(lo, fmt)}, {format(hi, fmt)}]"


def shear_lines(s: dict[str, Any], folder: Path, wall: float) -> list[str]:
    lines = [f"direct shear in {folder}: bulk density {s['bulk_density_kg_m3']:.0f} kg/m^3, Y "
             f"{s['yield_strength_Pa']:.3g} Pa, xi soil-soil {s['cohesion_energy_density_J_m3']:g} J/m^3 "
             f"(F = xi pi a^2), soil-steel {s['adhesion_energy_density_J_m3']:g} J/m^3; {wall:.0f} s"]
    conf = f"{100 * s['confidence']:g} %"
    if s.get("cohesion_Pa") is not None:
        lines.append(f"  soil-soil (peak):     c   = {s['cohesion_Pa']:8.0f} Pa {_interval(*s['cohesion_ci_Pa'], '.0f')}, "
                     f"phi   = {s['phi_deg']:5.1f} deg {_interval(*s['phi_ci_deg'], '.1f')} ({conf})")
        ce = s.get("curved_envelope")
        if ce is not None:
            verdict = ("fits as well as the line: these normal stresses cannot tell c from curvature (test lower "
                       "ones)" if ce["fits_as_well_as_line"] else "fits worse than the line")
            lines.append(f"  through the origin:   tau = {ce['A_Pa']:.0f} Pa (sigma_n / {ce['reference_stress_Pa']:.0f} Pa)"
                         f"^{ce['b']:.3f} {_interval(*ce['b_ci'], '.3f')}, residual sd {ce['residual_sd_Pa']:.0f} Pa "
                         f"against the line's {s['residual_sd_Pa']:.0f} Pa: {verdict}")
        r = s["residual"]
        lines.append(f"  soil-soil (residual): c   = {r['cohesion_Pa']:8.0f} Pa {_interval(*r['cohesion_ci_Pa'], '.0f')}, "
                     f"phi   = {r['phi_deg']:5.1f} deg {_interval(*r['phi_ci_deg'], '.1f')}")
        for (sig, peak, res), sig_r in zip(s["points"], s["points_residual_normal_stress_Pa"]):
            lines.append(f"    sigma_n {sig:9.0f} Pa: peak {peak:9.0f} Pa; residual {res:9.0f} Pa at {sig_r:9.0f} Pa")
    if s.get("adhesion_Pa") is not None:
        lines.append(f"  soil-steel (peak):    c_a = {s['adhesion_Pa']:8.0f} Pa {_interval(*s['adhesion_ci_Pa'], '.0f')}, "
                     f"delta = {s['delta_deg']:5.1f} deg {_interval(*s['delta_ci_deg'], '.1f')} ({conf})")
        for (sig, peak, res), sig_r in zip(s["interface_points"], s["interface_points_residual_normal_stress_Pa"]):
            lines.append(f"    sigma_n {sig:9.0f} Pa: peak {peak:9.0f} Pa; residual {res:9.0f} Pa at {sig_r:9.0f} Pa")
    return lines


def compress_lines(s: dict[str, Any], folder: Path, wall: float) -> list[str]:
    st = s["stress_at_density_Pa"]
    return [f"confined compression in {folder}: {s['particles']} particles of radius "
            f"{1e3 * s['particle_radius_m']:g} mm, Y {s['yield_strength_Pa']:.3g} Pa; {wall:.0f} s",
            f"  stress at {s['bulk_density_kg_m3']:.0f} kg/m^3 (loading): "
            + (f"{st:.4g} Pa ({st / s['yield_strength_Pa']:.3g} Y)" if st is not None else "not reached"),
            f"  settled {s['settled_density_kg_m3']:.0f} kg/m^3, loaded to {s['max_density_kg_m3']:.0f} kg/m^3 at "
            f"{s['max_stress_Pa']:.4g} Pa, plate lost the soil at "
            + (f"{s['rebound_density_kg_m3']:.0f} kg/m^3" if s["rebound_density_kg_m3"] else "-")]


def cone_lines(s: dict[str, Any], folder: Path, wall: float) -> list[str]:
    mean = s["mean_cone_index_Pa"]
    lines = [f"cone penetrometer in {folder}: cone {1e3 * s['cone_diameter_m']:.2f} mm, particles "
             f"{1e3 * s['particle_diameter_m']:g} mm: size ratio {s['size_ratio']:.2f}; {wall:.0f} s"]
    if s["size_ratio_note"]:
        lines.append(f"  note: {s['size_ratio_note']}")
    lines.append("  mean cone index with the cone wholly in the soil: "
                 + (f"{mean / 1e3:.1f} kPa" if mean is not None else "-"))
    lines += [f"    depth {1e3 * p['depth_m']:6.1f} mm: {p['cone_index_Pa'] / 1e3:9.1f} kPa (sd "
              f"{p['cone_index_sd_Pa'] / 1e3:.1f})" for p in s["profile"]]
    return lines


def summary_lines(s: dict[str, Any], folder: Path, wall: float) -> list[str]:
    """The lines of a laboratory test's summary (``discforce dem resume`` prints them too)."""
    return {"lab-shear": shear_lines, "lab-compress": compress_lines, "lab-cone": cone_lines}[s["kind"]](s, folder, wall)


def _lab_command(start_name: str, lines, config: Path, out: Optional[Path], overwrite: bool, json_out: bool,
                 threads: Optional[int]) -> None:
    """One laboratory command: run the test ``discforce.dem.scenarios.<start_name>`` in its folder, then
    print its summary (``--json``) or its lines."""
    import importlib

    use_threads(threads)
    module, _, name = start_name.rpartition(".")
    start = getattr(importlib.import_module(f"discforce.dem.scenarios.{module}"), name)
    folder = out if out is not None else default_out(config)
    t0 = time.perf_counter()
    s = _guard(lambda: start(config, folder, overwrite=overwrite, show=True), folder)
    _emit(s, json_out, lines(s, folder, time.perf_counter() - t0))


_OUT_HELP = "Run folder (default dem-runs/<config name>)."
_OVERWRITE_HELP = "Replace an existing, non-empty run folder."


@commands("shear")
def shear_cmd(
    config: Path = typer.Argument(..., help="A direct shear config (kind = \"lab-shear\")."),
    out: Optional[Path] = typer.Option(None, "--out", help=_OUT_HELP),
    overwrite: bool = typer.Option(False, "--overwrite", help=_OVERWRITE_HELP),
    json_out: bool = typer.Option(False, "--json", help="Print summary.json."),
    threads: Optional[int] = threads_option(),
) -> None:
    """Direct shear test: peak and residual shear stress per normal stress, Mohr-Coulomb fit with intervals."""
    _lab_command("lab_shear.start_shear", shear_lines, config, out, overwrite, json_out, threads)


@commands("compress")
def compress_cmd(
    config: Path = typer.Argument(..., help="A confined compression config (kind = \"lab-compress\")."),
    out: Optional[Path] = typer.Option(None, "--out", help=_OUT_HELP),
    overwrite: bool = typer.Option(False, "--overwrite", help=_OVERWRITE_HELP),
    json_out: bool = typer.Option(False, "--json", help="Print summary.json."),
    threads: Optional[int] = threads_option(),
) -> None:
    """Confined compression: vertical stress against bulk density, loading and unloading."""
    _lab_command("lab_compress.start_compress", compress_lines, config, out, overwrite, json_out, threads)


@commands("cone")
def cone_cmd(
    config: Path = typer.Argument(..., help="A cone penetrometer config (kind = \"lab-cone\")."),
    out: Optional[Path] = typer.Option(None, "--out", help=_OUT_HELP),
    overwrite: bool = typer.Option(False, "--overwrite", help=_OVERWRITE_HELP),
    json_out: bool = typer.Option(False, "--json", help="Print summary.json."),
    threads: Optional[int] = threads_option(),
) -> None:
    """Cone penetrometer: cone index against depth, with the cone-to-particle size ratio."""
    _lab_command("lab_cone.start_cone", cone_lines, config, out, overwrite, json_out, threads)
