//! Experiment folders: every folder under a root that holds a recording is an experiment; each
//! recording is analysed as `ricochet analyze` does, into its own folder of the output
//! directory, and one failure never stops the batch.
//!
//! Settings: `ricochet.toml` at the root (defaults) and `experiment.toml` in an experiment's
//! folder (its own settings, a label, free-form tags). Unknown keys and wrong types are errors
//! that name the file, the line and the key.
//!
//! Resumable: each finished recording leaves `record.json` (what was analysed, with a
//! fingerprint of its inputs and settings, and the result or the failure). A recording whose
//! fingerprint is unchanged and whose analysis succeeded is skipped.
//!
//! Shardable: the recordings are sorted by path and recording k (from 0) belongs to shard
//! (k mod N) + 1 of N, so `--shard I/N` on N machines covers the tree exactly once and the
//! shards' outputs merge into one directory (each recording writes only its own folder).

pub mod slurm;

use crate::error::{Error, Result};
use crate::pipeline::{AnalyzeOptions, Eps, Sync};
use serde::Deserialize;
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The file an experiment's folder may hold.
pub const EXPERIMENT_FILE: &str = "experiment.toml";
/// The file the root may hold.
pub const ROOT_FILE: &str = "ricochet.toml";
/// The per-recording record in the output directory.
pub const RECORD_FILE: &str = "record.json";

/// The list of a batch's recordings in its output directory, so that the report can name those
/// without a record (a task cancelled or killed before they finished) instead of leaving them out.
pub const MANIFEST_FILE: &str = "batch.json";

/// Extensions of the recordings looked for (case-insensitive).
pub const VIDEO_EXTENSIONS: [&str; 5] = ["mp4", "mov", "m4v", "avi", "mkv"];

/// A number or a word (`eps = 0.05` or `eps = "auto"`).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(untagged)]
enum NumOrWord {
    Num(f64),
    Word(String),
}

impl NumOrWord {
    fn text(&self) -> String {
        match self {
            NumOrWord::Num(x) => format!("{x}"),
            NumOrWord::Word(w) => w.clone(),
        }
    }
}

/// The analysis settings either file may set.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct Defaults {
    ball: Option<String>,
    ball_mass_kg: Option<f64>,
    drag: Option<NumOrWord>,
    ball_diameter_m: Option<f64>,
    ball_color: Option<String>,
    known_alpha_deg: Option<f64>,
    eps: Option<NumOrWord>,
    scheme: Option<String>,
    impacts: Option<String>,
    sync: Option<NumOrWord>,
    gravity: Option<String>,
}

/// `experiment.toml`: the settings, plus what only an experiment has.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct ExperimentFile {
    ball: Option<String>,
    ball_mass_kg: Option<f64>,
    drag: Option<NumOrWord>,
    ball_diameter_m: Option<f64>,
    ball_color: Option<String>,
    known_alpha_deg: Option<f64>,
    eps: Option<NumOrWord>,
    scheme: Option<String>,
    impacts: Option<String>,
    sync: Option<NumOrWord>,
    gravity: Option<String>,
    /// A separate sound file, relative to the experiment's folder.
    audio: Option<String>,
    label: Option<String>,
    #[serde(default)]
    tags: BTreeMap<String, toml::Value>,
}

impl ExperimentFile {
    fn settings(&self) -> Defaults {
        Defaults {
            ball: self.ball.clone(),
            ball_mass_kg: self.ball_mass_kg,
            drag: self.drag.clone(),
            ball_diameter_m: self.ball_diameter_m,
            ball_color: self.ball_color.clone(),
            known_alpha_deg: self.known_alpha_deg,
            eps: self.eps.clone(),
            scheme: self.scheme.clone(),
            impacts: self.impacts.clone(),
            sync: self.sync.clone(),
            gravity: self.gravity.clone(),
        }
    }
}

