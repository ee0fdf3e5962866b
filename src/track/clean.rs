//! A track as the user sees it: one row per frame, a gap where there is no confident detection.

use super::Detection;

/// One row of `track.csv`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackRow {
    pub t_s: f64,
    pub frame: usize,
    /// None for a gap (no confident detection, or a duplicated frame).
    pub detection: Option<Detection>,
    pub duplicate: bool,
    /// The ball was still in the hand (before it was first found; see the tracker).
    pub held: bool,
}

/// RMS residual (px) of a least-squares parabola x(t), y(t) (each quadratic in t) through the
/// detections: how smooth a flight's track is.
pub fn parabola_rms_px(rows: &[TrackRow]) -> Option<f64> {
    let pts: Vec<(f64, f64, f64)> = rows
        .iter()
        .filter_map(|r| r.detection.map(|d| (r.t_s, d.x_px, d.y_px)))
        .collect();
    if pts.len() < 4 {
        return None;
    }
    let fit = |vals: &[(f64, f64)]| -> Option<Vec<f64>> {
        // Normal equations for a + b t + c t² (t centred for conditioning).
        let n = vals.len() as f64;
        let tm = vals.iter().map(|v| v.0).sum::<f64>() / n;
        let mut a = nalgebra::Matrix3::<f64>::zeros();
        let mut b = nalgebra::Vector3::<f64>::zeros();
        for &(t, y) in vals {
            let s = t - tm;
            let phi = nalgebra::Vector3::new(1.0, s, s * s);
            a += phi * phi.transpose();
            b += phi * y;
        }
        let c = a.lu().solve(&b)?;
        Some(
            vals.iter()
                .map(|&(t, y)| {
                    let s = t - tm;
                    y - (c[0] + c[1] * s + c[2] * s * s)
                })
                .collect(),
        )
    };
    let rx = fit(&pts.iter().map(|p| (p.0, p.1)).collect::<Vec<_>>())?;
    let ry = fit(&pts.iter().map(|p| (p.0, p.2)).collect::<Vec<_>>())?;
    let ss: f64 = rx.iter().chain(ry.iter()).map(|r| r * r).sum();
    Some((ss / pts.len() as f64).sqrt())
}
