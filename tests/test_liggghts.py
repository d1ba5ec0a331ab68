"""LIGGGHTS 3.8: the contact mapping, the files written for it, and a tiny disc run through
``--engine liggghts`` whose deck then runs unchanged under ``mpirun -np 2``.

CI installs Debian's liggghts and openmpi-bin (.ci/run); on a machine without them the runs are skipped
with that reason, the mapping and file tests still run.
"""

from __future__ import annotations

import hashlib
import math
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from discforce.config.dem import ContactParams, SoilSoil, SoilSteel
from discforce.errors import ConfigError
from discforce.io import liggghts as lg

ROOT = Path(__file__).resolve().parents[1]
TINY = ROOT / "examples" / "tiny.toml"
HAVE_LIGGGHTS = shutil.which("liggghts") is not None and shutil.which("mpirun") is not None
needs_liggghts = pytest.mark.skipif(not HAVE_LIGGGHTS, reason="liggghts or mpirun not installed "
                                    "(Debian: apt-get install liggghts openmpi-bin; CI installs them)")


def _beta(e: float) -> float:
    return 0.0 if e >= 1.0 else 1.0 / math.sqrt(1.0 + (math.pi / math.log(e)) ** 2)


@pytest.mark.parametrize("n_c, e", [(0.0, 0.1), (1.0, 0.1), (0.5, 0.1), (2.0, 0.5), (1.0, 0.9)])
def test_the_dashpot_restitution_gives_our_normal_damping(n_c, e):
    """2 beta(e_d) = n_c 2 beta(e) (eq. 27 against LIGGGHTS' dashpot); 1e-12: round-off of log/exp."""
    ed = lg.damping_restitution(n_c, e)
    assert abs(_beta(ed) - n_c * _beta(e)) < 1e-12
    if n_c == 1.0:
        assert abs(ed - e) < 1e-12
    if n_c == 0.0:
        assert ed == 1.0


def test_an_overcritical_dashpot_is_refused():
    with pytest.raises(ConfigError, match="damping_factor"):
        lg.damping_restitution(20.0, 0.1)


def test_the_type_table_is_the_walton_braun_spring_per_radius_class():
    c = ContactParams()
    radii = (0.01, 0.02)
    t = lg.type_table(c, radii)
    Y = min(c.soil.yield_strength, c.steel.yield_strength)
    assert t.n_types == 3 and t.steel == 3
    for i, ri in enumerate(radii):
        for j, rj in enumerate(radii):
            req = ri * rj / (ri + rj)
            assert t.loading_stiffness[i, j] == pytest.approx(5.0 * req * c.soil.yield_strength, rel=1e-15)
            # rolling: LIGGGHTS' lever r_eq against our r (the mean of the two radii)
            assert t.rolling_friction[i, j] == pytest.approx(c.soil_soil.rolling_friction * 0.5 * (ri + rj) / req)
        assert t.loading_stiffness[i, 2] == pytest.approx(5.0 * ri * Y)  # sphere-wall: r_eq = r
        assert t.cohesion[i, 2] == c.soil_steel.cohesion_energy_density
    assert np.allclose(t.unloading_ratio[:2, :2], 1.0 / c.soil_soil.restitution ** 2)
    # monodisperse: the rolling coefficient is doubled (shared/peers/common_props.liggghts: 0.28 -> 0.56)
    mono = lg.type_table(c, (0.015,))
    assert mono.rolling_friction[0, 0] == pytest.approx(2 * c.soil_soil.rolling_friction)
    assert list(t.soil_type(np.array([0.02, 0.01, 0.02]))) == [2, 1, 2]


def test_a_tangential_stiffness_factor_other_than_one_is_refused():
    c = ContactParams(soil_soil=SoilSoil(stiffness_factor=0.5))
    with pytest.raises(ConfigError, match="stiffness_factor"):
        lg.type_table(c, (0.01,))
    ContactParams(soil_steel=SoilSteel(stiffness_factor=1.0))  # 1 is fine


def test_the_data_file_holds_the_particles_to_the_last_bit(tmp_path):
    rng = np.random.default_rng(2)
    pos = rng.random((7, 3)) / 3.0
    r = np.full(7, 0.015)
    p = lg.write_data(tmp_path / "bed.data", np.arange(1, 8), np.ones(7, dtype=int), r, 2600.0, pos,
                      ([-1, -1, -1], [1, 1, 1]), 2, velocities=rng.random((7, 3)))
    lines = p.read_text().splitlines()
    atoms = lines[lines.index("Atoms") + 2: lines.index("Atoms") + 9]
    back = np.array([[float(v) for v in s.split()] for s in atoms])
    assert np.array_equal(back[:, 4:7], pos) and np.all(back[:, 2] == 0.03) and np.all(back[:, 3] == 2600.0)
    assert "7 atoms" in lines and "2 atom types" in lines and "Velocities" in lines


# ---------------------------------------------------------------- running LIGGGHTS


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """The tiny config through the command line with --engine liggghts (one rank)."""
    from discforce.cli import main

    out = tmp_path_factory.mktemp("lg") / "run"
    rc = main(["dem", "run", str(TINY), "--engine", "liggghts", "--np", "1", "--out", str(out), "--json"])
    assert rc == 0
    return out


