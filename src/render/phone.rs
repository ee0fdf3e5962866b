//! What phone footage holds that a clean render does not (issue 12): a hand holding the ball
//! before the drop, an arm reaching in after the bounces, the floor at the frame's bottom edge,
//! a light wall, every frame doubled (a 30 fps clip exported at 60), auto-exposure and
//! white-balance drift, and outdoor sound (traffic, footsteps, voices). Each is exact: the truth
//! files say where the ball is, whether it is held, and what the sound holds.

/// Skin (BGR), lit from above: the top of a shape this much brighter than its bottom.
const SKIN_BGR: [f64; 3] = [118.0, 156.0, 212.0];
const SKIN_SHADING: f64 = 0.18;

/// The conditions of one render; the default is none of them.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Phone {
    /// The ball is held under a hand this long (s) before it is let go; the motion starts then.
    pub hold_s: f64,
    /// An arm reaches in from the right at this time (s), toward the ball but never over it.
    pub arm_at_s: Option<f64>,
    /// The surface at the frame's bottom edge: the ball's lower part is cut off at each bounce.
    pub floor_at_edge: bool,
    /// A light wall behind the ball (a white ball on it has little contrast).
    pub light_wall: bool,
    /// Every frame shown twice (the second a copy of the first).
    pub doubled: bool,
    /// The camera's exposure and white balance drift (±7 % brightness, ±3 % blue against red).
    pub auto_exposure: bool,
    /// Outdoor sound: traffic noise 20 dB under the bounces, footsteps and voices.
    pub outdoor_sound: bool,
    /// One frame exposed for another fraction of the frame interval (frame, fraction), as auto
    /// exposure steps or a clip's last frame is: its exposure ends with the others'.
    pub odd_exposure: Option<(usize, f64)>,
    /// One frame taken this long after its frame's time (frame, s; before it when negative), its
    /// exposure the others': as a phone's last frame can be.
    pub late_frame: Option<(usize, f64)>,
    /// The microphone this far from the impacts (m): each click is heard that distance over the
    /// speed of sound later ([`SPEED_OF_SOUND_MPS`]), as a phone on a table or a tripod hears it.
    pub mic_distance_m: f64,
    /// The camera held in a hand: the whole picture moves by up to about this much (px), a sway
    /// near 1.2 Hz and a tremor near 5 Hz, as a phone's picture does after its stabiliser.
    pub shake_px: f64,
    /// The hand-held camera also rolls about its axis by up to about this much (°), a sway near
    /// 0.7 Hz and a tremor near 4 Hz: the picture turns about its centre.
    pub roll_deg: f64,
    /// A room behind the ball rather than a bare wall: a framed picture and a door's edge, the
    /// texture that shows the camera's motion.
    pub room: bool,
}

/// The speed of sound in air at 20 °C (m/s).
pub const SPEED_OF_SOUND_MPS: f64 = 343.0;

impl Phone {
    /// The motion's own time at scene time `t` (s): 0 while the ball is held.
    pub fn motion_time(&self, t: f64) -> f64 {
        (t - self.hold_s).max(0.0)
    }

    /// Whether the ball is still in the hand at `t`.
    pub fn held(&self, t: f64) -> bool {
        t < self.hold_s
    }

    /// The frame whose picture frame `k` shows.
    pub fn content_frame(&self, k: usize) -> usize {
        if self.doubled {
            k - k % 2
        } else {
            k
        }
    }

    /// How a held hand moves the ball (px) at `t`, for a ball `d` px wide: a sway of a quarter
    /// diameter at about 1 Hz and a tremor of a few px at 3–5 Hz, both stilled over the last
    /// 0.3 s so that the fall starts from rest where the hand let go.
    pub fn tremor_px(&self, t: f64, d: f64) -> (f64, f64) {
        if !self.held(t) {
            return (0.0, 0.0);
        }
        let fade = ((self.hold_s - t) / 0.3).min(1.0);
        let (sway, tremor) = (0.25 * d * fade, 0.04 * d * fade);
        let tau = std::f64::consts::TAU;
        (
            sway * (tau * 0.8 * t).sin() + tremor * (tau * 3.1 * t).sin(),
            0.6 * sway * (tau * 1.1 * t + 0.7).sin() + 0.7 * tremor * (tau * 4.7 * t + 1.0).sin(),
        )
    }

