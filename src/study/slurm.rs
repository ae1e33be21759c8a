//! A study on a Slurm cluster: `kerf study FILE --slurm DIR` writes a job-array script
//! (one unfinished case per array task, each running `kerf study FILE --case K` into the
//! study's results folder), a merge job (`--report`) and a submit script that queues the
//! merge after the array. Every task writes only its own case's results file, so tasks on
//! any nodes share one results folder, and a case run there equals the same case run
//! locally bit for bit (the step loops give the same bits for any thread count).

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::runner::{StudyOptions, finished, left_to_twin};
use super::{Case, StudyFile};
use crate::error::KerfError;
use crate::scene::schema::Channel;
use crate::sim::{OutputTarget, SimOptions, Simulation};

/// What `--slurm` was asked for.
#[derive(Clone, Debug)]
pub struct SlurmRequest {
    /// Where the scripts and the task logs go.
    pub dir: PathBuf,
    /// Threads per case (`--cpus-per-task`).
    pub threads: usize,
    /// Time limit per task (minutes); `None`: estimated.
    pub time_minutes: Option<u64>,
    /// Memory per task (MiB); `None`: estimated.
    pub memory_mib: Option<u64>,
    /// Further `#SBATCH` options, as given.
    pub options: Vec<String>,
    /// The `--set` settings, passed on to every task as given.
    pub set: Vec<String>,
}

/// What one case is expected to need.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CaseNeeds {
    /// Resident memory (bytes): `kerf check`'s estimate.
    pub memory_bytes: u64,
    /// Steps to the case's end time, from the step size of the first steps.
    pub steps: u64,
    /// Wall seconds a step took here over the sampled steps.
    pub seconds_per_step: f64,
}

/// Steps timed for the estimate (after the first, which builds the neighbour grid's
/// allocations).
const SAMPLED_STEPS: u64 = 3;

/// Sets up `case` on `threads` threads, takes `SAMPLED_STEPS` steps and reads what the
/// whole run will need.
pub fn estimate(study: &StudyFile, case: &Case, threads: usize) -> Result<CaseNeeds, KerfError> {
    let mut file = super::runner::case_scene(study, case)?;
    file.scene.output.channels = vec![Channel::Stats];
    let end_time = file.scene.time.end_time;
    let mut sim = Simulation::with_options(
        file,
        SimOptions {
            threads: Some(threads),
            output: OutputTarget::Disabled,
        },
    )?;
    let memory_bytes = sim.memory_estimate();
    sim.step()?;
    let t = Instant::now();
    for _ in 0..SAMPLED_STEPS {
        sim.step()?;
    }
    let seconds_per_step = t.elapsed().as_secs_f64() / SAMPLED_STEPS as f64;
    let clock = sim.clock();
    let dt = clock.time_s / clock.step.max(1) as f64;
    let steps = if dt > 0.0 {
        (end_time / dt).ceil() as u64
    } else {
        0
    };
    Ok(CaseNeeds {
        memory_bytes,
        steps,
        seconds_per_step,
    })
}

/// The time limit asked for a task (minutes): twice the sampled rate over every step (the
/// first steps have no contact and no erosion, and the cluster's cores may be slower than
/// this machine's), plus ten minutes for set-up and writing.
pub fn time_limit_minutes(needs: &CaseNeeds) -> u64 {
    let seconds = 2.0 * needs.seconds_per_step * needs.steps as f64;
    (seconds / 60.0).ceil() as u64 + 10
}

/// The memory asked for a task (MiB): the estimate plus a quarter (allocator slack, the
/// recorder's buffers) plus 256 MiB for the program itself.
pub fn memory_limit_mib(needs: &CaseNeeds) -> u64 {
    let mib = needs.memory_bytes as f64 * 1.25 / (1024.0 * 1024.0);
    mib.ceil() as u64 + 256
}

