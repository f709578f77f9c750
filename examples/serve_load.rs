//! The service under load: one study run with nobody watching and again with 50 readers, each
//! holding the live-progress stream open and loading a page a second (the queue, the study's
//! page and its job, in turn) — alternated, so the machine's drift falls on both. Prints each study's
//! runs per minute (runs over the job's wall time), the median slowdown, and the readers'
//! requests and errors, and the CPU the server and the readers used. `just serve-load [ROUNDS]
//! [--readers-nice]` (2 rounds by default; `--readers-nice` runs the readers at nice 19, as if
//! they sat on other machines, leaving the server's own cost to the study).

use std::io::BufRead;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// About half a minute of a 30-cell honeycomb on two cores.
const STUDY: &str = "description = \"load\"\nseed = 3\nlevels = [0.0, 0.08, 0.16]\nrealisations = 12\ncracks = [5, 10]\n[scene]\nlattice = \"honeycomb\"\nnx = 60\n";
const READERS: usize = 50;

fn agent() -> ureq::Agent {
    ureq::Agent::config_builder().http_status_as_error(false).timeout_global(Some(Duration::from_secs(30))).build().into()
}

/// CPU seconds (user + system) a process has used, from /proc (the server's own, without the
/// study it runs as a child).
fn cpu_s(pid: &str) -> f64 {
    let s = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    let f: Vec<&str> = s.rsplit(") ").next().unwrap_or("").split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).unwrap_or(0.0);
    (ticks(11) + ticks(12)) / 100.0
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { (v[n / 2 - 1] + v[n / 2]) / 2.0 }
}

fn main() {
    let rounds: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(2);
    let exe = std::env::current_exe().unwrap().parent().unwrap().parent().unwrap().join("brittle");
    let root = std::env::temp_dir().join(format!("brittle-serve-load-{}", std::process::id()));
    std::fs::create_dir_all(root.join("studies")).unwrap();
    let tok = Command::new(&exe).arg("token").arg(root.join("tokens")).stderr(Stdio::null()).output().unwrap();
    let token = String::from_utf8(tok.stdout).unwrap().trim().to_string();
    let mut server = Command::new(&exe).arg("serve").arg("--root").arg(&root).args(["--listen", "127.0.0.1:0", "--token-file"]).arg(root.join("tokens")).stdout(Stdio::piped()).stderr(Stdio::null()).spawn().unwrap();
    let mut line = String::new();
    std::io::BufReader::new(server.stdout.take().unwrap()).read_line(&mut line).unwrap();
    let base = line.split_whitespace().find(|w| w.starts_with("http://")).unwrap().trim_end_matches('/').to_string();
    if std::env::args().any(|a| a == "--readers-nice") {
        // The readers at the lowest priority, as if they sat on other machines: what is left is
        // the server's own cost to the study.
        // SAFETY: setpriority on this process changes only its scheduling weight.
        unsafe {
            libc::setpriority(libc::PRIO_PROCESS, 0, 19);
        }
        println!("readers at nice 19");
    }
    let (mut quiet, mut loaded, mut requests, mut errors) = (Vec::new(), Vec::new(), 0usize, 0usize);
    for round in 0..rounds {
        for readers in [0, READERS] {
            let name = format!("load-{round}-{readers}");
            let body = serde_json::json!({ "name": name, "text": STUDY });
            let mut r = agent().post(&format!("{base}/api/jobs")).header("authorization", &format!("Bearer {token}")).send_json(body).unwrap();
            let job: serde_json::Value = serde_json::from_str(&r.body_mut().read_to_string().unwrap()).unwrap();
            let id = job["id"].as_i64().unwrap();
            let stop = Arc::new(AtomicBool::new(false));
            let (ok, bad) = (Arc::new(AtomicUsize::new(0)), Arc::new(AtomicUsize::new(0)));
            let mut threads = Vec::new();
            for k in 0..readers {
                let (base, name, stop, ok, bad) = (base.clone(), name.clone(), stop.clone(), ok.clone(), bad.clone());
                // The stream, held open for the study's length.
                let (b2, s2, bad2) = (base.clone(), stop.clone(), bad.clone());
                threads.push(std::thread::spawn(move || {
                    let a = agent();
                    match a.get(&format!("{b2}/events")).call() {
                        Ok(mut r) if r.status() == 200 => {
                            let mut lines = std::io::BufReader::new(r.body_mut().as_reader()).lines();
                            while !s2.load(Ordering::SeqCst) {
                                if lines.next().is_none() { break; }
                            }
                        }
                        _ => { bad2.fetch_add(1, Ordering::SeqCst); }
                    }
                }));
                threads.push(std::thread::spawn(move || {
                    let a = agent();
                    std::thread::sleep(Duration::from_millis(20 * k as u64));
                    let pages = ["/".to_string(), format!("/studies/{name}"), format!("/api/jobs/{id}")];
                    let mut turn = k;
                    while !stop.load(Ordering::SeqCst) {
                        // One page a second, in turn: the queue, the study, its job.
                        let path = &pages[turn % pages.len()];
                        turn += 1;
                        match a.get(&format!("{base}{path}")).call() {
                            Ok(mut r) if r.status() == 200 || (r.status() == 404 && path.starts_with("/studies")) => { let _ = r.body_mut().read_to_vec(); ok.fetch_add(1, Ordering::SeqCst); }
                            _ => { bad.fetch_add(1, Ordering::SeqCst); }
                        }
                        std::thread::sleep(Duration::from_secs(1));
                    }
                }));
            }
            let t = Instant::now();
            let (server0, own0) = (cpu_s(&server.id().to_string()), cpu_s("self"));
            let j = loop {
                let mut r = agent().get(&format!("{base}/api/jobs/{id}")).call().unwrap();
                let j: serde_json::Value = serde_json::from_str(&r.body_mut().read_to_string().unwrap()).unwrap();
                if !matches!(j["state"].as_str(), Some("queued" | "running")) { break j; }
                assert!(t.elapsed() < Duration::from_secs(900), "the study did not end: {j}");
                std::thread::sleep(Duration::from_millis(500));
            };
            let (server_cpu, own_cpu) = (cpu_s(&server.id().to_string()) - server0, cpu_s("self") - own0);
            stop.store(true, Ordering::SeqCst);
            // The streams end at their next event (a second).
            for th in threads { let _ = th.join(); }
            let runs = j["progress"]["done"].as_f64().unwrap();
            let secs = j["finished"].as_f64().unwrap() - j["started"].as_f64().unwrap();
            let rate = runs / secs * 60.0;
            println!("round {round}, {readers:>2} readers: {} {runs} runs in {secs:.1} s = {rate:.1} runs/min; {} requests, {} errors; CPU: server {server_cpu:.2} s, readers {own_cpu:.2} s", j["state"], ok.load(Ordering::SeqCst), bad.load(Ordering::SeqCst));
            requests += ok.load(Ordering::SeqCst);
            errors += bad.load(Ordering::SeqCst);
            if readers == 0 { quiet.push(rate) } else { loaded.push(rate) }
        }
    }
    let (q, l) = (median(&mut quiet), median(&mut loaded));
    println!("median: {q:.1} runs/min alone, {l:.1} runs/min with {READERS} readers ({:+.1} %); {requests} reader requests, {errors} errors", (l / q - 1.0) * 100.0);
    let _ = server.kill();
    let _ = std::fs::remove_dir_all(&root);
}
