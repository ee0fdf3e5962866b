//! `ricochet batch` and `ricochet report`.

use super::{BatchArgs, ReportArgs};
use crate::error::{Error, Result};
use std::io::Write;

/// `ricochet report`.
pub fn report(args: &ReportArgs) -> Result<()> {
    let style = args.style()?;
    let rows = crate::report::batch::collect(&args.dirs)?;
    if rows.is_empty() {
        return Err(Error::Config {
            path: args
                .dirs
                .iter()
                .map(|d| d.display().to_string())
                .collect::<Vec<_>>()
                .join(", "),
            message: format!(
                "no {} found: is this the output of ricochet batch?",
                crate::batch::RECORD_FILE
            ),
        });
    }
    let out = args.out.clone().unwrap_or_else(|| args.dirs[0].clone());
    let written = crate::report::batch::write_report(&rows, &out, &style)?;
    let mut err = std::io::stderr().lock();
    let count = |status: &str| rows.iter().filter(|r| r.status == status).count();
    let _ = writeln!(
        err,
        "{} recordings ({} failed, {} unfinished) from {} folder(s)",
        rows.len(),
        count("failed"),
        count("unfinished"),
        args.dirs.len()
    );
    for p in written {
        let _ = writeln!(err, "wrote {}", p.display());
    }
    Ok(())
}

/// `ricochet batch` without the video feature.
#[cfg(not(feature = "video"))]
pub fn batch(_args: &BatchArgs) -> Result<()> {
    Err(Error::invalid(
        "command",
        "batch",
        "this ricochet was built without the video feature; rebuild with default features",
    ))
}

/// The bars on a terminal (hidden off one), and the line each finished recording leaves.
#[cfg(feature = "video")]
struct Bars {
    multi: indicatif::MultiProgress,
    overall: indicatif::ProgressBar,
    /// When each recording in progress started, for the seconds on its line.
    started: std::sync::Mutex<std::collections::HashMap<String, std::time::Instant>>,
}

#[cfg(feature = "video")]
struct FrameBar(indicatif::ProgressBar);

#[cfg(feature = "video")]
impl crate::video::track::Progress for FrameBar {
    fn start(&mut self, total: usize) {
        self.0.set_length(total as u64);
    }
    fn advance(&mut self, n: usize) {
        self.0.inc(n as u64);
    }
    fn finish(&mut self) {
        self.0.finish_and_clear();
    }
}

#[cfg(feature = "video")]
impl crate::batch::BatchProgress for Bars {
    fn begin(&self, total: usize) {
        self.overall.set_length(total as u64);
    }
    fn start(&self, rel: &str) -> Box<dyn crate::video::track::Progress + Send + '_> {
        if let Ok(mut m) = self.started.lock() {
            m.insert(rel.to_string(), std::time::Instant::now());
        }
        let bar = self.multi.add(indicatif::ProgressBar::new(0));
        if let Ok(style) =
            indicatif::ProgressStyle::with_template("  {prefix:30!} [{bar:30}] {pos}/{len} frames")
        {
            bar.set_style(style.progress_chars("=> "));
        }
        bar.set_prefix(rel.to_string());
        Box::new(FrameBar(bar))
    }
    /// One line per recording (path, status, seconds), which reads well in a log file such as
    /// Slurm's `slurm-%A_%a.out`.
    fn done(&self, rel: &str, status: &str) {
        self.overall.inc(1);
        let seconds = self
            .started
            .lock()
            .ok()
            .and_then(|mut m| m.remove(rel))
            .map_or(String::new(), |t| {
                format!(" ({:.1} s)", t.elapsed().as_secs_f64())
            });
        self.multi.suspend(|| eprintln!("{rel}: {status}{seconds}"));
    }
}

