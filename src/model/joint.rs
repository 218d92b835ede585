//! Joints: how a body moves relative to its parent, from a hinge to OpenSim's spatial
//! transform.

use nalgebra::{Matrix3, Unit, Vector3};

use super::Function;
use crate::frame::Frame;

/// One rotation axis of an Euler sequence, in the joint frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    /// The joint frame's x axis.
    X,
    /// The joint frame's y axis.
    Y,
    /// The joint frame's z axis.
    Z,
}

impl Axis {
    /// The unit vector of the axis in the joint frame.
    pub fn unit(self) -> Unit<Vector3<f64>> {
        match self {
            Axis::X => Vector3::x_axis(),
            Axis::Y => Vector3::y_axis(),
            Axis::Z => Vector3::z_axis(),
        }
    }
}

/// A joint: a point fixed in the child at `x_child` lies in the parent at
/// `centre + R(q)·(x_child − child_centre)`.
#[derive(Clone, Debug)]
pub enum Joint {
    /// The root body: fixed in the world.
    Root,
    /// No motion.
    Fixed {
        /// The joint centre in the parent's frame.
        centre: Vector3<f64>,
        /// The same point in the child's frame.
        child_centre: Vector3<f64>,
    },
    /// Rotation about one axis.
    Hinge {
        /// The joint centre in the parent's frame.
        centre: Vector3<f64>,
        /// The same point in the child's frame.
        child_centre: Vector3<f64>,
        /// The axis in the parent's frame (right-handed rotation by q).
        axis: Unit<Vector3<f64>>,
        /// Index of its coordinate in [`Model::coordinates`].
        coordinate: usize,
    },
    /// Three rotations about the axes of a joint frame, in an Euler sequence.
    Ball {
        /// The joint centre in the parent's frame.
        centre: Vector3<f64>,
        /// The same point in the child's frame.
        child_centre: Vector3<f64>,
        /// The joint frame's axes (columns) in the parent's frame.
        axes: Matrix3<f64>,
        /// The rotation axes, first to last.
        sequence: [Axis; 3],
        /// Rotations about fixed axes instead of moved ones.
        extrinsic: bool,
        /// Indices of its three coordinates in [`Model::coordinates`].
        coordinates: [usize; 3],
    },
    /// OpenSim's joint: a CustomJoint, or any joint OpenSim builds the same way
    /// ([`SpatialJoint`]).
    Spatial(Box<SpatialJoint>),
}

/// OpenSim's spatial transform between a frame F fixed in the parent and a frame C fixed in the
/// child: C sits in F at X(q) = (R, p), with
///
///   R = R(a₁, f₁) · R(a₂, f₂) · R(a₃, f₃),   p = g₁ t₁ + g₂ t₂ + g₃ t₃,
///
/// R(a, θ) the right-handed rotation by θ about the unit axis a (each rotation about its axis as
/// the ones before have turned it: the axes are given in F and carried along), f_i and g_j each
/// a function of a coordinate (or a constant), t_j unit axes in F, not rotated. A point fixed in
/// the child at x lies in the parent at F · X(q) · C⁻¹ · x. Measured against OpenSim 4.6 on
/// every joint type it builds this way (`tools/opensim_reference.py`).
#[derive(Clone, Debug)]
pub struct SpatialJoint {
    /// F, the joint's frame in the parent body.
    pub parent_frame: Frame,
    /// C, the joint's frame in the child body.
    pub child_frame: Frame,
    /// The three rotation axes, in order.
    pub rotations: [TransformAxis; 3],
    /// The three translation axes.
    pub translations: [TransformAxis; 3],
    /// The coordinates that drive it, in the order they are declared.
    pub coordinates: Vec<usize>,
}

/// One axis of a [`SpatialJoint`]: a unit vector in the joint's parent frame and the function of
/// a coordinate that gives the angle (radians) or distance along it.
#[derive(Clone, Debug)]
pub struct TransformAxis {
    /// The axis, unit, in the joint's parent frame F.
    pub axis: Unit<Vector3<f64>>,
    /// The coordinate its function takes; `None`: the function is a constant.
    pub coordinate: Option<usize>,
    /// Angle or distance as a function of the coordinate's value.
    pub function: Function,
}

impl TransformAxis {
    /// The axis's angle or distance at pose `q`.
    pub fn value(&self, q: &[f64]) -> f64 {
        self.function.value(self.coordinate.map_or(0.0, |c| q[c]))
    }

    /// Its rate of change with the coordinate `c` at pose `q` (0 unless it takes `c`).
    pub fn rate(&self, q: &[f64], c: usize) -> f64 {
        match self.coordinate {
            Some(own) if own == c => self.function.derivative(q[c]),
            _ => 0.0,
        }
    }
}
