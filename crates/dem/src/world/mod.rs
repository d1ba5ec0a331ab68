//! The world: the public API over a [`State`] and the pipeline that steps it.
//!
//! [`World`] owns the state (particles, bodies with their shapes, materials, the pair table and the
//! contacts' history: everything a checkpoint holds, see [`crate::state`]) and the pipeline's
//! workspace (derived tables, buffers, the thread pool: never written; module `pipeline`).
//!
//! **Integrator**: symplectic (semi-implicit) Euler, first order, one force evaluation per step:
//! v_{n+1} = v_n + dt (F_n / m + g), x_{n+1} = x_n + dt v_{n+1};
//! omega_{n+1} = omega_n + dt M_n / I, then the rolling torque (clamped, see
//! [`crate::contact::rolling`]). It is symplectic for the conservative part of the forces, so an
//! elastic system's energy error stays bounded instead of drifting.
//!
//! **Determinism**: results are bitwise the same for any number of threads, and a run continued
//! from a checkpoint is bitwise the same as an uninterrupted one (the checkpoint holds the whole
//! state, the neighbour list included, and every rebuild decision depends on the state only).
#[cfg(test)]
pub(crate) mod tests;

use crate::body::{Body, Motion};
use crate::contact::History;
use crate::error::{DemError, DemResult};
use crate::hash::Fnv64;
use crate::material::{Material, PairTable};
use crate::pipeline::Pipeline;
use crate::state::particles::cap;
use crate::state::{check_vec, State};
use glam::{DQuat, DVec3};

pub use crate::pipeline::PhaseTimes;
pub use crate::state::{Config, Domain, DEFAULT_MAX_SPEED, DEFAULT_SAFETY, DEFAULT_SKIN_FRACTION};

/// The other side of a contact in [`World::contacts`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Partner {
    /// Another particle, by id.
    Particle(u32),
    /// A body, by index, and the shape feature touched.
    Body { index: usize, feature: u32 },
}

/// One closed contact, as returned by [`World::contacts`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactInfo {
    /// Particle id of side a.
    pub a: u32,
    /// Side b.
    pub b: Partner,
    /// Contact point (centre of the intersection circle) [m].
    pub point: DVec3,
    /// Unit normal from b towards a.
    pub normal: DVec3,
    /// Overlap U_n [m].
    pub overlap: f64,
    /// Total contact force on a [N] (on b it is the opposite).
    pub force: DVec3,
    /// Spring normal force F_n^s [N].
    pub fn_s: f64,
    /// Residual overlap U_0 [m] and tangential history U_t [m] after the evaluation.
    pub u0: f64,
    pub ut: DVec3,
}

/// The simulation.
pub struct World {
    pub(crate) state: State,
    pub(crate) pipe: Pipeline,
}

impl std::fmt::Debug for World {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("World")
            .field("particles", &self.state.particles.len())
            .field("bodies", &self.state.bodies.len())
            .field("time", &self.state.time)
            .field("step", &self.state.step)
            .finish()
    }
}

impl World {
    /// A world with `materials`, their `pair_table`, `gravity` [m/s^2] and the `domain` box.
    pub fn new(
        materials: Vec<Material>,
        pair_table: PairTable,
        gravity: DVec3,
        domain: Domain,
    ) -> DemResult<World> {
        Ok(World::from_state(State::new(
            materials, pair_table, gravity, domain,
        )?))
    }

    /// A serial world around `state`.
    pub(crate) fn from_state(state: State) -> World {
        let pipe = Pipeline::new(&state);
        World { state, pipe }
    }

    /// The whole state (what a checkpoint holds).
    pub fn state(&self) -> &State {
        &self.state
    }

    // ----- building the scene -----

