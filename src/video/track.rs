//! `ricochet track`: a video in, the ball's track out (the video edge of the pipeline).

use super::{VideoInfo, VideoReader};
use crate::error::{Error, Result};
use crate::track::background::Background;
use crate::track::clean::TrackRow;
use crate::track::tracker::{Tracker, TrackerConfig};
use crate::track::Image;
use std::path::Path;

/// Frames sampled for the background model, about 30 per second of the clip's start.
const BACKGROUND_FRAMES: usize = 15;

/// A finished track.
#[derive(Debug, Clone)]
pub struct TrackResult {
    pub info: VideoInfo,
    pub rows: Vec<TrackRow>,
    pub background: Background,
    /// The ball's colour (BGR), learnt or given.
    pub color_bgr: Option<[f64; 3]>,
    /// Frames decoded, duplicates among them.
    pub frames: usize,
    pub duplicates: usize,
    /// Effective frame rate (Hz) from the frame times.
    pub effective_fps: f64,
    pub repaired_timestamps: usize,
    /// What the user should know about the decoding (a truncated file, repaired times).
    pub warnings: Vec<String>,
}

/// Something to tell about progress (the library never sees indicatif).
pub trait Progress {
    fn start(&mut self, _total_frames: usize) {}
    fn advance(&mut self, _frames: usize) {}
    fn finish(&mut self) {}
}

/// No progress reports.
pub struct Silent;
impl Progress for Silent {}

fn build_background(path: &Path) -> Result<Background> {
    let mut reader = VideoReader::open(path)?;
    let fps = reader.info().nominal_fps;
    let stride = ((fps / 30.0).round() as usize).max(1);
    let (mut frames, mut w, mut h) = (Vec::new(), 0, 0);
    let mut k = 0usize;
    while frames.len() < BACKGROUND_FRAMES {
        if k % stride != 0 {
            // Frames between the samples are decoded but not converted.
            if !reader.skip_frame()? {
                break;
            }
            k += 1;
            continue;
        }
        let Some(f) = reader.next_frame()? else { break };
        w = f.width;
        h = f.height;
        frames.push(f.bgr.to_vec());
        k += 1;
    }
    if frames.is_empty() {
        return Err(no_frames(path, reader.listed_frames()));
    }
    let refs: Vec<&[u8]> = frames.iter().map(|f| f.as_slice()).collect();
    Background::median(&refs, w, h).ok_or_else(|| Error::Video {
        path: path.display().to_string(),
        message: "the frames change size".into(),
    })
}

/// No frame could be decoded; `listed` is the container's frame count when it has a table.
fn no_frames(path: &Path, listed: Option<usize>) -> Error {
    Error::Video {
        path: path.display().to_string(),
        message: match listed {
            Some(n) if n > 0 => format!(
                "none of the {n} frames its index lists can be decoded: the file was cut short (copy or export it again)"
            ),
            _ => "the video has no frames that can be decoded (is it truncated?)".into(),
        },
    }
}

/// Tracks the ball through a video.
pub fn track_video(
    path: &Path,
    cfg: TrackerConfig,
    progress: &mut dyn Progress,
) -> Result<TrackResult> {
    let background = build_background(path)?;
    let mut reader = VideoReader::open(path)?;
    let info = reader.info().clone();
    let mut tracker = Tracker::new(background.clone(), cfg);
    let mut rows: Vec<TrackRow> = Vec::new();
    let mut duplicates = 0;
    progress.start(info.frame_count);
    while let Some(f) = reader.next_frame()? {
        let mut row = TrackRow {
            t_s: f.t_s,
            frame: f.index,
            detection: None,
            duplicate: f.duplicate,
        };
        if f.duplicate {
            duplicates += 1;
        } else if let Some(img) = Image::new(f.bgr, f.width, f.height) {
            for (idx, det) in tracker.process(f.index, f.t_s, &img) {
                if idx == f.index {
                    row.detection = Some(det);
                } else if let Some(r) = rows.iter_mut().rev().take(8).find(|r| r.frame == idx) {
                    r.detection = Some(det);
                }
            }
        }
        rows.push(row);
        progress.advance(1);
    }
    progress.finish();
    let frames = rows.len();
    if frames == 0 {
        return Err(no_frames(path, reader.listed_frames()));
    }
    let found = rows.iter().filter(|r| r.detection.is_some()).count();
    if found == 0 {
        return Err(Error::Video {
            path: path.display().to_string(),
            message: format!(
                "no moving ball found in {frames} frames ({}×{} px): is the ball in view and moving, and the camera still? --ball-color can narrow the search",
                info.width, info.height
            ),
        });
    }
    let effective_fps = if frames > 1 {
        (frames - 1) as f64 / (rows[frames - 1].t_s - rows[0].t_s).max(1e-9)
    } else {
        info.nominal_fps
    };
    let mut warnings = Vec::new();
    if let Some(listed) = reader.listed_frames() {
        // The decoder may hold back the last frame or two of a complete file.
        if frames + 2 < listed {
            warnings.push(format!(
                "the file ends after {frames} of the {listed} frames its index lists (cut short?): the track stops at {:.3} s",
                rows[frames - 1].t_s
            ));
        }
    }
    if reader.repaired > 0 {
        warnings.push(format!(
            "{} frame times were repaired (OpenCV gave none)",
            reader.repaired
        ));
    }
    Ok(TrackResult {
        warnings,
        color_bgr: tracker.color(),
        repaired_timestamps: reader.repaired,
        info,
        rows,
        background,
        frames,
        duplicates,
        effective_fps,
    })
}

