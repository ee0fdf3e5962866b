//! The body of each subcommand: library calls, outputs, and the human-readable summary on stderr.

use super::{ImpactsArgs, RenderArgs, SimulateArgs, TrackArgs};
use crate::audio::impacts::{detect, DetectorConfig};
use crate::audio::restitution::{
    acoustic_restitution, acoustic_restitution_with_drag, speed_dependence,
};
use crate::error::{Error, Result};
use crate::report::{audio as audio_report, ensure_dir, figures, tables};
use std::io::Write;

/// `ricochet simulate`.
pub fn simulate(args: &SimulateArgs) -> Result<()> {
    let opts = args.to_options()?;
    let dir = args.out_dir();
    let sim = crate::simulate::run(&opts)?;
    ensure_dir(&dir)?;
    tables::write_timeseries(&sim, &dir.join("timeseries.csv"))?;
    tables::write_impacts(&sim, &dir.join("impacts.csv"))?;
    let figs = figures::write_figures(&sim, &dir)?;
    let mut err = std::io::stderr().lock();
    let _ = tables::write_summary(&sim, &mut err);
    let _ = writeln!(
        err,
        "wrote {}/timeseries.csv, {}/impacts.csv",
        dir.display(),
        dir.display()
    );
    for f in figs {
        let _ = writeln!(err, "wrote {}", f.display());
    }
    Ok(())
}

/// `ricochet impacts`.
pub fn impacts(args: &ImpactsArgs) -> Result<()> {
    let terminal_speed = args.terminal_speed_mps()?;
    let onset: crate::audio::impacts::OnsetMethod = args.onset.parse()?;
    if let Some(p) = &args.phyphox {
        return phyphox_impacts(args, p, terminal_speed);
    }
    let Some(file) = &args.file else {
        return Err(Error::invalid(
            "input",
            "none",
            "give a recording (FILE) or --phyphox EXPORT",
        ));
    };
    let track = crate::audio::decode::decode_any(file)?;
    let mut err = std::io::stderr().lock();
    if track.is_silent() {
        return Err(Error::Audio {
            path: file.display().to_string(),
            message: track
                .warnings
                .first()
                .cloned()
                .unwrap_or_else(|| "the audio is silent".into()),
        });
    }
    let det = detect(
        &track.samples,
        track.sample_rate as f64,
        &DetectorConfig {
            onset,
            ..DetectorConfig::default()
        },
    );
    let dir = args.out_dir();
    ensure_dir(&dir)?;
    audio_report::write_impacts_csv(&track, &det, &dir.join("impacts.csv"))?;
    let rhythm: Vec<f64> = det
        .impacts
        .iter()
        .filter(|i| i.in_rhythm)
        .map(|i| i.time_s + track.t0_s)
        .collect();
    let acoustic = acoustic_restitution(&rhythm);
    let with_drag = terminal_speed.and_then(|vt| acoustic_restitution_with_drag(&rhythm, vt));
    let speed = acoustic
        .as_ref()
        .and_then(|a| speed_dependence(with_drag.as_ref().unwrap_or(a), terminal_speed));
    if let Some(a) = &acoustic {
        let speeds = speed.as_ref().map(|s| s.speeds_mps.as_slice());
        audio_report::write_flights_csv(a, with_drag.as_ref(), speeds, &dir.join("flights.csv"))?;
    }
    let figs = audio_report::write_audio_figure(
        &track,
        &det,
        &audio_report::AudioMarks::rhythm(&track, &det),
        &dir,
    )?;
    let _ = writeln!(
        err,
        "{}: {} Hz, {} channel(s), {}, {:.3} s, audio time 0 at {:+.6} s of the movie",
        track.source,
        track.sample_rate,
        track.channels,
        track.codec,
        track.duration_s(),
        track.t0_s
    );
    let off = det.impacts.len() - rhythm.len();
    let _ = writeln!(
        err,
        "{} impacts in the bounce rhythm{}",
        rhythm.len(),
        if off > 0 {
            format!(", {off} weaker candidates off it (kept with low scores)")
        } else {
            String::new()
        }
    );
    match &acoustic {
        Some(a) => {
            let _ = writeln!(
                err,
                "acoustic restitution r = {:.4} ± {:.4} (from {} of {} flight times, r = T(n+1)/T(n))",
                a.r,
                a.r_std,
                a.used,
                a.flight_times_s.len()
            );
            if let (Some(d), Some(vt)) = (&with_drag, terminal_speed) {
                let _ = writeln!(
                    err,
                    "with air drag (terminal speed {vt:.1} m/s; --drag, --ball) the flights' launch speeds give r = {:.4} ± {:.4} (a vertical bounce on a level floor)",
                    d.r, d.r_std
                );
            }
            if let Some(s) = &speed {
                let _ = writeln!(
                    err,
                    "{}",
                    speed_line(s, with_drag.is_some(), Some("flights.csv"))
                );
            }
        }
        None => {
            let _ = writeln!(
                err,
                "acoustic restitution: needs at least 4 impacts in the rhythm"
            );
        }
    }
    if det.impacts.is_empty() {
        let _ = writeln!(err, "warning: no impact found in the sound");
    }
    for w in &track.warnings {
        let _ = writeln!(err, "warning: {w}");
    }
    let _ = writeln!(err, "wrote {}", dir.join("impacts.csv").display());
    if acoustic.is_some() {
        let _ = writeln!(err, "wrote {}", dir.join("flights.csv").display());
    }
    for f in figs {
        let _ = writeln!(err, "wrote {}", f.display());
    }
    Ok(())
}

