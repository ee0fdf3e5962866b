//! The paper's examples in continuous time: what issue 2 requires of each, against the exact truth.
//! Error = |estimate at t_i⁻ − truth|, α modulo π; "initialised at random" = seed 1 (DEFAULT_SEED).

use ricochet::hybrid::examples::ExampleName;
use ricochet::simulate::{run, ImpactRow, SimulateOptions, Simulation};

fn simulate(name: ExampleName, eps: Option<f64>) -> Simulation {
    let mut o = SimulateOptions::new(name);
    o.eps = eps;
    let sim = run(&o).expect("simulation runs");
    assert!(
        sim.check.failures.is_empty(),
        "solution check: {:?}",
        sim.check.failures
    );
    sim
}

/// Asserts that from the `from`-th impact of each slot on, the r (and α, where estimated) errors
/// are below `tol`; and that there are impacts to check.
fn assert_converged(sim: &Simulation, from: usize, tol: f64, check_alpha: bool) {
    let mut checked = 0;
    for imp in sim.impacts.iter().filter(|i| i.slot_index >= from) {
        let r_err = imp
            .r_error()
            .unwrap_or_else(|| panic!("r̂ undefined at impact {}", imp.index));
        assert!(
            r_err < tol,
            "{}: r error {r_err:e} at impact {} ({} #{})",
            sim.example.title,
            imp.index,
            imp.body,
            imp.slot_index
        );
        if check_alpha {
            let a_err = imp.alpha_error_rad().expect("α̂ defined");
            assert!(
                a_err < tol,
                "α error {a_err:e} at impact {} ({})",
                imp.index,
                imp.body
            );
        }
        checked += 1;
    }
    assert!(checked >= 3, "only {checked} impacts checked");
}

fn slots_hit(sim: &Simulation) -> usize {
    let mut seen: Vec<usize> = sim.impacts.iter().map(|i: &ImpactRow| i.slot).collect();
    seen.sort();
    seen.dedup();
    seen.len()
}

#[test]
fn example1_r_and_alpha_converge() {
    let sim = simulate(ExampleName::Ex1, None);
    // Issue 2: < 1e-3 from impact 3 on, < 1e-6 from impact 5 on (ε = 0.3).
    assert_converged(&sim, 3, 1e-3, true);
    assert_converged(&sim, 5, 1e-6, true);
}

#[test]
fn example2_known_alpha_converges() {
    let sim = simulate(ExampleName::Ex2, None);
    assert_eq!(sim.config.eps, 0.4);
    assert_converged(&sim, 5, 1e-3, false);
    let sim = simulate(ExampleName::Ex2, Some(0.3));
    assert_converged(&sim, 3, 1e-3, false);
}

#[test]
fn example3_each_mass_from_its_second_impact() {
    let sim = simulate(ExampleName::Ex3, None);
    // ERRATA E10: with u_j = [0, −1] N per unit mass, 33 impacts in 30 s.
    assert_eq!(sim.arc.jumps().len(), 33);
    assert_eq!(slots_hit(&sim), 3);
    assert_converged(&sim, 2, 1e-3, true);
}

#[test]
fn example4_hopping_robot_from_second_impact() {
    let sim = simulate(ExampleName::Ex4, None);
    // ERRATA E10: q(0) = [0.5, 0.2] m at rest gives 12 clean foot impacts in 1.6 s.
    assert_eq!(sim.arc.jumps().len(), 12);
    assert_converged(&sim, 2, 1e-3, false);
}

#[test]
fn example5_each_line_from_its_third_impact() {
    let sim = simulate(ExampleName::Ex5, None);
    assert_eq!(slots_hit(&sim), 2);
    assert_converged(&sim, 3, 1e-3, true);
}

#[test]
fn example6_each_line_from_its_second_impact() {
    let sim = simulate(ExampleName::Ex6, None);
    assert_eq!(slots_hit(&sim), 3);
    assert_converged(&sim, 2, 1e-3, true);
}

#[test]
fn section_va_continuous_converges_to_rounding() {
    let sim = simulate(ExampleName::Va, None);
    assert_converged(&sim, 5, 1e-6, true);
    // ERRATA: "they converge to rounding level (1e-11 or better) in continuous time".
    let last = sim.impacts.last().unwrap();
    assert!(last.r_error().unwrap() < 1e-11);
}

#[test]
fn section_va_with_air_drag_is_observed_with_drag_in_the_model() {
    // ricochet's extension (issue 16): the Section V-A ball with a table-tennis ball's drag
    // (v_t = 8.5 m/s) sampled at 240 Hz over its first 4 s, before the bounces get shorter than
    // a few samples. With the drag in the observer's model r̂ converges as without drag.
    let mut o = SimulateOptions::new(ExampleName::Va);
    o.rate_hz = Some(240.0);
    o.duration_s = Some(4.0);
    o.terminal_speed_mps = Some(8.5);
    let sim = run(&o).unwrap();
    assert!(matches!(sim.arc, ricochet::drag::Motion::Drag(_)));
    assert!(sim.arc.jumps().len() >= 5, "{}", sim.arc.jumps().len());
    assert_converged(&sim, 3, 1e-3, true);
    // Continuous-time measurements need the linear flow: refused with the reason.
    let mut c = SimulateOptions::new(ExampleName::Va);
    c.terminal_speed_mps = Some(8.5);
    let e = run(&c).unwrap_err().to_string();
    assert!(e.contains("--rate"), "{e}");
    // A plant with springs has no drag model.
    let mut s = SimulateOptions::new(ExampleName::Ex3);
    s.rate_hz = Some(100.0);
    s.terminal_speed_mps = Some(8.5);
    assert!(run(&s).unwrap_err().to_string().contains("one free ball"));
}
