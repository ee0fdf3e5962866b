//! The background model: the per-pixel median of frames sampled from the clip, so that a ball
//! that moves is never part of it and a static object (a box the colour of the ball) always is.

use super::pose::CameraPose;
use super::Image;

/// A background image (BGR) and the noise level of the frames against it.
#[derive(Debug, Clone)]
pub struct Background {
    pub bgr: Vec<u8>,
    pub width: usize,
    pub height: usize,
    /// Typical absolute difference of a frame from the background where nothing moves (grey
    /// levels): the median over the sampled frames of their median deviation.
    pub noise: f64,
}

/// The absolute differences of frames from the background over a sparse sample of their bytes
/// (every 97th), gathered a frame at a time, so that no frame need be kept for them: their
/// median is the background's noise.
#[derive(Debug, Default)]
pub struct Deviations(Vec<u8>);

impl Deviations {
    /// Adds the sampled bytes of `frame` (BGR, the size of `bgr`) against the background `bgr`.
    pub fn add(&mut self, frame: &[u8], bgr: &[u8]) {
        for (a, b) in frame.iter().zip(bgr).step_by(97) {
            self.0.push(a.abs_diff(*b));
        }
    }

    /// Their median (grey levels); 0 when none was added.
    pub fn median(mut self) -> f64 {
        if self.0.is_empty() {
            return 0.0;
        }
        let k = self.0.len() / 2;
        *self.0.select_nth_unstable(k).1 as f64
    }
}

impl Background {
    /// The median of `frames` (each BGR of `width`×`height`). At least one frame.
    pub fn median(frames: &[&[u8]], width: usize, height: usize) -> Option<Self> {
        if frames.iter().any(|f| f.len() != width * height * 3) {
            return None;
        }
        let bgr = median_bytes(frames)?;
        Some(Background::with_noise(bgr, width, height, frames))
    }

    /// The background `bgr` (BGR of `width`×`height`), its noise measured against `frames`
    /// (see [`Deviations`]; 0 without frames).
    pub fn with_noise(bgr: Vec<u8>, width: usize, height: usize, frames: &[&[u8]]) -> Self {
        let mut dev = Deviations::default();
        for f in frames {
            dev.add(f, &bgr);
        }
        Background {
            noise: dev.median(),
            bgr,
            width,
            height,
        }
    }

    /// Moves the background toward `img` (BGR of the same size) where nothing is in front of it:
    /// pixels whose largest channel difference is under `threshold` (the foreground's), and
    /// outside the circles of radius `keep_out` (px) about `near` (the ball's recent centres), by
    /// half of each channel's difference beyond `deadband` (rounded up). A static scene is left as
    /// it is (its differences are noise); a slow change of light is followed before it crosses the
    /// foreground threshold.
    pub fn follow(
        &mut self,
        img: &[u8],
        threshold: u8,
        deadband: u8,
        near: &[(f64, f64)],
        keep_out: f64,
    ) {
        let (w, h) = (self.width, self.height);
        if img.len() != self.bgr.len() || w == 0 {
            return;
        }
        let mut excluded: Vec<(usize, usize)> = Vec::new();
        for (y, (bg_row, img_row)) in self
            .bgr
            .chunks_exact_mut(3 * w)
            .zip(img.chunks_exact(3 * w))
            .take(h)
            .enumerate()
        {
            excluded_runs(near, keep_out, y, w, &mut excluded);
            let mut x = 0;
            for &(x0, x1) in excluded.iter().chain([(w, w)].iter()) {
                if x0 > x {
                    follow_run(
                        &mut bg_row[3 * x..3 * x0],
                        &img_row[3 * x..3 * x0],
                        threshold,
                        deadband,
                    );
                }
                x = x.max(x1);
            }
        }
    }

    /// This background as a camera at `pose` sees it, into `out` (of the same size): out(q) =
    /// self(P⁻¹(q)), bilinear, the edges' pixels repeated beyond them (see [`move_bgr`]). A
    /// hand-held phone's frame is compared with this, not with the background's own picture,
    /// whose edges would all be foreground at a few px of sway.
    pub fn moved_into(&self, pose: &CameraPose, out: &mut Background) {
        out.width = self.width;
        out.height = self.height;
        out.noise = self.noise;
        out.bgr.resize(self.bgr.len(), 0);
        move_bgr(&self.bgr, self.width, self.height, pose, &mut out.bgr);
    }

