//! Phone footage (issue 12), one condition per render with exact truth (fixtures/phone/, made by
//! scripts/make-phone-fixtures): a ball held under a swaying hand for 1.5 s then let go, an arm
//! reaching in after the bounces, the floor at the frame's bottom edge, a white 91 px ball blurred
//! over the whole frame on a light wall, every frame doubled, auto exposure and white balance
//! drifting, HEVC, and outdoor sound. The floors on each: the ball tracked on at least
//! 95 % of the frames where it is free and visible, r̂ within 0.01 and α̂ within 0.5°, every
//! impact the camera resolves used and no other, and the verdict `ok`.
#![cfg(feature = "video")]

use ricochet::track::pose::CameraPose;
use serde_json::Value;
use std::path::{Path, PathBuf};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/phone")
        .join(name)
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// One frame of the renderer's truth.
struct Truth {
    frame: usize,
    t_s: f64,
    x: f64,
    y: f64,
    d: f64,
    /// When the ball's line was exposed (s): the middle of the frame's own exposure.
    t_exposed: f64,
    held: bool,
    visible: f64,
    /// How far the hand-held camera moved the picture (px; 0 in renders from before it could),
    /// and turned it about the frame's centre (°; 0 in renders from before it could).
    camera: (f64, f64),
    roll_deg: f64,
}

fn truth(stem: &str) -> (Vec<Truth>, Vec<f64>, Value) {
    let mut rdr = csv::Reader::from_path(fixture(&format!("{stem}.truth.csv"))).unwrap();
    let frames = rdr
        .records()
        .map(|r| {
            let r = r.unwrap();
            let f = |i: usize| r[i].parse::<f64>().unwrap();
            Truth {
                t_s: f(0),
                frame: r[1].parse().unwrap(),
                x: f(2),
                y: f(3),
                d: f(4),
                t_exposed: f(5),
                held: &r[6] == "1",
                visible: f(7),
                camera: match (r.get(8), r.get(9)) {
                    (Some(x), Some(y)) => (x.parse().unwrap(), y.parse().unwrap()),
                    _ => (0.0, 0.0),
                },
                roll_deg: r.get(10).map_or(0.0, |v| v.parse().unwrap()),
            }
        })
        .collect();
    let mut rdr = csv::Reader::from_path(fixture(&format!("{stem}.impacts.csv"))).unwrap();
    let impacts = rdr
        .records()
        .map(|r| r.unwrap()[0].parse::<f64>().unwrap())
        .collect();
    let camera = serde_json::from_str(
        &std::fs::read_to_string(fixture(&format!("{stem}.camera.json"))).unwrap(),
    )
    .unwrap();
    (frames, impacts, camera)
}

/// One row of track.csv: frame, position in the frame's own picture (px) if any, held, cut by
/// the frame's edge, and the camera's pose where track.csv gives one.
type TrackRow = (usize, Option<(f64, f64)>, bool, bool, Option<CameraPose>);

fn track(dir: &Path) -> Vec<TrackRow> {
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let video = &summary["input"]["video"];
    let still = CameraPose::still(
        num(&video["width"]) as usize,
        num(&video["height"]) as usize,
    );
    let mut rdr = csv::Reader::from_path(dir.join("track.csv")).unwrap();
    let headers = rdr.headers().unwrap().clone();
    let column = |name: &str| headers.iter().position(|h| h == name);
    let (held, cut) = (column("held").unwrap(), column("edge_cut").unwrap());
    let camera = column("camera_dx_px").zip(column("camera_dy_px"));
    let roll = column("camera_roll_deg");
    rdr.records()
        .map(|r| {
            let r = r.unwrap();
            let pair = |i: usize, j: usize| r[i].parse::<f64>().ok().zip(r[j].parse::<f64>().ok());
            let pose = camera
                .and_then(|(i, j)| pair(i, j))
                .map(|(dx, dy)| CameraPose {
                    dx,
                    dy,
                    roll: roll.map_or(0.0, |k| r[k].parse::<f64>().unwrap().to_radians()),
                    ..still
                });
            // x and y are taken back to the background's picture; the frame's own is where the
            // camera's pose shows them.
            let xy = pair(2, 3).map(|p| pose.unwrap_or(still).to_frame(p));
            (
                r[1].parse().unwrap(),
                xy,
                &r[held] == "1",
                &r[cut] == "1",
                pose,
            )
        })
        .collect()
}

