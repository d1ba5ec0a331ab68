//! Periodic boundaries along x and y: minimum images across the seams, wrapped positions, the
//! same force across a seam as inside, momentum conserved, determinism kept.
use super::*;

/// A pair straddling the x seam, one straddling the y seam and one across the corner each give
/// the forces of the same pair inside the box. The positions are dyadic, so the nearest-image
/// separation of a seam pair equals the inside pair's to the bit; what may differ is which
/// particle of a pair is row i of the list (the arithmetic of i - j against j - i), hence 1e-12
/// relative to the largest force or torque of the set (rounding).
#[test]
fn a_pair_across_the_seam_feels_the_same_force_as_inside() {
    let mut w = world1(sticky(), DVec3::ZERO, DVec3::ZERO, DVec3::ONE);
    w.set_periodic(true, true);
    let q = 1.0 / 256.0;
    let (r, rc) = (0.008, 0.012);
    // (seam pair, inside pair) with the same separation, velocities and spins
    let pairs = [
        (
            [
                DVec3::new(q, 0.25, 0.5),
                DVec3::new(1.0 - 3.0 * q, 0.25, 0.5),
            ],
            [
                DVec3::new(0.5, 0.375, 0.5),
                DVec3::new(0.5 - 4.0 * q, 0.375, 0.5),
            ],
            r,
        ),
        (
            [
                DVec3::new(0.25, q, 0.25),
                DVec3::new(0.25, 1.0 - 3.0 * q, 0.25),
            ],
            [
                DVec3::new(0.75, 0.5, 0.25),
                DVec3::new(0.75, 0.5 - 4.0 * q, 0.25),
            ],
            r,
        ),
        (
            [
                DVec3::new(q, q, 0.8),
                DVec3::new(1.0 - 3.0 * q, 1.0 - 3.0 * q, 0.8),
            ],
            [
                DVec3::new(0.5, 0.75, 0.8),
                DVec3::new(0.5 - 4.0 * q, 0.75 - 4.0 * q, 0.8),
            ],
            rc,
        ),
    ];
    let (va, vb) = (DVec3::new(-0.02, 0.01, 0.03), DVec3::new(0.01, -0.02, 0.0));
    let (wa, wb) = (DVec3::new(3.0, -1.0, 2.0), DVec3::new(-2.0, 0.5, 1.0));
    let mut ids = Vec::new();
    for (seam, inside, rad) in &pairs {
        for set in [seam, inside] {
            let got = w
                .add_particles(&set[..], &[*rad, *rad], &[0, 0], Some(&[va, vb]))
                .unwrap();
            ids.push(got);
        }
    }
    for (k, &id) in ids.iter().flatten().enumerate() {
        w.state.particles.omega[id as usize] = if k % 2 == 0 { wa } else { wb };
    }
    let dt = w.critical_time_step().unwrap();
    w.set_time_step(dt).unwrap();
    w.step(1).unwrap();
    assert_eq!(w.contacts().len(), 6, "one contact per pair");
    let order = w.order_by_id();
    let row = |id: u32| {
        let k = order[id as usize];
        (
            w.contact_forces()[k],
            w.contact_torques()[k],
            w.rolling_torques()[k],
        )
    };
    let scale = ids
        .iter()
        .flatten()
        .map(|&id| {
            let (f, t, _) = row(id);
            f.length().max(t.length() * 1e3)
        })
        .fold(0.0, f64::max);
    for p in 0..3 {
        let (seam, inside) = (&ids[2 * p], &ids[2 * p + 1]);
        for k in 0..2 {
            let (a, b) = (row(seam[k]), row(inside[k]));
            assert!(a.0.length() > 0.0, "pair {p} in contact across the seam");
            assert!(
                (a.0 - b.0).length() <= 1e-12 * scale,
                "pair {p}: {a:?} vs {b:?}"
            );
            assert!(
                (a.1 - b.1).length() * 1e3 <= 1e-12 * scale,
                "pair {p}: {a:?} vs {b:?}"
            );
            assert!((a.2 - b.2).abs() * 1e3 <= 1e-12 * scale);
        }
    }
}

/// A gas of cohesive, frictional, rolling-resistant spheres in a box periodic along x and y
/// (no bodies, no gravity), drifting across the seams.
pub(crate) fn periodic_gas(n: usize, seed: u64) -> World {
    let l = 0.12;
    let mut w = world1(
        sticky(),
        DVec3::ZERO,
        DVec3::new(0.0, 0.0, -0.1),
        DVec3::new(l, l, 0.3),
    );
    w.set_periodic(true, true);
    let mut rng = SplitMix(seed);
    let (mut pos, mut rad, mut vel) = (Vec::new(), Vec::new(), Vec::new());
    let a = 0.0105;
    'fill: for k in 0.. {
        for j in 0..11 {
            for i in 0..11 {
                if pos.len() == n {
                    break 'fill;
                }
                let c = DVec3::new(
                    0.005 + a * i as f64,
                    0.005 + a * j as f64,
                    0.03 + a * k as f64,
                );
                pos.push(c + 0.001 * DVec3::new(rng.uniform(), rng.uniform(), rng.uniform()));
                rad.push(0.0045 + 0.0008 * rng.uniform());
                let u = DVec3::new(rng.uniform(), rng.uniform(), rng.uniform()) - 0.5;
                vel.push(DVec3::new(5.0, 3.0, 0.0) + 0.6 * u);
            }
        }
    }
    w.add_particles(&pos, &rad, &vec![0; n], Some(&vel))
        .unwrap();
    let dt = w.critical_time_step().unwrap();
    w.set_time_step(dt).unwrap();
    w
}

