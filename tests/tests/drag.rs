//! Air drag (issue 16) end to end: renders of a table-tennis ball with quadratic drag
//! (v_t = 8.5 m/s, exact truth from the renderer, AAC sound), a tennis ball, and the drag-free
//! fixtures, which must read as they did before drag was modelled.
#![cfg(feature = "video")]

use assert_cmd::Command;
use serde_json::Value;
use std::path::{Path, PathBuf};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/analyze")
        .join(name)
}

/// The scene's r, α (deg) and terminal speed (m/s, None for no drag) from the renderer's files.
fn truth(stem: &str) -> (f64, f64, Option<f64>) {
    let cam: Value = serde_json::from_str(
        &std::fs::read_to_string(fixture(&format!("{stem}.camera.json"))).unwrap(),
    )
    .unwrap();
    (
        cam["restitution"].as_f64().unwrap(),
        cam["surface_alpha_rad"].as_f64().unwrap().to_degrees(),
        cam["terminal_speed_mps"].as_f64(),
    )
}

/// `ricochet analyze` on a fixture: its summary.json and stderr.
fn analyze(stem: &str, extra: &[&str]) -> (Value, String) {
    let run = crate::analyze::analyze(&format!("{stem}.mp4"), extra);
    (run.summary, run.stderr)
}

fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} is not a number: {}", v[key]))
}

// The floors on renders with drag.
const R_TOL: f64 = 0.005;
const ALPHA_TOL_DEG: f64 = 0.3;
const VT_TOL: f64 = 0.15;
const ACOUSTIC_TOL: f64 = 0.003;

/// r̂, α̂ and the estimated terminal speed of a table-tennis render, against the truth; the
/// drag-free model's r̂ beside it, which must be off by the size the issue measured.
fn assert_read_with_drag(stem: &str) -> Value {
    let (r, alpha_deg, vt) = truth(stem);
    let vt = vt.expect("a render with drag");
    let (s, stderr) = analyze(stem, &[]);
    let r_hat = num(&s, "restitution");
    assert!((r_hat - r).abs() <= R_TOL, "{stem}: r̂ {r_hat} vs {r}");
    let a = num(&s, "alpha_deg");
    assert!(
        (a - alpha_deg).abs() <= ALPHA_TOL_DEG,
        "{stem}: α̂ {a} vs {alpha_deg}"
    );
    let drag = &s["drag"];
    assert_eq!(drag["source"], "estimated", "{stem}: {drag}");
    let vt_hat = num(drag, "terminal_speed_mps");
    assert!(
        (vt_hat / vt - 1.0).abs() <= VT_TOL,
        "{stem}: v̂_t {vt_hat} vs {vt}"
    );
    // Its uncertainty is stated and covers the error at four standard deviations.
    let sd = num(drag, "sd");
    assert!(
        sd > 0.0 && (vt_hat - vt).abs() < 4.0 * sd + 0.02 * vt,
        "{stem}: ± {sd}"
    );
    // Without drag the same impacts read low by 0.02–0.07 (the issue's −0.021 and −0.060).
    let r_free = num(drag, "restitution_without_drag");
    assert!(
        r - r_free > 0.02 && r - r_free < 0.08,
        "{stem}: drag-free r̂ {r_free} vs {r}"
    );
    assert!(stderr.contains("air drag: terminal speed"), "{stderr}");
    let (times, _, _) = crate::analyze::truth(stem);
    crate::analyze::assert_every_heard_impact_used(&s, &times, 1e-3);
    s
}

#[test]
fn a_dropped_table_tennis_ball_at_240_and_60_fps() {
    for stem in ["drag_drop_240fps_720p", "drag_drop_60fps_720p"] {
        let s = assert_read_with_drag(stem);
        let (r, _, _) = truth(stem);
        // The interval ratio reads low; with the flights inverted through the drag it does not.
        let plain = num(&s, "acoustic_restitution");
        let corrected = num(&s, "acoustic_restitution_with_drag");
        assert!(r - plain > 0.02, "{stem}: plain acoustic r {plain}");
        assert!(
            (corrected - r).abs() <= ACOUSTIC_TOL,
            "{stem}: acoustic r with drag {corrected} vs {r}"
        );
    }
}

#[test]
fn a_table_tennis_ball_thrown_onto_a_6_degree_plate_at_60_fps_1080p() {
    assert_read_with_drag("drag_plate6_60fps_1080p");
}

#[test]
fn a_tennis_ball_gets_a_small_correction_and_says_so() {
    let stem = "drag_tennis_120fps_720p";
    let (r, _, vt) = truth(stem);
    let (s, stderr) = analyze(stem, &["--ball", "tennis"]);
    // --ball sets the diameter: the scale is the tennis ball's.
    assert_eq!(num(&s["settings"], "ball_diameter_m"), 0.067);
    let r_hat = num(&s, "restitution");
    assert!((r_hat - r).abs() <= R_TOL, "r̂ {r_hat} vs {r}");
    let drag = &s["drag"];
    let vt_hat = num(drag, "terminal_speed_mps");
    assert!((vt_hat / vt.unwrap() - 1.0).abs() <= VT_TOL, "v̂_t {vt_hat}");
    let correction = r_hat - num(drag, "restitution_without_drag");
    assert!(correction.abs() < 0.01, "correction {correction}");
    assert!(
        stderr.contains(": small)") || stderr.contains(": negligible)"),
        "{stderr}"
    );
}

#[test]
fn drag_free_renders_read_as_without_the_drag_model() {
    // The estimate finds no drag that matters on every drag-free fixture with sound: r̂ under
    // --drag auto equals the drag-free model's within 0.001.
    for stem in [
        "level_240fps_720p",
        "plate8_60fps_1080p",
        "blur_clap_30fps_720p",
        "silent_120fps_720p",
    ] {
        let (auto, _) = analyze(stem, &["--json", "--quiet"]);
        let (none, _) = analyze(stem, &["--drag", "none", "--json", "--quiet"]);
        let (ra, rn) = (num(&auto, "restitution"), num(&none, "restitution"));
        assert!(
            (ra - rn).abs() <= 1e-3,
            "{stem}: r̂ {ra} (auto) vs {rn} (none)"
        );
        assert_eq!(none["drag"]["source"], "none");
        assert!(none["drag"]["terminal_speed_mps"].is_null());
        let source = auto["drag"]["source"].as_str().unwrap();
        assert!(
            source == "estimated" || source == "none",
            "{stem}: {}",
            auto["drag"]
        );
    }
}

#[test]
fn a_given_terminal_speed_is_used_and_a_bad_one_is_refused() {
    let (s, _) = analyze("drag_drop_60fps_720p", &["--drag", "8.5"]);
    assert_eq!(s["drag"]["source"], "given");
    assert!((num(&s["drag"], "terminal_speed_mps") - 8.5).abs() < 1e-9);
    assert!((num(&s, "restitution") - 0.9).abs() <= R_TOL);
    let out = Command::cargo_bin("ricochet")
        .unwrap()
        .args(["analyze", "x.mp4", "--drag", "fast"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("terminal speed in m/s"), "{err}");
    let out = Command::cargo_bin("ricochet")
        .unwrap()
        .args(["analyze", "x.mp4", "--ball", "cricket"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("table-tennis"),
        "{err}"
    );
}
