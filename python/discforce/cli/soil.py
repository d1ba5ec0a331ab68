"""``discforce soil from-dem BED_OR_CONFIG --out SOIL.toml``: one soil for both models.

Runs the DEM direct shear tests (soil on soil, soil on steel) on a saved bed's soil (or a bed config's,
or a direct shear config's) and writes an analytical soil file that ``discforce predict --soil`` and
``discforce paper --soil`` read (:mod:`discforce.calibrate.soil_bridge`).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import typer

from discforce.cli._common import Commands, threads_option, use_threads
from discforce.cli.dem import _guard

commands = Commands()


@commands("from-dem")
def from_dem(
    source: Path = typer.Argument(..., help="A saved bed (folder of 'discforce dem bed'), a bed or disc-run "
                                  "config (its inline bed), or a direct shear config (kind = \"lab-shear\")."),
    out: Path = typer.Option(..., "--out", help="The soil file to write (TOML)."),
    run_dir: Optional[Path] = typer.Option(None, "--run-dir", help="Run folder of the shear tests (default "
                                           "dem-runs/<soil file name>-shear; a rerun continues it)."),
    json_out: bool = typer.Option(False, "--json", help="Print the values, their sources and the shear summary."),
    threads: Optional[int] = threads_option(),
) -> None:
    """Direct shear tests in DEM on a bed's soil -> a soil file (c, phi, c_a, delta, bulk density)."""
    use_threads(threads)
    from discforce.calibrate.soil_bridge import soil_from_dem

    folder = run_dir if run_dir is not None else Path("dem-runs") / f"{out.stem}-shear"
    res = _guard(lambda: soil_from_dem(source, out, folder, show=True), folder)
    if json_out:
        typer.echo(json.dumps(res, indent=2))
        return
    v = res["values"]
    typer.echo(f"wrote {res['soil_file']}: bulk density {v['bulk_density']:.0f} kg/m^3, c {v['cohesion']:.0f} Pa, "
               f"phi {v['phi']:.2f} deg, c_a {v['adhesion']:.0f} Pa, delta {v['delta']:.2f} deg")
    for k, s in res["sources"].items():
        typer.echo(f"  {k}: {s}")
