//! The hand-held camera's motion: how far the picture has moved against the clip's background
//! (the picture of what does not move), read off its texture, so that the ball's track can be
//! taken back to one fixed picture.
//!
//! A phone held in a hand moves its picture by a pixel or more (a sway near 1 Hz, a tremor near
//! 5 Hz, what the stabiliser leaves), and every detection moves with it: a 2 px shake bent the
//! flights enough to read r̂ 0.02 high and α̂ 0.8° off, with an `ok` verdict.
//!
//! The pose P of a frame I against the reference R (the background: [`CameraPose`], a shift d
//! and a roll θ about the frame's centre) is the least-squares one with a brightness gain g and
//! offset b (auto exposure): I(P(p)) ≈ g·R(p) + b over a few hundred textured pixels p of R (the
//! strongest gradient in each cell of a grid, spread over the frame), by Gauss–Newton with R's
//! gradient as the Jacobian, from the previous frame's pose. Pixels the model does not explain
//! (the ball, a hand, a person) are left out by their residual, beyond three MADs of the rest.
//! The roll is fitted where the samples tell it from a shift (texture away from the centre, in
//! more than one direction); else the pose is a shift alone.

use super::pose::CameraPose;

/// One textured pixel of the reference: where it is, its value and gradient.
#[derive(Debug, Clone, Copy)]
struct Sample {
    x: f64,
    y: f64,
    value: f64,
    gx: f64,
    gy: f64,
}

/// A picture's luma plane: `width` × `height` bytes in rows `stride` apart, as stored; read in
/// the displayed frame's coordinates through `orientation`.
#[derive(Debug, Clone, Copy)]
pub struct Luma<'a> {
    pub data: &'a [u8],
    pub stride: usize,
    pub width: usize,
    pub height: usize,
    pub orientation: crate::orientation::Orientation,
}

impl Luma<'_> {
    fn at(&self, x: usize, y: usize) -> f64 {
        self.data[y * self.stride + x] as f64
    }

    /// Bilinear value at the displayed point (x, y) (pixel centres at integers); None outside.
    fn sample(&self, x: f64, y: f64) -> Option<f64> {
        let o = self.orientation;
        let (u, v) = if o.transpose { (y, x) } else { (x, y) };
        let u = if o.flip_x {
            self.width as f64 - 1.0 - u
        } else {
            u
        };
        let v = if o.flip_y {
            self.height as f64 - 1.0 - v
        } else {
            v
        };
        if !(u >= 0.0 && v >= 0.0) {
            return None;
        }
        let (x0, y0) = (u.floor() as usize, v.floor() as usize);
        if x0 + 1 >= self.width || y0 + 1 >= self.height {
            return None;
        }
        let (ax, ay) = (u - x0 as f64, v - y0 as f64);
        let top = self.at(x0, y0) * (1.0 - ax) + self.at(x0 + 1, y0) * ax;
        let bottom = self.at(x0, y0 + 1) * (1.0 - ax) + self.at(x0 + 1, y0 + 1) * ax;
        Some(top * (1.0 - ay) + bottom * ay)
    }
}

impl Luma<'_> {
    /// The plane as displayed, rows packed: (bytes, width, height).
    pub fn displayed(&self) -> (Vec<u8>, usize, usize) {
        let packed: Vec<u8> = self
            .data
            .chunks(self.stride.max(1))
            .take(self.height)
            .flat_map(|row| &row[..self.width.min(row.len())])
            .copied()
            .collect();
        let mut out = Vec::new();
        self.orientation
            .apply(&packed, self.width, self.height, 1, &mut out);
        let (w, h) = self.orientation.displayed_size(self.width, self.height);
        (out, w, h)
    }
}

/// The luma of a BGR picture (BT.601 weights, 8 bits), for a reference.
pub fn luma_of_bgr(bgr: &[u8]) -> Vec<u8> {
    bgr.chunks_exact(3)
        .map(|p| ((29 * p[0] as u32 + 150 * p[1] as u32 + 77 * p[2] as u32 + 128) >> 8) as u8)
        .collect()
}

