//! Impact times for the observer: the audio's onsets, each checked against the track, and the
//! track's own velocity jumps where the sound has none.
//!
//! A sound is an impact only if the track shows one there: the arcs fitted before and after it
//! differ by a significant velocity jump ([`ImpactSearch::is_impact`]), the ball approaches the
//! surface before and leaves it after, and the arcs meet within a frame and a half of the sound.
//! A hand clap mid-flight, a footstep or the ringing of a bounce fails that test and is listed
//! with its reason.

use super::{AnalyzeOptions, Sync};
use crate::audio::impacts::Detection as AudioDetection;
use crate::audio::AudioTrack;
use crate::error::{Error, Result};
use crate::track::arcs::{ImpactSearch, JumpEvidence, Point};

/// Where the impact times come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ImpactSource {
    /// The audio's impacts checked against the track, plus the track's where the sound has none;
    /// the track's alone when there is no usable audio.
    Auto,
    /// The audio's impacts checked against the track, and nothing else.
    Audio,
    /// The track's velocity jumps only.
    Video,
}

impl std::str::FromStr for ImpactSource {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "auto" => Ok(ImpactSource::Auto),
            "audio" => Ok(ImpactSource::Audio),
            "video" => Ok(ImpactSource::Video),
            other => Err(Error::invalid("impacts", other, "auto, audio or video")),
        }
    }
}

/// Where one accepted impact's time came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Source {
    Audio,
    Video,
}

/// An impact the observer will jump at.
#[derive(Debug, Clone, serde::Serialize)]
pub struct AcceptedImpact {
    /// The time the observer uses (s, on the video's timeline).
    pub time_s: f64,
    pub source: Source,
    /// The sound's onset (s, before any offset) and its detector score.
    pub audio_time_s: Option<f64>,
    pub audio_score: Option<f64>,
    /// Where the track's arcs meet (s), if the track could check it.
    pub track_time_s: Option<f64>,
    /// The track's own velocities either side (m/s) and r = −v⁺·n / v⁻·n along n = Δv/|Δv|.
    pub track_v_minus_mps: Option<[f64; 2]>,
    pub track_v_plus_mps: Option<[f64; 2]>,
    pub track_r: Option<f64>,
    /// Standard deviations of the track's r and of its impulse direction (rad), from the arcs'
    /// residuals.
    pub track_r_sd: Option<f64>,
    pub track_angle_sd_rad: Option<f64>,
    /// False for a sound in the bounce rhythm with too few frames around it to check.
    pub checked: bool,
}

/// A sound that is not an impact, and why.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RejectedImpact {
    pub time_s: f64,
    pub score: f64,
    pub reason: String,
}

/// The least audio–video offset applied by `--sync auto` or said with `--sync none` (s): the
/// accuracy an impact time must meet.
const OFFSET_WORTH_SAYING_S: f64 = 1e-3;

/// The audio–video offset (audio − video, s) that best explains the track: over the sounds
/// matched to the track's impacts, their median (three or more pairs) or mean.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct OffsetEstimate {
    pub offset_s: f64,
    /// Median absolute deviation of the pairs about the offset (s).
    pub spread_s: f64,
    /// The offset's standard deviation from the track's meeting times alone (s): that of the
    /// mean of the pairs, each at least [`PAIR_SD_FLOOR_S`].
    pub sd_s: f64,
    pub pairs: usize,
}

/// The least standard deviation of one pair's offset (s), which the arcs' residuals alone can
/// underrate (the contact's own duration, the frames blurred across it, the sound's onset): on
/// the 26 fixture renders with two or more pairs, the pairs scatter about their offset by a
/// median absolute deviation of up to 0.23 ms (auto exposure; 1.05 ms on the blurred 30 fps
/// light wall, whose arcs' own sd is larger still), a standard deviation of 0.35 ms.
const PAIR_SD_FLOOR_S: f64 = 3.5e-4;

