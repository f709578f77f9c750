//! The strip experiment of Nilsson (1974), paper 3.1: static pre-load at v0 = v_c with the
//! crack present, Ψ0 read off the static state, then the dynamic phase with the edges held
//! still until the crack has crossed the measurement window or stopped.

use crate::bond::{bond_strains, bond_psi};
use crate::dynamics::{simulate_in, StepConfig, StepInfo};
use crate::pool::{Pool, Serial};
use crate::history::{Frame, FrameSink, History};
use crate::effects::Effects;
use crate::error::CoreError;
use crate::integrator::lambda_for;
use crate::lattice::{Grid, Lattice};
use crate::result::{FinalState, RunResult, Status};
use crate::scene::{Scene, TimeStep};
use crate::measure::StripMeasure;
use crate::stability::{lowest_ritz_omega_sq, relaxation_time_s, stability_limit};
use crate::statics::solve_static;
use crate::system::System;

/// Static residual target, relative to the largest bond force.
pub const STATIC_TOL: f64 = 1e-10;
/// Ψ0 = (1 − this) × the largest Ψ of the static state, so the critical bond breaks in step 0.
pub const PSI0_MARGIN: f64 = 1e-9;
/// Lanczos steps for Δt_crit.
pub const LANCZOS_STEPS: usize = 300;
/// Default simulated time limit in transits of the width at c2: long enough for a slow crack
/// (v ≈ 0.015·c2) to cross the measurement window.
pub const MAX_TIME_TRANSITS: f64 = 100.0;

/// Trial shapes for the strip's slowest mode between its clamped edges: u_x = sin(πη),
/// u_y = sin(πη) and φ = cos(πη), η = (y − y_min)/2h.
fn strip_trials(lat: &Lattice) -> Vec<Vec<f64>> {
    let ymin = lat.y.iter().cloned().fold(f64::INFINITY, f64::min);
    let n = lat.particles();
    (0..3)
        .map(|c| {
            let mut v = vec![0.0; 3 * n];
            for p in 0..n {
                let a = std::f64::consts::PI * (lat.y[p] - ymin) / lat.height_m;
                v[3 * p + c] = if c == 2 { a.cos() } else { a.sin() };
            }
            v
        })
        .collect()
}

/// Clamp the top and bottom rows at ±v0 (u_x = 0, φ = 0) and start every other particle on the
/// uniform stretch, which is the exact answer without the crack.
fn load(s: &mut System, lat: &Lattice, v0_m: f64) {
    let h = 0.5 * lat.height_m;
    for p in 0..s.particles() {
        s.ux[p] = 0.0;
        s.phi[p] = 0.0;
        s.uy[p] = v0_m * (lat.y[p] - lat.crack_y_m) / h;
        if lat.clamped_top[p] {
            s.uy[p] = v0_m;
            s.prescribe(p);
        } else if lat.clamped_bottom[p] {
            s.uy[p] = -v0_m;
            s.prescribe(p);
        }
    }
    s.sync_half_angles();
}

/// Largest Ψ over the intact bonds, J/m³.
fn max_psi(s: &System, lat: &Lattice, e: f64, g: f64) -> f64 {
    s.intact()
        .map(|k| {
            let (i, j) = s.ends(k);
            let st = bond_strains(&s.frame(k), &s.dof(i), &s.dof(j));
            bond_psi(e, g, lat.bh[s.bid[k] as usize], &st)
        })
        .fold(0.0, f64::max)
}

/// The lattice of a scene's grid.
pub fn build_lattice(scene: &Scene, grid: &Grid) -> Result<Lattice, CoreError> {
    Lattice::from_grid(grid, scene.wall_segments, scene.thickness_m, scene.material.rho_kg_m3, scene.mass_rule, scene.alpha)
}