/// `1-3,5,7-9`: Slurm's `--array` list for sorted case numbers.
pub fn array_list(indices: &[usize]) -> String {
    let mut parts = Vec::new();
    let mut i = 0;
    while i < indices.len() {
        let start = indices[i];
        let mut end = start;
        while i + 1 < indices.len() && indices[i + 1] == end + 1 {
            i += 1;
            end = indices[i];
        }
        parts.push(if end > start {
            format!("{start}-{end}")
        } else {
            start.to_string()
        });
        i += 1;
    }
    parts.join(",")
}

/// A word for a POSIX shell: single-quoted unless it is plainly safe.
pub fn shell_word(word: &str) -> String {
    let plain = !word.is_empty()
        && word
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c));
    if plain {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', r"'\''"))
    }
}

fn absolute(path: &Path) -> Result<PathBuf, KerfError> {
    std::path::absolute(path).map_err(|e| KerfError::io(path.to_path_buf(), e))
}

fn write_file(path: &Path, text: &str, executable: bool) -> Result<(), KerfError> {
    let io = |e: std::io::Error| KerfError::io(path.to_path_buf(), e);
    std::fs::write(path, text).map_err(io)?;
    #[cfg(unix)]
    if executable {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755)).map_err(io)?;
    }
    #[cfg(not(unix))]
    let _ = executable;
    Ok(())
}

