//! The closed-form plan: which lines the batch executors take, and what each of them is made
//! of. A line is closed-form when every point of it is fixed on a body (no conditional or
//! moving point) and it wraps at most one obstacle between given points, a sphere or a
//! cylinder (Appendices C and D). Its
//! straight pieces with both ends on one body have the same length at every pose, measured here
//! once; its other pieces (the wrap, and the straight pieces between two bodies) are evaluated
//! per pose.
//!
//! The plan is built once per evaluator and read by every executor: the CPU batch path
//! (`cpu/`), the lean GPU kernel (`gpu/lean.rs`) and the full one (`gpu/full.rs`), each of which
//! lays it out its own way. [`FrameTable`] is the per-pose table of relative frames that the
//! CPU path and the lean kernel take their end points through.

use nalgebra::Vector3;

use crate::frame::Frame;
use crate::model::{Line, LineElement, Model, ObstacleShape};

/// The obstacle sets with a closed form that the batch executors evaluate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum WrapKind {
    /// Appendix C.
    Sphere,
    /// Appendix D.
    Cylinder,
}

/// The wrap of a closed-form line: its obstacle, resolved to what the executors need.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClosedWrap {
    /// The point after which it wraps (index into [`ClosedForm::points`]).
    pub after: usize,
    /// Index into [`Model::obstacles`].
    pub obstacle: usize,
    /// Sphere or cylinder.
    pub kind: WrapKind,
    /// Its radius (signed for the cylinder).
    pub radius: f64,
    /// The body it is fixed on.
    pub body: usize,
    /// Its frame in that body's frame.
    pub frame: Frame,
}

/// A line of fixed points with at most one sphere or cylinder.
#[derive(Clone, Debug, PartialEq)]
pub struct ClosedForm {
    /// (body, point in the body's frame), origin first.
    pub points: Vec<(usize, Vector3<f64>)>,
    /// The wrap, if any.
    pub wrap: Option<ClosedWrap>,
}

impl ClosedForm {
    /// The closed form of `line`, or `None` when it has a conditional or moving point, OpenSim
    /// wraps, more than one obstacle, or an obstacle other than a sphere or a cylinder.
    pub fn of(model: &Model, line: &Line) -> Option<ClosedForm> {
        if !line.wraps.is_empty() {
            return None;
        }
        let mut form = ClosedForm { points: Vec::new(), wrap: None };
        for e in &line.elements {
            match e {
                LineElement::Point(p) if p.condition.is_some() || p.moving.is_some() => return None,
                LineElement::Point(p) => form.points.push((p.body, p.point)),
                LineElement::Obstacle(o) => {
                    let obstacle = &model.obstacles[*o];
                    let (kind, radius, frame) = match &obstacle.shape {
                        ObstacleShape::Sphere { radius, frame } => (WrapKind::Sphere, *radius, *frame),
                        ObstacleShape::Cylinder { radius, frame } => (WrapKind::Cylinder, *radius, *frame),
                        _ => return None,
                    };
                    if form.wrap.is_some() {
                        return None;
                    }
                    let after = form.points.len() - 1;
                    form.wrap = Some(ClosedWrap { after, obstacle: *o, kind, radius, body: obstacle.body, frame });
                }
            }
        }
        Some(form)
    }

    /// The length of its straight pieces with both ends on one body, the same at every pose,
    /// and the first point k of each of its other pieces (from point k to k + 1), in order: the
    /// wrap, and the straight pieces between two bodies, which the batch paths evaluate per pose.
    pub fn split_fixed(&self) -> (f64, Vec<usize>) {
        let (mut fixed, mut moving) = (0.0, Vec::new());
        for (k, pair) in self.points.windows(2).enumerate() {
            if self.wrap.is_none_or(|w| w.after != k) && pair[0].0 == pair[1].0 {
                fixed += (pair[1].1 - pair[0].1).norm();
            } else {
                moving.push(k);
            }
        }
        (fixed, moving)
    }
}

