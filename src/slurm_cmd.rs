//! `brittle slurm NAME --tasks N`: an sbatch array script (one shard per task, each with the
//! threads Slurm gives it) and a merge job chained with `--dependency=afterok`, written into
//! `OUT/slurm/`; with `--submit`, both are submitted and their job ids printed.
//!
//! The scripts carry absolute paths (the program, the study file, the output folder and the
//! working directory), because array tasks may start in another folder.

use crate::Failure;
use std::path::{Path, PathBuf};

/// What `brittle slurm` was asked for.
pub struct SlurmArgs {
    pub name: String,
    pub tasks: usize,
    pub out: Option<PathBuf>,
    pub partition: Option<String>,
    pub time: Option<String>,
    pub cpus_per_task: usize,
    pub quick: bool,
    pub submit: bool,
}

fn abs(p: &Path) -> PathBuf {
    std::fs::canonicalize(p).unwrap_or_else(|_| std::env::current_dir().map(|d| d.join(p)).unwrap_or_else(|_| p.to_path_buf()))
}

/// Single-quote for sh.
fn q(s: &Path) -> String {
    format!("'{}'", s.display().to_string().replace('\'', r"'\''"))
}

fn header(job: &str, log: &Path, a: &SlurmArgs) -> String {
    let mut h = format!("#!/bin/bash\n#SBATCH --job-name={job}\n#SBATCH --output={}\n", log.display());
    if let Some(p) = &a.partition {
        h.push_str(&format!("#SBATCH --partition={p}\n"));
    }
    if let Some(t) = &a.time {
        h.push_str(&format!("#SBATCH --time={t}\n"));
    }
    h
}

/// The study's output name, its number of runs (an adaptive study's: its pilot round's) and
/// whether it is adaptive (a strip study or a specimen study).
fn planned(text: &str, p: &str, quick: bool) -> Result<(String, usize, bool), Failure> {
    let input = |e: brittle_ensemble::EnsembleError| Failure::input(e.to_string());
    if crate::study_cmd::kind_is(text, "specimen") {
        let base = brittle_ensemble::specimen_file::SpecimenStudy::parse(text, p).map_err(input)?;
        let st = if quick { base.quick() } else { base };
        let (def, sp) = st.base(p, quick).map_err(input)?;
        let stem = Path::new(p).file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "specimen".into());
        return Ok((if quick { format!("{stem}-quick") } else { stem }, st.plan_of(&def, &sp, p).map_err(input)?.len(), false));
    }
    let mut study = brittle_ensemble::study::Study::parse(text, p).map_err(input)?;
    if quick {
        study = study.quick();
    }
    let plan = study.plan(p).map_err(input)?;
    Ok((study.name.clone(), plan.runs.len(), plan.adaptive.is_some()))
}

/// Write (and with `--submit`, submit) the array and merge jobs. An adaptive study runs one
/// array per round: its merge job decides the next round and, while `adaptive.json` names open
/// cells, submits the array again with itself chained after it.
pub fn slurm(a: &SlurmArgs) -> Result<u8, Failure> {
    let (path, text) = crate::study_cmd::study_file(&a.name)?;
    let p = path.display().to_string();
    let (name, runs, adaptive) = planned(&text, &p, a.quick)?;
    if a.tasks > runs {
        return Err(Failure::input(format!("--tasks: {} tasks for {runs} runs would leave some tasks empty", a.tasks)));
    }
    let out = crate::study_cmd::output_dir(a.out.clone(), &name)?;
    let (out, study_file, work) = (abs(&out), abs(&path), abs(Path::new(".")));
    let exe = std::env::current_exe().map_err(|e| Failure { code: 1, message: format!("cannot find this program's path: {e}") })?;
    let sdir = out.join("slurm");
    std::fs::create_dir_all(&sdir).map_err(|e| Failure::input(format!("{}: {e}", sdir.display())))?;
    let quick = if a.quick { " --quick" } else { "" };
    let mut array = header(&format!("brittle-{}", name), &sdir.join("task-%a.out"), a);
    array.push_str(&format!("#SBATCH --array=0-{}\n#SBATCH --cpus-per-task={}\n", a.tasks - 1, a.cpus_per_task));
    array.push_str(&format!(
        "cd {}\nexec {} study {} --out {}{quick} --shard $((SLURM_ARRAY_TASK_ID + 1))/{} --threads \"${{SLURM_CPUS_PER_TASK:-1}}\"\n",
        q(&work),
        q(&exe),
        q(&study_file),
        q(&out),
        a.tasks
    ));
    let mut merge = header(&format!("brittle-{}-merge", name), &sdir.join("merge.out"), a);
    let (ap, mp) = (sdir.join("array.sbatch"), sdir.join("merge.sbatch"));
    if adaptive {
        merge.push_str(&format!(
            "cd {}\n{} merge {} || exit $?\n# Another round while any cell is open: the array again, this merge after it.\nif ! grep -q '\"open_cells\": 0' {}; then\n  jid=$(sbatch --parsable {}) && sbatch --dependency=afterok:${{jid%%;*}} {}\nfi\n",
            q(&work),
            q(&exe),
            q(&out),
            q(&out.join("adaptive.json")),
            q(&ap),
            q(&mp)
        ));
    } else {
        merge.push_str(&format!("cd {}\nexec {} merge {}\n", q(&work), q(&exe), q(&out)));
    }
    let fail = |e: brittle_report::ReportError| Failure { code: 1, message: e.to_string() };
    brittle_report::write_atomic(&ap, array.as_bytes()).map_err(fail)?;
    brittle_report::write_atomic(&mp, merge.as_bytes()).map_err(fail)?;
    if !a.submit {
        let rounds = if adaptive { " (adaptive: the first round; each merge decides and submits the next)" } else { "" };
        println!("{}: {} runs in {} tasks{rounds} → {} and {}; submit with: jid=$(sbatch --parsable {}) && sbatch --dependency=afterok:$jid {}", name, runs, a.tasks, ap.display(), mp.display(), ap.display(), mp.display());
        return Ok(0);
    }
    let sbatch = |args: &[&str]| -> Result<String, Failure> {
        let o = std::process::Command::new("sbatch").arg("--parsable").args(args).output().map_err(|e| Failure::input(format!("sbatch: cannot run it ({e}); is Slurm installed here?")))?;
        if !o.status.success() {
            return Err(Failure { code: 1, message: format!("sbatch: {}", String::from_utf8_lossy(&o.stderr).trim()) });
        }
        // --parsable prints "jobid" or "jobid;cluster".
        Ok(String::from_utf8_lossy(&o.stdout).trim().split(';').next().unwrap_or_default().to_string())
    };
    let array_id = sbatch(&[&ap.display().to_string()])?;
    let merge_id = sbatch(&[&format!("--dependency=afterok:{array_id}"), &mp.display().to_string()])?;
    println!("{}: array job {array_id} ({} tasks), merge job {merge_id} after it → {}", name, a.tasks, out.display());
    Ok(0)
}
