//! The vectorised, threadable step: bond forces tile by tile, then the particle update.
//!
//! Shaped for SIMD, threads and cache without giving up a single bit of reproducibility:
//! - bonds sit in tiles ([`crate::tiles`]); tiles of one parity never write the same particle,
//!   so a pool runs the even tiles at once, then the odd ones; on one thread the step is fused,
//!   each tile's particles moving right after its bonds while they are in cache;
//! - a broken bond is masked (zero stiffness), never moved, so the order is stable;
//! - a square row's (right, upper) bond pairs ([`crate::tiles::PairRun`]) are computed straight
//!   from the contiguous rows of particles ([`rows`]); other bonds go in blocks of [`BLOCK`]:
//!   gather the two particles' state, compute every bond of the block branch-free (the
//!   compiler vectorises it), test for breaks as a rare path, scatter the forces. Either way
//!   each particle's additions come in slot order;
//! - sums run in [`LANES`] fixed lanes inside a tile (a bond's lane is its tile position mod
//!   4), and tiles combine in tile order, so the result is the same for any thread count,
//!   fused or not;
//! - every array a loop reads or writes is its own reference to the compiler, so it vectorises
//!   without run-time overlap checks (which cost a fifth of the particle update);
//! - the same source is compiled for AVX2 + FMA and for the portable baseline and selected at
//!   run time (an AVX-512 copy measured no faster). Fused multiply-adds are written out
//!   (`mul_add`) where the step uses them and nowhere else (Rust never contracts `a·b + c`):
//!   the AVX2 copy does them in hardware, the baseline copy calls the correctly rounded
//!   library `fma`, slower but the same bits, so every machine gives identical results.

use crate::integrator::{sin_cos_fast, sin_cos_poly, sin_cos_terms};
use crate::pool::Pool;
use crate::system::System;
use multiversion::multiversion;
use crate::tiles::{PairRun, Tiles};
pub(crate) use rows::RunBonds;
pub use instant::LetGo;
use rows::RunOut;
use std::sync::Mutex;

mod instant;
mod rows;

/// Bonds or particles per block: the stack arrays of a block stay in L1.
pub const BLOCK: usize = 128;
/// Accumulator lanes of every sum.
pub const LANES: usize = 4;
/// Names the kernel's operation order; part of the journal fingerprint, so a resumed study
/// never mixes results of two orders. `tiles-2`: the `tiles-1` order of sums, with fused
/// multiply-adds in the beam and the update and the short half-angle polynomial for small
/// rotations ([`HALF_ANGLE_SHORT_MAX`]).
pub const KERNEL_VERSION: &str = "tiles-2";

/// Which compiled copy of the step to use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Kernel {
    /// The fastest copy this CPU supports (chosen at run time).
    #[default]
    Dispatched,
    /// The baseline x86-64 / generic copy: same bits, for checking that they are.
    Portable,
}

/// What one tile adds to the step's sums.
#[derive(Default)]
struct TileOut {
    energy_j: f64,
    broken_energy_j: f64,
    broken: Vec<u32>,
    /// Each broken bond's strain energy Φ when it broke, J (beside `broken`).
    broken_phi: Vec<f64>,
    /// Each broken bond's resolved let-go (beside `broken`).
    broken_at: Vec<instant::LetGo>,
    kinetic_j: f64,
    damped_j: f64,
}

/// Per-tile outputs kept between steps (no allocation in the loop).
#[derive(Default)]
pub struct Scratch {
    tiles: Vec<Mutex<TileOut>>,
    /// True when the force arrays are known to be zero (a fused step consumed them).
    forces_clear: bool,
    /// The last step's broken bonds' strain energies Φ when they broke, J, in the order of
    /// its `broken` slots.
    pub broken_phi_j: Vec<f64>,
    /// The last step's broken bonds' let-go (crossing instant and the force left on), in the
    /// same order.
    pub broken_at: Vec<instant::LetGo>,
}

impl Scratch {
    fn ensure(&mut self, n: usize) -> &[Mutex<TileOut>] {
        while self.tiles.len() < n {
            self.tiles.push(Mutex::default());
        }
        &self.tiles[..n]
    }
}

fn lock(m: &Mutex<TileOut>) -> std::sync::MutexGuard<'_, TileOut> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// Raw pointers to the particle arrays. The step writes them from several tasks at once; the
/// tiling guarantees that no two concurrent tasks touch the same entry (checked when the
/// system is built), and raw pointers (not references) keep the fused step free of aliasing.
#[derive(Clone, Copy)]
struct Particles {
    np: usize,
    ux: *mut f64,
    uy: *mut f64,
    phi: *mut f64,
    vx: *mut f64,
    vy: *mut f64,
    vphi: *mut f64,
    sh: *mut f64,
    ch: *mut f64,
    fx: *mut f64,
    fy: *mut f64,
    fphi: *mut f64,
    mass: *const f64,
    inertia: *const f64,
    inv_m: *const f64,
    inv_j: *const f64,
}
unsafe impl Sync for Particles {}
unsafe impl Send for Particles {}

