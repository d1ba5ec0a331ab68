//! Neighbour search: a cell grid, spatial sorting and Verlet lists with a skin.
//!
//! - **Cell grid** over the particles' bounding box, cells at least `2 r_max + skin` wide, axes
//!   ordered so that the axis with most cells varies slowest.
//! - **Sorting**: at every rebuild the particles are reordered by cell (a stable counting sort, in
//!   row-major cell order), which keeps neighbours close in memory and keeps the index distance
//!   between neighbours (the *bandwidth*) at about one slab of cells. Contact history moves with
//!   the particles' identities (see [`transfer_history`]).
//! - **Verlet list**: a half list in CSR form, row i holding the j > i with
//!   |x_i - x_j| < r_i + r_j + skin, in increasing j. It is rebuilt when any particle may have
//!   moved more than half the skin since the last build (the engine bounds every displacement by
//!   the running sum of the largest speed times dt, so the rebuild never comes late).
//! - **Colouring for the parallel force loop**: rows are cut into blocks of B >= bandwidth
//!   consecutive particles; the pairs of block b touch only particles of blocks b and b+1, so all
//!   even blocks can scatter their forces at once, then all odd blocks. The block layout depends on
//!   the state only, never on the number of threads.
use super::periodic::MinImage;
use crate::contact::History;
use crate::par::{for_each, SyncPtr};
use crate::state::contacts::{VerletList, PAIR_ACTIVE, PAIR_INDEX};
use glam::DVec3;
use rayon::ThreadPool;
use std::collections::BTreeMap;

/// Smallest block of the coloured force loop (particles).
pub(crate) const MIN_BLOCK: usize = 256;

/// A uniform grid of cells in row-major order (slow, mid, fast axis).
#[derive(Clone, Debug)]
pub(crate) struct CellGrid {
    lo: DVec3,
    inv_h: [f64; 3],
    /// number of cells along each world axis
    n: [usize; 3],
    /// linear-index stride of each world axis
    stride: [usize; 3],
    /// world axes in (slow, mid, fast) order
    order: [usize; 3],
    /// periodic world axes (their cells wrap around)
    periodic: [bool; 3],
    /// first particle (sorted order) of each cell, length cells + 1
    pub cell_start: Vec<u32>,
}

impl CellGrid {
    /// A grid over the box [lo, hi] with cells at least `h` wide, at most about `max_cells` cells,
    /// not periodic.
    #[cfg(test)]
    pub fn new(lo: DVec3, hi: DVec3, h: f64, max_cells: usize) -> Self {
        Self::with_periodic(lo, hi, h, max_cells, [false; 3])
    }

    /// A grid whose cells wrap around along the `periodic` axes (there [lo, hi] must be the
    /// period). The slowest axis is a non-periodic one, so that a pair across a seam is still
    /// within two slabs of cells in the sorted order (the block colouring needs it).
    pub fn with_periodic(
        lo: DVec3,
        hi: DVec3,
        h: f64,
        max_cells: usize,
        periodic: [bool; 3],
    ) -> Self {
        let ext = (hi - lo).max(DVec3::splat(0.0));
        let mut h = h;
        let mut n;
        loop {
            n = [0usize; 3];
            for a in 0..3 {
                n[a] = ((ext[a] / h).floor() as usize).max(1);
            }
            if n[0].saturating_mul(n[1]).saturating_mul(n[2]) <= max_cells.max(1) {
                break;
            }
            h *= 1.25;
        }
        let mut order = [0usize, 1, 2];
        // slowest = most cells among the non-periodic axes; ties broken by axis index, so the
        // order is a function of the state
        order.sort_by(|&a, &b| {
            (periodic[a].cmp(&periodic[b]))
                .then(n[b].cmp(&n[a]))
                .then(a.cmp(&b))
        });
        let mut stride = [0usize; 3];
        stride[order[2]] = 1;
        stride[order[1]] = n[order[2]];
        stride[order[0]] = n[order[2]] * n[order[1]];
        let mut inv_h = [0.0; 3];
        for a in 0..3 {
            // cells fill the extent exactly: width ext/n >= h
            inv_h[a] = if ext[a] > 0.0 {
                n[a] as f64 / ext[a]
            } else {
                0.0
            };
        }
        CellGrid {
            lo,
            inv_h,
            n,
            stride,
            order,
            periodic,
            cell_start: Vec::new(),
        }
    }

