//! Section V-A with sampled and quantised measurements: the paper's Euler scheme against
//! ricochet's exact scheme (ERRATA E11).

use ricochet::hybrid::examples::ExampleName;
use ricochet::observer::Scheme;
use ricochet::simulate::{run, SimulateOptions, Simulation};

const RATES_HZ: [f64; 4] = [30.0, 60.0, 120.0, 240.0];

fn va(rate: f64, scheme: Scheme, quantize_m: f64) -> Simulation {
    let mut o = SimulateOptions::new(ExampleName::Va);
    o.rate_hz = Some(rate);
    o.scheme = scheme;
    o.quantize_m = quantize_m;
    run(&o).expect("simulation runs")
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Signed r̂ − r over impacts 3–16.
fn r_bias(sim: &Simulation) -> Vec<f64> {
    sim.impacts
        .iter()
        .filter(|i| (3..=16).contains(&i.index))
        .map(|i| i.r_hat.unwrap() - i.r_true)
        .collect()
}

#[test]
fn exact_scheme_is_exact_at_every_rate() {
    for rate in RATES_HZ {
        let sim = va(rate, Scheme::Exact, 0.0);
        assert!(
            sim.impacts.len() >= 16,
            "{rate} Hz: {} impacts",
            sim.impacts.len()
        );
        for imp in sim.impacts.iter().filter(|i| i.index >= 3) {
            let (r, a) = (imp.r_error().unwrap(), imp.alpha_error_rad().unwrap());
            // Issue 2: < 1e-3 from impact 3 on, < 1e-6 from impact 5 on, at every rate.
            let tol = if imp.index >= 5 { 1e-6 } else { 1e-3 };
            assert!(
                r < tol && a < tol,
                "{rate} Hz impact {}: r error {r:e}, α error {a:e}",
                imp.index
            );
        }
    }
}

#[test]
fn euler_scheme_shows_the_papers_bias() {
    // ERRATA E11: the forward-Euler scheme biases r̂ low, by roughly 0.1–0.3 at 30 Hz, less at
    // higher rates, while α̂ stays unbiased.
    let bias_30 = r_bias(&va(30.0, Scheme::Euler, 0.0));
    assert!(
        bias_30.iter().all(|b| *b < 0.0),
        "r̂ not low everywhere at 30 Hz: {bias_30:?}"
    );
    let m30 = -median(bias_30);
    assert!((0.1..=0.3).contains(&m30), "median bias at 30 Hz {m30}");
    let mut previous = m30;
    for rate in [60.0, 120.0, 240.0] {
        let sim = va(rate, Scheme::Euler, 0.0);
        let m = -median(r_bias(&sim));
        assert!(
            m > 0.0 && m < previous,
            "{rate} Hz: median bias {m} (previous rate {previous})"
        );
        previous = m;
        for imp in sim.impacts.iter().filter(|i| i.index >= 5) {
            assert!(
                imp.alpha_error_rad().unwrap() < 1e-4,
                "α̂ biased at {rate} Hz"
            );
        }
    }
}

#[test]
fn quantised_240hz_exact_median_r_error() {
    // Issue 2: ρ = 0.01 m at 240 Hz, exact scheme: median r error over impacts 3–16 < 0.01.
    let sim = va(240.0, Scheme::Exact, 0.01);
    let errs: Vec<f64> = r_bias(&sim).into_iter().map(f64::abs).collect();
    assert_eq!(errs.len(), 14);
    let m = median(errs);
    assert!(m < 0.01, "median r error {m}");
}

#[test]
fn quantisation_rounds_to_the_nearest_step() {
    let sim = va(240.0, Scheme::Exact, 0.05);
    for row in &sim.rows {
        let m = row.measured.as_ref().unwrap();
        for i in 0..2 {
            let k = m[i] / 0.05;
            assert!((k - k.round()).abs() < 1e-9);
            assert!((m[i] - row.truth.q[i]).abs() <= 0.025 + 1e-12);
        }
    }
}
