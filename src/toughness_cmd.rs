//! `brittle toughness SPECIMEN`: the lattice's own fracture toughness by the boundary-layer
//! (K-field) test of `brittle_core::toughness`, on a disc of the file's lattice (kind, spacing,
//! wall width, element, material, break rule and threshold), at one radius or over 20, 40, 80
//! spacings (`--convergence`).

use crate::Failure;
use brittle_core::specimen::model::Psi0From;
use brittle_core::system::BreakRule;
use brittle_core::toughness::{disc, energy_release_j_m2, k_field, regular_moduli, KField, Moduli, Threshold};
use brittle_core::{Lattice, LatticeKind};
use std::path::Path;

/// The disc radius unless `--radius-cells` says, in spacings.
pub const DEFAULT_RADIUS_CELLS: f64 = 40.0;
/// A first break within this many spacings of the tip is at the tip.
pub const TIP_SPACINGS: f64 = 3.0;
/// The radii of `--convergence`, in spacings.
pub const CONVERGENCE_RADII: [f64; 3] = [20.0, 40.0, 80.0];

/// The command's arguments.
pub struct ToughnessArgs<'a> {
    pub files: &'a [std::path::PathBuf],
    pub json: bool,
    pub radius_cells: Option<f64>,
    pub convergence: bool,
    /// Wall widths over the spacing to sweep (each file's own when empty).
    pub widths: &'a [f64],
    /// Write toughness.{parquet,csv} and toughness.svg here.
    pub out: Option<&'a Path>,
    /// Follow the quasi-static growth for this many breaks (the R-curve).
    pub grow: usize,
    /// `--levels`: the test on perturbed lattices.
    pub levels: Option<LevelArgs<'a>>,
    /// `--realisations` or `--seed` given without `--levels`.
    pub level_keys_alone: bool,
}

/// Realisations a perturbed level unless `--realisations` says.
pub const DEFAULT_REALISATIONS: u32 = 10;
/// The level study's seed unless `--seed` says.
pub const DEFAULT_SEED: u64 = 2015;

/// The literature's density exponent d of K_IC = D·ρ^d·σ_f·√l for a topology with walls that
/// bend where they must (Fleck & Qiu 2007): 2 for the hexagonal honeycomb, 1 for the
/// triangular lattice. The paper's one-beam honeycomb carries no moment in a wall's S-shape.
pub fn literature_exponent(kind: LatticeKind) -> Option<f64> {
    match kind {
        LatticeKind::Honeycomb => Some(2.0),
        LatticeKind::Triangular => Some(1.0),
        _ => None,
    }
}

pub fn toughness(a: &ToughnessArgs) -> Result<u8, Failure> {
    // Each mode takes its own flags; one given to another mode is refused, not ignored.
    let sweeping = !a.widths.is_empty();
    if let Some((flag, mode)) = [
        (sweeping && a.levels.is_some(), "--widths", "--levels (a level study runs the file's own width)"),
        (sweeping && a.grow > 0, "--grow", "--widths (a width sweep measures initiation)"),
        (sweeping && a.convergence, "--convergence", "--widths (a width sweep runs one radius)"),
        (a.levels.is_some() && a.convergence, "--convergence", "--levels (a level study runs one radius)"),
        (a.level_keys_alone, "--realisations", "a test without --levels (it draws no realisations; --seed the same)"),
    ]
    .into_iter()
    .find_map(|(bad, flag, mode)| bad.then_some((flag, mode)))
    {
        return Err(Failure::input(format!("{flag}: does not go with {mode}")));
    }
    if a.files.len() > 1 && (a.widths.is_empty() || a.out.is_none()) && !a.json {
        // Several files are a density study: one table and one figure for all of them.
        return Err(Failure::input("--widths: several files make one density study: give --widths and --out"));
    }
    if let Some(l) = &a.levels {
        return levels(a, l);
    }
    if let Some(&w) = a.widths.iter().find(|w| !(w.is_finite() && **w > 0.0)) {
        return Err(Failure::input(format!("--widths: {w} must be a positive wall width over the spacing")));
    }
    if a.widths.is_empty() {
        let mut code = 0;
        for f in a.files {
            code = code.max(one_file(a, f)?);
        }
        return Ok(code);
    }
    sweep(a)
}

