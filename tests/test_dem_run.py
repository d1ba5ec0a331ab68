"""Disc run: Newton's third law on the disc, the rolling sign of the prescribed spin, summary and records."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from discforce.dem.scenarios import disc_run as R
from discforce.dem.scenarios.bed import Bed
from discforce.config.dem import scenario_from_dict
from discforce.dem.engine import STEEL, build_world, disc_frame, quat_from_matrix
from discforce.dem.post.disc_parts import split
from discforce.config.schema import load_toml
from discforce.io.tables import read_forces
from discforce.io.vtk import read_pvd

ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "examples" / "tiny.toml"


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("tiny") / "run"
    summary = R.start_run(TINY, out, show=False)
    return out, summary


def test_prescribed_spin_rolls_the_disc_forward():
    """Follow the material point of the rim that is lowest at t = 0: relative to the centre it must move
    backward (-x), at omega r cos(beta), as a disc rolling forward does; the same at tilt."""
    for sweep, tilt in ((6.0, 0.0), (45.0, 0.0), (26.0, 20.0)):
        cfg = scenario_from_dict({**load_toml(TINY), "sweep": sweep, "tilt": tilt})
        Rm = disc_frame(cfg.sweep, cfg.tilt)
        w = build_world(cfg.contact_params, (-1, -1, -1), (1, 1, 1))
        w.add_particles(np.array([[0.5, 0.5, 0.5]]), np.array([0.01]), np.array([0], dtype=np.uint16))
        w.set_time_step(1e-5)
        q = quat_from_matrix(Rm)
        i = w.add_body(R.disc_shape(cfg), (0.0, 0.0, 0.0), q, STEEL, R.disc_motion(cfg))
        r = cfg.disc.radius
        lowest_local = Rm.T @ np.array([0.0, 0.0, -1.0])
        lowest_local[2] = 0.0  # in the disc's plane
        lowest_local *= r / np.linalg.norm(lowest_local)
        assert (Rm @ lowest_local)[2] == pytest.approx(-r * math.cos(cfg.tilt), rel=1e-12)
        n = 200
        w.step(n)
        pos, qq = w.body_pose(i)
        rel = R.matrix_from_quat(qq) @ lowest_local - Rm @ lowest_local
        t = n * 1e-5
        omega = cfg.rotation.omega
        assert rel[0] < 0.0, (sweep, tilt)
        assert rel[0] == pytest.approx(-omega * r * math.cos(cfg.sweep) * t, rel=1e-3)
        assert pos[0] == pytest.approx(cfg.speed * t, rel=1e-9)


@pytest.mark.slow
def test_newtons_third_law_on_the_disc(tiny_run):
    """The particles' force on the disc (body_force) is minus the sum of the contact forces the disc
    exerts on particles (contacts() with body == disc), to round-off.

    contacts() evaluates the contacts at the world's current state (history copied, not advanced), which
    is the state the next step's forces come from: so the contacts are taken, one step is made, and its
    body_force is compared (a contact that forms in that step would be missing: such samples are left
    out, by comparing the disc's contact partners before and after). The engine sums n terms in its own
    order, a recursive sum with error below (n - 1) eps sum|f_i|; the reference is math.fsum (exactly
    rounded). Tolerance: n eps sum|f_i| per component. The same contacts split by part of the disc
    (:mod:`discforce.dem.post.disc_parts`) must add up to the same force and, within the rolling-friction
    couples, to the engine's axle torque."""
    out, _ = tiny_run
    cfg = R.load_run_config(R.RunFolder(out))
    bed = Bed.load(out / "bed")
    w = bed.world(threads=2)
    dt = R._run_time_step(w, cfg)
    plan = R.plan_run(cfg, bed.layout, bed.surface_height, dt)
    R.place_disc(w, cfg, plan)
    w.step(int(0.16 / dt))  # footprint inside the bed by then
    frame = disc_frame(cfg.sweep, cfg.tilt)
    mu_r = cfg.contact_params.soil_steel.rolling_friction
    r_max = float(np.max(w.radii()))
    eps = np.finfo(float).eps
    checked = 0
    for _ in range(8):
        w.step(37)
        c = w.contacts()
        on_disc = c["body"] == R.DISC
        centre, _ = w.body_pose(R.DISC)
        f, partners = c["force"][on_disc], set(c["a"][on_disc].tolist())
        assert f.shape[0] > 0
        w.step(1)
        body = np.asarray(w.body_force(R.DISC))
        c2 = w.contacts()
        if set(c2["a"][c2["body"] == R.DISC].tolist()) != partners:
            continue
        for k in range(3):
            ref = -math.fsum(f[:, k])
            tol = f.shape[0] * eps * float(np.abs(f[:, k]).sum())
            assert abs(body[k] - ref) <= tol, (k, body[k], ref, tol)
        # split by part of the disc (dem.post.disc_parts) the same forces add up to the same total, and
        # their torques to the engine's axle torque within the contacts' rolling-friction couples (type
        # A, each at most mu_r F_n^s r_con, r_con <= the particle's radius), which no force's moment carries
        parts = split(c["point"][on_disc], -f, np.asarray(centre), frame, cfg.disc.thickness, cfg.disc.radius,
                      cfg.disc.bevel, bed.surface_height)
        F = sum(v["F"] for v in parts.values())
        np.testing.assert_allclose(F, body, rtol=0, atol=f.shape[0] * eps * float(np.abs(f).sum()))
        tq = np.cross(c["point"][on_disc] - np.asarray(centre), -f) @ frame[:, 2]
        axle = float(np.dot(w.body_torque(R.DISC), frame[:, 2]))
        couples = mu_r * float(np.abs(c["fn_s"][on_disc]).sum()) * r_max
        rounding = f.shape[0] * eps * float(np.abs(tq).sum())
        assert abs(sum(v["torque"] for v in parts.values()) - axle) <= couples + rounding
        checked += 1
    assert checked >= 4


@pytest.mark.slow
def test_summary_has_the_required_keys_and_records(tiny_run):
    out, s = tiny_run
    assert set(R.SUMMARY_KEYS) <= set(s)
    for k in ("draught_N", "vertical_N", "side_N", "draught_sd_N", "vertical_sd_N", "side_sd_N", "rpm",
              "particles", "bulk_density", "torque_Nm"):
        assert isinstance(s[k], (int, float)) and math.isfinite(s[k]), k
    assert len(s["window_s"]) == 2 and s["window_s"][0] < s["window_s"][1]
    assert json.loads((out / "summary.json").read_text()) == s
    assert s["rpm"] == pytest.approx(46.9, rel=1e-12)  # prescribed
    assert s["draught_N"] > 0.0  # the soil resists travel
    assert {"depth_m", "ridge_m", "width_m"} <= set(s["furrow"]) and s["throw"]["moved"] > 0
    rec = read_forces(out / "forces.csv")
    assert np.allclose(rec["draught_N"], -rec["Fx_N"]) and np.all(np.diff(rec["time_s"]) > 0)
    every = round(1e-3 / s["time_step_s"])  # log_interval 1 ms in whole steps
    assert rec["time_s"].size == math.ceil(s["steps"] / every)
    assert np.all(np.diff(rec["x_m"]) > 0)  # towed forward
    entries = read_pvd(out / "snapshots" / "run.pvd")
    assert {e.part for e in entries} == {0, 1} and all((out / "snapshots" / e.file).is_file() for e in entries)
    assert (out / "furrow.csv").read_text().startswith("y_m,before_m,after_m,change_m")
    assert not (out / "checkpoint.bin").exists()  # a finished run drops its checkpoint
    # without a window every particle is computed at every step; the timing is the run's own
    assert s["particle_steps"] == s["steps"] * s["particles"] and s["active_particles_mean"] == s["particles"]
    assert s["travelling_window"] is None
    assert s["timing"]["wall_s"] >= s["timing"]["engine_s"] > 0.0
    assert s["timing"]["particle_steps_per_s"] == pytest.approx(s["particle_steps"] / s["timing"]["wall_s"])
    assert list(s)[-1] == "timing"  # last in the file: the one part that differs between two runs
    for k in ("draught", "vertical", "side"):
        assert s[f"{k}_se_N"] > 0.0 and math.isfinite(s[f"{k}_se_N"])


def test_cli_errors_are_one_line(tmp_path, capsys):
    from discforce.cli import main

    bad = tmp_path / "bad.toml"
    bad.write_text(TINY.read_text().replace("sweep = 45", "sweep = 120"))
    assert main(["dem", "run", str(bad), "--out", str(tmp_path / "a")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "sweep" in err[0]
    assert not (tmp_path / "a").exists()  # a bad config leaves no folder behind
    unstable = tmp_path / "unstable.toml"
    unstable.write_text(TINY.read_text().replace("time_step_factor = 0.3\n\n[disc]", "time_step_factor = 0.3\n"
                                                 "\n[disc]").replace("seed = 1\n", "seed = 1\ntime_step = \"1 ms\"\n"))
    assert main(["dem", "run", str(unstable), "--out", str(tmp_path / "b")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: engine:"), err


def test_paper_configs_are_the_generated_ones_and_load():
    """examples/paper/** are written by examples/make_paper_configs.py: they agree, and every file loads."""
    import importlib.util

    from discforce.config.dem import load_scenario

    spec = importlib.util.spec_from_file_location("make_paper_configs", ROOT / "examples" / "make_paper_configs.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    for scale in ("full", "quick"):
        folder = ROOT / "examples" / "paper" / scale
        assert (folder / "bed.toml").read_text() == mod.bed_file(scale)
        for sweep, tilt in mod.SETTINGS:
            f = folder / f"sweep{sweep}-tilt{tilt}.toml"
            assert f.read_text() == mod.run_file(scale, sweep, tilt), f
            cfg = load_scenario(f)
            assert math.degrees(cfg.sweep) == pytest.approx(sweep) and cfg.depth == pytest.approx(0.067)
            assert cfg.rotation.rpm is not None  # Table 4
        assert load_scenario(folder / "bed.toml").kind == "bed"
