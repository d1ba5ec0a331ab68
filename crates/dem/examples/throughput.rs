//! Throughput on the standard benchmark case (see `shared/peers/README.md`): monodisperse spheres,
//! r = 10 mm, density 2600 kg/m^3, in a 1.0 x 0.5 m box, Table 2 contact parameters with
//! Y = 1e7 Pa, e = 0.1, mu 0.7 / 0.5, mu_r 0.28 / 0.05, cohesion 9000 / 3700 J/m^3, dt = 1e-5 s.
//! Normal damping n_c = 1 (the LIGGGHTS decks cannot switch their dashpot off; same damping on
//! both sides).
//!
//! The bed: 49,392 spheres on jittered body-centred layers (solid fraction about 0.65, a little
//! denser than a poured bed, so with a few more contacts per sphere), with small random
//! velocities, settled under gravity for `--settle` steps (default 8000; about 5.3 contacts per sphere then); then `--steps`
//! (default 2000) steps are timed. Printed: particle-steps/s by wall clock and by the process's
//! CPU time (less disturbed by other load on a shared machine), contacts per sphere, bytes per
//! particle and the time per phase.
//!
//! `cargo run --release --example throughput -- --threads 1 [--steps 2000] [--settle 3000] [--n 49392] [--bed FILE]`
//!
//! With `--bed FILE` the settled bed is saved to FILE after settling, and loaded from it (no
//! settling) when FILE exists.
use dem::dem_geometry::Plane;
use dem::{Body, DQuat, DVec3, Domain, Material, Motion, PairParams, PairTable, World};
use std::time::Instant;

fn wall(point: DVec3, normal: DVec3) -> Body {
    Body::new(
        Plane::new(point, normal).expect("plane").into(),
        DVec3::ZERO,
        DQuat::IDENTITY,
        1,
        Motion::Fixed,
    )
}

fn arg(name: &str, default: u64) -> u64 {
    let a: Vec<String> = std::env::args().collect();
    a.iter()
        .position(|x| x == name)
        .and_then(|k| a.get(k + 1))
        .map(|v| v.parse().expect("integer"))
        .unwrap_or(default)
}