fn momentum(w: &World) -> (DVec3, f64) {
    (0..w.n_particles()).fold((DVec3::ZERO, 0.0), |(p, s), k| {
        let m = w.mass(k);
        (
            p + m * w.velocities()[k],
            s + m * w.velocities()[k].length(),
        )
    })
}

/// The periodic gas over 3000 steps: total momentum stays what it was (pair forces are equal and
/// opposite, across the seams as inside; tolerance 1e-12 of sum m |v| for rounding, measured
/// 1.7e-15), particles wrap instead of leaving (hundreds of crossings), and over a thousand of
/// the contacts seen are across a seam.
#[test]
fn momentum_is_conserved_across_the_seams() {
    let mut w = periodic_gas(600, 3);
    let (p0, scale) = momentum(&w);
    let l = 0.12;
    let (mut wraps, mut seam_contacts, mut contacts) = (0usize, 0usize, 0usize);
    let mut worst = 0.0f64;
    let by_id =
        |w: &World| -> Vec<DVec3> { w.order_by_id().iter().map(|&k| w.positions()[k]).collect() };
    let mut before = by_id(&w);
    for _ in 0..60 {
        w.step(50).unwrap();
        let now = by_id(&w);
        wraps += before
            .iter()
            .zip(&now)
            .filter(|(a, b)| (a.x - b.x).abs() > l / 2.0 || (a.y - b.y).abs() > l / 2.0)
            .count();
        before = now;
        let order = w.order_by_id();
        for c in w.contacts() {
            if let Partner::Particle(b) = c.b {
                contacts += 1;
                let d = w.positions()[order[c.a as usize]] - w.positions()[order[b as usize]];
                if d.x.abs() > l / 2.0 || d.y.abs() > l / 2.0 {
                    seam_contacts += 1;
                }
            }
        }
        let (p, _) = momentum(&w);
        worst = worst.max((p - p0).length() / scale);
        assert!((p - p0).length() < 1e-12 * scale, "momentum {p} vs {p0}");
        for x in w.positions() {
            assert!(
                x.x >= 0.0 && x.x < l && x.y >= 0.0 && x.y < l,
                "wrapped: {x}"
            );
        }
    }
    let _ = worst;
    assert!(wraps > 300, "the gas crosses the seams ({wraps} crossings)");
    assert!(
        seam_contacts > 500,
        "{seam_contacts} of {contacts} contacts across"
    );
}

/// Periodic runs are bitwise the same for 1, 2 and 3 threads and after a restart, with more than
/// one block (the slow axis of the sorted order is z, the non-periodic one).
#[test]
fn periodic_runs_are_deterministic_and_restart_bitwise() {
    let dir = std::env::temp_dir().join(format!("dem-periodic-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("p.ckpt");
    let run = |threads: usize, restart: bool| {
        let mut w = periodic_gas(1300, 8);
        w.set_threads(threads).unwrap();
        w.step(300).unwrap();
        if restart {
            w.save_checkpoint(&path).unwrap();
            w = World::from_checkpoint(&path).unwrap();
            w.set_threads(threads).unwrap();
            assert_eq!(w.periodic(), (true, true));
        }
        w.step(300).unwrap();
        assert!(w.state.contacts.pairs.n_blocks(w.n_particles()) >= 2);
        w.state_hash()
    };
    let one = run(1, false);
    assert_eq!(one, run(2, false), "1 vs 2 threads");
    assert_eq!(one, run(3, false), "1 vs 3 threads");
    assert_eq!(one, run(2, true), "restart");
    std::fs::remove_dir_all(&dir).ok();
}

/// A period too short for three neighbour cells is refused with the axis named; a particle
/// leaving a periodic face re-enters, while z still bounds the domain.
#[test]
fn periodic_bad_input_and_wrapping() {
    let mut w = world1(
        sticky(),
        DVec3::ZERO,
        DVec3::ZERO,
        DVec3::new(0.05, 1.0, 1.0),
    );
    w.add_particles(
        &[DVec3::new(0.02, 0.5, 0.5)],
        &[0.01],
        &[0],
        Some(&[DVec3::X * 5.0]),
    )
    .unwrap();
    w.set_periodic(true, false);
    w.set_time_step(1e-5).unwrap();
    match w.step(1) {
        Err(DemError::InvalidInput { field, .. }) => {
            assert_eq!(field, "domain length along periodic x")
        }
        other => panic!("{other:?}"),
    }
    let mut w = world1(
        sticky(),
        DVec3::ZERO,
        DVec3::ZERO,
        DVec3::new(0.1, 1.0, 1.0),
    );
    w.add_particles(
        &[DVec3::new(0.0999, 0.5, 0.5)],
        &[0.01],
        &[0],
        Some(&[DVec3::X * 5.0]),
    )
    .unwrap();
    w.set_periodic(true, false);
    w.set_time_step(1e-5).unwrap();
    w.step(10).unwrap();
    // 10 steps of 5e-5 m: from 0.0999 across x = 0.1 to 0.0004 (1e-15: rounding)
    assert!((w.positions()[0].x - (0.0999 + 5e-4 - 0.1)).abs() < 1e-15);
    w.state.particles.vel[0] = DVec3::Z * 5.0;
    w.state.particles.pos[0].z = 0.9999;
    assert!(matches!(w.step(10), Err(DemError::OutOfDomain { .. })));
}
