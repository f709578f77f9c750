//! Voronoi foams: the cells tile their rectangle, the network is a planar graph of (mostly)
//! three-wall junctions, the same seed gives the same network, regularity 1 gives back the
//! regular honeycomb, and Poisson seeds give Poisson–Voronoi cells (area CV 0.529).

use brittle_core::lattice::voronoi::{voronoi_grid, SeedRule, VoronoiSpec};
use brittle_core::lattice::Grid;

fn spec(seeds: SeedRule, seed: u64, skin: bool) -> VoronoiSpec {
    VoronoiSpec { seeds, seed, lloyd_steps: 0, stretch_y: 1.0, merge_below: 0.25, skin }
}

/// The strip's rectangle, 46 honeycomb cells across.
const W: f64 = 0.305;
const H: f64 = 0.23;
fn wall_length() -> f64 {
    W / (46.0 * 3f64.sqrt())
}

fn degrees(g: &Grid) -> Vec<usize> {
    let mut d = vec![0; g.len()];
    for w in &g.walls {
        d[w.i as usize] += 1;
        d[w.j as usize] += 1;
    }
    d
}

fn on_box(g: &Grid, p: usize) -> bool {
    let tol = 1e-9 * g.spacing_m;
    g.x[p] <= tol || g.y[p] <= tol || g.x[p] >= g.width_m - tol || g.y[p] >= g.height_m - tol
}

#[test]
fn a_skinned_foam_tiles_its_rectangle_as_a_planar_graph() {
    for (rule, seed) in [(SeedRule::HardCore { regularity: 0.3 }, 1), (SeedRule::HardCore { regularity: 0.9 }, 2), (SeedRule::Jittered { amplitude: 0.4 }, 3), (SeedRule::Poisson, 4)] {
        let l = wall_length();
        let g = voronoi_grid(&spec(rule.clone(), seed, true), W, H, l, 0.1 * l).unwrap();
        // The cells cover the rectangle: their areas sum to w·h up to rounding of ~10⁴ terms.
        let area: f64 = (0..g.cells()).map(|c| g.cell_area(c)).sum();
        assert!((area / (W * H) - 1.0).abs() < 1e-12, "{rule:?}: cells cover {area} of {}", W * H);
        // Euler for a connected planar graph: V − E + F = 1 with F the bounded faces.
        let euler = g.len() as i64 - g.walls.len() as i64 + g.cells() as i64;
        assert_eq!(euler, 1, "{rule:?}: V {} E {} F {}", g.len(), g.walls.len(), g.cells());
        // Inside, three walls meet at a junction; a merged short wall makes a four-wall one (two
        // in a chain a five-wall one).
        let d = degrees(&g);
        let inner: Vec<usize> = (0..g.len()).filter(|&p| !on_box(&g, p)).map(|p| d[p]).collect();
        let share = |k: usize| inner.iter().filter(|&&d| d == k).count() as f64 / inner.len() as f64;
        assert!(inner.iter().all(|&k| k >= 3), "{rule:?}: a junction of fewer than three walls");
        // Merging the walls under L/4 leaves most junctions three-wall: measured 0.83 (δ = 0.3),
        // 0.82 (Poisson, whose cells have the most short walls), 0.89 (jitter 0.4) and 0.99 at
        // δ = 0.9, near the honeycomb, where hardly a wall is short.
        let floor = if matches!(rule, SeedRule::HardCore { regularity } if regularity > 0.8) { 0.98 } else { 0.8 };
        assert!(share(3) > floor, "{rule:?}: {} of the junctions three-wall", share(3));
    }
}

