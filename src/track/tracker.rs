//! The tracker: find the moving round object, learn its colour, then follow it in a window
//! around the position predicted from the recent track, falling back to the whole frame when it
//! is lost.
//!
//! - *Searching*: foreground blobs against the background model (so a static look-alike, part
//!   of the background, is never a candidate), kept when their coverage is shaped like a ball or
//!   a ball's blur streak ([`Moments::mask_likeness`]); candidates are linked frame to frame, and
//!   a chain of three that moves and keeps its size is the ball. Its colour is learnt then.
//! - *Tracking*: the coverage α of the learnt colour in a window around the prediction
//!   (quadratic extrapolation of the last three positions); the blob nearest the prediction with
//!   a consistent size is the ball, measured by its α moments to a fraction of a pixel.
//! - A frame without a confident detection is a gap: no position is ever invented.

use super::background::{move_bgr, move_rows, Background};
use super::blobs::{components, coverage, fg_diff, foreground_blobs, moments, Moments, Rect};
use super::pose::CameraPose;
use super::{Detection, FrameRows, Image};
use std::collections::VecDeque;

/// Tuning of the tracker.
#[derive(Debug, Clone)]
pub struct TrackerConfig {
    /// A colour the user gave (BGR), or None to learn it.
    pub color_bgr: Option<[f64; 3]>,
    /// An HSV range the user gave (OpenCV scale: H 0–180, S and V 0–255).
    pub hsv_range: Option<([f64; 3], [f64; 3])>,
    /// Least channel difference from the background that counts as foreground.
    pub min_fg_threshold: u8,
    /// Least |C − B| where coverage is read (grey levels).
    pub min_contrast: f64,
    /// Frames of misses before the whole frame is searched again.
    pub window_misses: usize,
}

impl Default for TrackerConfig {
    fn default() -> Self {
        TrackerConfig {
            color_bgr: None,
            hsv_range: None,
            min_fg_threshold: 25,
            min_contrast: 30.0,
            window_misses: 2,
        }
    }
}

/// Recent detections (of the eight kept) a followed object must have before its size is
/// compared over them…
const SIZE_SWING_DETECTIONS: usize = 6;

/// …and the most its largest may be of its smallest for it to be a ball.
const SIZE_SWING: f64 = 2.0;

/// Frames a let-go ball may take to clear its hand and be seen: where it was held is looked
/// for back along its first step over as many.
const RELEASE_FRAMES: usize = 4;

/// Frames a candidate must be followed, moving steadily, before it is taken for the ball.
const CHAIN: usize = 4;

#[derive(Debug, Clone, Copy)]
struct Candidate {
    index: usize,
    t: f64,
    m: Moments,
    color: [f64; 3],
}

#[derive(Debug, Clone, Copy)]
struct Point {
    t: f64,
    x: f64,
    y: f64,
    d: f64,
    /// The coverage seen (px²): the whole ball's where it is whole.
    area: f64,
}

/// A moving camera's background: the model in its own picture, and the pose the tracker's
/// background is moved to. Moving a whole 720p picture costs 3–4 ms, and a swaying camera moves
/// on every frame, while a followed ball needs only the rows of its window: the tracker's
/// background is made at the pose band by band, as the frame's rows are read.
#[derive(Debug, Clone)]
struct MovedBackground {
    model: Background,
    at: CameraPose,
    /// Which bands of [`MOVED_BAND_ROWS`] rows are made at `at`.
    made: Vec<bool>,
}

/// The rows of a band of the moved background.
const MOVED_BAND_ROWS: usize = 16;

impl MovedBackground {
    /// Moves the bands covering rows `y0..y1` of `bg` that are not made yet, a run of them at a
    /// time.
    fn make_rows(&mut self, bg: &mut Background, y0: usize, y1: usize) {
        let (w, h) = (self.model.width, self.model.height);
        let last = self.made.len().min(y1.div_ceil(MOVED_BAND_ROWS));
        let mut k = y0 / MOVED_BAND_ROWS;
        while k < last {
            if self.made[k] {
                k += 1;
                continue;
            }
            let start = k;
            while k < last && !self.made[k] {
                self.made[k] = true;
                k += 1;
            }
            let rows = start * MOVED_BAND_ROWS..(k * MOVED_BAND_ROWS).min(h);
            move_rows(&self.model.bgr, w, h, &self.at, rows, &mut bg.bgr);
        }
    }
}

