//! The analysis (pure): a simulated track in pixels and a synthetic sound in, r̂ and α̂ out.
//! The track is the exact hybrid arc of a ball dropped onto a line, filmed by an ideal camera
//! with Gaussian centre noise; the sound has a click at every impact and, optionally, a clap.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use ricochet::audio::impacts::{detect, DetectorConfig};
use ricochet::audio::synth::{add_clap, add_click, room_noise};
use ricochet::audio::AudioTrack;
use ricochet::hybrid::examples::drop_onto_line;
use ricochet::hybrid::{solve, SolveOptions};
use ricochet::pipeline::{
    analyze, AnalyzeOptions, DragOption, DragSource, ImpactSource, Source, Sync,
};
use ricochet::track::clean::TrackRow;
use ricochet::track::Detection;

const PX_PER_M: f64 = 600.0;
const BALL_M: f64 = 0.04;

struct Scene {
    rows: Vec<TrackRow>,
    impacts: Vec<f64>,
}

/// The track of a drop at `fps` with `noise_px` of centre noise (and 2 % diameter noise).
fn film(alpha_deg: f64, r: f64, fps: f64, duration: f64, noise_px: f64, seed: u64) -> Scene {
    let ex = drop_onto_line(alpha_deg.to_radians(), r, 0.6, (0.3, 0.0));
    let arc = solve(
        &ex.plant,
        0.0,
        ex.x0.clone(),
        &SolveOptions {
            t_end: duration,
            ..SolveOptions::default()
        },
    );
    let position = |t: f64| {
        let q = arc.state_at(&ex.plant, t).q;
        [q[0], q[1]]
    };
    let impacts = arc.jumps.iter().map(|j| j.t).collect();
    camera(&position, impacts, BALL_M, fps, duration, noise_px, seed)
}

/// The track of a ball of diameter `ball_m` with air drag (terminal speed `vt`), dropped from
/// `height` with a horizontal speed of 0.3 m/s.
#[allow(clippy::too_many_arguments)]
fn film_with_drag(
    alpha_deg: f64,
    r: f64,
    height: f64,
    vt: f64,
    ball_m: f64,
    fps: f64,
    duration: f64,
    noise_px: f64,
) -> Scene {
    let ex = drop_onto_line(alpha_deg.to_radians(), r, height, (0.3, 0.0));
    let arc = ricochet::drag::DragArc::solve(
        &ex.plant,
        &ex.x0,
        ricochet::drag::drag_constant(vt),
        duration,
    )
    .unwrap();
    let impacts = arc.jumps.iter().map(|j| j.t).collect();
    camera(
        &|t| arc.state_at(t).0,
        impacts,
        ball_m,
        fps,
        duration,
        noise_px,
        3,
    )
}

/// An ideal camera at PX_PER_M filming `position(t)` (m) with Gaussian centre noise.
fn camera(
    position: &dyn Fn(f64) -> [f64; 2],
    impacts: Vec<f64>,
    ball_m: f64,
    fps: f64,
    duration: f64,
    noise_px: f64,
    seed: u64,
) -> Scene {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut gauss = move || {
        // Box–Muller.
        let (u, v): (f64, f64) = (rng.gen_range(1e-12..1.0), rng.gen_range(0.0..1.0));
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    };
    let n = (duration * fps) as usize;
    let rows = (0..n)
        .map(|k| {
            let t = k as f64 / fps;
            let q = position(t);
            TrackRow {
                t_s: t,
                frame: k,
                detection: Some(Detection {
                    x_px: 640.0 + q[0] * PX_PER_M + noise_px * gauss(),
                    y_px: 600.0 - q[1] * PX_PER_M + noise_px * gauss(),
                    diameter_px: ball_m * PX_PER_M * (1.0 + 0.02 * gauss()),
                    score: 1.0,
                    streak_px: 0.0,
                    edge_cut: false,
                }),
                duplicate: false,
                held: false,
            }
        })
        .collect();
    Scene { rows, impacts }
}

