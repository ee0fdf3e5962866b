//! A recording's sound decoded by libav, for every container FFmpeg reads (AVI and WebM
//! included, which symphonia does not), on the same timeline as its video frames.
//!
//! Time 0 is the video's: the first decoded sample sits at its frame's timestamp. libav applies
//! ISO-BMFF edit lists and the encoder priming they state (the decoder drops the skipped
//! samples); a gap in the timestamps (a damaged or missing packet) is filled with silence so that
//! later samples keep their times.

use super::{fail, open_input_of, rational, Recording};
use crate::audio::AudioTrack;
use crate::error::Result;
use ff::ffi;
use ffmpeg_next as ff;

/// Gaps longer than this between one frame's end and the next frame's timestamp are filled.
const GAP_S: f64 = 0.001;
/// A gap longer than this is no gap but a broken timestamp: the samples are appended as they
/// come.
const MAX_GAP_S: f64 = 10.0;

/// Decodes the first audio stream of `rec` to mono f32.
pub fn decode(rec: &Recording) -> Result<AudioTrack> {
    let path = rec.path();
    let Some(stream_info) = rec.audio.clone() else {
        return Err(crate::Error::Audio {
            path: path.display().to_string(),
            message: "the file has no audio stream: record with sound, or give the sound as a separate file".into(),
        });
    };
    let audio_fail = |m: String| crate::Error::Audio {
        path: path.display().to_string(),
        message: m,
    };
    let mut input = open_input_of(&path, Some(ff::media::Type::Audio))
        .map_err(|e| audio_fail(e.to_string()))?;
    let index = stream_info.index;
    let st = input
        .stream(index)
        .ok_or_else(|| fail(&path, "the audio stream is gone"))?;
    let time_base_s = rational(st.time_base());
    let mut ctx = ff::codec::context::Context::from_parameters(st.parameters())
        .map_err(|e| audio_fail(format!("the audio stream cannot be read ({e})")))?;
    // The decoder moves a frame's timestamp past the samples it skips (Opus pre-skip, AAC
    // priming) only when it knows the packets' time base.
    unsafe { (*ctx.as_mut_ptr()).pkt_timebase = st.time_base().into() };
    let mut decoder = ctx.decoder().audio().map_err(|e| {
        audio_fail(format!(
            "no decoder for the audio codec {} ({e}): give the sound as a separate WAV file (--audio)",
            stream_info.codec
        ))
    })?;
    unsafe {
        let fmt = input.as_mut_ptr();
        for i in 0..(*fmt).nb_streams as usize {
            if i != index {
                (**(*fmt).streams.add(i)).discard = ffi::AVDiscard::AVDISCARD_ALL;
            }
        }
    }
    let mut out = Collected::default();
    let mut frame = ff::frame::Audio::empty();
    let mut damaged = 0usize;
    let mut packet = ff::Packet::empty();
    let mut drain = |decoder: &mut ff::decoder::Audio, out: &mut Collected| {
        while decoder.receive_frame(&mut frame).is_ok() {
            let t = frame
                .timestamp()
                .or(frame.pts())
                .map(|p| p as f64 * time_base_s - rec.origin_s);
            unsafe { out.push(frame.as_ptr(), t) };
        }
    };
    loop {
        match packet.read(&mut input) {
            Ok(()) if packet.stream() == index => {
                if decoder.send_packet(&packet).is_err() {
                    damaged += 1;
                    continue;
                }
                drain(&mut decoder, &mut out);
            }
            Ok(()) => {}
            Err(_) => break,
        }
    }
    let _ = decoder.send_eof();
    drain(&mut decoder, &mut out);
    if out.samples.is_empty() || out.rate == 0 {
        return Err(audio_fail(format!(
            "the audio stream ({}) holds no samples that can be decoded",
            stream_info.codec
        )));
    }
    let mut warnings = Vec::new();
    if damaged > 0 {
        warnings.push(format!("{damaged} damaged audio packets were skipped"));
    }
    if out.unsupported {
        warnings.push(
            "some audio frames are in a sample format ricochet does not read; they were left out"
                .into(),
        );
    }
    if out.gaps > 0 {
        warnings.push(format!(
            "{} gap(s) in the audio's timestamps were filled with silence",
            out.gaps
        ));
    }
    // AAC and MP3 encoders put a delay of silence before the sound (1024 and 1105 samples for
    // FFmpeg's; 2112 for Apple's AAC) that only ISO-BMFF's edit list states.
    let delayed_codec =
        stream_info.codec.starts_with("aac") || stream_info.codec.starts_with("mp3");
    if delayed_codec && !rec.info.container.contains("mp4") {
        warnings.push(format!(
            "the container states no {} encoder delay: impact times may be late by up to one frame of the codec (≈21–45 ms); the analysis measures the offset from the track and removes it where three impacts or more show it",
            stream_info.codec
        ));
    }
    let mut track = AudioTrack {
        samples: out.samples,
        sample_rate: out.rate,
        t0_s: out.t0_s.unwrap_or(0.0),
        channels: out.channels,
        codec: stream_info.codec,
        source: path.display().to_string(),
        warnings,
    };
    track.check_levels();
    Ok(track)
}

