//! Integration of one chunk of particles: symplectic Euler (see [`crate::world`]), the clamped
//! rolling torque (eq. 32), its reaction on the bodies, and the checks of the new state. Frozen
//! particles are not integrated.
use super::particles::ChunkCtx;
use super::{ErrKind, CHUNK};
use crate::contact::rolling;

impl ChunkCtx<'_> {
    /// # Safety
    /// Only the task of chunk `c` may run this for `c` (see [`ChunkCtx::chunk`]).
    #[inline(always)]
    pub(crate) unsafe fn integrate(&self, c: usize) {
        // one loop per case, so that a world without frozen particles or periodic axes runs a
        // loop without their tests
        match (self.any_frozen, self.image.any()) {
            (false, false) => self.integrate_with::<false, false>(c),
            (true, false) => self.integrate_with::<true, false>(c),
            (false, true) => self.integrate_with::<false, true>(c),
            (true, true) => self.integrate_with::<true, true>(c),
        }
    }

    #[inline(always)]
    unsafe fn integrate_with<const FROZEN: bool, const PERIODIC: bool>(&self, c: usize) {
        let start = c * CHUNK;
        let end = ((c + 1) * CHUNK).min(self.n);
        let dt = self.dt;
        let ob = c * self.nb * 2;
        // the rolling couples of this chunk's body contacts, in particle order
        let rolls = &*self.rolls.at(c);
        let mut next = 0;
        let mut next_particle = rolls.first().map_or(usize::MAX, |e| e.0 as usize);
        let mut vmax2 = 0.0f64;
        let mut err = None;
        for i in start..end {
            if FROZEN && *self.frozen.get_unchecked(i) {
                // at rest where it is; its contact sums of this step stay for the record (a
                // frozen particle does not spin: its couples are zero)
                if i == next_particle {
                    while next < rolls.len() && rolls[next].0 as usize == i {
                        next += 1;
                    }
                    next_particle = rolls.get(next).map_or(usize::MAX, |e| e.0 as usize);
                }
                continue;
            }
            let r = *self.radius.get_unchecked(i);
            let r2 = r * r;
            // one division: q = 1 / (m r^2), 1/m = q r^2, 1/I = 1 / (0.4 m r^2) = 2.5 q
            let m = *self
                .mass_factor
                .get_unchecked(*self.mat.get_unchecked(i) as usize)
                * r2
                * r;
            let q = 1.0 / (m * r2);
            let (inv_m, inv_i) = (q * r2, 2.5 * q);
            let v = self.vel.at(i);
            *v += dt * (*self.force.at(i) * inv_m + self.gravity);
            let w = self.omega.at(i);
            let w_old = *w;
            let mut w_new = w_old + (dt * inv_i) * *self.torque.at(i);
            let roll = *self.roll.at(i);
            let wn2 = w_old.length_squared();
            if wn2 > 0.0 && roll > 0.0 {
                let hat = w_old * (1.0 / wn2.sqrt());
                let w_free = w_new;
                w_new = rolling::apply_clamped(w_free, hat, roll, dt, 0.4 * m * r2);
                // the couples of this particle's body contacts, as far as the clamp applied them,
                // act on the bodies in the opposite sense
                if i == next_particle {
                    let s = rolling::applied_fraction(w_free, hat, roll, dt, 0.4 * m * r2);
                    while next < rolls.len() && rolls[next].0 as usize == i {
                        let (_, b, q) = rolls[next];
                        *self.out_body.at(ob + 2 * b as usize + 1) += (s * q) * hat;
                        next += 1;
                    }
                }
            }
            if i == next_particle {
                // (entries left when the particle did not spin: no couple)
                while next < rolls.len() && rolls[next].0 as usize == i {
                    next += 1;
                }
                next_particle = rolls.get(next).map_or(usize::MAX, |e| e.0 as usize);
            }
            *w = w_new;
            let x = self.pos.at(i);
            *x += dt * *v;
            if PERIODIC {
                *x = self.image.wrap(*x);
            }
            let v2 = v.length_squared();
            // one test for NaN or infinity anywhere (they propagate through the sum)
            if !(x.x + x.y + x.z + v2 + w_new.x + w_new.y + w_new.z).is_finite() {
                err = Some((i, ErrKind::NonFinite));
                break;
            }
            if v2 > self.vmax2 {
                err = Some((i, ErrKind::Runaway(v2.sqrt())));
                break;
            }
            if x.cmplt(self.dmin).any() || x.cmpgt(self.dmax).any() {
                err = Some((i, ErrKind::OutOfDomain(*x)));
                break;
            }
            vmax2 = vmax2.max(v2);
        }
        *self.out_vmax.at(c) = vmax2;
        *self.out_err.at(c) = err;
    }
}
