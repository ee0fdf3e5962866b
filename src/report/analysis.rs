//! The outputs of `ricochet analyze`: `summary.json`, `timeseries.csv`, `impacts.csv` and the
//! figures `estimates` (the paper's Fig. 5 layout) and `trajectory`, PNG and SVG. Every column
//! and key carries its unit.

use super::figures::{
    bounds, draw_estimates, legend_upper_right, padded, palette, trajectory_axes, write_both,
    Curve, DrawResult, Panel, PANEL_HEIGHT, WIDTH,
};
use super::tables::opt;
use super::write_atomic;
use crate::error::Result;
use crate::pipeline::{Analysis, Source};
use plotters::coord::Shift;
use plotters::prelude::*;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// The summary as JSON; `input` describes the recording (video and audio metadata, the track).
pub fn summary(a: &Analysis, input: Value) -> Value {
    let impacts: Vec<Value> = a
        .impacts
        .iter()
        .enumerate()
        .map(|(k, e)| {
            let mut v = serde_json::to_value(e).unwrap_or(Value::Null);
            if let Value::Object(m) = &mut v {
                m.insert("index".into(), json!(k + 1));
                m.insert(
                    "alpha_hat_deg".into(),
                    json!(e.alpha_hat_rad.map(f64::to_degrees)),
                );
            }
            v
        })
        .collect();
    let o = &a.options;
    json!({
        "ricochet_version": env!("CARGO_PKG_VERSION"),
        "input": input,
        "settings": {
            "ball_diameter_m": o.ball_diameter_m,
            "eps": o.eps,
            "eps_s": a.eps_s,
            "scheme": o.scheme,
            "observer": if o.known_alpha_rad.is_some() { "(16) known alpha" } else { "(11) unknown alpha and r" },
            "known_alpha_deg": o.known_alpha_rad.map(f64::to_degrees),
            "impacts": o.impacts,
            "sync": o.sync,
            "gravity": o.gravity,
            "onset": o.onset,
            "model_acceleration_mps2": a.model_acceleration_mps2,
        },
        "verdict": a.verdict,
        "restitution": a.restitution,
        "restitution_sd": a.restitution_sd,
        "restitution_ci95": a.intervals.restitution_ci95,
        "alpha_ci95_deg": a.intervals.alpha_ci95_deg,
        "restitution_per_impact": a.impacts.iter().map(|e| e.r_hat).collect::<Vec<_>>(),
        "alpha_rad": a.alpha_rad,
        "alpha_deg": a.alpha_rad.map(f64::to_degrees),
        "impacts": impacts,
        "rejected_sounds": a.rejected,
        "track_impacts_s": a.track_impacts,
        "scale_px_per_m": a.frame.scale.px_per_m,
        "scale": a.frame.scale,
        "world_origin_px": [a.frame.x_ref_px, a.frame.y_ref_px],
        "frame_interval_s": a.frame_dt_s,
        "acoustic_restitution": a.acoustic.as_ref().map(|x| x.r),
        "acoustic_restitution_sd": a.acoustic.as_ref().map(|x| x.r_std),
        "acoustic_restitution_with_drag": a.acoustic_with_drag.as_ref().map(|x| x.r),
        "acoustic_restitution_with_drag_sd": a.acoustic_with_drag.as_ref().map(|x| x.r_std),
        "acoustic_speed_dependence": a.acoustic_speed.as_ref().map(|s| json!({
            "mean_speed_mps": s.mean_speed_mps,
            "r_at_mean_speed": s.r_at_mean,
            "slope_per_mps": s.slope_per_mps,
            "slope_sd_per_mps": s.slope_sd_per_mps,
            "bounces": s.used,
            "drag_undone": a.acoustic_with_drag.is_some(),
        })),
        "drag": drag_summary(&a.drag),
        "timing": timing_summary(a),
        "audio_video_offset": {
            "estimate_s": a.offset.map(|x| x.offset_s),
            "spread_s": a.offset.map(|x| x.spread_s),
            "sd_s": a.offset.map(|x| x.sd_s),
            "pairs": a.offset.map(|x| x.pairs),
            "applied_s": a.offset_applied_s,
        },
        "gravity_check": a.gravity,
        "warnings": a.warnings,
    })
}

/// The `drag` block: the terminal speed used (m/s, null for none), where it came from, the
/// flights' own estimate and the r̂ the drag-free model reads from the same impacts.
fn drag_summary(d: &crate::pipeline::DragModel) -> Value {
    let finite = |x: f64| x.is_finite().then_some(x);
    json!({
        "terminal_speed_mps": d.terminal_speed_mps(),
        "sd": d.terminal_speed_sd_mps(),
        "source": d.source,
        "k_per_m": d.k_per_m,
        "ball": d.ball,
        "estimate": d.estimate.map(|e| json!({
            "terminal_speed_mps": finite(e.terminal_speed_mps()),
            "terminal_speed_sd_mps": finite(e.terminal_speed_sd_mps()),
            "k_per_m": e.k_per_m,
            "k_sd_per_m": finite(e.k_sd_per_m),
            "flights": e.flights,
            "determined": e.determined,
        })),
        "restitution_without_drag": d.restitution_without_drag,
    })
}

