//! The hybrid observers of the paper, as one streaming estimator.
//!
//! All five observers share the flow of [`flow`] (the high-gain observer plus the post-impact
//! velocity estimate ν̂) and differ in their jump maps and in how they read r̂ and α̂:
//!
//! | paper | plant | [`Law`] |
//! |---|---|---|
//! | (11) unknown α and r | one mass, one line | `UnknownLines`, one slot |
//! | (22) / Remark 11 | one mass, M lines | `UnknownLines`, one slot per line |
//! | (19) | N masses with springs | `UnknownLines`, one slot per mass |
//! | (16) known α | one mass, one line | `KnownConstraints` |
//! | (20) hopping robot | body and foot | `KnownConstraints` on the foot |
//!
//! A *slot* is one constraint of the plant whose impacts the observer is told about (a line, or a
//! mass hitting the line); each slot carries its own estimate of r (and of α for unknown lines).
//!
//! Streaming: feed samples with [`Observer::measure`] and impacts with [`Observer::impact`] in time
//! order; read [`Observer::estimate`] at any time. For continuous-time measurements (simulation),
//! [`Observer::advance`] flows exactly along a measured [`Signal`] and [`Observer::jump`] applies
//! an impact at the current time.
//!
//! # Reference
//! "Parameter Estimation of Nonsmooth Frictionless Impacts
//! Through a Hybrid Observer", eqs. (9)–(22), with the corrections E1–E11 of `docs/observer.md`
//! (the project's errata of the printed formulas).

pub mod flow;
pub mod impact_map;

use crate::error::{num, Error, Result};
use flow::{euler_step, ExactFlow, FlowState};
pub use flow::{Gains, ObserverModel, Signal, SignalKind};
use impact_map::{default_impact_matrix, e_bar, line_angle, restitution};
use nalgebra::{DVector, Matrix2, Vector2};

/// How the flow is discretised between samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scheme {
    /// ricochet's default (ERRATA E11): exact flow along a parabolic interpolant of the samples
    /// (whose curvature is the model's acceleration), and each jump at its sub-sample impact time.
    #[default]
    Exact,
    /// The paper's Section V-A reference: forward Euler at the sample rate, measurement held from
    /// the start of each step, each jump at the first sample after its impact. Biased low in r̂ at
    /// low rates (ERRATA E11); kept for comparison.
    Euler,
}

impl std::fmt::Display for Scheme {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Scheme::Exact => "exact",
            Scheme::Euler => "euler",
        })
    }
}

/// As its name (`exact`, `euler`), in summaries.
impl serde::Serialize for Scheme {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(&self.to_string())
    }
}

impl std::str::FromStr for Scheme {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "exact" => Ok(Scheme::Exact),
            "euler" => Ok(Scheme::Euler),
            other => Err(Error::invalid("scheme", other, "expected exact or euler")),
        }
    }
}

/// The smallest ε accepted (s): below it the gain 1/ε² leaves the range where the flow's matrix
/// exponential is meaningful in double precision.
pub const MIN_EPS_S: f64 = 1e-6;

/// The tuning of an observer.
#[derive(Debug, Clone, Copy)]
pub struct ObserverConfig {
    /// ε > 0 (s): the high-gain time constant.
    pub eps: f64,
    /// The factor c of k₁ = c/ε: 2 in (11), (16), (19), (22); the printed (20) has 1 (ERRATA E8).
    pub position_gain: f64,
    pub scheme: Scheme,
}

impl ObserverConfig {
    pub fn new(eps: f64, scheme: Scheme) -> Result<Self> {
        if !(eps.is_finite() && eps >= MIN_EPS_S) {
            return Err(Error::invalid(
                "eps",
                num(eps),
                format!("ε must be a positive number of seconds, at least {MIN_EPS_S} s (the gain 1/ε² must stay finite)"),
            ));
        }
        Ok(ObserverConfig {
            eps,
            position_gain: 2.0,
            scheme,
        })
    }

