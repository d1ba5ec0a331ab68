//! Sphere-body contacts of one chunk of particles: the shape's surface points near each
//! candidate, the contact law with the candidate's history, the force and torque on the particle
//! and the opposite force and torque on the body (about its reference point).
use super::particles::ChunkCtx;
use super::BodyKin;
use crate::body::BodyShape;
use crate::contact::{cohesion, evaluate, rolling, Geometry, History};
use dem_geometry::{Shape, SurfacePoint};
use glam::DVec3;

/// Geometry of a sphere-body contact from a surface point of `shape` near the sphere's centre
/// `local` (the shape's frame), in the world frame.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn sphere_body(
    r: f64,
    v: DVec3,
    w: DVec3,
    m: f64,
    kin: &BodyKin,
    sp: &SurfacePoint,
    shape: &BodyShape,
    local: DVec3,
) -> Option<(Geometry, DVec3, f64)> {
    let un = r - sp.distance;
    if un <= 0.0 {
        return None;
    }
    let n = kin.rot * sp.normal;
    let xc = kin.pos + kin.rot * sp.point;
    let vb = kin.vel + kin.omega.cross(xc - kin.pos);
    let vp = v - sp.distance * w.cross(n);
    // the tangent plane's circle, or the area that the shape's edge actually cuts
    let a2 = match shape.cut_area(local, r, sp) {
        Some(area) => cohesion::circle_a2(area),
        None => cohesion::sphere_plane_a2(r, sp.distance),
    };
    Some((
        Geometry {
            n,
            un,
            a2,
            r_eq: r,
            m_eq: m,
            v_rel: vp - vb,
        },
        xc,
        sp.distance,
    ))
}

impl ChunkCtx<'_> {
    /// # Safety
    /// Only the task of chunk `c` may run this for `c` (see [`ChunkCtx::chunk`]).
    #[inline(always)]
    pub(crate) unsafe fn body_contacts(&self, c: usize) {
        let dt = self.dt;
        let ob = c * self.nb * 2;
        let rolls = self.rolls.at(c);
        rolls.clear();
        let pts = self.pts.at(c);
        let (s, e) = (self.bc_chunk[c] as usize, self.bc_chunk[c + 1] as usize);
        let mut k = s;
        while k < e {
            let first = *self.bc.at(k);
            let (a, b) = (first.particle as usize, first.body as usize);
            let mut g_end = k + 1;
            while g_end < e
                && self.bc.at(g_end).particle as usize == a
                && self.bc.at(g_end).body as usize == b
            {
                g_end += 1;
            }
            let kin = &self.kin[b];
            let (x, r) = (*self.pos.at(a), self.radius[a]);
            let (v, w) = (*self.vel.at(a), *self.omega.at(a));
            let mat = self.mat[a] as usize;
            let m = self.mass_factor[mat] * r * r * r;
            let coef = &self.coeffs[mat * self.nm + kin.mat as usize];
            let shape = &self.bodies[b].shape;
            let local = kin.rot_inv * (x - kin.pos);
            pts.clear();
            shape.query(local, r, pts);
            let (mut fa, mut ta, mut qa) = (DVec3::ZERO, DVec3::ZERO, 0.0);
            let (mut fb, mut tb) = (DVec3::ZERO, DVec3::ZERO);
            for sp in pts.iter() {
                if let Some((g, xc, dist)) = sphere_body(r, v, w, m, kin, sp, shape, local) {
                    let mut tmp = History::ZERO;
                    let mut slot: Option<usize> = None;
                    for q in k..g_end {
                        if self.bc.at(q).feature == sp.feature {
                            slot = Some(q);
                            break;
                        }
                    }
                    // a feature outside the candidates (should not happen) gets a fresh history
                    let h = match slot {
                        Some(q) => &mut self.bc.at(q).hist,
                        None => &mut tmp,
                    };
                    let out = evaluate(coef, &g, h, dt);
                    fa += out.force;
                    ta -= dist * g.n.cross(out.force);
                    qa += rolling::torque_magnitude(coef.mu_r, out.fn_s, dist.abs());
                    fb -= out.force;
                    tb -= (xc - kin.pos).cross(out.force);
                }
            }
            // candidates not in contact now lose their history
            for q in k..g_end {
                let bcq = self.bc.at(q);
                let touching = pts
                    .iter()
                    .any(|sp| sp.feature == bcq.feature && r - sp.distance > 0.0);
                if !touching {
                    bcq.hist = History::ZERO;
                }
            }
            *self.force.at(a) += fa;
            *self.torque.at(a) += ta;
            *self.roll.at(a) += qa;
            if qa > 0.0 {
                rolls.push((a as u32, b as u32, qa));
            }
            *self.out_body.at(ob + 2 * b) += fb;
            *self.out_body.at(ob + 2 * b + 1) += tb;
            k = g_end;
        }
    }
}
