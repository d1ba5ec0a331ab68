//! Linear cohesion, paper eqs. 35-36: F_c = xi A_c, attractive along the normal while in contact.
//!
//! **Choice of the contact area** (spec item 6): A_c = pi a^2 with a the radius of the circle where
//! the two surfaces intersect, from the exact geometry:
//! - sphere-sphere, centre distance d: the circle's plane lies at d_a = (d^2 + r_a^2 - r_b^2) / (2 d)
//!   from centre a, and a^2 = r_a^2 - d_a^2;
//! - sphere-plane (and a sphere against any rigid surface, taken locally as its tangent plane),
//!   centre at distance d from the surface: a^2 = r^2 - d^2 = 2 r U_n - U_n^2;
//! - sphere against a shape's edge (the disc's rim and bevel edges): the tangent plane's circle
//!   would overstate the wetted steel, about tenfold at the paper's 16 deg sharp edge. There the
//!   shape gives the area of its faces inside the sphere, each projected on the plane normal to
//!   the contact normal (the part of the adhesion that pulls along it), and a^2 = A / pi
//!   ([`dem_geometry::Shape::cut_area`]; for a face whose whole circle lies on it, this is the
//!   tangent plane's value again).
//!
//! For small overlaps A_c ~ 2 pi r_eq U_n. Codes differ here by a factor of two: some use
//! pi r_eq U_n or the overlap-weighted formula; this one is the geometric intersection area, as the
//! LIGGGHTS `sjkr` model computes it.

/// Distance from centre a to the plane of the intersection circle,
/// d_a = (d^2 + r_a^2 - r_b^2) / (2 d), from d^2 and 1/d (which the caller has at hand).
#[inline(always)]
pub fn sphere_sphere_plane_distance(ra: f64, rb: f64, d2: f64, inv_d: f64) -> f64 {
    0.5 * (d2 + ra * ra - rb * rb) * inv_d
}

/// Squared radius a^2 = r_a^2 - d_a^2 of the intersection circle of two spheres, from sphere a's
/// radius and the distance d_a of the circle's plane from its centre
/// ([`sphere_sphere_plane_distance`]).
#[inline(always)]
pub fn sphere_sphere_a2(ra: f64, da: f64) -> f64 {
    (ra * ra - da * da).max(0.0)
}

/// Squared radius a^2 of the circle where a plane at distance `d` from the centre cuts a sphere.
#[inline(always)]
pub fn sphere_plane_a2(r: f64, d: f64) -> f64 {
    (r * r - d * d).max(0.0)
}

/// The squared radius a^2 = A / pi of the circle of area A: how a shape's cut area at an edge
/// ([`dem_geometry::Shape::cut_area`]) enters F_c = pi xi a^2.
#[inline(always)]
pub fn circle_a2(area: f64) -> f64 {
    area * std::f64::consts::FRAC_1_PI
}

/// pi xi, the per-pair factor of F_c = pi xi a^2 [N/m^2].
#[inline(always)]
pub fn pi_xi(xi: f64) -> f64 {
    std::f64::consts::PI * xi
}

/// Cohesive force F_c = (pi xi) a^2 [N] (eq. 35) from the pair's factor [`pi_xi`].
#[inline(always)]
pub fn force(pi_xi: f64, a2: f64) -> f64 {
    pi_xi * a2
}

#[cfg(test)]
mod tests {
    use super::*;
    /// Both formulas against the small-overlap limit 2 pi r_eq U_n (relative error O(U_n / r):
    /// with U_n / r = 1e-6 the tolerance 1e-5 is loose), and the symmetric case against a^2 = r^2 - (d/2)^2.
    #[test]
    fn areas() {
        let (ra, rb) = (0.01, 0.02);
        let un = 1e-8;
        let d = ra + rb - un;
        let req = ra * rb / (ra + rb);
        let a2 = sphere_sphere_a2(ra, sphere_sphere_plane_distance(ra, rb, d * d, 1.0 / d));
        assert!((a2 / (2.0 * req * un) - 1.0).abs() < 1e-5);
        // the circle is the same seen from either sphere: d_a + d_b = d (1e-15: rounding)
        let da = sphere_sphere_plane_distance(ra, rb, d * d, 1.0 / d);
        let db = sphere_sphere_plane_distance(rb, ra, d * d, 1.0 / d);
        assert!((da + db - d).abs() < 1e-15);
        assert!((sphere_sphere_a2(rb, db) - a2).abs() < 1e-6 * a2);
        let a2 = sphere_plane_a2(ra, ra - un);
        assert!((a2 / (2.0 * ra * un) - 1.0).abs() < 1e-5);
        let a2 = sphere_sphere_a2(
            0.01,
            sphere_sphere_plane_distance(0.01, 0.01, 0.018f64.powi(2), 1.0 / 0.018),
        );
        assert!((a2 - (1e-4 - 0.009f64 * 0.009)).abs() < 1e-16);
        // F_c = xi pi a^2 exactly as written in eq. 35 (1 ulp: the product's order)
        let f = force(pi_xi(9000.0), 1e-6);
        assert!((f - 9000.0 * std::f64::consts::PI * 1e-6).abs() <= f64::EPSILON * f);
    }
}
