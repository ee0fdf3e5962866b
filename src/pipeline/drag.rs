//! The air drag of one recording's ball: given, from the ball's preset, or estimated from the
//! flights themselves ([`crate::drag`] has the flow).
//!
//! The estimate is a profile least squares over k = g/v_t²: each clean flight is fitted with its
//! own start, velocity and acceleration (which absorb a scale error and a rolled camera), the
//! drag k shared; what tells k apart is what a parabola cannot do — a flight that decelerates
//! harder rising than falling and whose speed changes along it. Its uncertainty is that of a
//! least-squares parameter, var k = 2σ² / (d²SS/dk²).

use crate::drag::{drag_constant, terminal_speed, Ball};
use crate::error::{Error, Result};
use crate::scale::GRAVITY_MPS2;
use crate::track::arcs::{fit_free_flight, ImpactSearch, Point, CLEAN_ARC_NOISE};

/// `--drag`: auto (the estimate where the clip determines it, else the ball's preset, else none),
/// none, or a terminal speed (m/s).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub enum DragOption {
    #[default]
    Auto,
    None,
    TerminalSpeed(f64),
}

impl std::str::FromStr for DragOption {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "auto" => Ok(DragOption::Auto),
            "none" => Ok(DragOption::None),
            other => other
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && *v > 0.5)
                .map(DragOption::TerminalSpeed)
                .ok_or_else(|| {
                    Error::invalid(
                        "drag",
                        other,
                        "auto, none, or the ball's terminal speed in m/s (above 0.5; a table-tennis ball's is about 9)",
                    )
                }),
        }
    }
}

/// Where the drag the analysis used came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum DragSource {
    Estimated,
    Ball,
    Given,
    None,
}

/// The drag the flights show.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct DragEstimate {
    /// k (1/m) and its standard deviation.
    pub k_per_m: f64,
    pub k_sd_per_m: f64,
    pub flights: usize,
    /// Whether the clip determines k well enough to use: its standard deviation is under a
    /// quarter of k, or of the k of a 30 m/s terminal speed when k is smaller (drag too weak to
    /// move r̂ by more than about 0.001 over a bounce).
    pub determined: bool,
}

/// The relative uncertainty of a preset's k: drag coefficients of one kind of ball at these
/// speeds spread by about a quarter (felt, seams, wear, the Reynolds number).
pub const PRESET_K_RELATIVE_SD: f64 = 0.25;

/// k below which drag is negligible here: a terminal speed of 30 m/s.
const NEGLIGIBLE_K: f64 = GRAVITY_MPS2 / (30.0 * 30.0);

impl DragEstimate {
    pub fn terminal_speed_mps(&self) -> f64 {
        terminal_speed(self.k_per_m)
    }

    /// sd of v_t = √(g/k): v_t · sd_k / (2k).
    pub fn terminal_speed_sd_mps(&self) -> f64 {
        self.terminal_speed_mps() * self.k_sd_per_m / (2.0 * self.k_per_m)
    }
}

/// The drag the analysis used, with what it would have read without it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct DragModel {
    pub k_per_m: f64,
    pub source: DragSource,
    /// The estimate from the flights (made under `--drag auto`), used or not.
    pub estimate: Option<DragEstimate>,
    /// The ball preset that gave k, or would have.
    pub ball: Option<Ball>,
    /// r̂ of the same impacts and track with the drag-free model (None without drag).
    pub restitution_without_drag: Option<f64>,
}

impl DragModel {
    pub fn none() -> Self {
        DragModel {
            k_per_m: 0.0,
            source: DragSource::None,
            estimate: None,
            ball: None,
            restitution_without_drag: None,
        }
    }

    /// The terminal speed (m/s), None for no drag.
    pub fn terminal_speed_mps(&self) -> Option<f64> {
        (self.k_per_m > 0.0).then(|| terminal_speed(self.k_per_m))
    }

    /// The standard deviation of r̂ that the drag model owes to its k: the drag's correction to
    /// r̂ times k's relative uncertainty (the estimate's; a preset's typical drag coefficient is
    /// taken as uncertain by [`PRESET_K_RELATIVE_SD`]; a given k as exact).
    pub fn restitution_sd(&self, r_hat: Option<f64>) -> f64 {
        let (Some(r), Some(r0)) = (r_hat, self.restitution_without_drag) else {
            return 0.0;
        };
        let relative = match (self.source, self.estimate) {
            (DragSource::Estimated, Some(e)) if self.k_per_m > 0.0 => e.k_sd_per_m / self.k_per_m,
            (DragSource::Ball, _) => PRESET_K_RELATIVE_SD,
            _ => 0.0,
        };
        (r - r0).abs() * relative
    }

