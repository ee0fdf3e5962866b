//! Air drag on a ball in flight (pure): the flow q̇ = v, v̇ = g − k‖v‖v between impacts, with
//! k = g / v_t² (1/m) for a terminal speed v_t = √(2mg / (ρ C_d A)).
//!
//! This departs from the paper, whose flow (eq. 5a) is linear, B q̈ + K q = u: a light ball
//! (a table-tennis ball's v_t is about 9 m/s, so at 3 m/s the drag is 11 % of its weight) does
//! not fly a parabola, and a drag-free model reads its restitution low by 0.02–0.06. The jump
//! map (3) is unchanged: drag acts between impacts only.
//!
//! Here: the ball presets, the flight integrated by RK4 ([`fly`]), the closed forms of a vertical
//! flight (for the acoustic r), and a hybrid arc with drag for the renderer ([`DragArc`]).

use crate::error::{num, Error, Result};
use crate::hybrid::{HybridArc, Jump, LinearPlant, State, StopReason};
use crate::scale::GRAVITY_MPS2;

/// Air density at 20 °C and sea level (kg/m³).
pub const AIR_DENSITY_KG_M3: f64 = 1.204;

/// A kind of ball: its size, mass and a typical drag coefficient at drop-test speeds
/// (Reynolds numbers 10⁴–10⁵, below the drag crisis).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Ball {
    pub name: &'static str,
    pub diameter_m: f64,
    pub mass_kg: f64,
    pub drag_coefficient: f64,
}

/// The presets of `--ball` (ITTF, ITF, R&A, FIFA, FIBA and common toy-ball sizes).
pub const BALLS: [Ball; 7] = [
    Ball {
        name: "table-tennis",
        diameter_m: 0.040,
        mass_kg: 0.0027,
        drag_coefficient: 0.45,
    },
    Ball {
        name: "tennis",
        diameter_m: 0.067,
        mass_kg: 0.058,
        drag_coefficient: 0.55,
    },
    Ball {
        name: "golf",
        diameter_m: 0.0427,
        mass_kg: 0.0459,
        drag_coefficient: 0.45,
    },
    Ball {
        name: "rubber",
        diameter_m: 0.045,
        mass_kg: 0.045,
        drag_coefficient: 0.47,
    },
    Ball {
        name: "squash",
        diameter_m: 0.040,
        mass_kg: 0.024,
        drag_coefficient: 0.47,
    },
    Ball {
        name: "football",
        diameter_m: 0.22,
        mass_kg: 0.43,
        drag_coefficient: 0.47,
    },
    Ball {
        name: "basketball",
        diameter_m: 0.24,
        mass_kg: 0.62,
        drag_coefficient: 0.47,
    },
];

impl Ball {
    /// The preset called `name` (case-insensitive).
    pub fn named(name: &str) -> Result<Ball> {
        let wanted = name.to_ascii_lowercase();
        BALLS
            .iter()
            .copied()
            .find(|b| b.name == wanted)
            .ok_or_else(|| {
                let names: Vec<&str> = BALLS.iter().map(|b| b.name).collect();
                Error::invalid("ball", name, format!("one of {}", names.join(", ")))
            })
    }

    /// A ball of this diameter with a given mass and the preset's drag coefficient.
    pub fn with_mass(self, mass_kg: f64) -> Result<Ball> {
        if !(mass_kg.is_finite() && mass_kg > 0.0 && mass_kg < 100.0) {
            return Err(Error::invalid(
                "ball-mass",
                num(mass_kg),
                "the ball's mass in kilograms, e.g. 0.0027 (table tennis)",
            ));
        }
        Ok(Ball { mass_kg, ..self })
    }

    /// v_t = √(2mg / (ρ C_d A)) (m/s).
    pub fn terminal_speed_mps(&self) -> f64 {
        let area = std::f64::consts::PI * (self.diameter_m / 2.0).powi(2);
        (2.0 * self.mass_kg * GRAVITY_MPS2 / (AIR_DENSITY_KG_M3 * self.drag_coefficient * area))
            .sqrt()
    }
}

