//! Sound in, impact times out: decoding and alignment, detection against exact truth, the real
//! ping-pong recording against its author's table, and the acoustic restitution.

use ricochet::audio::decode::decode;
use ricochet::audio::impacts::{detect, DetectorConfig, Impact};
use ricochet::audio::restitution::acoustic_restitution;
use ricochet::audio::synth::bouncing_ball;
use std::path::{Path, PathBuf};

fn fixture(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures")
        .join(rel)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn rhythm(impacts: &[Impact]) -> Vec<&Impact> {
    impacts.iter().filter(|i| i.in_rhythm).collect()
}

/// Truth onset times from a fixture's `.truth.csv`.
fn truth(rel: &str) -> Vec<f64> {
    std::fs::read_to_string(fixture(rel))
        .unwrap()
        .lines()
        .skip(1)
        .filter(|l| l.starts_with("impact,"))
        .map(|l| l[7..].parse().unwrap())
        .collect()
}

/// Detected onsets of a file on the movie's timeline.
fn onsets(rel: &str) -> Vec<f64> {
    let track = decode(&fixture(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"));
    let det = detect(
        &track.samples,
        track.sample_rate as f64,
        &DetectorConfig::default(),
    );
    rhythm(&det.impacts)
        .iter()
        .map(|i| i.time_s + track.t0_s)
        .collect()
}

#[test]
fn synthetic_click_trains_are_timed_to_a_fraction_of_a_millisecond() {
    // Issue 4: SNR 20 dB (the weakest click's 5 ms RMS against the room noise), with and without
    // a hand clap: every impact found, timing error < 0.2 ms median and < 1 ms max.
    for (sr, clap, seed) in [
        (44100, false, 11),
        (44100, true, 12),
        (48000, false, 13),
        (48000, true, 14),
        (96000, true, 15),
    ] {
        let s = bouncing_ball(sr, 0.9, 15, 20.0, clap, seed);
        let det = detect(&s.samples, sr as f64, &DetectorConfig::default());
        let found = rhythm(&det.impacts);
        assert_eq!(
            found.len(),
            s.impact_times.len(),
            "{sr} Hz clap {clap}: {} in rhythm",
            found.len()
        );
        let errs: Vec<f64> = s
            .impact_times
            .iter()
            .zip(&found)
            .map(|(t, i)| (i.time_s - t).abs())
            .collect();
        let (med, max) = (
            median(errs.clone()),
            errs.iter().cloned().fold(0.0, f64::max),
        );
        assert!(
            med < 0.2e-3 && max < 1e-3,
            "{sr} Hz clap {clap}: median {med:e} s, max {max:e} s"
        );
        if let Some(tc) = s.clap_time {
            // The clap: not in the rhythm and scored below every impact, or not reported at all.
            let min_impact = found.iter().map(|i| i.score).fold(1.0, f64::min);
            for c in det.impacts.iter().filter(|i| (i.time_s - tc).abs() < 0.02) {
                assert!(
                    !c.in_rhythm && c.score < 0.5 && c.score < min_impact,
                    "clap scored {}",
                    c.score
                );
            }
        }
    }
}

#[test]
fn each_kind_of_impact_sound_is_timed_within_a_twentieth_of_a_millisecond() {
    // Issue 14's click shapes (a table-tennis ball's bright click, a tennis ball's soft thud, a
    // rubber ball on a ringing board) uncoded, 25 dB above room noise: every onset within 0.05 ms.
    // Through AAC, `examples/onset_accuracy` measures them (the bright click's pre-echo is what
    // is left).
    use ricochet::audio::synth::{add_shaped_click, bounce_times, room_noise, CLICK_SHAPES};
    for (k, shape) in CLICK_SHAPES.iter().enumerate() {
        for sr in [44_100.0, 48_000.0] {
            let times = bounce_times(0.31, 0.4, 0.9, 12);
            let mut x = room_noise(((times[11] + 0.4) * sr) as usize, sr, 0.003, 60 + k as u64);
            for (j, &t) in times.iter().enumerate() {
                add_shaped_click(&mut x, sr, t, 0.7 * 0.9f64.powi(j as i32), shape);
            }
            let det = detect(&x, sr, &DetectorConfig::default());
            let found = rhythm(&det.impacts);
            assert_eq!(found.len(), times.len(), "{}: {sr} Hz", shape.name);
            for (t, i) in times.iter().zip(&found) {
                assert!(
                    (i.time_s - t).abs() < 0.05e-3,
                    "{} at {sr} Hz: onset {} for {t}",
                    shape.name,
                    i.time_s
                );
            }
        }
    }
}

/// The onsets of `file` by `method` against `fixtures/audio/onsets/truth.csv`: each true onset's
/// error (s) to the nearest detection in the rhythm.
fn onset_errors(file: &Path, method: ricochet::audio::impacts::OnsetMethod) -> Vec<f64> {
    let truth: Vec<f64> = std::fs::read_to_string(fixture("audio/onsets/truth.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.parse().unwrap())
        .collect();
    let track = decode(file).unwrap();
    let cfg = DetectorConfig {
        onset: method,
        ..DetectorConfig::default()
    };
    let det = detect(&track.samples, track.sample_rate as f64, &cfg);
    let found = rhythm(&det.impacts);
    assert_eq!(found.len(), truth.len(), "{}", file.display());
    truth
        .iter()
        .zip(&found)
        .map(|(t, i)| i.time_s + track.t0_s - t)
        .collect()
}

#[test]
fn onsets_through_aac_pre_echo_are_within_a_tenth_of_a_millisecond() {
    // Issue 14: three impact sounds through AAC at 64, 96 and 128 kbit/s, 44.1 and 48 kHz, mono
    // and stereo. The template onset: every one within 0.1 ms of the truth, median ≤ 0.03 ms, and
    // its worst never worse than the threshold reference's (beyond 0.03 ms), whose first
    // crossing the bright click's pre-echo pulls early (measured up to 1.7 ms at 64 kbit/s).
    use ricochet::audio::impacts::OnsetMethod;
    let dir = fixture("audio/onsets");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "m4a"))
        .collect();
    files.sort();
    assert_eq!(files.len(), 9);
    let largest = |e: &[f64]| e.iter().map(|x| x.abs()).fold(0.0, f64::max);
    let mut reference_misses = 0;
    for f in &files {
        let template = onset_errors(f, OnsetMethod::Template);
        let threshold = onset_errors(f, OnsetMethod::Threshold);
        let med = median(template.iter().map(|e| e.abs()).collect());
        assert!(
            largest(&template) <= 0.1e-3 && med <= 0.03e-3,
            "{}: largest {:.4} ms, median {:.4} ms",
            f.display(),
            largest(&template) * 1e3,
            med * 1e3
        );
        // Where the reference is already within the median floor, the two may differ by
        // microseconds either way.
        assert!(
            largest(&template) <= largest(&threshold).max(0.03e-3),
            "{}",
            f.display()
        );
        reference_misses += threshold.iter().filter(|e| e.abs() > 0.1e-3).count();
    }
    // The reference misses the floor on the bright clicks: the comparison shows something.
    assert!(reference_misses >= 3, "{reference_misses}");
}

#[test]
fn on_the_real_recording_the_template_changes_nothing_it_does_not_fit() {
    // The real ping-pong clicks differ from one another (correlation with their template
    // 0.26–0.81): where the template does not fit, the threshold onset stands, so the bounce
    // times and the acoustic r are those of the reference.
    use ricochet::audio::impacts::OnsetMethod;
    let track = decode(&fixture("real/pingpong_bounces_erickson.wav")).unwrap();
    let times = |method| -> Vec<f64> {
        let cfg = DetectorConfig {
            onset: method,
            ..DetectorConfig::default()
        };
        let det = detect(&track.samples, 44100.0, &cfg);
        rhythm(&det.impacts).iter().map(|i| i.time_s).collect()
    };
    let (template, threshold) = (times(OnsetMethod::Template), times(OnsetMethod::Threshold));
    assert_eq!(template.len(), threshold.len());
    let moved = template
        .iter()
        .zip(&threshold)
        .filter(|(a, b)| (*a - *b).abs() > 1e-6)
        .count();
    assert!(moved <= 3, "{moved} onsets moved");
    let (a, b) = (
        acoustic_restitution(&template).unwrap().r,
        acoustic_restitution(&threshold).unwrap().r,
    );
    assert!((a - b).abs() < 1e-3, "{a} vs {b}");
}

#[test]
fn sounds_unlike_the_ball_are_no_impacts_even_in_its_rhythm() {
    // Issue 14's distractors, placed where the bounce rhythm alone would take them: a door
    // slammed one flight before the first bounce, a footstep and a clap where the next two
    // bounces would fall after the last, a voice mid-flight, all as loud as the loudest bounce;
    // outdoor noise 20 dB below the weakest bounce. The spectral vote rules every one out and
    // keeps every bounce; the rhythm alone takes some of them.
    use ricochet::audio::synth::{
        add_clap, add_click, add_noise_burst, add_shaped_click, add_voice, bounce_times,
        click_rms_5ms, room_noise, DOOR, FOOTSTEP,
    };
    let sr = 48_000.0;
    let times = bounce_times(0.8, 0.4, 0.9, 10);
    let last_gap = times[9] - times[8];
    let door = times[0] - 0.4 / 0.9;
    let footstep = times[9] + 0.9 * last_gap;
    let clap = footstep + 0.81 * last_gap;
    let voice = times[2] + 0.4 * (times[3] - times[2]);
    let amplitudes: Vec<f64> = (0..10).map(|k| 0.6 * 0.9f64.powi(k)).collect();
    let noise_rms = amplitudes[9] * click_rms_5ms(sr) / 10.0;
    let mut x = room_noise(((clap + 0.5) * sr) as usize, sr, noise_rms, 21);
    for (t, a) in times.iter().zip(&amplitudes) {
        add_click(&mut x, sr, *t, *a);
    }
    add_noise_burst(&mut x, sr, door, 0.6, &DOOR, 22);
    add_shaped_click(&mut x, sr, footstep, 0.6, &FOOTSTEP);
    add_clap(&mut x, sr, clap, 0.6, 23);
    add_voice(&mut x, sr, voice, 0.1, 140.0, 0.3);
    let distractors = [
        ("door", door),
        ("footstep", footstep),
        ("clap", clap),
        ("voice", voice),
    ];
    let taken = |vote: bool| -> (Vec<f64>, Vec<&str>) {
        let cfg = DetectorConfig {
            spectral_vote: vote,
            ..DetectorConfig::default()
        };
        let det = detect(&x, sr, &cfg);
        let found: Vec<f64> = rhythm(&det.impacts).iter().map(|i| i.time_s).collect();
        let wrong = distractors
            .iter()
            .filter(|(_, t)| found.iter().any(|f| (f - t).abs() < 0.01))
            .map(|(n, _)| *n)
            .collect();
        (found, wrong)
    };
    let (found, wrong) = taken(true);
    assert!(wrong.is_empty(), "taken for impacts: {wrong:?}");
    assert_eq!(found.len(), times.len(), "{found:?}");
    for (f, t) in found.iter().zip(&times) {
        assert!((f - t).abs() < 0.1e-3, "{f} vs {t}");
    }
    let (_, wrong_by_rhythm) = taken(false);
    assert!(
        !wrong_by_rhythm.is_empty(),
        "the rhythm alone rules them all out too"
    );
}

#[test]
fn weaker_candidates_are_kept_with_low_scores() {
    let s = bouncing_ball(44100, 0.9, 12, 20.0, true, 3);
    let det = detect(&s.samples, 44100.0, &DetectorConfig::default());
    let off: Vec<&Impact> = det.impacts.iter().filter(|i| !i.in_rhythm).collect();
    assert!(!off.is_empty(), "the clap should be kept as a candidate");
    assert!(off.iter().all(|i| i.score <= 0.25 + 1e-12));
}

#[test]
fn real_pingpong_recording_matches_its_authors_table() {
    // The author's times are the peaks of a 1 kHz smoothed copy of the WAV, so they are compared
    // with the same feature of ours (the envelope's peak); our onsets precede it, as the start of a
    // click must.
    let track = decode(&fixture("real/pingpong_bounces_erickson.wav")).unwrap();
    assert_eq!((track.sample_rate, track.channels), (44100, 1));
    let det = detect(&track.samples, 44100.0, &DetectorConfig::default());
    let found = rhythm(&det.impacts);
    let table: Vec<f64> =
        std::fs::read_to_string(fixture("real/pingpong_bounces_erickson_30bounces.csv"))
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap().parse::<f64>().unwrap() / 1000.0)
            .collect();
    assert_eq!(table.len(), 30);
    // No extra detection among the first 25 bounces: the rhythm's first 25 members are them.
    for (k, (imp, t)) in found.iter().zip(&table).take(25).enumerate() {
        let d = (imp.peak_time_s - t).abs();
        assert!(
            d < 3e-3,
            "bounce {k}: peak {:.4} s vs table {t:.3} s",
            imp.peak_time_s
        );
        assert!(imp.time_s <= imp.peak_time_s && t - imp.time_s < 4.5e-3 && t - imp.time_s > -1e-3);
    }
    let first_25_end = table[24] + 0.01;
    assert_eq!(found.iter().filter(|i| i.time_s < first_25_end).count(), 25);
    // Acoustic restitution 0.945 ± 0.005 (issue 4; the author's ratios average 0.946).
    let times: Vec<f64> = found.iter().map(|i| i.time_s).collect();
    let a = acoustic_restitution(&times).unwrap();
    assert!((a.r - 0.945).abs() < 0.005, "r = {} ± {}", a.r, a.r_std);
    assert!(a.r_std < 0.005);
}

#[test]
fn aac_in_mp4_and_mov_is_aligned_to_the_movie_within_a_millisecond() {
    // Issue 4: clicks at known times, muxed as AAC: alignment error < 1 ms at 44.1 and 48 kHz,
    // and the same impact times as the source WAV within 1 ms.
    for rate in [44100, 48000] {
        let truth = truth(&format!("audio/clicks{rate}.truth.csv"));
        let wav = onsets(&format!("audio/clicks{rate}.wav"));
        assert_eq!(wav.len(), truth.len());
        for ext in ["mp4", "mov"] {
            let name = format!("audio/clicks{rate}.{ext}");
            let coded = onsets(&name);
            assert_eq!(coded.len(), truth.len(), "{name}");
            for k in 0..truth.len() {
                assert!(
                    (coded[k] - truth[k]).abs() < 1e-3,
                    "{name} impact {k}: {} vs truth {}",
                    coded[k],
                    truth[k]
                );
                assert!(
                    (coded[k] - wav[k]).abs() < 1e-3,
                    "{name} impact {k}: {} vs wav {}",
                    coded[k],
                    wav[k]
                );
            }
        }
    }
}

#[test]
fn flac_mp3_and_vorbis_decode_to_the_same_times() {
    let truth = truth("audio/clicks44100.truth.csv");
    for ext in ["flac", "mp3", "ogg"] {
        let name = format!("audio/clicks44100.{ext}");
        let got = onsets(&name);
        assert_eq!(got.len(), truth.len(), "{name}");
        for (g, t) in got.iter().zip(&truth) {
            assert!((g - t).abs() < 1e-3, "{name}: {g} vs {t}");
        }
    }
}

#[test]
fn aac_in_matroska_without_a_stated_delay_is_warned_about() {
    let track = decode(&fixture("audio/clicks44100.mkv")).unwrap();
    assert!(
        track
            .warnings
            .iter()
            .any(|w| w.contains("no AAC encoder delay")),
        "{:?}",
        track.warnings
    );
    // What the warning says: one AAC frame late.
    let truth = truth("audio/clicks44100.truth.csv");
    let got = onsets("audio/clicks44100.mkv");
    let late = got[0] - truth[0];
    assert!((late - 1024.0 / 44100.0).abs() < 1e-3, "late by {late}");
}

#[test]
fn the_aac_priming_is_read_from_the_edit_list() {
    let track = decode(&fixture("audio/clicks48000.mp4")).unwrap();
    assert_eq!(track.codec, "aac");
    // ffmpeg's AAC encoder primes 1024 samples; the edit list says so.
    assert!(
        (track.t0_s + 1024.0 / 48000.0).abs() < 1e-9,
        "t0 = {}",
        track.t0_s
    );
    assert!(track.warnings.is_empty(), "{:?}", track.warnings);
}

#[test]
fn a_leading_empty_edit_delays_the_audio() {
    let truth = truth("audio/clicks48000.truth.csv");
    let delayed = onsets("audio/clicks48000_delayed.mp4");
    assert_eq!(delayed.len(), truth.len());
    // ffmpeg rounds the requested 0.5 s delay to its 1 ms movie timescale: ffprobe reports the
    // audio stream's start_time as 0.478 s, the primed stream's first sample. The WAV's first
    // sample follows the 1024 priming samples, at 0.478 + 1024/48000 s.
    let stated_delay = 0.478 + 1024.0 / 48000.0;
    for (d, t) in delayed.iter().zip(&truth) {
        assert!(
            (d - (t + stated_delay)).abs() < 1e-3,
            "{d} vs {}",
            t + stated_delay
        );
    }
}

#[test]
fn bad_audio_inputs_are_errors_that_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let bad_wav = dir.path().join("bad.wav");
    std::fs::write(&bad_wav, b"RIFF\x10\0\0\0WAVEjunkjunkjunk").unwrap();
    let e = decode(&bad_wav).unwrap_err().to_string();
    assert!(
        e.contains("bad.wav") && e.contains("not a readable WAV"),
        "{e}"
    );
    let not_media = dir.path().join("notes.mp4");
    std::fs::write(&not_media, b"these are not the bytes of a movie").unwrap();
    let e = decode(&not_media).unwrap_err().to_string();
    assert!(
        e.contains("notes.mp4") && e.contains("not a media file"),
        "{e}"
    );
    let missing = decode(&dir.path().join("missing.wav"))
        .unwrap_err()
        .to_string();
    assert!(missing.contains("no such file"), "{missing}");
    let e = decode(&fixture("audio/clicks48000_opus.ogg"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("clicks48000_opus.ogg")
            && e.contains("codec is not supported")
            && e.contains("WAV"),
        "{e}"
    );
    // A truncated movie.
    let bytes = std::fs::read(fixture("audio/clicks48000.mp4")).unwrap();
    let cut = dir.path().join("cut.mp4");
    std::fs::write(&cut, &bytes[..bytes.len() / 3]).unwrap();
    let _ = decode(&cut); // an error or a shorter track, never a panic
}

#[test]
fn silence_and_clipping_are_reported() {
    let dir = tempfile::tempdir().unwrap();
    let silent = dir.path().join("silent.wav");
    ricochet::audio::synth::write_wav(&silent, &vec![0.0; 44100], 44100).unwrap();
    let t = decode(&silent).unwrap();
    assert!(t.is_silent() && t.warnings.iter().any(|w| w.contains("silent")));
    let mut s = bouncing_ball(44100, 0.9, 8, 20.0, false, 5);
    for v in s.samples.iter_mut() {
        *v = (*v * 20.0).clamp(-1.0, 1.0);
    }
    let clipped = dir.path().join("clipped.wav");
    ricochet::audio::synth::write_wav(&clipped, &s.samples, 44100).unwrap();
    let t = decode(&clipped).unwrap();
    assert!(
        t.warnings.iter().any(|w| w.contains("clipped")),
        "{:?}",
        t.warnings
    );
    // The onsets survive the clipping.
    let det = detect(&t.samples, 44100.0, &DetectorConfig::default());
    let found = rhythm(&det.impacts);
    assert_eq!(found.len(), s.impact_times.len());
    for (i, tt) in found.iter().zip(&s.impact_times) {
        assert!((i.time_s - tt).abs() < 1e-3);
    }
}

#[test]
fn a_video_without_sound_and_a_silent_track() {
    let real = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/real");
    let no_audio = real.join("tracker_balltoss_noBounce.mp4");
    let e = decode(&no_audio).unwrap_err().to_string();
    assert!(e.contains("no audio stream"), "{e}");
    let silent = real.join("tennisball_toss_noBounce_divita.mp4");
    let t = decode(&silent).unwrap();
    assert_eq!((t.sample_rate, t.channels), (48000, 2));
    assert!(t.is_silent());
}

#[test]
fn detection_on_degenerate_buffers_is_empty_not_a_panic() {
    for x in [vec![], vec![0.0f32], vec![0.0f32; 1000], vec![1.0f32; 5000]] {
        let det = detect(&x, 44100.0, &DetectorConfig::default());
        assert!(det.impacts.is_empty());
    }
    assert!(detect(&[0.1, 0.2], 0.0, &DetectorConfig::default())
        .impacts
        .is_empty());
}
