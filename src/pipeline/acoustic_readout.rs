//! The readout the sound's restitution picks where the flights leave it loose (issue 13), and
//! the sound's r as a check on r̂ whatever the readout ([`sound_disagreement`]).
//!
//! A drag bends a flight much as a readout does, so with the drag fitted from the same flights
//! τ̂ is known to a few ms only ([`super::timing::estimate`]), and along that valley r̂ moves:
//! mostly with the drag the observer then models, since the audio–video offset takes up most of
//! a readout's delay at the impacts. The sound never saw the shutter. The flight times between
//! impacts give each bounce's r on their own: on a plane at any angle α a drag-free flight lasts
//! T = 2 v_n / (g cos α), so r_j = T_j / T_{j−1}; with drag, the launch speed of flight j over
//! the landing speed of flight j − 1 ([`acoustic_restitution_with_drag`]). Where the analysis is
//! right, each impact's r̂ from the track agrees with its sound's, so each readout the flights
//! allow is also weighed by that agreement:
//!
//!   C(τ) = ((τ − τ̂_f) / σ_f)² + (Δ(τ) / σ_Δ)²
//!
//! with Δ(τ) the mean of r̂ − r_sound over the impacts both measure, the detections timed at τ and
//! the drag fitted again there (analyses at a few τ, Δ linear between them), and σ_Δ its sd.
//!
//! [`acoustic_restitution_with_drag`]: crate::audio::restitution::acoustic_restitution_with_drag

use super::{verdict, Analysis, Source};

/// How well the track's r̂ agrees with the sound's, impact by impact.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Agreement {
    /// The mean of r̂ − r_sound over the impacts, and its sd.
    pub difference: f64,
    pub sd: f64,
    pub impacts: usize,
}

/// The least sd of an agreement: what the sound and the track model differently (the sound's
/// drag as a vertical flight's, its onsets' precision, an r that changes with the impact's speed
/// read over slightly different stretches of the bounce), which a mean over a few impacts can
/// underrate.
const AGREEMENT_SD_FLOOR: f64 = 1e-3;

/// r̂ − r_sound over the impacts the final estimate uses that the sound times with a flight
/// before and after them (the first impact's flight before is the drop, and the last estimated
/// may have none after); None with fewer than two, or without the sound's r.
pub fn agreement(a: &Analysis) -> Option<Agreement> {
    let differences: Vec<f64> = matched_r(a).iter().map(|(r, s)| r - s).collect();
    agreement_of(&differences)
}

/// (r̂, r_sound) of each impact the final estimate uses that the sound times with a flight
/// before and after it: the sound's r is that of the pair of flights that meet at it, found by
/// their durations (the sound's r may time more impacts than the observer estimates), with the
/// drag when the analysis has drag.
fn matched_r(a: &Analysis) -> Vec<(f64, f64)> {
    let Some(sound) = a.acoustic_as_modelled() else {
        return Vec::new();
    };
    let heard: Vec<f64> = a
        .impacts
        .iter()
        .filter(|e| e.impact.source == Source::Audio)
        .filter_map(|e| e.impact.audio_time_s)
        .collect();
    verdict::used(&a.impacts)
        .iter()
        .filter_map(|e| {
            let t = e.impact.audio_time_s?;
            let j = heard.iter().position(|&h| h == t)?;
            let (before, after) = (t - heard.get(j.checked_sub(1)?)?, heard.get(j + 1)? - t);
            let same = |x: f64, y: f64| (x - y).abs() < 1e-9;
            let m = sound
                .flight_times_s
                .windows(2)
                .position(|w| same(w[0], before) && same(w[1], after))?;
            Some((e.r_hat?, *sound.per_bounce.get(m)?))
        })
        .filter(|(r, s)| r.is_finite() && s.is_finite())
        .collect()
}

