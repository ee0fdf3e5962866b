//! The rolling shutter (issue 13) on rendered recordings with exact truth: landscape 1080p60 at
//! τ = 0, 8, 16 ms, a steeper plate whose readout the sound's lag gives, a table-tennis ball's
//! drag through a 12 ms readout in landscape and upside down, a phone held upright (stored with a −90° display rotation, τ = 25 ms) and its untagged
//! control, and a file whose tag states the readout.
#![cfg(feature = "video")]

use crate::analyze::{analyze, assert_every_heard_impact_used, truth, Run};
use serde_json::Value;

const R: f64 = 0.8;
const ALPHA_DEG: f64 = 5.0;

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn r_hat(run: &Run) -> f64 {
    num(&run.summary["restitution"])
}

fn readout_ms(run: &Run) -> f64 {
    num(&run.summary["timing"]["readout_ms"])
}

/// The mean delay (s) of a readout `tau_s` (top to bottom of a 1080-row frame) at the ball's
/// centre row in the frames nearest the true impacts of the render `stem`.
fn impact_row_delay_s(stem: &str, tau_s: f64) -> f64 {
    let impacts = truth(stem).0;
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/analyze");
    let rows: Vec<(f64, f64)> = std::fs::read_to_string(dir.join(format!("{stem}.truth.csv")))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<f64> = l.split(',').take(4).map(|x| x.parse().unwrap()).collect();
            (f[0], f[3])
        })
        .collect();
    let delays: Vec<f64> = impacts
        .iter()
        .map(|t| {
            let (_, y) = rows
                .iter()
                .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
                .unwrap();
            y / 1080.0 * tau_s
        })
        .collect();
    delays.iter().sum::<f64>() / delays.len() as f64
}

fn landscape(tau_ms: u32) -> String {
    format!("rs_plate5_60fps_1080p_{tau_ms}ms.mp4")
}

#[test]
fn a_landscape_rolling_shutter_is_estimated_from_the_flights_and_corrected() {
    // Issue 13's floors, with the ball's drag known (these renders have none): τ̂ within 1.5 ms
    // (1 ms of none), r̂ within 0.005 and α̂ within 0.3°.
    for tau in [0u32, 8, 16] {
        let run = analyze(&landscape(tau), &["--drag", "none"]);
        let t = &run.summary["timing"];
        let (r, alpha) = (r_hat(&run), num(&run.summary["alpha_deg"]));
        assert_eq!(t["readout_axis"], "+y");
        let estimate = num(&t["estimate"]["readout_ms"]);
        let tol = if tau == 0 { 1.0 } else { 1.5 };
        assert!(
            (estimate - tau as f64).abs() <= tol,
            "τ {tau}: τ̂ {estimate} ms"
        );
        // No readout: within its noise of none, the frames' times are kept.
        let expected = if tau == 0 { "none" } else { "estimated" };
        assert_eq!(t["readout_source"], expected, "τ {tau}: {t}");
        let tau_hat = readout_ms(&run);
        assert!(
            (r - R).abs() <= 0.005 && (alpha - ALPHA_DEG).abs() <= 0.3,
            "τ {tau} ms: r̂ {r}, α̂ {alpha}° ({})",
            run.stderr
        );
        let ci = &run.summary["restitution_ci95"];
        assert!(num(&ci[0]) <= R && R <= num(&ci[1]), "τ {tau}: {ci}");
        // The acoustic r, exact on the 5° plate without drag, agrees.
        let gap = num(&t["acoustic_difference"]);
        assert!(gap.abs() < 0.005, "τ {tau}: acoustic r − r̂ {gap}");
        let stem = landscape(tau).replace(".mp4", "");
        assert_every_heard_impact_used(&run.summary, &truth(&stem).0, 1e-3);
        // Timed at its frames, the track's impacts come early by the readout's delay at the
        // ball's row (5.1 and 9.8 ms here), which the sound shows; timed by τ̂, they agree with
        // the sound within the 1 ms an offset must pass to be applied.
        let offset = num(&run.summary["audio_video_offset"]["estimate_s"]);
        assert!(offset.abs() < 1e-3, "τ {tau}: offset {offset} s");
        if tau > 0 {
            assert!(
                run.stderr.contains("rolling shutter: readout"),
                "{}",
                run.stderr
            );
        }
        // The track's exposure times are its frames' plus the readout's delay at the ball's row.
        let track = std::fs::read_to_string(run.dir.path().join("track.csv")).unwrap();
        let mut lines = track.lines();
        assert!(lines
            .next()
            .unwrap()
            .ends_with(",t_exposed_s,held,edge_cut"));
        for l in lines.take(40) {
            let f: Vec<&str> = l.split(',').collect();
            if f[2].is_empty() {
                continue;
            }
            let (t, y, te): (f64, f64, f64) = (
                f[0].parse().unwrap(),
                f[3].parse().unwrap(),
                f[7].parse().unwrap(),
            );
            assert!((te - (t + y / 1080.0 * tau_hat * 1e-3)).abs() < 2e-6, "{l}");
        }
    }
}

