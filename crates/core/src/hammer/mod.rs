//! The drop-hammer three-point bend test (Zehnder & Rosakis 1990; paper 3.1–3.2): a notched
//! steel beam on two roller supports, struck at mid-span by a 195 kg hammer whose velocity
//! follows the reaction of the lattice. The crack is driven by moving boundaries.
//!
//! The notch is a slit one spacing wide at mid-span, between the two middle columns, from the
//! bottom edge to depth a0: every horizontal bond whose midpoint lies inside it is cut. Its tip
//! is the half-disc of radius d0/2 that closes the slit, so the last cut bond is the one whose
//! midpoint lies at y ≤ a0, and the first intact one sits on the rounded tip.
//!
//! The run is the specimen of [`specimen_of`] on the shared specimen pipeline (what
//! `studies/scenes/hammer-specimen.toml` writes out); this module keeps the test's parameters,
//! the checks that the specimen is the test's beam, and its result's shape.

mod history;
mod scene;

pub use crate::striker::{Axis, Hammer};
pub use history::{crack_history, CrackHistory};
pub use scene::{HammerResult, HammerScene};

use crate::error::CoreError;
use crate::lattice::square::square_grid;
use crate::pool::{Pool, Serial};
use crate::result::Status;
use crate::scene::TimeStep;
use crate::specimen::model::*;
use crate::specimen::run::{Measured, SpecimenResult};
use crate::specimen::SpecimenDef;

/// Radius of the unbreakable load-introduction zones around the hammer's contact and the
/// supports, in grid spacings (a choice of this scene: a rigid 10-particle punch and point
/// supports are singular in a brittle lattice: left breakable they are crushed past Ψ0 at the
/// punch corners and the supports long before the notch initiates, where the real tup and
/// rollers are rounded and the steel yields locally; it is reported).
pub const DEFAULT_LOAD_ZONE_SPACINGS: f64 = 5.0;
/// Ψ0 is the largest Ψ of the static run's bonds within this many spacings of the notch tip.
pub const TIP_SEARCH_SPACINGS: f64 = 3.0;
/// Static residual target of the calibration run (linear at this load: two Newton steps).
pub const HAMMER_STATIC_TOL: f64 = 1e-10;
/// Newton iterations allowed for it.
pub const HAMMER_STATIC_ITERATIONS: u32 = 20;

/// Run the hammer scene.
pub fn run_hammer(sc: &HammerScene) -> Result<HammerResult, CoreError> {
    run_hammer_in(sc, &Serial)
}

/// The beam's facts the specimen must reproduce: the built-in rules for the notch, the tup and
/// the rollers on its regular grid.
struct Beam {
    spacing_m: f64,
    mid_m: f64,
    a0_m: f64,
    top_m: f64,
    notch_walls: Vec<u32>,
    contact: Vec<u32>,
    supports: [u32; 2],
    force_n: f64,
}

impl Beam {
    fn of(sc: &HammerScene) -> Result<Self, CoreError> {
        let grid = square_grid(sc.nx, sc.length_m, sc.height_m, 0, true)?;
        let d0 = grid.spacing_m;
        let nx = sc.nx;
        let ny = grid.len() / nx;
        let a0 = sc.notch_depth_over_h * sc.height_m;
        let mid = 0.5 * grid.width_m;
        // The slit: every horizontal bond whose midpoint lies in it.
        let notch_walls: Vec<u32> = (0..grid.walls.len() as u32)
            .filter(|&k| {
                let w = grid.walls[k as usize];
                let (xi, yi, xj, yj) = (grid.x[w.i as usize], grid.y[w.i as usize], grid.x[w.j as usize], grid.y[w.j as usize]);
                (yi - yj).abs() < 1e-12 * d0 && (0.5 * (xi + xj) - mid).abs() < 0.25 * d0 && 0.5 * (yi + yj) <= a0
            })
            .collect();
        if notch_walls.is_empty() {
            return Err(CoreError::Invalid("the notch cuts no bond: nx must be even so mid-span lies between two columns".into()));
        }
        let c0 = nx / 2 - sc.contact_particles / 2;
        let contact = (c0..c0 + sc.contact_particles).map(|c| ((ny - 1) * nx + c) as u32).collect();
        // Static force at mid-span with K_I = F·L/(B·h^{3/2})·f = K_c.
        let m = sc.material;
        let force_n = m.kc_pa_sqrt_m * sc.thickness_m * sc.height_m.powf(1.5) / (sc.length_m * sc.k_factor);
        Ok(Beam { spacing_m: d0, mid_m: mid, a0_m: a0, top_m: grid.y[grid.len() - 1], notch_walls, contact, supports: [0, nx as u32 - 1], force_n })
    }
}

