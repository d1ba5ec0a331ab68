"""``discforce calibrate TARGETS.toml``: DEM parameters fitted to measured laboratory targets.

The search and its table are :mod:`discforce.calibrate.response_surface`'s, the targets and the tests
that simulate them :mod:`discforce.calibrate.lab_targets`'. A killed calibration resumes from its table:
run the same command again.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Optional

import typer

from discforce.cli._common import Commands, threads_option, use_threads, console
from discforce.cli.dem import _guard

commands = Commands()


@commands("calibrate")
def calibrate_cmd(
    targets: Path = typer.Argument(..., help="A targets file (TOML: [soil], [tests], [[targets]], "
                                   "[[parameters]], [search])."),
    workdir: Optional[Path] = typer.Option(None, "--workdir", help="Folder of the trials' run folders "
                                           "(default: beside the table, <table name>-runs)."),
    json_out: bool = typer.Option(False, "--json", help="Print the result (fitted values, residuals, trials) as JSON."),
    threads: Optional[int] = threads_option(),
) -> None:
    """Fit DEM parameters to measured targets: a designed experiment, then response-surface steps."""
    use_threads(threads)
    use_threads(threads)
    from discforce.calibrate.lab_targets import load_targets, make_evaluator
    from discforce.calibrate.response_surface import TrialTable, search

    tf = load_targets(targets)
    work = workdir if workdir is not None else tf.table.with_name(tf.table.stem + "-runs")
    table = TrialTable(tf.table, tf.parameters, [t for t, _ in tf.targets], tf.fingerprint)
    err = console(err=True)
    names = [p.name for p in tf.parameters]

    def on_trial(t):
        vals = ", ".join(f"{n.split('.')[-1]} = {t.values[n]:.4g}" for n in names)
        sims = ", ".join(f"{k} = {v:.4g}" for k, v in t.simulated.items())
        err.print(f"trial {t.index} ({t.phase}{', from the table' if t.reused else ''}): {vals} -> {sims}; "
                  f"chi2 {t.chi2:.3g}; {t.wall_s:.0f} s")

    res = _guard(lambda: search(tf.parameters, [t for t, _ in tf.targets], make_evaluator(tf, work),
                                table, trials=tf.trials, initial=tf.initial, seed=tf.seed, on_trial=on_trial), work)
    res.extra = {"soil": tf.soil, "targets": [{"name": t.name, "value": t.value, "uncertainty": t.uncertainty, **m}
                                              for t, m in tf.targets]}
    if json_out:
        typer.echo(json.dumps(res.to_dict(), indent=2, default=float))
        return
    stop = "converged" if res.converged else "budget spent"
    typer.echo(f"best of {len(res.trials)} trials ({stop}): trial {res.best.index}, chi2 {res.best.chi2:.3g} "
               f"(table {res.table})")
    for n in names:
        sd = res.posterior_sd[n]
        flag = "  UNIDENTIFIED by these targets" if n in res.unidentified else ""
        typer.echo(f"  {n} = {res.best.values[n]:.5g} (posterior sd {sd:.2f} of its range){flag}")
    for t, meta in tf.targets:
        y, s = res.best.simulated[t.name], res.best.se[t.name]
        se = f" +- {s:.3g}" if s and math.isfinite(s) else ""
        typer.echo(f"  {t.name}: simulated {y:.5g}{se}, measured {t.value:.5g} +- {t.uncertainty:.3g}: residual "
                   f"{res.residuals[t.name]:+.2f} sigma")
