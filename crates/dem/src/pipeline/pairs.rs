//! Pair forces: every candidate sphere-sphere pair once, its history beside it, forces scattered
//! to both particles in a coloured block order (all even blocks in parallel, then all odd blocks;
//! see [`crate::pipeline`]). Closed contacts are gathered into batches of [`LANES`] of one material
//! pair, and the branch-free contact law runs over a batch at a time.
use super::periodic::MinImage;
use crate::contact::{cohesion, evaluate, Geometry, History, PairCoeffs};
use crate::par::SyncPtr;
use crate::state::contacts::{PAIR_ACTIVE, PAIR_INDEX};
use glam::DVec3;

/// Read-only inputs and write pointers of the pair loop.
pub(crate) struct PairCtx<'a> {
    pub pos: &'a [DVec3],
    pub vel: &'a [DVec3],
    pub omega: &'a [DVec3],
    pub radius: &'a [f64],
    pub mat: &'a [u16],
    pub mass_factor: &'a [f64],
    pub coeffs: &'a [PairCoeffs],
    pub nm: usize,
    pub offsets: &'a [u32],
    pub jj: SyncPtr<u32>,
    pub hist: SyncPtr<History>,
    pub force: SyncPtr<DVec3>,
    pub torque: SyncPtr<DVec3>,
    pub roll: SyncPtr<f64>,
    pub block: usize,
    pub n: usize,
    pub dt: f64,
    pub run: fn(&mut Batch, f64),
    /// the minimum image of separations (periodic axes)
    pub image: MinImage,
    /// per block: idle (no candidate pair touches its particles; see `Pipeline::mark_idle`); empty
    /// when no block is idle
    pub idle: &'a [bool],
}

