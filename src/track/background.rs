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
        let n = frames.len();
        let len = width * height * 3;
        if n == 0 || frames.iter().any(|f| f.len() != len) {
            return None;
        }
        let mut bgr = vec![0u8; len];
        // The per-byte medians are independent: split the frame over the machine's cores (this
        // pass runs before tracking starts, so it is all waiting time).
        let threads = std::thread::available_parallelism()
            .map_or(1, |t| t.get())
            .clamp(1, 8);
        let chunk = len.div_ceil(threads).max(1);
        std::thread::scope(|scope| {
            for (c, out) in bgr.chunks_mut(chunk).enumerate() {
                scope.spawn(move || {
                    let mut col = vec![0u8; n];
                    for (j, o) in out.iter_mut().enumerate() {
                        let i = c * chunk + j;
                        for (k, f) in frames.iter().enumerate() {
                            col[k] = f[i];
                        }
                        let (_, m, _) = col.select_nth_unstable(n / 2);
                        *o = *m;
                    }
                });
            }
        });
        // Noise: median absolute deviation of a sparse sample of bytes.
        let mut dev: Vec<u8> = Vec::new();
        for f in frames {
            for i in (0..len).step_by(97) {
                dev.push(f[i].abs_diff(bgr[i]));
            }
        }
        let noise = if dev.is_empty() {
            0.0
        } else {
            let k = dev.len() / 2;
            *dev.select_nth_unstable(k).1 as f64
        };
        Some(Background {
            bgr,
            width,
            height,
            noise,
        })
    }

    pub fn image(&self) -> Image<'_> {
        Image {
            bgr: &self.bgr,
            width: self.width,
            height: self.height,
        }
    }
}
