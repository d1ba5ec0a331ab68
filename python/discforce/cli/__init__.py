"""The ``discforce`` command: one Typer app, one module per command group.

This package is the only importer of typer and the only place that turns errors into exit codes:
a user error (:class:`~discforce.errors.ConfigError`) prints one line ``error: ...`` on stderr and
exits with code 2, no traceback.
"""

from __future__ import annotations

import typer

from discforce.cli import analytical, calibrate, dem, lab, paper, repose, soil, study, validate
from discforce.errors import ConfigError, DiscforceError

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Soil forces on a no-till disc seeder blade: semi-analytical model and DEM.",
    pretty_exceptions_enable=False,
)

for _module in (analytical, paper, validate, study):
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


def _version(value: bool) -> None:
    if value:
        from importlib.metadata import version

        from discforce.dem import engine_version

        typer.echo(f"discforce {version('discforce')} (engine {engine_version()})")
        raise typer.Exit()


@app.callback()
def _root(version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                       help="Print the version and exit.")) -> None:
    """Soil forces on a no-till disc seeder blade: semi-analytical model and DEM."""


# click's UsageError (bad option, missing argument, a value of the wrong type), reached through typer's
# public BadParameter whatever click typer bundles
_USAGE_ERROR = next(c for c in typer.BadParameter.__mro__ if c.__name__ == "UsageError")


def main(argv: list[str] | None = None) -> int:
    """The ``discforce`` command. Every user mistake is one line ``error: ...`` and exit code 2."""
    try:
        code = app(args=argv, standalone_mode=False)
    except ConfigError as exc:
        typer.echo(f"error: {exc}", err=True)
        return 2
    except DiscforceError as exc:  # a model outside its domain for these inputs (a ValueError), or a failure
        typer.echo(f"error: {' '.join(str(exc).split())}", err=True)
        return 2 if isinstance(exc, ValueError) else 1
    except _USAGE_ERROR as exc:  # a bad option, a missing argument, a number that is none
        message = " ".join(exc.format_message().split())
        hint = f" (see: discforce {exc.ctx.command_path.partition(' ')[2]} --help)".replace("  ", " ") if exc.ctx else ""
        typer.echo(f"error: {message}{hint}", err=True)
        return 2
    except typer.Abort:
        typer.echo("interrupted", err=True)
        return 130
    except typer.Exit as exc:
        return int(exc.exit_code or 0)
    return int(code or 0)
