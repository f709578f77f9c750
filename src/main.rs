//! `brittle`: the command line. Glue only: parse, dispatch, print, and map errors to exit codes
//! (0 success, 1 a study finished with failed or unstable runs, 2 bad input).

mod export_cmd;
mod toughness_cmd;
mod file_kind;
mod guard;
mod hammer_cmd;
mod kalthoff_cmd;
mod properties_cmd;
mod run_cmd;
mod serve;
mod slurm_cmd;
mod specimen_cmd;
mod specimen_study_cmd;
mod speed_cmd;
mod study_cmd;

brittle_ensemble::huge_page_allocator!();

use brittle_ensemble::kalthoff_file::SceneKind;
use brittle_ensemble::scene_file::SceneKeys;
use brittle_ensemble::study::Study;
use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "brittle", version, about = "Dynamic fracture of planar lattices: particle-beam solver and Monte Carlo study runner")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a study (studies/NAME.toml or a path) into results/NAME/.
    Study {
        /// Study name or path to a study file.
        name: String,
        /// Output folder (default results/NAME, or results/NAME-quick with --quick).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default: all cores).
        #[arg(long, value_parser = at_least_one)]
        threads: Option<usize>,
        /// Start over: ignore and replace the journal.
        #[arg(long)]
        fresh: bool,
        /// The study's reduced variant (smaller grid, fewer runs, same code path).
        #[arg(long)]
        quick: bool,
        /// Run only the K-th of N slices of the plan (balanced by cost), into a journal of its own.
        #[arg(long, value_parser = shard_arg)]
        shard: Option<(usize, usize)>,
    },
    /// Assemble tables, plots and manifest from the shard journals in OUT.
    Merge {
        /// The output folder the shards wrote to.
        out: PathBuf,
    },
    /// Write a Slurm array job (one shard per task) and a merge job chained after it.
    Slurm {
        /// Study name or path to a study file.
        name: String,
        /// Array tasks (shards).
        #[arg(long, value_parser = at_least_one)]
        tasks: usize,
        /// Output folder (default results/NAME, or results/NAME-quick with --quick).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Slurm partition.
        #[arg(long)]
        partition: Option<String>,
        /// Time limit per task, as Slurm takes it (e.g. 2:00:00).
        #[arg(long)]
        time: Option<String>,
        /// CPUs per task (the shard's threads).
        #[arg(long, default_value_t = 1, value_parser = at_least_one)]
        cpus_per_task: usize,
        /// The study's reduced variant.
        #[arg(long)]
        quick: bool,
        /// Submit with sbatch and print the job ids.
        #[arg(long)]
        submit: bool,
    },
    /// Run one scene file and print its result.
    Run {
        /// Scene file (TOML).
        scene: PathBuf,
        /// Print the result as one JSON object.
        #[arg(long)]
        json: bool,
        /// Write run.json, crack.svg, front.svg and energy.svg (and frames) into this folder.
        #[arg(long)]
        out: Option<PathBuf>,
        /// With --out: N VTK frames evenly over the run (frames/*.vtp and run.pvd).
        #[arg(long, conflicts_with = "frame_every_s")]
        frames: Option<usize>,
        /// With --out: one VTK frame every S seconds of simulated time.
        #[arg(long)]
        frame_every_s: Option<f64>,
    },
    /// Re-run one run of a finished study from its journal (bit for bit) into OUT/runs/RUN-ID/.
    Replay {
        /// The study's output folder.
        out: PathBuf,
        /// The run's id (the `id` of its journal line, e.g. L0.04-R3-C12).
        run_id: String,
        /// N VTK frames evenly over the run.
        #[arg(long)]
        frames: Option<usize>,
    },
    /// The lattice's own elastic constants and wave speeds, from static tests of periodic cells.
    Properties {
        /// A strip scene, specimen or strip study file (a specimen study's lattice is its specimen file's: give that).
        file: PathBuf,
        /// Print the table as one JSON object.
        #[arg(long)]
        json: bool,
        /// Cell sizes in repeat units across, comma-separated (default 4,8,16,32).
        #[arg(long, value_delimiter = ',')]
        cells: Vec<usize>,
        /// Realisations per perturbed level (default: the study's, or 20 for a scene).
        #[arg(long, value_parser = at_least_one_u32)]
        realisations: Option<u32>,
    },
    /// Write OUT/report.html: a study folder's plots, tables, study file and manifest as one
    /// self-contained page (nothing rerun, nothing fetched when it is opened).
    Report {
        /// The study's output folder.
        out: PathBuf,
    },
    /// Serve the studies of a folder: a queue, live progress and every result in a browser.
    Serve {
        /// The project folder: its studies/ are offered, its results/ shown (default: here).
        #[arg(long, default_value = ".")]
        root: PathBuf,
        /// Address and port to listen on (a non-loopback address needs --token-file).
        #[arg(long, default_value = serve::DEFAULT_LISTEN)]
        listen: String,
        /// Argon2 hashes of the tokens that may submit, cancel and write (`brittle token F`); without it the service is read-only.
        #[arg(long)]
        token_file: Option<PathBuf>,
        /// Where studies run: `local` (one at a time, on this machine) or `slurm` (array jobs).
        #[arg(long, value_enum, default_value_t = ExecutorArg::Local)]
        executor: ExecutorArg,
    },
    /// Make an access token for `brittle serve`: print it once, append its argon2 hash to FILE.
    Token {
        /// The token file (created readable by its owner only).
        file: PathBuf,
    },
    /// Write a specimen file's generated lattice as a network (OUT/nodes.csv, OUT/beams.csv) and the specimen file that reads it back (OUT/specimen.toml)
    Export {
        /// Specimen file (scene = "specimen").
        specimen: PathBuf,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
    },
    /// A lattice's own fracture toughness K_IC by the boundary-layer (K-field) test on a disc of a specimen file's lattice
    Toughness {
        /// Specimen files: each one's lattice, material and threshold (break_rule = "stress" with strength_pa, or psi0_from = "value").
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Wall widths over the spacing to sweep, comma-separated: a density study of every file.
        #[arg(long, value_delimiter = ',')]
        widths: Vec<f64>,
        /// With --widths: write toughness.{parquet,csv} and toughness.svg into this folder.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print the result as one JSON object.
        #[arg(long)]
        json: bool,
        /// The disc's radius in spacings (default 40).
        #[arg(long)]
        radius_cells: Option<f64>,
        /// Radii of 20, 40 and 80 spacings: the table converging.
        #[arg(long)]
        convergence: bool,
        /// Follow the quasi-static growth for N breaks: the R-curve.
        #[arg(long, default_value_t = 0)]
        grow: usize,
        /// Node jitter levels r̃Δ/l0, comma-separated: the test on perturbed lattices (one file).
        #[arg(long, value_delimiter = ',')]
        levels: Vec<f64>,
        /// With --levels: realisations a perturbed level (default 10).
        #[arg(long)]
        realisations: Option<u32>,
        /// With --levels: the seed the realisations are drawn from (default 2015).
        #[arg(long)]
        seed: Option<u64>,
    },
    /// Draw the crack-speed studies' curves on one plot: v/c_R of each lattice against Δ, from each study's written summary
    SpeedCurves {
        /// Result folders of crack-speed studies (a sweep over delta_opening.delta).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output folder for speed-curves.svg and speed-curves.{parquet,csv}.
        #[arg(long, default_value = "results/speed-curves")]
        out: PathBuf,
    },
    /// Validate a study or scene file and print the plan.
    Check {
        /// Study or scene file.
        file: PathBuf,
    },
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum ExecutorArg {
    Local,
    Slurm,
}