/// Every file at every width of `--widths`: the table, the fits and the figure.
fn sweep(a: &ToughnessArgs) -> Result<u8, Failure> {
    let r = a.radius_cells.unwrap_or(DEFAULT_RADIUS_CELLS);
    let mut rows = Vec::new();
    let mut series = Vec::new();
    for f in a.files {
        let p = f.display().to_string();
        let text = std::fs::read_to_string(f).map_err(|e| Failure::input(format!("{p}: {e}")))?;
        let mut def = brittle_ensemble::specimen_file::parse(&text, &p).map_err(|e| Failure::input(e.to_string()))?;
        let name = f.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| p.clone());
        let mut pts = Vec::new();
        for &w in a.widths {
            def.lattice.wall_width_over_l = Some(w);
            let t = Test::of(&def, &p)?;
            let k = t.at(r).map_err(|e| Failure::input(format!("{p}: wall_width_over_l = {w}: {e}")))?;
            let row = t.row(&name, w, r, &k);
            // Only a first break at the tip measures the lattice's toughness: one by the ring
            // (a nearly incompressible lattice, ν* → 1, whose field the ring overstresses
            // walls next to it) is kept in the table and left out of the fit.
            let at_tip = row.first_break_x.hypot(row.first_break_y) <= TIP_SPACINGS;
            if let (Some(y), true) = (row.k_ic_over_sigma_f_sqrt_l, at_tip) {
                pts.push((row.relative_density, y));
            } else if !at_tip {
                println!("{name}: t/l = {w}: the first wall breaks at ({:.1}, {:.1}) l from the tip, by the ring: left out of the fit", row.first_break_x, row.first_break_y);
            }
            rows.push(row);
        }
        if pts.len() >= 2 {
            let fit = brittle_report::toughness::power_fit(&pts);
            println!("{name}: K_IC/(σ_f√l) = {:.4}·ρ^{:.4} over ρ = {:.4} … {:.4} ({} widths, R = {r} l)", fit.0, fit.1, pts[0].0, pts[pts.len() - 1].0, pts.len());
            series.push(brittle_report::toughness::ToughnessSeries { name, points: pts, fit, literature_d: literature_exponent(def.lattice.kind).filter(|_| def.lattice.element == brittle_core::lattice::Element::Frame) });
        }
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&rows).unwrap_or_default());
    }
    if let Some(out) = a.out {
        std::fs::create_dir_all(out).map_err(|e| Failure::input(format!("{}: {e}", out.display())))?;
        brittle_report::toughness::write_toughness(out, &rows).map_err(|e| Failure { code: 1, message: e.to_string() })?;
        let svg = brittle_report::toughness::toughness_svg(&series, "A lattice's own toughness against its density (K-field test, stress rule)").map_err(|e| Failure { code: 1, message: e })?;
        brittle_report::write_atomic(&out.join("toughness.svg"), svg.as_bytes()).map_err(|e| Failure { code: 1, message: e.to_string() })?;
        println!("→ {}/toughness.csv, toughness.parquet, toughness.svg", out.display());
    }
    Ok(0)
}

/// A file's K-field test: its lattice, moduli and threshold, checked.
struct Test<'d> {
    def: &'d brittle_core::specimen::SpecimenDef,
    material: brittle_core::Material,
    alpha: brittle_core::Alpha,
    l: f64,
    width: f64,
    moduli: Moduli,
    threshold: Threshold,
}

