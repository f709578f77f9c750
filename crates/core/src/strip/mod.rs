//! The strip of Nilsson (1974), paper 3.1: static pre-load at v0 = v_c with the crack
//! present, Ψ0 read off the static state, then the dynamic phase with the edges held still
//! until the crack has crossed the measurement window or stopped.
//!
//! The strip has no experiment of its own: a strip scene is written as a specimen
//! ([`specimen`]) and run on the specimen's experiment, and its record ([`RunResult`], the
//! strip studies' journal line) is read off that run ([`result`]). What stays here are the
//! strip's named pieces other specimens switch on: the Nilsson opening v_c, the Ψ0 calibration
//! on a strip of a lattice (`psi0_from = "strip"`), the far field's γf and the lattice's own
//! opening (`energy_from = "lattice"`), the slowest mode's trial shapes of the arrest window.

use crate::bond::{bond_energy, bond_psi, bond_strains};
use crate::error::CoreError;
use crate::history::FrameSink;
use crate::lattice::{Grid, Lattice};
use crate::pipeline;
use crate::pool::{Pool, Serial};
use crate::result::RunResult;
use crate::scene::Scene;
use crate::stability::{NoMemo, StabilityMemo};
use crate::system::System;

mod calibration;
mod result;
pub mod specimen;
pub use calibration::*;
pub use result::{regular_lattice_c2_m_s, regular_lattice_speeds};

pub use crate::pipeline::LANCZOS_STEPS;

/// Static residual target, relative to the largest bond force.
pub const STATIC_TOL: f64 = 1e-10;
/// Newton iterations allowed for the static pre-load (it converges in 3–6).
pub const STATIC_MAX_ITERATIONS: u32 = 30;
/// Ψ0 = (1 − this) × the largest Ψ of the static state, so the critical bond breaks in step 0.
pub const PSI0_MARGIN: f64 = 1e-9;
/// Default simulated time limit in transits of the width at c2: long enough for a slow crack
/// (v ≈ 0.015·c2) to cross the measurement window.
pub const MAX_TIME_TRANSITS: f64 = 100.0;

