//! Aggregation against hand-computed values, and the perturbation generator's statistics.

use brittle_core::{honeycomb_grid, square_grid, LatticeKind};
use brittle_ensemble::aggregate::{ci95, mean_sd, welch_p, welch_p_vs_exact};
use brittle_ensemble::perturb::{perturb, RealisationKey};

#[test]
fn aggregation_matches_hand_computed_values() {
    // Reference values computed independently (30-digit arithmetic with the regularized
    // incomplete beta function): t(0.975, 3) = 3.182446305…, Welch df = 4.4117647…,
    // p = 0.1515805048…; the one-sample limit p = 0.1482201462….
    let a = [1.0, 2.0, 3.0, 4.0];
    let b = [2.0, 4.0, 6.0, 8.0];
    let (m, sd) = mean_sd(&a);
    assert!((m - 2.5).abs() < 1e-15);
    assert!((sd - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
    let (lo, hi) = ci95(&a).unwrap();
    let half = 3.182_446_305_283_708 * (5.0f64 / 3.0).sqrt() / 2.0;
    assert!((lo - (2.5 - half)).abs() < 1e-9 && (hi - (2.5 + half)).abs() < 1e-9, "{lo} {hi}");
    let p = welch_p(&a, &b).unwrap();
    assert!((p - 0.151_580_504_845_304).abs() < 1e-9, "welch p {p}");
    let p1 = welch_p_vs_exact(&b, 2.5).unwrap();
    assert!((p1 - 0.148_220_146_212_128).abs() < 1e-9, "one-sample limit p {p1}");
    // A sample of one has no variance: no test.
    assert!(welch_p(&b, &[2.5]).is_none());
    assert!(ci95(&[1.0]).is_none());
}

fn key(kind: LatticeKind, level: f64, index: u32) -> RealisationKey {
    RealisationKey { study_seed: 2015, kind, level, index }
}

#[test]
fn perturbation_mean_displacement_matches_the_level() {
    // Disc radius 1.5·r̃Δ gives E|Δ| = r̃Δ; over ~30 000 nodes the standard error of the mean is
    // ~0.35/√30000 ≈ 0.2 % of the level, and the clamped rows (1.3 % of the nodes, moving along
    // the edge only) pull the mean down by ~0.5 %: within 3 %.
    let g = square_grid(200, 0.305, 0.23, 2, true).unwrap();
    for level in [0.002, 0.04, 0.16] {
        let p = perturb(&g, level, &key(LatticeKind::Square, level, 0)).unwrap();
        let rel = (p.mean_displacement - level).abs() / level;
        assert!(rel < 0.03, "level {level}: realised {}", p.mean_displacement);
        assert_eq!(p.rejected_draws, 0);
    }
}

#[test]
fn perturbation_depends_only_on_its_key() {
    let g = honeycomb_grid(46, 0.305, 0.23, 5, 0.1).unwrap();
    let k = key(LatticeKind::Honeycomb, 0.16, 3);
    let a = perturb(&g, 0.16, &k).unwrap();
    let c = perturb(&g, 0.16, &key(LatticeKind::Honeycomb, 0.16, 4)).unwrap();
    let moved = a.grid.x.iter().zip(&c.grid.x).filter(|(p, q)| p != q).count();
    assert!(moved > g.len() / 2, "another realisation index must give other positions");
    // Common random numbers: another crack length, same key, same positions.
    let g2 = honeycomb_grid(46, 0.305, 0.23, 20, 0.1).unwrap();
    let d = perturb(&g2, 0.16, &k).unwrap();
    assert_eq!(a.grid.x, d.grid.x);
    // Clamped nodes move only along their edge.
    for p in 0..g.len() {
        if g.top_edge[p] || g.bottom_edge[p] {
            assert_eq!(a.grid.y[p], g.y[p]);
        }
    }
}

#[test]
fn perturbation_that_cannot_keep_the_topology_is_refused() {
    let g = square_grid(40, 0.305, 0.23, 2, true).unwrap();
    let e = perturb(&g, 0.6, &key(LatticeKind::Square, 0.6, 0)).unwrap_err();
    assert!(e.contains("cannot keep the topology"), "{e}");
}

#[test]
fn wilson_fisher_and_holm_match_hand_computed_values() {
    use brittle_ensemble::stats::{fisher_exact, holm, wilson95};
    // Wilson 3/10, z = 1.959964: centre (0.3 + z²/20)/(1 + z²/10) = 0.355 51, half-width
    // z/(1 + z²/10)·√(0.021 + z²/400) = 0.247 71 → (0.107 79, 0.603 22).
    let (lo, hi) = wilson95(3, 10).unwrap();
    assert!((lo - 0.107_791).abs() < 2e-6 && (hi - 0.603_222).abs() < 2e-6, "{lo} {hi}");
    // 0 of 20: the interval still has width, (0, z²/(n + z²)) = (0, 0.161 125).
    let (lo, hi) = wilson95(0, 20).unwrap();
    assert!(lo.abs() < 1e-15 && (hi - 0.161_125).abs() < 2e-6, "{lo} {hi}");
    assert!(wilson95(0, 0).is_none());
    // Fisher: the tea-tasting table [[3, 1], [1, 3]]: P = (1 + 16 + 16 + 1)/70 = 34/70.
    let p = fisher_exact(3, 1, 1, 3).unwrap();
    assert!((p - 34.0 / 70.0).abs() < 1e-12, "{p}");
    // [[1, 9], [11, 3]]: R's fisher.test gives p = 0.002 759 456.
    let p = fisher_exact(1, 9, 11, 3).unwrap();
    assert!((p - 0.002_759_456).abs() < 1e-8, "{p}");
    // Identical proportions: p = 1. No runs on one side: no test.
    assert!((fisher_exact(5, 5, 5, 5).unwrap() - 1.0).abs() < 1e-12);
    assert!(fisher_exact(0, 0, 3, 4).is_none());
    // Holm over {0.01, 0.04, 0.03} (m = 3): 0.03, then max(0.03, 2·0.03) = 0.06, then
    // max(0.06, 0.04) = 0.06; a missing test is not in the family.
    let h = holm(&[Some(0.01), Some(0.04), None, Some(0.03)]);
    assert_eq!(h.len(), 4);
    let close = |a: Option<f64>, b: f64| a.is_some_and(|a| (a - b).abs() < 1e-15);
    assert!(close(h[0], 0.03) && close(h[1], 0.06) && h[2].is_none() && close(h[3], 0.06), "{h:?}");
    assert!(close(holm(&[Some(0.6), Some(0.7)])[1], 1.0), "capped at 1");
}

#[test]
fn a_study_with_a_repeated_level_or_crack_is_refused() {
    use brittle_ensemble::study::Study;
    let text = |levels: &str, cracks: &str| {
        format!("seed = 1\nlevels = {levels}\nrealisations = 2\ncracks = {cracks}\n[scene]\nlattice = \"honeycomb\"\nnx = 8\n")
    };
    let e = Study::parse(&text("[0.0, 0.04, 0.04]", "[3]"), "s.toml").unwrap().plan("s.toml").unwrap_err().to_string();
    assert!(e.starts_with("s.toml: levels: 0.04 appears twice"), "{e}");
    let e = Study::parse(&text("[0.0]", "[3, 4, 3]"), "s.toml").unwrap().plan("s.toml").unwrap_err().to_string();
    assert!(e.starts_with("s.toml: cracks: 3 appears twice"), "{e}");
}