    /// Largest sample interval (s) for which the forward-Euler scheme is stable (ERRATA E11).
    ///
    /// The error dynamics per coordinate have s² + k₁s + k₂ = 0; Euler is stable iff
    /// |1 + dt·s| < 1 for both roots: dt < c·ε for c = k₁ε ≤ 2 (complex or double roots; 2ε for
    /// the paper's gain 2/ε, ε for the printed 1/ε of eq. 20), dt < 2/|s_max| for c > 2.
    pub fn euler_stability_limit_s(&self) -> f64 {
        let c = self.position_gain;
        if c <= 2.0 {
            c * self.eps
        } else {
            let (k1, k2) = (c / self.eps, 1.0 / (self.eps * self.eps));
            2.0 / (0.5 * (k1 + (k1 * k1 - 4.0 * k2).sqrt()))
        }
    }
}

/// The jump law, which decides how r̂ and α̂ are read and how v̂ jumps.
#[derive(Debug, Clone)]
pub enum Law {
    /// Unknown α and r per slot ((11), (19), (22), Remark 11). `slot_mass[k]` is the planar mass
    /// (coordinates 2j, 2j+1) that slot k's impacts act on.
    UnknownLines { slot_mass: Vec<usize> },
    /// Known constraint normals c_k, unknown r per slot ((16), (20)). `alpha_rad[k]` is the known
    /// line angle, reported as α̂ (None for a non-planar constraint such as the robot's foot).
    KnownConstraints {
        normals: Vec<DVector<f64>>,
        alpha_rad: Vec<Option<f64>>,
        r_initial: f64,
    },
}

/// The estimate of one slot.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SlotEstimate {
    /// r̂; None before it is defined (before the slot's first impact for unknown lines).
    pub r_hat: Option<f64>,
    /// α̂ (rad, modulo π in [−π/2, π/2)); None where not defined.
    pub alpha_hat_rad: Option<f64>,
}

/// Everything the observer estimates at one time.
#[derive(Debug, Clone)]
pub struct Estimate {
    pub t_s: f64,
    pub q_hat: DVector<f64>,
    pub v_hat: DVector<f64>,
    pub nu_hat: DVector<f64>,
    pub slots: Vec<SlotEstimate>,
}

/// What a jump used and did.
#[derive(Debug, Clone)]
pub struct JumpRecord {
    /// The impact time that was signalled (s).
    pub t_s: f64,
    /// The time at which the jump was applied (s): t_s for the exact scheme, the next sample for Euler.
    pub applied_t_s: f64,
    pub slot: usize,
    /// The estimates in force at t_i⁻ that the jump used (None where not yet defined).
    pub used: SlotEstimate,
    /// v̂(t_i⁻) and v̂(t_i⁺) (all coordinates).
    pub v_minus: DVector<f64>,
    pub v_plus: DVector<f64>,
}

/// The per-slot stored estimate of an unknown line: Ē and the r̂, α̂ it came from.
#[derive(Debug, Clone, Copy)]
struct LineMemory {
    e: Matrix2<f64>,
    r: f64,
    alpha: f64,
}

#[derive(Debug, Clone)]
enum LawState {
    Unknown {
        slot_mass: Vec<usize>,
        /// Per mass: w = v̂_j(t_{i−1}⁻) stored at its last jump (ERRATA E4), and that jump's slot.
        w: Vec<Option<(Vector2<f64>, usize)>>,
        stored: Vec<Option<LineMemory>>,
        /// The matrix a slot's first jump uses before it has an estimate of its own (the
        /// level-floor default, or a guess given by [`Observer::guess_line`]).
        first_jump: Vec<Matrix2<f64>>,
    },
    Known {
        normals: Vec<DVector<f64>>,
        alpha: Vec<Option<f64>>,
        /// r̂ per slot frozen at its last use (initial value before its first impact, Remark 8).
        stored_r: Vec<f64>,
        /// cᵀv̂(t_{i−1}⁻) of the last jump and its slot.
        w: Option<(f64, usize)>,
    },
}

/// Where the sampled `exact` scheme stands: the last point of the measured signal and the slope
/// of its interpolant there (None right after an impact, when the slope is not known).
#[derive(Debug, Clone)]
struct Anchor {
    q: DVector<f64>,
    slope: Option<DVector<f64>>,
    /// The acceleration of the interpolant that ends here (None at the first sample or an impact).
    curvature: Option<DVector<f64>>,
}

