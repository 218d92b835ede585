//! Poses to body frames: one rigid transform per body per pose, and from them every line's
//! points and obstacles in the root frame and its bounding points in its obstacles' frames.

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::frame::Frame;
use crate::model::{Joint, Line, LineElement, Model, ObstacleShape};
use crate::wrap::{CappedCylinder, Cylinder, DoubleCylinder, Ellipsoid, ObstacleSet, Sphere};

/// The rotation R(q) of a joint at pose `q` (radians, all of the model's coordinates).
pub fn joint_rotation(joint: &Joint, q: &[f64]) -> Matrix3<f64> {
    match joint {
        Joint::Root | Joint::Fixed { .. } => Matrix3::identity(),
        Joint::Hinge { axis, coordinate, .. } => Rotation3::from_axis_angle(axis, q[*coordinate]).into_inner(),
        Joint::Ball { axes, sequence, extrinsic, coordinates, .. } => {
            let r = |k: usize| Rotation3::from_axis_angle(&sequence[k].unit(), q[coordinates[k]]).into_inner();
            let euler = if *extrinsic { r(2) * r(1) * r(0) } else { r(0) * r(1) * r(2) };
            axes * euler * axes.transpose()
        }
    }
}

/// Every body's frame in the root frame at pose `q`: a point fixed in body b at `x` is at
/// `frames[b].to_parent(x)` in the root frame.
pub fn body_frames(model: &Model, q: &[f64]) -> Vec<Frame> {
    let mut frames = Vec::with_capacity(model.bodies.len());
    chain(model, |b| joint_frame(&model.bodies[b].joint, q), &mut frames);
    frames
}

/// Every body's frame in the root frame into `frames` (emptied first), given each body's frame
/// in its parent's (`joint`, by body index): parents come before their children.
fn chain(model: &Model, joint: impl Fn(usize) -> Frame, frames: &mut Vec<Frame>) {
    frames.clear();
    for (b, body) in model.bodies.iter().enumerate() {
        let frame = match (body.parent, &body.joint) {
            (None, _) | (_, Joint::Root) => Frame::IDENTITY,
            (Some(parent), _) => frames[parent].compose(&joint(b)),
        };
        frames.push(frame);
    }
}

/// A body's frame in its parent's, by its joint at pose `q`: x_parent = c_parent + R (x_child −
/// c_child) (the root's: the identity).
fn joint_frame(joint: &Joint, q: &[f64]) -> Frame {
    let (centre, child_centre) = match joint {
        Joint::Root => return Frame::IDENTITY,
        Joint::Fixed { centre, child_centre }
        | Joint::Hinge { centre, child_centre, .. }
        | Joint::Ball { centre, child_centre, .. } => (*centre, *child_centre),
    };
    let r = joint_rotation(joint, q);
    Frame { origin: centre - r * child_centre, axes: r }
}

/// The coordinates a joint turns by.
fn joint_coordinates(joint: &Joint) -> &[usize] {
    match joint {
        Joint::Root | Joint::Fixed { .. } => &[],
        Joint::Hinge { coordinate, .. } => std::slice::from_ref(coordinate),
        Joint::Ball { coordinates, .. } => coordinates,
    }
}

/// [`body_frames`] for a run of poses, as a sweep gives them: a joint's frame is computed again
/// only where its own coordinates changed since the pose before, so a sweep that moves one joint
/// takes one joint rotation a pose, not one for every joint. The frames are the same to the bit
/// as [`body_frames`] gives. One cache serves one model: it keeps that model's joint frames, and
/// knows a new model only by a different number of bodies or coordinates.
#[derive(Clone, Debug, Default)]
pub struct FrameCache {
    /// The last pose, and each body's frame in its parent's at it.
    q: Vec<f64>,
    joints: Vec<Frame>,
    frames: Vec<Frame>,
}

impl FrameCache {
    /// The body frames at pose `q` (radians, all of the model's coordinates).
    pub fn frames(&mut self, model: &Model, q: &[f64]) -> &[Frame] {
        let fresh = self.q.len() != q.len() || self.joints.len() != model.bodies.len();
        if fresh {
            self.joints.clear();
            self.joints.extend(model.bodies.iter().map(|b| joint_frame(&b.joint, q)));
        } else {
            for (body, joint) in model.bodies.iter().zip(&mut self.joints) {
                // Bitwise, so that a changed −0.0 or NaN is a change too.
                if joint_coordinates(&body.joint).iter().any(|&c| q[c].to_bits() != self.q[c].to_bits()) {
                    *joint = joint_frame(&body.joint, q);
                }
            }
        }
        self.q.clear();
        self.q.extend_from_slice(q);
        let joints = &self.joints;
        chain(model, |b| joints[b], &mut self.frames);
        &self.frames
    }
}

