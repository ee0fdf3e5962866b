//! Synthetic frames with exact truth (pure): a textured wall, static clutter, and a ball drawn
//! with exact anti-aliased coverage and motion blur (the average over sub-frame positions).
//! The seed of `ricochet render`; the tracking tests draw their scenes with it.

/// A wall: a smooth gradient with a faint texture, BGR.
pub fn wall(width: usize, height: usize) -> Vec<u8> {
    let mut v = vec![0u8; width * height * 3];
    for y in 0..height {
        for x in 0..width {
            let t = ((x * 7 + y * 13) % 17) as f64 / 17.0;
            let g = 150.0 + 30.0 * (y as f64 / height as f64) + 6.0 * t;
            let i = 3 * (y * width + x);
            v[i] = (g - 10.0) as u8;
            v[i + 1] = g as u8;
            v[i + 2] = (g + 8.0) as u8;
        }
    }
    v
}

/// Fills a rectangle with a colour (static clutter such as a box the colour of the ball).
pub fn fill_rect(
    buf: &mut [u8],
    width: usize,
    x0: usize,
    y0: usize,
    x1: usize,
    y1: usize,
    bgr: [u8; 3],
) {
    let height = buf.len() / (3 * width);
    for y in y0..y1.min(height) {
        for x in x0..x1.min(width) {
            let i = 3 * (y * width + x);
            buf[i..i + 3].copy_from_slice(&bgr);
        }
    }
}

/// Exact-ish coverage of pixel (x, y) by a disk (4×4 supersampling).
fn disk_coverage(x: usize, y: usize, cx: f64, cy: f64, r: f64) -> f64 {
    let mut n = 0;
    for sy in 0..4 {
        for sx in 0..4 {
            let px = x as f64 + (sx as f64 + 0.5) / 4.0;
            let py = y as f64 + (sy as f64 + 0.5) / 4.0;
            if (px - cx).powi(2) + (py - cy).powi(2) <= r * r {
                n += 1;
            }
        }
    }
    n as f64 / 16.0
}

/// Blends `bgr` over the pixel at byte `i` by the ball's coverage `a` (nothing at 0).
fn blend(buf: &mut [u8], i: usize, a: f64, bgr: [u8; 3]) {
    if a > 0.0 {
        for c in 0..3 {
            buf[i + c] = (a * bgr[c] as f64 + (1.0 - a) * buf[i + c] as f64).round() as u8;
        }
    }
}

/// Draws a ball of diameter `d` (px) along `path` (its centre at evenly spaced instants of the
/// exposure), blending `bgr` over the frame by its time-averaged coverage. Returns the true
/// centre of the streak (the mean position).
pub fn draw_ball_path(
    buf: &mut [u8],
    width: usize,
    path: &[(f64, f64)],
    d: f64,
    bgr: [u8; 3],
) -> (f64, f64) {
    let height = buf.len() / (3 * width);
    let r = d / 2.0;
    if path.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let (mut xmin, mut ymin, mut xmax, mut ymax) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for p in path {
        xmin = xmin.min(p.0);
        ymin = ymin.min(p.1);
        xmax = xmax.max(p.0);
        ymax = ymax.max(p.1);
    }
    let x0 = (xmin - r - 1.0).floor().max(0.0) as usize;
    let y0 = (ymin - r - 1.0).floor().max(0.0) as usize;
    let x1 = ((xmax + r + 2.0).ceil().max(0.0) as usize).min(width);
    let y1 = ((ymax + r + 2.0).ceil().max(0.0) as usize).min(height);
    for y in y0..y1 {
        for x in x0..x1 {
            let a = path
                .iter()
                .map(|&(cx, cy)| disk_coverage(x, y, cx, cy, r))
                .sum::<f64>()
                / path.len() as f64;
            blend(buf, 3 * (y * width + x), a, bgr);
        }
    }
    let n = path.len() as f64;
    (
        path.iter().map(|p| p.0).sum::<f64>() / n,
        path.iter().map(|p| p.1).sum::<f64>() / n,
    )
}

/// Draws one line of a ball of diameter `d` (px) seen through a rolling shutter: row `line`
/// (column when `column`) blended by the ball's coverage averaged over `path`, that line's own
/// exposure.
pub fn draw_ball_line(
    buf: &mut [u8],
    width: usize,
    column: bool,
    line: usize,
    path: &[(f64, f64)],
    d: f64,
    bgr: [u8; 3],
) {
    let height = buf.len() / (3 * width);
    let r = d / 2.0;
    if path.is_empty() {
        return;
    }
    let across = |p: &(f64, f64)| if column { p.1 } else { p.0 };
    let lo = path.iter().map(across).fold(f64::MAX, f64::min);
    let hi = path.iter().map(across).fold(f64::MIN, f64::max);
    let extent = if column { height } else { width };
    let a0 = (lo - r - 1.0).floor().max(0.0) as usize;
    let a1 = ((hi + r + 2.0).ceil().max(0.0) as usize).min(extent);
    for a in a0..a1 {
        let (x, y) = if column { (line, a) } else { (a, line) };
        if x >= width || y >= height {
            continue;
        }
        let cover = path
            .iter()
            .map(|&(cx, cy)| disk_coverage(x, y, cx, cy, r))
            .sum::<f64>()
            / path.len() as f64;
        blend(buf, 3 * (y * width + x), cover, bgr);
    }
}

/// Draws a ball of diameter `d` (px) whose centre moves from `from` to `to` during the exposure
/// (equal positions: no blur). Returns the true centre of the streak (the mean position).
pub fn draw_ball(
    buf: &mut [u8],
    width: usize,
    from: (f64, f64),
    to: (f64, f64),
    d: f64,
    bgr: [u8; 3],
) -> (f64, f64) {
    let len = (to.0 - from.0).hypot(to.1 - from.1);
    let steps = ((len * 2.0).ceil() as usize).clamp(1, 256);
    let path: Vec<(f64, f64)> = (0..steps)
        .map(|k| {
            let f = if steps == 1 {
                0.5
            } else {
                k as f64 / (steps - 1) as f64
            };
            (from.0 + f * (to.0 - from.0), from.1 + f * (to.1 - from.1))
        })
        .collect();
    draw_ball_path(buf, width, &path, d, bgr)
}

/// Adds uniform noise of ±`amplitude` grey levels (deterministic from `seed`).
pub fn add_noise(buf: &mut [u8], amplitude: f64, seed: u64) {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    for v in buf.iter_mut() {
        let n: f64 = rng.gen_range(-amplitude..=amplitude);
        *v = (*v as f64 + n).round().clamp(0.0, 255.0) as u8;
    }
}
