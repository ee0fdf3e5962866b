//! Synthetic recordings with exact truth (pure part): a paper example simulated exactly and
//! filmed by a virtual camera: pixels per metre, frame rate, resolution, exposure (motion blur
//! from sub-frame samples of the exact trajectory, impacts within the exposure included), sensor
//! noise, clutter (a static box the colour of the ball), a rolling shutter, and what phone
//! footage holds ([`phone`]: a hand, an arm, the frame's edge, a light wall, doubled frames,
//! auto exposure, outdoor sound). `ricochet render` encodes the frames (H.264 through OpenCV) and
//! writes the truth beside them.

pub mod phone;

use crate::drag::{drag_constant, DragArc, Motion};
use crate::error::{Error, Result};
use crate::hybrid::examples::{drop_onto_line, example, Example, ExampleName};
use crate::hybrid::{solve, Jump, SolveOptions};
use crate::track::synth::{add_noise, draw_ball_line, draw_ball_path, fill_rect, wall};

/// Ball colours by name (BGR).
pub const BALL_COLORS: [(&str, [u8; 3]); 4] = [
    ("orange", [20, 120, 245]),
    ("white", [245, 245, 245]),
    ("yellow-green", [40, 230, 200]),
    ("yellow", [30, 220, 240]),
];

/// What to film.
#[derive(Debug, Clone)]
pub struct RenderOptions {
    pub example: ExampleName,
    pub fps: f64,
    pub width: usize,
    pub height: usize,
    /// Pixels per metre; None to fit the trajectory to the frame.
    pub px_per_m: Option<f64>,
    pub ball_diameter_m: f64,
    pub ball_color: [u8; 3],
    /// Exposure as a fraction of the frame interval (0: instantaneous, 1: full shutter).
    pub exposure: f64,
    /// Uniform sensor noise, ± grey levels.
    pub noise: f64,
    /// A static box the colour of the ball in view.
    pub clutter: bool,
    pub duration_s: f64,
    pub seed: u64,
    /// Film a ball dropped onto a surface instead of `example`.
    pub drop: Option<DropScene>,
    /// A hand clap in the sound at this time (s) (the sound is written when `write_audio`).
    pub clap_at_s: Option<f64>,
    /// Write the sound of the impacts (`<stem>.wav`, 48 kHz) beside the video.
    pub write_audio: bool,
    /// Air drag on the ball: its terminal speed (m/s); None for none (the paper's free flight).
    pub terminal_speed_mps: Option<f64>,
    /// A rolling shutter: the full-frame readout τ (s; 0: a global shutter) and the direction it
    /// sweeps the frame (the stored rows', see [`crate::timing`]). Line ℓ of the readout, at
    /// fraction f of it, is exposed around t_frame + f·τ.
    pub readout_s: f64,
    pub readout_axis: crate::timing::ReadoutAxis,
    /// Phone-footage conditions (none by default).
    pub phone: phone::Phone,
}

/// A ball dropped onto a straight surface ([`drop_onto_line`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DropScene {
    pub alpha_rad: f64,
    pub restitution: f64,
    pub height_m: f64,
    pub vx_mps: f64,
    /// Upward speed at the start (m/s): a toss (from the hand, with a hold).
    pub vy_mps: f64,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            example: ExampleName::Va,
            fps: 240.0,
            width: 1280,
            height: 720,
            px_per_m: None,
            ball_diameter_m: 0.04,
            ball_color: BALL_COLORS[0].1,
            exposure: 0.0,
            noise: 0.0,
            clutter: false,
            duration_s: 3.0,
            seed: 1,
            drop: None,
            clap_at_s: None,
            write_audio: false,
            terminal_speed_mps: None,
            readout_s: 0.0,
            readout_axis: crate::timing::ReadoutAxis::Down,
            phone: phone::Phone::default(),
        }
    }
}

