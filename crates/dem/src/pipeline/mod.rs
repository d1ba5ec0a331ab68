//! The step pipeline and its workspace.
//!
//! [`Pipeline`] holds only workspace: tables derived from the state (pair coefficients, mass
//! factors, the chunk index of the body contacts), per-chunk buffers, the batch kernel chosen for
//! this CPU, the thread pool, a cached stability limit and the phase timers. None of it is written
//! to a checkpoint; all of it is rebuilt from a [`State`]. One step ([`Pipeline::step`]):
//! 1. rebuild the neighbour lists if needed ([`rebuild`]: sort the particles by cell, build the
//!    candidate pairs and carry their history, find the sphere-body candidates);
//! 2. pair forces ([`pairs`]): each candidate pair once, its history beside it, scattering to both
//!    particles in a coloured block order (even blocks in parallel, then odd blocks);
//! 3. per particle, in fixed chunks ([`particles`]): sphere-body contacts ([`body_contacts`]),
//!    then integration and checks ([`integrate`]);
//! 4. body forces reduced over the chunks in chunk order, body motions advanced.
pub(crate) mod body_contacts;
pub(crate) mod inspect;
pub(crate) mod integrate;
pub(crate) mod neighbour_grid;
pub(crate) mod pairs;
pub(crate) mod particles;
pub(crate) mod periodic;
pub(crate) mod rebuild;

use crate::contact::PairCoeffs;
use crate::error::{DemError, DemResult};
use crate::par::{for_each, SyncPtr};
use crate::state::particles::cap;
use crate::state::State;
use dem_geometry::SurfacePoint;
use glam::{DQuat, DVec3};
use pairs::{batch_kernel, Batch, PairCtx};
use particles::ChunkCtx;
use periodic::MinImage;
use rayon::ThreadPool;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// Particles per chunk of the per-particle pass (fixed, so results do not depend on threads).
pub(crate) const CHUNK: usize = 512;

/// Sentinel of the stability-limit cache (a NaN pattern that no computed limit has).
const NO_LIMIT: u64 = u64::MAX;

/// Wall-clock seconds spent in each phase of the step since the world was made (or
/// [`crate::World::reset_phase_times`]): a rough profile.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PhaseTimes {
    /// neighbour rebuilds (sorting, Verlet list, body candidates)
    pub rebuild: f64,
    /// pair forces (the coloured block loop)
    pub pairs: f64,
    /// per-particle pass: sphere-body contacts, integration, checks
    pub particles: f64,
    /// reductions and body motions
    pub bodies: f64,
    /// number of rebuilds
    pub rebuilds: u64,
}

/// What went wrong with a particle in the per-particle pass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum ErrKind {
    NonFinite,
    Runaway(f64),
    OutOfDomain(DVec3),
}

/// Kinematics of a body during one step.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct BodyKin {
    pub pos: DVec3,
    pub rot: DQuat,
    pub rot_inv: DQuat,
    pub vel: DVec3,
    pub omega: DVec3,
    pub mat: u16,
}

impl BodyKin {
    /// A body's kinematics at time `t`.
    pub fn of(b: &crate::state::body::Body, t: f64) -> BodyKin {
        BodyKin {
            pos: b.position,
            rot: b.orientation,
            rot_inv: b.orientation.inverse(),
            vel: b.velocity(),
            omega: b.angular_velocity(t),
            mat: b.material,
        }
    }
}

/// Buffers reused from step to step (sized at rebuilds).
pub(crate) struct Scratch {
    pub chunk_vmax: Vec<f64>,
    pub chunk_err: Vec<Option<(usize, ErrKind)>>,
    /// per chunk and body: force, torque
    pub chunk_body: Vec<DVec3>,
    pub chunk_pts: Vec<Vec<SurfacePoint>>,
    /// per chunk: the rolling couples of its sphere-body contacts
    pub chunk_roll: Vec<Vec<(u32, u32, f64)>>,
    pub kin: Vec<BodyKin>,
    /// the batch kernel of the force loop (chosen for this CPU)
    pub kernel: fn(&mut Batch, f64),
}

impl Default for Scratch {
    fn default() -> Self {
        Scratch {
            chunk_vmax: Vec::new(),
            chunk_err: Vec::new(),
            chunk_body: Vec::new(),
            chunk_pts: Vec::new(),
            chunk_roll: Vec::new(),
            kin: Vec::new(),
            kernel: batch_kernel(),
        }
    }
}

