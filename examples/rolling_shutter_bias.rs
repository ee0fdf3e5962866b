//! What a rolling shutter does to r̂: `cargo run --release --example rolling_shutter_bias`.
//!
//! A phone's sensor reads its rows one after another: row y of a frame stamped t is exposed at
//! t + (y/H)·τ, τ the readout time. A falling ball is then seen further along (rows below are
//! later) and a rising one less far, so its apparent speed is v/(1 − v·τ/H) (v in px/s, y down):
//! faster going down, slower going up, and r̂ = |v⁺|/|v⁻| comes out low by about
//! (1 + r)·r·|v⁻|·τ/H. This films an exact drop through that shutter (no noise, exact impact
//! times from the sound) and prints r̂ for a few readout times.
use ricochet::audio::impacts::{detect, DetectorConfig};
use ricochet::audio::synth::{add_click, room_noise};
use ricochet::audio::AudioTrack;
use ricochet::hybrid::examples::drop_onto_line;
use ricochet::hybrid::{solve, SolveOptions};
use ricochet::pipeline::{analyze, AnalyzeOptions};
use ricochet::track::clean::TrackRow;
use ricochet::track::Detection;

fn main() {
    let (px_per_m, rows_h, floor_row, fps, r, duration) = (1000.0, 1080.0, 1000.0, 60.0, 0.8, 3.0);
    let ex = drop_onto_line(0.0, r, 0.6, (0.3, 0.0));
    let arc = solve(
        &ex.plant,
        0.0,
        ex.x0.clone(),
        &SolveOptions {
            t_end: duration + 0.1,
            ..SolveOptions::default()
        },
    );
    let impacts: Vec<f64> = arc.jumps.iter().map(|j| j.t).collect();
    let sr = 48_000.0;
    let mut x = room_noise((duration * sr) as usize, sr, 0.002, 5);
    for (k, &t) in impacts.iter().enumerate() {
        add_click(&mut x, sr, t, 0.8 * 0.85f64.powi(k as i32));
    }
    let det = detect(&x, sr, &DetectorConfig::default());
    let sound = AudioTrack::synthetic(x, 48_000);
    let image = |t: f64| {
        let q = arc.state_at(&ex.plant, t.max(0.0)).q;
        (640.0 + q[0] * px_per_m, floor_row - q[1] * px_per_m)
    };
    let v_impact = 2.0 * 9.81 * 0.6f64;
    println!(
        "drop from 0.6 m (impact at {:.2} m/s, {:.0} px/s), r = {r}, {fps} fps, {rows_h} rows, {px_per_m} px/m",
        v_impact.sqrt(),
        v_impact.sqrt() * px_per_m
    );
    println!("readout τ [ms]   r̂        r̂ − r     first-order prediction");
    for tau_ms in [0.0, 5.0, 10.0, 15.0] {
        let tau = tau_ms * 1e-3;
        let n = (duration * fps) as usize;
        let rows: Vec<TrackRow> = (0..n)
            .map(|k| {
                let t = k as f64 / fps;
                // The row the ball is seen on is exposed at t + (y/H)τ: a fixed point.
                let mut p = image(t);
                for _ in 0..20 {
                    p = image(t + p.1 / rows_h * tau);
                }
                TrackRow {
                    t_s: t,
                    frame: k,
                    detection: Some(Detection {
                        x_px: p.0,
                        y_px: p.1,
                        diameter_px: 0.04 * px_per_m,
                        score: 1.0,
                        streak_px: 0.0,
                        edge_cut: false,
                    }),
                    duplicate: false,
                    held: false,
                }
            })
            .collect();
        let a = analyze(&rows, Some((&sound, &det)), &AnalyzeOptions::default());
        let r_hat = a.ok().and_then(|a| a.restitution);
        let w = v_impact.sqrt() * px_per_m * tau / rows_h;
        match r_hat {
            Some(rh) => println!(
                "{tau_ms:>8.0}        {rh:.4}   {:+.4}    {:+.4}",
                rh - r,
                -(1.0 + r) * r * w
            ),
            None => println!("{tau_ms:>8.0}        (no estimate)"),
        }
    }
}
