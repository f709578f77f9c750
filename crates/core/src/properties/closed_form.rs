//! Closed forms for the regular lattices' in-plane constants, per unit out-of-plane thickness.
//!
//! **Regular honeycomb.** Three walls of length l meet at 120° at every node, so the lattice
//! is isotropic. Under an equibiaxial strain the walls only stretch (by symmetry no node
//! rotates and the two sublattices do not shift): the 2-D bulk modulus is K = k_a/(2√3) with
//! k_a = E t/l the wall's axial stiffness. Under a deviatoric strain the nodes do not rotate
//! and the second sublattice shifts by d; minimising over d gives
//! G = k_a k_t / (√3 (k_a + k_t)), with k_t the transverse stiffness of a wall whose ends
//! translate by s relative to each other without rotating (the S-shaped wall of the
//! cellular-solids analysis). Then E = 4KG/(K + G) and ν = (K − G)/(K + G).
//!
//! k_t is where the wall theory enters: Euler–Bernoulli k_t = 12 EI/l³; a Timoshenko wall adds
//! the shear compliance, 1/k_t = l³/(12 EI) + l/(GA). A wall of n of the model's beams (one
//! curvature and one shear strain per beam, paper eq. (1)) carries a constant shear force and a
//! moment that is constant in each beam and equals the wall's linear moment at that beam's
//! midpoint, so its bending compliance is the midpoint rule of ∫M²/EI, low by exactly 1/n²:
//! 1/k_t(n) = (1 − 1/n²) l³/(12 EI) + l/(GA). One beam per wall (n = 1) has no bending at
//! all: the S-shaped wall deforms in shear alone. The model's shear stiffness is GA with no
//! shear correction factor, so its n → ∞ limit is the Timoshenko wall with κ = 1.
//! Gibson & Ashby's bending-only values, E = (4/√3)(t/l)³ E_s, ν = 1, G = (t/l)³ E_s/√3, are the
//! Euler–Bernoulli forms as k_t/k_a = (t/l)² → 0.
//!
//! A **frame wall** (the exact two-node Timoshenko member, [`crate::lattice::Element::Frame`])
//! is exact for a wall loaded at its ends: 1/k_t = l³/(12 EI) + l/(κGA), the Timoshenko wall
//! with its shear factor κ — with κ = 1 the n → ∞ limit of n of the paper's beams.
//!
//! **Triangular grid** (beams of width t along the three directions, l0 long): every node is a
//! centre of inversion, so a uniform strain ε moves the nodes affinely and (the three chord
//! rotations summing to zero) turns none. A beam along n stretches by n·ε·n and its chord turns
//! by ψ = n⊥·ε·n against its ends; the sums over the three directions, Σ(n·ε·n)² =
//! (3/8)(tr² ε + 2 ε:ε) and Σψ² = (3/4)(ε:ε − ½ tr² ε), give λ = (√3/4)·(E − G_s)·t/l0 and
//! μ = (√3/4)·(E + G_s)·t/l0, with G_s the shear modulus the element carries in ζ (G for the
//! paper's beam, [`crate::lattice::ElementSpec::shear_over_axial`]·E for a frame member): the
//! shear stiffens μ and softens λ, so ν = (E − G_s)/(3E + G_s) falls from the central-force 1/3.
//!
//! **Square grid** (beams l0 wide along the grid lines, no edges): E1 = E2 = E by
//! construction, ν12 = 0, and G12 = G/2 with rotations free (a node rotating by the local
//! rotation halves each beam's shear) or the beam's G with rotations held (for the shear wave
//! along an axis, A2121 = GA/(l0·B) = G).

/// Which wall theory a honeycomb closed form uses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WallTheory {
    /// Bending only, walls inextensible (Gibson & Ashby).
    BendingOnly,
    /// Euler–Bernoulli walls that also stretch.
    EulerBernoulli,
    /// Timoshenko walls with the model's shear stiffness GA (κ = 1).
    Timoshenko,
    /// A wall of this many of the model's beams.
    Beams(u32),
    /// One frame member of this shear factor κ: the Timoshenko wall with shear κGA.
    Frame(f64),
}

