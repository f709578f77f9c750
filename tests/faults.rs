//! Faults set up for real: a disk that fills at the journal and at the tables, a file system
//! that turns read-only mid-study, a merge killed or raced, results edited by hand, shards from
//! elsewhere, a kill half-way through a Parquet file, and runs that go non-finite. Each asserts
//! one clear line, the exit status, and that nothing finished is lost: the same command then
//! ends with the tables of an undisturbed run.
//!
//! The disk and read-only cases mount a small tmpfs or a loop-mounted ext4 under the test's
//! folder, which needs root (CI runs as root); elsewhere they print why and return.

mod common;
use common::*;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// 6 runs: the regular grid at two crack lengths, two perturbed realisations at two.
const STUDY: &str = "description = \"faults\"\nseed = 27\nlevels = [0.0, 0.16]\nrealisations = 2\ncracks = [3, 5]\n[scene]\nlattice = \"honeycomb\"\nnx = 10\n";
const RUNS: usize = 6;
const TABLES: [&str; 6] = ["runs.csv", "runs.parquet", "summary.csv", "summary.parquet", "level-tests.csv", "level-tests.parquet"];

fn study(s: &Path, out: &Path, extra: &[&str]) -> Command {
    let mut c = brittle();
    c.arg("study").arg(s).arg("--out").arg(out).args(extra);
    c
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The one `error:` line of a failed command, checked to name `what` and `cause`.
fn error_line(o: &Output, code: i32, what: &str, cause: &str) -> String {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(code), "exit status: {err}");
    let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("error")).collect();
    assert_eq!(lines.len(), 1, "one error line: {err}");
    assert!(lines[0].contains(what) && lines[0].contains(cause), "names {what} and {cause}: {}", lines[0]);
    // Shown with --no-capture: the message each fault gets.
    println!("exit {code}: {}", lines[0]);
    lines[0].to_string()
}

/// Journal lines: every one a record except at most a cut-off last one.
fn journal_lines(out: &Path, name: &str) -> Vec<serde_json::Value> {
    let text = std::fs::read_to_string(out.join(name)).unwrap_or_default();
    let lines: Vec<&str> = text.lines().collect();
    let mut recs = Vec::new();
    for (k, l) in lines.iter().enumerate() {
        match serde_json::from_str::<serde_json::Value>(l) {
            Ok(v) => recs.push(v),
            Err(e) => assert!(k + 1 == lines.len() && !text.ends_with('\n'), "{name} line {} unreadable: {e}", k + 1),
        }
    }
    recs
}

