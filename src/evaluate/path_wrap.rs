//! Lines whose obstacles find their own segments: OpenSim's PathWrap ([`crate::model::PathWrap`]).
//! Each wrap looks at every segment between the first and last active point of its range (the
//! other wraps' contact points included) and takes the first segment it must wrap (a mandatory
//! wrap, [`crate::wrap::Engaged`]), else the one it lengthens least; with several wraps they
//! take turns, each removing its own contacts and placing them again, for up to 8 rounds until
//! the length changes by less than 0.5 mm (a path that never settles is flagged not converged).
//! After the first round, where the first wrap found
//! nothing and the second had a point inside it, the two change places (OpenSim's rule). Every
//! wrap is computed exactly over the side its rules give ([`crate::wrap::opensim`]); OpenSim's
//! own later rounds read its contact points where it first placed them, which this does not.

use crate::codes::{Status, NOT_CONVERGED, PIERCES};
use crate::frame::Frame;
use crate::kinematics::Anchor;
use crate::model::{Line, LineElement, Model};
use crate::wrap::{distance, ObstacleSet, WrapResult};

/// Rounds of the wraps' turns at most, and the change of length under which they stop
/// (OpenSim's, in metres; in the model's unit as many of it as make 0.0005 m).
const ROUNDS: usize = 8;
const SETTLED_METRES: f64 = 0.0005;

/// A point of a wrapped line: a point of the line, or a contact of one of its wraps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Node {
    /// Where it is and what it moves with.
    pub anchor: Anchor,
    /// For a point of the line, its index in the line's elements.
    pub element: Option<usize>,
    /// For a contact, the index of its wrap in the line's wraps.
    pub wrap: Option<usize>,
    /// For a contact followed by another contact of the same wrap, the length over the
    /// surface between them.
    pub arc: Option<f64>,
}

/// A line walked into its final path at one pose.
#[derive(Clone, Debug, PartialEq)]
pub struct WrappedLine {
    /// Every point of the path, origin first.
    pub nodes: Vec<Node>,
    /// Its length.
    pub length: f64,
    /// Wrapped if a wrap engaged, inside if a wrap found a point of a segment inside it.
    pub status: Status,
    /// Flag bits ([`crate::codes`]).
    pub flags: u8,
}

impl WrappedLine {
    /// The straight pieces between nodes, as index pairs (the arcs between two contacts of one
    /// wrap left out).
    pub fn straight_pieces(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        (0..self.nodes.len().saturating_sub(1)).filter(|&i| self.nodes[i].arc.is_none()).map(|i| (i, i + 1))
    }
}

/// What a wrap found in its last turn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Found {
    Nothing,
    Inside,
    Wrapped,
}

/// The path of `line` (which has wraps) of `model` at pose `q`, with body frames `frames` and
/// the obstacles placed for this pose.
pub fn wrap_line(model: &Model, line: &Line, q: &[f64], frames: &[Frame], placed: &[ObstacleSet]) -> WrappedLine {
    let mut nodes: Vec<Node> = line
        .elements
        .iter()
        .enumerate()
        .filter_map(|(k, e)| match e {
            LineElement::Point(p) if p.active(q) => {
                Some(Node { anchor: Anchor::of(p, k, q, frames), element: Some(k), wrap: None, arc: None })
            }
            _ => None,
        })
        .collect();
    let n = line.wraps.len();
    let mut order: Vec<usize> = (0..n).collect();
    let mut found = vec![Found::Nothing; n];
    let mut flags = vec![0u8; n];
    let mut last = f64::INFINITY;
    let rounds = if n < 2 { 1 } else { ROUNDS };
    let mut settled = n < 2;
    for round in 0..rounds {
        for &w in &order {
            (found[w], flags[w]) = place_wrap(model, line, w, placed, &mut nodes);
        }
        let length = path_length(&nodes);
        if (length - last).abs() < SETTLED_METRES * model.units.per_metre() {
            settled = true;
            break;
        }
        last = length;
        if round == 0 && n > 1 && found[order[0]] == Found::Nothing && found[order[1]] == Found::Inside {
            order.swap(0, 1);
        }
    }
    let status = found.iter().fold(Status::Straight, |s, f| {
        s.combine(match f {
            Found::Nothing => Status::Straight,
            Found::Wrapped => Status::Wrapped,
            Found::Inside => Status::Inside,
        })
    });
    let length = path_length(&nodes);
    // Wraps that take each other's contacts away can go on turn after turn (two cylinders on
    // one segment, each engaging only where the other has not); the last turn's path stands,
    // flagged.
    let unsettled = if settled { 0 } else { NOT_CONVERGED };
    WrappedLine { nodes, length, status, flags: flags.iter().fold(unsettled, |a, f| a | f) }
}

/// Wrap `w`'s turn: its contacts taken out of `nodes`, then placed on the segment of its range
/// it must wrap, or else lengthens least. Returns what it found and the flags of its path.
fn place_wrap(model: &Model, line: &Line, w: usize, placed: &[ObstacleSet], nodes: &mut Vec<Node>) -> (Found, u8) {
    nodes.retain(|n| n.wrap != Some(w));
    let wrap = &line.wraps[w];
    let in_range = |n: &Node| n.element.is_some_and(|k| k >= wrap.range.0 && k <= wrap.range.1);
    let (Some(start), Some(end)) = (nodes.iter().position(in_range), nodes.iter().rposition(in_range)) else {
        return (Found::Nothing, 0);
    };
    let set = &placed[wrap.obstacle];
    let mut best: Option<(usize, WrapResult, f64)> = None;
    let mut inside = false;
    let mut pierces = false;
    for k in start..end {
        let (a, b) = (&nodes[k], &nodes[k + 1]);
        // The two contacts of one other wrap bound its arc, not a segment.
        if a.wrap.is_some() && a.wrap == b.wrap {
            continue;
        }
        let e = set.engage(&a.anchor.x, &b.anchor.x);
        match e.path.status {
            Status::Inside => inside = true,
            Status::Straight => pierces |= e.path.pierces,
            Status::Wrapped => {
                let added = e.path.length - distance(&a.anchor.x, &b.anchor.x);
                if e.mandatory {
                    best = Some((k, e.path, added));
                    break;
                }
                if best.as_ref().is_none_or(|(_, _, least)| added < *least) {
                    best = Some((k, e.path, added));
                }
            }
        }
    }
    let Some((k, path, _)) = best else {
        let flags = if inside || pierces { PIERCES } else { 0 };
        return (if inside { Found::Inside } else { Found::Nothing }, flags);
    };
    let obstacle_body = model.obstacles[wrap.obstacle].body;
    let points = path.points();
    let segments = path.segments();
    let contacts: Vec<Node> = (1..points.len() - 1)
        .map(|i| Node {
            anchor: Anchor { x: points[i], body: obstacle_body, moving: None },
            element: None,
            wrap: Some(w),
            arc: (i + 1 < points.len() - 1).then(|| segments[i]),
        })
        .collect();
    nodes.splice(k + 1..k + 1, contacts);
    let mut flags = if pierces { PIERCES } else { 0 };
    if path.solve.is_some_and(|s| !s.converged) {
        flags |= NOT_CONVERGED;
    }
    (Found::Wrapped, flags)
}

/// The length of a path: its straight pieces and its wraps' arcs.
fn path_length(nodes: &[Node]) -> f64 {
    nodes.windows(2).map(|p| p[0].arc.unwrap_or_else(|| distance(&p[0].anchor.x, &p[1].anchor.x))).sum()
}
