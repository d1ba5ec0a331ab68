"""Disc runs with the travelling window (engine's frozen particles): the shortcut changes nothing.

* A window that holds the whole bin freezes nothing, and the run is bitwise the run without a window
  (examples/tiny.toml on one saved bed: forces.csv byte for byte, the summary equal but for the window's
  own record and the timing).
* A windowed run killed with SIGKILL and resumed gives the same summary.json (all but its timing) and
  forces.csv as the same run uninterrupted.
* At the quick scale (examples/paper/quick/sweep45-tilt0.toml on one bed) the default window against no
  window: the means of draught, vertical and side force over the travel where both runs are engaged,
  averaged over six realisations of each, agree within two combined standard errors and within 10 %
  (see the test for why six).
"""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from discforce.config.schema import load_toml
from discforce.dem.engine import World
from discforce.dem.scenarios.disc_run import start_run
from discforce.dem.window import engine_has_frozen_particles

from test_dem_resume import CLI, _tiny_bed_toml, deterministic_summary

ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "examples" / "tiny.toml"
QUICK = ROOT / "examples" / "paper" / "quick"

pytestmark = pytest.mark.skipif(not engine_has_frozen_particles(World), reason="engine without frozen particles")


def _toml_value(v) -> str:
    return json.dumps(v) if isinstance(v, str) else repr(v)


def _with_window(src: Path, dst: Path, window: dict) -> Path:
    """``src`` (a disc-run TOML without [window]) with a [window] table."""
    text = src.read_text()
    assert "[window]" not in text
    table = "[window]\n" + "".join(f"{k} = {_toml_value(v)}\n" for k, v in window.items())
    dst.write_text(text.replace("\n[disc]", f"\n{table}\n[disc]", 1) if "\n[disc]" in text else text + "\n" + table)
    assert load_toml(dst)["window"] == window
    return dst


@pytest.fixture(scope="module")
def tiny_bed(tmp_path_factory):
    from discforce.dem.scenarios.bed import start_bed

    d = tmp_path_factory.mktemp("tiny-bed")
    cfg = d / "bed.toml"
    cfg.write_text(_tiny_bed_toml())
    start_bed(cfg, d / "bed", show=False)
    return d / "bed"


def _same_but_window(a: dict, b: dict) -> None:
    a, b = dict(a), dict(b)
    for s in (a, b):
        s.pop("timing")
        s.pop("travelling_window")
    assert a == b


@pytest.mark.slow
def test_window_over_the_whole_bin_is_bitwise_no_window(tmp_path, tiny_bed):
    whole = _with_window(TINY, tmp_path / "whole.toml", {"mode": "auto", "ahead": "10 m", "behind": "10 m",
                                                          "sides": "10 m", "below": "10 m"})
    off = start_run(TINY, tmp_path / "off", bed=tiny_bed, show=False)
    on = start_run(whole, tmp_path / "on", bed=tiny_bed, show=False)
    assert on["travelling_window"]["mode"] == "auto" and off["travelling_window"] is None
    assert on["active_particles_mean"] == on["particles"]  # nothing frozen, ever
    assert (tmp_path / "on" / "forces.csv").read_bytes() == (tmp_path / "off" / "forces.csv").read_bytes()
    _same_but_window(on, off)
    # --window off on the windowed config is the run without a window too
    off2 = start_run(whole, tmp_path / "off2", bed=tiny_bed, window="off", show=False)
    assert off2["travelling_window"] is None
    assert (tmp_path / "off2" / "forces.csv").read_bytes() == (tmp_path / "off" / "forces.csv").read_bytes()


SMALL_WINDOW = {"mode": "auto", "ahead": "40 mm", "behind": "20 mm", "sides": "10 mm", "below": "10 mm"}


def _env():
    env = dict(os.environ)
    env["DISCFORCE_CHECKPOINT_WALL_S"] = "0.2"
    return env