/// The floors on the fixture `stem`; returns the run for the condition's own checks.
fn assert_floors(stem: &str) -> crate::analyze::Run {
    let (frames, impacts, camera) = truth(stem);
    let diameter = camera["ball_diameter_m"].to_string();
    let path = fixture(&format!("{stem}.mp4"));
    let run = crate::analyze::run_analyze(&[
        path.as_os_str(),
        "--ball-diameter".as_ref(),
        diameter.as_ref(),
    ]);
    let s = &run.summary;
    let fps = num(&camera["fps"]);
    // The ball is at rest to the camera from the first flight under three frames on.
    let rest = (1..impacts.len())
        .find(|&k| impacts[k] - impacts[k - 1] < 3.0 / fps)
        .map_or(f64::INFINITY, |k| impacts[k]);
    let doubled = camera["phone"]["doubled"] == true;
    let rows = track(run.dir.path());
    let (mut free, mut tracked, mut wrong) = (0, 0, Vec::new());
    for t in &frames {
        let own_picture = !(doubled && t.frame % 2 == 1);
        if t.held || t.visible < 0.5 || t.t_s >= rest || !own_picture {
            continue;
        }
        free += 1;
        match rows.iter().find(|r| r.0 == t.frame).and_then(|r| r.1) {
            Some((x, y)) if (x - t.x).hypot(y - t.y) < 0.25 * t.d => tracked += 1,
            Some(xy) => wrong.push((t.frame, xy)),
            None => {}
        }
    }
    assert!(
        tracked as f64 >= 0.95 * free as f64,
        "{stem}: tracked on {tracked} of {free} free frames"
    );
    assert!(
        wrong.is_empty(),
        "{stem}: detections off the ball: {wrong:?}"
    );
    let r = num(&camera["restitution"]);
    let alpha = num(&camera["surface_alpha_rad"]).to_degrees();
    let (r_hat, a_hat) = (num(&s["restitution"]), num(&s["alpha_deg"]));
    assert!((r_hat - r).abs() <= 0.01, "{stem}: r̂ {r_hat} vs {r}");
    assert!((a_hat - alpha).abs() <= 0.5, "{stem}: α̂ {a_hat} vs {alpha}");
    crate::analyze::assert_every_heard_impact_used(s, &impacts, 1e-3);
    assert_eq!(s["verdict"]["status"], "ok", "{stem}: {}", s["verdict"]);
    run
}

/// The floors on a render of a ball held under a swaying hand, and its hold: every frame the ball
/// is in the hand is reported held, with no position; the held run ends where the ball is first
/// seen falling, within six frames of the release (the ball is first clear of its hand there).
fn assert_held_then_let_go(stem: &str) {
    let run = assert_floors(stem);
    let (frames, _, _) = truth(stem);
    let rows = track(run.dir.path());
    for t in frames.iter().filter(|t| t.held) {
        let row = rows.iter().find(|r| r.0 == t.frame).unwrap();
        assert!(
            row.2 && row.1.is_none(),
            "{stem} frame {}: {row:?}",
            t.frame
        );
    }
    let first_seen = rows.iter().find(|r| r.1.is_some()).unwrap().0;
    assert!(rows.iter().all(|r| !r.2 || r.0 < first_seen));
    let release = frames.iter().filter(|t| t.held).count();
    assert!(
        first_seen - release <= 6,
        "{stem}: first seen {first_seen}, released {release}"
    );
    // The summary and the terminal say so.
    let track = &run.summary["input"]["track"];
    assert_eq!(num(&track["held_frames"]) as usize, first_seen, "{track}");
    assert!(
        run.stderr.contains("the ball was held until"),
        "{}",
        run.stderr
    );
}

#[test]
fn a_ball_held_under_a_swaying_hand_is_found_when_it_is_let_go() {
    // The hand sways the ball by a quarter diameter at about 1 Hz for 1.5 s: the tracker once
    // locked on to pieces of it, kept their colour and never saw the ball fall (r̂ 1.04,
    // doubtful).
    assert_held_then_let_go("hold_60fps_720p");
}