/// The undisturbed study's tables, once per test.
fn reference(d: &Path, s: &Path) -> PathBuf {
    let r = d.join("reference");
    let o = study(s, &r, &[]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    r
}

/// A test's folder, its study file and the undisturbed study's tables.
fn setup(name: &str) -> (PathBuf, PathBuf, PathBuf) {
    let d = tmp("faults", name);
    let s = write(&d, "s.toml", STUDY);
    let r = reference(&d, &s);
    (d, s, r)
}

fn same_tables(a: &Path, b: &Path) {
    for t in ["runs.csv", "summary.csv", "level-tests.csv"] {
        assert_eq!(csv_without_wall(&a.join(t)), csv_without_wall(&b.join(t)), "{t}");
    }
}

fn is_root() -> bool {
    // SAFETY: geteuid has no preconditions.
    unsafe { libc::geteuid() == 0 }
}

fn sh(cmd: &str) -> bool {
    Command::new("sh").arg("-c").arg(cmd).stdout(Stdio::null()).stderr(Stdio::null()).status().is_ok_and(|s| s.success())
}

/// A file system mounted at a folder, unmounted on drop.
struct Mounted(PathBuf);

impl Drop for Mounted {
    fn drop(&mut self) {
        sh(&format!("umount -l '{}'", self.0.display()));
    }
}

/// A tmpfs of `bytes` at `dir`. These tests are ignored unless asked for (`just test` asks as
/// root), so a machine that cannot mount one fails them: a fault test never passes untested.
fn tmpfs(dir: &Path, bytes: u64) -> Mounted {
    assert!(is_root(), "mounting a tmpfs needs root: this test is ignored unless run as root");
    std::fs::create_dir_all(dir).unwrap();
    assert!(sh(&format!("mount -t tmpfs -o size={bytes} tmpfs '{}'", dir.display())), "mount -t tmpfs failed here");
    Mounted(dir.to_path_buf())
}

fn page_round(n: u64) -> u64 {
    n.div_ceil(4096) * 4096
}

#[test]
#[ignore = "needs root (mount -t tmpfs); just test runs it as root"]
fn root_a_disk_that_fills_at_the_journal_loses_no_finished_run() {
    let (d, s, r) = setup("full-journal");
    let journal = std::fs::metadata(r.join("journal.jsonl")).unwrap().len();
    let out = d.join("small");
    // The lock and the progress log take a page each; the journal gets half its size.
    let _m = tmpfs(&out, 2 * 4096 + page_round(journal / 2));
    let o = study(&s, &out, &["--threads", "1"]).output().unwrap();
    error_line(&o, 1, "journal.jsonl", "No space left on device");
    let kept = journal_lines(&out, "journal.jsonl");
    assert!(!kept.is_empty() && kept.len() < RUNS, "some runs in, not all: {}", kept.len());
    for t in TABLES {
        assert!(!out.join(t).exists(), "{t} written although the study did not finish");
    }
    // Space freed: the same command resumes, repairs a cut-off last line, and ends with the
    // undisturbed tables.
    assert!(sh(&format!("mount -o remount,size=64m '{}'", out.display())));
    let o = study(&s, &out, &[]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    same_tables(&out, &r);
}

#[test]
#[ignore = "needs root (mount -t tmpfs); just test runs it as root"]
fn root_a_disk_that_fills_at_the_tables_leaves_no_half_table() {
    let (d, s, r) = setup("full-tables");
    let journal = std::fs::metadata(r.join("journal.jsonl")).unwrap().len();
    let progress = std::fs::metadata(r.join("progress.log")).unwrap().len();
    let out = d.join("small");
    // Room for the lock, the progress log and the whole journal, and one page more: every run
    // lands, the tables do not.
    let _m = tmpfs(&out, 4096 + page_round(progress) + page_round(journal) + 4096);
    let o = study(&s, &out, &["--threads", "1"]).output().unwrap();
    error_line(&o, 1, out.to_str().unwrap(), "No space left on device");
    assert_eq!(journal_lines(&out, "journal.jsonl").len(), RUNS, "every run in the journal");
    for t in TABLES {
        assert!(!out.join(t).exists(), "{t} under its final name although it could not be written whole");
    }
    let temps: Vec<_> = std::fs::read_dir(&out).unwrap().flatten().filter(|e| e.file_name().to_string_lossy().ends_with(".tmp")).collect();
    assert!(temps.is_empty(), "temporary files left: {temps:?}");
    assert!(sh(&format!("mount -o remount,size=64m '{}'", out.display())));
    let o = study(&s, &out, &[]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains(&format!("{RUNS} from the journal")), "nothing rerun");
    same_tables(&out, &r);
}

#[test]
#[ignore = "needs root, mkfs.ext4 and a loop device with ext4's trigger_fs_error; just test runs it when they are here"]
fn loopfs_a_file_system_gone_read_only_mid_study_keeps_the_journal() {
    let (d, s, r) = setup("read-only");
    assert!(is_root(), "a loop-mounted ext4 needs root: this test is ignored unless asked for");
    let (img, out) = (d.join("disk.img"), d.join("ext4"));
    std::fs::create_dir_all(&out).unwrap();
    let mount = format!("mount -o loop,errors=remount-ro '{}' '{}'", img.display(), out.display());
    assert!(sh(&format!("truncate -s 16M '{}' && mkfs.ext4 -q '{}'", img.display(), img.display())) && sh(&mount), "no mkfs.ext4 or loop device here");
    let m = Mounted(out.clone());
    let dev = std::fs::read_to_string("/proc/mounts").unwrap().lines().find(|l| l.contains(out.to_str().unwrap())).and_then(|l| l.split_whitespace().next()).unwrap().trim_start_matches("/dev/").to_string();
    let trigger = format!("/sys/fs/ext4/{dev}/trigger_fs_error");
    assert!(Path::new(&trigger).exists(), "this kernel has no {trigger} to fail the file system with");
    // Two runs in, the study pauses; the file system is made to fail as a disk error would
    // (ext4 then turns read-only under the open journal), and the study goes on into it.
    // It pauses after its second run until the test has broken the file system (the release
    // file lies outside the failing one), not for a fixed time a loaded machine may overrun.
    let release = d.join("release");
    let child = study(&s, &out, &["--threads", "1"]).env("BRITTLE_TEST_PAUSE_AFTER_RUNS", "2").env("BRITTLE_TEST_PAUSE_UNTIL", &release).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    let t0 = std::time::Instant::now();
    while journal_lines(&out, "journal.jsonl").len() < 2 {
        assert!(t0.elapsed().as_secs() < 60, "the study did not get two runs in");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    // A line is readable once written and kept once synced: the pause comes after the second
    // run's sync, so the failure lands there, not between its write and its sync.
    std::fs::write(&trigger, "test: read-only mid-study\n").unwrap();
    std::fs::write(&release, "").unwrap();
    let o = child.wait_with_output().unwrap();
    error_line(&o, 1, out.to_str().unwrap(), "Read-only file system");
    // Writable again (checked and mounted afresh): the two runs are there, and the same
    // command ends with the undisturbed tables.
    drop(m);
    // e2fsck repairs what the aborted ext4 journal left; its exit status says it repaired.
    sh(&format!("e2fsck -fy '{}'", img.display()));
    assert!(sh(&mount), "remount");
    let _m = Mounted(out.clone());
    assert!(journal_lines(&out, "journal.jsonl").len() >= 2, "the runs synced before the failure are kept");
    let o = study(&s, &out, &[]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    same_tables(&out, &r);
}

/// The study run in two shards into `sh`, and the bytes of both shard journals.
fn sharded(d: &Path, s: &Path) -> (PathBuf, Vec<Vec<u8>>) {
    let sh = d.join("sharded");
    for k in 1..=2 {
        let o = study(s, &sh, &["--shard", &format!("{k}/2")]).output().unwrap();
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let journals = (1..=2).map(|k| std::fs::read(sh.join(format!("journal-shard-{k}-of-2.jsonl"))).unwrap()).collect();
    (sh, journals)
}

fn merge(dir: &Path) -> Command {
    let mut c = brittle();
    c.arg("merge").arg(dir);
    c
}

#[test]
fn a_merge_killed_half_way_merges_again_to_the_same_tables() {
    let (d, s, r) = setup("merge-kill");
    let (sh, journals) = sharded(&d, &s);
    // Killed at a known point (after the merged journal, before the tables), then for real
    // with SIGKILL while it holds the folder.
    let o = merge(&sh).env("BRITTLE_TEST_HALT_IN_MERGE", "before-tables").output().unwrap();
    assert_eq!(o.status.code(), Some(137));
    let mut child = merge(&sh).env("BRITTLE_TEST_PAUSE_IN_MERGE", "before-journal").spawn().unwrap();
    // Killed once it holds the folder (its lock file is there), not after a guessed delay that
    // a loaded machine may not have reached.
    let t0 = std::time::Instant::now();
    while !sh.join(".brittle.lock").exists() {
        assert!(t0.elapsed().as_secs() < 30, "the merge never took the folder");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    use std::os::unix::process::ExitStatusExt;
    assert_eq!(child.wait().unwrap().signal(), Some(9));
    let o = merge(&sh).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    same_tables(&sh, &r);
    for (k, j) in journals.iter().enumerate() {
        assert_eq!(&std::fs::read(sh.join(format!("journal-shard-{}-of-2.jsonl", k + 1))).unwrap(), j, "shard journal {} altered", k + 1);
    }
}

#[test]
fn a_second_merge_into_the_same_folder_is_refused_while_the_first_completes() {
    let (d, s, r) = setup("merge-race");
    let (sh, _) = sharded(&d, &s);
    let first = merge(&sh).env("BRITTLE_TEST_PAUSE_IN_MERGE", "before-journal").stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    let t0 = std::time::Instant::now();
    while !sh.join(".brittle.lock").exists() {
        assert!(t0.elapsed().as_secs() < 10, "the first merge never took the folder");
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    std::thread::sleep(std::time::Duration::from_millis(200));
    let second = merge(&sh).output().unwrap();
    error_line(&second, 2, "sharded", "another brittle");
    let o = first.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    same_tables(&sh, &r);
}

#[test]
fn tables_edited_or_deleted_by_hand_are_rebuilt_from_the_journal() {
    let (d, s, r) = setup("edited");
    let out = d.join("out");
    assert!(study(&s, &out, &[]).status().unwrap().success());
    std::fs::write(out.join("summary.csv"), "edited by hand\n").unwrap();
    std::fs::remove_file(out.join("level-tests.csv")).unwrap();
    std::fs::remove_file(out.join("runs.parquet")).unwrap();
    let o = study(&s, &out, &[]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains(&format!("{RUNS} from the journal")), "nothing rerun");
    same_tables(&out, &r);
    assert!(out.join("runs.parquet").exists());
    // A journal line edited into something that is not a run record: refused by line number.
    let text = std::fs::read_to_string(out.join("journal.jsonl")).unwrap();
    let edited: Vec<String> = text.lines().enumerate().map(|(k, l)| if k == 2 { l.replacen("\"status\":\"", "\"status\":\"exploded-", 1) } else { l.to_string() }).collect();
    std::fs::write(out.join("journal.jsonl"), edited.join("\n") + "\n").unwrap();
    error_line(&study(&s, &out, &[]).output().unwrap(), 2, "journal.jsonl", "line 3");
}

#[test]
fn shards_from_another_code_version_or_study_are_refused_by_name() {
    let d = tmp("faults", "foreign");
    let s = write(&d, "s.toml", STUDY);
    let (sh, _) = sharded(&d, &s);
    let manifest = sh.join("shard-2-of-2.json");
    let good = std::fs::read_to_string(&manifest).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&good).unwrap();
    v["code_version"] = serde_json::json!("0.0.1+0123456789abcdef");
    std::fs::write(&manifest, v.to_string()).unwrap();
    error_line(&merge(&sh).output().unwrap(), 2, "shard-2-of-2.json", "code version 0.0.1+0123456789abcdef");
    std::fs::write(&manifest, &good).unwrap();
    // Shard 2 of another study (another seed) in the folder.
    let other = write(&d, "other.toml", &STUDY.replace("seed = 27", "seed = 28"));
    let elsewhere = d.join("elsewhere");
    assert!(study(&other, &elsewhere, &["--shard", "2/2"]).status().unwrap().success());
    for f in ["shard-2-of-2.json", "journal-shard-2-of-2.jsonl"] {
        std::fs::copy(elsewhere.join(f), sh.join(f)).unwrap();
    }
    let line = error_line(&merge(&sh).output().unwrap(), 2, "shard-2-of-2.json", "other study settings");
    assert!(line.contains("other.toml") && line.contains("s.toml"), "names both study files: {line}");
    // Only the journal swapped (the manifests agree): refused, naming the journal.
    std::fs::write(&manifest, &good).unwrap();
    let line = error_line(&merge(&sh).output().unwrap(), 2, "journal-shard-2-of-2.jsonl", "line 1");
    assert!(line.contains("settings"), "says what differs: {line}");
}

#[test]
fn a_kill_while_writing_parquet_leaves_no_truncated_file_under_its_name() {
    let (d, s, r) = setup("parquet");
    let out = d.join("out");
    let o = study(&s, &out, &[]).env("BRITTLE_TEST_HALT_WRITING", "runs.parquet").output().unwrap();
    assert_eq!(o.status.code(), Some(137));
    assert!(!out.join("runs.parquet").exists(), "a half-written runs.parquet under its final name");
    let temps = || std::fs::read_dir(&out).unwrap().flatten().filter(|e| e.file_name().to_string_lossy().ends_with(".tmp")).count();
    assert_eq!(temps(), 1, "the killed writer's temporary file is there");
    let o = study(&s, &out, &[]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(temps(), 0, "the stale temporary file is cleared");
    same_tables(&out, &r);
    // Killed while replacing a complete file: the complete one stays, byte for byte.
    let before = std::fs::read(out.join("summary.parquet")).unwrap();
    std::fs::remove_file(out.join("summary.csv")).unwrap();
    let o = study(&s, &out, &[]).env("BRITTLE_TEST_HALT_WRITING", "summary.parquet").output().unwrap();
    assert_eq!(o.status.code(), Some(137));
    assert_eq!(std::fs::read(out.join("summary.parquet")).unwrap(), before);
    let pq = std::fs::read(out.join("runs.parquet")).unwrap();
    assert!(pq.starts_with(b"PAR1") && pq.ends_with(b"PAR1"), "runs.parquet whole");
}

#[test]
fn runs_that_go_non_finite_are_unstable_with_step_and_particle_and_the_study_goes_on() {
    let d = tmp("faults", "non-finite");
    for lattice in ["square", "honeycomb"] {
        // Δt some 10¹⁹⁰ times the stability limit, allowed for this test: the first step
        // overflows every moving particle's state.
        let text = STUDY.replace("lattice = \"honeycomb\"", &format!("lattice = \"{lattice}\"\ndt_s = 1e200\nunchecked_dt = true"));
        let text = if lattice == "square" { text.replace("cracks = [3, 5]", "cracks = [1, 2]") } else { text };
        let s = write(&d, &format!("{lattice}.toml"), &text);
        let out = d.join(lattice);
        let o = study(&s, &out, &[]).output().unwrap();
        assert_eq!(o.status.code(), Some(1), "{lattice}: {}", stderr(&o));
        assert!(String::from_utf8_lossy(&o.stdout).contains(&format!("{RUNS} runs (0 propagated, 0 arrested, 0 timeout, {RUNS} unstable, 0 failed")), "{lattice}: {}", String::from_utf8_lossy(&o.stdout));
        for rec in journal_lines(&out, "journal.jsonl") {
            let diag = rec["result"]["diagnostic"].as_str().unwrap_or_default();
            assert!(rec["status"] == "unstable" && diag.contains("non-finite state at step 0") && diag.contains("particle "), "{lattice}: {diag}");
        }
        let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
        let header: Vec<&str> = summary.lines().next().unwrap().split(',').collect();
        let col = header.iter().position(|h| *h == "unstable").expect("an unstable column");
        let counted: usize = summary.lines().skip(1).map(|l| l.split(',').nth(col).unwrap().parse::<usize>().unwrap()).sum();
        assert_eq!(counted, RUNS, "{lattice}: the summary counts every unstable run");
    }
}
