//! The paper's examples as named presets, with the repairs of ERRATA E10 where they do not run as
//! printed. Durations stop before the Zeno accumulations that E10 lists.

use super::plant::{Constraint, LinearPlant, State};
use super::solve::state;
use crate::error::{Error, Result};
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;

/// Gravity (m/s²) of Section V-A and Example 4.
pub const G: f64 = 9.81;

/// The presets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExampleName {
    Ex1,
    Ex2,
    Ex3,
    Ex4,
    Ex5,
    Ex6,
    /// Section V-A, the simulated experiment.
    Va,
}

impl ExampleName {
    pub const ALL: [ExampleName; 7] = [
        ExampleName::Ex1,
        ExampleName::Ex2,
        ExampleName::Ex3,
        ExampleName::Ex4,
        ExampleName::Ex5,
        ExampleName::Ex6,
        ExampleName::Va,
    ];

    pub fn as_str(self) -> &'static str {
        match self {
            ExampleName::Ex1 => "ex1",
            ExampleName::Ex2 => "ex2",
            ExampleName::Ex3 => "ex3",
            ExampleName::Ex4 => "ex4",
            ExampleName::Ex5 => "ex5",
            ExampleName::Ex6 => "ex6",
            ExampleName::Va => "va",
        }
    }
}

impl std::str::FromStr for ExampleName {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        ExampleName::ALL
            .into_iter()
            .find(|e| e.as_str() == s.to_ascii_lowercase())
            .ok_or_else(|| Error::UnknownExample(s.to_string()))
    }
}

/// Which observer of the paper an example uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObserverKind {
    /// (11): unknown α and r.
    Eq11,
    /// (16): known α.
    Eq16,
    /// (19): N masses.
    Eq19,
    /// (20): the hopping robot.
    Eq20,
    /// (22) and Remark 11: several lines.
    Eq22,
}

/// A preset: the plant, its initial state, the observer and the paper's tuning.
#[derive(Debug, Clone)]
pub struct Example {
    pub name: ExampleName,
    pub title: &'static str,
    pub plant: LinearPlant,
    pub x0: State,
    /// Default duration (s), short of the Zeno accumulation (ERRATA E10).
    pub duration_s: f64,
    pub observer: ObserverKind,
    /// The paper's ε (s).
    pub eps: f64,
    /// The paper's observer initialisation (q̂(0), v̂(0)), where it gives one; otherwise None and
    /// the observer is initialised at random from a seed.
    pub init: Option<(Vec<f64>, Vec<f64>)>,
}

fn planar_names(n: usize) -> Vec<String> {
    if n == 1 {
        vec!["q1".into(), "q2".into()]
    } else {
        (1..=n)
            .flat_map(|j| [format!("m{j}_q1"), format!("m{j}_q2")])
            .collect()
    }
}

/// A point mass m = 1 kg under a constant force u in the domain bounded by `lines` (α, f₀, r).
fn point_mass(u: [f64; 2], lines: &[(f64, f64, f64)]) -> LinearPlant {
    let constraints = lines
        .iter()
        .enumerate()
        .map(|(k, &(alpha, f0, r))| Constraint::line(alpha, f0, r, 0, 1, &format!("line{}", k + 1)))
        .collect();
    LinearPlant {
        mass: DVector::from_element(2, 1.0),
        stiffness: DMatrix::zeros(2, 2),
        force: DVector::from_column_slice(&u),
        constraints,
        coord_names: planar_names(1),
        planar_masses: 1,
    }
}

