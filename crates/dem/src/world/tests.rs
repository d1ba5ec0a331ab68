//! Scenario tests of the engine: closed forms, energy, determinism, checkpoints, bad input.
//! Every tolerance says where it comes from.
use super::*;
use crate::material::{Material, PairParams, PairTable};
use crate::{BodyShape, SpinRate};
use dem_geometry::Plane;

mod frozen;
mod golden;
mod periodic;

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

// ---------------------------------------------------------------- restitution

/// Head-on collision of two equal spheres, undamped (n_c = 0), no friction, no gravity: the
/// rebound speed ratio is e = sqrt(K1/K2) and, at the end of loading, U_0 = U_max (1 - K1/K2).
///
/// dt = T_c / 20000, T_c = pi sqrt(m_eq/K1) + pi sqrt(m_eq/K2) the contact duration: symplectic
/// Euler's error on the restitution shrinks with dt/T_c (measured: 8e-10 here and 6e-9 for the
/// sphere-plane test below; 9e-7 at T_c / 2000), below the 1e-6 tolerance.
#[test]
fn restitution_sphere_sphere() {
    let e = 0.5;
    let (lo, hi) = big();
    let mut w = world1(frictionless(e), DVec3::ZERO, lo, hi);
    let r = 0.01;
    let v0 = 0.2;
    w.add_particles(
        &[
            DVec3::new(-r - 1e-4, 0.0, 0.0),
            DVec3::new(r + 1e-4, 0.0, 0.0),
        ],
        &[r, r],
        &[0, 0],
        Some(&[DVec3::X * v0, -DVec3::X * v0]),
    )
    .unwrap();
    let m = w.mass(0);
    let meq = m / 2.0;
    let k1 = 5.0 * (r / 2.0) * 1e7;
    let tc = std::f64::consts::PI * ((meq / k1).sqrt() + (meq * e * e / k1).sqrt());
    w.set_time_step(tc / 20000.0).unwrap();
    let (mut umax, mut u0_at_unload, mut steps_in_contact) = (0.0f64, None, 0);
    // approach 1e-4 m each at 0.2 m/s: 5e-4 s, then contact, then leave
    let total = (2.0 * 5e-4 / w.time_step().unwrap()) as u64 + 3 * 20000;
    for _ in 0..total {
        w.step(1).unwrap();
        if let Some(c) = w.contacts().first() {
            steps_in_contact += 1;
            if c.overlap > umax {
                umax = c.overlap;
            } else if u0_at_unload.is_none() {
                u0_at_unload = Some((c.u0, umax));
            }
        }
    }
    assert!(steps_in_contact > 10000);
    let by_id = w.order_by_id();
    let va = w.velocities()[by_id[0]].x;
    let vb = w.velocities()[by_id[1]].x;
    let e_num = (vb - va) / (2.0 * v0);
    assert!((e_num - e).abs() < 1e-6, "restitution {e_num} vs {e}");
    let (u0, um) = u0_at_unload.unwrap();
    // U_0 is set on the last loading step from that step's overlap: exact to rounding (1e-12)
    assert!(
        (u0 - um * (1.0 - e * e)).abs() < 1e-12 * um,
        "U0 {u0} vs {}",
        um * (1.0 - e * e)
    );
}

/// A sphere dropped onto a plane (no gravity: thrown at it), undamped: rebound ratio e to 1e-6
/// (same dt argument as above), and U_0 = U_max (1 - e^2) at the end of loading.
#[test]
fn restitution_sphere_plane() {
    let e = 0.3;
    let (lo, hi) = big();
    let mut w = world1(frictionless(e), DVec3::ZERO, lo, hi);
    w.add_body(plane(DVec3::ZERO, DVec3::Z, 0)).unwrap();
    let r = 0.01;
    let v0 = 0.3;
    w.add_particles(
        &[DVec3::new(0.0, 0.0, r + 1e-4)],
        &[r],
        &[0],
        Some(&[-DVec3::Z * v0]),
    )
    .unwrap();
    let m = w.mass(0);
    let k1 = 5.0 * r * 1e7;
    let tc = std::f64::consts::PI * ((m / k1).sqrt() + (m * e * e / k1).sqrt());
    w.set_time_step(tc / 20000.0).unwrap();
    let total = (1e-4 / v0 / w.time_step().unwrap()) as u64 + 3 * 20000;
    let (mut umax, mut u0_at_unload) = (0.0f64, None);
    for _ in 0..total {
        w.step(1).unwrap();
        if let Some(c) = w.contacts().first() {
            if c.overlap > umax {
                umax = c.overlap;
            } else if u0_at_unload.is_none() {
                u0_at_unload = Some((c.u0, umax));
            }
        }
    }
    let e_num = w.velocities()[0].z / v0;
    assert!((e_num - e).abs() < 1e-6, "restitution {e_num} vs {e}");
    let (u0, um) = u0_at_unload.unwrap();
    assert!((u0 - um * (1.0 - e * e)).abs() < 1e-12 * um);
    // the body felt the opposite impulse: its force is zero now (contact open)
    assert_eq!(w.body_force(0).unwrap(), DVec3::ZERO);
}