impl Scratch {
    pub fn bytes(&self) -> usize {
        self.chunk_vmax.capacity() * 8
            + self.chunk_err.capacity() * std::mem::size_of::<Option<(usize, ErrKind)>>()
            + self.chunk_body.capacity() * 24
            + self
                .chunk_pts
                .iter()
                .map(|v| v.capacity() * std::mem::size_of::<SurfacePoint>() + 24)
                .sum::<usize>()
            + self
                .chunk_roll
                .iter()
                .map(|v| v.capacity() * 16 + 24)
                .sum::<usize>()
            + self.kin.capacity() * std::mem::size_of::<BodyKin>()
    }
    pub(crate) fn resize(&mut self, nchunks: usize, nbodies: usize) {
        self.chunk_vmax.resize(nchunks, 0.0);
        self.chunk_vmax.shrink_to_fit();
        self.chunk_err.resize(nchunks, None);
        self.chunk_err.shrink_to_fit();
        self.chunk_body.resize(nchunks * nbodies * 2, DVec3::ZERO);
        self.chunk_body.shrink_to_fit();
        self.chunk_pts.resize_with(nchunks, Vec::new);
        self.chunk_pts.truncate(nchunks);
        self.chunk_roll.resize_with(nchunks, Vec::new);
        self.chunk_roll.truncate(nchunks);
        self.kin.resize(nbodies, BodyKin::default());
    }
}

/// The step's workspace (see the module documentation).
pub(crate) struct Pipeline {
    /// dense n_mat x n_mat coefficients (unset pairs hold a placeholder; checked before stepping)
    pub coeffs: Vec<PairCoeffs>,
    /// (4/3) pi rho per material: m = mass_factor r^3
    pub mass_factor: Vec<f64>,
    /// first body contact of each particle chunk (derived from the state's body contacts)
    pub bc_chunk: Vec<u32>,
    pub scratch: Scratch,
    /// whether any particle is frozen (set at every rebuild and sync: freezing forces a rebuild)
    pub any_frozen: bool,
    /// per pair-loop block and per particle chunk: idle until the next rebuild ([`Pipeline::mark_idle`])
    pub idle_blocks: Vec<bool>,
    pub idle_chunks: Vec<bool>,
    /// whether to skip idle blocks and chunks (always, but for the test that compares the bits)
    pub skip_idle: bool,
    /// cached stability limit (f64 bits; NO_LIMIT when not computed)
    limit_cache: AtomicU64,
    threads: usize,
    /// shared so that a batch of steps can enter it once ([`Pipeline::steps`])
    pool: Option<Arc<ThreadPool>>,
    pub times: PhaseTimes,
}

impl Pipeline {
    /// A serial workspace for `state`.
    pub fn new(state: &State) -> Pipeline {
        let mut p = Pipeline {
            coeffs: Vec::new(),
            mass_factor: Vec::new(),
            bc_chunk: Vec::new(),
            scratch: Scratch::default(),
            any_frozen: false,
            idle_blocks: Vec::new(),
            idle_chunks: Vec::new(),
            skip_idle: true,
            limit_cache: AtomicU64::new(NO_LIMIT),
            threads: 1,
            pool: None,
            times: PhaseTimes::default(),
        };
        p.sync(state);
        p
    }

    /// Rebuild every table derived from the state (after it was replaced or its materials changed).
    pub fn sync(&mut self, state: &State) {
        let nm = state.materials.len();
        let placeholder = crate::material::PairParams::default();
        self.coeffs = (0..nm * nm)
            .map(|k| {
                let (a, b) = (k / nm, k % nm);
                let p = state.pairs.get(a as u16, b as u16).unwrap_or(&placeholder);
                PairCoeffs::new(
                    p,
                    state.materials[a].yield_strength,
                    state.materials[b].yield_strength,
                )
            })
            .collect();
        self.mass_factor = state.materials.iter().map(|m| m.mass_factor()).collect();
        self.any_frozen = state.particles.any_frozen();
        // skipping needs the flags of the lists in use: the next rebuild sets them
        self.idle_blocks.clear();
        self.idle_chunks.clear();
        self.index_body_contacts(state);
        self.scratch
            .resize(state.particles.len().div_ceil(CHUNK), state.bodies.len());
        self.invalidate();
    }

