//! `ricochet analyze`: one recording to r̂, α̂ and v̂, with its tables and figures.

use super::AnalyzeArgs;
use crate::error::Result;

/// `ricochet analyze` without the video feature.
#[cfg(not(feature = "video"))]
pub fn analyze(_args: &AnalyzeArgs) -> Result<()> {
    Err(crate::error::Error::invalid(
        "command",
        "analyze",
        "this ricochet was built without the video feature; rebuild with default features",
    ))
}

/// `ricochet analyze`.
#[cfg(feature = "video")]
pub fn analyze(args: &AnalyzeArgs) -> Result<()> {
    use super::commands::Bar;
    use crate::error::Error;
    use crate::pipeline::{analyze as run, recording, Source};
    use crate::report::{analysis as out, audio as audio_report, ensure_dir};
    use crate::track::tracker::TrackerConfig;
    use crate::video::track::{write_track_csv, write_track_png, Silent};
    use serde_json::json;
    use std::io::Write;

    let opts = args.to_options()?;
    let mut cfg = TrackerConfig::default();
    if let Some(c) = &args.ball_color {
        cfg.hsv_range = Some(crate::track::parse_ball_color(c)?);
    }
    let dir = args.out_dir();
    ensure_dir(&dir)?;
    // A summary from an earlier run must not survive a run that fails.
    let summary_path = dir.join("summary.json");
    if summary_path.exists() {
        std::fs::remove_file(&summary_path).map_err(|source| Error::Write {
            path: summary_path.display().to_string(),
            source,
        })?;
    }
    let rec = if args.quiet {
        recording::load(&args.video, args.audio.as_deref(), cfg, &mut Silent)?
    } else {
        recording::load(&args.video, args.audio.as_deref(), cfg, &mut Bar(None))?
    };
    // The track is written whatever the analysis makes of it.
    write_track_csv(&rec.track, &dir.join("track.csv"))?;
    let audio = rec.audio.as_ref().map(|(t, d)| (t, d));
    let mut analysis = run(&rec.track.rows, audio, &opts)?;
    if let Some(note) = &rec.audio_note {
        analysis.warnings.insert(0, note.clone());
    }
    if let Some((t, _)) = &rec.audio {
        for w in t.warnings.iter().rev() {
            analysis.warnings.insert(0, format!("audio: {w}"));
        }
    }
    let n = analysis.impacts.len();
    if n < 2 || analysis.restitution.is_none() {
        return Err(Error::Analysis(format!(
            "{}: {n} impact(s) found ({} sound(s) rejected): r̂ and α̂ need at least two impacts with a flight between them; the track is in {}",
            args.video.display(),
            analysis.rejected.len(),
            dir.join("track.csv").display()
        )));
    }
    if let Some(bad) = analysis
        .impacts
        .iter()
        .position(|e| e.r_hat.is_some_and(|r| !r.is_finite()))
    {
        return Err(Error::Analysis(format!(
            "impact {} at {:.4} s is degenerate (the velocity does not change): no estimate",
            bad + 1,
            analysis.impacts[bad].impact.time_s
        )));
    }
    let title = args
        .video
        .file_name()
        .map_or_else(|| "recording".to_string(), |n| n.to_string_lossy().into_owned());
    let mut written = vec![dir.join("track.csv")];
    write_track_png(&rec.track, &dir.join("track.png"))?;
    written.push(dir.join("track.png"));
    out::write_timeseries(&analysis, &dir.join("timeseries.csv"))?;
    written.push(dir.join("timeseries.csv"));
    out::write_impacts(&analysis, &dir.join("impacts.csv"))?;
    written.push(dir.join("impacts.csv"));
    written.extend(out::write_figures(&analysis, &title, &dir)?);
    if let Some((t, d)) = &rec.audio {
        let marks = audio_report::AudioMarks {
            accepted: analysis
                .impacts
                .iter()
                .filter_map(|e| e.impact.audio_time_s)
                .collect(),
            rejected: analysis.rejected.iter().map(|r| r.time_s).collect(),
            accepted_label: "impact (confirmed by the track)",
            rejected_label: "sound rejected (no impact in the track)",
        };
        written.extend(audio_report::write_audio_figure(t, d, &marks, &dir)?);
    }
    let tr = &rec.track;
    let input = json!({
        "video": tr.info,
        "track": {
            "frames": tr.frames,
            "duplicates": tr.duplicates,
            "tracked": tr.rows.iter().filter(|r| r.detection.is_some()).count(),
            "effective_fps": tr.effective_fps,
            "repaired_timestamps": tr.repaired_timestamps,
            "ball_color_bgr": tr.color_bgr,
        },
        "audio": rec.audio.as_ref().map(|(t, d)| json!({
            "source": t.source,
            "codec": t.codec,
            "sample_rate_hz": t.sample_rate,
            "channels": t.channels,
            "duration_s": t.duration_s(),
            "t0_s": t.t0_s,
            "sounds_detected": d.impacts.len(),
        })),
    });
    let mut summary = out::summary(&analysis, input);
    if let Some(m) = summary.as_object_mut() {
        let names: Vec<String> = written
            .iter()
            .chain(std::iter::once(&summary_path))
            .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
            .collect();
        m.insert("outputs".into(), json!(names));
    }
    out::write_summary(&summary, &summary_path)?;
    written.push(summary_path.clone());
    if args.json {
        let mut so = std::io::stdout().lock();
        let _ = writeln!(so, "{}", serde_json::to_string_pretty(&summary).unwrap_or_default());
    }
    if !args.quiet {
        let mut err = std::io::stderr().lock();
        let i = &tr.info;
        let s = &analysis.frame.scale;
        let _ = writeln!(
            err,
            "{}: {}×{} px, {:.2} fps, {} frames ({} duplicated); ball in {} frames, {:.1} px wide → {:.1} px/m ({} m ball)",
            i.path,
            i.width,
            i.height,
            tr.effective_fps,
            tr.frames,
            tr.duplicates,
            tr.rows.iter().filter(|r| r.detection.is_some()).count(),
            s.median_diameter_px,
            s.px_per_m,
            opts.ball_diameter_m
        );
        let from_audio = analysis.impacts.iter().filter(|e| e.impact.source == Source::Audio).count();
        let _ = writeln!(
            err,
            "{n} impacts ({from_audio} from the sound, {} from the track), {} sound(s) rejected; ε = {:.3} s, scheme {}",
            n - from_audio,
            analysis.rejected.len(),
            analysis.eps_s,
            opts.scheme
        );
        let r = analysis.restitution.unwrap_or(f64::NAN);
        let _ = writeln!(
            err,
            "restitution r̂ = {r:.4}{}",
            analysis.restitution_sd.map_or(String::new(), |sd| format!(" (sd over impacts {sd:.4})"))
        );
        if let Some(a) = analysis.alpha_rad {
            let known = if opts.known_alpha_rad.is_some() { " (given)" } else { "" };
            let _ = writeln!(err, "surface angle α̂ = {:.3}°{known}", a.to_degrees());
        }
        if let Some(a) = &analysis.acoustic {
            let _ = writeln!(err, "acoustic r (flight-time ratios) = {:.4} ± {:.4}", a.r, a.r_std);
        }
        if let Some(o) = analysis.offset {
            let _ = writeln!(
                err,
                "audio − video offset {:+.2} ms (spread {:.2} ms, {} pairs), applied {:+.2} ms",
                1e3 * o.offset_s,
                1e3 * o.spread_s,
                o.pairs,
                1e3 * analysis.offset_applied_s
            );
        }
        let _ = writeln!(err, "  #   t [s]     source   r̂       α̂ [deg]  v⁻ [m/s]          v⁺ [m/s]");
        for (k, e) in analysis.impacts.iter().enumerate() {
            let src = match e.impact.source {
                Source::Audio => "audio",
                Source::Video => "video",
            };
            let _ = writeln!(
                err,
                "{:3}  {:8.4}  {src:7}  {}  {}  ({:+.3}, {:+.3})  ({:+.3}, {:+.3}){}",
                k + 1,
                e.impact.time_s,
                e.r_hat.map_or("  —   ".into(), |r| format!("{r:.4}")),
                e.alpha_hat_rad.map_or("   —   ".into(), |a| format!("{:+7.3}", a.to_degrees())),
                e.v_minus_mps[0],
                e.v_minus_mps[1],
                e.v_plus_mps[0],
                e.v_plus_mps[1],
                if e.converged { "" } else { "  (short flight: not in r̂)" }
            );
        }
        for w in &analysis.warnings {
            let _ = writeln!(err, "warning: {w}");
        }
        for p in &written {
            let _ = writeln!(err, "wrote {}", p.display());
        }
    }
    Ok(())
}
