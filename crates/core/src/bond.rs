//! One beam connection between two particles: strains, energy, generalized forces and the
//! exact tangent of paper eq. (1), written as pure functions so each can be tested alone.
//!
//! Everything is in the bond's initial local frame (e_x along the bond at rest). The forces are
//! the exact gradient of the energy, not the paper's printed eq. (2), which has a sign typo in
//! f_y. The formulation is exactly invariant under rigid rotation (ε = ζ = κ = 0).

/// Bond geometry fixed at the reference state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BondFrame {
    /// Initial length l, m.
    pub l_m: f64,
    /// cos β of the initial direction.
    pub cos_b: f64,
    /// sin β of the initial direction.
    pub sin_b: f64,
}

impl BondFrame {
    /// Frame of the bond from particle at (xi, yi) to particle at (xj, yj), positions in m.
    pub fn between(xi: f64, yi: f64, xj: f64, yj: f64) -> Self {
        let dx = xj - xi;
        let dy = yj - yi;
        let l = dx.hypot(dy);
        BondFrame { l_m: l, cos_b: dx / l, sin_b: dy / l }
    }
}

/// Cross-section stiffnesses of a bond.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Section {
    /// Axial stiffness E·A, N.
    pub ea_n: f64,
    /// Shear stiffness G·A, N.
    pub ga_n: f64,
    /// Bending stiffness E·I, N·m².
    pub ei_nm2: f64,
}

impl Section {
    /// Rectangular section of in-plane width `h_m` and thickness `b_m` in material (E, G) (Pa).
    pub fn rectangular(e_pa: f64, g_pa: f64, h_m: f64, b_m: f64) -> Self {
        let a = h_m * b_m;
        let i = b_m * h_m * h_m * h_m / 12.0;
        Section { ea_n: e_pa * a, ga_n: g_pa * a, ei_nm2: e_pa * i }
    }
}

/// Generalized displacements of one particle: (u_x m, u_y m, φ rad), global frame.
pub type Dof3 = [f64; 3];

/// The three strain measures of a bond.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Strains {
    /// Axial strain ε.
    pub eps: f64,
    /// Shear strain ζ.
    pub zeta: f64,
    /// Bending strain κ, 1/m.
    pub kappa: f64,
    /// sin θ, θ = (φ_i + φ_j)/2.
    pub t1: f64,
    /// cos θ.
    pub t2: f64,
    /// 1 + χ.
    pub a: f64,
    /// η.
    pub b: f64,
}

/// Strains of a bond for particle states `ui`, `uj`.
#[inline]
pub fn bond_strains(f: &BondFrame, ui: &Dof3, uj: &Dof3) -> Strains {
    let dux = uj[0] - ui[0];
    let duy = uj[1] - ui[1];
    let inv_l = 1.0 / f.l_m;
    let chi = (dux * f.cos_b + duy * f.sin_b) * inv_l;
    let eta = (-dux * f.sin_b + duy * f.cos_b) * inv_l;
    let (t1, t2) = (0.5 * (ui[2] + uj[2])).sin_cos();
    let a = 1.0 + chi;
    Strains {
        eps: a * t2 + eta * t1 - 1.0,
        zeta: eta * t2 - a * t1,
        kappa: (uj[2] - ui[2]) * inv_l,
        t1,
        t2,
        a,
        b: eta,
    }
}

/// Bond energy Φ = ½·l·(EA ε² + GA ζ² + EI κ²), J. Paper eq. (1).
#[inline]
pub fn bond_energy(f: &BondFrame, s: &Section, ui: &Dof3, uj: &Dof3) -> f64 {
    let st = bond_strains(f, ui, uj);
    0.5 * f.l_m * (s.ea_n * st.eps * st.eps + s.ga_n * st.zeta * st.zeta + s.ei_nm2 * st.kappa * st.kappa)
}

