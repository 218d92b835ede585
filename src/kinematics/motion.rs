//! The instantaneous motion of each coordinate: the turn and the drift it gives its body and
//! every body below it in the tree, from which the velocity of any point of the model follows.

use nalgebra::{Matrix3, Rotation3, Vector3};

use super::rhythm::driver_rates;
use super::{spatial_rotation, spatial_translation};
use crate::frame::Frame;
use crate::model::{Joint, Model, SpatialJoint};

/// The instantaneous motion of the model per unit rate of a coordinate: the joints it moves,
/// each a [`JointMotion`]. Its own joint first (none for a rhythm's driver, which no joint
/// takes); a coordinate tied to another by a coupler moves that one's joint too, at the rate
/// the coupling gives; a rhythm's driver moves every joint the rhythm drives, at the rhythm's
/// rates (moment arms about it are total derivatives along the rhythm).
#[derive(Clone, Debug)]
pub struct CoordinateMotion {
    /// Every coordinate it moves: its index, its rate per unit rate of this one, and its own
    /// joint's motion at that rate; this coordinate's own joint (rate 1) first where it has one.
    pub parts: Vec<(usize, f64, JointMotion)>,
}

impl CoordinateMotion {
    /// Whether it moves any joint but its own (a coupler's, a rhythm's).
    pub fn is_coupled(&self) -> bool {
        self.parts.len() > 1
    }
}

/// One joint's part of a [`CoordinateMotion`].
#[derive(Clone, Copy, Debug)]
pub struct JointMotion {
    /// Axis of rotation times the rate of turn, root frame (unit for a hinge or ball joint).
    pub axis: Vector3<f64>,
    /// A point on the axis, root frame.
    pub centre: Vector3<f64>,
    /// The velocity of `centre` (zero unless the joint translates with the coordinate).
    pub linear: Vector3<f64>,
    /// The body whose joint the coordinate drives.
    pub body: usize,
}

impl JointMotion {
    /// No motion at all.
    const NONE: JointMotion = JointMotion {
        axis: Vector3::new(0.0, 0.0, 0.0),
        centre: Vector3::new(0.0, 0.0, 0.0),
        linear: Vector3::new(0.0, 0.0, 0.0),
        body: 0,
    };

    /// The same motion at `rate` times the speed.
    fn times(&self, rate: f64) -> JointMotion {
        JointMotion { axis: self.axis * rate, linear: self.linear * rate, ..*self }
    }
}

/// The motion of every coordinate at pose `q` (body frames `frames`), couplers and the
/// rhythm included: an independent coordinate of a coupler dependent = Σ fᵢ(qᵢ) also moves the
/// dependent one's joint at fᵢ′ times its rate, and the dependent one of a coupler of one term,
/// along the coupling, the independent one's at 1/f′ (OpenSim's moment arms take both along
/// the constraint); a rhythm's driver among `about` moves the joints the rhythm drives at its
/// rates there ([`driver_rates`]: the rhythm is evaluated six times more, so only for drivers
/// asked about). Joint moment arms, the partial derivatives, take [`joint_motions`].
pub fn coordinate_motions(model: &Model, q: &[f64], frames: &[Frame], about: &[usize]) -> Vec<CoordinateMotion> {
    let own = joint_motions(model, q, frames);
    let mut out: Vec<CoordinateMotion> = own
        .iter()
        .enumerate()
        .map(|(c, &m)| CoordinateMotion { parts: if model.is_driver(c) { Vec::new() } else { vec![(c, 1.0, m)] } })
        .collect();
    for k in &model.couplers {
        for (i, f) in &k.terms {
            let slope = f.derivative(q[*i]);
            out[*i].parts.push((k.dependent, slope, own[k.dependent].times(slope)));
            if slope != 0.0 && k.terms.len() == 1 {
                out[k.dependent].parts.push((*i, 1.0 / slope, own[*i].times(1.0 / slope)));
            }
        }
    }
    if let Some(r) = model.rhythm.as_ref().filter(|r| r.drivers.iter().any(|d| about.contains(d))) {
        let rates = driver_rates(model, r, q);
        for (k, &d) in r.drivers.iter().enumerate() {
            for (j, &c) in r.driven.iter().enumerate() {
                out[d].parts.push((c, rates[j][k], own[c].times(rates[j][k])));
            }
        }
    }
    out
}

/// Each coordinate's motion of its own joint alone (a driver's: none): the motions of
/// partial derivatives, every other coordinate held.
pub fn own_motions(model: &Model, q: &[f64], frames: &[Frame]) -> Vec<CoordinateMotion> {
    joint_motions(model, q, frames)
        .into_iter()
        .enumerate()
        .map(|(c, m)| CoordinateMotion { parts: if model.is_driver(c) { Vec::new() } else { vec![(c, 1.0, m)] } })
        .collect()
}

/// Each coordinate's motion of its own joint.
pub fn joint_motions(model: &Model, q: &[f64], frames: &[Frame]) -> Vec<JointMotion> {
    let mut out = vec![JointMotion::NONE; model.coordinates.len()];
    for (b, body) in model.bodies.iter().enumerate() {
        let Some(parent) = body.parent else { continue };
        let f = &frames[parent];
        let zero = Vector3::zeros();
        match &body.joint {
            Joint::Hinge { centre, axis, coordinate, .. } => {
                out[*coordinate] = JointMotion {
                    axis: f.axes * axis.into_inner(),
                    centre: f.to_parent(centre),
                    linear: zero,
                    body: b,
                };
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
                    out[coordinates[k]] = JointMotion {
                        axis: f.axes * axes * local[k],
                        centre: f.to_parent(centre),
                        linear: zero,
                        body: b,
                    };
                }
            }
            Joint::Spatial(s) => spatial_motions(s, q, &f.compose(&s.parent_frame), b, &mut out),
            Joint::Root | Joint::Fixed { .. } => {}
        }
    }
    out
}

/// The motions an OpenSim joint's coordinates give it, its parent frame F at `f` in the root
/// frame: in F, coordinate c turns the child at ω = Σ f_i'(q) (R₁ ⋯ R_{i−1}) a_i about the child
/// frame's origin p, which drifts at Σ g_j'(q) t_j.
fn spatial_motions(s: &SpatialJoint, q: &[f64], f: &Frame, body: usize, out: &mut [JointMotion]) {
    let before: [Matrix3<f64>; 3] = [0, 1, 2].map(|k| spatial_rotation(s, q, k));
    let centre = f.to_parent(&spatial_translation(s, q));
    for &c in &s.coordinates {
        let omega = s.rotations.iter().zip(&before).fold(Vector3::zeros(), |w, (a, r)| match a.rate(q, c) {
            0.0 => w,
            rate => w + r * a.axis.into_inner() * rate,
        });
        let drift = s.translations.iter().fold(Vector3::zeros(), |v, a| match a.rate(q, c) {
            0.0 => v,
            rate => v + a.axis.into_inner() * rate,
        });
        out[c] = JointMotion { axis: f.axes * omega, centre, linear: f.axes * drift, body };
    }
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
    m.parts.iter().fold(Vector3::zeros(), |v, (_, _, part)| v + joint_velocity(model, part, body, x))
}

fn joint_velocity(model: &Model, m: &JointMotion, body: usize, x: &Vector3<f64>) -> Vector3<f64> {
    if moves_with(model, body, m.body) {
        m.axis.cross(&(x - m.centre)) + m.linear
    } else {
        Vector3::zeros()
    }
}
