//! When each detection was exposed: the rolling shutter's readout τ of one recording — from the
//! file's tag, given, or estimated from the track — and the detections retimed with it
//! ([`crate::timing`] has the sensor model).
//!
//! The estimate is a profile least squares over τ, like the drag's over k: each clean flight is
//! fitted with its own start, velocity and acceleration (and the drag, shared), with every
//! detection at t_frame + f·τ (f its place in the readout). A skewed time axis bends a flight
//! in a way no parabola can follow: along the readout, the image of a free fall is
//! y(t′ − y τ/H), whose cubic part ½ g² s³ τ/H (s from the apex) is what tells τ. Its uncertainty
//! is var τ = 2σ²/(d²SS/dτ²). Across the readout only a time scale changes, which a parabola
//! absorbs: a drop filmed with the readout across it (a phone held upright) cannot tell τ, and
//! is barely skewed by it.

use crate::error::{Error, Result};
use crate::timing::{ReadoutAxis, Shutter};
use crate::track::arcs::{ImpactSearch, Point};

/// The readout is determined by the track when its sd is within 1.5 ms: at a phone's speeds and
/// frame sizes r̂ moves by 0.003–0.013 per ms of readout, (1 + r)·r·|v|/H.
pub const DETERMINED_SD_S: f64 = 1.5e-3;

/// What the flights' model misses moves τ̂ by this much on recordings without a rolling shutter
/// (a tracker's sub-pixel errors, the codec), added to the estimate's sd so that it is not
/// mistaken for a readout. Measured with the drag fitted jointly (as `--drag auto` does) on 35
/// global-shutter renders (the eleven of `fixtures/analyze` and 24 more, sharp and blurred, 30 to
/// 240 fps, landscape and upside down): τ̂ has an RMS of 1.56 ms where their noise alone, with
/// the estimate held at τ ≥ 0, gives 1.06, so the model misses about 1.1 ms; most of it is a
/// bias toward a readout down the frame (mean 0.97 ms), the largest 4.3 and 4.7 ms.
pub const SYSTEMATIC_SD_S: f64 = 1.0e-3;

/// What the streaks' model misses moves the exposure by this much: the streak a sharp ball shows
/// grows with its speed (the codec's motion blur), 1.1–1.2 ms of apparent exposure on the sharp
/// 120 and 240 fps renders, and a full 33.3 ms exposure at 30 fps reads 1.7 ms short (the
/// streak's faint ends). Added to the fit's sd.
pub const EXPOSURE_SYSTEMATIC_SD_S: f64 = 1.5e-3;

/// An estimate is told from none when it exceeds this many standard deviations.
pub const SIGNIFICANT_SD: f64 = 3.0;

/// `--readout`: auto (the file's tag, else the track's estimate where it determines one, else
/// none), none, or the full-frame readout in ms.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub enum ReadoutOption {
    #[default]
    Auto,
    None,
    /// The readout (s).
    Given(f64),
}

impl std::str::FromStr for ReadoutOption {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "auto" => Ok(ReadoutOption::Auto),
            "none" => Ok(ReadoutOption::None),
            other => other
                .parse::<f64>()
                .ok()
                .filter(|ms| ms.is_finite() && (0.0..100.0).contains(ms))
                .map(|ms| ReadoutOption::Given(ms * 1e-3))
                .ok_or_else(|| {
                    Error::invalid(
                        "readout",
                        other,
                        "auto, none, or the sensor's full-frame readout in ms (0 to 100; phones: 5–33)",
                    )
                }),
        }
    }
}

/// What the recording says of its frames' timing: the displayed frame, the readout's direction
/// in it (from the display matrix) and the readout its camera tags state.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraTiming {
    pub width_px: f64,
    pub height_px: f64,
    pub axis: ReadoutAxis,
    /// The tagged readout (s) and the tag's name (`apple`, `gpmf`, `camm`).
    pub tag: Option<(f64, String)>,
}

/// Where the readout the analysis used came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ReadoutSource {
    Tag,
    Estimated,
    Given,
    None,
}

/// The readout the track shows.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ReadoutEstimate {
    pub readout_s: f64,
    pub sd_s: f64,
    /// The drag k (1/m) the readout was fitted with: jointly with it, unless the drag is given.
    pub drag_k_per_m: f64,
    pub flights: usize,
    /// Whether the track determines τ: its sd within [`DETERMINED_SD_S`].
    pub determined: bool,
}

/// The timing the analysis used.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Timing {
    /// The readout the detections are timed with (s), its sd (None when given or tagged) and
    /// where it came from.
    pub readout_s: f64,
    pub readout_sd_s: Option<f64>,
    pub source: ReadoutSource,
    /// The readout's direction in the displayed frame; None when the frame is unknown (an
    /// imported track).
    pub axis: Option<ReadoutAxis>,
    /// What the track says, whatever was used (a cross-check of a tag or a given value).
    pub estimate: Option<ReadoutEstimate>,
    /// What the sound says, where the flights could not tell and it was used.
    pub sound: Option<SoundReadout>,
    /// What the sound's r of each bounce made of the flights' loose estimate, where it was used.
    pub acoustic: Option<super::acoustic_readout::AcousticReadout>,
    /// r̂ with the detections timed at their frames (τ = 0): the size of the correction.
    pub restitution_without_correction: Option<f64>,
    /// The exposure the blur streaks show (s), and its sd; None where they cannot tell.
    pub exposure: Option<Exposure>,
    /// Frames timed at their own time ([`odd_frames`]: exposed for another time than the others,
    /// or the last one taken at another), and how far each one's middle lies from where the
    /// others' would (frame, s).
    pub odd_frames: Vec<(usize, f64)>,
}

/// The exposure time the blur streaks show.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Exposure {
    pub exposure_s: f64,
    pub sd_s: f64,
    /// The detections it rests on.
    pub detections: usize,
    /// The fit's streak at rest, s₀² (px²), and the sd of one streak about the fit (px).
    #[serde(skip)]
    pub rest_streak_sq_px2: f64,
    #[serde(skip)]
    pub streak_sd_px: f64,
}

impl Timing {
    /// Frame times as they are (a global shutter, or nothing known).
    pub fn none(axis: Option<ReadoutAxis>) -> Timing {
        Timing {
            readout_s: 0.0,
            readout_sd_s: None,
            source: ReadoutSource::None,
            axis,
            estimate: None,
            sound: None,
            acoustic: None,
            restitution_without_correction: None,
            exposure: None,
            odd_frames: Vec::new(),
        }
    }
}

/// The readout to time the detections with, before the track is looked at: `--readout`, else the
/// file's tag. None: to be estimated from the track (`auto` without a tag).
pub fn fixed(opt: ReadoutOption, camera: Option<&CameraTiming>) -> Option<Timing> {
    let axis = camera.map(|c| c.axis);
    let with = |readout_s, source| Timing {
        readout_s,
        source,
        ..Timing::none(axis)
    };
    match (opt, camera) {
        (ReadoutOption::None, _) | (_, None) => Some(Timing::none(axis)),
        (ReadoutOption::Given(s), Some(_)) => Some(with(s, ReadoutSource::Given)),
        (ReadoutOption::Auto, Some(c)) => c.tag.as_ref().map(|(s, _)| with(*s, ReadoutSource::Tag)),
    }
}

