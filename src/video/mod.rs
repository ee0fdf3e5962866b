//! Video decoding with OpenCV's FFmpeg backend (feature `video`); the only module that opens a
//! video file. Frames are streamed one at a time into one reused buffer.
//!
//! Frame times: for .mp4/.mov the exact presentation time of every frame from the container's
//! sample tables and edit list ([`crate::isobmff::video_frame_times`]), which holds for a phone's
//! variable frame rate; elsewhere OpenCV's position property, whose failures (0 for the last
//! frames that H.264 flushes from its B-frame decoder, BUILD-NOTES) are repaired by extending the
//! recent frame interval. A frame that repeats the previous one (a 30 fps clip re-encoded at
//! 60 fps) is flagged as a duplicate: no new measurement.

use crate::error::{Error, Result};
use opencv::core::{Mat, MatTraitConst, MatTraitConstManual};
use opencv::prelude::{VideoCaptureTrait, VideoCaptureTraitConst};
use opencv::videoio;
use std::path::{Path, PathBuf};

pub mod render;
pub mod track;

/// What a video file says of itself.
#[derive(Debug, Clone, serde::Serialize)]
pub struct VideoInfo {
    pub path: String,
    /// Frame size after the rotation OpenCV applies (px).
    pub width: usize,
    pub height: usize,
    /// The container's nominal frame rate (Hz).
    pub nominal_fps: f64,
    /// The container's frame count (may differ from the frames decoded).
    pub frame_count: usize,
    /// Nominal duration (s).
    pub duration_s: f64,
    /// Where the frame times come from.
    pub timestamps: String,
}

/// One decoded frame, borrowed from the reader.
pub struct Frame<'a> {
    pub index: usize,
    /// Presentation time (s) on the movie's timeline.
    pub t_s: f64,
    /// True when the frame repeats the previous one (no new measurement).
    pub duplicate: bool,
    /// BGR, 8 bits per channel, rows of `width * 3` bytes.
    pub bgr: &'a [u8],
    pub width: usize,
    pub height: usize,
}

/// A streaming reader.
pub struct VideoReader {
    cap: videoio::VideoCapture,
    info: VideoInfo,
    table: Option<Vec<f64>>,
    mat: Mat,
    buf: Vec<u8>,
    /// The previous frame's sampled rows and the last four frames' changes, for the duplicate
    /// test.
    prev_rows: Vec<u8>,
    changes: [Option<u64>; 4],
    index: usize,
    last_t: Option<f64>,
    recent_dt: Vec<f64>,
    /// Frames whose OpenCV position had to be repaired.
    pub repaired: usize,
    /// Largest disagreement between the container's table and OpenCV's position (s).
    pub table_vs_opencv_s: f64,
}

fn fail(path: &Path, message: impl Into<String>) -> Error {
    Error::Video {
        path: path.display().to_string(),
        message: message.into(),
    }
}

fn cv(path: &Path) -> impl Fn(opencv::Error) -> Error + '_ {
    move |e| fail(path, format!("OpenCV: {}", e.message))
}

