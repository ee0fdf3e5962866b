//! The background model: the per-pixel median of frames sampled from the clip, so that a ball
//! that moves is never part of it and a static object (a box the colour of the ball) always is.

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
    /// (the median absolute deviation of a sparse sample of their bytes; 0 without frames).
    pub fn with_noise(bgr: Vec<u8>, width: usize, height: usize, frames: &[&[u8]]) -> Self {
        let mut dev: Vec<u8> = Vec::new();
        for f in frames {
            for (a, b) in f.iter().zip(&bgr).step_by(97) {
                dev.push(a.abs_diff(*b));
            }
        }
        let noise = if dev.is_empty() {
            0.0
        } else {
            let k = dev.len() / 2;
            *dev.select_nth_unstable(k).1 as f64
        };
        Background {
            bgr,
            width,
            height,
            noise,
        }
    }

    pub fn image(&self) -> Image<'_> {
        Image {
            bgr: &self.bgr,
            width: self.width,
            height: self.height,
        }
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
/// Odd–even transposition sort: n rounds of compare-and-swap between neighbours sort n values;
/// done on [`LANES`] bytes at a time it is several times faster than a selection per byte.
fn median_into(frames: &[&[u8]], start: usize, out: &mut [u8]) {
    let n = frames.len();
    let mut block = vec![[0u8; LANES]; n];
    for (b, dst) in out.chunks_mut(LANES).enumerate() {
        let at = start + b * LANES;
        let len = dst.len();
        for (row, f) in block.iter_mut().zip(frames) {
            row[..len].copy_from_slice(&f[at..at + len]);
        }
        for round in 0..n {
            for k in (round % 2..n.saturating_sub(1)).step_by(2) {
                let (lo, hi) = block.split_at_mut(k + 1);
                let (a, b) = (&mut lo[k], &mut hi[0]);
                for l in 0..LANES {
                    let (x, y) = (a[l], b[l]);
                    a[l] = x.min(y);
                    b[l] = x.max(y);
                }
            }
        }
        dst.copy_from_slice(&block[n / 2][..len]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lane_sort_median_is_the_median_of_every_byte() {
        let mut seed = 12345u64;
        let mut byte = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 56) as u8
        };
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