impl OffsetEstimate {
    /// Whether the track measures an offset beyond the 1 ms an impact time must meet and beyond
    /// its noise: three of the pairs' spreads with three or more pairs; with one or two (a drop
    /// and a bounce or two: the usual clip), three of its sd from the meeting times, and two
    /// pairs within three sds of each other. A few ms moves r̂ by several hundredths (a 7 ms
    /// early Opus sound gave 0.799 for 0.752), and sound alone puts the impacts late by its
    /// travel to the microphone, 2.9 ms a metre.
    pub fn is_measured(&self) -> bool {
        let beyond = |noise: f64| self.offset_s.abs() > (3.0 * noise).max(OFFSET_WORTH_SAYING_S);
        match self.pairs {
            0 => false,
            1 | 2 => beyond(self.sd_s) && self.spread_s <= 3.0 * self.sd_s,
            _ => beyond(self.spread_s),
        }
    }

    /// How it was measured, in words: "median of 5 pairs, spread 0.12 ms" or "one pair, ± 0.25 ms".
    pub fn describe(&self) -> String {
        match self.pairs {
            1 => format!("one pair, ± {:.2} ms", 1e3 * self.sd_s),
            2 => format!("mean of two pairs, ± {:.2} ms", 1e3 * self.sd_s),
            n => format!("median of {n} pairs, spread {:.2} ms", 1e3 * self.spread_s),
        }
    }
}

pub(super) struct Fused {
    pub accepted: Vec<AcceptedImpact>,
    pub rejected: Vec<RejectedImpact>,
    pub track_impacts: Vec<f64>,
    pub offset: Option<OffsetEstimate>,
    pub offset_applied_s: f64,
    /// Where the track stops checking each impact (s on the video's timeline): from here on the
    /// flights are too short for arcs either side of an impact, and the rhythm's sounds are
    /// taken unchecked. The fits of the whole track (drag, readout, gravity) end here.
    pub t_checked_end: Option<f64>,
    /// Where the resolvable bounce sequence ends (s on the video's timeline): the observer uses
    /// the track up to here.
    pub t_stop: Option<f64>,
}

/// A bounce rhythm whose flights get shorter than this many frame intervals has left what the
/// track can check: a flight loses about a frame to each impact's guard, and the arcs either
/// side of an impact need four frames each for a meeting time good to a fraction of a frame.
pub const CHECKABLE_FLIGHT_FRAMES: f64 = 10.0;

/// Flights shorter than this many frame intervals end the analysis: a flight of two frames or
/// less is a ball at rest to the camera (its few positions cannot be told from the bounce's own
/// contact), while three frames still update the observer's velocity.
pub const MIN_FLIGHT_FRAMES: f64 = 3.0;

/// A sound off the bounce rhythm closer than this (s) to a stronger one is its ringing.
const MERGE_S: f64 = 0.03;
/// A sound matches a track impact within this (s) when estimating the offset.
const OFFSET_SEARCH_S: f64 = 0.1;
/// A rhythm sound that cannot be checked is accepted from this score.
const UNCHECKED_MIN_SCORE: f64 = 0.5;

#[derive(Debug, Clone, Copy)]
struct Candidate {
    t: f64,
    score: f64,
    in_rhythm: bool,
    /// Its spectrum's likeness to the rhythm's strongest impacts', when measured.
    similarity: Option<f64>,
}

fn candidates(track: &AudioTrack, det: &AudioDetection) -> Vec<Candidate> {
    let mut c: Vec<Candidate> = det
        .impacts
        .iter()
        .map(|i| Candidate {
            t: i.time_s + track.t0_s,
            score: i.score,
            in_rhythm: i.in_rhythm,
            similarity: i.spectral_similarity,
        })
        .collect();
    c.sort_by(|a, b| a.t.total_cmp(&b.t));
    let mut out: Vec<Candidate> = Vec::new();
    for x in c {
        match out.last_mut() {
            Some(last) if x.t - last.t < MERGE_S && !(x.in_rhythm && last.in_rhythm) => {
                if x.score > last.score + 0.05 {
                    *last = x;
                }
            }
            _ => out.push(x),
        }
    }
    out
}

