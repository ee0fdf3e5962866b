//! The ghost a held ball leaves in the background, and the background re-learnt without it.
//!
//! The background is the median of the clip's first half-second. A ball held still in a hand
//! for longer is in it, and so is the hand: once the ball is let go, the wall it and the hand
//! leave uncovered differs from the background where they were, a "ghost" the ball overlaps on
//! its way out of the hand (and on its way back down, when it was tossed). The ghost is the
//! part of the background that differs from a frame taken after the ball has flown clear,
//! connected to where the ball was let go; the re-learnt background takes that frame's pixels
//! there.

use super::background::Background;
use super::blobs::{components, Rect};

/// The ghost is looked for within this many diameters of where the ball was first seen free
/// (a square twice as wide): a hand's size about a ball it holds.
pub const WINDOW_DIAMETERS: f64 = 4.0;

/// The ghost may cover at most this fraction of that window: a larger change between the
/// start and the clean frame is a change of light or of the scene, not what a hand held.
const MOST_OF_THE_WINDOW: f64 = 0.5;

/// The ghost must cover at least this fraction of the ball's disc to be re-learnt: less is the
/// noise of one frame against a median.
const LEAST_OF_THE_BALL: f64 = 0.25;

/// Pixels each side of the ghost also re-learnt: its soft edge, under the threshold.
const EDGE_PX: usize = 2;

/// The ghost reaches within this many diameters of where the ball was first seen free: it is
/// let go where it was held, and a fast toss leaves the hand a diameter or two before the ball
/// is clear of it.
pub const GHOST_REACH_DIAMETERS: f64 = 2.0;

/// `bg` with its ghost about `at` (where a ball of diameter `d` px was first seen free, in the
/// background's picture) taken from `clean` (BGR of the same size, a frame after the ball and
/// what held it have left, its rows within [`WINDOW_DIAMETERS`] of `at` made; the ball is at
/// `ball` in it): within that window, the pixels whose largest channel difference from `clean`
/// exceeds `threshold`, in the connected regions that reach within [`GHOST_REACH_DIAMETERS`] of
/// `at` (but the ball's own), and [`EDGE_PX`] about them. None when there is no such ghost, or
/// too large a one to be a hand's.
pub fn without_ghost(
    bg: &Background,
    (clean, ball): (&[u8], (f64, f64)),
    at: (f64, f64),
    d: f64,
    threshold: u8,
) -> Option<Background> {
    let (w, h) = (bg.width, bg.height);
    if clean.len() != bg.bgr.len() || w == 0 || d.is_nan() || d <= 0.0 {
        return None;
    }
    let win = Rect::around(at.0, at.1, WINDOW_DIAMETERS * d, w, h)?;
    let (ww, wh) = (win.width(), win.height());
    let mut differs = vec![false; ww * wh];
    for (y, mask) in differs.chunks_exact_mut(ww).enumerate() {
        let row = 3 * ((win.y0 + y) * w + win.x0);
        let (b, c) = (&bg.bgr[row..row + 3 * ww], &clean[row..row + 3 * ww]);
        for ((m, b), c) in mask
            .iter_mut()
            .zip(b.chunks_exact(3))
            .zip(c.chunks_exact(3))
        {
            *m = (0..3).any(|k| b[k].abs_diff(c[k]) > threshold);
        }
    }
    // In the window's pixels from here on.
    let local = |p: (f64, f64)| (p.0 - win.x0 as f64, p.1 - win.y0 as f64);
    let (at, ball) = (local(at), local(ball));
    let distance = |r: &Rect, p: (f64, f64)| {
        let dx = (r.x0 as f64 - p.0).max(p.0 - r.x1 as f64).max(0.0);
        let dy = (r.y0 as f64 - p.1).max(p.1 - r.y1 as f64).max(0.0);
        dx.hypot(dy)
    };
    let ghosts: Vec<_> = components(&differs, ww, wh)
        .into_iter()
        .filter(|c| {
            distance(&c.rect, at) <= GHOST_REACH_DIAMETERS * d && distance(&c.rect, ball) > 0.0
        })
        .collect();
    let count: usize = ghosts.iter().map(|c| c.count).sum();
    let disc = std::f64::consts::PI * d * d / 4.0;
    if (count as f64) < LEAST_OF_THE_BALL * disc
        || count as f64 > MOST_OF_THE_WINDOW * (ww * wh) as f64
    {
        return None;
    }
    let mut out = bg.clone();
    for g in &ghosts {
        let r = g.rect.grow(EDGE_PX, ww, wh);
        for y in r.y0..r.y1 {
            for x in r.x0..r.x1 {
                if near_a_difference(&differs, ww, wh, x, y) {
                    let i = 3 * ((win.y0 + y) * w + win.x0 + x);
                    out.bgr[i..i + 3].copy_from_slice(&clean[i..i + 3]);
                }
            }
        }
    }
    Some(out)
}

