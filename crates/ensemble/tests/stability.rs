//! Hard cases on perturbed grids: the stability limit of a perturbed honeycomb (its shortest
//! walls set it, and the estimate must see them), and a perturbed ensemble that never goes
//! unstable.

use brittle_core::dynamics::{simulate, Control, StepConfig};
use brittle_core::effects::Effects;
use brittle_core::stability::stability_limit;
use brittle_core::system::System;
use brittle_core::*;
use brittle_ensemble::perturb::{perturb, RealisationKey};
use brittle_ensemble::scene_file::SceneKeys;

#[test]
fn stability_dt_099_perturbed_honeycomb() {
    // 1e5 undamped steps at 0.99 of the estimated limit of a honeycomb perturbed at 0.16: an
    // estimate blind to the shortest walls would be optimistic and the run would blow up.
    let g = honeycomb_grid(4, 0.305, 0.23, 0, 0.1).unwrap();
    let key = RealisationKey { study_seed: 5, kind: LatticeKind::Honeycomb, level: 0.16, index: 0 };
    let p = perturb(&g, 0.16, &key).unwrap();
    let regular = Lattice::from_grid(&g, 1, 1e-4, 7900.0, MassRule::Cell, Alpha::Fixed(1e-3)).unwrap();
    let l = Lattice::from_grid(&p.grid, 1, 1e-4, 7900.0, MassRule::Cell, Alpha::Fixed(1e-3)).unwrap();
    let mut s = System::new(&l, &Material::NILSSON_STEEL, 1e-4);
    for q in 0..s.particles() {
        if l.top_edge[q] || l.bottom_edge[q] {
            s.prescribe(q);
        }
    }
    let dt_regular = stability_limit(&System::new(&regular, &Material::NILSSON_STEEL, 1e-4), 400).dt_crit_s;
    let dt = stability_limit(&s, 400).dt_crit_s;
    assert!(dt < dt_regular, "the perturbed grid's shorter walls must lower the limit ({dt:.3e} vs {dt_regular:.3e})");
    let mut k = 0u64;
    for q in 0..s.particles() {
        if !s.is_prescribed(q) {
            k = k.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            s.ux[q] = 1e-8 * ((k >> 11) as f64 / (1u64 << 53) as f64 - 0.5);
            s.uy[q] = 1e-8 * ((k >> 12) as f64 / (1u64 << 52) as f64 - 0.5);
        }
    }
    s.sync_half_angles();
    let cfg = StepConfig { dt_s: 0.99 * dt, effects: Effects { fracture: false, damping_rate_per_s: 0.0 }, max_steps: 100_000, ledger_bound: 1.0, kernel: Default::default() };
    let out = simulate(&mut s, &cfg, &mut [], &mut |_| Control::Continue);
    assert!(out.unstable.is_none(), "{:?}", out.unstable);
    // Bounded: what remains is geometric nonlinearity at strains ~1e-8/L.
    assert!(out.max_closure < 1e-4, "drift {:.2e}", out.max_closure);
}

#[test]
fn stability_perturbed_honeycomb_realisations_never_unstable() {
    // 20 realisations at r̃Δ/l0 = 0.16 (a reduced grid, the paper's damping): every one ends
    // propagated or arrested, with its ledger closed.
    let mut keys = SceneKeys { lattice: "honeycomb".into(), nx: Some(12), crack_cells: Some(3), perturbation: 0.16, ..Default::default() };
    keys.stop.max_time_s = Some(5e-3);
    for index in 0..20 {
        let key = RealisationKey { study_seed: 2015, kind: LatticeKind::Honeycomb, level: 0.16, index };
        let built = keys.build("test", Some(key)).unwrap();
        let r = run_strip(&built.scene).unwrap();
        assert!(matches!(r.status, Status::Propagated | Status::Arrested), "realisation {index}: {:?} {:?}", r.status, r.diagnostic);
        assert!(r.max_ledger_closure < 1e-5, "realisation {index}: closure {:.2e}", r.max_ledger_closure);
    }
}
