//! Impact detection on mono samples (pure): onset times to a fraction of a millisecond, each with
//! a strength and a score.
//!
//! The detection function is a short-time energy envelope of the first difference of the signal
//! in decibels above an adaptive noise floor:
//! - the first difference y[n] = x[n] − x[n−1] keeps a ball's click (a few kHz) and suppresses the
//!   hum and rumble of a room (it attenuates 50 Hz by 43 dB relative to 4 kHz);
//! - the envelope e is the mean of y² over a centred 1 ms window;
//! - the floor is a low percentile of 10 ms block energies over ±0.5 s, so that it follows a
//!   changing background and is not raised by the clicks and their ringing;
//! - a candidate is a run where e exceeds the floor by [`DetectorConfig::on_db`] (and continues
//!   while it stays above `off_db`); runs closer than `merge_gap_s` are one impact (ringing), and
//!   a fresh rise of `rise_db` within a run starts a new one (an impact in the last one's ringing).
//!
//! The energy envelope was chosen over spectral flux because the impact time must be the onset
//! of the click, to a fraction of a millisecond: an STFT's hop and window blur the onset by
//! their length (several ms at the resolution a flux needs), while the envelope is only used to
//! find the click and the onset is then read off the raw samples: going back from the click's
//! peak to the first sample of its first half-wave above max(4σ, 10 % of the peak), with no quiet
//! stretch (0.5 ms below that level) in between, and interpolating the crossing between samples.
//! With [`OnsetMethod::Template`] (the default) that onset is then refined on the recording's own
//! impact template ([`super::onset`]), which a codec's pre-echo does not pull early.
//!
//! Scores: each candidate's level score rises from 0 at 10 dB to 1 at 25 dB above the floor; the
//! candidates that form the longest consistent bounce rhythm (each flight time 50–105 % of the
//! previous one, the "minimum gap" that follows the shrinking intervals) keep it, the others are
//! scored a quarter of it, so a hand clap off the rhythm is reported with a low score.

/// The fraction of the click's peak (of the first difference) that marks its onset: high enough to
/// stay above an AAC encoder's pre-echo (about −20 dB before a transient), low enough to catch the
/// first half-wave of a click.
pub const ONSET_FRACTION: f64 = 0.25;

/// Tuning of the detector.
#[derive(Debug, Clone)]
pub struct DetectorConfig {
    /// Energy window (s).
    pub window_s: f64,
    /// Noise-floor block (s) and half-width of its percentile window (s).
    pub floor_block_s: f64,
    pub floor_span_s: f64,
    /// Percentile of block energies taken as the floor.
    pub floor_percentile: f64,
    /// A candidate starts this far above the floor (dB) and lasts while it stays `off_db` above.
    pub on_db: f64,
    pub off_db: f64,
    /// Runs closer than this are one impact (s).
    pub merge_gap_s: f64,
    /// A rise of this much (dB) above the quietest point since a run's peak starts a new impact
    /// within the run (an impact arriving in the ringing of the previous one).
    pub rise_db: f64,
    /// Bounds of the ratio of successive flight times in a bounce rhythm.
    pub min_ratio: f64,
    pub max_ratio: f64,
    /// How each candidate's onset is read off the samples.
    pub onset: OnsetMethod,
    /// Whether a loud candidate that sounds unlike the rhythm's impacts is ruled out (the second
    /// vote, [`super::spectrum`]); off, the rhythm alone decides.
    pub spectral_vote: bool,
}

/// How an impact's onset is read off the samples around its click (`--onset`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum OnsetMethod {
    /// The first crossing of [`ONSET_FRACTION`] of the click's peak, going back from the peak:
    /// the reference, which a codec's pre-echo can pull early by up to 1.7 ms.
    Threshold,
    /// The threshold onset refined on the recording's own impact template
    /// ([`super::onset`]), where the template fits the click.
    #[default]
    Template,
}

impl std::str::FromStr for OnsetMethod {
    type Err = crate::error::Error;
    fn from_str(s: &str) -> crate::error::Result<Self> {
        match s {
            "template" => Ok(OnsetMethod::Template),
            "threshold" => Ok(OnsetMethod::Threshold),
            other => Err(crate::error::Error::invalid(
                "onset",
                other,
                "template (the recording's own impact sound fitted to each click) or threshold (the first crossing of a quarter of the click's peak)",
            )),
        }
    }
}