    /// The standard deviation of k (1/m): the estimate's, a preset's [`PRESET_K_RELATIVE_SD`] of
    /// it, none for a given k or none.
    pub fn k_sd_per_m(&self) -> f64 {
        match (self.source, self.estimate) {
            (DragSource::Estimated, Some(e)) if e.k_sd_per_m.is_finite() => e.k_sd_per_m,
            (DragSource::Ball, _) => PRESET_K_RELATIVE_SD * self.k_per_m,
            _ => 0.0,
        }
    }

    /// Its standard deviation, when it is estimated.
    pub fn terminal_speed_sd_mps(&self) -> Option<f64> {
        match (self.source, self.estimate) {
            (DragSource::Estimated, Some(e)) if e.k_per_m > 0.0 => Some(e.terminal_speed_sd_mps()),
            _ => None,
        }
    }
}

/// The k to search impacts with before the clip's own estimate exists.
pub fn prior_k(opt: DragOption, ball: Option<Ball>) -> f64 {
    match opt {
        DragOption::None => 0.0,
        DragOption::TerminalSpeed(v) => drag_constant(v),
        DragOption::Auto => ball.map_or(0.0, |b| drag_constant(b.terminal_speed_mps())),
    }
}

/// The clean flights between `impacts`: the points of each flight after its guard, up to where
/// the track leaves its arc, when it has at least 8.
pub fn flights(points: &[Point], impacts: &[f64], search: &ImpactSearch) -> Vec<Vec<Point>> {
    let mut bounds = vec![f64::NEG_INFINITY];
    bounds.extend_from_slice(impacts);
    bounds.push(f64::INFINITY);
    bounds
        .windows(2)
        .filter_map(|w| {
            let end = search.flight_end(points, w[0], w[1])?;
            let pts: Vec<Point> = points
                .iter()
                .copied()
                .filter(|p| p.t > w[0] + search.guard_s && p.t <= end)
                .collect();
            (pts.len() >= 8).then_some(pts)
        })
        .collect()
}

/// The residual sum of squares of every flight fitted with drag k, or None if one cannot be.
///
/// The flights are fitted side by side on rayon's pool, each on its own (so a long flight does
/// not hold up a half of short ones), and summed in order, as one thread would.
pub(crate) fn profile(flights: &[Vec<Point>], k: f64) -> Option<f64> {
    use rayon::prelude::*;
    let each: Vec<Option<f64>> = flights
        .par_iter()
        .map(|f| fit_free_flight(f, k).map(|(_, ss)| ss))
        .collect();
    each.into_iter().sum()
}

/// Terminal speeds of the coarse scan (m/s): 2 to 300, geometric.
fn scan_ks() -> Vec<f64> {
    let mut ks = vec![0.0];
    let n = 20;
    for i in 0..n {
        let vt = 300.0 * (2.0f64 / 300.0).powf(i as f64 / (n - 1) as f64);
        ks.push(drag_constant(vt));
    }
    ks
}

/// The drag the flights show, from the flights between `impacts` (at least one of 8 frames).
pub fn estimate(points: &[Point], impacts: &[f64], search: &ImpactSearch) -> Option<DragEstimate> {
    let mut flights = flights(points, impacts, search);
    let mut k = minimise(&flights)?;
    // A flight that no drag makes one clean arc (a hand, a roll) is left out, and k fitted again.
    let clean: Vec<Vec<Point>> = flights
        .iter()
        .filter(|f| {
            fit_free_flight(f, k).is_some_and(|(_, ss)| {
                let rms = (ss / (2 * f.len() - 6).max(1) as f64).sqrt();
                rms <= CLEAN_ARC_NOISE * search.sigma
            })
        })
        .cloned()
        .collect();
    if clean.is_empty() {
        return None;
    }
    if clean.len() < flights.len() {
        flights = clean;
        k = minimise(&flights)?;
    }
    let ss = profile(&flights, k)?;
    let n: usize = flights.iter().map(|f| 2 * f.len()).sum();
    let params = 6 * flights.len() + 1;
    let sigma2 = ss / n.saturating_sub(params).max(1) as f64;
    // d²SS/dk² by central differences (one-sided at k = 0).
    let h = (0.05 * k).max(2e-3);
    let curvature = if k > h {
        (profile(&flights, k + h)? - 2.0 * ss + profile(&flights, k - h)?) / (h * h)
    } else {
        let (f1, f2) = (profile(&flights, k + h)?, profile(&flights, k + 2.0 * h)?);
        (f2 - 2.0 * f1 + ss) / (h * h)
    };
    let k_sd = if curvature > 0.0 {
        (2.0 * sigma2 / curvature).sqrt()
    } else {
        f64::INFINITY
    };
    Some(DragEstimate {
        k_per_m: k,
        k_sd_per_m: k_sd,
        flights: flights.len(),
        determined: k_sd < 0.25 * k.max(NEGLIGIBLE_K),
    })
}