    pub fn image(&self) -> Image<'_> {
        Image {
            bgr: &self.bgr,
            width: self.width,
            height: self.height,
        }
    }
}

/// Weights of the bilinear blend are in 1/[`SUBPIXEL`] px: 1/256 px, an error far under a
/// level at any edge a camera resolves.
const SUBPIXEL: u32 = 256;

/// `out` = `src` (BGR, `w` × `h`) moved by `(dx, dy)` px: out(x, y) = src(x − dx, y − dy),
/// bilinear, with the nearest edge pixel outside `src`. The blend's weights are the same for
/// every pixel (the shift is), so the inside of each row is four byte slices blended at once,
/// which the compiler makes vector instructions of.
pub fn shift_bgr(src: &[u8], w: usize, h: usize, shift: (f64, f64), out: &mut [u8]) {
    shift_rows(src, w, h, shift, 0..h, out);
}

/// [`shift_bgr`] of the output rows `rows` alone (the others are left as they are).
fn shift_rows(
    src: &[u8],
    w: usize,
    h: usize,
    (dx, dy): (f64, f64),
    rows: std::ops::Range<usize>,
    out: &mut [u8],
) {
    if src.len() != 3 * w * h
        || out.len() != src.len()
        || w == 0
        || !dx.is_finite()
        || !dy.is_finite()
    {
        return;
    }
    // The source of output pixel x is x + kx + fx (and likewise in y), 0 ≤ fx < 1.
    let (kx, ky) = ((-dx).floor(), (-dy).floor());
    let fx = ((-dx - kx) * SUBPIXEL as f64).round() as u32;
    let fy = ((-dy - ky) * SUBPIXEL as f64).round() as u32;
    let (kx, ky) = (
        kx.clamp(-(w as f64), w as f64) as isize,
        ky.clamp(-(h as f64), h as f64) as isize,
    );
    let weights = [
        (SUBPIXEL - fx) * (SUBPIXEL - fy),
        fx * (SUBPIXEL - fy),
        (SUBPIXEL - fx) * fy,
        fx * fy,
    ];
    let clamp = |v: isize, n: usize| v.clamp(0, n as isize - 1) as usize;
    // Output columns whose two source columns are both inside.
    let x_lo = (-kx).clamp(0, w as isize) as usize;
    let x_hi = (w as isize - 1 - kx).clamp(x_lo as isize, w as isize) as usize;
    for (y, row) in out
        .chunks_exact_mut(3 * w)
        .enumerate()
        .take(rows.end)
        .skip(rows.start)
    {
        let r0 = &src[3 * w * clamp(y as isize + ky, h)..][..3 * w];
        let r1 = &src[3 * w * clamp(y as isize + ky + 1, h)..][..3 * w];
        if x_hi > x_lo {
            let s = 3 * (x_lo as isize + kx) as usize;
            let n = 3 * (x_hi - x_lo);
            blend_run(
                [
                    &r0[s..s + n],
                    &r0[s + 3..s + 3 + n],
                    &r1[s..s + n],
                    &r1[s + 3..s + 3 + n],
                ],
                weights,
                &mut row[3 * x_lo..3 * x_hi],
            );
        }
        for x in (0..x_lo).chain(x_hi..w) {
            let (a, b) = (clamp(x as isize + kx, w), clamp(x as isize + kx + 1, w));
            for c in 0..3 {
                let taps = [r0[3 * a + c], r0[3 * b + c], r1[3 * a + c], r1[3 * b + c]];
                row[3 * x + c] = blend(taps, weights);
            }
        }
    }
}

/// `out` = `src` (BGR, `w` × `h`) as a camera at `pose` shows it: out(q) = src(P⁻¹(q)),
/// bilinear, with the nearest edge pixel outside `src`. A pose without a roll is
/// [`shift_bgr`]; one with a roll is OpenCV's warp where the `video` feature has OpenCV, else
/// [`turn_bgr`].
pub fn move_bgr(src: &[u8], w: usize, h: usize, pose: &CameraPose, out: &mut [u8]) {
    move_rows(src, w, h, pose, 0..h, out);
}