impl Particles {
    fn of(s: &mut System) -> Particles {
        let np = s.ux.len();
        for a in [&s.uy, &s.phi, &s.vx, &s.vy, &s.vphi, &s.sh, &s.ch, &s.fx, &s.fy, &s.fphi, &s.mass, &s.inertia, &s.inv_m, &s.inv_j] {
            assert_eq!(a.len(), np, "particle arrays of unequal length");
        }
        // The tiling was validated for this many particles (every bond's particle index below
        // it), which is what lets the step read and write them unchecked.
        assert_eq!(np, s.particles_built(), "particle arrays resized after the system was built");
        Particles {
            np,
            ux: s.ux.as_mut_ptr(),
            uy: s.uy.as_mut_ptr(),
            phi: s.phi.as_mut_ptr(),
            vx: s.vx.as_mut_ptr(),
            vy: s.vy.as_mut_ptr(),
            vphi: s.vphi.as_mut_ptr(),
            sh: s.sh.as_mut_ptr(),
            ch: s.ch.as_mut_ptr(),
            fx: s.fx.as_mut_ptr(),
            fy: s.fy.as_mut_ptr(),
            fphi: s.fphi.as_mut_ptr(),
            mass: s.mass.as_ptr(),
            inertia: s.inertia.as_ptr(),
            inv_m: s.inv_m.as_ptr(),
            inv_j: s.inv_j.as_ptr(),
        }
    }
}

/// The bond arrays (not written during a step).
struct Bonds<'a> {
    bi: &'a [u32],
    bj: &'a [u32],
    bl: &'a [f64],
    bil: &'a [f64],
    bc: &'a [f64],
    bs: &'a [f64],
    bea: &'a [f64],
    bei: &'a [f64],
    bga: &'a [f64],
    bcrit: &'a [f64],
    bsig: &'a [f64],
    bsix_t: &'a [f64],
    rule: crate::system::BreakRule,
    instant: crate::system::BreakInstant,
    pair_start: &'a [u32],
    pairs: &'a [PairRun],
}

/// Everything a step reads, split from the system so the particle arrays go through pointers.
struct StepData<'a> {
    p: Particles,
    b: Bonds<'a>,
    rb: &'a RunBonds,
    tiles: &'a Tiles,
}

fn step_data(s: &mut System) -> StepData<'_> {
    let p = Particles::of(s);
    let s = &*s;
    let b = Bonds {
        bi: s.bond_i(),
        bj: s.bond_j(),
        bl: &s.bl,
        bil: &s.bil,
        bc: &s.bc,
        bs: &s.bs,
        bea: &s.bea,
        bei: &s.bei,
        bga: &s.bga,
        bcrit: &s.bphi_crit,
        bsig: &s.bsig_crit,
        bsix_t: &s.bsix_t,
        rule: s.break_rule,
        instant: s.break_instant,
        pair_start: &s.tiles().pair_start,
        pairs: &s.tiles().pairs,
    };
    StepData { p, b, rb: s.run_bonds(), tiles: s.tiles() }
}

/// Bond forces at the current state into `s.fx/fy/fphi`, even tiles then odd tiles on `pool`.
/// Bonds reaching their break energy exert no force this step and are listed in `broken`
/// (slots, tile by tile). Returns (strain energy of the bonds that stay, energy of those that
/// broke), J; see [`crate::integrator::forces`] for the bookkeeping.
pub fn forces<const FRACTURE: bool>(
    s: &mut System,
    dt_s: f64,
    broken: &mut Vec<u32>,
    pool: &dyn Pool,
    kernel: Kernel,
    scratch: &mut Scratch,
) -> (f64, f64) {
    broken.clear();
    zero_forces(s);
    scratch.forces_clear = false;
    let d = step_data(s);
    let nt = d.tiles.len();
    let outs = scratch.ensure(nt);
    for parity in 0..2 {
        pool.run(nt.div_ceil(2), &|h| {
            let t = 2 * h + parity;
            if t < nt {
                let mut o = lock(&outs[t]);
                bond_tile::<FRACTURE>(&d, t, dt_s, kernel, &mut o);
            }
        });
    }
    let (mut energy, mut broken_energy) = (0.0, 0.0);
    let mut phi = std::mem::take(&mut scratch.broken_phi_j);
    let mut at = std::mem::take(&mut scratch.broken_at);
    at.clear();
    phi.clear();
    for o in scratch.ensure(nt) {
        let o = lock(o);
        energy += o.energy_j;
        broken_energy += o.broken_energy_j;
        broken.extend_from_slice(&o.broken);
        phi.extend_from_slice(&o.broken_phi);
        at.extend_from_slice(&o.broken_at);
    }
    scratch.broken_phi_j = phi;
    scratch.broken_at = at;
    (energy, broken_energy)
}

