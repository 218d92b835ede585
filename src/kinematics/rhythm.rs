//! A shoulder rhythm evaluated ([`crate::model::rhythm`]): from the driver coordinates (the
//! humerus's orientation in the thorax) the clavicle's and scapula's orientation by the
//! regression, the scapula's medial border brought onto the thorax, the clavicle turned about
//! its long axis to keep its ligament's length, and each joint's rotation read back into the
//! joint's own coordinates; and the other way, the drivers read back from a pose's joints.

use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};

use super::body_frames;
use super::euler::{angles, compose};
use crate::frame::Frame;
use crate::model::rhythm::{Rest, Rhythm, CLAVICLE, SCAPULA};
use crate::model::Axis::{X, Y, Z};
use crate::model::{Joint, Model};

/// What one pose of the rhythm came to.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RhythmPose {
    /// Each contact point's distance from its ellipsoid after the solve (TS, AI; the model's
    /// unit, to first order); 0 without a contact.
    pub distances: [f64; 2],
    /// How far the contact solve turned the scapula from the regression's orientation (rad).
    pub adjustment: f64,
    /// Whether the contact solve converged (residual within [`CONTACT_TOLERANCE`]).
    pub converged: bool,
    /// How far the kept line is from its rest length (the model's unit): 0 where the clavicle
    /// can turn to it, else the nearest it comes.
    pub keep_error: f64,
}

impl RhythmPose {
    /// The pose's row of `rhythm.npy`: TS's and AI's distances, the scapula's turn from the
    /// regression in degrees, the kept line's length error.
    pub fn row(&self) -> [f64; 4] {
        [self.distances[0], self.distances[1], self.adjustment.to_degrees(), self.keep_error]
    }
}

/// The contact residual at which the solve has converged: the points' ellipsoid "radius"
/// (1 on the surface through the point at rest) within this of 1.
pub const CONTACT_TOLERANCE: f64 = 1e-12;

/// A bone's anatomical orientation in the thorax's frame.
fn orientation(r: &Rhythm, frames: &[Frame], body: usize, bone: usize) -> Matrix3<f64> {
    frames[r.bodies.thorax].axes.transpose() * frames[body].axes * r.axes[bone]
}

/// A point's ellipsoid "radius": 1 on the ellipsoid of the contact's semi-axes.
fn ellipsoid_radius(c: &crate::model::rhythm::Contact, x_in_thorax: &Vector3<f64>) -> f64 {
    let local = c.axes.transpose() * (x_in_thorax - c.centre);
    local.component_div(&c.radii).norm()
}

/// The rhythm's rest numbers at the model's default pose, computed once.
fn rest(model: &Model, r: &Rhythm) -> Rest {
    *r.rest_cache.0.get_or_init(|| rest_at_default(model, r))
}

fn rest_at_default(model: &Model, r: &Rhythm) -> Rest {
    let frames = body_frames(model, &model.default_pose());
    let b = &r.bodies;
    let (clavicle, scapula) = match r.rest {
        Some((c, s)) => (c.map(f64::to_radians), s.map(f64::to_radians)),
        None => (
            angles(&orientation(r, &frames, b.clavicle, 1), [Y, Z, X]),
            angles(&orientation(r, &frames, b.scapula, 2), [Y, Z, X]),
        ),
    };
    let keep_length =
        (frames[b.clavicle].to_parent(&r.keep.on_clavicle) - frames[b.scapula].to_parent(&r.keep.on_scapula)).norm();
    let scales = match &r.contact {
        None => [1.0; 2],
        Some(c) => c
            .points
            .clone()
            .map(|(_, p)| ellipsoid_radius(c, &frames[b.thorax].to_local(&frames[b.scapula].to_parent(&p)))),
    };
    Rest { clavicle, scapula, keep_length, scales }
}

/// A ball joint's centre in its parent's frame and in its child's.
fn ball_centres(model: &Model, body: usize) -> (Vector3<f64>, Vector3<f64>) {
    match &model.bodies[body].joint {
        Joint::Ball { centre, child_centre, .. } => (*centre, *child_centre),
        _ => unreachable!("the rhythm's bones have ball joints (checked when the model was built)"),
    }
}

/// The frame of `body` whose anatomical orientation in the thorax is `o`, its ball joint's
/// centre held where the parent frame `parent` has it.
fn bone_frame(
    model: &Model,
    r: &Rhythm,
    thorax: &Frame,
    parent: &Frame,
    body: usize,
    bone: usize,
    o: &Matrix3<f64>,
) -> Frame {
    let axes = thorax.axes * o * r.axes[bone].transpose();
    let (centre, child_centre) = ball_centres(model, body);
    Frame { origin: parent.to_parent(&centre) - axes * child_centre, axes }
}

