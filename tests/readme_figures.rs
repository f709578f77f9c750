//! Regression test for issue 44 (item 9), cause first: the README's accuracy section quoted
//! times from an earlier run of `accuracy-cost` (1.7 s where its committed accuracy.csv says
//! 1.13 s). Every figure that section quotes is formatted here from the committed table and
//! must appear in the README as written; a rerun that moves one names the sentence to update.

use std::collections::HashMap;

struct Table {
    rows: Vec<HashMap<String, String>>,
}

impl Table {
    fn read(path: &str) -> Table {
        let text = std::fs::read_to_string(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).unwrap();
        let mut lines = text.lines();
        let head: Vec<String> = split(lines.next().unwrap());
        Table { rows: lines.map(|l| head.iter().cloned().zip(split(l)).collect()).collect() }
    }

    fn get(&self, sweep: &str, case: &str, parameter: f64, col: &str) -> f64 {
        let r = self.rows.iter().find(|r| r["sweep"] == sweep && r["case"] == case && r["parameter"].parse::<f64>().ok() == Some(parameter)).unwrap_or_else(|| panic!("no row {sweep} / {case} / {parameter}"));
        r[col].parse().unwrap_or_else(|_| panic!("{sweep} / {case} / {parameter}: {col} = {:?}", r[col]))
    }
}

/// A CSV line's fields (quoted fields may hold commas).
fn split(l: &str) -> Vec<String> {
    let (mut out, mut cur, mut quoted) = (Vec::new(), String::new(), false);
    for c in l.chars() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(std::mem::take(&mut cur)),
            _ => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// `x` to two significant digits, as the README writes times and percentages.
fn sig2(x: f64) -> String {
    let d = (1 - x.abs().log10().floor() as i32).max(0) as usize;
    format!("{x:.d$}")
}

#[test]
fn the_readmes_accuracy_figures_are_the_committed_tables() {
    let t = Table::read("results/accuracy-cost/accuracy.csv");
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let (run2, run10, honey, grid) = ("square a0 = 2 l0 (running)", "square a0 = 10 l0 (slow)", "honeycomb 5 cells", "square a0 = 2 l0(51)");
    let rel = |case: &str, p: f64| 100.0 * t.get("dt", case, p, "error") / t.get("dt", case, p, "reference");
    let secs = |sweep: &str, case: &str, p: f64| sig2(t.get(sweep, case, p, "wall_s"));
    let figures = [
        format!("3.9 % at 0.9 Δt_crit, 3.2 % at 0.5, 0.70 % at 0.25, 0.15 % at 0.1, 0.02 % at 0.05; {} s → {} s a run (0.9 → 0.025)", secs("dt", run2, 0.9), secs("dt", run2, 0.025)),
        format!("8.0 % at 0.5, 5.1 % at 0.25, 0.4 % at 0.1; {} s at 0.25, {} s at 0.1", secs("dt", run10, 0.25), secs("dt", run10, 0.1)),
        format!("({} s, {} s, {} s, {} s at 0.1 Δt_crit)", secs("grid", grid, 51.0), secs("grid", grid, 101.0), secs("grid", grid, 201.0), secs("grid", grid, 401.0)),
        format!("2 and 4 beams per wall arrest ({} s and {} s:", secs("walls", honey, 2.0), secs("walls", honey, 4.0)),
        format!("at {}, {}, {}, {} s:", secs("ensemble", "honeycomb 12 cells at 0.04", 5.0), secs("ensemble", "honeycomb 12 cells at 0.04", 10.0), secs("ensemble", "honeycomb 12 cells at 0.04", 20.0), secs("ensemble", "honeycomb 12 cells at 0.04", 40.0)),
        format!(
            "{} h a run (a0 = 2 l0), {} h (5 l0), {} h (10 l0)",
            sig2(t.get("dt-paper", run2, 0.000038240268130705234, "wall_s") / 3600.0),
            sig2(t.get("dt-paper", "square a0 = 5 l0", 0.000038240268130705234, "wall_s") / 3600.0),
            sig2(t.get("dt-paper", run10, 0.000038240268130705234, "wall_s") / 3600.0)
        ),
        format!("{} min, to remove 3.0 %", (t.get("dt-paper", honey, 0.000011164629732373386, "wall_s") / 60.0).round()),
    ];
    // The percentages quoted beside the times, from the same table.
    for (case, p, quoted) in [(run2, 0.9, "3.9"), (run2, 0.5, "3.2"), (run2, 0.25, "0.70"), (run2, 0.1, "0.15"), (run10, 0.5, "8.0"), (run10, 0.25, "5.1"), (honey, 0.1, "3.0")] {
        assert_eq!(sig2(rel(case, p)), quoted, "{case} at {p}: {} %", rel(case, p));
    }
    for f in &figures {
        assert!(readme.contains(f.as_str()), "the README's accuracy section should read: {f}");
    }
}
