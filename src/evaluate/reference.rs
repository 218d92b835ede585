//! The f64 reference for whole lines: one line at one pose, its obstacles wrapped by
//! [`crate::wrap`] between the points around them and its straight pieces summed. Every faster
//! path is held to it; [`super::cpu::evaluate_reference`] runs it over a batch.

use crate::codes::{Status, FALLBACK, NOT_CONVERGED, PIERCES};
use crate::frame::Frame;
use crate::kinematics::{place_obstacles, visit_pieces, LinePiece};
use crate::model::{Line, Model};
use crate::wrap::ObstacleSet;

/// One line at one pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineResult {
    /// Total length from origin to insertion.
    pub length: f64,
    /// `Inside` if any obstacle had a bounding point inside it, else `Wrapped` if any obstacle
    /// wrapped, else `Straight`.
    pub status: Status,
    /// Flag bits ([`crate::codes`]).
    pub flags: u8,
}

/// The f64 reference: line `line` at pose `q` (radians), given the body frames at that pose.
pub fn evaluate_line(model: &Model, line: &Line, q: &[f64], frames: &[Frame]) -> LineResult {
    evaluate_line_placed(line, q, frames, &place_obstacles(model, frames))
}

/// [`evaluate_line`] with the pose's obstacles already placed ([`place_obstacles`]), as batch
/// evaluation calls it once per pose for all lines.
pub fn evaluate_line_placed(line: &Line, q: &[f64], frames: &[Frame], placed: &[ObstacleSet]) -> LineResult {
    let mut r = LineResult { length: 0.0, status: Status::Straight, flags: 0 };
    visit_pieces(line, q, frames, placed, |piece| match piece {
        LinePiece::Straight(a, b) => r.length += (b.x - a.x).norm(),
        LinePiece::Wrap { placed: set, p, s, .. } => {
            let w = set.wrap_finite(&p.x, &s.x);
            r.length += w.length;
            r.status = r.status.combine(w.status);
            if w.pierces {
                r.flags |= PIERCES;
            }
            if w.solve.is_some_and(|s| !s.converged) {
                r.flags |= NOT_CONVERGED;
            }
            if w.fallback {
                r.flags |= FALLBACK;
            }
        }
    });
    r
}
