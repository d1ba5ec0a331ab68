"""The bridge: DEM direct shear tests -> a soil file that the analytical model reads (`discforce predict --soil`)."""

import json
import math

import pytest

from discforce.calibrate.soil_bridge import soil_values, write_soil_file
from discforce.cli import main

# A small direct shear config that runs in well under a minute: 10 mm spheres in a 150 mm box, 80 mm
# high, Y = 1e5 Pa (a soft spring, a time step 10 x the default's), soil-soil and soil-steel.
SMALL = """kind = "lab-shear"
psd = { kind = "mono", radius = "10 mm" }
box_diameter = "150 mm"
box_height = "80 mm"
normal_stresses = ["4 kPa", "8 kPa", "12 kPa"]
shear_displacement = "20 mm"
[preparation]
compact_speed = "0.3 m/s"
[contact.soil]
yield_strength = 1e5
"""

SUMMARY = {"bulk_density_kg_m3": 1860.0, "confidence": 0.95, "cohesion_Pa": -150.0, "cohesion_ci_Pa": [-900.0, 600.0],
           "adhesion_Pa": 800.0, "adhesion_ci_Pa": [100.0, 1500.0], "phi_deg": 28.0, "phi_ci_deg": [25.0, 31.0],
           "delta_deg": 31.0, "delta_ci_deg": [27.0, 35.0], "cohesion_se_Pa": 300.0, "phi_se_deg": 1.2,
           "adhesion_se_Pa": 280.0, "delta_se_deg": 1.6, "n_points": 3, "residual_sd_Pa": 90.0,
           "interface_n_points": 3, "interface_residual_sd_Pa": 70.0, "cohesion_energy_density_J_m3": 9000.0,
           "adhesion_energy_density_J_m3": 3700.0, "yield_strength_Pa": 1e5, "particle_radius_m": 0.01,
           "box_diameter_m": 0.15}


def shear_summary(**changes):
    from discforce import dem

    return dem.ShearSummary.model_validate({**SUMMARY, **changes})


def test_soil_values_keep_the_analytical_ranges_and_say_so():
    vals, src = soil_values(shear_summary(), "a test")
    assert vals["cohesion"] == 0.0 and "written as 0" in src["cohesion"]
    assert vals["delta"] == vals["phi"] == 28.0 and "written as phi" in src["delta"]
    assert vals["adhesion"] == 800.0 and "[100, 1500]" in src["adhesion"]


def test_the_bridge_refuses_a_summary_without_the_interface_test():
    from discforce.errors import ConfigError

    no_steel = {k: None for k in ("adhesion_Pa", "delta_deg", "adhesion_ci_Pa", "delta_ci_deg", "adhesion_se_Pa",
                                  "delta_se_deg", "interface_n_points", "interface_residual_sd_Pa")}
    with pytest.raises(ConfigError, match="soil-steel"):
        soil_values(shear_summary(**no_steel), "a test")


def test_a_written_soil_file_is_read_by_predict(tmp_path, capsys):
    vals, src = soil_values(shear_summary(cohesion_Pa=2000.0, delta_deg=20.0), "a test")
    f = write_soil_file(tmp_path / "soil.toml", vals, src, "test soil")
    assert main(["predict", "--soil", str(f), "--sweep", "45", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["inputs"]["soil"]["cohesion"] == pytest.approx(2000.0)
    assert out["draught_N"] > 0.0


@pytest.mark.slow
def test_soil_from_dem_writes_a_soil_file_that_predict_accepts(tmp_path, capsys):
    cfg = tmp_path / "shear.toml"
    cfg.write_text(SMALL)
    soil = tmp_path / "soil.toml"
    assert main(["soil", "from-dem", str(cfg), "--out", str(soil), "--run-dir", str(tmp_path / "run"), "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    v = res["values"]
    assert v["bulk_density"] == pytest.approx(1860.0) and 0.0 < v["phi"] < 50.0 and 0.0 <= v["delta"] <= v["phi"]
    assert v["cohesion"] == pytest.approx(max(res["shear"]["cohesion_Pa"], 0.0))
    assert math.isfinite(v["adhesion"])
    assert main(["predict", "--soil", str(soil), "--sweep", "26", "--json"]) == 0
    pred = json.loads(capsys.readouterr().out)
    assert pred["inputs"]["soil"]["phi"] == pytest.approx(math.radians(v["phi"]), rel=1e-4)
    assert pred["draught_N"] > 0.0