/// Draws the track over the background image and writes it as a PNG (via a temporary name).
pub fn write_track_png(result: &TrackResult, path: &Path) -> Result<()> {
    use opencv::core::{Mat, Point, Scalar};
    use opencv::imgproc;
    use opencv::prelude::MatTraitManual;
    let fail = |e: opencv::Error| Error::Figure {
        path: path.display().to_string(),
        message: e.message,
    };
    let bg = &result.background;
    let mut mat = Mat::new_rows_cols_with_default(
        bg.height as i32,
        bg.width as i32,
        opencv::core::CV_8UC3,
        Scalar::all(0.0),
    )
    .map_err(fail)?;
    mat.data_bytes_mut().map_err(fail)?.copy_from_slice(&bg.bgr);
    let pts: Vec<(f64, f64, f64)> = result
        .rows
        .iter()
        .filter_map(|r| r.detection.map(|d| (d.x_px, d.y_px, d.diameter_px)))
        .collect();
    let thick = ((bg.width as f64 / 640.0).round() as i32).max(1);
    for w in pts.windows(2) {
        let a = Point::new(w[0].0.round() as i32, w[0].1.round() as i32);
        let b = Point::new(w[1].0.round() as i32, w[1].1.round() as i32);
        imgproc::line(
            &mut mat,
            a,
            b,
            Scalar::new(0.0, 200.0, 255.0, 0.0),
            thick,
            imgproc::LINE_AA,
            0,
        )
        .map_err(fail)?;
    }
    for &(x, y, d) in &pts {
        let c = Point::new(x.round() as i32, y.round() as i32);
        imgproc::circle(
            &mut mat,
            c,
            ((d / 2.0).round() as i32).max(2),
            Scalar::new(0.0, 0.0, 255.0, 0.0),
            thick,
            imgproc::LINE_AA,
            0,
        )
        .map_err(fail)?;
    }
    let label = format!(
        "{} detections of {} frames; x right, y down [px]",
        pts.len(),
        result.frames
    );
    imgproc::put_text(
        &mut mat,
        &label,
        Point::new(10, 24),
        imgproc::FONT_HERSHEY_SIMPLEX,
        0.6 * thick as f64,
        Scalar::new(255.0, 255.0, 255.0, 0.0),
        thick,
        imgproc::LINE_AA,
        false,
    )
    .map_err(fail)?;
    let tmp = path.with_file_name(".partial.track.png");
    let ok = opencv::imgcodecs::imwrite(
        tmp.to_string_lossy().into_owned(),
        &mat,
        &opencv::core::Vector::new(),
    )
    .map_err(fail)?;
    if !ok {
        return Err(Error::Figure {
            path: path.display().to_string(),
            message: "the PNG encoder refused the image".into(),
        });
    }
    crate::report::commit(&tmp, path)
}

/// Writes `track.csv`: `t_s,frame,x_px,y_px,diameter_px,score`, gaps as empty fields.
pub fn write_track_csv(result: &TrackResult, path: &Path) -> Result<()> {
    crate::report::write_atomic(path, |w| {
        let mut out = csv::Writer::from_writer(w);
        out.write_record(["t_s", "frame", "x_px", "y_px", "diameter_px", "score"])?;
        for r in &result.rows {
            let (x, y, d, s) = match r.detection {
                Some(d) => (
                    format!("{:.3}", d.x_px),
                    format!("{:.3}", d.y_px),
                    format!("{:.3}", d.diameter_px),
                    format!("{:.3}", d.score),
                ),
                None => Default::default(),
            };
            out.write_record([format!("{:.6}", r.t_s), r.frame.to_string(), x, y, d, s])?;
        }
        out.flush()
    })
}