/// A piece of a planned line evaluated per pose: a straight segment between points on two
/// bodies, or the wrap between its bounding points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlannedPiece {
    /// Its start: (body, point in the body's frame).
    pub p: (usize, Vector3<f64>),
    /// Its end.
    pub s: (usize, Vector3<f64>),
    /// The wrap between them; `None` for a straight segment.
    pub wrap: Option<ClosedWrap>,
}

/// One line of the plan.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannedLine {
    /// Index into the evaluated lines.
    pub line: usize,
    /// The line's closed form.
    pub form: ClosedForm,
    /// The length of its straight pieces with both ends on one body ([`ClosedForm::split_fixed`]).
    pub fixed: f64,
    /// Its other pieces, in order.
    pub pieces: Vec<PlannedPiece>,
}

/// The closed-form lines of an evaluator, in the order they were given.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Plan {
    /// The planned lines.
    pub lines: Vec<PlannedLine>,
}

impl Plan {
    /// Splits `which` (indices into `lines`) into the closed-form lines, planned, and the rest.
    pub fn new(model: &Model, lines: &[Line], which: &[usize]) -> (Plan, Vec<usize>) {
        let (mut plan, mut rest) = (Plan::default(), Vec::new());
        for &l in which {
            let Some(form) = ClosedForm::of(model, &lines[l]) else {
                rest.push(l);
                continue;
            };
            let (fixed, moving) = form.split_fixed();
            let pieces = moving
                .into_iter()
                .map(|k| PlannedPiece {
                    p: form.points[k],
                    s: form.points[k + 1],
                    wrap: form.wrap.filter(|w| w.after == k),
                })
                .collect();
            plan.lines.push(PlannedLine { line: l, form, fixed, pieces });
        }
        (plan, rest)
    }

    /// Every line of `lines` planned; `None` when one of them has no closed form.
    pub fn all(model: &Model, lines: &[Line]) -> Option<Plan> {
        let (plan, rest) = Plan::new(model, lines, &(0..lines.len()).collect::<Vec<_>>());
        rest.is_empty().then_some(plan)
    }

    /// Whether no line is planned.
    pub fn is_empty(&self) -> bool {
        self.lines.is_empty()
    }
}

/// The index of `key` in `list`, pushed onto its end when it is not there yet.
pub fn intern<T: PartialEq>(list: &mut Vec<T>, key: T) -> usize {
    list.iter().position(|k| *k == key).unwrap_or_else(|| {
        list.push(key);
        list.len() - 1
    })
}

/// A frame fixed on a body: the body and the frame in the body's frame.
pub type Placed = (usize, Frame);

/// The relative frames a batch executor needs at every pose: each entry takes coordinates in
/// one frame fixed on a body into those of another (entry k is placed(y)⁻¹ ∘ placed(x) for
/// (x, y) = its k-th pair), and each frame fixed on a body is placed once a pose.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameTable {
    placed: Vec<Placed>,
    entries: Vec<(usize, usize)>,
}

impl FrameTable {
    /// The entry that takes coordinates of frame `from` into those of frame `to`, added when
    /// the table has none yet.
    pub fn entry(&mut self, from: Placed, to: Placed) -> usize {
        let (x, y) = (intern(&mut self.placed, from), intern(&mut self.placed, to));
        intern(&mut self.entries, (x, y))
    }

    /// Entries a pose.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether it has no entry.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The table at one pose with body frames `frames`: entry k handed to `out(k, frame)`.
    /// `placed` is scratch, kept between calls.
    pub fn fill(&self, frames: &[Frame], placed: &mut Vec<Frame>, mut out: impl FnMut(usize, Frame)) {
        placed.clear();
        placed.extend(self.placed.iter().map(|(body, f)| match *f == Frame::IDENTITY {
            true => frames[*body],
            false => frames[*body].compose(f),
        }));
        for (k, &(x, y)) in self.entries.iter().enumerate() {
            out(k, placed[y].relative(&placed[x]));
        }
    }
}
