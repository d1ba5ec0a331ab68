//! Contact laws, composed of sub-models as in the paper's section 2.3:
//! [`hysteretic`] normal spring (eqs. 21-25), [`damping`] (eqs. 27-28), [`tangential`] spring with
//! Coulomb limit (eqs. 26, 30), [`rolling`] friction type A (eq. 32) and linear [`cohesion`]
//! (eqs. 35-36). [`evaluate`] composes them for one contact:
//! F_n = F_n^s + F_n^d - F_c (repulsive positive, spec item 7), F = F_n n + F_t.
//!
//! The same function serves sphere-sphere and sphere-body contacts (a body has r -> inf and
//! m -> inf, so r_eq = r and m_eq = m of the sphere).
pub mod cohesion;
pub mod damping;
pub mod hysteretic;
pub mod rolling;
pub mod tangential;

use crate::material::PairParams;
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// History of one contact (spec: "U_0, U_t, loading state"; the loading state follows from U_0
/// and U_n, so it needs no field). 32 bytes. All zero when the contact is open.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[repr(C)]
pub struct History {
    /// Residual overlap U_0 [m] (eq. 25).
    pub u0: f64,
    /// Incremental tangential displacement U_t [m] (eq. 26).
    pub ut: DVec3,
}

impl History {
    /// An open contact.
    pub const ZERO: History = History {
        u0: 0.0,
        ut: DVec3::ZERO,
    };
    /// True when the contact carries no history.
    #[inline(always)]
    pub fn is_zero(&self) -> bool {
        self.u0 == 0.0 && self.ut == DVec3::ZERO
    }
    /// The history seen from the other particle of a pair: U_0 is symmetric, U_t (the tangential
    /// displacement of the first particle relative to the second) changes sign.
    #[inline(always)]
    pub fn reversed(self) -> History {
        History {
            u0: self.u0,
            ut: -self.ut,
        }
    }

    /// The history of a pair listed as (row, partner), from (`row_first` = true) or to the
    /// orientation in which the row is the pair's first particle.
    #[inline(always)]
    pub fn oriented(self, row_first: bool) -> History {
        if row_first {
            self
        } else {
            self.reversed()
        }
    }
}

/// Coefficients of one material pair, precomputed from [`PairParams`] and the two yield strengths.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairCoeffs {
    /// K1 / r_eq = 5 min(Y_a, Y_b) (eq. 22).
    pub k1_per_req: f64,
    /// K2 / K1 = 1 / e^2 (eq. 23).
    pub k2_over_k1: f64,
    /// 1 - K1/K2 = 1 - e^2 (eq. 25).
    pub one_minus_e2: f64,
    /// c_n / sqrt(m_eq K1) = n_c 2 beta(e) (eq. 27).
    pub damp_n: f64,
    /// c_t / sqrt(m_eq K1) = 2 beta(e) sqrt(n_k) (eq. 28).
    pub damp_t: f64,
    /// n_k (eq. 26).
    pub n_k: f64,
    /// mu (eq. 30).
    pub mu: f64,
    /// mu_r (eq. 32).
    pub mu_r: f64,
    /// pi xi, so that F_c = pi xi a^2 (eq. 35).
    pub xi_pi: f64,
}

impl PairCoeffs {
    /// Coefficients for a pair with parameters `p` between materials of yield strengths `ya`, `yb`.
    pub fn new(p: &PairParams, ya: f64, yb: f64) -> Self {
        PairCoeffs {
            k1_per_req: hysteretic::loading_stiffness(1.0, ya.min(yb)),
            k2_over_k1: 1.0 / (p.e * p.e),
            one_minus_e2: 1.0 - p.e * p.e,
            damp_n: damping::normal_factor(p.n_c, p.e),
            damp_t: damping::tangential_factor(p.n_k, p.e),
            n_k: p.n_k,
            mu: p.mu,
            mu_r: p.mu_r,
            xi_pi: cohesion::pi_xi(p.cohesion),
        }
    }
}

/// Geometry and kinematics of one closed contact, as seen from body a.
#[derive(Clone, Copy, Debug)]
pub struct Geometry {
    /// Unit normal from b towards a (the repulsive force on a points along it).
    pub n: DVec3,
    /// Overlap U_n > 0 [m].
    pub un: f64,
    /// Squared radius a^2 of the intersection circle [m^2] ([`cohesion`]).
    pub a2: f64,
    /// Equivalent radius r_eq (eq. 24) [m].
    pub r_eq: f64,
    /// Equivalent mass m_eq (eq. 29) [kg].
    pub m_eq: f64,
    /// Velocity of a relative to b at the contact point [m/s].
    pub v_rel: DVec3,
}

/// Result of one contact evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Output {
    /// Total contact force on a (on b it is the opposite) [N].
    pub force: DVec3,
    /// Spring normal force F_n^s >= 0 [N]: sets the Coulomb limit and the rolling torque.
    pub fn_s: f64,
}

/// Evaluate one contact and advance its history by `dt`.
///
/// F_n^s from [`hysteretic::spring_force`]; F_n^d = - c_n v_n with v_n = v_rel . n (eq. 27, negative
/// while approaching); F_c = pi xi a^2 (eq. 35); F_t from [`tangential::force`] with the
/// tangential relative velocity U̇_t = v_rel - v_n n (eqs. 26, 28, 30).
#[inline(always)]
pub fn evaluate(c: &PairCoeffs, g: &Geometry, h: &mut History, dt: f64) -> Output {
    let k1 = c.k1_per_req * g.r_eq;
    let fn_s = hysteretic::spring_force(k1, c.k2_over_k1, c.one_minus_e2, g.un, &mut h.u0);
    let sqrt_mk = (g.m_eq * k1).sqrt();
    let vn = g.v_rel.dot(g.n);
    let fn_d = -damping::coefficient(c.damp_n, sqrt_mk) * vn;
    let f_c = cohesion::force(c.xi_pi, g.a2);
    let f_n = fn_s + fn_d - f_c;
    let vt = g.v_rel - vn * g.n;
    let ft = tangential::force(
        &mut h.ut,
        g.n,
        vt,
        dt,
        c.n_k * k1,
        damping::coefficient(c.damp_t, sqrt_mk),
        c.mu * fn_s,
    );
    Output {
        force: f_n * g.n + ft,
        fn_s,
    }
}

/// Elastic energy stored in a contact with spring force `fn_s` and history `h`:
/// (F_n^s)^2 / (2 K2) + n_k K1 |U_t|^2 / 2.
#[inline]
pub fn stored_energy(c: &PairCoeffs, r_eq: f64, fn_s: f64, h: &History) -> f64 {
    let k1 = c.k1_per_req * r_eq;
    hysteretic::stored_energy(fn_s, k1 * c.k2_over_k1) + tangential::stored_energy(h.ut, c.n_k * k1)
}
