//! `brittle report OUT`: one self-contained page of a study folder — every plot inline, the
//! small tables, the study file and the manifest — that fetches nothing and is the same bytes
//! whenever it is written again; a folder that is not a study's is refused in one line.

mod common;
use common::*;

const STUDY: &str = r#"
description = "report test"
seed = 7
levels = [0.0, 0.16]
realisations = 2
cracks = [3, 4]
[scene]
lattice = "honeycomb"
nx = 10
"#;

#[test]
fn a_study_folder_becomes_one_self_contained_page() {
    let d = tmp("report", "page");
    let s = write(&d, "small.toml", STUDY);
    let out = d.join("out");
    let o = brittle().arg("study").arg(&s).arg("--out").arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = brittle().arg("report").arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let page = std::fs::read_to_string(out.join("report.html")).unwrap();
    let svgs = std::fs::read_dir(&out).unwrap().filter(|e| e.as_ref().unwrap().path().extension().is_some_and(|x| x == "svg")).count();
    assert!(svgs >= 3, "{svgs} plots");
    assert_eq!(page.matches("<svg").count(), svgs, "every plot inline, once");
    for fetch in ["<script", "<img", "<link", "src=", "@import", "url("] {
        assert!(!page.contains(fetch), "the page would fetch something: {fetch}");
    }
    assert!(page.contains("<h3>summary.csv</h3>") && page.contains("<h3>level-tests.csv</h3>"), "the small tables");
    assert!(page.contains("runs.csv") && !page.contains("<h3>runs.csv</h3>"), "the per-run table named, not shown");
    assert!(page.contains("description = &quot;report test&quot;"), "the study file as run");
    assert!(page.contains("settings_hash"), "the manifest");
    let first = page.clone();
    assert!(brittle().arg("report").arg(&out).output().unwrap().status.success());
    assert_eq!(std::fs::read_to_string(out.join("report.html")).unwrap(), first, "written again, the same bytes");
    let o = brittle().arg("report").arg(&d).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("no manifest.json") && !err.contains("panicked"), "{err}");
    assert!(!d.join("report.html").exists(), "nothing written");
}
