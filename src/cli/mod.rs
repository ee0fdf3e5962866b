//! The command line: clap definitions and their conversion to the library's typed settings.

use crate::error::{Error, Result};
use crate::hybrid::examples::ExampleName;
use crate::observer::Scheme;
use crate::simulate::{SimulateOptions, DEFAULT_SEED};
use clap::{Parser, Subcommand};
use std::path::PathBuf;

/// ricochet: velocity, restitution coefficient and surface angle of a bouncing ball, by the hybrid
/// observer of the paper "Parameter Estimation of Nonsmooth Frictionless Impacts Through a Hybrid Observer".
#[derive(Debug, Parser)]
#[command(name = "ricochet", version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Simulate one of the paper's examples exactly and run its observer on it.
    ///
    /// Writes timeseries.csv, impacts.csv and the figures estimates.png|svg and (for planar
    /// masses) trajectory.png|svg into the output directory.
    Simulate(SimulateArgs),
    /// Find the impact times in a recording's sound, and the acoustic restitution coefficient.
    ///
    /// FILE is a video with an audio track (.mp4, .mov, .mkv) or a sound file (.wav, .flac,
    /// .mp3, .ogg). Writes impacts.csv (time_s, strength in dB above the noise floor, score 0–1,
    /// in_rhythm, peak_time_s, spectral_similarity, decay_ms), flights.csv and audio.png|svg
    /// into the output directory.
    Impacts(ImpactsArgs),
    /// Track the ball through a video (needs the `video` feature, on by default).
    ///
    /// Writes track.csv (t_s, frame, x_px, y_px, diameter_px, score; gaps as empty fields; image
    /// x right, y down) and track.png (the track drawn over the background) into the output
    /// directory.
    Track(TrackArgs),
    /// Render a synthetic recording of an example with exact truth (needs the `video` feature).
    ///
    /// Writes OUT (H.264 .mp4), OUT's stem + .truth.csv (t_s, frame, x_px, y_px, diameter_px: the
    /// ball's image centre averaged over the exposure) and + .impacts.csv (time_s, r, alpha_rad).
    Render(RenderArgs),
    /// Analyse a recording: the ball's velocity, the restitution coefficient r and the surface
    /// angle α, with the paper's figures (needs the `video` feature).
    ///
    /// Tracks the ball, finds the impacts in the sound (each checked against the track), scales
    /// pixels to metres by the ball's diameter and runs the hybrid observer (11) (or (16) with
    /// --known-alpha). Writes summary.json, timeseries.csv, track.csv, impacts.csv and the
    /// figures estimates, trajectory and audio (PNG and SVG) into the output directory;
    /// summary.json is written last, so a run that did not finish leaves none.
    Analyze(AnalyzeArgs),
    /// Analyse every experiment folder under ROOT, resumably, in parallel or in shards, and
    /// report across them (needs the `video` feature).
    ///
    /// Every folder that holds a recording (.mp4, .mov, .m4v, .avi, .mkv) is an experiment; an
    /// experiment.toml in it (ball_diameter_m, ball_color, audio, known_alpha_deg, eps, scheme,
    /// impacts, sync, gravity, label, a tags table) and a ricochet.toml at ROOT (the same settings as
    /// defaults) configure it. Each recording's outputs go to DIR/PATH/ (PATH: the recording's path under ROOT without its extension);
    /// then DIR/results.csv, report.md, report.html and restitution.png|svg. Exit code 2 when
    /// some recording failed (each failure is listed with its stage and message).
    Batch(BatchArgs),
    /// Rebuild a batch's tables and figures from its saved outputs (no video is decoded),
    /// merging the outputs of several shards.
    Report(ReportArgs),
}

