//! `brittle slurm --submit` on a real Slurm: a 4-task array of a quick study plus the merge job
//! chained after it, whose tables must equal a one-machine run of the same study (every column
//! but `wall_s`). Needs a running Slurm, so it is ignored by default and the runner counts it as
//! skipped: `scripts/local-slurm.sh up DIR` starts one and prints `SLURM_CONF=…`; with
//! `SLURM_CONF` exported, `just test` runs the ignored test too (`.ci/run` does so, and fails
//! when its Slurm does not start).

mod common;
use common::*;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

fn in_queue(id: &str) -> bool {
    let o = Command::new("squeue").args(["-h", "-j", id, "-o", "%i"]).output().unwrap();
    !String::from_utf8_lossy(&o.stdout).trim().is_empty()
}

/// Submit the array and merge jobs of `study` (`--quick`, `tasks` shards) into `cluster`, wait
/// for both and check each shard ran; the wall time since `started` is printed at the end.
fn submit_and_wait(study: &Path, tasks: usize, cluster: &Path) -> Vec<String> {
    assert!(std::env::var_os("SLURM_CONF").is_some(), "SLURM_CONF is unset: start a Slurm with scripts/local-slurm.sh up DIR and export the SLURM_CONF it prints");
    let started = Instant::now();
    let o = brittle().arg("slurm").arg(study).args(["--quick", "--tasks", &tasks.to_string(), "--submit", "--out"]).arg(cluster).output().unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success(), "{stdout}{}", String::from_utf8_lossy(&o.stderr));
    // "NAME: array job A (N tasks), merge job M after it → OUT"
    let ids: Vec<String> = stdout.split("job ").skip(1).map(|s| s.split_whitespace().next().unwrap().to_string()).collect();
    assert_eq!(ids.len(), 2, "{stdout}");
    while in_queue(&ids[0]) || in_queue(&ids[1]) {
        assert!(started.elapsed() < Duration::from_secs(300), "the jobs did not finish in 5 minutes");
        std::thread::sleep(Duration::from_millis(500));
    }
    for k in 1..=tasks {
        assert!(cluster.join(format!("journal-shard-{k}-of-{tasks}.jsonl")).is_file(), "shard {k} did not run");
    }
    assert!(cluster.join("manifest.json").is_file(), "the merge job did not run: {}", std::fs::read_to_string(cluster.join("slurm/merge.out")).unwrap_or_default());
    eprintln!("array {} + merge {} done in {:.1} s", ids[0], ids[1], started.elapsed().as_secs_f64());
    ids
}

