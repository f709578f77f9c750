//! `brittle speed-curves DIR…`: the crack-speed studies' curves on one plot and in one table,
//! read back from each study's written summary (a view of shipped results, no run).

use crate::Failure;
use std::path::Path;

/// Read every folder's curves and write `OUT/speed-curves.svg` and `speed-curves.{parquet,csv}`.
pub fn speed_curves(dirs: &[std::path::PathBuf], out: &Path) -> Result<u8, Failure> {
    let mut series = Vec::new();
    for d in dirs {
        series.extend(brittle_report::speed_curves::read_series(d).map_err(Failure::input)?);
    }
    std::fs::create_dir_all(out).map_err(|e| Failure { code: 1, message: format!("{}: {e}", out.display()) })?;
    let svg = brittle_report::speed_curves::speed_curves_svg(&series, "Crack speed against Δ = √(G/Γ_G): each lattice, regular and disordered").map_err(Failure::input)?;
    brittle_report::atomic::write_atomic(&out.join("speed-curves.svg"), svg.as_bytes()).map_err(|e| Failure { code: 1, message: e.to_string() })?;
    let mut df = brittle_report::speed_curves::speed_curves_frame(&series).map_err(|e| Failure { code: 1, message: e.to_string() })?;
    brittle_report::tables::write_frame(out, "speed-curves", &mut df).map_err(|e| Failure { code: 1, message: e.to_string() })?;
    println!("{} curves from {} studies → {}", series.len(), dirs.len(), out.join("speed-curves.svg").display());
    Ok(0)
}