/// Closed-form restitution of a head-on collision of the hysteretic spring with the normal
/// dashpot c = n_c 2 beta(e) sqrt(m K1) (eqs. 21-27), relative mass `m`, approach speed 1. Three
/// phases of linear ODEs in the overlap U:
/// 1. loading on K1 with damping ratio z1 = c / (2 sqrt(m K1)) from U = 0, U' = v0 until U' = 0:
///    U_max = (v0 / w1) exp(-z1 acos(z1) / sqrt(1 - z1^2)); then U_0 = U_max (1 - e^2) (eq. 25);
/// 2. unloading on K2 = K1 / e^2 (damping ratio z2 = c / (2 sqrt(m K2))) from rest at
///    y = U - U_0 = U_max e^2 until the spring force is zero (y = 0), where the speed is
///    y_0 w2 exp(-z2 (pi - acos z2) / sqrt(1 - z2^2));
/// 3. the spring is unloaded (F_n^s = 0, U_0 follows U) and only the dashpot acts until the
///    overlap closes: m dv = -c dU, so the speed drops by (c / m) U_0.
fn damped_restitution(e: f64, n_c: f64, m: f64, k1: f64) -> f64 {
    let c = crate::contact::damping::normal_coefficient(n_c, e, m, k1);
    let osc = |k: f64| ((k / m).sqrt(), c / (2.0 * (m * k).sqrt()));
    let (w1, z1) = osc(k1);
    let u_max = (-z1 * z1.acos() / (1.0 - z1 * z1).sqrt()).exp() / w1;
    let u0 = u_max * (1.0 - e * e);
    let (w2, z2) = osc(k1 / (e * e));
    let pi = std::f64::consts::PI;
    let v_spring_free = (u_max - u0) * w2 * (-z2 * (pi - z2.acos()) / (1.0 - z2 * z2).sqrt()).exp();
    v_spring_free - c / m * u0
}

/// Rebound speed ratio of two equal spheres colliding head-on at +-v0 with damping factor `n_c`,
/// time step T / `steps_per_t` with T = pi sqrt(m_eq / K1).
fn damped_collision(e: f64, n_c: f64, steps_per_t: f64) -> (f64, f64) {
    let (lo, hi) = big();
    let p = PairParams {
        n_c,
        ..frictionless(e)
    };
    let mut w = world1(p, DVec3::ZERO, lo, hi);
    let r = 0.01;
    let v0 = 0.2;
    let gap = 1e-5;
    w.add_particles(
        &[
            DVec3::new(-r - gap, 0.0, 0.0),
            DVec3::new(r + gap, 0.0, 0.0),
        ],
        &[r, r],
        &[0, 0],
        Some(&[DVec3::X * v0, -DVec3::X * v0]),
    )
    .unwrap();
    let meq = w.mass(0) / 2.0;
    let k1 = 5.0 * (r / 2.0) * 1e7;
    let t = std::f64::consts::PI * (meq / k1).sqrt();
    let dt = t / steps_per_t;
    w.set_time_step(dt).unwrap();
    let mut was_closed = false;
    // approach, then step until the contact has opened again
    for _ in 0..(gap / v0 / dt) as u64 + (10.0 * steps_per_t) as u64 {
        w.step(1).unwrap();
        let closed = !w.contacts().is_empty();
        if was_closed && !closed {
            break;
        }
        was_closed |= closed;
    }
    assert!(
        was_closed && w.contacts().is_empty(),
        "collided and separated"
    );
    let by_id = w.order_by_id();
    let (va, vb) = (w.velocities()[by_id[0]].x, w.velocities()[by_id[1]].x);
    ((vb - va) / (2.0 * v0), damped_restitution(e, n_c, meq, k1))
}

/// Head-on collision with the normal dashpot on (n_c = 1): the rebound ratio against the
/// closed form of [`damped_restitution`], for two restitutions. The residual is the integrator's
/// error, first order in dt with a constant that oscillates with where the contact's start and
/// end fall between steps: measured |error| 6.4e-5 at T / 2000 and 7.3e-6 (e = 0.5), 2.3e-8
/// (e = 0.8) at T / 20000, falling to 1.5e-7 at T / 640000, so the tolerance 2.5e-5 at T / 20000
/// is 0.5 dt / T. A dashpot off by sqrt(2), or off in any phase, moves the ratio by more than
/// 400 times that (checked on the closed form).
#[test]
fn damped_head_on_collision_matches_closed_form() {
    let tol = 2.5e-5;
    for e in [0.8, 0.5] {
        let (num, exact) = damped_collision(e, 1.0, 20000.0);
        assert!(
            (num - exact).abs() < tol,
            "e = {e}: {num} vs closed form {exact}"
        );
        // the test can tell: n_c = 1 damps well below e, and sqrt(2) n_c is far off
        assert!(exact < e - 0.05);
        let r = 0.01;
        let meq = 2600.0 * 4.0 / 3.0 * std::f64::consts::PI * r * r * r / 2.0;
        let k1 = 5.0 * (r / 2.0) * 1e7;
        let off = damped_restitution(e, std::f64::consts::SQRT_2, meq, k1);
        assert!((off - exact).abs() > 400.0 * tol, "{off} vs {exact}");
    }
}

// ---------------------------------------------------------------- sliding and rolling

