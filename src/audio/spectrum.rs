//! Impact or not, by the sound itself (issue 14): each candidate's spectral signature (band
//! levels of its first ~20 ms, by FFT) and decay time, against the recording's own impacts.
//!
//! The bounce rhythm is one vote; this is a second, independent one. A ball's impacts on one
//! surface sound alike (the same modes ring, louder or softer), while a footstep, a door, a voice
//! or a bird does not: its band levels have another shape and it dies away at another rate. The
//! shape is compared by the correlation of the band levels in dB (so loudness does not count).

use rustfft::{num_complex::Complex, FftPlanner};

/// Log-spaced bands from [`LOWEST_HZ`] to 16 kHz (or 0.45 of the sample rate).
pub const BANDS: usize = 24;
const LOWEST_HZ: f64 = 100.0;

/// A candidate is unlike the recording's impacts when its band levels correlate with theirs
/// below this, or it dies away more than [`DECAY_RATIO`] times faster or slower.
pub const MIN_SIMILARITY: f64 = 0.5;
pub const DECAY_RATIO: f64 = 3.0;

/// A candidate's sound.
#[derive(Debug, Clone, PartialEq)]
pub struct Signature {
    /// Mean power per band (dB, arbitrary reference).
    pub bands_db: Vec<f64>,
    /// Time from the envelope's peak until it falls 20 dB below it (ms; at most 200); None when
    /// the next sound starts first.
    pub decay_ms: Option<f64>,
}

/// The FFT length: the power of two at or above 20 ms of samples (1024 at 44.1 and 48 kHz).
fn fft_len(sr: f64) -> usize {
    ((0.02 * sr).ceil() as usize).next_power_of_two()
}

/// The signature of the sound starting at sample `onset` of `x` (the next one starting at
/// `next`), None near the end.
pub fn signature(
    x: &[f32],
    sr: f64,
    onset: usize,
    next: usize,
    planner: &mut FftPlanner<f64>,
) -> Option<Signature> {
    let n = fft_len(sr);
    let start = onset.saturating_sub((0.001 * sr) as usize);
    let seg = x.get(start..start + n)?;
    let mut buf: Vec<Complex<f64>> = seg
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            let w = 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / n as f64).cos();
            Complex::new(v as f64 * w, 0.0)
        })
        .collect();
    planner.plan_fft_forward(n).process(&mut buf);
    let top = (0.45 * sr).min(16_000.0);
    let hz_per_bin = sr / n as f64;
    let bands_db = (0..BANDS)
        .map(|b| {
            let edge = |k: usize| LOWEST_HZ * (top / LOWEST_HZ).powf(k as f64 / BANDS as f64);
            let lo = (edge(b) / hz_per_bin).floor() as usize;
            let hi = ((edge(b + 1) / hz_per_bin).ceil() as usize).max(lo + 1);
            let p: f64 = buf[lo..hi].iter().map(|c| c.norm_sqr()).sum::<f64>() / (hi - lo) as f64;
            10.0 * (p + 1e-20).log10()
        })
        .collect();
    Some(Signature {
        bands_db,
        decay_ms: decay_ms(x, sr, onset, next),
    })
}

/// Time from the 1 ms energy envelope's peak (within 20 ms of `onset`) until it falls 20 dB
/// below it (ms), at most 200; None if the sound starting at `next` comes first.
fn decay_ms(x: &[f32], sr: f64, onset: usize, next: usize) -> Option<f64> {
    let w = ((0.001 * sr) as usize).max(1);
    let energy = |i: usize| -> f64 {
        x.get(i..(i + w).min(x.len())).map_or(0.0, |s| {
            s.iter().map(|v| (*v as f64).powi(2)).sum::<f64>() / w as f64
        })
    };
    let search = (0.02 * sr) as usize;
    let (peak_at, peak) = (onset..onset + search)
        .step_by((w / 4).max(1))
        .map(|i| (i, energy(i)))
        .fold((onset, 0.0), |m, c| if c.1 > m.1 { c } else { m });
    let limit = (peak_at + (0.2 * sr) as usize).min(x.len());
    let step = (w / 4).max(1);
    let mut i = peak_at;
    while i < limit {
        if i + w > next {
            return None;
        }
        if energy(i) < peak * 0.01 {
            break;
        }
        i += step;
    }
    Some((i - peak_at) as f64 / sr * 1e3)
}

