//! Periodic boundaries along x and y: the minimum-image convention for the separation of two
//! particles, and positions wrapped back into the period when they leave it.
//!
//! With a period L along an axis, the separation d of two particles is replaced by its nearest
//! image d - L round(d / L). Inside the period (|d| < L / 2) round gives 0 and d is unchanged to
//! the bit; across a seam the subtraction is exact (Sterbenz: L / 2 <= |d| <= 2 L), so a pair
//! across the seam sees the same separation as the same pair inside. Bodies are not imaged.
use crate::state::{Domain, Periodic};
use glam::DVec3;

/// The minimum-image map of a world (identity when nothing is periodic).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct MinImage {
    on: [bool; 2],
    lo: [f64; 2],
    len: [f64; 2],
    inv: [f64; 2],
}

impl MinImage {
    pub fn new(p: Periodic, d: &Domain) -> MinImage {
        let len = [d.max.x - d.min.x, d.max.y - d.min.y];
        MinImage {
            on: [p.x, p.y],
            lo: [d.min.x, d.min.y],
            len,
            inv: [1.0 / len[0], 1.0 / len[1]],
        }
    }

    /// Whether any axis is periodic.
    pub fn any(&self) -> bool {
        self.on[0] || self.on[1]
    }

    /// Periodic world axes (z never is).
    pub fn axes(&self) -> [bool; 3] {
        [self.on[0], self.on[1], false]
    }

    /// The nearest image of a separation.
    #[inline(always)]
    pub fn image(&self, mut d: DVec3) -> DVec3 {
        if self.on[0] {
            d.x -= self.len[0] * (d.x * self.inv[0]).round();
        }
        if self.on[1] {
            d.y -= self.len[1] * (d.y * self.inv[1]).round();
        }
        d
    }

    /// A position moved back into the period [min, max) along the periodic axes.
    #[inline(always)]
    pub fn wrap(&self, mut x: DVec3) -> DVec3 {
        if self.on[0] {
            x.x = wrap1(x.x, self.lo[0], self.len[0]);
        }
        if self.on[1] {
            x.y = wrap1(x.y, self.lo[1], self.len[1]);
        }
        x
    }
}

#[inline(always)]
fn wrap1(x: f64, lo: f64, len: f64) -> f64 {
    if x < lo {
        x + len
    } else if x >= lo + len {
        x - len
    } else {
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Nearest images by brute force over the shifts -2..2 periods agree with the map, and a
    /// separation inside half a period is returned unchanged to the bit.
    #[test]
    fn nearest_image_and_wrap() {
        let d = Domain {
            min: DVec3::new(-0.3, 0.1, 0.0),
            max: DVec3::new(0.7, 0.6, 1.0),
        };
        let m = MinImage::new(Periodic { x: true, y: true }, &d);
        let mut s = 1u64;
        let mut u = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..1000 {
            let v = DVec3::new(4.0 * u() - 2.0, 2.0 * u() - 1.0, u());
            let got = m.image(v);
            let best = |c: f64, l: f64| {
                (-2..=2)
                    .map(|k| c + k as f64 * l)
                    .min_by(|a, b| a.abs().total_cmp(&b.abs()))
                    .unwrap()
            };
            assert!((got.x - best(v.x, 1.0)).abs() < 1e-15);
            assert!((got.y - best(v.y, 0.5)).abs() < 1e-15);
            assert_eq!(got.z, v.z);
        }
        let inside = DVec3::new(0.4999, -0.2499, 3.0);
        assert_eq!(m.image(inside), inside);
        let w = m.wrap(DVec3::new(0.7, 0.05, 2.0));
        assert!((w.x + 0.3).abs() < 1e-15 && (w.y - 0.55).abs() < 1e-15 && w.z == 2.0);
        assert_eq!(
            MinImage::new(Periodic::default(), &d).image(DVec3::ONE * 9.0),
            DVec3::ONE * 9.0
        );
    }
}