impl Defaults {
    /// `self` with `over`'s keys where it sets them.
    fn overlaid(&self, over: &Defaults) -> Defaults {
        Defaults {
            ball: over.ball.clone().or(self.ball.clone()),
            ball_mass_kg: over.ball_mass_kg.or(self.ball_mass_kg),
            drag: over.drag.clone().or(self.drag.clone()),
            ball_diameter_m: over.ball_diameter_m.or(self.ball_diameter_m),
            ball_color: over.ball_color.clone().or(self.ball_color.clone()),
            known_alpha_deg: over.known_alpha_deg.or(self.known_alpha_deg),
            eps: over.eps.clone().or(self.eps.clone()),
            scheme: over.scheme.clone().or(self.scheme.clone()),
            impacts: over.impacts.clone().or(self.impacts.clone()),
            sync: over.sync.clone().or(self.sync.clone()),
            gravity: over.gravity.clone().or(self.gravity.clone()),
        }
    }

    /// The analysis options (defaults as `ricochet analyze`'s), checked.
    fn options(&self, file: &Path) -> Result<AnalyzeOptions> {
        let bad = |key: &str, e: Error| Error::Config {
            path: file.display().to_string(),
            message: format!("{key}: {e}"),
        };
        let mut o = AnalyzeOptions::default();
        (o.ball_diameter_m, o.ball) = crate::drag::ball_settings(
            self.ball.as_deref(),
            self.ball_diameter_m,
            self.ball_mass_kg,
        )
        .map_err(|e| bad("ball", e))?;
        if let Some(d) = &self.drag {
            o.drag = d.text().parse().map_err(|e| bad("drag", e))?;
        }
        if let Some(a) = self.known_alpha_deg {
            if !(a.is_finite() && a.abs() < 90.0) {
                return Err(bad(
                    "known_alpha_deg",
                    Error::invalid("known_alpha_deg", a, "an angle in degrees, |α| < 90"),
                ));
            }
            o.known_alpha_rad = Some(a.to_radians());
        }
        if let Some(e) = &self.eps {
            o.eps = e.text().parse().map_err(|e| bad("eps", e))?;
            if let Eps::Fixed(x) = o.eps {
                crate::observer::ObserverConfig::new(x, o.scheme).map_err(|e| bad("eps", e))?;
            }
        }
        if let Some(s) = &self.scheme {
            o.scheme = s.parse().map_err(|e| bad("scheme", e))?;
        }
        if let Some(s) = &self.impacts {
            o.impacts = s.parse().map_err(|e| bad("impacts", e))?;
        }
        if let Some(s) = &self.sync {
            o.sync = s.text().parse::<Sync>().map_err(|e| bad("sync", e))?;
        }
        if let Some(s) = &self.gravity {
            o.gravity = s.parse().map_err(|e| bad("gravity", e))?;
        }
        if let Some(c) = &self.ball_color {
            crate::track::parse_ball_color(c).map_err(|e| bad("ball_color", e))?;
        }
        Ok(o)
    }
}

fn read_toml<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::Config {
        path: path.display().to_string(),
        message: format!("cannot read: {e}"),
    })?;
    // toml's message names the line, the column and the key.
    toml::from_str(&text).map_err(|e| Error::Config {
        path: path.display().to_string(),
        message: e.to_string().trim_end().replace('\n', " "),
    })
}

/// One recording of the tree, ready to analyse.
#[derive(Debug, Clone)]
pub struct Experiment {
    /// The recording's path relative to the root, with `/` separators: its name in the tables.
    pub rel: String,
    pub video: PathBuf,
    pub audio: Option<PathBuf>,
    pub label: String,
    pub tags: BTreeMap<String, Value>,
    pub options: AnalyzeOptions,
    pub ball_color: Option<String>,
    /// Where its outputs go, relative to the output directory: `rel` without its extension.
    pub out_rel: PathBuf,
}

/// A recording, or why its settings cannot be used.
#[derive(Debug)]
pub struct Entry {
    pub rel: String,
    pub video: PathBuf,
    pub out_rel: PathBuf,
    pub experiment: std::result::Result<Experiment, String>,
}

fn is_video(p: &Path) -> bool {
    p.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .is_some_and(|e| VIDEO_EXTENSIONS.contains(&e.as_str()))
}

fn rel_string(rel: &Path) -> String {
    rel.components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join("/")
}

