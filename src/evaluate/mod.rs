//! Evaluation of muscle lines at poses: length, status and flags per (pose, line), and moment
//! arms about chosen coordinates.
//!
//! - [`mod@reference`]: the f64 reference for one line at one pose, the oracle of every faster path;
//!   [`moment_arm`]: its analytic moment arms (and central differences to check them);
//!   [`path_wrap`]: the path of a line whose OpenSim wraps find their own segments.
//! - [`plan`]: the closed-form plan, which lines the batch executors take and what they are
//!   made of, built once and read by each executor: the CPU batch path ([`cpu`]) and the GPU
//!   kernels ([`gpu`]).
//! - [`Evaluator`]: device choice and chunks in flight over all of them; its results are
//!   [`Batch`]es, streamed chunk by chunk or gathered whole ([`Collected`]).

pub mod batch;
pub mod collect;
pub mod cpu;
pub mod evaluator;
pub mod gpu;
pub mod moment_arm;
pub mod path_wrap;
pub mod plan;
pub mod reference;

pub use batch::{Batch, Chunk};
pub use collect::Collected;
pub use evaluator::{DeviceChoice, Evaluator, RhythmStats, SOFTWARE_CHUNK_EVALUATIONS};
pub use reference::{evaluate_line, evaluate_line_placed, line_path, LineResult, PathPoint};
