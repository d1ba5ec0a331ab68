//! Neighbour rebuild: sort the particles by cell, build the candidate pairs and carry their
//! history over, then find the sphere-body candidates and carry theirs.
use super::neighbour_grid::{build_pairs, transfer_history, CellGrid};
use super::{Pipeline, CHUNK};
use crate::contact::History;
use crate::par::{for_each, SyncPtr};
use crate::state::contacts::{BodyContact, VerletList};
use crate::state::{State, DEFAULT_SKIN_FRACTION};
use dem_geometry::Shape;
use glam::DVec3;

/// The Verlet skin [m]: the configured one, or [`DEFAULT_SKIN_FRACTION`] of the smallest radius.
pub(crate) fn effective_skin(s: &State) -> f64 {
    match s.config.skin {
        Some(skin) => skin,
        None => {
            let rmin = s
                .particles
                .radius
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min);
            if rmin.is_finite() {
                DEFAULT_SKIN_FRACTION * rmin
            } else {
                0.0
            }
        }
    }
}

impl Pipeline {
    /// Rebuild the neighbour list: sort by cell, build pairs, carry history, rebuild body
    /// candidates.
    pub(crate) fn rebuild(&mut self, s: &mut State) {
        let n = s.particles.len();
        let skin = effective_skin(s);
        let nb = s.bodies.len();
        let perm: Vec<u32> = if n > 0 {
            let p = &mut s.particles;
            let mut lo = DVec3::splat(f64::INFINITY);
            let mut hi = DVec3::splat(f64::NEG_INFINITY);
            let mut rmax = 0.0f64;
            for k in 0..n {
                lo = lo.min(p.pos[k]);
                hi = hi.max(p.pos[k]);
                rmax = rmax.max(p.radius[k]);
            }
            let mut grid = CellGrid::new(lo, hi, 2.0 * rmax + skin, 2 * n + 64);
            let perm = grid.sort(&p.pos);
            let identity = perm.iter().enumerate().all(|(k, &o)| k as u32 == o);
            if !identity {
                p.permute(&perm);
            }
            p.shrink();
            let pool = self.pool();
            let (offsets, mut jj, block) = build_pairs(pool, &grid, &p.pos, &p.radius, skin);
            let hist = transfer_history(pool, &perm, &s.contacts.pairs, &offsets, &mut jj);
            s.contacts.pairs = VerletList {
                offsets,
                j: jj,
                hist,
                block,
                disp: 0.0,
                body_disp: 0.0,
                skin,
            };
            perm
        } else {
            s.contacts.pairs = VerletList {
                skin,
                ..VerletList::default()
            };
            Vec::new()
        };
        self.rebuild_body_contacts(s, &perm, skin);
        self.scratch.resize(n.div_ceil(CHUNK), nb);
        s.contacts.stale = false;
    }

    /// Sphere-body candidates: every (particle, body, feature) within the skin, sorted by particle
    /// index, body and query order, each with the history it had before the rebuild.
    fn rebuild_body_contacts(&mut self, s: &mut State, perm: &[u32], skin: f64) {
        let old = std::mem::take(&mut s.contacts.bodies);
        let n = s.particles.len();
        let nch = n.div_ceil(CHUNK);
        let aabbs: Vec<_> = s.bodies.iter().map(|b| b.world_aabb()).collect();
        let mut per_chunk: Vec<Vec<BodyContact>> = vec![Vec::new(); nch];
        let pc = SyncPtr::new(&mut per_chunk);
        let (bodies, pos, radius) = (&s.bodies, &s.particles.pos, &s.particles.radius);
        let old = &old;
        for_each(self.pool(), nch, |c| {
            // SAFETY: one vector per chunk.
            let out = unsafe { pc.at(c) };
            let mut pts = Vec::new();
            for a in c * CHUNK..((c + 1) * CHUNK).min(n) {
                let (x, r) = (pos[a], radius[a]);
                let reach = r + skin;
                let pa = perm.get(a).copied().unwrap_or(a as u32);
                let first_old = old.partition_point(|e| e.particle < pa);
                for (bi, body) in bodies.iter().enumerate() {
                    let bb = &aabbs[bi];
                    if (x + reach).cmplt(bb.min).any() || (x - reach).cmpgt(bb.max).any() {
                        continue;
                    }
                    let local = body.orientation.inverse() * (x - body.position);
                    pts.clear();
                    body.shape.query(local, reach, &mut pts);
                    for sp in &pts {
                        let hist = old[first_old..]
                            .iter()
                            .take_while(|e| e.particle == pa)
                            .find(|e| e.body == bi as u32 && e.feature == sp.feature)
                            .map(|e| e.hist)
                            .unwrap_or(History::ZERO);
                        out.push(BodyContact {
                            hist,
                            particle: a as u32,
                            body: bi as u32,
                            feature: sp.feature,
                        });
                    }
                }
            }
        });
        let total: usize = per_chunk.iter().map(|v| v.len()).sum();
        let mut bc = Vec::with_capacity(total);
        for v in per_chunk {
            bc.extend_from_slice(&v);
        }
        s.contacts.bodies = bc;
        self.index_body_contacts(s);
    }
}
