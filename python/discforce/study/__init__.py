"""Distributed work: studies over many settings on Dask, and one DEM run on LIGGGHTS under MPI.

* :mod:`discforce.study.plan` reads a study file (a grid or a list of settings times a model);
* :mod:`discforce.study.results` is the table of finished settings (``results.parquet``);
* :mod:`discforce.study.tasks` computes one task (a chunk of analytical settings, or one DEM run);
* :mod:`discforce.study.runner` submits the tasks to dask.distributed and appends each result;
* :mod:`discforce.study.liggghts_run` runs a disc-run config on LIGGGHTS 3.8 (deck, data file, STL) and
  reads its forces back into forces.csv and summary.json;
* :mod:`discforce.study.cross_engine` runs one bed and disc on both engines, relaxed alike;
* :mod:`discforce.study.optimise` picks the best setting under constraints, from a table or directly
  over the analytical model.
"""

__all__ = ["plan", "results", "tasks", "runner", "liggghts_run", "cross_engine", "optimise"]