/// Sets the rhythm's driven coordinates of `q` from its drivers (radians); returns what the
/// contact and the clavicle's axial rotation came to.
pub fn drive(model: &Model, r: &Rhythm, q: &mut [f64]) -> RhythmPose {
    let rest = rest(model, r);
    let b = r.bodies;
    let thorax = body_frames(model, q)[b.thorax];
    let [hy, hz, hyy] = r.drivers.map(|d| q[d]);
    let deg = |x: f64| x.to_degrees();
    let (cy, cz) = (
        CLAVICLE[0].at(deg(hy), deg(hz), deg(rest.clavicle[0])).to_radians(),
        CLAVICLE[1].at(deg(hy), deg(hz), deg(rest.clavicle[1])).to_radians(),
    );
    let regressed = [0, 1, 2].map(|k| SCAPULA[k].at(deg(hy), deg(hz), deg(rest.scapula[k])).to_radians());
    let clavicle = |cx: f64| bone_frame(model, r, &thorax, &thorax, b.clavicle, 1, &compose([Y, Z, X], [cy, cz, cx]));
    let scapula = |c: &Frame, s: [f64; 3]| bone_frame(model, r, &thorax, c, b.scapula, 2, &compose([Y, Z, X], s));
    let mut out = RhythmPose { converged: true, ..RhythmPose::default() };
    // The contact moves the scapula, the clavicle's axial rotation the AC joint's centre (where
    // it lies off the clavicle's long axis): a few rounds until neither changes.
    let (mut cx, mut s) = (0.0, regressed);
    for _ in 0..10 {
        let c = clavicle(cx);
        if let Some(contact) = &r.contact {
            let (solved, pose) = solve_contact(contact, &rest.scales, &thorax, |s| scapula(&c, s), s);
            s = solved;
            (out.distances, out.converged) = (pose.distances, pose.converged);
        }
        let f_s = scapula(&c, s);
        let (next, error) = keep_rotation(
            &|cx| clavicle(cx).to_parent(&r.keep.on_clavicle),
            &f_s.to_parent(&r.keep.on_scapula),
            rest.keep_length,
        );
        out.keep_error = error;
        let settled = (next - cx).abs() < 1e-15;
        cx = next;
        if settled {
            break;
        }
    }
    let c = clavicle(cx);
    let f_s = scapula(&c, s);
    let turn = compose([Y, Z, X], regressed).transpose() * compose([Y, Z, X], s);
    out.adjustment = ((turn.trace() - 1.0) / 2.0).clamp(-1.0, 1.0).acos();
    let f_h = bone_frame(model, r, &thorax, &f_s, b.humerus, 3, &compose([Y, Z, Y], [hy, hz, hyy]));
    for (k, (parent, child)) in [(thorax, c), (c, f_s), (f_s, f_h)].iter().enumerate() {
        let body = [b.clavicle, b.scapula, b.humerus][k];
        let values = joint_angles(&model.bodies[body].joint, &(parent.axes.transpose() * child.axes));
        for (j, v) in values.into_iter().enumerate() {
            q[r.driven[3 * k + j]] = v;
        }
    }
    out
}

/// A ball joint's coordinates for its rotation `rot` (child axes in the parent's).
fn joint_angles(joint: &Joint, rot: &Matrix3<f64>) -> [f64; 3] {
    let Joint::Ball { axes, sequence, extrinsic, .. } = joint else {
        unreachable!("the rhythm's bones have ball joints (checked when the model was built)")
    };
    let m = axes.transpose() * rot * axes;
    match extrinsic {
        false => angles(&m, *sequence),
        true => {
            let [a, b, c] = angles(&m, [sequence[2], sequence[1], sequence[0]]);
            [c, b, a]
        }
    }
}

