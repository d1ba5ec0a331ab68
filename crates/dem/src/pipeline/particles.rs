//! The per-particle pass, in fixed chunks of [`CHUNK`] particles: sphere-body contacts, then
//! integration (symplectic Euler, see [`crate::world`]) and the checks of the new state.
use super::{BodyKin, ErrKind, CHUNK};
use crate::contact::{cohesion, evaluate, rolling, Geometry, History, PairCoeffs};
use crate::par::SyncPtr;
use crate::state::contacts::BodyContact;
use dem_geometry::{Shape, SurfacePoint};
use glam::DVec3;

/// Geometry of a sphere-body contact from a surface point in the world frame.
#[inline(always)]
pub(crate) fn sphere_body(
    r: f64,
    v: DVec3,
    w: DVec3,
    m: f64,
    kin: &BodyKin,
    sp: &SurfacePoint,
) -> Option<(Geometry, DVec3, f64)> {
    let un = r - sp.distance;
    if un <= 0.0 {
        return None;
    }
    let n = kin.rot * sp.normal;
    let xc = kin.pos + kin.rot * sp.point;
    let vb = kin.vel + kin.omega.cross(xc - kin.pos);
    let vp = v - sp.distance * w.cross(n);
    let a2 = cohesion::sphere_plane_a2(r, sp.distance);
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

/// Inputs and write pointers of the per-particle pass.
pub(crate) struct ChunkCtx<'a> {
    pub mat: &'a [u16],
    pub radius: &'a [f64],
    pub pos: SyncPtr<DVec3>,
    pub vel: SyncPtr<DVec3>,
    pub omega: SyncPtr<DVec3>,
    pub force: SyncPtr<DVec3>,
    pub torque: SyncPtr<DVec3>,
    pub roll: SyncPtr<f64>,
    pub bc: SyncPtr<BodyContact>,
    pub bc_chunk: &'a [u32],
    pub bodies: &'a [crate::state::body::Body],
    pub kin: &'a [BodyKin],
    pub mass_factor: &'a [f64],
    pub coeffs: &'a [PairCoeffs],
    pub nm: usize,
    pub gravity: DVec3,
    pub dmin: DVec3,
    pub dmax: DVec3,
    pub vmax2: f64,
    pub dt: f64,
    pub n: usize,
    pub nb: usize,
    pub out_vmax: SyncPtr<f64>,
    pub out_err: SyncPtr<Option<(usize, ErrKind)>>,
    pub out_body: SyncPtr<DVec3>,
    pub pts: SyncPtr<Vec<SurfacePoint>>,
}

impl ChunkCtx<'_> {
    /// Body contacts, then integration, of the particles of chunk `c`.
    ///
    /// # Safety
    /// Concurrent calls must be for different chunks.
    #[inline(never)]
    pub(crate) unsafe fn chunk(&self, c: usize) {
        let start = c * CHUNK;
        let end = ((c + 1) * CHUNK).min(self.n);
        let dt = self.dt;
        let ob = c * self.nb * 2;
        for k in 0..self.nb * 2 {
            *self.out_body.at(ob + k) = DVec3::ZERO;
        }
        // sphere-body contacts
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
            pts.clear();
            self.bodies[b]
                .shape
                .query(kin.rot_inv * (x - kin.pos), r, pts);
            let (mut fa, mut ta, mut qa) = (DVec3::ZERO, DVec3::ZERO, 0.0);
            let (mut fb, mut tb) = (DVec3::ZERO, DVec3::ZERO);
            for sp in pts.iter() {
                if let Some((g, xc, dist)) = sphere_body(r, v, w, m, kin, sp) {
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
            *self.out_body.at(ob + 2 * b) += fb;
            *self.out_body.at(ob + 2 * b + 1) += tb;
            k = g_end;
        }
        // integration: symplectic Euler
        let mut vmax2 = 0.0f64;
        let mut err = None;
        for i in start..end {
            let r = *self.radius.get_unchecked(i);
            let r2 = r * r;
            // one division: q = 1 / (m r^2), 1/m = q r^2, 1/I = 1 / (0.4 m r^2) = 2.5 q
            let m = *self
                .mass_factor
                .get_unchecked(*self.mat.get_unchecked(i) as usize)
                * r2
                * r;
            let q = 1.0 / (m * r2);
            let (inv_m, inv_i) = (q * r2, 2.5 * q);
            let v = self.vel.at(i);
            *v += dt * (*self.force.at(i) * inv_m + self.gravity);
            let w = self.omega.at(i);
            let w_old = *w;
            let mut w_new = w_old + (dt * inv_i) * *self.torque.at(i);
            let roll = *self.roll.at(i);
            let wn2 = w_old.length_squared();
            if wn2 > 0.0 && roll > 0.0 {
                w_new = rolling::apply_clamped(
                    w_new,
                    w_old * (1.0 / wn2.sqrt()),
                    roll,
                    dt,
                    0.4 * m * r2,
                );
            }
            *w = w_new;
            let x = self.pos.at(i);
            *x += dt * *v;
            let v2 = v.length_squared();
            // one test for NaN or infinity anywhere (they propagate through the sum)
            if !(x.x + x.y + x.z + v2 + w_new.x + w_new.y + w_new.z).is_finite() {
                err = Some((i, ErrKind::NonFinite));
                break;
            }
            if v2 > self.vmax2 {
                err = Some((i, ErrKind::Runaway(v2.sqrt())));
                break;
            }
            if x.cmplt(self.dmin).any() || x.cmpgt(self.dmax).any() {
                err = Some((i, ErrKind::OutOfDomain(*x)));
                break;
            }
            vmax2 = vmax2.max(v2);
        }
        *self.out_vmax.at(c) = vmax2;
        *self.out_err.at(c) = err;
    }
}
