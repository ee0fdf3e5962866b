//! Impact onsets refined on the recording's own impact sound (issue 14): the strongest clicks in
//! the bounce rhythm are aligned and averaged into a template; each candidate's onset is where the
//! template fits it best (cross-correlation over its attack, parabolic between samples), plus the
//! template's own onset.
//!
//! Why: a codec's pre-echo (AAC spreads the quantisation noise of a transient's block before it,
//! at up to −6 dB of the click's peak in the last tenths of a millisecond) makes the first
//! threshold crossing of a single click wander early by up to 1.7 ms. The pre-echo differs from
//! impact to impact (it depends on where the click falls in the codec's block), so in the
//! average of several aligned clicks it falls away, and the template's onset is read where its
//! attack is; the correlation with each click follows the click's coherent attack and first
//! cycles, not the incoherent noise before it.

/// The template is made of at most this many of the strongest clicks in the rhythm, and needs
/// at least [`MIN_MEMBERS`].
pub const MAX_MEMBERS: usize = 8;
pub const MIN_MEMBERS: usize = 3;

/// A candidate's refined onset is used when its correlation with the template is at least this:
/// below it the sound is not shaped like the recording's impacts (a clap, a knock elsewhere) and
/// keeps its threshold onset.
pub const MIN_CORRELATION: f64 = 0.7;

/// A signal read in segments: a slice, or one made where it is read (the first difference of a
/// long recording, which whole in f64 was most of the memory its analysis took).
pub trait Segments {
    /// The samples `r`, None past the end.
    fn segment(&self, r: std::ops::Range<usize>) -> Option<std::borrow::Cow<'_, [f64]>>;
}

impl Segments for [f64] {
    fn segment(&self, r: std::ops::Range<usize>) -> Option<std::borrow::Cow<'_, [f64]>> {
        self.get(r).map(std::borrow::Cow::Borrowed)
    }
}

impl Segments for Vec<f64> {
    fn segment(&self, r: std::ops::Range<usize>) -> Option<std::borrow::Cow<'_, [f64]>> {
        self.as_slice().segment(r)
    }
}

/// The recording's impact template.
#[derive(Debug, Clone)]
pub struct Template {
    /// The average click (first difference), normalised to a peak of 1, starting `lead` samples
    /// before the members' threshold onsets.
    pub samples: Vec<f64>,
    /// The template's own onset (samples from its start, between samples).
    pub onset: f64,
    /// How many clicks it averages.
    pub members: usize,
    /// The attack the clicks are fitted with: `samples[attack.0..attack.1]`, from 0.5 ms before
    /// the onset to 1.5 ms after, and its energy envelope ([`envelope`]).
    attack: (usize, usize),
    attack_envelope: Vec<f64>,
}

/// Samples of the template before and after its members' threshold onsets, and the span (each
/// side) the alignment searches.
struct Spans {
    lead: usize,
    tail: usize,
    search: usize,
}

impl Spans {
    fn at(sr: f64) -> Spans {
        Spans {
            lead: (0.002 * sr).round() as usize,
            tail: (0.003 * sr).round() as usize,
            search: (0.0015 * sr).round() as usize,
        }
    }
}

/// The template from the clicks at `onsets` (samples, the strongest first), None when fewer than
/// [`MIN_MEMBERS`] have their whole span in `y`.
pub fn template(
    y: &(impl Segments + ?Sized),
    onsets: &[usize],
    sr: f64,
    threshold_onset: &dyn Fn(&[f64]) -> Option<f64>,
) -> Option<Template> {
    let s = Spans::at(sr);
    let segment = |start: usize| -> Option<Vec<f64>> {
        let seg = y.segment(start..start + s.lead + s.tail)?;
        let peak = seg.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        (peak > 0.0).then(|| seg.iter().map(|v| v / peak).collect())
    };
    let segments: Vec<Vec<f64>> = onsets
        .iter()
        .filter_map(|&o| segment(o.checked_sub(s.lead)?))
        .take(MAX_MEMBERS)
        .collect();
    if segments.len() < MIN_MEMBERS {
        return None;
    }
    // Align each to the first (whole samples) and average; then each to that average, again.
    let mut average = segments[0].clone();
    for _ in 0..2 {
        let mut sum = vec![0.0; average.len()];
        for seg in &segments {
            let (shift, _) = best_shift(&average, seg, s.search / 3);
            for (i, v) in sum.iter_mut().enumerate() {
                let j = i as i64 + shift;
                if let Some(x) = usize::try_from(j).ok().and_then(|j| seg.get(j)) {
                    *v += x;
                }
            }
        }
        let peak = sum.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-30);
        average = sum.iter().map(|v| v / peak).collect();
    }
    let onset = threshold_onset(&average)?;
    let from = (onset - 0.0005 * sr).max(0.0) as usize;
    let to = ((onset + 0.0015 * sr) as usize).min(average.len());
    Some(Template {
        attack_envelope: envelope(&average[from..to], smoothing(sr)),
        attack: (from, to),
        samples: average,
        onset,
        members: segments.len(),
    })
}