#[derive(Debug, clap::Args)]
pub struct BatchArgs {
    /// The folder of experiment folders.
    pub root: PathBuf,
    /// Output directory [default: ROOT's name + .ricochet, beside ROOT].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Recordings analysed at once [default: the machine's cores].
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Analyse again even the recordings that are finished and unchanged.
    #[arg(long)]
    pub force: bool,
    /// Only shard I of N (1 ≤ I ≤ N): recording k (in path order, from 0) belongs to shard
    /// k mod N + 1. For a Slurm array: --shard $((SLURM_ARRAY_TASK_ID+1))/N.
    #[arg(long, value_name = "I/N", conflicts_with = "slurm")]
    pub shard: Option<String>,
    /// Submit the batch to Slurm instead of running it here: a job array of one task per shard
    /// (each `ricochet batch ROOT --out DIR --shard …`) and a report job after it
    /// (`--dependency=afterany`). Submitting again submits only the tasks with work left.
    /// Scripts and logs go to DIR/slurm/. Options after `--` go to sbatch (--partition, --time,
    /// --mem, --account…).
    #[arg(long)]
    pub slurm: bool,
    /// With --slurm: recordings per array task (the array has ⌈recordings / N⌉ tasks).
    #[arg(long, value_name = "N", default_value_t = 8, requires = "slurm")]
    pub per_task: usize,
    /// With --slurm: options passed to sbatch, after `--`.
    #[arg(last = true, value_name = "SBATCH_OPTIONS", requires = "slurm")]
    pub sbatch: Vec<String>,
}

impl BatchArgs {
    pub fn out_dir(&self) -> PathBuf {
        self.out
            .clone()
            .unwrap_or_else(|| default_out_dir(&self.root))
    }
}

#[derive(Debug, clap::Args)]
pub struct ReportArgs {
    /// Batch output directories (several shards' merge into one report).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where the report goes [default: the first DIR].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// png, svg or both.
    #[arg(long, default_value = "both")]
    pub format: String,
    /// Figure width and height (px) and font size (px), e.g. for a paper's column.
    #[arg(long, default_value_t = 1100)]
    pub width: u32,
    #[arg(long, default_value_t = 600)]
    pub height: u32,
    #[arg(long, default_value_t = 16)]
    pub font_size: u32,
}

impl ReportArgs {
    pub fn style(&self) -> Result<crate::report::batch::Style> {
        let ok = |x: u32, lo: u32, hi: u32| (lo..=hi).contains(&x);
        if !ok(self.width, 200, 10000) || !ok(self.height, 150, 10000) || !ok(self.font_size, 6, 72)
        {
            return Err(Error::invalid(
                "figure size",
                format!(
                    "{}x{} px, font {} px",
                    self.width, self.height, self.font_size
                ),
                "width 200–10000, height 150–10000, font size 6–72 (px)",
            ));
        }
        Ok(crate::report::batch::Style {
            format: self.format.parse()?,
            width: self.width,
            height: self.height,
            font_size: self.font_size,
        })
    }
}

