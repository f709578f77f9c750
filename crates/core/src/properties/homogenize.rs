//! The effective stiffness of a periodic cell: the energy per unit area and out-of-plane
//! thickness under a macroscopic displacement gradient H, minimised over the periodic
//! fluctuations of every node (and its rotation, unless rotations are held), as the quadratic
//! form ½ hᵀ A h with h = (H11, H12, H21, H22), H_ij = ∂u_i/∂x_j.
//!
//! Each beam is linearised at rest ([`bond_hessian`] at zero displacement). A beam from node i
//! to the image of node j sees the displacement difference w_j − w_i + H·d (d the beam's
//! vector): the energy does not change under a translation, so the affine part is written on
//! the difference alone and never on absolute positions. The fluctuations w are fixed at node
//! 0 (the translation gauge) and eliminated by faer's sparse Cholesky with the four H
//! components as right-hand sides: A = (K_hh − K_hwᵀ K_ww⁻¹ K_wh) / (area · B).

use crate::bond::{bond_hessian, BondFrame, Section};
use crate::error::CoreError;
use crate::lattice::MassRule;
use crate::material::Material;
use crate::properties::cell::PeriodicCell;
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side};

/// What the node rotations do while the cell is strained.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Rotations {
    /// Free: the static (fully relaxed) response, and the long-wave limit of the dynamics.
    Free,
    /// Held at zero: the limit of a large rotational inertia, whose rotations cannot follow a
    /// wave (the paper's α = 1e-3 m² freezes them on crack time scales).
    Held,
}

/// The gradient stiffness A (Pa, per unit out-of-plane thickness), rows and columns in the
/// order (H11, H12, H21, H22).
pub fn gradient_stiffness(
    cell: &PeriodicCell,
    segments: u32,
    material: &Material,
    thickness_m: f64,
    rotations: Rotations,
) -> Result<[[f64; 4]; 4], CoreError> {
    gradient_stiffness_with(cell, segments, crate::lattice::ElementSpec::default(), material, thickness_m, rotations)
}

/// [`gradient_stiffness`] of walls of the given element (a frame wall is one element).
pub fn gradient_stiffness_with(
    cell: &PeriodicCell,
    segments: u32,
    element: crate::lattice::ElementSpec,
    material: &Material,
    thickness_m: f64,
    rotations: Rotations,
) -> Result<[[f64; 4]; 4], CoreError> {
    if element.element == crate::lattice::Element::Frame && segments != 1 {
        return Err(CoreError::bad("wall_segments", "a frame wall is one element: give wall_segments = 1"));
    }
    if segments == 0 {
        return Err(CoreError::bad("wall_segments", "must be at least 1"));
    }
    let beams = split_walls(cell, segments);
    let nodes = cell.len() + cell.walls.len() * (segments as usize - 1);
    let per_node = match rotations { Rotations::Free => 3, Rotations::Held => 2 };
    let n = nodes * per_node - 2;
    let (trip, k_wh, k_hh) = assemble(&beams, n, per_node, rotations, element, material, thickness_m);
    let kww = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &trip)
        .map_err(|e| CoreError::Static(format!("assembling the periodic cell's stiffness: {e:?}")))?;
    let sym = SymbolicLlt::try_new(kww.symbolic(), Side::Lower).map_err(|e| CoreError::Static(format!("symbolic Cholesky: {e:?}")))?;
    let llt = Llt::try_new_with_symbolic(sym, kww.as_ref(), Side::Lower)
        .map_err(|e| CoreError::Static(format!("the periodic cell is not stable (Cholesky: {e:?})")))?;
    let mut x = k_wh.clone();
    llt.solve_in_place(x.as_mut());
    let scale = 1.0 / (cell.area_m2() * thickness_m);
    let mut a = [[0.0; 4]; 4];
    for r in 0..4 {
        for c in 0..4 {
            let condensed: f64 = (0..n).map(|d| k_wh[(d, r)] * x[(d, c)]).sum();
            a[r][c] = (k_hh[r][c] - condensed) * scale;
        }
    }
    // Symmetric to round-off; make it exactly so.
    for r in 0..4 {
        for c in 0..r {
            let m = 0.5 * (a[r][c] + a[c][r]);
            a[r][c] = m;
            a[c][r] = m;
        }
    }
    Ok(a)
}

/// One beam of a split wall: (first node, second node, vector dx, dy in m, width h in m).
type Beam = (usize, usize, f64, f64, f64);