impl<'d> Test<'d> {
    fn of(d: &'d brittle_core::specimen::SpecimenDef, p: &str) -> Result<Test<'d>, Failure> {
        let (material, alpha) = brittle_core::specimen::build::checked_values(d).map_err(|e| Failure::input(brittle_ensemble::specimen_file::core_error(p, e).to_string()))?;
        let bad = |key: &str, why: &str| Failure::input(format!("{p}: {key}: {why}"));
        let threshold = match (d.fracture.break_rule, d.fracture.strength_pa, d.fracture.psi0_from(), d.fracture.psi0_j_m3) {
            (BreakRule::Stress, Some(s), _, _) => Threshold::Strength(s),
            (BreakRule::Energy | BreakRule::EnergyInTension, _, Psi0From::Value, Some(v)) => Threshold::Psi0(v),
            _ => return Err(bad("fracture", "the test needs the walls' threshold as a material constant: break_rule = \"stress\" with strength_pa, or psi0_from = \"value\" with psi0_j_m3")),
        };
        let l = d.lattice.spacing_m.ok_or_else(|| bad("lattice.spacing_m", "the K-field test builds its own disc: give the lattice's spacing_m (its nx counts cells across a domain the test does not use)"))?;
        let width = match d.lattice.kind {
            LatticeKind::Triangular => d.lattice.wall_width_over_l.unwrap_or(brittle_core::lattice::triangular::ROW_PITCH_OVER_L0) * l,
            _ => d.lattice.width_over_l() * l,
        };
        let moduli = regular_moduli(d.lattice.kind, l, width, d.lattice.element_spec(), &material, d.material.thickness_m).map_err(|e| Failure::input(format!("{p}: {e}")))?;
        Ok(Test { def: d, material, alpha, l, width, moduli, threshold })
    }

    fn grow(&self, r: f64, n: usize) -> Result<Vec<brittle_core::toughness::GrowthStep>, brittle_core::CoreError> {
        let (lat, dk) = disc_lattice(self.def, (&self.material, self.alpha), self.l, r)?;
        brittle_core::toughness::grow(&lat, &dk, &self.material, self.def.material.thickness_m, self.moduli, self.threshold, n)
    }

    fn griffith(&self, r: f64) -> Result<f64, brittle_core::CoreError> {
        let (_, dk) = disc_lattice(self.def, (&self.material, self.alpha), self.l, r)?;
        Ok(brittle_core::toughness::griffith_energy_j_m2(&dk, &self.material, self.def.material.thickness_m, self.threshold))
    }

    fn at(&self, r: f64) -> Result<KField, brittle_core::CoreError> {
        one(self.def, (&self.material, self.alpha), self.l, r, self.moduli, self.threshold)
    }

    fn row(&self, name: &str, w: f64, r: f64, k: &KField) -> brittle_report::toughness::ToughnessRow {
        let sigma_f = match self.threshold {
            Threshold::Strength(s) => Some(s),
            Threshold::Psi0(_) => None,
        };
        brittle_report::toughness::ToughnessRow {
            lattice: name.to_string(),
            kind: self.def.lattice.kind.name().to_string(),
            element: self.def.lattice.element.name().to_string(),
            t_over_l: w,
            relative_density: self.moduli.relative_density,
            e_star_pa: self.moduli.e_pa,
            nu_star: self.moduli.nu,
            radius_over_l: r,
            k_ic_pa_sqrt_m: k.k_ic_pa_sqrt_m,
            gamma_c_j_m2: energy_release_j_m2(self.moduli, k.k_ic_pa_sqrt_m),
            k_ic_over_sigma_f_sqrt_l: sigma_f.map(|s| k.k_ic_pa_sqrt_m / (s * self.l.sqrt())),
            first_break_x: k.first_break[0],
            first_break_y: k.first_break[1],
        }
    }
}


fn one_file(a: &ToughnessArgs, file: &Path) -> Result<u8, Failure> {
    let p = file.display().to_string();
    let text = std::fs::read_to_string(file).map_err(|e| Failure::input(format!("{p}: {e}")))?;
    let def = brittle_ensemble::specimen_file::parse(&text, &p).map_err(|e| Failure::input(e.to_string()))?;
    let t = Test::of(&def, &p)?;
    let radii: Vec<f64> = if a.convergence { CONVERGENCE_RADII.to_vec() } else { vec![a.radius_cells.unwrap_or(DEFAULT_RADIUS_CELLS)] };
    if let Some(&r) = radii.iter().find(|&&r| !(r.is_finite() && r >= brittle_core::toughness::MIN_RADIUS_SPACINGS)) {
        return Err(Failure::input(format!("--radius-cells: {r}: the disc must be at least {} spacings across its radius", brittle_core::toughness::MIN_RADIUS_SPACINGS)));
    }
    let name = file.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| p.clone());
    let w = t.width / t.l;
    let mut rows = Vec::new();
    for &r in &radii {
        let k = t.at(r).map_err(|e| Failure::input(format!("{p}: {e}")))?;
        rows.push((t.row(&name, w, r, &k), k.runner_up_ratio, k.particles));
    }
    let m = t.moduli;
    let gamma_g = t.griffith(radii[0]).map_err(|e| Failure::input(format!("{p}: {e}")))?;
    let growth = if a.grow > 0 { Some(t.grow(radii[0], a.grow).map_err(|e| Failure::input(format!("{p}: --grow: {e}")))?) } else { None };
    if a.json {
        let j = serde_json::json!({
            "file": p,
            "lattice": def.lattice.kind.name(),
            "element": def.lattice.element.name(),
            "spacing_m": t.l,
            "wall_width_m": t.width,
            "relative_density": m.relative_density,
            "e_star_pa": m.e_pa,
            "nu_star": m.nu,
            "rows": rows.iter().map(|(r, next, particles)| serde_json::json!({
                "radius_over_l": r.radius_over_l,
                "k_ic_pa_sqrt_m": r.k_ic_pa_sqrt_m,
                "gamma_c_j_m2": r.gamma_c_j_m2,
                "k_ic_over_sigma_f_sqrt_l": r.k_ic_over_sigma_f_sqrt_l,
                "first_break": [r.first_break_x, r.first_break_y],
                "runner_up_ratio": next,
                "particles": particles,
            })).collect::<Vec<_>>(),
            "growth": growth,
            "gamma_griffith_j_m2": gamma_g,
        });
        println!("{}", serde_json::to_string_pretty(&j).unwrap_or_default());
        return Ok(0);
    }
    println!(
        "{p}: {} lattice, {} walls {:.4} of the spacing wide, spacing {:.4e} m, relative density {:.4}; E* = {:.4e} Pa, ν* = {:.4} (periodic cell); the K-field on the outer {} spacings, rotations free",
        def.lattice.kind.name(),
        def.lattice.element.name(),
        w,
        t.l,
        m.relative_density,
        m.e_pa,
        m.nu,
        brittle_core::toughness::RING_SPACINGS
    );
    println!("{:>6} {:>12} {:>12} {:>12} {:>16} {:>10} {:>9}", "R/l", "K_IC Pa√m", "Γc J/m²", "K/(σf√l)", "first break (l)", "next/first", "particles");
    for (r, next, particles) in &rows {
        println!(
            "{:>6} {:>12.5e} {:>12.5e} {:>12} {:>16} {:>10.4} {:>9}",
            r.radius_over_l,
            r.k_ic_pa_sqrt_m,
            r.gamma_c_j_m2,
            r.k_ic_over_sigma_f_sqrt_l.map_or("—".to_string(), |v| format!("{v:.5}")),
            format!("({:.2}, {:.2})", r.first_break_x, r.first_break_y),
            next,
            particles
        );
    }
    let g_init = rows[0].0.gamma_c_j_m2;
    println!("Griffith energy Γ_G = {gamma_g:.5e} J/m² (the walls a straight crack breaks, at threshold, per unit area); Γ_init/Γ_G = {:.3} (lattice trapping)", g_init / gamma_g);
    if let Some(g) = &growth {
        println!("quasi-static growth at R = {} l (each wall broken at the least K that breaks one, solved again):", radii[0]);
        println!("{:>6} {:>12} {:>12} {:>16} {:>12}", "break", "K Pa√m", "K_R Pa√m", "wall (l)", "Γ_R J/m²");
        for (i, st) in g.iter().enumerate() {
            println!("{:>6} {:>12.5e} {:>12.5e} {:>16} {:>12.5e}", i + 1, st.k_pa_sqrt_m, st.k_r_pa_sqrt_m, format!("({:.2}, {:.2})", st.at[0], st.at[1]), energy_release_j_m2(m, st.k_r_pa_sqrt_m));
        }
        if let (Some(first), Some(last)) = (g.first(), g.last()) {
            println!("K_R rises from {:.5e} to {:.5e} Pa√m over {} breaks ({:.3}×)", first.k_r_pa_sqrt_m, last.k_r_pa_sqrt_m, g.len(), last.k_r_pa_sqrt_m / first.k_r_pa_sqrt_m);
        }
    }
    Ok(0)
}

