"""The ``discforce`` command: one Typer app, one module per command group.

This package is the only importer of typer and the only place that turns errors into exit codes:
a user error (:class:`~discforce.errors.ConfigError`) prints one line ``error: ...`` on stderr and
exits with code 2, no traceback.
"""

from __future__ import annotations

import typer

from discforce.cli import analytical, calibrate, dem, lab, paper, repose, soil, validate
from discforce.errors import ConfigError

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Soil forces on a no-till disc seeder blade: semi-analytical model and DEM.",
    pretty_exceptions_enable=False,
)

for _module in (analytical, paper, validate):
    _module.commands.register(app)
_dem_app = typer.Typer(no_args_is_help=True, help="DEM scenarios: soil-bin bed, disc run, resume, angle of repose.")
dem.commands.register(_dem_app)
repose.commands.register(_dem_app)
_lab_app = typer.Typer(no_args_is_help=True, help="The virtual soil laboratory: direct shear, confined "
                       "compression, cone penetrometer.")
lab.commands.register(_lab_app)
_dem_app.add_typer(_lab_app, name="lab")
app.add_typer(_dem_app, name="dem")
calibrate.commands.register(app)
_soil_app = typer.Typer(no_args_is_help=True, help="Soil files for the analytical model.")
soil.commands.register(_soil_app)
app.add_typer(_soil_app, name="soil")


def main(argv: list[str] | None = None) -> int:
    try:
        app(args=argv, standalone_mode=True)
    except ConfigError as exc:
        typer.echo(f"error: {exc}", err=True)
        return 2
    except SystemExit as exc:  # typer/click exit codes (2 for usage errors)
        return int(exc.code or 0)
    return 0

