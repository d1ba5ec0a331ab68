"""A bed made as one periodic tile and copied with its contacts' history: seam-free, the tile's packing
repeated, and refused with a clear message when the tile is too small."""

import math

import numpy as np
import pytest

from discforce.config.dem import BedConfig
from discforce.config.schema import validate
from discforce.dem.post.bed_profile import seam_flatness, slab_profile, _segment_volume
from discforce.dem.scenarios import bed as B
from discforce.errors import ConfigError

# 3 x 2 tiles of 100 x 100 x 100 mm, 10 mm spheres (about 170 per tile, 1,026 in all); the quick stages
# and Y of tests/test_dem_bed.py (seconds on 2 cores).
TILED = {
    "bin_length": "300 mm", "bin_width": "200 mm", "bin_depth": "100 mm",
    "psd": {"kind": "mono", "radius": "10 mm"}, "tile": {"nx": 3, "ny": 2},
    "contact": {"soil": {"yield_strength": 1.16e6}},
    "stages": {"fill_solid_fraction": 0.3, "compact_speed": "0.3 m/s", "compact_hold_time": "0.05 s",
               "release_speed": "0.3 m/s", "relax_time_max": "0.3 s", "settle_time_max": "1 s"},
}


def test_segment_volume_closed_forms():
    r = np.array([0.01])
    assert _segment_volume(r, np.array([-1.0]), np.array([1.0]))[0] == pytest.approx(4 / 3 * math.pi * 1e-6,
                                                                                       rel=1e-12)
    # a cap of height h = r / 2: pi h^2 (3 r - h) / 3
    h = 0.005
    assert _segment_volume(r, np.array([0.005]), np.array([1.0]))[0] == pytest.approx(
        math.pi * h * h * (3 * 0.01 - h) / 3, rel=1e-12)


def test_periodic_fill_has_no_overlaps_across_the_faces():
    rng = np.random.default_rng(4)
    r = rng.choice([0.004, 0.006], size=300)
    L, W = 0.08, 0.06
    pos, top = B.random_positions(r, L, W, -0.05, 0.3, rng, periodic=True)
    assert np.all((pos[:, 0] >= 0) & (pos[:, 0] < L) & (pos[:, 1] >= 0) & (pos[:, 1] < W))
    d = pos[:, None, :] - pos[None, :, :]
    d[..., 0] -= L * np.round(d[..., 0] / L)
    d[..., 1] -= W * np.round(d[..., 1] / W)
    dist = np.linalg.norm(d, axis=2)
    np.fill_diagonal(dist, np.inf)
    assert np.all(dist > r[:, None] + r[None, :])
    # particles do sit across the faces (no wall gap): some centres within one radius of x = 0 or L
    assert np.any((pos[:, 0] < r) | (pos[:, 0] > L - r))


def test_a_tile_smaller_than_the_neighbour_grid_is_refused():
    with pytest.raises(ConfigError) as e:
        validate(BedConfig, {**TILED, "tile": {"nx": 6, "ny": 2}}, "bed")
    assert "tile" in str(e.value) and "nx <= 4" in str(e.value)


@pytest.fixture(scope="module")
def tiled_bed(tmp_path_factory):
    cfg = validate(BedConfig, TILED)
    bed, world = B.prepare_bed(cfg, tmp_path_factory.mktemp("tiled"), show=False)
    return cfg, bed, world


def _profile(world, layout, surface, axis, width):
    L = (layout.length, layout.width)[axis]
    c = world.contacts()
    pp = c["body"] < 0
    edges = np.arange(-0.5 * width, L - 0.5 * width + 1e-12, width)
    return slab_profile(world.positions(), world.radii(), c["a"][pp], c["b"][pp], world.ids(), axis, edges,
                        (layout.width, layout.length)[axis], layout.depth, surface, period=L)


@pytest.mark.slow
def test_tiled_bed_is_the_tile_repeated_without_seams(tiled_bed):
    cfg, bed, world = tiled_bed
    rep, tile = bed.report, bed.report["stages"]["tile_report"]
    assert rep["stages"]["tiles"] == [3, 2] and bed.layout.periodic
    assert (bed.layout.length, bed.layout.width) == (0.3, 0.2)
    assert rep["particles"] == 6 * tile["particles"]
    # every copy is the tile: the same coordination number to round-off (1e-9); the bulk density within
    # 0.2 %: the surface height is the median of column tops, and the tile's columns (its sides cut into
    # whole columns of about one diameter) are not the bed's: a fraction of the roughness (4 mm) over 100 mm
    assert rep["coordination_number"] == pytest.approx(tile["coordination_number"], rel=1e-9)
    assert rep["bulk_density_kg_m3"] == pytest.approx(tile["bulk_density_kg_m3"], rel=2e-3)
    assert abs(rep["relative_error"]) < 0.01  # the bed's 1 % target
    assert set(rep["seams"]) == {"x", "y"} and rep["seams"]["x"]["slabs"] % 3 == 0
    # relax the tiled bed for 0.02 s: nothing springs apart at the seams, so the profiles along x and y
    # (slabs of one diameter, one centred on every seam) stay the tile's profile repeated: each slab equals
    # its copies one tile away within 1e-6 (round-off grown over 2,300 steps; a lost history at the seams
    # opens their contacts by the plastic overlaps, 0.39 r_eq on average: percents)
    world.step(int(0.02 / world.time_step()))
    for axis, n in ((0, 3), (1, 2)):
        prof = _profile(world, bed.layout, bed.surface_height, axis, 0.02)
        per = prof.solid_fraction.size // n
        phi = prof.solid_fraction.reshape(n, per)
        z = prof.coordination.reshape(n, per)
        assert np.max(np.abs(phi - phi[0])) < 1e-6 and np.max(np.abs(z - z[0])) < 1e-6, (axis, phi, z)
        flat = seam_flatness(prof, np.arange(n) * (0.1))
        print(axis, flat)
        # the seam slabs are slabs of the tile's periodic packing: no further from the mean than the
        # packing's own slab-to-slab scatter
        assert flat["solid_fraction_seam_max_dev"] <= flat["solid_fraction_all_max_dev"]
        assert flat["coordination_seam_max_dev"] <= flat["coordination_all_max_dev"]


@pytest.mark.slow
def test_tiled_bed_saves_and_loads(tiled_bed, tmp_path):
    cfg, bed, world = tiled_bed
    again = B.Bed.load(bed.checkpoint.parent)
    assert again.layout == bed.layout and again.layout.periodic
    w = again.world(threads=1)
    assert w.periodic == (True, True) and w.n_particles == bed.report["particles"]
