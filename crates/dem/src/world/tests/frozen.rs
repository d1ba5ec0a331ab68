//! Frozen particles: not integrated, pushing with the full contact law and history, their
//! contacts among themselves and with fixed bodies dormant, everything deterministic and in the
//! checkpoint.
use super::*;

/// The busy world with every body fixed (floor and lid stop), so that time itself changes nothing.
fn still_box(n: usize, seed: u64) -> World {
    let mut w = busy_world(n, seed);
    w.set_body_motion(0, Motion::Fixed).unwrap();
    w.set_body_motion(5, Motion::Fixed).unwrap();
    w
}

/// Indices (current order) of the particles below height `z`.
fn below(w: &World, z: f64) -> Vec<bool> {
    w.positions().iter().map(|x| x.z < z).collect()
}

fn frozen_frozen_pairs_in_list(w: &World) -> usize {
    let nl = &w.state.contacts.pairs;
    let f = w.frozen();
    (0..w.n_particles())
        .map(|i| {
            nl.j[nl.offsets[i] as usize..nl.offsets[i + 1] as usize]
                .iter()
                .filter(|&&j| f[i] && f[(j & crate::state::contacts::PAIR_INDEX) as usize])
                .count()
        })
        .sum()
}

/// A sphere thrown at a frozen sphere (undamped, frictionless, no gravity) rebounds as from an
/// immovable obstacle: speed ratio e = sqrt(K1/K2) (1e-6: the step argument of the restitution
/// tests, dt = T_c / 20000 with the active sphere's mass), the frozen sphere's position and
/// velocity do not change by a bit, and it feels the contact force while it lasts.
#[test]
fn frozen_sphere_is_an_obstacle_with_the_full_contact_law() {
    let e = 0.5;
    let (lo, hi) = big();
    let mut w = world1(frictionless(e), DVec3::ZERO, lo, hi);
    let (r, v0) = (0.01, 0.2);
    w.add_particles(
        &[DVec3::new(-r - 1e-4, 0.0, 0.0), DVec3::new(r, 0.0, 0.0)],
        &[r, r],
        &[0, 0],
        Some(&[DVec3::X * v0, DVec3::new(0.3, 0.1, 0.0)]),
    )
    .unwrap();
    let id_frozen = 1;
    let mask: Vec<bool> = w.ids().iter().map(|&id| id == id_frozen).collect();
    assert_eq!(w.set_frozen(&mask).unwrap(), 1);
    let k = w.ids().iter().position(|&id| id == id_frozen).unwrap();
    assert_eq!(w.velocities()[k], DVec3::ZERO, "freezing stops it");
    let x_frozen = w.positions()[k];
    let m = w.mass(0);
    let k1 = 5.0 * (r / 2.0) * 1e7;
    let tc = std::f64::consts::PI * ((m / k1).sqrt() + (m * e * e / k1).sqrt());
    w.set_time_step(tc / 20000.0).unwrap();
    let mut pushed = false;
    for _ in 0..((1e-4 / v0) / w.time_step().unwrap()) as u64 + 3 * 20000 {
        w.step(1).unwrap();
        let k = w.ids().iter().position(|&id| id == id_frozen).unwrap();
        pushed |= w.contact_forces()[k].x > 0.0;
        assert_eq!(w.positions()[k], x_frozen);
        assert_eq!(w.velocities()[k], DVec3::ZERO);
    }
    assert!(pushed, "the frozen sphere feels the contact");
    let a = w.ids().iter().position(|&id| id != id_frozen).unwrap();
    let ratio = -w.velocities()[a].x / v0;
    assert!((ratio - e).abs() < 1e-6, "rebound {ratio} vs e = {e}");
}

