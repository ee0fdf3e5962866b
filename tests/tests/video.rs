//! The OpenCV edge (feature `video`): decoding, frame times, duplicates, and tracking on real clips.
#![cfg(feature = "video")]

use ricochet::track::clean::parabola_rms_px;
use ricochet::track::tracker::TrackerConfig;
use ricochet::video::track::{track_video, Silent};
use ricochet::video::VideoReader;
use std::path::{Path, PathBuf};

fn fixture(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures")
        .join(rel)
}

fn shared(name: &str) -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data/real")
        .join(name);
    p.exists().then_some(p)
}

#[test]
fn frame_times_come_from_the_container_and_agree_with_opencv() {
    let mut r = VideoReader::open(&fixture("audio/clicks48000.mp4")).unwrap();
    assert_eq!((r.info().width, r.info().height), (64, 64));
    assert!(r.info().timestamps.contains("container"));
    let mut times = Vec::new();
    let mut duplicates = 0;
    while let Some(f) = r.next_frame().unwrap() {
        times.push(f.t_s);
        duplicates += f.duplicate as usize;
    }
    assert_eq!(times.len(), 78);
    for (k, t) in times.iter().enumerate() {
        assert!((t - k as f64 / 30.0).abs() < 1e-9, "frame {k} at {t}");
    }
    assert!(
        r.table_vs_opencv_s < 1e-3,
        "OpenCV's positions differ by {} s",
        r.table_vs_opencv_s
    );
    // A black video: every frame after the first repeats it.
    assert_eq!(duplicates, 77);
}

#[test]
fn not_a_video_and_a_truncated_video_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    let text = dir.path().join("notes.mp4");
    std::fs::write(&text, "not a video").unwrap();
    let e = VideoReader::open(&text)
        .err()
        .expect("an error")
        .to_string();
    assert!(e.contains("notes.mp4"), "{e}");
    let bytes = std::fs::read(fixture("audio/video_only.mp4")).unwrap();
    let cut = dir.path().join("cut.mp4");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    // Opens with fewer frames, or refuses: never a panic.
    if let Ok(mut r) = VideoReader::open(&cut) {
        while let Ok(Some(_)) = r.next_frame() {}
    }
    let e = track_video(
        &fixture("audio/video_only.mp4"),
        TrackerConfig::default(),
        &mut Silent,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("no moving ball found in 30 frames"), "{e}");
}

#[test]
fn the_ball_of_trackers_example_is_tracked_through_its_flight() {
    // Tracker's BallTossOut (GPL-3.0, ../shared/data/real): the ball leaves the hand at frame 9
    // and leaves the frame after frame 30 (read off the contact sheet).
    let Some(clip) = shared("tracker_balltoss_noBounce.mp4") else {
        return;
    };
    let res = track_video(&clip, TrackerConfig::default(), &mut Silent).unwrap();
    assert_eq!(res.frames, 32);
    let flight = &res.rows[9..=30];
    let found = flight.iter().filter(|r| r.detection.is_some()).count();
    // Issue 3: tracked in ≥ 90 % of the frames where it is in view.
    assert!(
        found as f64 >= 0.9 * flight.len() as f64,
        "{found} of {}",
        flight.len()
    );
    // A parabola through the flight leaves < 2 px RMS.
    let rms = parabola_rms_px(flight).unwrap();
    assert!(rms < 2.0, "parabola RMS {rms} px");
}
