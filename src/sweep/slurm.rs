//! Slurm: a job array over the plan (one `amr sweep FILE --job $SLURM_ARRAY_TASK_ID`
//! per task, one CPU each) and a collect job that runs after the whole array
//! succeeded, with time and memory limits from a job measured on this machine.

use super::jobs::job_scenario;
use super::{file_name, Sweep};
use crate::error::{Error, Result};
use crate::kinds::run_scenario;
use crate::run::RunOptions;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What one job costs here, measured.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JobCost {
    /// Wall seconds of a whole job at the sweep's budget (one thread).
    pub seconds: f64,
    /// Peak resident memory of the measuring process, bytes.
    pub peak_bytes: u64,
}

/// Peak resident set size of this process (Linux `VmHWM`), if known.
fn peak_rss() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Times the first job of every cell at 1 and at 3 epochs (one thread, in a scratch
/// folder) and extrapolates to the sweep's epochs; returns the costliest cell's job.
pub fn measure(sweep: &Sweep, scratch: &Path) -> Result<JobCost> {
    let jobs = sweep.jobs();
    let mut worst: f64 = 0.0;
    for (ci, cell) in sweep.cells.iter().enumerate() {
        let Some(job) = jobs.iter().find(|j| j.cell == ci) else {
            continue;
        };
        let mut times = [0.0f64; 2];
        for (k, epochs) in [1usize, 3].into_iter().enumerate() {
            let dir = scratch.join(format!("probe-{ci}-{epochs}"));
            let mut s = job_scenario(sweep, &dir, job);
            s.train.epochs = epochs;
            s.checkpoints = dir.join("checkpoints");
            let started = Instant::now();
            run_scenario(
                &s,
                &RunOptions {
                    verbosity: crate::run::Verbosity::Silent,
                    threads: 1,
                    ..RunOptions::default()
                },
            )?;
            times[k] = started.elapsed().as_secs_f64();
            let _ = std::fs::remove_dir_all(&dir);
        }
        let per_epoch = ((times[1] - times[0]) / 2.0).max(0.0);
        let fixed = (times[0] - per_epoch).max(0.0);
        worst = worst.max(fixed + per_epoch * cell.scenario.train.epochs as f64);
    }
    Ok(JobCost {
        seconds: worst,
        peak_bytes: peak_rss().unwrap_or(1 << 30),
    })
}

/// `HH:MM:SS` for Slurm's `--time`.
pub fn slurm_time(seconds: f64) -> String {
    let s = seconds.ceil().max(60.0) as u64;
    format!("{:02}:{:02}:{:02}", s / 3600, (s / 60) % 60, s % 60)
}

/// The limits a task asks for: twice the measured time plus 10 minutes (cluster
/// nodes may be slower and busier than this machine), twice the measured memory, at
/// least 1 GiB.
pub fn limits(cost: &JobCost) -> (String, u64) {
    let time = slurm_time(2.0 * cost.seconds + 600.0);
    let mem_mb = (2 * cost.peak_bytes / (1 << 20)).max(1024);
    (time, mem_mb)
}

/// The three files: `array.sbatch`, `collect.sbatch` and `submit.sh`, in `OUT/slurm/`.
pub struct Scripts {
    /// The job array over the plan.
    pub array: PathBuf,
    /// The collect job.
    pub collect: PathBuf,
    /// Submits both, the collect job after the array succeeded.
    pub submit: PathBuf,
}

fn quote(p: &Path) -> String {
    format!("'{}'", p.display().to_string().replace('\'', "'\\''"))
}

/// Writes the scripts for `sweep` with outputs in `out`, run from `workdir` with the
/// binary `amr`.
pub fn write_scripts(
    sweep: &Sweep,
    out: &Path,
    workdir: &Path,
    amr: &Path,
    cost: &JobCost,
) -> Result<Scripts> {
    let dir = out.join("slurm");
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).map_err(|source| Error::Io {
        path: logs.clone(),
        source,
    })?;
    let n = sweep.jobs().len();
    let (time, mem_mb) = limits(cost);
    let name = file_name(&sweep.name);
    let common = format!("cd {}\n", quote(workdir));
    let array = format!(
        "#!/bin/bash\n\
         # {n} jobs of sweep {name}; measured here: {:.0} s and {} MiB per job (limits: twice that, +10 min).\n\
         #SBATCH --job-name=amr-{name}\n\
         #SBATCH --array=0-{}\n\
         #SBATCH --cpus-per-task=1\n\
         #SBATCH --time={time}\n\
         #SBATCH --mem={mem_mb}M\n\
         #SBATCH --output={}/job-%a.log\n\
         {common}exec {} sweep {} --out {} --job \"$SLURM_ARRAY_TASK_ID\" --threads 1 --quiet\n",
        cost.seconds,
        cost.peak_bytes / (1 << 20),
        n - 1,
        logs.display(),
        quote(amr),
        quote(&sweep.source),
        quote(out),
    );
    let collect = format!(
        "#!/bin/bash\n\
         # Merges the shards of sweep {name} into its CSV and recording.\n\
         #SBATCH --job-name=amr-{name}-collect\n\
         #SBATCH --cpus-per-task=1\n\
         #SBATCH --time=00:30:00\n\
         #SBATCH --mem={mem_mb}M\n\
         #SBATCH --output={}/collect.log\n\
         {common}exec {} sweep {} --out {} --collect\n",
        logs.display(),
        quote(amr),
        quote(&sweep.source),
        quote(out),
    );
    let paths = Scripts {
        array: dir.join("array.sbatch"),
        collect: dir.join("collect.sbatch"),
        submit: dir.join("submit.sh"),
    };
    let submit = format!(
        "#!/bin/sh\n\
         # Submits the job array, then the collect job to run once every task succeeded.\n\
         set -e\n\
         array=$(sbatch --parsable {})\n\
         collect=$(sbatch --parsable --dependency=afterok:\"${{array%%;*}}\" {})\n\
         echo \"array job $array, collect job $collect\"\n",
        quote(&paths.array),
        quote(&paths.collect),
    );
    for (p, text) in [
        (&paths.array, array),
        (&paths.collect, collect),
        (&paths.submit, submit),
    ] {
        std::fs::write(p, text).map_err(|source| Error::Io {
            path: p.clone(),
            source,
        })?;
    }
    Ok(paths)
}