/// In a packing whose lower part is frozen the neighbour list holds no pair of two frozen
/// particles, frozen particles stay where they are while the others move, and their contacts are
/// still reported (dormant); with every particle frozen no pair is searched at all.
#[test]
fn frozen_pairs_are_neither_searched_nor_computed() {
    let mut w = still_box(1500, 4);
    w.step(100).unwrap();
    let contacts_before = w.contacts().len();
    let mask = below(&w, 0.03);
    let nf = w.set_frozen(&mask).unwrap();
    assert!(nf > 300 && nf < 1200, "{nf} frozen");
    let frozen_pos: Vec<(u32, DVec3)> = (0..w.n_particles())
        .filter(|&k| mask[k])
        .map(|k| (w.ids()[k], w.positions()[k]))
        .collect();
    w.step(1).unwrap();
    assert_eq!(frozen_frozen_pairs_in_list(&w), 0);
    assert!(!w.state.contacts.dormant_pairs.is_empty());
    assert!(
        !w.state.contacts.dormant_bodies.is_empty(),
        "the floor's contacts sleep"
    );
    // one step later every contact is still reported, dormant ones included (the count can
    // change by the few contacts that the active particles' one step opened or closed)
    let diff = (w.contacts().len() as f64 - contacts_before as f64).abs();
    assert!(
        diff < 0.01 * contacts_before as f64,
        "{} vs {contacts_before}",
        w.contacts().len()
    );
    w.step(200).unwrap();
    let order = w.order_by_id();
    for (id, x) in &frozen_pos {
        assert_eq!(
            w.positions()[order[*id as usize]],
            *x,
            "frozen particle {id} moved"
        );
    }
    assert!(w.kinetic_energy() > 0.0, "the others move");
    // everything frozen: nothing to search
    let n = w.n_particles();
    w.set_frozen(&vec![true; n]).unwrap();
    w.step(1).unwrap();
    assert_eq!(w.state.contacts.pairs.j.len(), 0);
    assert_eq!(
        w.state.contacts.bodies.len(),
        0,
        "no frozen-fixed body candidates"
    );
    assert_eq!(w.kinetic_energy(), 0.0);
}