/// The grid's cell (px): one sample each.
const CELL_PX: usize = 24;
/// The least gradient (levels a pixel) a sample needs: an edge, not sensor noise.
const MIN_GRADIENT: f64 = 6.0;
/// Fewer textured samples than this, or too few along a direction, and the motion is not told.
const MIN_SAMPLES: usize = 40;
/// The least curvature along the weaker direction, in samples of [`MIN_GRADIENT`]: a frame
/// textured only along one direction (a bare wall and a floor's edge) cannot tell the other.
const MIN_WEAK_CURVATURE: f64 = 20.0 * MIN_GRADIENT * MIN_GRADIENT;
/// The least ratio of the structure tensor's eigenvalues: a room (a picture's frame, a door)
/// gives 0.2–0.3 on the renders and 0.3–0.45 on the two real clips; a bare wall under 0.04.
const MIN_ISOTROPY: f64 = 0.1;
/// The least share of the weaker shift's curvature a roll's must have (per ρ px at the corner)
/// for the roll to be fitted: a room's texture gives 0.6–0.7 on the renders, the room of
/// Tracker's real clip 0.16, a small picture about the centre alone 0.002.
const MIN_ROLL_SHARE: f64 = 0.05;
/// Gauss–Newton steps at most, and the step (px, at the corners) under which the pose has
/// settled.
const MAX_STEPS: usize = 12;
const SETTLED_PX: f64 = 1e-3;
/// The least residual (levels) a sample may have and still count: the codec's and the
/// sensor's noise.
const MIN_LIMIT: f64 = 4.0;
/// The largest shift the estimate follows from where the last frames carry it (px): beyond it
/// the linearisation is lost (a pan, a cut).
const MAX_STEP_PX: f64 = 3.0;

/// The largest roll (°) the estimate follows from one frame, or from a search, to the next:
/// the search's steps between rolls, and above the 0.3° a frame at 30 fps that a render's roll
/// of up to 1° turns at its fastest (8.9°/s).
const MAX_ROLL_STEP_DEG: f64 = 0.5;

/// The brightness gains a frame may have against the reference: auto exposure changes it by
/// tens of percent; a gain near 0 fits any featureless frame (a cut to grey) with its offset.
const GAIN_RANGE: (f64, f64) = (0.5, 2.0);

/// How far from the reference a frame with no lock is searched for (px, each way)…
const SEARCH_PX: usize = 12;
/// …with each sample's residual capped at this (levels)…
const SEARCH_CAP: f64 = 40.0;
/// …at the last roll, then (where the samples tell a roll and nothing fitted) at these off
/// it (°)…
const SEARCH_ROLLS_DEG: [f64; 7] = [0.0, -0.5, 0.5, -1.0, 1.0, -1.5, 1.5];
/// …and, when nothing was found, again after this many frames (the search costs a few
/// hundred fits' worth of samples).
const SEARCH_EVERY_FRAMES: usize = 5;

/// The camera's motion against a reference picture.
#[derive(Debug, Clone)]
pub struct CameraMotion {
    samples: Vec<Sample>,
    /// The still pose of the reference's frame (its centre).
    still: CameraPose,
    /// Whether the samples tell a roll from a shift.
    tells_roll: bool,
    /// The last pose measured, and whether it was the last frame's (the lock holds).
    last: Option<CameraPose>,
    /// The pose of the frame before the last, when both were measured: the camera's motion
    /// from one frame to the next, which the next frame's fit starts from.
    before_last: Option<CameraPose>,
    locked: bool,
    /// Frames to wait before the next wide search, after one that found nothing.
    search_in: usize,
}

impl CameraMotion {
    /// From the reference picture (a luma plane of `width` × `height`, displayed: the clip's
    /// background, which leaves out what moves): None when it has too little texture to tell a
    /// motion in both directions (a bare wall).
    pub fn new(reference: &[u8], width: usize, height: usize) -> Option<CameraMotion> {
        let samples = textured_samples(reference, width, height);
        let all: Vec<&Sample> = samples.iter().collect();
        let still = CameraPose::still(width, height);
        let tells_roll = tells_a_roll(&all, &still);
        (samples.len() >= MIN_SAMPLES && tells_both_directions(&all)).then_some(CameraMotion {
            samples,
            still,
            tells_roll,
            last: None,
            before_last: None,
            locked: false,
            search_in: 0,
        })
    }

