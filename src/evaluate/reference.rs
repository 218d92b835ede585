//! The f64 reference for whole lines: one line at one pose, its obstacles wrapped by
//! [`crate::wrap`] between the points around them and its straight pieces summed. Every faster
//! path is held to it; [`super::cpu::evaluate_reference`] runs it over a batch.

use super::path_wrap::wrap_line;
use crate::codes::{Status, FALLBACK, NOT_CONVERGED, PIERCES};
use crate::frame::Frame;
use crate::kinematics::{place_obstacles, visit_pieces, LinePiece};
use crate::model::{Line, Model};
use crate::wrap::{ObstacleSet, WrapResult};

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
    evaluate_line_placed(model, line, q, frames, &place_obstacles(model, frames))
}

/// [`evaluate_line`] with the pose's obstacles already placed ([`place_obstacles`]), as batch
/// evaluation calls it once per pose for all lines. A line with OpenSim wraps takes its path
/// from [`wrap_line`].
pub fn evaluate_line_placed(
    model: &Model,
    line: &Line,
    q: &[f64],
    frames: &[Frame],
    placed: &[ObstacleSet],
) -> LineResult {
    evaluate_line_keeping(model, line, q, frames, placed, None)
}

/// [`evaluate_line_placed`], keeping each obstacle set's path in `kept` (in the line's order)
/// where it is given, so that the moment arms at the same pose need not solve them again
/// ([`super::moment_arm::moment_arms_solved`]).
pub fn evaluate_line_keeping(
    model: &Model,
    line: &Line,
    q: &[f64],
    frames: &[Frame],
    placed: &[ObstacleSet],
    mut kept: Option<&mut Vec<WrapResult>>,
) -> LineResult {
    if let Some(k) = kept.as_deref_mut() {
        k.clear();
    }
    if !line.wraps.is_empty() {
        let w = wrap_line(model, line, q, frames, placed);
        return LineResult { length: w.length, status: w.status, flags: w.flags };
    }
    let mut r = LineResult { length: 0.0, status: Status::Straight, flags: 0 };
    visit_pieces(line, q, frames, placed, |piece| match piece {
        LinePiece::Straight(a, b) => r.length += (b.x - a.x).norm(),
        LinePiece::Wrap { placed: set, p, s, .. } => {
            let w = set.wrap_finite(&p.x, &s.x);
            if let Some(k) = kept.as_deref_mut() {
                k.push(w);
            }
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

/// A point of a line's path at one pose: where it is in the root frame, and for a contact with
/// an obstacle, which (index into [`Model::obstacles`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathPoint {
    /// Position, root frame.
    pub x: nalgebra::Vector3<f64>,
    /// The obstacle it touches, for a contact.
    pub obstacle: Option<usize>,
}

/// Every point of `line`'s path at pose `q`, origin first: its active points and its
/// obstacles' contacts, as a report or a comparison lists them.
pub fn line_path(model: &Model, line: &Line, q: &[f64], frames: &[Frame], placed: &[ObstacleSet]) -> Vec<PathPoint> {
    if !line.wraps.is_empty() {
        let w = wrap_line(model, line, q, frames, placed);
        return w
            .nodes
            .iter()
            .map(|n| PathPoint { x: n.anchor.x, obstacle: n.wrap.map(|k| line.wraps[k].obstacle) })
            .collect();
    }
    let mut out: Vec<PathPoint> = Vec::new();
    let mut push = |x: nalgebra::Vector3<f64>, obstacle: Option<usize>| {
        if obstacle.is_some() || out.last().is_none_or(|p: &PathPoint| p.x != x || p.obstacle.is_some()) {
            out.push(PathPoint { x, obstacle });
        }
    };
    visit_pieces(line, q, frames, placed, |piece| match piece {
        LinePiece::Straight(a, b) => {
            push(a.x, None);
            push(b.x, None);
        }
        LinePiece::Wrap { obstacle, placed: set, p, s } => {
            let w = set.wrap_finite(&p.x, &s.x);
            let points = w.points();
            push(p.x, None);
            for x in &points[1..points.len() - 1] {
                push(*x, Some(obstacle));
            }
            push(s.x, None);
        }
    });
    out
}