/// The onset of the click near `rough` (samples) by the template: the start of the best-fitting
/// placement of the template's attack (from 0.5 ms before its onset to 1.5 ms after), between
/// samples, plus its onset; with the normalised correlation there. None near the buffer's ends.
///
/// A ringing click correlates with itself a period away almost as well as in place, so the
/// placement is found in two steps: the energy envelopes (y² over 0.25 ms), which have one peak,
/// give it to within a fraction of a period; the waveforms then fix it within ±0.15 ms of that.
pub fn refine(
    y: &(impl Segments + ?Sized),
    rough: usize,
    t: &Template,
    sr: f64,
) -> Option<(f64, f64)> {
    let s = Spans::at(sr);
    let (from, to) = t.attack;
    let attack = &t.samples[from..to];
    // The click's samples the attack could fall on: its placement starts at rough − lead + from
    // ± search.
    let base = rough.checked_sub(s.lead + s.search)? + from;
    let window = y.segment(base..base + attack.len() + 2 * s.search)?;
    let window = &window[..];
    let (coarse, _) = best_shift(
        &t.attack_envelope,
        &envelope(window, smoothing(sr)),
        s.search,
    );
    let fine = ((0.00015 * sr).round() as i64).max(1);
    let centre = coarse + s.search as i64;
    let (lag, corr) = (centre - fine..=centre + fine)
        .map(|l| (l, correlation(attack, window, l)))
        .max_by(|a, b| a.1.total_cmp(&b.1))?;
    let placement = base as f64 + lag as f64 + parabolic_peak(window, attack, lag);
    Some((placement - from as f64 + t.onset, corr))
}

/// The width of the energy envelopes (samples): 0.25 ms.
fn smoothing(sr: f64) -> usize {
    ((0.00025 * sr).round() as usize).max(1)
}

/// The moving average of y² over `width` samples, centred.
fn envelope(y: &[f64], width: usize) -> Vec<f64> {
    let half = width / 2;
    (0..y.len())
        .map(|i| {
            let (lo, hi) = (i.saturating_sub(half), (i + half + 1).min(y.len()));
            y[lo..hi].iter().map(|v| v * v).sum::<f64>() / (hi - lo) as f64
        })
        .collect()
}

/// The shift of `b` against `a` (within ±`span` samples, `b[i + shift]` against `a[i]`, both read
/// from `b`'s `span`-th sample when `b` is longer) with the highest normalised correlation.
fn best_shift(a: &[f64], b: &[f64], span: usize) -> (i64, f64) {
    let offset = if b.len() >= a.len() + 2 * span {
        span as i64
    } else {
        0
    };
    let mut best = (0i64, f64::NEG_INFINITY);
    for shift in -(span as i64)..=(span as i64) {
        let c = correlation(a, b, offset + shift);
        if c > best.1 {
            best = (shift, c);
        }
    }
    best
}

/// Normalised correlation of `a` with `b` read from sample `start` (the overlap only).
fn correlation(a: &[f64], b: &[f64], start: i64) -> f64 {
    let (mut ab, mut aa, mut bb) = (0.0, 0.0, 0.0);
    for (i, x) in a.iter().enumerate() {
        let j = i as i64 + start;
        if let Some(y) = usize::try_from(j).ok().and_then(|j| b.get(j)) {
            ab += x * y;
            aa += x * x;
            bb += y * y;
        }
    }
    if aa > 0.0 && bb > 0.0 {
        ab / (aa * bb).sqrt()
    } else {
        0.0
    }
}

