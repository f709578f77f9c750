//! The strip scene as a specimen: its grid (generated, perhaps perturbed, or a foam, the
//! pre-crack already cut) with the clamped edges pulled apart by ±v_c, the static pre-load
//! from the strip's stretch, Ψ0 from the pre-load's most strained beam, the crack measured along
//! the crack line with its window, band tip and far field, and the strip's relaxation arrest —
//! written as a [`SpecimenDef`] and run on [`SpecimenRun`], the one experiment every specimen
//! runs on. What a strip's record reports beyond a specimen's result (the front's fit with its
//! r², the band tip's advances, the breaks off the line) is read off the same run.
//!
//! The built-in generators stay the strip's: the grid, its perturbations and a foam's pre-crack
//! (the first n walls across the line, the debris of the cut taken away) are made by the caller
//! and handed over whole ([`crate::specimen::on_grid`]), so a study's realisations are the
//! grids they always were.

use super::{Scene, MAX_TIME_TRANSITS};
use crate::cluster::CrackFrame;
use crate::dynamics::{Control, StepInfo};
use crate::effects::Effect;
use crate::error::CoreError;
use crate::lattice::Lattice;
use crate::pipeline::{Experiment, Run, Setup};
use crate::scene::TimeStep;
use crate::specimen::model::*;
use crate::specimen::regions::Region;
use crate::specimen::run::{SpecimenRun, StripExtras};
use crate::specimen::{Built, BuiltPreCrack, SpecimenResult};
use crate::system::System;

/// The name of the strip specimen's pre-crack and of its crack measurement.
pub const CRACK: &str = "crack";

/// The far field's band of the strip: the middle third of its width (away from both free
/// ends), x from the lattice's leftmost particle, m — as the strip has always rounded it.
fn far_band_m(sc: &Scene) -> [f64; 2] {
    let g = &sc.grid;
    let x0 = g.x.iter().cloned().fold(f64::INFINITY, f64::min);
    [x0 + super::FAR_FIELD_BAND.0 * g.width_m, x0 + super::FAR_FIELD_BAND.1 * g.width_m]
}

/// The strip scene `sc` written as a specimen: its lattice, material, clamps, the critical
/// opening as ±loads, the pre-load, the crack measurement and the stop rules. The grid itself
/// is the scene's ([`built`]); the `lattice` table only names its kind, spacing and walls.
pub fn specimen_of(sc: &Scene) -> Result<SpecimenDef, CoreError> {
    let g = &sc.grid;
    let [x0, y0, x1, y1] = crate::specimen::build::grid_bounds(g);
    let edge = |name: &str, e: Edge| RegionDef { name: name.into(), edge: Some(e), box_m: None, circle: None, polygon_m: None, band: None, near_hole: None, union: None, within: None };
    let clamp = |name: &str| SupportDef { region: name.into(), dofs: vec![Dof::Ux, Dof::Phi] };
    let opening = |name: &str, factor: f64| LoadDef {
        region: name.into(),
        dof: Dof::Uy,
        value_m: None,
        rate_m_per_s: None,
        hold_after_s: None,
        t_s: None,
        u_m: None,
        critical_opening: Some(CriticalOpeningDef { precrack: CRACK.into(), factor, energy_from: sc.energy_from }),
        delta_opening: None,
    };
    let st = sc.stop;
    let crack = MeasurementDef {
        precrack: Some(CRACK.into()),
        window: Some([st.window_from, st.window_to]),
        far_field_m: Some(far_band_m(sc)),
        band_rows: Some(st.band_rows),
        join_distance_m: st.join_distance_m,
        arrest_before_growth: true,
        ..MeasurementDef::named(CRACK, MeasureKind::Crack)
    };
    let m = sc.material;
    let width_over_l = g.walls.first().map_or(0.1, |w| w.width_m / g.spacing_m);
    Ok(SpecimenDef {
        scene: "specimen".into(),
        name: format!("strip-{}", g.kind.name()),
        lattice: LatticeDef { kind: g.kind, nx: None, spacing_m: Some(g.spacing_m), wall_width_over_l: Some(width_over_l), element: sc.element.element, kappa: (sc.element.element == crate::lattice::Element::Frame).then_some(sc.element.kappa), wall_segments: Some(sc.wall_segments), angle_deg: 0.0, voronoi: None, file: None },
        material: MaterialDef { e_pa: m.e_pa, nu: m.nu, rho_kg_m3: m.rho_kg_m3, kc_pa_sqrt_m: m.kc_pa_sqrt_m, thickness_m: sc.thickness_m },
        domain: DomainDef { rectangle_m: Some([[x0, y0], [x1, y1]]), polygon_m: None, holes: Vec::new(), notches: Vec::new(), debris_max_nodes: None },
        precracks: vec![PreCrackDef { name: CRACK.into(), from_m: [x0, g.crack_y_m], to_m: [x0 + g.a0_m, g.crack_y_m], snap_to_walls: false }],
        regions: vec![edge("top", Edge::Top), edge("bottom", Edge::Bottom)],
        supports: vec![clamp("top"), clamp("bottom")],
        loads: vec![opening("top", 1.0), opening("bottom", -1.0)],
        initial_velocity: Vec::new(),
        strikers: Vec::new(),
        materials: Vec::new(),
        fracture: FractureDef { psi0_from: Some(Psi0From::Preload), break_rule: crate::system::BreakRule::Energy, ..FractureDef::default() },
        measurements: vec![crack],
        stop: StopDef {
            time_s: st.max_time_s.unwrap_or(MAX_TIME_TRANSITS * g.width_m / m.c2_m_s()),
            crack_reaches: Some(CrackReachesDef { crack: CRACK.into(), length_m: None, ligament_fraction: Some(st.stop_at) }),
            arrested_after_s: st.arrest_window_s,
            arrested_after: st.arrest_window_s.is_none().then_some(st.arrested_after.unwrap_or(crate::scene::strip_arrest(sc.damping_rate_per_s))),
        },
        numerics: NumericsDef {
            dt_fraction: match sc.time_step {
                TimeStep::FractionOfCritical(f) => f,
                // Δt in seconds is the run's own (`on_grid`'s time step); the fraction is unused.
                TimeStep::Seconds(_) | TimeStep::Unchecked(_) => 1.0,
            },
            damping_rate_per_s: sc.damping_rate_per_s,
            ledger_bound: sc.ledger_bound,
            alpha: sc.alpha.into(),
            mass_rule: sc.mass_rule,
            preload: true,
            preload_start: PreloadStart::Stretch,
            stability_lattice: StabilityLattice::Uncut,
            log_breaks: sc.log_breaks,
            break_instant: sc.break_instant,
        },
        disorder: None,
    })
}

