//! Determinism across thread counts, bitwise restart, checkpoint corruption and contents.
use super::*;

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
    // version 2 with today's layout is read; a version-2 payload of the layout before periodic
    // boundaries (here: a payload cut short, with length and checksum made consistent) is
    // refused with a message that says why
    let mut v2 = good.clone();
    v2[8..12].copy_from_slice(&2u32.to_le_bytes());
    std::fs::write(&bad_path, &v2).unwrap();
    w.load_checkpoint(&bad_path).unwrap();
    let mut short = v2[..v2.len() - 40].to_vec();
    let payload_len = (short.len() - 28) as u64;
    short[12..20].copy_from_slice(&payload_len.to_le_bytes());
    let sum = crate::hash::fnv1a64(&short[28..]);
    short[20..28].copy_from_slice(&sum.to_le_bytes());
    std::fs::write(&bad_path, &short).unwrap();
    match w.load_checkpoint(&bad_path) {
        Err(DemError::BadCheckpoint(m)) => {
            assert!(m.contains("before periodic boundaries"), "{m}")
        }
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
