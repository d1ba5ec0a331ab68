//! Scenario tests of the engine: closed forms, energy, determinism, checkpoints, bad input.
//! Every tolerance says where it comes from.
use super::*;
use crate::material::{Material, PairParams, PairTable};
use crate::{BodyShape, SpinRate};
use dem_geometry::Plane;

mod bad_input;
mod body_motion;
mod checkpoint;
mod contact_law;
mod frozen;
mod golden;
mod periodic;
mod tiling;

/// A fixed plane through `point` with unit normal `normal` (pointing into the particles).
pub(crate) fn plane(point: DVec3, normal: DVec3, material: u16) -> Body {
    Body::new(
        flat(DVec3::ZERO, normal),
        point,
        DQuat::IDENTITY,
        material,
        Motion::Fixed,
    )
}

/// A `dem-geometry` plane through `point` (local frame) facing `normal`.
pub(crate) fn flat(point: DVec3, normal: DVec3) -> BodyShape {
    Plane::new(point, normal).unwrap().into()
}

/// Five walls of the box [lo, hi] (floor and four sides; open top).
pub(crate) fn box_walls(w: &mut World, lo: DVec3, hi: DVec3, material: u16, top: bool) {
    w.add_body(plane(lo, DVec3::Z, material)).unwrap();
    w.add_body(plane(lo, DVec3::X, material)).unwrap();
    w.add_body(plane(lo, DVec3::Y, material)).unwrap();
    w.add_body(plane(hi, -DVec3::X, material)).unwrap();
    w.add_body(plane(hi, -DVec3::Y, material)).unwrap();
    if top {
        w.add_body(plane(hi, -DVec3::Z, material)).unwrap();
    }
}

/// splitmix64, for seeded test packings.
pub(crate) struct SplitMix(pub u64);
impl SplitMix {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e3779b97f4a7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
        z ^ (z >> 31)
    }
    /// uniform in [0, 1)
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

pub(crate) fn soil() -> Material {
    Material {
        density: 2600.0,
        shear_modulus: 5e7,
        poisson: 0.3,
        yield_strength: 1e7,
    }
}
pub(crate) fn steel() -> Material {
    Material {
        density: 7861.0,
        shear_modulus: 7.9e10,
        poisson: 0.3,
        yield_strength: 1e7,
    }
}

/// A soil (0) / steel (1) world under gravity with soil-soil pair `ss`, soil-steel and steel-steel
/// pair `sw`, soil of yield strength `yield_strength`, and steel walls on the box [lo, hi] (no lid).
pub(crate) fn soil_in_steel_box(
    ss: PairParams,
    sw: PairParams,
    yield_strength: f64,
    lo: DVec3,
    hi: DVec3,
) -> World {
    let t = PairTable::new(2)
        .with(0, 0, ss)
        .unwrap()
        .with(0, 1, sw)
        .unwrap()
        .with(1, 1, sw)
        .unwrap();
    let soft = Material {
        yield_strength,
        ..soil()
    };
    let mut w = World::new(
        vec![soft, steel()],
        t,
        DVec3::new(0.0, 0.0, -9.81),
        Domain {
            min: lo - 0.05,
            max: hi + 0.05,
        },
    )
    .unwrap();
    box_walls(&mut w, lo, hi, 1, false);
    w
}

/// A cohesive, frictional, rolling-resistant, damped soil pair (periodic and tiling tests).
pub(crate) fn sticky() -> PairParams {
    PairParams {
        e: 0.3,
        mu: 0.6,
        mu_r: 0.2,
        cohesion: 9000.0,
        n_k: 1.0,
        n_c: 1.0,
    }
}

/// One material, one pair.
pub(crate) fn world1(p: PairParams, gravity: DVec3, lo: DVec3, hi: DVec3) -> World {
    let t = PairTable::new(1).with(0, 0, p).unwrap();
    World::new(vec![soil()], t, gravity, Domain { min: lo, max: hi }).unwrap()
}

fn frictionless(e: f64) -> PairParams {
    PairParams {
        e,
        mu: 0.0,
        mu_r: 0.0,
        cohesion: 0.0,
        n_k: 1.0,
        n_c: 0.0,
    }
}

fn big() -> (DVec3, DVec3) {
    (DVec3::splat(-10.0), DVec3::splat(10.0))
}

// ---------------------------------------------------------------- a busy world

/// A cohesive, frictional, rolling-resistant packing of `n` spheres falling into a box on a
/// turning floor (prescribed spin: rebuilds every step) under a servo lid.
pub(crate) fn busy_world(n: usize, seed: u64) -> World {
    let lo = DVec3::ZERO;
    let hi = DVec3::new(0.16, 0.16, 0.4);
    let p = PairParams {
        e: 0.3,
        mu: 0.7,
        mu_r: 0.28,
        cohesion: 9000.0,
        n_k: 1.0,
        n_c: 1.0,
    };
    let q = PairParams {
        e: 0.3,
        mu: 0.5,
        mu_r: 0.05,
        cohesion: 3700.0,
        n_k: 1.0,
        n_c: 1.0,
    };
    let mut w = soil_in_steel_box(p, q, 1e6, lo, hi);
    w.set_body_motion(
        0,
        Motion::Prescribed {
            velocity: DVec3::ZERO,
            axle: DVec3::Z,
            spin: SpinRate::PiecewiseLinear(vec![(0.0, 0.0), (0.01, 2.0)]),
        },
    )
    .unwrap();
    let a = 0.0105;
    let layers = n.div_ceil(196) as f64;
    let lid = Body::new(
        flat(DVec3::ZERO, -DVec3::Z),
        DVec3::new(0.0, 0.0, 0.0045 + a * (layers - 1.0) + 0.0045),
        DQuat::IDENTITY,
        1,
        Motion::ServoPlate {
            normal: -DVec3::Z,
            target_pressure: 200.0,
            area: 0.16 * 0.16,
            gain: 1e-3,
            max_speed: 0.5,
            speed: 0.0,
        },
    );
    w.add_body(lid).unwrap();
    let mut rng = SplitMix(seed);
    let (mut pos, mut rad, mut vel) = (Vec::new(), Vec::new(), Vec::new());
    'fill: for k in 0.. {
        for j in 0..14 {
            for i in 0..14 {
                if pos.len() == n {
                    break 'fill;
                }
                let c = DVec3::new(
                    0.012 + a * i as f64,
                    0.012 + a * j as f64,
                    0.0045 + a * k as f64,
                );
                pos.push(c + 0.0003 * DVec3::new(rng.uniform(), rng.uniform(), rng.uniform()));
                rad.push(0.0045 + 0.001 * rng.uniform());
                vel.push(
                    0.1 * DVec3::new(
                        rng.uniform() - 0.5,
                        rng.uniform() - 0.5,
                        rng.uniform() - 0.5,
                    ),
                );
            }
        }
    }
    let mats = vec![0u16; n];
    w.add_particles(&pos, &rad, &mats, Some(&vel)).unwrap();
    let dt = w.critical_time_step().unwrap();
    w.set_time_step(dt).unwrap();
    w
}
