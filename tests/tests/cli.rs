//! The command line: outputs a user relies on, and bad input as one-line errors with exit code 2.

use assert_cmd::Command;
use predicates::prelude::*;
use std::path::Path;

fn ricochet() -> Command {
    Command::cargo_bin("ricochet").unwrap()
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn simulate_writes_tables_and_figures_with_units() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ex1");
    ricochet()
        .args(["simulate", "ex1", "--out"])
        .arg(&out)
        .assert()
        .success()
        .stderr(predicate::str::contains(
            "r̂(t⁻) at the last impact = 0.900000",
        ));
    let ts = read(&out.join("timeseries.csv"));
    let header = ts.lines().next().unwrap();
    assert_eq!(
        header,
        "t_s,q1_m,q1_hat_m,q2_m,q2_hat_m,v1_mps,v1_hat_mps,v2_mps,v2_hat_mps,alpha_hat_rad_line1,r_hat_line1"
    );
    assert!(ts.lines().count() > 1000);
    let imp = read(&out.join("impacts.csv"));
    let mut lines = imp.lines();
    assert!(lines
        .next()
        .unwrap()
        .starts_with("index,time_s,body,r_true,r_hat,alpha_true_rad,alpha_hat_rad"));
    // The first impact has no estimate yet (Remark 3): empty fields.
    let first: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        (first[0], first[2], first[4], first[6]),
        ("1", "line1", "", "")
    );
    assert_eq!(imp.lines().count(), 1 + 17);
    // Figures: both formats, labelled axes with units, the plotted series named in the legend.
    let svg = read(&out.join("estimates.svg"));
    for label in [
        "t [s]",
        "q [m]",
        "v [m/s]",
        "α [rad]",
        "r [-]",
        "q1 estimate",
        "r line1 estimate",
        "α line1 (true)",
        "v2 (true)",
    ] {
        assert!(svg.contains(label), "estimates.svg lacks {label:?}");
    }
    let traj = read(&out.join("trajectory.svg"));
    for label in ["q₁ [m]", "q₂ [m]", "boundary", "impacts"] {
        assert!(traj.contains(label), "trajectory.svg lacks {label:?}");
    }
    for png in ["estimates.png", "trajectory.png"] {
        let bytes = std::fs::read(out.join(png)).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
    }
    // Nothing is left under a temporary name.
    for entry in std::fs::read_dir(&out).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.contains("partial"), "left over: {name}");
    }
}