/// The `timing` block: the rolling shutter's readout the detections are timed with (ms), its sd,
/// where it came from, its direction in the displayed frame, what the track says, r̂ without
/// the correction, the exposure, and the acoustic r minus r̂ (the shutter-free cross-check).
fn timing_summary(a: &Analysis) -> Value {
    let t = &a.timing;
    let finite = |x: f64| x.is_finite().then_some(x);
    // The acoustic r never saw the shutter: the cross-check where it applies. Without drag the
    // flight-time ratios are exact on a plane at any angle (a flight lasts 2 v_n / (g cos α));
    // the drag's version models a vertical flight, so it is given on a level floor only.
    let level = a.alpha_rad.is_some_and(|al| al.abs() <= 2f64.to_radians());
    let acoustic_difference = match (a.acoustic_as_modelled(), a.restitution) {
        (Some(ac), Some(r)) if level || a.drag.k_per_m == 0.0 => Some(ac.r - r),
        _ => None,
    };
    json!({
        "readout_ms": t.readout_s * 1e3,
        "readout_sd_ms": t.readout_sd_s.and_then(|s| finite(s * 1e3)),
        "readout_source": t.source,
        "readout_axis": t.axis.map(|a| a.label()),
        "exposure_ms": t.exposure.map(|e| e.exposure_s * 1e3),
        "exposure_sd_ms": t.exposure.map(|e| e.sd_s * 1e3),
        "estimate": t.estimate.map(|e| json!({
            "readout_ms": e.readout_s * 1e3,
            "readout_sd_ms": finite(e.sd_s * 1e3),
            "drag_k_per_m": e.drag_k_per_m,
            "flights": e.flights,
            "determined": e.determined,
        })),
        "estimate_from_sound": t.sound.map(|s| json!({
            "readout_ms": s.readout_s * 1e3,
            "readout_sd_ms": finite(s.sd_s * 1e3),
            "audio_video_offset_ms": s.sync_s * 1e3,
            "impacts": s.impacts,
        })),
        "estimate_with_acoustic_r": t.acoustic.map(|a| json!({
            "readout_ms": a.readout_s * 1e3,
            "readout_sd_ms": a.sd_s * 1e3,
            "difference_at_estimate": a.at_estimate.difference,
            "difference_sd": a.at_estimate.sd,
            "difference_at_readout": a.at_choice.difference,
            "impacts": a.at_estimate.impacts,
        })),
        "restitution_without_correction": t.restitution_without_correction,
        "acoustic_difference": acoustic_difference,
    })
}

/// Writes `summary.json`.
pub fn write_summary(summary: &Value, path: &Path) -> Result<()> {
    write_atomic(path, |w| {
        serde_json::to_writer_pretty(&mut *w, summary).map_err(std::io::Error::other)?;
        writeln!(w)
    })
}

/// Writes `timeseries.csv`: one row per tracked frame (its time, and when the ball was exposed in
/// it: the time the observer used), measured q, q̂, v̂, α̂, r̂.
pub fn write_timeseries(a: &Analysis, path: &Path) -> Result<()> {
    write_atomic(path, |w| {
        let mut out = csv::Writer::from_writer(w);
        out.write_record([
            "t_s",
            "t_exposed_s",
            "frame",
            "q1_meas_m",
            "q2_meas_m",
            "q1_hat_m",
            "q2_hat_m",
            "v1_hat_mps",
            "v2_hat_mps",
            "alpha_hat_rad",
            "r_hat",
        ])?;
        for r in &a.rows {
            out.write_record([
                format!("{:.6}", r.t_frame_s),
                format!("{:.6}", r.t_s),
                r.frame.to_string(),
                format!("{:.6}", r.q[0]),
                format!("{:.6}", r.q[1]),
                format!("{:.6}", r.q_hat[0]),
                format!("{:.6}", r.q_hat[1]),
                format!("{:.6}", r.v_hat[0]),
                format!("{:.6}", r.v_hat[1]),
                opt(r.alpha_hat_rad),
                opt(r.r_hat),
            ])?;
        }
        out.flush()
    })
}