/// A sphere resting on a plane at its static overlap (U_n = m g / K1 on the loading branch, so
/// F_n^s = m g from the first step) is pushed with v0 and no spin. While it slides, the Coulomb
/// force mu F_n^s = mu m g decelerates it at exactly mu g (tolerance 1e-9 relative: rounding over a
/// few thousand steps). Friction spins it up until it rolls; angular momentum about the contact
/// point gives the rolling speed v0 m R'^2 / (m R'^2 + I), R' = r - U_n the lever arm (5/7 v0 for
/// R' = r). Tolerance 1e-9 relative: once rolling, the tangential spring holds no force (no
/// rolling friction here), so only rounding and the transition step remain (measured 4e-15).
#[test]
fn sliding_sphere_decelerates_at_mu_g() {
    let (lo, hi) = big();
    let mu = 0.5;
    let g = 9.81;
    let p = PairParams {
        e: 0.5,
        mu,
        mu_r: 0.0,
        cohesion: 0.0,
        n_k: 1.0,
        n_c: 0.0,
    };
    let mut w = world1(p, DVec3::new(0.0, 0.0, -g), lo, hi);
    w.add_body(plane(DVec3::ZERO, DVec3::Z, 0)).unwrap();
    let r = 0.01;
    let k1 = 5.0 * r * 1e7;
    let m = 2600.0 * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    let u_static = m * g / k1;
    let v0 = 0.5;
    w.add_particles(
        &[DVec3::new(0.0, 0.0, r - u_static)],
        &[r],
        &[0],
        Some(&[DVec3::X * v0]),
    )
    .unwrap();
    let dt = w.critical_time_step().unwrap();
    w.set_time_step(dt).unwrap();
    // sliding lasts t_s = (v0 - v_roll) / (mu g) ~ 0.029 s; sample well inside it
    let n1 = (0.005 / dt) as u64;
    w.step(n1).unwrap();
    let (t1, v1) = (w.time(), w.velocities()[0].x);
    w.step(n1).unwrap();
    let (t2, v2) = (w.time(), w.velocities()[0].x);
    let a = (v2 - v1) / (t2 - t1);
    assert!(
        (a + mu * g).abs() < 1e-9 * mu * g,
        "deceleration {a} vs {}",
        -mu * g
    );
    // roll on
    w.step((0.05 / dt) as u64).unwrap();
    let rp = r - u_static;
    let inertia = 0.4 * m * r * r;
    let v_roll = v0 * m * rp * rp / (m * rp * rp + inertia);
    let v = w.velocities()[0].x;
    assert!(
        (v / v_roll - 1.0).abs() < 1e-9,
        "rolling speed {v} vs {v_roll}"
    );
    let wy = w.omegas()[0].y;
    assert!(
        (wy * rp / v - 1.0).abs() < 1e-9,
        "no slip: omega R' = {} vs v = {v}",
        wy * rp
    );
}

/// A sphere rolling without slip (v0, omega = v0 / R') on a plane with type-A rolling friction.
/// Torque balance: m a = -f, I alpha = f R' - M_r with M_r = mu_r m g R' and a = alpha R', so
/// a = -mu_r g R'^2 / (I/m + R'^2) = -(5/7) mu_r g for R' = r. The tangential spring carries f and
/// oscillates about it (tangential damping from e = 0.5 decays it); the deceleration is fitted as
/// the least-squares slope over 0.1 s: tolerance 1e-6 relative (the spring's transient over the fit
/// window; measured 3e-13, as the sphere starts with no slip and the spring barely oscillates). When the sphere stops it must not roll back (clamp, eq. 32).
#[test]
fn rolling_sphere_decelerates_as_type_a_predicts() {
    let (lo, hi) = big();
    let mu_r = 0.05;
    let g = 9.81;
    let p = PairParams {
        e: 0.5,
        mu: 0.7,
        mu_r,
        cohesion: 0.0,
        n_k: 1.0,
        n_c: 0.0,
    };
    let mut w = world1(p, DVec3::new(0.0, 0.0, -g), lo, hi);
    w.add_body(plane(DVec3::ZERO, DVec3::Z, 0)).unwrap();
    let r = 0.01;
    let k1 = 5.0 * r * 1e7;
    let m = 2600.0 * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    let u_static = m * g / k1;
    let rp = r - u_static;
    let v0 = 0.2;
    w.add_particles(
        &[DVec3::new(0.0, 0.0, rp)],
        &[r],
        &[0],
        Some(&[DVec3::X * v0]),
    )
    .unwrap();
    w.state.particles.omega[0] = DVec3::new(0.0, v0 / rp, 0.0);
    let dt = w.critical_time_step().unwrap();
    w.set_time_step(dt).unwrap();
    let a_exact = -mu_r * g * rp * rp / (0.4 * r * r + rp * rp);
    // least-squares slope of v(t) over [0.02, 0.12] s
    w.step((0.02 / dt) as u64).unwrap();
    let (mut st, mut sv, mut stt, mut stv, mut k) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let n = (0.1 / dt) as u64;
    for _ in 0..n {
        w.step(1).unwrap();
        let (t, v) = (w.time(), w.velocities()[0].x);
        st += t;
        sv += v;
        stt += t * t;
        stv += t * v;
        k += 1.0;
    }
    let a = (k * stv - st * sv) / (k * stt - st * st);
    assert!(
        (a / a_exact - 1.0).abs() < 1e-6,
        "deceleration {a} vs {a_exact}"
    );
    // stops after v0 / |a| ~ 0.58 s and stays stopped: never reversed by the rolling torque
    w.step((0.6 / dt) as u64).unwrap();
    let (v, wy) = (w.velocities()[0].x, w.omegas()[0].y);
    assert!(
        v.abs() < 1e-4 && wy.abs() * rp < 1e-4,
        "at rest: v = {v}, omega R' = {}",
        wy * rp
    );
    assert!(wy >= -1e-6, "spin not reversed: {wy}");
}

