"""Paper mode against its equations (section 2.2), written out here independently of the code.

* P, b_z and a_x over a one-sided chord against closed-form integrals of d, d^2, d^3, l d, l d^2;
* the whole force vector at oblique settings against a computation from eqs. 1-18 and the Figure 7
  partition, signs included, with planar factors from their closed forms (so nothing of the model's
  code is reused) and with the curved factors taken as given;
* the active-length rules at intermediate sweeps; the sign of the side force.
"""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from discforce.analytical import Operation, Options, Soil, predict
from discforce.analytical.disc_geometry import DiscSection, active_length
from discforce.analytical.element_integration import integrate
from discforce.analytical.passive_failure import factors
from discforce.data import table4_rpm

SOIL = Soil(bulk_density=1860, cohesion=9000, adhesion=3700, phi=35, delta=26.57)
R, D, V = 0.23, 0.067, 2 / 3.6
G = 9.81


# ---------------------------------------------------------------------------------------------
# Closed forms of the chord integrals, s(l) = sqrt(r^2 - l^2) - c, c = r - h
# ---------------------------------------------------------------------------------------------

def _primitives(r, c):
    def S(l):
        return math.sqrt(r * r - l * l)

    def I_s(l):  # integral of s
        return 0.5 * (l * S(l) + r * r * math.asin(l / r)) - c * l

    def I_s2(l):  # integral of s^2 = r^2 - l^2 - 2 c S + c^2
        return (r * r + c * c) * l - l**3 / 3 - c * (l * S(l) + r * r * math.asin(l / r))

    def I_s3(l):  # integral of (S - c)^3 = S^3 - 3 c S^2 + 3 c^2 S - c^3
        s3 = l / 8 * (5 * r * r - 2 * l * l) * S(l) + 3 / 8 * r**4 * math.asin(l / r)
        return s3 - 3 * c * (r * r * l - l**3 / 3) + 3 * c * c * 0.5 * (l * S(l) + r * r * math.asin(l / r)) - c**3 * l

    def I_ls(l):  # integral of l s
        return -S(l) ** 3 / 3 - c * l * l / 2

    def I_ls2(l):  # integral of l s^2
        return r * r * l * l / 2 - l**4 / 4 + 2 * c / 3 * S(l) ** 3 + c * c * l * l / 2

    return I_s, I_s2, I_s3, I_ls, I_ls2


@pytest.mark.parametrize("tilt", [0.0, 20.0])
@pytest.mark.parametrize("side", ["leading", "trailing", "leading part", "trailing part", "across"])
def test_point_of_action_over_a_one_sided_chord_matches_closed_forms(tilt, side):
    """eqs. 1-8 over one half of the chord: P = A_1 int d^2 + A_lin int d, a_x = (A_1 int l d^2 +
    A_lin int l d)/P, b_z = ((A_2+A_3+A_4)/2 int d^2 + 2/3 A_1 int d^3 + 2/3 A_5 int d^2)/P with
    d = s cos(tilt)."""
    a_t = math.radians(tilt)
    sec = DiscSection(R, D, a_t)
    h = D / math.cos(a_t)
    c = R - h
    L = sec.chord
    lo, hi = {"leading": (0.0, L / 2), "trailing": (-L / 2, 0.0), "leading part": (0.03, L / 2),
              "trailing part": (-L / 2, -0.05), "across": (-0.04, L / 2)}[side]
    A = (2.0e4, 7.0e4, 3.0e3, 1.5e3, 800.0)  # distinct magnitudes so that a swapped term shows
    t = integrate(sec, lo, hi, A)
    prims = _primitives(R, c)
    I_s, I_s2, I_s3, I_ls, I_ls2 = (f(hi) - f(lo) for f in prims)
    ct = math.cos(a_t)
    Id, Id2, Id3, Ild, Ild2 = I_s * ct, I_s2 * ct**2, I_s3 * ct**3, I_ls * ct, I_ls2 * ct**2
    A1, A2, A3, A4, A5 = A
    lin = A2 + A3 + A4 + A5
    P = A1 * Id2 + lin * Id
    a_x = (A1 * Ild2 + lin * Ild) / P
    b_z = ((A2 + A3 + A4) / 2 * Id2 + 2 / 3 * A1 * Id3 + 2 / 3 * A5 * Id2) / P
    # 48-point Gauss on a smooth integrand against exact primitives: agreement to round-off (1e-10)
    assert t.P == pytest.approx(P, rel=1e-10)
    assert t.a_x == pytest.approx(a_x, rel=1e-10)
    assert t.b_z == pytest.approx(b_z, rel=1e-10)
    assert (t.a_x > 0) == side.startswith(("leading", "across"))  # signed: + towards the leading end
    assert 0 < t.b_z < D
    assert t.face_area == pytest.approx(I_s, rel=1e-10)  # in-plane area is the integral of s


