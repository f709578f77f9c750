//! The checks that need the built specimen: every name refers to something that exists, no
//! degree of freedom is prescribed twice, every load's function is well formed, and the lattice
//! is one body held somewhere (a piece nothing holds, loads or strikes would fly off).

use super::build::Built;
use super::model::{ArrestRule, CriticalOpeningDef, DeltaOpeningDef, Dof, LoadDef, MeasureKind, Psi0From};
use crate::error::CoreError;
use std::collections::HashMap;

/// The displacement function of a load, checked.
#[derive(Clone, Debug, PartialEq)]
pub enum TimeFn {
    /// u(t) = u0.
    Constant(f64),
    /// u(t) = rate·min(t, hold).
    Ramp { rate: f64, hold_s: f64 },
    /// Piecewise linear through (t_k, u_k), held after the last.
    Table { t_s: Vec<f64>, u: Vec<f64> },
}

impl TimeFn {
    /// u(t).
    pub fn value(&self, t: f64) -> f64 {
        match self {
            TimeFn::Constant(u) => *u,
            TimeFn::Ramp { rate, hold_s } => rate * t.min(*hold_s),
            TimeFn::Table { t_s, u } => {
                let k = t_s.partition_point(|&tk| tk <= t);
                if k == 0 {
                    u[0]
                } else if k == t_s.len() {
                    u[k - 1]
                } else {
                    let f = (t - t_s[k - 1]) / (t_s[k] - t_s[k - 1]);
                    u[k - 1] + f * (u[k] - u[k - 1])
                }
            }
        }
    }

    /// du/dt at t (the right derivative).
    pub fn rate(&self, t: f64) -> f64 {
        match self {
            TimeFn::Constant(_) => 0.0,
            TimeFn::Ramp { rate, hold_s } => if t < *hold_s { *rate } else { 0.0 },
            TimeFn::Table { t_s, u } => {
                let k = t_s.partition_point(|&tk| tk <= t);
                if k == 0 || k == t_s.len() { 0.0 } else { (u[k] - u[k - 1]) / (t_s[k] - t_s[k - 1]) }
            }
        }
    }
}

/// The function load `k` describes; `opening` gives a `critical_opening`'s displacement.
pub fn time_fn(k: usize, l: &LoadDef, opening: impl Fn(&str, &CriticalOpeningDef) -> Result<f64, CoreError>) -> Result<TimeFn, CoreError> {
    let key = format!("loads[{k}]");
    let finite = |n: &str, v: f64| if v.is_finite() { Ok(v) } else { Err(CoreError::bad(&format!("{key}.{n}"), format!("{v} must be finite"))) };
    let others = l.value_m.is_some() || l.rate_m_per_s.is_some() || l.hold_after_s.is_some() || l.t_s.is_some() || l.u_m.is_some();
    if let Some(c) = &l.critical_opening {
        if others || l.delta_opening.is_some() {
            return Err(CoreError::bad(&key, ONE_OF));
        }
        return Ok(TimeFn::Constant(opening(&format!("{key}.critical_opening"), c)?));
    }
    if let Some(c) = &l.delta_opening {
        if others {
            return Err(CoreError::bad(&key, ONE_OF));
        }
        check_delta_opening(&format!("{key}.delta_opening"), c)?;
        // The run finds the opening from the lattice's own static state before it steps
        // (`SpecimenRun::calibrate_opening`); until then the load holds its edge in place.
        return Ok(TimeFn::Constant(0.0));
    }
    match (l.value_m, l.rate_m_per_s, &l.t_s, &l.u_m) {
        (Some(u), None, None, None) if l.hold_after_s.is_none() => Ok(TimeFn::Constant(finite("value_m", u)?)),
        (None, Some(r), None, None) => {
            let hold_s = match l.hold_after_s {
                Some(h) if h.is_finite() && h > 0.0 => h,
                Some(h) => return Err(CoreError::bad(&format!("{key}.hold_after_s"), format!("{h} must be a positive finite number"))),
                None => f64::INFINITY,
            };
            Ok(TimeFn::Ramp { rate: finite("rate_m_per_s", r)?, hold_s })
        }
        (None, None, Some(t), Some(u)) if l.hold_after_s.is_none() => {
            if t.len() != u.len() || t.len() < 2 {
                return Err(CoreError::bad(&format!("{key}.t_s"), format!("{} times and {} displacements: give at least two of each, as many of one as of the other", t.len(), u.len())));
            }
            if let Some(i) = (1..t.len()).find(|&i| !(t[i] > t[i - 1])) {
                return Err(CoreError::bad(&format!("{key}.t_s"), format!("is not increasing in time at entry {i} ({} after {})", t[i], t[i - 1])));
            }
            if t[0] != 0.0 || t.iter().chain(u).any(|v| !v.is_finite()) {
                return Err(CoreError::bad(&format!("{key}.t_s"), "must start at 0 and hold finite numbers"));
            }
            Ok(TimeFn::Table { t_s: t.clone(), u: u.clone() })
        }
        _ => Err(CoreError::bad(&key, ONE_OF)),
    }
}