fn from_track(e: &JumpEvidence) -> AcceptedImpact {
    AcceptedImpact {
        time_s: e.meeting.t,
        source: Source::Video,
        audio_time_s: None,
        audio_score: None,
        track_time_s: Some(e.meeting.t),
        track_v_minus_mps: Some(e.v_minus),
        track_v_plus_mps: Some(e.v_plus),
        track_r: e.restitution(),
        track_r_sd: e.restitution_sd(),
        track_angle_sd_rad: Some(e.angle_sd_rad()),
        checked: true,
    }
}

fn estimate_offset(cands: &[Candidate], seen: &[JumpEvidence]) -> Option<OffsetEstimate> {
    let pairs: Vec<(f64, f64)> = seen
        .iter()
        .filter_map(|e| {
            cands
                .iter()
                .filter(|c| c.score >= UNCHECKED_MIN_SCORE)
                .map(|c| c.t - e.meeting.t)
                .filter(|d| d.abs() < OFFSET_SEARCH_S)
                .min_by(|a, b| a.abs().total_cmp(&b.abs()))
                .map(|d| (d, e.meeting_sd_s.max(PAIR_SD_FLOOR_S)))
        })
        .collect();
    let n = pairs.len();
    if n == 0 {
        return None;
    }
    let mut d: Vec<f64> = pairs.iter().map(|p| p.0).collect();
    d.sort_by(|a, b| a.total_cmp(b));
    let offset = if n >= 3 {
        d[n / 2]
    } else {
        d.iter().sum::<f64>() / n as f64
    };
    let mut dev: Vec<f64> = d.iter().map(|x| (x - offset).abs()).collect();
    dev.sort_by(|a, b| a.total_cmp(b));
    let sd = pairs.iter().map(|p| p.1 * p.1).sum::<f64>().sqrt() / n as f64;
    Some(OffsetEstimate {
        offset_s: offset,
        spread_s: dev[n / 2],
        sd_s: sd,
        pairs: n,
    })
}

enum Verdict {
    Accept(Option<Box<JumpEvidence>>),
    Reject(String),
}

fn judge(
    c: &Candidate,
    t_check: f64,
    e: Option<JumpEvidence>,
    search: &ImpactSearch,
    tol: f64,
) -> Verdict {
    let Some(e) = e else {
        return judge_unchecked(c, "too few tracked frames around it");
    };
    let dv = e.dv_norm();
    if e.z < search.min_z || dv < search.min_dv {
        return Verdict::Reject(format!(
            "the track shows no change of velocity there (|Δv| = {dv:.2} m/s, {:.1} standard deviations): the ball is in flight",
            e.z
        ));
    }
    if !e.reverses {
        return Verdict::Reject(format!(
            "the velocity changes by {dv:.2} m/s there but the ball does not reverse toward and away from a surface"
        ));
    }
    let lag = e.meeting.t - t_check;
    if lag.abs() > tol {
        return Verdict::Reject(format!(
            "the track's nearest impact is {:.1} ms away ({:.4} s)",
            1e3 * lag,
            e.meeting.t
        ));
    }
    Verdict::Accept(Some(Box::new(e)))
}

/// A sound the track cannot check (`why`): an impact when the sound is sure of it, in the bounce
/// rhythm (which the spectrum's veto has cleared of loud sounds unlike the impacts) and either
/// strong or sounding like the rhythm's strongest impacts. The last bounces of a rhythm are the
/// quietest, too quiet for the veto but not for the likeness.
fn judge_unchecked(c: &Candidate, why: &str) -> Verdict {
    let alike = c
        .similarity
        .is_some_and(|s| s >= crate::audio::spectrum::MIN_SIMILARITY);
    if c.in_rhythm && (c.score >= UNCHECKED_MIN_SCORE || alike) {
        Verdict::Accept(None)
    } else if c.in_rhythm {
        Verdict::Reject(format!(
            "{why} to check, too weak (score {:.2}) to take unchecked, and unlike the rhythm's strongest impacts",
            c.score
        ))
    } else {
        Verdict::Reject(format!("{why} to check, and off the bounce rhythm"))
    }
}