/// The test of `sc` as a specimen: the beam, the notch as a pre-crack from the bottom edge at
/// mid-span to a0, the tup (the top row's middle `contact_particles`) struck by a hammer of its
/// mass and speed, the two bottom corners on rollers (u_y held), Ψ0 from the static force that
/// gives K_c at the notch (the left roller also held along x there), the load-introduction
/// zones, the crack from the notch tip (its front history kept) and the hammer's series.
fn specimen_of(sc: &HammerScene, beam: &Beam) -> Result<SpecimenDef, CoreError> {
    let TimeStep::FractionOfCritical(dt_fraction) = sc.time_step else {
        return Err(CoreError::bad("dt_s", "the hammer runs at a fraction of dt_crit"));
    };
    let d0 = beam.spacing_m;
    let region = |name: &str, lo: Point, hi: Point| RegionDef { name: name.into(), edge: None, box_m: Some([lo, hi]), circle: None, polygon_m: None, band: None, near_hole: None, union: None, within: None };
    let c0 = (sc.nx / 2 - sc.contact_particles / 2) as f64;
    let q = 0.25 * d0;
    let regions = vec![
        region("contact", [(c0 - 0.5) * d0, beam.top_m - q], [(c0 + sc.contact_particles as f64 - 0.5) * d0, beam.top_m + q]),
        region("left", [-q, -q], [q, q]),
        region("right", [2.0 * beam.mid_m - q, -q], [2.0 * beam.mid_m + q, q]),
    ];
    let measurement = MeasurementDef::named;
    let roller = |name: &str| MeasurementDef { region: Some(name.into()), dof: Some(Dof::Uy), ..measurement(name, MeasureKind::Reaction) };
    let support = |name: &str, dofs: Vec<Dof>| SupportDef { region: name.into(), dofs };
    let zone = |name: &str| LoadZoneDef { region: name.into(), radius_m: sc.load_zone_spacings * d0 };
    let m = sc.material;
    Ok(SpecimenDef {
        scene: "specimen".into(),
        name: "hammer".into(),
        lattice: LatticeDef { kind: crate::LatticeKind::Square, nx: Some(sc.nx), spacing_m: None, wall_width_over_l: None, element: crate::lattice::Element::Paper, kappa: None, wall_segments: Some(1), angle_deg: 0.0, voronoi: None, file: None },
        material: MaterialDef { e_pa: m.e_pa, nu: m.nu, rho_kg_m3: m.rho_kg_m3, kc_pa_sqrt_m: m.kc_pa_sqrt_m, thickness_m: sc.thickness_m },
        domain: DomainDef { rectangle_m: Some([[0.0, 0.0], [sc.length_m, sc.height_m]]), polygon_m: None, holes: Vec::new(), notches: Vec::new(), debris_max_nodes: None },
        precracks: vec![PreCrackDef { name: "notch".into(), from_m: [beam.mid_m, 0.0], to_m: [beam.mid_m, beam.a0_m], snap_to_walls: false }],
        regions,
        supports: vec![support("left", vec![Dof::Uy]), support("right", vec![Dof::Uy])],
        loads: Vec::new(),
        initial_velocity: Vec::new(),
        strikers: vec![StrikerDef { region: "contact".into(), axis: AxisDef::Y, speed_m_per_s: sc.impact_velocity_m_s, mass_kg: Some(sc.hammer_mass_kg) }],
        materials: Vec::new(),
        fracture: FractureDef {
            strength_pa: None,
            psi0_from: Some(Psi0From::StaticLoad),
            psi0_j_m3: None,
            break_rule: crate::system::BreakRule::Energy,
            unbreakable: Vec::new(),
            load_zones: vec![zone("contact"), zone("left"), zone("right")],
            static_load: Some(StaticLoadDef { region: "contact".into(), dof: Dof::Uy, force_n: -beam.force_n, near_m: [beam.mid_m, beam.a0_m], within_m: TIP_SEARCH_SPACINGS * d0, hold: vec![support("left", vec![Dof::Ux])] }),
        },
        measurements: vec![
            MeasurementDef { precrack: Some("notch".into()), across_sign: Some(-1.0), front_from: Some(FrontFrom::Tip), front_history: true, ..measurement("crack", MeasureKind::Crack) },
            MeasurementDef { striker: Some(0), every_steps: Some(sc.sample_every), ..measurement("hammer", MeasureKind::Striker) },
            roller("left"),
            roller("right"),
        ],
        stop: StopDef { time_s: sc.max_time_s, crack_reaches: Some(CrackReachesDef { crack: "crack".into(), length_m: Some(sc.stop_at * (sc.height_m - beam.a0_m)), ligament_fraction: None }), arrested_after_s: None, arrested_after: None },
        numerics: NumericsDef {
            dt_fraction,
            damping_rate_per_s: sc.damping_rate_per_s,
            ledger_bound: sc.ledger_bound,
            alpha: sc.alpha.into(),
            mass_rule: crate::lattice::MassRule::Cell,
            preload: false,
            preload_start: crate::specimen::model::PreloadStart::Affine,
            stability_lattice: StabilityLattice::AsRun,
            log_breaks: true,
            break_instant: crate::system::BreakInstant::Step,
        },
        disorder: None,
    })
}