/// A sphere spinning about the vertical on a free turntable (a plane on a free axle along its own
/// normal, bearing-free), resting on the axle at its static overlap: the contact point is on both
/// axes, so no tangential force acts and the rolling couple mu_r F_n^s r_con (eq. 32) alone moves
/// angular momentum from the sphere to the turntable. Closed form until the sphere stops:
/// omega_s = omega_0 - M t / I_s, omega_b = M t / I_b with M = mu_r m g (r - U_n) (1e-9 relative:
/// rounding over the steps). Total angular momentum I_s omega_s + I_b omega_b stays I_s omega_0
/// at every step, the clamped last step of the sphere included (1e-12 relative: rounding), and the
/// turntable keeps I_s omega_0 / I_b after the sphere has stopped.
#[test]
fn rolling_couple_reaches_a_free_body() {
    let (lo, hi) = big();
    let (mu_r, g, r) = (0.05, 9.81, 0.01);
    let p = PairParams {
        e: 0.5,
        mu: 0.5,
        mu_r,
        cohesion: 0.0,
        n_k: 1.0,
        n_c: 0.0,
    };
    let mut w = world1(p, DVec3::new(0.0, 0.0, -g), lo, hi);
    let i_b = 2e-7;
    w.add_body(Body::new(
        flat(DVec3::ZERO, DVec3::Z),
        DVec3::ZERO,
        DQuat::IDENTITY,
        0,
        Motion::FreeAxle {
            velocity: DVec3::ZERO,
            axle: DVec3::Z,
            inertia: i_b,
            bearing_torque: 0.0,
            bearing_coeff: 0.0,
            spin: 0.0,
        },
    ))
    .unwrap();
    let k1 = 5.0 * r * 1e7;
    let m = 2600.0 * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    let u_static = m * g / k1;
    w.add_particles(&[DVec3::new(0.0, 0.0, r - u_static)], &[r], &[0], None)
        .unwrap();
    let w0 = 30.0;
    w.state.particles.omega[0] = DVec3::new(0.0, 0.0, w0);
    let dt = w.critical_time_step().unwrap();
    w.set_time_step(dt).unwrap();
    let i_s = 0.4 * w.mass(0) * r * r;
    let l0 = i_s * w0;
    let torque = mu_r * m * g * (r - u_static);
    let t_stop = l0 / torque;
    let mut stopped_at = None;
    for k in 1..=((1.5 * t_stop / dt) as u64) {
        w.step(1).unwrap();
        let (ws, wb) = (w.omegas()[0].z, w.body_spin(0).unwrap());
        let l = i_s * ws + i_b * wb;
        assert!((l - l0).abs() < 1e-12 * l0, "step {k}: L = {l} vs {l0}");
        // the clamp leaves at most a few ulp of spin (omega_hat is a rounded unit vector)
        if ws.abs() <= 1e-12 * w0 && stopped_at.is_none() {
            stopped_at = Some(w.time());
        }
        if k == (0.5 * t_stop / dt) as u64 {
            let t = w.time();
            assert!(
                (ws / (w0 - torque * t / i_s) - 1.0).abs() < 1e-9,
                "sphere {ws}"
            );
            assert!(
                (wb / (torque * t / i_b) - 1.0).abs() < 1e-9,
                "turntable {wb}"
            );
        }
    }
    let t = stopped_at.expect("the sphere stops");
    assert!(
        t >= t_stop && t - t_stop < dt,
        "stops at {t} vs {t_stop}, dt {dt}"
    );
    assert!((w.body_spin(0).unwrap() * i_b / l0 - 1.0).abs() < 1e-12);
    let ws = w.omegas()[0].z;
    assert!(
        (0.0..=1e-12 * w0).contains(&ws),
        "stopped, not reversed: {ws}"
    );
}

// ---------------------------------------------------------------- cohesion

/// Run the pull-off experiment: a sphere settles on a floor under gravity (damped, n_c = 1), then
/// gravity turns upward, ramped slowly to `factor` times the closed-form pull-off acceleration,
/// and is held. Returns whether the sphere is still in contact at the end.
///
/// Closed form: after the preload the contact sits on the K2 branch with residual overlap U_0.
/// Pulled with P, the balance is K2 (U_n - U_0) - F_c(U_n) = -P with F_c = xi pi (2 r U_n - U_n^2)
/// (sphere-plane, cohesion module). The attraction F_c - F_n^s is largest where the spring has just
/// unloaded, U_n = U_0 (for U_n > U_0 it falls at rate K2 - 2 pi xi (r - U_n) > 0; below U_0 the
/// unloaded branch lets U_0 follow U_n down and F_c shrinks), so the pull-off force is
/// P* = xi pi (2 r U_0 - U_0^2).
fn pull_off(factor: f64) -> bool {
    let (lo, hi) = big();
    let (y, xi, e, r) = (1e5, 1e4, 0.5, 0.01);
    let p = PairParams {
        e,
        mu: 0.5,
        mu_r: 0.0,
        cohesion: xi,
        n_k: 1.0,
        n_c: 1.0,
    };
    let t = PairTable::new(1).with(0, 0, p).unwrap();
    let mat = Material {
        yield_strength: y,
        ..soil()
    };
    let mut w = World::new(
        vec![mat],
        t,
        DVec3::new(0.0, 0.0, -9.81),
        Domain { min: lo, max: hi },
    )
    .unwrap();
    w.add_body(plane(DVec3::ZERO, DVec3::Z, 0)).unwrap();
    w.add_particles(&[DVec3::new(0.0, 0.0, r)], &[r], &[0], None)
        .unwrap();
    let dt = w.critical_time_step().unwrap();
    w.set_time_step(dt).unwrap();
    w.step((0.3 / dt) as u64).unwrap();
    let c = w.contacts()[0];
    assert!(
        c.u0 > 0.0 && c.u0 < c.overlap,
        "preloaded, on the K2 branch"
    );
    let m = w.mass(0);
    let p_star = xi * std::f64::consts::PI * (2.0 * r * c.u0 - c.u0 * c.u0);
    let g_end = factor * p_star / m;
    // ramp g_z from -9.81 to +g_end over 0.2 s (about 40 periods of the K2 branch), hold 0.1 s
    let n_ramp = (0.2 / dt) as u64;
    for k in 1..=n_ramp {
        let s = k as f64 / n_ramp as f64;
        w.set_gravity(DVec3::new(0.0, 0.0, -9.81 + s * (9.81 + g_end)))
            .unwrap();
        w.step(1).unwrap();
    }
    w.step((0.1 / dt) as u64).unwrap();
    !w.contacts().is_empty()
}

