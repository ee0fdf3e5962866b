//! A recording on disk: the video's track and the sound (of the video, or of a separate file).

use crate::audio::impacts::{detect, Detection as AudioDetection, DetectorConfig};
use crate::audio::AudioTrack;
use crate::error::{Error, Result};
use crate::track::tracker::TrackerConfig;
use crate::video::track::{track_video, Progress, TrackResult};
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
pub fn load(video: &Path, audio: Option<&Path>, cfg: TrackerConfig, progress: &mut dyn Progress) -> Result<Recording> {
    if !video.exists() {
        return Err(Error::Video {
            path: video.display().to_string(),
            message: "no such file".into(),
        });
    }
    // The sound first: it is cheap, and a bad --audio file should fail before a long decode.
    let (sound, audio_note) = match audio {
        Some(p) => (Some(crate::audio::decode::decode(p)?), None),
        None => match crate::audio::decode::decode(video) {
            Ok(t) => (Some(t), None),
            Err(e) => (None, Some(format!("no usable sound in the video ({e})"))),
        },
    };
    let audio = sound.map(|t| {
        let det = detect(&t.samples, t.sample_rate as f64, &DetectorConfig::default());
        (t, det)
    });
    let track = track_video(video, cfg, progress)?;
    Ok(Recording {
        track,
        audio,
        audio_note,
    })
}