/// Why r̂ is in doubt, when the sound's r of the impacts it rests on lies outside r̂'s interval
/// by more than either's uncertainty allows: beyond three sds of r̂ on that side (the 95 %
/// interval's half-width there, scaled from 1.96 sds to 3) and three of the sound's own (the
/// spread of its per-bounce r over √n, at least [`AGREEMENT_SD_FLOOR`]). The sound never saw
/// the shutter, the scheme or the picture, so two measures of one r that far apart mean the
/// track's is wrong (`--scheme euler` at 60 fps reads r̂ 0.12 low), or the sound's impacts are
/// not the ball's. None with fewer than two such impacts, or without an interval.
pub fn sound_disagreement(a: &Analysis) -> Option<String> {
    let (r, ci) = (a.restitution?, a.intervals.restitution_ci95?);
    let sounds: Vec<f64> = matched_r(a).iter().map(|p| p.1).collect();
    let (mean, sd) = outside_interval(r, ci, &sounds)?;
    Some(format!(
        "the sound's r of the {} impacts r̂ rests on is {mean:.3} ± {sd:.3}, outside r̂'s interval [{:.3}, {:.3}] by more than either's uncertainty: the sound is immune to the camera, so the track's r̂ is wrong (the scheme, the impact times, the surface) or the sounds are not the ball's",
        sounds.len(),
        ci[0],
        ci[1]
    ))
}

/// The sound's r (mean, sd) where its per-bounce values `sounds` lie outside r̂'s 95 % interval
/// `ci` about `r` as [`sound_disagreement`] says; None within it, or with fewer than two.
fn outside_interval(r: f64, ci: [f64; 2], sounds: &[f64]) -> Option<(f64, f64)> {
    // The same mean and sd over √n as an agreement's, of the sound's values.
    let Agreement {
        difference: mean,
        sd,
        ..
    } = agreement_of(sounds)?;
    let side = if mean > r { ci[1] - r } else { r - ci[0] };
    let limit = 3.0 / verdict::Z95 * side.max(0.0) + 3.0 * sd;
    ((mean - r).abs() > limit).then_some((mean, sd))
}

/// The mean of `differences`, its sd (the spread over √n, at least [`AGREEMENT_SD_FLOOR`]).
fn agreement_of(differences: &[f64]) -> Option<Agreement> {
    let n = differences.len();
    if n < 2 {
        return None;
    }
    let mean = differences.iter().sum::<f64>() / n as f64;
    let var = differences.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    Some(Agreement {
        difference: mean,
        sd: (var / n as f64).sqrt().max(AGREEMENT_SD_FLOOR),
        impacts: n,
    })
}

/// The one sd the samples' differences are weighed with: the largest of theirs (each sample's
/// own would favour the noisier one).
fn common_sd(samples: &[(f64, Agreement)]) -> f64 {
    samples.iter().map(|p| p.1.sd).fold(0.0, f64::max)
}

/// The samples that can be weighed, by readout, one for each.
fn usable(samples: &[(f64, Agreement)]) -> Vec<(f64, Agreement)> {
    let mut s: Vec<(f64, Agreement)> = samples
        .iter()
        .copied()
        .filter(|(t, a)| t.is_finite() && a.difference.is_finite() && a.sd > 0.0)
        .collect();
    s.sort_by(|a, b| a.0.total_cmp(&b.0));
    s.dedup_by(|a, b| (a.0 - b.0).abs() < 1e-9);
    s
}

/// The weight 1/σ² of the prior readout's sd; None where it is not a finite positive sd.
fn prior_weight(prior_sd_s: f64) -> Option<f64> {
    (prior_sd_s.is_finite() && prior_sd_s > 0.0).then(|| 1.0 / (prior_sd_s * prior_sd_s))
}

