//! Synthetic bounce recordings with exact truth: ball clicks at known onset times in room-like
//! noise, with an optional hand clap. Used by the tests and by the fixture scripts.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

/// Onset times of a ball dropped onto a floor: the first impact at `t1`, then flight times
/// T, rT, r²T, … (ideal vertical bounce without drag).
pub fn bounce_times(t1: f64, first_interval: f64, r: f64, n: usize) -> Vec<f64> {
    let mut out = Vec::with_capacity(n);
    let (mut t, mut dt) = (t1, first_interval);
    for _ in 0..n {
        out.push(t);
        t += dt;
        dt *= r;
    }
    out
}

/// The sound of one kind of impact: damped modes A·e^{−t/τ}·sin(2πft), (f Hz, τ s, weight),
/// under an attack 1 − e^{−t/rise} (0: instant) that starts exactly at the impact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClickShape {
    pub name: &'static str,
    pub modes: &'static [(f64, f64, f64)],
    pub rise_s: f64,
}

/// A table-tennis ball on a table: a bright click ringing at a few kHz, instant attack.
pub const TABLE_TENNIS_ON_TABLE: ClickShape = ClickShape {
    name: "table-tennis on a table",
    modes: &[(4200.0, 0.0012, 1.0), (7300.0, 0.0006, 0.5)],
    rise_s: 0.0,
};

/// A tennis ball on stone: a dull thud (a 4–5 ms contact), low modes and a soft attack.
pub const TENNIS_ON_STONE: ClickShape = ClickShape {
    name: "tennis ball on stone",
    modes: &[(1100.0, 0.003, 1.0), (2600.0, 0.0015, 0.4)],
    rise_s: 0.0002,
};

/// A rubber ball on a wooden floor: the board's low ringing and a mid-frequency knock.
pub const RUBBER_ON_WOOD: ClickShape = ClickShape {
    name: "rubber ball on wood",
    modes: &[(620.0, 0.006, 1.0), (2200.0, 0.002, 0.6)],
    rise_s: 0.0001,
};

/// The impact sounds the synthetic recordings are made of.
pub const CLICK_SHAPES: [ClickShape; 3] = [TABLE_TENNIS_ON_TABLE, TENNIS_ON_STONE, RUBBER_ON_WOOD];

/// Adds a table-tennis ball's click starting exactly at `t0_s` ([`TABLE_TENNIS_ON_TABLE`]).
pub fn add_click(x: &mut [f32], sr: f64, t0_s: f64, amplitude: f64) {
    add_shaped_click(x, sr, t0_s, amplitude, &TABLE_TENNIS_ON_TABLE);
}

/// Adds an impact of `shape` starting exactly at `t0_s` (zero before it), its largest excursion
/// about `amplitude`.
pub fn add_shaped_click(x: &mut [f32], sr: f64, t0_s: f64, amplitude: f64, shape: &ClickShape) {
    let longest = shape.modes.iter().map(|m| m.1).fold(0.0, f64::max);
    let start = (t0_s * sr).ceil().max(0.0) as usize;
    let len = (10.0 * longest * sr) as usize;
    let weights: f64 = shape.modes.iter().map(|m| m.2).sum::<f64>().max(1e-12);
    for i in start..(start + len).min(x.len()) {
        let t = i as f64 / sr - t0_s;
        let attack = if shape.rise_s > 0.0 {
            1.0 - (-t / shape.rise_s).exp()
        } else {
            1.0
        };
        let v: f64 = shape
            .modes
            .iter()
            .map(|&(f, tau, w)| w * (-t / tau).exp() * (2.0 * PI * f * t).sin())
            .sum();
        x[i] += (amplitude * attack * v / (0.8 * weights)) as f32;
    }
}

/// Adds a hand clap at `t0_s`: a noise burst band-limited to about 0.5–3 kHz, 1 ms attack and
/// 15 ms decay (longer and lower than a ball click).
pub fn add_clap(x: &mut [f32], sr: f64, t0_s: f64, amplitude: f64, seed: u64) {
    let clap = NoiseBurst {
        band_hz: (500.0, 3000.0),
        attack_s: 0.001,
        decay_s: 0.015,
        length_s: 0.08,
    };
    add_noise_burst(x, sr, t0_s, amplitude, &clap, seed);
}

