//! The acoustic restitution coefficient: for a vertical bounce on a level floor without drag the
//! flight time is T = 2v/g, so r = T_{n+1}/T_n (the method of phyphox's "(In)elastic collision");
//! with drag, each flight time is inverted to its launch speed first
//! ([`acoustic_restitution_with_drag`]).
//!
//! The robust estimate fits log Tₙ = a + n·log r by least squares over all flight times of the
//! bounce rhythm, drops the points whose residual exceeds 3 robust standard deviations (a missed
//! or an extra impact) and fits again; its uncertainty is the standard error of the slope.

/// The estimate with its spread and the per-bounce values.
#[derive(Debug, Clone, PartialEq)]
pub struct AcousticRestitution {
    pub r: f64,
    /// Standard error of r from the fit.
    pub r_std: f64,
    /// Flight times used (s), in order.
    pub flight_times_s: Vec<f64>,
    /// T_{n+1}/T_n for each consecutive pair.
    pub per_bounce: Vec<f64>,
    /// Number of flight times kept by the robust fit.
    pub used: usize,
}

use crate::drag::VerticalFlight;

fn fit(points: &[(f64, f64)]) -> Option<(f64, f64, f64)> {
    let n = points.len() as f64;
    if points.len() < 3 {
        return None;
    }
    let mx = points.iter().map(|p| p.0).sum::<f64>() / n;
    let my = points.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    if sxx == 0.0 {
        return None;
    }
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let b = sxy / sxx;
    let a = my - b * mx;
    let rss: f64 = points.iter().map(|p| (p.1 - a - b * p.0).powi(2)).sum();
    let se = (rss / (n - 2.0) / sxx).sqrt();
    Some((a, b, se))
}

/// Estimates r from impact onset times (s) of one bounce sequence. None with fewer than four
/// impacts (three flight times).
pub fn acoustic_restitution(times_s: &[f64]) -> Option<AcousticRestitution> {
    let flights = flight_times(times_s);
    let points: Vec<(f64, f64)> = flights
        .iter()
        .enumerate()
        .map(|(i, t)| (i as f64, t.ln()))
        .collect();
    let per_bounce = flights.windows(2).map(|w| w[1] / w[0]).collect();
    robust_rate(&points, flights, per_bounce)
}

/// The acoustic r of a ball with quadratic drag of terminal speed `terminal_speed_mps`: drag
/// shortens each flight (T < 2u/g) and lands it slower than it left (w < u), so the plain
/// ratio T_{n+1}/T_n reads low. Each flight time is inverted to its launch speed u_n
/// ([`VerticalFlight::launch_speed`]), and r_n = u_{n+1}/w_n. With constant r,
/// y_n = ln u_n + Σ_{m<n} ln(u_m/w_m) grows by ln r per bounce, and is fitted as ln T_n is
/// without drag (to which it reduces when v_t → ∞).
pub fn acoustic_restitution_with_drag(
    times_s: &[f64],
    terminal_speed_mps: f64,
) -> Option<AcousticRestitution> {
    let flight = VerticalFlight { terminal_speed_mps };
    let flights = flight_times(times_s);
    let launch: Vec<f64> = flights
        .iter()
        .map(|&t| flight.launch_speed(t))
        .collect::<Option<_>>()?;
    let landing: Vec<f64> = launch.iter().map(|&u| flight.landing_speed(u)).collect();
    let mut lost = 0.0;
    let mut points = Vec::with_capacity(launch.len());
    for (i, (u, w)) in launch.iter().zip(&landing).enumerate() {
        points.push((i as f64, u.ln() + lost));
        lost += (u / w).ln();
    }
    let per_bounce = (1..launch.len())
        .map(|i| launch[i] / landing[i - 1])
        .collect();
    robust_rate(&points, flights, per_bounce)
}

/// How the per-bounce r varies with the speed of the impact (air drag and the ball's own speed
/// dependence make it vary): the least-squares line r = r̄ + s·(v − v̄) over the bounces, with
/// the points beyond 3 robust sds of a first fit left out.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedDependence {
    /// v̄, the mean impact speed (m/s), and r at it.
    pub mean_speed_mps: f64,
    pub r_at_mean: f64,
    /// s (per m/s) and its standard error (from the scatter of the per-bounce r: the onsets'
    /// jitter and what the line misses).
    pub slope_per_mps: f64,
    pub slope_sd_per_mps: f64,
    /// Each bounce's impact speed (m/s), in the order of `per_bounce`.
    pub speeds_mps: Vec<f64>,
    /// The bounces the line rests on.
    pub used: usize,
}