/// One semi-implicit Euler step of every particle on `pool`; see
/// [`crate::integrator::integrate`]. Returns (kinetic energy, energy removed by damping), J.
pub fn integrate<const DAMPING: bool>(
    s: &mut System,
    dt_s: f64,
    lambda: f64,
    pool: &dyn Pool,
    kernel: Kernel,
    scratch: &mut Scratch,
) -> (f64, f64) {
    let d = step_data(s);
    let nt = d.tiles.len();
    let outs = scratch.ensure(nt);
    pool.run(nt, &|t| {
        let mut o = lock(&outs[t]);
        particle_tile::<DAMPING, false>(&d, t, dt_s, lambda, kernel, &mut o);
    });
    let (mut ke, mut loss) = (0.0, 0.0);
    for o in outs {
        let o = lock(o);
        ke += o.kinetic_j;
        loss += o.damped_j;
    }
    (ke, loss)
}

/// [`forces`] then [`integrate`] on this thread, tile by tile in [`Tiles::sequence`]: each
/// tile's particles move right after the last bonds touching them, while both are in cache.
/// The same bits as the two calls. The update consumes the forces (leaves them zero, so the
/// next fused step needs no clearing pass). Returns (strain, broken, kinetic, damped)
/// energies, J.
pub fn step_fused<const FRACTURE: bool, const DAMPING: bool>(
    s: &mut System,
    dt_s: f64,
    lambda: f64,
    broken: &mut Vec<u32>,
    kernel: Kernel,
    scratch: &mut Scratch,
) -> [f64; 4] {
    broken.clear();
    if !scratch.forces_clear {
        zero_forces(s);
    }
    let d = step_data(s);
    let nt = d.tiles.len();
    let outs = scratch.ensure(nt);
    let mut sums = [0.0; 4];
    for &t in &d.tiles.sequence {
        let mut o = lock(&outs[t]);
        bond_tile::<FRACTURE>(&d, t, dt_s, kernel, &mut o);
        particle_tile::<DAMPING, true>(&d, t, dt_s, lambda, kernel, &mut o);
    }
    // Summed in the same order as `forces` and `integrate` sum them.
    let mut phi = std::mem::take(&mut scratch.broken_phi_j);
    let mut at = std::mem::take(&mut scratch.broken_at);
    at.clear();
    phi.clear();
    let outs = scratch.ensure(nt);
    for o in outs {
        let o = lock(o);
        broken.extend_from_slice(&o.broken);
        phi.extend_from_slice(&o.broken_phi);
        at.extend_from_slice(&o.broken_at);
        sums[0] += o.energy_j;
        sums[1] += o.broken_energy_j;
    }
    for o in outs {
        let o = lock(o);
        sums[2] += o.kinetic_j;
        sums[3] += o.damped_j;
    }
    scratch.broken_phi_j = phi;
    scratch.broken_at = at;
    scratch.forces_clear = true;
    sums
}

fn zero_forces(s: &mut System) {
    s.fx.fill(0.0);
    s.fy.fill(0.0);
    s.fphi.fill(0.0);
}

fn bond_tile<const FRACTURE: bool>(d: &StepData, t: usize, dt_s: f64, kernel: Kernel, out: &mut TileOut) {
    let slots = (d.tiles.bond_start[t], d.tiles.bond_start[t + 1]);
    out.broken.clear();
    out.broken_phi.clear();
    out.broken_at.clear();
    match kernel {
        Kernel::Dispatched => bond_task_fast::<FRACTURE>(&d.b, d.rb, d.p, t, slots, dt_s, out),
        Kernel::Portable => bond_task::<FRACTURE>(&d.b, d.rb, d.p, t, slots, dt_s, out),
    }
}

fn particle_tile<const DAMPING: bool, const CONSUME: bool>(d: &StepData, t: usize, dt_s: f64, lambda: f64, kernel: Kernel, out: &mut TileOut) {
    let runs = &d.tiles.runs[d.tiles.run_start[t]..d.tiles.run_start[t + 1]];
    let (ke, loss) = match kernel {
        Kernel::Dispatched => particle_task_fast::<DAMPING, CONSUME>(d.p, runs, dt_s, lambda),
        Kernel::Portable => particle_task::<DAMPING, CONSUME>(d.p, runs, dt_s, lambda),
    };
    out.kinetic_j = ke;
    out.damped_j = loss;
}