/// A sound with a click at each impact and an optional clap, its detection.
fn sound(
    impacts: &[f64],
    duration: f64,
    clap: Option<f64>,
) -> (AudioTrack, ricochet::audio::impacts::Detection) {
    let sr = 48_000.0;
    let mut x = room_noise((duration * sr) as usize, sr, 0.002, 5);
    for (k, &t) in impacts.iter().enumerate() {
        add_click(&mut x, sr, t, 0.8 * 0.85f64.powi(k as i32));
    }
    if let Some(t) = clap {
        add_clap(&mut x, sr, t, 0.5, 9);
    }
    let det = detect(&x, sr, &DetectorConfig::default());
    let track = AudioTrack::synthetic(x, 48_000);
    (track, det)
}

#[test]
fn level_drop_with_sound_gives_r_and_alpha() {
    let s = film(0.0, 0.8, 120.0, 2.5, 0.3, 1);
    let (track, det) = sound(&s.impacts, 2.5, None);
    let a = analyze(&s.rows, Some((&track, &det)), &AnalyzeOptions::default()).unwrap();
    let r = a.restitution.unwrap();
    assert!((r - 0.8).abs() < 0.01, "r̂ {r}");
    assert!(
        a.alpha_rad.unwrap().to_degrees().abs() < 0.5,
        "α̂ {:?}",
        a.alpha_rad
    );
    // The sound's times are used as they are: within the click synthesis's sample (21 µs).
    for e in &a.impacts {
        assert_eq!(e.impact.source, Source::Audio);
        let d = s
            .impacts
            .iter()
            .map(|t| (t - e.impact.time_s).abs())
            .fold(f64::INFINITY, f64::min);
        assert!(d < 1e-4, "impact at {} is {d} s off", e.impact.time_s);
    }
    // The scale is the camera's within the diameter noise's median error.
    assert!((a.frame.scale.px_per_m / PX_PER_M - 1.0).abs() < 0.01);
    // The offset between the sound and the track's impacts: none was made, none is found.
    let o = a.offset.unwrap();
    assert!(o.offset_s.abs() < 2e-3, "{o:?}");
}

#[test]
fn inclined_surface_and_known_alpha() {
    let s = film(10.0, 0.7, 240.0, 2.0, 0.3, 2);
    let (track, det) = sound(&s.impacts, 2.0, None);
    let a = analyze(&s.rows, Some((&track, &det)), &AnalyzeOptions::default()).unwrap();
    assert!(
        (a.restitution.unwrap() - 0.7).abs() < 0.01,
        "{:?}",
        a.restitution
    );
    assert!(
        (a.alpha_rad.unwrap().to_degrees() - 10.0).abs() < 0.5,
        "{:?}",
        a.alpha_rad
    );
    let opts = AnalyzeOptions {
        known_alpha_rad: Some(10f64.to_radians()),
        ..AnalyzeOptions::default()
    };
    let k = analyze(&s.rows, Some((&track, &det)), &opts).unwrap();
    assert!(
        (k.restitution.unwrap() - 0.7).abs() < 0.01,
        "{:?}",
        k.restitution
    );
    assert_eq!(k.alpha_rad, Some(10f64.to_radians()));
}

#[test]
fn a_clap_mid_flight_is_rejected() {
    let s = film(0.0, 0.85, 60.0, 2.5, 0.5, 3);
    let clap = 0.5 * (s.impacts[0] + s.impacts[1]);
    let (track, det) = sound(&s.impacts, 2.5, Some(clap));
    let a = analyze(&s.rows, Some((&track, &det)), &AnalyzeOptions::default()).unwrap();
    assert!(
        a.rejected.iter().any(|r| (r.time_s - clap).abs() < 0.01),
        "{:?}",
        a.rejected
    );
    assert!(a
        .impacts
        .iter()
        .all(|e| (e.impact.time_s - clap).abs() > 0.05));
    assert!(
        (a.restitution.unwrap() - 0.85).abs() < 0.02,
        "{:?}",
        a.restitution
    );
}

