//! The rayon-backed [`Pool`] that lets one run's step use several threads.
//!
//! The step's tasks have fixed sizes and their sums combine in task order (see
//! `brittle_core::kernel`), so this pool gives the same bits as `brittle_core::pool::Serial`.

use brittle_core::pool::Pool;
use rayon::prelude::*;

/// Runs the step's tasks on the current rayon pool (the global one, or the one installed).
#[derive(Clone, Copy, Debug, Default)]
pub struct RayonPool;

impl Pool for RayonPool {
    fn run(&self, tasks: usize, task: &(dyn Fn(usize) + Sync)) {
        if tasks <= 1 || rayon::current_num_threads() == 1 {
            (0..tasks).for_each(task);
        } else {
            (0..tasks).into_par_iter().with_max_len(1).for_each(task);
        }
    }

    fn threads(&self) -> usize {
        rayon::current_num_threads()
    }
}
