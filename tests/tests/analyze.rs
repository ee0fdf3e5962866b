//! `ricochet analyze` end to end on rendered recordings with exact truth (fixtures/analyze/,
//! made by scripts/make-analyze-fixtures): the floors, the outputs, and bad input.
#![cfg(feature = "video")]

use assert_cmd::Command;
use serde_json::Value;
use std::path::{Path, PathBuf};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/analyze")
        .join(name)
}

/// The true impact times and the scene's r and α (from the renderer's truth files).
pub(crate) fn truth(stem: &str) -> (Vec<f64>, f64, f64) {
    let mut rdr = csv::Reader::from_path(fixture(&format!("{stem}.impacts.csv"))).unwrap();
    let mut times = Vec::new();
    let (mut r, mut alpha) = (0.0, 0.0);
    for rec in rdr.records() {
        let rec = rec.unwrap();
        times.push(rec[0].parse::<f64>().unwrap());
        r = rec[1].parse().unwrap();
        alpha = rec[2].parse().unwrap();
    }
    (times, r, alpha)
}

pub(crate) struct Run {
    pub dir: tempfile::TempDir,
    pub summary: Value,
    pub stderr: String,
}

/// `ricochet analyze ARGS --out OUT`, which must succeed: its summary (checked against the
/// schema) and stderr.
pub(crate) fn run_analyze_into(args: &[&std::ffi::OsStr], out: &Path) -> (Value, String) {
    let o = Command::cargo_bin("ricochet")
        .unwrap()
        .arg("analyze")
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "analyze {args:?} failed: {stderr}");
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    crate::schema::assert_valid_summary(&summary);
    (summary, stderr)
}

/// [`run_analyze_into`] a temporary folder.
pub(crate) fn run_analyze(args: &[&std::ffi::OsStr]) -> Run {
    let dir = tempfile::tempdir().unwrap();
    let (summary, stderr) = run_analyze_into(args, dir.path());
    Run {
        dir,
        summary,
        stderr,
    }
}

/// `ricochet analyze` on a fixture of fixtures/analyze/.
/// `ricochet analyze VIDEO EXTRA…` whose result must be doubtful: exit code 3, every output
/// written, its summary checked against the schema.
pub(crate) fn analyze_doubtful(video: &str, extra: &[&str]) -> Run {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::cargo_bin("ricochet")
        .unwrap()
        .arg("analyze")
        .arg(fixture(video))
        .args(extra)
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(3), "{stderr}");
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    crate::schema::assert_valid_summary(&summary);
    Run {
        dir,
        summary,
        stderr,
    }
}

pub(crate) fn analyze(video: &str, extra: &[&str]) -> Run {
    let path = fixture(video);
    let mut args = vec![path.as_os_str()];
    args.extend(extra.iter().map(std::ffi::OsStr::new));
    run_analyze(&args)
}

fn num(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} is not a number: {}", v[key]))
}