/// The readout of least C(τ) (module doc) and its sd, from the prior τ̂ ± σ (the flights', or
/// the sound's lag across the frame) and the agreements at sampled readouts; τ stays within the
/// samples (Δ is not extrapolated). The sd is C's curvature with Δ's slope over all the samples
/// (a least-squares line), not a segment's: Δ jumps where the drag fitted is told from none, and
/// a jump is no measure of τ. None with fewer than two samples or a prior sd that is not finite.
pub fn least_cost(
    prior_s: f64,
    prior_sd_s: f64,
    samples: &[(f64, Agreement)],
) -> Option<(f64, f64)> {
    let w_f = prior_weight(prior_sd_s)?;
    let s = usable(samples);
    if s.len() < 2 {
        return None;
    }
    let w_d = 1.0 / common_sd(&s).powi(2);
    let mut best: Option<(f64, f64)> = None; // (cost, τ)
    for seg in s.windows(2) {
        let ((ta, a), (tb, b)) = (seg[0], seg[1]);
        let slope = (b.difference - a.difference) / (tb - ta);
        // dC/dτ = 0 on the segment: (τ − τ̂)·w_f + s·(Δa + s·(τ − τa))·w_d = 0.
        let curvature = w_f + slope * slope * w_d;
        let tau =
            ((prior_s * w_f + slope * (slope * ta - a.difference) * w_d) / curvature).clamp(ta, tb);
        let delta = a.difference + slope * (tau - ta);
        let cost = (tau - prior_s).powi(2) * w_f + delta * delta * w_d;
        if best.is_none_or(|(c, _)| cost < c) {
            best = Some((cost, tau));
        }
    }
    let n = s.len() as f64;
    let (mt, md) = (
        s.iter().map(|p| p.0).sum::<f64>() / n,
        s.iter().map(|p| p.1.difference).sum::<f64>() / n,
    );
    let stt: f64 = s.iter().map(|p| (p.0 - mt).powi(2)).sum();
    let std: f64 = s.iter().map(|p| (p.0 - mt) * (p.1.difference - md)).sum();
    let sd = (w_f + (std / stt).powi(2) * w_d).recip().sqrt();
    best.map(|(_, tau)| (tau, sd))
}

/// Which of the analysed `samples` has the least C(τ), every difference weighed with the one sd
/// [`least_cost`] uses; None when there is none to weigh or the prior's sd is not finite.
pub fn least_costly(prior_s: f64, prior_sd_s: f64, samples: &[(f64, Agreement)]) -> Option<usize> {
    let w_f = prior_weight(prior_sd_s)?;
    let sd_d = common_sd(&usable(samples));
    if sd_d <= 0.0 {
        return None;
    }
    let cost =
        |(tau, a): &(f64, Agreement)| (tau - prior_s).powi(2) * w_f + (a.difference / sd_d).powi(2);
    (0..samples.len())
        .filter(|&i| samples[i].0.is_finite() && samples[i].1.difference.is_finite())
        .min_by(|&i, &j| cost(&samples[i]).total_cmp(&cost(&samples[j])))
}

/// Whether the sound's r disagrees with the track's at every readout analysed, by more than
/// three of the one sd: then something else than the readout parts them (the scheme, the
/// impacts, a surface that is not one plane), and the sound's r cannot weigh the readout.
pub fn disagrees_everywhere(samples: &[(f64, Agreement)]) -> bool {
    let s = usable(samples);
    let sd = common_sd(&s);
    !s.is_empty() && s.iter().all(|(_, a)| a.difference.abs() > 3.0 * sd)
}

/// Says that the sound's r and the track's disagree whatever the readout (a reason to doubt the
/// result).
pub fn disagreement_warning(samples: &[(f64, Agreement)]) -> String {
    let s = usable(samples);
    let least = s
        .iter()
        .min_by(|a, b| a.1.difference.abs().total_cmp(&b.1.difference.abs()));
    format!(
        "the r of each bounce its flight times give disagrees with the track's r̂ at every readout tried (by {:+.4} ± {:.4} at the nearest, {:.1} ms): something other than the rolling shutter parts them (the observer's scheme, an impact time, a surface that is not one plane); the readout was not chosen by it",
        least.map_or(f64::NAN, |l| l.1.difference),
        common_sd(&s),
        least.map_or(f64::NAN, |l| l.0 * 1e3),
    )
}