/// The ball's diameter and its preset from `--ball`, `--ball-diameter` and `--ball-mass`: no
/// `--ball` is a table-tennis ball when the diameter is not given or is its 0.04 m, and an
/// unknown kind (no typical drag) otherwise.
pub fn ball_settings(
    name: Option<&str>,
    diameter_m: Option<f64>,
    mass_kg: Option<f64>,
) -> Result<(f64, Option<Ball>)> {
    let table_tennis = BALLS[0];
    let preset = match (name, diameter_m) {
        (Some(n), _) => Some(Ball::named(n)?),
        (None, None) => Some(table_tennis),
        (None, Some(d)) if (d - table_tennis.diameter_m).abs() < 5e-4 => Some(table_tennis),
        (None, Some(_)) => None,
    };
    let diameter = diameter_m.or(preset.map(|b| b.diameter_m)).unwrap_or(0.04);
    if !(diameter.is_finite() && diameter > 0.0 && diameter < 2.0) {
        return Err(Error::invalid(
            "ball-diameter",
            diameter,
            "the ball's diameter in metres, e.g. 0.04 (table tennis), 0.067 (tennis)",
        ));
    }
    let ball = match (preset, mass_kg) {
        (Some(b), Some(m)) => Some(
            Ball {
                diameter_m: diameter,
                ..b
            }
            .with_mass(m)?,
        ),
        (Some(b), None) => Some(Ball {
            diameter_m: diameter,
            ..b
        }),
        (None, Some(m)) => Some(
            Ball {
                name: "given",
                diameter_m: diameter,
                mass_kg: m,
                drag_coefficient: 0.47,
            }
            .with_mass(m)?,
        ),
        (None, None) => None,
    };
    Ok((diameter, ball))
}

/// k = g / v_t² (1/m): the drag deceleration is k‖v‖² along −v. 0 for an infinite v_t.
pub fn drag_constant(terminal_speed_mps: f64) -> f64 {
    if terminal_speed_mps.is_finite() {
        GRAVITY_MPS2 / (terminal_speed_mps * terminal_speed_mps)
    } else {
        0.0
    }
}

/// v_t = √(g / k) (m/s); infinite for k = 0.
pub fn terminal_speed(k: f64) -> f64 {
    if k > 0.0 {
        (GRAVITY_MPS2 / k).sqrt()
    } else {
        f64::INFINITY
    }
}

/// v̇ = g − k‖v‖v.
pub fn acceleration(g: [f64; 2], k: f64, v: [f64; 2]) -> [f64; 2] {
    // √(x² + y²), not hypot: speeds never come near overflow, and hypot was a seventh of an
    // analysis's time.
    let s = k * (v[0] * v[0] + v[1] * v[1]).sqrt();
    [g[0] - s * v[0], g[1] - s * v[1]]
}

/// The largest RK4 step (s). The flow changes on the time scale v_t/g (0.9 s for a table-tennis
/// ball, longer for every other), so RK4's error with 5 ms steps is tiny: 4·10⁻⁹ m at the end of
/// a 0.4 s flight of a table-tennis ball (the unit test bounds it by 10⁻⁷ m), against 10⁻⁴ m for
/// a tenth of a pixel at 1000 px/m.
const MAX_STEP_S: f64 = 5e-3;

/// The longest flight [`fly`] integrates (s).
const MAX_FLIGHT_S: f64 = 60.0;

fn rk4_step(g: [f64; 2], k: f64, q: [f64; 2], v: [f64; 2], h: f64) -> ([f64; 2], [f64; 2]) {
    let add = |a: [f64; 2], b: [f64; 2], s: f64| [a[0] + s * b[0], a[1] + s * b[1]];
    let a1 = acceleration(g, k, v);
    let v2 = add(v, a1, h / 2.0);
    let a2 = acceleration(g, k, v2);
    let v3 = add(v, a2, h / 2.0);
    let a3 = acceleration(g, k, v3);
    let v4 = add(v, a3, h);
    let a4 = acceleration(g, k, v4);
    let q = [0, 1].map(|i| q[i] + h / 6.0 * (v[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]));
    let v = [0, 1].map(|i| v[i] + h / 6.0 * (a1[i] + 2.0 * a2[i] + 2.0 * a3[i] + a4[i]));
    (q, v)
}