impl PairCtx<'_> {
    /// Pairs of the rows of block `b`.
    ///
    /// # Safety
    /// Concurrent calls must be for blocks of the same colour (parity): block b writes history of
    /// its own rows and accumulators of particles [b B, (b + 2) B), which are disjoint for blocks of
    /// equal parity because every partner j of row i satisfies j - i < B.
    #[inline(never)]
    pub(crate) unsafe fn block<const PERIODIC: bool>(&self, b: usize, zero: bool) {
        let start = b * self.block;
        let end = ((b + 1) * self.block).min(self.n);
        let idle = |q: usize| self.idle.get(q).copied().unwrap_or(false);
        if zero {
            // an idle block's accumulators are zero already and nothing adds to them
            for q in [b, b + 1] {
                if idle(q) {
                    continue;
                }
                for k in q * self.block..((q + 1) * self.block).min(self.n) {
                    *self.force.at(k) = DVec3::ZERO;
                    *self.torque.at(k) = DVec3::ZERO;
                    *self.roll.at(k) = 0.0;
                }
            }
        }
        if idle(b) {
            return;
        }
        // closed contacts are gathered into a batch of LANES and evaluated together (the contact
        // law is branch-free, so the batch loop is vectorised); results are scattered in the
        // order the contacts were found
        let mut b = Batch {
            cid: usize::MAX,
            ..Batch::default()
        };
        for i in start..end {
            let (xi, ri) = (*self.pos.get_unchecked(i), *self.radius.get_unchecked(i));
            for k in
                *self.offsets.get_unchecked(i) as usize..*self.offsets.get_unchecked(i + 1) as usize
            {
                let jr = self.jj.at(k);
                let j = (*jr & PAIR_INDEX) as usize;
                let (xj, rj) = (*self.pos.get_unchecked(j), *self.radius.get_unchecked(j));
                let rs = ri + rj;
                let d = if PERIODIC {
                    self.image.image(xi - xj)
                } else {
                    xi - xj
                };
                if d.length_squared() >= rs * rs {
                    // open: clear the history if the pair carried one
                    if *jr & PAIR_ACTIVE != 0 {
                        *self.hist.at(k) = History::ZERO;
                        *jr &= PAIR_INDEX;
                    }
                    continue;
                }
                *jr |= PAIR_ACTIVE;
                // a batch holds one material pair: flush when it changes
                let cid = *self.mat.get_unchecked(i) as usize * self.nm
                    + *self.mat.get_unchecked(j) as usize;
                if cid != b.cid {
                    self.flush(&mut b);
                    b.cid = cid;
                    b.c = *self.coeffs.get_unchecked(cid);
                }
                self.push(&mut b, i, j, k, d);
                if b.n == LANES {
                    self.flush(&mut b);
                }
            }
        }
        self.flush(&mut b);
    }

    #[inline(always)]
    unsafe fn push(&self, b: &mut Batch, i: usize, j: usize, k: usize, d: DVec3) {
        let q = b.n;
        b.idx[q] = (i as u32, j as u32, k as u32);
        let (vi, vj) = (*self.vel.get_unchecked(i), *self.vel.get_unchecked(j));
        let (wi, wj) = (*self.omega.get_unchecked(i), *self.omega.get_unchecked(j));
        let (ri, rj) = (*self.radius.get_unchecked(i), *self.radius.get_unchecked(j));
        let (mati, matj) = (
            *self.mat.get_unchecked(i) as usize,
            *self.mat.get_unchecked(j) as usize,
        );
        let h = *self.hist.at(k);
        let put = |a: &mut [f64; LANES], v: f64| *a.get_unchecked_mut(q) = v;
        put(&mut b.dx, d.x);
        put(&mut b.dy, d.y);
        put(&mut b.dz, d.z);
        put(&mut b.vx, vi.x - vj.x);
        put(&mut b.vy, vi.y - vj.y);
        put(&mut b.vz, vi.z - vj.z);
        put(&mut b.wix, wi.x);
        put(&mut b.wiy, wi.y);
        put(&mut b.wiz, wi.z);
        put(&mut b.wjx, wj.x);
        put(&mut b.wjy, wj.y);
        put(&mut b.wjz, wj.z);
        put(&mut b.ri, ri);
        put(&mut b.rj, rj);
        put(
            &mut b.mi,
            *self.mass_factor.get_unchecked(mati) * ri * ri * ri,
        );
        put(
            &mut b.mj,
            *self.mass_factor.get_unchecked(matj) * rj * rj * rj,
        );
        put(&mut b.u0, h.u0);
        put(&mut b.tx, h.ut.x);
        put(&mut b.ty, h.ut.y);
        put(&mut b.tz, h.ut.z);
        b.n += 1;
    }

    /// Evaluate the batch and scatter its results, in batch order.
    #[inline(always)]
    unsafe fn flush(&self, b: &mut Batch) {
        if b.n == 0 {
            return;
        }
        (self.run)(b, self.dt);
        for q in 0..b.n {
            let (i, j, k) = b.idx[q];
            let (i, j, k) = (i as usize, j as usize, k as usize);
            *self.hist.at(k) = History {
                u0: b.u0[q],
                ut: DVec3::new(b.tx[q], b.ty[q], b.tz[q]),
            };
            let f = DVec3::new(b.fx[q], b.fy[q], b.fz[q]);
            let t = DVec3::new(b.gx[q], b.gy[q], b.gz[q]);
            let (da, db, r) = (b.da[q], b.db[q], b.roll[q]);
            *self.force.at(i) += f;
            *self.torque.at(i) -= da * t;
            *self.roll.at(i) += r * da;
            *self.force.at(j) -= f;
            *self.torque.at(j) -= db * t;
            *self.roll.at(j) += r * db;
        }
        b.n = 0;
    }
}

/// Contacts evaluated together by the force loop.
pub(crate) const LANES: usize = 32;

