//! The forecast arrest: end a run whose cracks have stopped as soon as the rest of its
//! relaxation is known to break nothing, instead of stepping through three of the lattice's
//! slowest relaxation times.
//!
//! Why not an energy bound alone. With the boundary held still and damping ≥ 0 the scheme's
//! energy never grows, so with u_s the static state of the cracked lattice and A = E − U_s the
//! energy above it, no bond k ever breaks while A < (√Φ_crit,k − √Φ_k(u_s))² (its energy is a
//! quadratic form in u). Measured on the arrested honeycomb strip, A is 200× the least margin
//! a transit after arrest and decays with the slowest, overdamped mode (τ ≈ 10⁻³ s): the bound
//! holds only about when the relaxation rule's window ends anyway. Sharpening it by each bond's
//! share of A (λ_max(H_k·K⁻¹)) still left every bond a candidate.
//!
//! What is done instead. Once the cracks have been still for the transit window, the
//! underdamped motion has decayed by e^(−r·t) (e^(−45) on the paper's strip) and what is left
//! is the slow relaxation towards u_s. That is forecast on the linearised lattice about u_s,
//! M·δü + r·M·δu̇ + K·δu = 0 (the damping is mass-proportional, the paper's), by backward Euler
//! with a step of [`FORECAST_STEPS_PER_RELAXATION`]ths of the slowest relaxation time, each
//! step one solve with a single factor of K + (1 + r·h)/h²·M; every breakable bond's (full,
//! nonlinear) energy is evaluated on the way. The forecast ends at the energy bound above,
//! which from then on holds for the linear model, and the arrest is certified when no bond
//! came within [`FORECAST_MAX_RATIO`] of its threshold on the way. Backward Euler decays the
//! slow mode a little slower than it does (by h/(2τ) per τ: 7.5 % more amplitude after 3τ), on
//! the side that keeps bonds nearer their thresholds.
//!
//! What it costs: a static solve of the cracked lattice (chord steps on one Cholesky factor),
//! a second factor, and one solve and one pass over the bonds a forecast step: about a
//! thousand explicit steps of the 46-cell honeycomb strip, against the ten thousand the
//! relaxation window waits.

use crate::bond::bond_energy;
use crate::statics::{energy_gradient, free_dof_map_except, Factored, SymbolicCache};
use crate::system::System;
use crate::tangent::Tangent;

/// The available energy is multiplied by this before the final bound compares it with the
/// margins: the bound is the linear model's, and an arrested lattice's strains (~1e-3) move
/// its energies by well under 1 %; a factor of 2 leaves room for that many times.
pub const CERTIFY_SAFETY: f64 = 2.0;
/// The forecast's step, in the intact lattice's slowest relaxation time τ: the cracked
/// strip's slowest mode is about five times slower than τ, and backward Euler is stable at any
/// step; mode by mode it decays an overdamped amplitude by 1/(1 + h·λ) ≥ e^(−h·λ), never
/// faster than the lattice does. One step size, so one factor (a factorisation costs about
/// thirty forecast steps).
pub const FORECAST_STEP: f64 = 1.0;
/// The forecast gives up (not certified now) after this many steps.
pub const FORECAST_MAX_STEPS: u32 = 60;
/// No bond may come nearer its threshold than this fraction of it on the forecast path (its
/// energy Φ/Φ_crit): the forecast's own error on the slow mode is a few per cent in amplitude.
pub const FORECAST_MAX_RATIO: f64 = 0.9;

/// What a forecast found.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Certificate {
    /// The energy above the static state when the forecast started (linear model), J.
    pub available_j: f64,
    /// The least margin (√Φ_crit − √Φ_s)² over breakable intact bonds, J.
    pub least_margin_j: f64,
    /// The largest Φ/Φ_crit of any breakable bond on the forecast path (the static state
    /// included).
    pub max_ratio: f64,
    /// The largest Φ/Φ_crit of any breakable bond at the static state itself. Above
    /// [`FORECAST_MAX_RATIO`] no later forecast can pass until a bond breaks and moves the
    /// static state (see [`Certificate::futile`]).
    pub static_ratio: f64,
    /// Forecast steps taken.
    pub steps: u32,
    /// No bond can reach its threshold again.
    pub certified: bool,
}

impl Certificate {
    /// The static state itself stands too near a threshold: every forecast from this lattice
    /// ends there, so the run need not try again before its intact bonds change.
    pub fn futile(&self) -> bool {
        self.static_ratio > FORECAST_MAX_RATIO
    }
}

