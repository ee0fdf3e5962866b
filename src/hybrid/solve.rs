//! Exact hybrid solutions: flows with the exact linear flow, jumps at exact impact times.
//!
//! Impact times are found in closed form for a constant force (the constraint value along a
//! parabola is a quadratic in t) and, for spring systems, by scanning the exact flow with a step
//! much shorter than the fastest period and refining the bracketed root by bisection to 1e-12 s.
//! A local maximum of the constraint value inside a scan step (a graze) is found too, so that no
//! crossing is missed.
//!
//! Impacts that accumulate (Zeno behaviour, ERRATA E10) are detected and reported as the reason
//! the solution stopped, so a run never loops forever.

use super::plant::{LinearPlant, State};
use nalgebra::{DMatrix, DVector};

/// One jump of a hybrid solution.
#[derive(Debug, Clone)]
pub struct Jump {
    /// Ordinary time t of the jump (s).
    pub t: f64,
    /// Jump counter j after the jump (1 for the first impact).
    pub j: usize,
    /// Index of the constraint that was hit.
    pub constraint: usize,
    /// State just before the jump, x(t, j−1).
    pub before: State,
    /// State just after the jump, x(t, j).
    pub after: State,
}

/// Why a solution stopped.
#[derive(Debug, Clone, PartialEq)]
pub enum StopReason {
    /// The requested final time was reached.
    EndTime,
    /// Impacts accumulate (Zeno): intervals between impacts shrank below the minimum dwell time.
    /// `accumulation_t` is the extrapolated accumulation time (s).
    Zeno { accumulation_t: f64 },
    /// The maximum number of jumps was reached.
    MaxJumps,
    /// The initial state is outside the domain.
    InitialStateOutside { distance_m: f64 },
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StopReason::EndTime => write!(f, "reached the end time"),
            StopReason::Zeno { accumulation_t } => {
                write!(
                    f,
                    "impacts accumulate (Zeno) at ≈{accumulation_t:.3} s; shorten --duration"
                )
            }
            StopReason::MaxJumps => write!(f, "reached the maximum number of impacts"),
            StopReason::InitialStateOutside { distance_m } => {
                write!(
                    f,
                    "the initial state is {distance_m:e} m outside the domain"
                )
            }
        }
    }
}

/// A hybrid arc: the initial state and every jump; the flow between them is the plant's exact flow.
#[derive(Debug, Clone)]
pub struct HybridArc {
    pub t0: f64,
    pub x0: State,
    pub jumps: Vec<Jump>,
    /// The time the solution reached (s).
    pub t_end: f64,
    pub stop: StopReason,
}

impl HybridArc {
    /// The state at time t (after any jump at exactly t), by the exact flow from the last jump.
    pub fn state_at(&self, plant: &LinearPlant, t: f64) -> State {
        let (ts, x) = self.last_jump_at_or_before(t);
        plant.flow(x, t - ts)
    }

    /// The start time and state of the flow interval that contains t (jumps at t count as before).
    pub fn last_jump_at_or_before(&self, t: f64) -> (f64, &State) {
        let idx = self.jumps.partition_point(|jmp| jmp.t <= t);
        if idx == 0 {
            (self.t0, &self.x0)
        } else {
            let jmp = &self.jumps[idx - 1];
            (jmp.t, &jmp.after)
        }
    }

    /// The flow intervals [t_start, t_end] with their initial states.
    pub fn flow_intervals(&self) -> Vec<(f64, f64, &State)> {
        let mut out = Vec::with_capacity(self.jumps.len() + 1);
        let mut t = self.t0;
        let mut x = &self.x0;
        for jmp in &self.jumps {
            out.push((t, jmp.t, x));
            t = jmp.t;
            x = &jmp.after;
        }
        out.push((t, self.t_end, x));
        out
    }
}

/// Settings of the solver.
#[derive(Debug, Clone)]
pub struct SolveOptions {
    /// Final time (s).
    pub t_end: f64,
    /// Stop as Zeno when two consecutive impacts are closer than this (s).
    pub min_dwell_s: f64,
    /// Hard cap on the number of jumps.
    pub max_jumps: usize,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions {
            t_end: 10.0,
            min_dwell_s: 1e-6,
            max_jumps: 100_000,
        }
    }
}