/// A batch of sphere-sphere contacts of one material pair in structure-of-arrays form: inputs
/// (relative position and velocity i - j, spins, radii, masses, history) and outputs (force on i,
/// n x F, d_i, d_j, mu_r F_n^s, new history in place).
#[derive(Clone, Copy)]
#[repr(C, align(64))]
pub(crate) struct Batch {
    pub(crate) n: usize,
    /// material pair of the batch (index into the coefficient table) and its coefficients
    cid: usize,
    c: PairCoeffs,
    idx: [(u32, u32, u32); LANES],
    dx: [f64; LANES],
    dy: [f64; LANES],
    dz: [f64; LANES],
    vx: [f64; LANES],
    vy: [f64; LANES],
    vz: [f64; LANES],
    wix: [f64; LANES],
    wiy: [f64; LANES],
    wiz: [f64; LANES],
    wjx: [f64; LANES],
    wjy: [f64; LANES],
    wjz: [f64; LANES],
    ri: [f64; LANES],
    rj: [f64; LANES],
    mi: [f64; LANES],
    mj: [f64; LANES],
    u0: [f64; LANES],
    tx: [f64; LANES],
    ty: [f64; LANES],
    tz: [f64; LANES],
    fx: [f64; LANES],
    fy: [f64; LANES],
    fz: [f64; LANES],
    gx: [f64; LANES],
    gy: [f64; LANES],
    gz: [f64; LANES],
    da: [f64; LANES],
    db: [f64; LANES],
    roll: [f64; LANES],
}

impl Default for Batch {
    fn default() -> Self {
        // SAFETY: all fields are integers and floats, for which all-zero bytes are valid.
        unsafe { std::mem::zeroed() }
    }
}

#[cfg(test)]
impl Batch {
    /// A batch of random closed contacts (tests).
    pub(crate) fn random(rng: &mut crate::world::tests::SplitMix) -> Batch {
        let mut b = Batch::default();
        let p = crate::material::PairParams {
            e: 0.3,
            mu: 0.5,
            mu_r: 0.1,
            cohesion: 9000.0,
            n_k: 1.0,
            n_c: 1.0,
        };
        b.c = PairCoeffs::new(&p, 1e7, 1e7);
        let mut u = || rng.uniform() - 0.5;
        for q in 0..LANES {
            let r = 0.01;
            let dir = DVec3::new(u(), u(), u()).normalize();
            let d = dir * (2.0 * r - 1e-5 * (1.0 + u()));
            (b.dx[q], b.dy[q], b.dz[q]) = (d.x, d.y, d.z);
            (b.vx[q], b.vy[q], b.vz[q]) = (0.1 * u(), 0.1 * u(), 0.1 * u());
            (b.wix[q], b.wiy[q], b.wiz[q]) = (10.0 * u(), 10.0 * u(), 10.0 * u());
            (b.wjx[q], b.wjy[q], b.wjz[q]) = (10.0 * u(), 10.0 * u(), 10.0 * u());
            (b.ri[q], b.rj[q], b.mi[q], b.mj[q]) = (r, r, 0.01, 0.01);
            // residual overlaps below, at and above the loading line; histories small and large
            b.u0[q] = 1e-5 * (0.5 + u());
            let t = DVec3::new(u(), u(), u()) * if q % 2 == 0 { 1e-9 } else { 1e-5 };
            (b.tx[q], b.ty[q], b.tz[q]) = (t.x, t.y, t.z);
        }
        b.n = LANES;
        b
    }
    /// Every output as bits (tests).
    pub(crate) fn bits(&self) -> Vec<u64> {
        [
            self.fx, self.fy, self.fz, self.gx, self.gy, self.gz, self.da, self.db, self.roll,
            self.u0, self.tx, self.ty, self.tz,
        ]
        .iter()
        .flat_map(|a| a.iter().map(|v| v.to_bits()))
        .collect()
    }
}

/// Result of [`pair_lane`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct PairOut {
    /// force on i
    pub f: DVec3,
    /// n x F
    pub t: DVec3,
    /// distances from the centres of i and j to the contact plane
    pub da: f64,
    pub db: f64,
    /// mu_r F_n^s
    pub roll: f64,
    pub fn_s: f64,
    pub n: DVec3,
    pub un: f64,
    pub h: History,
}

