//! Tiles: the step's conflict-free order of bonds and particles.
//!
//! Bonds are sorted across the lattice (by the y, then x, of their midpoint) and cut into tiles
//! of about [`TILE_BONDS`]. Tiles of the same parity share no particle (checked here; the tile
//! grows until it is so), so all even tiles can add their forces at once, then all odd ones: two
//! phases, no atomics. A particle is touched by at most one even and one odd tile, so its force
//! is always (even tile's bonds, in slot order) then (odd tile's bonds). On one thread the step
//! runs the tiles in the order [`Tiles::sequence`] = 0, 2, 1, 4, 3, 6, 5, …, which keeps every
//! even tile before both odd neighbours (the same sum order as the two phases) and moves each
//! particle right after the last tile touching it, while its data is still in cache. Every
//! energy sum groups by tile index, so the same bits come out for one thread or many.
//!
//! Why tiles and not an edge colouring (4 classes on the square grid, 3 on the honeycomb), both
//! measured on the 200 × 152 strip: colour classes across the lattice each touch every
//! particle, so a step sweeps the particle arrays once per class, which held it to 5.8·10⁷
//! bond-steps/s (cache bandwidth); ordering each tile's bonds by colour, so that consecutive
//! bonds never add into the same particle, changed nothing (8.6 against 8.8·10⁷). The scatter
//! stays in slot order (AVX2 has no scatter; AVX-512's gathers measured slower than AVX2
//! here), so SIMD lanes need no colouring either. The tiling also records the pair runs of
//! each tile (a square row's right and upper bonds), which the step computes from contiguous
//! rows of particles.

/// Target bonds per tile: a tile's bonds and particles (~0.4 MB) stay in the L2 cache (measured on
/// the 200 × 152 strip: 512 → 8.1, 1024 → 8.6, 2048 → 9.0, 4096 → 9.2·10⁷ bond-steps/s).
pub const TILE_BONDS: usize = 4096;

/// The tiling of a system's bonds (`order`: lattice bond index of every slot) and particles.
#[derive(Clone, Debug, PartialEq)]
pub struct Tiles {
    /// Lattice bond index of every slot, tile by tile (lattice order within a tile).
    pub order: Vec<u32>,
    /// Slot range of tile t: `bond_start[t]..bond_start[t+1]`.
    pub bond_start: Vec<usize>,
    /// The one-thread order of the tiles: 0, 2, 1, 4, 3, …
    pub sequence: Vec<usize>,
    /// Runs of consecutive particles owned by tile t (the last tile of [`Tiles::sequence`]
    /// touching them): `runs[run_start[t]..run_start[t+1]]`.
    pub run_start: Vec<usize>,
    /// Particle ranges (start, end).
    pub runs: Vec<(u32, u32)>,
    /// Runs of bond pairs with a regular layout, tile by tile, each of at most
    /// [`MAX_PAIR_RUN`] pairs: `pairs[pair_start[t]..pair_start[t+1]]` of tile t. The step
    /// computes them from contiguous rows of particles.
    pub pair_start: Vec<u32>,
    /// See [`Tiles::pair_start`].
    pub pairs: Vec<PairRun>,
}

/// `nodes` consecutive pairs of slots from `slot`: pair q joins particle `first + q` to
/// `first + q + 1` (its first slot) and to `first + q + stride` (its second), as a square
/// grid's right and upper bonds of one row do. `stride > nodes`, so the far particles of the
/// second bonds are none of `first..=first + nodes`: each particle's additions from the run
/// come in slot order whether the step adds them bond by bond or row by row.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PairRun {
    /// First slot of the run.
    pub slot: u32,
    /// Pairs in the run.
    pub nodes: u32,
    /// Particle of the first pair.
    pub first: u32,
    /// Index offset of the second bond's far particle.
    pub stride: u32,
}

/// Fewer pairs than this are gathered and scattered one bond at a time.
const MIN_PAIR_RUN: u32 = 4;

/// Most pairs in one run (a longer row is cut into several): the step's per-run scratch.
pub const MAX_PAIR_RUN: u32 = 64;

/// The regular pair runs of slots with particles `si`–`sj` (slot order), tile by tile.
fn pair_runs(si: &[u32], sj: &[u32], bond_start: &[usize]) -> (Vec<u32>, Vec<PairRun>) {
    let mut pair_start = vec![0u32];
    let mut pairs = Vec::new();
    for t in bond_start.windows(2) {
        let (b0, b1) = (t[0], t[1]);
        let is_pair = |s: usize| s + 1 < b1 && si[s] == si[s + 1] && sj[s] == si[s] + 1 && sj[s + 1] > si[s] + 1;
        let mut s = b0;
        while s < b1 {
            if !is_pair(s) {
                s += 1;
                continue;
            }
            let (first, stride) = (si[s], sj[s + 1] - si[s]);
            let mut m = 1;
            while m < MAX_PAIR_RUN && m + 1 < stride && is_pair(s + 2 * m as usize) && si[s + 2 * m as usize] == first + m && sj[s + 2 * m as usize + 1] == first + m + stride {
                m += 1;
            }
            if m >= MIN_PAIR_RUN {
                pairs.push(PairRun { slot: s as u32, nodes: m, first, stride });
                s += 2 * m as usize;
            } else {
                s += 1;
            }
        }
        pair_start.push(pairs.len() as u32);
    }
    (pair_start, pairs)
}

impl Tiles {
    /// Number of tiles.
    pub fn len(&self) -> usize {
        self.bond_start.len() - 1
    }