    /// How far the hand-held camera has moved the picture at `t` (px, right and down).
    pub fn camera_offset_px(&self, t: f64) -> (f64, f64) {
        let a = self.shake_px;
        let tau = std::f64::consts::TAU;
        (
            a * (0.8 * (tau * 1.3 * t).sin() + 0.2 * (tau * 4.7 * t + 0.4).sin()),
            a * (0.8 * (tau * 1.1 * t + 1.2).sin() + 0.2 * (tau * 5.9 * t + 2.1).sin()),
        )
    }

    /// How far the hand-held camera has turned the picture at `t` (rad, clockwise as displayed:
    /// x toward y).
    pub fn camera_roll_rad(&self, t: f64) -> f64 {
        let a = self.roll_deg.to_radians();
        let tau = std::f64::consts::TAU;
        a * (0.8 * (tau * 0.7 * t + 0.5).sin() + 0.2 * (tau * 4.3 * t + 1.7).sin())
    }

    /// The gains (B, G, R) of auto exposure and white balance at `t`.
    pub fn gains(&self, t: f64) -> [f64; 3] {
        if !self.auto_exposure {
            return [1.0; 3];
        }
        let tau = std::f64::consts::TAU;
        let level = 1.0 + 0.07 * (tau * t / 2.3).sin();
        let balance = 0.03 * (tau * t / 3.1 + 0.5).sin();
        [level * (1.0 + balance), level, level * (1.0 - balance)]
    }
}

/// Multiplies every pixel of a BGR frame by `gains`.
pub fn apply_gains(buf: &mut [u8], gains: [f64; 3]) {
    if gains == [1.0; 3] {
        return;
    }
    let lut: Vec<[u8; 256]> = gains
        .iter()
        .map(|g| {
            let mut t = [0u8; 256];
            for (v, out) in t.iter_mut().enumerate() {
                *out = (v as f64 * g).round().clamp(0.0, 255.0) as u8;
            }
            t
        })
        .collect();
    for px in buf.chunks_exact_mut(3) {
        for c in 0..3 {
            px[c] = lut[c][px[c] as usize];
        }
    }
}

/// A light painted wall (BGR) as a phone exposes it indoors (about 200 of 255, where a white
/// ball in the same light is 245), faintly textured and lit from above.
pub fn light_wall(width: usize, height: usize) -> Vec<u8> {
    let mut v = vec![0u8; width * height * 3];
    for y in 0..height {
        for x in 0..width {
            let t = ((x * 7 + y * 13) % 17) as f64 / 17.0;
            let g = 206.0 - 12.0 * (y as f64 / height as f64) + 4.0 * t;
            let i = 3 * (y * width + x);
            v[i] = (g - 6.0) as u8;
            v[i + 1] = (g - 2.0) as u8;
            v[i + 2] = g as u8;
        }
    }
    v
}

