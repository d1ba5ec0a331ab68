"""The geometry and the full mode's terms at their limits and against closed forms: what a one-line
change of these modules must break (found by benchmarks/analytical_mutation.py)."""

import dataclasses
import math

import numpy as np
import pytest

from discforce.analytical.disc_geometry import DiscSection, Sections

R, D = 0.23, 0.067


# ---------------------------------------------------------------------------------------------
# Disc geometry
# ---------------------------------------------------------------------------------------------

def segment_closed_form(r, h):
    """Area of a circular segment of height h: r^2 acos((r - h)/r) - (r - h) sqrt(2 r h - h^2)."""
    return r * r * math.acos((r - h) / r) - (r - h) * math.sqrt(2 * r * h - h * h)


@pytest.mark.parametrize("depth", [0.0, 2 * R, 2 * R + 1e-3])
def test_section_needs_a_segment_strictly_inside_the_disc(depth):
    """h = 0 (no cut) and h = 2 r (the whole disc under the surface: no chord) are outside the open
    interval (0, 2r) where the segment exists; the message gives that interval."""
    with pytest.raises(ValueError) as e:
        DiscSection(R, depth, 0.0)
    assert f"(0, {2 * R:g}) m" in str(e.value) and "in-plane depth" in str(e.value)


def test_section_just_inside_the_limit_is_a_segment():
    """Just above h = 0 the section exists and its area is the closed form (a thin sliver); at h = r
    it is half the disc. (Beyond h = r the hub is under the surface and the submerged part reaches
    past the chord's ends, which blades along the chord do not describe.)"""
    s = DiscSection(R, 1e-6, 0.0)
    assert s.segment_area() == pytest.approx(segment_closed_form(R, 1e-6), rel=1e-6)  # round-off of a sliver
    assert DiscSection(R, R, 0.0).segment_area() == pytest.approx(0.5 * math.pi * R * R, rel=1e-12)