    /// True when there are no tiles.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Tile the bonds `bi[k]`–`bj[k]` of particles at (`x`, `y`), m.
pub fn tile(x: &[f64], y: &[f64], bi: &[u32], bj: &[u32]) -> Tiles {
    let nb = bi.len();
    let mid = |k: usize| {
        let (i, j) = (bi[k] as usize, bj[k] as usize);
        (0.5 * (y[i] + y[j]), 0.5 * (x[i] + x[j]))
    };
    let mut sorted: Vec<u32> = (0..nb as u32).collect();
    sorted.sort_by(|&a, &b| {
        let (ma, mb) = (mid(a as usize), mid(b as usize));
        ma.0.total_cmp(&mb.0).then(ma.1.total_cmp(&mb.1)).then(a.cmp(&b))
    });
    let mut size = TILE_BONDS.max(1);
    loop {
        let tile_of = |s: usize| s / size;
        if nb <= size || parity_conflict_free(x.len(), bi, bj, &sorted, tile_of) {
            return build(x.len(), bi, bj, sorted, size);
        }
        size *= 2;
    }
}

/// True when no particle is touched by two different tiles of the same parity.
fn parity_conflict_free(np: usize, bi: &[u32], bj: &[u32], sorted: &[u32], tile_of: impl Fn(usize) -> usize) -> bool {
    const NONE: usize = usize::MAX;
    let mut seen = vec![[NONE; 2]; np];
    for (s, &k) in sorted.iter().enumerate() {
        let t = tile_of(s);
        for p in [bi[k as usize], bj[k as usize]] {
            let slot = &mut seen[p as usize][t % 2];
            if *slot != NONE && *slot != t {
                return false;
            }
            *slot = t;
        }
    }
    true
}

/// 0, 2, 1, 4, 3, 6, 5, …: every even tile before its odd neighbours on both sides.
pub fn sequence(tiles: usize) -> Vec<usize> {
    let mut seq = vec![0];
    let mut k = 1;
    while seq.len() < tiles {
        for t in [2 * k, 2 * k - 1] {
            if t < tiles {
                seq.push(t);
            }
        }
        k += 1;
    }
    seq.truncate(tiles);
    seq
}

fn build(np: usize, bi: &[u32], bj: &[u32], sorted: Vec<u32>, size: usize) -> Tiles {
    let nb = sorted.len();
    let tiles = nb.div_ceil(size).max(1);
    let mut order = sorted;
    let mut bond_start = Vec::with_capacity(tiles + 1);
    for t in 0..tiles {
        let (a, b) = (t * size, ((t + 1) * size).min(nb));
        bond_start.push(a);
        order[a..b].sort_unstable();
    }
    bond_start.push(nb);
    let sequence = sequence(tiles);
    let mut owner = vec![0usize; np];
    for &t in &sequence {
        for &k in &order[bond_start[t]..bond_start[t + 1]] {
            owner[bi[k as usize] as usize] = t;
            owner[bj[k as usize] as usize] = t;
        }
    }
    // The last writer above is the last tile of the sequence touching p.
    let mut per_tile: Vec<Vec<(u32, u32)>> = vec![Vec::new(); tiles];
    let mut p = 0;
    while p < np {
        let t = owner[p];
        let mut e = p + 1;
        while e < np && owner[e] == t {
            e += 1;
        }
        per_tile[t].push((p as u32, e as u32));
        p = e;
    }
    let mut run_start = vec![0];
    let mut runs = Vec::new();
    for r in per_tile {
        runs.extend(r);
        run_start.push(runs.len());
    }
    let (si, sj): (Vec<u32>, Vec<u32>) = order.iter().map(|&k| (bi[k as usize], bj[k as usize])).unzip();
    let (pair_start, pairs) = pair_runs(&si, &sj, &bond_start);
    Tiles { order, bond_start, sequence, run_start, runs, pair_start, pairs }
}

/// True when `t` is a valid tiling of these bonds of `np` particles: every particle index
/// below `np`, every bond once, tiles of one parity
/// sharing no particle, every particle owned once, by a tile that comes at or after every tile
/// touching it in the sequence, and the pair runs those of the slots.
pub fn is_valid(np: usize, bi: &[u32], bj: &[u32], t: &Tiles) -> bool {
    if bi.len() != bj.len() || bi.iter().chain(bj).any(|&p| p as usize >= np) {
        return false;
    }
    let mut count = vec![0u32; bi.len()];
    for &k in &t.order {
        count[k as usize] += 1;
    }
    if count.iter().any(|&c| c != 1) {
        return false;
    }
    let tile_of_slot: Vec<usize> = (0..t.len()).flat_map(|q| std::iter::repeat_n(q, t.bond_start[q + 1] - t.bond_start[q])).collect();
    if !parity_conflict_free(np, bi, bj, &t.order, |s| tile_of_slot[s]) {
        return false;
    }
    if t.sequence != sequence(t.len()) {
        return false;
    }
    let mut position = vec![0usize; t.len()];
    for (pos, &q) in t.sequence.iter().enumerate() {
        position[q] = pos;
    }
    let mut last = vec![0usize; np];
    for (s, &k) in t.order.iter().enumerate() {
        for p in [bi[k as usize], bj[k as usize]] {
            last[p as usize] = last[p as usize].max(position[tile_of_slot[s]]);
        }
    }
    let mut owned = vec![usize::MAX; np];
    for q in 0..t.len() {
        for &(a, b) in &t.runs[t.run_start[q]..t.run_start[q + 1]] {
            for p in a..b {
                if owned[p as usize] != usize::MAX || position[q] < last[p as usize] {
                    return false;
                }
                owned[p as usize] = q;
            }
        }
    }
    let (si, sj): (Vec<u32>, Vec<u32>) = t.order.iter().map(|&k| (bi[k as usize], bj[k as usize])).unzip();
    owned.iter().all(|&o| o != usize::MAX) && (t.pair_start.clone(), t.pairs.clone()) == pair_runs(&si, &sj, &t.bond_start)
}