def test_an_empty_chord_interval_carries_nothing():
    sec = DiscSection(R, D, 0.0)
    t = integrate(sec, 0.05, 0.05, (2.0e4, 7.0e4, 3.0e3, 1.5e3, 800.0))
    assert t.P == 0.0 and t.face_area == 0.0 and t.a_x == pytest.approx(0.05)
    from discforce.analytical.element_integration import gauss

    assert gauss(lambda l: 1.0 + 0.0 * l, 0.1, 0.1) == 0.0
    assert gauss(lambda l: 1.0 + 0.0 * l, 0.2, 0.1) == 0.0


# ---------------------------------------------------------------------------------------------
# The force vector from eqs. 1-18 and Figure 7, written from the paper
# ---------------------------------------------------------------------------------------------

def mckyes_factors_at_ngamma_minimum(phi, delta, alpha):
    """McKyes-Ali planar factors (background notes 1.2) at the closed-form rupture angle beta* that
    minimises N_gamma (the seismic-wedge expression with no seismic angle)."""
    eps = math.pi / 2 - alpha
    cpe = 1 / math.tan(phi + eps)
    c3 = math.sqrt(math.tan(phi) * (math.tan(phi) + cpe) * (1 + math.tan(delta - eps) * cpe))
    c4 = 1 + math.tan(delta - eps) * (math.tan(phi) + cpe)
    b = math.atan((math.tan(phi) + c3) / c4) - phi
    Dn = math.cos(alpha + delta) + math.sin(alpha + delta) / math.tan(b + phi)
    cot_a, cot_b = 1 / math.tan(alpha), 1 / math.tan(b)
    Ng = (cot_a + cot_b) / (2 * Dn)
    Nc = (1 + cot_b / math.tan(b + phi)) / Dn
    Nq = (cot_a + cot_b) / Dn
    Nca = (1 - cot_a / math.tan(b + phi)) / Dn
    Na = (math.tan(b) + 1 / math.tan(b + phi)) / (Dn * (1 + math.tan(b) * cot_a))
    return Ng, Nc, Nca, Nq, Na