#[test]
fn a_ball_held_for_three_seconds_is_not_taken_for_the_bits_of_it_between_the_fingers() {
    // Held for 3 s, the 60 px ball (45 % of it in view between the fingers) is part of the
    // background, and the tracker, before it knew the ball's size, followed bits of it 2–15 px
    // wide from frame 27 to the release: 91 of them were reported as flight, the ball was first
    // seen a frame later than the floor allows (113 of 119 free frames), and the analysis read
    // r̂ 0.814 with the flights at 1.15 g, doubtful. A followed object whose size swings by more
    // than twice over six detections is no ball, and is dropped.
    assert_held_then_let_go("hold_3s_60fps_720p");
}

#[test]
fn a_ball_tossed_out_of_a_still_hand_is_held_from_the_first_frame_and_followed_past_its_ghost() {
    // Held for 1.5 s, then tossed up at 1.5 m/s: the ball rises out of the hand and falls back
    // past where it was held. Ball and hand were in the background (the median of the first
    // half-second), so nothing stood in front of it where the ball was until the hand began to
    // move: frames 0-11 were not reported held (81 of the 90), and the ball was lost in 3
    // frames crossing the ghost they left. The wall they hid is now re-learnt from a frame the
    // ball has flown clear of, and a second pass sees them held from frame 0.
    assert_held_then_let_go("toss_60fps_720p");
}

#[test]
fn an_arm_reaching_in_after_the_bounces_is_never_the_ball() {
    assert_floors("arm_60fps_720p");
}

#[test]
fn a_ball_cut_by_the_frames_edge_at_each_bounce() {
    // Up to a fifth of the ball below the frame: its centroid was 2–5 px inside; centred from
    // the area seen, within half a pixel, and flagged.
    let stem = "edge_60fps_720p";
    let run = assert_floors(stem);
    let (frames, _, _) = truth(stem);
    let rows = track(run.dir.path());
    let mut cut = 0;
    for t in frames.iter().filter(|t| t.visible < 0.95) {
        let row = rows.iter().find(|r| r.0 == t.frame).unwrap();
        let Some((x, y)) = row.1 else { continue };
        cut += 1;
        assert!(row.3, "frame {} is cut but not flagged", t.frame);
        assert!(
            (x - t.x).hypot(y - t.y) < 1.0,
            "frame {}: ({x}, {y}) for ({}, {})",
            t.frame,
            t.x,
            t.y
        );
    }
    assert!(cut >= 10, "{cut} cut frames tracked");
    // Only a ball cut is flagged.
    for r in rows.iter().filter(|r| r.3) {
        let t = frames.iter().find(|t| t.frame == r.0).unwrap();
        assert!(t.visible < 0.999, "frame {} flagged, whole", r.0);
    }
}

#[test]
fn a_white_ball_blurred_on_a_light_wall() {
    // 91 px, exposed over the whole frame interval at 30 fps: frames exposed across a bounce
    // show both arcs at once and are measurements of neither (once read as an air drag of
    // k = 0.24 /m from exact positions, and r̂ 1.20 with the drag and readout fitted to it).
    let run = assert_floors("white_light_wall_30fps_1080p");
    assert!(run.summary["timing"]["exposure_ms"].as_f64().unwrap() > 20.0);
}

#[test]
fn every_frame_doubled() {
    let stem = "doubled_60fps_720p";
    let run = assert_floors(stem);
    // The repeats are found: at most the 90 there are, and at least 90 % of those whose
    // picture moved since the last new one (a repeat of a still ball changes nothing).
    let (frames, _, _) = truth(stem);
    let moved = (3..frames.len())
        .step_by(2)
        .filter(|&k| {
            let (a, b) = (&frames[k - 1], &frames[k - 3]);
            (a.x - b.x).hypot(a.y - b.y) > 1.0
        })
        .count();
    let found = num(&run.summary["input"]["track"]["duplicates"]) as usize;
    assert!(
        found <= frames.len() / 2 && found as f64 >= 0.9 * moved as f64,
        "{found} repeats found, {moved} moving ones"
    );
}

#[test]
fn auto_exposure_and_white_balance_drift() {
    assert_floors("auto_exposure_60fps_720p");
}

