//! Regression test for issue 44 (item 5), cause first: toml's span for an unknown key covers
//! the table it sits in, and for an entry of an array of tables it can begin before that entry's
//! header, so a typo in `[[loads]]` was reported as `regions.rate_m_per_sec`. Every entry of
//! every array of tables of every shipped specimen file gets a misspelt key, and the one line
//! must name `table[k].key` as a study key names it.

mod common;

use common::{brittle, tmp, write};

#[test]
fn a_typo_in_any_array_of_tables_entry_names_that_entry() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/scenes");
    let d = tmp("typos", "entries");
    let mut tried = 0;
    for e in std::fs::read_dir(&dir).unwrap().flatten() {
        let text = std::fs::read_to_string(e.path()).unwrap();
        if !text.contains("scene = \"specimen\"") || text.contains("[lattice.file]") || text.contains("seeds_file") {
            continue;
        }
        let lines: Vec<&str> = text.lines().collect();
        let mut counts = std::collections::HashMap::<String, usize>::new();
        let mut entry: Option<(String, usize, bool)> = None;
        for (n, l) in lines.iter().enumerate() {
            let t = l.split('#').next().unwrap().trim();
            if t.starts_with("[[") {
                let name = t.trim_matches(|c| c == '[' || c == ']').to_string();
                let k = counts.entry(name.clone()).or_insert(0);
                entry = Some((name, *k, false));
                *k += 1;
                continue;
            }
            if t.starts_with('[') {
                entry = None;
                continue;
            }
            let Some((name, k, done)) = entry.as_mut() else { continue };
            let Some((key, _)) = t.split_once('=') else { continue };
            if *done {
                continue;
            }
            *done = true;
            let key = key.trim();
            let mut bad = lines.clone();
            let typo = format!("{key}_typo");
            let replaced = l.replacen(key, &typo, 1);
            bad[n] = &replaced;
            let p = write(&d, &format!("{}-{name}-{k}.toml", e.file_name().to_string_lossy()), &bad.join("\n"));
            let out = brittle().arg("check").arg(&p).output().unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{}: {err}", p.display());
            assert!(err.contains(&format!(": {name}[{k}].{typo}: ")), "{}: {err}", p.display());
            assert!(err.contains(&format!("(line {})", n + 1)), "{}: {err}", p.display());
            tried += 1;
        }
    }
    assert!(tried > 40, "only {tried} entries tried");
}