/// [`move_bgr`] of the output rows `rows` alone (the others are left as they are): what the
/// tracker reads of a moving camera's background, band by band.
pub fn move_rows(
    src: &[u8],
    w: usize,
    h: usize,
    pose: &CameraPose,
    rows: std::ops::Range<usize>,
    out: &mut [u8],
) {
    let rows = rows.start..rows.end.min(h);
    if pose.roll == 0.0 {
        shift_rows(src, w, h, pose.shift(), rows, out);
        return;
    }
    let valid = src.len() == 3 * w * h
        && out.len() == src.len()
        && w > 0
        && rows.start < rows.end
        && [pose.dx, pose.dy, pose.roll].iter().all(|v| v.is_finite());
    if !valid {
        return;
    }
    #[cfg(feature = "video")]
    if crate::video::warp::move_rows(src, w, h, pose, rows.clone(), out).is_ok() {
        return;
    }
    turn_rows(src, w, h, pose, rows, out);
}

/// [`move_bgr`] in 1/[`SUBPIXEL`] px, in Rust: along a row the source point moves by
/// (cos θ, −sin θ) a pixel, in fixed point of 2⁻²⁰ px (under 10⁻³ px off at the end of a 4K
/// row).
pub fn turn_bgr(src: &[u8], w: usize, h: usize, pose: &CameraPose, out: &mut [u8]) {
    turn_rows(src, w, h, pose, 0..h, out);
}

/// [`turn_bgr`] of the output rows `rows` alone (the others are left as they are).
fn turn_rows(
    src: &[u8],
    w: usize,
    h: usize,
    pose: &CameraPose,
    rows: std::ops::Range<usize>,
    out: &mut [u8],
) {
    if src.len() != 3 * w * h
        || out.len() != src.len()
        || w == 0
        || ![pose.dx, pose.dy, pose.roll].iter().all(|v| v.is_finite())
    {
        return;
    }
    const ONE: f64 = (1u64 << 20) as f64;
    let back = pose.inverse();
    let (sin, cos) = back.roll.sin_cos();
    let step = ((cos * ONE).round() as i64, (sin * ONE).round() as i64);
    let to_sub = 20 - SUBPIXEL.trailing_zeros();
    let clamp = |v: i64, n: usize| v.clamp(0, n as i64 - 1) as usize;
    for (y, row) in out
        .chunks_exact_mut(3 * w)
        .enumerate()
        .take(rows.end)
        .skip(rows.start)
    {
        // The source of pixel (0, y)'s centre, in the source's pixel indices (centres at k).
        let (sx, sy) = back.to_frame((0.5, y as f64 + 0.5));
        let (mut fx, mut fy) = (
            ((sx - 0.5) * ONE).round() as i64,
            ((sy - 0.5) * ONE).round() as i64,
        );
        for px in row.chunks_exact_mut(3) {
            // Rounded to the nearest 1/SUBPIXEL px (which may carry into the whole pixel).
            let half = 1i64 << (to_sub - 1);
            let (qx, qy) = ((fx + half) >> to_sub, (fy + half) >> to_sub);
            let sub = SUBPIXEL.trailing_zeros();
            let (ix, iy) = (qx >> sub, qy >> sub);
            let (ax, ay) = (
                (qx & (SUBPIXEL as i64 - 1)) as u32,
                (qy & (SUBPIXEL as i64 - 1)) as u32,
            );
            let weights = [
                (SUBPIXEL - ax) * (SUBPIXEL - ay),
                ax * (SUBPIXEL - ay),
                (SUBPIXEL - ax) * ay,
                ax * ay,
            ];
            let (x0, x1) = (clamp(ix, w), clamp(ix + 1, w));
            let (r0, r1) = (3 * w * clamp(iy, h), 3 * w * clamp(iy + 1, h));
            for (c, o) in px.iter_mut().enumerate() {
                let taps = [
                    src[r0 + 3 * x0 + c],
                    src[r0 + 3 * x1 + c],
                    src[r1 + 3 * x0 + c],
                    src[r1 + 3 * x1 + c],
                ];
                *o = blend(taps, weights);
            }
            fx += step.0;
            fy += step.1;
        }
    }
}

#[inline]
fn blend(taps: [u8; 4], weights: [u32; 4]) -> u8 {
    let sum: u32 = taps.iter().zip(weights).map(|(&t, w)| t as u32 * w).sum();
    ((sum + SUBPIXEL * SUBPIXEL / 2) / (SUBPIXEL * SUBPIXEL)) as u8
}