def hand_force(sweep_deg, tilt_deg, rpm, soil, N):
    """(D, V, S) in N, the soil's reaction on the disc, from the paper's section 2.2.

    Geometry: the disc plane is tilted, so the in-plane depth is h = d / cos(tilt) and the element's
    vertical depth d_i = (sqrt(r^2 - l^2) - (r - h)) cos(tilt). Active part from the leading end,
    L_a = L (1 + sin beta) / 2 (the documented rule). P, b_z, a_x: eqs. 1-8. Rotation: eqs. 10-18 with
    AO = r - (d - b_z)/cos(tilt), the in-plane height of the centre above B's level, and AB = a_x.
    Direction (Figure 7): the face pushes along -n; friction lifts the disc by tan(delta_z) along the
    face's up-slope, and along the trace it opposes the slide of the disc point over the soil
    (V_rx1 > 0: the point moves forward relative to the soil, so friction acts backward).
    """
    b, a = math.radians(sweep_deg), math.radians(tilt_deg)
    h = D / math.cos(a)
    L = 2 * math.sqrt(2 * R * h - h * h)
    La = L * (1 + math.sin(b)) / 2
    lo = L / 2 - La

    def di(l):
        return (math.sqrt(R * R - l * l) - (R - h)) * math.cos(a)

    def integral(f):
        return quad(f, lo, 0, epsabs=0, epsrel=1e-13)[0] + quad(f, 0, L / 2, epsabs=0, epsrel=1e-13)[0]

    Ng, Nc, Nca, Nq, Na = N
    gam = soil.unit_weight
    A1 = gam * Ng
    A2, A3, A4 = soil.cohesion * Nc, soil.adhesion * Nca, soil.surcharge * Nq
    A5 = gam / G * Na * (V * math.sin(b)) ** 2
    lin = A2 + A3 + A4 + A5
    Id, Id2, Id3 = (integral(lambda l, k=k: di(l) ** k) for k in (1, 2, 3))
    Ild, Ild2 = integral(lambda l: l * di(l)), integral(lambda l: l * di(l) ** 2)
    P = A1 * Id2 + lin * Id
    bz = ((A2 + A3 + A4) / 2 * Id2 + 2 / 3 * A1 * Id3 + 2 / 3 * A5 * Id2) / P
    ax = (A1 * Ild2 + lin * Ild) / P
    area = Id / math.cos(a)

    omega = rpm * 2 * math.pi / 60
    AO = R - (D - bz) / math.cos(a)
    Vt = omega * AO  # eq. 10
    theta = math.atan(AO / ax)  # eq. 13 (a_x > 0 at these settings)
    Vrx1 = V * math.cos(b) - Vt * math.sin(theta)  # eq. 11
    Vrz1 = Vt * math.cos(theta)  # eq. 12
    Vr = math.sqrt(Vrx1**2 + Vrz1**2)  # eq. 14
    lam_z = math.acos(Vrz1 / Vr)  # eq. 16
    dx, dz = soil.delta * math.sin(lam_z), soil.delta * math.cos(lam_z)  # eqs. 17-18
    sx = -1.0 if Vrx1 > 0 else 1.0
    Tz, Tx = math.tan(dz), math.tan(dx)
    sb, cb, sa, ca = math.sin(b), math.cos(b), math.sin(a), math.cos(a)
    # -n + Tz u + sx Tx t with n = (sb ca, cb ca, sa), u = (-sb sa, -cb sa, ca), t = (cb, -sb, 0)
    fx = -sb * ca - Tz * sb * sa + sx * Tx * cb
    fy = -cb * ca - Tz * cb * sa - sx * Tx * sb
    fz = -sa + Tz * ca
    g = math.sqrt(fx * fx + fy * fy + fz * fz)
    ex, ey, ez = fx + sb * ca, fy + cb * ca, fz + sa  # the in-plane part: the friction direction
    e = math.sqrt(ex * ex + ey * ey + ez * ez)
    Fx = P * fx / g + soil.adhesion * area * ex / e
    Fy = P * fy / g + soil.adhesion * area * ey / e
    Fz = P * fz / g + soil.adhesion * area * ez / e
    return -Fx, Fz, -Fy


SETTINGS = [(26, 0), (26, 20), (45, 0), (45, 20)]


@pytest.mark.parametrize("sweep,tilt", SETTINGS)
def test_force_vector_matches_the_paper_equations_planar(sweep, tilt):
    rake = math.radians(90 - tilt)
    N = mckyes_factors_at_ngamma_minimum(SOIL.phi, SOIL.delta, rake)
    want = hand_force(sweep, tilt, table4_rpm(sweep, tilt), SOIL, N)
    p = predict(Operation(sweep=sweep, tilt=tilt), SOIL, None, Options(factors="planar", minimise="N_gamma"))
    assert p.rpm == pytest.approx(table4_rpm(sweep, tilt))
    # the model finds beta* by a numerical search polished to ~1e-10 and integrates by Gauss;
    # 1e-7 relative is far below any change of an equation (a term's sign moves forces by > 1 %)
    for got, ref in zip((p.draught_N, p.vertical_N, p.side_N), want):
        assert got == pytest.approx(ref, rel=1e-7), (sweep, tilt, (p.draught_N, p.vertical_N, p.side_N), want)