fn toml_to_json(v: &toml::Value) -> Value {
    match v {
        toml::Value::String(s) => json!(s),
        toml::Value::Integer(i) => json!(i),
        toml::Value::Float(f) => json!(f),
        toml::Value::Boolean(b) => json!(b),
        toml::Value::Datetime(d) => json!(d.to_string()),
        toml::Value::Array(a) => Value::Array(a.iter().map(toml_to_json).collect()),
        toml::Value::Table(t) => Value::Object(
            t.iter()
                .map(|(k, v)| (k.clone(), toml_to_json(v)))
                .collect(),
        ),
    }
}

/// Every recording under `root` (sorted by path), with its settings. `out_dir` is skipped if it
/// lies inside the root. Fails only for an unreadable root or a bad `ricochet.toml`.
pub fn discover(root: &Path, out_dir: &Path) -> Result<Vec<Entry>> {
    if !root.is_dir() {
        return Err(Error::Config {
            path: root.display().to_string(),
            message: "not a folder: give the folder that holds the experiments".into(),
        });
    }
    let root_file = root.join(ROOT_FILE);
    let defaults: Defaults = if root_file.exists() {
        read_toml(&root_file)?
    } else {
        Defaults::default()
    };
    defaults.options(&root_file)?;
    let skip = std::fs::canonicalize(out_dir).ok();
    let mut dirs = vec![root.to_path_buf()];
    let mut entries = Vec::new();
    while let Some(dir) = dirs.pop() {
        if skip
            .as_ref()
            .is_some_and(|s| std::fs::canonicalize(&dir).ok().as_ref() == Some(s))
        {
            continue;
        }
        let mut items: Vec<PathBuf> = match std::fs::read_dir(&dir) {
            Ok(rd) => rd.filter_map(|e| e.ok().map(|e| e.path())).collect(),
            Err(_) => continue,
        };
        items.sort();
        let videos: Vec<&PathBuf> = items
            .iter()
            .filter(|p| p.is_file() && is_video(p))
            .collect();
        for p in items.iter().filter(|p| p.is_dir()) {
            // Hidden folders and our own output folders are not experiments.
            let name = p
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            if !name.starts_with('.') && !name.ends_with(".ricochet") {
                dirs.push(p.clone());
            }
        }
        if videos.is_empty() {
            continue;
        }
        let exp_file = dir.join(EXPERIMENT_FILE);
        let file: std::result::Result<ExperimentFile, String> = if exp_file.exists() {
            read_toml(&exp_file).map_err(|e| e.to_string())
        } else {
            Ok(ExperimentFile::default())
        };
        for v in videos {
            let rel_path = v.strip_prefix(root).unwrap_or(v).to_path_buf();
            let rel = rel_string(&rel_path);
            let out_rel = rel_path.with_extension("");
            let experiment = file.clone().and_then(|f| {
                let settings = defaults.overlaid(&f.settings());
                let options = settings.options(&exp_file).map_err(|e| e.to_string())?;
                let audio = f.audio.as_ref().map(|a| dir.join(a));
                if let Some(a) = &audio {
                    if !a.exists() {
                        return Err(format!(
                            "{}: audio: no such file {}",
                            exp_file.display(),
                            a.display()
                        ));
                    }
                }
                Ok(Experiment {
                    rel: rel.clone(),
                    video: v.clone(),
                    audio,
                    label: f.label.clone().unwrap_or_else(|| rel.clone()),
                    tags: f
                        .tags
                        .iter()
                        .map(|(k, v)| (k.clone(), toml_to_json(v)))
                        .collect(),
                    options,
                    ball_color: settings.ball_color.clone(),
                    out_rel: out_rel.clone(),
                })
            });
            entries.push(Entry {
                rel,
                video: v.clone(),
                out_rel,
                experiment,
            });
        }
    }
    entries.sort_by(|a, b| a.rel.cmp(&b.rel));
    Ok(entries)
}