#[test]
fn a_frame_exposed_for_its_own_time_is_timed_at_its_own_middle() {
    // Frame 70 exposed for 0.3 of the frame interval where the others are exposed for all of
    // it, the exposures ending together: its middle 5.8 ms after its frame time. Its short
    // streak and its place off its neighbours' arc say so together, and it alone is retimed.
    let run = assert_frame_timed_at_its_own("odd_exposure_60fps_720p", 70, 2e-3);
    let warnings = run.summary["warnings"].to_string();
    assert_eq!(warnings.matches("was exposed").count(), 1, "{warnings}");
    assert!(warnings.contains("frame 70 was exposed"), "{warnings}");
}

#[test]
fn a_last_frame_taken_late_is_timed_where_its_arc_puts_it() {
    // The clip's last frame taken 4 ms late with the others' exposure: its streak says nothing,
    // its place is the ball's 4 px further along its fall. It alone is retimed, from the arc.
    let run = assert_frame_timed_at_its_own("late_last_frame_60fps_720p", 108, 0.5e-3);
    let warnings = run.summary["warnings"].to_string();
    assert_eq!(warnings.matches("another time").count(), 1, "{warnings}");
    assert!(warnings.contains("frame 108 shows the ball"), "{warnings}");
    assert!(!warnings.contains("was exposed"), "{warnings}");
}

/// The floors on render `stem`, whose frame `odd` was exposed more than 3 ms from its frame's
/// time: `track.csv` times it within `within` s of the truth, and every other frame at its own.
fn assert_frame_timed_at_its_own(stem: &str, odd: usize, within: f64) -> crate::analyze::Run {
    let run = assert_floors(stem);
    let (frames, _, _) = truth(stem);
    let mut rdr = csv::Reader::from_path(run.dir.path().join("track.csv")).unwrap();
    let headers = rdr.headers().unwrap().clone();
    let exposed = headers.iter().position(|h| h == "t_exposed_s").unwrap();
    for row in rdr.records().map(|r| r.unwrap()) {
        let Ok(t) = row[exposed].parse::<f64>() else {
            continue;
        };
        let frame: usize = row[1].parse().unwrap();
        let truth = frames.iter().find(|t| t.frame == frame).unwrap().t_exposed;
        if frame == odd {
            let t_frame: f64 = row[0].parse().unwrap();
            assert!((truth - t_frame).abs() > 3e-3);
            assert!(
                (t - truth).abs() < within,
                "frame {odd} timed {t} s, exposed at {truth} s"
            );
        } else {
            assert!(
                (t - truth).abs() < 1e-6,
                "frame {frame} timed {t} s, exposed at {truth} s"
            );
        }
    }
    run
}

/// The floors on a render filmed by a phone held in a hand, and the camera's shift of every frame
/// within 0.2 px RMS of the truth's.
fn assert_camera_taken_out(stem: &str) -> crate::analyze::Run {
    let run = assert_floors(stem);
    let w = run.summary["warnings"].to_string();
    assert!(w.contains("the camera moved"), "{w}");
    let motion = &run.summary["input"]["track"]["camera_motion"];
    assert!(num(&motion["max_px"]) > 2.0, "{motion}");
    // Each frame's pose against the truth's: the measured ones are against the background's
    // picture, the truth's against the scene's, so the point of the background's picture that
    // each frame's true pose puts at a place of the frame must be the same in every frame (a
    // constant pose between the two pictures). Checked at the corners and the centre.
    let (frames, _, _) = truth(stem);
    let poses: Vec<(CameraPose, CameraPose)> = track(run.dir.path())
        .iter()
        .filter_map(|r| {
            let t = frames.iter().find(|t| t.frame == r.0)?;
            let measured = r.4?;
            let truth = CameraPose {
                dx: t.camera.0,
                dy: t.camera.1,
                roll: t.roll_deg.to_radians(),
                ..measured
            };
            Some((measured, truth))
        })
        .collect();
    assert!(poses.len() >= 170, "{} frames with a pose", poses.len());
    let (w, h) = (2.0 * poses[0].0.cx, 2.0 * poses[0].0.cy);
    for place in [(0.0, 0.0), (w, 0.0), (0.0, h), (w, h), (w / 2.0, h / 2.0)] {
        let seen: Vec<(f64, f64)> = poses
            .iter()
            .map(|(m, t)| m.to_background(t.to_frame(place)))
            .collect();
        let n = seen.len() as f64;
        let (mx, my) = (
            seen.iter().map(|e| e.0).sum::<f64>() / n,
            seen.iter().map(|e| e.1).sum::<f64>() / n,
        );
        let rms = (seen
            .iter()
            .map(|e| (e.0 - mx).powi(2) + (e.1 - my).powi(2))
            .sum::<f64>()
            / n)
            .sqrt();
        assert!(
            rms < 0.2,
            "at {place:?} the poses are {rms} px RMS off the truth's"
        );
    }
    run
}