    /// Cells along each world axis.
    pub fn cells(&self) -> [usize; 3] {
        self.n
    }

    /// Call `f(j)` for every particle j > i in the cells `cell_ok` accepts among the 27 cells
    /// around particle i's cell, wrapping around the periodic axes (each at least 3 cells, so no
    /// cell is visited twice). The j are not in increasing order.
    #[inline]
    pub fn for_around(
        &self,
        i: usize,
        xi: DVec3,
        cell_ok: impl Fn(usize) -> bool,
        mut f: impl FnMut(usize),
    ) {
        let c = self.coord(xi);
        for dx in -1..=1i64 {
            for dy in -1..=1i64 {
                for dz in -1..=1i64 {
                    let mut idx = 0usize;
                    let mut inside = true;
                    for (a, d) in [dx, dy, dz].into_iter().enumerate() {
                        let n = self.n[a] as i64;
                        let mut k = c[a] as i64 + d;
                        if self.periodic[a] {
                            k = k.rem_euclid(n);
                        } else if k < 0 || k >= n {
                            inside = false;
                        }
                        idx += k.max(0) as usize * self.stride[a];
                    }
                    if !inside || !cell_ok(idx) {
                        continue;
                    }
                    let (a, b) = (
                        self.cell_start[idx] as usize,
                        self.cell_start[idx + 1] as usize,
                    );
                    for j in a.max(i + 1)..b {
                        f(j);
                    }
                }
            }
        }
    }

    pub fn n_cells(&self) -> usize {
        self.n[0] * self.n[1] * self.n[2]
    }

    #[inline(always)]
    fn coord(&self, x: DVec3) -> [usize; 3] {
        let mut c = [0usize; 3];
        for a in 0..3 {
            let f = ((x[a] - self.lo[a]) * self.inv_h[a]).floor();
            c[a] = if f <= 0.0 {
                0
            } else {
                (f as usize).min(self.n[a] - 1)
            };
        }
        c
    }

    /// Linear cell index of a point.
    #[inline(always)]
    pub fn index(&self, x: DVec3) -> usize {
        let c = self.coord(x);
        c[0] * self.stride[0] + c[1] * self.stride[1] + c[2] * self.stride[2]
    }

    /// Stable counting sort of the points by cell. Returns `perm` with `perm[new] = old` and fills
    /// `cell_start` for the sorted order.
    pub fn sort(&mut self, pos: &[DVec3]) -> Vec<u32> {
        let nc = self.n_cells();
        let cells: Vec<u32> = pos.iter().map(|&x| self.index(x) as u32).collect();
        let mut start = vec![0u32; nc + 1];
        for &c in &cells {
            start[c as usize + 1] += 1;
        }
        for k in 0..nc {
            start[k + 1] += start[k];
        }
        let mut fill = start.clone();
        let mut perm = vec![0u32; pos.len()];
        for (old, &c) in cells.iter().enumerate() {
            let slot = &mut fill[c as usize];
            perm[*slot as usize] = old as u32;
            *slot += 1;
        }
        self.cell_start = start;
        perm
    }

    /// Per cell: whether it holds a particle that is not `frozen` (the particles sorted by cell).
    pub fn cells_with_active(&self, frozen: &[bool]) -> Vec<bool> {
        self.cell_start
            .windows(2)
            .map(|w| frozen[w[0] as usize..w[1] as usize].iter().any(|&f| !f))
            .collect()
    }