/// The streaming hybrid observer.
#[derive(Debug, Clone)]
pub struct Observer {
    model: ObserverModel,
    cfg: ObserverConfig,
    gains: Gains,
    t: f64,
    x: FlowState,
    law: LawState,
    exact: ExactFlow,
    anchor: Option<Anchor>,
    /// Euler: the measurement held over the next step.
    held_q: Option<DVector<f64>>,
    /// Euler: impacts signalled but not yet applied (applied at the next sample).
    pending: Vec<(f64, usize)>,
}

impl Observer {
    /// A new observer at time t0 with initial estimates q̂(t0), v̂(t0) and ν̂(t0) = v̂(t0).
    pub fn new(
        model: ObserverModel,
        law: Law,
        cfg: ObserverConfig,
        t0: f64,
        q_hat: &[f64],
        v_hat: &[f64],
    ) -> Result<Self> {
        let d = model.dim();
        if q_hat.len() != d || v_hat.len() != d {
            return Err(Error::Mismatch(format!(
                "initial estimates have {} and {} coordinates, the model has {d}",
                q_hat.len(),
                v_hat.len()
            )));
        }
        let law = match law {
            Law::UnknownLines { slot_mass } => {
                let masses = slot_mass.iter().copied().max().map_or(0, |m| m + 1);
                if 2 * masses > d {
                    return Err(Error::Mismatch(format!(
                        "a slot acts on planar mass {} but the model has {d} coordinates",
                        masses - 1
                    )));
                }
                let n = slot_mass.len();
                LawState::Unknown {
                    slot_mass,
                    w: vec![None; masses],
                    stored: vec![None; n],
                    first_jump: vec![default_impact_matrix(); n],
                }
            }
            Law::KnownConstraints {
                normals,
                alpha_rad,
                r_initial,
            } => {
                if normals.iter().any(|c| c.len() != d) || alpha_rad.len() != normals.len() {
                    return Err(Error::Mismatch(
                        "a constraint normal does not match the model".into(),
                    ));
                }
                let n = normals.len();
                LawState::Known {
                    normals,
                    alpha: alpha_rad,
                    stored_r: vec![r_initial; n],
                    w: None,
                }
            }
        };
        let v = DVector::from_column_slice(v_hat);
        Ok(Observer {
            gains: Gains::new(cfg.eps, cfg.position_gain),
            model,
            cfg,
            t: t0,
            x: FlowState {
                q_hat: DVector::from_column_slice(q_hat),
                nu_hat: v.clone(),
                v_hat: v,
            },
            law,
            exact: ExactFlow::default(),
            anchor: None,
            held_q: None,
            pending: Vec::new(),
        })
    }

    /// A guess of slot `k`'s line (α, r) for its first jump, in place of the level floor with
    /// r = 1 (Remarks 4 and 8: any initial value; the estimate after the jump is the observer's
    /// own). A good guess (the track's arcs either side of the impact) leaves ν̂ a small initial
    /// error, so one short flight after the first impact is enough to converge. Known
    /// constraints take it as their initial r̂.
    pub fn guess_line(&mut self, k: usize, alpha_rad: f64, r: f64) -> Result<()> {
        if k >= self.slots() || !(r.is_finite() && alpha_rad.is_finite()) {
            return Err(Error::Mismatch(format!(
                "a guess for slot {k} (α {alpha_rad}, r {r}): the observer has {} slots, and the guess must be finite",
                self.slots()
            )));
        }
        match &mut self.law {
            LawState::Unknown { first_jump, .. } => {
                first_jump[k] = impact_map::impact_matrix(alpha_rad, r)
            }
            LawState::Known { stored_r, w, .. } => {
                if w.is_none() {
                    stored_r[k] = r;
                }
            }
        }
        Ok(())
    }

    pub fn config(&self) -> &ObserverConfig {
        &self.cfg
    }

    /// Number of slots (lines or masses with their own r̂).
    pub fn slots(&self) -> usize {
        match &self.law {
            LawState::Unknown { stored, .. } => stored.len(),
            LawState::Known { normals, .. } => normals.len(),
        }
    }