#[derive(Debug, clap::Args)]
pub struct AnalyzeArgs {
    /// The video (.mp4, .mov, .avi, .mkv); or --track instead.
    #[arg(required_unless_present = "track", conflicts_with = "track")]
    pub video: Option<PathBuf>,
    /// Positions measured elsewhere instead of a video: a Tracker data export (a point-mass
    /// track's t, x, y; tab, comma or semicolon separated) or ricochet's own track.csv.
    #[arg(long, value_name = "FILE")]
    pub track: Option<PathBuf>,
    /// The unit of a Tracker export's x and y: m (calibrated, the default) or px (uncalibrated;
    /// give --px-per-m).
    #[arg(long, value_name = "m|px", default_value = "m")]
    pub track_units: String,
    /// The scale of a Tracker export in pixels (px/m), with --track-units px.
    #[arg(long, value_name = "N")]
    pub px_per_m: Option<f64>,
    /// A separate sound file for the impacts (.wav, .flac, .mp3, .ogg, or a video's sound),
    /// on the video's timeline.
    #[arg(long, value_name = "FILE")]
    pub audio: Option<PathBuf>,
    /// The ball's real diameter (m) [default: the --ball preset's; 0.04, a table-tennis ball].
    #[arg(long, value_name = "M")]
    pub ball_diameter: Option<f64>,
    /// The kind of ball, for its diameter, mass and typical drag: table-tennis (the default),
    /// tennis, golf, rubber, squash, football, basketball.
    #[arg(long, value_name = "NAME")]
    pub ball: Option<String>,
    /// The ball's mass (kg), for its terminal speed [default: the --ball preset's].
    #[arg(long, value_name = "KG")]
    pub ball_mass: Option<f64>,
    /// Air drag on the flights: auto (estimated from the flights where they determine it, else
    /// the ball's typical drag), none (free flight, the paper's model), or the ball's terminal
    /// speed in m/s.
    #[arg(long, value_name = "auto|none|VT_MPS", default_value = "auto")]
    pub drag: String,
    /// The camera's rolling-shutter readout (the full frame's, in ms): auto (the file's tag,
    /// else estimated from the flights where they determine it), none (each detection at its
    /// frame's time), or the readout in ms (phones: 5–33).
    #[arg(long, value_name = "auto|none|MS", default_value = "auto")]
    pub readout: String,
    /// How each impact's onset is read off the sound: template (the recording's own impact
    /// sound fitted to each click, which a codec's pre-echo does not pull early) or threshold
    /// (the first crossing of a quarter of the click's peak: the reference).
    #[arg(long, value_name = "template|threshold", default_value = "template")]
    pub onset: String,
    /// Narrow the search to a colour (as for `ricochet track`).
    #[arg(long, value_name = "NAME|HSV:HSV")]
    pub ball_color: Option<String>,
    /// Output directory [default: VIDEO's stem + .ricochet, beside VIDEO].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// The observer's ε (s), or auto (a sixth of the median flight time, within 2 frame
    /// intervals and 0.1 s).
    #[arg(long, value_name = "E", default_value = "auto")]
    pub eps: String,
    /// exact (the default: exact flow between frames, jumps at the sub-frame impact time) or
    /// euler (the paper's reference scheme, biased low at low frame rates: ERRATA E11).
    #[arg(long, default_value = "exact")]
    pub scheme: String,
    /// The surface's known angle (deg): observer (16), which estimates r only.
    #[arg(long, value_name = "DEG")]
    pub known_alpha: Option<f64>,
    /// Where the impact times come from: auto (sound checked against the track, the track where
    /// there is no sound), audio, or video.
    #[arg(long, default_value = "auto")]
    pub impacts: String,
    /// The audio–video offset to apply: auto (the offset the track measures, where it is beyond
    /// its noise and 1 ms: the sound's travel to the microphone, 2.9 ms a metre, and a phone's
    /// audio path), none (the container's timeline), or seconds (audio − video). It is always
    /// estimated and reported.
    #[arg(long, default_value = "auto")]
    pub sync: String,
    /// The observer's gravity: track (the free fall the track shows, at the diameter's scale) or
    /// standard (9.81 m/s² down the image).
    #[arg(long, default_value = "track")]
    pub gravity: String,
    /// Print summary.json on stdout.
    #[arg(long)]
    pub json: bool,
    /// No progress bar and no human-readable summary on stderr (errors are still printed).
    #[arg(long)]
    pub quiet: bool,
}

impl AnalyzeArgs {
    pub fn out_dir(&self) -> PathBuf {
        self.out.clone().unwrap_or_else(|| {
            default_out_dir(
                self.track
                    .as_deref()
                    .or(self.video.as_deref())
                    .unwrap_or(std::path::Path::new("analysis")),
            )
        })
    }

    /// The unit of `--track`'s positions.
    pub fn track_units(&self) -> Result<crate::import::TrackUnits> {
        use crate::import::TrackUnits;
        match (self.track_units.as_str(), self.px_per_m) {
            ("m", None) => Ok(TrackUnits::Metres),
            ("m", Some(_)) => Err(Error::invalid(
                "px-per-m",
                "given",
                "a scale applies to --track-units px; a track in metres needs none",
            )),
            ("px", Some(px_per_m)) if px_per_m.is_finite() && px_per_m > 0.0 => {
                Ok(TrackUnits::Pixels { px_per_m })
            }
            ("px", _) => Err(Error::invalid(
                "px-per-m",
                self.px_per_m.map_or("missing".into(), |v| v.to_string()),
                "a track in pixels needs its scale: --px-per-m N (pixels per metre, > 0)",
            )),
            (other, _) => Err(Error::invalid("track-units", other, "m or px")),
        }
    }

