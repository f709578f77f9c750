//! Networks read from files for `kind = "file"` lattices: two CSV files (nodes, beams) or one
//! JSON file, read and checked here, where the lines are known, so every fault names its file
//! and line (`beams.csv: line 9: …`) or its JSON entry (`net.json: beams[7]: …`). What the core
//! gets is [`Network`]: node positions in file order and beams by node index, every id
//! resolved, every beam of positive length and thickness, one connected piece.

use crate::EnsembleError;
use brittle_core::lattice::network::Network;
use brittle_core::specimen::model::{LatticeDef, NetworkFileDef};
use petgraph::unionfind::UnionFind;
use std::collections::HashMap;
use std::path::Path;

/// A node as the file gives it.
struct RawNode {
    id: i64,
    x_m: f64,
    y_m: f64,
    /// Where it is: "line 7" or "nodes[6]".
    at: String,
}

/// A beam as the file gives it.
struct RawBeam {
    i: i64,
    j: i64,
    thickness_m: f64,
    e_pa: Option<f64>,
    at: String,
}

/// Where the nodes and the beams were read from (one path twice for JSON).
struct Sources {
    nodes: String,
    beams: String,
}

/// Read the network `[lattice.file]` names (paths relative to the specimen file `path`) into
/// `l.file.loaded`. A lattice of another kind is left alone (the core refuses a stray table).
pub fn read_into(l: &mut LatticeDef, path: &str) -> Result<(), EnsembleError> {
    if l.kind != brittle_core::LatticeKind::File {
        return Ok(());
    }
    let Some(f) = l.file.as_mut() else { return Ok(()) };
    if f.loaded.is_some() {
        return Err(EnsembleError::bad(path, "lattice.file.loaded", "is filled from the network's files; a specimen file does not write it"));
    }
    let (nodes, beams, src) = read_raw(f, path)?;
    f.loaded = Some(checked(&nodes, &beams, &src)?);
    Ok(())
}

fn read_raw(f: &NetworkFileDef, path: &str) -> Result<(Vec<RawNode>, Vec<RawBeam>, Sources), EnsembleError> {
    let dir = Path::new(path).parent().unwrap_or(Path::new("."));
    let at = |p: &str| dir.join(p).display().to_string();
    match (&f.nodes, &f.beams, &f.network) {
        (Some(n), Some(b), None) => {
            let (np, bp) = (at(n), at(b));
            let nodes = read_nodes_csv(&np)?;
            let beams = read_beams_csv(&bp)?;
            Ok((nodes, beams, Sources { nodes: np, beams: bp }))
        }
        (None, None, Some(j)) => {
            let jp = at(j);
            let (nodes, beams) = read_json(&jp)?;
            Ok((nodes, beams, Sources { nodes: jp.clone(), beams: jp }))
        }
        _ => Err(EnsembleError::bad(path, "lattice.file", "give nodes and beams (two CSV files) or network (one JSON file)")),
    }
}

/// The CSV reader of the project's network files: a header, `#` comments, fields trimmed.
fn csv_reader(path: &str) -> Result<csv::Reader<std::fs::File>, EnsembleError> {
    let file = std::fs::File::open(path).map_err(|e| EnsembleError::io(path, e))?;
    Ok(csv::ReaderBuilder::new().trim(csv::Trim::All).comment(Some(b'#')).from_reader(file))
}

/// The columns of `header`, in `wanted` order (`None` for an optional one missing); an unknown
/// or missing column is refused.
fn columns(path: &str, header: &csv::StringRecord, required: &[&str], optional: &[&str]) -> Result<Vec<Option<usize>>, EnsembleError> {
    let all: Vec<&str> = required.iter().chain(optional).copied().collect();
    if let Some(c) = header.iter().find(|c| !all.contains(c)) {
        return Err(EnsembleError::bad(path, "line 1", format!("unknown column {c:?} (the columns are {})", all.join(", "))));
    }
    let pos = |c: &str| header.iter().position(|h| h == c);
    if let Some(c) = required.iter().find(|c| pos(c).is_none()) {
        return Err(EnsembleError::bad(path, "line 1", format!("no column {c:?} (the header needs {})", required.join(", "))));
    }
    Ok(all.iter().map(|c| pos(c)).collect())
}

