//! One run of any experiment. What differs between experiments — geometry and defects,
//! supports and loading effects, how Ψ0 is calibrated, where the crack starts and which way it
//! runs, when the run stops and what it reports — is an [`Experiment`]; the time step, the
//! stability limit, the dynamics, the break bookkeeping, the history, the frames and the final
//! picture exist once, here.
//!
//! The order is fixed: the stability limit on the (stability) lattice as the supports hold it, the time step,
//! the experiment's preparation of the dynamic system (supports, static pre-load or calibration,
//! Ψ0 on every bond, its measurement), its effects, then the time loop. After every step the
//! pipeline hands each broken bond to the experiment and then asks it whether to go on.

use crate::dynamics::{simulate_in, Control, Outcome, StepConfig, StepInfo};
use crate::effects::{Effect, Effects};
use crate::error::CoreError;
use crate::history::{Frame, FrameSink, History};
use crate::kernel::Kernel;
use crate::lattice::Lattice;
use crate::material::Material;
use crate::pool::Pool;
use crate::breaks::BreakEvent;
use crate::result::FinalState;
use crate::scene::TimeStep;
use crate::stability::{fingerprint, stability_limit, NoMemo, StabilityMemo};
use crate::system::System;

/// Lanczos steps for Δt_crit.
pub const LANCZOS_STEPS: usize = 300;

/// The settings every experiment gives the pipeline.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setup {
    /// Bulk material.
    pub material: Material,
    /// Out-of-plane thickness B, m.
    pub thickness_m: f64,
    /// Time step policy.
    pub time_step: TimeStep,
    /// Damping rate r, 1/s.
    pub damping_rate_per_s: f64,
    /// A ledger closure above this marks the run unstable.
    pub ledger_bound: f64,
    /// Keep the final deformed state (for pictures).
    pub keep_final_state: bool,
    /// Keep the ledger against time (for pictures).
    pub keep_history: bool,
    /// Keep every break ([`crate::breaks::BreakEvent`]).
    pub log_breaks: bool,
}

/// What differs between experiments. The pipeline calls these in the order they are listed.
pub trait Experiment {
    /// What the run reports.
    type Output;
    /// The lattice, the experiment's defects cut.
    fn lattice(&self) -> &Lattice;
    /// Material, time stepping and what to keep.
    fn setup(&self) -> Setup;
    /// Wall seconds the experiment spent building its lattices before the pipeline started
    /// (counted into the run's `wall_s`).
    fn build_s(&self) -> f64 {
        0.0
    }
    /// The lattice whose stability limit sets Δt_crit: the run's own, or one it is cut from
    /// (whose limit is lower, so it is stable for every cut: see [`crate::stability`]).
    fn stability_lattice(&self) -> &Lattice {
        self.lattice()
    }
    /// Hold what the supports hold on `s`, a system of [`Experiment::stability_lattice`].
    fn hold_for_stability(&self, s: &mut System);
    /// Supports on the dynamic system, the static pre-load or the load calibration, Ψ0 on every
    /// bond, the measurement; `dt_s` is the chosen step. Returns Ψ0, J/m³.
    fn prepare(&mut self, s: &mut System, dt_s: f64) -> Result<f64, CoreError>;
    /// Simulated time limit, s.
    fn max_time_s(&self) -> f64;
    /// The per-step loading effects (none: the fused one-thread step).
    fn effects(&mut self) -> Vec<Box<dyn Effect>>;
    /// Lattice bond `b` broke at `t_s`.
    fn record_break(&mut self, t_s: f64, b: usize);
    /// After a step whose breaks were recorded: go on or stop.
    fn control(&mut self, info: &StepInfo) -> Control;
    /// The result, from what the pipeline kept.
    fn finish(self, run: Run<'_>) -> Self::Output;
}

/// What the pipeline hands the experiment at the end.
pub struct Run<'a> {
    /// The final state.
    pub system: &'a System,
    /// How the time loop ended.
    pub outcome: Outcome,
    /// Time step, s.
    pub dt_s: f64,
    /// Stability limit, s.
    pub dt_crit_s: f64,
    /// Ψ0, J/m³.
    pub psi0: f64,
    /// The broken bonds as particle pairs, in break order.
    pub broken_pairs: Vec<[u32; 2]>,
    /// The ledger against time, when kept.
    pub history: Option<History>,
    /// Every break, when the setup asked ([`Setup::log_breaks`]).
    pub breaks: Option<Vec<BreakEvent>>,
    /// The frame sink's error, if it failed.
    pub frames_error: Option<String>,
    /// The final deformed state, when kept.
    pub final_state: Option<FinalState>,
    /// Wall seconds of the run, its lattices' build included.
    pub wall_s: f64,
    /// Where those seconds went.
    pub phases: PhaseSeconds,
}

