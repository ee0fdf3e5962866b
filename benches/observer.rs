//! The observer's per-sample step: the exact scheme (ricochet's default) and the paper's Euler
//! scheme, on Section V-A samples at 240 Hz; the exact solver of a whole example; the impact
//! detector; the whole analysis of a track with and without the air-drag model; and the
//! hand-held camera's move of a 720p background (a shift in Rust, a turn in Rust and by
//! OpenCV).

use criterion::{black_box, criterion_group, criterion_main, Criterion, Throughput};
use ricochet::hybrid::examples::{example, ExampleName};
use ricochet::hybrid::{solve, SolveOptions};
use ricochet::observer::{Law, Observer, ObserverConfig, ObserverModel, Scheme};

/// Samples (t, q) of Section V-A at 240 Hz with the impact times.
fn va_samples() -> (Vec<(f64, [f64; 2])>, Vec<f64>) {
    let ex = example(ExampleName::Va);
    let arc = solve(
        &ex.plant,
        0.0,
        ex.x0.clone(),
        &SolveOptions {
            t_end: ex.duration_s,
            ..SolveOptions::default()
        },
    );
    let n = (arc.t_end * 240.0) as usize;
    let samples = (0..n)
        .map(|k| {
            let t = k as f64 / 240.0;
            let x = arc.state_at(&ex.plant, t);
            (t, [x.q[0], x.q[1]])
        })
        .collect();
    (samples, arc.jumps.iter().map(|j| j.t).collect())
}

fn run_observer(scheme: Scheme, samples: &[(f64, [f64; 2])], impacts: &[f64]) -> f64 {
    let mut obs = Observer::new(
        ObserverModel::point_mass([0.0, -9.81]),
        Law::UnknownLines { slot_mass: vec![0] },
        ObserverConfig::new(0.1, scheme).unwrap(),
        0.0,
        &[0.7643, 0.9650],
        &[-0.5050, 0.2014],
    )
    .unwrap();
    let mut next = 0;
    for (t, q) in samples {
        while next < impacts.len() && impacts[next] <= *t {
            obs.impact(impacts[next], 0).unwrap();
            next += 1;
        }
        obs.measure(*t, q).unwrap();
    }
    obs.estimate().slots[0].r_hat.unwrap_or(0.0)
}

fn bench_observer(c: &mut Criterion) {
    let (samples, impacts) = va_samples();
    let mut g = c.benchmark_group("observer_step");
    g.throughput(Throughput::Elements(samples.len() as u64));
    g.bench_function("exact", |b| {
        b.iter(|| black_box(run_observer(Scheme::Exact, &samples, &impacts)))
    });
    g.bench_function("euler", |b| {
        b.iter(|| black_box(run_observer(Scheme::Euler, &samples, &impacts)))
    });
    // Worst case of a variable frame rate: every interval differs, so no transition matrix is
    // reused (real container timestamps are whole ticks, so intervals repeat and the cache hits).
    let hash = |k: u64| {
        // SplitMix64's finaliser: a jitter with no structure across samples.
        let mut x = k.wrapping_add(0x9E37_79B9_7F4A_7C15);
        x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        (x ^ (x >> 31)) as f64 / u64::MAX as f64
    };
    let jittered: Vec<(f64, [f64; 2])> = samples
        .iter()
        .enumerate()
        .map(|(k, (t, q))| (t + 1e-4 * hash(k as u64), *q))
        .collect();
    g.bench_function("exact_all_intervals_distinct", |b| {
        b.iter(|| black_box(run_observer(Scheme::Exact, &jittered, &impacts)))
    });
    g.finish();
}

fn bench_solver(c: &mut Criterion) {
    let mut g = c.benchmark_group("solve");
    for name in [ExampleName::Va, ExampleName::Ex3] {
        let ex = example(name);
        g.bench_function(name.as_str(), |b| {
            b.iter(|| {
                black_box(solve(
                    &ex.plant,
                    0.0,
                    ex.x0.clone(),
                    &SolveOptions {
                        t_end: ex.duration_s,
                        ..SolveOptions::default()
                    },
                ))
            })
        });
    }
    g.finish();
}

