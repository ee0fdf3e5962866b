//! One recording, from its track and its sound to the estimates: the only module that composes
//! the stages (`../shared/DESIGN.md`).
//!
//! ```text
//! track rows (px) ──scale──▶ q(t) (m) ──arcs──▶ impacts seen in the track
//! audio onsets ──dedupe──▶ candidates ──checked against the arcs──▶ accepted | rejected
//! q(t) + impact times ──observer (11) or (16)──▶ q̂, v̂, α̂, r̂ per sample and per impact
//! ```
//!
//! [`analyze`] is pure (it takes a finished track and decoded audio) so it is tested on simulated
//! tracks; `recording::analyze_to_dir` adds the video and audio decoding (feature `video`).

pub mod acoustic_readout;
pub mod drag;
pub mod impacts;
mod minimise;
pub mod timing;
pub mod verdict;

use crate::audio::impacts::Detection as AudioDetection;
use crate::audio::restitution::{
    acoustic_restitution, acoustic_restitution_with_drag, AcousticRestitution,
};
use crate::audio::AudioTrack;
use crate::error::{num, Error, Result};
use crate::hybrid::Constraint;
use crate::observer::impact_map::wrap_half_turn;
use crate::observer::{Law, Observer, ObserverConfig, ObserverModel, Scheme};
use crate::scale::{Scale, WorldFrame, GRAVITY_MPS2};
use crate::track::arcs::{fit_arc_with_drag, fit_free_flight, ImpactSearch, Point};
use crate::track::clean::TrackRow;
pub use drag::{DragModel, DragOption, DragSource};
pub use impacts::{AcceptedImpact, ImpactSource, OffsetEstimate, RejectedImpact, Source};

/// The noise floor of a tracked centre (px) assumed by the arc tests when a fit leaves less.
pub const CENTRE_NOISE_FLOOR_PX: f64 = 0.1;

/// The acceleration of the observer's model (eq. 5a: u/m).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum GravityModel {
    /// The free fall the track shows (the median over its clean flights, at the diameter's
    /// scale), when two or more flights measure it; 9.81 m/s² down otherwise. A scale a fraction
    /// of a percent off makes 9.81 m/s² disagree with the measured positions, and the observer's
    /// ν̂ drifts by that mismatch over each flight (r̂ biased low by about the scale error).
    Track,
    /// 9.81 m/s² along the image's downward axis.
    Standard,
}

impl std::str::FromStr for GravityModel {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "track" => Ok(GravityModel::Track),
            "standard" => Ok(GravityModel::Standard),
            other => Err(Error::invalid("gravity", other, "track or standard")),
        }
    }
}

/// ε for the observer.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum Eps {
    /// A sixth of the median flight time, within [2 frame intervals, 0.1 s].
    Auto,
    Fixed(f64),
}

impl std::str::FromStr for Eps {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        if s == "auto" {
            return Ok(Eps::Auto);
        }
        let e: f64 = s
            .parse()
            .map_err(|_| Error::invalid("eps", s, "a number of seconds, or auto"))?;
        Ok(Eps::Fixed(e))
    }
}

/// Which audio–video offset to apply to the audio's impact times.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum Sync {
    /// None: the container's timeline as it is (the offset is still estimated and reported).
    None,
    /// The offset the track measures, where it measures it ([`impacts::OffsetEstimate::is_measured`]),
    /// else none: the default, since the sound reaches the microphone late by its travel from
    /// the impact and a phone's audio path can add more.
    Auto,
    /// A given offset (s): audio time − video time.
    Offset(f64),
}

impl std::str::FromStr for Sync {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "none" => Ok(Sync::None),
            "auto" => Ok(Sync::Auto),
            other => other
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite() && x.abs() < 10.0)
                .map(Sync::Offset)
                .ok_or_else(|| {
                    Error::invalid(
                        "sync",
                        other,
                        "none, auto, or an offset in seconds (audio − video, |offset| < 10)",
                    )
                }),
        }
    }
}

/// The settings of one analysis.
#[derive(Debug, Clone, serde::Serialize)]
pub struct AnalyzeOptions {
    pub ball_diameter_m: f64,
    pub eps: Eps,
    pub scheme: Scheme,
    /// A known surface angle (rad): observer (16) instead of (11).
    pub known_alpha_rad: Option<f64>,
    pub impacts: ImpactSource,
    pub sync: Sync,
    pub gravity: GravityModel,
    /// Air drag on the flights: `--drag auto|none|VT_MPS`.
    pub drag: DragOption,
    /// The kind of ball, for its drag when the flights do not determine it (None: unknown).
    pub ball: Option<crate::drag::Ball>,
    /// The camera's rolling-shutter readout: `--readout auto|none|MS`.
    pub readout: timing::ReadoutOption,
    /// How the impacts' onsets are read off the sound: `--onset template|threshold`.
    pub onset: crate::audio::impacts::OnsetMethod,
}

impl Default for AnalyzeOptions {
    fn default() -> Self {
        AnalyzeOptions {
            ball_diameter_m: 0.04,
            eps: Eps::Auto,
            scheme: Scheme::Exact,
            known_alpha_rad: None,
            impacts: ImpactSource::Auto,
            sync: Sync::Auto,
            gravity: GravityModel::Track,
            drag: DragOption::Auto,
            ball: Some(crate::drag::BALLS[0]),
            readout: timing::ReadoutOption::Auto,
            onset: crate::audio::impacts::OnsetMethod::default(),
        }
    }
}

/// One row of the time series: a tracked frame and the observer's estimate after it.
#[derive(Debug, Clone)]
pub struct AnalysisRow {
    /// When the ball was seen: the frame's time plus the rolling shutter's delay at its place.
    pub t_s: f64,
    /// The frame's own time (its timestamp).
    pub t_frame_s: f64,
    pub frame: usize,
    pub q: [f64; 2],
    pub q_hat: [f64; 2],
    pub v_hat: [f64; 2],
    pub alpha_hat_rad: Option<f64>,
    pub r_hat: Option<f64>,
}

/// One impact the observer jumped at, with what it estimated for it.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ImpactEstimate {
    #[serde(flatten)]
    pub impact: AcceptedImpact,
    /// r̂ and α̂ of this impact: the observer's estimate over the flight after it (frozen at the
    /// next impact, or read at the end of the track for the last one). None before convergence.
    pub r_hat: Option<f64>,
    pub alpha_hat_rad: Option<f64>,
    /// When r̂ and α̂ were read (s): the end of the flight after the impact.
    pub estimated_at_s: Option<f64>,
    /// Whether the flight after the impact lasted long enough (4ε) for ν̂ to converge.
    pub converged: bool,
    /// v̂(t_i⁻), v̂(t_i⁺) (m/s, [q₁, q₂]).
    pub v_minus_mps: [f64; 2],
    pub v_plus_mps: [f64; 2],
}