/// How the per-bounce r varies with the impact speed, for the terminal.
/// The line r(v) in words; `each_in` names the file that lists every bounce, if one is written.
pub(super) fn speed_line(
    s: &crate::audio::restitution::SpeedDependence,
    with_drag: bool,
    each_in: Option<&str>,
) -> String {
    let (lo, hi) = s
        .speeds_mps
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
            (lo.min(*v), hi.max(*v))
        });
    format!(
        "per bounce{}, r = {:.4} at an impact speed of {:.2} m/s and changes by {:+.4} ± {:.4} per m/s (over {} bounces, {lo:.2}–{hi:.2} m/s{})",
        if with_drag { " with the drag undone" } else { "" },
        s.r_at_mean,
        s.mean_speed_mps,
        s.slope_per_mps,
        s.slope_sd_per_mps,
        s.used,
        each_in.map_or(String::new(), |f| format!("; {f} has each"))
    )
}

/// `ricochet impacts --phyphox EXPORT`: the bounce times phyphox's "(In)elastic collision"
/// measured, through ricochet's acoustic r (a robust fit with its uncertainty, and with the drag's
/// shorter flights undone), where phyphox gives ratios of single pairs without either.
fn phyphox_impacts(
    args: &ImpactsArgs,
    export: &std::path::Path,
    terminal_speed: Option<f64>,
) -> Result<()> {
    let times = crate::import::read_phyphox_bounces(export)?;
    let dir = args.out_dir();
    ensure_dir(&dir)?;
    let acoustic = acoustic_restitution(&times);
    let with_drag = terminal_speed.and_then(|vt| acoustic_restitution_with_drag(&times, vt));
    let mut err = std::io::stderr().lock();
    let _ = writeln!(
        err,
        "{}: {} bounce times from phyphox's (In)elastic collision",
        export.display(),
        times.len()
    );
    match (&acoustic, &with_drag) {
        (Some(a), d) => {
            let speed = speed_dependence(d.as_ref().unwrap_or(a), terminal_speed);
            let speeds = speed.as_ref().map(|s| s.speeds_mps.as_slice());
            audio_report::write_flights_csv(a, d.as_ref(), speeds, &dir.join("flights.csv"))?;
            let _ = writeln!(
                err,
                "acoustic restitution r = {:.4} ± {:.4} (from {} of {} flight times, r = T(n+1)/T(n)){}",
                a.r,
                a.r_std,
                a.used,
                a.flight_times_s.len(),
                d.as_ref().map_or(String::new(), |d| format!(
                    "; with air drag (terminal speed {:.1} m/s) r = {:.4} ± {:.4}",
                    terminal_speed.unwrap_or(f64::NAN),
                    d.r,
                    d.r_std
                ))
            );
            if let Some(s) = &speed {
                let _ = writeln!(err, "{}", speed_line(s, d.is_some(), Some("flights.csv")));
            }
            let _ = writeln!(err, "wrote {}", dir.join("flights.csv").display());
            Ok(())
        }
        (None, _) => Err(Error::Analysis(format!(
            "{}: {} bounce time(s): the acoustic r needs at least 4 (3 flight times)",
            export.display(),
            times.len()
        ))),
    }
}