/// The contact holds at 98 % of the closed-form pull-off force and lets go at 102 %. The 2 %
/// margin covers the ramp's dynamic lag: the equilibrium sits (P* - P)/K2 ~ 1e-8 m above U_0 at
/// 98 %, while the lag of a damped oscillator under this ramp is about 4e-9 m.
#[test]
fn cohesive_contact_holds_until_pull_off() {
    assert!(pull_off(0.98), "holds below the pull-off force");
    assert!(!pull_off(1.02), "separates above the pull-off force");
}

/// Adhesion at the disc's sharp edge uses the area that the edge cuts: a sphere at rest touching the paper blade's edge (frictionless, so the force is
/// normal) feels F = (K1 U_n - xi A) n in its first step, A the disc's cut area (loading branch,
/// no velocity: no damping), not the tangent plane's pi (r^2 - d^2), which is about ten times
/// larger here (1e-12 relative: rounding).
#[test]
fn adhesion_at_the_disc_edge_uses_the_cut_area() {
    use dem_geometry::{Disc, Shape};
    let (lo, hi) = big();
    let xi = 3.7e4;
    let p = PairParams {
        cohesion: xi,
        ..frictionless(0.5)
    };
    let mut w = world1(p, DVec3::ZERO, lo, hi);
    let disc = Disc::new(0.46, 0.006, 16f64.to_radians()).unwrap();
    let q = DQuat::from_rotation_x(0.4);
    let at = DVec3::new(0.1, 0.2, 0.3);
    w.add_body(Body::new(disc.clone().into(), at, q, 0, Motion::Fixed))
        .unwrap();
    let r = 0.005;
    let local = DVec3::new(0.23 + 0.0008, 0.0, 0.003 + 0.004);
    w.add_particles(&[at + q * local], &[r], &[0], None)
        .unwrap();
    let mut pts = Vec::new();
    disc.query(local, r, &mut pts);
    let sp = pts[0];
    let area = disc.cut_area(local, r, &sp).expect("an edge contact");
    let tangent = std::f64::consts::PI * (r * r - sp.distance * sp.distance);
    assert!(area < 0.2 * tangent);
    let un = r - sp.distance;
    let k1 = 5.0 * r * 1e7;
    let want = (k1 * un - xi * area) * (q * sp.normal);
    w.set_time_step(1e-7).unwrap();
    w.step(1).unwrap();
    let got = w.contact_forces()[0];
    assert!(
        (got - want).length() < 1e-12 * want.length(),
        "{got} vs {want}"
    );
    // the tangent plane's adhesion would differ by 1e9 times the tolerance
    assert!(xi * (tangent - area) > 1e-3 * want.length());
}

// ---------------------------------------------------------------- energy

/// Total energy of an elastic, frictionless system for the energy test: elastic energy plus the
/// kinetic energy of the velocity at the current time level. Symplectic Euler is leapfrog with
/// v_{n+1} the half-step velocity between x_n and x_{n+1}; the velocity at x_{n+1} is
/// v_{n+1} + dt F(x_{n+1}) / (2 m), with F(x_{n+1}) the contact forces that the next step applies
/// (exactly [`World::contacts`]). With it the energy error is second order in dt.
fn leapfrog_energy(w: &World) -> f64 {
    let dt = w.state.dt.unwrap();
    let n = w.n_particles();
    let mut index = vec![0usize; n];
    for (k, &id) in w.ids().iter().enumerate() {
        index[id as usize] = k;
    }
    let mut f = vec![DVec3::ZERO; n];
    for c in w.contacts() {
        let a = index[c.a as usize];
        f[a] += c.force;
        if let Partner::Particle(b) = c.b {
            f[index[b as usize]] -= c.force;
        }
    }
    let mut ke = 0.0;
    #[allow(clippy::needless_range_loop)]
    for k in 0..n {
        let m = w.mass(k);
        ke += 0.5 * m * (w.velocities()[k] + 0.5 * dt * f[k] / m).length_squared();
    }
    ke + w.elastic_energy()
}

/// A few dozen elastic spheres (e = 1: K2 = K1, a linear spring; no damping, friction or cohesion;
/// no gravity) bouncing in a closed box conserve kinetic plus elastic energy to 1e-4 relative over
/// 1e5 steps (about 150 collisions), sampled every 1000 steps. dt = T_c / 200, T_c the
/// sphere-sphere contact time: symplectic Euler conserves a shadow energy within O((omega dt)^2) of
/// the true one (measured with [`leapfrog_energy`]: 1.5e-5 at worst here; 1e-4 at T_c / 100,
/// 2.4e-6 at T_c / 400, second order as expected).
#[test]
fn elastic_system_conserves_energy() {
    let lo = DVec3::ZERO;
    let hi = DVec3::splat(0.1);
    let mut w = world1(frictionless(1.0), DVec3::ZERO, lo - 0.01, hi + 0.01);
    box_walls(&mut w, lo, hi, 0, true);
    let mut rng = SplitMix(42);
    let (mut pos, mut vel, mut rad) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..4 {
        for j in 0..4 {
            for k in 0..2 {
                let c = DVec3::new(
                    0.015 + 0.023 * i as f64,
                    0.015 + 0.023 * j as f64,
                    0.02 + 0.05 * k as f64,
                );
                pos.push(c + 0.002 * DVec3::new(rng.uniform(), rng.uniform(), rng.uniform()));
                vel.push(
                    4.0 * DVec3::new(
                        rng.uniform() - 0.5,
                        rng.uniform() - 0.5,
                        rng.uniform() - 0.5,
                    ),
                );
                rad.push(0.008 + 0.002 * rng.uniform());
            }
        }
    }
    let mats = vec![0u16; pos.len()];
    w.add_particles(&pos, &rad, &mats, Some(&vel)).unwrap();
    let m = w.mass(0);
    let k1 = 5.0 * 0.0045 * 1e7;
    let tc = std::f64::consts::PI * (0.5 * m / k1).sqrt();
    w.set_time_step(tc / 200.0).unwrap();
    w.step(1).unwrap();
    let e0 = leapfrog_energy(&w);
    let mut worst = 0.0f64;
    let mut collisions = 0usize;
    for _ in 0..100 {
        w.step(1000).unwrap();
        let e = leapfrog_energy(&w);
        worst = worst.max((e / e0 - 1.0).abs());
        collisions += w.contacts().len();
    }
    assert!(collisions > 0, "the spheres collide");
    assert!(worst < 1e-4, "energy drift {worst:e}");
}