/// Δt_crit of a lattice with its clamped rows held, at the reference state, s.
pub fn critical_time_step(scene: &Scene, lat: &Lattice) -> f64 {
    let mut s = System::new(lat, &scene.material, scene.thickness_m);
    for p in 0..s.particles() {
        if lat.clamped_top[p] || lat.clamped_bottom[p] {
            s.prescribe(p);
        }
    }
    stability_limit(&s, LANCZOS_STEPS).dt_crit_s
}

/// Run the strip scene.
pub fn run_strip(scene: &Scene) -> Result<RunResult, CoreError> {
    run_strip_with(scene, None)
}

/// Run the strip scene, handing frames to `sink` at the times it asks for.
pub fn run_strip_with(scene: &Scene, sink: Option<&mut dyn FrameSink>) -> Result<RunResult, CoreError> {
    run_strip_in(scene, sink, &Serial)
}

/// [`run_strip_with`] with the step's tasks on `pool` (one large run on several threads): the
/// same result, bit for bit, for any pool.
pub fn run_strip_in(scene: &Scene, mut sink: Option<&mut dyn FrameSink>, pool: &dyn Pool) -> Result<RunResult, CoreError> {
    let started = std::time::Instant::now();
    scene.validate()?;
    let m = scene.material;
    let (e, g, nu) = (m.e_pa, m.g_pa(), m.nu);
    let lat = build_lattice(scene, &scene.grid)?;
    if scene.grid.cut_walls == 0 {
        return Err(CoreError::Invalid("the strip needs a pre-crack of at least one spacing or cell".into()));
    }
    let dt_crit = critical_time_step(scene, &lat);
    let dt = match scene.time_step {
        TimeStep::FractionOfCritical(f) => f * dt_crit,
        TimeStep::Seconds(s) => s,
    };
    if dt > dt_crit {
        return Err(CoreError::TimeStepTooLarge { dt_s: dt, dt_crit_s: dt_crit });
    }
    let h = 0.5 * lat.height_m;
    let a0 = lat.a0_m;
    let v_c = h * m.kc_pa_sqrt_m * (1.0 - nu * nu) / (e * (std::f64::consts::PI * a0).sqrt());
    let gamma_f = v_c * v_c * e / (2.0 * h * (1.0 - nu * nu));
    let gamma_0 = m.kc_pa_sqrt_m * m.kc_pa_sqrt_m / (2.0 * e);

    // Ψ_far: the same strip without the crack, at the same v0.
    let mut uncut = scene.grid.clone();
    uncut.walls.iter_mut().for_each(|w| w.cut = false);
    let lat_far = build_lattice(scene, &uncut)?;
    let mut far = System::new(&lat_far, &m, scene.thickness_m);
    load(&mut far, &lat_far, v_c);
    solve_static(&mut far, STATIC_TOL, 30)?;
    let psi_far = max_psi(&far, &lat_far, e, g);
    drop(far);

    let mut s = System::new(&lat, &m, scene.thickness_m);
    load(&mut s, &lat, v_c);
    let stat = solve_static(&mut s, STATIC_TOL, 30)?;
    let psi_max = max_psi(&s, &lat, e, g);
    let psi0 = (1.0 - PSI0_MARGIN) * psi_max;
    for k in 0..s.slots() {
        s.bphi_crit[k] = psi0 * s.barea[k] * s.bl[k];
    }

    let c2 = m.c2_m_s();
    let relaxation = relaxation_time_s(lowest_ritz_omega_sq(&s, &strip_trials(&lat)), scene.damping_rate_per_s);
    let mut measure = StripMeasure::new(scene, &lat, c2, relaxation);
    let max_time = scene.stop.max_time_s.unwrap_or(MAX_TIME_TRANSITS * lat.width_m / c2);
    let mut broken_pairs: Vec<[u32; 2]> = Vec::new();
    let mut history = scene.keep_history.then(History::new);
    let mut frames = FrameClock::default();
    let cfg = StepConfig {
        dt_s: dt,
        effects: Effects { fracture: true, damping_rate_per_s: scene.damping_rate_per_s },
        max_steps: (max_time / dt).ceil() as u64,
        ledger_bound: scene.ledger_bound,
        kernel: crate::kernel::Kernel::Dispatched,
    };
    let outcome = simulate_in(&mut s, &cfg, pool, &mut [], &mut |info| {
        for &b in info.broken {
            let (i, j) = (lat.bi[b as usize] as usize, lat.bj[b as usize] as usize);
            measure.record(info.t_s, b as usize);
            broken_pairs.push([i as u32, j as u32]);
        }
        if let Some(h) = history.as_mut() {
            h.sample(info.step, info.t_s, info.ledger);
        }
        if let Some(k) = sink.as_deref_mut() {
            frames.offer(k, info, psi0);
        }
        measure.control(info.t_s)
    });
    if let Some(h) = history.as_mut() {
        for (b, &m) in measure.cluster.breaks.iter().zip(&measure.cluster.in_crack) {
            h.break_t_s.push(b.t_s);
            h.break_x_m.push(b.along_m);
            h.break_y_m.push(b.across_m + lat.crack_y_m);
            h.break_in_crack.push(m);
        }
    }
    let m_out = measure.finish(outcome.unstable.is_some());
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
    let final_state = scene.keep_final_state.then(|| FinalState {
        x_m: lat.x.clone(),
        y_m: lat.y.clone(),
        ux_m: s.ux.clone(),
        uy_m: s.uy.clone(),
        spacing_m: lat.spacing_m,
        intact: s.intact().map(|k| [s.ends(k).0 as u32, s.ends(k).1 as u32]).collect(),
        broken: broken_pairs.clone(),
    });
    Ok(RunResult {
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
        gamma_f_j_m2: gamma_f,
        gamma_0_j_m2: gamma_0,
        gamma_f_over_gamma_0: gamma_f / gamma_0,
        psi0,
        psi_far,
        psi0_over_psi_far: psi0 / psi_far,
        v_m_s: v,
        v_over_c2: v.map(|v| v / c2),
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
        dt_crit_s: dt_crit,
        damping_rate_per_s: scene.damping_rate_per_s,
        lambda_per_step: lambda_for(scene.damping_rate_per_s, dt),
        steps: outcome.steps,
        t_end_s: outcome.steps as f64 * dt,
        broken_bonds: broken_pairs.len() as u32,
        branch_broken: cluster.off_line(0.5 * lat.row_pitch_m),
        off_crack_broken: cluster.off_crack(),
        ledger: outcome.ledger,
        ledger_closure: outcome.closure,
        max_ledger_closure: outcome.max_closure,
        static_residual: stat.residual,
        static_iterations: stat.iterations,
        wall_s: started.elapsed().as_secs_f64(),
        tip_t_s: cluster.t_s.clone(),
        tip_x_m: cluster.front_series_m.clone(),
        band_t_s: tracker.t_s.clone(),
        band_x_m: tracker.x_m.clone(),
        history,
        frames_error: frames.error,
        final_state,
    })
}

/// Hands frames to a sink at the times it wants, with the bonds broken since the last one.
#[derive(Default)]
struct FrameClock {
    next: usize,
    emitted: usize,
    broken_since: Vec<(u32, f64)>,
    error: Option<String>,
}

impl FrameClock {
    fn offer(&mut self, sink: &mut dyn FrameSink, info: &StepInfo, psi0: f64) {
        self.broken_since.extend(info.broken.iter().map(|&b| (b, info.t_s)));
        if self.error.is_some() {
            return;
        }
        let times = sink.times_s();
        if self.next >= times.len() || info.t_s < times[self.next] {
            return;
        }
        while self.next < times.len() && times[self.next] <= info.t_s {
            self.next += 1;
        }
        let f = Frame { index: self.emitted, t_s: info.t_s, system: info.system, psi0, broken_since: &self.broken_since };
        if let Err(e) = sink.frame(&f) {
            self.error = Some(e);
        }
        self.emitted += 1;
        self.broken_since.clear();
    }
}