def test_section_is_immutable():
    """A section is validated once, when made: changing it afterwards would skip the check."""
    s = DiscSection(R, D, 0.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.depth = 0.5


def test_segment_area_between_chord_positions():
    """Limits outside the chord are clipped to its ends: the whole segment; the two halves add up to
    it and are equal by symmetry; a part is the closed-form integral of s(l)."""
    s = DiscSection(R, D, math.radians(20))
    whole = segment_closed_form(R, s.in_plane_depth)
    assert s.segment_area(-1.0, 1.0) == pytest.approx(whole, rel=1e-12)
    assert s.segment_area(-1.0, None) == pytest.approx(whole, rel=1e-12)
    assert s.segment_area(None, 1.0) == pytest.approx(whole, rel=1e-12)
    left, right = s.segment_area(-1.0, 0.0), s.segment_area(0.0, 1.0)
    assert left == pytest.approx(right, rel=1e-12) and left + right == pytest.approx(whole, rel=1e-12)
    # a band from l = 0 to l = a: integral of sqrt(r^2 - l^2) - c
    a, c = 0.05, s.centre_height
    band = 0.5 * (a * math.sqrt(R * R - a * a) + R * R * math.asin(a / R)) - c * a
    assert s.segment_area(0.0, a) == pytest.approx(band, rel=1e-12)
    # the array form agrees, clipping included
    arr = Sections(np.array([R]), np.array([D]), np.array([math.radians(20)]))
    assert arr.area_between(np.array([-1.0]), np.array([a]))[0] == pytest.approx(s.segment_area(-1.0, a), rel=1e-12)


# ---------------------------------------------------------------------------------------------
# The rim's bevel
# ---------------------------------------------------------------------------------------------

def test_bevel_sides():
    """One back bevel of the 16 deg wedge over the full 6 mm; two bevels split thickness and angle;
    a front bevel leaves the back face flat to the rim (no back bevel, no back-face offset)."""
    from discforce.analytical.edge_bevel import bevel_geometry

    w = math.radians(16)
    assert bevel_geometry("back", 0.006, w) == (0.006, w)
    assert bevel_geometry("both", 0.006, w) == pytest.approx((0.003, 0.5 * w))
    assert bevel_geometry("front", 0.006, w) == (0.0, 0.0)
    with pytest.raises(ValueError, match="bevel_side"):
        bevel_geometry("top", 0.006, w)


def test_half_angle_bevels_bear_only_at_smaller_sweeps():
    """At tilt 0 a back bevel of angle theta_b bears on the wall while tan(beta) < sin(psi_s) tan(theta_b)
    (edge_bevel's condition at the rim point where the surface cuts it): 11.4 deg for one 16 deg bevel,
    5.7 deg for two of 8 deg. At 8 deg sweep the first bears and the second does not; with a front
    bevel neither the edge nor the back face has a term."""
    from discforce.analytical import Operation, Options, Soil, predict

    soil = Soil(bulk_density=1860, cohesion=9000, adhesion=3700, phi=35, delta=26.57)
    psi_s = math.acos((R - D) / R)
    for theta, limit in ((16, 11.4), (8, 5.7)):
        assert math.degrees(math.atan(math.sin(psi_s) * math.tan(math.radians(theta)))) == pytest.approx(limit, abs=0.05)
    op = Operation(sweep=8, rpm=20)
    back = predict(op, soil, None, Options(mode="full", bevel_side="back")).terms
    both = predict(op, soil, None, Options(mode="full", bevel_side="both")).terms
    front = predict(op, soil, None, Options(mode="full", bevel_side="front")).terms
    assert back["edge"]["side_N"] < -1.0  # the wall pushes the disc towards the land side
    assert both["edge"] == {"draught_N": 0.0, "vertical_N": 0.0, "side_N": 0.0, "torque_Nm": 0.0}
    # either side of the two-bevel limit (5.7 deg): bears at 5.5 deg, not at 5.9 deg
    near = [predict(Operation(sweep=b, rpm=20), soil, None, Options(mode="full", bevel_side="both")).terms["edge"]
            for b in (5.5, 5.9)]
    assert near[0]["side_N"] < 0.0 and near[1]["side_N"] == 0.0
    assert front["edge"] == front["back_face"] == {"draught_N": 0.0, "vertical_N": 0.0, "side_N": 0.0, "torque_Nm": 0.0}


def test_rankine_passive_with_a_surcharge():
    """A surcharge q on the surface acts as q/gamma more soil above (Rankine's state is linear in the
    vertical stress): sigma_p(z, q) = sigma_p(z + q/gamma, 0), and at phi = 30 deg K_p = 3."""
    from discforce.analytical.edge_bevel import rankine_passive

    g, c, phi, z, q = 18000.0, 5000.0, math.radians(30), 0.04, 2500.0
    assert rankine_passive(g, c, phi, z, q) == pytest.approx(rankine_passive(g, c, phi, z + q / g), rel=1e-13)
    assert rankine_passive(g, c, phi, z, q) == pytest.approx(3 * (g * z + q) + 2 * math.sqrt(3) * c, rel=1e-13)
    # no friction angle: the undrained limit sigma = gamma z + q + 2 c (K_p = 1)
    assert rankine_passive(g, c, 0.0, z, q) == pytest.approx(g * z + q + 2 * c, rel=1e-13)


@pytest.mark.parametrize("sweep,tilt,omega", [(6, 0, 0.0), (6, 10, 2.4), (4, -10, 1.5)])
def test_bevel_reaction_equals_an_independent_integral(sweep, tilt, omega):
    """The bevel's force, axle torque and area against adaptive quadrature of the traction
    -sigma_p N_b + (sigma_p tan(delta) + c_a) s over the bearing band, with the slide s of the soil
    over the bevel (against the tangential part of the disc point's velocity v = V x + Omega n x X)
    written here in global coordinates from the frame of disc_geometry; and the power of that force
    on the moving disc, F.(V x) + Omega T, negative (the soil takes work)."""
    from scipy.integrate import dblquad

    from discforce.analytical.disc_geometry import frames
    from discforce.analytical.edge_bevel import bearing_arc, bevel_reaction, rankine_passive

    b, a = math.radians(sweep), math.radians(tilt)
    tb, t_b, V = math.radians(16), 0.006, 2 / 3.6
    bw = t_b / math.tan(tb)
    gamma, coh, c_a, phi, delta = 18247.0, 9000.0, 3700.0, math.radians(35), math.radians(26.57)
    soil = {k: np.array([v]) for k, v in (("gamma", gamma), ("c", coh), ("c_a", c_a), ("phi", phi),
                                          ("delta", delta), ("q", 0.0))}
    sec = Sections(np.array([R]), np.array([D]), np.array([a]))
    fr = frames(np.array([b]), np.array([a]))
    out = bevel_reaction(sec, fr, np.array([V]), np.array([b]), np.array([omega]), soil, t_b, tb,
                         n_arc=192, n_radial=48)
    t, n, u = (f[0] for f in fr)
    x = np.array([1.0, 0.0, 0.0])
    c = R - D / math.cos(a)
    lo, hi = bearing_arc(np.array([b]), np.array([a]), tb, np.array([math.acos(c / R)]))

    def traction(rho, psi):
        e_r = math.sin(psi) * t - math.cos(psi) * u
        X = rho * e_r
        v = V * x + omega * np.cross(n, X)
        N = math.sin(tb) * e_r - math.cos(tb) * n  # the bevel's outward normal, into the wall
        v_tan = v - (v @ N) * N
        sigma = rankine_passive(gamma, coh, phi, max(rho * math.cos(psi) - c, 0.0) * math.cos(a))
        f = -sigma * N - (sigma * math.tan(delta) + c_a) * v_tan / np.linalg.norm(v_tan)
        return f, X

    def integral(q):
        return dblquad(lambda rho, psi: q(*traction(rho, psi)) * rho / math.cos(tb), lo[0], hi[0],
                       lambda psi: max(R - bw, c / math.cos(psi)), lambda psi: R, epsrel=1e-8)[0]

    F = np.array([integral(lambda f, X, k=k: f[k]) for k in range(3)])
    T = integral(lambda f, X: np.cross(X, f) @ n)
    area = integral(lambda f, X: 1.0)
    # Gauss against adaptive quadrature across the kink where the surface cuts the band: the model's
    # 16 x 4 points are up to 1.6e-3 off (in power), 48 x 12 up to 2.4e-4, 192 x 48 within 1.1e-5,
    # hence these points and 1e-4
    assert np.linalg.norm(F) > 10.0  # a real contact (tens of N)
    assert out["F"][0] == pytest.approx(F, abs=1e-4 * np.linalg.norm(F))
    assert out["torque"][0] == pytest.approx(T, abs=1e-4 * np.linalg.norm(F) * R)
    assert out["area"][0] == pytest.approx(area, rel=1e-4)
    assert out["F"][0] @ (V * x) + omega * out["torque"][0] < 0.0


# ---------------------------------------------------------------------------------------------
# The back face against the furrow wall
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("omega", [0.0, 2.5])
def test_back_face_power_equals_an_independent_integral(omega):
    """At tilt 0 the wall's soil passes the back face along -t; the contact is the part of the face
    within s_max = t_b / tan(beta) behind the rim and inside radius r - b. The power of the wall's
    reaction on the moving disc, F.(V x) + Omega T_axle, is the integral over it of
    sigma_0 V_n - (sigma_0 tan(delta) + c_a) |v_plane| (at-rest pressure along +n, the disc leaving
    the wall at V_n = V sin(beta); friction and adhesion against the in-plane slide), with
    v_plane = (V cos(beta) - Omega y) t - Omega l u at X = l t - y u."""
    from scipy.integrate import dblquad

    from discforce.analytical.disc_geometry import frames
    from discforce.analytical.furrow_wall import back_face_reaction

    b, V = math.radians(6), 2 / 3.6
    t_b, bw = 0.006, 0.006 / math.tan(math.radians(16))
    gamma, c_a, phi, delta = 18247.0, 3700.0, math.radians(35), math.radians(26.57)
    soil = {k: np.array([v]) for k, v in (("gamma", gamma), ("c", 9000.0), ("c_a", c_a), ("phi", phi),
                                          ("delta", delta), ("q", 0.0))}
    sec = Sections(np.array([R]), np.array([D]), np.array([0.0]))
    fr = frames(np.array([b]), np.array([0.0]))
    out = back_face_reaction(sec, fr, np.array([V]), np.array([b]), np.array([omega]), soil, t_b, bw,
                             n_arc=256, n_path=64)
    power = out["F"][0] @ np.array([V, 0.0, 0.0]) + omega * out["torque"][0]

    s_max, c, K0 = t_b / math.tan(b), R - D, 1 - math.sin(phi)

    def integrand(l, y):
        sigma = K0 * gamma * (y - c)
        slide = math.hypot(V * math.cos(b) - omega * y, omega * l)
        return sigma * V * math.sin(b) - (sigma * math.tan(delta) + c_a) * slide

    def l_range(y):  # entered at the rim l_rim = sqrt(r^2 - y^2), travelled back less than s_max
        lmax = math.sqrt(max((R - bw) ** 2 - y * y, 0.0))
        return max(-lmax, math.sqrt(R * R - y * y) - s_max), lmax

    ref = dblquad(integrand, c, R - bw, lambda y: l_range(y)[0], lambda y: max(l_range(y)), epsrel=1e-9)[0]
    assert ref < -0.1  # friction takes work from the disc

    # the force vector and the axle torque: traction sigma_0 n + (sigma_0 tan(delta) + c_a) s, with s
    # the wall's slide over the disc, -v_plane / |v_plane| (the power above is blind to the friction's
    # direction to first order)
    t, n, u = (f[0] for f in fr)

    def traction(l, y):
        X = l * t - y * u
        v_plane = (V * math.cos(b) - omega * y) * t - omega * l * u
        sigma = K0 * gamma * (y - c)
        return sigma * n - (sigma * math.tan(delta) + c_a) * v_plane / np.linalg.norm(v_plane), X

    def integral(q):
        return dblquad(lambda l, y: q(*traction(l, y)), c, R - bw, lambda y: l_range(y)[0],
                       lambda y: max(l_range(y)), epsrel=1e-9)[0]

    F = np.array([integral(lambda f, X, k=k: f[k]) for k in range(3)])
    T = integral(lambda f, X: np.cross(X, f) @ n)
    assert out["F"][0] == pytest.approx(F, abs=2e-4 * np.linalg.norm(F))
    assert out["torque"][0] == pytest.approx(T, abs=2e-4 * np.linalg.norm(F) * R)
    # Gauss over entry angles across a kink (the path's end switches from s_max to the inner circle):
    # the model's 12 x 6 points are 1.3 % off, 64 x 32 6e-4, 256 x 64 4e-5, hence these points and 2e-4
    assert power == pytest.approx(ref, rel=2e-4)


@pytest.mark.parametrize("sweep,tilt,omega", [(4, 20, 2.0), (4, -15, 2.4), (1, 10, 2.4)])
def test_tilted_back_face_against_its_contact_region(sweep, tilt, omega):
    """A tilted disc: the wall's soil passes the back face along -m, m the in-plane part of the travel,
    (cos(beta), -sin(beta) sin(alpha_t)) in (t, u), normalised. A point X of the back face touches
    the wall where it lies inside the bevel's inner circle (|X| < r - b) and under the surface
    (y > c), and the soil there entered under the rim (at X + s_e m, |X + s_e m| = r, below the
    surface) less than s_max = t_b V_p / V_n ago. Force and axle torque summed over that region on
    a fine grid (midpoint rule) against the model's quadrature along the paths."""
    from discforce.analytical.disc_geometry import frames
    from discforce.analytical.furrow_wall import back_face_reaction

    b, a, V = math.radians(sweep), math.radians(tilt), 2 / 3.6
    t_b, bw = 0.006, 0.006 / math.tan(math.radians(16))
    gamma, c_a, phi, delta = 18247.0, 3700.0, math.radians(35), math.radians(26.57)
    soil = {k: np.array([v]) for k, v in (("gamma", gamma), ("c", 9000.0), ("c_a", c_a), ("phi", phi),
                                          ("delta", delta), ("q", 0.0))}
    sec = Sections(np.array([R]), np.array([D]), np.array([a]))
    fr = frames(np.array([b]), np.array([a]))
    out = back_face_reaction(sec, fr, np.array([V]), np.array([b]), np.array([omega]), soil, t_b, bw,
                             n_arc=256, n_path=64)
    t, n, u = (f[0] for f in fr)
    c = R - D / math.cos(a)
    mt, mu = math.cos(b), -math.sin(b) * math.sin(a)
    Vp = math.hypot(mt, mu)
    mt, mu = mt / Vp, mu / Vp
    s_max = t_b * Vp / (math.sin(b) * math.cos(a))

    N = 1600
    dl, dy = 2 * R / N, (R - c) / N
    l, y = np.meshgrid(-R + dl * (np.arange(N) + 0.5), c + dy * (np.arange(N) + 0.5), indexing="ij")
    Xm = l * mt - y * mu  # X . m with X = l t - y u
    s_e = -Xm + np.sqrt(np.maximum(Xm * Xm - (l * l + y * y) + R * R, 0.0))
    inside = (l * l + y * y < (R - bw) ** 2) & (s_e < s_max) & (y - s_e * mu > c)
    sigma = (1 - math.sin(phi)) * gamma * (y - c) * math.cos(a)
    vt, vu = V * math.cos(b) - omega * y, -V * math.sin(b) * math.sin(a) - omega * l  # disc point, in-plane
    norm = np.hypot(vt, vu)
    tang = sigma * math.tan(delta) + c_a
    w = inside * dl * dy
    Fn, Ft, Fu = np.sum(w * sigma), np.sum(w * tang * -vt / norm), np.sum(w * tang * -vu / norm)
    F = Fn * n + Ft * t + Fu * u
    # torque about +n of f at X = l t - y u: (X x f).n = X_u f_t - X_t f_u (t x u = -n)
    T = np.sum(w * tang * ((-y) * (-vt / norm) - l * (-vu / norm)))
    assert np.linalg.norm(F) > 1.0 and np.sum(inside) > 10000  # a real contact (newtons), well resolved
    # the midpoint grid cuts the region's curved edges: 1.3e-4 of |F| seen at 1600^2 cells, hence 1e-3
    assert out["F"][0] == pytest.approx(F, abs=1e-3 * np.linalg.norm(F))
    assert out["torque"][0] == pytest.approx(T, abs=1e-3 * np.linalg.norm(F) * R)


def test_back_face_surcharge_adds_its_at_rest_pressure():
    """A surcharge q adds K_0 q over the whole contact (sigma_0 = K_0 (gamma z + q), Jaky 1944): the
    normal force grows by K_0 q times the contact area, whatever the depth profile."""
    from discforce.analytical.disc_geometry import frames
    from discforce.analytical.furrow_wall import back_face_reaction

    b, phi = math.radians(5), math.radians(35)
    sec = Sections(np.array([R]), np.array([D]), np.array([0.0]))
    fr = frames(np.array([b]), np.array([0.0]))
    base = {"gamma": 18247.0, "c": 0.0, "c_a": 0.0, "phi": phi, "delta": 0.0, "q": 0.0}
    out = {}
    for q in (0.0, 4000.0):
        soil = {k: np.array([v]) for k, v in (base | {"q": q}).items()}
        out[q] = back_face_reaction(sec, fr, np.array([2 / 3.6]), np.array([b]), np.array([2.0]), soil, 0.006,
                                    0.006 / math.tan(math.radians(16)))
    n = fr[1][0]
    added = out[4000.0]["F"][0] @ n - out[0.0]["F"][0] @ n
    assert out[0.0]["area"][0] > 0
    assert added == pytest.approx((1 - math.sin(phi)) * 4000.0 * out[0.0]["area"][0], rel=1e-12)


def test_front_bevel_over_many_settings():
    """With a front bevel the back terms are zero arrays of the settings' size (not a fixed size)."""
    from discforce.analytical import Options, Soil, predict_many

    soil = Soil(bulk_density=1860, cohesion=9000, adhesion=3700, phi=35, delta=26.57)
    for size in (2, 5):
        p = predict_many(np.linspace(4, 30, size), 0.0, rpm=20.0, soil=soil, options=Options(mode="full", bevel_side="front"))
        assert p.terms["back_face"].shape == (size, 3) and not p.terms["back_face"].any()
        assert p.terms["edge"].shape == (size, 3) and not p.terms["edge"].any()
