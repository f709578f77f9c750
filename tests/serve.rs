//! `brittle serve` over real HTTP on a loopback port: a study submitted by the API gives the
//! CLI's tables; a bad submission gets the CLI's line; who may change what; downloads stay
//! inside `results/`; and a server killed (`kill -9`) or stopped (SIGTERM) mid-study loses no
//! run and repeats none.

mod common;
use common::server::*;
use common::*;
use serde_json::json;
use std::time::Duration;

/// The tables of a study run by the service are those of the CLI run of the same file.
fn assert_same_tables(served: &std::path::Path, cli: &std::path::Path) {
    for t in ["summary.csv", "level-tests.csv"] {
        assert_eq!(std::fs::read(served.join(t)).unwrap(), std::fs::read(cli.join(t)).unwrap(), "{t}");
    }
    assert_eq!(csv_without_wall(&served.join("runs.csv")), csv_without_wall(&cli.join("runs.csv")));
}

fn cli_run(root: &std::path::Path, study: &str, out: &std::path::Path) {
    let o = brittle().current_dir(root).arg("study").arg(study).arg("--out").arg(out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn a_study_submitted_by_the_api_gives_the_cli_tables_and_its_runs_page_by_page() {
    let (root, token) = root("serve", "api", &[("small", SMALL)]);
    let s = start(&root, &["--token-file", root.join("tokens").to_str().unwrap()], &[]);
    let (code, body) = post_json(&s.base, "/api/jobs", Some(&token), json!({ "study": "small" }));
    assert_eq!(code, 201, "{body}");
    let id = serde_json::from_str::<serde_json::Value>(&body).unwrap()["id"].as_i64().unwrap();
    let j = wait_job(&s.base, id, 120, |j| !matches!(state(j), "queued" | "running"));
    assert_eq!(state(&j), "done", "{j}");
    assert_eq!(j["progress"]["done"], 12);
    assert_eq!(j["total"], 12);
    cli_run(&root, "studies/small.toml", &root.join("cli"));
    assert_same_tables(&root.join("results/small"), &root.join("cli"));
    // Paged and filtered from the index: 12 runs, 5 a page; the regular level's 3 by id.
    let (c, b) = get(&s.base, "/api/studies/small/runs?per_page=5&page=2");
    assert_eq!(c, 200, "{b}");
    let v: serde_json::Value = serde_json::from_str(&b).unwrap();
    assert_eq!((v["total"].as_i64(), v["runs"].as_array().unwrap().len()), (Some(12), 2));
    let (_, b) = get(&s.base, "/api/studies/small/runs?q=L0-");
    assert_eq!(serde_json::from_str::<serde_json::Value>(&b).unwrap()["total"], 3);
    // The download is the file; the pages render.
    let (c, b) = get(&s.base, "/files/small/summary.csv");
    assert_eq!((c, b), (200, std::fs::read_to_string(root.join("results/small/summary.csv")).unwrap()));
    for page in ["/", "/studies/small", "/studies/small/runs/L0-R0-C3", "/compare?a=small&b=small&la=0&lb=0.16", &format!("/jobs/{id}")] {
        let (c, b) = get(&s.base, page);
        assert_eq!(c, 200, "{page}: {b}");
    }
    // A replay on demand draws the run's pictures; a report is written into the folder.
    let (c, b) = post_json(&s.base, "/api/studies/small/runs/L0-R0-C3/replay", Some(&token), json!({}));
    assert_eq!(c, 200, "{b}");
    assert!(root.join("results/small/runs/L0-R0-C3/crack.svg").is_file());
    let (c, b) = post_json(&s.base, "/api/studies/small/report", Some(&token), json!({}));
    assert_eq!(c, 200, "{b}");
    let (c, b) = get(&s.base, "/files/small/report.html");
    assert!(c == 200 && b.contains("<svg"), "{c}");
    // Every request is in the log with its status.
    let log = std::fs::read_to_string(root.join(".brittle-serve/access.log")).unwrap();
    assert!(log.lines().any(|l| l.contains("POST /api/jobs 201")), "{log}");
}

#[test]
fn a_bad_submission_gets_the_cli_line_and_http_400() {
    let (root, token) = root("serve", "bad", &[("small", SMALL), ("broken", &SMALL.replace("realisations = 3", "realisations = -3"))]);
    let s = start(&root, &["--token-file", root.join("tokens").to_str().unwrap()], &[]);
    for name in ["smal", "broken"] {
        let (code, body) = post_json(&s.base, "/api/jobs", Some(&token), json!({ "study": name }));
        let o = brittle().current_dir(&root).args(["study", name]).output().unwrap();
        assert_eq!(o.status.code(), Some(2));
        let cli = String::from_utf8_lossy(&o.stderr).trim().trim_start_matches("error: ").to_string();
        assert_eq!((code, body.trim()), (400, cli.as_str()));
    }
    // An uploaded file is checked the same way, and nothing of it stays.
    let (code, body) = post_json(&s.base, "/api/jobs", Some(&token), json!({ "name": "mine", "text": "seed = 1\nlevels = [0.0]\nbogus = 3\n" }));
    assert_eq!(code, 400, "{body}");
    assert!(body.contains("bogus"), "{body}");
    assert_eq!(std::fs::read_dir(root.join(".brittle-serve/uploads")).unwrap().count(), 0);
    let (code, body) = post_json(&s.base, "/api/jobs", Some(&token), json!({ "study": "../../etc/passwd" }));
    assert_eq!(code, 400, "{body}");
}

#[test]
fn changes_need_a_token_and_downloads_stay_inside_results() {
    let (root, token) = root("serve", "security", &[("small", SMALL)]);
    cli_run(&root, "studies/small.toml", &root.join("results/small"));
    std::os::unix::fs::symlink("/etc/passwd", root.join("results/small/escape.csv")).unwrap();
    std::fs::write(root.join("secret.txt"), "not for the web").unwrap();
    let s = start(&root, &["--token-file", root.join("tokens").to_str().unwrap()], &[]);
    let submit = json!({ "study": "small" });
    assert_eq!(post_json(&s.base, "/api/jobs", None, submit.clone()).0, 401);
    assert_eq!(post_json(&s.base, "/api/jobs", Some("0123456789abcdef"), submit.clone()).0, 401);
    assert_eq!(post_json(&s.base, "/api/studies/small/report", None, json!({})).0, 401);
    for path in ["/files/small/..%2F..%2Fsecret.txt", "/files/small/escape.csv", "/files/..%2Fsecret.txt/x", "/files/small/%2Fetc%2Fpasswd"] {
        let (c, b) = get(&s.base, path);
        assert!(c == 400 || c == 404, "{path}: {c} {b}");
        assert!(!b.contains("root:") && !b.contains("not for the web"), "{path}: {b}");
    }
    // An upload over the limit is refused before it is read.
    let big = "#".repeat(300 * 1024);
    assert_eq!(post_json(&s.base, "/api/jobs", Some(&token), json!({ "name": "big", "text": big })).0, 413);
    // A page form: the login sets a strict cookie; a post from another site, or without the
    // form's CSRF value, is refused.
    let a = agent();
    let r = a.post(&format!("{}/login", s.base)).send_form([("token", token.as_str())]).unwrap();
    let cookie = r.headers().get("set-cookie").unwrap().to_str().unwrap().to_string();
    assert!(cookie.contains("HttpOnly") && cookie.contains("SameSite=Strict"), "{cookie}");
    let session = cookie.split(';').next().unwrap().to_string();
    let page = a.get(&format!("{}/", s.base)).header("cookie", &session).call().unwrap().body_mut().read_to_string().unwrap();
    let csrf = page.split("name=\"csrf\" value=\"").nth(1).unwrap().split('"').next().unwrap().to_string();
    let form = |origin: &str, csrf: &str| a.post(&format!("{}/submit", s.base)).header("cookie", &session).header("origin", origin).send_form([("csrf", csrf), ("study", "small")]).unwrap().status().as_u16();
    assert_eq!(form("http://evil.example", &csrf), 403);
    assert_eq!(form(&s.base, "forged"), 403);
    assert_eq!(form(&s.base, &csrf), 303);
    // Read-only without a token file; refused outright beyond loopback without one.
    drop(s);
    let ro = start(&root, &[], &[]);
    assert_eq!(post_json(&ro.base, "/api/jobs", Some(&token), submit).0, 403);
    assert_eq!(get(&ro.base, "/api/studies").0, 200);
    let o = brittle().args(["serve", "--root"]).arg(&root).args(["--listen", "0.0.0.0:0"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("needs --token-file"), "{}", String::from_utf8_lossy(&o.stderr));
    // One server per folder: a second is refused with the first's pid.
    let o = brittle().args(["serve", "--root"]).arg(&root).args(["--listen", "127.0.0.1:0"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains(&format!("another brittle serve (pid {}) serves this folder", ro.child.id())), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::write(root.join("junk-tokens"), "letmein\n").unwrap();
    let o = brittle().args(["serve", "--root"]).arg(&root).arg("--token-file").arg(root.join("junk-tokens")).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("line 1: not an argon2 hash"), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Whether process `pid` is gone (or a zombie nobody reaped yet: it runs no more).
fn gone(pid: i32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Err(_) => true,
        Ok(s) => s.split(") ").nth(1).is_some_and(|r| r.starts_with('Z')),
    }
}

#[test]
fn kill_9_of_the_server_mid_study_then_a_restart_loses_no_run_and_repeats_none() {
    let (root, token) = root("serve", "kill9", &[("small", SMALL)]);
    let tokens = root.join("tokens");
    // The study pauses three seconds after its fifth run: the kill lands there.
    let s = start(&root, &["--token-file", tokens.to_str().unwrap()], &[("BRITTLE_TEST_PAUSE_AFTER_RUNS", "5")]);
    let (_, body) = post_json(&s.base, "/api/jobs", Some(&token), json!({ "study": "small", "threads": 1 }));
    let id = serde_json::from_str::<serde_json::Value>(&body).unwrap()["id"].as_i64().unwrap();
    wait_job(&s.base, id, 60, |j| j["progress"]["done"].as_i64() >= Some(5));
    let study_pid: i32 = std::fs::read_to_string(root.join("results/small/.brittle.lock")).unwrap().trim().parse().unwrap();
    let mut s = s;
    s.child.kill().unwrap();
    s.child.wait().unwrap();
    let t = std::time::Instant::now();
    while !gone(study_pid) {
        assert!(t.elapsed() < Duration::from_secs(10), "the study (pid {study_pid}) outlived the server");
        std::thread::sleep(Duration::from_millis(50));
    }
    let before = journal_ids(&root.join("results/small"));
    assert!((5..12).contains(&before.len()), "{before:?}");
    // Restarted: nothing is shown running that is not — the job is queued again, or already
    // running again under this server (started after the restart).
    let restarted = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_secs_f64();
    let s = start(&root, &["--token-file", tokens.to_str().unwrap()], &[]);
    let j = job(&s.base, id);
    match state(&j) {
        "queued" => assert!(j["message"].as_str().unwrap().starts_with("resumed"), "{j}"),
        "running" => assert!(j["started"].as_f64().unwrap() >= restarted, "{j}"),
        other => assert_eq!(other, "done", "{j}"),
    }
    let j = wait_job(&s.base, id, 120, |j| !matches!(state(j), "queued" | "running"));
    assert_eq!(state(&j), "done", "{j}");
    let ids = journal_ids(&root.join("results/small"));
    let unique: std::collections::HashSet<&String> = ids.iter().collect();
    assert_eq!((ids.len(), unique.len()), (12, 12), "{ids:?}");
    assert_eq!(&ids[..before.len()], &before[..]);
    cli_run(&root, "studies/small.toml", &root.join("cli"));
    assert_same_tables(&root.join("results/small"), &root.join("cli"));
}

#[test]
fn sigterm_lets_the_runs_in_flight_finish_and_queues_the_study_again() {
    let (root, token) = root("serve", "sigterm", &[("small", SMALL)]);
    let tokens = root.join("tokens");
    // The study pauses after its fourth run until the test says it has acted (no race with a
    // timed pause on a loaded machine).
    let release = root.join("release");
    let s = start(&root, &["--token-file", tokens.to_str().unwrap()], &[("BRITTLE_TEST_PAUSE_AFTER_RUNS", "4"), ("BRITTLE_TEST_PAUSE_UNTIL", release.to_str().unwrap())]);
    let (_, body) = post_json(&s.base, "/api/jobs", Some(&token), json!({ "study": "small", "threads": 1 }));
    let id = serde_json::from_str::<serde_json::Value>(&body).unwrap()["id"].as_i64().unwrap();
    wait_job(&s.base, id, 60, |j| j["progress"]["done"].as_i64() >= Some(4));
    let mut s = s;
    // SAFETY: a signal to our own child.
    unsafe {
        libc::kill(s.child.id() as i32, libc::SIGTERM);
    }
    // The stop has reached the study (its log says so) before the paused run goes on.
    wait_for_stop(&root, id);
    std::fs::write(&release, "").unwrap();
    let status = s.child.wait().unwrap();
    assert_eq!(status.code(), Some(0));
    // The run in flight (the fourth, paused) finished; no other started.
    assert_eq!(journal_ids(&root.join("results/small")).len(), 4);
    let s = start(&root, &["--token-file", tokens.to_str().unwrap()], &[]);
    let j = wait_job(&s.base, id, 120, |j| state(j) == "done");
    assert_eq!(j["progress"]["done"], 12);
    assert_eq!(journal_ids(&root.join("results/small")).len(), 12);
}

#[test]
fn cancel_stops_a_running_study_and_a_changed_study_file_is_refused() {
    let (root, token) = root("serve", "cancel", &[("small", SMALL), ("other", &SMALL.replace("seed = 7", "seed = 8"))]);
    let release = root.join("release");
    let s = start(&root, &["--token-file", root.join("tokens").to_str().unwrap()], &[("BRITTLE_TEST_PAUSE_AFTER_RUNS", "2"), ("BRITTLE_TEST_PAUSE_UNTIL", release.to_str().unwrap())]);
    let id_of = |b: &str| serde_json::from_str::<serde_json::Value>(b).unwrap()["id"].as_i64().unwrap();
    let a = id_of(&post_json(&s.base, "/api/jobs", Some(&token), json!({ "study": "small", "threads": 1 })).1);
    let b = id_of(&post_json(&s.base, "/api/jobs", Some(&token), json!({ "study": "other" })).1);
    // A second job into a folder a live job writes is refused.
    assert_eq!(post_json(&s.base, "/api/jobs", Some(&token), json!({ "study": "small" })).0, 409);
    wait_job(&s.base, a, 60, |j| j["progress"]["done"].as_i64() >= Some(2));
    // The queued study's file changes while it waits.
    std::fs::write(root.join("studies/other.toml"), SMALL.replace("seed = 7", "seed = 9")).unwrap();
    let (c, body) = post_json(&s.base, &format!("/api/jobs/{a}/cancel"), Some(&token), json!({}));
    assert_eq!(c, 200, "{body}");
    // The study took the stop (its log says so) while it waits in its pause; then it goes on.
    wait_for_stop(&root, a);
    std::fs::write(&release, "").unwrap();
    let j = wait_job(&s.base, a, 60, |j| !matches!(state(j), "queued" | "running"));
    assert_eq!(state(&j), "cancelled", "{j}");
    assert_eq!(journal_ids(&root.join("results/small")).len(), 2);
    let j = wait_job(&s.base, b, 60, |j| !matches!(state(j), "queued" | "running"));
    assert_eq!(state(&j), "error");
    assert!(j["message"].as_str().unwrap().contains("changed since it was queued"), "{j}");
    // Resubmitted, the cancelled study goes on from its journal.
    let c = id_of(&post_json(&s.base, &format!("/api/jobs/{a}/resubmit"), Some(&token), json!({})).1);
    let j = wait_job(&s.base, c, 120, |j| !matches!(state(j), "queued" | "running"));
    assert_eq!((state(&j), j["done_at_start"].as_i64()), ("done", Some(2)), "{j}");
}

#[test]
fn retry_reruns_exactly_the_failed_runs_and_keeps_the_others() {
    let (root, token) = root("serve", "retry", &[("small", SMALL)]);
    let s = start(&root, &["--token-file", root.join("tokens").to_str().unwrap()], &[]);
    let id_of = |b: &str| serde_json::from_str::<serde_json::Value>(b).unwrap()["id"].as_i64().unwrap();
    let a = id_of(&post_json(&s.base, "/api/jobs", Some(&token), json!({ "study": "small" })).1);
    wait_job(&s.base, a, 120, |j| state(j) == "done");
    cli_run(&root, "studies/small.toml", &root.join("cli"));
    // Two runs marked failed, as a run that met a full disk or a non-finite state would be.
    let jp = root.join("results/small/journal.jsonl");
    let text = std::fs::read_to_string(&jp).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let marked: Vec<String> = [3usize, 8].iter().map(|&k| {
        let mut v: serde_json::Value = serde_json::from_str(&lines[k]).unwrap();
        v["status"] = json!("failed");
        lines[k] = serde_json::to_string(&v).unwrap();
        v["id"].as_str().unwrap().to_string()
    }).collect();
    std::fs::write(&jp, lines.join("\n") + "\n").unwrap();
    let (c, body) = post_json(&s.base, &format!("/api/jobs/{a}/retry"), Some(&token), json!({}));
    assert_eq!(c, 200, "{body}");
    let b = id_of(&body);
    let j = wait_job(&s.base, b, 120, |j| !matches!(state(j), "queued" | "running"));
    assert_eq!((state(&j), j["done_at_start"].as_i64()), ("done", Some(10)), "{j}");
    let ids = journal_ids(&root.join("results/small"));
    // The two failed runs, run again, last (in the order they finished on two threads).
    let (mut again, mut want) = (ids[10..].to_vec(), marked.clone());
    again.sort();
    want.sort();
    assert_eq!((ids.len(), again), (12, want));
    assert_same_tables(&root.join("results/small"), &root.join("cli"));
    // Nothing failed is left to retry.
    assert_eq!(post_json(&s.base, &format!("/api/jobs/{b}/retry"), Some(&token), json!({})).0, 409);
}

#[test]
fn issue_44_a_swept_study_shipped_without_its_journal_shows_every_run_under_the_clis_ids() {
    // Cause: a folder without a journal was indexed from runs.csv with ids rebuilt from its
    // text ("C12.0" where the CLI says "C12") and no sweep point, so a swept study's points
    // collapsed onto one and no run page or replay matched the CLI's ids.
    let swept = format!("{SMALL}[sweep]\nalpha = [1e-3, \"physical\"]\n");
    let (root, _) = root("serve", "csv-ids", &[("swept", &swept)]);
    cli_run(&root, "studies/swept.toml", &root.join("results/swept"));
    let ids = journal_ids(&root.join("results/swept"));
    assert_eq!(ids.len(), 24);
    std::fs::remove_file(root.join("results/swept/journal.jsonl")).unwrap();
    let s = start(&root, &[], &[]);
    // The index reads results/ in the background: wait for the folder to be in it.
    let deadline = std::time::Instant::now() + Duration::from_secs(30);
    let (c, b) = loop {
        let (c, b) = get(&s.base, "/api/studies/swept/runs?per_page=100");
        if c == 200 && serde_json::from_str::<serde_json::Value>(&b).unwrap()["total"].as_i64() == Some(24) || std::time::Instant::now() > deadline {
            break (c, b);
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    assert_eq!(c, 200, "{b}");
    let v: serde_json::Value = serde_json::from_str(&b).unwrap();
    assert_eq!(v["total"].as_i64(), Some(24), "{b}");
    let mut served: Vec<String> = v["runs"].as_array().unwrap().iter().map(|r| r["id"].as_str().unwrap().to_string()).collect();
    let mut want = ids.clone();
    served.sort();
    want.sort();
    assert_eq!(served, want);
    let (c, b) = get(&s.base, &format!("/studies/swept/runs/{}", ids[5]));
    assert_eq!(c, 200, "{b}");
}

/// A form POST with `cookie` (or none) and `origin` (or none): status.
fn post_form(base: &str, path: &str, cookie: Option<&str>, origin: Option<&str>, body: &str) -> u16 {
    let mut req = agent().post(&format!("{base}{path}")).header("content-type", "application/x-www-form-urlencoded");
    if let Some(c) = cookie {
        req = req.header("cookie", c);
    }
    if let Some(o) = origin {
        req = req.header("origin", o);
    }
    req.send(body).unwrap().status().as_u16()
}

/// GET with a session cookie: status and body.
fn get_with(base: &str, path: &str, cookie: &str) -> (u16, String) {
    let mut r = agent().get(&format!("{base}{path}")).header("cookie", cookie).call().unwrap();
    (r.status().as_u16(), r.body_mut().read_to_string().unwrap())
}

#[test]
fn a_session_page_is_never_cached_for_another_reader_and_forms_need_cookie_csrf_and_origin() {
    let (root, token) = root("serve", "sessions", &[("small", SMALL)]);
    let s = start(&root, &["--token-file", root.join("tokens").to_str().unwrap()], &[]);
    // Log in: the session's cookie.
    let r = agent().post(&format!("{}/login", s.base)).header("content-type", "application/x-www-form-urlencoded").send(format!("token={token}")).unwrap();
    assert_eq!(r.status().as_u16(), 303);
    let set = r.headers().get("set-cookie").unwrap().to_str().unwrap().to_string();
    let cookie = set.split(';').next().unwrap().to_string();
    // An anonymous reader first (the page cached for a moment), then the session, then another
    // anonymous reader within the cache's second: the session sees its own page with its CSRF
    // value, and neither anonymous page carries it.
    let (_, anon1) = get(&s.base, "/");
    let (c, mine) = get_with(&s.base, "/", &cookie);
    assert_eq!(c, 200);
    let csrf = mine.split("name=\"csrf\" value=\"").nth(1).and_then(|t| t.split('"').next()).expect("the session's page has its CSRF value").to_string();
    assert!(csrf.len() >= 32, "{csrf}");
    let (_, anon2) = get(&s.base, "/");
    assert!(!anon1.contains(&csrf) && !anon2.contains(&csrf), "an anonymous reader got the session's page");
    assert!(!anon2.contains("log out"), "an anonymous reader got a logged-in page from the cache");
    // Forms: no cookie → 401; a wrong CSRF → 403; another site's Origin → 403; the session's
    // own with no Origin header (a same-site form may send none) → the logout goes through.
    assert_eq!(post_form(&s.base, "/logout", None, None, &format!("csrf={csrf}")), 401);
    assert_eq!(post_form(&s.base, "/logout", Some(&cookie), None, "csrf=0000"), 403);
    assert_eq!(post_form(&s.base, "/logout", Some(&cookie), Some("http://evil.example"), &format!("csrf={csrf}")), 403);
    assert_eq!(post_form(&s.base, "/logout", Some(&cookie), None, &format!("csrf={csrf}")), 303);
    // Logged out: the old cookie is no session any more.
    let (_, after) = get_with(&s.base, "/", &cookie);
    assert!(!after.contains(&csrf) && !after.contains("log out"), "the session outlived its logout");
    assert_eq!(post_form(&s.base, "/logout", Some(&cookie), None, &format!("csrf={csrf}")), 401);
}

/// Wait until job `id`'s study has taken a stop (its log says "stopping").
fn wait_for_stop(root: &std::path::Path, id: i64) {
    let log = root.join(format!(".brittle-serve/logs/job-{id}.log"));
    let t0 = std::time::Instant::now();
    while !std::fs::read_to_string(&log).unwrap_or_default().contains("stopping") {
        assert!(t0.elapsed() < Duration::from_secs(30), "the study never took the stop: {}", std::fs::read_to_string(&log).unwrap_or_default());
        std::thread::sleep(Duration::from_millis(10));
    }
}
