//! Neighbour rebuild: sort the particles by cell, build the candidate pairs and carry their
//! history over, then find the sphere-body candidates and carry theirs.
use super::neighbour_grid::{build_pairs, transfer_history, CellGrid, Waking};
use super::periodic::MinImage;
use super::{Pipeline, CHUNK};
use crate::contact::History;
use crate::error::{DemError, DemResult};
use crate::par::{for_each, SyncPtr};
use crate::state::contacts::{BodyContact, VerletList, PAIR_ACTIVE, PAIR_INDEX};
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
    /// candidates; with frozen particles, move the history of contacts that became dormant into
    /// the dormant maps and bring back that of contacts that woke.
    pub(crate) fn rebuild(&mut self, s: &mut State) -> DemResult<()> {
        let n = s.particles.len();
        let image = MinImage::new(s.periodic, &s.domain);
        let skin = effective_skin(s);
        let nb = s.bodies.len();
        let any_frozen = s.particles.any_frozen();
        self.any_frozen = any_frozen;
        let c = &s.contacts;
        let dormancy = any_frozen
            || !c.dormant_pairs.is_empty()
            || !c.dormant_bodies.is_empty()
            || !c.woken.is_empty();
        // ids in the order of the old lists, and by id: frozen now, woken since the last rebuild
        let (old_ids, frozen_by_id, woken_by_id) = if dormancy {
            let p = &s.particles;
            let mut frozen = vec![false; s.next_id as usize];
            for k in 0..n {
                frozen[p.id[k] as usize] = p.frozen[k];
            }
            let mut woken = vec![false; s.next_id as usize];
            for &id in &c.woken {
                woken[id as usize] = true;
            }
            (p.id.clone(), frozen, woken)
        } else {
            (Vec::new(), Vec::new(), Vec::new())
        };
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
            // along a periodic axis the grid spans the period
            let axes = image.axes();
            for a in 0..3 {
                if axes[a] {
                    lo[a] = s.domain.min[a];
                    hi[a] = s.domain.max[a];
                }
            }
            let h = 2.0 * rmax + skin;
            let mut grid = CellGrid::with_periodic(lo, hi, h, 2 * n + 64, axes);
            for (a, name) in [(0, "x"), (1, "y")] {
                if axes[a] && grid.cells()[a] < 3 {
                    return Err(DemError::invalid(
                        format!("domain length along periodic {name}"),
                        hi[a] - lo[a],
                        format!(">= 3 (2 r_max + skin) = {:e} m", 3.0 * h),
                    ));
                }
            }
            let perm = grid.sort(&p.pos);
            let identity = perm.iter().enumerate().all(|(k, &o)| k as u32 == o);
            if !identity {
                p.permute(&perm);
            }
            p.shrink();
            let pool = self.pool();
            let frozen = any_frozen.then_some(&p.frozen[..]);
            let (offsets, mut jj, block) =
                build_pairs(pool, &grid, &p.pos, &p.radius, skin, frozen, &image);
            let waking = Waking {
                dormant: &s.contacts.dormant_pairs,
                ids: &p.id,
                woken: &woken_by_id,
            };
            let waking = (!s.contacts.woken.is_empty() && !s.contacts.dormant_pairs.is_empty())
                .then_some(&waking);
            let hist = transfer_history(pool, &perm, &s.contacts.pairs, &offsets, &mut jj, waking);
            let old = std::mem::replace(
                &mut s.contacts.pairs,
                VerletList {
                    offsets,
                    j: jj,
                    hist,
                    block,
                    disp: 0.0,
                    body_disp: 0.0,
                    skin,
                },
            );
            if dormancy {
                let dormant = &mut s.contacts.dormant_pairs;
                // pairs with a woken particle are back in the list (a closed contact stays a
                // candidate: its particles have not moved); the others stay asleep
                if !s.contacts.woken.is_empty() {
                    dormant
                        .retain(|&(a, b), _| frozen_by_id[a as usize] && frozen_by_id[b as usize]);
                }
                // contacts of the old list whose particles are both frozen now fall asleep
                let n_old = old.offsets.len().saturating_sub(1);
                for i in 0..n_old {
                    let ii = old_ids[i];
                    if !frozen_by_id[ii as usize] {
                        continue;
                    }
                    for k in old.offsets[i] as usize..old.offsets[i + 1] as usize {
                        let jd = old_ids[(old.j[k] & PAIR_INDEX) as usize];
                        if old.j[k] & PAIR_ACTIVE != 0
                            && frozen_by_id[jd as usize]
                            && !old.hist[k].is_zero()
                        {
                            // kept with the smaller id as the first particle
                            dormant.insert((ii.min(jd), ii.max(jd)), old.hist[k].oriented(ii < jd));
                        }
                    }
                }
            }
            perm
        } else {
            s.contacts.pairs = VerletList {
                skin,
                ..VerletList::default()
            };
            Vec::new()
        };
        let dorm = dormancy.then_some((&old_ids[..], &frozen_by_id[..], &woken_by_id[..]));
        self.rebuild_body_contacts(s, &perm, skin, dorm);
        s.contacts.woken.clear();
        s.contacts.released.clear();
        self.scratch.resize(n.div_ceil(CHUNK), nb);
        s.contacts.stale = false;
        self.mark_idle(s);
        Ok(())
    }

    /// Sphere-body candidates: every (particle, body, feature) within the skin, sorted by particle
    /// index, body and query order, each with the history it had before the rebuild. A frozen
    /// particle has no candidates on fixed bodies: those contacts are dormant. `dorm`: the old
    /// order's ids and, by id, frozen now and woken since the last rebuild (when anything is or
    /// was frozen).
    fn rebuild_body_contacts(
        &mut self,
        s: &mut State,
        perm: &[u32],
        skin: f64,
        dorm: Option<(&[u32], &[bool], &[bool])>,
    ) {
        let old = std::mem::take(&mut s.contacts.bodies);
        let n = s.particles.len();
        let nch = n.div_ceil(CHUNK);
        let aabbs: Vec<_> = s.bodies.iter().map(|b| b.world_aabb()).collect();
        let fixed: Vec<bool> = s.bodies.iter().map(|b| b.motion.is_fixed()).collect();
        let mut released = vec![false; s.bodies.len()];
        for &b in &s.contacts.released {
            released[b as usize] = true;
        }
        let mut per_chunk: Vec<Vec<BodyContact>> = vec![Vec::new(); nch];
        let pc = SyncPtr::new(&mut per_chunk);
        let (bodies, pos, radius) = (&s.bodies, &s.particles.pos, &s.particles.radius);
        let (ids, frozen) = (&s.particles.id, &s.particles.frozen);
        let dormant = &s.contacts.dormant_bodies;
        let woken = dorm.map(|d| d.2);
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
                // may a dormant contact of this particle wake now?
                let wakes = !dormant.is_empty() && woken.is_some_and(|w| w[ids[a] as usize]);
                for (bi, body) in bodies.iter().enumerate() {
                    if frozen[a] && fixed[bi] {
                        continue;
                    }
                    let bb = &aabbs[bi];
                    if (x + reach).cmplt(bb.min).any() || (x - reach).cmpgt(bb.max).any() {
                        continue;
                    }
                    let local = body.orientation.inverse() * (x - body.position);
                    pts.clear();
                    body.shape.query(local, reach, &mut pts);
                    for sp in &pts {
                        let mut hist = old[first_old..]
                            .iter()
                            .take_while(|e| e.particle == pa)
                            .find(|e| e.body == bi as u32 && e.feature == sp.feature)
                            .map(|e| e.hist)
                            .unwrap_or(History::ZERO);
                        if hist.is_zero() && (wakes || (released[bi] && !dormant.is_empty())) {
                            if let Some(h) = dormant.get(&(ids[a], bi as u32, sp.feature)) {
                                hist = *h;
                            }
                        }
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
        if let Some((old_ids, frozen_by_id, woken_by_id)) = dorm {
            let dormant = &mut s.contacts.dormant_bodies;
            // contacts of woken particles or released bodies are back in the list
            let _ = woken_by_id;
            dormant.retain(|&(a, b, _), _| frozen_by_id[a as usize] && fixed[b as usize]);
            // contacts of frozen particles with fixed bodies fall asleep
            for e in old.iter() {
                let id = old_ids[e.particle as usize];
                if frozen_by_id[id as usize] && fixed[e.body as usize] && !e.hist.is_zero() {
                    dormant.insert((id, e.body, e.feature), e.hist);
                }
            }
        }
        self.index_body_contacts(s);
    }
}