/// Wall seconds of a run's phases (what a run spends outside the step is in the first two).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct PhaseSeconds {
    /// The experiment's lattices built (the strip: with and without its pre-crack).
    pub build_s: f64,
    /// The stability limit: Lanczos on the lattice as its supports hold it.
    pub stability_s: f64,
    /// The experiment's preparation: static pre-load(s), Ψ0, thresholds, relaxation time.
    pub prepare_s: f64,
    /// Of `prepare_s`, the static solves (the strip: the uncut strip for Ψ_far and γf, then the
    /// pre-load with the crack), as the experiment reports them.
    pub static_s: f64,
    /// The time loop: the step, breaks and the measurement while it runs.
    pub step_s: f64,
    /// After the loop: the broken pairs and the final state (the experiment's own result
    /// is made after the clock stops, as `wall_s` is).
    pub finish_s: f64,
}

/// Δt = f·Δt_crit or the given seconds, refused above Δt_crit unless unchecked.
pub fn choose_time_step(policy: TimeStep, dt_crit_s: f64) -> Result<f64, CoreError> {
    let dt = match policy {
        TimeStep::FractionOfCritical(f) => f * dt_crit_s,
        TimeStep::Seconds(s) => s,
        TimeStep::Unchecked(s) => return Ok(s),
    };
    if dt > dt_crit_s {
        return Err(CoreError::TimeStepTooLarge { dt_s: dt, dt_crit_s });
    }
    Ok(dt)
}

/// Δt_crit of `exp`'s stability lattice as its supports hold it, s.
pub fn critical_time_step<E: Experiment>(exp: &E) -> f64 {
    critical_time_step_memo(exp, &NoMemo)
}

/// [`critical_time_step`], remembered in `memo` by the system's fingerprint.
pub fn critical_time_step_memo<E: Experiment>(exp: &E, memo: &dyn StabilityMemo) -> f64 {
    let st = exp.setup();
    let mut s = System::new(exp.stability_lattice(), &st.material, st.thickness_m);
    exp.hold_for_stability(&mut s);
    memo.dt_crit_s(fingerprint(&s), &mut || stability_limit(&s, LANCZOS_STEPS).dt_crit_s)
}

/// Run `exp` with the step's tasks on `pool` (the same bits for any pool), handing frames to
/// `sink` at the times it asks for.
pub fn run<E: Experiment>(exp: E, sink: Option<&mut dyn FrameSink>, pool: &dyn Pool) -> Result<E::Output, CoreError> {
    run_memo(exp, sink, pool, &NoMemo)
}

