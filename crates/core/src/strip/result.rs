//! The strip's result, read off its specimen's run: what the crack measurement found, the
//! energies of the paper's plots (γf by the bulk formula and held by the lattice's far field,
//! Ψ0/Ψ_far), the speeds they are divided by, the run's bookkeeping.

use super::Scene;
use crate::integrator::lambda_for;
use crate::lattice::Lattice;
use crate::pipeline::PhaseSeconds;
use crate::result::{RunResult, Status};
use crate::scene::{EnergyFrom, SpeedScale};
use crate::specimen::run::StripExtras;
use crate::specimen::SpecimenResult;

/// The regular lattice's own long-wave shear speed along the crack (x), rotations free, m/s:
/// a periodic cell of the strip's lattice (its spacing, walls, beams per wall, material and
/// mass rule), exact for any whole number of repeat units, so the smallest is used.
pub fn lattice_c2_m_s(sc: &Scene, lat: &Lattice) -> f64 {
    let t = sc.grid.walls.first().map_or(0.1 * lat.spacing_m, |w| w.width_m);
    regular_lattice_c2_m_s(lat.kind, lat.spacing_m, t / lat.spacing_m, sc.wall_segments, &sc.material, sc.thickness_m, sc.mass_rule, sc.element, None)
}

/// The long-wave shear speed along the rows (x) of the regular lattice of `kind`, spacing (or
/// wall length) `spacing_m`, wall width over L, beams per wall, material, thickness and mass
/// rule, its element, and the square or triangular grid's beam width over l0 when given,
/// rotations free, m/s (NaN where its periodic cell cannot be built).
#[allow(clippy::too_many_arguments)]
pub fn regular_lattice_c2_m_s(kind: crate::LatticeKind, spacing_m: f64, wall_width_over_l: f64, segments: u32, material: &crate::material::Material, thickness_m: f64, mass_rule: crate::lattice::MassRule, element: crate::lattice::ElementSpec, beam_width_over_l: Option<f64>) -> f64 {
    regular_lattice_speeds(kind, spacing_m, wall_width_over_l, segments, material, thickness_m, mass_rule, element, beam_width_over_l).0
}

/// [`regular_lattice_c2_m_s`] and the lattice's own Rayleigh speed, m/s: for the elastically
/// isotropic lattices (triangular, honeycomb) c_R from the plane-stress Rayleigh equation at the
/// cell's ν* ([`crate::material::rayleigh_over_c2_plane_stress`]) times c2; NaN for the
/// orthotropic square grid (its surface wave is not the isotropic one) and for a foam.
#[allow(clippy::too_many_arguments)]
pub fn regular_lattice_speeds(kind: crate::LatticeKind, spacing_m: f64, wall_width_over_l: f64, segments: u32, material: &crate::material::Material, thickness_m: f64, mass_rule: crate::lattice::MassRule, element: crate::lattice::ElementSpec, beam_width_over_l: Option<f64>) -> (f64, f64) {
    use crate::properties::{gradient_stiffness_with, homogenize::effective_density_with, honeycomb_cell, square_cell, Constants, Rotations, WaveSpeeds};
    let cell = match kind {
        crate::LatticeKind::Square => square_cell(2, 2, spacing_m),
        crate::LatticeKind::Honeycomb => honeycomb_cell(1, 2, spacing_m, wall_width_over_l),
        crate::LatticeKind::Triangular => crate::properties::cell::triangular_cell(2, 2, spacing_m),
        crate::LatticeKind::Voronoi | crate::LatticeKind::File => return (f64::NAN, f64::NAN),
    };
    let cell = cell.map(|mut c| {
        if let (Some(w), crate::LatticeKind::Square | crate::LatticeKind::Triangular) = (beam_width_over_l, kind) {
            c.walls.iter_mut().for_each(|x| x.width_m = w * spacing_m);
        }
        c
    });
    let a = cell.and_then(|c| gradient_stiffness_with(&c, segments, element, material, thickness_m, Rotations::Free).map(|a| (c, a)));
    match a {
        Ok((c, a)) => {
            let c2 = WaveSpeeds::from_stiffness(&a, effective_density_with(&c, material, mass_rule, element.element)).c2_x_m_s;
            let c_r = match (kind, Constants::from_stiffness(&a)) {
                (crate::LatticeKind::Square, _) | (_, Err(_)) => f64::NAN,
                (_, Ok(k)) => c2 * crate::material::rayleigh_over_c2_plane_stress(k.nu12),
            };
            (c2, c_r)
        }
        Err(_) => (f64::NAN, f64::NAN),
    }
}

