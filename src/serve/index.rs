//! The index of `results/`: every study folder, its runs read from its journals (or, in a
//! folder that ships without them, from its `runs.csv`), followed as the journals grow.
//!
//! A journal is only ever appended to, or replaced whole (a merge, a retry): each read starts
//! where the last stopped and takes complete lines only, and a journal whose inode changed is
//! read again from its start. So a page costs a query, never a scan of 10⁵ lines.

use super::store::{RunRow, Store};
use std::io::{Read, Seek, SeekFrom};
use std::os::unix::fs::MetadataExt;
use std::path::Path;

/// Forget the index and list the folders under `results/` (relative to the root, the
/// server's working folder) to read again: the index is rebuilt from them on every start.
pub fn clear(store: &Store) -> Result<Vec<String>, String> {
    store.clear_index().map_err(|e| e.to_string())?;
    let Ok(entries) = std::fs::read_dir("results") else { return Ok(Vec::new()) };
    let mut names: Vec<String> = entries.filter_map(|e| e.ok()).filter(|e| e.path().is_dir()).map(|e| e.file_name().to_string_lossy().into_owned()).collect();
    names.sort();
    Ok(names)
}

/// Read `names` into the index (the server does it on a thread of its own, pages showing
/// what is read so far).
pub fn fill(store: &Store, names: &[String]) -> Result<(), String> {
    for n in names {
        refresh(store, n)?;
    }
    Ok(())
}

