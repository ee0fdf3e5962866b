//! Blobs and their sub-pixel moments.
//!
//! The ball's *coverage* α ∈ [0, 1] of a pixel is read against the background B: with the ball's
//! colour C, α = (P − B)·(C − B)/|C − B|², the fraction of the pixel that the ball covers (an
//! anti-aliased edge, or a motion-blurred streak, is a linear blend of C and B). The α-weighted
//! centroid is then the ball's centre to a fraction of a pixel, the centre of a blur streak, and
//! the α-weighted covariance gives the diameter from the short axis: a disk of diameter d has
//! variance d²/16 along any axis, and blurring along the motion leaves the variance across it
//! unchanged, so d = 4√λ_min.

use super::background::Background;
use super::Image;

/// A rectangle of pixels, `x0..x1` × `y0..y1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rect {
    pub x0: usize,
    pub y0: usize,
    pub x1: usize,
    pub y1: usize,
}

impl Rect {
    /// The square of half-size `r` around (cx, cy), clipped to the image.
    pub fn around(cx: f64, cy: f64, r: f64, w: usize, h: usize) -> Option<Rect> {
        let x0 = (cx - r).floor().max(0.0) as usize;
        let y0 = (cy - r).floor().max(0.0) as usize;
        let x1 = ((cx + r).ceil().max(0.0) as usize).min(w);
        let y1 = ((cy + r).ceil().max(0.0) as usize).min(h);
        (x1 > x0 && y1 > y0).then_some(Rect { x0, y0, x1, y1 })
    }

    pub fn width(&self) -> usize {
        self.x1 - self.x0
    }

    pub fn height(&self) -> usize {
        self.y1 - self.y0
    }

    pub fn grow(&self, m: usize, w: usize, h: usize) -> Rect {
        Rect {
            x0: self.x0.saturating_sub(m),
            y0: self.y0.saturating_sub(m),
            x1: (self.x1 + m).min(w),
            y1: (self.y1 + m).min(h),
        }
    }
}

/// Moments of a blob's coverage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Moments {
    /// Coverage area (px²).
    pub area: f64,
    pub cx: f64,
    pub cy: f64,
    /// Diameter from the short axis, 4√λ_min (px).
    pub diameter: f64,
    /// Length of the blur streak, √(12(λ_max − λ_min)) (px).
    pub streak: f64,
    /// Diameter from the coverage mass, 2√(area/π) (px): blurring, by motion or by a codec,
    /// spreads coverage without changing its mass.
    pub mass_diameter: f64,
}

impl Moments {
    /// For binary-mask moments: the area over that of a blurred disk's footprint (a stadium of
    /// this diameter and streak); 1 for a ball.
    pub fn mask_likeness(&self) -> f64 {
        let expected = std::f64::consts::PI * self.diameter * self.diameter / 4.0
            + self.streak * self.diameter;
        if expected > 0.0 {
            self.area / expected
        } else {
            0.0
        }
    }

    /// For coverage moments: the coverage mass over a disk's area. Motion blur spreads the mass
    /// without changing it, so this is 1 for a ball, sharp or blurred.
    pub fn coverage_likeness(&self) -> f64 {
        let disk = std::f64::consts::PI * self.diameter * self.diameter / 4.0;
        if disk > 0.0 {
            self.area / disk
        } else {
            0.0
        }
    }
}

/// Moments of the weights `alpha(x, y)` over `rect`, counting only pixels listed in `mask`
/// (a membership test), from which the centroid is at pixel centres (x + 0.5, y + 0.5).
pub fn moments(rect: Rect, mut alpha: impl FnMut(usize, usize) -> f64) -> Option<Moments> {
    let (mut m0, mut mx, mut my) = (0.0, 0.0, 0.0);
    let (mut mxx, mut myy, mut mxy) = (0.0, 0.0, 0.0);
    for y in rect.y0..rect.y1 {
        for x in rect.x0..rect.x1 {
            let a = alpha(x, y);
            if a <= 0.0 {
                continue;
            }
            let (fx, fy) = (x as f64 + 0.5, y as f64 + 0.5);
            m0 += a;
            mx += a * fx;
            my += a * fy;
            mxx += a * fx * fx;
            myy += a * fy * fy;
            mxy += a * fx * fy;
        }
    }
    if m0 <= 0.0 {
        return None;
    }
    let (cx, cy) = (mx / m0, my / m0);
    let sxx = (mxx / m0 - cx * cx).max(0.0);
    let syy = (myy / m0 - cy * cy).max(0.0);
    let sxy = mxy / m0 - cx * cy;
    let tr = sxx + syy;
    let det = sxx * syy - sxy * sxy;
    let disc = (tr * tr / 4.0 - det).max(0.0).sqrt();
    let (l1, l2) = (tr / 2.0 + disc, (tr / 2.0 - disc).max(0.0));
    Some(Moments {
        area: m0,
        cx,
        cy,
        diameter: 4.0 * l2.sqrt(),
        streak: (12.0 * (l1 - l2)).max(0.0).sqrt(),
        mass_diameter: 2.0 * (m0 / std::f64::consts::PI).sqrt(),
    })
}

