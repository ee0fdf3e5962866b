//! The real-clip harness (issue 12): every recording listed in `tests/real/clips.toml` (or the
//! manifest `RICOCHET_CLIPS` names) that is present is analysed as a user would, and the table of
//! what ricochet made of each is printed (`scripts/real-clips` shows it). Each present clip must
//! meet what its entry expects, or, for an entry with `known_miss`, still miss it.
#![cfg(feature = "video")]

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

#[derive(Debug, serde::Deserialize)]
struct Manifest {
    clip: Vec<Clip>,
}

#[derive(Debug, serde::Deserialize)]
struct Clip {
    path: PathBuf,
    #[serde(default)]
    note: String,
    #[serde(default)]
    args: Vec<String>,
    #[serde(default)]
    sound_only: bool,
    outcome: Option<String>,
    impacts: Option<usize>,
    r: Option<[f64; 2]>,
    error: Option<String>,
    known_miss: Option<String>,
}

/// What one run gave.
#[derive(Debug, Default)]
struct Reading {
    outcome: String,
    r: Option<f64>,
    ci: Option<[f64; 2]>,
    alpha_deg: Option<f64>,
    impacts: Option<usize>,
    tracked: Option<String>,
    message: String,
}

fn manifest_path() -> PathBuf {
    std::env::var_os("RICOCHET_CLIPS")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/real/clips.toml"))
}

/// The binary to run: `RICOCHET_BIN` (another build, for a before/after table), else this one.
fn binary() -> PathBuf {
    std::env::var_os("RICOCHET_BIN")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_ricochet")))
}

/// `ricochet COMMAND CLIP ARGS --out` a temporary folder.
fn run(command: &str, clip: &Path, args: &[String]) -> (std::process::Output, tempfile::TempDir) {
    let out = tempfile::tempdir().unwrap();
    let o = Command::new(binary())
        .arg(command)
        .arg(clip)
        .args(args)
        .arg("--out")
        .arg(out.path())
        .output()
        .unwrap();
    (o, out)
}

fn read_analysis(clip: &Path, args: &[String]) -> Reading {
    let (o, out) = run("analyze", clip, args);
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    let message = stderr
        .lines()
        .find(|l| l.starts_with("error:"))
        .unwrap_or("")
        .to_string();
    let Ok(text) = std::fs::read_to_string(out.path().join("summary.json")) else {
        return Reading {
            outcome: "error".into(),
            message,
            ..Reading::default()
        };
    };
    let s: Value = serde_json::from_str(&text).unwrap();
    let pair = |v: &Value| Some([v[0].as_f64()?, v[1].as_f64()?]);
    Reading {
        outcome: s["verdict"]["status"].as_str().unwrap_or("?").to_string(),
        r: s["restitution"].as_f64(),
        ci: pair(&s["restitution_ci95"]),
        alpha_deg: s["alpha_deg"].as_f64(),
        impacts: s["impacts"].as_array().map(Vec::len),
        tracked: Some(format!(
            "{}/{}",
            s["input"]["track"]["tracked"], s["input"]["track"]["frames"]
        )),
        message,
    }
}

fn read_sound(clip: &Path, args: &[String]) -> Reading {
    let (o, out) = run("impacts", clip, args);
    if !o.status.success() {
        return Reading {
            outcome: "error".into(),
            message: String::from_utf8_lossy(&o.stderr)
                .lines()
                .next()
                .unwrap_or("")
                .into(),
            ..Reading::default()
        };
    }
    let csv = std::fs::read_to_string(out.path().join("impacts.csv")).unwrap();
    let times: Vec<f64> = csv
        .lines()
        .skip(1)
        .filter(|l| l.split(',').nth(3) == Some("true"))
        .filter_map(|l| l.split(',').next()?.parse().ok())
        .collect();
    let acoustic = ricochet::audio::restitution::acoustic_restitution(&times);
    Reading {
        outcome: "ok".into(),
        r: acoustic.as_ref().map(|a| a.r),
        ci: acoustic.map(|a| [a.r - 1.96 * a.r_std, a.r + 1.96 * a.r_std]),
        impacts: Some(times.len()),
        ..Reading::default()
    }
}

/// Where `reading` falls short of `clip`'s expectations (empty: it meets them).
fn shortfalls(clip: &Clip, reading: &Reading) -> Vec<String> {
    let mut out = Vec::new();
    if let Some(o) = &clip.outcome {
        if &reading.outcome != o {
            out.push(format!("outcome {} (expected {o})", reading.outcome));
        }
    }
    if let Some(n) = clip.impacts {
        if reading.impacts != Some(n) {
            out.push(format!(
                "{} impacts (expected {n})",
                cell(reading.impacts.map(|n| n as f64), 0)
            ));
        }
    }
    if let Some([lo, hi]) = clip.r {
        if !reading.r.is_some_and(|r| (lo..=hi).contains(&r)) {
            out.push(format!("r {} (expected {lo}–{hi})", cell(reading.r, 4)));
        }
    }
    if let Some(e) = &clip.error {
        if !reading.message.contains(e.as_str()) {
            out.push(format!(
                "error {:?} (expected one saying {e:?})",
                reading.message
            ));
        }
    }
    out
}

fn cell(v: Option<f64>, digits: usize) -> String {
    v.map_or("–".into(), |x| format!("{x:.digits$}"))
}

#[test]
fn every_listed_clip_that_is_present_reads_as_expected() {
    let path = manifest_path();
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let manifest: Manifest =
        toml::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let base = path.parent().unwrap_or(Path::new("."));
    let mut table = vec![
        "| clip | outcome | r̂ [95 % CI] | α̂ (°) | impacts | tracked | as expected |".to_string(),
        "|---|---|---|---|---|---|---|".to_string(),
    ];
    let mut failures = Vec::new();
    for clip in &manifest.clip {
        let file = base.join(&clip.path);
        let name = clip
            .path
            .file_name()
            .unwrap()
            .to_string_lossy()
            .into_owned();
        if !file.exists() {
            table.push(format!("| {name} | absent | | | | | |"));
            continue;
        }
        let reading = if clip.sound_only {
            read_sound(&file, &clip.args)
        } else {
            read_analysis(&file, &clip.args)
        };
        let short = shortfalls(clip, &reading);
        let verdict = match (&clip.known_miss, short.is_empty()) {
            (None, true) => "yes".to_string(),
            (None, false) => {
                failures.push(format!("{name}: {}", short.join("; ")));
                format!("**no**: {}", short.join("; "))
            }
            (Some(_), false) => format!("known miss: {}", short.join("; ")),
            (Some(why), true) => {
                failures.push(format!("{name}: now meets what its known miss ({why}) said it could not: update the manifest"));
                "met (update the manifest)".to_string()
            }
        };
        let r = match (reading.r, reading.ci) {
            (Some(r), Some([lo, hi])) => format!("{r:.4} [{lo:.4}, {hi:.4}]"),
            (Some(r), None) => format!("{r:.4}"),
            _ => "–".into(),
        };
        table.push(format!(
            "| {name} ({}) | {} | {r} | {} | {} | {} | {verdict} |",
            clip.note,
            reading.outcome,
            cell(reading.alpha_deg, 2),
            reading.impacts.map_or("–".into(), |n| n.to_string()),
            reading.tracked.clone().unwrap_or_else(|| "–".into()),
        ));
    }
    println!("{}", table.join("\n"));
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