/// The obstacle `index` of `model` in the root frame, given the body frames at a pose.
/// Radii and frames were validated when the model was loaded.
pub fn place_obstacle(model: &Model, index: usize, frames: &[Frame]) -> ObstacleSet {
    let o = &model.obstacles[index];
    let f = &frames[o.body];
    let ok = "validated when the model was loaded";
    match &o.shape {
        ObstacleShape::Sphere { radius, frame } => {
            ObstacleSet::Sphere(Sphere::new(&o.name, *radius, f.compose(frame)).expect(ok))
        }
        ObstacleShape::Cylinder { radius, frame } => {
            ObstacleSet::Cylinder(Cylinder::new(&o.name, *radius, f.compose(frame)).expect(ok))
        }
        ObstacleShape::CappedCylinder { radius, frame } => {
            ObstacleSet::CappedCylinder(CappedCylinder::new(&o.name, *radius, f.compose(frame)).expect(ok))
        }
        ObstacleShape::DoubleCylinder { u_body, u_radius, u_frame, v_body, v_radius, v_frame } => {
            ObstacleSet::DoubleCylinder(DoubleCylinder {
                u: Cylinder::new(&o.name, *u_radius, frames[*u_body].compose(u_frame)).expect(ok),
                v: Cylinder::new(&o.name, *v_radius, frames[*v_body].compose(v_frame)).expect(ok),
            })
        }
        ObstacleShape::Ellipsoid { radii, frame } => {
            ObstacleSet::Ellipsoid(Ellipsoid::new(&o.name, *radii, f.compose(frame)).expect(ok))
        }
    }
}

/// A point of a line at one pose: where it is in the root frame and the body it moves with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Anchor {
    /// Position in the root frame.
    pub x: Vector3<f64>,
    /// The body it is fixed on.
    pub body: usize,
}

/// A piece of a line at one pose, in the root frame.
// A short-lived value built per pose and line: boxing the obstacle would cost an allocation each.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum Piece {
    /// A straight segment between two consecutive points.
    Straight(Anchor, Anchor),
    /// An obstacle set between its bounding points P and S.
    Wrap {
        /// Index into [`Model::obstacles`].
        obstacle: usize,
        /// The obstacle in the root frame.
        placed: ObstacleSet,
        /// Bounding-fixed via point before it.
        p: Anchor,
        /// Bounding-fixed via point after it.
        s: Anchor,
    },
}

/// The line's pieces at pose `q` with body frames `frames`: its active points in the root frame,
/// joined by straight segments, with each obstacle between the points around it.
pub fn line_pieces(model: &Model, line: &Line, q: &[f64], frames: &[Frame]) -> Vec<Piece> {
    let placed = place_obstacles(model, frames);
    let mut pieces = Vec::new();
    visit_pieces(line, q, frames, &placed, |p| pieces.push(p));
    pieces
}

/// Every obstacle of `model` in the root frame, given the body frames at a pose.
pub fn place_obstacles(model: &Model, frames: &[Frame]) -> Vec<ObstacleSet> {
    (0..model.obstacles.len()).map(|o| place_obstacle(model, o, frames)).collect()
}

/// Calls `f` with each piece of `line` at pose `q`, in order, with the obstacles already placed
/// for this pose (`placed`, from [`place_obstacles`]); the allocation-free form of
/// [`line_pieces`] that batch evaluation uses.
pub fn visit_pieces(line: &Line, q: &[f64], frames: &[Frame], placed: &[ObstacleSet], mut f: impl FnMut(Piece)) {
    let mut last: Option<Anchor> = None;
    let mut pending: Option<usize> = None;
    for e in &line.elements {
        match e {
            LineElement::Obstacle(o) => pending = Some(*o),
            LineElement::Point(p) if p.active(q) => {
                let here = Anchor { x: frames[p.body].to_parent(&p.point), body: p.body };
                if let Some(prev) = last {
                    f(match pending.take() {
                        Some(obstacle) => Piece::Wrap { obstacle, placed: placed[obstacle], p: prev, s: here },
                        None => Piece::Straight(prev, here),
                    });
                }
                last = Some(here);
            }
            LineElement::Point(_) => {}
        }
    }
}

/// The bounding points of every obstacle of `line` at pose `q`, each in its obstacle's frame
/// (for a double cylinder, P in U's frame and S in V's, as Appendix E states them).
pub fn bounding_points_in_obstacle_frames(
    model: &Model,
    line: &Line,
    q: &[f64],
) -> Vec<(usize, Vector3<f64>, Vector3<f64>)> {
    let frames = body_frames(model, q);
    line_pieces(model, line, q, &frames)
        .into_iter()
        .filter_map(|piece| match piece {
            Piece::Straight(..) => None,
            Piece::Wrap { obstacle, placed, p, s } => {
                let (fp, fs) = match &placed {
                    ObstacleSet::Sphere(o) => (*o.frame(), *o.frame()),
                    ObstacleSet::Cylinder(o) => (*o.frame(), *o.frame()),
                    ObstacleSet::CappedCylinder(o) => (*o.frame(), *o.frame()),
                    ObstacleSet::DoubleCylinder(o) => (*o.u.frame(), *o.v.frame()),
                    ObstacleSet::Ellipsoid(o) => (*o.frame(), *o.frame()),
                };
                Some((obstacle, fp.to_local(&p.x), fs.to_local(&s.x)))
            }
        })
        .collect()
}

