//! A study folder as one self-contained page, `report.html`: what the study is (its file as
//! run and its manifest), its plots inline and its small tables, openable offline and
//! shareable as one file.
//!
//! Self-contained means nothing is fetched: every plot's SVG is written into the page (no
//! `<img src>`, no script, no style sheet beyond one inline `<style>`), and the page reads only
//! what the folder holds, so it can be written again at any time without rerunning anything.
//! The per-run and per-break tables (`runs`, `breaks`, `bursts`, `g-running`) can hold 10⁵
//! rows: the page links them by name and lists the small ones.

use std::path::Path;

/// Tables too large for a page: named, not shown.
pub const LARGE_TABLES: [&str; 4] = ["runs.csv", "breaks.csv", "bursts.csv", "g-running.csv"];
/// A table longer than this shows its first rows and says how many it has.
const MAX_ROWS: usize = 400;

/// Why a folder has no report.
#[derive(Debug, thiserror::Error)]
pub enum HtmlError {
    /// No manifest: not a finished study folder.
    #[error("{0}: no manifest.json here: not a study's output folder (run `brittle study` into it first)")]
    NoManifest(String),
    /// A file that is there could not be read.
    #[error("{path}: {reason}")]
    Read {
        /// The file.
        path: String,
        /// Why.
        reason: String,
    },
}

/// `<`, `>`, `&` and `"` as entities.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '&' => out.push_str("&amp;"),
            '"' => out.push_str("&quot;"),
            c => out.push(c),
        }
    }
    out
}

fn read(path: &Path) -> Result<String, HtmlError> {
    std::fs::read_to_string(path).map_err(|e| HtmlError::Read { path: path.display().to_string(), reason: e.to_string() })
}

/// A CSV (as the tables are written: no quoted commas) as an HTML table of its first
/// [`MAX_ROWS`] rows; numbers shown to 6 significant digits.
pub fn csv_table(text: &str) -> String {
    let mut lines = text.lines();
    let Some(head) = lines.next() else { return String::new() };
    let rows: Vec<&str> = lines.collect();
    let mut out = String::from("<div class=\"scroll\"><table><thead><tr>");
    for h in head.split(',') {
        out.push_str(&format!("<th>{}</th>", escape(h)));
    }
    out.push_str("</tr></thead><tbody>\n");
    for r in rows.iter().take(MAX_ROWS) {
        out.push_str("<tr>");
        for v in r.split(',') {
            let shown = match v.parse::<f64>() {
                Ok(x) if v.contains('.') || v.contains('e') => format!("{}", significant(x)),
                _ => v.to_string(),
            };
            out.push_str(&format!("<td>{}</td>", escape(&shown)));
        }
        out.push_str("</tr>\n");
    }
    out.push_str("</tbody></table></div>\n");
    if rows.len() > MAX_ROWS {
        out.push_str(&format!("<p class=\"note\">the first {MAX_ROWS} of {} rows; the whole table is the file beside this page</p>\n", rows.len()));
    }
    out
}

/// `x` rounded to 6 significant digits, without a trailing exponent for ordinary magnitudes.
fn significant(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let mag = x.abs().log10().floor() as i32;
    if (-4..6).contains(&mag) {
        let decimals = (5 - mag).max(0) as usize;
        let s = format!("{x:.decimals$}");
        if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
    } else {
        format!("{x:.5e}")
    }
}

/// The SVG text of a plot file, without its XML declaration, to sit inside the page.
fn inline_svg(text: &str) -> &str {
    match text.find("<svg") {
        Some(k) => &text[k..],
        None => text,
    }
}

