//! The readout the sound's restitution picks where the flights leave it loose (issue 13).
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
/// before and after them (the first impact's flight before is the drop); None with fewer than
/// two, or without the sound's r.
pub fn agreement(a: &Analysis) -> Option<Agreement> {
    let sound = if a.drag.k_per_m > 0.0 {
        a.acoustic_with_drag.as_ref()
    } else {
        a.acoustic.as_ref()
    }?;
    let heard: Vec<f64> = a
        .impacts
        .iter()
        .filter(|e| e.impact.source == Source::Audio)
        .filter_map(|e| e.impact.audio_time_s)
        .collect();
    // per_bounce[m] is the r of the impact heard at heard[m + 1], between flights m and m + 1.
    if sound.per_bounce.len() + 2 != heard.len() {
        return None;
    }
    let differences: Vec<f64> = verdict::used(&a.impacts)
        .iter()
        .filter_map(|e| {
            let j = heard
                .iter()
                .position(|&t| Some(t) == e.impact.audio_time_s)?;
            let r_sound = sound.per_bounce.get(j.checked_sub(1)?)?;
            Some(e.r_hat? - r_sound)
        })
        .filter(|d| d.is_finite())
        .collect();
    agreement_of(&differences)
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

/// The readout of least C(τ) (module doc) and its sd, from the flights' τ̂ ± σ and the
/// agreements at sampled readouts; τ stays within the samples (Δ is not extrapolated). The sd is
/// C's curvature with Δ's slope over all the samples (a least-squares line), not a segment's: Δ
/// jumps where the drag fitted is told from none, and a jump is no measure of τ. None with fewer
/// than two samples or a flights' sd that is not finite.
pub fn least_cost(
    flights_s: f64,
    flights_sd_s: f64,
    samples: &[(f64, Agreement)],
) -> Option<(f64, f64)> {
    if !(flights_sd_s.is_finite() && flights_sd_s > 0.0) {
        return None;
    }
    let mut s: Vec<(f64, Agreement)> = samples
        .iter()
        .copied()
        .filter(|(t, a)| t.is_finite() && a.difference.is_finite() && a.sd > 0.0)
        .collect();
    s.sort_by(|a, b| a.0.total_cmp(&b.0));
    s.dedup_by(|a, b| (a.0 - b.0).abs() < 1e-9);
    if s.len() < 2 {
        return None;
    }
    let w_f = 1.0 / (flights_sd_s * flights_sd_s);
    let mut best: Option<(f64, f64)> = None; // (cost, τ)
    for seg in s.windows(2) {
        let ((ta, a), (tb, b)) = (seg[0], seg[1]);
        let slope = (b.difference - a.difference) / (tb - ta);
        let sd_d = a.sd.max(b.sd);
        let w_d = 1.0 / (sd_d * sd_d);
        // dC/dτ = 0 on the segment: (τ − τ̂_f)·w_f + s·(Δa + s·(τ − τa))·w_d = 0.
        let curvature = w_f + slope * slope * w_d;
        let tau = ((flights_s * w_f + slope * (slope * ta - a.difference) * w_d) / curvature)
            .clamp(ta, tb);
        let delta = a.difference + slope * (tau - ta);
        let cost = (tau - flights_s).powi(2) * w_f + delta * delta * w_d;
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
    let slope = std / stt;
    let sd_d = s.iter().map(|p| p.1.sd).fold(0.0, f64::max);
    let sd = (w_f + (slope / sd_d).powi(2)).recip().sqrt();
    best.map(|(_, tau)| (tau, sd))
}

/// What the sound's r made of the flights' readout, for `summary.json` and the warning.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct AcousticReadout {
    /// The readout chosen (s) and its sd.
    pub readout_s: f64,
    pub sd_s: f64,
    /// The agreement at the flights' own τ̂, and at the readout chosen.
    pub at_flights: Agreement,
    pub at_choice: Option<Agreement>,
}

/// Says what the sound's r did to the flights' readout.
pub fn warning(flights_s: f64, flights_sd_s: f64, a: &AcousticReadout) -> String {
    let at_choice = a
        .at_choice
        .map_or(String::new(), |c| format!(", {:+.4} there", c.difference));
    format!(
        "the flights leave the rolling-shutter readout loose ({:.1} ± {:.1} ms, the air drag fitted with it); the r of each bounce its flight times give (which no shutter skews) agrees best with the track's at {:.1} ± {:.1} ms (r̂ − r_sound {:+.4} ± {:.4} at {:.1} ms{at_choice}, over {} impacts): the detections are timed with it",
        flights_s * 1e3,
        flights_sd_s * 1e3,
        a.readout_s * 1e3,
        a.sd_s * 1e3,
        a.at_flights.difference,
        a.at_flights.sd,
        flights_s * 1e3,
        a.at_flights.impacts
    )
}

#[cfg(test)]
mod tests {
    use super::*;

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
    fn the_choice_stays_within_the_samples_and_needs_two_of_them() {
        // The sound would like a readout beyond the last sample: the last sample it is.
        let samples = [(0.004, agree(0.02, 0.001)), (0.006, agree(0.01, 0.001))];
        let (tau, _) = least_cost(0.005, 0.002, &samples).unwrap();
        assert!((tau - 0.006).abs() < 1e-12, "{tau}");
        assert!(least_cost(0.005, 0.002, &samples[..1]).is_none());
        assert!(least_cost(0.005, f64::INFINITY, &samples).is_none());
    }
}
