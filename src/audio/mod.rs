//! Sound in, impact times out.
//!
//! - [`decode`]: a file's audio as mono f32 samples placed on the movie's timeline;
//! - [`impacts`] (pure): sub-millisecond impact onsets with strengths and scores;
//! - [`restitution`] (pure): the acoustic restitution coefficient from the flight times;
//! - [`synth`] (pure): synthetic bounce recordings with exact truth, for tests and fixtures.

pub mod decode;
pub mod impacts;
pub mod onset;
pub mod restitution;
pub mod spectrum;
pub mod synth;

/// Peak level (full scale = 1) below which a track counts as silent (−80 dBFS).
pub const SILENT_PEAK: f32 = 1e-4;
/// Level at which a sample counts as clipped.
pub const CLIP_LEVEL: f32 = 0.999;

/// Decoded audio: mono samples, their rate and where sample 0 lies on the movie's timeline.
#[derive(Debug, Clone)]
pub struct AudioTrack {
    pub samples: Vec<f32>,
    pub sample_rate: u32,
    /// Time of `samples[0]` (s) on the movie's timeline (0 for a separate audio file).
    pub t0_s: f64,
    /// Channels in the source (mixed to mono).
    pub channels: usize,
    pub codec: String,
    pub source: String,
    /// Things the user should know (silence, clipping, unknown encoder delay, damaged packets).
    pub warnings: Vec<String>,
}

impl AudioTrack {
    /// A mono track made in memory (a synthesised sound), starting at time 0.
    pub fn synthetic(samples: Vec<f32>, sample_rate: u32) -> Self {
        AudioTrack {
            samples,
            sample_rate,
            t0_s: 0.0,
            channels: 1,
            codec: "synthetic".into(),
            source: "synthetic".into(),
            warnings: vec![],
        }
    }

    /// Duration (s).
    pub fn duration_s(&self) -> f64 {
        self.samples.len() as f64 / self.sample_rate.max(1) as f64
    }

    /// Peak level (full scale = 1).
    pub fn peak(&self) -> f32 {
        self.samples.iter().fold(0.0f32, |m, x| m.max(x.abs()))
    }

    /// True when the track is digital silence or close to it.
    pub fn is_silent(&self) -> bool {
        self.peak() < SILENT_PEAK
    }

    /// Adds warnings for silence and clipping.
    pub fn check_levels(&mut self) {
        let peak = self.peak();
        if peak < SILENT_PEAK {
            self.warnings.push(format!(
                "the audio is silent (peak {:.0} dBFS): no impact can be heard in it",
                20.0 * (peak.max(1e-12) as f64).log10()
            ));
        }
        let clipped = self
            .samples
            .iter()
            .filter(|x| x.abs() >= CLIP_LEVEL)
            .count();
        if clipped > 0 && clipped * 1000 > self.samples.len() / 10 {
            self.warnings.push(format!(
                "{clipped} samples are clipped: the onsets are still found, but the strengths of loud impacts are understated; record with a lower input gain"
            ));
        }
    }
}
