//! The particles: spheres in structure-of-arrays form.
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// Particle arrays (structure of arrays), in the engine's current order (sorted by cell at every
/// neighbour rebuild; [`crate::World::ids`] maps the order to identities).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub(crate) struct Particles {
    pub id: Vec<u32>,
    pub mat: Vec<u16>,
    pub radius: Vec<f64>,
    pub pos: Vec<DVec3>,
    pub vel: Vec<DVec3>,
    pub omega: Vec<DVec3>,
    /// contact force sum of the last step
    pub force: Vec<DVec3>,
    /// contact torque sum of the last step (tangential forces only)
    pub torque: Vec<DVec3>,
    /// sum of rolling-torque magnitudes of the last step, mu_r F_n^s r_con
    pub roll: Vec<f64>,
    /// frozen: not integrated (at rest), its contacts with other frozen particles and with fixed
    /// bodies kept dormant (see [`crate::state::contacts`])
    pub frozen: Vec<bool>,
}

impl Particles {
    pub fn len(&self) -> usize {
        self.id.len()
    }

    /// Whether every array has the length of `id`.
    pub fn consistent(&self) -> bool {
        let n = self.len();
        [
            self.mat.len(),
            self.radius.len(),
            self.pos.len(),
            self.vel.len(),
            self.omega.len(),
            self.force.len(),
            self.torque.len(),
            self.roll.len(),
            self.frozen.len(),
        ]
        .iter()
        .all(|&m| m == n)
    }

    /// Reorder: entry `k` becomes old entry `perm[k]`.
    pub fn permute(&mut self, perm: &[u32]) {
        fn p<T: Copy>(v: &mut Vec<T>, perm: &[u32]) {
            let out: Vec<T> = perm.iter().map(|&o| v[o as usize]).collect();
            *v = out;
        }
        p(&mut self.id, perm);
        p(&mut self.mat, perm);
        p(&mut self.radius, perm);
        p(&mut self.pos, perm);
        p(&mut self.vel, perm);
        p(&mut self.omega, perm);
        p(&mut self.force, perm);
        p(&mut self.torque, perm);
        p(&mut self.roll, perm);
        p(&mut self.frozen, perm);
    }

    pub fn shrink(&mut self) {
        self.id.shrink_to_fit();
        self.mat.shrink_to_fit();
        self.radius.shrink_to_fit();
        self.pos.shrink_to_fit();
        self.vel.shrink_to_fit();
        self.omega.shrink_to_fit();
        self.force.shrink_to_fit();
        self.torque.shrink_to_fit();
        self.roll.shrink_to_fit();
        self.frozen.shrink_to_fit();
    }

    /// Bytes held (capacities).
    pub fn bytes(&self) -> usize {
        cap(&self.id)
            + cap(&self.mat)
            + cap(&self.radius)
            + cap(&self.pos)
            + cap(&self.vel)
            + cap(&self.omega)
            + cap(&self.force)
            + cap(&self.torque)
            + cap(&self.roll)
            + cap(&self.frozen)
    }

    /// Whether any particle is frozen.
    pub fn any_frozen(&self) -> bool {
        self.frozen.iter().any(|&f| f)
    }
}

/// Bytes held by a vector's capacity.
pub(crate) fn cap<T>(v: &Vec<T>) -> usize {
    v.capacity() * std::mem::size_of::<T>()
}