/// Writes `impacts.csv`: the accepted impacts with their estimates, then the rejected sounds.
pub fn write_impacts(a: &Analysis, path: &Path) -> Result<()> {
    write_atomic(path, |w| {
        let mut out = csv::Writer::from_writer(w);
        out.write_record([
            "index",
            "status",
            "time_s",
            "source",
            "audio_time_s",
            "audio_score",
            "track_time_s",
            "r_hat",
            "alpha_hat_rad",
            "converged",
            "v1_minus_mps",
            "v2_minus_mps",
            "v1_plus_mps",
            "v2_plus_mps",
            "track_r",
            "reason",
        ])?;
        for (k, e) in a.impacts.iter().enumerate() {
            let i = &e.impact;
            out.write_record([
                (k + 1).to_string(),
                if i.checked {
                    "accepted"
                } else {
                    "accepted (unchecked)"
                }
                .to_string(),
                format!("{:.6}", i.time_s),
                match i.source {
                    Source::Audio => "audio",
                    Source::Video => "video",
                }
                .to_string(),
                opt(i.audio_time_s),
                opt(i.audio_score),
                opt(i.track_time_s),
                opt(e.r_hat),
                opt(e.alpha_hat_rad),
                e.converged.to_string(),
                format!("{:.5}", e.v_minus_mps[0]),
                format!("{:.5}", e.v_minus_mps[1]),
                format!("{:.5}", e.v_plus_mps[0]),
                format!("{:.5}", e.v_plus_mps[1]),
                opt(i.track_r),
                String::new(),
            ])?;
        }
        for r in &a.rejected {
            let mut row = vec![String::new(); 16];
            row[1] = "rejected".into();
            row[2] = format!("{:.6}", r.time_s);
            row[3] = "audio".into();
            row[4] = format!("{:.6}", r.time_s);
            row[5] = format!("{}", r.score);
            row[15] = r.reason.clone();
            out.write_record(row)?;
        }
        out.flush()
    })
}

fn estimate_panels(a: &Analysis) -> Vec<Panel> {
    let rows = &a.rows;
    let mut q = Panel {
        y_desc: "q [m]".into(),
        curves: vec![],
        markers: vec![],
        marker_label: "",
        y_range: None,
    };
    let mut v = Panel {
        y_desc: "v [m/s]".into(),
        curves: vec![],
        markers: vec![],
        marker_label: "",
        y_range: None,
    };
    for i in 0..2 {
        let col = palette(i);
        q.curves.push(Curve {
            label: format!("q{} measured", i + 1),
            points: rows.iter().map(|r| (r.t_s, r.q[i])).collect(),
            color: col,
            truth: true,
        });
        q.curves.push(Curve {
            label: format!("q{} estimate", i + 1),
            points: rows.iter().map(|r| (r.t_s, r.q_hat[i])).collect(),
            color: col,
            truth: false,
        });
        v.curves.push(Curve {
            label: format!("v{} estimate", i + 1),
            points: rows.iter().map(|r| (r.t_s, r.v_hat[i])).collect(),
            color: col,
            truth: false,
        });
    }
    // The measured q sets the range, so that the estimate's first transient does not flatten it.
    let (lo, hi) = bounds(
        q.curves
            .iter()
            .filter(|c| c.truth)
            .flat_map(|c| c.points.iter().map(|p| &p.1)),
    );
    q.y_range = Some(padded(lo, hi));
    let (lo, hi) = bounds(a.impacts.iter().flat_map(|e| {
        [
            &e.v_minus_mps[0],
            &e.v_minus_mps[1],
            &e.v_plus_mps[0],
            &e.v_plus_mps[1],
        ]
    }));
    if lo.is_finite() {
        let span = hi - lo;
        v.y_range = Some(padded(lo - 0.2 * span, hi + 0.2 * span));
    }
    let col = palette(0);
    let mut panels = vec![q, v];
    if a.options.known_alpha_rad.is_none() {
        let mut alpha = Panel {
            y_desc: "α [deg]".into(),
            curves: vec![Curve {
                label: "α estimate".into(),
                points: rows
                    .iter()
                    .filter_map(|r| r.alpha_hat_rad.map(|x| (r.t_s, x.to_degrees())))
                    .collect(),
                color: col,
                truth: false,
            }],
            markers: a
                .impacts
                .iter()
                .filter_map(|e| Some((e.estimated_at_s?, e.alpha_hat_rad?.to_degrees(), col)))
                .collect(),
            marker_label: "α̂ of each impact",
            y_range: None,
        };
        let c = a.alpha_rad.unwrap_or(0.0).to_degrees();
        alpha.y_range = Some((c - 10.0)..(c + 10.0));
        panels.push(alpha);
    }
    let c = a.restitution.unwrap_or(0.8);
    panels.push(Panel {
        y_desc: "r [-]".into(),
        curves: vec![Curve {
            label: "r estimate".into(),
            points: rows
                .iter()
                .filter_map(|r| r.r_hat.map(|x| (r.t_s, x)))
                .collect(),
            color: col,
            truth: false,
        }],
        markers: a
            .impacts
            .iter()
            .filter_map(|e| Some((e.estimated_at_s?, e.r_hat?, col)))
            .collect(),
        marker_label: "r̂ of each impact",
        y_range: Some((c - 0.15).max(0.0)..(c + 0.15)),
    });
    panels
}