/// The per-bounce r of `a` against each impact's speed: the landing speed of the flight before
/// it, gT/2 without drag, or with the drag of `terminal_speed_mps` the landing speed of the
/// launch speed that flight time implies. None under four bounces.
pub fn speed_dependence(
    a: &AcousticRestitution,
    terminal_speed_mps: Option<f64>,
) -> Option<SpeedDependence> {
    let g = crate::scale::GRAVITY_MPS2;
    let speeds: Vec<f64> = a.flight_times_s[..a.per_bounce.len()]
        .iter()
        .map(|&t| match terminal_speed_mps {
            Some(vt) if vt.is_finite() => {
                let f = VerticalFlight {
                    terminal_speed_mps: vt,
                };
                f.launch_speed(t).map(|u| f.landing_speed(u))
            }
            _ => Some(0.5 * g * t),
        })
        .collect::<Option<_>>()?;
    let points: Vec<(f64, f64)> = speeds
        .iter()
        .copied()
        .zip(a.per_bounce.iter().copied())
        .collect();
    if points.len() < 4 {
        return None;
    }
    let (a0, b0, _) = fit(&points)?;
    let mut resid: Vec<f64> = points.iter().map(|p| (p.1 - a0 - b0 * p.0).abs()).collect();
    resid.sort_by(f64::total_cmp);
    let mad = resid[resid.len() / 2] * 1.4826;
    let keep: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|p| (p.1 - a0 - b0 * p.0).abs() <= (3.0 * mad).max(1e-6))
        .collect();
    let kept = if keep.len() >= 4 { keep } else { points };
    let (intercept, slope, se) = fit(&kept)?;
    let mean = kept.iter().map(|p| p.0).sum::<f64>() / kept.len() as f64;
    Some(SpeedDependence {
        mean_speed_mps: mean,
        r_at_mean: intercept + slope * mean,
        slope_per_mps: slope,
        slope_sd_per_mps: se,
        speeds_mps: speeds,
        used: kept.len(),
    })
}

fn flight_times(times_s: &[f64]) -> Vec<f64> {
    times_s
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| *d > 0.0)
        .collect()
}

/// r = exp(slope) of the line through (n, y_n), with the outliers of a first fit left out.
fn robust_rate(
    points: &[(f64, f64)],
    flights: Vec<f64>,
    per_bounce: Vec<f64>,
) -> Option<AcousticRestitution> {
    let (a, b, _) = fit(points)?;
    let mut resid: Vec<f64> = points.iter().map(|p| (p.1 - a - b * p.0).abs()).collect();
    resid.sort_by(|x, y| x.total_cmp(y));
    let mad = resid[resid.len() / 2] * 1.4826;
    let keep: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|p| (p.1 - a - b * p.0).abs() <= (3.0 * mad).max(0.02))
        .collect();
    let (_, b, se) = fit(&keep).or(fit(points))?;
    let r = b.exp();
    Some(AcousticRestitution {
        r,
        r_std: r * se,
        per_bounce,
        used: keep.len(),
        flight_times_s: flights,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_drag_correction_recovers_r_from_the_flight_times_of_a_ball_with_drag() {
        let ex = crate::hybrid::examples::drop_onto_line(0.0, 0.85, 1.0, (0.0, 0.0));
        let arc =
            crate::drag::DragArc::solve(&ex.plant, &ex.x0, crate::drag::drag_constant(8.5), 4.0)
                .unwrap();
        let times: Vec<f64> = arc.jumps.iter().map(|j| j.t).collect();
        let plain = acoustic_restitution(&times).unwrap();
        let corrected = acoustic_restitution_with_drag(&times, 8.5).unwrap();
        // Drag shortens the early, fast flights most: the plain ratio reads low.
        assert!(0.85 - plain.r > 0.01, "{}", plain.r);
        assert!((corrected.r - 0.85).abs() < 1e-6, "{}", corrected.r);
        assert!(corrected.per_bounce.iter().all(|r| (r - 0.85).abs() < 1e-6));
        // With the drag, r does not depend on the impact's speed; without it, it seems to rise
        // as the bounces slow (drag costs the fast ones more).
        let with = speed_dependence(&corrected, Some(8.5)).unwrap();
        assert!(with.slope_per_mps.abs() < 1e-6, "{with:?}");
        let without = speed_dependence(&plain, None).unwrap();
        assert!(
            without.slope_per_mps < -3.0 * without.slope_sd_per_mps,
            "{without:?}"
        );
        assert_eq!(without.speeds_mps.len(), plain.per_bounce.len());
        // An infinite terminal speed is the plain estimate.
        let inf = acoustic_restitution_with_drag(&times, f64::INFINITY).unwrap();
        assert!((inf.r - plain.r).abs() < 1e-12 && (inf.r_std - plain.r_std).abs() < 1e-12);
    }

    #[test]
    fn exact_geometric_sequence() {
        let t = crate::audio::synth::bounce_times(0.1, 0.5, 0.9, 12);
        let a = acoustic_restitution(&t).unwrap();
        assert!((a.r - 0.9).abs() < 1e-12);
        assert!(a.r_std < 1e-10);
        assert_eq!(a.per_bounce.len(), 10);
        assert!(a.per_bounce.iter().all(|r| (r - 0.9).abs() < 1e-9));
    }

    #[test]
    fn a_misplaced_impact_is_an_outlier() {
        let mut t = crate::audio::synth::bounce_times(0.1, 0.5, 0.9, 14);
        // An onset 30 % of a flight time late: one flight longer, the next shorter.
        t[6] += 0.3 * (t[7] - t[6]);
        let a = acoustic_restitution(&t).unwrap();
        assert!((a.r - 0.9).abs() < 1e-9, "r = {}", a.r);
        assert_eq!(a.used, a.flight_times_s.len() - 2);
    }

    #[test]
    fn too_few_impacts() {
        assert!(acoustic_restitution(&[0.1, 0.5, 0.8]).is_none());
        assert!(acoustic_restitution(&[]).is_none());
    }
}
