//! The media layer (feature `video`): a recording opened once through libav (FFmpeg, via
//! `ffmpeg-next`), whatever its container (MP4/MOV, Matroska/WebM, AVI, MPEG-TS, …), and the only
//! module that opens a media file.
//!
//! - [`Recording::open`] reads what the container says: streams, display matrix, frame count,
//!   camera-timing tags ([`crate::camera_tags`]);
//! - [`Recording::frames`] streams the first video stream's frames in display order with their
//!   presentation times from the demuxer (edit lists applied, a phone's variable frame rate as
//!   recorded), converted to BGR and turned as a player shows them ([`crate::orientation`]): the
//!   decoder's own rotation is not used (OpenCV 4.6 turns ±90° the wrong way, BUILD-NOTES);
//! - [`Recording::audio`] decodes the first audio stream on the same timeline.
//!
//! Times: t = pts · time base − the video stream's first presentation time, the same for sound
//! and picture: 0 is the first frame, whatever the container (ISO-BMFF edit lists are applied by
//! the demuxer first).

use crate::camera_tags::CameraTags;
use crate::error::{Error, Result};
use crate::orientation::{DisplayMatrix, Orientation};
use ffmpeg_next as ff;
use std::path::{Path, PathBuf};

mod audio;
mod bgr;
mod depth;
mod frames;
pub mod render;
pub mod track;
pub mod warp;
mod writer;

pub use frames::{Frame, VideoReader};
pub use writer::VideoWriter;

/// What a video file says of itself.
#[derive(Debug, Clone, serde::Serialize)]
pub struct VideoInfo {
    pub path: String,
    /// Frame size as displayed, after the display matrix (px).
    pub width: usize,
    pub height: usize,
    /// Frame size as stored (px): the sensor's rows are the stored rows.
    pub stored_width: usize,
    pub stored_height: usize,
    /// The container's nominal frame rate (Hz).
    pub nominal_fps: f64,
    /// The frames the container lists (0 when it does not say; may differ from those decoded).
    pub frame_count: usize,
    /// Duration of the video stream (s).
    pub duration_s: f64,
    /// Where the frame times come from.
    pub timestamps: String,
    /// The tick of the video stream's clock (s): 0.001 for Matroska's milliseconds.
    pub clock_tick_s: f64,
    /// The container (FFmpeg's demuxer name) and the video codec.
    pub container: String,
    pub codec: String,
    /// The display matrix: the clockwise turn a player applies, and whether it mirrors.
    pub rotation_cw_deg: f64,
    pub mirrored: bool,
    /// The direction the sensor's readout (its stored rows) sweeps the displayed frame.
    pub readout_axis: crate::timing::ReadoutAxis,
    /// The camera's timing and identity, as the file states them (absent: null).
    pub camera: CameraTags,
}

/// The first audio stream of a recording, as the container describes it.
#[derive(Debug, Clone, serde::Serialize)]
pub struct AudioStreamInfo {
    pub index: usize,
    pub codec: String,
    pub sample_rate: u32,
    pub channels: usize,
}

/// A media file opened once: what its container says, and the demuxer for the first decoding
/// pass.
pub struct Recording {
    pub info: VideoInfo,
    pub audio: Option<AudioStreamInfo>,
    /// What the user should know about the file before any frame (a second video stream, a
    /// display matrix that is no quarter turn).
    pub warnings: Vec<String>,
    pub(crate) video_stream: usize,
    pub(crate) orientation: Orientation,
    /// Subtracted from every time (s): the video's first presentation time.
    pub(crate) origin_s: f64,
    /// In a mutex so that a recording can be shared between threads (the sound decoded while
    /// the frames are read); only [`Recording::frames`] takes it, through `&mut`.
    input: std::sync::Mutex<Option<ff::format::context::Input>>,
    /// The file as given: `info.path` is its name as text, lossy where it is no UTF-8.
    file: PathBuf,
}

pub(crate) fn fail(path: &Path, message: impl Into<String>) -> Error {
    Error::Video {
        path: path.display().to_string(),
        message: message.into(),
    }
}

/// libav is initialised once; its own log lines are silenced in favour of ricochet's messages
/// unless `RICOCHET_FFMPEG_LOGLEVEL` gives a level (16 = errors, 24 = warnings, 32 = info).
pub(crate) fn init() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = ff::init();
        let level = std::env::var("RICOCHET_FFMPEG_LOGLEVEL")
            .ok()
            .and_then(|v| v.trim().parse::<i32>().ok())
            .unwrap_or(ff::ffi::AV_LOG_QUIET);
        unsafe { ff::ffi::av_log_set_level(level) };
    });
}

fn check_is_a_file(path: &Path) -> Result<()> {
    if !path.exists() {
        return Err(fail(path, "no such file"));
    }
    if path.is_dir() {
        return Err(fail(path, "a folder, not a video file"));
    }
    if std::fs::metadata(path).is_ok_and(|m| m.len() == 0) {
        return Err(fail(path, "the file is empty (0 bytes)"));
    }
    Ok(())
}