/// Forecast the relaxation of `s` (dofs in `held`, 3·p + c, fixed besides its prescribed
/// particles) under damping `rate_per_s`, the intact lattice's slowest relaxation time being
/// `relaxation_s`.
/// Any failure to forecast (no static state, a loose piece, a bond near threshold) is "not
/// certified", never an error: the run then keeps stepping.
pub fn forecast(s: &System, held: &[usize], rate_per_s: f64, relaxation_s: f64) -> Certificate {
    let mut out = Certificate::default();
    if !(rate_per_s > 0.0 && relaxation_s > 0.0 && relaxation_s.is_finite()) {
        return out;
    }
    // Particles with no intact bond carry no energy and would make the tangent singular.
    let mut bonded = vec![false; s.particles()];
    for k in s.intact() {
        let (i, j) = s.ends(k);
        bonded[i] = true;
        bonded[j] = true;
    }
    let mut fixed: Vec<usize> = held.to_vec();
    fixed.extend((0..s.particles()).filter(|&p| !bonded[p]).flat_map(|p| [3 * p, 3 * p + 1, 3 * p + 2]));
    // The static state: one Newton step from the current state on its tangent, the tangent
    // the forecast runs on (the lattice is a strain of ~1e-3 from it: the step leaves a
    // residual of that order of the last, well inside the forecast's own approximations).
    let (map, n) = free_dof_map_except(s, &fixed);
    let mut k = Tangent::pattern(s, &map, n);
    k.assemble(s, &map);
    let mut cache = SymbolicCache::default();
    let Ok(stiff) = Factored::cholesky(&k, &mut cache) else { return out };
    let (g, _) = energy_gradient(s);
    let mut step: Vec<f64> = vec![0.0; n];
    for (d, &f) in map.iter().enumerate() {
        if f != u32::MAX {
            step[f as usize] = -g[d];
        }
    }
    stiff.solve(&mut step);
    let mut st = s.clone();
    for (d, &f) in map.iter().enumerate() {
        if f != u32::MAX {
            let (p, x) = (d / 3, step[f as usize]);
            match d % 3 {
                0 => st.ux[p] += x,
                1 => st.uy[p] += x,
                _ => st.phi[p] += x,
            }
        }
    }
    st.sync_half_angles();
    let breakable: Vec<usize> = st.intact().filter(|&k| st.bphi_crit[k].is_finite()).collect();
    let ratio_at = |x: &System| breakable.iter().map(|&k| bond_ratio(x, k)).fold(0.0, f64::max);
    let mut margin = f64::INFINITY;
    for &k in &breakable {
        let (i, j) = st.ends(k);
        let e = bond_energy(&st.frame(k), &st.section(k), &st.dof(i), &st.dof(j));
        margin = margin.min((st.bphi_crit[k].sqrt() - e.sqrt()).max(0.0).powi(2));
    }
    out.least_margin_j = margin;
    // The path from the state now (its bonds may stand nearer their thresholds than the
    // static state's) to the static state.
    out.static_ratio = ratio_at(&st);
    out.max_ratio = ratio_at(s).max(out.static_ratio);
    if out.max_ratio > FORECAST_MAX_RATIO {
        return out;
    }
    // Per free dof: its mass (or rotary inertia), its deviation from u_s and its velocity.
    let (mut mass, mut du, mut v) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for (d, &f) in map.iter().enumerate() {
        if f == u32::MAX {
            continue;
        }
        let (p, f) = (d / 3, f as usize);
        (mass[f], du[f], v[f]) = match d % 3 {
            0 => (s.mass[p], s.ux[p] - st.ux[p], s.vx[p]),
            1 => (s.mass[p], s.uy[p] - st.uy[p], s.vy[p]),
            _ => (s.inertia[p], s.phi[p] - st.phi[p], s.vphi[p]),
        };
    }
    let mut kdu = vec![0.0; n];
    let energy = |du: &[f64], v: &[f64], kdu: &mut [f64]| {
        k.mul(du, kdu);
        0.5 * (0..n).map(|f| mass[f] * v[f] * v[f] + du[f] * kdu[f]).sum::<f64>()
    };
    out.available_j = energy(&du, &v, &mut kdu);
    let h = FORECAST_STEP * relaxation_s;
    let mut shifted = k.clone();
    shifted.add_diagonal(&mass.iter().map(|m| m * (1.0 + rate_per_s * h) / (h * h)).collect::<Vec<_>>());
    let Ok(factor) = Factored::cholesky(&shifted, &mut cache) else { return out };
    let mut x = st.clone();
    let mut available = out.available_j;
    while out.steps < FORECAST_MAX_STEPS {
        if CERTIFY_SAFETY * available < margin {
            out.certified = true;
            return out;
        }
        // [K + (1 + r·h)/h²·M]·v' = M·v/h² − K·δu/h, then δu += h·v'.
        let mut rhs: Vec<f64> = (0..n).map(|f| mass[f] * v[f] / (h * h) - kdu[f] / h).collect();
        factor.solve(&mut rhs);
        v = rhs;
        for f in 0..n {
            du[f] += h * v[f];
        }
        out.steps += 1;
        for (d, &f) in map.iter().enumerate() {
            if f != u32::MAX {
                let p = d / 3;
                match d % 3 {
                    0 => x.ux[p] = st.ux[p] + du[f as usize],
                    1 => x.uy[p] = st.uy[p] + du[f as usize],
                    _ => x.phi[p] = st.phi[p] + du[f as usize],
                }
            }
        }
        out.max_ratio = out.max_ratio.max(ratio_at(&x));
        if out.max_ratio > FORECAST_MAX_RATIO {
            return out;
        }
        available = energy(&du, &v, &mut kdu);
    }
    out
}

/// Bond `k`'s energy over its threshold, Φ/Φ_crit, in the state of `s`.
fn bond_ratio(s: &System, k: usize) -> f64 {
    let (i, j) = s.ends(k);
    bond_energy(&s.frame(k), &s.section(k), &s.dof(i), &s.dof(j)) / s.bphi_crit[k]
}
