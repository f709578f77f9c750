//! The break instant inside a step: the rare path that books a breaking bond.
//!
//! The scheme applies a bond's force at x_n as an impulse Δt·f_n centred on t_n. A bond found
//! at its criterion at x_n that is dropped at once (the [`BreakInstant::Step`] scheme) has
//! its impulse end at t_n − Δt/2, whenever in (t_{n−1}, t_n] it really crossed: a break-time
//! error of up to ±Δt/2, first order in Δt, which shows in a crack's speed and in the
//! statuses of coarse steps.
//!
//! [`BreakInstant::Resolved`] evaluates the criterion at x_{n−1} too (exactly x_n − Δt·v_{n−½},
//! the velocities the bond pass reads), takes the crossing fraction θ by linear interpolation
//! between the two values, and keeps the bond's force at x_n on with weight w = θ − ½ for this
//! step (w < 0 takes back part of the last step's impulse): the impulse then ends at
//! t* = t_{n−1} + θ·Δt up to O(Δt²). The break is reported at t*.
//!
//! The ledger stays closed: the scheme conserves ½·u_{n−1}·M·u_n + V(x_n), in which the force
//! at x_n enters twice, through ½·Δt·u_{n−1}·F_n in step n and ½·Δt·u_n·F_n in step n+1. The
//! bond pass books the bond's energy and the first term's missing part (1 − w)·½·Δt·u_{n−1}·f_n;
//! the second, −w·½·Δt·u_n·f_n, needs u_n and is booked by the time loop after the update
//! ([`LetGo::late_work_j`]).

use super::{beam, chord_strains, Bonds, Particles, TileOut};
use crate::integrator::sin_cos_fast;
use crate::system::{BreakInstant, BreakRule};

/// How a bond that broke in this step let go.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LetGo {
    /// (1 − θ)·Δt: how long before the step's force evaluation the bond crossed its
    /// criterion, s (0 under [`BreakInstant::Step`], which reports the step's time).
    pub lag_s: f64,
    /// The weight w = θ − ½ its force at x_n kept in the step (0 under `Step`).
    pub weight: f64,
    /// Its force on its first particle (lattice frame) and end moments at x_n, N and N·m.
    pub force: [f64; 4],
}

impl LetGo {
    /// The part of the broken bond's booking that needs the velocities u_n after the update
    /// (`v_i`, `v_j`: (vx, vy, vφ) of its particles): −w·½·Δt·u_n·f_n, J.
    pub fn late_work_j(&self, dt_s: f64, v_i: [f64; 3], v_j: [f64; 3]) -> f64 {
        let [gx, gy, mi, mj] = self.force;
        let p = v_i[0] * gx + v_i[1] * gy + v_i[2] * mi - v_j[0] * gx - v_j[1] * gy - v_j[2] * mj;
        -self.weight * 0.5 * dt_s * p
    }
}

/// The state operands of a bond between particles `i` and `j` [`super::gather`] forms, at
/// x_n (`back` = 0) or at x_{n−1} = x_n − Δt·v (`back` = Δt), with the half angles formed
/// afresh.
///
/// SAFETY (of the reads): `i`, `j` below `np` (see `gather`); nothing writes positions or
/// velocities in the bond pass.
fn operands(p: Particles, i: usize, j: usize, back: f64) -> [f64; 5] {
    let at = |a: *mut f64, v: *mut f64, q: usize| unsafe { *a.add(q) - back * *v.add(q) };
    let (uxi, uyi, pi) = (at(p.ux, p.vx, i), at(p.uy, p.vy, i), at(p.phi, p.vphi, i));
    let (uxj, uyj, pj) = (at(p.ux, p.vx, j), at(p.uy, p.vy, j), at(p.phi, p.vphi, j));
    let (t1, t2) = sin_cos_fast(0.5 * (pi + pj));
    [uxj - uxi, uyj - uyi, t1, t2, pj - pi]
}

/// The bond in slot `k`'s break quantity (its strain energy under the energy rules, its largest
/// fibre stress under the stress rule) for the operands `o`, and its threshold.
fn quantity(b: &Bonds, k: usize, o: [f64; 5]) -> (f64, f64) {
    let [dux, duy, t1, t2, dphi] = o;
    match b.rule {
        BreakRule::Energy | BreakRule::EnergyInTension => {
            let e = beam(dux, duy, t1, t2, dphi, b.bl[k], b.bil[k], b.bc[k], b.bs[k], b.bea[k], b.bei[k], b.bga[k]).e;
            (e, b.bcrit[k])
        }
        BreakRule::Stress => {
            let il = b.bil[k];
            let (eps, zeta) = chord_strains(dux, duy, t1, t2, b.bc[k], b.bs[k], il);
            (crate::system::fibre_stress_area(eps, zeta, dphi * il, b.bea[k], b.bga[k], b.bei[k], b.bl[k], b.bsix_t[k]), b.bsig[k])
        }
    }
}

/// The fraction θ ∈ [0, 1] of the last step at which the bond in slot `k` crossed its
/// threshold: linear between its quantity at x_{n−1} and at x_n. A bond that was already at
/// its threshold at x_{n−1} (a threshold just lowered, the first step) or whose quantity did
/// not rise takes θ = ½, the [`BreakInstant::Step`] scheme's instant.
fn crossing_fraction(b: &Bonds, p: Particles, k: usize, i: usize, j: usize, dt_s: f64) -> f64 {
    let (now, crit) = quantity(b, k, operands(p, i, j, 0.0));
    let (before, _) = quantity(b, k, operands(p, i, j, dt_s));
    if before < crit && now > before {
        ((crit - before) / (now - before)).clamp(0.0, 1.0)
    } else {
        0.5
    }
}

/// Books the bond in slot `k` between `i` and `j` that breaks in this step with energy `e`,
/// force (`gx`, `gy`) and end moments `mi`, `mj` at x_n; returns the weight its force keeps
/// in this step (0: none).
#[allow(clippy::too_many_arguments)]
#[inline(never)]
pub(super) fn let_go(b: &Bonds, p: Particles, k: usize, i: usize, j: usize, dt_s: f64, e: f64, [gx, gy, mi, mj]: [f64; 4], out: &mut TileOut) -> f64 {
    let (weight, lag_s) = match b.instant {
        BreakInstant::Step => (0.0, 0.0),
        BreakInstant::Resolved => {
            let theta = crossing_fraction(b, p, k, i, j, dt_s);
            (theta - 0.5, (1.0 - theta) * dt_s)
        }
    };
    // SAFETY: indices below `np` (see `gather`); velocities are not written in the bond pass.
    let (vxi, vyi, vpi, vxj, vyj, vpj) = unsafe { (*p.vx.add(i), *p.vy.add(i), *p.vphi.add(i), *p.vx.add(j), *p.vy.add(j), *p.vphi.add(j)) };
    let half_work = 0.5 * dt_s * (vxi * gx + vyi * gy + vpi * mi - vxj * gx - vyj * gy - vpj * mj);
    // Under `Step` (w = 0) the same operations as ever: e + ½·Δt·u_{n−1}·f_n.
    out.broken_energy_j += if weight == 0.0 { e + half_work } else { e + (1.0 - weight) * half_work };
    out.broken.push(k as u32);
    out.broken_phi.push(e);
    out.broken_at.push(LetGo { lag_s, weight, force: [gx, gy, mi, mj] });
    weight
}
