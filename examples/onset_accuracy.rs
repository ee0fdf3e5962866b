//! How close the detected impact onsets come to the truth through a phone's AAC encoder.
//!
//! Bounce trains of each click shape (`audio::synth::CLICK_SHAPES`) in room noise are written as
//! WAV, encoded by ffmpeg's AAC encoder at 64, 96 and 128 kbit/s (44.1 and 48 kHz, mono and
//! stereo) into `.m4a`, decoded as ricochet decodes a phone's sound (edit list, priming) and
//! detected; each true onset is matched with the nearest detected one within 5 ms. Prints, per
//! file, the median and largest |error| and the number of onsets more than
//! 0.1 ms off. Needs ffmpeg on PATH.
//!
//!     cargo run --release --example onset_accuracy [-- OUT_DIR]

use ricochet::audio::decode::decode;
use ricochet::audio::impacts::{detect, DetectorConfig};
use ricochet::audio::synth::{add_shaped_click, bounce_times, room_noise, write_wav, CLICK_SHAPES};
use std::path::{Path, PathBuf};
use std::process::Command;

fn main() {
    let out: PathBuf = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| std::env::temp_dir().join("ricochet-onsets"));
    std::fs::create_dir_all(&out).expect("output directory");
    println!("file,onsets,found,median_abs_ms,max_abs_ms,over_0.1ms,median_signed_ms");
    for (s, shape) in CLICK_SHAPES.iter().enumerate() {
        for (rate, kbps, channels) in [(48_000, 128, 1), (44_100, 96, 2), (48_000, 64, 1)] {
            let stem = format!(
                "{}_{rate}_{kbps}k_{channels}ch",
                shape.name.split(' ').next().unwrap_or("click")
            );
            let wav = out.join(format!("{stem}.wav"));
            let truth = write_train(&wav, rate, shape, 40 + s as u64);
            let m4a = out.join(format!("{stem}.m4a"));
            encode(&wav, &m4a, kbps, channels);
            let track = decode(&m4a).expect("decode");
            {
                let det = detect(
                    &track.samples,
                    track.sample_rate as f64,
                    &DetectorConfig::default(),
                );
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
                    "{stem},{},{},{:.4},{:.4},{},{:.4}",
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
