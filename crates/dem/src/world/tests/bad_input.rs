//! Bad input: each refused with the field named.
use super::*;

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
