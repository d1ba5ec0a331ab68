//! Surfaces of revolution about the local z axis, given by a convex polygon in the meridian half-plane.
//!
//! A point at radius rho = sqrt(x^2 + y^2) and height z maps to (rho, z). For rho >= 0 everywhere in the
//! polygon, the closest point of the revolved surface to a centre lies in the centre's own meridian
//! half-plane, so the 3-D closest point is the 2-D closest point of the polygon boundary rotated back:
//! exact, and a handful of segment projections. On the axle (rho = 0) every meridian is equivalent and
//! the x meridian is used, so no division by zero occurs.
use glam::DVec2;

use crate::{DVec3, SurfacePoint, TriMesh};

/// A convex polygon in the (rho, z) half-plane, counter-clockwise (rho to the right, z up), some of
/// whose edges are surface (`active`) and some not (the axle, a missing cap).
#[derive(Clone, Debug)]
pub(crate) struct Profile {
    vertices: Vec<DVec2>,
    active: Vec<bool>,
    normals: Vec<DVec2>,
    /// Whether the polygon encloses solid (centres inside get a negative distance). A two-vertex
    /// "polygon" is a single segment, a zero-thickness shell: never solid, contact from either side.
    solid: bool,
}

impl Profile {
    /// `vertices[i] -> vertices[i + 1]` (cyclic) is edge i; `active[i]` says whether it is surface.
    /// Consecutive duplicate vertices are merged (an edge of zero length is no edge).
    pub(crate) fn new(vertices: &[DVec2], active: &[bool]) -> Self {
        assert_eq!(vertices.len(), active.len());
        let n = vertices.len();
        let mut v = Vec::with_capacity(n);
        let mut a = Vec::with_capacity(n);
        for i in 0..n {
            if vertices[i] != vertices[(i + 1) % n] {
                v.push(vertices[i]);
                a.push(active[i]);
            }
        }
        let m = v.len();
        let normals = (0..m)
            .map(|i| {
                let d = v[(i + 1) % m] - v[i];
                DVec2::new(d.y, -d.x).normalize()
            })
            .collect();
        Profile {
            solid: m > 2,
            vertices: v,
            active: a,
            normals,
        }
    }

    /// Closest point of the active boundary to `p` = (rho, z): (point, normal, signed distance).
    fn closest_2d(&self, p: DVec2) -> (DVec2, DVec2, f64) {
        let n = self.vertices.len();
        let (mut best_d2, mut best_edge, mut best_t, mut best_q) = (f64::INFINITY, 0, 0.0, p);
        for i in (0..n).filter(|&i| self.active[i]) {
            let a = self.vertices[i];
            let d = self.vertices[(i + 1) % n] - a;
            let t = ((p - a).dot(d) / d.length_squared()).clamp(0.0, 1.0);
            let q = a + d * t;
            let d2 = (p - q).length_squared();
            if d2 < best_d2 {
                (best_d2, best_edge, best_t, best_q) = (d2, i, t, q);
            }
        }
        // Inside: behind every edge, except an edge along the axle, which every p (rho >= 0) is on.
        let inside = self.solid
            && (0..n).all(|i| {
                let on_axle = self.vertices[i].x == 0.0 && self.vertices[(i + 1) % n].x == 0.0;
                on_axle || self.normals[i].dot(p - self.vertices[i]) < 0.0
            });
        let sign = if inside { -1.0 } else { 1.0 };
        let diff = p - best_q;
        let len = best_d2.sqrt();
        let edge_normal = self.normals[best_edge];
        let normal = if best_t > 0.0 && best_t < 1.0 {
            // Interior of an edge: its normal exactly (the side for a shell).
            if self.solid || edge_normal.dot(diff) >= 0.0 {
                edge_normal
            } else {
                -edge_normal
            }
        } else if len > 0.0 {
            diff * (sign / len)
        } else {
            // The centre sits on a vertex: bisect the normals of the surface edges meeting there.
            let vertex = if best_t <= 0.0 {
                best_edge
            } else {
                (best_edge + 1) % n
            };
            let s = [(vertex + n - 1) % n, vertex]
                .iter()
                .filter(|&&i| self.active[i])
                .map(|&i| self.normals[i])
                .sum::<DVec2>();
            if s.length_squared() > 1e-24 {
                s.normalize()
            } else {
                edge_normal
            }
        };
        (best_q, normal, sign * len)
    }

    /// The closest surface point to `centre` (3-D, local frame) if within `reach`, feature 0.
    pub(crate) fn query(&self, centre: DVec3, reach: f64, out: &mut Vec<SurfacePoint>) {
        let rho = centre.x.hypot(centre.y);
        let (ex, ey) = if rho > 0.0 {
            (centre.x / rho, centre.y / rho)
        } else {
            (1.0, 0.0)
        };
        let (q, n, distance) = self.closest_2d(DVec2::new(rho, centre.z));
        if distance < reach {
            out.push(SurfacePoint {
                point: DVec3::new(ex * q.x, ey * q.x, q.y),
                normal: DVec3::new(ex * n.x, ey * n.x, n.y),
                distance,
                feature: 0,
            });
        }
    }

