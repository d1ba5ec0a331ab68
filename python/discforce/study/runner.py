"""Run a study on dask.distributed: one task per setting (analytical settings in chunks), each finished
task's rows appended to ``OUT/results.parquet``.

* **Where.** A LocalCluster of ``workers`` processes (one thread each; default: the machine's cores) on
  this machine, or an existing scheduler by its address (``tcp://host:8786``), whose workers must be
  able to import discforce and read the study's files (a shared file system for DEM settings).
* **Resumable.** Settings whose id is in the table are skipped (:mod:`discforce.study.results`); a
  setting appears once whatever happens. Analytical chunks are cut from the whole plan and a task's rows
  are written together, so a resumed study gives the same numbers as an uninterrupted one. A failed setting is a row with its error (``retry_errors``
  runs such settings again); a task lost with its worker gives error rows for its settings and the
  others go on.
* **Progress.** A bar on stderr with the settings done, their rate and the ETA (rich).
* ``OUT/study.toml`` keeps a copy of the study file, so the folder says what it holds
  (``discforce optimise`` reads it).
"""

from __future__ import annotations

import os
import shutil
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

from discforce.errors import ConfigError
from discforce.study.plan import Setting, StudyPlan, load_study
from discforce.study.results import RESULTS_NAME, ResultsTable
from discforce.study.tasks import analytical_task, dem_task, error_rows

__all__ = ["StudyReport", "run_study", "chunks"]


@dataclass(frozen=True)
class StudyReport:
    settings: int
    skipped: int  # already in the table
    computed: int
    failed: int
    wall_s: float
    table: Path
    where: str


def chunks(settings: Sequence[Setting], size: int) -> list[list[Setting]]:
    return [list(settings[k:k + size]) for k in range(0, len(settings), size)]


def _client(scheduler: str | None, workers: int | None):
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            return Client(scheduler, timeout="20s"), None, f"scheduler {scheduler}"
        except (OSError, TimeoutError) as exc:
            raise ConfigError("--scheduler", scheduler, f"no scheduler answered there ({exc})") from None
    n = workers if workers is not None else (os.cpu_count() or 1)
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                           host="127.0.0.1")
    return Client(cluster), cluster, f"local cluster of {n} worker{'s' if n != 1 else ''}"


def _progress(show: bool, total: int, done: int):
    from rich.console import Console
    from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn,
                               TimeRemainingColumn)

    p = Progress(TextColumn("study"), BarColumn(), MofNCompleteColumn(), TextColumn("settings"),
                 TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
                 console=Console(stderr=True), disable=not show)
    task = p.add_task("study", total=total, completed=done)
    return p, task


def run_study(study_file: str | Path, out: str | Path, *, scheduler: str | None = None,
              workers: int | None = None, show: bool = True, retry_errors: bool = False) -> StudyReport:
    """Run (or continue) the study of ``study_file`` into the folder ``out`` (module notes)."""
    if scheduler is not None and workers is not None:
        raise ConfigError("--workers", workers, "give --scheduler or --workers, not both")
    if workers is not None and workers < 1:
        raise ConfigError("--workers", workers, "allowed range: an integer >= 1")
    plan: StudyPlan = load_study(study_file)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    copy = out / "study.toml"
    if Path(study_file).resolve() != copy.resolve():
        shutil.copyfile(study_file, copy)
    table = ResultsTable(out / RESULTS_NAME, retry_errors=retry_errors)
    todo = [s for s in plan.settings if s.id not in table]
    skipped = len(plan.settings) - len(todo)
    t0 = time.perf_counter()
    failed = 0
    where = "nothing to run"
    if todo:
        client, cluster, where = _client(scheduler, workers)
        progress, bar = _progress(show, len(plan.settings), skipped)
        try:
            futures = {}
            if plan.model == "analytical":
                # chunks of the whole plan, not of what is left: a task's rows land together, so a resumed
                # study computes the same chunks as an uninterrupted one, and the same bits
                for whole in chunks(plan.settings, plan.config.chunk_size):
                    group = [s for s in whole if s.id not in table]
                    if group:
                        futures[client.submit(analytical_task, group, plan.options, pure=False)] = group
            else:
                for s in todo:
                    futures[client.submit(dem_task, s, plan.options, str(out.resolve()), plan.model,
                                          pure=False)] = [s]
            from distributed import as_completed

            with progress:
                for fut in as_completed(list(futures)):
                    group = futures.pop(fut)
                    try:
                        rows = fut.result()
                    except Exception as exc:  # the task itself was lost (worker died, ...)
                        rows = error_rows(group, plan.model, plan.options, f"task failed: {type(exc).__name__}: {exc}")
                    failed += sum(r["status"] != "ok" for r in rows)
                    table.add(rows)
                    progress.advance(bar, len(group))
        finally:
            table.flush()
            client.close()
            if cluster is not None:
                cluster.close()
    else:
        table.flush()
    return StudyReport(len(plan.settings), skipped, len(todo), failed, time.perf_counter() - t0,
                       out / RESULTS_NAME, where)