    pub fn to_options(&self) -> Result<crate::pipeline::AnalyzeOptions> {
        let eps: crate::pipeline::Eps = self.eps.parse()?;
        if let crate::pipeline::Eps::Fixed(e) = eps {
            crate::observer::ObserverConfig::new(e, Scheme::Exact)?;
        }
        let (ball_diameter_m, ball) =
            crate::drag::ball_settings(self.ball.as_deref(), self.ball_diameter, self.ball_mass)?;
        let known_alpha_rad = match self.known_alpha {
            Some(a) if a.is_finite() && a.abs() < 90.0 => Some(a.to_radians()),
            Some(a) => {
                return Err(Error::invalid(
                    "known-alpha",
                    a,
                    "an angle in degrees, |α| < 90",
                ))
            }
            None => None,
        };
        Ok(crate::pipeline::AnalyzeOptions {
            ball_diameter_m,
            ball,
            drag: self.drag.parse()?,
            readout: self.readout.parse()?,
            onset: self.onset.parse()?,
            eps,
            scheme: self.scheme.parse()?,
            known_alpha_rad,
            impacts: self.impacts.parse()?,
            sync: self.sync.parse()?,
            gravity: self.gravity.parse()?,
        })
    }
}

#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    /// The example (one planar ball): va, ex1, ex2, ex5, ex6.
    #[arg(long, default_value = "va")]
    pub example: String,
    /// Frame rate (Hz).
    #[arg(long, default_value_t = 240.0)]
    pub fps: f64,
    /// Frame size, WIDTHxHEIGHT (px).
    #[arg(long, default_value = "1280x720")]
    pub size: String,
    /// Pixels per metre [default: fit the trajectory to the frame].
    #[arg(long)]
    pub px_per_m: Option<f64>,
    /// Ball diameter (m).
    #[arg(long, default_value_t = 0.04)]
    pub ball_diameter: f64,
    /// Ball colour: orange, white, yellow-green, yellow.
    #[arg(long, default_value = "orange")]
    pub ball_color: String,
    /// Exposure as a fraction of the frame interval: 0 sharp, 1 full-shutter motion blur.
    #[arg(long, default_value_t = 0.0)]
    pub exposure: f64,
    /// Sensor noise, ± grey levels.
    #[arg(long, default_value_t = 0.0)]
    pub noise: f64,
    /// Put a static box the colour of the ball in view.
    #[arg(long)]
    pub clutter: bool,
    /// Duration (s).
    #[arg(long, default_value_t = 3.0)]
    pub duration: f64,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Film a ball dropped onto a surface at this angle (deg) instead of --example.
    #[arg(long, value_name = "DEG")]
    pub alpha_deg: Option<f64>,
    /// The dropped ball's restitution coefficient (with --alpha-deg).
    #[arg(long, default_value_t = 0.8)]
    pub restitution: f64,
    /// The dropped ball's starting height above the surface (m) (with --alpha-deg).
    #[arg(long, default_value_t = 0.5)]
    pub height: f64,
    /// The dropped ball's horizontal speed (m/s) (with --alpha-deg).
    #[arg(long, default_value_t = 0.0)]
    pub vx: f64,
    /// The ball's upward speed at the start (m/s): a toss (with --alpha-deg; from the hand with
    /// --hold).
    #[arg(long, default_value_t = 0.0)]
    pub vy: f64,
    /// Write the impacts' sound beside the video (OUT's stem + .wav, 48 kHz).
    #[arg(long)]
    pub audio: bool,
    /// Add a hand clap to the sound at this time (s).
    #[arg(long, value_name = "S")]
    pub clap_at: Option<f64>,
    /// Air drag on the ball, as its terminal speed (m/s; a table-tennis ball's is about 9), or
    /// none (free flight, the paper's model).
    #[arg(long, value_name = "VT_MPS|none", default_value = "none")]
    pub drag: String,
    /// A rolling shutter: the full-frame readout time (ms, under the frame interval; 0: global).
    #[arg(long, value_name = "MS", default_value_t = 0.0)]
    pub readout: f64,
    /// The direction the readout sweeps the frame as written: +y (top to bottom, a landscape
    /// sensor), -y, +x (left to right: an upright phone's stored rows shown turned) or -x.
    #[arg(
        long,
        value_name = "AXIS",
        default_value = "+y",
        allow_hyphen_values = true
    )]
    pub readout_axis: String,
    /// Phone footage: the ball held under a hand this long (s) before it is let go.
    #[arg(long, value_name = "S", default_value_t = 0.0)]
    pub hold: f64,
    /// Phone footage: an arm reaches in from the right at this time (s).
    #[arg(long, value_name = "S")]
    pub arm_at: Option<f64>,
    /// Phone footage: the floor at the frame's bottom edge, the ball cut by it at each bounce.
    #[arg(long)]
    pub floor_at_edge: bool,
    /// Phone footage: a light wall behind the ball.
    #[arg(long)]
    pub light_wall: bool,
    /// Phone footage: every frame shown twice (a 30 fps clip exported at 60 fps).
    #[arg(long)]
    pub doubled: bool,
    /// Phone footage: the exposure and white balance drift.
    #[arg(long)]
    pub auto_exposure: bool,
    /// Phone footage: outdoor sound (traffic, footsteps, voices) under the impacts.
    #[arg(long)]
    pub outdoor_sound: bool,
    /// Phone footage: frame K exposed for fraction F of the frame interval (K:F), its exposure
    /// ending with the others' (as auto exposure steps, or a clip's last frame).
    #[arg(long, value_name = "K:F")]
    pub odd_exposure: Option<String>,
    /// Phone footage: frame K taken MS milliseconds after its frame's time (K:MS, before it when
    /// negative), its exposure the others' (as a clip's last frame can be).
    #[arg(long, value_name = "K:MS", allow_hyphen_values = true)]
    pub late_frame: Option<String>,
    /// Phone footage: the microphone this far from the impacts (m), so that each impact is
    /// heard 2.9 ms a metre after it happens (the truth's times are the impacts').
    #[arg(long, value_name = "M", default_value_t = 0.0)]
    pub mic_distance: f64,
    /// Phone footage: the camera held in a hand, the picture moving by up to about PX (a sway
    /// near 1.2 Hz and a tremor near 5 Hz).
    #[arg(long, value_name = "PX", default_value_t = 0.0)]
    pub shake: f64,
    /// Phone footage: the hand-held camera also rolls, turning the picture about its centre by
    /// up to about DEG (a sway near 0.7 Hz and a tremor near 4 Hz).
    #[arg(long, value_name = "DEG", default_value_t = 0.0)]
    pub roll: f64,
    /// Phone footage: a room behind the ball (a framed picture, a door's edge), not a bare wall.
    #[arg(long)]
    pub room: bool,
    /// The video to write (.mp4).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