/// The one-machine run of `study --quick` into `local`.
fn run_locally(study: &Path, local: &Path) {
    let o = brittle().arg("study").arg(study).args(["--quick", "--out"]).arg(local).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
#[ignore = "needs a running Slurm: scripts/local-slurm.sh up DIR, export the SLURM_CONF it prints, then just test"]
fn slurm_array_and_merge_match_a_local_run() {
    let study = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/perturbed-honeycomb.toml");
    let d = tmp("slurm", "array");
    let (cluster, local) = (d.join("cluster"), d.join("local"));
    submit_and_wait(&study, 4, &cluster);
    run_locally(&study, &local);
    for t in ["runs.csv", "summary.csv", "level-tests.csv"] {
        assert_eq!(csv_without_wall(&cluster.join(t)), csv_without_wall(&local.join(t)), "{t}");
    }
}

/// The same for a specimen study (the strip as a specimen file over two pre-crack lengths).
#[test]
#[ignore = "needs a running Slurm: scripts/local-slurm.sh up DIR, export the SLURM_CONF it prints, then just test"]
fn slurm_array_and_merge_of_a_specimen_study_match_a_local_run() {
    let study = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/strip-specimen.toml");
    let d = tmp("slurm", "specimen");
    let (cluster, local) = (d.join("cluster"), d.join("local"));
    submit_and_wait(&study, 2, &cluster);
    run_locally(&study, &local);
    for t in ["runs.csv", "summary.csv"] {
        assert_eq!(csv_without_wall(&cluster.join(t)), csv_without_wall(&local.join(t)), "{t}");
    }
}

/// An adaptive study on Slurm: one array per round, each merge job deciding the next round and
/// resubmitting the array with itself chained after it, until `adaptive.json` names no open
/// cell; the tables then equal a one-machine run's.
#[test]
#[ignore = "needs a running Slurm: scripts/local-slurm.sh up DIR, export the SLURM_CONF it prints, then just test"]
fn slurm_rounds_of_an_adaptive_study_match_a_local_run() {
    assert!(std::env::var_os("SLURM_CONF").is_some(), "SLURM_CONF is unset: start a Slurm with scripts/local-slurm.sh up DIR and export the SLURM_CONF it prints");
    let d = tmp("slurm", "adaptive");
    let study = write(&d, "rounds.toml", "seed = 7\nlevels = [0.0, 0.02, 0.04]\ncracks = [3, 5]\n[adaptive]\ntarget = \"difference\"\nreference_level = 0.04\nhalf_width = 0.03\nbatch = 4\nmin_realisations = 6\nmax_realisations = 40\n[scene]\nlattice = \"honeycomb\"\nnx = 16\n");
    let (cluster, local) = (d.join("cluster"), d.join("local"));
    let started = Instant::now();
    let o = brittle().arg("slurm").arg(&study).args(["--tasks", "2", "--submit", "--out"]).arg(&cluster).output().unwrap();
    assert!(o.status.success(), "{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    let queued = || {
        let o = Command::new("squeue").args(["-h", "-n", "brittle-rounds,brittle-rounds-merge", "-o", "%i"]).output().unwrap();
        !String::from_utf8_lossy(&o.stdout).trim().is_empty()
    };
    let closed = || std::fs::read_to_string(cluster.join("adaptive.json")).is_ok_and(|t| t.contains("\"open_cells\": 0"));
    while !(closed() && !queued()) {
        assert!(started.elapsed() < Duration::from_secs(300), "the rounds did not finish in 5 minutes: {}", std::fs::read_to_string(cluster.join("slurm/merge.out")).unwrap_or_default());
        std::thread::sleep(Duration::from_millis(500));
    }
    eprintln!("adaptive rounds on Slurm done in {:.1} s", started.elapsed().as_secs_f64());
    let o = brittle().arg("study").arg(&study).arg("--out").arg(&local).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for t in ["runs.csv", "summary.csv", "level-tests.csv"] {
        assert_eq!(csv_without_wall(&cluster.join(t)), csv_without_wall(&local.join(t)), "{t}");
    }
}

#[test]
#[ignore = "needs a running Slurm: scripts/local-slurm.sh up DIR, export the SLURM_CONF it prints, then just test"]
fn slurm_executor_of_the_service_follows_the_array_to_the_merged_tables() {
    use common::server::*;
    assert!(std::env::var_os("SLURM_CONF").is_some(), "SLURM_CONF is unset: start a Slurm with scripts/local-slurm.sh up DIR and export the SLURM_CONF it prints");
    let (root, token) = root("slurm", "serve", &[("small", SMALL)]);
    let s = start(&root, &["--executor", "slurm", "--token-file", root.join("tokens").to_str().unwrap()], &[]);
    let (c, body) = post_json(&s.base, "/api/jobs", Some(&token), serde_json::json!({ "study": "small", "tasks": 3 }));
    assert_eq!(c, 201, "{body}");
    let id = serde_json::from_str::<serde_json::Value>(&body).unwrap()["id"].as_i64().unwrap();
    let j = wait_job(&s.base, id, 300, |j| !matches!(state(j), "queued" | "running"));
    assert_eq!(state(&j), "done", "{j}");
    assert_eq!(j["progress"]["done"], 12, "{j}");
    for k in 1..=3 {
        assert!(root.join(format!("results/small/journal-shard-{k}-of-3.jsonl")).is_file(), "shard {k} did not run");
    }
    let local = root.join("local");
    let o = brittle().current_dir(&root).args(["study", "studies/small.toml", "--out"]).arg(&local).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for t in ["runs.csv", "summary.csv", "level-tests.csv"] {
        assert_eq!(csv_without_wall(&root.join("results/small").join(t)), csv_without_wall(&local.join(t)), "{t}");
    }
}

#[test]
#[ignore = "needs a running Slurm: scripts/local-slurm.sh up DIR, export the SLURM_CONF it prints, then just test"]
fn slurm_executor_follows_its_jobs_again_after_the_server_is_killed() {
    use common::server::*;
    assert!(std::env::var_os("SLURM_CONF").is_some(), "SLURM_CONF is unset: start a Slurm with scripts/local-slurm.sh up DIR and export the SLURM_CONF it prints");
    let (root, token) = root("slurm", "serve-restart", &[("small", SMALL)]);
    let tokens = root.join("tokens");
    // Each task pauses three seconds after its second run (the variable reaches the tasks through
    // sbatch), so the array is still running when the server dies.
    let s = start(&root, &["--executor", "slurm", "--token-file", tokens.to_str().unwrap()], &[("BRITTLE_TEST_PAUSE_AFTER_RUNS", "2")]);
    let (c, body) = post_json(&s.base, "/api/jobs", Some(&token), serde_json::json!({ "study": "small", "tasks": 2 }));
    assert_eq!(c, 201, "{body}");
    let id = serde_json::from_str::<serde_json::Value>(&body).unwrap()["id"].as_i64().unwrap();
    wait_job(&s.base, id, 120, |j| j["message"].as_str().is_some_and(|m| m.contains("array job")));
    let mut s = s;
    s.child.kill().unwrap();
    s.child.wait().unwrap();
    let s = start(&root, &["--executor", "slurm", "--token-file", tokens.to_str().unwrap()], &[]);
    let j = wait_job(&s.base, id, 300, |j| !matches!(state(j), "queued" | "running"));
    assert_eq!(state(&j), "done", "{j}");
    assert_eq!(j["progress"]["done"], 12, "{j}");
    // One array: the restarted server found the first server's jobs in squeue and followed them
    // rather than submitting another.
    assert!(j["message"].as_str().unwrap().ends_with("(its jobs followed again after a server restart)"), "{j}");
    let local = root.join("local");
    let o = brittle().current_dir(&root).args(["study", "studies/small.toml", "--out"]).arg(&local).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for t in ["runs.csv", "summary.csv", "level-tests.csv"] {
        assert_eq!(csv_without_wall(&root.join("results/small").join(t)), csv_without_wall(&local.join(t)), "{t}");
    }
}