/// Gravity as the track sees it: the free acceleration of the flights, against 9.81 m/s² down.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct GravityCheck {
    /// Mean acceleration of the flights (m/s², [q₁, q₂]) at the diameter's scale.
    pub acceleration_mps2: [f64; 2],
    /// The scale for which the flights fall at 9.81 m/s² (px/m).
    pub implied_px_per_m: f64,
    /// Angle of the fall from the image's vertical (deg, positive toward +q₁): a rolled camera.
    pub tilt_deg: f64,
    pub flights: usize,
    /// Standard error of the fall's magnitude (m/s²): the flights' spread over √n (None for one).
    pub magnitude_se_mps2: Option<f64>,
}

/// Everything one analysis found.
#[derive(Debug, Clone)]
pub struct Analysis {
    pub options: AnalyzeOptions,
    pub frame: WorldFrame,
    pub frame_dt_s: f64,
    pub eps_s: f64,
    /// The acceleration the observer's model used (m/s², [q₁, q₂]).
    pub model_acceleration_mps2: [f64; 2],
    pub rows: Vec<AnalysisRow>,
    pub impacts: Vec<ImpactEstimate>,
    pub rejected: Vec<RejectedImpact>,
    /// Impacts seen in the track, with or without a sound.
    pub track_impacts: Vec<f64>,
    pub offset: Option<OffsetEstimate>,
    pub offset_applied_s: f64,
    /// Each impact both the sound and the track place: (its place in the readout, 0–1; the
    /// sound's time − the track's, s), the detections timed as in this analysis.
    pub offset_pairs: Vec<(f64, f64)>,
    /// The final estimates: medians over the converged impacts (from one impact on).
    pub restitution: Option<f64>,
    pub restitution_sd: Option<f64>,
    pub alpha_rad: Option<f64>,
    pub acoustic: Option<AcousticRestitution>,
    /// The acoustic r with the drag's shorter flights undone (None without drag).
    pub acoustic_with_drag: Option<AcousticRestitution>,
    /// The acoustic r per bounce against its impact speed (with the drag undone when modelled).
    pub acoustic_speed: Option<crate::audio::restitution::SpeedDependence>,
    pub drag: DragModel,
    /// The rolling shutter's readout the detections are timed with.
    pub timing: timing::Timing,
    pub gravity: Option<GravityCheck>,
    /// 95 % intervals of r̂ and α̂.
    pub intervals: verdict::Intervals,
    pub verdict: verdict::Verdict,
    pub warnings: Vec<String>,
}

impl Analysis {
    /// The sound's r the track's is compared with: with the drag's shorter flights undone when
    /// the analysis has drag.
    pub fn acoustic_as_modelled(&self) -> Option<&AcousticRestitution> {
        if self.drag.k_per_m > 0.0 {
            self.acoustic_with_drag.as_ref()
        } else {
            self.acoustic.as_ref()
        }
    }
}

fn median(v: &[f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    let mut s = v.to_vec();
    s.sort_by(|a, b| a.total_cmp(b));
    let n = s.len();
    Some(if n % 2 == 1 {
        s[n / 2]
    } else {
        0.5 * (s[n / 2 - 1] + s[n / 2])
    })
}

fn sd(v: &[f64]) -> Option<f64> {
    if v.len() < 2 {
        return None;
    }
    let m = v.iter().sum::<f64>() / v.len() as f64;
    Some((v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt())
}

/// The typical frame interval (s): the median difference of the tracked frames' times.
/// A quarter turn of the image's coordinates, clockwise on the screen, that makes the ball fall
/// down the image: a phone clip whose rotation tag is wrong or missing, or a camera on its side,
/// shows gravity along x or up the image; the analysis's world frame (q₂ up) needs it down.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GravityTurn {
    /// Clockwise quarter turns (1, 2 or 3).
    pub quarters: u8,
}

impl GravityTurn {
    /// The point (x, y) (image: x right, y down) after the turn, about the origin (the world
    /// frame's origin is placed afterwards).
    pub fn apply(&self, x: f64, y: f64) -> (f64, f64) {
        match self.quarters % 4 {
            0 => (x, y),
            1 => (-y, x),
            2 => (-x, -y),
            _ => (y, -x),
        }
    }

    fn warning(&self) -> String {
        let (toward, turn) = match self.quarters % 4 {
            1 => ("the image's right", "a quarter clockwise"),
            2 => (
                "the image's top (the picture is upside down)",
                "a half turn",
            ),
            _ => ("the image's left", "a quarter counter-clockwise"),
        };
        format!(
            "the ball falls toward {toward}: the video's rotation tag is wrong or missing, or the camera lay on its side; the track is analysed turned {turn}, so that it falls down, and α is measured from that turned image's horizontal"
        )
    }
}

/// The quarter turn that makes gravity point down the image, measured from the track's free
/// fall: the median acceleration of the ball between detections about 1/15 s apart (the few
/// spans across an impact do not move a median), if it is clearly not down already (more than
/// 60° off, and at least five standard errors from zero).
pub fn gravity_turn(
    detections: &[(f64, usize, crate::track::Detection)],
    frame_dt: f64,
) -> Option<GravityTurn> {
    let stride = ((1.0 / 30.0) / frame_dt.max(1e-6)).round().max(1.0) as usize;
    let (mut ax, mut ay) = (Vec::new(), Vec::new());
    for k in stride..detections.len().saturating_sub(stride) {
        let (a, b, c) = (
            &detections[k - stride],
            &detections[k],
            &detections[k + stride],
        );
        let (t1, t2, t3) = (a.0, b.0, c.0);
        // Spans with a gap (a lost ball) are not free fall measured.
        if !(t2 > t1 && t3 > t2) || t3 - t1 > 4.0 * stride as f64 * frame_dt {
            continue;
        }
        let acc = |p1: f64, p2: f64, p3: f64| {
            2.0 * ((p3 - p2) / (t3 - t2) - (p2 - p1) / (t2 - t1)) / (t3 - t1)
        };
        ax.push(acc(a.2.x_px, b.2.x_px, c.2.x_px));
        ay.push(acc(a.2.y_px, b.2.y_px, c.2.y_px));
    }
    if ax.len() < 5 {
        return None;
    }
    let g = [median(&ax)?, median(&ay)?];
    let standard_error = |v: &[f64], m: f64| {
        let dev: Vec<f64> = v.iter().map(|x| (x - m).abs()).collect();
        1.4826 * median(&dev).unwrap_or(0.0) * 1.2533 / (v.len() as f64).sqrt()
    };
    let se = standard_error(&ax, g[0]).hypot(standard_error(&ay, g[1]));
    let magnitude = g[0].hypot(g[1]);
    if magnitude.is_nan() || magnitude <= 5.0 * se || g[1] >= 0.5 * magnitude {
        return None;
    }
    (1..4u8)
        .map(|q| GravityTurn { quarters: q })
        .max_by(|a, b| a.apply(g[0], g[1]).1.total_cmp(&b.apply(g[0], g[1]).1))
}

/// ε = `auto`: a sixth of the median flight, at least two frame intervals and at most 0.1 s
/// unless two frame intervals are longer (a clip of under 20 distinct frames a second).
fn auto_eps(median_flight_s: Option<f64>, frame_dt: f64) -> f64 {
    let lo = if frame_dt.is_finite() && frame_dt > 0.0 {
        2.0 * frame_dt
    } else {
        0.0
    };
    let hi = 0.1f64.max(lo);
    let e = median_flight_s
        .filter(|f| f.is_finite() && *f > 0.0)
        .unwrap_or(0.3)
        / 6.0;
    e.clamp(lo, hi)
}

fn frame_interval(rows: &[TrackRow]) -> Option<f64> {
    let t: Vec<f64> = rows
        .iter()
        .filter(|r| !r.duplicate)
        .map(|r| r.t_s)
        .collect();
    let d: Vec<f64> = t
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| *d > 0.0)
        .collect();
    median(&d)
}

