//! Tiling: a periodic state copied `nx` x `ny` times side by side into a state `nx` times as long
//! and `ny` times as wide, with every contact's history carried across the seams.
//!
//! A bed compacted as a small periodic tile has no walls: its particles across each periodic face
//! touch as they touch inside, with their plastic overlaps U_0 and tangential springs U_t. Copies
//! placed side by side continue that packing across every seam, but only if the copies also
//! continue its contacts: a copy that started every contact open (as a new particle does) would
//! take the plastically flattened overlaps as elastic ones and spring apart. So each contact of the
//! tile (particle a, particle b at its nearest image) becomes one contact in every copy: a's copy
//! (i, j) with b's copy (i + s_x, j + s_y) modulo the copies, where s is the number of periods by
//! which b's nearest image lies away from b (-round(d / L) along each periodic axis, the minimum
//! image of [`crate::pipeline`]'s `periodic`). The copies' contacts with the bodies take their
//! particle's history on the same body and feature.
//!
//! The histories enter the tiled state keyed by particle identity, as dormant contacts of particles
//! that have just woken; the first neighbour rebuild puts them in the lists, exactly as it brings
//! back the contacts of a particle woken after freezing (see [`crate::state::contacts`]).
//!
//! Copy (i, j) holds tile particle k with id `k_id + (i ny + j) next_id` at the tile's position
//! shifted by (i L_x, j L_y, 0); everything else about it (radius, material, velocities, frozen
//! flag) is the tile particle's. Bodies, materials, settings and time are kept: a body that must span
//! the tiled domain (a floor plane does already) is the caller's to move or replace.
use super::contacts::{Contacts, PAIR_ACTIVE, PAIR_INDEX};
use super::particles::Particles;
use super::State;
use crate::contact::History;
use crate::error::{DemError, DemResult};
use glam::DVec3;
use std::collections::BTreeMap;

impl State {
    /// The state tiled `nx` x `ny` times (see the module documentation). An axis with more than one
    /// copy must be periodic; the tiled domain is periodic along the same axes.
    pub(crate) fn tiled(&self, nx: u32, ny: u32) -> DemResult<State> {
        if nx == 0 {
            return Err(DemError::invalid("tile.nx", nx, ">= 1"));
        }
        if ny == 0 {
            return Err(DemError::invalid("tile.ny", ny, ">= 1"));
        }
        if nx > 1 && !self.periodic.x {
            return Err(DemError::invalid(
                "tile.nx",
                nx,
                "1 unless the world is periodic along x",
            ));
        }
        if ny > 1 && !self.periodic.y {
            return Err(DemError::invalid(
                "tile.ny",
                ny,
                "1 unless the world is periodic along y",
            ));
        }
        let copies = nx as u64 * ny as u64;
        let n = self.particles.len();
        let id_stride = self.next_id as u64;
        if id_stride * copies > u32::MAX as u64 || n as u64 * copies > PAIR_INDEX as u64 {
            return Err(DemError::invalid(
                "tile",
                format!("{nx} x {ny} copies of {n} particles"),
                format!("at most {} particles and ids in all", PAIR_INDEX),
            ));
        }
        let len = self.domain.max - self.domain.min;
        let period = [len.x, len.y];
        let stride = id_stride as u32;
        let copy_of = |i: u32, j: u32| i * ny + j;
        let offset = |i: u32, j: u32| DVec3::new(i as f64 * len.x, j as f64 * len.y, 0.0);

        // particles, copy by copy
        let src = &self.particles;
        let mut p = Particles::default();
        for i in 0..nx {
            for j in 0..ny {
                let (c, shift) = (copy_of(i, j), offset(i, j));
                p.id.extend(src.id.iter().map(|&id| id + c * stride));
                p.mat.extend_from_slice(&src.mat);
                p.radius.extend_from_slice(&src.radius);
                p.pos.extend(src.pos.iter().map(|&x| x + shift));
                p.vel.extend_from_slice(&src.vel);
                p.omega.extend_from_slice(&src.omega);
                p.force.extend_from_slice(&src.force);
                p.torque.extend_from_slice(&src.torque);
                p.roll.extend_from_slice(&src.roll);
                p.frozen.extend_from_slice(&src.frozen);
            }
        }

        // the tile's pair histories by id, with the partner's image shift in periods
        let pos_by_id: BTreeMap<u32, DVec3> =
            src.id.iter().copied().zip(src.pos.iter().copied()).collect();
        let shift_of = |a: DVec3, b: DVec3| -> [i64; 2] {
            let d = b - a;
            let mut s = [0i64; 2];
            for (k, on) in [self.periodic.x, self.periodic.y].into_iter().enumerate() {
                if on {
                    s[k] = -((d[k] / period[k]).round() as i64);
                }
            }
            s
        };
        let mut pairs: Vec<(u32, u32, History)> = Vec::new();
        let nl = &self.contacts.pairs;
        for a in 0..nl.offsets.len().saturating_sub(1) {
            for k in nl.offsets[a] as usize..nl.offsets[a + 1] as usize {
                let b = (nl.j[k] & PAIR_INDEX) as usize;
                if nl.j[k] & PAIR_ACTIVE != 0 && !nl.hist[k].is_zero() {
                    // (first, second, history with the first as the row)
                    pairs.push((src.id[a], src.id[b], nl.hist[k]));
                }
            }
        }
        pairs.extend(self.contacts.dormant_pairs.iter().map(|(&(a, b), &h)| (a, b, h)));
        let mut dormant_pairs = BTreeMap::new();
        for &(a, b, h) in &pairs {
            let s = shift_of(pos_by_id[&a], pos_by_id[&b]);
            for i in 0..nx {
                for j in 0..ny {
                    let ib = (i as i64 + s[0]).rem_euclid(nx as i64) as u32;
                    let jb = (j as i64 + s[1]).rem_euclid(ny as i64) as u32;
                    let (ca, cb) = (a + copy_of(i, j) * stride, b + copy_of(ib, jb) * stride);
                    // kept with the smaller id as the first particle (contacts module)
                    dormant_pairs.insert((ca.min(cb), ca.max(cb)), h.oriented(ca < cb));
                }
            }
        }

        // body contacts: the same body and feature for every copy
        let mut body_hist: Vec<((u32, u32, u32), History)> = self
            .contacts
            .bodies
            .iter()
            .filter(|e| !e.hist.is_zero())
            .map(|e| ((src.id[e.particle as usize], e.body, e.feature), e.hist))
            .collect();
        body_hist.extend(self.contacts.dormant_bodies.iter().map(|(&k, &h)| (k, h)));
        let mut dormant_bodies = BTreeMap::new();
        for c in 0..nx * ny {
            for &((id, body, feature), h) in &body_hist {
                dormant_bodies.insert((id + c * stride, body, feature), h);
            }
        }

        let mut woken = p.id.clone();
        woken.sort_unstable();
        let mut domain = self.domain;
        domain.max.x = domain.min.x + nx as f64 * len.x;
        domain.max.y = domain.min.y + ny as f64 * len.y;
        Ok(State {
            materials: self.materials.clone(),
            pairs: self.pairs.clone(),
            gravity: self.gravity,
            domain,
            periodic: self.periodic,
            config: self.config,
            dt: self.dt,
            time: self.time,
            step: self.step,
            next_id: stride * nx * ny,
            particles: p,
            bodies: self.bodies.clone(),
            contacts: Contacts {
                dormant_pairs,
                dormant_bodies,
                woken,
                ..Contacts::default()
            },
        })
    }
}
