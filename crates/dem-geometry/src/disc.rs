//! The analytic flat disc blade with a bevelled rim.
//!
//! Frame (local): the axle is the z axis; the origin is the disc centre, on the axle at mid-thickness;
//! the **working face** (flat, unbevelled) is the plane z = +t/2 facing +z; the **back face**, which
//! carries the bevel, is z = -t/2 facing -z. The engine places the disc by mapping local +z to the
//! working-face normal n of the frame spec and the origin to the disc centre.
//!
//! Cross-section in the half-plane (rho = distance from the axle, z), a convex polygon, counter-clockwise:
//! ```text
//!  z = +t/2   (0, t/2) ---------------------------- (R, t/2)          working face, flat to the rim
//!                |                                     | rim, height e (edge thickness; 0: sharp edge)
//!                | axle (no surface)          (R, t/2 - e)
//!                |                                  /  bevel, wedge angle b with the working face
//!  z = -t/2   (0, -t/2) ------------------ (R_b, -t/2)     back face, flat to R_b = R - (t - e) / tan b
//! ```
//! The bevel is a cone on the back face; the hub region is flat on both faces. A sphere's contact is
//! the closest point of this polygon to the centre's (rho, z), rotated back about the axle: exact, with
//! no tessellation error, and a centre inside the steel gets the nearest boundary point with a negative
//! distance.
//!
//! The disc is convex, so a sphere touches it at one point only: every contact has feature 0, and
//! contact history survives the closest point moving from the working face over the edge onto the
//! bevel and the back face.
//!
//! Near the rim a sphere cuts more steel than its closest point shows, or less than the tangent
//! plane's circle: [`Shape::cut_area`] gives the area of the faces inside the sphere (see
//! `Profile::cut_area`), which the engine's adhesion uses.
use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::error::check;
use crate::revolve::Profile;
use crate::{Aabb, DVec3, GeometryError, Shape, SurfacePoint, TriMesh};

/// The analytic bevelled flat disc (diameter D, thickness t, bevel wedge angle b, edge thickness e).
/// See the module documentation for the frame.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(try_from = "DiscParams", into = "DiscParams")]
pub struct Disc {
    diameter: f64,
    thickness: f64,
    bevel_angle: f64,
    edge_thickness: f64,
    profile: Profile,
}

#[derive(Clone, Serialize, Deserialize)]
struct DiscParams {
    diameter: f64,
    thickness: f64,
    bevel_angle: f64,
    edge_thickness: f64,
}

impl TryFrom<DiscParams> for Disc {
    type Error = GeometryError;
    fn try_from(p: DiscParams) -> Result<Self, GeometryError> {
        Disc::with_edge(p.diameter, p.thickness, p.bevel_angle, p.edge_thickness)
    }
}

impl From<Disc> for DiscParams {
    fn from(d: Disc) -> Self {
        DiscParams {
            diameter: d.diameter,
            thickness: d.thickness,
            bevel_angle: d.bevel_angle,
            edge_thickness: d.edge_thickness,
        }
    }
}

impl PartialEq for Disc {
    fn eq(&self, o: &Self) -> bool {
        (
            self.diameter,
            self.thickness,
            self.bevel_angle,
            self.edge_thickness,
        ) == (o.diameter, o.thickness, o.bevel_angle, o.edge_thickness)
    }
}

impl Disc {
    /// A disc with a sharp edge: `diameter` D (m), `thickness` t (m), bevel wedge angle `bevel_angle`
    /// (rad, in (0, pi/2]; pi/2 is a square rim without bevel). The paper's blade: D = 0.46 m,
    /// t = 0.006 m, b = 16 deg.
    pub fn new(diameter: f64, thickness: f64, bevel_angle: f64) -> Result<Self, GeometryError> {
        Disc::with_edge(diameter, thickness, bevel_angle, 0.0)
    }