    /// Call `f(j)` for every particle j > i in the cells `cell_ok` accepts of the 14 cells of the
    /// forward half stencil of particle i's cell (own cell and the 13 cells of larger linear
    /// index), in increasing j. Requires the particles sorted by cell ([`sort`](Self::sort)).
    #[inline]
    pub fn for_forward(
        &self,
        i: usize,
        xi: DVec3,
        cell_ok: impl Fn(usize) -> bool,
        mut f: impl FnMut(usize),
    ) {
        let c = self.coord(xi);
        let (s, m, fa) = (self.order[0], self.order[1], self.order[2]);
        let own = c[0] * self.stride[0] + c[1] * self.stride[1] + c[2] * self.stride[2];
        // own cell: j > i
        if cell_ok(own) {
            let (a, b) = (
                self.cell_start[own] as usize,
                self.cell_start[own + 1] as usize,
            );
            for j in a.max(i + 1)..b {
                f(j);
            }
        }
        // forward neighbours in lexicographic (slow, mid, fast) order
        for ds in 0..=1i64 {
            for dm in -1..=1i64 {
                for df in -1..=1i64 {
                    if ds == 0 && (dm < 0 || (dm == 0 && df <= 0)) {
                        continue;
                    }
                    let cs = c[s] as i64 + ds;
                    let cm = c[m] as i64 + dm;
                    let cf = c[fa] as i64 + df;
                    if cs >= self.n[s] as i64
                        || cm < 0
                        || cm >= self.n[m] as i64
                        || cf < 0
                        || cf >= self.n[fa] as i64
                    {
                        continue;
                    }
                    let idx = cs as usize * self.stride[s]
                        + cm as usize * self.stride[m]
                        + cf as usize * self.stride[fa];
                    if !cell_ok(idx) {
                        continue;
                    }
                    let (a, b) = (
                        self.cell_start[idx] as usize,
                        self.cell_start[idx + 1] as usize,
                    );
                    for j in a..b {
                        f(j);
                    }
                }
            }
        }
    }
}

/// Build the candidate pairs of particles sorted by cell: rows in increasing i, partners in
/// increasing j. With `frozen` flags, pairs of two frozen particles are not searched: a frozen
/// particle's row visits only the cells that hold an active particle, and only those particles.
/// With periodic axes (`image`), separations are minimum images and a row visits the 27 cells
/// around its own, wrapping around (each pair is found from both sides and kept in the row of the
/// smaller index). Returns (offsets, j, block size).
pub(crate) fn build_pairs(
    pool: Option<&ThreadPool>,
    grid: &CellGrid,
    pos: &[DVec3],
    radius: &[f64],
    skin: f64,
    frozen: Option<&[bool]>,
    image: &MinImage,
) -> (Vec<u32>, Vec<u32>, usize) {
    let n = pos.len();
    const CH: usize = 1024;
    let nch = n.div_ceil(CH);
    let mut counts = vec![0u32; n + 1];
    let cp = SyncPtr::new(&mut counts);
    let active_cell = frozen.map(|fr| grid.cells_with_active(fr));
    let periodic = image.any();
    let rows = Rows {
        grid,
        pos,
        radius,
        skin,
        frozen: frozen.unwrap_or(&[]),
        active_cell: active_cell.as_deref().unwrap_or(&[]),
        image,
    };
    // one search loop per case, so that a world without frozen particles or periodic axes
    // searches without their tests
    let visit = |i: usize, g: &mut dyn FnMut(usize)| match (frozen.is_some(), periodic) {
        (false, false) => rows.visit::<false, false>(i, g),
        (true, false) => rows.visit::<true, false>(i, g),
        (false, true) => rows.visit::<false, true>(i, g),
        (true, true) => rows.visit::<true, true>(i, g),
    };
    for_each(pool, nch, |c| {
        for i in c * CH..((c + 1) * CH).min(n) {
            let mut k = 0u32;
            visit(i, &mut |_| k += 1);
            // SAFETY: each i is written by one task only.
            unsafe { *cp.at(i + 1) = k };
        }
    });
    for i in 0..n {
        counts[i + 1] += counts[i];
    }
    let offsets = counts;
    let total = offsets[n] as usize;
    let mut jj = vec![0u32; total];
    let jp = SyncPtr::new(&mut jj);
    let op = &offsets;
    let mut bw = vec![0u32; nch];
    let bp = SyncPtr::new(&mut bw);
    #[allow(clippy::needless_range_loop)]
    for_each(pool, nch, |c| {
        let mut band = 0u32;
        for i in c * CH..((c + 1) * CH).min(n) {
            let mut k = op[i] as usize;
            visit(i, &mut |j| {
                // SAFETY: rows are disjoint ranges of jj; row i belongs to this task.
                unsafe { *jp.at(k) = j as u32 };
                k += 1;
                band = band.max((j - i) as u32);
            });
        }
        if periodic {
            // rows from the 27-cell search come unordered
            for i in c * CH..((c + 1) * CH).min(n) {
                // SAFETY: row i belongs to this task.
                let row = unsafe {
                    std::slice::from_raw_parts_mut(
                        jp.0.add(op[i] as usize),
                        (op[i + 1] - op[i]) as usize,
                    )
                };
                row.sort_unstable();
            }
        }
        // SAFETY: one slot per task.
        unsafe { *bp.at(c) = band };
    });
    let band = bw.iter().copied().max().unwrap_or(0) as usize;
    (offsets, jj, (band + 1).max(MIN_BLOCK))
}

