//! A ball cut by the frame's edge (the floor at the bottom of the picture, a throw leaving the
//! side): the centroid of what is seen lies inside the frame, a quarter-cut ball's by a tenth of
//! its diameter, and its short axis is shorter than the ball. Its diameter is known from the
//! frames where it is whole, so its centre follows from the area seen alone: a disc of radius R
//! whose centre is h inside the edge shows the area A(h) = R²·acos(−h/R) + h·√(R² − h²) on the
//! frame's side, which rises monotonically from 0 (h = −R) to πR² (h = R). The area is taken as
//! a fraction of the whole ball's as the tracker sees it, so that what the coverage leaves out
//! at the ball's soft edge cancels.

use super::blobs::Moments;

/// The frame's edge a ball is cut by.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Edge {
    Left,
    Right,
    Top,
    Bottom,
}

/// Area of the part of a disc of radius `r` on the side of a chord at signed distance `h` from
/// the centre that holds the centre (h > 0) or not (h < 0).
pub fn visible_area(r: f64, h: f64) -> f64 {
    let h = h.clamp(-r, r);
    r * r * (-h / r).acos() + h * (r * r - h * h).max(0.0).sqrt()
}

/// What the tracker sees of a ball: the moments of its coverage, and the coverage of the whole
/// ball in the frames where it is whole (px²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Seen {
    pub moments: Moments,
    pub whole_area: f64,
}

/// A cut shallower than this (px) is left to the centroid: near the tangent the area hardly
/// changes with the cut (A ≈ πR² − (4√2/3)·√R·s^{3/2}), so a coverage a part in a thousand off
/// would place a whole ball a pixel out, while a 1 px cut moves the centroid by a tenth of one.
const SHALLOWEST_CUT_PX: f64 = 1.0;

/// The distance h of the centre inside the edge at which a disc of radius `r` shows `area`.
pub fn depth_for_area(r: f64, area: f64) -> f64 {
    let (mut lo, mut hi) = (-r, r);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if visible_area(r, mid) < area {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The centre (px) of a ball of diameter `d` whose seen coverage has moments `m`, in a frame of
/// `width`×`height` px, and the edge it is cut by; None when the whole ball is in the frame. A
/// ball cut by a corner, or blurred (its streak `blur_px` long in the frames where it is whole,
/// as the cut itself lengthens the seen shape), is left to its centroid (its area no longer says
/// where it is), and said to be cut.
pub fn recentre(
    seen: &Seen,
    d: f64,
    blur_px: f64,
    width: usize,
    height: usize,
) -> Option<((f64, f64), Edge)> {
    let m = &seen.moments;
    let r = 0.5 * d;
    let (w, h) = (width as f64, height as f64);
    // Each edge the ball would cross if its centre were where the seen centroid is.
    let cuts: Vec<Edge> = [
        (m.cx - r < 0.5, Edge::Left),
        (m.cx + r > w - 0.5, Edge::Right),
        (m.cy - r < 0.5, Edge::Top),
        (m.cy + r > h - 0.5, Edge::Bottom),
    ]
    .into_iter()
    .filter_map(|(cut, e)| cut.then_some(e))
    .collect();
    let &[edge] = cuts.as_slice() else {
        return cuts.first().map(|&e| ((m.cx, m.cy), e));
    };
    if blur_px > 0.25 * d {
        return Some(((m.cx, m.cy), edge));
    }
    let disc = std::f64::consts::PI * r * r;
    let fraction = (m.area / seen.whole_area.max(1e-9)).min(1.0);
    let depth = depth_for_area(r, fraction * disc);
    if depth > r - SHALLOWEST_CUT_PX {
        // As good as whole.
        return None;
    }
    let centre = match edge {
        Edge::Left => (depth, m.cy),
        Edge::Right => (w - depth, m.cy),
        Edge::Top => (m.cx, depth),
        Edge::Bottom => (m.cx, h - depth),
    };
    Some((centre, edge))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::blobs::{moments, Rect};
    use crate::track::synth::draw_ball;
    use std::f64::consts::PI;

    #[test]
    fn the_seen_area_runs_from_none_to_the_whole_disc() {
        let r = 10.0;
        assert!(visible_area(r, -r).abs() < 1e-9);
        assert!((visible_area(r, 0.0) - PI * r * r / 2.0).abs() < 1e-9);
        assert!((visible_area(r, r) - PI * r * r).abs() < 1e-9);
        for k in 0..20 {
            let h = -r + k as f64;
            assert!(visible_area(r, h + 1.0) > visible_area(r, h));
            assert!((depth_for_area(r, visible_area(r, h)) - h).abs() < 1e-6);
        }
    }

    /// What is seen of a ball of diameter `d` drawn at `c` in a `w`×`h` frame, by coverage
    /// against a black background, its whole area that of the same ball in the middle.
    fn seen(c: (f64, f64), d: f64, w: usize, h: usize) -> Seen {
        Seen {
            moments: moments_of(c, d, w, h),
            whole_area: moments_of((w as f64 / 2.0, h as f64 / 2.0), d, w, h).area,
        }
    }

    fn moments_of(c: (f64, f64), d: f64, w: usize, h: usize) -> Moments {
        let mut buf = vec![0u8; w * h * 3];
        draw_ball(&mut buf, w, c, c, d, [0, 0, 200]);
        let rect = Rect {
            x0: 0,
            y0: 0,
            x1: w,
            y1: h,
        };
        moments(rect, |x, y| buf[3 * (y * w + x) + 2] as f64 / 200.0).unwrap()
    }

    #[test]
    fn a_ball_cut_by_any_edge_is_found_where_it_is() {
        let (w, h, d) = (200, 120, 40.0);
        for (c, edge) in [
            ((100.3, 110.6), Edge::Bottom),
            ((100.3, 8.2), Edge::Top),
            ((5.7, 60.4), Edge::Left),
            ((191.1, 60.4), Edge::Right),
        ] {
            let s = seen(c, d, w, h);
            let m = s.moments;
            // The centroid is pulled inside by pixels, the centre from the area is not.
            assert!((m.cx - c.0).hypot(m.cy - c.1) > 2.0, "{m:?}");
            let (found, e) = recentre(&s, d, 0.0, w, h).unwrap();
            assert_eq!(e, edge);
            assert!(
                (found.0 - c.0).hypot(found.1 - c.1) < 0.1,
                "{edge:?}: {found:?} for {c:?}"
            );
        }
    }

    #[test]
    fn a_blurred_cut_ball_is_only_said() {
        let (w, h, d) = (200, 120, 40.0);
        let s = seen((100.3, 110.6), d, w, h);
        let m = s.moments;
        assert_eq!(
            recentre(&s, d, 15.0, w, h),
            Some(((m.cx, m.cy), Edge::Bottom))
        );
    }

    #[test]
    fn a_whole_ball_is_left_alone_and_a_corner_is_only_said() {
        let (w, h, d) = (200, 120, 40.0);
        assert_eq!(recentre(&seen((100.0, 60.0), d, w, h), d, 0.0, w, h), None);
        // Just inside the bottom edge: the whole ball is seen.
        assert_eq!(recentre(&seen((100.0, 99.0), d, w, h), d, 0.0, w, h), None);
        let corner = seen((8.0, 112.0), d, w, h);
        let (c, _) = recentre(&corner, d, 0.0, w, h).unwrap();
        assert_eq!(c, (corner.moments.cx, corner.moments.cy));
    }
}