/// The free acceleration of each clean flight (at least 8 frames, fitted with the search's drag),
/// their componentwise median against gravity.
fn gravity_check(
    points: &[Point],
    impacts: &[f64],
    frame: &WorldFrame,
    search: &ImpactSearch,
) -> Option<GravityCheck> {
    let (ax, ay): (Vec<f64>, Vec<f64>) = drag::flights(points, impacts, search)
        .iter()
        .filter_map(|f| fit_free_flight(f, search.drag_k))
        .map(|(a, _)| (a[0], a[1]))
        .unzip();
    let flights = ax.len();
    let a = [median(&ax)?, median(&ay)?];
    let g = a[0].hypot(a[1]);
    let magnitudes: Vec<f64> = ax.iter().zip(&ay).map(|(x, y)| x.hypot(*y)).collect();
    Some(GravityCheck {
        acceleration_mps2: a,
        implied_px_per_m: frame.scale.px_per_m * g / GRAVITY_MPS2,
        tilt_deg: a[0].atan2(-a[1]).to_degrees(),
        flights,
        magnitude_se_mps2: sd(&magnitudes).map(|s| s / (flights as f64).sqrt()),
    })
}

/// Analyses a finished track (`rows`, px) with the audio's impact candidates, if any.
pub fn analyze(
    rows: &[TrackRow],
    audio: Option<(&AudioTrack, &AudioDetection)>,
    opts: &AnalyzeOptions,
) -> Result<Analysis> {
    analyze_with_camera(rows, audio, opts, None)
}

/// [`analyze`] with what the recording says of its frames' timing (`camera`: the displayed
/// frame, the readout's direction, a readout tag), so that each detection is timed when its
/// place in the frame was exposed (the rolling shutter, issue 13).
///
/// The track is analysed with the frame times first: that run's flights give the readout
/// estimate (and its r̂ is reported as the uncorrected one); then again with the readout chosen
/// (`--readout`, the tag, or the estimate where the track determines it).
pub fn analyze_with_camera(
    rows: &[TrackRow],
    audio: Option<(&AudioTrack, &AudioDetection)>,
    opts: &AnalyzeOptions,
    camera: Option<&timing::CameraTiming>,
) -> Result<Analysis> {
    let axis = camera.map(|c| c.axis);
    let mut plain = analyze_timed(rows, audio, opts, camera, &timing::Timing::none(axis))?;
    let estimate = plain.timing.estimate;
    let mut warnings = Vec::new();
    let max_s = timing::max_readout_s(frame_interval(rows).unwrap_or(1.0 / 30.0));
    let chosen = match (timing::fixed(opts.readout, camera), camera) {
        (Some(t), _) => timing::Timing { estimate, ..t },
        (None, Some(c)) => {
            let by_sound = |from_flights: &timing::Timing| {
                (from_flights.source == timing::ReadoutSource::None)
                    .then(|| readout_by_sound(rows, audio, opts, c, &plain, max_s))
                    .flatten()
            };
            estimated_readout(estimate, c.axis, by_sound, &mut warnings)
        }
        (None, None) => timing::Timing::none(axis),
    };
    let chosen = timing::Timing {
        exposure: plain.timing.exposure,
        odd_frames: plain.timing.odd_frames.clone(),
        ..chosen
    };
    timing::cross_check(&chosen, &mut warnings);
    // The frames' times analysed are kept where a readout is used: the sound's r may prefer them.
    let (mut analysis, plain) = if chosen.readout_s > 0.0 {
        let mut a = analyze_timed(rows, audio, opts, camera, &chosen)?;
        a.timing = timing::Timing {
            restitution_without_correction: plain.restitution,
            ..chosen
        };
        (a, Some(plain))
    } else {
        plain.timing = chosen;
        (plain, None)
    };
    let run_at = |tau: f64, base: &timing::Timing| {
        let timed = timing::Timing {
            readout_s: tau,
            ..base.clone()
        };
        analyze_timed(rows, audio, opts, camera, &timed).ok()
    };
    let mut probed: Vec<Analysis> = readout_probes(&analysis.timing, opts.readout, max_s)
        .into_iter()
        .filter_map(|p| run_at(p, &analysis.timing))
        .collect();
    let weighed = readout_by_acoustic_r(&analysis, &probed, plain.as_ref(), &|t| {
        run_at(t, &analysis.timing)
    });
    let mut sound_doubted = false;
    let weighed = match weighed {
        Some(Ok(a)) => Some(a),
        Some(Err(disagreement)) => {
            // Two measures of the same r that no readout reconciles: the result is in doubt.
            analysis.verdict.doubt(disagreement);
            sound_doubted = true;
            None
        }
        None => None,
    };
    if let Some(weighed) = weighed {
        let moved = (weighed.timing.readout_s - analysis.timing.readout_s).abs() > 1e-5;
        if moved {
            // The estimate's own warnings, the only ones here (an estimated readout is never
            // cross-checked), are superseded by the sound's r.
            warnings.clear();
        }
        let narrowed = weighed.timing.readout_sd_s != analysis.timing.readout_sd_s;
        analysis = weighed;
        if moved || narrowed {
            probed = readout_probes(&analysis.timing, opts.readout, max_s)
                .into_iter()
                .filter_map(|p| run_at(p, &analysis.timing))
                .collect();
        }
    }
    for other in &probed {
        widen_for_readout(&mut analysis, other);
    }
    // Whatever the readout: the sound's r against r̂'s final interval.
    if !sound_doubted {
        if let Some(reason) = acoustic_readout::sound_disagreement(&analysis) {
            analysis.verdict.doubt(reason);
        }
    }
    analysis.warnings.extend(warnings);
    Ok(analysis)
}