/// The estimate used as the readout: when it is more than three standard deviations from none
/// (with a warning when its sd is over [`DETERMINED_SD_S`]: imprecise, it widens r̂'s interval).
/// An estimate within its noise of none keeps the frames' times: silently when the track
/// determines it (a global shutter, or a negligible readout), else with a warning that the track
/// cannot tell.
pub fn choose(
    estimate: Option<ReadoutEstimate>,
    axis: ReadoutAxis,
    warnings: &mut Vec<String>,
) -> Timing {
    let none = Timing {
        estimate,
        ..Timing::none(Some(axis))
    };
    let Some(e) = estimate else {
        return none;
    };
    if e.readout_s > SIGNIFICANT_SD * e.sd_s {
        if !e.determined {
            warnings.push(format!(
                "the flights show a rolling-shutter readout of {:.1} ± {:.1} ms, imprecisely (the air drag fitted from the same flights bends them much as a readout does): the detections are timed with it and r̂'s interval includes its uncertainty; --readout MS or --drag with the ball's known drag pins it down",
                e.readout_s * 1e3,
                e.sd_s * 1e3
            ));
        }
        return Timing {
            readout_s: e.readout_s,
            readout_sd_s: Some(e.sd_s),
            source: ReadoutSource::Estimated,
            ..none
        };
    }
    if !e.determined {
        let what = if e.sd_s.is_finite() {
            format!("τ̂ = {:.1} ± {:.1} ms", e.readout_s * 1e3, e.sd_s * 1e3)
        } else {
            "the flights do not constrain it".to_string()
        };
        warnings.push(format!(
            "the track cannot tell the camera's rolling-shutter readout ({what}{}): the detections are timed at their frames; give --readout MS if the camera's is known (phones: 5–33 ms)",
            if axis.along_x() {
                "; the readout runs across the fall (a phone held upright), so it delays the track against the sound rather than bending the flights"
            } else {
                ""
            }
        ));
    }
    none
}

/// Says so when `--readout none` (or a given or tagged value) leaves a rolling shutter the track
/// shows uncorrected.
pub fn cross_check(timing: &Timing, warnings: &mut Vec<String>) {
    let Some(e) = timing
        .estimate
        .filter(|e| e.readout_s > SIGNIFICANT_SD * e.sd_s)
    else {
        return;
    };
    let gap = e.readout_s - timing.readout_s;
    if timing.source != ReadoutSource::Estimated && gap.abs() > 3.0 * e.sd_s.max(2e-4) {
        warnings.push(format!(
            "the track shows a rolling-shutter readout of {:.1} ± {:.1} ms, but the detections are timed with {:.1} ms ({}): r̂ and α̂ are biased by the difference (--readout auto uses the track's)",
            e.readout_s * 1e3,
            e.sd_s * 1e3,
            timing.readout_s * 1e3,
            match timing.source {
                ReadoutSource::Tag => "the file's tag",
                ReadoutSource::Given => "--readout",
                _ => "--readout none",
            }
        ));
    }
}

/// Each detection's time with the readout: t_frame + f·τ, f from its displayed position.
pub fn retime(t: f64, x_px: f64, y_px: f64, timing: &Timing, camera: Option<&CameraTiming>) -> f64 {
    match camera {
        Some(c) => {
            let shutter = Shutter {
                readout_s: timing.readout_s,
                axis: c.axis,
                width: c.width_px,
                height: c.height_px,
            };
            t + shutter.delay_s(x_px, y_px)
        }
        None => t,
    }
}

/// The drag the readout's profile flies the flights with: the analysis's k (1/m) and how well
/// it is known. A drag bends a flight much as a readout does (in the opposite sense when the
/// readout runs down the frame, in the same sense when it runs up: a phone's clip stored upside
/// down), so k is fitted jointly with τ unless it is given: free when the analysis estimated it
/// from these same flights (`k_sd_per_m` infinite), held near a ball preset's typical k by a
/// Gaussian prior of the preset's sd, fixed when given or none (0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DragFit {
    pub k_per_m: f64,
    pub k_sd_per_m: f64,
}

/// The longest readout searched for or probed (s): the frame interval (a sensor reads a frame
/// within it), at most 40 ms.
pub fn max_readout_s(frame_dt: f64) -> f64 {
    frame_dt.min(0.04)
}

/// The readout the sound shows: a detection at readout fraction f is exposed f·τ after its
/// frame's time, so the track's impacts, timed at their frames, come early by the delay at the
/// ball's place, and each sound lags its impact on the track by
///
///   offset_i = sync + τ·f_i
///
/// (sync: the audio–video offset, the sound's travel and the phone's audio path). Where the
/// impacts happen at different places along the readout (a phone held upright films the
/// bounces across its readout) the line through (f_i, offset_i) gives τ, whatever the drag: the
/// flights' bend cannot tell a readout across the fall, but the sound can.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SoundReadout {
    pub readout_s: f64,
    pub sd_s: f64,
    pub sync_s: f64,
    pub impacts: usize,
}

/// Says that the readout came from the sound.
pub fn sound_readout_warning(s: &SoundReadout) -> String {
    format!(
        "the flights cannot tell the camera's rolling-shutter readout, but the sound can: each impact is heard later against the track the further along the readout the ball is, by τ̂ = {:.1} ± {:.1} ms across the frame ({} impacts; the audio–video offset beside it {:+.1} ms): the detections are timed with it",
        s.readout_s * 1e3,
        s.sd_s * 1e3,
        s.impacts,
        s.sync_s * 1e3
    )
}

/// The least scatter (s) of one impact's offset about the line: the precision of a sound's
/// onset and of the track's meeting time, which a line through four points can underrate.
const OFFSET_SCATTER_FLOOR_S: f64 = 2e-4;

/// The least squares line through `pairs` of (readout fraction f, sound − track offset s) of
/// the impacts the track checked; None with fewer than four, or with the impacts all at one
/// place along the readout.
pub fn readout_from_sound(pairs: &[(f64, f64)]) -> Option<SoundReadout> {
    let n = pairs.len();
    if n < 4 {
        return None;
    }
    let mean = |g: fn(&(f64, f64)) -> f64| pairs.iter().map(g).sum::<f64>() / n as f64;
    let (mf, mo) = (mean(|p| p.0), mean(|p| p.1));
    let sff: f64 = pairs.iter().map(|p| (p.0 - mf).powi(2)).sum();
    if sff.is_nan() || sff <= 1e-12 {
        return None;
    }
    let sfo: f64 = pairs.iter().map(|p| (p.0 - mf) * (p.1 - mo)).sum();
    let slope = sfo / sff;
    let sync = mo - slope * mf;
    let ss: f64 = pairs
        .iter()
        .map(|p| (p.1 - sync - slope * p.0).powi(2))
        .sum();
    let scatter2 = (ss / (n - 2) as f64).max(OFFSET_SCATTER_FLOOR_S.powi(2));
    Some(SoundReadout {
        readout_s: slope,
        sd_s: (scatter2 / sff).sqrt(),
        sync_s: sync,
        impacts: n,
    })
}