/// The state s seconds after (q, v) (s < 0: before), in free flight under g with drag k.
/// Closed form (a parabola) for k = 0.
pub fn fly(g: [f64; 2], k: f64, q: [f64; 2], v: [f64; 2], s: f64) -> ([f64; 2], [f64; 2]) {
    if k == 0.0 {
        return (
            [0, 1].map(|i| q[i] + v[i] * s + 0.5 * g[i] * s * s),
            [0, 1].map(|i| v[i] + g[i] * s),
        );
    }
    // A flight of more than a minute is no flight of a bouncing ball (a diverged search): NaN
    // rather than millions of steps.
    if s.is_nan() || s.abs() > MAX_FLIGHT_S {
        return ([f64::NAN; 2], [f64::NAN; 2]);
    }
    let steps = (s.abs() / MAX_STEP_S).ceil().max(1.0) as usize;
    let h = s / steps as f64;
    let (mut q, mut v) = (q, v);
    for _ in 0..steps {
        (q, v) = rk4_step(g, k, q, v, h);
    }
    (q, v)
}

/// [`fly`] to each of `offsets` (s from the start state, any order), in one sweep each way.
///
/// Each sweep takes equal RK4 steps of at most [`MAX_STEP_S`] to its farthest offset, and reads
/// the offsets between two steps off the cubic Hermite through the states at both ends: its
/// error, h⁴/384 · |q⁗|, is under 10⁻⁹ m for a table-tennis ball (|q⁗| ≈ 2k(|a|² + |v||ȧ|),
/// about 30 m/s⁴) — so frames closer than a step cost no steps of their own.
pub fn fly_to_each(
    g: [f64; 2],
    k: f64,
    q: [f64; 2],
    v: [f64; 2],
    offsets: &[f64],
) -> Vec<[f64; 2]> {
    let [each] = fly_each_to_each([g], k, [q], [v], offsets);
    each
}

/// [`fly_to_each`] for `M` flights at once (each its own g, start and velocity; the same drag
/// and offsets), stepped side by side: each flight's arithmetic is exactly what it is alone, and
/// the flights' independent steps overlap in the processor — how a Jacobian's shifted flights
/// are flown.
pub fn fly_each_to_each<const M: usize>(
    g: [[f64; 2]; M],
    k: f64,
    q: [[f64; 2]; M],
    v: [[f64; 2]; M],
    offsets: &[f64],
) -> [Vec<[f64; 2]>; M] {
    let mut order: Vec<usize> = (0..offsets.len()).collect();
    order.sort_by(|&a, &b| offsets[a].total_cmp(&offsets[b]));
    let mut out: [Vec<[f64; 2]>; M] = std::array::from_fn(|_| vec![[0.0; 2]; offsets.len()]);
    if k == 0.0 {
        for (l, lane) in out.iter_mut().enumerate() {
            for (o, &s) in lane.iter_mut().zip(offsets) {
                *o = fly(g[l], 0.0, q[l], v[l], s).0;
            }
        }
        return out;
    }
    // Forward through the non-negative offsets, backward through the negative ones.
    let split = order.partition_point(|&i| offsets[i] < 0.0);
    let forward: Vec<usize> = order[split..].to_vec();
    let backward: Vec<usize> = order[..split].iter().rev().copied().collect();
    for sweep in [forward, backward] {
        let Some(&last) = sweep.last() else {
            continue;
        };
        let span = offsets[last];
        if span.is_nan() || span.abs() > MAX_FLIGHT_S {
            for lane in &mut out {
                for &i in &sweep {
                    lane[i] = [f64::NAN; 2];
                }
            }
            continue;
        }
        let steps = (span.abs() / MAX_STEP_S).ceil().max(1.0);
        let h = span / steps;
        let mut s0 = 0.0;
        let mut x0: [([f64; 2], [f64; 2]); M] = std::array::from_fn(|l| (q[l], v[l]));
        let mut x1: [([f64; 2], [f64; 2]); M] =
            std::array::from_fn(|l| rk4_step(g[l], k, q[l], v[l], h));
        for &i in &sweep {
            // The step whose end is at or beyond this offset (by magnitude).
            while (offsets[i] - s0).abs() > h.abs() * (1.0 + 1e-12) {
                s0 += h;
                x0 = x1;
                x1 = std::array::from_fn(|l| rk4_step(g[l], k, x0[l].0, x0[l].1, h));
            }
            for (l, lane) in out.iter_mut().enumerate() {
                lane[i] = hermite(x0[l], x1[l], h, (offsets[i] - s0) / h);
            }
        }
    }
    out
}