/// `ricochet batch`.
#[cfg(feature = "video")]
pub fn batch(args: &BatchArgs) -> Result<()> {
    use crate::batch::{run, BatchOptions};
    let shard = args.shard.as_deref().map(str::parse).transpose()?;
    let jobs = args
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if jobs == 0 {
        return Err(Error::invalid("jobs", 0, "at least 1"));
    }
    if args.slurm {
        return submit_to_slurm(args);
    }
    let out = args.out_dir();
    let opts = BatchOptions {
        out_dir: out.clone(),
        jobs,
        force: args.force,
        shard,
    };
    let multi = indicatif::MultiProgress::new();
    let overall = multi.add(indicatif::ProgressBar::new(0));
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{prefix} [{bar:40}] {pos}/{len} recordings ({elapsed})",
    ) {
        overall.set_style(style.progress_chars("=> "));
    }
    overall.set_prefix("batch");
    let bars = Bars {
        multi,
        overall,
        started: Default::default(),
    };
    let summary = run(&args.root, &opts, &bars)?;
    bars.overall.finish_and_clear();
    let rows = crate::report::batch::collect(std::slice::from_ref(&out))?;
    let written =
        crate::report::batch::write_report(&rows, &out, &crate::report::batch::Style::default())?;
    let mut err = std::io::stderr().lock();
    let _ = writeln!(
        err,
        "{} recording(s){}: {} analysed, {} skipped (finished and unchanged; --force redoes them), {} failed",
        summary.total,
        shard.map_or(String::new(), |s| format!(" in shard {}/{}", s.index, s.count)),
        summary.analysed.len(),
        summary.skipped.len(),
        summary.failed.len()
    );
    for (rel, stage, message) in &summary.failed {
        let _ = writeln!(err, "failed: {rel} ({stage}): {message}");
    }
    for p in written {
        let _ = writeln!(err, "wrote {}", p.display());
    }
    if summary.failed.is_empty() {
        Ok(())
    } else {
        Err(Error::Analysis(format!(
            "{} of {} recording(s) failed (listed above and in {})",
            summary.failed.len(),
            summary.total,
            out.join("results.csv").display()
        )))
    }
}

/// `ricochet batch --slurm`: the array's pending tasks and the report job, submitted.
#[cfg(feature = "video")]
fn submit_to_slurm(args: &BatchArgs) -> Result<()> {
    use crate::batch::slurm;
    slurm::check_sbatch_args(&args.sbatch)?;
    let out = args.out_dir();
    crate::report::ensure_dir(&out)?;
    let absolute = |p: &std::path::Path| {
        std::fs::canonicalize(p).map_err(|e| Error::Config {
            path: p.display().to_string(),
            message: format!("cannot resolve ({e}): the tasks need its absolute path"),
        })
    };
    let job = slurm::Job {
        exe: std::env::current_exe()
            .map_err(|e| Error::Slurm(format!("cannot find this ricochet ({e})")))?,
        root: absolute(&args.root)?,
        out: absolute(&out)?,
        jobs: args.jobs,
        force: args.force,
    };
    let entries = crate::batch::discover(&job.root, &job.out)?;
    let work = crate::batch::needs_work(&entries, &job.out, args.force);
    let plan = slurm::plan(&work, args.per_task)?;
    let mut err = std::io::stderr().lock();
    if work.is_empty() {
        return Err(Error::Config {
            path: args.root.display().to_string(),
            message: format!(
                "no recordings ({}) found: nothing to submit",
                crate::batch::VIDEO_EXTENSIONS.join(", ")
            ),
        });
    }
    if plan.pending.is_empty() {
        let _ = writeln!(
            err,
            "all {} recording(s) are finished and unchanged: nothing submitted (--force redoes them; \
             ricochet report {} rebuilds the report)",
            work.len(),
            out.display()
        );
        return Ok(());
    }
    crate::batch::write_manifest(&job.out, &entries)?;
    let s = slurm::submit(&job, &plan, &args.sbatch)?;
    let todo = work.iter().filter(|&&w| w).count();
    let _ = writeln!(
        err,
        "submitted array job {} (tasks {} of an array of {}, for {todo} of {} recording(s), up to {} per task) \
         and report job {} after it",
        s.array_job,
        s.array,
        plan.tasks,
        work.len(),
        args.per_task,
        s.report_job
    );
    let logs = job.out.join(slurm::SLURM_DIR);
    let _ = writeln!(
        err,
        "logs: {}/slurm-{}_<task>.out and report-{}.out; follow with: squeue -j {},{}",
        logs.display(),
        s.array_job,
        s.report_job,
        s.array_job,
        s.report_job
    );
    Ok(())
}
