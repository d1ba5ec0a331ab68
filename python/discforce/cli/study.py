"""``discforce study`` and ``discforce optimise``: studies over many settings, and the best setting.

* ``discforce study STUDY.toml [--scheduler ADDRESS | --workers N] [--out DIR] [--retry-errors]``:
  every setting of the study on dask.distributed, one row per finished setting in DIR/results.parquet
  (:mod:`discforce.study.runner`); run it again to continue a stopped study.
* ``discforce optimise STUDY_DIR --minimise draught --subject-to "vertical_N >= -200" [--against
  vertical_N] [--analytical]``: the best setting of the table under the constraints, the Pareto figure
  (STUDY_DIR/pareto-<objective>-<against>.png), and with ``--analytical`` the continuous optimum of the
  analytical model within the study's ranges (:mod:`discforce.study.optimise`).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import List, Optional

import typer

from discforce.cli._common import Commands, echo_json

commands = Commands()


@commands("study")
def study_cmd(
    study: Path = typer.Argument(..., help="A study TOML (kind = \"study\": a grid or list of settings, a model)."),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help="Address of a running dask scheduler "
                                            "(tcp://host:port); default: a local cluster."),
    workers: Optional[int] = typer.Option(None, "--workers", help="Workers of the local cluster "
                                          "(default: the machine's cores)."),
    out: Optional[Path] = typer.Option(None, "--out", help="Study folder (default studies/<study name>)."),
    retry_errors: bool = typer.Option(False, "--retry-errors", help="Run failed settings again."),
    json_out: bool = typer.Option(False, "--json", help="Print the report as JSON."),
) -> None:
    """Run every setting of a study (resumable); results in OUT/results.parquet."""
    from discforce.study.runner import run_study

    folder = out if out is not None else Path("studies") / study.stem
    rep = run_study(study, folder, scheduler=scheduler, workers=workers, show=not json_out,
                    retry_errors=retry_errors)
    d = {"settings": rep.settings, "skipped": rep.skipped, "computed": rep.computed, "failed": rep.failed,
         "wall_s": rep.wall_s, "table": str(rep.table), "where": rep.where}
    if json_out:
        echo_json(d)
        return
    typer.echo(f"study {study}: {rep.settings} settings, {rep.skipped} already done, {rep.computed} computed "
               f"({rep.failed} failed) on {rep.where} in {rep.wall_s:.1f} s")
    typer.echo(f"  table: {rep.table}")


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}" if math.isfinite(v) else "-"
    return str(v)


@commands("optimise")
def optimise_cmd(
    study_dir: Path = typer.Argument(..., help="A study folder (results.parquet, study.toml)."),
    minimise: Optional[str] = typer.Option(None, "--minimise", help="Column to minimise (draught, vertical, "
                                           "side, or a column name)."),
    maximise: Optional[str] = typer.Option(None, "--maximise", help="Column to maximise instead."),
    subject_to: Optional[List[str]] = typer.Option(None, "--subject-to", help="A constraint \"COLUMN OP VALUE\" "
                                         "(OP: >= <= > <); repeat for more."),
    against: str = typer.Option("vertical_N", "--against", help="Second force of the Pareto figure."),
    against_sense: str = typer.Option("min", "--against-sense", help="min, max or abs: which way the second "
                                      "force is better."),
    analytical: bool = typer.Option(False, "--analytical", help="Also optimise the analytical model directly "
                                    "within the study's ranges (SLSQP from the table's best settings)."),
    json_out: bool = typer.Option(False, "--json", help="Print the result as JSON."),
) -> None:
    """The best setting of a study under constraints, with the trade-off figure."""
    from discforce.errors import ConfigError
    from discforce.study.optimise import best_in_table, best_rows, column_name, optimise_analytical, pareto_figure, \
        parse_constraint
    from discforce.study.plan import load_study
    from discforce.study.results import RESULTS_NAME, read_results

    if (minimise is None) == (maximise is None):
        raise ConfigError("--minimise", minimise, "give one of --minimise or --maximise")
    if not (study_dir / RESULTS_NAME).is_file():
        raise ConfigError("STUDY_DIR", str(study_dir), f"no {RESULTS_NAME} here (run discforce study first)")
    objective = column_name(minimise or maximise)
    cons = [parse_constraint(c) for c in subject_to or []]
    table = read_results(study_dir)
    choice = best_in_table(table, objective, cons, maximise=maximise is not None)
    fig = pareto_figure(table, objective, against, cons, choice.row,
                        study_dir / f"pareto-{objective}-{column_name(against)}.png", against_sense=against_sense)
    keys = ("sweep_deg", "tilt_deg", "depth_m", "speed_m_s", "soil", "rpm_rule", "draught_N", "vertical_N",
            "side_N", "rpm", "setting_id")
    result = {"objective": objective, "sense": "max" if maximise else "min", "constraints": [str(c) for c in cons],
              "feasible": choice.feasible, "finished": choice.total,
              "best": {k: choice.row.get(k) for k in keys}, "figure": str(fig)}
    if analytical:
        plan = load_study(study_dir / "study.toml")
        if plan.model != "analytical":
            raise ConfigError("--analytical", plan.model, "the study's model must be analytical")
        bounds = {}
        for k in ("sweep_deg", "tilt_deg", "depth_m"):
            vals = [getattr(s, k) for s in plan.settings]
            if max(vals) > min(vals):
                bounds[k] = (min(vals), max(vals))
        fixed = {k: choice.row[k] for k in ("sweep_deg", "tilt_deg", "depth_m", "speed_m_s", "soil", "rpm_rule")
                 if k not in bounds}
        starts = [choice.row] + best_rows(table, objective, cons, 3, maximise=maximise is not None)[1:]
        m = optimise_analytical(bounds, starts, fixed, plan.options, objective, cons,
                                maximise=maximise is not None)
        result["analytical"] = {"variables": m.variables, "fixed": m.fixed, "outputs": m.outputs,
                                "success": m.success, "message": m.message, "evaluations": m.evaluations}
    if json_out:
        echo_json(result)
        return
    b = result["best"]
    typer.echo(f"best of {choice.feasible} feasible settings (of {choice.total} finished): "
               f"{result['sense']} {objective} subject to {', '.join(result['constraints']) or 'nothing'}")
    typer.echo("  " + ", ".join(f"{k} {_fmt(b[k])}" for k in keys[:-1]))
    if analytical:
        a = result["analytical"]
        typer.echo(f"analytical optimum ({a['evaluations']} evaluations, {'feasible' if a['success'] else 'NOT feasible'}): "
                   + ", ".join(f"{k} {_fmt(v)}" for k, v in a["variables"].items()) + "; "
                   + ", ".join(f"{k} {_fmt(a['outputs'][k])}" for k in ("draught_N", "vertical_N", "side_N", "rpm")))
    typer.echo(f"  figure: {fig}")


@commands("cross-engine")
def cross_engine_cmd(
    config: Path = typer.Argument(..., help="A disc-run config (prescribed rpm)."),
    bed: Path = typer.Option(..., "--bed", help="A saved bed (folder of 'discforce dem bed')."),
    out: Path = typer.Option(Path("cross-engine"), "--out", help="Folder for both runs and comparison.json."),
    np_: int = typer.Option(2, "--np", help="MPI ranks for LIGGGHTS."),
    relax_time: float = typer.Option(0.1, "--relax-time", help="Relaxation of the exported bed in both "
                                     "engines before the disc enters (s)."),
    json_out: bool = typer.Option(False, "--json", help="Print comparison.json."),
) -> None:
    """One bed and disc on our engine and on LIGGGHTS 3.8, relaxed alike; steady forces side by side."""
    from discforce.study.cross_engine import cross_engine_check

    r = cross_engine_check(config, bed, out, np_=np_, relax_time=relax_time, show=not json_out)
    if json_out:
        echo_json(r)
        return
    a, b = r["discforce"], r["liggghts"]
    typer.echo(f"cross-engine check in {out}: {r['bed']['particles']} particles, relaxed {relax_time:g} s "
               f"(surface rise {1e3 * r['bed']['rise_discforce_m']:.2f} mm ours, "
               f"{1e3 * r['bed']['rise_liggghts_m']:.2f} mm LIGGGHTS)")
    typer.echo(f"  {'':9s} {'discforce':>18s} {'LIGGGHTS':>18s} {'difference':>22s}")
    for k in ("draught", "vertical", "side"):
        d = r["difference"][k]
        typer.echo(f"  {k:9s} {a[k + '_N']:9.1f} +- {a[k + '_se_N']:5.1f} {b[k + '_N']:9.1f} +- {b[k + '_se_N']:5.1f}"
                   f" {d['liggghts_minus_discforce_N']:+9.1f} N ({100 * d['relative']:+.0f} %, "
                   f"{d['in_se']:+.1f} se)")