pub(crate) fn impact_times(s: &Value) -> Vec<f64> {
    s["impacts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| num(i, "time_s"))
        .collect()
}

/// Every accepted impact lies within `tol` of a true one, and no true impact up to the last
/// accepted one is missing.
pub(crate) fn assert_impacts_match(found: &[f64], truth: &[f64], tol: f64) {
    assert!(found.len() >= 2, "{found:?}");
    let last = found[found.len() - 1];
    for t in found {
        let d = truth
            .iter()
            .map(|x| (x - t).abs())
            .fold(f64::INFINITY, f64::min);
        assert!(d < tol, "impact at {t} is {d} s from every true impact");
    }
    for t in truth.iter().filter(|t| **t <= last + tol) {
        assert!(
            found.iter().any(|f| (f - t).abs() < tol),
            "true impact at {t} was missed: {found:?}"
        );
    }
}

/// Flights from the one before shorter than this many frame intervals end the analysis (issue
/// 14: flights of 3–9 frames are still used); under 10 the track cannot check the impact.
const MIN_FLIGHT_FRAMES: f64 = 3.0;
const CHECKABLE_FLIGHT_FRAMES: f64 = 10.0;

/// Issue 14's "every impact used", on a recording with sound: [`assert_impacts_match`], and
/// every true impact the camera resolves (its flight from the one before at least
/// [`MIN_FLIGHT_FRAMES`] frame intervals, the first impact included) is among the analysis's.
/// From the first flight the track cannot check on, the impacts are flagged unchecked.
pub(crate) fn assert_every_heard_impact_used(s: &Value, truth: &[f64], tol: f64) {
    let found = impact_times(s);
    assert_impacts_match(&found, truth, tol);
    let dt = num(s, "frame_interval_s");
    let resolved = truth
        .iter()
        .enumerate()
        .take_while(|&(k, t)| k == 0 || t - truth[k - 1] >= MIN_FLIGHT_FRAMES * dt)
        .count();
    assert!(
        found.len() == resolved,
        "{} of the {resolved} true impacts with flights of {MIN_FLIGHT_FRAMES} frames or more are used: {found:?} for {:?}",
        found.len(),
        &truth[..resolved]
    );
    let first_short = (1..truth.len())
        .find(|&k| truth[k] - truth[k - 1] < CHECKABLE_FLIGHT_FRAMES * dt)
        .map_or(f64::INFINITY, |k| truth[k] - tol);
    for i in s["impacts"].as_array().unwrap() {
        if num(i, "time_s") >= first_short {
            assert_eq!(i["checked"], false, "{i}");
        }
    }
}

// The floors (section 5): |r̂ − r| < 0.01, |α̂| < 0.5°, every impact within 1 ms.
const LEVEL_R_TOL: f64 = 0.01;
const ALPHA_TOL_DEG: f64 = 0.5;
const LEVEL_IMPACT_TOL_S: f64 = 1e-3;

#[test]
fn level_floor_240fps_with_aac_sound() {
    let (times, r, alpha) = truth("level_240fps_720p");
    assert_eq!(alpha, 0.0);
    let run = analyze("level_240fps_720p.mp4", &[]);
    let s = &run.summary;
    let r_hat = num(s, "restitution");
    assert!((r_hat - r).abs() < LEVEL_R_TOL, "r̂ {r_hat} vs {r}");
    assert!(
        num(s, "alpha_deg").abs() < ALPHA_TOL_DEG,
        "α̂ {}",
        s["alpha_deg"]
    );
    assert_every_heard_impact_used(s, &times, LEVEL_IMPACT_TOL_S);
    // Every sound here is a real bounce: none is rejected.
    assert_eq!(
        s["rejected_sounds"].as_array().unwrap().len(),
        0,
        "{}",
        s["rejected_sounds"]
    );
    // The sound gives every impact here; the acoustic r agrees with the scene.
    assert!(s["impacts"]
        .as_array()
        .unwrap()
        .iter()
        .all(|i| i["source"] == "audio"));
    assert!((num(s, "acoustic_restitution") - r).abs() < 0.01);
    // The render's r does not depend on the speed: the acoustic line r(v) is flat.
    let speed = &s["acoustic_speed_dependence"];
    assert!(num(speed, "bounces") >= 10.0, "{speed}");
    assert!(
        (num(speed, "r_at_mean_speed") - r).abs() < 0.002
            && num(speed, "slope_per_mps").abs() < 0.002,
        "{speed}"
    );
    assert!(
        run.stderr.contains("acoustic r per bounce"),
        "{}",
        run.stderr
    );
    // Each bounce's acoustic r and impact speed are in flights.csv.
    let flights = std::fs::read_to_string(run.dir.path().join("flights.csv")).unwrap();
    let per_bounce: Vec<f64> = flights
        .lines()
        .skip(2)
        .filter_map(|l| l.split(',').nth(2)?.parse().ok())
        .collect();
    assert!(per_bounce.len() >= 10, "{flights}");
    assert!(
        per_bounce[..10].iter().all(|x| (x - r).abs() < 0.002),
        "{flights}"
    );
    // The scale: the renderer's px/m within the diameter's bias (issue 3: < 3 %).
    let cam: Value = serde_json::from_str(
        &std::fs::read_to_string(fixture("level_240fps_720p.camera.json")).unwrap(),
    )
    .unwrap();
    let scale_err = num(s, "scale_px_per_m") / num(&cam, "px_per_m") - 1.0;
    assert!(scale_err.abs() < 0.03, "scale off by {scale_err}");
    // The human summary says where things are.
    assert!(run.stderr.contains("restitution r̂ ="), "{}", run.stderr);
    assert!(run.stderr.contains("summary.json"));
}

#[test]
fn level_floor_at_a_variable_frame_rate() {
    // The 240 fps clip's frames 0, 7, 16, 25 of every 32 at their own times (30 fps on average,
    // intervals of 29 and 38 ms): the observer runs on the container's frame times.
    let (times, r, _) = truth("level_240fps_720p");
    let run = analyze("level_240fps_720p_vfr30.mp4", &[]);
    let s = &run.summary;
    let r_hat = num(s, "restitution");
    assert!((r_hat - r).abs() < LEVEL_R_TOL, "r̂ {r_hat} vs {r}");
    assert!(
        num(s, "alpha_deg").abs() < ALPHA_TOL_DEG,
        "α̂ {}",
        s["alpha_deg"]
    );
    assert_every_heard_impact_used(s, &times, LEVEL_IMPACT_TOL_S);
    // The effective rate is the frames over their span, from the container's uneven times.
    let frames = num(&s["input"]["track"], "frames") as usize;
    let k = frames - 1;
    let last_t = (32 * (k / 4) + [0, 7, 16, 25][k % 4]) as f64 / 240.0;
    let fps = num(&s["input"]["track"], "effective_fps");
    assert!(
        (fps - k as f64 / last_t).abs() < 1e-6,
        "{fps} over {frames} frames"
    );
}

#[test]
fn inclined_plate_60fps_1080p() {
    let (times, r, alpha) = truth("plate8_60fps_1080p");
    let run = analyze("plate8_60fps_1080p.mp4", &[]);
    let s = &run.summary;
    let r_hat = num(s, "restitution");
    assert!((r_hat - r).abs() < 0.01, "r̂ {r_hat} vs {r}");
    let a = num(s, "alpha_deg");
    assert!(
        (a - alpha.to_degrees()).abs() < ALPHA_TOL_DEG,
        "α̂ {a} vs {}",
        alpha.to_degrees()
    );
    // At 60 fps the sound still places every impact: 1 ms holds here too.
    assert_every_heard_impact_used(s, &times, 1e-3);
    // The acoustic r assumes a level floor: the summary says it does not apply.
    let w = s["warnings"].to_string();
    assert!(w.contains("acoustic r assumes"), "{w}");
}

#[test]
fn the_sounds_travel_to_a_phone_is_measured_and_removed() {
    // The microphone 1.5 m from the impacts: every click is heard 1.5 / 343 s = 4.37 ms late.
    // The track's impacts measure that lag and the default analysis removes it; with
    // --sync none the impacts keep it, r̂ moves by about a hundredth a millisecond, and the lag
    // is said.
    let (times, r, _) = truth("mic_1m5_60fps_720p");
    let travel_s = 1.5 / 343.0;
    let run = analyze("mic_1m5_60fps_720p.mp4", &[]);
    let s = &run.summary;
    let offset = &s["audio_video_offset"];
    let (estimate, applied) = (num(offset, "estimate_s"), num(offset, "applied_s"));
    assert!((estimate - travel_s).abs() < 0.3e-3, "offset {estimate} s");
    assert_eq!(applied, estimate);
    let r_hat = num(s, "restitution");
    assert!((r_hat - r).abs() < 0.005, "r̂ {r_hat} vs {r}");
    assert_every_heard_impact_used(s, &times, 1e-3);
    let kept = analyze("mic_1m5_60fps_720p.mp4", &["--sync", "none"]);
    let w = kept.summary["warnings"].to_string();
    assert!(w.contains("the sounds come 4.4 ms after"), "{w}");
    let r_kept = num(&kept.summary, "restitution");
    assert!(r - r_kept > 0.02, "r̂ {r_kept} with the lag kept");
}

#[test]
fn one_bounce_heard_from_afar_has_the_sounds_travel_removed() {
    // The usual clip: a drop and one bounce of a table-tennis ball, the phone at the impact, 1.5 m
    // and 3 m away (the click heard 4.37 and 8.75 ms late). The one pair of sound and track
    // measures the delay beyond its noise, and the default analysis removes it: r̂ is the same
    // wherever the phone was (before, it moved by 0.013 at 1.5 m).
    let dir = tempfile::tempdir().unwrap();
    let at = |mic_m: f64| {
        let video = dir.path().join(format!("mic{mic_m}.mp4"));
        Command::cargo_bin("ricochet")
            .unwrap()
            .args([
                "render",
                "--alpha-deg",
                "0",
                "--restitution",
                "0.85",
                "--height",
                "0.6",
            ])
            .args([
                "--vx",
                "0.3",
                "--fps",
                "60",
                "--size",
                "640x480",
                "--duration",
                "0.75",
            ])
            .args(["--noise", "2", "--drag", "8.8", "--seed", "25", "--audio"])
            .args(["--mic-distance", &mic_m.to_string(), "--out"])
            .arg(&video)
            .assert()
            .success();
        let wav = video.with_extension("wav");
        run_analyze(&[video.as_os_str(), "--audio".as_ref(), wav.as_os_str()]).summary
    };
    let near = at(0.0);
    assert_eq!(near["impacts"].as_array().unwrap().len(), 1);
    assert_eq!(num(&near["audio_video_offset"], "applied_s"), 0.0);
    for mic_m in [1.5, 3.0] {
        let s = at(mic_m);
        let offset = &s["audio_video_offset"];
        let travel_s = mic_m / 343.0;
        assert_eq!(offset["pairs"], 1);
        let estimate = num(offset, "estimate_s");
        assert!((estimate - travel_s).abs() < 0.5e-3, "{mic_m} m: {offset}");
        assert_eq!(num(offset, "applied_s"), estimate);
        let (r, r_near) = (num(&s, "restitution"), num(&near, "restitution"));
        assert!((r - r_near).abs() < 0.002, "{mic_m} m: r̂ {r} vs {r_near}");
        assert_eq!(s["verdict"]["status"], "ok", "{}", s["verdict"]);
    }
}

#[test]
fn blurred_30fps_with_a_hand_clap() {
    let (times, r, _) = truth("blur_clap_30fps_720p");
    let cam: Value = serde_json::from_str(
        &std::fs::read_to_string(fixture("blur_clap_30fps_720p.camera.json")).unwrap(),
    )
    .unwrap();
    let clap = num(&cam, "clap_at_s");
    let run = analyze("blur_clap_30fps_720p.mp4", &[]);
    let s = &run.summary;
    let r_hat = num(s, "restitution");
    assert!((r_hat - r).abs() < 0.02, "r̂ {r_hat} vs {r}");
    // The clap is heard, rejected with a reason, and is no impact.
    let rejected = s["rejected_sounds"].as_array().unwrap();
    let hit = rejected
        .iter()
        .find(|x| (num(x, "time_s") - clap).abs() < 0.01);
    let hit = hit
        .unwrap_or_else(|| panic!("the clap at {clap} s is not among the rejected: {rejected:?}"));
    assert!(
        hit["reason"]
            .as_str()
            .unwrap()
            .contains("no change of velocity"),
        "{hit}"
    );
    let found = impact_times(s);
    assert!(found.iter().all(|t| (t - clap).abs() > 0.05), "{found:?}");
    assert!(s["warnings"].to_string().contains("not an impact"));
    assert_every_heard_impact_used(s, &times, 1e-3);
    // The audio figure shows the accepted and the rejected sounds.
    let svg = std::fs::read_to_string(run.dir.path().join("audio.svg")).unwrap();
    assert!(svg.contains("impact (confirmed by the track)") && svg.contains("sound rejected"));
}

#[test]
fn silent_video_takes_its_impacts_from_the_track() {
    let (times, r, _) = truth("silent_120fps_720p");
    let run = analyze("silent_120fps_720p.mp4", &[]);
    let s = &run.summary;
    let r_hat = num(s, "restitution");
    assert!((r_hat - r).abs() < 0.03, "r̂ {r_hat} vs {r}");
    assert!(s["impacts"]
        .as_array()
        .unwrap()
        .iter()
        .all(|i| i["source"] == "video"));
    assert!(
        s["warnings"]
            .to_string()
            .contains("impact times come from the track"),
        "{}",
        s["warnings"]
    );
    // Sub-frame times from the arcs' meeting: within a quarter frame (2 ms at 120 fps).
    assert_impacts_match(&impact_times(s), &times, 2e-3);
    assert!(s["input"]["audio"].is_null());
}

#[test]
fn outputs_have_units_and_labelled_figures() {
    let run = analyze("level_240fps_720p.mp4", &["--json", "--quiet"]);
    let d = run.dir.path();
    for f in [
        "summary.json",
        "timeseries.csv",
        "track.csv",
        "impacts.csv",
        "estimates.png",
        "estimates.svg",
        "trajectory.png",
        "trajectory.svg",
        "audio.png",
        "audio.svg",
        "track.png",
    ] {
        assert!(d.join(f).exists(), "{f} missing");
    }
    // --quiet: nothing on stderr.
    assert!(run.stderr.is_empty(), "{}", run.stderr);
    let s = &run.summary;
    for key in [
        "restitution",
        "restitution_per_impact",
        "alpha_rad",
        "alpha_deg",
        "impacts",
        "scale_px_per_m",
        "acoustic_restitution",
        "input",
        "settings",
        "warnings",
    ] {
        assert!(s.get(key).is_some(), "summary.json has no {key}");
    }
    let first = &s["impacts"][0];
    for key in [
        "time_s",
        "source",
        "r_hat",
        "alpha_hat_rad",
        "v_minus_mps",
        "v_plus_mps",
    ] {
        assert!(first.get(key).is_some(), "an impact has no {key}: {first}");
    }
    assert_eq!(s["input"]["video"]["width"], 1280);
    assert!(s["input"]["audio"]["sample_rate_hz"].as_u64().is_some());
    let header = std::fs::read_to_string(d.join("timeseries.csv")).unwrap();
    let header = header.lines().next().unwrap();
    assert_eq!(
        header,
        "t_s,t_exposed_s,frame,q1_meas_m,q2_meas_m,q1_hat_m,q2_hat_m,v1_hat_mps,v2_hat_mps,alpha_hat_rad,r_hat"
    );
    let track = std::fs::read_to_string(d.join("track.csv")).unwrap();
    assert_eq!(
        track.lines().next().unwrap(),
        "t_s,frame,x_px,y_px,diameter_px,score,streak_px,t_exposed_s,held,edge_cut"
    );
    assert_eq!(s["timing"]["readout_axis"], "+y");
    let est = std::fs::read_to_string(d.join("estimates.svg")).unwrap();
    for label in [
        "t [s]",
        "q [m]",
        "v [m/s]",
        "α [deg]",
        "r [-]",
        "q1 measured",
        "q2 estimate",
        "v1 estimate",
        "r̂ of each impact",
    ] {
        assert!(est.contains(label), "estimates.svg lacks {label}");
    }
    let traj = std::fs::read_to_string(d.join("trajectory.svg")).unwrap();
    for label in ["q₁ [m]", "q₂ [m]", "impacts", "q measured", "surface at α̂"] {
        assert!(traj.contains(label), "trajectory.svg lacks {label}");
    }
}

#[test]
fn json_on_stdout_is_the_summary() {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::cargo_bin("ricochet")
        .unwrap()
        .args(["analyze", "--json", "--quiet", "--out"])
        .arg(dir.path())
        .arg(fixture("silent_120fps_720p.mp4"))
        .output()
        .unwrap();
    assert!(out.status.success());
    let printed: Value = serde_json::from_slice(&out.stdout).unwrap();
    let saved: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(printed, saved);
}

#[test]
fn known_alpha_uses_observer_16_and_the_euler_scheme_is_selectable() {
    let (_, r, _) = truth("plate8_60fps_1080p");
    let run = analyze("plate8_60fps_1080p.mp4", &["--known-alpha", "8"]);
    let s = &run.summary;
    assert!(
        (num(s, "restitution") - r).abs() < 0.01,
        "{}",
        s["restitution"]
    );
    assert!((num(s, "alpha_deg") - 8.0).abs() < 1e-9);
    assert!(s["settings"]["observer"].as_str().unwrap().contains("(16)"));
    // The paper's Euler scheme runs (its bias at low rates is ERRATA E11: r̂ 0.754 for 0.8
    // here), and the sound's r, beyond r̂'s interval, makes the result doubtful.
    let e = analyze_doubtful("level_240fps_720p.mp4", &["--scheme", "euler"]);
    assert_eq!(e.summary["settings"]["scheme"], "euler");
    assert!(e.summary["restitution"].as_f64().is_some());
    let reasons = e.summary["verdict"]["reasons"].to_string();
    assert!(reasons.contains("outside r̂'s interval"), "{reasons}");
}

fn fails(args: &[&std::ffi::OsStr]) -> (String, i32) {
    let out = Command::cargo_bin("ricochet")
        .unwrap()
        .args(args)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!err.contains("panicked"), "{err}");
    (err, out.status.code().unwrap_or(-1))
}