    /// Recompute the chunk index of the state's body contacts.
    pub fn index_body_contacts(&mut self, state: &State) {
        let bc = &state.contacts.bodies;
        let nch = state.particles.len().div_ceil(CHUNK);
        self.bc_chunk = (0..=nch)
            .map(|c| bc.partition_point(|e| (e.particle as usize) < c * CHUNK) as u32)
            .collect();
    }

    /// After a rebuild, with frozen particles: mark the pair-loop blocks whose particles no candidate
    /// pair touches (no pair in their rows, none of them a partner of another row) and that hold no
    /// sphere-body candidate and no active particle, and the particle chunks that are all frozen with
    /// no sphere-body candidate. Until the next rebuild nothing can act on them (pairs and body
    /// contacts come only from the lists, and freezing or waking forces a rebuild), so the step skips
    /// them: a mostly frozen world costs what its active part costs, not a pass over every particle.
    /// The accumulators of the idle blocks are zeroed here, once, as the step would have zeroed them.
    /// The bits are those of a step that visits every particle.
    pub(crate) fn mark_idle(&mut self, s: &mut State) {
        self.idle_blocks.clear();
        self.idle_chunks.clear();
        let n = s.particles.len();
        if !self.any_frozen || n == 0 || !self.skip_idle {
            return;
        }
        let nl = &s.contacts.pairs;
        let (bs, p) = (nl.block, &mut s.particles);
        let mut idle = vec![true; n.div_ceil(bs)];
        for i in 0..n {
            if !p.frozen[i] {
                idle[i / bs] = false;
            }
            let (lo, hi) = (nl.offsets[i] as usize, nl.offsets[i + 1] as usize);
            if hi > lo {
                idle[i / bs] = false;
                for &j in &nl.j[lo..hi] {
                    idle[(j & crate::state::contacts::PAIR_INDEX) as usize / bs] = false;
                }
            }
        }
        for e in &s.contacts.bodies {
            idle[e.particle as usize / bs] = false;
        }
        for (b, _) in idle.iter().enumerate().filter(|(_, &q)| q) {
            for k in b * bs..((b + 1) * bs).min(n) {
                p.force[k] = DVec3::ZERO;
                p.torque[k] = DVec3::ZERO;
                p.roll[k] = 0.0;
            }
        }
        let nch = n.div_ceil(CHUNK);
        let chunks = (0..nch)
            .map(|c| {
                self.bc_chunk[c] == self.bc_chunk[c + 1]
                    && p.frozen[c * CHUNK..((c + 1) * CHUNK).min(n)].iter().all(|&f| f)
            })
            .collect();
        self.idle_blocks = idle;
        self.idle_chunks = chunks;
    }

    /// Forget the cached stability limit (particles, bodies or materials changed).
    pub fn invalidate(&self) {
        self.limit_cache.store(NO_LIMIT, Ordering::Relaxed);
    }

    /// Use `n` worker threads (1: serial, no pool).
    pub fn set_threads(&mut self, n: usize) -> DemResult<()> {
        if n == 0 {
            return Err(DemError::invalid("threads", n, ">= 1"));
        }
        self.pool = if n == 1 {
            None
        } else {
            Some(Arc::new(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build()
                    .map_err(|e| {
                        DemError::invalid("threads", n, format!("a pool could be built ({e})"))
                    })?,
            ))
        };
        self.threads = n;
        Ok(())
    }

    pub fn threads(&self) -> usize {
        self.threads
    }

    pub fn pool(&self) -> Option<&ThreadPool> {
        self.pool.as_deref()
    }

    /// `n` steps of length dt, entering the thread pool once for all of them: every parallel loop
    /// inside then runs on the pool's own threads, where entering the pool again costs nothing
    /// (a worker runs the loop in place). Entering it from outside once per loop cost about a
    /// quarter of a real run's wall time in hand-offs between threads.
    pub fn steps(&mut self, s: &mut State, dt: f64, n: u64) -> DemResult<()> {
        let run = |pipe: &mut Pipeline, s: &mut State| -> DemResult<()> {
            for _ in 0..n {
                pipe.step(s, dt)?;
            }
            Ok(())
        };
        match self.pool.clone() {
            None => run(self, s),
            Some(pool) => pool.install(|| run(self, s)),
        }
    }

    /// Bytes held by the workspace's per-particle buffers.
    pub fn bytes(&self) -> usize {
        cap(&self.bc_chunk) + self.scratch.bytes()
    }