/// `K:F`: a frame index and an exposure fraction in [0, 1].
fn parse_odd_exposure(v: &str) -> Result<(usize, f64)> {
    v.split_once(':')
        .and_then(|(k, f)| Some((k.parse::<usize>().ok()?, f.parse::<f64>().ok()?)))
        .filter(|(_, f)| (0.0..=1.0).contains(f))
        .ok_or_else(|| {
            Error::invalid(
                "odd-exposure",
                v,
                "FRAME:FRACTION, e.g. 120:1 (the frame's exposure over the frame interval, 0 to 1)",
            )
        })
}

/// `K:MS`: a frame index and a time in ms, to s.
fn parse_late_frame(v: &str) -> Result<(usize, f64)> {
    v.split_once(':')
        .and_then(|(k, ms)| Some((k.parse::<usize>().ok()?, ms.parse::<f64>().ok()?)))
        .filter(|(_, ms)| ms.is_finite())
        .map(|(k, ms)| (k, ms * 1e-3))
        .ok_or_else(|| {
            Error::invalid(
                "late-frame",
                v,
                "FRAME:MS, e.g. 119:5 (frame 119 taken 5 ms after its frame's time)",
            )
        })
}

impl RenderArgs {
    pub fn to_options(&self) -> Result<crate::render::RenderOptions> {
        let (w, h) = self
            .size
            .split_once('x')
            .and_then(|(a, b)| Some((a.parse::<usize>().ok()?, b.parse::<usize>().ok()?)))
            .ok_or_else(|| {
                Error::invalid("size", &self.size, "WIDTHxHEIGHT in pixels, e.g. 1280x720")
            })?;
        let color = crate::render::BALL_COLORS
            .iter()
            .find(|c| c.0 == self.ball_color.to_ascii_lowercase())
            .map(|c| c.1)
            .ok_or_else(|| {
                Error::invalid(
                    "ball-color",
                    &self.ball_color,
                    "orange, white, yellow-green or yellow",
                )
            })?;
        Ok(crate::render::RenderOptions {
            example: self.example.parse()?,
            fps: self.fps,
            width: w,
            height: h,
            px_per_m: self.px_per_m,
            ball_diameter_m: self.ball_diameter,
            ball_color: color,
            exposure: self.exposure,
            noise: self.noise,
            clutter: self.clutter,
            duration_s: self.duration,
            seed: self.seed,
            drop: self.alpha_deg.map(|a| crate::render::DropScene {
                alpha_rad: a.to_radians(),
                restitution: self.restitution,
                height_m: self.height,
                vx_mps: self.vx,
                vy_mps: self.vy,
            }),
            clap_at_s: self.clap_at,
            write_audio: self.audio || self.clap_at.is_some() || self.outdoor_sound,
            terminal_speed_mps: match self.drag.as_str() {
                "none" => None,
                v => Some(v.parse::<f64>().map_err(|_| {
                    Error::invalid("drag", v, "none, or the ball's terminal speed in m/s")
                })?),
            },
            readout_s: self.readout * 1e-3,
            readout_axis: self.readout_axis.parse()?,
            phone: crate::render::phone::Phone {
                hold_s: self.hold,
                arm_at_s: self.arm_at,
                floor_at_edge: self.floor_at_edge,
                light_wall: self.light_wall,
                doubled: self.doubled,
                auto_exposure: self.auto_exposure,
                outdoor_sound: self.outdoor_sound,
                odd_exposure: self
                    .odd_exposure
                    .as_deref()
                    .map(parse_odd_exposure)
                    .transpose()?,
                late_frame: self
                    .late_frame
                    .as_deref()
                    .map(parse_late_frame)
                    .transpose()?,
                mic_distance_m: self.mic_distance,
                shake_px: self.shake,
                roll_deg: self.roll,
                room: self.room,
            },
        })
    }
}