/// [`run_hammer`] with the step's tasks on `pool`: the same bits for any pool.
pub fn run_hammer_in(sc: &HammerScene, pool: &dyn Pool) -> Result<HammerResult, CoreError> {
    sc.validate()?;
    let beam = Beam::of(sc)?;
    let b = crate::specimen::build(&specimen_of(sc, &beam)?)?;
    let nodes = |name: &str| b.region(name).map(|r| r.nodes.clone()).unwrap_or_default();
    if b.precracks[0].walls != beam.notch_walls || nodes("contact") != beam.contact || [nodes("left"), nodes("right")] != [vec![beam.supports[0]], vec![beam.supports[1]]] {
        return Err(CoreError::Topology("the hammer's specimen does not cut the beam's notch or find its tup and rollers".into()));
    }
    let r = crate::specimen::run_specimen(&b, true, pool, &crate::stability::NoMemo)?;
    Ok(hammer_result(sc, &beam, r))
}

/// The hammer's result from its specimen's.
fn hammer_result(sc: &HammerScene, beam: &Beam, r: SpecimenResult) -> HammerResult {
    let crack = r.crack("crack").cloned().unwrap_or_default();
    let front = crack.front.clone().unwrap_or_default();
    let (mut hammer, mut supports) = (Default::default(), 0.0);
    for m in &r.measurements {
        match m {
            Measured::Striker { series, .. } => hammer = series.clone(),
            Measured::Reaction { series, .. } => supports += series.impulse_n_s,
            _ => {}
        }
    }
    let hammer: crate::specimen::run::StrikerSeries = hammer;
    let status = match r.status {
        // No front advance at all: the notch never opened.
        Status::Timeout | Status::Propagated if front.t_s.is_empty() => Status::NoInitiation,
        s => s,
    };
    HammerResult {
        status,
        diagnostic: r.diagnostic,
        spacing_m: r.spacing_m,
        a0_m: beam.a0_m,
        c2_m_s: sc.material.c2_m_s(),
        static_force_n: beam.force_n,
        psi0: r.psi0,
        dt_s: r.dt_s,
        dt_crit_s: r.dt_crit_s,
        steps: r.steps,
        initiation_s: front.t_s.first().copied(),
        crack_len_m: hammer.t_s.iter().map(|&t| front.at(t, beam.a0_m)).collect(),
        tip_t_s: front.t_s,
        tip_len_m: front.along_m,
        t_s: hammer.t_s,
        hammer_v_m_s: hammer.velocity_m_s,
        reaction_n: hammer.force_n,
        hammer_momentum_change_n_s: hammer.momentum_change_n_s.unwrap_or(0.0),
        reaction_impulse_n_s: hammer.impulse_n_s,
        lattice_momentum_n_s: r.momentum_n_s[1],
        support_impulse_n_s: supports,
        broken_bonds: r.broken_bonds,
        off_crack_broken: r.off_crack_broken,
        crack_bonds: crack.path.bonds,
        crack_x_extent_m: crack.across_extent_m,
        ledger: r.ledger,
        max_ledger_closure: r.max_ledger_closure,
        wall_s: r.wall_s,
        support_particles: beam.supports.to_vec(),
        contact_particles: beam.contact.clone(),
        bursts: r.bursts.unwrap_or_default(),
        final_state: r.final_state.unwrap_or_default(),
    }
}
