//! `dem`: a discrete element engine for soil-tool interaction.
//!
//! Spheres, rigid bodies (any shape of `dem-geometry`), the hysteretic-spring contact law
//! (Walton and Braun 1986) with linear cohesion and type-A rolling friction as in the paper's
//! section 2.3, a neighbour grid with Verlet lists, a deterministic parallel step, and
//! checkpoints. Knows nothing of Python.
//!
//! Modules, as in rapier's split of sets and pipeline:
//! - [`state`]: everything a checkpoint holds, plain serialisable data: [`material`] (materials
//!   and pair table), [`body`] (rigid bodies, their shapes and motions), particles, and the
//!   contacts' history;
//! - `pipeline` (private): the step and its workspace only (neighbour grid and Verlet-list
//!   builder, pair forces, the per-particle pass, derived tables, buffers, the thread pool), never
//!   written and always rebuilt from a state;
//! - [`contact`]: the contact law's sub-models, each tested alone and called by the pipeline;
//! - [`world`]: the public API over a state and its pipeline; [`checkpoint`]: header and checksum
//!   around the serialised state; [`error`]: the one error type.
//!
//! # Using it
//! ```no_run
//! use dem::{Body, DQuat, DVec3, Domain, Material, Motion, PairParams, PairTable, World};
//! use dem::dem_geometry::Plane;
//! # fn main() -> Result<(), dem::DemError> {
//! let soil = Material { density: 2600.0, shear_modulus: 5e7, poisson: 0.3, yield_strength: 1e7 };
//! let steel = Material { density: 7861.0, shear_modulus: 7.9e10, poisson: 0.3, yield_strength: 1e7 };
//! let ss = PairParams::default(); // Table 2 soil-soil, n_k = 1, n_c = 0
//! let sw = PairParams { mu: 0.5, mu_r: 0.05, cohesion: 3700.0, ..ss };
//! let table = PairTable::new(2).with(0, 0, ss)?.with(0, 1, sw)?.with(1, 1, sw)?;
//! let domain = Domain { min: DVec3::splat(-0.1), max: DVec3::new(1.1, 0.6, 1.0) };
//! let mut w = World::new(vec![soil, steel], table, DVec3::new(0.0, 0.0, -9.81), domain)?;
//! let floor = Plane::new(DVec3::ZERO, DVec3::Z).unwrap();
//! w.add_body(Body::new(floor.into(), DVec3::ZERO, DQuat::IDENTITY, 1, Motion::Fixed))?;
//! let ids = w.add_particles(&[DVec3::new(0.5, 0.25, 0.02)], &[0.01], &[0], None)?;
//! w.set_threads(2)?;
//! w.set_time_step(w.critical_time_step()?)?;
//! w.step(1000)?;
//! w.save_checkpoint("bed.ckpt")?;
//! # let _ = ids; Ok(()) }
//! ```
//!
//! # Design notes
//! - **Memory** (about 290 bytes per particle on the benchmark bed): particle arrays in structure
//!   of arrays (position, velocity, angular velocity, contact force, torque, rolling torque,
//!   radius, id, material, frozen flag: 143 bytes; masses are computed from radius and density), a half Verlet
//!   list in CSR form with 36 bytes per candidate pair (partner index with an "active" flag bit,
//!   and the 32-byte history U_0, U_t), and sphere-body candidates at 48 bytes each. Pair forces
//!   are not stored: see the next point. [`World::bytes_per_particle`] measures it.
//! - **Pair forces, once per pair, deterministic without atomics**: the particles are sorted by
//!   cell, so every partner j of i satisfies j - i < B (the list's bandwidth). Rows are cut into
//!   blocks of B particles; a block's pairs touch only its own and the next block's particles, so
//!   all even blocks scatter their forces at once, then all odd blocks. The summation order of each
//!   particle's forces is fixed by the state alone, never by the thread count. (Storing per-pair
//!   forces for a gather would cost about 60 bytes per pair more.)
//! - **Vectorised contact law**: closed contacts are gathered into batches of 32 of one material
//!   pair and the branch-free contact law runs over the batch; on x86-64 with AVX2 the batch
//!   kernel is compiled for AVX2 (same bits as the SSE2 version: no fused multiply-add; the
//!   environment variable `DEM_NO_AVX2` forces the SSE2 one).
//! - **Rebuilds** happen when the running bound sum_steps max|v| dt on every particle's
//!   displacement exceeds half the skin (or, with moving bodies, when it plus the bodies' surface
//!   displacement exceeds the skin). The decision depends on the state only, and the checkpoint
//!   holds the list, so a restart continues bitwise.
//! - Particle order changes at rebuilds; per-particle slices are in the current order, with
//!   [`World::ids`] giving the identity of each entry.
//! - **Frozen particles** ([`World::set_frozen`]) are not integrated but push on active particles
//!   and moving bodies with the full law and history; pairs of frozen particles and frozen
//!   particles on fixed bodies are neither searched nor computed, their history asleep in the
//!   state until one side wakes. With nothing frozen the step is bitwise what it was.
//! - **Periodic boundaries** along x and y ([`World::set_periodic`]): minimum images in the
//!   neighbour search and the contact law, positions wrapped; bodies are not imaged.
pub mod checkpoint;
pub mod contact;
pub mod error;
pub mod hash;
mod par;
pub(crate) mod pipeline;
pub mod state;
pub mod world;

pub use dem_geometry;
pub use error::{DemError, DemResult};
pub use glam::{DQuat, DVec3};
pub use state::body::{self, Body, BodyShape, Motion, SpinRate};
pub use state::material::{self, Material, PairParams, PairTable};
pub use state::{Periodic, State};
pub use world::{Config, ContactInfo, Domain, Partner, PhaseTimes, World};

/// Engine version, recorded in checkpoints.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
