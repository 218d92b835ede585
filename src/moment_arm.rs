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

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::eval::evaluate_line;
use crate::frame::Frame;
use crate::kinematics::{body_frames, place_obstacles, visit_pieces, Piece};
use crate::model::{Joint, Line, Model, ObstacleShape};
use crate::wrap::{ObstacleSet, Status, WrapResult};

/// The instantaneous motion a coordinate gives its body and every body below it: rotation
/// about `axis` through `centre`, both in the root frame.
#[derive(Clone, Copy, Debug)]
pub struct CoordinateMotion {
    /// Unit axis of rotation, root frame.
    pub axis: Vector3<f64>,
    /// A point on the axis, root frame.
    pub centre: Vector3<f64>,
    /// The body whose joint the coordinate drives.
    pub body: usize,
}

/// The motion of every coordinate at pose `q` (body frames `frames`).
pub fn coordinate_motions(model: &Model, q: &[f64], frames: &[Frame]) -> Vec<CoordinateMotion> {
    let mut out =
        vec![CoordinateMotion { axis: Vector3::zeros(), centre: Vector3::zeros(), body: 0 }; model.coordinates.len()];
    for (b, body) in model.bodies.iter().enumerate() {
        let Some(parent) = body.parent else { continue };
        let f = &frames[parent];
        match &body.joint {
            Joint::Hinge { centre, axis, coordinate, .. } => {
                out[*coordinate] =
                    CoordinateMotion { axis: f.axes * axis.into_inner(), centre: f.to_parent(centre), body: b };
            }
            Joint::Ball { centre, axes, sequence, extrinsic, coordinates, .. } => {
                let r = |k: usize| -> Matrix3<f64> {
                    Rotation3::from_axis_angle(&sequence[k].unit(), q[coordinates[k]]).into_inner()
                };
                let e = |k: usize| sequence[k].unit().into_inner();
                // Intrinsic R = R1 R2 R3: coordinate k turns about (R1 … R_{k−1}) e_k; extrinsic
                // R = R3 R2 R1: about (R3 … R_{k+1}) e_k; both in the joint frame A.
                let local = if *extrinsic {
                    [r(2) * r(1) * e(0), r(2) * e(1), e(2)]
                } else {
                    [e(0), r(0) * e(1), r(0) * r(1) * e(2)]
                };
                for k in 0..3 {
                    out[coordinates[k]] =
                        CoordinateMotion { axis: f.axes * axes * local[k], centre: f.to_parent(centre), body: b };
                }
            }
            Joint::Root | Joint::Fixed { .. } => {}
        }
    }
    out
}

/// Whether `body` is `ancestor` or lies below it in the tree.
pub fn moves_with(model: &Model, mut body: usize, ancestor: usize) -> bool {
    loop {
        if body == ancestor {
            return true;
        }
        match model.bodies[body].parent {
            Some(p) => body = p,
            None => return false,
        }
    }
}

fn velocity(model: &Model, m: &CoordinateMotion, body: usize, x: &Vector3<f64>) -> Vector3<f64> {
    if moves_with(model, body, m.body) {
        m.axis.cross(&(x - m.centre))
    } else {
        Vector3::zeros()
    }
}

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
        Piece::Straight(a, b) => add(&a.x, a.body, &b.x, b.body),
        Piece::Wrap { obstacle, placed: set, p, s } => {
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
