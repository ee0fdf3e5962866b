//! `ricochet batch --slurm`: a batch as one Slurm job array, one task per shard, and a report job
//! that runs after the whole array (`--dependency=afterany`, so failed or cancelled tasks do not
//! hold it back).
//!
//! Task t (from 0) of an array of N runs `ricochet batch ROOT --out DIR --shard (t+1)/N`: the
//! shards cover the tree once ([`super::Shard`]), each recording writes only its own folder, and
//! the report job merges them. Submitting again submits only the tasks whose shard still has work
//! (a recording without a finished, unchanged, successful record), so a cancelled task is redone
//! and a finished one is not.
//!
//! The scripts and the logs go to `DIR/slurm/`; `sbatch` is called without a shell, so paths with
//! spaces need no care, and the scripts quote every path they hold.

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// The folder of the output directory that holds the job scripts and the logs.
pub const SLURM_DIR: &str = "slurm";

/// Which array tasks a submission runs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Plan {
    /// N: the array's size, so task t analyses shard t+1 of N.
    pub tasks: usize,
    /// The tasks (from 0) whose shard has a recording to analyse, ascending.
    pub pending: Vec<usize>,
}

/// The array for recordings in path order, `needs_work[k]` saying whether recording k has to be
/// analysed, with at most `per_task` recordings per task.
pub fn plan(needs_work: &[bool], per_task: usize) -> Result<Plan> {
    if per_task == 0 {
        return Err(Error::invalid(
            "per-task",
            0,
            "at least 1 recording per task",
        ));
    }
    let tasks = needs_work.len().div_ceil(per_task).max(1);
    let pending = (0..tasks)
        .filter(|&t| {
            needs_work
                .iter()
                .enumerate()
                .any(|(k, &work)| work && k % tasks == t)
        })
        .collect();
    Ok(Plan { tasks, pending })
}

/// Slurm's `--array` list for these task ids: runs of consecutive ids as ranges, `0-2,5,7-8`.
pub fn array_spec(ids: &[usize]) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut k = 0;
    while k < ids.len() {
        let start = ids[k];
        while k + 1 < ids.len() && ids[k + 1] == ids[k] + 1 {
            k += 1;
        }
        parts.push(if ids[k] == start {
            start.to_string()
        } else {
            format!("{start}-{}", ids[k])
        });
        k += 1;
    }
    parts.join(",")
}

/// What the job scripts run.
#[derive(Debug, Clone)]
pub struct Job {
    /// The ricochet the tasks run (this one: it must be reachable from the compute nodes).
    pub exe: PathBuf,
    pub root: PathBuf,
    pub out: PathBuf,
    /// Recordings analysed at once in a task; `None`: the task's CPUs (`SLURM_CPUS_PER_TASK`, else 1).
    pub jobs: Option<usize>,
    pub force: bool,
}

fn quote(p: &Path) -> Result<String> {
    let text = p.to_str().ok_or_else(|| {
        Error::invalid(
            "path",
            p.display(),
            "a path in UTF-8 (the job script holds it)",
        )
    })?;
    shlex::try_quote(text)
        .map(|q| q.into_owned())
        .map_err(|_| Error::invalid("path", p.display(), "a path without a NUL byte"))
}

/// The array task's script: shard `SLURM_ARRAY_TASK_ID + 1` of `tasks`.
pub fn task_script(job: &Job, tasks: usize) -> Result<String> {
    let jobs = job.jobs.map_or_else(
        || "\"${SLURM_CPUS_PER_TASK:-1}\"".to_string(),
        |n| n.to_string(),
    );
    Ok(format!(
        "#!/bin/bash\n\
         # Written by `ricochet batch --slurm`: array task t analyses shard t+1 of {tasks}.\n\
         exec {exe} batch {root} --out {out} --shard \"$((SLURM_ARRAY_TASK_ID + 1))/{tasks}\" --jobs {jobs}{force}\n",
        exe = quote(&job.exe)?,
        root = quote(&job.root)?,
        out = quote(&job.out)?,
        force = if job.force { " --force" } else { "" },
    ))
}