/// Where the readout estimated is loose, its sd over 1.5 ms (the flights', the drag fitted with
/// it; or the sound's lag across the frame, a drag fitted at it), the readout the sound's r of
/// each bounce agrees with as well ([`acoustic_readout`]): the analysis timed with it. None
/// where that does not apply: a readout given or tagged, one the flights determine, or no
/// sound's r to weigh by. The readouts weighed are those analysed (`analysis` at τ̂, `probed` a
/// sd either side, `plain` the frames' times), and the least of the cost with Δ linear between
/// them, analysed in turn: r̂ − r_sound jumps where the drag the analysis fits is told from
/// none, so the choice is the analysed readout of least cost. Err: the sound's r disagrees with
/// the track's at every readout analysed, and why that leaves the readout as it is.
fn readout_by_acoustic_r(
    analysis: &Analysis,
    probed: &[Analysis],
    plain: Option<&Analysis>,
    run_at: &dyn Fn(f64) -> Option<Analysis>,
) -> Option<std::result::Result<Analysis, String>> {
    let t = &analysis.timing;
    let loose = match t.sound {
        Some(s) => s.sd_s > timing::DETERMINED_SD_S,
        None => t.estimate.is_some_and(|e| !e.determined),
    };
    if t.source != timing::ReadoutSource::Estimated || !loose {
        return None;
    }
    let (prior_s, prior_sd_s) = (t.readout_s, t.readout_sd_s?);
    let at_estimate = acoustic_readout::agreement(analysis)?;
    let mut weighed: Vec<(f64, acoustic_readout::Agreement, Analysis)> = std::iter::once(analysis)
        .chain(probed)
        .chain(plain)
        .filter_map(|a| {
            Some((
                a.timing.readout_s,
                acoustic_readout::agreement(a)?,
                a.clone(),
            ))
        })
        .collect();
    let samples = |w: &[(f64, acoustic_readout::Agreement, Analysis)]| -> Vec<_> {
        w.iter().map(|(tau, ag, _)| (*tau, *ag)).collect()
    };
    let (tau, _) = acoustic_readout::least_cost(prior_s, prior_sd_s, &samples(&weighed))?;
    if weighed.iter().all(|w| (w.0 - tau).abs() > 1e-5) {
        if let Some(a) = run_at(tau) {
            if let Some(ag) = acoustic_readout::agreement(&a) {
                weighed.push((tau, ag, a));
            }
        }
    }
    if acoustic_readout::disagrees_everywhere(&samples(&weighed)) {
        return Some(Err(acoustic_readout::disagreement_warning(&samples(
            &weighed,
        ))));
    }
    let (_, sd) = acoustic_readout::least_cost(prior_s, prior_sd_s, &samples(&weighed))?;
    let best = acoustic_readout::least_costly(prior_s, prior_sd_s, &samples(&weighed))?;
    let (tau, at_choice, mut chosen) = weighed.swap_remove(best);
    let found = acoustic_readout::AcousticReadout {
        readout_s: tau,
        sd_s: sd,
        at_estimate,
        at_choice,
    };
    let prior = if t.sound.is_some() {
        "the sound's lag across the frame and the air drag fitted at it"
    } else {
        "the flights (the air drag fitted with them)"
    };
    // Where it keeps the readout, the estimate's own warning says enough.
    if (tau - prior_s).abs() > 1e-5 {
        chosen.warnings.push(acoustic_readout::warning(
            prior, prior_s, prior_sd_s, &found,
        ));
    }
    chosen.timing = timing::Timing {
        readout_s: tau,
        readout_sd_s: Some(sd),
        acoustic: Some(found),
        ..t.clone()
    };
    Some(Ok(chosen))
}

/// The readout `--readout auto` finds without a tag: the flights' estimate where they tell it
/// ([`timing::choose`]), else the sound's (`by_sound`, given what the flights chose), else none
/// with the flights' warning.
fn estimated_readout(
    estimate: Option<timing::ReadoutEstimate>,
    axis: crate::timing::ReadoutAxis,
    by_sound: impl FnOnce(&timing::Timing) -> Option<timing::SoundReadout>,
    warnings: &mut Vec<String>,
) -> timing::Timing {
    let mut said = Vec::new();
    let from_flights = timing::choose(estimate, axis, &mut said);
    match by_sound(&from_flights) {
        Some(s) => {
            warnings.push(timing::sound_readout_warning(&s));
            timing::Timing {
                readout_s: s.readout_s,
                readout_sd_s: Some(s.sd_s),
                source: timing::ReadoutSource::Estimated,
                sound: Some(s),
                ..from_flights
            }
        }
        None => {
            warnings.extend(said);
            from_flights
        }
    }
}

/// The readout the sound shows where the flights cannot tell it ([`timing::readout_from_sound`]):
/// from the analysis at the frames' times, then again with the detections timed by it, each
/// time adding the lag the sound still shows across the readout, until it shows none (the
/// track's meeting times, and the drag the flights give, move with the timing). None where the
/// sound does not show one beyond three of its sds.
fn readout_by_sound(
    rows: &[TrackRow],
    audio: Option<(&AudioTrack, &AudioDetection)>,
    opts: &AnalyzeOptions,
    camera: &timing::CameraTiming,
    plain: &Analysis,
    max_s: f64,
) -> Option<timing::SoundReadout> {
    let first = timing::readout_from_sound(&plain.offset_pairs)?;
    if first.readout_s <= timing::SIGNIFICANT_SD * first.sd_s {
        return None;
    }
    let mut found = timing::SoundReadout {
        readout_s: first.readout_s.clamp(0.0, max_s),
        ..first
    };
    for _ in 0..SOUND_READOUT_ROUNDS {
        let timed = timing::Timing {
            readout_s: found.readout_s,
            ..timing::Timing::none(Some(camera.axis))
        };
        let again = analyze_timed(rows, audio, opts, Some(camera), &timed).ok()?;
        let left = timing::readout_from_sound(&again.offset_pairs)?;
        found = timing::SoundReadout {
            readout_s: (found.readout_s + left.readout_s).clamp(0.0, max_s),
            ..left
        };
        if left.readout_s.abs() < SOUND_READOUT_SETTLED_S {
            break;
        }
    }
    (found.readout_s > timing::SIGNIFICANT_SD * found.sd_s).then_some(found)
}

/// [`readout_by_sound`] refines its readout this many times at most, and stops when the sound
/// shows less than this (s) still to add.
const SOUND_READOUT_ROUNDS: usize = 4;
const SOUND_READOUT_SETTLED_S: f64 = 1e-4;

/// The readouts the track cannot exclude, at which r̂ and α̂ are found again to widen their
/// intervals: τ̂ ± its sd when the estimate is used; when `--readout auto` keeps the frames'
/// times because the estimate is within its noise of none, up to τ̂ + sd. A stated readout (a
/// tag, `--readout`) has none. The drag is fitted again at each, so the intervals follow the
/// drag-readout valley, where r̂ is not linear in τ (the drag cannot be negative).
fn readout_probes(t: &timing::Timing, opt: timing::ReadoutOption, max_s: f64) -> Vec<f64> {
    let Some(e) = t.estimate.filter(|e| e.sd_s.is_finite()) else {
        return Vec::new();
    };
    let within = |tau: f64| tau.clamp(0.0, max_s);
    let probes = match (t.source, opt) {
        (timing::ReadoutSource::Estimated, _) => {
            // The readout's own sd: the flights', the sound's lag's, or either narrowed by the
            // sound's r.
            let sd = t.readout_sd_s.unwrap_or(e.sd_s);
            vec![within(t.readout_s - sd), within(t.readout_s + sd)]
        }
        (timing::ReadoutSource::None, timing::ReadoutOption::Auto) => {
            vec![within(e.readout_s + e.sd_s)]
        }
        _ => Vec::new(),
    };
    probes
        .into_iter()
        .filter(|p| (p - t.readout_s).abs() > 1e-5)
        .collect()
}