/// The tracker's state across frames.
#[derive(Debug, Clone)]
pub struct Tracker {
    cfg: TrackerConfig,
    /// The background as the frame being processed should show it without the ball: the
    /// model itself, or, once the camera has moved, the model as the camera's pose shows it.
    bg: Background,
    /// Once the camera has moved: the model in its own picture, the pose `bg` shows it at, and
    /// which bands of `bg` are made at that pose.
    moved: Option<MovedBackground>,
    threshold: u8,
    color: Option<[f64; 3]>,
    /// Candidate chains while searching.
    chains: Vec<Vec<Candidate>>,
    recent: VecDeque<Point>,
    misses: usize,
    /// Search grid step for whole-frame searches (px).
    step: usize,
    /// Where and when the ball last moved by a quarter diameter.
    moved_at: (f64, f64),
    /// Until the ball is first found: each searched frame's foreground boxes, to tell afterwards
    /// whether something was in front of the background where the ball first moved (its hand).
    before_found: Option<Vec<(usize, Vec<Rect>)>>,
    /// The foreground boxes of the last frame searched, and its index.
    last_search: Option<(usize, Vec<Rect>)>,
    /// The frames the ball was held in, once it is found: the run of frames before its first
    /// detection with foreground where it first appeared.
    held: Vec<usize>,
    /// Where the ball was first seen free: its frame, centre (px) and diameter (px).
    first_seen: Option<(usize, (f64, f64), f64)>,
    /// Length of the last measured blur streak (px).
    last_streak: f64,
    /// The index of the last frame processed.
    last_index: Option<usize>,
    moved_t: f64,
    /// When the background was last brought up to date (s).
    bg_updated_t: Option<f64>,
    /// Detections in a row since the last miss or acquisition, and where the run started (px).
    run_len: usize,
    run_start: Option<(f64, f64)>,
    /// The track has flown: a run of [`CONFIRMING_RUN`] detections that ends
    /// [`CONFIRMING_TRAVEL`] diameters from where it started.
    confirmed: bool,
}

/// A track is the ball's once it has flown: this many detections in a row, the last at least
/// this many diameters from the first. A part of a hand swaying with the ball it holds goes to
/// and fro about where it was; a free ball goes somewhere. Until then a loss of the track is
/// given up soon and its learnt colour forgotten: a fragment of the hand would blind the tracker
/// to the ball with its colour.
const CONFIRMING_RUN: usize = 15;
const CONFIRMING_TRAVEL: f64 = 2.0;

/// The background follows slow changes of the scene (a camera's auto-exposure, daylight) every
/// this many seconds: each pixel that is not foreground, and not near the ball's recent path,
/// moves half-way to the current frame.
pub const BACKGROUND_REFRESH_S: f64 = 0.5;

/// A change of the camera's shift under this (px) along each axis, and of its roll under this at
/// the frame's corners, leaves the moved background as it is: an
/// edge of 100 levels a pixel is then off by under 5 levels, well inside the foreground's
/// threshold.
const MOVED_BY_PX: f64 = 0.05;

/// BGR → HSV on OpenCV's scale (H 0–180).
pub fn bgr_to_hsv(c: [f64; 3]) -> [f64; 3] {
    let (b, g, r) = (c[0] / 255.0, c[1] / 255.0, c[2] / 255.0);
    let max = r.max(g).max(b);
    let min = r.min(g).min(b);
    let d = max - min;
    let h = if d == 0.0 {
        0.0
    } else if max == r {
        60.0 * (((g - b) / d).rem_euclid(6.0))
    } else if max == g {
        60.0 * ((b - r) / d + 2.0)
    } else {
        60.0 * ((r - g) / d + 4.0)
    };
    let s = if max == 0.0 { 0.0 } else { d / max };
    [h / 2.0, s * 255.0, max * 255.0]
}

fn hsv_in(hsv: [f64; 3], lo: [f64; 3], hi: [f64; 3]) -> bool {
    let h_ok = if lo[0] <= hi[0] {
        hsv[0] >= lo[0] && hsv[0] <= hi[0]
    } else {
        hsv[0] >= lo[0] || hsv[0] <= hi[0]
    };
    h_ok && hsv[1] >= lo[1] && hsv[1] <= hi[1] && hsv[2] >= lo[2] && hsv[2] <= hi[2]
}

impl Tracker {
    pub fn new(bg: Background, cfg: TrackerConfig) -> Self {
        let threshold = ((4.0 * bg.noise + 12.0).round() as u8).max(cfg.min_fg_threshold);
        let step = (bg.width / 640).max(1);
        Tracker {
            color: cfg.color_bgr,
            cfg,
            threshold,
            chains: Vec::new(),
            recent: VecDeque::new(),
            misses: 0,
            step,
            bg,
            moved: None,
            moved_at: (f64::NAN, f64::NAN),
            last_streak: 0.0,
            last_index: None,
            run_len: 0,
            run_start: None,
            confirmed: false,
            moved_t: 0.0,
            bg_updated_t: None,
            before_found: Some(Vec::new()),
            last_search: None,
            held: Vec::new(),
            first_seen: None,
        }
    }

    /// The frames before the ball was first found in which it was held: where it first
    /// appeared, something stood in front of the background (the hand) in each of them.
    pub fn held_frames(&self) -> &[usize] {
        &self.held
    }

