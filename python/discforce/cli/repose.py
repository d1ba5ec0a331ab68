"""Command-line entries ``discforce dem repose`` and ``discforce dem calibrate-repose``."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Optional

import typer
from rich import box
from rich.console import Console
from rich.table import Table

from discforce.cli._common import Commands, console as _console, num as _num
from discforce.errors import ConfigError

commands = Commands()
PRESETS = ("quick", "paper")


def load_repose_config(config: Optional[Path], preset: str, *, e: Optional[float] = None,
                       mu_r: Optional[float] = None, fills: Optional[int] = None, radius: Optional[str] = None,
                       seed: Optional[int] = None, threads: Optional[int] = None) -> Any:
    """The repose config of the command line: --config FILE, else the preset (quick: the module
    :mod:`discforce.dem.scenarios.repose`'s QUICK; paper: the ReposeConfig defaults), then the overrides."""
    from discforce.calibrate.repose_search import set_params
    from discforce.config.dem import ReposeConfig, load_scenario, scenario_from_dict
    from discforce.dem.scenarios.repose import quick_config

    if config is not None:
        cfg = load_scenario(config)
        if not isinstance(cfg, ReposeConfig):
            raise ConfigError("--config", str(config), 'expected a repose scenario (kind = "repose")')
    elif preset == "quick":
        cfg = quick_config()
    elif preset == "paper":
        cfg = scenario_from_dict({"kind": "repose"})
    else:
        raise ConfigError("--preset", preset, f"allowed: {', '.join(PRESETS)}")
    values = {}
    if e is not None:
        values["contact.soil_soil.restitution"] = e
    if mu_r is not None:
        values["contact.soil_soil.rolling_friction"] = mu_r
    for opt, name, v in (("--fills", "n_fills", fills), ("--seed", "seed", seed), ("--threads", "threads", threads)):
        if v is not None:
            cfg = _replace_top(cfg, opt, name, v)
    if radius is not None:
        cfg = _replace_top(cfg, "--radius", "psd", {"kind": "mono", "radius": radius})
    if values:
        opt = {"contact.soil_soil.restitution": "--e", "contact.soil_soil.rolling_friction": "--mu-r"}
        for name, v in values.items():
            try:
                cfg = set_params(cfg, {name: v})
            except ConfigError as exc:
                raise ConfigError(opt[name], v, exc.allowed) from None
    return cfg


def _replace_top(cfg: Any, option: str, name: str, value: Any) -> Any:
    from discforce.config.schema import SI

    data = {k: (SI(v) if isinstance(v, float) else v) for k in type(cfg).model_fields for v in [getattr(cfg, k)]}
    data[name] = value
    try:
        return type(cfg).model_validate(data)
    except ConfigError as exc:
        raise ConfigError(option, value, exc.allowed) from None


@commands("repose")
def repose_command(
    e: Optional[float] = typer.Option(None, "--e", help="Soil-soil restitution e (contact.soil_soil.restitution)."),
    mu_r: Optional[float] = typer.Option(None, "--mu-r", help="Soil-soil rolling friction mu_r "
                                         "(contact.soil_soil.rolling_friction)."),
    config: Optional[Path] = typer.Option(None, "--config", help="A repose scenario TOML (kind = \"repose\"); "
                                          "default: the --preset."),
    preset: str = typer.Option("quick", "--preset", help="Without --config: quick (6 mm spheres, softer Y, "
                               "about 1,300 particles, under a minute per fill on 2 cores) or paper (the "
                               "config defaults: 2 mm spheres, about 35,000 particles, hours per fill)."),
    fills: Optional[int] = typer.Option(None, "--fills", help="Random fills (n_fills)."),
    radius: Optional[str] = typer.Option(None, "--radius", help="Equal spheres of this radius, e.g. \"6 mm\" "
                                         "(a bare number is metres)."),
    seed: Optional[int] = typer.Option(None, "--seed", help="Seed of the first fill."),
    threads: Optional[int] = typer.Option(None, "--threads", help="Worker threads (default: all cores)."),
    json_out: bool = typer.Option(False, "--json", help="Print the result as JSON."),
) -> None:
    """Angle of repose (paper section 2.3): pipe lifted off a tray, heap angle over sectors and fills."""
    from discforce.dem.scenarios.repose import run_repose

    cfg = load_repose_config(config, preset, e=e, mu_r=mu_r, fills=fills, radius=radius, seed=seed,
                             threads=threads)
    out = _console()
    err = _console(err=True)
    try:
        res = run_repose(cfg, show=True, on_fill=None if json_out else lambda f: err.print(
            f"fill seed {f.seed}: {f.angle_deg:.2f} deg (sd over sectors {_num(f.heap.sd_deg)} deg), "
            f"{f.particles} particles, {f.wall_s:.0f} s"))
    except KeyboardInterrupt:
        err.print("interrupted")
        raise typer.Exit(code=130)
    if json_out:
        typer.echo(json.dumps(res.to_dict(), indent=2))
        return
    t = Table(title=f"Angle of repose, e = {res.e:g}, mu_r = {res.mu_r:g}", box=box.SIMPLE_HEAD)
    for col in ("fill seed", "angle (deg)", "sd sectors (deg)", "heap particles", "wall (s)"):
        t.add_column(col, justify="right")
    for f in res.fills:
        t.add_row(str(f.seed), f"{f.angle_deg:.2f}", _num(f.heap.sd_deg), str(f.heap_particles), f"{f.wall_s:.0f}")
    out.print(t)
    out.print(f"angle {res.angle_deg:.2f} deg; sd over sectors {_num(res.sd_sectors_deg)} deg, over fills "
              f"{_num(res.sd_fills_deg)} deg; standard error {_num(res.se_deg)} deg ({res.n_fills} fills, "
              f"{res.particles} particles of radius {res.radius * 1e3:g} mm, dt {res.time_step:.3g} s, "
              f"{res.particle_steps_per_s / 1e6:.2f} M particle-steps/s)")


def _parse_grid(text: Optional[str]) -> dict[str, list[float]]:
    """"e=0.1,0.3;contact.soil_soil.friction=0.6,0.7" -> {name: values}."""
    if not text:
        return {}
    out: dict[str, list[float]] = {}
    for part in text.split(";"):
        if not part.strip():
            continue
        name, sep, vals = part.partition("=")
        if not sep:
            raise ConfigError("--grid", part, "expected NAME=V1,V2,... (several separated by ';')")
        try:
            out[name.strip()] = [float(v) for v in vals.split(",") if v.strip()]
        except ValueError:
            raise ConfigError("--grid", part, "values must be numbers") from None
        if not out[name.strip()]:
            raise ConfigError("--grid", part, "give at least one value")
    return out


class _RowPrinter:
    """Trials as rows of one table, printed as each finishes (the header with the first)."""

    def __init__(self, console: Console, params: list[str]):
        from discforce.calibrate.repose_search import short_name

        self.console = console
        self.cols = ["trial", *(short_name(p) for p in params), "angle", "se", "sd sect", "sd fills", "wall s",
                     "note"]
        self.params = params
        self.first = True

    def __call__(self, trial: Any) -> None:
        if self.first:
            self.console.print("angles in deg: mean over fills, its standard error (se), spread over the heap's "
                               "sectors and over fills (sd); wall time in s")
        t = Table(show_header=self.first, box=box.SIMPLE_HEAD, show_edge=False, pad_edge=False, padding=(0, 1))
        for c in self.cols:
            t.add_column(c, justify="right", width=max(len(c), 7), no_wrap=True)
        m = trial.m
        t.add_row(str(trial.index), *(f"{trial.values[p]:g}" for p in self.params), f"{m.angle_deg:.2f}",
                  _num(m.se_deg), _num(m.sd_sectors_deg), _num(m.sd_fills_deg), f"{m.wall_s:.0f}",
                  "CSV" if trial.reused else "")
        self.console.print(t)
        self.first = False


@commands("calibrate-repose")
def calibrate_repose_command(
    target: Optional[float] = typer.Option(None, "--target", help="Target angle (deg); default the config's "
                                           "target_angle (29, measured, paper section 2.3)."),
    params: str = typer.Option("e,mu_r", "--params", help="Comma list of parameters: e, mu_r or dotted names "
                               "of number fields of the repose config (SI values), e.g. "
                               "contact.soil_soil.friction, contact.soil.yield_strength."),
    config: Optional[Path] = typer.Option(None, "--config", help="A repose scenario TOML; default: --preset."),
    preset: str = typer.Option("quick", "--preset", help="Without --config: quick or paper (see `dem repose`)."),
    max_trials: int = typer.Option(12, "--max-trials", help="Most trials (each a repose run of all fills)."),
    grid: Optional[str] = typer.Option(None, "--grid", help="Values of the parameters other than the main "
                                       "lever (mu_r), e.g. \"e=0.1,0.3\"; default: the config's value, then "
                                       "e = 0.1, 0.3 (or 2 x the value)."),
    tolerance: Optional[float] = typer.Option(None, "--tolerance", help="Stop within this many deg of the "
                                              "target (default: the trial's standard error)."),
    csv_path: Path = typer.Option(Path("repose-calibration.csv"), "--csv", help="Trials, one row each; a "
                                  "rerun resumes from it."),
    fills: Optional[int] = typer.Option(None, "--fills", help="Random fills per trial."),
    radius: Optional[str] = typer.Option(None, "--radius", help="Equal spheres of this radius (\"6 mm\")."),
    threads: Optional[int] = typer.Option(None, "--threads", help="Worker threads (default: all cores)."),
    json_out: bool = typer.Option(False, "--json", help="Print the trials and the chosen parameters as JSON."),
) -> None:
    """Search e and mu_r (or other parameters) for a target angle of repose, like the paper's Table 3."""
    from discforce.calibrate.repose_search import calibrate_repose, resolve_params, short_name

    names = resolve_params(params)  # a bad name fails before any run
    cfg = load_repose_config(config, preset, fills=fills, radius=radius, threads=threads)
    out = _console()
    rows = _console(err=json_out)
    printer = _RowPrinter(rows, names)
    try:
        res = calibrate_repose(cfg, names, target_deg=target, grid=_parse_grid(grid), max_trials=max_trials,
                               tolerance_deg=tolerance, csv_path=csv_path, show=True, on_trial=printer)
    except KeyboardInterrupt:
        _console(err=True).print(f"interrupted: finished trials are in {csv_path}; run the same command "
                                 "again to resume")
        raise typer.Exit(code=130)
    if json_out:
        d = res.to_dict()
        d["csv"] = str(csv_path)
        typer.echo(json.dumps(d, indent=2))
        return
    for s in res.solutions:
        fixed = ", ".join(f"{short_name(k)} = {v:g}" for k, v in s.fixed.items())
        where = f" at {fixed}" if fixed else ""
        if s.best is None:
            out.print(f"no trial{where}: {s.reason}")
            continue
        interp = f"; line through the bracketing trials: {short_name(res.main)} = {s.interpolated:.4g}" \
            if s.interpolated is not None else ""
        status = "converged" if s.converged else "not converged"
        out.print(f"{status}{where}: {short_name(res.main)} = {s.best.values[res.main]:g} gives "
                  f"{s.best.angle_deg:.2f} deg (target {res.target_deg:g}) - {s.reason}{interp}")
    ch = res.chosen
    if ch is not None:
        out.print("chosen: " + ", ".join(f"{short_name(k)} = {v:g}" for k, v in ch.values.items())
                  + f" (trial {ch.index}); trials in {csv_path}")
