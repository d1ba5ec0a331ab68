"""Studies: settings and their ids, the results table, a killed and rerun study, a real scheduler and
worker on loopback, optimisation from the table and over the analytical model."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from discforce.analytical import Operation, Options, predict, soil_preset
from discforce.errors import ConfigError
from discforce.study.optimise import best_in_table, optimise_analytical, pareto_front, parse_constraint
from discforce.study.plan import load_study
from discforce.study.results import RESULTS_NAME, ResultsTable, read_results
from discforce.study.runner import run_study
from discforce.study.tasks import analytical_task, dem_config_for, toml_text

PYTHON = sys.executable
ENV = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1] / "python")}


def _study(tmp_path: Path, text: str, name: str = "s.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


GRID = """
kind = "study"
model = "analytical"
chunk_size = 4
[analytical]
factors = "planar"
[grid]
sweep = { start = 10, stop = 90, num = 5 }
tilt = [0, 20]
depth = ["50 mm", "67 mm"]
speed = ["2 km/h"]
rpm = ["predict", 20.0]
"""


# ---------------------------------------------------------------- plan


def test_a_grid_is_every_combination_with_stable_distinct_ids(tmp_path):
    a = load_study(_study(tmp_path, GRID))
    assert len(a.settings) == 5 * 2 * 2 * 2
    assert len({s.id for s in a.settings}) == len(a.settings)
    assert sorted({s.sweep_deg for s in a.settings}) == [10.0, 30.0, 50.0, 70.0, 90.0]
    assert {s.depth_m for s in a.settings} == {0.05, 0.067}
    b = load_study(_study(tmp_path, GRID, "again.toml"))
    assert [s.id for s in a.settings] == [s.id for s in b.settings]
    # a changed model option is a different setting
    c = load_study(_study(tmp_path, GRID.replace('"planar"', '"curved"'), "c.toml"))
    assert not {s.id for s in a.settings} & {s.id for s in c.settings}


@pytest.mark.parametrize("bad, field", [
    ("sweep = [95]", "sweep"),
    ('depth = ["-5 mm"]', "depth"),
    ('rpm = ["fast"]', "rpm"),
    ("colour = [1]", "colour"),
    ("sweep = { start = 10, stop = 90 }", "grid.sweep"),
])
def test_a_bad_setting_names_its_field_before_anything_runs(tmp_path, bad, field):
    text = f'kind = "study"\nmodel = "analytical"\n[grid]\n{bad}\n'
    with pytest.raises(ConfigError) as e:
        load_study(_study(tmp_path, text))
    assert field in str(e.value)


def test_a_list_of_settings_and_its_duplicates(tmp_path):
    text = ('kind = "study"\nmodel = "analytical"\n[[settings]]\nsweep = 26\ntilt = 20\n'
            '[[settings]]\nsweep = "26 deg"\ntilt = 20\n[[settings]]\nsweep = 45\n')
    plan = load_study(_study(tmp_path, text))
    assert len(plan.settings) == 2  # "26 deg" and 26 are one setting
    assert plan.settings[0].depth_m == 0.067 and plan.settings[0].rpm_rule == "predict"


# ---------------------------------------------------------------- tasks and table


def test_an_analytical_row_is_the_scalar_prediction_and_a_failure_is_a_row(tmp_path):
    text = GRID.replace('rpm = ["predict", 20.0]', 'rpm = ["predict", "table4"]')
    plan = load_study(_study(tmp_path, text))
    rows = analytical_task(list(plan.settings), plan.options)
    by = {r["setting_id"]: r for r in rows}
    soil = soil_preset("sandy-loam-ttt")
    for s in plan.settings:
        r = by[s.id]
        if s.rpm_rule == "table4" and s.sweep_deg != 90.0:
            assert r["status"] == "error" and "Table 4" in r["error"]  # Table 4 has sweeps 6, 26, 45, 90 only
            continue
        assert r["status"] == "ok", r["error"]
        rpm = {"table4": 0.0, "predict": None}[s.rpm_rule]  # Table 4: 0 rpm at sweep 90
        op = Operation(sweep=s.sweep_deg, tilt=s.tilt_deg, depth=s.depth_m, speed=s.speed_m_s, rpm=rpm,
                       predict_rotation=s.rpm_rule == "predict")
        p = predict(op, soil, options=Options(factors="planar"))
        # the vectorised path against the scalar model: predicted spins are roots found by bisection there
        # and by brentq here, both to 1e-10 relative, so forces agree to 1e-7 (the analytical tests' bound)
        for k in ("draught_N", "vertical_N", "side_N", "rpm"):
            assert r[k] == pytest.approx(getattr(p, k), rel=1e-7, abs=1e-7), (s, k)
        assert r["discforce_version"] and r["engine"].startswith("analytical")


def test_the_table_keeps_one_row_per_setting_and_is_always_readable(tmp_path):
    plan = load_study(_study(tmp_path, GRID))
    rows = analytical_task(list(plan.settings[:6]), plan.options)
    t = ResultsTable(tmp_path / RESULTS_NAME, flush_every_s=0.0)
    assert t.add(rows) == 6
    assert t.add(rows[:3]) == 0  # a row of a setting already present is not added again
    t.flush()
    back = pq.read_table(tmp_path / RESULTS_NAME)
    assert back.num_rows == 6
    assert back.column("setting_id").to_pylist() == [r["setting_id"] for r in rows]
    assert not list(tmp_path.glob(".*.tmp"))  # written through a temporary file renamed over the table
    again = ResultsTable(tmp_path / RESULTS_NAME)
    assert len(again) == 6 and rows[0]["setting_id"] in again


def test_toml_text_round_trips_a_scenario_config(tmp_path):
    import tomllib

    data = {"kind": "disc-run", "sweep": 26.5, "rotation": {"mode": "prescribed", "rpm": 20.0},
            "bed": {"psd": {"kind": "mono", "radius": "15 mm"}, "contact": {"soil": {"yield_strength": 1.16e6}}},
            "flags": [1, 2], "ok": True}
    assert tomllib.loads(toml_text(data)) == data


def test_a_dem_setting_overrides_the_base_config(tmp_path):
    from discforce.config.dem import scenario_from_dict

    base = Path(__file__).resolve().parents[1] / "examples" / "tiny.toml"
    text = f'kind = "study"\nmodel = "dem"\n[dem]\nconfig = "{base}"\n[[settings]]\nsweep = 30\ntilt = 10\nrpm = 12.5\n'
    plan = load_study(_study(tmp_path, text))
    cfg = scenario_from_dict(dem_config_for(plan.settings[0], plan.options["config"]))
    assert math.isclose(math.degrees(cfg.sweep), 30.0) and math.isclose(math.degrees(cfg.tilt), 10.0)
    assert cfg.rotation.rpm == 12.5 and cfg.depth == 0.03  # an axis not given keeps the base config's value


# ---------------------------------------------------------------- running


SLOW = """
kind = "study"
model = "analytical"
chunk_size = 2
[analytical]
factors = "curved"
[grid]
tilt = { start = 0, stop = 39, num = 40 }
sweep = [20, 45]
rpm = [15.0, 20.0]
"""  # every tilt is a new rake: curved factors (about 0.1 s each, solved afresh with an empty factor cache)
# make the study last a few seconds, long enough to kill it half-way


def _rows(path: Path) -> int:
    try:
        return pq.read_metadata(path).num_rows
    except Exception:  # not written yet
        return 0


@pytest.mark.slow
def test_a_study_killed_half_way_and_rerun_has_every_setting_exactly_once(tmp_path):
    study = _study(tmp_path, SLOW)
    out = tmp_path / "out"
    cmd = [PYTHON, "-m", "discforce.cli", "study", str(study), "--out", str(out), "--workers", "1"]
    env = {**ENV, "DISCFORCE_CACHE_DIR": str(tmp_path / "factor-cache")}
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    table = out / RESULTS_NAME
    deadline = time.monotonic() + 120
    while _rows(table) == 0 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)  # the command, its local cluster and its worker, all at once
    proc.wait()
    before = _rows(table)
    total = len(load_study(study).settings)
    assert 0 < before < total, f"the study was not stopped half-way ({before} of {total} rows)"
    rep = run_study(study, out, workers=1, show=False)
    assert rep.skipped == before and rep.computed == total - before
    t = read_results(out)
    ids = t.column("setting_id").to_pylist()
    assert len(ids) == len(set(ids)) == total
    assert set(ids) == {s.id for s in load_study(study).settings}
    assert set(t.column("status").to_pylist()) == {"ok"}
    again = run_study(study, out, workers=1, show=False)  # a third run has nothing left to do
    assert again.computed == 0 and read_results(out).num_rows == total
    # and the numbers are those of an uninterrupted study: the same chunks, computed here in one go
    from discforce.study.runner import chunks

    plan = load_study(study)
    expect = {r["setting_id"]: r for c in chunks(plan.settings, plan.config.chunk_size)
              for r in analytical_task(c, plan.options)}
    for r in read_results(out).to_pylist():
        assert (r["draught_N"], r["vertical_N"], r["side_N"]) == tuple(expect[r["setting_id"]][k] for k in
                                                                       ("draught_N", "vertical_N", "side_N"))


def _wait_for(path: Path, proc, seconds: float) -> None:
    deadline = time.monotonic() + seconds
    while not path.exists():
        if proc.poll() is not None or time.monotonic() > deadline:
            raise RuntimeError(f"{path} did not appear")
        time.sleep(0.1)


@pytest.mark.slow
def test_a_study_on_a_scheduler_and_worker_started_on_loopback(tmp_path):
    import json

    sched_file = tmp_path / "scheduler.json"
    procs = []
    try:
        procs.append(subprocess.Popen(
            [PYTHON, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0",
             "--dashboard-address", ":0", "--scheduler-file", str(sched_file)],
            env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True))
        _wait_for(sched_file, procs[0], 60)
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        procs.append(subprocess.Popen(
            [PYTHON, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1", "--nworkers", "1",
             "--no-dashboard", "--name", "loopback-worker"],
            env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True))
        from distributed import Client

        with Client(address, timeout="30s") as c:
            c.wait_for_workers(1, timeout=60)
            worker_pids = set(c.run(os.getpid).values())
        study = _study(tmp_path, GRID)
        rep = run_study(study, tmp_path / "out", scheduler=address, show=False)
        assert rep.where == f"scheduler {address}" and rep.computed == 40 and rep.failed == 0
        t = read_results(tmp_path / "out")
        assert t.num_rows == 40
        # computed by the worker process the test started, not by this process
        pids = {int(w.rsplit(":", 1)[1]) for w in t.column("worker").to_pylist()}
        assert pids == worker_pids and os.getpid() not in pids
    finally:
        for p in reversed(procs):
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)


def test_scheduler_and_workers_are_exclusive(tmp_path):
    with pytest.raises(ConfigError, match="--workers"):
        run_study(_study(tmp_path, GRID), tmp_path / "o", scheduler="tcp://127.0.0.1:1", workers=2, show=False)


# ---------------------------------------------------------------- optimise


def test_constraints_parse_and_refuse_nonsense():
    c = parse_constraint("vertical_N >= -200")
    assert (c.column, c.op, c.value) == ("vertical_N", ">=", -200.0)
    assert parse_constraint("side < 3e2").column == "side_N"
    for bad in ("vertical_N => 3", "vertical_N >= fast", ">= 3"):
        with pytest.raises(ConfigError, match="--subject-to"):
            parse_constraint(bad)


def test_the_pareto_front_is_the_set_of_non_dominated_points():
    rng = np.random.default_rng(3)
    a, b = rng.random(200), rng.random(200)
    front = set(pareto_front(a, b).tolist())
    for i in range(200):  # brute force: i is on the front iff no point is at least as good in both and better in one
        dominated = np.any((a <= a[i]) & (b <= b[i]) & ((a < a[i]) | (b < b[i])))
        assert (i in front) == (not dominated)


def test_the_best_row_meets_every_constraint_and_no_feasible_row_is_better(tmp_path):
    plan = load_study(_study(tmp_path, GRID))
    t = ResultsTable(tmp_path / RESULTS_NAME)
    t.add(analytical_task(list(plan.settings), plan.options))
    table = t.table()
    cons = [parse_constraint("vertical_N <= 300"), parse_constraint("side_N <= 600")]
    ch = best_in_table(table, "draught", cons)
    d = np.array(table.column("draught_N").to_pylist())
    v = np.array(table.column("vertical_N").to_pylist())
    s = np.array(table.column("side_N").to_pylist())
    ok = (v <= 300) & (s <= 600)
    assert ch.row["vertical_N"] <= 300 and ch.row["side_N"] <= 600
    assert ch.row["draught_N"] == d[ok].min() and ch.feasible == ok.sum()
    with pytest.raises(ConfigError, match="no finished setting"):
        best_in_table(table, "draught", [parse_constraint("draught_N < 0")])


def test_the_model_optimum_is_feasible_and_no_worse_than_the_grid(tmp_path):
    """SLSQP from the grid's best: its point meets the active constraint (depth >= 60 mm, within the
    optimiser's tolerance 1e-6 of the scaled margin) and its draught is at most the grid's best."""
    plan = load_study(_study(tmp_path, GRID))
    t = ResultsTable(tmp_path / RESULTS_NAME)
    t.add(analytical_task(list(plan.settings), plan.options))
    cons = [parse_constraint("depth_m >= 0.06"), parse_constraint("side_N <= 600")]
    ch = best_in_table(t.table(), "draught", cons)
    m = optimise_analytical({"sweep_deg": (10.0, 90.0), "depth_m": (0.05, 0.067)}, [ch.row],
                            {"tilt_deg": ch.row["tilt_deg"], "speed_m_s": ch.row["speed_m_s"], "soil": "sandy-loam-ttt",
                             "rpm_rule": ch.row["rpm_rule"]}, plan.options, "draught", cons)
    assert m.success
    assert m.variables["depth_m"] >= 0.06 - 1e-6 and m.outputs["side_N"] <= 600 + 1e-3
    assert m.outputs["draught_N"] <= ch.row["draught_N"] + 1e-9


@pytest.mark.slow
def test_a_dem_study_runs_each_setting_in_its_own_run_folder(tmp_path):
    """Two tiny DEM settings (seconds each) and one that cannot run: two rows with the summary's
    forces, one row with its error, and the run folders' summaries are the rows' numbers."""
    import json

    base = Path(__file__).resolve().parents[1] / "examples" / "tiny.toml"
    text = (f'kind = "study"\nmodel = "dem"\n[dem]\nconfig = "{base}"\n'
            '[[settings]]\nsweep = 45\n[[settings]]\nsweep = 30\nrpm = 40.0\n'
            '[[settings]]\nsweep = 45\ndepth = "55 mm"\n')  # so deep that the footprint is wider than the tiny bin
    rep = run_study(_study(tmp_path, text), tmp_path / "out", workers=1, show=False)
    t = read_results(tmp_path / "out").to_pylist()
    assert rep.computed == 3 and len(t) == 3
    ok = [r for r in t if r["status"] == "ok"]
    bad = [r for r in t if r["status"] != "ok"]
    assert len(ok) == 2 and len(bad) == 1 and "bed.bin_width" in bad[0]["error"]
    for r in ok:
        s = json.loads((Path(r["run_dir"]) / "summary.json").read_text())
        assert r["draught_N"] == s["draught_N"] and r["rpm"] == pytest.approx(s["rpm"])
        assert r["engine"].startswith("discforce-dem")
    assert {round(r["rpm"], 6) for r in ok} == {46.9, 40.0}