    /// The same reference with nothing measured yet: the next frame is searched for afresh.
    pub fn restarted(self) -> CameraMotion {
        CameraMotion {
            last: None,
            before_last: None,
            locked: false,
            search_in: 0,
            ..self
        }
    }

    /// Where `frame`'s picture has been put against the reference: its shift (px, right and
    /// down) and roll; None when it cannot be told (too few samples agree, or the fit leaves the
    /// linear range). Followed from the last frame's pose; the first frame, and the first after
    /// the lock was lost, are searched for over whole pixels first (the reference is the median
    /// of half a second's frames, which a hand-held phone's first frame can be several px from).
    pub fn pose(&mut self, frame: Luma<'_>) -> Option<CameraPose> {
        let d = if self.locked {
            self.predicted().and_then(|start| self.fit(frame, start))
        } else if self.search_in == 0 {
            self.search_in = SEARCH_EVERY_FRAMES - 1;
            self.searched(frame)
        } else {
            // Between searches, from where it was last (the camera may have come back).
            self.search_in -= 1;
            self.last.and_then(|last| self.fit(frame, last))
        };
        self.before_last = if self.locked { self.last } else { None };
        self.locked = d.is_some();
        if d.is_some() {
            self.last = d;
            self.search_in = 0;
        }
        d
    }

    /// The next frame's pose as the last two measured ones move on (the camera's sway carries
    /// it 2–4 px a frame when it is wide); the last alone after a search.
    fn predicted(&self) -> Option<CameraPose> {
        let last = self.last?;
        Some(match self.before_last {
            Some(b) => CameraPose {
                dx: 2.0 * last.dx - b.dx,
                dy: 2.0 * last.dy - b.dy,
                roll: 2.0 * last.roll - b.roll,
                ..last
            },
            None => last,
        })
    }

    /// The pose fitted from the best whole-pixel shift, at the last roll, or (when the samples
    /// tell a roll and none fits there) at each of [`SEARCH_ROLLS_DEG`] off it in turn.
    fn searched(&self, frame: Luma<'_>) -> Option<CameraPose> {
        let last = self.last.map_or(0.0, |p| p.roll);
        let offsets = if self.tells_roll {
            &SEARCH_ROLLS_DEG[..]
        } else {
            &SEARCH_ROLLS_DEG[..1]
        };
        offsets.iter().find_map(|off| {
            let start = self.nearest_whole_shift(frame, last + off.to_radians())?;
            self.fit(frame, start)
        })
    }

    /// The whole-pixel shift within [`SEARCH_PX`] of none, or of the last shift measured, at
    /// `roll`, that best matches the samples: least sum of absolute residuals, each capped (the
    /// ball, a hand), about their mean (a change of exposure). A camera lost at the far end of a
    /// wide sway is still near its last shift; one lost in a cut may be back anywhere.
    fn nearest_whole_shift(&self, frame: Luma<'_>, roll: f64) -> Option<CameraPose> {
        let r = SEARCH_PX as i32;
        let last = self
            .last
            .map(|p| (p.dx.round() as i32, p.dy.round() as i32));
        let (lx, ly) = last.unwrap_or((0, 0));
        let mut best: Option<(f64, CameraPose)> = None;
        let mut e = Vec::with_capacity(self.samples.len());
        let about_none = (-r..=r).flat_map(|y| (-r..=r).map(move |x| (x, y)));
        // About the last shift, those not already about none.
        let about_last = (ly - r..=ly + r)
            .flat_map(|y| (lx - r..=lx + r).map(move |x| (x, y)))
            .filter(|&(x, y)| last.is_some() && (x.abs() > r || y.abs() > r));
        for (dx, dy) in about_none.chain(about_last) {
            let d = CameraPose {
                dx: dx as f64,
                dy: dy as f64,
                roll,
                ..self.still
            };
            e.clear();
            e.extend(
                self.samples
                    .iter()
                    .filter_map(|s| s.seen_in(&frame, &d).map(|v| v - s.value)),
            );
            if e.len() < MIN_SAMPLES {
                continue;
            }
            let mean = e.iter().sum::<f64>() / e.len() as f64;
            let cost = e
                .iter()
                .map(|v| (v - mean).abs().min(SEARCH_CAP))
                .sum::<f64>()
                / e.len() as f64;
            if best.is_none_or(|b| cost < b.0) {
                best = Some((cost, d));
            }
        }
        best.map(|b| b.1)
    }