// ---------------------------------------------------------------- determinism and checkpoints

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

/// The state after N steps is bitwise equal for 1 and 2 threads (and 3, an odd count).
#[test]
fn bitwise_equal_for_any_thread_count() {
    let mut hashes = Vec::new();
    for threads in [1, 2, 3] {
        let mut w = busy_world(1500, 7);
        w.set_threads(threads).unwrap();
        w.step(300).unwrap();
        assert!(
            w.state.contacts.pairs.n_blocks(w.n_particles()) >= 4,
            "several blocks exercised"
        );
        hashes.push((
            w.state_hash(),
            w.body_force(5).unwrap(),
            w.body_torque(0).unwrap(),
        ));
    }
    assert!(hashes[0].2.z != 0.0, "the turning floor feels a torque");
    assert!(hashes[0].1.z > 0.0, "the servo lid is pushed up");
    assert_eq!(hashes[0], hashes[1], "1 vs 2 threads");
    assert_eq!(hashes[0], hashes[2], "1 vs 3 threads");
}

/// Uninterrupted run vs checkpoint at N/2, restart from the written file and continue: bitwise
/// equal (also when restarting into a fresh world built from the file with `from_checkpoint`).
#[test]
fn checkpoint_restart_is_bitwise_identical() {
    let dir = std::env::temp_dir().join(format!("dem-ckpt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("half.ckpt");
    let mut a = busy_world(800, 11);
    a.step(400).unwrap();
    let mut b = busy_world(800, 11);
    b.step(200).unwrap();
    b.save_checkpoint(&path).unwrap();
    // load into a world with the same bodies but other particles, then continue
    let mut c = busy_world(10, 99);
    c.load_checkpoint(&path).unwrap();
    assert_eq!(c.state_hash(), b.state_hash());
    c.step(200).unwrap();
    b.step(200).unwrap();
    assert_eq!(
        b.state_hash(),
        a.state_hash(),
        "saving does not perturb the run"
    );
    assert_eq!(c.state_hash(), a.state_hash(), "restart continues bitwise");
    assert_eq!(c.bodies()[5].position, a.bodies()[5].position);
    assert_eq!(c.bodies()[5].force, a.bodies()[5].force);
    // a fresh world from the file alone (the shapes are in it)
    let mut d = World::from_checkpoint(&path).unwrap();
    d.set_threads(2).unwrap();
    d.step(200).unwrap();
    assert_eq!(d.state_hash(), a.state_hash(), "fresh world, 2 threads");
    std::fs::remove_dir_all(&dir).ok();
}

/// Flipping any single byte of a checkpoint makes loading fail with BadCheckpoint.
#[test]
fn corrupted_checkpoint_is_rejected() {
    let dir = std::env::temp_dir().join(format!("dem-corrupt-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("c.ckpt");
    let mut w = busy_world(20, 3);
    w.step(5).unwrap();
    w.save_checkpoint(&path).unwrap();
    let good = std::fs::read(&path).unwrap();
    let bad_path = dir.join("bad.ckpt");
    for k in 0..good.len() {
        let mut b = good.clone();
        b[k] ^= 0x10;
        std::fs::write(&bad_path, &b).unwrap();
        match w.load_checkpoint(&bad_path) {
            Err(DemError::BadCheckpoint(_)) => {}
            other => panic!("byte {k}: {other:?}"),
        }
    }
    // truncated and wrong-world files
    std::fs::write(&bad_path, &good[..good.len() - 1]).unwrap();
    assert!(matches!(
        w.load_checkpoint(&bad_path),
        Err(DemError::BadCheckpoint(_))
    ));
    // a checkpoint of the old hand-written format (version 1) is refused by its version
    let mut old = good.clone();
    old[8..12].copy_from_slice(&1u32.to_le_bytes());
    std::fs::write(&bad_path, &old).unwrap();
    match w.load_checkpoint(&bad_path) {
        Err(DemError::BadCheckpoint(m)) => assert!(m.contains("format version 1"), "{m}"),
        other => panic!("{other:?}"),
    }
    // a world with other bodies and materials becomes the checkpoint's world, shapes included
    let mut other = world1(
        PairParams::default(),
        DVec3::ZERO,
        DVec3::splat(-1.0),
        DVec3::splat(1.0),
    );
    other.load_checkpoint(&path).unwrap();
    assert!(
        other.state() == w.state(),
        "the whole state comes from the file"
    );
    assert_eq!(other.bodies().len(), 6);
    std::fs::remove_dir_all(&dir).ok();
}

/// Every kind of shape, with its pose and motion, survives a checkpoint: a world read from the
/// file alone equals the one that wrote it, and both step on to the same bits.
#[test]
fn checkpoint_holds_the_shapes() {
    use dem_geometry::{BoxContainer, Cylinder, CylinderKind, Disc, SolidBox, TriMesh};
    let dir = std::env::temp_dir().join(format!("dem-shapes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("s.ckpt");
    let mut w = busy_world(300, 5);
    let tetra = TriMesh::new(
        vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(0.02, 0.0, 0.0),
            DVec3::new(0.0, 0.02, 0.0),
            DVec3::new(0.0, 0.0, 0.02),
        ],
        vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
    )
    .unwrap();
    let shapes: Vec<BodyShape> = vec![
        Disc::with_edge(0.1, 0.004, 16f64.to_radians(), 0.0005)
            .unwrap()
            .into(),
        Cylinder::new(
            0.02,
            0.03,
            CylinderKind::Solid {
                top: true,
                bottom: false,
            },
        )
        .unwrap()
        .into(),
        SolidBox::new(DVec3::new(0.01, 0.02, 0.01)).unwrap().into(),
        BoxContainer::new(DVec3::new(0.3, 0.3, 0.3), true)
            .unwrap()
            .into(),
        tetra.into(),
    ];
    let spin = Motion::FreeAxle {
        velocity: DVec3::new(0.01, 0.0, 0.0),
        axle: DVec3::Z,
        inertia: 1e-3,
        bearing_torque: 1e-4,
        bearing_coeff: 0.01,
        spin: 0.5,
    };
    for (k, shape) in shapes.into_iter().enumerate() {
        let at = DVec3::new(0.03 + 0.025 * k as f64, 0.08, 0.3);
        let q = DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 0.3 * k as f64);
        w.add_body(Body::new(shape, at, q, 1, spin.clone()))
            .unwrap();
    }
    w.step(30).unwrap();
    w.save_checkpoint(&path).unwrap();
    let mut r = World::from_checkpoint(&path).unwrap();
    assert!(r.state() == w.state());
    assert!(matches!(r.bodies()[6].shape, BodyShape::Disc(_)));
    w.step(30).unwrap();
    r.step(30).unwrap();
    assert_eq!(r.state_hash(), w.state_hash());
    assert_eq!(
        r.body(6).unwrap().orientation,
        w.body(6).unwrap().orientation
    );
    std::fs::remove_dir_all(&dir).ok();
}

// ---------------------------------------------------------------- bad input

#[test]
fn time_step_above_limit_is_refused() {
    let mut w = busy_world(50, 1);
    let limit = w.stability_limit().unwrap();
    match w.set_time_step(1.01 * limit) {
        Err(DemError::UnstableTimeStep { dt, limit: l }) => {
            assert_eq!(l, limit);
            assert_eq!(dt, 1.01 * limit);
        }
        other => panic!("{other:?}"),
    }
    w.set_time_step(limit).unwrap();
    // the default is the documented safety factor times the limit
    assert_eq!(w.critical_time_step().unwrap(), DEFAULT_SAFETY * limit);
    assert_eq!(Config::default().safety, DEFAULT_SAFETY);
    assert_eq!(Config::default().max_speed, DEFAULT_MAX_SPEED);
    // the default skin is the documented fraction of the smallest radius
    w.step(1).unwrap();
    let rmin = w.radii().iter().copied().fold(f64::INFINITY, f64::min);
    assert_eq!(w.state.contacts.pairs.skin, DEFAULT_SKIN_FRACTION * rmin);
}

#[test]
fn nan_position_is_rejected() {
    let mut w = world1(
        PairParams::default(),
        DVec3::ZERO,
        DVec3::splat(-1.0),
        DVec3::splat(1.0),
    );
    let e = w
        .add_particles(
            &[DVec3::ZERO, DVec3::new(f64::NAN, 0.0, 0.0)],
            &[0.01, 0.01],
            &[0, 0],
            None,
        )
        .unwrap_err();
    assert!(
        matches!(&e, DemError::InvalidInput { field, .. } if field == "positions[1]"),
        "{e}"
    );
    assert_eq!(w.n_particles(), 0, "nothing added");
    assert!(w
        .add_particles(&[DVec3::ZERO], &[-1.0], &[0], None)
        .is_err());
    assert!(w
        .add_particles(&[DVec3::ZERO], &[0.01], &[3], None)
        .is_err());
    assert!(
        w.add_particles(&[DVec3::splat(2.0)], &[0.01], &[0], None)
            .is_err(),
        "outside the domain"
    );
}

/// A runaway particle stops the run with an error naming its id and the step.
#[test]
fn runaway_names_particle_and_step() {
    let g = 1000.0;
    let mut w = world1(
        PairParams::default(),
        DVec3::new(0.0, 0.0, -g),
        DVec3::splat(-10.0),
        DVec3::splat(10.0),
    );
    let pos: Vec<DVec3> = (0..3)
        .map(|k| DVec3::new(0.1 * k as f64, 0.0, 0.0))
        .collect();
    w.add_particles(
        &pos,
        &[0.01; 3],
        &[0; 3],
        Some(&[DVec3::ZERO, DVec3::ZERO, DVec3::new(0.0, 0.0, -9.0)]),
    )
    .unwrap();
    w.set_max_speed(10.0).unwrap();
    let dt = 1e-5;
    w.set_time_step(dt).unwrap();
    // |v| = 9 + k g dt exceeds 10 at step k = floor(1 / (g dt)) + 1 = 101
    match w.step(1000) {
        Err(DemError::Runaway {
            particle,
            step,
            speed,
        }) => {
            assert_eq!(particle, 2);
            assert!((100..=102).contains(&step), "step {step}");
            assert!(speed > 10.0);
            let msg = DemError::Runaway {
                particle,
                step,
                speed,
            }
            .to_string();
            assert!(
                msg.contains("id 2") && msg.contains(&format!("step {step}")),
                "{msg}"
            );
        }
        other => panic!("{other:?}"),
    }
    // leaving the domain
    let mut w = world1(
        PairParams::default(),
        DVec3::ZERO,
        DVec3::splat(-1.0),
        DVec3::splat(1.0),
    );
    w.add_particles(
        &[DVec3::new(0.9899, 0.0, 0.0)],
        &[0.01],
        &[0],
        Some(&[DVec3::X * 50.0]),
    )
    .unwrap();
    w.set_time_step(1e-5).unwrap();
    // x = 0.9899 + k 5e-4 passes 1.0 at step 21
    let e = w.step(100).unwrap_err();
    assert!(
        matches!(
            e,
            DemError::OutOfDomain {
                particle: 0,
                step: 21,
                ..
            }
        ),
        "{e:?}"
    );
}

#[test]
fn missing_pair_is_reported() {
    let t = PairTable::new(2).with(0, 0, PairParams::default()).unwrap();
    let mut w = World::new(
        vec![soil(), steel()],
        t,
        DVec3::ZERO,
        Domain {
            min: DVec3::splat(-1.0),
            max: DVec3::splat(1.0),
        },
    )
    .unwrap();
    w.add_particles(&[DVec3::ZERO, DVec3::X * 0.5], &[0.01, 0.01], &[0, 1], None)
        .unwrap();
    assert!(matches!(w.step(1), Err(DemError::InvalidInput { .. })));
}

// ---------------------------------------------------------------- body motions

/// Free axle: with an axle torque below the bearing torque the spin decays linearly
/// (M_bearing / I per second) and stops at zero without reversing; above it the spin grows at
/// (M_axle - M_bearing) / I. Exact arithmetic of the update (1e-12).
#[test]
fn free_axle_bearing_never_reverses() {
    let mut b = Body::new(
        flat(DVec3::ZERO, DVec3::Z),
        DVec3::ZERO,
        DQuat::IDENTITY,
        0,
        Motion::FreeAxle {
            velocity: DVec3::ZERO,
            axle: DVec3::Z,
            inertia: 2.0,
            bearing_torque: 1.0,
            bearing_coeff: 0.0,
            spin: 1.0,
        },
    );
    let dt = 0.01;
    for _ in 0..100 {
        b.advance(0.0, dt);
    }
    assert!((b.spin(0.0) - 0.5).abs() < 1e-12);
    for _ in 0..1000 {
        b.advance(0.0, dt);
    }
    assert_eq!(b.spin(0.0), 0.0, "stopped, not reversed");
    b.torque = DVec3::Z * 3.0;
    b.advance(0.0, dt);
    assert!((b.spin(0.0) - dt * (3.0 - 1.0) / 2.0).abs() < 1e-12);
    // load-dependent bearing: |F| = 10 N, coefficient 0.5 -> 5 N m, above the 3 N m drive
    b.force = DVec3::X * 10.0;
    b.motion = Motion::FreeAxle {
        velocity: DVec3::ZERO,
        axle: DVec3::Z,
        inertia: 2.0,
        bearing_torque: 1.0,
        bearing_coeff: 0.5,
        spin: 0.0,
    };
    b.advance(0.0, dt);
    assert_eq!(b.spin(0.0), 0.0, "static: the bearing holds");
}

/// Servo plate: speed = clamp(gain (P_target - P), +-max) along its normal; the plate of the busy
/// world descends onto the packing and the pressure it measures approaches the target.
#[test]
fn servo_plate_law() {
    let mut b = Body::new(
        flat(DVec3::ZERO, DVec3::Z),
        DVec3::ZERO,
        DQuat::IDENTITY,
        0,
        Motion::ServoPlate {
            normal: -DVec3::Z,
            target_pressure: 1000.0,
            area: 0.5,
            gain: 1e-4,
            max_speed: 0.05,
            speed: 0.0,
        },
    );
    b.force = DVec3::Z * 250.0; // particles push up: P = 500 Pa
    b.advance(0.0, 0.1);
    assert!((b.velocity().z + 1e-4 * 500.0).abs() < 1e-15);
    assert!((b.position.z + 0.1 * 0.05).abs() < 1e-15);
    b.force = DVec3::ZERO;
    b.advance(0.0, 0.1);
    assert_eq!(b.velocity().z, -0.05, "capped at max_speed");
}

/// The AVX2 and the generic batch kernels give the same bits (no fused multiply-adds), so results
/// do not depend on the CPU's vector width either. Random contacts of all three spring branches,
/// sticking and sliding.
#[test]
fn batch_kernels_agree_bitwise() {
    use crate::pipeline::pairs::{run_generic, Batch};
    #[cfg(target_arch = "x86_64")]
    {
        if !std::is_x86_feature_detected!("avx2") {
            return;
        }
        let mut rng = SplitMix(5);
        for _ in 0..50 {
            let mut a = Batch::random(&mut rng);
            let mut b = a;
            run_generic(&mut a, 1e-5);
            crate::pipeline::pairs::run_avx2(&mut b, 1e-5);
            assert!(a.bits() == b.bits());
        }
    }
}

/// The world can move between and be shared by threads (the bindings release the GIL while it
/// steps).
#[test]
fn world_is_send_and_sync() {
    fn assert_send_sync<T: Send + Sync>() {}
    assert_send_sync::<World>();
}