fn blend_run(taps: [&[u8]; 4], weights: [u32; 4], out: &mut [u8]) {
    let [a, b, c, d] = taps;
    for ((((o, &a), &b), &c), &d) in out.iter_mut().zip(a).zip(b).zip(c).zip(d) {
        *o = blend([a, b, c, d], weights);
    }
}

/// The pixel runs `[x0, x1)` of row `y` (sorted, merged) whose centres are within `radius` of
/// one of `centres`: strictly, (x + ½ − cx)² + (y + ½ − cy)² < radius².
fn excluded_runs(
    centres: &[(f64, f64)],
    radius: f64,
    y: usize,
    w: usize,
    out: &mut Vec<(usize, usize)>,
) {
    out.clear();
    let yf = y as f64 + 0.5;
    for &(cx, cy) in centres {
        let dy = cy - yf;
        let half2 = radius * radius - dy * dy;
        if half2.is_nan() || half2 <= 0.0 {
            continue;
        }
        let half = half2.sqrt();
        // A run a pixel wider than x + ½ ∈ (cx − half, cx + half), shrunk by the test itself:
        // the disc's pixels in a row are one run.
        let inside = |x: usize| (cx - (x as f64 + 0.5)).powi(2) + dy * dy < radius * radius;
        let mut x0 = (cx - half - 1.5).floor().max(0.0) as usize;
        let mut x1 = ((cx + half + 0.5).ceil().max(0.0) as usize).min(w);
        while x0 < x1 && !inside(x0) {
            x0 += 1;
        }
        while x1 > x0 && !inside(x1 - 1) {
            x1 -= 1;
        }
        if x1 > x0 {
            out.push((x0, x1));
        }
    }
    out.sort_unstable();
    let mut kept = 0;
    for i in 0..out.len() {
        if kept > 0 && out[i].0 <= out[kept - 1].1 {
            out[kept - 1].1 = out[kept - 1].1.max(out[i].1);
        } else {
            out[kept] = out[i];
            kept += 1;
        }
    }
    out.truncate(kept);
}

/// [`Background::follow`] over one run of BGR pixels, in blocks of byte-wise steps the compiler
/// makes vector instructions of: a pixel's three bytes are told apart by their place in the
/// block, and no step branches (the sign of a difference is noise, a branch on it mispredicted
/// half the time). A pixel-by-pixel loop took five times as long.
fn follow_run(bg: &mut [u8], img: &[u8], threshold: u8, deadband: u8) {
    const BYTES: usize = 3 * 64;
    // Which bytes of a block are a pixel's first, second and third.
    let channel =
        |c: usize| -> [u8; BYTES] { std::array::from_fn(|i| u8::from(i % 3 == c).wrapping_neg()) };
    let (first, second, third) = (channel(0), channel(1), channel(2));
    let block = |b: &mut [u8; BYTES], p: &[u8; BYTES]| {
        // over[2 + i]: byte i is at or over the threshold (0xFF), with two bytes of room each
        // side.
        let mut over = [0u8; BYTES + 4];
        let mut step = [0u8; BYTES];
        for i in 0..BYTES {
            let d = p[i].abs_diff(b[i]);
            over[2 + i] = u8::from(d >= threshold).wrapping_neg();
            step[i] = d.saturating_sub(deadband).div_ceil(2);
        }
        for i in 0..BYTES {
            // Any of its pixel's bytes over the threshold: the bytes i..i+3, i-1..i+2 or
            // i-2..i+1 as i is the pixel's first, second or third.
            let pixel_over = (first[i] & (over[i + 2] | over[i + 3] | over[i + 4]))
                | (second[i] & (over[i + 1] | over[i + 2] | over[i + 3]))
                | (third[i] & (over[i] | over[i + 1] | over[i + 2]));
            let s = step[i] & !pixel_over;
            let up = u8::from(p[i] > b[i]).wrapping_neg();
            b[i] = b[i].wrapping_add(s & up).wrapping_sub(s & !up);
        }
    };
    let n = bg.len().min(img.len());
    let (bg, img) = (&mut bg[..n], &img[..n]);
    for (b, p) in bg.chunks_exact_mut(BYTES).zip(img.chunks_exact(BYTES)) {
        block(
            b.try_into().expect("a block"),
            p.try_into().expect("a block"),
        );
    }
    // The last part block, padded with pixels that stay as they are.
    let tail = n % BYTES;
    if tail > 0 {
        let (mut b, mut p) = ([0u8; BYTES], [0u8; BYTES]);
        b[..tail].copy_from_slice(&bg[n - tail..]);
        p[..tail].copy_from_slice(&img[n - tail..]);
        block(&mut b, &p);
        bg[n - tail..].copy_from_slice(&b[..tail]);
    }
}