/// `I/N`: shard I (from 1) of N.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        let parsed = s.split_once('/').and_then(|(a, b)| {
            Some((
                a.trim().parse::<usize>().ok()?,
                b.trim().parse::<usize>().ok()?,
            ))
        });
        match parsed {
            Some((i, n)) if n >= 1 && (1..=n).contains(&i) => Ok(Shard { index: i, count: n }),
            _ => Err(Error::invalid(
                "shard",
                s,
                "I/N with 1 ≤ I ≤ N, e.g. 1/4 (Slurm: $((SLURM_ARRAY_TASK_ID+1))/N)",
            )),
        }
    }
}

impl Shard {
    /// Whether the k-th recording (from 0, in path order) is this shard's.
    pub fn owns(&self, k: usize) -> bool {
        k % self.count == self.index - 1
    }
}

/// A file's size and the BLAKE3 hash of its content: a re-encoded file with the same size and
/// time is analysed again, a copied or touched one with the same content is not.
fn file_stamp(p: &Path) -> Value {
    let mut hasher = blake3::Hasher::new();
    match std::fs::File::open(p).and_then(|f| hasher.update_reader(f)) {
        Ok(h) => json!({
            "bytes": h.count(),
            "blake3": h.finalize().to_hex().to_string(),
        }),
        Err(_) => Value::Null,
    }
}

/// What decides whether a recording must be analysed again: its files, its settings, the
/// experiment's label and tags, and ricochet's version.
pub fn fingerprint(e: &Experiment) -> Value {
    json!({
        "video": file_stamp(&e.video),
        "audio": e.audio.as_deref().map(file_stamp),
        "settings": serde_json::to_value(&e.options).unwrap_or(Value::Null),
        "ball_color": e.ball_color,
        "label": e.label,
        "tags": e.tags,
        "ricochet_version": env!("CARGO_PKG_VERSION"),
    })
}

/// Whether `dir` holds a successful analysis with this fingerprint.
pub fn is_done(dir: &Path, fp: &Value) -> bool {
    let Ok(text) = std::fs::read_to_string(dir.join(RECORD_FILE)) else {
        return false;
    };
    let Ok(rec) = serde_json::from_str::<Value>(&text) else {
        return false;
    };
    rec["status"] == "ok" && &rec["fingerprint"] == fp && dir.join("summary.json").exists()
}

/// For each recording under `root` in path order: whether a batch would analyse it (it has no
/// finished, unchanged, successful record in `out_dir`, or `force`). A recording whose settings
/// cannot be used is always work: the batch writes its failed record.
pub fn needs_work(entries: &[Entry], out_dir: &Path, force: bool) -> Vec<bool> {
    entries
        .iter()
        .map(|entry| {
            force
                || entry.experiment.as_ref().map_or(true, |e| {
                    !is_done(&out_dir.join(&entry.out_rel), &fingerprint(e))
                })
        })
        .collect()
}

/// Writes the batch's list of recordings ([`MANIFEST_FILE`]): each one's path and output folder.
pub fn write_manifest(out_dir: &Path, entries: &[Entry]) -> Result<()> {
    let list: Vec<Value> = entries
        .iter()
        .map(|e| json!({"path": e.rel, "out": rel_string(&e.out_rel)}))
        .collect();
    crate::report::write_atomic(&out_dir.join(MANIFEST_FILE), |w| {
        serde_json::to_writer_pretty(&mut *w, &json!({ "recordings": list }))
            .map_err(std::io::Error::other)?;
        writeln!(w)
    })
}