    /// A disc whose edge keeps a cylindrical land of `edge_thickness` e (m, in [0, t]) at the rim.
    pub fn with_edge(
        diameter: f64,
        thickness: f64,
        bevel_angle: f64,
        edge_thickness: f64,
    ) -> Result<Self, GeometryError> {
        let (d, t, b, e) = (diameter, thickness, bevel_angle, edge_thickness);
        check(
            d.is_finite() && d > 0.0,
            "disc diameter",
            d,
            "finite and > 0",
        )?;
        check(
            t.is_finite() && t > 0.0,
            "disc thickness",
            t,
            "finite and > 0",
        )?;
        check(
            b > 0.0 && b <= std::f64::consts::FRAC_PI_2,
            "disc bevel angle",
            b,
            "in (0, pi/2] rad",
        )?;
        check(
            e >= 0.0 && e <= t,
            "disc edge thickness",
            e,
            "in [0, thickness]",
        )?;
        let r = 0.5 * d;
        let run = Disc::bevel_run(t, b, e);
        check(
            run < r,
            "disc bevel angle",
            b,
            "large enough that the bevel ends inside the rim",
        )?;
        let h = 0.5 * t;
        let profile = Profile::new(
            &[
                DVec2::new(0.0, -h),
                DVec2::new(r - run, -h),
                DVec2::new(r, h - e),
                DVec2::new(r, h),
                DVec2::new(0.0, h),
            ],
            &[true, true, true, true, false],
        );
        Ok(Disc {
            diameter,
            thickness,
            bevel_angle,
            edge_thickness,
            profile,
        })
    }

    /// Radial length of the bevel (m): (t - e) / tan b, exactly 0 for b = pi/2.
    fn bevel_run(t: f64, b: f64, e: f64) -> f64 {
        if b >= std::f64::consts::FRAC_PI_2 {
            0.0
        } else {
            (t - e) / b.tan()
        }
    }

    /// Diameter D (m).
    pub fn diameter(&self) -> f64 {
        self.diameter
    }

    /// Radius R = D / 2 (m).
    pub fn radius(&self) -> f64 {
        0.5 * self.diameter
    }

    /// Thickness t (m).
    pub fn thickness(&self) -> f64 {
        self.thickness
    }

    /// Bevel wedge angle b (rad).
    pub fn bevel_angle(&self) -> f64 {
        self.bevel_angle
    }

    /// Thickness of the edge land at the rim, e (m).
    pub fn edge_thickness(&self) -> f64 {
        self.edge_thickness
    }

    /// Radius where the bevel meets the flat back face, R_b = R - (t - e) / tan b (m).
    pub fn back_face_radius(&self) -> f64 {
        self.radius() - Disc::bevel_run(self.thickness, self.bevel_angle, self.edge_thickness)
    }

    /// The disc as a closed triangle mesh of `segments` divisions of the turn, outward normals (for
    /// output, and to compare mesh and analytic contact).
    pub fn tessellate(&self, segments: usize) -> TriMesh {
        self.profile.tessellate(segments)
    }
}

impl Shape for Disc {
    fn query(&self, centre: DVec3, reach: f64, out: &mut Vec<SurfacePoint>) {
        self.profile.query(centre, reach, out)
    }

    fn local_aabb(&self) -> Aabb {
        let (r, h) = (self.radius(), 0.5 * self.thickness);
        Aabb::new(DVec3::new(-r, -r, -h), DVec3::new(r, r, h))
    }