impl Default for DetectorConfig {
    fn default() -> Self {
        DetectorConfig {
            window_s: 0.001,
            floor_block_s: 0.01,
            floor_span_s: 0.5,
            floor_percentile: 0.2,
            on_db: 12.0,
            off_db: 6.0,
            merge_gap_s: 0.004,
            rise_db: 12.0,
            min_ratio: 0.5,
            max_ratio: 1.05,
            onset: OnsetMethod::default(),
            spectral_vote: true,
        }
    }
}

/// One detected impact candidate.
#[derive(Debug, Clone, PartialEq)]
pub struct Impact {
    /// Onset time (s from the first sample): the start of the click.
    pub time_s: f64,
    /// Energy of the first 5 ms after the onset above the noise floor (dB).
    pub strength_db: f64,
    /// 0–1: the level score, kept in full when the impact fits the bounce rhythm.
    pub score: f64,
    /// Whether the impact belongs to the detected bounce rhythm.
    pub in_rhythm: bool,
    /// Time of the envelope's maximum (s).
    pub peak_time_s: f64,
    /// The correlation of its band levels with the recording's impacts' (−1 to 1), and the time
    /// it takes to die away by 20 dB (ms); None where there is no template (under three impacts
    /// in the rhythm) or the sound runs past the end.
    pub spectral_similarity: Option<f64>,
    pub decay_ms: Option<f64>,
}

/// The detection function alongside the impacts, for figures.
#[derive(Debug, Clone)]
pub struct Detection {
    pub impacts: Vec<Impact>,
    /// Detection function (dB above the floor), decimated to `df_rate_hz`.
    pub function_db: Vec<f32>,
    pub function_rate_hz: f64,
    /// Noise floor of y² (mean square of the first difference).
    pub noise_floor: f64,
}

/// The first difference y[k] = x[k] − x[k−1] (y[0] = 0) of a recording, made where it is read:
/// whole, in f64, with its square and their prefix sums, it was 28 bytes a sample, most of the
/// memory a long clip's analysis took (issue 11: peak memory flat in clip length).
#[derive(Clone, Copy)]
struct Diff<'a> {
    x: &'a [f32],
}

impl Diff<'_> {
    fn len(&self) -> usize {
        self.x.len()
    }

    fn at(&self, k: usize) -> f64 {
        if k == 0 {
            0.0
        } else {
            self.x[k] as f64 - self.x[k - 1] as f64
        }
    }

    /// Σ y² over `r`.
    fn energy_sum(&self, r: std::ops::Range<usize>) -> f64 {
        r.map(|k| self.at(k).powi(2)).sum()
    }
}

impl super::onset::Segments for Diff<'_> {
    fn segment(&self, r: std::ops::Range<usize>) -> Option<std::borrow::Cow<'_, [f64]>> {
        (r.end <= self.len()).then(|| r.map(|k| self.at(k)).collect::<Vec<f64>>().into())
    }
}

/// The mean of y² over the window of ±`half` samples centred on each sample, from prefix sums
/// over one chunk of the signal at a time (the chunk holding the window's start). The scan reads
/// the samples in order and looks back only a little: the last two chunks are kept, so each is
/// summed about once.
struct Energy<'a> {
    y: Diff<'a>,
    half: usize,
    /// (the chunk's first sample, its prefix sums), the most recent first.
    chunks: std::cell::RefCell<Vec<(usize, Vec<f64>)>>,
}

/// Samples a chunk of [`Energy`] starts a window in.
const ENERGY_CHUNK: usize = 1 << 16;

impl<'a> Energy<'a> {
    fn new(y: Diff<'a>, half: usize) -> Self {
        Energy {
            y,
            half,
            chunks: std::cell::RefCell::new(Vec::new()),
        }
    }

