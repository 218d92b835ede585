//! Musculoskeletal models: bodies in a tree joined by joints, obstacles fixed on bodies, and
//! muscles spread over lines that run from an origin to an insertion through via points and over
//! obstacle sets. The file format is in `docs/model-format.md`; [`file`](mod@file) reads it.
//!
//! All angles inside a [`Model`] are radians; lengths are in the model's [`Units`].

pub mod file;
pub mod line;

use nalgebra::{Matrix3, Unit, Vector3};

use crate::frame::Frame;

pub use crate::numeric::polynomial;
pub use line::{Line, LineElement, LinePoint};

/// The largest coordinate value a pose may give, in degrees: beyond it no angle means anything,
/// and its value in the outputs would not survive the conversions.
pub const MAX_POSE_DEGREES: f64 = 1e6;

/// The length unit of a model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Units {
    /// Metres.
    Metre,
    /// Centimetres.
    Centimetre,
    /// Millimetres.
    Millimetre,
}

impl Units {
    /// The unit as written in files: `m`, `cm`, `mm`.
    pub fn as_str(self) -> &'static str {
        match self {
            Units::Metre => "m",
            Units::Centimetre => "cm",
            Units::Millimetre => "mm",
        }
    }
}

/// A whole model.
#[derive(Clone, Debug)]
pub struct Model {
    /// The model's name.
    pub name: String,
    /// The length unit of every number in it.
    pub units: Units,
    /// Free text from the file.
    pub description: String,
    /// Bodies, parents before children; body 0 is the fixed root.
    pub bodies: Vec<Body>,
    /// Every joint coordinate of the model, in the order the bodies declare them.
    pub coordinates: Vec<Coordinate>,
    /// Obstacles fixed on bodies.
    pub obstacles: Vec<Obstacle>,
    /// Muscles (and passive lines such as ligaments).
    pub muscles: Vec<Muscle>,
    /// The default sweep of `musclewrap sweep`: one axis per swept coordinate.
    pub sweep: Vec<GridAxis>,
}

/// A rigid body.
#[derive(Clone, Debug)]
pub struct Body {
    /// Unique name.
    pub name: String,
    /// Index of the parent body; `None` for the root.
    pub parent: Option<usize>,
    /// How it moves relative to its parent (`Joint::Root` for the root).
    pub joint: Joint,
}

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
}

/// A named joint coordinate (radians inside the model).
#[derive(Clone, Debug)]
pub struct Coordinate {
    /// Unique name.
    pub name: String,
    /// Its value when nothing else is said.
    pub default: f64,
    /// Lower end of its range.
    pub min: f64,
    /// Upper end of its range.
    pub max: f64,
    /// The body whose joint it drives.
    pub body: usize,
}

/// An obstacle's geometry, with frames in the frame of the body each part is fixed on.
#[derive(Clone, Debug)]
pub enum ObstacleShape {
    /// Appendix C of Garner & Pandy.
    Sphere {
        /// Radius (> 0).
        radius: f64,
        /// Frame: origin at the centre.
        frame: Frame,
    },
    /// Appendix D.
    Cylinder {
        /// Signed radius.
        radius: f64,
        /// Frame: z along the axis.
        frame: Frame,
    },
    /// Appendix E: two cylinders, each on its own body.
    DoubleCylinder {
        /// Body of cylinder U.
        u_body: usize,
        /// Signed radius of U.
        u_radius: f64,
        /// Frame of U in its body.
        u_frame: Frame,
        /// Body of cylinder V.
        v_body: usize,
        /// Signed radius of V.
        v_radius: f64,
        /// Frame of V in its body.
        v_frame: Frame,
    },
    /// Appendix F.
    CappedCylinder {
        /// Signed radius of both sections.
        radius: f64,
        /// Frame: origin at the sphere's centre, +z towards the sphere.
        frame: Frame,
    },
    /// An ellipsoid with semi-axes along its frame's axes (wrapped by geodesic shooting).
    Ellipsoid {
        /// Semi-axes along x, y, z.
        radii: Vector3<f64>,
        /// Frame: origin at the centre.
        frame: Frame,
    },
}

/// An obstacle fixed on a body.
#[derive(Clone, Debug)]
pub struct Obstacle {
    /// Unique name.
    pub name: String,
    /// The body it is fixed on (for the double cylinder: the body of U).
    pub body: usize,
    /// Its geometry.
    pub shape: ObstacleShape,
}