/// The test at radius `r` spacings.
fn one(d: &brittle_core::specimen::SpecimenDef, (material, alpha): (&brittle_core::Material, brittle_core::Alpha), l: f64, r: f64, moduli: Moduli, threshold: Threshold) -> Result<KField, brittle_core::CoreError> {
    let (lat, dk) = disc_lattice(d, (material, alpha), l, r)?;
    k_field(&lat, &dk, material, d.material.thickness_m, moduli, threshold)
}

/// The disc of radius `r` spacings of the file's lattice, and its lattice.
fn disc_lattice(d: &brittle_core::specimen::SpecimenDef, (material, alpha): (&brittle_core::Material, brittle_core::Alpha), l: f64, r: f64) -> Result<(Lattice, brittle_core::toughness::Disc), brittle_core::CoreError> {
    let mut ld = d.lattice.clone();
    ld.nx = None;
    ld.spacing_m = Some(l);
    ld.angle_deg = 0.0;
    let half = (r + 3.0) * l;
    let grid = brittle_core::specimen::build::generate_over(&ld, [-half, -half, half, half])?;
    let dk = disc(&grid, r * l)?;
    let lat = Lattice::from_grid_with(&dk.grid, ld.segments(), d.material.thickness_m, material.rho_kg_m3, d.numerics.mass_rule, alpha, ld.element_spec())?;
    Ok((lat, dk))
}