/// The truth of one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameTruth {
    pub frame: usize,
    pub t_s: f64,
    /// When the line through the ball's centre was exposed (mid-exposure): `t_s` plus the
    /// rolling shutter's delay there (s).
    pub t_exposed_s: f64,
    /// How far the hand-held camera moved the picture (px, right and down; 0 on a tripod): the
    /// ball's centre below includes it.
    pub camera_dx_px: f64,
    pub camera_dy_px: f64,
    /// How far it turned the picture about the frame's centre (°, x toward y), after which it
    /// moved it.
    pub camera_roll_deg: f64,
    /// Centre of the ball's image (the mean over the exposure of its centre line) (px).
    pub x_px: f64,
    pub y_px: f64,
    pub diameter_px: f64,
    /// The ball is still in the hand.
    pub held: bool,
    /// The fraction of the ball's disc in the frame and not hidden by a hand or an arm.
    pub visible: f64,
}

/// A prepared scene: the camera, the exact trajectory and the static background.
pub struct Scene {
    pub opts: RenderOptions,
    pub example: Example,
    pub motion: Motion,
    pub px_per_m: f64,
    /// Image coordinates of world (0, 0) (px).
    pub origin_px: (f64, f64),
    background: Vec<u8>,
    /// The arm's row and where its hand stops (px), when one reaches in.
    arm: Option<(f64, f64)>,
}