/// Paints a room's fixed things over a wall (BGR): a framed picture in the upper left and a
/// door's dark edge on the right, from the top to the bottom of the frame. Their edges ramp
/// over 3 px, as a phone's optics and demosaicing spread an edge.
pub fn room(buf: &mut [u8], width: usize, height: usize) {
    let (w, h) = (width as f64, height as f64);
    // 1 inside lo < u < hi, 0 outside, ramped over 3 px at each end.
    let band = |u: f64, lo: f64, hi: f64| {
        ((u - lo) / 3.0 + 0.5)
            .clamp(0.0, 1.0)
            .min(((hi - u) / 3.0 + 0.5).clamp(0.0, 1.0))
    };
    let things: [(f64, f64, f64, f64, [f64; 3]); 3] = [
        (0.1 * w, 0.1 * h, 0.4 * w, 0.4 * h, [40.0, 45.0, 50.0]),
        (
            0.1 * w + w / 60.0,
            0.1 * h + h / 40.0,
            0.4 * w - w / 60.0,
            0.4 * h - h / 40.0,
            [150.0, 120.0, 90.0],
        ),
        (
            0.85 * w,
            -10.0,
            0.85 * w + w / 40.0,
            h + 10.0,
            [70.0, 80.0, 95.0],
        ),
    ];
    for y in 0..height {
        for x in 0..width {
            let (u, v) = (x as f64 + 0.5, y as f64 + 0.5);
            let i = 3 * (y * width + x);
            for (x0, y0, x1, y1, bgr) in things {
                let cover = band(u, x0, x1) * band(v, y0, y1);
                if cover > 0.0 {
                    for c in 0..3 {
                        buf[i + c] =
                            (buf[i + c] as f64 * (1.0 - cover) + bgr[c] * cover).round() as u8;
                    }
                }
            }
        }
    }
}

/// Channel `c` of pixel (x, y) of a BGR picture, the nearest edge pixel outside it.
fn edge_repeated(
    src: &[u8],
    width: usize,
    height: usize,
) -> impl Fn(isize, isize, usize) -> f64 + '_ {
    move |x, y, c| {
        let (x, y) = (
            x.clamp(0, width as isize - 1) as usize,
            y.clamp(0, height as isize - 1) as usize,
        );
        src[3 * (y * width + x) + c] as f64
    }
}

/// The picture moved by `offset` px (right and down), resampled bilinearly; the strip it
/// uncovers at the edges repeats the edge.
pub fn shift_picture(buf: &mut [u8], width: usize, offset: (f64, f64)) {
    let height = buf.len() / (3 * width);
    let src = buf.to_vec();
    let at = edge_repeated(&src, width, height);
    let (fx, fy) = (offset.0.floor(), offset.1.floor());
    let (ax, ay) = (offset.0 - fx, offset.1 - fy);
    for y in 0..height {
        let y0 = y as isize - fy as isize - 1;
        for x in 0..width {
            let x0 = x as isize - fx as isize - 1;
            for c in 0..3 {
                let top = at(x0, y0, c) * ax + at(x0 + 1, y0, c) * (1.0 - ax);
                let bottom = at(x0, y0 + 1, c) * ax + at(x0 + 1, y0 + 1, c) * (1.0 - ax);
                buf[3 * (y * width + x) + c] = (top * ay + bottom * (1.0 - ay)).round() as u8;
            }
        }
    }
}

/// Where the camera that moved the picture by `offset` (px, right and down) and turned it by
/// `roll` (rad, x toward y) about the centre of a `width` × `height` frame shows the point `p` of
/// the unmoved picture.
pub fn moved_point(
    p: (f64, f64),
    width: usize,
    height: usize,
    offset: (f64, f64),
    roll: f64,
) -> (f64, f64) {
    let (cx, cy) = (width as f64 / 2.0, height as f64 / 2.0);
    let (sin, cos) = roll.sin_cos();
    let (u, v) = (p.0 - cx, p.1 - cy);
    (
        cx + cos * u - sin * v + offset.0,
        cy + sin * u + cos * v + offset.1,
    )
}