/// Mono samples collected frame by frame.
#[derive(Default)]
struct Collected {
    samples: Vec<f32>,
    rate: u32,
    channels: usize,
    t0_s: Option<f64>,
    gaps: usize,
    unsupported: bool,
}

impl Collected {
    /// Appends one decoded frame at time `t` (its first sample), mixed to mono.
    ///
    /// # Safety
    /// `f` must point to a valid decoded audio frame.
    unsafe fn push(&mut self, f: *const ffi::AVFrame, t: Option<f64>) {
        let n = (*f).nb_samples.max(0) as usize;
        let channels = (*f).ch_layout.nb_channels.max(1) as usize;
        let rate = (*f).sample_rate.max(0) as u32;
        if n == 0 || rate == 0 {
            return;
        }
        if self.rate == 0 {
            self.rate = rate;
            self.channels = channels;
        }
        match (self.t0_s, t) {
            (None, Some(t)) => self.t0_s = Some(t),
            (None, None) => self.t0_s = Some(0.0),
            (Some(t0), Some(t)) => {
                let end = t0 + self.samples.len() as f64 / self.rate as f64;
                let gap = t - end;
                if gap > GAP_S && gap < MAX_GAP_S {
                    let fill = (gap * self.rate as f64).round() as usize;
                    self.samples.resize(self.samples.len() + fill, 0.0);
                    self.gaps += 1;
                }
            }
            (Some(_), None) => {}
        }
        let format: ffi::AVSampleFormat = std::mem::transmute((*f).format);
        use ffi::AVSampleFormat::*;
        let planar = ffi::av_sample_fmt_is_planar(format) != 0;
        let read: fn(*const u8, usize) -> f32 = match format {
            AV_SAMPLE_FMT_U8 | AV_SAMPLE_FMT_U8P => |p, i| (*p.add(i) as f32 - 128.0) / 128.0,
            AV_SAMPLE_FMT_S16 | AV_SAMPLE_FMT_S16P => {
                |p, i| (p as *const i16).add(i).read_unaligned() as f32 / 32768.0
            }
            AV_SAMPLE_FMT_S32 | AV_SAMPLE_FMT_S32P => {
                |p, i| ((p as *const i32).add(i).read_unaligned() as f64 / 2147483648.0) as f32
            }
            AV_SAMPLE_FMT_FLT | AV_SAMPLE_FMT_FLTP => {
                |p, i| (p as *const f32).add(i).read_unaligned()
            }
            AV_SAMPLE_FMT_DBL | AV_SAMPLE_FMT_DBLP => {
                |p, i| (p as *const f64).add(i).read_unaligned() as f32
            }
            AV_SAMPLE_FMT_S64 | AV_SAMPLE_FMT_S64P => |p, i| {
                ((p as *const i64).add(i).read_unaligned() as f64 / 9.223372036854776e18) as f32
            },
            _ => {
                self.unsupported = true;
                return;
            }
        };
        let data = |c: usize| -> *const u8 {
            if c < 8 {
                (*f).data[c]
            } else {
                *(*f).extended_data.add(c)
            }
        };
        let scale = 1.0 / channels as f32;
        self.samples.reserve(n);
        for i in 0..n {
            let mut sum = 0.0f32;
            for c in 0..channels {
                sum += if planar {
                    read(data(c), i)
                } else {
                    read(data(0), i * channels + c)
                };
            }
            self.samples.push(sum * scale);
        }
    }
}
