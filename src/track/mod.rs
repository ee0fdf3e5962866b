//! Ball tracking (pure): one frame and a background model in, at most one ball detection out.
//!
//! - [`background`]: the per-pixel median of frames sampled over the start of the clip;
//! - [`blobs`]: foreground blobs, and sub-pixel moments of a blob's coverage;
//! - [`camera`]: a hand-held camera's motion, from the background's texture;
//! - [`tracker`]: acquisition of the moving round object, its colour, and windowed tracking;
//! - [`edge`]: a ball cut by the frame's edge, centred from the area seen;
//! - [`ghost`]: the background re-learnt where a held ball and its hand left it;
//! - [`clean`]: what a track looks like to a user (gaps, rows).
//!
//! No OpenCV type appears here: frames are BGR byte slices, so the tracking is tested on images
//! made in memory.

pub mod arcs;
pub mod background;
pub mod blobs;
pub mod camera;
pub mod clean;
pub mod edge;
pub mod ghost;
pub mod pose;
pub mod synth;
pub mod tracker;

/// A BGR frame, 8 bits per channel, rows of `width * 3` bytes.
#[derive(Debug, Clone, Copy)]
pub struct Image<'a> {
    pub bgr: &'a [u8],
    pub width: usize,
    pub height: usize,
}

impl<'a> Image<'a> {
    pub fn new(bgr: &'a [u8], width: usize, height: usize) -> Option<Self> {
        (bgr.len() == width * height * 3 && width > 0 && height > 0).then_some(Image {
            bgr,
            width,
            height,
        })
    }

    #[inline]
    pub fn px(&self, x: usize, y: usize) -> [u8; 3] {
        let i = 3 * (y * self.width + x);
        [self.bgr[i], self.bgr[i + 1], self.bgr[i + 2]]
    }
}

/// A frame whose BGR rows may be made only when asked for (a decoded frame converted where the
/// tracker looks). The returned image has the whole frame's size; rows `y0..y1` are valid in it.
pub trait FrameRows {
    /// (width, height) in pixels.
    fn size(&self) -> (usize, usize);
    /// The frame with at least rows `y0..y1` made.
    fn rows(&mut self, y0: usize, y1: usize) -> Image<'_>;
    /// The frame with at least the rows of a search's grid of `step` pixels made
    /// ([`blobs::grid_rows`]); every row unless the frame can make rows apart.
    fn grid_rows(&mut self, _step: usize) -> Image<'_> {
        let h = self.size().1;
        self.rows(0, h)
    }
    /// Whether nothing moved since the previous frame (the reader's measure of change; false
    /// when it does not know).
    fn still(&self) -> bool {
        false
    }
}

/// A frame made in memory has every row.
impl FrameRows for Image<'_> {
    fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }
    fn rows(&mut self, _y0: usize, _y1: usize) -> Image<'_> {
        *self
    }
}

/// One ball detection in pixels (image x right, y down).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Detection {
    /// Centre (px): the centroid of the ball's coverage, the centre of a motion-blur streak.
    pub x_px: f64,
    pub y_px: f64,
    /// Diameter (px), from the short axis of the coverage (a streak's width).
    pub diameter_px: f64,
    /// Confidence 0–1.
    pub score: f64,
    /// Length of the motion-blur streak along the motion (px; 0 when not measured): how far the
    /// ball moved during the exposure.
    pub streak_px: f64,
    /// The ball is cut by the frame's edge: its centre is found from the area seen and its
    /// diameter is the whole ball's ([`edge`]); it says nothing of the scale.
    pub edge_cut: bool,
}

/// Named ball colours for `--ball-color`, as HSV ranges on OpenCV's scale (H 0–180, S and V
/// 0–255); a range whose H wraps (lo > hi) goes through red.
pub const COLOR_PRESETS: [(&str, [f64; 3], [f64; 3]); 8] = [
    ("orange", [4.0, 110.0, 110.0], [25.0, 255.0, 255.0]),
    ("yellow", [20.0, 100.0, 120.0], [35.0, 255.0, 255.0]),
    ("yellow-green", [25.0, 70.0, 90.0], [50.0, 255.0, 255.0]),
    ("green", [45.0, 80.0, 50.0], [85.0, 255.0, 255.0]),
    ("blue", [95.0, 80.0, 50.0], [130.0, 255.0, 255.0]),
    ("red", [170.0, 110.0, 70.0], [6.0, 255.0, 255.0]),
    ("pink", [140.0, 50.0, 120.0], [172.0, 255.0, 255.0]),
    ("white", [0.0, 0.0, 165.0], [180.0, 70.0, 255.0]),
];

/// Parses `--ball-color`: a preset name or `H1,S1,V1:H2,S2,V2`.
pub fn parse_ball_color(s: &str) -> crate::Result<([f64; 3], [f64; 3])> {
    let bad = || {
        crate::Error::invalid(
            "ball-color",
            s,
            format!(
                "give a name ({}) or an HSV range H1,S1,V1:H2,S2,V2 with H in 0–180 and S, V in 0–255",
                COLOR_PRESETS.iter().map(|p| p.0).collect::<Vec<_>>().join(", ")
            ),
        )
    };
    if let Some(p) = COLOR_PRESETS.iter().find(|p| p.0 == s.to_ascii_lowercase()) {
        return Ok((p.1, p.2));
    }
    let (a, b) = s.split_once(':').ok_or_else(bad)?;
    let triple = |t: &str| -> crate::Result<[f64; 3]> {
        let v: Vec<f64> = t
            .split(',')
            .map(|x| x.trim().parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| bad())?;
        if v.len() != 3
            || !(0.0..=180.0).contains(&v[0])
            || !(0.0..=255.0).contains(&v[1])
            || !(0.0..=255.0).contains(&v[2])
        {
            return Err(bad());
        }
        Ok([v[0], v[1], v[2]])
    };
    Ok((triple(a)?, triple(b)?))
}
