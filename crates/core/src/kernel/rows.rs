//! The square row path: a pair run's right and upper bonds computed straight from the rows.
//!
//! A square grid's row of nodes `first .. first + m` with its right bonds (to `first + q + 1`)
//! and upper bonds (to `first + q + stride`) sits in the slots interleaved — right q, upper q,
//! right q + 1, … — the tiling's lattice order, which fixes every sum's order. Lining those
//! slots up with the rows' contiguous state took a shuffle per value, and a round trip through
//! the block arrays. Instead [`RunBonds`] keeps a copy of the run bonds' frames and
//! stiffnesses in run order (a run's right bonds, then its upper ones), made with the system
//! and kept by its `break_bond`, and the step computes a run's beams from the rows in one
//! vectorised loop a side, then adds the forces row by row.
//!
//! Same bits as bond by bond: every value is [`super::beam`] on the same operands, each
//! particle's additions come in slot order, a run's energies go to the tile's lanes at their
//! slot positions, and breaks are booked in slot order.

use super::{beam, breaks_by_rule, Bonds, Lanes, Particles, TileOut};
use crate::system::System;
use crate::tiles::PairRun;

/// Most pairs of a run.
pub(super) const RUN_MAX: usize = crate::tiles::MAX_PAIR_RUN as usize;

/// Marks a slot outside every pair run.
const NOT_IN_RUN: u32 = u32::MAX;

/// The frames and stiffnesses of every pair run's bonds, run by run, each run's right bonds
/// then its upper ones: a copy of the system's slot arrays, made with the system and kept equal
/// to them by [`System::break_bond`] (the break energies are read from the slots).
#[derive(Clone, Debug, Default)]
pub(crate) struct RunBonds {
    /// Where run r's parameters begin.
    start: Vec<u32>,
    /// Index of each slot's copy, or [`NOT_IN_RUN`].
    of_slot: Vec<u32>,
    bl: Vec<f64>,
    il: Vec<f64>,
    c: Vec<f64>,
    s: Vec<f64>,
    ea: Vec<f64>,
    ei: Vec<f64>,
    ga: Vec<f64>,
}

impl RunBonds {
    /// The copy of `sys`'s run bonds as they are now.
    pub(crate) fn of(sys: &System) -> RunBonds {
        let pairs = &sys.tiles().pairs;
        let n: usize = pairs.iter().map(|r| 2 * r.nodes as usize).sum();
        let mut rb = RunBonds {
            start: Vec::with_capacity(pairs.len()),
            of_slot: vec![NOT_IN_RUN; sys.slots()],
            bl: Vec::with_capacity(n),
            il: Vec::with_capacity(n),
            c: Vec::with_capacity(n),
            s: Vec::with_capacity(n),
            ea: Vec::with_capacity(n),
            ei: Vec::with_capacity(n),
            ga: Vec::with_capacity(n),
        };
        for r in pairs {
            rb.start.push(rb.bl.len() as u32);
            for side in 0..2 {
                for q in 0..r.nodes as usize {
                    let k = r.slot as usize + 2 * q + side;
                    rb.of_slot[k] = rb.bl.len() as u32;
                    rb.bl.push(sys.bl[k]);
                    rb.il.push(sys.bil[k]);
                    rb.c.push(sys.bc[k]);
                    rb.s.push(sys.bs[k]);
                    rb.ea.push(sys.bea[k]);
                    rb.ei.push(sys.bei[k]);
                    rb.ga.push(sys.bga[k]);
                }
            }
        }
        rb
    }

    /// The bond in `slot` broke: what [`System::break_bond`] does to the slot arrays.
    pub(crate) fn broke(&mut self, slot: usize) {
        let at = self.of_slot[slot];
        if at != NOT_IN_RUN {
            let at = at as usize;
            self.ea[at] = 0.0;
            self.ei[at] = 0.0;
            self.ga[at] = 0.0;
        }
    }
}

/// A run's per-bond results, `[right, upper]` by pair: cleared once per tile.
pub(super) struct RunOut {
    e: [[f64; RUN_MAX]; 2],
    gx: [[f64; RUN_MAX]; 2],
    gy: [[f64; RUN_MAX]; 2],
    mi: [[f64; RUN_MAX]; 2],
    mj: [[f64; RUN_MAX]; 2],
}