#[test]
fn a_phone_held_in_a_hand_has_its_cameras_motion_taken_out() {
    // The picture sways by up to 3.8 px (a hand-held phone after its stabiliser) and the ball's
    // track with it: before, the flights carried the camera's motion, r̂ 0.8114 (0.011 high)
    // and α̂ 4.27°, `ok`. The shift of each frame is read off the room's texture and taken out.
    assert_camera_taken_out("handheld_60fps_720p");
}

#[test]
fn a_wider_sway_is_locked_on_to_from_the_first_frame() {
    // Up to 11 px between the sway's extremes: the first frame is 5 px from the background's
    // picture (the median of half a second's frames), beyond the 3 px a frame's fit follows, so
    // the first 12 frames went unmeasured and their detections were left out: 130 of 143 free
    // frames tracked (under the 95 % floor), r̂ 0.7972. The first frame is now searched for
    // over whole pixels first.
    assert_camera_taken_out("handheld_6px_60fps_720p");
}

#[test]
fn a_sway_that_blurs_the_median_of_the_first_frames_is_taken_out_against_a_picture_it_showed() {
    // A 10 px sway (25 px between its extremes): the median of half a second's frames, which
    // the background was, is a picture no frame shows (a corner swaying by 18 px comes out
    // rounded), no frame's shift could be measured against it, and every edge of the room was
    // foreground: 9 of 143 free frames tracked, r̂ 1.099, doubtful. The frames sampled are now
    // each moved back by their shift (measured against the middle one) before their median,
    // and each frame is compared with the background moved as far as the camera moved it.
    assert_camera_taken_out("handheld_10px_60fps_720p");
}

#[test]
fn a_camera_lost_at_the_far_end_of_a_wide_sway_is_found_again_there() {
    // A 14 px sway (28 px between its extremes): once the lock was lost at the far end of the
    // sway, the search about the background's own picture (12 px each way) could not reach it
    // again until the camera swung back, and the frames between were left out: 90 of 165 free
    // frames tracked. The search is now about the last shift measured.
    assert_camera_taken_out("handheld_14px_60fps_720p");
}

#[test]
fn a_camera_that_rolls_as_it_sways_is_taken_out_turn_and_all() {
    // The 6 px sway with a roll of up to 1° about the lens (a hand turns a phone as it sways):
    // the corners move by up to 13 px against the centre, which no shift explains. Fitted as a
    // shift alone, the camera's lock was lost in 99 of 180 frames and their detections left out
    // (67 of 165 free frames tracked), r̂ 1.130, doubtful; with a roll of 0.3° it held, but the
    // turn stayed in the track: r̂ 0.8297, α̂ 3.85°, `ok`. The pose now has a roll, and the
    // track is taken back to the picture at the clip's median roll.
    let run = assert_camera_taken_out("handheld_roll_60fps_720p");
    let motion = &run.summary["input"]["track"]["camera_motion"];
    let (frames, _, _) = truth("handheld_roll_60fps_720p");
    let most = frames.iter().map(|t| t.roll_deg.abs()).fold(0.0, f64::max);
    // Against the picture at the median roll, the largest roll is about the truth's largest
    // (against its level scene, whose median roll is near 0).
    assert!(
        (num(&motion["max_roll_deg"]) - most).abs() < 0.2,
        "{motion} for a largest roll of {most}°"
    );
    assert!(run.summary["warnings"]
        .to_string()
        .contains("turned by up to"));
}

