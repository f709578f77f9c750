//! The solver's state as dense struct-of-arrays, indexed by `u32` particle and bond numbers.
//!
//! Bonds carry their precomputed frame (l, 1/l, cos β, sin β) and stiffnesses so the hot loop
//! reads a handful of contiguous arrays and does no trigonometry or division per bond: sin and
//! cos of φ/2 are kept per particle and combined by the angle-addition formulas.
//!
//! Bond slots are sorted into tiles ([`crate::tiles`]): tiles of one parity share no particle,
//! which is what lets [`crate::kernel`] thread the force scatter and keep a tile's data in
//! cache. A broken bond keeps its slot with zero stiffness (it adds exact zeros), so the order
//! never changes during a run; `bid` maps a slot to the lattice's bond index.

use crate::bond::{BondFrame, Dof3, Section};
use crate::tiles::{is_valid, tile, Tiles};
use crate::lattice::Lattice;
use crate::material::Material;

/// Particle and bond arrays of one run.
#[derive(Clone, Debug)]
pub struct System {
    /// Displacement u_x, m.
    pub ux: Vec<f64>,
    /// Displacement u_y, m.
    pub uy: Vec<f64>,
    /// Rotation φ, rad.
    pub phi: Vec<f64>,
    /// Velocity (the half-step velocity of the scheme), m/s.
    pub vx: Vec<f64>,
    /// Velocity, m/s.
    pub vy: Vec<f64>,
    /// Angular velocity, rad/s.
    pub vphi: Vec<f64>,
    /// Force, N.
    pub fx: Vec<f64>,
    /// Force, N.
    pub fy: Vec<f64>,
    /// Moment, N·m.
    pub fphi: Vec<f64>,
    /// Mass, kg.
    pub mass: Vec<f64>,
    /// Rotational inertia α·m, kg·m².
    pub inertia: Vec<f64>,
    /// 1/m, or 0 for a prescribed (clamped) particle, 1/kg.
    pub inv_m: Vec<f64>,
    /// 1/J, or 0 for a prescribed particle, 1/(kg·m²).
    pub inv_j: Vec<f64>,
    /// sin(φ/2), kept in step with `phi`.
    pub sh: Vec<f64>,
    /// cos(φ/2), kept in step with `phi`.
    pub ch: Vec<f64>,
    /// Bond first particle (private: the colouring's no-shared-particle invariant rests on it).
    bi: Vec<u32>,
    /// Bond second particle.
    bj: Vec<u32>,
    /// The tiling of slots and particles (private, with `bi`/`bj`: the kernel relies on it).
    tiles: Tiles,
    /// Particles the tiling was validated for (the particle arrays are public and could be
    /// resized; the step checks they were not).
    np_built: usize,
    /// True while the bond in this slot is intact.
    intact: Vec<bool>,
    /// Number of intact bonds.
    n_intact: usize,
    // The bonds' frames and stiffnesses: set by `new`, changed only by `break_bond`, which keeps
    // the step's run-order copy of them (`run_bonds`) equal; read them through `frame`,
    // `section` and `length_m` outside the crate.
    /// Initial length, m.
    pub(crate) bl: Vec<f64>,
    /// 1/l, 1/m.
    pub(crate) bil: Vec<f64>,
    /// cos β.
    pub(crate) bc: Vec<f64>,
    /// sin β.
    pub(crate) bs: Vec<f64>,
    /// E·A, N.
    pub(crate) bea: Vec<f64>,
    /// E·I, N·m².
    pub(crate) bei: Vec<f64>,
    /// G·A the bond carries in its shear strain, N: (G/E)·E·A for the paper's beam, the frame
    /// member's series of shear and antisymmetric bending for a frame wall
    /// ([`crate::lattice::ElementSpec::shear_over_axial`]).
    pub(crate) bga: Vec<f64>,
    /// G·A/E·A of each bond (fixed: a stiffer material scales both).
    bgr: Vec<f64>,
    /// The pair runs' bonds in run order, for the step ([`crate::kernel`]'s row path).
    run_bonds: crate::kernel::RunBonds,
    /// Energy at which the bond breaks: Ψ0·A·l (Ψ ≥ Ψ0 ⟺ Φ ≥ Ψ0·A·l), J. +∞ without fracture.
    pub bphi_crit: Vec<f64>,
    /// G/E of the material.
    pub g_over_e: f64,
    /// The lattice's element.
    pub element: crate::lattice::ElementSpec,
    /// Under [`BreakRule::Stress`]: the largest fibre stress's threshold times the area,
    /// σ_f·A, N (+∞ for a bond that never breaks). `bphi_crit` then holds the least energy at
    /// which that stress can be reached, the step's cheap first test.
    pub bsig_crit: Vec<f64>,
    /// 6/t of each bond (t its in-plane width), 1/m: the fibre stress of an end moment M is
    /// 6M/(B·t²), so σ·A = N + (6/t)·|M_end|.
    pub(crate) bsix_t: Vec<f64>,
    /// Which bonds at their break energy break.
    pub break_rule: BreakRule,
    /// When within its step a breaking bond lets go.
    pub break_instant: BreakInstant,
    /// Cross-section area A, m².
    pub barea: Vec<f64>,
    /// Index in the lattice of the bond in each slot.
    pub bid: Vec<u32>,
}