/// Trial shapes for the strip's slowest mode between its clamped edges: u_x = sin(πη),
/// u_y = sin(πη) and φ = cos(πη), η = (y − y_min)/2h.
pub(crate) fn strip_trials(lat: &Lattice) -> Vec<Vec<f64>> {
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

/// Largest Ψ over the intact bonds, J/m³.
pub(crate) fn max_psi(s: &System, lat: &Lattice, e: f64, g: f64) -> f64 {
    s.intact()
        .map(|k| {
            let (i, j) = s.ends(k);
            let st = bond_strains(&s.frame(k), &s.dof(i), &s.dof(j));
            bond_psi(e, s.psi_shear_modulus(k, e, g), lat.bh[s.bid[k] as usize], &st)
        })
        .fold(0.0, f64::max)
}

/// The lattice of a scene's grid.
pub fn build_lattice(scene: &Scene, grid: &Grid) -> Result<Lattice, CoreError> {
    Lattice::from_grid_with(grid, scene.wall_segments, scene.thickness_m, scene.material.rho_kg_m3, scene.mass_rule, scene.alpha, scene.element)
}

/// Hold the clamped rows.
fn clamp(s: &mut System, lat: &Lattice) {
    for p in 0..s.particles() {
        if lat.top_edge[p] || lat.bottom_edge[p] {
            s.prescribe(p);
        }
    }
}

/// Δt_crit of a lattice with its clamped rows held, at the reference state, s.
pub fn critical_time_step(scene: &Scene, lat: &Lattice) -> f64 {
    let mut s = System::new(lat, &scene.material, scene.thickness_m);
    clamp(&mut s, lat);
    crate::stability::stability_limit(&s, LANCZOS_STEPS).dt_crit_s
}

/// Δt_crit of the strip scene's run: of its uncut strip with the clamped rows held (see
/// [`crate::stability`]), as the run computes it, s.
pub fn run_critical_time_step(scene: &Scene) -> Result<f64, CoreError> {
    let b = specimen::built(scene)?;
    Ok(pipeline::critical_time_step(&crate::specimen::run::SpecimenRun::new(&b, false)?))
}

/// The edge displacement at which the pre-crack is critical, v_c = h·K_c(1 − ν²)/(E√(πa0)), m.
pub fn critical_opening_m(scene: &Scene, lat: &Lattice) -> f64 {
    nilsson_opening_m(lat.height_m, lat.a0_m, &scene.material)
}

/// The edge displacement at which a crack of length `a0_m` is critical in a strip of height
/// `height_m` = 2h clamped along both edges: h·K_c(1 − ν²)/(E√(πa0)), m.
pub fn nilsson_opening_m(height_m: f64, a0_m: f64, m: &crate::Material) -> f64 {
    0.5 * height_m * m.kc_pa_sqrt_m * (1.0 - m.nu * m.nu) / (m.e_pa * (std::f64::consts::PI * a0_m).sqrt())
}

/// Ψ0 of a strip scene: (1 − [`PSI0_MARGIN`]) × the largest Ψ of its static state at v_c —
/// the threshold at which its pre-crack is critical — from the pre-load of the scene's
/// specimen, the one static path every run takes. Other experiments calibrate on a strip of
/// their own lattice with this.
pub fn calibrate_psi0(scene: &Scene) -> Result<f64, CoreError> {
    let b = specimen::built(scene)?;
    crate::specimen::run::SpecimenRun::new(&b, false)?.preload_psi0()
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
pub fn run_strip_in(scene: &Scene, sink: Option<&mut dyn FrameSink>, pool: &dyn Pool) -> Result<RunResult, CoreError> {
    run_strip_memo(scene, sink, pool, &NoMemo)
}

/// [`run_strip_in`] with Δt_crit remembered in `memo`: a study's crack lengths of one
/// realisation share their uncut lattice, so its stability limit is computed once.
pub fn run_strip_memo(scene: &Scene, sink: Option<&mut dyn FrameSink>, pool: &dyn Pool, memo: &dyn StabilityMemo) -> Result<RunResult, CoreError> {
    let clock = std::time::Instant::now();
    let b = specimen::built(scene)?;
    let mut inner = crate::specimen::run::SpecimenRun::new(&b, scene.keep_final_state)?;
    inner.keep_history = scene.keep_history;
    inner.always_relaxation = true;
    let exp = specimen::StripRun { inner, build_s: clock.elapsed().as_secs_f64(), static_s: 0.0 };
    let (r, extras, phases) = pipeline::run_memo(exp, sink, pool, memo)?;
    Ok(result::strip_result(scene, &b.lattice, r, extras, phases))
}

/// Relative error of the lattice's γf against its target at which `energy_from = "lattice"`
/// stops adjusting v_c.
pub const LATTICE_ENERGY_TOL: f64 = 1e-4;
/// Adjustments of v_c allowed (the first is exact in the linear range; two more cover strains
/// of several per cent).
pub const LATTICE_ENERGY_ITERATIONS: usize = 6;

/// The far-field band of the uncracked strip whose stored energy gives the lattice's γf: the
/// middle third of its width, away from both free ends.
pub const FAR_FIELD_BAND: (f64, f64) = (1.0 / 3.0, 2.0 / 3.0);

/// Half the strain energy of the intact bonds of `s` (of `lat`) whose reference midpoint's
/// coordinate `along` lies in `[lo, hi)`, per unit of that length and of `thickness_m`: the
/// energy a crack running through that band releases per unit of new surface, J/m².
pub(crate) fn band_gamma_j_m2(s: &System, lat: &Lattice, along: impl Fn((f64, f64)) -> f64, (lo, hi): (f64, f64), thickness_m: f64) -> f64 {
    let energy: f64 = s
        .intact()
        .filter(|&k| (lo..hi).contains(&along(lat.bond_midpoint(s.bid[k] as usize))))
        .map(|k| {
            let (i, j) = s.ends(k);
            bond_energy(&s.frame(k), &s.section(k), &s.dof(i), &s.dof(j))
        })
        .sum();
    0.5 * energy / ((hi - lo) * thickness_m)
}

/// `energy_from = "lattice"`: from the bulk opening `v_bulk_m`, where the lattice holds
/// `held_bulk_j_m2`, v ← v·√(target/held) until it holds `target_j_m2` to
/// [`LATTICE_ENERGY_TOL`]; `held_at(v)` solves the uncracked specimen at opening v and returns
/// the γf it holds. The opening and the γf held there; a refusal naming `key` when no opening
/// tried holds the target.
pub(crate) fn lattice_opening(v_bulk_m: f64, held_bulk_j_m2: f64, target_j_m2: f64, key: &str, mut held_at: impl FnMut(f64) -> Result<f64, CoreError>) -> Result<(f64, f64), CoreError> {
    let (mut v, mut held) = (v_bulk_m, held_bulk_j_m2);
    for _ in 0..LATTICE_ENERGY_ITERATIONS {
        if (held / target_j_m2 - 1.0).abs() <= LATTICE_ENERGY_TOL {
            break;
        }
        v *= (target_j_m2 / held).sqrt();
        held = held_at(v)?;
    }
    if (held / target_j_m2 - 1.0).abs() > LATTICE_ENERGY_TOL {
        return Err(CoreError::bad(key, format!("the lattice holds {held:.4e} J/m² at the largest load tried, not the {target_j_m2:.4e} J/m² asked for")));
    }
    Ok((v, held))
}

/// γf of the bulk formula at clamp displacement `v_m`: v²E/(2h(1 − ν²)), J/m².
pub fn bulk_gamma_f_j_m2(scene: &Scene, lat: &Lattice, v_m: f64) -> f64 {
    bulk_gamma_f_of(v_m, lat.height_m, &scene.material)
}

/// The bulk formula's γf of a strip `height_m` high (2h) of `m` opened by `v_m` at each edge,
/// v²E/(2h(1 − ν²)), J/m².
pub fn bulk_gamma_f_of(v_m: f64, height_m: f64, m: &crate::Material) -> f64 {
    v_m * v_m * m.e_pa / (height_m * (1.0 - m.nu * m.nu))
}