#[multiversion(targets("x86_64+avx2+avx+fma"))]
fn bond_task_fast<const FRACTURE: bool>(b: &Bonds, rb: &RunBonds, p: Particles, t: usize, slots: (usize, usize), dt_s: f64, out: &mut TileOut) {
    bond_task::<FRACTURE>(b, rb, p, t, slots, dt_s, out)
}

#[inline(always)]
fn bond_task<const FRACTURE: bool>(b: &Bonds, rb: &RunBonds, p: Particles, t: usize, (k0, k1): (usize, usize), dt_s: f64, out: &mut TileOut) {
    let mut lanes = Lanes::default();
    out.broken_energy_j = 0.0;
    // Cleared once per tile, not per block: a 5 kB clear every 64 bonds cost 12 % of the
    // square strip's step and 17 % of the honeycomb's.
    let mut g = BlockIn { dux: [0.0; BLOCK], duy: [0.0; BLOCK], t1: [0.0; BLOCK], t2: [0.0; BLOCK], dphi: [0.0; BLOCK] };
    let mut o = BlockOut { gx: [0.0; BLOCK], gy: [0.0; BLOCK], mi: [0.0; BLOCK], mj: [0.0; BLOCK], e: [0.0; BLOCK] };
    let mut ro = RunOut::new();
    // Slots in order, a stretch of single bonds, then a pair run, …: breaks are booked,
    // forces added and energies summed in slot order.
    let first_run = b.pair_start[t] as usize;
    let runs = &b.pairs[first_run..b.pair_start[t + 1] as usize];
    let mut k = k0;
    for (ri, r) in runs.iter().enumerate() {
        let at = r.slot as usize;
        singles::<FRACTURE>(b, p, k0, k..at, dt_s, (&mut g, &mut o), &mut lanes, out);
        rows::run::<FRACTURE>(b, rb, p, first_run + ri, r, at - k0, dt_s, &mut ro, &mut lanes, out);
        k = at + 2 * r.nodes as usize;
    }
    singles::<FRACTURE>(b, p, k0, k..k1, dt_s, (&mut g, &mut o), &mut lanes, out);
    out.energy_j = lanes.total();
}

/// The [`LANES`] accumulators of a tile's strain energy: the bond at tile position q adds to
/// lane q mod 4, each lane in slot order, so the sum's order is fixed by the slots alone.
#[derive(Default)]
struct Lanes([f64; LANES]);

impl Lanes {
    /// The lanes seen from tile position `pos`: entry i is the lane of position pos + i.
    #[inline(always)]
    fn from(&self, pos: usize) -> [f64; LANES] {
        std::array::from_fn(|i| self.0[(pos + i) % LANES])
    }

    /// Stores lanes seen from `pos` (see [`Lanes::from`]).
    #[inline(always)]
    fn set_from(&mut self, pos: usize, l: [f64; LANES]) {
        for (i, x) in l.into_iter().enumerate() {
            self.0[(pos + i) % LANES] = x;
        }
    }

    /// Adds `e[q]` for the bond at tile position `pos + q`, q in order.
    #[inline(always)]
    fn add(&mut self, pos: usize, e: &[f64]) {
        let mut l = self.from(pos);
        let mut chunks = e.chunks_exact(LANES);
        for c in &mut chunks {
            for i in 0..LANES {
                l[i] += c[i];
            }
        }
        for (i, &x) in chunks.remainder().iter().enumerate() {
            l[i] += x;
        }
        self.set_from(pos, l);
    }

    /// Adds a pair run's energies: `right[q]` at tile position `pos + 2q`, `upper[q]` at
    /// `pos + 2q + 1`.
    #[inline(always)]
    fn add_pairs(&mut self, pos: usize, right: &[f64], upper: &[f64]) {
        let mut l = self.from(pos);
        let (mut r, mut u) = (right.chunks_exact(2), upper.chunks_exact(2));
        for (r, u) in (&mut r).zip(&mut u) {
            for (i, x) in [r[0], u[0], r[1], u[1]].into_iter().enumerate() {
                l[i] += x;
            }
        }
        if let (&[r], &[u]) = (r.remainder(), u.remainder()) {
            l[0] += r;
            l[1] += u;
        }
        self.set_from(pos, l);
    }

    fn total(&self) -> f64 {
        (self.0[0] + self.0[1]) + (self.0[2] + self.0[3])
    }
}

