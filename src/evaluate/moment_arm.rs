//! Moment arms r = −∂L/∂q (DESIGN.md): positive when the muscle shortens as q grows, in the
//! model's length unit per radian.
//!
//! The analytic form needs no re-solve: a shortest path is stationary in its contact points, so
//! ∂L/∂q is the sum over its straight pieces of the piece's unit direction dotted with the
//! velocity of its end minus that of its start, each end moving with the body it belongs to (an
//! origin, via point or insertion with its bone, an obstacle contact with its obstacle's bone).
//! Arcs add nothing: they lie on rigid surfaces that carry them along. With one obstacle this is
//! the bounding points' velocities relative to the obstacle; with a double cylinder whose
//! cylinders sit on different bodies, the segment GH carries their relative motion.

use nalgebra::Vector3;

use super::reference::evaluate_line;
use crate::codes::Status;
use crate::frame::Frame;
use crate::kinematics::motion::velocity;
use crate::kinematics::{body_frames, coordinate_motions, place_obstacles, visit_pieces, CoordinateMotion, LinePiece};
use crate::model::{Line, Model, ObstacleShape};
use crate::wrap::{ObstacleSet, WrapResult};

/// The straight pieces of a wrapped path, as index pairs into its points: P–Q and T–S, and G–H
/// for a double cylinder; arcs in between.
fn straight_pieces(n_points: usize) -> &'static [(usize, usize)] {
    match n_points {
        2 => &[(0, 1)],
        4 => &[(0, 1), (2, 3)],
        5 => &[(0, 1), (3, 4)],
        6 => &[(0, 1), (2, 3), (4, 5)],
        _ => &[],
    }
}

/// The body each point of an obstacle set's path moves with.
fn point_bodies(model: &Model, obstacle: usize, w: &WrapResult, p_body: usize, s_body: usize) -> [usize; 6] {
    let n = w.points().len();
    let mut bodies = [model.obstacles[obstacle].body; 6];
    bodies[0] = p_body;
    bodies[n - 1] = s_body;
    if let ObstacleShape::DoubleCylinder { u_body, v_body, .. } = model.obstacles[obstacle].shape {
        match (n, w.active) {
            (6, _) => {
                bodies[1..3].fill(u_body);
                bodies[3..5].fill(v_body);
            }
            (4, Some([false, true])) => bodies[1..3].fill(v_body),
            (4, _) => bodies[1..3].fill(u_body),
            _ => {}
        }
    }
    bodies
}

/// Analytic moment arms of `line` at pose `q` about each coordinate in `coordinates`.
pub fn moment_arms(model: &Model, line: &Line, q: &[f64], frames: &[Frame], coordinates: &[usize]) -> Vec<f64> {
    let placed = place_obstacles(model, frames);
    moment_arms_placed(model, line, q, frames, &placed, &coordinate_motions(model, q, frames), coordinates)
}

/// [`moment_arms`] with the pose's obstacles placed ([`place_obstacles`]) and coordinate motions
/// ([`coordinate_motions`]) computed once for all lines, as batch evaluation calls it.
pub fn moment_arms_placed(
    model: &Model,
    line: &Line,
    q: &[f64],
    frames: &[Frame],
    placed: &[ObstacleSet],
    motions: &[CoordinateMotion],
    coordinates: &[usize],
) -> Vec<f64> {
    let mut dl = vec![0.0; coordinates.len()];
    let mut add = |a: &Vector3<f64>, ab: usize, b: &Vector3<f64>, bb: usize| {
        let d = b - a;
        let n = d.norm();
        if n == 0.0 {
            return;
        }
        let u = d / n;
        for (k, &c) in coordinates.iter().enumerate() {
            let m = &motions[c];
            dl[k] += u.dot(&(velocity(model, m, bb, b) - velocity(model, m, ab, a)));
        }
    };
    visit_pieces(line, q, frames, placed, |piece| match piece {
        LinePiece::Straight(a, b) => add(&a.x, a.body, &b.x, b.body),
        LinePiece::Wrap { obstacle, placed: set, p, s } => {
            let w = set.wrap_finite(&p.x, &s.x);
            let points = w.points();
            let bodies = point_bodies(model, obstacle, &w, p.body, s.body);
            let pieces = if w.status == Status::Wrapped { straight_pieces(points.len()) } else { &[(0, 1)] };
            for &(i, j) in pieces {
                add(&points[i], bodies[i], &points[j], bodies[j]);
            }
        }
    });
    dl.into_iter().map(|d| 0.0 - d).collect() // never -0.0
}

/// Central finite-difference moment arms −(L(q + h) − L(q − h)) / 2h, h in radians.
pub fn moment_arms_fd(model: &Model, line: &Line, q: &[f64], coordinates: &[usize], h: f64) -> Vec<f64> {
    let length = |q: &[f64]| evaluate_line(model, line, q, &body_frames(model, q)).length;
    coordinates
        .iter()
        .map(|&c| {
            let (mut plus, mut minus) = (q.to_vec(), q.to_vec());
            plus[c] += h;
            minus[c] -= h;
            -(length(&plus) - length(&minus)) / (2.0 * h)
        })
        .collect()
}