/// The largest k the joint fit searches (1/m): a terminal speed of 2 m/s, a balloon's.
const MAX_JOINT_K: f64 = crate::scale::GRAVITY_MPS2 / 4.0;

/// The readout the clean flights show: `points` at their frame times, `fractions` each point's
/// place in the readout (0–1), the flights between `impacts`; τ searched on [0, `max_s`].
///
/// With the drag known, a profile over τ: var τ = 2σ²/(d²SS/dτ²). Otherwise the least of
/// J(k, τ) = SS(k, τ) + σ²·((k − k₀)/sd₀)² (no prior term when k is free), and τ's marginal
/// variance, 2σ²·(H⁻¹)ττ of J's Hessian H: the uncertainty of k, and how much of the bend it
/// could take from τ, are in it.
pub fn estimate(
    points: &[Point],
    fractions: &[f64],
    impacts: &[f64],
    search: &ImpactSearch,
    drag: DragFit,
    max_s: f64,
) -> Option<ReadoutEstimate> {
    // The flights are chosen once, at the frame times, so that the profile is smooth in τ.
    let flights: Vec<Vec<(Point, f64)>> = super::drag::flights(points, impacts, search)
        .into_iter()
        .map(|f| {
            f.into_iter()
                .filter_map(|p| {
                    let i = points.partition_point(|q| q.t < p.t);
                    fractions.get(i).map(|&fr| (p, fr))
                })
                .collect()
        })
        .collect();
    if flights.is_empty() || max_s.is_nan() || max_s <= 0.0 {
        return None;
    }
    let shifted = |tau: f64| -> Vec<Vec<Point>> {
        flights
            .iter()
            .map(|f| {
                f.iter()
                    .map(|(p, fr)| Point {
                        t: p.t + fr * tau,
                        q: p.q,
                    })
                    .collect()
            })
            .collect()
    };
    let ss = |k: f64, tau: f64| -> f64 {
        super::drag::profile(&shifted(tau), k).unwrap_or(f64::INFINITY)
    };
    let k0 = drag.k_per_m;
    let tau0 = minimise_readout(&|t| ss(k0, t), max_s)?;
    let joint = drag.k_sd_per_m > 0.0;
    let n: usize = flights.iter().map(|f| 2 * f.len()).sum();
    let params = 6 * flights.len() + 1 + usize::from(joint);
    let sigma2 = ss(k0, tau0) / n.saturating_sub(params).max(1) as f64;
    let h_tau = 0.5e-3;
    let (k, tau, var_tau) = if joint {
        let prior_weight = if drag.k_sd_per_m.is_finite() {
            sigma2 / (drag.k_sd_per_m * drag.k_sd_per_m)
        } else {
            0.0
        };
        let j = |x: [f64; 2]| ss(x[0], x[1]) + prior_weight * (x[0] - k0).powi(2);
        let h = [(0.05 * k0).max(2e-3), h_tau];
        let (x, model) =
            super::minimise::newton_on_box(&j, [k0, tau0], [0.0, 0.0], [MAX_JOINT_K, max_s], h)?;
        let var = model
            .inverse_hessian()
            .map_or(f64::INFINITY, |inv| 2.0 * sigma2 * inv[1][1]);
        (x[0], x[1], var)
    } else {
        let ss_min = ss(k0, tau0);
        let curvature = if tau0 > h_tau {
            (ss(k0, tau0 + h_tau) - 2.0 * ss_min + ss(k0, tau0 - h_tau)) / (h_tau * h_tau)
        } else {
            (ss(k0, tau0 + 2.0 * h_tau) - 2.0 * ss(k0, tau0 + h_tau) + ss_min) / (h_tau * h_tau)
        };
        let var = if curvature > 0.0 {
            2.0 * sigma2 / curvature
        } else {
            f64::INFINITY
        };
        (k0, tau0, var)
    };
    // The residuals of neighbouring frames are not independent (a tracker's sub-pixel errors
    // and a codec's drift change slowly): the sd is that of the effective number of points.
    let inflation = correlation_inflation(&shifted(tau), k);
    let sd_noise = if var_tau.is_finite() && var_tau >= 0.0 {
        var_tau.sqrt() * inflation
    } else {
        f64::INFINITY
    };
    let sd = sd_noise.hypot(SYSTEMATIC_SD_S);
    Some(ReadoutEstimate {
        readout_s: tau,
        sd_s: sd,
        drag_k_per_m: k,
        flights: flights.len(),
        determined: sd <= DETERMINED_SD_S,
    })
}

/// The τ in [0, `max_s`] of least `profile`: the best of a scan, refined between its neighbours
/// (the edge, none, is its own candidate).
fn minimise_readout(profile: &dyn Fn(f64) -> f64, max_s: f64) -> Option<f64> {
    let n_scan = 12;
    let taus: Vec<f64> = (0..=n_scan)
        .map(|i| max_s * i as f64 / n_scan as f64)
        .collect();
    let ss: Vec<f64> = taus.iter().map(|&t| profile(t)).collect();
    let best = (0..taus.len()).min_by(|&a, &b| ss[a].total_cmp(&ss[b]))?;
    if !ss[best].is_finite() {
        return None;
    }
    let lo = taus[best.saturating_sub(1)];
    let hi = taus[(best + 1).min(taus.len() - 1)];
    let (tau, ss_tau) = super::minimise::brent(profile, lo, hi);
    // None (the scan's first) is its own candidate: Brent's method never evaluates an end.
    Some(if ss[0] <= ss_tau { 0.0 } else { tau })
}

/// √((1 + ρ)/(1 − ρ)), ρ the lag-one autocorrelation of the flights' residuals (pooled over
/// flights and axes, from 0 to 0.95): how much a least-squares sd from n correlated points
/// understates the one from n·(1 − ρ)/(1 + ρ) independent ones.
fn correlation_inflation(flights: &[Vec<Point>], k: f64) -> f64 {
    let (mut lag, mut zero) = (0.0, 0.0);
    for f in flights {
        let Some(res) = crate::track::arcs::free_flight_residuals(f, k) else {
            continue;
        };
        for axis in 0..2 {
            zero += res.iter().map(|r| r[axis] * r[axis]).sum::<f64>();
            lag += res.windows(2).map(|w| w[0][axis] * w[1][axis]).sum::<f64>();
        }
    }
    let rho = if zero > 0.0 {
        (lag / zero).clamp(0.0, 0.95)
    } else {
        0.0
    };
    ((1.0 + rho) / (1.0 - rho)).sqrt()
}