impl RunOut {
    pub(super) fn new() -> RunOut {
        let z = [[0.0; RUN_MAX]; 2];
        RunOut { e: z, gx: z, gy: z, mi: z, mj: z }
    }
}

/// The contiguous state of one field for a run: the row `a ..= a + m` and the row above,
/// `c .. c + m`.
#[inline(always)]
fn rows<'a>(q: *mut f64, a: usize, c: usize, m: usize) -> (&'a [f64], &'a [f64]) {
    // SAFETY: the run matches its slots' particles, whose indices are below `np` (both
    // validated with the system, see `Particles::of`); nothing writes these entries during
    // the bond pass. The slices do not outlive the bond pass that makes them.
    unsafe { (std::slice::from_raw_parts(q.add(a), m + 1), std::slice::from_raw_parts(q.add(c), m)) }
}

/// Pair run `ri` (`r`, from tile position `at`): beams, breaks, energies into the tile's
/// lanes, forces into the particles.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn run<const FRACTURE: bool>(b: &Bonds, rb: &RunBonds, p: Particles, ri: usize, r: &PairRun, at: usize, dt_s: f64, ro: &mut RunOut, lanes: &mut Lanes, out: &mut TileOut) {
    let m = r.nodes as usize;
    let (a, c) = (r.first as usize, (r.first + r.stride) as usize);
    beams(rb, p, rb.start[ri] as usize, m, a, c, ro);
    if FRACTURE {
        // The break energies in slot order: right q at 2q, upper q at 2q + 1.
        let crit = &b.bcrit[r.slot as usize..r.slot as usize + 2 * m];
        let any = (0..m).fold(false, |x, q| x | (ro.e[0][q] >= crit[2 * q]) | (ro.e[1][q] >= crit[2 * q + 1]));
        if any {
            breaks(b, p, r, dt_s, ro, out);
        }
    }
    lanes.add_pairs(at, &ro.e[0][..m], &ro.e[1][..m]);
    forces(p, m, a, c, ro);
}

/// Both bonds of every pair of the run, from the rows: the operands of [`super::gather`] and
/// [`super::beam_block`], in a loop a side the compiler vectorises.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn beams(rb: &RunBonds, p: Particles, o0: usize, m: usize, a: usize, c: usize, ro: &mut RunOut) {
    let ((ux, uxv), (uy, uyv), (sh, shv), (ch, chv), (ph, phv)) = (rows(p.ux, a, c, m), rows(p.uy, a, c, m), rows(p.sh, a, c, m), rows(p.ch, a, c, m), rows(p.phi, a, c, m));
    for side in 0..2 {
        let at = o0 + side * m..o0 + (side + 1) * m;
        let (bl, il, bc, bs, ea, ei, ga) = (&rb.bl[at.clone()], &rb.il[at.clone()], &rb.c[at.clone()], &rb.s[at.clone()], &rb.ea[at.clone()], &rb.ei[at.clone()], &rb.ga[at]);
        // The far particle: q + 1 of the row (the right bond) or q of the row above (the upper).
        let (fx, fy, fs, fc, fp) = if side == 0 { (&ux[1..], &uy[1..], &sh[1..], &ch[1..], &ph[1..]) } else { (uxv, uyv, shv, chv, phv) };
        let (e, gx, gy, mi, mj) = (&mut ro.e[side][..m], &mut ro.gx[side][..m], &mut ro.gy[side][..m], &mut ro.mi[side][..m], &mut ro.mj[side][..m]);
        let (fx, fy, fs, fc, fp, ux, uy, sh, ch, ph) = (&fx[..m], &fy[..m], &fs[..m], &fc[..m], &fp[..m], &ux[..m], &uy[..m], &sh[..m], &ch[..m], &ph[..m]);
        for q in 0..m {
            // The operands `gather` forms.
            let (shi, chi) = (sh[q], ch[q]);
            let o = beam(fx[q] - ux[q], fy[q] - uy[q], shi * fc[q] + chi * fs[q], chi * fc[q] - shi * fs[q], fp[q] - ph[q], bl[q], il[q], bc[q], bs[q], ea[q], ei[q], ga[q]);
            e[q] = o.e;
            gx[q] = o.gx;
            gy[q] = o.gy;
            mi[q] = o.mi;
            mj[q] = o.mj;
        }
    }
}