    /// Add spheres. `velocities` defaults to zero. Returns their ids (stable identities, assigned
    /// in increasing order). Angular velocities start at zero.
    pub fn add_particles(
        &mut self,
        positions: &[DVec3],
        radii: &[f64],
        materials: &[u16],
        velocities: Option<&[DVec3]>,
    ) -> DemResult<Vec<u32>> {
        let n = positions.len();
        if radii.len() != n || materials.len() != n || velocities.is_some_and(|v| v.len() != n) {
            return Err(DemError::invalid(
                "add_particles lengths",
                format!(
                    "positions {n}, radii {}, materials {}, velocities {:?}",
                    radii.len(),
                    materials.len(),
                    velocities.map(|v| v.len())
                ),
                "equal lengths",
            ));
        }
        if (self.state.next_id as u64) + n as u64 > u32::MAX as u64
            || self.state.particles.len() + n > crate::state::contacts::PAIR_INDEX as usize
        {
            return Err(DemError::invalid(
                "particle count",
                n,
                "ids fit in u32 and at most 2^31 - 1 particles",
            ));
        }
        for k in 0..n {
            let x = positions[k];
            if !x.is_finite() {
                return Err(DemError::invalid(format!("positions[{k}]"), x, "finite"));
            }
            if !(x.cmpge(self.state.domain.min).all() && x.cmple(self.state.domain.max).all()) {
                return Err(DemError::invalid(
                    format!("positions[{k}]"),
                    x,
                    format!("inside the domain {:?}", self.state.domain),
                ));
            }
            if !(radii[k].is_finite() && radii[k] > 0.0) {
                return Err(DemError::invalid(
                    format!("radii[{k}]"),
                    radii[k],
                    "finite > 0",
                ));
            }
            if materials[k] as usize >= self.state.materials.len() {
                return Err(DemError::invalid(
                    format!("materials[{k}]"),
                    materials[k],
                    format!("< {}", self.state.materials.len()),
                ));
            }
            if let Some(v) = velocities {
                check_vec(&format!("velocities[{k}]"), v[k])?;
            }
        }
        let ids: Vec<u32> = (self.state.next_id..self.state.next_id + n as u32).collect();
        self.state.next_id += n as u32;
        let p = &mut self.state.particles;
        p.id.extend_from_slice(&ids);
        p.mat.extend_from_slice(materials);
        p.radius.extend_from_slice(radii);
        p.pos.extend_from_slice(positions);
        match velocities {
            Some(v) => p.vel.extend_from_slice(v),
            None => p.vel.resize(p.vel.len() + n, DVec3::ZERO),
        }
        let m = p.id.len();
        p.omega.resize(m, DVec3::ZERO);
        p.force.resize(m, DVec3::ZERO);
        p.torque.resize(m, DVec3::ZERO);
        p.roll.resize(m, 0.0);
        p.frozen.resize(m, false);
        self.state.contacts.stale = true;
        self.pipe.invalidate();
        Ok(ids)
    }

    /// Add a rigid body; returns its index.
    pub fn add_body(&mut self, body: Body) -> DemResult<usize> {
        body.validate()?;
        if body.material as usize >= self.state.materials.len() {
            return Err(DemError::invalid(
                "body.material",
                body.material,
                format!("< {}", self.state.materials.len()),
            ));
        }
        self.state.bodies.push(body);
        self.state.contacts.stale = true;
        self.pipe.invalidate();
        Ok(self.state.bodies.len() - 1)
    }

    /// Replace a body's motion (e.g. release a compaction plate).
    pub fn set_body_motion(&mut self, index: usize, motion: Motion) -> DemResult<()> {
        let b = self
            .state
            .bodies
            .get_mut(index)
            .ok_or_else(|| DemError::invalid("body index", index, "an added body"))?;
        let old = std::mem::replace(&mut b.motion, motion);
        if let Err(e) = b.validate() {
            b.motion = old;
            return Err(e);
        }
        // a body that starts or stops moving changes which of its contacts with frozen particles
        // are dormant
        let (was, is) = (old.is_fixed(), b.motion.is_fixed());
        if was != is {
            self.state.contacts.stale = true;
            if was {
                self.state.contacts.released.push(index as u32);
            }
        }
        Ok(())
    }