/// Per-bond results of one block, before the scatter.
struct BlockOut {
    gx: [f64; BLOCK],
    gy: [f64; BLOCK],
    mi: [f64; BLOCK],
    mj: [f64; BLOCK],
    e: [f64; BLOCK],
}

/// The gathered particle state of one block, as the bonds see it.
struct BlockIn {
    dux: [f64; BLOCK],
    duy: [f64; BLOCK],
    t1: [f64; BLOCK],
    t2: [f64; BLOCK],
    dphi: [f64; BLOCK],
}

/// Slots `slots` of the tile at `k0` bond by bond, a block at a time: gather, beams, breaks,
/// scatter, energies.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn singles<const FRACTURE: bool>(b: &Bonds, p: Particles, k0: usize, slots: std::ops::Range<usize>, dt_s: f64, (g, o): (&mut BlockIn, &mut BlockOut), lanes: &mut Lanes, out: &mut TileOut) {
    let mut k = slots.start;
    while k < slots.end {
        let n = (slots.end - k).min(BLOCK);
        gather(b, p, k, n, g);
        beam_block(b, k, n, g, o);
        if FRACTURE {
            // A branch-free test first: breaks are rare.
            let crit = &b.bcrit[k..k + n];
            let any = o.e[..n].iter().zip(crit).fold(false, |a, (e, c)| a | (e >= c));
            if any {
                for q in 0..n {
                    if o.e[q] >= b.bcrit[k + q] && breaks_by_rule(b, k + q, g.dux[q], g.duy[q], g.t1[q], g.t2[q], g.dphi[q]) {
                        broken_bond(b, p, k + q, dt_s, o, q, out);
                    }
                }
            }
        }
        lanes.add(k - k0, &o.e[..n]);
        scatter(b, p, k, n, o);
        k += n;
    }
}

/// The state of the `n` bonds from slot `k0` into the block's rows, one bond at a time.
#[inline(always)]
fn gather(b: &Bonds, p: Particles, k0: usize, n: usize, g: &mut BlockIn) {
    let (bi, bj) = (&b.bi[k0..k0 + n], &b.bj[k0..k0 + n]);
    let (dux, duy, t1, t2, dphi) = (&mut g.dux[..n], &mut g.duy[..n], &mut g.t1[..n], &mut g.t2[..n], &mut g.dphi[..n]);
    for (q, (&i, &j)) in bi.iter().zip(bj).enumerate() {
        let (i, j) = (i as usize, j as usize);
        // SAFETY: every bond's particle index is below `np` (validated with the system's
        // tiling, the arrays' length checked in `Particles::of`); nothing
        // writes these entries during the bond pass.
        unsafe {
            dux[q] = *p.ux.add(j) - *p.ux.add(i);
            duy[q] = *p.uy.add(j) - *p.uy.add(i);
            // θ = (φ_i + φ_j)/2 from the half angles kept per particle.
            let (shi, chi, shj, chj) = (*p.sh.add(i), *p.ch.add(i), *p.sh.add(j), *p.ch.add(j));
            t1[q] = shi * chj + chi * shj;
            t2[q] = chi * chj - shi * shj;
            dphi[q] = *p.phi.add(j) - *p.phi.add(i);
        }
    }
}

/// The forces of the block's first `n` rows (slots from `k0`) into the particles, one bond at
/// a time, in slot order.
#[inline(always)]
fn scatter(b: &Bonds, p: Particles, k0: usize, n: usize, o: &BlockOut) {
    let (bi, bj) = (&b.bi[k0..k0 + n], &b.bj[k0..k0 + n]);
    let (gx, gy, mi, mj) = (&o.gx[..n], &o.gy[..n], &o.mi[..n], &o.mj[..n]);
    for (q, (&i, &j)) in bi.iter().zip(bj).enumerate() {
        let (i, j) = (i as usize, j as usize);
        // SAFETY: indices below `np` (see `gather`); tiles running at the same time share no
        // particle, so no other task writes these entries.
        unsafe {
            *p.fx.add(i) += gx[q];
            *p.fy.add(i) += gy[q];
            *p.fx.add(j) -= gx[q];
            *p.fy.add(j) -= gy[q];
            *p.fphi.add(i) += mi[q];
            *p.fphi.add(j) -= mj[q];
        }
    }
}

/// One beam of paper eq. (1): a bond's energy, force (on its first particle, lattice frame)
/// and end moments.
struct Beam {
    e: f64,
    gx: f64,
    gy: f64,
    mi: f64,
    mj: f64,
}