/// `--levels`: the K-field test on perturbed lattices, `realisations` discs a level (node
/// jitter r̃Δ/l0 drawn from the study seed's stream of each (level, realisation), as every
/// study draws it), the ring's field of the level's mean moduli (`brittle properties`' periodic
/// cells of the same jitter, 8 repeat units, the same number of realisations).
pub struct LevelArgs<'a> {
    pub levels: &'a [f64],
    pub realisations: u32,
    pub seed: u64,
}

/// One level's initiation (and, with `--grow`, resistance) over its realisations.
#[derive(serde::Serialize)]
pub struct LevelRow {
    pub level: f64,
    pub realisations: usize,
    pub e_star_pa: f64,
    pub nu_star: f64,
    pub k_ic_mean_pa_sqrt_m: f64,
    pub k_ic_sd_pa_sqrt_m: f64,
    pub k_ic_weakest_pa_sqrt_m: f64,
    pub first_break_at_tip: usize,
    pub k_r_mean_pa_sqrt_m: Option<f64>,
    pub k_r_sd_pa_sqrt_m: Option<f64>,
    pub welch_p_vs_regular: Option<f64>,
    pub k_r_welch_p_vs_regular: Option<f64>,
}

/// The levels of one file.
pub fn levels(a: &ToughnessArgs, l: &LevelArgs) -> Result<u8, Failure> {
    let [file] = a.files else { return Err(Failure::input("--levels: give one specimen file")) };
    let p = file.display().to_string();
    let text = std::fs::read_to_string(file).map_err(|e| Failure::input(format!("{p}: {e}")))?;
    let def = brittle_ensemble::specimen_file::parse(&text, &p).map_err(|e| Failure::input(e.to_string()))?;
    let t = Test::of(&def, &p)?;
    if l.levels.iter().any(|v| !(v.is_finite() && *v >= 0.0)) || l.realisations == 0 {
        return Err(Failure::input("--levels: levels are node jitters r̃Δ/l0 ≥ 0, with at least one realisation"));
    }
    let r = a.radius_cells.unwrap_or(DEFAULT_RADIUS_CELLS);
    let d = &def;
    let mut ld = d.lattice.clone();
    ld.nx = None;
    ld.spacing_m = Some(t.l);
    let half = (r + 3.0) * t.l;
    let regular = brittle_core::specimen::build::generate_over(&ld, [-half, -half, half, half]).map_err(|e| Failure::input(format!("{p}: {e}")))?;
    let mut rows: Vec<LevelRow> = Vec::new();
    let mut regular_ks: Vec<f64> = Vec::new();
    let mut regular_krs: Vec<f64> = Vec::new();
    for &level in l.levels {
        let n = if level == 0.0 { 1 } else { l.realisations };
        let moduli = if level == 0.0 { t.moduli } else { level_moduli(&t, d, level, l, &p)? };
        let (mut ks, mut krs, mut at_tip) = (Vec::new(), Vec::new(), 0);
        for index in 0..n {
            let key = brittle_ensemble::perturb::RealisationKey { study_seed: l.seed, kind: d.lattice.kind, level, index };
            let grid = brittle_ensemble::perturb::perturb(&regular, level, &key).map_err(|e| Failure::input(format!("{p}: --levels: {e}")))?.grid;
            let dk = disc(&grid, r * t.l).map_err(|e| Failure::input(format!("{p}: {e}")))?;
            let lat = Lattice::from_grid_with(&dk.grid, ld.segments(), d.material.thickness_m, t.material.rho_kg_m3, d.numerics.mass_rule, t.alpha, ld.element_spec()).map_err(|e| Failure::input(format!("{p}: {e}")))?;
            let k = k_field(&lat, &dk, &t.material, d.material.thickness_m, moduli, t.threshold).map_err(|e| Failure::input(format!("{p}: level {level}, realisation {index}: {e}")))?;
            if k.first_break[0].hypot(k.first_break[1]) <= TIP_SPACINGS {
                at_tip += 1;
            }
            ks.push(k.k_ic_pa_sqrt_m);
            if a.grow > 0 {
                let g = brittle_core::toughness::grow(&lat, &dk, &t.material, d.material.thickness_m, moduli, t.threshold, a.grow).map_err(|e| Failure::input(format!("{p}: level {level}: --grow: {e}")))?;
                if let Some(last) = g.last() {
                    krs.push(last.k_r_pa_sqrt_m);
                }
            }
        }
        let mean = ks.iter().sum::<f64>() / ks.len() as f64;
        let sd = if ks.len() > 1 { (ks.iter().map(|k| (k - mean).powi(2)).sum::<f64>() / (ks.len() - 1) as f64).sqrt() } else { 0.0 };
        if level == 0.0 {
            regular_ks = ks.clone();
            regular_krs = krs.clone();
        }
        // The regular lattice is one exact value: a level's mean against it (Welch's test
        // against a known value, as the strip studies test a perturbed level against a regular grid).
        let welch = (level != 0.0 && regular_ks.len() == 1).then(|| brittle_ensemble::aggregate::welch_p_vs_exact(&ks, regular_ks[0])).flatten();
        let kr_welch = (level != 0.0 && regular_krs.len() == 1).then(|| brittle_ensemble::aggregate::welch_p_vs_exact(&krs, regular_krs[0])).flatten();
        let kr_mean = (!krs.is_empty()).then(|| krs.iter().sum::<f64>() / krs.len() as f64);
        let kr_sd = kr_mean.filter(|_| krs.len() > 1).map(|m| (krs.iter().map(|k| (k - m).powi(2)).sum::<f64>() / (krs.len() - 1) as f64).sqrt());
        rows.push(LevelRow {
            level,
            realisations: ks.len(),
            e_star_pa: moduli.e_pa,
            nu_star: moduli.nu,
            k_ic_mean_pa_sqrt_m: mean,
            k_ic_sd_pa_sqrt_m: sd,
            k_ic_weakest_pa_sqrt_m: ks.iter().copied().fold(f64::INFINITY, f64::min),
            first_break_at_tip: at_tip,
            k_r_mean_pa_sqrt_m: kr_mean,
            k_r_sd_pa_sqrt_m: kr_sd,
            welch_p_vs_regular: welch,
            k_r_welch_p_vs_regular: kr_welch,
        });
    }
    let j = serde_json::json!({ "file": p, "radius_over_l": r, "grow_breaks": a.grow, "seed": l.seed, "levels": rows });
    if let Some(out) = a.out {
        std::fs::create_dir_all(out).map_err(|e| Failure::input(format!("{}: {e}", out.display())))?;
        let name = format!("{}.json", file.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default());
        brittle_report::write_atomic(&out.join(&name), serde_json::to_string_pretty(&j).unwrap_or_default().as_bytes()).map_err(|e| Failure { code: 1, message: e.to_string() })?;
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&j).unwrap_or_default());
        return Ok(0);
    }
    println!("{p}: {} lattice, {} walls {:.4} of the spacing wide; K-field at R = {r} l, the ring's field of each level's mean moduli; seed {}", d.lattice.kind.name(), d.lattice.element.name(), t.width / t.l, l.seed);
    println!("{:>6} {:>4} {:>11} {:>7} {:>12} {:>11} {:>12} {:>8} {:>9} {:>12} {:>11} {:>9}", "level", "N", "E* Pa", "ν*", "K_IC mean", "sd", "weakest", "at tip", "Welch p", "K_R mean", "sd", "Welch p");
    for row in &rows {
        let opt = |v: Option<f64>, f: &dyn Fn(f64) -> String| v.map_or("—".to_string(), f);
        println!(
            "{:>6} {:>4} {:>11.4e} {:>7.4} {:>12.5e} {:>11.3e} {:>12.5e} {:>8} {:>9} {:>12} {:>11} {:>9}",
            row.level,
            row.realisations,
            row.e_star_pa,
            row.nu_star,
            row.k_ic_mean_pa_sqrt_m,
            row.k_ic_sd_pa_sqrt_m,
            row.k_ic_weakest_pa_sqrt_m,
            format!("{}/{}", row.first_break_at_tip, row.realisations),
            opt(row.welch_p_vs_regular, &|v| format!("{v:.3}")),
            opt(row.k_r_mean_pa_sqrt_m, &|v| format!("{v:.5e}")),
            opt(row.k_r_sd_pa_sqrt_m, &|v| format!("{v:.3e}")),
            opt(row.k_r_welch_p_vs_regular, &|v| format!("{v:.3}"))
        );
    }
    Ok(0)
}