/// Widens the intervals of `a` by how far r̂ and α̂ move in `other`, the same analysis timed
/// with a readout one sd away: that move is the sd the readout's uncertainty gives them.
fn widen_for_readout(a: &mut Analysis, other: &Analysis) {
    if let (Some(r), Some(r1), Some(ci)) = (
        a.restitution,
        other.restitution,
        a.intervals.restitution_ci95,
    ) {
        a.intervals.restitution_ci95 = Some(verdict::widen(ci, r, (r1 - r).abs()));
    }
    if let (Some(al), Some(al1), Some(ci)) =
        (a.alpha_rad, other.alpha_rad, a.intervals.alpha_ci95_deg)
    {
        let shift = (al1 - al).to_degrees().abs();
        a.intervals.alpha_ci95_deg = Some(verdict::widen(ci, al.to_degrees(), shift));
    }
}

/// The warning that names a frame timed at its own time (`e` the clip's exposure, s).
fn odd_frame_warning(frame_index: usize, f: &timing::OddFrame, e: f64) -> String {
    let when = format!(
        "{:.1} ms {}",
        1e3 * f.shift_s.abs(),
        if f.shift_s < 0.0 { "earlier" } else { "later" }
    );
    match f.cause {
        timing::OddCause::Exposure { own_s } => format!(
            "frame {frame_index} was exposed {:.1} ms where the others were {:.1} ms (its blur streak, and its place off its neighbours' arc): its detection is timed at its own middle, {when}",
            1e3 * own_s,
            1e3 * e,
        ),
        timing::OddCause::Time {
            along_px,
            across_px,
        } => format!(
            "frame {frame_index} shows the ball {:.1} px along its path off its neighbours' arc and {:.1} px across it, its blur streak the others': the ball's place at another time than the frame's, as a phone's last frame can be; its detection is timed where the arc puts it, {when}",
            along_px.abs(),
            across_px.abs(),
        ),
    }
}

