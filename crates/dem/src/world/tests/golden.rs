//! Golden per-particle forces of a small random packing with cohesion, friction and rolling on.
//!
//! The file `crates/dem/tests/golden/forces.txt` holds, per particle by id, the contact force,
//! the contact torque and the rolling-torque magnitude after 20 steps (few enough that rounding differences, which grow
//! from step to step in a packing, stay far below the tolerance). Each value is compared to
//! 1e-12 relative to the larger of its own magnitude and the largest magnitude of its kind in the
//! file (differences of nearly cancelling sums are judged against the scale of the forces, not of
//! their tiny remainder). The values are written with Rust's shortest round-trip formatting, so
//! this machine reproduces them exactly; the tolerance leaves room for other compilers.
//!
//! Regenerate (only after a deliberate change of the physics): `DEM_BLESS=1 cargo test --release
//! -p dem golden`.
use super::*;

fn golden_world() -> World {
    let lo = DVec3::ZERO;
    let hi = DVec3::new(0.06, 0.06, 0.1);
    let p = PairParams {
        e: 0.2,
        mu: 0.7,
        mu_r: 0.28,
        cohesion: 9000.0,
        n_k: 1.0,
        n_c: 0.5,
    };
    let q = PairParams {
        e: 0.2,
        mu: 0.5,
        mu_r: 0.05,
        cohesion: 3700.0,
        n_k: 1.0,
        n_c: 0.5,
    };
    let mut w = soil_in_steel_box(p, q, 2e5, lo, hi);
    let mut rng = SplitMix(2023);
    let (mut pos, mut rad, mut vel) = (Vec::new(), Vec::new(), Vec::new());
    // a jittered lattice of spacing 9.5 mm with radii 4.5-5.5 mm: many overlaps from the start
    for k in 0..3 {
        for j in 0..5 {
            for i in 0..5 {
                let c = DVec3::new(
                    0.011 + 0.0095 * i as f64,
                    0.011 + 0.0095 * j as f64,
                    0.005 + 0.0095 * k as f64,
                );
                pos.push(
                    c + 0.001
                        * DVec3::new(
                            rng.uniform() - 0.5,
                            rng.uniform() - 0.5,
                            rng.uniform() - 0.5,
                        ),
                );
                rad.push(0.0045 + 0.001 * rng.uniform());
                vel.push(
                    0.05 * DVec3::new(
                        rng.uniform() - 0.5,
                        rng.uniform() - 0.5,
                        rng.uniform() - 0.5,
                    ),
                );
            }
        }
    }
    let n = pos.len();
    w.add_particles(&pos, &rad, &vec![0; n], Some(&vel))
        .unwrap();
    for k in 0..n {
        w.state.particles.omega[k] = 20.0
            * DVec3::new(
                rng.uniform() - 0.5,
                rng.uniform() - 0.5,
                rng.uniform() - 0.5,
            );
    }
    let dt = w.critical_time_step().unwrap();
    w.set_time_step(dt).unwrap();
    w
}

fn table(w: &World) -> Vec<[f64; 7]> {
    w.order_by_id()
        .into_iter()
        .map(|k| {
            let (f, t, q) = (
                w.contact_forces()[k],
                w.contact_torques()[k],
                w.rolling_torques()[k],
            );
            [f.x, f.y, f.z, t.x, t.y, t.z, q]
        })
        .collect()
}

#[test]
fn golden_forces() {
    let mut w = golden_world();
    w.step(20).unwrap();
    check_against_golden(&w);
}

/// With nothing frozen the engine is the same as before frozen particles existed: the golden
/// forces again after the flags were set (all false), and the same bits as a world that never
/// heard of them.
#[test]
fn golden_forces_with_nothing_frozen() {
    let mut w = golden_world();
    let n = w.n_particles();
    assert_eq!(w.set_frozen(&vec![false; n]).unwrap(), 0);
    w.step(20).unwrap();
    check_against_golden(&w);
    assert_eq!(w.state_hash(), {
        let mut v = golden_world();
        v.step(20).unwrap();
        v.state_hash()
    });
}

fn check_against_golden(w: &World) {
    let rows = table(w);
    let n_contacts = w.contacts().len();
    assert!(
        n_contacts > rows.len(),
        "a packing with many contacts ({n_contacts})"
    );
    assert!(rows.iter().any(|r| r[6] > 0.0), "rolling friction acts");
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/forces.txt");
    if std::env::var("DEM_BLESS").is_ok_and(|v| v == "1") {
        let mut s = String::from(
            "# id fx fy fz [N] tx ty tz [N m] rolling [N m]; see src/world/tests/golden.rs\n",
        );
        for (id, r) in rows.iter().enumerate() {
            s += &format!(
                "{id} {:e} {:e} {:e} {:e} {:e} {:e} {:e}\n",
                r[0], r[1], r[2], r[3], r[4], r[5], r[6]
            );
        }
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, s).unwrap();
        return;
    }
    let text = std::fs::read_to_string(&path).expect("golden file missing: run with DEM_BLESS=1");
    let want: Vec<[f64; 7]> = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| {
            let v: Vec<f64> = l
                .split_whitespace()
                .skip(1)
                .map(|x| x.parse().unwrap())
                .collect();
            [v[0], v[1], v[2], v[3], v[4], v[5], v[6]]
        })
        .collect();
    assert_eq!(want.len(), rows.len());
    // scale per kind: forces, torques, rolling
    let kind = |c: usize| {
        if c < 3 {
            0
        } else if c < 6 {
            1
        } else {
            2
        }
    };
    let mut scale = [0.0f64; 3];
    for r in &want {
        for c in 0..7 {
            scale[kind(c)] = scale[kind(c)].max(r[c].abs());
        }
    }
    for (id, (a, b)) in rows.iter().zip(&want).enumerate() {
        for c in 0..7 {
            let tol = 1e-12 * b[c].abs().max(scale[kind(c)]);
            assert!(
                (a[c] - b[c]).abs() <= tol,
                "particle {id} column {c}: {} vs golden {}",
                a[c],
                b[c]
            );
        }
    }
}

/// The same packing's forces do not depend on the thread count (also covered by the hash test).
#[test]
fn golden_forces_two_threads() {
    let mut a = golden_world();
    a.step(200).unwrap();
    let mut b = golden_world();
    b.set_threads(2).unwrap();
    b.step(200).unwrap();
    assert_eq!(table(&a), table(&b));
}