    fn at(&self, i: usize) -> f64 {
        let n = self.y.len();
        let lo = i.saturating_sub(self.half);
        let hi = (i + self.half + 1).min(n);
        let start = lo / ENERGY_CHUNK * ENERGY_CHUNK;
        let mut chunks = self.chunks.borrow_mut();
        match chunks.iter().position(|c| c.0 == start) {
            Some(0) => {}
            Some(k) => chunks.swap(0, k),
            None => {
                // Prefix sums from the chunk's start over its windows' whole reach.
                let end = (start + ENERGY_CHUNK + 2 * self.half + 1).min(n);
                let mut sums = Vec::with_capacity(end - start + 1);
                sums.push(0.0);
                let mut s = 0.0;
                for k in start..end {
                    s += self.y.at(k).powi(2);
                    sums.push(s);
                }
                chunks.insert(0, (start, sums));
                chunks.truncate(2);
            }
        }
        let sums = &chunks[0].1;
        (sums[hi - start] - sums[lo - start]) / (hi - lo) as f64
    }
}

/// Low-percentile floor of the block energies (mean y² over `block` samples), per block.
fn block_floor(y: Diff<'_>, block: usize, span_blocks: usize, pct: f64) -> Vec<f64> {
    let block = block.max(1);
    let means: Vec<f64> = (0..y.len())
        .step_by(block)
        .map(|b| {
            let end = (b + block).min(y.len());
            y.energy_sum(b..end) / (end - b) as f64
        })
        .collect();
    let mut out = Vec::with_capacity(means.len());
    let mut window: Vec<f64> = Vec::new();
    for j in 0..means.len() {
        let lo = j.saturating_sub(span_blocks);
        let hi = (j + span_blocks + 1).min(means.len());
        window.clear();
        window.extend_from_slice(&means[lo..hi]);
        let k = ((window.len() - 1) as f64 * pct).round() as usize;
        let (_, v, _) = window.select_nth_unstable_by(k, |a, b| a.total_cmp(b));
        out.push(*v);
    }
    out
}

/// Detects impacts in `x` sampled at `sr` Hz.
pub fn detect(x: &[f32], sr: f64, cfg: &DetectorConfig) -> Detection {
    let n = x.len();
    if n < 2 || sr <= 0.0 {
        return Detection {
            impacts: Vec::new(),
            function_db: Vec::new(),
            function_rate_hz: 1000.0,
            noise_floor: 0.0,
        };
    }
    let y = Diff { x };
    let half = ((cfg.window_s * sr / 2.0).round() as usize).max(1);
    let envelope = Energy::new(y, half);
    let energy = |i: usize| envelope.at(i);
    let block = ((cfg.floor_block_s * sr).round() as usize).max(1);
    let span = ((cfg.floor_span_s / cfg.floor_block_s).round() as usize).max(1);
    let floors = block_floor(y, block, span, cfg.floor_percentile);
    // A digital-silence floor would make every dither bit an impact: never below −140 dBFS².
    let tiny = 1e-14;
    let floor_at = |i: usize| floors[(i / block).min(floors.len() - 1)].max(tiny);
    let db = |i: usize| 10.0 * ((energy(i) + tiny) / floor_at(i)).log10();

    // Runs above the threshold.
    let mut runs: Vec<(usize, usize, usize)> = Vec::new(); // (start, end, peak)
    let merge = (cfg.merge_gap_s * sr) as usize;
    let mut i = 0;
    while i < n {
        if db(i) >= cfg.on_db {
            let start = i;
            let mut peak = i;
            let mut peak_e = energy(i);
            // The quietest point since the peak: a fresh rise of rise_db above it is a new
            // impact arriving in the ringing of the last one.
            let mut min_since_peak = db(i);
            i += 1;
            while i < n && db(i) >= cfg.off_db {
                let d = db(i);
                if d >= cfg.on_db && d >= min_since_peak + cfg.rise_db && i >= peak + merge {
                    break;
                }
                let e = energy(i);
                if e > peak_e {
                    peak_e = e;
                    peak = i;
                    min_since_peak = d;
                } else {
                    min_since_peak = min_since_peak.min(d);
                }
                i += 1;
            }
            match runs.last_mut() {
                Some(last) if start <= last.1 + merge && start < last.2 + merge => {
                    if peak_e > energy(last.2) {
                        last.2 = peak;
                    }
                    last.1 = i;
                }
                _ => runs.push((start, i, peak)),
            }
            // A run cut by a fresh rise continues from here as the next candidate.
            continue;
        }
        i += 1;
    }

    let quiet = ((0.0005 * sr).round() as usize).max(2);
    let look_back = (0.005 * sr) as usize;
    let five_ms = (0.005 * sr) as usize;
    let mut impacts: Vec<Impact> = runs
        .iter()
        .map(|&(start, _end, peak)| {
            let sigma = floor_at(peak).sqrt();
            // The largest |y| near the envelope peak, and the level that marks the click.
            let lo = peak.saturating_sub(half);
            let hi = (peak + half + 1).min(n);
            let (p_abs, peak_abs) = (lo..hi)
                .map(|k| (k, y.at(k).abs()))
                .fold((peak, 0.0), |m, c| if c.1 > m.1 { c } else { m });
            let theta = (4.0 * sigma).max(ONSET_FRACTION * peak_abs);
            let limit = start.saturating_sub(look_back).max(1);
            let (onset, t_on) = threshold_onset(|k| y.at(k), p_abs, theta, limit, quiet);
            let t_on = t_on / sr;
            let e5 = y.energy_sum(onset..(onset + five_ms).min(n)) / five_ms.max(1) as f64;
            let strength_db = 10.0 * ((e5 + tiny) / floor_at(onset)).log10();
            Impact {
                time_s: t_on,
                strength_db,
                score: level_score(strength_db),
                in_rhythm: false,
                peak_time_s: peak as f64 / sr,
                spectral_similarity: None,
                decay_ms: None,
            }
        })
        .collect();
    mark_rhythm(&mut impacts, cfg);
    if cfg.onset == OnsetMethod::Template {
        refine_on_template(&y, sr, quiet, &mut impacts);
    }
    if cfg.spectral_vote {
        vote_by_spectrum(x, sr, cfg, &mut impacts);
    }

    // The detection function at 1 kHz for figures.
    let step = ((sr / 1000.0).round() as usize).max(1);
    let function_db = (0..n).step_by(step).map(|i| db(i) as f32).collect();
    let noise_floor = {
        let mut f = floors.clone();
        f.sort_by(|a, b| a.total_cmp(b));
        f.get(f.len() / 2).copied().unwrap_or(0.0)
    };
    Detection {
        impacts,
        function_db,
        function_rate_hz: sr / step as f64,
        noise_floor,
    }
}

