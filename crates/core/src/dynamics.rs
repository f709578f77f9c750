//! The time loop: forces, breaks, effects, integration, the energy ledger and the stability
//! watch, with an observer deciding when the measurement is complete.

use crate::effects::{Effect, Effects};
use crate::integrator::lambda_for;
use crate::kernel::{forces, integrate, step_fused, Kernel, Scratch};
use crate::pool::{Pool, Serial};
use crate::ledger::Ledger;
use crate::system::System;

/// What the observer sees after each step.
pub struct StepInfo<'a> {
    /// Step number n (0-based).
    pub step: u64,
    /// Time t_n = n·Δt at which the forces were evaluated, s.
    pub t_s: f64,
    /// Lattice indices of the bonds that broke in this step, ascending.
    pub broken: &'a [u32],
    /// Their strain energies Φ when they broke and their thresholds Φ_crit = Ψ0·A·l, J, in
    /// the same order.
    pub broken_phi: &'a [(f64, f64)],
    /// The instants they broke at, s, in the same order: `t_s` under the step's break
    /// instant, the resolved crossing t* ≤ `t_s` under [`crate::system::BreakInstant::Resolved`].
    pub broken_at_s: &'a [f64],
    /// The ledger after this step.
    pub ledger: &'a Ledger,
    /// The system after this step.
    pub system: &'a System,
}

/// The observer's answer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Control {
    /// Keep stepping.
    Continue,
    /// The measurement is complete.
    Stop,
}

/// How the time loop ended.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// Steps taken.
    pub steps: u64,
    /// Final ledger.
    pub ledger: Ledger,
    /// Ledger closure at the last step.
    pub closure: f64,
    /// Largest ledger closure seen.
    pub max_closure: f64,
    /// Set when the run went unstable: what, where and when.
    pub unstable: Option<String>,
    /// True when the observer stopped the run (false: `max_steps` reached).
    pub stopped: bool,
}

/// Time loop settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepConfig {
    /// Time step, s.
    pub dt_s: f64,
    /// Effects switched on.
    pub effects: Effects,
    /// Hard limit on steps.
    pub max_steps: u64,
    /// A ledger closure above this marks the run unstable.
    pub ledger_bound: f64,
    /// Which compiled copy of the step (the same bits either way).
    pub kernel: Kernel,
}

/// Step `s` on this thread until the observer stops, `max_steps` is reached, or the state goes
/// non-finite or breaks the ledger bound.
pub fn simulate(
    s: &mut System,
    cfg: &StepConfig,
    extra: &mut [Box<dyn Effect>],
    observer: &mut dyn FnMut(&StepInfo) -> Control,
) -> Outcome {
    simulate_in(s, cfg, &Serial, extra, observer)
}

/// [`simulate`] with the step's tasks run by `pool`: the same bits for any pool.
pub fn simulate_in(
    s: &mut System,
    cfg: &StepConfig,
    pool: &dyn Pool,
    extra: &mut [Box<dyn Effect>],
    observer: &mut dyn FnMut(&StepInfo) -> Control,
) -> Outcome {
    let damping = cfg.effects.damping_rate_per_s > 0.0;
    match (cfg.effects.fracture, damping) {
        (true, true) => run_loop::<true, true>(s, cfg, pool, extra, observer),
        (true, false) => run_loop::<true, false>(s, cfg, pool, extra, observer),
        (false, true) => run_loop::<false, true>(s, cfg, pool, extra, observer),
        (false, false) => run_loop::<false, false>(s, cfg, pool, extra, observer),
    }
}