/// The beam of a bond with relative displacement (`dux`, `duy`), mean rotation θ given by
/// (`t1`, `t2`) = (sin θ, cos θ), relative rotation `dphi`, length `bl` (1/`il`), direction
/// (`c`, `sn`) and stiffnesses `ea`, `ei`, `ga` (the paper's beam: `ga` = (G/E)·`ea`, the
/// product the step always formed). The one place its operations are written, so every
/// path does them in this order.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn beam(dux: f64, duy: f64, t1: f64, t2: f64, dphi: f64, bl: f64, il: f64, c: f64, sn: f64, ea: f64, ei: f64, ga: f64) -> Beam {
    let (eps, zeta) = chord_strains(dux, duy, t1, t2, c, sn, il);
    let kappa = dphi * il;
    let nn = ea * eps;
    let qq = ga * zeta;
    let m = ei * kappa;
    let e = 0.5 * bl * nn.mul_add(eps, qq.mul_add(zeta, m * kappa));
    let gx = nn.mul_add(t2, -(qq * t1));
    let gy = nn.mul_add(t1, qq * t2);
    let mt = 0.5 * bl * nn.mul_add(zeta, -(qq * (1.0 + eps)));
    Beam { e, gx: gx.mul_add(c, -(gy * sn)), gy: gx.mul_add(sn, gy * c), mi: m - mt, mj: m + mt }
}

/// The stretch ε and shear ζ of a bond (paper eq. (1)) from its state's operands: the one place
/// these operations are written, for the step's beams and the stress rule's rare check alike.
#[inline(always)]
fn chord_strains(dux: f64, duy: f64, t1: f64, t2: f64, c: f64, sn: f64, il: f64) -> (f64, f64) {
    let chi = dux.mul_add(c, duy * sn) * il;
    let eta = duy.mul_add(c, -(dux * sn)) * il;
    let a = 1.0 + chi;
    (a.mul_add(t2, eta.mul_add(t1, -1.0)), eta.mul_add(t2, -(a * t1)))
}

/// The beams of the block's first `n` rows (slots from `k0`): contiguous, branch-free,
/// vectorised.
#[inline(always)]
fn beam_block(b: &Bonds, k0: usize, n: usize, g: &BlockIn, o: &mut BlockOut) {
    let r = k0..k0 + n;
    let (bl, il, bc, bs, bea, bei, bga) = (&b.bl[r.clone()], &b.bil[r.clone()], &b.bc[r.clone()], &b.bs[r.clone()], &b.bea[r.clone()], &b.bei[r.clone()], &b.bga[r]);
    for q in 0..n {
        let x = beam(g.dux[q], g.duy[q], g.t1[q], g.t2[q], g.dphi[q], bl[q], il[q], bc[q], bs[q], bea[q], bei[q], bga[q]);
        o.e[q] = x.e;
        o.gx[q] = x.gx;
        o.gy[q] = x.gy;
        o.mi[q] = x.mi;
        o.mj[q] = x.mj;
    }
}

/// The rare bond in slot `k` at its break energy (its state's operands as [`gather`] forms
/// them) breaks under the system's rule: at once under the energy rule; stretched (ε > 0)
/// under the energy-in-tension rule; under the stress rule the energy was only the filter, and
/// the largest fibre stress must reach σ_f.
#[inline(never)]
fn breaks_by_rule(b: &Bonds, k: usize, dux: f64, duy: f64, t1: f64, t2: f64, dphi: f64) -> bool {
    use crate::system::BreakRule;
    match b.rule {
        BreakRule::Energy => true,
        BreakRule::EnergyInTension => stretched_state(dux, duy, t1, t2, b.bc[k], b.bs[k], b.bil[k]),
        BreakRule::Stress => {
            let il = b.bil[k];
            let (eps, zeta) = chord_strains(dux, duy, t1, t2, b.bc[k], b.bs[k], il);
            crate::system::fibre_stress_area(eps, zeta, dphi * il, b.bea[k], b.bga[k], b.bei[k], b.bl[k], b.bsix_t[k]) >= b.bsig[k]
        }
    }
}

/// ε > 0 for a bond's state and frame: [`beam`]'s operations up to ε.
#[inline(always)]
fn stretched_state(dux: f64, duy: f64, t1: f64, t2: f64, c: f64, sn: f64, il: f64) -> bool {
    let chi = (dux * c + duy * sn) * il;
    let eta = (duy * c - dux * sn) * il;
    (1.0 + chi) * t2 + eta * t1 - 1.0 > 0.0
}

