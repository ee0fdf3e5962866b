//! A recording on disk: the video's track and the sound (of the video, or of a separate file).

use crate::audio::impacts::{detect, Detection as AudioDetection, DetectorConfig, OnsetMethod};

/// The sound's impact detector with the onsets read by `onset`.
fn detector(onset: OnsetMethod) -> DetectorConfig {
    DetectorConfig {
        onset,
        ..DetectorConfig::default()
    }
}
use crate::audio::AudioTrack;
use crate::error::{Error, Result};
use crate::track::tracker::TrackerConfig;
use crate::video::track::{track_frames, Progress, TrackResult};
use std::path::Path;

/// A decoded, tracked recording.
pub struct Recording {
    pub track: TrackResult,
    pub audio: Option<(AudioTrack, AudioDetection)>,
    /// Why there is no usable audio, when the video's own sound could not be read.
    pub audio_note: Option<String>,
}

/// Tracks the ball through `video` and decodes the sound: `audio` if given (an error there is
/// the user's), otherwise the video's own track (a video without sound is not an error).
pub fn load(
    video: &Path,
    audio: Option<&Path>,
    cfg: TrackerConfig,
    onset: OnsetMethod,
    progress: &mut dyn Progress,
) -> Result<Recording> {
    if !video.exists() {
        return Err(Error::Video {
            path: video.display().to_string(),
            message: "no such file".into(),
        });
    }
    // The sound first: it is cheap, and a bad --audio file should fail before a long decode.
    let sound_file = audio.map(crate::audio::decode::decode).transpose()?;
    let rec = crate::video::Recording::open(video)?;
    let reader = rec.frames()?;
    let rec = &rec;
    // The video's own sound is decoded and searched while the frames are read (the decoder
    // leaves a core part idle).
    let (track, (audio, audio_note)) = std::thread::scope(|scope| {
        let heard = scope.spawn(move || hear(sound_file, rec, onset));
        let track = track_frames(reader, rec, cfg, progress);
        let heard = crate::parallel::joined(heard);
        (track, heard)
    });
    let track = track?;
    Ok(Recording {
        track,
        audio,
        audio_note,
    })
}

/// The sound (`sound_file` if given, else the video's own) with the impacts found in it, or why
/// there is none.
fn hear(
    sound_file: Option<AudioTrack>,
    rec: &crate::video::Recording,
    onset: OnsetMethod,
) -> (Option<(AudioTrack, AudioDetection)>, Option<String>) {
    let (sound, note) = match sound_file {
        Some(t) => (Some(t), None),
        None if rec.audio.is_none() => (
            None,
            Some("the video has no sound: the impacts come from the track alone".to_string()),
        ),
        None => match rec.audio() {
            Ok(t) => (Some(t), None),
            Err(e) => (
                None,
                Some(format!(
                    "the video's sound cannot be used ({e}): the impacts come from the track alone"
                )),
            ),
        },
    };
    let searched = sound.map(|t| {
        let det = detect(&t.samples, t.sample_rate as f64, &detector(onset));
        (t, det)
    });
    (searched, note)
}

/// What to analyse and where to write it.
#[derive(Debug, Clone)]
pub struct Request {
    pub video: std::path::PathBuf,
    pub audio: Option<std::path::PathBuf>,
    pub options: super::AnalyzeOptions,
    /// `--ball-color` (a preset name or an HSV range).
    pub ball_color: Option<String>,
    pub out_dir: std::path::PathBuf,
}

/// The stage at which an analysis failed, for a batch's table.
#[derive(Debug)]
pub struct Failure {
    pub stage: &'static str,
    pub error: Error,
    /// What the analysis had to say before it stopped (the track's timing, say, when no impact
    /// was found).
    pub warnings: Vec<String>,
}

impl Failure {
    fn at(stage: &'static str) -> impl Fn(Error) -> Failure {
        move |error| Failure {
            stage,
            error,
            warnings: Vec::new(),
        }
    }
}

/// A finished analysis with everything it wrote.
pub struct Outcome {
    pub recording: Recording,
    pub analysis: super::Analysis,
    pub summary: serde_json::Value,
    pub written: Vec<std::path::PathBuf>,
}