#[test]
fn a_hand_held_clip_that_starts_in_flight_has_no_held_frames() {
    // The 6 px sway's clip cut at 0.5 s, the ball in flight from its first frame. Compared
    // with the background as it was, the room's edges in the swayed frames merged into boxes
    // as wide as the frame, the ball was not found for 11 frames, and those were reported as
    // held in a hand that is not there.
    let stem = "handheld_6px_60fps_720p";
    let dir = tempfile::tempdir().unwrap();
    let cut = dir.path().join("cut.mp4");
    let src = fixture(&format!("{stem}.mp4"));
    crate::media::ffmpeg(&[
        "-ss",
        "0.5",
        "-i",
        src.to_str().unwrap(),
        "-c:v",
        "libx264",
        "-crf",
        "16",
        "-c:a",
        "copy",
        cut.to_str().unwrap(),
    ]);
    let run = crate::analyze::run_analyze(&[cut.as_os_str()]);
    let rows = track(run.dir.path());
    assert!(
        rows.iter().all(|r| !r.2),
        "held rows in a clip without a hand"
    );
    assert!(!run.stderr.contains("was held"), "{}", run.stderr);
    // The cut's frame k is the render's frame k + 30.
    let (frames, impacts, _) = truth(stem);
    let rest = (1..impacts.len())
        .find(|&k| impacts[k] - impacts[k - 1] < 3.0 / 60.0)
        .map_or(f64::INFINITY, |k| impacts[k]);
    let (mut free, mut tracked) = (0, 0);
    for r in &rows {
        let Some(t) = frames.iter().find(|t| t.frame == r.0 + 30) else {
            continue;
        };
        if t.visible < 0.5 || t.t_s >= rest {
            continue;
        }
        free += 1;
        if r.1
            .is_some_and(|(x, y)| (x - t.x).hypot(y - t.y) < 0.25 * t.d)
        {
            tracked += 1;
        }
    }
    assert!(
        tracked as f64 >= 0.95 * free as f64,
        "tracked on {tracked} of {free} free frames"
    );
}

#[test]
fn a_phone_held_in_a_hand_and_turned_has_its_motion_read_in_the_turned_frame() {
    // The same clip tagged to be shown a quarter turn round: the picture's shifts are read off
    // the stored luma in the displayed frame's axes, so the answer is the unturned clip's.
    let dir = tempfile::tempdir().unwrap();
    let src = fixture("handheld_60fps_720p.mp4");
    let turned = dir.path().join("turned.mp4");
    crate::media::ffmpeg(&[
        "-i",
        src.to_str().unwrap(),
        "-map",
        "0",
        "-c",
        "copy",
        "-metadata:s:v:0",
        "rotate=90",
        turned.to_str().unwrap(),
    ]);
    let (s0, s1) = (
        crate::analyze::run_analyze(&[src.as_os_str()]).summary,
        crate::analyze::run_analyze(&[turned.as_os_str()]).summary,
    );
    assert_eq!(
        s1["input"]["video"]["width"], 720,
        "{}",
        s1["input"]["video"]
    );
    assert!(s1["input"]["track"]["camera_motion"].is_object());
    let (r0, r1) = (num(&s0["restitution"]), num(&s1["restitution"]));
    let (a0, a1) = (num(&s0["alpha_deg"]), num(&s1["alpha_deg"]));
    assert!(
        (r0 - r1).abs() < 0.002 && (a0 - a1).abs() < 0.1,
        "r̂ {r0} {r1}, α̂ {a0} {a1}"
    );
}

#[test]
fn a_hand_held_iphone_hdr_clip_has_its_camera_taken_out() {
    // 10-bit HEVC (an iPhone's HDR video): its frames had no 8-bit luma plane, so the camera's
    // motion was never measured (r̂ 0.7888, α̂ 5.15°, doubtful, where the 8-bit clip gives
    // 0.8001 and 4.02°). Narrowed to 8-bit planes as decoded, it is read like any other clip.
    let run = assert_camera_taken_out("handheld_hdr10_60fps_720p");
    assert_eq!(run.summary["verdict"]["status"], "ok");
    // Its frames against ffmpeg's own rendering of the 10-bit file.
    crate::video::assert_frames_match_ffmpeg(&fixture("handheld_hdr10_60fps_720p.mp4"), 30);
}

#[test]
fn hevc_as_a_phone_writes_it() {
    assert_floors("hevc_60fps_720p");
}

#[test]
fn outdoor_sound_with_traffic_footsteps_and_voices() {
    // No footstep, voice or car is taken for a bounce (assert_floors: no impact off the truth),
    // and the bounces' own rhythm gives the acoustic r as in a quiet room.
    let run = assert_floors("outdoor_60fps_720p");
    let acoustic = num(&run.summary["acoustic_restitution"]);
    assert!((acoustic - 0.8).abs() <= 0.001, "acoustic r {acoustic}");
}
