//! A solution checker in the manner of the HyEQ toolbox: it verifies a simulated hybrid arc
//! against the plant's data (f, g, C, D) independently of how the arc was computed.
//!
//! - at every jump: q⁺ = q⁻, v⁺ = g(v⁻) (eq. 3), the point on the boundary of the constraint that
//!   was hit, and the impact non-degenerate (cᵀv⁻ > 0, Assumption 1 i);
//! - along every flow: ẋ = f(x), checked by central differences of the flow against the flow map
//!   (a test of the flow that does not reuse its closed form), and the flow from each jump reaching
//!   the recorded state before the next one;
//! - no point of the arc outside the domain by more than `domain_tol_m`.

use super::plant::{LinearPlant, State};
use super::solve::HybridArc;

/// What the checker found; empty `failures` means the arc is a solution.
#[derive(Debug, Clone, Default)]
pub struct CheckReport {
    pub jumps_checked: usize,
    pub flow_points_checked: usize,
    /// Largest distance outside the domain seen (m).
    pub max_violation_m: f64,
    /// Largest relative error of ẋ against f(x) along flows.
    pub max_flow_residual: f64,
    /// Largest error of x⁺ against g(x⁻).
    pub max_jump_residual: f64,
    pub failures: Vec<String>,
}

/// Tolerances of the checker.
#[derive(Debug, Clone)]
pub struct CheckTolerances {
    pub domain_tol_m: f64,
    pub jump_tol: f64,
    pub flow_tol: f64,
    /// Points per flow interval at which ẋ = f(x) is tested.
    pub points_per_flow: usize,
}

impl Default for CheckTolerances {
    fn default() -> Self {
        CheckTolerances {
            // The bound: no point outside the domain by more than 1e-9 m.
            domain_tol_m: 1e-9,
            jump_tol: 1e-9,
            // Central differences with h = 1e-5 s of a smooth flow: truncation ~h², rounding ~1e-11/h.
            flow_tol: 1e-5,
            points_per_flow: 20,
        }
    }
}

fn max_abs_diff(a: &State, b: &State) -> f64 {
    (&a.q - &b.q).amax().max((&a.v - &b.v).amax())
}

/// Checks `arc` against `plant`.
pub fn check_arc(plant: &LinearPlant, arc: &HybridArc, tol: &CheckTolerances) -> CheckReport {
    let mut rep = CheckReport {
        max_violation_m: plant.violation(&arc.x0.q),
        ..CheckReport::default()
    };
    for jmp in &arc.jumps {
        rep.jumps_checked += 1;
        let expected = plant.jump_map(&jmp.before, jmp.constraint);
        let residual = (&expected.v - &jmp.after.v).amax();
        let q_jump = (&jmp.before.q - &jmp.after.q).amax();
        rep.max_jump_residual = rep.max_jump_residual.max(residual).max(q_jump);
        if residual > tol.jump_tol || q_jump > tol.jump_tol {
            rep.failures.push(format!(
                "jump {} at t = {:.9} s: x⁺ differs from g(x⁻) by {residual:e} (velocity), {q_jump:e} (position)",
                jmp.j, jmp.t
            ));
        }
        let c = &plant.constraints[jmp.constraint];
        let on_boundary = c.distance(&jmp.before.q).abs();
        if on_boundary > tol.domain_tol_m {
            rep.failures.push(format!(
                "jump {} at t = {:.9} s is {on_boundary:e} m away from constraint {}",
                jmp.j, jmp.t, c.name
            ));
        }
        if c.normal.dot(&jmp.before.v) <= 0.0 {
            rep.failures.push(format!(
                "jump {} at t = {:.9} s is degenerate (cᵀv⁻ ≤ 0)",
                jmp.j, jmp.t
            ));
        }
        rep.max_violation_m = rep.max_violation_m.max(plant.violation(&jmp.after.q));
    }
    for (w, (ta, tb, x)) in arc.flow_intervals().into_iter().enumerate() {
        let Some(next) = arc.jumps.get(w) else { break };
        let reached = plant.flow(x, tb - ta);
        let gap = max_abs_diff(&reached, &next.before) / (1.0 + next.before.v.amax());
        if gap > tol.jump_tol * 1e3 {
            rep.failures.push(format!(
                "the flow from t = {ta:.6} s does not reach the state recorded before jump {} ({gap:e})",
                next.j
            ));
        }
    }
    let h = 1e-5;
    for (ta, tb, x) in arc.flow_intervals() {
        let len = tb - ta;
        if len <= 4.0 * h {
            continue;
        }
        for i in 0..=tol.points_per_flow {
            let s = i as f64 / tol.points_per_flow as f64 * len;
            let xs = plant.flow(x, s);
            rep.max_violation_m = rep.max_violation_m.max(plant.violation(&xs.q));
            if s < 2.0 * h || s > len - 2.0 * h {
                continue;
            }
            let xp = plant.flow(x, s + h);
            let xm = plant.flow(x, s - h);
            let deriv = State {
                q: (&xp.q - &xm.q) / (2.0 * h),
                v: (&xp.v - &xm.v) / (2.0 * h),
            };
            let f = plant.flow_map(&xs);
            let scale = 1.0 + f.q.amax().max(f.v.amax());
            let res = max_abs_diff(&deriv, &f) / scale;
            rep.flow_points_checked += 1;
            rep.max_flow_residual = rep.max_flow_residual.max(res);
            if res > tol.flow_tol {
                rep.failures.push(format!(
                    "flow at t = {:.6} s: ẋ differs from f(x) by {res:e}",
                    ta + s
                ));
            }
        }
    }
    if rep.max_violation_m > tol.domain_tol_m {
        rep.failures.push(format!(
            "a point lies {:e} m outside the domain",
            rep.max_violation_m
        ));
    }
    rep
}