    /// The pose that best explains `frame` from `start`, by Gauss–Newton (see the module's doc).
    fn fit(&self, frame: Luma<'_>, start: CameraPose) -> Option<CameraPose> {
        let (mut d, mut gain, mut bias) = (start, 1.0, 0.0);
        for _ in 0..MAX_STEPS {
            let residuals: Vec<Option<f64>> = self
                .samples
                .iter()
                .map(|s| s.seen_in(&frame, &d).map(|v| v - gain * s.value - bias))
                .collect();
            let mut sizes: Vec<f64> = residuals.iter().flatten().map(|e| e.abs()).collect();
            if sizes.len() < MIN_SAMPLES {
                return None;
            }
            sizes.sort_by(f64::total_cmp);
            let limit = (3.0 * 1.4826 * sizes[sizes.len() / 2]).max(MIN_LIMIT);
            let kept: Vec<(&Sample, f64)> = self
                .samples
                .iter()
                .zip(&residuals)
                .filter_map(|(s, e)| e.filter(|e| e.abs() <= limit).map(|e| (s, e)))
                .collect();
            // The samples that agree must still tell both directions (the texture left when
            // the ball, a hand or a person covers part of it).
            let agreeing: Vec<&Sample> = kept.iter().map(|k| k.0).collect();
            if kept.len() < MIN_SAMPLES || !tells_both_directions(&agreeing) {
                return None;
            }
            let with_roll = self.tells_roll && tells_a_roll(&agreeing, &self.still);
            let step = gauss_newton_step(&kept, &d, gain, with_roll)?;
            let moved = CameraPose {
                dx: d.dx - step.dx,
                dy: d.dy - step.dy,
                roll: d.roll - step.roll,
                ..d
            };
            gain += step.gain;
            bias += step.bias;
            let settled = moved.distance_px(&d) < SETTLED_PX;
            d = moved;
            if (d.dx - start.dx).hypot(d.dy - start.dy) > MAX_STEP_PX
                || (d.roll - start.roll).abs() > MAX_ROLL_STEP_DEG.to_radians()
                || !(GAIN_RANGE.0..=GAIN_RANGE.1).contains(&gain)
            {
                return None;
            }
            if settled {
                break;
            }
        }
        Some(d)
    }
}

/// One Gauss–Newton step of the pose fit: the shift and roll to take away from the pose, the
/// gain and offset to add.
struct Step {
    dx: f64,
    dy: f64,
    roll: f64,
    gain: f64,
    bias: f64,
}