/// The records of a CSV file with their line numbers.
pub(crate) fn records(path: &str, required: &[&str], optional: &[&str]) -> Result<(Vec<Option<usize>>, Vec<(String, csv::StringRecord)>), EnsembleError> {
    let mut rd = csv_reader(path)?;
    let header = rd.headers().map_err(|e| EnsembleError::bad(path, "line 1", e.to_string()))?.clone();
    let cols = columns(path, &header, required, optional)?;
    let mut out = Vec::new();
    for rec in rd.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map(|p| p.line()).unwrap_or(0);
            EnsembleError::bad(path, &format!("line {line}"), e.to_string())
        })?;
        let line = rec.position().map(|p| p.line()).unwrap_or(0);
        out.push((format!("line {line}"), rec));
    }
    Ok((cols, out))
}

/// Field `col` of a record as `T`, named in the error.
pub(crate) fn field<T: std::str::FromStr>(path: &str, at: &str, rec: &csv::StringRecord, col: usize, name: &str) -> Result<T, EnsembleError> {
    let s = rec.get(col).unwrap_or("");
    s.parse::<T>().map_err(|_| EnsembleError::bad(path, at, format!("{name} {s:?} is not a number")))
}

fn read_nodes_csv(path: &str) -> Result<Vec<RawNode>, EnsembleError> {
    let (cols, recs) = records(path, &["id", "x_m", "y_m"], &[])?;
    let (id, x, y) = (cols[0].unwrap_or(0), cols[1].unwrap_or(1), cols[2].unwrap_or(2));
    recs.into_iter()
        .map(|(at, r)| Ok(RawNode { id: field(path, &at, &r, id, "id")?, x_m: field(path, &at, &r, x, "x_m")?, y_m: field(path, &at, &r, y, "y_m")?, at }))
        .collect()
}

