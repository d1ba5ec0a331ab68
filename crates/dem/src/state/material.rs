//! Materials and per-pair contact parameters (paper Table 2).
//!
//! A [`Material`] belongs to a particle or a body; a [`PairParams`] belongs to a pair of materials
//! (soil-soil, soil-steel, ...), kept in a symmetric [`PairTable`] indexed by material ids.
use crate::error::{DemError, DemResult};
use serde::{Deserialize, Serialize};

/// Bulk properties of one material.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// Density rho [kg/m^3] (Table 2: soil 2600, steel 7861).
    pub density: f64,
    /// Shear modulus G [Pa] (Table 2: soil 5e7, steel 7.9e10). Not used by the force law; kept for
    /// diagnostics and exports.
    pub shear_modulus: f64,
    /// Poisson's ratio nu [-] (Table 2: 0.3 for both). Not used by the force law.
    pub poisson: f64,
    /// Yield strength Y [Pa] of the hysteretic spring, eq. 22. Not in Table 2: a calibration
    /// parameter (the benchmark decks use 1e7 Pa).
    pub yield_strength: f64,
}

impl Material {
    /// Check that every property is finite and in range.
    pub fn validate(&self, what: &str) -> DemResult<()> {
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(DemError::invalid(format!("{what}.{name}"), v, "finite > 0"))
            }
        };
        pos("density", self.density)?;
        pos("shear_modulus", self.shear_modulus)?;
        pos("yield_strength", self.yield_strength)?;
        if !(self.poisson.is_finite() && self.poisson > -1.0 && self.poisson < 0.5) {
            return Err(DemError::invalid(
                format!("{what}.poisson"),
                self.poisson,
                "-1 < nu < 0.5",
            ));
        }
        Ok(())
    }

    /// (4/3) pi rho [kg/m^3], so that a sphere's mass is this times r^3.
    #[inline(always)]
    pub fn mass_factor(&self) -> f64 {
        4.0 / 3.0 * std::f64::consts::PI * self.density
    }
}

/// Contact parameters of one pair of materials.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairParams {
    /// Coefficient of restitution e (0 < e <= 1): sets K2 = K1 / e^2 (eq. 23) and the damping
    /// coefficients of eqs. 27-28. Table 2: soil-soil 0.1 (soil-steel not given).
    pub e: f64,
    /// Sliding friction mu, Coulomb limit |F_t| <= mu F_n^s (eq. 30). Table 2: soil-soil 0.7, soil-steel 0.5.
    pub mu: f64,
    /// Rolling friction mu_r, type A torque (eq. 32). Table 2: soil-soil 0.28, soil-steel 0.05.
    pub mu_r: f64,
    /// Cohesion (soil-soil) or adhesion (soil-steel) energy density xi [J/m^3 = N/m^2], eq. 35.
    /// Table 2: 9000 and 3700.
    pub cohesion: f64,
    /// Tangential stiffness factor n_k (eq. 26). The paper gives none; default 1 (choice).
    pub n_k: f64,
    /// Normal damping factor n_c (eq. 27). The paper gives none; default 0 (choice), so that a
    /// collision's restitution is e from the hysteresis alone.
    pub n_c: f64,
}

impl Default for PairParams {
    /// Table 2's soil-soil pair with the spec's defaults n_k = 1, n_c = 0.
    fn default() -> Self {
        PairParams {
            e: 0.1,
            mu: 0.7,
            mu_r: 0.28,
            cohesion: 9000.0,
            n_k: 1.0,
            n_c: 0.0,
        }
    }
}

impl PairParams {
    /// Check ranges: 0 < e <= 1, mu, mu_r, xi, n_c >= 0, n_k > 0, all finite.
    pub fn validate(&self, what: &str) -> DemResult<()> {
        if !(self.e.is_finite() && self.e > 0.0 && self.e <= 1.0) {
            return Err(DemError::invalid(format!("{what}.e"), self.e, "0 < e <= 1"));
        }
        for (name, v) in [
            ("mu", self.mu),
            ("mu_r", self.mu_r),
            ("cohesion", self.cohesion),
            ("n_c", self.n_c),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(DemError::invalid(
                    format!("{what}.{name}"),
                    v,
                    "finite >= 0",
                ));
            }
        }
        if !(self.n_k.is_finite() && self.n_k > 0.0) {
            return Err(DemError::invalid(
                format!("{what}.n_k"),
                self.n_k,
                "finite > 0",
            ));
        }
        Ok(())
    }
}

/// Symmetric table of [`PairParams`] indexed by two material ids.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairTable {
    n: usize,
    entries: Vec<Option<PairParams>>,
}

impl PairTable {
    /// An empty table for `n_materials` materials; every pair that occurs must be [`set`](Self::set).
    pub fn new(n_materials: usize) -> Self {
        PairTable {
            n: n_materials,
            entries: vec![None; n_materials * n_materials],
        }
    }
    /// Number of materials the table is sized for.
    pub fn n_materials(&self) -> usize {
        self.n
    }
    /// Set the parameters of pair (a, b) and (b, a).
    pub fn set(&mut self, a: u16, b: u16, p: PairParams) -> DemResult<()> {
        let (a, b) = (a as usize, b as usize);
        if a >= self.n || b >= self.n {
            return Err(DemError::invalid(
                "pair_table material id",
                format!("({a}, {b})"),
                format!("< {}", self.n),
            ));
        }
        p.validate(&format!("pair({a},{b})"))?;
        self.entries[a * self.n + b] = Some(p);
        self.entries[b * self.n + a] = Some(p);
        Ok(())
    }
    /// Builder form of [`set`](Self::set).
    pub fn with(mut self, a: u16, b: u16, p: PairParams) -> DemResult<Self> {
        self.set(a, b, p)?;
        Ok(self)
    }
    /// Check the table read from a file: its size, symmetry and every entry's ranges.
    pub fn validate(&self) -> DemResult<()> {
        if self.entries.len() != self.n * self.n {
            return Err(DemError::invalid(
                "pair_table entries",
                self.entries.len(),
                format!("{} (n_materials^2)", self.n * self.n),
            ));
        }
        for a in 0..self.n {
            for b in 0..self.n {
                let e = &self.entries[a * self.n + b];
                if *e != self.entries[b * self.n + a] {
                    return Err(DemError::invalid(
                        "pair_table",
                        format!("({a}, {b})"),
                        "symmetric entries",
                    ));
                }
                if let Some(p) = e {
                    p.validate(&format!("pair({a},{b})"))?;
                }
            }
        }
        Ok(())
    }
    /// Parameters of pair (a, b), if set.
    pub fn get(&self, a: u16, b: u16) -> Option<&PairParams> {
        let (a, b) = (a as usize, b as usize);
        if a >= self.n || b >= self.n {
            return None;
        }
        self.entries[a * self.n + b].as_ref()
    }
}
