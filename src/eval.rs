//! Evaluation of muscle lines at poses: length, status and flags per (pose, line).
//!
//! [`evaluate_line`] is the f64 reference for one line at one pose; [`Evaluator`] runs a whole
//! batch, on the GPU where a kernel exists for a line's obstacle set and on the CPU reference
//! otherwise, and merges the two in order.

use crate::frame::Frame;
use crate::kinematics::{body_frames, line_pieces, Piece, PlacedObstacle};
use crate::model::{Line, Model};
use crate::wrap::Status;

/// Bits of the per-(pose, line) flags byte (`flags.npy`).
pub mod flags {
    /// A straight piece of the path cuts an obstacle's solid (see `WrapResult::pierces`).
    pub const PIERCES: u8 = 1;
    /// The line passes an obstacle that has no wrapping yet (the ellipsoid): evaluated straight.
    pub const UNWRAPPED_OBSTACLE: u8 = 2;
    /// An iterative obstacle set's solve did not converge.
    pub const NOT_CONVERGED: u8 = 4;
    /// The capped cylinder's decision tree had no valid answer; the fall-back path was used.
    pub const FALLBACK: u8 = 8;
}

/// The status codes of `status.npy`.
pub fn status_code(s: Status) -> u8 {
    match s {
        Status::Straight => 0,
        Status::Wrapped => 1,
        Status::Inside => 2,
    }
}

/// The status of a code of `status.npy`.
pub fn status_from_code(c: u8) -> Option<Status> {
    match c {
        0 => Some(Status::Straight),
        1 => Some(Status::Wrapped),
        2 => Some(Status::Inside),
        _ => None,
    }
}

/// One line at one pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineResult {
    /// Total length from origin to insertion.
    pub length: f64,
    /// `Inside` if any obstacle had a bounding point inside it, else `Wrapped` if any obstacle
    /// wrapped, else `Straight`.
    pub status: Status,
    /// [`flags`] bits.
    pub flags: u8,
}

/// The f64 reference: line `line` at pose `q` (radians), given the body frames at that pose.
pub fn evaluate_line(model: &Model, line: &Line, q: &[f64], frames: &[Frame]) -> LineResult {
    let mut r = LineResult { length: 0.0, status: Status::Straight, flags: 0 };
    for piece in line_pieces(model, line, q, frames) {
        match piece {
            Piece::Straight(a, b) => r.length += (b - a).norm(),
            Piece::Wrap { placed: PlacedObstacle::Ellipsoid { .. }, p, s, .. } => {
                r.length += (s - p).norm();
                r.flags |= flags::UNWRAPPED_OBSTACLE;
            }
            Piece::Wrap { placed: PlacedObstacle::Set(set), p, s, .. } => {
                let w = set.wrap_finite(&p, &s);
                r.length += w.length;
                r.status = match (r.status, w.status) {
                    (Status::Inside, _) | (_, Status::Inside) => Status::Inside,
                    (Status::Wrapped, _) | (_, Status::Wrapped) => Status::Wrapped,
                    _ => Status::Straight,
                };
                if w.pierces {
                    r.flags |= flags::PIERCES;
                }
                if w.solve.is_some_and(|s| !s.converged) {
                    r.flags |= flags::NOT_CONVERGED;
                }
                if w.fallback {
                    r.flags |= flags::FALLBACK;
                }
            }
        }
    }
    r
}

/// Results of a batch: row-major (pose, line) arrays.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Batch {
    /// Number of poses.
    pub n_poses: usize,
    /// Number of lines.
    pub n_lines: usize,
    /// Length per (pose, line), in the model's unit.
    pub lengths: Vec<f64>,
    /// Status code per (pose, line) ([`status_code`]).
    pub status: Vec<u8>,
    /// [`flags`] per (pose, line).
    pub flags: Vec<u8>,
}

/// Every line at every pose of `poses` (row-major, `model.coordinates.len()` values a pose) on
/// the CPU reference.
pub fn evaluate_cpu(model: &Model, lines: &[Line], poses: &[f64]) -> Batch {
    let n = model.coordinates.len().max(1);
    let n_poses = if model.coordinates.is_empty() { 0 } else { poses.len() / n };
    let mut batch = Batch { n_poses, n_lines: lines.len(), ..Batch::default() };
    for q in poses.chunks_exact(n).take(n_poses) {
        let frames = body_frames(model, q);
        for line in lines {
            let r = evaluate_line(model, line, q, &frames);
            batch.lengths.push(r.length);
            batch.status.push(status_code(r.status));
            batch.flags.push(r.flags);
        }
    }
    batch
}