/// The cubic Hermite position at θ ∈ [0, 1] of a step of `h` s from state `a` to state `b`.
fn hermite(a: ([f64; 2], [f64; 2]), b: ([f64; 2], [f64; 2]), h: f64, theta: f64) -> [f64; 2] {
    let (t2, t3) = (theta * theta, theta * theta * theta);
    let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
    let h10 = t3 - 2.0 * t2 + theta;
    let h01 = -2.0 * t3 + 3.0 * t2;
    let h11 = t3 - t2;
    [0, 1].map(|i| h00 * a.0[i] + h10 * h * a.1[i] + h01 * b.0[i] + h11 * h * b.1[i])
}

/// A vertical flight with quadratic drag, in closed form (v_t the terminal speed, m/s).
///
/// Rising from speed u: t_up = (v_t/g) atan(u/v_t), height h = (v_t²/2g) ln(1 + u²/v_t²).
/// Falling from h: t_down = (v_t/g) acosh(e^{gh/v_t²}), landing at w = v_t √(1 − e^{−2gh/v_t²}),
/// which with the rise's h is w = u / √(1 + u²/v_t²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VerticalFlight {
    pub terminal_speed_mps: f64,
}

impl VerticalFlight {
    /// Time from launch at `u` (m/s, upward) to landing back at the launch height (s).
    pub fn flight_time(&self, u: f64) -> f64 {
        let (vt, g) = (self.terminal_speed_mps, GRAVITY_MPS2);
        if !vt.is_finite() {
            return 2.0 * u / g;
        }
        let x = u / vt;
        vt / g * (x.atan() + (1.0 + x * x).sqrt().acosh())
    }

    /// The landing speed of a flight launched at `u` (m/s).
    pub fn landing_speed(&self, u: f64) -> f64 {
        let vt = self.terminal_speed_mps;
        if !vt.is_finite() {
            return u;
        }
        u / (1.0 + (u / vt).powi(2)).sqrt()
    }