/// The largest channel difference of a pixel from the background.
#[inline]
pub fn fg_diff(img: &Image<'_>, bg: &Background, x: usize, y: usize) -> u8 {
    let i = 3 * (y * img.width + x);
    let (p, b) = (&img.bgr[i..i + 3], &bg.bgr[i..i + 3]);
    p[0].abs_diff(b[0])
        .max(p[1].abs_diff(b[1]))
        .max(p[2].abs_diff(b[2]))
}

/// The coverage α of a pixel for a ball of colour `c` (BGR) against the background; None where
/// the background is too close to the ball's colour to tell (|C − B| below `min_contrast`).
///
/// α is the projection of I − B on C − B. A shadow or a change of light darkens or brightens the
/// background along B itself, and a ball darker than its background would take that for coverage;
/// so where the ball's colour differs from the background in more than brightness (the part of
/// C − B orthogonal to B is at least `min_contrast`), both are projected orthogonally to B first
/// and a shadow counts as nothing. A ball that differs only in brightness (white on grey) keeps
/// the plain projection.
#[inline]
pub fn coverage(
    img: &Image<'_>,
    bg: &Background,
    c: [f64; 3],
    x: usize,
    y: usize,
    min_contrast: f64,
) -> Option<f64> {
    let i = 3 * (y * img.width + x);
    let b = [0, 1, 2].map(|k| bg.bgr[i + k] as f64);
    let d = [0, 1, 2].map(|k| c[k] - b[k]);
    let e = [0, 1, 2].map(|k| img.bgr[i + k] as f64 - b[k]);
    let dot = |u: [f64; 3], v: [f64; 3]| u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
    let den = dot(d, d);
    if den < min_contrast * min_contrast {
        return None;
    }
    let bb = dot(b, b);
    if bb > 1.0 {
        let perp = |u: [f64; 3]| {
            let s = dot(u, b) / bb;
            [u[0] - s * b[0], u[1] - s * b[1], u[2] - s * b[2]]
        };
        let (dp, ep) = (perp(d), perp(e));
        let den_p = dot(dp, dp);
        if den_p >= min_contrast * min_contrast {
            return Some((dot(ep, dp) / den_p).clamp(0.0, 1.0));
        }
    }
    Some((dot(e, d) / den).clamp(0.0, 1.0))
}

/// A connected set of grid cells or pixels.
#[derive(Debug, Clone)]
pub struct Component {
    /// Bounding box in pixels.
    pub rect: Rect,
    /// Members (cells or pixels).
    pub count: usize,
}

/// Connected components (8-neighbour) of `mask` (row-major, `w` × `h`), as bounding boxes in
/// mask coordinates and member counts.
pub fn components(mask: &[bool], w: usize, h: usize) -> Vec<Component> {
    let mut seen = vec![false; mask.len()];
    let mut out = Vec::new();
    let mut stack = Vec::new();
    for start in 0..mask.len() {
        if !mask[start] || seen[start] {
            continue;
        }
        seen[start] = true;
        stack.push(start);
        let (mut x0, mut y0, mut x1, mut y1, mut count) = (usize::MAX, usize::MAX, 0, 0, 0);
        while let Some(i) = stack.pop() {
            let (x, y) = (i % w, i / w);
            count += 1;
            x0 = x0.min(x);
            y0 = y0.min(y);
            x1 = x1.max(x + 1);
            y1 = y1.max(y + 1);
            for dy in -1i64..=1 {
                for dx in -1i64..=1 {
                    let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                    if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                        continue;
                    }
                    let j = ny as usize * w + nx as usize;
                    if mask[j] && !seen[j] {
                        seen[j] = true;
                        stack.push(j);
                    }
                }
            }
        }
        out.push(Component {
            rect: Rect { x0, y0, x1, y1 },
            count,
        });
    }
    out
}

/// Foreground blobs of the whole frame on a grid of `step` pixels: cells whose pixel differs
/// from the background by more than `threshold` in some channel, grouped; boxes in pixels.
pub fn foreground_blobs(
    img: &Image<'_>,
    bg: &Background,
    step: usize,
    threshold: u8,
) -> Vec<Component> {
    let step = step.max(1);
    let (gw, gh) = (img.width.div_ceil(step), img.height.div_ceil(step));
    let mut mask = vec![false; gw * gh];
    for gy in 0..gh {
        let y = (gy * step + step / 2).min(img.height - 1);
        for gx in 0..gw {
            let x = (gx * step + step / 2).min(img.width - 1);
            mask[gy * gw + gx] = fg_diff(img, bg, x, y) > threshold;
        }
    }
    components(&mask, gw, gh)
        .into_iter()
        .map(|c| Component {
            rect: Rect {
                x0: c.rect.x0 * step,
                y0: c.rect.y0 * step,
                x1: (c.rect.x1 * step).min(img.width),
                y1: (c.rect.y1 * step).min(img.height),
            },
            count: c.count,
        })
        .collect()
}