    /// The stability limit sqrt(m_eq,min / K_max) [s] (see [`crate::World::stability_limit`]).
    pub fn stability_limit(&self, s: &State) -> DemResult<f64> {
        let cached = self.limit_cache.load(Ordering::Relaxed);
        if cached != NO_LIMIT {
            return Ok(f64::from_bits(cached));
        }
        let nm = s.materials.len();
        let mut rmax = vec![0.0f64; nm];
        let mut mmin = vec![f64::INFINITY; nm];
        let mut present = vec![false; nm];
        for k in 0..s.particles.len() {
            let (m, r) = (s.particles.mat[k] as usize, s.particles.radius[k]);
            present[m] = true;
            rmax[m] = rmax[m].max(r);
            mmin[m] = mmin[m].min(self.mass_factor[m] * r * r * r);
        }
        let mut limit = f64::INFINITY;
        let kmax = |a: usize, b: usize, req: f64| -> DemResult<f64> {
            let p = s.pairs.get(a as u16, b as u16).ok_or_else(|| {
                DemError::invalid(
                    "pair_table",
                    format!("({a}, {b})"),
                    "an entry for every material pair in use",
                )
            })?;
            let c = PairCoeffs::new(
                p,
                s.materials[a].yield_strength,
                s.materials[b].yield_strength,
            );
            let k1 = c.k1_per_req * req;
            Ok((k1 * c.k2_over_k1).max(3.5 * c.n_k * k1))
        };
        for a in 0..nm {
            if !present[a] {
                continue;
            }
            for b in a..nm {
                if present[b] {
                    let req = rmax[a] * rmax[b] / (rmax[a] + rmax[b]);
                    let meq = mmin[a] * mmin[b] / (mmin[a] + mmin[b]);
                    limit = limit.min((meq / kmax(a, b, req)?).sqrt());
                }
            }
            for body in &s.bodies {
                let b = body.material as usize;
                limit = limit.min((mmin[a] / kmax(a, b, rmax[a])?).sqrt());
            }
        }
        self.limit_cache.store(limit.to_bits(), Ordering::Relaxed);
        Ok(limit)
    }

    /// Whether the lists must be rebuilt before the next step: on request, or when the bound on
    /// the particles' displacement passes half the skin, or that plus the bodies' surface
    /// displacement passes the skin.
    fn needs_rebuild(s: &State) -> bool {
        let nl = &s.contacts.pairs;
        let skin = nl.skin;
        s.contacts.stale || nl.disp > 0.5 * skin || nl.disp + nl.body_disp > skin
    }

