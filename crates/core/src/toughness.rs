//! A lattice's own fracture toughness by the boundary-layer (K-field) test: a disc of the
//! lattice about the tip of a semi-infinite crack along x, its outer ring given the mode-I
//! displacement field of the lattice's own effective moduli, rotations free, one linear static
//! solve. The lattice is linear there, so one solve at a small reference K gives every wall's
//! threshold: K_IC = K_ref·σ_f/σ_max under the stress rule, K_ref·√(Ψ0/Ψ_max) under the energy
//! rule — the K at which the first wall breaks, and where that wall is.
//!
//! Why so: the literature on lattice materials measures K_IC = D·ρ^d·σ_f·√l this way (Fleck &
//! Qiu 2007), because a finite specimen's corners and far field need not be where the lattice
//! breaks first; the ring's field is the continuum's, the lattice inside is itself.
//!
//! The field (plane stress, κ = (3 − ν*)/(1 + ν*), μ* = E*/(2(1 + ν*)), θ = ±π on the faces):
//! u_x = (K/2μ*)·√(r/2π)·cos(θ/2)·(κ − 1 + 2 sin²(θ/2)),
//! u_y = (K/2μ*)·√(r/2π)·sin(θ/2)·(κ + 1 − 2 cos²(θ/2)).
//! It is isotropic: the triangular lattice and the honeycomb are; the orthotropic square grid
//! would need the anisotropic field of its E1, E2, ν12, G12 and is refused here.

use crate::error::CoreError;
use crate::lattice::{ElementSpec, Grid, Lattice, LatticeKind};
use crate::material::Material;
use crate::system::System;

/// The outer ring whose nodes take the field: the last this many spacings of the disc.
pub const RING_SPACINGS: f64 = 1.5;
/// The static solve's residual bound over the largest bond force: the walls' thresholds are
/// read to this, far below the reference K's nonlinearity (the bending honeycomb's residual
/// stalls near 2e-10, where its sums' round-off lies).
pub const STATIC_TOL: f64 = 1e-8;
/// The least disc radius in spacings: below it the tip's own cells meet the ring.
pub const MIN_RADIUS_SPACINGS: f64 = 8.0;
/// The reference K's strain at one spacing from the tip, K/(E*·√l): small enough that the
/// geometrically nonlinear beams respond linearly (the thresholds scale with K to about this
/// relative error), large enough that a beam's stretch ε = (1+χ)cos θ + η sin θ − 1 keeps
/// eleven digits (at 1e-7 the static residual stalls at 1e-8 of the largest force).
pub const REFERENCE_STRAIN: f64 = 1e-5;

/// The effective isotropic moduli of a lattice, per unit out-of-plane thickness.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Moduli {
    /// E*, Pa.
    pub e_pa: f64,
    /// ν* (up to 1 for a bending honeycomb).
    pub nu: f64,
    /// The walls' area over the cell's: the relative density.
    pub relative_density: f64,
}

/// The Williams mode-I displacement at (`dx`, `dy`) from the tip for `k` (Pa·√m), plane stress.
pub fn williams_mode_i(m: Moduli, k: f64, dx: f64, dy: f64) -> [f64; 2] {
    let r = dx.hypot(dy);
    let th = dy.atan2(dx);
    let kappa = (3.0 - m.nu) / (1.0 + m.nu);
    let mu = m.e_pa / (2.0 * (1.0 + m.nu));
    let a = k / (2.0 * mu) * (r / (2.0 * std::f64::consts::PI)).sqrt();
    let (s, c) = (0.5 * th).sin_cos();
    [a * c * (kappa - 1.0 + 2.0 * s * s), a * s * (kappa + 1.0 - 2.0 * c * c)]
}

/// What breaks a wall in the test.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Threshold {
    /// The stress rule's tensile strength σ_f, Pa.
    Strength(f64),
    /// The energy rule's Ψ0, J/m³.
    Psi0(f64),
}

/// The disc: a grid generated over [−R, R]² about its centre, carved to the disc, the crack's
/// walls cut, and where the tip is.
pub struct Disc {
    /// The carved grid, the crack's walls cut.
    pub grid: Grid,
    /// The tip, m.
    pub tip_m: [f64; 2],
    /// The disc's radius, m.
    pub radius_m: f64,
}

