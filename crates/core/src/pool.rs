//! Where the step's independent tasks run: a [`Pool`] is handed in by the caller.
//!
//! `core` starts no threads. The step cuts each bond class and the particle range into tasks of
//! a fixed size ([`crate::kernel::BOND_TASK`], [`crate::kernel::PARTICLE_TASK`]) whose partial
//! sums are combined in task order, so which thread runs which task never changes a bit. The
//! caller decides the threads: [`Serial`] here, a rayon pool in the ensemble crate.

/// Runs `tasks` independent tasks.
pub trait Pool: Sync {
    /// Call `task(t)` once for every `t` in `0..tasks`, on any thread, in any order; return when
    /// all are done.
    fn run(&self, tasks: usize, task: &(dyn Fn(usize) + Sync));

    /// Threads the pool may use (1 for [`Serial`]).
    fn threads(&self) -> usize;
}

/// Every task on the calling thread, in order.
#[derive(Clone, Copy, Debug, Default)]
pub struct Serial;

impl Pool for Serial {
    fn run(&self, tasks: usize, task: &(dyn Fn(usize) + Sync)) {
        for t in 0..tasks {
            task(t);
        }
    }

    fn threads(&self) -> usize {
        1
    }
}