#[derive(Debug, clap::Args)]
pub struct TrackArgs {
    /// The video (.mp4, .mov, .avi, .mkv).
    pub video: PathBuf,
    /// Output directory [default: VIDEO's stem + .ricochet, beside VIDEO].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Narrow the search to a colour: orange, yellow, yellow-green, green, blue, red, pink, white,
    /// or an HSV range H1,S1,V1:H2,S2,V2 (H 0–180, S and V 0–255).
    #[arg(long, value_name = "NAME|HSV:HSV")]
    pub ball_color: Option<String>,
}

impl TrackArgs {
    pub fn out_dir(&self) -> PathBuf {
        self.out
            .clone()
            .unwrap_or_else(|| default_out_dir(&self.video))
    }
}

#[derive(Debug, clap::Args)]
pub struct ImpactsArgs {
    /// The recording; or --phyphox instead.
    #[arg(required_unless_present = "phyphox", conflicts_with = "phyphox")]
    pub file: Option<PathBuf>,
    /// The CSV export of phyphox's "(In)elastic collision" experiment (its "Energy" set: the
    /// bounce times) instead of a recording: its acoustic r with an uncertainty and the drag.
    #[arg(long, value_name = "CSV")]
    pub phyphox: Option<PathBuf>,
    /// The kind of ball, for its typical drag (the acoustic r with the drag's shorter flights
    /// undone): table-tennis (the default), tennis, golf, rubber, squash, football, basketball.
    #[arg(long, value_name = "NAME", default_value = "table-tennis")]
    pub ball: String,
    /// The ball's mass (kg) [default: the --ball preset's].
    #[arg(long, value_name = "KG")]
    pub ball_mass: Option<f64>,
    /// Air drag for the drag-corrected acoustic r: auto (the ball's typical terminal speed),
    /// none, or the terminal speed in m/s.
    #[arg(long, value_name = "auto|none|VT_MPS", default_value = "auto")]
    pub drag: String,
    /// How each impact's onset is read off the sound: template (the recording's own impact
    /// sound fitted to each click) or threshold (the first crossing of a quarter of the click's
    /// peak: the reference).
    #[arg(long, value_name = "template|threshold", default_value = "template")]
    pub onset: String,
    /// Output directory [default: FILE's stem + .ricochet, beside FILE].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

impl ImpactsArgs {
    /// The terminal speed (m/s) the drag-corrected acoustic r uses, None for no drag.
    pub fn terminal_speed_mps(&self) -> Result<Option<f64>> {
        use crate::pipeline::DragOption;
        let (_, ball) = crate::drag::ball_settings(Some(&self.ball), None, self.ball_mass)?;
        Ok(match self.drag.parse::<DragOption>()? {
            DragOption::None => None,
            DragOption::TerminalSpeed(v) => Some(v),
            DragOption::Auto => ball.map(|b| b.terminal_speed_mps()),
        })
    }

