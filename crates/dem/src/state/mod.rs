//! The state of a simulation: everything that a checkpoint holds, and nothing else.
//!
//! [`State`] owns the materials and their pair table, gravity, the domain, the settings, time, the
//! particles ([`particles`]), the bodies with their shapes and motions ([`body`]) and the contacts'
//! history ([`contacts`]). It is plain data, serialised as a whole by [`crate::checkpoint`]; the
//! step's workspace (coefficient tables, per-chunk buffers, batches, the thread pool) lives in
//! `pipeline` and is rebuilt from the state, never written.
//!
//! The candidate pairs of the neighbour list are state, not workspace: each carries its contact's
//! history, and the pair order and block layout fix the summation order of every particle's forces,
//! so keeping them is what makes a restart bitwise identical to an uninterrupted run.
pub mod body;
pub mod contacts;
pub mod material;
pub mod particles;
mod tiling;

use crate::error::{DemError, DemResult};
use body::Body;
use contacts::Contacts;
use glam::DVec3;
use material::{Material, PairTable};
use particles::Particles;
use serde::{Deserialize, Serialize};

/// Safety factor f of the default time step dt = f sqrt(m_eq,min / K_max) (spec: "f about 0.2", choice).
pub const DEFAULT_SAFETY: f64 = 0.2;
/// Default speed limit [m/s] above which a particle counts as a runaway.
pub const DEFAULT_MAX_SPEED: f64 = 100.0;
/// Default Verlet skin as a fraction of the smallest particle radius.
pub const DEFAULT_SKIN_FRACTION: f64 = 0.15;

/// The domain box: a particle outside it stops the run.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Domain {
    pub min: DVec3,
    pub max: DVec3,
}

/// Which of the domain's axes are periodic (z never is): a particle leaving through a periodic
/// face re-enters through the opposite one, and pairs interact across the seam by the minimum
/// image. Bodies are not imaged.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Periodic {
    pub x: bool,
    pub y: bool,
}

/// Engine settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Config {
    /// Verlet skin [m]; `None`: [`DEFAULT_SKIN_FRACTION`] times the smallest radius.
    pub skin: Option<f64>,
    /// A particle faster than this [m/s] stops the run ([`DemError::Runaway`]).
    pub max_speed: f64,
    /// Safety factor of [`crate::World::critical_time_step`].
    pub safety: f64,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            skin: None,
            max_speed: DEFAULT_MAX_SPEED,
            safety: DEFAULT_SAFETY,
        }
    }
}

/// The whole state of a world (see the module documentation).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct State {
    pub(crate) materials: Vec<Material>,
    pub(crate) pairs: PairTable,
    pub(crate) gravity: DVec3,
    pub(crate) domain: Domain,
    pub(crate) periodic: Periodic,
    pub(crate) config: Config,
    /// time step; `None`: the default [`crate::World::critical_time_step`]
    pub(crate) dt: Option<f64>,
    pub(crate) time: f64,
    pub(crate) step: u64,
    /// id of the next particle added
    pub(crate) next_id: u32,
    pub(crate) particles: Particles,
    pub(crate) bodies: Vec<Body>,
    pub(crate) contacts: Contacts,
}

impl State {
    /// An empty state (no particles, no bodies) with checked inputs.
    pub(crate) fn new(
        materials: Vec<Material>,
        pairs: PairTable,
        gravity: DVec3,
        domain: Domain,
    ) -> DemResult<State> {
        let s = State {
            materials,
            pairs,
            gravity,
            domain,
            periodic: Periodic::default(),
            config: Config::default(),
            dt: None,
            time: 0.0,
            step: 0,
            next_id: 0,
            particles: Particles::default(),
            bodies: Vec::new(),
            contacts: Contacts::default(),
        };
        s.validate_setup()?;
        Ok(s)
    }

    /// Check the materials, the pair table, gravity and the domain.
    pub(crate) fn validate_setup(&self) -> DemResult<()> {
        let n = self.materials.len();
        if n == 0 || n > u16::MAX as usize {
            return Err(DemError::invalid("materials", n, "1..=65535 materials"));
        }
        for (k, m) in self.materials.iter().enumerate() {
            m.validate(&format!("materials[{k}]"))?;
        }
        if self.pairs.n_materials() != n {
            return Err(DemError::invalid(
                "pair_table.n_materials",
                self.pairs.n_materials(),
                format!("{n} (one per material)"),
            ));
        }
        self.pairs.validate()?;
        check_vec("gravity", self.gravity)?;
        check_vec("domain.min", self.domain.min)?;
        check_vec("domain.max", self.domain.max)?;
        if !(self.domain.max.cmpgt(self.domain.min).all()) {
            return Err(DemError::invalid(
                "domain",
                format!("{:?}", self.domain),
                "max > min on every axis",
            ));
        }
        Ok(())
    }

    /// Mass of particle `k` [kg], m = (4/3 pi rho) r^3 (the same arithmetic as the step's).
    pub(crate) fn mass(&self, k: usize) -> f64 {
        let p = &self.particles;
        let r = p.radius[k];
        self.materials[p.mat[k] as usize].mass_factor() * r * r * r
    }
}

/// Check that a vector is finite.
pub(crate) fn check_vec(field: &str, v: DVec3) -> DemResult<()> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(DemError::invalid(field, v, "finite"))
    }
}