/// An analysis that cannot be reported: no impact, or a degenerate one.
pub(crate) fn check_estimates(
    analysis: &super::Analysis,
    input: &Path,
    dir: &Path,
) -> std::result::Result<(), Failure> {
    let n = analysis.impacts.len();
    if n == 0 || analysis.restitution.is_none() {
        return Err(Failure {
            warnings: analysis.warnings.clone(),
            ..Failure::at("analysis")(Error::Analysis(format!(
                "{}: {n} impact(s) found ({} sound(s) rejected): r̂ and α̂ need an impact with a tracked flight before and after it; the track is in {}",
                input.display(),
                analysis.rejected.len(),
                dir.join("track.csv").display()
            )))
        });
    }
    if let Some(bad) = analysis
        .impacts
        .iter()
        .position(|e| e.r_hat.is_some_and(|r| !r.is_finite()))
    {
        return Err(Failure::at("analysis")(Error::Analysis(format!(
            "impact {} at {:.4} s is degenerate (the velocity does not change): no estimate",
            bad + 1,
            analysis.impacts[bad].impact.time_s
        ))));
    }
    Ok(())
}

/// The tables and figures of an analysis (not the track's, not the summary): what they wrote.
pub(crate) fn write_analysis_outputs(
    analysis: &super::Analysis,
    audio: Option<&(AudioTrack, AudioDetection)>,
    title: &str,
    dir: &Path,
) -> std::result::Result<Vec<std::path::PathBuf>, Failure> {
    use crate::report::{analysis as out, audio as audio_report};
    let w = Failure::at("write");
    let mut written = Vec::new();
    out::write_timeseries(analysis, &dir.join("timeseries.csv")).map_err(&w)?;
    written.push(dir.join("timeseries.csv"));
    out::write_impacts(analysis, &dir.join("impacts.csv")).map_err(&w)?;
    written.push(dir.join("impacts.csv"));
    // The sound's figure is drawn beside the analysis's two.
    let audio_figure = || {
        audio
            .map(|(t, d)| {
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
                audio_report::write_audio_figure(t, d, &marks, dir)
            })
            .transpose()
    };
    let (figures, audio_figure) = crate::report::figures::painters()
        .join(|| out::write_figures(analysis, title, dir), audio_figure);
    written.extend(figures.map_err(&w)?);
    if let Some(a) = &analysis.acoustic {
        // The acoustic r of each bounce, with its impact speed (the line r(v) rests on them).
        let speeds = analysis
            .acoustic_speed
            .as_ref()
            .map(|s| s.speeds_mps.as_slice());
        let path = dir.join("flights.csv");
        audio_report::write_flights_csv(a, analysis.acoustic_with_drag.as_ref(), speeds, &path)
            .map_err(&w)?;
        written.push(path);
    }
    written.extend(audio_figure.map_err(&w)?.into_iter().flatten());
    Ok(written)
}

/// `summary.json` in `dir`, one from an earlier run removed first: a run that fails leaves none.
fn remove_old_summary(dir: &Path) -> std::result::Result<std::path::PathBuf, Failure> {
    let path = dir.join("summary.json");
    if path.exists() {
        std::fs::remove_file(&path)
            .map_err(|source| Error::Write {
                path: path.display().to_string(),
                source,
            })
            .map_err(Failure::at("write"))?;
    }
    Ok(path)
}

/// The sound's part of `summary.json`'s `input`.
fn audio_json((t, d): &(AudioTrack, AudioDetection)) -> serde_json::Value {
    serde_json::json!({
        "source": t.source,
        "codec": t.codec,
        "sample_rate_hz": t.sample_rate,
        "channels": t.channels,
        "duration_s": t.duration_s(),
        "t0_s": t.t0_s,
        "sounds_detected": d.impacts.len(),
    })
}