/// The report job's script: the merged tables and figures of every shard.
pub fn report_script(job: &Job) -> Result<String> {
    Ok(format!(
        "#!/bin/bash\n\
         # Written by `ricochet batch --slurm`: the report of the batch, after its array.\n\
         exec {exe} report {out}\n",
        exe = quote(&job.exe)?,
        out = quote(&job.out)?,
    ))
}

/// The job id `sbatch --parsable` prints (`123` or `123;cluster`).
pub fn parse_job_id(stdout: &str) -> Option<u64> {
    stdout
        .trim()
        .split(';')
        .next()
        .and_then(|id| id.trim().parse().ok())
}

/// `sbatch` options ricochet sets itself, which the user's options must not replace.
const OWN_OPTIONS: [&str; 3] = ["--array", "--dependency", "--parsable"];

/// Checks the options passed through to `sbatch` (`--partition`, `--time`, `--mem`, `--account`…).
pub fn check_sbatch_args(args: &[String]) -> Result<()> {
    for a in args {
        let name = a.split('=').next().unwrap_or(a);
        if OWN_OPTIONS.contains(&name) || name == "-a" || name == "-d" {
            return Err(Error::invalid(
                "sbatch option",
                a,
                "ricochet sets --array and --dependency itself; pass options such as --partition, --time, --mem or --account",
            ));
        }
    }
    Ok(())
}

/// The two jobs submitted.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Submitted {
    pub array_job: u64,
    pub report_job: u64,
    /// The `--array` list.
    pub array: String,
}

/// Writes the scripts into `DIR/slurm/` and submits the array's pending tasks and the report job.
pub fn submit(job: &Job, plan: &Plan, sbatch_args: &[String]) -> Result<Submitted> {
    check_sbatch_args(sbatch_args)?;
    let dir = job.out.join(SLURM_DIR);
    crate::report::ensure_dir(&dir)?;
    let task = dir.join("batch-array.sh");
    let report = dir.join("report.sh");
    write_script(&task, &task_script(job, plan.tasks)?)?;
    write_script(&report, &report_script(job)?)?;
    let array = array_spec(&plan.pending);
    let array_job = sbatch(
        &[
            format!("--array={array}"),
            "--job-name=ricochet-batch".into(),
            format!("--output={}", dir.join("slurm-%A_%a.out").display()),
        ],
        sbatch_args,
        &task,
    )?;
    let report_job = sbatch(
        &[
            format!("--dependency=afterany:{array_job}"),
            "--job-name=ricochet-report".into(),
            format!("--output={}", dir.join("report-%j.out").display()),
        ],
        sbatch_args,
        &report,
    )?;
    Ok(Submitted {
        array_job,
        report_job,
        array,
    })
}

fn write_script(path: &Path, text: &str) -> Result<()> {
    crate::report::write_atomic(path, |w| w.write_all(text.as_bytes()))?;
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755)).map_err(|source| {
        Error::Write {
            path: path.display().to_string(),
            source,
        }
    })
}