/// Tolerance on impact times for the bracketing root finder (s).
pub const ROOT_TOL_S: f64 = 1e-12;

/// Simulates the plant from (t0, x0) with exact flows and jumps.
pub fn solve(plant: &LinearPlant, t0: f64, x0: State, opts: &SolveOptions) -> HybridArc {
    let mut arc = HybridArc {
        t0,
        x0: x0.clone(),
        jumps: Vec::new(),
        t_end: t0,
        stop: StopReason::EndTime,
    };
    let outside = plant.violation(&x0.q);
    if outside > 1e-9 {
        arc.stop = StopReason::InitialStateOutside {
            distance_m: outside,
        };
        return arc;
    }
    let scanner = if plant.is_free() {
        None
    } else {
        Some(Scanner::new(plant))
    };
    let mut t = t0;
    let mut x = x0;
    loop {
        let horizon = opts.t_end - t;
        let next = match &scanner {
            None => next_impact_free(plant, &x, horizon),
            Some(s) => s.next_impact(plant, &x, horizon),
        };
        let Some((dt, k)) = next else {
            arc.t_end = opts.t_end;
            arc.stop = StopReason::EndTime;
            return arc;
        };
        let t_hit = t + dt;
        let before = plant.flow(&x, dt);
        // Accumulation: the dwell since the previous impact is below the threshold.
        if dt < opts.min_dwell_s && !arc.jumps.is_empty() {
            arc.t_end = t;
            arc.stop = StopReason::Zeno {
                accumulation_t: extrapolate_accumulation(&arc.jumps, t_hit),
            };
            return arc;
        }
        if arc.jumps.len() >= opts.max_jumps {
            arc.t_end = t;
            arc.stop = StopReason::MaxJumps;
            return arc;
        }
        let mut after = plant.jump_map(&before, k);
        // Project the position onto the boundary: the root is exact to ROOT_TOL_S, and rounding
        // must not leave the point a hair outside the domain.
        let c = &plant.constraints[k];
        let excess = c.value(&after.q);
        if excess > 0.0 {
            let n2 = c.normal.norm_squared();
            after.q -= &c.normal * (excess / n2);
        }
        arc.jumps.push(Jump {
            t: t_hit,
            j: arc.jumps.len() + 1,
            constraint: k,
            before,
            after: after.clone(),
        });
        t = t_hit;
        x = after;
    }
}

/// Geometric extrapolation of the accumulation time from the last impact intervals.
fn extrapolate_accumulation(jumps: &[Jump], t_next: f64) -> f64 {
    let n = jumps.len();
    if n < 2 {
        return t_next;
    }
    let d1 = jumps[n - 1].t - jumps[n - 2].t;
    let d2 = t_next - jumps[n - 1].t;
    let rho = d2 / d1;
    if rho > 0.0 && rho < 1.0 {
        t_next + d2 * rho / (1.0 - rho)
    } else {
        t_next
    }
}

/// Smallest t in (0, horizon] where g(t) = g0 + g1 t + ½ g2 t² crosses zero upwards (g' > 0).
pub fn first_upcrossing_quadratic(g0: f64, g1: f64, g2: f64, horizon: f64) -> Option<f64> {
    let mut roots: Vec<f64> = Vec::with_capacity(2);
    let a = 0.5 * g2;
    if a == 0.0 {
        if g1 != 0.0 {
            roots.push(-g0 / g1);
        }
    } else {
        let disc = g1 * g1 - 4.0 * a * g0;
        if disc < 0.0 {
            return None;
        }
        // Numerically stable pair of roots.
        let sq = disc.sqrt();
        let sign = if g1 >= 0.0 { 1.0 } else { -1.0 };
        let qq = -0.5 * (g1 + sign * sq);
        if qq != 0.0 {
            roots.push(qq / a);
            roots.push(g0 / qq);
        } else {
            roots.push(0.0);
        }
    }
    roots
        .into_iter()
        .filter(|&t| t > 0.0 && t <= horizon && g1 + g2 * t > 0.0)
        .fold(None, |best: Option<f64>, t| {
            Some(best.map_or(t, |b| b.min(t)))
        })
}