/// Isotropic in-plane constants, per unit out-of-plane thickness.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Isotropic {
    /// Young's modulus, Pa.
    pub e_pa: f64,
    /// Poisson's ratio.
    pub nu: f64,
    /// Shear modulus, Pa.
    pub g_pa: f64,
    /// 2-D bulk modulus (λ + μ), Pa.
    pub k_pa: f64,
}

/// The regular honeycomb of walls t thick (`t_over_l`) in a bulk (E, ν).
pub fn regular_honeycomb(e_pa: f64, nu: f64, t_over_l: f64, theory: WallTheory) -> Isotropic {
    let g_s = e_pa / (2.0 * (1.0 + nu));
    // Per unit out-of-plane thickness and wall length l = 1 (the constants depend on t/l only).
    let t = t_over_l;
    let (ea, ga, ei) = (e_pa * t, g_s * t, e_pa * t * t * t / 12.0);
    let k_a = ea;
    let bend = 1.0 / (12.0 * ei);
    let k_t = match theory {
        WallTheory::BendingOnly => {
            let g = 12.0 * ei / 3f64.sqrt();
            return Isotropic { e_pa: 4.0 * g, nu: 1.0, g_pa: g, k_pa: f64::INFINITY };
        }
        WallTheory::EulerBernoulli => 1.0 / bend,
        WallTheory::Timoshenko => 1.0 / (bend + 1.0 / ga),
        WallTheory::Frame(kappa) => 1.0 / (bend + 1.0 / (kappa * ga)),
        WallTheory::Beams(n) => {
            let n = n.max(1) as f64;
            1.0 / ((1.0 - 1.0 / (n * n)) * bend + 1.0 / ga)
        }
    };
    let k = k_a / (2.0 * 3f64.sqrt());
    let g = k_a * k_t / (3f64.sqrt() * (k_a + k_t));
    Isotropic { e_pa: 4.0 * k * g / (k + g), nu: (k - g) / (k + g), g_pa: g, k_pa: k }
}

/// Relative density of the regular honeycomb: (2/√3)·t/l.
pub fn honeycomb_relative_density(t_over_l: f64) -> f64 {
    2.0 / 3f64.sqrt() * t_over_l
}

/// The regular triangular grid of beams `t_over_l0`·l0 wide in a bulk (E, ν), its element
/// carrying the shear modulus `g_shear_pa` in ζ (module docs): λ, μ per unit out-of-plane
/// thickness, then E = 4μ(λ + μ)/(λ + 2μ), ν = λ/(λ + 2μ).
pub fn regular_triangular(e_pa: f64, g_shear_pa: f64, t_over_l0: f64) -> Isotropic {
    let c = 3f64.sqrt() / 4.0 * t_over_l0;
    let (lambda, mu) = (c * (e_pa - g_shear_pa), c * (e_pa + g_shear_pa));
    Isotropic { e_pa: 4.0 * mu * (lambda + mu) / (lambda + 2.0 * mu), nu: lambda / (lambda + 2.0 * mu), g_pa: mu, k_pa: lambda + mu }
}

/// The square grid of beams `t_over_l0`·l0 wide (no edges), its element carrying `g_shear_pa`
/// in ζ, with rotations free: E1 = E2 = E·t/l0 (the beams along the load only stretch),
/// ν12 = 0, and G12 = G_s·t/(2 l0) (each node turns by the local rotation, which halves every
/// beam's shear).
pub fn square_grid(e_pa: f64, g_shear_pa: f64, t_over_l0: f64) -> Isotropic {
    let e = e_pa * t_over_l0;
    Isotropic { e_pa: e, nu: 0.0, g_pa: 0.5 * g_shear_pa * t_over_l0, k_pa: 0.5 * e }
}
