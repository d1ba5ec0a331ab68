//! Contacts evaluated at the current state without advancing their history (for
//! [`crate::World::contacts`] and the elastic energy): the same contact law and geometry as the
//! step, dormant contacts (between frozen particles, or a frozen particle and a fixed body)
//! included.
use super::body_contacts::sphere_body;
use super::pairs::pair_lane;
use super::periodic::MinImage;
use super::{BodyKin, Pipeline};
use crate::contact::{evaluate, History, PairCoeffs};
use crate::state::contacts::PAIR_INDEX;
use crate::state::State;
use crate::world::{ContactInfo, Partner};
use dem_geometry::Shape;

impl Pipeline {
    /// Visit every closed contact at the current state (history copied, not advanced):
    /// `f(coefficients, contact, r_eq)`.
    pub(crate) fn for_each_contact(
        &self,
        s: &State,
        mut f: impl FnMut(&PairCoeffs, ContactInfo, f64),
    ) {
        let dt = s.dt.unwrap_or(0.0);
        let nm = s.materials.len();
        let p = &s.particles;
        let nl = &s.contacts.pairs;
        let image = MinImage::new(s.periodic, &s.domain);
        if s.contacts.stale || nl.offsets.len() != p.len() + 1 {
            // list not built for the current particles: no contacts are known
            return;
        }
        for i in 0..p.len() {
            let mi = s.mass(i);
            for k in nl.offsets[i] as usize..nl.offsets[i + 1] as usize {
                let j = (nl.j[k] & PAIR_INDEX) as usize;
                let mj = s.mass(j);
                let d = image.image(p.pos[i] - p.pos[j]);
                let rs = p.radius[i] + p.radius[j];
                if d.length_squared() >= rs * rs {
                    continue;
                }
                let c = &self.coeffs[p.mat[i] as usize * nm + p.mat[j] as usize];
                let o = pair_lane(
                    d,
                    p.vel[i] - p.vel[j],
                    p.omega[i],
                    p.omega[j],
                    p.radius[i],
                    p.radius[j],
                    mi,
                    mj,
                    c,
                    nl.hist[k],
                    dt,
                );
                let info = ContactInfo {
                    a: p.id[i],
                    b: Partner::Particle(p.id[j]),
                    point: p.pos[i] - o.da * o.n,
                    normal: o.n,
                    overlap: o.un,
                    force: o.f,
                    fn_s: o.fn_s,
                    u0: o.h.u0,
                    ut: o.h.ut,
                };
                let r_eq = p.radius[i] * p.radius[j] / rs;
                f(c, info, r_eq);
            }
        }
        let bc = &s.contacts.bodies;
        let mut pts = Vec::new();
        let mut k = 0;
        while k < bc.len() {
            let (a, b) = (bc[k].particle as usize, bc[k].body as usize);
            let mut g_end = k + 1;
            while g_end < bc.len()
                && bc[g_end].particle as usize == a
                && bc[g_end].body as usize == b
            {
                g_end += 1;
            }
            let body = &s.bodies[b];
            let kin = BodyKin::of(body, s.time);
            let (x, r) = (p.pos[a], p.radius[a]);
            let local = kin.rot_inv * (x - kin.pos);
            pts.clear();
            body.shape.query(local, r, &mut pts);
            for sp in &pts {
                let m = s.mass(a);
                if let Some((g, xc, _)) =
                    sphere_body(r, p.vel[a], p.omega[a], m, &kin, sp, &body.shape, local)
                {
                    let c = &self.coeffs[p.mat[a] as usize * nm + kin.mat as usize];
                    let mut h = bc[k..g_end]
                        .iter()
                        .find(|e| e.feature == sp.feature)
                        .map(|e| e.hist)
                        .unwrap_or(History::ZERO);
                    let out = evaluate(c, &g, &mut h, dt);
                    let info = ContactInfo {
                        a: p.id[a],
                        b: Partner::Body {
                            index: b,
                            feature: sp.feature,
                        },
                        point: xc,
                        normal: g.n,
                        overlap: g.un,
                        force: out.force,
                        fn_s: out.fn_s,
                        u0: h.u0,
                        ut: h.ut,
                    };
                    f(c, info, g.r_eq);
                }
            }
            k = g_end;
        }
        // dormant contacts (frozen-frozen, frozen-fixed body) with their waiting history
        let c = &s.contacts;
        if c.dormant_pairs.is_empty() && c.dormant_bodies.is_empty() {
            return;
        }
        let mut index_of = vec![u32::MAX; s.next_id as usize];
        for (k, &id) in p.id.iter().enumerate() {
            index_of[id as usize] = k as u32;
        }
        for (&(ia, ib), h) in &c.dormant_pairs {
            let (i, j) = (
                index_of[ia as usize] as usize,
                index_of[ib as usize] as usize,
            );
            let d = image.image(p.pos[i] - p.pos[j]);
            let rs = p.radius[i] + p.radius[j];
            if d.length_squared() >= rs * rs {
                continue;
            }
            let co = &self.coeffs[p.mat[i] as usize * nm + p.mat[j] as usize];
            let o = pair_lane(
                d,
                p.vel[i] - p.vel[j],
                p.omega[i],
                p.omega[j],
                p.radius[i],
                p.radius[j],
                s.mass(i),
                s.mass(j),
                co,
                *h,
                dt,
            );
            let info = ContactInfo {
                a: ia,
                b: Partner::Particle(ib),
                point: p.pos[i] - o.da * o.n,
                normal: o.n,
                overlap: o.un,
                force: o.f,
                fn_s: o.fn_s,
                u0: o.h.u0,
                ut: o.h.ut,
            };
            f(co, info, p.radius[i] * p.radius[j] / rs);
        }
        for (&(ia, b, feature), h0) in &c.dormant_bodies {
            let a = index_of[ia as usize] as usize;
            let body = &s.bodies[b as usize];
            let kin = BodyKin::of(body, s.time);
            let (x, r) = (p.pos[a], p.radius[a]);
            let local = kin.rot_inv * (x - kin.pos);
            pts.clear();
            body.shape.query(local, r, &mut pts);
            for sp in pts.iter().filter(|sp| sp.feature == feature) {
                let m = s.mass(a);
                if let Some((g, xc, _)) =
                    sphere_body(r, p.vel[a], p.omega[a], m, &kin, sp, &body.shape, local)
                {
                    let co = &self.coeffs[p.mat[a] as usize * nm + kin.mat as usize];
                    let mut h = *h0;
                    let out = evaluate(co, &g, &mut h, dt);
                    let info = ContactInfo {
                        a: ia,
                        b: Partner::Body {
                            index: b as usize,
                            feature,
                        },
                        point: xc,
                        normal: g.n,
                        overlap: g.un,
                        force: out.force,
                        fn_s: out.fn_s,
                        u0: h.u0,
                        ut: h.ut,
                    };
                    f(co, info, g.r_eq);
                }
            }
        }
    }
}