/// One analysis with the detections timed by `timing`. With the frame times (τ = 0) and a
/// known frame, it also estimates the readout from its flights.
fn analyze_timed(
    rows: &[TrackRow],
    audio: Option<(&AudioTrack, &AudioDetection)>,
    opts: &AnalyzeOptions,
    camera: Option<&timing::CameraTiming>,
    timing: &timing::Timing,
) -> Result<Analysis> {
    let mut warnings: Vec<String> = Vec::new();
    let seen: Vec<&TrackRow> = rows
        .iter()
        .filter(|r| !r.duplicate && r.detection.is_some())
        .collect();
    let detections: Vec<(f64, usize, crate::track::Detection)> = seen
        .iter()
        .filter_map(|r| {
            let d = r.detection?;
            Some((
                timing::retime(r.t_s, d.x_px, d.y_px, timing, camera),
                r.frame,
                d,
            ))
        })
        .collect();
    let frame_times: Vec<f64> = seen.iter().map(|r| r.t_s).collect();
    // Each detection's place in the readout, in the displayed frame (before any turn below).
    let fractions: Vec<f64> = match camera {
        Some(c) => detections
            .iter()
            .map(|(_, _, d)| c.axis.fraction(d.x_px, d.y_px, c.width_px, c.height_px))
            .collect(),
        None => Vec::new(),
    };
    if detections.len() < 3 {
        return Err(Error::Analysis(format!(
            "the ball was found in {} frame(s): too few to analyse",
            detections.len()
        )));
    }
    let frame_dt = frame_interval(rows).unwrap_or(1.0 / 30.0);
    let mut detections = detections;
    if let Some(turn) = gravity_turn(&detections, frame_dt) {
        warnings.push(turn.warning());
        for (_, _, d) in detections.iter_mut() {
            (d.x_px, d.y_px) = turn.apply(d.x_px, d.y_px);
        }
    }
    let diameters: Vec<(f64, f64)> = detections
        .iter()
        .filter(|(_, _, d)| !d.edge_cut)
        .map(|(t, _, d)| (*t, d.diameter_px))
        .collect();
    let scale = Scale::from_diameters(&diameters, opts.ball_diameter_m)?;
    let frame = WorldFrame {
        scale,
        x_ref_px: detections[0].2.x_px,
        y_ref_px: detections
            .iter()
            .map(|d| d.2.y_px)
            .fold(f64::NEG_INFINITY, f64::max),
    };
    let duration = detections[detections.len() - 1].0 - detections[0].0;
    let drift = scale.drift_over(duration);
    if drift != 0.0 {
        warnings.push(format!(
            "the ball's apparent size changes by {:+.1} % over the clip (moving toward or away from the camera): the scale follows it",
            100.0 * drift
        ));
    }
    let mut points: Vec<Point> = detections
        .iter()
        .map(|(t, _, d)| Point {
            t: *t,
            q: frame.to_world(*t, d.x_px, d.y_px),
        })
        .collect();
    let floor = CENTRE_NOISE_FLOOR_PX / scale.px_per_m;
    let mut search = ImpactSearch::new([0.0, -GRAVITY_MPS2], frame_dt, floor);
    search.drag_k = drag::prior_k(opts.drag, opts.ball);
    search.sigma = search.estimate_noise(&points);

    // Impacts: the track's own, the audio's checked against them; with the drag the flights
    // show, when it differs from the one they were first searched with.
    let mut fuse_warnings = Vec::new();
    let mut fused = impacts::fuse(&points, &search, audio, opts, &mut fuse_warnings);
    // The exposure, from the blur streaks between those impacts: the flights end before the
    // frames exposed across an impact.
    let first_times: Vec<f64> = fused.accepted.iter().map(|i| i.time_s).collect();
    let exposure = timing::exposure(&timing::streak_samples(&detections, &first_times));
    search.half_exposure_s = exposure.map_or(0.0, |e| 0.5 * e.exposure_s);
    // A frame exposed for its own time, or taken at another, is timed at its own, and the sounds
    // checked again against the track so timed.
    let last_frame = rows.last().map(|r| r.frame);
    let odd = timing::odd_frames(
        &detections,
        &first_times,
        exposure.as_ref(),
        frame_dt,
        last_frame,
    );
    for f in &odd {
        let (t, frame_index, d) = &mut detections[f.index];
        *t += f.shift_s;
        points[f.index] = Point {
            t: *t,
            q: frame.to_world(*t, d.x_px, d.y_px),
        };
        let e = exposure.map_or(0.0, |e| e.exposure_s);
        warnings.push(odd_frame_warning(*frame_index, f, e));
    }
    if !odd.is_empty() {
        fuse_warnings.clear();
        fused = impacts::fuse(&points, &search, audio, opts, &mut fuse_warnings);
    }
    let odd_frames: Vec<(usize, f64)> = odd
        .iter()
        .map(|f| (detections[f.index].1, f.shift_s))
        .collect();
    let mut drag_warnings = Vec::new();
    let drag_estimate = (opts.drag == DragOption::Auto)
        .then(|| {
            let times: Vec<f64> = fused.accepted.iter().map(|i| i.time_s).collect();
            drag::estimate(&checked_part(&points, &fused, &search), &times, &search)
        })
        .flatten();
    let mut drag = drag::choose(opts.drag, opts.ball, drag_estimate, &mut drag_warnings);
    if drag.k_per_m != search.drag_k {
        search.drag_k = drag.k_per_m;
        search.sigma = floor;
        search.sigma = search.estimate_noise(&points);
        fuse_warnings.clear();
        fused = impacts::fuse(&points, &search, audio, opts, &mut fuse_warnings);
    }
    warnings.extend(fuse_warnings);
    warnings.extend(drag_warnings);
    let accepted = fused.accepted.clone();
    let offset_pairs = camera.map_or_else(Vec::new, |c| offset_pairs(&accepted, &detections, c));
    // The readout the flights show, from the run with the frame times.
    let mut timing_out = match camera {
        Some(_) if timing.readout_s == 0.0 => {
            let times: Vec<f64> = accepted.iter().map(|i| i.time_s).collect();
            let clean = checked_part(&points, &fused, &search);
            timing::Timing {
                estimate: timing::estimate(
                    &clean,
                    &fractions,
                    &times,
                    &search,
                    timing::drag_fit(&drag),
                    timing::max_readout_s(frame_dt),
                ),
                ..timing.clone()
            }
        }
        _ => timing.clone(),
    };
    let impact_times: Vec<f64> = accepted.iter().map(|i| i.time_s).collect();
    timing_out.exposure = timing::exposure(&timing::streak_samples(&detections, &impact_times));
    timing_out.odd_frames = odd_frames;
    let offset_applied = fused.offset_applied_s;
    // The fall and ε from the flights the track checked; the observer follows the track up to
    // the end of the resolvable bounce sequence, through the short flights too.
    let checked = checked_part(&points, &fused, &search);
    let checked_times: Vec<f64> = impact_times
        .iter()
        .copied()
        .filter(|&t| fused.t_checked_end.is_none_or(|tc| t < tc))
        .collect();
    let points = until(&points, fused.t_stop, &search);
    if checked.len() < 3 {
        return Err(Error::Analysis(
            "the ball was tracked in too few frames before its bounces became too short to resolve"
                .into(),
        ));
    }

    let gravity = gravity_check(&checked, &checked_times, &frame, &search);
    if let Some(g) = &gravity {
        warnings.extend(gravity_warnings(g, &scale, opts));
    }
    let accel = model_acceleration(gravity.as_ref(), opts);

    // ε.
    let flights: Vec<f64> = checked_times.windows(2).map(|w| w[1] - w[0]).collect();
    let eps = match opts.eps {
        Eps::Fixed(e) => e,
        Eps::Auto => auto_eps(median(&flights), frame_dt),
    };
    let cfg = ObserverConfig::new(eps, opts.scheme)?;
    if opts.scheme == Scheme::Euler && frame_dt >= cfg.euler_stability_limit_s() {
        return Err(Error::invalid(
            "eps",
            num(eps),
            format!(
                "the euler scheme needs ε > {} s at this frame interval ({} s): raise --eps or use --scheme exact",
                num(frame_dt / 2.0),
                num(frame_dt)
            ),
        ));
    }

    let run = Run {
        points: &points,
        detections: &detections,
        frame_times: &frame_times,
        accepted: &accepted,
        search: &search,
        cfg,
        opts,
        half_exposure_s: search.half_exposure_s,
    };
    // The observer three times, side by side: with the model; through the drag-free model
    // (the size of the drag correction); with the measured free fall one standard error
    // stronger (its share of r̂'s uncertainty).
    let mut free = search;
    free.drag_k = 0.0;
    let stronger_fall = match (&gravity, accel == model_acceleration(None, opts)) {
        (Some(g), false) => g.magnitude_se_mps2.map(|se| {
            let scale = 1.0 + se / accel[0].hypot(accel[1]);
            [accel[0] * scale, accel[1] * scale]
        }),
        _ => None,
    };
    let (observed, observed_free, observed_stronger) = std::thread::scope(|scope| {
        let without_drag = (drag.k_per_m > 0.0).then(|| {
            scope.spawn(|| {
                let gravity_free = gravity_check(&checked, &checked_times, &frame, &free);
                let accel_free = model_acceleration(gravity_free.as_ref(), opts);
                Run {
                    search: &free,
                    ..run
                }
                .observe(accel_free, 0.0)
            })
        });
        let stronger = stronger_fall.map(|a| scope.spawn(move || run.observe(a, drag.k_per_m)));
        let main = run.observe(accel, drag.k_per_m);
        use crate::parallel::joined;
        (main, without_drag.map(joined), stronger.map(joined))
    });
    let (series, estimates) = observed?;
    let (restitution, restitution_sd, alpha_rad) = final_estimates(&estimates, opts);
    if let Some(o) = observed_free {
        drag.restitution_without_drag = final_estimates(&o?.1, opts).0;
    }
    let gravity_sd = match (observed_stronger, restitution) {
        (Some(o), Some(r)) => final_estimates(&o?.1, opts)
            .0
            .map_or(0.0, |r1| (r1 - r).abs()),
        _ => 0.0,
    };
    if estimates.iter().any(|e| !e.converged) && estimates.len() >= 2 {
        let n = estimates.iter().filter(|e| !e.converged).count();
        warnings.push(format!(
            "{n} impact(s) are followed by a flight shorter than 4ε = {:.3} s: their r̂ is left out of the final estimate",
            4.0 * eps
        ));
    }
    let audio_times: Vec<f64> = accepted
        .iter()
        .filter(|i| i.source == Source::Audio)
        .filter_map(|i| i.audio_time_s)
        .collect();
    let acoustic = acoustic_restitution(&audio_times);
    let acoustic_with_drag = drag
        .terminal_speed_mps()
        .and_then(|vt| acoustic_restitution_with_drag(&audio_times, vt));
    let acoustic_speed = acoustic.as_ref().and_then(|a| {
        crate::audio::restitution::speed_dependence(
            acoustic_with_drag.as_ref().unwrap_or(a),
            drag.terminal_speed_mps(),
        )
    });
    if let (Some(_), Some(a)) = (&acoustic, alpha_rad) {
        if a.abs() > 2f64.to_radians() {
            warnings.push(format!(
                "the acoustic r assumes a vertical bounce on a level floor, but α̂ = {:.1}°: it is not comparable",
                a.to_degrees()
            ));
        }
    }
    // The systematic parts of r̂'s uncertainty, shared by every impact: the drag model's k, and
    // the measured free fall the observer's model uses (gravity_sd above).
    let intervals = verdict::intervals(
        &estimates,
        restitution,
        alpha_rad,
        opts.known_alpha_rad.is_none(),
        drag.restitution_sd(restitution).hypot(gravity_sd),
        accel,
    );
    let verdict = verdict::judge(&verdict::Evidence {
        estimates: &estimates,
        restitution,
        alpha_rad: alpha_rad.filter(|_| opts.known_alpha_rad.is_none()),
        gravity_scale_ratio: gravity
            .as_ref()
            .map(|g| g.implied_px_per_m / scale.px_per_m),
        accel,
    });
    Ok(Analysis {
        options: opts.clone(),
        frame,
        frame_dt_s: frame_dt,
        eps_s: eps,
        model_acceleration_mps2: accel,
        rows: series,
        impacts: estimates,
        rejected: fused.rejected,
        track_impacts: fused.track_impacts,
        offset: fused.offset,
        offset_applied_s: offset_applied,
        offset_pairs,
        restitution,
        restitution_sd,
        alpha_rad,
        acoustic,
        acoustic_with_drag,
        acoustic_speed,
        drag,
        timing: timing_out,
        gravity,
        intervals,
        verdict,
        warnings,
    })
}