/// Writes `summary.json` (last, naming every output) and returns it.
pub(crate) fn write_summary(
    analysis: &super::Analysis,
    input: serde_json::Value,
    written: &mut Vec<std::path::PathBuf>,
    summary_path: &Path,
) -> std::result::Result<serde_json::Value, Failure> {
    use crate::report::analysis as out;
    let mut summary = out::summary(analysis, input);
    if let Some(m) = summary.as_object_mut() {
        let names: Vec<String> = written
            .iter()
            .map(|p| p.as_path())
            .chain(std::iter::once(summary_path))
            .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
            .collect();
        m.insert("outputs".into(), serde_json::json!(names));
    }
    out::write_summary(&summary, summary_path).map_err(Failure::at("write"))?;
    written.push(summary_path.to_path_buf());
    Ok(summary)
}

/// `ricochet analyze` without its printing: decode, track, analyse and write every output into
/// `req.out_dir`, `summary.json` last (one from an earlier run is removed first).
pub fn analyze_to_dir(
    req: &Request,
    progress: &mut dyn Progress,
) -> std::result::Result<Outcome, Failure> {
    use crate::report::ensure_dir;
    use crate::video::track::{write_track_csv, write_track_png};
    use serde_json::json;

    let mut cfg = TrackerConfig::default();
    if let Some(c) = &req.ball_color {
        cfg.hsv_range = Some(crate::track::parse_ball_color(c).map_err(Failure::at("settings"))?);
    }
    let dir = &req.out_dir;
    // Made first, so that an unwritable place fails before a long decode; removed again if
    // nothing is written into it (an input that is no video leaves no trace).
    let made_here = !dir.exists();
    crate::report::figures::warm_fonts();
    ensure_dir(dir).map_err(Failure::at("write"))?;
    let summary_path = remove_old_summary(dir)?;
    let rec = load(
        &req.video,
        req.audio.as_deref(),
        cfg,
        req.options.onset,
        progress,
    )
    .map_err(|e| {
        if made_here {
            // Only an empty folder is removed.
            let _ = std::fs::remove_dir(dir);
        }
        let stage = match e {
            Error::Audio { .. } => "audio",
            _ => "video",
        };
        Failure {
            stage,
            error: e,
            warnings: Vec::new(),
        }
    })?;
    // The track is written whatever the analysis makes of it.
    write_track_csv(&rec.track, &dir.join("track.csv")).map_err(Failure::at("write"))?;
    let audio = rec.audio.as_ref().map(|(t, d)| (t, d));
    let info = &rec.track.info;
    let camera = super::timing::CameraTiming {
        width_px: info.width as f64,
        height_px: info.height as f64,
        axis: info.readout_axis,
        tag: info.camera.readout_ms.map(|ms| {
            (
                ms * 1e-3,
                info.camera.readout_source.clone().unwrap_or_default(),
            )
        }),
    };
    // The track's picture needs only the track: drawn while the analysis runs.
    let (analysed, drawn) = rayon::join(
        || super::analyze_with_camera(&rec.track.rows, audio, &req.options, Some(&camera)),
        || write_track_png(&rec.track, &dir.join("track.png")),
    );
    let mut analysis = analysed.map_err(Failure::at("analysis"))?;
    if let Some(note) = &rec.audio_note {
        analysis.warnings.insert(0, note.clone());
    }
    if let Some((t, _)) = &rec.audio {
        for w in t.warnings.iter().rev() {
            analysis.warnings.insert(0, format!("audio: {w}"));
        }
    }
    for w in rec.track.warnings.iter().rev() {
        analysis.warnings.insert(0, format!("video: {w}"));
    }
    // The track again, with when each detection was exposed.
    let exposed = |r: &crate::track::clean::TrackRow| {
        let own = analysis
            .timing
            .odd_frames
            .iter()
            .find(|(f, _)| *f == r.frame);
        r.detection.map(|d| {
            super::timing::retime(r.t_s, d.x_px, d.y_px, &analysis.timing, Some(&camera))
                + own.map_or(0.0, |o| o.1)
        })
    };
    crate::video::track::write_track_csv_exposed(&rec.track, &dir.join("track.csv"), &exposed)
        .map_err(Failure::at("write"))?;
    check_estimates(&analysis, &req.video, dir)?;
    let title = req.video.file_name().map_or_else(
        || "recording".to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    let w = Failure::at("write");
    let mut written = vec![dir.join("track.csv")];
    drawn.map_err(&w)?;
    written.push(dir.join("track.png"));
    written.extend(write_analysis_outputs(
        &analysis,
        rec.audio.as_ref(),
        &title,
        dir,
    )?);
    let tr = &rec.track;
    let input = json!({
        "video": tr.info,
        "track": {
            "frames": tr.frames,
            "duplicates": tr.duplicates,
            "tracked": tr.rows.iter().filter(|r| r.detection.is_some()).count(),
            "effective_fps": tr.effective_fps,
            "repaired_timestamps": tr.repaired_timestamps,
            "held_frames": tr.held().map_or(0, |h| h.0),
            "held_until_s": tr.held().map(|h| h.1),
            "ball_color_bgr": tr.color_bgr,
            "camera_motion": tr.camera_motion,
        },
        "audio": rec.audio.as_ref().map(audio_json),
    });
    let summary = write_summary(&analysis, input, &mut written, &summary_path)?;
    Ok(Outcome {
        recording: rec,
        analysis,
        summary,
        written,
    })
}

/// An imported track to analyse (`ricochet analyze --track FILE`).
#[derive(Debug, Clone)]
pub struct TrackRequest {
    pub track: std::path::PathBuf,
    pub audio: Option<std::path::PathBuf>,
    pub units: crate::import::TrackUnits,
    pub options: super::AnalyzeOptions,
    pub out_dir: std::path::PathBuf,
}

/// A finished analysis of an imported track.
pub struct ImportOutcome {
    pub imported: crate::import::ImportedTrack,
    pub audio: Option<(AudioTrack, AudioDetection)>,
    pub analysis: super::Analysis,
    pub summary: serde_json::Value,
    pub written: Vec<std::path::PathBuf>,
}

/// [`analyze_to_dir`] from positions measured elsewhere ([`crate::import`]): the same analysis
/// and outputs, without a video (no `track.png`; `track.csv` is the imported track on the
/// analysis's image, ricochet's format).
pub fn analyze_track_file(req: &TrackRequest) -> std::result::Result<ImportOutcome, Failure> {
    use serde_json::json;
    let dir = &req.out_dir;
    crate::report::ensure_dir(dir).map_err(Failure::at("write"))?;
    let summary_path = remove_old_summary(dir)?;
    let imported =
        crate::import::read_track_file(&req.track, req.options.ball_diameter_m, req.units)
            .map_err(Failure::at("track"))?;
    let audio = req
        .audio
        .as_deref()
        .map(crate::audio::decode::decode_any)
        .transpose()
        .map_err(Failure::at("audio"))?
        .map(|t| {
            let det = detect(
                &t.samples,
                t.sample_rate as f64,
                &detector(req.options.onset),
            );
            (t, det)
        });
    crate::video::track::write_rows_csv(&imported.rows, &dir.join("track.csv"))
        .map_err(Failure::at("write"))?;
    let mut analysis = super::analyze(
        &imported.rows,
        audio.as_ref().map(|(t, d)| (t, d)),
        &req.options,
    )
    .map_err(Failure::at("analysis"))?;
    if let Some((t, _)) = &audio {
        for w in t.warnings.iter().rev() {
            analysis.warnings.insert(0, format!("audio: {w}"));
        }
    }
    check_estimates(&analysis, &req.track, dir)?;
    let title = req
        .track
        .file_name()
        .map_or_else(|| "track".to_string(), |n| n.to_string_lossy().into_owned());
    let mut written = vec![dir.join("track.csv")];
    written.extend(write_analysis_outputs(
        &analysis,
        audio.as_ref(),
        &title,
        dir,
    )?);
    let input = json!({
        "track_file": {
            "path": req.track.display().to_string(),
            "read_as": imported.format,
            "rows": imported.rows.len(),
            "positions": imported.rows.iter().filter(|r| r.detection.is_some()).count(),
        },
        "audio": audio.as_ref().map(audio_json),
    });
    let summary = write_summary(&analysis, input, &mut written, &summary_path)?;
    Ok(ImportOutcome {
        imported,
        audio,
        analysis,
        summary,
        written,
    })
}