/// What a load may give, one of.
const ONE_OF: &str = "give one of value_m; rate_m_per_s (and hold_after_s); t_s with u_m; critical_opening; or delta_opening";

/// A `delta_opening`'s own numbers: Δ and the factor finite, Δ > 0, Γ (when given) positive.
fn check_delta_opening(key: &str, c: &DeltaOpeningDef) -> Result<(), CoreError> {
    if !(c.delta.is_finite() && c.delta > 0.0) {
        return Err(CoreError::bad(&format!("{key}.delta"), format!("{} must be a positive finite number (Δ = √(G/Γ))", c.delta)));
    }
    if !(c.factor.is_finite() && c.factor != 0.0) {
        return Err(CoreError::bad(&format!("{key}.factor"), format!("{} must be a finite non-zero number", c.factor)));
    }
    if let Some(g) = c.gamma_j_m2.filter(|g| !(g.is_finite() && *g > 0.0)) {
        return Err(CoreError::bad(&format!("{key}.gamma_j_m2"), format!("{g} must be a positive finite number")));
    }
    Ok(())
}

/// Every name refers to something that exists, and no dof is prescribed twice.
pub fn check_references(b: &Built) -> Result<(), CoreError> {
    check_delta_loads(b)?;
    let d = &b.def;
    let region = |key: &str, name: &str| b.region(name).ok_or_else(|| CoreError::bad(key, format!("{name:?} is not a region")));
    // (particle, dof) → who prescribes it.
    let mut owner: HashMap<(u32, usize), String> = HashMap::new();
    let mut claim = |key: String, nodes: &[u32], dofs: &[Dof]| -> Result<(), CoreError> {
        for dof in dofs {
            let taken: Vec<&String> = nodes.iter().filter_map(|&p| owner.get(&(p, dof.index()))).collect();
            if let Some(other) = taken.first() {
                return Err(CoreError::bad(&key, format!("{other} already prescribes {} of {} of its particles", dof.name(), taken.len())));
            }
            for &p in nodes {
                owner.insert((p, dof.index()), key.clone());
            }
        }
        Ok(())
    };
    for (k, s) in d.supports.iter().enumerate() {
        let key = format!("supports[{k}]");
        if s.dofs.is_empty() {
            return Err(CoreError::bad(&format!("{key}.dofs"), "names no degree of freedom"));
        }
        claim(key.clone(), &region(&format!("{key}.region"), &s.region)?.nodes, &s.dofs)?;
    }
    for (k, l) in d.loads.iter().enumerate() {
        let key = format!("loads[{k}]");
        claim(key.clone(), &region(&format!("{key}.region"), &l.region)?.nodes, &[l.dof])?;
    }
    for (k, s) in d.strikers.iter().enumerate() {
        let key = format!("strikers[{k}]");
        if !(s.speed_m_per_s.is_finite()) {
            return Err(CoreError::bad(&format!("{key}.speed_m_per_s"), format!("{} must be finite", s.speed_m_per_s)));
        }
        if let Some(m) = s.mass_kg {
            if !(m.is_finite() && m > 0.0) {
                return Err(CoreError::bad(&format!("{key}.mass_kg"), format!("{m} must be a positive finite number (leave it out for a driven striker)")));
            }
        }
        claim(key.clone(), &region(&format!("{key}.region"), &s.region)?.nodes, &[Dof::Ux, Dof::Uy, Dof::Phi])?;
    }
    for (k, v) in d.initial_velocity.iter().enumerate() {
        let key = format!("initial_velocity[{k}]");
        region(&format!("{key}.region"), &v.region)?;
        if !v.v_m_per_s.iter().all(|x| x.is_finite()) {
            return Err(CoreError::bad(&format!("{key}.v_m_per_s"), "must be finite"));
        }
    }
    for name in &d.fracture.unbreakable {
        region("fracture.unbreakable", name)?;
    }
    for (k, z) in d.fracture.load_zones.iter().enumerate() {
        let key = format!("fracture.load_zones[{k}]");
        region(&format!("{key}.region"), &z.region)?;
        if !(z.radius_m.is_finite() && z.radius_m > 0.0) {
            return Err(CoreError::bad(&format!("{key}.radius_m"), format!("{} must be a positive finite number", z.radius_m)));
        }
    }
    check_stress_rule(&d.fracture)?;
    // What the run would refuse once it calibrates, refused when the file is checked.
    if b.grid.kind == crate::LatticeKind::File && d.fracture.break_rule != crate::system::BreakRule::Stress && d.fracture.psi0_from() == Psi0From::Strip {
        return Err(CoreError::bad("fracture.psi0_from", "a network read from a file has no regular strip to calibrate Ψ0 on: give psi0_from = \"value\" with psi0_j_m3, or psi0_from = \"preload\" or \"static-load\""));
    }
    match (d.fracture.psi0_from(), &d.fracture.static_load) {
        (Psi0From::StaticLoad, Some(l)) => {
            region("fracture.static_load.region", &l.region)?;
            if !(l.force_n.is_finite() && l.force_n != 0.0) {
                return Err(CoreError::bad("fracture.static_load.force_n", format!("{} must be a finite non-zero force", l.force_n)));
            }
            if !(l.within_m.is_finite() && l.within_m > 0.0) {
                return Err(CoreError::bad("fracture.static_load.within_m", format!("{} must be a positive finite number", l.within_m)));
            }
            if !l.near_m.iter().all(|v| v.is_finite()) {
                return Err(CoreError::bad("fracture.static_load.near_m", "must be a finite point"));
            }
            let lat = &b.lattice;
            if !(0..lat.bonds()).any(|k| {
                let (x, y) = lat.bond_midpoint(k);
                (x - l.near_m[0]).hypot(y - l.near_m[1]) <= l.within_m
            }) {
                return Err(CoreError::bad("fracture.static_load.within_m", format!("no beam has its midpoint within {:e} m of ({}, {})", l.within_m, l.near_m[0], l.near_m[1])));
            }
            for (k, h) in l.hold.iter().enumerate() {
                region(&format!("fracture.static_load.hold[{k}].region"), &h.region)?;
            }
        }
        (Psi0From::StaticLoad, None) => return Err(CoreError::bad("fracture.static_load", "psi0_from = \"static-load\" needs a [fracture.static_load] table")),
        (_, Some(_)) => return Err(CoreError::bad("fracture.static_load", "is used only with psi0_from = \"static-load\"")),
        _ => {}
    }
    match (d.fracture.psi0_from(), d.fracture.psi0_j_m3) {
        (Psi0From::Value, Some(v)) if v.is_finite() && v > 0.0 => {}
        (Psi0From::Value, v) => return Err(CoreError::bad("fracture.psi0_j_m3", format!("{v:?}: psi0_from = \"value\" needs a positive finite psi0_j_m3"))),
        (_, Some(_)) => return Err(CoreError::bad("fracture.psi0_j_m3", "is used only with psi0_from = \"value\"")),
        (Psi0From::Preload, None) if !d.numerics.preload => return Err(CoreError::bad("fracture.psi0_from", "\"preload\" calibrates on the static pre-load: set numerics.preload = true")),
        _ => {}
    }
    if d.numerics.preload_start == super::model::PreloadStart::Stretch {
        if !d.numerics.preload {
            return Err(CoreError::bad("numerics.preload_start", "\"stretch\" starts the static pre-load: set numerics.preload = true"));
        }
        if !b.lattice.crack_y_m.is_finite() {
            return Err(CoreError::bad("numerics.preload_start", "\"stretch\" stretches about the generated grid's middle row, and this lattice has none (a file network or a turned lattice): use \"affine\""));
        }
    }
    let mut names: Vec<&str> = Vec::new();
    for m in &d.measurements {
        let key = format!("measurements.{}", m.name);
        if m.name.is_empty() || names.contains(&m.name.as_str()) {
            return Err(CoreError::bad(&key, "each measurement needs a name of its own"));
        }
        names.push(&m.name);
        match m.kind {
            MeasureKind::Crack => {
                if b.grid.cells() == 0 {
                    return Err(CoreError::bad(&key, "a crack is followed by the cells its broken beams open, and this network has none: its beams cross, so it has no planar cells"));
                }
                let start = super::run::crack_start(&b.def, m);
                match (m.precrack.as_deref(), start, m.direction) {
                    (Some(p), None, None) if m.from_m.is_none() && m.from_hole.is_none() => {
                        if !b.precracks.iter().any(|c| c.name == p) {
                            return Err(CoreError::bad(&format!("{key}.precrack"), format!("{p:?} is not a pre-crack")));
                        }
                    }
                    (None, Some(f), Some(d)) if f.iter().chain(&d).all(|v| v.is_finite()) && d[0].hypot(d[1]) > 0.0 => {
                        let g = &b.grid;
                        let reach = super::run::start_reach(&b.def, m, g.spacing_m);
                        if !(reach.is_finite() && reach > 0.0) {
                            return Err(CoreError::bad(&format!("{key}.start_radius_m"), format!("{reach} must be a positive finite number")));
                        }
                        if !(0..g.cells()).any(|c| g.cell(c).iter().any(|&p| (g.x[p as usize] - f[0]).hypot(g.y[p as usize] - f[1]) <= reach)) {
                            return Err(CoreError::bad(&format!("{key}.from_m"), format!("no lattice cell within {reach:.3e} m of ({}, {})", f[0], f[1])));
                        }
                    }
                    _ => return Err(CoreError::bad(&key, "a crack measurement names the pre-crack it starts from, or gives from_m or from_hole (a circular hole) and a non-zero direction")),
                }
                for (name, band) in [("window", m.window), ("far_field", m.far_field)] {
                    if let Some([lo, hi]) = band {
                        if !(lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo < hi && hi <= 1.0) {
                            return Err(CoreError::bad(&format!("{key}.{name}"), format!("[{lo}, {hi}] must be fractions of the ligament with 0 <= from < to <= 1")));
                        }
                    }
                }
                if let Some(d) = m.join_distance_m {
                    if !(d.is_finite() && d > 0.0) {
                        return Err(CoreError::bad(&format!("{key}.join_distance_m"), format!("{d} must be a positive distance in metres")));
                    }
                }
                if let Some(r) = m.band_rows {
                    if !(r.is_finite() && r > 0.0) {
                        return Err(CoreError::bad(&format!("{key}.band_rows"), format!("{r} must be a positive number of row pitches")));
                    }
                }
                if m.far_field.is_some() && m.far_field_m.is_some() {
                    return Err(CoreError::bad(&format!("{key}.far_field_m"), "give the far field's band once: far_field (ligament fractions) or far_field_m (metres)"));
                }
                if let Some([lo, hi]) = m.far_field_m {
                    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                        return Err(CoreError::bad(&format!("{key}.far_field_m"), format!("[{lo}, {hi}] must be finite distances along the crack with from < to")));
                    }
                }
                if m.has_far_field() && !b.def.numerics.preload {
                    return Err(CoreError::bad(&format!("{key}.far_field"), "is measured at the static pre-load: set numerics.preload = true"));
                }
                if let Some(s) = m.across_sign {
                    if s != 1.0 && s != -1.0 {
                        return Err(CoreError::bad(&format!("{key}.across_sign"), format!("{s} must be 1 or -1")));
                    }
                }
            }
            MeasureKind::BeamStrain => {
                let r = m.region.as_deref().ok_or_else(|| CoreError::bad(&format!("{key}.region"), "a beam-strain measurement names its region"))?;
                region(&format!("{key}.region"), r)?;
                if let Some([x, y]) = m.direction {
                    if !(x.is_finite() && y.is_finite() && x.hypot(y) > 0.0) {
                        return Err(CoreError::bad(&format!("{key}.direction"), "must be a finite non-zero vector"));
                    }
                }
            }
            MeasureKind::Striker => {
                let k = m.striker.ok_or_else(|| CoreError::bad(&format!("{key}.striker"), "a striker measurement names its striker (0-based)"))?;
                if k >= d.strikers.len() {
                    return Err(CoreError::bad(&format!("{key}.striker"), format!("{k}: the file has {} strikers", d.strikers.len())));
                }
                if m.every_steps == Some(0) {
                    return Err(CoreError::bad(&format!("{key}.every_steps"), "must be at least 1"));
                }
            }
            MeasureKind::Reaction => {
                let r = m.region.as_deref().ok_or_else(|| CoreError::bad(&format!("{key}.region"), "a reaction measurement names its region"))?;
                region(&format!("{key}.region"), r)?;
                if m.dof.is_none() {
                    return Err(CoreError::bad(&format!("{key}.dof"), "a reaction measurement names its degree of freedom"));
                }
            }
        }
    }
    let stop = &d.stop;
    if stop.arrested_after_s.is_some() && stop.arrested_after.is_some() {
        return Err(CoreError::bad("stop.arrested_after", "give arrested_after_s or arrested_after, not both"));
    }
    if (stop.arrested_after_s.is_some() || stop.arrested_after.is_some()) && !d.measurements.iter().any(|m| m.kind == MeasureKind::Crack) {
        return Err(CoreError::bad("stop.arrested_after_s", "needs a crack measurement to watch"));
    }
    if stop.arrested_after == Some(ArrestRule::Certified) {
        // The forecast relaxes the lattice under a boundary held still, with damping.
        if let Some(l) = d.loads.iter().find(|l| l.rate_m_per_s.is_some() || l.t_s.is_some() || l.u_m.is_some()) {
            return Err(CoreError::bad("stop.arrested_after", format!("\"certified\" needs the boundary held still; the load on {:?} moves", l.region)));
        }
        if !d.strikers.is_empty() {
            return Err(CoreError::bad("stop.arrested_after", "\"certified\" needs the boundary held still; a striker moves it"));
        }
        if !(d.numerics.damping_rate_per_s > 0.0) {
            return Err(CoreError::bad("stop.arrested_after", "\"certified\" needs damping (numerics.damping_rate_per_s > 0): without it nothing settles"));
        }
    }
    if let Some(c) = &d.stop.crack_reaches {
        let is_crack = d.measurements.iter().any(|m| m.name == c.crack && m.kind == MeasureKind::Crack);
        if !is_crack {
            return Err(CoreError::bad("stop.crack_reaches.crack", format!("{:?} is not a crack measurement", c.crack)));
        }
        match (c.length_m, c.ligament_fraction) {
            (Some(l), None) if l.is_finite() && l > 0.0 => {}
            (Some(l), None) => return Err(CoreError::bad("stop.crack_reaches.length_m", format!("{l} must be a positive finite number"))),
            (None, Some(f)) if f.is_finite() && f > 0.0 && f <= 1.0 => {}
            (None, Some(f)) => return Err(CoreError::bad("stop.crack_reaches.ligament_fraction", format!("{f} must lie in (0, 1]"))),
            _ => return Err(CoreError::bad("stop.crack_reaches", "give length_m or ligament_fraction")),
        }
    }
    Ok(())
}