impl Obstacle {
    /// The name used in files: `sphere`, `cylinder`, `double_cylinder`, `capped_cylinder`, `ellipsoid`.
    pub fn kind(&self) -> &'static str {
        match self.shape {
            ObstacleShape::Sphere { .. } => "sphere",
            ObstacleShape::Cylinder { .. } => "cylinder",
            ObstacleShape::DoubleCylinder { .. } => "double_cylinder",
            ObstacleShape::CappedCylinder { .. } => "capped_cylinder",
            ObstacleShape::Ellipsoid { .. } => "ellipsoid",
        }
    }
}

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
}

impl Attachment {
    /// The body the attachment is on.
    pub fn body(&self) -> usize {
        match self {
            Attachment::Point { body, .. } | Attachment::Plane { body, .. } | Attachment::Line { body, .. } => *body,
        }
    }

    /// The attachment point at parameter `t` (ignored for points and planes), in the body's frame.
    pub fn at(&self, t: f64) -> Vector3<f64> {
        match self {
            Attachment::Point { point, .. } => *point,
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

/// One axis of a grid sweep: a coordinate and its evenly spaced values, each computed when it
/// is asked for, so that a grid of 10^8 poses holds no list of them.
#[derive(Clone, Debug)]
pub struct GridAxis {
    /// Index into [`Model::coordinates`].
    pub coordinate: usize,
    /// Value k is start + span·k / divisor, in degrees.
    start: f64,
    span: f64,
    divisor: f64,
    count: usize,
}

impl GridAxis {
    /// `count` values from `start` in steps of `step` (degrees; a negative step goes down).
    pub fn stepped(coordinate: usize, start: f64, step: f64, count: usize) -> GridAxis {
        GridAxis { coordinate, start, span: step, divisor: 1.0, count }
    }

    /// `count` values from `start` to `stop`, both included (degrees); `start` alone when
    /// `count` is 1.
    pub fn spanning(coordinate: usize, start: f64, stop: f64, count: usize) -> GridAxis {
        // One value: start itself (start + (−0.0) is start, −0.0 included).
        let (span, divisor) = if count > 1 { (stop - start, (count - 1) as f64) } else { (-0.0, 1.0) };
        GridAxis { coordinate, start, span, divisor, count }
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        self.count
    }

    /// Whether it has no value.
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// Value `k` (radians).
    pub fn value(&self, k: usize) -> f64 {
        (self.start + self.span * k as f64 / self.divisor).to_radians()
    }

    /// Every value in order (radians).
    pub fn values(&self) -> impl Iterator<Item = f64> + '_ {
        (0..self.count).map(|k| self.value(k))
    }

    /// The smallest and largest value (radians); the values are monotonic.
    pub fn range(&self) -> (f64, f64) {
        let (a, b) = (self.value(0), self.value(self.count.saturating_sub(1)));
        (a.min(b), a.max(b))
    }
}

impl Model {
    /// Index of a coordinate by name.
    pub fn coordinate(&self, name: &str) -> Option<usize> {
        self.coordinates.iter().position(|c| c.name == name)
    }

    /// Every coordinate at its default.
    pub fn default_pose(&self) -> Vec<f64> {
        self.coordinates.iter().map(|c| c.default).collect()
    }

    /// Every line of every muscle, muscle by muscle.
    pub fn lines(&self) -> Vec<Line> {
        self.muscles
            .iter()
            .enumerate()
            .flat_map(|(m, muscle)| {
                (0..muscle.lines).map(move |k| {
                    let mut line = Line::new(m, muscle, k);
                    if let Some(lift) = &muscle.lift_off {
                        self.lift_off(&mut line, lift);
                    }
                    line
                })
            })
            .collect()
    }

    /// Applies `lift` to the end points of `line` ([`LiftOff`]).
    fn lift_off(&self, line: &mut Line, lift: &LiftOff) {
        let o = &self.obstacles[lift.obstacle];
        let ObstacleShape::Ellipsoid { radii, frame } = &o.shape else { return };
        let last = line.elements.len() - 1;
        for i in [0, last] {
            let LineElement::Point(p) = &mut line.elements[i] else { continue };
            if p.body != o.body {
                continue;
            }
            let q = frame.to_local(&p.point);
            let Some((x, d)) = crate::fit::ellipsoid::nearest_point(&q, radii) else { continue };
            if d < lift.clearance {
                let n = x.component_div(&radii.component_mul(radii)).normalize();
                p.point = frame.to_parent(&(x + n * lift.clearance));
            }
        }
    }
}
