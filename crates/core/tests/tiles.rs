//! The step's tiling: every bond in one tile, tiles of one parity sharing no particle, every
//! particle owned by the last tile touching it, on regular, segmented and perturbed grids.

mod common;
use brittle_core::tiles::{is_valid, sequence, tile, TILE_BONDS};
use common::*;

fn check(name: &str, l: &brittle_core::Lattice, x: &[f64], y: &[f64]) -> usize {
    let t = tile(x, y, &l.bi, &l.bj);
    assert!(is_valid(l.particles(), &l.bi, &l.bj, &t), "{name}: invalid tiling");
    assert_eq!(t.len(), l.bonds().div_ceil(TILE_BONDS), "{name}: tiles of {TILE_BONDS} bonds");
    t.len()
}

#[test]
fn tiles_are_valid_on_square_honeycomb_segmented_and_perturbed_grids() {
    for nx in [20, 200, 400] {
        let l = small_square(nx, 2);
        check(&format!("square {nx}"), &l, &l.x, &l.y);
    }
    for (cells, segments) in [(46, 1), (46, 3), (90, 2)] {
        let l = small_honeycomb(cells, 3, segments);
        check(&format!("honeycomb {cells}/{segments}"), &l, &l.x, &l.y);
    }
    // Node jitter of 0.16 of a spacing (the largest shipped level) keeps a valid tiling.
    let l = small_square(200, 2);
    let mut r = rng(12);
    let h = 0.16 * (l.x[1] - l.x[0]).abs();
    let x: Vec<f64> = l.x.iter().map(|&v| v + uniform(&mut r, -h, h)).collect();
    let y: Vec<f64> = l.y.iter().map(|&v| v + uniform(&mut r, -h, h)).collect();
    assert_eq!(check("perturbed square", &l, &x, &y), 15);
}

#[test]
fn a_tiling_with_two_even_tiles_on_one_particle_is_refused() {
    let l = small_square(200, 2);
    let mut t = tile(&l.x, &l.y, &l.bi, &l.bj);
    // Swap the first bonds of tiles 0 and 2: each now touches the other's particles.
    let (a, b) = (t.bond_start[0], t.bond_start[2]);
    t.order.swap(a, b);
    assert!(!is_valid(l.particles(), &l.bi, &l.bj, &t));
}

#[test]
fn one_thread_sequence_keeps_even_tiles_before_their_odd_neighbours() {
    assert_eq!(sequence(1), vec![0]);
    assert_eq!(sequence(2), vec![0, 1]);
    assert_eq!(sequence(4), vec![0, 2, 1, 3]);
    assert_eq!(sequence(7), vec![0, 2, 1, 4, 3, 6, 5]);
    for n in 1..40 {
        let s = sequence(n);
        let mut pos = vec![0; n];
        for (i, &t) in s.iter().enumerate() {
            pos[t] = i;
        }
        for t in (1..n).step_by(2) {
            assert!(pos[t - 1] < pos[t] && (t + 1 >= n || pos[t + 1] < pos[t]), "n = {n}: odd tile {t} before an even neighbour");
        }
    }
}


#[test]
fn square_rows_are_pair_runs_and_a_honeycomb_has_none() {
    // A square grid's slots are mostly (right, upper) pairs of one row, which the step computes
    // row by row. Left out: row ends (an upper bond alone), the top row, the pre-crack, and the
    // row at each tile boundary whose right bonds (midpoints on the row) fall in one tile and
    // its upper bonds (half a spacing higher) in the next. Measured 56 326 of 59 648 slots
    // (0.944) at nx = 200 (0.928 while runs were cut at every block); the bound sits just
    // under it, so a change that loses the row path fails here, not only in a benchmark. The
    // honeycomb's walls never pair that way.
    let l = small_square(200, 2);
    let t = tile(&l.x, &l.y, &l.bi, &l.bj);
    let paired: usize = t.pairs.iter().map(|r| 2 * r.nodes as usize).sum();
    assert!(paired as f64 >= 0.94 * l.bonds() as f64 && paired < l.bonds(), "{paired} of {} slots in pair runs", l.bonds());
    assert!(t.pairs.iter().all(|r| r.stride > r.nodes), "a run longer than its stride");
    let h = small_honeycomb(46, 3, 1);
    assert!(tile(&h.x, &h.y, &h.bi, &h.bj).pairs.is_empty());
}

#[test]
fn a_pair_run_that_does_not_match_the_slots_is_refused() {
    let l = small_square(200, 2);
    let mut t = tile(&l.x, &l.y, &l.bi, &l.bj);
    t.pairs[5].stride += 1;
    assert!(!is_valid(l.particles(), &l.bi, &l.bj, &t));
    let mut t = tile(&l.x, &l.y, &l.bi, &l.bj);
    t.pairs[5].nodes += 1;
    assert!(!is_valid(l.particles(), &l.bi, &l.bj, &t));
}
