//! The contacts' history: candidate sphere-sphere pairs (the half Verlet list) and sphere-body
//! candidates, each with the history of its contact (U_0, U_t; zero while open).
//!
//! The list's structure is part of the state because it carries the history and fixes the order in
//! which forces are summed (see [`crate::state`]); how it is built is in
//! `pipeline`'s neighbour grid.
use crate::contact::History;
use crate::error::{DemError, DemResult};
use serde::{Deserialize, Serialize};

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
    /// the lists are out of date (particles or bodies were added or moved by hand): rebuild before
    /// the next step
    pub stale: bool,
}

impl Default for Contacts {
    fn default() -> Self {
        Contacts {
            pairs: VerletList::default(),
            bodies: Vec::new(),
            stale: true,
        }
    }
}

impl Contacts {
    /// Check the lists against `n` particles and `n_bodies` bodies (a checkpoint's sanity check).
    pub fn validate(&self, n: usize, n_bodies: usize) -> DemResult<()> {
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
        Ok(())
    }
}