/// Freezing every particle for a while and waking them is a pause: the run then continues
/// bitwise like one whose velocities were set to zero at the moment of freezing (both rebuild
/// their lists there), so every contact's history slept and woke intact, through a checkpoint
/// written while frozen too.
#[test]
fn freeze_and_wake_is_a_pause() {
    let dir = std::env::temp_dir().join(format!("dem-frozen-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut a = still_box(800, 9);
    a.step(400).unwrap();
    let mut b = still_box(800, 9);
    b.step(400).unwrap();
    assert_eq!(a.state_hash(), b.state_hash());
    // a: stop every particle, rebuild at the next step
    let n = a.n_particles();
    a.state
        .particles
        .vel
        .iter_mut()
        .for_each(|v| *v = DVec3::ZERO);
    a.state
        .particles
        .omega
        .iter_mut()
        .for_each(|v| *v = DVec3::ZERO);
    a.state.contacts.stale = true;
    // b: freeze, wait, save and load while frozen, wake
    b.set_frozen(&vec![true; n]).unwrap();
    b.step(40).unwrap();
    // (hundreds of contacts of the falling packing, and those with the walls, sleep)
    assert!(b.state.contacts.dormant_pairs.len() > 300);
    assert!(b.state.contacts.dormant_bodies.len() > 100);
    let path = dir.join("frozen.ckpt");
    b.save_checkpoint(&path).unwrap();
    let mut b = World::from_checkpoint(&path).unwrap();
    b.step(10).unwrap();
    b.set_frozen(&vec![false; n]).unwrap();
    a.step(200).unwrap();
    b.step(200).unwrap();
    assert!(a.kinetic_energy() > 0.0);
    assert_eq!(a.state_hash(), b.state_hash());
    assert_eq!(a.body_force(0).unwrap(), b.body_force(0).unwrap());
    assert!(
        b.state.contacts.dormant_pairs.is_empty() && b.state.contacts.dormant_bodies.is_empty()
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// A frozen sphere pushes on a moving body with the full law and history: a plane driven into it
/// at constant speed feels K1 U_n on loading; driven back, the spring unloads on K2 from the
/// residual overlap U_0 = U_max (1 - e^2) to zero force (eqs. 21-25; frictionless, undamped, no
/// gravity; 1e-9 relative: rounding of the positions). A fixed plane against a frozen sphere is
/// dormant, its history kept.
#[test]
fn frozen_particles_push_on_moving_bodies_with_history() {
    let e = 0.5;
    let (lo, hi) = big();
    let mut w = world1(frictionless(e), DVec3::ZERO, lo, hi);
    let r = 0.01;
    let v = 0.5;
    w.add_body(Body::new(
        flat(DVec3::ZERO, DVec3::Z),
        DVec3::new(0.0, 0.0, -1e-5),
        DQuat::IDENTITY,
        0,
        Motion::Prescribed {
            velocity: DVec3::Z * v,
            axle: DVec3::Z,
            spin: SpinRate::Constant(0.0),
        },
    ))
    .unwrap();
    // a fixed wall touching the sphere from the side: dormant while the sphere is frozen
    w.add_body(plane(DVec3::new(-r + 1e-5, 0.0, 0.0), DVec3::X, 0))
        .unwrap();
    w.add_particles(&[DVec3::new(0.0, 0.0, r)], &[r], &[0], None)
        .unwrap();
    let dt = 1e-6;
    w.set_time_step(dt).unwrap();
    // one active step against the wall gives that contact a history, then freeze
    w.step(1).unwrap();
    w.set_frozen(&[true]).unwrap();
    let x0 = w.positions()[0];
    let k1 = 5.0 * r * 1e7;
    let k2 = k1 / (e * e);
    let overlap = |w: &World| w.body(0).unwrap().position.z - (w.positions()[0].z - r);
    let mut u_max = 0.0f64;
    for _ in 0..400 {
        let u = overlap(&w);
        w.step(1).unwrap();
        // (overlaps of a few ulp may fall either side of contact)
        if u > 1e-12 {
            u_max = u_max.max(u);
            let f = w.body_force(0).unwrap().z;
            assert!(
                (f + k1 * u).abs() < 1e-9 * k1 * u,
                "loading: {f} vs {}",
                -k1 * u
            );
        }
    }
    assert!(u_max > 1e-4);
    assert_eq!(
        w.body_force(1).unwrap(),
        DVec3::ZERO,
        "the fixed wall's contact sleeps"
    );
    assert_eq!(w.state.contacts.dormant_bodies.len(), 1);
    w.set_body_motion(
        0,
        Motion::Prescribed {
            velocity: -DVec3::Z * v,
            axle: DVec3::Z,
            spin: SpinRate::Constant(0.0),
        },
    )
    .unwrap();
    let mut unloaded = 0;
    for _ in 0..120 {
        let u = overlap(&w);
        w.step(1).unwrap();
        let f = w.body_force(0).unwrap().z;
        // the plate's pose was advanced past the last force evaluation: one more loading step
        let want = if u >= u_max {
            u_max = u;
            -k1 * u
        } else {
            unloaded += 1;
            // on K2 down to U_0, then unloaded (zero force)
            -k2 * (u - u_max * (1.0 - e * e)).max(0.0)
        };
        assert!(
            (f - want).abs() < 1e-9 * k1 * u_max,
            "unloading: {f} vs {want}"
        );
    }
    assert!(unloaded > 110);
    assert_eq!(
        w.body_force(0).unwrap(),
        DVec3::ZERO,
        "fully unloaded at the end"
    );
    assert_eq!(w.positions()[0], x0, "the frozen sphere never moved");
}

/// Results with a frozen region are bitwise the same for 1, 2 and 3 threads, and a run continued
/// from a checkpoint (frozen flags and dormant contacts in it) is bitwise the uninterrupted one,
/// waking included.
#[test]
fn frozen_runs_are_deterministic_and_restart_bitwise() {
    let run = |threads: usize, ckpt: Option<&std::path::Path>| {
        let mut w = busy_world(1500, 21);
        w.set_threads(threads).unwrap();
        w.step(100).unwrap();
        let mask = below(&w, 0.035);
        w.set_frozen(&mask).unwrap();
        w.step(100).unwrap();
        if let Some(p) = ckpt {
            w.save_checkpoint(p).unwrap();
            w = World::from_checkpoint(p).unwrap();
            w.set_threads(threads).unwrap();
        }
        w.step(50).unwrap();
        // wake a slab, freeze the top
        let mask: Vec<bool> = w
            .positions()
            .iter()
            .map(|x| x.z < 0.02 || x.z > 0.06)
            .collect();
        w.set_frozen(&mask).unwrap();
        w.step(100).unwrap();
        (
            w.state_hash(),
            w.body_force(5).unwrap(),
            w.body_torque(0).unwrap(),
            w.n_frozen(),
        )
    };
    let dir = std::env::temp_dir().join(format!("dem-frozen-restart-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let one = run(1, None);
    assert!(one.3 > 0);
    assert_eq!(one, run(2, None), "1 vs 2 threads");
    assert_eq!(one, run(3, None), "1 vs 3 threads");
    assert_eq!(one, run(2, Some(&dir.join("f.ckpt"))), "restart");
    std::fs::remove_dir_all(&dir).ok();
}

/// Bad input: a mask of the wrong length names the field and changes nothing.
#[test]
fn frozen_mask_of_wrong_length_is_refused() {
    let mut w = busy_world(30, 2);
    match w.set_frozen(&[true; 29]) {
        Err(DemError::InvalidInput { field, .. }) => assert_eq!(field, "frozen length"),
        other => panic!("{other:?}"),
    }
    assert_eq!(w.n_frozen(), 0);
    assert!(w.freeze_outside(DVec3::ZERO, DVec3::ONE, -1.0).is_err());
    // the box helper: all outside a box that holds nothing, when slower than any particle
    let n = w
        .freeze_outside(DVec3::splat(5.0), DVec3::splat(6.0), 1e3)
        .unwrap();
    assert_eq!(n, 30);
    assert_eq!(w.kinetic_energy(), 0.0);
}

/// The step skips the blocks and chunks of a mostly frozen world that nothing touches (no candidate
/// pair, no body contact, no active particle): the bits are those of a step that visits every
/// particle, through freezing, waking and restarts of the lists.
#[test]
fn skipping_the_idle_frozen_part_changes_no_bit() {
    let run = |skip: bool| {
        let mut w = busy_world(3000, 8);
        w.pipe.skip_idle = skip;
        w.step(200).unwrap();
        // freeze all but a slab in the middle of the column (the floor and lid keep their contacts)
        let mask: Vec<bool> = w.positions().iter().map(|x| !(0.05..0.08).contains(&x.z)).collect();
        w.set_frozen(&mask).unwrap();
        w.step(150).unwrap();
        let idle = w.pipe.idle_blocks.iter().filter(|&&q| q).count()
            + w.pipe.idle_chunks.iter().filter(|&&q| q).count();
        let mask: Vec<bool> = w.positions().iter().map(|x| !(0.04..0.07).contains(&x.z)).collect();
        w.set_frozen(&mask).unwrap();
        w.step(150).unwrap();
        let f: Vec<DVec3> = w.contact_forces().to_vec();
        (w.state_hash(), w.body_force(5).unwrap(), w.body_torque(0).unwrap(), f, idle)
    };
    let (skip, full) = (run(true), run(false));
    assert!(skip.4 > 0, "some blocks or chunks are idle");
    assert_eq!(full.4, 0);
    assert_eq!((skip.0, skip.1, skip.2), (full.0, full.1, full.2));
    assert!(skip.3 == full.3, "contact force sums");
}