/// The lattice's bonds join every particle into pieces each held, loaded, struck or thrown by
/// something; otherwise an error naming the first free piece by a particle in it.
pub fn check_one_body(b: &Built) -> Result<(), CoreError> {
    let lat = &b.lattice;
    let n = lat.particles();
    let mut sets = petgraph::unionfind::UnionFind::<u32>::new(n);
    for k in 0..lat.bonds() {
        sets.union(lat.bi[k], lat.bj[k]);
    }
    // Each piece named by its lowest particle.
    let mut lowest = vec![u32::MAX; n];
    for p in 0..n as u32 {
        let r = sets.find_mut(p) as usize;
        lowest[r] = lowest[r].min(p);
    }
    let mut find = |p: u32| lowest[sets.find_mut(p) as usize];
    let d = &b.def;
    let anchored_regions = d.supports.iter().map(|s| &s.region).chain(d.loads.iter().map(|l| &l.region)).chain(d.strikers.iter().map(|s| &s.region)).chain(d.initial_velocity.iter().map(|v| &v.region));
    let mut anchored = vec![false; n];
    for r in anchored_regions {
        for &p in &b.region(r).map(|r| r.nodes.clone()).unwrap_or_default() {
            let root = find(p);
            anchored[root as usize] = true;
        }
    }
    let mut size: HashMap<u32, usize> = HashMap::new();
    for p in 0..n as u32 {
        *size.entry(find(p)).or_default() += 1;
    }
    let pieces = size.len();
    let mut roots: Vec<u32> = size.keys().copied().collect();
    roots.sort_unstable();
    if let Some(&r) = roots.iter().find(|&&r| !anchored[r as usize]) {
        let what = if pieces > 1 { format!("the specimen falls into {pieces} pieces; the one") } else { "the specimen".to_string() };
        return Err(CoreError::bad(
            "domain",
            format!("{what} of {} particles around ({:.4e}, {:.4e}) m has no support, load, striker or initial velocity", size[&r], lat.x[r as usize], lat.y[r as usize]),
        ));
    }
    Ok(())
}