/// Impact detection on a 48 kHz bounce recording with each onset method, beside the decoding of
/// the same sound from AAC in .m4a (a fixture of issue 14: 128 kbit/s, 3.6 s).
fn bench_impacts(c: &mut Criterion) {
    use ricochet::audio::impacts::{detect, DetectorConfig, OnsetMethod};
    let s = ricochet::audio::synth::bouncing_ball(48000, 0.9, 20, 20.0, true, 1);
    let mut g = c.benchmark_group("impacts");
    g.throughput(Throughput::Elements(s.samples.len() as u64));
    for (name, onset) in [
        ("detect_48k", OnsetMethod::Template),
        ("detect_48k_threshold", OnsetMethod::Threshold),
    ] {
        let cfg = DetectorConfig {
            onset,
            ..DetectorConfig::default()
        };
        g.bench_function(name, |b| {
            b.iter(|| black_box(detect(&s.samples, 48000.0, &cfg)))
        });
    }
    g.finish();
    let m4a = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/audio/onsets/table-tennis_48000_128k_1ch.m4a");
    let track = ricochet::audio::decode::decode(&m4a).expect("the onset fixture decodes");
    let mut g = c.benchmark_group("impacts_aac");
    g.throughput(Throughput::Elements(track.samples.len() as u64));
    g.bench_function("decode_m4a", |b| {
        b.iter(|| black_box(ricochet::audio::decode::decode(&m4a).unwrap()))
    });
    g.bench_function("detect_decoded", |b| {
        b.iter(|| {
            black_box(detect(
                &track.samples,
                track.sample_rate as f64,
                &DetectorConfig::default(),
            ))
        })
    });
    g.finish();
}

/// The whole analysis of a finished track (arcs, impacts, drag, observer): 3 s of a table-tennis
/// ball with drag (v_t 8.5 m/s) at 240 fps, 0.2 px of noise, no sound; with the drag-free model
/// (`--drag none`) and with the drag estimated from the flights (`--drag auto`, the default);
/// then with a known frame, so that the rolling shutter's readout is estimated, not, or given.
fn bench_analysis(c: &mut Criterion) {
    use ricochet::pipeline::timing::{CameraTiming, ReadoutOption};
    use ricochet::pipeline::{analyze, analyze_with_camera, AnalyzeOptions, DragOption};
    use ricochet::track::{clean::TrackRow, Detection};
    let ex = ricochet::hybrid::examples::drop_onto_line(0.0, 0.9, 0.9, (0.2, 0.0));
    let arc =
        ricochet::drag::DragArc::solve(&ex.plant, &ex.x0, ricochet::drag::drag_constant(8.5), 3.0)
            .unwrap();
    let rows: Vec<TrackRow> = (0..720)
        .map(|k| {
            let t = k as f64 / 240.0;
            let (q, _) = arc.state_at(t);
            // A deterministic ±0.2 px jitter.
            let j = 0.2 * (((k * 7919) % 17) as f64 / 8.0 - 1.0);
            TrackRow {
                t_s: t,
                frame: k,
                detection: Some(Detection {
                    x_px: 640.0 + 600.0 * q[0] + j,
                    y_px: 650.0 - 600.0 * q[1] - j,
                    diameter_px: 24.0,
                    score: 1.0,
                    streak_px: 0.0,
                    edge_cut: false,
                }),
                duplicate: false,
                held: false,
            }
        })
        .collect();
    let mut g = c.benchmark_group("analysis");
    g.sample_size(20);
    for (name, drag) in [
        ("drag_none", DragOption::None),
        ("drag_auto", DragOption::Auto),
    ] {
        let opts = AnalyzeOptions {
            drag,
            ..AnalyzeOptions::default()
        };
        g.bench_function(name, |b| {
            b.iter(|| black_box(analyze(&rows, None, &opts).unwrap().restitution))
        });
    }
    // With the frame known (a video's analysis): the run at the frames' times, the rolling
    // shutter's profile over τ, and, when it is used, the run with the detections retimed.
    let camera = CameraTiming {
        width_px: 1280.0,
        height_px: 720.0,
        axis: ricochet::timing::ReadoutAxis::Down,
        tag: None,
    };
    for (name, readout) in [
        ("drag_auto_readout_none", ReadoutOption::None),
        ("drag_auto_readout_auto", ReadoutOption::Auto),
        ("drag_auto_readout_given", ReadoutOption::Given(0.01)),
    ] {
        let opts = AnalyzeOptions {
            readout,
            ..AnalyzeOptions::default()
        };
        g.bench_function(name, |b| {
            b.iter(|| {
                black_box(
                    analyze_with_camera(&rows, None, &opts, Some(&camera))
                        .unwrap()
                        .restitution,
                )
            })
        });
    }
    g.finish();
}