/// A failure with its exit code; the message is one line naming file, key and reason.
pub struct Failure {
    pub code: u8,
    pub message: String,
}

impl Failure {
    pub fn input(message: impl Into<String>) -> Self {
        Failure { code: 2, message: message.into() }
    }
}

fn main() -> ExitCode {
    // Usage errors get one line and exit 2, like every other bad input; help and version print
    // as clap renders them.
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) if matches!(e.kind(), clap::error::ErrorKind::DisplayHelp | clap::error::ErrorKind::DisplayVersion | clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand) => e.exit(),
        Err(e) => {
            eprintln!("error: {} (see brittle --help)", usage_line(&e.render().to_string()));
            return ExitCode::from(2);
        }
    };
    if !matches!(cli.command, Command::Serve { .. }) {
        // A table piped into `head` ends the command quietly, as a Unix tool does, instead of a
        // panic on the closed pipe; the server keeps Rust's ignored SIGPIPE, so a reader that
        // goes away costs it a failed write, not the process.
        // SAFETY: resetting a signal's disposition before any other thread exists.
        unsafe {
            libc::signal(libc::SIGPIPE, libc::SIG_DFL);
        }
    }
    guard::install_finish_in_flight();
    let result = match cli.command {
        Command::Study { name, out, threads, fresh, quick, shard } => study_cmd::study(study_cmd::StudyArgs { name, out, threads, fresh, quick, shard }),
        Command::Merge { out } => study_cmd::merge(&out),
        Command::Slurm { name, tasks, out, partition, time, cpus_per_task, quick, submit } => {
            slurm_cmd::slurm(&slurm_cmd::SlurmArgs { name, tasks, out, partition, time, cpus_per_task, quick, submit })
        }
        Command::Run { scene, json, out, frames, frame_every_s } => frame_plan(frames, frame_every_s).and_then(|f| run(&scene, json, out, f)),
        Command::Replay { out, run_id, frames } => frame_plan(frames, None).and_then(|f| run_cmd::replay(&out, &run_id, f)),
        Command::Check { file } => check(&file),
        Command::Toughness { files, json, radius_cells, convergence, widths, out, grow, levels, realisations, seed } => toughness_cmd::toughness(&toughness_cmd::ToughnessArgs {
            files: &files,
            json,
            radius_cells,
            convergence,
            widths: &widths,
            out: out.as_deref(),
            grow,
            levels: (!levels.is_empty()).then_some(toughness_cmd::LevelArgs { levels: &levels, realisations: realisations.unwrap_or(toughness_cmd::DEFAULT_REALISATIONS), seed: seed.unwrap_or(toughness_cmd::DEFAULT_SEED) }),
            level_keys_alone: levels.is_empty() && (realisations.is_some() || seed.is_some()),
        }),
        Command::Export { specimen, out } => export_cmd::export(&specimen, &out),
        Command::SpeedCurves { dirs, out } => speed_cmd::speed_curves(&dirs, &out),
        Command::Serve { root, listen, token_file, executor } => serve::serve(serve::ServeArgs {
            root,
            listen,
            token_file,
            executor: match executor {
                ExecutorArg::Local => serve::ExecutorKind::Local,
                ExecutorArg::Slurm => serve::ExecutorKind::Slurm,
            },
        }),
        Command::Token { file } => serve::token(&file),
        Command::Report { out } => report(&out),
        Command::Properties { file, json, cells, realisations } => properties_cmd::properties(&properties_cmd::PropertiesArgs { file: &file, json, cells, realisations }),
    };
    match result {
        Ok(code) => ExitCode::from(code),
        Err(f) => {
            eprintln!("error: {}", brittle_ensemble::error::one_line(&f.message));
            ExitCode::from(f.code)
        }
    }
}