pub(super) fn fuse(
    points: &[Point],
    search: &ImpactSearch,
    audio: Option<(&AudioTrack, &AudioDetection)>,
    opts: &AnalyzeOptions,
    warnings: &mut Vec<String>,
) -> Fused {
    let seen = search.find(points);
    let track_impacts: Vec<f64> = seen.iter().map(|e| e.meeting.t).collect();
    let cands = match audio {
        Some((track, det)) if !track.is_silent() => candidates(track, det),
        _ => Vec::new(),
    };
    let offset = estimate_offset(&cands, &seen);
    let measured = offset.filter(OffsetEstimate::is_measured);
    let offset_applied_s = match opts.sync {
        Sync::None => 0.0,
        Sync::Auto => measured.map_or(0.0, |o| o.offset_s),
        Sync::Offset(s) => s,
    };
    if let (Some(o), Sync::None) = (measured, opts.sync) {
        warnings.push(format!(
            "the sounds come {:.1} ms {} the track's impacts ({}): the impact times and r̂ carry that offset; --sync auto (the default) removes it",
            1e3 * o.offset_s.abs(),
            if o.offset_s > 0.0 { "after" } else { "before" },
            o.describe()
        ));
    }
    let use_video_only = opts.impacts == ImpactSource::Video || cands.is_empty();
    if use_video_only {
        if opts.impacts != ImpactSource::Video {
            let why = match audio {
                None => "no audio",
                Some((t, _)) if t.is_silent() => "the audio is silent",
                Some(_) => "no impact sound in the audio",
            };
            warnings.push(format!(
                "{why}: the impact times come from the track (where its arcs meet, to a fraction of a frame), which is less precise than sound"
            ));
        }
        // After the last impact the track shows, the ball may go on bouncing unresolved or
        // roll: the observer stops where the track leaves the last flight's arc.
        let t_stop = track_impacts
            .last()
            .and_then(|&t| search.flight_end(points, t, f64::INFINITY))
            .map(|t| t + 0.5 * search.frame_dt);
        return Fused {
            accepted: seen.iter().map(from_track).collect(),
            rejected: Vec::new(),
            track_impacts,
            offset,
            offset_applied_s,
            t_checked_end: t_stop,
            t_stop,
        };
    }
    // Where the rhythm's flights get too short for the track to check each sound, and where
    // they get too short to use at all. Sounds from the end on are left out together.
    let rhythm: Vec<f64> = cands.iter().filter(|c| c.in_rhythm).map(|c| c.t).collect();
    let first_flight_under = |frames: f64| {
        rhythm
            .windows(2)
            .find(|w| w[1] - w[0] < frames * search.frame_dt)
            .map(|w| w[1])
    };
    let t_check_audio = first_flight_under(CHECKABLE_FLIGHT_FRAMES);
    let t_stop_audio = first_flight_under(MIN_FLIGHT_FRAMES);
    let (cands, short): (Vec<Candidate>, Vec<Candidate>) = match t_check_audio {
        Some(tc) => cands.into_iter().partition(|c| c.t < tc),
        None => (cands, Vec::new()),
    };
    let short: Vec<Candidate> = match t_stop_audio {
        Some(ts) => {
            let later = short.iter().filter(|c| c.t >= ts).count();
            warnings.push(format!(
                "{later} sound(s) from {ts:.4} s on are bounces with flights under {MIN_FLIGHT_FRAMES} frames ({:.0} ms): the ball is as good as at rest to the camera, the analysis ends there",
                1e3 * MIN_FLIGHT_FRAMES * search.frame_dt
            ));
            short.into_iter().filter(|c| c.t < ts).collect()
        }
        None => short,
    };
    let t_stop = t_stop_audio.map(|t| t - offset_applied_s);
    let t_checked_end = t_check_audio.map(|t| t - offset_applied_s);
    // Check each sound at its place on the video's timeline (shifted by the estimated offset, so
    // that a constant lag does not fail the test), with arcs bounded by its neighbours: first
    // every sound and track impact, then only the sounds accepted in that pass.
    let shift = offset.map_or(offset_applied_s, |o| o.offset_s);
    let tol = (1.5 * search.frame_dt).max(0.01);
    // The first bounce too short to check still ends the arc before it.
    let stop_bound: Vec<f64> = t_check_audio.map(|t| t - shift).into_iter().collect();
    let mut bounds: Vec<f64> = cands.iter().map(|c| c.t - shift).collect();
    bounds.extend_from_slice(&track_impacts);
    bounds.extend_from_slice(&stop_bound);
    bounds.sort_by(|a, b| a.total_cmp(b));
    let mut verdicts: Vec<Verdict> = Vec::new();
    for pass in 0..2 {
        verdicts = cands
            .iter()
            .map(|c| {
                let t = c.t - shift;
                let lo = bounds
                    .iter()
                    .rev()
                    .find(|&&b| b < t - search.guard_s)
                    .map_or(f64::NEG_INFINITY, |b| b + search.guard_s);
                let hi = bounds
                    .iter()
                    .find(|&&b| b > t + search.guard_s)
                    .map_or(f64::INFINITY, |b| b - search.guard_s);
                judge(c, t, search.evidence_at(points, t, lo, hi), search, tol)
            })
            .collect();
        if pass == 0 {
            bounds = cands
                .iter()
                .zip(&verdicts)
                .filter(|(_, v)| matches!(v, Verdict::Accept(_)))
                .map(|(c, _)| c.t - shift)
                .collect();
            bounds.extend_from_slice(&stop_bound);
            // A bounce the sound missed still bounds its neighbours' arcs.
            for &tv in &track_impacts {
                if !bounds.iter().any(|b| (b - tv).abs() < tol) {
                    bounds.push(tv);
                }
            }
            bounds.sort_by(|a, b| a.total_cmp(b));
        }
    }
    // Past the checkable flights the rhythm (with the spectrum's veto) is the evidence.
    verdicts.extend(
        short
            .iter()
            .map(|c| judge_unchecked(c, "its flights too short")),
    );
    let cands: Vec<Candidate> = cands.into_iter().chain(short).collect();
    let mut accepted = Vec::new();
    let mut rejected = Vec::new();
    for (c, v) in cands.iter().zip(verdicts) {
        match v {
            Verdict::Accept(e) => {
                let mut a = match &e {
                    Some(e) => from_track(e),
                    None => AcceptedImpact {
                        time_s: 0.0,
                        source: Source::Audio,
                        audio_time_s: None,
                        audio_score: None,
                        track_time_s: None,
                        track_v_minus_mps: None,
                        track_v_plus_mps: None,
                        track_r: None,
                        track_r_sd: None,
                        track_angle_sd_rad: None,
                        checked: false,
                    },
                };
                a.time_s = c.t - offset_applied_s;
                a.source = Source::Audio;
                a.audio_time_s = Some(c.t);
                a.audio_score = Some(c.score);
                accepted.push(a);
            }
            Verdict::Reject(reason) => rejected.push(RejectedImpact {
                time_s: c.t,
                score: c.score,
                reason,
            }),
        }
    }
    for r in &rejected {
        warnings.push(format!(
            "the sound at {:.4} s is not an impact: {}",
            r.time_s, r.reason
        ));
    }
    let unchecked = accepted.iter().filter(|a| !a.checked).count();
    if unchecked > 0 {
        warnings.push(format!(
            "{unchecked} sound(s) in the bounce rhythm had too few tracked frames around them to check against the track (flights under {CHECKABLE_FLIGHT_FRAMES} frames, or the ball unseen); they are used as impacts, flagged unchecked"
        ));
    }
    if opts.impacts == ImpactSource::Auto {
        for e in &seen {
            let t = e.meeting.t;
            if t_checked_end.is_some_and(|ts| t >= ts - search.guard_s) {
                continue;
            }
            if !accepted
                .iter()
                .any(|a| (a.time_s - t).abs() < tol + (shift - offset_applied_s).abs())
            {
                warnings.push(format!(
                    "the track shows a bounce at {t:.4} s with no sound: its time comes from the track"
                ));
                accepted.push(from_track(e));
            }
        }
        accepted.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    }
    if let Some(ts) = t_stop {
        accepted.retain(|a| a.time_s < ts);
    }
    Fused {
        accepted,
        rejected,
        track_impacts,
        offset,
        offset_applied_s,
        t_checked_end,
        t_stop,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn estimate(offset_ms: f64, spread_ms: f64, sd_ms: f64, pairs: usize) -> OffsetEstimate {
        OffsetEstimate {
            offset_s: offset_ms * 1e-3,
            spread_s: spread_ms * 1e-3,
            sd_s: sd_ms * 1e-3,
            pairs,
        }
    }

    #[test]
    fn an_offset_is_measured_beyond_its_noise_and_a_millisecond() {
        // Three or more pairs: their spread is the noise.
        assert!(estimate(4.4, 0.1, 0.05, 7).is_measured());
        assert!(!estimate(4.4, 1.6, 0.05, 7).is_measured());
        assert!(!estimate(0.9, 0.1, 0.05, 7).is_measured());
        // One pair (a drop and a bounce): the meeting time's sd is.
        assert!(estimate(4.4, 0.0, 0.35, 1).is_measured());
        assert!(!estimate(4.4, 0.0, 1.6, 1).is_measured());
        assert!(!estimate(-0.9, 0.0, 0.2, 1).is_measured());
        // Two pairs must agree within three of its sd.
        assert!(estimate(-4.4, 0.3, 0.3, 2).is_measured());
        assert!(!estimate(-4.4, 1.0, 0.3, 2).is_measured());
        assert!(!estimate(4.4, 0.0, 0.0, 0).is_measured());
    }

    #[test]
    fn one_or_two_pairs_give_their_mean_with_the_meeting_times_sd() {
        let jump = |t: f64, sd: f64| {
            let pts: Vec<Point> = (0..12)
                .map(|i| {
                    let s = i as f64 / 60.0 - 0.1;
                    let vy = if s < 0.0 { -3.0 } else { 2.4 };
                    Point {
                        t: t + s,
                        q: [0.3 * s, vy * s - 4.905 * s * s],
                    }
                })
                .collect();
            let mut e =
                crate::track::arcs::jump_evidence(&pts[..6], &pts[6..], [0.0, -9.81], 0.0, 1e-4)
                    .unwrap();
            e.meeting.t = t;
            e.meeting_sd_s = sd;
            e
        };
        let sound = |t: f64| Candidate {
            t,
            score: 1.0,
            in_rhythm: true,
            similarity: None,
        };
        let one = estimate_offset(&[sound(0.5044)], &[jump(0.5, 1e-3)]).unwrap();
        assert_eq!(one.pairs, 1);
        assert!((one.offset_s - 4.4e-3).abs() < 1e-9 && one.spread_s == 0.0);
        assert!((one.sd_s - 1e-3).abs() < 1e-12);
        // Each pair's sd is at least the floor; the mean's is √(Σ sd²)/n.
        let two = estimate_offset(
            &[sound(0.5040), sound(1.3046)],
            &[jump(0.5, 1e-5), jump(1.3, 1e-5)],
        )
        .unwrap();
        assert!((two.offset_s - 4.3e-3).abs() < 1e-9, "{two:?}");
        assert!((two.spread_s - 0.3e-3).abs() < 1e-9);
        assert!((two.sd_s - PAIR_SD_FLOOR_S / 2f64.sqrt()).abs() < 1e-12);
        assert!(two.is_measured());
        // A sound farther than the search from every impact pairs with none.
        assert_eq!(estimate_offset(&[sound(0.7)], &[jump(0.5, 1e-3)]), None);
    }
}
