//! `ricochet simulate`: one of the paper's examples, simulated exactly and observed.
//!
//! The plant is solved exactly ([`crate::hybrid::solve`]); the observer is fed either
//! continuous-time measurements (its exact flow along the plant's own flow) or samples at a rate,
//! optionally quantised as in Section V-A (q̄ = ρ·round(q/ρ)), and every impact time exactly.

use crate::drag::{drag_constant, DragArc, Motion};
use crate::error::{num, Error, Result};
use crate::hybrid::examples::{example, Example, ExampleName, ObserverKind};
use crate::hybrid::LinearPlant;
use crate::hybrid::{check_arc, solve, CheckReport, CheckTolerances, SolveOptions, State};
use crate::observer::impact_map::wrap_half_turn;
use crate::observer::{
    Estimate, JumpRecord, Law, Observer, ObserverConfig, ObserverModel, Scheme, Signal,
};
use nalgebra::DVector;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The default seed of the random observer initialisation ("initialised at random", ERRATA E10).
pub const DEFAULT_SEED: u64 = 1;

/// The most samples a sampled simulation keeps in memory (its time series is held whole).
const MAX_SAMPLES: f64 = 5e6;

/// Rows of the time series written for continuous-time measurements.
const CONTINUOUS_ROWS: usize = 3000;

/// What to simulate.
#[derive(Debug, Clone)]
pub struct SimulateOptions {
    pub example: ExampleName,
    /// Sample rate (Hz); None for continuous-time measurements.
    pub rate_hz: Option<f64>,
    /// Quantisation step ρ (m); 0 for none.
    pub quantize_m: f64,
    pub scheme: Scheme,
    /// ε (s); None for the paper's value.
    pub eps: Option<f64>,
    pub seed: u64,
    /// Duration (s); None for the preset's.
    pub duration_s: Option<f64>,
    /// Air drag on the ball (terminal speed, m/s), in the plant and the observer's model; None
    /// for the paper's linear flow. One free ball only, sampled measurements only.
    pub terminal_speed_mps: Option<f64>,
}

impl SimulateOptions {
    pub fn new(example: ExampleName) -> Self {
        SimulateOptions {
            example,
            rate_hz: None,
            quantize_m: 0.0,
            scheme: Scheme::Exact,
            eps: None,
            seed: DEFAULT_SEED,
            duration_s: None,
            terminal_speed_mps: None,
        }
    }

    /// Checks the settings against each other; every error says what is allowed.
    pub fn validate(&self) -> Result<ObserverConfig> {
        let ex = example(self.example);
        let eps = self.eps.unwrap_or(ex.eps);
        let cfg = ObserverConfig::new(eps, self.scheme)?;
        if let Some(rate) = self.rate_hz {
            if !(rate.is_finite() && rate > 0.0) {
                return Err(Error::invalid(
                    "rate",
                    num(rate),
                    "the sample rate must be a positive number of hertz",
                ));
            }
            let samples = rate * self.duration_s.unwrap_or(ex.duration_s);
            if samples > MAX_SAMPLES {
                return Err(Error::invalid(
                "rate",
                num(rate),
                    format!("{samples:.0} samples would be kept in memory; at most {MAX_SAMPLES:.0}: lower --rate or --duration"),
                ));
            }
        }
        if !(self.quantize_m.is_finite() && self.quantize_m >= 0.0) {
            return Err(Error::invalid(
                "quantize",
                num(self.quantize_m),
                "the quantisation step must be ≥ 0 m",
            ));
        }
        if self.quantize_m > 0.0 && self.rate_hz.is_none() {
            return Err(Error::invalid(
                "quantize",
                num(self.quantize_m),
                "quantisation applies to samples: give --rate too",
            ));
        }
        if let Some(d) = self.duration_s {
            if !(d.is_finite() && d > 0.0) {
                return Err(Error::invalid(
                    "duration",
                    num(d),
                    "the duration must be a positive number of seconds",
                ));
            }
        }
        if let Some(vt) = self.terminal_speed_mps {
            if !(vt.is_finite() && vt > 0.5) {
                return Err(Error::invalid(
                    "drag",
                    num(vt),
                    "the ball's terminal speed in m/s, above 0.5 (a table-tennis ball's is about 9)",
                ));
            }
            if !(ex.plant.planar_masses == 1 && ex.plant.dim() == 2 && ex.plant.is_free()) {
                return Err(Error::invalid(
                    "drag",
                    num(vt),
                    "drag is modelled for one free ball: va, ex1 or ex2",
                ));
            }
            if self.rate_hz.is_none() {
                return Err(Error::invalid(
                    "drag",
                    num(vt),
                    "a flight with drag is observed through samples: give --rate (continuous-time runs need the paper's linear flow)",
                ));
            }
        }
        if self.scheme == Scheme::Euler {
            let Some(rate) = self.rate_hz else {
                return Err(Error::invalid(
                    "scheme",
                    "euler",
                    "the euler scheme discretises sampled measurements: give --rate (continuous-time runs are exact)",
                ));
            };
            let dt = 1.0 / rate;
            let limit = cfg.euler_stability_limit_s();
            if dt >= limit {
                return Err(Error::invalid(
                "rate",
                num(rate),
                    format!(
                        "the euler scheme is unstable for dt/ε ≥ {:.3} (here dt/ε = {:.3}); use a rate above {:.3} Hz, a larger --eps, or --scheme exact",
                        limit / eps,
                        dt / eps,
                        1.0 / limit
                    ),
                ));
            }
        }
        Ok(cfg)
    }
}

