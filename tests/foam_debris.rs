//! `domain.debris_max_nodes`: a pre-crack from a foam's open side may cut a dangling wall end
//! loose; the key takes such pieces away (as the built-in foam strip does), and without it the
//! piece is refused, naming it. Regression of the foam strip as a specimen file: on this foam
//! (δ = 0.8, seed 4) the 16-cell pre-crack leaves one wall end of 4 particles joined to nothing.

use brittle_ensemble::specimen_file;

/// A 40-cell foam strip (six beams per wall) held in rotation at its rows, with a 16-cell
/// pre-crack from its open left side.
fn strip(domain_extra: &str, precrack: bool) -> String {
    let crack = if precrack { "[[precracks]]\nname = \"crack\"\nfrom_m = [0.0, 0.115]\nto_m = [0.244, 0.115]\n" } else { "" };
    format!(
        r#"
scene = "specimen"
name = "foam-strip"
[lattice]
kind = "voronoi"
nx = 40
wall_segments = 6
[lattice.voronoi]
regularity = 0.8
seed = 4
relative_density = 0.1155
[material]
thickness_m = 1e-4
[domain]
rectangle_m = [[0.0, 0.0], [0.61, 0.23]]
{domain_extra}
{crack}
[[regions]]
name = "bottom"
edge = "bottom"
[[supports]]
region = "bottom"
dofs = ["ux", "uy", "phi"]
[stop]
time_s = 1e-6
"#
    )
}

#[test]
fn debris_max_nodes_takes_away_the_loose_wall_end_and_nothing_else() {
    let err = specimen_file::load(&strip("", true), "strip.toml").err().expect("refused").to_string();
    assert!(err.contains("falls into 2 pieces") && err.contains("of 4 particles"), "{err}");
    let uncut = specimen_file::load(&strip("", false), "strip.toml").unwrap();
    let b = specimen_file::load(&strip("debris_max_nodes = 8", true), "strip.toml").unwrap();
    // One grid node (a wall end) goes, with the cut wall that held it: the node and the wall's
    // five inner particles (its stub on the foam's side goes with it: a wall needs both ends).
    assert_eq!(uncut.grid.len() - b.grid.len(), 1);
    assert_eq!(b.removed_nodes, uncut.removed_nodes + 1);
    assert_eq!(uncut.lattice.particles() - b.lattice.particles(), 1 + 5);
    // The pre-crack still cuts every wall it crosses that is left.
    assert_eq!(b.precracks[0].walls.len(), b.grid.walls.iter().filter(|w| w.cut).count());
    // Too small a limit leaves the piece for the one-body check; 0 is refused.
    let err = specimen_file::load(&strip("debris_max_nodes = 0", true), "strip.toml").err().expect("refused").to_string();
    assert!(err.contains("domain.debris_max_nodes") && err.contains("at least 1"), "{err}");
}

#[test]
fn debris_max_nodes_changes_no_bit_where_nothing_is_loose() {
    let plain = specimen_file::load(&strip("", false), "strip.toml").unwrap();
    let keyed = specimen_file::load(&strip("debris_max_nodes = 8", false), "strip.toml").unwrap();
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&plain.lattice.x), bits(&keyed.lattice.x));
    assert_eq!(plain.lattice.bi, keyed.lattice.bi);
    assert_eq!(bits(&plain.lattice.mass_kg), bits(&keyed.lattice.mass_kg));
}