impl Scene {
    pub fn new(opts: RenderOptions) -> Result<Self> {
        if !(opts.fps.is_finite() && opts.fps > 0.0) {
            return Err(Error::invalid("fps", opts.fps, "a positive frame rate"));
        }
        if opts.width < 16 || opts.height < 16 || opts.width > 7680 || opts.height > 4320 {
            return Err(Error::invalid(
                "size",
                format!("{}x{}", opts.width, opts.height),
                "between 16x16 and 7680x4320",
            ));
        }
        if !(0.0..=1.0).contains(&opts.exposure) {
            return Err(Error::invalid(
                "exposure",
                opts.exposure,
                "a fraction of the frame interval, 0 to 1",
            ));
        }
        if !(opts.readout_s >= 0.0 && opts.readout_s < 1.0 / opts.fps) {
            return Err(Error::invalid(
                "readout",
                format!("{:.3} ms", opts.readout_s * 1e3),
                format!(
                    "a full-frame readout from 0 to under the frame interval ({:.3} ms)",
                    1e3 / opts.fps
                ),
            ));
        }
        let mic = opts.phone.mic_distance_m;
        if !(0.0..=100.0).contains(&mic) {
            return Err(Error::invalid(
                "mic-distance",
                mic.to_string(),
                "a distance from 0 to 100 m",
            ));
        }
        if opts.duration_s.is_nan() || opts.duration_s <= 0.0 || opts.duration_s > 60.0 {
            return Err(Error::invalid("duration", opts.duration_s, "0 to 60 s"));
        }
        let ph = opts.phone;
        if !(0.0..=50.0).contains(&ph.shake_px) {
            return Err(Error::invalid(
                "shake",
                ph.shake_px,
                "a hand-held camera's motion from 0 to 50 px",
            ));
        }
        if !(0.0..=5.0).contains(&ph.roll_deg) {
            return Err(Error::invalid(
                "roll",
                ph.roll_deg,
                "a hand-held camera's roll from 0 to 5°",
            ));
        }
        if (ph.shake_px > 0.0 || ph.roll_deg > 0.0) && opts.readout_s > 0.0 {
            let (what, value) = if ph.shake_px > 0.0 {
                ("shake", ph.shake_px)
            } else {
                ("roll", ph.roll_deg)
            };
            return Err(Error::invalid(
                what,
                value,
                "0 with --readout (each line of a moving camera would need its own time)",
            ));
        }
        if ph
            .odd_exposure
            .is_some_and(|(_, f)| !(0.0..=1.0).contains(&f))
        {
            return Err(Error::invalid(
                "odd exposure",
                format!("{:?}", ph.odd_exposure),
                "a fraction of the frame interval, 0 to 1",
            ));
        }
        if ph
            .late_frame
            .is_some_and(|(_, late)| !late.is_finite() || late.abs() >= 1.0 / opts.fps)
        {
            return Err(Error::invalid(
                "late frame",
                format!("{:?}", ph.late_frame),
                "under a frame interval either way",
            ));
        }
        let within = |t: f64| t >= 0.0 && t < opts.duration_s;
        if !within(ph.hold_s) || !ph.arm_at_s.is_none_or(within) {
            return Err(Error::invalid(
                "hold or arm",
                format!("{} s, {:?} s", ph.hold_s, ph.arm_at_s),
                "times from 0 to under the duration",
            ));
        }
        let positive = opts.ball_diameter_m.is_finite() && opts.ball_diameter_m > 0.0;
        if !positive || opts.noise.is_nan() || opts.noise < 0.0 {
            return Err(Error::invalid(
                "ball",
                opts.ball_diameter_m,
                "a positive diameter and noise ≥ 0",
            ));
        }
        let ex = match opts.drop {
            None => example(opts.example),
            Some(d) => {
                let ok = d.alpha_rad.abs() < 1.2
                    && (0.05..=1.0).contains(&d.restitution)
                    && d.height_m > 0.0
                    && d.height_m < 20.0
                    && d.vx_mps.abs() < 20.0
                    && d.vy_mps.abs() < 20.0;
                if !ok {
                    return Err(Error::invalid(
                        "drop",
                        format!(
                            "α {} rad, r {}, h {} m, vx {} m/s, vy {} m/s",
                            d.alpha_rad, d.restitution, d.height_m, d.vx_mps, d.vy_mps
                        ),
                        "|α| < 1.2 rad (69°), r in [0.05, 1], 0 < h < 20 m, |vx| and |vy| < 20 m/s",
                    ));
                }
                drop_onto_line(d.alpha_rad, d.restitution, d.height_m, (d.vx_mps, d.vy_mps))
            }
        };
        if ex.plant.planar_masses != 1 {
            return Err(Error::invalid(
                "example",
                opts.example.as_str(),
                "an example with one planar ball: ex1, ex2, ex5, ex6 or va",
            ));
        }
        let motion = match opts.terminal_speed_mps {
            None => Motion::Free(solve(
                &ex.plant,
                0.0,
                ex.x0.clone(),
                &SolveOptions {
                    t_end: opts.duration_s,
                    ..SolveOptions::default()
                },
            )),
            Some(vt) if vt.is_finite() && vt > 0.5 => Motion::Drag(DragArc::solve(
                &ex.plant,
                &ex.x0,
                drag_constant(vt),
                opts.duration_s,
            )?),
            Some(vt) => return Err(Error::invalid(
                "terminal speed",
                vt,
                "the ball's terminal speed in m/s, above 0.5 (a table-tennis ball's is about 9)",
            )),
        };
        // The trajectory's extent, to fit the camera.
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for k in 0..=400 {
            let (q, _) = motion.position_velocity(&ex.plant, motion.t_end() * k as f64 / 400.0);
            x0 = x0.min(q[0]);
            x1 = x1.max(q[0]);
            y0 = y0.min(q[1]);
            y1 = y1.max(q[1]);
        }
        let r_m = opts.ball_diameter_m / 2.0;
        let (span_x, span_y) = ((x1 - x0) + 4.0 * r_m, (y1 - y0) + 4.0 * r_m);
        let px_per_m = opts.px_per_m.unwrap_or_else(|| {
            (0.8 * opts.width as f64 / span_x.max(1e-3))
                .min(0.8 * opts.height as f64 / span_y.max(1e-3))
        });
        let cx = (x0 + x1) / 2.0;
        let cy = (y0 + y1) / 2.0;
        let mut origin_px = (
            opts.width as f64 / 2.0 - cx * px_per_m,
            opts.height as f64 / 2.0 + cy * px_per_m,
        );
        let d_px = opts.ball_diameter_m * px_per_m;
        if ph.floor_at_edge {
            // The lowest centre a quarter diameter above the bottom edge: a quarter of the ball
            // below the frame at each bounce.
            origin_px.1 += opts.height as f64 - 0.25 * d_px - (origin_px.1 - y0 * px_per_m);
        }
        let mut background = if ph.light_wall {
            phone::light_wall(opts.width, opts.height)
        } else {
            wall(opts.width, opts.height)
        };
        if ph.room {
            phone::room(&mut background, opts.width, opts.height);
        }
        // The surface (Section V-A's floor, a dropped ball's plate): everything more than a ball's
        // radius beyond the line the centre touches, in a dark grey.
        if opts.example == ExampleName::Va || opts.drop.is_some() {
            for c in ex
                .plant
                .constraints
                .iter()
                .filter(|c| c.alpha_rad.is_some())
            {
                let (n1, n2) = (c.normal[0], c.normal[1]);
                for py in 0..opts.height {
                    for px in 0..opts.width {
                        let q1 = (px as f64 + 0.5 - origin_px.0) / px_per_m;
                        let q2 = (origin_px.1 - py as f64 - 0.5) / px_per_m;
                        if n1 * q1 + n2 * q2 + c.offset > r_m {
                            let i = 3 * (py * opts.width + px);
                            background[i..i + 3].copy_from_slice(&[60, 70, 80]);
                        }
                    }
                }
            }
        }
        if opts.clutter {
            let s = (opts.ball_diameter_m * px_per_m * 2.0).max(8.0) as usize;
            let (bx, by) = (opts.width / 8, opts.height / 3);
            fill_rect(
                &mut background,
                opts.width,
                bx,
                by,
                bx + s,
                by + s,
                opts.ball_color,
            );
        }
        // The arm reaches along a row 3.5 diameters above the lowest centre and stops 3 diameters
        // short of where the ball ends.
        let (q_end, _) = motion.position_velocity(&ex.plant, ph.motion_time(opts.duration_s));
        let arm = ph.arm_at_s.map(|_| {
            let lowest = origin_px.1 - y0 * px_per_m;
            let end_x = origin_px.0 + q_end[0] * px_per_m;
            (lowest - 3.5 * d_px, end_x + 3.0 * d_px)
        });
        Ok(Scene {
            opts,
            example: ex,
            motion,
            px_per_m,
            origin_px,
            background,
            arm,
        })
    }