/// The disc of radius `radius_m` about the centre of `grid` (generated over a square of side
/// at least 2·radius), a crack along x to its centre: the walls crossing the crack line left of
/// the centre cut. The crack line runs between two node rows (square, triangular) or across
/// the vertical walls' midpoints (honeycomb); a foam's is its centre's y.
pub fn disc(grid: &Grid, radius_m: f64) -> Result<Disc, CoreError> {
    let n = grid.len();
    if n == 0 {
        return Err(CoreError::bad("lattice", "the lattice has no node"));
    }
    let (x0, x1) = grid.x.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    let (y0, y1) = grid.y.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &y| (a.min(y), b.max(y)));
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    if 2.0 * radius_m > (x1 - x0).min(y1 - y0) {
        return Err(CoreError::bad("--radius-cells", format!("a disc of radius {radius_m:.4e} m does not fit the lattice's {:.4e} × {:.4e} m", x1 - x0, y1 - y0)));
    }
    let y_tip = match grid.kind {
        LatticeKind::Honeycomb => crate::lattice::nearest_wall_line_on(grid, 1, cy),
        LatticeKind::Square | LatticeKind::Triangular => {
            let mut levels: Vec<f64> = grid.y.clone();
            levels.sort_by(f64::total_cmp);
            levels.dedup_by(|a, b| (*a - *b).abs() < 1e-9 * grid.spacing_m);
            let above = levels.iter().copied().find(|&y| y > cy).unwrap_or(cy);
            let below = levels.iter().rev().copied().find(|&y| y <= cy).unwrap_or(cy);
            0.5 * (above + below)
        }
        LatticeKind::Voronoi | LatticeKind::File => cy,
    };
    let keep: Vec<bool> = (0..n).map(|p| (grid.x[p] - cx).hypot(grid.y[p] - y_tip) <= radius_m).collect();
    let (mut g, _) = crate::specimen::geometry::carve(grid, &keep);
    for w in g.walls.iter_mut() {
        let (ya, yb) = (g.y[w.i as usize] - y_tip, g.y[w.j as usize] - y_tip);
        if ya * yb < 0.0 {
            // Where the wall crosses the line.
            let t = ya / (ya - yb);
            let x = g.x[w.i as usize] + t * (g.x[w.j as usize] - g.x[w.i as usize]);
            w.crosses_crack_line = true;
            w.cut = x < cx;
        }
    }
    g.cut_walls = g.walls.iter().filter(|w| w.cut).count();
    g.crack_y_m = y_tip;
    g.tip0_x_m = cx;
    Ok(Disc { grid: g, tip_m: [cx, y_tip], radius_m })
}

/// One K-field test.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct KField {
    /// K at which the first wall reaches its threshold, Pa·√m.
    pub k_ic_pa_sqrt_m: f64,
    /// Where that wall's midpoint lies from the tip, in spacings.
    pub first_break: [f64; 2],
    /// The lattice bond (index in the lattice) that breaks first.
    pub first_bond: usize,
    /// Particles of the disc.
    pub particles: usize,
    /// Ring nodes held to the field.
    pub ring_nodes: usize,
    /// The second-highest wall's threshold K over the first's: how clearly the first wall
    /// leads (1: a tie).
    pub runner_up_ratio: f64,
}

/// Solve the disc `lat` (of `disc`) under the K-field of `moduli` on its outer ring and return
/// the K at which its first wall reaches `threshold`.
pub fn k_field(lat: &Lattice, d: &Disc, material: &Material, thickness_m: f64, moduli: Moduli, threshold: Threshold) -> Result<KField, CoreError> {
    let (s, ring) = solved(lat, d, material, thickness_m, moduli)?;
    let k_ref = reference_k(moduli, lat.spacing_m);
    // Each wall's K at threshold: the response is linear in K.
    let mut ks: Vec<(f64, usize)> = s
        .intact()
        .map(|k| {
            let ratio = threshold_ratio(&s, lat, k, material, threshold);
            (if ratio > 0.0 { k_ref * ratio } else { f64::INFINITY }, k)
        })
        .collect();
    ks.sort_by(|a, b| a.0.total_cmp(&b.0));
    let &(k_ic, slot) = ks.first().ok_or_else(|| CoreError::bad("lattice", "the disc has no intact wall"))?;
    if !k_ic.is_finite() {
        return Err(CoreError::Static("no wall is loaded in tension by the field".into()));
    }
    let b = s.bid[slot] as usize;
    let (mx, my) = lat.bond_midpoint(b);
    Ok(KField {
        k_ic_pa_sqrt_m: k_ic,
        first_break: [(mx - d.tip_m[0]) / lat.spacing_m, (my - d.tip_m[1]) / lat.spacing_m],
        first_bond: b,
        particles: lat.particles(),
        ring_nodes: ring,
        runner_up_ratio: ks.get(1).map_or(f64::INFINITY, |r| r.0 / k_ic),
    })
}

/// One break of the quasi-static growth: the K that broke it and where it was.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct GrowthStep {
    /// The K at which this wall reached its threshold with every earlier one broken, Pa·√m.
    pub k_pa_sqrt_m: f64,
    /// The resistance so far: the largest K any break up to this one needed, Pa·√m (a crack
    /// under a rising K grows only once K passes every earlier value).
    pub k_r_pa_sqrt_m: f64,
    /// The wall's midpoint from the tip, in spacings.
    pub at: [f64; 2],
}