/// clap's usage error as one line: its sentence, the arguments it names (a missing required
/// one is listed on the lines below) and its tip (the nearest flag or subcommand), without the
/// usage block.
fn usage_line(text: &str) -> String {
    let mut parts = Vec::new();
    for l in text.lines() {
        let t = l.trim();
        if t.starts_with("Usage:") || t.starts_with("For more information") {
            break;
        }
        if !t.is_empty() {
            parts.push(t.strip_prefix("error: ").unwrap_or(t).to_string());
        }
    }
    if parts.is_empty() {
        return "bad arguments".into();
    }
    let (head, rest) = parts.split_at(1);
    let head = head[0].trim_end_matches(':').to_string();
    if rest.is_empty() {
        head
    } else {
        format!("{head}: {}", rest.join("; "))
    }
}

pub fn read(path: &Path) -> Result<String, Failure> {
    std::fs::read_to_string(path).map_err(|e| Failure::input(format!("{}: cannot read the file: {e}", path.display())))
}

/// A count that must be at least 1 (`--threads 0` is refused, not taken as "all cores").
fn at_least_one(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(0) => Err("must be at least 1".into()),
        Ok(n) => Ok(n),
        Err(e) => Err(e.to_string()),
    }
}

fn at_least_one_u32(s: &str) -> Result<u32, String> {
    at_least_one(s).and_then(|n| u32::try_from(n).map_err(|e| e.to_string()))
}