/// [`Analysis::offset_pairs`]: each impact the sound and the track both place, with the
/// readout fraction of the detection nearest the track's time for it.
fn offset_pairs(
    accepted: &[AcceptedImpact],
    detections: &[(f64, usize, crate::track::Detection)],
    camera: &timing::CameraTiming,
) -> Vec<(f64, f64)> {
    accepted
        .iter()
        .filter_map(|i| {
            let (heard, seen) = (i.audio_time_s?, i.track_time_s?);
            let (_, _, d) = detections
                .iter()
                .min_by(|a, b| (a.0 - seen).abs().total_cmp(&(b.0 - seen).abs()))?;
            let f = camera
                .axis
                .fraction(d.x_px, d.y_px, camera.width_px, camera.height_px);
            Some((f, heard - seen))
        })
        .collect()
}

/// The points whose flights the track checked: the fits of the whole track use these.
fn checked_part(points: &[Point], fused: &impacts::Fused, search: &ImpactSearch) -> Vec<Point> {
    until(points, fused.t_checked_end, search)
}

/// The points before the impact at `t_end` (its guard excluded), or all.
fn until(points: &[Point], t_end: Option<f64>, search: &ImpactSearch) -> Vec<Point> {
    match t_end {
        Some(ts) => points
            .iter()
            .copied()
            .filter(|p| p.t < ts - search.guard_s)
            .collect(),
        None => points.to_vec(),
    }
}

/// What the gravity check says about the scale and the camera's roll.
fn gravity_warnings(g: &GravityCheck, scale: &Scale, opts: &AnalyzeOptions) -> Vec<String> {
    let mut out = Vec::new();
    let ratio = g.implied_px_per_m / scale.px_per_m;
    if (ratio - 1.0).abs() > 0.1 {
        out.push(format!(
            "the flights fall at {:.2} m/s² at the scale of the ball's size ({:.1} px/m): is the ball diameter ({} m) right? Gravity implies {:.1} px/m",
            g.acceleration_mps2[0].hypot(g.acceleration_mps2[1]),
            scale.px_per_m,
            num(opts.ball_diameter_m),
            g.implied_px_per_m
        ));
    }
    if g.tilt_deg.abs() > 3.0 {
        out.push(format!(
            "the ball falls {:.1}° off the image's vertical: the camera is rolled, and α is measured against the image's horizontal",
            g.tilt_deg
        ));
    }
    out
}

/// The observer's acceleration: the track's free fall (`--gravity track`, two flights or more)
/// or 9.81 m/s² down.
fn model_acceleration(gravity: Option<&GravityCheck>, opts: &AnalyzeOptions) -> [f64; 2] {
    match (gravity, opts.gravity) {
        (Some(g), GravityModel::Track) if g.flights >= 2 => g.acceleration_mps2,
        _ => [0.0, -GRAVITY_MPS2],
    }
}

/// The final estimates: medians over the converged impacts (all impacts when none converged).
/// One impact is enough: the observer's r̂ and α̂ over the flight after it are defined from its
/// first impact on (w = v̂(t₁⁻) against ν̂ → v(t₁⁺)); the verdict notes that it is one.
fn final_estimates(
    estimates: &[ImpactEstimate],
    opts: &AnalyzeOptions,
) -> (Option<f64>, Option<f64>, Option<f64>) {
    let used = verdict::used(estimates);
    let pick = |f: &dyn Fn(&ImpactEstimate) -> Option<f64>| -> Vec<f64> {
        used.iter().copied().filter_map(f).collect()
    };
    let rs = pick(&|e| e.r_hat);
    let alphas = pick(&|e| e.alpha_hat_rad);
    (
        median(&rs),
        sd(&rs),
        opts.known_alpha_rad.or(median(&alphas)),
    )
}

/// The line (α, r) the track's arcs show at an impact, when they checked it and it is physical.
fn track_line(i: &AcceptedImpact) -> Option<(f64, f64)> {
    let (vm, vp) = (i.track_v_minus_mps?, i.track_v_plus_mps?);
    let (vm, vp) = (
        nalgebra::Vector2::new(vm[0], vm[1]),
        nalgebra::Vector2::new(vp[0], vp[1]),
    );
    let alpha = crate::observer::impact_map::line_angle(&vm, &vp)?;
    let r = i.track_r.filter(|r| *r > 0.0 && *r <= 1.5)?;
    Some((alpha, r))
}

/// One observer run over a finished track and its impacts.
#[derive(Clone, Copy)]
struct Run<'a> {
    points: &'a [Point],
    detections: &'a [(f64, usize, crate::track::Detection)],
    /// The frames' own times, one per detection.
    frame_times: &'a [f64],
    accepted: &'a [AcceptedImpact],
    search: &'a ImpactSearch,
    cfg: ObserverConfig,
    opts: &'a AnalyzeOptions,
    /// Half the exposure (s): a frame exposed across an impact shows both arcs at once and is no
    /// measurement of either.
    half_exposure_s: f64,
}

