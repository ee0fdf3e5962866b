//! The streaming observer API: what a live caller relies on, and bad calls as error values.

use nalgebra::DVector;
use ricochet::observer::{Law, Observer, ObserverConfig, ObserverModel, Scheme};
use ricochet::Error;

const G: f64 = 9.81;

fn ball(scheme: Scheme) -> Observer {
    Observer::new(
        ObserverModel::point_mass([0.0, -G]),
        Law::UnknownLines { slot_mass: vec![0] },
        ObserverConfig::new(0.1, scheme).unwrap(),
        0.0,
        &[0.0, 1.0],
        &[0.0, 0.0],
    )
    .unwrap()
}

/// Free fall from 1 m at rest.
fn fall(t: f64) -> [f64; 2] {
    [0.0, 1.0 - 0.5 * G * t * t]
}

#[test]
fn a_duplicated_frame_is_no_new_measurement() {
    for scheme in [Scheme::Exact, Scheme::Euler] {
        let mut obs = ball(scheme);
        for k in 0..5 {
            obs.measure(k as f64 / 60.0, &fall(k as f64 / 60.0))
                .unwrap();
        }
        let before = obs.estimate();
        // The same frame again (a 30 fps clip re-encoded at 60 fps repeats frames).
        obs.measure(4.0 / 60.0, &fall(4.0 / 60.0)).unwrap();
        let after = obs.estimate();
        assert_eq!(before.q_hat, after.q_hat);
        assert_eq!(before.v_hat, after.v_hat);
    }
}

#[test]
fn out_of_order_inputs_are_errors_that_leave_the_state_alone() {
    let mut obs = ball(Scheme::Exact);
    obs.measure(0.0, &fall(0.0)).unwrap();
    obs.measure(0.1, &fall(0.1)).unwrap();
    let before = obs.estimate();
    assert!(matches!(
        obs.measure(0.05, &fall(0.05)),
        Err(Error::OutOfOrder { .. })
    ));
    assert!(matches!(obs.impact(0.05, 0), Err(Error::OutOfOrder { .. })));
    assert!(matches!(
        obs.impact(f64::NAN, 0),
        Err(Error::OutOfOrder { .. })
    ));
    let after = obs.estimate();
    assert_eq!(before.q_hat, after.q_hat);
    // The stream goes on after the rejected inputs.
    obs.measure(0.2, &fall(0.2)).unwrap();
}

#[test]
fn malformed_measurements_and_impacts_are_errors() {
    let mut obs = ball(Scheme::Exact);
    assert!(matches!(obs.measure(0.0, &[1.0]), Err(Error::Mismatch(_))));
    assert!(matches!(
        obs.measure(0.0, &[f64::NAN, 0.0]),
        Err(Error::Mismatch(_))
    ));
    assert!(matches!(obs.impact(0.1, 3), Err(Error::Mismatch(_))));
    let e = Observer::new(
        ObserverModel::point_mass([0.0, -G]),
        Law::UnknownLines { slot_mass: vec![1] },
        ObserverConfig::new(0.1, Scheme::Exact).unwrap(),
        0.0,
        &[0.0, 1.0],
        &[0.0, 0.0],
    );
    assert!(matches!(e, Err(Error::Mismatch(_))));
    assert!(ObserverConfig::new(0.0, Scheme::Exact).is_err());
    assert!(ObserverConfig::new(f64::NAN, Scheme::Exact).is_err());
}

#[test]
fn an_unstable_euler_step_is_refused() {
    let mut obs = ball(Scheme::Euler);
    // ε = 0.1 s, gain 2/ε: stable iff dt < 2ε = 0.2 s (ERRATA E11).
    assert!((obs.config().euler_stability_limit_s() - 0.2).abs() < 1e-15);
    obs.measure(0.0, &fall(0.0)).unwrap();
    assert!(matches!(
        obs.measure(0.25, &fall(0.25)),
        Err(Error::InvalidSetting { .. })
    ));
    obs.measure(0.15, &fall(0.15)).unwrap();
}

#[test]
fn euler_stability_limit_for_the_printed_gain_of_eq20() {
    // ERRATA E8/E11: with gain 1/ε, forward Euler is stable iff dt/ε < 1.
    let mut cfg = ObserverConfig::new(0.01, Scheme::Euler).unwrap();
    cfg.position_gain = 1.0;
    assert!((cfg.euler_stability_limit_s() - 0.01).abs() < 1e-15);
}