/// Moves and turns the whole picture as [`moved_point`] does (bilinear, the edge pixels
/// repeated outside); without a roll, [`shift_picture`].
pub fn move_picture(buf: &mut [u8], width: usize, offset: (f64, f64), roll: f64) {
    if roll == 0.0 {
        shift_picture(buf, width, offset);
        return;
    }
    let height = buf.len() / (3 * width);
    let src = buf.to_vec();
    let at = edge_repeated(&src, width, height);
    let (cx, cy) = (width as f64 / 2.0, height as f64 / 2.0);
    let (sin, cos) = roll.sin_cos();
    for y in 0..height {
        for x in 0..width {
            // The unmoved point this pixel's centre shows (pixel centres at k + 0.5).
            let (u, v) = (
                x as f64 + 0.5 - offset.0 - cx,
                y as f64 + 0.5 - offset.1 - cy,
            );
            let (sx, sy) = (cx + cos * u + sin * v - 0.5, cy - sin * u + cos * v - 0.5);
            let (fx, fy) = (sx.floor(), sy.floor());
            let (ax, ay) = (sx - fx, sy - fy);
            let (x0, y0) = (fx as isize, fy as isize);
            for c in 0..3 {
                let top = at(x0, y0, c) * (1.0 - ax) + at(x0 + 1, y0, c) * ax;
                let bottom = at(x0, y0 + 1, c) * (1.0 - ax) + at(x0 + 1, y0 + 1, c) * ax;
                buf[3 * (y * width + x) + c] = (top * (1.0 - ay) + bottom * ay).round() as u8;
            }
        }
    }
}

/// A shape of skin: its distance function (px, negative inside) over the pixels of a box.
struct Shape<'a> {
    x0: f64,
    y0: f64,
    x1: f64,
    y1: f64,
    distance: &'a dyn Fn(f64, f64) -> f64,
}

/// Paints `shape` in skin over `buf`, anti-aliased over its edge pixel and shaded from its top
/// (y0) to its bottom (y1).
fn paint(buf: &mut [u8], width: usize, shape: &Shape) {
    let height = buf.len() / (3 * width);
    let (xa, xb) = (
        shape.x0.floor().max(0.0) as usize,
        (shape.x1.ceil().max(0.0) as usize).min(width),
    );
    let (ya, yb) = (
        shape.y0.floor().max(0.0) as usize,
        (shape.y1.ceil().max(0.0) as usize).min(height),
    );
    let span = (shape.y1 - shape.y0).max(1.0);
    for y in ya..yb {
        let light = 1.0 + SKIN_SHADING * (0.5 - (y as f64 + 0.5 - shape.y0) / span);
        for x in xa..xb {
            let d = (shape.distance)(x as f64 + 0.5, y as f64 + 0.5);
            let cover = (0.5 - d).clamp(0.0, 1.0);
            if cover == 0.0 {
                continue;
            }
            let i = 3 * (y * width + x);
            for c in 0..3 {
                let skin = (SKIN_BGR[c] * light).min(255.0);
                buf[i + c] = (buf[i + c] as f64 * (1.0 - cover) + skin * cover).round() as u8;
            }
        }
    }
}

/// Distance (px) from (x, y) to the capsule of radius `r` around the segment a–b.
fn capsule(x: f64, y: f64, a: (f64, f64), b: (f64, f64), r: f64) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = (dx * dx + dy * dy).max(1e-12);
    let s = (((x - a.0) * dx + (y - a.1) * dy) / len2).clamp(0.0, 1.0);
    (x - a.0 - s * dx).hypot(y - a.1 - s * dy) - r
}

/// A segment a–b with a radius (px): the pieces a hand and an arm are made of.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capsule {
    pub a: (f64, f64),
    pub b: (f64, f64),
    pub r: f64,
}

impl Capsule {
    fn covers(&self, x: f64, y: f64) -> bool {
        capsule(x, y, self.a, self.b, self.r) < 0.0
    }
}

/// Paints `shapes` in skin.
pub fn paint_all(buf: &mut [u8], width: usize, shapes: &[Capsule]) {
    for c in shapes {
        paint_capsule(buf, width, c.a, c.b, c.r);
    }
}