#[test]
fn simulate_sampled_has_measured_columns_and_no_trajectory_for_the_robot() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("va");
    ricochet()
        .args([
            "simulate",
            "va",
            "--rate",
            "60",
            "--quantize",
            "0.01",
            "--scheme",
            "euler",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let ts = read(&out.join("timeseries.csv"));
    assert!(ts
        .lines()
        .next()
        .unwrap()
        .starts_with("t_s,q1_m,q1_meas_m,q1_hat_m"));
    // 10.5 s at 60 Hz from t = 0.
    assert_eq!(ts.lines().count(), 1 + 631);
    let out4 = dir.path().join("ex4");
    ricochet()
        .args(["simulate", "ex4", "--out"])
        .arg(&out4)
        .assert()
        .success();
    assert!(out4.join("estimates.svg").exists());
    assert!(!out4.join("trajectory.svg").exists());
}

fn bad(args: &[&str], says: &str) {
    let dir = tempfile::tempdir().unwrap();
    let assert = ricochet()
        .args(args)
        .arg("--out")
        .arg(dir.path().join("o"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains(says));
    let err = String::from_utf8(assert.get_output().stderr.clone()).unwrap();
    assert_eq!(err.trim_end().lines().count(), 1, "not one line: {err}");
    assert!(!err.contains("panicked"));
    // Nothing written on bad input.
    assert!(!dir.path().join("o").exists());
}

#[test]
fn bad_input_is_a_one_line_error_with_exit_code_2() {
    bad(
        &["simulate", "ex9"],
        "unknown example 'ex9': expected one of ex1",
    );
    bad(&["simulate", "ex1", "--eps", "0"], "invalid eps = 0");
    bad(
        &["simulate", "ex1", "--eps", "-0.1"],
        "ε must be a positive",
    );
    bad(&["simulate", "va", "--rate", "0"], "invalid rate = 0");
    bad(
        &["simulate", "va", "--rate", "-30"],
        "positive number of hertz",
    );
    bad(
        &["simulate", "va", "--rate", "240", "--quantize", "-0.01"],
        "must be ≥ 0 m",
    );
    bad(&["simulate", "va", "--quantize", "0.01"], "give --rate too");
    bad(
        &["simulate", "va", "--scheme", "rk4"],
        "expected exact or euler",
    );
    // dt/ε = (1/10)/0.04 = 2.5 ≥ 2: unstable.
    bad(
        &[
            "simulate", "va", "--rate", "10", "--eps", "0.04", "--scheme", "euler",
        ],
        "unstable for dt/ε ≥ 2",
    );
    bad(&["simulate", "va", "--scheme", "euler"], "give --rate");
    bad(&["simulate", "va", "--duration", "0"], "invalid duration");
    bad(&["simulate", "va", "--eps", "nan"], "invalid eps = NaN");
    bad(
        &["simulate", "va", "--eps", "1e-300"],
        "at least 0.000001 s",
    );
    bad(
        &["simulate", "va", "--rate", "1e9"],
        "lower --rate or --duration",
    );
    bad(&["simulate", "va", "--rate", "abc"], "invalid value 'abc'");
    bad(&["simulate"], "required");
    bad(&["simulate", "va", "--bogus"], "unexpected argument");
}

#[test]
fn an_unwritable_output_directory_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    ricochet()
        .args(["simulate", "ex1", "--out"])
        .arg(file.join("sub"))
        .assert()
        .code(1)
        .stderr(predicate::str::contains("cannot write").and(predicate::str::contains("--out")));
}

#[test]
fn impacts_writes_the_table_the_flights_and_the_figure() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("pp");
    let wav =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/real/pingpong_bounces_erickson.wav");
    ricochet()
        .arg("impacts")
        .arg(&wav)
        .arg("--out")
        .arg(&out)
        .assert()
        .success()
        .stderr(predicate::str::contains("acoustic restitution r = 0.94"));
    let csv = read(&out.join("impacts.csv"));
    assert!(csv
        .starts_with("time_s,strength,score,in_rhythm,peak_time_s,spectral_similarity,decay_ms\n"));
    // The rhythm's impacts sound like one another (the second vote's score).
    let similar = csv
        .lines()
        .filter(|l| l.contains(",true,"))
        .filter(|l| {
            l.split(',')
                .nth(5)
                .and_then(|v| v.parse::<f64>().ok())
                .is_some_and(|s| s > 0.5)
        })
        .count();
    assert!(
        similar >= 30,
        "{similar} in rhythm with a spectral similarity over 0.5"
    );
    let in_rhythm = csv.lines().filter(|l| l.contains(",true,")).count();
    assert!(in_rhythm >= 30, "{in_rhythm} impacts in rhythm");
    let flights = read(&out.join("flights.csv"));
    assert!(flights
        .starts_with("flight,flight_time_s,ratio_to_previous,r_with_drag,impact_speed_mps\n"));
    // A table-tennis ball by default: each bounce's r with the drag's shorter flights undone is
    // above the plain ratio (drag shortens the faster, earlier flight more), and the bounces
    // slow down.
    let mut last_speed = f64::INFINITY;
    for line in flights.lines().skip(2).take(10) {
        let cells: Vec<f64> = line
            .split(',')
            .skip(2)
            .map(|c| c.parse().unwrap())
            .collect();
        assert!(cells[1] > cells[0], "{line}");
        assert!(cells[2] > 0.0 && cells[2] < last_speed, "{line}");
        last_speed = cells[2];
    }
    let svg = read(&out.join("audio.svg"));
    for label in [
        "t [s]",
        "amplitude [full scale]",
        "detection function [dB above noise floor]",
        "impact (bounce rhythm)",
    ] {
        assert!(svg.contains(label), "audio.svg lacks {label:?}");
    }
    assert_eq!(&std::fs::read(out.join("audio.png")).unwrap()[1..4], b"PNG");
}

