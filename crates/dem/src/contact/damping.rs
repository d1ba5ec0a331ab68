//! Viscous damping, paper eqs. 27 (normal) and 28 (tangential).
//!
//! The paper's typesetting of eq. 27 is garbled; the standard reading (spec, item 2) is
//! F_n^d = - n_c sqrt(4 m_eq K1 / (1 + (pi / ln e)^2)) U̇_n and
//! F_t^d = - sqrt(4 m_eq n_k K1 / (1 + (pi / ln e)^2)) U̇_t.
//! Since 4 m K / (1 + (pi/ln e)^2) = 4 m K ln^2 e / (ln^2 e + pi^2), the coefficient is
//! 2 beta sqrt(m K) with beta = |ln e| / sqrt(ln^2 e + pi^2); this form is finite at e = 1 (beta = 0).
//!
//! Sign convention here: the relative normal velocity v_n = v_rel . n (n from b to a) is negative
//! while the bodies approach, so the repulsive-positive damping force is -c_n v_n.

/// beta(e) = |ln e| / sqrt(ln^2 e + pi^2), so that sqrt(4 m K / (1 + (pi/ln e)^2)) = 2 beta sqrt(m K).
#[inline]
pub fn beta(e: f64) -> f64 {
    let l = e.ln();
    l.abs() / (l * l + std::f64::consts::PI * std::f64::consts::PI).sqrt()
}

/// n_c 2 beta(e) = c_n / sqrt(m_eq K1), the per-pair factor of the normal coefficient (eq. 27).
#[inline]
pub fn normal_factor(n_c: f64, e: f64) -> f64 {
    n_c * 2.0 * beta(e)
}

/// 2 beta(e) sqrt(n_k) = c_t / sqrt(m_eq K1), the per-pair factor of the tangential coefficient
/// (eq. 28).
#[inline]
pub fn tangential_factor(n_k: f64, e: f64) -> f64 {
    2.0 * beta(e) * n_k.sqrt()
}

/// A damping coefficient [N s/m] from its per-pair factor and sqrt(m_eq K1) of the contact: the
/// step evaluates every contact's coefficients with this.
#[inline(always)]
pub fn coefficient(factor: f64, sqrt_m_k1: f64) -> f64 {
    factor * sqrt_m_k1
}

/// Normal damping coefficient c_n = n_c 2 beta(e) sqrt(m_eq K1) [N s/m] (eq. 27).
#[inline]
pub fn normal_coefficient(n_c: f64, e: f64, m_eq: f64, k1: f64) -> f64 {
    coefficient(normal_factor(n_c, e), (m_eq * k1).sqrt())
}

/// Tangential damping coefficient c_t = 2 beta(e) sqrt(m_eq n_k K1) [N s/m] (eq. 28).
#[inline]
pub fn tangential_coefficient(n_k: f64, e: f64, m_eq: f64, k1: f64) -> f64 {
    coefficient(tangential_factor(n_k, e), (m_eq * k1).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    /// The closed forms of eqs. 27 and 28 as printed in the spec and the beta form agree (1e-12
    /// relative: rounding only), and beta vanishes at e = 1.
    #[test]
    fn beta_form_matches_eq27_and_eq28() {
        for e in [0.05f64, 0.1, 0.5, 0.9] {
            let (m, k) = (0.01, 5e4);
            let spec = (4.0 * m * k / (1.0 + (std::f64::consts::PI / e.ln()).powi(2))).sqrt();
            let ours = normal_coefficient(1.0, e, m, k);
            assert!(
                (spec - ours).abs() <= 1e-12 * spec,
                "e={e}: {spec} vs {ours}"
            );
            for n_k in [0.5, 1.0, 2.0] {
                let spec =
                    (4.0 * m * n_k * k / (1.0 + (std::f64::consts::PI / e.ln()).powi(2))).sqrt();
                let ours = tangential_coefficient(n_k, e, m, k);
                assert!((spec - ours).abs() <= 1e-12 * spec, "e={e} n_k={n_k}");
            }
        }
        assert_eq!(beta(1.0), 0.0);
    }

    /// A linear spring K with the normal dashpot of eq. 27 (n_c = 1) is an oscillator of damping
    /// ratio zeta = c_n / (2 sqrt(m K)) = beta, whose restitution exp(-pi zeta / sqrt(1 - zeta^2))
    /// is e again: the reading of eq. 27 that the engine uses (1e-12: rounding).
    #[test]
    fn dashpot_alone_restitutes_e() {
        for e in [0.1f64, 0.3, 0.7] {
            let (m, k) = (0.02, 3e5);
            let zeta = normal_coefficient(1.0, e, m, k) / (2.0 * (m * k).sqrt());
            let e_lin = (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
            assert!((e_lin - e).abs() < 1e-12, "{e_lin} vs {e}");
        }
    }
}
