//! Body motion laws, the batch kernels, thread safety.
use super::*;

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