    /// The observer's current time (s).
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The current estimates.
    pub fn estimate(&self) -> Estimate {
        Estimate {
            t_s: self.t,
            q_hat: self.x.q_hat.clone(),
            v_hat: self.x.v_hat.clone(),
            nu_hat: self.x.nu_hat.clone(),
            slots: (0..self.slots()).map(|k| self.slot_estimate(k)).collect(),
        }
    }

    fn mass_velocity(v: &DVector<f64>, j: usize) -> Vector2<f64> {
        Vector2::new(v[2 * j], v[2 * j + 1])
    }

    /// The live (w, ν̂) estimate of an unknown line, if slot k is the one being estimated (ERRATA E7).
    fn live_line(&self, k: usize) -> Option<LineMemory> {
        let LawState::Unknown { slot_mass, w, .. } = &self.law else {
            return None;
        };
        let j = slot_mass[k];
        let (w_j, live_slot) = w[j]?;
        if live_slot != k {
            return None;
        }
        let nu = Self::mass_velocity(&self.x.nu_hat, j);
        // Ê(t) = Ē(w, ν̂(t)) (11ad with E3), r̂ (11ae with E3), α̂ (8 with E1).
        Some(LineMemory {
            e: e_bar(&w_j, &nu)?,
            r: restitution(&w_j, &nu)?,
            alpha: line_angle(&w_j, &nu)?,
        })
    }

    fn slot_estimate(&self, k: usize) -> SlotEstimate {
        match &self.law {
            LawState::Unknown { stored, .. } => match self.live_line(k).or(stored[k]) {
                Some(m) => SlotEstimate {
                    r_hat: Some(m.r),
                    alpha_hat_rad: Some(m.alpha),
                },
                None => SlotEstimate::default(),
            },
            LawState::Known {
                normals,
                alpha,
                stored_r,
                w,
            } => {
                let r = match w {
                    // r̂ = −cᵀν̂(t)/cᵀv̂(t_{i−1}⁻) (ERRATA E9; the integral of 16ac and 20ae, E8).
                    Some((wc, live)) if *live == k && *wc != 0.0 => {
                        -normals[k].dot(&self.x.nu_hat) / wc
                    }
                    _ => stored_r[k],
                };
                SlotEstimate {
                    r_hat: Some(r),
                    alpha_hat_rad: alpha[k],
                }
            }
        }
    }

    /// Applies the jump of slot `k` at the current time (t_i⁻ → t_i⁺) and says what it used.
    pub fn jump(&mut self, slot: usize) -> Result<JumpRecord> {
        self.jump_for(self.t, slot)
    }

    fn jump_for(&mut self, t_impact: f64, k: usize) -> Result<JumpRecord> {
        if k >= self.slots() {
            return Err(Error::Mismatch(format!(
                "impact on slot {k}, but the observer has {} slots (lines or masses)",
                self.slots()
            )));
        }
        let used = self.slot_estimate(k);
        let v_minus = self.x.v_hat.clone();
        let live_before: Vec<Option<LineMemory>> =
            (0..self.slots()).map(|s| self.live_line(s)).collect();
        match &mut self.law {
            LawState::Unknown {
                slot_mass,
                w,
                stored,
                first_jump,
            } => {
                let j = slot_mass[k];
                // Freeze the live estimate of the line hit last by this mass (ERRATA E7).
                if let Some((_, last)) = w[j] {
                    if let Some(m) = live_before[last] {
                        stored[last] = Some(m);
                    }
                }
                let e = stored[k].map_or(first_jump[k], |m| m.e);
                let vj = Self::mass_velocity(&self.x.v_hat, j);
                let vj_plus = e * vj;
                // (11ba) v̂⁺ = Ê v̂⁻; (11bb) corrected by ERRATA E4: ν̂⁺ = v̂⁺; store w = v̂⁻.
                for i in 0..2 {
                    self.x.v_hat[2 * j + i] = vj_plus[i];
                    self.x.nu_hat[2 * j + i] = vj_plus[i];
                }
                w[j] = Some((vj, k));
            }
            LawState::Known {
                normals,
                stored_r,
                w,
                ..
            } => {
                if let Some((wc, last)) = *w {
                    if wc != 0.0 {
                        stored_r[last] = -normals[last].dot(&self.x.nu_hat) / wc;
                    }
                }
                let r = stored_r[k];
                let c = &normals[k];
                // (16bb)/(20bb): v̂⁺ = v̂⁻ − (1 + r̂) B⁻¹c (cᵀv̂⁻)/(cᵀB⁻¹c), i.e. W(r̂) in the
                // line's frame; ν̂ is reset to v̂⁺ on the constraint's coordinates (ERRATA E4, E6).
                let binv_c = c.component_mul(&self.model.inv_mass);
                let cv = c.dot(&self.x.v_hat);
                let denom = c.dot(&binv_c);
                self.x.v_hat -= &binv_c * ((1.0 + r) * cv / denom);
                for i in 0..c.len() {
                    if binv_c[i] != 0.0 {
                        self.x.nu_hat[i] = self.x.v_hat[i];
                    }
                }
                *w = Some((cv, k));
            }
        }
        Ok(JumpRecord {
            t_s: t_impact,
            applied_t_s: self.t,
            slot: k,
            used,
            v_minus,
            v_plus: self.x.v_hat.clone(),
        })
    }

