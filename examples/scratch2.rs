use ricochet::hybrid::examples::{example, ExampleName};
use ricochet::hybrid::{solve, state, SolveOptions};
fn main() {
    let ex = example(ExampleName::Ex4);
    for h in [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 1.0] {
        let arc = solve(&ex.plant, 0.0, state(&[h, h], &[0.0, 0.0]), &SolveOptions { t_end: 3.0, ..SolveOptions::default() });
        println!("h={h} stop={:?} jumps={} first={:?}", arc.stop, arc.jumps.len(), arc.jumps.first().map(|j| j.t));
    }
}
