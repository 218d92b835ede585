//! The instantaneous motion of each coordinate: the rotation it gives its body and every body
//! below it in the tree, from which the velocity of any point of the model follows.

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::frame::Frame;
use crate::model::{Joint, Model};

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

/// The velocity of the point `x` (root frame) fixed on `body` under the coordinate motion `m`,
/// per unit rate of the coordinate.
pub fn velocity(model: &Model, m: &CoordinateMotion, body: usize, x: &Vector3<f64>) -> Vector3<f64> {
    if moves_with(model, body, m.body) {
        m.axis.cross(&(x - m.centre))
    } else {
        Vector3::zeros()
    }
}