    /// The area of the active surface inside a sphere of `radius` at `centre` (local frame),
    /// each face's part projected on the plane normal to `normal` (the contact normal), or `None`
    /// when a single face is cut and its whole circle lies on it (then the area is the tangent
    /// plane's pi a^2 exactly).
    ///
    /// Model: in the centre's meridian plane each active edge is a face, taken as straight along
    /// the circumference (its tangent plane or cone flattened), so that a face at signed distance
    /// h from the centre is cut in a circle of radius a = sqrt(r^2 - h^2) and the face keeps the
    /// band of that circle between its two ends, at u_0 and u_1 from the circle's centre along the
    /// edge (an end on the axle is no end: the face goes on across it). The band's area is
    /// S(u_1) - S(u_0) with S(u) = a^2 (asin(u/a) + pi/2) + u sqrt(a^2 - u^2). The area that
    /// adhesion pulls along the normal n is the sum of each face's part times n_face . n: a face
    /// under the sphere counts fully, a face that the sphere only wraps around counts little. The
    /// straightening errs by O(a / rho) (the circle's radius against the radius of the rim).
    pub(crate) fn cut_area(&self, centre: DVec3, radius: f64, normal: DVec3) -> Option<f64> {
        let rho = centre.x.hypot(centre.y);
        let (ex, ey) = if rho > 0.0 {
            (centre.x / rho, centre.y / rho)
        } else {
            (1.0, 0.0)
        };
        let p = DVec2::new(rho, centre.z);
        let n = DVec2::new(ex * normal.x + ey * normal.y, normal.z);
        let r2 = radius * radius;
        let nv = self.vertices.len();
        let band = |a: f64, u: f64| {
            let u = u.clamp(-a, a);
            a * a * ((u / a).asin() + std::f64::consts::FRAC_PI_2) + u * (a * a - u * u).sqrt()
        };
        let (mut cut, mut whole, mut area) = (0usize, false, 0.0f64);
        for i in (0..nv).filter(|&i| self.active[i]) {
            let (va, vb) = (self.vertices[i], self.vertices[(i + 1) % nv]);
            let h = (p - va).dot(self.normals[i]);
            if h * h >= r2 {
                continue;
            }
            let a = (r2 - h * h).sqrt();
            let len = (vb - va).length();
            let t = (vb - va) / len;
            let up = (p - va).dot(t);
            let u0 = if va.x == 0.0 { f64::NEG_INFINITY } else { -up };
            let u1 = if vb.x == 0.0 { f64::INFINITY } else { len - up };
            if u1 <= -a || u0 >= a {
                continue;
            }
            cut += 1;
            whole = u0 <= -a && u1 >= a;
            area += (band(a, u1) - band(a, u0)) * self.normals[i].dot(n);
        }
        if cut == 1 && whole {
            None
        } else {
            Some(area.max(0.0))
        }
    }

    /// Largest radius and the z range: (rho_max, z_min, z_max).
    pub(crate) fn extent(&self) -> (f64, f64, f64) {
        self.vertices
            .iter()
            .fold((0.0, f64::INFINITY, f64::NEG_INFINITY), |(r, lo, hi), v| {
                (f64::max(r, v.x), lo.min(v.y), hi.max(v.y))
            })
    }

    /// The active surface as a triangle mesh with `segments` divisions of the full turn, triangles
    /// wound so that their normals point out of the solid (for a shell, towards +rho).
    pub(crate) fn tessellate(&self, segments: usize) -> TriMesh {
        let segments = segments.max(3);
        let n = self.vertices.len();
        let mut vertices = Vec::new();
        // First vertex index of each profile vertex's ring (one vertex on the axle).
        let mut ring = vec![u32::MAX; n];
        let ring_of = |i: usize, ring: &mut Vec<u32>, vertices: &mut Vec<DVec3>| -> u32 {
            if ring[i] == u32::MAX {
                ring[i] = vertices.len() as u32;
                let v = self.vertices[i];
                if v.x == 0.0 {
                    vertices.push(DVec3::new(0.0, 0.0, v.y));
                } else {
                    for k in 0..segments {
                        let phi = std::f64::consts::TAU * k as f64 / segments as f64;
                        vertices.push(DVec3::new(v.x * phi.cos(), v.x * phi.sin(), v.y));
                    }
                }
            }
            ring[i]
        };
        let mut triangles: Vec<[u32; 3]> = Vec::new();
        let mut expected: Vec<DVec2> = Vec::new();
        for i in (0..n).filter(|&i| self.active[i]) {
            let j = (i + 1) % n;
            let (ra, rb) = (
                ring_of(i, &mut ring, &mut vertices),
                ring_of(j, &mut ring, &mut vertices),
            );
            let at = |r: u32, on_axle: bool, k: usize| {
                if on_axle {
                    r
                } else {
                    r + (k % segments) as u32
                }
            };
            let (axle_a, axle_b) = (self.vertices[i].x == 0.0, self.vertices[j].x == 0.0);
            for k in 0..segments {
                let (a0, a1) = (at(ra, axle_a, k), at(ra, axle_a, k + 1));
                let (b0, b1) = (at(rb, axle_b, k), at(rb, axle_b, k + 1));
                if !axle_a {
                    triangles.push([a0, a1, b1]);
                    expected.push(self.normals[i]);
                }
                if !axle_b {
                    triangles.push([a0, b1, b0]);
                    expected.push(self.normals[i]);
                }
            }
        }
        // Wind each triangle so that its normal agrees with the revolved edge normal.
        for (t, n2) in triangles.iter_mut().zip(&expected) {
            let [a, b, c] = t.map(|v| vertices[v as usize]);
            let centroid = (a + b + c) / 3.0;
            let rho = centroid.x.hypot(centroid.y);
            let outward = DVec3::new(n2.x * centroid.x / rho, n2.x * centroid.y / rho, n2.y);
            if (b - a).cross(c - a).dot(outward) < 0.0 {
                t.swap(1, 2);
            }
        }
        TriMesh::new(vertices, triangles)
            .expect("a revolved profile tessellates into valid triangles")
    }
}