impl VideoReader {
    /// Opens a video; errors say what was found.
    pub fn open(path: &Path) -> Result<Self> {
        if !path.exists() {
            return Err(fail(path, "no such file"));
        }
        if path.is_dir() {
            return Err(fail(path, "a folder, not a video file"));
        }
        if std::fs::metadata(path).is_ok_and(|m| m.len() == 0) {
            return Err(fail(path, "the file is empty (0 bytes)"));
        }
        let name = path.to_string_lossy().into_owned();
        let cap = videoio::VideoCapture::from_file(&name, videoio::CAP_FFMPEG).map_err(cv(path))?;
        if !cap.is_opened().map_err(cv(path))? {
            return Err(fail(path, why_not_a_video(path)));
        }
        let g = |p| cap.get(p).unwrap_or(0.0);
        let width = g(videoio::CAP_PROP_FRAME_WIDTH) as usize;
        let height = g(videoio::CAP_PROP_FRAME_HEIGHT) as usize;
        let nominal_fps = g(videoio::CAP_PROP_FPS);
        let frame_count = g(videoio::CAP_PROP_FRAME_COUNT).max(0.0) as usize;
        if width == 0 || height == 0 {
            return Err(fail(path, "the file has no video stream with a frame size"));
        }
        let table =
            crate::isobmff::read_moov(path).and_then(|m| crate::isobmff::video_frame_times(&m));
        let table = table.filter(|t| !t.is_empty());
        let duration_s = match &table {
            Some(t) if t.len() > 1 => {
                t[t.len() - 1] - t[0] + (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64
            }
            _ if nominal_fps > 0.0 => frame_count as f64 / nominal_fps,
            _ => 0.0,
        };
        let info = VideoInfo {
            path: name,
            width,
            height,
            nominal_fps,
            frame_count,
            duration_s,
            timestamps: if table.is_some() {
                "container sample tables (exact)".into()
            } else {
                "OpenCV position, repaired where it fails".into()
            },
        };
        Ok(VideoReader {
            cap,
            info,
            table,
            mat: Mat::default(),
            buf: Vec::new(),
            prev_rows: Vec::new(),
            changes: [None; 4],
            index: 0,
            last_t: None,
            recent_dt: Vec::new(),
            repaired: 0,
            table_vs_opencv_s: 0.0,
        })
    }

    pub fn info(&self) -> &VideoInfo {
        &self.info
    }

    /// The number of frames the container's sample table lists (None without a table).
    pub fn listed_frames(&self) -> Option<usize> {
        self.table.as_ref().map(|t| t.len())
    }

    pub fn path(&self) -> PathBuf {
        PathBuf::from(&self.info.path)
    }

    /// The typical recent frame interval (s).
    fn typical_dt(&self) -> f64 {
        if self.recent_dt.is_empty() {
            if self.info.nominal_fps > 0.0 {
                1.0 / self.info.nominal_fps
            } else {
                1.0 / 30.0
            }
        } else {
            let mut v = self.recent_dt.clone();
            v.sort_by(|a, b| a.total_cmp(b));
            v[v.len() / 2]
        }
    }

    /// The next frame, or None at the end.
    pub fn next_frame(&mut self) -> Result<Option<Frame<'_>>> {
        let path = Path::new(&self.info.path);
        let ok = self.cap.read(&mut self.mat).map_err(cv(path))?;
        if !ok || self.mat.empty() {
            return Ok(None);
        }
        let (w, h) = (self.mat.cols() as usize, self.mat.rows() as usize);
        let channels = self.mat.channels() as usize;
        if channels != 3 {
            return Err(fail(
                path,
                format!("frames have {channels} channels; expected BGR"),
            ));
        }
        // With the container's table, OpenCV's position is only read for the first frames, to
        // check the two agree (the query is not free on every frame).
        let pos_ms = if self.table.is_none() || self.index < 30 {
            self.cap.get(videoio::CAP_PROP_POS_MSEC).unwrap_or(0.0)
        } else {
            0.0
        };
        // The frame is read in place from the decoder's buffer when it is continuous (it is,
        // for FFmpeg's output); only a strided one is copied.
        let continuous = self.mat.is_continuous();
        if !continuous {
            self.buf.clear();
            for r in 0..h as i32 {
                let row = self.mat.row(r).map_err(cv(path))?;
                let row = row.try_clone().map_err(cv(path))?;
                self.buf
                    .extend_from_slice(row.data_bytes().map_err(cv(path))?);
            }
        }
        let from_cv = pos_ms / 1000.0;
        let t = match self.table.as_ref().and_then(|t| t.get(self.index)) {
            Some(&t) => {
                if from_cv > 0.0 {
                    self.table_vs_opencv_s = self.table_vs_opencv_s.max((t - from_cv).abs());
                }
                t
            }
            None => match self.last_t {
                Some(last) if from_cv.is_nan() || from_cv <= last => {
                    // OpenCV's position failed (0 for flushed frames, or not increasing).
                    self.repaired += 1;
                    last + self.typical_dt()
                }
                _ => from_cv,
            },
        };
        if let Some(last) = self.last_t {
            let dt = t - last;
            if dt > 0.0 {
                self.recent_dt.push(dt);
                if self.recent_dt.len() > 15 {
                    self.recent_dt.remove(0);
                }
            }
        }
        self.last_t = Some(t);
        let bgr: &[u8] = if continuous {
            self.mat.data_bytes().map_err(cv(path))?
        } else {
            &self.buf
        };
        // Duplicates: a re-encoded repeat differs from its original only by the encoder's small
        // residuals, and repeats come in a cadence (every other frame for 30 fps shown at 60):
        // a frame is a repeat when its change is under a tenth of the frame before's, and the
        // same held two frames earlier. One small change alone (after a keyframe, or as the ball
        // slows) is no repeat.
        let change = change_and_keep(&mut self.prev_rows, bgr, w * 3);
        let c = &mut self.changes;
        c.rotate_left(1);
        c[3] = change;
        let small_after_big = |small: Option<u64>, big: Option<u64>| matches!((small, big), (Some(s), Some(b)) if b > MIN_CHANGE && s * 10 <= b);
        let duplicate = small_after_big(c[3], c[2]) && small_after_big(c[1], c[0]);
        let index = self.index;
        self.index += 1;
        Ok(Some(Frame {
            index,
            t_s: t,
            duplicate,
            bgr,
            width: w,
            height: h,
        }))
    }

    /// Skips one frame without converting it (cheaper than reading it); false at the end.
    pub fn skip_frame(&mut self) -> Result<bool> {
        let path = self.path();
        let ok = self.cap.grab().map_err(cv(&path))?;
        if ok {
            self.index += 1;
            self.prev_rows.clear();
            self.changes = [None; 4];
        }
        Ok(ok)
    }
}

