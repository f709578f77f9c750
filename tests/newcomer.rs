//! What a newcomer meets, tried as one would (issue 28): the project stands alone (no file
//! points outside the repository), the Slurm test says it did not run, replay on a hammer
//! folder explains itself, a missing argument is named, a mistyped study or flag gets the
//! nearest one, and a finished study leaves no lock file behind.

mod common;
use common::*;
use std::path::Path;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn stderr_of(args: &[&str]) -> (Option<i32>, String) {
    let o = brittle().current_dir(root()).args(args).output().unwrap();
    (o.status.code(), String::from_utf8_lossy(&o.stderr).into_owned())
}

/// Every text file of the project below `dir` (not the build folder, not git's).
fn project_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        let name = e.file_name().to_string_lossy().into_owned();
        if name == "target" || name == ".git" || name == "results" {
            continue;
        }
        if p.is_dir() {
            project_files(&p, out);
        } else if ["md", "rs", "toml", "sh", ""].contains(&p.extension().map(|x| x.to_string_lossy().into_owned()).unwrap_or_default().as_str()) {
            out.push(p);
        }
    }
}

#[test]
fn issue_28_no_project_file_points_outside_the_repository() {
    // Cause: the README sent readers to a specification beside the repository, which a clone
    // does not have. The string is assembled so this file does not match itself.
    let outside = ["..", "shared"].join("/");
    let mut files = Vec::new();
    project_files(root(), &mut files);
    assert!(files.len() > 50, "only {} files found", files.len());
    let hits: Vec<String> = files
        .iter()
        .filter(|p| std::fs::read_to_string(p).map(|t| t.contains(&outside)).unwrap_or(false))
        .map(|p| p.strip_prefix(root()).unwrap().display().to_string())
        .collect();
    assert!(hits.is_empty(), "these files point outside the repository: {hits:?}");
    assert!(root().join("docs/src/model.md").is_file());
}

#[test]
fn issue_28_the_slurm_test_is_ignored_with_its_reason_not_passed() {
    let text = std::fs::read_to_string(root().join("tests/slurm.rs")).unwrap();
    assert!(text.contains("#[ignore = \"needs a running Slurm"), "the Slurm test must be ignored (counted as skipped) without a Slurm");
    let just = std::fs::read_to_string(root().join("Justfile")).unwrap();
    assert!(just.contains("--run-ignored all") && just.contains("SLURM_CONF"), "just test must run it when a Slurm is up");
}

#[test]
fn issue_28_replay_on_a_hammer_folder_says_what_to_do() {
    let (code, err) = stderr_of(&["replay", "results/hammer", "hammer"]);
    assert_eq!(code, Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("manifest.json: study.kind: a hammer study's manifest") && err.contains("brittle study studies/hammer.toml"), "{err}");
}

#[test]
fn issue_28_a_missing_argument_is_named() {
    for (args, want) in [
        (&["slurm", "perturbed-honeycomb"][..], "--tasks <TASKS>"),
        (&["run"][..], "<SCENE>"),
        (&["study"][..], "<NAME>"),
        (&["replay"][..], "<OUT>; <RUN_ID>"),
        (&["properties"][..], "<FILE>"),
    ] {
        let (code, err) = stderr_of(args);
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains("required arguments were not provided") && err.contains(want), "{args:?}: {err}");
    }
}

#[test]
fn issue_28_a_mistyped_study_or_flag_gets_the_nearest() {
    let (code, err) = stderr_of(&["study", "perturbed-honeycom"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("did you mean perturbed-honeycomb?"), "{err}");
    for (flag, want) in [("--quik", "'--quick'"), ("--threds", "'--threads'")] {
        let (code, err) = stderr_of(&["study", "perturbed-honeycomb", flag]);
        assert_eq!(code, Some(2), "{err}");
        assert!(err.contains("a similar argument exists") && err.contains(want), "{err}");
    }
    let (_, err) = stderr_of(&["stduy", "x"]);
    assert!(err.contains("a similar subcommand exists: 'study'"), "{err}");
    // Nothing near: no guess.
    let (_, err) = stderr_of(&["study", "zzzz"]);
    assert!(!err.contains("did you mean"), "{err}");
}

#[test]
fn issue_28_a_finished_study_leaves_no_lock_file() {
    let d = tmp("newcomer", "lock");
    let s = write(&d, "s.toml", "seed = 3\nlevels = [0.0]\nrealisations = 1\ncracks = [3]\n[scene]\nlattice = \"honeycomb\"\nnx = 8\n");
    let out = d.join("out");
    let o = brittle().arg("study").arg(&s).arg("--out").arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("summary.csv").is_file());
    assert!(!out.join(".brittle.lock").exists(), "the lock file stayed after the study finished");
}