@pytest.mark.parametrize("sweep,tilt", SETTINGS)
def test_force_vector_matches_the_paper_equations_curved(sweep, tilt):
    rake = math.radians(90 - tilt)
    f = factors(SOIL.phi, SOIL.delta, rake)  # the stress-characteristics factors, tested on their own
    want = hand_force(sweep, tilt, table4_rpm(sweep, tilt), SOIL, (f.N_gamma, f.N_c, f.N_ca, f.N_q, f.N_a))
    p = predict(Operation(sweep=sweep, tilt=tilt), SOIL)
    for got, ref in zip((p.draught_N, p.vertical_N, p.side_N), want):
        # quad vs 48-point Gauss on smooth integrands: round-off level; 1e-9
        assert got == pytest.approx(ref, rel=1e-9), (sweep, tilt)


def test_signs_at_oblique_settings():
    """Independent of magnitudes: draught and side positive (the face pushes soil forward and to
    +y, the soil pushes back), vertical upward at tilt 0 (soil rising up the face lifts the disc)."""
    for sweep in (6, 26, 45):
        for tilt in (0, 20):
            p = predict(Operation(sweep=sweep, tilt=tilt), SOIL)
            assert p.draught_N > 0 and p.side_N > 0, (sweep, tilt)
        assert predict(Operation(sweep=sweep, tilt=0), SOIL).vertical_N > 0


# ---------------------------------------------------------------------------------------------
# Active-length rules at intermediate sweeps
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("sweep", [15.0, 30.0, 60.0, 75.0])
def test_sine_rule_at_intermediate_sweeps(sweep):
    sec = DiscSection(R, D, 0.0)
    La, rule = active_length(sec, math.radians(sweep))
    assert rule == "sine rule"
    assert La / sec.chord == pytest.approx((1 + math.sin(math.radians(sweep))) / 2, rel=1e-14)


@pytest.mark.parametrize("sweep,m", [(15.0, 1.0), (30.0, 2.0), (60.0, 3.0), (75.0, 0.5)])
def test_shadow_rule_at_intermediate_sweeps(sweep, m):
    """L_a = L - min(L/2, m d / tan(beta))."""
    sec = DiscSection(R, D, 0.0)
    La, rule = active_length(sec, math.radians(sweep), rupture_ratio_m=m)
    assert rule == "shadow rule from m"
    assert La == pytest.approx(sec.chord - min(sec.chord / 2, m * D / math.tan(math.radians(sweep))), rel=1e-14)


def test_active_length_reaches_the_model():
    """The rule's L_a is the one integrated: at sweep 30 deg, L_a/L = 0.75."""
    p = predict(Operation(sweep=30, tilt=0, rpm=20), SOIL)
    assert p.active_length_m / p.chord_m == pytest.approx(0.75, rel=1e-12)


@pytest.mark.parametrize("sweep", [6, 26, 45])
@pytest.mark.parametrize("tilt", [0, 20])
def test_paper_mode_free_spin_rolls_the_point_of_action(sweep, tilt):
    """Why paper mode's free rpm rises with tilt: with one friction direction at B, zero torque needs
    the in-plane friction along OB, which eqs. 10-18 give when B rolls without slip along the trace,
    Omega |OB| = V cos(beta); |OB| shrinks with tilt (B at a fixed vertical depth, the centre nearer the
    surface in the tilted plane). Exact only as delta -> 0 (eqs. 17-18 scale angles, not tangents):
    within 0.5 % here (0.45 % at 6 deg seen)."""
    p = predict(Operation(sweep=sweep, tilt=tilt, predict_rotation=True), SOIL, None, Options(adhesion_force=False))
    a = math.radians(tilt)
    AO = R - D / math.cos(a) + p.b_z_m / math.cos(a)
    OB = math.hypot(p.a_x_m, AO)
    omega = p.rpm * 2 * math.pi / 60
    assert omega * OB == pytest.approx(V * math.cos(math.radians(sweep)), rel=5e-3)