    /// Flows exactly to time `t` along a continuous-time measurement signal that starts at the
    /// observer's current time.
    pub fn advance(&mut self, t: f64, signal: &Signal) -> Result<()> {
        if t < self.t {
            return Err(Error::OutOfOrder {
                what: "signal end",
                t_s: t,
                state_t_s: self.t,
            });
        }
        self.exact
            .advance(&self.model, self.gains, &mut self.x, signal, t - self.t);
        self.t = t;
        Ok(())
    }

    fn check_q(&self, q: &[f64]) -> Result<DVector<f64>> {
        if q.len() != self.model.dim() {
            return Err(Error::Mismatch(format!(
                "a measurement has {} coordinates, the observer expects {}",
                q.len(),
                self.model.dim()
            )));
        }
        if q.iter().any(|x| !x.is_finite()) {
            return Err(Error::Mismatch(format!(
                "a measurement at t = {} s is not finite",
                self.t
            )));
        }
        Ok(DVector::from_column_slice(q))
    }

    /// Feeds one sampled position measurement q(t). A sample at the observer's current time
    /// (a duplicated frame) is no new measurement and is ignored. Returns the jumps applied at this
    /// sample (Euler scheme only; the exact scheme applies them in [`Observer::impact`]).
    pub fn measure(&mut self, t: f64, q: &[f64]) -> Result<Vec<JumpRecord>> {
        let q = self.check_q(q)?;
        if t.is_nan() {
            return Err(Error::Mismatch("a measurement time is NaN".into()));
        }
        match self.cfg.scheme {
            Scheme::Exact => {
                let Some(anchor) = self.anchor.take() else {
                    // First sample: the initial estimates are taken to hold at it.
                    self.t = self.t.max(t);
                    self.anchor = Some(Anchor {
                        q,
                        slope: None,
                        curvature: None,
                    });
                    return Ok(Vec::new());
                };
                let dt = t - self.t;
                if dt < 0.0 {
                    self.anchor = Some(anchor);
                    return Err(Error::OutOfOrder {
                        what: "measurement",
                        t_s: t,
                        state_t_s: self.t,
                    });
                }
                if dt == 0.0 {
                    self.anchor = Some(anchor);
                    return Ok(Vec::new());
                }
                // The parabola through the anchor and the new sample whose curvature is the
                // model acceleration: exact on samples of a constant-force flow (ERRATA E11).
                // With drag the acceleration is that of the chord's velocity (the interval's
                // mean velocity, measured): the midpoint rule, second order in dt, and the
                // noise of successive chords telescopes instead of accumulating in ν̂.
                let mid = (&anchor.q + &q) * 0.5;
                let chord = (&q - &anchor.q) / dt;
                let curvature = self.model.accel_with_drag(&mid, &chord);
                let slope0 = &chord - &curvature * (0.5 * dt);
                let sig = self.interpolant(&anchor.q, &slope0, &curvature);
                self.exact
                    .advance(&self.model, self.gains, &mut self.x, &sig, dt);
                self.t = t;
                self.anchor = Some(Anchor {
                    slope: Some(&slope0 + &curvature * dt),
                    q,
                    curvature: Some(curvature),
                });
                Ok(Vec::new())
            }
            Scheme::Euler => {
                let Some(held) = self.held_q.take() else {
                    self.t = self.t.max(t);
                    self.held_q = Some(q);
                    return Ok(Vec::new());
                };
                let dt = t - self.t;
                if dt < 0.0 {
                    self.held_q = Some(held);
                    return Err(Error::OutOfOrder {
                        what: "measurement",
                        t_s: t,
                        state_t_s: self.t,
                    });
                }
                if dt == 0.0 {
                    self.held_q = Some(held);
                    return Ok(Vec::new());
                }
                let limit = self.cfg.euler_stability_limit_s();
                if dt >= limit {
                    self.held_q = Some(held);
                    return Err(Error::invalid(
                        "sample interval",
                        format!("{dt} s"),
                        format!(
                            "the euler scheme is unstable for dt/ε ≥ {} (ERRATA E11); use --scheme exact or a smaller interval than {limit} s",
                            limit / self.cfg.eps
                        ),
                    ));
                }
                euler_step(&self.model, self.gains, &mut self.x, &held, dt);
                self.t = t;
                self.held_q = Some(q);
                let pending = std::mem::take(&mut self.pending);
                let mut out = Vec::with_capacity(pending.len());
                for (ti, k) in pending {
                    out.push(self.jump_for(ti, k)?);
                }
                Ok(out)
            }
        }
    }