/// Runs `sbatch --parsable OWN USER SCRIPT` (the user's options after ricochet's, so that they
/// win) and returns the job id.
fn sbatch(own: &[String], user: &[String], script: &Path) -> Result<u64> {
    let out = std::process::Command::new("sbatch")
        .arg("--parsable")
        .args(own)
        .args(user)
        .arg(script)
        .output()
        .map_err(|e| {
            Error::Slurm(format!(
                "cannot run sbatch ({e}): --slurm needs Slurm's commands on PATH (run it on the cluster's login node)"
            ))
        })?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() {
        return Err(Error::Slurm(format!(
            "sbatch refused the job: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        )));
    }
    parse_job_id(&stdout)
        .ok_or_else(|| Error::Slurm(format!("sbatch printed no job id: {:?}", stdout.trim())))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_array_has_per_task_recordings_per_task_and_only_tasks_with_work_are_pending() {
        // Six recordings, two per task: three tasks; recording k is task k mod 3's.
        let p = plan(&[false; 6], 2).unwrap();
        assert_eq!((p.tasks, p.pending.len()), (3, 0));
        let p = plan(&[false, false, false, false, true, false], 2).unwrap();
        assert_eq!(
            p,
            Plan {
                tasks: 3,
                pending: vec![1]
            }
        );
        let p = plan(&[true; 7], 2).unwrap();
        assert_eq!((p.tasks, p.pending), (4, vec![0, 1, 2, 3]));
        // More tasks than recordings never happens; one recording is one task.
        assert_eq!(
            plan(&[true], 8).unwrap(),
            Plan {
                tasks: 1,
                pending: vec![0]
            }
        );
        assert!(plan(&[true], 0).is_err());
    }

    #[test]
    fn every_recording_with_work_is_in_a_pending_task_of_its_shard() {
        for n in 1..12 {
            for per in 1..5 {
                for mask in 0u32..(1 << n) {
                    let work: Vec<bool> = (0..n).map(|k| mask >> k & 1 == 1).collect();
                    let p = plan(&work, per).unwrap();
                    assert!(p.tasks <= n.max(1) && p.tasks * per >= n);
                    for (k, &w) in work.iter().enumerate() {
                        let shard = super::super::Shard {
                            index: k % p.tasks + 1,
                            count: p.tasks,
                        };
                        assert!(shard.owns(k));
                        if w {
                            assert!(p.pending.contains(&(k % p.tasks)), "{work:?} {per}");
                        }
                    }
                    // A pending task has work.
                    for &t in &p.pending {
                        assert!((0..n).any(|k| work[k] && k % p.tasks == t));
                    }
                }
            }
        }
    }

    #[test]
    fn array_lists_join_runs_into_ranges() {
        assert_eq!(array_spec(&[0, 1, 2]), "0-2");
        assert_eq!(array_spec(&[0, 1, 2, 5, 7, 8]), "0-2,5,7-8");
        assert_eq!(array_spec(&[3]), "3");
        assert_eq!(array_spec(&[1, 3]), "1,3");
    }

    #[test]
    fn scripts_quote_their_paths_and_run_the_tasks_shard() {
        let job = Job {
            exe: "/opt/ricochet/bin/ricochet".into(),
            root: "/data/drops 2026".into(),
            out: "/scratch/it's.ricochet".into(),
            jobs: None,
            force: false,
        };
        let s = task_script(&job, 3).unwrap();
        assert!(s.starts_with("#!/bin/bash\n"), "{s}");
        // The command line as the shell splits it: the paths come back whole.
        let words = |script: &str| {
            let line = script.lines().find(|l| l.starts_with("exec ")).unwrap();
            shlex::split(line).unwrap()
        };
        assert_eq!(
            words(&s),
            [
                "exec",
                "/opt/ricochet/bin/ricochet",
                "batch",
                "/data/drops 2026",
                "--out",
                "/scratch/it's.ricochet",
                "--shard",
                "$((SLURM_ARRAY_TASK_ID + 1))/3",
                "--jobs",
                "${SLURM_CPUS_PER_TASK:-1}"
            ]
        );
        let forced = task_script(
            &Job {
                jobs: Some(4),
                force: true,
                ..job.clone()
            },
            3,
        )
        .unwrap();
        assert!(forced.contains(" --jobs 4 --force\n"), "{forced}");
        assert_eq!(
            words(&report_script(&job).unwrap()),
            [
                "exec",
                "/opt/ricochet/bin/ricochet",
                "report",
                "/scratch/it's.ricochet"
            ]
        );
    }

    #[test]
    fn the_job_id_is_read_with_or_without_a_cluster_name() {
        assert_eq!(parse_job_id("123\n"), Some(123));
        assert_eq!(parse_job_id("4567;cluster\n"), Some(4567));
        assert_eq!(parse_job_id("Submitted batch job 1"), None);
        assert_eq!(parse_job_id(""), None);
    }

    #[test]
    fn options_ricochet_sets_itself_are_refused_others_pass() {
        let ok: Vec<String> = [
            "--partition=short",
            "--time=00:30:00",
            "--mem=4G",
            "--account=lab",
            "-p",
            "debug",
        ]
        .map(String::from)
        .to_vec();
        assert!(check_sbatch_args(&ok).is_ok());
        for bad in ["--array=0-3", "--dependency=afterok:1", "-a", "--parsable"] {
            let e = check_sbatch_args(&[bad.to_string()])
                .unwrap_err()
                .to_string();
            assert!(e.contains("--array"), "{e}");
        }
    }
}