/// The quasi-static R-curve: the disc solved, its weakest wall (the least K at threshold)
/// broken, solved again, `n` times. The lattice is linear between breaks, so each solve at the
/// reference K gives every wall's K at threshold. The ring's field follows the crack: its origin
/// moves along x with the front (the farthest broken wall's midpoint past the first), as a
/// K-field test's boundary layer must — held at the first tip, a fixed ring displacement
/// unloads a growing crack (on the triangular lattice by 1.2 % a break in K at R = 40 l), which
/// would read as a rising resistance the lattice does not have.
pub fn grow(lat: &Lattice, d: &Disc, material: &Material, thickness_m: f64, moduli: Moduli, threshold: Threshold, n: usize) -> Result<Vec<GrowthStep>, CoreError> {
    let (mut s, _) = solved(lat, d, material, thickness_m, moduli)?;
    let k_ref = reference_k(moduli, lat.spacing_m);
    let held: Vec<usize> = held_ring(lat, d);
    let mut out: Vec<GrowthStep> = Vec::with_capacity(n);
    let (mut first_x, mut front_x): (Option<f64>, f64) = (None, f64::NEG_INFINITY);
    for _ in 0..n {
        let mut best: Option<(f64, usize)> = None;
        for k in s.intact() {
            let ratio = threshold_ratio(&s, lat, k, material, threshold);
            if ratio > 0.0 && best.is_none_or(|(r, _)| ratio < r) {
                best = Some((ratio, k));
            }
        }
        let Some((ratio, slot)) = best else { break };
        let (mx, my) = lat.bond_midpoint(s.bid[slot] as usize);
        let k_now = k_ref * ratio;
        let k_r = out.last().map_or(k_now, |p| p.k_r_pa_sqrt_m.max(k_now));
        out.push(GrowthStep { k_pa_sqrt_m: k_now, k_r_pa_sqrt_m: k_r, at: [(mx - d.tip_m[0]) / lat.spacing_m, (my - d.tip_m[1]) / lat.spacing_m] });
        s.break_bond(slot);
        first_x.get_or_insert(mx);
        front_x = front_x.max(mx);
        let tip = [d.tip_m[0] + (front_x - first_x.unwrap_or(mx)), d.tip_m[1]];
        for p in held.iter().step_by(2).map(|&dof| dof / 3) {
            let [ux, uy] = williams_mode_i(moduli, k_ref, lat.x[p] - tip[0], lat.y[p] - tip[1]);
            s.ux[p] = ux;
            s.uy[p] = uy;
        }
        crate::statics::solve_static_held(&mut s, &[], &held, STATIC_TOL, crate::strip::STATIC_MAX_ITERATIONS)?;
    }
    Ok(out)
}

/// How many times the present load wall `k` of `s` can take before it reaches `threshold`:
/// σ_f/σ_max under the stress rule, √(Ψ0/Ψ) under the energy rule (the response is linear, so
/// the K at threshold is this times the solve's K); negative or infinite for a wall the field
/// does not load towards it.
fn threshold_ratio(s: &System, lat: &Lattice, k: usize, material: &Material, threshold: Threshold) -> f64 {
    match threshold {
        Threshold::Strength(sf) => sf / s.fibre_stress_pa(k),
        Threshold::Psi0(p0) => {
            let (e, g) = (material.e_pa, material.g_pa());
            let (i, j) = s.ends(k);
            let st = crate::bond::bond_strains(&s.frame(k), &s.dof(i), &s.dof(j));
            (p0 / crate::bond::bond_psi(e, s.psi_shear_modulus(k, e, g), lat.bh[s.bid[k] as usize], &st)).sqrt()
        }
    }
}

/// The held dofs of the ring (its nodes' u_x and u_y).
fn held_ring(lat: &Lattice, d: &Disc) -> Vec<usize> {
    let inner = d.radius_m - RING_SPACINGS * lat.spacing_m;
    (0..lat.particles()).filter(|&p| (lat.x[p] - d.tip_m[0]).hypot(lat.y[p] - d.tip_m[1]) >= inner).flat_map(|p| [3 * p, 3 * p + 1]).collect()
}

