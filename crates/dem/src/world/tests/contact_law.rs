//! The contact law in the step against closed forms: restitution (undamped and damped),
//! sliding and rolling, cohesion, energy.
use super::*;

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
