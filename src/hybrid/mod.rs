//! The plant as a hybrid system: flow map, jump map, flow and jump sets (the HyEQ toolbox's
//! (f, g, C, D)), exact impact times, Zeno detection, a solution checker and the paper's examples.

pub mod check;
pub mod examples;
pub mod plant;
pub mod solve;

pub use check::{check_arc, CheckReport, CheckTolerances};
pub use plant::{Constraint, LinearPlant, State};
pub use solve::{solve, state, HybridArc, Jump, SolveOptions, StopReason};