/// A progress bar on stderr for decoding (indicatif hides it when stderr is not a terminal).
#[cfg(feature = "video")]
pub(super) struct Bar(pub(super) Option<indicatif::ProgressBar>);

#[cfg(feature = "video")]
impl crate::video::track::Progress for Bar {
    fn start(&mut self, total: usize) {
        let bar = indicatif::ProgressBar::new(total as u64);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{prefix} [{bar:40}] {pos}/{len} frames ({per_sec}, {eta})",
        ) {
            bar.set_style(style.progress_chars("=> "));
        }
        bar.set_prefix("tracking");
        self.0 = Some(bar);
    }
    fn advance(&mut self, n: usize) {
        if let Some(b) = &self.0 {
            b.inc(n as u64);
        }
    }
    fn finish(&mut self) {
        if let Some(b) = self.0.take() {
            b.finish_and_clear();
        }
    }
}

/// `ricochet track`.
#[cfg(feature = "video")]
pub fn track(args: &TrackArgs) -> Result<()> {
    use crate::track::tracker::TrackerConfig;
    let mut cfg = TrackerConfig::default();
    if let Some(c) = &args.ball_color {
        cfg.hsv_range = Some(crate::track::parse_ball_color(c)?);
    }
    let result = crate::video::track::track_video(&args.video, cfg, &mut Bar(None))?;
    let dir = args.out_dir();
    ensure_dir(&dir)?;
    crate::video::track::write_track_csv(&result, &dir.join("track.csv"))?;
    crate::video::track::write_track_png(&result, &dir.join("track.png"))?;
    let found = result.rows.iter().filter(|r| r.detection.is_some()).count();
    let mut err = std::io::stderr().lock();
    let i = &result.info;
    let _ = writeln!(
        err,
        "{}: {}×{} px, {:.3} fps nominal, {:.3} fps effective, {} frames ({} duplicated), times from {}",
        i.path, i.width, i.height, i.nominal_fps, result.effective_fps, result.frames, result.duplicates, i.timestamps
    );
    let _ = writeln!(
        err,
        "ball found in {found} of {} frames{}",
        result.frames,
        result.color_bgr.map_or(String::new(), |c| format!(
            ", colour BGR ({:.0}, {:.0}, {:.0})",
            c[0], c[1], c[2]
        ))
    );
    if let Some(held) = result.held_line() {
        let _ = writeln!(err, "{held}");
    }
    for w in &result.warnings {
        let _ = writeln!(err, "warning: {w}");
    }
    let _ = writeln!(err, "wrote {}", dir.join("track.csv").display());
    let _ = writeln!(err, "wrote {}", dir.join("track.png").display());
    Ok(())
}

/// `ricochet track` without the video feature.
#[cfg(not(feature = "video"))]
pub fn track(_args: &TrackArgs) -> Result<()> {
    Err(Error::invalid(
        "command",
        "track",
        "this ricochet was built without the video feature; rebuild with default features",
    ))
}

pub use super::analyze::analyze;
pub use super::batch::{batch, report};

/// `ricochet render`.
#[cfg(feature = "video")]
pub fn render(args: &RenderArgs) -> Result<()> {
    let opts = args.to_options()?;
    let scene = crate::render::Scene::new(opts)?;
    let written = crate::video::render::write_recording(&scene, &args.out, &mut Bar(None))?;
    let mut err = std::io::stderr().lock();
    let _ = writeln!(
        err,
        "{}: {} frames at {} fps, {}×{} px, {:.1} px/m, ball {:.1} px, {} impacts",
        args.out.display(),
        scene.frames(),
        scene.opts.fps,
        scene.opts.width,
        scene.opts.height,
        scene.px_per_m,
        scene.diameter_px(),
        scene.motion.jumps().len()
    );
    for p in written {
        let _ = writeln!(err, "wrote {}", p.display());
    }
    Ok(())
}

/// `ricochet render` without the video feature.
#[cfg(not(feature = "video"))]
pub fn render(_args: &RenderArgs) -> Result<()> {
    Err(Error::invalid(
        "command",
        "render",
        "this ricochet was built without the video feature; rebuild with default features",
    ))
}