/// The exposure T the blur streaks show: a ball moving at |v| during the exposure leaves a
/// streak of length |v|·T, so over the detections streak² = (|v|·T)² + s₀², s₀² the streak the
/// measurement shows at rest (noise, a codec's blur, the ball's shading), fitted by weighted
/// least squares with outlier rejection (4 MADs, repeated). `samples` are (|v| in px/s, streak
/// in px). None from under ten samples, or where T is not three sd (with
/// [`EXPOSURE_SYSTEMATIC_SD_S`]) from zero.
pub fn exposure(samples: &[(f64, f64)]) -> Option<Exposure> {
    // Weighted least squares of s² on v²: a streak's error is about the same in px whatever its
    // length, so s² has an sd of about 2·s·σ: weights 1/s² (s at least 1 px), residuals read in
    // px as (s² − fit)/(2s).
    let fit = |pts: &[(f64, f64)]| -> Option<(f64, f64, f64, Vec<f64>)> {
        let w: Vec<f64> = pts.iter().map(|&(_, s)| 1.0 / s.max(1.0).powi(2)).collect();
        let sw: f64 = w.iter().sum();
        let (xs, ys): (Vec<f64>, Vec<f64>) = pts.iter().map(|&(v, s)| (v * v, s * s)).unzip();
        let mx = xs.iter().zip(&w).map(|(x, w)| x * w).sum::<f64>() / sw;
        let my = ys.iter().zip(&w).map(|(y, w)| y * w).sum::<f64>() / sw;
        let sxx: f64 = xs.iter().zip(&w).map(|(x, w)| w * (x - mx).powi(2)).sum();
        if sxx <= 0.0 {
            return None;
        }
        let sxy: f64 = xs
            .iter()
            .zip(&ys)
            .zip(&w)
            .map(|((x, y), w)| w * (x - mx) * (y - my))
            .sum();
        let b = sxy / sxx;
        let a = my - b * mx;
        let res: Vec<f64> = pts
            .iter()
            .map(|&(v, s)| (s * s - a - b * v * v) / (2.0 * s.max(1.0)))
            .collect();
        let n = pts.len() as f64;
        // σ² in px² per unit weight of s²: the weighted residual variance times 4.
        let s2 = 4.0 * res.iter().map(|r| r * r).sum::<f64>() / (n - 2.0).max(1.0);
        Some((a, b, (s2 / sxx).sqrt(), res))
    };
    let usable: Vec<(f64, f64)> = samples
        .iter()
        .copied()
        .filter(|(v, s)| v.is_finite() && s.is_finite() && *v > 0.0 && *s >= 0.0)
        .collect();
    if usable.len() < 10 {
        return None;
    }
    // Outliers (a frame whose streak is another object's, or cut by the frame's edge) out, until
    // none is left beyond 4 MADs of the fit.
    let mut kept = usable;
    for _ in 0..5 {
        let (_, _, _, res) = fit(&kept)?;
        let mut abs: Vec<f64> = res.iter().map(|r| r.abs()).collect();
        abs.sort_by(f64::total_cmp);
        let mad = abs[abs.len() / 2].max(1e-9);
        let next: Vec<(f64, f64)> = kept
            .iter()
            .zip(&res)
            .filter(|(_, r)| r.abs() <= 4.0 * 1.4826 * mad)
            .map(|(p, _)| *p)
            .collect();
        if next.len() == kept.len() {
            break;
        }
        kept = next;
        if kept.len() < 10 {
            return None;
        }
    }
    let (a, b, sd_b, res) = fit(&kept)?;
    if b <= 0.0 {
        return None;
    }
    let t = b.sqrt();
    let sd = (sd_b / (2.0 * t)).hypot(EXPOSURE_SYSTEMATIC_SD_S);
    let mut abs: Vec<f64> = res.iter().map(|r| r.abs()).collect();
    abs.sort_by(f64::total_cmp);
    (t > SIGNIFICANT_SD * sd).then_some(Exposure {
        exposure_s: t,
        sd_s: sd,
        detections: kept.len(),
        rest_streak_sq_px2: a,
        streak_sd_px: 1.4826 * abs[abs.len() / 2],
    })
}

/// A frame is an outlier of its flight from this many robust sds of the track's position along
/// the motion, its streak's exposure from the clip's by this many of its own sds, and a frame off
/// its arc only in time lies within this many robust sds of it across the motion.
const ODD_FRAME_OUTLIER_SD: f64 = 5.0;
const ODD_STREAK_SD: f64 = 3.0;
const ODD_ACROSS_SD: f64 = 3.0;

/// A frame whose detection is timed at its own time rather than its frame's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OddFrame {
    /// Its index in the track's detections.
    pub index: usize,
    /// How far its middle lies from where the others' would (s).
    pub shift_s: f64,
    /// Why.
    pub cause: OddCause,
}

/// Why a frame is timed at its own time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OddCause {
    /// Exposed for this long (s) where the others were exposed for the clip's: its streak says so
    /// and explains its place.
    Exposure { own_s: f64 },
    /// The recording's last frame, its place the ball's at another time: off its neighbours'
    /// arc along the motion by this much (px), within the track's scatter across it (px), its
    /// streak the others'. Its time is taken from the arc, so its place along the motion tells
    /// the flights nothing.
    Time { along_px: f64, across_px: f64 },
}

