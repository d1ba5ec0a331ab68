"""``discforce dem``: the DEM scenarios on the command line.

* ``discforce dem bed CONFIG [--out DIR]``: prepare a soil-bin bed (kind = "bed"); DIR gets bed.bin and
  bed.json, which a disc run uses through ``bed_file = "DIR"`` or ``--bed DIR``.
* ``discforce dem run CONFIG [--rotation prescribed|free] [--bed DIR] [--window auto|off] [--out DIR] [--json]``: a disc run
  (kind = "disc-run"); DIR gets forces.csv, snapshots/, furrow.csv and summary.json
  (:mod:`discforce.dem.scenarios.disc_run`, folder layout in :mod:`discforce.dem.runner`).
* ``discforce dem resume DIR``: continue a bed or a run from its last checkpoint, exactly.

Exit codes: 0 done; 1 an engine or storage error (one line naming the particle and step, or the file;
the last checkpoint is kept, so the run can be resumed once the cause is fixed); 2 a user mistake (one
line naming the field, the file or the folder); 130 interrupted by Ctrl-C, 143 by SIGTERM (a checkpoint
was written; the message gives the resume command). Progress goes to
stderr (a live bar with the ETA and particle-steps per second on a terminal, else a line every half
minute); stdout holds the result alone.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any, Optional

import typer

from discforce.cli._common import Commands, default_out as _default_out, threads_option, use_threads

commands = Commands()


def _err(message: str) -> None:
    typer.echo(message, err=True)


def _guard(fn, folder: Path):
    """Run ``fn()`` mapping the engine's errors, interrupts and storage errors to one line and an exit code."""
    from discforce.dem.engine import DemError, InvalidInputError
    from discforce.dem.runner import Interrupted, ResumeError, StorageError
    from discforce.errors import ConfigError, DiscforceError

    try:
        return fn()
    except ConfigError:
        raise  # the main entry prints it as one line and exits 2
    except Interrupted as exc:
        _err(f"interrupted: {exc}")
        raise typer.Exit(code=143 if "SIGTERM" in str(exc) else 130)
    except KeyboardInterrupt:
        _err(f"interrupted; continue from the last checkpoint with: discforce dem resume {folder}")
        raise typer.Exit(code=130)
    except (DemError, InvalidInputError) as exc:
        _err(f"error: engine: {exc} (the last checkpoint in {folder} is kept)")
        raise typer.Exit(code=1)
    except (ResumeError, StorageError) as exc:
        _err(f"error: {exc}")
        raise typer.Exit(code=1)
    except DiscforceError as exc:
        _err(f"error: {exc}")
        raise typer.Exit(code=1)
    except OSError as exc:  # a file the run needs could not be read or written
        _err(f"error: {exc.filename or folder}: {exc.strerror or exc}")
        raise typer.Exit(code=1)


def _print_bed(report: dict[str, Any], folder: Path, wall: float) -> None:
    st = report.get("stages", {})
    typer.echo(f"bed in {folder}: {report['particles']} particles, bulk density "
               f"{report['bulk_density_kg_m3']:.1f} kg/m^3 (target {report['target_bulk_density_kg_m3']:.1f}, "
               f"{100 * report['relative_error']:+.2f} %), solid fraction {report['solid_fraction']:.4f}")
    typer.echo(f"  surface height {1e3 * report['surface_height_m']:.2f} mm (roughness "
               f"{1e3 * report['surface_roughness_m']:.2f} mm), coordination number "
               f"{report['coordination_number']:.2f} ({report['coordination_loaded']:.2f} loaded), mean overlap "
               f"{report['mean_overlap_ratio']:.3f} r_eq, compaction cycles {st.get('cycle', 1)}")
    typer.echo(f"  simulated {report['time_s']:.3f} s in {report['steps']} steps of {report['time_step_s']:.3g} s; "
               f"wall {wall:.1f} s")