    /// The launch speed (m/s) whose flight lasts `t` seconds: the inverse of
    /// [`Self::flight_time`], which increases with u (bisection to 10⁻¹² relative).
    pub fn launch_speed(&self, t: f64) -> Option<f64> {
        if !(t.is_finite() && t > 0.0) {
            return None;
        }
        let drag_free = 0.5 * GRAVITY_MPS2 * t;
        if !self.terminal_speed_mps.is_finite() {
            return Some(drag_free);
        }
        // Drag shortens every flight, so the drag-free speed is a lower bound; the flight time
        // grows at least like (v_t/g)·ln(u) for large u, so doubling brackets the root.
        let (mut lo, mut hi) = (drag_free, 2.0 * drag_free);
        while self.flight_time(hi) < t {
            lo = hi;
            hi *= 2.0;
            if hi > 1e6 {
                return None;
            }
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if self.flight_time(mid) < t {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi - lo <= 1e-12 * hi {
                break;
            }
        }
        Some(0.5 * (lo + hi))
    }
}

/// A hybrid arc of one point mass whose flights have drag: the plant's constraints and jump map
/// (eq. 3), the flow of [`fly`]. States are stored every [`NODE_S`] so that any time is a short
/// integration away.
#[derive(Debug, Clone)]
pub struct DragArc {
    pub g: [f64; 2],
    pub k: f64,
    pub jumps: Vec<Jump>,
    pub t_end: f64,
    /// (t, q, v) every NODE_S within each flight, and at each jump's after-state.
    nodes: Vec<(f64, [f64; 2], [f64; 2])>,
    /// Where the bounces accumulated (the ball rests on the surface from there), if they did.
    pub rest: Option<(f64, [f64; 2])>,
}

/// The spacing of stored states (s).
const NODE_S: f64 = 2e-3;
/// Bounces whose normal speed falls below this (m/s) end the sequence: the ball rests.
const REST_SPEED_MPS: f64 = 0.02;

fn state2(x: &State) -> ([f64; 2], [f64; 2]) {
    ([x.q[0], x.q[1]], [x.v[0], x.v[1]])
}

impl DragArc {
    /// Simulates a single planar mass of `plant` from x0 at t = 0 to `t_end` with drag `k`
    /// (gravity from the plant's force). Errors for a plant that is not one free planar mass.
    pub fn solve(plant: &LinearPlant, x0: &State, k: f64, t_end: f64) -> Result<DragArc> {
        if plant.dim() != 2 || !plant.is_free() || plant.planar_masses != 1 {
            return Err(Error::invalid(
                "drag",
                num(k),
                "drag is modelled for one free ball (a dropped ball or Section V-A)",
            ));
        }
        let g = [
            plant.force[0] / plant.mass[0],
            plant.force[1] / plant.mass[1],
        ];
        let (mut q, mut v) = state2(x0);
        let mut t = 0.0;
        let mut arc = DragArc {
            g,
            k,
            jumps: Vec::new(),
            t_end,
            nodes: vec![(0.0, q, v)],
            rest: None,
        };
        let value = |c: usize, q: [f64; 2]| {
            let n = &plant.constraints[c].normal;
            n[0] * q[0] + n[1] * q[1] + plant.constraints[c].offset
        };
        while t < t_end {
            let h = NODE_S.min(t_end - t);
            let (q1, v1) = fly(g, k, q, v, h);
            let hit = (0..plant.constraints.len())
                .filter(|&c| value(c, q1) > 0.0)
                .map(|c| (c, Self::crossing(&|s| value(c, fly(g, k, q, v, s).0), h)))
                .min_by(|a, b| a.1.total_cmp(&b.1));
            let Some((c, s)) = hit else {
                (q, v, t) = (q1, v1, t + h);
                arc.nodes.push((t, q, v));
                continue;
            };
            let (qi, vi) = fly(g, k, q, v, s);
            let before = State {
                q: nalgebra::DVector::from_column_slice(&qi),
                v: nalgebra::DVector::from_column_slice(&vi),
            };
            let after = plant.jump_map(&before, c);
            let normal_speed = plant.constraints[c].normal.dot(&before.v).abs();
            t += s;
            if normal_speed < REST_SPEED_MPS {
                arc.rest = Some((t, qi));
                arc.nodes.push((t, qi, [0.0; 2]));
                break;
            }
            (q, v) = state2(&after);
            arc.jumps.push(Jump {
                t,
                j: arc.jumps.len() + 1,
                constraint: c,
                before,
                after,
            });
            arc.nodes.push((t, q, v));
        }
        Ok(arc)
    }

    /// The first s in (0, h] where f crosses from ≤ 0 to > 0 (f(h) > 0), by bisection.
    fn crossing(f: &dyn Fn(f64) -> f64, h: f64) -> f64 {
        let (mut lo, mut hi) = (0.0, h);
        while hi - lo > 1e-13 {
            let mid = 0.5 * (lo + hi);
            if f(mid) > 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        hi
    }

    /// The state at time t (after any jump at exactly t).
    pub fn state_at(&self, t: f64) -> ([f64; 2], [f64; 2]) {
        if let Some((tr, qr)) = self.rest {
            if t >= tr {
                return (qr, [0.0; 2]);
            }
        }
        let i = self.nodes.partition_point(|n| n.0 <= t).max(1) - 1;
        let (tn, q, v) = self.nodes[i];
        fly(self.g, self.k, q, v, t - tn)
    }
}

/// An exact trajectory: the plant's own flow (the paper's), or one ball's flights with drag.
#[derive(Debug, Clone)]
pub enum Motion {
    Free(HybridArc),
    Drag(DragArc),
}

impl Motion {
    pub fn jumps(&self) -> &[Jump] {
        match self {
            Motion::Free(a) => &a.jumps,
            Motion::Drag(a) => &a.jumps,
        }
    }

    /// The time the solution reached (s).
    pub fn t_end(&self) -> f64 {
        match self {
            Motion::Free(a) => a.t_end,
            Motion::Drag(a) => a.t_end,
        }
    }

    /// Why the solution stopped: with drag, accumulating bounces end in rest (a Zeno stop).
    pub fn stop(&self) -> StopReason {
        match self {
            Motion::Free(a) => a.stop.clone(),
            Motion::Drag(a) => match a.rest {
                Some((t, _)) => StopReason::Zeno { accumulation_t: t },
                None => StopReason::EndTime,
            },
        }
    }