/// The stress rule needs its strength and has no Ψ0; the energy rules have no strength.
fn check_stress_rule(f: &super::model::FractureDef) -> Result<(), CoreError> {
    use crate::system::BreakRule;
    match (f.break_rule, f.strength_pa) {
        (BreakRule::Stress, Some(s)) if s.is_finite() && s > 0.0 => {}
        (BreakRule::Stress, Some(s)) => return Err(CoreError::bad("fracture.strength_pa", format!("{s} must be a positive finite stress"))),
        (BreakRule::Stress, None) => return Err(CoreError::bad("fracture.strength_pa", "break_rule = \"stress\" needs the walls' tensile strength strength_pa")),
        (_, Some(_)) => return Err(CoreError::bad("fracture.strength_pa", "is used only with break_rule = \"stress\"")),
        (_, None) => {}
    }
    if f.break_rule == BreakRule::Stress {
        if f.psi0_from.is_some() {
            return Err(CoreError::bad("fracture.psi0_from", "break_rule = \"stress\" breaks walls at strength_pa, not at a Ψ0: leave psi0_from out"));
        }
        if f.psi0_j_m3.is_some() {
            return Err(CoreError::bad("fracture.psi0_j_m3", "break_rule = \"stress\" breaks walls at strength_pa, not at a Ψ0: leave psi0_j_m3 out"));
        }
    }
    Ok(())
}

