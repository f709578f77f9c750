//! Every file brittle writes follows the umask (a group sharing a workstation or a cluster reads
//! each other's results): a quick study's tables, plots, manifest, journal and log, a run's
//! pictures and frames, `report.html` and the Slurm scripts, under umask 022 and 027, have the
//! mode 0666 & !umask. Regression test for the atomic writes' temporary files, which are made
//! owner-only and kept that way when renamed into place.

mod common;

use common::tmp;
use std::os::unix::fs::PermissionsExt;
use std::path::Path;
use std::process::Command;

/// `brittle ARGS` run under `umask`.
fn under_umask(umask: &str, args: &[&str]) {
    let out = Command::new("sh")
        .arg("-c")
        .arg(format!("umask {umask}; exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_brittle"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(out.status.success(), "brittle {args:?}: {}", String::from_utf8_lossy(&out.stderr));
}

/// Every file under `dir` with its mode.
fn modes(dir: &Path) -> Vec<(String, u32)> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            out.extend(modes(&p));
        } else {
            out.push((p.display().to_string(), e.metadata().unwrap().permissions().mode() & 0o777));
        }
    }
    out
}

#[test]
fn every_output_follows_the_umask() {
    for (umask, want) in [("022", 0o644), ("027", 0o640)] {
        let d = tmp("outputs", umask);
        let (study, run, slurm) = (d.join("study"), d.join("run"), d.join("slurm"));
        under_umask(umask, &["study", "regular-honeycomb", "--quick", "--out", study.to_str().unwrap()]);
        under_umask(umask, &["report", study.to_str().unwrap()]);
        under_umask(umask, &["run", "studies/scenes/frame-honeycomb-pull.toml", "--out", run.to_str().unwrap(), "--frames", "2"]);
        under_umask(umask, &["slurm", "regular-honeycomb", "--quick", "--tasks", "2", "--out", slurm.to_str().unwrap()]);
        let files = modes(&d);
        for kind in ["runs.csv", "summary.parquet", "manifest.json", "journal.jsonl", "report.html", "run.json", "crack.svg", ".vtp", ".sbatch"] {
            assert!(files.iter().any(|(f, _)| f.ends_with(kind)), "umask {umask}: no {kind} written among {files:?}");
        }
        for (f, mode) in &files {
            assert_eq!(*mode, want, "umask {umask}: {f} is {mode:o}, not {want:o}");
        }
    }
}