/// Opens the demuxer; an error says what the file is instead, as far as its bytes tell.
pub(crate) fn open_input(path: &Path) -> Result<ff::format::context::Input> {
    open_input_of(path, None)
}

/// [`open_input`], the streams' parameters probed for `kind` alone when it is given: the other
/// streams are discarded first, so that opening a video for its sound does not decode its first
/// frames to learn the picture's pixel format and the H.264 reorder delay (14 ms at 1080p), and
/// their packets are not read.
///
/// The path goes to libav as its bytes: a name that is not UTF-8 (an old camera's or card's)
/// opens like any other.
pub(crate) fn open_input_of(
    path: &Path,
    kind: Option<ff::media::Type>,
) -> Result<ff::format::context::Input> {
    use std::os::unix::ffi::OsStrExt;
    init();
    check_is_a_file(path)?;
    let not_read = || fail(path, why_not_a_video(path));
    let c_path = std::ffi::CString::new(path.as_os_str().as_bytes()).map_err(|_| not_read())?;
    let null = std::ptr::null_mut();
    // SAFETY: libav's documented open sequence; on failure the context is closed (or was never
    // made) before returning, on success it is owned by the returned Input.
    unsafe {
        let mut ps = null as *mut ff::ffi::AVFormatContext;
        if ff::ffi::avformat_open_input(&mut ps, c_path.as_ptr(), null as _, null) < 0 {
            return Err(not_read());
        }
        if let Some(kind) = kind {
            let kind: ff::ffi::AVMediaType = kind.into();
            for i in 0..(*ps).nb_streams as usize {
                let st = *(*ps).streams.add(i);
                if (*(*st).codecpar).codec_type != kind {
                    (*st).discard = ff::ffi::AVDiscard::AVDISCARD_ALL;
                }
            }
        }
        if ff::ffi::avformat_find_stream_info(ps, null) < 0 {
            ff::ffi::avformat_close_input(&mut ps);
            return Err(not_read());
        }
        Ok(ff::format::context::Input::wrap(ps))
    }
}

fn rational(r: ff::Rational) -> f64 {
    if r.denominator() == 0 {
        0.0
    } else {
        r.numerator() as f64 / r.denominator() as f64
    }
}

fn codec_name(id: ff::codec::Id) -> String {
    ff::codec::decoder::find(id).map_or_else(
        || format!("{id:?}").to_lowercase(),
        |c| c.name().to_string(),
    )
}

/// The time origin (s): the video stream's first presentation time, so that every container's
/// timeline starts at the first frame (a remux to Matroska shifts both streams by the AAC priming;
/// an MPEG transport stream's clock starts anywhere).
fn origin_of(input: &ff::format::context::Input, video: usize) -> f64 {
    input
        .stream(video)
        .filter(|s| s.start_time() != ff::ffi::AV_NOPTS_VALUE)
        .map_or(0.0, |s| s.start_time() as f64 * rational(s.time_base()))
}

/// The container's and the video stream's tags, and the first packets of telemetry streams;
/// true when packets were read (the demuxer is then past the file's start).
fn camera_tags(input: &mut ff::format::context::Input, video: usize) -> (CameraTags, bool) {
    let mut pairs: Vec<(String, String)> = input
        .metadata()
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    if let Some(s) = input.stream(video) {
        pairs.extend(
            s.metadata()
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string())),
        );
    }
    let mut tags = CameraTags::from_metadata(pairs.iter().map(|(k, v)| (k.as_str(), v.as_str())));
    // GoPro's GPMF and Google's CAMM travel as data streams; their first packets say it.
    let telemetry: Vec<(usize, &'static str)> = input
        .streams()
        .filter_map(|s| {
            let tag = unsafe { (*(*s.as_ptr()).codecpar).codec_tag }.to_le_bytes();
            match &tag {
                b"gpmd" => Some((s.index(), "gpmf")),
                b"camm" => Some((s.index(), "camm")),
                _ => None,
            }
        })
        .collect();
    if telemetry.is_empty() {
        return (tags, false);
    }
    let mut seen = 0;
    for (stream, packet) in input.packets() {
        if let Some((_, kind)) = telemetry.iter().find(|(i, _)| *i == stream.index()) {
            if let Some(data) = packet.data() {
                match *kind {
                    "gpmf" => tags.add_gpmf(data),
                    _ => tags.add_camm(data),
                }
            }
            seen += 1;
        }
        if seen >= 8 || (tags.readout_ms.is_some() && tags.exposure_ms.is_some()) {
            break;
        }
    }
    (tags, true)
}