/// One row of the time series: truth, measurement (sampled runs) and estimate.
#[derive(Debug, Clone)]
pub struct SimRow {
    pub t_s: f64,
    pub truth: State,
    pub measured: Option<DVector<f64>>,
    pub estimate: Estimate,
}

/// One impact with the estimates the jump used.
#[derive(Debug, Clone)]
pub struct ImpactRow {
    /// 1-based index over all impacts.
    pub index: usize,
    /// 1-based index among the impacts of the same slot (line or mass).
    pub slot_index: usize,
    pub time_s: f64,
    pub applied_time_s: f64,
    pub slot: usize,
    pub body: String,
    pub r_true: f64,
    pub r_hat: Option<f64>,
    pub alpha_true_rad: Option<f64>,
    pub alpha_hat_rad: Option<f64>,
}

impl ImpactRow {
    /// |r̂(t_i⁻) − r|.
    pub fn r_error(&self) -> Option<f64> {
        self.r_hat.map(|r| (r - self.r_true).abs())
    }

    /// |α̂(t_i⁻) − α| modulo π.
    pub fn alpha_error_rad(&self) -> Option<f64> {
        Some(wrap_half_turn(self.alpha_hat_rad? - self.alpha_true_rad?).abs())
    }
}

/// A finished simulation.
#[derive(Debug, Clone)]
pub struct Simulation {
    pub example: Example,
    pub options: SimulateOptions,
    pub config: ObserverConfig,
    /// The exact solution: the plant's flow, or with `terminal_speed_mps` flights with drag.
    pub arc: Motion,
    pub rows: Vec<SimRow>,
    pub impacts: Vec<ImpactRow>,
    pub check: CheckReport,
    /// The slot names (lines or masses).
    pub slot_names: Vec<String>,
}

fn observer_for(ex: &Example, cfg: ObserverConfig, seed: u64, drag_k: f64) -> Result<Observer> {
    let plant = &ex.plant;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let law = match ex.observer {
        ObserverKind::Eq11 | ObserverKind::Eq19 | ObserverKind::Eq22 => Law::UnknownLines {
            slot_mass: plant
                .constraints
                .iter()
                .map(|c| c.mass.unwrap_or(0))
                .collect(),
        },
        ObserverKind::Eq16 | ObserverKind::Eq20 => Law::KnownConstraints {
            normals: plant.constraints.iter().map(|c| c.normal.clone()).collect(),
            alpha_rad: plant
                .constraints
                .iter()
                .map(|c| c.alpha_rad.map(wrap_half_turn))
                .collect(),
            r_initial: rng.gen_range(0.3..1.0),
        },
    };
    let (q_hat, v_hat) = match &ex.init {
        Some((q, v)) => (q.clone(), v.clone()),
        None => {
            // "Initialised at random": q̂ = q(0) + U(−1, 1) m, v̂ = v(0) + U(−1, 1) m/s per
            // coordinate, from the documented seed.
            let q: Vec<f64> = ex
                .x0
                .q
                .iter()
                .map(|x| x + rng.gen_range(-1.0..1.0))
                .collect();
            let v: Vec<f64> = ex
                .x0
                .v
                .iter()
                .map(|x| x + rng.gen_range(-1.0..1.0))
                .collect();
            (q, v)
        }
    };
    Observer::new(
        ObserverModel {
            drag_k,
            ..ObserverModel::from_plant(plant)
        },
        law,
        cfg,
        0.0,
        &q_hat,
        &v_hat,
    )
}

fn quantize(q: &DVector<f64>, rho: f64) -> DVector<f64> {
    if rho > 0.0 {
        q.map(|x| rho * (x / rho).round())
    } else {
        q.clone()
    }
}

/// How the observer sees the plant.
#[derive(Debug, Clone, Copy)]
pub enum Measurement {
    /// Continuous-time measurements, with `rows` evenly spaced rows in the time series.
    Continuous { rows: usize },
    /// Samples at `rate_hz` from t = 0, quantised to `quantize_m` (0 for none).
    Sampled { rate_hz: f64, quantize_m: f64 },
}