/// The median of every byte position over `frames` (the upper median for an even count); None
/// without frames or when their lengths differ. The medians are independent: the bytes are
/// split over the machine's cores (the background is made before tracking starts, so it is all
/// waiting time).
pub fn median_bytes(frames: &[&[u8]]) -> Option<Vec<u8>> {
    let len = frames.first()?.len();
    if frames.iter().any(|f| f.len() != len) {
        return None;
    }
    let mut out = vec![0u8; len];
    let threads = std::thread::available_parallelism()
        .map_or(1, |t| t.get())
        .clamp(1, 8);
    let chunk = len.div_ceil(threads).max(1);
    std::thread::scope(|scope| {
        for (c, part) in out.chunks_mut(chunk).enumerate() {
            scope.spawn(move || median_into(frames, c * chunk, part));
        }
    });
    Some(out)
}

/// Bytes sorted side by side: the sort below runs on all of them at once (element-wise min and
/// max, which the compiler turns into vector instructions).
const LANES: usize = 64;

/// `out[j]` = the median of `frames[k][start + j]` over k (the upper median for an even count).
///
/// The compare-and-swaps of [`median_network`], done on [`LANES`] bytes at a time: several
/// times faster than a selection per byte.
fn median_into(frames: &[&[u8]], start: usize, out: &mut [u8]) {
    let n = frames.len();
    let network = median_network(n);
    let mut block = vec![[0u8; LANES]; n];
    for (b, dst) in out.chunks_mut(LANES).enumerate() {
        let at = start + b * LANES;
        let len = dst.len();
        for (row, f) in block.iter_mut().zip(frames) {
            row[..len].copy_from_slice(&f[at..at + len]);
        }
        for &(i, j) in &network {
            let (lo, hi) = block.split_at_mut(j);
            let (a, b) = (&mut lo[i], &mut hi[0]);
            for l in 0..LANES {
                let (x, y) = (a[l], b[l]);
                a[l] = x.min(y);
                b[l] = x.max(y);
            }
        }
        dst.copy_from_slice(&block[n / 2][..len]);
    }
}

