//! Frame times read off a coarse container clock, put back on the frames' regular grid (pure).
//!
//! Matroska and WebM time every packet in whole milliseconds: at 60 fps the frames' 16.667 ms
//! come out as 17, 16, 17, 17, 16, … ms. Each time is then up to 0.5 ms off, and a ball at
//! 2 m/s filmed at 400 px/m is 0.4 px off where the track puts it, twice the detection's own
//! error. On a render remuxed into Matroska that jitter was read as air drag (k̂ 0.033 /m where
//! the MP4 shows none) and moved r̂ by 0.003–0.005, and the first frame's time, rounded, moved the
//! sound's impacts against the video by 0.33 ms.
//!
//! A clip filmed at a constant frame rate has its times on a line t_k = a + b·k. When every time
//! the clock gave is within [`GRID_TOLERANCE_TICKS`] ticks of the least-squares line through
//! them, they are that rounding of it, and the line's times are the frames' own. A clip whose
//! frames come at varying intervals (a phone's variable rate, a dropped frame) fits no line so
//! closely and keeps the times the container gave.

/// Clocks whose tick is at least this (s) are coarse enough to matter: Matroska's 1 ms, and a
/// QuickTime clock of 600 ticks a second (whose 30 and 60 fps times are exact, and come back
/// unchanged). MP4's usual 1/15360 s or 1/90000 s are left alone.
pub const COARSE_TICK_S: f64 = 1e-4;

/// The most a time may be off the line (in ticks) for the clip to be on a regular grid: a
/// rounding leaves it at most half a tick off the true line, and the fitted line is within a
/// small fraction of a tick of the true one.
pub const GRID_TOLERANCE_TICKS: f64 = 0.75;

/// Fewer frames than this tell no line from their rounding.
const MIN_FRAMES: usize = 10;

/// The frames' `times` (s, in decoding order, each rounded to the clock's `tick_s`) on the
/// regular grid they were rounded from; None when the clock is fine, the frames too few, or
/// the times not a constant frame rate's.
pub fn on_the_frame_grid(times: &[f64], tick_s: f64) -> Option<Vec<f64>> {
    if tick_s.is_nan() || tick_s < COARSE_TICK_S || times.len() < MIN_FRAMES {
        return None;
    }
    let (a, b) = line_through(times)?;
    if b.is_nan() || b <= tick_s {
        return None;
    }
    let on_grid = times
        .iter()
        .enumerate()
        .all(|(k, t)| (t - (a + b * k as f64)).abs() <= GRID_TOLERANCE_TICKS * tick_s);
    on_grid.then(|| (0..times.len()).map(|k| a + b * k as f64).collect())
}

/// The least-squares line t_k = a + b·k through `times`; None for fewer than two, or times
/// that are not finite.
fn line_through(times: &[f64]) -> Option<(f64, f64)> {
    let n = times.len();
    if n < 2 || times.iter().any(|t| !t.is_finite()) {
        return None;
    }
    let k_mean = (n - 1) as f64 / 2.0;
    let t_mean = times.iter().sum::<f64>() / n as f64;
    let (mut skt, mut skk) = (0.0, 0.0);
    for (k, t) in times.iter().enumerate() {
        let dk = k as f64 - k_mean;
        skt += dk * (t - t_mean);
        skk += dk * dk;
    }
    let b = skt / skk;
    Some((t_mean - b * k_mean, b))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `t0 + k/fps` rounded to whole `tick`s.
    fn rounded(t0: f64, fps: f64, n: usize, tick: f64) -> Vec<f64> {
        (0..n)
            .map(|k| ((t0 + k as f64 / fps) / tick).round() * tick)
            .collect()
    }

    #[test]
    fn millisecond_times_of_a_constant_rate_come_back_to_a_tenth_of_a_millisecond() {
        for (t0, fps, n) in [
            (0.021333, 60.0, 180),
            (0.0, 59.94, 300),
            (0.0065, 30.0, 90),
            (0.0, 240.0, 1920),
            (0.0104, 24.0, 12),
        ] {
            let times = rounded(t0, fps, n, 1e-3);
            let grid = on_the_frame_grid(&times, 1e-3).expect("a constant rate's times");
            let worst = grid
                .iter()
                .enumerate()
                .map(|(k, t)| (t - (t0 + k as f64 / fps)).abs())
                .fold(0.0, f64::max);
            // The rounding's 0.5 ms, down to what the line leaves of it. (A frame interval of
            // whole ticks, 25 fps on a 1 ms clock, is rounded the same way every frame: that
            // offset no line can see, and the times come back as they were.)
            let raw_worst = times
                .iter()
                .enumerate()
                .map(|(k, t)| (t - (t0 + k as f64 / fps)).abs())
                .fold(0.0, f64::max);
            assert!(
                worst < 0.2e-3 && worst < raw_worst,
                "{fps} fps from {t0}: {worst} s off"
            );
            if n >= 90 {
                assert!(worst < 0.1e-3, "{fps} fps, {n} frames: {worst} s off");
            }
        }
    }

    #[test]
    fn exact_times_on_a_coarse_clock_come_back_unchanged() {
        // A QuickTime clock of 600 a second times 30 fps exactly (20 ticks a frame).
        let times: Vec<f64> = (0..90).map(|k| (20 * k) as f64 / 600.0).collect();
        let grid = on_the_frame_grid(&times, 1.0 / 600.0).unwrap();
        for (a, b) in times.iter().zip(&grid) {
            assert!((a - b).abs() < 1e-12);
        }
    }

    #[test]
    fn a_varying_rate_a_dropped_frame_a_fine_clock_and_few_frames_keep_their_times() {
        // A phone's variable rate: intervals of 30 to 36 ms.
        let mut t = 0.0;
        let varying: Vec<f64> = (0..60)
            .map(|k| {
                let now = (t / 1e-3_f64).round() * 1e-3;
                t += 0.030 + 0.006 * ((k * 7 % 5) as f64 / 4.0);
                now
            })
            .collect();
        assert!(on_the_frame_grid(&varying, 1e-3).is_none());
        // One frame dropped from a constant rate: the times after it are a frame late.
        let mut dropped = rounded(0.0, 60.0, 120, 1e-3);
        dropped.remove(50);
        assert!(on_the_frame_grid(&dropped, 1e-3).is_none());
        // MP4's 1/15360 s clock, and too few frames.
        assert!(
            on_the_frame_grid(&rounded(0.0, 60.0, 120, 1.0 / 15360.0), 1.0 / 15360.0).is_none()
        );
        assert!(on_the_frame_grid(&rounded(0.0, 60.0, 5, 1e-3), 1e-3).is_none());
        assert!(on_the_frame_grid(&[f64::NAN; 20], 1e-3).is_none());
    }
}