#[test]
fn with_the_drag_unknown_the_sounds_restitution_picks_the_readout_the_flights_leave_loose() {
    // The default analysis: the drag is estimated from the same flights, and a drag bends them
    // much as a readout does, so the two are fitted together and τ̂ is loose (± 2.5–3.7 ms
    // here). Along that valley the drag the observer then models moves r̂ (at τ = 8 ms the
    // flights' τ̂ of 10.8 ms came with a drag of 18.8 m/s and r̂ 0.8080); the r of each bounce
    // its flight times give never saw the shutter, and the readout they agree with is taken.
    // Issue 13's floors on r̂ and α̂ hold with the drag unknown; τ̂ is within two of its sds.
    for tau in [0u32, 8, 16] {
        let run = analyze(&landscape(tau), &[]);
        let t = &run.summary["timing"];
        let (r, alpha) = (r_hat(&run), num(&run.summary["alpha_deg"]));
        assert!(
            (r - R).abs() <= 0.005 && (alpha - ALPHA_DEG).abs() <= 0.3,
            "τ {tau} ms: r̂ {r}, α̂ {alpha}° ({})",
            run.stderr
        );
        let ci = &run.summary["restitution_ci95"];
        assert!(num(&ci[0]) <= R && R <= num(&ci[1]), "τ {tau}: {ci}");
        let e = &t["estimate"];
        assert!(num(&e["drag_k_per_m"]) >= 0.0);
        if tau == 0 {
            // Within its noise of none: the frames' times, nothing for the sound to weigh.
            assert_eq!(t["readout_source"], "none", "{t}");
            assert!(t["estimate_with_acoustic_r"].is_null(), "{t}");
            continue;
        }
        assert_eq!(t["readout_source"], "estimated", "τ {tau}: {t}");
        let (used, sd) = (readout_ms(&run), num(&t["readout_sd_ms"]));
        assert!(
            (used - tau as f64).abs() <= 2.0 * sd,
            "τ {tau}: τ̂ {used} ± {sd} ms"
        );
        let weighed = &t["estimate_with_acoustic_r"];
        assert_eq!(num(&weighed["readout_ms"]), used, "{t}");
        // Where it moved the readout, the sound agrees better with the track there.
        let (before, after) = (
            num(&weighed["difference_at_estimate"]),
            num(&weighed["difference_at_readout"]),
        );
        if (used - num(&e["readout_ms"])).abs() > 1e-3 {
            assert!(after.abs() < before.abs(), "τ {tau}: {weighed}");
            assert!(
                run.stderr.contains("agrees best with the track's"),
                "{}",
                run.stderr
            );
        }
    }
}