/// [`run`] with Δt_crit remembered in `memo` (the same result: the memo only skips
/// recomputing it for a lattice already seen).
pub fn run_memo<E: Experiment>(mut exp: E, mut sink: Option<&mut dyn FrameSink>, pool: &dyn Pool, memo: &dyn StabilityMemo) -> Result<E::Output, CoreError> {
    let started = std::time::Instant::now();
    let mut phases = PhaseSeconds { build_s: exp.build_s(), ..PhaseSeconds::default() };
    let st = exp.setup();
    let dt_crit = critical_time_step_memo(&exp, memo);
    let dt = choose_time_step(st.time_step, dt_crit)?;
    phases.stability_s = started.elapsed().as_secs_f64();
    let mut s = System::new(exp.lattice(), &st.material, st.thickness_m);
    let psi0 = exp.prepare(&mut s, dt)?;
    phases.prepare_s = started.elapsed().as_secs_f64() - phases.stability_s;
    let mut effects = exp.effects();
    let cfg = StepConfig {
        dt_s: dt,
        effects: Effects { fracture: true, damping_rate_per_s: st.damping_rate_per_s },
        max_steps: (exp.max_time_s() / dt).ceil() as u64,
        ledger_bound: st.ledger_bound,
        kernel: Kernel::Dispatched,
    };
    let mut broken_ids: Vec<u32> = Vec::new();
    let mut breaks: Option<Vec<BreakEvent>> = st.log_breaks.then(Vec::new);
    let mut history = st.keep_history.then(History::new);
    let mut frames = FrameClock::default();
    let outcome = simulate_in(&mut s, &cfg, pool, &mut effects, &mut |info| {
        for (&b, &at_s) in info.broken.iter().zip(info.broken_at_s) {
            exp.record_break(at_s, b as usize);
            broken_ids.push(b);
        }
        if let Some(log) = breaks.as_mut() {
            let lat = exp.lattice();
            for ((&b, &(phi, crit)), &at_s) in info.broken.iter().zip(info.broken_phi).zip(info.broken_at_s) {
                let (x_m, y_m) = lat.bond_midpoint(b as usize);
                log.push(BreakEvent { t_s: at_s, bond: b, x_m, y_m, psi_over_psi0: phi / crit, energy_j: phi });
            }
        }
        if let Some(h) = history.as_mut() {
            h.sample(info.step, info.t_s, info.ledger);
        }
        if let Some(k) = sink.as_deref_mut() {
            frames.offer(k, info, psi0);
        }
        exp.control(info)
    });
    phases.step_s = started.elapsed().as_secs_f64() - phases.stability_s - phases.prepare_s;
    let lat = exp.lattice();
    let broken_pairs: Vec<[u32; 2]> = broken_ids.iter().map(|&b| [lat.bi[b as usize], lat.bj[b as usize]]).collect();
    let final_state = st.keep_final_state.then(|| final_state(lat, &s, &broken_pairs));
    let since_start = started.elapsed().as_secs_f64();
    phases.finish_s = since_start - phases.stability_s - phases.prepare_s - phases.step_s;
    let wall_s = since_start + phases.build_s;
    Ok(exp.finish(Run { system: &s, outcome, dt_s: dt, dt_crit_s: dt_crit, psi0, broken_pairs, breaks, history, frames_error: frames.error, final_state, wall_s, phases }))
}

/// The deformed lattice for pictures: reference positions, displacements, intact and broken
/// bonds as particle pairs.
fn final_state(lat: &Lattice, s: &System, broken: &[[u32; 2]]) -> FinalState {
    FinalState {
        x_m: lat.x.clone(),
        y_m: lat.y.clone(),
        ux_m: s.ux.clone(),
        uy_m: s.uy.clone(),
        spacing_m: lat.spacing_m,
        intact: s.intact().map(|k| [s.ends(k).0 as u32, s.ends(k).1 as u32]).collect(),
        broken: broken.to_vec(),
    }
}

/// Hands frames to a sink at the times it wants, with the bonds broken since the last one.
#[derive(Default)]
struct FrameClock {
    next: usize,
    emitted: usize,
    broken_since: Vec<(u32, f64)>,
    error: Option<String>,
}

impl FrameClock {
    fn offer(&mut self, sink: &mut dyn FrameSink, info: &StepInfo, psi0: f64) {
        self.broken_since.extend(info.broken.iter().map(|&b| (b, info.t_s)));
        if self.error.is_some() {
            return;
        }
        let times = sink.times_s();
        if self.next >= times.len() || info.t_s < times[self.next] {
            return;
        }
        while self.next < times.len() && times[self.next] <= info.t_s {
            self.next += 1;
        }
        let f = Frame { index: self.emitted, t_s: info.t_s, system: info.system, psi0, broken_since: &self.broken_since };
        if let Err(e) = sink.frame(&f) {
            self.error = Some(e);
        }
        self.emitted += 1;
        self.broken_since.clear();
    }
}
