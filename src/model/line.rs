//! A muscle line: one concrete path definition, from a point on the origin attachment to a point
//! on the insertion attachment, through the muscle's via points and obstacle sets.

use nalgebra::Vector3;

use super::{Attachment, Model, MovingPoint, Muscle, PathElement, PathWrap};
use crate::numeric::polynomial;

/// A point of a line, fixed on a body; `condition` makes it a conditional via point, `moving`
/// a point that moves in its body.
#[derive(Clone, Debug, PartialEq)]
pub struct LinePoint {
    /// The body it is fixed on.
    pub body: usize,
    /// The point in the body's frame (for a moving point, its place at the default pose).
    pub point: Vector3<f64>,
    /// `(coordinate, min, max)`, radians: on the path only while the coordinate lies in range.
    pub condition: Option<(usize, f64, f64)>,
    /// How it moves in its body, for a moving point.
    pub moving: Option<Box<MovingPoint>>,
}

impl LinePoint {
    /// A point fixed on `body`.
    pub fn fixed(body: usize, point: Vector3<f64>) -> LinePoint {
        LinePoint { body, point, condition: None, moving: None }
    }

    /// Whether the point is on the path at pose `q`.
    pub fn active(&self, q: &[f64]) -> bool {
        self.condition.is_none_or(|(c, min, max)| q[c] >= min && q[c] <= max)
    }

    /// The point in its body's frame at pose `q`.
    #[inline]
    pub fn at(&self, q: &[f64]) -> Vector3<f64> {
        match &self.moving {
            None => self.point,
            Some(m) => m.at(q),
        }
    }
}

/// One element of a line.
#[derive(Clone, Debug, PartialEq)]
pub enum LineElement {
    /// A point: origin, via point or insertion.
    Point(LinePoint),
    /// An obstacle set wrapped between the points before and after it (index into
    /// [`Model::obstacles`]).
    Obstacle(usize),
}

/// One line of a muscle. Its first and last elements are the origin and insertion points.
#[derive(Clone, Debug, PartialEq)]
pub struct Line {
    /// Index of its muscle in [`Model::muscles`].
    pub muscle: usize,
    /// Which of the muscle's lines it is, from 0.
    pub index_in_muscle: usize,
    /// t on the origin attachment.
    pub t_origin: f64,
    /// t on the insertion attachment (the muscle's t map applied to `t_origin`).
    pub t_insertion: f64,
    /// Origin, path elements, insertion.
    pub elements: Vec<LineElement>,
    /// OpenSim's wraps ([`PathWrap`]), their ranges as indices into `elements` (all points
    /// where a line has these).
    pub wraps: Vec<PathWrap>,
}

impl Line {
    /// The line with its obstacles removed, OpenSim's wraps too: the straight-line model of
    /// Garner & Pandy's Figs 8-9.
    pub fn straight(&self) -> Line {
        let mut l = self.clone();
        l.elements.retain(|e| matches!(e, LineElement::Point(_)));
        l.wraps.clear();
        l
    }

    /// Line `k` of `muscle`'s N lines: t_o = (k + ½)/N, the middle of the k-th of N equal parts,
    /// and t_i = t_map(t_o).
    pub fn new(muscle_index: usize, muscle: &Muscle, k: usize) -> Line {
        let t_origin = (k as f64 + 0.5) / muscle.lines as f64;
        let t_insertion = polynomial(&muscle.t_map, t_origin);
        let end = |a: &Attachment, t: f64| {
            let moving = match a {
                Attachment::Moving { moving, .. } => Some(moving.clone()),
                _ => None,
            };
            LineElement::Point(LinePoint { body: a.body(), point: a.at(t), condition: None, moving })
        };
        let mut elements = vec![end(&muscle.origin, t_origin)];
        for e in &muscle.path {
            elements.push(match e {
                PathElement::Via { body, point, condition, moving } => LineElement::Point(LinePoint {
                    body: *body,
                    point: *point,
                    condition: *condition,
                    moving: moving.clone(),
                }),
                PathElement::Obstacle(o) => LineElement::Obstacle(*o),
            });
        }
        elements.push(end(&muscle.insertion, t_insertion));
        let wraps = muscle.wraps.clone();
        Line { muscle: muscle_index, index_in_muscle: k, t_origin, t_insertion, elements, wraps }
    }

    /// The obstacles the line wraps, in order (its OpenSim wraps last, in theirs).
    pub fn obstacles(&self) -> impl Iterator<Item = usize> + '_ {
        self.elements
            .iter()
            .filter_map(|e| match e {
                LineElement::Obstacle(o) => Some(*o),
                LineElement::Point(_) => None,
            })
            .chain(self.wraps.iter().map(|w| w.obstacle))
    }

    /// The line's obstacle set as `lines.csv` names it: `none`, the kind of its one obstacle,
    /// or the kinds joined by `+` when it has several.
    pub fn obstacle_set(&self, model: &Model) -> String {
        let kinds: Vec<_> = self.obstacles().map(|o| model.obstacles[o].kind()).collect();
        if kinds.is_empty() {
            "none".to_string()
        } else {
            kinds.join("+")
        }
    }

    /// The bodies of the origin and insertion.
    pub fn end_bodies(&self) -> (usize, usize) {
        let body = |e: &LineElement| match e {
            LineElement::Point(p) => p.body,
            LineElement::Obstacle(_) => unreachable!("a line starts and ends with a point"),
        };
        (body(&self.elements[0]), body(&self.elements[self.elements.len() - 1]))
    }
}