/// The compare-and-swaps (i < j: the smaller value to i) after which wire n/2 of `n` holds their
/// median (the upper one for an even n).
///
/// Batcher's odd–even merge sort of the next power of two, less what cannot change wire n/2:
/// the wires from n up would hold values above all others (a compare-and-swap with one of them
/// leaves both as they are), and a compare-and-swap none of whose wires reaches wire n/2 later
/// is of no use to it. For 15 frames that is 49 of the 105 an odd–even transposition sort
/// takes.
fn median_network(n: usize) -> Vec<(usize, usize)> {
    let size = n.next_power_of_two();
    let mut all = Vec::new();
    // The merge sort's iterative form (K. E. Batcher, Sorting networks and their applications,
    // 1968): merges of runs of p, their wires k apart.
    let mut p = 1;
    while p < size {
        let mut k = p;
        while k >= 1 {
            for j in (k % p..size.saturating_sub(k)).step_by(2 * k) {
                for i in 0..k.min(size - j - k) {
                    if (i + j) / (2 * p) == (i + j + k) / (2 * p) {
                        all.push((i + j, i + j + k));
                    }
                }
            }
            k /= 2;
        }
        p *= 2;
    }
    let mut needed = vec![false; size];
    needed[n / 2] = true;
    let mut kept: Vec<(usize, usize)> = all
        .into_iter()
        .filter(|&(_, j)| j < n)
        .rev()
        .filter(|&(i, j)| {
            let use_it = needed[i] || needed[j];
            if use_it {
                needed[i] = true;
                needed[j] = true;
            }
            use_it
        })
        .collect();
    kept.reverse();
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bytes from a linear congruential generator seeded with `seed`.
    fn random_bytes(mut seed: u64) -> impl FnMut() -> u8 {
        move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 56) as u8
        }
    }

    /// The update pixel by pixel, as [`Background::follow`] states it.
    fn follow_each_pixel(
        bg: &mut Background,
        img: &[u8],
        threshold: u8,
        deadband: u8,
        near: &[(f64, f64)],
        keep_out: f64,
    ) {
        let w = bg.width;
        for y in 0..bg.height {
            for x in 0..w {
                let (xf, yf) = (x as f64 + 0.5, y as f64 + 0.5);
                if near
                    .iter()
                    .any(|p| (p.0 - xf).powi(2) + (p.1 - yf).powi(2) < keep_out * keep_out)
                {
                    continue;
                }
                let i = 3 * (y * w + x);
                let d = (0..3)
                    .map(|k| img[i + k].abs_diff(bg.bgr[i + k]))
                    .max()
                    .unwrap();
                if d >= threshold {
                    continue;
                }
                for k in 0..3 {
                    let (b, p) = (bg.bgr[i + k] as i16, img[i + k] as i16);
                    let beyond = (p - b).abs() - deadband as i16;
                    if beyond > 0 {
                        bg.bgr[i + k] = (b + (p - b).signum() * ((beyond + 1) / 2)) as u8;
                    }
                }
            }
        }
    }

    #[test]
    fn the_background_follows_the_frame_where_nothing_is_in_front_of_it() {
        let mut byte = random_bytes(99);
        // Rows of two whole blocks of 64 pixels and a part one.
        let (w, h) = (150, 31);
        for trial in 0..40 {
            let bgr: Vec<u8> = (0..3 * w * h).map(|_| byte()).collect();
            // Frames near the background (a change of light and noise), with foreground.
            let img: Vec<u8> = bgr
                .iter()
                .map(|&b| match byte() {
                    0..=9 => byte(),
                    r => b
                        .saturating_add(r % 9)
                        .saturating_sub(4 + (trial % 3) as u8),
                })
                .collect();
            // Centres inside, at the edges and off the frame; radii down to under a pixel and
            // centres on pixel boundaries, where the strict inequality decides.
            let near: Vec<(f64, f64)> = (0..trial % 5)
                .map(|k| match k {
                    0 => (f64::from(byte()) / 4.0 - 5.0, f64::from(byte()) / 5.0 - 3.0),
                    1 => (20.5, 10.5),
                    2 => (-3.0, 7.5),
                    _ => (f64::from(byte() % 60), f64::from(byte() % 45)),
                })
                .collect();
            let keep_out = [8.0, 0.7, 3.0, 12.5, 2.0][trial % 5];
            let (threshold, deadband) = (12 + (trial % 7) as u8, 1 + (trial % 3) as u8);
            let mut fast = Background {
                bgr: bgr.clone(),
                width: w,
                height: h,
                noise: 1.0,
            };
            let mut each = fast.clone();
            fast.follow(&img, threshold, deadband, &near, keep_out);
            follow_each_pixel(&mut each, &img, threshold, deadband, &near, keep_out);
            assert_eq!(fast.bgr, each.bgr, "trial {trial}");
            assert_ne!(fast.bgr, bgr, "trial {trial}: nothing followed");
        }
    }

    /// The pose of a `w` × `h` picture shifted by (`dx`, `dy`) px and turned by `roll_deg`.
    fn turned(w: usize, h: usize, dx: f64, dy: f64, roll_deg: f64) -> CameraPose {
        CameraPose {
            dx,
            dy,
            roll: f64::to_radians(roll_deg),
            ..CameraPose::still(w, h)
        }
    }

    /// The largest difference of two pictures' bytes.
    fn worst_difference(a: &[u8], b: &[u8]) -> u8 {
        a.iter()
            .zip(b)
            .map(|(x, y)| x.abs_diff(*y))
            .max()
            .unwrap_or(0)
    }

    /// The move as stated: out(q) = src(P⁻¹(q)), bilinear in f64, the nearest edge pixel
    /// outside.
    fn moved_each_pixel(src: &[u8], w: usize, h: usize, pose: &CameraPose) -> Vec<u8> {
        let at = |x: isize, y: isize, c: usize| {
            let (x, y) = (
                x.clamp(0, w as isize - 1) as usize,
                y.clamp(0, h as isize - 1) as usize,
            );
            src[3 * (y * w + x) + c] as f64
        };
        let mut out = vec![0u8; src.len()];
        for y in 0..h {
            for x in 0..w {
                let (sx, sy) = pose.to_background((x as f64 + 0.5, y as f64 + 0.5));
                let (sx, sy) = (sx - 0.5, sy - 0.5);
                let (x0, y0) = (sx.floor(), sy.floor());
                let (fx, fy) = (sx - x0, sy - y0);
                let (x0, y0) = (x0 as isize, y0 as isize);
                for c in 0..3 {
                    let v = (1.0 - fx) * (1.0 - fy) * at(x0, y0, c)
                        + fx * (1.0 - fy) * at(x0 + 1, y0, c)
                        + (1.0 - fx) * fy * at(x0, y0 + 1, c)
                        + fx * fy * at(x0 + 1, y0 + 1, c);
                    out[3 * (y * w + x) + c] = v.round() as u8;
                }
            }
        }
        out
    }

    #[test]
    fn a_turned_background_is_the_bilinear_move_of_its_picture() {
        let mut byte = random_bytes(11);
        let (w, h) = (41, 29);
        let src: Vec<u8> = (0..3 * w * h).map(|_| byte()).collect();
        for (dx, dy, roll_deg) in [
            (0.0, 0.0, 0.3),
            (2.5, -1.25, -1.0),
            (-7.3, 4.1, 2.0),
            (0.0, 0.0, 90.0),
            (30.0, -20.0, -5.0),
        ] {
            let pose = turned(w, h, dx, dy, roll_deg);
            let mut fast = vec![0u8; src.len()];
            turn_bgr(&src, w, h, &pose, &mut fast);
            let each = moved_each_pixel(&src, w, h, &pose);
            let worst = worst_difference(&fast, &each);
            // The weights' 1/256 px rounding, and the row's fixed-point steps.
            assert!(worst <= 1, "{pose:?}: off by {worst}");
        }
    }

    #[test]
    fn a_moved_background_is_the_bilinear_shift_of_its_picture() {
        let mut byte = random_bytes(7);
        let (w, h) = (37, 23);
        let src: Vec<u8> = (0..3 * w * h).map(|_| byte()).collect();
        let shifts = [
            (0.0, 0.0),
            (3.0, -2.0),
            (0.5, 0.25),
            (-4.3, 6.7),
            (11.99, -0.01),
            (-36.5, 0.0),
            (60.0, -40.0),
        ];
        for &shift in &shifts {
            let mut fast = vec![0u8; src.len()];
            shift_bgr(&src, w, h, shift, &mut fast);
            let each = moved_each_pixel(&src, w, h, &CameraPose::shifted(w, h, shift));
            let worst = worst_difference(&fast, &each);
            // Whole-pixel shifts are copies; others differ by the weights' 1/256 px rounding.
            let whole = shift.0.fract() == 0.0 && shift.1.fract() == 0.0;
            assert!(worst <= u8::from(!whole), "shift {shift:?}: off by {worst}");
        }
        // Moving by a shift and back leaves the inside as it was, to the blend's rounding.
        let mut there = vec![0u8; src.len()];
        let mut back = vec![0u8; src.len()];
        shift_bgr(&src, w, h, (2.0, 1.0), &mut there);
        shift_bgr(&there, w, h, (-2.0, -1.0), &mut back);
        for y in 0..h - 1 {
            for x in 0..w - 2 {
                let i = 3 * (y * w + x);
                assert_eq!(back[i..i + 3], src[i..i + 3], "({x}, {y})");
            }
        }
    }

    #[test]
    fn a_background_moved_band_by_band_is_the_whole_move() {
        // The bands of any sizes, made in any order, leave the rows outside them as they were
        // and give together the move of the whole picture, byte for byte.
        let mut byte = random_bytes(5);
        let (w, h) = (43, 31);
        let src: Vec<u8> = (0..3 * w * h).map(|_| byte()).collect();
        let bands = [20..31, 0..7, 7..8, 8..20];
        for (dx, dy, roll_deg) in [(2.5, -1.25, 0.0), (-7.0, 3.0, 0.0), (2.5, -1.25, -1.0)] {
            let pose = turned(w, h, dx, dy, roll_deg);
            let mut whole = vec![0u8; src.len()];
            move_bgr(&src, w, h, &pose, &mut whole);
            let mut banded = vec![7u8; src.len()];
            for (k, rows) in bands.iter().enumerate() {
                move_rows(&src, w, h, &pose, rows.clone(), &mut banded);
                let untouched = bands[k + 1..].iter().flat_map(|r| r.clone());
                for y in untouched {
                    assert!(banded[3 * w * y..3 * w * (y + 1)].iter().all(|&b| b == 7));
                }
            }
            let worst = worst_difference(&banded, &whole);
            // OpenCV's warp of a band carries the map's translation to the band's first row,
            // which its fixed point may round a step apart from the whole picture's.
            let allowed = u8::from(roll_deg != 0.0 && cfg!(feature = "video"));
            assert!(worst <= allowed, "{pose:?}: off by {worst}");
            // The Rust turn, banded, against itself whole.
            if roll_deg != 0.0 {
                turn_bgr(&src, w, h, &pose, &mut whole);
                for rows in bands.iter().cloned() {
                    turn_rows(&src, w, h, &pose, rows, &mut banded);
                }
                assert_eq!(banded, whole, "{pose:?}");
            }
        }
        // A band outside the picture, or empty, changes nothing.
        let mut out = vec![9u8; src.len()];
        for roll in [0.0, 0.01] {
            let pose = CameraPose {
                roll,
                ..CameraPose::still(w, h)
            };
            move_rows(&src, w, h, &pose, 5..5, &mut out);
            move_rows(&src, w, h, &pose, 31..40, &mut out);
            assert!(out.iter().all(|&b| b == 9));
        }
    }

    #[test]
    fn the_median_network_finds_the_median_of_every_zero_one_input() {
        // The 0–1 principle: a network of compare-and-swaps puts the k-th smallest value on a
        // wire for every input iff it does for every input of 0s and 1s; all of them are tried.
        for n in 1..=16usize {
            let network = median_network(n);
            for bits in 0u32..1 << n {
                let mut wires: Vec<u8> = (0..n).map(|k| (bits >> k & 1) as u8).collect();
                for &(i, j) in &network {
                    assert!(i < j && j < n, "n {n}: ({i}, {j})");
                    let (x, y) = (wires[i], wires[j]);
                    wires[i] = x.min(y);
                    wires[j] = x.max(y);
                }
                // The (n/2)-th smallest of n bits is 1 iff at most n/2 of them are 0.
                let zeros = n - bits.count_ones() as usize;
                assert_eq!(
                    wires[n / 2],
                    u8::from(zeros <= n / 2),
                    "n {n}, bits {bits:b}"
                );
            }
        }
        assert_eq!(median_network(15).len(), 49);
        assert!(median_network(1).is_empty());
    }

    #[test]
    fn the_lane_sort_median_is_the_median_of_every_byte() {
        let mut byte = random_bytes(12345);
        for n in 1..=16 {
            // A length that is no multiple of the lanes, from an offset inside the frame.
            let len = 3 * 70 + 1;
            let frames: Vec<Vec<u8>> = (0..n).map(|_| (0..len).map(|_| byte()).collect()).collect();
            let refs: Vec<&[u8]> = frames.iter().map(|f| f.as_slice()).collect();
            let start = 5;
            let mut out = vec![0u8; len - start];
            median_into(&refs, start, &mut out);
            for (j, &m) in out.iter().enumerate() {
                let mut col: Vec<u8> = frames.iter().map(|f| f[start + j]).collect();
                col.sort();
                assert_eq!(m, col[n / 2], "n {n}, byte {j}");
            }
        }
        // And through the public median, split over threads.
        let frames: Vec<Vec<u8>> = (0..15)
            .map(|_| (0..3 * 41 * 23).map(|_| byte()).collect())
            .collect();
        let refs: Vec<&[u8]> = frames.iter().map(|f| f.as_slice()).collect();
        let bg = Background::median(&refs, 41, 23).unwrap();
        for i in 0..bg.bgr.len() {
            let mut col: Vec<u8> = frames.iter().map(|f| f[i]).collect();
            col.sort();
            assert_eq!(bg.bgr[i], col[7]);
        }
    }
}
