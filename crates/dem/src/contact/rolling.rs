//! Rolling friction, EDEM "type A" (constant directional torque), paper eq. 32:
//! M_r = - mu_r F_n^s r_con omega_hat, with omega_hat the unit angular velocity of the particle
//! itself and r_con the distance from its centre to the contact point.
//!
//! All of a particle's rolling torques point along -omega_hat, so the engine sums the magnitudes
//! mu_r F_n^s r_con per particle and applies them in the integrator through [`apply_clamped`]:
//! the torque may bring the spin component along omega_hat to zero within a step, never past it
//! (spec item 5: otherwise heaps jitter).
//!
//! The couple of a sphere-body contact acts on the body in the opposite sense, as far as the
//! clamp applied it ([`applied_fraction`]): +mu_r F_n^s r_con omega_hat. (Between two spheres
//! each gets the couple along its own -omega_hat, as type A is defined; the pair's couples do not
//! cancel.)
use glam::DVec3;

/// Magnitude of one contact's rolling torque, mu_r F_n^s r_con [N m].
#[inline(always)]
pub fn torque_magnitude(mu_r: f64, fn_s: f64, r_con: f64) -> f64 {
    mu_r * fn_s * r_con
}

/// Apply a rolling torque of total magnitude `m_roll` along -`omega_hat` over `dt` to the angular
/// velocity `omega` (already advanced by the other torques), for inertia `inertia`: the component
/// along `omega_hat` is reduced by at most its current value.
#[inline(always)]
pub fn apply_clamped(omega: DVec3, omega_hat: DVec3, m_roll: f64, dt: f64, inertia: f64) -> DVec3 {
    let along = omega.dot(omega_hat);
    if along <= 0.0 || m_roll <= 0.0 {
        return omega;
    }
    let delta = (m_roll * dt / inertia).min(along);
    omega - delta * omega_hat
}

/// The fraction of `m_roll` that [`apply_clamped`] applies with the same arguments: 1 while the
/// torque does not reach the clamp, along / (m_roll dt / I) when it stops the spin, 0 when it
/// does nothing. The reaction on a body is this fraction of the contact's couple.
#[inline(always)]
pub fn applied_fraction(omega: DVec3, omega_hat: DVec3, m_roll: f64, dt: f64, inertia: f64) -> f64 {
    let along = omega.dot(omega_hat);
    if along <= 0.0 || m_roll <= 0.0 {
        return 0.0;
    }
    let full = m_roll * dt / inertia;
    if full <= along {
        1.0
    } else {
        along / full
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    /// A large torque stops the spin exactly (component along omega_hat = 0, never negative);
    /// a small one removes m dt / I (1e-15: rounding).
    #[test]
    fn clamp_never_reverses() {
        let w = DVec3::new(0.0, 2.0, 0.0);
        let h = w.normalize();
        let out = apply_clamped(w, h, 1e9, 1e-3, 1.0);
        assert_eq!(out.dot(h), 0.0);
        let out = apply_clamped(w, h, 1.0, 1e-3, 1.0);
        assert!((out.y - (2.0 - 1e-3)).abs() < 1e-15);
        // the applied fraction: all of a small torque, along / (m dt / I) of a large one
        assert_eq!(applied_fraction(w, h, 1.0, 1e-3, 1.0), 1.0);
        let s = applied_fraction(w, h, 1e9, 1e-3, 1.0);
        assert!(
            (s * 1e9 * 1e-3 - 2.0).abs() < 1e-15,
            "exactly the spin removed"
        );
        assert_eq!(applied_fraction(-w, h, 1.0, 1e-3, 1.0), 0.0);
    }
}