#[test]
fn a_readout_the_sounds_lag_gives_loosely_is_weighed_by_the_sounds_restitution() {
    // A 7° plate through 10 ms: the bounces land at rows far enough apart for the sound's lag
    // across the frame to give the readout, 11.7 ± 1.7 ms, and the drag fitted at it took the
    // rest of the bend for a drag (v_t 23 m/s, k 0.019 /m; there is none): r̂ 0.8117. Weighed by
    // the sound's r of each bounce, the readout and r̂ meet issue 13's floors.
    let stem = "rs_plate7_60fps_1080p_10ms";
    let run = analyze(&format!("{stem}.mp4"), &[]);
    let t = &run.summary["timing"];
    assert_eq!(t["readout_source"], "estimated", "{t}");
    assert!(t["estimate_from_sound"].is_object(), "{t}");
    assert_eq!(
        num(&t["estimate_with_acoustic_r"]["readout_ms"]),
        readout_ms(&run)
    );
    assert!(
        (readout_ms(&run) - 10.0).abs() <= 1.5,
        "τ̂ {}",
        readout_ms(&run)
    );
    let (r, alpha) = (r_hat(&run), num(&run.summary["alpha_deg"]));
    assert!(
        (r - R).abs() <= 0.005 && (alpha - 7.0).abs() <= 0.3,
        "r̂ {r}, α̂ {alpha}° ({})",
        run.stderr
    );
    let ci = &run.summary["restitution_ci95"];
    assert!(num(&ci[0]) <= R && R <= num(&ci[1]), "{ci}");
    // The render's last impact (2.998 s) comes after its last frame (2.983 s): the others.
    let impacts = truth(stem).0;
    crate::analyze::assert_impacts_match(
        &crate::analyze::impact_times(&run.summary),
        &impacts[..impacts.len() - 1],
        1e-3,
    );
    assert!(
        run.stderr
            .contains("the sound's lag across the frame and the air drag fitted at it"),
        "{}",
        run.stderr
    );
}

#[test]
fn a_sound_that_disagrees_whatever_the_readout_does_not_choose_it_and_makes_the_result_doubtful() {
    // The paper's own scheme at 60 fps reads r̂ about 0.12 low whatever the readout: the sound's
    // r cannot tell which readout is right, is not used to choose it, and, disagreeing with r̂
    // whatever the readout, makes the result doubtful (exit code 3).
    let run = crate::analyze::analyze_doubtful(&landscape(8), &["--scheme", "euler"]);
    let summary = &run.summary;
    let t = &summary["timing"];
    assert!(t["estimate_with_acoustic_r"].is_null(), "{t}");
    assert_eq!(
        num(&t["readout_ms"]),
        num(&t["estimate"]["readout_ms"]),
        "{t}"
    );
    let v = &summary["verdict"];
    assert_eq!(v["status"], "doubtful", "{v}");
    let reasons = v["reasons"].to_string();
    assert!(
        reasons.contains("disagrees with the track's r̂ at every readout tried"),
        "{v}"
    );
}

#[test]
fn a_sound_outside_r_hats_interval_makes_the_result_doubtful_whatever_the_readout() {
    // The paper's scheme on the global-shutter render: no loose readout for the sound's r to
    // weigh, r̂ 0.6885 [0.643, 0.749] for 0.8 was `ok`. The sound's r of the impacts it rests on,
    // 0.800, lies beyond three sds of r̂: doubtful, exit code 3.
    let run = crate::analyze::analyze_doubtful(&landscape(0), &["--scheme", "euler"]);
    assert_sound_disagrees(&run);
    let ci = &run.summary["restitution_ci95"];
    assert!(num(&ci[1]) < 0.8, "{ci}");
}

#[test]
fn a_table_tennis_ball_through_a_rolling_shutter_is_read_right_whichever_way_up() {
    // A real table-tennis ball has a drag (here v_t 9 m/s, k = 0.121 /m) and a phone a readout
    // (12 ms). Read down the frame, the readout undoes part of the drag's bend; read up it (a
    // phone upside down), it adds to it. Fitting the drag first and the readout at that drag read
    // the first as no readout and no drag, r̂ 0.726 [0.700, 0.752] "ok"; fitted together, both
    // are found and r̂'s interval holds the truth.
    let k_truth = 9.81 / 81.0;
    for (f, axis) in [
        ("rs_drag_plate5_60fps_1080p_12ms.mp4", "+y"),
        ("rs_drag_plate5_60fps_1080p_12ms_upside_down.mp4", "-y"),
    ] {
        let run = analyze(f, &[]);
        let t = &run.summary["timing"];
        assert_eq!(t["readout_axis"], axis, "{f}");
        assert_eq!(t["readout_source"], "estimated", "{f}: {t}");
        let (tau, sd) = (readout_ms(&run), num(&t["readout_sd_ms"]));
        assert!((tau - 12.0).abs() <= 2.0 * sd, "{f}: τ̂ {tau} ± {sd} ms");
        let k = num(&run.summary["drag"]["k_per_m"]);
        assert!((k - k_truth).abs() <= 0.3 * k_truth, "{f}: k {k} /m");
        let r = r_hat(&run);
        let ci = &run.summary["restitution_ci95"];
        assert!(num(&ci[0]) <= R && R <= num(&ci[1]), "{f}: r̂ {r} {ci}");
        assert!((r - R).abs() <= 0.015, "{f}: r̂ {r}");
        let stem = "rs_drag_plate5_60fps_1080p_12ms";
        assert_every_heard_impact_used(&run.summary, &truth(stem).0, 1e-3);
        assert!(
            (num(&run.summary["alpha_deg"]) - ALPHA_DEG).abs() <= 0.3,
            "{f}: α̂ {}",
            run.summary["alpha_deg"]
        );
    }
}