    /// World (m, q₂ up) to image (px, y down).
    pub fn to_px(&self, q1: f64, q2: f64) -> (f64, f64) {
        (
            self.origin_px.0 + q1 * self.px_per_m,
            self.origin_px.1 - q2 * self.px_per_m,
        )
    }

    pub fn frames(&self) -> usize {
        (self.opts.duration_s * self.opts.fps).floor() as usize
    }

    pub fn diameter_px(&self) -> f64 {
        self.opts.ball_diameter_m * self.px_per_m
    }

    /// The impacts on the scene's clock (s): the motion's, after the hold.
    pub fn impact_times(&self) -> Vec<f64> {
        self.motion
            .jumps()
            .iter()
            .map(|j| j.t + self.opts.phone.hold_s)
            .take_while(|&t| t < self.opts.duration_s)
            .collect()
    }

    /// The sound of the scene at `sample_rate`: room noise (−54 dBFS RMS), a ball click at each
    /// impact (amplitude ∝ the normal speed, the hardest at 0.8 of full scale, none under
    /// 0.05 m/s; heard late by the microphone's distance over the speed of sound) and the
    /// optional hand clap.
    pub fn sound(&self, sample_rate: u32) -> Vec<f32> {
        let sr = sample_rate as f64;
        let n = (self.opts.duration_s * sr).ceil() as usize;
        let mut x = crate::audio::synth::room_noise(n, sr, 0.002, self.opts.seed ^ 0xa0d1);
        let plant = &self.example.plant;
        let speed = |j: &Jump| {
            plant.constraints[j.constraint]
                .normal
                .dot(&j.before.v)
                .abs()
        };
        let hardest = self.motion.jumps().iter().map(speed).fold(1e-9, f64::max);
        let travel_s = self.opts.phone.mic_distance_m / phone::SPEED_OF_SOUND_MPS;
        for (j, t) in self.motion.jumps().iter().zip(self.impact_times()) {
            let v = speed(j);
            if v >= 0.05 {
                crate::audio::synth::add_click(&mut x, sr, t + travel_s, 0.8 * v / hardest);
            }
        }
        if self.opts.phone.outdoor_sound {
            phone::add_outdoor_sound(&mut x, sr, 0.4, self.opts.seed ^ 0x0d00);
        }
        if let Some(t) = self.opts.clap_at_s {
            crate::audio::synth::add_clap(&mut x, sr, t, 0.5, self.opts.seed ^ 0xc1a9);
        }
        x
    }