/// Whether a pixel within [`EDGE_PX`] of (x, y) is marked in `mask`.
fn near_a_difference(mask: &[bool], w: usize, h: usize, x: usize, y: usize) -> bool {
    let (x0, y0) = (x.saturating_sub(EDGE_PX), y.saturating_sub(EDGE_PX));
    let (x1, y1) = ((x + EDGE_PX + 1).min(w), (y + EDGE_PX + 1).min(h));
    (y0..y1).any(|yy| (x0..x1).any(|xx| mask[yy * w + xx]))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A grey wall of `w` × `h` with a disc of `colour` at `at`, radius `r`.
    fn wall_with_disc(w: usize, h: usize, at: (f64, f64), r: f64, colour: [u8; 3]) -> Vec<u8> {
        let mut bgr = vec![120u8; 3 * w * h];
        for y in 0..h {
            for x in 0..w {
                if (x as f64 + 0.5 - at.0).hypot(y as f64 + 0.5 - at.1) < r {
                    bgr[3 * (y * w + x)..3 * (y * w + x) + 3].copy_from_slice(&colour);
                }
            }
        }
        bgr
    }

    fn background(bgr: Vec<u8>, w: usize, h: usize) -> Background {
        Background {
            bgr,
            width: w,
            height: h,
            noise: 1.0,
        }
    }

    #[test]
    fn the_ghost_where_the_ball_was_let_go_is_relearnt_and_nothing_else() {
        let (w, h) = (120, 90);
        let orange = [20, 120, 240];
        // The background holds the ball at (40, 30) and a box the colour of the ball far off,
        // at rest all clip long; the clean frame has the ball fallen to (40, 70).
        let mut start = wall_with_disc(w, h, (40.0, 30.0), 8.0, orange);
        let box_at = |bgr: &mut Vec<u8>| {
            for y in 10..20 {
                for x in 95..110 {
                    bgr[3 * (y * w + x)..3 * (y * w + x) + 3].copy_from_slice(&orange);
                }
            }
        };
        box_at(&mut start);
        let mut clean = wall_with_disc(w, h, (40.0, 70.0), 8.0, orange);
        box_at(&mut clean);
        let bg = background(start, w, h);
        // The ball is 40 px from where it was let go, within the ghost's reach: its own
        // difference is no ghost.
        let clean = (clean.as_slice(), (40.0, 70.0));
        let out = without_ghost(&bg, clean, (40.0, 31.0), 16.0, 25).expect("a ghost");
        let px = |b: &Background, x: usize, y: usize| {
            let i = 3 * (y * w + x);
            [b.bgr[i], b.bgr[i + 1], b.bgr[i + 2]]
        };
        // The ghost is the wall now, the box is kept, and the ball where it fell is not learnt.
        assert_eq!(px(&out, 40, 30), [120; 3]);
        assert_eq!(px(&out, 100, 15), orange);
        assert_eq!(px(&out, 40, 70), [120; 3]);
        assert_eq!(out.bgr.chunks(3).filter(|p| p != &[120; 3]).count(), 150);
        // Nothing where the ball was let go: no ghost.
        assert!(without_ghost(&bg, clean, (80.0, 60.0), 10.0, 25).is_none());
        // A change of light over the whole frame is no ghost.
        let brighter: Vec<u8> = clean.0.iter().map(|b| b.saturating_add(40)).collect();
        assert!(without_ghost(&bg, (&brighter, (40.0, 70.0)), (40.0, 31.0), 16.0, 25).is_none());
    }
}