/// The background moved as a hand-held camera moved the frame, once a frame: a shift by the
/// Rust blend, a shift and a roll by the Rust scalar warp and by OpenCV's `warpAffine` (what
/// the tracker uses with the `video` feature).
fn bench_warp(c: &mut Criterion) {
    use ricochet::track::background::{move_bgr, shift_bgr, turn_bgr};
    use ricochet::track::pose::CameraPose;
    let (w, h) = (1280, 720);
    let src: Vec<u8> = (0..3 * w * h).map(|i| (i * 7 % 251) as u8).collect();
    let mut out = vec![0u8; src.len()];
    let turned = CameraPose {
        dx: 3.4,
        dy: -1.7,
        roll: 0.4f64.to_radians(),
        ..CameraPose::still(w, h)
    };
    let mut g = c.benchmark_group("warp_720p");
    g.throughput(Throughput::Elements((w * h) as u64));
    g.bench_function("shift_rust", |b| {
        b.iter(|| shift_bgr(black_box(&src), w, h, (3.4, -1.7), &mut out))
    });
    #[cfg(feature = "video")]
    {
        let shifted = CameraPose::shifted(w, h, (3.4, -1.7));
        g.bench_function("shift_opencv", |b| {
            b.iter(|| ricochet::video::warp::move_bgr(black_box(&src), w, h, &shifted, &mut out))
        });
    }
    g.bench_function("turn_rust", |b| {
        b.iter(|| turn_bgr(black_box(&src), w, h, &turned, &mut out))
    });
    g.bench_function("turn_tracker", |b| {
        b.iter(|| move_bgr(black_box(&src), w, h, &turned, &mut out))
    });
    g.finish();
}

/// The tracker's whole-frame search, once a frame while it has no track (every frame a ball is
/// held for): the foreground on its grid (every 2nd pixel at 720p) and its blobs; and, beside
/// it, OpenCV's `connectedComponentsWithStats` on the same grid's mask (the kernel that would do
/// the grouping, measured slower than the grouping it would replace).
fn bench_search(c: &mut Criterion) {
    use ricochet::track::background::Background;
    use ricochet::track::blobs::{components, foreground_blobs};
    use ricochet::track::Image;
    let (w, h) = (1280, 720);
    let bgr: Vec<u8> = (0..3 * w * h)
        .map(|i| ((i / 3 % w / 7 + i / 3 / w / 5 + i % 3 * 40) % 200) as u8)
        .collect();
    // A ball and a hand below it, in front of the background.
    let mut frame = bgr.clone();
    for y in 0..h {
        for x in 0..w {
            let ball = (x as f64 - 640.0).powi(2) + (y as f64 - 200.0).powi(2) < 400.0;
            let hand = (600..760).contains(&x) && (210..330).contains(&y) && (x + y) % 13 != 0;
            if ball || hand {
                frame[3 * (y * w + x)..3 * (y * w + x) + 3].copy_from_slice(&[250, 170, 90]);
            }
        }
    }
    let bg = Background {
        bgr,
        width: w,
        height: h,
        noise: 2.0,
    };
    let img = Image::new(&frame, w, h).expect("a whole frame");
    let mut g = c.benchmark_group("search_720p");
    g.throughput(Throughput::Elements((w * h) as u64));
    g.bench_function("foreground_blobs", |b| {
        b.iter(|| foreground_blobs(black_box(&img), &bg, 2, 25))
    });
    let (gw, gh) = (w / 2, h / 2);
    let mask: Vec<bool> = (0..gw * gh)
        .map(|i| {
            let (x, y) = (2 * (i % gw) + 1, 2 * (i / gw) + 1);
            frame[3 * (y * w + x)] != bg.bgr[3 * (y * w + x)]
        })
        .collect();
    g.bench_function("components_rust", |b| {
        b.iter(|| components(black_box(&mask), gw, gh))
    });
    #[cfg(feature = "video")]
    {
        use opencv::core::{Mat, CV_32S};
        let bytes: Vec<u8> = mask.iter().map(|&m| 255 * m as u8).collect();
        g.bench_function("components_opencv", |b| {
            b.iter(|| {
                let m = Mat::new_rows_cols_with_bytes::<u8>(gh as i32, gw as i32, &bytes)
                    .expect("the mask as a Mat");
                let (mut labels, mut stats, mut centres) =
                    (Mat::default(), Mat::default(), Mat::default());
                opencv::imgproc::connected_components_with_stats(
                    &m,
                    &mut labels,
                    &mut stats,
                    &mut centres,
                    8,
                    CV_32S,
                )
            })
        });
    }
    g.finish();
}

criterion_group!(
    benches,
    bench_observer,
    bench_solver,
    bench_impacts,
    bench_analysis,
    bench_warp,
    bench_search
);
criterion_main!(benches);
