//! The strip's result: what the measurement found, the energies of the paper's plots, the
//! run's bookkeeping.

use super::{Scene, StripEnergy};
use crate::history::History;
use crate::integrator::lambda_for;
use crate::lattice::Lattice;
use crate::measure::StripMeasure;
use crate::pipeline::Run;
use crate::result::{RunResult, Status};
use crate::scene::{EnergyFrom, SpeedScale};
use crate::statics::StaticReport;

/// The regular lattice's own long-wave shear speed along the crack (x), rotations free, m/s:
/// a periodic cell of the strip's lattice (its spacing, walls, beams per wall, material and
/// mass rule), exact for any whole number of repeat units, so the smallest is used.
pub fn lattice_c2_m_s(sc: &Scene, lat: &Lattice) -> f64 {
    let t = sc.grid.walls.first().map_or(0.1 * lat.spacing_m, |w| w.width_m);
    regular_lattice_c2_m_s(lat.kind, lat.spacing_m, t / lat.spacing_m, sc.wall_segments, &sc.material, sc.thickness_m, sc.mass_rule)
}

/// The long-wave shear speed along the rows (x) of the regular lattice of `kind`, spacing (or
/// wall length) `spacing_m`, wall width over L, beams per wall, material, thickness and mass
/// rule, rotations free, m/s (NaN where its periodic cell cannot be built).
pub fn regular_lattice_c2_m_s(kind: crate::LatticeKind, spacing_m: f64, wall_width_over_l: f64, segments: u32, material: &crate::material::Material, thickness_m: f64, mass_rule: crate::lattice::MassRule) -> f64 {
    use crate::properties::{gradient_stiffness, homogenize::effective_density, honeycomb_cell, square_cell, Rotations, WaveSpeeds};
    let cell = match kind {
        crate::LatticeKind::Square => square_cell(2, 2, spacing_m),
        crate::LatticeKind::Honeycomb => honeycomb_cell(1, 2, spacing_m, wall_width_over_l),
        crate::LatticeKind::Triangular => crate::properties::cell::triangular_cell(2, 2, spacing_m),
        crate::LatticeKind::Voronoi | crate::LatticeKind::File => return f64::NAN,
    };
    let a = cell.and_then(|c| gradient_stiffness(&c, segments, material, thickness_m, Rotations::Free).map(|a| (c, a)));
    match a {
        Ok((c, a)) => WaveSpeeds::from_stiffness(&a, effective_density(&c, material, mass_rule)).c2_x_m_s,
        Err(_) => f64::NAN,
    }
}

/// Every break of the run into the history, with whether it joined the crack.
pub(super) fn record_breaks(h: &mut History, measure: &StripMeasure, lat: &Lattice) {
    for (b, &m) in measure.cluster.breaks.iter().zip(&measure.cluster.in_crack) {
        h.break_t_s.push(b.t_s);
        h.break_x_m.push(b.along_m);
        h.break_y_m.push(b.across_m + lat.crack_y_m);
        h.break_in_crack.push(m);
    }
}