/// What the search of one row needs.
struct Rows<'a> {
    grid: &'a CellGrid,
    pos: &'a [DVec3],
    radius: &'a [f64],
    skin: f64,
    frozen: &'a [bool],
    active_cell: &'a [bool],
    image: &'a MinImage,
}

impl Rows<'_> {
    /// Call `g(j)` for every candidate partner j > i of row i.
    #[inline(always)]
    fn visit<const FROZEN: bool, const PERIODIC: bool>(&self, i: usize, g: &mut dyn FnMut(usize)) {
        let (xi, ri) = (self.pos[i], self.radius[i]);
        let mut near = |j: usize| {
            let c = ri + self.radius[j] + self.skin;
            let d = if PERIODIC {
                self.image.image(xi - self.pos[j])
            } else {
                xi - self.pos[j]
            };
            if d.length_squared() < c * c {
                g(j);
            }
        };
        if FROZEN && self.frozen[i] {
            let fr = self.frozen;
            let cells = |c: usize| self.active_cell[c];
            let only_active = |j: usize| {
                if !fr[j] {
                    near(j)
                }
            };
            if PERIODIC {
                self.grid.for_around(i, xi, cells, only_active)
            } else {
                self.grid.for_forward(i, xi, cells, only_active)
            }
        } else if PERIODIC {
            self.grid.for_around(i, xi, |_| true, near)
        } else {
            self.grid.for_forward(i, xi, |_| true, near)
        }
    }
}

/// Dormant pair histories to bring back at a rebuild: the map by (smaller id, larger id), the
/// particles' ids in the new order, and by id whether the particle woke since the last rebuild.
pub(crate) struct Waking<'a> {
    pub dormant: &'a BTreeMap<(u32, u32), History>,
    pub ids: &'a [u32],
    pub woken: &'a [bool],
}

