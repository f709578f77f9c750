//! Fingerprint of the solver's and the ensemble's source, so a journal written by other code is
//! never resumed from: `BRITTLE_SOURCE_HASH` is a hash of every `.rs` file under
//! `crates/core/src` and of the ensemble files that turn a study into scenes
//! (`scene_file.rs`, `perturb.rs`, `study.rs`, `kalthoff_file.rs`, `specimen_file.rs`), in sorted path order. Statistics and reports
//! are recomputed from the journal on every invocation, so their code is not part of it.

use std::path::{Path, PathBuf};

fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

fn main() {
    let here = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let core = here.join("../core/src");
    println!("cargo:rerun-if-changed={}", core.display());
    let mut all = Vec::new();
    files(&core, &mut all);
    for f in ["scene_file.rs", "perturb.rs", "study.rs", "kalthoff_file.rs", "specimen_file.rs"] {
        let p = here.join("src").join(f);
        println!("cargo:rerun-if-changed={}", p.display());
        all.push(p);
    }
    all.sort();
    // FNV-1a over (relative path, contents): stable across machines and checkouts.
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in &all {
        let rel = p.strip_prefix(&here).unwrap_or(p).to_string_lossy().replace('\\', "/");
        let text = std::fs::read(p).unwrap_or_default();
        for &b in rel.as_bytes().iter().chain(text.iter()) {
            h ^= b as u64;
            h = h.wrapping_mul(0x100_0000_01b3);
        }
    }
    println!("cargo:rustc-env=BRITTLE_SOURCE_HASH={h:016x}");
}