/// The record of one recording: what the report reads.
pub fn record(
    rel: &str,
    label: &str,
    tags: &BTreeMap<String, Value>,
    fingerprint: Value,
    result: std::result::Result<&Value, (&str, &str)>,
) -> Value {
    let mut r = json!({
        "path": rel,
        "label": label,
        "tags": tags,
        "fingerprint": fingerprint,
    });
    let m = r.as_object_mut().expect("an object");
    match result {
        Ok(s) => {
            m.insert("status".into(), json!("ok"));
            m.insert("stage".into(), Value::Null);
            m.insert("message".into(), json!(""));
            let per: Vec<f64> = s["impacts"]
                .as_array()
                .map(|a| {
                    a.iter()
                        .filter(|i| i["converged"] == true)
                        .filter_map(|i| i["r_hat"].as_f64())
                        .collect()
                })
                .unwrap_or_default();
            m.insert(
                "result".into(),
                json!({
                    "verdict": s["verdict"]["status"],
                    "restitution": s["restitution"],
                    "restitution_sd": s["restitution_sd"],
                    "restitution_ci95": s["restitution_ci95"],
                    "restitution_per_impact": per,
                    "alpha_deg": s["alpha_deg"],
                    "acoustic_restitution": s["acoustic_restitution"],
                    "terminal_speed_mps": s["drag"]["terminal_speed_mps"],
                    "drag_source": s["drag"]["source"],
                    "restitution_without_drag": s["drag"]["restitution_without_drag"],
                    "impacts": s["impacts"].as_array().map_or(0, |a| a.len()),
                    "warnings": s["warnings"].as_array().map_or(0, |a| a.len()),
                }),
            );
        }
        Err((stage, message)) => {
            m.insert("status".into(), json!("failed"));
            m.insert("stage".into(), json!(stage));
            m.insert("message".into(), json!(message));
            m.insert("result".into(), Value::Null);
        }
    }
    r
}

/// Writes `record.json` into `dir`.
pub fn write_record(dir: &Path, rec: &Value) -> Result<()> {
    crate::report::ensure_dir(dir)?;
    crate::report::write_atomic(&dir.join(RECORD_FILE), |w| {
        serde_json::to_writer_pretty(&mut *w, rec).map_err(std::io::Error::other)?;
        writeln!(w)
    })
}

/// Removes `dir`'s `record.json`, if it has one.
#[cfg(feature = "video")]
fn remove_record(dir: &Path) -> Result<()> {
    let path = dir.join(RECORD_FILE);
    match std::fs::remove_file(&path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(Error::Write {
            path: path.display().to_string(),
            source: e,
        }),
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_cover_every_recording_once() {
        for n in 1..6 {
            for k in 0..20 {
                let owners = (1..=n)
                    .filter(|&i| Shard { index: i, count: n }.owns(k))
                    .count();
                assert_eq!(owners, 1);
            }
        }
        assert!("0/2".parse::<Shard>().is_err());
        assert!("3/2".parse::<Shard>().is_err());
        assert!("a/b".parse::<Shard>().is_err());
        assert_eq!(
            "2/3".parse::<Shard>().unwrap(),
            Shard { index: 2, count: 3 }
        );
    }

    #[test]
    fn unknown_keys_and_wrong_types_name_the_file_line_and_key() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("experiment.toml");
        std::fs::write(&f, "label = \"a\"\nball_diamter_m = 0.04\n").unwrap();
        let e = read_toml::<ExperimentFile>(&f).unwrap_err().to_string();
        assert!(
            e.contains("experiment.toml") && e.contains("line 2") && e.contains("ball_diamter_m"),
            "{e}"
        );
        std::fs::write(&f, "ball_diameter_m = \"big\"\n").unwrap();
        let e = read_toml::<ExperimentFile>(&f).unwrap_err().to_string();
        assert!(e.contains("line 1") && e.contains("ball_diameter_m"), "{e}");
        // The root file takes no label or tags.
        let r = dir.path().join("ricochet.toml");
        std::fs::write(&r, "ball_diameter_m = 0.04\n[tags]\nx = 1\n").unwrap();
        let e = read_toml::<Defaults>(&r).unwrap_err().to_string();
        assert!(e.contains("tags"), "{e}");
    }

    #[test]
    fn experiment_settings_override_the_root_defaults() {
        let dir = tempfile::tempdir().unwrap();
        let root = dir.path();
        std::fs::write(
            root.join("ricochet.toml"),
            "ball_diameter_m = 0.067\nscheme = \"euler\"\n",
        )
        .unwrap();
        for (sub, toml) in [
            (
                "a",
                "label = \"steel\"\nball_diameter_m = 0.04\n[tags]\nheight_m = 0.5\n",
            ),
            ("b", ""),
        ] {
            std::fs::create_dir_all(root.join(sub)).unwrap();
            std::fs::write(root.join(sub).join("drop.mp4"), b"x").unwrap();
            if !toml.is_empty() {
                std::fs::write(root.join(sub).join("experiment.toml"), toml).unwrap();
            }
        }
        std::fs::create_dir_all(root.join("c")).unwrap();
        std::fs::write(root.join("c/drop.MOV"), b"x").unwrap();
        std::fs::write(root.join("c/experiment.toml"), "sync = \"sometimes\"\n").unwrap();
        let out = root.join("out");
        let entries = discover(root, &out).unwrap();
        let rels: Vec<&str> = entries.iter().map(|e| e.rel.as_str()).collect();
        assert_eq!(rels, ["a/drop.mp4", "b/drop.mp4", "c/drop.MOV"]);
        let a = entries[0].experiment.as_ref().unwrap();
        assert_eq!(a.label, "steel");
        assert_eq!(a.options.ball_diameter_m, 0.04);
        assert_eq!(a.options.scheme, crate::observer::Scheme::Euler);
        assert_eq!(a.tags["height_m"], json!(0.5));
        let b = entries[1].experiment.as_ref().unwrap();
        assert_eq!(b.options.ball_diameter_m, 0.067);
        let c = entries[2].experiment.as_ref().unwrap_err();
        assert!(c.contains("experiment.toml") && c.contains("sync"), "{c}");
    }
}