#[test]
fn impacts_says_the_acoustic_r_with_drag_unless_told_there_is_none() {
    let wav =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/real/pingpong_bounces_erickson.wav");
    let dir = tempfile::tempdir().unwrap();
    let run = |extra: &[&str]| {
        let out = ricochet()
            .arg("impacts")
            .arg(&wav)
            .arg("--out")
            .arg(dir.path())
            .args(extra)
            .output()
            .unwrap();
        assert!(out.status.success());
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let tt = run(&[]);
    assert!(tt.contains("with air drag (terminal speed 8.8 m/s"), "{tt}");
    let given = run(&["--drag", "6"]);
    assert!(given.contains("terminal speed 6.0 m/s"), "{given}");
    let none = run(&["--drag", "none"]);
    assert!(!none.contains("with air drag"), "{none}");
    let flights = read(&dir.path().join("flights.csv"));
    // No r with the drag undone; the impact speed is the drag-free gT/2.
    let cells: Vec<&str> = flights.lines().nth(2).unwrap().split(',').collect();
    assert_eq!(cells[3], "", "{flights}");
    let (t1, v2): (f64, f64) = (
        flights
            .lines()
            .nth(1)
            .unwrap()
            .split(',')
            .nth(1)
            .unwrap()
            .parse()
            .unwrap(),
        cells[4].parse().unwrap(),
    );
    assert!(
        (v2 - 0.5 * 9.81 * t1).abs() < 1e-3,
        "{v2} for a flight of {t1} s"
    );
    assert!(none.contains("per bounce, r = "), "{none}");
    ricochet()
        .args(["impacts", "x.wav", "--ball", "cricket"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("table-tennis"));
}

#[test]
fn impacts_reads_phyphoxs_inelastic_collision_export() {
    // The first six bounces of the real ping-pong recording as phyphox exports them: ricochet's
    // acoustic r of those times, with its uncertainty and with a table-tennis ball's drag.
    let csv =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/import/pingpong_erickson.phyphox.csv");
    let dir = tempfile::tempdir().unwrap();
    let out = ricochet()
        .args(["impacts", "--phyphox"])
        .arg(&csv)
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("6 bounce times"), "{err}");
    // The table's own interval ratios are 0.938–0.953 over these bounces.
    let r: f64 = err
        .split("acoustic restitution r = ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap();
    assert!((0.93..0.96).contains(&r), "{err}");
    assert!(err.contains("with air drag"), "{err}");
    let flights = read(&dir.path().join("flights.csv"));
    assert_eq!(flights.lines().count(), 6, "{flights}");
    // A CSV that is not phyphox's says what to export.
    let other = dir.path().join("other.csv");
    std::fs::write(&other, "Time (s),Amplitude\n0,1\n").unwrap();
    ricochet()
        .args(["impacts", "--phyphox"])
        .arg(&other)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("Bounce N (s)"));
}

#[test]
fn impacts_on_a_file_without_usable_sound_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let video = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/audio/video_only.mp4");
    let out = dir.path().join("o");
    ricochet()
        .arg("impacts")
        .arg(&video)
        .arg("--out")
        .arg(&out)
        .assert()
        .code(2)
        .stderr(predicate::str::contains(
            "video_only.mp4: the file has no audio stream",
        ));
    assert!(!out.exists());
    let silent = dir.path().join("silent.wav");
    ricochet::audio::synth::write_wav(&silent, &vec![0.0; 22050], 44100).unwrap();
    ricochet()
        .arg("impacts")
        .arg(&silent)
        .arg("--out")
        .arg(&out)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("the audio is silent"));
    assert!(!out.exists());
    ricochet()
        .args(["impacts", "/nonexistent/x.wav"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("no such file"));
}