/// Strain energy density at the bond midpoint, Ψ = E/2 ε² + G/2 ζ² + EI/(2A) κ², J/m³.
/// Paper eq. (8). Equal to Φ/(A·l).
#[inline]
pub fn bond_psi(e_pa: f64, g_pa: f64, h_m: f64, st: &Strains) -> f64 {
    0.5 * (e_pa * st.eps * st.eps + g_pa * st.zeta * st.zeta + e_pa * h_m * h_m / 12.0 * st.kappa * st.kappa)
}

/// Gradient of Φ with respect to (u_i, φ_i, u_j, φ_j) in the global frame (N, N, N·m, …).
/// The forces on the particles are the negative of this.
#[inline]
pub fn bond_gradient(f: &BondFrame, s: &Section, ui: &Dof3, uj: &Dof3) -> [f64; 6] {
    let st = bond_strains(f, ui, uj);
    let n = s.ea_n * st.eps;
    let q = s.ga_n * st.zeta;
    let m = s.ei_nm2 * st.kappa;
    let gx = n * st.t2 - q * st.t1;
    let gy = n * st.t1 + q * st.t2;
    let gxg = gx * f.cos_b - gy * f.sin_b;
    let gyg = gx * f.sin_b + gy * f.cos_b;
    let m_theta = 0.5 * f.l_m * (n * st.zeta - q * (1.0 + st.eps));
    [-gxg, -gyg, m_theta - m, gxg, gyg, m_theta + m]
}

/// Generalized forces on (i, j): the negative gradient.
#[inline]
pub fn bond_forces(f: &BondFrame, s: &Section, ui: &Dof3, uj: &Dof3) -> [f64; 6] {
    bond_gradient(f, s, ui, uj).map(|g| -g)
}

/// Exact 6×6 Hessian of Φ with respect to (u_i, φ_i, u_j, φ_j), row-major.
pub fn bond_hessian(f: &BondFrame, s: &Section, ui: &Dof3, uj: &Dof3) -> [[f64; 6]; 6] {
    let st = bond_strains(f, ui, uj);
    let (t1, t2, eps, zeta) = (st.t1, st.t2, st.eps, st.zeta);
    // Derivatives of ε and ζ with respect to q = (a, b, θ).
    let de = [t2, t1, zeta];
    let dz = [-t1, t2, -(1.0 + eps)];
    let mut he = [[0.0; 3]; 3];
    he[0][2] = -t1;
    he[2][0] = -t1;
    he[1][2] = t2;
    he[2][1] = t2;
    he[2][2] = -(1.0 + eps);
    let mut hz = [[0.0; 3]; 3];
    hz[0][2] = -t2;
    hz[2][0] = -t2;
    hz[1][2] = -t1;
    hz[2][1] = -t1;
    hz[2][2] = -zeta;
    let mut hq = [[0.0; 3]; 3];
    for r in 0..3 {
        for c in 0..3 {
            hq[r][c] = f.l_m
                * (s.ea_n * (de[r] * de[c] + eps * he[r][c]) + s.ga_n * (dz[r] * dz[c] + zeta * hz[r][c]));
        }
    }
    let inv_l = 1.0 / f.l_m;
    let (c, sn) = (f.cos_b, f.sin_b);
    // Jacobian of (a, b, θ) with respect to the six dofs.
    let jac = [
        [-c * inv_l, -sn * inv_l, 0.0, c * inv_l, sn * inv_l, 0.0],
        [sn * inv_l, -c * inv_l, 0.0, -sn * inv_l, c * inv_l, 0.0],
        [0.0, 0.0, 0.5, 0.0, 0.0, 0.5],
    ];
    let jk = [0.0, 0.0, -inv_l, 0.0, 0.0, inv_l];
    let mut k = [[0.0; 6]; 6];
    for (r, kr) in k.iter_mut().enumerate() {
        for (cc, krc) in kr.iter_mut().enumerate() {
            let mut sum = f.l_m * s.ei_nm2 * jk[r] * jk[cc];
            for p in 0..3 {
                for q in 0..3 {
                    sum += jac[p][r] * hq[p][q] * jac[q][cc];
                }
            }
            *krc = sum;
        }
    }
    k
}
