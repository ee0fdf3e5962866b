//! `ricochet batch --slurm` on a real single-node Slurm cluster that the test starts itself
//! (`scripts/slurm-local`: Debian's slurmctld, slurmd and munge in the foreground, private ports,
//! stopped by their PIDs at the end), and the submission's checks that need no cluster.
//!
//! The cluster test needs root and the packages `scripts/setup` installs; `RICOCHET_SKIP_SLURM=1`
//! skips it on a machine that cannot run the daemons (CI runs it).
#![cfg(feature = "video")]

use assert_cmd::Command;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A cluster of this machine, stopped when dropped (also when the test fails).
struct Cluster {
    base: PathBuf,
    conf: PathBuf,
}

impl Cluster {
    fn start(base: &Path) -> Cluster {
        let o = std::process::Command::new(repo().join("scripts/slurm-local"))
            .arg("start")
            .arg(base)
            .output()
            .expect("scripts/slurm-local runs");
        assert!(
            o.status.success(),
            "the single-node Slurm did not start (scripts/setup installs it; RICOCHET_SKIP_SLURM=1 skips this test): {}",
            String::from_utf8_lossy(&o.stderr)
        );
        Cluster {
            base: base.to_path_buf(),
            conf: PathBuf::from(String::from_utf8_lossy(&o.stdout).trim()),
        }
    }