/// The rare path: the bond in slot `k` (row `q` of the block) reached its break energy. It
/// exerts no force in this step, or under the resolved break instant its force with the
/// weight that ends its impulse at the crossing ([`instant`]). The scheme conserves the
/// trapezoid of the forces at x_{n−1} and x_n; a bond dropped at x_n leaves out half its
/// force over the last step, ½·Δx·f_b. Booking it with the bond keeps the ledger closed
/// through any number of breaks.
#[inline(never)]
fn broken_bond(b: &Bonds, p: Particles, k: usize, dt_s: f64, o: &mut BlockOut, q: usize, out: &mut TileOut) {
    let (i, j) = (b.bi[k] as usize, b.bj[k] as usize);
    let w = instant::let_go(b, p, k, i, j, dt_s, o.e[q], [o.gx[q], o.gy[q], o.mi[q], o.mj[q]], out);
    o.e[q] = 0.0;
    if w == 0.0 {
        o.gx[q] = 0.0;
        o.gy[q] = 0.0;
        o.mi[q] = 0.0;
        o.mj[q] = 0.0;
    } else {
        o.gx[q] *= w;
        o.gy[q] *= w;
        o.mi[q] *= w;
        o.mj[q] *= w;
    }
}

#[multiversion(targets("x86_64+avx2+avx+fma"))]
fn particle_task_fast<const DAMPING: bool, const CONSUME: bool>(p: Particles, runs: &[(u32, u32)], dt_s: f64, lambda: f64) -> (f64, f64) {
    particle_task::<DAMPING, CONSUME>(p, runs, dt_s, lambda)
}

/// The update of the particles in `runs`: v ← (1 − λ)·v + a·Δt, u ← u + v·Δt, with the
/// kinetic energy ½·u_{n−1}·M·u_n and the damping loss summed in lanes. With `CONSUME` the
/// forces are zeroed once read.
#[inline(always)]
fn particle_task<const DAMPING: bool, const CONSUME: bool>(p: Particles, runs: &[(u32, u32)], dt_s: f64, lambda: f64) -> (f64, f64) {
    let mut ke = [0.0f64; LANES];
    let mut loss = [0.0f64; LANES];
    // Per-particle energies of a block: cleared once per task, like the bond pass's scratch.
    let mut kb = [0.0f64; BLOCK];
    let mut lb = [0.0f64; BLOCK];
    for &(a, b) in runs {
        let (a, b) = (a as usize, b as usize);
        assert!(a <= b && b <= p.np, "particle run out of range");
        // SAFETY: runs of all tiles are disjoint (checked when the system was built), so this
        // task alone touches particles a..b; no bond task runs on them meanwhile.
        let (ux, uy, phi, vx, vy, vphi, sh, ch, fx, fy, fphi, mass, inertia, inv_m, inv_j) = unsafe {
            let n = b - a;
            let m = |q: *mut f64| std::slice::from_raw_parts_mut(q.add(a), n);
            let r = |q: *const f64| std::slice::from_raw_parts(q.add(a), n);
            (m(p.ux), m(p.uy), m(p.phi), m(p.vx), m(p.vy), m(p.vphi), m(p.sh), m(p.ch), m(p.fx), m(p.fy), m(p.fphi), r(p.mass), r(p.inertia), r(p.inv_m), r(p.inv_j))
        };
        let keep = 1.0 - lambda;
        let n = b - a;
        let mut b0 = 0;
        while b0 < n {
            let b1 = (b0 + BLOCK).min(n);
            // The lane sums below run over the whole block: a short block adds zeros, as always.
            kb[b1 - b0..].fill(0.0);
            lb[b1 - b0..].fill(0.0);
            let r = b0..b1;
            update_block::<DAMPING, CONSUME>(
                &mut ux[r.clone()], &mut uy[r.clone()], &mut phi[r.clone()],
                &mut vx[r.clone()], &mut vy[r.clone()], &mut vphi[r.clone()],
                &mut fx[r.clone()], &mut fy[r.clone()], &mut fphi[r.clone()],
                &mut sh[r.clone()], &mut ch[r.clone()],
                &mass[r.clone()], &inertia[r.clone()], &inv_m[r.clone()], &inv_j[r],
                &mut kb, &mut lb,
                dt_s, lambda, keep,
            );
            for l in 0..BLOCK / LANES {
                for c in 0..LANES {
                    ke[c] += kb[l * LANES + c];
                    if DAMPING {
                        loss[c] += lb[l * LANES + c];
                    }
                }
            }
            b0 = b1;
        }
    }
    ((ke[0] + ke[1]) + (ke[2] + ke[3]), (loss[0] + loss[1]) + (loss[2] + loss[3]))
}