#[test]
fn without_the_correction_the_bias_is_reported_and_at_no_readout_nothing_changes() {
    // Timed at its frames and with the sound where the container puts it, r̂ is low by about
    // (1 + r)·r·|v|·τ/H, and the sound's r, beyond r̂'s interval, makes it doubtful.
    let raw = crate::analyze::analyze_doubtful(
        &landscape(16),
        &["--drag", "none", "--readout", "none", "--sync", "none"],
    );
    assert!(R - r_hat(&raw) > 0.03, "r̂ {}", r_hat(&raw));
    assert_sound_disagrees(&raw);
    let gap = num(&raw.summary["timing"]["acoustic_difference"]);
    assert!(gap > 0.03, "acoustic r − r̂ {gap}");
    // Most of that is the track's impacts coming early against the sound, by the readout's
    // delay at the ball's row: the offset the analysis measures and removes. The flights' shape
    // is still bent: α̂ stays off by more than the 0.3°.
    let run = analyze(&landscape(16), &["--drag", "none", "--readout", "none"]);
    assert_eq!(run.summary["timing"]["readout_source"], "none");
    assert_eq!(readout_ms(&run), 0.0);
    let offset = num(&run.summary["audio_video_offset"]["applied_s"]);
    let row_delay = impact_row_delay_s(&landscape(16).replace(".mp4", ""), 0.016);
    assert!(
        (offset - row_delay).abs() < 1e-3,
        "offset {offset} s, the readout's delay at the ball's row at the impacts {row_delay} s"
    );
    let alpha = num(&run.summary["alpha_deg"]);
    assert!((alpha - ALPHA_DEG).abs() > 0.3, "α̂ {alpha}°");
    let est = num(&run.summary["timing"]["estimate"]["readout_ms"]);
    assert!((est - 16.0).abs() <= 1.5, "{est}");
    assert!(
        run.summary["warnings"].as_array().unwrap().iter().any(|w| w
            .as_str()
            .unwrap()
            .contains("the track shows a rolling-shutter readout")
            && w.as_str().unwrap().contains("--readout none")),
        "{}",
        run.summary["warnings"]
    );
    // τ = 0: the correction leaves r̂ within 0.001 of the uncorrected one.
    let corrected = analyze(&landscape(0), &["--drag", "none"]);
    let plain = analyze(&landscape(0), &["--drag", "none", "--readout", "none"]);
    assert!(
        (r_hat(&corrected) - r_hat(&plain)).abs() <= 0.001,
        "{} {}",
        r_hat(&corrected),
        r_hat(&plain)
    );
}

#[test]
fn a_known_drag_makes_the_readout_more_precise_and_an_imprecise_one_is_said() {
    // A drag fitted from the same flights bends them much as a readout does (in the opposite
    // sense when the readout runs down the frame): fitted together, the drag's uncertainty is
    // part of τ̂'s. Told there is no drag, the track pins τ down.
    let auto = analyze(&landscape(8), &[]);
    let known = analyze(&landscape(8), &["--drag", "none"]);
    let sd = |run: &Run| num(&run.summary["timing"]["readout_sd_ms"]);
    assert!(sd(&known) < sd(&auto), "{} vs {}", sd(&known), sd(&auto));
    let determined = |run: &Run| run.summary["timing"]["estimate"]["determined"] == true;
    assert!(determined(&known) && (readout_ms(&known) - 8.0).abs() <= 1.5);
    assert!(!determined(&auto), "{}", auto.summary["timing"]);
    // Said imprecise: here with what the sound's r made of it.
    assert!(
        auto.stderr
            .contains("leave the rolling-shutter readout loose"),
        "{}",
        auto.stderr
    );
    for run in [&auto, &known] {
        let ci = &run.summary["restitution_ci95"];
        assert!(num(&ci[0]) <= R && R <= num(&ci[1]), "{ci}");
    }
}