    /// Freeze (`true`) or wake (`false`) every particle, in the engine's current order (see
    /// [`ids`](Self::ids)).
    ///
    /// A frozen particle is not integrated: freezing sets its velocity and spin to zero and it
    /// stays where it is. It still pushes on active particles and on moving bodies with the full
    /// contact law and history; a pair of frozen particles, and a frozen particle against a fixed
    /// body, is neither searched nor computed (its history waits, see
    /// [`crate::state::contacts`]), so such contacts are missing from a frozen particle's
    /// [`contact_forces`](Self::contact_forces) and from fixed bodies' forces. Waking is the
    /// reverse, from rest. Both take effect at the next step (which rebuilds the lists), are part
    /// of the state and its checkpoint, and leave a world with nothing frozen bitwise as it was.
    /// Returns the number of frozen particles.
    pub fn set_frozen(&mut self, frozen: &[bool]) -> DemResult<usize> {
        let p = &mut self.state.particles;
        if frozen.len() != p.len() {
            return Err(DemError::invalid(
                "frozen length",
                frozen.len(),
                format!("{} (one flag per particle)", p.len()),
            ));
        }
        let mut changed = false;
        for (k, &f) in frozen.iter().enumerate() {
            if f == p.frozen[k] {
                continue;
            }
            changed = true;
            p.frozen[k] = f;
            if f {
                p.vel[k] = DVec3::ZERO;
                p.omega[k] = DVec3::ZERO;
            } else {
                self.state.contacts.woken.push(p.id[k]);
            }
        }
        if changed {
            self.state.contacts.stale = true;
        }
        Ok(frozen.iter().filter(|&&f| f).count())
    }

    /// Freeze by region and speed: every particle inside the box [`min`, `max`] is active; outside
    /// it, a particle slower than `speed_below` [m/s] freezes and a faster one stays as it is.
    /// Returns the number of frozen particles (see [`set_frozen`](Self::set_frozen)).
    pub fn freeze_outside(&mut self, min: DVec3, max: DVec3, speed_below: f64) -> DemResult<usize> {
        check_vec("freeze box min", min)?;
        check_vec("freeze box max", max)?;
        if !(speed_below.is_finite() && speed_below >= 0.0) {
            return Err(DemError::invalid("speed_below", speed_below, "finite >= 0"));
        }
        let p = &self.state.particles;
        let v2 = speed_below * speed_below;
        let mask: Vec<bool> = (0..p.len())
            .map(|k| {
                let x = p.pos[k];
                let inside = x.cmpge(min).all() && x.cmple(max).all();
                !inside && (p.frozen[k] || p.vel[k].length_squared() < v2)
            })
            .collect();
        self.set_frozen(&mask)
    }

    /// Frozen flags in the engine's current order (see [`set_frozen`](Self::set_frozen)).
    pub fn frozen(&self) -> &[bool] {
        &self.state.particles.frozen
    }

    /// Number of frozen particles.
    pub fn n_frozen(&self) -> usize {
        self.state.particles.frozen.iter().filter(|&&f| f).count()
    }

    /// Move a body (forces a neighbour rebuild).
    pub fn set_body_pose(
        &mut self,
        index: usize,
        position: DVec3,
        orientation: DQuat,
    ) -> DemResult<()> {
        let b = self
            .state
            .bodies
            .get_mut(index)
            .ok_or_else(|| DemError::invalid("body index", index, "an added body"))?;
        let old = (b.position, b.orientation);
        b.position = position;
        b.orientation = orientation;
        if let Err(e) = b.validate() {
            (b.position, b.orientation) = old;
            return Err(e);
        }
        self.state.contacts.stale = true;
        Ok(())
    }