/// One block of [`particle_task`]: each array its own reference, so the compiler knows that
/// none overlaps another (slices made from the raw pointers made it check every pair at run
/// time, a fifth of the update's time).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
#[rustfmt::skip]
fn update_block<const DAMPING: bool, const CONSUME: bool>(
    ux: &mut [f64], uy: &mut [f64], phi: &mut [f64],
    vx: &mut [f64], vy: &mut [f64], vphi: &mut [f64],
    fx: &mut [f64], fy: &mut [f64], fphi: &mut [f64],
    sh: &mut [f64], ch: &mut [f64],
    mass: &[f64], inertia: &[f64], inv_m: &[f64], inv_j: &[f64],
    kb: &mut [f64; BLOCK], lb: &mut [f64; BLOCK],
    dt_s: f64, lambda: f64, keep: f64,
) {
    let n = ux.len();
    let (uy, phi, vx, vy, vphi, fx, fy, fphi, sh, ch) = (&mut uy[..n], &mut phi[..n], &mut vx[..n], &mut vy[..n], &mut vphi[..n], &mut fx[..n], &mut fy[..n], &mut fphi[..n], &mut sh[..n], &mut ch[..n]);
    let (mass, inertia, inv_m, inv_j) = (&mass[..n], &inertia[..n], &inv_m[..n], &inv_j[..n]);
    for k in 0..n {
        let (ox, oy, ow) = (vx[k], vy[k], vphi[k]);
        let (nx, ny, nw) = if DAMPING {
            (keep.mul_add(ox, fx[k] * inv_m[k] * dt_s), keep.mul_add(oy, fy[k] * inv_m[k] * dt_s), keep.mul_add(ow, fphi[k] * inv_j[k] * dt_s))
        } else {
            ((fx[k] * inv_m[k]).mul_add(dt_s, ox), (fy[k] * inv_m[k]).mul_add(dt_s, oy), (fphi[k] * inv_j[k]).mul_add(dt_s, ow))
        };
        kb[k] = 0.5 * mass[k].mul_add(ox.mul_add(nx, oy * ny), inertia[k] * ow * nw);
        if DAMPING {
            lb[k] = 0.5 * lambda * mass[k].mul_add(nx.mul_add(nx + ox, ny * (ny + oy)), inertia[k] * nw * (nw + ow));
        }
        if CONSUME {
            fx[k] = 0.0;
            fy[k] = 0.0;
            fphi[k] = 0.0;
        }
        vx[k] = nx;
        vy[k] = ny;
        vphi[k] = nw;
        ux[k] = nx.mul_add(dt_s, ux[k]);
        uy[k] = ny.mul_add(dt_s, uy[k]);
        phi[k] = nw.mul_add(dt_s, phi[k]);
    }
    // A loop of its own: fewer live values than inside the update (no spills). A block whose
    // rotations are all small takes the short polynomial, exact to the same ulp.
    let amax = phi.iter().fold(0.0f64, |a, &f| a.max((0.5 * f).abs()));
    if amax <= HALF_ANGLE_SHORT_MAX {
        for k in 0..n {
            (sh[k], ch[k]) = sin_cos_terms::<HALF_ANGLE_SHORT_TERMS>(0.5 * phi[k]);
        }
    } else {
        for k in 0..n {
            (sh[k], ch[k]) = sin_cos_poly(0.5 * phi[k]);
        }
    }
    // The polynomial holds for |φ/2| ≤ 0.5; the rare larger rotation takes the library.
    if amax > HALF_ANGLE_POLY_MAX {
        for k in 0..n {
            if (0.5 * phi[k]).abs() > HALF_ANGLE_POLY_MAX {
                (sh[k], ch[k]) = sin_cos_fast(0.5 * phi[k]);
            }
        }
    }
}

/// Below this |φ/2| (rad) [`HALF_ANGLE_SHORT_TERMS`] terms of each series suffice: the first
/// terms left out, x⁸/9! of sin x / x and x¹⁰/10! of cos x, are below 10⁻²⁰, a ten-thousandth
/// of an ulp. A block of particles whose rotations are all that small (the common case away
/// from a crack's fragments) costs about half the full polynomial.
pub const HALF_ANGLE_SHORT_MAX: f64 = 1.0 / 64.0;

/// Terms of each series below [`HALF_ANGLE_SHORT_MAX`]: sin x = x·(1 − x²/6 + x⁴/120 −
/// x⁶/5040), cos x = 1 − x²/2 + x⁴/24 − x⁶/720 + x⁸/40320.
pub const HALF_ANGLE_SHORT_TERMS: usize = 4;

/// Where [`sin_cos_poly`] stops being exact to an ulp or two.
const HALF_ANGLE_POLY_MAX: f64 = 0.5;