/// Going back from the click's largest sample `p_abs` to the first sample at or above `theta`
/// with no quiet stretch (`quiet` samples below it) in between, not before `limit`: that sample,
/// and the onset between samples (where |y| crosses θ from the one before), in samples.
fn threshold_onset(
    y: impl Fn(usize) -> f64,
    p_abs: usize,
    theta: f64,
    limit: usize,
    quiet: usize,
) -> (usize, f64) {
    let limit = limit.max(1);
    let mut onset = p_abs.max(1);
    let mut below = 0;
    let mut k = onset;
    while k > limit {
        k -= 1;
        if y(k).abs() >= theta {
            onset = k;
            below = 0;
        } else {
            below += 1;
            if below >= quiet {
                break;
            }
        }
    }
    let (a, b) = (y(onset - 1).abs(), y(onset).abs());
    let frac = if b > a {
        ((theta - a) / (b - a)).clamp(0.0, 1.0)
    } else {
        1.0
    };
    (onset, onset as f64 - 1.0 + frac)
}

/// Moves each impact's onset to where the recording's own impact template puts it, where the
/// template fits (correlation at least [`super::onset::MIN_CORRELATION`]); nothing without a
/// template (under three clicks in the rhythm).
fn refine_on_template(y: &Diff<'_>, sr: f64, quiet: usize, impacts: &mut [Impact]) {
    let onsets: Vec<usize> = strongest_in_rhythm(impacts)
        .into_iter()
        .map(|k| (impacts[k].time_s * sr).round() as usize)
        .collect();
    let on_template = |t: &[f64]| -> Option<f64> {
        let p = (0..t.len()).max_by(|&a, &b| t[a].abs().total_cmp(&t[b].abs()))?;
        Some(threshold_onset(|k| t[k], p, ONSET_FRACTION * t[p].abs(), 1, quiet).1)
    };
    let Some(template) = super::onset::template(y, &onsets, sr, &on_template) else {
        return;
    };
    for imp in impacts.iter_mut() {
        let rough = (imp.time_s * sr).round() as usize;
        if let Some((onset, c)) = super::onset::refine(y, rough, &template, sr) {
            if c >= super::onset::MIN_CORRELATION {
                imp.time_s = onset / sr;
            }
        }
    }
}