@pytest.mark.slow
def test_killed_windowed_run_resumes_to_the_same_summary(tmp_path, tiny_bed):
    """A window small enough to freeze most of the tiny bin (40 mm ahead, 20 mm behind, 10 mm to the sides
    and below), killed by SIGKILL once the run stage has a checkpoint with particles frozen and woken."""
    cfg = _with_window(TINY, tmp_path / "small.toml", SMALL_WINDOW)
    ref = start_run(cfg, tmp_path / "ref", bed=tiny_bed, show=False)
    assert ref["active_particles_mean"] < 0.8 * ref["particles"]  # the window does freeze

    run = tmp_path / "run"
    p = subprocess.Popen(CLI + ["dem", "run", str(cfg), "--bed", str(tiny_bed), "--out", str(run)], cwd=ROOT,
                         env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0, sent = time.monotonic(), False
    while p.poll() is None and time.monotonic() - t0 < 300:
        try:
            st = json.loads((run / "checkpoint.json").read_text())["state"]
        except (OSError, ValueError, KeyError):
            st = None
        # a checkpoint of the run stage a few window updates in
        if st is not None and st["stage"] == "run" and st["done"] > 0.3 * ref["steps"]:
            p.send_signal(signal.SIGKILL)
            sent = True
            break
        time.sleep(0.02)
    p.communicate(timeout=60)
    assert sent and p.returncode == -signal.SIGKILL
    assert not (run / "summary.json").exists()
    done = subprocess.run(CLI + ["dem", "resume", str(run), "--json"], cwd=ROOT, env=_env(), capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert deterministic_summary(run) == deterministic_summary(tmp_path / "ref")
    assert (run / "forces.csv").read_bytes() == (tmp_path / "ref" / "forces.csv").read_bytes()


FACTORS = (0.2, 0.199, 0.198, 0.201, 0.196, 0.197)  # time step factors: six realisations of each mode


@pytest.mark.long  # make test-long: twelve quick runs
def test_quick_scale_window_changes_no_steady_mean(tmp_path):
    """examples/paper/quick/sweep45-tilt0.toml with its own [window] (the default margins) against
    --window off on one quick bed, each run at six time step factors (0.2, 0.199, 0.198, 0.201, 0.196,
    0.197): twelve quick runs, about six minutes on 2 free cores (fifteen on a busy machine).

    Why not one run of each, compared on their steady means with the standard errors from each
    record's autocorrelation, as first planned: a disc run is chaotic, and at this scale (30 mm
    particles, about 320 mm of engaged travel) two runs *without* a window whose time steps differ by
    1.5 % differ in their means by 6-14 %, two to four of their combined autocorrelation standard errors.
    The scatter between realisations is several times what one record's autocorrelation says. So: each
    run's mean over the stretch of travel where both runs of its pair are engaged
    (:func:`~discforce.dem.post.run_comparison.compare_runs`: the same stretch for all twelve, to a
    force row), the mean over the six runs of each mode, and the standard error of each from the scatter
    of its six runs, s / sqrt(6). The same stretch matters: the quick bin is too short for a steady
    state (the vertical force rises by half along the record), so each run's own summary window (a
    steady window in some runs, the whole engaged record in others) would compare different parts of
    the record; with them the vertical force differed by 2.1 standard errors. Tolerances: the issue's,
    two combined standard errors (a 95 % two-sided test of equal means) and 10 % of the no-window mean.
    Measured (these factors, the engine since the pair-orientation fix of U_t): over x = 0.215-0.535 m,
    draught -0.3 %, vertical +2.1 %, side -0.4 %, at -0.13, +0.84 and -0.14 combined standard errors.
    The run is deterministic, so the outcome is too."""
    from discforce.dem.post.run_comparison import COMPONENTS as keys, compare_runs
    from discforce.dem.scenarios.bed import start_bed

    bed = tmp_path / "bed"
    start_bed(QUICK / "bed.toml", bed, show=False)
    src = QUICK / "sweep45-tilt0.toml"
    assert load_toml(src)["window"] == {"mode": "auto"}
    means = {"auto": [], "off": []}
    for f in FACTORS:
        cfg = tmp_path / f"q45-{f}.toml"
        cfg.write_text(src.read_text().replace('\nlog_interval', f"\ntime_step_factor = {f}\nlog_interval", 1))
        for mode in means:
            s = start_run(cfg, tmp_path / f"{mode}-{f}", bed=bed, window=mode, show=False)
            if mode == "auto":
                assert s["active_particles_mean"] < 0.95 * s["particles"]  # the window does freeze
        pair = compare_runs(tmp_path / f"off-{f}", tmp_path / f"auto-{f}")
        assert pair.x_range_m[1] - pair.x_range_m[0] > 0.25  # most of the bin's engaged travel
        means["off"].append([pair.components[k].mean_a for k in keys])
        means["auto"].append([pair.components[k].mean_b for k in keys])
    for j, k in enumerate(keys):
        a = np.array([m[j] for m in means["auto"]])
        b = np.array([m[j] for m in means["off"]])
        se = math.sqrt(a.var(ddof=1) / a.size + b.var(ddof=1) / b.size)
        print(f"{k}: auto {a.mean():.1f}, off {b.mean():.1f} N, difference {a.mean() - b.mean():+.1f} N "
              f"({100 * (a.mean() / b.mean() - 1):+.1f} %), combined se {se:.1f} N")
        assert abs(a.mean() - b.mean()) <= 2.0 * se, k
        assert abs(a.mean() - b.mean()) <= 0.10 * abs(b.mean()), k