#[test]
fn global_shutter_renders_are_left_as_they_are() {
    // Renders without a rolling shutter: the estimate stays within its noise of none, and r̂ is
    // the frames' (nothing is "corrected").
    for f in [
        "level_240fps_720p.mp4",
        "blur_clap_30fps_720p.mp4",
        "drag_drop_60fps_720p.mp4",
    ] {
        let run = analyze(f, &[]);
        let t = &run.summary["timing"];
        assert_eq!(t["readout_source"], "none", "{f}: {t}");
        assert_eq!(readout_ms(&run), 0.0);
    }
}

#[test]
fn a_phone_held_upright_is_corrected_along_the_displayed_x_axis() {
    // Stored landscape with a −90° display rotation: the sensor's rows run along displayed x.
    let run = analyze(
        "rs_portrait_30fps_25ms.mp4",
        &["--readout", "25", "--drag", "none"],
    );
    let t = &run.summary["timing"];
    assert_eq!(t["readout_axis"], "-x", "{t}");
    assert_eq!(t["readout_source"], "given");
    assert_eq!(run.summary["input"]["video"]["width"], 720);
    let r = r_hat(&run);
    assert!((r - R).abs() <= 0.005, "r̂ {r}: {}", run.stderr);
    assert_every_heard_impact_used(&run.summary, &truth("rs_portrait_30fps_25ms").0, 1e-3);
    // Corrected along x, every impact agrees with the others and with its sound.
    let range = |run: &Run| {
        let rs: Vec<f64> = run.summary["restitution_per_impact"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(Value::as_f64)
            .collect();
        rs.iter().cloned().fold(f64::MIN, f64::max) - rs.iter().cloned().fold(f64::MAX, f64::min)
    };
    let spread = |run: &Run| num(&run.summary["audio_video_offset"]["spread_s"]);
    assert!(
        range(&run) < 0.005 && spread(&run) < 0.5e-3,
        "{}",
        run.summary
    );
    // The same pixels stored upright (no rotation): the same readout applied along displayed y
    // is the wrong correction. The impacts disagree with each other and with their sounds.
    let wrong = analyze(
        "rs_portrait_30fps_25ms_untagged.mp4",
        &["--readout", "25", "--drag", "none"],
    );
    assert_eq!(wrong.summary["timing"]["readout_axis"], "+y");
    assert!(
        range(&wrong) > 0.02 && spread(&wrong) > 1e-3 && (r_hat(&wrong) - R).abs() > 0.005,
        "along y: r̂ {}, per-impact range {}, offset spread {} s",
        r_hat(&wrong),
        range(&wrong),
        spread(&wrong)
    );
    // Across the fall, the flights cannot tell the readout, but the sound can: the bounces
    // happen at different places along the readout, and each is heard later against the track
    // by the readout's delay there. auto finds τ from that lag (the floors: τ̂ within
    // 1.5 ms, r̂ within 0.005), with the drag unknown too.
    for extra in [&["--drag", "none"][..], &[]] {
        let auto = analyze("rs_portrait_30fps_25ms.mp4", extra);
        let t = &auto.summary["timing"];
        assert_eq!(t["readout_source"], "estimated", "{extra:?}: {t}");
        let by_sound = num(&t["estimate_from_sound"]["readout_ms"]);
        assert_eq!(readout_ms(&auto), by_sound);
        assert!((by_sound - 25.0).abs() <= 1.5, "{extra:?}: τ̂ {by_sound} ms");
        let r = r_hat(&auto);
        assert!((r - R).abs() <= 0.005, "{extra:?}: r̂ {r}");
        let ci = &auto.summary["restitution_ci95"];
        assert!(num(&ci[0]) <= R && R <= num(&ci[1]), "{extra:?}: {ci}");
        assert!(auto.stderr.contains("but the sound can"), "{}", auto.stderr);
        // The acoustic r, which never saw the shutter, agrees, as with the readout given; at
        // the frames' times it shows what the shutter did.
        let gap = |run: &Run| num(&run.summary["timing"]["acoustic_difference"]);
        assert!(gap(&auto).abs() < 0.005 && gap(&run).abs() < 0.005);
    }
    let plain = analyze(
        "rs_portrait_30fps_25ms.mp4",
        &["--drag", "none", "--readout", "none"],
    );
    let gap = num(&plain.summary["timing"]["acoustic_difference"]);
    assert!(gap.abs() > 0.01, "at the frames' times: {gap}");
    // Stored upright without the rotation, the readout would run along displayed y, where every
    // bounce happens at the floor's rows: the sound cannot tell it there either.
    let untagged = analyze("rs_portrait_30fps_25ms_untagged.mp4", &["--drag", "none"]);
    let t = &untagged.summary["timing"];
    assert!(t["estimate_from_sound"].is_null(), "{t}");
    assert_eq!(t["readout_source"], "none", "{t}");
}

#[test]
fn the_readout_a_file_states_is_used() {
    let run = analyze("rs_plate5_60fps_1080p_16ms_tagged.mov", &[]);
    let t = &run.summary["timing"];
    assert_eq!(t["readout_source"], "tag", "{t}");
    assert_eq!(readout_ms(&run), 16.0);
    assert_eq!(
        run.summary["input"]["video"]["camera"]["readout_ms"],
        serde_json::json!(16.0)
    );
    let r = r_hat(&run);
    assert!((r - R).abs() <= 0.005, "r̂ {r}");
    // --readout overrides the tag.
    let none = analyze(
        "rs_plate5_60fps_1080p_16ms_tagged.mov",
        &["--readout", "none"],
    );
    assert_eq!(none.summary["timing"]["readout_source"], "none");
    let raw = crate::analyze::analyze_doubtful(
        "rs_plate5_60fps_1080p_16ms_tagged.mov",
        &["--readout", "none", "--sync", "none"],
    );
    assert!(R - r_hat(&raw) > 0.03, "r̂ {}", r_hat(&raw));
    assert_sound_disagrees(&raw);
}

/// The verdict of `run` is doubtful for the sound's r lying beyond r̂'s interval.
fn assert_sound_disagrees(run: &Run) {
    let v = &run.summary["verdict"];
    assert_eq!(v["status"], "doubtful", "{v}");
    let reasons = v["reasons"].to_string();
    assert!(reasons.contains("outside r̂'s interval"), "{v}");
}

#[test]
fn the_blur_streaks_give_the_exposure() {
    // Full-shutter blur at 30 fps: a 33.3 ms exposure. Sharp renders: none that can be told.
    let blur = analyze("blur_clap_30fps_720p.mp4", &[]);
    let t = &blur.summary["timing"];
    let (e, sd) = (num(&t["exposure_ms"]), num(&t["exposure_sd_ms"]));
    assert!(
        (e - 1000.0 / 30.0).abs() <= 2.0 * sd && sd < 3.0,
        "{e} ± {sd} ms"
    );
    for f in ["level_240fps_720p.mp4", "rs_plate5_60fps_1080p_8ms.mp4"] {
        let sharp = analyze(f, &[]);
        assert!(
            sharp.summary["timing"]["exposure_ms"].is_null(),
            "{f}: {}",
            sharp.summary["timing"]
        );
    }
    let track = std::fs::read_to_string(blur.dir.path().join("track.csv")).unwrap();
    assert!(track.starts_with(
        "t_s,frame,x_px,y_px,diameter_px,score,streak_px,t_exposed_s,held,edge_cut\n"
    ));
}

#[test]
fn the_renderer_times_each_line_of_its_rolling_shutter() {
    // The truth of the 16 ms render: the ball's centre line is exposed at its row's share of τ.
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/analyze");
    let truth = std::fs::read_to_string(dir.join("rs_plate5_60fps_1080p_16ms.truth.csv")).unwrap();
    let mut n = 0;
    for l in truth.lines().skip(1) {
        let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        let (t, y, te) = (f[0], f[3], f[5]);
        assert!((te - (t + y / 1080.0 * 0.016)).abs() < 1e-6, "{l}");
        n += 1;
    }
    assert_eq!(n, 180);
}