/// `K/N` with 1 ≤ K ≤ N.
fn shard_arg(s: &str) -> Result<(usize, usize), String> {
    let (k, n) = s.split_once('/').ok_or("expected K/N, e.g. 2/4")?;
    let (k, n): (usize, usize) = (k.trim().parse().map_err(|_| "K is not a whole number")?, n.trim().parse().map_err(|_| "N is not a whole number")?);
    if n == 0 || k == 0 || k > n {
        return Err(format!("{k}/{n}: need 1 <= K <= N"));
    }
    Ok((k, n))
}

/// The frames asked for on the command line.
fn frame_plan(frames: Option<usize>, every_s: Option<f64>) -> Result<run_cmd::FramePlan, Failure> {
    match (frames, every_s) {
        (Some(0), _) => Err(Failure::input("--frames: must be at least 1")),
        (Some(n), _) => Ok(run_cmd::FramePlan::Count(n)),
        (None, Some(s)) if !(s.is_finite() && s > 0.0) => Err(Failure::input(format!("--frame-every-s: {s} must be a positive number of seconds"))),
        (None, Some(s)) => Ok(run_cmd::FramePlan::Every(s)),
        (None, None) => Ok(run_cmd::FramePlan::None),
    }
}

fn scene_kind(text: &str, p: &str) -> Result<SceneKind, Failure> {
    brittle_ensemble::kalthoff_file::scene_kind(text, p).map_err(|e| Failure::input(e.to_string()))
}

fn run(path: &Path, json: bool, out: Option<PathBuf>, frames: run_cmd::FramePlan) -> Result<u8, Failure> {
    let p = path.display().to_string();
    let text = read(path)?;
    file_kind::expect(&text, &p, file_kind::FileKind::is_scene, "a scene file")?;
    let kind = scene_kind(&text, &p)?;
    if kind == SceneKind::KalthoffWinkler && frames != run_cmd::FramePlan::None {
        return Err(Failure::input(format!("{p}: --frames: frames are written for strip scenes and specimen files (the plate's specimen file: studies/scenes/kalthoff-winkler-specimen.toml)")));
    }
    if out.is_none() && frames != run_cmd::FramePlan::None {
        return Err(Failure::input("--frames and --frame-every-s need --out DIR"));
    }
    match kind {
        SceneKind::KalthoffWinkler => return kalthoff_cmd::run(&text, &p, json, out),
        SceneKind::Specimen => return specimen_cmd::run(&text, &p, json, out, frames),
        SceneKind::Strip => {}
    }
    let keys = SceneKeys::parse(&text, &p).map_err(|e| Failure::input(e.to_string()))?;
    let built = keys.build(&p, None).map_err(|e| Failure::input(e.to_string()))?;
    if out.is_none() && frames != run_cmd::FramePlan::None {
        return Err(Failure::input("--frames and --frame-every-s need --out DIR"));
    }
    let r = match &out {
        Some(dir) => {
            let identity = format!("{p} ({} lattice, crack {}, r̃Δ/l0 = {}, seed {})", keys.lattice, keys.crack_count(&p).unwrap_or(0), keys.perturbation, keys.seed);
            built.scene.validate().map_err(|e| Failure::input(core_error_line(&p, &keys, &e)))?;
            run_cmd::run_with_outputs(&built.scene, dir, &identity, frames)?
        }
        None => brittle_core::run_strip_in(&built.scene, None, brittle_ensemble::pool::for_bonds(scene_bonds(&built.scene))).map_err(|e| Failure::input(core_error_line(&p, &keys, &e)))?,
    };
    let mut r = r;
    r.history = None;
    r.final_state = None;
    if json {
        println!("{}", serde_json::to_string_pretty(&r).unwrap_or_default());
    } else {
        let v = r.v_over_c2.map(|v| format!("{v:.4}")).unwrap_or_else(|| "—".into());
        println!(
            "{}: {} on {} ({} particles, {} bonds), a0/l0 = {:.2}, γf/γ0 = {:.3}\n  status {}{}, v/c2 = {v} (R² {}; band tip {}), front ran {:.1} mm\n  Ψ0/Ψ_far = {:.3}, dt = {:.3e} s = {:.3} dt_crit, {} steps, {} broken ({} branch, {} off-crack)\n  ledger closure {:.2e}, static residual {:.1e} in {} Newton steps, {:.2} s",
            p,
            keys.scene,
            r.lattice,
            r.particles,
            r.bonds,
            r.a0_over_l0,
            r.gamma_f_over_gamma_0,
            r.status.name(),
            if r.branched { format!(", branched ({} paths at the window's end, {} at most)", r.branches, r.max_branches) } else { String::new() },
            r.fit_r2.map(|x| format!("{x:.4}")).unwrap_or_else(|| "—".into()),
            r.band_v_over_c2.map(|x| format!("{x:.4}")).unwrap_or_else(|| "—".into()),
            r.run_distance_m * 1e3,
            r.psi0_over_psi_far,
            r.dt_s,
            r.dt_s / r.dt_crit_s,
            r.steps,
            r.broken_bonds,
            r.branch_broken,
            r.off_crack_broken,
            r.ledger_closure,
            r.static_residual,
            r.static_iterations,
            r.wall_s
        );
    }
    Ok(0)
}