/// The cell's walls split into `segments` equal beams; a wall's inner nodes are numbered after
/// the cell's own, wall by wall.
fn split_walls(cell: &PeriodicCell, segments: u32) -> Vec<Beam> {
    let mut beams = Vec::with_capacity(cell.walls.len() * segments as usize);
    let mut nodes = cell.len();
    for w in &cell.walls {
        let (dx, dy) = cell.wall_vector(w);
        let (sx, sy) = (dx / segments as f64, dy / segments as f64);
        let mut prev = w.i as usize;
        for s in 0..segments {
            let next = if s + 1 == segments { w.j as usize } else { nodes += 1; nodes - 1 };
            beams.push((prev, next, sx, sy, w.width_m));
            prev = next;
        }
    }
    beams
}

/// The linearised beams assembled over the fluctuation dofs (K_ww as triplets), their
/// coupling to h (K_wh, n × 4) and the affine part (K_hh).
fn assemble(beams: &[Beam], n: usize, per_node: usize, rotations: Rotations, element: crate::lattice::ElementSpec, material: &Material, thickness_m: f64) -> (Vec<Triplet<usize, usize, f64>>, Mat<f64>, [[f64; 4]; 4]) {
    let g_pa = material.g_pa();
    // Free dof index of (node, component), None for the gauge (node 0's translation) and held
    // rotations.
    let dof = |p: usize, c: usize| -> Option<usize> {
        if c == 2 && rotations == Rotations::Held {
            return None;
        }
        let k = p * per_node + c;
        (k >= 2).then(|| k - 2)
    };
    let mut trip: Vec<Triplet<usize, usize, f64>> = Vec::with_capacity(36 * beams.len());
    let mut k_wh = Mat::<f64>::zeros(n, 4);
    let mut k_hh = [[0.0f64; 4]; 4];
    let zero = [0.0; 3];
    for &(i, j, dx, dy, width) in beams {
        let frame = BondFrame::between(0.0, 0.0, dx, dy);
        let mut sec = Section::rectangular(material.e_pa, g_pa, width, thickness_m);
        if element.element == crate::lattice::Element::Frame {
            sec.ga_n = element.shear_over_axial(material.e_pa, g_pa, frame.l_m, width) * sec.ea_n;
        }
        let k = bond_hessian(&frame, &sec, &zero, &zero);
        // Local dof r depends on h through q[r]: the second node's translation carries H·d.
        let q: [[f64; 4]; 6] = [[0.0; 4], [0.0; 4], [0.0; 4], [dx, dy, 0.0, 0.0], [0.0, 0.0, dx, dy], [0.0; 4]];
        let global: [Option<usize>; 6] = [dof(i, 0), dof(i, 1), dof(i, 2), dof(j, 0), dof(j, 1), dof(j, 2)];
        for r in 0..6 {
            let kq: [f64; 4] = std::array::from_fn(|a| (0..6).map(|c| k[r][c] * q[c][a]).sum());
            if let Some(gr) = global[r] {
                for c in 0..6 {
                    if let Some(gc) = global[c] {
                        trip.push(Triplet::new(gr, gc, k[r][c]));
                    }
                }
                for a in 0..4 {
                    k_wh[(gr, a)] += kq[a];
                }
            }
            for a in 0..4 {
                for b in 0..4 {
                    k_hh[a][b] += q[r][a] * kq[b];
                }
            }
        }
    }
    (trip, k_wh, k_hh)
}

/// In-plane engineering constants of a lattice, per unit out-of-plane thickness.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Constants {
    /// Young's modulus along x (the crack's direction), Pa.
    pub e1_pa: f64,
    /// Young's modulus along y, Pa.
    pub e2_pa: f64,
    /// Poisson's ratio: contraction along y under stress along x.
    pub nu12: f64,
    /// Poisson's ratio: contraction along x under stress along y.
    pub nu21: f64,
    /// In-plane shear modulus, Pa.
    pub g12_pa: f64,
}

