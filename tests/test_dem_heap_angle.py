"""Angle of repose from synthetic conical heaps of random spheres with a known angle.

Numbers (default measure: 8 sectors, flank 20-90 mm, 4 mm bins, 2 mm spheres, 13,250 spheres per
heap): 28 deg -> 27.77 deg (sd over sectors 0.33 deg); 35 deg -> 34.88 deg (sd 0.10 deg). The slight
flattening comes from the synthetic roughness: outer bins hold more surface spheres, so their highest
sphere sits nearer the true surface.
"""

import math

import numpy as np
import pytest

from discforce.dem.post.heap_angle import heap_angle, repose_summary, surface_profile

R_TRAY = 0.1  # m, the paper's 200 mm tray
TRAY_TOP = 0.0225  # m, tray rim height
R_P = 0.002  # m, particle radius (the repose config's default)


def synthetic_heap(angle_deg, seed, rounded_top=False, rim_rollover=False, spilt=True):
    """Spheres of radius R_P on a cone of the given angle standing on the tray, apex on the axis.

    Surface layer: centres uniformly over the tray's area at an areal density of about a close layer,
    each sphere touching the cone from below, lowered by a random roughness of up to half a radius.
    Below it, random interior spheres (they never reach the surface); optionally spheres spilt outside
    the rim, a flattened top (rho < 0.15 R) and a rounded foot (rho > 0.93 R).
    """
    rng = np.random.default_rng(seed)
    tan = math.tan(math.radians(angle_deg))
    cos = math.cos(math.radians(angle_deg))

    def surface(rho):
        z = TRAY_TOP + (R_TRAY - rho) * tan
        if rounded_top:
            z = np.minimum(z, TRAY_TOP + 0.85 * R_TRAY * tan)
        if rim_rollover:
            z = z - np.clip(rho - 0.93 * R_TRAY, 0.0, None) * 2.0 * tan
        return z

    n_surf = int(0.9 * R_TRAY ** 2 / R_P ** 2)
    rho = R_TRAY * np.sqrt(rng.random(n_surf))
    phi = 2 * math.pi * rng.random(n_surf)
    top = surface(rho) - R_P * (1 / cos - 1) - 0.5 * R_P * rng.random(n_surf)
    pts = [np.c_[rho * np.cos(phi), rho * np.sin(phi), top - R_P]]
    n_in = 4 * n_surf
    rho_i = R_TRAY * np.sqrt(rng.random(n_in))
    phi_i = 2 * math.pi * rng.random(n_in)
    z_i = TRAY_TOP + (surface(rho_i) - 3 * R_P - TRAY_TOP) * rng.random(n_in)
    pts.append(np.c_[rho_i * np.cos(phi_i), rho_i * np.sin(phi_i), z_i])
    if spilt:  # fallen over the rim: far outside, low down
        n_out = 2000
        rho_o = R_TRAY * (1.02 + 0.4 * rng.random(n_out))
        phi_o = 2 * math.pi * rng.random(n_out)
        pts.append(np.c_[rho_o * np.cos(phi_o), rho_o * np.sin(phi_o), TRAY_TOP * rng.random(n_out)])
    return np.vstack(pts)


@pytest.mark.parametrize("angle", [28.0, 35.0])
def test_recovers_known_angle(angle):
    pos = synthetic_heap(angle, seed=int(angle))
    h = heap_angle(pos, R_P, tray_radius=R_TRAY)
    assert h.mean_deg == pytest.approx(angle, abs=0.5)
    assert h.n_fitted == 8
    assert all(abs(a - angle) < 1.5 for a in h.sector_deg)
    assert h.sd_deg < 0.5
    assert h.r_min == pytest.approx(0.02) and h.r_max == pytest.approx(0.09)
    assert h.bin_width == pytest.approx(2 * R_P)


def test_top_plateau_and_rim_are_excluded_by_the_limits():
    pos = synthetic_heap(30.0, seed=5, rounded_top=True, rim_rollover=True)
    assert heap_angle(pos, R_P, tray_radius=R_TRAY).mean_deg == pytest.approx(30.0, abs=0.5)
    # fitting all the way to the axis and to the rim sees the plateau and the roll-over
    full = heap_angle(pos, R_P, tray_radius=R_TRAY, r_min=0.0, r_max=R_TRAY)
    assert abs(full.mean_deg - 30.0) > 1.0


def test_off_centre_tray_and_per_particle_radii():
    pos = synthetic_heap(32.0, seed=9)
    radii = np.full(len(pos), R_P)
    shifted = pos + np.array([0.3, -0.2, 0.0])
    h0 = heap_angle(pos, radii, tray_radius=R_TRAY)
    h1 = heap_angle(shifted, radii, tray_radius=R_TRAY, centre=(0.3, -0.2))
    assert h1.mean == pytest.approx(h0.mean, abs=1e-9)


def test_summary_over_fills():
    heaps = [heap_angle(synthetic_heap(29.0, seed=s), R_P, tray_radius=R_TRAY) for s in range(3)]
    s = repose_summary(heaps)
    assert s.n_fills == 3
    assert s.mean_deg == pytest.approx(np.mean([h.mean_deg for h in heaps]))
    assert s.mean_deg == pytest.approx(29.0, abs=0.5)
    assert 0.0 < s.sd_fills_deg < 0.5 and 0.0 < s.sd_sectors_deg < 0.5
    assert s.se_deg == pytest.approx(s.sd_fills_deg / math.sqrt(3))
    one = repose_summary(heaps[:1])
    assert math.isnan(one.sd_fills) and one.se == pytest.approx(heaps[0].sd / math.sqrt(8))


def test_profile_and_errors():
    prof = surface_profile(synthetic_heap(30.0, seed=1), R_P, r_min=0.02, r_max=0.09, bin_width=0.004)
    assert len(prof) == 8
    for rho, z in prof:
        assert np.all(np.diff(rho) >= 0) and np.all((rho >= 0.02) & (rho < 0.09))
    with pytest.raises(ValueError, match="no particles"):
        heap_angle(np.zeros((0, 3)), R_P)
    with pytest.raises(ValueError, match="no sector"):
        heap_angle(np.array([[0.5, 0.5, 0.0]]), R_P, tray_radius=R_TRAY)
    with pytest.raises(ValueError, match="beyond the tray"):
        heap_angle(synthetic_heap(30.0, seed=1), R_P, tray_radius=R_TRAY, r_max=0.2)
