//! Audio decoding: a WAV with hound, everything else (the audio track of .mp4/.mov/.mkv, MP3,
//! FLAC, Ogg Vorbis) with symphonia; several channels are averaged to mono.
//!
//! Time 0 of the audio is time 0 of the movie: for ISO-BMFF files the audio track's edit list is
//! applied (its leading empty edits and the encoder priming it skips, see [`crate::isobmff`]);
//! elsewhere the first packet's timestamp and the decoder's trim fields.

use super::AudioTrack;
use crate::error::{Error, Result};
use crate::isobmff::audio_timing_of_file;
use std::path::Path;
use symphonia::core::codecs::audio::AudioDecoderOptions;
use symphonia::core::errors::Error as SymError;
use symphonia::core::formats::probe::Hint;
use symphonia::core::formats::{FormatOptions, TrackType};
use symphonia::core::io::MediaSourceStream;
use symphonia::core::meta::MetadataOptions;

fn fail(path: &Path, message: impl Into<String>) -> Error {
    Error::Audio {
        path: path.display().to_string(),
        message: message.into(),
    }
}

/// Decodes the audio of `path` to mono f32 with its timing.
pub fn decode(path: &Path) -> Result<AudioTrack> {
    if !path.exists() {
        return Err(fail(path, "no such file"));
    }
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let mut track = if ext == "wav" || ext == "wave" {
        decode_wav(path)?
    } else {
        decode_symphonia(path, &ext)?
    };
    track.check_levels();
    Ok(track)
}

fn decode_wav(path: &Path) -> Result<AudioTrack> {
    let reader = hound::WavReader::open(path).map_err(|e| {
        fail(
            path,
            format!("not a readable WAV file ({e}); check the file or convert it"),
        )
    })?;
    let spec = reader.spec();
    let channels = spec.channels.max(1) as usize;
    let interleaved: Vec<f32> = match spec.sample_format {
        hound::SampleFormat::Float => reader
            .into_samples::<f32>()
            .collect::<std::result::Result<_, _>>()
            .map_err(|e| fail(path, format!("the WAV data is damaged: {e}")))?,
        hound::SampleFormat::Int => {
            let scale = 1.0 / (1u64 << (spec.bits_per_sample.clamp(1, 32) - 1)) as f32;
            reader
                .into_samples::<i32>()
                .map(|s| s.map(|v| v as f32 * scale))
                .collect::<std::result::Result<_, _>>()
                .map_err(|e| fail(path, format!("the WAV data is damaged: {e}")))?
        }
    };
    Ok(AudioTrack {
        samples: mix_to_mono(&interleaved, channels),
        sample_rate: spec.sample_rate,
        t0_s: 0.0,
        channels,
        codec: format!("PCM {} bit", spec.bits_per_sample),
        source: path.display().to_string(),
        warnings: Vec::new(),
    })
}

fn mix_to_mono(interleaved: &[f32], channels: usize) -> Vec<f32> {
    if channels <= 1 {
        return interleaved.to_vec();
    }
    interleaved
        .chunks_exact(channels)
        .map(|fr| fr.iter().sum::<f32>() / channels as f32)
        .collect()
}