/// Which bonds break once their energy reaches Ψ0·A·l.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BreakRule {
    /// Every such bond, stretched or compressed (the paper's Ψ ≥ Ψ0).
    #[default]
    Energy,
    /// Only a stretched one (axial strain ε > 0), as bond-based peridynamics breaks on
    /// stretch: without contact, a compressed bond that breaks lets its particles pass through
    /// each other, which an impact does at once.
    EnergyInTension,
    /// The largest tensile fibre stress at either end, N/A + 6·|M_end|/(B·t²) with N signed
    /// (tension positive) and |M_end| = |M_mid| + |Q|·L/2, reaching the wall's strength σ_f:
    /// what a brittle wall does at its joints.
    Stress,
}

/// When a bond that reaches its break criterion in step n lets go of its particles.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BreakInstant {
    /// At the step's force evaluation x_n: the bond's impulse stops at the middle of the
    /// step before, whenever in that interval it crossed (an error of up to ±Δt/2 in its
    /// break time, first order in Δt). The scheme every study before this choice ran.
    #[default]
    Step,
    /// At the crossing: the criterion is evaluated at x_{n−1} = x_n − Δt·v_{n−½} too, the
    /// instant t* = t_{n−1} + θ·Δt interpolated between the two, and the bond's force at x_n
    /// applied with weight θ − ½ in step n so that its impulse ends at t* (to O(Δt²)); the
    /// break is reported at t*.
    Resolved,
}

/// Numerical slack on the stress rule's energy filter: the filter is a bound, made a little
/// lower so that rounding never hides a bond at its stress.
pub const STRESS_FILTER_SLACK: f64 = 1e-9;

impl System {
    /// Arrays for `lattice` in `material`, at rest, every particle free, no fracture.
    pub fn new(lattice: &Lattice, material: &Material, thickness_m: f64) -> System {
        let n = lattice.particles();
        let nb = lattice.bonds();
        let g = material.g_pa();
        let tiles = tile(&lattice.x, &lattice.y, &lattice.bi, &lattice.bj);
        // The kernel's unsynchronised scatter is sound only with a valid tiling.
        assert!(is_valid(n, &lattice.bi, &lattice.bj, &tiles), "bond tiling shares a particle between tiles of one parity");
        let order = tiles.order.clone();
        let mut s = System {
            ux: vec![0.0; n],
            uy: vec![0.0; n],
            phi: vec![0.0; n],
            vx: vec![0.0; n],
            vy: vec![0.0; n],
            vphi: vec![0.0; n],
            fx: vec![0.0; n],
            fy: vec![0.0; n],
            fphi: vec![0.0; n],
            mass: lattice.mass_kg.clone(),
            inertia: (0..n).map(|p| lattice.alpha_m2[p] * lattice.mass_kg[p]).collect(),
            inv_m: vec![0.0; n],
            inv_j: vec![0.0; n],
            sh: vec![0.0; n],
            ch: vec![1.0; n],
            bi: order.iter().map(|&k| lattice.bi[k as usize]).collect(),
            bj: order.iter().map(|&k| lattice.bj[k as usize]).collect(),
            tiles,
            np_built: n,
            intact: vec![true; nb],
            n_intact: nb,
            bl: Vec::with_capacity(nb),
            bil: Vec::with_capacity(nb),
            bc: Vec::with_capacity(nb),
            bs: Vec::with_capacity(nb),
            bea: Vec::with_capacity(nb),
            g_over_e: g / material.e_pa,
            element: lattice.element,
            break_rule: BreakRule::Energy,
            break_instant: BreakInstant::Step,
            bei: Vec::with_capacity(nb),
            bga: Vec::with_capacity(nb),
            bgr: Vec::with_capacity(nb),
            bsig_crit: vec![f64::INFINITY; nb],
            bsix_t: Vec::with_capacity(nb),
            bphi_crit: vec![f64::INFINITY; nb],
            barea: Vec::with_capacity(nb),
            bid: order,
            run_bonds: crate::kernel::RunBonds::default(),
        };
        for slot in 0..nb {
            let k = s.bid[slot] as usize;
            let (i, j) = (lattice.bi[k] as usize, lattice.bj[k] as usize);
            let f = BondFrame::between(lattice.x[i], lattice.y[i], lattice.x[j], lattice.y[j]);
            let sec = Section::rectangular(material.e_pa, g, lattice.bh[k], thickness_m);
            s.bl.push(f.l_m);
            s.bil.push(1.0 / f.l_m);
            s.bc.push(f.cos_b);
            s.bs.push(f.sin_b);
            s.bea.push(sec.ea_n);
            s.bei.push(sec.ei_nm2);
            // The paper's beam: the same G/E for every bond, its product with EA the same
            // operation the step always did.
            let r = match lattice.element.element {
                crate::lattice::Element::Paper => s.g_over_e,
                crate::lattice::Element::Frame => lattice.element.shear_over_axial(material.e_pa, g, f.l_m, lattice.bh[k]),
            };
            s.bgr.push(r);
            s.bga.push(r * sec.ea_n);
            s.bsix_t.push(6.0 / lattice.bh[k]);
            s.barea.push(lattice.bh[k] * thickness_m);
        }
        for p in 0..n {
            s.inv_m[p] = 1.0 / s.mass[p];
            s.inv_j[p] = 1.0 / s.inertia[p];
        }
        s.run_bonds = crate::kernel::RunBonds::of(&s);
        s
    }