/// The strip's record of its specimen's run `r` on `lat`, with the run's `extras` and `phases`.
pub(super) fn strip_result(sc: &Scene, lat: &Lattice, r: SpecimenResult, x: StripExtras, phases: PhaseSeconds) -> RunResult {
    let m = sc.material;
    let crack = r.crack(super::specimen::CRACK).expect("the strip's specimen measures its crack").clone();
    let far = crack.far_field.expect("the strip's specimen measures its far field");
    let window = crack.window.expect("the strip's crack has its window");
    let h = 0.5 * lat.height_m;
    let a0 = lat.a0_m;
    // The opening: the run's own when the lattice set it, else the bulk formula's at a0.
    let v_c = r.critical_opening_m.unwrap_or_else(|| super::nilsson_opening_m(lat.height_m, a0, &m));
    let gamma_f_bulk = super::bulk_gamma_f_of(v_c, lat.height_m, &m);
    let gamma_f_lattice = far.gamma_f_j_m2;
    let gamma_f = match sc.energy_from {
        EnergyFrom::Bulk => gamma_f_bulk,
        EnergyFrom::Lattice => gamma_f_lattice,
    };
    let gamma_0 = m.kc_pa_sqrt_m * m.kc_pa_sqrt_m / (2.0 * m.e_pa);
    let c2_bulk = m.c2_m_s();
    let c2_lattice = lattice_c2_m_s(sc, lat);
    let c2 = match sc.normalise_by {
        SpeedScale::Bulk => c2_bulk,
        SpeedScale::Lattice => c2_lattice,
    };
    let status = r.status;
    let fit = x.fit;
    // A crack can cross the window in jumps (damage ahead joining it): it propagated, but with
    // fewer than three front advances there is no velocity to fit, and the result says so.
    let diagnostic = match (&r.diagnostic, status, fit) {
        (Some(d), _, _) => Some(d.clone()),
        (None, Status::Propagated, None) => Some("the front crossed the velocity window in fewer than 3 advances: no velocity".into()),
        _ => None,
    };
    let propagated = status == Status::Propagated;
    let v = if propagated { fit.map(|f| f.v_m_s) } else { None };
    let band_v = if propagated { window.band_velocity_m_s } else { None };
    let run_distance = crack.front_past_tip_m;
    let last_t = x.tip_t_s.last().copied().unwrap_or(0.0);
    let dt = r.dt_s;
    let mut history = r.history;
    if let Some(hist) = history.as_mut() {
        for &(t, along, across, joined) in &x.breaks {
            hist.break_t_s.push(t);
            hist.break_x_m.push(along);
            hist.break_y_m.push(across + lat.crack_y_m);
            hist.break_in_crack.push(joined);
        }
    }
    let preload = r.preload.expect("the strip's specimen is pre-loaded");
    RunResult {
        status,
        diagnostic,
        lattice: lat.kind.name().to_string(),
        particles: r.particles,
        bonds: r.bonds,
        a0_m: a0,
        a0_over_l0: a0 / lat.spacing_m,
        spacing_m: lat.spacing_m,
        h_m: h,
        v_c_m: v_c,
        c2_m_s: c2,
        c2_bulk_m_s: c2_bulk,
        c2_lattice_m_s: c2_lattice,
        energy_from: sc.energy_from,
        normalise_by: sc.normalise_by,
        gamma_f_bulk_j_m2: gamma_f_bulk,
        gamma_f_lattice_j_m2: gamma_f_lattice,
        gamma_f_j_m2: gamma_f,
        gamma_0_j_m2: gamma_0,
        gamma_f_over_gamma_0: gamma_f / gamma_0,
        psi0: r.psi0,
        psi_far: far.psi_far_j_m3,
        psi0_over_psi_far: r.psi0 / far.psi_far_j_m3,
        v_m_s: v,
        v_over_c2: v.map(|v| v / c2),
        v_over_c2_bulk: v.map(|v| v / c2_bulk),
        v_over_c2_lattice: v.map(|v| v / c2_lattice),
        fit_r2: if propagated { fit.map(|f| f.r2) } else { None },
        fit_points: fit.map(|f| f.points).unwrap_or(0),
        band_v_m_s: band_v,
        band_v_over_c2: band_v.map(|v| v / c2),
        branches: window.branches,
        max_branches: window.max_branches,
        branched: window.max_branches >= 2,
        crack_y_extent_m: crack.across_extent_m,
        crack_bonds: crack.path.bonds,
        arrest_window_s: x.arrest_window_s,
        arrest_certificates: r.arrest_certificates,
        arrest_certified: r.certificate.is_some_and(|c| c.certified),
        relaxation_time_s: r.relaxation_time_s.unwrap_or(f64::NAN),
        window_from_m: window.from_m,
        window_to_m: window.to_m,
        run_distance_m: run_distance,
        mean_speed_m_s: if last_t > 0.0 { run_distance / last_t } else { 0.0 },
        dt_s: dt,
        dt_crit_s: r.dt_crit_s,
        damping_rate_per_s: sc.damping_rate_per_s,
        lambda_per_step: lambda_for(sc.damping_rate_per_s, dt),
        steps: r.steps,
        t_end_s: r.steps as f64 * dt,
        broken_bonds: r.broken_bonds,
        branch_broken: x.branch_broken,
        off_crack_broken: r.off_crack_broken,
        ledger: r.ledger,
        ledger_closure: r.ledger_closure,
        max_ledger_closure: r.max_ledger_closure,
        static_residual: preload.residual,
        static_iterations: preload.iterations,
        wall_s: r.wall_s,
        phase_s: phases,
        tip_t_s: x.tip_t_s,
        tip_x_m: x.tip_x_m,
        band_t_s: x.band_t_s,
        band_x_m: x.band_x_m,
        history,
        frames_error: r.frames_error,
        bursts: r.bursts,
        g_window_j_m2: crack.g_window_j_m2,
        g_running: crack.g_running,
        roughness: crack.roughness,
        breaks: r.breaks,
        final_state: r.final_state,
    }
}
