//! Issue 12 regression: the tiled step gives identical bits for every compiled copy of the
//! kernel, for one thread or two, fused or not. Cause guarded against: the step was rebuilt for
//! SIMD and threads (unsynchronised scatter, per-tile sums); a race, a reordered sum or a
//! contracted multiply-add would flip bits here long before it moved a physics result.

use brittle_core::dynamics::{simulate_in, Control, StepConfig};
use brittle_core::effects::{Effect, Effects};
use brittle_core::kernel::Kernel;
use brittle_core::pool::{Pool, Serial};
use brittle_core::system::System;
use brittle_core::*;
use brittle_ensemble::pool::RayonPool;
use rand::{RngExt, SeedableRng};

/// An effect that does nothing: its presence makes the step take the unfused path.
struct Nothing;
impl Effect for Nothing {
    fn name(&self) -> &'static str {
        "nothing"
    }
}

/// A strained, shaken 200 × 152 strip (15 tiles) whose bonds break at random fractions of
/// their initial energy, so breaks happen all through the run.
fn shaken_strip() -> System {
    let g = square_grid(200, 0.305, 0.23, 2, true).unwrap();
    let l = Lattice::from_grid(&g, 1, 1e-4, 7900.0, MassRule::Cell, Alpha::Fixed(1e-3)).unwrap();
    let mut s = System::new(&l, &Material::NILSSON_STEEL, 1e-4);
    let mut r = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1212);
    for p in 0..s.particles() {
        s.uy[p] = 2e-4 * (l.y[p] - l.crack_y_m) / (0.5 * l.height_m);
        s.ux[p] = 1e-6 * (r.random::<f64>() - 0.5);
        s.phi[p] = 1e-4 * (r.random::<f64>() - 0.5);
        s.vx[p] = 0.5 * (r.random::<f64>() - 0.5);
        s.vy[p] = 0.5 * (r.random::<f64>() - 0.5);
        if l.top_edge[p] || l.bottom_edge[p] {
            s.prescribe(p);
        }
    }
    s.sync_half_angles();
    let e0: Vec<f64> = (0..s.slots())
        .map(|k| {
            let (i, j) = s.ends(k);
            brittle_core::bond::bond_energy(&s.frame(k), &s.section(k), &s.dof(i), &s.dof(j))
        })
        .collect();
    for (k, e) in e0.iter().enumerate() {
        s.bphi_crit[k] = e * (0.9 + 0.4 * r.random::<f64>());
    }
    s
}

struct Run {
    state: Vec<u64>,
    ledger: [u64; 5],
    breaks: Vec<(u64, u32)>,
}

fn run(kernel: Kernel, pool: &dyn Pool, fused: bool) -> Run {
    let mut s = shaken_strip();
    let dt = 5e-8;
    let cfg = StepConfig { dt_s: dt, effects: Effects { fracture: true, damping_rate_per_s: 3e5 }, max_steps: 1000, ledger_bound: 1.0, kernel };
    let mut extra: Vec<Box<dyn Effect>> = if fused { Vec::new() } else { vec![Box::new(Nothing)] };
    let mut breaks = Vec::new();
    let out = simulate_in(&mut s, &cfg, pool, &mut extra, &mut |info| {
        breaks.extend(info.broken.iter().map(|&b| (info.step, b)));
        Control::Continue
    });
    assert!(out.unstable.is_none(), "{:?}", out.unstable);
    let state = [&s.ux, &s.uy, &s.phi, &s.vx, &s.vy, &s.vphi, &s.sh, &s.ch].iter().flat_map(|a| a.iter().map(|v| v.to_bits())).collect();
    let g = &out.ledger;
    Run { state, ledger: [g.strain_j, g.kinetic_j, g.broken_j, g.damped_j, out.max_closure].map(f64::to_bits), breaks }
}

#[test]
fn issue_12_step_bits_identical_across_kernels_threads_and_fusion() {
    let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let reference = run(Kernel::Dispatched, &Serial, true);
    // Breaks all through the run, but far from all bonds.
    let steps_with_breaks = {
        let mut v: Vec<u64> = reference.breaks.iter().map(|b| b.0).collect();
        v.dedup();
        v.len()
    };
    assert!(reference.breaks.len() > 100 && steps_with_breaks > 20, "{} breaks in {steps_with_breaks} steps", reference.breaks.len());
    assert!(reference.breaks.len() < 60_000);
    let variants: [(&str, Run); 4] = [
        ("portable, fused", run(Kernel::Portable, &Serial, true)),
        ("dispatched, one thread, unfused", run(Kernel::Dispatched, &Serial, false)),
        ("dispatched, two threads", two.install(|| run(Kernel::Dispatched, &RayonPool, true))),
        ("portable, two threads, unfused", two.install(|| run(Kernel::Portable, &RayonPool, false))),
    ];
    for (name, v) in &variants {
        assert_eq!(v.breaks, reference.breaks, "{name}: breaks differ");
        assert_eq!(v.ledger, reference.ledger, "{name}: ledger differs");
        let flipped = v.state.iter().zip(&reference.state).filter(|(a, b)| a != b).count();
        assert_eq!(flipped, 0, "{name}: {flipped} state values differ");
    }
}

/// FNV-1a over the run's bits: state, ledger, then every (step, bond) break. Written out (two
/// folds) so the recorded value never depends on a hashing crate's version.
fn fingerprint(r: &Run) -> u64 {
    let words = r.state.iter().chain(&r.ledger).copied().chain(r.breaks.iter().flat_map(|&(s, b)| [s, b as u64]));
    words.fold(0xcbf2_9ce4_8422_2325u64, |h, w| w.to_le_bytes().iter().fold(h, |h, &b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)))
}

/// The bits of the shaken strip's run under the `tiles-2` kernel, recorded with it before the
/// kernel's later rewrites (which must keep them, or change `KERNEL_VERSION` and this).
const TILES_2_FINGERPRINT: u64 = 0x90a9_f7b3_87de_d1e8;

#[test]
fn issue_12_kernel_rewrites_keep_the_tiles_2_bits() {
    // Cause guarded against: the step is rewritten for speed (block scratch, loop splits, the
    // row path, a pulled-force variant that was tried and measured slower on the honeycomb);
    // the other test compares the kernel's copies with each other, this one with the recorded
    // order, so a rewrite that reorders a sum fails even when all copies agree. `tiles-2`
    // (fused multiply-adds, the short half-angle series) was recorded when it was introduced;
    // every rewrite before it kept the `tiles-1` value, 0x576f_0bf5_0023_6a4b.
    let r = run(Kernel::Dispatched, &Serial, true);
    assert_eq!(fingerprint(&r), TILES_2_FINGERPRINT);
}
