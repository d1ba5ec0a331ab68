//! Tiling a periodic packing: the copies continue the tile across every seam, contacts' plastic
//! history included, and without that history they would not.
use super::*;

const L: [f64; 2] = [0.1, 0.08];

/// A periodic (x, y) packing of about 110 spheres settled on a floor plane under a strong gravity
/// (20 g), so that its contacts carry plastic overlaps; still settling when returned (moving).
fn periodic_tile() -> World {
    let mut w = world1(
        sticky(),
        DVec3::new(0.0, 0.0, -20.0 * 9.81),
        DVec3::ZERO,
        DVec3::new(L[0], L[1], 0.4),
    );
    w.set_periodic(true, true);
    w.add_body(plane(DVec3::ZERO, DVec3::Z, 0)).unwrap();
    let mut rng = SplitMix(11);
    let (mut pos, mut rad): (Vec<DVec3>, Vec<f64>) = (Vec::new(), Vec::new());
    while pos.len() < 110 {
        let r = 0.006 + 0.002 * rng.uniform();
        let x = DVec3::new(
            L[0] * rng.uniform(),
            L[1] * rng.uniform(),
            r + 0.3 * rng.uniform(),
        );
        let free = pos.iter().zip(&rad).all(|(p, q)| {
            let mut d = x - *p;
            d.x -= L[0] * (d.x / L[0]).round();
            d.y -= L[1] * (d.y / L[1]).round();
            d.length() > r + q
        });
        if free {
            pos.push(x);
            rad.push(r);
        }
    }
    w.add_particles(&pos, &rad, &vec![0; pos.len()], None).unwrap();
    let dt = w.critical_time_step().unwrap();
    w.set_time_step(dt).unwrap();
    w.step((0.12 / dt) as u64).unwrap();
    w
}

/// (position, velocity, contact force) of every particle by id.
fn by_id(w: &World) -> std::collections::BTreeMap<u32, (DVec3, DVec3, DVec3)> {
    let (p, v, f) = (w.positions(), w.velocities(), w.contact_forces());
    w.ids()
        .iter()
        .enumerate()
        .map(|(k, &id)| (id, (p[k], v[k], f[k])))
        .collect()
}

/// Largest |x_copy - shift - x_tile| [m] and largest force difference over the largest tile force,
/// over every copy of every particle.
fn mismatch(tile: &World, tiled: &World, nx: u32, ny: u32, stride: u32) -> (f64, f64) {
    let (t, c) = (by_id(tile), by_id(tiled));
    let fmax = t.values().map(|e| e.2.length()).fold(0.0, f64::max);
    let (mut dx, mut df) = (0.0f64, 0.0f64);
    for i in 0..nx {
        for j in 0..ny {
            let shift = DVec3::new(i as f64 * L[0], j as f64 * L[1], 0.0);
            for (&id, &(x, _, f)) in &t {
                let (xc, _, fc) = c[&(id + (i * ny + j) * stride)];
                // positions wrap into the tiled period; compare by nearest image
                let mut d = xc - shift - x;
                d.x -= nx as f64 * L[0] * (d.x / (nx as f64 * L[0])).round();
                d.y -= ny as f64 * L[1] * (d.y / (ny as f64 * L[1])).round();
                dx = dx.max(d.length());
                df = df.max((fc - f).length() / fmax);
            }
        }
    }
    (dx, df)
}

