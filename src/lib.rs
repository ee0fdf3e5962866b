//! ricochet: velocity, restitution coefficient and surface angle of a bouncing ball, estimated by
//! the hybrid observer of "Parameter Estimation of Nonsmooth Frictionless Impacts Through a Hybrid
//! Observer" (with the corrections of `paper/ERRATA.md`).
//!
//! The pure core builds without OpenCV (`--no-default-features`):
//! - [`hybrid`]: the plant as a hybrid system, exact impact times, Zeno detection, a checker and
//!   the paper's examples;
//! - [`observer`]: the observers (11), (16), (19), (20), (22)/Remark 11 as one streaming estimator;
//! - [`simulate`]: an example simulated and observed, as `ricochet simulate` runs it;
//! - [`scale`]: pixels to metres by the ball's diameter;
//! - [`track`]: the ball in a frame, and the ballistic arcs of a track ([`track::arcs`]);
//! - [`pipeline`]: one recording, from its track and sound to r̂, α̂, v̂ (`ricochet analyze`);
//! - [`batch`]: experiment folders (`ricochet batch`);
//! - [`report`]: tables and figures.
//!
//! With the `video` feature (default): `video` (OpenCV decoding and encoding) and
//! `pipeline::recording` (a file on disk analysed into a folder).
//!
//! ```
//! use ricochet::hybrid::examples::ExampleName;
//! use ricochet::simulate::{run, SimulateOptions};
//!
//! // Section V-A sampled at 30 Hz with the exact scheme: r̂ is exact after a few impacts.
//! let mut opts = SimulateOptions::new(ExampleName::Va);
//! opts.rate_hz = Some(30.0);
//! let sim = run(&opts).unwrap();
//! let last = sim.impacts.last().unwrap();
//! assert!(last.r_error().unwrap() < 1e-6);
//! ```

pub mod audio;
pub mod batch;
pub mod camera_tags;
pub mod cli;
pub mod clock;
pub mod drag;
pub mod error;
pub mod hybrid;
pub mod import;
pub mod isobmff;
pub mod observer;
pub mod orientation;
pub mod parallel;
pub mod pipeline;
pub mod render;
pub mod report;
pub mod scale;
pub mod simulate;
pub mod timing;
pub mod track;
#[cfg(feature = "video")]
pub mod video;

pub use error::{Error, Result};