/// The fraction of a ball's disc (centre `c`, diameter `d`, px) inside a `width`×`height`
/// frame and under none of `shapes`: how much of it a camera sees.
pub fn visible_fraction(
    c: (f64, f64),
    d: f64,
    width: usize,
    height: usize,
    shapes: &[Capsule],
) -> f64 {
    const N: usize = 24;
    let (mut inside, mut seen) = (0usize, 0usize);
    for i in 0..N {
        for j in 0..N {
            let u = (2.0 * (i as f64 + 0.5) / N as f64 - 1.0) * 0.5 * d;
            let v = (2.0 * (j as f64 + 0.5) / N as f64 - 1.0) * 0.5 * d;
            if u.hypot(v) > 0.5 * d {
                continue;
            }
            inside += 1;
            let (x, y) = (c.0 + u, c.1 + v);
            let in_frame = x >= 0.0 && y >= 0.0 && x < width as f64 && y < height as f64;
            if in_frame && !shapes.iter().any(|s| s.covers(x, y)) {
                seen += 1;
            }
        }
    }
    seen as f64 / inside.max(1) as f64
}

fn paint_capsule(buf: &mut [u8], width: usize, a: (f64, f64), b: (f64, f64), r: f64) {
    let distance = |x: f64, y: f64| capsule(x, y, a, b, r);
    paint(
        buf,
        width,
        &Shape {
            x0: a.0.min(b.0) - r - 1.0,
            y0: a.1.min(b.1) - r - 1.0,
            x1: a.0.max(b.0) + r + 1.0,
            y1: a.1.max(b.1) + r + 1.0,
            distance: &distance,
        },
    );
}

/// A hand gripping a ball of diameter `d` centred at `ball` from above: the palm over it and four
/// fingers down its front to below its middle. After the release (`since_release_s` ≥ 0) the
/// fingers open and the hand moves out of the frame at 2.5 ball diameters per 0.1 s: up, or,
/// when it `tossed` the ball up, to the side (a hand rising after the ball it tossed would
/// overtake it).
pub fn hand(ball: (f64, f64), d: f64, since_release_s: f64, tossed: bool) -> Vec<Capsule> {
    let away = if since_release_s > 0.0 {
        25.0 * d * since_release_s
    } else {
        0.0
    };
    let open = (since_release_s / 0.08).clamp(0.0, 1.0);
    let (cx, cy) = if tossed {
        (ball.0 + away, ball.1)
    } else {
        (ball.0, ball.1 - away)
    };
    // The palm: a wide capsule above the ball.
    let mut shapes = vec![Capsule {
        a: (cx - 0.45 * d, cy - 0.75 * d),
        b: (cx + 0.45 * d, cy - 0.75 * d),
        r: 0.38 * d,
    }];
    // Fingers: from the palm's front edge down over the ball, splaying outward once open.
    for k in 0..4 {
        let u = (k as f64 - 1.5) / 1.5;
        let root = (cx + 0.42 * d * u, cy - 0.5 * d);
        let reach = 0.72 * d * (1.0 - 0.6 * open);
        let tip = (root.0 + (0.15 + 0.5 * open) * d * u, root.1 + reach);
        shapes.push(Capsule {
            a: root,
            b: tip,
            r: 0.11 * d,
        });
    }
    shapes
}

/// An arm reaching in from the right edge of a frame `width` px wide along the row `y` (px),
/// its hand's tip at `tip_x`: a forearm 1.5 ball diameters thick with a hand at its end, for a
/// ball `d` px wide.
pub fn arm(width: usize, y: f64, tip_x: f64, d: f64) -> Vec<Capsule> {
    let w = width as f64;
    let mut shapes = vec![
        Capsule {
            a: (tip_x + 2.2 * d, y - 0.3 * d),
            b: (w + 4.0 * d, y - 1.2 * d),
            r: 0.75 * d,
        },
        Capsule {
            a: (tip_x + 0.6 * d, y),
            b: (tip_x + 2.0 * d, y - 0.2 * d),
            r: 0.5 * d,
        },
    ];
    for k in 0..4 {
        let dy = (k as f64 - 1.5) * 0.22 * d;
        shapes.push(Capsule {
            a: (tip_x + 0.8 * d, y + dy),
            b: (tip_x + 0.12 * d, y + dy + 0.1 * d),
            r: 0.1 * d,
        });
    }
    shapes
}