impl Run<'_> {
    /// The observer with acceleration `accel` and drag `drag_k`, initialised by the arc through
    /// the first frames: its time series and each impact's estimates.
    fn observe(
        &self,
        accel: [f64; 2],
        drag_k: f64,
    ) -> Result<(Vec<AnalysisRow>, Vec<ImpactEstimate>)> {
        let (points, accepted, search, opts) = (self.points, self.accepted, self.search, self.opts);
        let first_impact = accepted.first().map_or(f64::INFINITY, |i| i.time_s);
        let init: Vec<Point> = points
            .iter()
            .copied()
            .take_while(|p| p.t < first_impact - search.guard_s)
            .take(10)
            .collect();
        let init = if init.len() >= 3 {
            init
        } else {
            points[..3].to_vec()
        };
        let t0 = points[0].t;
        let arc0 = fit_arc_with_drag(&init, accel, drag_k, t0).ok_or_else(|| {
            Error::Analysis("the first frames of the track are degenerate".into())
        })?;
        let law = match opts.known_alpha_rad {
            None => Law::UnknownLines { slot_mass: vec![0] },
            Some(a) => Law::KnownConstraints {
                normals: vec![Constraint::line(a, 0.0, 1.0, 0, 1, "surface").normal],
                alpha_rad: vec![Some(wrap_half_turn(a))],
                // Remark 8: any initial r̂; the first impact's own estimate replaces it.
                r_initial: 0.8,
            },
        };
        let mut obs = Observer::new(
            ObserverModel::point_mass_with_drag(accel, drag_k),
            law,
            self.cfg,
            t0,
            &arc0.p,
            &arc0.v,
        )?;
        // The first jump with the track's own line (the arcs either side of the first impact
        // it checked) instead of a level floor with r = 1.
        if let Some((alpha, r)) = accepted.iter().find_map(track_line) {
            obs.guess_line(0, opts.known_alpha_rad.unwrap_or(alpha), r)?;
        }
        let mut records = Vec::new();
        let mut series = Vec::with_capacity(points.len());
        let mut next = accepted
            .iter()
            .position(|i| i.time_s > t0)
            .unwrap_or(accepted.len());
        for (i, (p, (_, frame_index, _))) in points.iter().zip(self.detections).enumerate() {
            let t_frame_s = self.frame_times.get(i).copied().unwrap_or(p.t);
            while next < accepted.len() && accepted[next].time_s < p.t {
                if let Some(rec) = obs.impact(accepted[next].time_s, 0)? {
                    records.push(rec);
                }
                next += 1;
            }
            let across_impact = accepted
                .iter()
                .any(|a| (a.time_s - p.t).abs() < self.half_exposure_s);
            if p.t > obs.time() && !across_impact {
                records.extend(obs.measure(p.t, &p.q)?);
            }
            let e = obs.estimate();
            series.push(AnalysisRow {
                t_s: p.t,
                t_frame_s,
                frame: *frame_index,
                q: p.q,
                q_hat: [e.q_hat[0], e.q_hat[1]],
                v_hat: [e.v_hat[0], e.v_hat[1]],
                alpha_hat_rad: e.slots[0].alpha_hat_rad,
                r_hat: e.slots[0].r_hat,
            });
        }
        let estimates = self.impact_estimates(&records, &series);
        Ok((series, estimates))
    }

    /// Per impact: its own r̂ and α̂ are the observer's live estimate at the end of the flight
    /// after it (ERRATA E4/E7: ν̂ ≈ v(t_i⁺) against w = v̂(t_i⁻)), which is what the next jump
    /// freezes. The flight ends at the next impact or where the track leaves its arc (a bounce
    /// too short to resolve), whichever comes first.
    fn impact_estimates(
        &self,
        records: &[crate::observer::JumpRecord],
        series: &[AnalysisRow],
    ) -> Vec<ImpactEstimate> {
        let eps = self.cfg.eps;
        let mut estimates: Vec<ImpactEstimate> = Vec::new();
        for (k, imp) in self.accepted.iter().enumerate() {
            let Some(rec) = records.iter().find(|r| r.t_s == imp.time_s) else {
                continue;
            };
            let t_next = self.accepted.get(k + 1).map_or(f64::INFINITY, |n| n.time_s);
            let end = self.search.flight_end(self.points, imp.time_s, t_next);
            let own = end.and_then(|te| series.iter().rev().find(|r| r.t_s <= te));
            let converged = end.is_some_and(|te| te - imp.time_s >= 4.0 * eps);
            estimates.push(ImpactEstimate {
                impact: imp.clone(),
                r_hat: own.and_then(|r| r.r_hat),
                alpha_hat_rad: if self.opts.known_alpha_rad.is_some() {
                    None
                } else {
                    own.and_then(|r| r.alpha_hat_rad)
                },
                estimated_at_s: own.map(|r| r.t_s),
                converged,
                v_minus_mps: [rec.v_minus[0], rec.v_minus[1]],
                v_plus_mps: [rec.v_plus[0], rec.v_plus[1]],
            });
        }
        estimates
    }
}

#[cfg(feature = "video")]
pub mod recording;

#[cfg(test)]
mod tests {
    use crate::track::Detection;

    /// A ball thrown up and falling under `g` (px/s², image coordinates) at 60 fps, 0.3 px of
    /// deterministic jitter.
    fn falling(g: (f64, f64)) -> Vec<(f64, usize, Detection)> {
        (0..60)
            .map(|k| {
                let t = k as f64 / 60.0;
                let jitter = 0.3 * ((k * 7919 % 13) as f64 / 6.0 - 1.0);
                let x = 300.0 + 40.0 * t + 0.5 * g.0 * t * t + jitter;
                let y = 200.0 - 30.0 * t + 0.5 * g.1 * t * t - jitter;
                (
                    t,
                    k,
                    Detection {
                        x_px: x,
                        y_px: y,
                        diameter_px: 20.0,
                        score: 1.0,
                        streak_px: 0.0,
                        edge_cut: false,
                    },
                )
            })
            .collect()
    }

    #[test]
    fn gravity_along_any_image_axis_is_turned_down() {
        let g = 4000.0;
        assert_eq!(super::gravity_turn(&falling((0.0, g)), 1.0 / 60.0), None);
        // A slight roll is no turn.
        assert_eq!(
            super::gravity_turn(&falling((0.3 * g, g)), 1.0 / 60.0),
            None
        );
        for (gravity, quarters) in [
            ((g, 0.0), 1),
            ((0.0, -g), 2),
            ((-g, 0.0), 3),
            ((-g, -0.2 * g), 3),
        ] {
            let turn = super::gravity_turn(&falling(gravity), 1.0 / 60.0).expect("a turn");
            assert_eq!(turn.quarters, quarters, "{gravity:?}");
            let (gx, gy) = turn.apply(gravity.0, gravity.1);
            // The warning names where the ball falls in the picture.
            let toward = match quarters {
                1 => "toward the image's right",
                2 => "toward the image's top",
                _ => "toward the image's left",
            };
            assert!(turn.warning().contains(toward), "{}", turn.warning());
            assert!(
                gy > 0.9 * g && gx.abs() < 0.3 * g,
                "{gravity:?} → ({gx}, {gy})"
            );
        }
        // No fall to tell (a ball at rest), too few points: no turn.
        assert_eq!(super::gravity_turn(&falling((0.0, 0.0)), 1.0 / 60.0), None);
        assert_eq!(
            super::gravity_turn(&falling((-g, 0.0))[..6], 1.0 / 60.0),
            None
        );
    }

    #[test]
    fn auto_eps_is_defined_at_any_frame_interval() {
        // The common case: a sixth of the flight, within [2 frames, 0.1 s].
        assert!((super::auto_eps(Some(0.3), 1.0 / 240.0) - 0.05).abs() < 1e-12);
        assert_eq!(super::auto_eps(Some(1.2), 1.0 / 240.0), 0.1);
        assert_eq!(super::auto_eps(Some(0.03), 1.0 / 60.0), 2.0 / 60.0);
        // Frames further apart than 50 ms (a doubled 30 fps clip read at 15 distinct frames a
        // second, a time-lapse) made the old clamp panic (min > max): ε is two frames.
        assert_eq!(super::auto_eps(Some(0.3), 1.0 / 7.5), 2.0 / 7.5);
        // Nonsense inputs give a finite ε instead of a panic.
        for dt in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            for f in [None, Some(f64::NAN), Some(-1.0), Some(0.3)] {
                assert!(super::auto_eps(f, dt).is_finite(), "{dt} {f:?}");
            }
        }
    }
}
