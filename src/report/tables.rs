//! `timeseries.csv` and `impacts.csv` of a simulation. Every column name carries its unit
//! (`_s`, `_m`, `_mps`, `_rad`; r is dimensionless).

use super::write_atomic;
use crate::error::Result;
use crate::simulate::Simulation;
use std::io::Write;
use std::path::Path;

/// The velocity column stem of a coordinate name: "q1" → "v1", "m2_q1" → "m2_v1".
pub fn velocity_name(coord: &str) -> String {
    match coord.rfind('q') {
        Some(i) => format!("{}v{}", &coord[..i], &coord[i + 1..]),
        None => format!("v_{coord}"),
    }
}

/// An optional number as a CSV field: empty where there is none.
pub(crate) fn opt(x: Option<f64>) -> String {
    x.map_or_else(String::new, |v| format!("{v}"))
}

/// Header of `timeseries.csv`.
pub fn timeseries_header(sim: &Simulation) -> Vec<String> {
    let names = &sim.example.plant.coord_names;
    let sampled = sim.options.rate_hz.is_some();
    let mut h = vec!["t_s".to_string()];
    for n in names {
        h.push(format!("{n}_m"));
        if sampled {
            h.push(format!("{n}_meas_m"));
        }
        h.push(format!("{n}_hat_m"));
    }
    for n in names {
        let v = velocity_name(n);
        h.push(format!("{v}_mps"));
        h.push(format!("{v}_hat_mps"));
    }
    for s in &sim.slot_names {
        h.push(format!("alpha_hat_rad_{s}"));
        h.push(format!("r_hat_{s}"));
    }
    h
}

/// Writes `timeseries.csv`: t_s, true, measured (sampled runs) and estimated positions and
/// velocities, α̂ and r̂ per slot (empty where not yet defined).
pub fn write_timeseries(sim: &Simulation, path: &Path) -> Result<()> {
    write_atomic(path, |w| {
        let mut out = csv::Writer::from_writer(w);
        out.write_record(timeseries_header(sim))?;
        let d = sim.example.plant.dim();
        for row in &sim.rows {
            let mut rec = vec![format!("{}", row.t_s)];
            for i in 0..d {
                rec.push(format!("{}", row.truth.q[i]));
                if let Some(m) = &row.measured {
                    rec.push(format!("{}", m[i]));
                }
                rec.push(format!("{}", row.estimate.q_hat[i]));
            }
            for i in 0..d {
                rec.push(format!("{}", row.truth.v[i]));
                rec.push(format!("{}", row.estimate.v_hat[i]));
            }
            for s in &row.estimate.slots {
                rec.push(opt(s.alpha_hat_rad));
                rec.push(opt(s.r_hat));
            }
            out.write_record(rec)?;
        }
        out.flush()
    })
}

/// Writes `impacts.csv`: one row per impact with the estimates in force at t_i⁻ (the ones the
/// jump used), empty where not yet defined.
pub fn write_impacts(sim: &Simulation, path: &Path) -> Result<()> {
    write_atomic(path, |w| {
        let mut out = csv::Writer::from_writer(w);
        out.write_record([
            "index",
            "time_s",
            "body",
            "r_true",
            "r_hat",
            "alpha_true_rad",
            "alpha_hat_rad",
            "body_impact_index",
            "applied_time_s",
            "r_error",
            "alpha_error_rad",
        ])?;
        for i in &sim.impacts {
            out.write_record([
                i.index.to_string(),
                format!("{}", i.time_s),
                i.body.clone(),
                format!("{}", i.r_true),
                opt(i.r_hat),
                opt(i.alpha_true_rad),
                opt(i.alpha_hat_rad),
                i.slot_index.to_string(),
                format!("{}", i.applied_time_s),
                opt(i.r_error()),
                opt(i.alpha_error_rad()),
            ])?;
        }
        out.flush()
    })
}

/// x, with the values that print as −0 at six decimals shown as 0.
fn no_negative_zero(x: f64) -> f64 {
    if x.abs() < 5e-7 {
        0.0
    } else {
        x
    }
}

/// Writes a short human-readable summary of the run to `w`.
pub fn write_summary(sim: &Simulation, mut w: impl Write) -> std::io::Result<()> {
    let o = &sim.options;
    let meas = match o.rate_hz {
        None => "continuous-time measurements".to_string(),
        Some(r) => format!(
            "samples at {r} Hz{}, scheme {}",
            if o.quantize_m > 0.0 {
                format!(", quantised to {} m", o.quantize_m)
            } else {
                String::new()
            },
            o.scheme
        ),
    };
    writeln!(
        w,
        "{} — {meas}, ε = {} s, seed {}",
        sim.example.title, sim.config.eps, o.seed
    )?;
    writeln!(
        w,
        "{} impacts in {:.3} s; the solution {}",
        sim.arc.jumps().len(),
        sim.arc.t_end(),
        sim.arc.stop()
    )?;
    for (k, name) in sim.slot_names.iter().enumerate() {
        let last = sim.impacts.iter().rev().find(|i| i.slot == k);
        match last {
            Some(i) => writeln!(
                w,
                "  {name}: r = {:.4}, r̂(t⁻) at the last impact = {}{}",
                i.r_true,
                i.r_hat.map_or("undefined".into(), |r| format!("{r:.6}")),
                match (i.alpha_true_rad, i.alpha_hat_rad) {
                    (Some(a), Some(ah)) => format!(
                        ", α = {:.4} rad, α̂ = {:.6} rad",
                        no_negative_zero(a),
                        no_negative_zero(ah)
                    ),
                    _ => String::new(),
                }
            )?,
            None => writeln!(w, "  {name}: no impact")?,
        }
    }
    if !sim.check.failures.is_empty() {
        writeln!(
            w,
            "  solution check: {} failures, first: {}",
            sim.check.failures.len(),
            sim.check.failures[0]
        )?;
    }
    Ok(())
}