#[test]
fn without_sound_the_track_gives_the_impacts() {
    let s = film(0.0, 0.8, 120.0, 2.5, 0.3, 4);
    let a = analyze(&s.rows, None, &AnalyzeOptions::default()).unwrap();
    assert!(
        a.warnings.iter().any(|w| w.contains("come from the track")),
        "{:?}",
        a.warnings
    );
    assert!(a.impacts.len() >= 4);
    for e in &a.impacts {
        assert_eq!(e.impact.source, Source::Video);
        let d = s
            .impacts
            .iter()
            .map(|t| (t - e.impact.time_s).abs())
            .fold(f64::INFINITY, f64::min);
        // Sub-frame: well under the frame interval (8.3 ms).
        assert!(d < 1.5e-3, "impact at {} is {d} s off", e.impact.time_s);
    }
    assert!(
        (a.restitution.unwrap() - 0.8).abs() < 0.03,
        "{:?}",
        a.restitution
    );
    // --impacts video with a sound present gives the same impacts.
    let (track, det) = sound(&s.impacts, 2.5, None);
    let opts = AnalyzeOptions {
        impacts: ImpactSource::Video,
        ..AnalyzeOptions::default()
    };
    let v = analyze(&s.rows, Some((&track, &det)), &opts).unwrap();
    assert_eq!(v.impacts.len(), a.impacts.len());
}

#[test]
fn a_late_sound_is_measured_and_applied_unless_told_not_to() {
    // The sound lags the picture by 20 ms (a phone's audio path, or 7 m of air).
    let s = film(0.0, 0.8, 240.0, 2.5, 0.3, 5);
    let lagged: Vec<f64> = s.impacts.iter().map(|t| t + 0.02).collect();
    let (track, det) = sound(&lagged, 2.6, None);
    // The default: measured and applied, so the impacts are the picture's.
    let b = analyze(&s.rows, Some((&track, &det)), &AnalyzeOptions::default()).unwrap();
    let o = b.offset.unwrap();
    assert!((o.offset_s - 0.02).abs() < 1e-3, "{o:?}");
    assert!((b.offset_applied_s - 0.02).abs() < 1e-3);
    for e in &b.impacts {
        let d = s
            .impacts
            .iter()
            .map(|t| (t - e.impact.time_s).abs())
            .fold(f64::INFINITY, f64::min);
        assert!(d < 1e-3, "impact at {} is {d} s off", e.impact.time_s);
    }
    assert!((b.restitution.unwrap() - 0.8).abs() < 0.01);
    // --sync none: the container's timeline kept, the offset said, and r̂ carries it.
    let kept = AnalyzeOptions {
        sync: Sync::None,
        ..AnalyzeOptions::default()
    };
    let a = analyze(&s.rows, Some((&track, &det)), &kept).unwrap();
    assert_eq!(a.offset_applied_s, 0.0);
    assert!(
        a.warnings.iter().any(|w| w.contains("--sync auto")),
        "{:?}",
        a.warnings
    );
    assert!(
        (a.restitution.unwrap() - 0.8).abs() > 0.05,
        "20 ms moves r̂: {:?}",
        a.restitution
    );
}

#[test]
fn an_offset_within_its_noise_is_not_applied() {
    // The sound on the picture's timeline: the offset the track measures is noise, and none is
    // applied.
    let s = film(0.0, 0.8, 240.0, 2.5, 0.3, 5);
    let (track, det) = sound(&s.impacts, 2.6, None);
    let a = analyze(&s.rows, Some((&track, &det)), &AnalyzeOptions::default()).unwrap();
    let o = a.offset.unwrap();
    assert!(!o.is_measured(), "{o:?}");
    assert_eq!(a.offset_applied_s, 0.0);
}

#[test]
fn too_little_track_is_an_error_not_a_panic() {
    let s = film(0.0, 0.8, 60.0, 0.03, 0.3, 6);
    assert!(analyze(&s.rows, None, &AnalyzeOptions::default()).is_err());
    assert!(analyze(&[], None, &AnalyzeOptions::default()).is_err());
    // One flight, no impact: an analysis without an estimate.
    let s = film(0.0, 0.8, 60.0, 0.3, 0.3, 7);
    let a = analyze(&s.rows, None, &AnalyzeOptions::default()).unwrap();
    assert!(a.restitution.is_none() && a.impacts.is_empty());
}