/// How to run a batch.
#[derive(Debug, Clone)]
pub struct BatchOptions {
    pub out_dir: PathBuf,
    pub jobs: usize,
    pub force: bool,
    pub shard: Option<Shard>,
}

/// What a batch did.
#[derive(Debug, Clone, Default)]
pub struct BatchSummary {
    /// Recordings in this shard.
    pub total: usize,
    pub analysed: Vec<String>,
    pub skipped: Vec<String>,
    /// (recording, stage, message).
    pub failed: Vec<(String, String, String)>,
}

/// Progress over a batch (the library never sees indicatif).
#[cfg(feature = "video")]
pub trait BatchProgress: std::marker::Sync {
    fn begin(&self, _total: usize) {}
    /// A recording starts; the returned reporter follows its frames.
    fn start(&self, _rel: &str) -> Box<dyn crate::video::track::Progress + Send + '_> {
        Box::new(crate::video::track::Silent)
    }
    fn done(&self, _rel: &str, _status: &str) {}
}

#[cfg(feature = "video")]
fn run_one(
    entry: &Entry,
    opts: &BatchOptions,
    progress: &dyn BatchProgress,
    summary: &std::sync::Mutex<BatchSummary>,
) {
    use crate::pipeline::recording::{analyze_to_dir, Request};
    let dir = opts.out_dir.join(&entry.out_rel);
    let note = |status: &str| progress.done(&entry.rel, status);
    let fail =
        |stage: &str, message: String, fp: Value, label: &str, tags: &BTreeMap<String, Value>| {
            let rec = record(&entry.rel, label, tags, fp, Err((stage, &message)));
            let message = match write_record(&dir, &rec) {
                Ok(()) => message,
                Err(e) => format!("{message} (and the record could not be written: {e})"),
            };
            if let Ok(mut s) = summary.lock() {
                s.failed
                    .push((entry.rel.clone(), stage.to_string(), message));
            }
            note("failed");
        };
    let e = match &entry.experiment {
        Ok(e) => e,
        Err(message) => {
            return fail(
                "settings",
                message.clone(),
                Value::Null,
                &entry.rel,
                &BTreeMap::new(),
            )
        }
    };
    let fp = fingerprint(e);
    if !opts.force && is_done(&dir, &fp) {
        if let Ok(mut s) = summary.lock() {
            s.skipped.push(entry.rel.clone());
        }
        return note("skipped (unchanged)");
    }
    let req = Request {
        video: e.video.clone(),
        audio: e.audio.clone(),
        options: e.options.clone(),
        ball_color: e.ball_color.clone(),
        out_dir: dir.clone(),
    };
    // From here until the new record is written, the folder holds no record: a run stopped in
    // between (a cancelled Slurm task, a killed process) never leaves one that looks complete.
    if let Err(err) = remove_record(&dir) {
        return fail("write", err.to_string(), fp, &e.label, &e.tags);
    }
    let mut frames = progress.start(&entry.rel);
    // One recording never takes the batch down: a panic in its analysis (a bug, to be fixed)
    // becomes its failed record, with the panic's message.
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        panic_on_request(&entry.rel);
        analyze_to_dir(&req, frames.as_mut())
    }));
    drop(frames);
    let result = match result {
        Ok(r) => r,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "no message".into());
            return fail(
                "panic",
                format!("the analysis panicked ({what}): this is a bug in ricochet; please report it with the recording"),
                fp,
                &e.label,
                &e.tags,
            );
        }
    };
    match result {
        Ok(outcome) => {
            stall_on_request(&entry.rel);
            let rec = record(&e.rel, &e.label, &e.tags, fp.clone(), Ok(&outcome.summary));
            match write_record(&dir, &rec) {
                Ok(()) => {
                    if let Ok(mut s) = summary.lock() {
                        s.analysed.push(e.rel.clone());
                    }
                    note("ok");
                }
                Err(err) => fail("write", err.to_string(), fp, &e.label, &e.tags),
            }
        }
        Err(f) => fail(f.stage, f.error.to_string(), fp, &e.label, &e.tags),
    }
}