/// The recording's impact signature: the median of each band and of the decay over `members`.
pub fn template(members: &[Signature]) -> Option<Signature> {
    if members.is_empty() {
        return None;
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    Some(Signature {
        bands_db: (0..BANDS)
            .map(|b| median(members.iter().map(|m| m.bands_db[b]).collect()))
            .collect(),
        decay_ms: {
            let d: Vec<f64> = members.iter().filter_map(|m| m.decay_ms).collect();
            (!d.is_empty()).then(|| median(d))
        },
    })
}

/// The correlation of two signatures' band levels (−1 to 1): their spectral shapes, whatever
/// their loudness.
pub fn similarity(a: &Signature, b: &Signature) -> f64 {
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (ma, mb) = (mean(&a.bands_db), mean(&b.bands_db));
    let (mut ab, mut aa, mut bb) = (0.0, 0.0, 0.0);
    for (x, y) in a.bands_db.iter().zip(&b.bands_db) {
        ab += (x - ma) * (y - mb);
        aa += (x - ma).powi(2);
        bb += (y - mb).powi(2);
    }
    if aa > 0.0 && bb > 0.0 {
        ab / (aa * bb).sqrt()
    } else {
        0.0
    }
}

/// Whether `s` sounds unlike the impacts of `template`: another spectral shape, or another
/// decay (where both are known).
pub fn unlike(s: &Signature, template: &Signature) -> bool {
    let other_decay = match (s.decay_ms, template.decay_ms) {
        (Some(a), Some(b)) => {
            !(1.0 / DECAY_RATIO..=DECAY_RATIO).contains(&(a.max(0.1) / b.max(0.1)))
        }
        _ => false,
    };
    similarity(s, template) < MIN_SIMILARITY || other_decay
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::audio::synth::{add_shaped_click, room_noise, FOOTSTEP, TABLE_TENNIS_ON_TABLE};

    const SR: f64 = 48_000.0;

    fn sound(shape: &crate::audio::synth::ClickShape, amplitude: f64) -> Vec<f32> {
        let mut x = room_noise((0.4 * SR) as usize, SR, 1e-4, 5);
        add_shaped_click(&mut x, SR, 0.05, amplitude, shape);
        x
    }

    #[test]
    fn a_ball_sounds_like_itself_at_any_loudness_and_unlike_a_footstep() {
        let mut planner = FftPlanner::new();
        let at = (0.05 * SR) as usize;
        let sig = |x: &[f32], p: &mut FftPlanner<f64>| signature(x, SR, at, x.len(), p).unwrap();
        let loud = sig(&sound(&TABLE_TENNIS_ON_TABLE, 0.8), &mut planner);
        let soft = sig(&sound(&TABLE_TENNIS_ON_TABLE, 0.1), &mut planner);
        let step = sig(&sound(&FOOTSTEP, 0.8), &mut planner);
        assert!(
            similarity(&loud, &soft) > 0.9,
            "{}",
            similarity(&loud, &soft)
        );
        assert!(!unlike(&soft, &loud));
        assert!(
            unlike(&step, &loud),
            "{} {:?}",
            similarity(&step, &loud),
            step.decay_ms
        );
        // A click rings for a few ms; a heel's thud for tens.
        let (click_decay, step_decay) = (loud.decay_ms.unwrap(), step.decay_ms.unwrap());
        assert!(
            click_decay < 10.0 && step_decay > 3.0 * click_decay,
            "{click_decay} {step_decay}"
        );
        // The decay is unknown where the next sound starts before it is over; the template of
        // one is itself.
        let x = sound(&FOOTSTEP, 0.8);
        let cut = signature(&x, SR, at, at + (0.01 * SR) as usize, &mut planner).unwrap();
        assert_eq!(cut.decay_ms, None);
        assert_eq!(template(std::slice::from_ref(&loud)).unwrap(), loud);
        assert!(template(&[]).is_none());
        // Too near the end: no signature.
        assert!(signature(&x, SR, x.len() - 10, x.len(), &mut planner).is_none());
    }
}