#[allow(clippy::too_many_arguments)]
pub(super) fn strip_result(sc: &Scene, lat: &Lattice, measure: &StripMeasure, run: &Run<'_>, history: Option<History>, psi_far: f64, stat: &StaticReport, relaxation: f64, energy: &StripEnergy) -> RunResult {
    let m = sc.material;
    let e = m.e_pa;
    let outcome = &run.outcome;
    let h = 0.5 * lat.height_m;
    let a0 = lat.a0_m;
    let v_c = energy.v_c_m;
    let gamma_f = match sc.energy_from {
        EnergyFrom::Bulk => energy.gamma_f_bulk_j_m2,
        EnergyFrom::Lattice => energy.gamma_f_lattice_j_m2,
    };
    let gamma_0 = m.kc_pa_sqrt_m * m.kc_pa_sqrt_m / (2.0 * e);
    let c2_bulk = m.c2_m_s();
    let c2_lattice = lattice_c2_m_s(sc, lat);
    let c2 = match sc.normalise_by {
        SpeedScale::Bulk => c2_bulk,
        SpeedScale::Lattice => c2_lattice,
    };
    let psi0 = run.psi0;
    let dt = run.dt_s;
    let m_out = measure.finish(lat, outcome.unstable.is_some());
    let status = m_out.status;
    let fit = m_out.fit;
    // A crack can cross the window in jumps (damage ahead joining it): it propagated, but with
    // fewer than three front advances there is no velocity to fit, and the result says so.
    let diagnostic = match (&outcome.unstable, status, fit) {
        (Some(d), _, _) => Some(d.clone()),
        (None, Status::Propagated, None) => Some("the front crossed the velocity window in fewer than 3 advances: no velocity".into()),
        _ => None,
    };
    let v = if status == Status::Propagated { fit.map(|f| f.v_m_s) } else { None };
    let band_v = if status == Status::Propagated { m_out.band_fit.map(|f| f.v_m_s) } else { None };
    let cluster = &measure.cluster;
    let tracker = &measure.band;
    let run_distance = cluster.front_m - lat.tip0_x_m;
    let last_t = cluster.t_s.last().copied().unwrap_or(0.0);
    RunResult {
        status,
        diagnostic,
        lattice: lat.kind.name().to_string(),
        particles: lat.particles(),
        bonds: lat.bonds(),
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
        gamma_f_bulk_j_m2: energy.gamma_f_bulk_j_m2,
        gamma_f_lattice_j_m2: energy.gamma_f_lattice_j_m2,
        gamma_f_j_m2: gamma_f,
        gamma_0_j_m2: gamma_0,
        gamma_f_over_gamma_0: gamma_f / gamma_0,
        psi0,
        psi_far,
        psi0_over_psi_far: psi0 / psi_far,
        v_m_s: v,
        v_over_c2: v.map(|v| v / c2),
        v_over_c2_bulk: v.map(|v| v / c2_bulk),
        v_over_c2_lattice: v.map(|v| v / c2_lattice),
        fit_r2: if status == Status::Propagated { fit.map(|f| f.r2) } else { None },
        fit_points: fit.map(|f| f.points).unwrap_or(0),
        band_v_m_s: band_v,
        band_v_over_c2: band_v.map(|v| v / c2),
        branches: m_out.branches,
        max_branches: m_out.max_branches,
        branched: m_out.max_branches >= 2,
        crack_y_extent_m: cluster.across_extent_m(),
        crack_bonds: cluster.members,
        arrest_window_s: measure.watch.window_s(),
        relaxation_time_s: relaxation,
        window_from_m: measure.x_lo,
        window_to_m: measure.x_hi,
        run_distance_m: run_distance,
        mean_speed_m_s: if last_t > 0.0 { run_distance / last_t } else { 0.0 },
        dt_s: dt,
        dt_crit_s: run.dt_crit_s,
        damping_rate_per_s: sc.damping_rate_per_s,
        lambda_per_step: lambda_for(sc.damping_rate_per_s, dt),
        steps: outcome.steps,
        t_end_s: outcome.steps as f64 * dt,
        broken_bonds: run.broken_pairs.len() as u32,
        branch_broken: cluster.off_line(0.5 * lat.row_pitch_m),
        off_crack_broken: cluster.off_crack(),
        ledger: outcome.ledger,
        ledger_closure: outcome.closure,
        max_ledger_closure: outcome.max_closure,
        static_residual: stat.residual,
        static_iterations: stat.iterations,
        wall_s: run.wall_s,
        phase_s: run.phases,
        tip_t_s: cluster.t_s.clone(),
        tip_x_m: cluster.front_series_m.clone(),
        band_t_s: tracker.t_s.clone(),
        band_x_m: tracker.x_m.clone(),
        history,
        frames_error: run.frames_error.clone(),
        bursts: run.breaks.as_ref().map(|b| crate::breaks::bursts(b, crate::breaks::burst_pause_s(crate::measure::cell_pitch_m(lat), c2_bulk))),
        g_window_j_m2: measure.release.as_ref().and_then(|r| r.window_g_j_m2(sc.thickness_m)),
        g_running: measure.release.as_ref().map(|r| r.running(crate::release::RUNNING_WINDOW_CELLS * crate::measure::cell_pitch_m(lat), sc.thickness_m)),
        roughness: run.breaks.is_some().then(|| crate::roughness::roughness(cluster.crack_breaks().map(|b| (b.along_m, b.across_m)), lat.tip0_x_m, cluster.front_m, crate::measure::cell_pitch_m(lat))),
        breaks: run.breaks.clone(),
        final_state: run.final_state.clone(),
    }
}