def _print_summary(s: dict[str, Any], folder: Path, wall: float | None) -> None:
    set_ = s["setting"]
    typer.echo(f"disc run in {folder}: sweep {set_['sweep_deg']:g} deg, tilt {set_['tilt_deg']:g} deg, depth "
               f"{1e3 * set_['depth_m']:g} mm, {set_['rotation']} rotation; {s['particles']} particles, bulk "
               f"density {s['bulk_density']:.1f} kg/m^3")
    for k in ("draught", "vertical", "side"):
        typer.echo(f"  {k:9s} {s[f'{k}_N']:10.1f} N   sd {s[f'{k}_sd_N']:8.1f} N")
    typer.echo(f"  torque    {s['torque_Nm']:10.2f} N m sd {s['torque_sd_Nm']:8.2f} N m")
    typer.echo(f"  rpm       {s['rpm']:10.2f}     sd {s['rpm_sd']:8.2f}")
    typer.echo(f"  window {s['window_s'][0]:.3f}..{s['window_s'][1]:.3f} s ({s['window_source']}); furrow depth "
               f"{1e3 * (s['furrow']['depth_m'] or 0):.1f} mm, throw {s['throw']['moved']} particles, mean dy "
               f"{1e3 * s['throw']['mean_dy_m']:.1f} mm" + (f"; wall {wall:.1f} s" if wall is not None else ""))
    if s.get("particle_steps") is not None:
        timing = s.get("timing") or {}
        rate = f", {timing['particle_steps_per_s'] / 1e6:.2f} M/s over {timing['wall_s']:.1f} s" if timing else ""
        typer.echo(f"  {s['particle_steps']:.3e} particle-steps ({s['active_particles_mean']:.0f} particles active "
                   f"on average{', window ' + s['travelling_window']['mode'] if s.get('travelling_window') else ''})"
                   f"{rate}")


@commands("bed")
def bed_cmd(
    config: Path = typer.Argument(..., help="A bed scenario TOML (kind = \"bed\")."),
    out: Optional[Path] = typer.Option(None, "--out", help="Run folder (default dem-runs/<config name>)."),
    overwrite: bool = typer.Option(False, "--overwrite", help="Replace an existing, non-empty run folder."),
    json_out: bool = typer.Option(False, "--json", help="Print the bed report as JSON."),
    threads: Optional[int] = threads_option(),
) -> None:
    """Prepare a soil-bin bed: fill, settle, compact, release, relax; save bed.bin and bed.json."""
    use_threads(threads)
    from discforce.dem.scenarios.bed import start_bed

    folder = out if out is not None else _default_out(config)
    t0 = time.perf_counter()
    bed = _guard(lambda: start_bed(config, folder, overwrite=overwrite, show=True), folder)
    if json_out:
        typer.echo(json.dumps(bed.report, indent=2))
    else:
        _print_bed(bed.report, folder, time.perf_counter() - t0)


