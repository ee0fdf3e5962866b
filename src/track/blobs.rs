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
/// mask coordinates and member counts, in the order of their first cell.
pub fn components(mask: &[bool], w: usize, h: usize) -> Vec<Component> {
    components_taking(&mut mask.to_vec(), w, h)
}

/// [`components`], clearing each cell of `mask` as its component takes it (no second mask of
/// what was seen: the whole-frame search's is 230 000 cells at 720p).
fn components_taking(mask: &mut [bool], w: usize, h: usize) -> Vec<Component> {
    let mut out = Vec::new();
    if mask.len() < w * h {
        return out;
    }
    let mut stack = Vec::new();
    let mut from = 0;
    while let Some(k) = mask[from..].iter().position(|&m| m) {
        let start = from + k;
        from = start + 1;
        mask[start] = false;
        stack.push(start);
        let (mut x0, mut y0, mut x1, mut y1, mut count) = (usize::MAX, usize::MAX, 0, 0, 0);
        while let Some(i) = stack.pop() {
            let (x, y) = (i % w, i / w);
            count += 1;
            x0 = x0.min(x);
            y0 = y0.min(y);
            x1 = x1.max(x + 1);
            y1 = y1.max(y + 1);
            for ny in y.saturating_sub(1)..(y + 2).min(h) {
                for nx in x.saturating_sub(1)..(x + 2).min(w) {
                    let j = ny * w + nx;
                    if mask[j] {
                        mask[j] = false;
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

/// The rows [`foreground_blobs`] reads of a frame `h` rows high on a grid of `step` pixels: each
/// cell's middle row, the last clamped into the frame. Only these need be made of a frame it
/// searches.
pub fn grid_rows(h: usize, step: usize) -> impl Iterator<Item = usize> {
    let step = step.max(1);
    (0..h.div_ceil(step)).map(move |gy| (gy * step + step / 2).min(h.saturating_sub(1)))
}

/// Foreground blobs of the whole frame on a grid of `step` pixels: cells whose pixel differs
/// from the background by more than `threshold` in some channel, grouped; boxes in pixels.
/// Each cell's pixel is the middle of its `step` × `step` square (the last row's and column's
/// clamped into the frame).
pub fn foreground_blobs(
    img: &Image<'_>,
    bg: &Background,
    step: usize,
    threshold: u8,
) -> Vec<Component> {
    let step = step.max(1);
    let (w, h) = (img.width, img.height);
    if bg.bgr.len() != img.bgr.len() || img.bgr.len() != 3 * w * h || w == 0 || h == 0 {
        return Vec::new();
    }
    let (gw, gh) = (w.div_ceil(step), h.div_ceil(step));
    let mut mask = vec![false; gw * gh];
    // A sampled row's byte differences first, all of them (a loop the compiler vectorises),
    // then each cell's largest channel.
    let mut diff = vec![0u8; 3 * w];
    let differs = |d: &[u8]| d[0].max(d[1]).max(d[2]) > threshold;
    let middle = 3 * (step / 2);
    for (cells, y) in mask.chunks_exact_mut(gw).zip(grid_rows(h, step)) {
        let rows = 3 * w * y..3 * w * (y + 1);
        for (d, (p, b)) in diff
            .iter_mut()
            .zip(img.bgr[rows.clone()].iter().zip(&bg.bgr[rows]))
        {
            *d = p.abs_diff(*b);
        }
        // The cells whose square is whole, then the last one, clamped.
        let whole = w / step;
        for (cell, square) in cells.iter_mut().zip(diff.chunks_exact(3 * step)) {
            *cell = differs(&square[middle..middle + 3]);
        }
        if whole < gw {
            let x = (whole * step + step / 2).min(w - 1);
            cells[whole] = differs(&diff[3 * x..3 * x + 3]);
        }
    }
    components_taking(&mut mask, gw, gh)
        .into_iter()
        .map(|c| Component {
            rect: Rect {
                x0: c.rect.x0 * step,
                y0: c.rect.y0 * step,
                x1: (c.rect.x1 * step).min(w),
                y1: (c.rect.y1 * step).min(h),
            },
            count: c.count,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Random bytes, the same for the same `seed`.
    fn random_bytes(seed: u64) -> impl FnMut() -> u8 {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        move || rng.gen()
    }

    /// The components of `mask` by repeated relabelling to the smallest neighbouring label
    /// until nothing changes: slow, and plainly right. Each as (box, count), in the order of
    /// its first cell.
    fn naive_components(mask: &[bool], w: usize, h: usize) -> Vec<(Rect, usize)> {
        let mut label: Vec<usize> = (0..mask.len()).collect();
        loop {
            let mut changed = false;
            for y in 0..h {
                for x in 0..w {
                    let i = y * w + x;
                    if !mask[i] {
                        continue;
                    }
                    for ny in y.saturating_sub(1)..(y + 2).min(h) {
                        for nx in x.saturating_sub(1)..(x + 2).min(w) {
                            let j = ny * w + nx;
                            if mask[j] && label[j] < label[i] {
                                label[i] = label[j];
                                changed = true;
                            }
                        }
                    }
                }
            }
            if !changed {
                break;
            }
        }
        // A component's label is its first cell's index: ascending labels are first-cell order.
        let mut roots: Vec<usize> = (0..mask.len())
            .filter(|&i| mask[i] && label[i] == i)
            .collect();
        roots.sort_unstable();
        roots
            .iter()
            .map(|&r| {
                let cells: Vec<usize> = (0..mask.len())
                    .filter(|&i| mask[i] && label[i] == r)
                    .collect();
                let xs = cells.iter().map(|i| i % w);
                let ys = cells.iter().map(|i| i / w);
                let rect = Rect {
                    x0: xs.clone().min().unwrap(),
                    y0: ys.clone().min().unwrap(),
                    x1: xs.max().unwrap() + 1,
                    y1: ys.max().unwrap() + 1,
                };
                (rect, cells.len())
            })
            .collect()
    }

    #[test]
    fn the_components_are_those_of_a_plain_relabelling() {
        for (seed, density) in [(1, 40u8), (2, 100), (3, 128), (4, 200), (5, 250)] {
            for (w, h) in [(1, 1), (7, 1), (1, 9), (13, 11), (40, 23)] {
                let mut next = random_bytes(seed);
                let mask: Vec<bool> = (0..w * h).map(|_| next() < density).collect();
                let got: Vec<(Rect, usize)> = components(&mask, w, h)
                    .into_iter()
                    .map(|c| (c.rect, c.count))
                    .collect();
                assert_eq!(got, naive_components(&mask, w, h), "{w}×{h}, seed {seed}");
            }
        }
        assert!(
            components(&[true; 3], 2, 2).is_empty(),
            "a mask shorter than its size"
        );
    }

    /// [`foreground_blobs`] as first written: each cell's pixel differed from the background
    /// pixel by pixel, then grouped.
    fn naive_blobs(
        img: &Image<'_>,
        bg: &Background,
        step: usize,
        threshold: u8,
    ) -> Vec<(Rect, usize)> {
        let (gw, gh) = (img.width.div_ceil(step), img.height.div_ceil(step));
        let mut mask = vec![false; gw * gh];
        for gy in 0..gh {
            let y = (gy * step + step / 2).min(img.height - 1);
            for gx in 0..gw {
                let x = (gx * step + step / 2).min(img.width - 1);
                mask[gy * gw + gx] = fg_diff(img, bg, x, y) > threshold;
            }
        }
        naive_components(&mask, gw, gh)
            .into_iter()
            .map(|(r, n)| {
                let rect = Rect {
                    x0: r.x0 * step,
                    y0: r.y0 * step,
                    x1: (r.x1 * step).min(img.width),
                    y1: (r.y1 * step).min(img.height),
                };
                (rect, n)
            })
            .collect()
    }

    #[test]
    fn the_foreground_grid_is_each_cells_middle_pixel_against_the_background() {
        for (w, h) in [(1, 1), (5, 3), (16, 9), (33, 17)] {
            let mut next = random_bytes((w * h) as u64);
            let bgr: Vec<u8> = (0..3 * w * h).map(|_| next() / 2).collect();
            // A few pixels changed in one channel each, by more or less than the threshold.
            let mut frame = bgr.clone();
            for k in (0..frame.len()).step_by(7) {
                frame[k] = frame[k].saturating_add(next() / 3);
            }
            let bg = Background {
                bgr,
                width: w,
                height: h,
                noise: 0.0,
            };
            let img = Image::new(&frame, w, h).unwrap();
            for step in 1..=4 {
                for threshold in [0u8, 20, 60] {
                    let got: Vec<(Rect, usize)> = foreground_blobs(&img, &bg, step, threshold)
                        .into_iter()
                        .map(|c| (c.rect, c.count))
                        .collect();
                    assert_eq!(
                        got,
                        naive_blobs(&img, &bg, step, threshold),
                        "{w}×{h}, step {step}, threshold {threshold}"
                    );
                }
            }
            let other = Background {
                bgr: vec![0; 3 * (w + 1) * h],
                width: w + 1,
                height: h,
                noise: 0.0,
            };
            assert!(
                foreground_blobs(&img, &other, 2, 20).is_empty(),
                "a background of another size"
            );
        }
    }
}