    /// The state at t (after any jump at exactly t).
    pub fn state_at(&self, plant: &LinearPlant, t: f64) -> State {
        match self {
            Motion::Free(a) => a.state_at(plant, t),
            Motion::Drag(a) => {
                let (q, v) = a.state_at(t);
                State {
                    q: nalgebra::DVector::from_column_slice(&q),
                    v: nalgebra::DVector::from_column_slice(&v),
                }
            }
        }
    }

    /// Position and velocity of a single ball at t (m, m/s).
    pub fn position_velocity(&self, plant: &LinearPlant, t: f64) -> ([f64; 2], [f64; 2]) {
        match self {
            Motion::Free(a) => {
                let x = a.state_at(plant, t);
                ([x.q[0], x.q[1]], [x.v[0], x.v[1]])
            }
            Motion::Drag(a) => a.state_at(t),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: [f64; 2] = [0.0, -GRAVITY_MPS2];

    #[test]
    fn presets_have_the_published_terminal_speeds() {
        // Table tennis 8–9 m/s, tennis 20–25 m/s (the ranges).
        let tt = Ball::named("table-tennis").unwrap().terminal_speed_mps();
        assert!((8.0..9.5).contains(&tt), "{tt}");
        let tennis = Ball::named("Tennis").unwrap().terminal_speed_mps();
        assert!((20.0..25.0).contains(&tennis), "{tennis}");
        assert!(Ball::named("golf").unwrap().terminal_speed_mps() > 30.0);
        assert!(Ball::named("cricket").is_err());
        assert!(Ball::named("golf").unwrap().with_mass(-1.0).is_err());
        let light = Ball::named("tennis").unwrap().with_mass(0.029).unwrap();
        assert!((light.terminal_speed_mps() - tennis / 2f64.sqrt()).abs() < 1e-9);
        assert!((terminal_speed(drag_constant(8.5)) - 8.5).abs() < 1e-12);
        assert_eq!(drag_constant(f64::INFINITY), 0.0);
    }

    #[test]
    fn the_integrated_vertical_flight_matches_the_closed_form() {
        let vt = 8.5;
        let k = drag_constant(vt);
        let flight = VerticalFlight {
            terminal_speed_mps: vt,
        };
        for u in [0.5, 2.0, 4.0, 7.0] {
            let t = flight.flight_time(u);
            let (q, v) = fly(G, k, [0.0, 0.0], [0.0, u], t);
            assert!(q[1].abs() < 1e-7, "u {u}: lands at {}", q[1]);
            assert!((-v[1] - flight.landing_speed(u)).abs() < 1e-7, "u {u}");
            // Drag shortens the flight and the landing is slower than the launch.
            assert!(t < 2.0 * u / GRAVITY_MPS2 && flight.landing_speed(u) < u);
            let back = flight.launch_speed(t).unwrap();
            assert!((back - u).abs() < 1e-9 * u, "{back} for {u}");
        }
        // No drag: T = 2u/g, and fly is the parabola.
        let free = VerticalFlight {
            terminal_speed_mps: f64::INFINITY,
        };
        assert!((free.launch_speed(0.4).unwrap() - 0.2 * GRAVITY_MPS2).abs() < 1e-12);
        assert_eq!(free.landing_speed(3.0), 3.0);
        assert_eq!(flight.launch_speed(0.0), None);
        assert_eq!(flight.launch_speed(f64::NAN), None);
    }

    #[test]
    fn a_flight_of_no_bouncing_ball_is_nan_at_once() {
        // A diverged search once asked for a flight of 10³⁰⁰ s: millions of steps, a hang.
        for s in [f64::INFINITY, -1e300, 1e10, f64::NAN] {
            let (q, v) = fly(G, 0.1, [0.0; 2], [1.0, 1.0], s);
            assert!(q[0].is_nan() && v[1].is_nan(), "{s}");
        }
        assert!(fly(G, 0.1, [0.0; 2], [1.0, 1.0], 59.0).0[0].is_finite());
    }

    #[test]
    fn flying_backward_undoes_flying_forward_and_each_offset_is_reached() {
        let k = drag_constant(9.0);
        let (q, v) = fly(G, k, [0.1, 0.2], [1.0, 3.0], 0.37);
        let (q0, v0) = fly(G, k, q, v, -0.37);
        assert!((q0[0] - 0.1).abs() < 1e-10 && (q0[1] - 0.2).abs() < 1e-10);
        assert!((v0[0] - 1.0).abs() < 1e-10 && (v0[1] - 3.0).abs() < 1e-10);
        // Far apart, and frames 240 and 60 a second either side of a time off the frames:
        // each read off the Hermite between two steps where it falls within one.
        let mut offsets = vec![0.2, -0.1, 0.0, 0.05, -0.3];
        offsets.extend((-30..40).map(|i| 0.0013 + i as f64 / 240.0));
        offsets.extend((-9..12).map(|i| -0.0071 + i as f64 / 60.0));
        let each = fly_to_each(G, k, [0.0, 0.0], [1.0, 2.0], &offsets);
        for (s, p) in offsets.iter().zip(&each) {
            let (direct, _) = fly(G, k, [0.0, 0.0], [1.0, 2.0], *s);
            // Different step partitions: equal to RK4's error.
            assert!(
                (p[0] - direct[0]).abs() < 1e-8 && (p[1] - direct[1]).abs() < 1e-8,
                "{s}: {p:?} {direct:?}"
            );
        }
    }

    #[test]
    fn flights_flown_together_are_each_exactly_the_flight_flown_alone() {
        // Offsets both ways, unsorted, one beyond any flight; with drag and without.
        let offsets = [0.21, -0.13, 0.0, 0.004, -0.3, 0.0625, 0.5];
        let g = [G, [0.3, -9.7], [-0.2, -9.9]];
        let q = [[0.0, 0.0], [0.1, 0.2], [-1.0, 0.5]];
        let v = [[1.0, 2.0], [-0.5, 3.5], [0.0, -1.0]];
        for k in [0.0, drag_constant(9.0), drag_constant(3.0)] {
            let together = fly_each_to_each(g, k, q, v, &offsets);
            for l in 0..3 {
                let alone = fly_to_each(g[l], k, q[l], v[l], &offsets);
                // Bit for bit: the Jacobian's shifted flights are those the fit had before.
                assert_eq!(
                    together[l]
                        .iter()
                        .flatten()
                        .map(|x| x.to_bits())
                        .collect::<Vec<_>>(),
                    alone
                        .iter()
                        .flatten()
                        .map(|x| x.to_bits())
                        .collect::<Vec<_>>(),
                    "k {k}, flight {l}"
                );
            }
        }
        // A flight of no bouncing ball is NaN in every lane.
        let [a, b] = fly_each_to_each([G; 2], 0.1, [[0.0; 2]; 2], [[1.0, 1.0]; 2], &[61.0]);
        assert!(a[0][0].is_nan() && b[0][1].is_nan());
    }

    #[test]
    fn a_drop_with_drag_bounces_on_the_floor_with_its_restitution() {
        let ex = crate::hybrid::examples::drop_onto_line(0.0, 0.9, 0.9, (0.0, 0.0));
        let vt = 8.5;
        let arc = DragArc::solve(&ex.plant, &ex.x0, drag_constant(vt), 3.0).unwrap();
        let flight = VerticalFlight {
            terminal_speed_mps: vt,
        };
        // The first impact: a fall of 0.9 m with drag, in closed form.
        let fall = vt / GRAVITY_MPS2 * (GRAVITY_MPS2 * 0.9 / (vt * vt)).exp().acosh();
        assert!((arc.jumps[0].t - fall).abs() < 1e-9, "{}", arc.jumps[0].t);
        for w in arc.jumps.windows(2) {
            let u = w[0].after.v[1];
            assert!((w[0].after.v[1] + 0.9 * w[0].before.v[1]).abs() < 1e-12);
            assert!((w[1].t - w[0].t - flight.flight_time(u)).abs() < 1e-9);
            assert!((-w[1].before.v[1] - flight.landing_speed(u)).abs() < 1e-9);
        }
        // Positions between nodes are on the flight, and the ball stays above the floor.
        for i in 0..3000 {
            let (q, _) = arc.state_at(i as f64 * 1e-3);
            assert!(q[1] > -1e-9, "{}", q[1]);
        }
        assert!(arc.jumps.len() >= 4, "{}", arc.jumps.len());
        let level = crate::hybrid::examples::example(crate::hybrid::examples::ExampleName::Ex3);
        assert!(DragArc::solve(&level.plant, &level.x0, 0.1, 1.0).is_err());
    }
}
