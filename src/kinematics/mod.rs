//! Poses to body frames: one rigid transform per body per pose ([`body_frames`], and
//! [`FrameCache`] for runs of poses); the instantaneous motion each coordinate gives the bodies
//! below it ([`motion`]); and from the frames, every obstacle and every line's pieces in the
//! root frame ([`pieces`]).

pub mod euler;
pub mod motion;
pub mod pieces;
mod pose;
pub mod rhythm;

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::frame::Frame;
use crate::model::{Joint, Model, SpatialJoint};

pub use motion::{coordinate_motions, moves_with, own_motions, CoordinateMotion, JointMotion};
pub use pieces::{
    bounding_points_in_obstacle_frames, line_pieces, place_obstacle, place_obstacles, visit_pieces, Anchor, LinePiece,
};
pub use pose::{complete_pose, PoseRule};

/// The rotation R(q) of a joint at pose `q` (radians, all of the model's coordinates); for an
/// OpenSim joint, the rotation of its child frame C in its parent frame F.
pub fn joint_rotation(joint: &Joint, q: &[f64]) -> Matrix3<f64> {
    match joint {
        Joint::Root | Joint::Fixed { .. } => Matrix3::identity(),
        Joint::Spatial(s) => spatial_rotation(s, q, 3),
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

/// R(a₁, f₁) ⋯ R(a_k, f_k): the first `k` rotations of an OpenSim joint ([`SpatialJoint`]).
pub fn spatial_rotation(joint: &SpatialJoint, q: &[f64], k: usize) -> Matrix3<f64> {
    joint.rotations[..k].iter().fold(Matrix3::identity(), |r, a| match a.value(q) {
        0.0 => r,
        angle => r * Rotation3::from_axis_angle(&a.axis, angle).into_inner(),
    })
}

/// The translation p of an OpenSim joint's child frame C in its parent frame F.
pub fn spatial_translation(joint: &SpatialJoint, q: &[f64]) -> Vector3<f64> {
    joint.translations.iter().fold(Vector3::zeros(), |p, a| match a.value(q) {
        0.0 => p,
        d => p + a.axis.into_inner() * d,
    })
}

/// A body's frame in its parent's, by its joint at pose `q`: x_parent = c_parent + R (x_child −
/// c_child), or F · X(q) · C⁻¹ for an OpenSim joint (the root's: the identity).
fn joint_frame(joint: &Joint, q: &[f64]) -> Frame {
    let (centre, child_centre) = match joint {
        Joint::Root => return Frame::IDENTITY,
        Joint::Spatial(s) => {
            let x = Frame { origin: spatial_translation(s, q), axes: spatial_rotation(s, q, 3) };
            return s.parent_frame.compose(&x).compose(&s.child_frame.inverse());
        }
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
        Joint::Spatial(s) => &s.coordinates,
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