/// The strip's specimen on the scene's own grid: the clamped rows are the grid's edge flags,
/// the pre-crack its cut walls, its front starting at the first intact wall across the line.
pub fn built(sc: &Scene) -> Result<Built, CoreError> {
    sc.validate()?;
    let g = &sc.grid;
    if g.cut_walls == 0 {
        return Err(CoreError::Invalid("the strip needs a pre-crack of at least one spacing or cell".into()));
    }
    let def = specimen_of(sc)?;
    let flagged = |name: &str, flags: &[bool]| Region { name: name.into(), nodes: (0..g.len() as u32).filter(|&p| flags[p as usize]).collect() };
    let regions = vec![flagged("top", &g.top_edge), flagged("bottom", &g.bottom_edge)];
    let pc = &def.precracks[0];
    let frame = CrackFrame::along_x(g.crack_y_m);
    let precrack = BuiltPreCrack {
        name: CRACK.into(),
        from_m: pc.from_m,
        to_m: pc.to_m,
        walls: (0..g.walls.len() as u32).filter(|&w| g.walls[w as usize].cut).collect(),
        frame,
        tip_along_m: g.tip0_x_m,
        front0_m: g.tip0_x_m,
        // The strip counts its pre-crack in the walls it cut before the debris went.
        length_m: g.a0_m,
    };
    crate::specimen::on_grid(&def, g.clone(), regions, vec![precrack], sc.time_step)
}

/// [`SpecimenRun`] with what the strip's record needs besides its result.
pub(super) struct StripRun<'b> {
    pub inner: SpecimenRun<'b>,
    pub build_s: f64,
    pub static_s: f64,
}

impl Experiment for StripRun<'_> {
    type Output = (SpecimenResult, StripExtras, crate::pipeline::PhaseSeconds);

    fn lattice(&self) -> &Lattice {
        self.inner.lattice()
    }

    fn setup(&self) -> Setup {
        self.inner.setup()
    }

    fn build_s(&self) -> f64 {
        self.build_s
    }

    fn stability_lattice(&self) -> &Lattice {
        self.inner.stability_lattice()
    }

    fn hold_for_stability(&self, s: &mut System) {
        self.inner.hold_for_stability(s)
    }

    /// The specimen's preparation (far field, pre-load, Ψ0, the relaxation time), timed as the
    /// run's static phase.
    fn prepare(&mut self, s: &mut System, dt_s: f64) -> Result<f64, CoreError> {
        let clock = std::time::Instant::now();
        let psi0 = self.inner.prepare(s, dt_s);
        self.static_s = clock.elapsed().as_secs_f64();
        psi0
    }

    fn max_time_s(&self) -> f64 {
        self.inner.max_time_s()
    }

    fn effects(&mut self) -> Vec<Box<dyn Effect>> {
        self.inner.effects()
    }

    fn record_break(&mut self, t_s: f64, b: usize) {
        self.inner.record_break(t_s, b)
    }

    fn control(&mut self, info: &StepInfo) -> Control {
        self.inner.control(info)
    }

    fn finish(self, mut run: Run<'_>) -> Self::Output {
        let extras = self.inner.strip_extras().unwrap_or_default();
        run.phases.static_s = self.static_s;
        let phases = run.phases;
        (self.inner.finish(run), extras, phases)
    }
}