/// Builds a preset.
pub fn example(name: ExampleName) -> Example {
    match name {
        // Example 1: α = π/6, f₀ = −1, r = 0.9, m = 1, u = [0.56, −1]; Zeno at ≈35.9 s (E10).
        ExampleName::Ex1 => Example {
            name,
            title: "Example 1: observer (11), one line, unknown α and r",
            plant: point_mass([0.56, -1.0], &[(PI / 6.0, -1.0, 0.9)]),
            x0: state(&[1.0, 1.0], &[1.0, -1.0]),
            duration_s: 30.0,
            observer: ObserverKind::Eq11,
            eps: 0.3,
            init: None,
        },
        // Example 2: α = π/3, f₀ = −1, r = 0.8, u = [1, −1]; known α; Zeno at ≈18.0 s (E10).
        ExampleName::Ex2 => Example {
            name,
            title: "Example 2: observer (16), one line, known α",
            plant: point_mass([1.0, -1.0], &[(PI / 3.0, -1.0, 0.8)]),
            x0: state(&[-1.0, 1.0], &[1.0, -1.0]),
            duration_s: 16.0,
            observer: ObserverKind::Eq16,
            eps: 0.4,
            init: None,
        },
        // Example 3: three unit masses, unit springs of zero rest length (the printed K), one line
        // α = π/12, f₀ = −1, r = (0.9, 0.95, 0.97); u_j = [0, −1] N per mass (E10).
        ExampleName::Ex3 => {
            let k = DMatrix::from_row_slice(
                6,
                6,
                &[
                    2., 0., -1., 0., -1., 0., //
                    0., 2., 0., -1., 0., -1., //
                    -1., 0., 2., 0., -1., 0., //
                    0., -1., 0., 2., 0., -1., //
                    -1., 0., -1., 0., 2., 0., //
                    0., -1., 0., -1., 0., 2.,
                ],
            );
            let rs = [0.9, 0.95, 0.97];
            let constraints = (0..3)
                .map(|j| Constraint::line(PI / 12.0, -1.0, rs[j], j, 3, &format!("mass{}", j + 1)))
                .collect();
            Example {
                name,
                title: "Example 3: observer (19), three masses coupled by springs",
                plant: LinearPlant {
                    mass: DVector::from_element(6, 1.0),
                    stiffness: k,
                    force: DVector::from_column_slice(&[0., -1., 0., -1., 0., -1.]),
                    constraints,
                    coord_names: planar_names(3),
                    planar_masses: 3,
                },
                x0: state(&[0., 1., 1., 1., 2., 1.], &[0.; 6]),
                duration_s: 30.0,
                observer: ObserverKind::Eq19,
                eps: 0.1,
                init: None,
            }
        }
        // Example 4: hopping robot, m₁ = 2, m₂ = 0.2, κ = 500, r = 0.8, ε = 0.01; ground q₂ ≥ 0,
        // v̇ = −B⁻¹Kq − [g, g], q(0) = [0.5, 0.2] m at rest (E8, E10).
        ExampleName::Ex4 => {
            let (m1, m2, kappa) = (2.0, 0.2, 500.0);
            Example {
                name,
                title: "Example 4: observer (20), hopping robot",
                plant: LinearPlant {
                    mass: DVector::from_column_slice(&[m1, m2]),
                    stiffness: DMatrix::from_row_slice(2, 2, &[kappa, -kappa, -kappa, kappa]),
                    force: DVector::from_column_slice(&[-m1 * G, -m2 * G]),
                    constraints: vec![Constraint {
                        normal: DVector::from_column_slice(&[0.0, -1.0]),
                        offset: 0.0,
                        restitution: 0.8,
                        alpha_rad: None,
                        mass: None,
                        name: "ground".into(),
                    }],
                    coord_names: vec!["q1".into(), "q2".into()],
                    planar_masses: 0,
                },
                x0: state(&[0.5, 0.2], &[0.0, 0.0]),
                duration_s: 1.6,
                observer: ObserverKind::Eq20,
                eps: 0.01,
                init: None,
            }
        }
        // Example 5: α = (0.3, −0.5), f₀ = (−1, −1), r = (0.75, 0.8), u = [0, −1]; Zeno ≈14.2 s.
        ExampleName::Ex5 => Example {
            name,
            title: "Example 5: observer (22), two lines",
            plant: point_mass([0.0, -1.0], &[(0.3, -1.0, 0.75), (-0.5, -1.0, 0.8)]),
            x0: state(&[0.0, 0.0], &[1.0, -1.0]),
            duration_s: 13.0,
            observer: ObserverKind::Eq22,
            eps: 0.1,
            init: None,
        },
        // Example 6: α = (1, −1, π − 0.1) with f₀ = (−1, −1, −1) (E10: the third line's side
        // flipped so that q(0) = 0 is inside), r = (0.95, 0.9, 0.91), u = 0.
        ExampleName::Ex6 => Example {
            name,
            title: "Example 6: Remark 11, three lines",
            plant: point_mass(
                [0.0, 0.0],
                &[(1.0, -1.0, 0.95), (-1.0, -1.0, 0.9), (PI - 0.1, -1.0, 0.91)],
            ),
            x0: state(&[0.0, 0.0], &[1.0, 0.0]),
            duration_s: 30.0,
            observer: ObserverKind::Eq22,
            eps: 0.1,
            init: None,
        },
        // Section V-A: q(0) = [0, 2], v(0) = [0.1, 0], u/m = [0, −9.81], r = 0.9, α = 0, f₀ = 0,
        // ε = 0.1 and the paper's initialisation; Zeno at ≈12.1 s (E10).
        ExampleName::Va => Example {
            name,
            title: "Section V-A: bouncing ball, observer (11)",
            plant: point_mass([0.0, -G], &[(0.0, 0.0, 0.9)]),
            x0: state(&[0.0, 2.0], &[0.1, 0.0]),
            duration_s: 10.5,
            observer: ObserverKind::Eq11,
            eps: 0.1,
            init: Some((vec![0.7643, 0.9650], vec![-0.5050, 0.2014])),
        },
    }
}

/// A ball dropped onto one straight surface: not one of the paper's examples but the scene of a
/// real experiment, as `ricochet render --alpha-deg … --restitution …` films it. The surface is
/// the line sin α q₁ − cos α q₂ ≤ 0 through the origin (the ball's centre at contact), the ball
/// starts at height `height_m` above the origin with horizontal speed `vx_mps` and upward speed
/// `vy_mps` (a toss).
pub fn drop_onto_line(
    alpha_rad: f64,
    restitution: f64,
    height_m: f64,
    (vx_mps, vy_mps): (f64, f64),
) -> Example {
    Example {
        name: ExampleName::Va,
        title: "a ball dropped onto a straight surface",
        plant: point_mass([0.0, -G], &[(alpha_rad, 0.0, restitution)]),
        x0: state(&[0.0, height_m], &[vx_mps, vy_mps]),
        duration_s: 3.0,
        observer: ObserverKind::Eq11,
        eps: 0.05,
        init: None,
    }
}