    /// The ball's image centre (px) over an exposure of `open` s centred on `t`: `n` samples.
    fn exposure_path(&self, t: f64, n: usize, open: f64) -> Vec<(f64, f64)> {
        self.path_between(t - open / 2.0, t + open / 2.0, n)
    }

    /// Frame `k`'s exposure (s) and its middle's offset from the frame's time (s). Exposures end
    /// where the nominal one ends (a sensor's rows stop collecting light when they are read):
    /// one as long as the nominal is centred on the frame's time, a longer one earlier; a late
    /// frame's later by as much.
    fn exposure_of(&self, k: usize) -> (f64, f64) {
        let nominal = self.opts.exposure / self.opts.fps;
        let open = match self.opts.phone.odd_exposure {
            Some((frame, fraction)) if frame == k => fraction / self.opts.fps,
            _ => nominal,
        };
        let late = match self.opts.phone.late_frame {
            Some((frame, late)) if frame == k => late,
            _ => 0.0,
        };
        (open, 0.5 * (nominal - open) + late)
    }

    /// The rolling shutter of this camera.
    pub fn shutter(&self) -> crate::timing::Shutter {
        crate::timing::Shutter {
            readout_s: self.opts.readout_s,
            axis: self.opts.readout_axis,
            width: self.opts.width as f64,
            height: self.opts.height as f64,
        }
    }

    /// Renders frame `k` into `buf` (BGR) and returns its truth.
    pub fn render(&self, k: usize, buf: &mut Vec<u8>) -> FrameTruth {
        buf.clear();
        buf.extend_from_slice(&self.background);
        let ph = self.opts.phone;
        // A doubled frame is its first's picture again, noise included.
        let shown = ph.content_frame(k);
        let (open, offset) = self.exposure_of(shown);
        let t = shown as f64 / self.opts.fps + offset;
        let d = self.diameter_px();
        // Sub-frame samples: enough that consecutive ones are under half a pixel apart.
        let (_, v) = self
            .motion
            .position_velocity(&self.example.plant, ph.motion_time(t));
        let blur_px = v[0].hypot(v[1]) * open * self.px_per_m;
        // At least 16 whenever the shutter is open: the speed at the frame's middle says nothing
        // of the path's bend (at an apex it is nought, yet the ball falls back over the exposure;
        // one sample there put the centre 0.6 px off the exposure's mean at 30 fps).
        let n = if open > 0.0 {
            ((blur_px * 2.0).ceil() as usize).clamp(16, 512)
        } else {
            1
        };
        let shutter = self.shutter();
        let (x, y, t_exposed) = if shutter.readout_s == 0.0 {
            let (x, y) = draw_ball_path(
                buf,
                self.opts.width,
                &self.exposure_path(t, n, open),
                d,
                self.opts.ball_color,
            );
            (x, y, t)
        } else {
            self.draw_rolling(buf, t, n, d, open)
        };
        let people = self.people(t, (x, y), d);
        phone::paint_all(buf, self.opts.width, &people);
        let visible =
            phone::visible_fraction((x, y), d, self.opts.width, self.opts.height, &people);
        // The hand-held camera moves and turns the whole picture, the ball in it.
        let (camera, roll) = (ph.camera_offset_px(t), ph.camera_roll_rad(t));
        if ph.shake_px > 0.0 || roll != 0.0 {
            phone::move_picture(buf, self.opts.width, camera, roll);
        }
        let (w, h) = (self.opts.width, self.opts.height);
        let (x, y) = phone::moved_point((x, y), w, h, camera, roll);
        phone::apply_gains(buf, ph.gains(t));
        if self.opts.noise > 0.0 {
            add_noise(
                buf,
                self.opts.noise,
                self.opts
                    .seed
                    .wrapping_mul(1_000_003)
                    .wrapping_add(shown as u64),
            );
        }
        FrameTruth {
            frame: k,
            t_s: k as f64 / self.opts.fps,
            t_exposed_s: t_exposed,
            x_px: x,
            y_px: y,
            diameter_px: d,
            held: ph.held(t),
            visible,
            camera_dx_px: camera.0,
            camera_dy_px: camera.1,
            camera_roll_deg: roll.to_degrees(),
        }
    }