    /// The cut area at the rim and the bevel's edges (see [`Profile::cut_area`] for the model:
    /// each face straight along the circumference, exact to O(a / R)).
    fn cut_area(&self, centre: DVec3, radius: f64, sp: &SurfacePoint) -> Option<f64> {
        self.profile.cut_area(centre, radius, sp.normal)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::{assert_consistent, assert_continuous, query};
    use crate::Sides;

    const D: f64 = 0.46;
    const T: f64 = 0.006;

    fn paper_disc() -> Disc {
        Disc::new(D, T, 16f64.to_radians()).unwrap()
    }

    /// A centre at radius `rho`, height `z` and azimuth `phi`.
    fn at(rho: f64, z: f64, phi: f64) -> DVec3 {
        DVec3::new(rho * phi.cos(), rho * phi.sin(), z)
    }

    /// The projected area of the true (revolved, not straightened) surface inside the sphere, by a
    /// midpoint rule in (rho, phi) over every face of the profile of `d`.
    fn wetted_area_by_quadrature(d: &Disc, c: DVec3, r: f64, n: DVec3) -> f64 {
        let (rr, h, rb) = (d.radius(), 0.5 * d.thickness(), d.back_face_radius());
        let e = d.edge_thickness();
        let phi_c = c.y.atan2(c.x);
        let rho_c = c.x.hypot(c.y);
        // faces as (rho range, z(rho), outward normal in (rho, z), dA / (rho drho dphi))
        let slope = (h - e - (-h)) / (rr - rb);
        let bevel_n = DVec2::new(slope, -1.0).normalize();
        type Face = (f64, f64, Box<dyn Fn(f64) -> f64>, DVec2, f64);
        let faces: Vec<Face> = vec![
            (0.0, rr, Box::new(move |_| h), DVec2::Y, 1.0),
            (0.0, rb, Box::new(move |_| -h), -DVec2::Y, 1.0),
            (
                rb,
                rr,
                Box::new(move |rho| -h + (rho - rb) * slope),
                bevel_n,
                (1.0 + slope * slope).sqrt(),
            ),
        ];
        let m = 1200;
        let dphi = 2.0 * r / rho_c.max(r) * 1.2;
        let mut area = 0.0;
        for (lo, hi, z, nf, stretch) in &faces {
            let (lo, hi) = (lo.max(rho_c - 1.2 * r), hi.min(rho_c + 1.2 * r));
            if hi <= lo {
                continue;
            }
            let (drho, dp) = ((hi - lo) / m as f64, 2.0 * dphi / m as f64);
            for i in 0..m {
                let rho = lo + (i as f64 + 0.5) * drho;
                for k in 0..m {
                    let phi = phi_c - dphi + (k as f64 + 0.5) * dp;
                    let x = DVec3::new(rho * phi.cos(), rho * phi.sin(), z(rho));
                    if (x - c).length_squared() < r * r {
                        let nf3 = DVec3::new(nf.x * phi.cos(), nf.x * phi.sin(), nf.y);
                        area += nf3.dot(n) * rho * drho * dp * stretch;
                    }
                }
            }
        }
        area
    }

    /// Away from the rim a face's circle lies on the face: no correction (the tangent plane's
    /// pi (r^2 - d^2) is exact). On a square rim, where the circle just reaches the corner, the cut
    /// area starts from that same value (continuity, 1e-6 relative: the circle crosses the edge by
    /// 1e-9 m). (On the paper's 16 deg edge the sphere pierces the thin wedge and cuts the bevel
    /// before its circle on the working face reaches the edge: see the quadrature test.)
    #[test]
    fn cut_area_on_a_face_is_the_tangent_circle() {
        let (r, z) = (0.005, 0.003 + 0.004);
        let d = paper_disc();
        for c in [
            at(0.1, z, 0.3),
            at(0.0, z, 0.0),
            at(0.15, -0.003 - 0.004, 1.0),
        ] {
            let sp = query(&d, c, r)[0];
            assert_eq!(d.cut_area(c, r, &sp), None, "at {c}");
        }
        let square = Disc::with_edge(D, T, std::f64::consts::FRAC_PI_2, T).unwrap();
        let a = (r * r - 0.004f64 * 0.004).sqrt();
        let inside = at(0.23 - a - 1e-9, z, 0.3);
        let sp = query(&square, inside, r)[0];
        assert_eq!(square.cut_area(inside, r, &sp), None);
        let over = at(0.23 - a + 1e-9, z, 0.3);
        let sp = query(&square, over, r)[0];
        let got = square
            .cut_area(over, r, &sp)
            .expect("the circle runs over the rim");
        let full = std::f64::consts::PI * a * a;
        assert!((got / full - 1.0).abs() < 1e-6, "{got} vs {full}");
    }

    /// A square rim (edge land e = t, no bevel): a sphere on the bisector of the rim's corner at
    /// distance d cuts the working face and the rim each in the segment of a circle of radius
    /// a = sqrt(r^2 - s^2), s = d / sqrt(2), whose chord lies s beyond the circle's centre; each
    /// counts cos 45 deg along the normal: A = sqrt(2) (a^2 acos(s / a) - s sqrt(a^2 - s^2))
    /// (1e-12 relative: rounding; the implementation integrates by the arcsine form).
    #[test]
    fn cut_area_at_a_square_corner_closed_form() {
        let d = Disc::with_edge(D, T, std::f64::consts::FRAC_PI_2, T).unwrap();
        let r = 0.005;
        for dist in [0.001, 0.003, 0.0045] {
            let s = dist / 2f64.sqrt();
            let c = at(0.23 + s, 0.003 + s, 0.4);
            let sp = query(&d, c, r)[0];
            assert!((sp.distance - dist).abs() < 1e-15);
            let a2 = r * r - s * s;
            let a = a2.sqrt();
            let exact = 2f64.sqrt() * (a2 * (s / a).acos() - s * (a2 - s * s).sqrt());
            let got = d.cut_area(c, r, &sp).unwrap();
            assert!(
                (got / exact - 1.0).abs() < 1e-12,
                "d = {dist}: {got} vs {exact}"
            );
            let tangent = std::f64::consts::PI * (r * r - dist * dist);
            assert!(
                got < 0.6 * tangent,
                "the corner cuts less than the tangent plane"
            );
        }
    }

    /// The paper's sharp edge (16 deg wedge): the model's cut area against a quadrature of the
    /// true revolved working face, bevel and back face inside the sphere. The model straightens
    /// the faces along the circumference, an error of order a / R (a <= r = 4 mm, R = 230 mm:
    /// 1.7 %); measured 0.4 to 0.6 %, tolerance 1 % (the quadrature itself moves by less than
    /// 0.1 % from 1200^2 to 2400^2 points). At the edge the tangent plane's circle overstates the
    /// area about tenfold (measured 9.7 to 14x here).
    #[test]
    fn cut_area_at_the_sharp_edge_against_quadrature() {
        let d = paper_disc();
        let r = 0.004;
        let (rr, h) = (0.23, 0.003);
        for (dr, dz) in [
            (0.0005, 0.002),
            (0.002, 0.0005),
            (0.001, 0.001),
            (-0.001, 0.0025),
        ] {
            let c = at(rr + dr, h + dz, 0.9);
            let sp = query(&d, c, r)[0];
            let got = d.cut_area(c, r, &sp).expect("the sphere reaches the edge");
            let want = wetted_area_by_quadrature(&d, c, r, sp.normal);
            assert!(
                (got / want - 1.0).abs() < 0.01,
                "at ({dr}, {dz}): model {got}, surface {want}"
            );
            if (sp.point - at(rr, h, 0.9)).length() < 1e-12 {
                let tangent = std::f64::consts::PI * (r * r - sp.distance * sp.distance);
                assert!(
                    got < 0.2 * tangent,
                    "on the edge: {got} vs tangent plane {tangent}"
                );
            }
        }
    }

    #[test]
    fn geometry_of_the_paper_blade() {
        let d = paper_disc();
        let run = 0.006 / 16f64.to_radians().tan();
        assert!((d.back_face_radius() - (0.23 - run)).abs() < 1e-15);
        assert!(
            (run - 0.020925).abs() < 1e-5,
            "bevel runs about 20.9 mm: {run}"
        );
        assert_eq!(
            d.local_aabb(),
            Aabb::new(
                DVec3::new(-0.23, -0.23, -0.003),
                DVec3::new(0.23, 0.23, 0.003)
            )
        );
    }

    #[test]
    fn faces_closed_form() {
        let d = paper_disc();
        let phi = 0.7;
        // Working face: distance z - t/2, normal +z.
        let c = at(0.1, 0.007, phi);
        let out = query(&d, c, 0.01);
        assert_eq!(out.len(), 1);
        assert!((out[0].distance - 0.004).abs() < 1e-15);
        assert!((out[0].normal - DVec3::Z).length() < 1e-15);
        assert!((out[0].point - at(0.1, 0.003, phi)).length() < 1e-15);
        assert_eq!(out[0].feature, 0);
        // Back face (hub region): distance -t/2 - z, normal -z.
        let out = query(&d, at(0.15, -0.008, phi), 0.01);
        assert!((out[0].distance - 0.005).abs() < 1e-15);
        assert!((out[0].normal + DVec3::Z).length() < 1e-15);
    }

    #[test]
    fn bevel_and_edge_closed_form() {
        let d = paper_disc();
        let (b, r, h) = (16f64.to_radians(), 0.23, 0.003);
        // Bevel line from the edge (R, h) towards (R_b, -h): direction u, outward normal m.
        let u = DVec2::new(-b.cos(), -b.sin());
        let m = DVec2::new(b.sin(), -b.cos());
        let edge = DVec2::new(r, h);
        // A point 2 mm off the bevel, 10 mm along it from the edge.
        let p = edge + u * 0.010 + m * 0.002;
        let phi = -2.0;
        let c = at(p.x, p.y, phi);
        let out = query(&d, c, 0.003);
        assert_eq!(out.len(), 1);
        assert!((out[0].distance - 0.002).abs() < 1e-14, "{:?}", out[0]);
        let n = at(m.x, m.y, phi);
        assert!((out[0].normal - n).length() < 1e-12);
        let q = edge + u * 0.010;
        assert!((out[0].point - at(q.x, q.y, phi)).length() < 1e-14);
        // Beyond the sharp edge, in its wedge of normals: distance to the edge circle.
        let p = edge + DVec2::new(0.003, 0.001);
        let out = query(&d, at(p.x, p.y, phi), 0.01);
        assert!((out[0].distance - 0.003f64.hypot(0.001)).abs() < 1e-14);
        assert!((out[0].point - at(r, h, phi)).length() < 1e-15);
        assert_consistent(&out, at(p.x, p.y, phi));
    }

    #[test]
    fn inside_the_steel_is_negative() {
        let d = paper_disc();
        let c = at(0.05, 0.002, 1.0);
        let out = query(&d, c, 0.0);
        assert_eq!(out.len(), 1);
        assert!((out[0].distance + 0.001).abs() < 1e-15);
        assert!((out[0].normal - DVec3::Z).length() < 1e-15);
        assert_consistent(&out, c);
        // Inside the bevel wedge, nearer the bevel than the working face.
        let (b, r, h) = (16f64.to_radians(), 0.23, 0.003);
        let p = DVec2::new(r, h)
            + DVec2::new(-b.cos(), -b.sin()) * 0.015
            + DVec2::new(-b.sin(), b.cos()) * 0.0005;
        let out = query(&d, at(p.x, p.y, 0.0), 0.0);
        assert!((out[0].distance + 0.0005).abs() < 1e-12, "{:?}", out[0]);
        assert!((out[0].normal - DVec3::new(b.sin(), 0.0, -b.cos())).length() < 1e-12);
    }

    #[test]
    fn on_the_axle_there_is_no_nan() {
        let d = paper_disc();
        for c in [
            DVec3::new(0.0, 0.0, 0.01),
            DVec3::new(0.0, 0.0, -0.01),
            DVec3::ZERO,
            DVec3::new(0.0, 0.0, 0.003),
        ] {
            let out = query(&d, c, 1.0);
            assert_eq!(out.len(), 1);
            let p = out[0];
            assert!(
                p.point.is_finite() && p.normal.is_finite() && p.distance.is_finite(),
                "{p:?}"
            );
            assert!((p.distance - (c.z.abs() - 0.003)).abs() < 1e-15, "{p:?}");
            assert!((p.normal.z.abs() - 1.0).abs() < 1e-15);
        }
    }

    #[test]
    fn edge_land_is_a_rim_cylinder() {
        let d = Disc::with_edge(D, T, 16f64.to_radians(), 0.001).unwrap();
        assert!((d.back_face_radius() - (0.23 - 0.005 / 16f64.to_radians().tan())).abs() < 1e-15);
        // Beside the land (z between t/2 - e and t/2): radial distance.
        let out = query(&d, at(0.2335, 0.0025, 0.3), 0.01);
        assert!((out[0].distance - 0.0035).abs() < 1e-14);
        assert!((out[0].normal - at(1.0, 0.0, 0.3)).length() < 1e-14);
        // A square rim (no bevel) is a plain short cylinder.
        let flat = Disc::new(D, T, std::f64::consts::FRAC_PI_2).unwrap();
        assert_eq!(flat.back_face_radius(), 0.23);
        let out = query(&flat, at(0.235, -0.002, 0.0), 0.01);
        assert!((out[0].distance - 0.005).abs() < 1e-14);
    }

    #[test]
    fn rejects_bad_parameters() {
        assert!(Disc::new(0.0, T, 0.3).is_err());
        assert!(Disc::new(D, T, 0.0).is_err());
        assert!(Disc::new(D, T, 2.0).is_err());
        assert!(Disc::with_edge(D, T, 0.3, 0.007).is_err());
        // A bevel so shallow that it would cross the axle.
        assert!(Disc::new(0.01, T, 0.1).is_err());
    }

    /// A path in the meridian plane at azimuth `phi` going round the edge at `offset` from it: over the
    /// working face, through the edge's wedge of normals, and down along the bevel.
    fn edge_arc(phi: f64, offset: f64, n: usize) -> Vec<DVec3> {
        let (r, h) = (0.23, 0.003);
        let (start, end) = (175f64.to_radians(), -160f64.to_radians());
        (0..=n)
            .map(|k| {
                let a = start + (end - start) * k as f64 / n as f64;
                at(r + offset * a.cos(), h + offset * a.sin(), phi)
            })
            .collect()
    }

    #[test]
    fn sweep_face_edge_bevel_is_continuous() {
        let d = paper_disc();
        let path = edge_arc(0.4, 0.002, 4000);
        assert_continuous(&d, &path, 0.0025, 1);
        // Closed forms along the arc: over the face, distance = offset * sin(angle); in the edge wedge,
        // the offset itself; over the bevel, offset * sin(angle to the bevel line).
        let b = 16f64.to_radians();
        for (k, c) in path.iter().enumerate() {
            let a = 175f64.to_radians() - 335f64.to_radians() * k as f64 / 4000.0;
            let expected = if a >= std::f64::consts::FRAC_PI_2 {
                0.002 * a.sin()
            } else if a >= b - std::f64::consts::FRAC_PI_2 {
                0.002
            } else {
                0.002 * (a - (b - std::f64::consts::PI)).sin()
            };
            let out = query(&d, *c, 0.0025);
            assert!(
                (out[0].distance - expected).abs() < 1e-12,
                "angle {a}: {:?} vs {expected}",
                out[0]
            );
        }
        // A line parallel to the bevel, 1 mm off it: from beyond the edge, along the bevel, over the
        // corner where the bevel meets the back face, and on under the back face.
        let (u, m) = (
            DVec2::new(-b.cos(), -b.sin()),
            DVec2::new(b.sin(), -b.cos()),
        );
        let path: Vec<DVec3> = (0..=3000)
            .map(|k| {
                let p =
                    DVec2::new(0.23, 0.003) + u * (-0.003 + 0.033 * k as f64 / 3000.0) + m * 0.001;
                at(p.x, p.y, 2.5)
            })
            .collect();
        assert_continuous(&d, &path, 0.004, 1);
    }

    #[test]
    fn mesh_disc_agrees_with_the_analytic_disc() {
        let d = paper_disc();
        let segments = 360;
        let mesh = d.tessellate(segments).with_sides(Sides::Front);
        // The polygonal rim lies inside the circle by at most R (1 - cos(pi / n)).
        let sag = 0.23 * (1.0 - (std::f64::consts::PI / segments as f64).cos());
        let path = edge_arc(0.3, 0.002, 2000);
        assert_continuous(&mesh, &path, 0.0025, 1);
        for c in &path {
            let a = query(&d, *c, 0.0025)[0];
            let m = query(&mesh, *c, 0.0025)[0];
            assert!(
                (a.distance - m.distance).abs() <= sag + 1e-12,
                "{a:?} {m:?}"
            );
        }
        // Random centres round the rim, half of them on a meridian of the tessellation (where the
        // contact is on mesh edges and vertices): one contact, within the sag of the analytic one.
        let mut rng = crate::test_util::Rng(3);
        let step = std::f64::consts::TAU / segments as f64;
        for k in 0..20000 {
            let mut phi = std::f64::consts::TAU * rng.uniform();
            if k % 2 == 0 {
                phi = (phi / step).round() * step + 1e-14 * (rng.uniform() - 0.5);
            }
            let c = at(
                0.20 + 0.04 * rng.uniform(),
                -0.008 + 0.016 * rng.uniform(),
                phi,
            );
            let a = query(&d, c, 0.004);
            if a.is_empty() || a[0].distance < 5e-4 || a[0].distance > 0.004 - 2.0 * sag {
                continue;
            }
            let m = query(&mesh, c, 0.004);
            assert_eq!(m.len(), 1, "at {c}: {m:?} vs {a:?}");
            assert!(
                (m[0].distance - a[0].distance).abs() <= sag + 1e-12,
                "at {c}: {m:?} vs {a:?}"
            );
        }
        // Faces far from the rim agree exactly.
        for c in [at(0.1, 0.005, 1.0), at(0.05, -0.004, -1.0)] {
            let a = query(&d, c, 0.003)[0];
            let m = query(&mesh, c, 0.003);
            assert_eq!(m.len(), 1);
            assert!(
                (a.distance - m[0].distance).abs() < 1e-12
                    && (a.normal - m[0].normal).length() < 1e-12
            );
        }
    }
}