/// Writes `study.sbatch` (the array), `merge.sbatch` (table and charts once the array has
/// ended) and `submit.sh` (queues both) into the request's folder. Returns the number of
/// array tasks (0: everything has finished; no scripts are written).
pub fn write_job(
    study: &StudyFile,
    opts: &StudyOptions,
    request: &SlurmRequest,
) -> Result<usize, KerfError> {
    let pending: Vec<&Case> = study
        .cases
        .iter()
        .filter(|c| finished(opts, c).is_none() && !left_to_twin(study, opts, c))
        .collect();
    if pending.is_empty() {
        println!(
            "study '{}': all {} cases have finished in {}; nothing to submit (kerf study {} --report writes the table)",
            study.study.name,
            study.cases.len(),
            opts.dir.display(),
            study.path.display()
        );
        return Ok(0);
    }
    let (time_minutes, memory_mib) = match (request.time_minutes, request.memory_mib) {
        (Some(t), Some(m)) => (t, m),
        (t, m) => {
            // The largest need over the pending cases: one limit serves the whole array.
            let mut worst_time = 0;
            let mut worst_memory = 0;
            for (n, case) in pending.iter().enumerate() {
                let needs = estimate(study, case, request.threads)?;
                println!(
                    "estimating [{}/{}] {}: about {} steps at {:.3} s, {} MiB",
                    n + 1,
                    pending.len(),
                    case.id,
                    needs.steps,
                    needs.seconds_per_step,
                    memory_limit_mib(&needs)
                );
                worst_time = worst_time.max(time_limit_minutes(&needs));
                worst_memory = worst_memory.max(memory_limit_mib(&needs));
            }
            (t.unwrap_or(worst_time), m.unwrap_or(worst_memory))
        }
    };
    let dir = absolute(&request.dir)?;
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).map_err(|e| KerfError::io(logs.clone(), e))?;
    std::fs::create_dir_all(&opts.dir).map_err(|e| KerfError::io(opts.dir.clone(), e))?;
    let exe = std::env::current_exe().map_err(|e| {
        KerfError::io_in("cannot find this program's path", PathBuf::from("kerf"), e)
    })?;
    let workdir = absolute(Path::new("."))?;
    let study_path = absolute(&study.path)?;
    let out = absolute(&opts.dir)?;
    let word = |p: &Path| shell_word(&p.to_string_lossy());
    let mut common = format!(
        "{} study {} --out {}",
        word(&exe),
        word(&study_path),
        word(&out)
    );
    for s in &request.set {
        common.push_str(&format!(" --set {}", shell_word(s)));
    }
    if opts.keep_stale_physics {
        common.push_str(" --keep-stale-physics");
    }
    let indices: Vec<usize> = pending.iter().map(|c| c.index).collect();
    let name = format!("kerf-{}", study.study.name);
    let extra: String = request
        .options
        .iter()
        .map(|o| format!("#SBATCH {o}\n"))
        .collect();
    let header = format!(
        "#!/bin/bash\n\
         # Written by `kerf study {} --slurm {}` (kerf {}).\n\
         # Submit with {}/submit.sh; see docs/cluster.md.\n",
        study.path.display(),
        request.dir.display(),
        crate::KERF_VERSION,
        dir.display()
    );
    let array = format!(
        "{header}\
         # One array task per unfinished case ({} of {}); the task id is the case's number in --list.\n\
         #SBATCH --job-name={name}\n\
         #SBATCH --array={}\n\
         #SBATCH --ntasks=1\n\
         #SBATCH --cpus-per-task={}\n\
         #SBATCH --mem={memory_mib}M\n\
         #SBATCH --time={time_minutes}\n\
         #SBATCH --output={}/case_%a.out\n\
         {extra}\
         set -euo pipefail\n\
         cd {}\n\
         exec {common} --threads {} --case \"$SLURM_ARRAY_TASK_ID\"\n",
        pending.len(),
        study.cases.len(),
        array_list(&indices),
        request.threads,
        logs.display(),
        word(&workdir),
        request.threads,
    );
    let merge = format!(
        "{header}\
         # The table and the charts from every finished case, once the array has ended.\n\
         #SBATCH --job-name={name}-merge\n\
         #SBATCH --ntasks=1\n\
         #SBATCH --cpus-per-task=1\n\
         #SBATCH --mem=512M\n\
         #SBATCH --time=10\n\
         #SBATCH --output={}/merge.out\n\
         {extra}\
         set -euo pipefail\n\
         cd {}\n\
         exec {common} --report\n",
        logs.display(),
        word(&workdir),
    );
    let submit = format!(
        "#!/bin/sh\n\
         # Queues the case array, then the merge to run after it (whatever the cases' ends).\n\
         set -e\n\
         array=$(sbatch --parsable {})\n\
         array=${{array%%;*}}\n\
         merge=$(sbatch --parsable --dependency=afterany:\"$array\" {})\n\
         echo \"array job $array ({} cases), merge job ${{merge%%;*}}; results in {}\"\n",
        word(&dir.join("study.sbatch")),
        word(&dir.join("merge.sbatch")),
        pending.len(),
        out.display()
    );
    write_file(&dir.join("study.sbatch"), &array, true)?;
    write_file(&dir.join("merge.sbatch"), &merge, true)?;
    write_file(&dir.join("submit.sh"), &submit, true)?;
    println!(
        "slurm: {} case(s) as array {} ({} thread(s), {} MiB, {} min each); scripts in {}; submit with {}",
        pending.len(),
        array_list(&indices),
        request.threads,
        memory_mib,
        time_minutes,
        dir.display(),
        dir.join("submit.sh").display()
    );
    Ok(pending.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_lists_collapse_runs() {
        assert_eq!(array_list(&[1, 2, 3, 5, 7, 8, 9, 12]), "1-3,5,7-9,12");
        assert_eq!(array_list(&[4]), "4");
        assert_eq!(array_list(&[]), "");
    }

    #[test]
    fn shell_words_are_quoted_when_needed() {
        assert_eq!(shell_word("/a/b.ron"), "/a/b.ron");
        assert_eq!(shell_word("ResolutionScale(1.5)"), "'ResolutionScale(1.5)'");
        assert_eq!(shell_word("it's"), r"'it'\''s'");
        assert_eq!(shell_word(""), "''");
    }

    #[test]
    fn limits_grow_with_the_need() {
        let needs = CaseNeeds {
            memory_bytes: 1 << 30,
            steps: 3000,
            seconds_per_step: 0.2,
        };
        // 2 x 600 s = 20 min, plus 10.
        assert_eq!(time_limit_minutes(&needs), 30);
        assert_eq!(memory_limit_mib(&needs), 1280 + 256);
    }
}