    /// The hand that holds the ball (until it has risen out of view after the release) and the
    /// arm that reaches in, at `t`, the ball's picture centred at `ball`.
    fn people(&self, t: f64, ball: (f64, f64), d: f64) -> Vec<phone::Capsule> {
        let ph = self.opts.phone;
        let w = self.opts.width;
        let mut shapes = Vec::new();
        if ph.hold_s > 0.0 && t < ph.hold_s + 0.5 {
            let at_release = self.to_px_at(ph.hold_s);
            let grip = if ph.held(t) { ball } else { at_release };
            let tossed = self.opts.drop.is_some_and(|d| d.vy_mps > 0.0);
            shapes.extend(phone::hand(grip, d, t - ph.hold_s, tossed));
        }
        if let (Some(t_arm), Some((row, stop_x))) = (ph.arm_at_s, self.arm) {
            if t >= t_arm {
                // In from beyond the right edge at 0.8 m/s, to its stop.
                let start = w as f64 + 0.5 * d;
                let tip = (start - 0.8 * self.px_per_m * (t - t_arm)).max(stop_x);
                shapes.extend(phone::arm(w, row, tip, d));
            }
        }
        shapes
    }

    /// The ball's image centre at scene time `t` (px), without blur.
    fn to_px_at(&self, t: f64) -> (f64, f64) {
        let (q, _) = self
            .motion
            .position_velocity(&self.example.plant, self.opts.phone.motion_time(t));
        self.to_px(q[0], q[1])
    }

    /// The ball through a rolling shutter: each line of the readout drawn from the ball's
    /// positions over that line's own exposure. Returns the centre and the time of the line
    /// through it (the fixed point c = mean position over the exposure at t + τ·f(c)).
    fn draw_rolling(&self, buf: &mut [u8], t: f64, n: usize, d: f64, open: f64) -> (f64, f64, f64) {
        let shutter = self.shutter();
        let (w, h) = (self.opts.width, self.opts.height);
        // Every position the ball takes while the frame is read, for the lines to draw.
        let span_samples = ((n as f64) + 64.0) as usize;
        let tau = shutter.readout_s;
        let span = self.path_between(t - open, t + tau + open, span_samples);
        let line_of = |p: &(f64, f64)| if shutter.axis.along_x() { p.0 } else { p.1 };
        let lo = span.iter().map(line_of).fold(f64::MAX, f64::min) - d / 2.0 - 1.0;
        let hi = span.iter().map(line_of).fold(f64::MIN, f64::max) + d / 2.0 + 2.0;
        let lines = if shutter.axis.along_x() { w } else { h };
        let first = lo.floor().max(0.0) as usize;
        let last = (hi.ceil().max(0.0) as usize).min(lines);
        for line in first..last {
            let centre = line as f64 + 0.5;
            let delay = if shutter.axis.along_x() {
                shutter.delay_s(centre, 0.0)
            } else {
                shutter.delay_s(0.0, centre)
            };
            let path = self.exposure_path(t + delay, n, open);
            draw_ball_line(
                buf,
                w,
                shutter.axis.along_x(),
                line,
                &path,
                d,
                self.opts.ball_color,
            );
        }
        let mut c = self.exposure_path(t, n, open);
        let mut t_line = t;
        for _ in 0..30 {
            let mean = mean_of(&c);
            t_line = t + shutter.delay_s(mean.0, mean.1);
            c = self.exposure_path(t_line, n, open);
        }
        let mean = mean_of(&c);
        (mean.0, mean.1, t_line)
    }

    /// `n` positions of the ball's image centre over [a, b], at the middles of `n` equal parts:
    /// their mean is the path's mean over [a, b] to O(1/n²) (the ends and the midpoints of n − 1
    /// parts would overweight the ends by 2/(n − 1)).
    fn path_between(&self, a: f64, b: f64, n: usize) -> Vec<(f64, f64)> {
        (0..n)
            .map(|i| {
                let s = a + (b - a) * (i as f64 + 0.5) / n as f64;
                let s = s.max(0.0);
                let (x, y) = self.to_px_at(s);
                let (dx, dy) = self.opts.phone.tremor_px(s, self.diameter_px());
                (x + dx, y + dy)
            })
            .collect()
    }
}