/// The step from the `kept` samples and their residuals e = I(P(p)) − gR(p) − b at pose `d`.
///
/// ∂e/∂d = ∇I ≈ g·R(θ)∇R, ∂e/∂θ = ∇I·R′(θ)(p − c) ≈ g·∇R·(−(p − c)ᵧ, (p − c)ₓ) (the rotation
/// cancels), ∂e/∂g = −R, ∂e/∂b = −1; with the last two signs flipped in the rows, the solution
/// is (−Δd, −Δθ, Δg, Δb). Without `with_roll` the roll is held where it is.
fn gauss_newton_step(
    kept: &[(&Sample, f64)],
    d: &CameraPose,
    gain: f64,
    with_roll: bool,
) -> Option<Step> {
    let (sin, cos) = d.roll.sin_cos();
    let row = |s: &Sample| {
        let (gx, gy) = (cos * s.gx - sin * s.gy, sin * s.gx + cos * s.gy);
        let (u, v) = s.off_centre(d);
        [
            gain * gx,
            gain * gy,
            gain * (-s.gx * v + s.gy * u),
            s.value,
            1.0,
        ]
    };
    let mut ata = nalgebra::Matrix5::<f64>::zeros();
    let mut atb = nalgebra::Vector5::<f64>::zeros();
    for (s, e) in kept {
        let j = nalgebra::Vector5::from(row(s));
        ata += j * j.transpose();
        atb += j * *e;
    }
    if with_roll {
        let x = ata.lu().solve(&atb)?;
        return Some(Step {
            dx: x[0],
            dy: x[1],
            roll: x[2],
            gain: x[3],
            bias: x[4],
        });
    }
    // The roll held: its row and column left out.
    let x = ata
        .remove_row(2)
        .remove_column(2)
        .lu()
        .solve(&atb.remove_row(2))?;
    Some(Step {
        dx: x[0],
        dy: x[1],
        roll: 0.0,
        gain: x[2],
        bias: x[3],
    })
}

impl Sample {
    /// The sample's pixel centre in the tracker's coordinates (k + 0.5).
    fn centre(&self) -> (f64, f64) {
        (self.x + 0.5, self.y + 0.5)
    }

    /// Its offset from the pose's centre of roll (px).
    fn off_centre(&self, pose: &CameraPose) -> (f64, f64) {
        let (x, y) = self.centre();
        (x - pose.cx, y - pose.cy)
    }

    /// The frame's value where the camera at `pose` shows it; None outside.
    fn seen_in(&self, frame: &Luma<'_>, pose: &CameraPose) -> Option<f64> {
        if pose.roll == 0.0 {
            return frame.sample(self.x + pose.dx, self.y + pose.dy);
        }
        let (x, y) = pose.to_frame(self.centre());
        frame.sample(x - 0.5, y - 0.5)
    }
}

/// Whether `samples` tell a roll about `pose`'s centre apart from a shift: the roll's curvature
/// Σ(∇R·t)², t = (−(p − c)ᵧ, (p − c)ₓ)/ρ the turn of a point in px per ρ px of the corner's
/// (ρ the half-diagonal), once what a shift explains of it is taken away, is at least
/// [`MIN_ROLL_SHARE`] of what a shift along the weaker direction has. Texture only about the
/// centre, or only along one line through it, tells none.
fn tells_a_roll(samples: &[&Sample], pose: &CameraPose) -> bool {
    let rho = pose.cx.hypot(pose.cy).max(1.0);
    let mut m = nalgebra::Matrix3::<f64>::zeros();
    for s in samples {
        let (u, v) = s.off_centre(pose);
        let j = nalgebra::Vector3::new(s.gx, s.gy, (-s.gx * v + s.gy * u) / rho);
        m += j * j.transpose();
    }
    let shift = m.fixed_view::<2, 2>(0, 0).into_owned();
    let Some(inv) = shift.try_inverse() else {
        return false;
    };
    let cross = m.fixed_view::<2, 1>(0, 2).into_owned();
    let own = m[(2, 2)] - (cross.transpose() * inv * cross)[(0, 0)];
    let weak = nalgebra::SymmetricEigen::new(shift).eigenvalues.min();
    own >= MIN_ROLL_SHARE * weak
}

/// Whether `samples` tell a shift along every direction: the structure tensor Σ ∇R∇Rᵀ's
/// smaller eigenvalue is at least [`MIN_WEAK_CURVATURE`] and [`MIN_ISOTROPY`] of its larger. A
/// straight edge tells only the shift across it; a bare wall and a floor's edge, however many
/// samples they give, no more (their ratio on the renders: 0.007 to 0.033).
fn tells_both_directions(samples: &[&Sample]) -> bool {
    let (sxx, syy, sxy) = samples.iter().fold((0.0, 0.0, 0.0), |(a, b, c), s| {
        (a + s.gx * s.gx, b + s.gy * s.gy, c + s.gx * s.gy)
    });
    let (mean, half_gap) = (
        0.5 * (sxx + syy),
        (0.25 * (sxx - syy).powi(2) + sxy * sxy).sqrt(),
    );
    let (weak, strong) = (mean - half_gap, mean + half_gap);
    weak >= MIN_WEAK_CURVATURE && weak >= MIN_ISOTROPY * strong
}

