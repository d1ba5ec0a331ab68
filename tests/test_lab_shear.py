"""Direct shear in DEM at a small scale: what compaction and cohesion energy do to the fitted cohesion.

Small scale (seconds a sample): 10 mm spheres in a 150 mm box, 80 mm high (about 240 particles),
Y = 1e5 Pa (a soft spring: a time step 10 x the default's, and cohesion-to-spring ratio 2 pi xi / (5 Y)
of 11 % at xi = 9000 J/m^3, 100 x the default's, so that cohesion shows), normal stresses 4, 8, 12 kPa,
20 mm of shear. The samples of the three configs below share their fills (same seeds).
"""

import math

import numpy as np
import pytest

from discforce import dem
from discforce.config.schema import validate
from discforce.dem.scenarios.lab_shear import overlap_area, sample_names

SMALL = {"kind": "lab-shear", "psd": {"kind": "mono", "radius": "10 mm"}, "box_diameter": "150 mm",
         "box_height": "80 mm", "normal_stresses": ["4 kPa", "8 kPa", "12 kPa"], "interface": False,
         "shear_displacement": "20 mm", "preparation": {"compact_speed": "0.3 m/s"},
         "contact": {"soil": {"yield_strength": 1e5}, "soil_soil": {"cohesion_energy_density": 0.0}}}


def _cfg(xi, consolidation):
    data = {**SMALL, "consolidation": consolidation,
            "contact": {**SMALL["contact"], "soil_soil": {"cohesion_energy_density": xi}}}
    return validate(dem.ShearConfig, data)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("shear")
    return {key: dem.run_shear(_cfg(xi, mode), root / f"{mode}-{xi:g}")
            for key, xi, mode in (("nc0", 0.0, "normal_stress"), ("oc0", 0.0, "density"),
                                  ("oc9000", 9000.0, "density"))}


def test_overlap_area_of_two_circles():
    R = 0.075
    assert overlap_area(R, 0.0) == pytest.approx(math.pi * R * R, rel=1e-12)
    assert overlap_area(R, 2 * R) == pytest.approx(0.0, abs=1e-15)
    # lens of two unit circles at distance 1: 2 pi / 3 - sqrt(3) / 2
    assert overlap_area(1.0, 1.0) == pytest.approx(2 * math.pi / 3 - math.sqrt(3) / 2, rel=1e-12)


def test_sample_names_cover_every_test_stress_and_replicate():
    cfg = validate(dem.ShearConfig, {**SMALL, "interface": True, "replicates": 2})
    names = sample_names(cfg)
    assert len(names) == 2 * 3 * 2 and len(set(names)) == len(names)


@pytest.mark.slow
def test_the_plane_stresses_follow_the_servo(runs):
    for s in runs.values():
        for (sig, _, _), sig_r in zip(s.points, s.points_residual_normal_stress_Pa):
            # the servo holds sigma_n on the shrinking plane; sigma across it scatters with the contacts
            # of about 240 particles and lags the sample's contraction: within 25 %
            assert min(abs(sig / t - 1.0) for t in (4e3, 8e3, 12e3)) < 0.25
        assert 10.0 < s.phi_deg < 45.0


@pytest.mark.slow
def test_compaction_to_the_bed_density_gives_cohesion_without_cohesion_energy(runs):
    nc, oc = runs["nc0"], runs["oc0"]
    # compacted to 1860 kg/m^3 (about 25 kPa at Y = 1e5 Pa) and unloaded to 4..12 kPa, the packing's
    # plastic overlaps interlock: an intercept well above the normally consolidated one, by more than
    # twice their combined standard error
    diff = oc.cohesion_Pa - nc.cohesion_Pa
    assert diff > 2.0 * math.hypot(oc.cohesion_se_Pa, nc.cohesion_se_Pa), (oc.cohesion_Pa, nc.cohesion_Pa)


@pytest.mark.slow
def test_cohesion_energy_raises_the_fitted_cohesion_on_the_same_fills(runs):
    oc0, oc9 = runs["oc0"], runs["oc9000"]
    assert oc9.cohesion_Pa > oc0.cohesion_Pa
    assert oc9.cohesion_energy_density_J_m3 == 9000.0 and oc0.cohesion_energy_density_J_m3 == 0.0


def test_the_summary_is_typed_and_its_json_keys_are_the_documented_ones(tmp_path):
    """summarize_shear on made-up samples (no DEM): the JSON keys the documentation names, each peak line
    with its own n_points and residual sd, a round trip through summary.json, and a summary of the wrong
    kind refused."""
    import json

    from discforce.dem.scenarios.lab_shear import summarize_shear
    from discforce.dem.summary import load_lab_summary, write_summary
    from discforce.errors import ConfigError

    cfg = validate(dem.ShearConfig, {**SMALL, "interface": True})
    samples = {}
    for test, c, tan_phi, n in (("soil", 2000.0, 0.6, 4), ("interface", 500.0, 0.4, 3)):
        for k, sig in enumerate(np.linspace(4e3, 12e3, n)):
            wobble = 50.0 * (-1) ** k  # off the line, so that its residual sd is not zero
            samples[f"{test}:{sig:g}:0"] = {"test": test, "normal_stress_Pa": sig, "residual_normal_stress_Pa": sig,
                                            "peak_shear_Pa": c + tan_phi * sig + wobble,
                                            "residual_shear_Pa": 0.8 * (c + tan_phi * sig)}
    s = summarize_shear(cfg, samples)
    assert isinstance(s, dem.ShearSummary)
    data = s.model_dump(mode="json")
    for key in ("cohesion_Pa", "phi_deg", "cohesion_ci_Pa", "phi_ci_deg", "points", "adhesion_Pa", "delta_deg",
                "adhesion_ci_Pa", "delta_ci_deg", "residual", "interface_points"):
        assert data[key] is not None, key
    assert s.cohesion_ci_Pa[0] < s.cohesion_Pa < s.cohesion_ci_Pa[1]
    assert s.phi_deg == pytest.approx(math.degrees(math.atan(0.6)), abs=1.0)  # the wobble moves the slope a little
    assert s.soil_line.n_points == 4 and s.interface_line.n_points == 3
    assert s.soil_line.residual_sd_Pa != s.interface_line.residual_sd_Pa
    assert len(s.points) == 4 and len(s.interface_points) == 3
    soil_only = summarize_shear(cfg, {k: v for k, v in samples.items() if k.startswith("soil")})
    assert soil_only.interface_line is None and soil_only.soil_line == s.soil_line
    assert "adhesion_Pa" not in dem.summary_json(soil_only) and "cohesion_Pa" in dem.summary_json(soil_only)
    folder = tmp_path / "run"
    folder.mkdir()
    write_summary(s, folder / "summary.json")
    assert load_lab_summary(folder) == s
    (folder / "summary.json").write_text(json.dumps({**data, "kind": "lab-cone"}))
    with pytest.raises(ConfigError, match="lab-cone"):
        load_lab_summary(folder)