/// The Griffith energy Γ_G of a straight crack along the disc's line: the energy per unit crack
/// area stored at threshold in the walls it breaks, J/m² — the walls crossing the line within
/// the disc's middle half (away from the ring), each at the energy its threshold puts in it in
/// pure tension (the stress rule: Φ = L·A·σ_f²/(2E); the energy rule: Φ = Ψ0·A·L), summed and
/// divided by that length times the thickness. Γ_G is the lower bound of the lattice's fracture
/// energy; Γ_init = K_IC²/E* lies above it by the lattice's trapping.
pub fn griffith_energy_j_m2(d: &Disc, material: &Material, thickness_m: f64, threshold: Threshold) -> f64 {
    let half = 0.5 * d.radius_m;
    let mut phi = 0.0;
    for w in d.grid.walls.iter().filter(|w| w.crosses_crack_line) {
        let (xi, yi, xj, yj) = (d.grid.x[w.i as usize], d.grid.y[w.i as usize], d.grid.x[w.j as usize], d.grid.y[w.j as usize]);
        let (ya, yb) = (yi - d.tip_m[1], yj - d.tip_m[1]);
        let x = xi + ya / (ya - yb) * (xj - xi);
        if (x - d.tip_m[0]).abs() < half {
            let l = (xj - xi).hypot(yj - yi);
            let a = w.width_m * thickness_m;
            phi += match threshold {
                Threshold::Strength(sf) => l * a * sf * sf / (2.0 * material.e_pa),
                Threshold::Psi0(p0) => p0 * a * l,
            };
        }
    }
    phi / (2.0 * half * thickness_m)
}

/// The reference K of the solve: [`REFERENCE_STRAIN`]·E*·√l.
pub fn reference_k(moduli: Moduli, spacing_m: f64) -> f64 {
    REFERENCE_STRAIN * moduli.e_pa * spacing_m.sqrt()
}

/// The disc solved at the reference K: the system and how many ring nodes were held.
pub fn solved(lat: &Lattice, d: &Disc, material: &Material, thickness_m: f64, moduli: Moduli) -> Result<(System, usize), CoreError> {
    if d.radius_m < MIN_RADIUS_SPACINGS * lat.spacing_m {
        return Err(CoreError::bad("--radius-cells", format!("{:.1} spacings: the disc must be at least {MIN_RADIUS_SPACINGS} spacings across its radius", d.radius_m / lat.spacing_m)));
    }
    let mut s = System::new(lat, material, thickness_m);
    let k_ref = reference_k(moduli, lat.spacing_m);
    let inner = d.radius_m - RING_SPACINGS * lat.spacing_m;
    let mut held = Vec::new();
    let mut ring = 0;
    for p in 0..s.particles() {
        let (dx, dy) = (lat.x[p] - d.tip_m[0], lat.y[p] - d.tip_m[1]);
        if dx.hypot(dy) >= inner {
            let [ux, uy] = williams_mode_i(moduli, k_ref, dx, dy);
            s.ux[p] = ux;
            s.uy[p] = uy;
            held.extend([3 * p, 3 * p + 1]);
            ring += 1;
        }
    }
    crate::statics::solve_static_held(&mut s, &[], &held, STATIC_TOL, crate::strip::STATIC_MAX_ITERATIONS)?;
    Ok((s, ring))
}

/// The effective isotropic moduli of the regular lattice of `kind` at spacing `l_m`, walls
/// `width_m` wide, of `element`, from its periodic cell (rotations free); the square grid is
/// orthotropic and refused, a foam or network has no periodic cell here.
pub fn regular_moduli(kind: LatticeKind, l_m: f64, width_m: f64, element: ElementSpec, material: &Material, thickness_m: f64) -> Result<Moduli, CoreError> {
    use crate::properties::{gradient_stiffness_with, honeycomb_cell, triangular_cell, Constants, Rotations};
    let mut cell = match kind {
        LatticeKind::Triangular => triangular_cell(4, 4, l_m)?,
        LatticeKind::Honeycomb => honeycomb_cell(1, 2, l_m, width_m / l_m)?,
        LatticeKind::Square => return Err(CoreError::bad("lattice.kind", "the square grid is orthotropic (ν12 = 0, G12 ≠ E/2(1+ν)): its crack-tip field is not the isotropic Williams field, and brittle toughness does not measure it")),
        LatticeKind::Voronoi | LatticeKind::File => return Err(CoreError::bad("lattice.kind", "a foam's or network's moduli are not a periodic cell's: brittle toughness measures the triangular lattice and the honeycomb")),
    };
    cell.walls.iter_mut().for_each(|w| w.width_m = width_m);
    let c = Constants::from_stiffness(&gradient_stiffness_with(&cell, 1, element, material, thickness_m, Rotations::Free)?)?;
    Ok(Moduli { e_pa: c.e1_pa, nu: c.nu12, relative_density: cell.wall_area_fraction() })
}

/// The energy release rate at `k` for an isotropic lattice in plane stress, K²/E*, J/m².
pub fn energy_release_j_m2(moduli: Moduli, k: f64) -> f64 {
    k * k / moduli.e_pa
}