    /// Make the domain periodic along x and/or y (z never is): a particle leaving through a
    /// periodic face re-enters through the opposite one, and particles interact across the seam
    /// by the minimum image (see `pipeline::periodic`); the period is the domain's length along
    /// the axis, which must hold at least 3 neighbour cells (3 (2 r_max + skin); checked at the
    /// next step). Bodies are not imaged: a body near a seam meets only the particles on its side.
    pub fn set_periodic(&mut self, x: bool, y: bool) {
        let p = crate::state::Periodic { x, y };
        if p != self.state.periodic {
            self.state.periodic = p;
            self.state.contacts.stale = true;
        }
    }

    /// Replace the world by `nx` x `ny` copies of itself side by side along x and y, every
    /// contact's history carried across the seams as inside (see `state::tiling`): a periodic bed
    /// tile becomes a seam-free bed `nx` times as long and `ny` times as wide. Copy (i, j) holds
    /// particle id `id + (i ny + j) n_ids` (n_ids: the ids handed out before). An axis with more
    /// than one copy must be periodic. Bodies are kept as they are.
    /// The lists are rebuilt at once, so that the copies' contacts are known (`contacts`, a
    /// checkpoint) before the first step; on an error the world is left as it was.
    pub fn tile(&mut self, nx: u32, ny: u32) -> DemResult<()> {
        let mut tiled = self.state.tiled(nx, ny)?;
        self.pipe.sync(&tiled);
        if let Err(e) = self.pipe.rebuild(&mut tiled) {
            self.pipe.sync(&self.state);
            return Err(e);
        }
        self.state = tiled;
        self.pipe.sync(&self.state);
        Ok(())
    }

    /// Periodic axes (x, y).
    pub fn periodic(&self) -> (bool, bool) {
        (self.state.periodic.x, self.state.periodic.y)
    }

    /// Set gravity [m/s^2].
    pub fn set_gravity(&mut self, g: DVec3) -> DemResult<()> {
        check_vec("gravity", g)?;
        self.state.gravity = g;
        Ok(())
    }

    /// Set the Verlet skin [m] (`None`: the default fraction of the smallest radius).
    pub fn set_skin(&mut self, skin: Option<f64>) -> DemResult<()> {
        if let Some(s) = skin {
            if !(s.is_finite() && s > 0.0) {
                return Err(DemError::invalid("skin", s, "finite > 0"));
            }
        }
        self.state.config.skin = skin;
        self.state.contacts.stale = true;
        Ok(())
    }

    /// Set the runaway speed limit [m/s].
    pub fn set_max_speed(&mut self, v: f64) -> DemResult<()> {
        if !(v.is_finite() && v > 0.0) {
            return Err(DemError::invalid("max_speed", v, "finite > 0"));
        }
        self.state.config.max_speed = v;
        Ok(())
    }

    /// Set the safety factor f of [`critical_time_step`](Self::critical_time_step) (0 < f <= 1).
    pub fn set_safety(&mut self, f: f64) -> DemResult<()> {
        if !(f.is_finite() && f > 0.0 && f <= 1.0) {
            return Err(DemError::invalid("safety", f, "0 < f <= 1"));
        }
        self.state.config.safety = f;
        Ok(())
    }

    /// Current settings.
    pub fn config(&self) -> Config {
        self.state.config
    }

    /// Number of worker threads (1 = serial). Results are bitwise the same for any number.
    pub fn set_threads(&mut self, n: usize) -> DemResult<()> {
        self.pipe.set_threads(n)
    }

    /// Number of worker threads.
    pub fn threads(&self) -> usize {
        self.pipe.threads()
    }

    /// Time spent per phase of the step (a rough profile).
    pub fn phase_times(&self) -> PhaseTimes {
        self.pipe.times
    }

    /// Reset [`phase_times`](Self::phase_times).
    pub fn reset_phase_times(&mut self) {
        self.pipe.times = PhaseTimes::default();
    }