/// A `delta_opening` can be set from the lattice before anything runs: its pre-crack exists and
/// has a crack measurement with a far-field band, its strength is a material constant, and no
/// other load sets its opening by the bulk-γf rule. Every built specimen passes here, so the
/// run's calibration relies on it.
fn check_delta_loads(b: &Built) -> Result<(), CoreError> {
    let d = &b.def;
    let delta = d.loads.iter().enumerate().filter_map(|(k, l)| l.delta_opening.as_ref().map(|c| (k, c)));
    for (k, c) in delta {
        let key = format!("loads[{k}].delta_opening");
        let Some(pc) = b.precracks.iter().find(|p| p.name == c.precrack) else {
            return Err(CoreError::bad(&format!("{key}.precrack"), format!("{:?} is not a pre-crack", c.precrack)));
        };
        // A steady crack needs its tip out of the open end's reach: at least the strip's height
        // of pre-crack (the stored energy G reaches a tip that far in).
        let length = pc.tip_along_m;
        if length < b.lattice.height_m {
            return Err(CoreError::bad(&format!("{key}.precrack"), format!("{:?} is {:.4} m long, shorter than the strip's height {:.4} m: a crack-speed strip's pre-crack must be at least that long", c.precrack, length, b.lattice.height_m)));
        }
        if !d.measurements.iter().any(|m| m.kind == MeasureKind::Crack && m.precrack.as_deref() == Some(c.precrack.as_str()) && m.has_far_field()) {
            return Err(CoreError::bad(&key, format!("needs a crack measurement of pre-crack {:?} with a far_field band", c.precrack)));
        }
        if d.fracture.break_rule != crate::system::BreakRule::Stress && d.fracture.psi0_from() == Psi0From::Preload {
            return Err(CoreError::bad(&key, "needs a strength that is a material constant: fracture.psi0_from = \"value\" or \"strip\", or break_rule = \"stress\" with strength_pa (\"preload\" reads Ψ0 off the very load Δ sets)"));
        }
        if let Some(k2) = d.loads.iter().position(|l| l.critical_opening.as_ref().is_some_and(|c| c.energy_from == crate::scene::EnergyFrom::Lattice)) {
            return Err(CoreError::bad(&format!("loads[{k2}]"), format!("loads[{k}] and loads[{k2}] set their opening by different rules: give delta_opening or critical_opening.energy_from = \"lattice\", not both")));
        }
    }
    Ok(())
}