def test_surcharge_and_accumulation_add_q_N_q_over_the_active_chord():
    """eq. 3: a surcharge q adds q N_q integral of d_i dl to P (curved factors do not depend on q);
    the paper-mode accumulation option adds q_acc = k_acc gamma d sin(beta) the same way."""
    sweep, tilt = 45.0, 20.0
    a = math.radians(tilt)
    sec = DiscSection(R, D, a)
    L = sec.chord
    La = L * (1 + math.sin(math.radians(sweep))) / 2
    I_d = integrate(sec, L / 2 - La, L / 2, (0.0, 1.0, 0.0, 0.0, 0.0)).P_c  # integral of d_i
    N_q = factors(SOIL.phi, SOIL.delta, math.pi / 2 - a).N_q
    base = predict(Operation(sweep=sweep, tilt=tilt, rpm=17.07), SOIL)
    q = 2000.0
    loaded = predict(Operation(sweep=sweep, tilt=tilt, rpm=17.07), SOIL.replace(surcharge=q))
    assert loaded.P_N - base.P_N == pytest.approx(q * N_q * I_d, rel=1e-9)
    acc = predict(Operation(sweep=sweep, tilt=tilt, rpm=17.07), SOIL, None, Options(accumulation=True))
    q_acc = 0.5 * SOIL.unit_weight * D * math.sin(math.radians(sweep))
    assert acc.P_N - base.P_N == pytest.approx(q_acc * N_q * I_d, rel=1e-9)


def test_scrubbing_force_is_normal_plus_friction_along_the_wall_slide():
    """The scrubbing term: N_s along +n and tan(delta) N_s along the slot wall's slide over the back face
    (the wall at rest: minus the disc point's in-plane velocity at the term's centroid C)."""
    from discforce.analytical.disc_geometry import frame
    from discforce.analytical.scrubbing import jaky_k0, scrub_normal_force

    sweep, rpm = 6.0, 24.22
    b = math.radians(sweep)
    base = predict(Operation(sweep=sweep), SOIL)
    scrub = predict(Operation(sweep=sweep), SOIL, None, Options(scrubbing=True))
    F = np.array([-(scrub.draught_N - base.draught_N), -(scrub.side_N - base.side_N), scrub.vertical_N - base.vertical_N])
    sec = DiscSection(R, D, 0.0)
    N_s, l_c, z_c = scrub_normal_force(sec, -sec.chord / 2, sec.chord / 2 - base.active_length_m,
                                       SOIL.unit_weight, jaky_k0(SOIL.phi))
    t, n, u = frame(b, 0.0)
    assert F @ n == pytest.approx(N_s, rel=1e-9)
    omega = rpm * 2 * math.pi / 60
    y = R - D + z_c  # C below the centre
    slide = -(V * math.cos(b) - omega * y) * t + (omega * l_c) * u  # minus the disc point: n x X = -l u - y t
    slide /= np.linalg.norm(slide)
    assert F - N_s * n == pytest.approx(math.tan(SOIL.delta) * N_s * slide, rel=1e-6, abs=1e-9)


def test_depth_limits_name_the_field():
    from discforce.errors import ConfigError

    with pytest.raises(ConfigError, match="depth.*diameter"):
        predict(Operation(sweep=30, depth=0.46), SOIL)
    with pytest.raises(ConfigError, match="depth.*in-plane depth"):
        predict(Operation(sweep=30, depth=0.44, tilt=20), SOIL)  # 0.44 / cos 20 = 0.468 m > 0.46 m
    with pytest.raises(ConfigError, match="rotation.*one of rpm, speed_ratio"):
        predict(Operation(sweep=30, rpm=10, speed_ratio=1.0), SOIL)
    predict(Operation(sweep=30, depth=0.43, tilt=20), SOIL)  # 0.458 m: allowed