/// What the sound's r made of the flights' readout, for `summary.json` and the warning.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct AcousticReadout {
    /// The readout chosen (s) and its sd.
    pub readout_s: f64,
    pub sd_s: f64,
    /// The agreement at the readout estimated (the flights', or the sound's lag's), and at the
    /// readout chosen.
    pub at_estimate: Agreement,
    pub at_choice: Agreement,
}

/// Says what the sound's r did to the readout `prior` gave loosely (the flights with the air
/// drag fitted with them, or the sound's lag across the frame).
pub fn warning(prior: &str, prior_s: f64, prior_sd_s: f64, a: &AcousticReadout) -> String {
    format!(
        "{prior} leave the rolling-shutter readout loose ({:.1} ± {:.1} ms); the r of each bounce its flight times give (which no shutter skews) agrees best with the track's at {:.1} ± {:.1} ms (r̂ − r_sound {:+.4} ± {:.4} at {:.1} ms, {:+.4} there, over {} impacts): the detections are timed with it and r̂'s interval includes its uncertainty; --readout MS or --drag with the ball's known drag pins it down",
        prior_s * 1e3,
        prior_sd_s * 1e3,
        a.readout_s * 1e3,
        a.sd_s * 1e3,
        a.at_estimate.difference,
        a.at_estimate.sd,
        prior_s * 1e3,
        a.at_choice.difference,
        a.at_estimate.impacts
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sound_outside_the_interval_by_more_than_either_uncertainty_is_a_disagreement() {
        // r̂ 0.6885 [0.643, 0.749] (the paper's scheme at 60 fps) against a sound that says 0.8:
        // 0.112 away, where three sds of r̂ on that side are 0.093 and the sound's 0.003.
        let ci = [0.643, 0.749];
        let found = outside_interval(0.6885, ci, &[0.8, 0.8005, 0.7995, 0.8]);
        let (mean, sd) = found.expect("a disagreement");
        assert!((mean - 0.8).abs() < 1e-9 && (sd - AGREEMENT_SD_FLOOR).abs() < 1e-12);
        // Just outside the 95 % interval is no disagreement: three sds of each reach 0.784.
        assert!(outside_interval(0.6885, ci, &[0.77, 0.77]).is_none());
        // A sound that scatters widely is less sure: 0.80 ± 0.03 reaches back inside.
        assert!(outside_interval(0.6885, ci, &[0.74, 0.86, 0.80]).is_none());
        // Below the interval, on the lower side's width: three sds of each reach 0.616.
        assert!(outside_interval(0.6885, ci, &[0.60, 0.60]).is_some());
        assert!(outside_interval(0.6885, ci, &[0.63, 0.63]).is_none());
        // One impact says too little.
        assert!(outside_interval(0.6885, ci, &[0.8]).is_none());
    }

    fn agree(difference: f64, sd: f64) -> Agreement {
        Agreement {
            difference,
            sd,
            impacts: 4,
        }
    }

    #[test]
    fn an_agreement_is_the_mean_difference_with_its_spread_over_root_n_and_a_floor() {
        let a = agreement_of(&[0.004, 0.006, 0.005, 0.005]).unwrap();
        assert!((a.difference - 0.005).abs() < 1e-12);
        // Spread 0.000816 over √4: below the floor.
        assert_eq!(a.sd, AGREEMENT_SD_FLOOR);
        let b = agreement_of(&[0.0, 0.01, -0.01, 0.02]).unwrap();
        let sd = (((0.0f64 - 0.005).powi(2) * 2.0 + 0.015f64.powi(2) * 2.0) / 3.0 / 4.0).sqrt();
        assert!((b.sd - sd).abs() < 1e-12, "{}", b.sd);
        assert!(agreement_of(&[0.003]).is_none());
    }

    #[test]
    fn where_the_sound_agrees_everywhere_the_flights_readout_stands() {
        let samples = [
            (0.008, agree(0.0, 0.001)),
            (0.0108, agree(0.0, 0.001)),
            (0.0133, agree(0.0, 0.001)),
        ];
        let (tau, sd) = least_cost(0.0108, 0.0025, &samples).unwrap();
        assert!((tau - 0.0108).abs() < 1e-12 && (sd - 0.0025).abs() < 1e-12);
    }

    #[test]
    fn a_readout_the_sound_disagrees_with_gives_way_to_one_it_agrees_with() {
        // Δ(τ) = 0.0023·(τ − 8 ms)/ms, σ_Δ 0.0015: the minimum of
        // ((τ − 10.8)/2.5)² + (0.0023·(τ − 8)/0.0015)², and the sd from its curvature.
        let slope = 2.3; // per s
        let d = |t: f64| agree(slope * (t - 0.008), 0.0015);
        let samples = [
            (0.0, d(0.0)),
            (0.0083, d(0.0083)),
            (0.0108, d(0.0108)),
            (0.0133, d(0.0133)),
        ];
        let (tau, sd) = least_cost(0.0108, 0.0025, &samples).unwrap();
        let (wf, wd) = (1.0 / 0.0025f64.powi(2), slope * slope / 0.0015f64.powi(2));
        let expected = (0.0108 * wf + 0.008 * wd) / (wf + wd);
        assert!(
            (tau - expected).abs() < 1e-9,
            "τ {tau}, expected {expected}"
        );
        assert!((sd - (wf + wd).recip().sqrt()).abs() < 1e-9);
        assert!(tau < 0.0085 && sd < 0.001);
    }

    #[test]
    fn the_analysed_readout_of_least_cost_weighs_every_difference_alike() {
        // τ̂ 13.6 ± 1.7 ms; the sound disagrees about as much at 15.3 ms as at τ̂, but more
        // noisily there. Weighed each by its own sd, 15.3 would win (cost 1 + 1.9 < 5.1); with
        // the one sd, τ̂ does.
        let samples = [
            (0.0136, agree(0.0043, 0.0019)),
            (0.0153, agree(0.0050, 0.0036)),
            (0.0119, agree(0.0080, 0.0020)),
            (0.0, agree(-0.02, 0.002)),
        ];
        assert_eq!(least_costly(0.0136, 0.0017, &samples), Some(0));
        // Where it agrees at a readout a sd away, that one is chosen.
        let samples = [
            (0.0108, agree(0.0048, 0.0022)),
            (0.0083, agree(0.0002, 0.0015)),
        ];
        assert_eq!(least_costly(0.0108, 0.0025, &samples), Some(1));
        assert_eq!(least_costly(0.0108, f64::NAN, &samples), None);
    }

    #[test]
    fn a_sound_that_disagrees_at_every_readout_weighs_none() {
        // The paper's Euler scheme at 60 fps reads r̂ 0.12 low whatever the readout.
        let far = [
            (0.0108, agree(-0.121, 0.002)),
            (0.0083, agree(-0.118, 0.002)),
        ];
        assert!(disagrees_everywhere(&far));
        assert!(disagreement_warning(&far).contains("-0.1180"));
        let near = [
            (0.0108, agree(0.0048, 0.0022)),
            (0.0083, agree(0.0016, 0.0022)),
        ];
        assert!(!disagrees_everywhere(&near));
        assert!(!disagrees_everywhere(&[]));
    }

    #[test]
    fn the_choice_stays_within_the_samples_and_needs_two_of_them() {
        // The sound would like a readout beyond the last sample: the last sample it is.
        let samples = [(0.004, agree(0.02, 0.001)), (0.006, agree(0.01, 0.001))];
        let (tau, _) = least_cost(0.005, 0.002, &samples).unwrap();
        assert!((tau - 0.006).abs() < 1e-12, "{tau}");
        assert!(least_cost(0.005, 0.002, &samples[..1]).is_none());
        assert!(least_cost(0.005, f64::INFINITY, &samples).is_none());
    }
}
