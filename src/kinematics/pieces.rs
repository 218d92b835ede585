//! Where the obstacles and the lines' pieces are at one pose: every obstacle placed in the root
//! frame from its body's frame, and each line walked into straight pieces and wraps between
//! its active points.

use nalgebra::Vector3;

use super::body_frames;
use crate::frame::Frame;
use crate::model::{Line, LineElement, LinePoint, Model, ObstacleShape};
use crate::wrap::{CappedCylinder, Cylinder, DoubleCylinder, Ellipsoid, ObstacleSet, Sphere, WrapCylinder, WrapSphere};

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
        ObstacleShape::WrapSphere { radius, frame, quadrant } => ObstacleSet::WrapSphere(WrapSphere {
            sphere: Sphere::new(&o.name, *radius, f.compose(frame)).expect(ok),
            quadrant: *quadrant,
        }),
        ObstacleShape::WrapCylinder { radius, length, frame, quadrant } => ObstacleSet::WrapCylinder(
            WrapCylinder::new(&o.name, *radius, *length, *quadrant, f.compose(frame)).expect(ok),
        ),
    }
}

/// A point of a line at one pose: where it is in the root frame and the body it moves with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Anchor {
    /// Position in the root frame.
    pub x: Vector3<f64>,
    /// The body it is fixed on.
    pub body: usize,
    /// For a point that moves in its body, its index in the line's elements.
    pub moving: Option<u32>,
}

impl Anchor {
    /// The anchor of the line point `p`, element `index` of its line, at pose `q`.
    #[inline]
    pub fn of(p: &LinePoint, index: usize, q: &[f64], frames: &[Frame]) -> Anchor {
        Anchor { x: frames[p.body].to_parent(&p.at(q)), body: p.body, moving: p.moving.as_ref().map(|_| index as u32) }
    }
}

/// A piece of a line at one pose, in the root frame.
// A short-lived value built per pose and line: boxing the obstacle would cost an allocation each.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum LinePiece {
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
pub fn line_pieces(model: &Model, line: &Line, q: &[f64], frames: &[Frame]) -> Vec<LinePiece> {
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
pub fn visit_pieces(line: &Line, q: &[f64], frames: &[Frame], placed: &[ObstacleSet], mut f: impl FnMut(LinePiece)) {
    let mut last: Option<Anchor> = None;
    let mut pending: Option<usize> = None;
    for (k, e) in line.elements.iter().enumerate() {
        match e {
            LineElement::Obstacle(o) => pending = Some(*o),
            LineElement::Point(p) if p.active(q) => {
                let here = Anchor::of(p, k, q, frames);
                if let Some(prev) = last {
                    f(match pending.take() {
                        Some(obstacle) => LinePiece::Wrap { obstacle, placed: placed[obstacle], p: prev, s: here },
                        None => LinePiece::Straight(prev, here),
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
            LinePiece::Straight(..) => None,
            LinePiece::Wrap { obstacle, placed, p, s } => {
                let (fp, fs) = match &placed {
                    ObstacleSet::Sphere(o) => (*o.frame(), *o.frame()),
                    ObstacleSet::Cylinder(o) => (*o.frame(), *o.frame()),
                    ObstacleSet::CappedCylinder(o) => (*o.frame(), *o.frame()),
                    ObstacleSet::DoubleCylinder(o) => (*o.u.frame(), *o.v.frame()),
                    ObstacleSet::Ellipsoid(o) => (*o.frame(), *o.frame()),
                    ObstacleSet::WrapSphere(o) => (*o.sphere.frame(), *o.sphere.frame()),
                    ObstacleSet::WrapCylinder(o) => (*o.frame(), *o.frame()),
                };
                Some((obstacle, fp.to_local(&p.x), fs.to_local(&s.x)))
            }
        })
        .collect()
}
