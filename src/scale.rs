//! Pixels per metre from the ball's known diameter (the paper's Section V-B: the camera is
//! calibrated by an object of known size in the plane of motion), and the world frame.
//!
//! A single frame's diameter is noisy (motion blur, compression, a frame blurred across an
//! impact), so the scale is a robust straight line through all of them: Theil–Sen's slope (the
//! median of the pairwise slopes) and the median intercept. A line follows a ball that drifts
//! toward or away from the camera; when its drift over the clip is under [`DRIFT_NEGLIGIBLE`] the
//! scale is the plain median, so that a steady camera gets a constant scale.
//!
//! World coordinates: q₁ = (x − x_ref)/s(t) right, q₂ = (y_ref − y)/s(t) up (m), gravity
//! 9.81 m/s² along the image's downward axis.

use crate::error::{num, Error, Result};

/// Standard gravity (m/s²), along the image's y axis (down).
pub const GRAVITY_MPS2: f64 = 9.81;

/// A drift of the scale over the whole clip under this fraction is treated as none: a frame's
/// diameter has biases of a few percent that follow the ball's speed (motion blur) and its
/// surroundings (a dark floor beside it), which a line through time would take for a drift.
/// A scale a few percent off moves r̂ little (v⁻ and v⁺ share it).
pub const DRIFT_NEGLIGIBLE: f64 = 0.05;

/// At most this many diameters enter the pairwise slopes (evenly spaced over the clip).
const MAX_SLOPE_POINTS: usize = 300;

/// Pixels per metre as a function of time: s(t) = s₀ + s₁ (t − t₀).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Scale {
    pub ball_diameter_m: f64,
    /// Median of the diameters (px).
    pub median_diameter_px: f64,
    /// Pixels per metre at `t0_s`, and its rate of change (px/m per s).
    pub px_per_m: f64,
    pub px_per_m_per_s: f64,
    pub t0_s: f64,
    /// Median absolute deviation of the diameters from the line, relative to it.
    pub spread: f64,
    /// Diameters used.
    pub samples: usize,
}

fn median(v: &mut [f64]) -> f64 {
    let n = v.len();
    let (_, m, _) = v.select_nth_unstable_by(n / 2, |a, b| a.total_cmp(b));
    let hi = *m;
    if n % 2 == 1 {
        hi
    } else {
        let lo = v[..n / 2].iter().copied().fold(f64::NEG_INFINITY, f64::max);
        0.5 * (lo + hi)
    }
}

impl Scale {
    /// The scale from per-frame ball diameters `(t_s, diameter_px)`.
    pub fn from_diameters(samples: &[(f64, f64)], ball_diameter_m: f64) -> Result<Scale> {
        if !(ball_diameter_m.is_finite() && ball_diameter_m > 0.0) {
            return Err(Error::invalid(
                "ball diameter",
                num(ball_diameter_m),
                "the ball's real diameter in metres, e.g. 0.04 for a table-tennis ball",
            ));
        }
        let pts: Vec<(f64, f64)> = samples
            .iter()
            .copied()
            .filter(|(t, d)| t.is_finite() && d.is_finite() && *d > 0.0)
            .collect();
        if pts.len() < 3 {
            return Err(Error::Mismatch(format!(
                "only {} ball diameters were measured: too few for a scale (is the ball tracked?)",
                pts.len()
            )));
        }
        let mut d: Vec<f64> = pts.iter().map(|p| p.1).collect();
        let median_d = median(&mut d);
        let t0 = pts[0].0;
        let span = pts[pts.len() - 1].0 - t0;
        // Theil–Sen on an evenly spaced subset.
        let stride = pts.len().div_ceil(MAX_SLOPE_POINTS).max(1);
        let sub: Vec<(f64, f64)> = pts.iter().step_by(stride).copied().collect();
        let mut slopes = Vec::with_capacity(sub.len() * sub.len() / 2);
        for i in 0..sub.len() {
            for j in i + 1..sub.len() {
                let dt = sub[j].0 - sub[i].0;
                if dt > 1e-9 {
                    slopes.push((sub[j].1 - sub[i].1) / dt);
                }
            }
        }
        let mut slope = if slopes.is_empty() {
            0.0
        } else {
            median(&mut slopes)
        };
        let mut intercept = {
            let mut r: Vec<f64> = pts.iter().map(|(t, d)| d - slope * (t - t0)).collect();
            median(&mut r)
        };
        let drift = (slope * span).abs() / median_d;
        // (NaN drift: no line to trust either.)
        if drift.is_nan() || drift < DRIFT_NEGLIGIBLE || !intercept.is_finite() || intercept <= 0.0
        {
            slope = 0.0;
            intercept = median_d;
        }
        let mut dev: Vec<f64> = pts
            .iter()
            .map(|(t, d)| ((d - intercept - slope * (t - t0)) / median_d).abs())
            .collect();
        let spread = median(&mut dev);
        Ok(Scale {
            ball_diameter_m,
            median_diameter_px: median_d,
            px_per_m: intercept / ball_diameter_m,
            px_per_m_per_s: slope / ball_diameter_m,
            t0_s: t0,
            spread,
            samples: pts.len(),
        })
    }