impl Constants {
    /// The constants of a rotation-invariant (rotations free) gradient stiffness: its
    /// symmetric part in Voigt form, inverted to compliances (anisotropic couplings kept).
    pub fn from_stiffness(a: &[[f64; 4]; 4]) -> Result<Constants, CoreError> {
        // Voigt (ε11, ε22, γ12) with γ12 = H12 + H21 split evenly between the two.
        let v = |r: usize| -> [f64; 4] {
            match r {
                0 => [1.0, 0.0, 0.0, 0.0],
                1 => [0.0, 0.0, 0.0, 1.0],
                _ => [0.0, 0.5, 0.5, 0.0],
            }
        };
        let mut c = [[0.0; 3]; 3];
        for (r, cr) in c.iter_mut().enumerate() {
            for (s, crs) in cr.iter_mut().enumerate() {
                let (vr, vs) = (v(r), v(s));
                *crs = (0..4).map(|p| (0..4).map(|q| vr[p] * a[p][q] * vs[q]).sum::<f64>()).sum();
            }
        }
        let s = invert3(&c).ok_or_else(|| CoreError::Static("the lattice's stiffness is singular".into()))?;
        Ok(Constants {
            e1_pa: 1.0 / s[0][0],
            e2_pa: 1.0 / s[1][1],
            nu12: -s[0][1] / s[0][0],
            nu21: -s[0][1] / s[1][1],
            g12_pa: 1.0 / s[2][2],
        })
    }
}

/// Long-wave speeds along the two axes, m/s: for each direction the two eigenvalues of the
/// acoustic tensor Q_ik = A_ijkl n_j n_l over the mass per area (quasi-longitudinal, the
/// larger, and quasi-shear).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct WaveSpeeds {
    /// Longitudinal along x.
    pub c1_x_m_s: f64,
    /// Shear along x.
    pub c2_x_m_s: f64,
    /// Longitudinal along y.
    pub c1_y_m_s: f64,
    /// Shear along y.
    pub c2_y_m_s: f64,
}

impl WaveSpeeds {
    /// From the gradient stiffness and the lattice's effective density ρ* (mass per volume of
    /// the cell), kg/m³.
    pub fn from_stiffness(a: &[[f64; 4]; 4], rho_eff_kg_m3: f64) -> WaveSpeeds {
        // H index of (i, j): i, j in {0, 1}.
        let h = |i: usize, j: usize| 2 * i + j;
        let pair = |j: usize| {
            let q = |i: usize, k: usize| a[h(i, j)][h(k, j)];
            let (p, r, s) = (q(0, 0), q(0, 1), q(1, 1));
            let mean = 0.5 * (p + s);
            let rad = (0.25 * (p - s) * (p - s) + r * r).sqrt();
            (((mean + rad) / rho_eff_kg_m3).sqrt(), ((mean - rad).max(0.0) / rho_eff_kg_m3).sqrt())
        };
        let (c1x, c2x) = pair(0);
        let (c1y, c2y) = pair(1);
        WaveSpeeds { c1_x_m_s: c1x, c2_x_m_s: c2x, c1_y_m_s: c1y, c2_y_m_s: c2y }
    }
}

/// Mass per volume of the cell, kg/m³, with the lattice's mass rule: a square grid's cell rule
/// lumps the cells' area (ρ exactly), `paper` and every honeycomb give each beam's mass to its
/// ends (ρ × the wall area fraction).
pub fn effective_density(cell: &PeriodicCell, material: &Material, mass_rule: MassRule) -> f64 {
    effective_density_with(cell, material, mass_rule, crate::lattice::Element::Paper)
}

/// [`effective_density`] for walls of `element`: frame walls lump their own mass on every kind.
pub fn effective_density_with(cell: &PeriodicCell, material: &Material, mass_rule: MassRule, element: crate::lattice::Element) -> f64 {
    match (cell.kind, mass_rule) {
        _ if element == crate::lattice::Element::Frame => material.rho_kg_m3 * cell.wall_area_fraction(),
        (crate::LatticeKind::Square | crate::LatticeKind::Triangular, MassRule::Cell) => material.rho_kg_m3,
        _ => material.rho_kg_m3 * cell.wall_area_fraction(),
    }
}

fn invert3(m: &[[f64; 3]; 3]) -> Option<[[f64; 3]; 3]> {
    let c = |r: usize, s: usize| m[(r + 1) % 3][(s + 1) % 3] * m[(r + 2) % 3][(s + 2) % 3] - m[(r + 1) % 3][(s + 2) % 3] * m[(r + 2) % 3][(s + 1) % 3];
    let det = m[0][0] * c(0, 0) + m[0][1] * c(0, 1) + m[0][2] * c(0, 2);
    if !(det.is_finite() && det.abs() > 0.0) {
        return None;
    }
    // Inverse = adjugate / det, adjugate[s][r] = cofactor(r, s).
    Some(std::array::from_fn(|s| std::array::from_fn(|r| c(r, s) / det)))
}
