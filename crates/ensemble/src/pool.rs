//! The rayon-backed [`Pool`] that lets one run's step use several threads.
//!
//! The step's tasks have fixed sizes and their sums combine in task order (see
//! `brittle_core::kernel`), so this pool gives the same bits as `brittle_core::pool::Serial`.

use brittle_core::pool::Pool;
use rayon::prelude::*;

/// Bonds below which one run's step stays on one thread: measured with `brittle run` on this
/// 2-core machine, the 46-cell honeycomb strip (5 549 bonds) ran 1.5× faster on one thread
/// than on two (thread hand-offs cost more than the step they split), the 200-spacing square
/// strip (60 446 bonds) the same on both (wall ratio 0.98), and the 1000 × 760 grid (1.5·10⁶
/// bonds) 1.78× faster on two.
pub const MIN_BONDS_TO_SPLIT: usize = 100_000;

/// The pool for one run of `bonds` bonds: the rayon pool from [`MIN_BONDS_TO_SPLIT`] on, one
/// thread below it. The bits are the same either way.
pub fn for_bonds(bonds: usize) -> &'static dyn Pool {
    if bonds >= MIN_BONDS_TO_SPLIT {
        &RayonPool
    } else {
        &brittle_core::pool::Serial
    }
}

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
