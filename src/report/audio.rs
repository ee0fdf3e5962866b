//! Outputs of `ricochet impacts`: `impacts.csv`, `flights.csv` and the figure `audio.png|svg`
//! (waveform, detection function, impacts in and out of the bounce rhythm).

use super::figures::write_both;
use super::write_atomic;
use crate::audio::impacts::Detection;
use crate::audio::restitution::AcousticRestitution;
use crate::audio::AudioTrack;
use crate::error::Result;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Writes `impacts.csv`: `time_s,strength,score,in_rhythm,peak_time_s`, times on the movie's
/// timeline (s), strength in dB above the noise floor, score 0–1.
pub fn write_impacts_csv(track: &AudioTrack, det: &Detection, path: &Path) -> Result<()> {
    write_atomic(path, |w| {
        let mut out = csv::Writer::from_writer(w);
        out.write_record([
            "time_s",
            "strength",
            "score",
            "in_rhythm",
            "peak_time_s",
            "spectral_similarity",
            "decay_ms",
        ])?;
        let opt =
            |v: Option<f64>, digits: usize| v.map_or(String::new(), |x| format!("{x:.digits$}"));
        for i in &det.impacts {
            out.write_record([
                format!("{:.6}", i.time_s + track.t0_s),
                format!("{:.2}", i.strength_db),
                format!("{:.3}", i.score),
                i.in_rhythm.to_string(),
                format!("{:.6}", i.peak_time_s + track.t0_s),
                opt(i.spectral_similarity, 3),
                opt(i.decay_ms, 1),
            ])?;
        }
        out.flush()
    })
}

/// Writes `flights.csv`: per flight of the bounce rhythm its time (s) and the ratio to the
/// previous one (the per-bounce acoustic restitution), with drag the per-bounce r with the
/// drag's shorter flights undone (launch speed over the previous flight's landing speed), and
/// the speed of the impact that launched it (`speeds`, per bounce).
pub fn write_flights_csv(
    acoustic: &AcousticRestitution,
    with_drag: Option<&AcousticRestitution>,
    speeds: Option<&[f64]>,
    path: &Path,
) -> Result<()> {
    let cell = |a: &AcousticRestitution, k: usize| {
        if k == 0 {
            String::new()
        } else {
            a.per_bounce
                .get(k - 1)
                .map_or(String::new(), |r| format!("{r:.5}"))
        }
    };
    write_atomic(path, |w| {
        let mut out = csv::Writer::from_writer(w);
        out.write_record([
            "flight",
            "flight_time_s",
            "ratio_to_previous",
            "r_with_drag",
            "impact_speed_mps",
        ])?;
        for (k, t) in acoustic.flight_times_s.iter().enumerate() {
            out.write_record([
                (k + 1).to_string(),
                format!("{t:.6}"),
                cell(acoustic, k),
                with_drag.map_or(String::new(), |d| cell(d, k)),
                k.checked_sub(1)
                    .and_then(|b| speeds?.get(b))
                    .map_or(String::new(), |v| format!("{v:.4}")),
            ])?;
        }
        out.flush()
    })
}

type DrawResult = super::figures::DrawResult<()>;

/// The impact marks of the audio figure: times on the movie's timeline (s) and what they mean.
#[derive(Debug, Clone)]
pub struct AudioMarks {
    pub accepted: Vec<f64>,
    pub rejected: Vec<f64>,
    pub accepted_label: &'static str,
    pub rejected_label: &'static str,
}

