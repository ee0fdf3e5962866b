//! `ricochet batch` and `ricochet report` on a tree of experiment folders made from the rendered
//! fixtures (two recordings and a broken file).
#![cfg(feature = "video")]

use assert_cmd::Command;
use std::path::{Path, PathBuf};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/analyze")
        .join(name)
}

/// ROOT/steel/h50 (the 8° plate), ROOT/steel/h60 (the silent drop), ROOT/broken (not a video).
fn tree(root: &Path) {
    for (dir, video, height) in [
        ("steel/h50", "plate8_60fps_1080p.mp4", 0.5),
        ("steel/h60", "silent_120fps_720p.mp4", 0.6),
    ] {
        let d = root.join(dir);
        std::fs::create_dir_all(&d).unwrap();
        std::fs::copy(fixture(video), d.join("drop.mp4")).unwrap();
        std::fs::write(
            d.join("experiment.toml"),
            format!("label = \"{dir}\"\n[tags]\nheight_m = {height}\nsurface = \"steel\"\n"),
        )
        .unwrap();
    }
    std::fs::create_dir_all(root.join("broken")).unwrap();
    std::fs::write(root.join("broken/drop.mp4"), "not a video").unwrap();
    std::fs::write(root.join("ricochet.toml"), "ball_diameter_m = 0.04\n").unwrap();
}

fn batch(root: &Path, out: &Path, extra: &[&str]) -> (i32, String) {
    let o = Command::cargo_bin("ricochet")
        .unwrap()
        .arg("batch")
        .arg(root)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn results(out: &Path) -> Vec<csv::StringRecord> {
    csv::Reader::from_path(out.join("results.csv"))
        .unwrap()
        .records()
        .map(|r| r.unwrap())
        .collect()
}

/// The index of column `name` in `results.csv`.
fn column(out: &Path, name: &str) -> usize {
    let mut rdr = csv::Reader::from_path(out.join("results.csv")).unwrap();
    let headers = rdr.headers().unwrap();
    headers
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}: {headers:?}"))
}

fn modified(p: &Path) -> std::time::SystemTime {
    std::fs::metadata(p).unwrap().modified().unwrap()
}