/// The frames timed at their own time rather than their frames', found among `detections`
/// (between `impacts`) with the clip's exposure `e` where the streaks show one; `last_frame` is
/// the recording's last frame. A frame is looked at when it lies off the parabola through its
/// six nearest neighbours along the motion by [`ODD_FRAME_OUTLIER_SD`] of the track's scatter;
/// the most outlying first, its neighbours looked at again with it retimed (an odd frame throws
/// its neighbours' arcs off too), or with it left out of their arcs where nothing explains it.
/// Two causes are told apart:
///
/// - *Its exposure* (auto exposure stepping). The exposures end together (a sensor's rows stop
///   collecting light when they are read), so a longer one's middle comes earlier by half the
///   difference. A single streak is a noisy measure of a frame's exposure (about 2 px), so its
///   streak's exposure √(s² − s₀²)/|v| must differ from the clip's by [`ODD_STREAK_SD`] of its
///   own sd, and the shift of its middle that exposure implies must explain the offset (within
///   two sds), by more than the clip's exposure's sd. It is timed by its streak.
/// - *Its time alone*, on the recording's last frame only (a phone's last frame, as on Di Vita's
///   clip in `fixtures/real`): the streak does not explain it, but across the motion it lies
///   within [`ODD_ACROSS_SD`] of the track's scatter there, so its place is the ball's on the
///   same arc at another time, under half a frame interval away. It is timed where the arc puts
///   it. Elsewhere an offset along the motion alone is more often the tracker's than the
///   clock's (a blur streak is cut along the motion): on 12 of the 56 fixture videos, one to six
///   frames that were exposed on time lie so, 0.4–4.3 px off, and timing them by their arcs
///   moved r̂ by up to 0.013. A detection off across the motion too (another object, a cut
///   blob) keeps its frame's time.
pub fn odd_frames(
    detections: &[(f64, usize, crate::track::Detection)],
    impacts: &[f64],
    e: Option<&Exposure>,
    frame_dt: f64,
    last_frame: Option<usize>,
) -> Vec<OddFrame> {
    let mut timed = detections.to_vec();
    let mut found: Vec<OddFrame> = Vec::new();
    // Outliers no timing explains: left out of their neighbours' arcs.
    let mut unexplained: Vec<usize> = Vec::new();
    for _ in 0..detections.len() {
        let offsets: Vec<(usize, ArcOffset)> = (0..timed.len())
            .filter(|j| !found.iter().any(|f| f.index == *j) && !unexplained.contains(j))
            .filter_map(|j| arc_offset(&timed, impacts, &unexplained, j).map(|o| (j, o)))
            .collect();
        if offsets.len() < 10 {
            break;
        }
        let robust_sd = |of: &dyn Fn(&ArcOffset) -> f64| {
            let mut abs: Vec<f64> = offsets.iter().map(|o| of(&o.1).abs()).collect();
            abs.sort_by(f64::total_cmp);
            (1.4826 * abs[abs.len() / 2]).max(0.05)
        };
        let sigma = robust_sd(&|o| o.along_px);
        let sigma_across = robust_sd(&|o| o.across_px);
        // The most outlying frame first.
        let Some(&(j, o)) = offsets
            .iter()
            .max_by(|a, b| a.1.along_px.abs().total_cmp(&b.1.along_px.abs()))
        else {
            break;
        };
        if o.along_px.abs() <= ODD_FRAME_OUTLIER_SD * sigma {
            break;
        }
        let det = &detections[j].2;
        let explained = e
            .and_then(|e| exposure_explains(det, &o, e, sigma, frame_dt))
            .or_else(|| {
                (Some(detections[j].1) == last_frame
                    && o.across_px.abs() <= ODD_ACROSS_SD * sigma_across
                    && o.level_s.abs() < 0.5 * frame_dt
                    && !det.edge_cut)
                    .then_some((
                        o.level_s,
                        OddCause::Time {
                            along_px: o.along_px,
                            across_px: o.across_px,
                        },
                    ))
            });
        match explained {
            Some((shift_s, cause)) => {
                timed[j].0 += shift_s;
                found.push(OddFrame {
                    index: j,
                    shift_s,
                    cause,
                });
            }
            None => unexplained.push(j),
        }
    }
    found.sort_by_key(|f| f.index);
    found
}

/// The shift of a frame's middle (s) its streak gives, with the cause, when its exposure differs
/// from the clip's `e` and explains its offset `o` along the motion (the track's scatter there
/// `sigma`, px): see [`odd_frames`].
fn exposure_explains(
    det: &crate::track::Detection,
    o: &ArcOffset,
    e: &Exposure,
    sigma: f64,
    frame_dt: f64,
) -> Option<(f64, OddCause)> {
    if det.streak_px <= 0.0 || det.edge_cut {
        return None;
    }
    let (s, speed) = (det.streak_px, o.speed_px_s);
    let own = (s * s - e.rest_streak_sq_px2).max(0.0).sqrt() / speed;
    let own_sd = e.streak_sd_px.max(0.3) / speed;
    let shift = 0.5 * (e.exposure_s - own);
    // The offset's sd: the track's scatter, the streak's, and the clip's exposure's.
    let sd = (0.5 * e.streak_sd_px.max(0.3))
        .hypot(sigma)
        .hypot(0.5 * speed * e.sd_s);
    // A shift within the clip's exposure's own uncertainty is not worth making.
    let holds = (own - e.exposure_s).abs() > ODD_STREAK_SD * own_sd
        && shift.abs() > e.sd_s
        && (o.along_px - speed * shift).abs() < 2.0 * sd
        && own <= frame_dt;
    holds.then_some((shift, OddCause::Exposure { own_s: own }))
}

/// A detection's place against the parabola through its neighbours.
#[derive(Debug, Clone, Copy)]
struct ArcOffset {
    /// Along the motion at the frame's time (px), and the speed there (px/s).
    along_px: f64,
    speed_px_s: f64,
    /// The time on the arc level with the detection along the motion (s from the frame's time),
    /// and how far across the motion the detection lies from the arc there (px).
    level_s: f64,
    across_px: f64,
}

/// Detection `j`'s offset from the parabola through the six detections nearest it in its flight
/// (three either side, or all on one side at the clip's ends: a last frame is a common odd one),
/// none of them in `excluded`; None without six in consecutive frames and no impact between.
fn arc_offset(
    detections: &[(f64, usize, crate::track::Detection)],
    impacts: &[f64],
    excluded: &[usize],
    j: usize,
) -> Option<ArcOffset> {
    let (tj, fj, d) = &detections[j];
    // A frame exposed across an impact shows both arcs at once.
    let frame_dt = detections
        .get(j + 1)
        .or(detections.get(j.wrapping_sub(1)))
        .map_or(0.0, |n| (n.0 - tj).abs() / n.1.abs_diff(*fj).max(1) as f64);
    let across_impact = |t_frame: f64| {
        impacts
            .iter()
            .any(|&t| (t - t_frame).abs() < 0.75 * frame_dt)
    };
    if across_impact(*tj) {
        return None;
    }
    let same_flight = |k: usize| {
        let (tk, fk, _) = &detections[k];
        let (lo, hi) = if tk < tj { (*tk, *tj) } else { (*tj, *tk) };
        fk.abs_diff(*fj) == k.abs_diff(j)
            && !impacts.iter().any(|&t| t > lo && t < hi)
            && !across_impact(*tk)
    };
    let mut near: Vec<usize> = (j.saturating_sub(7)..(j + 8).min(detections.len()))
        .filter(|&k| k != j && !excluded.contains(&k) && same_flight(k))
        .collect();
    near.sort_by_key(|&k| (k.abs_diff(j), k));
    near.truncate(6);
    if near.len() < 6 {
        return None;
    }
    let others: Vec<(f64, f64, f64)> = near
        .iter()
        .map(|&k| {
            let (t, _, o) = &detections[k];
            (t - tj, o.x_px, o.y_px)
        })
        .collect();
    let cx = quadratic(others.iter().map(|p| (p.0, p.1)))?;
    let cy = quadratic(others.iter().map(|p| (p.0, p.2)))?;
    // The detection against the arc at time s: (along, across, speed).
    let against = |s: f64| {
        let (x, y) = (
            cx[0] + s * (cx[1] + s * cx[2]),
            cy[0] + s * (cy[1] + s * cy[2]),
        );
        let (vx, vy) = (cx[1] + 2.0 * s * cx[2], cy[1] + 2.0 * s * cy[2]);
        let speed = vx.hypot(vy);
        let (dx, dy) = (d.x_px - x, d.y_px - y);
        (
            (dx * vx + dy * vy) / speed,
            (dx * vy - dy * vx) / speed,
            speed,
        )
    };
    let (along_px, _, speed_px_s) = against(0.0);
    if !speed_px_s.is_finite() || speed_px_s <= 0.0 {
        return None;
    }
    // Newton's steps along the arc to where the detection is level with it.
    let mut level_s = 0.0;
    for _ in 0..8 {
        let (along, _, speed) = against(level_s);
        if !speed.is_finite() || speed <= 0.0 {
            return None;
        }
        level_s += along / speed;
    }
    let (_, across_px, _) = against(level_s);
    Some(ArcOffset {
        along_px,
        speed_px_s,
        level_s,
        across_px,
    })
}

