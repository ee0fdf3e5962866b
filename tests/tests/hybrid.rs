//! The plant: exact impact times, Zeno detection, and the solution checker.

use ricochet::hybrid::examples::{example, ExampleName};
use ricochet::hybrid::solve::first_upcrossing_quadratic;
use ricochet::hybrid::{check_arc, solve, state, CheckTolerances, SolveOptions, StopReason};

fn solve_example(
    name: ExampleName,
    t_end: f64,
) -> (
    ricochet::hybrid::examples::Example,
    ricochet::hybrid::HybridArc,
) {
    let ex = example(name);
    let arc = solve(
        &ex.plant,
        0.0,
        ex.x0.clone(),
        &SolveOptions {
            t_end,
            ..SolveOptions::default()
        },
    );
    (ex, arc)
}

#[test]
fn every_example_arc_passes_the_checker() {
    for name in ExampleName::ALL {
        let ex = example(name);
        let (ex, arc) = solve_example(name, ex.duration_s);
        let rep = check_arc(&ex.plant, &arc, &CheckTolerances::default());
        assert!(rep.failures.is_empty(), "{name:?}: {:?}", rep.failures);
        assert!(
            rep.jumps_checked >= 10,
            "{name:?}: {} jumps",
            rep.jumps_checked
        );
        assert!(rep.flow_points_checked > 100);
        // Issue 2: no point outside the domain by more than 1e-9 m.
        assert!(rep.max_violation_m <= 1e-9);
    }
}

#[test]
fn impact_times_are_accurate_to_a_nanosecond() {
    // The time error of an impact is its distance from the boundary over the normal speed.
    for name in ExampleName::ALL {
        let ex = example(name);
        let (ex, arc) = solve_example(name, ex.duration_s);
        for j in &arc.jumps {
            let c = &ex.plant.constraints[j.constraint];
            let speed = c.normal.dot(&j.before.v) / c.normal.norm();
            let dt_err = c.distance(&j.before.q).abs() / speed;
            assert!(
                dt_err < 1e-9,
                "{name:?} jump {}: time error {dt_err:e} s",
                j.j
            );
        }
    }
}

#[test]
fn zeno_accumulations_are_detected_where_errata_e10_says() {
    // ERRATA E10: Example 1 at ≈35.9 s, Section V-A at ≈12.1 s, Example 2 at ≈18.0 s,
    // Example 5 at ≈14.2 s. The runs are asked to go well past them and must stop by themselves.
    for (name, expected) in [
        (ExampleName::Ex1, 35.9),
        (ExampleName::Va, 12.1),
        (ExampleName::Ex2, 18.0),
        (ExampleName::Ex5, 14.2),
    ] {
        let (_, arc) = solve_example(name, 60.0);
        match arc.stop {
            StopReason::Zeno { accumulation_t } => {
                assert!(
                    (accumulation_t - expected).abs() < 0.1,
                    "{name:?}: accumulation at {accumulation_t}"
                );
                assert!(arc.t_end < accumulation_t + 1e-6);
            }
            other => panic!("{name:?}: expected Zeno, stopped with {other:?}"),
        }
    }
}

#[test]
fn the_hopping_robot_dropped_relaxed_chatters_into_zeno() {
    // ERRATA E10: dropping Example 4 from 0.5 m with the spring relaxed accumulates at ≈0.43 s.
    let ex = example(ExampleName::Ex4);
    let arc = solve(
        &ex.plant,
        0.0,
        state(&[0.5, 0.5], &[0.0, 0.0]),
        &SolveOptions {
            t_end: 2.0,
            ..SolveOptions::default()
        },
    );
    match arc.stop {
        StopReason::Zeno { accumulation_t } => {
            assert!((accumulation_t - 0.43).abs() < 0.02, "at {accumulation_t}")
        }
        other => panic!("expected Zeno, got {other:?}"),
    }
}

#[test]
fn max_jumps_bounds_a_run() {
    let ex = example(ExampleName::Ex6);
    let arc = solve(
        &ex.plant,
        0.0,
        ex.x0.clone(),
        &SolveOptions {
            t_end: 1e6,
            max_jumps: 50,
            ..SolveOptions::default()
        },
    );
    assert_eq!(arc.stop, StopReason::MaxJumps);
    assert_eq!(arc.jumps.len(), 50);
}

#[test]
fn an_initial_state_outside_the_domain_is_reported() {
    let ex = example(ExampleName::Va);
    let arc = solve(
        &ex.plant,
        0.0,
        state(&[0.0, -1.0], &[0.0, 0.0]),
        &SolveOptions::default(),
    );
    assert!(
        matches!(arc.stop, StopReason::InitialStateOutside { distance_m } if (distance_m - 1.0).abs() < 1e-12)
    );
    assert!(arc.jumps.is_empty());
}

#[test]
fn the_checker_rejects_a_wrong_jump_and_a_point_outside() {
    let ex = example(ExampleName::Va);
    let (_, mut arc) = solve_example(ExampleName::Va, 5.0);
    arc.jumps[2].after.v[1] *= 1.01;
    let rep = check_arc(&ex.plant, &arc, &CheckTolerances::default());
    assert!(
        rep.failures.iter().any(|f| f.contains("jump 3")),
        "{:?}",
        rep.failures
    );
    let (_, mut arc) = solve_example(ExampleName::Va, 5.0);
    arc.jumps[1].after.q[1] = -1e-6;
    let rep = check_arc(&ex.plant, &arc, &CheckTolerances::default());
    assert!(
        rep.failures
            .iter()
            .any(|f| f.contains("outside the domain")),
        "{:?}",
        rep.failures
    );
}

#[test]
fn the_checker_rejects_a_wrong_flow() {
    // An arc recorded from another force than the plant's: the flow from each jump does not reach
    // the state recorded before the next one.
    let ex = example(ExampleName::Va);
    let (_, arc) = solve_example(ExampleName::Va, 5.0);
    let mut other = ex.plant.clone();
    other.force[1] = -9.0;
    let rep = check_arc(&other, &arc, &CheckTolerances::default());
    assert!(
        rep.failures.iter().any(|f| f.contains("does not reach")),
        "{:?}",
        rep.failures
    );
}

#[test]
fn quadratic_upcrossings() {
    // g = −1 + t²/2 crosses upwards at √2.
    assert!(
        (first_upcrossing_quadratic(-1.0, 0.0, 1.0, 10.0).unwrap() - 2f64.sqrt()).abs() < 1e-15
    );
    // Leaving the boundary inwards (g₀ = 0, g₁ < 0) under a force toward it: back at −2g₁/g₂.
    assert!((first_upcrossing_quadratic(0.0, -3.0, 2.0, 10.0).unwrap() - 3.0).abs() < 1e-15);
    // Moving away with the force away: never.
    assert!(first_upcrossing_quadratic(-1.0, -1.0, -1.0, 10.0).is_none());
    // A maximum below zero: never.
    assert!(first_upcrossing_quadratic(-1.0, 1.0, -1.0, 10.0).is_none());
    // Constant velocity toward the line: t = −g₀/g₁.
    assert!((first_upcrossing_quadratic(-2.0, 4.0, 0.0, 10.0).unwrap() - 0.5).abs() < 1e-15);
    // Beyond the horizon: none.
    assert!(first_upcrossing_quadratic(-2.0, 4.0, 0.0, 0.4).is_none());
}