    /// A Slurm client command (`squeue`, `scancel`, `scontrol`) against this cluster.
    fn client(&self, program: &str, args: &[&str]) -> String {
        let o = std::process::Command::new(program)
            .args(args)
            .env("SLURM_CONF", &self.conf)
            .output()
            .unwrap_or_else(|e| panic!("{program}: {e}"));
        assert!(
            o.status.success(),
            "{program} {args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        String::from_utf8_lossy(&o.stdout).into_owned()
    }

    /// Waits until none of these jobs is pending or running.
    fn wait_for(&self, jobs: &[u64]) {
        let list = jobs
            .iter()
            .map(|j| j.to_string())
            .collect::<Vec<_>>()
            .join(",");
        let start = Instant::now();
        while !self
            .client("squeue", &["-h", "-j", &list])
            .trim()
            .is_empty()
        {
            assert!(
                start.elapsed() < Duration::from_secs(120),
                "jobs {list} still queued after 120 s: {}",
                self.client("squeue", &[])
            );
            std::thread::sleep(Duration::from_millis(250));
        }
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = std::process::Command::new(repo().join("scripts/slurm-local"))
            .arg("stop")
            .arg(&self.base)
            .status();
    }
}

const BROKEN: [&str; 2] = ["b/drop.mp4", "d/drop.mp4"];
/// The recording whose task the test cancels mid-run.
const CANCELLED: &str = "e/drop.mp4";

/// Six recordings in path order a…f: four rendered drops, a file that is not a video (b) and a
/// truncated recording (d).
fn six_recordings(root: &Path) {
    let fixture = |name: &str| repo().join("fixtures/analyze").join(name);
    for (dir, source) in [
        ("a", "one_bounce_60fps.mp4"),
        ("c", "drag_drop_60fps_720p.mp4"),
        ("e", "plate8_60fps_1080p.mp4"),
        ("f", "one_bounce_drag_60fps.mp4"),
    ] {
        std::fs::create_dir_all(root.join(dir)).unwrap();
        std::fs::copy(fixture(source), root.join(dir).join("drop.mp4")).unwrap();
        std::fs::write(
            root.join(dir).join("experiment.toml"),
            format!("[tags]\nsource = \"{source}\"\n"),
        )
        .unwrap();
    }
    std::fs::create_dir_all(root.join("b")).unwrap();
    std::fs::write(root.join("b/drop.mp4"), "not a video").unwrap();
    std::fs::create_dir_all(root.join("d")).unwrap();
    let whole = std::fs::read(fixture("plate8_60fps_1080p.mp4")).unwrap();
    std::fs::write(root.join("d/drop.mp4"), &whole[..whole.len() / 3]).unwrap();
    std::fs::write(root.join("ricochet.toml"), "ball_diameter_m = 0.04\n").unwrap();
}

fn ricochet(args: &[&Path], extra: &[&str], env: &[(&str, &Path)]) -> (i32, String) {
    let mut cmd = Command::cargo_bin("ricochet").unwrap();
    cmd.arg("batch").args(args).args(extra);
    for (k, v) in env {
        cmd.env(k, v);
    }
    let o = cmd.output().unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn results(out: &Path) -> Vec<Vec<String>> {
    csv::Reader::from_path(out.join("results.csv"))
        .unwrap()
        .records()
        .map(|r| r.unwrap().iter().map(String::from).collect())
        .collect()
}

fn column(out: &Path, name: &str) -> usize {
    let mut rdr = csv::Reader::from_path(out.join("results.csv")).unwrap();
    let headers = rdr.headers().unwrap();
    headers.iter().position(|h| h == name).unwrap()
}

/// The job ids and the `--array` list `ricochet batch --slurm` reports.
fn submitted(stderr: &str) -> (u64, u64, String) {
    let line = stderr
        .lines()
        .find(|l| l.starts_with("submitted array job "))
        .unwrap_or_else(|| panic!("no submission in: {stderr}"));
    let words: Vec<&str> = line.split_whitespace().collect();
    let array_job = words[3].parse().unwrap();
    let tasks = words[5].to_string();
    let report_job = words[words.len() - 3].parse().unwrap();
    (array_job, report_job, tasks)
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_default()
}

#[test]
fn a_batch_runs_as_a_job_array_on_a_real_slurm_and_a_cancelled_task_is_redone_alone() {
    if std::env::var_os("RICOCHET_SKIP_SLURM").is_some_and(|v| v == "1") {
        eprintln!("RICOCHET_SKIP_SLURM=1: the Slurm test is skipped");
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path().join("drops");
    six_recordings(&root);
    // The reference: the same tree as a plain batch on this machine.
    let plain = tmp.path().join("plain");
    let (code, err) = ricochet(&[&root, Path::new("--out"), &plain], &["--jobs", "2"], &[]);
    assert_eq!(code, 2, "two recordings are broken: {err}");

    let cluster = Cluster::start(&tmp.path().join("cluster"));
    let out = tmp.path().join("out");
    let slurm_env = [("SLURM_CONF", cluster.conf.as_path())];
    // Six recordings, two per task: an array of three, task t analysing shard t+1 of 3. The test
    // hook makes the task of `e` stop between its analysis and its record, where it is cancelled.
    let (code, err) = ricochet(
        &[&root, Path::new("--out"), &out],
        &["--slurm", "--per-task", "2", "--", "--time=00:10:00"],
        &[
            slurm_env[0],
            ("RICOCHET_TEST_STALL_ON", Path::new(CANCELLED)),
        ],
    );
    assert_eq!(code, 0, "{err}");
    let (array_job, report_job, tasks) = submitted(&err);
    assert_eq!(tasks, "0-2", "{err}");
    let order = ["a", "b", "c", "d", "e", "f"].map(|d| format!("{d}/drop.mp4"));
    let task_of = |rel: &str| order.iter().position(|r| r == rel).unwrap() % 3;
    let cancelled_task = task_of(CANCELLED);
    let log = out
        .join("slurm")
        .join(format!("slurm-{array_job}_{cancelled_task}.out"));
    let start = Instant::now();
    while !read(&log).contains("stalling") {
        assert!(
            start.elapsed() < Duration::from_secs(90),
            "task {cancelled_task} never reached {CANCELLED}: {}\n{}",
            read(&log),
            cluster.client("squeue", &[])
        );
        std::thread::sleep(Duration::from_millis(200));
    }
    cluster.client("scancel", &[&format!("{array_job}_{cancelled_task}")]);
    cluster.wait_for(&[array_job, report_job]);

    // The analysis had written its outputs, but a stopped task leaves no record: the report job
    // (run after the array, cancelled task and all) lists the recording as unfinished.
    let stopped = out.join("e/drop");
    assert!(stopped.join("summary.json").exists());
    assert!(!stopped.join("record.json").exists());
    let report_log = read(&out.join("slurm").join(format!("report-{report_job}.out")));
    assert!(
        report_log.contains("6 recordings (2 failed, 1 unfinished)"),
        "{report_log}"
    );
    let status = column(&out, "status");
    let rows = results(&out);
    let row_e = rows.iter().find(|r| r[0] == CANCELLED).unwrap();
    assert_eq!(row_e[status], "unfinished", "{row_e:?}");
    let other_records: Vec<(String, std::time::SystemTime)> = order
        .iter()
        .filter(|r| r.as_str() != CANCELLED)
        .map(|r| {
            let p = out.join(r.trim_end_matches(".mp4")).join("record.json");
            let t = std::fs::metadata(&p)
                .and_then(|m| m.modified())
                .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            (r.clone(), t)
        })
        .collect();

    // Submitting again submits only the tasks with work left: the cancelled recording's and
    // those of the broken recordings, which a batch always tries again.
    let (code, err) = ricochet(
        &[&root, Path::new("--out"), &out],
        &["--slurm", "--per-task", "2"],
        &slurm_env,
    );
    assert_eq!(code, 0, "{err}");
    let (again, again_report, tasks) = submitted(&err);
    let mut expected: Vec<usize> = BROKEN
        .iter()
        .chain([&CANCELLED])
        .map(|r| task_of(r))
        .collect();
    expected.sort();
    expected.dedup();
    let expected_list = expected
        .iter()
        .map(|t| t.to_string())
        .collect::<Vec<_>>()
        .join(",");
    let spec = ricochet::batch::slurm::array_spec(&expected);
    assert_eq!(tasks, spec, "expected tasks {expected_list}: {err}");
    cluster.wait_for(&[again, again_report]);
    let log = read(
        &out.join("slurm")
            .join(format!("slurm-{again}_{cancelled_task}.out")),
    );
    assert!(log.contains(&format!("{CANCELLED}: ok")), "{log}");
    // The finished recordings were not analysed again: in the resubmitted tasks they are
    // skipped, and every record but the redone one is the one written before.
    for (rel, t) in &other_records {
        let p = out.join(rel.trim_end_matches(".mp4")).join("record.json");
        let now = std::fs::metadata(&p).unwrap().modified().unwrap();
        if BROKEN.contains(&rel.as_str()) {
            assert!(now >= *t, "{rel}");
        } else {
            assert_eq!(now, *t, "{rel} was analysed again");
        }
    }
    for t in &expected {
        let log = read(&out.join("slurm").join(format!("slurm-{again}_{t}.out")));
        for rel in order.iter().filter(|r| task_of(r) == *t) {
            let want = if BROKEN.contains(&rel.as_str()) {
                format!("{rel}: failed")
            } else if rel == CANCELLED {
                format!("{rel}: ok")
            } else {
                format!("{rel}: skipped (unchanged)")
            };
            assert!(log.contains(&want), "task {t}: {want}\n{log}");
        }
    }
    // The merged report equals the plain batch's, row for row.
    assert_eq!(results(&out), results(&plain));
    let report_log = read(&out.join("slurm").join(format!("report-{again_report}.out")));
    assert!(
        report_log.contains("6 recordings (2 failed, 0 unfinished)"),
        "{report_log}"
    );
    drop(cluster);
}

#[test]
fn slurm_options_are_checked_before_anything_is_submitted() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path().join("drops");
    six_recordings(&root);
    let out = tmp.path().join("out");
    // sbatch options without --slurm, --per-task without --slurm, --shard with it: refused.
    for extra in [
        &["--", "--time=1:00:00"][..],
        &["--per-task", "2"],
        &["--slurm", "--shard", "1/2"],
        &["--slurm", "--per-task", "0"],
        &["--slurm", "--", "--array=0-9"],
    ] {
        let (code, err) = ricochet(&[&root, Path::new("--out"), &out], extra, &[]);
        assert_eq!(code, 2, "{extra:?}: {err}");
        assert!(!out.join("slurm").exists(), "{extra:?} submitted: {err}");
    }
    // No sbatch on PATH: the error says what --slurm needs.
    let (code, err) = ricochet(
        &[&root, Path::new("--out"), &out],
        &["--slurm"],
        &[("PATH", Path::new("/nonexistent"))],
    );
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("sbatch") && err.contains("PATH"), "{err}");
}
