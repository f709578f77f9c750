//! Slicing a plan into shards for several machines (`--shard K/N`) and putting the pieces back
//! together (`brittle merge`).
//!
//! Shards are balanced by estimated cost, not by count: runs, longest first, each go to the
//! shard with the least work so far (lowest index on ties). The slicing depends only on the
//! plan, so every machine computes the same slices without talking to the others.

use crate::journal::RunRecord;
use crate::study::{Plan, PlannedRun};

/// The runs of shard `k` (1-based) of `n`.
pub fn shard_runs(plan: &Plan, k: usize, n: usize) -> Vec<PlannedRun> {
    // plan.runs is sorted longest first (ties by id): a fixed order on every machine.
    slice(&plan.runs, k, n)
}

/// Shard `k` (1-based) of `n` of `runs` (in a fixed order, longest first), balanced by cost:
/// a plan's, or an adaptive study's round.
pub fn slice(runs: &[PlannedRun], k: usize, n: usize) -> Vec<PlannedRun> {
    let costs: Vec<f64> = runs.iter().map(|r| r.cost).collect();
    balanced(&costs, k, n).into_iter().map(|i| runs[i].clone()).collect()
}

/// The indices of shard `k` (1-based) of `n` of jobs costing `costs`, in their order: each
/// job, in order, goes to the shard with the least work so far (lowest index on ties).
pub fn balanced(costs: &[f64], k: usize, n: usize) -> Vec<usize> {
    let mut load = vec![0.0f64; n];
    let mut out = Vec::new();
    for (i, &c) in costs.iter().enumerate() {
        let (best, _) = load.iter().enumerate().fold((0, f64::INFINITY), |acc, (i, &l)| if l < acc.1 { (i, l) } else { acc });
        load[best] += c;
        if best + 1 == k {
            out.push(i);
        }
    }
    out
}

/// Why shard journals cannot be merged.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MergeError {
    /// Planned runs in no shard journal.
    #[error("{count} planned runs are in no shard journal (first: {first}); run the missing shards first")]
    Missing {
        /// How many.
        count: usize,
        /// The first few ids.
        first: String,
    },
    /// A run in two shard journals.
    #[error("run {id} is in two shard journals ({a} and {b})")]
    Duplicate {
        /// The run.
        id: String,
        /// One journal.
        a: String,
        /// The other.
        b: String,
    },
    /// A record that the plan does not contain.
    #[error("run {id} in {journal} is not part of this study's plan")]
    Unknown {
        /// The run.
        id: String,
        /// Its journal.
        journal: String,
    },
}

/// Check that `parts` (journal name, its records) hold every planned run exactly once, and
/// return the records in plan order.
pub fn merge(plan: &Plan, parts: &[(String, Vec<RunRecord>)]) -> Result<Vec<RunRecord>, MergeError> {
    let planned: Vec<&str> = plan.runs.iter().map(|r| r.id.as_str()).collect();
    merge_by_id(&planned, parts, |r| r.id.as_str())
}

/// [`merge`] for records of any kind, named by `id`, against the planned ids in plan order.
pub fn merge_by_id<R: Clone>(planned_ids: &[&str], parts: &[(String, Vec<R>)], id: impl Fn(&R) -> &str) -> Result<Vec<R>, MergeError> {
    let mut by_id: std::collections::HashMap<&str, (&str, &R)> = std::collections::HashMap::new();
    let planned: std::collections::HashSet<&str> = planned_ids.iter().copied().collect();
    for (name, recs) in parts {
        for r in recs {
            if !planned.contains(id(r)) {
                return Err(MergeError::Unknown { id: id(r).to_string(), journal: name.clone() });
            }
            if let Some((other, _)) = by_id.insert(id(r), (name.as_str(), r)) {
                return Err(MergeError::Duplicate { id: id(r).to_string(), a: other.to_string(), b: name.clone() });
            }
        }
    }
    let missing: Vec<&str> = planned_ids.iter().copied().filter(|i| !by_id.contains_key(i)).collect();
    if !missing.is_empty() {
        return Err(MergeError::Missing { count: missing.len(), first: missing.iter().take(3).copied().collect::<Vec<_>>().join(", ") });
    }
    Ok(planned_ids.iter().map(|i| by_id[i].1.clone()).collect())
}
