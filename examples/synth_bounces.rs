//! Writes a synthetic bounce recording (WAV, 16-bit mono) and its truth (CSV of onset times),
//! for the committed fixtures: `cargo run --example synth_bounces -- OUT_STEM RATE_HZ SEED [clap]`.

use ricochet::audio::synth::{bouncing_ball, write_wav};
use std::io::Write;

fn main() -> std::io::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 4 {
        eprintln!("usage: synth_bounces OUT_STEM RATE_HZ SEED [clap]");
        std::process::exit(2);
    }
    let stem = &args[1];
    let rate: u32 = args[2].parse().expect("RATE_HZ is a whole number");
    let seed: u64 = args[3].parse().expect("SEED is a whole number");
    let clap = args.get(4).is_some_and(|a| a == "clap");
    // r = 0.85, 10 bounces, the weakest click 20 dB above the room noise.
    let s = bouncing_ball(rate, 0.85, 10, 20.0, clap, seed);
    write_wav(
        std::path::Path::new(&format!("{stem}.wav")),
        &s.samples,
        rate,
    )?;
    let mut f = std::fs::File::create(format!("{stem}.truth.csv"))?;
    writeln!(f, "kind,time_s")?;
    for t in &s.impact_times {
        writeln!(f, "impact,{t:.9}")?;
    }
    if let Some(t) = s.clap_time {
        writeln!(f, "clap,{t:.9}")?;
    }
    Ok(())
}
