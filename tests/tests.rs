//! Integration tests, one binary with a module per area (tests/tests/*.rs).

#[path = "tests/analyze.rs"]
mod analyze;
#[path = "tests/audio.rs"]
mod audio;
#[path = "tests/batch.rs"]
mod batch;
#[path = "tests/cli.rs"]
mod cli;
#[path = "tests/drag.rs"]
mod drag;
#[path = "tests/examples.rs"]
mod examples;
#[path = "tests/hybrid.rs"]
mod hybrid;
#[path = "tests/media.rs"]
mod media;
#[path = "tests/observer_api.rs"]
mod observer_api;
#[path = "tests/phone.rs"]
mod phone;
#[path = "tests/pipeline.rs"]
mod pipeline;
#[path = "tests/properties.rs"]
mod properties;
#[path = "tests/real_clips.rs"]
mod real_clips;
#[path = "tests/sampled.rs"]
mod sampled;
#[path = "tests/schema.rs"]
mod schema;
#[path = "tests/slurm.rs"]
mod slurm;
#[path = "tests/timing.rs"]
mod timing;
#[path = "tests/track.rs"]
mod track;
#[path = "tests/video.rs"]
mod video;