    /// One step of length dt.
    pub fn step(&mut self, s: &mut State, dt: f64) -> DemResult<()> {
        let t0 = std::time::Instant::now();
        if Self::needs_rebuild(s) {
            self.rebuild(s)?;
            self.times.rebuilds += 1;
        }
        let t1 = std::time::Instant::now();
        let n = s.particles.len();
        let step_no = s.step + 1;
        let nm = s.materials.len();
        let image = MinImage::new(s.periodic, &s.domain);
        // 1. pair forces, coloured blocks
        if n > 0 {
            let nl = &mut s.contacts.pairs;
            let p = &mut s.particles;
            let nblocks = nl.n_blocks(n);
            let ctx = PairCtx {
                pos: &p.pos,
                vel: &p.vel,
                omega: &p.omega,
                radius: &p.radius,
                mat: &p.mat,
                mass_factor: &self.mass_factor,
                coeffs: &self.coeffs,
                nm,
                offsets: &nl.offsets,
                jj: SyncPtr::new(&mut nl.j),
                hist: SyncPtr::new(&mut nl.hist),
                force: SyncPtr::new(&mut p.force),
                torque: SyncPtr::new(&mut p.torque),
                roll: SyncPtr::new(&mut p.roll),
                block: nl.block,
                n,
                dt,
                run: self.scratch.kernel,
                image,
                idle: &self.idle_blocks,
            };
            for colour in 0..2 {
                let count = (nblocks + 1 - colour) / 2;
                // SAFETY: all blocks of one call have the same parity (see PairCtx::block).
                for_each(self.pool(), count, |k| unsafe {
                    if image.any() {
                        ctx.block::<true>(2 * k + colour, colour == 0)
                    } else {
                        ctx.block::<false>(2 * k + colour, colour == 0)
                    }
                });
            }
        }
        let t2 = std::time::Instant::now();
        // 2. per-particle pass
        for (k, b) in s.bodies.iter().enumerate() {
            self.scratch.kin[k] = BodyKin::of(b, s.time);
        }
        let nch = n.div_ceil(CHUNK);
        let nb = s.bodies.len();
        {
            let p = &mut s.particles;
            let cfg = &s.config;
            let ctx = ChunkCtx {
                mat: &p.mat,
                frozen: &p.frozen,
                any_frozen: self.any_frozen,
                radius: &p.radius,
                pos: SyncPtr::new(&mut p.pos),
                vel: SyncPtr::new(&mut p.vel),
                omega: SyncPtr::new(&mut p.omega),
                force: SyncPtr::new(&mut p.force),
                torque: SyncPtr::new(&mut p.torque),
                roll: SyncPtr::new(&mut p.roll),
                bc: SyncPtr::new(&mut s.contacts.bodies),
                bc_chunk: &self.bc_chunk,
                bodies: &s.bodies,
                kin: &self.scratch.kin,
                mass_factor: &self.mass_factor,
                coeffs: &self.coeffs,
                nm,
                gravity: s.gravity,
                // a periodic axis has no faces to leave through: positions wrap instead
                dmin: DVec3::select(
                    glam::BVec3::from(image.axes()),
                    DVec3::NEG_INFINITY,
                    s.domain.min,
                ),
                dmax: DVec3::select(
                    glam::BVec3::from(image.axes()),
                    DVec3::INFINITY,
                    s.domain.max,
                ),
                image,
                vmax2: cfg.max_speed * cfg.max_speed,
                dt,
                n,
                nb,
                out_vmax: SyncPtr::new(&mut self.scratch.chunk_vmax),
                out_err: SyncPtr::new(&mut self.scratch.chunk_err),
                out_body: SyncPtr::new(&mut self.scratch.chunk_body),
                pts: SyncPtr::new(&mut self.scratch.chunk_pts),
                rolls: SyncPtr::new(&mut self.scratch.chunk_roll),
                idle: &self.idle_chunks,
            };
            // SAFETY: chunk c touches particles [c CHUNK, (c+1) CHUNK), its own body contacts and
            // its own output slots only.
            for_each(self.pool(), nch, |c| unsafe { ctx.chunk(c) });
        }
        let t3 = std::time::Instant::now();
        // 3. reduce in chunk order
        let mut vmax2 = 0.0f64;
        for c in 0..nch {
            if let Some((i, kind)) = self.scratch.chunk_err[c] {
                let particle = s.particles.id[i];
                return Err(match kind {
                    ErrKind::NonFinite => DemError::NonFinite {
                        particle,
                        step: step_no,
                    },
                    ErrKind::Runaway(speed) => DemError::Runaway {
                        particle,
                        step: step_no,
                        speed,
                    },
                    ErrKind::OutOfDomain(x) => DemError::OutOfDomain {
                        particle,
                        step: step_no,
                        x: x.x,
                        y: x.y,
                        z: x.z,
                    },
                });
            }
            vmax2 = vmax2.max(self.scratch.chunk_vmax[c]);
        }
        let mut body_speed = 0.0f64;
        for (b, body) in s.bodies.iter_mut().enumerate() {
            let (mut f, mut t) = (DVec3::ZERO, DVec3::ZERO);
            for c in 0..nch {
                f += self.scratch.chunk_body[(c * nb + b) * 2];
                t += self.scratch.chunk_body[(c * nb + b) * 2 + 1];
            }
            body.force = f;
            body.torque = t;
            let moved = !body.motion.is_fixed();
            body.advance(s.time, dt);
            if moved {
                let w = body.angular_velocity(s.time + dt).length();
                let rot = if w == 0.0 {
                    0.0
                } else {
                    w * body.bounding_radius()
                };
                body_speed = body_speed.max(body.velocity().length() + rot);
            }
        }
        let nl = &mut s.contacts.pairs;
        nl.disp += vmax2.sqrt() * dt;
        nl.body_disp += body_speed * dt;
        let t4 = std::time::Instant::now();
        self.times.rebuild += (t1 - t0).as_secs_f64();
        self.times.pairs += (t2 - t1).as_secs_f64();
        self.times.particles += (t3 - t2).as_secs_f64();
        self.times.bodies += (t4 - t3).as_secs_f64();
        s.step = step_no;
        s.time += dt;
        Ok(())
    }
}