    /// Make each beam `(slot, factor)` that many times stiffer — another material's Young's
    /// modulus at the bulk's Poisson's ratio: EA and EI scale, G/E stays — and refresh the
    /// kernel's copies of the beams.
    pub fn scale_stiffness(&mut self, scaled: &[(usize, f64)]) {
        if scaled.is_empty() {
            return;
        }
        for &(k, f) in scaled {
            self.bea[k] *= f;
            self.bei[k] *= f;
            self.bga[k] = self.bgr[k] * self.bea[k];
        }
        self.run_bonds = crate::kernel::RunBonds::of(self);
    }

    /// Number of particles.
    pub fn particles(&self) -> usize {
        self.ux.len()
    }

    /// Number of bond slots (intact and broken).
    pub fn slots(&self) -> usize {
        self.bi.len()
    }

    /// Number of intact bonds.
    pub fn intact_bonds(&self) -> usize {
        self.n_intact
    }

    /// Slots of the intact bonds, ascending.
    pub fn intact(&self) -> impl Iterator<Item = usize> + '_ {
        (0..self.slots()).filter(|&k| self.intact[k])
    }

    /// True while the bond in `slot` is intact.
    pub fn is_intact(&self, slot: usize) -> bool {
        self.intact[slot]
    }

    /// The two particles of the bond in `slot`.
    #[inline]
    pub fn ends(&self, slot: usize) -> (usize, usize) {
        (self.bi[slot] as usize, self.bj[slot] as usize)
    }

    /// First particle of every slot.
    pub fn bond_i(&self) -> &[u32] {
        &self.bi
    }

    /// Second particle of every slot.
    pub fn bond_j(&self) -> &[u32] {
        &self.bj
    }

    /// Particles the system was built with (and its tiling validated for).
    pub fn particles_built(&self) -> usize {
        self.np_built
    }

    /// The tiling the step runs in.
    pub fn tiles(&self) -> &Tiles {
        &self.tiles
    }

    /// The step's run-order copy of the pair runs' bonds.
    pub(crate) fn run_bonds(&self) -> &crate::kernel::RunBonds {
        &self.run_bonds
    }

    /// Initial length of the bond in `slot`, m.
    pub fn length_m(&self, slot: usize) -> f64 {
        self.bl[slot]
    }

    /// Hold particle `p` still in all three degrees of freedom (it keeps its displacement).
    pub fn prescribe(&mut self, p: usize) {
        self.inv_m[p] = 0.0;
        self.inv_j[p] = 0.0;
        self.vx[p] = 0.0;
        self.vy[p] = 0.0;
        self.vphi[p] = 0.0;
    }

    /// True when particle `p` is prescribed.
    pub fn is_prescribed(&self, p: usize) -> bool {
        self.inv_m[p] == 0.0
    }

    /// State of particle `p`.
    #[inline]
    pub fn dof(&self, p: usize) -> Dof3 {
        [self.ux[p], self.uy[p], self.phi[p]]
    }

    /// Frame of intact bond `k`.
    #[inline]
    pub fn frame(&self, k: usize) -> BondFrame {
        BondFrame { l_m: self.bl[k], cos_b: self.bc[k], sin_b: self.bs[k] }
    }

    /// Section of intact bond `k`.
    #[inline]
    pub fn section(&self, k: usize) -> Section {
        Section { ea_n: self.bea[k], ga_n: self.bga[k], ei_nm2: self.bei[k] }
    }

    /// Recompute sin/cos(φ/2) after `phi` was changed from outside the step loop.
    pub fn sync_half_angles(&mut self) {
        for p in 0..self.particles() {
            let (s, c) = (0.5 * self.phi[p]).sin_cos();
            self.sh[p] = s;
            self.ch[p] = c;
        }
    }

    /// Break the bond in `slot`: it keeps its slot with zero stiffness and an infinite break
    /// energy, so it adds exact zeros to every sum from now on.
    pub fn break_bond(&mut self, slot: usize) {
        if self.intact[slot] {
            self.intact[slot] = false;
            self.n_intact -= 1;
        }
        self.bea[slot] = 0.0;
        self.bei[slot] = 0.0;
        self.bga[slot] = 0.0;
        self.bphi_crit[slot] = f64::INFINITY;
        self.bsig_crit[slot] = f64::INFINITY;
        self.run_bonds.broke(slot);
    }

    /// The shear modulus the bond in `slot` carries in Ψ (paper eq. (8)), Pa: the material's
    /// G for the paper's beam, the frame member's effective G·A/A for a frame wall.
    pub fn psi_shear_modulus(&self, slot: usize, e_pa: f64, g_pa: f64) -> f64 {
        match self.element.element {
            crate::lattice::Element::Paper => g_pa,
            crate::lattice::Element::Frame => self.bgr[slot] * e_pa,
        }
    }

    /// Set the stress rule's thresholds: bond `slot` breaks when its largest fibre stress
    /// reaches `strength_pa` (+∞: never). The energy filter is the least Φ at which that stress
    /// can be reached: σ·A = N + c_Q·|Q| + c_M·|M| with c_Q = 3L/t, c_M = 6/t, and by
    /// Cauchy–Schwarz (σ·A)² ≤ (2Φ/L)·(EA + c_Q²·GA + c_M²·EI).
    pub fn set_strength(&mut self, slot: usize, strength_pa: f64) {
        if !strength_pa.is_finite() {
            self.bsig_crit[slot] = f64::INFINITY;
            self.bphi_crit[slot] = f64::INFINITY;
            return;
        }
        let sig_a = strength_pa * self.barea[slot];
        let (cm, l) = (self.bsix_t[slot], self.bl[slot]);
        let cq = 0.5 * l * cm;
        let d = self.bea[slot] + cq * cq * self.bga[slot] + cm * cm * self.bei[slot];
        self.bsig_crit[slot] = sig_a;
        self.bphi_crit[slot] = (1.0 - STRESS_FILTER_SLACK) * l * sig_a * sig_a / (2.0 * d);
    }

    /// The largest fibre stress of the bond in `slot` at the current state, Pa.
    pub fn fibre_stress_pa(&self, slot: usize) -> f64 {
        let (i, j) = self.ends(slot);
        let st = crate::bond::bond_strains(&self.frame(slot), &self.dof(i), &self.dof(j));
        fibre_stress_area(st.eps, st.zeta, st.kappa, self.bea[slot], self.bga[slot], self.bei[slot], self.bl[slot], self.bsix_t[slot]) / self.barea[slot]
    }

    /// Total strain energy of the intact bonds, J.
    pub fn strain_energy(&self) -> f64 {
        self.intact()
            .map(|k| crate::bond::bond_energy(&self.frame(k), &self.section(k), &self.dof(self.bi[k] as usize), &self.dof(self.bj[k] as usize)))
            .sum()
    }

    /// Kinetic energy ½ m v² + ½ J ω² of the current velocities, J.
    pub fn kinetic_energy(&self) -> f64 {
        (0..self.particles())
            .map(|p| 0.5 * self.mass[p] * (self.vx[p] * self.vx[p] + self.vy[p] * self.vy[p]) + 0.5 * self.inertia[p] * self.vphi[p] * self.vphi[p])
            .sum()
    }
}

/// σ_max·A of a bond, N: N + (6/t)·(|M_mid| + |Q|·L/2) with N = EA·ε, Q = GA·ζ, M_mid = EI·κ.
/// Equilibrium makes the moment linear along the bond with the shear force as its slope, so
/// the larger end moment is |M_mid| + |Q|·L/2 for either element.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn fibre_stress_area(eps: f64, zeta: f64, kappa: f64, ea: f64, ga: f64, ei: f64, l: f64, six_t: f64) -> f64 {
    let n = ea * eps;
    let q = ga * zeta;
    let m = ei * kappa;
    n + six_t * (m.abs() + 0.5 * l * q.abs())
}