@needs_liggghts
@pytest.mark.slow
def test_a_tiny_run_through_liggghts_gives_our_forces_csv_and_summary(tiny_run):
    from discforce.dem import load_disc_run_summary
    from discforce.dem.scenarios.bed import Bed
    from discforce.dem.scenarios.disc_run import RunPlan
    from discforce.dem.runner import RunFolder
    from discforce.io.tables import read_forces

    s = load_disc_run_summary(tiny_run)
    bed = Bed.load(tiny_run / "bed")
    assert s.particles == bed.report["particles"]  # no particle lost
    assert s.setting.rotation == "prescribed" and abs(s.rpm - 46.9) < 1e-9  # the config's rpm
    assert s.draught_N > 0 and s.furrow["depth_m"] > 0  # the soil resists the travel; a furrow is cut
    rec = read_forces(tiny_run / "forces.csv")
    plan = RunPlan.from_dict(RunFolder(tiny_run).info()["plan"])
    lead = rec["x_m"] + plan.footprint_x[1]  # the footprint's leading edge
    touched = np.flatnonzero(np.abs(rec["Fx_N"]) + np.abs(rec["Fz_N"]) > 0)
    assert touched.size
    # no force before the disc reaches the soil: the first contact comes as the leading edge nears the
    # entry wall x = 0, within one particle diameter (the wall's first layer) plus a log row of travel
    d = 2.0 * bed.layout.r_max
    assert -d - 0.001 <= lead[touched[0]] <= d + 0.001
    # the steady force is of the order of our engine's on the same bed (README: 'tiny' is seconds, not
    # numbers): within a factor of three, the spread of single tiny runs
    from discforce.dem.scenarios.disc_run import start_run

    ours = start_run(TINY, tiny_run.parent / "ours", bed=tiny_run / "bed", show=False)
    assert 1 / 3 < s.draught_N / ours["draught_N"] < 3


@needs_liggghts
@pytest.mark.slow
def test_the_written_deck_runs_unchanged_with_mpirun_np_2(tiny_run, tmp_path):
    from discforce.study.liggghts_run import liggghts_command

    src = tiny_run / "liggghts"
    work = tmp_path / "deck"
    work.mkdir()
    for name in (lg.DECK_NAME, lg.DATA_NAME, lg.STL_NAME):
        shutil.copyfile(src / name, work / name)
    digest = hashlib.sha256((work / lg.DECK_NAME).read_bytes()).hexdigest()
    cmd = liggghts_command(2)
    assert cmd[cmd.index("-np") + 1] == "2"
    proc = subprocess.run(cmd, cwd=work, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=600)
    log = (work / "log.liggghts").read_text()
    assert proc.returncode == 0, log[-2000:]
    assert "DISCFORCE done" in log and "on 2 procs" in log
    assert hashlib.sha256((work / lg.DECK_NAME).read_bytes()).hexdigest() == digest
    n1, r1 = lg.read_ave_time(src / lg.FORCES_NAME)
    n2, r2 = lg.read_ave_time(work / lg.FORCES_NAME)
    assert n1 == n2 and r1.shape == r2.shape and np.array_equal(r1[:, 1], r2[:, 1])  # the same record times
    # the same bed and disc: the two decompositions agree until round-off grows in the granular chaos
    # (the relaxation before the disc enters already differs in the last digits); the first contact comes
    # at the same travel to within one particle radius (15 mm, the roughness of the relaxed surface)
    f1 = np.flatnonzero(np.abs(r1[:, 2]) > 0)[0]
    f2 = np.flatnonzero(np.abs(r2[:, 2]) > 0)[0]
    row_s = float(r1[1, 1] - r1[0, 1])
    rows_per_radius = 0.015 / (2.0 / 3.6 * row_s)  # tiny.toml: 15 mm spheres, 2 km/h
    assert abs(int(f1) - int(f2)) <= rows_per_radius
    d1, d2 = lg.read_dump(src / lg.FINAL_DUMP), lg.read_dump(work / lg.FINAL_DUMP)
    assert np.array_equal(d1["id"], d2["id"])  # every particle is still there on 2 ranks


def test_a_missing_liggghts_is_one_clear_error(tmp_path, monkeypatch):
    from discforce.cli import main
    from discforce.study import liggghts_run

    monkeypatch.setattr(liggghts_run.shutil, "which", lambda name: None)
    with pytest.raises(liggghts_run.LiggghtsError, match="apt-get install liggghts"):
        liggghts_run.liggghts_command(1)


def test_a_free_disc_is_refused_on_liggghts(tmp_path, capsys):
    from discforce.cli import main

    cfg = tmp_path / "free.toml"
    cfg.write_text(TINY.read_text().replace('mode = "prescribed"\nrpm = 46.9', 'mode = "free"'))
    assert main(["dem", "run", str(cfg), "--engine", "liggghts", "--out", str(tmp_path / "o")]) == 2
    assert "rotation.mode" in capsys.readouterr().err