/// Next impact of a free plant (K = 0): closed form per constraint, the earliest wins.
fn next_impact_free(plant: &LinearPlant, x: &State, horizon: f64) -> Option<(f64, usize)> {
    let a = plant.force.component_div(&plant.mass);
    let mut best: Option<(f64, usize)> = None;
    for (k, c) in plant.constraints.iter().enumerate() {
        let g0 = c.value(&x.q);
        let g1 = c.normal.dot(&x.v);
        let g2 = c.normal.dot(&a);
        if let Some(t) = first_upcrossing_quadratic(g0.min(0.0), g1, g2, horizon) {
            if best.is_none_or(|(bt, _)| t < bt) {
                best = Some((t, k));
            }
        }
    }
    best
}

/// The scan of the exact flow for spring systems.
struct Scanner {
    step: f64,
    phi_step: DMatrix<f64>,
    generator: DMatrix<f64>,
}

impl Scanner {
    fn new(plant: &LinearPlant) -> Self {
        let omega = plant.max_angular_frequency().max(1e-3);
        // 400 steps per fastest period: a graze between two scan points is still caught by the
        // extremum test below, so the step only has to resolve one extremum per step.
        let step = (2.0 * std::f64::consts::PI / omega / 400.0).min(0.01);
        let generator = plant.augmented_flow_matrix();
        Scanner {
            step,
            phi_step: (&generator * step).exp(),
            generator,
        }
    }

    fn next_impact(&self, plant: &LinearPlant, x0: &State, horizon: f64) -> Option<(f64, usize)> {
        let mut t = 0.0;
        let mut x = x0.clone();
        let mut first = true;
        while t < horizon {
            let h = self.step.min(horizon - t);
            let x1 = if h == self.step {
                plant.apply_transition(&self.phi_step, &x)
            } else {
                plant.flow(&x, h)
            };
            let mut best: Option<(f64, usize)> = None;
            for (k, c) in plant.constraints.iter().enumerate() {
                let g_a = if first {
                    c.value(&x.q).min(0.0)
                } else {
                    c.value(&x.q)
                };
                let g_b = c.value(&x1.q);
                let s_a = c.normal.dot(&x.v);
                let s_b = c.normal.dot(&x1.v);
                let bracket = if g_a <= 0.0 && g_b > 0.0 {
                    Some(h)
                } else if s_a > 0.0 && s_b < 0.0 {
                    // A maximum inside the step: find it (root of the normal speed) and test it.
                    let tm = self.bisect(&x, h, |xs| c.normal.dot(&xs.v) > 0.0, plant);
                    let xm = plant.flow(&x, tm);
                    (c.value(&xm.q) > 0.0).then_some(tm)
                } else {
                    None
                };
                if let Some(hi) = bracket {
                    // Root of the constraint value on (0, hi]: inside before, outside after.
                    let tr = self.bisect(&x, hi, |xs| c.value(&xs.q) <= 0.0, plant);
                    if best.is_none_or(|(bt, _)| tr < bt) {
                        best = Some((tr, k));
                    }
                }
            }
            if let Some((tr, k)) = best {
                return Some((t + tr, k));
            }
            if t + h <= t {
                // The horizon is closer than rounding can step: nothing more to find.
                break;
            }
            t += h;
            x = x1;
            first = false;
        }
        None
    }

    /// Bisection on (0, hi] for the last time where `inside` holds along the exact flow from x.
    fn bisect(
        &self,
        x: &State,
        hi: f64,
        inside: impl Fn(&State) -> bool,
        plant: &LinearPlant,
    ) -> f64 {
        let (mut lo, mut hi) = (0.0, hi);
        while hi - lo > ROOT_TOL_S {
            let mid = 0.5 * (lo + hi);
            let xm = plant.apply_transition(&(&self.generator * mid).exp(), x);
            if inside(&xm) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }
}

/// Convenience: a plant state from slices.
pub fn state(q: &[f64], v: &[f64]) -> State {
    State {
        q: DVector::from_column_slice(q),
        v: DVector::from_column_slice(v),
    }
}
