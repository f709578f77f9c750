//! A strip study's break logs: every break and burst in its tables, consistent with the runs,
//! the same on one thread and two.

mod common;
use common::*;

/// `log_breaks = true` in a study's scene: `breaks.csv` holds each run's broken bonds, one row
/// each; `bursts.csv` groups exactly those (its sizes sum to them run by run);
/// `break-statistics.csv` has a row per level with as many bursts as `bursts.csv`; all three
/// are the same on one thread and two; without the key none is written.
#[test]
fn a_study_with_break_logs_writes_breaks_bursts_and_their_statistics() {
    let d = tmp("breaks", "study");
    let study = "seed = 5\nlevels = [0.0, 0.16]\nrealisations = 2\ncracks = [5, 10]\n[scene]\nlattice = \"honeycomb\"\nnx = 30\nlog_breaks = true\n";
    let s = write(&d, "study.toml", study);
    let (a, b) = (d.join("t1"), d.join("t2"));
    for (out, t) in [(&a, "1"), (&b, "2")] {
        let o = brittle().arg("study").arg(&s).arg("--out").arg(out).args(["--threads", t]).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    // Regression: the break statistics summed the runs in the journal's order, which is the
    // order they ended in, so a study resumed from a journal written in another order gave α
    // and the mean wait in other last digits (the 8th of α). A journal in reverse order, every
    // run taken from it, must give the same tables.
    let c = d.join("reversed");
    std::fs::create_dir_all(&c).unwrap();
    let journal = std::fs::read_to_string(a.join("journal.jsonl")).unwrap();
    let reversed: Vec<&str> = journal.lines().rev().collect();
    std::fs::write(c.join("journal.jsonl"), reversed.join("\n") + "\n").unwrap();
    let o = brittle().arg("study").arg(&s).arg("--out").arg(&c).output().unwrap();
    assert!(o.status.success() && String::from_utf8_lossy(&o.stdout).contains("from the journal"), "{}", String::from_utf8_lossy(&o.stderr));
    for t in ["breaks.csv", "bursts.csv", "break-statistics.csv"] {
        assert_eq!(std::fs::read(a.join(t)).unwrap(), std::fs::read(b.join(t)).unwrap(), "{t}: one thread and two");
        assert_eq!(std::fs::read(a.join(t)).unwrap(), std::fs::read(c.join(t)).unwrap(), "{t}: from a journal in another order");
    }
    let table = |f: &str| -> Vec<Vec<String>> { std::fs::read_to_string(a.join(f)).unwrap().lines().map(|l| l.split(',').map(str::to_string).collect()).collect() };
    let col = |t: &[Vec<String>], name: &str| t[0].iter().position(|h| h == name).unwrap_or_else(|| panic!("no {name}"));
    let runs = table("runs.csv");
    let (breaks, bursts, stats) = (table("breaks.csv"), table("bursts.csv"), table("break-statistics.csv"));
    let key = |t: &[Vec<String>], r: &[String]| -> String { ["level", "realisation", "crack"].iter().map(|c| r[col(t, c)].clone()).collect::<Vec<_>>().join("/") };
    let rbroken = col(&runs, "broken_bonds");
    let bsize = col(&bursts, "breaks");
    for r in &runs[1..] {
        let (k, n): (String, usize) = (key(&runs, r), r[rbroken].parse().unwrap());
        assert_eq!(breaks[1..].iter().filter(|x| key(&breaks, x) == k).count(), n, "{k}: breaks");
        let grouped: usize = bursts[1..].iter().filter(|x| key(&bursts, x) == k).map(|x| x[bsize].parse::<usize>().unwrap()).sum();
        assert_eq!(grouped, n, "{k}: bursts group every break once");
    }
    assert_eq!(stats.len(), 1 + 2, "a row per level");
    let counted: usize = stats[1..].iter().map(|x| x[col(&stats, "bursts")].parse::<usize>().unwrap()).sum();
    assert_eq!(counted, bursts.len() - 1);
    let plain = write(&d, "plain.toml", &study.replace("log_breaks = true\n", ""));
    let o = brittle().arg("study").arg(&plain).arg("--out").arg(d.join("plain")).output().unwrap();
    assert!(o.status.success());
    assert!(!d.join("plain/breaks.csv").exists() && !d.join("plain/bursts.csv").exists());
}
