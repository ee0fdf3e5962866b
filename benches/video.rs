//! Tracking against the bare OpenCV read loop on the same 8 s 720p 240 fps clip (issue 3 asks for
//! a ratio of at least 0.8): both measured in one run, frames per second from criterion's
//! throughput. `cargo run --release --example bench_track -- CLIP` gives the ratio of any clip.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use ricochet::track::tracker::TrackerConfig;
use ricochet::video::track::{track_video, Silent};
use ricochet::video::VideoReader;
use std::path::Path;

fn bench(c: &mut Criterion) {
    let clip = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/video/va_240fps_720p_8s.mp4");
    let mut frames = 0u64;
    let mut r = VideoReader::open(&clip).unwrap();
    while r.next_frame().unwrap().is_some() {
        frames += 1;
    }
    let mut g = c.benchmark_group("video_720p_240fps");
    g.throughput(Throughput::Elements(frames));
    g.sample_size(10);
    g.bench_function("opencv_read_loop", |b| {
        b.iter(|| {
            let mut cap = opencv::videoio::VideoCapture::from_file(
                clip.as_os_str(),
                opencv::videoio::CAP_FFMPEG,
            )
            .unwrap();
            let mut m = opencv::core::Mat::default();
            let mut n = 0;
            while opencv::prelude::VideoCaptureTrait::read(&mut cap, &mut m).unwrap() {
                n += 1;
            }
            n
        })
    });
    g.bench_function("ricochet_track", |b| {
        b.iter(|| {
            track_video(&clip, TrackerConfig::default(), &mut Silent)
                .unwrap()
                .frames
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