/// The journals of a folder: `journal.jsonl` and the shards'.
fn journals(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .map(|it| {
            it.filter_map(|e| e.ok())
                .map(|e| e.path())
                .filter(|p| p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with("journal") && n.ends_with(".jsonl")))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// Read what is new in folder `out`'s journals into the index.
pub fn refresh(store: &Store, out: &str) -> Result<(), String> {
    let dir = Path::new("results").join(out);
    let finished = dir.join("manifest.json").is_file();
    let js = journals(&dir);
    let err = |e: rusqlite::Error| e.to_string();
    if js.is_empty() {
        return refresh_from_csv(store, out, &dir, finished);
    }
    // A journal replaced whole (a merge, a retry) is read again with the others from the start.
    for j in &js {
        let key = j.display().to_string();
        let ino = std::fs::metadata(j).map(|m| m.ino().to_string()).unwrap_or_default();
        if let Some((_, stamp)) = store.ingested(&key).map_err(err)? {
            if stamp != ino {
                store.forget(out).map_err(err)?;
                break;
            }
        }
    }
    let mut any = false;
    for j in &js {
        let key = j.display().to_string();
        let ino = std::fs::metadata(j).map(|m| m.ino().to_string()).unwrap_or_default();
        let from = store.ingested(&key).map_err(err)?.map(|(o, _)| o).unwrap_or(0);
        let (rows, to) = read_lines(j, from as u64)?;
        if to as i64 != from || store.ingested(&key).map_err(err)?.is_none() {
            store.ingest(out, &key, to as i64, &ino, &rows, finished).map_err(err)?;
            any = true;
        }
    }
    if !any {
        let known = store.study(out).map_err(err)?;
        if known.as_ref().is_none_or(|s| s.finished != finished) {
            store.set_finished(out, finished).map_err(err)?;
        }
    }
    Ok(())
}

/// The complete lines of `path` from byte `from`, as runs, and where they end.
fn read_lines(path: &Path, from: u64) -> Result<(Vec<RunRow>, u64), String> {
    let mut f = std::fs::File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let len = f.metadata().map(|m| m.len()).unwrap_or(0);
    if len <= from {
        return Ok((Vec::new(), from.min(len)));
    }
    f.seek(SeekFrom::Start(from)).map_err(|e| e.to_string())?;
    let mut buf = Vec::with_capacity((len - from) as usize);
    f.read_to_end(&mut buf).map_err(|e| e.to_string())?;
    let Some(last) = buf.iter().rposition(|&b| b == b'\n') else { return Ok((Vec::new(), from)) };
    let rows = buf[..last].split(|&b| b == b'\n').filter_map(|l| serde_json::from_slice::<Line>(l).ok()).map(Line::into_row).collect();
    Ok((rows, from + last as u64 + 1))
}

/// The fields of a journal line the index keeps; the rest (a run's whole result, its break
/// log) is skipped unparsed, which is what makes a 10⁵-run journal quick to read.
#[derive(serde::Deserialize)]
struct Line {
    id: String,
    #[serde(default)]
    status: Option<String>,
    #[serde(default)]
    settings_hash: Option<String>,
    #[serde(default)]
    level: Option<f64>,
    #[serde(default)]
    crack: Option<f64>,
    #[serde(default)]
    error: Option<String>,
    #[serde(default)]
    result: Option<LineResult>,
}

#[derive(serde::Deserialize)]
struct LineResult {
    #[serde(default)]
    status: Option<String>,
    #[serde(default)]
    v_over_c2: Option<f64>,
    #[serde(default)]
    diagnostic: Option<String>,
}

impl Line {
    fn into_row(self) -> RunRow {
        let (rs, v, diag) = match self.result {
            Some(r) => (r.status, r.v_over_c2, r.diagnostic),
            None => (None, None, None),
        };
        RunRow {
            id: self.id,
            status: self.status.or(rs).unwrap_or_else(|| "unknown".into()),
            level: self.level,
            crack: self.crack,
            v_over_c2: v,
            error: self.error.or(diag),
            hash: self.settings_hash.unwrap_or_default(),
        }
    }
}

/// A journal record as a run: its id, status, level, crack and v/c2, whatever its kind (the
/// strip's keep them at the top, a specimen's status is in its result).
pub fn run_of_record(v: &serde_json::Value) -> Option<RunRow> {
    let id = v.get("id")?.as_str()?.to_string();
    let status = v.get("status").and_then(|s| s.as_str()).or_else(|| v.pointer("/result/status").and_then(|s| s.as_str())).unwrap_or("unknown").to_string();
    let num = |p: &str| v.pointer(p).and_then(|x| x.as_f64());
    let error = v.get("error").and_then(|e| e.as_str()).or_else(|| v.pointer("/result/diagnostic").and_then(|e| e.as_str())).map(str::to_string);
    let hash = v.get("settings_hash").and_then(|h| h.as_str()).unwrap_or_default().to_string();
    Some(RunRow { id, status, level: num("/level"), crack: num("/crack"), v_over_c2: num("/result/v_over_c2"), error, hash })
}

/// A folder shipped without its journal: its runs from `runs.csv` (once per version of it).
fn refresh_from_csv(store: &Store, out: &str, dir: &Path, finished: bool) -> Result<(), String> {
    let csv = dir.join("runs.csv");
    let err = |e: rusqlite::Error| e.to_string();
    let key = csv.display().to_string();
    let stamp = std::fs::metadata(&csv).map(|m| format!("{}-{}", m.ino(), m.len())).unwrap_or_default();
    if store.ingested(&key).map_err(err)?.is_some_and(|(_, s)| s == stamp) {
        return store.set_finished(out, finished).map_err(err);
    }
    let rows = std::fs::read_to_string(&csv).map(|t| runs_of_csv(&t)).unwrap_or_default();
    store.forget(out).map_err(err)?;
    store.ingest(out, &key, 0, &stamp, &rows, finished).map_err(err)
}

/// The runs of a `runs.csv` (its `id`, or the strip's run identity rebuilt from its sweep
/// point, level, realisation and crack exactly as the study names it: the sweep points in the
/// order the table first shows each set of `sweep.*` values, which is the plan's).
pub fn runs_of_csv(text: &str) -> Vec<RunRow> {
    let mut lines = text.lines();
    let Some(head) = lines.next() else { return Vec::new() };
    let cols: Vec<&str> = head.split(',').collect();
    let at = |name: &str| cols.iter().position(|c| *c == name);
    let (id, status, level, crack, v, real) = (at("id"), at("status"), at("level"), at("crack"), at("v_over_c2"), at("realisation"));
    let sweep_cols: Vec<usize> = cols.iter().enumerate().filter(|(_, c)| c.starts_with("sweep.")).map(|(k, _)| k).collect();
    let mut points: Vec<Vec<String>> = Vec::new();
    lines
        .filter_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let get = |i: Option<usize>| i.and_then(|i| f.get(i)).copied().filter(|s| !s.is_empty());
            let num = |i: Option<usize>| get(i).and_then(|s| s.parse::<f64>().ok());
            let id = match get(id) {
                Some(s) => s.to_string(),
                None => {
                    let point: Vec<String> = sweep_cols.iter().map(|&k| f.get(k).copied().unwrap_or_default().to_string()).collect();
                    let sp = points.iter().position(|p| *p == point).unwrap_or_else(|| {
                        points.push(point);
                        points.len() - 1
                    });
                    let r = get(real)?.parse::<u32>().ok()?;
                    brittle_ensemble::study::run_id(sweep_cols.is_empty(), sp, num(level)?, r, num(crack)?)
                }
            };
            Some(RunRow { id, status: get(status).unwrap_or("unknown").to_string(), level: num(level), crack: num(crack), v_over_c2: num(v), error: None, hash: String::new() })
        })
        .collect()
}