#[test]
fn a_tree_with_a_broken_file_gives_two_results_one_error_and_exit_2() {
    let tmp = tempfile::tempdir().unwrap();
    let (root, out) = (tmp.path().join("root"), tmp.path().join("out"));
    tree(&root);
    let (code, err) = batch(&root, &out, &["--jobs", "2"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("failed: broken/drop.mp4 (video)"), "{err}");
    // Off a terminal, one line per recording: path, status, seconds (a Slurm log reads well).
    assert!(
        err.lines()
            .any(|l| l.starts_with("steel/h50/drop.mp4: ok (") && l.ends_with(" s)")),
        "{err}"
    );
    let rows = results(&out);
    assert_eq!(rows.len(), 3);
    let status_col = column(&out, "status");
    let status: Vec<(&str, &str)> = rows.iter().map(|r| (&r[0], &r[status_col])).collect();
    assert_eq!(
        status,
        [
            ("broken/drop.mp4", "failed"),
            ("steel/h50/drop.mp4", "ok"),
            ("steel/h60/drop.mp4", "ok")
        ]
    );
    assert!(
        rows[0][column(&out, "message")].contains("not a video"),
        "{:?}",
        &rows[0]
    );
    // The drag each analysis used: these renders have none, and the flights say so.
    let source = column(&out, "drag_source");
    assert_eq!(&rows[1][source], "estimated", "{:?}", &rows[1]);
    assert_eq!(&rows[1][column(&out, "terminal_speed_mps")], "");
    // The estimates are the analyses' (the fixtures' truths: r 0.75 and 0.8).
    let r_col = column(&out, "r_hat");
    let r50: f64 = rows[1][r_col].parse().unwrap();
    let r60: f64 = rows[2][r_col].parse().unwrap();
    assert_eq!(&rows[1][column(&out, "verdict")], "ok", "{:?}", &rows[1]);
    let lo: f64 = rows[1][column(&out, "r_hat_ci95_lo")].parse().unwrap();
    let hi: f64 = rows[1][column(&out, "r_hat_ci95_hi")].parse().unwrap();
    assert!(lo < r50 && r50 < hi, "{lo} {r50} {hi}");
    assert!(
        (r50 - 0.75).abs() < 0.01 && (r60 - 0.8).abs() < 0.03,
        "{r50} {r60}"
    );
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("steel/h50/drop/summary.json")).unwrap(),
    )
    .unwrap();
    crate::schema::assert_valid_summary(&summary);
    // The same outputs as `ricochet analyze`, under the recording's path.
    for f in [
        "summary.json",
        "estimates.svg",
        "trajectory.png",
        "track.csv",
        "record.json",
    ] {
        assert!(out.join("steel/h50/drop").join(f).exists(), "{f}");
    }
    // The report: grouped by tag, mean ± sd per group; the HTML is self-contained.
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        md.contains("## By height_m") && md.contains("## By surface"),
        "{md}"
    );
    assert!(md.contains("| steel | 2 |"), "{md}");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("<svg") && !html.contains("<img") && !html.contains("<?xml"));
    assert!(html.contains("restitution coefficient per recording"));
    let svg = std::fs::read_to_string(out.join("restitution.svg")).unwrap();
    assert!(
        svg.contains("r̂ [-]") && svg.contains("height_m = 0.5"),
        "labelled axes and groups"
    );

    // Resumable: a second run skips the two finished ones and retries the broken one.
    let stamp = modified(&out.join("steel/h50/drop/summary.json"));
    let (code, err) = batch(&root, &out, &[]);
    assert_eq!(code, 2);
    assert!(err.contains("0 analysed, 2 skipped"), "{err}");
    assert_eq!(modified(&out.join("steel/h50/drop/summary.json")), stamp);
    // --force redoes them.
    let (_, err) = batch(&root, &out, &["--force"]);
    assert!(err.contains("2 analysed, 0 skipped"), "{err}");
    // Changing one experiment.toml redoes only that one.
    std::fs::write(
        root.join("steel/h60/experiment.toml"),
        "label = \"h60 again\"\n[tags]\nheight_m = 0.6\n",
    )
    .unwrap();
    let (_, err) = batch(&root, &out, &[]);
    assert!(err.contains("1 analysed, 1 skipped"), "{err}");
    assert!(results(&out).iter().any(|r| &r[1] == "h60 again"));

    // `report` works after the source videos are deleted, with a paper's figure size.
    std::fs::remove_dir_all(&root).unwrap();
    let o = Command::cargo_bin("ricochet")
        .unwrap()
        .args([
            "report",
            "--format",
            "svg",
            "--width",
            "500",
            "--height",
            "350",
            "--font-size",
            "10",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let svg = std::fs::read_to_string(out.join("restitution.svg")).unwrap();
    assert!(svg.contains("width=\"500\"") && svg.contains("height=\"350\""));
    assert_eq!(results(&out).len(), 3);
}

#[test]
fn shards_cover_the_tree_once_and_report_merges_them() {
    let tmp = tempfile::tempdir().unwrap();
    let root = tmp.path().join("root");
    tree(&root);
    let (a, b) = (tmp.path().join("shard1"), tmp.path().join("shard2"));
    let (_, e1) = batch(&root, &a, &["--shard", "1/2"]);
    let (_, e2) = batch(&root, &b, &["--shard", "2/2"]);
    let mut seen: Vec<String> = results(&a)
        .iter()
        .chain(results(&b).iter())
        .map(|r| r[0].to_string())
        .collect();
    seen.sort();
    assert_eq!(
        seen,
        [
            "broken/drop.mp4",
            "steel/h50/drop.mp4",
            "steel/h60/drop.mp4"
        ],
        "{e1}\n{e2}"
    );
    let merged = tmp.path().join("merged");
    let o = Command::cargo_bin("ricochet")
        .unwrap()
        .arg("report")
        .arg(&a)
        .arg(&b)
        .arg("--out")
        .arg(&merged)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(results(&merged).len(), 3);
    assert!(merged.join("restitution.png").exists() && merged.join("report.html").exists());
}

#[test]
fn bad_settings_files_name_the_file_line_and_key() {
    let tmp = tempfile::tempdir().unwrap();
    let (root, out) = (tmp.path().join("root"), tmp.path().join("out"));
    tree(&root);
    std::fs::write(
        root.join("steel/h50/experiment.toml"),
        "label = \"x\"\nball_diamter_m = 0.04\n",
    )
    .unwrap();
    let (code, err) = batch(&root, &out, &[]);
    assert_eq!(code, 2);
    assert!(
        err.contains("steel/h50/experiment.toml")
            && err.contains("line 2")
            && err.contains("ball_diamter_m"),
        "{err}"
    );
    // A bad root file stops the batch before anything runs.
    std::fs::write(root.join("ricochet.toml"), "scheme = 3\n").unwrap();
    let (code, err) = batch(&root, &out, &[]);
    assert_eq!(code, 2);
    assert!(
        err.contains("ricochet.toml") && err.contains("scheme"),
        "{err}"
    );
    let (code, err) = batch(&root, &out, &["--shard", "3/2"]);
    assert_eq!(code, 2);
    assert!(err.contains("shard"), "{err}");
}

#[test]
fn a_recording_that_panics_is_a_failed_record_and_the_batch_goes_on() {
    // The test-only hook makes steel/h50's analysis panic: the other two recordings still get
    // their records, results.csv holds all three, and the panic's is a failed one with its
    // message (issue 15: "a scoped thread panicked" used to leave no results.csv).
    let tmp = tempfile::tempdir().unwrap();
    let (root, out) = (tmp.path().join("root"), tmp.path().join("out"));
    tree(&root);
    let o = Command::cargo_bin("ricochet")
        .unwrap()
        .arg("batch")
        .arg(&root)
        .arg("--out")
        .arg(&out)
        .env("RICOCHET_TEST_PANIC_ON", "steel/h50")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    let rows = results(&out);
    assert_eq!(rows.len(), 3, "{err}");
    let (status, stage, message) = (
        column(&out, "status"),
        column(&out, "stage"),
        column(&out, "message"),
    );
    let h50 = rows.iter().find(|r| &r[0] == "steel/h50/drop.mp4").unwrap();
    assert_eq!((&h50[status], &h50[stage]), ("failed", "panic"), "{h50:?}");
    assert!(
        h50[message].contains("panicked") && h50[message].contains("bug"),
        "{h50:?}"
    );
    let h60 = rows.iter().find(|r| &r[0] == "steel/h60/drop.mp4").unwrap();
    assert_eq!(&h60[status], "ok", "{h60:?}");
    // Without the hook the retry succeeds: a failed record is never skipped.
    let (_, err) = batch(&root, &out, &[]);
    assert!(err.contains("1 analysed, 1 skipped"), "{err}");
}

#[test]
fn a_recording_is_redone_when_its_content_changes_not_its_time() {
    let tmp = tempfile::tempdir().unwrap();
    let (root, out) = (tmp.path().join("root"), tmp.path().join("out"));
    tree(&root);
    batch(&root, &out, &[]);
    let video = root.join("steel/h50/drop.mp4");
    let stamp = std::fs::metadata(&video).unwrap().modified().unwrap();
    // Touched, same content: skipped.
    let f = std::fs::File::options().write(true).open(&video).unwrap();
    f.set_modified(stamp + std::time::Duration::from_secs(60))
        .unwrap();
    drop(f);
    let (_, err) = batch(&root, &out, &[]);
    assert!(err.contains("0 analysed, 2 skipped"), "{err}");
    // Another recording of the same size written in its place with the original time (a
    // re-encode a tool restored the time of): analysed again.
    let mut other = std::fs::read(fixture("silent_120fps_720p.mp4")).unwrap();
    let size = std::fs::metadata(&video).unwrap().len() as usize;
    other.resize(size, 0);
    std::fs::write(&video, &other).unwrap();
    let f = std::fs::File::options().write(true).open(&video).unwrap();
    f.set_modified(stamp).unwrap();
    drop(f);
    let (_, err) = batch(&root, &out, &[]);
    assert!(err.contains("1 analysed, 1 skipped"), "{err}");
}

#[test]
fn a_batch_stopped_mid_recording_leaves_no_record_that_looks_complete() {
    // A finished batch redone with --force and killed between h50's analysis and its record
    // (the test-only hook stalls there): h50's old record is gone, and the report lists h50 as
    // unfinished instead of showing the old result as the new one.
    let tmp = tempfile::tempdir().unwrap();
    let (root, out) = (tmp.path().join("root"), tmp.path().join("out"));
    tree(&root);
    batch(&root, &out, &[]);
    assert!(out.join("steel/h50/drop/record.json").exists());
    let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("ricochet"))
        .arg("batch")
        .arg(&root)
        .arg("--out")
        .arg(&out)
        .args(["--force", "--jobs", "1"])
        .env("RICOCHET_TEST_STALL_ON", "steel/h50")
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = std::io::BufRead::lines(std::io::BufReader::new(child.stderr.take().unwrap()));
    let stalled = lines.any(|l| l.is_ok_and(|l| l.contains("steel/h50/drop.mp4: stalling")));
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(stalled);
    assert!(out.join("steel/h50/drop/summary.json").exists());
    assert!(!out.join("steel/h50/drop/record.json").exists());
    let o = Command::cargo_bin("ricochet")
        .unwrap()
        .arg("report")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("3 recordings (1 failed, 1 unfinished)"),
        "{err}"
    );
    let rows = results(&out);
    let h50 = rows.iter().find(|r| &r[0] == "steel/h50/drop.mp4").unwrap();
    assert_eq!(&h50[column(&out, "status")], "unfinished", "{h50:?}");
    assert_eq!(&h50[column(&out, "r_hat")], "");
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        md.contains("1 failed, 1 unfinished") && md.contains("unfinished: no record"),
        "{md}"
    );
    // The next run finishes it.
    let (_, err) = batch(&root, &out, &[]);
    assert!(err.contains("1 analysed, 1 skipped"), "{err}");
}