fn draw_trajectory<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    a: &Analysis,
    title: &str,
) -> DrawResult<()> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (x_lo, x_hi) = bounds(a.rows.iter().map(|r| &r.q[0]));
    let (y_lo, y_hi) = bounds(a.rows.iter().map(|r| &r.q[1]));
    // Equal-ish margins: a bounce sequence is wide and low.
    let xr = padded(x_lo, x_hi);
    let yr = padded(y_lo.min(-0.02), y_hi);
    let mut chart = trajectory_axes(&root, title, xr.clone(), yr.clone())?;
    let blue = palette(0);
    chart
        .draw_series(
            a.rows
                .iter()
                .map(|r| Circle::new((r.q[0], r.q[1]), 2, blue.mix(0.5).filled())),
        )
        .map_err(|e| e.to_string())?
        .label("q measured (tracked frames)")
        .legend(move |(x, y)| Circle::new((x + 10, y), 3, blue.filled()));
    let red = palette(1);
    chart
        .draw_series(LineSeries::new(
            a.rows.iter().map(|r| (r.q_hat[0], r.q_hat[1])),
            red.stroke_width(2),
        ))
        .map_err(|e| e.to_string())?
        .label("q̂ (observer)")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], red.stroke_width(2)));
    // Impact points: the observer's position at each impact.
    let at_impacts: Vec<(f64, f64)> = a
        .impacts
        .iter()
        .filter_map(|e| {
            let t = e.impact.time_s;
            let k = a.rows.iter().position(|r| r.t_s >= t)?;
            let r = &a.rows[k.saturating_sub(1)];
            Some((
                r.q_hat[0] + r.v_hat[0] * (t - r.t_s),
                r.q_hat[1] + r.v_hat[1] * (t - r.t_s),
            ))
        })
        .collect();
    // The estimated surface: the line at α̂ through the mean impact point.
    if let (Some(alpha), false) = (a.alpha_rad, at_impacts.is_empty()) {
        let n = at_impacts.len() as f64;
        let (cx, cy) = at_impacts
            .iter()
            .fold((0.0, 0.0), |s, p| (s.0 + p.0 / n, s.1 + p.1 / n));
        let line: Vec<(f64, f64)> = [xr.start, xr.end]
            .iter()
            .map(|&x| (x, cy + alpha.tan() * (x - cx)))
            .collect();
        chart
            .draw_series(LineSeries::new(line, BLACK.stroke_width(2)))
            .map_err(|e| e.to_string())?
            .label(format!(
                "surface at α̂ = {:.2}° (ball centre at contact)",
                alpha.to_degrees()
            ))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    }
    chart
        .draw_series(
            at_impacts
                .iter()
                .map(|&p| Circle::new(p, 5, BLACK.filled())),
        )
        .map_err(|e| e.to_string())?
        .label("impacts")
        .legend(|(x, y)| Circle::new((x + 10, y), 4, BLACK.filled()));
    legend_upper_right(&mut chart)?;
    root.present().map_err(|e| e.to_string())
}

/// Writes `estimates.png|svg` and `trajectory.png|svg` into `dir`; returns their paths.
pub fn write_figures(a: &Analysis, title: &str, dir: &Path) -> Result<Vec<PathBuf>> {
    let panels = estimate_panels(a);
    let impact_times: Vec<f64> = a.impacts.iter().map(|e| e.impact.time_s).collect();
    let t0 = a.rows.first().map_or(0.0, |r| r.t_s);
    let t1 = a.rows.last().map_or(1.0, |r| r.t_s).max(t0 + 1e-6);
    let stem = dir.join("estimates");
    let tstem = dir.join("trajectory");
    // The two figures side by side, each as PNG and SVG: four drawings for the two painters.
    let (estimates, trajectory) = super::figures::painters().join(
        || {
            write_both(
                &stem,
                (WIDTH, PANEL_HEIGHT * panels.len() as u32),
                |d| draw_estimates(d, title, t0..t1, &impact_times, &panels),
                |d| draw_estimates(d, title, t0..t1, &impact_times, &panels),
            )
        },
        || {
            write_both(
                &tstem,
                (WIDTH, 700),
                |d| draw_trajectory(d, a, title),
                |d| draw_trajectory(d, a, title),
            )
        },
    );
    estimates?;
    trajectory?;
    Ok(vec![
        stem.with_extension("png"),
        stem.with_extension("svg"),
        tstem.with_extension("png"),
        tstem.with_extension("svg"),
    ])
}