    pub fn out_dir(&self) -> PathBuf {
        self.out.clone().unwrap_or_else(|| {
            default_out_dir(
                self.phyphox
                    .as_deref()
                    .or(self.file.as_deref())
                    .unwrap_or(std::path::Path::new("impacts")),
            )
        })
    }
}

/// `<stem>.ricochet/` beside `input`.
pub fn default_out_dir(input: &std::path::Path) -> PathBuf {
    let stem = input
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    input.with_file_name(format!("{stem}.ricochet"))
}

#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// The example: ex1, ex2, ex3, ex4, ex5, ex6, or va (Section V-A).
    pub name: String,
    /// Sample the measurements at this rate (Hz); without it the measurements are continuous.
    #[arg(long, value_name = "HZ", allow_hyphen_values = true)]
    pub rate: Option<f64>,
    /// Quantise the sampled positions to this step (m), as in Section V-A.
    #[arg(
        long,
        value_name = "M",
        default_value_t = 0.0,
        allow_hyphen_values = true
    )]
    pub quantize: f64,
    /// Discretisation of sampled measurements: exact (default) or euler (the paper's scheme).
    #[arg(long, value_name = "exact|euler", default_value = "exact")]
    pub scheme: String,
    /// The observer's ε (s); the paper's value of the example by default.
    #[arg(long, value_name = "E", allow_hyphen_values = true)]
    pub eps: Option<f64>,
    /// Seed of the random observer initialisation.
    #[arg(long, value_name = "S", default_value_t = DEFAULT_SEED)]
    pub seed: u64,
    /// Simulated duration (s); the example's default (short of its Zeno accumulation) otherwise.
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub duration: Option<f64>,
    /// Air drag on the ball (va, ex1, ex2; with --rate), as its terminal speed in m/s, in the
    /// plant and in the observer's model; none for the paper's linear flow.
    #[arg(long, value_name = "VT_MPS|none", default_value = "none")]
    pub drag: String,
    /// Output directory [default: NAME.ricochet].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

impl SimulateArgs {
    /// The typed options, validated.
    pub fn to_options(&self) -> Result<SimulateOptions> {
        let example: ExampleName = self.name.parse()?;
        let scheme: Scheme = self.scheme.parse()?;
        let opts = SimulateOptions {
            example,
            rate_hz: self.rate,
            quantize_m: self.quantize,
            scheme,
            eps: self.eps,
            seed: self.seed,
            duration_s: self.duration,
            terminal_speed_mps: match self.drag.parse()? {
                crate::pipeline::DragOption::None => None,
                crate::pipeline::DragOption::TerminalSpeed(v) => Some(v),
                crate::pipeline::DragOption::Auto => {
                    return Err(Error::invalid(
                        "drag",
                        "auto",
                        "none or a terminal speed in m/s (a simulation has no clip to estimate it from)",
                    ))
                }
            },
        };
        opts.validate()?;
        Ok(opts)
    }

    pub fn out_dir(&self) -> PathBuf {
        self.out.clone().unwrap_or_else(|| {
            PathBuf::from(format!("{}.ricochet", self.name.to_ascii_lowercase()))
        })
    }
}

/// The exit code of an error: 2 for input the user can correct, 1 for the rest.
pub mod analyze;
pub mod batch;
pub mod commands;

pub fn exit_code(err: &Error) -> i32 {
    match err {
        Error::InvalidSetting { .. }
        | Error::UnknownExample(_)
        | Error::Audio { .. }
        | Error::Video { .. }
        | Error::Mismatch(_)
        | Error::Analysis(_)
        | Error::Config { .. }
        | Error::OutOfOrder { .. } => 2,
        Error::Doubtful(_) => 3,
        _ => 1,
    }
}
