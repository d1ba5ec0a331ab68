//! The contacts' history: candidate sphere-sphere pairs (the half Verlet list) and sphere-body
//! candidates, each with the history of its contact (U_0, U_t; zero while open).
//!
//! The list's structure is part of the state because it carries the history and fixes the order in
//! which forces are summed (see [`crate::state`]); how it is built is in
//! `pipeline`'s neighbour grid.
//!
//! **Dormant contacts.** A contact between two frozen particles, or between a frozen particle and
//! a fixed body, can neither change nor move anything: such a pair is neither searched nor
//! computed. Its history waits, keyed by the particles' identities (and the body and feature),
//! in the dormant maps, and returns to the lists at the first rebuild after one side wakes (or
//! the body starts to move). The maps are ordered, so the state and its checkpoint are
//! deterministic.
use crate::contact::History;
use crate::error::{DemError, DemResult};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Bits of a Verlet-list entry that hold the partner index.
pub(crate) const PAIR_INDEX: u32 = 0x7fff_ffff;
/// Flag bit of a Verlet-list entry: the pair carries a (possibly) non-zero history. It lets the
/// force loop skip reading the history of open pairs.
pub(crate) const PAIR_ACTIVE: u32 = 0x8000_0000;

/// The half Verlet list with its contact history and the block layout of the force loop.
///
/// Row i holds the partners j > i with |x_i - x_j| < r_i + r_j + skin at the build, in increasing
/// j; every j - i is below the block size B (the particles are sorted by cell).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub(crate) struct VerletList {
    /// CSR row starts, length n + 1.
    pub offsets: Vec<u32>,
    /// Partner j of each candidate pair (j > row) in the low 31 bits; the top bit is
    /// [`PAIR_ACTIVE`].
    pub j: Vec<u32>,
    /// History of each candidate pair (zero when open).
    pub hist: Vec<History>,
    /// Block size B of the coloured force loop.
    pub block: usize,
    /// Bound on the largest particle displacement since the build [m].
    pub disp: f64,
    /// Bound on the largest body-surface displacement since the build [m].
    pub body_disp: f64,
    /// Skin of the build [m].
    pub skin: f64,
}

impl VerletList {
    pub fn n_blocks(&self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            n.div_ceil(self.block)
        }
    }
}

/// A sphere-body candidate (particle, body, feature) with its contact history; the list is sorted
/// by (particle index, body, query order). 48 bytes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[repr(C)]
pub(crate) struct BodyContact {
    pub hist: History,
    pub particle: u32,
    pub body: u32,
    pub feature: u32,
}

/// Every candidate contact of the world with its history.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct Contacts {
    /// sphere-sphere candidates
    pub pairs: VerletList,
    /// sphere-body candidates
    pub bodies: Vec<BodyContact>,
    /// the lists are out of date (particles or bodies were added, moved, frozen or woken by hand):
    /// rebuild before the next step
    pub stale: bool,
    /// history of the closed contacts between two frozen particles, by (smaller id, larger id),
    /// oriented with the smaller id as the first particle (U_t its displacement)
    pub dormant_pairs: BTreeMap<(u32, u32), History>,
    /// history of the closed contacts between a frozen particle and a fixed body, by
    /// (particle id, body, feature)
    pub dormant_bodies: BTreeMap<(u32, u32, u32), History>,
    /// ids of the particles woken since the last rebuild (their dormant contacts return then)
    pub woken: Vec<u32>,
    /// bodies set moving since the last rebuild (their dormant contacts return then)
    pub released: Vec<u32>,
}

impl Default for Contacts {
    fn default() -> Self {
        Contacts {
            pairs: VerletList::default(),
            bodies: Vec::new(),
            stale: true,
            dormant_pairs: BTreeMap::new(),
            dormant_bodies: BTreeMap::new(),
            woken: Vec::new(),
            released: Vec::new(),
        }
    }
}

impl Contacts {
    /// Check the lists against `n` particles with ids below `next_id` and `n_bodies` bodies (a
    /// checkpoint's sanity check).
    pub fn validate(&self, n: usize, next_id: u32, n_bodies: usize) -> DemResult<()> {
        let bad = |s: &str| Err(DemError::BadCheckpoint(s.into()));
        let nl = &self.pairs;
        if !nl.offsets.is_empty() {
            if nl.offsets.len() != n + 1
                || nl.offsets[0] != 0
                || nl.offsets[n] as usize != nl.j.len()
                || nl.hist.len() != nl.j.len()
                || nl.offsets.windows(2).any(|w| w[1] < w[0])
                || nl.block == 0
            {
                return bad("inconsistent neighbour list");
            }
            for i in 0..n {
                if nl.j[nl.offsets[i] as usize..nl.offsets[i + 1] as usize]
                    .iter()
                    .map(|&x| (x & PAIR_INDEX) as usize)
                    .any(|x| x <= i || x >= n || x - i >= nl.block)
                {
                    return bad("inconsistent neighbour list");
                }
            }
        } else if n > 0 && !self.stale {
            return bad("missing neighbour list");
        }
        if self
            .bodies
            .iter()
            .any(|c| c.particle as usize >= n || c.body as usize >= n_bodies)
            || self
                .bodies
                .windows(2)
                .any(|w| w[1].particle < w[0].particle)
        {
            return bad("inconsistent body contacts");
        }
        if self
            .dormant_pairs
            .keys()
            .any(|&(a, b)| a >= b || b >= next_id)
            || self
                .dormant_bodies
                .keys()
                .any(|&(a, b, _)| a >= next_id || b as usize >= n_bodies)
            || self.woken.iter().any(|&a| a >= next_id)
            || self.released.iter().any(|&b| b as usize >= n_bodies)
        {
            return bad("inconsistent dormant contacts");
        }
        Ok(())
    }
}