/// A burst of band-limited noise: a clap, a door, a gust.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseBurst {
    pub band_hz: (f64, f64),
    pub attack_s: f64,
    pub decay_s: f64,
    pub length_s: f64,
}

/// A door slammed shut: low, broadband, long.
pub const DOOR: NoiseBurst = NoiseBurst {
    band_hz: (50.0, 800.0),
    attack_s: 0.002,
    decay_s: 0.12,
    length_s: 0.6,
};

/// A footstep on a hard floor: a low thud of a heel.
pub const FOOTSTEP: ClickShape = ClickShape {
    name: "footstep",
    modes: &[(90.0, 0.025, 1.0), (240.0, 0.012, 0.6)],
    rise_s: 0.002,
};

/// Adds a noise burst at `t0_s` (peak `amplitude`): white noise through two one-pole filters
/// (a crude band-pass) under a linear attack and an exponential decay.
pub fn add_noise_burst(
    x: &mut [f32],
    sr: f64,
    t0_s: f64,
    amplitude: f64,
    burst: &NoiseBurst,
    seed: u64,
) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let start = (t0_s * sr).ceil().max(0.0) as usize;
    let len = (burst.length_s * sr) as usize;
    let a_lo = (-2.0 * PI * burst.band_hz.0 / sr).exp();
    let a_hi = (-2.0 * PI * burst.band_hz.1 / sr).exp();
    let (mut lp_hi, mut lp_lo) = (0.0f64, 0.0f64);
    let mut samples = Vec::with_capacity(len);
    for i in 0..len {
        let t = i as f64 / sr;
        let env =
            (t / burst.attack_s).min(1.0) * (-(t - burst.attack_s).max(0.0) / burst.decay_s).exp();
        let w: f64 = rng.gen_range(-1.0..1.0);
        lp_hi = a_hi * lp_hi + (1.0 - a_hi) * w;
        lp_lo = a_lo * lp_lo + (1.0 - a_lo) * lp_hi;
        samples.push(env * (lp_hi - lp_lo));
    }
    let peak = samples
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(1e-12);
    for (k, v) in samples.into_iter().enumerate() {
        if let Some(s) = x.get_mut(start + k) {
            *s += (amplitude * v / peak) as f32;
        }
    }
}

/// Adds a voiced syllable at `t0_s`, `duration_s` long: harmonics of a fundamental `f0_hz`
/// (each 1/k as loud, the first formants' bands at 500 and 1500 Hz stressed) under a 20 ms rise
/// and fall, peak about `amplitude`.
pub fn add_voice(x: &mut [f32], sr: f64, t0_s: f64, duration_s: f64, f0_hz: f64, amplitude: f64) {
    let start = (t0_s * sr).ceil().max(0.0) as usize;
    let len = (duration_s * sr) as usize;
    let formant = |f: f64| {
        1.0 + 2.0 * (-((f - 500.0) / 150.0).powi(2)).exp()
            + 1.5 * (-((f - 1500.0) / 300.0).powi(2)).exp()
    };
    let harmonics: Vec<(f64, f64)> = (1..=20)
        .map(|k| k as f64 * f0_hz)
        .filter(|f| *f < 0.45 * sr)
        .map(|f| (f, formant(f) * f0_hz / f))
        .collect();
    let norm: f64 = harmonics.iter().map(|h| h.1).sum::<f64>().max(1e-12);
    for i in 0..len {
        let t = i as f64 / sr;
        let env = (t / 0.02).min(1.0) * ((duration_s - t) / 0.02).clamp(0.0, 1.0);
        let v: f64 = harmonics
            .iter()
            .map(|&(f, a)| a * (2.0 * PI * f * t).sin())
            .sum();
        if let Some(s) = x.get_mut(start + i) {
            *s += (amplitude * env * v / norm) as f32;
        }
    }
}

