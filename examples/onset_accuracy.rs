//! How close the detected impact onsets come to the truth through a phone's AAC encoder.
//!
//! Bounce trains of each click shape (`audio::synth::CLICK_SHAPES`) in room noise are written as
//! WAV, encoded by ffmpeg's AAC encoder at 64, 96 and 128 kbit/s (44.1 and 48 kHz, mono and
//! stereo) into `OUT_DIR/STEM.m4a` (the onset times in `OUT_DIR/truth.csv`; the committed copies
//! are `fixtures/audio/onsets/`), decoded as ricochet decodes a phone's sound (edit list,
//! priming) and detected; each true onset is matched with the nearest detected one within 5 ms. Prints, per
//! file and onset method, the median and largest |error| and the number of onsets more than
//! 0.1 ms off. Needs ffmpeg on PATH.
//!
//!     cargo run --release --example onset_accuracy [-- OUT_DIR]

use ricochet::audio::decode::decode;
use ricochet::audio::impacts::{detect, DetectorConfig, OnsetMethod};
use ricochet::audio::synth::{add_shaped_click, bounce_times, room_noise, write_wav, CLICK_SHAPES};
use std::path::{Path, PathBuf};
use std::process::Command;

fn main() {
    let out: PathBuf = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| std::env::temp_dir().join("ricochet-onsets"));
    std::fs::create_dir_all(&out).expect("output directory");
    println!("file,method,onsets,found,median_abs_ms,max_abs_ms,over_0.1ms,median_signed_ms");
    for (s, shape) in CLICK_SHAPES.iter().enumerate() {
        for (rate, kbps, channels) in [(48_000, 128, 1), (44_100, 96, 2), (48_000, 64, 1)] {
            let stem = format!(
                "{}_{rate}_{kbps}k_{channels}ch",
                shape.name.split(' ').next().unwrap_or("click")
            );
            let wav = std::env::temp_dir().join(format!("ricochet-onset-{stem}.wav"));
            let truth = write_train(&wav, rate, shape, 40 + s as u64);
            let m4a = out.join(format!("{stem}.m4a"));
            encode(&wav, &m4a, kbps, channels);
            std::fs::remove_file(&wav).ok();
            let lines: Vec<String> = truth.iter().map(|t| format!("{t:.9}")).collect();
            std::fs::write(
                out.join("truth.csv"),
                format!("onset_s\n{}\n", lines.join("\n")),
            )
            .expect("truth.csv");
            let track = decode(&m4a).expect("decode");
            for method in [OnsetMethod::Threshold, OnsetMethod::Template] {
                let cfg = DetectorConfig {
                    onset: method,
                    ..DetectorConfig::default()
                };
                let det = detect(&track.samples, track.sample_rate as f64, &cfg);
                let found: Vec<f64> = det.impacts.iter().map(|i| i.time_s + track.t0_s).collect();
                let errors: Vec<f64> = truth
                    .iter()
                    .filter_map(|t| {
                        found
                            .iter()
                            .map(|f| f - t)
                            .min_by(|a, b| a.abs().total_cmp(&b.abs()))
                            .filter(|e| e.abs() < 5e-3)
                    })
                    .collect();
                let mut abs: Vec<f64> = errors.iter().map(|e| e.abs() * 1e3).collect();
                abs.sort_by(f64::total_cmp);
                let mut signed: Vec<f64> = errors.iter().map(|e| e * 1e3).collect();
                signed.sort_by(f64::total_cmp);
                let mid = |v: &[f64]| v.get(v.len() / 2).copied().unwrap_or(f64::NAN);
                println!(
                    "{stem},{method:?},{},{},{:.4},{:.4},{},{:.4}",
                    truth.len(),
                    errors.len(),
                    mid(&abs),
                    abs.last().copied().unwrap_or(f64::NAN),
                    abs.iter().filter(|e| **e > 0.1).count(),
                    mid(&signed)
                );
            }
        }
    }
    real_pingpong();
}

/// The real ping-pong recording (fixtures/real/) against its author's table of 30 bounce times
/// (the peaks of a 1 kHz smoothed copy, to 1 ms): the offset table − onset of each bounce, its
/// median, how many are within ±1 ms of it and the largest departure, and the acoustic r.
fn real_pingpong() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/real");
    let Ok(track) = decode(&root.join("pingpong_bounces_erickson.wav")) else {
        return;
    };
    let table: Vec<f64> =
        std::fs::read_to_string(root.join("pingpong_bounces_erickson_30bounces.csv"))
            .unwrap_or_default()
            .lines()
            .skip(1)
            .filter_map(|l| l.split(',').next()?.parse::<f64>().ok())
            .map(|ms| ms / 1000.0)
            .collect();
    println!("\nreal ping-pong (30 bounces): method,median_offset_ms,within_1ms,max_departure_ms,acoustic_r");
    for method in [OnsetMethod::Threshold, OnsetMethod::Template] {
        let cfg = DetectorConfig {
            onset: method,
            ..DetectorConfig::default()
        };
        let det = detect(&track.samples, track.sample_rate as f64, &cfg);
        let rhythm: Vec<f64> = det
            .impacts
            .iter()
            .filter(|i| i.in_rhythm)
            .map(|i| i.time_s)
            .collect();
        let offsets: Vec<f64> = table
            .iter()
            .filter_map(|t| {
                rhythm
                    .iter()
                    .map(|o| (t - o) * 1e3)
                    .min_by(|a, b| a.abs().total_cmp(&b.abs()))
            })
            .collect();
        let mut sorted = offsets.clone();
        sorted.sort_by(f64::total_cmp);
        let median = sorted.get(sorted.len() / 2).copied().unwrap_or(f64::NAN);
        let departures: Vec<f64> = offsets.iter().map(|o| (o - median).abs()).collect();
        let r = ricochet::audio::restitution::acoustic_restitution(&rhythm).map(|a| a.r);
        println!(
            "{method:?},{median:.3},{},{:.3},{:.4}",
            departures.iter().filter(|d| **d <= 1.0).count(),
            departures.iter().cloned().fold(0.0, f64::max),
            r.unwrap_or(f64::NAN)
        );
        let list: Vec<String> = offsets.iter().map(|o| format!("{o:.2}")).collect();
        println!("  offsets (ms): {}", list.join(" "));
    }
}

/// Twelve bounces of r = 0.9 from a 0.4 s first flight, the weakest click 25 dB above the room
/// noise; returns the onset times.
fn write_train(
    path: &Path,
    rate: u32,
    shape: &ricochet::audio::synth::ClickShape,
    seed: u64,
) -> Vec<f64> {
    let sr = rate as f64;
    let times = bounce_times(0.31, 0.4, 0.9, 12);
    let n = ((times[11] + 0.4) * sr) as usize;
    let mut x = room_noise(n, sr, 0.003, seed);
    for (k, &t) in times.iter().enumerate() {
        add_shaped_click(&mut x, sr, t, 0.7 * 0.9f64.powi(k as i32), shape);
    }
    write_wav(path, &x, rate).expect("wav");
    times
}

fn encode(wav: &Path, m4a: &Path, kbps: u32, channels: u32) {
    let status = Command::new("ffmpeg")
        .args(["-v", "error", "-y", "-i"])
        .arg(wav)
        .args([
            "-ac",
            &channels.to_string(),
            "-c:a",
            "aac",
            "-b:a",
            &format!("{kbps}k"),
        ])
        .arg(m4a)
        .status()
        .expect("ffmpeg");
    assert!(status.success(), "ffmpeg failed on {}", wav.display());
}
