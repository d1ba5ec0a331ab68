"""The angle-of-repose rig in the DEM engine, and its commands.

The heap tests use the quick preset (paper geometry and speeds, Y = 1e5 Pa with xi scaled alike) with
8 mm spheres and the pipe filled to 200 mm (366 particles), one fill: about 8-20 s per run on 2 cores.
Measured (seed 1): mu_r = 0.1 -> 20.4 deg and 0.3 -> 39.4 deg, sd over the 8 sectors 6-8 deg (8 mm
spheres leave about 5 profile points per sector flank: the quick preset's 6 mm spheres and 4 fills
are for numbers).
"""

import json
import math
import sys
import types
from pathlib import Path

import numpy as np
import pytest
import typer

from discforce.calibrate.repose_search import config_fingerprint, set_params
from discforce.config.dem import load_scenario, psd_mean_volume
from discforce.dem.scenarios.repose import (
    PACKED_SOLID_FRACTION,
    QUICK,
    equal_sphere_time_step,
    fill_positions,
    particles_for_fill,
    quick_config,
    run_repose,
)
from discforce.errors import ConfigError

EXAMPLES = Path(__file__).resolve().parents[1] / "examples" / "repose"
MU = "contact.soil_soil.rolling_friction"
TINY = {"psd": {"kind": "mono", "radius": "8 mm"}, "n_fills": 1, "fill_height": "200 mm",
        "settle_time_max": "0.5 s", "heap_time_max": "1.5 s"}


def tiny(mu_r):
    return set_params(quick_config(**TINY), {MU: mu_r})


# ---------------------------------------------------------------- cheap


def test_quick_preset_matches_example_file():
    assert load_scenario(EXAMPLES / "quick.toml") == quick_config()
    cfg = quick_config()
    # the documented scaling: Y and both xi by the same factor, so 2 pi xi / (5 Y) is kept
    default = load_scenario(EXAMPLES / "paper.toml").contact
    ratio = cfg.contact.soil.yield_strength / default.soil.yield_strength
    assert math.isclose(cfg.contact.soil_soil.cohesion_energy_density / default.soil_soil.cohesion_energy_density, ratio)
    assert math.isclose(cfg.contact.soil_steel.cohesion_energy_density / default.soil_steel.cohesion_energy_density, ratio)
    assert QUICK["kind"] == "repose"


def test_time_step_formula_matches_engine():
    from discforce.dem.scenarios.repose import build_rig

    cfg = quick_config(**TINY)
    rig = build_rig(cfg, 1)
    expected = equal_sphere_time_step(0.008, cfg.contact.soil.density, cfg.contact.soil.yield_strength,
                                      0.1, cfg.time_step_factor)
    assert math.isclose(rig.time_step, expected, rel_tol=1e-9)
    # paper scale: 0.59 us
    assert math.isclose(equal_sphere_time_step(0.002, 2600.0, 1e7, 0.1), 5.9e-7, rel_tol=0.01)


def test_fill_is_non_overlapping_inside_the_bore_and_seeded():
    cfg = quick_config(**TINY)
    pos, radii = fill_positions(cfg, 7, cfg.tray_height)
    n = particles_for_fill(cfg)
    assert len(pos) == n == round(PACKED_SOLID_FRACTION * math.pi * 0.05 ** 2 * 0.2 / psd_mean_volume(cfg.psd))
    d = np.linalg.norm(pos[:, None, :] - pos[None, :, :], axis=2)
    np.fill_diagonal(d, np.inf)
    assert d.min() >= 2 * 0.008
    assert np.hypot(pos[:, 0], pos[:, 1]).max() + 0.008 < 0.05
    assert pos[:, 2].min() - 0.008 > cfg.tray_height
    again, _ = fill_positions(cfg, 7, cfg.tray_height)
    other, _ = fill_positions(cfg, 8, cfg.tray_height)
    assert np.array_equal(pos, again) and not np.array_equal(pos, other)


def test_table_psd_fill_draws_both_sizes():
    cfg = quick_config(psd={"kind": "table", "classes": [["6 mm", 0.5], ["8 mm", 0.5]]}, fill_height="100 mm")
    pos, radii = fill_positions(cfg, 1, cfg.tray_height)
    assert set(np.unique(radii)) == {0.006, 0.008}
    d = np.linalg.norm(pos[:, None, :] - pos[None, :, :], axis=2)
    np.fill_diagonal(d, np.inf)
    assert np.all(d >= radii[:, None] + radii[None, :] - 1e-12)


# ---------------------------------------------------------------- command-line harness


