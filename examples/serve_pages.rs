//! The service's pages over a study of 10⁵ runs: a small study is run once, its journal
//! copied under new ids until it holds N runs (10⁵ by default), and the server started on the
//! folder. Prints the time to index it and the median of 7 requests of each kind of page (a
//! session cookie, so the readers' one-second cache does not answer). `just serve-pages [N]`.

use std::io::BufRead;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const STUDY: &str = "description = \"pages\"\nseed = 7\nlevels = [0.0, 0.16]\nrealisations = 3\ncracks = [3, 4, 6]\n[scene]\nlattice = \"honeycomb\"\nnx = 10\n";

fn main() {
    let n: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(100_000);
    let exe = std::env::current_exe().unwrap().parent().unwrap().parent().unwrap().join("brittle");
    let root = std::env::temp_dir().join(format!("brittle-serve-pages-{}", std::process::id()));
    std::fs::create_dir_all(root.join("studies")).unwrap();
    std::fs::write(root.join("studies/pages.toml"), STUDY).unwrap();
    let o = Command::new(&exe).current_dir(&root).args(["study", "pages"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let dir = root.join("results/pages");
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(dir.join("journal.jsonl")).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    let mut out = String::new();
    for k in 0..n {
        let mut v = lines[k % lines.len()].clone();
        v["id"] = serde_json::json!(format!("{}-B{}", v["id"].as_str().unwrap(), k / lines.len()));
        out.push_str(&serde_json::to_string(&v).unwrap());
        out.push('\n');
    }
    std::fs::write(dir.join("journal.jsonl"), &out).unwrap();
    println!("{n} runs, journal {:.0} MB", out.len() as f64 / 1e6);
    let t = Instant::now();
    let mut server = Command::new(&exe).arg("serve").arg("--root").arg(&root).args(["--listen", "127.0.0.1:0"]).stdout(Stdio::piped()).stderr(Stdio::null()).spawn().unwrap();
    let mut line = String::new();
    std::io::BufReader::new(server.stdout.take().unwrap()).read_line(&mut line).unwrap();
    let base = line.split_whitespace().find(|w| w.starts_with("http://")).unwrap().trim_end_matches('/').to_string();
    let agent: ureq::Agent = ureq::Agent::config_builder().http_status_as_error(false).timeout_global(Some(Duration::from_secs(60))).build().into();
    let get = |path: &str| {
        let t = Instant::now();
        let mut r = agent.get(&format!("{base}{path}")).header("cookie", "reader=1").call().unwrap();
        let body = r.body_mut().read_to_string().unwrap();
        (r.status().as_u16(), body, t.elapsed().as_secs_f64())
    };
    loop {
        let (_, b, _) = get("/api/studies");
        if b.contains(&format!("\"runs\":{n}")) {
            break;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    println!("indexed in {:.1} s (server start included)", t.elapsed().as_secs_f64());
    let last = (n as i64 + 49) / 50 - 1;
    for path in ["/studies/pages".to_string(), format!("/studies/pages?page={last}"), "/studies/pages?status=arrested&page=3".to_string(), "/studies/pages?q=C4-B9".to_string(), "/api/studies/pages/runs?page=500&per_page=100".to_string(), "/".to_string()] {
        let mut times: Vec<f64> = (0..7).map(|_| { let (s, _, t) = get(&path); assert_eq!(s, 200, "{path}"); t }).collect();
        times.sort_by(f64::total_cmp);
        println!("{path:<48} median {:6.1} ms (min {:.1}, max {:.1})", times[3] * 1e3, times[0] * 1e3, times[6] * 1e3);
    }
    let _ = server.kill();
    let _ = std::fs::remove_dir_all(&root);
}