#[test]
fn the_same_seed_gives_the_same_foam_and_another_seed_another() {
    let l = wall_length();
    let a = voronoi_grid(&spec(SeedRule::HardCore { regularity: 0.6 }, 11, false), W, H, l, 0.1 * l).unwrap();
    let b = voronoi_grid(&spec(SeedRule::HardCore { regularity: 0.6 }, 11, false), W, H, l, 0.1 * l).unwrap();
    let c = voronoi_grid(&spec(SeedRule::HardCore { regularity: 0.6 }, 12, false), W, H, l, 0.1 * l).unwrap();
    assert_eq!(a.x.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), b.x.iter().map(|v| v.to_bits()).collect::<Vec<_>>());
    assert_eq!(a.y.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), b.y.iter().map(|v| v.to_bits()).collect::<Vec<_>>());
    assert_eq!(a.walls, b.walls);
    assert_ne!(a.x, c.x);
}

#[test]
fn regularity_one_is_the_regular_honeycomb() {
    // A rectangle of whole cells (√3·L across, 1.5·L a row): the hexagonal seed lattice's
    // Voronoi cells are regular hexagons of side L, and at δ = 1 no seed can move.
    let l = 1e-3;
    let (w, h) = (20.0 * 3f64.sqrt() * l, 14.0 * 1.5 * l);
    let g = voronoi_grid(&spec(SeedRule::HardCore { regularity: 1.0 }, 5, false), w, h, l, 0.1 * l).unwrap();
    // The seeds of the outer rows can still move towards the rectangle's sides (nothing is
    // beyond them), so the walls within three cells of a side are left out.
    let far = |p: u32| {
        let (px, py) = (g.x[p as usize], g.y[p as usize]);
        px.min(w - px).min(py).min(h - py) > 3.0 * 3f64.sqrt() * l
    };
    let inner_walls: Vec<f64> = g
        .walls
        .iter()
        .filter(|wl| far(wl.i) && far(wl.j))
        .map(|wl| (g.x[wl.j as usize] - g.x[wl.i as usize]).hypot(g.y[wl.j as usize] - g.y[wl.i as usize]))
        .collect();
    assert!(inner_walls.len() > 200, "{} inner walls", inner_walls.len());
    let worst = inner_walls.iter().map(|&len| (len / l - 1.0).abs()).fold(0.0, f64::max);
    // The circumcentres of unit triangles, computed in floating point: 1e-12 of L.
    assert!(worst < 1e-12, "inner walls differ from L by up to {worst} L");
}

