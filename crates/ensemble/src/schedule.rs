//! Running a plan: one rayon task per run, longest expected first, every core busy. When there
//! are fewer runs than threads, each run also splits its step over the pool ([`RayonPool`]).
//! Each run is deterministic and depends only on its key (the step gives the same bits on any
//! pool), so results do not depend on the thread count or on which runs were already in the
//! journal.

use crate::journal::RunRecord;
use crate::study::{Plan, PlannedRun};
use crate::pool::RayonPool;
use brittle_core::pool::{Pool, Serial};
use brittle_core::stability::{NoMemo, StabilityMemo};
use brittle_core::Status;
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, OnceLock};
use rayon::prelude::*;

/// Set once a stop is asked for (a signal to a study run by `brittle serve`): the runners start
/// no further run, the runs in flight finish and reach the journal, and the study ends
/// resumable. Process-wide because a signal is.
static STOP_REQUESTED: AtomicBool = AtomicBool::new(false);

/// Ask every runner in this process to start no further run.
pub fn request_stop() {
    STOP_REQUESTED.store(true, Ordering::SeqCst);
}

/// Whether [`request_stop`] was called.
pub fn stop_requested() -> bool {
    STOP_REQUESTED.load(Ordering::SeqCst)
}

/// The code version recorded with every run and folded into the journal fingerprint: the
/// crate version and a hash of the solver's and the ensemble's source (see `build.rs`).
pub const CODE_VERSION: &str = concat!(env!("CARGO_PKG_VERSION"), "+", env!("BRITTLE_SOURCE_HASH"));

/// Δt_crit by lattice fingerprint, shared by the runs of one [`run_all`]: a study's crack
/// lengths of one realisation (and its sweep points that change neither stiffness nor mass)
/// share their uncut lattice, so its Lanczos estimate runs once instead of once per run. A
/// value is a pure function of its key, so the results do not depend on which run computed
/// it; a run that finds its key being computed waits for it rather than repeating the work.
#[derive(Default)]
pub struct SharedStability {
    known: Mutex<HashMap<u128, Arc<OnceLock<f64>>>>,
}

impl StabilityMemo for SharedStability {
    fn dt_crit_s(&self, key: u128, compute: &mut dyn FnMut() -> f64) -> f64 {
        let cell = self.known.lock().unwrap_or_else(|e| e.into_inner()).entry(key).or_default().clone();
        *cell.get_or_init(compute)
    }
}

/// Run one planned run of `plan`, its step on `pool` (any failure becomes a record with status
/// `failed`).
pub fn run_one(plan: &Plan, run: &PlannedRun, path: &str, keep_final_state: bool, pool: &dyn Pool) -> RunRecord {
    run_one_memo(plan, run, path, keep_final_state, pool, &NoMemo)
}

/// [`run_one`] with Δt_crit remembered in `memo`.
pub fn run_one_memo(plan: &Plan, run: &PlannedRun, path: &str, keep_final_state: bool, pool: &dyn Pool, memo: &dyn StabilityMemo) -> RunRecord {
    let study = &plan.study;
    let keys = study.scene_at(&plan.sweep, run.sweep, run.level, run.crack, path);
    let mut rec = RunRecord {
        study: study.name.clone(),
        settings_hash: plan.settings_hash.clone(),
        id: run.id.clone(),
        lattice: study.scene.lattice.clone(),
        level: run.level,
        level_realised: 0.0,
        rejected_draws: 0,
        realisation: run.realisation,
        seed: run.key.seed(),
        crack: run.crack,
        sweep_index: run.sweep as u32,
        sweep: if plan.sweep.is_empty() { Vec::new() } else { plan.sweep.shown(run.sweep) },
        status: Status::Failed,
        error: None,
        result: None,
        code_version: CODE_VERSION.to_string(),
    };
    match keys.and_then(|k| k.build(path, Some(run.key))) {
        Ok(mut built) => {
            rec.level_realised = built.mean_displacement;
            rec.rejected_draws = built.rejected_draws;
            built.scene.keep_final_state = keep_final_state;
            match brittle_core::run_strip_memo(&built.scene, None, pool, memo) {
                Ok(r) => {
                    rec.status = r.status;
                    rec.result = Some(r);
                }
                Err(e) => rec.error = Some(e.to_string()),
            }
        }
        Err(e) => rec.error = Some(e.to_string()),
    }
    rec
}

/// Run `todo` on a pool of `threads` (0: all cores), calling `done` as each run finishes (from
/// the worker thread; `done` must be cheap and thread-safe). Returns the records in plan order;
/// after [`request_stop`], the runs not yet started are left out.
pub fn run_all(
    plan: &Plan,
    todo: &[PlannedRun],
    path: &str,
    threads: usize,
    done: &(dyn Fn(&RunRecord) + Sync),
) -> Result<Vec<RunRecord>, String> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| e.to_string())?;
    // Threads inside a run only when the runs alone cannot fill the pool.
    let inner: &dyn Pool = if todo.len() < pool.current_num_threads() { &RayonPool } else { &Serial };
    let memo = SharedStability::default();
    Ok(pool.install(|| {
        todo.par_iter()
            .with_max_len(1)
            .filter_map(|run| {
                if stop_requested() {
                    return None;
                }
                let rec = run_one_memo(plan, run, path, false, inner, &memo);
                done(&rec);
                Some(rec)
            })
            .collect()
    }))
}