    // ----- time step -----

    /// The stability limit sqrt(m_eq,min / K_max) [s] over the particles and bodies present.
    ///
    /// K_max is the largest of the unloading stiffness K2 = K1 / e^2 (the stiff branch, eq. 23)
    /// and 3.5 n_k K1 (the tangential spring acting on a sphere's combined translation and rotation,
    /// whose effective mass is 2/7 m), over every material pair present, with the largest radii;
    /// m_eq,min uses the smallest masses. A linear oscillator integrated by symplectic Euler is
    /// stable for dt < 2 sqrt(m/K): the limit keeps a factor 2 from it. Infinite with no
    /// particles. Errors when a material pair in use has no entry in the pair table.
    pub fn stability_limit(&self) -> DemResult<f64> {
        self.pipe.stability_limit(&self.state)
    }

    /// Default time step f sqrt(m_eq,min / K_max) with the safety factor f (default
    /// [`DEFAULT_SAFETY`] = 0.2; note K_max includes K2 = K1 / e^2, the stiff branch).
    pub fn critical_time_step(&self) -> DemResult<f64> {
        Ok(self.state.config.safety * self.stability_limit()?)
    }

    /// Set the time step; refused above [`stability_limit`](Self::stability_limit).
    pub fn set_time_step(&mut self, dt: f64) -> DemResult<()> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(DemError::invalid("dt", dt, "finite > 0"));
        }
        let limit = self.stability_limit()?;
        if dt > limit {
            return Err(DemError::UnstableTimeStep { dt, limit });
        }
        self.state.dt = Some(dt);
        Ok(())
    }

    /// The time step that the next step uses.
    pub fn time_step(&self) -> DemResult<f64> {
        match self.state.dt {
            Some(dt) => Ok(dt),
            None => self.critical_time_step(),
        }
    }

    // ----- stepping -----

    /// Advance `n` steps.
    pub fn step(&mut self, n: u64) -> DemResult<()> {
        self.step_with_progress(n, 0, |_| true).map(|_| ())
    }

    /// Advance up to `n` steps, calling `progress(step_count)` every `every` steps (0: never);
    /// when it returns false the run stops early (e.g. on Ctrl-C). Returns the steps done.
    pub fn step_with_progress(
        &mut self,
        n: u64,
        every: u64,
        mut progress: impl FnMut(u64) -> bool,
    ) -> DemResult<u64> {
        let dt = self.time_step()?;
        let limit = self.stability_limit()?;
        if dt > limit {
            return Err(DemError::UnstableTimeStep { dt, limit });
        }
        // batches of `every` steps, so that the progress callback runs on the caller's thread
        let batch = if every > 0 { every } else { n.max(1) };
        let mut done = 0;
        while done < n {
            let k = batch.min(n - done);
            self.pipe.steps(&mut self.state, dt, k)?;
            done += k;
            if k == batch && every > 0 && !progress(self.state.step) {
                return Ok(done);
            }
        }
        Ok(n)
    }

    // ----- accessors -----

    /// Number of particles.
    pub fn n_particles(&self) -> usize {
        self.state.particles.len()
    }
    /// Simulated time [s].
    pub fn time(&self) -> f64 {
        self.state.time
    }
    /// Steps done.
    pub fn step_count(&self) -> u64 {
        self.state.step
    }
    /// Gravity [m/s^2].
    pub fn gravity(&self) -> DVec3 {
        self.state.gravity
    }
    /// Domain box.
    pub fn domain(&self) -> Domain {
        self.state.domain
    }
    /// Materials.
    pub fn materials(&self) -> &[Material] {
        &self.state.materials
    }
    /// Pair table.
    pub fn pair_table(&self) -> &PairTable {
        &self.state.pairs
    }
    /// Particle ids in the engine's current order (all other per-particle slices use this order,
    /// which changes at neighbour rebuilds).
    pub fn ids(&self) -> &[u32] {
        &self.state.particles.id
    }
    /// Index of each particle in the current order, listed by id: `order_by_id()[k]` is the index
    /// of the k-th smallest id (ids are dense 0..n when no particle was removed).
    pub fn order_by_id(&self) -> Vec<usize> {
        let mut o: Vec<usize> = (0..self.state.particles.len()).collect();
        o.sort_unstable_by_key(|&k| self.state.particles.id[k]);
        o
    }
    /// Radii [m].
    pub fn radii(&self) -> &[f64] {
        &self.state.particles.radius
    }
    /// Material ids.
    pub fn material_ids(&self) -> &[u16] {
        &self.state.particles.mat
    }
    /// Positions [m].
    pub fn positions(&self) -> &[DVec3] {
        &self.state.particles.pos
    }
    /// Velocities [m/s].
    pub fn velocities(&self) -> &[DVec3] {
        &self.state.particles.vel
    }
    /// Angular velocities [rad/s].
    pub fn omegas(&self) -> &[DVec3] {
        &self.state.particles.omega
    }
    /// Sum of the contact forces on each particle in the last step [N] (gravity excluded).
    pub fn contact_forces(&self) -> &[DVec3] {
        &self.state.particles.force
    }
    /// Sum of the contact torques r_con x F_t on each particle in the last step [N m]
    /// (rolling torques excluded: see [`rolling_torques`](Self::rolling_torques)).
    pub fn contact_torques(&self) -> &[DVec3] {
        &self.state.particles.torque
    }
    /// Sum of the rolling-torque magnitudes sum mu_r F_n^s r_con on each particle in the last step
    /// [N m]; the torque acts along -omega_hat, clamped so that it never reverses the spin.
    pub fn rolling_torques(&self) -> &[f64] {
        &self.state.particles.roll
    }
    /// Positions as a flat array x0 y0 z0 x1 ... (same order as [`ids`](Self::ids)).
    pub fn positions_flat(&self) -> &[f64] {
        flat(&self.state.particles.pos)
    }
    /// Velocities as a flat array.
    pub fn velocities_flat(&self) -> &[f64] {
        flat(&self.state.particles.vel)
    }
    /// Angular velocities as a flat array.
    pub fn omegas_flat(&self) -> &[f64] {
        flat(&self.state.particles.omega)
    }
    /// Contact forces as a flat array.
    pub fn contact_forces_flat(&self) -> &[f64] {
        flat(&self.state.particles.force)
    }
    /// Bodies.
    pub fn bodies(&self) -> &[Body] {
        &self.state.bodies
    }
    /// One body.
    pub fn body(&self, index: usize) -> Option<&Body> {
        self.state.bodies.get(index)
    }
    /// Force on a body from the particles in the last step [N].
    pub fn body_force(&self, index: usize) -> Option<DVec3> {
        self.state.bodies.get(index).map(|b| b.force)
    }
    /// Torque on a body about its reference point in the last step [N m].
    pub fn body_torque(&self, index: usize) -> Option<DVec3> {
        self.state.bodies.get(index).map(|b| b.torque)
    }
    /// Spin of a body about its axle [rad/s] (0 without an axle).
    pub fn body_spin(&self, index: usize) -> Option<f64> {
        self.state
            .bodies
            .get(index)
            .map(|b| b.spin(self.state.time))
    }

    // ----- diagnostics -----

    pub(crate) fn mass(&self, k: usize) -> f64 {
        self.state.mass(k)
    }

    /// Kinetic energy, translational plus rotational (I = 2/5 m r^2) [J].
    pub fn kinetic_energy(&self) -> f64 {
        (0..self.state.particles.len())
            .map(|k| {
                let m = self.mass(k);
                let r = self.state.particles.radius[k];
                0.5 * m * self.state.particles.vel[k].length_squared()
                    + 0.5 * 0.4 * m * r * r * self.state.particles.omega[k].length_squared()
            })
            .sum()
    }

    /// Potential energy in gravity, sum -m g.x [J] (zero at the origin).
    pub fn gravitational_energy(&self) -> f64 {
        (0..self.state.particles.len())
            .map(|k| -self.mass(k) * self.state.gravity.dot(self.state.particles.pos[k]))
            .sum()
    }

    /// Elastic energy stored in the contacts' springs at the current state [J]:
    /// sum (F_n^s)^2 / (2 K2) + n_k K1 |U_t|^2 / 2 (see [`crate::contact::stored_energy`]). Exactly
    /// the potential energy when e = 1 and there is no friction.
    pub fn elastic_energy(&self) -> f64 {
        let mut e = 0.0;
        self.pipe.for_each_contact(&self.state, |c, info, req| {
            e += crate::contact::stored_energy(
                c,
                req,
                info.fn_s,
                &History {
                    u0: info.u0,
                    ut: info.ut,
                },
            )
        });
        e
    }

    /// Every closed contact, evaluated at the current state without advancing its history: the
    /// forces are the ones the next step applies.
    pub fn contacts(&self) -> Vec<ContactInfo> {
        let mut out = Vec::new();
        self.pipe
            .for_each_contact(&self.state, |_, info, _| out.push(info));
        out
    }

    /// 64-bit FNV-1a over the bits of ids, positions, velocities and angular velocities in the
    /// current order: equal states give equal hashes.
    pub fn state_hash(&self) -> u64 {
        let mut h = Fnv64::new();
        for k in 0..self.state.particles.len() {
            h.write(&self.state.particles.id[k].to_le_bytes());
            for v in [
                self.state.particles.pos[k],
                self.state.particles.vel[k],
                self.state.particles.omega[k],
            ] {
                h.write_f64(v.x);
                h.write_f64(v.y);
                h.write_f64(v.z);
            }
        }
        h.finish()
    }

    /// Memory held by the engine's arrays (capacities, not lengths) divided by the number of
    /// particles [bytes]: particle arrays, Verlet list with history, body contacts and scratch.
    /// Transient buffers of a neighbour rebuild are not counted.
    pub fn bytes_per_particle(&self) -> f64 {
        let (a, l, o, _) = self.memory_breakdown();
        a + l + o
    }

    /// Breakdown of [`bytes_per_particle`](Self::bytes_per_particle): (particle arrays, pair list,
    /// body contacts and scratch), plus the candidate pairs per particle.
    pub fn memory_breakdown(&self) -> (f64, f64, f64, f64) {
        let n = self.state.particles.len().max(1) as f64;
        let a = self.state.particles.bytes();
        let c = &self.state.contacts;
        let nl = &c.pairs;
        // dormant contacts: entries only (a lower bound of what the ordered maps hold)
        let dormant = c.dormant_pairs.len() * std::mem::size_of::<((u32, u32), History)>()
            + c.dormant_bodies.len() * std::mem::size_of::<((u32, u32, u32), History)>();
        let l = cap(&nl.offsets) + cap(&nl.j) + cap(&nl.hist) + dormant;
        let o = cap(&c.bodies) + self.pipe.bytes();
        (
            a as f64 / n,
            l as f64 / n,
            o as f64 / n,
            nl.j.len() as f64 / n,
        )
    }
}

fn flat(v: &[DVec3]) -> &[f64] {
    // SAFETY: glam's DVec3 is #[repr(C)] { x, y, z: f64 } with size 24 and alignment 8, so a slice
    // of n DVec3 is a valid slice of 3n f64.
    const _: () = assert!(std::mem::size_of::<DVec3>() == 24 && std::mem::align_of::<DVec3>() == 8);
    unsafe { std::slice::from_raw_parts(v.as_ptr() as *const f64, v.len() * 3) }
}