#[test]
fn poisson_seeds_give_poisson_voronoi_cells() {
    // The Poisson–Voronoi cell's area has a coefficient of variation of 0.529 (variance 0.280
    // of the mean area squared). Cells touching the rectangle are clipped and left out. Over
    // four foams of ~2000 inner cells the CV's standard error is about 0.529/√(2·8000) ≈ 0.004
    // (plus the spread of the fourth moment): 0.02 is five of them.
    let l = wall_length();
    let mut areas = Vec::new();
    for seed in 0..4 {
        let g = voronoi_grid(&spec(SeedRule::Poisson, seed, false), W, H, l, 0.1 * l).unwrap();
        for c in 0..g.cells() {
            if g.cell(c).iter().all(|&p| !on_box(&g, p as usize)) {
                areas.push(g.cell_area(c));
            }
        }
    }
    let n = areas.len() as f64;
    let mean = areas.iter().sum::<f64>() / n;
    let cv = (areas.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt() / mean;
    assert!((cv - 0.529).abs() < 0.02, "area CV {cv} over {n} cells");
}

mod periodic {
    use super::*;
    use brittle_core::lattice::voronoi::voronoi_cell;
    use brittle_core::properties::{gradient_stiffness, honeycomb_cell, Constants, Rotations};
    use brittle_core::Material;

    #[test]
    fn a_periodic_foam_is_a_graph_on_the_torus() {
        // On a torus V − E + F = 0, and the cells' areas sum to the period's.
        for (rule, seed) in [(SeedRule::HardCore { regularity: 0.3 }, 1), (SeedRule::HardCore { regularity: 0.9 }, 2), (SeedRule::Poisson, 3)] {
            let l = 1e-3;
            let c = voronoi_cell(&spec(rule.clone(), seed, false), 8, 10, l, 0.1 * l).unwrap();
            assert_eq!(c.len() as i64 - c.walls.len() as i64 + c.cells.len() as i64, 0, "{rule:?}: V {} E {} F {}", c.len(), c.walls.len(), c.cells.len());
            let area: f64 = c
                .cells
                .iter()
                .map(|lp| {
                    let p: Vec<(f64, f64)> = lp.iter().map(|&(n, s)| c.image(n, s)).collect();
                    0.5 * (0..p.len()).map(|k| p[k].0 * p[(k + 1) % p.len()].1 - p[(k + 1) % p.len()].0 * p[k].1).sum::<f64>()
                })
                .sum();
            assert!((area / c.area_m2() - 1.0).abs() < 1e-12, "{rule:?}: cells cover {area} of {}", c.area_m2());
        }
    }

    #[test]
    fn a_periodic_foam_of_regularity_one_has_the_honeycombs_moduli() {
        // At δ = 1 no seed of the periodic hexagonal seed lattice can move: the foam is the
        // periodic honeycomb, and its homogenised constants are the honeycomb cell's to
        // round-off, for walls that bend (6 beams) and for the paper's one beam.
        let (l, t) = (1e-3, 0.1);
        for segments in [1u32, 6] {
            let foam = voronoi_cell(&spec(SeedRule::HardCore { regularity: 1.0 }, 9, false), 4, 6, l, t * l).unwrap();
            let hc = honeycomb_cell(4, 6, l, t).unwrap();
            let k = |c| Constants::from_stiffness(&gradient_stiffness(c, segments, &Material::NILSSON_STEEL, 1e-3, Rotations::Free).unwrap()).unwrap();
            let (a, b) = (k(&foam), k(&hc));
            for (name, x, y) in [("E1", a.e1_pa, b.e1_pa), ("E2", a.e2_pa, b.e2_pa), ("nu12", a.nu12, b.nu12), ("G12", a.g12_pa, b.g12_pa)] {
                assert!((x / y - 1.0).abs() < 1e-9, "{segments} beams: {name} {x} against the honeycomb's {y}");
            }
        }
    }
}

mod irregularity {
    use super::*;
    use brittle_core::lattice::voronoi::voronoi_cell;
    use brittle_core::properties::{gradient_stiffness, Constants, Rotations};
    use brittle_core::Material;

    /// Young's modulus over E_s·(ρ*/ρ)³ (the bending-dominated scaling) of ten periodic foams.
    fn scaled_moduli(regularity: f64) -> Vec<f64> {
        let (l, t) = (1e-3, 0.1);
        (0..10)
            .map(|seed| {
                let c = voronoi_cell(&spec(SeedRule::HardCore { regularity }, seed, false), 16, 18, l, t * l).unwrap();
                let k = Constants::from_stiffness(&gradient_stiffness(&c, 6, &Material::NILSSON_STEEL, 1e-3, Rotations::Free).unwrap()).unwrap();
                0.5 * (k.e1_pa + k.e2_pa) / Material::NILSSON_STEEL.e_pa / c.wall_area_fraction().powi(3)
            })
            .collect()
    }

    #[test]
    fn irregular_foams_are_stiffer_than_the_honeycomb_at_the_same_density() {
        // The 2D Voronoi literature (Zhu, Hobdell & Windle 2001): at a given relative density
        // the more irregular foam has the larger Young's modulus. The regular honeycomb of walls
        // of six beams holds E*/(E_s ρ*³) = 1.459; δ = 0.3 foams, ten of 16 × 18 cells, must lie
        // above it by more than three standard errors of their mean.
        let regular = scaled_moduli(1.0)[0];
        assert!((regular - 1.459).abs() < 1e-3, "regular {regular}");
        let foams = scaled_moduli(0.3);
        let n = foams.len() as f64;
        let mean = foams.iter().sum::<f64>() / n;
        let se = (foams.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt();
        assert!(mean - regular > 3.0 * se, "δ = 0.3: {mean} ± {se} against the honeycomb's {regular}");
    }
}

mod triangular {
    use brittle_core::properties::{gradient_stiffness, triangular_cell, Constants, Rotations};
    use brittle_core::Material;

    #[test]
    fn the_triangular_lattice_is_isotropic() {
        // Six-fold symmetry makes a 2D lattice's stiffness isotropic: E1 = E2 and
        // G12 = E/(2(1 + ν)), to round-off, on cells of several sizes; its beams' shear and
        // bending lower ν below the central-force lattice's 1/3 (the square grid has ν = 0 and
        // G12 = E/5.2, far from isotropic).
        for (nx, ny) in [(2, 2), (4, 4), (6, 8)] {
            let c = triangular_cell(nx, ny, 1e-3).unwrap();
            let k = Constants::from_stiffness(&gradient_stiffness(&c, 1, &Material::NILSSON_STEEL, 1e-3, Rotations::Free).unwrap()).unwrap();
            assert!((k.e1_pa / k.e2_pa - 1.0).abs() < 1e-9, "{nx}×{ny}: E1 {} E2 {}", k.e1_pa, k.e2_pa);
            let iso = k.e1_pa / (2.0 * (1.0 + k.nu12));
            assert!((k.g12_pa / iso - 1.0).abs() < 1e-9, "{nx}×{ny}: G12 {} against E/(2(1 + ν)) {iso}", k.g12_pa);
            assert!(k.nu12 > 0.0 && k.nu12 < 1.0 / 3.0, "ν {}", k.nu12);
        }
    }
}

/// The foam strip's pre-crack: its first n walls across the middle line cut, and what the cut
/// leaves joined to nothing — an open side cell's wall, whose other end is free — taken away
/// (a static pre-load of a strip with a loose piece has no solution). Over 30 foams of three
/// regularities: the cut walls are n, or fewer by the debris walls removed with their free
/// ends; what is left is one piece over the uncut walls; and some foams had debris, so the
/// rule was exercised (an open cell's wall crosses the middle line near the side in about a
/// third of them).
#[test]
fn a_foam_strips_pre_crack_leaves_one_piece_and_no_debris() {
    use brittle_core::lattice::cut_foam_pre_crack;
    let l = W / (30.0 * 3f64.sqrt());
    let mut with_debris = 0;
    for seed in 0..30u64 {
        let regularity = [0.3, 0.6, 0.9][seed as usize % 3];
        let mut g = voronoi_grid(&spec(SeedRule::HardCore { regularity }, seed, false), W, H, l, 0.1 * l).unwrap();
        let before = g.len();
        cut_foam_pre_crack(&mut g, 3).unwrap();
        let removed = before - g.len();
        with_debris += usize::from(removed > 0);
        assert!(removed <= 2 * brittle_core::lattice::FOAM_DEBRIS_MAX_NODES, "seed {seed}: {removed} nodes removed");
        assert!((1..=3).contains(&g.cut_walls) && g.walls.iter().filter(|w| w.cut).count() == g.cut_walls, "seed {seed}: {} walls cut", g.cut_walls);
        if removed == 0 {
            assert_eq!(g.cut_walls, 3, "seed {seed}: nothing removed, all three cut");
        }
        // One piece over the uncut walls: a walk from node 0 reaches every node.
        let mut adj = vec![Vec::new(); g.len()];
        for w in g.walls.iter().filter(|w| !w.cut) {
            adj[w.i as usize].push(w.j as usize);
            adj[w.j as usize].push(w.i as usize);
        }
        let (mut seen, mut stack) = (vec![false; g.len()], vec![0usize]);
        seen[0] = true;
        while let Some(p) = stack.pop() {
            for &q in &adj[p] {
                if !std::mem::replace(&mut seen[q], true) {
                    stack.push(q);
                }
            }
        }
        assert!(seen.iter().all(|&s| s), "seed {seed}: {} nodes apart", seen.iter().filter(|&&s| !s).count());
    }
    assert!(with_debris > 0, "no foam of 30 had debris: the rule went untried");
}