fn run_loop<const FRACTURE: bool, const DAMPING: bool>(
    s: &mut System,
    cfg: &StepConfig,
    pool: &dyn Pool,
    extra: &mut [Box<dyn Effect>],
    observer: &mut dyn FnMut(&StepInfo) -> Control,
) -> Outcome {
    let mut scratch = Scratch::default();
    let dt = cfg.dt_s;
    let lambda = if DAMPING { lambda_for(cfg.effects.damping_rate_per_s, dt) } else { 0.0 };
    let mut broken = Vec::with_capacity(256);
    let mut broken_ids = Vec::with_capacity(256);
    let mut broken_phi: Vec<(f64, f64)> = Vec::with_capacity(256);
    let mut broken_at_s: Vec<f64> = Vec::with_capacity(256);
    // Let-go forces of this step's breaks, for the booking that needs u_n, and that booking
    // carried to the next step's ledger, where the scheme's energy takes it in (see
    // `kernel::instant`).
    let mut let_go: Vec<(usize, crate::kernel::LetGo)> = Vec::new();
    let mut late_j = 0.0;
    let mut ledger = Ledger::default();
    let mut max_closure: f64 = 0.0;
    let mut closure = 0.0;
    for step in 0..cfg.max_steps {
        let t = step as f64 * dt;
        // One thread and no per-step hooks: the fused step (same bits, fewer cache misses).
        let fused = extra.is_empty() && pool.threads() == 1;
        let (v, eb);
        let (mut ke, mut loss) = (0.0, 0.0);
        if fused {
            [v, eb, ke, loss] = step_fused::<FRACTURE, DAMPING>(s, dt, lambda, &mut broken, cfg.kernel, &mut scratch);
        } else {
            (v, eb) = forces::<FRACTURE>(s, dt, &mut broken, pool, cfg.kernel, &mut scratch);
        }
        broken_ids.clear();
        broken_phi.clear();
        broken_at_s.clear();
        let_go.clear();
        if FRACTURE && !broken.is_empty() {
            let at = |n: usize| scratch.broken_at.get(n).copied().unwrap_or_default();
            let mut events: Vec<(u32, f64, f64, f64)> = broken.iter().enumerate().map(|(n, &k)| (s.bid[k as usize], scratch.broken_phi_j.get(n).copied().unwrap_or(f64::NAN), s.bphi_crit[k as usize], t - at(n).lag_s)).collect();
            let_go.extend(broken.iter().enumerate().map(|(n, &k)| (k as usize, at(n))).filter(|(_, g)| g.weight != 0.0));
            for &k in &broken {
                s.break_bond(k as usize);
            }
            // The observer sees a step's breaks in lattice order, whatever the slot order.
            events.sort_unstable_by_key(|e| e.0);
            broken_ids.extend(events.iter().map(|e| e.0));
            broken_phi.extend(events.iter().map(|e| (e.1, e.2)));
            broken_at_s.extend(events.iter().map(|e| e.3));
        }
        if !fused {
            for e in extra.iter_mut() {
                e.before_integrate(s, t, dt);
            }
            (ke, loss) = integrate::<DAMPING>(s, dt, lambda, pool, cfg.kernel, &mut scratch);
        }
        for e in extra.iter_mut() {
            e.after_integrate(s, t, dt);
        }
        ledger.strain_j = v;
        ledger.kinetic_j = ke;
        ledger.broken_j += eb + late_j;
        late_j = let_go.iter().map(|&(k, g)| {
            let (i, j) = s.ends(k);
            g.late_work_j(dt, [s.vx[i], s.vy[i], s.vphi[i]], [s.vx[j], s.vy[j], s.vphi[j]])
        }).sum();
        ledger.external_j = extra.iter().map(|e| e.external_work_j()).sum();
        if step == 0 {
            ledger.initial_j = v + ke + eb - ledger.external_j;
        }
        closure = ledger.closure();
        max_closure = max_closure.max(closure);
        if !(closure <= cfg.ledger_bound) {
            let what = match first_non_finite(s) {
                Some(p) => format!("particle {p} has a non-finite state at step {step} (t = {t:.4e} s)"),
                None => format!("energy ledger closure {closure:.3e} exceeds {:.1e} at step {step} (t = {t:.4e} s)", cfg.ledger_bound),
            };
            return Outcome { steps: step + 1, ledger, closure, max_closure, unstable: Some(what), stopped: true };
        }
        ledger.damped_j += loss;
        let info = StepInfo { step, t_s: t, broken: &broken_ids, broken_phi: &broken_phi, broken_at_s: &broken_at_s, ledger: &ledger, system: s };
        if observer(&info) == Control::Stop {
            let unstable = non_finite_at_end(s, step);
            return Outcome { steps: step + 1, ledger, closure, max_closure, unstable, stopped: true };
        }
    }
    let unstable = non_finite_at_end(s, cfg.max_steps.saturating_sub(1));
    Outcome { steps: cfg.max_steps, ledger, closure, max_closure, unstable, stopped: false }
}

/// A state left non-finite by the last step (the ledger test runs before it, so a step that
/// overflows the state as the run ends would otherwise end as if nothing happened).
fn non_finite_at_end(s: &System, step: u64) -> Option<String> {
    first_non_finite(s).map(|p| format!("particle {p} has a non-finite state at step {step} (the run's last)"))
}

fn first_non_finite(s: &System) -> Option<usize> {
    (0..s.particles()).find(|&p| {
        ![s.ux[p], s.uy[p], s.phi[p], s.vx[p], s.vy[p], s.vphi[p]].iter().all(|v| v.is_finite())
    })
}