/// Issue 12's floors for a single bounce (r̂ within 0.02, α̂ within 1°, verdict ok) on a summary
/// with one impact.
fn assert_single_bounce(s: &Value, r: f64) {
    assert_eq!(s["impacts"].as_array().unwrap().len(), 1);
    let r_hat = num(s, "restitution");
    assert!((r_hat - r).abs() <= 0.02, "r̂ {r_hat} vs {r}");
    assert!(num(s, "alpha_deg").abs() <= 1.0, "α̂ {}", s["alpha_deg"]);
    assert_eq!(s["verdict"]["status"], "ok", "{}", s["verdict"]);
}

#[test]
fn one_bounce_gives_r_and_alpha_with_a_note_and_intervals() {
    // A drop, one rebound, the clip ends: the flights either side of the impact determine r and
    // α (issue 12's floors for a single bounce: 0.02 and 1°). The render has no air drag, so the
    // drag-free model is the one to use.
    let (_, r, _) = truth("one_bounce_60fps");
    let run = analyze("one_bounce_60fps.mp4", &["--drag", "none"]);
    let s = &run.summary;
    assert_single_bounce(s, r);
    let notes = s["verdict"]["notes"].to_string();
    assert!(notes.contains("one impact"), "{notes}");
    assert!(run.stderr.contains("note: one impact"), "{}", run.stderr);
    // The interval is the arcs' own, with the impact time's uncertainty, and holds the truth.
    let ci: Vec<f64> = s["restitution_ci95"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert!(ci[0] < r && r < ci[1], "{ci:?} vs {r}");
    assert!(ci[1] - ci[0] < 0.05, "{ci:?}");
    assert!(s["alpha_ci95_deg"].is_array());
}

#[test]
fn one_bounce_of_a_table_tennis_ball_with_its_drag() {
    // The single bounce as a real table-tennis ball gives it (v_t 8.8 m/s): the default analysis,
    // drag and all, within issue 12's single-bounce floors and ok.
    let (_, r, _) = truth("one_bounce_drag_60fps");
    let run = analyze("one_bounce_drag_60fps.mp4", &[]);
    let s = &run.summary;
    assert_single_bounce(s, r);
    assert!(s["drag"]["terminal_speed_mps"].is_number(), "{}", s["drag"]);
}

#[test]
fn a_wrong_ball_diameter_is_doubtful_with_its_reasons_and_exit_code_3() {
    // A tennis ball analysed as the default table-tennis ball: the scale is 0.04/0.067 of the
    // truth, the flights fall at 0.6 g, and the rebounds' speeds cannot explain the gaps between
    // the impacts. Every output is written, and the exit code says the result is doubtful.
    let doubtful = analyze_doubtful("drag_tennis_120fps_720p.mp4", &[]);
    let (s, stderr, dir) = (&doubtful.summary, &doubtful.stderr, &doubtful.dir);
    assert!(
        stderr.contains("verdict: the result is doubtful"),
        "{stderr}"
    );
    assert_eq!(s["verdict"]["status"], "doubtful");
    let reasons = s["verdict"]["reasons"].to_string();
    assert!(reasons.contains("0.60 g"), "{reasons}");
    assert!(reasons.contains("too soon"), "{reasons}");
    assert!(dir.path().join("estimates.png").exists());
    // With the right ball the same clip is ok.
    let run = analyze("drag_tennis_120fps_720p.mp4", &["--ball", "tennis"]);
    assert_eq!(
        run.summary["verdict"]["status"], "ok",
        "{}",
        run.summary["verdict"]
    );
}

#[test]
fn unreadable_inputs_and_outputs_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let text = dir.path().join("notes.mp4");
    std::fs::write(&text, "not a video").unwrap();
    let out = dir.path().join("out");
    let (err, _) = fails(&[
        "analyze".as_ref(),
        text.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert!(err.contains("notes.mp4"), "{err}");
    // Nothing is left behind, not even the output folder made for it.
    assert!(!out.exists());
    // A video in which no ball moves.
    let still = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/audio/video_only.mp4");
    let (err, code) = fails(&[
        "analyze".as_ref(),
        still.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert!(err.contains("no moving ball"), "{err}");
    assert_eq!(code, 2);
    // An output directory that cannot be created (its parent is a file).
    let blocked = text.join("sub");
    let video = fixture("silent_120fps_720p.mp4");
    let (err, _) = fails(&[
        "analyze".as_ref(),
        video.as_os_str(),
        "--out".as_ref(),
        blocked.as_os_str(),
    ]);
    assert!(err.contains("output directory"), "{err}");
    // Bad settings.
    let (err, code) = fails(&[
        "analyze".as_ref(),
        video.as_os_str(),
        "--ball-diameter".as_ref(),
        "0".as_ref(),
    ]);
    assert!(err.contains("ball-diameter"), "{err}");
    assert_eq!(code, 2);
    let (err, _) = fails(&[
        "analyze".as_ref(),
        video.as_os_str(),
        "--sync".as_ref(),
        "soon".as_ref(),
    ]);
    assert!(err.contains("sync"), "{err}");
    let missing = dir.path().join("missing.wav");
    let (err, _) = fails(&[
        "analyze".as_ref(),
        video.as_os_str(),
        "--audio".as_ref(),
        missing.as_os_str(),
    ]);
    assert!(err.contains("missing.wav"), "{err}");
}

#[test]
fn a_separate_sound_file_is_used() {
    // The level recording's sound, given as its own file, on the same timeline.
    let run = analyze(
        "silent_120fps_720p.mp4",
        &[
            "--audio",
            fixture("level_240fps_720p.mp4").to_str().unwrap(),
            "--impacts",
            "video",
        ],
    );
    // --impacts video ignores the sound's times but still reads it (acoustic r, figure).
    assert!(run.summary["impacts"]
        .as_array()
        .unwrap()
        .iter()
        .all(|i| i["source"] == "video"));
    assert!(run.summary["input"]["audio"]["sample_rate_hz"]
        .as_u64()
        .is_some());
}

#[test]
fn real_thrown_balls_show_no_impact() {
    // The two real clips of fixtures/real/ (thrown balls, no bounce): the track's own search
    // for velocity jumps must find none, so the analysis stops with its message and the track.
    for name in [
        "tracker_balltoss_noBounce.mp4",
        "tennisball_toss_noBounce_divita.mp4",
    ] {
        analyze_without_impact(name);
    }
}

/// `ricochet analyze` on the real clip `name` of fixtures/real/, which has no bounce: exit code
/// 2 with the message, and the track written. Its stderr, and the folder it wrote.
fn analyze_without_impact(name: &str) -> (String, tempfile::TempDir) {
    let video = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/real")
        .join(name);
    let dir = tempfile::tempdir().unwrap();
    let (err, code) = fails(&[
        "analyze".as_ref(),
        video.as_os_str(),
        "--out".as_ref(),
        dir.path().as_os_str(),
    ]);
    assert_eq!(code, 2, "{name}: {err}");
    assert!(err.contains("0 impact(s) found"), "{name}: {err}");
    assert!(dir.path().join("track.csv").exists());
    (err, dir)
}

#[test]
fn the_tennis_balls_track_timed_by_the_analysis_is_a_parabola_within_two_pixels() {
    // Issue 3's floor on Di Vita's clip, and issue 13's last frame. At its frame times the last
    // frame lies 17.6 px along the ball's path past its neighbours' arc and 3.1 px across it
    // (the parabola through every frame leaves 3.26 px RMS, the last frame +4.7, +10.0 px off
    // it); the camera is steady (the picture's edges within 0.3 px) and its centroid without
    // thresholds is where the tracker puts it. Its place is the ball's at a later time: the
    // analysis times it there, and the parabola through the track so timed leaves under 2 px.
    let (err, dir) = analyze_without_impact("tennisball_toss_noBounce_divita.mp4");
    assert!(err.contains("frame 26 shows the ball"), "{err}");
    let timed = |column: &str| -> Vec<ricochet::track::clean::TrackRow> {
        let mut rdr = csv::Reader::from_path(dir.path().join("track.csv")).unwrap();
        let headers = rdr.headers().unwrap().clone();
        let at = |name: &str| headers.iter().position(|h| h == name).unwrap();
        let (t, x, y, held) = (at(column), at("x_px"), at("y_px"), at("held"));
        rdr.records()
            .map(|r| r.unwrap())
            .filter(|r| &r[held] == "0" && !r[x].is_empty())
            .map(|r| ricochet::track::clean::TrackRow {
                t_s: r[t].parse().unwrap(),
                frame: r[1].parse().unwrap(),
                detection: Some(ricochet::track::Detection {
                    x_px: r[x].parse().unwrap(),
                    y_px: r[y].parse().unwrap(),
                    diameter_px: 0.0,
                    score: 1.0,
                    streak_px: 0.0,
                    edge_cut: false,
                }),
                duplicate: false,
                held: false,
            })
            .collect()
    };
    let rms = |rows: &[ricochet::track::clean::TrackRow]| {
        ricochet::track::clean::parabola_rms_px(rows).unwrap()
    };
    let (at_frames, at_exposure) = (timed("t_s"), timed("t_exposed_s"));
    assert_eq!(at_frames.len(), 24);
    assert!(rms(&at_frames) > 3.0, "{}", rms(&at_frames));
    assert!(
        rms(&at_exposure) < 2.0,
        "parabola RMS {} px",
        rms(&at_exposure)
    );
    // Only the last frame is timed at its own time.
    let moved: Vec<usize> = at_frames
        .iter()
        .zip(&at_exposure)
        .filter(|(a, b)| (a.t_s - b.t_s).abs() > 1e-6)
        .map(|(a, _)| a.frame)
        .collect();
    assert_eq!(moved, vec![26]);
}

fn import(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/import")
        .join(name)
}

/// `ricochet analyze --track FILE --audio VIDEO` and its summary.
fn analyze_track(track: &Path, sound: &str, extra: &[&str]) -> (Value, String, tempfile::TempDir) {
    let audio = fixture(sound);
    let mut args = vec![
        "--track".as_ref(),
        track.as_os_str(),
        "--audio".as_ref(),
        audio.as_os_str(),
    ];
    args.extend(extra.iter().map(std::ffi::OsStr::new));
    let run = run_analyze(&args);
    (run.summary, run.stderr, run.dir)
}

#[test]
fn positions_measured_elsewhere_give_the_video_pipelines_estimates() {
    // The 240 fps level floor as the video pipeline reads it, then its track from files: ricochet's
    // own track.csv (within 0.002) and the same track as Tracker exports a calibrated point-mass
    // track in metres (within 0.01), both with the video's sound (issue 15).
    let video = analyze("level_240fps_720p.mp4", &[]);
    let r_video = num(&video.summary, "restitution");
    let (own, _, _) = analyze_track(
        &import("level_240fps_720p.track.csv"),
        "level_240fps_720p.mp4",
        &[],
    );
    assert_eq!(own["input"]["track_file"]["read_as"]["format"], "ricochet");
    let r_own = num(&own, "restitution");
    assert!((r_own - r_video).abs() <= 0.002, "{r_own} vs {r_video}");
    let (tracker, stderr, dir) = analyze_track(
        &import("level_240fps_720p.tracker.txt"),
        "level_240fps_720p.mp4",
        &[],
    );
    let read_as = &tracker["input"]["track_file"]["read_as"];
    assert_eq!(read_as["format"], "tracker", "{read_as}");
    assert_eq!(read_as["track"], "mass A");
    assert_eq!(read_as["units"], "metres");
    let r_tracker = num(&tracker, "restitution");
    assert!(
        (r_tracker - r_video).abs() <= 0.01,
        "{r_tracker} vs {r_video}"
    );
    assert!(
        (num(&tracker, "alpha_deg") - num(&video.summary, "alpha_deg")).abs() < 0.1,
        "{} vs {}",
        tracker["alpha_deg"],
        video.summary["alpha_deg"]
    );
    // Every impact from the sound, checked against the imported positions.
    let impacts = tracker["impacts"].as_array().unwrap();
    assert!(impacts.len() >= 8 && impacts.iter().all(|i| i["source"] == "audio"));
    assert!(stderr.contains("read as a Tracker export"), "{stderr}");
    // The outputs of a video analysis, but for the frame the video would have given.
    assert!(dir.path().join("estimates.svg").exists() && dir.path().join("track.csv").exists());
    assert!(!dir.path().join("track.png").exists());
}

#[test]
fn a_track_file_that_is_neither_format_or_a_missing_scale_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let junk = dir.path().join("notes.txt");
    std::fs::write(&junk, "some notes\nnot a track\n").unwrap();
    let (err, code) = fails(&["analyze".as_ref(), "--track".as_ref(), junk.as_os_str()]);
    assert_eq!(code, 2);
    assert!(
        err.contains("Tracker") && err.contains("t, x and y"),
        "{err}"
    );
    let tracker = import("level_240fps_720p.tracker.txt");
    let (err, code) = fails(&[
        "analyze".as_ref(),
        "--track".as_ref(),
        tracker.as_os_str(),
        "--track-units".as_ref(),
        "px".as_ref(),
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("--px-per-m"), "{err}");
    // Neither a video nor a track.
    let out = Command::cargo_bin("ricochet")
        .unwrap()
        .arg("analyze")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}
