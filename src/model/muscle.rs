//! Muscles: attachments, the path of via points and obstacles between them, OpenSim's wraps,
//! and points that move in their bodies.

use nalgebra::Vector3;

use super::Function;
use crate::numeric::polynomial;

/// Where a muscle attaches to a bone.
#[derive(Clone, Debug)]
pub enum Attachment {
    /// One point.
    Point {
        /// The body.
        body: usize,
        /// The point in the body's frame.
        point: Vector3<f64>,
    },
    /// A plane attachment: every line starts at its centroid.
    Plane {
        /// The body.
        body: usize,
        /// Centroid in the body's frame.
        centroid: Vector3<f64>,
        /// Unit normal (kept for reports and fits).
        normal: Vector3<f64>,
    },
    /// A line x(t), y(t), z(t), polynomial in t ∈ [0, 1], constant term first (van der Helm,
    /// Appendix E, Example 2).
    Line {
        /// The body.
        body: usize,
        /// Coefficients of x(t), y(t), z(t).
        coefficients: [Vec<f64>; 3],
    },
    /// A point that moves in its body as coordinates change ([`MovingPoint`]).
    Moving {
        /// The body.
        body: usize,
        /// How it moves.
        moving: Box<MovingPoint>,
    },
}

/// A point whose place in its body follows coordinates (OpenSim's MovingPathPoint): each of its
/// x, y and z a function of one coordinate, that coordinate first clamped into its range, as
/// OpenSim does.
#[derive(Clone, Debug, PartialEq)]
pub struct MovingPoint {
    /// For x, y and z: the coordinate, its range (radians or the model's unit) and the function.
    pub axes: [MovingAxis; 3],
}

/// One coordinate of a [`MovingPoint`].
#[derive(Clone, Debug, PartialEq)]
pub struct MovingAxis {
    /// Index into [`Model::coordinates`].
    pub coordinate: usize,
    /// The coordinate's range, into which its value is clamped.
    pub range: (f64, f64),
    /// The point's coordinate as a function of it.
    pub function: Function,
}

impl MovingPoint {
    /// The point in its body's frame at pose `q`.
    pub fn at(&self, q: &[f64]) -> Vector3<f64> {
        Vector3::from_fn(|i, _| {
            let a = &self.axes[i];
            a.function.value(q[a.coordinate].clamp(a.range.0, a.range.1))
        })
    }

    /// How fast the point moves in its body as coordinate `c` grows, at pose `q` (zero where
    /// the clamp holds the coordinate at an end of its range).
    pub fn rate(&self, q: &[f64], c: usize) -> Vector3<f64> {
        Vector3::from_fn(|i, _| {
            let a = &self.axes[i];
            let v = q[a.coordinate];
            match a.coordinate == c && v >= a.range.0 && v <= a.range.1 {
                true => a.function.derivative(v),
                false => 0.0,
            }
        })
    }
}

impl Attachment {
    /// The body the attachment is on.
    pub fn body(&self) -> usize {
        match self {
            Attachment::Point { body, .. }
            | Attachment::Plane { body, .. }
            | Attachment::Line { body, .. }
            | Attachment::Moving { body, .. } => *body,
        }
    }

    /// The attachment point at parameter `t` (ignored for points and planes), in the body's
    /// frame; for a moving point, where it is with every coordinate at 0 (its line carries how
    /// it moves).
    pub fn at(&self, t: f64) -> Vector3<f64> {
        match self {
            Attachment::Point { point, .. } => *point,
            Attachment::Moving { moving, .. } => {
                // The place at q = 0 of every coordinate: each axis's function at its clamp.
                Vector3::from_fn(|i, _| {
                    let a = &moving.axes[i];
                    a.function.value(0.0f64.clamp(a.range.0, a.range.1))
                })
            }
            Attachment::Plane { centroid, .. } => *centroid,
            Attachment::Line { coefficients, .. } => Vector3::new(
                polynomial(&coefficients[0], t),
                polynomial(&coefficients[1], t),
                polynomial(&coefficients[2], t),
            ),
        }
    }
}

/// One element of a muscle's path between its origin and insertion.
#[derive(Clone, Debug)]
pub enum PathElement {
    /// A via point fixed on a body; with a condition, on the path only while the coordinate lies
    /// in [min, max] (radians).
    Via {
        /// The body.
        body: usize,
        /// The point in the body's frame.
        point: Vector3<f64>,
        /// `(coordinate, min, max)` for a conditional via point.
        condition: Option<(usize, f64, f64)>,
        /// How the point moves in its body, for a moving via point.
        moving: Option<Box<MovingPoint>>,
    },
    /// An obstacle set, wrapped between the points before and after it.
    Obstacle(usize),
}

/// A muscle spread over one or more lines.
#[derive(Clone, Debug)]
pub struct Muscle {
    /// Unique name.
    pub name: String,
    /// Origin.
    pub origin: Attachment,
    /// Insertion.
    pub insertion: Attachment,
    /// Number of lines.
    pub lines: usize,
    /// Polynomial map from t at the origin to t at the insertion, constant first.
    pub t_map: Vec<f64>,
    /// Path between origin and insertion.
    pub path: Vec<PathElement>,
    /// A note carried to the outputs.
    pub flag: Option<String>,
    /// Attachment points moved off an obstacle's surface ([`LiftOff`]).
    pub lift_off: Option<LiftOff>,
    /// OpenSim's wraps, which find their own segments ([`PathWrap`]); a muscle with these has
    /// no obstacle in its `path`.
    pub wraps: Vec<PathWrap>,
}

/// An obstacle that may wrap any segment between two of a line's points, OpenSim's PathWrap:
/// of the segments between the first active point from `range.0` and the last active one to
/// `range.1`, it wraps the first that cuts it (a mandatory wrap), else the one it lengthens
/// least. Several wraps take turns, each seeing the others' contact points as points of the
/// path, up to 8 rounds until the length settles to 0.5 mm (OpenSim's rule).
#[derive(Clone, Debug, PartialEq)]
pub struct PathWrap {
    /// Index into [`Model::obstacles`].
    pub obstacle: usize,
    /// The first and last point it may wrap between, as indices among the muscle's points
    /// (origin 0, via points in order, insertion last).
    pub range: (usize, usize),
}

/// Bounding-fixed points lifted off a bone, as Garner & Pandy place them: each line's origin and
/// insertion point on the obstacle's body that lies inside the obstacle or closer than
/// `clearance` to its surface is moved out along the surface normal through its nearest surface
/// point, to `clearance` outside. The obstacle is an ellipsoid on the same body, so the move is
/// made once, when the lines are built.
#[derive(Clone, Debug, PartialEq)]
pub struct LiftOff {
    /// Index into [`Model::obstacles`] (an ellipsoid).
    pub obstacle: usize,
    /// Distance outside the surface, in the model's unit.
    pub clearance: f64,
}
