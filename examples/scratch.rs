use ricochet::hybrid::examples::ExampleName;
use ricochet::observer::Scheme;
use ricochet::simulate::{run, SimulateOptions};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let name: ExampleName = args[1].parse().unwrap();
    let mut o = SimulateOptions::new(name);
    if args.len() > 2 {
        o.rate_hz = Some(args[2].parse().unwrap());
    }
    if args.len() > 3 {
        o.scheme = args[3].parse::<Scheme>().unwrap();
    }
    if args.len() > 4 {
        o.quantize_m = args[4].parse().unwrap();
    }
    let t = std::time::Instant::now();
    let s = run(&o).unwrap();
    println!(
        "{:?} stop={:?} jumps={} t_end={} check fails={} maxviol={:e} flowres={:e} took {:?}",
        name,
        s.arc.stop,
        s.arc.jumps.len(),
        s.arc.t_end,
        s.check.failures.len(),
        s.check.max_violation_m,
        s.check.max_flow_residual,
        t.elapsed()
    );
    for f in s.check.failures.iter().take(3) {
        println!("  FAIL {f}");
    }
    for i in &s.impacts {
        println!(
            "{:3} {:2} {:>6} t={:8.4} r_hat={:?} r_err={:.3e} a_err={:?}",
            i.index,
            i.slot_index,
            i.body,
            i.time_s,
            i.r_hat.map(|x| (x * 1e6).round() / 1e6),
            i.r_error().unwrap_or(f64::NAN),
            i.alpha_error_rad().map(|x| format!("{x:.2e}"))
        );
    }
}