/// Bonds of a strip scene's lattice (walls × beams per wall, the pre-crack's few included).
pub fn scene_bonds(sc: &brittle_core::Scene) -> usize {
    sc.grid.walls.len() * sc.wall_segments as usize
}

/// The scene key a core error belongs to.
pub fn core_error_line(path: &str, keys: &SceneKeys, e: &brittle_core::CoreError) -> String {
    let key = match e {
        brittle_core::CoreError::TimeStepTooLarge { .. } => {
            if keys.dt_s.is_some() {
                "dt_s"
            } else {
                "dt_fraction"
            }
        }
        brittle_core::CoreError::Topology(_) => "perturbation",
        brittle_core::CoreError::Static(_) => "(static pre-load)",
        brittle_core::CoreError::Invalid(_) => "(scene)",
        brittle_core::CoreError::Bad { key, reason } => return format!("{path}: {key}: {reason}"),
    };
    format!("{path}: {key}: {e}")
}

/// Seconds as a person reads them: "0.4 s", "12 s", "7 min".
pub fn human_seconds(secs: f64) -> String {
    if secs < 10.0 {
        format!("{secs:.1} s")
    } else if secs < 120.0 {
        format!("{secs:.0} s")
    } else {
        format!("{:.0} min", secs / 60.0)
    }
}

/// `brittle check` on an adaptive study: the rule, the worst case (every cell at the cap) and,
/// when the study's folder already holds a journal of these settings, the runs its decisions
/// so far expect (from the pilot batch: what each open cell's spread asks for).
fn adaptive_check(study: &Study, plan: &brittle_ensemble::study::Plan, a: &brittle_ensemble::adaptive::Adaptive, threads: usize, pilot_secs: f64) {
    let per_run = pilot_secs / plan.runs.len().max(1) as f64;
    let target = match a.target {
        brittle_ensemble::adaptive::Target::Mean => "each cell's mean v/c2".to_string(),
        brittle_ensemble::adaptive::Target::Difference => format!("each level's difference from {} in mean v/c2", a.reference_level.unwrap_or(0.0)),
        brittle_ensemble::adaptive::Target::Propagated => "each cell's propagated fraction".to_string(),
    };
    println!("  adaptive: {target} to ±{} (95 %), pilot {} realisations, then batches of {}, at most {}", a.half_width, a.min_realisations, a.batch, a.max_realisations);
    let journal = Path::new("results").join(&study.name).join("journal.jsonl");
    let (records, _) = brittle_ensemble::journal::Journal::read_at(&journal, &plan.settings_hash).unwrap_or_default();
    let (worst, expected) = brittle_ensemble::adaptive::planned_totals(plan, &records);
    println!("  the pilot round: {} runs (the estimate above); worst case {worst} runs, about {} on {threads} threads", plan.runs.len(), human_seconds(worst as f64 * per_run));
    if records.is_empty() {
        println!("  expected: run the pilot first (no journal of these settings in {}), then check again", journal.display());
    } else {
        let cells = brittle_ensemble::adaptive::cells(plan, &records);
        let open = cells.iter().filter(|c| c.open()).count();
        println!("  expected from the {} runs in {}: {expected} runs, about {} on {threads} threads; {open} of {} cells still open", records.len(), journal.display(), human_seconds(expected as f64 * per_run), cells.len());
    }
}