@commands("run")
def run_cmd(
    config: Path = typer.Argument(..., help="A disc-run scenario TOML (kind = \"disc-run\")."),
    rotation: Optional[str] = typer.Option(None, "--rotation", help="prescribed (Table 4 rpm or rotation.rpm) "
                                           "or free (the disc predicts its rpm); default: the config's."),
    bed: Optional[Path] = typer.Option(None, "--bed", help="A saved bed (folder of 'discforce dem bed') instead "
                                       "of the config's."),
    window: Optional[str] = typer.Option(None, "--window", help="auto (compute only the window that travels "
                                         "with the disc, [window] of the config) or off (every particle); "
                                         "default: the config's."),
    out: Optional[Path] = typer.Option(None, "--out", help="Run folder (default dem-runs/<config name>)."),
    overwrite: bool = typer.Option(False, "--overwrite", help="Replace an existing, non-empty run folder."),
    json_out: bool = typer.Option(False, "--json", help="Print summary.json."),
    threads: Optional[int] = threads_option(),
    engine: str = typer.Option("discforce", "--engine", help="discforce (this package's engine) or liggghts "
                               "(LIGGGHTS 3.8 under mpirun: discforce.study.liggghts_run)."),
    np_: int = typer.Option(1, "--np", help="MPI ranks for --engine liggghts."),
    export: Optional[Path] = typer.Option(None, "--export", help="Folder for the LIGGGHTS deck, data file and "
                                          "STL (default OUT/liggghts)."),
) -> None:
    """Tow a disc through a bed; log forces, snapshots; write the steady-state summary."""
    use_threads(threads)
    from discforce.dem.scenarios.disc_run import start_run
    from discforce.errors import ConfigError

    folder = out if out is not None else _default_out(config)
    t0 = time.perf_counter()
    if engine == "liggghts":
        from discforce.study.liggghts_run import start_liggghts_run

        if rotation is not None:
            raise ConfigError("--rotation", rotation, "set the rotation in the config for --engine liggghts")
        if window is not None:
            raise ConfigError("--window", window, "the window is a discforce engine feature (use --engine discforce)")
        s = _guard(lambda: start_liggghts_run(config, folder, np_=np_, export=export, bed=bed,
                                              overwrite=overwrite, show=True), folder)
    elif engine != "discforce":
        raise ConfigError("--engine", engine, "discforce or liggghts")
    else:
        s = _guard(lambda: start_run(config, folder, rotation=rotation, bed=bed, window=window,
                                     overwrite=overwrite, show=True), folder)
    if json_out:
        typer.echo(json.dumps(s, indent=2))
    else:
        _print_summary(s, folder, time.perf_counter() - t0)


@commands("resume")
def resume_cmd(
    folder: Path = typer.Argument(..., help="A run folder of 'discforce dem bed' or 'discforce dem run'."),
    json_out: bool = typer.Option(False, "--json", help="Print the summary (or bed report) as JSON."),
    threads: Optional[int] = threads_option(),
) -> None:
    """Continue a bed or a disc run from its last checkpoint; the result is the same as without the stop."""
    use_threads(threads)
    from discforce.dem import resume

    t0 = time.perf_counter()
    res = _guard(lambda: resume(folder, show=True), folder)
    if json_out:
        typer.echo(json.dumps(res if isinstance(res, dict) else res.report, indent=2))
    elif isinstance(res, dict) and str(res.get("kind", "")).startswith("lab-"):
        from discforce.cli.lab import summary_lines

        for line in summary_lines(res, folder, time.perf_counter() - t0):
            typer.echo(line)
    elif isinstance(res, dict):
        _print_summary(res, folder, time.perf_counter() - t0)
    else:
        _print_bed(res.report, folder, time.perf_counter() - t0)


@commands("compare")
def compare_cmd(
    run_a: Path = typer.Argument(..., help="A disc-run folder (the reference)."),
    run_b: Path = typer.Argument(..., help="A disc-run folder of the same setting."),
    json_out: bool = typer.Option(False, "--json", help="Print the comparison as JSON."),
) -> None:
    """Mean forces of two runs over their common engaged travel, with standard errors from each record's
    autocorrelation, and the difference in combined standard errors (below 2: no difference at the records'
    precision)."""
    from discforce.dem.post.run_comparison import compare_runs
    from discforce.errors import ConfigError

    for name, folder in (("run_a", run_a), ("run_b", run_b)):
        if not (folder / "forces.csv").is_file():
            raise ConfigError(name, str(folder), "a disc-run folder with forces.csv")
    try:
        c = compare_runs(run_a, run_b)
    except ValueError as e:
        raise ConfigError("runs", f"{run_a}, {run_b}", str(e)) from None
    if json_out:
        typer.echo(json.dumps(c.as_dict(), indent=2))
        return
    lo, hi = c.x_range_m
    typer.echo(f"common engaged travel x = {lo:.3f} .. {hi:.3f} m ({c.samples[0]} and {c.samples[1]} rows)")
    for key, k in c.components.items():
        typer.echo(f"  {key[:-2]:9s} {k.mean_a:9.1f} +- {k.se_a:6.1f}  vs {k.mean_b:9.1f} +- {k.se_b:6.1f} N: "
                   f"{k.difference:+8.1f} N ({100 * k.relative_difference:+.1f} %), "
                   f"{k.difference_in_se:+.2f} combined se")