    /// The frames before the ball's first detection (the first of `chain`, the candidates it
    /// was found by) in which it was held: from the earliest of the run of searched frames
    /// before it in which a foreground box reaches within a diameter of where it appeared or
    /// of where it was over the [`RELEASE_FRAMES`] before (frames between them were spent
    /// following something else there, a part of the hand; a tossed ball is seen a diameter or
    /// two from the hand). None when what stood there is ball-sized in every frame of the run:
    /// that is the ball alone, at rest or in flight, seen late (a drop from rest at the clip's
    /// start, a clip started mid-flight), and no hand held it. Until a track confirms the ball,
    /// a later acquisition says again.
    fn mark_held(&mut self, chain: &[Candidate]) {
        let Some(seen) = self.before_found.as_ref() else {
            return;
        };
        let [c0, c1, ..] = chain else {
            return;
        };
        let (first, at, d) = (c0.index, (c0.m.cx, c0.m.cy), c0.m.diameter);
        self.first_seen = Some((first, at, d));
        // Where the ball was over the frames it took to clear the hand: back along its first
        // step from where it was first seen.
        let frames = c1.index.saturating_sub(first).max(1) as f64;
        let step = ((c1.m.cx - at.0) / frames, (c1.m.cy - at.1) / frames);
        let path: Vec<(f64, f64)> = (0..=RELEASE_FRAMES)
            .map(|k| (at.0 - k as f64 * step.0, at.1 - k as f64 * step.1))
            .collect();
        let within = |r: &Rect, p: (f64, f64), reach: f64| {
            let dx = (r.x0 as f64 - p.0).max(p.0 - r.x1 as f64).max(0.0);
            let dy = (r.y0 as f64 - p.1).max(p.1 - r.y1 as f64).max(0.0);
            dx.hypot(dy) <= reach
        };
        let near = |r: &&Rect| path.iter().any(|p| within(r, *p, d));
        let run: Vec<&(usize, Vec<Rect>)> = seen
            .iter()
            .rev()
            .filter(|(index, _)| *index < first)
            .take_while(|(_, boxes)| boxes.iter().any(|r| near(&r)))
            .collect();
        // Ball-sized: as wide as the ball across the motion, and longer along it by its blur
        // streak, a frame's step at most (with the grid's cells about it).
        let ball_sized = |r: &&Rect| {
            let (short, long) = (r.width().min(r.height()), r.width().max(r.height()));
            let cells = 2.0 * self.step as f64;
            short as f64 <= 1.5 * d + cells && long as f64 <= 1.5 * d + step.0.hypot(step.1) + cells
        };
        let alone = run
            .iter()
            .all(|(_, boxes)| boxes.iter().filter(near).all(|r| ball_sized(&r)));
        let start = run.last().map(|(index, _)| *index).filter(|_| !alone);
        // A frame or two before the ball moved is no hand's hold (a clip started at the release).
        self.held = start
            .filter(|&s| first - s >= 3)
            .map_or_else(Vec::new, |s| (s..first).collect());
    }

    /// Where the ball was first seen free, once found: its frame, centre (px, in the frame's
    /// picture) and diameter (px).
    pub fn first_seen(&self) -> Option<(usize, (f64, f64), f64)> {
        self.first_seen
    }

    /// Whether the track has flown (the ball is found, not a part of what held it).
    pub fn has_flown(&self) -> bool {
        self.confirmed
    }

    /// The least channel difference from the background that counts as foreground.
    pub fn foreground_threshold(&self) -> u8 {
        self.threshold
    }

    /// The learnt (or given) colour of the ball, BGR.
    pub fn color(&self) -> Option<[f64; 3]> {
        self.color
    }

    /// The background model, in its own picture (not moved by the camera).
    pub fn background(&self) -> &Background {
        self.moved.as_ref().map_or(&self.bg, |m| &m.model)
    }

    /// Where the camera has put the next frame's picture against the background's (its shift
    /// and roll), when that is known: the frame is then compared with the background as the
    /// camera shows it. Unknown, the last pose holds.
    pub fn set_camera_pose(&mut self, pose: Option<CameraPose>) {
        let Some(pose) = pose else {
            return;
        };
        let still = CameraPose::still(self.bg.width, self.bg.height);
        let at = self.moved.as_ref().map_or(still, |m| m.at);
        let corner = still.cx.hypot(still.cy);
        if (pose.dx - at.dx).abs() < MOVED_BY_PX
            && (pose.dy - at.dy).abs() < MOVED_BY_PX
            && (pose.roll - at.roll).abs() * corner < MOVED_BY_PX
        {
            return;
        }
        let bands = self.bg.height.div_ceil(MOVED_BAND_ROWS);
        let moved = self.moved.get_or_insert_with(|| MovedBackground {
            model: self.bg.clone(),
            at: still,
            made: vec![false; bands],
        });
        moved.at = pose;
        moved.made.fill(false);
    }

