//! The media layer against ffmpeg as the oracle (feature `video`): the picture the right way up
//! for every display matrix, and every container's frame times and sound (issue 11).
//!
//! The variants of the 8° plate fixture are made here with ffmpeg (scripts/setup installs it):
//! `-c copy` with a `rotate` tag keeps the coded stream bit for bit; a mirrored matrix is written
//! into the track header by [`mirrored_copy`]; the containers re-encode it.
#![cfg(feature = "video")]

use serde_json::Value;
use std::path::{Path, PathBuf};

use crate::video::{
    assert_frames_match_ffmpeg, assert_frames_match_ffmpeg_with, ffprobe_frame_times,
};

fn plate() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/analyze/plate8_60fps_1080p.mp4")
}

/// r̂ and α̂ of a rotated or re-muxed copy agree with the original's within these (issue 11).
const R_AGREE: f64 = 0.002;
const ALPHA_AGREE_DEG: f64 = 0.1;

/// `ffmpeg -v error -nostdin -y ARGS`, which must succeed.
pub(crate) fn ffmpeg(args: &[&str]) {
    let out = std::process::Command::new("ffmpeg")
        .args(["-v", "error", "-nostdin", "-y"])
        .args(args)
        .output()
        .expect("ffmpeg (scripts/setup installs it)");
    assert!(
        out.status.success(),
        "ffmpeg {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The plate fixture with a display rotation tag of `deg` (the stream copied).
fn rotated_copy(dir: &Path, deg: u32) -> PathBuf {
    let out = dir.join(format!("plate_rot{deg}.mp4"));
    let tag = format!("rotate={deg}");
    ffmpeg(&[
        "-i",
        plate().to_str().unwrap(),
        "-map",
        "0",
        "-c",
        "copy",
        "-metadata:s:v:0",
        &tag,
        out.to_str().unwrap(),
    ]);
    out
}

/// The plate fixture with its video track header's matrix set to a left–right mirror
/// (a = −1, d = 1, x = width), as a front camera's clip may say.
fn mirrored_copy(dir: &Path) -> PathBuf {
    let mut bytes = std::fs::read(plate()).unwrap();
    let mut patched = 0;
    let mut at = 0;
    while let Some(k) = bytes[at..].windows(4).position(|w| w == b"tkhd") {
        let body = at + k + 4;
        let version = bytes[body];
        let matrix = body + if version == 1 { 52 } else { 40 };
        let width = u32::from_be_bytes(bytes[matrix + 36..matrix + 40].try_into().unwrap());
        if width != 0 {
            // 16.16 fixed point a, b, u, c, d, v, x, y and w in 2.30.
            let m: [i32; 9] = [-0x10000, 0, 0, 0, 0x10000, 0, width as i32, 0, 0x4000_0000];
            for (i, v) in m.iter().enumerate() {
                bytes[matrix + 4 * i..matrix + 4 * i + 4].copy_from_slice(&v.to_be_bytes());
            }
            patched += 1;
        }
        at = body;
    }
    assert_eq!(patched, 1, "one video track header");
    let out = dir.join("plate_mirrored.mp4");
    std::fs::write(&out, bytes).unwrap();
    out
}

fn analyze(video: &Path, out: &Path) -> (Value, String) {
    analyze_with(video, out, &[])
}

fn analyze_with(video: &Path, out: &Path, extra: &[&str]) -> (Value, String) {
    let mut args = vec![video.as_os_str()];
    args.extend(extra.iter().map(std::ffi::OsStr::new));
    crate::analyze::run_analyze_into(&args, out)
}

/// Where each accepted impact's time came from ("audio" or "video").
fn impact_sources(summary: &Value) -> Vec<&str> {
    summary["impacts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i["source"].as_str().unwrap())
        .collect()
}

fn f(v: &Value, key: &str) -> f64 {
    v[key].as_f64().unwrap_or_else(|| panic!("{key} in {v}"))
}

fn impact_times(s: &Value) -> Vec<f64> {
    s["impacts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i["time_s"].as_f64().unwrap())
        .collect()
}

#[test]
fn every_display_matrix_is_shown_as_ffmpeg_shows_it_and_analysed_as_the_original() {
    let dir = tempfile::tempdir().unwrap();
    let (base, _) = analyze(&plate(), &dir.path().join("base"));
    let (r0, a0) = (f(&base, "restitution"), f(&base, "alpha_deg"));
    for deg in [90, 180, 270] {
        let clip = rotated_copy(dir.path(), deg);
        // The oracle: ffmpeg's own rendering (it applies quarter turns right).
        assert_frames_match_ffmpeg(&clip, 12);
        let (s, stderr) = analyze(&clip, &dir.path().join(format!("rot{deg}")));
        let (r, a) = (f(&s, "restitution"), f(&s, "alpha_deg"));
        assert!((r - r0).abs() < R_AGREE, "rotate={deg}: r̂ {r} vs {r0}");
        assert!(
            (a - a0).abs() < ALPHA_AGREE_DEG,
            "rotate={deg}: α̂ {a}° vs {a0}°"
        );
        // The clip shows the ball falling sideways or up: said, and turned for the analysis.
        assert!(
            stderr.contains("the ball falls toward"),
            "rotate={deg}: {stderr}"
        );
        let v = &s["input"]["video"];
        assert_eq!(v["stored_width"].as_u64(), Some(1920));
        let turned = deg != 180;
        assert_eq!(
            v["width"].as_u64(),
            Some(if turned { 1080 } else { 1920 }),
            "{deg}"
        );
    }
    // A mirror: FFmpeg 5.1's player ignores it (it shows a half turn), so the oracle is the
    // original rendered with an explicit left–right flip, which is what the matrix means.
    let clip = mirrored_copy(dir.path());
    let rec = ricochet::video::Recording::open(&clip).unwrap();
    assert!(rec.info.mirrored);
    let oracle = crate::video::ffmpeg_frames_bgr(&plate(), 12, Some("hflip"));
    let mut r = rec.frames().unwrap();
    for (k, want) in oracle.iter().enumerate() {
        let mut fr = r.next_frame().unwrap().unwrap();
        let got = fr.bgr();
        let mad = got
            .iter()
            .zip(want)
            .map(|(a, b)| a.abs_diff(*b) as f64)
            .sum::<f64>()
            / got.len() as f64;
        assert!(mad < 1.0, "mirrored frame {k}: {mad} levels");
    }
    // The mirrored scene's surface slopes the other way: α̂ changes sign, r̂ stays.
    let (s, _) = analyze(&clip, &dir.path().join("mirror"));
    let (r, a) = (f(&s, "restitution"), f(&s, "alpha_deg"));
    assert!((r - r0).abs() < R_AGREE, "mirrored: r̂ {r} vs {r0}");
    assert!(
        (a + a0).abs() < ALPHA_AGREE_DEG,
        "mirrored: α̂ {a}° vs −{a0}°"
    );
    assert!(s["input"]["video"]["mirrored"].as_bool().unwrap());
    // And no tag at all is the identity.
    assert_frames_match_ffmpeg_with(&plate(), 3, None);
}

#[test]
fn every_container_gives_the_same_times_sound_and_estimates() {
    let dir = tempfile::tempdir().unwrap();
    let src = plate();
    let s = src.to_str().unwrap();
    let (base, _) = analyze(&src, &dir.path().join("base"));
    let base_times = ffprobe_frame_times(&src);
    let base_impacts = impact_times(&base);
    let r0 = f(&base, "restitution");
    // (file, ffmpeg arguments, frame-time tolerance, whether its sound keeps the MP4's timing).
    let variants: [(&str, &[&str], f64); 7] = [
        ("plate.mov", &["-c", "copy"], 1e-6),
        ("plate.mkv", &["-c", "copy"], 1e-3),
        (
            "plate.webm",
            &[
                "-c:v",
                "libvpx-vp9",
                "-deadline",
                "realtime",
                "-cpu-used",
                "8",
                "-crf",
                "20",
                "-b:v",
                "0",
                "-c:a",
                "libopus",
            ],
            1e-3,
        ),
        (
            "plate_mjpeg_pcm.avi",
            &["-c:v", "mjpeg", "-q:v", "3", "-c:a", "pcm_s16le"],
            1e-6,
        ),
        ("plate_h264_aac.avi", &["-c", "copy"], 1e-6),
        (
            "plate_mpeg4_mp3.avi",
            &[
                "-c:v",
                "mpeg4",
                "-q:v",
                "2",
                "-c:a",
                "libmp3lame",
                "-b:a",
                "192k",
            ],
            1e-6,
        ),
        ("plate.ts", &["-c", "copy"], 1e-4),
    ];
    for (name, args, time_tol) in variants {
        let out = dir.path().join(name);
        let mut a: Vec<&str> = vec!["-i", s];
        a.extend_from_slice(args);
        a.push(out.to_str().unwrap());
        ffmpeg(&a);
        let rec = ricochet::video::Recording::open(&out).unwrap();
        assert!(rec.audio.is_some(), "{name}: no sound stream found");
        let mut reader = rec.frames().unwrap();
        let mut times = Vec::new();
        while reader.skip_frame().unwrap() {
            times.push(reader.last_time_s().unwrap());
        }
        // The oracle of the times is ffprobe on the same file (a re-encode into a constant-rate
        // AVI may move frames: ffmpeg places the MPEG-4 copy's second frame at 3/60 s).
        // ricochet's times start at the first frame.
        let mut oracle = ffprobe_frame_times(&out);
        let first = oracle
            .iter()
            .copied()
            .find(|t| t.is_finite())
            .unwrap_or(0.0);
        oracle.iter_mut().for_each(|t| *t -= first);
        assert_eq!(times.len(), oracle.len(), "{name}: frames");
        assert_eq!(times.len(), base_times.len(), "{name}: frames");
        let worst = times
            .iter()
            .zip(&oracle)
            .filter(|(_, b)| b.is_finite())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            worst <= time_tol + 1e-6,
            "{name}: frame times {worst} s from ffprobe's"
        );
        let (summary, stderr) = analyze(&out, &dir.path().join(format!("{name}.out")));
        if name == "plate_mpeg4_mp3.avi" {
            // Said, but not compared with the MP4: ffmpeg's MPEG-4 encode into AVI moves every
            // frame after the first by 2/60 s (ffprobe agrees, above), and LAME's MP3 delay
            // (1105 samples, 23.0 ms) is unstated: the track measures −10.3 ms = 23.0 − 33.3.
            assert!(stderr.contains("states no mp3"), "{stderr}");
            continue;
        }
        // Sound placed off the picture by the file: AVI states no AAC encoder delay (FFmpeg's
        // priming, 1024 samples, is heard as sound and the impacts come 21.3 ms late); ffmpeg
        // 5.1's WebM puts the Opus sound 7.0 ms early (its stream starts at −7 ms, the video at
        // +7 ms, the pre-skip is 6.5 ms: r̂ 0.799 for 0.752 as it stands). The track measures
        // each offset and the analysis removes it; `--sync none` keeps it and says so.
        let off_sync = [
            ("plate_h264_aac.avi", 1024.0 / 48000.0),
            ("plate.webm", -0.007),
        ];
        if let Some(&(_, expected)) = off_sync.iter().find(|(n, _)| *n == name) {
            let offset = f(&summary["audio_video_offset"], "estimate_s");
            assert!(
                (offset - expected).abs() < 1e-3,
                "{name}: offset {offset} s"
            );
            let applied = f(&summary["audio_video_offset"], "applied_s");
            assert_eq!(applied, offset, "{name}: applied {applied} s");
            let (_, kept) = analyze_with(
                &out,
                &dir.path().join(format!("{name}.kept")),
                &["--sync", "none"],
            );
            assert!(kept.contains("the sounds come"), "{name}: {kept}");
        }
        if name == "plate_h264_aac.avi" {
            assert!(stderr.contains("states no aac"), "{name}: {stderr}");
        }
        let impacts = impact_times(&summary);
        assert_eq!(
            impacts.len(),
            base_impacts.len(),
            "{name}: impacts; {stderr}"
        );
        let sources = impact_sources(&summary);
        assert!(sources.iter().all(|s| *s == "audio"), "{name}: {sources:?}");
        let worst = impacts
            .iter()
            .zip(&base_impacts)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        // The floor, 0.1 ms, wherever the container can state it: Matroska's clock
        // counts milliseconds, so the offset between its sound and its picture is stored to
        // 1 ms (measured: 0.333 ms, the AAC priming of 21.333 ms stored as 21).
        let impact_tol = if time_tol >= 1e-3 { 1e-3 } else { 1e-4 };
        assert!(
            worst < impact_tol,
            "{name}: impacts {:.3} ms from the MP4's; {stderr}",
            worst * 1e3
        );
        let r = f(&summary, "restitution");
        assert!((r - r0).abs() < R_AGREE, "{name}: r̂ {r} vs {r0}");
    }
}

#[test]
fn a_sound_stream_that_cannot_be_decoded_is_said_and_the_track_gives_the_impacts() {
    // The plate fixture in MPEG-TS with every byte of its AAC stream's packets scrambled after
    // their TS headers: the stream is there, nothing in it decodes.
    let dir = tempfile::tempdir().unwrap();
    let ts = dir.path().join("plate.ts");
    ffmpeg(&[
        "-i",
        plate().to_str().unwrap(),
        "-map",
        "0",
        "-c",
        "copy",
        ts.to_str().unwrap(),
    ]);
    let mut bytes = std::fs::read(&ts).unwrap();
    // ffmpeg's MPEG-TS muxer gives the second stream PID 0x101.
    let mut scrambled = 0;
    for packet in bytes.chunks_exact_mut(188) {
        let pid = ((packet[1] as u16 & 0x1f) << 8) | packet[2] as u16;
        if packet[0] == 0x47 && pid == 0x101 {
            for b in &mut packet[4..] {
                *b = b.wrapping_mul(37).wrapping_add(11);
            }
            scrambled += 1;
        }
    }
    assert!(scrambled > 100, "{scrambled} audio packets");
    let bad = dir.path().join("plate_bad_sound.ts");
    std::fs::write(&bad, bytes).unwrap();
    let (s, stderr) = analyze(&bad, &dir.path().join("out"));
    assert!(
        stderr.contains("the video's sound cannot be used"),
        "{stderr}"
    );
    let sources = impact_sources(&s);
    assert!(
        sources.len() >= 2 && sources.iter().all(|s| *s == "video"),
        "{sources:?}"
    );
    // The truth is r = 0.75 (fixtures/analyze/plate8_60fps_1080p.impacts.csv); from the track
    // alone the issue-5 floor for impacts from the track is 0.03.
    let r = f(&s, "restitution");
    assert!((r - 0.75).abs() < 0.03, "r̂ {r}");
}

#[test]
fn a_file_that_grows_while_it_is_read_is_read_without_a_panic() {
    // A recording still being copied: the faststart fixture (index first) opened when 90 % of it
    // is there, the rest appended after the first frame is read. Whatever libav makes of the
    // new bytes, the frames come in time order, no more than the index lists.
    let whole =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/video/va_30fps_360p_faststart.mp4");
    let bytes = std::fs::read(&whole).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let growing = dir.path().join("growing.mp4");
    std::fs::write(&growing, &bytes[..bytes.len() * 9 / 10]).unwrap();
    let rec = ricochet::video::Recording::open(&growing).unwrap();
    let listed = rec.info.frame_count;
    assert_eq!(listed, 60);
    let mut r = rec.frames().unwrap();
    let mut times = Vec::new();
    assert!(r.skip_frame().unwrap());
    times.push(r.last_time_s().unwrap());
    {
        use std::io::Write;
        let mut f = std::fs::OpenOptions::new()
            .append(true)
            .open(&growing)
            .unwrap();
        f.write_all(&bytes[bytes.len() * 9 / 10..]).unwrap();
    }
    while let Ok(true) = r.skip_frame() {
        times.push(r.last_time_s().unwrap());
    }
    assert!(times.len() <= listed, "{} frames", times.len());
    assert!(times.windows(2).all(|w| w[1] > w[0]), "{times:?}");
    // Opened again once it is whole: every frame.
    let mut r = ricochet::video::Recording::open(&growing)
        .unwrap()
        .frames()
        .unwrap();
    let mut n = 0;
    while r.skip_frame().unwrap() {
        n += 1;
    }
    assert_eq!(n, 60);
}

#[test]
fn a_millisecond_clock_is_put_back_on_the_frames_grid() {
    // Matroska times frames in whole milliseconds: the 60 fps toss render remuxed into it (its
    // picture copied bit for bit) had its frames up to 0.5 ms off, and the jitter, 0.4 px at
    // the ball's speed, was read as air drag: k̂ 0.033 /m (the MP4 shows none), r̂ 0.8047 for the
    // MP4's 0.8001. The times are put back on the frames' regular grid.
    let dir = tempfile::tempdir().unwrap();
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/phone/toss_60fps_720p.mp4");
    let mkv = dir.path().join("toss.mkv");
    let (s, m) = (src.to_str().unwrap(), mkv.to_str().unwrap());
    ffmpeg(&["-i", s, "-c:v", "copy", "-c:a", "libopus", "-b:a", "96k", m]);
    let (base, _) = analyze(&src, &dir.path().join("base"));
    let (summary, stderr) = analyze(&mkv, &dir.path().join("mkv"));
    let timestamps = summary["input"]["video"]["timestamps"].as_str().unwrap();
    assert!(timestamps.contains("regular grid"), "{timestamps}");
    // Each frame's time against the MP4's, on a 1/15360 s clock, from the same first frame.
    let times = |dir: &Path| -> Vec<f64> {
        let mut rdr = csv::Reader::from_path(dir.join("track.csv")).unwrap();
        rdr.records()
            .map(|r| r.unwrap()[0].parse().unwrap())
            .collect()
    };
    let (ours, theirs) = (
        times(&dir.path().join("mkv")),
        times(&dir.path().join("base")),
    );
    assert_eq!(ours.len(), theirs.len());
    let worst = ours
        .iter()
        .zip(&theirs)
        .map(|(a, b)| (a - ours[0] - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.05e-3, "frame times {worst} s off the MP4's");
    assert!(
        stderr.contains("no measurable air drag"),
        "the drag: {}",
        summary["drag"]
    );
    let (r, r0) = (f(&summary, "restitution"), f(&base, "restitution"));
    assert!((r - r0).abs() < R_AGREE, "r̂ {r} vs the MP4's {r0}");
}

#[test]
fn a_file_or_folder_whose_name_is_not_utf8_is_read_and_a_render_into_one_is_refused() {
    use std::os::unix::ffi::OsStrExt;
    // Latin-1 "é" (0xE9) alone is no UTF-8: an old camera's or card's file name.
    let dir = tempfile::tempdir().unwrap();
    let odd = dir
        .path()
        .join(std::ffi::OsStr::from_bytes(b"plat\xe9.mp4"));
    std::fs::copy(plate(), &odd).unwrap();
    let (s, _) = analyze(&odd, &dir.path().join("out_odd"));
    let (original, _) = analyze(&plate(), &dir.path().join("out"));
    // The same recording, read the same way, sound included.
    assert_eq!(s["restitution"], original["restitution"]);
    assert_eq!(impact_sources(&s), impact_sources(&original));
    assert_eq!(impact_times(&s), impact_times(&original));
    // libav's writer is handed a UTF-8 path by ffmpeg-next: a folder that is not is said.
    let folder = dir.path().join(std::ffi::OsStr::from_bytes(b"d\xe9"));
    std::fs::create_dir(&folder).unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_ricochet"))
        .args(["render", "--fps", "30", "--size", "64x48", "--out"])
        .arg(folder.join("o.mp4"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("UTF-8") && !stderr.contains("panicked"),
        "{stderr}"
    );
}
