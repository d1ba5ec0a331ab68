//! The per-particle pass, in fixed chunks of [`super::CHUNK`] particles: sphere-body contacts
//! ([`super::body_contacts`]), then integration and the checks of the new state
//! ([`super::integrate`]). A chunk writes only its own particles, its own body contacts and its
//! own output slots, so chunks run in parallel and their body forces are reduced in chunk order.
use super::{BodyKin, ErrKind};
use crate::contact::PairCoeffs;
use crate::par::SyncPtr;
use crate::state::contacts::BodyContact;
use dem_geometry::SurfacePoint;
use glam::DVec3;

/// Inputs and write pointers of the per-particle pass.
pub(crate) struct ChunkCtx<'a> {
    pub mat: &'a [u16],
    pub frozen: &'a [bool],
    /// whether any particle is frozen (else the integration loop skips the test)
    pub any_frozen: bool,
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
    /// positions wrap back into the period along the periodic axes
    pub image: super::periodic::MinImage,
    pub vmax2: f64,
    pub dt: f64,
    pub n: usize,
    pub nb: usize,
    pub out_vmax: SyncPtr<f64>,
    pub out_err: SyncPtr<Option<(usize, ErrKind)>>,
    pub out_body: SyncPtr<DVec3>,
    pub pts: SyncPtr<Vec<SurfacePoint>>,
    /// per chunk: (particle, body, mu_r F_n^s r_con) of the sphere-body contacts with a rolling
    /// torque, in particle order (their reaction goes to the body after integration)
    pub rolls: SyncPtr<Vec<(u32, u32, f64)>>,
    /// per chunk: idle (every particle frozen, no body contact; see `Pipeline::mark_idle`); empty
    /// when no chunk is idle
    pub idle: &'a [bool],
}

impl ChunkCtx<'_> {
    /// Body contacts, then integration, of the particles of chunk `c`.
    ///
    /// # Safety
    /// Concurrent calls must be for different chunks.
    #[inline(never)]
    pub(crate) unsafe fn chunk(&self, c: usize) {
        let ob = c * self.nb * 2;
        for k in 0..self.nb * 2 {
            *self.out_body.at(ob + k) = DVec3::ZERO;
        }
        if self.idle.get(c).copied().unwrap_or(false) {
            // nothing to integrate and no body contact: the outputs of a chunk at rest
            (*self.rolls.at(c)).clear();
            *self.out_vmax.at(c) = 0.0;
            *self.out_err.at(c) = None;
            return;
        }
        self.body_contacts(c);
        self.integrate(c);
    }
}
