//! Sweep axes of a study file: any scene key (or `[material]` value) given as a list under
//! `[sweep]`. The plan is the product of the axes × levels × realisations × crack lengths, with
//! the same realisations (common random numbers) at every sweep point, and each axis becomes a
//! column of every table — one file, a product of axes, one output folder, as a multirun does.
//!
//! A sweep value is applied by writing it into the scene keys as TOML and reading them back, so
//! a value of the wrong type or an unknown key is refused by the same rules as a scene file.

use crate::EnsembleError;

/// Keys the study itself sets, which a sweep may not.
pub const STUDY_OWNED: [&str; 8] = ["perturbation", "a0_over_l0", "crack_cells", "seed", "lattice", "kind", "sweep", "quick_nx"];

/// The axes of a sweep, in key order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Sweep {
    /// (dotted key, values).
    pub axes: Vec<(String, Vec<toml::Value>)>,
}

/// A value as it appears in tables and captions.
pub fn show(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Every leaf of `t` under its dotted key, in key order.
pub fn flatten_table(t: &toml::Table) -> Vec<(String, toml::Value)> {
    let mut out = Vec::new();
    flatten("", t, &mut out);
    out
}

fn flatten(prefix: &str, t: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in t {
        let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
        match v {
            toml::Value::Table(inner) => flatten(&key, inner, out),
            other => out.push((key, other.clone())),
        }
    }
}

impl Sweep {
    /// The axes of a study's `[sweep]` table, checked: every entry a non-empty list without
    /// repeated values, no key the study sets itself.
    pub fn from_table(t: &toml::Table, path: &str) -> Result<Sweep, EnsembleError> {
        let flat = flatten_table(t);
        let mut axes = Vec::new();
        for (key, v) in flat {
            let bad = |why: String| EnsembleError::bad(path, &format!("sweep.{key}"), why);
            if STUDY_OWNED.contains(&key.as_str()) {
                return Err(bad("is set by the study itself (levels, cracks, seed, lattice), not a sweep axis".into()));
            }
            let toml::Value::Array(values) = v else {
                return Err(bad("must be a list of values".into()));
            };
            if values.is_empty() {
                return Err(bad("needs at least one value".into()));
            }
            if let Some((k, dup)) = values.iter().enumerate().find(|(k, x)| values[..*k].contains(x)) {
                return Err(bad(format!("{} appears twice (entry {})", show(dup), k + 1)));
            }
            axes.push((key, values));
        }
        Ok(Sweep { axes })
    }

    /// Axis names.
    pub fn names(&self) -> Vec<String> {
        self.axes.iter().map(|a| a.0.clone()).collect()
    }

    /// Number of sweep points (1 without axes).
    pub fn len(&self) -> usize {
        self.axes.iter().map(|a| a.1.len()).product()
    }

    /// True without axes.
    pub fn is_empty(&self) -> bool {
        self.axes.is_empty()
    }

    /// The values of point `k` (the last axis varies fastest).
    pub fn point(&self, mut k: usize) -> Vec<(String, toml::Value)> {
        let mut out = vec![(String::new(), toml::Value::Boolean(false)); self.axes.len()];
        for (a, (name, values)) in self.axes.iter().enumerate().rev() {
            out[a] = (name.clone(), values[k % values.len()].clone());
            k /= values.len();
        }
        out
    }

    /// Point `k` as shown in tables, one string per axis.
    pub fn shown(&self, k: usize) -> Vec<String> {
        self.point(k).iter().map(|(_, v)| show(v)).collect()
    }

    /// "alpha = physical, damping_rate_per_s = 0" for captions.
    pub fn label(&self, k: usize) -> String {
        self.point(k).iter().map(|(n, v)| format!("{n} = {}", show(v))).collect::<Vec<_>>().join(", ")
    }

    /// `keys` (scene keys, or any file's keys) with point `k` applied.
    pub fn apply<T: serde::Serialize + serde::de::DeserializeOwned + Clone>(&self, keys: &T, k: usize, path: &str) -> Result<T, EnsembleError> {
        if self.is_empty() {
            return Ok(keys.clone());
        }
        let mut v = toml::Value::try_from(keys).map_err(|e| EnsembleError::bad(path, "scene", e.to_string()))?;
        for (name, value) in self.point(k) {
            let missing = || EnsembleError::bad(path, &format!("sweep.{name}"), "is not a key of the file");
            let parts: Vec<&str> = name.split('.').collect();
            let mut t = &mut v;
            for (n, part) in parts.iter().enumerate() {
                let last = n + 1 == parts.len();
                // `loads[0]`: an entry of an array of tables.
                let (field, index) = match part.strip_suffix(']').and_then(|p| p.split_once('[')) {
                    Some((f, i)) => (f, Some(i.parse::<usize>().map_err(|_| missing())?)),
                    None => (*part, None),
                };
                let toml::Value::Table(tab) = t else { return Err(missing()) };
                if last && index.is_none() {
                    tab.insert(field.to_string(), value.clone());
                    break;
                }
                t = match index {
                    None => tab.entry(field.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new())),
                    Some(i) => {
                        let toml::Value::Array(a) = tab.get_mut(field).ok_or_else(missing)? else { return Err(missing()) };
                        let slot = a.get_mut(i).ok_or_else(missing)?;
                        if last {
                            *slot = value.clone();
                            break;
                        }
                        slot
                    }
                };
            }
        }
        v.try_into::<T>().map_err(|e| {
            let msg = e.message().replace('\n', " ");
            let key = match msg.strip_prefix("unknown field `") {
                Some(rest) => format!("sweep.{}", rest.split('`').next().unwrap_or("?")),
                None => format!("sweep ({})", self.label(k)),
            };
            EnsembleError::bad(path, &key, msg.trim().to_string())
        })
    }
}