/// The impacts of the rhythm, the strongest first: the ones a recording's templates (its click's
/// shape, its spectrum) are made of.
fn strongest_in_rhythm(impacts: &[Impact]) -> Vec<usize> {
    let mut members: Vec<usize> = (0..impacts.len())
        .filter(|&k| impacts[k].in_rhythm)
        .collect();
    members.sort_by(|&a, &b| impacts[b].strength_db.total_cmp(&impacts[a].strength_db));
    members
}

/// Candidates at least this far above the floor (dB) are loud enough for their spectrum to be
/// judged; quieter ones keep the rhythm's verdict alone.
pub const SPECTRUM_RELIABLE_DB: f64 = 15.0;

/// The second vote: each candidate's spectral signature against the rhythm's strongest impacts'
/// ([`super::spectrum`]); a loud candidate that sounds unlike them is no impact, and the rhythm
/// is found again without it.
fn vote_by_spectrum(x: &[f32], sr: f64, cfg: &DetectorConfig, impacts: &mut [Impact]) {
    use super::spectrum;
    let mut planner = rustfft::FftPlanner::new();
    let at = |t: f64| (t * sr).round().max(0.0) as usize;
    let signatures: Vec<Option<spectrum::Signature>> = (0..impacts.len())
        .map(|k| {
            let next = impacts.get(k + 1).map_or(x.len(), |n| at(n.time_s));
            spectrum::signature(x, sr, at(impacts[k].time_s), next, &mut planner)
        })
        .collect();
    let chosen: Vec<spectrum::Signature> = strongest_in_rhythm(impacts)
        .into_iter()
        .filter_map(|k| signatures[k].clone())
        .take(super::onset::MAX_MEMBERS)
        .collect();
    if chosen.len() < super::onset::MIN_MEMBERS {
        return;
    }
    let Some(template) = spectrum::template(&chosen) else {
        return;
    };
    let mut vetoed = vec![false; impacts.len()];
    for (k, (imp, sig)) in impacts.iter_mut().zip(&signatures).enumerate() {
        let Some(sig) = sig else { continue };
        imp.spectral_similarity = Some(spectrum::similarity(sig, &template));
        imp.decay_ms = sig.decay_ms;
        vetoed[k] = imp.strength_db >= SPECTRUM_RELIABLE_DB && spectrum::unlike(sig, &template);
    }
    if !vetoed.iter().any(|v| *v) {
        return;
    }
    // The rhythm again, among the candidates that sound like impacts.
    let kept: Vec<usize> = (0..impacts.len()).filter(|&k| !vetoed[k]).collect();
    let mut rest: Vec<Impact> = kept
        .iter()
        .map(|&k| Impact {
            score: level_score(impacts[k].strength_db),
            in_rhythm: false,
            ..impacts[k].clone()
        })
        .collect();
    mark_rhythm(&mut rest, cfg);
    for (imp, &k) in rest.into_iter().zip(&kept) {
        impacts[k] = imp;
    }
    for (imp, _) in impacts.iter_mut().zip(&vetoed).filter(|(_, v)| **v) {
        imp.in_rhythm = false;
        imp.score = 0.25 * level_score(imp.strength_db);
    }
}

/// 0 at 10 dB above the floor, 1 at 25 dB.
fn level_score(strength_db: f64) -> f64 {
    ((strength_db - 10.0) / 15.0).clamp(0.0, 1.0)
}

