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
    let failed = rows.iter().filter(|r| r.status != "ok").count();
    let _ = writeln!(
        err,
        "{} recordings ({failed} failed) from {} folder(s)",
        rows.len(),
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