/// The least-squares parabola through (t, y) points: its coefficients c₀ + c₁t + c₂t².
fn quadratic(points: impl Iterator<Item = (f64, f64)>) -> Option<[f64; 3]> {
    let mut m = nalgebra::Matrix3::<f64>::zeros();
    let mut r = nalgebra::Vector3::<f64>::zeros();
    for (t, y) in points {
        let b = nalgebra::Vector3::new(1.0, t, t * t);
        m += b * b.transpose();
        r += b * y;
    }
    let c = m.lu().solve(&r)?;
    Some([c[0], c[1], c[2]])
}

/// (speed in px/s, streak in px) of each detection whose neighbours are the frames just before
/// and after it with no impact between them: the speed is their chord's.
pub fn streak_samples(
    detections: &[(f64, usize, crate::track::Detection)],
    impacts: &[f64],
) -> Vec<(f64, f64)> {
    indexed_streaks(detections, impacts)
        .into_iter()
        .map(|(_, v, s)| (v, s))
        .collect()
}

/// [`streak_samples`] with the index of each middle detection.
fn indexed_streaks(
    detections: &[(f64, usize, crate::track::Detection)],
    impacts: &[f64],
) -> Vec<(usize, f64, f64)> {
    detections
        .windows(3)
        .enumerate()
        .filter(|(_, w)| w[0].1 + 1 == w[1].1 && w[1].1 + 1 == w[2].1)
        .filter(|(_, w)| !impacts.iter().any(|&t| t > w[0].0 && t < w[2].0))
        .filter(|(_, w)| w[1].2.streak_px > 0.0 && !w[1].2.edge_cut)
        .filter_map(|(k, w)| {
            let (a, b) = (&w[0].2, &w[2].2);
            let v = (b.x_px - a.x_px).hypot(b.y_px - a.y_px) / (w[2].0 - w[0].0);
            (v > 0.0).then_some((k + 1, v, w[1].2.streak_px))
        })
        .collect()
}