/// The pixel of strongest gradient in each cell of the grid, where it is strong enough.
///
/// The central differences are compared as whole numbers, (2∇)² in levels², which orders the
/// pixels as ∇² does (the first of equals kept): the scan visits every pixel of the picture.
fn textured_samples(r: &[u8], width: usize, height: usize) -> Vec<Sample> {
    let mut out = Vec::new();
    if width < 3 || height < 3 || r.len() < width * height {
        return out;
    }
    let at = |x: usize, y: usize| i32::from(r[y * width + x]);
    // ∇² ≥ MIN_GRADIENT² ⇔ (2∇)² ≥ 4·MIN_GRADIENT².
    let least = (4.0 * MIN_GRADIENT * MIN_GRADIENT).ceil() as i32;
    for cy in (1..height - 1).step_by(CELL_PX) {
        for cx in (1..width - 1).step_by(CELL_PX) {
            let mut best: Option<(i32, usize, usize)> = None;
            for y in cy..(cy + CELL_PX).min(height - 1) {
                let (up, row, down) = (
                    &r[(y - 1) * width..],
                    &r[y * width..],
                    &r[(y + 1) * width..],
                );
                for x in cx..(cx + CELL_PX).min(width - 1) {
                    let gx2 = i32::from(row[x + 1]) - i32::from(row[x - 1]);
                    let gy2 = i32::from(down[x]) - i32::from(up[x]);
                    let g2 = gx2 * gx2 + gy2 * gy2;
                    if g2 >= least && best.is_none_or(|b| g2 > b.0) {
                        best = Some((g2, x, y));
                    }
                }
            }
            out.extend(best.map(|(_, x, y)| Sample {
                x: x as f64,
                y: y as f64,
                value: at(x, y) as f64,
                gx: 0.5 * (at(x + 1, y) - at(x - 1, y)) as f64,
                gy: 0.5 * (at(x, y + 1) - at(x, y - 1)) as f64,
            }));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shift alone of the pose of `frame`.
    fn offset(motion: &mut CameraMotion, frame: Luma<'_>) -> Option<(f64, f64)> {
        motion.pose(frame).map(|p| p.shift())
    }

    /// A room's wall with a framed picture and a door's edge (luma), its edges spread over
    /// 3 px as a phone's optics and demosaicing spread them, moved by `d` px, the brightness
    /// scaled by `gain`, with a "ball" disc at `ball`.
    pub(super) fn scene(w: usize, h: usize, d: (f64, f64), gain: f64, ball: (f64, f64)) -> Vec<u8> {
        posed_scene(w, h, CameraPose::shifted(w, h, d), gain, ball)
    }

    /// [`scene`] as a camera at `pose` shows it (the ball at `ball` in the scene).
    fn posed_scene(w: usize, h: usize, pose: CameraPose, gain: f64, ball: (f64, f64)) -> Vec<u8> {
        // 0 outside, 1 inside the band lo < u < hi, ramped over 3 px at each end.
        let band = |u: f64, lo: f64, hi: f64| {
            ((u - lo) / 3.0 + 0.5)
                .clamp(0.0, 1.0)
                .min(((hi - u) / 3.0 + 0.5).clamp(0.0, 1.0))
        };
        let value = |x: f64, y: f64| -> f64 {
            // The scene's point this pixel shows (pixel centres at k + 0.5).
            let (x, y) = pose.to_background((x + 0.5, y + 0.5));
            let (x, y) = (x - 0.5, y - 0.5);
            let ball_cover = (16.0 - (x - ball.0).hypot(y - ball.1) + 0.5).clamp(0.0, 1.0);
            let frame = band(x, 60.0, 220.0) * band(y, 40.0, 160.0);
            let inside = band(x, 72.0, 208.0) * band(y, 52.0, 148.0);
            let door = band(x, 340.0, 352.0);
            let floor = band(y, 200.0 + 0.05 * x, 1e9);
            let mut v = 170.0 + 0.05 * y;
            v += (40.0 - v) * frame;
            v += (120.0 - v) * inside;
            v += (80.0 - v) * door;
            v += (60.0 - v) * floor;
            v + (230.0 - v) * ball_cover
        };
        let mut out = vec![0u8; w * h];
        for y in 0..h {
            for x in 0..w {
                out[y * w + x] = (gain * value(x as f64, y as f64)).round().clamp(0.0, 255.0) as u8;
            }
        }
        out
    }

    fn luma(data: &[u8], w: usize, h: usize) -> Luma<'_> {
        Luma {
            data,
            stride: w,
            width: w,
            height: h,
            orientation: crate::orientation::Orientation::IDENTITY,
        }
    }

    #[test]
    fn a_moved_picture_is_measured_to_a_twentieth_of_a_pixel_whatever_the_ball_and_exposure() {
        let (w, h) = (400, 280);
        let first = scene(w, h, (0.0, 0.0), 1.0, (120.0, 180.0));
        let mut motion = CameraMotion::new(&first, w, h).unwrap();
        // A sway, the ball elsewhere each frame, the exposure drifting by 6 %.
        for k in 1..30 {
            let t = k as f64 / 30.0;
            let d = (1.8 * (6.0 * t).sin(), -1.2 * (4.0 * t).sin());
            let gain = 1.0 + 0.06 * (3.0 * t).sin();
            let frame = scene(
                w,
                h,
                d,
                gain,
                (120.0 + 6.0 * k as f64, 180.0 - 4.0 * k as f64),
            );
            let got = offset(&mut motion, luma(&frame, w, h)).unwrap();
            assert!(
                (got.0 - d.0).abs() < 0.05 && (got.1 - d.1).abs() < 0.05,
                "frame {k}: {got:?} for {d:?}"
            );
        }
    }

    #[test]
    fn a_rolled_picture_is_measured_to_a_hundredth_of_a_degree() {
        // A hand's roll of up to 1.2° with its sway: the corners of this frame move by up to
        // 5 px against the centre, and by more than a shift alone can explain.
        let (w, h) = (400, 280);
        let still = CameraPose::still(w, h);
        let first = scene(w, h, (0.0, 0.0), 1.0, (120.0, 180.0));
        let mut motion = CameraMotion::new(&first, w, h).unwrap();
        assert!(motion.tells_roll);
        for k in 1..30 {
            let t = k as f64 / 30.0;
            let truth = CameraPose {
                dx: 1.8 * (6.0 * t).sin(),
                dy: -1.2 * (4.0 * t).sin(),
                roll: 1.2f64.to_radians() * (5.0 * t).sin(),
                ..still
            };
            let ball = (120.0 + 6.0 * k as f64, 180.0 - 4.0 * k as f64);
            let frame = posed_scene(w, h, truth, 1.0 + 0.06 * (3.0 * t).sin(), ball);
            let got = motion.pose(luma(&frame, w, h)).unwrap();
            assert!(
                got.distance_px(&truth) < 0.1
                    && (got.roll - truth.roll).abs() < 0.01f64.to_radians(),
                "frame {k}: {got:?} for {truth:?}"
            );
        }
        // A first frame 1.3° and 6 px off (beyond one frame's fit) is found by the search.
        let mut motion = CameraMotion::new(&first, w, h).unwrap();
        let truth = CameraPose {
            dx: 6.0,
            dy: -3.0,
            roll: -1.3f64.to_radians(),
            ..still
        };
        let got = motion
            .pose(luma(&posed_scene(w, h, truth, 1.0, (200.0, 90.0)), w, h))
            .unwrap();
        assert!(got.distance_px(&truth) < 0.1, "{got:?} for {truth:?}");
    }

    #[test]
    fn texture_about_the_centre_alone_tells_no_roll() {
        // The framed picture alone, shrunk about the frame's centre: its shift is told, its
        // turn hardly (the samples are all near the centre); the pose is then a shift alone.
        let (w, h) = (400, 280);
        let mut small = vec![170u8; w * h];
        for y in 120..160 {
            for x in 180..220 {
                small[y * w + x] = if (125..155).contains(&y) && (185..215).contains(&x) {
                    120
                } else {
                    40
                };
            }
        }
        let samples = textured_samples(&small, w, h);
        let all: Vec<&Sample> = samples.iter().collect();
        assert!(!tells_a_roll(&all, &CameraPose::still(w, h)));
    }

    #[test]
    fn a_bare_wall_cannot_tell_the_motion() {
        // Only the floor's edge and a vertical light gradient: nothing tells a move along x.
        let (w, h) = (400, 280);
        let mut bare = vec![0u8; w * h];
        for y in 0..h {
            for x in 0..w {
                bare[y * w + x] = if y > 200 { 60 } else { (170 + y / 20) as u8 };
            }
        }
        assert!(CameraMotion::new(&bare, w, h).is_none());
    }

    #[test]
    fn a_still_camera_reads_no_motion() {
        let (w, h) = (400, 280);
        let first = scene(w, h, (0.0, 0.0), 1.0, (120.0, 180.0));
        let mut motion = CameraMotion::new(&first, w, h).unwrap();
        let later = scene(w, h, (0.0, 0.0), 1.0, (240.0, 100.0));
        let d = offset(&mut motion, luma(&later, w, h)).unwrap();
        assert!(d.0.abs() < 0.01 && d.1.abs() < 0.01, "{d:?}");
    }

    #[test]
    fn a_first_frame_several_pixels_off_is_found_and_a_lost_lock_found_again() {
        // The reference is half a second's median: a hand-held phone's first frame can be 7 px
        // from it, beyond the 3 px a frame's fit follows (it was unmeasured until the sway came
        // back within 3 px of none).
        let (w, h) = (400, 280);
        let reference = scene(w, h, (0.0, 0.0), 1.0, (120.0, 180.0));
        let mut motion = CameraMotion::new(&reference, w, h).unwrap();
        let near = |got: Option<(f64, f64)>, d: (f64, f64)| {
            got.is_some_and(|g| (g.0 - d.0).abs() < 0.05 && (g.1 - d.1).abs() < 0.05)
        };
        let d = (6.3, -4.6);
        let got = offset(
            &mut motion,
            luma(&scene(w, h, d, 1.04, (200.0, 90.0)), w, h),
        );
        assert!(near(got, d), "{got:?} for {d:?}");
        // A frame that tells nothing (a cut to grey), then the picture 13 px from the last
        // (within 12 px of none, where the search also looks).
        assert!(offset(&mut motion, luma(&vec![128u8; w * h], w, h)).is_none());
        let d = (-2.2, 8.1);
        let got = offset(&mut motion, luma(&scene(w, h, d, 1.0, (150.0, 60.0)), w, h));
        assert!(near(got, d), "{got:?} for {d:?}");
        // Followed out to 21 px, lost, and found again 24 px from none (6 px from the last
        // shift): a wide sway lost at its far end.
        let walk = [
            (0.0, 9.5),
            (2.3, 10.8),
            (4.6, 12.0),
            (6.9, 13.2),
            (9.2, 14.3),
            (11.5, 15.3),
            (13.8, 16.0),
        ];
        for d in walk {
            let got = offset(&mut motion, luma(&scene(w, h, d, 1.0, (150.0, 60.0)), w, h));
            assert!(near(got, d), "{got:?} for {d:?}");
        }
        assert!(offset(&mut motion, luma(&vec![128u8; w * h], w, h)).is_none());
        let d = (19.0, 13.9);
        let got = offset(
            &mut motion,
            luma(&scene(w, h, d, 1.0, (250.0, 200.0)), w, h),
        );
        assert!(near(got, d), "{got:?} for {d:?}");
    }
}
