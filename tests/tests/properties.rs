//! Property tests: random lines, restitution coefficients, initial states and observer
//! initialisations; the estimates converge.

use nalgebra::{DMatrix, DVector, Vector2};
use proptest::prelude::*;
use ricochet::hybrid::solve::first_upcrossing_quadratic;
use ricochet::hybrid::{solve, state, Constraint, LinearPlant, SolveOptions};
use ricochet::observer::impact_map::{
    e_bar, impact_matrix, line_angle, restitution, wrap_half_turn,
};
use ricochet::observer::{Law, Observer, ObserverConfig, ObserverModel, Scheme};
use ricochet::simulate::{observe, Measurement};

const G: f64 = 9.81;

fn incline(alpha: f64, r: f64) -> LinearPlant {
    LinearPlant {
        mass: DVector::from_element(2, 1.0),
        stiffness: DMatrix::zeros(2, 2),
        force: DVector::from_column_slice(&[0.0, -G]),
        constraints: vec![Constraint::line(alpha, 0.0, r, 0, 1, "line1")],
        coord_names: vec!["q1".into(), "q2".into()],
        planar_masses: 1,
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    /// A ball dropped onto a random incline through the origin, observed by (11) from a random
    /// initialisation: r̂ and α̂ in force at the third impact are exact to 1e-6, once ε is small
    /// against the dwell times (the ε* of Proposition 1).
    #[test]
    fn observer_11_converges_on_random_inclines(
        alpha_deg in -60.0f64..60.0,
        r in 0.3f64..=1.0,
        x0 in -1.0f64..1.0,
        height in 0.3f64..2.0,
        v0 in prop::array::uniform2(-1.0f64..1.0),
        dq in prop::array::uniform2(-1.0f64..1.0),
        dv in prop::array::uniform2(-2.0f64..2.0),
    ) {
        let alpha = alpha_deg.to_radians();
        let plant = incline(alpha, r);
        let q0 = [x0, alpha.tan() * x0 + height];
        let arc = solve(&plant, 0.0, state(&q0, &v0), &SolveOptions { t_end: 60.0, max_jumps: 3, ..SolveOptions::default() });
        prop_assume!(arc.jumps.len() == 3);
        let t: Vec<f64> = arc.jumps.iter().map(|j| j.t).collect();
        let dwell = t[0].min(t[1] - t[0]).min(t[2] - t[1]);
        let eps = dwell / 25.0;
        let mut obs = Observer::new(
            ObserverModel::point_mass([0.0, -G]),
            Law::UnknownLines { slot_mass: vec![0] },
            ObserverConfig::new(eps, Scheme::Exact).unwrap(),
            0.0,
            &[q0[0] + dq[0], q0[1] + dq[1]],
            &[v0[0] + dv[0], v0[1] + dv[1]],
        ).unwrap();
        let (_, jumps) = observe(&plant, &ricochet::drag::Motion::Free(arc), &mut obs, Measurement::Continuous { rows: 20 }).unwrap();
        prop_assert_eq!(jumps.len(), 3);
        let used = jumps[2].used;
        let r_err = (used.r_hat.unwrap() - r).abs();
        let a_err = wrap_half_turn(used.alpha_hat_rad.unwrap() - alpha).abs();
        prop_assert!(r_err < 1e-6, "r error {}", r_err);
        prop_assert!(a_err < 1e-6, "α error {}", a_err);
    }

    /// Lemma 1 with ERRATA E1–E3: any non-degenerate impact gives back r, α (mod π) and Z.
    #[test]
    fn lemma1_inverts_the_impact_map(
        alpha in -3.1f64..3.1,
        r in 0.05f64..1.0,
        normal_speed in 0.01f64..10.0,
        tangential in -10.0f64..10.0,
    ) {
        let n = Vector2::new(alpha.sin(), -alpha.cos());
        let tang = Vector2::new(alpha.cos(), alpha.sin());
        let v_minus = n * normal_speed + tang * tangential;
        let z = impact_matrix(alpha, r);
        let v_plus = z * v_minus;
        prop_assert!((restitution(&v_minus, &v_plus).unwrap() - r).abs() < 1e-9);
        prop_assert!(wrap_half_turn(line_angle(&v_minus, &v_plus).unwrap() - alpha).abs() < 1e-9);
        prop_assert!((e_bar(&v_minus, &v_plus).unwrap() - z).amax() < 1e-9);
    }

    /// The closed-form impact time is a root, and no earlier upcrossing exists.
    #[test]
    fn quadratic_impact_time_is_the_first_upcrossing(
        g0 in -5.0f64..0.0,
        g1 in -5.0f64..5.0,
        g2 in -5.0f64..5.0,
    ) {
        let horizon = 10.0;
        let g = |t: f64| g0 + g1 * t + 0.5 * g2 * t * t;
        match first_upcrossing_quadratic(g0, g1, g2, horizon) {
            Some(t) => {
                prop_assert!(g(t).abs() < 1e-9 * (1.0 + g0.abs() + g1.abs() + g2.abs()));
                for i in 1..1000 {
                    let s = t * i as f64 / 1000.0;
                    prop_assert!(g(s) <= 1e-9, "g({}) = {} > 0 before the root {}", s, g(s), t);
                }
            }
            None => {
                for i in 1..=1000 {
                    let s = horizon * i as f64 / 1000.0;
                    prop_assert!(g(s) <= 1e-9, "missed a crossing at {}", s);
                }
            }
        }
    }
}
