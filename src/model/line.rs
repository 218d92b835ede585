//! A muscle line: one concrete path definition, from a point on the origin attachment to a point
//! on the insertion attachment, through the muscle's via points and obstacle sets.

use nalgebra::Vector3;

use super::{Model, Muscle, PathElement};
use crate::numeric::polynomial;

/// A point of a line, fixed on a body; `condition` makes it a conditional via point.
#[derive(Clone, Debug, PartialEq)]
pub struct LinePoint {
    /// The body it is fixed on.
    pub body: usize,
    /// The point in the body's frame.
    pub point: Vector3<f64>,
    /// `(coordinate, min, max)`, radians: on the path only while the coordinate lies in range.
    pub condition: Option<(usize, f64, f64)>,
}

impl LinePoint {
    /// Whether the point is on the path at pose `q`.
    pub fn active(&self, q: &[f64]) -> bool {
        self.condition.is_none_or(|(c, min, max)| q[c] >= min && q[c] <= max)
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
}

impl Line {
    /// Line `k` of `muscle`'s N lines: t_o = (k + ½)/N, the middle of the k-th of N equal parts,
    /// and t_i = t_map(t_o).
    pub fn new(muscle_index: usize, muscle: &Muscle, k: usize) -> Line {
        let t_origin = (k as f64 + 0.5) / muscle.lines as f64;
        let t_insertion = polynomial(&muscle.t_map, t_origin);
        let point = |body, point| LineElement::Point(LinePoint { body, point, condition: None });
        let mut elements = vec![point(muscle.origin.body(), muscle.origin.at(t_origin))];
        for e in &muscle.path {
            elements.push(match e {
                PathElement::Via { body, point, condition } => {
                    LineElement::Point(LinePoint { body: *body, point: *point, condition: *condition })
                }
                PathElement::Obstacle(o) => LineElement::Obstacle(*o),
            });
        }
        elements.push(point(muscle.insertion.body(), muscle.insertion.at(t_insertion)));
        Line { muscle: muscle_index, index_in_muscle: k, t_origin, t_insertion, elements }
    }

    /// The obstacles the line wraps, in order.
    pub fn obstacles(&self) -> impl Iterator<Item = usize> + '_ {
        self.elements.iter().filter_map(|e| match e {
            LineElement::Obstacle(o) => Some(*o),
            LineElement::Point(_) => None,
        })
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