fn read_beams_csv(path: &str) -> Result<Vec<RawBeam>, EnsembleError> {
    let (cols, recs) = records(path, &["i", "j", "thickness_m"], &["E_pa"])?;
    let (i, j, t) = (cols[0].unwrap_or(0), cols[1].unwrap_or(1), cols[2].unwrap_or(2));
    recs.into_iter()
        .map(|(at, r)| {
            let e_pa = match cols[3] {
                Some(c) if !r.get(c).unwrap_or("").is_empty() => Some(field(path, &at, &r, c, "E_pa")?),
                _ => None,
            };
            Ok(RawBeam { i: field(path, &at, &r, i, "i")?, j: field(path, &at, &r, j, "j")?, thickness_m: field(path, &at, &r, t, "thickness_m")?, e_pa, at })
        })
        .collect()
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonNetwork {
    nodes: Vec<JsonNode>,
    beams: Vec<JsonBeam>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonNode {
    id: i64,
    x_m: f64,
    y_m: f64,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonBeam {
    i: i64,
    j: i64,
    thickness_m: f64,
    #[serde(rename = "E_pa", default)]
    e_pa: Option<f64>,
}

fn read_json(path: &str) -> Result<(Vec<RawNode>, Vec<RawBeam>), EnsembleError> {
    let text = std::fs::read_to_string(path).map_err(|e| EnsembleError::io(path, e))?;
    let net: JsonNetwork = serde_json::from_str(&text).map_err(|e| EnsembleError::bad(path, &format!("line {}", e.line()), e.to_string()))?;
    let nodes = net.nodes.into_iter().enumerate().map(|(k, n)| RawNode { id: n.id, x_m: n.x_m, y_m: n.y_m, at: format!("nodes[{k}]") }).collect();
    let beams = net.beams.into_iter().enumerate().map(|(k, b)| RawBeam { i: b.i, j: b.j, thickness_m: b.thickness_m, e_pa: b.e_pa, at: format!("beams[{k}]") }).collect();
    Ok((nodes, beams))
}

/// The faults a network may have, each naming its line: repeated ids, non-finite positions,
/// beams to themselves or to ids that are not nodes, zero lengths, repeated beams, bad
/// thicknesses or moduli, nodes on no beam, pieces that no beam joins to the rest.
fn checked(nodes: &[RawNode], beams: &[RawBeam], src: &Sources) -> Result<Network, EnsembleError> {
    let (np, bp) = (src.nodes.as_str(), src.beams.as_str());
    if nodes.len() < 2 {
        return Err(EnsembleError::bad(np, "nodes", format!("{} node(s): a network needs at least two", nodes.len())));
    }
    if beams.is_empty() {
        return Err(EnsembleError::bad(bp, "beams", "no beam: a network needs at least one"));
    }
    let mut index: HashMap<i64, usize> = HashMap::with_capacity(nodes.len());
    for (k, n) in nodes.iter().enumerate() {
        if let Some(&first) = index.get(&n.id) {
            return Err(EnsembleError::bad(np, &n.at, format!("node id {} repeats {}", n.id, nodes[first].at)));
        }
        if !(n.x_m.is_finite() && n.y_m.is_finite()) {
            return Err(EnsembleError::bad(np, &n.at, format!("node {} is at ({}, {}): positions must be finite", n.id, n.x_m, n.y_m)));
        }
        index.insert(n.id, k);
    }
    let mut seen: HashMap<(usize, usize), usize> = HashMap::with_capacity(beams.len());
    let mut net = Network { x_m: nodes.iter().map(|n| n.x_m).collect(), y_m: nodes.iter().map(|n| n.y_m).collect(), ..Network::default() };
    let any_e = beams.iter().any(|b| b.e_pa.is_some());
    for (k, b) in beams.iter().enumerate() {
        let end = |id: i64| index.get(&id).copied().ok_or_else(|| EnsembleError::bad(bp, &b.at, format!("node {id} is not in {np}")));
        let (p, q) = (end(b.i)?, end(b.j)?);
        if p == q {
            return Err(EnsembleError::bad(bp, &b.at, format!("beam joins node {} to itself", b.i)));
        }
        if nodes[p].x_m == nodes[q].x_m && nodes[p].y_m == nodes[q].y_m {
            return Err(EnsembleError::bad(bp, &b.at, format!("nodes {} and {} are at the same point: a beam of zero length", b.i, b.j)));
        }
        if let Some(&first) = seen.get(&(p.min(q), p.max(q))) {
            return Err(EnsembleError::bad(bp, &b.at, format!("beam {}–{} repeats {}", b.i, b.j, beams[first].at)));
        }
        seen.insert((p.min(q), p.max(q)), k);
        if !(b.thickness_m.is_finite() && b.thickness_m > 0.0) {
            return Err(EnsembleError::bad(bp, &b.at, format!("thickness_m {} must be a positive finite number", b.thickness_m)));
        }
        if let Some(e) = b.e_pa.filter(|e| !(e.is_finite() && *e > 0.0)) {
            return Err(EnsembleError::bad(bp, &b.at, format!("E_pa {e} must be a positive finite number")));
        }
        net.i.push(p as u32);
        net.j.push(q as u32);
        net.thickness_m.push(b.thickness_m);
        if any_e {
            net.e_pa.push(b.e_pa.unwrap_or(f64::NAN));
        }
    }
    one_piece(&net, nodes, np)?;
    Ok(net)
}

/// Every node on a beam and every beam in one connected piece: the first node (in file order)
/// outside the largest piece is named.
fn one_piece(net: &Network, nodes: &[RawNode], np: &str) -> Result<(), EnsembleError> {
    let n = nodes.len();
    let mut sets = UnionFind::<usize>::new(n);
    let mut degree = vec![0usize; n];
    for b in 0..net.beams() {
        sets.union(net.i[b] as usize, net.j[b] as usize);
        degree[net.i[b] as usize] += 1;
        degree[net.j[b] as usize] += 1;
    }
    if let Some(p) = (0..n).find(|&p| degree[p] == 0) {
        return Err(EnsembleError::bad(np, &nodes[p].at, format!("node {} is on no beam", nodes[p].id)));
    }
    let mut size = vec![0usize; n];
    for p in 0..n {
        size[sets.find_mut(p)] += 1;
    }
    let largest = (0..n).max_by_key(|&r| (size[r], std::cmp::Reverse(r))).unwrap_or(0);
    if let Some(p) = (0..n).find(|&p| sets.find_mut(p) != largest) {
        let piece = size[sets.find_mut(p)];
        return Err(EnsembleError::bad(np, &nodes[p].at, format!("node {} is in a piece of {piece} node(s) that no beam joins to the rest ({} nodes): a network is one piece", nodes[p].id, size[largest])));
    }
    Ok(())
}
