//! Boundary conditions as per-step effects: degrees of freedom held at zero (a support that
//! holds all three is a prescribed particle instead, which costs nothing per step), degrees of
//! freedom moved along u(t) with their work on the lattice in the ledger, and probes that
//! record the force a region's holds apply and its displacement.

use super::checks::TimeFn;
use super::model::Dof;
use crate::effects::Effect;
use crate::system::System;
use std::sync::{Arc, Mutex};

/// Most samples a probe keeps (every `stride`-th step).
pub const PROBE_SAMPLES: u64 = 2000;

fn force(s: &mut System, dof: Dof) -> &mut Vec<f64> {
    match dof {
        Dof::Ux => &mut s.fx,
        Dof::Uy => &mut s.fy,
        Dof::Phi => &mut s.fphi,
    }
}

fn velocity(s: &mut System, dof: Dof) -> &mut Vec<f64> {
    match dof {
        Dof::Ux => &mut s.vx,
        Dof::Uy => &mut s.vy,
        Dof::Phi => &mut s.vphi,
    }
}

fn displacement(s: &mut System, dof: Dof) -> &mut Vec<f64> {
    match dof {
        Dof::Ux => &mut s.ux,
        Dof::Uy => &mut s.uy,
        Dof::Phi => &mut s.phi,
    }
}

/// Degrees of freedom held at zero: their force and velocity cleared before every move.
pub struct Holds {
    /// (particle, dof).
    pub held: Vec<(usize, Dof)>,
}

impl Effect for Holds {
    fn name(&self) -> &'static str {
        "holds"
    }
    fn before_integrate(&mut self, s: &mut System, _t: f64, _dt: f64) {
        for &(p, d) in &self.held {
            force(s, d)[p] = 0.0;
            velocity(s, d)[p] = 0.0;
        }
    }
}

/// One prescribed motion: `particles`' `dof` follows `f`.
pub struct Motion {
    /// Particles.
    pub particles: Vec<usize>,
    /// Degree of freedom.
    pub dof: Dof,
    /// u(t).
    pub f: TimeFn,
    reaction: f64,
    last_du: f64,
    work_j: f64,
    kinetic_j: f64,
}

impl Motion {
    /// `particles`' `dof` along `f`.
    pub fn new(particles: Vec<usize>, dof: Dof, f: TimeFn) -> Self {
        Motion { particles, dof, f, reaction: 0.0, last_du: 0.0, work_j: 0.0, kinetic_j: 0.0 }
    }
}

/// Prescribed motions: the lattice's force on each moved dof is its reaction (the work over a
/// move by the trapezoid the scheme conserves, as the striker counts it), the force is cleared
/// so the integrator leaves the dof alone, and after the move the dof is set to u(t + Δt).
/// The moved dofs keep their mass, so their kinetic energy — which the ledger counts as
/// ½·m·v_{n−1}·v_n, here ½·m·v² of the velocity set last step — is supplied from outside too and
/// counts as external work.
pub struct Motions(pub Vec<Motion>);

impl Effect for Motions {
    fn name(&self) -> &'static str {
        "loads"
    }
    fn before_integrate(&mut self, s: &mut System, _t: f64, _dt: f64) {
        for m in &mut self.0 {
            let fv = force(s, m.dof);
            let f: f64 = m.particles.iter().map(|&p| fv[p]).sum();
            m.work_j -= 0.5 * (m.reaction + f) * m.last_du;
            m.reaction = f;
            let inertia = if m.dof == Dof::Phi { &s.inertia } else { &s.mass };
            let v = match m.dof {
                Dof::Ux => &s.vx,
                Dof::Uy => &s.vy,
                Dof::Phi => &s.vphi,
            };
            m.kinetic_j = m.particles.iter().map(|&p| 0.5 * inertia[p] * v[p] * v[p]).sum();
            let fv = force(s, m.dof);
            for &p in &m.particles {
                fv[p] = 0.0;
            }
        }
    }
    fn after_integrate(&mut self, s: &mut System, t: f64, dt: f64) {
        for m in &mut self.0 {
            let (u0, u1, v1) = (m.f.value(t), m.f.value(t + dt), m.f.rate(t + dt));
            m.last_du = u1 - u0;
            for &p in &m.particles {
                displacement(s, m.dof)[p] = u1;
                velocity(s, m.dof)[p] = v1;
            }
            if m.dof == Dof::Phi {
                for &p in &m.particles {
                    let (sn, c) = (0.5 * u1).sin_cos();
                    s.sh[p] = sn;
                    s.ch[p] = c;
                }
            }
        }
    }
    fn external_work_j(&self) -> f64 {
        self.0.iter().map(|m| m.work_j + m.kinetic_j).sum()
    }
}

/// What a probe recorded.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ReactionSeries {
    /// Sample times, s.
    pub t_s: Vec<f64>,
    /// The force the specimen's holds, loads and strikers apply to the region along the dof
    /// (minus the lattice's force on it), N (N·m for φ).
    pub force_n: Vec<f64>,
    /// The region's mean displacement along the dof, m (rad).
    pub u_m: Vec<f64>,
    /// Largest |force| over every step, N.
    pub peak_force_n: f64,
    /// When it was reached, s.
    pub peak_t_s: f64,
    /// Σ force·Δt over every step, N·s.
    #[serde(default)]
    pub impulse_n_s: f64,
}