/// Room-like noise of the given RMS: pink-ish noise (white noise through a one-pole low-pass
/// mixed with white) plus a 50 Hz hum at a quarter of the RMS.
pub fn room_noise(n: usize, sr: f64, rms: f64, seed: u64) -> Vec<f32> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let a = (-2.0 * PI * 300.0 / sr).exp();
    let mut lp = 0.0f64;
    let raw: Vec<f64> = (0..n)
        .map(|i| {
            let w: f64 = rng.gen_range(-1.0..1.0);
            lp = a * lp + (1.0 - a) * w;
            8.0 * lp + 0.3 * w + 0.25 * (2.0 * PI * 50.0 * i as f64 / sr).sin()
        })
        .collect();
    let cur = (raw.iter().map(|v| v * v).sum::<f64>() / n.max(1) as f64)
        .sqrt()
        .max(1e-12);
    raw.into_iter().map(|v| (v * rms / cur) as f32).collect()
}

/// RMS of a ball click of unit amplitude over its first 5 ms: the signal power that the SNR of a
/// synthetic recording refers to.
pub fn click_rms_5ms(sr: f64) -> f64 {
    let n = (0.005 * sr) as usize;
    let mut x = vec![0.0f32; n + 1];
    add_click(&mut x, sr, 0.0, 1.0);
    (x[..n].iter().map(|v| (*v as f64).powi(2)).sum::<f64>() / n as f64).sqrt()
}

/// A synthetic bounce recording and its truth.
#[derive(Debug, Clone)]
pub struct SyntheticBounces {
    pub samples: Vec<f32>,
    pub sample_rate: u32,
    /// Exact onset times of the ball's impacts (s).
    pub impact_times: Vec<f64>,
    /// Onset time of the clap, if any (s).
    pub clap_time: Option<f64>,
}

/// A ball dropped onto a floor (restitution `r`), heard in room noise at `snr_db` (the weakest
/// click's 5 ms RMS against the noise RMS), with an optional hand clap between two bounces.
pub fn bouncing_ball(
    sr: u32,
    r: f64,
    n_bounces: usize,
    snr_db: f64,
    with_clap: bool,
    seed: u64,
) -> SyntheticBounces {
    let srf = sr as f64;
    let times = bounce_times(0.25, 0.4, r, n_bounces);
    let duration = times.last().copied().unwrap_or(0.0) + 0.3;
    let noise_rms = 0.01;
    let mut x = room_noise((duration * srf) as usize, srf, noise_rms, seed);
    // Click amplitude ∝ impact speed, which falls by r per bounce; the last one is at snr_db.
    let weakest = noise_rms * 10f64.powf(snr_db / 20.0) / click_rms_5ms(srf);
    for (i, &t) in times.iter().enumerate() {
        let amp = weakest * r.powi(-((n_bounces - 1 - i) as i32));
        add_click(&mut x, srf, t, amp.min(0.9));
    }
    let clap_time = with_clap.then(|| {
        // Between the 3rd and 4th impacts, off the bounce rhythm, as loud as the loudest click.
        let t = times[2] + 0.4 * (times[3] - times[2]);
        add_clap(&mut x, srf, t, 0.5, seed ^ 0x5eed);
        t
    });
    SyntheticBounces {
        samples: x,
        sample_rate: sr,
        impact_times: times,
        clap_time,
    }
}

/// Writes 16-bit mono PCM.
pub fn write_wav(path: &std::path::Path, samples: &[f32], sample_rate: u32) -> std::io::Result<()> {
    let spec = hound::WavSpec {
        channels: 1,
        sample_rate,
        bits_per_sample: 16,
        sample_format: hound::SampleFormat::Int,
    };
    let mut w = hound::WavWriter::create(path, spec).map_err(std::io::Error::other)?;
    for &s in samples {
        let v = (s.clamp(-1.0, 1.0) * 32767.0).round() as i16;
        w.write_sample(v).map_err(std::io::Error::other)?;
    }
    w.finalize().map_err(std::io::Error::other)
}