/// The mean isotropic moduli of `level`'s perturbed periodic cells (8 repeat units).
fn level_moduli(t: &Test, d: &brittle_core::specimen::SpecimenDef, level: f64, l: &LevelArgs, p: &str) -> Result<Moduli, Failure> {
    let req = brittle_ensemble::properties::Request {
        kind: d.lattice.kind,
        spacing_m: t.l,
        wall_width_over_l: t.width / t.l,
        wall_segments: 1,
        element: d.lattice.element_spec(),
        beam_width_over_l: matches!(d.lattice.kind, LatticeKind::Triangular).then_some(t.width / t.l),
        material: t.material,
        thickness_m: d.material.thickness_m,
        mass_rule: d.numerics.mass_rule,
        levels: vec![level],
        realisations: l.realisations,
        seed: l.seed,
        cells: vec![8],
        voronoi: None,
    };
    let rows = brittle_ensemble::properties::measure(&req, p).map_err(|e| Failure::input(e.to_string()))?;
    let m = &rows.last().ok_or_else(|| Failure::input(format!("{p}: --levels: no periodic cell measured")))?.mean;
    // The perturbed cells are isotropic on average: E* and ν* the means of both directions.
    Ok(Moduli { e_pa: 0.5 * (m.e1_pa + m.e2_pa), nu: 0.5 * (m.nu12 + m.nu21), relative_density: m.relative_density })
}