/// Newton on the scapula's protraction Sy and tilt Sx (Sz kept at `start`'s) until TS and
/// AI lie on their ellipsoids; `frame` gives the scapula's frame for its angles.
fn solve_contact(
    c: &crate::model::rhythm::Contact,
    scales: &[f64; 2],
    thorax: &Frame,
    frame: impl Fn([f64; 3]) -> Frame,
    start: [f64; 3],
) -> ([f64; 3], RhythmPose) {
    let residual = |s: [f64; 3]| -> Vector2<f64> {
        let f = frame(s);
        Vector2::from_fn(|k, _| ellipsoid_radius(c, &thorax.to_local(&f.to_parent(&c.points[k].1))) / scales[k] - 1.0)
    };
    let with = |s: [f64; 3], y: f64, x: f64| [y, s[1], x];
    let mut s = start;
    let mut f = residual(s);
    for _ in 0..50 {
        if f.amax() < 1e-15 {
            break;
        }
        // The Jacobian by forward differences: it steers the steps, the residual decides
        // convergence, so its O(h) error costs at most an iteration.
        let h = 1e-7;
        let dy = (residual(with(s, s[0] + h, s[2])) - f) / h;
        let dx = (residual(with(s, s[0], s[2] + h)) - f) / h;
        let Some(step) = Matrix2::from_columns(&[dy, dx]).try_inverse().map(|j| j * f) else { break };
        let next = with(s, s[0] - step[0], s[2] - step[1]);
        let f_next = residual(next);
        if f_next.amax() >= f.amax() && step.amax() < 1e-14 {
            break;
        }
        (s, f) = (next, f_next);
    }
    // The distance from each ellipsoid, to first order: the residual over the gradient's length.
    let distances = [0, 1].map(|k| {
        let p = thorax.to_local(&frame(s).to_parent(&c.points[k].1));
        let local = c.axes.transpose() * (p - c.centre);
        let scaled = c.radii * scales[k];
        let g = local.component_div(&scaled).component_div(&scaled) * 2.0;
        (local.component_div(&scaled).norm_squared() - 1.0).abs() / g.norm()
    });
    (s, RhythmPose { distances, converged: f.amax() <= CONTACT_TOLERANCE, ..RhythmPose::default() })
}

/// The clavicle's axial rotation that keeps the line from its point `on_clavicle(cx)` to `to`
/// at `length`: the point turns on a circle about the long axis, so |P(cx) − to|² is
/// k − 2(α cos cx + β sin cx), solved in closed form; of the two roots the one nearest the
/// rest rotation 0; where none exists, the rotation that comes nearest. Returns it and the
/// length's remaining error.
fn keep_rotation(on_clavicle: &dyn Fn(f64) -> Vector3<f64>, to: &Vector3<f64>, length: f64) -> (f64, f64) {
    let (p0, p1, p2) = (on_clavicle(0.0), on_clavicle(std::f64::consts::FRAC_PI_2), on_clavicle(std::f64::consts::PI));
    let centre = (p0 + p2) / 2.0;
    let (u, v) = (p0 - centre, p1 - centre);
    let w = centre - to;
    // |P − to|² = |w|² + |u|² + 2 (w·u cos + w·v sin), |u| = |v|, u ⊥ v.
    let (alpha, beta) = (w.dot(&u), w.dot(&v));
    let rho = alpha.hypot(beta);
    let target = (length * length - w.norm_squared() - u.norm_squared()) / 2.0;
    let phi = beta.atan2(alpha);
    let wrap = |a: f64| (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
    let cx = if rho == 0.0 {
        0.0
    } else if (target / rho).abs() <= 1.0 {
        let d = (target / rho).acos();
        let (a, b) = (wrap(phi + d), wrap(phi - d));
        if a.abs() <= b.abs() {
            a
        } else {
            b
        }
    } else if target > 0.0 {
        wrap(phi)
    } else {
        wrap(phi + std::f64::consts::PI)
    };
    (cx, ((on_clavicle(cx) - to).norm() - length).abs())
}

/// Reads the drivers of `q` back from its joints: the humerus's anatomical orientation in the
/// thorax as Y-Z-Y.
pub fn read_drivers(model: &Model, r: &Rhythm, q: &mut [f64]) {
    let frames = body_frames(model, q);
    let h = angles(&orientation(r, &frames, r.bodies.humerus, 3), [Y, Z, Y]);
    for (d, v) in r.drivers.iter().zip(h) {
        q[*d] = v;
    }
}

/// The rates of the driven coordinates per unit rate of each driver at `q` (central
/// differences of [`drive`], step 1e-6 rad; the contact and the clavicle's rotation solved to
/// rounding): `rates[j][k]` for driven coordinate j and driver k.
pub fn driver_rates(model: &Model, r: &Rhythm, q: &[f64]) -> [[f64; 3]; 9] {
    let h = 1e-6;
    let mut out = [[0.0; 3]; 9];
    for k in 0..3 {
        let (mut plus, mut minus) = (q.to_vec(), q.to_vec());
        plus[r.drivers[k]] += h;
        minus[r.drivers[k]] -= h;
        drive(model, r, &mut plus);
        drive(model, r, &mut minus);
        for (j, &c) in r.driven.iter().enumerate() {
            let d =
                (plus[c] - minus[c] + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
            out[j][k] = d / (2.0 * h);
        }
    }
    out
}