impl Recording {
    /// Opens a media file and reads what its container says. Errors say what was found.
    pub fn open(path: &Path) -> Result<Recording> {
        let mut input = open_input(path)?;
        let videos: Vec<usize> = input
            .streams()
            .filter(|s| {
                s.parameters().medium() == ff::media::Type::Video
                    && !s
                        .disposition()
                        .contains(ff::format::stream::Disposition::ATTACHED_PIC)
            })
            .map(|s| s.index())
            .collect();
        let Some(&video_stream) = videos.first() else {
            return Err(fail(
                path,
                if input
                    .streams()
                    .any(|s| s.parameters().medium() == ff::media::Type::Audio)
                {
                    "a sound file, not a video: `ricochet impacts` reads it alone, or pass it with --audio beside the video"
                } else {
                    "the file has no video stream"
                },
            ));
        };
        let mut warnings = Vec::new();
        if videos.len() > 1 {
            warnings.push(format!(
                "the file holds {} video streams: the first (stream {video_stream}) is used",
                videos.len()
            ));
        }
        let stream = input.stream(video_stream).expect("listed above");
        let params = stream.parameters();
        let (stored_width, stored_height) = unsafe {
            let p = params.as_ptr();
            ((*p).width.max(0) as usize, (*p).height.max(0) as usize)
        };
        if stored_width == 0 || stored_height == 0 {
            return Err(fail(path, "the file has no video stream with a frame size"));
        }
        let matrix = stream
            .side_data()
            .find(|d| d.kind() == ff::codec::packet::side_data::Type::DisplayMatrix)
            .and_then(|d| DisplayMatrix::from_side_data(d.data()))
            .unwrap_or(DisplayMatrix::NONE);
        if !matrix.exact {
            warnings.push(format!(
                "the display matrix turns the picture by {:.1}°, not a multiple of 90°: the frames are used turned by the nearest quarter turn; gravity's direction is measured from the ball's fall",
                matrix.rotation_cw_deg
            ));
        }
        let (width, height) = matrix
            .orientation
            .displayed_size(stored_width, stored_height);
        let tb = rational(stream.time_base());
        let nominal_fps = [stream.avg_frame_rate(), stream.rate()]
            .into_iter()
            .map(rational)
            .find(|f| f.is_finite() && *f > 0.0 && *f < 10_000.0)
            .unwrap_or(0.0);
        let frame_count = stream.frames().max(0) as usize;
        let duration_s = if stream.duration() > 0 {
            stream.duration() as f64 * tb
        } else if input.duration() > 0 {
            input.duration() as f64 / ff::ffi::AV_TIME_BASE as f64
        } else {
            0.0
        };
        let codec = codec_name(params.id());
        let container = input.format().name().to_string();
        let audio = input
            .streams()
            .find(|s| s.parameters().medium() == ff::media::Type::Audio)
            .map(|s| {
                let p = s.parameters();
                let (rate, channels) = unsafe {
                    let p = p.as_ptr();
                    (
                        (*p).sample_rate.max(0) as u32,
                        (*p).ch_layout.nb_channels.max(0) as usize,
                    )
                };
                AudioStreamInfo {
                    index: s.index(),
                    codec: codec_name(p.id()),
                    sample_rate: rate,
                    channels,
                }
            });
        let (camera, read_packets) = camera_tags(&mut input, video_stream);
        let origin_s = origin_of(&input, video_stream);
        let info = VideoInfo {
            path: path.display().to_string(),
            width,
            height,
            stored_width,
            stored_height,
            nominal_fps,
            frame_count,
            duration_s,
            timestamps: "container timestamps (FFmpeg demuxer)".into(),
            clock_tick_s: tb,
            container,
            codec,
            rotation_cw_deg: matrix.rotation_cw_deg,
            mirrored: matrix.mirrored,
            readout_axis: crate::timing::ReadoutAxis::of_orientation(matrix.orientation),
            camera,
        };
        Ok(Recording {
            info,
            audio,
            warnings,
            video_stream,
            orientation: matrix.orientation,
            origin_s,
            // A demuxer that has read packets is not handed on: the first pass opens its own
            // rather than trusting a seek back to the start.
            input: std::sync::Mutex::new((!read_packets).then_some(input)),
            file: path.to_path_buf(),
        })
    }

    pub fn path(&self) -> PathBuf {
        self.file.clone()
    }

    /// The symmetry applied to every stored frame to show it.
    pub fn orientation(&self) -> Orientation {
        self.orientation
    }

    /// A reader of the video's frames: the first call uses the demuxer opened by
    /// [`Recording::open`], later ones (another pass) open it anew.
    pub fn frames(&self) -> Result<VideoReader> {
        let taken = self.input.lock().unwrap_or_else(|e| e.into_inner()).take();
        let input = match taken {
            Some(i) => i,
            None => open_input(&self.path())?,
        };
        VideoReader::new(self, input)
    }

    /// The first audio stream decoded to mono on the video's timeline (see [`audio`]).
    pub fn audio(&self) -> Result<crate::audio::AudioTrack> {
        audio::decode(self)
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
