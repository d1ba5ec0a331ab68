"""Confined compression: the loading branch rises with density, the unloading branch lies below it, and the
stress for a density scales with the yield strength Y (K1 = 5 r_eq Y)."""

import numpy as np
import pytest

from discforce import dem
from discforce.config.schema import validate

# A small cell that runs in seconds: 10 mm spheres in a 150 mm cell, 80 mm of sample (about 240
# particles). Y = 1e5 Pa (a soft spring: a time step 10 x longer than at the 1e7 Pa default).
SMALL = {"kind": "lab-compress", "psd": {"kind": "mono", "radius": "10 mm"}, "cell_diameter": "150 mm",
         "sample_height": "80 mm", "contact": {"soil": {"yield_strength": 1e5}}}


def _run(tmp_path, name, **changes):
    data = {**SMALL, **changes}
    return dem.run_compression(validate(dem.CompressionConfig, data), tmp_path / name)


@pytest.fixture(scope="module")
def soft(tmp_path_factory):
    return _run(tmp_path_factory.mktemp("compress"), "soft")


def _branch(s, name):
    return np.array(s.branch(name))


@pytest.mark.slow
def test_loading_stress_rises_monotonically_with_density(soft):
    load = _branch(soft, "loading")
    carried = load[load[:, 1] > 0.01 * load[:, 1].max()]  # from the first contact with the plate on
    assert carried.shape[0] > 40
    # medians of 8 equal-count density bins: the records scatter by a few % (single contacts come and go)
    medians = [np.median(b[:, 1]) for b in np.array_split(carried, 8)]
    assert all(b > a for a, b in zip(medians, medians[1:])), medians
    assert soft.stress_at_density_Pa > 0.0 and soft.max_density_kg_m3 >= 1.03 * 1860.0


@pytest.mark.slow
def test_unloading_branch_lies_below_loading(soft):
    load, unload = _branch(soft, "loading"), _branch(soft, "unloading")
    inside = unload[(unload[:, 0] > load[0, 0]) & (unload[:, 0] < load[-1, 0])]
    assert inside.shape[0] >= 5
    on_loading = np.interp(inside[:, 0], load[:, 0], load[:, 1])
    assert np.all(inside[:, 1] < on_loading)
    # the unloading keeps most of the compaction (K2 = K1 / e^2 = 100 K1: the overlaps are plastic); the
    # sample springs back by rearranging a little (about a tenth of the compaction in trials): 80 % kept
    settled, top = soft.settled_density_kg_m3, soft.max_density_kg_m3
    assert soft.rebound_density_kg_m3 > settled + 0.8 * (top - settled)


@pytest.mark.slow
def test_stress_for_the_density_scales_with_the_yield_strength(soft, tmp_path):
    stiff = _run(tmp_path, "stiff", contact={"soil": {"yield_strength": 4e5}})
    ratio = stiff.stress_at_density_Pa / soft.stress_at_density_Pa
    # sigma(rho_b) ~ Y x (a function of the packing): 4 x Y, about 4 x the stress; the packings differ a
    # little (the same fill settles differently with a softer spring), hence 25 %
    assert ratio == pytest.approx(4.0, rel=0.25)


def test_a_max_density_below_the_target_is_refused():
    from discforce.errors import ConfigError

    with pytest.raises(ConfigError, match="max_density"):
        validate(dem.CompressionConfig, {**SMALL, "max_density": "1800 kg/m^3"})


def test_a_folder_of_another_config_is_refused(tmp_path):
    from discforce.dem.runner import RunFolder
    from discforce.dem.scenarios.lab_cell import claim_folder
    from discforce.errors import ConfigError

    folder = RunFolder(tmp_path)
    claim_folder(folder, validate(dem.CompressionConfig, SMALL))
    claim_folder(folder, validate(dem.CompressionConfig, SMALL))  # the same config: continues
    with pytest.raises(ConfigError, match="another config"):
        claim_folder(folder, validate(dem.CompressionConfig, {**SMALL, "contact": {"soil": {"yield_strength": 2e5}}}))