/// The rare path: the run's bonds at their break energy, in slot order (right q, upper q, …),
/// booked as [`super::broken_bond`] books them.
#[cold]
#[inline(never)]
fn breaks(b: &Bonds, p: Particles, r: &PairRun, dt_s: f64, ro: &mut RunOut, out: &mut TileOut) {
    let m = r.nodes as usize;
    let (a, c) = (r.first as usize, (r.first + r.stride) as usize);
    let ((ux, uxv), (uy, uyv), (sh, shv), (ch, chv), (ph, phv)) = (rows(p.ux, a, c, m), rows(p.uy, a, c, m), rows(p.sh, a, c, m), rows(p.ch, a, c, m), rows(p.phi, a, c, m));
    for q in 0..m {
        for side in 0..2 {
            let k = r.slot as usize + 2 * q + side;
            if ro.e[side][q] < b.bcrit[k] {
                continue;
            }
            let (i, j) = (a + q, if side == 0 { a + q + 1 } else { c + q });
            if b.rule != crate::system::BreakRule::Energy {
                // The far particle's state, then the operands `beams` forms.
                let (fx, fy, fs, fc, fp) = if side == 0 { (ux[q + 1], uy[q + 1], sh[q + 1], ch[q + 1], ph[q + 1]) } else { (uxv[q], uyv[q], shv[q], chv[q], phv[q]) };
                let (shi, chi) = (sh[q], ch[q]);
                if !breaks_by_rule(b, k, fx - ux[q], fy - uy[q], shi * fc + chi * fs, chi * fc - shi * fs, fp - ph[q]) {
                    continue;
                }
            }
            let w = super::instant::let_go(b, p, k, i, j, dt_s, ro.e[side][q], [ro.gx[side][q], ro.gy[side][q], ro.mi[side][q], ro.mj[side][q]], out);
            ro.e[side][q] = 0.0;
            if w == 0.0 {
                ro.gx[side][q] = 0.0;
                ro.gy[side][q] = 0.0;
                ro.mi[side][q] = 0.0;
                ro.mj[side][q] = 0.0;
            } else {
                ro.gx[side][q] *= w;
                ro.gy[side][q] *= w;
                ro.mi[side][q] *= w;
                ro.mj[side][q] *= w;
            }
        }
    }
}

/// The run's forces, row by row: particle `a + q` takes −(right bond q − 1), +(right bond q),
/// +(upper bond q), particle `c + q` −(upper bond q) — each particle's additions in slot order,
/// the same operations as [`super::scatter`], with contiguous loads and stores.
#[inline(always)]
fn forces(p: Particles, m: usize, a: usize, c: usize, ro: &RunOut) {
    // SAFETY: the run matches its slots' particles and their indices are below `np` (both
    // validated with the system, see `Particles::of`); a ..= a + m and c .. c + m are disjoint
    // (stride > m); tiles running at the same time share no particle, so no other task writes
    // them.
    let rows_mut = |q: *mut f64| unsafe { (std::slice::from_raw_parts_mut(q.add(a), m + 1), std::slice::from_raw_parts_mut(q.add(c), m)) };
    // Per component: the particle arrays, what the first particle of a bond adds, what the
    // second subtracts.
    for ((near, far), [mine_r, mine_u], [theirs_r, theirs_u]) in [(rows_mut(p.fx), &ro.gx, &ro.gx), (rows_mut(p.fy), &ro.gy, &ro.gy), (rows_mut(p.fphi), &ro.mi, &ro.mj)] {
        add_rows(near, far, &mine_r[..m], &mine_u[..m], &theirs_r[..m], &theirs_u[..m]);
    }
}

/// One component of [`forces`]. Each array its own reference, so the compiler knows that none
/// overlaps another (no run-time overlap checks).
#[inline(always)]
fn add_rows(near: &mut [f64], far: &mut [f64], mine_r: &[f64], mine_u: &[f64], theirs_r: &[f64], theirs_u: &[f64]) {
    let m = mine_r.len();
    let (near, far, mine_u, theirs_r, theirs_u) = (&mut near[..m + 1], &mut far[..m], &mine_u[..m], &theirs_r[..m], &theirs_u[..m]);
    // The first particle: no right bond before it in the run.
    near[0] = (near[0] + mine_r[0]) + mine_u[0];
    for q in 1..m {
        near[q] = ((near[q] - theirs_r[q - 1]) + mine_r[q]) + mine_u[q];
    }
    near[m] -= theirs_r[m - 1];
    for q in 0..m {
        far[q] -= theirs_u[q];
    }
}