fn main() -> Result<(), dem::DemError> {
    let threads = arg("--threads", 1) as usize;
    let steps = arg("--steps", 2000);
    let settle = arg("--settle", 8000);
    let nmax = arg("--n", 49392) as usize;
    let args: Vec<String> = std::env::args().collect();
    let bed = args
        .iter()
        .position(|x| x == "--bed")
        .and_then(|k| args.get(k + 1))
        .cloned();
    let (lx, ly, lz) = (1.0, 0.5, 1.0);
    let soil = Material {
        density: 2600.0,
        shear_modulus: 5e7,
        poisson: 0.3,
        yield_strength: 1e7,
    };
    let steel = Material {
        density: 7861.0,
        shear_modulus: 7.9e10,
        poisson: 0.3,
        yield_strength: 1e7,
    };
    let ss = PairParams {
        e: 0.1,
        mu: 0.7,
        mu_r: 0.28,
        cohesion: 9000.0,
        n_k: 1.0,
        n_c: 1.0,
    };
    let sw = PairParams {
        e: 0.1,
        mu: 0.5,
        mu_r: 0.05,
        cohesion: 3700.0,
        n_k: 1.0,
        n_c: 1.0,
    };
    let table = PairTable::new(2)
        .with(0, 0, ss)?
        .with(0, 1, sw)?
        .with(1, 1, sw)?;
    let domain = Domain {
        min: DVec3::splat(-0.05),
        max: DVec3::new(lx + 0.05, ly + 0.05, lz),
    };
    let mut w = World::new(
        vec![soil, steel],
        table,
        DVec3::new(0.0, 0.0, -9.81),
        domain,
    )?;
    w.add_body(wall(DVec3::ZERO, DVec3::Z))?;
    w.add_body(wall(DVec3::ZERO, DVec3::X))?;
    w.add_body(wall(DVec3::ZERO, DVec3::Y))?;
    w.add_body(wall(DVec3::new(lx, ly, 0.0), -DVec3::X))?;
    w.add_body(wall(DVec3::new(lx, ly, 0.0), -DVec3::Y))?;
    // jittered lattice, splitmix64 for the jitter
    let r = 0.01;
    let mut s = 12345u64;
    let mut u = || {
        s = s.wrapping_add(0x9e3779b97f4a7c15);
        let mut z = s;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    // body-centred layers: square lattice of spacing a = 2.3 r, every other layer shifted by a/2
    // so that its spheres sit in the hollows below, layer spacing 1.17 r (just above the nesting
    // height sqrt(4 - a^2/2) r = 1.16 r), so the bed falls only a little while it settles
    let a = 2.3 * r;
    let (mut pos, mut vel) = (Vec::new(), Vec::new());
    'fill: for k in 0.. {
        let off = if k % 2 == 1 { 0.5 * a } else { 0.0 };
        let (nx, ny) = (
            ((lx - 2.0 * r - off) / a) as usize + 1,
            ((ly - 2.0 * r - off) / a) as usize + 1,
        );
        for j in 0..ny {
            for i in 0..nx {
                if pos.len() == nmax {
                    break 'fill;
                }
                let c = DVec3::new(
                    r + 0.0002 + off + a * i as f64,
                    r + 0.0002 + off + a * j as f64,
                    r + 0.0002 + 1.17 * r * k as f64,
                );
                pos.push(c + 0.0003 * DVec3::new(u(), u(), u()));
                vel.push(0.05 * DVec3::new(u(), u(), u()));
            }
        }
    }
    let n = pos.len();
    w.add_particles(&pos, &vec![r; n], &vec![0; n], Some(&vel))?;
    if let Some(path) = bed.as_ref().filter(|p| std::path::Path::new(p).exists()) {
        w = World::from_checkpoint(path)?;
        println!(
            "loaded the settled bed from {path} (step {})",
            w.step_count()
        );
    }
    let settle = if w.step_count() > 0 { 0 } else { settle };
    let n = w.n_particles();
    w.set_threads(threads)?;
    let limit = w.stability_limit()?;
    w.set_time_step(1e-5)?;
    println!("particles {n}, threads {threads}, dt 1e-5 s (stability limit {limit:.3e} s, default dt {:.3e} s)", w.critical_time_step()?);
    let t = Instant::now();
    w.step_with_progress(settle, 1000, |k| {
        eprintln!("  settle step {k}");
        true
    })?;
    println!(
        "settled {settle} steps in {:.1} s; kinetic energy {:.3e} J",
        t.elapsed().as_secs_f64(),
        w.kinetic_energy()
    );
    if let (Some(path), true) = (&bed, settle > 0) {
        w.save_checkpoint(path)?;
        println!("saved the settled bed to {path}");
    }
    let contacts = w.contacts().len();
    let pp = w
        .contacts()
        .iter()
        .filter(|c| matches!(c.b, dem::Partner::Particle(_)))
        .count();
    w.reset_phase_times();
    let t = Instant::now();
    let c0 = cpu_seconds();
    w.step(steps)?;
    let el = t.elapsed().as_secs_f64();
    let cpu = cpu_seconds() - c0;
    let rate = n as f64 * steps as f64 / el;
    let (bp, bl, bo, cand) = w.memory_breakdown();
    let pt = w.phase_times();
    println!(
        "timed {steps} steps in {el:.3} s: {:.3e} particle-steps/s ({:.3e} per thread)",
        rate,
        rate / threads as f64
    );
    println!(
        "cpu time {cpu:.3} s: {:.3e} particle-steps per cpu-second",
        n as f64 * steps as f64 / cpu
    );
    println!(
        "contacts: {contacts} ({:.2} per particle, {pp} sphere-sphere pairs = coordination {:.2}); candidate pairs {cand:.2} per particle",
        contacts as f64 / n as f64,
        2.0 * pp as f64 / n as f64
    );
    println!("bytes/particle: {:.1} (particle arrays {bp:.1}, pair list {bl:.1}, body contacts + scratch {bo:.1})", w.bytes_per_particle());
    println!(
        "phases: rebuild {:.3} s ({} rebuilds), pairs {:.3} s, particles {:.3} s, bodies {:.3} s",
        pt.rebuild, pt.rebuilds, pt.pairs, pt.particles, pt.bodies
    );
    Ok(())
}

/// User + system CPU time of this process [s] from /proc/self/stat (Linux; NaN elsewhere).
fn cpu_seconds() -> f64 {
    let Ok(s) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    let rest = &s[s.rfind(')').map(|k| k + 2).unwrap_or(0)..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11).and_then(|x| x.parse().ok()).unwrap_or(f64::NAN)
        + f.get(12)
            .and_then(|x| x.parse::<f64>().ok())
            .unwrap_or(f64::NAN);
    ticks / 100.0
}