/// Carry contact history over a rebuild: `perm[new] = old` maps new indices to old ones (the
/// same particle identity), and each new pair (a, b) takes the history of the old pair of the same
/// two particles, found in the old row of the smaller old index, or, for a pair with a particle
/// that woke, its dormant history. Pairs that were not candidates before start open. A pair whose
/// row particle changed (the sort put the other particle first) takes U_t with its sign changed:
/// U_t is the displacement of the row particle relative to its partner.
pub(crate) fn transfer_history(
    pool: Option<&ThreadPool>,
    perm: &[u32],
    old: &VerletList,
    offsets: &[u32],
    jj: &mut [u32],
    waking: Option<&Waking>,
) -> Vec<History> {
    let n = perm.len();
    let mut hist = vec![History::ZERO; jj.len()];
    // the old list may hold fewer particles (particles were added since)
    let n_old = old.offsets.len().saturating_sub(1);
    if (old.hist.is_empty() || n_old == 0) && waking.is_none() {
        return hist;
    }
    let hp = SyncPtr::new(&mut hist);
    let jp = SyncPtr::new(jj);
    const CH: usize = 1024;
    for_each(pool, n.div_ceil(CH), |c| {
        for a in c * CH..((c + 1) * CH).min(n) {
            let pa = perm[a];
            for k in offsets[a] as usize..offsets[a + 1] as usize {
                // SAFETY: row a belongs to this task.
                let b = (unsafe { *jp.at(k) } & PAIR_INDEX) as usize;
                let pb = perm[b];
                let (lo, hi) = if pa < pb { (pa, pb) } else { (pb, pa) };
                if (lo as usize) < n_old {
                    let (s, e) = (
                        old.offsets[lo as usize] as usize,
                        old.offsets[lo as usize + 1] as usize,
                    );
                    let row = &old.j[s..e];
                    if let Ok(pos) = row.binary_search_by_key(&hi, |x| x & PAIR_INDEX) {
                        if row[pos] & PAIR_ACTIVE != 0 {
                            // SAFETY: slot k belongs to row a, which belongs to this task.
                            // The old row was a's particle when pa < pb; otherwise the pair
                            // turned round and U_t changes sign.
                            unsafe {
                                *hp.at(k) = old.hist[s + pos].oriented(pa < pb);
                                *jp.at(k) |= PAIR_ACTIVE;
                            }
                            continue;
                        }
                    }
                }
                if let Some(w) = waking {
                    let (ia, ib) = (w.ids[a], w.ids[b]);
                    if w.woken[ia as usize] || w.woken[ib as usize] {
                        if let Some(h) = w.dormant.get(&(ia.min(ib), ia.max(ib))) {
                            // SAFETY: as above. Dormant histories are kept with the smaller
                            // id as the first particle.
                            unsafe {
                                *hp.at(k) = h.oriented(ia < ib);
                                *jp.at(k) |= PAIR_ACTIVE;
                            }
                        }
                    }
                }
            }
        }
    });
    hist
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A pair that the sort turns round (its other particle now comes first) keeps U_0 and takes
    /// U_t with its sign changed: U_t is the row particle's displacement relative to its partner,
    /// so the tangential force on each particle is the same before and after the rebuild.
    #[test]
    fn history_turns_round_with_the_pair() {
        let h = History {
            u0: 1e-4,
            ut: DVec3::new(2e-5, -1e-5, 3e-6),
        };
        let old = VerletList {
            offsets: vec![0, 1, 1],
            j: vec![1 | PAIR_ACTIVE],
            hist: vec![h],
            block: 2,
            ..VerletList::default()
        };
        // the same order: unchanged; the order swapped (new 0 = old 1): U_t reversed
        for (perm, want) in [([0u32, 1], h), ([1u32, 0], h.reversed())] {
            let mut jj = vec![1u32];
            let got = transfer_history(None, &perm, &old, &[0, 1, 1], &mut jj, None);
            assert_eq!(got, vec![want], "perm {perm:?}");
            assert_ne!(jj[0] & PAIR_ACTIVE, 0);
        }
    }

    /// The Verlet list equals the brute-force list of pairs within the cutoff, rows sorted.
    #[test]
    fn list_matches_brute_force() {
        let mut s = 7u64;
        let n = 600;
        let pos: Vec<DVec3> = (0..n)
            .map(|_| DVec3::new(lcg(&mut s), 0.5 * lcg(&mut s), 0.3 * lcg(&mut s)))
            .collect();
        let radius: Vec<f64> = (0..n).map(|_| 0.01 + 0.01 * lcg(&mut s)).collect();
        let skin = 0.004;
        let (lo, hi) = (DVec3::ZERO, DVec3::new(1.0, 0.5, 0.3));
        let mut g = CellGrid::new(lo, hi, 2.0 * 0.02 + skin, 100000);
        let perm = g.sort(&pos);
        let p: Vec<DVec3> = perm.iter().map(|&o| pos[o as usize]).collect();
        let r: Vec<f64> = perm.iter().map(|&o| radius[o as usize]).collect();
        let (off, jj, block) = build_pairs(None, &g, &p, &r, skin, None, &MinImage::default());
        let mut brute = Vec::new();
        for i in 0..n {
            for j in i + 1..n {
                let c = r[i] + r[j] + skin;
                if (p[i] - p[j]).length_squared() < c * c {
                    brute.push((i as u32, j as u32));
                }
            }
        }
        let mut got = Vec::new();
        for i in 0..n {
            let row = &jj[off[i] as usize..off[i + 1] as usize];
            assert!(row.windows(2).all(|w| w[0] < w[1]));
            for &j in row {
                got.push((i as u32, j));
                assert!((j as usize - i) < block);
            }
        }
        assert_eq!(got, brute);
    }
}