/// The test-only hook that proves the panic boundary: `RICOCHET_TEST_PANIC_ON=<part of a path>`
/// makes the analysis of the recordings whose relative path contains it panic.
#[cfg(feature = "video")]
fn panic_on_request(rel: &str) {
    if let Some(p) = std::env::var_os("RICOCHET_TEST_PANIC_ON") {
        if !p.is_empty() && rel.contains(&*p.to_string_lossy()) {
            panic!("RICOCHET_TEST_PANIC_ON matched {rel}");
        }
    }
}

/// The test-only hook that lets a test stop a batch between an analysis and its record (a Slurm
/// task cancelled mid-run): `RICOCHET_TEST_STALL_ON=<part of a path>` makes the batch say
/// "stalling" and wait ten minutes after the outputs of the matching recordings are written and
/// before their record is.
#[cfg(feature = "video")]
fn stall_on_request(rel: &str) {
    if let Some(p) = std::env::var_os("RICOCHET_TEST_STALL_ON") {
        if !p.is_empty() && rel.contains(&*p.to_string_lossy()) {
            eprintln!("{rel}: stalling (RICOCHET_TEST_STALL_ON)");
            std::thread::sleep(std::time::Duration::from_secs(600));
        }
    }
}

/// Analyses every recording under `root` of this shard, `opts.jobs` at a time.
#[cfg(feature = "video")]
pub fn run(root: &Path, opts: &BatchOptions, progress: &dyn BatchProgress) -> Result<BatchSummary> {
    crate::report::ensure_dir(&opts.out_dir)?;
    let all = discover(root, &opts.out_dir)?;
    // A shard's run does not know whether the other shards share its output directory, so only
    // a run over the whole tree lists it (and `--slurm`, before it submits the shards).
    if opts.shard.is_none() {
        write_manifest(&opts.out_dir, &all)?;
    }
    let entries: Vec<Entry> = all
        .into_iter()
        .enumerate()
        .filter(|(k, _)| opts.shard.is_none_or(|s| s.owns(*k)))
        .map(|(_, e)| e)
        .collect();
    let summary = std::sync::Mutex::new(BatchSummary {
        total: entries.len(),
        ..BatchSummary::default()
    });
    progress.begin(entries.len());
    let next = std::sync::atomic::AtomicUsize::new(0);
    std::thread::scope(|scope| {
        for _ in 0..opts.jobs.clamp(1, entries.len().max(1)) {
            scope.spawn(|| loop {
                let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                let Some(entry) = entries.get(k) else { break };
                run_one(entry, opts, progress, &summary);
            });
        }
    });
    let mut s = summary.into_inner().unwrap_or_default();
    s.analysed.sort();
    s.skipped.sort();
    s.failed.sort();
    Ok(s)
}