/// 3 x 2 copies of a settling periodic packing follow the tile step by step: every copy's
/// particles stay where the tile's are and feel the tile's forces over 2000 steps, and each of
/// the tile's loaded contacts is a contact in every copy with the same history. Tolerances: the
/// copies differ from the tile only by the rounding of the shifted positions (1e-17 m) and the
/// summation order of the forces, which the packing's instability amplifies over the steps; 1e-9 m
/// and 1e-6 of the largest force are far above what was measured (8e-15 m and 4e-10)
/// and six below the difference that the lost history makes (second test).
#[test]
fn a_tiled_packing_continues_the_tile_across_every_seam() {
    let tile = periodic_tile();
    let stride = tile.state.next_id;
    let mut tiled = World::from_state(tile.state.clone());
    tiled.tile(3, 2).unwrap();
    assert_eq!(tiled.n_particles(), 6 * tile.n_particles());
    let d = tiled.state.domain;
    assert_eq!((d.max.x, d.max.y), (3.0 * L[0], 2.0 * L[1]));
    let mut tile = tile;
    tile.step(1).unwrap();
    tiled.step(1).unwrap();
    let loaded = |w: &World| {
        w.contacts()
            .iter()
            .filter(|c| matches!(c.b, Partner::Particle(_)) && c.u0 > 0.0)
            .count()
    };
    assert!(loaded(&tile) > 100, "the tile's contacts carry plastic overlaps");
    assert_eq!(loaded(&tiled), 6 * loaded(&tile));
    let (dx, df) = mismatch(&tile, &tiled, 3, 2, stride);
    assert!(dx < 1e-9 && df < 1e-6, "after 1 step: {dx:e} m, {df:e}");
    tile.step(2000).unwrap();
    tiled.step(2000).unwrap();
    let (dx, df) = mismatch(&tile, &tiled, 3, 2, stride);
    eprintln!("after 2001 steps: position {dx:e} m, force {df:e} of the largest");
    assert!(dx < 1e-9 && df < 1e-6, "after 2001 steps: {dx:e} m, {df:e}");
}

/// The same copies made as new particles (every contact open, as `add_particles` makes them) leave
/// the tile's state at once: the plastically flattened overlaps push as elastic ones.
#[test]
fn copies_without_the_history_spring_apart() {
    let tile = periodic_tile();
    let mut fresh = world1(
        sticky(),
        DVec3::new(0.0, 0.0, -20.0 * 9.81),
        DVec3::ZERO,
        DVec3::new(3.0 * L[0], 2.0 * L[1], 0.4),
    );
    fresh.set_periodic(true, true);
    fresh.add_body(plane(DVec3::ZERO, DVec3::Z, 0)).unwrap();
    let t = by_id(&tile);
    let r: std::collections::BTreeMap<u32, f64> = tile
        .ids()
        .iter()
        .copied()
        .zip(tile.state.particles.radius.iter().copied())
        .collect();
    for i in 0..3 {
        for j in 0..2 {
            let shift = DVec3::new(i as f64 * L[0], j as f64 * L[1], 0.0);
            let pos: Vec<DVec3> = t.values().map(|e| e.0 + shift).collect();
            let vel: Vec<DVec3> = t.values().map(|e| e.1).collect();
            let rad: Vec<f64> = t.keys().map(|id| r[id]).collect();
            fresh
                .add_particles(&pos, &rad, &vec![0; pos.len()], Some(&vel))
                .unwrap();
        }
    }
    fresh.set_time_step(tile.time_step().unwrap()).unwrap();
    let mut tile = tile;
    tile.step(1).unwrap();
    fresh.step(1).unwrap();
    // fresh ids run copy by copy in the tile's id order: id_tile_rank + copy * n
    let ids: Vec<u32> = t.keys().copied().collect();
    let n = ids.len() as u32;
    let (tt, ff) = (by_id(&tile), by_id(&fresh));
    let fmax = tt.values().map(|e| e.2.length()).fold(0.0, f64::max);
    let df = (0..6u32)
        .flat_map(|c| ids.iter().enumerate().map(move |(k, id)| (c, k as u32, *id)))
        .map(|(c, k, id)| (ff[&(k + c * n)].2 - tt[&id].2).length() / fmax)
        .fold(0.0, f64::max);
    assert!(df > 1e-2, "forces without the history differ by {df:e} of the largest");
}

#[test]
fn tiling_needs_a_periodic_axis_and_at_least_one_copy() {
    let mut w = world1(sticky(), DVec3::ZERO, DVec3::ZERO, DVec3::ONE);
    w.set_periodic(false, true);
    for (nx, ny, field) in [(2, 1, "tile.nx"), (0, 1, "tile.nx"), (1, 0, "tile.ny")] {
        match w.tile(nx, ny) {
            Err(DemError::InvalidInput { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{nx} x {ny}: {other:?}"),
        }
    }
    w.tile(1, 3).unwrap();
}