/// `brittle report OUT`.
fn report(out: &Path) -> Result<u8, Failure> {
    let page = brittle_report::html::study_report(out).map_err(|e| Failure::input(e.to_string()))?;
    let path = out.join("report.html");
    brittle_report::write_atomic(&path, page.as_bytes()).map_err(|e| Failure { code: 1, message: e.to_string() })?;
    println!("{}: {} kB, self-contained", path.display(), page.len() / 1024);
    Ok(0)
}

fn check(path: &Path) -> Result<u8, Failure> {
    let p = path.display().to_string();
    let text = read(path)?;
    let is_study = file_kind::classify(&text, &p)? == Some(file_kind::FileKind::Study);
    if study_cmd::is_accuracy(&text) {
        let s = brittle_ensemble::accuracy::AccuracyStudy::parse(&text, &p).map_err(|e| Failure::input(e.to_string()))?;
        println!(
            "{p}: accuracy study — {} time-step runs, {} grids, {} wall discretizations, up to {} realisations",
            s.dt_cases.len() * s.dt_fractions.len(),
            s.grid_nx.len(),
            s.wall_segments.len(),
            s.ensemble_sizes.iter().max().unwrap_or(&0)
        );
        let threads = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
        let secs = s.estimated_seconds(&p, threads).map_err(|e| Failure::input(e.to_string()))?;
        println!(
            "  estimated {} on {threads} threads (at {:.0e} bond-steps/s per core, fronts at {}·c2: a rough guess; the paper's Δt rows are extrapolated, not run)",
            human_seconds(secs),
            brittle_ensemble::estimate::BOND_STEPS_PER_S,
            brittle_ensemble::estimate::ASSUMED_SPEED_OVER_C2
        );
    } else if study_cmd::kind_is(&text, "hammer") {
        let k = brittle_ensemble::hammer_file::HammerKeys::parse(&text, &p).map_err(|e| Failure::input(e.to_string()))?;
        println!(
            "{p}: drop-hammer study — {} particles along the span ({} with --quick), Δt = {} Δt_crit, up to {:.0} µs",
            k.nx,
            k.quick_nx,
            k.dt_fraction,
            k.max_time_s * 1e6
        );
        let secs = brittle_ensemble::estimate::hammer_seconds(&k.scene(false));
        println!("  estimated at most {} a run on one core (to the time limit, at {:.0e} bond-steps/s; a crack that crosses the ligament stops it sooner)", human_seconds(secs), brittle_ensemble::estimate::BOND_STEPS_PER_S);
        let sweep = brittle_ensemble::sweep::Sweep::from_table(&k.sweep, &p).map_err(|e| Failure::input(e.to_string()))?;
        if !sweep.is_empty() {
            for i in 0..sweep.len() {
                k.at(i, &p).map_err(|e| Failure::input(e.to_string()))?;
            }
            println!("  sweep: {} hammer runs over {}", sweep.len(), sweep.names().join(" × "));
        }
    } else if study_cmd::kind_is(&text, "specimen") {
        let s = brittle_ensemble::specimen_file::SpecimenStudy::parse(&text, &p).map_err(|e| Failure::input(e.to_string()))?;
        let runs = s.plan(&p, false).map_err(|e| Failure::input(e.to_string()))?;
        let quick = s.quick().plan(&p, true).map_err(|e| Failure::input(e.to_string()))?;
        let axes = s.axes(&p).map_err(|e| Failure::input(e.to_string()))?;
        // A level of a named key runs all its realisations; node jitter runs its regular grid once.
        let levels = match s.level_key() {
            Some(k) => format!("{} levels of {k}, {} realisations each", s.levels.len(), s.realisations),
            None => format!("{} levels, {} realisations each, level 0 once", s.levels.len(), s.realisations),
        };
        let sweep = if axes.is_empty() { String::new() } else { format!("{} over {} × ", plural(axes.len(), "sweep point"), axes.names().join(" × ")) };
        println!("{p}: specimen study of {} — {} ({sweep}{levels}), seed {}; --quick: {}", s.specimen, plural(runs.len(), "run"), s.seed, plural(quick.len(), "run"));
        // The specimen as its file gives it stands for every run (a sweep may change its size).
        let sp = std::path::Path::new(&p).parent().unwrap_or(std::path::Path::new(".")).join(&s.specimen);
        let spp = sp.display().to_string();
        let stext = std::fs::read_to_string(&sp).map_err(|e| Failure::input(format!("{p}: specimen: {spp}: {e}")))?;
        let per_run = specimen_cmd::estimated_seconds(&stext, &spp)?;
        let threads = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
        println!("  estimated {} on {threads} threads ({} a run, at {:.0e} bond-steps/s per core to its time limit: a rough guess; a run that stops early takes less)", human_seconds(per_run * runs.len() as f64 / threads as f64), human_seconds(per_run), brittle_ensemble::estimate::BOND_STEPS_PER_S);
    } else if study_cmd::kind_is(&text, "kalthoff-winkler") {
        let s = brittle_ensemble::kalthoff_file::KalthoffStudy::parse(&text, &p).map_err(|e| Failure::input(e.to_string()))?;
        let runs = s.plan(&p).map_err(|e| Failure::input(e.to_string()))?;
        let quick = s.quick().plan(&p).map_err(|e| Failure::input(e.to_string()))?;
        let lattices: Vec<&str> = s.lattices.iter().map(|k| k.name()).collect();
        println!("{p}: Kalthoff–Winkler study — {} ({} lattices × {} levels, {} realisations each, level 0 once), seed {}; --quick: {}", plural(runs.len(), "plate"), lattices.join(" and "), s.levels.len(), s.realisations, s.seed, plural(quick.len(), "plate"));
        // Each lattice's regular plate stands for its realisations (the same bonds and steps).
        let mut secs = 0.0;
        for run in &runs {
            let b = run.keys.build(&p, None).map_err(|e| Failure::input(e.to_string()))?;
            secs += brittle_ensemble::estimate::kalthoff_seconds(&b.scene);
        }
        let threads = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
        println!("  estimated {} on {threads} threads (at {:.0e} bond-steps/s per core, to each plate's time limit: a rough guess)", human_seconds(secs / threads as f64), brittle_ensemble::estimate::BOND_STEPS_PER_S);
    } else if is_study {
        let study = Study::parse(&text, &p).map_err(|e| Failure::input(e.to_string()))?;
        let plan = study.plan(&p).map_err(|e| Failure::input(e.to_string()))?;
        let work: f64 = plan.runs.iter().map(|r| r.cost).sum();
        println!(
            "{p}: study {} — {} ({}{} levels × {} realisations × {} crack lengths, level 0 once), {} lattice, seed {}, relative work {:.3e} bond-cracks",
            study.name,
            plural(plan.runs.len(), "run"),
            if plan.sweep.is_empty() { String::new() } else { format!("{} sweep points × ", plan.sweep.len()) },
            study.levels.len(),
            if let Some(a) = plan.adaptive { format!("{}…{} adaptive", a.min_realisations, a.max_realisations) } else { study.realisations.to_string() },
            study.cracks.len(),
            study.scene.lattice,
            study.seed,
            work
        );
        if !plan.sweep.is_empty() {
            let axes: Vec<String> = plan.sweep.axes.iter().map(|(k, v)| format!("{k} ({} values)", v.len())).collect();
            println!("  sweep: {} points over {}", plan.sweep.len(), axes.join(" × "));
        }
        let threads = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
        let secs = brittle_ensemble::estimate::plan_seconds(&plan, &p, threads).map_err(|e| Failure::input(e.to_string()))?;
        println!(
            "  estimated {} on {threads} threads (at {:.0e} bond-steps/s per core, fronts at {}·c2: a rough guess; slow and arrested cracks take longer)",
            human_seconds(secs),
            brittle_ensemble::estimate::BOND_STEPS_PER_S,
            brittle_ensemble::estimate::ASSUMED_SPEED_OVER_C2
        );
        if let Some(a) = plan.adaptive {
            adaptive_check(&study, &plan, &a, threads, secs);
        }
        let q = study.quick().plan(&p).map_err(|e| Failure::input(e.to_string()))?;
        println!("  --quick: {}", plural(q.runs.len(), "run"));
    } else if scene_kind(&text, &p)? == SceneKind::Specimen {
        return specimen_cmd::check(&text, &p);
    } else if scene_kind(&text, &p)? == SceneKind::KalthoffWinkler {
        let keys = brittle_ensemble::kalthoff_file::KalthoffKeys::parse(&text, &p).map_err(|e| Failure::input(e.to_string()))?;
        let b = keys.build(&p, None).map_err(|e| Failure::input(e.to_string()))?;
        let n = &b.scene.notches;
        println!(
            "{p}: scene kalthoff-winkler on a {} grid, {} nodes, {} walls, notch tips at x = {:.1} mm, {} struck nodes, realised perturbation {:.4}",
            keys.lattice.name(),
            b.scene.grid.len(),
            b.scene.grid.walls.len(),
            n.tip_x_m[0] * 1e3,
            n.struck.len(),
            b.mean_displacement
        );
        println!("  estimated {} on one core (at {:.0e} bond-steps/s, {:.0} µs simulated: a rough guess)", human_seconds(brittle_ensemble::estimate::kalthoff_seconds(&b.scene)), brittle_ensemble::estimate::BOND_STEPS_PER_S, b.scene.max_time_s * 1e6);
    } else {
        let keys = SceneKeys::parse(&text, &p).map_err(|e| Failure::input(e.to_string()))?;
        let b = keys.build(&p, None).map_err(|e| Failure::input(e.to_string()))?;
        let lat = brittle_core::strip::build_lattice(&b.scene, &b.scene.grid).map_err(|e| Failure::input(core_error_line(&p, &keys, &e)))?;
        // The run's own Δt_crit: of its uncut strip (see brittle_core::stability), not of `lat`.
        let dt_crit = brittle_core::strip::run_critical_time_step(&b.scene).map_err(|e| Failure::input(core_error_line(&p, &keys, &e)))?;
        let dt = brittle_core::pipeline::choose_time_step(b.scene.time_step, dt_crit).map_err(|e| Failure::input(core_error_line(&p, &keys, &e)))?;
        println!(
            "{p}: scene {} on a {} lattice, {} particles, {} bonds, a0 = {:.2} mm, dt = {:.3e} s (dt_crit {:.3e} s), damping {:.3e} 1/s, realised perturbation {:.4}",
            keys.scene,
            keys.lattice,
            lat.particles(),
            lat.bonds(),
            lat.a0_m * 1e3,
            dt,
            dt_crit,
            b.scene.damping_rate_per_s,
            b.mean_displacement
        );
        let secs = brittle_ensemble::estimate::run_seconds(&keys, &p).map_err(|e| Failure::input(e.to_string()))?;
        println!(
            "  estimated {} on one core (at {:.0e} bond-steps/s, the front at {}·c2: a rough guess; slow and arrested cracks take longer)",
            human_seconds(secs),
            brittle_ensemble::estimate::BOND_STEPS_PER_S,
            brittle_ensemble::estimate::ASSUMED_SPEED_OVER_C2
        );
    }
    Ok(0)
}

/// `n` with `word`, plural unless `n` is 1: "1 run", "24 runs".
pub fn plural(n: usize, word: &str) -> String {
    if n == 1 {
        format!("1 {word}")
    } else {
        format!("{n} {word}s")
    }
}