#[test]
fn a_table_tennis_track_with_drag_gives_r_and_the_terminal_speed() {
    // v_t = 8.5 m/s, dropped from 0.9 m, 120 fps, 0.3 px of noise: the flights determine the
    // drag, and the observer with it reads r.
    let s = film_with_drag(0.0, 0.9, 0.9, 8.5, BALL_M, 120.0, 3.0, 0.3);
    let (track, det) = sound(&s.impacts, 3.0, None);
    let a = analyze(&s.rows, Some((&track, &det)), &AnalyzeOptions::default()).unwrap();
    let r = a.restitution.unwrap();
    assert!((r - 0.9).abs() <= 0.005, "r̂ {r}");
    assert_eq!(a.drag.source, DragSource::Estimated);
    let vt = a.drag.terminal_speed_mps().unwrap();
    assert!((vt / 8.5 - 1.0).abs() <= 0.15, "v̂_t {vt}");
    let free = a.drag.restitution_without_drag.unwrap();
    assert!(0.9 - free > 0.02, "drag-free r̂ {free}");
    let corrected = a.acoustic_with_drag.as_ref().unwrap().r;
    assert!(
        (corrected - 0.9).abs() <= 0.003,
        "acoustic r with drag {corrected}"
    );
    // --drag none is the paper's free flight: the same track reads low.
    let none = AnalyzeOptions {
        drag: DragOption::None,
        ..AnalyzeOptions::default()
    };
    let b = analyze(&s.rows, Some((&track, &det)), &none).unwrap();
    assert_eq!(b.drag.source, DragSource::None);
    assert!(0.9 - b.restitution.unwrap() > 0.02, "{:?}", b.restitution);
    assert!(b.acoustic_with_drag.is_none());
}

#[test]
fn a_golf_ball_with_drag_needs_only_a_small_correction() {
    let golf = ricochet::drag::Ball::named("golf").unwrap();
    let s = film_with_drag(
        0.0,
        0.8,
        1.0,
        golf.terminal_speed_mps(),
        golf.diameter_m,
        120.0,
        3.0,
        0.3,
    );
    let (track, det) = sound(&s.impacts, 3.0, None);
    let opts = AnalyzeOptions {
        ball_diameter_m: golf.diameter_m,
        ball: Some(golf),
        ..AnalyzeOptions::default()
    };
    let a = analyze(&s.rows, Some((&track, &det)), &opts).unwrap();
    let r = a.restitution.unwrap();
    assert!((r - 0.8).abs() <= 0.005, "r̂ {r}");
    let free = a.drag.restitution_without_drag.unwrap_or(r);
    assert!((r - free).abs() < 0.01, "correction {}", r - free);
}

#[test]
fn flights_that_cannot_tell_the_drag_take_the_balls_and_say_so() {
    // Two flights of a drag-free ball at 30 fps with 1 px of noise: the estimate is too loose
    // to rule out a table-tennis ball's drag, so the preset is used and the warning says why.
    let s = film(0.0, 0.8, 30.0, 1.2, 1.0, 4);
    let (track, det) = sound(&s.impacts, 1.2, None);
    let a = analyze(&s.rows, Some((&track, &det)), &AnalyzeOptions::default()).unwrap();
    assert_eq!(a.drag.source, DragSource::Ball, "{:?}", a.drag);
    let e = a.drag.estimate.unwrap();
    assert!(!e.determined && e.k_sd_per_m > 0.03, "{e:?}");
    let w = a.warnings.join("\n");
    assert!(w.contains("do not determine the air drag"), "{w}");
    assert!(w.contains("table-tennis"), "{w}");
    // No ball preset and no determined drag: none.
    let unknown = AnalyzeOptions {
        ball: None,
        ..AnalyzeOptions::default()
    };
    let b = analyze(&s.rows, Some((&track, &det)), &unknown).unwrap();
    assert_eq!(b.drag.k_per_m, 0.0, "{:?}", b.drag);
    assert!(b.drag.terminal_speed_mps().is_none());
}