/// The drag the readout is fitted with: the analysis's k, free when the analysis estimated it,
/// a preset's with its typical spread, fixed when given or none.
pub fn drag_fit(drag: &super::DragModel) -> DragFit {
    use super::DragSource;
    DragFit {
        k_per_m: drag.k_per_m,
        k_sd_per_m: match drag.source {
            DragSource::Estimated => f64::INFINITY,
            DragSource::Ball => drag.k_sd_per_m(),
            DragSource::Given | DragSource::None => 0.0,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sounds_lag_across_the_readout_gives_its_time() {
        // Four impacts across the frame, τ = 25 ms, 1.5 ms of sync, 0.1 ms of scatter.
        let wobble = [1e-4, -1e-4, -1e-4, 1e-4];
        let pairs: Vec<(f64, f64)> = [0.45, 0.54, 0.64, 0.77]
            .iter()
            .zip(wobble)
            .map(|(&f, e)| (f, 0.0015 + 0.025 * f + e))
            .collect();
        let r = readout_from_sound(&pairs).unwrap();
        assert!((r.readout_s - 0.025).abs() < 1e-3, "{r:?}");
        assert!((r.sync_s - 0.0015).abs() < 1e-3, "{r:?}");
        // The scatter is under the floor: the sd is the floor's, 0.2 ms over the spread of f.
        let sff: f64 = [0.45f64, 0.54, 0.64, 0.77]
            .iter()
            .map(|f| (f - 0.6).powi(2))
            .sum();
        assert!((r.sd_s - 2e-4 / sff.sqrt()).abs() < 1e-9, "{r:?}");
        // Impacts at one place along the readout, or too few, cannot tell it.
        assert!(readout_from_sound(&[(0.6, 0.01); 5]).is_none());
        assert!(readout_from_sound(&pairs[..3]).is_none());
    }

    #[test]
    fn the_exposure_is_the_streaks_growth_with_speed() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        // T = 8 ms, a streak of 0.6 px at rest, ±0.2 px of noise, and two outliers.
        let mut samples: Vec<(f64, f64)> = (0..60)
            .map(|k| {
                let v = 100.0 + 40.0 * k as f64;
                let s = ((v * 0.008f64).powi(2) + 0.36).sqrt() + rng.gen_range(-0.2..0.2);
                (v, s)
            })
            .collect();
        samples[10].1 = 40.0;
        samples[30].1 = 0.0;
        let e = exposure(&samples).unwrap();
        assert!(
            (e.exposure_s - 0.008).abs() < 3.0 * e.sd_s.max(1e-5),
            "{e:?}"
        );
        assert!((e.exposure_s - 0.008).abs() < 2e-4, "{e:?}");
        assert_eq!(e.detections, 58);
        // A sharp camera (no streak growth) and too few samples tell nothing.
        let sharp: Vec<(f64, f64)> = (0..40)
            .map(|k| (100.0 + 50.0 * k as f64, 0.5 + 0.1 * ((k % 3) as f64)))
            .collect();
        assert!(exposure(&sharp).is_none());
        assert!(exposure(&samples[..8]).is_none());
    }

    #[test]
    fn readout_options_parse_in_ms() {
        assert_eq!(
            "auto".parse::<ReadoutOption>().unwrap(),
            ReadoutOption::Auto
        );
        assert_eq!(
            "none".parse::<ReadoutOption>().unwrap(),
            ReadoutOption::None
        );
        assert_eq!(
            "16".parse::<ReadoutOption>().unwrap(),
            ReadoutOption::Given(0.016)
        );
        for bad in ["-1", "100", "fast", "NaN"] {
            assert!(bad.parse::<ReadoutOption>().is_err(), "{bad}");
        }
    }

    #[test]
    fn a_tag_is_used_unless_told_otherwise_and_nothing_without_a_frame() {
        let camera = CameraTiming {
            width_px: 1920.0,
            height_px: 1080.0,
            axis: ReadoutAxis::Down,
            tag: Some((0.0143, "apple".into())),
        };
        let t = fixed(ReadoutOption::Auto, Some(&camera)).unwrap();
        assert_eq!((t.readout_s, t.source), (0.0143, ReadoutSource::Tag));
        let t = fixed(ReadoutOption::Given(0.01), Some(&camera)).unwrap();
        assert_eq!((t.readout_s, t.source), (0.01, ReadoutSource::Given));
        let t = fixed(ReadoutOption::None, Some(&camera)).unwrap();
        assert_eq!((t.readout_s, t.source), (0.0, ReadoutSource::None));
        let untagged = CameraTiming {
            tag: None,
            ..camera.clone()
        };
        assert!(fixed(ReadoutOption::Auto, Some(&untagged)).is_none());
        // An imported track has no frame: nothing to retime.
        let t = fixed(ReadoutOption::Given(0.01), None).unwrap();
        assert_eq!(t.source, ReadoutSource::None);
        assert_eq!(retime(1.0, 5.0, 540.0, &t, None), 1.0);
        let given = fixed(ReadoutOption::Given(0.01), Some(&camera)).unwrap();
        assert!((retime(1.0, 5.0, 540.0, &given, Some(&camera)) - 1.005).abs() < 1e-12);
    }

    /// A drop filmed through a rolling shutter, as the tracker sees it: each detection at the
    /// fixed point y = y(t + (y/H)·τ), in metres at 500 px/m (y up in the world).
    fn skewed_drop(tau: f64, axis: ReadoutAxis, noise_px: f64) -> (Vec<Point>, Vec<f64>, Vec<f64>) {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let (px_per_m, w, h, fps, g): (f64, f64, f64, f64, f64) =
            (500.0, 1920.0, 1080.0, 60.0, 9.81);
        let floor_px = 1000.0;
        // Bounces of r = 0.8 from 0.6 m: impacts at the closed-form times.
        let r: f64 = 0.8;
        let mut impacts = vec![(2.0 * 0.6 / g).sqrt()];
        let mut u = (2.0 * g * 0.6).sqrt() * r;
        for _ in 0..5 {
            let last = *impacts.last().unwrap();
            impacts.push(last + 2.0 * u / g);
            u *= r;
        }
        let height = |t: f64| -> f64 {
            if t < impacts[0] {
                return 0.6 - 0.5 * g * t * t;
            }
            let mut u = (2.0 * g * 0.6).sqrt() * r;
            for k in 0..impacts.len() - 1 {
                if t < impacts[k + 1] {
                    let s = t - impacts[k];
                    return u * s - 0.5 * g * s * s;
                }
                u *= r;
            }
            0.0
        };
        let image = |t: f64| (400.0 + 100.0 * t, floor_px - height(t) * px_per_m);
        let shutter = Shutter {
            readout_s: tau,
            axis,
            width: w,
            height: h,
        };
        let (mut points, mut fractions) = (Vec::new(), Vec::new());
        for k in 0..(3.0 * fps) as usize {
            let t = k as f64 / fps;
            let mut p = image(t);
            for _ in 0..30 {
                p = image(t + shutter.delay_s(p.0, p.1));
            }
            let (x, y) = (
                p.0 + noise_px * rng.gen_range(-1.0..1.0),
                p.1 + noise_px * rng.gen_range(-1.0..1.0),
            );
            points.push(Point {
                t,
                q: [(x - 400.0) / px_per_m, (floor_px - y) / px_per_m],
            });
            fractions.push(axis.fraction(x, y, w, h));
        }
        (points, fractions, impacts)
    }

    /// The impact search of [`skewed_drop`]'s track (0.05 px of noise at 500 px/m, 60 fps).
    fn drop_search() -> ImpactSearch {
        let mut search = ImpactSearch::new([0.0, -9.81], 1.0 / 60.0, 0.05 / 500.0);
        search.sigma = 0.05 / 500.0;
        search
    }

    /// No drag, known.
    const NO_DRAG: DragFit = DragFit {
        k_per_m: 0.0,
        k_sd_per_m: 0.0,
    };

    #[test]
    fn the_profile_recovers_the_readout_of_a_skewed_drop() {
        for tau in [0.0, 0.008, 0.016] {
            let (points, fractions, impacts) = skewed_drop(tau, ReadoutAxis::Down, 0.05);
            let search = drop_search();
            let e = estimate(&points, &fractions, &impacts, &search, NO_DRAG, 1.0 / 60.0).unwrap();
            assert!(
                (e.readout_s - tau).abs() < 1e-3 && e.determined,
                "τ {tau}: {e:?}"
            );
            // An uncertain drag (k = 0 ± 0.02 /m) makes the readout less certain, not different.
            let uncertain = DragFit {
                k_per_m: 0.0,
                k_sd_per_m: 0.02,
            };
            let e2 = estimate(
                &points,
                &fractions,
                &impacts,
                &search,
                uncertain,
                1.0 / 60.0,
            )
            .unwrap();
            assert!(
                e2.sd_s >= e.sd_s && (e2.readout_s - tau).abs() < 1e-3,
                "τ {tau}: {e2:?} vs {e:?}"
            );
            assert!(e2.drag_k_per_m < 0.005, "τ {tau}: {e2:?}");
            if tau > 0.0 {
                assert!(e2.sd_s > e.sd_s, "τ {tau}: {e2:?} vs {e:?}");
            }
        }
    }

    #[test]
    fn a_readout_up_the_frame_is_told_from_the_drag_it_resembles() {
        // Stored upside down, the readout runs up the displayed frame: it slows the falls and
        // speeds the rises as a drag does. The drag estimated at the frame times takes the bend
        // for air; fitted jointly, the readout is found and the drag goes.
        let tau = 0.012;
        let (points, fractions, impacts) = skewed_drop(tau, ReadoutAxis::Up, 0.05);
        let search = drop_search();
        let clean = crate::pipeline::drag::estimate(&points, &impacts, &search).unwrap();
        assert!(
            clean.k_per_m > 0.01,
            "the frame-time drag absorbs the readout: {clean:?}"
        );
        let free = DragFit {
            k_per_m: clean.k_per_m,
            k_sd_per_m: f64::INFINITY,
        };
        let e = estimate(&points, &fractions, &impacts, &search, free, 1.0 / 60.0).unwrap();
        assert!(
            (e.readout_s - tau).abs() < 1e-3 && (e.readout_s - tau).abs() < 2.0 * e.sd_s,
            "{e:?}"
        );
        assert!(e.drag_k_per_m < 0.1 * clean.k_per_m, "{e:?}");
        // Held at that drag, the readout is missed.
        let held = DragFit {
            k_per_m: clean.k_per_m,
            k_sd_per_m: 0.0,
        };
        let e_held = estimate(&points, &fractions, &impacts, &search, held, 1.0 / 60.0).unwrap();
        assert!((e_held.readout_s - tau).abs() > 3e-3, "{e_held:?}");
    }

    #[test]
    fn a_readout_across_the_motion_is_not_determined() {
        let (points, fractions, impacts) = skewed_drop(0.016, ReadoutAxis::Left, 0.05);
        let e = estimate(
            &points,
            &fractions,
            &impacts,
            &drop_search(),
            NO_DRAG,
            1.0 / 60.0,
        )
        .unwrap();
        let mut w = Vec::new();
        let t = choose(Some(e), ReadoutAxis::Left, &mut w);
        assert!(!e.determined, "{e:?}");
        assert_eq!(t.source, ReadoutSource::None);
        assert!(
            w[0].contains("cannot tell") && w[0].contains("across the fall"),
            "{w:?}"
        );
    }

    /// Detections of a ball thrown at 60 fps (px, y down), each with the streak an exposure of
    /// `exposure` s leaves, and frame `odd` exposed `odd_exposure` s instead: its streak that
    /// long and its centre where the ball was at its own middle (the exposures ending together).
    fn thrown(
        exposure: f64,
        odd: usize,
        odd_exposure: f64,
    ) -> Vec<(f64, usize, crate::track::Detection)> {
        thrown_late(exposure, odd, odd_exposure, 0.0)
    }

    /// [`thrown`] with frame `odd` also taken `late` s after its frame's time.
    fn thrown_late(
        exposure: f64,
        odd: usize,
        odd_exposure: f64,
        late: f64,
    ) -> Vec<(f64, usize, crate::track::Detection)> {
        let at = |t: f64| (100.0 + 400.0 * t, 600.0 - 900.0 * t + 0.5 * 9000.0 * t * t);
        (0..40)
            .map(|k| {
                let t = k as f64 / 60.0;
                let (e, late) = if k == odd {
                    (odd_exposure, late)
                } else {
                    (exposure, 0.0)
                };
                let middle = t + 0.5 * (exposure - e) + late;
                let (x, y) = at(middle);
                let (vx, vy) = (400.0, -900.0 + 9000.0 * middle);
                let jitter = 0.05 * ((k * 7919 % 13) as f64 / 6.0 - 1.0);
                (
                    t,
                    k,
                    crate::track::Detection {
                        x_px: x + jitter,
                        y_px: y - jitter,
                        diameter_px: 30.0,
                        score: 1.0,
                        streak_px: (vx * e).hypot(vy * e).hypot(2.0) + jitter,
                        edge_cut: false,
                    },
                )
            })
            .collect()
    }

    fn clip_exposure(dets: &[(f64, usize, crate::track::Detection)]) -> Exposure {
        exposure(&streak_samples(dets, &[])).expect("an exposure")
    }

    #[test]
    fn a_frame_exposed_for_its_own_time_is_found_and_timed_at_its_middle() {
        for (odd, e_odd) in [(20, 0.004), (12, 0.016), (39, 0.003)] {
            let dets = thrown(0.012, odd, e_odd);
            let e = clip_exposure(&dets);
            let found = odd_frames(&dets, &[], Some(&e), 1.0 / 60.0, Some(39));
            assert_eq!(found.len(), 1, "frame {odd}: {found:?}");
            let f = found[0];
            assert_eq!(f.index, odd);
            assert!(matches!(f.cause, OddCause::Exposure { .. }), "{f:?}");
            let truth = 0.5 * (0.012 - e_odd);
            assert!(
                (f.shift_s - truth).abs() < 0.7e-3,
                "frame {odd}: {} for {truth}",
                f.shift_s
            );
        }
        // Every frame alike: none is odd.
        let dets = thrown(0.012, 99, 0.0);
        assert!(odd_frames(
            &dets,
            &[],
            Some(&clip_exposure(&dets)),
            1.0 / 60.0,
            Some(39)
        )
        .is_empty());
    }

    #[test]
    fn a_last_frame_off_its_arc_along_the_motion_alone_is_timed_where_the_arc_puts_it() {
        // The last frame taken 5 ms late, or 3 ms early, with the others' exposure: its streak
        // says nothing, its place is the ball's on the arc at another time.
        for late in [0.005, -0.003] {
            let dets = thrown_late(0.012, 39, 0.012, late);
            let e = clip_exposure(&dets);
            for exposure in [Some(&e), None] {
                let found = odd_frames(&dets, &[], exposure, 1.0 / 60.0, Some(39));
                assert_eq!(found.len(), 1, "{late}: {found:?}");
                let f = found[0];
                assert_eq!(f.index, 39);
                assert!(matches!(f.cause, OddCause::Time { .. }), "{f:?}");
                assert!(
                    (f.shift_s - late).abs() < 0.1e-3,
                    "{} for {late}",
                    f.shift_s
                );
            }
            // Not the recording's last frame (the ball left the view before it ended): kept.
            let found = odd_frames(&dets, &[], Some(&e), 1.0 / 60.0, Some(45));
            assert!(found.is_empty(), "{found:?}");
        }
        // A frame within the clip so: kept at its frame's time (more often the tracker's than
        // the clock's), and left out of its neighbours' arcs, which keep theirs.
        let dets = thrown_late(0.012, 20, 0.012, 0.005);
        let found = odd_frames(
            &dets,
            &[],
            Some(&clip_exposure(&dets)),
            1.0 / 60.0,
            Some(39),
        );
        assert!(found.is_empty(), "{found:?}");
    }

    #[test]
    fn an_outlier_off_its_arc_across_the_motion_keeps_its_frame_time() {
        // Frame 20 off its arc by 5 px along the motion and 2 px across it (the track's scatter
        // there 0.05 px): not the ball's place at any time, whatever its streak.
        let mut dets = thrown(0.012, 99, 0.0);
        let (vx, vy) = (400.0, -900.0 + 9000.0 * 20.0 / 60.0);
        let v = f64::hypot(vx, vy);
        dets[20].2.x_px += (5.0 * vx + 2.0 * vy) / v;
        dets[20].2.y_px += (5.0 * vy - 2.0 * vx) / v;
        let e = clip_exposure(&dets);
        assert!(odd_frames(&dets, &[], Some(&e), 1.0 / 60.0, Some(39)).is_empty());
        // Nor is a frame more than half a frame interval off in time retimed.
        let dets = thrown_late(0.012, 20, 0.012, 0.009);
        let found = odd_frames(&dets, &[], Some(&e), 1.0 / 60.0, Some(39));
        assert!(found.is_empty(), "{found:?}");
        // Nor is a frame next to an impact looked at.
        let dets = thrown(0.012, 20, 0.004);
        let e = clip_exposure(&dets);
        let near = odd_frames(&dets, &[20.2 / 60.0], Some(&e), 1.0 / 60.0, Some(39));
        assert!(near.is_empty(), "{near:?}");
        let dets = thrown_late(0.012, 20, 0.012, 0.005);
        let near = odd_frames(&dets, &[20.2 / 60.0], Some(&e), 1.0 / 60.0, Some(39));
        assert!(near.is_empty(), "{near:?}");
    }
}