/// The vertex of the parabola through the correlations at `lag − 1`, `lag`, `lag + 1`, in
/// samples from `lag` (within ±0.5).
fn parabolic_peak(window: &[f64], attack: &[f64], lag: i64) -> f64 {
    let c = |l: i64| correlation(attack, window, l);
    let (cm, c0, cp) = (c(lag - 1), c(lag), c(lag + 1));
    let denom = cm - 2.0 * c0 + cp;
    if denom < 0.0 {
        (0.5 * (cm - cp) / denom).clamp(-0.5, 0.5)
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::audio::synth::{add_clap, add_shaped_click, TABLE_TENNIS_ON_TABLE};
    use rand::{Rng, SeedableRng};

    const SR: f64 = 48_000.0;

    /// First difference of clicks at `onsets` (s), each preceded by 2 ms of noise at 40 % of the
    /// click's peak that grows toward it (a codec's pre-echo), different for each click.
    fn clicks_with_pre_echo(onsets: &[f64]) -> Vec<f64> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut x = vec![0.0f32; (SR * (onsets.last().unwrap() + 0.1)) as usize];
        for &t in onsets {
            add_shaped_click(&mut x, SR, t, 0.5, &TABLE_TENNIS_ON_TABLE);
            let end = (t * SR).floor() as usize;
            for k in 0..(0.002 * SR) as usize {
                let ramp = 1.0 - k as f64 / (0.002 * SR);
                x[end - k] += (0.5 * 0.4 * 0.2 * ramp * rng.gen_range(-1.0..1.0)) as f32;
            }
        }
        let mut y = vec![0.0; x.len()];
        for i in 1..x.len() {
            y[i] = (x[i] - x[i - 1]) as f64;
        }
        y
    }

    fn first_crossing(t: &[f64]) -> Option<f64> {
        let p = (0..t.len()).max_by(|&a, &b| t[a].abs().total_cmp(&t[b].abs()))?;
        let theta = 0.25 * t[p].abs();
        let mut k = p;
        while k > 0 && t[k - 1].abs() >= theta {
            k -= 1;
        }
        Some(k as f64)
    }

    #[test]
    fn the_template_places_each_click_between_samples_whatever_its_pre_echo() {
        // Onsets off the sample grid by different fractions.
        let onsets: Vec<f64> = (0..8)
            .map(|k| 0.05 + 0.1 * k as f64 + k as f64 * 3.3e-6)
            .collect();
        let y = clicks_with_pre_echo(&onsets);
        // Rough onsets 0.2 ms early, as a threshold pulled by the pre-echo gives them.
        let rough: Vec<usize> = onsets
            .iter()
            .map(|t| ((t - 0.0002) * SR) as usize)
            .collect();
        let t = template(&y, &rough, SR, &first_crossing).unwrap();
        assert_eq!(t.members, 8);
        let placed: Vec<f64> = rough
            .iter()
            .map(|&r| refine(&y, r, &t, SR).unwrap())
            .map(|(o, c)| {
                assert!(c > 0.9, "correlation {c}");
                o / SR
            })
            .collect();
        // The template's own onset is one convention for all: the spacing is exact.
        let offset = placed[0] - onsets[0];
        for (p, o) in placed.iter().zip(&onsets) {
            assert!(
                (p - o - offset).abs() < 5e-6,
                "{p} vs {o} (offset {offset})"
            );
        }
        assert!(offset.abs() < 0.03e-3, "offset {offset}");
    }

    #[test]
    fn a_sound_unlike_the_impacts_does_not_fit_their_template() {
        let onsets: Vec<f64> = (0..5).map(|k| 0.05 + 0.1 * k as f64).collect();
        let y = clicks_with_pre_echo(&onsets);
        let rough: Vec<usize> = onsets.iter().map(|t| (t * SR) as usize).collect();
        let t = template(&y, &rough, SR, &first_crossing).unwrap();
        let mut clap = vec![0.0f32; (0.1 * SR) as usize];
        add_clap(&mut clap, SR, 0.03, 0.5, 9);
        let dy: Vec<f64> = (0..clap.len())
            .map(|i| {
                if i == 0 {
                    0.0
                } else {
                    (clap[i] - clap[i - 1]) as f64
                }
            })
            .collect();
        let (_, c) = refine(&dy, (0.03 * SR) as usize, &t, SR).unwrap();
        assert!(c < MIN_CORRELATION, "a clap correlates {c}");
        // Too few clicks make no template.
        assert!(template(&y, &rough[..2], SR, &first_crossing).is_none());
    }
}