    /// Pixels per metre at time t (never below a tenth of the median's, should a drift run away
    /// beyond the clip).
    pub fn at(&self, t: f64) -> f64 {
        let floor = 0.1 * self.median_diameter_px / self.ball_diameter_m;
        (self.px_per_m + self.px_per_m_per_s * (t - self.t0_s)).max(floor)
    }

    /// The relative change of the scale over `duration_s`.
    pub fn drift_over(&self, duration_s: f64) -> f64 {
        self.px_per_m_per_s * duration_s / self.px_per_m
    }
}

/// Image (px, y down) to world (m, q₂ up) about a reference pixel.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct WorldFrame {
    pub scale: Scale,
    /// The image point that is world (0, 0): the first detection's x and the lowest y of the
    /// ball's centre, so that q₂ is the height above the ball's lowest point.
    pub x_ref_px: f64,
    pub y_ref_px: f64,
}

impl WorldFrame {
    pub fn to_world(&self, t: f64, x_px: f64, y_px: f64) -> [f64; 2] {
        let s = self.scale.at(t);
        [(x_px - self.x_ref_px) / s, (self.y_ref_px - y_px) / s]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_diameter_gives_the_median_scale() {
        // 30 px ± 1 px for a 0.04 m ball: 750 px/m; two wild frames do not move it.
        let mut s: Vec<(f64, f64)> = (0..200)
            .map(|k| (k as f64 / 60.0, 30.0 + if k % 2 == 0 { 1.0 } else { -1.0 }))
            .collect();
        s[10].1 = 60.0;
        s[50].1 = 5.0;
        let sc = Scale::from_diameters(&s, 0.04).unwrap();
        assert_eq!(sc.px_per_m_per_s, 0.0);
        assert!((sc.px_per_m - 750.0).abs() < 25.0 + 1e-9, "{}", sc.px_per_m);
        assert!((sc.at(100.0) - sc.px_per_m).abs() < 1e-12);
    }

    #[test]
    fn a_drifting_ball_is_followed() {
        // The ball grows from 20 px to 30 px over 5 s (thrown toward the camera).
        let s: Vec<(f64, f64)> = (0..300)
            .map(|k| {
                let t = k as f64 / 60.0;
                (
                    t,
                    20.0 + 2.0 * t + 0.3 * ((k * 7919 % 13) as f64 - 6.0) / 6.0,
                )
            })
            .collect();
        let sc = Scale::from_diameters(&s, 0.04).unwrap();
        assert!((sc.at(0.0) - 500.0).abs() < 5.0, "{}", sc.at(0.0));
        assert!((sc.at(5.0) - 750.0).abs() < 5.0, "{}", sc.at(5.0));
    }

    #[test]
    fn bad_inputs_are_errors() {
        assert!(Scale::from_diameters(&[(0.0, 10.0)], 0.04).is_err());
        assert!(Scale::from_diameters(&[(0.0, 10.0), (1.0, 10.0), (2.0, 10.0)], 0.0).is_err());
        assert!(Scale::from_diameters(&[(0.0, 10.0), (1.0, 10.0), (2.0, 10.0)], f64::NAN).is_err());
    }

    #[test]
    fn world_frame_turns_y_up() {
        let sc = Scale::from_diameters(&[(0.0, 40.0), (1.0, 40.0), (2.0, 40.0)], 0.04).unwrap();
        let w = WorldFrame {
            scale: sc,
            x_ref_px: 100.0,
            y_ref_px: 500.0,
        };
        let q = w.to_world(0.0, 200.0, 400.0);
        assert!((q[0] - 0.1).abs() < 1e-12 && (q[1] - 0.1).abs() < 1e-12);
    }
}
