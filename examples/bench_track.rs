//! Tracking against the bare OpenCV read loop on one clip, alternating, best of three each:
//! `cargo run --release --example bench_track -- CLIP.mp4`.
use ricochet::track::tracker::TrackerConfig;
use ricochet::video::track::{track_video, Silent};
fn main() {
    let clip = std::path::PathBuf::from(std::env::args().nth(1).expect("a clip"));
    let (mut best_read, mut best_track, mut frames) = (f64::MAX, f64::MAX, 0usize);
    for _ in 0..3 {
        let t = std::time::Instant::now();
        let mut cap =
            opencv::videoio::VideoCapture::from_file(clip.as_os_str(), opencv::videoio::CAP_FFMPEG)
                .unwrap();
        let mut m = opencv::core::Mat::default();
        let mut n = 0;
        while opencv::prelude::VideoCaptureTrait::read(&mut cap, &mut m).unwrap() {
            n += 1;
        }
        best_read = best_read.min(t.elapsed().as_secs_f64());
        frames = n;
        let t = std::time::Instant::now();
        let r = track_video(&clip, TrackerConfig::default(), &mut Silent).unwrap();
        best_track = best_track.min(t.elapsed().as_secs_f64());
        assert_eq!(r.frames, n);
    }
    let (fr, ft) = (frames as f64 / best_read, frames as f64 / best_track);
    println!(
        "{frames} frames: read loop {fr:.0} frames/s, tracking {ft:.0} frames/s, ratio {:.2}",
        ft / fr
    );
}