/// One closed sphere-sphere contact from the relative position d = x_i - x_j and velocity
/// v = v_i - v_j: geometry (contact point at the centre of the intersection circle, see
/// [`crate::contact::cohesion`]) and [`evaluate`]. Branch-free; the scalar callers and the
/// vectorised batch run this same function, so they agree bit for bit.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn pair_lane(
    d: DVec3,
    v: DVec3,
    wi: DVec3,
    wj: DVec3,
    ri: f64,
    rj: f64,
    mi: f64,
    mj: f64,
    c: &PairCoeffs,
    h: History,
    dt: f64,
) -> PairOut {
    let d2 = d.length_squared();
    let rs = ri + rj;
    let dist = d2.sqrt();
    let inv_dist = 1.0 / dist;
    let n = d * inv_dist;
    let da = cohesion::sphere_sphere_plane_distance(ri, rj, d2, inv_dist);
    let db = dist - da;
    let a2 = cohesion::sphere_sphere_a2(ri, da);
    let v_rel = v - (da * wi + db * wj).cross(n);
    let msum = mi + mj;
    let inv = 1.0 / (rs * msum);
    let g = Geometry {
        n,
        un: rs - dist,
        a2,
        r_eq: ri * rj * msum * inv,
        m_eq: mi * mj * rs * inv,
        v_rel,
    };
    let mut h = h;
    let out = evaluate(c, &g, &mut h, dt);
    PairOut {
        f: out.force,
        t: n.cross(out.force),
        da,
        db,
        roll: c.mu_r * out.fn_s,
        fn_s: out.fn_s,
        n,
        un: g.un,
        h,
    }
}

#[inline(always)]
fn run_body(b: &mut Batch, dt: f64) {
    let c = b.c;
    for q in 0..LANES {
        let o = pair_lane(
            DVec3::new(b.dx[q], b.dy[q], b.dz[q]),
            DVec3::new(b.vx[q], b.vy[q], b.vz[q]),
            DVec3::new(b.wix[q], b.wiy[q], b.wiz[q]),
            DVec3::new(b.wjx[q], b.wjy[q], b.wjz[q]),
            b.ri[q],
            b.rj[q],
            b.mi[q],
            b.mj[q],
            &c,
            History {
                u0: b.u0[q],
                ut: DVec3::new(b.tx[q], b.ty[q], b.tz[q]),
            },
            dt,
        );
        b.fx[q] = o.f.x;
        b.fy[q] = o.f.y;
        b.fz[q] = o.f.z;
        b.gx[q] = o.t.x;
        b.gy[q] = o.t.y;
        b.gz[q] = o.t.z;
        b.da[q] = o.da;
        b.db[q] = o.db;
        b.roll[q] = o.roll;
        b.u0[q] = o.h.u0;
        b.tx[q] = o.h.ut.x;
        b.ty[q] = o.h.ut.y;
        b.tz[q] = o.h.ut.z;
    }
}

/// The batch kernel for any CPU (on x86-64: SSE2, two lanes per instruction).
pub(crate) fn run_generic(b: &mut Batch, dt: f64) {
    run_body(b, dt)
}

/// The same kernel compiled for AVX2 (four lanes per instruction). No multiply-add is fused
/// (Rust never contracts them on its own), so it gives the same bits as [`run_generic`].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn run_avx2_inner(b: &mut Batch, dt: f64) {
    run_body(b, dt)
}

#[cfg(target_arch = "x86_64")]
pub(crate) fn run_avx2(b: &mut Batch, dt: f64) {
    // SAFETY: selected only when the CPU reports AVX2 (see `batch_kernel`).
    unsafe { run_avx2_inner(b, dt) }
}

/// The fastest batch kernel that this CPU runs (`DEM_NO_AVX2` set: the generic one).
pub(crate) fn batch_kernel() -> fn(&mut Batch, f64) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::is_x86_feature_detected!("avx2") && std::env::var_os("DEM_NO_AVX2").is_none() {
            return run_avx2;
        }
    }
    run_generic
}