impl AudioMarks {
    /// The detector's own verdict: in the bounce rhythm or off it (`ricochet impacts`).
    pub fn rhythm(track: &AudioTrack, det: &Detection) -> Self {
        let pick = |keep: bool| -> Vec<f64> {
            det.impacts
                .iter()
                .filter(|i| i.in_rhythm == keep)
                .map(|i| i.time_s + track.t0_s)
                .collect()
        };
        AudioMarks {
            accepted: pick(true),
            rejected: pick(false),
            accepted_label: "impact (bounce rhythm)",
            rejected_label: "candidate off the rhythm (low score)",
        }
    }
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    track: &AudioTrack,
    det: &Detection,
    marks: &AudioMarks,
) -> DrawResult {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (top, bottom) = root.split_vertically(root.dim_in_pixel().1 / 2);
    let t0 = track.t0_s;
    let t1 = t0 + track.duration_s().max(1e-3);
    let (accepted, rejected) = (&marks.accepted, &marks.rejected);
    let green = RGBColor(0, 150, 70);
    let red = RGBColor(220, 50, 32);
    // Waveform: min and max per pixel column, so that no click is lost to decimation.
    let peak = track.peak().max(1e-6) as f64;
    let mut chart = ChartBuilder::on(&top)
        .caption(
            format!("{} — sound and detected impacts", track.source),
            ("sans-serif", 18),
        )
        .margin(10)
        .x_label_area_size(36)
        .y_label_area_size(70)
        .build_cartesian_2d(t0..t1, -1.05 * peak..1.05 * peak)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc("amplitude [full scale]")
        .draw()
        .map_err(|e| e.to_string())?;
    let cols = 1400usize;
    let per = (track.samples.len() / cols).max(1);
    let sr = track.sample_rate as f64;
    let bars: Vec<(f64, f64, f64)> = track
        .samples
        .chunks(per)
        .enumerate()
        .map(|(k, c)| {
            let (lo, hi) = c
                .iter()
                .fold((f32::MAX, f32::MIN), |(a, b), &v| (a.min(v), b.max(v)));
            (t0 + (k * per) as f64 / sr, lo as f64, hi as f64)
        })
        .collect();
    chart
        .draw_series(
            bars.iter()
                .map(|&(t, lo, hi)| PathElement::new(vec![(t, lo), (t, hi)], RGBColor(0, 90, 181))),
        )
        .map_err(|e| e.to_string())?
        .label("waveform")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RGBColor(0, 90, 181)));
    // The impacts in the rhythm (a full-height line) and the candidates off it (a short line at the
    // bottom): the same on both panels.
    let impact_marks = |chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
                        in_span: (f64, f64),
                        off_span: (f64, f64)|
     -> DrawResult {
        for (times, (lo, hi), color, label) in [
            (accepted, in_span, green, marks.accepted_label),
            (rejected, off_span, red, marks.rejected_label),
        ] {
            chart
                .draw_series(
                    times
                        .iter()
                        .map(|&t| PathElement::new(vec![(t, lo), (t, hi)], color.stroke_width(1))),
                )
                .map_err(|e| e.to_string())?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
        }
        Ok(())
    };
    impact_marks(
        &mut chart,
        (-1.05 * peak, 1.05 * peak),
        (-1.05 * peak, -0.6 * peak),
    )?;
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.3))
        .draw()
        .map_err(|e| e.to_string())?;

    let hi_db = det.function_db.iter().fold(30.0f32, |m, v| m.max(*v)) as f64 + 5.0;
    let mut chart = ChartBuilder::on(&bottom)
        .margin(10)
        .x_label_area_size(36)
        .y_label_area_size(70)
        .build_cartesian_2d(t0..t1, -10.0..hi_db)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc("detection function [dB above noise floor]")
        .draw()
        .map_err(|e| e.to_string())?;
    let fr = det.function_rate_hz;
    chart
        .draw_series(LineSeries::new(
            det.function_db
                .iter()
                .enumerate()
                .map(|(k, v)| (t0 + k as f64 / fr, *v as f64)),
            BLACK.stroke_width(1),
        ))
        .map_err(|e| e.to_string())?
        .label("energy of the first difference, 1 ms window")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
    impact_marks(&mut chart, (-10.0, hi_db), (-10.0, 0.0))?;
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.3))
        .draw()
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}

/// Writes `audio.png` and `audio.svg` into `dir`; returns their paths.
pub fn write_audio_figure(
    track: &AudioTrack,
    det: &Detection,
    marks: &AudioMarks,
    dir: &Path,
) -> Result<Vec<std::path::PathBuf>> {
    let stem = dir.join("audio");
    write_both(
        &stem,
        (1400, 800),
        |a| draw(a, track, det, marks),
        |a| draw(a, track, det, marks),
    )?;
    let (png, svg) = (stem.with_extension("png"), stem.with_extension("svg"));
    Ok(vec![png, svg])
}
