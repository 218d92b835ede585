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

use super::path_wrap::wrap_line;
use super::reference::evaluate_line;
use crate::codes::Status;
use crate::frame::Frame;
use crate::kinematics::motion::velocity;
use crate::kinematics::{
    body_frames, coordinate_motions, own_motions, place_obstacles, visit_pieces, CoordinateMotion, LinePiece,
};
use crate::model::{Line, LineElement, LinePoint, Model, ObstacleShape};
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
    moment_arms_placed(model, line, q, frames, &placed, &coordinate_motions(model, q, frames, coordinates), coordinates)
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
    moment_arms_solved(model, line, q, frames, placed, motions, coordinates, None)
}

/// [`moment_arms_placed`] with the line's obstacle-set paths at this pose already solved, in
/// the line's order (as [`super::reference::evaluate_line_keeping`] keeps them): the same
/// answer without a second solve of each.
#[allow(clippy::too_many_arguments)] // moment_arms_placed's, and the paths
pub fn moment_arms_solved(
    model: &Model,
    line: &Line,
    q: &[f64],
    frames: &[Frame],
    placed: &[ObstacleSet],
    motions: &[CoordinateMotion],
    coordinates: &[usize],
    solved: Option<&[WrapResult]>,
) -> Vec<f64> {
    let mut dl = vec![0.0; coordinates.len()];
    // The velocity of a point of the path under a coordinate's motion m: its body's, and for a
    // point that moves in its body, its own drift there too (at the rate of each coordinate m
    // moves).
    let point_velocity = |m: &CoordinateMotion, x: &Vector3<f64>, body: usize, moving: Option<u32>| {
        let v = velocity(model, m, body, x);
        match moving.map(|i| &line.elements[i as usize]) {
            Some(LineElement::Point(LinePoint { moving: Some(mp), .. })) => {
                let rate = m.parts.iter().fold(Vector3::zeros(), |r, &(j, f, _)| r + mp.rate(q, j) * f);
                v + frames[body].axes * rate
            }
            _ => v,
        }
    };
    let mut add = |a: (&Vector3<f64>, usize, Option<u32>), b: (&Vector3<f64>, usize, Option<u32>)| {
        let d = b.0 - a.0;
        let n = d.norm();
        if n == 0.0 {
            return;
        }
        let u = d / n;
        for (k, &c) in coordinates.iter().enumerate() {
            let m = &motions[c];
            dl[k] += u.dot(&(point_velocity(m, b.0, b.1, b.2) - point_velocity(m, a.0, a.1, a.2)));
        }
    };
    if !line.wraps.is_empty() {
        let w = wrap_line(model, line, q, frames, placed);
        for (i, j) in w.straight_pieces() {
            let (a, b) = (&w.nodes[i].anchor, &w.nodes[j].anchor);
            add((&a.x, a.body, a.moving), (&b.x, b.body, b.moving));
        }
        return dl.into_iter().map(|d| 0.0 - d).collect();
    }
    let mut next = solved.unwrap_or_default().iter();
    visit_pieces(line, q, frames, placed, |piece| match piece {
        LinePiece::Straight(a, b) => add((&a.x, a.body, a.moving), (&b.x, b.body, b.moving)),
        LinePiece::Wrap { obstacle, placed: set, p, s } => {
            let w = next.next().copied().unwrap_or_else(|| set.wrap_finite(&p.x, &s.x));
            let points = w.points();
            let n = points.len();
            let bodies = point_bodies(model, obstacle, &w, p.body, s.body);
            let moving = |i: usize| match i {
                0 => p.moving,
                i if i == n - 1 => s.moving,
                _ => None,
            };
            let pieces = if w.status == Status::Wrapped { straight_pieces(n) } else { &[(0, 1)] };
            for &(i, j) in pieces {
                add((&points[i], bodies[i], moving(i)), (&points[j], bodies[j], moving(j)));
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

/// The coordinates moment arms are taken about, and how: total derivatives (a coupler's and a
/// rhythm's coordinates moving along), or partial ones (every other coordinate held).
#[derive(Clone, Copy, Debug)]
pub struct About<'a> {
    /// The coordinates.
    pub coordinates: &'a [usize],
    /// Partial derivatives rather than total ones.
    pub partial: bool,
}

impl<'a> About<'a> {
    /// Total derivatives about `coordinates`.
    pub fn total(coordinates: &'a [usize]) -> About<'a> {
        About { coordinates, partial: false }
    }

    /// The coordinates' motions at a pose.
    pub fn motions(&self, model: &Model, q: &[f64], frames: &[Frame]) -> Vec<CoordinateMotion> {
        match self.partial {
            true => own_motions(model, q, frames),
            false => coordinate_motions(model, q, frames, self.coordinates),
        }
    }
}