fn decode_symphonia(path: &Path, ext: &str) -> Result<AudioTrack> {
    let file = std::fs::File::open(path).map_err(|e| fail(path, format!("cannot open: {e}")))?;
    let mss = MediaSourceStream::new(Box::new(file), Default::default());
    let mut hint = Hint::new();
    if !ext.is_empty() {
        hint.with_extension(ext);
    }
    let mut format = symphonia::default::get_probe()
        .probe(
            &hint,
            mss,
            FormatOptions::default(),
            MetadataOptions::default(),
        )
        .map_err(|e| {
            fail(
                path,
                format!("not a media file that ricochet can read ({e})"),
            )
        })?;
    let track = format.default_track(TrackType::Audio).ok_or_else(|| {
        fail(
            path,
            "the file has no audio stream: record with sound, or give the sound as a separate file",
        )
    })?;
    let track_id = track.id;
    let time_base = track.time_base;
    let params = track
        .codec_params
        .as_ref()
        .and_then(|p| p.audio())
        .ok_or_else(|| fail(path, "the audio stream has no codec parameters"))?
        .clone();
    let codec_name = symphonia::default::get_codecs()
        .get_audio_decoder(params.codec)
        .map(|d| d.codec.info.short_name.to_string())
        .unwrap_or_else(|| format!("{:?}", params.codec));
    let mut decoder = symphonia::default::get_codecs()
        .make_audio_decoder(&params, &AudioDecoderOptions::default())
        .map_err(|e| fail(path, format!("the audio codec is not supported ({e}); convert the sound to WAV (e.g. ffmpeg -i FILE sound.wav) and give that file")))?;
    let mut interleaved: Vec<f32> = Vec::new();
    let mut buf: Vec<f32> = Vec::new();
    let mut sample_rate = params.sample_rate.unwrap_or(0);
    let mut channels = params.channels.as_ref().map_or(0, |c| c.count());
    let mut first_pts: Option<(i64, usize, u32)> = None;
    let mut decode_errors = 0usize;
    loop {
        let packet = match format.next_packet() {
            Ok(Some(p)) => p,
            Ok(None) => break,
            Err(SymError::ResetRequired) => break,
            Err(SymError::IoError(e)) if e.kind() == std::io::ErrorKind::UnexpectedEof => break,
            Err(e) => return Err(fail(path, format!("the audio stream is damaged ({e})"))),
        };
        if packet.track_id != track_id {
            continue;
        }
        match decoder.decode(&packet) {
            Ok(audio) => {
                sample_rate = audio.spec().rate();
                channels = audio.spec().channels().count().max(1);
                audio.copy_to_vec_interleaved::<f32>(&mut buf);
                let frames = buf.len() / channels;
                let skip = (packet.trim_start.get() as usize).min(frames);
                let keep = frames.saturating_sub(skip + packet.trim_end.get() as usize);
                if first_pts.is_none() && keep > 0 {
                    // The first kept sample: the packet's timestamp plus the frames trimmed
                    // from its start (encoder delay that the demuxer signals, e.g. MP3, Vorbis).
                    first_pts = Some((packet.pts.get(), skip, sample_rate));
                }
                interleaved.extend_from_slice(&buf[skip * channels..(skip + keep) * channels]);
            }
            Err(SymError::DecodeError(_)) | Err(SymError::IoError(_)) => decode_errors += 1,
            Err(e) => return Err(fail(path, format!("cannot decode the audio ({e})"))),
        }
    }
    if sample_rate == 0 || channels == 0 || interleaved.is_empty() {
        return Err(fail(path, "the audio stream holds no samples"));
    }
    let mut warnings = Vec::new();
    if decode_errors > 0 {
        warnings.push(format!(
            "{decode_errors} damaged audio packets were skipped"
        ));
    }
    let pts_s = match (first_pts, time_base) {
        (Some((p, skip, rate)), Some(tb)) => {
            p as f64 * tb.numer.get() as f64 / tb.denom.get() as f64
                + skip as f64 / rate.max(1) as f64
        }
        _ => 0.0,
    };
    let t0_s = match audio_timing_of_file(path) {
        // ISO-BMFF: the edit list places media time on the movie's timeline.
        Some(timing) => pts_s + timing.presentation_offset_s(),
        None => {
            if codec_name.contains("aac") {
                warnings.push(
                    "the container states no AAC encoder delay: impact times may be late by up to one AAC frame (≈21 ms at 48 kHz)"
                        .to_string(),
                );
            }
            pts_s
        }
    };
    Ok(AudioTrack {
        samples: mix_to_mono(&interleaved, channels),
        sample_rate,
        t0_s,
        channels,
        codec: codec_name,
        source: path.display().to_string(),
        warnings,
    })
}

/// The sound of `path`: a video's through the media layer (every container FFmpeg reads, on the
/// video's timeline; feature `video`), a sound file's through hound or symphonia.
pub fn decode_any(path: &Path) -> Result<AudioTrack> {
    #[cfg(feature = "video")]
    if let Ok(rec) = crate::video::Recording::open(path) {
        return rec.audio();
    }
    decode(path)
}