    /// Rows `y0..y1` of `frame`, with the background's rows made at the camera's pose: every
    /// row the tracker compares with the background it reads through here.
    fn rows<'f>(&mut self, frame: &'f mut dyn FrameRows, y0: usize, y1: usize) -> Image<'f> {
        if let Some(m) = self.moved.as_mut() {
            m.make_rows(&mut self.bg, y0, y1);
        }
        frame.rows(y0, y1)
    }

    /// The median of `of` over the recent detections.
    fn recent_median(&self, of: impl Fn(&Point) -> f64) -> Option<f64> {
        let mut v: Vec<f64> = self.recent.iter().map(of).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(|a, b| a.total_cmp(b));
        Some(v[v.len() / 2])
    }

    /// The median coverage of the recent detections (px²).
    fn typical_area(&self) -> Option<f64> {
        self.recent_median(|p| p.area)
    }

    fn typical_diameter(&self) -> Option<f64> {
        self.recent_median(|p| p.d)
    }

    fn predict(&self, t: f64) -> Option<(f64, f64, f64)> {
        let n = self.recent.len();
        let last = *self.recent.back()?;
        if n == 1 {
            return Some((last.x, last.y, 0.0));
        }
        let p1 = self.recent[n - 2];
        let step = ((last.x - p1.x).powi(2) + (last.y - p1.y).powi(2)).sqrt();
        if n >= 3 {
            // Quadratic through the last three points (Lagrange in time).
            let p0 = self.recent[n - 3];
            let (t0, t1, t2) = (p0.t, p1.t, last.t);
            if t0 < t1 && t1 < t2 {
                let l0 = (t - t1) * (t - t2) / ((t0 - t1) * (t0 - t2));
                let l1 = (t - t0) * (t - t2) / ((t1 - t0) * (t1 - t2));
                let l2 = (t - t0) * (t - t1) / ((t2 - t0) * (t2 - t1));
                return Some((
                    l0 * p0.x + l1 * p1.x + l2 * last.x,
                    l0 * p0.y + l1 * p1.y + l2 * last.y,
                    step,
                ));
            }
        }
        let k = if last.t > p1.t {
            (t - last.t) / (last.t - p1.t)
        } else {
            1.0
        };
        Some((
            last.x + k * (last.x - p1.x),
            last.y + k * (last.y - p1.y),
            step,
        ))
    }

    /// Binary-foreground moments of a blob (used before the colour is known).
    fn fg_moments(&self, img: &Image<'_>, rect: Rect) -> Option<(Moments, [f64; 3])> {
        let thr = self.threshold;
        let m = moments(rect, |x, y| {
            if fg_diff(img, &self.bg, x, y) > thr {
                1.0
            } else {
                0.0
            }
        })?;
        // The colour of the core: pixels that differ most from the background.
        let mut maxd = 0u8;
        for y in rect.y0..rect.y1 {
            for x in rect.x0..rect.x1 {
                maxd = maxd.max(fg_diff(img, &self.bg, x, y));
            }
        }
        let core = (maxd as f64 * 0.7) as u8;
        let (mut sum, mut n) = ([0.0; 3], 0.0);
        for y in rect.y0..rect.y1 {
            for x in rect.x0..rect.x1 {
                if fg_diff(img, &self.bg, x, y) >= core.max(thr) {
                    let p = img.px(x, y);
                    for k in 0..3 {
                        sum[k] += p[k] as f64;
                    }
                    n += 1.0;
                }
            }
        }
        if n == 0.0 {
            return None;
        }
        Some((m, [sum[0] / n, sum[1] / n, sum[2] / n]))
    }

    fn plausible(m: &Moments, likeness: f64) -> bool {
        m.diameter >= 1.5
            && m.area >= 2.5
            && (0.55..=1.6).contains(&likeness)
            && m.streak <= 10.0 * m.diameter
    }

    fn color_allowed(&self, c: [f64; 3]) -> bool {
        match self.cfg.hsv_range {
            Some((lo, hi)) => hsv_in(bgr_to_hsv(c), lo, hi),
            None => true,
        }
    }

    /// Measures the ball by its coverage in `rect`, keeping the connected blob (α above a seed level)
    /// nearest
    /// to (px, py) whose size is consistent with `d_expected`.
    fn measure_in(
        &self,
        img: &Image<'_>,
        rect: Rect,
        color: [f64; 3],
        near: (f64, f64),
        d_expected: Option<f64>,
    ) -> Option<(Moments, f64)> {
        // A fast ball in a long exposure spreads its coverage over its streak, α ≈ d/(d + L):
        // seed the blob at half the coverage expected from the last streak.
        let seed = match d_expected {
            Some(d) => (0.5 * d / (d + self.last_streak)).clamp(0.06, 0.3),
            None => 0.3,
        };
        let (w, h) = (rect.width(), rect.height());
        let mut alpha = vec![0.0f64; w * h];
        let mut mask = vec![false; w * h];
        for y in 0..h {
            for x in 0..w {
                let (gx, gy) = (rect.x0 + x, rect.y0 + y);
                if fg_diff(img, &self.bg, gx, gy) <= self.threshold / 2 {
                    continue;
                }
                if let Some(a) = coverage(img, &self.bg, color, gx, gy, self.cfg.min_contrast) {
                    alpha[y * w + x] = a;
                    mask[y * w + x] = a > seed;
                }
            }
        }
        let comps = components(&mask, w, h);
        let mut best: Option<(Moments, f64, f64)> = None;
        for c in comps {
            // The blob's coverage including its soft edge: α > 0.08 within 2 px of it.
            let r = Rect {
                x0: c.rect.x0.saturating_sub(2),
                y0: c.rect.y0.saturating_sub(2),
                x1: (c.rect.x1 + 2).min(w),
                y1: (c.rect.y1 + 2).min(h),
            };
            let Some(m) = moments(r, |x, y| {
                let a = alpha[y * w + x];
                if a > seed / 4.0 {
                    a
                } else {
                    0.0
                }
            }) else {
                continue;
            };
            let m = Moments {
                cx: m.cx + rect.x0 as f64,
                cy: m.cy + rect.y0 as f64,
                ..m
            };
            if !Self::plausible(&m, m.coverage_likeness()) {
                continue;
            }
            let size_ok = d_expected.map_or(1.0, |d| {
                let q = m.diameter / d;
                if (0.6..=1.6).contains(&q) {
                    1.0 - (q.ln().abs() / 0.47).min(1.0) * 0.5
                } else {
                    0.0
                }
            });
            if size_ok == 0.0 {
                continue;
            }
            let dist = ((m.cx - near.0).powi(2) + (m.cy - near.1).powi(2)).sqrt();
            let shape = 1.0 - ((m.coverage_likeness() - 1.0).abs() / 0.6).min(1.0) * 0.5;
            let score = size_ok * shape;
            if best.as_ref().is_none_or(|b| dist < b.2) {
                best = Some((m, score, dist));
            }
        }
        best.map(|(m, s, _)| (m, s))
    }

    /// Processes one frame. Returns the detections it makes: for this frame, and for up to two
    /// earlier frames when this frame confirms the ball (their index, detection). Only the rows
    /// the tracker looks at are asked of `frame` (a window while the ball is followed).
    pub fn process(
        &mut self,
        index: usize,
        t: f64,
        frame: &mut dyn FrameRows,
    ) -> Vec<(usize, Detection)> {
        if frame.size() != (self.bg.width, self.bg.height) {
            return Vec::new();
        }
        let out = match self.color {
            Some(color) if !self.recent.is_empty() => self.track(index, t, frame, color),
            _ if frame.still() && self.searched_last() => {
                self.nothing_moved(index);
                Vec::new()
            }
            _ => self.search(index, t, frame),
        };
        self.last_index = Some(index);
        self.refresh_background(t, frame);
        out
    }

    /// Moves the background toward `img` where nothing is in front of it: pixels under the
    /// foreground threshold, away from the ball's recent positions, by half of their difference
    /// beyond twice the noise level. A static scene is left as it is (its differences are noise);
    /// a slow change of light is followed before it crosses the foreground threshold. The ball at
    /// rest is foreground and stays out.
    fn refresh_background(&mut self, t: f64, frame: &mut dyn FrameRows) {
        match self.bg_updated_t {
            None => {
                self.bg_updated_t = Some(t);
                return;
            }
            Some(last) if t - last < BACKGROUND_REFRESH_S => return,
            _ => {}
        }
        self.bg_updated_t = Some(t);
        let img = frame.rows(0, self.bg.height);
        let d = self.typical_diameter().unwrap_or(0.0);
        let keep_out = (2.0 * d + self.last_streak).max(8.0);
        let deadband = ((2.0 * self.bg.noise).ceil() + 1.0).min(255.0) as u8;
        match self.moved.as_mut() {
            None => {
                let near_ball: Vec<(f64, f64)> = self.recent.iter().map(|p| (p.x, p.y)).collect();
                self.bg
                    .follow(img.bgr, self.threshold, deadband, &near_ball, keep_out);
            }
            Some(MovedBackground { model, at, made }) => {
                // The frame is taken back to the model's picture and followed there; the bands
                // are made again from the model as they are read.
                let pose = *at;
                let mut back = vec![0u8; img.bgr.len()];
                move_bgr(img.bgr, img.width, img.height, &pose.inverse(), &mut back);
                let near_ball: Vec<(f64, f64)> = self
                    .recent
                    .iter()
                    .map(|p| pose.to_background((p.x, p.y)))
                    .collect();
                model.follow(&back, self.threshold, deadband, &near_ball, keep_out);
                made.fill(false);
            }
        }
    }

    /// True when the ball has not moved by a quarter of its diameter for half a second: a static
    /// object followed by mistake, or the ball come to rest (an apex lasts far less).
    fn stalled(&self) -> bool {
        let Some(last) = self.recent.back() else {
            return false;
        };
        last.t - self.moved_t > 0.5
    }

    /// Whether what is followed changed size by more than [`SIZE_SWING`] over the recent
    /// detections: a ball's image keeps its size (the diameter is the coverage's short axis,
    /// which motion blur does not widen); bits of one between fingers, or of a hand, do not.
    fn size_swings(&self) -> bool {
        if self.recent.len() < SIZE_SWING_DETECTIONS {
            return false;
        }
        let (lo, hi) = self
            .recent
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(lo, hi), p| {
                (lo.min(p.d), hi.max(p.d))
            });
        hi > SIZE_SWING * lo
    }

    /// Drops a track of something that is not the ball: its having flown, and with it (in
    /// [`Self::lose_track`]) its colour unless given, so that the ball is searched for afresh
    /// and its hold is told again.
    fn forget_what_was_followed(&mut self) {
        self.confirmed = false;
        self.before_found.get_or_insert_with(Vec::new);
        self.lose_track();
    }

    fn accept(&mut self, t: f64, m: &Moments) {
        let start = *self.run_start.get_or_insert((m.cx, m.cy));
        self.last_streak = m.streak;
        let d = self.typical_diameter().unwrap_or(m.diameter).max(2.0);
        if (m.cx - self.moved_at.0).hypot(m.cy - self.moved_at.1) > 0.25 * d
            || self.recent.is_empty()
        {
            self.moved_at = (m.cx, m.cy);
            self.moved_t = t;
        }
        self.recent.push_back(Point {
            t,
            x: m.cx,
            y: m.cy,
            d: m.diameter,
            area: m.area,
        });
        if self.recent.len() > 8 {
            self.recent.pop_front();
        }
        self.misses = 0;
        self.run_len += 1;
        let d = self.typical_diameter().unwrap_or(m.diameter).max(2.0);
        if !self.confirmed
            && self.run_len >= CONFIRMING_RUN
            && (m.cx - start.0).hypot(m.cy - start.1) >= CONFIRMING_TRAVEL * d
        {
            // The ball has flown: what held it is settled.
            self.confirmed = true;
            self.before_found = None;
        }
    }

    /// A fresh track: nothing of the last one's run counts.
    fn start_run(&mut self) {
        self.run_len = 0;
        self.run_start = None;
        self.confirmed = false;
    }

    /// `m` with its centre from the area seen when the ball is cut by the frame's edge (its
    /// diameter the track's typical one), and whether it is.
    fn recentred(&self, m: Moments, (w, h): (usize, usize)) -> (Moments, bool) {
        let (Some(d), Some(whole)) = (self.typical_diameter(), self.typical_area()) else {
            return (m, false);
        };
        let seen = super::edge::Seen {
            moments: m,
            whole_area: whole,
        };
        match super::edge::recentre(&seen, d, self.last_streak, w, h) {
            Some(((cx, cy), _)) => (
                Moments {
                    cx,
                    cy,
                    diameter: d,
                    mass_diameter: d,
                    streak: self.last_streak,
                    area: whole,
                },
                true,
            ),
            None => (m, false),
        }
    }

    /// The track is lost: search afresh, and forget a learnt colour no flight confirmed.
    fn lose_track(&mut self) {
        self.recent.clear();
        self.chains.clear();
        if !self.confirmed && self.cfg.color_bgr.is_none() {
            self.color = None;
        }
        self.start_run();
    }

    fn track(
        &mut self,
        index: usize,
        t: f64,
        frame: &mut dyn FrameRows,
        color: [f64; 3],
    ) -> Vec<(usize, Detection)> {
        let d = self.typical_diameter().unwrap_or(10.0);
        let (px, py, step) = self.predict(t).unwrap_or((0.0, 0.0, 0.0));
        let r = 1.5 * d + 2.0 * step * (1 + self.misses) as f64 + 6.0;
        let (w, h) = frame.size();
        let found = Rect::around(px, py, r, w, h)
            .and_then(|rect| {
                let img = self.rows(frame, rect.y0, rect.y1);
                self.measure_in(&img, rect, color, (px, py), Some(d))
            })
            .or_else(|| {
                // Lost in the window: the whole frame, by colour and motion.
                if self.misses + 1 < self.cfg.window_misses {
                    return None;
                }
                let img = self.rows(frame, 0, h);
                self.search_by_color(&img, color, (px, py), d)
            });
        match found {
            Some((m, score)) => {
                let (m, cut) = self.recentred(m, (w, h));
                self.accept(t, &m);
                if self.stalled() {
                    // Followed something that has stopped for eight frames: a static object, or
                    // the ball come to rest; either way no flight to measure. Search afresh.
                    self.lose_track();
                    return Vec::new();
                }
                if self.size_swings() {
                    self.forget_what_was_followed();
                    return Vec::new();
                }
                vec![(
                    index,
                    Detection {
                        edge_cut: cut,
                        ..detection(&m, score)
                    },
                )]
            }
            None => {
                self.misses += 1;
                self.run_len = 0;
                self.run_start = None;
                // A confirmed ball is waited for through a long occlusion; an unconfirmed track
                // is given up soon, so that a ball that has just left the hand is searched for.
                let patience = if self.confirmed {
                    30
                } else {
                    self.cfg.window_misses + 3
                };
                if self.misses > patience {
                    self.lose_track();
                }
                Vec::new()
            }
        }
    }

    fn search_by_color(
        &self,
        img: &Image<'_>,
        color: [f64; 3],
        near: (f64, f64),
        d: f64,
    ) -> Option<(Moments, f64)> {
        let step = ((d / 3.0).floor() as usize).clamp(1, self.step.max(1) * 2);
        foreground_blobs(img, &self.bg, step, self.threshold)
            .into_iter()
            .filter(|c| c.rect.width() < img.width / 3 && c.rect.height() < img.height / 3)
            .filter_map(|c| {
                let rect = c.rect.grow(step + 3, img.width, img.height);
                self.measure_in(img, rect, color, near, Some(d))
            })
            .min_by(|a, b| {
                let da = (a.0.cx - near.0).powi(2) + (a.0.cy - near.1).powi(2);
                let db = (b.0.cx - near.0).powi(2) + (b.0.cy - near.1).powi(2);
                da.total_cmp(&db)
            })
    }

    /// Whether the last frame processed was searched (its foreground boxes are known).
    fn searched_last(&self) -> bool {
        matches!((&self.last_search, self.last_index), (Some((i, _)), Some(last)) if *i == last)
    }

    /// A frame in which nothing moved since the last one searched: its foreground is that
    /// frame's, and nothing in it moves, so no chain of candidates can show a flight (each
    /// needs steady displacements). The search is not run again: on a clip whose ball has come
    /// to rest it was most of the time spent on every later frame.
    fn nothing_moved(&mut self, index: usize) {
        self.chains.clear();
        if let Some((_, boxes)) = &self.last_search {
            let boxes = boxes.clone();
            self.note_foreground(index, &boxes);
            self.last_search = Some((index, boxes));
        }
    }

    /// Keeps a searched frame's foreground boxes until the ball is first found.
    fn note_foreground(&mut self, index: usize, boxes: &[Rect]) {
        if let Some(seen) = self.before_found.as_mut() {
            // A minute at 240 fps at most: a clip longer than that before the ball moves is no
            // hand-held start.
            if seen.len() < 14_400 {
                seen.push((index, boxes.to_vec()));
            }
        }
    }

    /// The frame with its grid's rows made for a search: those rows alone against a still
    /// background, every row (and the moved background's) when the camera moves.
    fn grid<'f>(&mut self, frame: &'f mut dyn FrameRows) -> Image<'f> {
        if self.moved.is_some() {
            let h = self.bg.height;
            return self.rows(frame, 0, h);
        }
        frame.grid_rows(self.step)
    }

    fn search(
        &mut self,
        index: usize,
        t: f64,
        frame: &mut dyn FrameRows,
    ) -> Vec<(usize, Detection)> {
        let (width, height) = frame.size();
        let blobs = {
            let img = self.grid(frame);
            foreground_blobs(&img, &self.bg, self.step, self.threshold)
        };
        let boxes: Vec<Rect> = blobs.iter().map(|c| c.rect).collect();
        self.note_foreground(index, &boxes);
        self.last_search = Some((index, boxes));
        let mut cands: Vec<Candidate> = Vec::new();
        // A blob cut by the frame's edge (a hand coming in, a ball half out) is no candidate yet.
        let edge = self.step + 1;
        let inside = |c: &&super::blobs::Component| {
            c.rect.x0 > edge
                && c.rect.y0 > edge
                && c.rect.x1 + edge < width
                && c.rect.y1 + edge < height
        };
        for c in blobs
            .iter()
            .filter(|c| c.rect.width() < width / 3 && c.rect.height() < height / 3)
            .filter(inside)
        {
            let rect = c.rect.grow(self.step + 2, width, height);
            let img = self.rows(frame, rect.y0, rect.y1);
            if let Some((m, color)) = self.fg_moments(&img, rect) {
                let likeness = m.mask_likeness();
                // Stricter than when following: no thin streaks (the edges of a shaking scene)
                // and no ragged shapes (a hand) start a track.
                let acquirable = (0.6..=1.45).contains(&likeness)
                    && m.streak <= 4.0 * m.diameter
                    && m.diameter >= 2.0;
                if Self::plausible(&m, likeness) && acquirable && self.color_allowed(color) {
                    cands.push(Candidate { index, t, m, color });
                }
            }
        }
        // Link to the chains of the last frame.
        let mut next: Vec<Vec<Candidate>> = Vec::new();
        for c in cands {
            let mut best: Option<(usize, f64)> = None;
            for (k, ch) in self.chains.iter().enumerate() {
                let last = ch.last().expect("chains are never empty");
                // Linked to the last frame processed (duplicates are not fed to the tracker).
                if Some(last.index) != self.last_index {
                    continue;
                }
                let q = c.m.diameter / last.m.diameter;
                let dist = ((c.m.cx - last.m.cx).powi(2) + (c.m.cy - last.m.cy).powi(2)).sqrt();
                if (0.6..=1.6).contains(&q)
                    && dist < 4.0 * last.m.diameter + 0.08 * width as f64
                    && best.is_none_or(|b| dist < b.1)
                {
                    best = Some((k, dist));
                }
            }
            let mut ch = best.map_or_else(Vec::new, |(k, _)| self.chains[k].clone());
            ch.push(c);
            if ch.len() > CHAIN {
                ch.remove(0);
            }
            next.push(ch);
        }
        self.chains = next;
        // A chain of CHAIN candidates is the ball if it really moves, and steadily: the flicker of a static edge, or an edge of a
        // shaking scene, jitters or hops; a thrown ball's successive displacements nearly agree,
        // and its size holds.
        let ball = self
            .chains
            .iter()
            .filter(|ch| ch.len() == CHAIN)
            .filter(|ch| {
                let moves: Vec<(f64, f64)> = ch
                    .windows(2)
                    .map(|w| (w[1].m.cx - w[0].m.cx, w[1].m.cy - w[0].m.cy))
                    .collect();
                let norms: Vec<f64> = moves.iter().map(|d| d.0.hypot(d.1)).collect();
                let total: f64 = norms.iter().sum();
                let d_last = ch[CHAIN - 1].m.diameter;
                let steady = moves.windows(2).zip(norms.windows(2)).all(|(m, n)| {
                    (m[1].0 - m[0].0).hypot(m[1].1 - m[0].1) < 0.35 * n[0].max(n[1]) + 1.0
                });
                let (dmin, dmax) = ch.iter().fold((f64::MAX, 0.0f64), |(a, b), c| {
                    (a.min(c.m.diameter), b.max(c.m.diameter))
                });
                total > (0.25 * d_last).max(2.0) && steady && dmax < 1.5 * dmin
            })
            .max_by(|a, b| {
                let la = a
                    .iter()
                    .map(|c| (c.m.mask_likeness() - 1.0).abs())
                    .sum::<f64>();
                let lb = b
                    .iter()
                    .map(|c| (c.m.mask_likeness() - 1.0).abs())
                    .sum::<f64>();
                lb.total_cmp(&la)
            });
        let Some(ch) = ball.cloned() else {
            return Vec::new();
        };
        let c = ch[CHAIN - 1];
        let color = self.color.unwrap_or(c.color);
        self.color = Some(color);
        self.mark_held(&ch);
        self.recent.clear();
        self.start_run();
        let mut out = Vec::new();
        for cand in &ch {
            self.accept(cand.t, &cand.m);
            out.push((cand.index, detection(&cand.m, 0.5)));
        }
        // Re-measure this frame with the colour's coverage for sub-pixel accuracy.
        if let Some(rect) = Rect::around(c.m.cx, c.m.cy, 1.5 * c.m.diameter + 6.0, width, height) {
            let img = self.rows(frame, rect.y0, rect.y1);
            if let Some((m, s)) =
                self.measure_in(&img, rect, color, (c.m.cx, c.m.cy), Some(c.m.diameter))
            {
                if let Some(p) = self.recent.back_mut() {
                    *p = Point {
                        t: c.t,
                        x: m.cx,
                        y: m.cy,
                        d: m.diameter,
                        area: m.area,
                    };
                }
                if let Some(last) = out.last_mut() {
                    *last = (c.index, detection(&m, s));
                }
            }
        }
        out
    }
}

fn detection(m: &Moments, score: f64) -> Detection {
    Detection {
        x_px: m.cx,
        y_px: m.cy,
        // Both estimates of the diameter err upward, each under its own nuisance: the short-axis
        // spread grows with the codec's blur of the edges (chroma is stored at half resolution),
        // the coverage mass with the sensor noise it sums. The smaller is the better one.
        diameter_px: m.diameter.min(m.mass_diameter),
        score: score.clamp(0.0, 1.0),
        streak_px: m.streak,
        edge_cut: false,
    }
}
