//! Tracking against the bare OpenCV read loop on one clip, alternating:
//! `cargo run --release --example bench_track -- CLIP.mp4 [RUNS]` (default 5 runs of each).
//! Prints both rates from the best run of each, their ratio, and the spread of the ratios of
//! the runs taken in pairs (the machine is shared: single runs vary by ±15 %).
use ricochet::track::tracker::TrackerConfig;
use ricochet::video::track::{track_video, Silent};
fn main() {
    let mut args = std::env::args().skip(1);
    let clip = std::path::PathBuf::from(args.next().expect("a clip"));
    let runs: usize = args
        .next()
        .map_or(5, |r| r.parse().expect("RUNS: a number"));
    let (mut read, mut track, mut frames) = (Vec::new(), Vec::new(), 0usize);
    for _ in 0..runs.max(1) {
        let t = std::time::Instant::now();
        let mut cap =
            opencv::videoio::VideoCapture::from_file(clip.as_os_str(), opencv::videoio::CAP_FFMPEG)
                .unwrap();
        let mut m = opencv::core::Mat::default();
        let mut n = 0;
        while opencv::prelude::VideoCaptureTrait::read(&mut cap, &mut m).unwrap() {
            n += 1;
        }
        read.push(t.elapsed().as_secs_f64());
        frames = n;
        let t = std::time::Instant::now();
        let r = track_video(&clip, TrackerConfig::default(), &mut Silent).unwrap();
        track.push(t.elapsed().as_secs_f64());
        assert_eq!(r.frames, n);
    }
    let best = |v: &[f64]| v.iter().copied().fold(f64::MAX, f64::min);
    let (fr, ft) = (frames as f64 / best(&read), frames as f64 / best(&track));
    let mut pairs: Vec<f64> = read.iter().zip(&track).map(|(r, t)| r / t).collect();
    pairs.sort_by(|a, b| a.total_cmp(b));
    println!(
        "{frames} frames: read loop {fr:.0} frames/s, tracking {ft:.0} frames/s, ratio {:.2} \
         (runs in pairs: min {:.2}, median {:.2}, max {:.2})",
        ft / fr,
        pairs[0],
        pairs[pairs.len() / 2],
        pairs[pairs.len() - 1]
    );
}