/// Feeds an exact solution of `plant` to `obs`, with every impact at its exact time, and
/// returns the time series and what each jump used.
pub fn observe(
    plant: &LinearPlant,
    motion: &Motion,
    obs: &mut Observer,
    measurement: Measurement,
) -> Result<(Vec<SimRow>, Vec<JumpRecord>)> {
    let mut rows = Vec::new();
    let mut records: Vec<JumpRecord> = Vec::new();
    match measurement {
        Measurement::Continuous { rows: n_rows } => {
            let Motion::Free(arc) = motion else {
                return Err(Error::Mismatch(
                    "continuous-time measurements need the paper's linear flow; a flight with drag is observed through samples".into(),
                ));
            };
            let dt_out = arc.t_end / n_rows.max(1) as f64;
            let mut next_jump = 0;
            let mut k = 0usize;
            let record = |obs: &Observer, rows: &mut Vec<SimRow>, t: f64| {
                rows.push(SimRow {
                    t_s: t,
                    truth: arc.state_at(plant, t),
                    measured: None,
                    estimate: obs.estimate(),
                });
            };
            record(obs, &mut rows, obs.time());
            loop {
                let t_grid = (k + 1) as f64 * dt_out;
                let t_jump = arc.jumps.get(next_jump).map(|j| j.t);
                let t_next = match t_jump {
                    Some(tj) if tj <= t_grid => tj,
                    _ => t_grid,
                };
                if t_next > arc.t_end + 1e-12 {
                    break;
                }
                // The measured signal over [obs.t, t_next] is the plant's flow from its state now.
                let (t_start, x_start) = arc.last_jump_at_or_before(obs.time());
                let x_now = plant.flow(x_start, obs.time() - t_start);
                obs.advance(t_next, &Signal::plant_flow(plant, &x_now))?;
                if Some(t_next) == t_jump {
                    records.push(obs.jump(arc.jumps[next_jump].constraint)?);
                    next_jump += 1;
                } else {
                    k += 1;
                    record(obs, &mut rows, t_next);
                }
            }
        }
        Measurement::Sampled {
            rate_hz,
            quantize_m,
        } => {
            let n = (motion.t_end() * rate_hz).floor() as usize;
            let mut next_jump = 0;
            for k in 0..=n {
                let t = k as f64 / rate_hz;
                while let Some(j) = motion.jumps().get(next_jump).filter(|j| j.t <= t) {
                    if let Some(rec) = obs.impact(j.t, j.constraint)? {
                        records.push(rec);
                    }
                    next_jump += 1;
                }
                let truth = motion.state_at(plant, t);
                let measured = quantize(&truth.q, quantize_m);
                records.extend(obs.measure(t, measured.as_slice())?);
                rows.push(SimRow {
                    t_s: t,
                    truth,
                    measured: Some(measured),
                    estimate: obs.estimate(),
                });
            }
        }
    }
    Ok((rows, records))
}

/// Runs a simulation.
pub fn run(opts: &SimulateOptions) -> Result<Simulation> {
    let cfg = opts.validate()?;
    let ex = example(opts.example);
    let duration = opts.duration_s.unwrap_or(ex.duration_s);
    let free = solve(
        &ex.plant,
        0.0,
        ex.x0.clone(),
        &SolveOptions {
            t_end: duration,
            ..SolveOptions::default()
        },
    );
    // The checker verifies the paper's flow; with drag it checks the drag-free solution of the
    // same plant (the drag arc has its own unit tests against closed forms).
    let check = check_arc(&ex.plant, &free, &CheckTolerances::default());
    let drag_k = opts.terminal_speed_mps.map_or(0.0, drag_constant);
    let arc = match opts.terminal_speed_mps {
        None => Motion::Free(free),
        Some(_) => Motion::Drag(DragArc::solve(&ex.plant, &ex.x0, drag_k, duration)?),
    };
    let mut obs = observer_for(&ex, cfg, opts.seed, drag_k)?;
    let plant = &ex.plant;
    let measurement = match opts.rate_hz {
        None => Measurement::Continuous {
            rows: CONTINUOUS_ROWS,
        },
        Some(rate_hz) => Measurement::Sampled {
            rate_hz,
            quantize_m: opts.quantize_m,
        },
    };
    let (rows, records) = observe(plant, &arc, &mut obs, measurement)?;
    let mut per_slot = vec![0usize; plant.constraints.len()];
    let impacts = records
        .iter()
        .enumerate()
        .map(|(i, rec)| {
            let c = &plant.constraints[rec.slot];
            per_slot[rec.slot] += 1;
            ImpactRow {
                index: i + 1,
                slot_index: per_slot[rec.slot],
                time_s: rec.t_s,
                applied_time_s: rec.applied_t_s,
                slot: rec.slot,
                body: c.name.clone(),
                r_true: c.restitution,
                r_hat: rec.used.r_hat,
                alpha_true_rad: c.alpha_rad.map(wrap_half_turn),
                alpha_hat_rad: rec.used.alpha_hat_rad,
            }
        })
        .collect();
    Ok(Simulation {
        slot_names: plant.constraints.iter().map(|c| c.name.clone()).collect(),
        example: ex,
        options: opts.clone(),
        config: cfg,
        arc,
        rows,
        impacts,
        check,
    })
}