/// Adds outdoor sound to `x` (at `sr`, `duration_s` long), its loudness against `bounce`, the
/// peak amplitude of a middling bounce: traffic noise 20 dB under it, footsteps passing at two a
/// second for a few seconds, and two voices.
pub fn add_outdoor_sound(x: &mut [f32], sr: f64, bounce: f64, seed: u64) {
    use crate::audio::synth::{
        add_noise_burst, add_shaped_click, add_voice, click_rms_5ms, room_noise, NoiseBurst,
        FOOTSTEP,
    };
    let duration_s = x.len() as f64 / sr;
    let traffic = room_noise(x.len(), sr, 0.1 * bounce * click_rms_5ms(sr), seed);
    for (v, n) in x.iter_mut().zip(traffic) {
        *v += n;
    }
    // A car passing: a long low swell.
    const CAR: NoiseBurst = NoiseBurst {
        band_hz: (40.0, 400.0),
        attack_s: 0.8,
        decay_s: 0.6,
        length_s: 2.0,
    };
    add_noise_burst(x, sr, 0.2 * duration_s, 0.3 * bounce, &CAR, seed ^ 0xca4);
    let mut t = 0.13;
    while t < 0.8 * duration_s {
        add_shaped_click(x, sr, t, 0.5 * bounce, &FOOTSTEP);
        t += 0.53;
    }
    add_voice(x, sr, 0.31 * duration_s, 0.35, 160.0, 0.25 * bounce);
    add_voice(x, sr, 0.67 * duration_s, 0.5, 220.0, 0.2 * bounce);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rolling_camera_turns_the_picture_about_its_centre_where_the_truth_says() {
        // A soft bright spot away from the centre, the picture turned by 2° and moved: the
        // spot's centroid lands where `moved_point` puts its centre (the ball's truth does the
        // same); without a roll the move is the shift's.
        let (w, h) = (120, 80);
        let spot = (95.3, 20.6);
        let mut pic = vec![0u8; 3 * w * h];
        for y in 0..h {
            for x in 0..w {
                let r = (x as f64 + 0.5 - spot.0).hypot(y as f64 + 0.5 - spot.1);
                let v = (200.0 * (-(r * r) / 8.0).exp()).round() as u8;
                pic[3 * (y * w + x)..3 * (y * w + x) + 3].fill(v);
            }
        }
        let centroid = |b: &[u8]| {
            let (mut m, mut mx, mut my) = (0.0, 0.0, 0.0);
            for y in 0..h {
                for x in 0..w {
                    let v = b[3 * (y * w + x)] as f64;
                    m += v;
                    mx += v * (x as f64 + 0.5);
                    my += v * (y as f64 + 0.5);
                }
            }
            (mx / m, my / m)
        };
        let (offset, roll) = ((-3.5, 2.25), 2f64.to_radians());
        let mut turned = pic.clone();
        move_picture(&mut turned, w, offset, roll);
        let want = moved_point(spot, w, h, offset, roll);
        let got = centroid(&turned);
        assert!(
            (got.0 - want.0).hypot(got.1 - want.1) < 0.05,
            "{got:?} for {want:?}"
        );
        // 2° about the centre moves this spot, 40 px from it, by 1.4 px more than the shift.
        let shifted = (spot.0 + offset.0, spot.1 + offset.1);
        assert!((want.0 - shifted.0).hypot(want.1 - shifted.1) > 1.3);
        let mut plain = pic.clone();
        move_picture(&mut plain, w, offset, 0.0);
        let mut shifted_only = pic.clone();
        shift_picture(&mut shifted_only, w, offset);
        assert_eq!(plain, shifted_only);
    }

    #[test]
    fn a_hand_held_camera_moves_the_picture_by_its_offset() {
        // A picture of distinct pixels moved by whole pixels is the same picture displaced (the
        // uncovered edge repeats the edge); by half a pixel, the mean of its neighbours.
        let (w, h) = (8, 5);
        let pic: Vec<u8> = (0..w * h * 3).map(|i| (i * 5 % 251) as u8).collect();
        let at = |b: &[u8], x: usize, y: usize, c: usize| b[3 * (y * w + x) + c];
        let mut moved = pic.clone();
        shift_picture(&mut moved, w, (2.0, -1.0));
        for y in 0..h - 1 {
            for x in 2..w {
                for c in 0..3 {
                    assert_eq!(at(&moved, x, y, c), at(&pic, x - 2, y + 1, c), "({x}, {y})");
                }
            }
        }
        assert_eq!(at(&moved, 0, 0, 0), at(&pic, 0, 1, 0));
        let mut half = pic.clone();
        shift_picture(&mut half, w, (0.5, 0.0));
        let mean = (at(&pic, 2, 3, 1) as f64 + at(&pic, 3, 3, 1) as f64) / 2.0;
        assert!((at(&half, 3, 3, 1) as f64 - mean).abs() <= 0.5);
        // The offset stays within about its amplitude, and a tripod's is none.
        let p = Phone {
            shake_px: 2.0,
            ..Phone::default()
        };
        let most = (0..600)
            .map(|k| {
                let (dx, dy) = p.camera_offset_px(k as f64 / 60.0);
                dx.abs().max(dy.abs())
            })
            .fold(0.0, f64::max);
        assert!((1.5..=2.0).contains(&most), "{most}");
        assert_eq!(Phone::default().camera_offset_px(1.3), (0.0, 0.0));
    }

    #[test]
    fn the_ball_is_still_until_the_release_and_doubled_frames_repeat_their_first() {
        let p = Phone {
            hold_s: 1.5,
            doubled: true,
            ..Phone::default()
        };
        assert_eq!(p.motion_time(1.0), 0.0);
        assert!((p.motion_time(2.0) - 0.5).abs() < 1e-12);
        assert!(p.held(1.49) && !p.held(1.5));
        assert_eq!((p.content_frame(6), p.content_frame(7)), (6, 6));
        assert_eq!(p.tremor_px(1.5, 80.0), (0.0, 0.0));
        let (a, b) = p.tremor_px(0.4, 80.0);
        assert!(a.abs() <= 0.29 * 80.0 && b.abs() <= 0.2 * 80.0 && (a, b) != (0.0, 0.0));
    }

    #[test]
    fn a_capsule_covers_its_inside_and_fades_over_one_pixel() {
        let (w, h) = (40, 20);
        let mut buf = vec![0u8; w * h * 3];
        paint_capsule(&mut buf, w, (10.0, 10.0), (30.0, 10.0), 4.3);
        let at = |x: usize, y: usize| buf[3 * (y * w + x) + 2];
        assert!(at(20, 10) > 150 && at(20, 10) == at(12, 10));
        assert_eq!(at(20, 2), 0);
        assert!(at(20, 14) > 0 && at(20, 14) < at(20, 12));
    }

    #[test]
    fn gains_drift_only_with_auto_exposure_and_stay_within_their_bounds() {
        assert_eq!(Phone::default().gains(1.0), [1.0; 3]);
        let p = Phone {
            auto_exposure: true,
            ..Phone::default()
        };
        let g: Vec<[f64; 3]> = (0..100).map(|k| p.gains(k as f64 * 0.05)).collect();
        assert!(g.iter().all(|g| g.iter().all(|v| (0.9..=1.11).contains(v))));
        assert!(g.iter().any(|g| (g[1] - 1.0).abs() > 0.05));
        let mut px = vec![100u8, 200, 250];
        apply_gains(&mut px, [1.1, 0.5, 1.1]);
        assert_eq!(px, vec![110, 100, 255]);
    }
}