/// The report page of the study folder `dir`.
pub fn study_report(dir: &Path) -> Result<String, HtmlError> {
    let d = dir.display().to_string();
    let manifest_path = dir.join("manifest.json");
    if !manifest_path.is_file() {
        return Err(HtmlError::NoManifest(d));
    }
    let manifest_text = read(&manifest_path)?;
    let mut manifest: serde_json::Value = serde_json::from_str(&manifest_text).map_err(|e| HtmlError::Read { path: manifest_path.display().to_string(), reason: e.to_string() })?;
    let study = manifest.get("study").cloned().unwrap_or_default();
    let name = study["name"].as_str().map(str::to_string).unwrap_or_else(|| dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default());
    let description = study["description"].as_str().unwrap_or_default().to_string();
    // The per-run seeds are the journal's business: counted here, not listed.
    if let Some(seeds) = manifest.get_mut("realisation_seeds").and_then(|v| v.as_object_mut()) {
        let n = seeds.len();
        manifest["realisation_seeds"] = serde_json::Value::String(format!("{n} seeds, one per run (see manifest.json)"));
    }
    let mut files: Vec<String> = std::fs::read_dir(dir).map_err(|e| HtmlError::Read { path: d.clone(), reason: e.to_string() })?.filter_map(|e| e.ok().map(|e| e.file_name().to_string_lossy().into_owned())).collect();
    files.sort();
    let mut page = String::new();
    page.push_str("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n");
    page.push_str(&format!("<title>{} — brittle report</title>\n", escape(&name)));
    page.push_str("<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}h1{font-size:1.6em}h2{margin-top:2em;border-bottom:1px solid #ccc}figure{margin:1.5em 0}figure svg{max-width:100%;height:auto}figcaption{font-size:.9em;color:#555}.scroll{overflow-x:auto}table{border-collapse:collapse;font-size:.8em}th,td{border:1px solid #ddd;padding:2px 6px;text-align:right;white-space:nowrap}th{background:#f4f4f4;position:sticky;top:0}pre{background:#f7f7f7;padding:1em;overflow-x:auto;font-size:.85em}.note{color:#666;font-size:.9em}</style>\n</head><body>\n");
    page.push_str(&format!("<h1>{}</h1>\n", escape(&name)));
    if !description.is_empty() {
        page.push_str(&format!("<p>{}</p>\n", escape(&description)));
    }
    let facts: Vec<String> = [("code version", "code_version"), ("study file", "study_file")].iter().filter_map(|(label, key)| manifest[*key].as_str().map(|v| format!("{label}: <code>{}</code>", escape(v)))).collect();
    page.push_str(&format!("<p class=\"note\">{}; written from the folder's own files by <code>brittle report</code>, nothing rerun</p>\n", facts.join("; ")));
    if let Some(c) = manifest["counts"].as_object() {
        let counts: Vec<String> = c.iter().filter(|(_, v)| v.as_u64() != Some(0)).map(|(k, v)| format!("{k} {v}")).collect();
        page.push_str(&format!("<p>{}</p>\n", escape(&counts.join(" · "))));
    }
    page.push_str("<h2>Plots</h2>\n");
    for f in files.iter().filter(|f| f.ends_with(".svg")) {
        let svg = read(&dir.join(f))?;
        page.push_str(&format!("<figure>{}<figcaption>{}</figcaption></figure>\n", inline_svg(&svg), escape(f)));
    }
    page.push_str("<h2>Tables</h2>\n");
    for f in files.iter().filter(|f| f.ends_with(".csv") && !LARGE_TABLES.contains(&f.as_str())) {
        page.push_str(&format!("<h3>{}</h3>\n{}", escape(f), csv_table(&read(&dir.join(f))?)));
    }
    let large: Vec<&String> = files.iter().filter(|f| LARGE_TABLES.contains(&f.as_str())).collect();
    if !large.is_empty() {
        let names: Vec<String> = large.iter().map(|f| format!("<code>{}</code>", escape(f))).collect();
        page.push_str(&format!("<p class=\"note\">per-run tables beside this page (and as .parquet): {}</p>\n", names.join(", ")));
    }
    page.push_str("<h2>The study as run</h2>\n");
    let file_text = manifest["study_file"].as_str().map(Path::new).filter(|p| p.is_file()).and_then(|p| std::fs::read_to_string(p).ok());
    match file_text {
        Some(t) => page.push_str(&format!("<pre>{}</pre>\n", escape(&t))),
        None => page.push_str(&format!("<p class=\"note\">the study file is not beside the report; the study as the manifest records it:</p><pre>{}</pre>\n", escape(&serde_json::to_string_pretty(&study).unwrap_or_default()))),
    }
    page.push_str(&format!("<h2>Manifest</h2>\n<pre>{}</pre>\n</body></html>\n", escape(&serde_json::to_string_pretty(&manifest).unwrap_or_default())));
    Ok(page)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_keep_six_significant_digits_and_text_is_escaped() {
        assert_eq!(significant(0.123456789), "0.123457");
        assert_eq!(significant(1234.56789), "1234.57");
        assert_eq!(significant(2.5), "2.5");
        assert_eq!(significant(1.5e-7), "1.50000e-7");
        assert_eq!(escape("a<b & \"c\">"), "a&lt;b &amp; &quot;c&quot;&gt;");
        let t = csv_table("level,status\n0.04,propagated\n0.16,<x>\n");
        assert!(t.contains("<td>0.04</td><td>propagated</td>") && t.contains("&lt;x&gt;"), "{t}");
    }
}
