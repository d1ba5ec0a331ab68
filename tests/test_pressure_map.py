"""Where a face pressure map's push sits (discforce.io.pressure_map.summary), against hand-computed maps."""

import math

import numpy as np
import pytest

from discforce.io import pressure_map

# cells 20 mm along the trace (centres -10, +10, +30 mm) and 10, 20, 30 mm deep (centres -5, 10, 35 mm)
L_EDGES = np.array([-0.02, 0.0, 0.02, 0.04])
D_EDGES = np.array([-0.01, 0.0, 0.02, 0.05])


def test_a_uniform_map_shares_by_area():
    """1 kPa everywhere on a plane tilted 60 deg (u_z = 0.5): force = 1 kPa x 60 mm x 60 mm / 0.5 =
    7.2 N; the shares are area fractions: behind the axle one column of three, above the surface 10 of
    60 mm, deeper than 30 mm the 30 mm row."""
    s = pressure_map.summary(np.full((3, 3), 1e3), L_EDGES, D_EDGES, u_z=0.5, deep=0.03)
    assert s["force_N"] == pytest.approx(7.2, rel=1e-12)
    assert s["behind_share"] == pytest.approx(1 / 3, rel=1e-12)
    assert s["above_share"] == pytest.approx(1 / 6, rel=1e-12)
    assert s["deep_share"] == pytest.approx(0.5, rel=1e-12)
    # no cell's centre is deeper than the default 40 mm
    assert pressure_map.summary(np.full((3, 3), 1e3), L_EDGES, D_EDGES, u_z=0.5)["deep_share"] == 0.0


def test_the_peak_is_found_where_it_is():
    """One cell at 5 kPa among 1 kPa: the peak and its cell's centre (+30 mm, 10 mm deep); the shares
    weigh cells by force, not by count: behind the axle 0.02 x 0.06 of (0.0036 + 4 x 0.02 x 0.02) m^2 kPa."""
    p = np.full((3, 3), 1e3)
    p[2, 1] = 5e3
    s = pressure_map.summary(p, L_EDGES, D_EDGES, u_z=1.0)
    assert (s["peak_kPa"], s["peak_l_m"], s["peak_depth_m"]) == pytest.approx((5.0, 0.03, 0.01), rel=1e-12)
    assert s["behind_share"] == pytest.approx(0.0012 / 0.0052, rel=1e-12)
    text = pressure_map.summary_text(s)
    assert "peak 5 kPa at +30 mm, 10 mm deep" in text and "23 % behind the axle" in text


def test_a_map_without_push_and_a_wrong_shape():
    s = pressure_map.summary(np.zeros((3, 3)), L_EDGES, D_EDGES, u_z=1.0)
    assert s["force_N"] == 0.0 and all(math.isnan(s[k]) for k in ("deep_share", "behind_share", "above_share"))
    with pytest.raises(ValueError, match=r"shape \(3, 2\), the edges give \(3, 3\)"):
        pressure_map.summary(np.zeros((3, 2)), L_EDGES, D_EDGES, u_z=1.0)


def test_the_pair_is_drawn(tmp_path):
    """Both maps on one picture: a readable PNG taller than half its width, which a single map's
    (8 x 3.6 in) is not."""
    import matplotlib.image

    path = tmp_path / "pair.png"
    p = np.full((3, 3), 1e3)
    pressure_map.draw_pair(path, [p, 2 * p], ["DEM", "model"], L_EDGES, D_EDGES, 0.23, 0.05, 1.0)
    img = matplotlib.image.imread(path)
    assert img.shape[0] > img.shape[1] / 2 and img.shape[2] in (3, 4)
