"""Soil-bin bed: PSD sampling, random fill, surface measure, and a small bed at its target bulk density."""

import math

import numpy as np
import pytest

from discforce.dem.scenarios import bed as B
from discforce.config.dem import BedConfig, MonoPsd, TablePsd
from discforce.config.schema import validate

# A small bed that runs in seconds: 0.15 x 0.15 x 0.08 m of 10 mm spheres (about 300 particles). Y is
# 1.16e6 Pa (EDEM's default per Ucgul 2023, cited in the DEM spec) instead of the 1e7 Pa default: the
# time step is then 2.9 times longer. The bed stages are faster than the defaults.
SMALL = {
    "bin_length": "150 mm", "bin_width": "150 mm", "bin_depth": "80 mm",
    "psd": {"kind": "mono", "radius": "10 mm"},
    "contact": {"soil": {"yield_strength": 1.16e6}},
    "stages": {"fill_solid_fraction": 0.3, "compact_speed": "0.3 m/s", "compact_hold_time": "0.05 s",
               "release_speed": "0.3 m/s", "relax_time_max": "0.2 s"},
}


def test_mono_psd_count_and_no_randomness():
    psd = validate(MonoPsd, {"radius": "10 mm"})
    m = 2600 * 4 / 3 * math.pi * 0.01 ** 3
    r = B.sample_radii(psd, 100.4 * m, 2600.0, np.random.default_rng(0))
    assert r.size == 100 and np.all(r == 0.01)


def test_table_psd_mass_fractions_and_seed():
    psd = validate(TablePsd, {"classes": [["5 mm", 0.3], ["10 mm", 0.7]]})
    r1 = B.sample_radii(psd, 50.0, 2600.0, np.random.default_rng(3))
    r2 = B.sample_radii(psd, 50.0, 2600.0, np.random.default_rng(3))
    assert np.array_equal(r1, r2)
    m = 2600 * 4 / 3 * math.pi * r1 ** 3
    assert abs(m.sum() - 50.0) < m.max()  # closest to the asked mass within one particle
    frac_small = m[r1 == 0.005].sum() / m.sum()
    assert abs(frac_small - 0.3) < 0.03  # about 5000 particles: sampling error ~0.01


def test_random_fill_has_no_overlaps_and_stays_in_the_box():
    rng = np.random.default_rng(1)
    r = rng.choice([0.004, 0.006], size=400)
    pos, top = B.random_positions(r, 0.1, 0.08, -0.05, 0.3, rng)
    assert np.all(pos[:, 0] - r > 0) and np.all(pos[:, 0] + r < 0.1)
    assert np.all(pos[:, 1] - r > 0) and np.all(pos[:, 1] + r < 0.08)
    assert np.all(pos[:, 2] - r > -0.05) and np.all(pos[:, 2] + r <= top + 1e-12)
    d = np.linalg.norm(pos[:, None, :] - pos[None, :, :], axis=2)
    np.fill_diagonal(d, np.inf)
    assert np.all(d > r[:, None] + r[None, :])
    solid = (4 / 3 * math.pi * r ** 3).sum() / (0.1 * 0.08 * (top + 0.05))
    assert solid == pytest.approx(0.3, rel=1e-9)  # the box is as high as makes the fill fraction


def test_surface_height_of_a_flat_layer():
    layout = B.BedLayout(0.2, 0.2, 0.1, 0.1, (0.2, 0.2, 0.01), 0.3, (-1, -1, -1), (1, 1, 1), 0.1, 0.01)
    g = np.arange(0.01, 0.2, 0.02)
    x, y = np.meshgrid(g, g)
    pos = np.column_stack([x.ravel(), y.ravel(), np.full(x.size, -0.01)])
    h, rough, cols = B.surface_height(pos, np.full(x.size, 0.01), layout)
    assert h == pytest.approx(0.0, abs=1e-15) and rough == pytest.approx(0.0, abs=1e-15) and cols > 0


@pytest.fixture(scope="module")
def small_bed(tmp_path_factory):
    cfg = validate(BedConfig, SMALL)
    folder = tmp_path_factory.mktemp("bed")
    bed, world = B.prepare_bed(cfg, folder, show=False)
    return cfg, bed, world, folder


@pytest.mark.slow
def test_small_bed_reaches_target_bulk_density_within_one_percent(small_bed):
    cfg, bed, world, _ = small_bed
    rep = bed.report
    print({k: rep[k] for k in ("particles", "bulk_density_kg_m3", "relative_error", "surface_height_m",
                               "coordination_number", "mean_overlap_ratio")}, rep["stages"])
    assert 250 < rep["particles"] < 400
    assert abs(rep["bulk_density_kg_m3"] / cfg.bulk_density - 1.0) < 0.01  # the requirement
    assert abs(rep["surface_height_m"]) < 0.01  # surface at z = 0 within a particle radius
    assert rep["rms_speed_m_s"] < cfg.stages.rest_speed  # at rest
    assert rep["coordination_number"] > 3.0
    # the density measure is the report's
    assert B.bed_density(world, cfg, bed.layout) == pytest.approx(rep["bulk_density_kg_m3"], rel=1e-12)


@pytest.mark.slow
def test_saved_bed_loads_bitwise(small_bed):
    cfg, bed, world, folder = small_bed
    again = B.Bed.load(folder)
    assert again.config == cfg and again.layout == bed.layout and again.report == bed.report
    w = again.world(threads=1)
    assert w.state_hash() == world.state_hash() and w.n_bodies == 2 and w.time == world.time
    pos, _ = w.body_pose(B.PLATE)
    assert pos[2] == pytest.approx(bed.layout.park_z)  # the plate is parked above the bin