    /// The measured signal over one sample interval: the model's own acceleration drives the
    /// observer without drag (the paper's flow); with drag the interpolant's curvature does.
    fn interpolant(
        &self,
        q0: &DVector<f64>,
        slope: &DVector<f64>,
        curvature: &DVector<f64>,
    ) -> Signal {
        if self.model.drag_k > 0.0 {
            Signal::driving_parabola(q0, slope, curvature)
        } else {
            Signal::parabola(q0, slope, curvature)
        }
    }

    /// Signals an impact on slot `k` at time t (between the last sample and the next). The exact
    /// scheme flows to t along the extension of the last interpolant and jumps there; the Euler
    /// scheme applies the jump at the next sample. Returns the jump if it was applied now.
    pub fn impact(&mut self, t: f64, slot: usize) -> Result<Option<JumpRecord>> {
        if slot >= self.slots() {
            return Err(Error::Mismatch(format!(
                "impact on slot {slot}, but the observer has {} slots (lines or masses)",
                self.slots()
            )));
        }
        if t.is_nan() || t < self.t {
            return Err(Error::OutOfOrder {
                what: "impact",
                t_s: t,
                state_t_s: self.t,
            });
        }
        match self.cfg.scheme {
            Scheme::Euler => {
                self.pending.push((t, slot));
                Ok(None)
            }
            Scheme::Exact => {
                let dt = t - self.t;
                let (q0, slope) = match &self.anchor {
                    Some(a) => (
                        a.q.clone(),
                        a.slope.clone().unwrap_or_else(|| self.x.v_hat.clone()),
                    ),
                    None => (self.x.q_hat.clone(), self.x.v_hat.clone()),
                };
                let curvature = match self.anchor.as_ref().and_then(|a| a.curvature.clone()) {
                    Some(c) if self.model.drag_k > 0.0 => c,
                    _ => self.model.accel_with_drag(&q0, &slope),
                };
                let sig = self.interpolant(&q0, &slope, &curvature);
                self.exact
                    .advance(&self.model, self.gains, &mut self.x, &sig, dt);
                self.t = t;
                let q_at = &q0 + &slope * dt + &curvature * (0.5 * dt * dt);
                self.anchor = Some(Anchor {
                    q: q_at,
                    slope: None,
                    curvature: None,
                });
                Ok(Some(self.jump_for(t, slot)?))
            }
        }
    }
}