/// The k of least profile residual: the best of a scan, refined between its neighbours.
pub(crate) fn minimise(flights: &[Vec<Point>]) -> Option<f64> {
    if flights.is_empty() {
        return None;
    }
    let mut ks = scan_ks();
    ks.sort_unstable_by(|a, b| a.total_cmp(b));
    let ss: Vec<f64> = ks
        .iter()
        .map(|&k| profile(flights, k).unwrap_or(f64::INFINITY))
        .collect();
    let best = (0..ks.len()).min_by(|&a, &b| ss[a].total_cmp(&ss[b]))?;
    if !ss[best].is_finite() {
        return None;
    }
    let lo = ks[best.saturating_sub(1)];
    let hi = ks[(best + 1).min(ks.len() - 1)];
    let f = |k: f64| profile(flights, k).unwrap_or(f64::INFINITY);
    let (k, ss_k) = super::minimise::brent(&f, lo, hi);
    // The edge of the range (no drag, the scan's first) is its own candidate: Brent's method
    // never evaluates an end.
    Some(if ss[0] <= ss_k { 0.0 } else { k })
}

/// The drag to use: `--drag`, the estimate where the clip determines it, else the ball's preset.
/// Says in `warnings` when it falls back, and when the drag is so small it changes nothing.
pub fn choose(
    opt: DragOption,
    ball: Option<Ball>,
    estimate: Option<DragEstimate>,
    warnings: &mut Vec<String>,
) -> DragModel {
    let model = |k_per_m, source| DragModel {
        k_per_m,
        source,
        estimate,
        ball,
        restitution_without_drag: None,
    };
    match opt {
        DragOption::None => model(0.0, DragSource::None),
        DragOption::TerminalSpeed(v) => model(drag_constant(v), DragSource::Given),
        DragOption::Auto => {
            if let Some(e) = estimate {
                if e.determined {
                    return model(e.k_per_m, DragSource::Estimated);
                }
                // Imprecise, but precise enough to rule the preset out (more than three
                // standard deviations away), or there is no preset: the flights decide, and
                // where they show no drag at two standard deviations, there is none (an
                // imprecise k would only add its noise to r̂).
                let preset_k = ball.map(|b| drag_constant(b.terminal_speed_mps()));
                if preset_k.is_none_or(|kb| (e.k_per_m - kb).abs() > 3.0 * e.k_sd_per_m) {
                    let k = if e.k_per_m < 2.0 * e.k_sd_per_m {
                        0.0
                    } else {
                        e.k_per_m
                    };
                    warnings.push(format!(
                        "the flights {}{}: {}",
                        if k == 0.0 { "show no measurable air drag" } else { "show air drag" },
                        match (ball, preset_k) {
                            (Some(b), Some(kb)) => format!(
                                " (k = {:.4} ± {:.4} /m), which rules out a {} ball's typical k = {kb:.3} /m (terminal speed {:.1} m/s)",
                                e.k_per_m, e.k_sd_per_m, b.name, b.terminal_speed_mps()
                            ),
                            _ => format!(" (k = {:.4} ± {:.4} /m)", e.k_per_m, e.k_sd_per_m),
                        },
                        if k == 0.0 {
                            "the flights are modelled without drag".to_string()
                        } else {
                            "their own k is used".to_string()
                        }
                    ));
                    return model(k, DragSource::Estimated);
                }
            }
            match ball {
                Some(b) => {
                    warnings.push(format!(
                        "the flights do not determine the air drag ({}): the {} ball's typical terminal speed, {:.1} m/s, is used (--drag sets it)",
                        estimate.map_or("no clean flight of 8 frames".to_string(), |e| format!(
                            "k = {:.3} ± {:.3} /m over {} flight(s)",
                            e.k_per_m, e.k_sd_per_m, e.flights
                        )),
                        b.name,
                        b.terminal_speed_mps()
                    ));
                    model(drag_constant(b.terminal_speed_mps()), DragSource::Ball)
                }
                None => model(0.0, DragSource::None),
            }
        }
    }
}