fn mean_of(path: &[(f64, f64)]) -> (f64, f64) {
    let n = path.len() as f64;
    (
        path.iter().map(|p| p.0).sum::<f64>() / n,
        path.iter().map(|p| p.1).sum::<f64>() / n,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_frame_exposed_longer_ends_with_the_others_and_is_centred_earlier() {
        let scene = Scene::new(RenderOptions {
            fps: 60.0,
            width: 320,
            height: 240,
            duration_s: 0.5,
            exposure: 0.5,
            phone: phone::Phone {
                odd_exposure: Some((10, 1.0)),
                ..phone::Phone::default()
            },
            ..RenderOptions::default()
        })
        .unwrap();
        let mut buf = Vec::new();
        let changed = |buf: &[u8]| {
            buf.iter()
                .zip(&scene.background)
                .filter(|(a, b)| a.abs_diff(**b) > 8)
                .count()
        };
        let mut blur = Vec::new();
        for k in 9..12 {
            let truth = scene.render(k, &mut buf);
            let shift = if k == 10 {
                0.5 * (0.5 - 1.0) / 60.0
            } else {
                0.0
            };
            assert!(
                (truth.t_exposed_s - (k as f64 / 60.0 + shift)).abs() < 1e-12,
                "{truth:?}"
            );
            blur.push(changed(&buf));
        }
        // Twice the exposure, a longer streak than either neighbour's.
        assert!(blur[1] > blur[0] && blur[1] > blur[2], "{blur:?}");
        assert!(Scene::new(RenderOptions {
            phone: phone::Phone {
                odd_exposure: Some((3, 1.5)),
                ..phone::Phone::default()
            },
            ..RenderOptions::default()
        })
        .is_err());
    }

    #[test]
    fn a_late_frame_shows_the_ball_where_it_was_that_much_later() {
        let late = |late_frame: Option<(usize, f64)>| {
            Scene::new(RenderOptions {
                fps: 60.0,
                width: 320,
                height: 240,
                duration_s: 0.5,
                phone: phone::Phone {
                    late_frame,
                    ..phone::Phone::default()
                },
                ..RenderOptions::default()
            })
        };
        let (on_time, taken_late) = (late(None).unwrap(), late(Some((10, 0.004))).unwrap());
        let mut buf = Vec::new();
        for k in 9..12 {
            let truth = taken_late.render(k, &mut buf);
            let due = on_time.render(k, &mut buf);
            let shift = if k == 10 { 0.004 } else { 0.0 };
            assert!(
                (truth.t_exposed_s - (due.t_exposed_s + shift)).abs() < 1e-12,
                "{truth:?}"
            );
            // The ball moved in those 4 ms; every other frame shows it where it was.
            let moved = (truth.x_px - due.x_px).hypot(truth.y_px - due.y_px);
            assert_eq!(moved > 0.5, k == 10, "frame {k}: {moved} px");
        }
        assert!(late(Some((3, 1.0 / 60.0))).is_err());
        assert!(late(Some((3, -0.02))).is_err());
    }

    #[test]
    fn a_roll_out_of_range_or_with_a_rolling_shutter_is_refused_and_named() {
        let with = |roll_deg: f64, readout_s: f64| {
            Scene::new(RenderOptions {
                fps: 60.0,
                readout_s,
                phone: phone::Phone {
                    roll_deg,
                    ..phone::Phone::default()
                },
                ..RenderOptions::default()
            })
            .err()
            .map(|e| e.to_string())
        };
        for bad in [-0.5, 6.0, f64::NAN] {
            let said = with(bad, 0.0).expect("refused");
            assert!(said.contains("roll"), "{said}");
        }
        let said = with(1.0, 0.010).expect("refused");
        assert!(
            said.contains("roll") && said.contains("--readout"),
            "{said}"
        );
        assert!(with(1.0, 0.0).is_none());
    }
}