/// Every line of `model` at pose `q` as one JSON object each: muscle, line, the active points in
/// the root frame, and per obstacle its name and bounding points P and S in its own frame, with
/// the line's length and status (`musclewrap inspect`).
pub fn inspect(model: &Model, q: &[f64]) -> Vec<serde_json::Value> {
    let frames = body_frames(model, q);
    model
        .lines()
        .iter()
        .enumerate()
        .map(|(i, line)| {
            let pieces = line_pieces(model, line, q, &frames);
            let mut points = Vec::new();
            for (k, piece) in pieces.iter().enumerate() {
                let (a, b) = match piece {
                    Piece::Straight(a, b) => (a, b),
                    Piece::Wrap { p, s, .. } => (p, s),
                };
                if k == 0 {
                    points.push(serde_json::json!({"body": model.bodies[a.body].name, "x": [a.x.x, a.x.y, a.x.z]}));
                }
                points.push(serde_json::json!({"body": model.bodies[b.body].name, "x": [b.x.x, b.x.y, b.x.z]}));
            }
            let obstacles: Vec<_> = bounding_points_in_obstacle_frames(model, line, q)
                .into_iter()
                .map(|(o, p, s)| serde_json::json!({"obstacle": model.obstacles[o].name, "type": model.obstacles[o].kind(), "p": [p.x, p.y, p.z], "s": [s.x, s.y, s.z]}))
                .collect();
            let r = crate::eval::evaluate_line(model, line, q, &frames);
            serde_json::json!({
                "line": i,
                "muscle": model.muscles[line.muscle].name,
                "line_in_muscle": line.index_in_muscle,
                "points": points,
                "obstacles": obstacles,
                "length": r.length,
                "status": r.status.as_str(),
                "flags": r.flags,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::numeric::SplitMix;

    /// The cache against a fresh [`body_frames`] at every pose of a sequence that sweeps one
    /// coordinate, then others, then jumps anywhere, then flips coordinates between 0 and −0,
    /// in both shipped models (ball joints, hinges) and in a chain with a fixed joint between
    /// two hinges: equal to the bit.
    #[test]
    fn cached_frames_equal_fresh_ones_to_the_bit() {
        let chain = crate::model::file::from_str(
            r#"[model]
name = "chain"
units = "m"
[[body]]
name = "a"
[[body]]
name = "b"
parent = "a"
joint = { type = "hinge", centre = [0.1, 0.0, 0.0], axis = [0.0, 0.0, 1.0] }
coordinates = [ { name = "qb", default = 0.0, min = -90.0, max = 90.0 } ]
[[body]]
name = "c"
parent = "b"
joint = { type = "fixed", centre = [0.0, -0.3, 0.0] }
[[body]]
name = "d"
parent = "c"
joint = { type = "hinge", centre = [0.0, -0.2, 0.1], axis = [0.6, 0.0, 0.8] }
coordinates = [ { name = "qd", default = 0.0, min = -90.0, max = 90.0 } ]
"#,
            "chain",
        )
        .unwrap();
        for model in [crate::model::file::k2_shoulder().unwrap(), crate::model::file::garner_elbow().unwrap(), chain] {
            let n = model.coordinates.len();
            let mut rng = SplitMix(7);
            let mut q = model.default_pose();
            let mut cache = FrameCache::default();
            for step in 0..600 {
                match step / 100 {
                    0 => q[0] = 0.01 * step as f64,
                    1 => q[n - 1] = -0.02 * step as f64,
                    2 | 3 => q[step % n] = rng.uniform(),
                    4 => q.iter_mut().for_each(|x| *x = 2.0 * rng.uniform()),
                    _ => q[step % n] = if (step / n) % 2 == 0 { 0.0 } else { -0.0 },
                }
                let (cached, fresh) = (cache.frames(&model, &q).to_vec(), body_frames(&model, &q));
                for (a, b) in cached.iter().zip(&fresh) {
                    assert!(
                        a.origin
                            .iter()
                            .chain(a.axes.iter())
                            .zip(b.origin.iter().chain(b.axes.iter()))
                            .all(|(x, y)| x.to_bits() == y.to_bits()),
                        "{} step {step}: {a:?} vs {b:?}",
                        model.name
                    );
                }
                assert_eq!(cached.len(), fresh.len());
            }
        }
    }
}