/// The part of the time before the first break a load-line stiffness is fitted over: its
/// second half (the first carries the loading's first transits).
pub const STIFFNESS_FIT_FROM: f64 = 0.5;

/// A load-line stiffness: the least-squares secant F = k·u over a window of a reaction's samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StiffnessFit {
    /// k, N/m.
    pub n_per_m: f64,
    /// Samples fitted.
    pub samples: usize,
    /// The window, s.
    pub from_s: f64,
    /// See `from_s`.
    pub to_s: f64,
}

impl ReactionSeries {
    /// The least-squares secant stiffness k = Σ F·u / Σ u² over the samples from
    /// [`STIFFNESS_FIT_FROM`] of `before_s` up to it: a line through the origin, so the force's
    /// oscillation in a dynamic test averages out instead of tilting a free slope (on the C(T)
    /// specimen the windows from 0, 0.25 and 0.5 of the time agree to 0.1 %). None with fewer
    /// than three samples.
    pub fn stiffness_before(&self, before_s: f64) -> Option<StiffnessFit> {
        let from = STIFFNESS_FIT_FROM * before_s;
        let idx: Vec<usize> = (0..self.t_s.len()).filter(|&k| self.t_s[k] >= from && self.t_s[k] < before_s).collect();
        let (fu, uu) = idx.iter().fold((0.0, 0.0), |(a, b), &k| (a + self.force_n[k] * self.u_m[k], b + self.u_m[k] * self.u_m[k]));
        (idx.len() >= 3 && uu > 0.0).then(|| StiffnessFit { n_per_m: fu / uu, samples: idx.len(), from_s: from, to_s: before_s })
    }
}

/// Records a region's reaction each step (before any hold clears the forces).
pub struct Probe {
    /// Particles.
    pub particles: Vec<usize>,
    /// Degree of freedom.
    pub dof: Dof,
    /// Sample every this many steps.
    pub stride: u64,
    /// Shared with the experiment, which reads it at the end.
    pub out: Arc<Mutex<ReactionSeries>>,
    step: u64,
}

impl Probe {
    /// A probe sampling every `stride` steps.
    pub fn new(particles: Vec<usize>, dof: Dof, stride: u64) -> (Self, Arc<Mutex<ReactionSeries>>) {
        let out = Arc::new(Mutex::new(ReactionSeries::default()));
        (Probe { particles, dof, stride: stride.max(1), out: out.clone(), step: 0 }, out)
    }
}

impl Effect for Probe {
    fn name(&self) -> &'static str {
        "probe"
    }
    fn before_integrate(&mut self, s: &mut System, t: f64, dt: f64) {
        let f: f64 = -self.particles.iter().map(|&p| force(s, self.dof)[p]).sum::<f64>();
        let Ok(mut o) = self.out.lock() else { return };
        o.impulse_n_s += f * dt;
        if f.abs() > o.peak_force_n.abs() {
            o.peak_force_n = f;
            o.peak_t_s = t;
        }
        if self.step.is_multiple_of(self.stride) {
            let u = displacement(s, self.dof);
            let mean = self.particles.iter().map(|&p| u[p]).sum::<f64>() / self.particles.len() as f64;
            o.t_s.push(t);
            o.force_n.push(f);
            o.u_m.push(mean);
        }
        self.step += 1;
    }
}

#[cfg(test)]
mod stiffness_tests {
    use super::ReactionSeries;

    #[test]
    fn the_secant_fit_recovers_a_stiffness_through_an_oscillating_load() {
        // u = v·t, F = k·u·(1 + 0.3·sin(ωt)) over 20 periods before the break at T = 1 ms: the
        // oscillation's share of Σ F·u / Σ u² over [T/2, T] is 0.3·∫t² sin ωt/∫t², whose
        // boundary terms bound it by 0.3·(5/4)T²/ω / (7T³/24) = 0.3·(30/7)/(ωT) = 1.02 %;
        // without it the fit is exact to round-off.
        let (k, v, w) = (1.26e8, 2.0, 2.0 * std::f64::consts::PI * 20.0 / 1e-3);
        for amp in [0.0, 0.3] {
            let t: Vec<f64> = (0..1000).map(|i| i as f64 * 1.2e-6).collect();
            let u: Vec<f64> = t.iter().map(|t| v * t).collect();
            let f: Vec<f64> = t.iter().zip(&u).map(|(t, u)| k * u * (1.0 + amp * (w * t).sin())).collect();
            let s = ReactionSeries { t_s: t, force_n: f, u_m: u, ..ReactionSeries::default() };
            let fit = s.stiffness_before(1e-3).unwrap();
            let tol = if amp == 0.0 { 1e-12 } else { 0.0102 };
            assert!(((fit.n_per_m - k) / k).abs() < tol, "amplitude {amp}: k = {:e}", fit.n_per_m);
            assert_eq!(fit.samples, (0..1000).filter(|i| (0.5e-3..1e-3).contains(&(*i as f64 * 1.2e-6))).count());
        }
    }
}