#[test]
fn the_first_jump_uses_diag_1_minus_1_and_resets_nu() {
    // Remark 3: before any line is known, Ê = diag(1, −1). ERRATA E4: ν̂⁺ = v̂⁺.
    let mut obs = ball(Scheme::Exact);
    obs.measure(0.0, &fall(0.0)).unwrap();
    obs.measure(0.01, &fall(0.01)).unwrap();
    let rec = obs
        .impact(0.02, 0)
        .unwrap()
        .expect("exact scheme jumps at once");
    assert_eq!(rec.used.r_hat, None);
    assert_eq!(rec.used.alpha_hat_rad, None);
    assert_eq!(rec.v_plus[0], rec.v_minus[0]);
    assert_eq!(rec.v_plus[1], -rec.v_minus[1]);
    let est = obs.estimate();
    assert_eq!(est.nu_hat, est.v_hat);
    // Right after the jump, the live estimate of the line is r̂ = 1, α̂ = 0 (ν̂ = Ê w).
    let s = est.slots[0];
    assert!((s.r_hat.unwrap() - 1.0).abs() < 1e-12 && s.alpha_hat_rad.unwrap().abs() < 1e-12);
}

#[test]
fn euler_applies_a_jump_at_the_next_sample() {
    let mut obs = ball(Scheme::Euler);
    obs.measure(0.0, &fall(0.0)).unwrap();
    assert!(obs.impact(0.005, 0).unwrap().is_none());
    let applied = obs.measure(0.01, &fall(0.01)).unwrap();
    assert_eq!(applied.len(), 1);
    assert_eq!(applied[0].t_s, 0.005);
    assert_eq!(applied[0].applied_t_s, 0.01);
}

#[test]
fn the_exact_scheme_tracks_a_parabola_exactly_from_samples() {
    // ERRATA E11: on ideal samples of a constant-acceleration flow, the exact scheme equals the
    // continuous-time observer. Started at the truth, its error stays at rounding at 30 Hz.
    let mut obs = Observer::new(
        ObserverModel::point_mass([0.0, -G]),
        Law::UnknownLines { slot_mass: vec![0] },
        ObserverConfig::new(0.1, Scheme::Exact).unwrap(),
        0.0,
        &[0.0, 1.0],
        &[0.0, 0.0],
    )
    .unwrap();
    for k in 0..10 {
        let t = k as f64 / 30.0;
        obs.measure(t, &fall(t)).unwrap();
        let e = obs.estimate();
        let truth = DVector::from_column_slice(&fall(t));
        assert!((&e.q_hat - truth).amax() < 1e-12, "sample {k}");
        assert!((e.v_hat[1] + G * t).abs() < 1e-12, "sample {k}");
    }
}

/// r̂ after each impact of a drop with drag (v_t = 8.5 m/s, r = 0.9) sampled exactly at `fps`,
/// for an observer whose model has drag `model_k`.
fn drag_drop_estimates(fps: f64, model_k: f64, scheme: Scheme) -> Vec<f64> {
    let ex = ricochet::hybrid::examples::drop_onto_line(0.0, 0.9, 0.9, (0.2, 0.0));
    let arc =
        ricochet::drag::DragArc::solve(&ex.plant, &ex.x0, ricochet::drag::drag_constant(8.5), 2.5)
            .unwrap();
    let mut obs = Observer::new(
        ObserverModel::point_mass_with_drag([0.0, -G], model_k),
        Law::UnknownLines { slot_mass: vec![0] },
        ObserverConfig::new(0.05, scheme).unwrap(),
        0.0,
        &[0.0, 0.9],
        &[0.2, 0.0],
    )
    .unwrap();
    let mut next = 0;
    let mut frozen = Vec::new();
    for k in 0..(2.5 * fps) as usize {
        let t = k as f64 / fps;
        while next < arc.jumps.len() && arc.jumps[next].t <= t {
            let rec = obs.impact(arc.jumps[next].t, 0).unwrap();
            // What the jump froze: the previous impact's estimate over its whole flight.
            if let Some(r) = rec.and_then(|r| r.used.r_hat) {
                frozen.push(r);
            }
            next += 1;
        }
        obs.measure(t, &arc.state_at(t).0).unwrap();
        let _ = obs.estimate();
    }
    frozen
}

#[test]
fn with_the_drag_in_its_model_the_observer_reads_r_of_a_ball_with_drag() {
    // The exact scheme integrates each interval's drag at its chord velocity: r̂ is exact to
    // the interpolant's error. Without drag in the model it reads low.
    let k = ricochet::drag::drag_constant(8.5);
    for fps in [60.0, 240.0] {
        let with = drag_drop_estimates(fps, k, Scheme::Exact);
        assert!(with.len() >= 2, "{with:?}");
        for r in &with {
            assert!((r - 0.9).abs() < 5e-4, "{fps} fps: r̂ {r}");
        }
        let without = drag_drop_estimates(fps, 0.0, Scheme::Exact);
        assert!(without.iter().all(|r| 0.9 - r > 0.02), "{without:?}");
    }
    // The paper's Euler scheme takes the drag at v̂: closer with it than without.
    let euler = drag_drop_estimates(240.0, k, Scheme::Euler);
    let euler_free = drag_drop_estimates(240.0, 0.0, Scheme::Euler);
    for (a, b) in euler.iter().zip(&euler_free) {
        assert!(
            (a - 0.9).abs() < (b - 0.9).abs(),
            "euler {a} vs drag-free {b}"
        );
    }
}
