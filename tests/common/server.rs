//! A `brittle serve` under test: started on a free loopback port in a folder of its own, its
//! address read from the line it prints, stopped (SIGKILL) when dropped.

use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

/// A small strip study: 12 runs of a 10-cell honeycomb, well under a second in all.
pub const SMALL: &str = "description = \"test study\"\nseed = 7\nlevels = [0.0, 0.16]\nrealisations = 3\ncracks = [3, 4, 6]\n[scene]\nlattice = \"honeycomb\"\nnx = 10\n";

pub struct Server {
    pub child: Child,
    pub base: String,
    pub root: PathBuf,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A folder with `studies/NAME.toml` for each (name, text), and a token file with one token.
pub fn root(suite: &str, name: &str, studies: &[(&str, &str)]) -> (PathBuf, String) {
    let d = super::tmp(suite, name);
    std::fs::create_dir_all(d.join("studies")).unwrap();
    for (n, t) in studies {
        std::fs::write(d.join("studies").join(format!("{n}.toml")), t).unwrap();
    }
    let o = super::brittle().arg("token").arg(d.join("tokens")).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    (d, String::from_utf8(o.stdout).unwrap().trim().to_string())
}

/// Start `brittle serve --root ROOT --listen 127.0.0.1:0 ARGS` with `env`.
pub fn start(root: &Path, args: &[&str], env: &[(&str, &str)]) -> Server {
    let mut cmd = super::brittle();
    cmd.arg("serve").arg("--root").arg(root).args(["--listen", "127.0.0.1:0"]).args(args).stdout(Stdio::piped()).stderr(Stdio::from(std::fs::File::create(root.join("serve.err")).unwrap()));
    for (k, v) in env {
        cmd.env(k, v);
    }
    let mut child = cmd.spawn().unwrap();
    let mut line = String::new();
    std::io::BufReader::new(child.stdout.take().unwrap()).read_line(&mut line).unwrap();
    let base = line.split_whitespace().find(|w| w.starts_with("http://")).unwrap_or_else(|| panic!("no address in {line:?}: {}", std::fs::read_to_string(root.join("serve.err")).unwrap_or_default())).trim_end_matches('/').to_string();
    Server { child, base, root: root.to_path_buf() }
}

/// An HTTP client that returns every status as a response.
pub fn agent() -> ureq::Agent {
    ureq::Agent::config_builder().http_status_as_error(false).max_redirects(0).timeout_global(Some(Duration::from_secs(60))).build().into()
}

/// GET: status and body.
pub fn get(base: &str, path: &str) -> (u16, String) {
    let mut r = agent().get(&format!("{base}{path}")).call().unwrap();
    (r.status().as_u16(), r.body_mut().read_to_string().unwrap())
}

/// POST JSON with an optional bearer token: status and body.
pub fn post_json(base: &str, path: &str, token: Option<&str>, body: serde_json::Value) -> (u16, String) {
    let mut req = agent().post(&format!("{base}{path}"));
    if let Some(t) = token {
        req = req.header("authorization", &format!("Bearer {t}"));
    }
    let mut r = req.send_json(body).unwrap();
    (r.status().as_u16(), r.body_mut().read_to_string().unwrap())
}

pub fn job(base: &str, id: i64) -> serde_json::Value {
    let (s, b) = get(base, &format!("/api/jobs/{id}"));
    assert_eq!(s, 200, "{b}");
    serde_json::from_str(&b).unwrap()
}

/// Wait until job `id` satisfies `until` (within `secs`), and return it.
pub fn wait_job(base: &str, id: i64, secs: u64, until: impl Fn(&serde_json::Value) -> bool) -> serde_json::Value {
    let t = Instant::now();
    loop {
        let j = job(base, id);
        if until(&j) {
            return j;
        }
        assert!(t.elapsed() < Duration::from_secs(secs), "job {id} did not get there in {secs} s: {j}");
        std::thread::sleep(Duration::from_millis(100));
    }
}

pub fn state(j: &serde_json::Value) -> &str {
    j["state"].as_str().unwrap_or_default()
}

/// The ids in a folder's journal, in order.
pub fn journal_ids(dir: &Path) -> Vec<String> {
    std::fs::read_to_string(dir.join("journal.jsonl")).unwrap_or_default().lines().map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap()["id"].as_str().unwrap().to_string()).collect()
}