/// What a file that FFmpeg cannot open as a video is, as far as its first bytes tell.
fn why_not_a_video(path: &Path) -> &'static str {
    use std::io::Read;
    if crate::isobmff::lacks_movie_box(path) {
        return "an MP4/MOV file without its index (no moov box): the recording was cut short \
                before the camera finished writing it, and cannot be decoded; copy or export it \
                again from the phone";
    }
    let mut head = [0u8; 12];
    let n = std::fs::File::open(path)
        .and_then(|mut f| f.read(&mut head))
        .unwrap_or(0);
    let head = &head[..n];
    let sound = (head.len() >= 12 && &head[0..4] == b"RIFF" && &head[8..12] == b"WAVE")
        || head.starts_with(b"ID3")
        || head.starts_with(b"fLaC")
        || head.starts_with(b"OggS")
        || (head.len() >= 2 && head[0] == 0xFF && head[1] & 0xE0 == 0xE0);
    if sound {
        "a sound file, not a video: `ricochet impacts` reads it alone, or pass it with --audio \
         beside the video"
    } else {
        "not a video that FFmpeg can decode (is it a video file?)"
    }
}

/// Every eighth row of a frame is compared with the previous frame's.
const DUPLICATE_ROW_STEP: usize = 8;

/// Least change of the previous frame for the comparison to mean anything (a few pixels of a
/// moving ball).
const MIN_CHANGE: u64 = 200;

/// Grey levels of difference that count as no change (decoder rounding).
const CHANGE_FLOOR: u8 = 2;

/// How much a frame changed from the one whose rows were kept (the sum over the sampled rows of
/// the byte differences beyond [`CHANGE_FLOOR`]; None when nothing comparable was kept), keeping
/// this frame's rows in their place: one pass over the sampled rows.
fn change_and_keep(kept: &mut Vec<u8>, frame: &[u8], row_bytes: usize) -> Option<u64> {
    let rows = frame.len() / row_bytes.max(1);
    let len = rows.div_ceil(DUPLICATE_ROW_STEP) * row_bytes;
    let comparable = kept.len() == len && len > 0;
    if !comparable {
        kept.clear();
        kept.resize(len, 0);
    }
    let mut total = 0u64;
    for (k, r) in (0..rows).step_by(DUPLICATE_ROW_STEP).enumerate() {
        let a = &mut kept[k * row_bytes..(k + 1) * row_bytes];
        let b = &frame[r * row_bytes..(r + 1) * row_bytes];
        // In chunks whose sum fits u16 (64 × 253), which the compiler vectorises.
        for (ca, cb) in a.chunks_mut(64).zip(b.chunks(64)) {
            let mut sum = 0u16;
            for (x, y) in ca.iter_mut().zip(cb) {
                sum += x.abs_diff(*y).saturating_sub(CHANGE_FLOOR) as u16;
                *x = *y;
            }
            total += sum as u64;
        }
    }
    comparable.then_some(total)
}

/// Writes BGR frames to a video file (H.264 in .mp4 by default).
pub struct VideoWriter {
    writer: videoio::VideoWriter,
    mat: Mat,
    path: PathBuf,
}

impl VideoWriter {
    /// Creates a writer; `fourcc` like "avc1" (H.264), "mp4v", "MJPG".
    pub fn create(
        path: &Path,
        fourcc: &str,
        fps: f64,
        width: usize,
        height: usize,
    ) -> Result<Self> {
        let c: Vec<char> = fourcc.chars().collect();
        if c.len() != 4 {
            return Err(fail(
                path,
                format!("a fourcc has four characters, not '{fourcc}'"),
            ));
        }
        let code = videoio::VideoWriter::fourcc(c[0], c[1], c[2], c[3]).map_err(cv(path))?;
        let size = opencv::core::Size::new(width as i32, height as i32);
        let writer =
            videoio::VideoWriter::new(path.to_string_lossy().into_owned(), code, fps, size, true)
                .map_err(cv(path))?;
        if !opencv::prelude::VideoWriterTraitConst::is_opened(&writer).map_err(cv(path))? {
            return Err(fail(path, format!("cannot write a {fourcc} video here")));
        }
        let mat = Mat::new_rows_cols_with_default(
            height as i32,
            width as i32,
            opencv::core::CV_8UC3,
            opencv::core::Scalar::all(0.0),
        )
        .map_err(cv(path))?;
        Ok(VideoWriter {
            writer,
            mat,
            path: path.to_path_buf(),
        })
    }

    /// Appends one BGR frame of the writer's size.
    pub fn write(&mut self, bgr: &[u8]) -> Result<()> {
        let path = self.path.clone();
        let dst =
            opencv::prelude::MatTraitManual::data_bytes_mut(&mut self.mat).map_err(cv(&path))?;
        if dst.len() != bgr.len() {
            return Err(fail(&path, "a frame of the wrong size"));
        }
        dst.copy_from_slice(bgr);
        opencv::prelude::VideoWriterTrait::write(&mut self.writer, &self.mat).map_err(cv(&path))
    }

    /// Finishes the file.
    pub fn finish(mut self) -> Result<()> {
        let path = self.path.clone();
        opencv::prelude::VideoWriterTrait::release(&mut self.writer).map_err(cv(&path))
    }
}