/// Finds the heaviest chain of candidates whose successive flight times shrink by a ratio in
/// [min_ratio, max_ratio] (dynamic programming over the last two members), marks its members
/// and scores the others down.
fn mark_rhythm(impacts: &mut [Impact], cfg: &DetectorConfig) {
    let n = impacts.len();
    if n == 0 {
        return;
    }
    // Bound the cubic search: keep the strongest candidates when there are very many.
    const MAX_CANDIDATES: usize = 400;
    let mut idx: Vec<usize> = (0..n).collect();
    if n > MAX_CANDIDATES {
        idx.sort_by(|&a, &b| impacts[b].strength_db.total_cmp(&impacts[a].strength_db));
        idx.truncate(MAX_CANDIDATES);
        idx.sort();
    }
    let m = idx.len();
    let t: Vec<f64> = idx.iter().map(|&i| impacts[i].time_s).collect();
    let w: Vec<f64> = idx
        .iter()
        .map(|&i| 0.1 + level_score(impacts[i].strength_db))
        .collect();
    // best[i][j]: weight of the best chain ending …, i, j (i < j); prev for back-tracking.
    let mut best = vec![f64::NEG_INFINITY; m * m];
    let mut prev = vec![usize::MAX; m * m];
    let mut top = (w[0], usize::MAX, 0usize);
    for j in 0..m {
        if w[j] > top.0 {
            top = (w[j], usize::MAX, j);
        }
        for i in 0..j {
            let mut b = w[i] + w[j];
            let mut p = usize::MAX;
            let tij = t[j] - t[i];
            for h in 0..i {
                let v = best[h * m + i];
                if v == f64::NEG_INFINITY {
                    continue;
                }
                let ratio = tij / (t[i] - t[h]);
                if ratio >= cfg.min_ratio && ratio <= cfg.max_ratio && v + w[j] > b {
                    b = v + w[j];
                    p = h;
                }
            }
            best[i * m + j] = b;
            prev[i * m + j] = p;
            if b > top.0 {
                top = (b, i, j);
            }
        }
    }
    let mut members = vec![top.2];
    let (mut i, mut j) = (top.1, top.2);
    while i != usize::MAX {
        members.push(i);
        let h = prev[i * m + j];
        j = i;
        i = h;
    }
    for &k in &members {
        impacts[idx[k]].in_rhythm = true;
    }
    for imp in impacts.iter_mut() {
        if !imp.in_rhythm {
            imp.score *= 0.25;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A signal of chirps and silence long enough for several chunks of the energy envelope.
    fn signal(n: usize) -> Vec<f32> {
        (0..n)
            .map(|k| {
                let t = k as f64 / 48_000.0;
                let burst = if (k / 30_000) % 3 == 0 { 1.0 } else { 1e-3 };
                (burst * (2.0 * std::f64::consts::PI * (300.0 + 900.0 * t) * t).sin()) as f32
            })
            .collect()
    }

    #[test]
    fn the_chunked_envelope_is_the_windowed_mean_of_y_squared_wherever_it_is_read() {
        let x = signal(3 * ENERGY_CHUNK + 777);
        let y = Diff { x: &x };
        let half = 24;
        let envelope = Energy::new(y, half);
        let direct = |i: usize| {
            let (lo, hi) = (i.saturating_sub(half), (i + half + 1).min(x.len()));
            y.energy_sum(lo..hi) / (hi - lo) as f64
        };
        // In order, then back and forth across chunk boundaries, and at both ends.
        let mut at: Vec<usize> = (0..x.len()).step_by(97).collect();
        for b in 1..=3 {
            let edge = b * ENERGY_CHUNK;
            at.extend([
                edge - 1,
                edge,
                edge - half - 1,
                edge + half,
                edge - 5000,
                edge + 3,
            ]);
        }
        at.extend([0, 1, x.len() - 1, x.len() - half]);
        // Prefix sums lose the quiet windows after a loud stretch to cancellation, about
        // 10⁻¹⁶ of the chunk's sum: at most 60 dB below a burst here, a relative 10⁻⁷ (under
        // 10⁻⁶ dB, where the thresholds are 6–12 dB).
        for i in at {
            let (e, d) = (envelope.at(i), direct(i));
            assert!((e - d).abs() <= 1e-6 * d, "at {i}: {e} vs {d}");
        }
        // Two chunks kept at most.
        assert!(envelope.chunks.borrow().len() <= 2);
    }

    #[test]
    fn the_first_difference_is_made_where_it_is_read() {
        use super::super::onset::Segments;
        let x = [0.5f32, 0.25, -1.0, 2.0];
        let y = Diff { x: &x };
        assert_eq!(y.at(0), 0.0);
        assert_eq!(y.at(2), -1.25);
        assert_eq!(y.segment(1..4).unwrap().to_vec(), vec![-0.25, -1.25, 3.0]);
        assert!(y.segment(2..5).is_none());
        assert_eq!(y.energy_sum(0..4), 0.0625 + 1.5625 + 9.0);
    }
}