@pytest.fixture
def dem_cli(monkeypatch):
    """Run `discforce dem ...` in-process: the real sub-app when discforce.cli.dem exists, else a
    stand-in `dem_app` (removed afterwards) so that the repose commands can be tested on their own."""
    try:
        import discforce.cli.dem  # noqa: F401  (imports the repose commands at its end)
    except ModuleNotFoundError as exc:
        if exc.name != "discforce.cli.dem":
            raise
    else:
        import discforce.cli.repose  # noqa: F401
        from discforce.cli import main

        yield lambda args: main(["dem", *args])
        return

    saved = sys.modules.pop("discforce.cli.repose", None)
    fake = types.ModuleType("discforce.cli.dem")
    fake.dem_app = typer.Typer(no_args_is_help=True)
    monkeypatch.setitem(sys.modules, "discforce.cli.dem", fake)
    import discforce.cli.repose  # noqa: F401  (registers on the stand-in)

    app = typer.Typer()
    app.add_typer(fake.dem_app, name="dem")

    def run(args):  # the same handling as discforce.cli.main
        try:
            app(args=["dem", *args], standalone_mode=True)
        except ConfigError as exc:
            typer.echo(f"error: {exc}", err=True)
            return 2
        except SystemExit as exc:
            return int(exc.code or 0)
        return 0

    yield run
    sys.modules.pop("discforce.cli.repose", None)
    if saved is not None:
        sys.modules["discforce.cli.repose"] = saved


def test_calibrate_command_bad_parameter_is_one_line(dem_cli, capsys, tmp_path):
    code = dem_cli(["calibrate-repose", "--target", "29", "--params", "e,mu_rolling", "--csv",
                    str(tmp_path / "c.csv")])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("error: --params = 'mu_rolling'") and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "c.csv").exists()


def test_repose_command_bad_option(dem_cli, capsys):
    assert dem_cli(["repose", "--e", "1.5"]) == 2
    assert "--e = 1.5" in capsys.readouterr().err
    assert dem_cli(["repose", "--radius", "80 mm"]) == 2
    assert "--radius" in capsys.readouterr().err


def test_calibrate_command_resumes_from_csv_without_running(dem_cli, capsys, tmp_path):
    """A CSV holding a converged trial for the quick config: the command replays it, runs nothing."""
    cfg = quick_config()
    path = tmp_path / "cal.csv"
    fp = config_fingerprint(cfg, [MU])
    path.write_text("trial,config,contact.soil_soil.rolling_friction,angle_deg,se_deg,sd_sectors_deg,"
                    "sd_fills_deg,n_fills,particles,wall_s\n"
                    f"1,{fp},0.28,29.1,0.4,3.0,0.8,4,1302,180.0\n")
    code = dem_cli(["calibrate-repose", "--target", "29", "--params", "mu_r", "--csv", str(path), "--json"])
    out = capsys.readouterr().out
    assert code == 0
    d = json.loads(out)
    assert d["converged"] and d["chosen"]["mu_r"] == 0.28 and d["trials"][0]["reused"] is True
    assert d["chosen"]["angle_deg"] == 29.1


# ---------------------------------------------------------------- DEM runs


@pytest.mark.slow
def test_heap_forms_steeper_with_rolling_friction_and_is_deterministic(dem_cli, capsys, tmp_path):
    low_cfg = tiny(0.1)
    low = run_repose(low_cfg, show=False)
    high = run_repose(tiny(0.3), show=False)
    for res in (low, high):
        assert math.isfinite(res.angle_deg) and 10.0 < res.angle_deg < 50.0
        f = res.fills[0]
        assert f.heap_at_rest and f.held_by_pipe == 0  # (settling may end at settle_time_max)
        assert f.heap_particles > 100 and f.heap.n_fitted == 8
    assert high.angle_deg > low.angle_deg + 5.0

    # the command on the same config and seed gives the same angle, bit for bit
    conf = tmp_path / "tiny.toml"
    conf.write_text('kind = "repose"\npsd = { kind = "mono", radius = "8 mm" }\nfill_solid_fraction = 0.48\n'
                    'n_fills = 1\nfill_height = "200 mm"\nsettle_time_max = "0.5 s"\nheap_time_max = "1.5 s"\n'
                    "[contact.soil]\nyield_strength = 1e5\n[contact.soil_soil]\ncohesion_energy_density = 90.0\n"
                    "[contact.soil_steel]\ncohesion_energy_density = 37.0\n")
    assert load_scenario(conf) == quick_config(**TINY)
    code = dem_cli(["repose", "--config", str(conf), "--mu-r", "0.1", "--threads", "1", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert code == 0
    assert d["angle_deg"] == low.angle_deg
    assert {"angle_deg", "sd_sectors_deg", "sd_fills_deg", "n_fills", "e", "mu_r", "particles"} <= set(d)
    assert d["mu_r"] == 0.1 and d["e"] == 0.1 and d["n_fills"] == 1 and d["particles"] == 366
    assert d["sd_fills_deg"] is None  # one fill: no spread over fills
