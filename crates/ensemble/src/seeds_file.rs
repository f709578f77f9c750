//! A foam's own seeds (`[lattice.voronoi] seeds = "file"`): a CSV file of `x_m`, `y_m` beside
//! the specimen file, read and checked here where the lines are known (too few seeds, a bad
//! number, a seed given twice), so the core gets positions only and checks them against the
//! domain.

use crate::network_file::{field, records};
use crate::EnsembleError;
use brittle_core::specimen::model::LatticeDef;
use std::collections::HashMap;
use std::path::Path;

/// Fewer seeds than this make no tessellation.
pub const MIN_SEEDS: usize = 3;

/// Read the seeds `[lattice.voronoi] seeds_file` names (relative to the specimen file `path`)
/// into `sites_m`; a table without one is left alone (the core refuses what is missing).
pub fn read_into(l: &mut LatticeDef, path: &str) -> Result<(), EnsembleError> {
    let Some(v) = l.voronoi.as_mut() else { return Ok(()) };
    if v.sites_m.is_some() {
        return Err(EnsembleError::bad(path, "lattice.voronoi.sites_m", "is filled from the seeds' file; a specimen file does not write it"));
    }
    let Some(file) = v.seeds_file.as_ref() else { return Ok(()) };
    let sp = Path::new(path).parent().unwrap_or(Path::new(".")).join(file).display().to_string();
    v.sites_m = Some(read(&sp)?);
    Ok(())
}

/// The seeds of the CSV file `path`, each finite and given once.
pub fn read(path: &str) -> Result<Vec<[f64; 2]>, EnsembleError> {
    let (cols, recs) = records(path, &["x_m", "y_m"], &[])?;
    let (xc, yc) = (cols[0].unwrap_or(0), cols[1].unwrap_or(1));
    let mut seen: HashMap<(u64, u64), String> = HashMap::with_capacity(recs.len());
    let mut out = Vec::with_capacity(recs.len());
    for (at, r) in recs {
        let (x, y): (f64, f64) = (field(path, &at, &r, xc, "x_m")?, field(path, &at, &r, yc, "y_m")?);
        if !(x.is_finite() && y.is_finite()) {
            return Err(EnsembleError::bad(path, &at, format!("the seed ({x}, {y}) is not finite")));
        }
        // Two seeds at one place have no wall between them (+0.0 and −0.0 are one place).
        if let Some(first) = seen.insert(((x + 0.0).to_bits(), (y + 0.0).to_bits()), at.clone()) {
            return Err(EnsembleError::bad(path, &at, format!("the seed ({x}, {y}) repeats {first}")));
        }
        out.push([x, y]);
    }
    if out.len() < MIN_SEEDS {
        return Err(EnsembleError::bad(path, "seeds", format!("{} seed(s): a Voronoi foam needs at least {MIN_SEEDS}", out.len())));
    }
    Ok(out)
}
